"""The simple pendulum: a point mass on a massless rod (PHYSICS.md §6).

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

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from mechval.analytic import pendulum as exact
from mechval.engines.base import stacked
from mechval.engines.bullet_engine import BulletModel, free_multibody, set_inertia
from mechval.engines.mujoco_engine import MujocoModel, point_mass_inertia
from mechval.engines.pymunk_engine import PymunkModel, signed_force
from mechval.engines.textbook import METHODS, SecondOrderODE
from mechval.scenarios import measure
from mechval.scenarios.bands import (
    EXPLICIT,
    FLOATING,
    MAXIMAL,
    MS,
    MUJOCO_EULER,
    MUJOCO_RK4,
    REDUCED,
    RK4,
    VERLET,
    Band,
    same_method,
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
    curve_bound,
    param,
)
from mechval.scenarios.plan import Case, ReportPlan, Sweep, TimeSeries

# ρ = I/(m l²) of the bob's own inertia in each model. MuJoCo and Bullet's
# multibody take a point mass as near as MuJoCo allows (point_mass_inertia): at
# ρ ~ 1e-15 the bob stays on the point mass's separatrix to within the rounding of
# the initial conditions (ρ = 1e-9 had lifted it into a rotation). Bullet's
# point-to-point constraint needs a body inertia that is not tiny, so there the
# compound reference matters.
POINT_INERTIA_RATIO = 1e-15
# The smaller ρ, the worse conditioned Bullet's three p2p rows (lever l against
# inertia I) and the slower its PGS solve converges: at θ0 = 1, dt = 1 ms, default
# profile, ρ = 1e-3 / 1e-2 / 1e-1 gave tension residual 0.48 / 0.16 / 0.018 m g at
# the first step and period error 4.1e-4 / 2.9e-5 / 9.3e-6. 1e-3 keeps the bob close
# to a point mass (its √(1+ρ) period shift is in the reference either way).
BULLET_MAXIMAL_INERTIA_RATIO = 1e-3

THETA, THETA_DOT, TENSION, ROD_LENGTH, ENERGY = range(5)

ROD_STRETCH_LIMIT = 0.5
"""|r − l| beyond this fraction of l means the model is no longer a pendulum, whatever its
energy says: pymunk at dt = 5 s keeps a bounded energy on a 205 m rod (l = 1 m). Solvers that
still hold the rod stay below it in the rotation (pymunk: 0.11 l at dt = 0.02 s; Bullet's
point-to-point bodies, floating_base and maximal: up to 0.40 l at dt = 0.01 s); Bullet's
point-to-point at dt = 0.02 s passes it (0.94 l, its period 260% off) and is flagged."""


@dataclass(frozen=True)
class PendulumParams(ScenarioParams):
    """Parameters of the pendulum; every one a finite number."""

    length: float = param(1.0, "m", "rod length l, pivot to the bob (> 0)")
    mass: float = param(1.0, "kg", "bob mass m (> 0)")
    g: float = param(9.81, "m/s²", "gravitational acceleration (> 0)")
    theta0: float = param(1.0, "rad", "initial angle from the downward vertical")
    omega0: float = param(0.0, "rad/s", "initial angular velocity θ̇(0)")

    def __post_init__(self):
        for name in ("length", "mass", "g"):
            self.require_positive(name, getattr(self, name))
        if exact.is_upright_at_rest(self.theta0, self.omega0):
            raise ValueError(
                f"parameter theta0 = {self.theta0!r} with omega0 = 0 is the unstable upright "
                "equilibrium, which has no period (choose |theta0| < pi or omega0 != 0)"
            )


def _point_inertia(params: PendulumParams) -> float:
    """The bob's own moment of inertia in the reduced-coordinate models, kg m²."""
    return point_mass_inertia(POINT_INERTIA_RATIO * params.mass * params.length**2)


# --- MuJoCo: a hinge about −y, the mass at the rod's end -------------------------


