"""A ball or cylinder on an incline under Coulomb friction, exactly: docs/physics.md §11.

A round body of mass m, radius r and moment of inertia κ m r² about its axis (κ = 0.4 a
solid sphere, 0.5 a cylinder, 2/3 a spherical shell, 1 a hoop) moves down a plane inclined
at α with speed v and spin ω (ω r = v is rolling). The slip speed s = v − ω r of the contact
point decides the friction:

- s ≠ 0: kinetic friction μ m g cos α against the slip, so v̇ = g sin α ∓ μ g cos α,
  ω̇ = ±μ g cos α/(κ r), ṡ = g sin α ∓ μ g cos α (1 + 1/κ) (upper signs for s > 0);
- s = 0: it rolls, v̇ = g sin α/(1 + κ), iff the friction this needs, κ m g sin α/(1 + κ),
  is at most μ m g cos α: μ >= tan α κ/(1 + κ); else it slips forward at once, v̇ =
  g (sin α − μ cos α).

From a slip, ṡ drives s towards 0 (where it rolls at t*) unless s > 0 and the body cannot
roll, when s grows without bound. Every phase has constant accelerations, so the motion is
two parabolas (:func:`rolling_motion`). On the level from spin 0 and speed v0:
t* = v0/((1 + 1/κ) μ g), v* = v0/(1 + κ).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ._checks import STANDARD_GRAVITY, as_finite, as_in_range, as_nonnegative, as_positive


def _check(angle, friction, kappa) -> tuple[float, float, float]:
    angle = float(as_in_range("angle", angle, 0.0, math.pi / 2, closed="left"))
    friction = float(as_nonnegative("friction", friction))
    kappa = float(as_in_range("kappa", kappa, 0.0, 1.0, closed="right"))
    return angle, friction, kappa


def rolling_threshold(angle: float, kappa: float) -> float:
    """The least μ that holds a rolling body: tan α κ/(1 + κ)."""
    angle, _, kappa = _check(angle, 0.0, kappa)
    return math.tan(angle) * kappa / (1.0 + kappa)


def rolls(angle: float, friction: float, kappa: float) -> bool:
    """Whether a rolling body keeps rolling: μ >= tan α κ/(1 + κ)."""
    angle, friction, kappa = _check(angle, friction, kappa)
    return friction >= rolling_threshold(angle, kappa)


def rolling_acceleration(angle: float, kappa: float, g: float = STANDARD_GRAVITY) -> float:
    """The rolling body's acceleration down the slope: g sin α/(1 + κ), m/s²."""
    angle, _, kappa = _check(angle, 0.0, kappa)
    return float(as_positive("g", g)) * math.sin(angle) / (1.0 + kappa)


def slipping_acceleration(angle: float, friction: float, g: float = STANDARD_GRAVITY) -> float:
    """The acceleration of a body slipping forward (s > 0): g (sin α − μ cos α), m/s²."""
    angle, friction, _ = _check(angle, friction, 1.0)
    return float(as_positive("g", g)) * (math.sin(angle) - friction * math.cos(angle))


def spin_up(angle: float, friction: float, kappa: float, radius: float, g=STANDARD_GRAVITY):
    """The angular acceleration of a body slipping forward: μ g cos α/(κ r), rad/s²."""
    angle, friction, kappa = _check(angle, friction, kappa)
    radius, g = float(as_positive("radius", radius)), float(as_positive("g", g))
    return friction * g * math.cos(angle) / (kappa * radius)


class Phase(NamedTuple):
    """One phase of constant accelerations."""

    acceleration: float
    """v̇, m/s²."""
    angular_acceleration: float
    """ω̇, rad/s²."""
    rolling: bool
    """Whether the body rolls (s = 0) through it."""


class RollingMotion(NamedTuple):
    """The exact motion at the times asked for, and its transition."""

    x: np.ndarray | float
    """Distance down the slope, m."""
    v: np.ndarray | float
    """Speed down the slope, m/s."""
    omega: np.ndarray | float
    """Spin, rad/s (ω r = v is rolling)."""
    dissipated: np.ndarray | float
    """Energy friction has turned into heat, J."""
    roll_time: float
    """t*, when the slip ends, s: 0 from a rolling start, inf where it never rolls."""
    roll_speed: float
    """v(t*), m/s; nan where it never rolls."""
    first: Phase
    """The phase from t = 0."""
    second: Phase
    """The phase from t* (the first one again where t* is 0 or inf)."""


