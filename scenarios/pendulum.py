"""The simple pendulum: a point mass on a massless rod (docs/physics.md §6).

Built as a hinge in MuJoCo, a revolute multibody link in Bullet (reduced
coordinates) or a free body on a point-to-point constraint (maximal
coordinates), a pin joint in pymunk, and θ̈ = −(g/l) sin θ for the textbook
integrators. θ is measured from the downward vertical; the pendulum swings in
the vertical x–z plane (x–y with y up in pymunk).

Where a model's bob has a moment of inertia I that couples to the swing (MuJoCo's
and Bullet's bodies rotate with the rod), the model reports ρ = I/(m l²) and the
reference is the compound pendulum of equivalent length l(1 + ρ), exactly.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..analytic import pendulum as exact
from ..engines.base import stacked
from ..engines.bullet_engine import BulletModel, free_body
from ..engines.mujoco_engine import MujocoModel, NamedRollout
from ..engines.pymunk_engine import PymunkModel, signed_force
from ..engines.textbook import METHODS, SecondOrderODE
from . import base, measure, rod
from . import predicted as error_models
from .claims import (
    Between,
    Claim,
    Nuisance,
    Ratio,
    Setup,
    Unchanged,
    Vary,
)
from .plan import Case, ReportPlan, Sweep, TimeSeries
from .rod import MUJOCO_EULER, MUJOCO_RK4, REDUCED, RK4, dt_order

BULLET_P2P_INERTIA_RATIO = 1e-3
"""Default ρ of the free bob held by Bullet's point-to-point constraint, which needs a body
inertia that is not tiny. A modelling choice, declared as the nuisance ``p2p_inertia_ratio``:
Bullet's errors depend on it (the finding of that nuisance's claims), because the three
constraint rows couple the bob's turning (lever l, inertia I) to its travel."""

NO_ROD = "no rod in this model (the textbook ODE is in θ alone)"

CHANNELS = (
    base.ChannelSpec("theta", "rad", "angle from the downward vertical, unwrapped"),
    base.ChannelSpec("theta_dot", "rad/s", "angular velocity"),
    base.ChannelSpec(
        "tension",
        "N",
        "rod tension from the engine's own constraint force (MuJoCo: force sensor at "
        "the bob; Bullet: joint reaction, point-to-point constraint force, or for the "
        "maximal-coordinate body its momentum change less gravity's; pymunk: pin joint "
        "impulse/dt, signed from the velocity change)",
        absent="no constraint force in this model (the textbook ODE is in θ alone)",
    ),
    base.ChannelSpec(
        "rod_length",
        "m",
        "distance pivot–bob from the bob's world position",
        absent=NO_ROD,
    ),
    base.ChannelSpec(
        "energy",
        "J",
        "total mechanical energy from the free bob's world velocity, spin and height "
        "(Bullet's free bodies, pymunk), where the rod can stretch; reduced-coordinate "
        "models leave it out and E comes from θ and θ̇ exactly",
        absent="a reduced-coordinate model: E from θ and θ̇",
    ),
)
"""What every model records, in this order: θ and θ̇, the rod's tension, and where the bob
is free its distance from the pivot and its own energy."""

THETA, THETA_DOT, TENSION, ROD_LENGTH, ENERGY = base.column_indices(
    CHANNELS, "theta", "theta_dot", "tension", "rod_length", "energy"
)

ROD_STRETCH_LIMIT = 0.5
"""|r − l| beyond this fraction of l means the model is no longer a pendulum, whatever its
energy says (a solver that lets the rod grow many times its length can keep a bounded
energy): such rows are flagged as a divergence. The engines' stretch at the report's steps
is far below it (constraint_violation, and its bands' model)."""


@dataclass(frozen=True)
class PendulumParams(rod.RodParams):
    """Parameters of the pendulum (after the rod's length, mass and g); every one a finite
    number."""

    theta0: float = base.param(1.0, "rad", "initial angle from the downward vertical")
    omega0: float = base.param(0.0, "rad/s", "initial angular velocity θ̇(0)")
    bob_inertia_ratio: float = rod.bob_inertia_param("MuJoCo, Bullet's multibody and pymunk")
    p2p_inertia_ratio: float = base.param(
        BULLET_P2P_INERTIA_RATIO,
        "1",
        "I/(m l²) of the free bob on Bullet's point-to-point constraint (> 0): a modelling "
        "choice, not physics",
        positive=True,
    )

    def validate(self) -> None:
        if exact.is_upright_at_rest(self.theta0, self.omega0):
            raise ValueError(
                f"parameter theta0 = {self.theta0!r} with omega0 = 0 is the unstable upright "
                "equilibrium, which has no period (choose |theta0| < pi or omega0 != 0)"
            )


# --- MuJoCo: a hinge about −y, the mass at the rod's end -------------------------


def build_mujoco(params: PendulumParams, options) -> MujocoModel:
    """A hinge with the bob's mass at (0, 0, −l); force and position sensors at the bob."""

    def initialise(model, data):
        data.qpos[0] = params.theta0
        data.qvel[0] = params.omega0

    def read_rollout(model, states, sensordata, values):
        view = NamedRollout(model, states, sensordata)
        values[:, THETA] = view.qpos["hinge"]
        values[:, THETA_DOT] = view.qvel["hinge"]
        values[:, TENSION] = view.sensor["rod_force"][:, 2]  # site frame: +z bob → pivot
        position = view.sensor["bob_position"]
        x, y, z = position[:, 0], position[:, 1], position[:, 2]
        values[:, ROD_LENGTH] = np.sqrt(x * x + y * y + z * z)

    sensors = """    <force name="rod_force" site="bob"/>
    <framepos name="bob_position" objtype="site" objname="bob"/>"""
    joint = '<joint name="hinge" type="hinge" axis="0 -1 0"/>'
    return rod.mujoco_rod("pendulum", joint, sensors, params, initialise, read_rollout)


# --- Bullet: a multibody revolute link, or a free body on a point-to-point joint ---


def build_bullet(p, client, params: PendulumParams, options) -> BulletModel:
    """The pendulum in Bullet, in the coordinates chosen by ``options["coordinates"]``."""
    p.setGravity(0, 0, -params.g, physicsClientId=client)
    if options["coordinates"] == "reduced":
        return _bullet_multibody(p, client, params)
    return _bullet_point_to_point(p, client, params, maximal=options["coordinates"] == "maximal")


def _bullet_multibody(p, client, params: PendulumParams) -> BulletModel:
    inertia = rod.bob_inertia(params)
    body = rod.bullet_rod(p, client, params, "revolute", (0.0, -1.0, 0.0), inertia)
    p.resetJointState(body, 0, params.theta0, params.omega0, physicsClientId=client)

    def sample():
        joint = p.getJointState(body, 0, physicsClientId=client)
        link = p.getLinkState(body, 0, computeForwardKinematics=1, physicsClientId=client)
        return joint, link

    def sample_forces():
        return p.getJointState(body, 0, physicsClientId=client)

    def derive(samples, force_samples, dt, values):
        values[:, THETA] = [joint[0] for joint, _ in samples]
        values[:, THETA_DOT] = [joint[1] for joint, _ in samples]
        x, y, z = stacked([link[0] for _, link in samples], 3).T
        values[:, ROD_LENGTH] = np.sqrt(x * x + y * y + z * z)
        values[:, TENSION] = rod.joint_tension(force_samples)

    return BulletModel(sample, sample_forces, derive, model_info=rod.inertia_info(params, inertia))