def build_mujoco(params: PendulumParams, options) -> MujocoModel:
    """A hinge with the bob's mass at (0, 0, −l); force and position sensors at the bob."""
    l, m = params.length, params.mass
    inertia = _point_inertia(params)
    xml = f"""
<mujoco model="pendulum">
  <option gravity="0 0 {-params.g!r}"/>
  <worldbody>
    <body name="rod">
      <joint name="hinge" type="hinge" axis="0 -1 0"/>
      <inertial pos="0 0 {-l!r}" mass="{m!r}" diaginertia="{inertia!r} {inertia!r} {inertia!r}"/>
      <site name="bob" pos="0 0 {-l!r}"/>
    </body>
  </worldbody>
  <sensor>
    <force name="rod_force" site="bob"/>
    <framepos name="bob_position" objtype="site" objname="bob"/>
  </sensor>
</mujoco>"""

    def initialise(model, data):
        data.qpos[0] = params.theta0
        data.qvel[0] = params.omega0

    def read_rollout(model, states, sensordata, values):
        # Full-physics state: [time, qpos, qvel, ...]; sensors: force (3), position (3).
        values[:, THETA] = states[:, 1]
        values[:, THETA_DOT] = states[:, 2]
        values[:, TENSION] = sensordata[:, 2]
        x, y, z = sensordata[:, 3], sensordata[:, 4], sensordata[:, 5]
        values[:, ROD_LENGTH] = np.sqrt(x * x + y * y + z * z)

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
        model_info={"inertia_ratio": inertia / (m * l * l)},
    )


# --- Bullet: a multibody revolute link, or a free body on a point-to-point joint ---


def build_bullet(p, client, params: PendulumParams, options) -> BulletModel:
    """The pendulum in Bullet, in the coordinates chosen by ``options["coordinates"]``."""
    p.setGravity(0, 0, -params.g, physicsClientId=client)
    if options["coordinates"] == "reduced":
        return _bullet_multibody(p, client, params)
    return _bullet_point_to_point(p, client, params, maximal=options["coordinates"] == "maximal")


def _bullet_multibody(p, client, params: PendulumParams) -> BulletModel:
    l, m = params.length, params.mass
    inertia = _point_inertia(params)
    body = p.createMultiBody(
        baseMass=0,
        basePosition=[0, 0, 0],
        linkMasses=[m],
        linkCollisionShapeIndices=[-1],
        linkVisualShapeIndices=[-1],
        linkPositions=[[0, 0, 0]],
        linkOrientations=[[0, 0, 0, 1]],
        linkInertialFramePositions=[[0, 0, -l]],
        linkInertialFrameOrientations=[[0, 0, 0, 1]],
        linkParentIndices=[0],
        linkJointTypes=[p.JOINT_REVOLUTE],
        linkJointAxis=[[0, -1, 0]],
        physicsClientId=client,
    )
    free_multibody(p, client, body)
    set_inertia(p, client, body, 0, m, [inertia] * 3)
    p.enableJointForceTorqueSensor(body, 0, True, physicsClientId=client)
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
        # Joint reaction in the link frame, which turns with the rod: +z is bob → pivot.
        values[:, TENSION] = [joint[2][2] for joint in force_samples]

    return BulletModel(
        sample, sample_forces, derive, model_info={"inertia_ratio": inertia / (m * l * l)}
    )


def _bullet_point_to_point(p, client, params: PendulumParams, *, maximal: bool) -> BulletModel:
    """A free bob held at the pivot by a point-to-point constraint: a floating-base
    multibody (multibody constraint) or pybullet's maximal-coordinate rigid body."""
    l, m, g, theta0, omega0 = params.length, params.mass, params.g, params.theta0, params.omega0
    inertia = BULLET_MAXIMAL_INERTIA_RATIO * m * l * l
    flag = {"useMaximalCoordinates": 1} if maximal else {}
    anchor = p.createMultiBody(baseMass=0, basePosition=[0, 0, 0], physicsClientId=client, **flag)
    position = [l * math.sin(theta0), 0.0, -l * math.cos(theta0)]
    bob = p.createMultiBody(baseMass=m, basePosition=position, physicsClientId=client, **flag)
    free_multibody(p, client, bob)
    set_inertia(p, client, bob, -1, m, [inertia] * 3)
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
        model_info={"inertia_ratio": BULLET_MAXIMAL_INERTIA_RATIO},
    )


# --- pymunk: a pin joint from the static body to the bob's centre ------------------


def build_pymunk(pymunk, space, params: PendulumParams, options) -> PymunkModel:
    """A pin joint to the bob's centre of mass, so the bob's rotation is decoupled."""
    l, m, theta0, omega0, g = params.length, params.mass, params.theta0, params.omega0, params.g
    space.gravity = (0.0, -g)
    bob = pymunk.Body(m, _point_inertia(params))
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


