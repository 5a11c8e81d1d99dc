"""Coulomb friction, exactly: docs/physics.md §2.

Static friction holds a contact iff |φ_T| <= f_s |φ_N|; sliding friction is
|φ_T| = f_d |φ_N| against the sliding velocity. docs/physics.md asks 0 < f_d < f_s; here
0 <= f_d <= f_s is accepted, because engines (pymunk, Bullet) often use one coefficient
for both, and f_d = 0 is the frictionless limit.

Three situations:

- a block on a plane inclined at α: it sticks iff tan α <= f_s (breakaway angle atan f_s);
  sliding down it accelerates at g(sin α − f_d cos α), sliding up it decelerates at
  g(sin α + f_d cos α); :func:`incline_motion` strings these phases together;
- a body sliding on a level plane from v0 (2-D or 3-D): constant deceleration f_d g along
  −v̂0, so it stops after |v0|/(f_d g) s and |v0|²/(2 f_d g) m on the straight line of v0;
- a particle sliding inside a vertical circle of radius R, θ from the bottom, moving
  towards increasing θ, u = v²: u(θ) = C e^{−2fθ} + a sin θ + b cos θ,
  a = −6gRf/(1+4f²), b = 2gR(1−2f²)/(1+4f²), C = v0² − b, valid while u > 0 and the
  normal force m(u/R + g cos θ) > 0; it ends where it stops or leaves the track.
"""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple

import numpy as np
from scipy import integrate, optimize

from ._checks import (
    STANDARD_GRAVITY,
    as_finite,
    as_in_range,
    as_nonnegative,
    as_positive,
    as_scalar,
    scalar_or_array,
)

# Grid points per revolution when bracketing the end of the circular slide. u and the
# normal force are sums of a decaying exponential and one harmonic of θ, so between two
# grid points 2π/512 apart either can only dip below zero unseen by grazing zero to within
# ~(2π/512)² ≈ 1.5e-4 of its amplitude: such a near-tangency is reported as the next root.
_GRID_PER_TURN = 512


def _check_coefficients(static, dynamic) -> tuple[float, float]:
    static = as_scalar("static_friction", as_nonnegative("static_friction", static))
    dynamic = as_scalar("dynamic_friction", as_nonnegative("dynamic_friction", dynamic))
    if dynamic > static:
        raise ValueError(
            f"dynamic_friction must not exceed static_friction = {static}, got {dynamic}"
        )
    return static, dynamic


# ---------------------------------------------------------------------------------------
# Block on an incline


class InclineMotion(NamedTuple):
    """Motion of a block along an incline, s measured down the slope from its start."""

    s: np.ndarray | float
    """Distance travelled down the slope (negative: up the slope), m, shape of ``t``."""
    v: np.ndarray | float
    """Velocity down the slope, m/s, shape of ``t``."""
    stop_time: float
    """When the block comes to rest (inf if it never does; 0.0 if it never moves)."""
    sticks: bool
    """Whether it stays at rest from ``stop_time`` on (False: it slides down again or
    never stops)."""


def sticks_on_incline(angle, static_friction):
    """Whether a block at rest stays at rest on an incline: tan α <= f_s (docs/physics.md §2).

    Args:
        angle: incline angle α in [0, π/2), rad, any shape.
        static_friction: f_s >= 0, broadcastable with ``angle``.

    Returns:
        bool (array of bool for array input).
    """
    angle = as_in_range("angle", angle, 0.0, np.pi / 2, closed="left")
    static_friction = as_nonnegative("static_friction", static_friction)
    result = np.tan(angle) <= static_friction
    return bool(result) if np.ndim(result) == 0 else result


def breakaway_angle(static_friction):
    """Steepest incline on which a block at rest sticks, α* = atan f_s, rad (§2).

    Args:
        static_friction: f_s >= 0, any shape.
    """
    static_friction = as_nonnegative("static_friction", static_friction)
    return scalar_or_array(np.arctan(static_friction))


