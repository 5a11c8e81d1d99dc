"""A point body sliding with friction inside a vertical circle (docs/physics.md §2).

The body starts at the bottom of a circle of radius R moving along it at v0; Coulomb
friction μ and gravity slow it until it stops (u = v² reaches 0 while pressed on the
track), leaves the track (the normal force m(u/R + g cos θ) reaches 0) or, without
friction, loops for ever. θ is the angle of the body's centre from the bottom, about the
circle's centre; the reference is analytic/friction.py's closed form u(θ) and its end.

The body does not rotate: MuJoCo's slide joints x and z, Bullet's multibody of two
prismatic links (x, then z), pymunk's circle of infinite moment. The track is a circle of
``pieces`` flat pieces (capsules, so that every engine collides the same primitive), laid
so that the body's centre runs on the polygon of apothem R: piece i is centred at
θ_i = 2πi/n (piece 0 at the bottom, where the body starts exactly at radius R) and its
inner face lies at R + r from the centre, r the body's collision radius.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from scipy import interpolate

from ..analytic import friction as exact
from ..engines import contact
from ..engines.base import stacked
from ..engines.bullet_engine import BulletModel, Link, link_chain, normal_force
from ..engines.mujoco_engine import MujocoModel, NamedRollout, point_mass_inertia
from ..engines.pymunk_engine import PymunkModel
from ..engines.textbook import METHODS, SecondOrderODE
from . import base, measure
from .bands import ALL, EXPLICIT, MS, SYMPLECTIC, Band, BandRun
from .claims import Claim, Nuisance, Ratio, Setup, Slope, Vary
from .plan import Case, ReportPlan, Sweep, TimeSeries

MASS = 1.0
"""kg: the body's mass (it scales every force alike; forces are quoted in m g)."""
BODY_RADIUS = 0.01
"""m: default collision radius r of the body (the parameter ``body_radius``): small beside
the circle, so the sphere is nearly the point the reference assumes (its centre runs on
the polygon whatever r). A modelling choice, declared a nuisance."""
PIECE_RADIUS = 0.25
"""m: default radius ρ of the capsule pieces (the parameter ``piece_radius``). The inner
faces do not depend on it, but how far each face reaches past the corner where it meets
its neighbour's does, ρ tan(π/n), and the engines' contacts, sunk into the pieces, reach
past that corner onto the capsules' round ends when it is short (see the nuisance
piece_radius). A modelling choice, declared a nuisance."""

FORCE_WINDOWS = 32
"""Windows per turn over which the normal force is averaged (whole pieces each, bounded at
the middles of pieces, so each junction's impulse falls inside one)."""

COMPOUND_PIECES = 16
"""Track pieces per static Bullet body (its compound shapes keep at most 16 children)."""

CHANNELS = (
    base.ChannelSpec("theta", "rad", "angle of the body's centre from the bottom, unwrapped"),
    base.ChannelSpec("theta_dot", "rad/s", "angular velocity (x ż − z ẋ)/r² about the centre"),
    base.ChannelSpec("speed_squared", "m²/s²", "v², from the body's velocity (R²θ̇² in θ alone)"),
    base.ChannelSpec(
        "radius",
        "m",
        "distance r of the body's centre from the circle's centre",
        absent="the textbook ODE is in θ alone, on the circle by construction",
    ),
    base.ChannelSpec(
        "normal_force",
        "N",
        "sum of the normal forces of the body's contacts (MuJoCo: a touch sensor "
        "around the body, of the state at the start of the step; Bullet: normalForce "
        "of getContactPoints after stepSimulation; pymunk: each arbiter's "
        "total_impulse along its normal, over dt, after the step)",
        absent="no contact in this model (the textbook ODE is in θ alone)",
    ),
    base.ChannelSpec(
        "contacts",
        "1",
        "number of the body's contacts (MuJoCo: a contact sensor's 'found', the "
        "contacts its solver took in the step from this state; Bullet: the points "
        "getContactPoints returns after the step; pymunk: the body's arbiters after it)",
        absent="no contact in this model (the textbook ODE is in θ alone)",
    ),
)

THETA, THETA_DOT, SPEED_SQUARED, RADIUS, NORMAL_FORCE, CONTACTS = base.column_indices(
    CHANNELS, "theta", "theta_dot", "speed_squared", "radius", "normal_force", "contacts"
)
STOP, LEAVE, LOOPS = 0, 1, 2
"""The codes of end_kind."""
KIND_CODE = {
    exact.CircleEnd.STOPS: STOP,
    exact.CircleEnd.LEAVES: LEAVE,
    exact.CircleEnd.LOOPS: LOOPS,
}
KIND_NAME = {STOP: "stops", LEAVE: "leaves", LOOPS: "no end within the run (loops on)"}


@dataclass(frozen=True)
class LoopParams(base.ScenarioParams):
    """Parameters of the loop; every one a finite number."""

    radius: float = base.param(
        1.0, "m", "radius R of the path of the body's centre (> 0)", positive=True
    )
    friction: float = base.param(
        0.2, "1", "Coulomb sliding friction μ of body and track (>= 0)", nonnegative=True
    )
    speed: float = base.param(
        4.0, "m/s", "speed v0 at the bottom, along the track (> 0)", positive=True
    )
    pieces: int = base.param(
        256, "1", "flat track pieces in the full circle (>= 3)", integer=True, at_least=3
    )
    g: float = base.param(9.81, "m/s²", "gravitational acceleration (> 0)", positive=True)
    body_radius: float = base.param(
        BODY_RADIUS, "m", "collision radius of the body (> 0; a modelling choice)", positive=True
    )
    piece_radius: float = base.param(
        PIECE_RADIUS, "m", "radius of the capsule pieces (> 0; a modelling choice)", positive=True
    )