# --- observables -------------------------------------------------------------------

NO_ROD = "no rod in this model (the textbook ODE is in θ alone)"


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


def _period(run: Measurement) -> Comparison:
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
        return Comparison.unavailable("undefined on the separatrix: θ → π only as t → ∞")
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
        return Comparison.unavailable("fewer than two crossings in the run")
    return measure.relative(period, reference.period, note="; ".join(notes))


def _energy_drift(run: Measurement) -> Comparison:
    scenario, params = run.scenario, run.params
    drift = measure.largest_drift(
        scenario.energy(params, run.trajectory) / scenario.energy_scale(params),
        run.reference.energy,
        1.0,
    )
    return Comparison.of(drift, 0.0, kind=Kind.DEVIATION)


def _tension_over_weight(run: Measurement) -> np.ndarray:
    return run.trajectory["tension"] / (run.params.mass * run.params.g)


def _tension(run: Measurement) -> Comparison:
    times = run.trajectory.times
    exact_tension = run.reference.tension_over_weight(times)
    return measure.deviation(times, np.abs(_tension_over_weight(run) - exact_tension))


def _tension_scale(run: Measurement) -> float:
    """The largest T/(m g) of the exact motion, from its energy: l θ̇²/g + cos θ <=
    3 − 2 cos θ0 + l ω0²/g (the size the tension curve is rounded at)."""
    p = run.params
    return 3 - 2 * math.cos(p.theta0) + p.length * p.omega0**2 / p.g


def _tension_residual(run: Measurement) -> Comparison:
    trajectory, params = run.trajectory, run.params
    theta, theta_dot = trajectory["theta"], trajectory["theta_dot"]
    own_state = params.length * theta_dot**2 / params.g + np.cos(theta)
    return measure.deviation(trajectory.times, np.abs(_tension_over_weight(run) - own_state))


def _constraint_violation(run: Measurement) -> Comparison:
    violation = float(np.max(np.abs(run.trajectory["rod_length"] - run.params.length)))
    return Comparison.of(violation, 0.0, kind=Kind.DEVIATION)


def _phase(run: Measurement) -> Comparison:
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


# --- bands: what a careful user should expect of each engine (mechval.scenarios.bands) ---

FROM_REST = {"omega0": (0.0, 0.0), "theta0": (0.0, 2.0)}
"""Pendulum swings from rest up to θ0 = 2 rad: far from the separatrix, where every
trajectory error (rounding of θ0 included) grows exponentially and no phase or tension
at a fixed time can be asked of any integrator."""

