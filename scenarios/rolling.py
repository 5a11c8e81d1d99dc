"""A ball or cylinder rolling or slipping on an incline (docs/physics.md §11).

A round body of radius r, mass m and moment of inertia κ m r² lies on a level plane under
tilted gravity g(sin α, 0, −cos α) (as the incline's block: +x down the slope), from speed
v0 down the slope and spin ω0 about +y (ω r = v is rolling). The exact motion
(:func:`mechval.analytic.rolling.rolling_motion`) slips under kinetic friction until
v = ω r at t*, then rolls at g sin α/(1 + κ) where μ >= tan α κ/(1 + κ), else slips at
g (sin α − μ cos α).

Models: MuJoCo, a sphere geom on a free joint with its inertia set from κ, on a plane
(condim 3, or 6 with zero torsional and rolling coefficients: the ``condim`` parameter);
Bullet, a free sphere (:func:`~mechval.engines.bullet_engine.free_body`) with that inertia
on a plane; pymunk, a circle of moment κ m r² on a segment (exact for the planar motion);
textbook, the piecewise ODE in (x, θ) with kinetic friction against the slip and the
rolling rule at slip 0 exactly.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..analytic import rolling as exact
from ..engines import contact
from ..engines.base import stacked
from ..engines.bullet_engine import BulletModel, free_body
from ..engines.mujoco_engine import MujocoModel, NamedRollout
from ..engines.pymunk_engine import PymunkModel
from ..engines.textbook import METHODS, SecondOrderODE
from . import base, block, measure
from .claims import Between, Claim, Ratio, Setup, Slope, Unchanged, Vary
from .plan import Case, ReportPlan, Sweep, TimeSeries

CHANNELS = (
    base.ChannelSpec("x", "m", "distance of the centre down the slope"),
    base.ChannelSpec("v", "m/s", "velocity of the centre down the slope"),
    base.ChannelSpec(
        "omega",
        "rad/s",
        "spin about the axis across the slope, positive rolling down (MuJoCo: the free "
        "joint's angular velocity about y; Bullet: the base's; pymunk: −angular_velocity)",
    ),
    base.ChannelSpec(
        "lift",
        "m",
        "height of the centre above r (negative: a soft contact's penetration)",
        absent="the textbook ODE is in the plane alone",
    ),
)

X, V, OMEGA, LIFT = base.column_indices(CHANNELS, "x", "v", "omega", "lift")

ROLL_SLIP = 0.2
"""m/s: the body rolls if its slip |v − ω r| stays at or below this over the run's second
half. The textbook ODE chatters about slip 0 by up to (μ g cos α (1 + 1/κ) + g sin α) dt,
0.09 m/s at dt = 4 ms (α = 0.3, μ = 0.6, κ = 0.4); a body that cannot roll slips faster by
g (sin α − μ cos α (1 + 1/κ)) every second, 5.9 m/s by half time in the report's case."""


@dataclass(frozen=True)
class RollingParams(base.ScenarioParams):
    """Parameters of the rolling body."""

    angle: float = base.param(
        0.3, "rad", "incline angle α, in [0, π/2)", between=(0.0, math.pi / 2), open_high=True
    )
    friction: float = base.param(0.6, "1", "Coulomb coefficient μ >= 0", nonnegative=True)
    kappa: float = base.param(
        0.4, "1", "κ = I/(m r²), in (0, 1]: 0.4 a solid sphere, 1 a hoop", positive=True
    )
    speed: float = base.param(0.0, "m/s", "initial speed v0 down the slope")
    spin: float = base.param(0.0, "rad/s", "initial spin ω0 (ω0 r = v0 is rolling)")
    radius: float = base.param(0.1, "m", "radius r (> 0)", positive=True)
    mass: float = base.param(1.0, "kg", "mass m (> 0)", positive=True)
    g: float = block.g_param()
    condim: int = base.param(
        3,
        "1",
        "MuJoCo's contact dimension: 3 (sliding friction) or 6 (also torsional and rolling "
        "friction, their coefficients 0); the other engines ignore it",
        integer=True,
    )

    def validate(self) -> None:
        self.require_between("kappa", self.kappa, 0.0, 1.0)
        if self.condim not in (3, 6):
            raise ValueError(f"parameter condim must be 3 or 6, got {self.condim!r}")


def _gravity(p: RollingParams) -> tuple[float, float, float]:
    return contact.incline_gravity(p.angle, p.g)


def _inertia(p: RollingParams) -> float:
    return p.kappa * p.mass * p.radius**2


