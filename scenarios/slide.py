"""A block sliding to rest on a level plane under Coulomb friction (docs/physics.md §2).

From speed v0 at heading φ in the plane, friction −μ m g v̂ stops it after v0/(μ g) s and
v0²/(2 μ g) m on the straight line of v0, whatever φ: Coulomb friction is isotropic.
An engine whose friction is not (MuJoCo's pyramidal cone, Bullet's two friction
directions with cone_friction off) shows it as a stop distance and a path that depend on
φ. The box and its builders are the sliding block's (:mod:`mechval.scenarios.block`), the
incline's box under vertical gravity; the textbook ODE is ẍ = −μ g v̂ in the plane, at rest
once v = 0.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..analytic import friction as exact
from ..engines.textbook import SecondOrderODE
from . import base, block, measure
from .bands import BandRun
from .claims import Between, Claim, Setup, Sign, Slope, Unchanged, Vary
from .plan import Case, ReportPlan, Sweep, TimeSeries

NO_LATERAL = "pymunk is 2-D: the plane has one horizontal axis, so no lateral coordinate"

CHANNELS = (
    base.ChannelSpec("x", "m", "position of the block's centre along the plane's x axis"),
    base.ChannelSpec("y", "m", "position along the plane's y axis", absent=NO_LATERAL),
    base.ChannelSpec("vx", "m/s", "velocity along x"),
    base.ChannelSpec("vy", "m/s", "velocity along y", absent=NO_LATERAL),
    block.LIFT_CHANNEL,
    block.LIFT_RATE_CHANNEL,
)

X, Y, VX, VY, LIFT, LIFT_RATE = base.column_indices(
    CHANNELS, "x", "y", "vx", "vy", "lift", "lift_rate"
)

FIT_FRACTION = 0.5
"""The decelerating phase fitted for the stop time runs from the start until the speed
first falls below this fraction of v0 (:func:`mechval.scenarios.measure.linear_stop`): far
above any tail near rest, so no speed threshold there sets the stop."""

TAIL_FRACTION = 1e-3
"""The tail's level, a fraction of v0: tail_time is how long after its decelerating line
the speed stays above it (2 mm/s at v0 = 2 m/s)."""


@dataclass(frozen=True)
class SlideParams(base.ScenarioParams):
    """Parameters of the block sliding to rest."""

    speed: float = base.param(2.0, "m/s", "initial speed v0 (> 0)", positive=True)
    direction: float = base.param(0.0, "rad", "heading φ of v0 in the plane, from the x axis")
    friction: float = base.param(0.5, "1", "Coulomb coefficient μ (> 0)", positive=True)
    mass: float = block.mass_param()
    g: float = block.g_param()
    half_width: float = block.half_width_param()

    @property
    def velocity(self) -> tuple[float, float]:
        """v0 in the plane, m/s."""
        return (self.speed * math.cos(self.direction), self.speed * math.sin(self.direction))


def _block(params: SlideParams) -> block.Block:
    return block.Block(
        gravity=(0.0, 0.0, -params.g),
        velocity=params.velocity,
        friction=params.friction,
        mass=params.mass,
        columns={"x": X, "y": Y, "vx": VX, "vy": VY, "lift": LIFT, "vz": LIFT_RATE},
        half_size=block.half_extents(params.half_width),
    )


def build_mujoco(params: SlideParams, options):
    """The incline's free box under vertical gravity."""
    return block.mujoco_model(_block(params), options)


def build_bullet(p, client, params: SlideParams, options):
    """The incline's box under vertical gravity, in ``options["coordinates"]``."""
    return block.bullet_model(p, client, _block(params), options)


def build_pymunk(pymunk, space, params: SlideParams, options):
    """The incline's box on a level segment, sliding along x (±x only)."""
    return block.pymunk_model(pymunk, space, _block(params), options)


def build_textbook(params: SlideParams, options) -> SecondOrderODE:
    """ẍ = −μ g v̂ in the plane, and 0 at v = 0 exactly (static friction holds on the
    level); a step that overshoots v = 0 reverses v instead, so the block chatters there."""
    deceleration = params.friction * params.g

    def acceleration(q, v):
        speed = math.hypot(v[0], v[1])
        return np.zeros(2) if speed == 0.0 else -deceleration / speed * v

    def channels(q, v, values):
        values[:, X], values[:, Y] = q[:, 0], q[:, 1]
        values[:, VX], values[:, VY] = v[:, 0], v[:, 1]
        values[:, LIFT] = math.nan
        values[:, LIFT_RATE] = math.nan

    return SecondOrderODE(
        q0=np.zeros(2),
        v0=np.array(params.velocity),
        acceleration=acceleration,
        channels=channels,
    )


# --- observables --------------------------------------------------------------------------


def _plane(trajectory: base.Trajectory, position: str) -> np.ndarray:
    """The lateral channel where the model has one, else zeros (pymunk's one axis)."""
    if trajectory.has(position):
        return trajectory[position]
    return np.zeros_like(trajectory.times)


def _speed(trajectory: base.Trajectory) -> np.ndarray:
    return np.hypot(trajectory["vx"], _plane(trajectory, "vy"))


def _linear_stop(run: base.Measurement) -> measure.LinearStop | None:
    """The decelerating phase's line, fitted to speed + μ v_z
    (:func:`~mechval.scenarios.block.hop_free_speed`)."""
    trajectory = run.trajectory
    speed = block.hop_free_speed(trajectory, _speed(trajectory), run.params.friction)
    return measure.linear_stop(trajectory.times, speed, FIT_FRACTION)


