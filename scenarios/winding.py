"""A particle on a string winding onto a fixed cylinder, no gravity (docs/physics.md §10).

The string of free length l leaves the circle of radius R tangentially at the wound
angle φ; the particle starts at (R, l) moving at v0 along −x, perpendicular to the
string. The string pulls along itself, perpendicular to the velocity, so the speed stays
v0 and the free length is L(t) = l − Rφ = √(l² − 2 R v0 t); the tension is m v0²/L
(analytic/winding.py).

Built in MuJoCo as a particle on two slide joints (x, y) and a spatial tendon from a site
fixed outside the cylinder, (R, −c), through the cylinder geom (a ``sidesite`` on +y
chooses the side) to a site at the particle, with a length limit (range 0 .. l + c) as
the string: the c from the anchor to the tangent point at φ = 0 stays constant, so the
free length is the rest (c is ``anchor_offset`` R, a modelling choice). MuJoCo's wrap
holds only for part of a turn: it flips to the other side once the particle's direction
from the axis is opposite the sidesite (claim wrap-flip), at the wound angle of
:func:`flip_angle`.
The textbook integrators integrate φ̈ = R φ̇²/(l − Rφ), the string taut.

The bands' error models are written here too: MuJoCo's documented soft-constraint law for
the limit stepped by its integrator (:func:`soft_limit_run`; the engine's pieces of the law
in :mod:`~mechval.engines.mujoco_soft`), and each textbook method's modified equation
(:func:`~mechval.engines.modified_equations.modified_equation`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..analytic import winding as exact
from ..engines import mujoco_soft
from ..engines.modified_equations import modified_motion
from ..engines.mujoco_engine import MujocoModel, NamedRollout, point_mass_inertia
from ..engines.textbook import METHODS, SecondOrderODE
from . import base, measure
from .bands import Band, BandRun, band_run
from .claims import Claim, Nuisance, Setup, Slope, Vary
from .plan import Case, ReportPlan, TimeSeries

CHANNELS = (
    base.ChannelSpec("x", "m", "particle position x (the cylinder's axis at the origin)"),
    base.ChannelSpec("y", "m", "particle position y"),
    base.ChannelSpec("vx", "m/s", "particle velocity x"),
    base.ChannelSpec("vy", "m/s", "particle velocity y"),
    base.ChannelSpec(
        "tension",
        "N",
        "string tension: MuJoCo's tendonlimitfrc sensor, of the state at the start of the step",
        absent="no string force in the textbook ODE in φ",
    ),
    base.ChannelSpec(
        "string_length",
        "m",
        "the tendon's length less the fixed piece from the anchor to the circle "
        "(MuJoCo's tendonpos sensor): free plus wound length, l while the string holds",
        absent="the textbook ODE keeps the string's length exactly",
    ),
)

X, Y, VX, VY, TENSION, STRING_LENGTH = base.column_indices(
    CHANNELS, "x", "y", "vx", "vy", "tension", "string_length"
)

LIMIT_TIMECONST = 0.02
"""s: the string's length limit's solref time constant in MuJoCo (its default solreflimit
(0.02, 1), written into the model so that the settling time below and the bands' model
of the limit are derived from it)."""

LIMIT_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
"""The limit's solimp (d0, d_width, width m, midpoint, power): MuJoCo's default
solimplimit, written into the model for the same reason."""

SETTLING_TIMECONSTS = 10.0
"""The tension is compared from this many limit time constants on (0.2 s at the
default): the soft limit's force starts at 0 at t = 0 (no violation yet), so before it
settles the tension error is the whole initial tension in every MuJoCo run, an artefact
of the start rather than of the string. The window does not set the answer: the largest
error comes late in the run, as the tension grows (claim tension-window)."""

SIDESITE_ANGLE = math.pi / 2
"""Direction of MuJoCo's sidesite from the axis: +y, the side of the string at t = 0.
The wrap is sound until the particle's direction is opposite it (3π/2); a sidesite at
135° already wraps the wrong way at t = 0 (measured)."""


@dataclass(frozen=True)
class WindingParams(base.ScenarioParams):
    """Parameters of the winding string; every one a finite number."""

    free_length: float = base.param(
        1.0, "m", "initial free length l of the string (> 0)", positive=True
    )
    radius: float = base.param(0.1, "m", "cylinder radius R (> 0)", positive=True)
    speed: float = base.param(
        1.0, "m/s", "particle speed v0, perpendicular to the string (> 0)", positive=True
    )
    mass: float = base.param(1.0, "kg", "particle mass m (> 0)", positive=True)
    anchor_offset: float = base.param(
        1.0,
        "1",
        "MuJoCo's tendon anchor: its distance below the tangent point (R, 0), over R (> 0); "
        "a modelling choice, the fixed piece of tendon it adds is subtracted",
        positive=True,
    )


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
    anchor = params.anchor_offset * r  # c: the anchor's distance below the tangent point (R, 0)
    inertia = point_mass_inertia(0.0)
    solimp = " ".join(f"{value!r}" for value in LIMIT_SOLIMP)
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
             solreflimit="{LIMIT_TIMECONST!r} 1" solimplimit="{solimp}">
      <site site="anchor"/>
      <geom geom="drum" sidesite="side"/>
      <site site="particle"/>
    </spatial>
  </tendon>
  <sensor>
    <tendonpos name="length" tendon="string"/>
    <tendonlimitfrc name="tension" tendon="string"/>
  </sensor>
</mujoco>"""

    def initialise(model, data):
        data.qpos[:] = (r, l)
        data.qvel[:] = (-params.speed, 0.0)

    def read_rollout(model, states, sensordata, values):
        view = NamedRollout(model, states, sensordata)
        values[:, X], values[:, Y] = view.qpos["x"], view.qpos["y"]
        values[:, VX], values[:, VY] = view.qvel["x"], view.qvel["y"]
        values[:, STRING_LENGTH] = view.sensor["length"] - anchor
        values[:, TENSION] = view.sensor["tension"]

    info = {"limit_timeconst": LIMIT_TIMECONST}
    return MujocoModel(xml=xml, initialise=initialise, read_rollout=read_rollout, model_info=info)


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


