"""A heavy particle on a smooth plane curve in a vertical plane: docs/physics.md §4 and §5.

The plane is (x, z) with z up and gravity −g e_z. On a curve r(p) = (x(p), z(p))
the particle's kinetic energy per unit mass is ½ |r'(p)|² ṗ² and its potential
g z(p): a one-dimensional motion with a position-dependent inertia, solved by the
quadrature of :mod:`mechval.analytic.onedim`. Doing the quadrature in the parameter p
rather than in the arc length s = ∫ |r'| dp is the same integral
(ds = |r'| dp) and avoids inverting s(p).

The cycloid x = R(ψ + sin ψ), z = R(1 − cos ψ) has arc length s = 4R sin(ψ/2)
from its lowest point, hence s̈ = −(g/4R) s and the period T = 4π √(R/g) for every
amplitude |ψ0| < π (isochronism, §5). A circle of radius ρ is not isochronous:
it is the pendulum of length ρ. Small oscillations about the lowest point of any
curve have ω² = g κ, κ the curvature there (§4).

A ball of radius r sliding without friction inside a track has its centre on the
*parallel curve* at distance r, X(p) = r(p) + r n(p), n = (−z', x')/|r'| the left
normal: the side of the centre of curvature where the signed curvature
κ = (x'z'' − z'x'')/|r'|³ is positive (a track concave up, traversed towards +x).
Its tangent is parallel to the track's, X' = r'(1 − rκ), so it is regular while
rκ < 1 (the ball fits the bend), and its curvature is κ/(1 − rκ).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.integrate import quad

from . import onedim
from ._checks import (
    as_finite,
    as_in_range,
    as_nonnegative,
    as_positive,
    scalar_or_array,
)

Function = Callable[[float], float]

# |z'| <= this times |r'| counts as a horizontal tangent (a lowest point).
HORIZONTAL_TOLERANCE = 1e-9


@dataclass(frozen=True)
class PlaneCurve:
    """A smooth curve r(p) = (x(p), z(p)) in a vertical plane (z up), with its derivatives.

    All six callables take and return floats (arrays are not required).
    """

    x: Function
    """Horizontal coordinate x(p)."""
    z: Function
    """Height z(p)."""
    dx: Function
    """dx/dp."""
    dz: Function
    """dz/dp."""
    d2x: Function
    """d²x/dp²."""
    d2z: Function
    """d²z/dp²."""

    def __post_init__(self) -> None:
        for name in ("x", "z", "dx", "dz", "d2x", "d2z"):
            value = getattr(self, name)
            if not callable(value):
                raise ValueError(f"{name} must be callable, got {value!r}")


class CurvePoint(NamedTuple):
    """A point of a plane curve."""

    x: float | np.ndarray
    """Horizontal coordinate."""
    z: float | np.ndarray
    """Height (z up)."""


class CycloidState(NamedTuple):
    """State of the particle on the cycloid at the requested times (§5)."""

    s: float | np.ndarray
    """Arc length from the lowest point, s = 4R sin(ψ/2) = s0 cos Ωt + (ṡ0/Ω) sin Ωt."""
    s_dot: float | np.ndarray
    """Speed along the curve ṡ."""
    psi: float | np.ndarray
    """Generating angle ψ = 2 asin(s/4R)."""
    theta: float | np.ndarray
    """Inclination of the tangent to the horizontal, θ = ψ/2 (tan θ = dz/dx)."""
    x: float | np.ndarray
    """Horizontal position R(ψ + sin ψ)."""
    z: float | np.ndarray
    """Height R(1 − cos ψ)."""


# --------------------------------------------------------------------------- cycloid


def cycloid_curve(radius: float) -> PlaneCurve:
    """The cycloid x = R(ψ + sin ψ), z = R(1 − cos ψ) as a :class:`PlaneCurve` in p = ψ (§5).

    Args:
        radius: R > 0 of the generating circle. The curve is regular for |ψ| < π.
    """
    r = float(as_positive("radius", radius))
    return PlaneCurve(
        x=lambda p: r * (p + math.sin(p)),
        z=lambda p: r * (1.0 - math.cos(p)),
        dx=lambda p: r * (1.0 + math.cos(p)),
        dz=lambda p: r * math.sin(p),
        d2x=lambda p: -r * math.sin(p),
        d2z=lambda p: r * math.cos(p),
    )


def circle_curve(radius: float) -> PlaneCurve:
    """The circle x = ρ sin p, z = ρ(1 − cos p), lowest point at p = 0 (§5).

    Args:
        radius: ρ > 0; p is the pendulum angle from the downward vertical.
    """
    rho = float(as_positive("radius", radius))
    return PlaneCurve(
        x=lambda p: rho * math.sin(p),
        z=lambda p: rho * (1.0 - math.cos(p)),
        dx=lambda p: rho * math.cos(p),
        dz=lambda p: rho * math.sin(p),
        d2x=lambda p: -rho * math.sin(p),
        d2z=lambda p: rho * math.cos(p),
    )


def _check_psi(name: str, psi) -> np.ndarray:
    """ψ must lie in the open arch (−π, π)."""
    return as_in_range(name, psi, -math.pi, math.pi, closed="neither")


def cycloid_point(radius: float, psi) -> CurvePoint:
    """Point of the cycloid x = R(ψ + sin ψ), z = R(1 − cos ψ) (§5).

    Args:
        radius: R > 0.
        psi: ψ in [−π, π] (the cusps included), scalar or array.
    """
    r = float(as_positive("radius", radius))
    psi = as_in_range("psi", psi, -math.pi, math.pi)
    return CurvePoint(
        scalar_or_array(r * (psi + np.sin(psi))), scalar_or_array(r * (1.0 - np.cos(psi)))
    )


def cycloid_arc_length(radius: float, psi):
    """Signed arc length from the lowest point, s = 4R sin(ψ/2), ψ in [−π, π] (§5)."""
    r = float(as_positive("radius", radius))
    psi = as_in_range("psi", psi, -math.pi, math.pi)
    return scalar_or_array(4.0 * r * np.sin(psi / 2.0))


def cycloid_period(radius: float, g: float = 9.81) -> float:
    """Period T = 4π √(R/g) on the cycloid, the same for every amplitude |ψ0| < π (§5).

    Args:
        radius: R > 0 of the generating circle.
        g: gravitational acceleration > 0.
    """
    r = float(as_positive("radius", radius))
    g = float(as_positive("g", g))
    return 4.0 * math.pi * math.sqrt(r / g)


def cycloid_motion(radius: float, psi0: float, t, *, g: float = 9.81, s_dot0: float = 0.0):
    """Exact motion on the cycloid: s(t) = s0 cos Ωt + (ṡ0/Ω) sin Ωt, Ω = √(g/4R) (§5).

    Args:
        radius: R > 0.
        psi0: initial generating angle ψ0 in (−π, π); s0 = 4R sin(ψ0/2).
        t: time(s), scalar or array.
        g: gravitational acceleration > 0.
        s_dot0: initial speed along the curve; the amplitude √(s0² + (ṡ0/Ω)²)
            must stay below 4R (the cusps).

    Returns:
        :class:`CycloidState` at ``t``.

    Raises:
        ValueError: bad ``radius``/``g``/``t``, ``psi0`` outside (−π, π), or an
            ``s_dot0`` that carries the particle to a cusp.
    """
    r = float(as_positive("radius", radius))
    g = float(as_positive("g", g))
    psi0 = float(_check_psi("psi0", psi0))
    s_dot0 = float(as_finite("s_dot0", s_dot0))
    t = as_finite("t", t)
    omega = math.sqrt(g / (4.0 * r))
    s0 = 4.0 * r * math.sin(psi0 / 2.0)
    amplitude = math.hypot(s0, s_dot0 / omega)
    if not amplitude < 4.0 * r:
        raise ValueError(
            f"s_dot0 must keep the amplitude below 4R = {4 * r} (the cusps), got s_dot0 = "
            f"{s_dot0} giving amplitude {amplitude}"
        )
    s = s0 * np.cos(omega * t) + (s_dot0 / omega) * np.sin(omega * t)
    s_dot = -s0 * omega * np.sin(omega * t) + s_dot0 * np.cos(omega * t)
    psi = 2.0 * np.arcsin(s / (4.0 * r))
    return CycloidState(
        s=scalar_or_array(s),
        s_dot=scalar_or_array(s_dot),
        psi=scalar_or_array(psi),
        theta=scalar_or_array(psi / 2.0),
        x=scalar_or_array(r * (psi + np.sin(psi))),
        z=scalar_or_array(r * (1.0 - np.cos(psi))),
    )


# --------------------------------------------------------------------------- general curves


def _check_curve(curve) -> PlaneCurve:
    """Raise unless ``curve`` is a :class:`PlaneCurve`."""
    if not isinstance(curve, PlaneCurve):
        raise ValueError(f"curve must be a PlaneCurve, got {curve!r}")
    return curve


def _speed(curve: PlaneCurve, p: float) -> float:
    """|r'(p)|."""
    return math.hypot(curve.dx(p), curve.dz(p))


