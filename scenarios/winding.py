"""A particle on a string winding onto a fixed cylinder, no gravity (PHYSICS.md §10).

The string of free length l leaves the circle of radius R tangentially at the wound
angle φ; the particle starts at (R, l) moving at v0 along −x, perpendicular to the
string. The string pulls along itself, perpendicular to the velocity, so the speed stays
v0 and the free length is L(t) = l − Rφ = √(l² − 2 R v0 t); the tension is m v0²/L
(analytic/winding.py).

Built in MuJoCo as a particle on two slide joints (x, y) and a spatial tendon from a site
fixed outside the cylinder, (R, −c), through the cylinder geom (a ``sidesite`` on +y
chooses the side) to a site at the particle, with a length limit (range 0 .. l + c) as
the string: the c from the anchor to the tangent point at φ = 0 stays constant, so the
free length is the rest. MuJoCo's wrap holds only for part of a turn: it flips to the
other side once the particle's direction from the axis is opposite the sidesite
(measured, tests/scenarios/test_winding.py), at the wound angle of :func:`flip_angle`.
The textbook integrators integrate φ̈ = R φ̇²/(l − Rφ), the string taut.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from mechval.analytic import winding as exact
from mechval.engines.mujoco_engine import MujocoModel, point_mass_inertia
from mechval.engines.textbook import METHODS, SecondOrderODE
from mechval.scenarios import measure
from mechval.scenarios.bands import (
    EXPLICIT,
    MS,
    RK4,
    SYMPLECTIC,
    VERLET,
    Band,
)
from mechval.scenarios.base import (
    ChannelSpec,
    Comparison,
    Kind,
    Measurement,
    ObservableSpec,
    Scenario,
    ScenarioParams,
    Trajectory,
    curve_bound,
    param,
)
from mechval.scenarios.plan import Case, ReportPlan, TimeSeries

X, Y, VX, VY, TENSION, STRING_LENGTH = range(6)

LIMIT_TIMECONST = 0.02
"""s: the string's length limit's solref time constant in MuJoCo (its default solreflimit
(0.02, 1), written into the model so that the settling time below is derived from it)."""

SETTLING_TIMECONSTS = 10.0
"""The tension is compared from this many limit time constants on (0.2 s at the
default): the soft limit's force starts at 0 at t = 0 (no violation yet), so before it
settles the tension error is the whole initial tension in every MuJoCo run, an artefact
of the start rather than of the string (measured at the defaults: the force reaches the
tension at 0.02 s, overshoots by 13% at 0.05 s and settles by 0.15 s)."""

SIDESITE_ANGLE = math.pi / 2
"""Direction of MuJoCo's sidesite from the axis: +y, the side of the string at t = 0.
The wrap is sound until the particle's direction is opposite it (3π/2); a sidesite at
135° already wraps the wrong way at t = 0 (measured)."""


@dataclass(frozen=True)
class WindingParams(ScenarioParams):
    """Parameters of the winding string; every one a finite number."""

    free_length: float = param(1.0, "m", "initial free length l of the string (> 0)")
    radius: float = param(0.1, "m", "cylinder radius R (> 0)")
    speed: float = param(1.0, "m/s", "particle speed v0, perpendicular to the string (> 0)")
    mass: float = param(1.0, "kg", "particle mass m (> 0)")

    def __post_init__(self):
        for name in ("free_length", "radius", "speed", "mass"):
            self.require_positive(name, getattr(self, name))


def motion(params: WindingParams, times) -> exact.WindingState:
    """The exact state at ``times`` (within the wind-up time)."""
    return exact.winding_motion(
        times, params.free_length, params.radius, params.speed, mass=params.mass
    )


def flip_angle(params: WindingParams) -> float | None:
    """Wound angle φ at which MuJoCo's wrap flips: where the particle's polar angle
    φ + atan((l − Rφ)/R) reaches the sidesite's opposite, SIDESITE_ANGLE + π; None if the
    string winds up first."""
    l, r = params.free_length, params.radius

    def past(phi):
        return phi + math.atan2(l - r * phi, r) - (SIDESITE_ANGLE + math.pi)

    full = l / r
    if past(full) < 0:
        return None
    return brentq(past, 0.0, full, xtol=1e-14, rtol=1e-14)


def flip_time(params: WindingParams) -> float | None:
    """When the exact motion reaches :func:`flip_angle`, s (None: never)."""
    phi = flip_angle(params)
    if phi is None:
        return None
    free = params.free_length - params.radius * phi
    return (params.free_length**2 - free**2) / (2 * params.radius * params.speed)


# --- MuJoCo: a particle on slides x, y, a spatial tendon wrapping a cylinder ---------


def build_mujoco(params: WindingParams, options) -> MujocoModel:
    """Slides x, y (qpos 0, 1); the tendon's length and limit force from sensors."""
    l, r, m = params.free_length, params.radius, params.mass
    anchor = r  # c: the anchor's distance below the tangent point (R, 0)
    inertia = point_mass_inertia(0.0)
    side = 2.0 * (l + r)
    side_x, side_y = side * math.cos(SIDESITE_ANGLE), side * math.sin(SIDESITE_ANGLE)
    xml = f"""
<mujoco model="winding">
  <option gravity="0 0 0"/>
  <worldbody>
    <geom name="drum" type="cylinder" size="{r!r} {r!r}" contype="0" conaffinity="0"/>
    <site name="anchor" pos="{r!r} {-anchor!r} 0"/>
    <site name="side" pos="{side_x!r} {side_y!r} 0"/>
    <body name="particle">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="{m!r}" diaginertia="{inertia!r} {inertia!r} {inertia!r}"/>
      <site name="particle"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="string" limited="true" range="0 {l + anchor!r}"
             solreflimit="{LIMIT_TIMECONST!r} 1">
      <site site="anchor"/>
      <geom geom="drum" sidesite="side"/>
      <site site="particle"/>
    </spatial>
  </tendon>
  <sensor>
    <tendonpos tendon="string"/>
    <tendonlimitfrc tendon="string"/>
  </sensor>
</mujoco>"""

    def initialise(model, data):
        data.qpos[:] = (r, l)
        data.qvel[:] = (-params.speed, 0.0)

    def read_rollout(model, states, sensordata, values):
        # Full-physics state: [time, x, y, vx, vy, ...]; sensors: length, limit force.
        values[:, X], values[:, Y] = states[:, 1], states[:, 2]
        values[:, VX], values[:, VY] = states[:, 3], states[:, 4]
        values[:, STRING_LENGTH] = sensordata[:, 0] - anchor
        values[:, TENSION] = sensordata[:, 1]

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
        model_info={"limit_timeconst": LIMIT_TIMECONST},
    )