# --- the bands' error models: MuJoCo's soft limit, the textbook methods ------------------

MODEL_RTOL = 1e-11
"""rtol of the textbook models' DOP853 solves: their free lengths are read to ~1e-11 m,
below every error they predict (the smallest, velocity Verlet's at 1 ms, is 5e-9 m)."""


def _observed(params: WindingParams, times, values) -> dict[str, float | None]:
    """Every observable of a model's samples, measured as a run's are."""
    from . import get_scenario  # the registry imports this module

    scenario = get_scenario("winding")
    trajectory = base.Trajectory(
        times, values, scenario.channel_names, {"limit_timeconst": LIMIT_TIMECONST}
    )
    return {name: c.measured for name, c in scenario.compare(params, trajectory).items()}


def _string_geometry(params: WindingParams, x: float, y: float, near: float):
    """(ψ, u, L): the polar angle of the string's tangent point on the circle (the branch
    nearest ``near``), the free piece's direction u = (−sin ψ, cos ψ) and its length L."""
    radius = params.radius
    free = math.sqrt(max(x * x + y * y - radius * radius, 0.0))
    polar = math.atan2(y, x)
    polar += 2.0 * math.pi * round((near + math.atan2(free, radius) - polar) / (2.0 * math.pi))
    psi = polar - math.atan2(free, radius)
    return psi, (-math.sin(psi), math.cos(psi)), free


