"""A ball sliding without friction in a valley of flat pieces: shared geometry, models and
observables of the ``cycloid`` and ``circle_track`` scenarios (docs/physics.md §4–§6).

Geometry (:func:`~mechval.analytic.faceted_track.lay_track`, in analytic/ with the exact
motion on the pieces). The ball's centre is to run on a smooth curve r(p) in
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

A soft contact does not only take the rigid share. MuJoCo's ball sinks into the pieces by
its contact's rest penetration p (:func:`mujoco_rest_penetration`), so near each corner
it touches both faces at once, over p/δ either side, and each junction costs it the work
of sinking into the next piece under its load n, p n²/g per unit mass
(:func:`~mechval.analytic.faceted_track.junction_cost`): ``faceted_motion`` with ``sink=p``
gives MuJoCo's loss per period within a third (the scenarios' claims
``mujoco-junction-cost*``). That cost is the same at every junction, so MuJoCo's loss grows
with the number of pieces where the rigid track's falls as 1/N; no build of the pieces
removes it (the nuisances), a stiffer contact does.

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

import functools
import math
from abc import abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np

from ..analytic.faceted_track import FacetedMotion, Track, faceted_motion, lay_track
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
from ..engines.textbook import SecondOrderODE
from . import base, measure
from .bands import MS, SYMPLECTIC, Band, BandRun
from .claims import (
    Between,
    Claim,
    Nuisance,
    Ratio,
    Setup,
    Slope,
    Unchanged,
    Vary,
)
from .plan import Case, ReportPlan, Sweep

MASS = 1.0
"""kg: the ball's mass. Nothing here depends on it except the contact force channel."""

PIECE_THICKNESS = 0.02
"""m: default depth of a box piece below its surface (MuJoCo, Bullet; the scenarios'
``piece_thickness``): a modelling choice, deep enough that no ball here reaches through it
in a step. Declared a nuisance: the claims scale it by 10 and 1/10."""

PIECE_OVERLAP = 0.1
"""m: default length by which each box extends past its corners under its neighbours'
surfaces (outside the valley, which is convex; the scenarios' ``piece_overlap``), so that
a ball at a junction meets two faces and no gap or box edge. A soft contact reaches past
the corner by its penetration over the turn angle (p/δ: 18 mm for MuJoCo's default at 151
pieces, more under load), so the boxes must reach further: at 10 mm (this module's first
build) MuJoCo's ball met the boxes' ends and lost 20 % more at 101 pieces; from 5 cm on
nothing changes (claim short-overlap-meets-the-edges; a nuisance from 5 cm to 1 m)."""

OVERLAP_LOW = 0.05
"""m: the shortest overlap the nuisance piece_overlap may take: the soft contacts' reach
past a corner (p/δ, a few centimetres under load at 151 pieces) stays on the faces."""

HALF_WIDTH = 0.1
"""m: half-width of a box piece across the plane of motion (MuJoCo, Bullet); the ball
moves in the plane y = 0 and never comes near the boxes' sides."""

MUJOCO_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
"""MuJoCo's default solimp (d0, d_width, width, midpoint, power): every geom here keeps it."""


# --- the parameters every track scenario declares ----------------------------------------


def ball_radius_param() -> Any:
    """A track scenario's ``ball_radius``."""
    return base.param(0.02, "m", "radius of the ball (> 0)", positive=True)


def pieces_param(over: str) -> Any:
    """A track scenario's ``pieces``, laid ``over`` its range ("over the arch")."""
    return base.param(101, "1", f"number of flat pieces {over} (>= 3)", integer=True, at_least=3)


def piece_thickness_param() -> Any:
    """A track scenario's ``piece_thickness`` (:data:`PIECE_THICKNESS`)."""
    return base.param(
        PIECE_THICKNESS,
        "m",
        "depth of a box piece below its surface, MuJoCo and Bullet (> 0; a modelling choice)",
        positive=True,
    )


def piece_overlap_param() -> Any:
    """A track scenario's ``piece_overlap`` (:data:`PIECE_OVERLAP`)."""
    return base.param(
        PIECE_OVERLAP,
        "m",
        "how far each box piece extends past its corners under its neighbours, MuJoCo and "
        "Bullet (>= 0; a modelling choice)",
        nonnegative=True,
    )


# --- engine models ------------------------------------------------------------------------


def _quaternion_about_y(angle: float) -> tuple[float, float, float, float]:
    """(w, x, y, z) of a rotation by ``angle`` about +y."""
    return (math.cos(angle / 2), 0.0, math.sin(angle / 2), 0.0)


def _boxes(track: Track, thickness: float, overlap: float):
    """Each piece as a box: (centre (x, z), half-length, slope angle α of its surface).

    The box's top face is the piece's surface, extended by ``overlap`` past both corners;
    the box lies outside the valley, ``thickness`` deep."""
    for start, end, normal in zip(track.starts, track.ends, track.outward_normals, strict=True):
        half_length = 0.5 * float(np.linalg.norm(end - start)) + overlap
        centre = 0.5 * (start + end) + 0.5 * thickness * normal
        alpha = math.atan2(end[1] - start[1], end[0] - start[0])
        yield (float(centre[0]), float(centre[1])), half_length, alpha


def mujoco_track_geoms(
    track: Track,
    solref: tuple[float, float],
    *,
    thickness: float = PIECE_THICKNESS,
    overlap: float = PIECE_OVERLAP,
) -> str:
    """MJCF ``<geom>`` lines of the track's box pieces, frictionless (condim 1), with
    contact ``solref``. MuJoCo meshes collide as convex hulls, so a concave track is
    built from boxes."""
    lines = []
    for (x, z), half_length, alpha in _boxes(track, thickness, overlap):
        # A rotation by −α about +y turns the box's +x axis to (cos α, 0, sin α).
        w, qx, qy, qz = _quaternion_about_y(-alpha)
        lines.append(
            f'<geom type="box" size="{half_length!r} {HALF_WIDTH!r} {0.5 * thickness!r}" '
            f'pos="{x!r} 0 {z!r}" quat="{w!r} {qx!r} {qy!r} {qz!r}" condim="1" '
            f'solref="{solref[0]!r} {solref[1]!r}"/>'
        )
    return "\n    ".join(lines)


