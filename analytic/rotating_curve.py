"""Bead on z = λ|x|ⁿ in a vertical plane rotating at ω about the vertical: docs/physics.md §9.

In the rotating plane the bead (per unit mass) has kinetic energy ½ ṡ² =
½ (1 + z'(x)²) ẋ² and the effective potential F = g z − ½ ω² x², so
s̈ = −g z'(s) + ω² x x'(s). For z = λ|x|ⁿ (n > 1, λ > 0):

- F'(x) = 0 at x = 0 and at x̄ = ±(ω²/(nλg))^{1/(n−2)} (n ≠ 2);
- F''(x̄) = (n − 2) ω², F''(0) = −ω² for n > 2, +∞ for 1 < n < 2;
  so n > 2: x = 0 unstable, ±x̄ stable; 1 < n < 2: the reverse; n = 2: F'' = 2λg − ω²,
  stable iff λg > ω²/2, neutral (all x equilibria) at equality.
- Small oscillations about a stable x̄: ω_s² = d²F/ds² = F''(x̄)/(1 + z'(x̄)²), since
  F' = 0 there and ds/dx = √(1 + z'²).
- n = 2, amplitude A about 0: T = 4 E(−4λ²A²)/√(2gλ − ω²) (scipy ellipe, parameter
  m = −4λ²A² < 0), from T = (4/√κ) ∫_0^{π/2} √(1 + 4λ²A² sin²φ) dφ, κ = 2λg − ω².
- n = 2 at ω² = 2λg: F is flat, the energy is ½ ṡ², so ṡ is constant:
  (1 + 4λ²x²) ẍ + 4λ² x ẋ² = 0, s(t) = s0 + ṡ0 t with
  s(x) = ½ x √(1 + 4λ²x²) + asinh(2λx)/(4λ).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.special import ellipe

from . import onedim
from ._checks import as_finite, as_nonnegative, as_positive, scalar_or_array

_EPS = np.finfo(float).eps


class Equilibrium(NamedTuple):
    """A relative equilibrium of the bead and its stability (§9)."""

    x: float
    """Position x of the equilibrium."""
    stability: str
    """"stable", "unstable" or "neutral" (n = 2 at ω² = 2λg, or ω = 0 with n > 2 at 0 is stable)."""
    curvature: float
    """d²F/ds² there (may be +inf for 1 < n < 2 at x = 0)."""
    omega: float
    """Small-oscillation angular frequency √(d²F/ds²); nan if unstable, 0 if neutral or
    non-harmonic with a flat bottom, +inf where F ~ |x|ⁿ with n < 2 (period → 0)."""


class CriticalMotion(NamedTuple):
    """Uniform motion of the bead on the parabola at ω² = 2λg (§9)."""

    s: float | np.ndarray
    """Arc length from the vertex, s0 + ṡ0 t."""
    s_dot: float | np.ndarray
    """Constant speed along the curve ṡ0 = √(1 + 4λ²x0²) ẋ0."""
    x: float | np.ndarray
    """x(t), inverse of s(x) = ½ x √(1 + 4λ²x²) + asinh(2λx)/(4λ)."""
    x_dot: float | np.ndarray
    """ẋ(t) = ṡ0 / √(1 + 4λ²x²)."""


def _check(n, lam, omega, g):
    """Validate the curve and rotation parameters."""
    n = float(as_finite("n", n))
    if not n > 1.0:
        raise ValueError(f"n must be > 1 (the curve is smooth at the vertex), got {n}")
    lam = float(as_positive("lam", lam))
    omega = float(as_nonnegative("omega", omega))
    g = float(as_positive("g", g))
    return n, lam, omega, g


def effective_potential(x, n: float, lam: float, omega: float, *, g: float = 9.81):
    """F(x) = g λ|x|ⁿ − ½ ω² x² per unit mass (§9)."""
    n, lam, omega, g = _check(n, lam, omega, g)
    x = as_finite("x", x)
    return scalar_or_array(g * lam * np.abs(x) ** n - 0.5 * omega**2 * x**2)


def _slope(x: float, n: float, lam: float) -> float:
    """z'(x) = n λ |x|^{n−1} sign x."""
    return math.copysign(n * lam * abs(x) ** (n - 1.0), x) if x != 0.0 else 0.0


def equilibria(n: float, lam: float, omega: float, *, g: float = 9.81) -> tuple[Equilibrium, ...]:
    """Equilibria of the bead on z = λ|x|ⁿ rotating at ω, with stability and frequency (§9).

    Args:
        n: exponent > 1.
        lam: λ > 0.
        omega: ω >= 0, rad/s.
        g: g > 0.

    Returns:
        (x = 0, and −x̄, +x̄ when n ≠ 2 and ω > 0), each an :class:`Equilibrium`. For
        n = 2 at the critical ω² = 2λg every x is an equilibrium; only x = 0 is listed,
        marked neutral.
    """
    n, lam, omega, g = _check(n, lam, omega, g)
    if n == 2.0:
        kappa = 2.0 * lam * g - omega**2
        if abs(kappa) <= 64 * _EPS * 2.0 * lam * g:
            return (Equilibrium(0.0, "neutral", 0.0, 0.0),)
        if kappa > 0:
            return (Equilibrium(0.0, "stable", kappa, math.sqrt(kappa)),)
        return (Equilibrium(0.0, "unstable", kappa, math.nan),)
    if n < 2.0:
        origin = Equilibrium(0.0, "stable", math.inf, math.inf)
    elif omega > 0.0:
        origin = Equilibrium(0.0, "unstable", -(omega**2), math.nan)
    else:
        # F = gλ|x|ⁿ, a flat-bottomed minimum: stable, frequency → 0 with the amplitude
        origin = Equilibrium(0.0, "stable", 0.0, 0.0)
    if omega == 0.0:
        return (origin,)
    x_bar = (omega**2 / (n * lam * g)) ** (1.0 / (n - 2.0))
    curvature = (n - 2.0) * omega**2 / (1.0 + _slope(x_bar, n, lam) ** 2)
    if n > 2.0:
        side = ("stable", math.sqrt(curvature))
    else:
        side = ("unstable", math.nan)
    return (
        origin,
        Equilibrium(-x_bar, side[0], curvature, side[1]),
        Equilibrium(x_bar, side[0], curvature, side[1]),
    )


