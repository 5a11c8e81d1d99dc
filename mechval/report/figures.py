"""The report's figures, drawn with matplotlib's Agg canvas from stored runs only.

Figures are built as :class:`matplotlib.figure.Figure` objects, never through
pyplot, so that building a report changes no global matplotlib state (the CLI
runs it in-process). Every figure names the engine versions in a footer line.
"""

from __future__ import annotations

import io
import math
from typing import TYPE_CHECKING

import matplotlib
import numpy as np
import PIL.Image
from matplotlib.figure import Figure as MplFigure
from matplotlib.lines import Line2D

from mechval.analytic import pendulum as exact
from mechval.report.render import Figure
from mechval.report.suite import Case, OptionSet
from mechval.scenarios import SCENARIOS

if TYPE_CHECKING:
    from mechval.report.data import ReportData

DPI = 100
"""Resolution of every PNG."""

MARKERS = ("o", "s", "^", "v", "D", "P", "X", "*", "h", "<", ">")
SETTLE_TIME = 0.05
"""s: a maximal-coordinates constraint solver's start-up transient is over by then (the
tension figure quotes the largest residual after it as well)."""

REFERENCE_SLOPES = (1, 2, 4)
"""Orders drawn as grey guide lines on the convergence plots."""


COLOURS = tuple(c for i, c in enumerate(matplotlib.colormaps["tab10"].colors) if i != 7)
"""tab10 without its grey, which the reference and guide lines use."""


def _style(index: int, option_set: OptionSet) -> dict:
    """Colour, marker and line style of the ``index``-th option set, the same in every figure."""
    return {
        "color": COLOURS[index % len(COLOURS)],
        "marker": MARKERS[index % len(MARKERS)],
        "linestyle": "--" if option_set.engine == "textbook" else "-",
    }


FOOTER_INCHES = 0.25
"""Height kept free at the bottom of every figure for the engine versions."""


def _png(figure: MplFigure, data: ReportData) -> bytes:
    """The figure with the engine versions as a footer, as PNG bytes."""
    footer = FOOTER_INCHES / figure.get_figheight()
    figure.get_layout_engine().set(rect=(0, footer, 1, 1 - footer))
    figure.text(
        0.5,
        0.004,
        f"engine versions: {data.versions_text()}",
        ha="center",
        va="bottom",
        fontsize=8,
        color="0.35",
    )
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI)
    # A 256-colour palette keeps line plots visually identical at a third of the size,
    # which keeps the self-contained HTML (base64 PNGs) small enough to commit.
    with PIL.Image.open(io.BytesIO(buffer.getvalue())) as image:
        palette = image.convert("RGB").quantize(colors=256, method=PIL.Image.Quantize.MEDIANCUT)
        compact = io.BytesIO()
        palette.save(compact, format="png", optimize=True)
    return compact.getvalue()


def _superscript(number: int) -> str:
    return str(number).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))


def _plot_scaled(axis, times, values, label: str, **style) -> None:
    """Plot ``values`` divided by a power of ten named in the y label.

    matplotlib's own offset text sits where the panel title is; a ×10ⁿ in the
    label cannot collide with anything.
    """
    peak = float(np.max(np.abs(values))) if len(values) else 0.0
    exponent = math.floor(math.log10(peak)) if peak > 0 else 0
    if -2 <= exponent <= 2:
        exponent = 0
    axis.plot(*_envelope(times, values / 10.0**exponent), **style)
    axis.set_ylabel(label if exponent == 0 else f"{label}  [×10{_superscript(exponent)}]")


PLOT_POINTS = 2000
"""Most points a time series is drawn with; more cannot be seen at these sizes."""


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
    low, high = np.argmin(v, axis=1), np.argmax(v, axis=1)
    first, second = np.minimum(low, high), np.maximum(low, high)
    thinned_t = np.column_stack([t[rows, first], t[rows, second]]).ravel()
    thinned_v = np.column_stack([v[rows, first], v[rows, second]]).ravel()
    return thinned_t, thinned_v