def build_mujoco(params: RollingParams, options) -> MujocoModel:
    """A sphere on a free joint over a plane, its inertia κ m r² about every axis."""
    gx, gy, gz = _gravity(params)
    r, inertia = params.radius, _inertia(params)
    mu = params.friction
    condim = params.condim if mu > 0 else 1  # MuJoCo floors a zero friction at mjMINMU
    solref = contact.mujoco_restitution_solref(
        0.0, timeconst=options["contact_timeconst"], stiffness=options["contact_stiffness"]
    )
    diagonal = " ".join([repr(inertia)] * 3)
    geom = f'friction="{mu!r} 0 0" condim="{condim}" solref="{solref[0]!r} {solref[1]!r}"'
    xml = f"""
<mujoco model="rolling">
  <option gravity="{gx!r} {gy!r} {gz!r}"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" {geom}/>
    <body name="ball" pos="0 0 {r!r}">
      <freejoint name="free"/>
      <inertial pos="0 0 0" mass="{params.mass!r}" diaginertia="{diagonal}"/>
      <geom name="ball" type="sphere" size="{r!r}" mass="0" {geom}/>
    </body>
  </worldbody>
</mujoco>"""

    def initialise(model, data):
        data.qvel[0], data.qvel[4] = params.speed, params.spin

    def read_rollout(model, states, sensordata, values):
        view = NamedRollout(model, states, sensordata)
        position, velocity = view.qpos["free"], view.qvel["free"]
        values[:, X], values[:, V] = position[:, 0], velocity[:, 0]
        # The angular velocity is in the body's frame; turning about y alone keeps its y.
        values[:, OMEGA], values[:, LIFT] = velocity[:, 4], position[:, 2] - r

    return MujocoModel(xml=xml, initialise=initialise, read_rollout=read_rollout)


def build_bullet(p, client, params: RollingParams, options) -> BulletModel:
    """A free sphere (floating-base multibody, or maximal coordinates) on a static plane;
    a free body has no joints to reduce, so ``reduced`` is the floating base."""
    p.setGravity(*_gravity(params), physicsClientId=client)
    moving, fixed = contact.product_pair(params.friction)
    plane = p.createMultiBody(
        0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client), physicsClientId=client
    )
    shape = p.createCollisionShape(p.GEOM_SPHERE, radius=params.radius, physicsClientId=client)
    body = free_body(
        p,
        client,
        mass=params.mass,
        position=(0.0, 0.0, params.radius),
        maximal=options["coordinates"] == "maximal",
        shape=shape,
        inertia=(_inertia(params),) * 3,
    )
    p.resetBaseVelocity(
        body, [params.speed, 0.0, 0.0], [0.0, params.spin, 0.0], physicsClientId=client
    )
    p.changeDynamics(body, -1, lateralFriction=moving, physicsClientId=client)
    p.changeDynamics(plane, -1, lateralFriction=fixed, physicsClientId=client)
    threshold = options["contact_processing_threshold"]
    if threshold is not None:
        for each in (body, plane):
            p.changeDynamics(each, -1, contactProcessingThreshold=threshold, physicsClientId=client)

    def sample():
        position = p.getBasePositionAndOrientation(body, physicsClientId=client)[0]
        return position, p.getBaseVelocity(body, physicsClientId=client)

    def derive(samples, force_samples, dt, values):
        position = stacked([where for where, _ in samples], 3)
        linear = stacked([velocity[0] for _, velocity in samples], 3)
        angular = stacked([velocity[1] for _, velocity in samples], 3)
        values[:, X], values[:, V], values[:, OMEGA] = position[:, 0], linear[:, 0], angular[:, 1]
        values[:, LIFT] = position[:, 2] - params.radius

    return BulletModel(sample, lambda: None, derive)


def build_pymunk(pymunk, space, params: RollingParams, options) -> PymunkModel:
    """A circle of moment κ m r² on a long static segment, in the slope's vertical plane
    (pymunk's x–y, y up); rolling down +x turns it clockwise, so ω = −angular_velocity."""
    gx, _, gz = _gravity(params)
    space.gravity = (gx, gz)
    moving, fixed = contact.product_pair(params.friction)
    body = pymunk.Body(params.mass, _inertia(params))
    body.position = (0.0, params.radius)
    body.velocity = (params.speed, 0.0)
    body.angular_velocity = -params.spin
    ball = pymunk.Circle(body, params.radius)
    ball.friction = moving
    half = block.PLANE_HALF_LENGTH
    ground = pymunk.Segment(space.static_body, (-half, 0.0), (half, 0.0), 0.0)
    ground.friction = fixed
    space.add(body, ball, ground)

    def sample():
        return body.position, body.velocity, body.angular_velocity

    def derive(samples, force_samples, dt, values):
        position = stacked([where for where, _, _ in samples], 2)
        velocity = stacked([speed for _, speed, _ in samples], 2)
        values[:, X], values[:, V] = position[:, 0], velocity[:, 0]
        values[:, OMEGA] = [-spin for _, _, spin in samples]
        values[:, LIFT] = position[:, 1] - params.radius

    return PymunkModel(sample, lambda: None, derive)