@functools.lru_cache(maxsize=256)
def soft_limit_run(
    params: WindingParams,
    timeconst: float,
    solimp: tuple[float, ...],
    method: str,
    dt: float,
    duration: float,
) -> dict[str, float | None]:
    """The particle on MuJoCo's soft tendon limit (Computation: "Soft constraints"),
    stepped as MuJoCo's integrator steps it and measured as a run is.

    The taut string leaves the circle at the polar angle ψ of its tangent point, along
    u = (−sin ψ, cos ψ); the tendon's length less the anchor's piece is s = R ψ + L,
    L = √(x² + y² − R²). The limit row's residual is r = l − s (violated when < 0), its
    Jacobian J = −u, J M⁻¹ Jᵀ = 1/m (exactly its diagonal approximation, the tendon's
    inverse weight). While r < 0 the solver applies the force f = max(0, (aref − J a0) /
    (R + 1/m)) along J, with a0 = 0, aref = −b J q̇ − k d(r) r, b = 2/(d_width τ),
    k = 1/(d_width τ)², R = (1 − d)/d · 1/m; the tension sensor reads f at the step's
    start. J̇ q̇ = −v_⊥²/L, the string's turning, is not in aref: the spring holds it, so the
    string stretches by v²/L (d_width τ)² (1 + R m)/d = v²τ²/L (d_width/d)², d = d(r)
    (claim stretch-formula).

    ``method`` "Euler" is MuJoCo's semi-implicit Euler (v += h a(q, v), then q += h v),
    which implicit and implicitfast equal here (no damping, no velocity-dependent passive
    force); "RK4" its classical Runge-Kutta. A first-order modified equation is not
    enough here: the tension's error is a thousandth of the tension, and the step's
    effect on the force is (h b / 2)² of it at the sweep's largest steps.
    """
    l, radius, v0, m = params.free_length, params.radius, params.speed, params.mass
    d_width = solimp[1]
    stiffness = 1.0 / (d_width * timeconst) ** 2
    damping = 2.0 / (d_width * timeconst)
    near = [0.0]  # the tangent point's angle at the last evaluation: the branch to follow

    def force(x, y, vx, vy):
        psi, (ux, uy), free = _string_geometry(params, x, y, near[0])
        near[0] = psi
        r = l - (radius * psi + free)
        if r >= 0.0:  # the limit is active only once violated
            return 0.0, ux, uy, radius * psi + free
        d = mujoco_soft.impedance(r, solimp)
        aref = damping * (ux * vx + uy * vy) - stiffness * d * r  # −b J q̇ − k d r, J = −u
        return max(0.0, aref / ((1.0 - d) / d / m + 1.0 / m)), ux, uy, radius * psi + free

    def accel(x, y, vx, vy):
        f, ux, uy, _ = force(x, y, vx, vy)
        return -ux * f / m, -uy * f / m

    n = round(duration / dt)
    values = np.empty((n + 1, 6))
    x, y, vx, vy = radius, l, -v0, 0.0
    h = dt
    for k in range(n + 1):
        f, ux, uy, length = force(x, y, vx, vy)
        values[k] = (x, y, vx, vy, f, length)
        if method == "RK4":
            a1 = (-ux * f / m, -uy * f / m)
            a2 = accel(x + h / 2 * vx, y + h / 2 * vy, vx + h / 2 * a1[0], vy + h / 2 * a1[1])
            v2 = (vx + h / 2 * a1[0], vy + h / 2 * a1[1])
            v3 = (vx + h / 2 * a2[0], vy + h / 2 * a2[1])
            a3 = accel(x + h / 2 * v2[0], y + h / 2 * v2[1], *v3)
            v4 = (vx + h * a3[0], vy + h * a3[1])
            a4 = accel(x + h * v3[0], y + h * v3[1], *v4)
            x += h / 6 * (vx + 2 * v2[0] + 2 * v3[0] + v4[0])
            y += h / 6 * (vy + 2 * v2[1] + 2 * v3[1] + v4[1])
            vx += h / 6 * (a1[0] + 2 * a2[0] + 2 * a3[0] + a4[0])
            vy += h / 6 * (a1[1] + 2 * a2[1] + 2 * a3[1] + a4[1])
        else:
            vx, vy = vx - h * ux * f / m, vy - h * uy * f / m
            x, y = x + h * vx, y + h * vy
    return _observed(params, dt * np.arange(n + 1), values)