def _bullet_point_to_point(p, client, params: PendulumParams, *, maximal: bool) -> BulletModel:
    """A free bob held at the pivot by a point-to-point constraint: a floating-base
    multibody (multibody constraint) or pybullet's maximal-coordinate rigid body."""
    l, m, g, theta0, omega0 = params.length, params.mass, params.g, params.theta0, params.omega0
    inertia = params.p2p_inertia_ratio * m * l * l
    flag = {"useMaximalCoordinates": 1} if maximal else {}
    anchor = p.createMultiBody(baseMass=0, basePosition=[0, 0, 0], physicsClientId=client, **flag)
    position = [l * math.sin(theta0), 0.0, -l * math.cos(theta0)]
    bob = free_body(p, client, mass=m, position=position, maximal=maximal, inertia=(inertia,) * 3)
    # The bob turns with the rod: angular velocity θ̇ about −y.
    velocity = [l * omega0 * math.cos(theta0), 0.0, l * omega0 * math.sin(theta0)]
    p.resetBaseVelocity(bob, velocity, [0.0, -omega0, 0.0], physicsClientId=client)
    pivot_in_bob = [-c for c in position]  # the bob's frame is not rotated at t = 0
    constraint = p.createConstraint(
        anchor,
        -1,
        bob,
        -1,
        p.JOINT_POINT2POINT,
        [0, 0, 0],
        [0, 0, 0],
        pivot_in_bob,
        physicsClientId=client,
    )
    last = {"theta": theta0}  # θ is unwrapped sample to sample, across blocks

    def sample():
        pose = p.getBasePositionAndOrientation(bob, physicsClientId=client)
        return pose[0], p.getBaseVelocity(bob, physicsClientId=client)

    def sample_constraint_force():
        return p.getConstraintState(constraint, physicsClientId=client)

    def sample_velocity_after():
        # getConstraintState fails for maximal-coordinate constraints: the constraint's
        # force is then the bob's momentum change less gravity's, m (Δv/dt − g), which is
        # what the velocity-level solver applied during the step.
        return p.getBaseVelocity(bob, physicsClientId=client)[0]

    def derive(samples, force_samples, dt, values):
        x, y, z = stacked([position for position, _ in samples], 3).T
        vx, vy, vz = stacked([velocity[0] for _, velocity in samples], 3).T
        wx, wy, wz = stacked([velocity[1] for _, velocity in samples], 3).T
        r2 = x * x + z * z
        theta = measure.unwrapped_series(last["theta"], np.arctan2(x, -z))
        values[:, THETA] = theta
        last["theta"] = theta[-1]
        r = np.sqrt(r2 + y * y)
        values[:, THETA_DOT] = (-z * vx + x * vz) / r2
        values[:, ROD_LENGTH] = r
        # The free bob's own energy: a stretched rod or a radial velocity shows here,
        # where E from θ and θ̇ with the nominal l would miss them.
        speed2, spin2 = vx * vx + vy * vy + vz * vz, wx * wx + wy * wy + wz * wz
        values[:, ENERGY] = 0.5 * m * speed2 + 0.5 * inertia * spin2 + m * g * z
        # Constraint force on the bob, world frame; tension is its part towards the pivot.
        if maximal:
            after = stacked(force_samples, 3)
            fx = m * (after[:, 0] - vx) / dt
            fz = m * ((after[:, 2] - vz) / dt + g)
        else:
            fx, _, fz = stacked(force_samples, 3).T
        values[:, TENSION] = -(fx * x + fz * z) / r

    return BulletModel(
        sample,
        sample_velocity_after if maximal else sample_constraint_force,
        derive,
        model_info={"inertia_ratio": params.p2p_inertia_ratio},
    )


# --- pymunk: a pin joint from the static body to the bob's centre ------------------


def build_pymunk(pymunk, space, params: PendulumParams, options) -> PymunkModel:
    """A pin joint to the bob's centre of mass, so the bob's rotation is decoupled."""
    l, m, theta0, omega0, g = params.length, params.mass, params.theta0, params.omega0, params.g
    space.gravity = (0.0, -g)
    bob = pymunk.Body(m, rod.bob_inertia(params))
    bob.position = (l * math.sin(theta0), -l * math.cos(theta0))
    bob.velocity = (l * omega0 * math.cos(theta0), l * omega0 * math.sin(theta0))
    joint = pymunk.PinJoint(space.static_body, bob, (0, 0), (0, 0))
    space.add(bob, joint)
    last = {"theta": theta0}  # θ is unwrapped sample to sample, across blocks

    def sample():
        return bob.position, bob.velocity, bob.angular_velocity

    def sample_forces():
        return joint.impulse, bob.velocity

    def derive(samples, force_samples, dt, values):
        x, y = stacked([position for position, _, _ in samples], 2).T
        vx, vy = stacked([velocity for _, velocity, _ in samples], 2).T
        spin = np.array([spin for _, _, spin in samples])
        r2 = x * x + y * y
        theta = measure.unwrapped_series(last["theta"], np.arctan2(x, -y))
        values[:, THETA] = theta
        last["theta"] = theta[-1]
        values[:, THETA_DOT] = (-y * vx + x * vy) / r2
        values[:, ROD_LENGTH] = np.sqrt(r2)
        energy = 0.5 * m * (vx * vx + vy * vy) + 0.5 * bob.moment * spin * spin + m * g * y
        values[:, ENERGY] = energy
        # pymunk's impulse is unsigned; the velocity change it caused, less gravity's,
        # points towards the pivot under tension and away from it under compression.
        impulse = [impulse for impulse, _ in force_samples]
        vx_after, vy_after = stacked([v for _, v in force_samples], 2).T
        outward = (vx_after - vx) * x + (vy_after - vy + g * dt) * y
        values[:, TENSION] = signed_force(impulse, dt, -outward)

    # The pin acts at the centre of mass: the bob's inertia does not enter the swing.
    return PymunkModel(sample, sample_forces, derive, model_info={"inertia_ratio": 0.0})


# --- textbook: θ̈ = −(g/l) sin θ -------------------------------------------------------


def build_textbook(params: PendulumParams, options) -> SecondOrderODE:
    """The ODE in θ; no constraint force or rod exists in generalised coordinates."""
    stiffness = params.g / params.length

    def acceleration(q, v):
        return -stiffness * np.sin(q)

    def channels(q, v, values):
        values[:, THETA] = q[:, 0]
        values[:, THETA_DOT] = v[:, 0]
        values[:, TENSION] = math.nan
        values[:, ROD_LENGTH] = math.nan

    return SecondOrderODE(
        q0=np.array([params.theta0]),
        v0=np.array([params.omega0]),
        acceleration=acceleration,
        channels=channels,
        model_info={"inertia_ratio": 0.0},
    )


BUILDERS = base.Builders(
    mujoco=build_mujoco, bullet=build_bullet, pymunk=build_pymunk, textbook=build_textbook
)
"""The model in each engine."""


# --- observables -------------------------------------------------------------------


def measured_period(times, theta, theta_dot, regime: exact.PendulumRegime, centre: float):
    """Period from crossings over all whole periods of the run, or None with fewer than two.

    Oscillation: upward crossings of θ through the centre of the swing. Rotation:
    crossings of θ through the bottom, θ = centre + 2πn, once per turn.
    """
    if regime is exact.PendulumRegime.ROTATION:
        return measure.mean_period(measure.turn_times(times, theta, theta_dot, centre))
    return measure.oscillation_period(times, theta, theta_dot, centre)


def _measured_regime(reference: exact.PendulumMotion, theta: np.ndarray):
    """The regime the engine's motion shows. An oscillation whose energy grew until it
    went over the top is measured as the rotation it became (time per turn), so that
    its period error shows instead of going missing."""
    went_over = np.max(np.abs(theta - reference.centre)) >= np.pi
    if reference.regime is exact.PendulumRegime.OSCILLATION and went_over:
        return exact.PendulumRegime.ROTATION
    return reference.regime


def _period(run: base.Measurement) -> base.Comparison:
    """The period measured in the regime the engine shows, with what a reader must know."""
    params, reference, trajectory = run.params, run.reference, run.trajectory
    point_mass = motion(params)
    notes = []
    if reference.regime is not point_mass.regime:
        # On the point mass's separatrix, ρ = 1e-9 is enough to make the exact motion
        # of the model a slow rotation.
        notes.append(
            f"the model's bob inertia ρ = {reference.inertia_ratio:g} makes "
            f"e = {reference.energy:.12g}: its exact motion is a {reference.regime.value}, "
            f"not the point mass's {point_mass.regime.value}"
        )
    if reference.regime is exact.PendulumRegime.SEPARATRIX:
        return base.Comparison.unavailable("undefined on the separatrix: θ → π only as t → ∞")
    theta = trajectory["theta"]
    regime = _measured_regime(reference, theta)
    if regime is not reference.regime:
        notes.append(
            "the run gained enough energy to go over the top: measured as the time per "
            "turn of the rotation it became"
        )
    period = measured_period(
        trajectory.times, theta, trajectory["theta_dot"], regime, reference.centre
    )
    if period is None:
        return base.Comparison.unavailable("fewer than two crossings in the run")
    return measure.relative(period, reference.period, note="; ".join(notes))


def _energy_drift(run: base.Measurement) -> base.Comparison:
    scenario, params = run.scenario, run.params
    drift = measure.largest_drift(
        scenario.energy(params, run.trajectory) / scenario.energy_scale(params),
        run.reference.energy,
        1.0,
    )
    return base.Comparison.of(drift, 0.0, kind=base.Kind.DEVIATION)