# --- the track: n capsules whose inner faces are tangent to the circle R + r ---------


class Piece(NamedTuple):
    """One capsule of the track, in the vertical plane (x right, z up)."""

    centre: tuple[float, float]
    """Middle of the capsule's axis, m."""
    angle: float
    """θ of its middle, rad; its axis is along the tangent (cos θ, sin θ)."""
    half_length: float
    """Half the length of its axis, m (the axes of neighbours meet at their ends)."""
    radius: float
    """The capsule's radius, m."""


def body_radius(params: LoopParams) -> float:
    """The body's collision radius r, m."""
    return params.body_radius


def track(params: LoopParams) -> list[Piece]:
    """The pieces: the axes form the regular polygon of apothem R + r + ρ, so each inner
    face lies at R + r and the body's centre runs on the polygon of apothem R."""
    rho = params.piece_radius
    apothem = params.radius + body_radius(params) + rho
    step = 2 * math.pi / params.pieces
    half_length = apothem * math.tan(step / 2)
    pieces = []
    for i in range(params.pieces):
        angle = i * step
        centre = (apothem * math.sin(angle), -apothem * math.cos(angle))
        pieces.append(Piece(centre, angle, half_length, rho))
    return pieces


def _axis_ends(piece: Piece) -> tuple[tuple[float, float], tuple[float, float]]:
    (x, z), c, s = piece.centre, math.cos(piece.angle), math.sin(piece.angle)
    h = piece.half_length
    return (x - h * c, z - h * s), (x + h * c, z + h * s)


class _Polar:
    """θ unwrapped sample to sample, θ̇, v² and r of the body from its position and velocity
    about the circle's centre (the engines' readers share it)."""

    def __init__(self):
        self.theta = 0.0

    def write_block(self, values, x, z, vx, vz) -> None:
        """Fill θ, θ̇, v², r of ``values`` from arrays of samples, θ continuing from the last
        call's."""
        thetas = measure.unwrapped_series(self.theta, np.arctan2(x, -z))
        self.theta = float(thetas[-1]) if thetas.size else self.theta
        r2 = x * x + z * z
        values[:, THETA] = thetas
        values[:, THETA_DOT] = (x * vz - z * vx) / r2
        values[:, SPEED_SQUARED] = vx * vx + vz * vz
        values[:, RADIUS] = np.sqrt(r2)


# --- MuJoCo: slide joints x and z, capsules in the world body, a touch sensor -----------


def build_mujoco(params: LoopParams, options) -> MujocoModel:
    """A sphere on slide joints x, z; each piece a capsule; a touch sensor for N."""
    R, r = params.radius, body_radius(params)
    body_friction, track_friction = contact.mujoco_sliding_friction_pair(params.friction)
    # Restitution 0: a critically damped contact (it slides, it must not bounce off the
    # junctions).
    solref = contact.mujoco_restitution_solref(
        0.0, timeconst=options["contact_timeconst"], stiffness=options["contact_stiffness"]
    )
    condim = contact.mujoco_condim(params.friction)
    geoms = []
    for piece in track(params):
        (x0, z0), (x1, z1) = _axis_ends(piece)
        geoms.append(
            f'<geom type="capsule" fromto="{x0!r} 0 {z0!r} {x1!r} 0 {z1!r}" '
            f'size="{piece.radius!r}" friction="{track_friction!r} 0 0"/>'
        )
    inertia = point_mass_inertia(0.0)  # no rotational freedom: it never enters
    xml = f"""
<mujoco model="loop">
  <option gravity="0 0 {-params.g!r}"/>
  <default>
    <geom condim="{condim}" solref="{solref[0]!r} {solref[1]!r}"/>
  </default>
  <worldbody>
    {chr(10).join(geoms)}
    <body name="slider" pos="0 0 {-R!r}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{MASS!r}" diaginertia="{inertia!r} {inertia!r} {inertia!r}"/>
      <geom name="body" type="sphere" size="{r!r}" mass="0" friction="{body_friction!r} 0 0"/>
      <site name="touch" type="sphere" size="{3 * r!r}"/>
    </body>
  </worldbody>
  <sensor>
    <touch name="normal_force" site="touch"/>
    <contact name="contacts" body1="slider" data="found"/>
  </sensor>
</mujoco>"""
    polar = _Polar()

    def initialise(model, data):
        data.qvel[0] = params.speed

    def read_rollout(model, states, sensordata, values):
        # θ continues from the last block's (the step loop reads block by block, the
        # rollout all at once).
        view = NamedRollout(model, states, sensordata)
        qpos, qvel = view.qpos, view.qvel
        polar.write_block(values, qpos["x"], qpos["z"] - R, qvel["x"], qvel["z"])
        values[:, NORMAL_FORCE] = view.sensor["normal_force"]
        values[:, CONTACTS] = view.sensor["contacts"]

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
    )


# --- Bullet: a multibody of two prismatic links; compound static bodies of 16 pieces ----