def build_textbook(params: RollingParams, options) -> SecondOrderODE:
    """ẍ and θ̈ from kinetic friction against the slip s = ẋ − θ̇ r, and at s = 0 exactly
    the rolling rule: the right-hand side jumps at s = 0, which a step almost never lands
    on, so a rolling body chatters about it by a step's change of slip."""
    rhs = exact.rolling_ode(params.angle, params.friction, params.kappa, params.radius, g=params.g)

    def acceleration(q, v):
        _, a, alpha = rhs(0.0, (q[0], v[0], v[1]), v[0] - v[1] * params.radius)
        return np.array([a, alpha])

    def channels(q, v, values):
        values[:, X], values[:, V], values[:, OMEGA] = q[:, 0], v[:, 0], v[:, 1]
        values[:, LIFT] = math.nan

    return SecondOrderODE(
        q0=np.zeros(2),
        v0=np.array([params.speed, params.spin]),
        acceleration=acceleration,
        channels=channels,
    )


# --- observables ------------------------------------------------------------------------


def motion(params: RollingParams, times) -> exact.RollingMotion:
    """The exact motion at ``times``."""
    return exact.rolling_motion(
        times,
        params.angle,
        params.friction,
        params.kappa,
        params.radius,
        params.speed,
        params.spin,
        mass=params.mass,
        g=params.g,
    )


def _slip(run: base.Measurement) -> np.ndarray:
    return run.trajectory["v"] - run.trajectory["omega"] * run.params.radius


def _late(run: base.Measurement) -> tuple[np.ndarray, exact.RollingMotion | None]:
    """The second half's rows, and the exact motion where its last phase covers them."""
    times = run.trajectory.times
    reference = run.reference(times[-1])
    settled = reference.roll_time <= 0.5 * times[-1] or math.isinf(reference.roll_time)
    return times >= 0.5 * times[-1], reference if settled else None


def _acceleration(run: base.Measurement) -> base.Comparison:
    late, reference = _late(run)
    if reference is None or reference.second.acceleration == 0:
        return base.Comparison.unavailable(
            "the exact body is still slipping at half time, or does not accelerate"
        )
    line = measure.fit_line(run.trajectory.times[late], run.trajectory["v"][late])
    return measure.relative(
        line.slope,
        reference.second.acceleration,
        note=f"slope of v over the second half; largest residual {line.residual:.3g} m/s",
    )


def _rolls(run: base.Measurement) -> base.Comparison:
    late, reference = _late(run)
    if reference is None:
        return base.Comparison.unavailable("the exact body is still slipping at half time")
    largest = float(np.max(np.abs(_slip(run)[late])))
    return measure.flag(
        float(largest <= ROLL_SLIP),
        float(reference.second.rolling),
        note=f"largest |v − ω r| over the second half {largest:.3g} m/s (rolls at or below "
        f"{ROLL_SLIP:g} m/s)",
    )


def _slip_speed(run: base.Measurement) -> base.Comparison:
    late, reference = _late(run)
    if reference is None or not reference.second.rolling:
        return base.Comparison.unavailable("the exact body does not roll over the second half")
    return measure.deviation(run.trajectory.times[late], np.abs(_slip(run)[late]))


def _transition(run: base.Measurement):
    """Lines fitted to the slip and to v over the first slip, from 90 % to 10 % of its
    start, and the exact motion; None where the exact body does not slip and then roll
    by half time."""
    times = run.trajectory.times
    reference = run.reference(times[-1])
    if not 0.0 < reference.roll_time <= 0.5 * times[-1]:
        return None
    slip = _slip(run)
    small = np.nonzero(np.abs(slip) <= 0.1 * abs(slip[0]))[0]
    rows = np.arange(int(small[0]) if small.size else len(slip))
    rows = rows[np.abs(slip[rows]) <= 0.9 * abs(slip[0])]
    if len(rows) < 2:
        return None
    line = measure.fit_line(times[rows], slip[rows])
    speed = measure.fit_line(times[rows], run.trajectory["v"][rows])
    return line, speed, -line.intercept / line.slope, reference


NO_TRANSITION = "the exact body does not slip and then roll by half time"


