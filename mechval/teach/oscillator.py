"""The update equations, on the linear oscillator.

The four methods written out in a few lines each, for the student to read and run: the
linear oscillator q̈ = −q (ω = 1, H = (p² + q²)/2) is cheap enough to follow for 10⁴
periods, and every method is a linear map of (q, p) on it, so its growth per step is a
number to compute. The functions take numpy arrays as well as floats (one run per element).
The long-time and stability studies and the exercises run them.
"""

from __future__ import annotations

import numpy as np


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