def _bullet_track(p, client, params: LoopParams, friction: float, restitution: float, extra):
    """The capsule pieces, sixteen a static body (createCollisionShapeArray keeps no more):
    Bullet's cost per step grows with the number of bodies (a body per piece took 0.45 ms a
    step at n = 256), not with the children of a compound. ``extra``: more changeDynamics
    settings of each body."""
    pieces = track(params)
    # Bullet's capsule lies along its local z: turned onto the tangent (cos θ, 0, sin θ).
    for first in range(0, len(pieces), COMPOUND_PIECES):
        group = pieces[first : first + COMPOUND_PIECES]
        shape = p.createCollisionShapeArray(
            shapeTypes=[p.GEOM_CAPSULE] * len(group),
            radii=[piece.radius for piece in group],
            lengths=[2 * piece.half_length for piece in group],
            collisionFramePositions=[[piece.centre[0], 0, piece.centre[1]] for piece in group],
            collisionFrameOrientations=[
                p.getQuaternionFromEuler([0, math.pi / 2 - piece.angle, 0]) for piece in group
            ],
            physicsClientId=client,
        )
        static = p.createMultiBody(
            baseMass=0, baseCollisionShapeIndex=shape, physicsClientId=client
        )
        p.changeDynamics(
            static,
            -1,
            lateralFriction=friction,
            restitution=restitution,
            physicsClientId=client,
            **extra,
        )


def build_bullet(p, client, params: LoopParams, options) -> BulletModel:
    """Prismatic x (massless) then prismatic z carrying the sphere; capsule pieces."""
    R = params.radius
    p.setGravity(0, 0, -params.g, physicsClientId=client)
    body_friction, track_friction = contact.product_pair(params.friction)
    body_restitution, track_restitution = contact.product_pair(0.0)
    threshold = options["contact_processing_threshold"]
    extra = {} if threshold is None else {"contactProcessingThreshold": threshold}
    _bullet_track(p, client, params, track_friction, track_restitution, extra)
    sphere = p.createCollisionShape(
        p.GEOM_SPHERE, radius=body_radius(params), physicsClientId=client
    )
    # The x link carries no mass, so x and z move the same mass m (Bullet accepts it:
    # the chain below joint 0 has mass m).
    links = (Link("prismatic", (1, 0, 0)), Link("prismatic", (0, 0, 1), mass=MASS, shape=sphere))
    body = link_chain(p, client, links, base_position=(0, 0, -R))
    p.changeDynamics(
        body,
        1,
        lateralFriction=body_friction,
        restitution=body_restitution,
        physicsClientId=client,
        **extra,
    )
    p.resetJointState(body, 0, 0.0, params.speed, physicsClientId=client)
    polar = _Polar()

    def sample():
        return p.getJointStates(body, [0, 1], physicsClientId=client)

    def sample_forces():
        # Every contact point of the sphere after the step: the impulses of that step.
        return p.getContactPoints(bodyA=body, linkIndexA=1, physicsClientId=client)

    def derive(samples, force_samples, dt, values):
        x, vx, dz, vz = stacked([(*jx[:2], *jz[:2]) for jx, jz in samples], 4).T
        polar.write_block(values, x, dz - R, vx, vz)
        values[:, NORMAL_FORCE] = [normal_force(points) for points in force_samples]
        values[:, CONTACTS] = [len(points) for points in force_samples]

    return BulletModel(sample, sample_forces, derive)


# --- pymunk: a circle of infinite moment, capsule segments ------------------------------


def build_pymunk(pymunk, space, params: LoopParams, options) -> PymunkModel:
    """A circle that cannot rotate on segments of radius ρ (pymunk's y is up: z here)."""
    space.gravity = (0.0, -params.g)
    body_friction, track_friction = contact.product_pair(params.friction)
    body_elasticity, track_elasticity = contact.product_pair(0.0)
    for piece in track(params):
        start, end = _axis_ends(piece)
        segment = pymunk.Segment(space.static_body, start, end, piece.radius)
        segment.friction, segment.elasticity = track_friction, track_elasticity
        space.add(segment)
    body = pymunk.Body(MASS, math.inf)
    body.position = (0.0, -params.radius)
    body.velocity = (params.speed, 0.0)
    shape = pymunk.Circle(body, body_radius(params))
    shape.friction, shape.elasticity = body_friction, body_elasticity
    space.add(body, shape)
    polar = _Polar()

    def sample():
        return body.position, body.velocity

    def sample_forces():
        # Each arbiter's impulse of the step (normal and tangential together): its part
        # along the contact normal, for every piece touched.
        impulses = []
        body.each_arbiter(
            lambda arbiter: impulses.append(arbiter.total_impulse.dot(arbiter.normal))
        )
        return impulses

    def derive(samples, force_samples, dt, values):
        x, z = stacked([position for position, _ in samples], 2).T
        vx, vz = stacked([velocity for _, velocity in samples], 2).T
        polar.write_block(values, x, z, vx, vz)
        pushed = np.array([sum(abs(j) for j in impulses) for impulses in force_samples])
        values[:, NORMAL_FORCE] = pushed / dt
        values[:, CONTACTS] = [len(impulses) for impulses in force_samples]

    return PymunkModel(sample, sample_forces, derive)


# --- textbook: m R θ̈ = −m g sin θ − μ N sign θ̇ on the smooth circle -----------------


def build_textbook(params: LoopParams, options) -> SecondOrderODE:
    """The ODE in θ along the smooth circle. N = m(Rθ̇² + g cos θ) is clipped at 0: once it
    would pull, the body has left and the constrained motion has ended (the measurement
    stops where N first reaches 0; the θ motion after it is not the flight and is unused).
    After a stop the friction follows sign θ̇ (0 at θ̇ = 0), so where static friction holds
    θ̇ rattles about 0 within μ g dt / R; that is after the end too."""
    R, g, mu = params.radius, params.g, params.friction

    def acceleration(q, v):
        normal = max(R * v[0] * v[0] + g * math.cos(q[0]), 0.0)
        return np.array([(-g * math.sin(q[0]) - mu * normal * np.sign(v[0])) / R])

    def channels(q, v, values):
        values[:, THETA] = q[:, 0]
        values[:, THETA_DOT] = v[:, 0]
        # Squared as Python's float ** 2 (libm's pow: numpy's square differs in the last bit).
        values[:, SPEED_SQUARED] = [speed**2 for speed in (R * v[:, 0]).tolist()]
        values[:, RADIUS] = math.nan
        values[:, NORMAL_FORCE] = math.nan
        values[:, CONTACTS] = math.nan

    return SecondOrderODE(
        q0=np.array([0.0]),
        v0=np.array([params.speed / R]),
        acceleration=acceleration,
        channels=channels,
    )