def _roll_time(run: base.Measurement) -> base.Comparison:
    fitted = _transition(run)
    if fitted is None:
        return base.Comparison.unavailable(NO_TRANSITION)
    line, _, t_star, reference = fitted
    return measure.relative(
        t_star,
        reference.roll_time,
        note="zero of a line fitted to the slip from 90 % to 10 % of its start; largest "
        f"residual {line.residual:.3g} m/s",
    )


def _roll_speed(run: base.Measurement) -> base.Comparison:
    fitted = _transition(run)
    if fitted is None:
        return base.Comparison.unavailable(NO_TRANSITION)
    _, speed, t_star, reference = fitted
    return measure.relative(
        speed.intercept + speed.slope * t_star,
        reference.roll_speed,
        note="the line fitted to v over the slip's window, at the measured t*",
    )


def _energy(p: RollingParams, v, omega, x) -> np.ndarray:
    kinetic = 0.5 * v**2 + 0.5 * p.kappa * (p.radius * omega) ** 2
    return p.mass * (kinetic - p.g * math.sin(p.angle) * x)


def energy_scale(p: RollingParams) -> float:
    """E_s: the initial kinetic energy of translation and spin, plus m g r (the scale of a
    body at rest), J."""
    return (
        0.5 * p.mass * (p.speed**2 + p.kappa * (p.radius * p.spin) ** 2) + p.mass * p.g * p.radius
    )


def _energy_balance(run: base.Measurement) -> base.Comparison:
    p, trajectory = run.params, run.trajectory
    reference = run.reference(trajectory.times)
    energy = _energy(p, trajectory["v"], trajectory["omega"], trajectory["x"])
    start = _energy(p, p.speed, p.spin, 0.0)
    balance = np.abs(energy - (start - reference.dissipated)) / energy_scale(p)
    return measure.deviation(trajectory.times, balance, note="|E(t) − (E0 − exact heat(t))| / E_s")


OBSERVABLES = (
    base.ObservableSpec(
        "acceleration",
        "m/s²",
        "slope of a line fitted to v over the run's second half, where the exact body is "
        "in its last phase there: g sin α/(1 + κ) rolling, g (sin α − μ cos α) slipping",
        _acceleration,
        requires=("v",),
        convergence_floor=1e-12,
    ),
    base.ObservableSpec(
        "rolls",
        "1",
        f"1 if |v − ω r| stays at or below {ROLL_SLIP:g} m/s over the run's second half, "
        "else 0; exact: 1 iff it rolls there (μ >= tan α κ/(1 + κ))",
        _rolls,
        kind=base.Kind.FLAG,
        requires=("v", "omega"),
    ),
    base.ObservableSpec(
        "slip_speed",
        "m/s",
        "largest |v − ω r| over the run's second half where the exact body rolls there; exact 0",
        _slip_speed,
        kind=base.Kind.DEVIATION,
        requires=("v", "omega"),
    ),
    base.ObservableSpec(
        "roll_time",
        "s",
        "t*, where a line fitted to the slip v − ω r from 90 % to 10 % of its start "
        "crosses 0, against the exact t*",
        _roll_time,
        requires=("v", "omega"),
        convergence_floor=1e-12,
    ),
    base.ObservableSpec(
        "roll_speed",
        "m/s",
        "v*, the line fitted to v over the same rows at the measured t*, against the exact v(t*)",
        _roll_speed,
        requires=("v", "omega"),
        convergence_floor=1e-12,
    ),
    base.ObservableSpec(
        "energy_balance",
        "1",
        "largest |E(t) − (E0 − Q(t))| / E_s over the run, E = ½ m v² + ½ κ m r² ω² − "
        "m g sin α x and Q(t) the exact motion's heat μ m g cos α ∫|v − ω r| dt",
        _energy_balance,
        kind=base.Kind.DEVIATION,
        requires=("x", "v", "omega"),
    ),
)


# --- the report's plan --------------------------------------------------------------------