def bullet_track_bodies(
    p,
    client: int,
    track: Track,
    *,
    friction: float,
    restitution: float,
    thickness: float = PIECE_THICKNESS,
    overlap: float = PIECE_OVERLAP,
):
    """One static box body per piece (``createCollisionShapeArray`` keeps only 16
    children), each with the given lateral friction and restitution. Returns their ids."""
    bodies = []
    for (x, z), half_length, alpha in _boxes(track, thickness, overlap):
        shape = p.createCollisionShape(
            p.GEOM_BOX,
            halfExtents=[half_length, HALF_WIDTH, 0.5 * thickness],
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
    thickness: float = PIECE_THICKNESS
    """Depth of a box piece, m (MuJoCo, Bullet)."""
    overlap: float = PIECE_OVERLAP
    """How far each box extends past its corners, m (MuJoCo, Bullet)."""

    @property
    def z(self) -> float:
        """Height of the centre: the chord's above ``x``."""
        return self.track.centre_height(self.x)


def _track_info(track: Track, rest_penetration: float = 0.0) -> dict[str, float]:
    return {"pieces": float(track.pieces), "rest_penetration": rest_penetration}


def mujoco_solref(options: Mapping[str, Any]) -> tuple[float, float]:
    """The track's contact solref from the MuJoCo options (restitution 0)."""
    return contact.mujoco_restitution_solref(
        0.0, timeconst=options["contact_timeconst"], stiffness=options["contact_stiffness"]
    )


def mujoco_impedance(depth: float, solimp: tuple[float, ...] = MUJOCO_SOLIMP) -> float:
    """MuJoCo's impedance d(r) at penetration ``depth`` (m): its sigmoid from d0 at 0 to
    d_width at ``width`` (XML reference, solimp)."""
    d0, d_width, width, midpoint, power = solimp
    x = min(abs(depth) / width, 1.0)
    if x <= midpoint:
        y = x**power / midpoint ** (power - 1)
    else:
        y = 1.0 - (1.0 - x) ** power / (1.0 - midpoint) ** (power - 1)
    return d0 + y * (d_width - d0)


def mujoco_rest_penetration(solref: tuple[float, float], g: float) -> float:
    """Depth r (m) at which a MuJoCo contact of ``solref`` and the default solimp holds a
    body at rest under g, from MuJoCo's documented constraint model (Modeling, solver
    parameters): d k r = (1 − d) g with k = d / (d_width² timeconst² dampratio²) in the
    positive form, k = stiffness d / d_width² in the negative one, d = d(r) (solved by
    fixed-point iteration; d varies by less than 0.05 over its width)."""
    d_width = MUJOCO_SOLIMP[1]
    if solref[0] > 0:
        timeconst, dampratio = solref
        compliance = (d_width * timeconst * dampratio) ** 2
    else:
        compliance = d_width**2 / -solref[0]
    depth = 0.0
    for _ in range(100):  # a contraction: d changes by < 0.05 where depth moves
        d = mujoco_impedance(depth)
        depth = (1.0 - d) * g * compliance / (d * d)
    return depth


def build_mujoco_ball(release: Release, options: Mapping[str, Any]) -> MujocoModel:
    """A sphere on slide joints x and z among the box pieces; contact force from a touch
    sensor on a site enclosing the ball (the sum of its contacts' normal forces), the
    number of its contacts from a contact sensor (``found``: the contacts MuJoCo solved)."""
    track, r = release.track, release.track.ball_radius
    solref = mujoco_solref(options)
    geoms = mujoco_track_geoms(track, solref, thickness=release.thickness, overlap=release.overlap)
    xml = f"""<mujoco model="ball_on_track">
  <option gravity="0 0 {-release.g!r}"/>
  <worldbody>
    {geoms}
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
    <contact name="contacts" body1="ball" data="found"/>
  </sensor>
</mujoco>"""

    def initialise(model, data):
        data.qpos[:] = (release.x, release.z)
        data.qvel[:] = 0.0

    def read_rollout(model, states, sensordata, values):
        view = NamedRollout(model, states, sensordata)
        values[:, X], values[:, Z] = view.qpos["x"], view.qpos["z"]
        values[:, X_DOT], values[:, Z_DOT] = view.qvel["x"], view.qvel["z"]
        values[:, CONTACT_FORCE] = view.sensor["contact_force"]
        values[:, CONTACTS] = view.sensor["contacts"]

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
        model_info=_track_info(track, mujoco_rest_penetration(solref, release.g)),
    )


BULLET_CARRIAGE_MASS = 1e-9
"""kg: the massless x carriage of Bullet's prismatic x–z ball (a multibody link needs a
mass); its share of the ball's inertia along x is this over MASS."""


def _bullet_ball(p, client: int, release: Release, coordinates: str) -> tuple[int, int]:
    """The ball in ``coordinates``: ``reduced``, a prismatic x (massless carriage) then z
    link carrying the sphere; otherwise a free body (floating-base multibody, or a
    maximal-coordinate rigid body). Returns its body id and the link that holds the sphere."""
    r = release.track.ball_radius
    sphere = p.createCollisionShape(p.GEOM_SPHERE, radius=r, physicsClientId=client)
    if coordinates == "reduced":
        carriage = Link("prismatic", (1, 0, 0), mass=BULLET_CARRIAGE_MASS)
        ball = link_chain(
            p, client, (carriage, Link("prismatic", (0, 0, 1), mass=MASS, shape=sphere))
        )
        p.resetJointState(ball, 0, release.x, 0.0, physicsClientId=client)
        p.resetJointState(ball, 1, release.z, 0.0, physicsClientId=client)
        return ball, 1
    ball = free_body(
        p,
        client,
        mass=MASS,
        position=(release.x, 0.0, release.z),
        maximal=coordinates == "maximal",
        shape=sphere,
        inertia=(0.4 * MASS * r * r,) * 3,
    )
    return ball, -1


def _bullet_processing_threshold(p, client: int, ball: int, link: int, threshold) -> None:
    """Every body's contact processing threshold (the ball's on its sphere's link); None
    leaves Bullet's default."""
    if threshold is None:
        return
    for body in range(p.getNumBodies(physicsClientId=client)):
        body_id = p.getBodyUniqueId(body, physicsClientId=client)
        p.changeDynamics(
            body_id,
            link if body_id == ball else -1,
            contactProcessingThreshold=threshold,
            physicsClientId=client,
        )