def _tension_over_weight(run: base.Measurement) -> np.ndarray:
    return run.trajectory["tension"] / (run.params.mass * run.params.g)


def _tension(run: base.Measurement) -> base.Comparison:
    times = run.trajectory.times
    exact_tension = run.reference.tension_over_weight(times)
    return measure.deviation(times, np.abs(_tension_over_weight(run) - exact_tension))


def _tension_scale(run: base.Measurement) -> float:
    """The largest T/(m g) of the exact motion, from its energy: l θ̇²/g + cos θ <=
    3 − 2 cos θ0 + l ω0²/g (the size the tension curve is rounded at)."""
    p = run.params
    return 3 - 2 * math.cos(p.theta0) + p.length * p.omega0**2 / p.g


def _tension_residual(run: base.Measurement) -> base.Comparison:
    trajectory, params = run.trajectory, run.params
    theta, theta_dot = trajectory["theta"], trajectory["theta_dot"]
    own_state = params.length * theta_dot**2 / params.g + np.cos(theta)
    return measure.deviation(trajectory.times, np.abs(_tension_over_weight(run) - own_state))


def _constraint_violation(run: base.Measurement) -> base.Comparison:
    violation = float(np.max(np.abs(run.trajectory["rod_length"] - run.params.length)))
    return base.Comparison.of(violation, 0.0, kind=base.Kind.DEVIATION)


def _phase(run: base.Measurement) -> base.Comparison:
    times, theta = run.trajectory.times, run.trajectory["theta"]
    final_exact = float(run.reference.theta(times[-1]))
    note = (
        "on the separatrix the exact motion creeps up to the top for ever; the smallest "
        "error decides whether a run falls back or goes over, so this measures that"
        if run.reference.regime is exact.PendulumRegime.SEPARATRIX
        else ""
    )
    return measure.angle(theta[-1], final_exact, note=note)


def motion(params: PendulumParams, inertia_ratio: float = 0.0) -> exact.PendulumMotion:
    """The exact motion of ``params`` for a bob of inertia ratio ρ = I/(m l²)."""
    return exact.motion(
        params.theta0, params.omega0, length=params.length, g=params.g, inertia_ratio=inertia_ratio
    )


# --- the report's plan -------------------------------------------------------------

PHYSICS = {"length": 1.0, "mass": 1.0, "g": 9.81}
"""l = 1 m, m = 1 kg, g = 9.81 m/s² for every run of the report."""

ROTATION = Case("rotation θ0 = 0, θ̇0 = 10 rad/s", {**PHYSICS, "theta0": 0.0, "omega0": 10.0})
"""A full rotation, e ≈ 4.1, well above the separatrix: one turn every 0.709 s."""

SEPARATRIX = Case(
    "separatrix θ̇0 = 2√(g/l)",
    {**PHYSICS, "theta0": 0.0, "omega0": 2 * math.sqrt(PHYSICS["g"] / PHYSICS["length"])},
)
"""θ0 = 0 with exactly the energy of the upright position: θ → π only as t → ∞."""


def oscillation(theta0: float) -> Case:
    """The swing from rest at ``theta0``."""
    return Case(f"oscillation θ0 = {theta0:g} rad", {**PHYSICS, "theta0": theta0, "omega0": 0.0})


OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"integrator": "RK4"}),
    ("bullet", {}),
    ("bullet", {"coordinates": "floating_base"}),
    ("bullet", {"coordinates": "maximal"}),
    ("pymunk", {}),
    ("textbook", {}),
    *(("textbook", {"method": method}) for method in METHODS),
)
"""Each engine's default profile, then the variants that matter for a bilateral
constraint: MuJoCo's RK4, Bullet's two free-body variants, the four textbook methods."""


def _period_of(params: PendulumParams) -> float:
    return float(motion(params).period)


def _exact_tension(params: PendulumParams, times: np.ndarray) -> np.ndarray:
    return params.mass * params.g * motion(params).tension_over_weight(times)


# --- error models: the error each method and engine should have (the bands' predictions) --
#
# Every band's prediction is computed from the method's or engine's theory, not from a run
# of it: the exact solution of the method's modified equation (symplectic Euler, velocity
# Verlet, explicit Euler), or its local error carried along the exact motion (RK4), or the
# documented constraint algorithm's continuous model (pymunk's pin joint; Bullet's
# point-to-point rows, with one property of the solve measured). The prediction's samples
# are read by the observables' own estimators, beside the exact motion's samples: the
# predicted error is the difference of the two readings plus the estimator's own error on
# the exact samples and the rounding of the run's steps (ε √N: a random walk of one rounding
# a step). That is what the run's error should be, within a factor of a few.

PYMUNK_ERROR_BIAS = (1.0 - 0.1) ** 60
"""Chipmunk's default ``errorBias`` of a constraint, pow(1 − 0.1, 60): the share of a joint's
error left uncorrected after one second (pymunk's ``Constraint.error_bias``; the tests read
pymunk's back)."""

BULLET_CALIBRATION = {"theta0": 1.0, "omega0": 0.0}
"""The swing on which Bullet's point-to-point correction per step is measured (at 1 ms, for
2 s): the report's oscillation case."""

RK4_SERIES_ORDER = 7
"""Powers of h kept in RK4's local error: its h⁵ term and the two after it."""


def _scenario() -> Pendulum:
    from . import get_scenario  # the registry imports this module

    return get_scenario("pendulum")


def _omega_sq(params: PendulumParams, rho: float) -> float:
    return params.g / (params.length * (1 + rho))


def _samples(params, rho, times, theta, theta_dot, *, rod=None, energy=None) -> base.Trajectory:
    """A trajectory of predicted or exact samples with the channels every model can have:
    the tension an engine's force solve gives at that state (exact to rounding in reduced
    coordinates), the rod's length and the free bob's energy where given."""
    m, g, l = params.mass, params.g, params.length
    tension = m * (l * theta_dot**2 + g * np.cos(theta))
    nan = np.full_like(times, np.nan)
    values = np.column_stack(
        [theta, theta_dot, tension, nan if rod is None else rod, nan if energy is None else energy]
    )
    return base.Trajectory(times, values, _scenario().channel_names, {"inertia_ratio": rho})


def _exact_samples(params, rho, times, *, free_bob: bool) -> base.Trajectory:
    motion_ = motion(params, rho)
    theta, theta_dot = motion_.theta(times), motion_.theta_dot(times)
    if not free_bob:
        return _samples(params, rho, times, theta, theta_dot)
    energy = np.full_like(times, motion_.energy * params.mass * params.g * params.length)
    return _samples(
        params, rho, times, theta, theta_dot, rod=np.full_like(times, params.length), energy=energy
    )


def _modified_flow(field, y0, times) -> tuple[np.ndarray, np.ndarray]:
    """The modified equation's exact solution at the run's times (DOP853 at 1e-11, far
    below every method error it stands for)."""
    solution = solve_ivp(
        field, (0.0, times[-1]), y0, method="DOP853", t_eval=times, rtol=1e-11, atol=1e-12
    )
    return solution.y[0], solution.y[1]


def _symplectic_euler(params, rho, dt, times) -> base.Trajectory:
    """Symplectic Euler = velocity Verlet from the state kicked by h/2, read kicked back by
    h/2: the Verlet modified flow from θ̇0 + (h/2) a(θ0), its θ̇ less (h/2) a(θ)."""
    w2 = _omega_sq(params, rho)
    start = [params.theta0, params.omega0 - 0.5 * dt * w2 * math.sin(params.theta0)]
    q, p = _modified_flow(exact.verlet_modified_field(w2, dt), start, times)
    return _samples(params, rho, times, q, p + 0.5 * dt * w2 * np.sin(q))


def _velocity_verlet(params, rho, dt, times) -> base.Trajectory:
    w2 = _omega_sq(params, rho)
    start = [params.theta0, params.omega0]
    q, p = _modified_flow(exact.verlet_modified_field(w2, dt), start, times)
    return _samples(params, rho, times, q, p)


def _explicit_euler(params, rho, dt, times) -> base.Trajectory:
    w2 = _omega_sq(params, rho)
    start = [params.theta0, params.omega0]
    q, p = _modified_flow(exact.explicit_euler_modified_field(w2, dt), start, times)
    return _samples(params, rho, times, q, p)


