"""A ball sliding without friction in a valley of flat pieces: shared geometry, models and
observables of the ``cycloid`` and ``circle_track`` scenarios (PHYSICS.md §4–§6).

Geometry (:func:`lay_track`). The ball's centre is to run on a smooth curve r(p) in
the vertical x–z plane (z up, concave up, traversed towards +x). The curve is
sampled at ``pieces + 1`` parameter values p_i; the chords between them form the
polygon inscribed in the curve, which is the path of the ball's centre. Each piece
is its chord moved outward (away from the centre of curvature) by the ball's radius
r, and cut where it meets its neighbours' offset lines, so the pieces form a closed
polyline: a ball of radius r touching piece i has its centre on chord i, and at a
junction, touching both pieces, its centre is on the curve itself. The smooth
curve is the limit of many pieces; the reference of the period is the smooth
curve's.

The pieces are joined at concave corners that turn the tangent by δ_i. A rigid
ball that keeps sliding (restitution 0) loses the velocity component normal to the
new piece there, v → v cos δ_i: each junction costs the fraction sin² δ_i of the
kinetic energy. :func:`faceted_motion` solves this rigid faceted model exactly
(uniform acceleration along each chord, the jump at each corner): it is the
reference of the energy lost per period, and its period shows the faceting alone.
A restitution of 0 is also what each engine gives by default (MuJoCo's critically
damped contact, Bullet's and pymunk's zero restitution) and what keeps the ball on
the track: with e = 1 it would hop off at every corner (normal speed v sin δ),
which is no longer a ball on a curve.

Models, the same for every curve: MuJoCo, a sphere on slide joints x and z (it
cannot turn, so contacts act at its centre) among box pieces, frictionless
(condim 1); Bullet, one static box body per piece and a sphere that is a
prismatic x–z multibody (``coordinates=reduced``), a floating-base multibody or a
maximal-coordinate rigid body, lateral friction 0; pymunk, static Segments and a
Circle on a body of infinite moment, friction and elasticity 0. The textbook
integrators solve the scenario's ODE on the *smooth* curve (given by the
scenario), not the pieces.

A scenario on this module subclasses :class:`TrackScenario` and gives the curve,
its parameter range, the release point and the smooth curve's ODE and period.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from mechval.engines import contact
from mechval.engines.base import stacked
from mechval.engines.bullet_engine import BulletModel, free_multibody, normal_force, set_inertia
from mechval.engines.mujoco_engine import MujocoModel
from mechval.engines.pymunk_engine import PymunkModel
from mechval.engines.textbook import SecondOrderODE
from mechval.scenarios import measure
from mechval.scenarios.bands import MS, SYMPLECTIC, Band
from mechval.scenarios.base import (
    ChannelSpec,
    Comparison,
    Measurement,
    ObservableSpec,
    Scenario,
    ScenarioParams,
    Trajectory,
)
from mechval.scenarios.plan import Case, ReportPlan, Sweep

MASS = 1.0
"""kg: the ball's mass. Nothing here depends on it except the contact force channel."""

THICKNESS = 0.02
"""m: depth of a box piece below its surface (MuJoCo, Bullet); deep enough that no ball
here reaches through it in a step."""

HALF_WIDTH = 0.1
"""m: half-width of a box piece across the plane of motion (MuJoCo, Bullet)."""

OVERLAP = 0.5
"""Each box is extended past its corners by this fraction of its thickness, under its
neighbours' surfaces (outside the valley, which is convex), so that a ball at a
junction meets two faces and no gap or box edge."""

X, Z, X_DOT, Z_DOT, CONTACT_FORCE = range(5)

Point = Callable[[float], tuple[float, float]]


# --- geometry ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Track:
    """``pieces`` flat pieces laid so that a ball of ``ball_radius`` has its centre on the
    polygon inscribed in a curve (see the module's docstring). Arrays are (x, z) rows."""

    parameters: np.ndarray
    """Curve parameters p_0 < … < p_N of the polygon's vertices, shape (N + 1,)."""
    vertices: np.ndarray
    """The ball centre's path: points r(p_i) of the curve, shape (N + 1, 2)."""
    starts: np.ndarray
    """First end of each piece's surface, shape (N, 2)."""
    ends: np.ndarray
    """Second end of each piece's surface, shape (N, 2)."""
    ball_radius: float
    """r, m: the distance between each piece's surface and the centre's chord."""

    @property
    def pieces(self) -> int:
        """Number of pieces N."""
        return len(self.starts)

    @property
    def directions(self) -> np.ndarray:
        """Unit tangent of each chord (and piece), towards +x, shape (N, 2)."""
        chords = np.diff(self.vertices, axis=0)
        return chords / np.linalg.norm(chords, axis=1)[:, None]

    @property
    def outward_normals(self) -> np.ndarray:
        """Unit normal of each piece pointing out of the valley (right of the tangent)."""
        t = self.directions
        return np.column_stack([t[:, 1], -t[:, 0]])

    @property
    def corner_angles(self) -> np.ndarray:
        """Angle δ_i by which the tangent turns at each inner vertex, rad, shape (N − 1,)."""
        angles = np.arctan2(self.directions[:, 1], self.directions[:, 0])
        return np.diff(angles)

    @property
    def lowest_height(self) -> float:
        """Height of the lowest point of the centre's path, m."""
        return float(np.min(self.vertices[:, 1]))

    def centre_height(self, x: float) -> float:
        """Height of the centre's path (the chord) above ``x``, m."""
        xs, zs = self.vertices[:, 0], self.vertices[:, 1]
        if not xs[0] <= x <= xs[-1]:
            raise ValueError(f"x = {x!r} is outside the track [{xs[0]!r}, {xs[-1]!r}]")
        return float(np.interp(x, xs, zs))


