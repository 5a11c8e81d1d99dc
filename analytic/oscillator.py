"""Damped and forced linear oscillations, exactly: docs/physics.md §7.

    ẍ + 2βẋ + ω²x = (F0/m) cos(Ωt + γ),   ω² = k/m,  β = α/(2m).

Free motion is one of three regimes, chosen here from (ω, β) (never by the caller):

- underdamped (β < ω): x = e^{−βt}(x0 cos ω_d t + (v0 + βx0) sin(ω_d t)/ω_d), ω_d = √(ω²−β²);
- overdamped (β > ω): the same with cosh/sinh and κ = √(β²−ω²), evaluated as the two
  decaying exponentials e^{−(β∓κ)t} so that nothing overflows;
- critical (β = ω): x = e^{−βt}(x0 + (v0 + βx0) t).

Every regime is written as the state-transition matrix [[P, Q], [−ω²Q, R]] with
x = P x0 + Q v0 and v = −ω² Q x0 + R v0, each entry formed without cancellation:
sin(ω_d t)/ω_d and (1 − e^{−2κt})/(2κ) (via ``expm1``) stay accurate as ω_d, κ → 0, and
the slow rate β − κ of a heavily overdamped oscillator is formed as ω²/(β + κ).

The forced response is the steady part x_p = B cos(Ωt + γ − δ) plus the free motion that
fits x0 − x_p(0), v0 − ẋ_p(0). Near resonance with little damping those two nearly cancel
at early times, so the sum is evaluated instead as the free motion from (x0, v0) plus the
zero-state response Re[(F0/m) e^{iγ} e[iΩ, p1, p2]], the second divided difference of
z ↦ e^{zt} at the drive exponent and the two poles: one formula for every regime, exact
for β = 0 at Ω ≠ ω and at Ω = ω, where it is the secular solution t sin(ωt + γ) F0/(2mω).

Energy E = ½mv² + ½kx² obeys dE/dt = −αẋ² + F(t)ẋ with α = 2mβ.
"""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple

import numpy as np
from scipy import integrate

from ._checks import (
    as_finite,
    as_nonnegative,
    as_positive,
    as_scalar,
    scalar_or_array,
)

# |ω² − β²| <= CRITICAL_TOLERANCE · ω² counts as critical damping. Both neighbouring
# closed forms are written without cancellation, so this only decides which one is used:
# replacing cos(ω_d t) by 1 and sin(ω_d t)/ω_d by t costs at most
# max_t (ω_d t)² e^{−βt}/2 <= CRITICAL_TOLERANCE · max_s s² e^{−s}/2 ≈ 0.27 · CRITICAL_TOLERANCE
# relative to the initial state (x0, v0/ω), i.e. below 3e-13 for the value chosen.
CRITICAL_TOLERANCE = 1e-12


class DampingRegime(StrEnum):
    """Which closed form the free motion of §7 takes."""

    UNDERDAMPED = "underdamped"
    CRITICAL = "critical"
    OVERDAMPED = "overdamped"


class OscillatorState(NamedTuple):
    """Position and velocity of the oscillator at the requested times."""

    x: np.ndarray | float
    """Displacement from equilibrium, same shape as ``t``."""
    v: np.ndarray | float
    """Velocity ẋ, same shape as ``t``."""


class ForcedMotion(NamedTuple):
    """Full solution of the forced equation from given initial conditions."""

    x: np.ndarray | float
    """Displacement x(t) = x_particular + free transient, same shape as ``t``."""
    v: np.ndarray | float
    """Velocity ẋ(t), same shape as ``t``."""
    x_particular: np.ndarray | float
    """The particular solution alone: B cos(Ωt + γ − δ), or t sin(ωt + γ) F0/(2mω) at the
    undamped resonance Ω = ω. With β > 0 the transient x − x_particular decays."""
    v_particular: np.ndarray | float
    """Time derivative of ``x_particular``."""


class SteadyResponse(NamedTuple):
    """Steady forced response x_p = B cos(Ωt + γ − δ)."""

    amplitude: np.ndarray | float
    """B(Ω) = (F0/m)/√((ω²−Ω²)² + 4β²Ω²), m, same shape as ``drive_frequency``."""
    phase_lag: np.ndarray | float
    """δ = atan2(2βΩ, ω²−Ω²) in [0, π], rad: how far the response lags the force."""