def _rk4(params, rho, dt, times) -> base.Trajectory:
    """The exact motion plus RK4's local error (its h⁵ to h⁷ terms from each exact state)
    carried to every sample by the motion's sensitivity Φ(t)."""
    motion_ = motion(params, rho)
    theta, theta_dot = motion_.theta(times), motion_.theta_dot(times)
    if motion_.regime is exact.PendulumRegime.SEPARATRIX:  # no Φ: nothing stays near it
        return _samples(params, rho, times, theta, theta_dot)
    field = exact.pendulum_field(_omega_sq(params, rho))
    terms = exact.local_error_series(
        exact.rk4_step, field, [theta[:-1], theta_dot[:-1]], RK4_SERIES_ORDER
    )
    local = sum(terms[k] * dt**k for k in range(5, RK4_SERIES_ORDER + 1))
    sensitivity = exact.state_sensitivity(
        params.theta0, params.omega0, times, length=params.length, g=params.g, inertia_ratio=rho
    )
    error = exact.propagated_error(sensitivity, local)
    return _samples(params, rho, times, theta + error[:, 0], theta_dot + error[:, 1])


def _rk4_energy_drift(params, rho, dt, times) -> float:
    """RK4's largest energy error (in m g l): the exact flow keeps E, so the run's energy
    error after N steps is the sum of each step's own, E(Φ_h(y_n)) − E(y_n), to first order
    (from the exact states; no sensitivity needed, the separatrix included)."""
    motion_ = motion(params, rho)
    theta, theta_dot = motion_.theta(times[:-1]), motion_.theta_dot(times[:-1])
    order = RK4_SERIES_ORDER
    w2 = _omega_sq(params, rho)
    h = exact.StepSeries.step(order, theta.shape)
    start = [exact.StepSeries.constant(v, order) for v in (theta, theta_dot)]
    q, p = exact.rk4_step(exact.pendulum_field(w2), start, h)
    energy = (p * p / (2 * w2) - exact.series_cos(q)).coefficients
    # E(φ_h(y)) = E(y): the h^k terms of E(Φ_h(y)) are the step's energy error (k >= 5).
    per_step = sum(energy[k] * dt**k for k in range(5, order + 1))
    return float(np.max(np.abs(np.cumsum(per_step))))


def _relaxing_rod(
    params, rho, dt, times, relaxation_rate: float, *, free_body: bool, position_first: bool
):
    """A bob held by a velocity-level constraint that corrects the rod's stretch s at the
    rate λ: the bob drifts out by (v h)²/(2r) each step it moves along its tangent, and the
    correction's radial velocity −λ s pulls it in, ṡ = −λ s + h v²/(2r) (r = l + s); its
    angular momentum r² θ̇ changes by gravity's torque alone. The stretch lags v², and the
    constraint's work over that lag is the energy the engine loses (it vanishes where s
    follows v² at once). The engine's own energy carries the bounded O(h) term of its step's
    order, ∓(m g h/2) v sin θ (− for a step that moves the bob first, as Chipmunk's; + for
    one that kicks it first, as Bullet's, and as symplectic Euler), and its tension reading
    the correction's impulse, m λ ṡ besides m(v²/r + g cos θ).

    ``free_body``: the bob is a rigid body turning with the rod (Bullet's point-to-point
    body, inertia ratio ρ about its centre); else a point (pymunk's pin at the centre)."""
    g, l, m, h, lam = params.g, params.length, params.mass, dt, relaxation_rate
    spin = rho * l * l if free_body else 0.0

    def field(t, y):
        angle, momentum, stretch = y
        r = l + stretch
        rate = momentum / (r * r + spin)
        return [rate, -g * r * math.sin(angle), -lam * stretch + h * rate * rate * r / 2]

    start = [params.theta0, (l * l + spin) * params.omega0, 0.0]
    solution = solve_ivp(
        field, (0.0, times[-1]), start, method="DOP853", t_eval=times, rtol=1e-10, atol=1e-13
    )
    angle, momentum, stretch = solution.y
    r = l + stretch
    rate = momentum / (r * r + spin)
    tangential = rate * r
    radial = -lam * stretch
    stretch_rate = radial + h * tangential**2 / (2 * r)
    energy = (
        0.5 * m * (tangential**2 + radial**2)
        + 0.5 * m * spin * rate**2
        - m * g * r * np.cos(angle)
        + (-0.5 if position_first else 0.5) * m * g * h * tangential * np.sin(angle)
    )
    trajectory = _samples(params, rho, times, angle, rate, rod=r, energy=energy)
    trajectory.values[:, TENSION] = m * (tangential**2 / r + g * np.cos(angle) + lam * stretch_rate)
    return trajectory


def _pymunk(params, rho, dt, times) -> base.Trajectory:
    """pymunk's pin joint: Chipmunk moves the bob, then sets its radial velocity to −β s/h
    with β = 1 − b^h, b the error bias: λ = (1 − b^h)/h (−ln b = 6.3/s as h → 0)."""
    rate = (1.0 - PYMUNK_ERROR_BIAS**dt) / dt
    trajectory = _relaxing_rod(params, 0.0, dt, times, rate, free_body=False, position_first=True)
    # A step that moves first, then kicks, is the symmetric one (half move, kick, half move)
    # read half a move back: its θ lags by (h/2) θ̇.
    trajectory.values[:, THETA] -= 0.5 * dt * trajectory.values[:, THETA_DOT]
    return trajectory


@functools.cache
def bullet_correction_per_step(coordinates: str, inertia_ratio: float) -> float:
    """α, the share of the rod's stretch Bullet's point-to-point solve removes each step,
    measured: the largest stretch s of a 2 s swing from 1 rad at 1 ms against the drift
    it balances, α = h² v²/(2 l s) at the largest v² (the claim ``bullet-p2p-stretch``
    checks the h² v² law this reads α from). A converged solve would remove ERP = 0.2."""
    from ..engines import ENGINES  # the engine registry imports the scenarios

    dt, duration = 1e-3, 2.0
    params = PendulumParams(**{**BULLET_CALIBRATION, "p2p_inertia_ratio": inertia_ratio})
    engine = ENGINES["bullet"]
    options = engine.check_options({"coordinates": coordinates})
    values = np.full((round(duration / dt) + 1, len(_scenario().channels)), np.nan)
    with _scenario().open(engine, params, dt, options) as simulation:
        simulation.advance_block(values)
    stretch = float(np.max(np.abs(values[:, ROD_LENGTH] - params.length)))
    speed_sq = 2 * params.g * params.length * (1 - math.cos(params.theta0))
    return dt * dt * speed_sq / (2 * params.length * stretch)


def _bullet_p2p(coordinates: str):
    def model(params, rho, dt, times) -> base.Trajectory:
        alpha = bullet_correction_per_step(coordinates, params.p2p_inertia_ratio)
        return _relaxing_rod(
            params, rho, dt, times, alpha / dt, free_body=True, position_first=False
        )

    return model


MODELS = {
    "symplectic_euler": (_symplectic_euler, False),
    "velocity_verlet": (_velocity_verlet, False),
    "explicit_euler": (_explicit_euler, False),
    "rk4": (_rk4, False),
    "pymunk": (_pymunk, True),
    "bullet_maximal": (_bullet_p2p("maximal"), True),
    "bullet_floating_base": (_bullet_p2p("floating_base"), True),
}
"""Error model → (its predicted samples, whether the engine's bob is free: rod and energy
channels of its own)."""


def _rounding_scale(name: str, params: PendulumParams) -> float:
    """The size of what an observable reads, at which a step's rounding is ε."""
    if name == "period":
        return 1.0  # relative
    if name == "phase":
        return math.pi
    return 3 - 2 * math.cos(params.theta0) + params.length * params.omega0**2 / params.g


@functools.lru_cache(maxsize=4096)
def _predicted_errors(
    model: str, values: tuple, dt: float, duration: float, rho: float
) -> dict[str, float]:
    params = PendulumParams(**dict(values))
    predict, free_bob = MODELS[model]
    times = error_models.run_times(dt, duration)
    errors = error_models.read_errors(
        _scenario(),
        params,
        predict(params, rho, dt, times),
        _exact_samples(params, rho, times, free_bob=free_bob),
        lambda name: _rounding_scale(name, params),
    )
    if model == "rk4":
        errors["energy_drift"] = _rk4_energy_drift(
            params, rho, dt, times
        ) + error_models.step_rounding(times) * _rounding_scale("energy_drift", params)
    return errors


# --- bands: each a prediction from the models above (mechval.scenarios.bands) ------------

SWINGS = {"omega0": (0.0, 0.0)}
"""Swings from rest, of any amplitude."""

