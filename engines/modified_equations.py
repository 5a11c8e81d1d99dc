"""The modified equations of the textbook methods (:mod:`~mechval.engines.textbook`): the
flow each method's steps follow, for the bands' error models of scenarios whose textbook
ODE q̈ = a(q, q̇) is nonlinear (the rotating parabola's bead, the winding string), where no
one-step map in closed form predicts the error.

Tests: tests/engines/test_modified_equations.py (each method's own linear map); the
scenarios' tests hold each model against the method's runs.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

Jet = Callable[[float, float], tuple[float, ...]]
"""``jet(q, v)``: (a, a_q, a_v, a_qq, a_qv, a_vv), the acceleration and its partial
derivatives to second order."""


def modified_equation(method: str, h: float, jet: Jet) -> Callable:
    """The right-hand side (q, v) → (q̇, v̇) of ``method``'s modified equation at step h
    for q̈ = a(q, v) (Hairer, Lubich & Wanner, Geometric Numerical Integration, IX.1):
    the flow the method's steps follow to O(h^{p+1}) per step, p its order, found by
    matching its one-step map's Taylor series. ``jet(q, v)`` gives (a, a_q, a_v, a_qq,
    a_qv, a_vv); along the flow ȧ = a_q v + a_v a and ä = a_qq v² + 2 a_qv v a + a_vv a² +
    a_q a + a_v ȧ.

    - explicit Euler: q̇ = v − (h/2) a + (h²/3) ȧ, v̇ = a − (h/2) ȧ + h² (ä/12 + a_q a/4 +
      a_v ȧ/4), to second order;
    - symplectic Euler (velocity first): q̇ = v + (h/2) a − (h²/6) ȧ,
      v̇ = a − (h/2) ȧ + h² (ä/12 − a_q a/4 + a_v ȧ/4), to second order (on a(q) = −Ω² q
      its frequency is Ω (1 + (Ωh)²/24), the method's exact one);
    - velocity Verlet as :mod:`~mechval.engines.textbook` steps it (the end acceleration
      taken at the Euler-predicted velocity and reused by the next step):
      q̇ = v − (h²/6) ȧ, v̇ = a + h² (ä/12 − a_v ȧ/2), to second order.
    """

    def rhs(t, y):
        q, v = y
        a, a_q, a_v, a_qq, a_qv, a_vv = jet(q, v)
        a_dot = a_q * v + a_v * a
        a_ddot = a_qq * v * v + 2.0 * a_qv * v * a + a_vv * a * a + a_q * a + a_v * a_dot
        if method == "explicit_euler":
            return (
                v - 0.5 * h * a + h * h / 3.0 * a_dot,
                a - 0.5 * h * a_dot + h * h * (a_ddot / 12.0 + 0.25 * (a_q * a + a_v * a_dot)),
            )
        if method == "symplectic_euler":
            return (
                v + 0.5 * h * a - h * h / 6.0 * a_dot,
                a - 0.5 * h * a_dot + h * h * (a_ddot / 12.0 - 0.25 * (a_q * a - a_v * a_dot)),
            )
        if method == "velocity_verlet":
            return (v - h * h / 6.0 * a_dot, a + h * h * (a_ddot / 12.0 - 0.5 * a_v * a_dot))
        raise ValueError(f"no modified equation for method {method!r}")

    return rhs


def modified_motion(
    method: str,
    dt: float,
    jet: Jet,
    start: Sequence[float],
    duration: float,
    *,
    rtol: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, q, v): ``method``'s modified equation at step ``dt`` (:func:`modified_equation`)
    from ``start`` = (q0, v0), solved by DOP853 at ``rtol`` (atol 1e-14) and sampled every
    dt over ``duration``, as a run of the method would be."""
    times = dt * np.arange(round(duration / dt) + 1)
    solution = solve_ivp(
        modified_equation(method, dt, jet),
        (0.0, times[-1]),
        tuple(start),
        method="DOP853",
        rtol=rtol,
        atol=1e-14,
        t_eval=times,
    )
    q, v = solution.y
    return times, q, v