def _stop_time(run: base.Measurement) -> base.Comparison:
    stop = _linear_stop(run)
    if stop is None:
        return base.Comparison.unavailable(
            f"the speed does not fall below {FIT_FRACTION:g} v0 within the run"
        )
    return measure.relative(
        stop.stop,
        run.reference.stop_time,
        note=f"line fitted to speed + μ v_z while above {FIT_FRACTION:g} v0: deceleration "
        f"{stop.deceleration:.10g} m/s², largest residual {stop.residual:.3g} m/s",
    )


def _tail_time(run: base.Measurement) -> base.Comparison:
    stop = _linear_stop(run)
    if stop is None:
        return base.Comparison.unavailable(
            f"the speed does not fall below {FIT_FRACTION:g} v0 within the run"
        )
    trajectory = run.trajectory
    if stop.stop >= trajectory.times[-1]:
        return base.Comparison.unavailable(
            f"the decelerating line reaches zero at {stop.stop:.4g} s, after the run's end"
        )
    level = TAIL_FRACTION * run.params.speed
    lag = measure.tail_time(trajectory.times, _speed(trajectory), stop, level)
    if lag is None:
        last = float(np.max(_speed(trajectory)[trajectory.times >= stop.stop]))
        return base.Comparison.unavailable(
            f"the speed never stays below {level:.3g} m/s after the line's stop (it "
            f"chatters or creeps at up to {last:.3g} m/s)"
        )
    return base.Comparison.of(lag, 0.0, kind=base.Kind.DEVIATION)


def _stop_distance(run: base.Measurement) -> base.Comparison:
    trajectory = run.trajectory
    stop, end = run.reference.stop_time, trajectory.times[-1]
    if stop > end:
        # The distance at the end is not the stop distance while the block still slides.
        return base.Comparison.unavailable(
            f"the exact stop v0/(μ g) = {stop:.4g} s is after the run's end at {end:.4g} s"
        )
    x, y = trajectory["x"], _plane(trajectory, "y")
    along = measure.line_offsets(x, y, (x[0], y[0]), run.params.direction).along
    return measure.relative(along[-1], run.reference.stop_distance)


def _path_deviation(run: base.Measurement) -> base.Comparison:
    trajectory = run.trajectory
    x, y = trajectory["x"], trajectory["y"]
    across = measure.line_offsets(x, y, (x[0], y[0]), run.params.direction).across
    return measure.deviation(trajectory.times, across)


# --- the report's plan --------------------------------------------------------------------

FRICTION = 0.5
"""μ of every case of the report."""

SPEED = 2.0
"""v0 of the cases, m/s: it stops after 0.41 s and 0.41 m."""


def _case(direction: float, label: str, speed: float = SPEED) -> Case:
    return Case(
        f"v0 = {speed:g} m/s at φ = {label}",
        {"speed": speed, "direction": direction, "friction": FRICTION},
    )


OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"cone": "elliptic"}),
    ("mujoco", {"cone": "elliptic", "noslip_iterations": 10}),
    *block.BULLET_OPTION_SETS,
    ("pymunk", {}),
    *block.TEXTBOOK_OPTION_SETS,
)
"""Default profiles first; MuJoCo's elliptic cone (isotropic) and no-slip on it, Bullet's
two-direction pyramid and its free boxes, the four textbook methods."""

QUICK_OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"cone": "elliptic"}),
    ("bullet", {}),
    ("bullet", {"cone_friction": "off"}),
    ("pymunk", {}),
    ("textbook", {}),
)
"""The quick plan's: each default profile, and the isotropic and anisotropic variants."""


ALONG_X_CASE = _case(0.0, "0")
DIAGONAL_CASE = _case(math.pi / 4, "π/4")


@dataclass(frozen=True)
class _Size(block.PlanSize):
    """What the full and the quick plan differ in."""

    directions: tuple[float, ...]
    """The stop distance sweep's headings."""
    speeds: tuple[float, ...]
    """The stop distance sweep's initial speeds, m/s."""


FULL = _Size(
    directions=tuple(k * math.pi / 8 for k in range(5)),
    speeds=(0.5, 1.0, 2.0, 3.0),
    cases=(ALONG_X_CASE, DIAGONAL_CASE, _case(math.pi, "π")),
    dts=(0.004, 0.002, 0.001),
    duration=1.0,
    option_sets=OPTION_SETS,
)
"""Headings 0, π/4 and π; 5 headings over [0, π/2] and 4 speeds; 1 s each."""

QUICK = _Size(
    directions=(0.0, math.pi / 4),
    speeds=(1.0,),
    cases=(ALONG_X_CASE, DIAGONAL_CASE),
    dts=(0.002, 0.001),
    duration=0.6,
    option_sets=QUICK_OPTION_SETS,
)
"""Six option sets, headings 0 and π/4, 0.6 s each."""


def _exact_stop_distance(params: SlideParams) -> float:
    return exact.stopping_distance(params.speed, params.friction, g=params.g)


def _sweeps(size: _Size) -> tuple[Sweep, ...]:
    """The stop distance against heading (isotropy) and against v0 (the first order)."""
    return (
        Sweep(
            "stop_distance",
            "direction",
            size.directions,
            title="Stop distance against heading",
            caption=(
                f"v0 = {SPEED:g} m/s, μ = {FRICTION:g}: Coulomb friction is isotropic, "
                "so the stop distance v0²/(2μg) is the same at every heading (flat "
                "line). A friction pyramid whose edges lie along x and y holds "
                "harder on its diagonals or softer, and the points bend with φ."
            ),
            base={"speed": SPEED, "friction": FRICTION},
            exact=_exact_stop_distance,
        ),
        Sweep(
            "stop_distance",
            "speed",
            size.speeds,
            title="Stop distance against initial speed",
            caption=(
                "Along x, the stop distance grows as v0²/(2μg). The steppers' first-"
                "order error, about v0 dt/2, is a share μ g dt / v0 of it: largest "
                "at small v0."
            ),
            base={"direction": 0.0, "friction": FRICTION},
            exact=_exact_stop_distance,
        ),
    )


