"""A lesson on integrator error, computed from real mechval runs of the pendulum (and, for
10⁴ periods and the stability limits, the four updates written out in plain Python on the
linear oscillator, where each is a linear map whose determinant and eigenvalues are computed).

Each part of the lesson is a study (a dataclass of measured data, computed by one
function from runs through :func:`mechval.runner.execute`), a drawing of it (a
matplotlib figure, never through pyplot) and a caption whose every number is taken
from the study. ``mechval teach`` writes the parts as a report page (HTML, Markdown,
PNGs); :func:`notebook` writes the same parts, with the same prose, as a Jupyter
notebook that calls these functions (docs/integrator_error.ipynb).

Units: g = l = 1 (and m = 1), so that the pendulum's energy is H = p²/2 − cos q with
q = θ and p = θ̇, its small-swing angular frequency is 1 rad/s and the period of
small swings is 2π s.
"""

from __future__ import annotations

import inspect
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure as MplFigure
from matplotlib.ticker import NullFormatter

from mechval import __version__
from mechval.analytic import pendulum as exact
from mechval.engines import ENGINES
from mechval.engines.textbook import METHODS
from mechval.report.figures import compact_png
from mechval.report.render import Figure, Section, Table, markdown_cell, write_report
from mechval.runner import OK, RunRecord, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.sweep import fit_orders

UNITS = {"length": 1.0, "mass": 1.0, "g": 1.0}
"""g = l = m = 1: H = p²/2 − cos q, small swings at 1 rad/s."""

NAMES = {
    "explicit_euler": "explicit Euler",
    "symplectic_euler": "symplectic Euler",
    "velocity_verlet": "velocity Verlet",
    "rk4": "RK4",
}
COLOURS = {
    "explicit_euler": "tab:red",
    "symplectic_euler": "tab:blue",
    "velocity_verlet": "tab:green",
    "rk4": "tab:purple",
}
TEXTBOOK_ORDER = {"explicit_euler": 1, "symplectic_euler": 1, "velocity_verlet": 2, "rk4": 4}
"""The orders the textbooks state (the theory the measured slopes are read against)."""

EXACT_ZERO = 1e-17
"""Where a log axis draws a difference that is exactly zero (bit for bit)."""


def run(engine: str, dt: float, duration: float, theta0: float, omega0: float = 0.0, **options):
    """One pendulum run in units g = l = 1, its trajectory kept; RuntimeError unless ok."""
    spec = make_spec(
        "pendulum",
        engine,
        dt=dt,
        duration=duration,
        params={**UNITS, "theta0": theta0, "omega0": omega0},
        options=options,
    )
    record = execute(spec, keep_trajectory=True)
    if record.status != OK:
        raise RuntimeError(f"{engine} {options} at dt = {dt}: {record.status}: {record.message}")
    return record


def textbook(method: str, dt: float, duration: float, theta0: float, omega0: float = 0.0):
    """One run of a textbook integrator."""
    return run("textbook", dt, duration, theta0, omega0, method=method)


def exact_period(theta0: float) -> float:
    """The exact period from rest at ``theta0``, 4 K(k) in these units, s."""
    return float(exact.period(theta0, length=UNITS["length"], g=UNITS["g"]))


def whole_steps(duration: float, dt: float) -> float:
    """``duration`` rounded up to a whole number of steps of ``dt`` (one that is already
    whole, to rounding, stays as it is)."""
    return dt * math.ceil(duration / dt - 1e-9)


def energy(theta, theta_dot) -> np.ndarray:
    """H = p²/2 − cos q, in units of m g l."""
    return 0.5 * np.asarray(theta_dot) ** 2 - np.cos(theta)


def modified_energy(theta, theta_dot, h: float) -> np.ndarray:
    """H̃ = H − (h/2) p sin q: what symplectic Euler (kick, then drift) conserves to O(h²).

    Derivation: with p' = p − h sin q, q' = q + h p', Taylor expansion gives
    H(q', p') − H(q, p) = (h²/2)(p² cos q − sin² q) + O(h³), and for C = p sin q,
    C(q', p') − C(q, p) = h (p² cos q − sin² q) + O(h²). So H − (h/2) C changes by
    O(h³) per step: over a bounded time, and (by backward error analysis) for
    exponentially long times, it stays within O(h²) of its start.
    """
    p = np.asarray(theta_dot)
    return energy(theta, p) - 0.5 * h * p * np.sin(theta)


def fitted_slope(dts, values) -> float:
    """Least-squares slope of log(values) against log(dts)."""
    return float(np.polyfit(np.log(dts), np.log(values), 1)[0])


def png(figure: MplFigure) -> bytes:
    """The figure as PNG bytes, with mechval's and the engines' versions added as a footer."""
    versions = ", ".join(
        f"{ENGINES[name].distribution} {ENGINES[name].version()}"
        for name in ("mujoco", "bullet", "pymunk")
    )
    figure.text(
        0.5,
        0.005,
        f"mechval {__version__}; {versions}",
        ha="center",
        va="bottom",
        fontsize=7,
        color="0.4",
    )
    return compact_png(figure)


def _label_steps(axis, dts) -> None:
    """Ticks at the steps used, labelled plainly (log axes crowd their own labels)."""
    axis.set_xticks(dts, [f"{dt:g}" for dt in dts])
    axis.xaxis.set_minor_formatter(NullFormatter())
    axis.set_xlabel("step h, s")


def _figure(width: float, height: float, columns: int = 1, rows: int = 1, top: float = 0.92):
    """A figure of ``rows`` × ``columns`` axes with fixed margins: constrained layout
    measures every label's extent and took most of the lesson's build time."""
    figure = MplFigure(figsize=(width, height))
    axes = figure.subplots(rows, columns, squeeze=False)
    figure.subplots_adjust(
        left=0.95 / width,
        right=1 - 0.2 / width,
        bottom=0.75 / height,
        top=top,
        wspace=0.25,
        hspace=0.35,
    )
    return figure, axes


# --- 1. local and global error: the orders -------------------------------------------------


@dataclass(frozen=True)
class OrderStudy:
    """Errors of the four methods against the step h: one step, and a fixed time."""

    local_start: tuple[float, float]
    """(θ, θ̇) the single step starts from, on an exact trajectory (rad, rad/s)."""
    local_dts: tuple[float, ...]
    """Steps h of the one-step runs, s."""
    local_errors: dict[str, np.ndarray]
    """|θ₁ − θ(h)| after one step, per method, rad."""
    local_orders: dict[str, float]
    """Slope of the local error against h from mechval.sweep.fit_orders, per method."""
    local_signed: dict[str, np.ndarray]
    """θ₁ − θ(h) after one step, signed, per method, rad."""
    global_time: float
    """The fixed time T at which the global error is read, s."""
    global_dts: tuple[float, ...]
    """Steps h of the runs to T, s."""
    global_errors: dict[str, np.ndarray]
    """|θ(T) − θ_exact(T)| per method, rad."""
    global_fitted: dict[str, np.ndarray]
    """Which global points the fit used (above the round-off floor and below the phase's
    saturation ceiling, as fit_orders takes them), per method."""
    global_orders: dict[str, float]
    """Slope of the global error against h from fit_orders, per method."""
    floor: float
    """Round-off floor of the phase observable, rad: errors below it are not fitted."""
    speed_at_t: float
    """|θ̇_exact(T)|, rad/s: a phase error shows fully where the bob moves fast."""


def _phase_errors(records: list[RunRecord]) -> tuple[np.ndarray, float]:
    """The phase errors of ``records`` and the one fitted order of the phase."""
    errors = np.array([record.observables["phase"].abs_error for record in records])
    (fit,) = [fit for fit in fit_orders(records) if fit.observable == "phase"]
    return errors, fit.order


def order_study(
    local_dts=(0.2, 0.1, 0.05, 0.025),
    global_dts=(0.04, 0.02, 0.01, 0.005, 0.0025),
    global_time=8.0,
    theta0=1.0,
) -> OrderStudy:
    """Local error from one step, global error at ``global_time`` from rest at ``theta0``.

    The single step starts at (2, 0.5), a generic state: from rest the first step of
    Verlet and RK4 is one order better than their rule, because θ̇ = 0 kills the leading
    term. T = 8 s is about 1.2 periods, when the bob is near the bottom and fast.
    """
    local_start = (2.0, 0.5)
    phase = SCENARIOS["pendulum"].observable("phase")
    floor, ceiling = phase.convergence_floor, phase.convergence_ceiling or math.inf
    local_errors, local_orders, global_errors, global_orders, fitted = {}, {}, {}, {}, {}
    local_signed = {}
    for method in METHODS:
        one_step = [textbook(method, dt, dt, *local_start) for dt in local_dts]
        local_errors[method], local_orders[method] = _phase_errors(one_step)
        local_signed[method] = np.array(
            [r.observables["phase"].measured - r.observables["phase"].reference for r in one_step]
        )
        to_t = [textbook(method, dt, global_time, theta0) for dt in global_dts]
        global_errors[method], global_orders[method] = _phase_errors(to_t)
        fitted[method] = (global_errors[method] > floor) & (global_errors[method] < ceiling)
    reference = exact.motion(theta0, length=UNITS["length"], g=UNITS["g"])
    return OrderStudy(
        local_start=local_start,
        local_dts=tuple(local_dts),
        local_errors=local_errors,
        local_orders=local_orders,
        local_signed=local_signed,
        global_time=global_time,
        global_dts=tuple(global_dts),
        global_errors=global_errors,
        global_fitted=fitted,
        global_orders=global_orders,
        floor=floor,
        speed_at_t=abs(float(reference.theta_dot(global_time))),
    )


SUPERSCRIPTS = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")


def _slope_guides(axis, dts, errors, slope_of) -> None:
    """A grey dotted line C hⁿ for each textbook slope n, a factor 4 below the largest-h
    point of the first method with that slope, labelled hⁿ at its right end."""
    dts = np.asarray(dts)
    done = set()
    for method in METHODS:
        n = slope_of(method)
        if n in done:
            continue
        done.add(n)
        start = errors[method][0] / 4
        guide = start * (dts / dts[0]) ** n
        axis.loglog(dts, guide, color="0.55", linestyle=":", linewidth=1)
        label = f"h{str(n).translate(SUPERSCRIPTS)}"
        axis.annotate(label, (dts[0], start), fontsize=8, color="0.4",
                      xytext=(3, -3), textcoords="offset points", va="top")  # fmt: skip


