"""A block released on an incline under Coulomb friction (docs/physics.md §2).

A flat box lies on a level plane under tilted gravity g(sin α, 0, −cos α) (ENGINE_NOTES:
the same physics as a tilted plane, with exact contact geometry), so +x points down the
slope and s is the box's x. From speed v0 down the slope (negative: thrown up it) the
exact motion runs through sliding up, stopping, sticking or sliding down
(:func:`mechval.analytic.friction.incline_motion`), static and dynamic coefficient both μ.

Models: MuJoCo, a box geom on a free joint (what users build; up to four contact points,
each with its own friction pyramid); Bullet, a box on three prismatic links (reduced
coordinates: no rotation) or a free box (floating-base multibody, or pybullet's
maximal-coordinate body); pymunk, a box polygon on a segment, in the x–y plane; textbook,
s̈ = g sin α − μ g cos α sign(ṡ) with the stick rule at ṡ = 0 exactly. The box builders
here serve the level slide too (:mod:`mechval.scenarios.slide`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from mechval.analytic import friction as exact
from mechval.engines import contact
from mechval.engines.base import stacked
from mechval.engines.bullet_engine import BulletModel, free_multibody, normal_force
from mechval.engines.mujoco_engine import MujocoModel
from mechval.engines.pymunk_engine import PymunkModel
from mechval.engines.textbook import METHODS, SecondOrderODE
from mechval.scenarios import measure
from mechval.scenarios.bands import Band
from mechval.scenarios.base import (
    ChannelSpec,
    Comparison,
    Kind,
    Measurement,
    ObservableSpec,
    Scenario,
    ScenarioParams,
    Trajectory,
    param,
)
from mechval.scenarios.claims import (
    Between,
    Claim,
    Nuisance,
    Ratio,
    Setup,
    Slope,
    Unchanged,
    Vary,
)
from mechval.scenarios.plan import Case, ReportPlan, Sweep, TimeSeries

HALF_WIDTH = 0.1
"""Default half width of the box, m (the ``half_width`` parameter of both friction
scenarios): the box is flat, half extents (w, w, w/2), 10 cm high and 20 cm square, so that
a rigid one would tip only for μ > 2 (the friction at its base against its weight's lever).
The exact block is a point: the size is a modelling choice, declared a nuisance."""


def half_extents(half_width: float) -> tuple[float, float, float]:
    """The box's half extents (w, w, w/2), m."""
    return (half_width, half_width, 0.5 * half_width)


PLANE_HALF_LENGTH = 1000.0
"""Half length of pymunk's ground segment, m: far beyond any run's travel."""

# --- the box on a level plane, in each engine ---------------------------------------------


@dataclass(frozen=True)
class Block:
    """A box resting on a level plane (normal +z) from (0, 0), as both friction scenarios
    lay it; ``columns`` says which row index each quantity goes to (the others are not
    read)."""

    gravity: tuple[float, float, float]
    """Gravity in the plane's frame, m/s² (x, y along the plane)."""
    velocity: tuple[float, float]
    """Initial velocity along the plane, m/s."""
    friction: float
    """Coulomb coefficient μ of the box on the plane."""
    mass: float
    """Mass of the box, kg."""
    columns: Mapping[str, int]
    """Row index of each of x, y, vx, vy (the box's centre, m and m/s), lift (the height of
    its centre above where it rests on the rigid plane, m: negative in a soft contact's
    penetration, positive where it rocks or hops), vz (its rate, m/s) and normal_force (the
    plane's normal force on the box, N) that the scenario samples."""
    half_size: tuple[float, float, float] = half_extents(HALF_WIDTH)
    """Half extents of the box, m."""


def block_mujoco(block: Block, options) -> MujocoModel:
    """A box geom on a free joint over a plane; the normal force from a touch sensor whose
    site box encloses the geom, the sum of its contacts' normal forces (mj_contactForce)."""
    hx, hy, hz = block.half_size
    moving, ground = contact.mujoco_sliding_friction_pair(block.friction)
    # A block that must not bounce: restitution 0, the critically damped contact.
    solref = contact.mujoco_restitution_solref(
        0.0, timeconst=options["contact_timeconst"], stiffness=options["contact_stiffness"]
    )
    solref_text = f"{solref[0]!r} {solref[1]!r}"
    gx, gy, gz = block.gravity
    xml = f"""
<mujoco model="block">
  <option gravity="{gx!r} {gy!r} {gz!r}"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" friction="{ground!r} 0.005 0.0001"
          solref="{solref_text}"/>
    <body name="block" pos="0 0 {hz!r}">
      <freejoint/>
      <geom name="box" type="box" size="{hx!r} {hy!r} {hz!r}" mass="{block.mass!r}"
            friction="{moving!r} 0.005 0.0001" solref="{solref_text}"/>
      <site name="touch" type="box" size="{1.1 * hx!r} {1.1 * hy!r} {1.2 * hz!r}"/>
    </body>
  </worldbody>
  <sensor>
    <touch name="normal_force" site="touch"/>
  </sensor>
</mujoco>"""
    columns = dict(block.columns)
    state_columns = [(columns[name], i) for i, name in ((0, "x"), (1, "y")) if name in columns]
    # qvel of a free joint: linear velocity (world frame) first.
    state_columns += [
        (columns[name], 7 + i) for i, name in ((0, "vx"), (1, "vy"), (2, "vz")) if name in columns
    ]
    normal, lift = columns.get("normal_force"), columns.get("lift")

    def initialise(model, data):
        data.qvel[0], data.qvel[1] = block.velocity

    def read_rollout(model, states, sensordata, values):
        # Full-physics state: [time, qpos (7), qvel (6), ...].
        for column, index in state_columns:
            values[:, column] = states[:, 1 + index]
        if lift is not None:
            values[:, lift] = states[:, 3] - hz
        if normal is not None:
            values[:, normal] = sensordata[:, 0]

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
    )