def mujoco_model_run(run: BandRun) -> dict[str, float | None]:
    """:func:`soft_limit_run` for a MuJoCo run: the limit's solref and solimp as the model
    writes them, τ raised to 2 dt as MuJoCo's refsafe does, its integrator's step."""
    return soft_limit_run(
        run.p,
        mujoco_soft.safe_timeconst(LIMIT_TIMECONST, run.dt),
        LIMIT_SOLIMP,
        "Euler" if mujoco_soft.is_semi_implicit(run.options) else "RK4",
        run.dt,
        run.duration,
    )


def _jet(params: WindingParams, q: float, v: float) -> tuple[float, ...]:
    """a = R v²/(l − R q) of the textbook ODE with its partial derivatives (a, a_q, a_v,
    a_qq, a_qv, a_vv), for the modified equations."""
    r, free = params.radius, params.free_length - params.radius * q
    return (
        r * v * v / free,
        r * r * v * v / free**2,
        2.0 * r * v / free,
        2.0 * r**3 * v * v / free**3,
        2.0 * r * r * v / free**2,
        2.0 * r / free,
    )


@functools.lru_cache(maxsize=256)
def textbook_model_run(
    params: WindingParams, method: str, dt: float, duration: float
) -> dict[str, float | None]:
    """The modified equation of ``method`` at step dt
    (:func:`~mechval.engines.modified_equations.modified_motion`) solved by DOP853,
    sampled every dt and measured as a run is."""
    jet = functools.partial(_jet, params)
    start = (0.0, params.speed / params.free_length)
    times, phi, phi_dot = modified_motion(method, dt, jet, start, duration, rtol=MODEL_RTOL)
    values = np.empty((len(times), len(CHANNELS)))
    build_textbook(params, {}).channels(phi[:, None], phi_dot[:, None], values)
    return _observed(params, times, values)


# --- observables -------------------------------------------------------------------


def _compared(run: base.Measurement) -> tuple[np.ndarray, str]:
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


def _free_length(run: base.Measurement) -> base.Comparison:
    rows, note = _compared(run)
    t = run.trajectory
    # The tangent from the particle to the circle: the free part of a taut string.
    free = measure.circle_tangent(t["x"][rows], t["y"][rows], run.params.radius).length
    error = np.abs(free - motion(run.params, t.times[rows]).free_length)
    return measure.deviation(t.times[rows], error, note=note)


def _tension(run: base.Measurement) -> base.Comparison:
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
            return base.Comparison.unavailable(f"the run ends before t = {settle:.3g} s: {settled}")
    params, times = run.params, run.trajectory.times[rows]
    initial = params.mass * params.speed**2 / params.free_length
    error = np.abs(run.trajectory["tension"][rows] - motion(params, times).tension) / initial
    return measure.deviation(times, error, note=note)


def _speed_drift(run: base.Measurement) -> base.Comparison:
    rows, note = _compared(run)
    t = run.trajectory
    speed = np.hypot(t["vx"][rows], t["vy"][rows])
    return measure.deviation(t.times[rows], np.abs(speed / run.params.speed - 1.0), note=note)


def _stretch(run: base.Measurement) -> base.Comparison:
    rows, note = _compared(run)
    t = run.trajectory
    stretch = np.abs(t["string_length"][rows] - run.params.free_length)
    return measure.deviation(t.times[rows], stretch, note=note)