# --- the reference and the end of the measured motion ----------------------------------


class LoopReference(NamedTuple):
    """The exact slide: where and when it ends."""

    end: exact.CircleSlide
    """Where and how it ends (analytic/friction.py)."""
    end_time: float
    """When, s (inf when it loops)."""


class MeasuredEnd(NamedTuple):
    """Where the engine's forward slide ends."""

    kind: int
    """STOP, LEAVE or LOOPS (no end within the run)."""
    theta: float
    """θ at the end, rad (θ at the run's last sample for LOOPS)."""
    rows: int
    """Samples before the end: the motion the other observables measure."""


def measured_end(trajectory: base.Trajectory, params: LoopParams) -> MeasuredEnd:
    """The first of: θ̇ falls to 0 (it stops) or v² + g r cos θ falls to 0 (the normal force
    its state needs on a circle of its own radius r would pull: it leaves). Each is located
    from the samples before it only (after a stop friction reverses; after leaving the
    body flies), and θ there is advanced from the last of them."""
    times, theta, theta_dot = trajectory.times, trajectory["theta"], trajectory["theta_dot"]
    radius = trajectory["radius"] if trajectory.has("radius") else params.radius
    needed = trajectory["speed_squared"] + params.g * radius * np.cos(theta)
    stop, leave = measure.first_fall(theta_dot), measure.first_fall(needed)
    candidates = []
    if stop is not None:
        candidates.append((measure.extrapolated_fall_time(times, theta_dot, stop), STOP, stop))
    if leave is not None:
        candidates.append((measure.extrapolated_fall_time(times, needed, leave), LEAVE, leave))
    if not candidates:
        return MeasuredEnd(LOOPS, float(theta[-1]), len(times))
    when, kind, k = min(candidates)
    return MeasuredEnd(kind, measure.advanced_value(times, theta, theta_dot, k, when), k + 1)


def _end_in_run(run: base.Measurement) -> tuple[int, str]:
    """The exact end kind within the run's time, and a note when it lies beyond it."""
    reference, t_last = run.reference, float(run.trajectory.times[-1])
    if reference.end_time > t_last:
        return LOOPS, (
            ""
            if reference.end.end is exact.CircleEnd.LOOPS
            else f"the exact slide ends at t = {reference.end_time:.4g} s, after the run"
        )
    return KIND_CODE[reference.end.end], ""


def _end_angle(run: base.Measurement) -> base.Comparison:
    expected, late = _end_in_run(run)
    if run.reference.end.end is exact.CircleEnd.LOOPS:
        return base.Comparison.unavailable("without friction it loops for ever: no end angle")
    if late:
        return base.Comparison.unavailable(late)
    end = measured_end(run.trajectory, run.params)
    if end.kind == LOOPS:
        return base.Comparison.unavailable(
            f"no end within the run (θ = {end.theta:.4g} rad at its end; exact end at "
            f"θ = {run.reference.end.theta:.4g} rad): see end_kind"
        )
    note = (
        ""
        if end.kind == expected
        else f"it {KIND_NAME[end.kind]}; exactly it {KIND_NAME[expected]}"
    )
    return measure.relative(end.theta, run.reference.end.theta, note=note)


def _end_kind(run: base.Measurement) -> base.Comparison:
    expected, late = _end_in_run(run)
    end = measured_end(run.trajectory, run.params)
    note = f"{KIND_NAME[end.kind]} at θ = {end.theta:.4g} rad; exactly {KIND_NAME[expected]}"
    return measure.flag(end.kind, expected, note="; ".join(filter(None, [note, late])))


def _before_end(run: base.Measurement) -> np.ndarray:
    """Indices of the samples before the measured end and within the exact slide's θ range,
    where u(θ) is the motion."""
    end = measured_end(run.trajectory, run.params)
    theta = run.trajectory["theta"][: end.rows]
    return np.flatnonzero(theta <= run.reference.end.theta)


def _smooth_end(params: LoopParams) -> exact.CircleSlide:
    """Where and how §2's slide on the smooth circle ends (analytic/friction.py)."""
    return exact.circle_slide_end(params.speed, params.radius, params.friction, g=params.g)


def _smooth_time(params: LoopParams, theta):
    """When §2's slide on the smooth circle reaches ``theta``, s."""
    return exact.circle_slide_time(theta, params.speed, params.radius, params.friction, g=params.g)


def _exact_u(params: LoopParams, theta: np.ndarray) -> np.ndarray:
    return exact.circle_speed_squared(
        np.maximum(theta, 0.0), params.speed, params.radius, params.friction, g=params.g
    )


def _speed_profile(run: base.Measurement) -> base.Comparison:
    rows, params = _before_end(run), run.params
    theta = run.trajectory["theta"][rows]
    deviations = np.abs(run.trajectory["speed_squared"][rows] - _exact_u(params, theta))
    return measure.deviation(run.trajectory.times[rows], deviations / params.speed**2)