def parabola_period(lam: float, omega: float, amplitude: float, *, g: float = 9.81) -> float:
    """Exact period on z = λx² about x = 0: T = 4 E(−4λ²A²)/√(2gλ − ω²) (§9).

    Args:
        lam: λ > 0.
        omega: ω >= 0 with ω² < 2λg (stable vertex).
        amplitude: A > 0, the largest |x|.
        g: g > 0.

    Raises:
        ValueError: ω² >= 2λg (``omega``), bad ``lam``/``amplitude``/``g``.
    """
    _, lam, omega, g = _check(2.0, lam, omega, g)
    amplitude = float(as_positive("amplitude", amplitude))
    kappa = 2.0 * g * lam - omega**2
    if not kappa > 0:
        raise ValueError(
            f"omega must satisfy ω² < 2λg = {2 * g * lam} (stable vertex), got {omega}"
        )
    return 4.0 * float(ellipe(-4.0 * lam**2 * amplitude**2)) / math.sqrt(kappa)


def oscillation_period(
    n: float, lam: float, omega: float, x0: float, *, g: float = 9.81
) -> onedim.Period:
    """Period of the bead released from rest at x0, by the §4 quadrature (§9).

    T = 2 ∫ √((1 + z'(x)²)/(2 (F(x0) − F(x)))) dx between the inversion points around
    x0 (those of :func:`mechval.analytic.onedim.turning_points`): the arc-length metric is the
    position-dependent inertia. x = 0 is passed as a breakpoint where |x|ⁿ is not
    smooth (n not an even integer).

    Args:
        n, lam, omega, g: as in :func:`equilibria`.
        x0: release position (at rest), not an equilibrium.

    Returns:
        :class:`mechval.analytic.onedim.Period` in x.
    """
    n, lam, omega, g = _check(n, lam, omega, g)
    x0 = float(as_finite("x0", x0))

    def potential(x: float) -> float:
        return g * lam * abs(x) ** n - 0.5 * omega**2 * x * x

    def dpotential(x: float) -> float:
        return g * _slope(x, n, lam) - omega**2 * x

    smooth = n == round(n) and round(n) % 2 == 0
    return onedim.period(
        potential,
        lambda x: 1.0 + _slope(x, n, lam) ** 2,
        potential(x0),
        x0,
        dpotential=dpotential,
        breakpoints=() if smooth else (0.0,),
    )


def parabola_arc_length(lam: float, x):
    """s(x) = ½ x √(1 + 4λ²x²) + asinh(2λx)/(4λ), arc length of z = λx² from the vertex."""
    lam = float(as_positive("lam", lam))
    x = as_finite("x", x)
    return scalar_or_array(_arc(lam, x))


def _arc(lam: float, x):
    """Arc length of z = λx² from 0 to x."""
    return 0.5 * x * np.sqrt(1.0 + 4.0 * lam**2 * x**2) + np.arcsinh(2.0 * lam * x) / (4.0 * lam)


def critical_uniform_motion(lam: float, x0: float, x_dot0: float, t) -> CriticalMotion:
    """Motion on z = λx² at the critical ω² = 2λg: constant speed along the curve (§9).

    The effective potential is flat, so ṡ = √(1 + 4λ²x0²) ẋ0 for ever and
    s(t) = s(x0) + ṡ t; x(t) inverts s(x) by Newton from x = s (|x| <= |s|, and s(x)
    is convex for x > 0, odd, so the iteration converges monotonically). g does not
    appear (ω is set by it).

    Args:
        lam: λ > 0.
        x0: initial position.
        x_dot0: initial ẋ.
        t: time(s).

    Returns:
        :class:`CriticalMotion`.
    """
    lam = float(as_positive("lam", lam))
    x0 = float(as_finite("x0", x0))
    x_dot0 = float(as_finite("x_dot0", x_dot0))
    t = as_finite("t", t)
    speed = math.sqrt(1.0 + 4.0 * lam**2 * x0**2) * x_dot0
    s = _arc(lam, x0) + speed * t
    flat = np.atleast_1d(s).astype(float)
    x = flat.copy()
    # Newton by hand: scipy's array newton stops on an absolute step only, which is
    # either too loose or never met for large |x|; stop at a relative step of 4ε.
    for _ in range(100):
        step = (_arc(lam, x) - flat) / np.sqrt(1.0 + 4.0 * lam**2 * x**2)
        x = x - step
        if np.all(np.abs(step) <= 4 * _EPS * np.maximum(np.abs(x), 1e-300)):
            break
    x = np.asarray(x).reshape(np.shape(s))
    x_dot = speed / np.sqrt(1.0 + 4.0 * lam**2 * x**2)
    return CriticalMotion(
        scalar_or_array(s),
        scalar_or_array(np.full(np.shape(s), speed)),
        scalar_or_array(x),
        scalar_or_array(x_dot),
    )
