"""A ball dropped onto a level plane, bouncing with restitution e (PHYSICS.md §3).

The ball (radius r, mass m) is released from rest with a gap h between its lowest point
and the plane, moving sideways at vx0 over a frictionless plane. Each impact reverses its
vertical velocity scaled by e and keeps the horizontal one; the n-th rebound rises to
e^{2n} h, and for e < 1 the impacts accumulate at the rest time t_∞ (analytic/contact.py).

Built in MuJoCo as a sphere on two slide joints (x, z) over a plane with frictionless
contact (condim 1): the ball cannot spin, so its contact acts at its centre as on a point
mass, and the state is the four numbers the reference has; restitution through solref
(engines/contact.py). In Bullet as a sphere over a GEOM_PLANE, in the coordinates the
option names (prismatic x, z links, a floating-base multibody, or pybullet's rigid body),
restitution and friction by product. In pymunk as a Circle over a static Segment (y up).
The textbook integrators have no model: an impact is no smooth ODE in generalised
coordinates.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mechval.analytic import contact as exact
from mechval.engines.base import stacked
from mechval.engines.bullet_engine import BulletModel, free_multibody, normal_force, set_inertia
from mechval.engines.contact import mujoco_condim, mujoco_restitution_solref, product_pair
from mechval.engines.contact import mujoco_contact_frequency as contact_frequency
from mechval.engines.mujoco_engine import MujocoModel
from mechval.engines.pymunk_engine import PymunkModel
from mechval.scenarios import measure
from mechval.scenarios.bands import HARD_CONTACT, Band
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
from mechval.scenarios.plan import Case, ReportPlan, Sweep, TimeSeries

X, HEIGHT, VX, VZ, NORMAL_FORCE = range(5)

APEX_OVER_PENETRATION = 5.0
"""A rebound counts only if its apex is at least this many times the run's deepest
penetration: lower bounces are of the size of the contact itself (a soft contact's
compression, a rigid engine's one step of travel into the plane), and near t_∞ they are
the tail where the exact series accumulates."""

APEX_FLIGHT_STEPS = 20
"""...and only if its flight, 2√(2a/g), spans at least this many steps, so that its apex
and landing are resolved by the samples (a ≥ g (20 dt)²/8)."""

PYMUNK_PLANE_HALF_LENGTH = 1e6
"""m: pymunk's plane is a Segment, long enough for any sideways run (its endpoints' size
costs 1e6 ε ≈ 2e-10 m of contact-point rounding)."""


@dataclass(frozen=True)
class BounceParams(ScenarioParams):
    """Parameters of the bouncing ball; every one a finite number."""

    height: float = param(1.0, "m", "gap between the ball and the plane at release (>= 0)")
    restitution: float = param(0.8, "1", "coefficient of restitution e, in [0, 1]")
    vx0: float = param(0.5, "m/s", "horizontal speed along the frictionless plane")
    radius: float = param(0.1, "m", "ball radius r (> 0)")
    mass: float = param(1.0, "kg", "ball mass m (> 0)")
    g: float = param(9.81, "m/s²", "gravitational acceleration (> 0)")

    def __post_init__(self):
        self.require_nonnegative("height", self.height)
        self.require_between("restitution", self.restitution, 0.0, 1.0)
        for name in ("radius", "mass", "g"):
            self.require_positive(name, getattr(self, name))


# --- MuJoCo: a sphere on slide joints x, z over a plane, frictionless -------------------


def build_mujoco(params: BounceParams, options) -> MujocoModel:
    """Slide joints x, z (no spin); condim 1; a touch sensor gives the normal force."""
    r, m = params.radius, params.mass
    solref = mujoco_restitution_solref(
        params.restitution,
        timeconst=options["contact_timeconst"],
        stiffness=options["contact_stiffness"],
    )
    # The plane is frictionless: condim 1, as mujoco_condim gives it for μ = 0.
    contact = f'condim="{mujoco_condim(0.0)}" solref="{solref[0]!r} {solref[1]!r}"'
    # The touch site is larger than the ball so that the contact point (midway into the
    # penetration, inside the ball) is always in it.
    xml = f"""