def lay_track(point: Point, p_start: float, p_end: float, pieces: int, ball_radius: float):
    """Lay ``pieces`` flat pieces under the curve ``point(p) = (x, z)``, p in [p_start,
    p_end], equally spaced in p, so that a ball of radius ``ball_radius`` touching them
    has its centre on the inscribed polygon.

    The curve must run towards +x and be concave up (a valley); each piece is its chord
    moved out of the valley by the radius and cut where it meets its neighbours.

    Args:
        point: the centre's curve, p → (x, z).
        p_start, p_end: parameter range covered, p_start < p_end.
        pieces: number of pieces N >= 1.
        ball_radius: r >= 0, m.

    Returns:
        The :class:`Track`.

    Raises:
        ValueError: a bad range, count or radius, or a curve that is not a valley.
    """
    if not p_start < p_end:
        raise ValueError(f"p_start must be < p_end, got {p_start!r} and {p_end!r}")
    if pieces < 1:
        raise ValueError(f"pieces must be >= 1, got {pieces!r}")
    if not ball_radius >= 0:
        raise ValueError(f"ball_radius must be >= 0, got {ball_radius!r}")
    parameters = np.linspace(p_start, p_end, pieces + 1)
    vertices = np.array([point(float(p)) for p in parameters], dtype=float)
    chords = np.diff(vertices, axis=0)
    if not np.all(chords[:, 0] > 0):
        raise ValueError("the curve must run towards +x over the whole range")
    t = chords / np.linalg.norm(chords, axis=1)[:, None]
    turning = t[:-1, 0] * t[1:, 1] - t[:-1, 1] * t[1:, 0]
    if not np.all(turning > 0):
        raise ValueError("the curve must be concave up (a valley) over the whole range")
    normals = np.column_stack([t[:, 1], -t[:, 0]])
    # Offset lines of chords i − 1 and i meet at V_i + r (n_{i−1} + n_i)/(1 + n_{i−1}·n_i).
    inner = (
        vertices[1:-1]
        + ball_radius
        * (normals[:-1] + normals[1:])
        / (1.0 + np.sum(normals[:-1] * normals[1:], axis=1))[:, None]
    )
    starts = np.vstack([vertices[:1] + ball_radius * normals[:1], inner])
    ends = np.vstack([inner, vertices[-1:] + ball_radius * normals[-1:]])
    return Track(parameters, vertices, starts, ends, float(ball_radius))


# --- the rigid faceted model, solved exactly ------------------------------------------------


SPENT = 1e-12
"""A faceted swing with less than this fraction of its release energy left is over."""


class FacetedMotion(NamedTuple):
    """The rigid ball on the rigid pieces, sliding, with restitution 0 at the corners."""

    turn_times: np.ndarray
    """Times the ball turns back (its velocity along the chord is 0), after t = 0, s."""
    turn_energies: np.ndarray
    """Mechanical energy per unit mass g z at each turn, J/kg."""
    crossings: np.ndarray
    """Times the centre passes x = 0 towards +x, s."""


def _time_to_cover(distance: float, speed: float, acceleration: float) -> float | None:
    """Time for distance >= 0 at initial speed >= 0 and constant acceleration, None if
    the motion turns back first (the stable root of d = v t + a t²/2)."""
    discriminant = speed * speed + 2.0 * acceleration * distance
    if discriminant < 0:
        return None
    root = speed + math.sqrt(discriminant)
    return 2.0 * distance / root if root > 0 else 0.0