# --- textbook: φ̈ = R φ̇²/(l − Rφ) ---------------------------------------------------


def build_textbook(params: WindingParams, options) -> SecondOrderODE:
    """The ODE in φ with the string taut; the particle is on the involute of φ."""
    l, r = params.free_length, params.radius

    # At the wind-up time l − Rφ → 0 and the ODE is singular: a run past it overflows to
    # inf and NaN, which the runner reports as divergence, so numpy's warnings are muted.
    def acceleration(q, v):
        with np.errstate(all="ignore"):
            return r * v * v / (l - r * q)

    def channels(q, v, values):
        phi, phi_dot = q[:, 0], v[:, 0]
        free = l - r * phi
        with np.errstate(all="ignore"):  # a non-finite state gives NaN rows (np.cos(inf))
            cos, sin = np.cos(phi), np.sin(phi)
        values[:, X], values[:, Y] = r * cos - free * sin, r * sin + free * cos
        values[:, VX], values[:, VY] = -free * phi_dot * cos, -free * phi_dot * sin
        values[:, TENSION] = math.nan
        values[:, STRING_LENGTH] = math.nan
        values[~(np.isfinite(phi) & np.isfinite(phi_dot))] = math.nan

    return SecondOrderODE(
        q0=np.array([0.0]),
        v0=np.array([params.speed / l]),
        acceleration=acceleration,
        channels=channels,
    )


# --- observables -------------------------------------------------------------------