def block_bullet(p, client, block: Block, options) -> BulletModel:
    """A box on a static plane: on three prismatic links x, y, z (``coordinates=reduced``,
    it cannot turn), else a free box (floating-base multibody or maximal-coordinate body).
    The normal force is the sum of ``getContactPoints`` normalForce after the step."""
    p.setGravity(*block.gravity, physicsClientId=client)
    moving, fixed = contact.product_pair(block.friction)
    plane_shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
    ground = p.createMultiBody(0, plane_shape, physicsClientId=client)
    box_shape = p.createCollisionShape(
        p.GEOM_BOX, halfExtents=list(block.half_size), physicsClientId=client
    )
    hz = block.half_size[2]
    vx, vy = block.velocity
    reduced = options["coordinates"] == "reduced"
    if reduced:
        # Massless x and y links carry the massive z link and the box: the joints' values
        # are the box's displacement, their velocities its velocity.
        body = p.createMultiBody(
            baseMass=0,
            basePosition=[0, 0, hz],
            linkMasses=[0, 0, block.mass],
            linkCollisionShapeIndices=[-1, -1, box_shape],
            linkVisualShapeIndices=[-1, -1, -1],
            linkPositions=[[0, 0, 0]] * 3,
            linkOrientations=[[0, 0, 0, 1]] * 3,
            linkInertialFramePositions=[[0, 0, 0]] * 3,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 3,
            linkParentIndices=[0, 1, 2],
            linkJointTypes=[p.JOINT_PRISMATIC] * 3,
            linkJointAxis=[[1, 0, 0], [0, 1, 0], [0, 0, 1]],
            physicsClientId=client,
        )
        box_link = 2
        p.resetJointState(body, 0, 0.0, vx, physicsClientId=client)
        p.resetJointState(body, 1, 0.0, vy, physicsClientId=client)
    else:
        flag = {"useMaximalCoordinates": 1} if options["coordinates"] == "maximal" else {}
        body = p.createMultiBody(
            baseMass=block.mass,
            baseCollisionShapeIndex=box_shape,
            basePosition=[0, 0, hz],
            physicsClientId=client,
            **flag,
        )
        box_link = -1
        p.resetBaseVelocity(body, [vx, vy, 0.0], [0.0, 0.0, 0.0], physicsClientId=client)
    free_multibody(p, client, body)
    p.changeDynamics(body, box_link, lateralFriction=moving, physicsClientId=client)
    p.changeDynamics(ground, -1, lateralFriction=fixed, physicsClientId=client)
    if options["contact_processing_threshold"] is not None:
        for each, link in ((body, box_link), (ground, -1)):
            p.changeDynamics(
                each,
                link,
                contactProcessingThreshold=options["contact_processing_threshold"],
                physicsClientId=client,
            )
    columns = dict(block.columns)
    normal = columns.get("normal_force")

    def sample():
        if reduced:
            return p.getJointStates(body, [0, 1, 2], physicsClientId=client)
        pose = p.getBasePositionAndOrientation(body, physicsClientId=client)
        return pose[0], p.getBaseVelocity(body, physicsClientId=client)[0]

    def sample_forces():
        if normal is None:
            return None
        return p.getContactPoints(body, ground, physicsClientId=client)

    def derive(samples, force_samples, dt, values):
        if reduced:
            x, vx, y, vy, lift, vz = (
                np.array(
                    [
                        [*joint_x[:2], *joint_y[:2], *joint_z[:2]]
                        for joint_x, joint_y, joint_z in samples
                    ]
                )
                .reshape(-1, 6)
                .T
            )
        else:
            x, y, z = stacked([position for position, _ in samples], 3).T
            vx, vy, vz = stacked([velocity for _, velocity in samples], 3).T
            lift = z - hz
        for name, value in (
            ("x", x),
            ("y", y),
            ("vx", vx),
            ("vy", vy),
            ("lift", lift),
            ("vz", vz),
        ):
            if name in columns:
                values[:, columns[name]] = value
        if normal is not None:
            values[:, normal] = [normal_force(points) for points in force_samples]

    return BulletModel(sample, sample_forces, derive)


def block_pymunk(pymunk, space, block: Block, options) -> PymunkModel:
    """A box polygon (it may turn) on a long static segment, in pymunk's x–y plane: the
    plane's x axis only, y up. The normal force is the vertical part of the arbiters'
    ``total_impulse`` over dt (normal and friction impulses together; the ground is level)."""
    gx, _, gz = block.gravity
    space.gravity = (gx, gz)
    hx, _, hz = block.half_size
    moving, fixed = contact.product_pair(block.friction)
    body = pymunk.Body(block.mass, pymunk.moment_for_box(block.mass, (2 * hx, 2 * hz)))
    body.position = (0.0, hz)
    body.velocity = (block.velocity[0], 0.0)
    box = pymunk.Poly.create_box(body, (2 * hx, 2 * hz))
    box.friction = moving
    ground = pymunk.Segment(
        space.static_body, (-PLANE_HALF_LENGTH, 0.0), (PLANE_HALF_LENGTH, 0.0), 0.0
    )
    ground.friction = fixed
    space.add(body, box, ground)
    columns = dict(block.columns)
    normal = columns.get("normal_force")

    def sample():
        return body.position, body.velocity

    def sample_forces():
        if normal is None:
            return None
        impulses = []
        body.each_arbiter(lambda arbiter: impulses.append(abs(arbiter.total_impulse.y)))
        return impulses

    def derive(samples, force_samples, dt, values):
        x, y = stacked([position for position, _ in samples], 2).T
        vx, vz = stacked([velocity for _, velocity in samples], 2).T
        for name, value in (("x", x), ("vx", vx), ("lift", y - hz), ("vz", vz)):
            if name in columns:
                values[:, columns[name]] = value
        if normal is not None:
            values[:, normal] = np.array([sum(impulses) for impulses in force_samples]) / dt

    return PymunkModel(sample, sample_forces, derive)


# --- the incline ------------------------------------------------------------------------

S, V, LIFT, NORMAL, LIFT_RATE = range(5)

STICK_SPEED = 0.05
"""m/s: the block sticks if its speed stays at or below this over the run's second half.
A block sliding 1° past the friction angle (μ = 0.5) gains 0.19 m/s each second; a stuck
one creeps in a soft contact or chatters in a first-order integrator (up to one step's
speed change, g(sin α + μ cos α) dt ≈ 0.011 m/s at dt = 1 ms): 0.05 m/s lies between.
How fast a stuck block creeps is the creep_speed observable's to say."""


@dataclass(frozen=True)
class InclineParams(ScenarioParams):
    """Parameters of the block on an incline."""

    angle: float = param(0.5, "rad", "incline angle α, in [0, π/2)")
    friction: float = param(0.5, "1", "Coulomb coefficient μ >= 0, static = dynamic")
    speed: float = param(0.0, "m/s", "initial speed down the slope (negative: up it)")
    mass: float = param(1.0, "kg", "block mass (> 0)")
    g: float = param(9.81, "m/s²", "gravitational acceleration (> 0)")
    half_width: float = param(
        HALF_WIDTH,
        "m",
        "half width w of the engines' box, half extents (w, w, w/2) (> 0): a modelling "
        "choice, the exact block is a point",
    )

    def __post_init__(self):
        self.require_between("angle", self.angle, 0.0, math.pi / 2, open_high=True)
        self.require_nonnegative("friction", self.friction)
        self.require_positive("mass", self.mass)
        self.require_positive("g", self.g)
        self.require_positive("half_width", self.half_width)


def _block(params: InclineParams) -> Block:
    return Block(
        gravity=contact.incline_gravity(params.angle, params.g),
        velocity=(params.speed, 0.0),
        friction=params.friction,
        mass=params.mass,
        columns={"x": S, "vx": V, "lift": LIFT, "normal_force": NORMAL, "vz": LIFT_RATE},
        half_size=half_extents(params.half_width),
    )


def build_mujoco(params: InclineParams, options) -> MujocoModel:
    """The box on a free joint under tilted gravity."""
    return block_mujoco(_block(params), options)


