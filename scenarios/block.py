"""The sliding block of both friction scenarios (docs/physics.md §2): the incline's block
under tilted gravity, the level slide's under vertical gravity.

What they share is held here once: the box on a level plane in each engine (its builders
lay it from a :class:`Block`), the lift channels and observable, the hop-free speed the
friction estimators fit, the parameters every block has (mass, g, the box's size), the
textbook methods' update in one coordinate (the bands' exact discrete answers), and the
shapes of their bands, claims, nuisances and plans.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..engines import contact
from ..engines.base import stacked
from ..engines.bullet_engine import (
    BulletModel,
    Link,
    free_body,
    link_chain,
    normal_force,
)
from ..engines.mujoco_engine import MujocoModel, NamedRollout
from ..engines.pymunk_engine import PymunkModel
from ..engines.textbook import METHODS
from . import base, measure
from .bands import Band
from .claims import Between, Claim, Nuisance, Setup, Vary
from .plan import Case, ReportPlan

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


# --- the parameters every block has -------------------------------------------------------


def mass_param() -> Any:
    """The block's mass, as both params classes declare it."""
    return base.param(1.0, "kg", "block mass (> 0)", positive=True)


def g_param() -> Any:
    """The gravitational acceleration, as both params classes declare it."""
    return base.param(9.81, "m/s²", "gravitational acceleration (> 0)", positive=True)


def half_width_param() -> Any:
    """The engines' box size, as both params classes declare it (a nuisance)."""
    return base.param(
        HALF_WIDTH,
        "m",
        "half width w of the engines' box, half extents (w, w, w/2) (> 0): a modelling "
        "choice, the exact block is a point",
        positive=True,
    )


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

    def put(self, values: np.ndarray, quantities: Mapping[str, Any]) -> None:
        """Write each of ``quantities`` that the scenario samples into its column."""
        for name, value in quantities.items():
            if name in self.columns:
                values[:, self.columns[name]] = value


def mujoco_model(block: Block, options) -> MujocoModel:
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
      <freejoint name="free"/>
      <geom name="box" type="box" size="{hx!r} {hy!r} {hz!r}" mass="{block.mass!r}"
            friction="{moving!r} 0.005 0.0001" solref="{solref_text}"/>
      <site name="touch" type="box" size="{1.1 * hx!r} {1.1 * hy!r} {1.2 * hz!r}"/>
    </body>
  </worldbody>
  <sensor>
    <touch name="normal_force" site="touch"/>
  </sensor>
