"""Global error against time on the pendulum: linear growth for velocity Verlet (symplectic),
quadratic for RK4 (its energy drifts, and the pendulum's period depends on its energy)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure as MplFigure

from mechval.teach.common import (
    COLOURS,
    NAMES,
    Part,
    energy,
    exact_motion,
    exact_period,
    fitted_slope,
    range_of,
    single_axes,
    textbook,
    whole_steps,
)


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
    motion = exact_motion(theta0)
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
        spread[method] = range_of(e[which == 0])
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
    figure, axis = single_axes(9, 4.6)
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


PART = Part(
    "Global error against time: linear and quadratic growth",
    (
        "The order says how the error at a fixed time shrinks with h; over a long run it "
        "matters how the error grows with t. Back on the pendulum, whose period depends "
        "on its energy: velocity Verlet (symplectic) and RK4 (not), each at a step where "
        "its error stays well above round-off, followed for 200 exact periods.",
    ),
    growth_study,
    (("error_growth.png", draw_growth, growth_caption),),
)