def phase(angle, friction, kappa, radius, g, slip: float) -> Phase:
    """The phase of a body whose slip is ``slip`` (its sign), or that rolls (0)."""
    pull, grip = g * math.sin(angle), friction * g * math.cos(angle)
    if slip == 0.0 and friction >= math.tan(angle) * kappa / (1.0 + kappa):
        a = pull / (1.0 + kappa)
        return Phase(a, a / radius, True)
    sign = 1.0 if slip >= 0.0 else -1.0  # from rolling it can only slip forward
    return Phase(pull - sign * grip, sign * grip / (kappa * radius), False)


def rolling_motion(
    times,
    angle: float,
    friction: float,
    kappa: float,
    radius: float,
    speed: float = 0.0,
    spin: float = 0.0,
    *,
    mass: float = 1.0,
    g: float = STANDARD_GRAVITY,
) -> RollingMotion:
    """The exact motion from speed v0 = ``speed`` and spin ω0 = ``spin`` at ``times``.

    The first phase lasts until the slip s = v − ω r reaches 0 (t* = −s0/ṡ where ṡ drives
    s towards 0), then the body rolls (or, where it cannot, slips forward: only from
    s0 < 0); a body that starts rolling rolls, or slips forward from t = 0."""
    angle, friction, kappa = _check(angle, friction, kappa)
    radius, g = float(as_positive("radius", radius)), float(as_positive("g", g))
    mass, speed, spin = float(as_positive("mass", mass)), float(speed), float(spin)
    t = as_finite("times", times)
    slip0 = speed - spin * radius
    first = phase(angle, friction, kappa, radius, g, slip0)
    rate = first.acceleration - first.angular_acceleration * radius  # ṡ in the first phase
    if slip0 == 0.0 or first.rolling:
        t_star = 0.0
    elif slip0 * rate < 0.0:
        t_star = -slip0 / rate
    else:
        t_star = math.inf
    second = phase(angle, friction, kappa, radius, g, 0.0) if math.isfinite(t_star) else first
    if t_star == 0.0:
        first = second
    grip = friction * mass * g * math.cos(angle)
    # Phase one: s(t) = s0 + ṡ t, heat grip ∫|s| dt; phase two from t*: s = ṡ2 (t − t*).
    early = np.minimum(t, t_star)
    late = np.maximum(t - t_star, 0.0) if math.isfinite(t_star) else np.zeros_like(t)
    v1 = speed + first.acceleration * early
    w1 = spin + first.angular_acceleration * early
    x1 = speed * early + 0.5 * first.acceleration * early**2
    heat = grip * np.abs(slip0 * early + 0.5 * rate * early**2)
    rate2 = second.acceleration - second.angular_acceleration * radius
    v = v1 + second.acceleration * late
    omega = w1 + second.angular_acceleration * late
    x = x1 + v1 * late + 0.5 * second.acceleration * late**2
    heat = heat + grip * np.abs(0.5 * rate2 * late**2)
    roll_speed = speed + first.acceleration * t_star if math.isfinite(t_star) else math.nan
    shape = (lambda a: float(a)) if np.ndim(t) == 0 else (lambda a: a)
    return RollingMotion(
        shape(x), shape(v), shape(omega), shape(heat), t_star, roll_speed, first, second
    )


def rolling_ode(angle, friction, kappa, radius, *, g=STANDARD_GRAVITY):
    """The piecewise ODE ẏ = f(t, y), y = (x, v, ω): kinetic friction against the slip
    s = v − ω r, and at s = 0 exactly the rolling rule (roll where friction can hold it,
    else slip forward); for an ODE solver, each phase integrated on its own (the
    right-hand side jumps at s = 0)."""
    angle, friction, kappa = _check(angle, friction, kappa)

    def rhs(t, y, slip_sign):
        now = phase(angle, friction, kappa, radius, g, slip_sign)
        return [y[1], now.acceleration, now.angular_acceleration]

    return rhs
