"""Unilateral contact: bounces, reflection, linear spring-damper contacts (docs/physics.md §3).

- A ball dropped (or thrown vertically) at height h above a floor, restitution e: each
  impact multiplies the rebound speed by e, so the n-th rebound rises to e^{2n} H with
  H = h + w0²/(2g) (= h when dropped from rest). For e < 1 the flights 2 v1 eⁿ/g form a
  geometric series: infinitely many impacts accumulate at t_∞ = t1 + 2 v1 e/(g(1 − e)),
  after which the ball rests on the floor. For e = 1 the motion is periodic with period
  2 v1/g (= 2√(2h/g) from rest).
- Oblique impact on a surface of unit normal n: v' = v − (1 + e)(v·n)n (e = 1 elastic:
  the normal component reverses, the tangential one is kept).
- A linear spring-damper contact of stiffness k, damping ratio ζ < 1, entered at speed
  v_in: the penetration is a damped oscillator, half a damped period long, so
  e = exp(−ζπ/√(1−ζ²)), i.e. ζ = −ln e/√(π² + ln² e). With gravity it oscillates about the
  static compression mg/k instead, which lengthens the contact and deepens it.

Convention for the spring-damper contact: contact lasts while the penetration x > 0 and
ends when x returns to 0 (the convention behind e(ζ) above); the damper then pulls
(force k x + c ẋ < 0) just before separation, which a strictly unilateral force law
would cut short.

- A unilateral (clipped) spring-damper, whose force max(0, k x + c ẋ) cannot pull, lets
  go where k x + c ẋ falls to 0, while x > 0, moving out: at ω_d t = 2 arccos ζ, with the
  exit speed e_c v_in, e_c = exp(−2ζ arccos ζ/√(1−ζ²)) (gravity neglected), above the
  e(ζ) of the convention (it loses the damper's pull at the end): +1 % at e = 0.8, +10 %
  at e = 0.5. At ζ = 1 it still rebounds, at e^{−2}; above, e_c = exp(−2ζ arccosh ζ/√(ζ²−1))
  falls to 0 only as ζ → ∞ (:func:`clipped_restitution`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import optimize

from ._checks import (
    STANDARD_GRAVITY,
    as_finite,
    as_in_range,
    as_nonnegative,
    as_positive,
    as_scalar,
    scalar_or_array,
)

# ---------------------------------------------------------------------------------------
# Bouncing ball


class BounceTrajectory(NamedTuple):
    """Height and vertical velocity of a ball bouncing on a floor at z = 0."""

    z: np.ndarray | float
    """Height above the floor, m (>= 0), shape of ``t``."""
    v: np.ndarray | float
    """Vertical velocity, m/s, up positive, shape of ``t``; right-continuous: at an
    impact time it is the rebound velocity."""
    impacts: np.ndarray | float
    """Number of impacts in [0, t] (inf once the impacts have accumulated, t >= t_∞)."""


def _check_drop(height, restitution, w0, g):
    height = as_scalar("height", as_nonnegative("height", height))
    restitution = as_scalar("restitution", as_in_range("restitution", restitution, 0.0, 1.0))
    w0 = as_scalar("w0", as_finite("w0", w0))
    g = as_scalar("g", as_positive("g", g))
    return height, restitution, w0, g


def _first_impact(height, w0, g) -> tuple[float, float]:
    """Impact speed v1 = √(w0² + 2gh) and time t1 = (w0 + v1)/g of the first impact."""
    v1 = float(np.hypot(w0, np.sqrt(2 * g * height)))
    # (w0 + v1)/g cancels for w0 < 0; 2h/(v1 − w0) is the same root without cancellation.
    t1 = (w0 + v1) / g if w0 >= 0 else (2 * height / (v1 - w0) if v1 > 0 else 0.0)
    return v1, t1


def rebound_heights(height: float, restitution: float, n, *, w0: float = 0.0, g=STANDARD_GRAVITY):
    """Apex height after the n-th impact, e^{2n} H with H = h + w0²/(2g), m (§3).

    Args:
        height: initial height h >= 0 above the floor, m.
        restitution: e in [0, 1].
        n: impact numbers >= 0 (integers; n = 0 gives H itself), any shape.
        w0: initial vertical velocity, m/s, up positive.
        g: gravitational acceleration > 0, m/s².
    """
    height, restitution, w0, g = _check_drop(height, restitution, w0, g)
    n = as_nonnegative("n", n)
    if not np.all(n == np.round(n)):
        raise ValueError(f"n must be whole numbers, got {n!r}")
    apex = height + w0**2 / (2 * g)
    return scalar_or_array(apex * restitution ** (2 * n))


def rest_time(height: float, restitution: float, *, w0: float = 0.0, g=STANDARD_GRAVITY) -> float:
    """Time t_∞ at which the impacts accumulate and the ball comes to rest, s (§3).

    t_∞ = t1 + 2 v1 e/(g(1 − e)): the first impact at t1 = (w0 + v1)/g with speed
    v1 = √(w0² + 2gh), then flights 2 v1 eⁿ/g, a geometric series. inf for e = 1; t1 for
    e = 0.

    Args:
        height, restitution, w0, g: as in :func:`rebound_heights`.
    """
    height, restitution, w0, g = _check_drop(height, restitution, w0, g)
    v1, t1 = _first_impact(height, w0, g)
    if restitution == 1:
        return np.inf if v1 > 0 else t1
    return t1 + 2 * v1 * restitution / (g * (1 - restitution))


def impact_times(
    height: float, restitution: float, count: int, *, w0: float = 0.0, g=STANDARD_GRAVITY
) -> np.ndarray:
    """Times of the first ``count`` impacts, s (§3).

    t_n = t1 + (2 v1/g) Σ_{k=1}^{n−1} e^k = t1 + 2 v1 e (1 − e^{n−1})/(g(1 − e)) for e < 1,
    t1 + 2 (n − 1) v1/g for e = 1 (for e = 0 every t_n = t1: one impact, then rest).

    Args:
        height, restitution, w0, g: as in :func:`rebound_heights`.
        count: how many impact times, >= 1.

    Returns:
        Array of shape (count,).
    """
    height, restitution, w0, g = _check_drop(height, restitution, w0, g)
    if not (isinstance(count, int | np.integer) and count >= 1):
        raise ValueError(f"count must be an integer >= 1, got {count!r}")
    v1, t1 = _first_impact(height, w0, g)
    n = np.arange(1, count + 1)
    if restitution == 1:
        return t1 + 2 * (n - 1) * v1 / g
    if restitution == 0:
        return np.full(count, t1)
    geometric = -np.expm1((n - 1) * np.log(restitution))  # 1 − e^{n−1}
    return t1 + 2 * v1 * restitution * geometric / (g * (1 - restitution))


def bounce_trajectory(
    t, height: float, restitution: float, *, w0: float = 0.0, g: float = STANDARD_GRAVITY
) -> BounceTrajectory:
    """Piecewise-parabolic trajectory z(t), v(t) of a ball bouncing on a floor (§3).

    Before the first impact z = h + w0 t − ½gt². After the n-th impact, at t_n, the ball
    leaves the floor at v1 eⁿ and z = v1 eⁿ s − ½ g s², s = t − t_n. For e < 1 the index n
    is found in closed form from the time left before t_∞,
    t_∞ − t_n = 2 v1 eⁿ/(g(1 − e)), which avoids the cancellation of t − t_1 near t_∞;
    for t >= t_∞ the ball rests (z = v = 0). For e = 1 s = (t − t1) mod 2 v1/g.

    Args:
        t: times >= 0, s, any shape.
        height: initial height h >= 0 above the floor, m.
        restitution: e in [0, 1].
        w0: initial vertical velocity, m/s, up positive.
        g: gravitational acceleration > 0, m/s².

    Returns:
        :class:`BounceTrajectory`.
    """
    height, restitution, w0, g = _check_drop(height, restitution, w0, g)
    t = as_nonnegative("t", t)
    v1, t1 = _first_impact(height, w0, g)
    before = t < t1
    z = np.where(before, height + w0 * t - 0.5 * g * t**2, 0.0)
    v = np.where(before, w0 - g * t, 0.0)
    impacts = np.where(before, 0.0, np.inf)
    after = ~before
    if v1 == 0 or restitution == 0:
        impacts = np.where(after, 1.0 if v1 > 0 else 0.0, impacts)
        return BounceTrajectory(*(scalar_or_array(a) for a in (z, v, impacts)))
    if restitution == 1:
        period = 2 * v1 / g
        count, s = np.divmod(np.where(after, t - t1, 0.0), period)
        z = np.where(after, v1 * s - 0.5 * g * s**2, z)
        v = np.where(after, v1 - g * s, v)
        impacts = np.where(after, count + 1, impacts)
        return BounceTrajectory(*(scalar_or_array(a) for a in (z, v, impacts)))

    scale = 2 * v1 / (g * (1 - restitution))  # t_∞ − t_n = scale · eⁿ
    t_inf = t1 + scale * restitution
    flying = after & (t < t_inf)
    left = np.where(flying, t_inf - t, 1.0)  # time left before t_∞, > 0 where flying
    log_e = np.log(restitution)
    n = np.floor(np.log(left / scale) / log_e)  # e^{n+1} < left/scale <= eⁿ
    # Rounding can put n one off at the ends of a flight: re-derive s and correct once.
    for _ in range(2):
        s = scale * np.exp(n * log_e) - left  # t − t_n
        flight = 2 * v1 * np.exp(n * log_e) / g
        n = np.where(s < 0, n - 1, np.where(s >= flight, n + 1, n))
    n = np.maximum(n, 1.0)
    launch = v1 * np.exp(n * log_e)
    s = np.clip(scale * np.exp(n * log_e) - left, 0.0, 2 * launch / g)
    z = np.where(flying, launch * s - 0.5 * g * s**2, z)
    z = np.where(flying, np.maximum(z, 0.0), z)
    v = np.where(flying, launch - g * s, v)
    impacts = np.where(flying, n, impacts)
    return BounceTrajectory(*(scalar_or_array(a) for a in (z, v, impacts)))


# ---------------------------------------------------------------------------------------
# Oblique reflection


def reflect_velocity(velocity, normal, restitution=1.0) -> np.ndarray:
    """Velocity after an impact on a surface: v' = v − (1 + e)(v·n̂)n̂ (docs/physics.md §3).

    The normal component is reversed and scaled by e, the tangential one kept (no
    friction). The formula is applied as is: for v·n̂ > 0 (separating) the caller should
    not call it.

    Args:
        velocity: incoming velocity, shape (..., d), m/s.
        normal: surface normal, shape broadcastable with ``velocity`` (normalised here;
            must be non-zero).
        restitution: e in [0, 1] (1: elastic).

    Returns:
        Outgoing velocity, the broadcast shape.
    """
    velocity = as_finite("velocity", velocity)
    normal = as_finite("normal", normal)
    restitution = as_in_range("restitution", restitution, 0.0, 1.0)
    if velocity.ndim == 0 or normal.ndim == 0:
        raise ValueError(
            f"velocity and normal must be vectors, got shapes {velocity.shape} and {normal.shape}"
        )
    length = np.linalg.norm(normal, axis=-1, keepdims=True)
    if np.any(length == 0):
        raise ValueError(f"normal must be non-zero, got {normal!r}")
    unit = normal / length
    normal_speed = np.sum(velocity * unit, axis=-1, keepdims=True)
    return velocity - (1 + restitution[..., np.newaxis]) * normal_speed * unit


# ---------------------------------------------------------------------------------------
# Restitution and damping ratio of a linear spring-damper contact


def restitution_from_damping_ratio(damping_ratio):
    """Restitution of a linear spring-damper contact, e = exp(−ζπ/√(1−ζ²)) (§3).

    Gravity neglected during the contact (see :func:`linear_contact` for the effect of
    including it).

    Args:
        damping_ratio: ζ in [0, 1), any shape.
    """
    zeta = as_in_range("damping_ratio", damping_ratio, 0.0, 1.0, closed="left")
    return scalar_or_array(np.exp(-zeta * np.pi / np.sqrt((1 - zeta) * (1 + zeta))))


def damping_ratio_from_restitution(restitution):
    """Damping ratio giving restitution e, ζ = −ln e/√(π² + ln² e) (§3).

    The inverse of :func:`restitution_from_damping_ratio`; e = 1 gives ζ = 0 and e → 0
    gives ζ → 1.

    Args:
        restitution: e in (0, 1], any shape.
    """
    restitution = as_in_range("restitution", restitution, 0.0, 1.0, closed="right")
    log_e = np.log(restitution)
    return scalar_or_array(-log_e / np.hypot(np.pi, log_e))


_NEAR_CRITICAL = 1e-4
"""|1 − ζ| below which the arc over the root in :func:`_clipped_log_restitution` is its
series (the two branches' 0/0 at ζ = 1): the series' error, O((1 − ζ)³), is ~1e-13."""


def _clipped_log_restitution(zeta: np.ndarray) -> np.ndarray:
    """ln e_c = −2ζ φ(ζ), φ = arccos ζ/√(1−ζ²) (ζ < 1), arccosh ζ/√(ζ²−1) (ζ > 1), the one
    analytic function θ/sin θ of ζ = cos θ; near ζ = 1 its series 1 + u/3 + 2u²/15, u = 1 − ζ."""
    u = 1.0 - zeta
    with np.errstate(divide="ignore", invalid="ignore"):
        under = np.arccos(np.minimum(zeta, 1.0)) / np.sqrt(np.maximum(u * (1 + zeta), 0.0))
        over = np.arccosh(np.maximum(zeta, 1.0)) / np.sqrt(np.maximum(-u * (1 + zeta), 0.0))
    series = 1.0 + u / 3.0 + 2.0 * u * u / 15.0
    arc = np.where(np.abs(u) < _NEAR_CRITICAL, series, np.where(zeta < 1, under, over))
    return -2.0 * zeta * arc


def clipped_restitution(damping_ratio):
    """Restitution of a linear spring-damper contact whose force cannot pull (§3 above).

    The force max(0, k x + c ẋ) (x the penetration, c = 2ζ√(k m)) falls to 0 while x > 0
    and the body moves out; it then leaves at the speed it has. From x(0) = 0, ẋ(0) = v_in,
    that is at ω_d t = 2 arccos ζ, where ẋ = −v_in e^{−ζω t}, so
    e_c = exp(−2ζ arccos ζ/√(1−ζ²)) for ζ < 1, e^{−2} at ζ = 1 (critical damping still
    rebounds) and exp(−2ζ arccosh ζ/√(ζ²−1)) for ζ > 1 (overdamped: it falls to 0 only as
    ζ → ∞). Gravity neglected, as in :func:`restitution_from_damping_ratio`, which counts
    the contact until x returns to 0 with the damper pulling at the end: e_c is above it.

    Args:
        damping_ratio: ζ >= 0, any shape.
    """
    zeta = as_nonnegative("damping_ratio", damping_ratio)
    return scalar_or_array(np.exp(_clipped_log_restitution(zeta)))


def damping_ratio_from_clipped_restitution(restitution):
    """Damping ratio ζ whose force-clipped spring-damper rebounds at e: the inverse of
    :func:`clipped_restitution`, by Brent's method on ln e_c(ζ) = ln e (it falls strictly
    with ζ). e = 1 gives ζ = 0; e → 0 needs ζ → ∞ (e_c ≈ 1/(4ζ²) there), so e = 0 is
    refused.

    Args:
        restitution: e in (0, 1], any shape.
    """
    restitution = as_in_range("restitution", restitution, 0.0, 1.0, closed="right")

    def solve(e: float) -> float:
        if e == 1.0:
            return 0.0
        target = np.log(e)
        # ln e_c(ζ) <= −2 ln(2ζ) + 1 for ζ >= 1 and ln e_c(ζ) < −2ζ: the bracket's top is
        # below the root's ln e_c.
        top = max(1.0, -target, np.exp((1.0 - target) / 2.0))
        return optimize.brentq(
            lambda zeta: float(_clipped_log_restitution(np.asarray(zeta))) - target,
            0.0,
            top,
            xtol=1e-300,
            rtol=4 * np.finfo(float).eps,
        )

    zeta = np.vectorize(solve, otypes=[float])(restitution)
    return scalar_or_array(zeta)


class LinearContact(NamedTuple):
    """One contact of a body entering a linear spring-damper at speed v_in."""

    duration: float
    """Contact time until the penetration returns to 0, s (inf if it never does)."""
    peak_penetration: float
    """Largest penetration, m."""
    peak_time: float
    """When the penetration is largest, s after contact starts."""
    exit_speed: float
    """Speed on leaving (0 if it never leaves), m/s."""
    restitution: float
    """exit_speed / v_in."""


def linear_contact(
    v_in: float,
    *,
    mass: float,
    stiffness: float,
    damping_ratio: float = 0.0,
    g: float = 0.0,
) -> LinearContact:
    """Penetration of a linear spring-damper contact entered at speed v_in (docs/physics.md §3).

    m ẍ = m g − k x − c ẋ with x the penetration, x(0) = 0, ẋ(0) = v_in, ω = √(k/m),
    c = 2ζmω, ω_d = ω√(1−ζ²). About the static compression x_s = mg/k, y = x − x_s is a
    free damped oscillator with y(0) = −x_s, ẏ(0) = v_in.

    - Gravity neglected (g = 0, the default): x = (v_in/ω_d) e^{−ζωt} sin ω_d t; duration
      π/ω_d, exit speed e v_in with e = exp(−ζπ/√(1−ζ²)); peak at ω_d t_p = arccos ζ,
      x_max = (v_in/ω) exp(−ζ arccos ζ/√(1−ζ²)) (undamped: v_in √(m/k)).
    - Gravity included (g > 0), undamped: x = x_s + A sin(ωt − φ), A = √(x_s² + v_in²/ω²),
      tan φ = g/(ω v_in); duration (π + 2φ)/ω, x_max = x_s + A, exit speed v_in.
    - Gravity included, damped: peak at tan(ω_d t_p) = ω_d v_in/(ζω v_in − ω² x_s) (the
      first maximum of the damped oscillator), x_max = x_s + y(t_p); the separation time
      y(t) = −x_s has no closed form and is found by brentq between t_p and the next
      minimum t_p + π/ω_d; if x is still > 0 at that minimum the body never leaves
      (duration inf, exit speed 0).

    Args:
        v_in: entry speed > 0, m/s.
        mass: m > 0, kg.
        stiffness: k > 0, N/m.
        damping_ratio: ζ in [0, 1).
        g: gravity along the entry direction during contact, >= 0, m/s² (0: neglected).

    Returns:
        :class:`LinearContact`.
    """
    v_in = as_scalar("v_in", as_positive("v_in", v_in))
    mass = as_scalar("mass", as_positive("mass", mass))
    stiffness = as_scalar("stiffness", as_positive("stiffness", stiffness))
    zeta = as_scalar(
        "damping_ratio", as_in_range("damping_ratio", damping_ratio, 0.0, 1.0, closed="left")
    )
    g = as_scalar("g", as_nonnegative("g", g))
    omega = np.sqrt(stiffness / mass)
    if g == 0:
        return _contact_without_gravity(v_in, omega, zeta)
    if zeta == 0:
        return _undamped_contact_under_gravity(v_in, omega, g)
    return _damped_contact_under_gravity(v_in, omega, zeta, g)


def _damped_frequency_ratio(zeta: float) -> float:
    """ω_d/ω = √(1 − ζ²), as (1 − ζ)(1 + ζ) under the root (no cancellation near ζ = 1)."""
    return np.sqrt((1 - zeta) * (1 + zeta))


def _contact_without_gravity(v_in: float, omega: float, zeta: float) -> LinearContact:
    """x = (v_in/ω_d) e^{−ζωt} sin ω_d t: half a damped period, e = exp(−ζπ/√(1−ζ²))."""
    root = _damped_frequency_ratio(zeta)
    omega_d = omega * root
    restitution = float(np.exp(-zeta * np.pi / root))
    peak = v_in / omega * np.exp(-zeta * np.arccos(zeta) / root)
    return LinearContact(
        np.pi / omega_d,
        float(peak),
        float(np.arccos(zeta) / omega_d),
        v_in * restitution,
        restitution,
    )


def _undamped_contact_under_gravity(v_in: float, omega: float, g: float) -> LinearContact:
    """x = x_s + A sin(ωt − φ) about the static compression x_s = g/ω²: it leaves at v_in."""
    static = g / omega**2  # mg/k
    amplitude = np.hypot(static, v_in / omega)
    phase = np.arctan2(g, omega * v_in)
    return LinearContact(
        float((np.pi + 2 * phase) / omega),
        float(static + amplitude),
        float((np.pi / 2 + phase) / omega),
        v_in,
        1.0,
    )


def _damped_contact_under_gravity(
    v_in: float, omega: float, zeta: float, g: float
) -> LinearContact:
    """y = x − x_s a free damped oscillator from y(0) = −x_s, ẏ(0) = v_in: peak at its
    first maximum, separation where y = −x_s again (brentq up to the next minimum), never
    if x > 0 still at that minimum."""
    omega_d = omega * _damped_frequency_ratio(zeta)
    static = g / omega**2  # mg/k
    y0, dy0 = -static, v_in

    def y(t):
        decay = np.exp(-zeta * omega * t)
        return decay * (
            y0 * np.cos(omega_d * t) + (dy0 + zeta * omega * y0) * np.sin(omega_d * t) / omega_d
        )

    def dy(t):
        decay = np.exp(-zeta * omega * t)
        return decay * (
            dy0 * np.cos(omega_d * t)
            - (zeta * omega * dy0 + omega**2 * y0) * np.sin(omega_d * t) / omega_d
        )

    peak_time = np.arctan2(omega_d * dy0, zeta * omega * dy0 + omega**2 * y0) / omega_d
    trough_time = peak_time + np.pi / omega_d
    if y(trough_time) + static > 0:
        return LinearContact(np.inf, float(static + y(peak_time)), float(peak_time), 0.0, 0.0)
    duration = optimize.brentq(
        lambda t: y(t) + static, peak_time, trough_time, xtol=1e-15, rtol=4 * np.finfo(float).eps
    )
    exit_speed = float(-dy(duration))
    return LinearContact(
        float(duration),
        float(static + y(peak_time)),
        float(peak_time),
        exit_speed,
        exit_speed / v_in,
    )
