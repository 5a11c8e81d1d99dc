"""The report's figures, drawn with matplotlib's Agg canvas from stored runs only.

Figures are built as :class:`matplotlib.figure.Figure` objects, never through
pyplot, so that building a report changes no global matplotlib state (the CLI
runs it in-process). Every figure names the engine versions in a footer line, and
every option set keeps its colour and marker in every figure of its scenario.

The larger figures come in two steps: a data step (:func:`sweep_plot`,
:func:`convergence_plot`, :func:`cost_plot`) reads what is drawn from the stored runs into
a plain dataclass, and a drawing step (:func:`draw_sweep`, :func:`draw_convergence`,
:func:`draw_cost`) draws it; the data step draws nothing, so what a figure shows can be
checked without rendering it.
"""

from __future__ import annotations

import dataclasses
import io
import math
import textwrap
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import matplotlib
import numpy as np
import PIL.Image
from matplotlib.figure import Figure as MplFigure
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.text import Text
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter
from matplotlib.transforms import offset_copy

from mechval.report.data import error_name
from mechval.report.render import Figure
from mechval.report.suite import OptionSet
from mechval.runner import OK
from mechval.scenarios.base import Kind, ObservableSpec
from mechval.scenarios.plan import Case, Sweep, TimeSeries
from mechval.verdicts import error_of

if TYPE_CHECKING:
    from mechval.report.data import ReportData

DPI = 100
"""Resolution of every PNG."""

MARKERS = ("o", "s", "^", "v", "D", "P", "X", "*", "h", "<", ">")

REFERENCE_SLOPES = (1, 2, 4)
"""Orders drawn as grey guide lines on the convergence plots."""

COLOURS = tuple(c for i, c in enumerate(matplotlib.colormaps["tab10"].colors) if i != 7)
"""tab10 without its grey, which the reference and guide lines use."""

EXACT_GRID = 400
"""Points of the exact curve of a sweep."""

SMALLEST_ERROR = 1e-17
"""Errors of exactly 0 are drawn here on a log axis (below every round-off floor)."""

FOOTER_INCHES = 0.25
"""Height kept free at the bottom of every figure for the engine versions."""

PLOT_POINTS = 2000
"""Most points a time series is drawn with; more cannot be seen at these sizes."""


def styles(data: ReportData) -> dict[str, dict]:
    """Option set key → colour, marker and line style, fixed by the option set's place in
    the plan (sweep-only option sets after the plan's), the same in every figure."""
    return {
        option_set.key: {
            "color": COLOURS[i % len(COLOURS)],
            "marker": MARKERS[i % len(MARKERS)],
            "linestyle": "--" if option_set.engine == "textbook" else "-",
        }
        for i, option_set in enumerate(data.suite.all_option_sets())
    }


TITLE_CHAR_EM = 0.6
"""Width of an average title character, in units of its font size (DejaVu Sans is about
0.55; a little more keeps a wrapped line clear of the edge)."""


def _wrap(text: str, inches: float, fontsize: float) -> str:
    """``text`` wrapped at spaces to lines that fit ``inches`` at ``fontsize`` points."""
    width = max(20, int(inches * 72 / (TITLE_CHAR_EM * fontsize)))
    return "\n".join(
        "\n".join(textwrap.wrap(line, width, break_long_words=False)) or line
        for line in text.split("\n")
    )


def _wrap_titles(figure: MplFigure) -> None:
    """Wrap each panel's title to its panel's width and the figure's title to the figure's:
    a long case or option-set label otherwise runs past the canvas."""
    for axis in figure.axes:
        inches = axis.get_position().width * figure.get_figwidth()
        for title in (axis.title, axis._left_title, axis._right_title):
            if title.get_text():
                title.set_text(_wrap(title.get_text(), inches, title.get_fontsize()))
    suptitle = figure._suptitle
    if suptitle is not None and suptitle.get_text():
        suptitle.set_text(
            _wrap(suptitle.get_text(), 0.96 * figure.get_figwidth(), suptitle.get_fontsize())
        )


def _leave_footer(figure: MplFigure) -> None:
    """Lay the figure out above the footer's strip (as it is saved), titles wrapped."""
    _wrap_titles(figure)
    footer = FOOTER_INCHES / figure.get_figheight()
    figure.get_layout_engine().set(rect=(0, footer, 1, 1 - footer))


def _png(figure: MplFigure, versions) -> bytes:
    """The figure with the engine versions as a footer, as PNG bytes. ``versions``: their
    text (:meth:`ReportData.versions_text`), or what gives it by ``versions_text()`` (a
    :class:`ReportData`; :mod:`mechval.report.comparison` passes its own)."""
    text = versions if isinstance(versions, str) else versions.versions_text()
    _leave_footer(figure)
    figure.text(
        0.5,
        0.004,
        f"engine versions: {text}",
        ha="center",
        va="bottom",
        fontsize=8,
        color="0.35",
    )
    return compact_png(figure)


def compact_png(figure: MplFigure) -> bytes:
    """The figure as a 256-colour PNG: line plots look the same at a third of the size,
    which keeps the self-contained HTML (base64 PNGs) small enough to commit. The fast
    octree quantiser takes about 0.06 s a figure where median cut took 0.4 s."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI)
    with PIL.Image.open(io.BytesIO(buffer.getvalue())) as image:
        palette = image.convert("RGB").quantize(colors=256, method=PIL.Image.Quantize.FASTOCTREE)
        compact = io.BytesIO()
        palette.save(compact, format="png")
    return compact.getvalue()


LEGEND_LABEL_CHARS = 34
"""Widest legend line, characters: a longer option-set label is wrapped onto more lines so
that a legend never needs more width than its panel gives (a long one squeezed the axes of
the sweep figures into a strip)."""


PANEL_TITLE_CHARS = 46
"""Widest line of a panel's title in a row of three panels, characters (fontsize 10)."""


def legend_label(label: str, width: int = LEGEND_LABEL_CHARS) -> str:
    """``label`` wrapped at spaces onto lines of at most ``width`` characters (a longer word
    keeps its own line)."""
    return "\n".join(textwrap.wrap(label, width, break_long_words=False)) or label


LEGEND_DROP_POINTS = 44
"""How far below its axes a legend under a panel starts, points: under the tick labels
(a log axis's 10⁻ⁿ included) and the x label, whatever the panel's height."""


def _below_axis(axis) -> dict:
    """Legend placement arguments that hang it under ``axis``'s x label."""
    return {
        "loc": "upper center",
        "bbox_to_anchor": (0.5, 0.0),
        "bbox_transform": offset_copy(
            axis.transAxes, fig=axis.get_figure(), y=-LEGEND_DROP_POINTS, units="points"
        ),
    }


def _wrapped_legend(axis, handles=None, **kwargs):
    """``axis.legend`` (an Axes or the Figure) with every label wrapped by :func:`legend_label`."""
    if handles is None:
        handles, labels = axis.get_legend_handles_labels()
    else:
        labels = [handle.get_label() for handle in handles]
    return axis.legend(handles, [legend_label(label) for label in labels], **kwargs)