def build_bullet(p, client, params: InclineParams, options) -> BulletModel:
    """The box under tilted gravity, in the coordinates of ``options["coordinates"]``."""
    return block_bullet(p, client, _block(params), options)


def build_pymunk(pymunk, space, params: InclineParams, options) -> PymunkModel:
    """The box on a segment under tilted gravity, in the slope's vertical plane."""
    return block_pymunk(pymunk, space, _block(params), options)


def build_textbook(params: InclineParams, options) -> SecondOrderODE:
    """s̈ = g sin α − μ g cos α sign(ṡ); at ṡ = 0 exactly it stays at rest where static
    friction can hold it (tan α <= μ), else it starts down at g(sin α − μ cos α). The
    right-hand side jumps at ṡ = 0, which a step almost never lands on: how each method
    chatters or creeps there is what it shows."""
    pull = params.g * math.sin(params.angle)
    grip = params.friction * params.g * math.cos(params.angle)

    def acceleration(q, v):
        if v[0] == 0.0:
            return np.array([max(pull - grip, 0.0)])
        return np.array([pull - math.copysign(grip, v[0])])

    def channels(q, v, values):
        values[:, S] = q[:, 0]
        values[:, V] = v[:, 0]
        values[:, LIFT] = math.nan
        values[:, NORMAL] = math.nan
        values[:, LIFT_RATE] = math.nan

    return SecondOrderODE(
        q0=np.array([0.0]),
        v0=np.array([params.speed]),
        acceleration=acceleration,
        channels=channels,
    )


# --- observables ------------------------------------------------------------------------

LIFT_CHANNEL = ChannelSpec(
    "lift",
    "m",
    "height of the block's centre above where it rests on the rigid plane (negative: a soft "
    "contact's penetration; positive: rocking or hopping)",
    absent="the textbook ODE is in the plane alone",
)
"""Shared with the level slide, as is :data:`LIFT_OBSERVABLE`."""

LIFT_RATE_CHANNEL = ChannelSpec(
    "lift_rate",
    "m/s",
    "vertical velocity of the block's centre, the rate of lift (MuJoCo: the free joint's "
    "linear velocity; Bullet: the z joint's or the base's; pymunk: the body's)",
    absent="the textbook ODE is in the plane alone",
)
"""Shared with the level slide: the vertical momentum the friction estimators take out."""


def hop_free_speed(trajectory: Trajectory, speed: np.ndarray, friction: float) -> np.ndarray:
    """speed + μ v_z: the speed net of what a hop does to sliding friction.

    While the block slides, friction is μ N against its motion, and the momentum balance
    normal to the plane is m dv_z/dt = N − m g_n; so d(speed + μ v_z)/dt = −μ g_n (plus the
    slope's pull) whatever N does, in the air (N = 0) as on the plane. A box that hops
    (MuJoCo's, sliding fast) reads its vertical momentum at a window's ends in any fit of
    its speed alone; this sum does not. Where the model has no vertical motion (the
    textbook ODE) it is the speed."""
    if not trajectory.has("lift_rate"):
        return speed
    return speed + friction * trajectory["lift_rate"]


def incline_motion(params: InclineParams, times) -> exact.InclineMotion:
    """The exact motion at ``times`` (static = dynamic coefficient μ)."""
    return exact.incline_motion(
        times,
        params.angle,
        params.speed,
        static_friction=params.friction,
        dynamic_friction=params.friction,
        g=params.g,
    )


def _second_half(run: Measurement) -> tuple[float, str | None]:
    """Half the run's time, and what the exact block does over the second half: "rest",
    "slides" (down the slope, at g(sin α − μ cos α)), or None (still in its first phase)."""
    params, times = run.params, run.trajectory.times
    half = 0.5 * times[-1]
    motion = run.reference(times[-1])
    if motion.stop_time <= half:
        return half, "rest" if motion.sticks else "slides"
    if not exact.sticks_on_incline(params.angle, params.friction) and params.speed >= 0:
        return half, "slides"  # from the start, never stopping
    return half, None


def _sticks(run: Measurement) -> Comparison:
    half, phase = _second_half(run)
    if phase is None:
        return Comparison.unavailable("the exact block is still in its first phase at half time")
    speeds = np.abs(run.trajectory["v"][run.trajectory.times >= half])
    fastest = float(np.max(speeds))
    return measure.flag(
        float(fastest <= STICK_SPEED),
        float(phase == "rest"),
        note=f"largest speed over the second half {fastest:.3g} m/s (sticks at or below "
        f"{STICK_SPEED:g} m/s)",
    )


def _creep_speed(run: Measurement) -> Comparison:
    half, phase = _second_half(run)
    if phase != "rest":
        return Comparison.unavailable("the exact block is not at rest over the second half")
    creep = measure.mean_rate(run.trajectory.times, run.trajectory["s"], half)
    where = "down the slope" if creep > 0 else "up the slope" if creep < 0 else "not at all"
    return Comparison.of(abs(creep), 0.0, kind=Kind.DEVIATION, note=f"creeps {where}")


def _acceleration(run: Measurement) -> Comparison:
    half, phase = _second_half(run)
    if phase != "slides":
        return Comparison.unavailable("the exact block does not slide over the second half")
    params, trajectory = run.params, run.trajectory
    times, v = trajectory.times, trajectory["v"]
    window = times >= half
    # Sliding down, friction acts up the slope: v + μ v_z rises at g(sin α − μ cos α).
    line = measure.fit_line(times[window], hop_free_speed(trajectory, v, params.friction)[window])
    plain = measure.fit_line(times[window], v[window])
    exact_acceleration = exact.incline_acceleration(params.angle, params.friction, g=params.g)
    return measure.relative(
        line.slope,
        exact_acceleration,
        note=f"slope of v + μ v_z; largest residual of the fit {line.residual:.3g} m/s; "
        f"the slope of v alone {plain.slope:.10g} m/s²",
    )


def _displacement(run: Measurement) -> Comparison:
    s = run.trajectory["s"]
    return measure.relative(s[-1] - s[0], run.reference(run.trajectory.times[-1]).s)


def _lift(run: Measurement) -> Comparison:
    return measure.deviation(run.trajectory.times, np.abs(run.trajectory["lift"]))


LIFT_OBSERVABLE = ObservableSpec(
    "lift",
    "m",
    "largest |lift| over the run: how far the block's centre left the height at which it "
    "rests on the rigid plane (soft penetration, rocking, hopping); exact 0",
    _lift,
    kind=Kind.DEVIATION,
    requires=("lift",),
)