BANDS = (
    # period
    *same_method(
        "pendulum",
        "period",
        4e-6,
        "symplectic Euler keeps a modified energy, so its period has no secular error and "
        "is off by O((ω h)²): (ω h)²/24 <= 4e-6 for the fastest rate in the report (the "
        "rotation's 10 rad/s) at h = 1 ms",
        dt_max=5 * MS,
        order=2,
    ),
    Band(
        "pendulum",
        "period",
        "textbook",
        4e-6,
        "velocity Verlet is second order and symplectic: period error O((ω h)²), <= 4e-6 "
        "at ω <= 10 rad/s, h = 1 ms",
        VERLET,
        dt_max=5 * MS,
        order=2,
    ),
    Band(
        "pendulum",
        "period",
        "textbook",
        1e-2,
        "explicit Euler multiplies the energy by about (1 + (ω h)²) each step: the swing "
        "grows and the period lengthens over the run, first order in h: of order ω h "
        "(3e-3 at θ0 = 1 rad, 1e-2 at 10 rad/s) at h = 1 ms",
        EXPLICIT,
        dt_max=5 * MS,
        order=1,
    ),
    *(
        Band(
            "pendulum",
            "period",
            engine,
            1e-10,
            "RK4: period error O((ω h)⁴), < 1e-10 at ω <= 10 rad/s, h = 1 ms; the crossings' "
            "Hermite extraction (1e-13 s) is the floor",
            options,
            dt_max=5 * MS,
            order=4,
        )
        for engine, options in (("textbook", RK4), ("mujoco", MUJOCO_RK4))
    ),
    *(
        Band(
            "pendulum",
            "period",
            engine,
            1e-3,
            f"{who}: the rod is a constraint between two free bodies, solved by iterated "
            "impulses with a position correction, so the rod stretches under the "
            "centripetal load and the period with it; a careful user expects 0.1 % at "
            "h = 1 ms",
            options,
            dt_max=5 * MS,
            order=1,
        )
        for engine, options, who in (
            ("pymunk", {}, "pymunk (pin joint, 10 iterations)"),
            ("bullet", MAXIMAL, "Bullet's maximal coordinates (point-to-point constraint)"),
            ("bullet", FLOATING, "Bullet's floating-base multibody (point-to-point constraint)"),
        )
    ),
    # energy drift, in units of m g l
    *same_method(
        "pendulum",
        "energy_drift",
        1e-2,
        "symplectic Euler's energy error is bounded, not secular: it oscillates with "
        "amplitude of order ω h times the kinetic energy, < 1e-2 m g l at h = 1 ms for "
        "every case of the report",
        dt_max=5 * MS,
        order=1,
    ),
    Band(
        "pendulum",
        "energy_drift",
        "textbook",
        1e-4,
        "velocity Verlet: bounded energy error O((ω h)²), < 1e-4 m g l at h = 1 ms",
        VERLET,
        dt_max=5 * MS,
        order=2,
    ),
    Band(
        "pendulum",
        "energy_drift",
        "textbook",
        0.3,
        "explicit Euler's energy grows by a factor of about (1 + (ω h)²) each step: about "
        "N (ω h)² = 2e4 x 1e-5 = 0.2 of the energy over 20 s at h = 1 ms",
        EXPLICIT,
        dt_max=5 * MS,
        order=1,
    ),
    *(
        Band(
            "pendulum",
            "energy_drift",
            engine,
            1e-9,
            "RK4: energy error O((ω h)⁴) per period, slowly secular: < 1e-9 m g l over "
            "20 s at h = 1 ms",
            options,
            dt_max=5 * MS,
            order=4,
        )
        for engine, options in (("textbook", RK4), ("mujoco", MUJOCO_RK4))
    ),
    *(
        Band(
            "pendulum",
            "energy_drift",
            engine,
            1e-2,
            f"{who}: the constraint's position correction adds and removes energy; with the "
            "rod's length good to 1e-3 of l the potential alone is off by 1e-3 m g l, so "
            "1e-2 m g l at h = 1 ms",
            options,
            dt_max=5 * MS,
            order=1,
        )
        for engine, options, who in (
            ("pymunk", {}, "pymunk"),
            ("bullet", MAXIMAL, "Bullet's maximal coordinates"),
            ("bullet", FLOATING, "Bullet's floating base"),
        )
    ),
    # phase at the final time, swings from rest
    *same_method(
        "pendulum",
        "phase",
        5e-3,
        "symplectic Euler is first order in its state: θ carries an offset of order "
        "ω h / 2 (1.6e-3 rad at θ0 = 1 rad, h = 1 ms) and no secular drift beyond its "
        "O((ω h)²) period error (1e-5 rad over 20 s)",
        params=FROM_REST,
        dt_max=5 * MS,
        order=1,
    ),
    Band(
        "pendulum",
        "phase",
        "textbook",
        1e-4,
        "velocity Verlet: phase error from its O((ω h)²) period error, ω t x 1e-6 <= 1e-4 "
        "rad over 20 s",
        VERLET,
        dt_max=5 * MS,
        order=2,
        params=FROM_REST,
    ),
    Band(
        "pendulum",
        "phase",
        "textbook",
        0.5,
        "explicit Euler: the period error of order ω h accumulates over ω t = 60 rad: "
        "about 0.4 rad over 20 s at θ0 = 1 rad, h = 1 ms",
        EXPLICIT,
        dt_max=5 * MS,
        order=1,
        params=FROM_REST,
    ),
    *(
        Band(
            "pendulum",
            "phase",
            engine,
            1e-9,
            "RK4: phase error O((ω h)⁴) ω t, < 1e-9 rad over 20 s at h = 1 ms",
            options,
            dt_max=5 * MS,
            order=4,
            params=FROM_REST,
        )
        for engine, options in (("textbook", RK4), ("mujoco", MUJOCO_RK4))
    ),
    *(
        Band(
            "pendulum",
            "phase",
            engine,
            5e-2,
            f"{who}: a period good to 1e-3 (its band) accumulates to 5e-2 rad over the "
            "ω t = 60 rad of a 20 s run",
            options,
            dt_max=5 * MS,
            order=1,
            params=FROM_REST,
        )
        for engine, options, who in (
            ("pymunk", {}, "pymunk"),
            ("bullet", MAXIMAL, "Bullet's maximal coordinates"),
            ("bullet", FLOATING, "Bullet's floating base"),
        )
    ),
    # tension against the exact tension at the same time, in units of m g
    *(
        Band(
            "pendulum",
            "tension",
            engine,
            3e-3,
            "symplectic Euler: the tension m(l θ̇² + g cos θ) follows the state, whose error "
            "is of order ω h: 3e-3 m g at h = 1 ms",
            options,
            dt_max=5 * MS,
            order=1,
            params=FROM_REST,
        )
        for engine, options in (("mujoco", MUJOCO_EULER), ("bullet", REDUCED))
    ),
    Band(
        "pendulum",
        "tension",
        "mujoco",
        1e-8,
        "RK4: the state is good to O((ω h)⁴): the tension to 1e-8 m g at h = 1 ms",
        MUJOCO_RK4,
        dt_max=5 * MS,
        order=4,
        params=FROM_REST,
    ),
    *(
        Band(
            "pendulum",
            "tension",
            engine,
            1e-2,
            f"{who}: the force is the iterated impulse over the step, converged to about "
            "1 % with the default iterations",
            options,
            dt_max=5 * MS,
            order=1,
            params=FROM_REST,
        )
        for engine, options, who in (
            ("pymunk", {}, "pymunk (10 iterations)"),
            ("bullet", MAXIMAL, "Bullet's maximal coordinates (50 iterations)"),
            ("bullet", FLOATING, "Bullet's floating base (50 iterations)"),
        )
    ),
    # the constraint force solve alone and the rod's length
    *(
        Band(
            "pendulum",
            "tension_residual",
            engine,
            1e-10,
            f"{who}: in reduced coordinates the tension is computed from the joint's exact "
            "state: only rounding, of tensions up to 100 m g (the rotation): 1e-10 m g",
            options,
        )
        for engine, options, who in (
            ("mujoco", {}, "MuJoCo (a hinge joint)"),
            ("bullet", REDUCED, "Bullet's multibody (a revolute joint)"),
        )
    ),
    *(
        Band(
            "pendulum",
            "constraint_violation",
            engine,
            1e-12,
            f"{who}: a hinge keeps the rod's length by construction: only rounding, 1e-12 m",
            options,
        )
        for engine, options, who in (
            ("mujoco", {}, "MuJoCo"),
            ("bullet", REDUCED, "Bullet's reduced coordinates"),
        )
    ),
    *(
        Band(
            "pendulum",
            "constraint_violation",
            engine,
            1e-3,
            f"{who}: the position correction pulls the bob back over several steps: the rod "
            "should stay within 1e-3 of its 1 m length at h = 1 ms",
            options,
            dt_max=5 * MS,
            order=1,
        )
        for engine, options, who in (
            ("pymunk", {}, "pymunk (pin joint, bias)"),
            ("bullet", MAXIMAL, "Bullet's maximal coordinates (ERP 0.2)"),
            ("bullet", FLOATING, "Bullet's floating base (ERP 0.2)"),
        )
    ),
)