def incline_acceleration(angle, dynamic_friction, *, sliding_up: bool = False, g=STANDARD_GRAVITY):
    """Acceleration down the slope of a block sliding on an incline (docs/physics.md §2).

    Sliding down: a = g(sin α − f_d cos α) (negative when friction wins: it slows down).
    Sliding up: a = g(sin α + f_d cos α) > 0 down the slope, i.e. a deceleration of the
    upward motion; friction and gravity then act together.

    Args:
        angle: incline angle α in [0, π/2), rad, any shape.
        dynamic_friction: f_d >= 0, broadcastable with ``angle``.
        sliding_up: which way the block is moving.
        g: gravitational acceleration > 0, m/s².

    Returns:
        Acceleration along the down-slope axis, m/s².
    """
    angle = as_in_range("angle", angle, 0.0, np.pi / 2, closed="left")
    dynamic_friction = as_nonnegative("dynamic_friction", dynamic_friction)
    g = as_positive("g", g)
    sign = 1.0 if sliding_up else -1.0
    return scalar_or_array(g * (np.sin(angle) + sign * dynamic_friction * np.cos(angle)))


def incline_motion(
    t,
    angle: float,
    v0: float,
    *,
    static_friction: float,
    dynamic_friction: float,
    g: float = STANDARD_GRAVITY,
) -> InclineMotion:
    """Position and velocity of a block on an incline, from s = 0 with velocity v0 (§2).

    Phases: moving up (v0 < 0) it decelerates at g(sin α + f_d cos α) until it stops;
    moving down it accelerates at a = g(sin α − f_d cos α), which if negative brings it
    to rest; at rest it stays there iff tan α <= f_s, otherwise it slides down from rest
    with a. On the level (α = 0) friction simply stops it. Within each phase
    s = s_k + v_k τ + ½ a_k τ².

    Args:
        t: times >= 0, s, any shape.
        angle: incline angle α in [0, π/2), rad.
        v0: initial velocity down the slope, m/s (negative: thrown up the slope).
        static_friction: f_s >= 0.
        dynamic_friction: 0 <= f_d <= f_s.
        g: gravitational acceleration > 0, m/s².

    Returns:
        :class:`InclineMotion`.
    """
    angle = as_scalar("angle", as_in_range("angle", angle, 0.0, np.pi / 2, closed="left"))
    v0 = as_scalar("v0", as_finite("v0", v0))
    static, dynamic = _check_coefficients(static_friction, dynamic_friction)
    g = as_scalar("g", as_positive("g", g))
    t = as_nonnegative("t", t)
    sin, cos = np.sin(angle), np.cos(angle)
    down = g * (sin - dynamic * cos)  # acceleration while sliding down
    holds = np.tan(angle) <= static

    # First phase: from v0 until it stops (if it does).
    if v0 == 0:
        first_accel, stop_time = 0.0, 0.0
    else:
        first_accel = g * (sin + dynamic * cos) if v0 < 0 else down
        # It stops only if decelerated (not on a frictionless level, nor when a >= 0 down).
        stop_time = -v0 / first_accel if v0 * first_accel < 0 else np.inf
    tau = np.minimum(t, stop_time)
    s = v0 * tau + 0.5 * first_accel * tau**2
    v = v0 + first_accel * tau
    sticks = bool(np.isfinite(stop_time) and holds)
    if np.isfinite(stop_time):
        v = np.where(t >= stop_time, 0.0, v)
        if not holds:
            # Released from rest on a slope steeper than atan f_s: slides down with a > 0.
            after = np.maximum(t - stop_time, 0.0)
            s = s + 0.5 * down * after**2
            v = v + down * after
    return InclineMotion(scalar_or_array(s), scalar_or_array(v), float(stop_time), sticks)


# ---------------------------------------------------------------------------------------
# Sliding to a stop on a level plane