ROTATIONS = {"omega0": (2.5 * math.sqrt(PHYSICS["g"] / PHYSICS["length"]), 1e6)}
"""Rotations well over the top (θ̇0 at least 1.25 times the separatrix's 2√(g/l), at the
report's l and g). The separatrix itself has no phase or tension band: there the smallest
error decides whether a run falls back or goes over, which no error model can say."""

DT_MAX = 0.02
"""s: the models' range, the report's coarsest step (every band is checked there)."""

BULLET_DT_MAX = 0.01
"""s: the point-to-point model's range. Its stretch is small against l up to here; at 20 ms
the rotation's nears half the rod, where the runner flags the run as lost."""

SYMPLECTIC = {"method": "symplectic_euler"}
EXPLICIT = {"method": "explicit_euler"}
VERLET = {"method": "velocity_verlet"}

_MODEL_WORDS = {
    "symplectic_euler": (
        "the exact solution of velocity Verlet's modified equation, H + h²(V''θ̇²/12 − "
        "V'²/24), from θ̇0 + (h/2)θ̈(0), θ̇ read back less (h/2)θ̈"
    ),
    "velocity_verlet": "the exact solution of its modified equation, H + h²(V''θ̇²/12 − V'²/24)",
    "explicit_euler": (
        "the exact solution of its modified equation, y' = f − (h/2)f'f + h²(f'f'f/3 + f''(f,f)/12)"
    ),
    "rk4": (
        "the exact motion plus RK4's local error (its h⁵, h⁶, h⁷ terms) carried along it by "
        "the sensitivity ∂y(t)/∂y0; energy: the sum of each step's energy error"
    ),
    "pymunk": (
        "a rod relaxing at Chipmunk's documented λ = (1 − b^h)/h (b = 0.9⁶⁰, the error bias): "
        "ṡ = −λ s + h v²/(2r), r²θ̇ kept but for gravity's torque"
    ),
    "bullet_maximal": (
        "a rod relaxing at α/h, α measured (bullet_correction_per_step): ṡ = −(α/h) s + "
        "h v²/(2r), r²θ̇ kept but for gravity's torque"
    ),
    "bullet_floating_base": (
        "a rod relaxing at α/h, α measured (bullet_correction_per_step): ṡ = −(α/h) s + "
        "h v²/(2r), r²θ̇ kept but for gravity's torque"
    ),
}


ERROR_MODELS = error_models.ErrorModels("pendulum", _predicted_errors, _MODEL_WORDS, DT_MAX)
predicted_error = ERROR_MODELS.predicted
_band = ERROR_MODELS.band


def _scoped(observable, engine, options, model, reason, claim, **kwargs):
    """The band for swings from rest and for rotations (not the separatrix)."""
    return tuple(
        _band(observable, engine, options, model, reason, claim, params=scope, **kwargs)
        for scope in (SWINGS, ROTATIONS)
    )


SYMPLECTIC_EULER_ENGINES = (
    ("textbook", SYMPLECTIC, "symplectic Euler"),
    (
        "mujoco",
        MUJOCO_EULER,
        "MuJoCo's Euler (symplectic Euler here, claim engines-are-symplectic-euler)",
    ),
    (
        "bullet",
        REDUCED,
        "Bullet's multibody (symplectic Euler here, claim engines-are-symplectic-euler)",
    ),
)

SE_REASONS = {
    "period": (
        "{who} is velocity Verlet from a state kicked by h/2: its period is Verlet's "
        "modified Hamiltonian's from that state, second order in h ((ω0 h)²/24 short for "
        "small swings)",
        "se-period-second-order",
    ),
    "energy_drift": (
        "{who} keeps a modified energy: E is off by the bounded first-order term "
        "(h/2) θ̇ sin θ (in m g l), not a drift",
        "se-energy-bounded",
    ),
    "phase": (
        "{who}'s θ is velocity Verlet's from a start kicked by (h/2)θ̈(0): a first-order "
        "offset, which vanishes where θ̈(0) = 0 (the rotation from the bottom)",
        "se-phase-first-order",
    ),
    "tension": (
        "{who}: the force solve is exact at the state (tension_residual), so the tension's "
        "error is the state's, first order in h",
        "tension-error-is-the-trajectory",
    ),
}

BANDS = (
    *(
        band
        for engine, options, who in SYMPLECTIC_EULER_ENGINES
        for observable, (reason, claim) in SE_REASONS.items()
        if not (observable == "tension" and engine == "textbook")
        for band in (
            _scoped(observable, engine, options, "symplectic_euler", reason.format(who=who), claim)
            if observable in ("phase", "tension")
            else (
                _band(
                    observable, engine, options, "symplectic_euler", reason.format(who=who), claim
                ),
            )
        )
    ),
    _band(
        "period",
        "textbook",
        VERLET,
        "velocity_verlet",
        "velocity Verlet is the exact flow of its modified Hamiltonian to h²: period error "
        "second order in h",
        "verlet-period-second-order",
    ),
    _band(
        "energy_drift",
        "textbook",
        VERLET,
        "velocity_verlet",
        "velocity Verlet keeps its modified Hamiltonian: E is off by the bounded h² term, "
        "not a drift",
        "verlet-energy-second-order",
    ),
    *_scoped(
        "phase",
        "textbook",
        VERLET,
        "velocity_verlet",
        "velocity Verlet: θ is its modified flow's, second order in h",
        "verlet-period-second-order",
    ),
    _band(
        "period",
        "textbook",
        EXPLICIT,
        "explicit_euler",
        "explicit Euler is the flow of y' = f − (h/2)f'f + …, which pumps energy in: the swing "
        "grows and its period with it, first order in h",
        "explicit-euler-energy-grows",
    ),
    _band(
        "energy_drift",
        "textbook",
        EXPLICIT,
        "explicit_euler",
        "explicit Euler's energy grows (by about (ω h)² a step in the linear limit), first "
        "order in h over a fixed time",
        "explicit-euler-energy-grows",
    ),
    *_scoped(
        "phase",
        "textbook",
        EXPLICIT,
        "explicit_euler",
        "explicit Euler: the growing swing's period error accumulates in θ",
        "explicit-euler-energy-grows",
    ),
    *(
        band
        for engine, options, who in (
            ("textbook", RK4, "RK4"),
            ("mujoco", MUJOCO_RK4, "MuJoCo's RK4 (the classical step on the hinge)"),
        )
        for band in (
            _band(
                "period",
                engine,
                options,
                "rk4",
                f"{who}: fourth order in h, its local error O(h⁵) carried along the motion",
                "rk4-period-fourth-order",
            ),
            _band(
                "energy_drift",
                engine,
                options,
                "rk4",
                f"{who}: each step changes E by O(h⁵) (the linear part's O(h⁶)), summed",
                "rk4-period-fourth-order",
            ),
            *_scoped(
                "phase",
                engine,
                options,
                "rk4",
                f"{who}: θ's error is the local error carried along the motion, fourth order",
                "rk4-period-fourth-order",
            ),
        )
    ),
    *_scoped(
        "tension",
        "mujoco",
        MUJOCO_RK4,
        "rk4",
        "MuJoCo's RK4: the force solve is exact at the state, so the tension's error is the "
        "state's, fourth order",
        "tension-error-is-the-trajectory",
    ),
    *(
        _band(
            "period",
            "pymunk",
            {},
            "pymunk",
            "pymunk's pin joint lets the rod stretch (s ≈ h v²/(2 l λ)) and the stretch's lag "
            "behind v² costs energy: the period is longer by the stretch, shorter by the loss "
            "where the swing is nonlinear, first order in h",
            "pymunk-stretch-first-order",
        ),
        _band(
            "energy_drift",
            "pymunk",
            {},
            "pymunk",
            "pymunk's pin joint loses energy over the lag of the rod's stretch behind v², "
            "first order in h",
            "pymunk-loss-first-order",
        ),
        *_scoped(
            "phase",
            "pymunk",
            {},
            "pymunk",
            "pymunk: the stretch's and the loss's period errors accumulate in θ",
            "pymunk-loss-first-order",
        ),
        *_scoped(
            "tension",
            "pymunk",
            {},
            "pymunk",
            "pymunk: the impulse is the state's m(v²/r + g cos θ) plus the correction's m λ ṡ, "
            "and the state carries the stretch's and the loss's errors",
            "pymunk-loss-first-order",
        ),
        _band(
            "constraint_violation",
            "pymunk",
            {},
            "pymunk",
            "pymunk's pin joint corrects the rod's stretch at its error bias's rate λ while "
            "the bob drifts out by (v h)²/(2l) a step: s ≈ h v²/(2 l λ), first order in h",
            "pymunk-stretch-is-the-drift",
        ),
    ),
    *(
        band
        for coordinates, model in (
            ("maximal", "bullet_maximal"),
            ("floating_base", "bullet_floating_base"),
        )
        for band in (
            _band(
                "constraint_violation",
                "bullet",
                {"coordinates": coordinates, "solver_iterations": 50},
                model,
                "Bullet's point-to-point rows remove a share α of the rod's stretch each step "
                "(measured at its default 50 iterations, which the solve uses up: far below "
                "ERP, claims bullet-p2p-iteration-cap-*) while the bob drifts out by (v h)²/(2l): "
                "s ≈ h² v²/(2 l α), second order in h; up to 10 ms (past it the rotation's "
                "stretch nears half the rod, where a run is lost)",
                "bullet-p2p-stretch",
                safety=3.0,
                dt_max=BULLET_DT_MAX,
            ),
            _band(
                "energy_drift",
                "bullet",
                {"coordinates": coordinates, "solver_iterations": 50},
                model,
                "Bullet's point-to-point body loses energy over the lag of the rod's stretch "
                "behind v², the stretch relaxing at α/h (α measured at the default 50 "
                "iterations); up to 10 ms",
                "bullet-p2p-stretch",
                safety=3.0,
                dt_max=BULLET_DT_MAX,
            ),
        )
    ),
)
"""No band for the reduced models' tension_residual and constraint_violation: they are
rounding (one reading of the force and of the rod, a few ulps: claim hinge-is-exact), and a
band at rounding cannot be certified by a reference rounded at the same size.

Bullet's point-to-point bodies have no period, phase or tension band: their solve leaves
errors the relaxation model does not hold (a tension transient of up to half the weight in
the first steps, from the rows' cold start; a period shift at small swings) and that depend
on the bob's inertia ratio, which is no physics (the finding of its nuisance claims). The
report shows those numbers unbanded."""


