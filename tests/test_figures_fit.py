"""Every figure of a report keeps its text inside the canvas and its panels readable.

A quick report of the bounce (a sweep against restitution with long Bullet option labels, a
time series, a cost figure), the pendulum (convergence in dt, a sweep, a time series, energy
figures) and the oscillator (energy error against the exact energy, a cost axis spanning
under half a decade) is built in one process with :func:`mechval.report.figures.compact_png`
wrapped to keep each drawn Matplotlib figure; :func:`mechval.report.figures.layout_problems`
then draws it at the PNG's DPI and lists any text or legend whose window extent reaches past
the canvas, any two pieces of text (tick labels, titles, labels, annotations, legends) that
overlap, and any panel squeezed to a strip.
"""

from __future__ import annotations

import pytest
from matplotlib.figure import Figure as MplFigure

from mechval.report import build_report, figures

SCENARIOS = ["bounce", "pendulum", "oscillator"]


def _name(figure: MplFigure) -> str:
    title = figure.get_suptitle() or figure.axes[0].get_title()
    return title.replace("\n", " ")


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """Every Matplotlib figure the quick report of :data:`SCENARIOS` draws."""
    root = tmp_path_factory.mktemp("figures")
    kept: list[MplFigure] = []
    original = figures.compact_png

    def keep(figure: MplFigure) -> bytes:
        kept.append(figure)
        return original(figure)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(figures, "compact_png", keep)
        # One process: the figures must be drawn where the wrapper is.
        build_report(
            SCENARIOS, name="fit", db=root / "r.sqlite", out_dir=root / "out", jobs=1, quick=True
        )
    return kept


def test_every_figure_kind_is_drawn(drawn):
    names = [_name(figure) for figure in drawn]
    for kind in (
        "restitution against restitution",
        "convergence in dt",
        "error against cost",
        "energy error over time",
        "largest energy excursion",
        "Height over time",
    ):
        assert any(kind in name for name in names), (kind, names)


def test_energy_figures_plot_an_error(drawn):
    """The bounce's figure case (e = 0.8) loses energy physically and has no exact E(t): no
    energy figure; the driven, damped oscillator's plots E − E_exact(t)."""
    names = [_name(figure) for figure in drawn]
    assert not any(name.startswith("bounce: energy") for name in names), names
    assert not any(name.startswith("bounce: largest energy") for name in names), names
    (oscillator,) = [f for f in drawn if _name(f).startswith("oscillator: energy error")]
    assert all(
        axis.get_ylabel().startswith("(E − E_exact)/E_s")
        for axis in oscillator.axes
        if axis.get_visible()
    )
    (pendulum,) = [f for f in drawn if _name(f).startswith("pendulum: energy error")]
    assert all(
        axis.get_ylabel().startswith("(E − E0)/E_s") for axis in pendulum.axes if axis.get_visible()
    )


def test_text_and_legends_inside_and_apart(drawn):
    problems = {
        _name(figure): found for figure in drawn if (found := figures.layout_problems(figure))
    }
    assert not problems, problems


def test_layout_problems_finds_each_fault():
    """The check itself: a legend past the canvas, overlapping tick labels, a title over
    another, and axes squeezed by a wide legend are each reported."""
    figure = MplFigure(figsize=(6, 4), layout="constrained")
    axis = figure.subplots()
    axis.plot([0, 1], [0, 1], label="a line")
    axis.legend(loc="upper left", bbox_to_anchor=(1.5, 1.0))  # outside the canvas
    axis.set_xticks([0, 0.001], ["a long tick label", "another long label"])
    axis.set_title("a title")
    figure.text(0.5, 0.96, "a title over it", ha="center", va="center", fontsize=20)
    found = figures.layout_problems(figure)
    assert any("legend reaches past" in p for p in found), found
    assert any("x tick 'a long tick label' overlaps x tick" in p for p in found), found
    assert any("'a title' overlaps" in p or "overlaps text 'a title'" in p for p in found), found

    squeezed = MplFigure(figsize=(6, 4), layout="constrained")
    axis = squeezed.subplots()
    axis.plot([0, 1], [0, 1], label="x" * 60)  # wider than half the canvas
    axis.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    assert any("squeezed" in p for p in figures.layout_problems(squeezed))

    clean = MplFigure(figsize=(6, 4), layout="constrained")
    axis = clean.subplots()
    axis.plot([0, 1], [0, 1], label="a line")
    axis.legend()
    axis.set_title("a title")
    assert figures.layout_problems(clean) == []
