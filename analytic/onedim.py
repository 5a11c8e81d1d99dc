"""One-dimensional motion in a given potential, by quadrature: docs/physics.md §4.

m s̈ = −V'(s). The energy integral ½ m ṡ² + V(s) = E confines the motion to where
E − V(s) >= 0. Between two *simple* roots s1 < s2 of E − V (the inversion
points) the motion is periodic with

    T(E) = 2 ∫_{s1}^{s2} ds / √((2/m)(E − V(s))),

and the time to go from s0 to s along a monotonic branch is
t(s) = ∫_{s0}^{s} dσ / √((2/m)(E − V(σ))). A *multiple* root (V' = 0 there: a
maximum of V, the separatrix) is approached only asymptotically, and the period
is infinite; the results here say so with an explicit flag.

The integrand has inverse-square-root singularities at simple roots. It is never
integrated raw: with s = c + h sin φ, c = (s1 + s2)/2, h = (s2 − s1)/2, and

    E − V(s) = V(s2) − V(s) = d · M,   d = s2 − s = 2h sin²(π/4 − φ/2),

where M is the mean of V' over [s, s2] (a fixed Gauss-Legendre rule near the end,
(E − V)/d away from it), the integrand becomes

    h cos φ / √((2/m) d M) = √h · √(1 + sin φ) · √(m / (2M)),

smooth up to φ = π/2 and free of the cancellation E − V(s) suffers there; the
lower end is the mirror image. This is what keeps the period at ~1e-14 relative
instead of the ~1e-8 that the naive difference gives near the ends.

The kinetic energy may carry a position-dependent inertia μ(s) (½ μ(s) ṡ²), which
is how a particle on a curve or a bead in a metric 1 + z'(x)² is reduced to §4;
pass ``mass`` as a callable for that.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq, minimize_scalar

from ._checks import as_finite, as_positive, scalar_or_array

Function = Callable[[float], float]
MassLike = float | Callable[[float], float]

_EPS = np.finfo(float).eps
# Relative tolerance asked of quad: its error estimate is conservative, the
# achieved error on smooth potentials is ~1e-15 (tests/analytic/test_onedim.py).
QUAD_EPSREL = 1e-13
# Near an end (d < END_FRACTION * h) E − V is formed as d times the mean of V'
# from this many Gauss-Legendre nodes: exact to machine precision there because
# the interval [s, s_end] is short compared with the scale on which V varies.
END_FRACTION = 0.5
GAUSS_NODES = 16
# E − V within this many times the energy scale of zero at a minimum of E − V is a
# multiple root: 64 ulps, the rounding of E and V themselves (the pendulum at
# θ0 = π − 1e-6 is still a simple root, with E − V(π) ≈ 2.5e-13 of the scale).
MULTIPLE_ROOT_RTOL = 64 * _EPS


class TurningPoints(NamedTuple):
    """The inversion points bracketing the starting position (§4)."""

    lower: float
    """Largest root s1 <= s0 of E − V(s) = 0; −inf if the motion is unbounded below."""
    upper: float
    """Smallest root s2 >= s0 of E − V(s) = 0; +inf if the motion is unbounded above."""
    lower_asymptotic: bool
    """True when ``lower`` is a multiple root (V'(s1) = 0): reached only as t → −∞ or ∞."""
    upper_asymptotic: bool
    """True when ``upper`` is a multiple root (V'(s2) = 0): reached only as t → ∞."""

    @property
    def periodic(self) -> bool:
        """True when both ends are finite simple roots, so the motion is periodic."""
        return (
            math.isfinite(self.lower)
            and math.isfinite(self.upper)
            and not (self.lower_asymptotic or self.upper_asymptotic)
        )


class Period(NamedTuple):
    """Period of a one-dimensional motion and how it was obtained (§4)."""

    period: float
    """T(E) = 2 ∫ ds/√((2/m)(E − V)); inf for asymptotic (separatrix) or unbounded motion."""
    lower: float
    """Lower inversion point s1 (−inf if unbounded)."""
    upper: float
    """Upper inversion point s2 (+inf if unbounded)."""
    asymptotic: bool
    """True when an inversion point is a multiple root, so the period is infinite."""
    bounded: bool
    """False when the motion escapes to infinity on one side (period infinite)."""
    error_estimate: float
    """quad's absolute error estimate of ``period`` (0 when the period is infinite)."""


# --------------------------------------------------------------------------- helpers


def _check_callable(name: str, value) -> None:
    """Raise unless ``value`` is callable."""
    if not callable(value):
        raise ValueError(f"{name} must be callable, got {value!r}")


def _mass_function(mass: MassLike) -> Function:
    """The inertia μ(s) as a function, validating a constant mass."""
    if callable(mass):
        return mass
    constant = float(as_positive("mass", mass))
    return lambda s: constant


def _finite_difference(potential: Function) -> Function:
    """Five-point central difference for V' (error ~ ε^{4/5}); used when no dV is given."""

    def derivative(s: float) -> float:
        step = _EPS ** (1 / 5) * (1.0 + abs(s))
        return (
            8.0 * (potential(s + step) - potential(s - step))
            - (potential(s + 2 * step) - potential(s - 2 * step))
        ) / (12.0 * step)

    return derivative


@cache
def _gauss_legendre_01(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [0, 1], weights summing to 1."""
    nodes, weights = np.polynomial.legendre.leggauss(n)
    return 0.5 * (nodes + 1.0), 0.5 * weights


def _mean(function: Function, start: float, length: float) -> float:
    """Mean of ``function`` over [start, start + length] by Gauss-Legendre."""
    nodes, weights = _gauss_legendre_01(GAUSS_NODES)
    values = [function(start + t * length) for t in nodes]
    return float(np.dot(weights, values))


def _phi_integrand(
    potential, dpotential, inertia, energy, lower, upper, exact_slopes, kinks=()
) -> Function:
    """The smooth integrand of t = ∫ dφ (...) after s = c + h sin φ (see module docstring).

    With ``exact_slopes`` (a true V' was given) E − V is d times the Gauss-Legendre
    mean of V' everywhere, which has no cancellation even when V carries a large
    constant (the pendulum's −m g l cos s at small amplitude); otherwise the
    finite-difference V' is used only near the ends. Gauss-Legendre is exact only for
    smooth V', so an averaging interval containing one of the ``kinks`` (where V is
    not smooth), or lying closer to one than its own length, falls back to the exact
    ∫V' = V(s_end) − V(s).
    """
    kinks = tuple(k for k in kinks if lower < k < upper)
    centre = 0.5 * (lower + upper)
    half = 0.5 * (upper - lower)
    v_lower = potential(lower)
    v_upper = potential(upper)

    def integrand(phi: float) -> float:
        sin_phi = math.sin(phi)
        s = centre + half * sin_phi
        if phi >= 0.0:
            # distance to the upper root, without the cancellation of s2 − s
            distance = 2.0 * half * math.sin(math.pi / 4 - phi / 2) ** 2
            smooth = _far_from_kinks(s, upper, kinks)
            if smooth and (exact_slopes or distance < END_FRACTION * half):
                slope = _mean(dpotential, s, distance)  # mean of V' over [s, s2]
            else:
                slope = (v_upper - potential(s)) / distance
            stretch = 1.0 + sin_phi  # cos φ / √(1 − sin φ) = √(1 + sin φ)
        else:
            distance = 2.0 * half * math.sin(math.pi / 4 + phi / 2) ** 2
            smooth = _far_from_kinks(lower, s, kinks)
            if smooth and (exact_slopes or distance < END_FRACTION * half):
                slope = -_mean(dpotential, lower, distance)  # mean of −V' over [s1, s]
            else:
                slope = (v_lower - potential(s)) / distance
            stretch = 1.0 - sin_phi
        if not slope > 0.0:
            return math.nan  # E < V inside: the roots do not bracket an allowed interval
        return math.sqrt(half * stretch * inertia(s) / (2.0 * slope))

    del energy  # the ends use V(s1), V(s2), equal to E to the precision of the roots
    return integrand


def _far_from_kinks(a: float, b: float, kinks) -> bool:
    """True when every kink is at least b − a away from [a, b] (Gauss-Legendre converges fast)."""
    length = b - a
    return all(k <= a - length or k >= b + length for k in kinks)


def _phi_of(s: float, lower: float, upper: float) -> float:
    """Inverse of s = c + h sin φ, clipped to [−π/2, π/2]."""
    ratio = (2.0 * s - (lower + upper)) / (upper - lower)
    return math.asin(min(1.0, max(-1.0, ratio)))


def _integrate(function: Function, a: float, b: float, points=None) -> tuple[float, float]:
    """quad with the tolerances used throughout this module."""
    if a == b:
        return 0.0, 0.0
    inner = None
    if points:
        lo, hi = min(a, b), max(a, b)
        inner = [p for p in points if lo < p < hi] or None
    value, error = quad(function, a, b, epsabs=0.0, epsrel=QUAD_EPSREL, limit=400, points=inner)
    if not math.isfinite(value):
        raise ValueError(
            f"the quadrature met E < V inside [{a}, {b}]: the interval is not an allowed region"
        )
    return value, error


# --------------------------------------------------------------------------- public API


def energy_integral(potential: Function, mass: float, s, s_dot):
    """Energy E = ½ m ṡ² + V(s), the first integral of m s̈ = −V'(s) (§4).

    Args:
        potential: V(s), a callable accepting arrays if ``s`` is an array.
        mass: m > 0.
        s: position(s).
        s_dot: velocity(ies), broadcast with ``s``.

    Returns:
        E, a float for scalar input, an array otherwise.
    """
    _check_callable("potential", potential)
    mass = float(as_positive("mass", mass))
    s = as_finite("s", s)
    s_dot = as_finite("s_dot", s_dot)
    return scalar_or_array(0.5 * mass * s_dot**2 + np.asarray(potential(s), dtype=float))


def turning_points(
    potential: Function,
    energy: float,
    s0: float,
    *,
    dpotential: Function | None = None,
    initial_step: float | None = None,
    max_distance: float = 1e6,
    multiple_root_rtol: float = MULTIPLE_ROOT_RTOL,
) -> TurningPoints:
    """Inversion points s1 <= s0 <= s2 of E − V(s) = 0 around s0 (§4).

    Steps outward from s0 on each side with geometrically growing steps until
    E − V < 0 (then ``brentq``) or until a dip of E − V is seen (then a local
    minimisation decides: a negative minimum brackets a root, a minimum within
    ``multiple_root_rtol`` of zero *is* a multiple root, i.e. the separatrix).
    A sign change at a point where V' ≈ 0 (an inflection root) is also flagged
    as multiple. If s0 is itself a root (released from rest) it is the inversion
    point on the side opposite to the force.

    Args:
        potential: V(s), scalar callable.
        energy: E >= V(s0).
        s0: starting position.
        dpotential: V'(s); a five-point finite difference is used if omitted.
        initial_step: first step of the outward search (default 1e-3 (1 + |s0|)).
            Dips of E − V narrower than the local step (~20 % of the distance from
            s0) can be missed; pass a smaller step for such potentials.
        max_distance: how far from s0 to search before declaring the motion unbounded.
        multiple_root_rtol: |E − V| and |V'|·distance below this times the energy
            scale count as zero, i.e. a multiple root.

    Returns:
        :class:`TurningPoints`.

    Raises:
        ValueError: non-callable ``potential``, non-finite arguments, ``energy`` < V(s0),
            or s0 at rest at an equilibrium (E = V(s0) and V'(s0) = 0).
    """
    _check_callable("potential", potential)
    energy = float(as_finite("energy", energy))
    s0 = float(as_finite("s0", s0))
    max_distance = float(as_positive("max_distance", max_distance))
    multiple_root_rtol = float(as_positive("multiple_root_rtol", multiple_root_rtol))
    if initial_step is None:
        initial_step = 1e-3 * (1.0 + abs(s0))
    initial_step = float(as_positive("initial_step", initial_step))
    if dpotential is None:
        dpotential = _finite_difference(potential)
    else:
        _check_callable("dpotential", dpotential)

    def excess(s: float) -> float:
        return energy - potential(s)

    v0 = float(potential(s0))
    if not math.isfinite(v0):
        raise ValueError(f"potential must be finite at s0, got V({s0}) = {v0}")
    scale = abs(energy) + abs(v0) + abs(energy - v0)
    if scale == 0.0:
        scale = 1.0
    zero_energy = 16 * _EPS * scale
    if energy - v0 < -zero_energy:
        raise ValueError(f"energy must be >= V(s0) = {v0}, got {energy}")
    search = _RootSearch(
        excess, dpotential, s0, initial_step, max_distance, multiple_root_rtol * scale
    )
    if energy - v0 <= zero_energy:
        return _from_rest(search, energy)
    lower, lower_multiple = search.outward(-1.0)
    upper, upper_multiple = search.outward(+1.0)
    return TurningPoints(lower, upper, lower_multiple, upper_multiple)


@dataclass(frozen=True)
class _RootSearch:
    """The outward search of :func:`turning_points` from ``s0``: E − V as ``excess``, its
    steps, and ``energy_tol``, the |E − V| (and |V'|·distance) that counts as zero."""

    excess: Function
    dpotential: Function
    s0: float
    initial_step: float
    max_distance: float
    energy_tol: float

    def is_multiple(self, root: float) -> bool:
        """V' ≈ 0 at ``root``: a multiple root (the separatrix, or an inflection root)."""
        length = max(abs(root - self.s0), self.initial_step)
        return abs(self.dpotential(root)) * length <= self.energy_tol

    def outward(self, direction: float) -> tuple[float, bool]:
        """The first root of E − V from s0 in ``direction`` and whether it is multiple;
        (±inf, False) where none lies within ``max_distance``."""
        excess, s0 = self.excess, self.s0
        previous = (s0, excess(s0))
        current = previous
        step = self.initial_step
        while abs(current[0] - s0) < self.max_distance:
            nxt = current[0] + direction * step
            g_next = excess(nxt)
            if g_next < 0.0:
                start = current[0]
                if not current[1] > 0.0:
                    # s0 is itself a root: find a point of the allowed interval before nxt
                    start = _allowed_point(excess, s0, nxt)
                root = brentq(excess, start, nxt, xtol=1e-300, maxiter=500)
                return root, self.is_multiple(root)
            # strict on both sides: E − V creeping to 0 at infinity (a Morse well at
            # dissociation) is not a dip
            if current[1] < previous[1] and current[1] < g_next:
                dip = _inspect_dip(excess, previous[0], current[0], nxt)
                if dip is not None:
                    x_min, g_min = dip
                    if abs(g_min) <= self.energy_tol:
                        return x_min, True
                    if g_min < 0.0:
                        root = brentq(excess, previous[0], x_min, xtol=1e-300, maxiter=500)
                        return root, self.is_multiple(root)
            previous, current = current, (nxt, g_next)
            step *= 1.2
        return direction * math.inf, False


def _from_rest(search: _RootSearch, energy: float) -> TurningPoints:
    """Released from rest (E = V(s0)): s0 is the inversion point on the side opposite to
    the force, the other found by the outward search along the force."""
    s0 = search.s0
    force = -float(search.dpotential(s0))
    if abs(force) * search.initial_step <= search.energy_tol:
        raise ValueError(
            f"energy must exceed V(s0) when s0 = {s0} is an equilibrium "
            f"(V'(s0) = {-force}), got {energy}: the particle stays at rest"
        )
    if force > 0:
        upper, upper_multiple = search.outward(+1.0)
        return TurningPoints(s0, upper, False, upper_multiple)
    lower, lower_multiple = search.outward(-1.0)
    return TurningPoints(lower, s0, lower_multiple, False)


def _allowed_point(excess: Function, root: float, beyond: float) -> float:
    """A point strictly between ``root`` (E − V = 0) and ``beyond`` where E − V > 0."""
    for k in range(1, 60):
        point = root + (beyond - root) * 0.5**k
        if excess(point) > 0.0:
            return point
    raise ValueError(
        f"energy leaves no allowed interval next to s0 = {root}: amplitude below resolution"
    )


def _inspect_dip(excess: Function, a: float, b: float, c: float) -> tuple[float, float] | None:
    """Minimise E − V inside a bracket (a, b, c) with g(b) below g(a) and <= g(c)."""
    lo, hi = min(a, c), max(a, c)
    try:
        result = minimize_scalar(excess, bracket=(a, b, c), method="brent", tol=1e-12)
        x_min, g_min = float(result.x), float(result.fun)
        if not lo <= x_min <= hi:
            raise RuntimeError("left the bracket")
    except (ValueError, RuntimeError):
        result = minimize_scalar(
            excess, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12 * (1 + hi - lo)}
        )
        x_min, g_min = float(result.x), float(result.fun)
    return x_min, g_min


def period_between(
    potential: Function,
    lower: float,
    upper: float,
    *,
    mass: MassLike = 1.0,
    dpotential: Function | None = None,
    breakpoints: Sequence[float] = (),
) -> tuple[float, float]:
    """Period of the oscillation between two given simple inversion points (§4).

    T = 2 ∫_{s1}^{s2} √(μ(s) / (2 (E − V(s)))) ds with E = V(s1) = V(s2), computed
    after the substitution s = c + h sin φ described in the module docstring.

    Args:
        potential: V(s), scalar callable.
        lower: s1, a simple root of E − V.
        upper: s2 > s1, a simple root with V(s2) = V(s1) = E.
        mass: m > 0, or a callable μ(s) > 0 for a kinetic energy ½ μ(s) ṡ².
        dpotential: V'(s); a five-point finite difference is used if omitted.
        breakpoints: positions in (s1, s2) where V or μ is not smooth (passed to quad).

    Returns:
        (T, quad's absolute error estimate of T).

    Raises:
        ValueError: non-finite or unordered ``lower``/``upper``, bad ``mass``, or
            E < V somewhere inside (the ends are not consecutive roots).
    """
    _check_callable("potential", potential)
    lower = float(as_finite("lower", lower))
    upper = float(as_finite("upper", upper))
    if not upper > lower:
        raise ValueError(f"upper must be > lower = {lower}, got {upper}")
    inertia = _mass_function(mass)
    exact_slopes = dpotential is not None
    if dpotential is None:
        dpotential = _finite_difference(potential)
    else:
        _check_callable("dpotential", dpotential)
    breakpoints = [float(b) for b in as_finite("breakpoints", list(breakpoints)).ravel()]
    integrand = _phi_integrand(
        potential, dpotential, inertia, None, lower, upper, exact_slopes, breakpoints
    )
    points = [_phi_of(b, lower, upper) for b in breakpoints] + [0.0]
    half_time, error = _integrate(integrand, -math.pi / 2, math.pi / 2, points)
    return 2.0 * half_time, 2.0 * error


def period(
    potential: Function,
    mass: MassLike,
    energy: float,
    s0: float,
    *,
    dpotential: Function | None = None,
    breakpoints: Sequence[float] = (),
    initial_step: float | None = None,
    max_distance: float = 1e6,
    multiple_root_rtol: float = MULTIPLE_ROOT_RTOL,
) -> Period:
    """Period T(E) of the motion through s0 at energy E (§4).

    T(E) = 2 ∫_{s1}^{s2} ds / √((2/m)(E − V(s))) between the inversion points of
    :func:`turning_points`, by the singularity-free quadrature of
    :func:`period_between`. Domain: E >= V(s0). If an inversion point is a multiple
    root (separatrix) or the motion is unbounded, the period is ``inf`` and the
    result says which.

    Args:
        potential: V(s), scalar callable.
        mass: m > 0, or a callable μ(s) > 0 (kinetic energy ½ μ(s) ṡ²).
        energy: E.
        s0: a position on the orbit.
        dpotential: V'(s) (recommended; else a finite difference).
        breakpoints: positions where V or μ is not smooth.
        initial_step, max_distance, multiple_root_rtol: as in :func:`turning_points`.

    Returns:
        :class:`Period`.
    """
    _mass_function(mass)
    points = turning_points(
        potential,
        energy,
        s0,
        dpotential=dpotential,
        initial_step=initial_step,
        max_distance=max_distance,
        multiple_root_rtol=multiple_root_rtol,
    )
    bounded = math.isfinite(points.lower) and math.isfinite(points.upper)
    asymptotic = points.lower_asymptotic or points.upper_asymptotic
    if not points.periodic:
        return Period(math.inf, points.lower, points.upper, asymptotic, bounded, 0.0)
    value, error = period_between(
        potential,
        points.lower,
        points.upper,
        mass=mass,
        dpotential=dpotential,
        breakpoints=breakpoints,
    )
    return Period(value, points.lower, points.upper, False, True, error)


def time_to(
    potential: Function,
    mass: MassLike,
    energy: float,
    s0: float,
    s,
    *,
    dpotential: Function | None = None,
    initial_step: float | None = None,
    multiple_root_rtol: float = MULTIPLE_ROOT_RTOL,
):
    """Time t(s) = |∫_{s0}^{s} dσ / √((2/m)(E − V(σ)))| along a monotonic branch (§4).

    The time taken to go from s0 to s without turning, on the orbit of energy E
    through s0. Simple inversion points may be either limit (the singularity is
    removed as in :func:`period_between`); a multiple root gives ``inf``.

    Args:
        potential: V(s), scalar callable.
        mass: m > 0, or a callable μ(s) > 0.
        energy: E >= V(s0).
        s0: start.
        s: end position(s), each within the inversion points [s1, s2] around s0.
        dpotential: V'(s) (recommended; else a finite difference).
        initial_step, multiple_root_rtol: as in :func:`turning_points`.

    Returns:
        t >= 0, a float for scalar ``s``, an array otherwise.

    Raises:
        ValueError: as :func:`turning_points`, or ``s`` outside [s1, s2].
    """
    _mass_function(mass)
    targets = as_finite("s", s)
    points = turning_points(
        potential,
        energy,
        s0,
        dpotential=dpotential,
        initial_step=initial_step,
        multiple_root_rtol=multiple_root_rtol,
    )
    targets = _within_inversion_points(targets, points, s0, s)
    inertia = _mass_function(mass)
    exact_slopes = dpotential is not None
    dpotential = _finite_difference(potential) if dpotential is None else dpotential
    s0 = float(s0)

    if points.periodic:
        integrand = _phi_integrand(
            potential, dpotential, inertia, energy, points.lower, points.upper, exact_slopes
        )
        phi0 = _phi_of(s0, points.lower, points.upper)

        def one(target: float) -> float:
            phi = _phi_of(target, points.lower, points.upper)
            return abs(_integrate(integrand, phi0, phi, [0.0])[0])

    else:

        def one(target: float) -> float:
            return _open_branch_time(
                potential, dpotential, inertia, energy, points, s0, float(target)
            )

    times = np.array([one(t) for t in targets.ravel()]).reshape(targets.shape)
    return scalar_or_array(times)


def _within_inversion_points(targets, points: TurningPoints, s0: float, s):
    """``targets`` (the positions ``s`` as given) clipped onto [s1, s2]: a target given as
    the exact inversion point may sit an ulp or two outside the computed root; anything
    further out is refused."""
    slack = 8 * _EPS * (abs(s0) + abs(targets) + 1.0)
    targets = np.where(
        (targets < points.lower) & (targets >= points.lower - slack), points.lower, targets
    )
    targets = np.where(
        (targets > points.upper) & (targets <= points.upper + slack), points.upper, targets
    )
    if np.any(targets < points.lower) or np.any(targets > points.upper):
        raise ValueError(
            f"s must lie within the inversion points [{points.lower}, {points.upper}], got {s!r}"
        )
    return targets


def _open_branch_time(potential, dpotential, inertia, energy, points, s0, target) -> float:
    """t between s0 and target when the orbit is not periodic (one end multiple or open)."""
    a, b = min(s0, target), max(s0, target)
    if a == b:
        return 0.0
    for end, multiple in (
        (points.lower, points.lower_asymptotic),
        (points.upper, points.upper_asymptotic),
    ):
        if multiple and end in (a, b):
            return math.inf
    simple_lower = a == points.lower and not points.lower_asymptotic
    simple_upper = b == points.upper and not points.upper_asymptotic
    middle = 0.5 * (a + b)
    total = 0.0
    for start, stop, root in ((a, middle, simple_lower), (middle, b, simple_upper)):
        if root:
            # s = r ± (middle − r) w²: the 1/√ singularity at the simple root r goes away
            r = start if start == a else stop
            span = middle - r
            v_root = potential(r)

            def near_root(w, r=r, span=span, v_root=v_root):
                s_w = r + span * w * w
                distance = abs(span) * w * w
                if distance < END_FRACTION * abs(span):
                    lo = min(s_w, r)
                    slope = abs(_mean(dpotential, lo, distance))
                else:
                    slope = (v_root - potential(s_w)) / distance
                if not slope > 0.0:
                    return math.nan
                return 2.0 * math.sqrt(abs(span) * inertia(s_w) / (2.0 * slope))

            total += _integrate(near_root, 0.0, 1.0)[0]
        else:

            def regular(x):
                excess = energy - potential(x)
                return math.sqrt(inertia(x) / (2.0 * excess)) if excess > 0 else math.nan

            total += _integrate(regular, start, stop)[0]
    return total


def small_oscillation_omega(d2potential: Function, mass: float, x0: float) -> float:
    """Angular frequency of small oscillations about a minimum, ω = √(V''(x0)/m) (§4).

    Args:
        d2potential: V''(s), scalar callable.
        mass: m > 0.
        x0: a minimum of V (V'(x0) = 0 is the caller's responsibility).

    Returns:
        ω > 0, rad/s; the small-amplitude period is 2π/ω.

    Raises:
        ValueError: ``x0`` not finite or V''(x0) <= 0 (not a strict minimum), bad ``mass``.
    """
    _check_callable("d2potential", d2potential)
    mass = float(as_positive("mass", mass))
    x0 = float(as_finite("x0", x0))
    curvature = float(d2potential(x0))
    if not curvature > 0.0:
        raise ValueError(
            f"x0 must be a strict minimum of V (V''(x0) > 0), got x0 = {x0}, V'' = {curvature}"
        )
    return math.sqrt(curvature / mass)