# --- claims: each cause and scaling the bands, notes and captions state, with its check --

CLAIM_SWING = {"theta0": 1.0, "omega0": 0.0}
"""The claims' swing: the report's oscillation case."""

CLAIM_ROTATION = {"theta0": 0.0, "omega0": 10.0}
"""The claims' rotation: the report's."""

CLAIM_DTS = (4e-3, 2e-3)
"""The claims' dt pair for a scaling in dt (a factor 2)."""

FINE_DTS = (2e-3, 1e-3)
"""The finer pair: pymunk's and Bullet's free bobs (their stretch), explicit Euler's growth."""


def _setup(engine, options=None, dt=CLAIM_DTS[0], duration=5.0, case=CLAIM_SWING) -> Setup:
    return Setup(engine, dt, duration, dict(case), dict(options or {}))


def _small_swing_period(records):
    """Symplectic Euler's small-swing period is short by (ω0 h)²/24 (the linear map's
    (2/h) asin(ω0 h/2)): the signed relative error over −(ω0 h)²/24 within 3 % of 1."""
    (record,) = records
    p, h = record.spec.validated_params(), record.spec.dt
    comparison = record.observables["period"]
    signed = (comparison.measured - comparison.reference) / comparison.reference
    ratio = signed / (-((math.sqrt(p.g / p.length) * h) ** 2) / 24)
    evidence = f"signed period error {signed:.4g}; over −(ω0 h)²/24: {ratio:.4f}"
    return abs(ratio - 1) <= 0.03, evidence


def _same_update(method: str):
    """A judge: the engine's θ samples are the textbook ``method``'s on θ̈ = −(g/l) sin θ
    (integrated here, a few lines) to 1e-11 rad: the same update."""

    def judge(records):
        (record,) = records
        p, h = record.spec.validated_params(), record.spec.dt
        w2 = p.g / (p.length * (1 + record.model_info.get("inertia_ratio", 0.0)))
        theta = record.trajectory["theta"]
        q, v = p.theta0, p.omega0
        ours = np.empty_like(theta)
        for k in range(len(theta)):
            ours[k] = q
            if method == "symplectic_euler":
                v += -h * w2 * math.sin(q)
                q += h * v
            else:  # classical RK4
                k1q, k1v = v, -w2 * math.sin(q)
                k2q, k2v = v + h / 2 * k1v, -w2 * math.sin(q + h / 2 * k1q)
                k3q, k3v = v + h / 2 * k2v, -w2 * math.sin(q + h / 2 * k2q)
                k4q, k4v = v + h * k3v, -w2 * math.sin(q + h * k3q)
                q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
                v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        difference = float(np.max(np.abs(ours - theta)))
        return difference <= 1e-11, f"largest |θ − θ_{method}| = {difference:.3g} rad"

    return judge


def _energy_grows(records):
    """Explicit Euler: E at the end above E0 in every run, the gain halving with dt (ratio
    of the two gains 2 ± 0.3: first order)."""
    gains = []
    for record in records:
        p = record.spec.validated_params()
        theta, rate = record.trajectory["theta"], record.trajectory["theta_dot"]
        energy = exact.energy(theta, rate, p.length, p.g)
        gains.append(float(energy[-1] - energy[0]))
    ratio = gains[0] / gains[1]
    holds = all(gain > 0 for gain in gains) and abs(ratio - 2) <= 0.3
    return holds, f"E(end) − E0 = {', '.join(f'{g:.4g}' for g in gains)} m g l; ratio {ratio:.3f}"


def _pymunk_drift(records):
    """pymunk's largest stretch over the drift it balances, h v²_max/(2 l λ), λ = (1 − b^h)/h
    with b the error bias: within [0.7, 1.05] (below 1 by the stretch's lag behind v²)."""
    (record,) = records
    p, h = record.spec.validated_params(), record.spec.dt
    rate = (1.0 - PYMUNK_ERROR_BIAS**h) / h
    speed_sq = 2 * p.g * p.length * (1 - math.cos(p.theta0)) + (p.length * p.omega0) ** 2
    drift = h * speed_sq / (2 * p.length * rate)
    ratio = record.observables["constraint_violation"].measured / drift
    return 0.7 <= ratio <= 1.05, (
        f"largest stretch {record.observables['constraint_violation'].measured:.4g} m; "
        f"h v²/(2 l λ) = {drift:.4g} m (λ = {rate:.4g}/s); ratio {ratio:.3f}"
    )


def _bullet_correction(records):
    """Bullet's point-to-point share of the stretch removed per step, α = h² v²/(2 l s), well
    below the ERP (0.2) a converged solve would remove: α < ERP/4."""
    (record,) = records
    p, h = record.spec.validated_params(), record.spec.dt
    speed_sq = 2 * p.g * p.length * (1 - math.cos(p.theta0))
    stretch = record.observables["constraint_violation"].measured
    alpha = h * h * speed_sq / (2 * p.length * stretch)
    erp = record.spec.options.get("erp", 0.2)
    return alpha < erp / 4, f"α = {alpha:.4g} per step against ERP {erp:g}"


def _force_is_exact(records):
    """In reduced coordinates the force solve and the rod are exact: tension_residual and
    constraint_violation at most 1e-13, while the tension's error is the trajectory's, over
    1e6 times its residual."""
    (record,) = records
    o = record.observables
    residual, rod = o["tension_residual"].measured, o["constraint_violation"].measured
    tension = o["tension"].measured
    holds = residual <= 1e-13 and rod <= 1e-13 and tension > 1e6 * residual
    return holds, (
        f"tension_residual {residual:.3g} m g, constraint_violation {rod:.3g} m, tension error "
        f"{tension:.3g} m g"
    )