def build_bullet_ball(p, client: int, release: Release, options: Mapping[str, Any]):
    """The ball among one static box body per piece, lateral friction 0 and restitution
    0 by Bullet's product rule; contact force: the sum of getContactPoints' normalForce
    after the step."""
    p.setGravity(0, 0, -release.g, physicsClientId=client)
    ball_friction, track_friction = contact.product_pair(0.0)
    ball_restitution, track_restitution = contact.product_pair(0.0)
    bullet_track_bodies(
        p,
        client,
        release.track,
        friction=track_friction,
        restitution=track_restitution,
        thickness=release.thickness,
        overlap=release.overlap,
    )
    ball, link = _bullet_ball(p, client, release, options["coordinates"])
    p.changeDynamics(
        ball,
        link,
        lateralFriction=ball_friction,
        restitution=ball_restitution,
        physicsClientId=client,
    )
    _bullet_processing_threshold(p, client, ball, link, options["contact_processing_threshold"])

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
        values[:, CONTACTS] = [len(points) for points in force_samples]

    return BulletModel(sample, sample_forces, derive, model_info=_track_info(release.track))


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
        values[:, CONTACTS] = [len(impulses) for impulses in force_samples]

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
        values[:, CONTACTS] = math.nan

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
    soft: FacetedMotion | None = None
    """The faceted model with the engine's soft-contact junction cost (MuJoCo: its rest
    penetration, model_info ``rest_penetration``); None for a rigid contact."""
    sink: float = 0.0
    """That rest penetration, m (0: rigid)."""


def model_period(motion: FacetedMotion, duration: float) -> float | None:
    """The faceted model's period as the ``period`` observable reads a run of
    ``duration``: the mean time between its upward crossings of x = 0 up to then."""
    return measure.mean_period(motion.crossings[motion.crossings <= duration])


def model_loss(motion: FacetedMotion, duration: float, swing_energy: float) -> float | None:
    """The faceted model's loss per period as ``energy_loss`` reads a run of ``duration``:
    from its first turn to its last turn on the same side up to then; None with fewer
    than three turns."""
    energies = motion.turn_energies[motion.turn_times <= duration]
    if len(energies) < 3:
        return None
    return _loss_per_period(energies, swing_energy)[0]


def _turn_indices(velocity: np.ndarray) -> np.ndarray:
    """Samples after which ẋ changes sign: the ball turns back there (t = 0 excluded)."""
    sign = np.sign(velocity)
    return np.flatnonzero(sign[1:-1] * sign[2:] < 0) + 1


def _period(run: base.Measurement) -> base.Comparison:
    times, x, vx = run.trajectory.times, run.trajectory["x"], run.trajectory["x_dot"]
    period = measure.mean_period(measure.crossing_times(times, x, vx))
    if period is None:
        return base.Comparison.unavailable("fewer than two crossings of the bottom in the run")
    reference, notes = run.reference, []
    if reference.faceted is not None:
        rigid = model_period(reference.faceted, times[-1])
        if rigid is not None:
            notes.append(
                f"rigid faceted track: T = {rigid:.6g} s (its faceting and junction losses alone)"
            )
    if reference.soft is not None:
        soft = model_period(reference.soft, times[-1])
        notes.append(
            f"with the soft contact's junction cost (rest penetration {reference.sink:.3g} m): "
            + (f"T = {soft:.6g} s" if soft is not None else "fewer than two crossings")
        )
    return measure.relative(period, reference.period, note="; ".join(notes))


def _loss_per_period(turn_energies: np.ndarray, swing_energy: float) -> tuple[float, int]:
    """Mean energy lost per period between the first turn and the last turn on the same
    side, over the swing energy at release; and the number of periods it spans."""
    periods = (len(turn_energies) - 1) // 2
    lost = turn_energies[0] - turn_energies[2 * periods]
    return lost / (periods * swing_energy), periods


def _energy_loss(run: base.Measurement) -> base.Comparison:
    trajectory, reference = run.trajectory, run.reference
    energy = run.scenario.energy(run.params, trajectory) / MASS
    turns = _turn_indices(trajectory["x_dot"])
    if len(turns) < 3:
        return base.Comparison.unavailable("fewer than three turns in the run: no whole period")
    measured, periods = _loss_per_period(energy[turns], reference.swing_energy)
    if reference.faceted is None:
        return measure.relative(
            measured,
            0.0,
            note="smooth curve: no junctions, the exact loss is 0 (the integrator's own drift)",
        )
    exact_turns = reference.faceted.turn_energies[: 2 * periods + 1]
    if len(exact_turns) < 2 * periods + 1:
        return base.Comparison.unavailable("the run turned more often than the rigid faceted model")
    expected, _ = _loss_per_period(exact_turns, reference.swing_energy)
    note = (
        f"over {periods} period(s) from the first turn; reference: rigid faceted track, "
        "restitution 0 at the junctions"
    )
    if reference.soft is not None:
        soft = model_loss(reference.soft, float(trajectory.times[-1]), reference.swing_energy)
        if soft is not None:
            note += f"; with the soft contact's junction cost: {soft:.4g}"
    return measure.relative(measured, expected, note=note)


CHANNELS = (
    base.ChannelSpec("x", "m", "horizontal position of the ball's centre (0 at the lowest point)"),
    base.ChannelSpec(
        "z", "m", "height of the ball's centre (0 at the smooth curve's lowest point)"
    ),
    base.ChannelSpec("x_dot", "m/s", "horizontal velocity of the centre"),
    base.ChannelSpec("z_dot", "m/s", "vertical velocity of the centre"),
    base.ChannelSpec(
        "contact_force",
        "N",
        "total normal force of the track on the ball, from the engine's own contacts "
        "(MuJoCo: a touch sensor on a site enclosing the ball, of the state before the "
        "step; Bullet: getContactPoints' normalForce summed after the step; pymunk: the "
        "magnitude of the ball's arbiters' total_impulse vectors summed after the step, "
        "over dt: the resultant of normal and friction parts, not a sum of normal forces)",
        absent="the textbook ODE is on the smooth curve in its own coordinate: no contact",
    ),
    base.ChannelSpec(
        "contacts",
        "1",
        "number of the ball's contacts (MuJoCo: a contact sensor's 'found', the contacts "
        "its solver took in the step from this state; Bullet: the points getContactPoints "
        "returns after the step, speculative ones within the processing threshold "
        "included; pymunk: the ball's arbiters after the step)",
        absent="the textbook ODE is on the smooth curve in its own coordinate: no contact",
    ),
)