def _drawn_texts(figure: MplFigure, renderer) -> list[tuple[str, object]]:
    """(what, window extent) of every piece of text the figure draws and of every legend box:
    titles, axis labels, annotations, the tick labels each axis draws; a legend's own texts
    are in its box and not listed apart."""
    inside_legends = set()
    boxes = []
    for legend in figure.findobj(Legend):
        if legend.get_visible() and legend.get_figure(root=True) is figure:
            inside_legends.update(map(id, legend.get_texts()))
            inside_legends.add(id(legend.get_title()))
            boxes.append(("legend", legend.get_window_extent(renderer)))
    ticks = set()
    for axes in figure.axes:
        if not axes.get_visible():
            continue
        for name, axis in (("x", axes.xaxis), ("y", axes.yaxis)):
            for tick in (*axis.get_major_ticks(), *axis.get_minor_ticks()):
                ticks.update((id(tick.label1), id(tick.label2)))  # drawn or not: not text
            for tick in axis._update_ticks():  # the ticks it draws (in view), major and minor
                for label in (tick.label1, tick.label2):
                    if label.get_visible() and label.get_text():
                        boxes.append(
                            (f"{name} tick {label.get_text()!r}", label.get_window_extent(renderer))
                        )
    for text in figure.findobj(Text):
        if id(text) in inside_legends or id(text) in ticks or not text.get_text().strip():
            continue
        if not text.get_visible() or (text.axes is not None and not text.axes.get_visible()):
            continue
        boxes.append((f"text {text.get_text()[:40]!r}", text.get_window_extent(renderer)))
    return boxes


MIN_AXES_PX = (2.0 * DPI, 1.6 * DPI)
"""Smallest width and height of a panel, px: a legend or labels that take more of the
figure squeeze the data into a strip."""