def _normal_force(run: base.Measurement) -> base.Comparison:
    rows, params = _before_end(run), run.params
    theta, force = run.trajectory["theta"][rows], run.trajectory["normal_force"][rows]
    weight = MASS * params.g
    expected = MASS * (_exact_u(params, theta) / params.radius + params.g * np.cos(theta))
    # On flat pieces the track turns the body only at the junctions, in one impulse each
    # (a spike of m v 2π/n in one step of a stiff engine), so the force is compared over
    # windows of whole pieces, the mean of the samples in a window against the exact
    # mean at the same θ. A window of one piece holds 1/(samples per piece) rounding of
    # its one spike (±0.2 m g at v0 = 4 m/s, n = 256, dt = 1 ms): FORCE_WINDOWS per turn
    # hold many. The largest single-sample deviation is given in the note.
    window = 2 * np.pi / params.pieces * max(1, round(params.pieces / FORCE_WINDOWS))
    _, times = measure.binned_means(theta, run.trajectory.times[rows], window)
    _, engine_means = measure.binned_means(theta, force, window)
    _, exact_means = measure.binned_means(theta, expected, window)
    # The last window holds the end, part of a window only: left out.
    times, engine_means, exact_means = times[:-1], engine_means[:-1], exact_means[:-1]
    if not len(times):
        return base.Comparison.unavailable("the motion before the end fills no whole window")
    # Row k holds the force of the step from row k, so row 0 holds the first step's, and
    # MuJoCo, Bullet and pymunk all apply none in it (the body starts exactly on the track,
    # at distance 0; measured: N = 0 in row 0 for every option set of the report in the three
    # cases): the largest single sample is taken from row 1 on, else it could be the whole
    # m (v0²/R + g) at t = 0, which is no contact's response.
    measured = rows >= 1
    instantaneous = float(np.max(np.abs(force - expected)[measured], initial=0.0)) / weight
    return measure.deviation(
        times,
        np.abs(engine_means - exact_means) / weight,
        note=f"per 1/{FORCE_WINDOWS} turn; largest single sample after the first step "
        f"{instantaneous:.3g}",
    )


@functools.cache
def _exact_theta_of_time(params: LoopParams):
    """θ(t) of the exact slide up to its end (or over one turn, periodic, when it loops),
    interpolated on t(θ) from analytic/friction.py at 2001 angles; for figures only."""
    end = _smooth_end(params)
    top = 2 * np.pi if end.end is exact.CircleEnd.LOOPS else end.theta
    theta = np.linspace(0.0, top, 2001)
    times = _smooth_time(params, theta)
    return interpolate.PchipInterpolator(times, theta), float(times[-1]), end.end


def exact_speed_squared(params: LoopParams, times: np.ndarray) -> np.ndarray:
    """u(θ(t)) of the exact slide, m²/s²; NaN after its end."""
    theta_of, t_top, end = _exact_theta_of_time(params)
    times = np.asarray(times, dtype=float)
    if end is exact.CircleEnd.LOOPS:
        turns, within = np.divmod(times, t_top)
        return _exact_u(params, theta_of(within) + 2 * np.pi * turns)
    inside = times <= t_top
    u = np.full(times.shape, np.nan)
    u[inside] = _exact_u(params, theta_of(times[inside]))
    return u


def exact_end_angle(params: LoopParams) -> float:
    """θ where the exact slide ends, rad (NaN when it loops for ever)."""
    end = _smooth_end(params)
    return end.theta if math.isfinite(end.theta) else math.nan


# --- the report's plan -------------------------------------------------------------

STOPS = Case("stops μ = 0.2, v0 = 4 m/s", {"friction": 0.2, "speed": 4.0})
"""Stops at θ = 1.009 rad after 0.47 s (tan θ > μ: then slides back)."""
LEAVES = Case("leaves μ = 0.2, v0 = 7 m/s", {"friction": 0.2, "speed": 7.0})
"""Leaves the track at θ = 1.822 rad after 0.44 s."""
LOOPING = Case("loops μ = 0, v0 = 9 m/s", {"friction": 0.0, "speed": 9.0})
"""Without friction and with v0² > 5 g R it loops for ever (a turn in 0.82 s)."""

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"cone": "elliptic"}),
    ("mujoco", {"noslip_iterations": 10}),
    ("mujoco", {"contact_timeconst": 0.005}),
    ("bullet", {}),
    ("bullet", {"solver_iterations": 200}),
    ("pymunk", {}),
    ("pymunk", {"collision_slop": 0.0}),
    ("pymunk", {"collision_slop": 0.0, "iterations": 50}),
    ("textbook", {}),
    *(("textbook", {"method": method}) for method in METHODS if method != "symplectic_euler"),
)


# --- the faceted slide: the junctions' loss as a drag on u = v² -----------------------


def junction_drag(pieces: int) -> float:
    """The rigid junctions' loss as a rate per radian of the speed squared u: each of the
    n/(2π) junctions a radian keeps the part of the velocity along the next piece, u → u
    cos²(2π/n), so du/dθ gains −ε u with ε = −(n/π) ln cos(2π/n) (≈ 2π/n)."""
    return -(pieces / math.pi) * math.log(math.cos(2 * math.pi / pieces))


