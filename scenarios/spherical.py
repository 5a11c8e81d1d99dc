"""The spherical pendulum: a point mass on a massless rod with a ball joint (PHYSICS.md §8).

θ is the polar angle of the bob from the DOWNWARD vertical (as the pendulum's θ) and φ
its azimuth about the vertical z axis, so the bob sits at
l (sin θ cos φ, sin θ sin φ, −cos θ). PHYSICS.md §8 and ``analytic/sphere.py`` measure
θ from the UPWARD vertical (θ = π the bottom): their θ is π − ours, their θ̇ is −ours,
φ and φ̇ are the same. The parameters start the bob in the x–z plane at the signed
angle ``theta0`` (the pendulum's convention: θ0 < 0 is the bob at φ = π), moving along
the meridian at ``theta_dot0`` and about the vertical at ``phi_dot0``.

Built in MuJoCo as a ball joint (a body with the mass at the rod's end), in Bullet as a
JOINT_SPHERICAL multibody link, and for the textbook integrators as the ODE in (θ, φ):
θ̈ = sin θ cos θ φ̇² − (g/l) sin θ, φ̈ = −2 θ̇ φ̇ cos θ / sin θ (§8 with θ → π − θ).
pymunk is 2-D and cannot hold it. The (θ, φ) chart is singular at the poles θ = 0, π,
which the motion reaches only when c = φ̇ sin²θ vanishes (θ0 = 0 or φ̇0 = 0, the planar
pendulum): those parameters are refused.

The engines' bob has a tiny moment of inertia I about its own centre (MuJoCo's floor for
a body; Bullet's spherical link is singular with none). Started with its angular
velocity perpendicular to the rod, such a bob is a symmetric top with no spin: exactly
a spherical pendulum of equivalent length l(1 + ρ), ρ = I/(m l²), which the reference
uses (ρ = 2e-15 here: negligible, but exact at no cost).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mechval.analytic import sphere as exact
from mechval.engines.base import stacked
from mechval.engines.bullet_engine import BulletModel, free_multibody, set_inertia
from mechval.engines.mujoco_engine import MujocoModel, point_mass_inertia
from mechval.engines.textbook import METHODS, SecondOrderODE
from mechval.scenarios import measure
from mechval.scenarios.bands import (
    MUJOCO_EULER,
    MUJOCO_RK4,
    REDUCED,
    RK4,
    Band,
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
    quadrature_bound,
)
from mechval.scenarios.plan import Case, ReportPlan, Sweep, TimeSeries

THETA, THETA_DOT, PHI, PHI_DOT, TENSION = range(5)

POINT_INERTIA_RATIO = 1e-15
"""ρ = I/(m l²) asked of the bob in MuJoCo and Bullet, raised to MuJoCo's floor
(point_mass_inertia): 2e-15 kg m² at m = l = 1. Bullet's spherical link runs with it
(only I = 0 is singular there)."""

CONICAL_TOLERANCE = 1e-9
"""A case is conical when |θ̇0| <= this (rad/s) and φ̇0² l cos θ0 / g is 1 to this: far
above the rounding of φ̇0 = √(g/(l cos θ0)) computed in doubles (~1e-16), far below any
case meant to nutate (θ0 = 1 with φ̇0 off by 1e-9 relative nutates by ~1e-9 rad)."""


@dataclass(frozen=True)
class SphericalParams(ScenarioParams):
    """Parameters of the spherical pendulum; every one a finite number."""

    length: float = param(1.0, "m", "rod length l, pivot to the bob (> 0)")
    mass: float = param(1.0, "kg", "bob mass m (> 0)")
    g: float = param(9.81, "m/s²", "gravitational acceleration (> 0)")
    theta0: float = param(
        1.0, "rad", "initial angle from the DOWNWARD vertical, in the x–z plane (0 < |θ0| < π)"
    )
    theta_dot0: float = param(0.0, "rad/s", "initial rate of θ0 along its meridian")
    phi_dot0: float = param(2.0, "rad/s", "initial azimuthal rate about the vertical (≠ 0)")

    def __post_init__(self):
        for name in ("length", "mass", "g"):
            self.require_positive(name, getattr(self, name))
        if not abs(self.theta0) < math.pi:
            raise ValueError(f"parameter theta0 must satisfy |theta0| < pi, got {self.theta0!r}")
        if self.theta0 == 0 or self.phi_dot0 == 0:
            # c = φ̇0 sin²θ0 = 0: the planar pendulum, through the pole θ = 0 where the (θ, φ)
            # equations and the references of analytic/sphere.py are singular.
            name = "theta0" if self.theta0 == 0 else "phi_dot0"
            raise ValueError(
                f"parameter {name} must be nonzero (c = phi_dot0 sin²theta0 = 0 is the planar "
                f"pendulum through the pole, the pendulum scenario), got {getattr(self, name)!r}"
            )


class SphericalReference(NamedTuple):
    """The exact motion's numbers, in this module's convention (θ from the downward vertical)."""

    theta0: float
    """Polar angle at t = 0, |theta0|, rad."""
    theta_min: float
    """Smallest θ of the motion (highest point), rad."""
    theta_max: float
    """Largest θ (lowest point), rad."""
    theta_period: float
    """Period of θ, s."""
    apsidal_angle: float
    """Azimuth advanced per θ period, rad."""
    c: float
    """φ̇ sin²θ, conserved, rad/s."""
    energy: float
    """E of the model (its compound bob included), J."""
    inertia_ratio: float
    """ρ = I/(m l²) of the model's bob."""