class PlanarSlide(NamedTuple):
    """A body sliding to rest on a level plane under Coulomb friction."""

    position: np.ndarray
    """Positions, shape ``t.shape + (d,)``, m; constant after ``stop_time``."""
    velocity: np.ndarray
    """Velocities, shape ``t.shape + (d,)``, m/s; zero after ``stop_time``."""
    stop_time: float
    """|v0|/(f_d g), s."""
    stop_distance: float
    """|v0|²/(2 f_d g), m, along the direction of v0."""


def stopping_time(speed, dynamic_friction, *, g=STANDARD_GRAVITY):
    """Time to slide to rest on a level plane, |v0|/(f_d g), s (docs/physics.md §2).

    Args:
        speed: initial speed |v0| >= 0, m/s, any shape.
        dynamic_friction: f_d > 0.
        g: gravitational acceleration > 0, m/s².
    """
    speed = as_nonnegative("speed", speed)
    dynamic_friction = as_positive("dynamic_friction", dynamic_friction)
    g = as_positive("g", g)
    return scalar_or_array(speed / (dynamic_friction * g))


def stopping_distance(speed, dynamic_friction, *, g=STANDARD_GRAVITY):
    """Distance slid to rest on a level plane, |v0|²/(2 f_d g), m (docs/physics.md §2).

    Args:
        speed: initial speed |v0| >= 0, m/s, any shape.
        dynamic_friction: f_d > 0.
        g: gravitational acceleration > 0, m/s².
    """
    speed = as_nonnegative("speed", speed)
    dynamic_friction = as_positive("dynamic_friction", dynamic_friction)
    g = as_positive("g", g)
    return scalar_or_array(speed**2 / (2 * dynamic_friction * g))


def slide_to_stop(
    t, v0, *, dynamic_friction: float, g: float = STANDARD_GRAVITY, x0=None
) -> PlanarSlide:
    """Sliding to rest on a level plane from velocity v0 (docs/physics.md §2).

    Friction −f_d m g v̂ has a fixed direction while the body slides, so the path is the
    straight segment x0 + v̂0 (|v0|τ − ½ f_d g τ²), τ = min(t, |v0|/(f_d g)), whatever
    the direction of v0 (isotropy); after the stop the body stays put (it is on the level,
    so static friction holds it).

    Args:
        t: times >= 0, s, any shape.
        v0: initial velocity in the plane, shape (2,) or (3,), m/s (in 3-D its component
            along the plane's normal must be zero).
        dynamic_friction: f_d > 0.
        g: gravitational acceleration > 0, m/s².
        x0: initial position, shape of ``v0``, m (default the origin).

    Returns:
        :class:`PlanarSlide`.
    """
    v0 = as_finite("v0", v0)
    if v0.shape not in ((2,), (3,)):
        raise ValueError(f"v0 must have shape (2,) or (3,), got shape {v0.shape}")
    x0 = np.zeros_like(v0) if x0 is None else as_finite("x0", x0)
    if x0.shape != v0.shape:
        raise ValueError(f"x0 must have the shape of v0 {v0.shape}, got shape {x0.shape}")
    dynamic = as_scalar("dynamic_friction", as_positive("dynamic_friction", dynamic_friction))
    g = as_scalar("g", as_positive("g", g))
    t = as_nonnegative("t", t)
    speed = float(np.linalg.norm(v0))
    deceleration = dynamic * g
    stop_time = speed / deceleration
    direction = v0 / speed if speed > 0 else np.zeros_like(v0)
    stop_distance = speed**2 / (2 * deceleration)
    tau = np.minimum(t, stop_time)[..., np.newaxis]
    stopped = (t >= stop_time)[..., np.newaxis]
    # After the stop: exactly at rest at exactly the stop distance (no rounding residue).
    distance = np.where(stopped, stop_distance, speed * tau - 0.5 * deceleration * tau**2)
    position = x0 + distance * direction
    velocity = np.where(stopped, 0.0, speed - deceleration * tau) * direction
    return PlanarSlide(position, velocity, stop_time, stop_distance)