@functools.cache
def faceted_end_angle(params: LoopParams) -> float:
    """Where the slide on the faceted track ends, rad: §2's closed form with the junctions'
    drag added, du/dθ + (2μ + ε) u = −2gR(sin θ + μ cos θ) (friction takes per radian on
    the junctions' impulses what it takes on the smooth circle), so
    u = C e^{−kθ} + A sin θ + B cos θ, k = 2μ + ε, A = −2gR(μ + k)/(1 + k²),
    B = 2gR(1 − kμ)/(1 + k²), C = v0² − B; the end is the first root of u (it stops) or of
    u/R + g cos θ (it leaves), bracketed on a grid of 4000 steps a turn and found by
    brentq. inf if it loops on for ever (a turn without either)."""
    R, g, mu = params.radius, params.g, params.friction
    k = 2 * mu + junction_drag(params.pieces)
    a = -2 * g * R * (mu + k) / (1 + k * k)
    b = 2 * g * R * (1 - k * mu) / (1 + k * k)
    c = params.speed**2 - b

    def u(theta):
        return c * np.exp(-k * theta) + a * np.sin(theta) + b * np.cos(theta)

    def pressed(theta):
        return u(theta) / R + g * np.cos(theta)

    from scipy import optimize  # the rest of the module needs no root finder

    grid = np.linspace(0.0, 2 * np.pi, 4001)
    ends = []
    for function in (u, pressed):
        values = function(grid)
        falls = np.flatnonzero(values[1:] <= 0)
        if len(falls):
            i = int(falls[0])
            ends.append(optimize.brentq(function, grid[i], grid[i + 1], xtol=1e-15))
    return min(ends) if ends else math.inf


def faceted_end_angle_error(params: LoopParams) -> float:
    """The relative end-angle error the faceted track's junctions give: the faceted slide's
    end against the smooth circle's (NaN where the slide loops on)."""
    smooth = _smooth_end(params)
    faceted = faceted_end_angle(params)
    if not (math.isfinite(smooth.theta) and math.isfinite(faceted)):
        return math.nan
    return abs(faceted / smooth.theta - 1.0)


def predicted_end_angle_error(run: BandRun) -> float:
    """:func:`faceted_end_angle_error` of a band's run."""
    return faceted_end_angle_error(run.p)


FACETED_MODEL = (
    "|θ_f / θ_end − 1|: θ_f the end of §2's slide with the junctions' drag ε = −(n/π) ln "
    "cos(2π/n) added to friction's 2μ in du/dθ (the faceted track), θ_end the smooth one's"
)


# --- bands: predictions of each engine's error ----------------------------------------

RIGID_JUNCTIONS = (
    "every junction takes the velocity normal to the next piece, as the rigid faceted track does"
)
"""Why Bullet's and pymunk's end angles follow the faceted slide."""

BANDS = (
    *(
        Band(
            "loop",
            "end_kind",
            engine,
            reason="how the slide ends is the outcome itself: a mismatch is a wrong outcome, "
            "not an error of some size",
            predicted=lambda run: 0.0,
            model="0: the end kind must match",
        )
        for engine in ALL
    ),
    *(
        Band(
            "loop",
            "end_angle",
            "textbook",
            reason="a first-order method finds the end (the speed or the normal force "
            "reaching 0) late or early by O(ω h) of the angle",
            options=method,
            dt_max=5 * MS,
            predicted=lambda run: math.sqrt(run.p.g / run.p.radius) * run.dt,
            model="ω h, ω = √(g/R)",
            claim=f"end-angle-first-order-{method['method']}",
        )
        for method in (SYMPLECTIC, EXPLICIT)
    ),
    # RK4's end angle has no band: it is at the end estimator's own resolution (1e-13 to
    # 5e-9 over the report's speeds, by where the end falls in its step), not RK4's error.
    *(
        Band(
            "loop",
            "end_angle",
            engine,
            reason=reason,
            dt_max=MS,
            predicted=predicted_end_angle_error,
            model=FACETED_MODEL,
            claim=f"faceted-end-angle-{engine}",
        )
        for engine, reason in (
            ("bullet", RIGID_JUNCTIONS),
            ("pymunk", RIGID_JUNCTIONS),
            (
                "mujoco",
                "the faceted track's junction loss, which MuJoCo's soft contact changes "
                "either way by up to several times",
            ),
        )
    ),
)


# --- claims: every cause and scaling the page states, with the runs that check it ------

STOPS_PARAMS = {"friction": 0.2, "speed": 4.0}
LOOPS_PARAMS = {"friction": 0.0, "speed": 9.0}


def _against_faceted(low: float, high: float):
    """Judge: each run's end-angle error over the faceted slide's lies in [low, high]."""

    def judge(records) -> tuple[bool, str]:
        parts, ratios = [], []
        for record in records:
            params = LoopParams(**record.spec.params)
            predicted = faceted_end_angle_error(params)
            measured = record.observables["end_angle"].rel_error
            ratios.append(measured / predicted)
            parts.append(
                f"v0 = {params.speed:g} m/s: {measured:.3g} against {predicted:.3g} "
                f"({ratios[-1]:.2f})"
            )
        holds = all(low <= ratio <= high for ratio in ratios)
        return holds, "end-angle error, run against the faceted slide: " + "; ".join(parts)

    return judge


def _double_contact(records) -> tuple[bool, str]:
    """Judge: MuJoCo's share of steps in two or more contacts grows with the pieces, to
    most of the steps at n = 256, and it never leaves the track between junctions."""
    shares, free = [], []
    for record in records:
        contacts = record.trajectory["contacts"][:-1]
        shares.append(float(np.mean(contacts >= 2)))
        free.append(float(np.mean(contacts == 0)))
    holds = shares[0] < shares[-1] and shares[-1] > 0.9 and max(free) == 0.0
    evidence = "; ".join(
        f"{int(record.spec.params['pieces'])} pieces: {share:.1%} of steps in two or more "
        f"contacts, {none:.1%} in none"
        for record, share, none in zip(records, shares, free, strict=True)
    )
    return holds, evidence


PIECES = Vary("param:pieces", (64, 128, 256))