def layout_problems(figure: MplFigure) -> list[str]:
    """What in ``figure`` does not fit: text or a legend that reaches past the canvas, and
    two pieces of text (tick labels, titles, labels, annotations, legends) that overlap by
    more than a pixel each way. Drawn as :func:`compact_png` draws it (same DPI), so the
    constrained layout is the one of the PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(figure)
    figure.set_dpi(DPI)
    canvas.draw()
    renderer = canvas.get_renderer()
    width, height = figure.bbox.width, figure.bbox.height
    problems = []
    boxes = _drawn_texts(figure, renderer)
    for what, box in boxes:
        if box.x0 < -1 or box.y0 < -1 or box.x1 > width + 1 or box.y1 > height + 1:
            problems.append(
                f"{what} reaches past the {width:.0f}x{height:.0f} canvas: "
                f"({box.x0:.0f}, {box.y0:.0f}) to ({box.x1:.0f}, {box.y1:.0f})"
            )
    for axes in figure.axes:
        box = axes.get_window_extent(renderer)
        if axes.get_visible() and (box.width < MIN_AXES_PX[0] or box.height < MIN_AXES_PX[1]):
            problems.append(
                f"axes {axes.get_title()[:40]!r} squeezed to {box.width:.0f}x{box.height:.0f} px"
            )
    for i, (what, box) in enumerate(boxes):
        for other, other_box in boxes[i + 1 :]:
            overlap_x = min(box.x1, other_box.x1) - max(box.x0, other_box.x0)
            overlap_y = min(box.y1, other_box.y1) - max(box.y0, other_box.y0)
            if overlap_x > 1 and overlap_y > 1:
                problems.append(f"{what} overlaps {other} ({overlap_x:.0f} x {overlap_y:.0f} px)")
    return problems


def _superscript(number: int) -> str:
    return str(number).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))


def _plot_scaled(axis, times, values, label: str, **style) -> None:
    """Plot ``values`` divided by a power of ten named in the y label.

    matplotlib's own offset text sits where the panel title is; a ×10ⁿ in the
    label cannot collide with anything.
    """
    finite = values[np.isfinite(values)]
    peak = float(np.max(np.abs(finite))) if len(finite) else 0.0
    exponent = math.floor(math.log10(peak)) if peak > 0 else 0
    if -2 <= exponent <= 2:
        exponent = 0
    axis.plot(*_envelope(times, values / 10.0**exponent), **style)
    axis.set_ylabel(label if exponent == 0 else f"{label}  [×10{_superscript(exponent)}]")


def _envelope(times: np.ndarray, values: np.ndarray, limit: int = PLOT_POINTS):
    """The series thinned to about ``limit`` points, keeping each bucket's min and max,
    so that a peak (the largest residual, say) is drawn however dense the samples."""
    if len(values) <= limit:
        return times, values
    buckets = limit // 2
    size = len(values) // buckets
    shape = (buckets, size)
    t = times[: buckets * size].reshape(shape)
    v = values[: buckets * size].reshape(shape)
    rows = np.arange(buckets)
    low, high = np.nanargmin(v, axis=1), np.nanargmax(v, axis=1)
    first, second = np.minimum(low, high), np.maximum(low, high)
    thinned_t = np.column_stack([t[rows, first], t[rows, second]]).ravel()
    thinned_v = np.column_stack([v[rows, first], v[rows, second]]).ravel()
    return thinned_t, thinned_v


def _log_error(value: float) -> float:
    return max(value, SMALLEST_ERROR)


def _mark_smallest(axis) -> None:
    """Where a log axis holds errors at or below SMALLEST_ERROR (exact zeros among them,
    which a log axis cannot show), draw that level and say what it is."""
    if not any(
        line.get_ydata().size and np.min(line.get_ydata()) <= SMALLEST_ERROR for line in axis.lines
    ):
        return
    axis.axhline(SMALLEST_ERROR, color="0.6", linewidth=0.8, linestyle=":")
    axis.annotate(
        f"≤ {SMALLEST_ERROR:g}, exact 0 included (drawn here)",
        (1.0, SMALLEST_ERROR),
        xycoords=("axes fraction", "data"),
        xytext=(-4, 3),
        textcoords="offset points",
        ha="right",
        fontsize=8,
        color="0.35",
    )


def sweep_points(data: ReportData, sweep: Sweep, option_set: OptionSet):
    """(param values, measured, errors, references) of the option set's ok runs of ``sweep``
    whose observable was measured."""
    spec = data.scenario.observable(sweep.observable)
    xs, measured, errors, references = [], [], [], []
    for value in sweep.values:
        run = data.run(option_set, data.suite.sweep_overrides(sweep, value), data.plan.dt)
        if run is None or run.record.status != OK:
            continue
        comparison = run.record.observables.get(sweep.observable)
        error = error_of(spec, comparison)
        if error is None:
            continue
        xs.append(value)
        measured.append(comparison.measured)
        errors.append(error)
        references.append(comparison.reference)
    return xs, measured, errors, references


def exact_curve(data: ReportData, sweep: Sweep) -> tuple[np.ndarray, np.ndarray] | None:
    """``sweep.exact`` on a fine grid of its param between its smallest and largest value
    (whole numbers for an integer param); None without an exact function. Params the
    scenario rejects leave a gap (NaN)."""
    if sweep.exact is None or len(sweep.values) < 2:
        return None
    low, high = min(sweep.values), max(sweep.values)
    fields = {f.name: f for f in dataclasses.fields(data.scenario.params_type)}
    if fields[sweep.param].metadata.get("integer"):
        grid = np.arange(math.ceil(low), math.floor(high) + 1, dtype=float)
    else:
        grid = np.linspace(low, high, EXACT_GRID)
    values = np.full(len(grid), np.nan)
    for i, x in enumerate(grid):
        value = int(x) if fields[sweep.param].metadata.get("integer") else float(x)
        try:
            params = data.scenario.make_params(data.suite.sweep_overrides(sweep, value))
            values[i] = float(sweep.exact(params))
        except (ValueError, ArithmeticError):
            continue
    return grid, values


def exact_at(data: ReportData, sweep: Sweep, value: float) -> float:
    """``sweep.exact`` at one value of its param."""
    return float(sweep.exact(data.scenario.make_params(data.suite.sweep_overrides(sweep, value))))


def exact_peak(data: ReportData, sweep: Sweep) -> tuple[float, float] | None:
    """(param, value) of the largest value of ``sweep.exact`` between the sweep's smallest
    and largest param: the largest on the fine grid of :func:`exact_curve`, refined by a
    bounded Brent search between its two grid neighbours (an integer param: the grid's).
    None without an exact curve or where the largest is at an end of the range."""
    curve = exact_curve(data, sweep)
    if curve is None or not np.any(np.isfinite(curve[1])):
        return None
    grid, values = curve
    top = int(np.nanargmax(values))
    if top in (0, len(grid) - 1):
        return None
    fields = {f.name: f for f in dataclasses.fields(data.scenario.params_type)}
    if fields[sweep.param].metadata.get("integer"):
        return float(grid[top]), float(values[top])
    from scipy.optimize import minimize_scalar

    found = minimize_scalar(
        lambda x: -exact_at(data, sweep, float(x)),
        bounds=(grid[top - 1], grid[top + 1]),
        method="bounded",
        options={"xatol": 1e-12 * max(1.0, abs(grid[top]))},
    )
    return float(found.x), -float(found.fun)


@dataclass(frozen=True)
class PointSeries:
    """One option set's points of a sweep figure: its measured values above, errors below."""

    label: str
    style: Mapping[str, Any]
    """Its colour, marker and line style (:func:`styles`)."""
    xs: tuple[float, ...]
    """The param values with a measured point."""
    measured: tuple[float, ...]
    errors: tuple[float, ...]
    """As drawn: a flag's mismatch as it is, other errors floored at :data:`SMALLEST_ERROR`."""


@dataclass(frozen=True)
class CompanionPlot:
    """Another scenario's same observable, drawn on a sweep figure's axes for contrast."""

    scenario: str
    param: str
    curve: tuple[np.ndarray, np.ndarray] | None
    """Its exact curve (:func:`exact_curve`); None: none."""
    series: tuple[PointSeries, ...]
    """Its option sets' points, coloured as the same label is on the main scenario's page."""


@dataclass(frozen=True)
class SweepPlot:
    """What a sweep figure draws (:func:`sweep_plot`), for :func:`draw_sweep`."""

    scenario: str
    observable: str
    unit: str
    flag: bool
    """Whether the observable is a flag: its error axis is linear."""
    error_name: str
    param: str
    param_unit: str
    dt: float
    duration: float
    caption: str
    """The sweep's own caption (the figure's says what is drawn after it)."""
    curve: tuple[np.ndarray, np.ndarray] | None
    """The exact curve on a fine grid (:func:`exact_curve`); None: none."""
    peak: tuple[float, float] | None
    """The exact curve's peak where the sweep asks for it (:func:`exact_peak`)."""
    series: tuple[PointSeries, ...]
    """The option sets with a measured point, in the plan's order."""
    references: tuple[tuple[float, float], ...]
    """(param value, stored reference) of every measured point, by value: drawn where there
    is no exact curve."""
    companion: CompanionPlot | None
    versions: str
    """The engine versions, for the footer and the caption."""


def _point_series(
    data: ReportData, sweep: Sweep, option_set: OptionSet, style
) -> tuple[PointSeries, list[float]]:
    """An option set's points of ``sweep`` as drawn, and their stored references."""
    xs, measured, errors, references = sweep_points(data, sweep, option_set)
    flag = data.scenario.observable(sweep.observable).kind is Kind.FLAG
    shown = errors if flag else [_log_error(e) for e in errors]
    points = PointSeries(option_set.label, style, tuple(xs), tuple(measured), tuple(shown))
    return points, references


def sweep_plot(
    data: ReportData, sweep: Sweep, companion: tuple[ReportData, Sweep] | None = None
) -> SweepPlot:
    """The curve, peak and points of a sweep figure, read from ``data`` (and the
    companion's)."""
    spec = data.scenario.observable(sweep.observable)
    style_of = styles(data)
    series, references = [], {}
    for option_set in data.suite.sweep_option_sets(sweep):
        points, refs = _point_series(data, sweep, option_set, style_of[option_set.key])
        references.update(zip(points.xs, refs, strict=True))
        if points.xs:
            series.append(points)
    return SweepPlot(
        scenario=data.scenario.name,
        observable=spec.name,
        unit=spec.unit,
        flag=spec.kind is Kind.FLAG,
        error_name=error_name(spec),
        param=sweep.param,
        param_unit=_param_unit(data, sweep.param),
        dt=data.plan.dt,
        duration=data.plan.duration,
        caption=sweep.caption,
        curve=exact_curve(data, sweep),
        peak=exact_peak(data, sweep) if sweep.peak else None,
        series=tuple(series),
        references=tuple(sorted(references.items())),
        companion=None if companion is None else _companion_plot(data, companion, style_of),
        versions=data.versions_text(),
    )


def _companion_plot(data: ReportData, companion, style_of) -> CompanionPlot:
    """The companion scenario's points, each in the colour its label has on this page."""
    other, sweep = companion
    by_label = {s.label: s.key for s in data.suite.option_sets}
    other_styles = styles(other)
    series = []
    for option_set in other.suite.sweep_option_sets(sweep):
        style = style_of.get(by_label.get(option_set.label), other_styles[option_set.key])
        points, _ = _point_series(other, sweep, option_set, style)
        if points.xs:
            series.append(points)
    return CompanionPlot(other.scenario.name, sweep.param, exact_curve(other, sweep), tuple(series))


def sweep_figure(
    data: ReportData,
    sweep: Sweep,
    filename: str,
    companion: tuple[ReportData, Sweep] | None = None,
) -> Figure:
    """The observable against the param: exact curve (or the stored references) with every
    option set's measured points; below, the error on a log axis (linear for a flag)."""
    return draw_sweep(sweep_plot(data, sweep, companion), filename)


def draw_sweep(plot: SweepPlot, filename: str) -> Figure:
    """:func:`sweep_figure`'s drawing: two panels sharing the param axis."""
    figure = MplFigure(figsize=(11, 8.6), layout="constrained")
    figure.get_layout_engine().set(h_pad=0.12)
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(1, 1))
    if plot.curve is not None:
        top.plot(*plot.curve, color="black", linewidth=1.6, label="exact")
    if plot.peak is not None:
        top.plot(
            *plot.peak,
            linestyle="none",
            marker="*",
            color="black",
            markersize=13,
            label="exact peak",
        )
    for points in plot.series:
        style = points.style
        top.plot(
            points.xs,
            points.measured,
            linestyle="none",
            marker=style["marker"],
            markerfacecolor="none",
            markeredgecolor=style["color"],
            markersize=8,
            label=points.label,
        )
        bottom.plot(points.xs, points.errors, **style, markersize=6, label=points.label)
    if plot.curve is None and plot.references:
        top.plot(
            *zip(*plot.references, strict=True),
            color="black",
            linestyle="none",
            marker="_",
            markersize=16,
            label="exact (stored references)",
        )
    if plot.companion is not None:
        _draw_companion(top, bottom, plot.companion)
    _label_sweep_axes(top, bottom, plot)
    return Figure(filename, _sweep_caption(plot), _png(figure, plot.versions))