def draw_orders(study: OrderStudy) -> MplFigure:
    """Local (left) and global (right) error against h, log-log, fitted slopes in the legend."""
    figure, axes = _figure(11, 4.6, columns=2)
    left, right = axes[0]
    for method in METHODS:
        style = {"color": COLOURS[method], "marker": "o"}
        # Explicit and symplectic Euler's local errors are equal in size (opposite in sign):
        # explicit Euler is drawn dashed with large hollow squares so both stay visible.
        local_style = (
            {"color": COLOURS[method], "marker": "s", "markersize": 10, "linestyle": "--",
             "markerfacecolor": "none", "linewidth": 2.5}
            if method == "explicit_euler"
            else style
        )  # fmt: skip
        left.loglog(
            study.local_dts,
            study.local_errors[method],
            label=f"{NAMES[method]}: slope {study.local_orders[method]:.2f}",
            **local_style,
        )
        used = study.global_fitted[method]
        dts = np.array(study.global_dts)
        right.loglog(
            dts[used],
            study.global_errors[method][used],
            label=f"{NAMES[method]}: slope {study.global_orders[method]:.2f}",
            **style,
        )
        if not used.all():
            right.loglog(
                dts[~used],
                study.global_errors[method][~used],
                linestyle="none",
                marker="o",
                markerfacecolor="none",
                color=COLOURS[method],
            )
    _slope_guides(left, study.local_dts, study.local_errors, lambda m: TEXTBOOK_ORDER[m] + 1)
    _slope_guides(right, study.global_dts, study.global_errors, lambda m: TEXTBOOK_ORDER[m])
    right.axhline(study.floor, color="0.6", linestyle=":", label="round-off floor (not fitted)")
    right.set_ylim(bottom=study.floor / 30)  # room for the legend below the lines
    q, p = study.local_start
    left.set_title(f"local error: one step from (θ, θ̇) = ({q:g}, {p:g})")
    right.set_title(f"global error at t = {study.global_time:g} s, from rest at θ0 = 1")
    left.set_ylabel("|θ₁ − θ(h)|, rad")
    right.set_ylabel("|θ(T) − θ_exact(T)|, rad")
    for axis, dts in ((left, study.local_dts), (right, study.global_dts)):
        _label_steps(axis, dts)
        axis.grid(True, which="major", alpha=0.3)
        axis.legend(fontsize=8, loc="lower right")
    return figure


def orders_caption(study: OrderStudy) -> str:
    """What to see in :func:`draw_orders`, with the measured slopes."""
    local = ", ".join(f"{NAMES[m]} {study.local_orders[m]:.2f}" for m in METHODS)
    global_ = ", ".join(f"{NAMES[m]} {study.global_orders[m]:.2f}" for m in METHODS)
    signed, h = study.local_signed, study.local_dts[-1]
    ratio = signed["explicit_euler"][-1] / signed["symplectic_euler"][-1]
    half = 0.5 * h * h * math.sin(study.local_start[0])
    leading = {m: signed[m][-1] / half for m in ("explicit_euler", "symplectic_euler")}
    return (
        f"On log-log axes an error C hⁿ is a straight line of slope n. Left, the error of a "
        f"single step: slopes {local}, that is p + 1 for methods of order p. "
        f"Explicit Euler's line (dashed, hollow squares) lies on symplectic Euler's: their "
        f"one-step errors are equal and opposite, explicit Euler's {ratio:.4f} times "
        f"symplectic Euler's at h = {study.local_dts[-1]:g}. The exact step is θ(h) = θ + hθ̇ − "
        f"(h²/2) sin θ + O(h³); explicit Euler keeps θ + hθ̇ and symplectic Euler, whose drift "
        f"uses the kicked velocity, θ + hθ̇ − h² sin θ, so they err by ±(h²/2) sin θ "
        f"(measured over (h²/2) sin θ at that h: {leading['explicit_euler']:+.4f} and "
        f"{leading['symplectic_euler']:+.4f}). Dotted grey: guides of slope p + 1 (left) and p "
        f"(right). Right, the error "
        f"at t = {study.global_time:g} s, after {study.global_time / study.global_dts[-1]:.0f} "
        f"steps at the smallest h: slopes {global_}, the orders p = 1, 1, 2, 4. About T/h "
        f"local errors add up, so the global error is one power of h larger than the local "
        f"one."
        + (
            f" Hollow points are below the round-off floor ({study.floor:g} rad) and are not "
            f"fitted."
            if not all(used.all() for used in study.global_fitted.values())
            else ""
        )
    )


TARGET = 1e-6
"""The global error (rad) at which the work-precision caption compares the methods' cost."""


def evaluations(study: OrderStudy, method: str) -> np.ndarray:
    """Force evaluations of each run to T: steps × evaluations per step (RK4 four)."""
    steps = np.round(study.global_time / np.array(study.global_dts))
    return steps * EVALUATIONS[method]


def cost_of(study: OrderStudy, method: str, target: float = TARGET) -> float:
    """Evaluations needed for a global error ``target``, on the straight line fitted through
    the method's fitted points (log error against log evaluations)."""
    used = study.global_fitted[method]
    x, y = np.log(evaluations(study, method)[used]), np.log(study.global_errors[method][used])
    slope, intercept = np.polyfit(x, y, 1)
    return float(math.exp((math.log(target) - intercept) / slope))


def draw_work_precision(study: OrderStudy) -> MplFigure:
    """Global error at T against force evaluations, log-log."""
    figure, axes = _figure(9, 4.6)
    axis = axes[0][0]
    for method in METHODS:
        used = study.global_fitted[method]
        axis.loglog(
            evaluations(study, method)[used],
            study.global_errors[method][used],
            color=COLOURS[method],
            marker="o",
            label=f"{NAMES[method]} ({EVALUATIONS[method]} per step)",
        )
    axis.axhline(TARGET, color="0.5", linestyle=":", label=f"error {TARGET:g} rad")
    axis.set_xlabel("force evaluations to t = T")
    axis.set_ylabel("|θ(T) − θ_exact(T)|, rad")
    axis.set_title(f"work against precision at t = {study.global_time:g} s, from rest at θ0 = 1")
    axis.legend(fontsize=8, loc="lower left")
    axis.grid(True, which="major", alpha=0.3)
    return figure


def work_precision_caption(study: OrderStudy) -> str:
    """What to see in :func:`draw_work_precision`, with the costs read off the fits."""
    costs = {m: cost_of(study, m) for m in METHODS}
    run = {m: study.global_errors[m][study.global_fitted[m]] for m in METHODS}
    listed = ", ".join(
        f"{NAMES[m]} {costs[m]:.2g}"
        + ("" if run[m].min() <= TARGET <= run[m].max() else " (extrapolated)")
        for m in METHODS
    )
    n = evaluations(study, "velocity_verlet")[-2]
    at_n = {m: study.global_errors[m][list(evaluations(study, m)).index(n)] for m in METHODS
            if n in evaluations(study, m)}  # fmt: skip
    return (
        f"The same runs as the right of the figure above, against their cost in force "
        f"evaluations: one per step for the Eulers and Verlet, four for RK4. The lines have "
        f"slope −p again, so the gap between orders widens as the accuracy asked for grows. "
        f"To reach a global error of {TARGET:g} rad at t = {study.global_time:g} s, read off "
        f"each fitted line: {listed} evaluations. With the same {n:.0f} evaluations RK4's "
        f"error is {at_n['rk4']:.2g} rad against Verlet's {at_n['velocity_verlet']:.2g}, "
        f"{at_n['velocity_verlet'] / at_n['rk4']:.0f} times smaller at the same cost (RK4 "
        f"taking a quarter as many steps)."
    )


# --- 2. energy: growth, bounded oscillation, the modified energy ---------------------------


@dataclass(frozen=True)
class EnergyStudy:
    """E(t) of explicit and symplectic Euler at one h, H̃(t), and their ranges against h."""

    h: float
    """Step of the time series, s."""
    theta0: float
    """Start, from rest, rad."""
    times: np.ndarray
    """Sample times, s."""
    explicit_energy: np.ndarray
    """E(t) of explicit Euler, m g l."""
    symplectic_energy: np.ndarray
    """E(t) of symplectic Euler, m g l."""
    symplectic_modified: np.ndarray
    """H̃(t) = H − (h/2) p sin q of symplectic Euler, m g l."""
    explicit_cycle_energy: np.ndarray
    """Explicit Euler's mean E over each whole swing (between upward crossings of θ = 0)."""
    symplectic_cycle_energy: np.ndarray
    """Symplectic Euler's mean E over each whole swing."""
    periods: float
    """How many exact periods the run lasts."""
    dts: tuple[float, ...]
    """Steps of the range study, s."""
    energy_ranges: np.ndarray
    """max E − min E of symplectic Euler over the run, per h."""
    modified_ranges: np.ndarray
    """max H̃ − min H̃ over the run, per h."""
    energy_slope: float
    """Fitted slope of energy_ranges against h (1 expected)."""
    modified_slope: float
    """Fitted slope of modified_ranges against h (2 expected)."""


def _spread(values: np.ndarray) -> float:
    return float(np.max(values) - np.min(values))


def swing_means(theta, values) -> np.ndarray:
    """Mean of ``values`` over each whole swing (between upward crossings of θ = 0)."""
    ups = np.flatnonzero((theta[:-1] < 0) & (theta[1:] >= 0)) + 1
    return np.array([np.mean(values[a:b]) for a, b in zip(ups[:-1], ups[1:], strict=True)])


def energy_study(h=0.02, theta0=1.0, periods=8, dts=(0.1, 0.05, 0.025, 0.0125)) -> EnergyStudy:
    """Both Euler methods from rest at ``theta0`` for ``periods`` exact periods."""
    duration = whole_steps(periods * exact_period(theta0), h)
    explicit = textbook("explicit_euler", h, duration, theta0).trajectory
    symplectic = textbook("symplectic_euler", h, duration, theta0).trajectory
    explicit_energy = energy(explicit["theta"], explicit["theta_dot"])
    energy_ranges, modified_ranges = [], []
    for dt in dts:
        trajectory = textbook("symplectic_euler", dt, whole_steps(duration, dt), theta0).trajectory
        q, p = trajectory["theta"], trajectory["theta_dot"]
        energy_ranges.append(_spread(energy(q, p)))
        modified_ranges.append(_spread(modified_energy(q, p, dt)))
    q, p = symplectic["theta"], symplectic["theta_dot"]
    return EnergyStudy(
        h=h,
        theta0=theta0,
        times=symplectic.times,
        explicit_energy=explicit_energy,
        symplectic_energy=energy(q, p),
        symplectic_modified=modified_energy(q, p, h),
        explicit_cycle_energy=swing_means(explicit["theta"], explicit_energy),
        symplectic_cycle_energy=swing_means(q, energy(q, p)),
        periods=duration / exact_period(theta0),
        dts=tuple(dts),
        energy_ranges=np.array(energy_ranges),
        modified_ranges=np.array(modified_ranges),
        energy_slope=fitted_slope(dts, energy_ranges),
        modified_slope=fitted_slope(dts, modified_ranges),
    )