TIME_SERIES = (
    TimeSeries(
        "y",
        "Lateral position sliding at φ = π/4",
        (
            "Exactly, y rises as x does (along the diagonal) and stops at "
            "v0²/(2μg) sin φ. On the diagonal every friction law here is "
            "symmetric and keeps the block on it: MuJoCo's pyramid stops it √2 "
            "times as far, Bullet's two directions 1/√2 as far."
        ),
        exact=lambda params, times: exact.slide_to_stop(
            times,
            np.array(params.velocity),
            dynamic_friction=params.friction,
            g=params.g,
        ).position[..., 1],
    ),
)

ENERGY_NOTE = (
    "friction takes all of ½ m v0² as the block slides to rest, so E(t) − E0 is "
    "the physical loss; the stop time and distance against the exact ones "
    "measure the engines"
)

NOTES = (
    "The block is the incline's box (20 × 20 × 10 cm) under vertical gravity, "
    "with μ by each engine's own combination rule. MuJoCo's is a free box with "
    "four contact points; its default pyramidal cone has its edges along the "
    "contact frame's axes and brakes only the larger velocity component (its "
    "soft solve saturates on one facet), so friction is not isotropic: the "
    "elliptic cone is, up to a little yaw of the box between an axis and a "
    "diagonal. Bullet's default box rides three prismatic joints (it cannot "
    "turn); with cone_friction off it applies two independent friction "
    "directions; its free boxes turn a little along an axis. pymunk slides along "
    "its one horizontal axis only (headings 0 and π). Semi-implicit steppers "
    "(MuJoCo's Euler, Bullet) stop v0 dt/2 short, pymunk v0 dt/2 too far.",
    "The stop time is the decelerating phase's: the line fitted to the speed "
    f"from the start until it falls below {FIT_FRACTION:g} v0, carried to zero, "
    "so no threshold near rest sets it. MuJoCo's box hops as it slides (its "
    "friction is μ N, and N comes in kicks), which a fit of the speed alone "
    "would read at the window's ends: the fit is to speed + μ v_z, in which "
    "the vertical momentum cancels. How the speed then reaches rest is the "
    f"tail_time: how long after the line it stays above {TAIL_FRACTION:g} v0 "
    "(MuJoCo's regularised friction ends in an exponential tail; the textbook "
    "integrators chatter or creep about v = 0 at up to one step's speed change "
    "μ g dt, and have no rest to time).",
)


# --- the bands' error models -------------------------------------------------------------

MUJOCO_IMPEDANCE = (0.9, 0.95)
"""d0 and d_max of MuJoCo's default solimp (0.9, 0.95, 0.001), which the box's contacts keep:
a resting box's penetration (~1e-5 m) is far below the width 1 mm, so its impedance is d0."""


def _deceleration(p: SlideParams) -> float:
    return p.friction * p.g


def _exact_distance(p: SlideParams) -> float:
    return p.speed**2 / (2 * _deceleration(p))


def semi_implicit_distance(v0: float, deceleration: float, dt: float) -> float:
    """Distance a body slides to rest under semi-implicit Euler (velocity first, then
    x += v dt), the step that would reverse v clipped to rest: v_k = v0 − k a dt for
    k = 1..K (the last positive one), so D = dt (K v0 − a dt K(K+1)/2), short of
    v0²/(2a) by about v0 dt/2: MuJoCo's Euler, Bullet's default and the textbook's."""
    if v0 <= 0:
        return 0.0
    steps = math.ceil(v0 / (deceleration * dt)) - 1
    return dt * (steps * v0 - deceleration * dt * steps * (steps + 1) / 2)


def _axis_law(law: str, v: np.ndarray, a: float) -> np.ndarray:
    """Friction deceleration of each velocity component under an anisotropic law: "axes",
    each of two fixed directions carries up to μN on its own (Bullet's cone_friction off);
    "linf", the pyramid's soft solve saturates on the facet of the larger component, so
    only that component is braked, at μN, and equal ones share it (MuJoCo's pyramid)."""
    sign = np.sign(v)
    if law == "axes":
        return a * sign
    big = np.abs(v) >= np.max(np.abs(v)) * (1 - 1e-12)
    return a * sign * big / max(int(np.sum(big & (v != 0))), 1)


def anisotropic_slide(p: SlideParams, law: str, dt: float, duration: float):
    """(times, velocities (n, 2), positions (n, 2)) of the block under ``law`` (see
    :func:`_axis_law`), integrated exactly between the law's events on a fine grid and
    sampled at dt: the kinematics the engine's friction law gives, without its stepping."""
    times = dt * np.arange(round(duration / dt) + 1)
    a = _deceleration(p)
    v = np.array(p.velocity, dtype=float)
    x = np.zeros(2)
    out_v, out_x = np.empty((len(times), 2)), np.empty((len(times), 2))
    t = 0.0
    for k, sample in enumerate(times):
        while t < sample:
            # Constant deceleration until a component stops or two become equal.
            rate = _axis_law(law, v, a)
            horizon = sample - t
            for i in range(2):
                if rate[i] != 0:
                    horizon = min(horizon, abs(v[i]) / abs(rate[i]))
            if law == "linf" and rate[0] * rate[1] == 0 and np.any(rate):
                fast = int(np.argmax(np.abs(rate)))
                gap = abs(v[fast]) - abs(v[1 - fast])
                if gap > 0:
                    horizon = min(horizon, gap / abs(rate[fast]))
            if horizon <= 0 or not np.any(rate):
                horizon = sample - t
                rate = np.zeros(2)
            x = x + v * horizon - 0.5 * rate * horizon**2
            v = np.where(np.abs(v) <= np.abs(rate) * horizon * (1 + 1e-12), 0.0, v - rate * horizon)
            t += horizon
        out_v[k], out_x[k] = v, x
    return times, out_v, out_x