def _styles(data: ReportData) -> list[tuple[OptionSet, dict]]:
    return [(s, _style(i, s)) for i, s in enumerate(data.suite.option_sets) if data.runs_of(s)]


def period_figure(data: ReportData) -> Figure:
    """Period against amplitude: exact curve with measured points; relative error on log y."""
    suite = data.suite
    figure = MplFigure(figsize=(11, 8.6), layout="constrained")
    figure.get_layout_engine().set(h_pad=0.12)
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(1, 1))
    grid = np.linspace(0.005, 3.135, 800)
    physics = suite.figure_case.params
    length, g = physics["length"], physics["g"]
    top.plot(
        grid,
        exact.period(grid, length=length, g=g),
        color="black",
        linewidth=1.6,
        label="exact T(θ0) = 4√(l/g) K(sin²(θ0/2))",
    )
    top.axhline(
        2 * math.pi * math.sqrt(length / g),
        color="0.5",
        linestyle=":",
        label="small-angle 2π√(l/g)",
    )
    smallest = np.inf
    for option_set, style in _styles(data):
        amplitudes, periods, errors = [], [], []
        for theta0 in suite.amplitudes:
            run = data.run(option_set, Case(theta0), suite.amplitude_dt)
            if run is None or run.record.status != "ok":
                continue
            period = run.record.observables.get("period")
            if period is None or period.measured is None:
                continue
            amplitudes.append(theta0)
            periods.append(period.measured)
            errors.append(max(period.rel_error, 1e-17))
        if not amplitudes:
            continue
        smallest = min(smallest, min(errors))
        top.plot(
            amplitudes,
            periods,
            linestyle="none",
            marker=style["marker"],
            markerfacecolor="none",
            markeredgecolor=style["color"],
            markersize=8,
            label=option_set.label,
        )
        bottom.plot(amplitudes, errors, **style, markersize=6, label=option_set.label)
    top.set_ylabel("period T (s)")
    top.set_title(
        f"Pendulum period against amplitude (l = {length:g} m, g = {g:g} m/s², "
        f"dt = {suite.amplitude_dt:g} s, {suite.duration:g} s runs)"
    )
    top.legend(fontsize=8.5, ncols=2, loc="upper left")
    top.grid(alpha=0.3)
    bottom.set_yscale("log")
    bottom.set_xlabel("amplitude θ0 (rad)")
    bottom.set_ylabel("relative period error |T − T_exact| / T_exact")
    bottom.set_title("Relative period error (reference includes each model's bob inertia ρ)")
    bottom.grid(alpha=0.3, which="both")
    bottom.legend(fontsize=8.5, ncols=3, loc="upper left")
    if math.isfinite(smallest):
        low, high = bottom.get_ylim()
        bottom.set_ylim(low, high * 1e3)  # room for the legend above the data
    bottom.set_xlim(0, math.pi)
    return Figure(
        "period_vs_amplitude.png",
        "Top: exact period (black) and each option set's measured period at "
        f"dt = {suite.amplitude_dt:g} s. Bottom: relative error on a log axis; textbook "
        f"methods dashed. Engine versions: {data.versions_text()}.",
        _png(figure, data),
    )