def faceted_motion(track: Track, x0: float, g: float, duration: float) -> FacetedMotion:
    """Exact motion of the ball's centre on the track's polygon, released at rest above
    ``x0``, for ``duration`` seconds (see :class:`FacetedMotion`).

    On chord i the motion is uniformly accelerated (−g times the chord's rise per length);
    at a corner the velocity keeps its part along the new chord, v → v cos δ.
    """
    vertices, directions = track.vertices, track.directions
    lengths = np.linalg.norm(np.diff(vertices, axis=0), axis=1)
    cosines = np.cos(track.corner_angles)
    piece = int(np.clip(np.searchsorted(vertices[:, 0], x0) - 1, 0, track.pieces - 1))
    u = (x0 - vertices[piece, 0]) / directions[piece, 0]  # distance along the chord
    v, t = 0.0, 0.0
    z0 = track.centre_height(x0)
    turn_times, turn_energies, crossings = [], [], []
    while t < duration:
        a = -g * directions[piece, 1]
        if v == 0 and a == 0:  # at rest on a level chord: it stays there
            break
        # x = 0 on this chord, if it is there: distance along it from V_i.
        u_zero = -vertices[piece, 0] / directions[piece, 0]
        on_chord = 0.0 <= u_zero <= lengths[piece]
        if v > 0 or (v == 0 and a > 0):
            span = _time_to_cover(lengths[piece] - u, v, a)
            if on_chord and u_zero > u:
                reach = _time_to_cover(u_zero - u, v, a)
                if reach is not None and (span is None or reach <= span):
                    crossings.append(t + reach)
            if span is not None:  # to the far corner, and onto the next chord
                t += span
                v = (v + a * span) * (cosines[piece] if piece < track.pieces - 1 else 0.0)
                if piece == track.pieces - 1:
                    raise ValueError("the ball left the track at its upper end")
                piece, u = piece + 1, 0.0
                continue
        else:
            span = _time_to_cover(u, -v, -a)
            if span is not None:  # back to the near corner, onto the chord before
                t += span
                if piece == 0:
                    raise ValueError("the ball left the track at its lower end")
                v = (v + a * span) * cosines[piece - 1]
                piece = piece - 1
                u = lengths[piece]
                continue
        # It turns back on this chord: v = 0 after |v|/|a|.
        stop = -v / a
        u += v * stop + 0.5 * a * stop * stop
        t += stop
        v = 0.0
        turn_times.append(t)
        turn_energies.append(g * (vertices[piece, 1] + u * directions[piece, 1]))
        # With a corner at the bottom the swings die out in finitely many seconds through
        # infinitely many turns: stop once the swing is spent.
        if turn_energies[-1] - g * track.lowest_height <= SPENT * g * (z0 - track.lowest_height):
            break
    return FacetedMotion(np.array(turn_times), np.array(turn_energies), np.array(crossings))


# --- engine models ------------------------------------------------------------------------


def _quaternion_about_y(angle: float) -> tuple[float, float, float, float]:
    """(w, x, y, z) of a rotation by ``angle`` about +y."""
    return (math.cos(angle / 2), 0.0, math.sin(angle / 2), 0.0)


def _boxes(track: Track):
    """Each piece as a box: (centre (x, z), half-length, slope angle α of its surface).

    The box's top face is the piece's surface, extended by OVERLAP · THICKNESS past both
    corners; the box lies outside the valley."""
    for start, end, normal in zip(track.starts, track.ends, track.outward_normals, strict=True):
        half_length = 0.5 * float(np.linalg.norm(end - start)) + OVERLAP * THICKNESS
        centre = 0.5 * (start + end) + 0.5 * THICKNESS * normal
        alpha = math.atan2(end[1] - start[1], end[0] - start[0])
        yield (float(centre[0]), float(centre[1])), half_length, alpha


def mujoco_track_geoms(track: Track, solref: tuple[float, float]) -> str:
    """MJCF ``<geom>`` lines of the track's box pieces, frictionless (condim 1), with
    contact ``solref``. MuJoCo meshes collide as convex hulls, so a concave track is
    built from boxes."""
    lines = []
    for (x, z), half_length, alpha in _boxes(track):
        # A rotation by −α about +y turns the box's +x axis to (cos α, 0, sin α).
        w, qx, qy, qz = _quaternion_about_y(-alpha)
        lines.append(
            f'<geom type="box" size="{half_length!r} {HALF_WIDTH!r} {0.5 * THICKNESS!r}" '
            f'pos="{x!r} 0 {z!r}" quat="{w!r} {qx!r} {qy!r} {qz!r}" condim="1" '
            f'solref="{solref[0]!r} {solref[1]!r}"/>'
        )
    return "\n    ".join(lines)


def bullet_track_bodies(p, client: int, track: Track, *, friction: float, restitution: float):
    """One static box body per piece (``createCollisionShapeArray`` keeps only 16
    children), each with the given lateral friction and restitution. Returns their ids."""
    bodies = []
    for (x, z), half_length, alpha in _boxes(track):
        shape = p.createCollisionShape(
            p.GEOM_BOX,
            halfExtents=[half_length, HALF_WIDTH, 0.5 * THICKNESS],
            physicsClientId=client,
        )
        w, qx, qy, qz = _quaternion_about_y(-alpha)
        body = p.createMultiBody(
            baseMass=0,
            baseCollisionShapeIndex=shape,
            basePosition=[x, 0.0, z],
            baseOrientation=[qx, qy, qz, w],
            physicsClientId=client,
        )
        p.changeDynamics(
            body,
            -1,
            lateralFriction=friction,
            restitution=restitution,
            physicsClientId=client,
        )
        bodies.append(body)
    return bodies