def _heading_factor(p: SlideParams, law: str) -> float:
    """The deceleration along v0, as a multiple of μ g, of a law on a heading where it keeps
    the block on the line of v0: the axes, and their diagonals (the pyramid's √2 less, the
    two directions' √2 more there)."""
    cos, sin = abs(math.cos(p.direction)), abs(math.sin(p.direction))
    if min(cos, sin) < 1e-9:
        return 1.0
    if law == "linf":
        return 1.0 / (cos + sin)
    if law == "axes":
        return cos + sin
    return 1.0


def _off_diagonal(p: SlideParams) -> bool:
    """Whether the heading is off both the axes and their diagonals."""
    cos, sin = abs(math.cos(p.direction)), abs(math.sin(p.direction))
    return min(cos, sin) > 1e-9 and abs(cos - sin) > 1e-9


def mujoco_tail(r: BandRun, deceleration: float) -> tuple[float, float]:
    """(τ_c, τ_d) of MuJoCo's friction near rest: a friction row's reference acceleration is
    −b v with b = 2/(d_max timeconst) (MuJoCo's solref, dampratio 1), applied at impedance
    d0, so below the speed a τ_c, τ_c = 1/(d0 b), the friction is d0 b m v < μ N and the
    Euler step scales the speed by 1 − d0 b dt: τ_d = −dt / ln(1 − d0 b dt)."""
    d0, d_max = MUJOCO_IMPEDANCE
    rate = d0 * 2 / (d_max * r.options["contact_timeconst"])
    return 1 / rate, -r.dt / math.log(1 - rate * r.dt)


def mujoco_tail_time_of(r: BandRun, law: str) -> float:
    """τ_d ln(a τ_c / level) − τ_c + level / a: :func:`~mechval.scenarios.measure.tail_time`
    of the regularised law, a the deceleration along v0 on the run's heading."""
    a = _deceleration(r.p) * _heading_factor(r.p, law)
    tau_c, tau_d = mujoco_tail(r, a)
    level = TAIL_FRACTION * r.p.speed
    return tau_d * math.log(a * tau_c / level) - tau_c + level / a


def model_stop_distance(r: BandRun, law: str, *, ahead: bool = False, tail: bool = False):
    """The stop distance's relative error that the engine's friction law and stepping give.

    ``law`` "isotropic", "axes" or "linf" (:func:`_axis_law`); the stepping is semi-implicit
    Euler (:func:`semi_implicit_distance`), or with ``ahead`` one that moves with the
    velocity before the friction impulse (pymunk: v0 dt further); ``tail`` adds MuJoCo's
    exponential approach to rest, a τ_c (τ_d − τ_c/2) beyond the line's distance."""
    p = r.p
    exact_distance = _exact_distance(p)
    a = _deceleration(p) * _heading_factor(p, law)
    cos, sin = abs(math.cos(p.direction)), abs(math.sin(p.direction))
    if law == "axes" and min(cos, sin) > 1e-9:
        # Two independent directions: each component stops on its own.
        distance = sum(
            semi_implicit_distance(p.speed * part, _deceleration(p), r.dt) * part
            for part in (cos, sin)
        )
    elif law == "linf" and _off_diagonal(p):
        _, _, x = anisotropic_slide(p, law, r.dt, r.duration)
        along = float(x[-1] @ np.array([math.cos(p.direction), math.sin(p.direction)]))
        discrete = semi_implicit_distance(p.speed, a, r.dt) - p.speed**2 / (2 * a)
        distance = along + discrete
    else:
        distance = semi_implicit_distance(p.speed, a, r.dt)
    if ahead:
        distance += p.speed * r.dt
    if tail:
        tau_c, tau_d = mujoco_tail(r, a)
        distance += a * tau_c * (tau_d - tau_c / 2)
    return abs(distance - exact_distance) / exact_distance


def model_stop_time(r: BandRun, law: str) -> float:
    """The stop time's relative error under an anisotropic ``law``: :func:`_linear_stop`'s
    construction on the law's exact speed, sampled at the run's dt."""
    times, v, _ = anisotropic_slide(r.p, law, r.dt, r.duration)
    stop = measure.linear_stop(times, np.hypot(v[:, 0], v[:, 1]), FIT_FRACTION)
    exact_time = r.p.speed / _deceleration(r.p)
    return abs(stop.stop - exact_time) / exact_time


def model_path_deviation(r: BandRun, law: str) -> float:
    """The largest distance from the line of v0 under an anisotropic ``law``, m."""
    _, _, x = anisotropic_slide(r.p, law, r.dt, r.duration)
    return float(np.max(measure.line_offsets(x[:, 0], x[:, 1], (0.0, 0.0), r.p.direction).across))


def textbook_stop_distance(r: BandRun) -> float:
    """The textbook method's exact discrete stop distance, as a relative error: its update
    (engines/textbook.py) stepped on the slide along v0, ẍ = −μ g sign(ẋ) (0 at ẋ = 0),
    for the run's steps. Every method crosses the stop in one step at first order and
    then chatters or creeps about ẋ = 0: the drift adds to the distance until the run's
    end."""
    a, dt = _deceleration(r.p), r.dt
    method = r.options["method"]

    def accel(v):
        return 0.0 if v == 0.0 else -math.copysign(a, v)

    x = block.method_positions(method, accel, dt, round(r.duration / dt), r.p.speed)[-1]
    exact_distance = _exact_distance(r.p)
    return abs(x - exact_distance) / exact_distance