CLAIMS = (
    dt_order(
        "se-period-second-order",
        "symplectic Euler's period error is second order in dt",
        _setup("textbook", SYMPLECTIC, duration=10.0),
        CLAIM_DTS,
        "period",
        2,
    ),
    Claim(
        "se-period-small-swing",
        "for small swings symplectic Euler's period is short by (ω0 h)²/24",
        _setup("textbook", SYMPLECTIC, dt=2e-3, duration=10.0, case={"theta0": 0.1}),
        judge=_small_swing_period,
    ),
    Claim(
        "se-period-flat-in-amplitude",
        "symplectic Euler's period error stays near its small-swing (ω0 h)²/24 up to the top",
        _setup("textbook", SYMPLECTIC, dt=2e-3, duration=20.0, case={"theta0": 0.1}),
        Vary("param:theta0", (0.1, 3.0)),
        "period",
        Ratio(0.5, 2.0),
    ),
    Claim(
        "se-energy-bounded",
        "symplectic Euler's energy error is bounded, not secular",
        _setup("textbook", SYMPLECTIC, dt=2e-3),
        Vary("duration", (5.0, 20.0)),
        "energy_drift",
        Unchanged(0.05),
    ),
    dt_order(
        "se-energy-first-order",
        "symplectic Euler's energy error is first order in dt",
        _setup("textbook", SYMPLECTIC),
        CLAIM_DTS,
        "energy_drift",
        1,
    ),
    dt_order(
        "se-phase-first-order",
        "symplectic Euler's phase at a fixed time is first order in dt from rest",
        _setup("textbook", SYMPLECTIC, duration=10.0),
        CLAIM_DTS,
        "phase",
        1,
    ),
    dt_order(
        "se-rotation-phase-second-order",
        "symplectic Euler's phase converges at order 2 in the rotation from the bottom, where "
        "θ̈(0) = 0",
        _setup("textbook", SYMPLECTIC, duration=10.0, case=CLAIM_ROTATION),
        CLAIM_DTS,
        "phase",
        2,
    ),
    *(
        Claim(
            name,
            text,
            _setup(engine, options, dt=1e-3, duration=2.0),
            judge=_same_update(method),
            keep_trajectory=True,
        )
        for name, text, engine, options, method in (
            (
                "engines-are-symplectic-euler",
                "MuJoCo's Euler is symplectic Euler on the hinge, to rounding",
                "mujoco",
                MUJOCO_EULER,
                "symplectic_euler",
            ),
            (
                "engines-are-symplectic-euler-bullet",
                "Bullet's multibody revolute joint is symplectic Euler, to rounding",
                "bullet",
                REDUCED,
                "symplectic_euler",
            ),
            (
                "mujoco-rk4-is-rk4",
                "MuJoCo's RK4 is the classical RK4 step on the hinge, to rounding",
                "mujoco",
                MUJOCO_RK4,
                "rk4",
            ),
        )
    ),
    dt_order(
        "verlet-period-second-order",
        "velocity Verlet's period error is second order in dt",
        _setup("textbook", VERLET, duration=10.0),
        CLAIM_DTS,
        "period",
        2,
    ),
    dt_order(
        "verlet-energy-second-order",
        "velocity Verlet's energy error is second order in dt",
        _setup("textbook", VERLET),
        CLAIM_DTS,
        "energy_drift",
        2,
    ),
    dt_order(
        "rk4-period-fourth-order",
        "RK4's period error is fourth order in dt",
        _setup("textbook", RK4, dt=0.02, duration=10.0),
        (0.02, 0.01),
        "period",
        4,
    ),
    Claim(
        "explicit-euler-energy-grows",
        "explicit Euler's energy grows over the run, by an amount first order in dt",
        _setup("textbook", EXPLICIT, dt=2e-3),
        Vary("dt", FINE_DTS),
        judge=_energy_grows,
        keep_trajectory=True,
    ),
    dt_order(
        "pymunk-stretch-first-order",
        "pymunk's rod stretch is first order in dt",
        _setup("pymunk", dt=2e-3),
        FINE_DTS,
        "constraint_violation",
        1,
    ),
    Claim(
        "pymunk-stretch-is-the-drift",
        "pymunk's pin joint stretches the rod by h v²/(2 l λ), λ its error bias's rate",
        _setup("pymunk", dt=1e-3),
        judge=_pymunk_drift,
    ),
    dt_order(
        "pymunk-loss-first-order",
        "pymunk's energy loss is first order in dt",
        _setup("pymunk", dt=2e-3),
        FINE_DTS,
        "energy_drift",
        1,
    ),
    Claim(
        "pymunk-period-grows-near-top",
        "pymunk's period error grows towards the top, where the period depends steeply on the "
        "energy it loses",
        _setup("pymunk", dt=1e-3, duration=10.0),
        Vary("param:theta0", (1.0, 3.0)),
        "period",
        Ratio(100.0, 1e4),
    ),
    dt_order(
        "bullet-p2p-stretch",
        "Bullet's point-to-point rod stretch is second order in dt",
        _setup("bullet", {"coordinates": "maximal"}, dt=2e-3),
        FINE_DTS,
        "constraint_violation",
        2,
    ),
    dt_order(
        "bullet-p2p-stretch-floating-base",
        "Bullet's floating-base point-to-point rod stretch is second order in dt",
        _setup("bullet", {"coordinates": "floating_base"}, dt=2e-3),
        FINE_DTS,
        "constraint_violation",
        2,
    ),
    *(
        Claim(
            f"bullet-p2p-iteration-cap-{observable.replace('_', '-')}",
            f"Bullet's point-to-point solve is cut short by its 50 iterations: at 500 the "
            f"{what} falls over 5-fold, so these errors are the "
            f"iteration cap's, the default a user gets",
            _setup("bullet", {"coordinates": "maximal"}, dt=1e-3),
            Vary("option:solver_iterations", (50, 500)),
            observable,
            Ratio(0.0, 0.2),
        )
        for observable, what in (
            ("period", "period error"),
            ("constraint_violation", "rod's stretch"),
        )
    ),
    Claim(
        "bullet-p2p-correction-below-erp",
        "Bullet's point-to-point solve removes far less of the stretch per step than its ERP "
        "(its iterations run out: bullet-p2p-iteration-cap-*)",
        _setup("bullet", {"coordinates": "maximal"}, dt=1e-3, duration=2.0),
        judge=_bullet_correction,
    ),
    Claim(
        "compound-reference",
        "the compound reference absorbs the bob's own inertia: MuJoCo's RK4 period error stays "
        "RK4's with ρ = 1e-2",
        _setup("mujoco", MUJOCO_RK4, dt=2e-3, duration=10.0),
        Vary("param:bob_inertia_ratio", (rod.POINT_INERTIA_RATIO, 1e-2)),
        "period",
        Between(0.0, 1e-10),
    ),
    Claim(
        "hinge-is-exact",
        "MuJoCo's hinge keeps the rod and its force sensor reads the state's exact tension: the "
        "tension's error is the trajectory's",
        _setup("mujoco", MUJOCO_EULER, dt=1e-3),
        judge=_force_is_exact,
    ),
    dt_order(
        "tension-error-is-the-trajectory",
        "in reduced coordinates the tension's error is the trajectory's, first order in dt for "
        "MuJoCo's Euler",
        _setup("mujoco", MUJOCO_EULER),
        CLAIM_DTS,
        "tension",
        1,
    ),
)

NUISANCES = (
    rod.bob_inertia_nuisance(
        "the reduced models' bob has to be a body with some inertia; it turns with the rod "
        "and the reference is the compound pendulum of the model's own ρ",
        engines=("mujoco", "bullet", "pymunk"),
        observables=("period", "energy_drift"),
        dt=2e-3,
        duration=5.0,
        case=CLAIM_SWING,
    ),
    Nuisance(
        "p2p_inertia_ratio",
        "Bullet's free bob on the point-to-point constraint needs a body inertia that is not "
        "tiny; the reference is the compound pendulum of the model's own ρ",
        engines=("bullet",),
        observables=("period", "energy_drift", "constraint_violation"),
        low=1e-4,
        high=1e-1,
        dt=1e-3,
        duration=5.0,
        case=CLAIM_SWING,
        options={"bullet": {"coordinates": "maximal"}},
        finding=(
            "Bullet's point-to-point errors depend on the bob's inertia ratio ρ, which is no "
            "physics: the three constraint rows couple the bob's turning (lever l, inertia "
            "ρ m l²) to its travel, and the solve leaves more of the stretch the smaller ρ"
        ),
    ),
)


TENSION_READING = {
    "kind": base.Kind.DEVIATION,
    "requires": ("tension",),
    "reference_bound": base.curve_bound(_tension_scale),
}
"""What the two tension observables share: a deviation of the tension channel, rounded at
the size of the largest T/(m g)."""