class Resonance(NamedTuple):
    """Maximum of the steady amplitude B(Ω) over Ω >= 0."""

    exists: bool
    """True when ω² > 2β²: B(Ω) has an interior maximum. False otherwise: B decreases
    monotonically from Ω = 0 and there is no resonance."""
    frequency: float
    """Ω_R = √(ω² − 2β²) when ``exists``; 0.0 (where B is largest) when not."""
    peak_amplitude: float
    """B_max = (F0/m)/(2β√(ω²−β²)) when ``exists`` (inf for β = 0); otherwise the
    static deflection B(0) = F0/(mω²). The two agree at ω² = 2β²."""


class EnergyBalance(NamedTuple):
    """Energy bookkeeping: energy − energy(0) = work − dissipated, exactly."""

    energy: np.ndarray | float
    """E(t) = ½mẋ² + ½kx², J, from the closed-form state."""
    dissipated: np.ndarray | float
    """∫_0^t α ẋ² dt with α = 2mβ, J (>= 0)."""
    work: np.ndarray | float
    """∫_0^t F(t) ẋ dt, J, the work done by the driving force (0 when unforced)."""


def _check_oscillator(omega, beta) -> tuple[float, float]:
    omega = as_scalar("omega", as_positive("omega", omega))
    beta = as_scalar("beta", as_nonnegative("beta", beta))
    return omega, beta


def _check_drive(mass, force_amplitude, drive_frequency, drive_phase):
    mass = as_scalar("mass", as_positive("mass", mass))
    force_amplitude = as_scalar("force_amplitude", as_finite("force_amplitude", force_amplitude))
    drive_frequency = as_scalar(
        "drive_frequency", as_nonnegative("drive_frequency", drive_frequency)
    )
    drive_phase = as_scalar("drive_phase", as_finite("drive_phase", drive_phase))
    return mass, force_amplitude, drive_frequency, drive_phase


def _regime(omega: float, beta: float) -> DampingRegime:
    gap = (omega - beta) * (omega + beta)  # ω² − β² without cancellation
    if abs(gap) <= CRITICAL_TOLERANCE * omega**2:
        return DampingRegime.CRITICAL
    return DampingRegime.UNDERDAMPED if gap > 0 else DampingRegime.OVERDAMPED


def damping_regime(omega: float, beta: float) -> DampingRegime:
    """Regime of the free oscillator ẍ + 2βẋ + ω²x = 0 (docs/physics.md §7).

    Args:
        omega: natural angular frequency ω = √(k/m) > 0, rad/s, scalar.
        beta: damping rate β = α/(2m) >= 0, 1/s, scalar.

    Returns:
        CRITICAL when |ω² − β²| <= ``CRITICAL_TOLERANCE``·ω² (see the module constant for
        why that band is harmless), otherwise UNDERDAMPED (β < ω) or OVERDAMPED (β > ω).
    """
    omega, beta = _check_oscillator(omega, beta)
    return _regime(omega, beta)


def _transition(t: np.ndarray, omega: float, beta: float):
    """Entries P, Q, R of the free state-transition matrix at times t >= 0."""
    regime = _regime(omega, beta)
    if regime is DampingRegime.CRITICAL:
        decay = np.exp(-beta * t)
        return decay * (1 + beta * t), t * decay, decay * (1 - beta * t)
    if regime is DampingRegime.UNDERDAMPED:
        omega_d = np.sqrt((omega - beta) * (omega + beta))
        decay = np.exp(-beta * t)
        cos, sin_over = np.cos(omega_d * t), np.sin(omega_d * t) / omega_d
        return decay * (cos + beta * sin_over), decay * sin_over, decay * (cos - beta * sin_over)
    kappa = np.sqrt((beta - omega) * (beta + omega))
    slow, fast = omega**2 / (beta + kappa), beta + kappa  # β − κ formed without cancellation
    slow_decay, fast_decay = np.exp(-slow * t), np.exp(-fast * t)
    q = slow_decay * (-np.expm1(-2 * kappa * t)) / (2 * kappa)
    if kappa < beta / 2:
        # Near critical: cosh form; R = c − βq loses at most a factor (β+κ)²/ω² < 3.
        cosh = 0.5 * (slow_decay + fast_decay)
        return cosh + beta * q, q, cosh - beta * q
    # Strongly overdamped: the exponential form keeps R accurate where c − βq would cancel.
    p = (fast * slow_decay - slow * fast_decay) / (2 * kappa)
    r = (fast * fast_decay - slow * slow_decay) / (2 * kappa)
    return p, q, r


def _free(t, omega, beta, x0, v0):
    p, q, r = _transition(t, omega, beta)
    return p * x0 + q * v0, -(omega**2) * q * x0 + r * v0


