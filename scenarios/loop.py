"""A point body sliding with friction inside a vertical circle (PHYSICS.md §2).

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

from mechval.analytic import friction as exact
from mechval.engines import contact
from mechval.engines.base import stacked
from mechval.engines.bullet_engine import BulletModel, free_multibody, normal_force
from mechval.engines.mujoco_engine import MujocoModel, point_mass_inertia
from mechval.engines.pymunk_engine import PymunkModel
from mechval.engines.textbook import METHODS, SecondOrderODE
from mechval.scenarios import measure
from mechval.scenarios.bands import (
    ALL,
    EXPLICIT,
    MS,
    RK4,
    SYMPLECTIC,
    Band,
    flag_band,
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
    param,
)
from mechval.scenarios.plan import Case, ReportPlan, Sweep, TimeSeries

MASS = 1.0
"""kg: the body's mass (it scales every force alike; forces are quoted in m g)."""
BODY_RADIUS = 0.01
"""The body's collision radius r as a fraction of R: small beside the circle, so the
sphere is nearly the point the reference assumes (its centre runs on the circle anyway)."""
PIECE_RADIUS = 0.25
"""The capsules' radius ρ as a fraction of R. The inner faces do not depend on it, but the
engines do: with capsules about as thick as a piece is long (ρ = 0.02 R at n = 256)
Bullet and pymunk lost five times more at the junctions (speed_profile 0.07 against
0.014, μ = 0.2, v0 = 4 m/s); by 0.25 R this has converged (0.5 R agrees within 2%), and
pymunk's default collision slop (0.1 m of overlap left uncorrected) stays well inside."""

FORCE_WINDOWS = 32
"""Windows per turn over which the normal force is averaged (whole pieces each, bounded at
the middles of pieces, so each junction's impulse falls inside one)."""

COMPOUND_PIECES = 16
"""Track pieces per static Bullet body (its compound shapes keep at most 16 children)."""

THETA, THETA_DOT, SPEED_SQUARED, RADIUS, NORMAL_FORCE = range(5)
STOP, LEAVE, LOOPS = 0, 1, 2
"""The codes of end_kind."""
KIND_CODE = {
    exact.CircleEnd.STOPS: STOP,
    exact.CircleEnd.LEAVES: LEAVE,
    exact.CircleEnd.LOOPS: LOOPS,
}
KIND_NAME = {STOP: "stops", LEAVE: "leaves", LOOPS: "no end within the run (loops on)"}


@dataclass(frozen=True)
class LoopParams(ScenarioParams):
    """Parameters of the loop; every one a finite number."""

    radius: float = param(1.0, "m", "radius R of the path of the body's centre (> 0)")
    friction: float = param(0.2, "1", "Coulomb sliding friction μ of body and track (>= 0)")
    speed: float = param(4.0, "m/s", "speed v0 at the bottom, along the track (> 0)")
    pieces: int = param(256, "1", "flat track pieces in the full circle (>= 3)", integer=True)
    g: float = param(9.81, "m/s²", "gravitational acceleration (> 0)")

    def __post_init__(self):
        for name in ("radius", "speed", "g"):
            self.require_positive(name, getattr(self, name))
        self.require_nonnegative("friction", self.friction)
        self.require_at_least("pieces", self.pieces, 3)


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
    return BODY_RADIUS * params.radius


def track(params: LoopParams) -> list[Piece]:
    """The pieces: the axes form the regular polygon of apothem R + r + ρ, so each inner
    face lies at R + r and the body's centre runs on the polygon of apothem R."""
    rho = PIECE_RADIUS * params.radius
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
  </sensor>