def initial_state(params: SphericalParams) -> tuple[float, float, float, float]:
    """(θ, θ̇, φ, φ̇) at t = 0: polar θ = |θ0| at φ = 0, or at φ = π for θ0 < 0."""
    sign = 1.0 if params.theta0 > 0 else -1.0
    return (
        abs(params.theta0),
        sign * params.theta_dot0,
        (0.0 if sign > 0 else math.pi),
        (params.phi_dot0),
    )


def is_conical(params: SphericalParams) -> bool:
    """Whether the params start the conical motion, to :data:`CONICAL_TOLERANCE`."""
    rate2 = params.phi_dot0**2 * params.length * math.cos(params.theta0) / params.g
    return abs(params.theta_dot0) <= CONICAL_TOLERANCE and abs(rate2 - 1) <= CONICAL_TOLERANCE


def conical_rate(theta0: float, length: float = 1.0, g: float = 9.81) -> float:
    """φ̇ of the conical pendulum at θ0 from the downward vertical, √(g/(l cos θ0))."""
    return exact.conical_phi_dot(math.pi - abs(theta0), radius=length, g=g)


def motion(params: SphericalParams, inertia_ratio: float = 0.0) -> SphericalReference:
    """The exact motion of ``params`` for a bob of inertia ratio ρ (§8, length l(1 + ρ))."""
    theta, theta_dot, _, phi_dot = initial_state(params)
    radius = params.length * (1 + inertia_ratio)
    up = math.pi - theta  # §8's θ, from the upward vertical
    period = exact.spherical_period(up, -theta_dot, phi_dot, radius=radius, g=params.g)
    turning = period.turning
    energy = energy_of(params, theta, theta_dot, phi_dot, inertia_ratio)
    return SphericalReference(
        theta0=theta,
        theta_min=math.pi - turning.theta_max,
        theta_max=math.pi - turning.theta_min,
        theta_period=period.theta_period,
        apsidal_angle=period.azimuth_advance,
        c=phi_dot * math.sin(theta) ** 2,
        energy=float(energy),
        inertia_ratio=inertia_ratio,
    )


def energy_of(params: SphericalParams, theta, theta_dot, phi_dot, inertia_ratio: float = 0.0):
    """E = ½ m l²(1 + ρ)(θ̇² + sin²θ φ̇²) − m g l cos θ, J (a spinless compound bob)."""
    l, m = params.length, params.mass
    spin2 = np.asarray(theta_dot) ** 2 + (np.sin(theta) * phi_dot) ** 2
    return 0.5 * m * l * l * (1 + inertia_ratio) * spin2 - m * params.g * l * np.cos(theta)


def _polar_block(position, velocity, previous_phi: float, values) -> float:
    """θ, θ̇, φ (unwrapped from ``previous_phi``), φ̇ of the bob into ``values`` from its
    positions and velocities (n, 3); returns the last φ.

    """
    x, y, z = position[:, 0], position[:, 1], position[:, 2]
    vx, vy, vz = velocity[:, 0], velocity[:, 1], velocity[:, 2]
    rho2 = x * x + y * y
    rho = np.sqrt(rho2)
    phis = measure.unwrapped_series(previous_phi, np.arctan2(y, x))
    values[:, THETA] = np.arctan2(rho, -z)
    values[:, THETA_DOT] = (rho * vz - z * (x * vx + y * vy) / rho) / (rho2 + z * z)
    values[:, PHI] = phis
    values[:, PHI_DOT] = (x * vy - y * vx) / rho2
    return float(phis[-1]) if phis.size else previous_phi


