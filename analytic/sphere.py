"""A particle on a smooth sphere: spherical and conical pendulum, geodesics. docs/physics.md §8, §1.

Sphere of radius R centred at the origin, x3 = R cos θ up, gravity −g e3, so θ = π
is the bottom. With G = g/R:

- c = φ̇ sin²θ is conserved (vertical angular momentum over m R²);
- ½θ̇² + c²/(2 sin²θ) + G cos θ = E/(mR²), E = ½ m|v|² + m g x3;
- u = cos θ obeys u̇² = P(u) = (2E/(mR²) − 2Gu)(1 − u²) − c², a cubic with
  P(±1) = −c² < 0 and P(u0) = θ̇0² sin²θ0 >= 0: θ oscillates between its two roots
  u1 <= u2 in [−1, 1]; the third root u3 > 1. When u1 = u2 the motion is conical.

Writing P = 2G (u3 − u)(u − u1)(u2 − u) and u = c + h sin φ (the §4 substitution,
c = (u1 + u2)/2, h = (u2 − u1)/2) gives (u − u1)(u2 − u) = h² cos² φ, so

    T_θ = 2 ∫_{u1}^{u2} du/√P = 2 ∫_{−π/2}^{π/2} dφ / √(2G (u3 − u)),
    Δφ  = 2 ∫ c/(1 − u²) dt = 2 ∫_{−π/2}^{π/2} c dφ / ((1 − u²) √(2G (u3 − u))),

both with smooth integrands and no cancellation (even at h = 0, the conical
limit). The first is also an elliptic integral: T_θ = 4 K(m)/√(2G(u3 − u1)),
m = (u2 − u1)/(u3 − u1) (:func:`theta_period_elliptic`, an independent route).

The reaction is λ∇f with f = ½(|x|² − R²), λ = 3 m g cos θ / R − 2E/R² (§8, the §1
surface formula λ|∇f|² = −m ẋ·Hẋ − F·∇f with H = I); the rod tension is −λR.
With g = 0 the particle follows a great circle at constant speed (§1).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import ellipk

from ._checks import as_finite, as_in_range, as_positive, scalar_or_array

_EPS = np.finfo(float).eps


class SphericalInvariants(NamedTuple):
    """The two first integrals of the spherical pendulum (§8)."""

    c: float
    """c = φ̇ sin²θ, rad/s (vertical angular momentum / mR²)."""
    energy: float
    """E = ½ m R² (θ̇² + sin²θ φ̇²) + m g R cos θ, J."""
    reduced_energy: float
    """E/(mR²) = ½θ̇² + c²/(2 sin²θ) + (g/R) cos θ, 1/s²."""


class TurningAngles(NamedTuple):
    """The bounds of θ for the spherical pendulum (§8)."""

    theta_min: float
    """Smallest θ reached (highest point), arccos(u_high)."""
    theta_max: float
    """Largest θ reached (lowest point), arccos(u_low)."""
    u_low: float
    """Smaller root u1 of P in [−1, 1] (cos θ_max)."""
    u_high: float
    """Larger root u2 of P in [−1, 1] (cos θ_min)."""
    u_third: float
    """The third root u3 > 1 of P (enters the period)."""
    conical: bool
    """True when u1 = u2 to rounding: θ stays at θ0 (a conical pendulum)."""


class SphericalPeriod(NamedTuple):
    """Period of θ and the azimuth advanced in it (§8)."""

    theta_period: float
    """T_θ, the time between successive passages at θ_max, s."""
    azimuth_advance: float
    """Δφ = ∫ c/sin²θ dt over one T_θ, rad (π for small motions near the bottom)."""
    turning: TurningAngles
    """The turning angles used."""
    error_estimate: float
    """quad's absolute error estimate of ``theta_period``."""


class GeodesicState(NamedTuple):
    """Position and velocity on a great circle (§1, free motion on the sphere)."""

    position: np.ndarray
    """x(t), shape t.shape + (3,)."""
    velocity: np.ndarray
    """ẋ(t), shape t.shape + (3,)."""