</mujoco>"""
    polar = _Polar()

    def initialise(model, data):
        data.qvel[0] = params.speed

    def read_rollout(model, states, sensordata, values):
        # Full-physics state: [time, qpos (2), qvel (2), ...]; θ continues from the last
        # block's (the step loop reads block by block, the rollout all at once).
        polar.write_block(values, states[:, 1], states[:, 2] - R, states[:, 3], states[:, 4])
        values[:, NORMAL_FORCE] = sensordata[:, 0]

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
    )


# --- Bullet: a multibody of two prismatic links; compound static bodies of 16 pieces ----


def build_bullet(p, client, params: LoopParams, options) -> BulletModel:
    """Prismatic x (massless) then prismatic z carrying the sphere; capsule pieces."""
    R = params.radius
    p.setGravity(0, 0, -params.g, physicsClientId=client)
    body_friction, track_friction = contact.product_pair(params.friction)
    body_restitution, track_restitution = contact.product_pair(0.0)
    threshold = options["contact_processing_threshold"]
    extra = {} if threshold is None else {"contactProcessingThreshold": threshold}
    pieces = track(params)
    # Bullet's capsule lies along its local z: turned onto the tangent (cos θ, 0, sin θ).
    # Sixteen pieces a static body (createCollisionShapeArray keeps no more): Bullet's
    # cost per step grows with the number of bodies (a body per piece took 0.45 ms a
    # step at n = 256), not with the children of a compound.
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
            lateralFriction=track_friction,
            restitution=track_restitution,
            physicsClientId=client,
            **extra,
        )
    sphere = p.createCollisionShape(
        p.GEOM_SPHERE, radius=body_radius(params), physicsClientId=client
    )
    # The x link carries no mass, so x and z move the same mass m (Bullet accepts it:
    # the chain below joint 0 has mass m).
    body = p.createMultiBody(
        baseMass=0,
        basePosition=[0, 0, -R],
        linkMasses=[0.0, MASS],
        linkCollisionShapeIndices=[-1, sphere],
        linkVisualShapeIndices=[-1, -1],
        linkPositions=[[0, 0, 0], [0, 0, 0]],
        linkOrientations=[[0, 0, 0, 1], [0, 0, 0, 1]],
        linkInertialFramePositions=[[0, 0, 0], [0, 0, 0]],
        linkInertialFrameOrientations=[[0, 0, 0, 1], [0, 0, 0, 1]],
        linkParentIndices=[0, 1],
        linkJointTypes=[p.JOINT_PRISMATIC, p.JOINT_PRISMATIC],
        linkJointAxis=[[1, 0, 0], [0, 0, 1]],
        physicsClientId=client,
    )
    free_multibody(p, client, body)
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


def measured_end(trajectory: Trajectory, params: LoopParams) -> MeasuredEnd:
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


def _end_in_run(run: Measurement) -> tuple[int, str]:
    """The exact end kind within the run's time, and a note when it lies beyond it."""
    reference, t_last = run.reference, float(run.trajectory.times[-1])
    if reference.end_time > t_last:
        return LOOPS, (
            ""
            if reference.end.end is exact.CircleEnd.LOOPS
            else f"the exact slide ends at t = {reference.end_time:.4g} s, after the run"
        )
    return KIND_CODE[reference.end.end], ""


def _end_angle(run: Measurement) -> Comparison:
    expected, late = _end_in_run(run)
    if run.reference.end.end is exact.CircleEnd.LOOPS:
        return Comparison.unavailable("without friction it loops for ever: no end angle")
    if late:
        return Comparison.unavailable(late)
    end = measured_end(run.trajectory, run.params)
    if end.kind == LOOPS:
        return Comparison.unavailable(
            f"no end within the run (θ = {end.theta:.4g} rad at its end; exact end at "
            f"θ = {run.reference.end.theta:.4g} rad): see end_kind"
        )
    note = (
        ""
        if end.kind == expected
        else f"it {KIND_NAME[end.kind]}; exactly it {KIND_NAME[expected]}"
    )
    return measure.relative(end.theta, run.reference.end.theta, note=note)


def _end_kind(run: Measurement) -> Comparison:
    expected, late = _end_in_run(run)
    end = measured_end(run.trajectory, run.params)
    note = f"{KIND_NAME[end.kind]} at θ = {end.theta:.4g} rad; exactly {KIND_NAME[expected]}"
    return measure.flag(end.kind, expected, note="; ".join(filter(None, [note, late])))


def _before_end(run: Measurement) -> np.ndarray:
    """Indices of the samples before the measured end and within the exact slide's θ range,
    where u(θ) is the motion."""
    end = measured_end(run.trajectory, run.params)
    theta = run.trajectory["theta"][: end.rows]
    return np.flatnonzero(theta <= run.reference.end.theta)


def _exact_u(params: LoopParams, theta: np.ndarray) -> np.ndarray:
    return exact.circle_speed_squared(
        np.maximum(theta, 0.0), params.speed, params.radius, params.friction, g=params.g
    )


def _speed_profile(run: Measurement) -> Comparison:
    rows, params = _before_end(run), run.params
    theta = run.trajectory["theta"][rows]
    deviations = np.abs(run.trajectory["speed_squared"][rows] - _exact_u(params, theta))
    return measure.deviation(run.trajectory.times[rows], deviations / params.speed**2)


def _normal_force(run: Measurement) -> Comparison:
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
        return Comparison.unavailable("the motion before the end fills no whole window")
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
    end = exact.circle_slide_end(params.speed, params.radius, params.friction, g=params.g)
    top = 2 * np.pi if end.end is exact.CircleEnd.LOOPS else end.theta
    theta = np.linspace(0.0, top, 2001)
    times = exact.circle_slide_time(theta, params.speed, params.radius, params.friction, g=params.g)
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
    end = exact.circle_slide_end(params.speed, params.radius, params.friction, g=params.g)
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


# --- bands: what a careful user should expect of each engine (mechval.scenarios.bands) ---