ROLLING = Case("rolls from rest, α = 0.3, μ = 0.6, κ = 0.4", {})
"""The issue's case: a = g sin α/1.4 = 2.071 m/s², μ is 6.8 times the 0.0883 it needs."""
LEVEL_SLIDE = Case(
    "slides on the level at 2 m/s without spin, μ = 0.3",
    {"angle": 0.0, "friction": 0.3, "speed": 2.0},
)
"""t* = v0/((1 + 1/κ) μ g) = 0.1942 s, v* = v0/(1 + κ) = 1.4286 m/s."""
BACKSPIN = Case(
    "hoop thrown on the level at 2 m/s with backspin ω0 r = −1 m/s, μ = 0.3",
    {"angle": 0.0, "friction": 0.3, "kappa": 1.0, "speed": 2.0, "spin": -10.0},
)
"""t* = 3/(2 μ g) = 0.5097 s, v* = (v0 + κ ω0 r)/(1 + κ) = 0.5 m/s."""
SLIPS = Case("slips on a steep incline, α = 1.2, μ = 0.1", {"angle": 1.2, "friction": 0.1})
"""μ needs 0.735 to roll: a = g (sin α − μ cos α) = 8.788 m/s²."""
INCLINE_SLIDE = Case("thrown down α = 0.3 at 2 m/s without spin", {"speed": 2.0})
"""t* = 2/(μ g cos α (1 + 1/κ) − g sin α) = 0.1192 s, then rolls at 2.071 m/s²."""

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"cone": "elliptic"}),
    ("mujoco", {"cone": "elliptic", "impratio": 10}),
    ("mujoco", {"noslip_iterations": 10}),
    ("mujoco", {"cone": "elliptic", "noslip_iterations": 10}),
    ("mujoco", {"contact_timeconst": 0.005}),
    ("bullet", {}),
    ("bullet", {"coordinates": "maximal"}),
    ("pymunk", {}),
    ("pymunk", {"iterations": 50}),
    *block.TEXTBOOK_OPTION_SETS,
)
"""Default profiles first; MuJoCo's cones, impratio, no-slip on each cone and a stiffer
contact (a quarter of the time constant); Bullet's maximal-coordinate body; pymunk's
iterations; the textbook methods."""

QUICK_OPTION_SETS = (
    ("mujoco", {}),
    ("bullet", {}),
    ("pymunk", {}),
    ("textbook", {}),
)

DURATION = 1.2
"""s: the backspin case rolls from 0.51 s, inside the first half."""


SWEEP_FRICTION = 0.3
"""μ of the acceleration sweep: a solid sphere rolls up to atan(μ (1 + κ)/κ) = 0.8098 rad."""


def _exact_acceleration(params: RollingParams) -> float:
    return motion(params, 0.0).second.acceleration


def _sweeps(quick: bool) -> tuple[Sweep, ...]:
    angles = (0.3, 1.1) if quick else (0.2, 0.4, 0.6, 0.75, 0.9, 1.1, 1.3)
    return (
        Sweep(
            "acceleration",
            "angle",
            angles,
            title="Acceleration against incline angle",
            caption=(
                f"From rest, μ = {SWEEP_FRICTION:g}, κ = 0.4: the sphere rolls at "
                "g sin α/(1 + κ) up to tan α = μ (1 + κ)/κ (0.81 rad), beyond it slips at "
                "g (sin α − μ cos α): a kink where friction stops holding the contact."
            ),
            base={"friction": SWEEP_FRICTION},
            exact=_exact_acceleration,
            option_sets=QUICK_OPTION_SETS,
        ),
    )


TIME_SERIES = (
    TimeSeries(
        "v",
        "Velocity of a sphere thrown down the slope without spin",
        (
            "Thrown down α = 0.3 at 2 m/s with no spin: kinetic friction slows it at "
            "g (sin α − μ cos α) while it spins up, until v = ω r at t* = 0.119 s; from "
            "there it rolls, gaining g sin α/(1 + κ)."
        ),
        exact=lambda params, times: motion(params, times).v,
    ),
)


def _plan(quick: bool) -> ReportPlan:
    full = (ROLLING, LEVEL_SLIDE, BACKSPIN, SLIPS, INCLINE_SLIDE)
    return ReportPlan(
        option_sets=QUICK_OPTION_SETS if quick else OPTION_SETS,
        dt=1e-3,
        duration=0.6 if quick else DURATION,
        cases=(ROLLING, LEVEL_SLIDE) if quick else full,
        figure_case=INCLINE_SLIDE,
        sweeps=_sweeps(quick),
        time_series=TIME_SERIES,
        dts=(2e-3, 1e-3) if quick else (4e-3, 2e-3, 1e-3),
        convergence_cases=(LEVEL_SLIDE,),
        energy_figure=False,
        energy_note=(
            "friction turns μ m g cos α |v − ω r| of power into heat while the body slips, "
            "so E(t) − E0 is the physical loss: energy_balance measures E against E0 less "
            "the exact heat"
        ),
        notes=NOTES,
    )