def draw_energy_growth(study: EnergyStudy) -> MplFigure:
    """E(t) − E0 of explicit and symplectic Euler at the same h."""
    figure, axes = _figure(9, 4.2)
    axis = axes[0][0]
    e0 = study.symplectic_energy[0]
    axis.plot(
        study.times,
        study.explicit_energy - e0,
        color=COLOURS["explicit_euler"],
        label="explicit Euler",
    )
    axis.plot(
        study.times,
        study.symplectic_energy - e0,
        color=COLOURS["symplectic_euler"],
        label="symplectic Euler",
    )
    axis.axhline(0, color="0.5", linewidth=0.8)
    axis.set_xlabel("t, s")
    axis.set_ylabel("E(t) − E(0), m g l")
    axis.set_title(f"energy at h = {study.h:g} s, from rest at θ0 = {study.theta0:g} rad")
    axis.legend()
    axis.grid(True, alpha=0.3)
    return figure


def energy_growth_caption(study: EnergyStudy) -> str:
    """What to see in :func:`draw_energy_growth`."""
    cycles = study.explicit_cycle_energy
    e0 = study.symplectic_energy[0]
    every = ", every swing above the one before" if np.all(np.diff(cycles) > 0) else ""
    return (
        f"Explicit Euler's energy grows swing after swing: averaged over each of its "
        f"{len(cycles)} whole swings it rises from {cycles[0] - e0:+.3g} to "
        f"{cycles[-1] - e0:+.3g} m g l{every}, and it ends "
        f"{study.explicit_energy[-1] - e0:+.3g} m g l above the start. Symplectic Euler, "
        f"with the same h and the same cost per step, only oscillates: its energy stays "
        f"within {study.symplectic_energy.min() - e0:+.3g} to "
        f"{study.symplectic_energy.max() - e0:+.3g} m g l for all "
        f"{study.periods:.1f} periods, and its mean over a swing does not drift: the "
        f"{len(study.symplectic_cycle_energy)} swings' means lie within "
        f"{np.ptp(study.symplectic_cycle_energy):.1g} m g l of each other."
    )


def draw_modified_energy(study: EnergyStudy) -> MplFigure:
    """Left: E and H̃ of symplectic Euler over time; right: their ranges against h."""
    figure, axes = _figure(11, 4.4, columns=2)
    left, right = axes[0]
    left.plot(
        study.times,
        study.symplectic_energy - study.symplectic_energy[0],
        color=COLOURS["symplectic_euler"],
        label="E − E(0)",
    )
    left.plot(
        study.times,
        study.symplectic_modified - study.symplectic_modified[0],
        color="black",
        label="H̃ − H̃(0),  H̃ = H − (h/2) p sin q",
    )
    left.set_xlabel("t, s")
    left.set_ylabel("m g l")
    left.set_title(f"symplectic Euler at h = {study.h:g} s")
    swing = np.max(np.abs(study.symplectic_energy - study.symplectic_energy[0]))
    left.set_ylim(-1.2 * swing, 1.9 * swing)  # room for the legend above the curves
    left.legend(fontsize=8, loc="upper center", ncol=2)
    right.loglog(
        study.dts,
        study.energy_ranges,
        "o-",
        color=COLOURS["symplectic_euler"],
        label=f"range of E: slope {study.energy_slope:.2f}",
    )
    right.loglog(
        study.dts,
        study.modified_ranges,
        "s-",
        color="black",
        label=f"range of H̃: slope {study.modified_slope:.2f}",
    )
    _label_steps(right, study.dts)
    right.set_ylabel("max − min over the run, m g l")
    right.set_title("how the ranges shrink with h")
    right.legend(fontsize=8)
    for axis in (left, right):
        axis.grid(True, alpha=0.3)
    return figure


def modified_energy_caption(study: EnergyStudy) -> str:
    """What to see in :func:`draw_modified_energy`."""
    ratio = _spread(study.symplectic_energy) / _spread(study.symplectic_modified)
    return (
        f"Symplectic Euler does not conserve E, but it nearly conserves a modified energy "
        f"H̃ = H − (h/2) p sin q. Left, at h = {study.h:g} s: E oscillates with a range of "
        f"{_spread(study.symplectic_energy):.3g} m g l while H̃ stays flat, its range "
        f"{_spread(study.symplectic_modified):.3g} m g l, {ratio:.0f} times smaller. Right, "
        f"the ranges against h: E's shrinks as h¹ (fitted slope {study.energy_slope:.2f}), "
        f"H̃'s as h² (slope {study.modified_slope:.2f}): H̃ is conserved to O(h²), and E "
        f"differs from it by the O(h) term (h/2) p sin q, which goes up and down with the "
        f"swing."
    )


# --- the update equations, on the linear oscillator ------------------------------------------
#
# The four methods written out in a few lines each, for the student to read and run: the
# linear oscillator q̈ = −q (ω = 1, H = (p² + q²)/2) is cheap enough to follow for 10⁴
# periods, and every method is a linear map of (q, p) on it, so its growth per step is a
# number to compute. The functions take numpy arrays as well as floats (one run per element).


def spring(q):
    """The linear oscillator's force (per unit mass), ω = 1."""
    return -q


def explicit_euler_step(q, p, h, force=spring):
    """q ← q + h p, p ← p + h F(q): both from the old state. One force evaluation."""
    return q + h * p, p + h * force(q)


def symplectic_euler_step(q, p, h, force=spring):
    """Kick, then drift: p ← p + h F(q), then q ← q + h p with the new p. One evaluation."""
    p = p + h * force(q)
    return q + h * p, p


def leapfrog_step(q, p, h, force=spring):
    """Velocity Verlet (leapfrog): half kick, drift, half kick. One new force evaluation per
    step: the last half kick's F(q) is the next step's first (computed twice here, for
    brevity)."""
    p = p + 0.5 * h * force(q)
    q = q + h * p
    return q, p + 0.5 * h * force(q)


def rk4_step(q, p, h, force=spring):
    """Classical Runge–Kutta: four slopes, four force evaluations."""
    k1q, k1p = p, force(q)
    k2q, k2p = p + 0.5 * h * k1p, force(q + 0.5 * h * k1q)
    k3q, k3p = p + 0.5 * h * k2p, force(q + 0.5 * h * k2q)
    k4q, k4p = p + h * k3p, force(q + h * k3q)
    return (
        q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q),
        p + h / 6 * (k1p + 2 * k2p + 2 * k3p + k4p),
    )


STEPS = {
    "explicit_euler": explicit_euler_step,
    "symplectic_euler": symplectic_euler_step,
    "velocity_verlet": leapfrog_step,
    "rk4": rk4_step,
}
"""The update of each method, as the functions above (the textbook engine's, written out)."""

EVALUATIONS = {"explicit_euler": 1, "symplectic_euler": 1, "velocity_verlet": 1, "rk4": 4}
"""Force evaluations per step (Verlet reuses its last one; the textbook engine does)."""


def step_matrix(method: str, h: float) -> np.ndarray:
    """The one-step map of ``method`` on the linear oscillator, (q, p) ← M (q, p)."""
    columns = [STEPS[method](q, p, h) for q, p in ((1.0, 0.0), (0.0, 1.0))]
    return np.array(columns).T


def growth_per_step(method: str, h: float) -> float:
    """Spectral radius of :func:`step_matrix`: > 1 means the run grows without bound."""
    return float(np.max(np.abs(np.linalg.eigvals(step_matrix(method, h)))))


def stability_limit(method: str, top: float = 4.0) -> float | None:
    """The largest ωh at which ``method`` does not grow on the oscillator, by bisection on
    :func:`growth_per_step` (rounding of a double eigenvalue allowed for); None if it grows at
    every h (explicit Euler)."""
    unstable = lambda h: growth_per_step(method, h) > 1 + 1e-12  # noqa: E731
    if unstable(1e-3):
        return None
    low, high = 1e-3, top
    for _ in range(60):
        middle = 0.5 * (low + high)
        low, high = (low, middle) if unstable(middle) else (middle, high)
    return low


def oscillate(method: str, h: float, steps: int, q0: float = 1.0, p0: float = 0.0):
    """``steps`` steps of ``method`` on the oscillator from (q0, p0): q and p at every step
    (the start included)."""
    step = STEPS[method]
    q, p = np.empty((steps + 1,) + np.shape(h)), np.empty((steps + 1,) + np.shape(h))
    q[0], p[0] = q0, p0
    qn, pn = q[0], p[0]
    for n in range(1, steps + 1):
        qn, pn = step(qn, pn, h)
        q[n], p[n] = qn, pn
    return q, p


# --- long-time behaviour --------------------------------------------------------------------


@dataclass(frozen=True)
class LongTimeStudy:
    """Each method on the oscillator for many periods: the energy error period by period."""

    h: float
    """Step, s (ωh)."""
    steps_per_period: int
    """Steps in one period 2π."""
    periods: int
    """Periods run."""
    worst: dict[str, np.ndarray]
    """max |E/E0 − 1| within each period, per method (explicit Euler cut where it escapes)."""
    escaped_at: dict[str, float | None]
    """The period in which E first exceeded ``ESCAPE`` × E0, or None."""
    final: dict[str, float]
    """E/E0 at the end of the last period run."""
    predicted_final: dict[str, float]
    """det(M)ⁿ for the n steps run: what E/E0 must be after n steps of a linear map that is a
    rotation scaled by √det M (explicit Euler, RK4); 1 for the area-preserving two."""
    determinants: dict[str, float]
    """det M − 1 of each method's one-step map: the change of phase-space area per step."""


ESCAPE = 1e6
"""Explicit Euler's run stops once its energy is a million times the start's."""


def long_time_study(steps_per_period=40, periods=10_000) -> LongTimeStudy:
    """The four methods for ``periods`` periods of the oscillator at h = 2π/steps_per_period."""
    h = 2 * math.pi / steps_per_period
    worst, escaped, final, predicted, dets = {}, {}, {}, {}, {}
    for method in METHODS:
        step, q, p = STEPS[method], 1.0, 0.0
        period_worst, escaped[method], n = [], None, 0
        for k in range(periods):
            largest = 0.0
            for _ in range(steps_per_period):
                q, p = step(q, p, h)
                largest = max(largest, abs(q * q + p * p - 1.0))
            n += steps_per_period
            period_worst.append(largest)
            if largest > ESCAPE:
                escaped[method] = k + 1
                break
        worst[method] = np.array(period_worst)
        final[method] = q * q + p * p
        det = float(np.linalg.det(step_matrix(method, h)))
        dets[method] = det - 1.0
        predicted[method] = det**n
    return LongTimeStudy(
        h=h,
        steps_per_period=steps_per_period,
        periods=periods,
        worst=worst,
        escaped_at=escaped,
        final=final,
        predicted_final=predicted,
        determinants=dets,
    )