BANDS = (
    *flag_band(
        "loop",
        "end_kind",
        ALL,
        "whether the body stops, leaves the track or loops on is decided by margins of "
        "many percent of v0 in the report's cases, far beyond any step or contact error",
    ),
    *(
        Band(
            "loop",
            "end_angle",
            "textbook",
            5e-3,
            "a first-order method finds the end (the speed or the normal force reaching 0) "
            "late or early by O(ω h) of the angle: ω h <= 7e-3 rad of end angles of 1-3 rad "
            "at v0 <= 7 m/s, R = 1 m, h = 1 ms",
            method,
            dt_max=5 * MS,
            order=1,
        )
        for method in (SYMPLECTIC, EXPLICIT)
    ),
    Band(
        "loop",
        "end_angle",
        "textbook",
        1e-7,
        "RK4's states are good to O((ω h)⁴); the end is interpolated between samples, "
        "good to about 1e-8 of the angle",
        RK4,
        dt_max=MS,
    ),
)


class Loop(Scenario):
    """A point body sliding with friction inside a vertical circle: it stops, leaves or
    loops."""

    name = "loop"
    bands = BANDS
    version = "1"
    summary = "point body sliding with friction inside a vertical circle: stop or leave angle (§2)"
    params_type = LoopParams
    default_duration = 1.5
    channels = (
        ChannelSpec("theta", "rad", "angle of the body's centre from the bottom, unwrapped"),
        ChannelSpec("theta_dot", "rad/s", "angular velocity (x ż − z ẋ)/r² about the centre"),
        ChannelSpec("speed_squared", "m²/s²", "v², from the body's velocity (R²θ̇² in θ alone)"),
        ChannelSpec(
            "radius",
            "m",
            "distance r of the body's centre from the circle's centre",
            absent="the textbook ODE is in θ alone, on the circle by construction",
        ),
        ChannelSpec(
            "normal_force",
            "N",
            "sum of the normal forces of the body's contacts (MuJoCo: a touch sensor "
            "around the body, of the state at the start of the step; Bullet: normalForce "
            "of getContactPoints after stepSimulation; pymunk: each arbiter's "
            "total_impulse along its normal, over dt, after the step)",
            absent="no contact in this model (the textbook ODE is in θ alone)",
        ),
    )
    observables = (
        ObservableSpec(
            "end_angle",
            "rad",
            "θ where the forward slide ends (stops or leaves), unwrapped: a relative error, "
            "so that a run ending a turn late shows 2π, not 0",
            _end_angle,
            requires=("theta", "theta_dot", "speed_squared"),
        ),
        ObservableSpec(
            "end_kind",
            "1",
            "how the forward slide ends within the run: 0 stops, 1 leaves, 2 no end (loops on)",
            _end_kind,
            kind=Kind.FLAG,
            requires=("theta", "theta_dot", "speed_squared"),
        ),
        ObservableSpec(
            "speed_profile",
            "1",
            "max |v² − u(θ)| / v0² before the end, u from §2's closed form at the body's θ",
            _speed_profile,
            kind=Kind.DEVIATION,
            requires=("theta", "theta_dot", "speed_squared"),
        ),
        ObservableSpec(
            "normal_force",
            "1",
            "max over windows of 1/32 turn (whole pieces) of |mean N − mean m(u/R + g cos θ)| "
            "/ (m g) before the end, both over the samples in the window",
            _normal_force,
            kind=Kind.DEVIATION,
            requires=("theta", "theta_dot", "speed_squared", "normal_force"),
        ),
    )
    builders = {
        "mujoco": build_mujoco,
        "bullet": build_bullet,
        "pymunk": build_pymunk,
        "textbook": build_textbook,
    }

    def reference(self, params: LoopParams, model_info: Mapping[str, float]) -> LoopReference:
        return _reference(params)

    def initial_channels(self, params: LoopParams) -> Mapping[str, float]:
        return {
            "theta": 0.0,
            "theta_dot": params.speed / params.radius,
            "speed_squared": params.speed**2,
            "radius": params.radius,
        }

    def energy(self, params: LoopParams, trajectory: Trajectory) -> np.ndarray:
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
                        "velocity normal to the next piece: v² falls turn by turn."
                    ),
                    exact=exact_speed_squared,
                ),
            ),
            notes=NOTES,
        )


@functools.cache
def _reference(params: LoopParams) -> LoopReference:
    end = exact.circle_slide_end(params.speed, params.radius, params.friction, g=params.g)
    if not math.isfinite(end.theta):
        return LoopReference(end, math.inf)
    time = exact.circle_slide_time(
        end.theta, params.speed, params.radius, params.friction, g=params.g
    )
    return LoopReference(end, float(time))


NOTES = (
    "The track is a circle of flat pieces (capsules, 256 by default) laid so that the body's "
    "centre runs on the polygon of apothem R; the body is a sphere of radius 0.01 R that "
    "cannot rotate. On a flat piece nothing turns the body: each junction does, in one "
    "inelastic impulse that removes the velocity normal to the next piece. Friction on "
    "those impulses takes, per radian, what the smooth circle's friction takes, but each "
    "junction also costs a fraction (2π/n)² of v², about 2π/n per radian of travel (2.5% "
    "per radian at n = 256): a faceting error, which every engine carries and the smooth "
    "reference does not.",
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