def _signed_curvature(curve: PlaneCurve, p: float) -> float:
    """κ = (x'z'' − z'x'')/|r'|³, positive when the curve turns left (centre on the left)."""
    dx, dz = curve.dx(p), curve.dz(p)
    return (dx * curve.d2z(p) - dz * curve.d2x(p)) / math.hypot(dx, dz) ** 3


def arc_length(curve: PlaneCurve, p_start: float, p_end: float) -> float:
    """Arc length s = ∫_{p_start}^{p_end} |r'(p)| dp, signed by the direction of p (§4).

    Args:
        curve: the :class:`PlaneCurve`.
        p_start, p_end: parameter limits.
    """
    curve = _check_curve(curve)
    a = float(as_finite("p_start", p_start))
    b = float(as_finite("p_end", p_end))
    value, _ = quad(lambda p: _speed(curve, p), a, b, epsabs=0.0, epsrel=1e-13, limit=200)
    return value


def curvature(curve: PlaneCurve, p):
    """Signed curvature κ(p) = (x'z'' − z'x'')/|r'|³ (positive where concave up along +x).

    Args:
        curve: the :class:`PlaneCurve`.
        p: parameter value(s), scalar or array.
    """
    curve = _check_curve(curve)
    p = as_finite("p", p)
    values = np.array([_signed_curvature(curve, float(q)) for q in p.ravel()]).reshape(p.shape)
    return scalar_or_array(values)