def free_response(t, omega: float, beta: float, x0: float, v0: float) -> OscillatorState:
    """Free damped motion from (x0, v0) at t = 0 (docs/physics.md §7, the three regimes).

    x(t) = P(t) x0 + Q(t) v0 and v(t) = −ω² Q(t) x0 + R(t) v0 with, for
    underdamped motion, P = e^{−βt}(cos ω_d t + β sin(ω_d t)/ω_d), Q = e^{−βt} sin(ω_d t)/ω_d,
    R = e^{−βt}(cos ω_d t − β sin(ω_d t)/ω_d); cosh/sinh with κ = √(β²−ω²) when
    overdamped; e^{−βt}(1 ± βt) and t e^{−βt} at critical damping. The regime comes from
    :func:`damping_regime`.

    Args:
        t: times >= 0, s, any shape.
        omega: natural angular frequency ω > 0, rad/s.
        beta: damping rate β >= 0, 1/s (β = 0: undamped harmonic motion).
        x0: initial displacement, m.
        v0: initial velocity, m/s.

    Returns:
        :class:`OscillatorState` with x and v of the shape of ``t``.
    """
    omega, beta = _check_oscillator(omega, beta)
    x0 = as_scalar("x0", as_finite("x0", x0))
    v0 = as_scalar("v0", as_finite("v0", v0))
    t = as_nonnegative("t", t)
    x, v = _free(t, omega, beta, x0, v0)
    return OscillatorState(scalar_or_array(x), scalar_or_array(v))


def _steady(omega, beta, force_per_mass, drive_frequency):
    """Amplitude and phase lag of the steady response (β = 0, Ω = ω gives inf)."""
    detuning = (omega - drive_frequency) * (omega + drive_frequency)  # ω² − Ω²
    with np.errstate(divide="ignore"):
        amplitude = abs(force_per_mass) / np.hypot(detuning, 2 * beta * drive_frequency)
    return amplitude, np.arctan2(2 * beta * drive_frequency, detuning)


def steady_response(
    omega: float, beta: float, drive_frequency, *, force_amplitude: float, mass: float
) -> SteadyResponse:
    """Steady forced response x_p = B cos(Ωt + γ − δ) (docs/physics.md §7).

    B(Ω) = (F0/m)/√((ω²−Ω²)² + 4β²Ω²), δ = atan2(2βΩ, ω²−Ω²). For β = 0 the phase lag is 0
    below resonance and π above it.

    Args:
        omega: natural angular frequency ω > 0, rad/s.
        beta: damping rate β >= 0, 1/s.
        drive_frequency: Ω >= 0, rad/s, any shape; Ω = ω is refused when β = 0 (no
            steady state: use :func:`forced_response`, which gives the secular solution).
        force_amplitude: F0, N (its sign is absorbed in γ; B uses |F0|).
        mass: m > 0, kg.

    Returns:
        :class:`SteadyResponse` of the shape of ``drive_frequency``.
    """
    omega, beta = _check_oscillator(omega, beta)
    mass = as_scalar("mass", as_positive("mass", mass))
    force_amplitude = as_scalar("force_amplitude", as_finite("force_amplitude", force_amplitude))
    drive_frequency = as_nonnegative("drive_frequency", drive_frequency)
    if beta == 0 and np.any(drive_frequency == omega):
        raise ValueError(
            f"drive_frequency equals omega = {omega} with beta = 0: no steady state, "
            f"got {drive_frequency!r}"
        )
    amplitude, lag = _steady(omega, beta, force_amplitude / mass, drive_frequency)
    return SteadyResponse(scalar_or_array(amplitude), scalar_or_array(lag))


def resonance(omega: float, beta: float, *, force_amplitude: float, mass: float) -> Resonance:
    """Peak of the steady amplitude over drive frequencies Ω >= 0 (docs/physics.md §7).

    Resonance exists iff ω² > 2β²: Ω_R = √(ω² − 2β²), B_max = (F0/m)/(2β√(ω²−β²)).
    Otherwise dB/dΩ < 0 for every Ω > 0, the largest amplitude is the static deflection
    B(0) = F0/(mω²) and ``exists`` is False. β = 0 gives Ω_R = ω and B_max = inf.

    Args:
        omega: natural angular frequency ω > 0, rad/s.
        beta: damping rate β >= 0, 1/s.
        force_amplitude: F0, N (B uses |F0|).
        mass: m > 0, kg.
    """
    omega, beta = _check_oscillator(omega, beta)
    mass = as_scalar("mass", as_positive("mass", mass))
    force_amplitude = as_scalar("force_amplitude", as_finite("force_amplitude", force_amplitude))
    force_per_mass = abs(force_amplitude) / mass
    # ω² − 2β² = (ω − √2β)(ω + √2β) keeps the sign decision and Ω_R accurate near the edge.
    margin = (omega - np.sqrt(2) * beta) * (omega + np.sqrt(2) * beta)
    if margin <= 0:
        return Resonance(False, 0.0, force_per_mass / omega**2)
    if beta == 0:
        return Resonance(True, omega, float("inf"))
    peak = force_per_mass / (2 * beta * np.sqrt((omega - beta) * (omega + beta)))
    return Resonance(True, float(np.sqrt(margin)), float(peak))