def convergence_figure(data: ReportData, case: Case, filename: str) -> Figure:
    """Error against dt, log-log, for period and phase of ``case``, fitted orders in legends."""
    suite = data.suite
    scenario = SCENARIOS["pendulum"]
    floors = {spec.name: spec.convergence_floor for spec in scenario.observables}
    figure = MplFigure(figsize=(13, 7.6), layout="constrained")
    axes = figure.subplots(1, 2)
    units = {"period": "s", "phase": "rad"}
    titles = {"period": "period error |T − T_exact|", "phase": "phase error |θ(t_end) − θ_exact|"}
    for axis, observable in zip(axes, ("period", "phase"), strict=True):
        handles = []
        at_largest = []
        for option_set, style in _styles(data):
            dts, errors = [], []
            for dt in suite.dts:
                run = data.run(option_set, case, dt)
                if run is None or run.record.status != "ok":
                    continue
                value = run.record.observables.get(observable)
                if value is None or value.abs_error is None or not value.abs_error > 0:
                    continue
                dts.append(dt)
                errors.append(value.abs_error)
            if not dts:
                continue
            if dts[0] == max(suite.dts):
                at_largest.append(errors[0])
            fit = data.fit(option_set, case, observable)
            label = f"{option_set.label}: {_order_text(fit)}"
            (line,) = axis.loglog(dts, errors, **style, markersize=6, label=label)
            handles.append(line)
            below = [(dt, e) for dt, e in zip(dts, errors, strict=True) if e <= floors[observable]]
            if below:  # hollow: under the round-off floor, left out of the fit
                axis.loglog(
                    *zip(*below, strict=True),
                    linestyle="none",
                    marker=style["marker"],
                    markersize=6,
                    markerfacecolor="white",
                    markeredgecolor=style["color"],
                )
        dt_range = np.array([min(suite.dts), max(suite.dts)])
        if at_largest:
            anchor = math.exp(np.mean(np.log(at_largest)))
            for order in REFERENCE_SLOPES:
                guide = anchor * (dt_range / dt_range[1]) ** order
                axis.loglog(dt_range, guide, color="0.55", linewidth=1, linestyle=(0, (4, 3)))
                axis.annotate(
                    f"∝ dt{_superscript(order)}",
                    (dt_range[0], guide[0]),
                    xytext=(-4, 0),
                    textcoords="offset points",
                    ha="right",
                    va="center",
                    fontsize=9,
                    color="0.35",
                )
        floor = floors[observable]
        axis.axhline(floor, color="0.3", linestyle=":", linewidth=1)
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
                label=f"round-off floor {floor:g} (hollow: not fitted)",
            )
        )
        axis.set_xlim(dt_range[0] / 2.2, dt_range[1] * 1.3)
        axis.set_xlabel("time step dt (s)")
        axis.set_ylabel(f"{titles[observable]} ({units[observable]})")
        axis.set_title(f"{observable}: {case.label}, {suite.duration:g} s runs")
        axis.grid(alpha=0.3, which="both")
        axis.legend(
            handles=handles,
            fontsize=8,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.1),
            ncols=2,
            title="option set: fitted order p ± stderr (points)",
            title_fontsize=8,
        )
    figure.suptitle(f"Convergence in dt: {case.label}", fontsize=13)
    return Figure(
        filename,
        f"Error against time step on log-log axes for {case.label}: period (left) and phase "
        "(right). The slope of a line is the observed order of convergence; the legend gives "
        "the fitted order from the store with its standard error and the number of points "
        "above the round-off floor. Grey dashed guides have slopes 1, 2 and 4. "
        f"Engine versions: {data.versions_text()}.",
        _png(figure, data),
    )


def _order_text(fit) -> str:
    if fit is None:
        return "not fitted (< 3 points above floor)"
    stderr = "" if fit.order_stderr is None else f" ± {fit.order_stderr:.2f}"
    return f"p = {fit.order:.2f}{stderr} ({fit.n_points})"


def _kept(data: ReportData) -> list[tuple[OptionSet, dict, object, object]]:
    """(option set, style, stored run, trajectory) of each figure-case run with a trajectory."""
    suite = data.suite
    kept = []
    for option_set, style in _styles(data):
        run = data.run(option_set, suite.figure_case, suite.amplitude_dt)
        if run is not None and run.id in data.trajectories:
            kept.append((option_set, style, run, data.trajectories[run.id]))
    return kept


