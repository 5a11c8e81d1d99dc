"""A ball dropped onto a level plane, bouncing with restitution e (docs/physics.md §3).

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

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..analytic import contact as exact
from ..engines.base import stacked
from ..engines.bullet_engine import BulletModel, Link, free_body, link_chain, normal_force
from ..engines.contact import (
    DEFAULT_SOLIMP,
    mujoco_condim,
    mujoco_contact,
    mujoco_restitution_solref,
    mujoco_stiffness_damping,
    product_pair,
)
from ..engines.contact import mujoco_contact_frequency as contact_frequency
from ..engines.mujoco_engine import MujocoModel, NamedRollout
from ..engines.pymunk_engine import PymunkModel
from . import base, measure
from .bands import Band, BandRun
from .claims import (
    Between,
    Claim,
    Nuisance,
    Ratio,
    Setup,
    Sign,
    Slope,
    Unchanged,
    Vary,
)
from .plan import Case, ReportPlan, Sweep, TimeSeries

CHANNELS = (
    base.ChannelSpec("x", "m", "horizontal position of the ball's centre"),
    base.ChannelSpec(
        "height", "m", "gap between the ball's lowest point and the plane (< 0: inside)"
    ),
    base.ChannelSpec("vx", "m/s", "horizontal velocity"),
    base.ChannelSpec("vz", "m/s", "vertical velocity, up positive"),
    base.ChannelSpec(
        "normal_force",
        "N",
        "normal contact force on the ball, the engine's own (MuJoCo: a touch sensor "
        "around the ball, of the state at the start of the step; Bullet: normalForce of "
        "getContactPoints after stepSimulation; pymunk: |total_impulse|/dt of the ball's "
        "arbiters after the step)",
    ),
)
"""What every model records, in this order: the ball's position and velocity in the x–z
plane (its gap to the plane for z) and the normal force the engine reports."""

X, HEIGHT, VX, VZ, NORMAL_FORCE = base.column_indices(
    CHANNELS, "x", "height", "vx", "vz", "normal_force"
)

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

EPSILON = float(np.finfo(float).eps)
"""Double precision's relative rounding, 2.2e-16."""


@dataclass(frozen=True)
class BounceParams(base.ScenarioParams):
    """Parameters of the bouncing ball; every one a finite number."""

    height: float = base.param(
        1.0, "m", "gap between the ball and the plane at release (>= 0)", nonnegative=True
    )
    restitution: float = base.param(
        0.8, "1", "coefficient of restitution e, in [0, 1]", between=(0.0, 1.0)
    )
    vx0: float = base.param(0.5, "m/s", "horizontal speed along the frictionless plane")
    radius: float = base.param(0.1, "m", "ball radius r (> 0)", positive=True)
    mass: float = base.param(1.0, "kg", "ball mass m (> 0)", positive=True)
    g: float = base.param(9.81, "m/s²", "gravitational acceleration (> 0)", positive=True)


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
        view = NamedRollout(model, states, sensordata)
        values[:, X] = view.qpos["x"]
        values[:, HEIGHT] = view.qpos["z"] - r
        values[:, VX] = view.qvel["x"]
        values[:, VZ] = view.qvel["z"]
        values[:, NORMAL_FORCE] = view.sensor["normal_force"]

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
    inertia = (0.4 * m * r * r,) * 3  # a solid sphere's
    if options["coordinates"] == "reduced":
        slides = (
            Link("prismatic", (1.0, 0.0, 0.0)),  # massless: x only adds a degree of freedom
            Link("prismatic", (0.0, 0.0, 1.0), mass=m, inertia=inertia, shape=sphere),
        )
        ball = link_chain(p, client, slides)
        link = 1
        p.resetJointState(ball, 0, 0.0, params.vx0, physicsClientId=client)
        p.resetJointState(ball, 1, start[2], 0.0, physicsClientId=client)
    else:
        maximal = options["coordinates"] == "maximal"
        ball = free_body(
            p, client, mass=m, position=start, maximal=maximal, shape=sphere, inertia=inertia
        )
        link = -1
        p.resetBaseVelocity(ball, [params.vx0, 0, 0], [0, 0, 0], physicsClientId=client)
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


BUILDERS = base.Builders(mujoco=build_mujoco, bullet=build_bullet, pymunk=build_pymunk)
"""The model in each engine."""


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


def bounces(run: base.Measurement) -> Bounces:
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


def _restitution(run: base.Measurement) -> base.Comparison:
    params = run.params
    if params.height == 0:
        return base.Comparison.unavailable(NO_DROP)
    counted = bounces(run)
    if len(counted.landings) == 0:
        return base.Comparison.unavailable("the run ends before the first impact")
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


def _rebound_height(run: base.Measurement) -> base.Comparison:
    if run.params.height == 0:
        return base.Comparison.unavailable(NO_DROP)
    counted = bounces(run)
    if not counted.apexes:
        return base.Comparison.unavailable(f"no rebound rose to {counted.floor:.3g} m")
    n, last = len(counted.apexes), counted.apexes[-1]
    note = f"apex {n} (the last ≥ {counted.floor:.3g} m) at t = {last.time:.4g} s"
    return measure.relative(last.value, run.reference.rebound_height(n), note=note)


def _impact_times(run: base.Measurement) -> base.Comparison:
    if run.params.height == 0:
        return base.Comparison.unavailable(NO_DROP)
    landings = bounces(run).landings
    if len(landings) == 0:
        return base.Comparison.unavailable("the run ends before the first impact")
    errors = np.abs(landings - run.reference.impact_times(len(landings)))
    note = f"{len(landings)} landings; errors {_listed(errors)} s"
    return measure.deviation(landings, errors, note=note)


def _penetration(run: base.Measurement) -> base.Comparison:
    depth = np.maximum(-run.trajectory["height"], 0.0)
    return measure.deviation(run.trajectory.times, depth)