AXES_AND_DIAGONALS = (0.0, math.pi / 4, math.pi / 2, math.pi)
"""Headings on which every friction law here keeps the block on the line of v0."""

OFF_DIAGONALS = (math.pi / 8, 3 * math.pi / 8)
"""The report's headings between an axis and a diagonal."""


def _at(heading: float) -> dict[str, tuple[float, float]]:
    return {"direction": (heading - 1e-9, heading + 1e-9)}


_band = functools.partial(block.band, "slide")


PYRAMID = (
    "MuJoCo's pyramid has its edges along x and y, and its soft solve saturates on the "
    "facet of the larger velocity component: only that component is braked, at μ N, until "
    "the two are equal, then each at μ N/2 (on the diagonal: √2 less deceleration)"
)
TWO_DIRECTIONS = (
    "Bullet with cone_friction off applies μ N along each of two fixed directions on its "
    "own: each velocity component stops on its own (on the diagonal: √2 more deceleration)"
)

BANDS = (
    # --- stop time: exact to rounding where the law keeps to the line, else the law's
    _band(
        "stop_time",
        "mujoco",
        f"{PYRAMID}; the stop time is the line fitted to the speed's first half carried to "
        "zero (exact net of the hop: claim friction-is-mu-n)",
        lambda r: model_stop_time(r, "linf"),
        "the pyramid's law (larger component braked) integrated exactly, sampled at dt and "
        "measured by the same fitted line",
        options={"cone": "pyramidal"},
        params={"direction": (0.3, 1.3)},
        claim="pyramid-brakes-the-larger-component",
    ),
    _band(
        "stop_time",
        "bullet",
        f"{TWO_DIRECTIONS}; measured by the same fitted line",
        lambda r: model_stop_time(r, "axes"),
        "the two-direction law integrated exactly, sampled at dt, by the same fitted line",
        options={"cone_friction": "off", "coordinates": "reduced"},
        params={"direction": (0.3, 1.3)},
        claim="two-directions-diagonal",
    ),
    # --- stop distance: the law, the stepping's first order, MuJoCo's tail
    *(
        _band(
            "stop_distance",
            "mujoco",
            "MuJoCo's Euler is semi-implicit: the block stops about v0 dt/2 short; its "
            "regularised friction then adds an exponential approach to rest (tail_time), "
            "a τ_c(τ_d − τ_c/2) further"
            + (f"; {PYRAMID}" if law == "linf" else "")
            + ". Below v0 ≈ 1 m/s the two terms cancel to a residue of the engine's that "
            "the model does not hold: no band there",
            functools.partial(model_stop_distance, law=law, tail=True),
            "semi-implicit Euler's exact sum dt(K v0 − a dt K(K+1)/2) with a the law's "
            "deceleration on the heading, plus a τ_c(τ_d − τ_c/2), τ_c = d_max timeconst/"
            "(2 d0), τ_d = −dt/ln(1 − dt/τ_c)",
            options=options,
            params={"speed": (0.9, math.inf), **(heading or {})},
            claim="tail-is-the-friction-damping",
        )
        for options, law, headings in (
            ({"cone": "pyramidal"}, "linf", (None,)),
            ({"cone": "elliptic"}, "isotropic", tuple(_at(h) for h in AXES_AND_DIAGONALS)),
        )
        for heading in headings
    ),
    *(
        _band(
            "stop_distance",
            "bullet",
            "Bullet steps semi-implicit Euler and stops the block within the step that would "
            "reverse it: v0 dt/2 short"
            + (f"; {TWO_DIRECTIONS}" if law == "axes" else "")
            + (
                ""
                if options.get("coordinates") == "reduced"
                else " (the free box's turning moves it by less than a tenth of that)"
            ),
            functools.partial(model_stop_distance, law=law),
            "semi-implicit Euler's exact sum dt(K v0 − a dt K(K+1)/2)"
            + (", per velocity component" if law == "axes" else ""),
            options=options,
            claim="semi-implicit-first-order",
        )
        for options, law in (
            ({"coordinates": "reduced", "cone_friction": "off"}, "axes"),
            ({"coordinates": "reduced", "cone_friction": "on"}, "isotropic"),
            ({"coordinates": "floating_base"}, "isotropic"),
            ({"coordinates": "maximal"}, "isotropic"),
        )
    ),
    _band(
        "stop_distance",
        "pymunk",
        "pymunk moves the body with its velocity before the friction impulse of the step: "
        "it slides v0 dt/2 too far",
        functools.partial(model_stop_distance, law="isotropic", ahead=True),
        "semi-implicit Euler's exact sum plus v0 dt (the first step's move)",
        claim="pymunk-slides-too-far",
    ),
    _band(
        "stop_distance",
        "textbook",
        "each method crosses the stop, a jump of the force, in one step at first order, "
        "then chatters or creeps about ẋ = 0 until the run's end: its exact discrete "
        "answer",
        textbook_stop_distance,
        "the method's own update stepped on ẍ = −μ g sign(ẋ) for the run's steps",
    ),
    # --- path: straight but where the law leaves the line of v0
    *(
        _band(
            "path_deviation",
            engine,
            f"{why}: between an axis and a diagonal the block leaves the line of v0",
            functools.partial(model_path_deviation, law=law),
            "the law integrated exactly: its largest distance from the line of v0, m",
            options=options,
            params=_at(heading),
            claim=claim,
        )
        for engine, options, law, why, claim in (
            (
                "mujoco",
                {"cone": "pyramidal"},
                "linf",
                PYRAMID,
                "pyramid-brakes-the-larger-component",
            ),
            (
                "bullet",
                {"cone_friction": "off", "coordinates": "reduced"},
                "axes",
                TWO_DIRECTIONS,
                "two-directions-diagonal",
            ),
        )
        for heading in OFF_DIAGONALS
    ),
    # --- the tail: MuJoCo's regularised friction near rest
    *(
        _band(
            "tail_time",
            "mujoco",
            "MuJoCo's friction rows are soft: below the speed a τ_c the friction is the "
            "damping d0 b m v (b = 2/(d_max timeconst)) and the speed decays exponentially; "
            "the pyramid's is off the model between an axis and a diagonal, where the law "
            "changes phase (claim pyramid-brakes-the-larger-component)",
            functools.partial(mujoco_tail_time_of, law=law),
            "τ_d ln(a τ_c / level) − τ_c + level / a, level = 1e-3 v0, τ_c = d_max timeconst/"
            "(2 d0), τ_d = −dt / ln(1 − dt/τ_c), a the law's deceleration on the heading",
            options={"contact_stiffness": None, **options},
            params=heading or {},
            claim="tail-is-the-friction-damping",
            known_limit="MuJoCo's regularised friction: an exponential approach to rest "
            "that Coulomb friction does not have",
        )
        for options, law, headings in (
            ({"cone": "pyramidal"}, "linf", tuple(_at(h) for h in AXES_AND_DIAGONALS)),
            ({"cone": "elliptic"}, "isotropic", (None,)),
        )
        for heading in headings
    ),
)