def _label_sweep_axes(top, bottom, plot: SweepPlot) -> None:
    top.set_ylabel(f"{plot.observable} ({plot.unit})")
    top.set_title(
        f"{plot.scenario}: {plot.observable} against {plot.param} "
        f"(dt = {plot.dt:g} s, {plot.duration:g} s runs)"
    )
    # Legends beside the panels, not over the data; wrapped labels keep them narrow enough
    # that the axes keep most of the width.
    if top.get_legend_handles_labels()[0]:
        _wrapped_legend(top, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if not plot.series:
        top.text(
            0.5,
            0.5,
            "no measured points (see the table)",
            ha="center",
            transform=top.transAxes,
            color="0.35",
        )
    top.grid(alpha=0.3)
    bottom.set_xlabel(f"{plot.param} ({plot.param_unit})")
    bottom.set_ylabel(f"{plot.observable}: {plot.error_name}")
    bottom.set_title(f"{plot.observable}: {plot.error_name}")
    if not plot.flag:
        bottom.set_yscale("log")
        _mark_smallest(bottom)
    bottom.grid(alpha=0.3, which="both")
    if plot.series:
        _wrapped_legend(bottom, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))


def _sweep_caption(plot: SweepPlot) -> str:
    companion = plot.companion
    return (
        f"{plot.caption} Top: {'exact curve (black) and ' if plot.curve is not None else ''}"
        f"{'its peak (star) and ' if plot.peak is not None else ''}"
        f"each option set's measured {plot.observable} at dt = {plot.dt:g} s. Bottom: its "
        f"{plot.error_name}{'' if plot.flag else ' on a log axis'}; textbook "
        "methods dashed."
        + (
            f" Crosses and the grey dashed curve: scenario {companion.scenario} "
            f"against {companion.param}, for contrast."
            if companion is not None
            else ""
        )
        + f" Engine versions: {plot.versions}."
    )


def _draw_companion(top, bottom, companion: CompanionPlot) -> None:
    """The companion scenario's same observable on the same axes: crosses, grey dashed."""
    if companion.curve is not None:
        top.plot(
            *companion.curve,
            color="0.45",
            linewidth=1.3,
            linestyle="--",
            label=f"{companion.scenario}: exact",
        )
    for points in companion.series:
        colour = points.style["color"]
        top.plot(
            points.xs, points.measured, linestyle="none", marker="x", color=colour, markersize=7
        )
        bottom.plot(points.xs, points.errors, linestyle=":", marker="x", color=colour, markersize=6)
    top.plot([], [], linestyle="none", marker="x", color="0.3", label=f"{companion.scenario}")


def _param_unit(data: ReportData, name: str) -> str:
    return next(p["unit"] for p in data.scenario.params_type.describe() if p["name"] == name)


@dataclass(frozen=True)
class ConvergenceLine:
    """One option set's errors against dt in a convergence panel."""

    label: str
    """Its label with the stored fitted order (:func:`_order_text`)."""
    style: Mapping[str, Any]
    dts: tuple[float, ...]
    """The time steps of its ok runs with a positive error, largest first."""
    errors: tuple[float, ...]
    """Their absolute errors."""
    below_floor: tuple[tuple[float, float], ...]
    """(dt, error) of the points at or under the round-off floor: left out of the fit."""


@dataclass(frozen=True)
class ConvergencePanel:
    """One fitted observable of a convergence figure."""

    observable: str
    unit: str
    floor: float
    """Its round-off floor (``convergence_floor``)."""
    lines: tuple[ConvergenceLine, ...]
    guide_anchor: float | None
    """Where the slope guides start at the largest dt: the geometric mean of the errors
    there; None: no line reaches the largest dt, so no guides."""


@dataclass(frozen=True)
class ConvergencePlot:
    """What a convergence figure draws (:func:`convergence_plot`), for
    :func:`draw_convergence`."""

    scenario: str
    case: str
    duration: float
    dt_range: tuple[float, float]
    """Smallest and largest dt of the plan's dt sweep."""
    panels: tuple[ConvergencePanel, ...]
    """One per fitted observable, in declaration order."""
    versions: str


def convergence_plot(data: ReportData, case: Case) -> ConvergencePlot:
    """The errors against dt of ``case``'s fitted observables, with the stored fits."""
    plan = data.plan
    style_of = styles(data)
    panels = []
    for spec in (spec for spec in data.scenario.observables if spec.fitted):
        lines, at_largest = [], []
        for option_set in data.option_sets():
            dts, errors = [], []
            for dt in plan.dts:
                run = data.run(option_set, case.params, dt)
                if run is None or run.record.status != OK:
                    continue
                value = run.record.observables.get(spec.name)
                if value is None or value.abs_error is None or not value.abs_error > 0:
                    continue
                dts.append(dt)
                errors.append(value.abs_error)
            if not dts:
                continue
            if dts[0] == max(plan.dts):
                at_largest.append(errors[0])
            fit = data.fit(option_set, case.params, spec.name)
            below = [
                (dt, e) for dt, e in zip(dts, errors, strict=True) if e <= spec.convergence_floor
            ]
            label = f"{option_set.label}: {_order_text(fit)}"
            style = style_of[option_set.key]
            lines.append(ConvergenceLine(label, style, tuple(dts), tuple(errors), tuple(below)))
        anchor = math.exp(np.mean(np.log(at_largest))) if at_largest else None
        panels.append(
            ConvergencePanel(spec.name, spec.unit, spec.convergence_floor, tuple(lines), anchor)
        )
    return ConvergencePlot(
        data.scenario.name,
        case.label,
        plan.duration,
        (min(plan.dts), max(plan.dts)),
        tuple(panels),
        data.versions_text(),
    )


def convergence_figure(data: ReportData, case: Case, filename: str) -> Figure:
    """Error against dt, log-log, one panel per fitted observable of ``case``, with the
    stored fitted orders in the legends."""
    return draw_convergence(convergence_plot(data, case), filename)


def draw_convergence(plot: ConvergencePlot, filename: str) -> Figure:
    """:func:`convergence_figure`'s drawing: a log-log panel per observable."""
    fitted = plot.panels
    figure = MplFigure(figsize=(6.5 * max(2, len(fitted)), 7.6), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, max(1, len(fitted))))
    placing = []
    for axis, panel in zip(axes, fitted, strict=False):
        labels = _draw_convergence_panel(axis, panel, plot)
        if labels is not None:
            placing.append((axis, labels))
    for axis in axes[len(fitted) :]:
        axis.set_visible(False)
    figure.suptitle(f"{plot.scenario}: convergence in dt, {plot.case}", fontsize=13)
    # Over a short dt range the guides' labels meet at the left end: one that would cover
    # another is dropped (the legend names the guides' slopes).
    for axis, labels in placing:
        _place_labels(figure, axis, labels, offsets=((-4, 0, "right"),))
    names = ", ".join(panel.observable for panel in fitted)
    return Figure(
        filename,
        f"Absolute error against time step on log-log axes for {plot.case} ({names}, one "
        "panel each). The slope of a line is the observed order of convergence; the legend "
        "gives the fitted order from the store with its standard error and the number of "
        "points fitted (above the round-off floor, dotted; points below it hollow). Grey "
        f"dashed guides have slopes 1, 2 and 4. Engine versions: {plot.versions}.",
        _png(figure, plot.versions),
    )