def _check_state(theta0, theta_dot0, phi_dot0, radius, g):
    """Validate the initial state of a spherical pendulum."""
    theta0 = float(as_in_range("theta0", theta0, 0.0, math.pi, closed="neither"))
    theta_dot0 = float(as_finite("theta_dot0", theta_dot0))
    phi_dot0 = float(as_finite("phi_dot0", phi_dot0))
    radius = float(as_positive("radius", radius))
    g = float(as_positive("g", g))
    return theta0, theta_dot0, phi_dot0, radius, g


def spherical_invariants(
    theta0: float,
    theta_dot0: float,
    phi_dot0: float,
    *,
    radius: float,
    g: float = 9.81,
    mass: float = 1.0,
) -> SphericalInvariants:
    """c = φ̇ sin²θ and E from the initial conditions (§8).

    Args:
        theta0: polar angle from the upward vertical, in (0, π) (π is the bottom).
        theta_dot0: θ̇0, rad/s.
        phi_dot0: φ̇0, rad/s.
        radius: R > 0.
        g: gravitational acceleration > 0.
        mass: m > 0.
    """
    theta0, theta_dot0, phi_dot0, radius, g = _check_state(theta0, theta_dot0, phi_dot0, radius, g)
    mass = float(as_positive("mass", mass))
    sin2 = math.sin(theta0) ** 2
    c = phi_dot0 * sin2
    reduced = 0.5 * theta_dot0**2 + 0.5 * phi_dot0**2 * sin2 + g / radius * math.cos(theta0)
    return SphericalInvariants(c, mass * radius**2 * reduced, reduced)


def _cubic(two_e: float, big_g: float, c: float):
    """P(u) = (2e − 2Gu)(1 − u²) − c²."""
    return lambda u: (two_e - 2.0 * big_g * u) * (1.0 - u * u) - c * c


def _quadratic_roots(a: float, b: float, c: float) -> tuple[float, float]:
    """Real roots of a x² + b x + c (a > 0), the stable way; a negative discriminant is clipped."""
    disc = max(b * b - 4.0 * a * c, 0.0)
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    first = q / a
    second = c / q if q != 0.0 else first
    return tuple(sorted((first, second)))


