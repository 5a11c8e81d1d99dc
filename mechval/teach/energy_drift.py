"""Energy: explicit Euler's grows swing after swing, symplectic Euler's oscillates without
drift, and the modified energy H̃ = H − (h/2) p sin q that symplectic Euler conserves to O(h²)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure as MplFigure

from mechval.teach.common import (
    COLOURS,
    Part,
    energy,
    exact_period,
    figure_grid,
    fitted_slope,
    label_steps,
    modified_energy,
    range_of,
    single_axes,
    swing_means,
    textbook,
    whole_steps,
)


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
        energy_ranges.append(range_of(energy(q, p)))
        modified_ranges.append(range_of(modified_energy(q, p, dt)))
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
    figure, axis = single_axes(9, 4.2)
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
    figure, axes = figure_grid(11, 4.4, columns=2)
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
    label_steps(right, study.dts)
    right.set_ylabel("max − min over the run, m g l")
    right.set_title("how the ranges shrink with h")
    right.legend(fontsize=8)
    for axis in (left, right):
        axis.grid(True, alpha=0.3)
    return figure


def modified_energy_caption(study: EnergyStudy) -> str:
    """What to see in :func:`draw_modified_energy`."""
    ratio = range_of(study.symplectic_energy) / range_of(study.symplectic_modified)
    return (
        f"Symplectic Euler does not conserve E, but it nearly conserves a modified energy "
        f"H̃ = H − (h/2) p sin q. Left, at h = {study.h:g} s: E oscillates with a range of "
        f"{range_of(study.symplectic_energy):.3g} m g l while H̃ stays flat, its range "
        f"{range_of(study.symplectic_modified):.3g} m g l, {ratio:.0f} times smaller. Right, "
        f"the ranges against h: E's shrinks as h¹ (fitted slope {study.energy_slope:.2f}), "
        f"H̃'s as h² (slope {study.modified_slope:.2f}): H̃ is conserved to O(h²), and E "
        f"differs from it by the O(h) term (h/2) p sin q, which goes up and down with the "
        f"swing."
    )


PART = Part(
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
)