def _tangential_speed(run: base.Measurement) -> base.Comparison:
    slip = np.abs(run.trajectory["vx"] - run.params.vx0)
    return measure.deviation(run.trajectory.times, slip)


# --- the report's plan -------------------------------------------------------------

ELASTIC_BULLET = {
    "restitution_threshold": 0.0,
    "contact_processing_threshold": 0.0,
    "contact_erp": 0.0,
}
"""What an elastic bounce needs in Bullet (engines/bullet_engine.py): restitution at every speed,
contacts only once touching, no penetration recovery."""

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"contact_stiffness": 1e5}),
    ("mujoco", {"contact_timeconst": 0.002}),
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
MuJoCo at its default stiffness 1/0.02² (a contact of π/50 s = 63 ms, 250 steps), at k =
1e5 /s² (10 ms, 40 steps) and at 1/0.002² (6.3 ms, 25 steps); Bullet elastic in its
multibody and its rigid body, and each of the three settings' share; pymunk without its
slop."""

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


# --- the bands' error model: the run's bounces, one impact law per engine ---------------

D0 = DEFAULT_SOLIMP[0]
"""MuJoCo's impedance at first touch (solimp's d0): the share of gravity its contact takes
at once, a jump in the force at every entry."""


class Impact(NamedTuple):
    """One impact of an engine's contact law, entered at speed v (the error model's step)."""

    ratio: float
    """Speed leaving the plane over speed reaching it."""
    duration: float
    """Time below the plane, s (a rigid engine's reversal a step late, a soft contact's)."""
    depth: float
    """Deepest penetration, m."""
    bias: float
    """A relative error of ``ratio`` of unknown sign (adds up over bounces)."""
    spread: float
    """RMS of the relative error of ``ratio`` that depends on where in a step the impact
    falls (adds up in quadrature over bounces)."""


def _mujoco_impact(params: BounceParams, dt: float, options: Mapping) -> Callable:
    """MuJoCo's contact (engines/contact.py: the soft constraint's law, force clipped at 0,
    gravity's share 1 − d in contact, solimp's ramp) integrated in continuous time, and what
    the semi-implicit Euler step adds: at entry the force jumps by b v + d0 g (the damper
    and gravity's share) and is felt from the first step inside, a random fraction of a
    step late: RMS (b + d0 g/v) dt/√12 of the exit speed (for e = 1 also at the exit, where
    the force falls from d0 g to 0: d0 g dt/(v√6)); and the damped spring's first-order
    step error |ln e| ζ ω dt/(2(1 − ζ²)) (semi-implicit Euler's decay per step √(1 − 2ζωh))."""
    solref = mujoco_restitution_solref(
        params.restitution,
        timeconst=options["contact_timeconst"],
        stiffness=options["contact_stiffness"],
    )
    stiffness, damping = mujoco_stiffness_damping(solref)
    omega = math.sqrt(stiffness)
    zeta = min(damping / (2 * omega), 0.9)
    log_e = math.log(params.restitution) if params.restitution > 0 else 0.0  # e = 0: ζ = 1
    step_bias = abs(log_e) * zeta * omega * dt / (2 * (1 - zeta**2))

    def impact(v: float) -> Impact:
        contact = mujoco_contact(v, solref, g=params.g)
        if damping == 0:
            spread = D0 * params.g / v * dt / math.sqrt(6)
        else:
            spread = (damping + D0 * params.g / v) * dt / math.sqrt(12)
        return Impact(
            contact.restitution, contact.duration, contact.peak_penetration, step_bias, spread
        )

    return impact


def _rigid_impact(params: BounceParams, dt: float, late_gravity: float) -> Callable:
    """A rigid engine's impact: found at the first step inside the plane, a fraction φ of a
    step after the crossing (φ = ½ on average), at depth φ v dt and speed v + φ g dt, and
    reversed there to e times that speed (plus e g dt where the engine applies restitution to
    the velocity after the step's gravity, ``late_gravity`` = 1: Bullet); the ball then
    rises from that depth. Leaving the plane at √((e v_d)² − 2 g φ v dt), its ratio is
    e (1 + (g dt/v)(late_gravity + φ (1 − 1/e²))) to first order, and it spent φ dt (1 + 1/e)
    below the plane. The phase φ spreads the ratio by (g dt/v)|1 − 1/e²|/√12; what is left
    at e = 1 (pymunk) is of second order, (g dt/v)²."""
    e, g = params.restitution, params.g

    def impact(v: float) -> Impact:
        step = g * dt / v
        if e == 0:
            return Impact(0.0, dt / 2, v * dt / 2, 0.0, 0.0)
        depth_term = 1 - 1 / e**2
        return Impact(
            e * (1 + step * (late_gravity + depth_term / 2)),
            dt * (1 + 1 / e) / 2,
            v * dt / 2,
            step * step,
            step * abs(depth_term) / math.sqrt(12),
        )

    return impact


BULLET_ERP_GAIN = 0.05
"""Relative restitution Bullet adds with its default contact ERP (restitution threshold
and contact processing threshold 0): its position correction pushes the ball out of its
one-step penetration with a velocity of its own, a few per cent of the rebound at the
report's step. A measured property of the engine, not derived: the claim
bullet-contact-erp-gain measures it at e = 1, 0.8 and 0.5 (its evidence gives the gains)."""


def _bullet_erp_impact(params: BounceParams, dt: float) -> Callable:
    """Bullet with its contact ERP: the elastic impact's excess and the ERP's push-out."""
    elastic = _rigid_impact(params, dt, 1.0)

    def impact(v: float) -> Impact:
        rigid = elastic(v)
        return rigid._replace(ratio=rigid.ratio * (1 + BULLET_ERP_GAIN))

    return impact


class Prediction(NamedTuple):
    """The errors a run's observables should have: the exact bounce replayed with the
    engine's impact law (:class:`Impact`), counted as :func:`bounces` counts them."""

    restitution: float
    """Relative error of the restitution."""
    rebound_height: float
    """Relative error of the last counted apex."""
    impact_times: float
    """Largest landing-time error of the compared landings, s."""
    penetration: float
    """Deepest penetration, m."""


COUNT_MARGIN = 0.1
"""An apex within this share of the counting floor may fall on either side of it in the
run (the floor is 5 times the sampled depth): the landing and apex errors are predicted for
the larger count."""


def predict(params: BounceParams, dt: float, duration: float, impact: Callable) -> Prediction:
    """Replay the bounce with ``impact`` at each landing (impact speeds from its ratios),
    count the apexes above the floor :func:`bounces` uses (from the predicted depth) and
    inside the run, and read each observable's predicted error: the mean ratio against e
    (its bias and spread added), the last apex against e^{2n} h, the landings against the
    exact series (plus the first landing's half step: semi-implicit Euler's free fall runs
    dt/2 ahead of the parabola; and the flights lengthened by the ratios' errors)."""
    g, e = params.g, params.restitution
    v1 = math.sqrt(2 * g * params.height)
    if v1 == 0:  # released on the plane: nothing to compare
        return Prediction(0.0, 0.0, 0.0, 0.0)
    exact_landings = exact.impact_times(params.height, e, 64, g=g)
    speed, landing = v1, float(exact_landings[0])
    impacts, apexes, landings = [], [], [landing]
    for _ in range(len(exact_landings) - 1):
        hit = impact(speed)
        impacts.append(hit)
        leaving = hit.ratio * speed
        if leaving == 0 or landing + hit.duration + leaving / g >= duration:
            break  # no rebound, or its apex is after the run
        apexes.append(leaving**2 / (2 * g))
        landing += hit.duration + 2 * leaving / g
        landings.append(landing)
        speed = leaving
    depth = max(hit.depth for hit in impacts)
    floor = max(APEX_OVER_PENETRATION * depth, g * (APEX_FLIGHT_STEPS * dt) ** 2 / 8)

    def count(share: float) -> int:
        return next((n for n, apex in enumerate(apexes) if apex < share * floor), len(apexes))

    def rebound(n: int) -> float:
        used = impacts[: max(n, 1)]
        if e == 0:  # the reference apex is 0: the error is the apex, m
            return apexes[n - 1] if n else 0.0
        ratios = np.array([hit.ratio for hit in used]) / e
        spread = math.sqrt(sum(hit.spread**2 for hit in used))
        return abs(float(np.prod(ratios**2)) - 1) + 2 * (sum(hit.bias for hit in used) + spread)

    counted, most = count(1.0), count(1.0 - COUNT_MARGIN)
    used = impacts[: max(counted, 1)]  # none counted: the first rebound bounds e
    ratios = np.array([hit.ratio for hit in used])
    share = float(np.mean([hit.bias for hit in used])) + math.sqrt(
        sum(hit.spread**2 for hit in used)
    ) / len(used)
    if e > 0:
        restitution = abs(float(np.mean(ratios)) / e - 1) + share
    else:  # the reference is 0: the error is the rebound's own ratio, absolute
        restitution = float(np.mean(ratios)) * (1 + share)
    compared = [t for t in landings[: most + 1] if t < duration]
    drift, errors = 0.0, []
    for n, t in enumerate(compared):
        errors.append(abs(t - exact_landings[n]) + dt / 2 + drift)
        if n < len(impacts):  # the next flight inherits this impact's error
            hit = impacts[n]
            drift += 2 * hit.ratio * v1 * e**n / g * (hit.bias + hit.spread)
    return Prediction(
        restitution,
        max(rebound(counted), rebound(most)),
        max(errors, default=dt / 2),
        depth,
    )


@functools.lru_cache(maxsize=1024)
def _predicted(
    engine: str, params: BounceParams, dt: float, duration: float, options
) -> Prediction:
    chosen = dict(options)
    if engine == "mujoco":
        impact = _mujoco_impact(params, dt, chosen)
    elif engine == "pymunk":
        impact = _rigid_impact(params, dt, 0.0)
    elif chosen.get("contact_erp") == 0.0:
        impact = _rigid_impact(params, dt, 1.0)
    else:
        impact = _bullet_erp_impact(params, dt)
    return predict(params, dt, duration, impact)


def prediction(engine: str, run: BandRun) -> Prediction:
    """The :class:`Prediction` of a band's run (cached: a report judges many records)."""
    options = tuple(sorted((k, v) for k, v in run.options.items()))
    return _predicted(engine, run.p, run.dt, run.duration, options)


def _predicts(engine: str, observable: str) -> Callable[[BandRun], float]:
    return lambda run: getattr(prediction(engine, run), observable)


# --- bands: predictions, each with its model ----------------------------------------------

BULLET_ELASTIC = ELASTIC_BULLET
BULLET_ERP = {
    "restitution_threshold": 0.0,
    "contact_processing_threshold": 0.0,
    "contact_erp": None,
}
BULLET_SPECULATIVE = {"contact_processing_threshold": None, "contact_erp": None}

BULLET_SPECULATIVE_DT = 2.5e-4
"""s: the largest step at which pybullet's default contact processing threshold is seen to
take the bounce (the claims bullet-defaults-*): at 1 ms the first bounce comes back."""

PYMUNK_MEASURED_DT = 5e-4
"""s: the largest step of the claim pymunk-elastic-second-order. At larger steps pymunk's
default profile returns e = 1 to ~1e-10, far below the (g dt/v)² it leaves at these."""

MUJOCO_MODEL = (
    "the bounce replayed with MuJoCo's contact law (engines/contact.py mujoco_contact: "
    "force clipped at 0, gravity's share 1 − d in contact, solimp's ramp), ζ from the "
    "clipped law; plus the step's (b + d0 g/v) dt/√12 per bounce"
)
RIGID_MODEL = (
    "the bounce replayed with e (1 + (g dt/v)(a + (1 − 1/e²)/2)) per impact (a = 1 Bullet, "
    "0 pymunk), spread (g dt/v) abs(1 − 1/e²)/√12, (g dt/v)² left at e = 1"
)


def _band(observable: str, engine: str, reason: str, **fields) -> Band:
    """A band of this scenario; its prediction the replayed bounce's (:func:`prediction`)
    unless ``fields`` give another."""
    fields.setdefault("predicted", _predicts(engine, observable))
    return Band("bounce", observable, engine, reason=reason, **fields)


BANDS = (
    _band(
        "restitution",
        "mujoco",
        "MuJoCo's soft contact, with ζ from the clipped spring-damper (its force cannot "
        "pull), rebounds at e but for gravity, whose share 1 − d acts during the contact and "
        "whose share d delays the release: the softer the contact, the lower e comes out "
        "(the step adds the force's jump at entry, b v + d0 g, felt a random fraction of a "
        "step late)",
        model=MUJOCO_MODEL,
        known_limit="a soft contact under gravity: e below the asked one by gravity's share",
        claim="mujoco-gravity-share",
    ),
    _band(
        "restitution",
        "bullet",
        "restitution at every speed (threshold 0), contacts only once touching "
        "(processing threshold 0), no position correction (contact ERP 0): Bullet finds "
        "the contact a step late and sets the rebound to e times the velocity after the "
        "step's gravity, e g dt/v too fast, first order in dt",
        options=BULLET_ELASTIC,
        model=RIGID_MODEL + ", a = 1",
        claim="bullet-elastic-first-order",
    ),
    _band(
        "restitution",
        "bullet",
        "restitution at every speed and contacts only once touching, but Bullet's own "
        "contact ERP: its position correction pushes the ball out of its penetration, every "
        "bounce gains a few per cent",
        options=BULLET_ERP,
        model=f"the elastic model times 1 + {BULLET_ERP_GAIN:g} (the measured ERP gain)",
        known_limit="Bullet's default contact ERP adds energy at each bounce",
        claim="bullet-contact-erp-gain",
    ),
    _band(
        "restitution",
        "bullet",
        "Bullet's default contact processing threshold makes a contact before the "
        "ball touches and stops it there: no rebound at any restitution threshold, the "
        "restitution lost",
        options=BULLET_SPECULATIVE,
        dt_max=BULLET_SPECULATIVE_DT,
        predicted=lambda run: 1.0,
        model="1: the bounce lost (the ball rests on its speculative contact)",
        known_limit="pybullet's default contact processing threshold takes the bounce",
        claim="bullet-processing-threshold-takes-the-bounce",
    ),
    _band(
        "restitution",
        "pymunk",
        "Chipmunk finds the contact a step late, the ball a fraction of a step of "
        "travel into the plane, and reverses it there at e times its speed: the ball rises "
        "from below the plane, e below the asked one by (g dt/2v)(1/e² − 1); nothing of it "
        "at e = 1 but a second-order rest (up to dt = 5e-4 s: at larger steps its default "
        "profile keeps e = 1 far closer, a case the model does not cover); the collision "
        "slop does not change it",
        dt_max=PYMUNK_MEASURED_DT,
        model=RIGID_MODEL + ", a = 0",
        claim="pymunk-rises-from-below",
    ),
    *(
        _band(
            "rebound_height",
            engine,
            "the last counted apex carries every counted bounce's restitution error "
            "twice (a height goes as the square of the speed): the restitution band's "
            "causes, compounded",
            options=options,
            dt_max=PYMUNK_MEASURED_DT if engine == "pymunk" else math.inf,
            model="(Π r_i/e)² − 1 of the replayed bounce's ratios r_i, with twice their bias "
            "and spread",
            known_limit=limit,
            claim=claim,
        )
        for engine, options, limit, claim in (
            (
                "mujoco",
                {},
                "a soft contact under gravity: e below the asked one by gravity's share",
                "mujoco-gravity-share",
            ),
            ("bullet", BULLET_ELASTIC, "", "bullet-elastic-first-order"),
            (
                "bullet",
                BULLET_ERP,
                "Bullet's default contact ERP adds energy at each bounce",
                "bullet-contact-erp-gain",
            ),
            ("pymunk", {}, "", "pymunk-rises-from-below"),
        )
    ),
    _band(
        "impact_times",
        "mujoco",
        "MuJoCo's soft contact holds the ball for its contact time, of its spring's "
        "half period π/√k (the release before the spring's length, the ramp and gravity "
        "change it a little), which every later landing inherits; the first landing is "
        "half a step early",
        model="the landings of the replayed bounce (MuJoCo's contact times) against the exact "
        "series, plus dt/2",
        known_limit="a soft contact's contact time",
        claim="mujoco-contact-time",
    ),
    *(
        _band(
            "impact_times",
            engine,
            f"{engine} reverses the ball a step late, below the plane, and every later "
            "landing inherits that delay and its restitution error's change of the flights; "
            "the first landing is half a step early",
            options=options,
            model="the landings of the replayed bounce (φ dt (1 + 1/e) below the plane per "
            "impact) against the exact series, plus dt/2",
            claim=f"first-landing-half-step-{engine}",
        )
        for engine, options in (("bullet", BULLET_ELASTIC), ("bullet", BULLET_ERP), ("pymunk", {}))
    ),
    _band(
        "impact_times",
        "bullet",
        "the ball never leaves its speculative contact: one landing, half a step early",
        options=BULLET_SPECULATIVE,
        dt_max=BULLET_SPECULATIVE_DT,
        predicted=lambda run: run.dt / 2,
        model="dt/2 (semi-implicit Euler's free fall)",
        claim="first-landing-half-step-bullet",
    ),
    _band(
        "penetration",
        "mujoco",
        "MuJoCo's contact is a spring: the ball sinks by its dynamic compression, "
        "≈ v/√k at impact speed v (undamped, about its small static compression (1 − d) g/k), "
        "less with the damper: 8.9 cm at MuJoCo's default stiffness 1/0.02² and e = 1",
        model="the deepest penetration of MuJoCo's contact law at the first impact",
        known_limit="a soft contact's compression",
        claim="mujoco-penetration-compression",
    ),
    *(
        _band(
            "penetration",
            engine,
            f"{engine} finds the contact at the first step inside the plane: the ball "
            "is up to one step of travel, v dt, into it",
            options=options,
            model="v dt/2 at the first impact's speed v",
            claim=f"rigid-penetration-one-step-{engine}",
        )
        for engine, options in (("bullet", BULLET_ELASTIC), ("pymunk", {}))
    ),
    _band(
        "tangential_speed",
        "pymunk",
        "pymunk's plane is a Segment 2e6 m long: its closest point to the ball is "
        "rounded by about 1e6 ε, which tilts the contact normal by 1e6 ε/r and gives each "
        "impulse (1 + e) v a horizontal share",
        predicted=lambda run: (
            (1 + run.p.restitution)
            * math.sqrt(2 * run.p.g * run.p.height)
            * PYMUNK_PLANE_HALF_LENGTH
            * EPSILON
            / run.p.radius
        ),
        model="(1 + e) v 1e6 ε/r at the first impact's speed v",
        claim="pymunk-tangential-rounding",
    ),
    *(
        _band(
            "tangential_speed",
            engine,
            f"{engine}'s plane is an exactly level box or plane with normal (0, 0, 1): "
            "every contact impulse is vertical, and the frictionless plane gives no "
            "tangential impulse at all, so vx keeps vx0 to the bit",
            predicted=lambda run: 0.0,
            model="exactly 0 (no impulse has a horizontal part)",
        )
        for engine in ("mujoco", "bullet")
    ),
)


# --- claims: every cause and scaling the page states, with the runs that check it -------

FAST = {"stepping": "rollout"}
"""MuJoCo's C rollout, bit-identical to the step loop (tests/scenarios/test_bounce.py): the
fine-step claims' runs in a fraction of the time."""


def _first_release(records) -> tuple[bool, str]:
    """The contact force is never negative, and it falls to 0 while the ball is still below
    the plane, at the depth the clipped law gives (mujoco_contact's release_depth)."""
    (record,) = records
    trajectory = record.trajectory
    force, height = trajectory["normal_force"], trajectory["height"]
    inside = np.flatnonzero(height < 0)
    contact = inside[: int(np.argmax(np.diff(inside) > 1)) or len(inside)]  # first contact
    deepest = contact[int(np.argmin(height[contact]))]
    # The touch sensor reads the state at the start of a step: the force of row k acts
    # from row k; the first row after the deepest whose force is 0 is the release.
    after = np.arange(deepest, contact[-1] + 1)
    released = after[force[after] <= 0]
    params = record.spec.validated_params()
    solref = (record.model_info["solref_0"], record.model_info["solref_1"])
    model = mujoco_contact(math.sqrt(2 * params.g * params.height), solref, g=params.g)
    if not released.size:
        return False, "the force never fell to 0 while the ball was below the plane"
    depth = -float(height[released[0]])
    holds = float(np.min(force)) >= 0 and depth > 0 and abs(depth / model.release_depth - 1) < 0.2
    return holds, (
        f"smallest force {float(np.min(force)):.3g} N; released at depth {depth:.4g} m below "
        f"the plane (the clipped law: {model.release_depth:.4g} m), {len(after) - 1} steps "
        "after the deepest point"
    )


def _matches_the_model(records) -> tuple[bool, str]:
    """The first bounce's restitution against the model's (mujoco_contact: clipped, with
    gravity's share and solimp's ramp), and against §3's unclipped law."""
    (record,) = records
    params = record.spec.validated_params()
    solref = (record.model_info["solref_0"], record.model_info["solref_1"])
    model = mujoco_contact(math.sqrt(2 * params.g * params.height), solref, g=params.g)
    measured = record.observables["restitution"].measured
    unclipped = float(
        exact.restitution_from_damping_ratio(
            mujoco_stiffness_damping(solref)[1] / (2 * math.sqrt(-solref[0]))
        )
    )
    off = abs(measured / model.restitution - 1)
    return off < 2e-3, (
        f"measured {measured:.6g}, the clipped model {model.restitution:.6g} (off by "
        f"{off:.2g}); the unclipped law of the same ζ gives {unclipped:.4g}, asked "
        f"{params.restitution:g}"
    )


def _within_step_bound(records) -> tuple[bool, str]:
    """Each run's restitution error at most d0 g dt/v (the entry's force jump, a whole step
    late at worst)."""
    shares = []
    for record in records:
        params = record.spec.validated_params()
        bound = D0 * params.g * record.spec.dt / math.sqrt(2 * params.g * params.height)
        shares.append(record.observables["restitution"].rel_error / bound)
    listed = ", ".join(f"{share:.2g}" for share in shares)
    return max(shares) <= 1, f"error / (d0 g dt/v) = {listed} at dt = " + ", ".join(
        f"{record.spec.dt:g}" for record in records
    )


def _erp_gain(records) -> tuple[bool, str]:
    """The signed relative restitution error of every run in [0.02, 0.1]."""
    gains = [
        r.observables["restitution"].measured / r.spec.params["restitution"] - 1 for r in records
    ]
    listed = ", ".join(f"{gain:+.3g}" for gain in gains)
    return all(0.02 <= gain <= 0.1 for gain in gains), f"relative gains {listed}"


def _half_step(records) -> tuple[bool, str]:
    """The first landing's error over dt in [0.45, 0.55] at every dt."""
    shares = [r.observables["impact_times"].measured / r.spec.dt for r in records]
    listed = ", ".join(f"{share:.4g}" for share in shares)
    return all(0.45 <= share <= 0.55 for share in shares), f"error / dt = {listed}"


def _one_step_deep(records) -> tuple[bool, str]:
    """The deepest penetration over v dt in (0, 1] at every dt (v the impact speed)."""
    shares = []
    for record in records:
        params = record.spec.validated_params()
        travel = math.sqrt(2 * params.g * params.height) * record.spec.dt
        shares.append(record.observables["penetration"].measured / travel)
    listed = ", ".join(f"{share:.3g}" for share in shares)
    return all(0 < share <= 1 for share in shares), f"penetration / (v dt) = {listed}"


def _one_over_root_k(
    name: str,
    text: str,
    setup: Setup,
    observable: str,
    *,
    stiffnesses=(2500.0, 1e4, 1e5),
    tolerance: float = 0.1,
    **fields,
) -> Claim:
    """A claim that ``observable`` of MuJoCo's soft contact falls as 1/√k over the contact
    stiffnesses k (a slope of −½ in log–log)."""
    varied = Vary("option:contact_stiffness", stiffnesses)
    return Claim(name, text, setup, varied, observable, Slope(-0.5, tolerance), **fields)


CLAIM_DTS = (1e-3, 5e-4, 2.5e-4)
"""s: the steps of the claims that scale with dt, each half the one before."""


def _over_dts(name, text, engine, duration, params, *expectation, options=None, **fields):
    """A claim on runs of ``engine`` at each of CLAIM_DTS (the first the base) for
    ``duration`` with ``params`` and ``options``; ``expectation`` (an observable and what
    it must do) or a judge in ``fields``."""
    setup = Setup(engine, CLAIM_DTS[0], duration, params, options or {})
    return Claim(name, text, setup, Vary("dt", CLAIM_DTS), *expectation, **fields)


ONE_LANDING = 0.5
"""s: a run that ends after the first landing (at 0.4515 s) and before any rebound's apex."""

FIRST_CONTACT = 0.6
"""s: a run that ends after the first contact, before the second landing."""

CLAIMS = (
    Claim(
        "mujoco-contact-cannot-pull",
        "MuJoCo's contact force cannot pull: the ball leaves when the spring-damper force "
        "reaches zero, below the plane, before the spring returns to its length",
        Setup(
            "mujoco",
            2.5e-4,
            FIRST_CONTACT,
            {"restitution": 0.5},
            {"contact_stiffness": 1e5},
        ),
        judge=_first_release,
        keep_trajectory=True,
    ),
    Claim(
        "mujoco-clipped-model",
        "MuJoCo's contact is the clipped spring-damper with gravity's share 1 − d in "
        "contact (engines/contact.py mujoco_contact): at a fine step its restitution is "
        "the model's",
        Setup("mujoco", 1e-5, 0.9, {"restitution": 0.5}, {"contact_stiffness": 1e5, **FAST}),
        judge=_matches_the_model,
    ),
    _one_over_root_k(
        "mujoco-gravity-share",
        "with ζ from the clipped law, what is left of MuJoCo's restitution error is "
        "gravity's during the contact: it falls as 1/√k with the contact's stiffness",
        Setup("mujoco", 2.5e-5, 1.0, {"restitution": 0.8}, FAST),
        "restitution",
        stiffnesses=(2500.0, 1e4, 4e4),
        tolerance=0.2,
    ),
    Claim(
        "mujoco-continuous-at-e1",
        "MuJoCo's e → solref mapping is continuous at e = 1: e = 0.999 and e = 1 give the "
        "same contact",
        Setup("mujoco", 2.5e-4, FIRST_CONTACT, {"restitution": 1.0}),
        Vary("param:restitution", (1.0, 0.999)),
        "penetration",
        Unchanged(0.01),
        quantity="measured",
    ),
    _one_over_root_k(
        "mujoco-penetration-compression",
        "MuJoCo's penetration is its spring's compression, ≈ v/√k: it falls as 1/√k",
        Setup("mujoco", 2.5e-4, FIRST_CONTACT, {"restitution": 1.0}),
        "penetration",
        quantity="measured",
    ),
    _one_over_root_k(
        "mujoco-contact-time",
        "MuJoCo's soft contact holds the ball for its spring's half period π/√k, which the "
        "next landing inherits: the landing error falls as 1/√k",
        Setup("mujoco", 2.5e-4, 1.5, {"restitution": 1.0}),
        "impact_times",
    ),
    _over_dts(
        "mujoco-elastic-step-error",
        "MuJoCo's e = 1 error is its step's: at most d0 g dt/v (the force's jump by d0 g "
        "at entry, felt up to a step late)",
        "mujoco",
        3.0,
        {"restitution": 1.0},
        judge=_within_step_bound,
    ),
    _over_dts(
        "bullet-elastic-first-order",
        "Bullet's restitution excess with threshold 0, processing threshold 0 and contact "
        "ERP 0 is e g dt/v, first order in dt",
        "bullet",
        1.5,
        {"restitution": 1.0},
        "restitution",
        Slope(1, 0.1),
        options=ELASTIC_BULLET,
    ),
    Claim(
        "bullet-contact-erp-gain",
        f"with its default contact ERP Bullet's every bounce gains a few per cent "
        f"(restitution threshold and processing threshold 0): the bands' {BULLET_ERP_GAIN:g}",
        Setup(
            "bullet",
            2.5e-4,
            3.0,
            {"restitution": 1.0},
            {"restitution_threshold": 0.0, "contact_processing_threshold": 0.0},
        ),
        Vary("param:restitution", (1.0, 0.8, 0.5)),
        judge=_erp_gain,
    ),
    Claim(
        "bullet-processing-threshold-takes-the-bounce",
        "with restitution threshold 0 alone Bullet still loses the bounce: its default "
        "contact processing threshold takes it",
        Setup("bullet", 2.5e-4, 3.0, {"restitution": 1.0}, {"restitution_threshold": 0.0}),
        Vary("option:contact_processing_threshold", (None, 0.0)),
        "restitution",
        Ratio(0.0, 0.1),
    ),
    Claim(
        "bullet-defaults-lose-the-bounce",
        "with pybullet's defaults the ball does not rebound at the report's step: the "
        "restitution is lost",
        Setup("bullet", BULLET_SPECULATIVE_DT, 3.0, {"restitution": 1.0}),
        Vary("param:restitution", (1.0, 0.8)),
        "restitution",
        Between(0.9, 1.0),
    ),
    Claim(
        "bullet-defaults-bounce-at-coarse-steps",
        "pybullet's defaults lose the bounce at the report's step only: at 1 ms the first "
        "bounce comes back",
        Setup("bullet", BULLET_SPECULATIVE_DT, 1.0, {"restitution": 1.0}),
        Vary("dt", (BULLET_SPECULATIVE_DT, 1e-3)),
        "restitution",
        Ratio(0.0, 0.1),
    ),
    Claim(
        "pymunk-rises-from-below",
        "pymunk reverses the ball below the plane, so for e < 1 it rebounds below e",
        Setup("pymunk", 2.5e-4, 3.0, {"restitution": 0.8}),
        Vary("param:restitution", (0.8, 0.5)),
        "restitution",
        Sign(-1),
        quantity="signed",
    ),
    Claim(
        "pymunk-elastic-second-order",
        "pymunk's e = 1 error has no first-order part: it is second order in dt",
        Setup("pymunk", PYMUNK_MEASURED_DT, 3.0, {"restitution": 1.0}),
        Vary("dt", (PYMUNK_MEASURED_DT, 2.5e-4, 1.25e-4)),
        "restitution",
        Slope(2, 0.3),
    ),
    Claim(
        "pymunk-slop-keeps-e",
        "pymunk's collision slop does not change its restitution",
        Setup("pymunk", 2.5e-4, 3.0, {"restitution": 0.8}),
        Vary("option:collision_slop", (0.1, 0.0, 0.01)),
        "restitution",
        Unchanged(0.05),
    ),
    Claim(
        "pymunk-tangential-rounding",
        "pymunk's tangential error is its plane's rounding, 1e6 ε/r of the normal: ten times "
        "larger for a ten times smaller ball",
        Setup("pymunk", 2.5e-4, 3.0, {"restitution": 1.0}),
        Vary("param:radius", (0.1, 0.01)),
        "tangential_speed",
        Ratio(3.0, 30.0),
    ),
    *(
        _over_dts(
            f"rigid-penetration-one-step-{engine}",
            f"{engine} finds the contact at the first step inside the plane: the ball is up to "
            "one step of travel, v dt, into it",
            engine,
            ONE_LANDING,
            {"restitution": 1.0},
            options=options,
            judge=_one_step_deep,
        )
        for engine, options in (("bullet", ELASTIC_BULLET), ("pymunk", {}))
    ),
    *(
        _over_dts(
            f"first-landing-half-step-{engine}",
            f"{engine}'s first landing is half a step early: semi-implicit Euler's free fall "
            "runs dt/2 ahead of the parabola",
            engine,
            ONE_LANDING,
            {},
            options=options,
            judge=_half_step,
        )
        for engine, options in (("mujoco", {}), ("bullet", ELASTIC_BULLET), ("pymunk", {}))
    ),
)

NUISANCES = (
    Nuisance(
        "radius",
        "the ball's radius: the reference bounces a point (the gap is what falls), and every "
        "model slides the ball without spin, its contact along the vertical through its "
        "centre",
        engines=("mujoco", "bullet", "pymunk"),
        observables=("restitution",),
        low=0.01,
        high=1.0,
        dt=2.5e-4,
        duration=2.0,
        case={"restitution": 0.8},
        options={"bullet": ELASTIC_BULLET, "mujoco": {"contact_stiffness": 1e5}},
        floor={"restitution": 1e-5},
    ),
)


class Bounce(base.Scenario):
    """A ball dropped on a level plane: rebound heights, impact times, penetration."""

    name = "bounce"
    bands = BANDS
    claims = CLAIMS
    nuisances = NUISANCES
    version = "2"
    summary = "ball dropped on a frictionless plane; rebounds e^{2n} h, impacts in series (§3)"
    params_type = BounceParams
    default_duration = 3.0
    builders = BUILDERS
    unsupported = {
        "textbook": "an impact is no smooth ODE in generalised coordinates: the velocity "
        "jumps at each bounce (a penalty spring would be a different, soft model)"
    }
    channels = CHANNELS
    observables = (
        base.ObservableSpec(
            "restitution",
            "1",
            "mean of e_i = √(h_(i+1)/h_i) over successive apexes (h_0 the release gap), "
            f"counting apexes above {APEX_OVER_PENETRATION:g}× the run's deepest penetration "
            f"(and a flight of {APEX_FLIGHT_STEPS} steps), up to the first below; against the "
            "nominal e",
            _restitution,
            requires=("height", "vz"),
        ),
        base.ObservableSpec(
            "rebound_height",
            "m",
            "the last counted apex against e^{2n} h",
            _rebound_height,
            requires=("height", "vz"),
        ),
        base.ObservableSpec(
            "impact_times",
            "s",
            "largest |t_n − t_n,exact| of the landings (where the flight before each bounce "
            "meets the plane) of the counted bounces and the one after",
            _impact_times,
            kind=base.Kind.DEVIATION,
            requires=("height", "vz"),
        ),
        base.ObservableSpec(
            "penetration",
            "m",
            "deepest penetration of the ball into the plane (rigid contact: 0)",
            _penetration,
            kind=base.Kind.DEVIATION,
            requires=("height",),
        ),
        base.ObservableSpec(
            "tangential_speed",
            "m/s",
            "largest |vx − vx0|: a frictionless reflection keeps the tangential velocity",
            _tangential_speed,
            kind=base.Kind.DEVIATION,
            requires=("vx",),
        ),
    )

    def check_run(self, params, dt, duration, engine, options) -> None:
        """Refuse a MuJoCo contact the step cannot resolve: its half period π/√k must span
        MIN_CONTACT_STEPS steps (k = 1/contact_timeconst² or contact_stiffness, whatever e:
        engines/contact.py), or semi-implicit Euler gets the contact wrong or blows up."""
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
                "mujoco.contact_timeconst or a smaller mujoco.contact_stiffness"
            )

    def reference(self, params: BounceParams, model_info: Mapping[str, float]) -> ExactBounce:
        return ExactBounce(params)

    def initial_channels(self, params: BounceParams) -> Mapping[str, float]:
        return {"x": 0.0, "height": params.height, "vx": params.vx0, "vz": 0.0}

    def energy(self, params: BounceParams, trajectory: base.Trajectory) -> np.ndarray:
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
            # e = 0.8 loses 1 − e² of the energy at each impact: that is physics, and no
            # exact E(t) is drawn beside it (the impacts' times are the engines' own).
            energy_figure=False,
            energy_note=(
                "an impact with e = 0.8 keeps e² = 0.64 of the energy, so E(t) − E0 is the "
                "physical loss at each bounce; the restitution, rebound height and impact "
                "times measure what the engines do with it"
            ),
            sweeps=(
                Sweep(
                    "restitution",
                    "restitution",
                    (0.5, 0.8, 1.0),
                    title="Measured restitution against nominal",
                    caption=(
                        "The restitution each engine gives against the one asked for, from "
                        "the ratio of successive apexes; the exact curve is the diagonal. "
                        "Bullet's defaults lose the bounces (bullet-defaults-lose-the-bounce); "
                        "MuJoCo lands below e by gravity's share during its soft contact, the "
                        "more the softer the contact (mujoco-gravity-share)."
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
                        "(grey): a soft contact sinks into the plane by its spring's "
                        "compression (mujoco-penetration-compression) and delays every "
                        "bounce by its contact time (mujoco-contact-time); a lost "
                        "restitution shows as bounces that die."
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
    "whose solref comes from e, engines/contact.py); Bullet and pymunk are rigid but find a "
    "contact at the first step inside the plane, up to one step of travel into it "
    "(claims rigid-penetration-one-step-*), and reverse the ball there.",
    f"Only bounces whose apex is at least {APEX_OVER_PENETRATION:g} times the run's deepest "
    f"penetration (and whose flight spans {APEX_FLIGHT_STEPS} steps) are compared, up to the "
    "first that is not: lower ones are of the contact's own size, and for e < 1 they are the "
    "tail before t_∞ where the exact series accumulates. Every note says how many bounces "
    "counted.",
    "Impact times are landings: where the flight before a bounce meets the plane, "
    "extrapolated along the free-flight parabola from the last sample above it. A soft "
    "contact holds the ball for its contact time, which every later landing inherits "
    "(mujoco-contact-time). The first landing of every engine is off by half a step: "
    "semi-implicit Euler's free fall runs half a step ahead of the parabola "
    "(first-landing-half-step-*).",
    "MuJoCo: e maps to the solref (−k, −2ζ√k), one stiffness k for every e (1/timeconst², "
    "MuJoCo's default 2500 /s², or mujoco.contact_stiffness), so e = 1 is the undamped "
    "contact of the same stiffness as e just below it (mujoco-continuous-at-e1). Its force "
    "cannot pull: the ball leaves where the spring-damper's force reaches zero, below the "
    "plane, before the spring is back at its length (mujoco-contact-cannot-pull), so §3's "
    "e(ζ), which lets the damper pull until the penetration is 0, would rebound it 1 % too "
    "high at e = 0.8 and 10 % at e = 0.5; ζ is taken from the clipped spring-damper's law "
    "instead, which MuJoCo follows (mujoco-clipped-model). What is left is gravity's: its "
    "share 1 − d acts during the contact and its share d delays the release, and the error "
    "falls as 1/√k (mujoco-gravity-share); e = 1 keeps only the step's error, at most "
    "d0 g dt/v (mujoco-elastic-step-error). The ball sinks by the spring's compression, "
    "≈ v/√k: 8.9 cm at the default stiffness (mujoco-penetration-compression). The "
    "stiffness is MuJoCo's setting, not a modelling choice of mechval: its effects are "
    "claims, the three option sets show three stiffnesses.",
    "Bullet: with pybullet's defaults the ball does not rebound at the report's step "
    "(bullet-defaults-lose-the-bounce; at 1 ms the first bounce comes back: "
    "bullet-defaults-bounce-at-coarse-steps), and restitution threshold 0 alone does not "
    "change that: it is the default "
    "contact processing threshold (contacts processed before the bodies touch) that takes "
    "the bounce (bullet-processing-threshold-takes-the-bounce). With the processing "
    "threshold 0 as well, the contact ERP pushes the ball out of its penetration and every "
    "bounce gains a few per cent (bullet-contact-erp-gain); with contact ERP 0 too it "
    "follows e but for e g dt/v too fast a rebound, first order in dt "
    "(bullet-elastic-first-order): Bullet sets it to e times the velocity after the step's "
    "gravity.",
    "pymunk reverses the ball where it finds it, below the plane, at e times its speed, so "
    "for e < 1 it rebounds below e (pymunk-rises-from-below), and at e = 1 its error has "
    "no first-order part (pymunk-elastic-second-order); its collision slop does not change "
    "e (pymunk-slop-keeps-e). Its tangential error is its plane Segment's rounding "
    "(pymunk-tangential-rounding).",
    "The ball's radius is a modelling choice (the reference bounces a point): scaled by 10 "
    "and 1/10 it leaves every engine's restitution error unchanged (nuisance-radius-*).",
)