CLAIMS = (
    *(
        Claim(
            f"end-angle-first-order-{method['method']}",
            "a first-order method's end angle is off by O(ω h): first order in dt",
            Setup("textbook", MS, 0.6, STOPS_PARAMS, method),
            Vary("dt", (2 * MS, MS, MS / 2)),
            "end_angle",
            Slope(1.0, 0.3),
        )
        for method in (SYMPLECTIC, EXPLICIT)
    ),
    *(
        Claim(
            f"faceted-end-angle-{engine}",
            text,
            Setup(engine, MS, 0.6, {"friction": 0.2}),
            Vary("param:speed", (3.0, 5.0, 7.0)),
            judge=_against_faceted(low, high),
        )
        for engine, low, high, text in (
            (
                "bullet",
                1.0,
                2.0,
                "Bullet's end angle is off by the faceted track's junction loss: 1 to 2 "
                "times the faceted slide's error",
            ),
            (
                "pymunk",
                0.9,
                1.5,
                "pymunk's end angle is off by the faceted track's junction loss: 0.9 to 1.5 "
                "times the faceted slide's error",
            ),
            (
                "mujoco",
                0.1,
                3.0,
                "MuJoCo's end angle is off by the faceted track's junction loss changed by its "
                "soft contact: 0.1 to 3 times the faceted slide's error",
            ),
        )
    ),
    Claim(
        "junction-loss-falls-as-1-over-pieces",
        "without friction a rigid contact's only loss is the junctions', about 2π/n of v² a "
        "radian: the speed profile's deviation falls as 1/n (pymunk, slop 0)",
        Setup("pymunk", MS, 0.4, LOOPS_PARAMS, {"collision_slop": 0.0}),
        PIECES,
        "speed_profile",
        Slope(-1.0, 0.3),
        quantity="measured",
    ),
    Claim(
        "mujoco-loss-does-not-fall-with-pieces",
        "MuJoCo's loss does not fall with n: its speed profile's deviation stays within "
        "30 % from 64 to 256 pieces, where a rigid contact's falls 4 times",
        Setup("mujoco", MS, 0.4, LOOPS_PARAMS),
        PIECES,
        "speed_profile",
        Ratio(0.7, 1.3),
        quantity="measured",
    ),
    Claim(
        "mujoco-double-contact",
        "MuJoCo's body, sunk into the pieces, is in two or more contacts near every junction: "
        "in more of the steps the more pieces, most of them at 256, and in none never",
        Setup("mujoco", MS, 0.4, LOOPS_PARAMS),
        PIECES,
        judge=_double_contact,
        keep_trajectory=True,
    ),
)

LEAVES_PARAMS = {"friction": 0.2, "speed": 7.0}


_nuisance = functools.partial(
    Nuisance,
    observables=("end_angle", "speed_profile"),
    dt=MS,
    duration=0.6,
    case=LEAVES_PARAMS,
)
"""A nuisance checked on the leaving case (0.6 s, dt = 1 ms) by its end angle and speed
profile."""


NUISANCES = (
    _nuisance(
        "piece_radius",
        "the capsules' radius: their inner faces lie at R + r whatever it is",
        engines=("mujoco", "bullet", "pymunk"),
        low=0.025,
        high=2.5,
        finding="the engines' junction losses depend on the capsules' radius, most when the "
        "capsules are thin",
    ),
    _nuisance(
        "body_radius",
        "the body's collision radius: its centre runs on the same polygon whatever it is",
        engines=("pymunk",),
        low=0.001,
        high=0.1,
    ),
    _nuisance(
        "body_radius",
        "the body's collision radius (as above), MuJoCo and Bullet",
        engines=("mujoco", "bullet"),
        low=0.001,
        high=0.1,
        finding="MuJoCo's and Bullet's end angles depend on the body's radius: their sphere-"
        "capsule contacts at the junctions are not the rigid point's",
    ),
)