OBSERVABLES = (
    base.ObservableSpec(
        "free_length",
        "m",
        "max |L(t) − √(l² − 2 R v0 t)|, L = √(x² + y² − R²)",
        _free_length,
        kind=base.Kind.DEVIATION,
        requires=("x", "y"),
        # RK4 at dt = 1 ms: 1.4e-15 m, rounding; below 1e-14 m is round-off.
        convergence_floor=1e-14,
        # √(l² − 2 R v0 t) is rounded at the size of l.
        reference_bound=base.curve_bound(lambda run: run.params.free_length),
    ),
    base.ObservableSpec(
        "tension",
        "1",
        "max |τ(t) − m v0²/L(t)| / (m v0²/l), relative to the initial tension; in MuJoCo "
        "from 10 time constants of the soft limit on (its force starts at 0)",
        _tension,
        kind=base.Kind.DEVIATION,
        requires=("tension",),
    ),
    base.ObservableSpec(
        "speed_drift",
        "1",
        "max |v − v0| / v0",
        _speed_drift,
        kind=base.Kind.DEVIATION,
        requires=("vx", "vy"),
    ),
    base.ObservableSpec(
        "stretch",
        "m",
        "max |string length − l|: the soft limit's stretch",
        _stretch,
        kind=base.Kind.DEVIATION,
        requires=("string_length",),
    ),
)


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
    "The limit is soft (MuJoCo's default solreflimit (0.02 s, 1) and solimplimit, written "
    "into the model): its solver holds the string's turning only through the limit's "
    "spring, so the string stretches by v0² τ² / L, more as it winds on (claim "
    "stretch-formula). The bands predict every MuJoCo error from that documented law "
    "stepped by MuJoCo's integrator, which MuJoCo follows (claims soft-limit-model, "
    "soft-limit-model-large-step). The limit's force starts at 0 at t = 0 (no violation "
    f"yet), so the tension is compared from {SETTLING_TIMECONSTS:g} time constants of the "
    f"limit's solref on ({SETTLING_TIMECONSTS * LIMIT_TIMECONST:g} s): before that its "
    "error is the whole initial tension in every run, the start's artefact, and the window "
    "does not set the answer (claim tension-window). The anchor's distance below the "
    "circle is a modelling choice (the parameter anchor_offset, a declared nuisance).",
    "The wrap holds for part of a turn only. MuJoCo chooses between the two ways round the "
    "circle by which lies nearer the sidesite (wrap_circle in its engine_util_misc.c), "
    "not by the string's history: once the particle's direction from the axis is opposite "
    "the sidesite, the other way wins, the tendon wraps round the other side and the "
    "string's length jumps, where φ + atan((l − Rφ)/R) = 3π/2 (claim wrap-flip). The runs "
    "stop before it; a run past it says so in its notes.",
    "The free length is measured as the tangent from the particle to the circle, "
    "√(x² + y² − R²), and compared with √(l² − 2 R v0 t); the tension error is quoted in "
    "units of the initial tension m v0²/l. The textbook methods' bands predict each error "
    "from the method's modified equation; their orders are claims. Bullet and pymunk have "
    "no model: neither has a string that wraps a body; a chain of links is another system "
    "(its links' mass and their contacts with the cylinder carry energy the massless "
    "string has not).",
)


# --- bands: each model's error, predicted (mechval.scenarios.bands) ----------------------

BAND_DT_MAX = 0.02
"""s: the modified equations are first terms in h, and the report's convergence sweep
reaches 20 ms (v0 h / L <= 0.03)."""

SPEED_ROUNDING = 16 * np.finfo(float).eps
"""Relative: the rounding of the speed √(vx² + vy²) from the involute's velocity against
v0, a few ulp: RK4's floor at the report's 1 ms."""