def _compared(run: Measurement) -> tuple[np.ndarray, str]:
    """The rows before the wind-up time (past it there is no string left, and the exact
    tension is infinite at it) and what a reader must know about the run's span."""
    times = run.trajectory.times
    wind_up, flip = run.reference["wind_up_time"], run.reference["flip_time"]
    notes = []
    if flip is not None and times[-1] >= flip:
        notes.append(
            f"the run passes t = {flip:.4g} s (φ = {run.reference['flip_angle']:.4g} rad), "
            "where MuJoCo's wrap flips"
        )
    if times[-1] >= wind_up:
        notes.append(f"compared up to the wind-up time l²/(2 R v0) = {wind_up:.4g} s only")
    return times < wind_up, "; ".join(notes)


def _free_length(run: Measurement) -> Comparison:
    rows, note = _compared(run)
    t = run.trajectory
    # The tangent from the particle to the circle: the free part of a taut string.
    free = measure.circle_tangent(t["x"][rows], t["y"][rows], run.params.radius).length
    error = np.abs(free - motion(run.params, t.times[rows]).free_length)
    return measure.deviation(t.times[rows], error, note=note)


def _tension(run: Measurement) -> Comparison:
    rows, note = _compared(run)
    settle = run.reference["settling_time"]
    if settle > 0:
        rows = rows & (run.trajectory.times >= settle)
        settled = (
            f"compared from t = {settle:.3g} s, {SETTLING_TIMECONSTS:g} time constants of the "
            "soft limit (its force starts at 0)"
        )
        note = "; ".join(filter(None, [settled, note]))
        if not rows.any():
            return Comparison.unavailable(f"the run ends before t = {settle:.3g} s: {settled}")
    params, times = run.params, run.trajectory.times[rows]
    initial = params.mass * params.speed**2 / params.free_length
    error = np.abs(run.trajectory["tension"][rows] - motion(params, times).tension) / initial
    return measure.deviation(times, error, note=note)


def _speed_drift(run: Measurement) -> Comparison:
    rows, note = _compared(run)
    t = run.trajectory
    speed = np.hypot(t["vx"][rows], t["vy"][rows])
    return measure.deviation(t.times[rows], np.abs(speed / run.params.speed - 1.0), note=note)


def _stretch(run: Measurement) -> Comparison:
    rows, note = _compared(run)
    t = run.trajectory
    stretch = np.abs(t["string_length"][rows] - run.params.free_length)
    return measure.deviation(t.times[rows], stretch, note=note)


# --- the report's plan -------------------------------------------------------------

SLOW = Case("l = 1 m, R = 0.1 m, v0 = 1 m/s", {})
FAST = Case("l = 2 m, v0 = 2 m/s", {"free_length": 2.0, "speed": 2.0})
"""Flip at φ = 3.20 rad, t = 2.95 s; at 2.5 s φ = 2.68 rad."""

DURATION = 2.5
"""s: at the defaults the exact φ(2.5 s) = 2.93 rad, before the flip at φ = 3.29 rad
(t = 2.75 s); the string would wind up at l²/(2 R v0) = 5 s."""

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"integrator": "RK4"}),
    ("bullet", {}),
    ("pymunk", {}),
    ("textbook", {}),
    *(("textbook", {"method": method}) for method in METHODS),
)
"""MuJoCo's default profile and RK4; Bullet and pymunk, to show why they have no model;
the textbook methods."""

NOTES = (
    "MuJoCo: the string is a spatial tendon from a fixed site through the cylinder (a "
    "sidesite on +y chooses the side) to the particle, with a length limit as the string. "
    "The limit is soft (MuJoCo's default solreflimit): the string stretches by a little, "
    "its force starts at 0 at t = 0 (no violation yet), reaches the tension at 0.02 s, "
    "overshoots by 13% and settles by 0.15 s (measured at the defaults). The tension is "
    f"therefore compared from {SETTLING_TIMECONSTS:g} time constants of the limit's solref "
    f"on ({SETTLING_TIMECONSTS * LIMIT_TIMECONST:g} s): before that its error is the whole "
    "initial tension in every run, the start's artefact. Its damping costs a little "
    "speed.",
    "The wrap holds for part of a turn only. MuJoCo chooses between the two ways round the "
    "circle by which lies nearer the sidesite (wrap_circle in its engine_util_misc.c), "
    "not by the string's history: once the particle's direction from the axis is opposite "
    "the sidesite, the other way wins, the tendon wraps round the other side and the "
    "string's length jumps (measured: at the defaults at φ = 3.29 rad, t = 2.75 s, where "
    "φ + atan((l − Rφ)/R) = 3π/2). The runs stop before it; a run past it says so in its "
    "notes.",
    "The free length is measured as the tangent from the particle to the circle, "
    "√(x² + y² − R²), and compared with √(l² − 2 R v0 t); the tension error is quoted in "
    "units of the initial tension m v0²/l. Bullet and pymunk have no model: neither has a "
    "string that wraps a body; a chain of links is another system (its links' mass and "
    "their contacts with the cylinder carry energy the massless string has not).",
)