def _oscillation(z, dz, inertia, p0, speed0, g) -> onedim.Period:
    """§4 period for potential g z(p) and kinetic ½ inertia(p) ṗ², from p0 at speed0."""
    energy = g * z(p0) + 0.5 * speed0**2
    return onedim.period(
        lambda p: g * z(p),
        inertia,
        energy,
        p0,
        dpotential=lambda p: g * dz(p),
    )


def heavy_particle_period(
    curve: PlaneCurve, p0: float, *, g: float = 9.81, speed0: float = 0.0
) -> onedim.Period:
    """Period of a heavy particle on a smooth curve, started at p0 (§4).

    T = 2 ∫_{p1}^{p2} |r'(p)| dp / √(2 (E − g z(p))), E = g z(p0) + ½ v0², which is
    2 ∫ ds/√(2(E − g z)) in arc length. The inversion points come from
    :func:`mechval.analytic.onedim.turning_points`; a start at a maximum-height separatrix
    gives an infinite period with ``asymptotic=True``.

    Args:
        curve: the :class:`PlaneCurve` (per unit mass, so no mass argument).
        p0: starting parameter.
        g: gravitational acceleration > 0.
        speed0: initial speed |v0| >= 0 along the curve (either direction: same period).

    Returns:
        :class:`mechval.analytic.onedim.Period`; its ``lower``/``upper`` are parameter values.
    """
    curve = _check_curve(curve)
    p0 = float(as_finite("p0", p0))
    g = float(as_positive("g", g))
    speed0 = float(as_nonnegative("speed0", speed0))
    return _oscillation(
        curve.z, curve.dz, lambda p: curve.dx(p) ** 2 + curve.dz(p) ** 2, p0, speed0, g
    )


def _check_lowest(curve: PlaneCurve, p_low: float) -> None:
    """Raise unless the tangent is horizontal at p_low."""
    dz, speed = curve.dz(p_low), _speed(curve, p_low)
    if abs(dz) > HORIZONTAL_TOLERANCE * speed:
        raise ValueError(f"p_low must be a point with a horizontal tangent (z' = 0), got {p_low}")


def small_oscillation_omega(curve: PlaneCurve, p_low: float, *, g: float = 9.81) -> float:
    """ω = √(g κ) for small oscillations about the lowest point p_low (§4).

    Args:
        curve: the :class:`PlaneCurve`.
        p_low: parameter of the lowest point (z'(p_low) = 0).
        g: gravitational acceleration > 0.

    Raises:
        ValueError: the tangent is not horizontal at ``p_low``, or the curve is not
            concave up there (κ <= 0 with the curve traversed towards +x).
    """
    curve = _check_curve(curve)
    p_low = float(as_finite("p_low", p_low))
    g = float(as_positive("g", g))
    _check_lowest(curve, p_low)
    kappa = _upward_curvature(curve, p_low)
    if not kappa > 0:
        raise ValueError(f"p_low must be a minimum of z (curvature > 0), got κ = {kappa}")
    return math.sqrt(g * kappa)


def _upward_curvature(curve: PlaneCurve, p: float) -> float:
    """d²z/dx² at a horizontal tangent, whichever way p runs: κ with the sign of z''."""
    return curve.d2z(p) / curve.dx(p) ** 2


# --------------------------------------------------------------------------- parallel curve