def _draw_convergence_panel(axis, panel: ConvergencePanel, plot: ConvergencePlot):
    """One observable's panel; the guides' labels (to place), or None without guides."""
    dt_range = np.array(plot.dt_range)
    handles = []
    for line in panel.lines:
        style = line.style
        (drawn,) = axis.loglog(line.dts, line.errors, **style, markersize=6, label=line.label)
        handles.append(drawn)
        if line.below_floor:  # hollow: under the round-off floor, left out of the fit
            axis.loglog(
                *zip(*line.below_floor, strict=True),
                linestyle="none",
                marker=style["marker"],
                markersize=6,
                markerfacecolor="white",
                markeredgecolor=style["color"],
            )
    guide_labels = None
    if panel.guide_anchor is not None:
        guide_labels = [
            _draw_guide(axis, panel.guide_anchor, dt_range, order) for order in REFERENCE_SLOPES
        ]
    axis.axhline(panel.floor, color="0.3", linestyle=":", linewidth=1)
    handles.append(
        Line2D([], [], color="0.55", linestyle=(0, (4, 3)), label="guides ∝ dt¹, dt², dt⁴")
    )
    handles.append(
        Line2D(
            [],
            [],
            color="0.3",
            linestyle=":",
            marker="o",
            markerfacecolor="white",
            markeredgecolor="0.3",
            label=f"round-off floor {panel.floor:g} (hollow: not fitted)",
        )
    )
    axis.set_xlim(dt_range[0] / 2.2, dt_range[1] * 1.3)
    axis.set_xlabel("time step dt (s)")
    axis.set_ylabel(f"{panel.observable} error |measured − exact| ({panel.unit})")
    axis.set_title(f"{panel.observable}: {plot.case}, {plot.duration:g} s runs")
    axis.grid(alpha=0.3, which="both")
    _wrapped_legend(
        axis,
        handles,
        fontsize=8,
        ncols=2,
        **_below_axis(axis),
        title="option set: fitted order p ± stderr (points)",
        title_fontsize=8,
    )
    return guide_labels


def _draw_guide(axis, anchor: float, dt_range: np.ndarray, order: int):
    """A grey line of slope ``order`` from ``anchor`` at the largest dt, and its label."""
    guide = anchor * (dt_range / dt_range[1]) ** order
    axis.loglog(dt_range, guide, color="0.55", linewidth=1, linestyle=(0, (4, 3)))
    return axis.annotate(
        f"∝ dt{_superscript(order)}",
        (dt_range[0], guide[0]),
        xytext=(-4, 0),
        textcoords="offset points",
        ha="right",
        va="center",
        fontsize=9,
        color="0.35",
    )


def _order_text(fit) -> str:
    if fit is None:
        return "not fitted (< 3 points in range)"
    stderr = "" if fit.order_stderr is None else f" ± {fit.order_stderr:.2f}"
    return f"p = {fit.order:.2f}{stderr} ({fit.n_points})"


def kept(data: ReportData) -> list[tuple[OptionSet, object, object]]:
    """(option set, stored run, trajectory) of each figure-case run that kept one."""
    case = data.plan.figure_case
    if case is None:
        return []
    found = []
    for option_set in data.option_sets():
        stored = data.trajectory(option_set, case.params, data.plan.dt)
        if stored is not None:
            found.append((option_set, *stored))
    return found


def energy_changes(data: ReportData) -> list[tuple[OptionSet, object, np.ndarray, np.ndarray]]:
    """(option set, stored run, times, energy error) of each kept figure-case trajectory:
    (E − E_exact(t))/E_s where the plan gives the exact energy, else (E − E0)/E_s (the
    energy is conserved), E_s the scenario's energy scale. Nothing where the plan leaves
    the energy figures out (a physical loss is not an error)."""
    scenario = data.scenario
    plan = data.plan
    if not plan.energy_figure:
        return []
    changes = []
    for option_set, run, trajectory in kept(data):
        params = scenario.make_params(run.record.spec.params)
        scale = scenario.energy_scale(params)
        energy = np.asarray(scenario.energy(params, trajectory)) / scale
        if plan.energy_exact is not None:
            exact = np.asarray(plan.energy_exact(params, trajectory.times), dtype=float) / scale
        else:
            exact = energy[0]
        changes.append((option_set, run, trajectory.times, energy - exact))
    return changes


def energy_symbol(data: ReportData) -> str:
    """How the energy figures name their quantity: E − E_exact(t) or E − E0."""
    return "E − E_exact" if data.plan.energy_exact is not None else "E − E0"


def energy_figure(data: ReportData) -> Figure | None:
    """(E(t) − E0)/E_s per option set, each on its own linear axis."""
    changes = energy_changes(data)
    if not changes:
        return None
    style_of = styles(data)
    columns = 3
    rows = max(1, math.ceil(len(changes) / columns))
    figure = MplFigure(figsize=(13, 3.0 * rows + 0.9), layout="constrained")
    axes = np.atleast_1d(figure.subplots(rows, columns, sharex=True, squeeze=False)).ravel()
    for axis, (option_set, run, times, change) in zip(axes, changes, strict=False):
        axis.axhline(0, color="0.6", linewidth=0.6)
        _plot_scaled(
            axis,
            times,
            change,
            f"({energy_symbol(data)})/E_s",
            color=style_of[option_set.key]["color"],
            lw=1,
        )
        peak = float(np.nanmax(np.abs(change)))
        status = "" if run.record.status == OK else f" ({run.record.status})"
        axis.set_title(
            f"{legend_label(option_set.label + status, PANEL_TITLE_CHARS)}\n"
            f"max |{energy_symbol(data)}|/E_s = {peak:.2e}",
            fontsize=10,
        )
        axis.grid(alpha=0.3)
    for axis in axes[len(changes) :]:
        axis.set_visible(False)
    for axis in axes[: len(changes)][-columns:]:
        axis.set_xlabel("time t (s)")
        axis.tick_params(labelbottom=True)
    case = data.plan.figure_case
    scale = _energy_scale_text(data)
    figure.suptitle(
        f"{data.scenario.name}: energy error over time, {case.label}, dt = {data.plan.dt:g} s "
        "(each panel has its own y scale: mind the ×10ⁿ in its label)",
        fontsize=13,
    )
    return Figure(
        "energy_vs_time.png",
        f"Energy error ({energy_symbol(data)}(t))/E_s along each option set's trajectory for "
        f"{case.label} at dt = {data.plan.dt:g} s, E_s = {scale} the scenario's energy "
        "scale. Each panel has its own linear y scale (mind the ×10ⁿ factor in its label); "
        f"the panel title gives the largest excursion. Engine versions: {data.versions_text()}.",
        _png(figure, data.versions_text()),
    )