# --- bands: what a careful user should expect of each engine (mechval.scenarios.bands) ---

BANDS = (
    Band(
        "winding",
        "free_length",
        "mujoco",
        2e-3,
        "MuJoCo's string is a tendon with a soft length limit (time constant τ = 0.02 s): "
        "it stretches under the tension m v0²/L by about (v0²/L) τ² = 4e-4 to 1e-3 m in "
        "the report's cases, with either integrator",
    ),
    *(
        Band(
            "winding",
            "free_length",
            "textbook",
            1e-4,
            "a first-order method's state is off by O(h): the free length by about "
            "v0 h (R / l) = 1e-4 m at h = 1 ms",
            method,
            dt_max=5 * MS,
            order=1,
        )
        for method in (SYMPLECTIC, EXPLICIT)
    ),
    Band(
        "winding",
        "free_length",
        "textbook",
        1e-7,
        "velocity Verlet: second order, (v0 h / l)² R = 1e-7 m",
        VERLET,
        dt_max=5 * MS,
        order=2,
    ),
    Band(
        "winding",
        "free_length",
        "textbook",
        1e-12,
        "RK4: fourth order, far below 1e-12 m at h = 1 ms; rounding of the 1 m length is the floor",
        RK4,
        dt_max=MS,
    ),
    *(
        Band(
            "winding",
            "speed_drift",
            "textbook",
            tolerance,
            f"the string's pull is normal to the velocity, so the speed is conserved; {why}",
            method,
            dt_max=5 * MS,
            order=order,
        )
        for method, tolerance, order, why in (
            (SYMPLECTIC, 5e-4, 1, "a first-order method drifts by O(v0 h / L) = 1e-3 at worst"),
            (EXPLICIT, 5e-4, 1, "a first-order method drifts by O(v0 h / L) = 1e-3 at worst"),
            (VERLET, 1e-7, 2, "velocity Verlet by O((v0 h / L)²) = 1e-6 at worst"),
        )
    ),
    Band(
        "winding",
        "speed_drift",
        "textbook",
        1e-12,
        "the string's pull is normal to the velocity, so the speed is conserved; RK4's "
        "drift is far below rounding's 1e-12 at h = 1 ms",
        RK4,
        dt_max=MS,
    ),
    Band(
        "winding",
        "stretch",
        "mujoco",
        2e-3,
        "the soft tendon limit (τ = 0.02 s) stretches by about (v0²/L) τ² = 4e-4 to 1e-3 m",
    ),
)