<mujoco model="bounce">
  <option gravity="0 0 {-params.g!r}"/>
  <worldbody>
    <geom name="plane" type="plane" size="0 0 1" {contact}/>
    <body name="ball">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <geom name="ball" type="sphere" size="{r!r}" mass="{m!r}" {contact}/>
      <site name="touch" type="sphere" size="{2 * r!r}"/>
    </body>
  </worldbody>
  <sensor>
    <touch name="normal_force" site="touch"/>
  </sensor>
</mujoco>"""

    def initialise(model, data):
        data.qpos[:] = (0.0, r + params.height)
        data.qvel[:] = (params.vx0, 0.0)

    def read_rollout(model, states, sensordata, values):
        # Full-physics state: [time, x, z, vx, vz, ...].
        values[:, X] = states[:, 1]
        values[:, HEIGHT] = states[:, 2] - r
        values[:, VX] = states[:, 3]
        values[:, VZ] = states[:, 4]
        values[:, NORMAL_FORCE] = sensordata[:, 0]

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
        model_info={"solref_0": solref[0], "solref_1": solref[1]},
    )


# --- Bullet: a sphere over a GEOM_PLANE ------------------------------------------------


def build_bullet(p, client, params: BounceParams, options) -> BulletModel:
    """The ball in the coordinates ``options["coordinates"]`` names: ``reduced``, prismatic
    links x then z on a fixed base (no spin, as MuJoCo's slide joints); ``floating_base``,
    a free multibody; ``maximal``, pybullet's rigid body. Restitution and friction by
    product (ball e and 0, plane 1 and 1); the contact processing threshold, where set,
    on every body and link."""
    r, m = params.radius, params.mass
    p.setGravity(0, 0, -params.g, physicsClientId=client)
    plane = p.createMultiBody(
        0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client), physicsClientId=client
    )
    sphere = p.createCollisionShape(p.GEOM_SPHERE, radius=r, physicsClientId=client)
    start = [0.0, 0.0, r + params.height]
    if options["coordinates"] == "reduced":
        ball = p.createMultiBody(
            baseMass=0,
            basePosition=[0, 0, 0],
            linkMasses=[0, m],
            linkCollisionShapeIndices=[-1, sphere],
            linkVisualShapeIndices=[-1, -1],
            linkPositions=[[0, 0, 0]] * 2,
            linkOrientations=[[0, 0, 0, 1]] * 2,
            linkInertialFramePositions=[[0, 0, 0]] * 2,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
            linkParentIndices=[0, 1],
            linkJointTypes=[p.JOINT_PRISMATIC] * 2,
            linkJointAxis=[[1, 0, 0], [0, 0, 1]],
            physicsClientId=client,
        )
        link = 1
        free_multibody(p, client, ball)
        p.resetJointState(ball, 0, 0.0, params.vx0, physicsClientId=client)
        p.resetJointState(ball, 1, start[2], 0.0, physicsClientId=client)
    else:
        flag = {"useMaximalCoordinates": 1} if options["coordinates"] == "maximal" else {}
        ball = p.createMultiBody(m, sphere, basePosition=start, physicsClientId=client, **flag)
        link = -1
        free_multibody(p, client, ball)
        p.resetBaseVelocity(ball, [params.vx0, 0, 0], [0, 0, 0], physicsClientId=client)
    set_inertia(p, client, ball, link, m, [0.4 * m * r * r] * 3)  # a solid sphere's
    ball_e, plane_e = product_pair(params.restitution)
    ball_mu, plane_mu = product_pair(0.0)
    p.changeDynamics(
        ball, link, restitution=ball_e, lateralFriction=ball_mu, physicsClientId=client
    )
    p.changeDynamics(
        plane, -1, restitution=plane_e, lateralFriction=plane_mu, physicsClientId=client
    )
    threshold = options["contact_processing_threshold"]
    if threshold is not None:
        links = range(-1, p.getNumJoints(ball, physicsClientId=client))
        for body, body_link in [(plane, -1), *((ball, k) for k in links)]:
            p.changeDynamics(
                body, body_link, contactProcessingThreshold=threshold, physicsClientId=client
            )

    def sample_joints():
        return (
            p.getJointState(ball, 0, physicsClientId=client),
            p.getJointState(ball, 1, physicsClientId=client),
        )

    def sample_base():
        pose = p.getBasePositionAndOrientation(ball, physicsClientId=client)
        return pose[0], p.getBaseVelocity(ball, physicsClientId=client)[0]

    def sample_forces():
        # The contact points found in the step just taken.
        return p.getContactPoints(ball, plane, link, -1, physicsClientId=client)

    def derive(samples, force_samples, dt, values):
        if link == 1:
            x, vx = stacked([joint_x[:2] for joint_x, _ in samples], 2).T
            z, vz = stacked([joint_z[:2] for _, joint_z in samples], 2).T
        else:
            x, _, z = stacked([position for position, _ in samples], 3).T
            vx, _, vz = stacked([velocity for _, velocity in samples], 3).T
        values[:, X], values[:, HEIGHT], values[:, VX], values[:, VZ] = x, z - r, vx, vz
        values[:, NORMAL_FORCE] = [normal_force(points) for points in force_samples]

    return BulletModel(sample_joints if link == 1 else sample_base, sample_forces, derive)


# --- pymunk: a Circle over a static Segment, y up --------------------------------------


def build_pymunk(pymunk, space, params: BounceParams, options) -> PymunkModel:
    """A body that cannot rotate (moment inf, a sliding point as MuJoCo's slide joints)
    with a Circle, over a static Segment of radius 0 at y = 0; elasticity and friction by
    product."""
    r = params.radius
    space.gravity = (0.0, -params.g)
    half = PYMUNK_PLANE_HALF_LENGTH
    plane = pymunk.Segment(space.static_body, (-half, 0.0), (half, 0.0), 0.0)
    body = pymunk.Body(params.mass, math.inf)
    body.position = (0.0, r + params.height)
    body.velocity = (params.vx0, 0.0)
    ball = pymunk.Circle(body, r)
    ball.elasticity, plane.elasticity = product_pair(params.restitution)
    ball.friction, plane.friction = product_pair(0.0)
    space.add(plane, body, ball)

    def sample():
        return body.position, body.velocity

    def sample_forces():
        # total_impulse of the step's contact (frictionless: all normal); its sign
        # depends on the arbiter's shape order, and a contact only pushes.
        impulses = []
        body.each_arbiter(lambda arbiter: impulses.append(arbiter.total_impulse.y))
        return impulses

    def derive(samples, force_samples, dt, values):
        x, y = stacked([position for position, _ in samples], 2).T
        vx, vy = stacked([velocity for _, velocity in samples], 2).T
        values[:, X], values[:, HEIGHT], values[:, VX], values[:, VZ] = x, y - r, vx, vy
        pushed = np.array([sum(abs(j) for j in impulses) for impulses in force_samples])
        values[:, NORMAL_FORCE] = pushed / dt

    return PymunkModel(sample, sample_forces, derive)


# --- observables -------------------------------------------------------------------


@dataclass(frozen=True)
class ExactBounce:
    """The rigid bounce of a run's params: apexes, impacts and heights (analytic/contact)."""

    params: BounceParams
    """The run's parameters."""

    def rebound_height(self, n: int) -> float:
        """Apex after the n-th impact, e^{2n} h, m."""
        p = self.params
        return float(exact.rebound_heights(p.height, p.restitution, n, g=p.g))

    def impact_times(self, count: int) -> np.ndarray:
        """Times of the first ``count`` impacts, s."""
        p = self.params
        return exact.impact_times(p.height, p.restitution, count, g=p.g)

    def height(self, times: np.ndarray) -> np.ndarray:
        """Gap between the ball and the plane at ``times``, m."""
        p = self.params
        return np.asarray(exact.bounce_trajectory(times, p.height, p.restitution, g=p.g).z)


MIN_CONTACT_STEPS = 4
"""Steps a MuJoCo contact's half period π/ω must span for semi-implicit Euler to resolve
it (ω dt ≤ π/4; its stability limit is ω dt < 2, its accuracy goes well before that)."""


class Bounces(NamedTuple):
    """The bounces of a run that are compared: those well above the contact's own size."""

    apexes: tuple[measure.Extremum, ...]
    """Rebound apexes in order, up to the first one below :attr:`floor`."""
    landings: np.ndarray
    """Landing times of the bounces before each counted apex and of the one after the
    last (as many as the run has), s."""
    floor: float
    """Lowest apex counted, m."""


def bounces(run: Measurement) -> Bounces:
    """The counted bounces of a run: apexes from the height and vertical velocity, each at
    least APEX_OVER_PENETRATION times the run's deepest penetration and high enough for a
    flight of APEX_FLIGHT_STEPS steps; the count stops at the first that is not."""
    trajectory, g = run.trajectory, run.params.g
    times, height, vz = trajectory.times, trajectory["height"], trajectory["vz"]
    dt = float(times[1] - times[0]) if len(times) > 1 else 0.0
    penetration = max(0.0, -float(np.min(height)))
    floor = max(APEX_OVER_PENETRATION * penetration, g * (APEX_FLIGHT_STEPS * dt) ** 2 / 8)
    counted = []
    for apex in measure.apexes(times, height, vz):
        if apex.value < floor:
            break
        counted.append(apex)
    landings = measure.landing_times(times, height, vz, g)[: len(counted) + 1]
    return Bounces(tuple(counted), landings, floor)


NO_DROP = "released touching the plane: no fall, no impact"


def _listed(values: np.ndarray) -> str:
    return ", ".join(f"{value:.4g}" for value in values)


def _restitution(run: Measurement) -> Comparison:
    params = run.params
    if params.height == 0:
        return Comparison.unavailable(NO_DROP)
    counted = bounces(run)
    if len(counted.landings) == 0:
        return Comparison.unavailable("the run ends before the first impact")
    if not counted.apexes:
        # No apex to count: the highest the ball rose after its first impact still bounds
        # what its restitution can be, e ≤ √(h_after/h).
        times, height = run.trajectory.times, run.trajectory["height"]
        after = height[times > counted.landings[0]]
        highest = max(0.0, float(np.max(after))) if after.size else 0.0
        note = (
            f"no rebound rose to {counted.floor:.3g} m (the counting floor); the highest point "
            f"after the first impact, {highest:.3g} m, bounds e from above: an upper bound only"
        )
        return measure.relative(math.sqrt(highest / params.height), params.restitution, note=note)
    heights = np.array([params.height, *(apex.value for apex in counted.apexes)])
    ratios = np.sqrt(heights[1:] / heights[:-1])
    note = (
        f"mean of e_i = √(h_(i+1)/h_i) over {len(ratios)} bounces with apex ≥ "
        f"{counted.floor:.3g} m: {_listed(ratios)}"
    )
    return measure.relative(float(np.mean(ratios)), params.restitution, note=note)


def _rebound_height(run: Measurement) -> Comparison:
    if run.params.height == 0:
        return Comparison.unavailable(NO_DROP)
    counted = bounces(run)
    if not counted.apexes:
        return Comparison.unavailable(f"no rebound rose to {counted.floor:.3g} m")
    n, last = len(counted.apexes), counted.apexes[-1]
    note = f"apex {n} (the last ≥ {counted.floor:.3g} m) at t = {last.time:.4g} s"
    return measure.relative(last.value, run.reference.rebound_height(n), note=note)


def _impact_times(run: Measurement) -> Comparison:
    if run.params.height == 0:
        return Comparison.unavailable(NO_DROP)
    landings = bounces(run).landings
    if len(landings) == 0:
        return Comparison.unavailable("the run ends before the first impact")
    errors = np.abs(landings - run.reference.impact_times(len(landings)))
    note = f"{len(landings)} landings; errors {_listed(errors)} s"
    return measure.deviation(landings, errors, note=note)


def _penetration(run: Measurement) -> Comparison:
    depth = np.maximum(-run.trajectory["height"], 0.0)
    return measure.deviation(run.trajectory.times, depth)


def _tangential_speed(run: Measurement) -> Comparison:
    slip = np.abs(run.trajectory["vx"] - run.params.vx0)
    return measure.deviation(run.trajectory.times, slip)


# --- the report's plan -------------------------------------------------------------

ELASTIC_BULLET = {
    "restitution_threshold": 0.0,
    "contact_processing_threshold": 0.0,
    "contact_erp": 0.0,
}
"""What an elastic bounce needs in Bullet (ENGINE_NOTES): restitution at every speed,
contacts only once touching, no penetration recovery."""

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"contact_stiffness": 1e5}),
    ("mujoco", {"contact_timeconst": 0.005}),
    ("bullet", {}),
    ("bullet", ELASTIC_BULLET),
    ("bullet", {**ELASTIC_BULLET, "coordinates": "maximal"}),
    ("bullet", {"restitution_threshold": 0.0}),
    ("bullet", {"restitution_threshold": 0.0, "contact_processing_threshold": 0.0}),
    ("pymunk", {}),
    ("pymunk", {"collision_slop": 0.0}),
    ("textbook", {}),
)
"""Each engine's default profile, then its best option set, then the instructive ones:
MuJoCo's negative solref form (k = 1e5 /s²: a contact of ~10 ms, 40 steps) and a stiffer
positive form (timeconst 5 ms: a contact of a few steps); Bullet elastic in its multibody
and its rigid body, and each of the three settings' share; pymunk without its slop."""