def _start_rotation(params: SphericalParams) -> tuple[float, float, list[float]]:
    """The joint's start: rotation by θ0 about −y (half-angle cosine and sine) and the
    angular velocity in the rotated (child) frame, perpendicular to the rod.

    ω = r × v / l² with r = l(s, 0, −c), v = l θ̇0 (c, 0, s) + l s φ̇0 ŷ is, in the frame
    rotated by θ0 about −y, (s φ̇0, −θ̇0, 0): no spin about the rod.
    """
    half = 0.5 * params.theta0
    return (
        math.cos(half),
        math.sin(half),
        [math.sin(params.theta0) * params.phi_dot0, -params.theta_dot0, 0.0],
    )


def _inertia(params: SphericalParams) -> float:
    return point_mass_inertia(POINT_INERTIA_RATIO * params.mass * params.length**2)


# --- MuJoCo: a ball joint, the mass at the rod's end ----------------------------------


def build_mujoco(params: SphericalParams, options) -> MujocoModel:
    """A ball joint with the bob's mass at (0, 0, −l); force, position and velocity
    sensors at the bob (RK4 leaves xpos at its last stage; sensors are of the start)."""
    l, m = params.length, params.mass
    inertia = _inertia(params)
    xml = f"""
<mujoco model="spherical">
  <option gravity="0 0 {-params.g!r}"/>
  <worldbody>
    <body name="rod">
      <joint name="ball" type="ball"/>
      <inertial pos="0 0 {-l!r}" mass="{m!r}" diaginertia="{inertia!r} {inertia!r} {inertia!r}"/>
      <site name="bob" pos="0 0 {-l!r}"/>
    </body>
  </worldbody>
  <sensor>
    <force name="rod_force" site="bob"/>
    <framepos name="bob_position" objtype="site" objname="bob"/>
    <framelinvel name="bob_velocity" objtype="site" objname="bob"/>
  </sensor>
</mujoco>"""
    cos_half, sin_half, spin = _start_rotation(params)
    phi = {"previous": initial_state(params)[2]}

    def initialise(model, data):
        data.qpos[:] = [cos_half, 0.0, -sin_half, 0.0]  # w, x, y, z
        data.qvel[:] = spin  # a ball joint's qvel is its angular velocity in the child frame

    def read_rollout(model, states, sensordata, values):
        # force (3, site frame: +z from the bob to the pivot), position (3), velocity (3);
        # φ continues from the last block's (the step loop reads block by block).
        position, velocity = sensordata[:, 3:6], sensordata[:, 6:9]
        phi["previous"] = _polar_block(position, velocity, phi["previous"], values)
        values[:, TENSION] = sensordata[:, 2]

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
        model_info={"inertia_ratio": inertia / (m * l * l)},
    )


# --- Bullet: a JOINT_SPHERICAL multibody link ----------------------------------------


def build_bullet(p, client, params: SphericalParams, options) -> BulletModel:
    """A fixed base and one spherical link with the mass at (0, 0, −l) in the link frame."""
    l, m = params.length, params.mass
    inertia = _inertia(params)
    p.setGravity(0, 0, -params.g, physicsClientId=client)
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
        linkJointTypes=[p.JOINT_SPHERICAL],
        linkJointAxis=[[0, 0, 1]],
        physicsClientId=client,
    )
    free_multibody(p, client, body)  # frees the spherical joint's position motor too
    set_inertia(p, client, body, 0, m, [inertia] * 3)
    p.enableJointForceTorqueSensor(body, 0, True, physicsClientId=client)
    cos_half, sin_half, spin = _start_rotation(params)
    # pybullet's quaternions are x, y, z, w; the velocity is in the child link's frame.
    p.resetJointStateMultiDof(
        body,
        0,
        targetValue=[0.0, -sin_half, 0.0, cos_half],
        targetVelocity=spin,
        physicsClientId=client,
    )
    phi = {"previous": initial_state(params)[2]}

    def sample():
        return p.getLinkState(
            body, 0, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=client
        )

    def sample_forces():
        return p.getJointStateMultiDof(body, 0, physicsClientId=client)

    def derive(samples, force_samples, dt, values):
        position = stacked([link[0] for link in samples], 3)  # centre of mass
        velocity = stacked([link[6] for link in samples], 3)
        phi["previous"] = _polar_block(position, velocity, phi["previous"], values)
        # The joint reaction in the link frame, which turns with the rod: +z is bob → pivot.
        values[:, TENSION] = [joint[2][2] for joint in force_samples]

    return BulletModel(
        sample, sample_forces, derive, model_info={"inertia_ratio": inertia / (m * l * l)}
    )