def _particular(t, omega, beta, force_per_mass, drive_frequency, drive_phase):
    """Particular solution and its derivative (secular at β = 0, Ω = ω)."""
    if beta == 0 and drive_frequency == omega:
        phase = omega * t + drive_phase
        scale = force_per_mass / (2 * omega)
        return scale * t * np.sin(phase), scale * (np.sin(phase) + omega * t * np.cos(phase))
    # Signed amplitude: B cos(φ − δ) with the lag applied, F0 of either sign.
    amplitude, lag = _steady(omega, beta, force_per_mass, drive_frequency)
    amplitude = np.copysign(amplitude, force_per_mass)
    phase = drive_frequency * t + drive_phase - lag
    return amplitude * np.cos(phase), -amplitude * drive_frequency * np.sin(phase)


def _poles(omega: float, beta: float) -> tuple[complex, complex]:
    """Roots p1, p2 of z² + 2βz + ω² = 0, each formed without cancellation."""
    regime = _regime(omega, beta)
    if regime is DampingRegime.CRITICAL:
        return complex(-beta), complex(-beta)
    if regime is DampingRegime.UNDERDAMPED:
        omega_d = np.sqrt((omega - beta) * (omega + beta))
        return complex(-beta, omega_d), complex(-beta, -omega_d)
    kappa = np.sqrt((beta - omega) * (beta + omega))
    return complex(-(omega**2) / (beta + kappa)), complex(-(beta + kappa))


def _exp_divided_difference(a: complex, b: complex, t: np.ndarray) -> np.ndarray:
    """(e^{at} − e^{bt})/(a − b), = t e^{at} at a = b, without overflow or cancellation.

    The exponential with the larger real part is factored out, so expm1 only ever sees
    arguments with non-positive real part: t e^{at} (e^{(b−a)t} − 1)/((b − a)t).
    """
    if b.real > a.real:
        a, b = b, a
    z = (b - a) * t
    with np.errstate(invalid="ignore", divide="ignore"):
        phi1 = np.where(z == 0, 1.0, np.expm1(z) / np.where(z == 0, 1.0, z))
    return t * np.exp(a * t) * phi1


def _forced_from_rest(t, omega, beta, force_per_mass, drive_frequency, drive_phase):
    """Response to (F0/m) cos(Ωt + γ) from x = ẋ = 0, and its derivative.

    For a forcing e^{st} the zero-state response of (D − p1)(D − p2)x is the divided
    difference e[s, p1, p2] of z ↦ e^{zt}; its derivative is the divided difference of
    z e^{zt}, = a·e[a, b, c] + e[b, c] by Leibniz's rule. Dividing the farthest pair (a, c)
    last leaves no small denominator, whatever the regime, even at Ω = ω with β = 0 (the
    secular solution) or with β ≪ ω near resonance, where x_p and the transient would cancel.
    """
    nodes = [complex(0.0, drive_frequency), *_poles(omega, beta)]
    pairs = [(0, 1, 2), (0, 2, 1), (1, 2, 0)]  # (a, c, b): a and c the pair divided last
    a, c, b = (nodes[i] for i in max(pairs, key=lambda ij: abs(nodes[ij[0]] - nodes[ij[1]])))
    first_ab = _exp_divided_difference(a, b, t)
    first_bc = _exp_divided_difference(b, c, t)
    second = (first_ab - first_bc) / (a - c)
    scale = force_per_mass * np.exp(1j * drive_phase)
    return (scale * second).real, (scale * (a * second + first_bc)).real


def _forced(t, omega, beta, x0, v0, force_per_mass, drive_frequency, drive_phase):
    xp, vp = _particular(t, omega, beta, force_per_mass, drive_frequency, drive_phase)
    xh, vh = _free(t, omega, beta, x0, v0)
    xf, vf = _forced_from_rest(t, omega, beta, force_per_mass, drive_frequency, drive_phase)
    return xh + xf, vh + vf, xp, vp