# --- claims: each explanation of the page, with the runs that check it -----------------

ALONG_X = {"speed": SPEED, "direction": 0.0, "friction": FRICTION}


def _friction_is_mu_n(records) -> tuple[bool, str]:
    """Every step's change of speed + μ v_z against −μ g dt while the speed is above v0/4."""
    worst = []
    for record in records:
        params, trajectory = record.spec.validated_params(), record.trajectory
        speed = _speed(trajectory)
        u = block.hop_free_speed(trajectory, speed, params.friction)
        sliding = np.flatnonzero(speed < 0.25 * params.speed)[0]
        step = np.diff(u[:sliding]) / np.diff(trajectory.times[:sliding])
        worst.append(float(np.max(np.abs(step + _deceleration(params)))) / _deceleration(params))
    return max(worst) < 1e-9, (
        "largest |Δ(speed + μ v_z)/dt + μ g| / (μ g) while faster than v0/4, per run: "
        + ", ".join(f"{w:.3g}" for w in worst)
    )


def _threshold_free(records) -> tuple[bool, str]:
    """The old threshold rule against the fitted line, on the same run."""
    (record,) = records
    params, trajectory = record.spec.validated_params(), record.trajectory
    times, speed = trajectory.times, _speed(trajectory)
    exact_time = params.speed / _deceleration(params)
    thresholds = (1e-3, 3e-3, 1e-2, 3e-2, 1e-1)
    old = [measure.stop_time(times, speed, f * params.speed) / exact_time - 1 for f in thresholds]
    u = block.hop_free_speed(trajectory, speed, params.friction)
    fits = [measure.linear_stop(times, u, f).stop / exact_time - 1 for f in (0.25, 0.5, 0.75)]
    plain = measure.linear_stop(times, speed, FIT_FRACTION).stop / exact_time - 1
    holds = max(abs(f) for f in fits) < 1e-12 and max(old) - min(old) > 1e-2
    return holds, (
        f"the speed threshold rule at {', '.join(f'{f:g}' for f in thresholds)} v0 reads "
        f"{', '.join(f'{e:+.3g}' for e in old)}; the line fitted to speed + μ v_z down to "
        f"0.25, 0.5, 0.75 v0 reads {', '.join(f'{e:+.2g}' for e in fits)}; to the speed "
        f"alone (down to {FIT_FRACTION:g} v0) {plain:+.3g}"
    )


def _early_vy_change(trajectory: base.Trajectory) -> float:
    """The largest change of vy over the first 0.1 s, relative to its initial value."""
    vy = trajectory["vy"][trajectory.times <= 0.1]
    return float(np.max(np.abs(vy - vy[0])) / vy[0])


def _larger_component(records) -> tuple[bool, str]:
    """Over the first 0.1 s at φ = π/8: the pyramid leaves vy as it is, the ellipse brakes it."""
    pyramid, elliptic = (_early_vy_change(record.trajectory) for record in records)
    return pyramid < 1e-3 and elliptic > 0.1, (
        f"largest change of vy over the first 0.1 s, relative: pyramid {pyramid:.3g}, "
        f"elliptic {elliptic:.3g}"
    )


def _tail_model(records) -> tuple[bool, str]:
    """The measured tail_time against :func:`mujoco_tail_time_of`, per timeconst."""
    ratios = [
        record.observables["tail_time"].measured
        / mujoco_tail_time_of(
            BandRun(
                record.spec.validated_params(),
                record.spec.dt,
                record.spec.duration,
                record.spec.options,
                {},
            ),
            "isotropic",
        )
        for record in records
    ]
    return all(0.6 <= r <= 1.5 for r in ratios), (
        "tail_time / model per contact_timeconst: " + ", ".join(f"{r:.3g}" for r in ratios)
    )


def _free_box_turns(records) -> tuple[bool, str]:
    along, diagonal = records
    a_path, d_path = (r.observables["path_deviation"].measured for r in records)
    a_time, d_time = (r.observables["stop_time"].rel_error for r in records)
    holds = a_path > 1e-6 and a_time > 1e-6 and d_path < 1e-12 and d_time < 1e-13
    return holds, (
        f"along x: off the line by {a_path:.3g} m, stop time off by {a_time:.3g}; on the "
        f"diagonal: {d_path:.3g} m and {d_time:.3g}"
    )