# --- textbook: the ODE in (θ, φ) --------------------------------------------------------


def build_textbook(params: SphericalParams, options) -> SecondOrderODE:
    """θ̈ = sin θ cos θ φ̇² − (g/l) sin θ, φ̈ = −2 θ̇ φ̇ cos θ / sin θ (§8, θ → π − θ)."""
    stiffness = params.g / params.length
    theta, theta_dot, phi, phi_dot = initial_state(params)

    def acceleration(q, v):
        theta, theta_dot, phi_dot = float(q[0]), float(v[0]), float(v[1])
        if not math.isfinite(theta):  # blown up (near a pole): let the runner see NaN
            return np.full(2, math.nan)
        sin, cos = math.sin(theta), math.cos(theta)
        # products, not powers: a Python float overflows to inf here instead of raising
        return np.array(
            [
                sin * cos * phi_dot * phi_dot - stiffness * sin,
                -2.0 * theta_dot * phi_dot * cos / sin,
            ]
        )

    def channels(q, v, values):
        values[:, THETA], values[:, PHI] = q[:, 0], q[:, 1]
        values[:, THETA_DOT], values[:, PHI_DOT] = v[:, 0], v[:, 1]
        values[:, TENSION] = math.nan

    return SecondOrderODE(
        q0=np.array([theta, phi]),
        v0=np.array([theta_dot, phi_dot]),
        acceleration=acceleration,
        channels=channels,
        model_info={"inertia_ratio": 0.0},
    )


# --- observables -------------------------------------------------------------------------

NOT_CONICAL = (
    f"not a conical case (θ̇0 = 0 and φ̇0 = √(g/(l cos θ0)) to {CONICAL_TOLERANCE:g}): "
    "θ is meant to move"
)
CONICAL = "the conical motion has no θ oscillation to time (θ stays at θ0): see cone_drift"


def _turning(run: Measurement, *, lowest: bool) -> Comparison:
    """The run's turning angle (refined local extremum of θ) farthest from the exact root:
    drift shows whichever way it goes."""
    trajectory = run.trajectory
    times, theta = trajectory.times, trajectory["theta"]
    reference = run.reference.theta_max if lowest else run.reference.theta_min
    found = measure.hermite_extrema(times, theta, trajectory["theta_dot"], maxima=lowest)
    turns = [e.value for e in found]
    if not turns:  # a cone held exactly (the textbook ODE's fixed point): its extreme sample
        extreme = float(np.max(theta) if lowest else np.min(theta))
        return measure.relative(extreme, reference, note="θ never turns: its extreme sample")
    farthest = max(turns, key=lambda value: abs(value - reference))
    return measure.relative(farthest, reference, note=f"farthest of {len(turns)} turning points")


def _theta_max(run: Measurement) -> Comparison:
    return _turning(run, lowest=True)


def _theta_min(run: Measurement) -> Comparison:
    return _turning(run, lowest=False)


def _mid_crossings(run: Measurement) -> np.ndarray:
    """Times θ rises through the middle of its exact range: one per θ period (the period
    from them is that from lowest to lowest, the exact motion being periodic)."""
    trajectory, reference = run.trajectory, run.reference
    middle = 0.5 * (reference.theta_min + reference.theta_max)
    return measure.crossing_times(
        trajectory.times, trajectory["theta"] - middle, trajectory["theta_dot"]
    )


def _theta_period(run: Measurement) -> Comparison:
    if is_conical(run.params):
        return Comparison.unavailable(CONICAL)
    period = measure.mean_period(_mid_crossings(run))
    if period is None:
        return Comparison.unavailable("fewer than two θ periods in the run")
    return measure.relative(period, run.reference.theta_period)


def _apsidal_angle(run: Measurement) -> Comparison:
    if is_conical(run.params):
        return Comparison.unavailable(CONICAL)
    crossings = _mid_crossings(run)
    if len(crossings) < 2:
        return Comparison.unavailable("fewer than two θ periods in the run")
    trajectory = run.trajectory
    phi = measure.hermite_values(
        trajectory.times, trajectory["phi"], trajectory["phi_dot"], crossings
    )
    advance = float((phi[-1] - phi[0]) / (len(phi) - 1))
    return measure.relative(advance, run.reference.apsidal_angle)