</mujoco>"""

    def initialise(model, data):
        data.qvel[0], data.qvel[1] = block.velocity

    def read_rollout(model, states, sensordata, values):
        view = NamedRollout(model, states, sensordata)
        position, velocity = view.qpos["free"], view.qvel["free"]  # linear velocity first
        block.put(
            values,
            {
                "x": position[:, 0],
                "y": position[:, 1],
                "vx": velocity[:, 0],
                "vy": velocity[:, 1],
                "vz": velocity[:, 2],
            },
        )
        if "lift" in block.columns:
            values[:, block.columns["lift"]] = position[:, 2] - hz
        if "normal_force" in block.columns:
            values[:, block.columns["normal_force"]] = view.sensor["normal_force"]

    return MujocoModel(xml=xml, initialise=initialise, read_rollout=read_rollout)


def _bullet_body(p, client, block: Block, shape: int, coordinates: str) -> tuple[int, int]:
    """The box, at rest on the plane with its initial velocity: (body, the box's link)."""
    position = (0.0, 0.0, block.half_size[2])
    vx, vy = block.velocity
    if coordinates == "reduced":
        # Massless x and y links carry the massive z link and the box: the joints' values
        # are the box's displacement, their velocities its velocity.
        links = (
            Link("prismatic", (1, 0, 0)),
            Link("prismatic", (0, 1, 0)),
            Link("prismatic", (0, 0, 1), mass=block.mass, shape=shape),
        )
        body = link_chain(p, client, links, base_position=position)
        p.resetJointState(body, 0, 0.0, vx, physicsClientId=client)
        p.resetJointState(body, 1, 0.0, vy, physicsClientId=client)
        return body, 2
    body = free_body(
        p,
        client,
        mass=block.mass,
        position=position,
        maximal=coordinates == "maximal",
        shape=shape,
    )
    p.resetBaseVelocity(body, [vx, vy, 0.0], [0.0, 0.0, 0.0], physicsClientId=client)
    return body, -1


def bullet_model(p, client, block: Block, options) -> BulletModel:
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
    reduced = options["coordinates"] == "reduced"
    body, box_link = _bullet_body(p, client, block, box_shape, options["coordinates"])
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
    hz = block.half_size[2]
    normal = block.columns.get("normal_force")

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
            # Each joint's (position, velocity): x, vx, y, vy, z (the lift), vz.
            rows = [
                [*joint_x[:2], *joint_y[:2], *joint_z[:2]] for joint_x, joint_y, joint_z in samples
            ]
            x, vx, y, vy, lift, vz = np.array(rows).reshape(-1, 6).T
        else:
            x, y, z = stacked([position for position, _ in samples], 3).T
            vx, vy, vz = stacked([velocity for _, velocity in samples], 3).T
            lift = z - hz
        block.put(values, {"x": x, "y": y, "vx": vx, "vy": vy, "lift": lift, "vz": vz})
        if normal is not None:
            values[:, normal] = [normal_force(points) for points in force_samples]

    return BulletModel(sample, sample_forces, derive)


def pymunk_model(pymunk, space, block: Block, options) -> PymunkModel:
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
    normal = block.columns.get("normal_force")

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
        block.put(values, {"x": x, "vx": vx, "lift": y - hz, "vz": vz})
        if normal is not None:
            values[:, normal] = np.array([sum(impulses) for impulses in force_samples]) / dt

    return PymunkModel(sample, sample_forces, derive)


# --- the lift and the hop ---------------------------------------------------------------

LIFT_CHANNEL = base.ChannelSpec(
    "lift",
    "m",
    "height of the block's centre above where it rests on the rigid plane (negative: a soft "
    "contact's penetration; positive: rocking or hopping)",
    absent="the textbook ODE is in the plane alone",
)

LIFT_RATE_CHANNEL = base.ChannelSpec(
    "lift_rate",
    "m/s",
    "vertical velocity of the block's centre, the rate of lift (MuJoCo: the free joint's "
    "linear velocity; Bullet: the z joint's or the base's; pymunk: the body's)",
    absent="the textbook ODE is in the plane alone",
)
"""The vertical momentum the friction estimators take out."""


def hop_free_speed(trajectory: base.Trajectory, speed: np.ndarray, friction: float) -> np.ndarray:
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


def _lift(run: base.Measurement) -> base.Comparison:
    return measure.deviation(run.trajectory.times, np.abs(run.trajectory["lift"]))


LIFT_OBSERVABLE = base.ObservableSpec(
    "lift",
    "m",
    "largest |lift| over the run: how far the block's centre left the height at which it "
    "rests on the rigid plane (soft penetration, rocking, hopping); exact 0",
    _lift,
    kind=base.Kind.DEVIATION,
    requires=("lift",),
)


# --- the textbook methods in one coordinate (the bands' exact discrete answers) ---------


def method_positions(
    method: str, accel: Callable[[float], float], dt: float, steps: int, v0: float
) -> np.ndarray:
    """x at every step of the textbook ``method`` (engines/textbook.py's update) on
    ẍ = accel(ẋ) from x = 0, ẋ = v0, in floats as the scenario's ODE is stepped in 1-D;
    any method but the Eulers and velocity Verlet is RK4."""
    out = np.empty(steps + 1)
    x, v, cached = 0.0, v0, None
    out[0] = x
    for k in range(steps):
        if method == "explicit_euler":
            x, v = x + dt * v, v + dt * accel(v)
        elif method == "symplectic_euler":
            v = v + dt * accel(v)
            x = x + dt * v
        elif method == "velocity_verlet":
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
        out[k + 1] = x
    return out


# --- the shapes of the scenarios' declarations ------------------------------------------

BULLET_OPTION_SETS = (
    ("bullet", {}),
    ("bullet", {"cone_friction": "off"}),
    ("bullet", {"coordinates": "floating_base"}),
    ("bullet", {"coordinates": "maximal"}),
)
"""Bullet's block in both scenarios' reports: the default box on joints, its two-direction
pyramid (cone_friction off), and the free boxes."""

TEXTBOOK_OPTION_SETS = (("textbook", {}), *(("textbook", {"method": method}) for method in METHODS))
"""The textbook's default profile and its four methods."""


def band(
    scenario: str,
    observable: str,
    engine: str,
    reason: str,
    predicted,
    model: str,
    *,
    options=None,
    params=None,
    **rest,
) -> Band:
    """A band of a friction block: its error model at safety 3."""
    return Band(
        scenario,
        observable,
        engine,
        reason=reason,
        options=options or {},
        params=params or {},
        predicted=predicted,
        model=model,
        safety=3.0,
        **rest,
    )


EXACT_VARIES = (
    ("mujoco", Vary("option:cone", ("pyramidal", "elliptic"))),
    ("bullet", Vary("dt", (4e-3, 2e-3, 1e-3))),
    ("pymunk", Vary("dt", (4e-3, 2e-3, 1e-3))),
    ("textbook", Vary("option:method", METHODS)),
)
"""What each engine's exact-to-rounding claim varies: MuJoCo's cone, the hard contacts'
dt, the textbook's method."""


def exact_claims(
    name: str,
    text: str,
    why: Mapping[str, str],
    observable: str,
    bound: float,
    *,
    duration: float,
    params: Mapping[str, float],
) -> tuple[Claim, ...]:
    """One claim per engine (:data:`EXACT_VARIES`) that ``observable`` is exact to within
    ``bound``: named ``name-ENGINE``, its text "``why[engine]``: ``text``"."""
    return tuple(
        Claim(
            f"{name}-{engine}",
            f"{why[engine]}: {text}",
            Setup(engine, 1e-3, duration=duration, params=params),
            vary,
            observable,
            Between(0.0, bound),
        )
        for engine, vary in EXACT_VARIES
    )


def size_nuisance(
    doc: str,
    engines: tuple[str, ...],
    observables: tuple[str, ...],
    *,
    duration: float,
    case: Mapping[str, float],
    **rest,
) -> Nuisance:
    """The box's size (``half_width``) as a nuisance, from 5 mm to 2 m at dt = 1 ms."""
    return Nuisance(
        "half_width",
        doc,
        engines=engines,
        observables=observables,
        low=0.005,
        high=2.0,
        dt=1e-3,
        duration=duration,
        case=case,
        **rest,
    )


@dataclass(frozen=True)
class PlanSize:
    """What a friction block's full and quick plans differ in (a scenario adds its sweeps'
    values)."""

    option_sets: tuple[tuple[str, Mapping[str, Any]], ...]
    cases: tuple[Case, ...]
    dts: tuple[float, ...]
    """The convergence sweep's time steps; the tables take the finest."""
    duration: float
    """Simulated time of every run, s."""


def report_plan(size: PlanSize, energy_note: str, **rest) -> ReportPlan:
    """A friction block's report plan: its tables at the finest dt of its convergence
    sweep, and no energy figure (friction turns the energy into heat, so E(t) − E0 is the
    physical loss; ``energy_note`` says so on the page)."""
    return ReportPlan(
        option_sets=size.option_sets,
        dt=min(size.dts),
        duration=size.duration,
        cases=size.cases,
        dts=size.dts,
        energy_figure=False,
        energy_note=energy_note,
        **rest,
    )