def _energy_scale_text(data: ReportData) -> str:
    case = data.plan.figure_case
    params = data.scenario.make_params(case.params)
    return f"{data.scenario.energy_scale(params):.4g} J"


def drift_figure(data: ReportData) -> Figure | None:
    """Largest energy excursion of the figure case per option set, on one log axis."""
    changes = energy_changes(data)
    if not changes:
        return None
    style_of = styles(data)
    figure = MplFigure(figsize=(11, 0.42 * len(changes) + 2.0), layout="constrained")
    axis = figure.subplots()
    for row, (option_set, _, _, change) in enumerate(changes):
        peak = _log_error(float(np.nanmax(np.abs(change))))
        axis.barh(row, peak, color=style_of[option_set.key]["color"], height=0.6)
        axis.annotate(
            f"{peak:.2e}", (peak, row), xytext=(4, 0), textcoords="offset points", va="center"
        )
    axis.set_xscale("log")
    axis.set_yticks(
        range(len(changes)), [legend_label(option_set.label, 44) for option_set, *_ in changes]
    )
    axis.set_ylim(len(changes) - 0.5, -0.5)
    low, high = axis.get_xlim()
    axis.set_xlim(low, high * 30)  # room for the value labels
    axis.set_xlabel(f"max |{energy_symbol(data)}| / E_s  (dimensionless, log scale)")
    case = data.plan.figure_case
    figure.suptitle(  # centred on the figure: the option labels on the left take its width
        f"{data.scenario.name}: largest energy excursion, {case.label}, "
        f"dt = {data.plan.dt:g} s, {data.plan.duration:g} s runs"
    )
    axis.grid(alpha=0.3, axis="x", which="major")
    return Figure(
        "energy_drift.png",
        "The largest excursion of each panel above on one log axis (one decade is a factor "
        f"of ten), E_s = {_energy_scale_text(data)}. Engine versions: {data.versions_text()}.",
        _png(figure, data.versions_text()),
    )


def _draw_series_row(row, scenario, series: TimeSeries, option_set, run, trajectory, colour):
    """One option set's row of :func:`time_series_figure`: the channel, and beside it its
    difference from the exact channel where the plan gives one."""
    unit = scenario.channel(series.channel).unit
    times, values = trajectory.times, trajectory[series.channel]
    left = row[0]
    left.plot(*_envelope(times, values), color=colour, linewidth=1.2)
    left.set_ylabel(f"{series.channel} ({unit})")
    left.set_title(f"{option_set.label}: {series.channel}", fontsize=10)  # wrapped in _png
    left.grid(alpha=0.3)
    if series.exact is None:
        return
    params = scenario.make_params(run.record.spec.params)
    exact = np.asarray(series.exact(params, times), dtype=float)
    left.plot(*_envelope(times, exact), color="0.4", linewidth=0.9, linestyle=":")
    difference = values - exact
    right = row[1]
    right.axhline(0, color="0.6", linewidth=0.6)
    _plot_scaled(right, times, difference, f"engine − exact ({unit})", color=colour, linewidth=0.8)
    peak = float(np.nanmax(np.abs(difference)))
    right.set_title(
        f"{option_set.label}: engine − exact, max {peak:.2e} {unit}", fontsize=10
    )  # wrapped to the panel's width in _png
    right.grid(alpha=0.3)


def time_series_figure(data: ReportData, series: TimeSeries, filename: str) -> Figure | None:
    """The channel of every option set that measures it over the figure case; beside it,
    its difference from the exact channel where the plan gives one."""
    shown = [item for item in kept(data) if item[2].has(series.channel)]
    if not shown:
        return None
    scenario = data.scenario
    style_of = styles(data)
    columns = 2 if series.exact is not None else 1
    figure = MplFigure(figsize=(13, 2.7 * len(shown) + 1.0), layout="constrained")
    axes = figure.subplots(len(shown), columns, squeeze=False)
    for row, (option_set, run, trajectory) in zip(axes, shown, strict=True):
        colour = style_of[option_set.key]["color"]
        _draw_series_row(row, scenario, series, option_set, run, trajectory, colour)
    for axis in axes[-1]:
        axis.set_xlabel("time t (s)")
    first = axes[0][0]
    low, high = first.get_ylim()
    first.set_ylim(low, high + 0.3 * (high - low))  # headroom for the legend
    handles = [Line2D([], [], color="0.2", linewidth=1.2, label="engine")]
    if series.exact is not None:
        handles.append(Line2D([], [], color="0.4", linestyle=":", label="exact"))
    first.legend(handles=handles, fontsize=8, loc="upper center", ncols=2)
    case = data.plan.figure_case
    figure.suptitle(
        f"{data.scenario.name}: {series.title}, {case.label}, dt = {data.plan.dt:g} s",
        fontsize=13,
    )
    return Figure(
        filename,
        f"{series.caption} Left: each option set's {series.channel} over time"
        + (
            " with the exact solution's (grey dotted); right: engine minus exact."
            if series.exact is not None
            else "."
        )
        + f" Engine versions: {data.versions_text()}.",
        _png(figure, data.versions_text()),
    )


def _draw_case_line(axes, column: int, scenario, series: TimeSeries, stored, style) -> Line2D:
    """One option set's channel in a column of :func:`case_series_figure` (and below it
    |engine − exact| where the plan gives the exact channel); its line, for the legend."""
    run, trajectory = stored
    times, values = trajectory.times, trajectory[series.channel]
    line_style = {"color": style["color"], "linestyle": style["linestyle"]}
    (line,) = axes[0][column].plot(*_envelope(times, values), linewidth=1.1, **line_style)
    if series.exact is not None:
        params = scenario.make_params(run.record.spec.params)
        exact = np.asarray(series.exact(params, times), dtype=float)
        difference = np.maximum(np.abs(values - exact), SMALLEST_ERROR)
        axes[1][column].semilogy(*_envelope(times, difference), linewidth=0.9, **line_style)
    return line