def _angular_momentum(run: Measurement) -> Comparison:
    trajectory, c = run.trajectory, run.reference.c
    measured = trajectory["phi_dot"] * np.sin(trajectory["theta"]) ** 2
    return measure.deviation(trajectory.times, np.abs(measured - c) / abs(c))


def _energy_drift(run: Measurement) -> Comparison:
    scenario, params = run.scenario, run.params
    energy = scenario.energy(params, run.trajectory)
    drift = np.abs(energy - run.reference.energy) / scenario.energy_scale(params)
    return measure.deviation(run.trajectory.times, drift)


def _tension(run: Measurement) -> Comparison:
    trajectory, params = run.trajectory, run.params
    l, m, g = params.length, params.mass, params.g
    theta, phi_dot = trajectory["theta"], trajectory["phi_dot"]
    # §8 at the engine's own state: E of the bob's velocity and height (the radial force on
    # the bob's centre is m v²/l + m g cos θ whatever its own inertia).
    speed2 = l * l * (trajectory["theta_dot"] ** 2 + (np.sin(theta) * phi_dot) ** 2)
    energy = 0.5 * m * speed2 - m * g * l * np.cos(theta)
    own = exact.rod_tension(np.pi - theta, energy, radius=l, g=g, mass=m)
    return measure.deviation(trajectory.times, np.abs(trajectory["tension"] - own) / (m * g))


def _cone_drift(run: Measurement) -> Comparison:
    if not is_conical(run.params):
        return Comparison.unavailable(NOT_CONICAL)
    trajectory = run.trajectory
    return measure.deviation(trajectory.times, np.abs(trajectory["theta"] - run.reference.theta0))


# --- the report's plan ---------------------------------------------------------------------

PHYSICS = {"length": 1.0, "mass": 1.0, "g": 9.81}
"""l = 1 m, m = 1 kg, g = 9.81 m/s² for every run of the report."""

GENERAL = Case(
    "spherical θ0 = 1, φ̇0 = 2 rad/s", {**PHYSICS, "theta0": 1.0, "theta_dot0": 0.0, "phi_dot0": 2.0}
)
"""Released sideways below the conical rate (4.26 rad/s): θ swings between 0.47 and 1 rad,
the apsides advancing 3.78 rad per θ period."""

CONICAL_CASE = Case(
    "conical θ0 = 1, φ̇0 = √(g/(l cos θ0))",
    {**PHYSICS, "theta0": 1.0, "theta_dot0": 0.0, "phi_dot0": conical_rate(1.0)},
)
"""The conical pendulum at θ0 = 1: θ stays at 1 for ever."""

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"integrator": "RK4"}),
    ("mujoco", {"integrator": "implicitfast"}),
    ("bullet", {}),
    ("textbook", {}),
    *(("textbook", {"method": method}) for method in METHODS),
)
"""Each engine's default profile, then what matters for a ball joint: MuJoCo's
integrators, the four textbook methods. Bullet's solver iterations do nothing for a
multibody joint (no constraint rows): left out."""


SWEEP_SETS = (
    ("mujoco", {}),
    ("mujoco", {"integrator": "RK4"}),
    ("bullet", {}),
    ("textbook", {}),
)
"""The apsidal sweep's option sets: the default profiles and MuJoCo's fourth-order RK4
(MuJoCo's implicitfast and Bullet repeat MuJoCo's Euler to rounding here)."""