def forced_response(
    t,
    omega: float,
    beta: float,
    x0: float,
    v0: float,
    *,
    drive_frequency: float,
    force_amplitude: float,
    mass: float,
    drive_phase: float = 0.0,
) -> ForcedMotion:
    """Full solution of ẍ + 2βẋ + ω²x = (F0/m) cos(Ωt + γ) from (x0, v0) (docs/physics.md §7).

    x = x_p + x_h: x_p = B cos(Ωt + γ − δ) (:func:`steady_response`), x_h the free motion
    (:func:`free_response`, any of the three regimes) started at x0 − x_p(0), v0 − ẋ_p(0).
    At β = 0, Ω = ω the particular solution is the secular x_p = t sin(ωt + γ) F0/(2mω).

    Evaluated as x = x_free(x0, v0) + Re[(F0/m) e^{iγ} e[iΩ, p1, p2](t)], with p1,2 the
    roots of z² + 2βz + ω² and e[·] divided differences of z ↦ e^{zt} (ẋ likewise, from
    z e^{zt}). That is algebraically the sum above but has no cancellation for β ≪ ω near
    resonance (where x_p and x_h are both ~F0/(2mβω) and their sum starts at 0), and passes
    continuously through Ω = ω at β = 0; the error stays at rounding level times the
    actual size of x, every regime.

    Args:
        t: times >= 0, s, any shape.
        omega: natural angular frequency ω > 0, rad/s.
        beta: damping rate β >= 0, 1/s.
        x0: initial displacement, m.
        v0: initial velocity, m/s.
        drive_frequency: Ω >= 0, rad/s (Ω = 0 is a constant force F0 cos γ).
        force_amplitude: F0, N.
        mass: m > 0, kg.
        drive_phase: γ, rad.

    Returns:
        :class:`ForcedMotion` with arrays of the shape of ``t``.
    """
    omega, beta = _check_oscillator(omega, beta)
    x0 = as_scalar("x0", as_finite("x0", x0))
    v0 = as_scalar("v0", as_finite("v0", v0))
    mass, force_amplitude, drive_frequency, drive_phase = _check_drive(
        mass, force_amplitude, drive_frequency, drive_phase
    )
    t = as_nonnegative("t", t)
    result = _forced(t, omega, beta, x0, v0, force_amplitude / mass, drive_frequency, drive_phase)
    return ForcedMotion(*(scalar_or_array(part) for part in result))


def energy(x, v, *, mass: float, omega: float):
    """Mechanical energy E = ½mv² + ½kx² with k = mω², J (docs/physics.md §7).

    Args:
        x: displacement, m, any shape.
        v: velocity, m/s, broadcastable with ``x``.
        mass: m > 0, kg.
        omega: natural angular frequency ω > 0, rad/s.
    """
    mass = as_scalar("mass", as_positive("mass", mass))
    omega = as_scalar("omega", as_positive("omega", omega))
    x = as_finite("x", x)
    v = as_finite("v", v)
    return scalar_or_array(0.5 * mass * (v**2 + omega**2 * x**2))


def _cumulative_quad(integrand, t: np.ndarray, max_step: float) -> np.ndarray:
    """∫_0^t integrand for every t, by quad on pieces no longer than ``max_step``."""
    flat = t.ravel()
    order = np.argsort(flat)
    ends = np.unique(np.concatenate([[0.0], flat]))
    # Extra breakpoints so that no quad piece spans more than a quarter period.
    n_pieces = np.maximum(1, np.ceil(np.diff(ends) / max_step).astype(int))
    totals = np.zeros_like(ends)
    running = 0.0
    for i, pieces in enumerate(n_pieces):
        nodes = np.linspace(ends[i], ends[i + 1], pieces + 1)
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            running += integrate.quad(integrand, a, b, epsabs=1e-15, epsrel=1e-12, limit=200)[0]
        totals[i + 1] = running
    result = np.empty_like(flat)
    result[order] = totals[np.searchsorted(ends, flat[order])]
    return result.reshape(t.shape)