def pymunk_track_segments(pymunk, space, track: Track, *, friction: float, elasticity: float):
    """The track's pieces as static Segments of radius 0, each linked to its neighbours
    (so a ball crossing a junction is not caught on a segment's end). Returns them."""
    segments = []
    for start, end in zip(track.starts, track.ends, strict=True):
        segment = pymunk.Segment(space.static_body, tuple(start), tuple(end), 0.0)
        segment.friction = friction
        segment.elasticity = elasticity
        segments.append(segment)
    # The two end pieces get a collinear neighbour beyond their free ends.
    before = np.vstack([2 * track.starts[:1] - track.ends[:1], track.starts[:-1]])
    after = np.vstack([track.ends[1:], 2 * track.ends[-1:] - track.starts[-1:]])
    for segment, previous, following in zip(segments, before, after, strict=True):
        segment.set_neighbors(tuple(previous), tuple(following))
    space.add(*segments)
    return segments


@dataclass(frozen=True)
class Release:
    """Where the ball starts: at rest, its centre on the track's polygon above ``x``."""

    track: Track
    """The pieces."""
    x: float
    """Horizontal position of the centre, m."""
    g: float
    """Gravitational acceleration, m/s²."""

    @property
    def z(self) -> float:
        """Height of the centre: the chord's above ``x``."""
        return self.track.centre_height(self.x)


def _track_info(track: Track) -> dict[str, float]:
    return {"pieces": float(track.pieces)}


def mujoco_solref(options: Mapping[str, Any]) -> tuple[float, float]:
    """The track's contact solref from the MuJoCo options (restitution 0)."""
    return contact.mujoco_restitution_solref(
        0.0, timeconst=options["contact_timeconst"], stiffness=options["contact_stiffness"]
    )


def build_mujoco_ball(release: Release, options: Mapping[str, Any]) -> MujocoModel:
    """A sphere on slide joints x and z among the box pieces; contact force from a touch
    sensor on a site enclosing the ball (the sum of its contacts' normal forces)."""
    track, r = release.track, release.track.ball_radius
    solref = mujoco_solref(options)
    xml = f"""<mujoco model="ball_on_track">
  <option gravity="0 0 {-release.g!r}"/>
  <worldbody>
    {mujoco_track_geoms(track, solref)}
    <body name="ball">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <geom type="sphere" size="{r!r}" mass="{MASS!r}" condim="1"
            solref="{solref[0]!r} {solref[1]!r}"/>
      <site name="ball" size="{1.5 * r!r}"/>
    </body>
  </worldbody>
  <sensor>
    <touch name="contact_force" site="ball"/>
  </sensor>
</mujoco>"""

    def initialise(model, data):
        data.qpos[:] = (release.x, release.z)
        data.qvel[:] = 0.0

    def read_rollout(model, states, sensordata, values):
        # Full-physics state: [time, qpos (x, z), qvel (ẋ, ż), ...].
        values[:, [X, Z, X_DOT, Z_DOT]] = states[:, 1:5]
        values[:, CONTACT_FORCE] = sensordata[:, 0]

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
        model_info=_track_info(track),
    )


BULLET_CARRIAGE_MASS = 1e-9
"""kg: the massless x carriage of Bullet's prismatic x–z ball (a multibody link needs a
mass); its share of the ball's inertia along x is this over MASS."""


