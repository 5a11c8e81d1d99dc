"""Long-time behaviour: the four updates on the oscillator for 10⁴ periods, the energy error
period by period, and each one-step map's determinant that decides bounded or drifting."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure as MplFigure

from mechval.engines.textbook import METHODS
from mechval.teach.common import COLOURS, NAMES, Part, single_axes
from mechval.teach.oscillator import STEPS, step_matrix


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
    figure, axis = single_axes(9, 4.8)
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


PART = Part(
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
)