def turning_angles(
    theta0: float, theta_dot0: float, phi_dot0: float, *, radius: float, g: float = 9.81
) -> TurningAngles:
    """The two roots in [−1, 1] of (2E/(mR²) − 2(g/R)u)(1 − u²) − c² = 0, u = cos θ (§8).

    With θ̇0 ≠ 0, P(u0) > 0 and ``brentq`` brackets one root on each side of u0
    (P(±1) = −c² < 0); u3 follows from u1 + u2 + u3 = E/(mR² G). With θ̇0 = 0, u0 is
    itself a root and the other two come from the deflated quadratic P(u)/(u − u0);
    if P'(u0) vanishes to rounding the motion is conical.

    Args:
        theta0: θ0 in (0, π).
        theta_dot0: θ̇0.
        phi_dot0: φ̇0, nonzero (c = 0 is the planar pendulum of §6, through the poles).
        radius: R > 0.
        g: g > 0.

    Returns:
        :class:`TurningAngles`, with θ_min <= θ0 <= θ_max.

    Raises:
        ValueError: θ0 outside (0, π), φ̇0 = 0, non-positive ``radius`` or ``g``.
    """
    theta0, theta_dot0, phi_dot0, radius, g = _check_state(theta0, theta_dot0, phi_dot0, radius, g)
    if phi_dot0 == 0.0:
        raise ValueError(
            "phi_dot0 must be nonzero (c = 0 is the planar pendulum through the poles, §6), "
            f"got {phi_dot0}"
        )
    big_g = g / radius
    u0 = math.cos(theta0)
    sin2 = math.sin(theta0) ** 2
    c = phi_dot0 * sin2
    two_e = theta_dot0**2 + phi_dot0**2 * sin2 + 2.0 * big_g * u0
    cubic = _cubic(two_e, big_g, c)
    # P(u0) = θ̇0² sin²θ0 exactly; the derivative P'(u0) decides the conical case
    slope = -2.0 * big_g * (1.0 - u0 * u0) - 2.0 * u0 * (two_e - 2.0 * big_g * u0)
    scale = 2.0 * big_g + abs(two_e) + c * c
    # P(u0) = θ̇0² sin²θ0 >= 0; below the rounding of P itself, u0 counts as a root
    if theta_dot0**2 * sin2 > 64 * _EPS * scale and cubic(u0) > 0.0:
        u_low = brentq(cubic, -1.0, u0, xtol=1e-300, maxiter=500)
        u_high = brentq(cubic, u0, 1.0, xtol=1e-300, maxiter=500)
        u_third = two_e / (2.0 * big_g) - u_low - u_high
        conical = False
    elif abs(slope) <= 64 * _EPS * scale:
        u_low = u_high = u0
        _, u_third = _quadratic_roots(
            2.0 * big_g, 2.0 * big_g * u0 - two_e, 2.0 * big_g * u0 * u0 - two_e * u0 - 2.0 * big_g
        )
        conical = True
    else:
        # P(u) = (u − u0) Q(u), Q(u) = 2G u² + (2G u0 − 2e) u + (2G u0² − 2e u0 − 2G)
        other, u_third = _quadratic_roots(
            2.0 * big_g, 2.0 * big_g * u0 - two_e, 2.0 * big_g * u0 * u0 - two_e * u0 - 2.0 * big_g
        )
        other = min(1.0, max(-1.0, other))
        u_low, u_high = sorted((u0, other))
        conical = False
    # where u0 itself is a root, report θ0 rather than acos(cos θ0) (an ulp off)
    return TurningAngles(
        theta_min=theta0 if u_high == u0 else math.acos(u_high),
        theta_max=theta0 if u_low == u0 else math.acos(u_low),
        u_low=u_low,
        u_high=u_high,
        u_third=u_third,
        conical=conical,
    )


def spherical_period(
    theta0: float, theta_dot0: float, phi_dot0: float, *, radius: float, g: float = 9.81
) -> SphericalPeriod:
    """Period of θ and the azimuth advanced per θ-period, by quadrature (§8, §4).

    T_θ = 2 ∫_{u1}^{u2} du/√P(u) and Δφ = 2 ∫_{u1}^{u2} c du/((1 − u²)√P(u)), each after
    u = c + h sin φ, which (P being a cubic with the simple roots u1, u2) leaves the
    smooth integrands 1/√(2G(u3 − u)) and c/((1 − u²)√(2G(u3 − u))). In the conical
    limit they tend to 2π/ω and φ̇0·2π/ω, ω² = 2G(u3 − u0) (= φ̇²(1 + 3cos²θ0)).

    Args:
        theta0, theta_dot0, phi_dot0, radius, g: as in :func:`turning_angles`.

    Returns:
        :class:`SphericalPeriod`.
    """
    turning = turning_angles(theta0, theta_dot0, phi_dot0, radius=radius, g=g)
    big_g = float(g) / float(radius)
    c = float(phi_dot0) * math.sin(float(theta0)) ** 2
    half = 0.5 * (turning.u_high - turning.u_low)
    # Distances to the poles and to u3 as sums of positive terms: the integrands are
    # then smooth to the last bit (no noise for quad), exact for the computed roots.
    below_top = 1.0 - turning.u_high
    above_bottom = 1.0 + turning.u_low
    gap_third = turning.u_third - turning.u_high

    def inverse_root(phi: float) -> float:
        to_upper = 2.0 * half * math.sin(math.pi / 4 - phi / 2) ** 2  # u2 − u
        return 1.0 / math.sqrt(2.0 * big_g * (gap_third + to_upper))

    def azimuth_rate(phi: float) -> float:
        to_upper = 2.0 * half * math.sin(math.pi / 4 - phi / 2) ** 2  # u2 − u
        to_lower = 2.0 * half * math.sin(math.pi / 4 + phi / 2) ** 2  # u − u1
        one_minus_u2 = (below_top + to_upper) * (above_bottom + to_lower)  # (1 − u)(1 + u)
        return c / one_minus_u2 / math.sqrt(2.0 * big_g * (gap_third + to_upper))

    options = {"epsabs": 0.0, "epsrel": 1e-13, "limit": 200}
    time, error = quad(inverse_root, -math.pi / 2, math.pi / 2, **options)
    azimuth, _ = quad(azimuth_rate, -math.pi / 2, math.pi / 2, **options)
    return SphericalPeriod(2.0 * time, 2.0 * azimuth, turning, 2.0 * error)