def _normal_force(run: Measurement) -> Comparison:
    params, times = run.params, run.trajectory.times
    force = run.trajectory["normal_force"]
    weight = params.mass * params.g * math.cos(params.angle)
    # The plain mean over a window is the load plus m Δv_z / T, the box's vertical momentum
    # at the window's ends (a box that hops); net of it, the mean is the force the plane
    # carries, which the rigid block's m g cos α is.
    window = measure.net_window_force(
        times, force, run.trajectory["lift_rate"], params.mass, 0.5 * times[-1]
    )
    # Row k holds the force of the step from row k, so row 0 holds the first step's. The box
    # starts exactly touching the plane (distance 0), and MuJoCo and Bullet apply no contact
    # force in that step (measured: N = 0 in row 0 for each of their option sets in the
    # report, at α = 0.3, 0.8 and 1° below the friction angle), so over every row the largest
    # deviation would always be the whole weight at t = 0. It is taken from row 1 on, the
    # contact's response once it carries the block (pymunk's row 0 is a force, 9.3688 N at
    # α = 0.3, left out alike).
    worst = 1 + int(np.argmax(np.abs(force[1:] - weight)))
    return measure.relative(
        window.mean,
        weight,
        note=f"mean over the second half net of m Δv_z / T; the plain mean {window.raw_mean:.10g}"
        f" N carries m Δv_z / T = {window.momentum_term:.3g} N; largest |N − m g cos α| after "
        f"the first step {abs(force[worst] - weight):.3g} N at t = {times[worst]:.4g} s",
    )


# --- the report's plan --------------------------------------------------------------------

FRICTION = 0.5
"""μ of every case of the report: friction angle atan 0.5 = 26.57°."""

FRICTION_ANGLE = math.atan(FRICTION)

DEGREE = math.pi / 180


def _case(label: str, angle: float, speed: float = 0.0) -> Case:
    return Case(label, {"angle": angle, "friction": FRICTION, "speed": speed})


BELOW = _case("from rest 1° below the friction angle", FRICTION_ANGLE - DEGREE)
"""Must stick: tan α/μ = 0.9567, so static friction holds with 4.3 % of its limit to spare,
where soft contacts creep."""
ABOVE = _case("from rest 1° above the friction angle", FRICTION_ANGLE + DEGREE)
"""Must slide, slowly: a = 0.19 m/s²."""
STEEP = _case("from rest at α = 0.8 rad", 0.8)
"""Slides at a = 3.6 m/s²."""
THROWN_DOWN = _case("thrown down at 1 m/s, α = 0.3 rad: slows and sticks", 0.3, 1.0)
"""Decelerates at 1.8 m/s², stops after 0.56 s, then must stick."""
THROWN_UP_STICKS = _case("thrown up at 2 m/s, α = 0.3 rad: stops and sticks", 0.3, -2.0)
"""Decelerates at 7.6 m/s², stops after 0.26 s, 0.26 m up, then must stick."""
THROWN_UP_RETURNS = _case("thrown up at 2 m/s, α = 0.8 rad: stops and slides back", 0.8, -2.0)
"""Decelerates at 10.5 m/s², stops after 0.19 s, then slides back down at 3.6 m/s²."""

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"noslip_iterations": 10}),
    ("mujoco", {"cone": "elliptic"}),
    ("mujoco", {"cone": "elliptic", "impratio": 10}),
    ("mujoco", {"cone": "elliptic", "noslip_iterations": 10}),
    ("bullet", {}),
    ("bullet", {"cone_friction": "off"}),
    ("bullet", {"coordinates": "floating_base"}),
    ("bullet", {"coordinates": "maximal"}),
    ("pymunk", {}),
    ("pymunk", {"iterations": 50}),
    ("textbook", {}),
    *(("textbook", {"method": method}) for method in METHODS),
)
"""Default profiles first; then MuJoCo's friction options (no-slip on the pyramid, the
elliptic cone, its impratio, no-slip on it), Bullet's two-direction pyramid and its free
boxes, pymunk's iterations, the four textbook methods."""


QUICK_OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"cone": "elliptic", "noslip_iterations": 10}),
    ("bullet", {}),
    ("pymunk", {}),
    ("textbook", {}),
)
"""The quick plan's: each default profile, and MuJoCo's best."""

NO_EFFECT = (("mujoco", {"noslip_iterations": 10}), ("pymunk", {"iterations": 50}))
"""Option sets that change little here (no-slip leaves MuJoCo's pyramid as it is; 50
pymunk iterations only its 1e-5 m lift): in the tables, left out of the sweeps."""

SWEEP_OPTION_SETS = tuple(pair for pair in OPTION_SETS if pair not in NO_EFFECT)
"""The displacement sweep's."""

CREEP_OPTION_SETS = tuple(
    (engine, options)
    for engine, options in SWEEP_OPTION_SETS
    if engine == "mujoco" or options.get("coordinates") == "floating_base" or not options
)
"""The creep sweep's: the models that creep (MuJoCo's, Bullet's free box) beside each
default profile."""


def _exact_displacement(params: InclineParams, duration: float) -> float:
    return float(incline_motion(params, duration).s)


# --- the bands' error models: the steppers' exact discrete answers ----------------------


def discrete_positions(p: InclineParams, dt: float, duration: float, stepper: str) -> np.ndarray:
    """s at every sample time of a run, as the stepper computes it on the incline: the
    engines' hard contacts and the textbook methods, each in its own update, in 1-D.

    - ``implicit``: Bullet's block on joints; friction solves for the end-of-step velocity
      within |f| <= μ N (the velocity-level Coulomb law: it stops the block in the step
      that would reverse it, and holds it where it can), then x += v dt. Its first step
      has no contact yet (the box starts touching, at distance 0): it falls free, and the
      second step's normal impulse, which also stops that fall, allows twice the friction.
    - ``implicit_ahead``: pymunk's: the same friction, but the body moves with the velocity
      from before the step's impulse, x += v dt first; it is in contact from the start.
    - a textbook method: its update (engines/textbook.py) on s̈ = g sin α − μ g cos α
      sign(ṡ), the stick rule at ṡ = 0 exactly.
    """
    pull = p.g * math.sin(p.angle)
    grip = p.friction * p.g * math.cos(p.angle)

    def accel(v):
        if v == 0.0:
            return max(pull - grip, 0.0)
        return pull - math.copysign(grip, v)

    def implicit(v, capacity=1.0):
        free = v + dt * pull
        limit = capacity * dt * grip
        return 0.0 if abs(free) <= limit else free - math.copysign(limit, free)

    n = round(duration / dt)
    s = np.empty(n + 1)
    x, v, cached = 0.0, p.speed, None
    s[0] = x
    for k in range(n):
        if stepper == "implicit":
            v = v + dt * pull if k == 0 else implicit(v, 2.0 if k == 1 else 1.0)
            x = x + dt * v
        elif stepper == "implicit_ahead":
            x = x + dt * v
            v = implicit(v)
        elif stepper == "explicit_euler":
            x, v = x + dt * v, v + dt * accel(v)
        elif stepper == "symplectic_euler":
            v = v + dt * accel(v)
            x = x + dt * v
        elif stepper == "velocity_verlet":
            a0 = accel(v) if cached is None else cached
            x = x + dt * v + 0.5 * dt * dt * a0
            a1 = accel(v + dt * a0)
            v, cached = v + 0.5 * dt * (a0 + a1), a1
        else:
            k1 = accel(v)
            k2 = accel(v + 0.5 * dt * k1)
            k3 = accel(v + 0.5 * dt * k2)
            k4 = accel(v + dt * k3)
            x = x + dt / 6 * (v + 2 * (v + 0.5 * dt * k1) + 2 * (v + 0.5 * dt * k2) + v + dt * k3)
            v = v + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        s[k + 1] = x
    return s