def build_bullet_ball(p, client: int, release: Release, options: Mapping[str, Any]):
    """The ball among one static box body per piece, lateral friction 0 and restitution
    0 by Bullet's product rule; contact force: the sum of getContactPoints' normalForce
    after the step."""
    track, r = release.track, release.track.ball_radius
    p.setGravity(0, 0, -release.g, physicsClientId=client)
    ball_friction, track_friction = contact.product_pair(0.0)
    ball_restitution, track_restitution = contact.product_pair(0.0)
    bullet_track_bodies(p, client, track, friction=track_friction, restitution=track_restitution)
    sphere = p.createCollisionShape(p.GEOM_SPHERE, radius=r, physicsClientId=client)
    coordinates = options["coordinates"]
    if coordinates == "reduced":
        ball = p.createMultiBody(
            baseMass=0,
            basePosition=[0, 0, 0],
            linkMasses=[BULLET_CARRIAGE_MASS, MASS],
            linkCollisionShapeIndices=[-1, sphere],
            linkVisualShapeIndices=[-1, -1],
            linkPositions=[[0, 0, 0], [0, 0, 0]],
            linkOrientations=[[0, 0, 0, 1]] * 2,
            linkInertialFramePositions=[[0, 0, 0]] * 2,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
            linkParentIndices=[0, 1],
            linkJointTypes=[p.JOINT_PRISMATIC, p.JOINT_PRISMATIC],
            linkJointAxis=[[1, 0, 0], [0, 0, 1]],
            physicsClientId=client,
        )
        link = 1
        free_multibody(p, client, ball)
        p.resetJointState(ball, 0, release.x, 0.0, physicsClientId=client)
        p.resetJointState(ball, 1, release.z, 0.0, physicsClientId=client)
    else:
        ball = p.createMultiBody(
            baseMass=MASS,
            baseCollisionShapeIndex=sphere,
            basePosition=[release.x, 0.0, release.z],
            useMaximalCoordinates=int(coordinates == "maximal"),
            physicsClientId=client,
        )
        link = -1
        free_multibody(p, client, ball)
        set_inertia(p, client, ball, -1, MASS, [0.4 * MASS * r * r] * 3)
    p.changeDynamics(
        ball,
        link,
        lateralFriction=ball_friction,
        restitution=ball_restitution,
        physicsClientId=client,
    )
    threshold = options["contact_processing_threshold"]
    if threshold is not None:
        for body in range(p.getNumBodies(physicsClientId=client)):
            body_id = p.getBodyUniqueId(body, physicsClientId=client)
            p.changeDynamics(
                body_id,
                link if body_id == ball else -1,
                contactProcessingThreshold=threshold,
                physicsClientId=client,
            )

    def sample():
        if link == 1:
            return (
                p.getJointState(ball, 0, physicsClientId=client),
                p.getJointState(ball, 1, physicsClientId=client),
            )
        pose = p.getBasePositionAndOrientation(ball, physicsClientId=client)
        return pose[0], p.getBaseVelocity(ball, physicsClientId=client)[0]

    def sample_forces():
        return p.getContactPoints(bodyA=ball, linkIndexA=link, physicsClientId=client)

    def derive(samples, force_samples, dt, values):
        if link == 1:
            x, x_dot = stacked([joint_x[:2] for joint_x, _ in samples], 2).T
            z, z_dot = stacked([joint_z[:2] for _, joint_z in samples], 2).T
        else:
            x, _, z = stacked([position for position, _ in samples], 3).T
            x_dot, _, z_dot = stacked([velocity for _, velocity in samples], 3).T
        values[:, X], values[:, Z], values[:, X_DOT], values[:, Z_DOT] = x, z, x_dot, z_dot
        values[:, CONTACT_FORCE] = [normal_force(points) for points in force_samples]

    return BulletModel(sample, sample_forces, derive, model_info=_track_info(track))


def build_pymunk_ball(pymunk, space, release: Release, options: Mapping[str, Any]):
    """A Circle on a body of infinite moment (it slides, never turns) among static
    Segments; friction and elasticity 0 by pymunk's product rule. Contact force: the
    total impulse of the ball's arbiters over the step, divided by dt."""
    track = release.track
    space.gravity = (0.0, -release.g)
    ball_friction, track_friction = contact.product_pair(0.0)
    ball_elasticity, track_elasticity = contact.product_pair(0.0)
    pymunk_track_segments(
        pymunk, space, track, friction=track_friction, elasticity=track_elasticity
    )
    body = pymunk.Body(MASS, math.inf)
    body.position = (release.x, release.z)
    circle = pymunk.Circle(body, track.ball_radius)
    circle.friction = ball_friction
    circle.elasticity = ball_elasticity
    space.add(body, circle)

    def sample():
        return body.position, body.velocity

    def sample_forces():
        impulses = []
        body.each_arbiter(lambda arbiter: impulses.append(arbiter.total_impulse))
        return impulses

    def derive(samples, force_samples, dt, values):
        values[:, [X, Z]] = stacked([position for position, _ in samples], 2)
        values[:, [X_DOT, Z_DOT]] = stacked([velocity for _, velocity in samples], 2)
        # The summed impulse's size, as math.hypot gives it (np.hypot may differ in the
        # last bit), per sample: one call per step, over the few pieces touched.
        hypot = math.hypot
        sizes = [
            hypot(sum(j.x for j in impulses), sum(j.y for j in impulses))
            for impulses in force_samples
        ]
        values[:, CONTACT_FORCE] = np.array(sizes) / dt

    return PymunkModel(sample, sample_forces, derive, model_info=_track_info(track))


def smooth_ode(q0: float, acceleration, position_velocity) -> SecondOrderODE:
    """The textbook model: q̈ = a(q) on the smooth curve in its own coordinate q, from
    rest at q0; ``position_velocity(q, q̇)`` gives (x, z, ẋ, ż) of the centre, element-wise
    on arrays of samples."""

    def channels(q, v, values):
        values[:, X], values[:, Z], values[:, X_DOT], values[:, Z_DOT] = position_velocity(
            q[:, 0], v[:, 0]
        )
        values[:, CONTACT_FORCE] = math.nan

    return SecondOrderODE(
        q0=np.array([q0]),
        v0=np.array([0.0]),
        acceleration=lambda q, v: np.array([acceleration(q[0])]),
        channels=channels,
        model_info={"pieces": 0.0},
    )


# --- observables ----------------------------------------------------------------------------


class TrackReference(NamedTuple):
    """What the observables compare with."""

    period: float
    """Period on the smooth curve, s."""
    faceted: FacetedMotion | None
    """The rigid faceted model's exact motion; None for a model on the smooth curve."""
    lowest_height: float
    """Height of the lowest point of the model's centre path, m."""
    swing_energy: float
    """Energy per unit mass above that lowest point at release, J/kg."""