def _soft_limit_band(observable: str, what: str, safety: float) -> Band:
    return Band(
        "winding",
        observable,
        "mujoco",
        reason=(
            "MuJoCo's string is a tendon with a soft length limit: its solver holds the "
            "string's turning J̇q̇ = −v²/L only through the limit's spring, so the string "
            f"stretches by v0²τ²/L (d_width/d)², d its impedance (claim stretch-formula); "
            f"{what}"
        ),
        dt_max=BAND_DT_MAX,
        predicted=lambda run: mujoco_model_run(run)[observable],
        model=(
            f"the {observable} of MuJoCo's soft-constraint law for the limit stepped by its "
            "integrator (soft_limit_run: solreflimit and solimplimit as built, τ raised to "
            "2 dt by refsafe; semi-implicit Euler, or RK4) and measured as a run is"
        ),
        safety=safety,
        claim="soft-limit-model",
    )


def _modified_band(observable: str, method: str, why: str, safety: float) -> Band:
    return Band(
        "winding",
        observable,
        "textbook",
        reason=why,
        options={"method": method},
        dt_max=BAND_DT_MAX,
        predicted=lambda run: textbook_model_run(
            run.p, run.options["method"], run.dt, run.duration
        )[observable],
        model=(
            f"the {observable} of {method}'s modified equation at the run's h (rotating_"
            "parabola's modified_equation: its first terms in h, solved by DOP853 and "
            "measured as a run is)"
        ),
        safety=safety,
    )


BANDS = (
    *(
        _soft_limit_band(observable, f"the band is the law's {observable}, stepped", 1.5)
        for observable in ("free_length", "stretch", "tension", "speed_drift")
    ),
    *(
        _modified_band(
            observable,
            method,
            f"{why}{label}'s {observable.replace('_', ' ')} error is {order} (claim "
            f"{short}-{observable.replace('_', '-')}-order)",
            safety,
        )
        for observable, why in (
            ("free_length", ""),
            (
                "speed_drift",
                "the string's pull is normal to the velocity, so the speed is conserved; ",
            ),
        )
        for method, short, label, order, safety in (
            ("symplectic_euler", "symplectic", "symplectic Euler", "first order", 1.5),
            ("explicit_euler", "explicit", "explicit Euler", "first order", 1.5),
            ("velocity_verlet", "verlet", "velocity Verlet", "second order", 2.0),
        )
    ),
    Band(
        "winding",
        "speed_drift",
        "textbook",
        reason=(
            "the string's pull is normal to the velocity, so the speed is conserved; RK4's "
            "drift is fourth order (claim rk4-speed-drift-order), at h <= 1 ms below the "
            "speed's rounding"
        ),
        options={"method": "rk4"},
        dt_max=1e-3,
        predicted=lambda run: SPEED_ROUNDING,
        model="16 ε, ε the double's epsilon: the rounding of the speed against v0",
        safety=3.0,
    ),
)


# --- claims: every cause and scaling the page states, with its check ------------------


def _stretch_formula(records):
    """The stretch against v0² τ² / L · (d_width / d)² along the run (RK4: no step lag),
    d the impedance at the measured stretch."""
    (record,) = records
    p = record.spec.validated_params()
    t = record.trajectory
    checked = [0.5, 1.0, 1.5, 2.0, 2.5]
    rows = [int(np.argmin(np.abs(t.times - at))) for at in checked]
    stretch = t["string_length"][rows] - p.free_length
    free = motion(p, t.times[rows]).free_length
    impedance = np.array([mujoco_soft.impedance(value, LIMIT_SOLIMP) for value in stretch])
    expected = p.speed**2 * LIMIT_TIMECONST**2 / free * (LIMIT_SOLIMP[1] / impedance) ** 2
    ratios = stretch / expected
    holds = bool(np.all(np.abs(ratios - 1.0) <= 0.03))
    return holds, (
        f"stretch / (v0² τ² / L · (d_width / d)²) at t = {', '.join(f'{c:g}' for c in checked)} "
        "s: "
        + ", ".join(f"{r:.4g}" for r in ratios)
        + " (d "
        + ", ".join(f"{d:.4g}" for d in impedance)
        + "; expected within 3 % of 1)"
    )