def theta_period_elliptic(
    theta0: float, theta_dot0: float, phi_dot0: float, *, radius: float, g: float = 9.81
) -> float:
    """T_θ = 4 K(m) / √(2G (u3 − u1)), m = (u2 − u1)/(u3 − u1), G = g/R (§8, closed form).

    Args:
        theta0, theta_dot0, phi_dot0, radius, g: as in :func:`turning_angles`.
    """
    turning = turning_angles(theta0, theta_dot0, phi_dot0, radius=radius, g=g)
    big_g = float(g) / float(radius)
    span = turning.u_third - turning.u_low
    parameter = (turning.u_high - turning.u_low) / span
    return 4.0 * ellipk(parameter) / math.sqrt(2.0 * big_g * span)


def conical_phi_dot(theta0: float, *, radius: float, g: float = 9.81) -> float:
    """Azimuthal rate of the conical pendulum at θ0: φ̇ = √(−g/(R cos θ0)) (§8).

    Args:
        theta0: cone angle from the upward vertical, with cos θ0 < 0 (below the centre).
        radius: R > 0.
        g: g > 0.

    Returns:
        φ̇ > 0 (−φ̇ is the same motion the other way round).

    Raises:
        ValueError: cos θ0 >= 0 (θ0 not in (π/2, π)), bad ``radius`` or ``g``.
    """
    theta0 = float(as_in_range("theta0", theta0, 0.0, math.pi))
    radius = float(as_positive("radius", radius))
    g = float(as_positive("g", g))
    cos0 = math.cos(theta0)
    if not cos0 < 0.0 or theta0 == math.pi:
        raise ValueError(
            f"theta0 must have cos(theta0) < 0 and lie below π (a cone below the centre), "
            f"got {theta0}"
        )
    return math.sqrt(-g / (radius * cos0))


def reaction_multiplier(theta, energy, *, radius: float, g: float = 9.81, mass: float = 1.0):
    """λ = 3 m g cos θ / R − 2E/R², the reaction being λ x (§8, §1).

    Args:
        theta: polar angle(s) θ from the upward vertical.
        energy: E = ½ m|v|² + m g x3 of the motion (J).
        radius: R > 0.
        g: g >= 0 is not required to be positive here (g = 0 gives the geodesic reaction).
        mass: m > 0.

    Returns:
        λ (N/m); negative when the sphere (or rod) pulls the particle inwards.
    """
    theta = as_finite("theta", theta)
    energy = as_finite("energy", energy)
    radius = float(as_positive("radius", radius))
    g = float(as_finite("g", g))
    mass = float(as_positive("mass", mass))
    return scalar_or_array(3.0 * mass * g * np.cos(theta) / radius - 2.0 * energy / radius**2)


def rod_tension(theta, energy, *, radius: float, g: float = 9.81, mass: float = 1.0):
    """Tension −λR = 2E/R − 3 m g cos θ of a rod of length R holding the particle (§8).

    Positive when the rod pulls the particle towards the centre. Arguments as in
    :func:`reaction_multiplier`.
    """
    return scalar_or_array(
        -float(as_positive("radius", radius))
        * np.asarray(reaction_multiplier(theta, energy, radius=radius, g=g, mass=mass))
    )