def energy_figure(data: ReportData) -> Figure:
    """(E(t) − E0)/(m g l) per option set, each on its own linear axis."""
    scenario = SCENARIOS["pendulum"]
    kept = _kept(data)
    columns = 3
    rows = max(1, math.ceil(len(kept) / columns))
    figure = MplFigure(figsize=(13, 3.0 * rows + 0.9), layout="constrained")
    axes = np.atleast_1d(figure.subplots(rows, columns, sharex=True, squeeze=False)).ravel()
    for axis, (option_set, style, run, trajectory) in zip(axes, kept, strict=False):
        params = scenario.make_params(run.record.spec.params)
        scale = scenario.energy_scale(params)
        energy = scenario.energy(params, trajectory) / scale
        change = energy - energy[0]
        axis.axhline(0, color="0.6", linewidth=0.6)
        _plot_scaled(
            axis, trajectory.times, change, "(E − E0)/(m g l)", color=style["color"], linewidth=1
        )
        peak = float(np.max(np.abs(change)))
        axis.set_title(f"{option_set.label}\nmax |E − E0|/(m g l) = {peak:.2e}", fontsize=10)
        axis.grid(alpha=0.3)
    for axis in axes[len(kept) :]:
        axis.set_visible(False)
    for axis in axes[: len(kept)][-columns:]:
        axis.set_xlabel("time t (s)")
        axis.tick_params(labelbottom=True)
    case = data.suite.figure_case
    figure.suptitle(
        f"Energy error over time, {case.label}, dt = {data.suite.amplitude_dt:g} s "
        "(each panel has its own y scale: mind the ×10ⁿ in its label)",
        fontsize=13,
    )
    return Figure(
        "energy_vs_time.png",
        f"Change of total energy (E(t) − E0)/(m g l) along each option set's trajectory for "
        f"{case.label} at dt = {data.suite.amplitude_dt:g} s. Each panel has its own linear "
        "y scale (mind the ×10ⁿ factor in its label); the panel title gives the "
        f"largest excursion. Engine versions: {data.versions_text()}.",
        _png(figure, data),
    )


def drift_figure(data: ReportData) -> Figure:
    """Largest energy excursion per option set and case: one row each, log x axis."""
    suite = data.suite
    cases = list(dict.fromkeys((*suite.table_cases, suite.figure_case)))
    styles = _styles(data)
    figure = MplFigure(figsize=(11, 0.42 * len(styles) + 2.0), layout="constrained")
    axis = figure.subplots()
    case_colours = matplotlib.colormaps["Dark2"].colors
    case_markers = ("o", "s", "D", "^", "v")
    spread = 0.5 / max(1, len(cases) - 1)
    for j, case in enumerate(cases):
        rows, values = [], []
        for i, (option_set, _) in enumerate(styles):
            run = data.run(option_set, case, suite.amplitude_dt)
            if run is None or run.record.status != "ok":
                continue
            drift = run.record.observables.get("energy_drift")
            if drift is None or drift.measured is None:
                continue
            rows.append(i + (j - (len(cases) - 1) / 2) * spread)
            values.append(max(drift.measured, 1e-17))
        axis.plot(
            values,
            rows,
            linestyle="none",
            marker=case_markers[j % len(case_markers)],
            markersize=7,
            color=case_colours[j % len(case_colours)],
            label=case.label,
        )
    for i in range(len(styles)):
        axis.axhline(i, color="0.85", linewidth=0.6, zorder=0)
    axis.set_xscale("log")
    axis.set_yticks(range(len(styles)), [option_set.label for option_set, _ in styles])
    axis.set_ylim(len(styles) - 0.5, -0.5)
    axis.set_xlabel("energy drift max |E(t) − E0| / (m g l)  (dimensionless, log scale)")
    axis.set_title(
        f"Largest energy excursion per option set, dt = {suite.amplitude_dt:g} s, "
        f"{suite.duration:g} s runs"
    )
    axis.grid(alpha=0.3, axis="x", which="major")
    figure.legend(fontsize=9, loc="outside right center")
    return Figure(
        "energy_drift.png",
        "Energy drift observable (from the store) per option set and case on a log axis: "
        "one decade is a factor of ten. "
        f"Engine versions: {data.versions_text()}.",
        _png(figure, data),
    )


