"""The phase portrait: the four methods' orbits (θ, θ̇) at a large step, against the exact
orbit, the separatrix and symplectic Euler's level set of H̃."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure as MplFigure

from mechval.engines.textbook import METHODS
from mechval.teach.common import (
    COLOURS,
    NAMES,
    UNITS,
    Part,
    energy,
    exact_motion,
    exact_period,
    figure_grid,
    modified_energy,
    range_of,
    swing_means,
    textbook,
    upward_crossings,
    whole_steps,
)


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
    motion = exact_motion(0.0, speed)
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
    motion = exact_motion(theta0)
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
    figure, axes = figure_grid(10, 7.5, columns=2, rows=2)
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
    ups = upward_crossings(q)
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
        f"(the range of its H {range_of(study.energies[m]):.2g})"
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
        f"{range_of(modified):.2g} against "
        f"H's {range_of(study.energies['symplectic_euler']):.2g}; at this large h the O(h²) "
        f"rest is what is left. Verlet's and RK4's lie on the exact one at this scale. "
        f"{rk4_text}"
    )


PART = Part(
    "The phase portrait",
    (
        "The phase plane (θ, θ̇) shows the whole motion at once: an exact swing is a "
        "closed curve H = const, and the separatrix H = 1 divides swinging from turning "
        "over the top. A large step makes each method's character visible within a few "
        "periods.",
    ),
    portrait_study,
    (("phase_portrait.png", draw_portrait, portrait_caption),),
)