def _stepper(r) -> str:
    return r.options.get("method", "implicit")


def model_displacement(r, stepper: str | None = None) -> float:
    """The displacement's error the stepper gives: relative, absolute (m) where the exact
    block does not move (as the observable reads it)."""
    s = discrete_positions(r.p, r.dt, r.duration, stepper or _stepper(r))
    exact_s = float(incline_motion(r.p, r.duration).s)
    error = abs(s[-1] - exact_s)
    return error / abs(exact_s) if exact_s else error


def model_creep(r, stepper: str | None = None) -> float:
    """The creep speed the stepper gives over the second half, m/s."""
    s = discrete_positions(r.p, r.dt, r.duration, stepper or _stepper(r))
    times = r.dt * np.arange(len(s))
    return abs(measure.mean_rate(times, s, 0.5 * times[-1]))


# --- claims: each explanation of the page, with the runs that check it -----------------

SLIDE_WINDOW = 0.75
"""s: the second half of the report's 1.5 s runs, over which the sliding claims look."""


def _trajectories(records):
    return [record.trajectory for record in records]


def _friction_is_mu_n(records) -> tuple[bool, str]:
    """Over the second half of each run, every step's change of v + μ v_z against
    g(sin α − μ cos α) dt: zero where friction is μ N against the motion at every step."""
    worst = []
    for record in records:
        p, trajectory = record.spec.params, record.trajectory
        params = InclineParams(**{k: v for k, v in p.items() if k in INCLINE_PARAM_NAMES})
        times = trajectory.times
        u = hop_free_speed(trajectory, trajectory["v"], params.friction)
        late = times >= times[-1] - SLIDE_WINDOW
        step = np.diff(u[late]) / np.diff(times[late])
        a = exact.incline_acceleration(params.angle, params.friction, g=params.g)
        worst.append(float(np.max(np.abs(step - a))) / a)
    return max(worst) < 1e-9, (
        "largest |Δ(v + μ v_z)/dt − g(sin α − μ cos α)| / a over the second half, per run: "
        + ", ".join(f"{w:.3g}" for w in worst)
    )


def _plain_mean_reads_momentum(records) -> tuple[bool, str]:
    """The plain mean's error is m Δv_z / T (to 1e-12 N) and large, the net mean's small."""
    lines, holds = [], True
    for record in records:
        comparison = record.observables["normal_force"]
        p, trajectory = record.spec.params, record.trajectory
        params = InclineParams(**{k: v for k, v in p.items() if k in INCLINE_PARAM_NAMES})
        weight = params.mass * params.g * math.cos(params.angle)
        window = measure.net_window_force(
            trajectory.times,
            trajectory["normal_force"],
            trajectory["lift_rate"],
            params.mass,
            0.5 * trajectory.times[-1],
        )
        identity = abs((window.raw_mean - weight) - window.momentum_term - (window.mean - weight))
        plain = abs(window.raw_mean - weight) / weight
        holds &= identity < 1e-12 and plain > 1e-3 and comparison.rel_error < 1e-6
        lines.append(
            f"plain mean off by {plain:.3g} of m g cos α, m Δv_z/T = {window.momentum_term:.3g} "
            f"N, net mean off by {comparison.rel_error:.3g}"
        )
    return holds, "; ".join(lines)


def _solver_residual(records) -> tuple[bool, str]:
    """At MuJoCo's default tolerance the net mean is off by the solver's residual (below
    1e-6); at tolerance 0 by rounding only (below 1e-12)."""
    default, converged = (r.observables["normal_force"].rel_error for r in records)
    return default < 1e-6 and converged < 1e-12, (
        f"net normal force off by {default:.3g} at the default tolerance, {converged:.3g} at "
        "tolerance 0"
    )


INCLINE_PARAM_NAMES = ("angle", "friction", "speed", "mass", "g", "half_width")

STEEP_PARAMS = {"angle": 0.8, "friction": 0.5}

THROWN = ({"speed": (-100.0, -0.1)}, {"speed": (0.1, 100.0)})
"""Parameter ranges of the thrown cases, up and down the slope."""
HELD_FROM_REST = {"speed": (0.0, 0.0), "angle": (0.0, math.atan(0.5))}
"""From rest, held (μ = 0.5 in every case of the report)."""
SLIDING_FROM_REST = {"speed": (0.0, 0.0), "angle": (math.atan(0.5), math.pi / 2)}
"""From rest, sliding."""
BELOW_PARAMS = {"angle": math.atan(0.5) - math.pi / 180, "friction": 0.5}
DOWN_PARAMS = {"angle": 0.3, "friction": 0.5, "speed": 1.0}