def tension_figure(data: ReportData) -> Figure | None:
    """Engine T/(m g) against the exact tension at its own state and along the exact motion."""
    scenario = SCENARIOS["pendulum"]
    kept = [item for item in _kept(data) if item[3].has("tension")]
    if not kept:
        return None
    figure = MplFigure(figsize=(13, 2.7 * len(kept) + 1.0), layout="constrained")
    axes = figure.subplots(len(kept), 2, squeeze=False, width_ratios=(1.25, 1))
    for (left, right), (option_set, style, run, trajectory) in zip(axes, kept, strict=True):
        params = scenario.make_params(run.record.spec.params)
        rho = trajectory.model_info.get("inertia_ratio", 0.0)
        reference = scenario.motion(params, rho)
        times = trajectory.times
        window = times <= min(times[-1], 2.25 * reference.period)
        tension = trajectory["tension"] / (params.mass * params.g)
        own_state = params.length * trajectory["theta_dot"] ** 2 / params.g + np.cos(
            trajectory["theta"]
        )
        along_exact = reference.tension_over_weight(times[window])
        left.plot(times[window], tension[window], color=style["color"], linewidth=1.6)
        left.plot(times[window], own_state[window], color="black", linewidth=0.9, linestyle="--")
        left.plot(times[window], along_exact, color="0.55", linewidth=0.9, linestyle=":")
        left.set_ylabel("T / (m g)")
        left.set_title(f"{option_set.label}: tension, first {times[window][-1]:.1f} s", fontsize=10)
        left.grid(alpha=0.3)
        residual = tension - own_state
        right.axhline(0, color="0.6", linewidth=0.6)
        _plot_scaled(
            right, times, residual, "(T − T_own)/(m g)", color=style["color"], linewidth=0.8
        )
        peak = float(np.max(np.abs(residual)))
        settle = int(np.searchsorted(times, SETTLE_TIME))
        later = float(np.max(np.abs(residual[settle:]))) if len(residual) > settle else peak
        first_step = f"\n({later:.2e} after t = {SETTLE_TIME:g} s)" if later < peak / 3 else ""
        right.set_title(
            f"{option_set.label}: engine − exact at own state, max {peak:.2e}{first_step}",
            fontsize=10,
        )
        right.grid(alpha=0.3)
    axes[-1][0].set_xlabel("time t (s)")
    axes[-1][1].set_xlabel("time t (s)")
    first = axes[0][0]
    low, high = first.get_ylim()
    first.set_ylim(low, high + 0.3 * (high - low))  # headroom for the legend
    first.legend(
        handles=[
            Line2D([], [], color="0.2", linewidth=1.6, label="engine"),
            Line2D([], [], color="black", linestyle="--", label="exact at engine's own state"),
            Line2D([], [], color="0.55", linestyle=":", label="exact solution T(t)"),
        ],
        fontsize=8,
        loc="upper center",
        ncols=3,
    )
    case = data.suite.figure_case
    figure.suptitle(f"Rod tension, {case.label}, dt = {data.suite.amplitude_dt:g} s", fontsize=13)
    return Figure(
        "tension_vs_time.png",
        "Left: the engine's rod tension T/(m g) (colour), the exact tension "
        "m(l θ̇² + g cos θ)/(m g) at the engine's own state (black dashed) and the exact "
        "solution's tension over time (grey dotted). Right: engine minus own-state exact, "
        f"over the whole run. Engine versions: {data.versions_text()}.",
        _png(figure, data),
    )