def _follows_soft_law(records):
    """Each MuJoCo run against :func:`soft_limit_run` stepped by the same integrator."""

    lines, holds = [], True
    for record in records:
        model = mujoco_model_run(band_run(record))
        shares = {
            name: abs(record.observables[name].measured / model[name] - 1.0)
            for name in ("free_length", "stretch", "tension", "speed_drift")
        }
        holds = holds and all(share <= 0.01 for share in shares.values())
        integrator = record.spec.options.get("integrator", "Euler")
        lines.append(f"{integrator}: " + ", ".join(f"{n} {s:.2%} off" for n, s in shares.items()))
    return holds, "; ".join(lines) + " (expected each within 1 % of the law's)"


def _tension_window(records):
    """The tension's largest error from 5, 10 and 20 time constants on: the start's
    transient still in the first, gone by the second (the third the same)."""
    (record,) = records
    p = record.spec.validated_params()
    t = record.trajectory
    error = np.abs(t["tension"] - motion(p, t.times).tension) / (
        p.mass * p.speed**2 / p.free_length
    )
    start = [error[0]]
    largest = []
    for constants in (5.0, SETTLING_TIMECONSTS, 20.0):
        rows = t.times >= constants * LIMIT_TIMECONST
        largest.append(float(np.max(error[rows])))
    spread = largest[1] / largest[2] - 1.0
    holds = abs(start[0] - 1.0) <= 1e-6 and largest[0] > 2 * largest[1] and spread <= 0.01
    return holds, (
        f"tension error at t = 0 {start[0]:.6g} of the tension (the limit's force 0); largest "
        f"from 5, 10, 20 time constants on: {', '.join(f'{v:.5g}' for v in largest)} "
        f"(expected 1 at t = 0, the first over twice the second, the last two within 1 %: "
        f"{spread:.2%})"
    )


def _flip(records):
    """Where MuJoCo's string length jumps, against flip_time / flip_angle."""
    (record,) = records
    p = record.spec.validated_params()
    t = record.trajectory
    jumps = np.flatnonzero(np.abs(np.diff(t["string_length"])) > 0.01)
    if not len(jumps):
        return False, "the string's length never jumps"
    at = float(t.times[jumps[0]])
    expected = flip_time(p)
    holds = abs(at - expected) <= 2 * record.spec.dt + 0.005
    return holds, (
        f"the string's length jumps at t = {at:.4g} s; flip_time (φ + atan((l − Rφ)/R) = "
        f"3π/2, φ = {flip_angle(p):.4g} rad) gives {expected:.4g} s (expected within 5 ms)"
    )


CLAIM_DTS = (0.02, 0.01, 0.005)
"""s: the convergence sweep's larger steps."""

RK4_DTS = (0.04, 0.02, 0.01)
"""s: where RK4's errors are above rounding (at 1 ms its free length's is below the 1 m
length's rounding, so it has no band there), over 2.4 s (whole steps)."""