class Pendulum(Scenario):
    """The simple pendulum in its three regimes: oscillation, rotation, separatrix."""

    name = "pendulum"
    bands = BANDS
    version = "3"
    summary = "point mass on a massless rod; exact period from K(k), all three regimes (§6)"
    params_type = PendulumParams
    default_duration = 20.0
    channels = (
        ChannelSpec("theta", "rad", "angle from the downward vertical, unwrapped"),
        ChannelSpec("theta_dot", "rad/s", "angular velocity"),
        ChannelSpec(
            "tension",
            "N",
            "rod tension from the engine's own constraint force (MuJoCo: force sensor at "
            "the bob; Bullet: joint reaction, point-to-point constraint force, or for the "
            "maximal-coordinate body its momentum change less gravity's; pymunk: pin joint "
            "impulse/dt, signed from the velocity change)",
            absent="no constraint force in this model (the textbook ODE is in θ alone)",
        ),
        ChannelSpec(
            "rod_length",
            "m",
            "distance pivot–bob from the bob's world position",
            absent=NO_ROD,
        ),
        ChannelSpec(
            "energy",
            "J",
            "total mechanical energy from the free bob's world velocity, spin and height "
            "(Bullet's free bodies, pymunk), where the rod can stretch; reduced-coordinate "
            "models leave it out and E comes from θ and θ̇ exactly",
            absent="a reduced-coordinate model: E from θ and θ̇",
        ),
    )
    observables = (
        ObservableSpec(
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
        ObservableSpec(
            "energy_drift",
            "1",
            "max |E(t) − E0| / (m g l): E from the free bob's own state where the model has "
            "one, from θ and θ̇ (compound bob included) in reduced coordinates",
            _energy_drift,
            kind=Kind.DEVIATION,
            # E/(m g l) is evaluated in floats at the size of the largest energy.
            reference_bound=curve_bound(_tension_scale),
        ),
        ObservableSpec(
            "tension",
            "1",
            "max |T(t) − T_exact(t)| / (m g), T_exact the exact solution's tension at the "
            "same time: the force as a user reads it, the trajectory's error included",
            _tension,
            kind=Kind.DEVIATION,
            requires=("tension",),
            reference_bound=curve_bound(_tension_scale),
        ),
        ObservableSpec(
            "tension_residual",
            "1",
            "max |T − m(l θ̇² + g cos θ)| / (m g) at the engine's own state: the constraint "
            "force solve alone, without the trajectory's error",
            _tension_residual,
            kind=Kind.DEVIATION,
            requires=("tension",),
            reference_bound=curve_bound(_tension_scale),
        ),
        ObservableSpec(
            "constraint_violation",
            "m",
            "max |r − l| of the distance pivot–bob",
            _constraint_violation,
            kind=Kind.DEVIATION,
            requires=("rod_length",),
        ),
        ObservableSpec(
            "phase",
            "rad",
            "θ at the final time; the error is |θ − θ_exact| wrapped to [0, π]",
            _phase,
            kind=Kind.ANGLE,
            requires=("theta",),
            # N·ε ≈ 4e-12 rad of accumulated rounding over ~2e4 steps, rounded up.
            convergence_floor=5e-12,
            # Past 1 rad the wrapped error no longer grows with dt: out of the asymptotic range.
            convergence_ceiling=1.0,
            # A wrapped phase error of a sizeable fraction of a radian saturates.
            saturation=0.3,
        ),
    )
    builders = {
        "mujoco": build_mujoco,
        "bullet": build_bullet,
        "pymunk": build_pymunk,
        "textbook": build_textbook,
    }

    def motion(self, params: PendulumParams, inertia_ratio: float = 0.0) -> exact.PendulumMotion:
        """The exact motion of ``params`` for a bob of inertia ratio ρ = I/(m l²)."""
        return motion(params, inertia_ratio)

    def reference(self, params: PendulumParams, model_info: Mapping[str, float]):
        return motion(params, model_info.get("inertia_ratio", 0.0))

    def initial_channels(self, params: PendulumParams) -> Mapping[str, float]:
        return {"theta": params.theta0, "theta_dot": params.omega0, "rod_length": params.length}

    def energy(self, params: PendulumParams, trajectory: Trajectory) -> np.ndarray:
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
                        "exact curve; the error panel shows what the top cannot. Larger "
                        "amplitudes are harder: the motion lingers near the top, where the "
                        "nonlinearity is strongest."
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
                        "differs from an engine's by its phase error as well as its force "
                        "error; the tension_residual observable isolates the force solve."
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
                "error.",
                "Symplectic (semi-implicit) Euler, which MuJoCo's Euler and Bullet's "
                "multibody integrator also are for this undamped system, is conjugate to "
                "velocity Verlet by a half kick: its period converges at order 2 while its "
                "phase at a fixed time converges at order 1, the size of that half kick "
                "(h/2)θ̈(0). The rotation starts at θ0 = 0, where θ̈(0) = 0: the kick vanishes "
                "and its phase converges at order 2 as well.",
            ),
        )

    state_violation_reason = (
        f"the rod is stretched or compressed by more than {ROD_STRETCH_LIMIT:.0%} of its length"
    )

    def state_violation(self, params: PendulumParams, trajectory: Trajectory) -> np.ndarray | None:
        """Rows whose pivot–bob distance is off by more than ROD_STRETCH_LIMIT · l."""
        if not trajectory.has("rod_length"):
            return None  # the textbook ODE has no rod: θ alone cannot leave the circle
        return np.abs(trajectory["rod_length"] - params.length) > ROD_STRETCH_LIMIT * params.length