def _setup(engine: str, params: Mapping[str, float] = ALONG_X, duration: float = 1.0, **options):
    """A claim's run: ``engine`` at dt = 1 ms, 1 s unless said, under ``options``."""
    return Setup(engine, 1e-3, duration=duration, params=params, options=options)


CONES = Vary("option:cone", ("pyramidal", "elliptic"))
"""MuJoCo's two friction cones."""

DIAGONAL = {**ALONG_X, "direction": math.pi / 4}


CLAIMS = (
    Claim(
        "friction-is-mu-n",
        "MuJoCo's sliding friction is μ N at every step, with either cone: speed + μ v_z "
        "falls at μ g exactly while the box hops, so the deceleration net of the hop is μ g "
        "to rounding (not 'a little less than μ g', as the former band said)",
        _setup("mujoco", duration=0.5),
        CONES,
        judge=_friction_is_mu_n,
        keep_trajectory=True,
    ),
    Claim(
        "stop-time-threshold-free",
        "a speed threshold near rest sets MuJoCo's stop time (its speed ends in an "
        "exponential tail); the line fitted to the decelerating phase does not depend on "
        "where its window ends",
        _setup("mujoco"),
        judge=_threshold_free,
        keep_trajectory=True,
    ),
    Claim(
        "pyramid-brakes-the-larger-component",
        "MuJoCo's pyramid brakes only the larger velocity component until the two are "
        "equal (its soft solve saturates on one facet); the elliptic cone brakes along v",
        _setup("mujoco", {**ALONG_X, "direction": math.pi / 8}, duration=0.2),
        CONES,
        judge=_larger_component,
        keep_trajectory=True,
    ),
    Claim(
        "pyramid-diagonal",
        "on the diagonal MuJoCo's pyramid brakes at μ g/√2: the stop comes √2 times late",
        _setup("mujoco", DIAGONAL),
        None,
        "stop_time",
        Between(math.sqrt(2) - 1 - 5e-3, math.sqrt(2) - 1 + 5e-3),
    ),
    Claim(
        "two-directions-diagonal",
        "Bullet with cone_friction off brakes each of two directions at μ g: on the "
        "diagonal at √2 μ g, the stop √2 times early",
        _setup("bullet", DIAGONAL, cone_friction="off"),
        None,
        "stop_time",
        Between(1 - 1 / math.sqrt(2) - 5e-3, 1 - 1 / math.sqrt(2) + 5e-3),
    ),
    Claim(
        "elliptic-near-isotropic",
        "MuJoCo's elliptic cone stops the box within 1 % of v0²/(2 μ g) at every heading "
        "(between an axis and a diagonal its box yaws a little)",
        _setup("mujoco", cone="elliptic"),
        Vary("param:direction", (0.0, math.pi / 8, math.pi / 4)),
        "stop_distance",
        Between(0.0, 1e-2),
    ),
    Claim(
        "tail-is-the-friction-damping",
        "MuJoCo's tail is its friction's damping near rest: below a τ_c the friction is "
        "d0 b m v with b = 2/(d_max timeconst), so the tail scales with the contact's time "
        "constant as τ_d ln(a τ_c/level) − τ_c + level/a",
        _setup("mujoco", cone="elliptic"),
        Vary("option:contact_timeconst", (0.01, 0.02, 0.04)),
        judge=_tail_model,
    ),
    Claim(
        "tail-survives-tolerance-0",
        "MuJoCo's tail is the engine's, not its solver stopping early: unchanged at "
        "solver tolerance 0",
        _setup("mujoco"),
        Vary("option:tolerance", (1e-8, 0.0)),
        "tail_time",
        Unchanged(0.05),
    ),
    Claim(
        "semi-implicit-first-order",
        "semi-implicit Euler (Bullet's stepping) stops the block v0 dt/2 short: first order in dt",
        _setup("bullet"),
        Vary("dt", (4e-3, 2e-3, 1e-3)),
        "stop_distance",
        Slope(1.0, 0.3),
    ),
    Claim(
        "first-order-share-falls-with-speed",
        "the steppers' v0 dt/2 is a share μ g dt / v0 of the stop distance: it falls as 1/v0",
        _setup("bullet", {**ALONG_X, "speed": 0.5}),
        Vary("param:speed", (0.5, 1.0, 2.0, 3.0)),
        "stop_distance",
        Slope(-1.0, 0.3),
    ),
    Claim(
        "pymunk-slides-too-far",
        "pymunk moves the box with its velocity before the step's friction impulse: it "
        "slides too far",
        _setup("pymunk"),
        Vary("dt", (2e-3, 1e-3)),
        "stop_distance",
        Sign(+1),
        quantity="signed",
    ),
    Claim(
        "hard-contact-stops-dead",
        "Bullet's block on joints stops dead at its line's zero: no tail",
        _setup("bullet"),
        Vary("dt", (2e-3, 1e-3)),
        "tail_time",
        Between(0.0, 1e-12),
    ),
    *block.exact_claims(
        "stop-time-exact",
        "the fitted line's zero is v0/(μ g) to rounding (a stop time this exact has no band: "
        "its error is within 100 times the reference's own rounding)",
        {
            "mujoco": "MuJoCo's friction is μ N at every step (friction-is-mu-n)",
            "bullet": "Bullet's block on joints slides with friction impulse μ m g dt each step",
            "pymunk": "pymunk's friction impulse is μ m g dt each step while the box slides",
            "textbook": "every method integrates a constant deceleration exactly",
        },
        "stop_time",
        1e-13,
        duration=0.6,
        params=ALONG_X,
    ),
    Claim(
        "bullet-free-box-turns",
        "Bullet's free box turns a little as it slides along an axis, which moves its path "
        "and stop off the exact ones; on the diagonal it is symmetric and does not",
        _setup("bullet", coordinates="floating_base"),
        Vary("param:direction", (0.0, math.pi / 4)),
        judge=_free_box_turns,
    ),
)