NOTES = (
    "Gravity is tilted over a level plane (+x down the slope), as in the incline "
    "scenario. One μ for static and kinetic friction, set by each engine's own rule: "
    "MuJoCo takes the max of the two geoms' (both carry μ), Bullet and pymunk the "
    "product (the plane carries 1).",
    "MuJoCo's ball is a sphere geom on a free joint with its inertia κ m r² given, "
    "condim 3 unless the condim parameter says 6. Its contact is soft: the ball sinks "
    "by δ (0.1 mm on the pyramid, 0.36 mm on the elliptic cone at the default time "
    "constant 0.02 s) and rolls about the contact point midway through the "
    "penetration, so its acceleration falls short by about κ δ/((1 + κ) r) (claim "
    "mujoco-rolls-at-depth), which a stiffer contact shrinks. Landing on that soft "
    "contact, the ball rebounds and hops, sliding without friction in the air: a "
    "stiffer contact hops higher, and its t* is further off (claim mujoco-slide-hops). "
    "Bullet's ball is a free sphere (the floating-base "
    "multibody: a free body has no joints to reduce; or the maximal-coordinate body), "
    "pymunk's a circle in the slope's plane: their velocity-level Coulomb law rolls "
    "without slip and slips at μ N, exact to rounding. Bullet finds no contact in its "
    "first step, so its ball falls free for one step (the first row's energy balance).",
    f"A body rolls when its slip |v − ω r| stays at or below {ROLL_SLIP:g} m/s over the "
    "second half. The textbook ODE's friction jumps at slip 0, which a step almost "
    "never lands on: a rolling body chatters about it by a step's change of slip, "
    "first order in dt, and its fitted acceleration carries the sawtooth (no band).",
)


# --- bands: predictions of each engine's error (mechval.scenarios.bands) -----------------

_band = functools.partial(block.band, "rolling")


def chatter(r) -> float:
    """The textbook ODE's chatter about slip 0, m/s: a step's largest change of slip,
    (μ g cos α (1 + 1/κ) + g sin α) dt (kinetic friction flips each time the slip does)."""
    p = r.p
    grip = p.friction * p.g * math.cos(p.angle) * (1.0 + 1.0 / p.kappa)
    return (grip + p.g * math.sin(p.angle)) * r.dt


def position_lag(r) -> float:
    """The energy balance of Bullet's and pymunk's ball, over E_s: the larger of its first
    step's missing heat μ m g cos α |s0| dt (the ball starts touching the plane, and
    neither engine applies friction in the step that finds the contact) and its position's
    lead on a slope, m g sin α ½ dt |v(t) − v0| (velocities exact at every sample, the
    position stepped x += v dt with the step's new velocity)."""
    p = r.p
    times = np.linspace(0.0, r.duration, 241)
    lead = 0.5 * r.dt * float(np.max(np.abs(motion(p, times).v - p.speed)))
    gravity = p.mass * p.g * math.sin(p.angle) * lead
    first = p.friction * p.mass * p.g * math.cos(p.angle) * abs(p.speed - p.spin * p.radius)
    return max(gravity, first * r.dt) / energy_scale(p)


BANDS = (
    *(
        _band(
            "rolls",
            engine,
            "whether the body rolls is μ >= tan α κ/(1 + κ); every case of the report is a "
            "factor 6.8 or more from that threshold, far beyond what any integrator or contact "
            "error of these engines can move",
            lambda r: 0.0,
            "0: the flag must match",
        )
        for engine in ("mujoco", "bullet", "pymunk", "textbook")
    ),
    _band(
        "slip_speed",
        "textbook",
        "the piecewise ODE's friction flips with the sign of the slip, which no step lands on "
        "at 0: a rolling body chatters about slip 0 by up to one step's change of slip (RK4's "
        "stages, of both signs, partly cancel: a smaller share of it)",
        chatter,
        "(μ g cos α (1 + 1/κ) + g sin α) dt",
        claim="textbook-chatter-first-order",
    ),
    *(
        _band(
            "energy_balance",
            engine,
            "the velocity-level Coulomb law gives the exact velocities at every sample but "
            "the first step's, which finds the contact and applies no friction (one step's "
            "heat missing); the position steps x += v dt with the step's new velocity, so "
            "it leads the exact one by ½ dt (v − v0), which gravity's work reads on a slope",
            position_lag,
            "max(μ m g cos α |v0 − ω0 r| dt, m g sin α ½ dt max|v(t) − v0|) / E_s",
            claim=f"first-step-free-{engine}",
        )
        for engine in ("bullet", "pymunk")
    ),
)
"""Bullet's, pymunk's and the textbook's accelerations, roll times and roll speeds are exact
to rounding (claims hard-contacts-exact-*, textbook-transition-exact): no band, their
errors are within 100 times the rounding of the fits. MuJoCo's acceleration error is its
contact's depth (claim mujoco-rolls-at-depth), which no band here predicts from the options
alone; its slip speed, roll time and the energy balances have no band."""


# --- claims: each explanation of the page, with the runs that check it -----------------