def draw_long_time(study: LongTimeStudy) -> MplFigure:
    """max |E/E0 − 1| per period against the period number, log-log."""
    figure, axes = _figure(9, 4.8)
    axis = axes[0][0]
    for method in METHODS:
        k = np.arange(1, len(study.worst[method]) + 1)
        axis.loglog(k, study.worst[method], color=COLOURS[method], label=NAMES[method])
    k = np.array([1.0, study.periods])
    rk4 = study.worst["rk4"]
    guide = rk4[-1] * k / study.periods
    axis.loglog(k, guide, color="0.5", linestyle=":", label="∝ t (slope 1), through RK4's end")
    axis.set_ylim(min(w.min() for w in study.worst.values()) / 3, 10 * ESCAPE)
    axis.set_xlabel("period number (t / 2π)")
    axis.set_ylabel("max |E/E0 − 1| within the period")
    axis.set_title(
        f"the oscillator q̈ = −q for {study.periods} periods at ωh = 2π/{study.steps_per_period}"
        f" = {study.h:.3g}"
    )
    axis.legend(fontsize=8, loc="center right")
    axis.grid(True, which="major", alpha=0.3)
    return figure


def long_time_caption(study: LongTimeStudy) -> str:
    """What to see in :func:`draw_long_time`, with its numbers."""
    w, d = study.worst, study.determinants
    ee = study.escaped_at["explicit_euler"]
    escape = (
        f"Explicit Euler escapes: its energy passes {ESCAPE:.0e} times the start's in period "
        f"{ee} (its line stops there). "
        if ee is not None
        else ""
    )
    tenth = max(1, study.periods // 10)
    bounded = "; ".join(
        f"{NAMES[m]} {w[m][:tenth].max():.3g} in the first {tenth} periods and "
        f"{w[m][-tenth:].max():.3g} in the last {tenth}"
        for m in ("symplectic_euler", "velocity_verlet")
    )
    rk4_growth = w["rk4"][-1] / w["rk4"][tenth - 1]
    time_growth = study.periods / tenth
    return (
        f"Each line is the largest relative energy error within one period, for "
        f"{study.periods} periods ({study.periods * study.steps_per_period} steps). {escape}"
        f"Symplectic Euler and Verlet stay bounded over the whole run, their error only "
        f"oscillating: {bounded}. RK4's error is far smaller at first but grows in proportion to "
        f"time ({rk4_growth:.3g} times larger in period {study.periods} than in period {tenth}, "
        f"{time_growth:.0f} times later; the dotted line has slope 1): its energy drifts down, "
        f"to E/E0 = {study.final['rk4']:.6f} at the end. The cause is each map's determinant, "
        f"the factor by which one step scales phase-space area. Explicit Euler's and RK4's "
        f"maps are rotations scaled by √det M, so after n steps E/E0 = (det M)ⁿ: det M − 1 "
        f"is {d['explicit_euler']:+.3g} for explicit Euler and {d['rk4']:+.3g} for RK4, and "
        f"(det M)ⁿ gives RK4's final E/E0 as {study.predicted_final['rk4']:.6f}. The two "
        f"symplectic maps have det M − 1 = {d['symplectic_euler']:+.1g} and "
        f"{d['velocity_verlet']:+.1g} (rounding): they preserve area, and their energy error "
        f"only oscillates. This shows {study.periods} periods of one linear problem at one "
        f"step; that the symplectic methods' bound lasts far longer (for "
        f"exponentially long times, by backward error analysis) is a theorem, not shown here."
    )


# --- global error against time: linear and quadratic growth --------------------------------


@dataclass(frozen=True)
class GrowthStudy:
    """|θ − θ_exact| of a symplectic and a non-symplectic method over many pendulum periods."""

    theta0: float
    """Start, from rest, rad."""
    steps: dict[str, float]
    """Step h per method, s."""
    envelopes: dict[str, np.ndarray]
    """max |θ − θ_exact| within each exact period, rad, per method."""
    fit_from: int
    """The first period (1-based) of the slope fits."""
    slopes: dict[str, float]
    """Fitted slope of the envelope against the period number from ``fit_from`` on."""
    energy_drift: dict[str, float]
    """Mean H over the last period minus over the first, m g l, per method."""
    energy_range: dict[str, float]
    """max H − min H over the first period, m g l: the size of the oscillation, for scale."""


GROWTH_STEPS = {"velocity_verlet": 0.1, "rk4": 0.2}
"""Steps at which both methods' errors are well above round-off and below saturation."""


def growth_study(theta0=1.0, periods=200, fit_from=50, steps=None) -> GrowthStudy:
    """Verlet and RK4 on the pendulum for ``periods`` exact periods from rest at ``theta0``."""
    steps = dict(GROWTH_STEPS if steps is None else steps)
    period = exact_period(theta0)
    motion = exact.motion(theta0, length=UNITS["length"], g=UNITS["g"])
    envelopes, slopes, drift, spread = {}, {}, {}, {}
    for method, h in steps.items():
        trajectory = textbook(method, h, whole_steps(periods * period, h), theta0).trajectory
        times = np.asarray(trajectory.times)
        error = np.abs(trajectory["theta"] - np.asarray(motion.theta(times)))
        e = energy(trajectory["theta"], trajectory["theta_dot"])
        which = np.minimum((times / period).astype(int), periods - 1)  # each sample's period
        envelopes[method] = np.array([error[which == k].max() for k in range(periods)])
        number = np.arange(1, periods + 1)
        slopes[method] = fitted_slope(number[fit_from - 1 :], envelopes[method][fit_from - 1 :])
        drift[method] = float(e[which == periods - 1].mean() - e[which == 0].mean())
        spread[method] = _spread(e[which == 0])
    return GrowthStudy(
        theta0=theta0,
        steps=steps,
        envelopes=envelopes,
        fit_from=fit_from,
        slopes=slopes,
        energy_drift=drift,
        energy_range=spread,
    )


def draw_growth(study: GrowthStudy) -> MplFigure:
    """The error envelopes against the period number, log-log, with guides t and t²."""
    figure, axes = _figure(9, 4.6)
    axis = axes[0][0]
    for method, envelope in study.envelopes.items():
        k = np.arange(1, len(envelope) + 1)
        axis.loglog(
            k,
            envelope,
            color=COLOURS[method],
            label=f"{NAMES[method]}, h = {study.steps[method]:g} s: slope "
            f"{study.slopes[method]:.2f} from period {study.fit_from}",
        )
        n = 1 if method == "velocity_verlet" else 2
        guide = envelope[-1] * (k / k[-1]) ** n / 2
        axis.loglog(k, guide, color="0.55", linestyle=":", linewidth=1)
        axis.annotate(f"∝ t{'' if n == 1 else '²'}", (k[-1], guide[-1]), fontsize=8,
                      color="0.4", xytext=(2, -6), textcoords="offset points")  # fmt: skip
    axis.set_xlabel("period number (t / T_exact)")
    axis.set_ylabel("max |θ − θ_exact| within the period, rad")
    axis.set_title(f"global error against time, from rest at θ0 = {study.theta0:g} rad")
    axis.legend(fontsize=8, loc="upper left")
    axis.grid(True, which="major", alpha=0.3)
    return figure


def growth_caption(study: GrowthStudy) -> str:
    """What to see in :func:`draw_growth`, with its numbers."""
    s, d, r = study.slopes, study.energy_drift, study.energy_range
    verlet, rk4 = study.envelopes["velocity_verlet"], study.envelopes["rk4"]
    first, last = verlet[0] / rk4[0], verlet[-1] / rk4[-1]
    dips = np.flatnonzero((rk4[1:-1] < rk4[:-2]) & (rk4[1:-1] < rk4[2:])) + 1
    dip_text = (
        f" Before period {study.fit_from} RK4's curve is not yet t²: at first its constant "
        f"period error of order h⁴ dominates, and in period {dips[0] + 1} the drift's "
        f"growing part, of the opposite sign, cancels it (the dip) before taking over."
        if dips.size
        else ""
    )
    return (
        f"The largest angle error within each period, over {len(study.envelopes['rk4'])} "
        f"periods. From period {study.fit_from} on, Verlet's grows with slope "
        f"{s['velocity_verlet']:.2f} (∝ t) and RK4's with slope {s['rk4']:.2f} (∝ t²); "
        f"dotted, guides of slope 1 and 2. The cause is the energy: Verlet's mean energy over "
        f"the last period differs from the first's by {d['velocity_verlet']:+.2g} m g l (its "
        f"energy oscillates by {r['velocity_verlet']:.2g} within a period), so its period "
        f"error is the same every period and the phase error adds up in proportion to t. "
        f"RK4's mean energy drifts by {d['rk4']:+.2g} m g l ({abs(d['rk4']) / r['rk4']:.0f} times "
        f"its oscillation within a period); the pendulum's period depends on its energy (part "
        f"8), so RK4's period error itself grows with t, and the phase error, its sum, as t². "
        f"At its twice larger step RK4's error is {first:.0f} times smaller than Verlet's in "
        f"the first period and only {last:.2g} times smaller in the last: the gap closes as t "
        f"grows.{dip_text}"
    )


# --- stability limits -----------------------------------------------------------------------


@dataclass(frozen=True)
class StabilityStudy:
    """Each method on the oscillator just inside and just outside its stability limit."""

    limits: dict[str, float | None]
    """The largest stable ωh per method (None: none, it grows at every h)."""
    steps: dict[str, np.ndarray]
    """The two ωh run per method: (inside, outside)."""
    amplitudes: dict[str, np.ndarray]
    """√(q² + p²) at every step, shape (steps + 1, 2): inside, outside."""
    growth: dict[str, np.ndarray]
    """Spectral radius of the one-step map at the two steps."""


MARGIN = 0.02
"""The runs are at (1 ∓ MARGIN) × the limit."""


def stability_study(steps=60, margin=MARGIN) -> StabilityStudy:
    """Both runs of a method at once (h as an array of two), ``steps`` steps from (1, 0)."""
    limits, hs, amplitudes, growth = {}, {}, {}, {}
    for method in METHODS:
        limits[method] = limit = stability_limit(method)
        # Explicit Euler has no limit: it is shown at a small and a large step instead.
        hs[method] = (
            np.array([0.1, 1.0]) if limit is None else limit * np.array([1 - margin, 1 + margin])
        )
        q, p = oscillate(method, hs[method], steps)
        amplitudes[method] = np.hypot(q, p)
        growth[method] = np.array([growth_per_step(method, h) for h in hs[method]])
    return StabilityStudy(limits=limits, steps=hs, amplitudes=amplitudes, growth=growth)


def draw_stability(study: StabilityStudy) -> MplFigure:
    """One panel per method: the amplitude against the step number, inside and outside."""
    figure, axes = _figure(11, 7.0, columns=2, rows=2)
    for axis, method in zip(axes.flat, METHODS, strict=True):
        amplitude = study.amplitudes[method]
        n = np.arange(len(amplitude))
        for column, (h, style) in enumerate(zip(study.steps[method], ("-", "--"), strict=True)):
            axis.semilogy(
                n,
                amplitude[:, column],
                color=COLOURS[method],
                linestyle=style,
                label=f"ωh = {h:.4g}: growth per step {study.growth[method][column]:.4f}",
            )
        limit = study.limits[method]
        where = "no stable step" if limit is None else f"limit ωh = {limit:.4f}"
        axis.set_title(f"{NAMES[method]}: {where}", fontsize=10)
        axis.set_xlabel("step n")
        axis.set_ylabel("√(q² + p²)")
        axis.legend(fontsize=7, loc="upper left")
        axis.grid(True, alpha=0.3)
    figure.suptitle("the oscillator just inside (solid) and just outside (dashed) each limit")
    return figure


def stability_caption(study: StabilityStudy) -> str:
    """What to see in :func:`draw_stability`, with its numbers."""
    lim, g, a = study.limits, study.growth, study.amplitudes
    n = len(a["rk4"]) - 1
    h_in = float(study.steps["symplectic_euler"][0])
    traces = {m: float(np.trace(step_matrix(m, h_in))) for m in METHODS}
    inside = "; ".join(
        f"{NAMES[m]} ωh < {lim[m]:.4f} (at {study.steps[m][0]:.4g} the largest amplitude "
        f"is {a[m][:, 0].max():.3g}, at {study.steps[m][1]:.4g} it reaches {a[m][-1, 1]:.3g})"
        for m in METHODS
        if lim[m] is not None
    )
    return (
        f"Every method here is a linear map M(h) of (q, p); a run stays bounded only if no "
        f"eigenvalue of M has modulus above 1, and grows by the largest modulus each step "
        f"otherwise (the legends). Bisection on that modulus gives the limits: {inside}, "
        f"after {n} steps from amplitude 1. Symplectic Euler and leapfrog share the limit "
        f"ωh = 2: their maps have determinant 1 and trace 2 − (ωh)² (at ωh = {h_in:.4g} the "
        f"traces computed from the maps are {traces['symplectic_euler']:.4f} and "
        f"{traces['velocity_verlet']:.4f}, and 2 − (ωh)² = {2 - h_in * h_in:.4f}), so the "
        f"eigenvalues, λ + 1/λ = trace, leave the unit circle when the trace passes −2. Just "
        f"inside the limit the orbit is bounded but badly distorted: its amplitude swings "
        f"between {a['symplectic_euler'][:, 0].min():.2g} and "
        f"{a['symplectic_euler'][:, 0].max():.3g} for symplectic Euler and between "
        f"{a['velocity_verlet'][:, 0].min():.2g} and {a['velocity_verlet'][:, 0].max():.3g} for "
        f"leapfrog, where the exact one stays at 1. Explicit Euler has "
        f"no stable step: it grows by {g['explicit_euler'][0]:.4f} a step at ωh = "
        f"{study.steps['explicit_euler'][0]:g} and {g['explicit_euler'][1]:.4f} at "
        f"{study.steps['explicit_euler'][1]:g}, that is √(1 + (ωh)²). RK4's limit is the "
        f"widest, but inside it RK4 damps (growth {g['rk4'][0]:.4f} < 1 a step)."
    )


# --- 3. the phase portrait ------------------------------------------------------------------


@dataclass(frozen=True)
class PortraitStudy:
    """Orbits (θ, θ̇) of the four methods from one start at a large h."""

    h: float
    """Step, s."""
    theta0: float
    """Start, from rest, rad."""
    duration: float
    """Simulated time, s."""
    periods: float
    """Exact periods in the run."""
    orbits: dict[str, tuple[np.ndarray, np.ndarray]]
    """(θ, θ̇) per method, cut where an orbit first reaches the separatrix's energy."""
    crossed_at: dict[str, float | None]
    """Time an orbit reached H = 1 (the separatrix), s, or None."""
    energies: dict[str, np.ndarray]
    """H(t) per method over the kept part of the orbit, m g l."""
    swing_energies: dict[str, np.ndarray]
    """Mean H over each whole swing of the kept orbit, per method: a drift shows here."""
    exact_orbit: tuple[np.ndarray, np.ndarray]
    """One period of the exact motion from the same start."""
    separatrix: tuple[np.ndarray, np.ndarray]
    """The upper branch of the separatrix from the exact separatrix motion; the lower
    branch is its mirror θ̇ → −θ̇."""


def _separatrix_curve(points: int = 801) -> tuple[np.ndarray, np.ndarray]:
    """θ(t), θ̇(t) of the exact motion with the separatrix's energy, started at the bottom."""
    speed = 2 * math.sqrt(UNITS["g"] / UNITS["length"])  # H = 1 from θ = 0: θ̇ = 2√(g/l)
    motion = exact.motion(0.0, speed, length=UNITS["length"], g=UNITS["g"])
    times = np.linspace(-12, 12, points)  # θ within 1e-4 rad of ±π at the ends
    return np.asarray(motion.theta(times)), np.asarray(motion.theta_dot(times))


def portrait_study(h=0.15, theta0=1.2, periods=12) -> PortraitStudy:
    """All four methods from rest at ``theta0`` at the large step ``h``."""
    period = exact_period(theta0)
    duration = whole_steps(periods * period, h)
    orbits, crossed, energies, swings = {}, {}, {}, {}
    for method in METHODS:
        trajectory = textbook(method, h, duration, theta0).trajectory
        q, p = trajectory["theta"], trajectory["theta_dot"]
        e = energy(q, p)
        over = np.flatnonzero(e >= 1.0)
        end = int(over[0]) + 1 if over.size else len(q)
        crossed[method] = float(trajectory.times[over[0]]) if over.size else None
        orbits[method] = (q[:end], p[:end])
        energies[method] = e[:end]
        swings[method] = swing_means(q[:end], e[:end])
    motion = exact.motion(theta0, length=UNITS["length"], g=UNITS["g"])
    one_period = np.linspace(0, period, 600)
    return PortraitStudy(
        h=h,
        theta0=theta0,
        duration=duration,
        periods=duration / period,
        orbits=orbits,
        crossed_at=crossed,
        energies=energies,
        swing_energies=swings,
        exact_orbit=(
            np.asarray(motion.theta(one_period)),
            np.asarray(motion.theta_dot(one_period)),
        ),
        separatrix=_separatrix_curve(),
    )


def _draw_modified_level(axis, study: PortraitStudy, q, p) -> None:
    """The curve H̃(θ, θ̇) = H̃(start) at the portrait's h (dash-dotted black)."""
    grid_q, grid_p = np.meshgrid(np.linspace(-math.pi, math.pi, 500), np.linspace(-2.3, 2.3, 500))
    level = float(modified_energy(q[0], p[0], study.h))
    axis.contour(grid_q, grid_p, modified_energy(grid_q, grid_p, study.h), levels=[level],
                 colors="black", linewidths=1.0, linestyles="-.")  # fmt: skip
    axis.plot([], [], "k-.", linewidth=1.0, label="H̃ = H̃(start), h as run")


def draw_portrait(study: PortraitStudy) -> MplFigure:
    """One panel per method: its orbit, the exact orbit and the separatrix."""
    figure, axes = _figure(10, 7.5, columns=2, rows=2)
    sq, sp = study.separatrix
    for axis, method in zip(axes.flat, METHODS, strict=True):
        axis.plot(sq, sp, color="0.3", linewidth=1.0, label="separatrix (exact)")
        axis.plot(sq, -sp, color="0.3", linewidth=1.0)
        axis.plot(
            *study.exact_orbit, color="0.5", linestyle="--", linewidth=1.2, label="exact orbit"
        )
        q, p = study.orbits[method]
        axis.plot(
            q,
            p,
            color=COLOURS[method],
            linewidth=0.6,
            marker=".",
            markersize=1.5,
            label=NAMES[method],
        )
        axis.plot(q[:1], p[:1], "ko", markersize=4)
        if method == "symplectic_euler":  # the level set of what it conserves, H̃ = H̃(start)
            _draw_modified_level(axis, study, q, p)
            # Inside the orbit, a zoom where (h/2) p sin q is largest: H̃'s curve against H's.
            inset = axis.inset_axes([0.37, 0.33, 0.26, 0.34])
            inset.plot(*study.exact_orbit, color="0.5", linestyle="--", linewidth=1.2)
            inset.plot(q, p, color=COLOURS[method], linestyle="none", marker=".", markersize=3)
            _draw_modified_level(inset, study, q, p)
            inset.set_xlim(0.45, 1.0)
            inset.set_ylim(0.55, 1.05)
            inset.tick_params(labelsize=6)
            inset.set_title("zoom", fontsize=7)
        axis.set_xlim(-math.pi, math.pi)
        axis.set_ylim(-2.3, 2.3)
        axis.set_xlabel("θ, rad")
        axis.set_ylabel("θ̇, rad/s")
        crossed = study.crossed_at[method]
        when = f", reaches the separatrix at t = {crossed:.3g} s" if crossed else ""
        axis.set_title(f"{NAMES[method]}{when}", fontsize=10)
        axis.legend(fontsize=7, loc="upper right")
        axis.grid(True, alpha=0.3)
    figure.suptitle(
        f"phase portrait: h = {study.h:g} s, from rest at θ0 = {study.theta0:g} rad, "
        f"{study.periods:.1f} exact periods"
    )
    return figure


def portrait_caption(study: PortraitStudy) -> str:
    """What to see in :func:`draw_portrait`."""
    e0 = study.energies["rk4"][0]
    q, _ = study.orbits["explicit_euler"]
    ups = np.flatnonzero((q[:-1] < 0) & (q[1:] >= 0)) + 1
    passes = ", then ".join(f"{study.energies['explicit_euler'][i]:.3f}" for i in ups)
    crossed = study.crossed_at["explicit_euler"]
    outwards = (
        f"Explicit Euler spirals outwards: from H = {e0:.3f} at the start, each time it swings "
        f"up through the bottom its energy is higher ({passes})"
        + (
            f"; at t = {crossed:.3g} s it has passed the separatrix's energy H = 1 and would "
            f"turn over the top (its curve stops there)."
            if crossed is not None
            else "."
        )
    )
    modified = modified_energy(*study.orbits["symplectic_euler"], study.h)
    rk4 = study.swing_energies["rk4"]
    rk4_text = (
        "RK4 is not symplectic: its mean energy falls swing after swing, a slow drift "
        "inwards, the drift part 4 follows for 10⁴ periods of the oscillator."
        if np.all(np.diff(rk4) < 0)
        else "RK4 is not symplectic, though no drift shows in this run."
    )
    drifts = "; ".join(
        f"{NAMES[m]} {study.swing_energies[m][-1] - study.swing_energies[m][0]:+.1e} "
        f"(the range of its H {_spread(study.energies[m]):.2g})"
        for m in ("symplectic_euler", "velocity_verlet", "rk4")
    )
    return (
        f"Each method's orbit in the phase plane (θ, θ̇), from rest at θ0 = {study.theta0:g} "
        f"rad (H = {e0:.4f}) at the large step h = {study.h:g} s, one dot per step, for "
        f"{study.periods:.1f} exact periods; dashed, the exact orbit; solid grey, the exact "
        f"separatrix H = 1 between swinging and turning over. {outwards} The other three "
        f"stay on one closed curve period after period: from their first whole swing to "
        f"their last the mean energy changes by {drifts}. Symplectic Euler's curve differs "
        f"from the exact one by its O(h) energy swing about the conserved H̃, but does not "
        f"drift: its dots lie on the level set H̃ = H̃(start) of H̃ = H − (h/2) p sin q at the "
        f"h run (dash-dotted; zoomed inside the orbit), along which H̃ varies by "
        f"{_spread(modified):.2g} against "
        f"H's {_spread(study.energies['symplectic_euler']):.2g}; at this large h the O(h²) "
        f"rest is what is left. Verlet's and RK4's lie on the exact one at this scale. "
        f"{rk4_text}"
    )


# --- 4. the period against amplitude --------------------------------------------------------


@dataclass(frozen=True)
class PeriodStudy:
    """Each method's period against the amplitude at one h, and the exact period."""

    h: float
    """Step, s."""
    amplitudes: np.ndarray
    """θ0, from rest, rad."""
    exact_periods: np.ndarray
    """4 K(k), s."""
    periods: dict[str, np.ndarray]
    """Measured period per method (crossings over whole periods of the run), s."""
    errors: dict[str, np.ndarray]
    """Signed relative error (measured − exact)/exact per method."""
    went_over: dict[str, np.ndarray]
    """Which runs gained enough energy to turn over the top (measured per turn)."""
    harmonic_error: float
    """Symplectic Euler's and Verlet's relative period error on the harmonic oscillator,
    h/arccos(1 − h²/2) − 1 ≈ −h²/24: their small-swing limit."""


def period_study(h=0.05, amplitudes=(0.1, 0.5, 1.0, 1.5, 2.0, 2.5, 2.8, 3.0, 3.1)) -> PeriodStudy:
    """Runs of 2.2 exact periods (two whole measured periods) per amplitude and method."""
    exact_periods = np.array([exact_period(theta0) for theta0 in amplitudes])
    periods, errors, went_over = {}, {}, {}
    for method in METHODS:
        measured, over = [], []
        for theta0, period in zip(amplitudes, exact_periods, strict=True):
            record = textbook(method, h, whole_steps(2.2 * period, h), theta0)
            measured.append(record.observables["period"].measured)
            # Past ±π it turns over: the period observable then measures the time per turn.
            over.append(bool(np.max(np.abs(record.trajectory["theta"])) >= math.pi))
        periods[method] = np.array(measured)
        errors[method] = periods[method] / exact_periods - 1
        went_over[method] = np.array(over)
    return PeriodStudy(
        h=h,
        amplitudes=np.array(amplitudes),
        exact_periods=exact_periods,
        periods=periods,
        errors=errors,
        went_over=went_over,
        harmonic_error=h / math.acos(1 - h * h / 2) - 1,
    )


def draw_periods(study: PeriodStudy) -> MplFigure:
    """Top: the exact period and the measured ones; bottom: the signed relative error on a
    symmetric log scale (linear within ±``linear`` of zero), so its sign changes show."""
    figure, axes = _figure(9, 8.5, rows=2)
    figure.subplots_adjust(bottom=1.3 / 8.5)  # room for the lower legend, below its axes
    top, bottom = axes[:, 0]
    fine = np.linspace(study.amplitudes[0], study.amplitudes[-1], 300)
    top.plot(fine, [exact_period(a) for a in fine], color="0.3", label="exact 4K(k), k = sin(θ0/2)")
    for method in METHODS:
        over = study.went_over[method]
        style = {"color": COLOURS[method], "linestyle": "none"}
        top.plot(
            study.amplitudes[~over],
            study.periods[method][~over],
            marker="o",
            markerfacecolor="none",
            label=NAMES[method],
            **style,
        )
        signed = study.errors[method]
        bottom.plot(
            study.amplitudes, signed, color=COLOURS[method], marker="o", label=NAMES[method]
        )
        if over.any():
            top.plot(
                study.amplitudes[over],
                study.periods[method][over],
                marker="x",
                label=f"{NAMES[method]}: went over the top (time per turn)",
                **style,
            )
            bottom.plot(study.amplitudes[over], signed[over], "kx", markersize=9)
    bottom.axhline(
        study.harmonic_error,
        color="0.5",
        linestyle=":",
        label=f"h/arccos(1 − h²/2) − 1 = {study.harmonic_error:.3g}",
    )
    bottom.axhline(0, color="black", linewidth=0.8)
    smallest = min(float(np.min(np.abs(e[e != 0]))) for e in study.errors.values())
    bottom.set_yscale("symlog", linthresh=smallest)
    decades = [10.0**k for k in range(math.ceil(math.log10(smallest)), 1, 2)]
    bottom.set_yticks([-d for d in decades[::-1]] + [0] + decades)
    bottom.yaxis.set_minor_formatter(NullFormatter())
    top.set_ylabel("period, s")
    top.set_title(f"period against amplitude, h = {study.h:g} s")
    bottom.set_ylabel("(T − T_exact) / T_exact")
    bottom.set_title(f"signed; linear within ±{smallest:.1g}, logarithmic outside", fontsize=9)
    bottom.set_xlabel("amplitude θ0, rad")
    top.legend(fontsize=7)
    bottom.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.2))
    for axis in (top, bottom):
        axis.grid(True, alpha=0.3)
    return figure