def _turn_indices(velocity: np.ndarray) -> np.ndarray:
    """Samples after which ẋ changes sign: the ball turns back there (t = 0 excluded)."""
    sign = np.sign(velocity)
    return np.flatnonzero(sign[1:-1] * sign[2:] < 0) + 1


def _period(run: Measurement) -> Comparison:
    times, x, vx = run.trajectory.times, run.trajectory["x"], run.trajectory["x_dot"]
    period = measure.mean_period(measure.crossing_times(times, x, vx))
    if period is None:
        return Comparison.unavailable("fewer than two crossings of the bottom in the run")
    faceted = run.reference.faceted
    note = ""
    if faceted is not None:
        rigid = measure.mean_period(faceted.crossings[faceted.crossings <= times[-1]])
        if rigid is not None:
            note = (
                f"rigid faceted track: T = {rigid:.6g} s (its faceting and junction losses alone)"
            )
    return measure.relative(period, run.reference.period, note=note)


def _loss_per_period(turn_energies: np.ndarray, swing_energy: float) -> tuple[float, int]:
    """Mean energy lost per period between the first turn and the last turn on the same
    side, over the swing energy at release; and the number of periods it spans."""
    periods = (len(turn_energies) - 1) // 2
    lost = turn_energies[0] - turn_energies[2 * periods]
    return lost / (periods * swing_energy), periods


def _energy_loss(run: Measurement) -> Comparison:
    trajectory, reference = run.trajectory, run.reference
    energy = run.scenario.energy(run.params, trajectory) / MASS
    turns = _turn_indices(trajectory["x_dot"])
    if len(turns) < 3:
        return Comparison.unavailable("fewer than three turns in the run: no whole period")
    measured, periods = _loss_per_period(energy[turns], reference.swing_energy)
    if reference.faceted is None:
        return measure.relative(
            measured,
            0.0,
            note="smooth curve: no junctions, the exact loss is 0 (the integrator's own drift)",
        )
    exact_turns = reference.faceted.turn_energies[: 2 * periods + 1]
    if len(exact_turns) < 2 * periods + 1:
        return Comparison.unavailable("the run turned more often than the rigid faceted model")
    expected, _ = _loss_per_period(exact_turns, reference.swing_energy)
    return measure.relative(
        measured,
        expected,
        note=f"over {periods} period(s) from the first turn; reference: rigid faceted track, "
        "restitution 0 at the junctions",
    )


CHANNELS = (
    ChannelSpec("x", "m", "horizontal position of the ball's centre (0 at the lowest point)"),
    ChannelSpec("z", "m", "height of the ball's centre (0 at the smooth curve's lowest point)"),
    ChannelSpec("x_dot", "m/s", "horizontal velocity of the centre"),
    ChannelSpec("z_dot", "m/s", "vertical velocity of the centre"),
    ChannelSpec(
        "contact_force",
        "N",
        "total normal force of the track on the ball, from the engine's own contacts "
        "(MuJoCo: a touch sensor on a site enclosing the ball, of the state before the "
        "step; Bullet: getContactPoints' normalForce summed after the step; pymunk: the "
        "magnitude of the ball's arbiters' total_impulse vectors summed after the step, "
        "over dt: the resultant of normal and friction parts, not a sum of normal forces)",
        absent="the textbook ODE is on the smooth curve in its own coordinate: no contact",
    ),
)

OBSERVABLES = (
    ObservableSpec(
        "period",
        "s",
        "mean time between the centre's crossings of x = 0 towards +x over the run, "
        "against the smooth curve's period",
        _period,
        requires=("x", "x_dot"),
        # The crossings' Hermite extraction is exact to ~1e-14 s; the faceting error
        # (> 1e-4 here) and the contact handling are far above it.
        convergence_floor=1e-12,
        saturation=0.01,
    ),
    ObservableSpec(
        "energy_loss",
        "1",
        "mechanical energy lost per period over the swing energy at release, from the "
        "energy at the turns (first turn to the last turn on the same side); reference: "
        "the rigid faceted track with restitution 0, 0 on the smooth curve",
        _energy_loss,
        requires=("x", "z", "x_dot", "z_dot"),
    ),
)


def track_bands(scenario: str, omega: float) -> tuple[Band, ...]:
    """The cycloid's and the circle's period bands; ``omega`` = 2π/T, rad/s."""
    estimate = (omega * MS) ** 2 / 24
    return (
        Band(
            scenario,
            "period",
            "textbook",
            2.5 * estimate,
            f"symplectic Euler on the smooth curve: period error (ω h)²/24 = {estimate:.1e} "
            f"(ω = {omega:.2f} rad/s, h = 1 ms), with margin for the amplitude's share",
            SYMPLECTIC,
            dt_max=5 * MS,
            order=2,
        ),
        *(
            Band(
                scenario,
                "period",
                engine,
                1e-2,
                f"{engine} rolls on 101 flat pieces, not the smooth curve: the polygon's "
                "corners turn the velocity by δ = π/100 each, changing the period by "
                "O(δ²) = 1e-3, and each corner is a contact event the solver resolves over "
                "a step: 1 % in all",
            )
            for engine in ("mujoco", "bullet", "pymunk")
        ),
    )