class Winding(Scenario):
    """A particle on a taut string winding onto a fixed cylinder."""

    name = "winding"
    bands = BANDS
    version = "1"
    summary = "particle on a string winding onto a cylinder; L = √(l² − 2Rv0t), τ = m v0²/L (§10)"
    params_type = WindingParams
    default_duration = DURATION
    channels = (
        ChannelSpec("x", "m", "particle position x (the cylinder's axis at the origin)"),
        ChannelSpec("y", "m", "particle position y"),
        ChannelSpec("vx", "m/s", "particle velocity x"),
        ChannelSpec("vy", "m/s", "particle velocity y"),
        ChannelSpec(
            "tension",
            "N",
            "string tension: MuJoCo's tendonlimitfrc sensor, of the state at the start of the step",
            absent="no string force in the textbook ODE in φ",
        ),
        ChannelSpec(
            "string_length",
            "m",
            "the tendon's length less the fixed piece from the anchor to the circle "
            "(MuJoCo's tendonpos sensor): free plus wound length, l while the string holds",
            absent="the textbook ODE keeps the string's length exactly",
        ),
    )
    observables = (
        ObservableSpec(
            "free_length",
            "m",
            "max |L(t) − √(l² − 2 R v0 t)|, L = √(x² + y² − R²)",
            _free_length,
            kind=Kind.DEVIATION,
            requires=("x", "y"),
            # RK4 at dt = 1 ms: 1.4e-15 m, rounding; below 1e-14 m is round-off.
            convergence_floor=1e-14,
            # √(l² − 2 R v0 t) is rounded at the size of l.
            reference_bound=curve_bound(lambda run: run.params.free_length),
        ),
        ObservableSpec(
            "tension",
            "1",
            "max |τ(t) − m v0²/L(t)| / (m v0²/l), relative to the initial tension; in MuJoCo "
            "from 10 time constants of the soft limit on (its force starts at 0)",
            _tension,
            kind=Kind.DEVIATION,
            requires=("tension",),
        ),
        ObservableSpec(
            "speed_drift",
            "1",
            "max |v − v0| / v0",
            _speed_drift,
            kind=Kind.DEVIATION,
            requires=("vx", "vy"),
        ),
        ObservableSpec(
            "stretch",
            "m",
            "max |string length − l|: the soft limit's stretch",
            _stretch,
            kind=Kind.DEVIATION,
            requires=("string_length",),
        ),
    )
    builders = {"mujoco": build_mujoco, "textbook": build_textbook}
    unsupported = {
        "bullet": "Bullet has no string that wraps a body; a chain of short links would be "
        "another system (the links' mass and inertia, their contacts with the cylinder), "
        "not a massless string",
        "pymunk": "pymunk has no string that wraps a body; a chain of pinned links would be "
        "another system (the links' mass and inertia, their contacts with the circle), "
        "not a massless string",
    }

    def reference(self, params: WindingParams, model_info: Mapping[str, float]):
        return {
            "flip_angle": flip_angle(params),
            "flip_time": flip_time(params),
            "wind_up_time": exact.wind_up_time(params.free_length, params.radius, params.speed),
            "settling_time": SETTLING_TIMECONSTS * model_info.get("limit_timeconst", 0.0),
        }

    def initial_channels(self, params: WindingParams) -> Mapping[str, float]:
        return {
            "x": params.radius,
            "y": params.free_length,
            "vx": -params.speed,
            "vy": 0.0,
            "string_length": params.free_length,
        }

    def energy(self, params: WindingParams, trajectory: Trajectory) -> np.ndarray:
        """Kinetic energy ½ m v², J (no potential)."""
        return 0.5 * params.mass * (trajectory["vx"] ** 2 + trajectory["vy"] ** 2)

    def energy_scale(self, params: WindingParams) -> float:
        """½ m v0², J."""
        return 0.5 * params.mass * params.speed**2

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: l = 1 m at v0 = 1 m/s and l = 2 m at 2 m/s (R = 0.1 m), dt = 1 ms, 2.5 s, and
        the first at dt = 20, 10, 5, 2.5 ms;
        quick: v0 = 1 only, MuJoCo's default and the default textbook method, 1 s."""
        if quick:
            option_sets = (("mujoco", {}), ("textbook", {}))
            duration = 1.0
            cases: tuple[Case, ...] = (SLOW,)
        else:
            option_sets, duration, cases = OPTION_SETS, DURATION, (SLOW, FAST)
        return ReportPlan(
            option_sets=option_sets,
            dt=1e-3,
            duration=duration,
            cases=cases,
            figure_case=SLOW,
            time_series=(
                TimeSeries(
                    "tension",
                    "String tension over time",
                    (
                        "The tension m v0²/L rises as the string winds on (grey). MuJoCo's "
                        "soft length limit starts at zero force, overshoots and settles "
                        "within 0.15 s, then follows the exact curve."
                    ),
                    exact=_exact_tension,
                ),
            ),
            # RK4's free-length error is 4.6e-12 m at 20 ms and at round-off by 2.5 ms:
            # these steps show its order as well as the first- and second-order methods'.
            dts=() if quick else (0.02, 0.01, 0.005, 0.0025),
            convergence_cases=() if quick else (SLOW,),
            notes=NOTES,
        )


def _exact_tension(params: WindingParams, times: np.ndarray) -> np.ndarray:
    return motion(params, times).tension