class Pendulum(base.Scenario):
    """The simple pendulum in its three regimes: oscillation, rotation, separatrix."""

    name = "pendulum"
    bands = BANDS
    claims = CLAIMS
    nuisances = NUISANCES
    version = "3"
    summary = "point mass on a massless rod; exact period from K(k), all three regimes (§6)"
    params_type = PendulumParams
    default_duration = 20.0
    builders = BUILDERS
    # θ0 = 1 and l = 1 by default: row 0's θ and rod length would be equal.
    conformance_params = {"theta0": 0.5, "omega0": 0.25}
    channels = CHANNELS
    observables = (
        base.ObservableSpec(
            "period",
            "s",
            "period of the oscillation (or of one turn) from interpolated crossings over "
            "all whole periods of the run; not defined on the separatrix",
            _period,
            requires=("theta", "theta_dot"),
            # Measured noise of the period at the smallest errors is ~2e-14 s (RK4 at
            # dt = 5e-4: ~2e4 steps of rounding, and the crossings' Hermite extraction is
            # exact to 1e-14 s on exact samples, tests): 5e-14 s keeps the points still
            # falling as h⁴ (5e-13 dropped them) and leaves out the noise.
            convergence_floor=5e-14,
            # A period off by a percent is not yet where the leading error term dominates.
            saturation=0.01,
        ),
        base.ObservableSpec(
            "energy_drift",
            "1",
            "max |E(t) − E0| / (m g l): E from the free bob's own state where the model has "
            "one, from θ and θ̇ (compound bob included) in reduced coordinates",
            _energy_drift,
            kind=base.Kind.DEVIATION,
            # E/(m g l) is evaluated in floats at the size of the largest energy.
            reference_bound=base.curve_bound(_tension_scale),
        ),
        base.ObservableSpec(
            "tension",
            "1",
            "max |T(t) − T_exact(t)| / (m g), T_exact the exact solution's tension at the "
            "same time: the force as a user reads it, the trajectory's error included",
            _tension,
            **TENSION_READING,
        ),
        base.ObservableSpec(
            "tension_residual",
            "1",
            "max |T − m(l θ̇² + g cos θ)| / (m g) at the engine's own state: the constraint "
            "force solve alone, without the trajectory's error",
            _tension_residual,
            **TENSION_READING,
        ),
        base.ObservableSpec(
            "constraint_violation",
            "m",
            "max |r − l| of the distance pivot–bob",
            _constraint_violation,
            kind=base.Kind.DEVIATION,
            requires=("rod_length",),
        ),
        base.ObservableSpec(
            "phase",
            "rad",
            "θ at the final time; the error is |θ − θ_exact| wrapped to [0, π]",
            _phase,
            kind=base.Kind.ANGLE,
            requires=("theta",),
            # N·ε ≈ 4e-12 rad of accumulated rounding over ~2e4 steps, rounded up.
            convergence_floor=5e-12,
            # Past 1 rad the wrapped error no longer grows with dt: out of the asymptotic range.
            convergence_ceiling=1.0,
            # A wrapped phase error of a sizeable fraction of a radian saturates.
            saturation=0.3,
        ),
    )

    def motion(self, params: PendulumParams, inertia_ratio: float = 0.0) -> exact.PendulumMotion:
        """The exact motion of ``params`` for a bob of inertia ratio ρ = I/(m l²)."""
        return motion(params, inertia_ratio)

    def reference(self, params: PendulumParams, model_info: Mapping[str, float]):
        return motion(params, model_info.get("inertia_ratio", 0.0))

    def initial_channels(self, params: PendulumParams) -> Mapping[str, float]:
        return {"theta": params.theta0, "theta_dot": params.omega0, "rod_length": params.length}

    def energy(self, params: PendulumParams, trajectory: base.Trajectory) -> np.ndarray:
        """The engine's own energy where it has a free bob, else E from θ and θ̇."""
        if trajectory.has("energy"):
            return trajectory["energy"]
        rho = trajectory.model_info.get("inertia_ratio", 0.0)
        e = exact.energy(trajectory["theta"], trajectory["theta_dot"], params.length, params.g, rho)
        return self.energy_scale(params) * np.asarray(e)

    def energy_scale(self, params: PendulumParams) -> float:
        return params.mass * params.g * params.length

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: 8 amplitudes from 0.1 to 3.1 rad, the rotation and the separatrix at
        dt = 1 ms, and dt from 0.02 to 0.001 s for θ0 = 1 and the rotation, 20 s each.
        Quick: 3 amplitudes, dt from 0.02 to 0.005 s, 5 s each."""
        if quick:
            amplitudes: tuple[float, ...] = (0.5, 1.0, 2.0)
            dts: tuple[float, ...] = (0.02, 0.01, 0.005)
            duration = 5.0
        else:
            amplitudes = (0.1, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.1)
            dts = (0.02, 0.01, 0.005, 0.002, 0.001)
            duration = 20.0
        return ReportPlan(
            option_sets=OPTION_SETS,
            dt=min(dts),
            duration=duration,
            cases=(oscillation(1.0), ROTATION, SEPARATRIX),
            figure_case=oscillation(2.0),
            sweeps=(
                Sweep(
                    "period",
                    "theta0",
                    amplitudes,
                    title="Period against amplitude",
                    caption=(
                        "The pendulum's period grows with amplitude, from 2π√(l/g) at small "
                        "swings to infinity at θ0 = π (the separatrix), as 4√(l/g) "
                        "K(sin²(θ0/2)). At this scale every option set's periods lie on the "
                        "exact curve; the error panel shows what the top cannot. Near the top "
                        "the period depends ever more steeply on the energy, so an engine that "
                        "loses energy (pymunk: claim pymunk-period-grows-near-top) or gains it "
                        "(explicit Euler) has its period error grow towards θ0 = π, while "
                        "symplectic Euler's stays near its small-swing (ω0 h)²/24 "
                        "(se-period-small-swing, se-period-flat-in-amplitude)."
                    ),
                    base={**PHYSICS, "omega0": 0.0},
                    exact=_period_of,
                ),
            ),
            time_series=(
                TimeSeries(
                    "tension",
                    "Rod tension over time",
                    (
                        "The rod's tension is the constraint force that keeps the bob on its "
                        "circle, T = m(l θ̇² + g cos θ). The exact solution's tension (grey) "
                        "differs from an engine's by the trajectory's error as well as the "
                        "force solve's; the tension_residual observable isolates the force "
                        "solve, which in reduced coordinates is exact to rounding (claims "
                        "hinge-is-exact, tension-error-is-the-trajectory)."
                    ),
                    exact=_exact_tension,
                ),
            ),
            dts=dts,
            convergence_cases=(oscillation(1.0), ROTATION),
            notes=(
                "Where a model's bob turns with the rod (MuJoCo's and Bullet's bodies), its "
                "own moment of inertia I makes it a compound pendulum of equivalent length "
                "l(1 + ρ), ρ = I/(m l²), whose period is longer by √(1 + ρ). The reference of "
                "every run uses the model's own ρ exactly, so this shift is not counted as an "
                "error (claim compound-reference); ρ is a declared nuisance.",
                "Symplectic (semi-implicit) Euler, which MuJoCo's Euler and Bullet's "
                "multibody integrator are for this undamped system to rounding (claims "
                "engines-are-symplectic-euler, -bullet), is velocity Verlet from a state "
                "kicked by (h/2)θ̈(0), read kicked back: its period converges at order 2 "
                "(se-period-second-order) while its phase at a fixed time converges at order "
                "1, the size of that kick (se-phase-first-order). The rotation starts at "
                "θ0 = 0, where θ̈(0) = 0: the kick vanishes and its phase converges at order "
                "2 as well (se-rotation-phase-second-order).",
                "Every band is a prediction from the method's or the engine's theory, read by "
                "the observable's own estimator: the exact solution of the method's modified "
                "equation (symplectic Euler, velocity Verlet, explicit Euler), RK4's local "
                "error carried along the exact motion, and for the free bobs the rod's "
                "stretch relaxing under the constraint's correction. pymunk's pin joint "
                "corrects the stretch at the rate its error bias documents while the bob "
                "drifts out by (v h)²/(2l) a step (pymunk-stretch-is-the-drift); the lag of "
                "the stretch behind v² is its energy loss (pymunk-loss-first-order). "
                "Bullet's point-to-point rows remove a measured share α of the stretch a "
                "step, far below its ERP (bullet-p2p-correction-below-erp): the stretch is "
                "second order in h (bullet-p2p-stretch), and Bullet's errors depend on the "
                "bob's inertia ratio, a modelling choice (the p2p_inertia_ratio finding).",
            ),
        )

    state_violation_reason = (
        f"the rod is stretched or compressed by more than {ROD_STRETCH_LIMIT:.0%} of its length"
    )

    def state_violation(
        self, params: PendulumParams, trajectory: base.Trajectory
    ) -> np.ndarray | None:
        """Rows whose pivot–bob distance is off by more than ROD_STRETCH_LIMIT · l."""
        if not trajectory.has("rod_length"):
            return None  # the textbook ODE has no rod: θ alone cannot leave the circle
        return np.abs(trajectory["rod_length"] - params.length) > ROD_STRETCH_LIMIT * params.length