def energy_balance(
    t,
    omega: float,
    beta: float,
    x0: float,
    v0: float,
    *,
    mass: float,
    drive_frequency: float = 0.0,
    force_amplitude: float = 0.0,
    drive_phase: float = 0.0,
) -> EnergyBalance:
    """Energy, energy dissipated and work of the force up to t (docs/physics.md §7).

    E(t) = ½mẋ² + ½kx²; dE/dt = −αẋ² + F ẋ with α = 2mβ, F = F0 cos(Ωt + γ). Unforced,
    the dissipated energy is the closed form E(0) − E(t). Forced, both ∫_0^t αẋ² dt and
    ∫_0^t F ẋ dt are adaptive quadratures (rtol 1e-12, atol 1e-15, on pieces of a quarter
    period) of the closed-form ẋ, so E(t) − E(0) = work − dissipated is an independent identity.

    Args:
        t: times >= 0, s, any shape.
        omega, beta, x0, v0: as in :func:`forced_response`.
        mass: m > 0, kg.
        drive_frequency, force_amplitude, drive_phase: the drive; F0 = 0 (default) is free.

    Returns:
        :class:`EnergyBalance` of the shape of ``t``.
    """
    omega, beta = _check_oscillator(omega, beta)
    x0 = as_scalar("x0", as_finite("x0", x0))
    v0 = as_scalar("v0", as_finite("v0", v0))
    mass, force_amplitude, drive_frequency, drive_phase = _check_drive(
        mass, force_amplitude, drive_frequency, drive_phase
    )
    t = as_nonnegative("t", t)
    force_per_mass = force_amplitude / mass
    args = (omega, beta, x0, v0, force_per_mass, drive_frequency, drive_phase)
    x, v, _, _ = _forced(t, *args)
    energy_t = 0.5 * mass * (v**2 + omega**2 * x**2)
    energy_0 = 0.5 * mass * (v0**2 + omega**2 * x0**2)
    if force_amplitude == 0:
        return EnergyBalance(
            scalar_or_array(energy_t),
            scalar_or_array(energy_0 - energy_t),
            scalar_or_array(0.0 * t),
        )

    def velocity(s):
        return _forced(np.asarray(s), *args)[1]

    max_step = 0.5 * np.pi / max(omega, drive_frequency)
    alpha = 2 * mass * beta
    dissipated = _cumulative_quad(lambda s: alpha * velocity(s) ** 2, t, max_step)
    work = _cumulative_quad(
        lambda s: force_amplitude * np.cos(drive_frequency * s + drive_phase) * velocity(s),
        t,
        max_step,
    )
    return EnergyBalance(
        scalar_or_array(energy_t), scalar_or_array(dissipated), scalar_or_array(work)
    )


# --- a linear integrator's own motion: its one-step map --------------------------------
#
# Every method below is linear in the state and the drive on this ODE, so one step is
#     s_{k+1} = M s_k + Re(g F0 e^{iΩ t_k}),   t_k = k h,
# with s = (x, ẋ) (velocity Verlet as written in engines/textbook.py also carries its
# cached acceleration). Its sampled motion is then known in closed form: the eigenvalues
# λ of M give the discrete frequency arg λ / h and decay rate −ln|λ| / h, and the steady
# response is S = F0 (e^{iΩh} I − M)⁻¹ g, x_k = Re(S_x e^{iΩ t_k}). M is kept as its
# increment N = M − I, formed entry by entry without cancellation, so that ln|λ| (about
# βh, 2e-3 at h = 2 ms) keeps its digits: λ = 1 + μ with μ an eigenvalue of N.

STEP_METHODS = (
    "explicit_euler",
    "symplectic_euler",
    "velocity_verlet",
    "rk4",
    "rk4_held_drive",
    "implicit_damper_euler",
    "exact_damper_move_first",
)
"""The one-step maps :func:`step_map` knows, each a method as its update is written:

- ``explicit_euler``: x += h ẋ_k, ẋ += h a(x_k, ẋ_k, t_k);
- ``symplectic_euler``: ẋ += h a(x_k, ẋ_k, t_k), then x += h ẋ_{k+1} (the damper at the
  step's start velocity: an explicit damper in a semi-implicit step);
- ``velocity_verlet``: x += h ẋ + ½h² a_k; a_{k+1} = a(x_{k+1}, ẋ_k + h a_k, t_{k+1}) with the
  velocity predicted by Euler; ẋ += ½h (a_k + a_{k+1}); a_{k+1} is kept for the next step;
- ``rk4``: classical Runge-Kutta, the drive evaluated at each stage's own time;
- ``rk4_held_drive``: classical Runge-Kutta with the drive held at F0 cos Ωt_k over the step;
- ``implicit_damper_euler``: semi-implicit Euler with the damper implicit in the new
  velocity, ẋ_{k+1} = ẋ_k + h (F_k/m − ω² x_k − 2β ẋ_k)/(1 + 2βh), then x += h ẋ_{k+1};
- ``exact_damper_move_first``: x += h ẋ_k first; then the spring at the new position and
  the held drive kick the velocity, and the damper alone decays it exactly over the step,
  ẋ_{k+1} = e^{−2βh} (ẋ_k + h (F_k/m − ω² x_{k+1})).
"""


