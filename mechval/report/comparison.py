"""The page of ``mechval compare --out``: what got better or worse, and a figure per scenario
of every observable's old against new error on log-log axes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure as MplFigure
from matplotlib.ticker import NullFormatter

from mechval.compare import (
    BETTER,
    WORSE,
    Change,
    SweepComparison,
    error_for,
    floor_of,
    observable_spec,
    run_label,
    versions_text,
)
from mechval.records import format_error
from mechval.report.figures import SMALLEST_ERROR, _png
from mechval.report.render import Figure, Section, Table
from mechval.runner import OK

COLOURS = {WORSE: "tab:red", BETTER: "tab:green", None: "0.55"}
"""Point colours: got worse, got better, within the threshold."""


def comparison_sections(result: SweepComparison) -> list[Section]:
    """The sections of the comparison page."""
    return [
        _summary(result),
        _changes(result, WORSE, "Got worse"),
        _changes(result, BETTER, "Got better"),
        _figures(result),
        _one_sided(result),
    ]


def _side_text(name: str, side) -> str:
    versions = ", ".join(f"{engine} {version}" for engine, version in side.versions().items())
    return f"{name}: sweep {side.sweep!r} in {side.store}, {len(side.runs)} runs; {versions}."


def _summary(result: SweepComparison) -> Section:
    gate = (
        f"Gate {result.gate}: `mechval compare --gate {result.gate}` exits with status "
        f"{result.exit_status}"
    )
    if result.flips:
        verdict = f"{result.flipped} verdicts flipped from pass to fail. {gate}."
    elif result.worse:
        verdict = f"{len(result.worse)} changes got worse, no verdict flipped. {gate}."
    else:
        verdict = f"Nothing got worse. {gate}."
    options = (
        ()
        if result.options is None
        else (
            f"The sweeps differ in the options of {result.options.engine}, one option set "
            f"on each side, so its runs are matched across them: "
            f"{result.options.text('→')}.",
        )
    )
    return Section(
        "What was compared",
        (
            "Runs of sweep A and sweep B are matched on scenario, params, engine, engine "
            "options, dt and duration; engine versions are what may differ, and the options "
            "of one engine where that engine has one option set on each side. A status "
            "change (ok, diverged, unsupported, error, crashed, best to worst) counts first; "
            "where both runs are ok, each observable's error counts as worse or better when "
            f"it changed by more than {result.threshold:g} relative, after both errors are "
            f"raised to a floor: {result.floor:g} absolute, or the observable's convergence "
            "floor where that is larger, so that round-off does not count. Each change gives "
            "both verdicts (by this mechval's bands); a verdict that went from pass (or "
            "known limit) to fail (or prediction off) is a flip: worse whatever the "
            "threshold, listed first, and the only thing `--gate verdict` exits 1 on.",
            *options,
            verdict,
        ),
        items=(
            _side_text("A (old)", result.a),
            _side_text("B (new)", result.b),
            f"{result.matched} runs matched, {result.compared} errors compared; "
            f"{len(result.worse)} worse ({len(result.flips)} with a verdict flip), "
            f"{len(result.better)} better; "
            f"{len(result.only_a)} runs only in A, {len(result.only_b)} only in B.",
        ),
    )


def _change_row(change: Change) -> tuple[str, ...]:
    verdicts = (
        change.old_verdict or "n/a",
        change.new_verdict or "n/a",
        ("flip: " + ", ".join(change.flipped)) if change.flip else "",
    )
    if change.observable is None:
        message = change.new.record.message or change.old.record.message
        return (
            run_label(change.old, change.new, "→"),
            change.old.record.spec.engine,
            versions_text(change, "→"),
            "status",
            change.old.record.status,
            change.new.record.status,
            " ".join(message.split()),
            *verdicts,
        )
    ratio = change.ratio
    return (
        run_label(change.old, change.new, "→"),
        change.old.record.spec.engine,
        versions_text(change, "→"),
        change.what,
        format_error(change.old_error),
        format_error(change.new_error),
        "" if ratio is None else f"×{ratio:.3g}",
        *verdicts,
    )


def _changes(result: SweepComparison, direction: str, title: str) -> Section:
    changes = [c for c in result.changes if c.direction == direction]
    if not changes:
        return Section(title, (f"Nothing {title.lower()} beyond the threshold.",))
    ordered = sorted(changes, key=lambda c: (c.flip, _size(c)), reverse=True)
    table = Table(
        f"{len(changes)} changes, verdict flips first, then largest first",
        (
            "run",
            "engine",
            "versions A → B",
            "what",
            "A",
            "B",
            "B / A or why",
            "verdict A",
            "verdict B",
            "flip",
        ),
        tuple(_change_row(c) for c in ordered),
    )
    return Section(
        title,
        (
            "Each row is one observable's error (or a run's status) of one matched run: "
            "A's, B's, and their ratio after both were raised to the floor; then A's and "
            "B's verdict (for a status change, the worst of the run's), and the observables "
            "whose verdict flipped from pass to fail.",
        ),
        tables=(table,),
    )


def _size(change: Change) -> float:
    """How large a change is, for sorting: a status change first, then the error ratio
    away from 1."""
    ratio = change.ratio
    if change.observable is None or ratio is None:
        return np.inf
    return max(ratio, 1 / ratio) if ratio > 0 else np.inf


@dataclass(frozen=True)
class _Versions:
    """What :func:`mechval.report.figures._png` writes in a figure's footer."""

    text: str

    def versions_text(self) -> str:
        return self.text