class TrackScenario(Scenario):
    """A frictionless ball released at rest in a valley of flat pieces laid on a curve.

    Subclasses give the curve (:meth:`curve_point`, :meth:`parameter_range`), the
    release (:meth:`release_parameter`), the smooth curve's period and ODE; this base
    lays the track and provides the channels, observables, energy and engine models.
    """

    channels = CHANNELS
    observables = OBSERVABLES
    builders: Mapping[str, Callable]

    def __init__(self) -> None:
        self.builders = {
            "mujoco": lambda params, options: build_mujoco_ball(self.release(params), options),
            "bullet": lambda p, client, params, options: build_bullet_ball(
                p, client, self.release(params), options
            ),
            "pymunk": lambda pymunk, space, params, options: build_pymunk_ball(
                pymunk, space, self.release(params), options
            ),
            "textbook": lambda params, options: self.smooth_ode(params),
        }

    @abstractmethod
    def curve_point(self, params: ScenarioParams, p: float) -> tuple[float, float]:
        """The centre's smooth curve (x, z) at parameter p, lowest point (0, 0)."""

    @abstractmethod
    def parameter_range(self, params: ScenarioParams) -> tuple[float, float]:
        """The range of p the pieces cover."""

    @abstractmethod
    def release_parameter(self, params: ScenarioParams) -> float:
        """The curve parameter of the release point."""

    @abstractmethod
    def smooth_period(self, params: ScenarioParams) -> float:
        """Exact period on the smooth curve, s."""

    @abstractmethod
    def smooth_ode(self, params: ScenarioParams) -> SecondOrderODE:
        """The textbook model on the smooth curve (:func:`smooth_ode`)."""

    def track(self, params: ScenarioParams) -> Track:
        """The pieces of ``params``."""
        low, high = self.parameter_range(params)
        return lay_track(
            lambda p: self.curve_point(params, p), low, high, params.pieces, params.ball_radius
        )

    def release(self, params: ScenarioParams) -> Release:
        """The ball's start on the pieces: at rest, its centre on the chord above the
        smooth curve's release point."""
        x0, _ = self.curve_point(params, self.release_parameter(params))
        return Release(self.track(params), x0, params.g)

    def reference(self, params: ScenarioParams, model_info: Mapping[str, float]):
        period = self.smooth_period(params)
        _, z0 = self.curve_point(params, self.release_parameter(params))
        if not model_info.get("pieces"):
            return TrackReference(period, None, 0.0, params.g * z0)
        release = self.release(params)
        # Long enough for every turn a run of the plan can show.
        faceted = faceted_motion(release.track, release.x, params.g, 40.0 * period)
        lowest = release.track.lowest_height
        return TrackReference(period, faceted, lowest, params.g * (release.z - lowest))

    def initial_channels(self, params: ScenarioParams) -> Mapping[str, float]:
        # z is left out: the engines start on the chord, the textbook ODE on the curve
        # below it (they differ by the chord's sagitta, part of the faceting).
        x0, _ = self.curve_point(params, self.release_parameter(params))
        return {"x": x0, "x_dot": 0.0, "z_dot": 0.0}

    def energy(self, params: ScenarioParams, trajectory: Trajectory) -> np.ndarray:
        speed2 = trajectory["x_dot"] ** 2 + trajectory["z_dot"] ** 2
        return MASS * (params.g * trajectory["z"] + 0.5 * speed2)

    def energy_scale(self, params: ScenarioParams) -> float:
        _, z0 = self.curve_point(params, self.release_parameter(params))
        return MASS * params.g * z0


# --- the report's plan ----------------------------------------------------------------------

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"contact_timeconst": 0.002}),
    ("bullet", {}),
    ("bullet", {"contact_processing_threshold": 0.0}),
    ("pymunk", {}),
    ("pymunk", {"collision_slop": 0.0}),
    ("textbook", {}),
)
"""Each engine's default profile, then what matters for a ball sliding over junctions:
MuJoCo's contact time constant (its stiffness; 0.002 s is two steps of the plan's dt,
the stiffest MuJoCo allows), Bullet's contact processing threshold (by default it
takes in a neighbouring piece's contact before the ball reaches it), pymunk's
collision slop (its default 0.1 m is five ball radii); the textbook's symplectic Euler
on the smooth curve."""