def geodesic_motion(position0, velocity0, t) -> GeodesicState:
    """Free motion on a sphere centred at the origin: a great circle at constant speed (§1).

    x(t) = x0 cos ωt + (v0/ω) sin ωt, ω = |v0|/R, R = |x0|.

    Args:
        position0: x0, shape (3,), nonzero (its norm is the radius).
        velocity0: v0, shape (3,), tangent: |x0·v0| <= 1e-12 |x0||v0|.
        t: time(s), scalar or array.

    Returns:
        :class:`GeodesicState` with arrays of shape t.shape + (3,).

    Raises:
        ValueError: wrong shapes, x0 = 0, or v0 not tangent to the sphere.
    """
    x0 = as_finite("position0", position0)
    v0 = as_finite("velocity0", velocity0)
    t = as_finite("t", t)
    if x0.shape != (3,):
        raise ValueError(f"position0 must have shape (3,), got {position0!r}")
    if v0.shape != (3,):
        raise ValueError(f"velocity0 must have shape (3,), got {velocity0!r}")
    radius = float(np.linalg.norm(x0))
    if radius == 0.0:
        raise ValueError(f"position0 must be nonzero (it sets the radius), got {position0!r}")
    speed = float(np.linalg.norm(v0))
    if abs(float(x0 @ v0)) > 1e-12 * radius * speed:
        raise ValueError(f"velocity0 must be tangent to the sphere (x0·v0 = 0), got {velocity0!r}")
    if speed == 0.0:
        position = np.broadcast_to(x0, t.shape + (3,)).copy()
        return GeodesicState(position, np.zeros_like(position))
    omega = speed / radius
    phase = (omega * t)[..., None]
    position = x0 * np.cos(phase) + (v0 / omega) * np.sin(phase)
    velocity = -x0 * omega * np.sin(phase) + v0 * np.cos(phase)
    return GeodesicState(position, velocity)


def splitting_modified_field(h: float, *, radius: float, g: float = 9.81, c: float):
    """The vector field of the kick–drift–kick splitting's modified Hamiltonian, to h².

    The step that kicks the velocity by gravity's tangential impulse for h/2, moves the
    particle along its great circle (the free motion on the sphere, exactly) for h, and
    kicks again for h/2 is the exact flow of
    H̃ = T (1 − h² g cos θ/(6R)) + g R cos θ − (h²/24) g² sin²θ + O(h⁴) (per unit mass,
    θ from the upward vertical): the Strang splitting's H + h²({T,{T,V}}/12 − {V,{V,T}}/24)
    (Hairer, Lubich & Wanner IX.4), with {T,{T,V}} = d²V/dt² along the great circle
    = −g v² cos θ/R and {V,{V,T}} = |tangential gravity|² = g² sin²θ. The flow keeps
    p_φ = R² c (c = φ̇ sin²θ of the method's own velocities); the kick-then-drift step
    (semi-implicit Euler on the sphere) is this splitting from a state kicked by h/2, read
    kicked back by h/2.

    Args:
        h: the step, s.
        radius, g: R > 0 and g > 0.
        c: the conserved φ̇ sin²θ, rad/s.

    Returns:
        ``f(t, y)`` for scipy's solve_ivp, y = (θ, φ, p_θ) with p_θ = R² θ̇ (the method's
        own θ̇).
    """
    radius = float(as_positive("radius", radius))
    g = float(as_positive("g", g))
    h2, r2 = float(h) ** 2, radius * radius
    p_phi = r2 * float(c)

    def f(t, y):
        theta, _, p_theta = y
        sin, cos = math.sin(theta), math.cos(theta)
        kinetic = (p_theta * p_theta + p_phi * p_phi / (sin * sin)) / (2 * r2)
        scale = 1 - h2 * g * cos / (6 * radius)
        return [
            scale * p_theta / r2,
            scale * p_phi / (r2 * sin * sin),
            -(
                h2 * g * sin / (6 * radius) * kinetic
                - scale * p_phi * p_phi * cos / (r2 * sin**3)
                - g * radius * sin
                - h2 * g * g * sin * cos / 12
            ),
        ]

    return f