def _figures(result: SweepComparison) -> Section:
    by_scenario: dict[str, list] = {}
    for before, after in result.pairs:
        if before.record.status == OK and after.record.status == OK:
            by_scenario.setdefault(before.record.spec.scenario, []).append((before, after))
    directions = {
        (id(c.old), c.observable): c.direction for c in result.changes if c.observable is not None
    }
    footer = _Versions(
        "A "
        + ", ".join(f"{e} {v}" for e, v in result.a.versions().items())
        + "; B "
        + ", ".join(f"{e} {v}" for e, v in result.b.versions().items())
    )
    figures = []
    for scenario, pairs in by_scenario.items():
        figure = _scenario_figure(scenario, pairs, directions, result, footer)
        if figure is not None:
            figures.append(figure)
    return Section(
        "Old against new error",
        (
            "One panel per observable, one point per matched run where both ended ok: A's "
            "error across, B's up, on log axes. Points on the diagonal did not change; the "
            f"dotted lines are the ±{result.threshold:g} threshold. Red got worse, green "
            f"better, grey neither: within the threshold, or both errors at the floor (the "
            f"shaded square, where both count as the floor). Errors of 0 are drawn at "
            f"{SMALLEST_ERROR:g}.",
        ),
        figures=tuple(figures),
    )


def _scenario_figure(scenario, pairs, directions, result, footer) -> Figure | None:
    names = list(dict.fromkeys(name for before, _ in pairs for name in before.record.observables))
    panels = []
    for name in names:
        spec = observable_spec(scenario, name)
        points = [
            (
                error_for(spec, before.record.observables.get(name)),
                error_for(spec, after.record.observables.get(name)),
                directions.get((id(before), name)),
            )
            for before, after in pairs
        ]
        points = [p for p in points if p[0] is not None and p[1] is not None]
        if points:
            panels.append((name, points, floor_of(spec, result.floor)))
    if not panels:
        return None
    columns = min(3, len(panels))
    rows = -(-len(panels) // columns)
    figure = MplFigure(figsize=(3.6 * columns, 3.3 * rows + 0.3), layout="constrained")
    for index, (name, points, floor) in enumerate(panels):
        axis = figure.add_subplot(rows, columns, index + 1)
        old = np.array([max(p[0], SMALLEST_ERROR) for p in points])
        new = np.array([max(p[1], SMALLEST_ERROR) for p in points])
        finite = np.concatenate([old, new])
        finite = finite[np.isfinite(finite)]
        low, high = (finite.min() / 3, finite.max() * 3) if finite.size else (1e-17, 1)
        if high / low < 1e3:  # at least three decades, so that the threshold lines read
            middle = np.sqrt(low * high)
            low, high = middle / np.sqrt(1e3), middle * np.sqrt(1e3)
        line = np.array([low, high])
        if floor > low:  # where both errors count as the floor: no change is seen there
            corner = min(floor, high)
            axis.fill([low, corner, corner, low], [low, low, corner, corner], color="0.9", zorder=0)
        axis.plot(line, line, color="0.4", linewidth=0.8)
        for factor in (1 + result.threshold, 1 / (1 + result.threshold)):
            axis.plot(line, line * factor, color="0.6", linewidth=0.8, linestyle=":")
        for direction in (None, BETTER, WORSE):  # the changes drawn on top
            chosen = [i for i, p in enumerate(points) if p[2] == direction]
            if chosen:
                axis.scatter(old[chosen], new[chosen], s=14, color=COLOURS[direction], zorder=3)
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.set_xlim(low, high)
        axis.set_ylim(low, high)
        for which in (axis.xaxis, axis.yaxis):
            which.set_minor_formatter(NullFormatter())
        axis.set_title(name, fontsize=10)
        axis.set_xlabel("A's error", fontsize=9)
        axis.set_ylabel("B's error", fontsize=9)
    figure.suptitle(f"{scenario}: old (A) against new (B) error", fontsize=11)
    return Figure(
        f"compare-{scenario}.png",
        f"{scenario}: each observable's error in A (across) and in B (up), one point per "
        "matched ok run; red worse, green better beyond the threshold.",
        _png(figure, footer),
    )


def _one_sided(result: SweepComparison) -> Section:
    rows = [("A only", run_label(run), run.record.spec.engine) for run in result.only_a]
    rows += [("B only", run_label(run), run.record.spec.engine) for run in result.only_b]
    if not rows:
        return Section("Runs on one side only", ("Every run of each sweep has a match.",))
    return Section(
        "Runs on one side only",
        ("These runs have no match in the other sweep: they are listed, not counted.",),
        tables=(Table(f"{len(rows)} runs", ("side", "run", "engine"), tuple(rows)),),
    )
