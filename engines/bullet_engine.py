"""Bullet (pybullet) behind the common surface, each run in its own DIRECT client.

A scenario's Bullet builder is called as ``builder(p, client, params, options)``
with the pybullet module and a fresh client id, lays its bodies there and returns
a :class:`BulletModel`: raw samplers called per step and a vectorised ``derive`` called
per block. Joint reaction forces read after ``stepSimulation`` belong to the state at the
start of the step, so they share its row.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .base import Engine, OptionSpec, Simulation

MAX_JOINT_VELOCITY = 1e6
"""rad/s (or m/s): what multibody joints are allowed, raised from Bullet's default cap of
100 (bullet3 #1890), which silently clamps a fast rotation or a short rod and takes its
energy. Set by :func:`free_multibody`; the profile says so."""


def free_multibody(p, client: int, body: int) -> None:
    """Switch off what Bullet adds to a multibody that is not physics.

    Every revolute and prismatic joint has a velocity motor that holds it still, every
    spherical joint a position motor; links and base have linear and angular damping of
    0.04; joint velocities are capped at 100. Motors get zero force, damping is zeroed,
    the cap raised to :data:`MAX_JOINT_VELOCITY`. ``getDynamicsInfo`` does not return
    damping, so what is set here is the record of it.
    """
    for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
        p.changeDynamics(
            body, link, linearDamping=0, angularDamping=0, jointDamping=0, physicsClientId=client
        )
        if link < 0:
            continue
        p.changeDynamics(body, link, maxJointVelocity=MAX_JOINT_VELOCITY, physicsClientId=client)
        kind = p.getJointInfo(body, link, physicsClientId=client)[2]
        if kind in (p.JOINT_REVOLUTE, p.JOINT_PRISMATIC):
            p.setJointMotorControl2(body, link, p.VELOCITY_CONTROL, force=0, physicsClientId=client)
        elif kind == p.JOINT_SPHERICAL:
            p.setJointMotorControlMultiDof(
                body,
                link,
                p.POSITION_CONTROL,
                targetPosition=[0, 0, 0, 1],
                targetVelocity=[0, 0, 0],
                positionGain=0,
                velocityGain=0,
                force=[0, 0, 0],
                physicsClientId=client,
            )


def set_inertia(p, client: int, body: int, link: int, mass: float, inertia) -> None:
    """Set a body's mass and principal moments of inertia, and check that they took.

    Inertia from a collision shape is that of its bounding box, so it is set explicitly;
    a maximal-coordinate body loses its mass unless the mass is passed in the same call,
    and a multibody may ignore an inertia given beside other arguments: so this call has
    only these two, and the result is read back.
    """
    p.changeDynamics(
        body, link, mass=mass, localInertiaDiagonal=list(inertia), physicsClientId=client
    )
    info = p.getDynamicsInfo(body, link, physicsClientId=client)
    if info[0] != mass or not np.allclose(info[2], inertia, rtol=1e-12, atol=0):
        raise RuntimeError(
            f"Bullet kept mass {info[0]!r} and inertia {info[2]!r}, not {mass!r} and {inertia!r}"
        )


@dataclass(frozen=True)
class Link:
    """One link of a Bullet chain (:func:`link_chain`), jointed to the link before it (the
    first to the fixed base) at that link's origin, without rotation."""

    joint: str
    """"revolute", "prismatic" or "spherical"."""
    axis: tuple[float, float, float]
    """Joint axis in the parent's frame (a spherical joint ignores it)."""
    mass: float = 0.0
    """kg; 0 for a massless link that only adds a degree of freedom (an x slide under z)."""
    inertia: tuple[float, float, float] | None = None
    """Principal moments, kg m², set and read back by :func:`set_inertia`; None: Bullet's
    own (a massless link's, or its collision shape's box)."""
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Centre of mass in the link's frame, m (the bob at (0, 0, −l))."""
    shape: int = -1
    """Collision shape index; -1: none."""


def link_chain(
    p,
    client: int,
    links: tuple[Link, ...],
    *,
    base_position=(0.0, 0.0, 0.0),
    torque_sensors: tuple[int, ...] = (),
) -> int:
    """A multibody of ``links`` on a fixed base, each the child of the one before, with
    what Bullet adds that is not physics switched off (:func:`free_multibody`) and each
    link's given inertia set and checked; a joint-force sensor on each link index of
    ``torque_sensors``. Returns the body id; the caller sets the joints' initial state."""
    kinds = {"revolute": p.JOINT_REVOLUTE, "prismatic": p.JOINT_PRISMATIC}
    kinds["spherical"] = p.JOINT_SPHERICAL
    n = len(links)
    body = p.createMultiBody(
        baseMass=0,
        basePosition=list(base_position),
        linkMasses=[link.mass for link in links],
        linkCollisionShapeIndices=[link.shape for link in links],
        linkVisualShapeIndices=[-1] * n,
        linkPositions=[[0, 0, 0]] * n,
        linkOrientations=[[0, 0, 0, 1]] * n,
        linkInertialFramePositions=[list(link.centre) for link in links],
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
        linkParentIndices=list(range(n)),
        linkJointTypes=[kinds[link.joint] for link in links],
        linkJointAxis=[list(link.axis) for link in links],
        physicsClientId=client,
    )
    free_multibody(p, client, body)
    for index, link in enumerate(links):
        if link.inertia is not None:
            set_inertia(p, client, body, index, link.mass, link.inertia)
    for index in torque_sensors:
        p.enableJointForceTorqueSensor(body, index, True, physicsClientId=client)
    return body


def free_body(
    p,
    client: int,
    *,
    mass: float,
    position,
    maximal: bool,
    shape: int = -1,
    inertia: tuple[float, float, float] | None = None,
) -> int:
    """One free body at ``position``: a floating-base multibody, or pybullet's
    maximal-coordinate rigid body where ``maximal``; freed as :func:`free_multibody` frees
    a chain, its inertia (where given) set and checked. Returns the body id."""
    flag = {"useMaximalCoordinates": 1} if maximal else {}
    body = p.createMultiBody(
        baseMass=mass,
        baseCollisionShapeIndex=shape,
        basePosition=list(position),
        physicsClientId=client,
        **flag,
    )
    free_multibody(p, client, body)
    if inertia is not None:
        set_inertia(p, client, body, -1, mass, inertia)
    return body


def normal_force(points) -> float:
    """Sum of the normal forces of ``getContactPoints`` results (field 9, normalForce, N):
    after stepSimulation, those the solver applied during that step."""
    return sum(point[9] for point in points)


class BulletBuilder(Protocol):
    """A scenario's Bullet model: ``builder(p, client, params, options)`` lays its bodies
    into the fresh DIRECT client ``client`` of the pybullet module ``p``."""

    def __call__(
        self, p: Any, client: int, params: Any, options: dict[str, Any], /
    ) -> BulletModel: ...


@dataclass(frozen=True)
class BulletModel:
    """What a scenario gives Bullet: raw samplers for the step loop, one vectorised reader.

    Per step the adapter calls ``sample()`` (the state before the step, as pybullet's
    getters return it), ``stepSimulation``, then ``sample_forces()`` (forces of the state
    before the step: joint reactions, contact points); after each block of steps
    ``derive`` forms every channel from the two lists at once, so no channel is computed
    in Python per step.
    """

    sample: Callable[[], Any]
    """sample(): raw reads of the state before the step (a model that applies a force each
    step, the oscillator's spring, applies it here)."""
    sample_forces: Callable[[], Any]
    """sample_forces() after stepSimulation: raw reads of the forces applied in the step."""
    derive: Callable[[list, list, float, np.ndarray], None]
    """derive(samples, force_samples, dt, values): fill the block's rows ``values``
    (n, channels) from the n samples of each kind; called once per block, in order."""
    model_info: dict[str, float] = field(default_factory=dict)
    """Facts of the model for the reference (the bob's inertia, say)."""


class BulletSimulation(Simulation):
    """A pybullet DIRECT client owned by this run; closed by :meth:`close`."""

    def __init__(self, p, builder, params, dt: float, options: dict, channels):
        self.channels = channels
        self._p = p
        self._client = p.connect(p.DIRECT)
        try:
            p.resetSimulation(physicsClientId=self._client)
            p.setPhysicsEngineParameter(
                fixedTimeStep=dt,
                numSubSteps=0,
                numSolverIterations=options["solver_iterations"],
                erp=options["erp"],
                restitutionVelocityThreshold=options["restitution_threshold"],
                enableConeFriction=int(options["cone_friction"] == "on"),
                physicsClientId=self._client,
            )
            if options["contact_erp"] is not None:
                p.setPhysicsEngineParameter(
                    contactERP=options["contact_erp"], physicsClientId=self._client
                )
            self._analytics = bool(options.get("solver_analytics", 0))
            if self._analytics:
                p.setPhysicsEngineParameter(reportSolverAnalytics=1, physicsClientId=self._client)
            self._model = builder(p, self._client, params, options)
        except BaseException:
            self.close()
            raise
        self.model_info = dict(self._model.model_info)
        self._dt = dt
        # As set: pybullet does not report its ERPs back.
        self._settings = {"erp": float(options["erp"])}
        if options["contact_erp"] is not None:
            self._settings["contact_erp"] = float(options["contact_erp"])
        # Per step, with solver_analytics: the most iterations any island used, and the
        # largest residual left (NaN where Bullet reports none).
        self._iterations: list[int] = []
        self._residuals: list[float] = []

    def advance_block(self, values: np.ndarray) -> None:
        sample, sample_forces = self._model.sample, self._model.sample_forces
        step, client = self._p.stepSimulation, self._client
        samples, force_samples = [], []
        if self._analytics:
            reports = []
            for _ in range(len(values)):
                samples.append(sample())
                reports.append(step(physicsClientId=client))
                force_samples.append(sample_forces())
            self._add_analytics(reports)
        else:
            for _ in range(len(values)):
                samples.append(sample())
                step(physicsClientId=client)
                force_samples.append(sample_forces())
        self._model.derive(samples, force_samples, self._dt, values)

    def _add_analytics(self, reports) -> None:
        """Keep each step's solver analytics (a tuple of one dict per island; an empty one
        counts as 0 iterations and no residual)."""
        for islands in reports:
            used = [island["numIterationsUsed"] for island in islands]
            self._iterations.append(max(used, default=0))
            left = [island["remainingResidual"] for island in islands]
            # NaN wins: Python's max would keep or drop it by position.
            self._residuals.append(math.nan if any(r != r for r in left) else max(left, default=0))

    def diagnostics(self) -> dict[str, float]:
        """The solver's settings as Bullet reports them back (``solver_iterations``,
        ``sub_steps``, ``non_contact_inner_iterations``) or as set (``erp``,
        ``contact_erp``); with the option ``solver_analytics``, Bullet's own report per
        step: ``solver_iterations_mean`` and ``solver_iterations_max`` (iterations the
        sequential-impulse solver used, of its busiest island), ``solver_residual_max``
        (the largest residual it left, over the steps that report a finite one) and
        ``solver_residual_nonfinite_steps`` (steps whose residual Bullet gives as NaN)."""
        found = dict(self._settings)
        if self._client is not None:
            engine = self._p.getPhysicsEngineParameters(physicsClientId=self._client)
            found["solver_iterations"] = float(engine["numSolverIterations"])
            found["sub_steps"] = float(engine["numSubSteps"])
            found["non_contact_inner_iterations"] = float(engine["numNonContactInnerIterations"])
        if self._iterations:
            iterations = np.array(self._iterations, dtype=float)
            residuals = np.array(self._residuals, dtype=float)
            finite = residuals[np.isfinite(residuals)]
            found["solver_iterations_mean"] = float(iterations.mean())
            found["solver_iterations_max"] = float(iterations.max())
            found["solver_residual_max"] = float(finite.max()) if finite.size else math.nan
            found["solver_residual_nonfinite_steps"] = float(residuals.size - finite.size)
        return found

    def close(self) -> None:
        if self._client is not None and self._p.isConnected(physicsClientId=self._client):
            self._p.disconnect(physicsClientId=self._client)
        self._client = None


class BulletEngine(Engine):
    """The Bullet Physics SDK through pybullet."""

    name = "bullet"
    module = "pybullet"
    distribution = "pybullet"
    options = (
        OptionSpec(
            "coordinates",
            "reduced",
            "reduced: a Featherstone multibody joint; floating_base: a floating-base "
            "multibody held by a multibody point-to-point constraint; maximal: pybullet's "
            "maximal-coordinate rigid body (useMaximalCoordinates) held by a point-to-point "
            "constraint (where constraint drift and ERP show)",
            choices=("reduced", "floating_base", "maximal"),
        ),
        OptionSpec(
            "solver_iterations",
            50,
            "sequential-impulse solver iterations",
            minimum=1,
            integer=True,
        ),
        # An ERP is the fraction of the position error corrected per step: outside [0, 1]
        # Bullet overshoots the constraint instead of reducing its error.
        OptionSpec(
            "erp",
            0.2,
            "error reduction parameter of non-contact constraints",
            minimum=0.0,
            maximum=1.0,
        ),
        OptionSpec(
            "restitution_threshold",
            0.2,
            "relative normal speed below which Bullet drops restitution, m/s (Bullet's "
            "btContactSolverInfo default 0.2; 0 for every bounce to count)",
            minimum=0.0,
        ),
        OptionSpec(
            "contact_erp",
            None,
            "error reduction parameter of contacts (penetration recovery); default: "
            "Bullet's own, which pybullet does not report",
            minimum=0.0,
            maximum=1.0,
        ),
        OptionSpec(
            "contact_processing_threshold",
            None,
            "distance below which Bullet processes a contact, m, set on every body "
            "(0: only touching contacts); default: Bullet's own",
            minimum=0.0,
        ),
        OptionSpec(
            "solver_analytics",
            0,
            "1: record Bullet's solver report of every step (iterations used, residual "
            "left) in the record's diagnostics; 0: off, as pybullet's default (pybullet "
            "builds a dict per island per step for it)",
            minimum=0,
            maximum=1,
            integer=True,
        ),
        OptionSpec(
            "cone_friction",
            "on",
            "on: Bullet's implicit friction cone (pybullet's default); off: its "
            "two-direction pyramid",
            choices=("on", "off"),
        ),
    )
    profile_doc = (
        "pybullet's defaults: 50 solver iterations, ERP 0.2, no sub-steps; joints in "
        "reduced (multibody) coordinates. Three defaults that are not physics are switched "
        "off: link damping (0.04), the joints' motors, and the joint-velocity cap of "
        f"100 rad/s (raised to {MAX_JOINT_VELOCITY:g})."
    )

    def _open(self, builder, params, dt, options, channels):
        p = self.require()
        return BulletSimulation(p, builder, params, dt, options, channels)