QUICK_OPTION_SETS = (
    ("mujoco", {}),
    ("bullet", {}),
    ("bullet", ELASTIC_BULLET),
    ("pymunk", {}),
)
"""The quick plan's: each engine's default profile, and Bullet's elastic one."""

ELASTIC = Case("elastic e = 1", {"restitution": 1.0})
INELASTIC = Case("e = 0.8", {"restitution": 0.8})


def _nominal_restitution(params: BounceParams) -> float:
    return params.restitution


def _exact_height(params: BounceParams, times: np.ndarray) -> np.ndarray:
    return ExactBounce(params).height(times)


# --- bands: what a careful user should expect of each engine (mechval.scenarios.bands) ---

BANDS = (
    Band(
        "bounce",
        "restitution",
        "mujoco",
        2e-2,
        "MuJoCo has no restitution coefficient: mechval maps e to the contact's damping "
        "ratio (PHYSICS.md §3), exact for a linear spring-damper; the impedance's "
        "nonlinearity (solimp) and the contact sampled every step make it approximate, "
        "a careful user expects e within 2 %",
    ),
    *(
        Band(
            "bounce",
            "restitution",
            engine,
            1e-3,
            f"{engine} applies e as a velocity-level impulse at the impact: exact but for "
            f"{what}, of order 1e-3 of the impact speed",
        )
        for engine, what in (
            ("pymunk", "the collision slop and the impact's place inside a step"),
            (
                "bullet",
                "its restitution threshold (0.2 m/s by default, below which it does not "
                "bounce at all) and the velocity its position correction (ERP) adds",
            ),
        )
    ),
    *(
        Band(
            "bounce",
            "impact_times",
            engine,
            5e-3,
            f"{engine}'s hard contact finds each impact within a step (0.25 ms) and its "
            "restitution error shifts later impacts: a few ms over the run's bounces",
        )
        for engine in HARD_CONTACT
    ),
    Band(
        "bounce",
        "impact_times",
        "mujoco",
        0.2,
        "MuJoCo's soft contact lasts half a period of its spring, about π x 0.02 s = 0.06 s "
        "per bounce, where the rigid reference's impact is instantaneous: three bounces in "
        "the elastic case, 0.2 s",
    ),
)

