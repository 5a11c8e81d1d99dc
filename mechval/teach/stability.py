"""Stability, the largest step: each method on the oscillator just inside and just outside the
limit its one-step map's eigenvalues set."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure as MplFigure

from mechval.engines.textbook import METHODS
from mechval.teach.common import COLOURS, NAMES, Part, figure_grid
from mechval.teach.oscillator import growth_per_step, oscillate, stability_limit, step_matrix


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
    figure, axes = figure_grid(11, 7.0, columns=2, rows=2)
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


PART = Part(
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
)