# ---------------------------------------------------------------------------------------
# Particle sliding inside a vertical circle


class CircleEnd(StrEnum):
    """How the slide inside the circle ends."""

    STOPS = "stops"
    """u = v² reaches 0 while still pressed on the track (it stops, then may slide back)."""
    LEAVES = "leaves"
    """The normal force reaches 0: the particle leaves the track and flies off."""
    LOOPS = "loops"
    """Neither ever happens (only without friction, f = 0): it loops forever."""


class CircleSlide(NamedTuple):
    """Where the forward slide inside a vertical circle ends."""

    theta: float
    """Angle from the bottom where it ends, rad (may exceed 2π after full loops; inf for
    LOOPS)."""
    end: CircleEnd
    """Which condition ends it."""
    speed_squared: float
    """u = v² there, m²/s²: 0 when it stops, −gR cos θ when it leaves."""


def _circle_constants(v0, radius, friction, g):
    denominator = 1 + 4 * friction**2
    a = -6 * g * radius * friction / denominator
    b = 2 * g * radius * (1 - 2 * friction**2) / denominator
    return a, b, v0**2 - b


def _check_circle(v0, radius, friction, g):
    v0 = as_scalar("v0", as_positive("v0", v0))
    radius = as_scalar("radius", as_positive("radius", radius))
    friction = as_scalar("friction", as_nonnegative("friction", friction))
    g = as_scalar("g", as_positive("g", g))
    return v0, radius, friction, g


def _u(theta, v0, radius, friction, g):
    a, b, c = _circle_constants(v0, radius, friction, g)
    return c * np.exp(-2 * friction * theta) + a * np.sin(theta) + b * np.cos(theta)


def circle_speed_squared(theta, v0: float, radius: float, friction: float, *, g=STANDARD_GRAVITY):
    """u(θ) = v² = C e^{−2fθ} + a sin θ + b cos θ inside a vertical circle (docs/physics.md §2).

    Solves du/dθ + 2fu = −2gR(sin θ + f cos θ) with u(0) = v0²: a = −6gRf/(1+4f²),
    b = 2gR(1−2f²)/(1+4f²), C = v0² − b. Valid for θ up to :func:`circle_slide_end`
    (beyond it the formula is no longer the motion).

    Args:
        theta: angle from the bottom, >= 0, rad, any shape.
        v0: speed at the bottom, > 0, m/s (moving towards increasing θ).
        radius: R > 0, m.
        friction: sliding coefficient f >= 0.
        g: gravitational acceleration > 0, m/s².
    """
    v0, radius, friction, g = _check_circle(v0, radius, friction, g)
    theta = as_nonnegative("theta", theta)
    return scalar_or_array(_u(theta, v0, radius, friction, g))


def circle_normal_force(
    theta, v0: float, radius: float, friction: float, *, mass: float, g=STANDARD_GRAVITY
):
    """Normal force of the track on the particle, N = m(u/R + g cos θ), N (docs/physics.md §2).

    Args:
        theta, v0, radius, friction, g: as in :func:`circle_speed_squared`.
        mass: m > 0, kg.
    """
    v0, radius, friction, g = _check_circle(v0, radius, friction, g)
    mass = as_scalar("mass", as_positive("mass", mass))
    theta = as_nonnegative("theta", theta)
    u = _u(theta, v0, radius, friction, g)
    return scalar_or_array(mass * (u / radius + g * np.cos(theta)))


def _first_root(fun, start: float) -> float:
    """First θ >= start with fun(θ) <= 0 within one turn, bracketed on the grid (or inf)."""
    grid = start + np.linspace(0.0, 2 * np.pi, _GRID_PER_TURN + 1)
    values = fun(grid)
    below = np.flatnonzero(values <= 0)
    if below.size == 0:
        return np.inf
    i = below[0]
    if i == 0:
        return float(grid[0])
    return optimize.brentq(fun, grid[i - 1], grid[i], xtol=1e-15, rtol=4 * np.finfo(float).eps)