BANDS += tuple(
    Band(
        "bounce",
        "tangential_speed",
        engine,
        1e-6,
        "the plane is frictionless: every contact impulse is along the vertical normal, so "
        "the horizontal speed keeps vx0 up to rounding and the normal's own rounding",
    )
    for engine in ("mujoco", *HARD_CONTACT)
)


class Bounce(Scenario):
    """A ball dropped on a level plane: rebound heights, impact times, penetration."""

    name = "bounce"
    bands = BANDS
    version = "1"
    summary = "ball dropped on a frictionless plane; rebounds e^{2n} h, impacts in series (§3)"
    params_type = BounceParams
    default_duration = 3.0
    channels = (
        ChannelSpec("x", "m", "horizontal position of the ball's centre"),
        ChannelSpec(
            "height", "m", "gap between the ball's lowest point and the plane (< 0: inside)"
        ),
        ChannelSpec("vx", "m/s", "horizontal velocity"),
        ChannelSpec("vz", "m/s", "vertical velocity, up positive"),
        ChannelSpec(
            "normal_force",
            "N",
            "normal contact force on the ball, the engine's own (MuJoCo: a touch sensor "
            "around the ball, of the state at the start of the step; Bullet: normalForce of "
            "getContactPoints after stepSimulation; pymunk: |total_impulse|/dt of the ball's "
            "arbiters after the step)",
        ),
    )
    observables = (
        ObservableSpec(
            "restitution",
            "1",
            "mean of e_i = √(h_(i+1)/h_i) over successive apexes (h_0 the release gap), "
            f"counting apexes above {APEX_OVER_PENETRATION:g}× the run's deepest penetration "
            f"(and a flight of {APEX_FLIGHT_STEPS} steps), up to the first below; against the "
            "nominal e",
            _restitution,
            requires=("height", "vz"),
        ),
        ObservableSpec(
            "rebound_height",
            "m",
            "the last counted apex against e^{2n} h",
            _rebound_height,
            requires=("height", "vz"),
        ),
        ObservableSpec(
            "impact_times",
            "s",
            "largest |t_n − t_n,exact| of the landings (where the flight before each bounce "
            "meets the plane) of the counted bounces and the one after",
            _impact_times,
            kind=Kind.DEVIATION,
            requires=("height", "vz"),
        ),
        ObservableSpec(
            "penetration",
            "m",
            "deepest penetration of the ball into the plane (rigid contact: 0)",
            _penetration,
            kind=Kind.DEVIATION,
            requires=("height",),
        ),
        ObservableSpec(
            "tangential_speed",
            "m/s",
            "largest |vx − vx0|: a frictionless reflection keeps the tangential velocity",
            _tangential_speed,
            kind=Kind.DEVIATION,
            requires=("vx",),
        ),
    )
    builders = {"mujoco": build_mujoco, "bullet": build_bullet, "pymunk": build_pymunk}
    unsupported = {
        "textbook": "an impact is no smooth ODE in generalised coordinates: the velocity "
        "jumps at each bounce (a penalty spring would be a different, soft model)"
    }

    def check_run(self, params, dt, duration, engine, options) -> None:
        """Refuse a MuJoCo contact the step cannot resolve: the positive solref form's
        stiffness grows as 1/ζ², so e near 1 makes a contact of a few steps or less, which
        semi-implicit Euler gets wrong or blows up with (e = 0.99 at dt = 0.25 ms measured
        e = 4.8): the contact's half period π/ω must span MIN_CONTACT_STEPS steps."""
        if engine != "mujoco":
            return
        solref = mujoco_restitution_solref(
            params.restitution,
            timeconst=options["contact_timeconst"],
            stiffness=options["contact_stiffness"],
        )
        steps = math.pi / (contact_frequency(solref) * dt)
        if steps < MIN_CONTACT_STEPS:
            raise ValueError(
                f"dt = {dt!r} resolves MuJoCo's contact at restitution = {params.restitution!r} "
                f"in {steps:.2g} steps (solref {solref[0]:.4g} {solref[1]:.4g}; at least "
                f"{MIN_CONTACT_STEPS} needed): take a smaller dt, a larger "
                "mujoco.contact_timeconst or set mujoco.contact_stiffness"
            )

    def reference(self, params: BounceParams, model_info: Mapping[str, float]) -> ExactBounce:
        return ExactBounce(params)

    def initial_channels(self, params: BounceParams) -> Mapping[str, float]:
        return {"x": 0.0, "height": params.height, "vx": params.vx0, "vz": 0.0}

    def energy(self, params: BounceParams, trajectory: Trajectory) -> np.ndarray:
        """Kinetic plus potential energy from the gap (the contact's stored energy not
        counted: it dips during a soft contact)."""
        speed2 = trajectory["vx"] ** 2 + trajectory["vz"] ** 2
        return params.mass * (0.5 * speed2 + params.g * trajectory["height"])

    def energy_scale(self, params: BounceParams) -> float:
        """m g (h + r): the drop's energy, with r so that it is > 0 for h = 0."""
        return params.mass * params.g * (params.height + params.radius)

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: e = 1 and 0.8, and e in (0.5, 0.8, 1) against e, dt = 0.25 ms, 3 s each
        (five bounces at e = 0.8, ending before its t_∞ = 4.06 s). Quick: each engine's
        default profile and Bullet's elastic one, dt = 1 ms, 1 s (one bounce at e = 0.8)."""
        if quick:
            option_sets = QUICK_OPTION_SETS
            dt, duration = 1e-3, 1.0
        else:
            option_sets, dt, duration = OPTION_SETS, 2.5e-4, 3.0
        return ReportPlan(
            option_sets=option_sets,
            dt=dt,
            duration=duration,
            cases=(ELASTIC, INELASTIC),
            figure_case=INELASTIC,
            sweeps=(
                Sweep(
                    "restitution",
                    "restitution",
                    (0.5, 0.8, 1.0),
                    title="Measured restitution against nominal",
                    caption=(
                        "The restitution each engine gives against the one asked for, from "
                        "the ratio of successive apexes; the exact curve is the diagonal. "
                        "Bullet's defaults lose the bounces; MuJoCo's spring-damper mapping "
                        "lands near e."
                    ),
                    exact=_nominal_restitution,
                ),
            ),
            time_series=(
                TimeSeries(
                    "height",
                    "Height over time",
                    (
                        "The gap between ball and plane beside the exact bouncing height "
                        "(grey): a soft contact sinks into the plane and delays every "
                        "bounce by its contact time; a lost restitution shows as bounces "
                        "that die."
                    ),
                    exact=_exact_height,
                ),
            ),
            notes=NOTES,
        )


