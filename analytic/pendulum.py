"""The simple (and compound) pendulum, exactly: docs/physics.md §6.

θ̈ + (g/l) sin θ = 0, with θ measured from the downward vertical. The motion is
classified by the energy e = E/(m g l) = l θ̇²/(2g) − cos θ:

- oscillation (−1 < e < 1): sin(θ/2) = k sn(ω0 t + u0, k), k² = (1 + e)/2,
  period T = 4 K(k)/ω0;
- rotation (e > 1): θ/2 = am(ω0 t/k + u0, k), k² = 2/(e + 1), one full turn
  takes T = 2 k K(k)/ω0;
- separatrix (e = 1): sin(θ/2) = tanh(ω0 t + u0); θ → ±π only as t → ∞.

A bob with its own moment of inertia I about its centre (the *compound*
pendulum, inertia ratio ρ = I/(m l²)) obeys the same equation with the
equivalent length l_eq = l (1 + ρ), so every function takes ``inertia_ratio``
and accounts for it exactly. The rod tension (the force along the rod on the
bob, positive when pulling it towards the pivot) is m(l θ̇² + g cos θ) whatever ρ.

scipy's elliptic functions take the parameter m = k², not the modulus k. Near
the separatrix everything is computed from the complementary parameter
m1 = 1 − k², formed without cancellation from cos²(θ0/2): K by ``ellipkm1``, the
initial phase by Carlson's R_F, and sn, cn, dn, am by the arithmetic-geometric
mean seeded with k' = √m1 (Abramowitz & Stegun 16.4), because scipy's ``ellipj``
switches to a first-order expansion for m > 1 − 1e-9 that fails at u ~ K (it put
θ 2π off for swings within 1e-6 rad of the top).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from fractions import Fraction

import numpy as np
from scipy.special import ellipkm1, elliprf

from ._checks import as_finite, as_nonnegative, as_positive, scalar_or_array

# Inputs carry rounding: 1 − e within this many ulps of the terms it is formed from
# is the separatrix to within the precision of the initial conditions themselves.
SEPARATRIX_ULPS = 16


class PendulumRegime(StrEnum):
    """Which of the three kinds of motion §6 distinguishes."""

    OSCILLATION = "oscillation"
    ROTATION = "rotation"
    SEPARATRIX = "separatrix"


def _check_common(length, g, inertia_ratio) -> tuple[float, float, float]:
    length = float(as_positive("length", length))
    g = float(as_positive("g", g))
    inertia_ratio = float(as_nonnegative("inertia_ratio", inertia_ratio))
    return length, g, inertia_ratio


def is_upright_at_rest(theta0: float, omega0: float) -> bool:
    """Whether (θ0, θ̇0) is the unstable upright equilibrium: at rest on π (mod 2π), to
    within the rounding of π itself. It never moves in exact arithmetic: no period."""
    wrapped, _ = _wrap(float(theta0))
    return omega0 == 0.0 and abs(abs(wrapped) - math.pi) <= 4 * np.finfo(float).eps * math.pi


def _wrap(theta):
    """Angle in [−π, π) and the multiple of 2π removed."""
    turns = np.floor((theta + np.pi) / (2 * np.pi))
    return theta - 2 * np.pi * turns, turns


def energy(theta, theta_dot, length: float, g: float, inertia_ratio: float = 0.0):
    """Dimensionless energy e = E/(m g l) = l_eq θ̇²/(2g) − cos θ (§6).

    Args:
        theta: angle from the downward vertical, rad (array or scalar).
        theta_dot: angular velocity, rad/s (same shape as ``theta``).
        length: rod length l > 0, m.
        g: gravitational acceleration > 0, m/s².
        inertia_ratio: ρ = I_cm/(m l²) >= 0 of the bob; l_eq = l(1 + ρ).

    Returns:
        e, with −1 at rest at the bottom, 1 on the separatrix.
    """
    length, g, inertia_ratio = _check_common(length, g, inertia_ratio)
    theta = as_finite("theta", theta)
    theta_dot = as_finite("theta_dot", theta_dot)
    l_eq = length * (1.0 + inertia_ratio)
    return scalar_or_array(l_eq * theta_dot**2 / (2 * g) - np.cos(theta))


def rod_tension(theta, theta_dot, length: float, g: float, mass: float):
    """Tension of the rod, T = m (l θ̇² + g cos θ), N (§6); negative in compression.

    Args:
        theta: angle from the downward vertical, rad.
        theta_dot: angular velocity, rad/s.
        length: rod length l > 0, m (pivot to the bob's centre of mass).
        g: gravitational acceleration > 0, m/s².
        mass: bob mass m > 0, kg.
    """
    length, g, _ = _check_common(length, g, 0.0)
    mass = float(as_positive("mass", mass))
    theta = as_finite("theta", theta)
    theta_dot = as_finite("theta_dot", theta_dot)
    return scalar_or_array(mass * (length * theta_dot**2 + g * np.cos(theta)))


def _one_minus_e_exactly(theta0: float, omega0: float, l_eq: float, g: float) -> float:
    c = Fraction(math.cos(theta0 / 2))
    return float(2 * c * c - Fraction(l_eq) * Fraction(omega0) ** 2 / (2 * Fraction(g)))


def _one_minus_e(theta0, omega0, l_eq, g):
    """1 − e = 2cos²(θ0/2) − l θ̇0²/(2g), formed without cancellation near the separatrix.

    Near the separatrix both terms are close to 2 (from θ0 = 0 at θ̇0 = 2√(g/l)(1 + δ),
    1 − e = −4δ − 2δ²), so a float subtraction keeps the rounding of each term and little
    else: at δ = 1e-12 the period lost digits to 1.5e-6 relative. The kinetic term and
    the difference are therefore formed exactly, in rationals from the doubles given
    (only cos(θ0/2) is rounded, once), and the result is rounded once.
    """
    return np.vectorize(_one_minus_e_exactly, otypes=[float])(theta0, omega0, l_eq, g)


def _separatrix_band(theta0, omega0, l_eq, g):
    """|1 − e| below this is the separatrix: the rounding of the two terms of 1 − e."""
    scale = 2 * np.cos(theta0 / 2) ** 2 + l_eq * omega0**2 / (2 * g)
    return SEPARATRIX_ULPS * np.finfo(float).eps * scale


def _incomplete_f(phi: float, m1: float) -> float:
    """F(φ | m) for any real φ, from m1 = 1 − m: sin φ R_F(cos²φ, cos²φ + m1 sin²φ, 1)
    on |φ| <= π/2, and F(φ + nπ) = F(φ) + 2nK beyond."""
    turns = math.floor(phi / math.pi + 0.5)
    r = phi - turns * math.pi
    sin, cos = math.sin(r), math.cos(r)
    partial = sin * float(elliprf(cos * cos, cos * cos + m1 * sin * sin, 1.0))
    return partial + 2 * turns * float(ellipkm1(m1)) if turns else partial


def _jacobi(u, m1: float):
    """sn, cn, dn and am(u) for parameter m = 1 − m1 (A&S 16.4.3, 16.9.1).

    am(u) comes from the arithmetic-geometric mean seeded with b0 = √m1, and
    dn = √(m1 + m cn²), a sum of positive terms: it keeps its relative precision
    where it is smallest (dn(K) = k'), which sets θ near the top.
    """
    u = np.asarray(u, dtype=float)
    m = 1.0 - m1
    a, b, c = 1.0, math.sqrt(m1), math.sqrt(m)
    ratios = []
    while abs(c) > np.finfo(float).eps * a and len(ratios) < 16:
        a, b, c = (a + b) / 2, math.sqrt(a * b), (a - b) / 2
        ratios.append(c / a)
    phi = (2.0 ** len(ratios)) * a * u
    for ratio in reversed(ratios):
        phi = (phi + np.arcsin(ratio * np.sin(phi))) / 2
    sn, cn = np.sin(phi), np.cos(phi)
    return sn, cn, np.sqrt(m1 + m * cn * cn), phi


def classify(theta0, omega0, length: float, g: float, inertia_ratio: float = 0.0):
    """Regime of the motion started at (θ0, θ̇0) (§6).

    Args:
        theta0: initial angle, rad, scalar.
        omega0: initial angular velocity, rad/s, scalar.
        length, g, inertia_ratio: as in :func:`energy`.

    Returns:
        The :class:`PendulumRegime`. Energies within ``SEPARATRIX_ULPS`` ulps of
        e = 1 count as the separatrix.
    """
    length, g, inertia_ratio = _check_common(length, g, inertia_ratio)
    theta0 = float(as_finite("theta0", theta0))
    omega0 = float(as_finite("omega0", omega0))
    l_eq = length * (1 + inertia_ratio)
    one_minus_e = float(_one_minus_e(theta0, omega0, l_eq, g))
    if abs(one_minus_e) <= _separatrix_band(theta0, omega0, l_eq, g):
        return PendulumRegime.SEPARATRIX
    return PendulumRegime.OSCILLATION if one_minus_e > 0 else PendulumRegime.ROTATION


def period(theta0, omega0=0.0, *, length: float, g: float, inertia_ratio: float = 0.0):
    """Exact period: of the oscillation, or of one full turn of a rotation (§6).

    T = 4 K(k)/ω0 for an oscillation (k² = (1 + e)/2), T = 2 k K(k)/ω0 for a
    rotation (k² = 2/(e + 1)), infinite on the separatrix; ω0 = √(g/l_eq).

    Args:
        theta0: initial angle(s), rad; broadcast against ``omega0``.
        omega0: initial angular velocity(ies), rad/s.
        length: rod length > 0, m.
        g: gravitational acceleration > 0, m/s².
        inertia_ratio: ρ = I_cm/(m l²) >= 0; l_eq = l(1 + ρ).

    Returns:
        Period(s) in s (``inf`` on the separatrix).
    """
    length, g, inertia_ratio = _check_common(length, g, inertia_ratio)
    theta0, omega0 = np.broadcast_arrays(as_finite("theta0", theta0), as_finite("omega0", omega0))
    l_eq = length * (1 + inertia_ratio)
    natural = math.sqrt(g / l_eq)
    one_minus_e = _one_minus_e(theta0, omega0, l_eq, g)
    e = 1 - one_minus_e
    tol = _separatrix_band(theta0, omega0, l_eq, g)
    result = np.full(theta0.shape, np.inf)
    osc = one_minus_e > tol
    rot = one_minus_e < -tol
    # Oscillation: 1 − k² = (1 − e)/2.
    result[osc] = 4 * ellipkm1(one_minus_e[osc] / 2) / natural
    # Rotation: k² = 2/(e + 1), 1 − k² = (e − 1)/(e + 1).
    k_rot = np.sqrt(2 / (e[rot] + 1))
    result[rot] = 2 * k_rot * ellipkm1(-one_minus_e[rot] / (e[rot] + 1)) / natural
    return scalar_or_array(result)


def period_series(theta0, *, length: float, g: float, terms: int = 10):
    """Partial sum of the period series, from rest at θ0 (§6).

    T = 2π √(l/g) [1 + Σ_{j=1}^{terms} ((2j−1)!!/(2j)!!)² k^{2j}], k = sin(θ0/2).
    It converges slowly as k → 1; it is the teaching counterpart of :func:`period`.

    Args:
        theta0: amplitude(s), rad, |θ0| < π.
        length: rod length > 0, m.
        g: gravitational acceleration > 0, m/s².
        terms: number of correction terms >= 0.
    """
    length, g, _ = _check_common(length, g, 0.0)
    theta0 = as_finite("theta0", theta0)
    if not np.all(np.abs(theta0) < np.pi):
        raise ValueError(f"theta0 must satisfy |theta0| < pi, got {theta0!r}")
    if int(terms) != terms or terms < 0:
        raise ValueError(f"terms must be a non-negative integer, got {terms!r}")
    k2 = np.sin(theta0 / 2) ** 2
    total = np.ones_like(k2)
    coefficient = 1.0
    power = np.ones_like(k2)
    for j in range(1, int(terms) + 1):
        coefficient *= ((2 * j - 1) / (2 * j)) ** 2
        power = power * k2
        total = total + coefficient * power
    return scalar_or_array(2 * np.pi * math.sqrt(length / g) * total)


@dataclass(frozen=True)
class PendulumMotion:
    """The exact motion from given initial conditions; build it with :func:`motion`."""

    length: float
    """Rod length l, m (pivot to the bob's centre of mass)."""
    g: float
    """Gravitational acceleration, m/s²."""
    theta0: float
    """Initial angle from the downward vertical, rad."""
    omega0: float
    """Initial angular velocity θ̇(0), rad/s."""
    inertia_ratio: float
    """ρ = I_cm/(m l²) of the bob; the θ dynamics is that of length l(1 + ρ)."""
    regime: PendulumRegime
    """Oscillation, rotation or separatrix, from the initial energy."""
    energy: float
    """e = E/(m g l), conserved."""
    modulus: float
    """Elliptic modulus k (k² = (1+e)/2 oscillating, 2/(e+1) rotating, 1 on the separatrix)."""
    period: float
    """Period of the oscillation or of one turn, s; inf on the separatrix."""
    natural_frequency: float
    """ω0 = √(g/l_eq), rad/s."""
    _phase0: float
    """Initial argument u0 of the Jacobi (or tanh) functions."""
    _m1: float
    """Complementary parameter 1 − k², formed without cancellation."""
    _direction: float
    """+1 or −1: the sense of a rotation or separatrix motion."""
    _turns: float
    """Multiple of 2π about which an oscillation takes place."""

    @property
    def centre(self) -> float:
        """Angle 2πn about which an oscillation swings (the offset of θ otherwise), rad."""
        return 2 * np.pi * self._turns

    def _argument(self, t):
        t = as_finite("t", t)
        if self.regime is PendulumRegime.ROTATION:
            return self.natural_frequency * t / self.modulus + self._phase0
        return self.natural_frequency * t + self._phase0

    def theta(self, t):
        """θ(t), rad, continuous (unwrapped) through rotations."""
        u = self._argument(t)
        offset = 2 * np.pi * self._turns
        if self.regime is PendulumRegime.OSCILLATION:
            # sin(θ/2) = k sn and cos(θ/2) = dn: atan2 stays exact next to the top.
            sn, _, dn, _ = _jacobi(u, self._m1)
            return scalar_or_array(offset + 2 * np.arctan2(self.modulus * sn, dn))
        if self.regime is PendulumRegime.ROTATION:
            amplitude = _jacobi(u, self._m1)[3]
            return scalar_or_array(offset + self._direction * 2 * amplitude)
        # Separatrix: θ/2 = gd(u) = atan(sinh u), exact where tanh u rounds to 1.
        return scalar_or_array(offset + self._direction * 2 * np.arctan(np.sinh(u)))

    def theta_dot(self, t):
        """θ̇(t), rad/s."""
        u = self._argument(t)
        w = self.natural_frequency
        if self.regime is PendulumRegime.OSCILLATION:
            cn = _jacobi(u, self._m1)[1]
            return scalar_or_array(2 * self.modulus * w * cn)
        if self.regime is PendulumRegime.ROTATION:
            dn = _jacobi(u, self._m1)[2]
            return scalar_or_array(self._direction * 2 * w * dn / self.modulus)
        return scalar_or_array(self._direction * 2 * w / np.cosh(u))

    def tension_over_weight(self, t):
        """T(t)/(m g) = l θ̇²/g + cos θ, the rod tension in units of the bob's weight."""
        return scalar_or_array(
            self.length * self.theta_dot(t) ** 2 / self.g + np.cos(self.theta(t))
        )


def motion(
    theta0: float,
    omega0: float = 0.0,
    *,
    length: float,
    g: float,
    inertia_ratio: float = 0.0,
) -> PendulumMotion:
    """The exact pendulum motion started at (θ0, θ̇0); the regime is chosen from them (§6).

    Args:
        theta0: initial angle from the downward vertical, rad (any real).
        omega0: initial angular velocity, rad/s.
        length: rod length > 0, m.
        g: gravitational acceleration > 0, m/s².
        inertia_ratio: ρ = I_cm/(m l²) >= 0 of the bob (compound pendulum).

    Raises:
        ValueError: for a non-finite or out-of-domain argument, or the unstable
            upright equilibrium (θ0 = π mod 2π, to rounding, with θ̇0 = 0), which
            never moves in exact arithmetic and has no defined period.
    """
    length, g, inertia_ratio = _check_common(length, g, inertia_ratio)
    theta0 = float(as_finite("theta0", theta0))
    omega0 = float(as_finite("omega0", omega0))
    if is_upright_at_rest(theta0, omega0):
        raise ValueError(
            f"theta0 = {theta0!r} with omega0 = 0 is the unstable upright equilibrium; "
            "it has no period (choose |theta0| < pi)"
        )
    l_eq = length * (1 + inertia_ratio)
    w = math.sqrt(g / l_eq)
    regime = classify(theta0, omega0, length, g, inertia_ratio)
    e = l_eq * omega0**2 / (2 * g) - math.cos(theta0)
    one_minus_e = float(_one_minus_e(theta0, omega0, l_eq, g))
    wrapped, turns = _wrap(theta0)
    direction = 1.0 if omega0 >= 0 else -1.0
    if regime is PendulumRegime.OSCILLATION:
        # 1 + e from sin²(θ0/2) directly: for tiny swings −cos θ0 rounds to −1 and k to 0.
        k = math.sqrt(math.sin(wrapped / 2) ** 2 + l_eq * omega0**2 / (4 * g))
        m1 = one_minus_e / 2
        if k == 0.0:  # at rest at the bottom: θ ≡ 2π·turns whatever the phase
            phase0 = 0.0
        else:
            # sn(u0) = sin(θ0/2)/k, cn(u0) = θ̇0/(2 k ω0): u0 = F(am u0 | m).
            amplitude0 = math.atan2(math.sin(wrapped / 2) / k, omega0 / (2 * k * w))
            phase0 = _incomplete_f(amplitude0, m1)
        turns_kept = float(turns)
    elif regime is PendulumRegime.ROTATION:
        k = math.sqrt(2 / (e + 1))
        m1 = -one_minus_e / (e + 1)
        # θ/2 = direction · am(u): u0 = F(direction · θ0/2), am is continuous in u.
        phase0 = _incomplete_f(direction * theta0 / 2, m1)
        turns_kept = 0.0
    else:
        k, m1 = 1.0, 0.0
        # u0 = atanh(sin x) = asinh(tan x): finite even where sin x rounds to 1.
        phase0 = math.asinh(direction * math.tan(wrapped / 2))
        turns_kept = float(turns)
    return PendulumMotion(
        length=length,
        g=g,
        theta0=theta0,
        omega0=omega0,
        inertia_ratio=inertia_ratio,
        regime=regime,
        energy=e,
        modulus=k,
        period=float(period(theta0, omega0, length=length, g=g, inertia_ratio=inertia_ratio)),
        natural_frequency=w,
        _phase0=phase0,
        _m1=m1,
        _direction=direction,
        _turns=turns_kept,
    )


# --- What a step method makes of the pendulum: backward error analysis ---------------
#
# A one-step method's numbers are, to all orders in h, the exact solution of a nearby
# "modified" equation (Hairer, Lubich & Wanner, Geometric Numerical Integration, IX): the
# errors a run shows follow from that equation, or from the method's local error carried
# along the exact motion, without running the method. The pieces below compute both: a
# truncated power series in h for the local error of any step written with + − × / and
# sin, cos; the modified vector fields of velocity Verlet and explicit Euler on θ̈ =
# −ω² sin θ; and the sensitivity ∂(θ, θ̇)(t)/∂(θ0, θ̇0) of the exact motion that carries a
# local error to a later time.


class StepSeries:
    """A truncated power series in the step h, c[0] + c[1] h + … + c[K] h^K, vectorised:
    ``coefficients`` has shape (K + 1, *batch). Arithmetic with floats, arrays and other
    series of the same order; :func:`series_sin` and :func:`series_cos` for the rest."""

    __array_priority__ = 1000  # numpy scalars and arrays defer to our operators

    def __init__(self, coefficients):
        self.coefficients = np.asarray(coefficients, dtype=float)

    @property
    def order(self) -> int:
        """K, the highest power kept."""
        return self.coefficients.shape[0] - 1

    @classmethod
    def constant(cls, value, order: int) -> StepSeries:
        """``value`` (an array) as a series with no h terms."""
        value = np.asarray(value, dtype=float)
        coefficients = np.zeros((order + 1, *value.shape))
        coefficients[0] = value
        return cls(coefficients)

    @classmethod
    def step(cls, order: int, shape: tuple[int, ...] = ()) -> StepSeries:
        """h itself."""
        coefficients = np.zeros((order + 1, *shape))
        coefficients[1] = 1.0
        return cls(coefficients)

    def _lift(self, other) -> StepSeries:
        if isinstance(other, StepSeries):
            return other
        shape = np.broadcast_shapes(np.shape(other), self.coefficients.shape[1:])
        return StepSeries.constant(np.broadcast_to(other, shape), self.order)

    def __add__(self, other):
        return StepSeries(self.coefficients + self._lift(other).coefficients)

    __radd__ = __add__

    def __sub__(self, other):
        return StepSeries(self.coefficients - self._lift(other).coefficients)

    def __rsub__(self, other):
        return StepSeries(self._lift(other).coefficients - self.coefficients)

    def __neg__(self):
        return StepSeries(-self.coefficients)

    def __mul__(self, other):
        if not isinstance(other, StepSeries):
            return StepSeries(self.coefficients * np.asarray(other, dtype=float))
        a, b = self.coefficients, other.coefficients
        product = np.zeros(np.broadcast_shapes(a.shape, b.shape))
        for k in range(self.order + 1):
            product[k] = sum(a[i] * b[k - i] for i in range(k + 1))
        return StepSeries(product)

    __rmul__ = __mul__

    def __truediv__(self, other):
        if not isinstance(other, StepSeries):
            return StepSeries(self.coefficients / np.asarray(other, dtype=float))
        a, b = self.coefficients, other.coefficients
        quotient = np.zeros(np.broadcast_shapes(a.shape, b.shape))
        for k in range(self.order + 1):
            quotient[k] = (a[k] - sum(b[j] * quotient[k - j] for j in range(1, k + 1))) / b[0]
        return StepSeries(quotient)

    def __rtruediv__(self, other):
        return self._lift(other) / self


def _series_sin_cos(u: StepSeries) -> tuple[StepSeries, StepSeries]:
    """sin u and cos u by the recurrences of s' = c u', c' = −s u'."""
    c = u.coefficients
    sin, cos = np.zeros_like(c), np.zeros_like(c)
    sin[0], cos[0] = np.sin(c[0]), np.cos(c[0])
    for k in range(1, u.order + 1):
        sin[k] = sum(j * c[j] * cos[k - j] for j in range(1, k + 1)) / k
        cos[k] = -sum(j * c[j] * sin[k - j] for j in range(1, k + 1)) / k
    return StepSeries(sin), StepSeries(cos)


def series_sin(u):
    """sin of a series, or numpy's sin of anything else."""
    return _series_sin_cos(u)[0] if isinstance(u, StepSeries) else np.sin(u)


def series_cos(u):
    """cos of a series, or numpy's cos of anything else."""
    return _series_sin_cos(u)[1] if isinstance(u, StepSeries) else np.cos(u)


def _integrated(u: StepSeries) -> StepSeries:
    """∫_0^h u: each coefficient moves up one power (the top one drops)."""
    coefficients = np.zeros_like(u.coefficients)
    for k in range(u.order):
        coefficients[k + 1] = u.coefficients[k] / (k + 1)
    return StepSeries(coefficients)


def flow_series(field, y0, order: int) -> list[StepSeries]:
    """The exact flow of y' = field(y) from ``y0`` (a list of arrays, one per component) as
    series in h to ``order``, by Picard iteration (each pass fixes one more power)."""
    y = [StepSeries.constant(value, order) for value in y0]
    for _ in range(order):
        rates = field(y)
        y = [StepSeries.constant(v, order) + _integrated(r) for v, r in zip(y0, rates, strict=True)]
    return y


def local_error_series(step, field, y0, order: int) -> np.ndarray:
    """The local error step(field, y0, h) − φ_h(y0) of a one-step method, in powers of h.

    Args:
        step: the method, ``step(field, y, h) -> list``, written with arithmetic only (it is
            run on series).
        field: the vector field, ``field(y) -> list``, with :func:`series_sin` and
            :func:`series_cos` for its functions.
        y0: the states, a list of arrays (one per component), shape (n,) each.
        order: the highest power of h kept.

    Returns:
        Coefficients, shape (order + 1, components, n): row k is the h^k term; the rows
        below the method's order + 1 vanish to rounding.
    """
    h = StepSeries.step(order, np.shape(y0[0]))
    numerical = step(field, [StepSeries.constant(v, order) for v in y0], h)
    exact = flow_series(field, y0, order)
    return np.stack([(a - b).coefficients for a, b in zip(numerical, exact, strict=True)], axis=1)


def rk4_step(field, y, h):
    """One classical Runge-Kutta step (the 1/6, 1/3, 1/3, 1/6 tableau) of y' = field(y)."""
    k1 = field(y)
    k2 = field([v + 0.5 * h * k for v, k in zip(y, k1, strict=True)])
    k3 = field([v + 0.5 * h * k for v, k in zip(y, k2, strict=True)])
    k4 = field([v + h * k for v, k in zip(y, k3, strict=True)])
    stages = zip(y, k1, k2, k3, k4, strict=True)
    return [v + h / 6 * (a + 2 * b + 2 * c + d) for v, a, b, c, d in stages]


def pendulum_field(omega_sq: float):
    """The pendulum's vector field (θ, θ̇) ↦ (θ̇, −ω² sin θ), for arrays or series."""

    def field(y):
        return [y[1], -omega_sq * series_sin(y[0])]

    return field


def verlet_modified_field(omega_sq: float, h: float):
    """The vector field of velocity Verlet's modified Hamiltonian on the pendulum, to h².

    Velocity Verlet (kick h/2, drift h, kick h/2) is the exact flow of
    H̃ = p²/2 + V + h² (V'' p²/12 − V'²/24) + O(h⁴), V = −ω² cos θ (per unit m l²; HLW
    IX.3, Strang splitting with exact sub-flows): θ̇ = p (1 + h²ω² cos θ/6),
    ṗ = −ω² sin θ + h² ω² sin θ (p² + ω² cos θ)/12, where p is the method's own velocity.
    Symplectic Euler (kick h, drift h) is velocity Verlet from a state kicked by h/2 and
    read kicked back by h/2 (its positions are Verlet's): the same field serves both.
    Returns ``f(t, y)`` for scipy's solve_ivp."""
    h2 = h * h

    def f(t, y):
        q, p = y
        sin, cos = math.sin(q), math.cos(q)
        return [
            p * (1 + h2 * omega_sq * cos / 6),
            -omega_sq * sin + h2 * omega_sq * sin * (p * p + omega_sq * cos) / 12,
        ]

    return f


def explicit_euler_modified_field(omega_sq: float, h: float):
    """The vector field of explicit Euler's modified equation on the pendulum, to h².

    y' = f − (h/2) f'f + h² (f'f'f/3 + f''(f, f)/12) + O(h³) (HLW IX.1), for
    f(θ, p) = (p, a(θ)), a = −ω² sin θ: θ̇ = p − (h/2) a + (h²/3) a' p,
    ṗ = a − (h/2) a' p + h² (a' a/3 + a'' p²/12). Returns ``f(t, y)`` for solve_ivp."""

    def f(t, y):
        q, p = y
        a, a1, a2 = -omega_sq * math.sin(q), -omega_sq * math.cos(q), omega_sq * math.sin(q)
        return [
            p - h / 2 * a + h * h / 3 * a1 * p,
            a - h / 2 * a1 * p + h * h * (a1 * a / 3 + a2 * p * p / 12),
        ]

    return f


def state_sensitivity(
    theta0: float,
    omega0: float,
    times,
    *,
    length: float,
    g: float,
    inertia_ratio: float = 0.0,
    step: float = 1e-6,
) -> np.ndarray:
    """∂(θ, θ̇)(t)/∂(θ0, θ̇0) of the exact motion, by central differences of :func:`motion`.

    The columns perturb θ0 by ``step`` rad and θ̇0 by ``step`` ω0: their truncation error is
    O(step²) and their rounding ε/step, both near 1e-10 of the entries. The matrix has unit
    determinant (the flow keeps area), so its inverse is its adjugate.

    Returns:
        Shape (len(times), 2, 2): [:, i, j] = ∂y_i/∂y0_j with y = (θ, θ̇).
    """
    times = as_finite("times", times)
    natural = math.sqrt(g / (length * (1 + inertia_ratio)))
    result = np.empty((times.size, 2, 2))
    for column, (d_theta, d_omega) in enumerate(((step, 0.0), (0.0, step * natural))):
        plus, minus = (
            motion(
                theta0 + sign * d_theta,
                omega0 + sign * d_omega,
                length=length,
                g=g,
                inertia_ratio=inertia_ratio,
            )
            for sign in (1.0, -1.0)
        )
        width = 2 * (d_theta or d_omega)
        result[:, 0, column] = (plus.theta(times) - minus.theta(times)) / width
        result[:, 1, column] = (plus.theta_dot(times) - minus.theta_dot(times)) / width
    return result


def propagated_error(sensitivity: np.ndarray, local_errors: np.ndarray) -> np.ndarray:
    """The global error at each sample of local errors committed at every step, to first
    order in them: e_N = Σ_{n<N} Φ(t_N) Φ(t_{n+1})⁻¹ ℓ_n (Lady Windermere's fan).

    Args:
        sensitivity: Φ(t_n) at the N + 1 sample times, shape (N + 1, 2, 2), unit
            determinant (:func:`state_sensitivity`).
        local_errors: ℓ_n of the steps from the exact states, shape (2, N).

    Returns:
        e_n, shape (N + 1, 2), e_0 = 0.
    """
    later = sensitivity[1:]
    a, b, c, d = later[:, 0, 0], later[:, 0, 1], later[:, 1, 0], later[:, 1, 1]
    pulled = np.stack(
        [d * local_errors[0] - b * local_errors[1], -c * local_errors[0] + a * local_errors[1]]
    )
    summed = np.concatenate([np.zeros((2, 1)), np.cumsum(pulled, axis=1)], axis=1)
    return np.einsum("nij,jn->ni", sensitivity, summed)