def circle_slide_end(
    v0: float, radius: float, friction: float, *, g: float = STANDARD_GRAVITY
) -> CircleSlide:
    """Where a particle sliding inside a vertical circle stops or leaves (docs/physics.md §2).

    It starts at the bottom with speed v0 towards increasing θ. The slide ends at the first
    θ where u(θ) = 0 (it stops) or u/R + g cos θ = 0 (the normal force vanishes and it
    leaves the track), whichever comes first, found by brentq on a grid bracket.

    With f > 0 and C > 0, u(θ + 2π) < u(θ) for every θ, so if a turn has no root the turns
    before it had none: the turn of the end is found by bisection on the number of turns,
    between 0 and the last turn whose top it could pass, C e^{−2fθ} >= 3gR/(1+4f²) at
    θ = π + 2πn (normal force >= 0 at the top). Without friction the particle either ends
    within the first turn or loops forever.

    Args:
        v0: speed at the bottom, > 0, m/s.
        radius: R > 0, m.
        friction: sliding coefficient f >= 0.
        g: gravitational acceleration > 0, m/s².

    Returns:
        :class:`CircleSlide`.
    """
    v0, radius, friction, g = _check_circle(v0, radius, friction, g)
    a, b, c = _circle_constants(v0, radius, friction, g)

    def speed_squared(theta):
        return c * np.exp(-2 * friction * theta) + a * np.sin(theta) + b * np.cos(theta)

    def normal_per_mass_radius(theta):
        return speed_squared(theta) + g * radius * np.cos(theta)  # R·N/m

    def ends_in_turn(turn: int) -> tuple[float, CircleEnd]:
        start = 2 * np.pi * turn
        stop = _first_root(speed_squared, start)
        leave = _first_root(normal_per_mass_radius, start)
        return (stop, CircleEnd.STOPS) if stop <= leave else (leave, CircleEnd.LEAVES)

    turn = 0
    if friction > 0 and c > 0:
        pass_top = 3 * g * radius / (1 + 4 * friction**2)
        last_top = np.log(c / pass_top) / (2 * friction) if c > pass_top else 0.0
        high = int(max(0.0, (last_top - np.pi) / (2 * np.pi))) + 1  # cannot pass this top
        low = -1  # invariant: no end in turns <= low, an end in turn high
        while high - low > 1:
            middle = (low + high) // 2
            if np.isfinite(ends_in_turn(middle)[0]):
                high = middle
            else:
                low = middle
        turn = high
    theta, end = ends_in_turn(turn)
    if not np.isfinite(theta):
        if friction > 0:  # pragma: no cover - excluded by the bound above
            raise RuntimeError("circle_slide_end found no end within its bound")
        return CircleSlide(np.inf, CircleEnd.LOOPS, float("nan"))
    if end is CircleEnd.STOPS:
        return CircleSlide(float(theta), end, 0.0)
    return CircleSlide(float(theta), end, -g * radius * float(np.cos(theta)))


def _slide_time(theta: np.ndarray, end: CircleSlide, v0, radius, friction, g) -> np.ndarray:
    """t(θ) = ∫_0^θ R dθ'/√u for θ in [0, θ_end] (no checks)."""
    if end.end is CircleEnd.STOPS:
        # u ≈ −u'(θ_end)(θ_end − θ) near the stop: in s = √(θ_end − θ) the integrand
        # 2sR/√u → 2R/√(−u'(θ_end)), regular; the guard covers u rounding to <= 0 there.
        limit = 2 * radius / np.sqrt(-_du(end.theta, v0, radius, friction, g))

        def integrand(s):
            u = _u(end.theta - s * s, v0, radius, friction, g)
            return 2 * s * radius / np.sqrt(u) if u > 0 and s > 0 else limit

        s_top = np.sqrt(end.theta)
        return np.array(
            [
                integrate.quad(integrand, np.sqrt(end.theta - th), s_top, epsabs=0, epsrel=1e-12)[0]
                for th in theta.ravel()
            ]
        ).reshape(theta.shape)

    def integrand_theta(th):
        return radius / np.sqrt(_u(th, v0, radius, friction, g))

    # Pieces of at most a quarter turn keep quad's default subdivision ample.
    times = []
    for th in theta.ravel():
        nodes = np.linspace(0.0, th, max(2, int(np.ceil(th / (np.pi / 2))) + 1))
        times.append(
            sum(
                integrate.quad(integrand_theta, lo, hi, epsabs=0, epsrel=1e-12)[0]
                for lo, hi in zip(nodes[:-1], nodes[1:], strict=True)
            )
        )
    return np.array(times).reshape(theta.shape)