NOTES = (
    "The reference is the rigid bounce: each impact reverses the vertical velocity times "
    "e in no time, so apexes fall as e^{2n} h and impacts follow a geometric series that "
    "accumulates at t_∞ = √(2h/g)(1 + e)/(1 − e). MuJoCo's contact is soft (a spring-damper "
    "whose solref comes from e, engines/contact.py); Bullet and pymunk are rigid but detect "
    "a contact one step late, so the ball is one step of travel into the plane when its "
    "velocity is reversed.",
    f"Only bounces whose apex is at least {APEX_OVER_PENETRATION:g} times the run's deepest "
    f"penetration (and whose flight spans {APEX_FLIGHT_STEPS} steps) are compared, up to the "
    "first that is not: lower ones are of the contact's own size, and for e < 1 they are the "
    "tail before t_∞ where the exact series accumulates. Every note says how many bounces "
    "counted.",
    "Impact times are landings: where the flight before a bounce meets the plane, "
    "extrapolated along the free-flight parabola from the last sample above it. A soft "
    "contact holds the ball for its contact time, which every later landing inherits. The "
    "first landing of every engine is off by half a step: semi-implicit Euler's free fall "
    "runs half a step ahead of the parabola.",
    "MuJoCo: e = 1 cannot be given in the positive solref form (a dampratio of 0 is its "
    "mixed format, replaced by the critically damped default); it is given as the negative "
    "form with zero damping and stiffness 1/timeconst², whose soft contact sinks deep. For "
    "e < 1 both forms give the contact the damping ratio ζ(e) of §3, but §3's e(ζ) counts "
    "the contact until the penetration returns to 0, with the damper pulling at the end; "
    "MuJoCo's contact force cannot pull, so its contact ends earlier and loses less, and "
    "its measured e lies above the nominal one (the clipped spring-damper's, "
    "tests/scenarios/test_bounce.py).",
    "Bullet: with pybullet's defaults the ball does not rebound at this step, and "
    "restitution threshold 0 alone does not change that: it is the default contact "
    "processing threshold (contacts processed before the bodies touch) that takes the "
    "bounce. With the processing threshold 0 as well, the contact ERP pushes the ball out "
    "of its penetration and every bounce gains energy; with contact ERP 0 too it follows e.",
)