class StepMap(NamedTuple):
    """One step s_{k+1} = (I + N) s_k + Re(g F0 e^{iΩ t_k}) of a method on §7's ODE."""

    increment: np.ndarray
    """N = M − I, shape (n, n), n = 2 (x, ẋ) or 3 (velocity Verlet: x, ẋ, cached a)."""
    kick: np.ndarray
    """g, shape (n,), complex: one step's response from s = 0 at t_k = 0 to the drive
    e^{iΩt} per unit F0 (per newton), m and m/s."""
    step: float
    """h, s."""

    @property
    def transition(self) -> np.ndarray:
        """M = I + N."""
        return np.eye(len(self.kick)) + self.increment


def step_map(
    method: str, step: float, omega: float, beta: float, *, mass: float, drive_frequency=0.0
) -> StepMap:
    """The one-step map of ``method`` (one of :data:`STEP_METHODS`) at step h on
    ẍ + 2βẋ + ω²x = (F0/m) cos Ωt.

    Args:
        method: which update (see :data:`STEP_METHODS`).
        step: h > 0, s.
        omega: ω > 0, rad/s.
        beta: β >= 0, 1/s.
        mass: m > 0, kg.
        drive_frequency: Ω >= 0, rad/s (the kick depends on it where a method evaluates
            the drive inside the step).
    """
    omega, beta = _check_oscillator(omega, beta)
    h = as_scalar("step", as_positive("step", step))
    mass = as_scalar("mass", as_positive("mass", mass))
    drive = as_scalar("drive_frequency", as_nonnegative("drive_frequency", drive_frequency))
    w2 = omega * omega
    force = np.array([0.0, 1.0 / mass])
    if method == "explicit_euler":
        n = h * np.array([[0.0, 1.0], [-w2, -2 * beta]])
        return StepMap(n, (h * force).astype(complex), h)
    if method == "symplectic_euler":
        n = np.array([[-h * h * w2, h * (1 - 2 * beta * h)], [-h * w2, -2 * beta * h]])
        return StepMap(n, np.array([h * h, h], dtype=complex) / mass, h)
    if method == "implicit_damper_euler":
        d = 1 / (1 + 2 * beta * h)
        n = np.array([[-h * h * w2 * d, h * d], [-h * w2 * d, -2 * beta * h * d]])
        return StepMap(n, np.array([h * h * d, h * d], dtype=complex) / mass, h)
    if method == "exact_damper_move_first":
        decay_less_one = np.expm1(-2 * beta * h)  # e^{−2βh} − 1
        e = 1 + decay_less_one
        n = np.array([[0.0, h], [-h * w2 * e, decay_less_one - e * h * h * w2]])
        return StepMap(n, np.array([0.0, e * h], dtype=complex) / mass, h)
    if method in ("rk4", "rk4_held_drive"):
        ha = h * np.array([[0.0, 1.0], [-w2, -2 * beta]])
        ha2 = ha @ ha
        n = ha + ha2 / 2 + ha2 @ ha / 6 + ha2 @ ha2 / 24
        # The stages from s = 0 with the drive e^{iΩt}: k1 at t_k, k2 and k3 at t_k + h/2,
        # k4 at t_k + h (all at t_k when the drive is held).
        held = method == "rk4_held_drive"
        half, whole = (1.0, 1.0) if held else (np.exp(0.5j * drive * h), np.exp(1j * drive * h))
        k1 = force.astype(complex)
        k2 = ha @ k1 / 2 + force * half
        k3 = ha @ k2 / 2 + force * half
        k4 = ha @ k3 + force * whole
        return StepMap(n, h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), h)
    if method == "velocity_verlet":
        # x' = x + h v + ½h² a;  a' = −ω² x' − 2β (v + h a) + F_{k+1}/m;  v' = v + ½h (a + a').
        ax = -w2 * np.array([1.0, h, 0.5 * h * h]) - 2 * beta * np.array([0.0, 1.0, h])
        x_row = np.array([0.0, h, 0.5 * h * h])  # x' − x
        v_row = 0.5 * h * (np.array([0.0, 0.0, 1.0]) + ax)  # v' − v
        a_row = ax - np.array([0.0, 0.0, 1.0])  # a' − a
        kick = np.exp(1j * drive * h) / mass * np.array([0.0, 0.5 * h, 1.0])
        return StepMap(np.array([x_row, v_row, a_row]), kick, h)
    raise ValueError(f"method must be one of {STEP_METHODS}, got {method!r}")