CLAIMS = (
    Claim(
        "stretch-formula",
        "MuJoCo's solver holds the string's turning J̇q̇ = −v²/L only through the limit's "
        "spring k = 1/(d_width τ)² (and its regulariser): the string stretches by "
        "v0² τ² / L · (d_width / d)², d the impedance at the stretch, growing as it winds on",
        Setup("mujoco", 1e-3, DURATION, {}, {"integrator": "RK4"}),
        judge=_stretch_formula,
        keep_trajectory=True,
    ),
    Claim(
        "soft-limit-model",
        "MuJoCo follows its documented soft-constraint law for the limit, stepped by its "
        "integrator (soft_limit_run), to 1 %: free length, stretch, tension and speed drift",
        Setup("mujoco", 1e-3, DURATION, {}),
        Vary("option:integrator", ("Euler", "RK4")),
        judge=_follows_soft_law,
    ),
    Claim(
        "soft-limit-model-large-step",
        "so it does at the sweep's largest step, 20 ms, where MuJoCo raises τ to 2 dt",
        Setup("mujoco", 0.02, DURATION, {}),
        Vary("option:integrator", ("Euler", "RK4")),
        judge=_follows_soft_law,
    ),
    Claim(
        "tension-window",
        f"the limit's force starts at 0 (no violation yet), so the tension is compared from "
        f"{SETTLING_TIMECONSTS:g} time constants on: from 5 the start's transient still "
        "dominates, from 10 or 20 the largest error is the same, late in the run",
        Setup("mujoco", 1e-3, DURATION, {}),
        judge=_tension_window,
        keep_trajectory=True,
    ),
    Claim(
        "wrap-flip",
        "MuJoCo's wrap flips where the particle's direction from the axis is opposite the "
        "sidesite, φ + atan((l − Rφ)/R) = 3π/2: the string's length jumps there",
        Setup("mujoco", 1e-3, 3.0, {}),
        judge=_flip,
        keep_trajectory=True,
    ),
    *(
        Claim(
            f"{short}-{observable.replace('_', '-')}-order",
            f"{label}'s {observable.replace('_', ' ')} error is {order_word} in dt",
            Setup("textbook", dts[0], duration, {}, {"method": method}),
            Vary("dt", dts),
            observable,
            Slope(order, 0.3),
        )
        for method, short, label, order, order_word, dts, duration in (
            (
                "symplectic_euler",
                "symplectic",
                "symplectic Euler",
                1,
                "first order",
                CLAIM_DTS,
                DURATION,
            ),
            ("explicit_euler", "explicit", "explicit Euler", 1, "first order", CLAIM_DTS, DURATION),
            (
                "velocity_verlet",
                "verlet",
                "velocity Verlet",
                2,
                "second order",
                CLAIM_DTS,
                DURATION,
            ),
            ("rk4", "rk4", "RK4", 4, "fourth order", RK4_DTS, 2.4),
        )
        for observable in ("free_length", "speed_drift")
    ),
)

NUISANCES = (
    Nuisance(
        "anchor_offset",
        "the tendon's fixed end is a site below the tangent point at φ = 0; its distance adds "
        "a constant piece of tendon that is subtracted, so it is not physics",
        engines=("mujoco",),
        observables=("free_length", "stretch", "tension", "speed_drift"),
        low=0.1,
        high=10.0,
        dt=1e-3,
        duration=DURATION,
    ),
)


class Winding(base.Scenario):
    """A particle on a taut string winding onto a fixed cylinder."""

    name = "winding"
    bands = BANDS
    claims = CLAIMS
    nuisances = NUISANCES
    version = "2"
    summary = "particle on a string winding onto a cylinder; L = √(l² − 2Rv0t), τ = m v0²/L (§10)"
    params_type = WindingParams
    default_duration = DURATION
    channels = CHANNELS
    # The string starts straight from the tangent point (R, 0) to the particle at (R, l):
    # its length and the particle's height are both l whatever the parameters.
    equal_at_start = (("y", "string_length"),)
    observables = OBSERVABLES
    builders = base.Builders(mujoco=build_mujoco, textbook=build_textbook)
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

    def energy(self, params: WindingParams, trajectory: base.Trajectory) -> np.ndarray:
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
                        "soft length limit starts at zero force and settles within the "
                        "compared window's start (claim tension-window), then follows the "
                        "exact curve."
                    ),
                    exact=_exact_tension,
                ),
            ),
            # These steps show the first- and second-order methods' orders; RK4's, whose
            # error falls to rounding within them, is claim rk4-free-length-order's.
            dts=() if quick else (0.02, 0.01, 0.005, 0.0025),
            convergence_cases=() if quick else (SLOW,),
            notes=NOTES,
        )


def _exact_tension(params: WindingParams, times: np.ndarray) -> np.ndarray:
    return motion(params, times).tension