def case_series_figure(data: ReportData, series: TimeSeries, filename: str) -> Figure | None:
    """The channel of every option set over each of ``series.cases``, one column per case:
    on top the channel with the exact one (black dotted), below |engine − exact| on a log
    axis where the plan gives the exact channel. None if no option set measured it."""
    scenario, plan = data.scenario, data.plan
    unit = scenario.channel(series.channel).unit
    style_of = styles(data)
    rows = 2 if series.exact is not None else 1
    columns = len(series.cases)
    figure = MplFigure(figsize=(4.8 * columns + 0.8, 3.3 * rows + 1.5), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False, sharex="col")
    handles: dict[str, Line2D] = {}
    grid = plan.dt * np.arange(round(plan.duration / plan.dt) + 1)
    for column, case in enumerate(series.cases):
        top = axes[0][column]
        for option_set in data.option_sets():
            stored = data.trajectory(option_set, case.params, plan.dt)
            if stored is None or not stored[1].has(series.channel):
                continue
            line = _draw_case_line(axes, column, scenario, series, stored, style_of[option_set.key])
            handles.setdefault(option_set.label, line)
        if series.exact is not None:
            params = scenario.make_params(case.params)
            exact = np.asarray(series.exact(params, grid), dtype=float)
            top.plot(*_envelope(grid, exact), color="black", linestyle=":", linewidth=1.6)
            bottom = axes[1][column]
            bottom.set_ylabel(f"|engine − exact| ({unit})")
            bottom.set_title(f"{case.label}: |engine − exact|", fontsize=10)
            bottom.grid(alpha=0.3, which="both")
            _mark_smallest(bottom)
        top.set_ylabel(f"{series.channel} ({unit})")
        top.set_title(case.label, fontsize=10)
        top.grid(alpha=0.3)
        axes[-1][column].set_xlabel("time t (s)")
    if not handles:
        return None
    legend = list(handles.values())
    if series.exact is not None:
        legend.append(Line2D([], [], color="black", linestyle=":", label="exact"))
    # In the last case's top panel, top right: a figure legend below the panels would sit
    # on the footer with the engine versions.
    labels = [*handles, *(["exact"] if series.exact is not None else [])]
    axes[0][-1].legend(
        legend, [legend_label(label) for label in labels], loc="upper right", ncols=2, fontsize=7.5
    )
    figure.suptitle(f"{scenario.name}: {series.title}, dt = {plan.dt:g} s", fontsize=13)
    return Figure(
        filename,
        f"{series.caption} One column per case: on top each option set's {series.channel} "
        "over time"
        + (
            " with the exact solution (black dotted); below, |engine − exact| on a log axis."
            if series.exact is not None
            else "."
        )
        + f" Textbook methods dashed. Engine versions: {data.versions_text()}.",
        _png(figure, data.versions_text()),
    )


# --- cost against accuracy --------------------------------------------------------------


class CostPoint(NamedTuple):
    """One ok run of the cost figure: what it cost and how accurate it was."""

    option_set: OptionSet
    """The engine and its options."""
    dt: float
    """Its time step, s."""
    cost: float
    """Wall-clock seconds per simulated second: the stored wall_time (building the model
    and stepping it) over the run's duration."""
    error: float
    """The observable's error as its kind reads it (:func:`error_of`)."""


def headline_observables(data: ReportData) -> list[ObservableSpec]:
    """The observables a reader picks settings by: the scenario's first (the index's
    headline), then those its sweeps draw, each once; flags left out (a match or mismatch
    is not an accuracy to buy), and the first other observable if that leaves none."""
    observables = data.scenario.observables
    named = [spec.name for spec in observables[:1]] + [s.observable for s in data.plan.sweeps]
    chosen = [data.scenario.observable(name) for name in dict.fromkeys(named)]
    chosen = [spec for spec in chosen if spec.kind is not Kind.FLAG]
    if not chosen:
        chosen = [spec for spec in observables if spec.kind is not Kind.FLAG][:1]
    return chosen


def cost_panels(data: ReportData) -> list[tuple[ObservableSpec, Case, list[CostPoint]]]:
    """Per headline observable, the case it is drawn for and its points: the first of the
    plan's dt-swept cases, then of its table cases, in which some ok run measured it (the
    dt-swept ones give a point per dt); observables no case measured are left out."""
    plan = data.plan
    cases = list(plan.convergence_cases)
    cases += [case for case in plan.cases if case not in cases]
    panels = []
    for spec in headline_observables(data):
        for case in cases:
            points = cost_points(data, case, spec)
            if points:
                panels.append((spec, case, points))
                break
    return panels


TEXTBOOK = "textbook"
"""The textbook integrators' engine name: the cost figure and tables give the engines'
frontier apart."""


def cost_dts(data: ReportData) -> list[float]:
    """Every time step the cost case is run at, largest first."""
    return sorted({*data.plan.dts, data.plan.dt}, reverse=True)


def cost_points(data: ReportData, case: Case, spec: ObservableSpec) -> list[CostPoint]:
    """One point per option set and dt of ``case``'s ok runs that measured ``spec``."""
    points = []
    for option_set in data.option_sets():
        for dt in cost_dts(data):
            run = data.run(option_set, case.params, dt)
            if run is None or run.record.status != OK:
                continue
            error = error_of(spec, run.record.observables.get(spec.name))
            if error is None:
                continue
            cost = run.record.wall_time / run.record.spec.duration
            points.append(CostPoint(option_set, dt, cost, error))
    return points


def pareto_frontier(points: list[CostPoint]) -> list[CostPoint]:
    """The points no other point beats in both cost and error, cheapest first: along it
    the error falls strictly as the cost grows."""
    frontier: list[CostPoint] = []
    for point in sorted(points, key=lambda p: (p.cost, p.error)):
        if not frontier or point.error < frontier[-1].error:
            frontier.append(point)
    return frontier


def cheapest_within(points: list[CostPoint], tolerance: float) -> CostPoint | None:
    """The cheapest point whose error is at most ``tolerance`` (on the frontier), or None."""
    return next((p for p in pareto_frontier(points) if p.error <= tolerance), None)


def _short_dt(dt: float) -> str:
    return f"{dt * 1e3:g} ms"


def _readable_log_ticks(axis) -> None:
    """Log axes labelled at 1, 2 and 5 × 10ⁿ where they span under two decades (else at
    the powers of ten), never at every minor tick, whose labels overlap on a short axis."""
    for scale, (low, high) in ((axis.xaxis, axis.get_xlim()), (axis.yaxis, axis.get_ylim())):
        decades = math.log10(high / low)
        if decades < 0.5:  # no 1-2-5 tick in view: Matplotlib's fallback labels every 2.5e-4
            scale.set_major_locator(MaxNLocator(nbins=4))
            scale.set_major_formatter(FuncFormatter(lambda value, _: f"{value:.4g}"))
        elif decades < 2:
            scale.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
            scale.set_major_formatter(FuncFormatter(lambda value, _: f"{value:.4g}"))
        scale.set_minor_formatter(NullFormatter())


LABEL_OFFSETS = (
    (8, 6, "left"),
    (8, -13, "left"),
    (-8, 6, "right"),
    (-8, -13, "right"),
    (8, 18, "left"),
    (8, -25, "left"),
    (-8, 18, "right"),
    (-8, -25, "right"),
)
"""Where a frontier point's label may sit, points from it (x, y, alignment), in the order
tried: right above, right below, left above, left below, then a line further out."""


def _place_labels(figure: MplFigure, axis, labels, offsets=LABEL_OFFSETS) -> None:
    """Move each of ``labels`` (annotations of ``axis``) to the first of
    :data:`LABEL_OFFSETS` where it stays inside the axes and clear of the labels already
    placed; a label with no such place is dropped (the cheapest-run table lists every
    frontier point). Positions are measured with the figure laid out as it will be saved,
    the labels kept out of the layout so that placing them does not move the axes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    for label in labels:
        label.set_in_layout(False)
    _leave_footer(figure)
    canvas = FigureCanvasAgg(figure)
    figure.set_dpi(DPI)
    canvas.draw()
    renderer = canvas.get_renderer()
    inside = axis.get_window_extent(renderer)
    placed = []
    for label in labels:
        for x, y, align in offsets:
            label.set_position((x, y))
            label.set_horizontalalignment(align)
            box = label.get_window_extent(renderer)
            fits = (
                box.x0 >= inside.x0
                and box.x1 <= inside.x1
                and box.y0 >= inside.y0
                and box.y1 <= inside.y1
            )
            if fits and not any(box.overlaps(other) for other in placed):
                placed.append(box)
                break
        else:
            label.set_visible(False)


@dataclass(frozen=True)
class CostLine:
    """One option set's runs in a cost panel, cheapest first."""

    label: str
    style: Mapping[str, Any]
    costs: tuple[float, ...]
    errors: tuple[float, ...]
    """As drawn: floored at :data:`SMALLEST_ERROR`."""