def map_initial_state(
    method: str, x0: float, v0: float, omega: float, beta: float, *, mass: float, force_amplitude
) -> np.ndarray:
    """The map's state at t = 0 from (x0, v0): (x0, v0), and for velocity Verlet its first
    acceleration a(x0, v0, 0) = F0/m − ω² x0 − 2β v0 as well."""
    if method == "velocity_verlet":
        return np.array([x0, v0, force_amplitude / mass - omega * omega * x0 - 2 * beta * v0])
    return np.array([x0, v0], dtype=float)


class DiscreteFree(NamedTuple):
    """The free motion of a one-step map: its oscillating eigenvalue pair λ, λ̄."""

    frequency: float
    """arg λ / h, rad/s: the sampled motion's angular frequency."""
    decay_rate: float
    """−ln|λ| / h, 1/s: |x| at the samples falls as e^{−rate t}."""


def discrete_free(step_map: StepMap) -> DiscreteFree:
    """Frequency and decay rate of the map's oscillating eigenvalue pair (the one of largest
    modulus with Im λ > 0), from λ = 1 + μ, μ an eigenvalue of the increment N: ln|λ| =
    ½ log1p(2 Re μ + |μ|²) keeps its relative digits however small βh is.

    Raises:
        ValueError: no complex eigenvalue (the map's free motion does not oscillate).
    """
    mu = np.linalg.eigvals(step_map.increment)
    oscillating = [m for m in mu if m.imag > 0]
    if not oscillating:
        raise ValueError(f"the map has no oscillating eigenvalue pair: 1 + {mu!r}")
    m = max(oscillating, key=lambda m: abs(1 + m))
    h = step_map.step
    log_modulus = 0.5 * np.log1p(2 * m.real + abs(m) ** 2)
    return DiscreteFree(float(np.arctan2(m.imag, 1 + m.real) / h), float(-log_modulus / h))


class DiscreteSteady(NamedTuple):
    """The steady response of a one-step map to F0 cos Ωt_k: x_k = B cos(Ω t_k − δ)."""

    amplitude: float
    """B = |S_x|, m."""
    phase_lag: float
    """δ = −arg S_x, rad, in (−π/2, 3π/2] (continuous through the exact lag's [0, π])."""
    state: np.ndarray
    """S, complex, shape (n,): the whole steady state s_k = Re(S e^{iΩ t_k})."""


def discrete_steady(step_map: StepMap, *, force_amplitude: float, drive_frequency: float):
    """The map's steady response S = F0 (e^{iΩh} I − M)⁻¹ g, solved as
    ((e^{iΩh} − 1) I − N) S = F0 g so that nothing cancels; a :class:`DiscreteSteady`."""
    h = step_map.step
    size = len(step_map.kick)
    shift = np.expm1(1j * drive_frequency * h) * np.eye(size) - step_map.increment
    state = np.linalg.solve(shift, force_amplitude * step_map.kick)
    lag = (-np.angle(state[0]) + 0.5 * np.pi) % (2 * np.pi) - 0.5 * np.pi
    return DiscreteSteady(float(abs(state[0])), float(lag), state)


def discrete_motion(
    step_map: StepMap, samples: int, initial, *, force_amplitude=0.0, drive_frequency=0.0
) -> np.ndarray:
    """The map's states s_0 … s_{samples−1} from ``initial`` (:func:`map_initial_state`),
    shape (samples, n): s_k = Re(S e^{iΩ t_k}) + M^k (s_0 − Re S), the powers M^k from its
    eigen-decomposition (one rounding per entry, none accumulated); by plain iteration
    where the eigenvectors are ill-conditioned (a nearly defective map)."""
    initial = np.asarray(initial, dtype=float)
    k = np.arange(samples)
    if force_amplitude:
        steady = discrete_steady(
            step_map, force_amplitude=force_amplitude, drive_frequency=drive_frequency
        ).state
        forced = (np.exp(1j * drive_frequency * step_map.step * k)[:, None] * steady).real
    else:
        steady, forced = np.zeros_like(initial, dtype=complex), np.zeros((samples, len(initial)))
    start = initial - steady.real
    mu, vectors = np.linalg.eig(step_map.increment)
    if np.linalg.cond(vectors) < 1e6:
        coefficients = np.linalg.solve(vectors, start.astype(complex))
        powers = np.exp(k[:, None] * np.log(1 + mu.astype(complex))[None, :])
        return forced + ((powers * coefficients) @ vectors.T).real
    transition, states = step_map.transition, np.empty((samples, len(initial)))
    state = start
    for index in range(samples):
        states[index] = state
        state = transition @ state
    return forced + states