def _setup(engine: str, params: Mapping[str, float] | None = None, **options) -> Setup:
    """A claim's run: ``engine`` at dt = 1 ms for the report's 1.2 s, under ``options``."""
    return Setup(engine, 1e-3, duration=DURATION, params=dict(params or {}), options=options)


def depth_error(p: RollingParams, depth: float) -> float:
    """The signed relative acceleration error of a body that rolls about a point depth/2
    inside its surface (MuJoCo's contact point, midway through the penetration):
    (1 + κ)/(1 + κ (r/(r − depth/2))²) − 1."""
    ratio = p.radius / (p.radius - 0.5 * depth)
    return (1.0 + p.kappa) / (1.0 + p.kappa * ratio**2) - 1.0


def _rolls_at_depth(records) -> tuple[bool, str]:
    """MuJoCo's signed acceleration error is :func:`depth_error` of the mean penetration
    over the second half, to 5 %."""
    holds, lines = True, []
    for record in records:
        p, trajectory = record.spec.validated_params(), record.trajectory
        late = trajectory.times >= 0.5 * trajectory.times[-1]
        depth = -float(np.mean(trajectory["lift"][late]))
        comparison = record.observables["acceleration"]
        signed = (comparison.measured - comparison.reference) / comparison.reference
        model = depth_error(p, depth)
        holds &= abs(signed / model - 1.0) < 0.05
        lines.append(f"depth {depth:.4g} m: error {signed:.4g}, depth model {model:.4g}")
    return holds, "; ".join(lines)


def _first_step_free(records) -> tuple[bool, str]:
    """On the level, v is unchanged by the first step and on the exact line from the third
    sample on (the next steps' impulses make up the first's), to 1200 steps' rounding."""
    (record,) = records
    p, trajectory = record.spec.validated_params(), record.trajectory
    v, times = trajectory["v"], trajectory.times
    first = abs(v[1] - v[0])
    after = float(np.max(np.abs(v[3:] - motion(p, times[3:]).v)))
    missing = p.friction * p.g * record.spec.dt
    return first < 1e-12 and after < 1e-10, (
        f"|v(dt) − v0| = {first:.3g} m/s (friction would take {missing:.3g}); largest "
        f"|v − v_exact| from the third sample on {after:.3g} m/s"
    )


def _hops(records) -> tuple[bool, str]:
    """Thrown down the slope, MuJoCo's ball leaves the plane (lift > 0) at the start, and
    the stiffer contact's higher hop comes with the larger t* error."""
    hops, errors = [], []
    for record in records:
        hops.append(float(np.max(record.trajectory["lift"])))
        errors.append(record.observables["roll_time"].rel_error)
    holds = min(hops) > 0 and hops[-1] > hops[0] and errors[-1] > errors[0]
    return holds, "; ".join(
        f"hop {h:.3g} m, t* error {e:.3g}" for h, e in zip(hops, errors, strict=True)
    )


def _exact_claims() -> tuple[Claim, ...]:
    """Bullet's and pymunk's velocity-level Coulomb law and the textbook's exact line."""
    rows = (
        ("acceleration", ROLLING.params),
        ("slip_speed", ROLLING.params),
        ("roll_time", LEVEL_SLIDE.params),
        ("roll_speed", BACKSPIN.params),
    )
    return tuple(
        Claim(
            f"hard-contacts-exact-{engine}-{observable}",
            f"{engine}'s friction impulse solves for the step's end velocity within μ N dt: "
            f"it rolls without slip and slips at μ N, so its {observable} is exact to rounding",
            _setup(engine, params),
            Vary("dt", (2e-3, 1e-3)),
            observable,
            Between(0.0, 1e-12),
        )
        for engine in ("bullet", "pymunk")
        for observable, params in rows
    )