def _sign_changes(values: np.ndarray, amplitudes: np.ndarray) -> str:
    flips = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))
    return " and ".join(f"{amplitudes[i]:g}–{amplitudes[i + 1]:g}" for i in flips)


def periods_caption(study: PeriodStudy) -> str:
    """What to see in :func:`draw_periods`."""
    a = study.amplitudes
    se, vv, rk = (study.errors[m] for m in ("symplectic_euler", "velocity_verlet", "rk4"))
    ee_over = a[study.went_over["explicit_euler"]]
    over_text = (
        f"from θ0 = {ee_over.min():g} rad it gains enough energy within two swings to go "
        f"over the top (×: its time per turn is what is measured then)"
        if ee_over.size
        else "it never goes over the top here"
    )
    flips = {m: _sign_changes(study.errors[m], a) for m in METHODS}
    flip_text = "; ".join(
        f"{NAMES[m]}'s changes sign between θ0 = {where} rad (from "
        f"{'fast to slow' if study.errors[m][0] < 0 else 'slow to fast'})"
        for m, where in flips.items()
        if where and m != "explicit_euler"
    )
    return (
        f"The exact period grows from {study.exact_periods[0]:.4g} s at θ0 = {a[0]:g} rad to "
        f"{study.exact_periods[-1]:.4g} s at {a[-1]:g} rad and is infinite at π. At h = "
        f"{study.h:g} s, small swings: symplectic Euler's relative error {se[0]:+.3g} and "
        f"Verlet's {vv[0]:+.3g} are both close to the harmonic oscillator's "
        f"{study.harmonic_error:+.3g} (≈ −h²/24: both methods run fast); {flip_text}. RK4's "
        f"error, {abs(rk[0]):.2g} at θ0 = {a[0]:g}, is {abs(rk[-1]) / abs(rk[0]):.0f} times "
        f"larger at θ0 = {a[-1]:g}, where the bob lingers near the top. Explicit Euler is "
        f"far worse ({abs(study.errors['explicit_euler'][0]):.2g} already at θ0 = {a[0]:g}, "
        f"{abs(study.errors['explicit_euler'][0] / se[0]):.0f} times symplectic Euler's) and "
        f"{over_text}."
    )