CLAIMS = (
    Claim(
        "friction-is-mu-n",
        "MuJoCo's sliding friction is μ N at every step, with the pyramidal cone and the "
        "elliptic one: v + μ v_z rises at g(sin α − μ cos α) exactly, in the air as on the "
        "plane, so the acceleration net of the hop is exact to rounding (B54's 'falls "
        "short of μ N by a regularisation share', the former band's words, was wrong)",
        Setup("mujoco", 1e-3, duration=1.5, params=STEEP_PARAMS),
        Vary("option:cone", ("pyramidal", "elliptic")),
        judge=_friction_is_mu_n,
        keep_trajectory=True,
    ),
    Claim(
        "plain-mean-reads-momentum",
        "the plain mean normal force over a window of a box that hops reads the box's "
        "vertical momentum at the window's ends, m Δv_z / T, not a force error; "
        "net of it the mean is m g cos α",
        Setup("mujoco", 1e-3, duration=1.5, params=STEEP_PARAMS),
        Vary("option:cone", ("pyramidal", "elliptic")),
        judge=_plain_mean_reads_momentum,
        keep_trajectory=True,
    ),
    Claim(
        "normal-force-solver-residual",
        "what is left of MuJoCo's net normal force error is its Newton solver "
        "stopping at its tolerance: the touch sensor reports the solve's force, the step "
        "the solve's acceleration; at tolerance 0 it is rounding",
        Setup(
            "mujoco",
            1e-3,
            duration=1.5,
            params={"angle": math.atan(0.5) + math.pi / 180, "friction": 0.5},
        ),
        Vary("option:tolerance", (1e-8, 0.0)),
        judge=_solver_residual,
    ),
    *(
        Claim(
            f"hard-contact-carries-the-load-{label}",
            f"{engine}'s normal force, net of the box's vertical momentum, is m g cos α to "
            "rounding, sliding or held",
            Setup(engine, 1e-3, duration=1.5, params=STEEP_PARAMS, options=options),
            Vary("param:angle", (0.8, BELOW_PARAMS["angle"])),
            "normal_force",
            Between(0.0, 1e-13),
        )
        for engine, label, options in (
            ("bullet", "bullet", {}),
            ("bullet", "bullet-free-box", {"coordinates": "floating_base"}),
            ("pymunk", "pymunk", {}),
        )
    ),
    *(
        Claim(
            f"acceleration-exact-{engine}",
            f"{why}: the sliding acceleration is exact to the rounding of the fitted slope "
            "(an acceleration this exact has no band: its error is within 100 times the "
            "reference's own rounding)",
            Setup(engine, 1e-3, duration=1.5, params=STEEP_PARAMS, options=options),
            vary,
            "acceleration",
            Between(0.0, 1e-12),
        )
        for engine, options, vary, why in (
            (
                "mujoco",
                {},
                Vary("option:cone", ("pyramidal", "elliptic")),
                "MuJoCo's friction is μ N at every step, net of the hop (friction-is-mu-n)",
            ),
            (
                "bullet",
                {},
                Vary("dt", (4e-3, 2e-3, 1e-3)),
                "Bullet's block on prismatic joints slides with friction impulse μ N dt each step",
            ),
            (
                "pymunk",
                {},
                Vary("dt", (4e-3, 2e-3, 1e-3)),
                "pymunk's friction impulse is μ N dt each step while it slides",
            ),
            (
                "textbook",
                {},
                Vary("option:method", METHODS),
                "every method integrates a constant force exactly",
            ),
        )
    ),
    Claim(
        "displacement-exact-from-rest",
        "velocity Verlet and RK4 integrate a constant acceleration exactly: from rest, "
        "sliding, their displacement is exact to rounding",
        Setup("textbook", 1e-3, duration=1.5, params=STEEP_PARAMS),
        Vary("option:method", ("velocity_verlet", "rk4")),
        "displacement",
        Between(0.0, 1e-12),
    ),
    *(
        Claim(
            f"hard-contact-holds-{engine}",
            f"{engine}'s velocity-level friction holds a block from rest below the friction "
            "angle: it moves only as it settles on the plane",
            Setup(engine, 1e-3, duration=1.5, params=BELOW_PARAMS),
            Vary("dt", (2e-3, 1e-3)),
            "displacement",
            Between(0.0, bound),
        )
        for engine, bound in (("bullet", 1e-4), ("pymunk", 1e-7))
    ),
    Claim(
        "impratio-shrinks-creep",
        "MuJoCo's held block creeps under a tangential load; with the elliptic cone a "
        "large impratio shrinks the creep (about as 1/impratio)",
        Setup("mujoco", 1e-3, duration=1.5, params=BELOW_PARAMS, options={"cone": "elliptic"}),
        Vary("option:impratio", (1.0, 10.0)),
        "creep_speed",
        Ratio(0.05, 0.2),
    ),
    Claim(
        "noslip-removes-elliptic-creep",
        "the no-slip post-solver all but removes the elliptic cone's creep",
        Setup("mujoco", 1e-3, duration=1.5, params=BELOW_PARAMS, options={"cone": "elliptic"}),
        Vary("option:noslip_iterations", (0, 10)),
        "creep_speed",
        Ratio(0.0, 0.01),
    ),
    Claim(
        "noslip-leaves-the-pyramid",
        "no-slip leaves MuJoCo's pyramidal creep as it is on this free box",
        Setup("mujoco", 1e-3, duration=1.5, params=BELOW_PARAMS),
        Vary("option:noslip_iterations", (0, 10)),
        "creep_speed",
        Unchanged(1e-6),
    ),
    Claim(
        "creep-grows-with-load",
        "a soft contact lets a held block slip at a speed that grows with the tangential "
        "load: MuJoCo's default creeps faster nearer the friction angle",
        Setup(
            "mujoco",
            1e-3,
            duration=1.5,
            params={**BELOW_PARAMS, "angle": math.atan(0.5) - 8 * math.pi / 180},
        ),
        Vary("param:angle", (math.atan(0.5) - 8 * math.pi / 180, BELOW_PARAMS["angle"])),
        "creep_speed",
        Ratio(2.0, math.inf),
    ),
    Claim(
        "mujoco-box-hops",
        "sliding fast, MuJoCo's free box rocks and hops: its centre rises by millimetres "
        "(a rigid box would not leave the plane)",
        Setup("mujoco", 1e-3, duration=1.5, params=STEEP_PARAMS),
        Vary("option:cone", ("pyramidal", "elliptic")),
        "lift",
        Between(1e-3, 0.1),
    ),
    Claim(
        "textbook-chatter-first-order",
        "a textbook block that comes to rest chatters about ṡ = 0 at a speed of order g dt: "
        "its mean drift, the creep speed, is first order in dt",
        Setup("textbook", 1e-3, duration=1.5, params=DOWN_PARAMS),
        Vary("dt", (4e-3, 2e-3, 1e-3)),
        "creep_speed",
        Slope(1.0, 0.3),
    ),
    Claim(
        "textbook-holds-from-rest",
        "from rest below the friction angle the textbook stick rule holds the block exactly",
        Setup("textbook", 1e-3, duration=1.5, params=BELOW_PARAMS),
        Vary("option:method", METHODS),
        "creep_speed",
        Between(0.0, 0.0),
    ),
    Claim(
        "bullet-free-box-second-order",
        "Bullet's free box slides a little faster than g(sin α − μ cos α), by an error "
        "second order in dt (its box turns on three contact points)",
        Setup(
            "bullet",
            1e-3,
            duration=1.5,
            params=STEEP_PARAMS,
            options={"coordinates": "floating_base"},
        ),
        Vary("dt", (4e-3, 2e-3, 1e-3)),
        "acceleration",
        Slope(2.0, 0.3),
    ),
)

NUISANCES = (
    Nuisance(
        "half_width",
        "the size of the engines' box: the exact block is a point, and a box small or large "
        "enough to stay flat is the same block",
        engines=("mujoco", "pymunk"),
        observables=("acceleration", "normal_force"),
        low=0.005,
        high=2.0,
        dt=1e-3,
        duration=1.5,
        case=STEEP_PARAMS,
        # Both errors are rounding (the acceleration) or MuJoCo's solver residual (the
        # normal force) where the box slides: changes below these are no change.
        floor={"acceleration": 1e-12, "normal_force": 1e-6},
    ),
    Nuisance(
        "half_width",
        "the size of the engines' box, for a held block",
        engines=("mujoco", "bullet"),
        observables=("creep_speed",),
        low=0.005,
        high=2.0,
        dt=1e-3,
        duration=1.5,
        case=BELOW_PARAMS,
        options={"bullet": {"coordinates": "floating_base"}},
    ),
    Nuisance(
        "half_width",
        "the size of the engines' box, for the hard contacts' displacement",
        engines=("bullet", "pymunk"),
        observables=("displacement",),
        low=0.005,
        high=2.0,
        dt=1e-3,
        duration=1.5,
        case=STEEP_PARAMS,
    ),
    Nuisance(
        "half_width",
        "the size of the engines' box, for MuJoCo's sliding box",
        engines=("mujoco",),
        observables=("displacement",),
        low=0.005,
        high=2.0,
        dt=1e-3,
        duration=1.5,
        case=STEEP_PARAMS,
        finding="MuJoCo's sliding box hops, and how long it flies (with no friction) depends "
        "on its size: the displacement's error moves by tens of percent between a 2 cm and "
        "a 2 m box",
    ),
    Nuisance(
        "half_width",
        "the size of the engines' box, for Bullet's free box",
        engines=("bullet",),
        observables=("acceleration",),
        low=0.005,
        high=2.0,
        dt=1e-3,
        duration=1.5,
        case=STEEP_PARAMS,
        options={"bullet": {"coordinates": "floating_base"}},
        finding="Bullet's free box slides faster than g(sin α − μ cos α) by an error that "
        "depends on its size: a 2 m box's is far smaller than a 20 cm one's",
    ),
)