X, Z, X_DOT, Z_DOT, CONTACT_FORCE, CONTACTS = base.column_indices(
    CHANNELS, "x", "z", "x_dot", "z_dot", "contact_force", "contacts"
)

OBSERVABLES = (
    base.ObservableSpec(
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
    base.ObservableSpec(
        "energy_loss",
        "1",
        "mechanical energy lost per period over the swing energy at release, from the "
        "energy at the turns (first turn to the last turn on the same side); reference: "
        "the rigid faceted track with restitution 0, 0 on the smooth curve",
        _energy_loss,
        requires=("x", "z", "x_dot", "z_dot"),
    ),
)


def registered(name: str) -> TrackScenario:
    """The registered track scenario ``name``: its faceted models are kept there."""
    from . import get_scenario  # the registry imports this module

    return get_scenario(name)


def predicted_period_error(name: str, run: BandRun, *, step: bool) -> float:
    """The period error a run of scenario ``name`` should have on the pieces: that of the
    faceted model of its contact (:meth:`TrackScenario.motion` with the run's
    ``rest_penetration``, 0 for a rigid contact) over the run; with ``step``, plus dt/T for
    the step at which each junction's impulse lands (claim ``step-resolution``)."""
    scenario = registered(name)
    smooth = scenario.smooth_period(run.p)
    sink = float(run.model_info.get("rest_penetration", 0.0))
    period = model_period(scenario.motion(run.p, sink), run.duration)
    if period is None:  # the model's swing dies before it crosses twice: no prediction
        return math.nan
    return abs(period / smooth - 1.0) + (run.dt / smooth if step else 0.0)


def predicted_loss_error(name: str, run: BandRun) -> float:
    """The relative excess of a soft contact's loss per period over the rigid faceted
    track's: the faceted model with its junction cost against the rigid one, over the
    run (NaN where either has fewer than three turns)."""
    scenario = registered(name)
    sink = float(run.model_info.get("rest_penetration", 0.0))
    release = scenario.release(run.p)
    swing = run.p.g * (release.z - release.track.lowest_height)
    rigid = model_loss(scenario.motion(run.p), run.duration, swing)
    soft = model_loss(scenario.motion(run.p, sink), run.duration, swing)
    if rigid is None or soft is None:
        return math.nan
    return abs(soft / rigid - 1.0)


PERIOD_MODEL = (
    "|e_f|: the period error of the faceted track's exact motion over the run with this "
    "contact (rigid: v → v cos δ at each corner; MuJoCo: also its junction cost p n²/g, "
    "p its rest penetration)"
)
STEP_MODEL = " + dt/T, one step per period (each junction's impulse lands at a step)"

MUJOCO_LIMIT = (
    "MuJoCo's soft contact charges every junction the work of sinking the ball into the next "
    "piece under its load (claim mujoco-junction-cost): its loss grows with the number of "
    "pieces (claims mujoco-loss-grows-with-pieces, mujoco-excess-grows-as-pieces), and the "
    "swing it loses shortens the period"
)


def _textbook_band(scenario: str, omega: Callable[[Any], float]) -> Band:
    """Symplectic Euler's period on the smooth curve: (ω h)²/24."""
    return Band(
        scenario,
        "period",
        "textbook",
        reason="symplectic Euler on the smooth curve (no pieces): its modified "
        "Hamiltonian's period error, exact for the linear oscillator and smaller at "
        "large swings of a pendulum",
        options=SYMPLECTIC,
        dt_max=5 * MS,
        predicted=lambda run: (omega(run.p) * run.dt) ** 2 / 24 + 1e-12,
        model="(ω h)²/24 + 1e-12 (the crossings' extraction), ω the small-swing rate",
        claim="symplectic-period-second-order",
    )


def _mujoco_bands(scenario: str, period: Callable[[BandRun], float], model: str):
    """MuJoCo's period, stiff and soft, from the faceted model with its junction cost
    (``period``, described by ``model``), and its energy loss: its known limit."""
    return (
        Band(
            scenario,
            "period",
            "mujoco",
            reason="a contact stiff enough (timeconst 2 dt) that it hardly sinks: the "
            "faceted model with its small junction cost, close to the rigid track's",
            options={"contact_timeconst": 0.002},
            dt_max=MS,
            predicted=period,
            model=model,
            claim="mujoco-stiff-is-rigid",
        ),
        Band(
            scenario,
            "period",
            "mujoco",
            reason="MuJoCo's soft contact: the faceted model with its junction cost, whose "
            "loss shrinks the swing",
            predicted=period,
            model=model,
            known_limit=MUJOCO_LIMIT,
            claim="mujoco-junction-cost",
        ),
        Band(
            scenario,
            "energy_loss",
            "mujoco",
            reason="MuJoCo's soft contact loses more than the rigid track by its junction "
            "cost, p n²/g a junction",
            predicted=lambda run: predicted_loss_error(scenario, run),
            model="|L_p / L_0 − 1|: L_p the loss per period of the faceted model with "
            "MuJoCo's junction cost (p its rest penetration), L_0 the rigid track's",
            known_limit=MUJOCO_LIMIT,
            claim="mujoco-junction-cost",
        ),
    )


RIGID_REASONS = {
    "bullet": "Bullet's impulses take at each junction what the rigid track loses "
    "(claim bullet-loss-near-rigid)",
    "pymunk": "pymunk's impulses take at each junction what the rigid track loses "
    "(claim pymunk-loss-near-rigid)",
}
"""Why Bullet's and pymunk's periods follow the rigid faceted model."""


def track_bands(
    scenario: str,
    omega: Callable[[Any], float],
    *,
    rigid: Mapping[str, Mapping[str, Any]],
    step: bool,
) -> tuple[Band, ...]:
    """A track scenario's bands: the textbook period ((ω h)²/24, ``omega(p)`` the small-swing
    rate), each engine's period from the faceted model of its contact (:data:`PERIOD_MODEL`;
    ``rigid``: the option sets of Bullet and pymunk it predicts, {} for every one; ``step``:
    plus dt/T, claim step-resolution), MuJoCo's period and energy loss as its known limit."""

    def period(run: BandRun) -> float:
        return predicted_period_error(scenario, run, step=step)

    period_model = PERIOD_MODEL + (STEP_MODEL if step else "")
    return (
        _textbook_band(scenario, omega),
        *_mujoco_bands(scenario, period, period_model),
        *(
            Band(
                scenario,
                "period",
                engine,
                reason=RIGID_REASONS[engine]
                + ("; the junction's impulse lands at a step" if step else ""),
                options=dict(options),
                dt_max=MS,
                predicted=period,
                model=period_model,
                claim="step-resolution" if step else f"{engine}-loss-near-rigid",
            )
            for engine, options in rigid.items()
        ),
    )


# --- claims: every cause and scaling the pages state, with the runs that check it -------


def _records_params(name: str, record) -> tuple[TrackScenario, base.ScenarioParams, float]:
    scenario = registered(name)
    return (
        scenario,
        scenario.make_params(record.spec.params),
        float(record.model_info.get("rest_penetration", 0.0)),
    )


def _double_contact(name: str, values: tuple[int, ...]):
    """Judge: the share of steps in two or more contacts grows with the pieces, is within a
    factor 2 of the zone's share of a piece, min(1, 2 (p/δ) / ℓ) (p/δ each side of a corner,
    p the rest penetration, δ and ℓ the mean turn and chord), and at least 90 % of the
    energy lost is lost in those steps (each step's energy change counted in the contact
    count of the state it starts from, as the sensor reads it)."""

    def judge(records) -> tuple[bool, str]:
        shares, losses, zones = [], [], []
        for record in records:
            scenario, params, sink = _records_params(name, record)
            track = scenario.track(params)
            chord = float(np.mean(np.linalg.norm(np.diff(track.vertices, axis=0), axis=1)))
            zones.append(min(1.0, 2.0 * sink / float(np.mean(track.corner_angles)) / chord))
            trajectory = record.trajectory
            speed2 = trajectory["x_dot"] ** 2 + trajectory["z_dot"] ** 2
            energy = params.g * trajectory["z"] + 0.5 * speed2
            change = np.diff(energy)
            double = trajectory["contacts"][:-1] >= 2
            shares.append(float(np.mean(double)))
            losses.append(float(-change[double].sum() / -change.sum()))
        rising = all(a < b for a, b in zip(shares, shares[1:], strict=False))
        near = all(0.5 <= share / zone <= 2.0 for share, zone in zip(shares, zones, strict=True))
        holds = rising and near and min(losses) >= 0.9
        evidence = "; ".join(
            f"{n} pieces: {share:.1%} of steps in two contacts (zone {zone:.1%} of a piece), "
            f"{loss:.1%} of the loss there"
            for n, share, zone, loss in zip(values, shares, zones, losses, strict=True)
        )
        return holds, evidence

    return judge


def _model_against_runs(name: str, low: float, high: float, label: str):
    """Judge: each run's energy loss per period over the faceted model's with the run's
    junction cost (its ``rest_penetration``) lies in [low, high]."""

    def judge(records) -> tuple[bool, str]:
        ratios, parts = [], []
        for record in records:
            scenario, params, sink = _records_params(name, record)
            release = scenario.release(params)
            swing = params.g * (release.z - release.track.lowest_height)
            duration = record.spec.duration
            model = model_loss(scenario.motion(params, sink), duration, swing)
            measured = record.observables["energy_loss"].measured
            ratio = measured / model if model else math.nan
            ratios.append(ratio)
            parts.append(
                f"{label(record)} (p = {sink:.3g} m): {measured:.4g} against {model:.4g} "
                f"({ratio:.3f})"
            )
        holds = all(low <= ratio <= high for ratio in ratios)
        return holds, "loss per period, run against model: " + "; ".join(parts)

    return judge


def _step_resolution(name: str):
    """Judge: the run's period error less the rigid faceted model's is within dt/T, and
    falls with dt (least-squares log-log slope in [0.5, 1.5])."""

    def judge(records) -> tuple[bool, str]:
        gaps, parts, dts, bounds = [], [], [], []
        for record in records:
            scenario, params, _ = _records_params(name, record)
            smooth = scenario.smooth_period(params)
            rigid = model_period(scenario.motion(params), record.spec.duration)
            gap = abs(record.observables["period"].measured - rigid) / smooth
            dt = record.spec.dt
            gaps.append(gap)
            dts.append(dt)
            bounds.append(dt / smooth)
            parts.append(f"dt = {dt:g} s: {gap:.3g} = {gap * smooth / dt:.2f} dt/T")
        slope = float(np.polyfit(np.log(dts), np.log(gaps), 1)[0])
        within = all(gap <= bound for gap, bound in zip(gaps, bounds, strict=True))
        holds = within and 0.5 <= slope <= 1.5
        evidence = "period error over the rigid model's: " + "; ".join(parts)
        return holds, evidence + f"; slope {slope:.2f}"

    return judge


@dataclass(frozen=True)
class ClaimSpec:
    """What a track scenario's shared claims need from it."""

    scenario: str
    """Scenario name."""
    amplitude: str
    """Name of the release parameter."""
    main: float
    """The plan's figure release."""
    small: float
    """A small release."""
    large: float
    """A large release."""
    duration: float
    """Simulated time of each run, s (the plan's)."""
    step_release: float | None = None
    """The release at which claim ``step-resolution`` checks the dt/T term of the period
    bands; None: the bands have no such term and there is no claim."""


def _step_claims(spec: ClaimSpec) -> tuple[Claim, ...]:
    """Claim ``step-resolution`` where the period bands carry the dt/T term."""
    if spec.step_release is None:
        return ()
    release = {spec.amplitude: spec.step_release}
    return (
        Claim(
            "step-resolution",
            "a rigid contact applies each junction's impulse at a step, not at the corner: "
            "its period differs from the rigid faceted track's by less than dt/T, first "
            "order in dt (pymunk, slop 0)",
            Setup("pymunk", MS, spec.duration, release, {"collision_slop": 0.0}),
            Vary("dt", (2 * MS, MS, MS / 2)),
            judge=_step_resolution(spec.scenario),
        ),
    )


def _mujoco(spec: ClaimSpec) -> Setup:
    """MuJoCo's default profile at the figure release, the claims' dt and duration."""
    return Setup("mujoco", MS, spec.duration, {spec.amplitude: spec.main})


def _mujoco_pieces_claims(spec: ClaimSpec) -> tuple[Claim, ...]:
    """MuJoCo's soft contact over the number of pieces: its double contact at the
    junctions, and a loss that grows with the pieces where the rigid track's falls."""
    mujoco = _mujoco(spec)
    return (
        Claim(
            "mujoco-double-contact",
            "near each junction MuJoCo's ball is in two soft contacts at once (it sinks by "
            "its penetration p into both faces over p/δ of the corner), in more of the steps "
            "the more pieces there are, and at least 90 % of its energy loss happens in "
            "those steps",
            mujoco,
            PIECES_VARIED,
            judge=_double_contact(spec.scenario, PIECES_VARIED.values),
            keep_trajectory=True,
        ),
        Claim(
            "mujoco-loss-grows-with-pieces",
            "MuJoCo's loss per period grows with the number of pieces (by 1.2 to 2 times "
            "from 41 to 151), where the rigid track's falls",
            mujoco,
            PIECES_VARIED,
            "energy_loss",
            Ratio(1.2, 2.0),
            quantity="measured",
        ),
        Claim(
            "mujoco-excess-grows-as-pieces",
            "MuJoCo's loss beyond the rigid track's grows as the number of pieces N: every "
            "junction costs about the same work, and a swing crosses N of them",
            mujoco,
            PIECES_VARIED,
            "energy_loss",
            Slope(1.0, 0.3),
            quantity="signed",
        ),
    )


def _junction_cost_claims(spec: ClaimSpec) -> tuple[Claim, ...]:
    """MuJoCo's junction cost p n²/g: one model, within a third, over pieces, swings and
    timeconsts; its contact model, not its solver; gone with a stiff contact."""
    amplitude, mujoco = spec.amplitude, _mujoco(spec)

    def at_pieces(record) -> str:
        return f"{int(record.spec.params['pieces'])} pieces"

    def at_release(record) -> str:
        return f"{amplitude} = {record.spec.params[amplitude]:g} rad"

    def at_timeconst(record) -> str:
        return f"timeconst {record.spec.options['contact_timeconst']:g} s"

    axes = (
        (
            "mujoco-junction-cost",
            "MuJoCo charges each junction the work of sinking the ball into the next piece "
            "under its load n, p n²/g per unit mass (p its rest penetration, from its solref "
            "and solimp as MuJoCo documents them): the faceted model with that cost gives its "
            "loss per period within a third, at 41 to 151 pieces",
            PIECES_VARIED,
            at_pieces,
        ),
        (
            "mujoco-junction-cost-amplitude",
            "the same junction cost holds from small to large swings (speeds and loads)",
            Vary(f"param:{amplitude}", (spec.small, spec.main, spec.large)),
            at_release,
        ),
        (
            "mujoco-junction-cost-timeconst",
            "the cost follows the contact's rest penetration p, which falls as timeconst²: "
            "the same model holds at timeconst 0.02, 0.01 and 0.005 s",
            Vary("option:contact_timeconst", (0.02, 0.01, 0.005)),
            at_timeconst,
        ),
    )
    model = _model_against_runs
    return (
        *(
            Claim(name, text, mujoco, vary, judge=model(spec.scenario, 0.75, 4 / 3, label))
            for name, text, vary, label in axes
        ),
        Claim(
            "mujoco-junction-cost-not-the-solver",
            "the junction cost is MuJoCo's contact model, not its solver stopping early: "
            "its loss is the same at solver tolerance 0",
            mujoco,
            Vary("option:tolerance", (1e-8, 0.0)),
            "energy_loss",
            Unchanged(0.01),
            quantity="measured",
        ),
        Claim(
            "mujoco-stiff-is-rigid",
            "with timeconst 2 dt MuJoCo's contact hardly sinks (its rest penetration falls "
            "as timeconst²) and its loss is the rigid track's within 10 %",
            Setup(
                "mujoco", MS, spec.duration, {amplitude: spec.main}, {"contact_timeconst": 2 * MS}
            ),
            PIECES_VARIED,
            "energy_loss",
            Between(0.0, 0.1),
        ),
    )


def _overlap_claims(spec: ClaimSpec) -> tuple[Claim, ...]:
    """Boxes too short for the soft contacts' reach past a corner (findings)."""
    main = {spec.amplitude: spec.main}
    overlaps = Vary("param:piece_overlap", (PIECE_OVERLAP, 0.001))
    return tuple(
        Claim(
            name,
            text,
            Setup(engine, MS, spec.duration, case),
            overlaps,
            "energy_loss",
            Ratio(1.1, math.inf),
            quantity="measured",
            finding=True,
        )
        for name, engine, case, text in (
            (
                "short-overlap-meets-the-edges",
                "mujoco",
                main | {"piece_overlap": PIECE_OVERLAP},
                "boxes that reach only 1 mm past their corners let a sunk ball meet their "
                "ends: MuJoCo's and Bullet's losses then depend on the build (from 5 cm on "
                "they do not: the nuisance piece_overlap)",
            ),
            (
                "short-overlap-meets-the-edges-bullet",
                "bullet",
                main,
                "Bullet's loss with boxes reaching 1 mm past their corners (its contacts meet "
                "the boxes' ends)",
            ),
        )
    )


def _rigid_claims(spec: ClaimSpec) -> tuple[Claim, ...]:
    """Bullet's and pymunk's impulses against the rigid faceted track: the loss within 25 %,
    falling as 1/N."""
    main, duration = {spec.amplitude: spec.main}, spec.duration
    bullet_rigid = {"contact_processing_threshold": 0.0}
    pymunk_rigid = {"collision_slop": 0.0}
    return (
        *(
            Claim(
                f"{engine}-loss-near-rigid",
                f"{engine}'s impulses ({label}) take at each junction what the rigid track "
                "loses, v → v cos δ: its loss per period is the rigid track's within 25 %, "
                "at 41 to 151 pieces",
                Setup(engine, MS, duration, main, options),
                PIECES_VARIED,
                "energy_loss",
                Between(0.0, 0.25),
            )
            for engine, options, label in (
                ("bullet", bullet_rigid, "processing threshold 0"),
                ("pymunk", pymunk_rigid, "collision slop 0"),
            )
        ),
        *(
            Claim(
                name,
                "a rigid contact's loss per period falls as 1/N: N junctions a swing, each "
                f"taking sin²(π/N) of the kinetic energy ({label})",
                Setup(engine, MS, duration, main, options),
                PIECES_VARIED,
                "energy_loss",
                Slope(-1.0, 0.3),
                quantity="measured",
            )
            for name, engine, options, label in (
                ("rigid-loss-falls-as-1-over-pieces", "pymunk", pymunk_rigid, "pymunk, slop 0"),
                (
                    "bullet-loss-falls-as-1-over-pieces",
                    "bullet",
                    bullet_rigid,
                    "Bullet, processing threshold 0",
                ),
            )
        ),
    )


def _default_contact_claims(spec: ClaimSpec) -> tuple[Claim, ...]:
    """Bullet's and pymunk's defaults lose more than their rigid profiles; symplectic
    Euler's period on the smooth curve is second order."""
    main, duration = {spec.amplitude: spec.main}, spec.duration
    return (
        Claim(
            "bullet-threshold-loses-more",
            "Bullet's default contact processing threshold takes in the next piece's contact "
            "before the ball reaches it: at threshold 0 its loss's excess over the rigid "
            "track's falls to less than half",
            Setup("bullet", MS, duration, main),
            Vary("option:contact_processing_threshold", (None, 0.0)),
            "energy_loss",
            Ratio(0.0, 0.5),
        ),
        Claim(
            "pymunk-slop-loses-more",
            "pymunk's default collision slop (0.1 m) leaves the ball's overlap with the pieces "
            "uncorrected: with slop 0 its loss's excess over the rigid track's falls to less "
            "than half",
            Setup("pymunk", MS, duration, main),
            Vary("option:collision_slop", (0.1, 0.0)),
            "energy_loss",
            Ratio(0.0, 0.5),
        ),
        Claim(
            "symplectic-period-second-order",
            "symplectic Euler's period error on the smooth curve is second order in dt",
            Setup("textbook", MS, duration, main),
            Vary("dt", (4 * MS, 2 * MS, MS)),
            "period",
            Slope(2.0, 0.3),
        ),
    )


PIECES_VARIED = Vary("param:pieces", (41, 101, 151))
"""The piece counts the claims over the number of pieces run."""


def track_claims(spec: ClaimSpec) -> tuple[Claim, ...]:
    """The claims both track scenarios make: the step's share of the period (with
    ``step_release``), MuJoCo's double contact and junction cost, the short boxes' edges,
    the rigid engines' loss against the rigid faceted track, symplectic Euler's order."""
    return (
        *_step_claims(spec),
        *_mujoco_pieces_claims(spec),
        *_junction_cost_claims(spec),
        *_overlap_claims(spec),
        *_rigid_claims(spec),
        *_default_contact_claims(spec),
    )


def track_nuisances(spec: ClaimSpec) -> tuple[Nuisance, ...]:
    """The track build's modelling choices, scaled by 10 and 1/10 by the harness."""

    nuisance = functools.partial(
        Nuisance,
        observables=("period", "energy_loss"),
        high=0.2,
        dt=MS,
        duration=spec.duration,
        case={spec.amplitude: spec.main},
    )
    return (
        nuisance(
            "piece_thickness",
            "the boxes' depth below the surface: no ball reaches through it",
            engines=("mujoco", "bullet"),
            low=0.002,
        ),
        nuisance(
            "piece_overlap",
            "how far each box reaches past its corners under its neighbours, once it covers "
            "the soft contacts' reach (from 5 cm; below, see short-overlap-meets-the-edges)",
            engines=("mujoco", "bullet"),
            low=OVERLAP_LOW,
            high=1.0,
        ),
        nuisance(
            "ball_radius",
            "the ball's radius: the pieces are laid one radius out, so its centre runs on "
            "the same polygon whatever the radius",
            engines=("mujoco", "bullet"),
            low=0.002,
        ),
        nuisance(
            "ball_radius",
            "the ball's radius (as above), pymunk with collision slop 0",
            engines=("pymunk",),
            low=0.002,
            options={"pymunk": {"collision_slop": 0.0}},
            finding="pymunk's junction loss and period depend on the ball's radius: its "
            "circle-segment contacts at a junction are not the rigid ball's",
        ),
    )


class TrackScenario(base.Scenario):
    """A frictionless ball released at rest in a valley of flat pieces laid on a curve.

    Subclasses give the curve (:meth:`curve_point`, :meth:`parameter_range`), the smooth
    curve's ODE and their :attr:`plan` (the release parameter, the smooth curve's period,
    the report's runs); this base lays the track and provides the channels, observables,
    energy and engine models.
    """

    channels = CHANNELS
    observables = OBSERVABLES
    builders: base.Builders
    plan: ClassVar[PlanSpec]
    """The scenario's plan: its release parameter (``amplitude``), its smooth period
    (``period``) and what the report runs (:func:`track_plan`)."""

    def __init__(self) -> None:
        self._motions: dict[tuple[base.ScenarioParams, float], FacetedMotion] = {}
        self.builders = base.Builders(
            mujoco=lambda params, options: build_mujoco_ball(self.release(params), options),
            bullet=lambda p, client, params, options: build_bullet_ball(
                p, client, self.release(params), options
            ),
            pymunk=lambda pymunk, space, params, options: build_pymunk_ball(
                pymunk, space, self.release(params), options
            ),
            textbook=lambda params, options: self.smooth_ode(params),
        )

    @abstractmethod
    def curve_point(self, params: base.ScenarioParams, p: float) -> tuple[float, float]:
        """The centre's smooth curve (x, z) at parameter p, lowest point (0, 0)."""

    @abstractmethod
    def parameter_range(self, params: base.ScenarioParams) -> tuple[float, float]:
        """The range of p the pieces cover."""

    def release_parameter(self, params: base.ScenarioParams) -> float:
        """The curve parameter of the release point: the plan's ``amplitude``."""
        return getattr(params, self.plan.amplitude)

    def smooth_period(self, params: base.ScenarioParams) -> float:
        """Exact period on the smooth curve, s: the plan's ``period``."""
        return self.plan.period(params)

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """The figure release and a small one at 101 pieces, the period against the
        release, the energy lost against the number of pieces (:func:`track_plan`)."""
        return track_plan(self.plan, quick=quick)

    @abstractmethod
    def smooth_ode(self, params: base.ScenarioParams) -> SecondOrderODE:
        """The textbook model on the smooth curve (:func:`smooth_ode`)."""

    def track(self, params: base.ScenarioParams) -> Track:
        """The pieces of ``params``."""
        low, high = self.parameter_range(params)
        return lay_track(
            lambda p: self.curve_point(params, p), low, high, params.pieces, params.ball_radius
        )

    def release(self, params: base.ScenarioParams) -> Release:
        """The ball's start on the pieces: at rest, its centre on the chord above the
        smooth curve's release point."""
        x0, _ = self.curve_point(params, self.release_parameter(params))
        return Release(
            self.track(params), x0, params.g, params.piece_thickness, params.piece_overlap
        )

    def reference(self, params: base.ScenarioParams, model_info: Mapping[str, float]):
        period = self.smooth_period(params)
        _, z0 = self.curve_point(params, self.release_parameter(params))
        if not model_info.get("pieces"):
            return TrackReference(period, None, 0.0, params.g * z0)
        release = self.release(params)
        lowest = release.track.lowest_height
        sink = float(model_info.get("rest_penetration", 0.0))
        return TrackReference(
            period,
            self.motion(params),
            lowest,
            params.g * (release.z - lowest),
            self.motion(params, sink) if sink > 0 else None,
            sink,
        )

    def motion(self, params: base.ScenarioParams, sink: float = 0.0) -> FacetedMotion:
        """The faceted model of ``params`` (:func:`faceted_motion`) over 40 smooth periods
        (long enough for every turn a run of the plan can show), with the junction cost of
        a contact of rest penetration ``sink`` (0: rigid); kept per (params, sink)."""
        key = (params, sink)
        if key not in self._motions:
            release = self.release(params)
            self._motions[key] = faceted_motion(
                release.track, release.x, params.g, 40.0 * self.smooth_period(params), sink=sink
            )
        return self._motions[key]

    def initial_channels(self, params: base.ScenarioParams) -> Mapping[str, float]:
        # z is left out: the engines start on the chord, the textbook ODE on the curve
        # below it (they differ by the chord's sagitta, part of the faceting).
        x0, _ = self.curve_point(params, self.release_parameter(params))
        return {"x": x0, "x_dot": 0.0, "z_dot": 0.0}

    def energy(self, params: base.ScenarioParams, trajectory: base.Trajectory) -> np.ndarray:
        speed2 = trajectory["x_dot"] ** 2 + trajectory["z_dot"] ** 2
        return MASS * (params.g * trajectory["z"] + 0.5 * speed2)

    def energy_scale(self, params: base.ScenarioParams) -> float:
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
    f"the ball's radius, and each box reaches {PIECE_OVERLAP:g} m past its corners under its "
    "neighbours. "
    "The period's reference is the smooth curve's; the note beside each period gives the "
    "faceted track's exact period (rigid, and for MuJoCo with its junction cost), which "
    "shows how much of the error is the faceting and how much the engine's contact. The "
    "pieces' depth and overlap and the ball's radius are modelling choices: the claims "
    "scale each by 10 and 1/10 (the nuisances).",
    "Every junction turns the track by about δ = π/N (exactly for the circle; the "
    "cycloid's vertices, equally spaced in ψ, turn it by a little less near its ends). A "
    "rigid ball that keeps sliding (restitution 0, each engine's default) loses the "
    "velocity component normal to the new piece there, the fraction sin²δ of its kinetic "
    "energy; the energy_loss reference is this rigid faceted model solved exactly "
    "(uniform acceleration on each chord, v → v cos δ at each corner). A rigid contact's "
    "loss per period falls as 1/N (claims rigid-loss-falls-as-1-over-pieces, "
    "bullet-loss-falls-as-1-over-pieces); Bullet with "
    "contact processing threshold 0 and pymunk with collision slop 0 follow the rigid "
    "model within 25 % (claims bullet-loss-near-rigid, pymunk-loss-near-rigid), and "
    "their defaults lose more (claims bullet-threshold-loses-more, pymunk-slop-loses-more). "
    "With restitution 1 the ball would hop at every corner instead: no longer a ball on a "
    "curve.",
    "MuJoCo's soft contact lets the ball sink into the pieces by its rest penetration p "
    "(from its solref and solimp as MuJoCo documents them: "
    f"{mujoco_rest_penetration((0.02, 1.0), 9.81) * 1e3:.2f} mm at the default timeconst "
    "0.02 s). Near each junction the sunk ball is in two contacts at once, over p/δ either "
    "side of the corner, and nearly all its loss happens there (claim "
    "mujoco-double-contact). Each junction costs it, beyond the rigid share, the work of "
    "sinking the ball into the next piece under its load n, p n²/g per unit mass: the "
    "faceted model with that cost gives its loss per period within a third at 41 to 151 "
    "pieces, small and large swings and timeconst 0.005 to 0.02 s (claims "
    "mujoco-junction-cost, mujoco-junction-cost-amplitude, mujoco-junction-cost-timeconst), "
    "at solver tolerance 0 as at its default (claim mujoco-junction-cost-not-the-solver). "
    "So MuJoCo's loss grows with the number of pieces where the rigid track's falls "
    "(claims mujoco-loss-grows-with-pieces, mujoco-excess-grows-as-pieces). No build of the "
    "pieces removes it: their depth, the ball's radius and any overlap beyond "
    f"{OVERLAP_LOW * 100:g} cm leave it "
    "as it is (the nuisances), shorter boxes add the boxes' ends to it (claim "
    "short-overlap-meets-the-edges); only a stiffer contact does (timeconst 2 dt: claim "
    "mujoco-stiff-is-rigid). MuJoCo's period and energy-loss bands are this known limit.",
    "pymunk's junction loss depends on the ball's radius (the nuisance ball_radius, a "
    "finding). The textbook integrators solve the ODE on the smooth curve, not the pieces: "
    "their loss is their own drift.",
)


def _loss_sweep(spec: PlanSpec, pieces: tuple[int, ...], option_sets) -> Sweep:
    """The energy loss against the number of ``pieces`` at the figure release, for the
    engines' ``option_sets`` (the textbook's smooth curve has no pieces)."""
    return Sweep(
        "energy_loss",
        "pieces",
        pieces,
        title="Energy lost per period against the number of pieces",
        caption=(
            "The points without error bars are the rigid faceted track's exact loss: each "
            "junction takes the fraction sin²(π/N) of the kinetic energy, and a rigid "
            "contact's loss per period falls as 1/N (claim rigid-loss-falls-as-1-over-pieces). "
            "MuJoCo's default contact loses more the more pieces there are: each junction "
            "also costs the work of sinking the ball into the next piece (claims "
            "mujoco-loss-grows-with-pieces, mujoco-junction-cost); with timeconst 2 dt it "
            "loses what the rigid track does (claim mujoco-stiff-is-rigid)."
        ),
        base=dict(spec.physics) | {spec.amplitude: spec.figure},
        option_sets=option_sets,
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
    engines = tuple(s for s in option_sets if s[0] != "textbook")
    loss_sweep = _loss_sweep(spec, pieces, engines)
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