# --- 5. where the engines' integrators sit ---------------------------------------------------


@dataclass(frozen=True)
class EngineStudy:
    """θ(t) of the engines against the four textbook methods at one h."""

    h: float
    """Step, s."""
    duration: float
    """Simulated time, s."""
    theta0: float
    """Start, from rest, rad."""
    times: np.ndarray
    """Sample times, s."""
    engines: dict[str, np.ndarray]
    """θ(t) per engine configuration, by label."""
    methods: dict[str, np.ndarray]
    """θ(t) per textbook method (point mass, the scenario's g/l)."""
    differences: dict[str, dict[str, float]]
    """max |θ_engine − θ_method| over the run, rad, by engine label then method."""
    inertia_ratio: float
    """ρ = I/(m l²) of the bob in MuJoCo and Bullet (MuJoCo's smallest inertia)."""
    compound_differences: dict[str, np.ndarray]
    """|θ_engine − θ_method|(t) with the method run on the engines' own compound pendulum,
    length l(1 + ρ): symplectic Euler for MuJoCo Euler and Bullet, RK4 for MuJoCo RK4."""
    versions: dict[str, str]
    """Engine versions."""


MUJOCO_EULER, MUJOCO_RK4, BULLET, PYMUNK = (
    "MuJoCo Euler",
    "MuJoCo RK4",
    "Bullet multibody",
    "pymunk",
)
ENGINE_RUNS = {
    MUJOCO_EULER: ("mujoco", {"integrator": "Euler"}),
    MUJOCO_RK4: ("mujoco", {"integrator": "RK4"}),
    BULLET: ("bullet", {"coordinates": "reduced"}),
    PYMUNK: ("pymunk", {}),
}
COMPOUND_METHOD = {MUJOCO_EULER: "symplectic_euler", BULLET: "symplectic_euler", MUJOCO_RK4: "rk4"}
"""The method each engine configuration is compared with on its own compound pendulum."""


def engine_study(h=0.01, duration=20.0, theta0=1.0) -> EngineStudy:
    """The engines and the four methods, all from rest at ``theta0`` at step ``h``."""
    engines, infos = {}, {}
    for label, (engine, options) in ENGINE_RUNS.items():
        record = run(engine, h, duration, theta0, **options)
        engines[label] = record.trajectory["theta"]
        infos[label] = record.model_info
        times = record.trajectory.times
    methods = {m: textbook(m, h, duration, theta0).trajectory["theta"] for m in METHODS}
    rho = infos[MUJOCO_EULER]["inertia_ratio"]
    if infos[BULLET]["inertia_ratio"] != rho:
        raise RuntimeError(f"MuJoCo's ρ {rho} and Bullet's {infos[BULLET]['inertia_ratio']}")
    # The same equation as the engines' models: θ̈ = −g/(l(1 + ρ)) sin θ.
    compound = {
        method: execute(
            make_spec(
                "pendulum",
                "textbook",
                dt=h,
                duration=duration,
                params={**UNITS, "length": UNITS["length"] * (1 + rho), "theta0": theta0},
                options={"method": method},
            ),
            keep_trajectory=True,
        ).trajectory["theta"]
        for method in COMPOUND_METHOD.values()
    }
    return EngineStudy(
        h=h,
        duration=duration,
        theta0=theta0,
        times=times,
        engines=engines,
        methods=methods,
        differences={
            label: {m: float(np.max(np.abs(theta - methods[m]))) for m in METHODS}
            for label, theta in engines.items()
        },
        inertia_ratio=rho,
        compound_differences={
            label: np.abs(engines[label] - compound[method])
            for label, method in COMPOUND_METHOD.items()
        },
        versions={name: ENGINES[name].version() for name in ("mujoco", "bullet", "pymunk")},
    )