NOTES = (
    "θ is the polar angle from the downward vertical and φ the azimuth, the bob at "
    "l(sin θ cos φ, sin θ sin φ, −cos θ); PHYSICS.md §8 measures θ from the upward vertical "
    "(its θ is π − ours). MuJoCo's model is a ball joint (quaternion state, angular velocity "
    "in the child frame), Bullet's a JOINT_SPHERICAL multibody link with its motor freed, "
    "both with the mass at the rod's end; the textbook integrators step the ODE in (θ, φ), "
    "whose chart is singular at the poles: cases with c = φ̇0 sin²θ0 = 0 (the planar "
    "pendulum, through the bottom) are refused. pymunk is 2-D and cannot hold the motion.",
    "The engines' bob has MuJoCo's smallest inertia I about its centre (Bullet's spherical "
    "link is singular without one). Started with no spin about the rod, it is a symmetric "
    "top that stays spinless: exactly a spherical pendulum of length l(1 + ρ), "
    "ρ = I/(m l²) = 2e-15, which every reference uses.",
    "MuJoCo's Euler, its implicitfast (which differs from Euler only through damping and "
    "actuator derivatives, none here) and Bullet's multibody take the same semi-implicit "
    "Euler step of the joint's angular velocity and quaternion: their numbers agree to "
    "rounding. The textbook symplectic Euler in (θ, φ) is another method: there the "
    "kinetic energy depends on θ and φ̈ on θ̇, so the step is not symplectic, and its "
    "energy and its c = φ̇ sin²θ drift where the engines' stay bounded (their c to "
    "rounding: gravity has no vertical torque).",
    "The conical case is the cone at θ0 = 1 rad run for 20 s: its cone_drift, the largest "
    "|θ − θ0|, is each engine's conical drift, and the general case's apsidal_angle error "
    "its apsidal error. In (θ, φ) the cone is a fixed point of the ODE (θ̈ = 0, φ̈ = 0 at "
    "the conical rate), which every textbook method keeps; the engines, stepping the "
    "quaternion, nutate about it. The tension is checked against §8 at the engine's own "
    "state (m v²/l + m g cos θ): the joint force solve alone.",
    "Bullet's solver iterations and ERP do not enter: a multibody joint has no constraint "
    "rows (bit-identical runs with 1 iteration, tests). Its point-to-point free-body "
    "variants are the pendulum scenario's and are not built here.",
)


def _apsidal_of(params: SphericalParams) -> float:
    return motion(params).apsidal_angle


def _exact_theta(params: SphericalParams, times: np.ndarray) -> np.ndarray:
    return np.full_like(times, abs(params.theta0))  # the conical case's constant θ0


# --- bands: what a careful user should expect of each engine (mechval.scenarios.bands) ---

_SPHERICAL_DT = 2e-3
"""The spherical pendulum's report dt, s (ω <= 4.3 rad/s, the conical case's rate)."""

BANDS = (
    *(
        Band(
            "spherical",
            observable,
            engine,
            5e-3,
            "symplectic Euler in the ball joint's own coordinates (MuJoCo's Euler, Bullet's "
            "multibody): its state is first order, so the turning angles, the period and "
            "the apsidal advance are off by up to ω h / 2 = 4e-3 (ω <= 4.3 rad/s, "
            "h = 2 ms), bounded, without secular drift",
            options,
            dt_max=2 * _SPHERICAL_DT,
            order=1,
            at_dt=_SPHERICAL_DT,
        )
        for observable in ("theta_min", "theta_max", "theta_period", "apsidal_angle")
        for engine, options in (("mujoco", MUJOCO_EULER), ("bullet", REDUCED))
    ),
    *(
        Band(
            "spherical",
            observable,
            engine,
            1e-8,
            "RK4: errors O((ω h)⁴) = 5e-9 per radian at ω = 4.3 rad/s, h = 2 ms",
            options,
            dt_max=2 * _SPHERICAL_DT,
            order=4,
            at_dt=_SPHERICAL_DT,
        )
        for observable in ("theta_min", "theta_max", "theta_period", "apsidal_angle")
        for engine, options in (("mujoco", MUJOCO_RK4), ("textbook", RK4))
    ),
    *(
        Band(
            "spherical",
            "angular_momentum",
            engine,
            1e-12,
            "gravity has no torque about the vertical and a ball joint's symplectic Euler "
            "conserves that angular momentum exactly (a linear invariant of its update): "
            "only rounding",
            options,
        )
        for engine, options in (("mujoco", MUJOCO_EULER), ("bullet", REDUCED))
    ),
)

BANDS += (
    *(
        Band(
            "spherical",
            observable,
            engine,
            5e-3,
            f"symplectic Euler in the ball joint's coordinates: its {what} is off by a "
            "bounded O(ω h) share, up to ω h / 2 = 4e-3 at ω <= 4.3 rad/s, h = 2 ms, "
            "without secular drift",
            options,
            dt_max=2 * _SPHERICAL_DT,
            order=1,
            at_dt=_SPHERICAL_DT,
        )
        for observable, what in (("energy_drift", "energy (in m g l)"), ("cone_drift", "cone"))
        for engine, options in (("mujoco", MUJOCO_EULER), ("bullet", REDUCED))
    ),
    *(
        Band(
            "spherical",
            observable,
            engine,
            1e-8,
            "RK4: errors O((ω h)⁴) = 5e-9 per radian at ω = 4.3 rad/s, h = 2 ms, slowly "
            "secular over the 20 s run",
            options,
            dt_max=2 * _SPHERICAL_DT,
            order=4,
            at_dt=_SPHERICAL_DT,
        )
        for observable in ("energy_drift", "cone_drift")
        for engine, options in (("mujoco", MUJOCO_RK4), ("textbook", RK4))
    ),
)