NUISANCES = (
    block.size_nuisance(
        "the size of the engines' box: the exact block is a point, and a flat box of any "
        "size slides as it does",
        ("mujoco", "bullet", "pymunk"),
        ("stop_time", "stop_distance", "tail_time"),
        duration=1.0,
        case=ALONG_X,
        # Rounding-level errors: changes below these are no change.
        floor={"stop_time": 1e-12, "tail_time": 1e-6},
    ),
    block.size_nuisance(
        "the size of Bullet's free box",
        ("bullet",),
        ("path_deviation",),
        duration=1.0,
        case=ALONG_X,
        options={"bullet": {"coordinates": "floating_base"}},
        finding="Bullet's free box turns as it slides, by an amount its size sets: how far "
        "it leaves the line moves by several times between a 2 cm and a 2 m box",
    ),
    block.size_nuisance(
        "the size of MuJoCo's box on the elliptic cone, between an axis and a diagonal",
        ("mujoco",),
        ("path_deviation",),
        duration=1.0,
        case={**ALONG_X, "direction": math.pi / 8},
        options={"mujoco": {"cone": "elliptic"}},
        finding="between an axis and a diagonal MuJoCo's box on the elliptic cone yaws, by "
        "an amount its size sets: how far it leaves the line moves by tens of percent",
    ),
)


class Slide(base.Scenario):
    """A block sliding to rest on the level: the same stop whatever the heading."""

    name = "slide"
    bands = BANDS
    claims = CLAIMS
    nuisances = NUISANCES
    version = "2"
    summary = "block sliding to rest on a level plane: v0/(μg), v0²/(2μg), straight, any heading"
    params_type = SlideParams
    default_duration = 1.0
    channels = CHANNELS
    observables = (
        base.ObservableSpec(
            "stop_time",
            "s",
            "when the decelerating phase reaches 0: the zero of the line fitted to speed + "
            f"μ v_z from the start until the speed falls below {FIT_FRACTION:g} v0 (the sum "
            "takes out a hopping box's vertical momentum, which friction μ N reads; the speed "
            "alone where there is no v_z); exact v0/(μ g)",
            _stop_time,
            requires=("vx",),
            # Round-off of the fitted line's root.
            convergence_floor=1e-12,
        ),
        base.ObservableSpec(
            "tail_time",
            "s",
            f"the tail: the time from which the speed stays below {TAIL_FRACTION:g} v0, less "
            "when the stop_time line reaches that speed; exact 0 (Coulomb friction stops the "
            "block dead)",
            _tail_time,
            kind=base.Kind.DEVIATION,
            requires=("vx",),
        ),
        base.ObservableSpec(
            "stop_distance",
            "m",
            "distance slid along the heading of v0 by the end of the run, once the exact "
            "stop v0/(μ g) is within it; exact v0²/(2 μ g)",
            _stop_distance,
            requires=("x",),
            # ~10³ steps of rounding of a position under a metre.
            convergence_floor=1e-12,
            saturation=0.1,
        ),
        base.ObservableSpec(
            "path_deviation",
            "m",
            "largest distance of the block's centre from the straight line of v0; exact 0",
            _path_deviation,
            kind=base.Kind.DEVIATION,
            requires=("x", "y"),
            # The line's offsets are rounded at the size of the stop distance v0²/(2 μ g).
            reference_bound=base.curve_bound(
                lambda run: run.params.speed**2 / (2 * run.params.friction * run.params.g)
            ),
        ),
        block.LIFT_OBSERVABLE,
    )
    builders = base.Builders(
        mujoco=build_mujoco, bullet=build_bullet, pymunk=build_pymunk, textbook=build_textbook
    )

    def unsupported_reason(self, engine, params, options) -> str | None:
        """pymunk slides along its one horizontal axis only: headings 0 and π."""
        if engine == "pymunk" and params.direction % math.pi != 0:
            return (
                f"pymunk is 2-D with one horizontal axis: it cannot slide at heading "
                f"{params.direction:g} rad (only 0 or π)"
            )
        return super().unsupported_reason(engine, params, options)

    def reference(self, params: SlideParams, model_info: Mapping[str, float]):
        """The exact slide (positions and velocities as functions of time, stop, distance)."""
        return exact.slide_to_stop(
            0.0, np.array(params.velocity), dynamic_friction=params.friction, g=params.g
        )

    def initial_channels(self, params: SlideParams) -> Mapping[str, float]:
        vx, vy = params.velocity
        return {"x": 0.0, "y": 0.0, "vx": vx, "vy": vy, "lift": 0.0, "lift_rate": 0.0}

    def energy(self, params: SlideParams, trajectory: base.Trajectory) -> np.ndarray:
        """Kinetic energy of the block's centre, J."""
        vx, vy = trajectory["vx"], _plane(trajectory, "vy")
        return 0.5 * params.mass * (vx**2 + vy**2)

    def energy_scale(self, params: SlideParams) -> float:
        return 0.5 * params.mass * params.speed**2

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: headings 0, π/4 and π, stop distance against heading (5, over [0, π/2]) and
        against v0 (4), dt from 4 to 1 ms at φ = 0, 1 s each, dt 1 ms, 12 option sets.
        Quick: six option sets, headings 0 and π/4, 0.6 s each."""
        size = QUICK if quick else FULL
        return block.report_plan(
            size,
            ENERGY_NOTE,
            figure_case=DIAGONAL_CASE,
            sweeps=_sweeps(size),
            time_series=TIME_SERIES,
            convergence_cases=(ALONG_X_CASE,),
            notes=NOTES,
        )
