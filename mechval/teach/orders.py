"""Local and global error, the orders 1, 1, 2, 4: the four methods' errors against the step
h, after one step and at a fixed time, and what a global error costs in force evaluations
(work against precision)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure as MplFigure

from mechval.engines.textbook import METHODS
from mechval.runner import RunRecord
from mechval.scenarios import SCENARIOS
from mechval.sweep import fit_orders
from mechval.teach.common import (
    COLOURS,
    NAMES,
    Part,
    exact_motion,
    figure_grid,
    label_steps,
    single_axes,
    textbook,
)
from mechval.teach.oscillator import EVALUATIONS

TEXTBOOK_ORDER = {"explicit_euler": 1, "symplectic_euler": 1, "velocity_verlet": 2, "rk4": 4}
"""The orders the textbooks state (the theory the measured slopes are read against)."""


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
    reference = exact_motion(theta0)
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
    figure, axes = figure_grid(11, 4.6, columns=2)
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
        label_steps(axis, dts)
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
    figure, axis = single_axes(9, 4.6)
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


PART = Part(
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
)