class Loop(base.Scenario):
    """A point body sliding with friction inside a vertical circle: it stops, leaves or
    loops."""

    name = "loop"
    bands = BANDS
    claims = CLAIMS
    nuisances = NUISANCES
    version = "2"
    summary = "point body sliding with friction inside a vertical circle: stop or leave angle (§2)"
    params_type = LoopParams
    default_duration = 1.5
    channels = CHANNELS
    observables = (
        base.ObservableSpec(
            "end_angle",
            "rad",
            "θ where the forward slide ends (stops or leaves), unwrapped: a relative error, "
            "so that a run ending a turn late shows 2π, not 0",
            _end_angle,
            requires=("theta", "theta_dot", "speed_squared"),
        ),
        base.ObservableSpec(
            "end_kind",
            "1",
            "how the forward slide ends within the run: 0 stops, 1 leaves, 2 no end (loops on)",
            _end_kind,
            kind=base.Kind.FLAG,
            requires=("theta", "theta_dot", "speed_squared"),
        ),
        base.ObservableSpec(
            "speed_profile",
            "1",
            "max |v² − u(θ)| / v0² before the end, u from §2's closed form at the body's θ",
            _speed_profile,
            kind=base.Kind.DEVIATION,
            requires=("theta", "theta_dot", "speed_squared"),
        ),
        base.ObservableSpec(
            "normal_force",
            "1",
            "max over windows of 1/32 turn (whole pieces) of |mean N − mean m(u/R + g cos θ)| "
            "/ (m g) before the end, both over the samples in the window",
            _normal_force,
            kind=base.Kind.DEVIATION,
            requires=("theta", "theta_dot", "speed_squared", "normal_force"),
        ),
    )
    builders = base.Builders(
        mujoco=build_mujoco, bullet=build_bullet, pymunk=build_pymunk, textbook=build_textbook
    )

    def reference(self, params: LoopParams, model_info: Mapping[str, float]) -> LoopReference:
        return _reference(params)

    def initial_channels(self, params: LoopParams) -> Mapping[str, float]:
        return {
            "theta": 0.0,
            "theta_dot": params.speed / params.radius,
            "speed_squared": params.speed**2,
            "radius": params.radius,
        }

    def energy(self, params: LoopParams, trajectory: base.Trajectory) -> np.ndarray:
        """½ m v² + m g z, z = −r cos θ (r = R in θ alone)."""
        radius = trajectory["radius"] if trajectory.has("radius") else params.radius
        height = -radius * np.cos(trajectory["theta"])
        return MASS * (0.5 * trajectory["speed_squared"] + params.g * height)

    def energy_scale(self, params: LoopParams) -> float:
        return 0.5 * MASS * params.speed**2

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: every option set of OPTION_SETS, the three cases and end_angle against v0
        from 2 to 9 m/s at μ = 0.2, dt = 1 ms, 1.5 s each (every end but the loop's comes
        before 0.52 s; the loop's turn takes 0.82 s). Quick: each engine's default
        profile, the three cases and v0 = 3 m/s, 0.6 s each."""
        option_sets: tuple[tuple[str, Mapping[str, Any]], ...] = OPTION_SETS
        speeds: tuple[float, ...] = (2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0)
        duration = 1.5
        if quick:
            option_sets = tuple(
                (engine, {}) for engine in ("mujoco", "bullet", "pymunk", "textbook")
            )
            speeds, duration = (3.0, 7.0), 0.6
        return ReportPlan(
            option_sets=option_sets,
            dt=1e-3,
            duration=duration,
            cases=(STOPS, LEAVES, LOOPING),
            figure_case=LOOPING,
            sweeps=(
                Sweep(
                    "end_angle",
                    "speed",
                    speeds,
                    title="End angle against speed at the bottom",
                    caption=(
                        "With μ = 0.2 the body stops below θ = π/2 for v0 up to about "
                        "5.5 m/s and leaves the track above it beyond; the exact end angle "
                        "is continuous through π/2, where both happen at once."
                    ),
                    base={"friction": 0.2},
                    exact=exact_end_angle,
                ),
            ),
            time_series=(
                TimeSeries(
                    "speed_squared",
                    "Speed squared over time, looping without friction",
                    (
                        "Without friction v² = v0² − 2 g R (1 − cos θ) exactly, periodic "
                        "in time. On flat pieces every junction takes the part of the "
                        "velocity normal to the next piece: v² falls turn by turn (claim "
                        "junction-loss-falls-as-1-over-pieces)."
                    ),
                    exact=exact_speed_squared,
                ),
            ),
            notes=NOTES,
        )


@functools.cache
def _reference(params: LoopParams) -> LoopReference:
    end = _smooth_end(params)
    if not math.isfinite(end.theta):
        return LoopReference(end, math.inf)
    time = _smooth_time(params, end.theta)
    return LoopReference(end, float(time))


NOTES = (
    "The track is a circle of flat pieces (capsules, 256 by default) laid so that the body's "
    f"centre runs on the polygon of apothem R; the body is a sphere of radius {BODY_RADIUS:g} m "
    "that cannot rotate, the capsules' radius "
    f"{PIECE_RADIUS:g} m. On a flat piece nothing turns the body: each junction does, in "
    "one inelastic impulse that removes the velocity normal to the next piece: each costs "
    "the fraction sin²(2π/n) of v², about 2π/n per radian of travel "
    f"({junction_drag(256):.1%} per radian at n = 256), a faceting error, which every "
    "engine carries and the smooth reference does not; without friction a rigid contact's "
    "deviation from the smooth speed falls as 1/n (claim "
    "junction-loss-falls-as-1-over-pieces). With friction taking on those impulses, per "
    "radian, what the smooth circle's takes, §2's slide with the junctions' drag added "
    "gives Bullet's and pymunk's end-angle errors within 2 times (claims "
    "faceted-end-angle-bullet, faceted-end-angle-pymunk): the end-angle bands' prediction.",
    "MuJoCo's soft contact lets the body sink into the capsules, so near every junction "
    "it is in two or more contacts at once (claim mujoco-double-contact), as on the "
    "cycloid and circle tracks, where each junction's cost is measured; its loss does not "
    "fall with n (claim mujoco-loss-does-not-fall-with-pieces), and its end angle is the "
    "faceted slide's changed by up to 3 times either way (claim faceted-end-angle-mujoco). "
    "The capsules' radius changes every engine's junction loss, the body's radius "
    "MuJoCo's and Bullet's: the nuisances piece_radius and body_radius, findings.",
    "Restitution is 0 (it slides, it must not bounce off the junctions): Bullet and pymunk "
    "by the product of the bodies' restitutions, MuJoCo by a critically damped contact "
    "(solref damping ratio 1, the limit of ζ = −ln e/√(π² + ln² e) as e → 0). Friction is "
    "μ by each engine's rule (product in Bullet and pymunk, max of the two geoms in "
    "MuJoCo; without friction MuJoCo's contacts are frictionless, condim 1).",
    "The end is found the same way in every model: the stop where θ̇ falls to 0, the "
    "leaving where v² + g r cos θ falls to 0 (the normal force the state needs on a circle "
    "of its own radius r would pull). Speed and normal force are compared before the end "
    "only. The normal force is compared over windows of 1/32 turn (whole pieces; the mean "
    "of the samples in a window), since on flat pieces the force itself is a train of "
    "junction impulses, one step long in the stiff engines.",
)