CLAIMS = (
    Claim(
        "mujoco-rolls-at-depth",
        "MuJoCo's soft contact lets the ball sink by δ and puts the contact point midway "
        "through the penetration, so it rolls on a radius r − δ/2: its acceleration falls "
        "short by (1 + κ)/(1 + κ (r/(r − δ/2))²) − 1 ≈ −κ δ/((1 + κ) r), on either cone",
        _setup("mujoco"),
        Vary("option:cone", ("pyramidal", "elliptic")),
        judge=_rolls_at_depth,
        keep_trajectory=True,
    ),
    Claim(
        "mujoco-depth-not-solver",
        "MuJoCo's rolling acceleration error is its contact's, not its solver stopping "
        "early: at solver tolerance 0 it is the same to 1e-6",
        _setup("mujoco"),
        Vary("option:tolerance", (1e-8, 0.0)),
        "acceleration",
        Unchanged(1e-6),
    ),
    Claim(
        "mujoco-condim-6-halves-the-error",
        "condim 6 (torsional and rolling friction rows, their coefficients 0) changes "
        "MuJoCo's rolling: its acceleration error is about half condim 3's",
        _setup("mujoco"),
        Vary("param:condim", (3, 6)),
        "acceleration",
        Ratio(0.3, 0.6),
    ),
    Claim(
        "mujoco-slide-hops",
        "a ball that lands on MuJoCo's soft contact (it starts touching the plane and "
        "sinks into it) rebounds and hops; in the air friction stops, so the slip lasts "
        "longer: the stiffer contact hops higher and its t* is further off",
        _setup("mujoco", INCLINE_SLIDE.params),
        Vary("option:contact_timeconst", (0.02, 0.005)),
        judge=_hops,
        keep_trajectory=True,
    ),
    Claim(
        "mujoco-stiffer-contact-rolls-truer",
        "MuJoCo's depth, and with it the rolling acceleration's error, shrinks as the "
        "contact's time constant squared: a quarter of the time constant, about a "
        "sixteenth of the error",
        _setup("mujoco"),
        Vary("option:contact_timeconst", (0.02, 0.005)),
        "acceleration",
        Ratio(0.04, 0.1),
    ),
    *_exact_claims(),
    Claim(
        "textbook-transition-exact",
        "each textbook method integrates the slip's constant rate exactly up to t*: the "
        "roll time, from a line through the slip before it, is exact to rounding",
        _setup("textbook", LEVEL_SLIDE.params),
        Vary("option:method", METHODS),
        "roll_time",
        Between(0.0, 1e-12),
    ),
    Claim(
        "textbook-chatter-first-order",
        "a rolling textbook body chatters about slip 0 by a step's change of slip: its slip "
        "speed is first order in dt",
        _setup("textbook", ROLLING.params),
        Vary("dt", (4e-3, 2e-3, 1e-3)),
        "slip_speed",
        Slope(1.0, 0.2),
    ),
    *(
        Claim(
            f"first-step-free-{engine}",
            f"{engine} applies no friction in its first step (the ball starts touching the "
            "plane: that step finds the contact) and makes it up in the next, so its "
            "energy balance misses one step's heat, μ m g cos α |v0 − ω0 r| dt",
            _setup(engine, LEVEL_SLIDE.params),
            judge=_first_step_free,
            keep_trajectory=True,
        )
        for engine in ("bullet", "pymunk")
    ),
    *(
        Claim(
            f"energy-lag-{engine}",
            f"{engine}'s energy balance on the slope is its position's lag behind its exact "
            "velocities, ½ dt (v − v0) (x += v dt with the step's new v), which gravity's "
            "work m g sin α x reads: first order in dt",
            _setup(engine, ROLLING.params),
            Vary("dt", (4e-3, 2e-3, 1e-3)),
            "energy_balance",
            Slope(1.0, 0.1),
        )
        for engine in ("bullet", "pymunk")
    ),
)


class Rolling(base.Scenario):
    """A ball or cylinder on an incline: rolls iff μ >= tan α κ/(1 + κ), else slips."""

    name = "rolling"
    bands = BANDS
    claims = CLAIMS
    version = "1"
    summary = (
        "ball or cylinder on an incline: rolls at g sin α/(1 + κ) iff μ >= tan α κ/(1 + κ), "
        "slips to rolling at t* (§11)"
    )
    params_type = RollingParams
    default_duration = DURATION
    channels = CHANNELS
    observables = OBSERVABLES
    builders = base.Builders(
        mujoco=build_mujoco, bullet=build_bullet, pymunk=build_pymunk, textbook=build_textbook
    )
    conformance_params = {"speed": 1.0, "spin": 3.0}

    def reference(self, params: RollingParams, model_info: Mapping[str, float]):
        """The exact motion as a function of time."""
        return functools.partial(motion, params)

    def initial_channels(self, params: RollingParams) -> Mapping[str, float]:
        return {"x": 0.0, "v": params.speed, "omega": params.spin, "lift": 0.0}

    def energy(self, params: RollingParams, trajectory: base.Trajectory) -> np.ndarray:
        """Kinetic energy of translation and spin less the work gravity did, J."""
        return _energy(params, trajectory["v"], trajectory["omega"], trajectory["x"])

    def energy_scale(self, params: RollingParams) -> float:
        return energy_scale(params)

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: five cases (rolling, slipping, three slides to rolling), 1.2 s at dt 1 ms,
        the level slide in dt from 4 to 1 ms, 13 option sets. Quick: two cases, the
        default profiles, 0.6 s."""
        return _plan(quick)
