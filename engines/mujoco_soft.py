"""MuJoCo's soft constraints, as its documentation (Computation: "Soft constraints") and its
engine code define them, for the error models of scenarios whose MuJoCo model is held by an
equality or a limit rather than by a joint (the rotating parabola's curve, the winding
string's length).

A constraint row of residual r is pulled towards the reference acceleration
aref = −b J q̇ − k d(r) r with the impedance d(r) of :func:`impedance`, b = 2/(d_width τ) and
k = 1/(d_width² τ² ζ²) (solref (τ, ζ)), weighted against the unconstrained motion by the
regulariser R = (1 − d)/d · Â; refsafe raises a time constant below two steps to two
(:func:`safe_timeconst`). The scenarios write the law out themselves (their rows differ);
these are the pieces of the engine they share.

Tests: tests/engines/test_mujoco_soft.py; the scenarios' tests read each piece back from
MuJoCo's own rows (efc_KBIP, efc_R) of the built models.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

SEMI_IMPLICIT = ("Euler", "implicit", "implicitfast")
"""MuJoCo's integrators that update the velocity, then the position with the new velocity:
symplectic Euler on the constrained dynamics (implicit and implicitfast differ from Euler
only by the velocity derivatives of passive and actuator forces, and by the Coriolis
terms' for implicit). RK4 is classical fourth-order Runge-Kutta."""


def is_semi_implicit(options: Mapping[str, Any]) -> bool:
    """Whether a run's MuJoCo options step with a :data:`SEMI_IMPLICIT` integrator (Euler
    where none is named, MuJoCo's default)."""
    return options.get("integrator", "Euler") in SEMI_IMPLICIT


def safe_timeconst(timeconst: float, dt: float) -> float:
    """The time constant MuJoCo uses for a solref's ``timeconst`` at step ``dt``, s: its
    refsafe flag (on by default) raises one below 2 dt to 2 dt."""
    return max(timeconst, 2.0 * dt)


def impedance(violation: float, solimp) -> float:
    """MuJoCo's impedance d(r) of a constraint violated by r (``getimpedance`` in its
    engine_core_constraint.c): d0 at r = 0 rising to d_width at |r| >= width along two
    power-law pieces that meet at the midpoint."""
    d0, d_width, width, mid, power = solimp
    if d0 == d_width or width <= 1e-15:
        return 0.5 * (d0 + d_width)
    x = abs(violation) / width
    if x >= 1.0:
        return d_width
    if power == 1.0:
        y = x
    elif x <= mid:
        y = x**power / mid ** (power - 1)
    else:
        y = 1.0 - (1.0 - x) ** power / (1.0 - mid) ** (power - 1)
    return d0 + y * (d_width - d0)