def identical_steps(differences: np.ndarray) -> int:
    """How many samples from the start are equal bit for bit."""
    nonzero = np.flatnonzero(differences)
    return int(nonzero[0]) if nonzero.size else len(differences)


def engine_table(study: EngineStudy) -> Table:
    """max |θ_engine − θ_method| for each engine and method; the nearest one marked."""
    rows = []
    for label, row in study.differences.items():
        nearest = min(row, key=row.get)
        cells = [f"{row[m]:.2e}" + (" (nearest)" if m == nearest else "") for m in METHODS]
        rows.append((label, *cells))
    return Table(
        caption=(
            f"max |θ_engine(t) − θ_method(t)| in rad over {study.duration:g} s at h = "
            f"{study.h:g} s, from rest at θ0 = {study.theta0:g} rad (mujoco "
            f"{study.versions['mujoco']}, pybullet {study.versions['bullet']}, pymunk "
            f"{study.versions['pymunk']})"
        ),
        headers=("engine", *(NAMES[m] for m in METHODS)),
        rows=tuple(rows),
    )


def draw_engines(study: EngineStudy) -> MplFigure:
    """|θ_engine − θ_method|(t) against each method, log scale, one panel per engine."""
    figure, axes = _figure(11, 7.2, columns=2, rows=2)
    for axis, (label, theta) in zip(axes.flat, study.engines.items(), strict=True):
        for method in METHODS:
            difference = np.abs(theta - study.methods[method])
            axis.semilogy(
                study.times,
                np.maximum(difference, EXACT_ZERO),
                color=COLOURS[method],
                linewidth=1,
                label=f"− {NAMES[method]}",
            )
        if label in study.compound_differences:
            difference = study.compound_differences[label]
            axis.semilogy(
                study.times,
                np.maximum(difference, EXACT_ZERO),
                color="black",
                linewidth=1,
                label=f"− {NAMES[COMPOUND_METHOD[label]]} on l(1 + ρ)",
            )
        axis.axhline(EXACT_ZERO, color="0.6", linestyle=":")
        axis.set_ylim(EXACT_ZERO / 3, 3)
        axis.set_title(f"{label} (θ_engine − θ_method)", fontsize=10)
        axis.set_xlabel("t, s")
        axis.set_ylabel("|Δθ|, rad; 0 drawn at 1e-17")
        axis.legend(fontsize=7, loc="center right")
        axis.grid(True, alpha=0.3)
    figure.suptitle(f"each engine against the four methods, h = {study.h:g} s")
    return figure


def _second_nearest(row: dict[str, float]) -> tuple[str, float]:
    """The method second nearest to an engine, and its distance."""
    method = sorted(row, key=row.get)[1]
    return NAMES[method], row[method]


def engines_caption(study: EngineStudy) -> str:
    """What to see in :func:`draw_engines`, with the measured differences."""
    d = study.differences
    steps = {label: identical_steps(diff) for label, diff in study.compound_differences.items()}
    largest = {label: float(diff.max()) for label, diff in study.compound_differences.items()}
    ulps = max(largest.values()) / float(np.spacing(1.0))
    mujoco_bullet = float(np.max(np.abs(study.engines[MUJOCO_EULER] - study.engines[BULLET])))
    n = len(study.times)
    next_name, next_distance = _second_nearest(d[MUJOCO_EULER])
    rk4_next_name, rk4_next_distance = _second_nearest(d[MUJOCO_RK4])
    pymunk_nearest = min(d[PYMUNK], key=d[PYMUNK].get)
    return (
        f"Each panel is one engine, each line its distance from one textbook method, "
        f"sample by sample; an exact zero is drawn at {EXACT_ZERO:g}. MuJoCo's Euler and "
        f"Bullet's multibody are symplectic Euler: at most "
        f"{d[MUJOCO_EULER]['symplectic_euler']:.2g} and {d[BULLET]['symplectic_euler']:.2g} "
        f"rad from it, against {next_distance:.2g} rad from the next nearest method "
        f"({next_name}). What is left is the engines' bob: MuJoCo accepts no body inertia "
        f"below a floor, so the bob has ρ = I/(m l²) = {study.inertia_ratio:.2g} (Bullet's "
        f"model takes the same), its period is √(1 + ρ) longer and the phase difference "
        f"grows with time. Run on that same compound pendulum, length l(1 + ρ) (black), "
        f"symplectic Euler agrees with MuJoCo and with Bullet bit for bit for the first "
        f"{steps[MUJOCO_EULER]} and {steps[BULLET]} of {n} samples, and after that differs "
        f"by at most {largest[MUJOCO_EULER]:.2g} and {largest[BULLET]:.2g} rad: "
        f"{ulps:.0f} units in the last place of 1 or fewer, the size of rounding, not of a "
        f"different method. MuJoCo and Bullet differ from each other by at most "
        f"{mujoco_bullet:.2g} rad. MuJoCo's RK4 is the classical RK4: "
        f"{d[MUJOCO_RK4]['rk4']:.2g} rad from the textbook's ({rk4_next_distance:.2g} from "
        f"{rk4_next_name}), and {largest[MUJOCO_RK4]:.2g} rad on the compound pendulum, "
        f"bit for bit for the first {steps[MUJOCO_RK4]} samples. pymunk, a free 2-D body held "
        f"on a pin joint by an iterative impulse solver, is none of the four: "
        f"{d[PYMUNK][pymunk_nearest]:.2g} rad from the nearest ({NAMES[pymunk_nearest]})."
    )


# --- the lesson ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Part:
    """One part of the lesson: prose, a study, its figures and tables."""

    title: str
    """Heading."""
    text: tuple[str, ...]
    """Paragraphs for the student, before the figures."""
    study: Callable[[], object]
    """Computes the part's data from runs."""
    figures: tuple[tuple[str, Callable, Callable], ...]
    """(file name, draw, caption) per figure; draw and caption take the study."""
    tables: tuple[Callable, ...] = ()
    """Functions of the study returning a :class:`Table`."""


PARTS = (
    Part(
        "Local and global error: the orders 1, 1, 2, 4",
        (
            "An integrator replaces the motion by steps of size h. The error of one step "
            "started on the exact solution is the local error; the error after many steps, "
            "at a fixed time T, is the global error. A method of order p has a local error "
            "O(h^(p+1)) and, because about T/h local errors add up, a global error O(h^p).",
            "We measure both on the pendulum θ̈ = −sin θ (g = l = 1) with mechval's textbook "
            "engine, each point one run through mechval's runner (as `mechval run --engine "
            "textbook` makes them), and fit the slope of log(error) against log(h) with "
            "mechval.sweep.fit_orders, as the report does.",
        ),
        order_study,
        (
            ("orders.png", draw_orders, orders_caption),
            ("work_precision.png", draw_work_precision, work_precision_caption),
        ),
    ),
    Part(
        "Energy: growth, bounded oscillation, and the modified energy",
        (
            "Explicit Euler moves q with the old velocity and p with the old force. For the "
            "pendulum each step adds about (h²/2)(sin²q + p² cos q) to the energy, positive on "
            "average over a swing: the energy grows swing after swing. Symplectic Euler "
            "kicks first (p ← p − h sin q) and then drifts with the new velocity "
            "(q ← q + h p); it preserves phase-space area, and its energy error stays bounded "
            "in every run of this lesson (10⁴ periods of the oscillator in the next part).",
            "Why bounded? Backward error analysis: symplectic Euler is, up to O(h²), the exact "
            "flow of a modified Hamiltonian H̃ = H + h H₁. Expanding one step, "
            "H(q', p') − H(q, p) = (h²/2)(p² cos q − sin² q) + O(h³) and, for C = p sin q, "
            "C(q', p') − C(q, p) = h(p² cos q − sin² q) + O(h²); so H₁ = −C/2 and "
            "H̃ = p²/2 − cos q − (h/2) p sin q changes by O(h³) a step. (For the other "
            "variant, drift first and then kick, the sign of H₁ flips.) E = H̃ + (h/2) p sin q "
            "therefore oscillates at O(h) around a value that does not drift.",
        ),
        energy_study,
        (
            ("energy_growth.png", draw_energy_growth, energy_growth_caption),
            ("modified_energy.png", draw_modified_energy, modified_energy_caption),
        ),
    ),
    Part(
        "Long-time behaviour: 10⁴ periods",
        (
            "A few periods cannot tell a bounded energy error from a slow drift. The linear "
            "oscillator q̈ = −q (ω = 1, E = (p² + q²)/2) is cheap enough to follow for 10⁴ "
            "periods with the four updates written out in plain Python "
            "(mechval.teach.explicit_euler_step, symplectic_euler_step, leapfrog_step, "
            "rk4_step):",
            "explicit Euler: q' = q + h p, p' = p + h F(q);  symplectic Euler: p' = p + h F(q), "
            "q' = q + h p';  leapfrog (velocity Verlet): p½ = p + (h/2) F(q), q' = q + h p½, "
            "p' = p½ + (h/2) F(q');  RK4: four slopes k₁…k₄ at t, t + h/2, t + h/2, t + h, "
            "combined as (k₁ + 2k₂ + 2k₃ + k₄)/6.",
            "On the oscillator each update is a linear map (q', p') = M (q, p), and det M is the "
            "factor by which one step scales phase-space area.",
        ),
        long_time_study,
        (("long_time.png", draw_long_time, long_time_caption),),
    ),
    Part(
        "Global error against time: linear and quadratic growth",
        (
            "The order says how the error at a fixed time shrinks with h; over a long run it "
            "matters how the error grows with t. Back on the pendulum, whose period depends "
            "on its energy: velocity Verlet (symplectic) and RK4 (not), each at a step where "
            "its error stays well above round-off, followed for 200 exact periods.",
        ),
        growth_study,
        (("error_growth.png", draw_growth, growth_caption),),
    ),
    Part(
        "Stability: the largest step",
        (
            "Too large a step and a run grows without bound whatever the method's order. On "
            "the oscillator the limit is a property of M(h): the run is bounded when no "
            "eigenvalue of M has modulus above 1. Each method is run for a few dozen steps "
            "just inside and just outside its limit (2 % either side), both runs at once "
            "(the step functions take numpy arrays).",
        ),
        stability_study,
        (("stability.png", draw_stability, stability_caption),),
    ),
    Part(
        "The phase portrait",
        (
            "The phase plane (θ, θ̇) shows the whole motion at once: an exact swing is a "
            "closed curve H = const, and the separatrix H = 1 divides swinging from turning "
            "over the top. A large step makes each method's character visible within a few "
            "periods.",
        ),
        portrait_study,
        (("phase_portrait.png", draw_portrait, portrait_caption),),
    ),
    Part(
        "The period against amplitude",
        (
            "The exact period from rest at θ0 is 4K(k), k = sin(θ0/2) in these units: 2π for "
            "small swings, and infinite at θ0 = π. Each method's period is measured from its "
            "crossings of θ = 0 over two whole periods, at one h.",
        ),
        period_study,
        (("period_vs_amplitude.png", draw_periods, periods_caption),),
    ),
    Part(
        "The engines among the four methods",
        (
            "The same pendulum in MuJoCo (integrator Euler, and RK4), in Bullet as a "
            "reduced-coordinate multibody, and in pymunk (a 2-D body on a pin joint), at the "
            "same h and from the same start, compared sample by sample with the four textbook "
            "methods.",
        ),
        engine_study,
        (("engines.png", draw_engines, engines_caption),),
        (engine_table,),
    ),
)