def circle_slide_time(theta, v0: float, radius: float, friction: float, *, g=STANDARD_GRAVITY):
    """Time to reach angle θ sliding inside a vertical circle: t = ∫_0^θ R dθ'/√u (§2).

    Each θ must lie in [0, θ_end] of :func:`circle_slide_end` (any θ >= 0 when it loops).
    When the slide ends by stopping, u has a simple root at θ_end and the integrand an
    inverse-square-root singularity there, so the integral is taken in s with
    θ' = θ_end − s² (dθ' = −2s ds), whose integrand 2sR/√u(θ_end − s²) is regular.
    Adaptive quad, rtol 1e-12.

    Args:
        theta: angles in [0, θ_end], rad, any shape.
        v0, radius, friction, g: as in :func:`circle_speed_squared`.

    Returns:
        t(θ), s, shape of ``theta``; finite at θ_end even when it stops there.
    """
    v0, radius, friction, g = _check_circle(v0, radius, friction, g)
    end = circle_slide_end(v0, radius, friction, g=g)
    theta = as_in_range("theta", theta, 0.0, end.theta)
    return scalar_or_array(_slide_time(theta, end, v0, radius, friction, g))


def circle_slide_angle(t, v0: float, radius: float, friction: float, *, g=STANDARD_GRAVITY):
    """Angle θ(t) sliding inside a vertical circle, inverting :func:`circle_slide_time` (§2).

    t(θ) is strictly increasing on [0, θ_end] (u > 0 inside), so θ(t) is its brentq root;
    a frictionless loop is periodic, θ(t + T) = θ(t) + 2π with T = t(2π).

    Args:
        t: times in [0, t(θ_end)], s, any shape (any t >= 0 when it loops).
        v0, radius, friction, g: as in :func:`circle_speed_squared`.

    Returns:
        θ(t), rad, shape of ``t``.
    """
    v0, radius, friction, g = _check_circle(v0, radius, friction, g)
    end = circle_slide_end(v0, radius, friction, g=g)
    args = (end, v0, radius, friction, g)
    if end.end is CircleEnd.LOOPS:
        t = as_nonnegative("t", t)
        period = float(_slide_time(np.array(2 * np.pi), *args))
        turns, t_in_turn = np.divmod(t, period)
        high, t_max = 2 * np.pi, period
    else:
        t_max = float(_slide_time(np.array(end.theta), *args))
        t = as_in_range("t", t, 0.0, t_max)
        turns, t_in_turn, high = np.zeros_like(t), t, end.theta

    def solve(target):
        if target >= t_max:
            return high
        return optimize.brentq(
            lambda th: float(_slide_time(np.array(th), *args)) - target, 0.0, high, xtol=1e-14
        )

    theta = np.array([solve(target) for target in np.ravel(t_in_turn)]).reshape(np.shape(t))
    return scalar_or_array(theta + 2 * np.pi * turns)


def _du(theta, v0, radius, friction, g):
    """du/dθ = −2fu − 2gR(sin θ + f cos θ)."""
    u = _u(theta, v0, radius, friction, g)
    return -2 * friction * u - 2 * g * radius * (np.sin(theta) + friction * np.cos(theta))