@dataclass(frozen=True)
class CostPanel:
    """One headline observable of the cost figure and its case's points
    (:func:`cost_panels`)."""

    spec: ObservableSpec
    case: Case
    points: tuple[CostPoint, ...]
    """Every ok run of the case that measured the observable."""
    lines: tuple[CostLine, ...]
    """The points per option set, in the plan's order."""
    frontier: tuple[CostPoint, ...]
    """The points no other beats in both cost and error (:func:`pareto_frontier`)."""
    engine_frontier: tuple[CostPoint, ...] = ()
    """The frontier of the engines' runs alone (a textbook integrator is no setting an
    engine's user can choose); empty where it is the frontier itself or has no point."""


@dataclass(frozen=True)
class CostPlot:
    """What the cost figure draws (:func:`cost_plot`), for :func:`draw_cost`."""

    scenario: str
    dts: tuple[float, ...]
    """Every dt the cost cases are run at (:func:`cost_dts`)."""
    duration: float
    panels: tuple[CostPanel, ...]
    versions: str


def cost_plot(data: ReportData) -> CostPlot:
    """The cost figure's panels, read from ``data``: none where no case gives a point."""
    style_of = styles(data)
    panels = []
    for spec, case, points in cost_panels(data):
        lines = []
        for option_set in data.option_sets():
            mine = sorted((p for p in points if p.option_set == option_set), key=lambda p: p.cost)
            if mine:
                costs = tuple(p.cost for p in mine)
                errors = tuple(_log_error(p.error) for p in mine)
                lines.append(CostLine(option_set.label, style_of[option_set.key], costs, errors))
        frontier = tuple(pareto_frontier(points))
        engines = tuple(pareto_frontier([p for p in points if p.option_set.engine != TEXTBOOK]))
        engine_frontier = () if engines == frontier else engines
        panels.append(CostPanel(spec, case, tuple(points), tuple(lines), frontier, engine_frontier))
    return CostPlot(
        data.scenario.name,
        tuple(cost_dts(data)),
        data.plan.duration,
        tuple(panels),
        data.versions_text(),
    )


def cost_figure(data: ReportData, filename: str) -> Figure | None:
    """Error against wall time per simulated second, log-log, one panel per headline
    observable (:func:`cost_panels`): every option set's runs of the panel's case at each
    dt (joined, smallest dt costliest), the Pareto frontier as a staircase with its points
    labelled. None if no panel has a point."""
    return draw_cost(cost_plot(data), filename)


def draw_cost(plot: CostPlot, filename: str) -> Figure | None:
    """:func:`cost_figure`'s drawing; None without a panel."""
    if not plot.panels:
        return None
    figure = MplFigure(figsize=(7.2 * len(plot.panels) + 0.6, 7.2), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(plot.panels)))
    placing = [
        (axis, _draw_cost_panel(axis, panel)) for axis, panel in zip(axes, plot.panels, strict=True)
    ]
    figure.suptitle(
        f"{plot.scenario}: error against cost, dt = "
        + ", ".join(f"{dt:g}" for dt in plot.dts)
        + f" s, {plot.duration:g} s runs",
        fontsize=13,
    )
    for axis, labels in placing:  # last: measured in the final layout
        _place_labels(figure, axis, labels)
    names = "; ".join(f"{panel.spec.name} for {panel.case.label}" for panel in plot.panels)
    return Figure(
        filename,
        f"Error against cost on log-log axes, one panel each: {names}. One "
        "point per option set and time step, joined per option set (the smaller dt, the "
        "costlier). Cost is the run's stored wall-clock time (building the model and "
        "stepping it) per simulated second. The black staircase is the Pareto frontier: "
        "no run is both cheaper and more accurate than a circled point (labelled with its "
        "option set and dt). To reach an error, follow its level from the left to where the "
        "staircase drops below it: the circled point at the foot of that drop is the "
        "cheapest run that reaches it. "
        + (
            "The dashed red staircase is the engines' own frontier, the textbook "
            "integrators left out (no engine user can choose one): where it lies above "
            "an error level, no engine setting reaches that level. "
            if any(panel.engine_frontier for panel in plot.panels)
            else ""
        )
        + f"Engine versions: {plot.versions}.",
        _png(figure, plot.versions),
    )


def _draw_cost_panel(axis, panel: CostPanel) -> list:
    """One observable's panel of the cost figure; its frontier labels, to place."""
    for line in panel.lines:
        axis.plot(
            line.costs,
            line.errors,
            **{**line.style, "linewidth": 0.9},
            markersize=7,
            alpha=0.85,
            label=line.label,
        )
    costs = [p.cost for p in panel.frontier]
    errors = [_log_error(p.error) for p in panel.frontier]
    # A staircase: at a cost between two frontier points the best error is the cheaper's.
    axis.plot(
        [*costs, max(p.cost for p in panel.points) * 1.5],
        [*errors, errors[-1]],
        drawstyle="steps-post",
        color="black",
        linewidth=1.6,
        zorder=1,
        label="Pareto frontier (cheapest at each error)",
    )
    if panel.engine_frontier:
        engine_costs = [p.cost for p in panel.engine_frontier]
        engine_errors = [_log_error(p.error) for p in panel.engine_frontier]
        axis.plot(
            [*engine_costs, max(p.cost for p in panel.points) * 1.5],
            [*engine_errors, engine_errors[-1]],
            drawstyle="steps-post",
            color="tab:red",
            linestyle="--",
            linewidth=1.2,
            zorder=2,  # above the frontier: where the two agree the dashes lie on it
            label="engines' frontier (no textbook integrator)",
        )
    axis.plot(
        costs,
        errors,
        linestyle="none",
        marker="o",
        markersize=13,
        markerfacecolor="none",
        markeredgecolor="black",
        markeredgewidth=1.2,
    )
    labels = [
        axis.annotate(
            f"{point.option_set.label}, dt {_short_dt(point.dt)}",
            (point.cost, error),
            xytext=LABEL_OFFSETS[0][:2],
            ha=LABEL_OFFSETS[0][2],
            textcoords="offset points",
            fontsize=7.5,
            color="0.15",
        )
        for point, error in zip(panel.frontier, errors, strict=True)
    ]
    axis.set_xscale("log")
    axis.set_yscale("log")
    _mark_smallest(axis)
    _readable_log_ticks(axis)
    axis.set_xlabel("cost: wall-clock s per simulated s (build + steps, log)")
    axis.set_ylabel(f"{panel.spec.name}: {error_name(panel.spec)} (log)")
    axis.set_title(f"{panel.spec.name}: {panel.case.label}")
    axis.grid(alpha=0.3, which="both")
    # Two columns of labels wrapped at LEGEND_LABEL_CHARS fit the panel's width; one
    # column of ten option sets took the height and squeezed the axes to a strip.
    _wrapped_legend(axis, fontsize=8, ncols=2, **_below_axis(axis))
    return labels
