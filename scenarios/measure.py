"""Measurements on sampled trajectories, written once and tested once.

Every scenario extracts its observables with these: crossing times and periods,
the largest deviation with where it happened and the median, wrapped angle
errors, apexes and impacts of a bouncing body, decay rates from successive
extrema, least-squares fits of a rate or of a steady sinusoid, and when a body
comes to rest. Inputs are plain arrays (times, values), so each function is
tested on exact samples in ``tests/scenarios/test_measure.py``; the headline estimators
state their resolution here (``*_RESOLUTION``, :func:`crossing_resolution`,
:func:`period_resolution`), shown on exact samples and on runs of known discrete error in
``tests/scenarios/test_measure_resolution.py``.

The functions return numbers or small NamedTuples; turning them into a
:class:`~mechval.scenarios.base.Comparison` with the reference is the job of
:func:`relative`, :func:`deviation`, :func:`angle` and :func:`flag`, one per
:class:`~mechval.scenarios.base.Kind`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .base import Comparison, Kind

EPSILON = float(np.finfo(float).eps)

# --- comparisons, one per kind ---------------------------------------------------------


def relative(measured: float, reference: float, note: str = "") -> Comparison:
    """A value with an exact reference: absolute and relative error."""
    return Comparison.of(measured, reference, kind=Kind.RELATIVE, note=note)


def deviation(times: np.ndarray, deviations: np.ndarray, note: str = "") -> Comparison:
    """The largest of ``deviations`` (already errors, ≥ 0) with where it happened and the
    median: a solver's start-up transient (Bullet's point-to-point rows take ~15 steps to
    converge) dominates the max alone, and the median shows the steady error. The largest
    sample is taken as it is; against the supremum between samples see
    :data:`SAMPLED_MAX_RESOLUTION`."""
    deviations = np.asarray(deviations, dtype=float)
    worst = int(np.argmax(deviations))
    largest = float(deviations[worst])
    where = f"largest at t = {times[worst]:.4g} s; median {float(np.median(deviations)):.3g}"
    return Comparison.of(
        largest, 0.0, kind=Kind.DEVIATION, note="; ".join(filter(None, [note, where]))
    )


def angle(measured: float, reference: float, note: str = "") -> Comparison:
    """An angle: the error is |measured − reference| wrapped to [0, π]."""
    return Comparison.of(measured, reference, kind=Kind.ANGLE, note=note)


def flag(measured: float, reference: float, note: str = "") -> Comparison:
    """A yes/no or a category as a number (sticks 1/0, stop/leave/loops as 0/1/2): the
    error is 0 where they agree and 1 where they do not."""
    return Comparison.of(measured, reference, kind=Kind.FLAG, note=note)


def unwrapped(previous: float, angle: float) -> float:
    """``angle`` shifted by a multiple of 2π to lie within π of ``previous``: an angle read
    from atan2 each step, kept continuous through its turns."""
    return previous + (angle - previous + math.pi) % (2 * math.pi) - math.pi


UNWRAP_RESOLUTION = 4 * EPSILON
""":func:`unwrapped_series` counts every turn of readings less than π apart and leaves each
value within this share of the largest |unwrapped angle| of the true angle (the reading's
own rounding and that of adding 2πN, one each): measured one ulp of it (1.5e-16) on 60
turns of the exact rotating pendulum read through atan2 at 10 to 1000 samples a turn,
either sense (tests/scenarios/test_measure_resolution.py)."""


def unwrapped_series(previous: float, angles) -> np.ndarray:
    """``angles`` (an array of atan2 readings) kept continuous through their turns: each
    shifted by a multiple of 2π to lie within π of the one before, the first within π of
    ``previous``, as :func:`unwrapped` applied sample by sample would.

    Vectorised: the k-th result is angle_k + 2π N_k with the whole number of turns N_k
    counted from the jumps between consecutive readings, so each value carries one
    rounding rather than the recurrence's accumulated ones (they agree to a few ulps of
    the unwrapped angle, tests/scenarios/test_measure.py)."""
    angles = np.asarray(angles, dtype=float)
    if angles.size == 0:
        return angles
    tau = 2 * math.pi
    first_turns = round((unwrapped(previous, float(angles[0])) - angles[0]) / tau)
    jumps = np.rint(np.diff(angles) / tau)  # each wrap of atan2 between two readings
    turns = first_turns - np.concatenate(([0.0], np.cumsum(jumps)))
    return angles + tau * turns


def wrapped_angle_error(measured, reference):
    """|measured − reference| wrapped to [0, π] (element-wise)."""
    return np.abs((np.asarray(measured) - reference + np.pi) % (2 * np.pi) - np.pi)


# --- crossings and periods -------------------------------------------------------------

CROSSING_RESOLUTION = 1e-9
"""How far a crossing (or turn) time from :func:`crossing_times` / :func:`turn_times` may
be off, in periods, at 100 samples a period on consistent samples (the rate the exact
derivative of the values, or a method's to its order: RK4's): a sinusoid, a swing up to
2 rad, a rotation. It scales as (100/samples a period)⁵ (a symmetric swing's crossings sit
at an inflection, where the cubic Hermite's h⁴ term vanishes) down to rounding: measured on
exact samples 4.6e-11 (sinusoid), 1.2e-10 (1 rad), 5.5e-10 (2 rad), 3.9e-11 (rotation) at
100 samples a period; 5e-8 to 9e-7 at 20, 2e-13 to 2e-12 at 300, 4e-16 to 6e-15 at 1000. A
swing to 3 rad,
whose turn near the top is sharper, is off by up to 10 times this (1.0e-8 at 100; the
bound takes 30);
:func:`crossing_resolution` gives the bound, tests/scenarios/test_measure_resolution.py
shows it."""

STAGGERED_RATE_SHARE = 0.5
"""A rate that is a one-sided difference of the values (symplectic Euler's v_{n+1} =
(x_{n+1} − x_n)/h, explicit Euler's v_n = (x_{n+1} − x_n)/h) is the derivative half a
step away: the Hermite cubic's slopes are off by h|ẍ|/2 + (ωh)²/8 of |ẋ| at a crossing
of a damped (ẍ = −2βẋ there) or undamped oscillator, and each crossing moves by up to
~0.1 of that times h. Over N periods the period is off by up to this share of
(h/T)((ωh)²/4 + βh)/N (:func:`period_resolution` with ``staggered``): measured at most
0.7 of it for symplectic and explicit Euler at ωh 0.01 to 0.2, β/ω 0 and 0.1, 4 to 76
periods, against the period of their exact discrete motion (tests), and at least 1/20 of
their own period error there (symplectic Euler's (ωh)²/24 at ωh = 0.2 over 4 periods;
1/400 of it over 76)."""


OFF_INFLECTION_CROSSING_RESOLUTION = 1e-8
"""A crossing that is no inflection keeps the Hermite cubic's h⁴ term, h⁴|y⁗|/(384|ẏ|) at
most: it adds this times q = |y⁗|/(ω³|ẏ|) at the crossing (ω = 2π/T), in periods, at 100
samples a period, scaling as (100/samples a period)⁴ (the term's own coefficient is
(2π/100)⁴/(384 · 2π) = 6.4e-9). q = 4ζ for a damped oscillation (ẍ = −2βẋ there), c/√(1 −
c²) for a sinusoid's crossings of c times its amplitude (a level off the middle of a swing,
the spherical pendulum's mid-range θ). Measured 2.6e-9 at ζ = 0.1, 3.0e-11 at 300 samples a
period, 2.6e-13 at 1000 (exact samples of the damped motion); the sinusoid at levels 0.5
and 0.9 in tests/scenarios/test_measure_resolution.py."""


def crossing_resolution(
    samples_per_period: float, *, swing_to_top: bool = False, quartic: float = 0.0
) -> float:
    """The bound, in periods, on a crossing time's error on consistent samples at
    ``samples_per_period`` (:data:`CROSSING_RESOLUTION` scaled as its fifth power, plus
    rounding); ``swing_to_top`` for a swing beyond 2 rad (up to 3): 30 times it; a crossing
    that is no inflection adds :data:`OFF_INFLECTION_CROSSING_RESOLUTION` times
    ``quartic`` q, scaled as its fourth power."""
    scale = 30.0 if swing_to_top else 1.0
    coarse = 100.0 / samples_per_period
    off_inflection = OFF_INFLECTION_CROSSING_RESOLUTION * quartic * coarse**4
    return scale * CROSSING_RESOLUTION * coarse**5 + off_inflection + 2e-15


def period_resolution(
    samples_per_period: float,
    periods: int,
    *,
    swing_to_top: bool = False,
    quartic: float = 0.0,
    staggered: tuple[float, float] | None = None,
) -> float:
    """The bound on :func:`mean_period`'s relative error over ``periods`` whole periods
    (the crossings' count less one): the first and last crossings' errors over the span,
    2 · :func:`crossing_resolution` / N, and rounding of the span (4e-16). ``staggered`` =
    (ωh, βh) for a rate that is a one-sided difference of the values
    (:data:`STAGGERED_RATE_SHARE`)."""
    crossing = crossing_resolution(samples_per_period, swing_to_top=swing_to_top, quartic=quartic)
    bound = 2 * crossing / periods
    if staggered is not None:
        omega_h, beta_h = staggered
        step_share = 1.0 / samples_per_period  # h/T
        bound += STAGGERED_RATE_SHARE * step_share * (omega_h**2 / 4 + beta_h) / periods
    return bound + 4e-16


def hermite_root(t0, t1, y0, y1, dy0, dy1) -> float:
    """Root in [t0, t1] of the cubic Hermite interpolant of y (values and slopes)."""
    h = t1 - t0
    # y(s) on s in [0, 1]: coefficients of the Hermite cubic.
    a = 2 * y0 - 2 * y1 + h * (dy0 + dy1)
    b = -3 * y0 + 3 * y1 - h * (2 * dy0 + dy1)
    c = h * dy0
    d = y0
    roots = np.roots([a, b, c, d]) if abs(a) > 1e-300 else np.roots([b, c, d])
    real = [r.real for r in roots if abs(r.imag) < 1e-9 and -1e-9 <= r.real <= 1 + 1e-9]
    if not real:  # the cubic missed: fall back to the chord
        return t0 + h * y0 / (y0 - y1)
    s = min(real, key=lambda r: abs(r - y0 / (y0 - y1)))
    return t0 + h * s


def crossing_times(times, y, dy, *, upward: bool = True) -> np.ndarray:
    """Times where y crosses 0 (upward or downward), by cubic Hermite interpolation.

    Using the slope dy as well as y keeps the interpolation error at O(dt⁴), below
    the error of every integrator measured here: :func:`crossing_resolution` states it
    (O(dt⁵) at an inflection), and :data:`STAGGERED_RATE_SHARE` what a rate that is a
    one-sided difference of y adds.
    """
    y, dy = np.asarray(y), np.asarray(dy)
    if upward:
        hits = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    else:
        hits = np.flatnonzero((y[:-1] > 0) & (y[1:] <= 0))
    return np.array(
        [hermite_root(times[k], times[k + 1], y[k], y[k + 1], dy[k], dy[k + 1]) for k in hits]
    )


def turn_times(times, angle_values, rate, centre: float = 0.0) -> np.ndarray:
    """Times a rotating angle passes centre + 2πn, once per turn, in the sense it turns
    in net (a rotation that reverses is counted by its net direction); the same Hermite
    roots as :func:`crossing_times`, to :func:`crossing_resolution`."""
    angle_values, rate = np.asarray(angle_values), np.asarray(rate)
    direction = 1.0 if angle_values[-1] >= angle_values[0] else -1.0
    turns = np.floor(direction * (angle_values - centre) / (2 * np.pi))
    hits = np.flatnonzero(np.diff(turns) == 1)
    return np.array(
        [
            hermite_root(
                times[k],
                times[k + 1],
                direction * (angle_values[k] - centre) - 2 * np.pi * turns[k + 1],
                direction * (angle_values[k + 1] - centre) - 2 * np.pi * turns[k + 1],
                direction * rate[k],
                direction * rate[k + 1],
            )
            for k in hits
        ]
    )


def mean_period(crossings: np.ndarray) -> float | None:
    """Mean spacing of successive crossings over all whole periods, or None with fewer
    than two: off by the first and last crossings' errors over the span
    (:func:`period_resolution`)."""
    if len(crossings) < 2:
        return None
    return float((crossings[-1] - crossings[0]) / (len(crossings) - 1))


def oscillation_period(times, y, dy, centre: float = 0.0) -> float | None:
    """Period of an oscillation of y about ``centre`` from its upward crossings."""
    return mean_period(crossing_times(times, np.asarray(y) - centre, dy))


# --- energy ----------------------------------------------------------------------------


SAMPLED_MAX_RESOLUTION = 4 * EPSILON
""":func:`largest_drift` and :func:`deviation` are the largest of the samples: exact at the
samples to this share of (1 + the drift) (the subtraction's and the division's rounding),
shown on the exact discrete drifts of explicit Euler, (1 + (ωh)²)ⁿ − 1, and of RK4,
1 − |R(iωh)|²ⁿ (tests/scenarios/test_measure_resolution.py). Against the supremum between
samples they are low by at most A (1 − cos(νh/2)) for a part oscillating at ν with
amplitude A (the peak is at most half a step's phase from a sample): symplectic Euler's
energy, oscillating at twice the step angle, within that of its orbit's closed-form
extreme, never above it."""


def largest_drift(energy: np.ndarray, reference: float, scale: float) -> float:
    """max |E(t) − reference| / scale, at the samples (:data:`SAMPLED_MAX_RESOLUTION`)."""
    return float(np.max(np.abs(np.asarray(energy) - reference)) / scale)


# --- extrema, apexes, impacts ----------------------------------------------------------


class Extremum(NamedTuple):
    """A local maximum or minimum refined between samples."""

    time: float
    """When, s (vertex of the parabola through the three samples around it)."""
    value: float
    """Its value, from the same parabola."""


def _parabola_vertex(t, y) -> Extremum:
    """Vertex of the parabola through three equally spaced samples."""
    denominator = y[0] - 2 * y[1] + y[2]
    if denominator == 0:
        return Extremum(float(t[1]), float(y[1]))
    s = 0.5 * (y[0] - y[2]) / denominator  # offset from the middle sample, in steps
    h = t[1] - t[0]
    return Extremum(float(t[1] + s * h), float(y[1] - 0.25 * (y[0] - y[2]) * s))


APEX_STAGGER_HEIGHT = 5 / 8
""":func:`apexes` on an explicit or semi-implicit Euler flight is off the samples'
parabola's vertex by up to this times g h² in height (3/8 for semi-implicit Euler), and
by h/2 in time."""


def extrema(times, y, *, maxima: bool = True) -> list[Extremum]:
    """Local maxima (or minima) of y, each refined by the parabola through the three
    samples around it."""
    y = np.asarray(y, dtype=float)
    z = y if maxima else -y
    hits = np.flatnonzero((z[1:-1] > z[:-2]) & (z[1:-1] >= z[2:])) + 1
    return [_parabola_vertex(times[k - 1 : k + 2], y[k - 1 : k + 2]) for k in hits]


def apexes(times, height, vertical_velocity) -> list[Extremum]:
    """Tops of flight: where the vertical velocity turns from up to down, refined on the
    step's constant-acceleration parabola (exact for ballistic flight between samples).

    Resolution: rounding (1e-13 relative, tests) where the sampled velocity is the flight's
    derivative (the exact flight, RK4, velocity Verlet). A semi-implicit Euler flight (v
    first, then z += h v: MuJoCo's Euler, Bullet, pymunk) has its samples exactly on the
    parabola z0 + (v0 − gh/2) t − ½gt², whose slope at t_k is v_k − gh/2: against that
    parabola's vertex this apex is exactly h/2 late and high by v_k h/2 − gh²/8, between
    −gh²/8 and 3gh²/8 (v_k in [0, gh) the last rising sample's); explicit Euler's is h/2
    early and low by v_k h/2 + gh²/8, up to 5gh²/8 (:data:`APEX_STAGGER_HEIGHT`; tests/scenarios/
    test_measure_resolution.py). :func:`extrema` of the heights alone (the parabola through
    three samples) has no such bias: it is exact for any flight sampled on a parabola."""
    z = np.asarray(height, dtype=float)
    v = np.asarray(vertical_velocity, dtype=float)
    found = []
    for k in np.flatnonzero((v[:-1] > 0) & (v[1:] <= 0)):
        h = times[k + 1] - times[k]
        acceleration = (v[k + 1] - v[k]) / h
        s = -v[k] / acceleration  # time after t_k where v = 0
        found.append(
            Extremum(float(times[k] + s), float(z[k] + v[k] * s + 0.5 * acceleration * s * s))
        )
    return found


def impact_times(times, normal_velocity) -> np.ndarray:
    """Times the normal velocity jumps from approach (< 0) to separation (≥ 0): one per
    bounce of a body on a surface, taken as the last sample of approach plus half a step
    (a soft contact spreads the reversal over several steps; its mid-point is where
    the rigid impact would be). Resolution: half a step, by construction (no scenario
    reads a headline number from it; :func:`landing_times` is the bounce's)."""
    v = np.asarray(normal_velocity, dtype=float)
    hits = np.flatnonzero((v[:-1] < 0) & (v[1:] >= 0))
    return np.array([0.5 * (times[k] + times[k + 1]) for k in hits])


# --- fits ------------------------------------------------------------------------------


class LineFit(NamedTuple):
    """Least-squares line y ≈ intercept + slope · t."""

    slope: float
    """dy/dt."""
    intercept: float
    """y at t = 0."""
    residual: float
    """Largest |y − fit| over the points."""


def fit_line(times, y) -> LineFit:
    """Least-squares straight line through (times, y): a constant acceleration from a
    velocity, say. Needs two points or more."""
    times, y = np.asarray(times, dtype=float), np.asarray(y, dtype=float)
    if len(times) < 2:
        raise ValueError(f"a line fit needs at least 2 points, got {len(times)}")
    slope, intercept = np.polyfit(times, y, 1)
    residual = float(np.max(np.abs(y - (intercept + slope * times))))
    return LineFit(float(slope), float(intercept), residual)


def decay_rate(extremum_times, extremum_values) -> float | None:
    """β of an envelope |y| ∝ e^{−βt}, least squares on log|y| at successive extrema;
    None with fewer than two usable extrema."""
    t = np.asarray(extremum_times, dtype=float)
    magnitude = np.abs(np.asarray(extremum_values, dtype=float))
    usable = magnitude > 0
    if usable.sum() < 2:
        return None
    slope, _ = np.polyfit(t[usable], np.log(magnitude[usable]), 1)
    return float(-slope)


class Sinusoid(NamedTuple):
    """y ≈ offset + amplitude · cos(Ω t − lag), fitted by least squares."""

    amplitude: float
    """≥ 0."""
    lag: float
    """Phase lag behind cos(Ω t), rad, in (−π, π]."""
    offset: float
    """Mean value."""
    residual: float
    """RMS of y − fit, in the units of y: the fit's own error."""


def fit_sinusoid(times, y, frequency: float) -> Sinusoid:
    """Least-squares fit of a sinusoid of known angular frequency Ω (the drive's) to y.

    Fit over whole drive periods (the caller chooses the window) so that the sine and
    cosine columns are orthogonal and the amplitude's error is that of the data.
    """
    times, y = np.asarray(times, dtype=float), np.asarray(y, dtype=float)
    columns = np.column_stack(
        [np.cos(frequency * times), np.sin(frequency * times), np.ones_like(times)]
    )
    (c, s, offset), *_ = np.linalg.lstsq(columns, y, rcond=None)
    residual = float(np.sqrt(np.mean((columns @ np.array([c, s, offset]) - y) ** 2)))
    # c cos Ωt + s sin Ωt = B cos(Ωt − δ), B = hypot(c, s), δ = atan2(s, c).
    return Sinusoid(float(math.hypot(c, s)), float(math.atan2(s, c)), float(offset), residual)


# --- rest ------------------------------------------------------------------------------


def rest_time(times, speed, threshold: float) -> float | None:
    """First time from which the speed stays at or below ``threshold`` to the run's end,
    interpolated linearly to where it fell through the threshold; None if it never rests.
    """
    speed = np.asarray(speed, dtype=float)
    above = np.flatnonzero(speed > threshold)
    if above.size == 0:
        return float(times[0])
    last = int(above[-1])
    if last == len(speed) - 1:
        return None
    s0, s1 = speed[last], speed[last + 1]
    fraction = (s0 - threshold) / (s0 - s1) if s0 != s1 else 1.0
    return float(times[last] + fraction * (times[last + 1] - times[last]))


# --- sliding and sticking (friction) ---------------------------------------------------


def mean_rate(times, values, since: float) -> float:
    """Mean rate of change of ``values`` from the first sample at or after ``since`` to the
    last, (y_end − y_start)/(t_end − t_start): a creep speed from a position. Needs two
    samples in the window."""
    times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
    start = int(np.searchsorted(times, since))
    if start >= len(times) - 1:
        raise ValueError(f"mean_rate needs two samples at or after t = {since!r}")
    return float((values[-1] - values[start]) / (times[-1] - times[start]))


class LineOffsets(NamedTuple):
    """Points in a plane measured from a straight line through ``origin``."""

    along: np.ndarray
    """Signed distance along the line's direction, m."""
    across: np.ndarray
    """Distance from the line, ≥ 0, m."""


def line_offsets(x, y, origin: tuple[float, float], heading: float) -> LineOffsets:
    """Where points (x, y) lie relative to the line through ``origin`` at angle ``heading``
    (rad, from the x axis): how far along it, and how far off it."""
    dx = np.asarray(x, dtype=float) - origin[0]
    dy = np.asarray(y, dtype=float) - origin[1]
    cos, sin = math.cos(heading), math.sin(heading)
    return LineOffsets(dx * cos + dy * sin, np.abs(dy * cos - dx * sin))


def stop_time(times, speed, threshold: float, samples: int = 5) -> float | None:
    """When a body decelerating to rest stops: where the line fitted to its speed on the
    last ``samples`` samples above ``threshold`` (two at least) reaches zero; with fewer,
    the time from which the speed stays at or below ``threshold`` (:func:`rest_time`).
    None if the body never rests.

    ``threshold`` must sit above any jitter of the body at rest (a first-order integrator
    chatters at up to one step's speed change there). The fit carries the speed on to
    zero, exact for a constant deceleration, where :func:`rest_time` alone would be early
    by threshold/deceleration; the first sample at rest is left out of it, since an
    integrator that overshoots zero speed reflects that sample off the line.
    """
    times, speed = np.asarray(times, dtype=float), np.asarray(speed, dtype=float)
    rest = rest_time(times, speed, threshold)
    above = np.flatnonzero(speed > threshold)
    if rest is None or above.size == 0:
        return rest
    last = first = int(above[-1])
    while first > 0 and last - first + 1 < samples and speed[first - 1] > threshold:
        first -= 1
    if last == first:
        return rest
    line = fit_line(times[first : last + 1], speed[first : last + 1])
    if not line.slope < 0:
        return rest
    return -line.intercept / line.slope


class WindowForce(NamedTuple):
    """A contact force's mean over a window, net of the body's momentum change."""

    mean: float
    """(Σ F_k Δt_k − m (v_end − v_start)) / T: the mean force less what changed the body's
    momentum along the force, N; for a body held against a steady load, that load."""
    raw_mean: float
    """Σ F_k Δt_k / T, the plain time average of the force over the window, N."""
    momentum_term: float
    """m (v_end − v_start) / T, N: what the plain average carries of the body's momentum
    at the window's ends (a hopping body's), raw_mean − mean."""
    start: int
    """Index of the window's first sample."""


def net_window_force(times, force, velocity, mass: float, since: float) -> WindowForce:
    """The mean of a contact force over [since, end] with the body's momentum change taken
    out: by the momentum balance m Δv = Σ (F_k − load) Δt_k, this is the steady load the
    contact carries, whatever the body's velocity along the force at the window's ends.

    Row k of ``force`` must hold the force of the step from ``times[k]`` to
    ``times[k + 1]`` (the engines' rows do), ``velocity`` the body's velocity along the
    force at the sample times; the last row's force is not used. The plain average of a
    body that hops reads m Δv_z / T on top of the load, which a window of whole hops
    would remove only where the hops are regular; this removes it exactly.

    Resolution: exact for a force and velocity that satisfy the discrete balance, to the
    rounding of the sum, about ε √n |F| over n steps (1e-14 relative at n = 10⁴). Needs
    two samples in the window.
    """
    times, force = np.asarray(times, dtype=float), np.asarray(force, dtype=float)
    velocity = np.asarray(velocity, dtype=float)
    start = int(np.searchsorted(times, since))
    if start >= len(times) - 1:
        raise ValueError(f"net_window_force needs two samples at or after t = {since!r}")
    steps = np.diff(times[start:])
    span = float(times[-1] - times[start])
    impulse = float(np.sum(force[start:-1] * steps))
    momentum = mass * float(velocity[-1] - velocity[start])
    return WindowForce((impulse - momentum) / span, impulse / span, momentum / span, start)


class LinearStop(NamedTuple):
    """Where a body decelerating at a constant rate would stop: a line fitted to its speed
    over the decelerating phase, carried on to zero."""

    stop: float
    """When the fitted line reaches zero speed, s."""
    deceleration: float
    """−slope of the fitted line, m/s²."""
    residual: float
    """Largest |speed − line| over the fitted samples, m/s: the phase's departure from a
    constant deceleration (a hop's steps, say)."""
    end: int
    """Index of the last fitted sample."""


def linear_stop(times, speed, fraction: float = 0.5) -> LinearStop | None:
    """The stop of a body decelerating at a constant rate, from no speed threshold near
    rest: the line fitted (least squares) to the speed from the first sample to the last
    before it first falls below ``fraction`` of its initial value, extrapolated to zero.

    The window lies in the decelerating phase, far above any tail near rest (a regularised
    friction's exponential approach to zero, an integrator's chatter about v = 0), so the
    stop does not depend on where the tail is cut: for a constant deceleration the line
    is exact whatever ``fraction``, and its zero is exact to rounding. None if the speed
    never falls below ``fraction`` of its start or the window holds fewer than two samples.

    Resolution: exact samples of v0 − a t give v0/a to a few ε (relative); a phase that
    departs from a line (a body that hops) moves the zero by about residual / a.
    """
    times, speed = np.asarray(times, dtype=float), np.asarray(speed, dtype=float)
    below = np.flatnonzero(speed < fraction * speed[0])
    if below.size == 0 or below[0] < 2:
        return None
    end = int(below[0]) - 1
    line = fit_line(times[: end + 1], speed[: end + 1])
    if not line.slope < 0:
        return None
    return LinearStop(-line.intercept / line.slope, -line.slope, line.residual, end)


def tail_time(times, speed, stop: LinearStop, level: float) -> float | None:
    """How long the speed lags its decelerating phase's line on the way to rest: the time
    from which it stays at or below ``level`` (:func:`rest_time`) less the same for the
    line of ``stop`` sampled at the same times (clipped at zero, as a body that stops dead
    at the line's zero). Sampling both alike cancels the interpolation between the last
    sample above ``level`` and the first at rest, so a dead stop reads zero wherever it
    falls between samples. An exponential approach to rest v = a τ e^{−(t − t_c)/τ} that
    leaves the line at t_c, where the line's speed is a τ, reads τ ln(a τ / level) − τ +
    level / a, up to one step's sampling (the rest time is interpolated only between
    samples). None if the speed is above ``level`` within the run's last step (it has not
    come to rest: it chatters or creeps above it).

    Resolution: zero to rounding (a few ε t) for a speed that is the line clipped at zero;
    about dt · level / (a τ) for a tail, the interpolation's error on the exponential.
    """
    times, speed = np.asarray(times, dtype=float), np.asarray(speed, dtype=float)
    rested = rest_time(times, speed, level)
    if rested is None or rested > times[-2]:
        return None
    line = np.maximum(stop.deceleration * (stop.stop - times), 0.0)
    line_rested = rest_time(times, line, level)
    if line_rested is None:
        return None
    return rested - line_rested


# --- events located from the samples before them, and means by bins (loop) ---------------


def first_fall(values, level: float = 0.0) -> int | None:
    """Index k of the first sample with values[k] > level >= values[k + 1] (where the values
    first fall through ``level``), or None if they never do."""
    values = np.asarray(values, dtype=float)
    hits = np.flatnonzero((values[:-1] > level) & (values[1:] <= level))
    return int(hits[0]) if hits.size else None


def extrapolated_fall_time(times, values, k: int, level: float = 0.0) -> float:
    """When ``values`` reaches ``level`` in (t_k, t_{k+1}], the step where it falls
    (:func:`first_fall`), on the parabola through samples k−2, k−1, k (fewer at the start).

    Only samples up to k are used: after an event (a stop that reverses friction, a body
    that leaves its track) the samples belong to other motion. Where the parabola has no
    root in the step (noisy samples), the chord from sample k to k + 1 is used.
    """
    times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
    t0, t1 = times[k], times[k + 1]
    chord = t0 + (t1 - t0) * (values[k] - level) / (values[k] - values[k + 1])
    first = max(0, k - 2)
    if k - first < 1:
        return float(chord)
    # Polynomial in s = t − t_k, so that the root is not lost to cancellation.
    coefficients = np.polyfit(times[first : k + 1] - t0, values[first : k + 1] - level, k - first)
    roots = np.roots(coefficients)
    inside = [r.real for r in roots if abs(r.imag) < 1e-12 and 0 < r.real <= t1 - t0]
    return float(t0 + min(inside)) if inside else float(chord)


def advanced_value(times, values, rates, k: int, t: float) -> float:
    """values at t in [t_k, t_{k+1}] from samples up to k only: values_k + rates_k τ + ½ a τ²,
    τ = t − t_k, a the backward difference of ``rates`` at k (0 at k = 0)."""
    times = np.asarray(times, dtype=float)
    values, rates = np.asarray(values, dtype=float), np.asarray(rates, dtype=float)
    tau = t - times[k]
    slope = (rates[k] - rates[k - 1]) / (times[k] - times[k - 1]) if k > 0 else 0.0
    return float(values[k] + rates[k] * tau + 0.5 * slope * tau * tau)


def binned_means(positions, values, width: float, offset: float = 0.0):
    """Mean of ``values`` in each bin floor((position − offset)/width) that holds samples:
    (bin indices, means), in increasing bin order (the pieces of a faceted track, say)."""
    positions, values = np.asarray(positions, dtype=float), np.asarray(values, dtype=float)
    bins = np.floor((positions - offset) / width).astype(np.int64)
    keys, inverse = np.unique(bins, return_inverse=True)
    sums = np.bincount(inverse, weights=values, minlength=len(keys))
    counts = np.bincount(inverse, minlength=len(keys))
    return keys, sums / counts


# --- bounces ---------------------------------------------------------------------------


FREE_FLIGHT_TOLERANCE = 1e-3
"""A step is free flight where its velocity change is −g dt to this fraction of g dt: far
above the rounding of any engine's integration (float32 included), far below any contact
impulse that stops a fall."""


def landing_times(times, height, vertical_velocity, g: float) -> np.ndarray:
    """Times a falling body reaches a surface at height 0, one per landing.

    A flight is a run of free-flight steps: the body at or above the surface, and its
    vertical velocity changing by −g dt (to :data:`FREE_FLIGHT_TOLERANCE`). A landing is
    the first step of a descending flight that is not free, whatever stopped it (a rigid
    impulse, a soft contact, a speculative contact before touching). Its time is where
    the flight's parabola z + v s − ½ g s², through its last sample at or above the
    surface, meets the surface: exact for ballistic flight sampled at any step, and the
    start of the contact for a soft contact (whose reversal comes later) and for an engine
    that finds the contact a step late. The body flies again once a step is free with the
    body rising or above the surface; a body that rests never does.

    Resolution: rounding where the sampled velocity is the flight's derivative. A
    semi-implicit Euler flight's samples lie on a parabola whose slope is v − gh/2
    (:func:`apexes`): against that parabola's root the landing is late by at most
    g h²/(2|v|), v the landing speed (1.1e-6 s at 1 ms from 1 m; measured 0.02 to 0.4 of
    it, by where in its step the landing falls), far below the half step
    by which that parabola itself leads the exact flight (tests/scenarios/
    test_measure_resolution.py).
    """
    t = np.asarray(times, dtype=float)
    z = np.asarray(height, dtype=float)
    v = np.asarray(vertical_velocity, dtype=float)
    step = np.diff(t)
    free = (z[:-1] >= 0) & (np.abs(np.diff(v) + g * step) <= FREE_FLIGHT_TOLERANCE * g * step)
    landings = []
    flying, last_above = False, 0  # last_above: the flight's last sample at or above 0
    for k in range(len(free)):
        if not flying and free[k] and (k == 0 or v[k] > 0):  # released, or rising again
            flying, last_above = True, k
        elif flying and not free[k]:
            flying = False
            if v[k] < 0:
                j = last_above
                root = math.sqrt(v[j] * v[j] + 2 * g * z[j])
                # The later root of ½ g s² − v s − z = 0; for v < 0 in the form without
                # cancellation, which a sample just above the surface would suffer.
                s = 2 * z[j] / (root - v[j]) if v[j] < 0 else (v[j] + root) / g
                landings.append(t[j] + s)
            continue
        if flying and z[k + 1] >= 0:
            last_above = k + 1
    return np.array(landings)


# --- values between samples (spherical) --------------------------------------------------


def hermite_values(times, y, dy, at) -> np.ndarray:
    """y at the times ``at`` (within [times[0], times[-1]]) by the cubic Hermite interpolant
    of the samples' values and slopes: error O(dt⁴), as :func:`crossing_times` (the azimuth
    at the times θ crosses a level, say)."""
    times, y, dy = (np.asarray(a, dtype=float) for a in (times, y, dy))
    at = np.asarray(at, dtype=float)
    k = np.clip(np.searchsorted(times, at, side="right") - 1, 0, len(times) - 2)
    h = times[k + 1] - times[k]
    s = (at - times[k]) / h
    s2, s3 = s * s, s * s * s
    return (
        (2 * s3 - 3 * s2 + 1) * y[k]
        + (s3 - 2 * s2 + s) * h * dy[k]
        + (3 * s2 - 2 * s3) * y[k + 1]
        + (s3 - s2) * h * dy[k + 1]
    )


# --- a string wrapping a circle (winding) ------------------------------------------------


class Tangent(NamedTuple):
    """Where a taut string from a point leaves a circle centred at the origin."""

    length: np.ndarray
    """Length of the straight part, √(x² + y² − R²), m (0 for a point on or inside)."""
    angle: np.ndarray
    """Polar angle of the tangent point, rad, unwrapped along the samples: the point's own
    polar angle less atan(length/R), for a string wound counter-clockwise."""


def circle_tangent(x, y, radius: float) -> Tangent:
    """The tangent from each point (x, y) to the circle of ``radius`` about the origin, on the
    side of a string wound counter-clockwise (the winding particle's free length and the
    wound angle φ)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    length = np.sqrt(np.maximum(x * x + y * y - radius * radius, 0.0))
    return Tangent(length, np.unwrap(np.arctan2(y, x)) - np.arctan2(length, radius))


# --- steady windows and energy balances (oscillator) -----------------------------------


def whole_periods(times, since: float, period: float) -> tuple[int, int]:
    """The window of the largest whole number of ``period`` that ends at the last sample
    and starts at or after ``since``: (index of its first sample, number of periods), the
    first sample the one nearest to where the periods start; (len(times) − 1, 0) if not one
    period fits. Equally spaced samples."""
    times = np.asarray(times, dtype=float)
    if not period > 0:
        raise ValueError(f"period must be > 0, got {period!r}")
    count = max(0, math.floor((times[-1] - since) / period))
    if count == 0 or len(times) < 2:
        return len(times) - 1, 0
    step = (times[-1] - times[0]) / (len(times) - 1)
    start = round((times[-1] - count * period - times[0]) / step)
    if times[start] < since:  # rounding to the nearest sample must not reach before since
        start += 1
    return int(start), int(count)


class EnergyBalance(NamedTuple):
    """Cumulative energy bookkeeping along a run, each entry from t_0 to every sample."""

    supplied: np.ndarray
    """∫ P_in dt: the work done on the system (a drive's F ẋ), J."""
    dissipated: np.ndarray
    """∫ P_out dt: the energy taken out (a damper's c ẋ²), J."""
    change: np.ndarray
    """E(t) − E(t_0), J."""
    residual: np.ndarray
    """supplied − dissipated − change: 0 for an exact motion, J."""


def energy_balance(times, power_in, power_out, energy) -> EnergyBalance:
    """Work in, work out and the change of energy from t_0 to every sample, the powers
    integrated by the composite Simpson rule (scipy's cumulative_simpson; error O(dt⁴) on
    smooth samples), so that an exact motion leaves a residual near rounding and an
    engine's residual is its own inconsistency. Needs three samples or more."""
    from scipy.integrate import cumulative_simpson

    times = np.asarray(times, dtype=float)
    if len(times) < 3:
        raise ValueError(f"an energy balance needs at least 3 samples, got {len(times)}")
    energy = np.asarray(energy, dtype=float)
    supplied = cumulative_simpson(np.asarray(power_in, dtype=float), x=times, initial=0.0)
    dissipated = cumulative_simpson(np.asarray(power_out, dtype=float), x=times, initial=0.0)
    change = energy - energy[0]
    return EnergyBalance(supplied, dissipated, change, supplied - dissipated - change)


LINEAR_FIT_RESOLUTION = {
    "frequency": 1e-13,
    "decay_rate": 1e-12,
    "amplitude": 1e-12,
    "lag": 1e-12,
}
"""What :func:`fit_linear_response` resolves, relative (the lag in rad), on samples of a
linear motion (the exact one, or any linear one-step map's: tests/scenarios/
test_measure_oscillator.py), at ω h <= 0.08, 12 s, β t up to 12: the transient's frequency
and decay rate, and the steady amplitude and lag. The model is then exact, so what is left
is rounding: the samples' own (about 1e-16 of |x| each, and what an engine accumulates over
its steps) through the fit's conditioning; the measured errors are 1e-15 to 2e-13."""


class LinearResponse(NamedTuple):
    """y ≈ B cos(Ωt − δ) + transient, fitted by least squares over the whole run."""

    amplitude: float
    """B >= 0 of the steady sinusoid at the drive's Ω (0 without a drive)."""
    lag: float
    """δ, rad, in (−π/2, 3π/2]: how far the sinusoid lags cos Ωt (0 without a drive)."""
    poles: tuple[complex, ...]
    """The transient's fitted exponents p, one per mode (a complex p stands for the pair
    e^{Re p t} cos, sin(Im p t)): −Re p is a decay rate, Im p a frequency."""
    residual: float
    """RMS of y − fit over max |y|: what the model leaves (rounding, for a linear motion)."""


def _modes(poles) -> list[tuple[complex, int]]:
    """Distinct poles with their multiplicities, in order (a repeated real pole: the
    critically damped e^{pt}, t e^{pt})."""
    modes: list[tuple[complex, int]] = []
    for pole in poles:
        pole = complex(pole)
        if pole.imag < 0:
            raise ValueError(f"give each complex pole once, with Im p > 0, got {pole!r}")
        for index, (known, count) in enumerate(modes):
            if known == pole:
                modes[index] = (known, count + 1)
                break
        else:
            modes.append((pole, 1))
    return modes


def _parts(pole: complex) -> tuple[float, ...]:
    """A pole's fitted numbers: (Re, Im) of a complex one, (Re,) of a real one."""
    return (pole.real, pole.imag) if pole.imag > 0 else (pole.real,)


def _response_columns(t, drive, modes) -> np.ndarray:
    """The model's linear columns: cos Ωt, sin Ωt (with a drive), then each mode's."""
    columns = [np.cos(drive * t), np.sin(drive * t)] if drive is not None else []
    for pole, count in modes:
        envelope = np.exp(pole.real * t)
        for power in range(count):
            scaled = envelope * t**power
            if pole.imag > 0:
                columns += [scaled * np.cos(pole.imag * t), scaled * np.sin(pole.imag * t)]
            else:
                columns.append(scaled)
    return np.column_stack(columns)


def fit_linear_response(
    times, y, poles, drive_frequency: float | None = None, *, fit_poles: bool = True
) -> LinearResponse:
    """Least-squares fit of a linear system's whole motion to y over every sample:

        y ≈ c cos Ωt + s sin Ωt + Σ_modes (transient of each pole p)

    (the drive's terms only with ``drive_frequency``). A complex pole p (Im p > 0) gives
    e^{Re p t}(a cos(Im p t) + b sin(Im p t)), a real one a e^{pt}, a pole given twice also
    t e^{pt}. The linear coefficients come from a linear least-squares solve for each set
    of poles (variable projection); the poles themselves, with ``fit_poles``, from
    scipy.optimize.least_squares started at ``poles`` (the exact ones, say): a first-order
    engine's discrete damping and frequency differ from the exact ones, and its samples are
    then still exactly this model (the motion of any linear one-step map with distinct
    eigenvalues is a sampled sum of such modes), so the fit recovers the engine's own
    steady response to :data:`LINEAR_FIT_RESOLUTION` with no window and no threshold.

    Args:
        times: sample times, s (t is measured from the first).
        y: the samples.
        poles: the transient's exponents, 1/s (start values where fitted).
        drive_frequency: Ω, rad/s, of the steady sinusoid; None: no drive (free motion).
        fit_poles: whether the poles are fitted (else held at ``poles``).

    Returns:
        :class:`LinearResponse` (the lag measured from cos Ωt at the first sample's time).
    """
    from scipy.optimize import least_squares

    times, y = np.asarray(times, dtype=float), np.asarray(y, dtype=float)
    t = times - times[0]
    modes = _modes(poles)
    scale = float(np.max(np.abs(y))) or 1.0

    def unpack(values) -> list[tuple[complex, int]]:
        found, index = [], 0
        for pole, count in modes:
            if pole.imag > 0:
                found.append((complex(values[index], values[index + 1]), count))
                index += 2
            else:
                found.append((complex(values[index]), count))
                index += 1
        return found

    def solve(found):
        columns = _response_columns(t, drive_frequency, found)
        coefficients, *_ = np.linalg.lstsq(columns, y, rcond=None)
        return coefficients, columns @ coefficients - y

    start = np.array([part for pole, _ in modes for part in _parts(pole)])
    found = modes
    if fit_poles and start.size and len(y) > 2 * start.size + 2:
        fitted = least_squares(
            lambda values: solve(unpack(values))[1] / scale,
            start,
            method="lm",
            jac="3-point",
            x_scale=np.abs(start) + 1e-3,
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
            max_nfev=200,
        )
        found = unpack(fitted.x)
    coefficients, residual = solve(found)
    residual_rms = float(np.sqrt(np.mean(residual**2))) / scale
    if drive_frequency is None:
        amplitude, lag = 0.0, 0.0
    else:
        c, s = coefficients[0], coefficients[1]
        # c cos Ωt + s sin Ωt = B cos(Ωt − δ), B = hypot(c, s), δ = atan2(s, c).
        amplitude = float(math.hypot(c, s))
        # The columns start at the first sample: its phase carries the lag back to t = 0.
        lag = math.atan2(s, c) + drive_frequency * times[0]
        lag = (lag + 0.5 * math.pi) % (2 * math.pi) - 0.5 * math.pi
    return LinearResponse(amplitude, float(lag), tuple(p for p, _ in found), residual_rms)


class DampedOscillation(NamedTuple):
    """y ≈ e^{−βt}(a cos ω_d t + b sin ω_d t), fitted by least squares over the whole run."""

    frequency: float
    """ω_d, rad/s."""
    decay_rate: float
    """β, 1/s."""
    residual: float
    """RMS of y − fit over max |y|."""


def fit_damped_oscillation(times, y, decay_rate: float, frequency: float) -> DampedOscillation:
    """The free damped oscillation's frequency and decay rate from every sample, by
    :func:`fit_linear_response` with one complex pole started at −rate + i·frequency: exact
    for the samples of any linear one-step map (its eigenvalue pair λ = e^{(−β_d + iω_d)h}
    makes x_k = |c| e^{−β_d t_k} cos(ω_d t_k + φ)), so it resolves an engine's own discrete
    ω_d and β_d to :data:`LINEAR_FIT_RESOLUTION`, where zero crossings and parabolic extrema
    of a staggered or coarsely sampled motion stop at 1e-9 to 1e-7."""
    fit = fit_linear_response(times, y, [complex(-decay_rate, frequency)])
    (pole,) = fit.poles
    return DampedOscillation(float(pole.imag), float(-pole.real), fit.residual)


def sample_peak(xs, ys) -> tuple[float, float] | None:
    """Peak (x, y) of sampled values: the vertex of the parabola through the largest sample
    and its two neighbours in x (spacing need not be even); None where the largest sample
    is at either end (no peak inside) or the three do not bend down."""
    order = np.argsort(np.asarray(xs, dtype=float))
    x = np.asarray(xs, dtype=float)[order]
    y = np.asarray(ys, dtype=float)[order]
    top = int(np.argmax(y))
    if top == 0 or top == len(y) - 1:
        return None
    (x0, x1, x2), (y0, y1, y2) = x[top - 1 : top + 2], y[top - 1 : top + 2]
    # Newton form y ≈ y0 + d01 (x − x0) + a (x − x0)(x − x1), d01 and a the first and
    # second divided differences; about x1 it is y1 + b (x − x1) + a (x − x1)².
    d01, d12 = (y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1)
    a = (d12 - d01) / (x2 - x0)
    if not a < 0:
        return None
    b = d01 + a * (x1 - x0)
    offset = -b / (2 * a)
    return float(x1 + offset), float(y1 + b * offset + a * offset * offset)


HERMITE_EXTREMUM_RESOLUTION = 1 / 350
""":func:`hermite_extrema`'s value is off by at most this times (ωh)⁴ of the amplitude on
consistent samples (the rate the values' derivative, or RK4's to its order), ω = 2π/T:
the cubic's own h⁴/384 term (reached where an extremum falls mid-step), measured up to 1.01
of (ωh)⁴/384 on exact sinusoids and 0.90 to 1.01 on RK4 runs over 12 s at ωh 0.01 to 0.2,
against their map's exact extrema (tests/scenarios/
test_measure_resolution.py)."""

STAGGERED_EXTREMUM_SHARE = 1 / 7
"""...and by up to this times (ωh)² of the amplitude where the rate is a one-sided
difference of the values (semi-implicit Euler: the slopes are the derivative half a step
away, and the stationary point of the cubic moves with them): measured 0.67 to 0.99 of
(ωh)²/8 on symplectic Euler runs, as large as that method's own amplitude error (ωh)²/8.
:func:`extrema` (the heights alone) has no such term (:data:`PARABOLA_EXTREMUM_RESOLUTION`)."""

PARABOLA_EXTREMUM_RESOLUTION = 0.03
""":func:`extrema`'s value (the parabola through three samples) is off by at most this
times (ωh)⁴ of the amplitude, whatever the rate: measured 0.016 to 0.023 of it on RK4 and
symplectic Euler runs against their maps' exact extrema (tests)."""


def hermite_extrema(times, y, dy, *, maxima: bool = True) -> list[Extremum]:
    """Local maxima (or minima) of y where its sampled slope dy changes sign, at the
    stationary point of the step's cubic Hermite interpolant (values and slopes): the
    value errs by O(dt⁴). Sharper than :func:`extrema` where y turns fast between samples
    (a swing past near a pole), since the slopes carry what three samples cannot."""
    times, y, dy = (np.asarray(a, dtype=float) for a in (times, y, dy))
    if maxima:
        hits = np.flatnonzero((dy[:-1] > 0) & (dy[1:] <= 0))
    else:
        hits = np.flatnonzero((dy[:-1] < 0) & (dy[1:] >= 0))
    found = []
    for k in hits:
        h = times[k + 1] - times[k]
        # y(s) = a s³ + b s² + c s + d on s in [0, 1] (as hermite_root); y'(s) = 0 there.
        a = 2 * y[k] - 2 * y[k + 1] + h * (dy[k] + dy[k + 1])
        b = -3 * y[k] + 3 * y[k + 1] - h * (2 * dy[k] + dy[k + 1])
        c = h * dy[k]
        chord = dy[k] / (dy[k] - dy[k + 1])
        roots = np.roots([3 * a, 2 * b, c]) if abs(a) > 1e-300 else np.roots([2 * b, c])
        real = [r.real for r in roots if abs(r.imag) < 1e-9 and -1e-9 <= r.real <= 1 + 1e-9]
        s = min(real, key=lambda r: abs(r - chord)) if real else chord
        found.append(Extremum(float(times[k] + s * h), float(((a * s + b) * s + c) * s + y[k])))
    return found