@dataclass(frozen=True)
class PlanSpec:
    """What a track scenario's plan needs from it."""

    amplitude: str
    """Name of the release parameter (``psi0``, ``theta0``)."""
    symbol: str
    """How labels write it (ψ0, θ0)."""
    physics: Mapping[str, float]
    """The other parameters of every run."""
    figure: float
    """Release of the figure case and of the tables' main case."""
    small: float
    """A small release, where few pieces are crossed."""
    amplitudes: tuple[float, ...]
    """Releases of the period sweep."""
    period: Callable[[Any], float]
    """The smooth curve's period as a function of the params (the sweep's exact curve)."""
    duration: float
    """Simulated time of every run, s: two upward crossings of the bottom at the largest
    release (the period) and one whole period after the first turn (the energy loss)."""
    title: str
    """Title of the period sweep."""
    caption: str
    """Caption of the period sweep."""
    companion: tuple[str, str] | None
    """The other scenario drawn on the period sweep's axes."""
    notes: tuple[str, ...]
    """The scenario's own paragraphs."""


PIECES = (41, 61, 101, 151)
"""Piece counts of the energy-loss sweep (odd: a level piece at the bottom)."""

NOTES = (
    "The track is built from flat pieces (boxes in MuJoCo and Bullet, one static body "
    "per piece in Bullet, segments in pymunk) laid so that the ball's centre runs on the "
    "polygon inscribed in the curve: each piece is its chord moved out of the valley by "
    "the ball's radius. The period's reference is the smooth curve's; the note beside "
    "each period gives the rigid faceted track's exact period, which shows how much of "
    "the error is the faceting and how much the engine's contact.",
    "Every junction turns the track by about δ = π/N (exactly for the circle; the "
    "cycloid's vertices, equally spaced in ψ, turn it by 0.889 π/N at the end corners "
    "and 0.9999 π/N in the middle at N = 101). A rigid ball that keeps sliding "
    "(restitution 0, each engine's default) loses the velocity component normal to the "
    "new piece there, the fraction sin²δ of its kinetic energy; the energy_loss "
    "reference is this rigid faceted model solved exactly (uniform acceleration on each "
    "chord, v → v cos δ at each corner). It falls as 1/N. With restitution 1 the ball "
    "would hop at every corner instead: no longer a ball on a curve.",
    "MuJoCo's soft contact lets the ball sink into the pieces (0.37 mm at its default "
    "timeconst 0.02 s, 4.4 µm at 0.002 s: measured, the 1 kg ball of radius 0.02 m at rest "
    "on a box, solref (timeconst, 1), the same at dt 1 and 2 ms) and rounds each corner; "
    "pymunk's default collision slop lets it sink up to 0.1 m; the textbook integrators "
    "solve the ODE on the smooth curve, not the pieces: their loss is their own drift.",
)


def track_plan(spec: PlanSpec, *, quick: bool = False) -> ReportPlan:
    """The plan of a track scenario. Full: the figure release and a small one at 101
    pieces; the period against the release; the energy loss against the number of
    pieces. Quick: the default profiles, the figure case and the period sweep's ends."""
    physics = dict(spec.physics)

    def case(release: float, pieces: int) -> Case:
        return Case(
            f"{spec.symbol} = {release:g} rad, {pieces} pieces",
            physics | {spec.amplitude: release, "pieces": pieces},
        )

    # Quick: 41 pieces, the cost of MuJoCo's and Bullet's collision search falls with them.
    pieces_main = 41 if quick else 101
    main = case(spec.figure, pieces_main)
    if quick:  # the default profiles; the sweep's second release is the figure case's
        option_sets = tuple(s for s in OPTION_SETS if not s[1])
        cases: tuple[Case, ...] = (main,)
        amplitudes = (spec.small, spec.figure)
        pieces: tuple[int, ...] = ()
    else:
        option_sets = OPTION_SETS
        cases = (main, case(spec.small, 101))
        amplitudes, pieces = spec.amplitudes, PIECES
    period_sweep = Sweep(
        "period",
        spec.amplitude,
        amplitudes,
        title=spec.title,
        caption=spec.caption,
        base=physics | {"pieces": pieces_main},
        exact=spec.period,
        companion=spec.companion,
    )
    loss_sweep = Sweep(
        "energy_loss",
        "pieces",
        pieces,
        title="Energy lost per period against the number of pieces",
        caption=(
            "Each junction costs the sliding ball about the fraction sin²(π/N) of its kinetic "
            "energy, so the loss per period falls as 1/N; the points without error bars "
            "are the rigid faceted track's exact loss. Soft contacts (MuJoCo's default) "
            "lose more at the corners than the rigid model, stiffer ones approach it."
        ),
        base=physics | {spec.amplitude: spec.figure},
        option_sets=tuple(s for s in option_sets if s[0] != "textbook"),
    )
    return ReportPlan(
        option_sets=option_sets,
        # MuJoCo's stiff option and Bullet's contact both need 1 ms (measured: at 2 ms
        # Bullet's loss per period grows; timeconst 0.002 s is 2 dt, MuJoCo's floor).
        dt=1e-3,
        duration=spec.duration,
        cases=cases,
        figure_case=main,
        sweeps=(period_sweep, loss_sweep) if pieces else (period_sweep,),
        notes=NOTES + spec.notes,
    )