def sections(parts=PARTS) -> list[Section]:
    """Every part computed and drawn, as report sections."""
    result = []
    for part in parts:
        study = part.study()
        result.append(
            Section(
                title=part.title,
                text=part.text,
                tables=tuple(table(study) for table in part.tables),
                figures=tuple(
                    Figure(filename, caption(study), png(draw(study)))
                    for filename, draw, caption in part.figures
                ),
            )
        )
    return result


TITLE = "A lesson on integrator error: the pendulum"
INTRO_TITLE = "About this lesson"
INTRO = (
    "How four textbook integrators (explicit Euler, symplectic Euler, velocity Verlet, "
    "RK4) err on the pendulum, measured against its exact solution, and where the engines' "
    "own integrators sit among them. Units g = l = m = 1: H = p²/2 − cos q, small swings "
    "take 2π s. Every number here was computed when the lesson was built "
    "(`mechval teach`); the notebook docs/integrator_error.ipynb runs the same functions "
    "of mechval.teach."
)


def write_lesson(out: str | Path, *, force: bool = False) -> Path:
    """Compute every part and write index.html, README.md and the PNGs into ``out``."""
    intro = Section(title=INTRO_TITLE, text=(INTRO,))
    return write_report(out, TITLE, [intro, *sections(), exercise_section()], force=force)


def exercise_section() -> Section:
    """The notebook's exercises as plain paragraphs for the pages."""
    text = (
        exercises()
        .removeprefix("## Exercises\n\n")
        .replace("the cell after the answers checks", "the notebook checks")
        .replace("**", "")
        .replace("*Answer:*", "Answer:")
    )
    return Section(
        title="Exercises",
        text=tuple(line.strip() for line in text.splitlines() if line.strip()),
    )


# --- the notebook ------------------------------------------------------------------------------


def show(figure: MplFigure, caption: str) -> None:
    """Display a figure and its caption in a notebook."""
    from IPython.display import Image, Markdown, display

    display(Image(png(figure)), Markdown(f"*{caption}*"))


def show_table(table: Table) -> None:
    """Display a table in a notebook, as Markdown."""
    from IPython.display import Markdown, display

    lines = [
        f"**{table.caption}**",
        "",
        "| " + " | ".join(markdown_cell(h) for h in table.headers) + " |",
        "|" + " --- |" * len(table.headers),
        *("| " + " | ".join(markdown_cell(c) for c in row) + " |" for row in table.rows),
    ]
    display(Markdown("\n".join(lines)))


def _cell(kind: str, source: str) -> dict:
    cell = {"cell_type": kind, "metadata": {}, "source": source.splitlines(keepends=True)}
    if kind == "code":
        cell.update(execution_count=None, outputs=[])
    return cell


CODE_CHECK = """
# The same updates as mechval.teach's, and on the pendulum (F = −sin q) as one step of the
# textbook engine that the lesson's other parts run.
for method, mine in [("explicit_euler", explicit_euler_step),
                     ("symplectic_euler", symplectic_euler_step),
                     ("velocity_verlet", leapfrog_step), ("rk4", rk4_step)]:
    assert mine(0.3, -0.7, 0.1) == teach.STEPS[method](0.3, -0.7, 0.1)
    engine = teach.textbook(method, 0.1, 0.1, 2.0, 0.5).trajectory
    q, p = mine(2.0, 0.5, 0.1, force=lambda q: -np.sin(q))
    assert np.allclose((q, p), (engine["theta"][-1], engine["theta_dot"][-1]), rtol=1e-14)
print("the four updates agree with mechval.teach and with the textbook engine")
"""


def exercises() -> str:
    """The exercises and their answers, each answer's number computed here (the notebook's
    next cell checks them against runs)."""
    h2 = 2 * math.pi / 40
    q, p = oscillate("explicit_euler", h2, 40)
    h3 = 0.5
    return EXERCISES.format(
        rk4_limit=2 * math.sqrt(2),
        h2_squared=h2 * h2,
        growth=float(q[-1] ** 2 + p[-1] ** 2),
        phi=1 - h3 * h3 / 2,
        period_error=h3 / math.acos(1 - h3 * h3 / 2) - 1,
        leading=-h3 * h3 / 24,
    )


EXERCISES = (
    "## Exercises\n\n"
    "Each answer is below its question, and the cell after the answers checks them against "
    "runs.\n\n"
    "1. **RK4's stability limit.** On the oscillator one RK4 step multiplies q + i p by "
    "R = 1 − h²/2 + h⁴/24 − i(h − h³/6) (ω = 1), so E is multiplied by |R|² = det M. Show "
    "|R|² = 1 − h⁶/72 + h⁸/576 and find the largest stable ωh.  \n"
    "   *Answer:* |R|² = 1 when h⁸/576 = h⁶/72, that is h² = 8: ωh = 2√2 ≈ {rk4_limit:.4f}; below "
    "it |R| < 1 and RK4 damps.\n"
    "2. **Explicit Euler's energy per period.** Its map has det M = 1 + h², and it is a "
    "rotation scaled by √det M. By what factor does E grow in one period of 40 steps at "
    "h = 2π/40?  \n"
    "   *Answer:* (1 + h²)⁴⁰ = (1 + {h2_squared:.5f})⁴⁰ = {growth:.3f}: more than doubled "
    "every period.\n"
    "3. **Symplectic Euler's period.** Its map has trace 2 − h² and det 1, so its "
    "eigenvalues are e^(±iφ) with cos φ = 1 − h²/2: one step turns the phase by φ instead "
    "of h. What is the relative period error at ωh = 0.5?  \n"
    "   *Answer:* T/T_exact − 1 = h/φ − 1 = 0.5/arccos({phi:g}) − 1 = {period_error:+.4f}: "
    "the method runs fast; the leading term −h²/24 = {leading:+.4f} is the small-swing "
    "error of the period part, the rest is higher order."
)

EXERCISE_CHECK = """
import math

import numpy as np

# 1. RK4's |R|² against its map's determinant, and the limit found by bisection.
for h in (0.5, 1.3, 2.7):
    assert np.isclose(np.linalg.det(teach.step_matrix("rk4", h)), 1 - h**6 / 72 + h**8 / 576)
assert abs(teach.stability_limit("rk4") - 2 * math.sqrt(2)) < 1e-9

# 2. One period of explicit Euler: E/E0 from a run against (1 + h²)^40.
h = 2 * math.pi / 40
q, p = teach.oscillate("explicit_euler", h, 40)
assert np.isclose(q[-1] ** 2 + p[-1] ** 2, (1 + h * h) ** 40, rtol=1e-12)
print(f"2. E/E0 after one period: {q[-1] ** 2 + p[-1] ** 2:.4f}")

# 3. Symplectic Euler's period at h = 0.5 from the upward zero crossings of a 4000-step run
# (linear interpolation between steps; the spread of ~300 crossings makes it good to 1e-4).
h = 0.5
q, _ = teach.oscillate("symplectic_euler", h, 4000)
up = np.flatnonzero((q[:-1] < 0) & (q[1:] >= 0))
crossings = h * (up + q[up] / (q[up] - q[up + 1]))
measured = (crossings[-1] - crossings[0]) / (len(crossings) - 1)
predicted = 2 * math.pi * h / math.acos(1 - h * h / 2)
assert abs(measured / predicted - 1) < 1e-3
print(f"3. period error: measured {measured / (2 * math.pi) - 1:+.5f}, "
      f"predicted {predicted / (2 * math.pi) - 1:+.5f}")
"""


def notebook() -> dict:
    """The lesson as a Jupyter notebook (nbformat 4, no outputs): the same prose, and code
    cells that call this module's functions."""
    cells = [
        _cell("markdown", f"# {TITLE}\n\n## 1. {INTRO_TITLE}\n\n{INTRO}"),
        _cell("code", "from mechval import teach"),
    ]
    for index, part in enumerate(PARTS, start=2):  # as numbered in the lesson's pages
        name = part.study.__name__
        cells.append(_cell("markdown", f"## {index}. {part.title}\n\n" + "\n\n".join(part.text)))
        if part.study is long_time_study:  # the updates, to read and run
            source = "\n\n".join(
                inspect.getsource(f).strip()
                for f in (spring, explicit_euler_step, symplectic_euler_step, leapfrog_step,
                          rk4_step)
            )  # fmt: skip
            cells.append(
                _cell("code", "import numpy as np\n\n\n" + source + "\n\n" + CODE_CHECK.strip())
            )
        code = [f"{name.removesuffix('_study')} = teach.{name}()"]
        variable = name.removesuffix("_study")
        for _, draw, caption in part.figures:
            code.append(
                f"teach.show(teach.{draw.__name__}({variable}), "
                f"teach.{caption.__name__}({variable}))"
            )
        for table in part.tables:
            code.append(f"teach.show_table(teach.{table.__name__}({variable}))")
        cells.append(_cell("code", "\n".join(code)))
    cells.append(_cell("markdown", exercises()))
    cells.append(_cell("code", EXERCISE_CHECK.strip()))
    return {
        "cells": cells,
        "metadata": {
            "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
            "language_info": {"name": "python"},
        },
        "nbformat": 4,
        "nbformat_minor": 4,
    }


def notebook_text() -> str:
    """:func:`notebook` as the JSON text of an .ipynb file."""
    return json.dumps(notebook(), indent=1, ensure_ascii=False) + "\n"


def write_notebook(path: str | Path) -> Path:
    """Write :func:`notebook_text` to ``path`` (its folder made if missing)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(notebook_text(), encoding="utf-8")
    return path