# --- bands: predictions of each engine's error (mechval.scenarios.bands) -----------------


def _band(observable, engine, reason, predicted, model, *, options=None, **rest):
    return Band(
        "incline",
        observable,
        engine,
        reason=reason,
        options=options or {},
        predicted=predicted,
        model=model,
        safety=3.0,
        **rest,
    )


BANDS = (
    *(
        _band(
            "sticks",
            engine,
            "whether the block sticks is tan α <= μ; every case of the report is 1° or more "
            "from the friction angle, far beyond what any integrator or contact error of "
            "these engines can move",
            lambda r: 0.0,
            "0: the flag must match",
        )
        for engine in ("mujoco", "bullet", "pymunk", "textbook")
    ),
    # --- displacement and creep: the steppers' exact discrete answers
    *(
        _band(
            "displacement",
            engine,
            reason,
            functools.partial(model_displacement, stepper=stepper),
            model,
            options=options,
            params=params,
            claim=claim,
        )
        for engine, options, stepper, params, reason, model, claim in (
            *(
                (
                    "textbook",
                    {"method": method},
                    method,
                    {},
                    "a first-order method lags a constant acceleration by a dt/2 per unit time "
                    "and crosses the stop, a jump of the force, in one step, then chatters "
                    "about ṡ = 0: its exact discrete answer",
                    "the method's own update stepped on the incline's ODE for the run's steps",
                    "textbook-chatter-first-order",
                )
                for method in ("symplectic_euler", "explicit_euler")
            ),
            *(
                (
                    "textbook",
                    {"method": method},
                    method,
                    params,
                    "a constant acceleration is integrated exactly; the stop, a jump of the "
                    "force, is crossed in one step at first order, then the block chatters "
                    "about ṡ = 0: its exact discrete answer (from rest, sliding, it is exact "
                    "to rounding: claim displacement-exact-from-rest)",
                    "the method's own update stepped on the incline's ODE for the run's steps",
                    "textbook-chatter-first-order",
                )
                for method in ("velocity_verlet", "rk4")
                for params in THROWN + (HELD_FROM_REST,)
            ),
            (
                "bullet",
                {"coordinates": "reduced"},
                "implicit",
                {},
                "Bullet's block on joints: semi-implicit Euler with the velocity-level "
                "Coulomb law (friction up to μ N solves for the step's end velocity: it "
                "stops the block in the step that would reverse it and holds it where it "
                "can); its first step, before the contact is found, falls free",
                "that law stepped for the run's steps, the first free and the second with "
                "twice the friction (its normal impulse also stops the fall)",
                "hard-contact-holds-bullet",
            ),
            *(
                (
                    "pymunk",
                    {},
                    "implicit_ahead",
                    params,
                    "pymunk: the velocity-level Coulomb law, the body moved with the velocity "
                    "from before the step's impulse (held from rest it creeps by its collision "
                    "slop's 1e-8 m, which this model does not hold: no band there)",
                    "that law stepped for the run's steps, x += v dt first",
                    "hard-contact-holds-pymunk",
                )
                for params in THROWN + (SLIDING_FROM_REST,)
            ),
        )
    ),
    *(
        _band(
            "creep_speed",
            engine,
            reason,
            functools.partial(model_creep, stepper=stepper),
            model,
            options=options,
            claim=claim,
        )
        for engine, options, stepper, reason, model, claim in (
            *(
                (
                    "textbook",
                    {"method": method},
                    method,
                    "a block that comes to rest chatters about ṡ = 0 (no step lands on it): "
                    "its mean drift over the second half, of order g dt; from rest the stick "
                    "rule holds it exactly",
                    "the method's own update stepped on the incline's ODE: its drift over the "
                    "second half, m/s",
                    "textbook-chatter-first-order",
                )
                for method in METHODS
            ),
            (
                "bullet",
                {"coordinates": "reduced"},
                "implicit",
                "the velocity-level Coulomb law holds the block at v = 0 exactly once it "
                "stops: no creep",
                "0 m/s: the law's exact discrete answer",
                "hard-contact-holds-bullet",
            ),
        )
    ),
)