class Spherical(Scenario):
    """The spherical pendulum: turning angles, θ period, apsidal angle, the conical pendulum."""

    name = "spherical"
    bands = BANDS
    version = "1"
    summary = "point mass on a rod with a ball joint; turning angles, apsides, cone (§8)"
    params_type = SphericalParams
    default_duration = 20.0
    channels = (
        ChannelSpec("theta", "rad", "polar angle of the bob from the downward vertical"),
        ChannelSpec("theta_dot", "rad/s", "its rate"),
        ChannelSpec("phi", "rad", "azimuth of the bob about the vertical, unwrapped"),
        ChannelSpec("phi_dot", "rad/s", "its rate"),
        ChannelSpec(
            "tension",
            "N",
            "rod tension from the engine's own joint force (MuJoCo: force sensor at the bob, "
            "its z in the frame turning with the rod; Bullet: the spherical joint's reaction "
            "force, z of the link frame, read after the step it belongs to the start of)",
            absent="no constraint force in this model (the textbook ODE is in θ and φ alone)",
        ),
    )
    observables = (
        ObservableSpec(
            "theta_min",
            "rad",
            "highest turning angle θ_min (where θ̇ turns up, on the Hermite cubic of θ and θ̇), "
            "the run's farthest from §8's root",
            _theta_min,
            requires=("theta", "theta_dot"),
        ),
        ObservableSpec(
            "theta_max",
            "rad",
            "lowest turning angle θ_max (where θ̇ turns down, on the Hermite cubic of θ and θ̇), "
            "the run's farthest from §8's root",
            _theta_max,
            requires=("theta", "theta_dot"),
        ),
        ObservableSpec(
            "theta_period",
            "s",
            "period of θ (lowest to lowest), from θ's Hermite-interpolated rising crossings "
            "of the middle of its exact range over all whole periods; not for the cone",
            _theta_period,
            requires=("theta", "theta_dot"),
            # The crossings' extraction error on exact samples of the general case: 5e-14 s
            # at 2 ms, 6e-13 s at 5 ms (tests); 2e-13 s keeps it out of RK4's order fits.
            convergence_floor=2e-13,
            # Off by a percent, a period is not where the leading error term dominates.
            saturation=0.01,
            # The exact period is the §8 quadrature, asked of quad to 1e-13 relative.
            reference_bound=quadrature_bound(1e-13),
        ),
        ObservableSpec(
            "apsidal_angle",
            "rad",
            "azimuth advanced per θ period: φ at those crossings (Hermite in φ and φ̇), "
            "its mean advance over all whole periods; not for the cone",
            _apsidal_angle,
            requires=("theta", "theta_dot", "phi", "phi_dot"),
            # Extraction error on exact samples: 1.4e-13 rad at 2 ms, 3e-12 rad at 5 ms.
            convergence_floor=5e-13,
            saturation=0.01,
            # The exact advance is the §8 quadrature, asked of quad to 1e-13 relative.
            reference_bound=quadrature_bound(1e-13),
        ),
        ObservableSpec(
            "angular_momentum",
            "1",
            "max |φ̇ sin²θ − c| / |c|: the vertical angular momentum's largest relative drift",
            _angular_momentum,
            kind=Kind.DEVIATION,
            requires=("theta", "phi_dot"),
            # |φ̇ sin²θ − c| / |c| is rounded at size 1.
            reference_bound=curve_bound(lambda run: 1.0),
        ),
        ObservableSpec(
            "energy_drift",
            "1",
            "max |E(t) − E0| / (m g l), E from θ, θ̇, φ̇ (the compound bob included)",
            _energy_drift,
            kind=Kind.DEVIATION,
        ),
        ObservableSpec(
            "tension",
            "1",
            "max |T − T_§8| / (m g), T_§8 = m v²/l + m g cos θ at the engine's own state: the "
            "joint force solve alone, without the trajectory's error",
            _tension,
            kind=Kind.DEVIATION,
            requires=("tension",),
        ),
        ObservableSpec(
            "cone_drift",
            "rad",
            "max |θ − θ0| of the conical case (θ̇0 = 0, φ̇0 = √(g/(l cos θ0)))",
            _cone_drift,
            kind=Kind.DEVIATION,
            requires=("theta",),
        ),
    )
    builders = {"mujoco": build_mujoco, "bullet": build_bullet, "textbook": build_textbook}
    unsupported = {
        "pymunk": "pymunk is 2-D: the spherical pendulum's bob turns about the vertical, out of "
        "any one plane",
    }

    def unsupported_reason(self, engine, params, options) -> str | None:
        if engine == "bullet" and options.get("coordinates", "reduced") != "reduced":
            return (
                "the spherical pendulum is built as Bullet's JOINT_SPHERICAL multibody link "
                "(coordinates=reduced); its free-body point-to-point variants are the "
                "pendulum scenario's"
            )
        return super().unsupported_reason(engine, params, options)

    def reference(self, params: SphericalParams, model_info: Mapping[str, float]):
        return motion(params, model_info.get("inertia_ratio", 0.0))

    def initial_channels(self, params: SphericalParams) -> Mapping[str, float]:
        theta, theta_dot, phi, phi_dot = initial_state(params)
        return {"theta": theta, "theta_dot": theta_dot, "phi": phi, "phi_dot": phi_dot}

    def energy(self, params: SphericalParams, trajectory: Trajectory) -> np.ndarray:
        """E from θ, θ̇ and φ̇ (every model's rod is rigid), the compound bob included."""
        rho = trajectory.model_info.get("inertia_ratio", 0.0)
        return energy_of(
            params, trajectory["theta"], trajectory["theta_dot"], trajectory["phi_dot"], rho
        )

    def energy_scale(self, params: SphericalParams) -> float:
        return params.mass * params.g * params.length

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: the general and the conical case for 20 s at dt = 2 ms, the apsidal angle
        against φ̇0 (6 rates), dt from 0.01 to 0.002 s on the general case. Quick: the
        default profiles and MuJoCo's RK4, 2 s runs, 2 rates, dt 0.01 and 0.005 s."""
        if quick:
            option_sets, sweep_sets = SWEEP_SETS, SWEEP_SETS
            dts: tuple[float, ...] = (0.01, 0.005)
            duration, rates = 2.0, (1.0, 6.0)
        else:
            option_sets, sweep_sets = OPTION_SETS, SWEEP_SETS
            dts = (0.01, 0.005, 0.002)
            duration, rates = 20.0, (0.5, 1.0, 2.0, 3.0, 6.0, 8.0)
        return ReportPlan(
            option_sets=option_sets,
            dt=min(dts),
            duration=duration,
            cases=(GENERAL, CONICAL_CASE),
            figure_case=CONICAL_CASE,
            sweeps=(
                Sweep(
                    "apsidal_angle",
                    "phi_dot0",
                    rates,
                    title="Apsidal angle against azimuthal rate",
                    caption=(
                        "Released at θ0 = 1 rad moving sideways at φ̇0: the azimuth advanced "
                        "per θ period grows from π (slow, nearly planar swings through near "
                        "the bottom) through the conical rate √(g/(l cos θ0)) = 4.26 rad/s, "
                        "where θ stops moving, towards 2π (fast, flung up towards the "
                        "horizontal). The exact curve is the quadrature of §8. The textbook "
                        "symplectic Euler in (θ, φ) diverges on the swings that pass nearest "
                        "the pole (φ̇ = c/sin²θ grows there): see the failures."
                    ),
                    base={**PHYSICS, "theta0": 1.0, "theta_dot0": 0.0},
                    exact=_apsidal_of,
                    option_sets=sweep_sets,
                ),
            ),
            time_series=(
                TimeSeries(
                    "theta",
                    "The conical pendulum's drift",
                    (
                        "θ of the conical pendulum at θ0 = 1 rad must stay at θ0 (grey). A "
                        "step's error starts a nutation about the cone, at the small-"
                        "oscillation period of §8; the textbook ODE in (θ, φ) holds the cone "
                        "as a fixed point."
                    ),
                    exact=_exact_theta,
                ),
            ),
            dts=dts,
            convergence_cases=(GENERAL,),
            notes=NOTES,
        )