def parallel_curve_point(curve: PlaneCurve, offset: float, p) -> CurvePoint:
    """Point X(p) = r(p) + r n(p) of the parallel curve at distance r (§5).

    n = (−z', x')/|r'| is the left normal: towards the centre of curvature where the
    signed curvature is positive (inside a concave-up track traversed towards +x).

    Args:
        curve: the :class:`PlaneCurve`.
        offset: r >= 0, the distance (the ball's radius).
        p: parameter value(s).
    """
    curve = _check_curve(curve)
    offset = float(as_nonnegative("offset", offset))
    p = as_finite("p", p)
    xs, zs = [], []
    for q in p.ravel():
        q = float(q)
        dx, dz = curve.dx(q), curve.dz(q)
        speed = math.hypot(dx, dz)
        xs.append(curve.x(q) - offset * dz / speed)
        zs.append(curve.z(q) + offset * dx / speed)
    shape = p.shape
    return CurvePoint(
        scalar_or_array(np.array(xs).reshape(shape)), scalar_or_array(np.array(zs).reshape(shape))
    )


def parallel_curve_period(
    curve: PlaneCurve, offset: float, p0: float, *, g: float = 9.81, speed0: float = 0.0
) -> onedim.Period:
    """Period of a particle on the parallel curve at distance r, started at p0 (§5).

    The centre of a ball of radius r sliding without friction in the track moves on
    X(p) = r(p) + r n(p), with X' = r'(1 − rκ): the §4 quadrature with potential
    g Z(p), Z' = z'(1 − rκ), and inertia |r'|²(1 − rκ)².

    Args:
        curve: the track, a :class:`PlaneCurve`.
        offset: r >= 0; rκ < 1 must hold over the swept arc (the ball fits the bend).
        p0: starting parameter (of the track point under the ball).
        g: gravitational acceleration > 0.
        speed0: initial speed >= 0 of the centre.

    Returns:
        :class:`mechval.analytic.onedim.Period`, inversion points as parameter values.

    Raises:
        ValueError: bad arguments, or rκ >= 1 somewhere on the swept arc (``offset``).
    """
    curve = _check_curve(curve)
    offset = float(as_nonnegative("offset", offset))
    p0 = float(as_finite("p0", p0))
    g = float(as_positive("g", g))
    speed0 = float(as_nonnegative("speed0", speed0))

    def factor(p: float) -> float:
        return 1.0 - offset * _signed_curvature(curve, p)

    def height(p: float) -> float:
        return curve.z(p) + offset * curve.dx(p) / _speed(curve, p)

    def inertia(p: float) -> float:
        return (curve.dx(p) ** 2 + curve.dz(p) ** 2) * factor(p) ** 2

    _check_fits(factor, offset, p0)
    result = _oscillation(height, lambda p: curve.dz(p) * factor(p), inertia, p0, speed0, g)
    if math.isfinite(result.lower) and math.isfinite(result.upper):
        _check_fits(factor, offset, *np.linspace(result.lower, result.upper, 65))
    return result


def _check_fits(factor: Function, offset: float, *points: float) -> None:
    """Raise unless 1 − rκ > 0 at every point (the parallel curve is regular there)."""
    for p in points:
        if not factor(float(p)) > 0.0:
            raise ValueError(
                f"offset must be smaller than the radius of curvature on the swept arc "
                f"(r κ < 1), got offset = {offset} with 1 − rκ = {factor(float(p))} at p = {p}"
            )


def parallel_curve_small_oscillation_omega(
    curve: PlaneCurve, offset: float, p_low: float, *, g: float = 9.81
) -> float:
    """ω = √(g κ/(1 − rκ)) = √(g/(ρ − r)) about the lowest point of the parallel curve (§4, §5).

    Args:
        curve: the track.
        offset: r >= 0, smaller than the radius of curvature ρ = 1/κ at ``p_low``.
        p_low: parameter of the track's lowest point (z' = 0 there).
        g: gravitational acceleration > 0.
    """
    curve = _check_curve(curve)
    offset = float(as_nonnegative("offset", offset))
    p_low = float(as_finite("p_low", p_low))
    g = float(as_positive("g", g))
    _check_lowest(curve, p_low)
    if not curve.dx(p_low) > 0:
        raise ValueError(
            f"curve must run towards +x at p_low (so that the left normal points up into "
            f"the track), got x'({p_low}) = {curve.dx(p_low)}"
        )
    kappa = _signed_curvature(curve, p_low)
    if not kappa > 0:
        raise ValueError(f"p_low must be a minimum of z (curvature > 0), got κ = {kappa}")
    if not offset * kappa < 1.0:
        raise ValueError(f"offset must be < the radius of curvature {1 / kappa}, got {offset}")
    return math.sqrt(g * kappa / (1.0 - offset * kappa))