class Incline(Scenario):
    """A block on an incline: sticks below the friction angle, slides above it."""

    name = "incline"
    bands = BANDS
    claims = CLAIMS
    nuisances = NUISANCES
    version = "2"
    summary = "block on an incline with Coulomb friction: sticks iff tan α <= μ, else slides (§2)"
    params_type = InclineParams
    default_duration = 2.0
    channels = (
        ChannelSpec("s", "m", "position of the block's centre down the slope (x)"),
        ChannelSpec("v", "m/s", "velocity down the slope"),
        LIFT_CHANNEL,
        ChannelSpec(
            "normal_force",
            "N",
            "the plane's normal force on the block, summed over contact points (MuJoCo: "
            "touch sensor around the box; Bullet: getContactPoints normalForce after the "
            "step; pymunk: vertical part of the arbiters' total_impulse/dt after the step)",
            absent="no contact force in this model (the textbook ODE is in s alone)",
        ),
        LIFT_RATE_CHANNEL,
    )
    observables = (
        ObservableSpec(
            "sticks",
            "1",
            f"1 if the block's speed stays at or below {STICK_SPEED:g} m/s over the run's "
            "second half, else 0; exact: 1 iff tan α <= μ",
            _sticks,
            kind=Kind.FLAG,
            requires=("v",),
        ),
        ObservableSpec(
            "creep_speed",
            "m/s",
            "mean speed over the run's second half where the exact block is at rest there: "
            "(s(T) − s(T/2))/(T/2), exact 0",
            _creep_speed,
            kind=Kind.DEVIATION,
            requires=("s",),
        ),
        ObservableSpec(
            "acceleration",
            "m/s²",
            "slope of a line fitted to v + μ v_z over the second half where the exact block "
            "slides down there (the sum takes out the vertical momentum of a box that hops, "
            "which friction μ N reads; v alone where there is no v_z), against "
            "g(sin α − μ cos α)",
            _acceleration,
            requires=("v",),
            # Round-off of a fit to exact samples of a line.
            convergence_floor=1e-12,
        ),
        ObservableSpec(
            "displacement",
            "m",
            "s(T) − s(0) through every phase, against the exact phases",
            _displacement,
            requires=("s",),
            # ~10⁴ steps of rounding of a position of a few metres.
            convergence_floor=1e-11,
            saturation=0.1,
        ),
        LIFT_OBSERVABLE,
        ObservableSpec(
            "normal_force",
            "N",
            "mean normal force over the second half net of the box's vertical momentum "
            "change, (Σ N dt − m Δv_z)/T, against m g cos α (the plain mean reads m Δv_z/T "
            "of a box that hops)",
            _normal_force,
            requires=("normal_force", "lift_rate"),
        ),
    )
    builders = {
        "mujoco": build_mujoco,
        "bullet": build_bullet,
        "pymunk": build_pymunk,
        "textbook": build_textbook,
    }

    def reference(self, params: InclineParams, model_info: Mapping[str, float]):
        """The exact motion as a function of time."""
        return functools.partial(incline_motion, params)

    def initial_channels(self, params: InclineParams) -> Mapping[str, float]:
        return {"s": 0.0, "v": params.speed, "lift": 0.0, "lift_rate": 0.0}

    def energy(self, params: InclineParams, trajectory: Trajectory) -> np.ndarray:
        """Kinetic energy along the slope less the work gravity did, J (friction takes it)."""
        s, v = trajectory["s"], trajectory["v"]
        return params.mass * (0.5 * v**2 - params.g * math.sin(params.angle) * s)

    def energy_scale(self, params: InclineParams) -> float:
        return params.mass * (0.5 * params.speed**2 + params.g * 2 * params.half_width)

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: six cases, displacement against angle (8 angles) and creep against angle
        below the friction angle (5, for the models that creep), dt from 4 to 1 ms for two
        cases, 1.5 s each, dt 1 ms, 15 option sets. Quick: the default profiles and MuJoCo's
        best, one case, a few angles, one case in dt, 0.5 s each."""
        if quick:
            angles: tuple[float, ...] = (0.3, 0.8)
            below: tuple[float, ...] = (FRICTION_ANGLE - 2 * DEGREE,)
            cases: tuple[Case, ...] = (BELOW,)
            dts: tuple[float, ...] = (0.002, 0.001)
            duration = 0.5
            option_sets = sweep_sets = creep_sets = QUICK_OPTION_SETS
        else:
            angles = (0.2, 0.35, 0.42, FRICTION_ANGLE - DEGREE, FRICTION_ANGLE + DEGREE)
            angles += (0.55, 0.7, 0.9)
            below = tuple(FRICTION_ANGLE - d * DEGREE for d in (8, 4, 2, 1, 0.5))
            cases = (BELOW, ABOVE, STEEP, THROWN_DOWN, THROWN_UP_STICKS, THROWN_UP_RETURNS)
            dts = (0.004, 0.002, 0.001)
            duration = 1.5
            option_sets, sweep_sets, creep_sets = OPTION_SETS, SWEEP_OPTION_SETS, CREEP_OPTION_SETS
        base = {"friction": FRICTION, "speed": 0.0}
        return ReportPlan(
            option_sets=option_sets,
            dt=min(dts),
            duration=duration,
            cases=cases,
            figure_case=THROWN_UP_RETURNS,
            energy_figure=False,  # Coulomb friction dissipates μ m g cos α per metre
            energy_note=(
                "Coulomb friction turns μ m g cos α of energy per metre slid into heat, so "
                "E(t) − E0 is the physical loss; the displacement and velocity against the "
                "exact motion measure the engines"
            ),
            sweeps=(
                Sweep(
                    "displacement",
                    "angle",
                    angles,
                    title="Displacement against incline angle",
                    caption=(
                        f"From rest, μ = {FRICTION:g}: nothing moves up to the friction angle "
                        f"atan μ = {FRICTION_ANGLE / DEGREE:.2f}°, beyond it the block slides "
                        "½ g(sin α − μ cos α) T². A model that creeps shows a displacement "
                        "below the kink, one that holds too hard shows none above it."
                    ),
                    base=base,
                    exact=functools.partial(_exact_displacement, duration=duration),
                    option_sets=sweep_sets,
                ),
                Sweep(
                    "creep_speed",
                    "angle",
                    below,
                    title="Creep below the friction angle",
                    caption=(
                        "Mean speed over the second half of blocks that must stick, from 8° "
                        "to 0.5° below the friction angle: 0 exactly. Soft contacts let a "
                        "held block slip at a speed that grows with the tangential load; "
                        "on MuJoCo's elliptic cone impratio shrinks it and the no-slip "
                        "post-solver removes it, on the pyramid no-slip leaves it."
                    ),
                    base=base,
                    exact=lambda params: 0.0,
                    option_sets=creep_sets,
                ),
            ),
            time_series=(
                TimeSeries(
                    "v",
                    "Velocity of a block thrown up a steep slope",
                    (
                        "Thrown up at 2 m/s on α = 0.8 rad: friction and gravity together "
                        "stop it, then it slides back at g(sin α − μ cos α). The kink at the "
                        "stop is where the friction force flips."
                    ),
                    exact=lambda params, times: incline_motion(params, times).v,
                ),
            ),
            dts=dts,
            convergence_cases=(THROWN_UP_RETURNS,) if quick else (STEEP, THROWN_UP_RETURNS),
            notes=(
                "Gravity is tilted over a level plane (+x down the slope), the same physics "
                "as a tilted plane with exact contact geometry. Static and dynamic "
                "coefficients are one μ, set by each engine's own rule: MuJoCo takes the "
                "max of the two geoms' (both carry μ), Bullet and pymunk the product (the "
                "plane carries 1).",
                "MuJoCo's block is a box on a free joint, as users build it: four contact "
                "points, each with its own pyramid (or elliptic cone). Its contacts are "
                "soft: a held block slips slowly under a tangential load (creep_speed), "
                "which the elliptic cone with a large impratio shrinks (about as 1/impratio) "
                "and the no-slip post-solver removes on the elliptic cone (it leaves the "
                "pyramid's). Sliding fast, the free box rocks and hops (the lift "
                "observable), which a rigid box would not; its sliding friction is still "
                "μ N at every step, in the air N = 0. A plain mean of N over a window, or "
                "a plain fit of v, reads the box's vertical momentum at the window's ends "
                "(m Δv_z / T, percents): the normal force is the mean net of it and the "
                "acceleration the slope of v + μ v_z, in which it cancels. What is left of "
                "MuJoCo's normal force error is its solver stopping at its tolerance. "
                "Bullet's default block moves on prismatic joints (it cannot turn) and its "
                "contact manifold holds one point; floating_base and maximal are free "
                "boxes, on three. pymunk's box slides in the slope's vertical plane.",
                f"A block sticks when its speed stays at or below {STICK_SPEED:g} m/s over "
                "the second half; creep_speed says how fast a stuck one still moves. The "
                "textbook ODE's friction jumps at ṡ = 0, which a step almost never lands "
                "on: a block that comes to rest chatters about ṡ = 0 with a speed of order "
                "g dt, and its mean drift is its creep speed; from rest it stays exactly "
                "at rest.",
            ),
        )
