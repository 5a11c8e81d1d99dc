"""The spherical pendulum: a point mass on a massless rod with a ball joint (docs/physics.md §8).

θ is the polar angle of the bob from the DOWNWARD vertical (as the pendulum's θ) and φ
its azimuth about the vertical z axis, so the bob sits at
l (sin θ cos φ, sin θ sin φ, −cos θ). docs/physics.md §8 and ``analytic/sphere.py`` measure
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
uses (ρ at MuJoCo's floor: negligible, but exact at no cost).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from ..analytic import pendulum as exact_pendulum
from ..analytic import sphere as exact
from ..analytic.pendulum import series_cos, series_sin
from ..engines.base import stacked
from ..engines.bullet_engine import BulletModel
from ..engines.mujoco_engine import MujocoModel, NamedRollout
from ..engines.textbook import METHODS, SecondOrderODE
from . import base, measure, rod
from . import predicted as error_models
from .claims import Between, Claim, Ratio, Setup, Unchanged, Vary
from .plan import Case, ReportPlan, Sweep, TimeSeries
from .rod import MUJOCO_EULER, MUJOCO_RK4, REDUCED, RK4, dt_order

CHANNELS = (
    base.ChannelSpec("theta", "rad", "polar angle of the bob from the downward vertical"),
    base.ChannelSpec("theta_dot", "rad/s", "its rate"),
    base.ChannelSpec("phi", "rad", "azimuth of the bob about the vertical, unwrapped"),
    base.ChannelSpec("phi_dot", "rad/s", "its rate"),
    base.ChannelSpec(
        "tension",
        "N",
        "rod tension from the engine's own joint force (MuJoCo: force sensor at the bob, "
        "its z in the frame turning with the rod; Bullet: the spherical joint's reaction "
        "force, z of the link frame, read after the step it belongs to the start of)",
        absent="no constraint force in this model (the textbook ODE is in θ and φ alone)",
    ),
)
"""What every model records, in this order: the bob's polar angles and rates (from its
position and velocity where the model has a body), and the rod's tension."""

THETA, THETA_DOT, PHI, PHI_DOT, TENSION = base.column_indices(
    CHANNELS, "theta", "theta_dot", "phi", "phi_dot", "tension"
)

CONICAL_TOLERANCE = 1e-9
"""A case is conical when |θ̇0| <= this (rad/s) and φ̇0² l cos θ0 / g is 1 to this: far
above the rounding of φ̇0 = √(g/(l cos θ0)) computed in doubles (~1e-16), far below any
case meant to nutate (θ0 = 1 with φ̇0 off by 1e-9 relative nutates by ~1e-9 rad)."""


@dataclass(frozen=True)
class SphericalParams(rod.RodParams):
    """Parameters of the spherical pendulum (after the rod's length, mass and g); every one
    a finite number."""

    theta0: float = base.param(
        1.0, "rad", "initial angle from the DOWNWARD vertical, in the x–z plane (0 < |θ0| < π)"
    )
    theta_dot0: float = base.param(0.0, "rad/s", "initial rate of θ0 along its meridian")
    phi_dot0: float = base.param(2.0, "rad/s", "initial azimuthal rate about the vertical (≠ 0)")
    bob_inertia_ratio: float = rod.bob_inertia_param("MuJoCo and Bullet")

    def validate(self) -> None:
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


# --- MuJoCo: a ball joint, the mass at the rod's end ----------------------------------


def build_mujoco(params: SphericalParams, options) -> MujocoModel:
    """A ball joint with the bob's mass at (0, 0, −l); force, position and velocity
    sensors at the bob (RK4 leaves xpos at its last stage; sensors are of the start)."""
    cos_half, sin_half, spin = _start_rotation(params)
    phi = {"previous": initial_state(params)[2]}

    def initialise(model, data):
        data.qpos[:] = [cos_half, 0.0, -sin_half, 0.0]  # w, x, y, z
        data.qvel[:] = spin  # a ball joint's qvel is its angular velocity in the child frame

    def read_rollout(model, states, sensordata, values):
        # φ continues from the last block's (the step loop reads block by block).
        view = NamedRollout(model, states, sensordata)
        position, velocity = view.sensor["bob_position"], view.sensor["bob_velocity"]
        phi["previous"] = _polar_block(position, velocity, phi["previous"], values)
        values[:, TENSION] = view.sensor["rod_force"][:, 2]  # site frame: +z bob → pivot

    sensors = """    <force name="rod_force" site="bob"/>
    <framepos name="bob_position" objtype="site" objname="bob"/>
    <framelinvel name="bob_velocity" objtype="site" objname="bob"/>"""
    joint = '<joint name="ball" type="ball"/>'
    return rod.mujoco_rod("spherical", joint, sensors, params, initialise, read_rollout)


# --- Bullet: a JOINT_SPHERICAL multibody link ----------------------------------------


def build_bullet(p, client, params: SphericalParams, options) -> BulletModel:
    """A fixed base and one spherical link with the mass at (0, 0, −l) in the link frame."""
    inertia = rod.bob_inertia(params)
    p.setGravity(0, 0, -params.g, physicsClientId=client)
    # link_chain frees the spherical joint's position motor too.
    body = rod.bullet_rod(p, client, params, "spherical", (0.0, 0.0, 1.0), inertia)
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
        values[:, TENSION] = rod.joint_tension(force_samples)

    return BulletModel(sample, sample_forces, derive, model_info=rod.inertia_info(params, inertia))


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


BUILDERS = base.Builders(mujoco=build_mujoco, bullet=build_bullet, textbook=build_textbook)
"""The model in each engine."""


# --- observables -------------------------------------------------------------------------

NOT_CONICAL = (
    f"not a conical case (θ̇0 = 0 and φ̇0 = √(g/(l cos θ0)) to {CONICAL_TOLERANCE:g}): "
    "θ is meant to move"
)
CONICAL = "the conical motion has no θ oscillation to time (θ stays at θ0): see cone_drift"


def _turning(run: base.Measurement, *, lowest: bool) -> base.Comparison:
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


def _theta_max(run: base.Measurement) -> base.Comparison:
    return _turning(run, lowest=True)


def _theta_min(run: base.Measurement) -> base.Comparison:
    return _turning(run, lowest=False)


def _mid_crossings(run: base.Measurement) -> np.ndarray:
    """Times θ rises through the middle of its exact range: one per θ period (the period
    from them is that from lowest to lowest, the exact motion being periodic)."""
    trajectory, reference = run.trajectory, run.reference
    middle = 0.5 * (reference.theta_min + reference.theta_max)
    return measure.crossing_times(
        trajectory.times, trajectory["theta"] - middle, trajectory["theta_dot"]
    )


def _theta_period(run: base.Measurement) -> base.Comparison:
    if is_conical(run.params):
        return base.Comparison.unavailable(CONICAL)
    period = measure.mean_period(_mid_crossings(run))
    if period is None:
        return base.Comparison.unavailable("fewer than two θ periods in the run")
    return measure.relative(period, run.reference.theta_period)


def _apsidal_angle(run: base.Measurement) -> base.Comparison:
    if is_conical(run.params):
        return base.Comparison.unavailable(CONICAL)
    crossings = _mid_crossings(run)
    if len(crossings) < 2:
        return base.Comparison.unavailable("fewer than two θ periods in the run")
    trajectory = run.trajectory
    phi = measure.hermite_values(
        trajectory.times, trajectory["phi"], trajectory["phi_dot"], crossings
    )
    advance = float((phi[-1] - phi[0]) / (len(phi) - 1))
    return measure.relative(advance, run.reference.apsidal_angle)


def _angular_momentum(run: base.Measurement) -> base.Comparison:
    trajectory, c = run.trajectory, run.reference.c
    measured = trajectory["phi_dot"] * np.sin(trajectory["theta"]) ** 2
    return measure.deviation(trajectory.times, np.abs(measured - c) / abs(c))


def _energy_drift(run: base.Measurement) -> base.Comparison:
    scenario, params = run.scenario, run.params
    energy = scenario.energy(params, run.trajectory)
    drift = np.abs(energy - run.reference.energy) / scenario.energy_scale(params)
    return measure.deviation(run.trajectory.times, drift)


def _energy_scale(run: base.Measurement) -> float:
    """The size E/(m g l) is rounded at: its potential term (at most 1) and |E0|/(m g l)."""
    p = run.params
    return 1.0 + abs(run.reference.energy) / (p.mass * p.g * p.length)


def _tension(run: base.Measurement) -> base.Comparison:
    trajectory, params = run.trajectory, run.params
    l, m, g = params.length, params.mass, params.g
    theta, phi_dot = trajectory["theta"], trajectory["phi_dot"]
    # §8 at the engine's own state: E of the bob's velocity and height (the radial force on
    # the bob's centre is m v²/l + m g cos θ whatever its own inertia).
    speed2 = l * l * (trajectory["theta_dot"] ** 2 + (np.sin(theta) * phi_dot) ** 2)
    energy = 0.5 * m * speed2 - m * g * l * np.cos(theta)
    own = exact.rod_tension(np.pi - theta, energy, radius=l, g=g, mass=m)
    return measure.deviation(trajectory.times, np.abs(trajectory["tension"] - own) / (m * g))


def _cone_drift(run: base.Measurement) -> base.Comparison:
    if not is_conical(run.params):
        return base.Comparison.unavailable(NOT_CONICAL)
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
    "l(sin θ cos φ, sin θ sin φ, −cos θ); docs/physics.md §8 measures θ from the upward vertical "
    "(its θ is π − ours). MuJoCo's model is a ball joint (quaternion state, angular velocity "
    "in the child frame), Bullet's a JOINT_SPHERICAL multibody link with its motor freed, "
    "both with the mass at the rod's end; the textbook integrators step the ODE in (θ, φ), "
    "whose chart is singular at the poles: cases with c = φ̇0 sin²θ0 = 0 (the planar "
    "pendulum, through the bottom) are refused. pymunk is 2-D and cannot hold the motion.",
    "The engines' bob has MuJoCo's smallest inertia I about its centre (Bullet's spherical "
    "link is singular without one), a declared nuisance (bob_inertia_ratio). Started with "
    "no spin about the rod, it is a symmetric top that stays spinless: a spherical pendulum "
    "of length l(1 + ρ), ρ = I/(m l²), which every reference uses (claim compound-reference).",
    "MuJoCo's Euler kicks the bob's angular velocity by gravity's torque, then turns the rod "
    "about it: on the sphere, the kick and then the exact great-circle motion "
    "(engines-are-the-splitting). Its implicitfast takes the same step here "
    "(implicitfast-is-euler), and so does Bullet's multibody (engines-are-the-splitting-"
    "bullet). That step is the kick–drift–kick splitting from a state kicked by h/2, whose "
    "modified Hamiltonian the bands use: its θ period and apsidal angle are second order "
    "(euler-period-second-order, euler-apsidal-second-order), its energy error bounded "
    "(euler-energy-bounded), and gravity has no vertical torque, so c = φ̇ sin²θ is kept to "
    "rounding (euler-keeps-c). The textbook symplectic Euler in (θ, φ) is another method, not "
    "symplectic in these coordinates: its energy error grows (textbook-euler-drifts) and its "
    "c drifts (textbook-euler-c-drifts).",
    "MuJoCo's RK4 on the ball joint is RK4 in the exponential chart at each step's start, "
    "ξ' = dexp⁻¹_ξ(w) (mujoco-rk4-is-rkmk): fourth order like the textbook's "
    "(mujoco-rk4-period-fourth-order, rk4-period-fourth-order), its local error carried along "
    "the exact motion predicting each error the report shows.",
    "The conical case is the cone at θ0 = 1 rad run for 20 s: its cone_drift, the largest "
    "|θ − θ0|, is each engine's conical drift, and the general case's apsidal_angle error "
    "its apsidal error. In (θ, φ) the cone is a fixed point of the ODE (θ̈ = 0, φ̈ = 0 at "
    "the conical rate), which every textbook method keeps (textbook-keeps-the-cone); the "
    "engines' half kick of gravity starts a nutation about it, first order in h "
    "(euler-cone-first-order). The tension is checked against §8 at the engine's own state "
    "(m v²/l + m g cos θ): the joint force solve alone.",
    "Bullet's solver iterations and ERP do not enter: a multibody joint has no constraint "
    "rows (bullet-iterations-do-not-enter). Its point-to-point free-body variants are the "
    "pendulum scenario's and are not built here.",
)


def _apsidal_of(params: SphericalParams) -> float:
    return motion(params).apsidal_angle


def _exact_theta(params: SphericalParams, times: np.ndarray) -> np.ndarray:
    return np.full_like(times, abs(params.theta0))  # the conical case's constant θ0


# --- error models: the error each method and engine should have (the bands' predictions) --
#
# As the pendulum's: each band's prediction comes from the method's theory, read by the
# observables' own estimators beside the exact motion's samples. MuJoCo's Euler (and its
# implicitfast, the same step without damping) and Bullet's spherical link kick the bob's
# angular velocity by gravity's torque, then turn the rod by it: on the sphere that is the
# kick, then the exact great-circle motion, a Lie–Trotter splitting whose modified
# Hamiltonian is known (analytic.sphere.splitting_modified_field; the claim
# engines-are-the-splitting checks the step). RK4's local error, the classical step on the
# (θ, φ) ODE or MuJoCo's RK4 on the ball joint's exponential chart, is carried along the
# exact motion by its sensitivity.

RK4_SERIES_ORDER = 6
"""Powers of h kept in RK4's local error: its h⁵ term and the one after it."""


def _scenario() -> Spherical:
    from . import get_scenario  # the registry imports this module

    return get_scenario("spherical")


def _field(params: SphericalParams, rho: float):
    """The (θ, φ) ODE's vector field on arrays or series (θ from the downward vertical)."""
    k = params.g / (params.length * (1 + rho))

    def field(y):
        theta, _, theta_dot, phi_dot = y
        sin, cos = series_sin(theta), series_cos(theta)
        return [
            theta_dot,
            phi_dot,
            sin * cos * phi_dot * phi_dot - k * sin,
            -2.0 * theta_dot * phi_dot * cos / sin,
        ]

    return field


def _jacobian(params: SphericalParams, rho: float, y) -> np.ndarray:
    """∂f/∂y of :func:`_field` at y = (θ, φ, θ̇, φ̇)."""
    k = params.g / (params.length * (1 + rho))
    theta, _, theta_dot, phi_dot = y
    sin, cos = math.sin(theta), math.cos(theta)
    return np.array(
        [
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [math.cos(2 * theta) * phi_dot**2 - k * cos, 0.0, 0.0, 2 * sin * cos * phi_dot],
            [
                2 * theta_dot * phi_dot / sin**2,
                0.0,
                -2 * phi_dot * cos / sin,
                -2 * theta_dot * cos / sin,
            ],
        ]
    )


@functools.lru_cache(maxsize=256)
def _exact_motion(values: tuple, rho: float, dt: float, duration: float):
    """The exact (θ, φ, θ̇, φ̇) at the run's times: DOP853 at its tightest (2.3e-14)."""
    params = SphericalParams(**dict(values))
    times = error_models.run_times(dt, duration)
    field = _field(params, rho)
    solution = solve_ivp(
        lambda t, y: field(list(y)),
        (0.0, times[-1]),
        list(initial_state(params)),
        method="DOP853",
        t_eval=times,
        rtol=2.3e-14,
        atol=1e-15,
    )
    return times, solution.y


@functools.lru_cache(maxsize=256)
def _sensitivity(values: tuple, rho: float, dt: float, duration: float) -> np.ndarray:
    """Φ(t) = ∂y(t)/∂y0 at the run's times, from the variational equation (DOP853, 1e-11)."""
    params = SphericalParams(**dict(values))
    times = error_models.run_times(dt, duration)
    field = _field(params, rho)

    def variational(t, z):
        y, sensitivity = z[:4], z[4:].reshape(4, 4)
        return np.concatenate([field(list(y)), (_jacobian(params, rho, y) @ sensitivity).ravel()])

    carried = solve_ivp(
        variational,
        (0.0, times[-1]),
        np.concatenate([initial_state(params), np.eye(4).ravel()]),
        method="DOP853",
        t_eval=times,
        rtol=1e-11,
        atol=1e-12,
    )
    return carried.y[4:].T.reshape(-1, 4, 4)


def _samples(params, rho, times, theta, theta_dot, phi, phi_dot) -> base.Trajectory:
    values = np.column_stack([theta, theta_dot, phi, phi_dot, np.full_like(times, np.nan)])
    return base.Trajectory(times, values, _scenario().channel_names, {"inertia_ratio": rho})


def _splitting(params, rho, dt, duration) -> base.Trajectory:
    """Semi-implicit Euler on the sphere: the kick-drift-kick splitting's modified flow from
    the state kicked by h/2, its velocities read kicked back by h/2 (in §8's convention,
    θ from the upward vertical, p_θ = R² θ̇)."""
    times = error_models.run_times(dt, duration)
    radius, g = params.length * (1 + rho), params.g
    theta, theta_dot, phi, phi_dot = initial_state(params)
    c = phi_dot * math.sin(theta) ** 2
    up = math.pi - theta
    p_theta = -radius * radius * theta_dot + 0.5 * dt * g * radius * math.sin(up)
    field = exact.splitting_modified_field(dt, radius=radius, g=g, c=c)
    solution = solve_ivp(
        field,
        (0.0, times[-1]),
        [up, phi, p_theta],
        method="DOP853",
        t_eval=times,
        rtol=1e-11,
        atol=1e-12,
    )
    up, phi, p_theta = solution.y
    p_theta = p_theta - 0.5 * dt * g * radius * np.sin(up)
    down = np.pi - up
    return _samples(params, rho, times, down, -p_theta / radius**2, phi, c / np.sin(down) ** 2)


def _carried(params, rho, dt, duration, local_error) -> base.Trajectory:
    """The exact motion plus the local errors ``local_error(y_n)`` (shape (4, N), from the
    exact states) carried to every sample: e_N = Σ_{n<N} Φ(t_N) Φ(t_{n+1})⁻¹ ℓ_n."""
    values = tuple(sorted(params.as_dict().items()))
    times, y = _exact_motion(values, rho, dt, duration)
    sensitivity = _sensitivity(values, rho, dt, duration)
    local = local_error(y[:, :-1])
    pulled = np.einsum("nij,jn->ni", np.linalg.inv(sensitivity[1:]), local)
    summed = np.concatenate([np.zeros((1, 4)), np.cumsum(pulled, axis=0)])
    error = np.einsum("nij,nj->ni", sensitivity, summed)
    theta, phi, theta_dot, phi_dot = y + error.T
    return _samples(params, rho, times, theta, theta_dot, phi, phi_dot)


def _rk4_textbook(params, rho, dt, duration) -> base.Trajectory:
    """The classical RK4 step on the (θ, φ) ODE: its h⁵ and h⁶ local error terms."""

    def local(y):
        terms = exact_pendulum.local_error_series(
            exact_pendulum.rk4_step, _field(params, rho), list(y), RK4_SERIES_ORDER
        )
        return sum(terms[k] * dt**k for k in range(5, RK4_SERIES_ORDER + 1))

    return _carried(params, rho, dt, duration, local)


# MuJoCo's RK4 on a ball joint (4.x) is RK4 in the exponential chart at the step's start,
# q = q0 exp(ξ) with ξ' = dexp⁻¹_ξ(w) = w + ½ ξ × w + c(|ξ|²) ξ × (ξ × w): a Runge-Kutta-
# Munthe-Kaas method, fourth order (the claim mujoco-rk4-is-rkmk checks one step of it
# against MuJoCo's). Its local error, in powers of h, is that of these few lines on series.

_DEXP_COEFFICIENTS = (1 / 12, 1 / 720, 1 / 30240, 1 / 1209600)
"""(1 − (x/2) cot(x/2))/x² = Σ_k a_k x^(2k): the dexp⁻¹ (Bortz) coefficient's series."""

_RK4_A = ((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0))
_RK4_B = (1 / 6, 1 / 3, 1 / 3, 1 / 6)


def _quaternion_product(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return [
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ]


def _rotated(q, vector, *, inverse: bool = False):
    """R(q) v (or R(q)ᵀ v): q (0, v) q* for a unit quaternion."""
    conjugate = [q[0], -q[1], -q[2], -q[3]]
    first, last = (conjugate, q) if inverse else (q, conjugate)
    return _quaternion_product(_quaternion_product(first, [0.0 * vector[0], *vector]), last)[1:]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _exp(xi, order: int):
    """exp of the pure quaternion (0, ξ/2) for a series ξ with no h⁰ term: Σ u^k/k!."""
    u = [0.0 * xi[0], *(0.5 * component for component in xi)]
    term = [1.0 + 0.0 * xi[0], 0.0 * xi[0], 0.0 * xi[0], 0.0 * xi[0]]
    total = list(term)
    for k in range(1, order + 1):
        term = [component / k for component in _quaternion_product(term, u)]
        total = [a + b for a, b in zip(total, term, strict=True)]
    return total


def _ball_joint(params: SphericalParams, rho: float):
    """The ball joint's body dynamics: ẇ = τ/I, τ the gravity torque about the pivot in the
    body frame, I = m l² (1 + ρ) about the rod's perpendiculars (none about the rod: its
    component of ẇ is 0, as MuJoCo's to rounding)."""
    l, g = params.length, params.g

    def acceleration(q, w):
        gravity = _rotated(q, [0.0 * w[0], 0.0 * w[0], 0.0 * w[0] - g], inverse=True)
        scale = 1 / (l * (1 + rho))
        return [gravity[1] * scale, -gravity[0] * scale, 0.0 * w[0]]

    def flow(y):
        q, w = y[:4], y[4:]
        half = _quaternion_product(q, [0.0 * w[0], *w])
        return [0.5 * component for component in half] + acceleration(q, w)

    return acceleration, flow


def _rkmk_step(params: SphericalParams, rho: float, order: int):
    acceleration, _ = _ball_joint(params, rho)

    def step(field, y, h):
        q0, w0 = y[:4], y[4:]
        xis, ws, accelerations, rates = [], [w0], [acceleration(q0, w0)], [w0]
        for row in _RK4_A[1:]:
            xi = [h * sum(a * r[i] for a, r in zip(row, rates, strict=False)) for i in range(3)]
            w = [
                w0[i] + h * sum(a * d[i] for a, d in zip(row, accelerations, strict=False))
                for i in range(3)
            ]
            q = _quaternion_product(q0, _exp(xi, order))
            cross = _cross(xi, w)
            size = _dot(xi, xi)
            bortz = 0.0 * size
            for a in reversed(_DEXP_COEFFICIENTS):  # Horner in |ξ|²
                bortz = bortz * size + a
            twice = _cross(xi, cross)
            xis.append(xi)
            ws.append(w)
            accelerations.append(acceleration(q, w))
            rates.append([w[i] + 0.5 * cross[i] + bortz * twice[i] for i in range(3)])
        xi = [h * sum(b * r[i] for b, r in zip(_RK4_B, rates, strict=True)) for i in range(3)]
        q1 = _quaternion_product(q0, _exp(xi, order))
        w1 = [
            w0[i] + h * sum(b * d[i] for b, d in zip(_RK4_B, accelerations, strict=True))
            for i in range(3)
        ]
        return q1 + w1

    return step


def _bob(q, w, length: float):
    """The bob's position and velocity, R(q)(0, 0, −l) and R(q)(w × (0, 0, −l))."""
    arm = [0.0 * w[0], 0.0 * w[0], 0.0 * w[0] - length]
    return _rotated(q, arm) + _rotated(q, _cross(w, arm))


def _joint_state(trig, l: float, theta, phi, theta_dot, phi_dot):
    """The ball joint (q, w) of the bob at (θ, φ) moving at (θ̇, φ̇): q the rod's minimal
    rotation from the downward vertical, w = r × v / l² in the child frame. ``trig`` is
    ``math`` for floats, ``numpy`` for arrays (the same formulas either way)."""
    half = theta / 2
    sin, cos = trig.sin, trig.cos
    q = [cos(half), sin(half) * sin(phi), -sin(half) * cos(phi), 0 * theta]
    r = [l * sin(theta) * cos(phi), l * sin(theta) * sin(phi), -l * cos(theta)]
    v = [
        l * (theta_dot * cos(theta) * cos(phi) - sin(theta) * sin(phi) * phi_dot),
        l * (theta_dot * cos(theta) * sin(phi) + sin(theta) * cos(phi) * phi_dot),
        l * theta_dot * sin(theta),
    ]
    return q, _rotated(q, [component / (l * l) for component in _cross(r, v)], inverse=True)


def _polar(cartesian):
    """(θ, φ, θ̇, φ̇) of the bob from its (x, y, z, vx, vy, vz), arrays (as _polar_block)."""
    x, y, z, vx, vy, vz = cartesian
    rho2 = x * x + y * y
    rho = np.sqrt(rho2)
    return np.array(
        [
            np.arctan2(rho, -z),
            np.arctan2(y, x),
            (rho * vz - z * (x * vx + y * vy) / rho) / (rho2 + z * z),
            (x * vy - y * vx) / rho2,
        ]
    )


def _rk4_mujoco(params, rho, dt, duration) -> base.Trajectory:
    """MuJoCo's RK4 on the ball joint: its local error in the bob's position and velocity,
    from the exact states (the joint at the rod's minimal rotation from the vertical), into
    (θ, φ, θ̇, φ̇) by the polar map's derivative."""
    l, order = params.length, RK4_SERIES_ORDER
    _, flow = _ball_joint(params, rho)
    step = _rkmk_step(params, rho, order)

    def local(y):
        theta, phi, theta_dot, phi_dot = y
        q, w = _joint_state(np, l, theta, phi, theta_dot, phi_dot)
        start = [np.asarray(component, dtype=float) for component in (*q, *w)]
        h = exact_pendulum.StepSeries.step(order, theta.shape)
        numerical = step(None, [exact_pendulum.StepSeries.constant(s, order) for s in start], h)
        flowed = exact_pendulum.flow_series(flow, start, order)
        difference = [
            (a - b).coefficients
            for a, b in zip(
                _bob(numerical[:4], numerical[4:], l), _bob(flowed[:4], flowed[4:], l), strict=True
            )
        ]
        cartesian_error = np.array(
            [sum(d[k] * dt**k for k in range(5, order + 1)) for d in difference]
        )
        # The error lives at the step's end: the polar map's derivative is taken there.
        ends = _bob(flowed[:4], flowed[4:], l)
        base = np.array([sum(c.coefficients[k] * dt**k for k in range(order + 1)) for c in ends])
        # the polar map's derivative, by central differences at 1e-6 of each component's size
        steps = 1e-6 * np.array([l, l, l, *(np.max(np.abs(base[3:]), axis=1) + l)])[:, None]
        columns = []
        for j in range(6):
            change = _polar(base + np.eye(6)[j][:, None] * steps[j]) - _polar(
                base - np.eye(6)[j][:, None] * steps[j]
            )
            change[1] = (change[1] + np.pi) % (2 * np.pi) - np.pi  # φ across atan2's cut
            columns.append(change / (2 * steps[j]))
        derivative = np.stack(columns, axis=-1)  # (4, N, 6)
        return np.einsum("ink,kn->in", derivative, cartesian_error)

    return _carried(params, rho, dt, duration, local)


MODELS = {
    "splitting": _splitting,
    "rk4_textbook": _rk4_textbook,
    "rk4_mujoco": _rk4_mujoco,
}
"""Error model → its predicted samples."""


def _rounding_scale(name: str, params: SphericalParams) -> float:
    """The size of what an observable reads, at which a step's rounding is ε."""
    if name == "cone_drift":
        return math.pi
    if name == "energy_drift":
        v2 = params.length**2 * (
            params.theta_dot0**2 + (math.sin(params.theta0) * params.phi_dot0) ** 2
        )
        return 1 + v2 / (params.g * params.length)
    return 1.0  # relative, or relative to c


@functools.lru_cache(maxsize=1024)
def _predicted_errors(
    model: str, values: tuple, dt: float, duration: float, rho: float
) -> dict[str, float]:
    params = SphericalParams(**dict(values))
    scenario = _scenario()
    if model != "splitting" and model != "rk4_mujoco" and is_conical(params):
        # The cone is a fixed point of the (θ, φ) ODE: θ̈ = 0 and φ̈ = 0 at the conical
        # rate, and every stage of the step repeats the state's rates (claim
        # textbook-keeps-the-cone).
        return {name: 0.0 for name in scenario.observable_names}
    times, y = _exact_motion(values, rho, dt, duration)
    theta, phi, theta_dot, phi_dot = y
    return error_models.read_errors(
        scenario,
        params,
        MODELS[model](params, rho, dt, duration),
        _samples(params, rho, times, theta, theta_dot, phi, phi_dot),
        lambda name: _rounding_scale(name, params),
    )


# --- bands: each a prediction from the models above (mechval.scenarios.bands) ------------

DT_MAX = 0.01
"""s: the models' range, the report's coarsest step (every band is checked there)."""

MUJOCO_IMPLICITFAST = {"integrator": "implicitfast"}

_MODEL_WORDS = {
    "splitting": (
        "the exact solution of the kick–drift–kick splitting's modified Hamiltonian on the "
        "sphere, T(1 − h² g cos θ/(6R)) + V − (h²/24) g² sin²θ (θ from the upward "
        "vertical), from the state kicked by h/2, velocities read kicked back"
    ),
    "rk4_textbook": (
        "the exact motion plus the classical RK4 step's local error on the (θ, φ) ODE (its "
        "h⁵, h⁶ terms) carried along it by ∂y(t)/∂y0"
    ),
    "rk4_mujoco": (
        "the exact motion plus the local error of RK4 in the ball joint's exponential chart "
        "(its h⁵, h⁶ terms, from the bob's position and velocity) carried along it by "
        "∂y(t)/∂y0"
    ),
}

_REASONS = {
    "splitting": {
        "theta_min": "its turning points are the modified Hamiltonian's, off by O(h²), plus the "
        "Hermite bias of θ̇ read kicked back by (h/2)θ̈",
        "theta_max": "its turning points are the modified Hamiltonian's, off by O(h²), plus the "
        "Hermite bias of θ̇ read kicked back by (h/2)θ̈",
        "theta_period": "its θ period is the modified Hamiltonian's, second order in h",
        "apsidal_angle": "its apsidal advance is the modified Hamiltonian's, second order in h",
        "energy_drift": "it keeps a modified energy: E is off by the bounded first-order term "
        "of the half kick, not a drift",
        "cone_drift": "the half kick (h/2)θ̈ of gravity starts a nutation about the cone, first "
        "order in h",
    },
    "rk4": {
        "theta_min": "fourth order in h, its local error carried along the motion, plus the "
        "turning points' Hermite extraction error",
        "theta_max": "fourth order in h, its local error carried along the motion, plus the "
        "turning points' Hermite extraction error",
        "theta_period": "fourth order in h, its local error carried along the motion",
        "apsidal_angle": "fourth order in h, its local error carried along the motion",
        "energy_drift": "fourth order in h, its local error carried along the motion",
        "cone_drift": "fourth order in h, its local error carried along the motion (the "
        "textbook's (θ, φ) cone is a fixed point: 0)",
    },
}

_CLAIMS = {
    "splitting": {
        "theta_min": "engines-are-the-splitting",
        "theta_max": "engines-are-the-splitting",
        "theta_period": "euler-period-second-order",
        "apsidal_angle": "euler-apsidal-second-order",
        "energy_drift": "euler-energy-bounded",
        "cone_drift": "euler-cone-first-order",
    },
    "rk4": {
        "theta_min": "rk4-period-fourth-order",
        "theta_max": "rk4-period-fourth-order",
        "theta_period": "rk4-period-fourth-order",
        "apsidal_angle": "rk4-period-fourth-order",
        "energy_drift": "rk4-period-fourth-order",
        "cone_drift": "textbook-keeps-the-cone",
    },
}


ERROR_MODELS = error_models.ErrorModels("spherical", _predicted_errors, _MODEL_WORDS, DT_MAX)
predicted_error = ERROR_MODELS.predicted


_ENGINES = (
    ("mujoco", MUJOCO_EULER, "splitting", "MuJoCo's Euler (semi-implicit Euler on the ball joint)"),
    ("mujoco", MUJOCO_IMPLICITFAST, "splitting", "MuJoCo's implicitfast (Euler's step here)"),
    ("bullet", REDUCED, "splitting", "Bullet's spherical link (semi-implicit Euler)"),
    (
        "mujoco",
        MUJOCO_RK4,
        "rk4_mujoco",
        "MuJoCo's RK4 (RK4 in the ball joint's exponential chart)",
    ),
    ("textbook", RK4, "rk4_textbook", "RK4 on the (θ, φ) ODE"),
)

OBSERVABLES_BANDED = (
    "theta_min",
    "theta_max",
    "theta_period",
    "apsidal_angle",
    "energy_drift",
    "cone_drift",
)

BANDS = tuple(
    ERROR_MODELS.band(
        observable,
        engine,
        options,
        model,
        f"{who}: {_REASONS['splitting' if model == 'splitting' else 'rk4'][observable]}",
        _CLAIMS["splitting" if model == "splitting" else "rk4"][observable],
    )
    for engine, options, model, who in _ENGINES
    for observable in OBSERVABLES_BANDED
)
"""No band for the engines' angular_momentum: gravity has no vertical torque and the ball
joint's step keeps c to rounding (claim euler-keeps-c), which a band cannot certify with a
reference rounded at the same size."""


# --- claims: each cause and scaling the bands, notes and captions state, with its check --

CLAIM_DTS = (0.01, 0.005)
"""The claims' dt pair for a scaling in dt (a factor 2)."""

CLAIM_GENERAL = {"theta0": 1.0, "theta_dot0": 0.0, "phi_dot0": 2.0}
"""The report's general case."""

CLAIM_CONE = {"theta0": 1.0, "theta_dot0": 0.0, "phi_dot0": conical_rate(1.0)}
"""The report's conical case."""


def _setup(engine, options=None, dt=CLAIM_DTS[0], duration=10.0, case=CLAIM_GENERAL) -> Setup:
    return Setup(engine, dt, duration, dict(case), dict(options or {}))


def _is_the_splitting(records):
    """The engine's θ and φ are those of the kick-then-turn step, computed here in the world
    frame: ω += h (r × g)/(l²(1 + ρ)), then r turned about ω by h|ω|; to 1e-10 rad."""
    (record,) = records
    p, h = record.spec.validated_params(), record.spec.dt
    rho = record.model_info.get("inertia_ratio", 0.0)
    theta, theta_dot, phi, phi_dot = initial_state(p)
    l = p.length
    r = l * np.array(
        [math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), -math.cos(theta)]
    )
    v = l * np.array(
        [
            theta_dot * math.cos(theta) * math.cos(phi) - math.sin(theta) * math.sin(phi) * phi_dot,
            theta_dot * math.cos(theta) * math.sin(phi) + math.sin(theta) * math.cos(phi) * phi_dot,
            theta_dot * math.sin(theta),
        ]
    )
    omega = np.cross(r, v) / (l * l)
    gravity = np.array([0.0, 0.0, -p.g])
    trajectory = record.trajectory
    positions = np.empty((len(trajectory.times), 3))
    for k in range(len(positions)):
        positions[k] = r
        omega = omega + h * np.cross(r, gravity) / (l * l * (1 + rho))
        rate = np.linalg.norm(omega)
        axis, angle = omega / rate, h * rate
        r = (
            r * math.cos(angle)
            + np.cross(axis, r) * math.sin(angle)
            + axis * np.dot(axis, r) * (1 - math.cos(angle))
        )
    ours = np.arctan2(np.hypot(positions[:, 0], positions[:, 1]), -positions[:, 2])
    azimuth = measure.unwrapped_series(phi, np.arctan2(positions[:, 1], positions[:, 0]))
    difference = max(
        float(np.max(np.abs(ours - trajectory["theta"]))),
        float(np.max(np.abs(azimuth - trajectory["phi"]))),
    )
    return (
        difference <= 1e-10,
        f"largest |Δθ|, |Δφ| against the step computed here: {difference:.3g} rad",
    )


def _is_rkmk(records):
    """MuJoCo's RK4 on the ball joint is RK4 in the exponential chart (the model's step,
    run here on floats from each of the first 50 states): the next state's bob to 1e-12 m."""
    (record,) = records
    p, h = record.spec.validated_params(), record.spec.dt
    rho = record.model_info.get("inertia_ratio", 0.0)
    step = _rkmk_step(p, rho, 12)
    trajectory = record.trajectory
    theta, phi = trajectory["theta"], trajectory["phi"]
    rates = np.stack([trajectory["theta_dot"], trajectory["phi_dot"]])
    worst = 0.0
    l = p.length
    for k in range(50):
        # the joint at the minimal rotation to the bob (the step is the same at any spin)
        q, w = _joint_state(math, l, theta[k], phi[k], rates[0, k], rates[1, k])
        after = step(None, [np.float64(c) for c in (*q, *w)], h)
        bob = _bob(after[:4], after[4:], l)
        t1, f1 = theta[k + 1], phi[k + 1]
        target = [
            l * math.sin(t1) * math.cos(f1),
            l * math.sin(t1) * math.sin(f1),
            -l * math.cos(t1),
        ]
        worst = max(worst, max(abs(float(a) - b) for a, b in zip(bob[:3], target, strict=True)))
    return worst <= 1e-12, f"largest |Δr| of one step against MuJoCo's: {worst:.3g} m"


def _same_runs(records):
    """Both runs' channels bit for bit."""
    first, second = (record.trajectory.values for record in records)
    same = np.array_equal(first, second, equal_nan=True)
    return (
        same,
        "bit-identical" if same else f"largest difference {np.nanmax(np.abs(first - second)):.3g}",
    )


def _nutation_period(records):
    """The cone's nutation (θ's oscillation about θ0) has §8's small-oscillation period
    2π/√((g/(l cos θ0))(1 + 3 cos²θ0)), to 1 %."""
    (record,) = records
    p = record.spec.validated_params()
    trajectory = record.trajectory
    theta = trajectory["theta"]
    crossings = measure.crossing_times(
        trajectory.times, theta - float(np.mean(theta)), trajectory["theta_dot"]
    )
    period = measure.mean_period(crossings)
    cos0 = math.cos(p.theta0)
    exact_period = 2 * math.pi / math.sqrt(p.g / (p.length * cos0) * (1 + 3 * cos0 * cos0))
    ratio = period / exact_period
    return abs(ratio - 1) <= 0.01, f"nutation period {period:.6g} s against {exact_period:.6g} s"


def _step_claim(name: str, text: str, engine: str, options, judge, vary=None) -> Claim:
    """A claim on the step itself: ``judge`` reads the samples of one 2 s run at 2 ms (or of
    the pair ``vary`` makes)."""
    setup = _setup(engine, options, dt=2e-3, duration=2.0)
    return Claim(name, text, setup, vary, judge=judge, keep_trajectory=True)


CLAIMS = (
    _step_claim(
        "engines-are-the-splitting",
        "MuJoCo's Euler on the ball joint kicks the bob by gravity's torque, then turns the rod "
        "about its angular velocity: semi-implicit Euler on the sphere, to rounding",
        "mujoco",
        MUJOCO_EULER,
        _is_the_splitting,
    ),
    _step_claim(
        "engines-are-the-splitting-bullet",
        "Bullet's spherical link takes the same step as MuJoCo's Euler, to rounding",
        "bullet",
        REDUCED,
        _is_the_splitting,
    ),
    _step_claim(
        "implicitfast-is-euler",
        "MuJoCo's implicitfast takes Euler's step here (no damping, no actuators), bit for bit",
        "mujoco",
        MUJOCO_EULER,
        _same_runs,
        Vary("option:integrator", ("Euler", "implicitfast")),
    ),
    _step_claim(
        "bullet-iterations-do-not-enter",
        "Bullet's solver iterations do not enter a multibody spherical joint (no constraint "
        "rows): one iteration gives the same run bit for bit",
        "bullet",
        REDUCED,
        _same_runs,
        Vary("option:solver_iterations", (50, 1)),
    ),
    dt_order(
        "euler-period-second-order",
        "semi-implicit Euler's θ period error on the ball joint is second order in dt",
        _setup("mujoco", MUJOCO_EULER, duration=20.0),
        CLAIM_DTS,
        "theta_period",
        2,
    ),
    dt_order(
        "euler-apsidal-second-order",
        "semi-implicit Euler's apsidal angle error on the ball joint is second order in dt",
        _setup("mujoco", MUJOCO_EULER, duration=20.0),
        CLAIM_DTS,
        "apsidal_angle",
        2,
    ),
    Claim(
        "euler-energy-bounded",
        "semi-implicit Euler's energy error on the ball joint is bounded, not secular",
        _setup("mujoco", MUJOCO_EULER, dt=5e-3, duration=5.0),
        Vary("duration", (5.0, 20.0)),
        "energy_drift",
        Unchanged(0.05),
    ),
    dt_order(
        "euler-cone-first-order",
        "the engines' nutation about the cone is first order in dt (the half kick of gravity)",
        _setup("mujoco", MUJOCO_EULER, case=CLAIM_CONE),
        CLAIM_DTS,
        "cone_drift",
        1,
    ),
    Claim(
        "cone-nutation-period",
        "the engines' nutation about the cone has §8's small-oscillation period",
        _setup("mujoco", MUJOCO_EULER, dt=2e-3, duration=5.0, case=CLAIM_CONE),
        judge=_nutation_period,
        keep_trajectory=True,
    ),
    Claim(
        "euler-keeps-c",
        "gravity has no vertical torque and the ball joint's step keeps c = φ̇ sin²θ to rounding",
        _setup("mujoco", MUJOCO_EULER),
        Vary("dt", CLAIM_DTS),
        "angular_momentum",
        Between(0.0, 1e-12),
    ),
    Claim(
        "euler-keeps-c-bullet",
        "Bullet's spherical link keeps c = φ̇ sin²θ to rounding",
        _setup("bullet", REDUCED),
        Vary("dt", CLAIM_DTS),
        "angular_momentum",
        Between(0.0, 1e-12),
    ),
    Claim(
        "textbook-euler-drifts",
        "the textbook symplectic Euler in (θ, φ) is not symplectic: its energy error grows "
        "with the run",
        _setup("textbook", {"method": "symplectic_euler"}, dt=2e-3, duration=2.0),
        Vary("duration", (2.0, 8.0)),
        "energy_drift",
        Ratio(2.0, 1e3),
    ),
    Claim(
        "textbook-euler-c-drifts",
        "the textbook symplectic Euler in (θ, φ) lets c = φ̇ sin²θ drift far beyond rounding",
        _setup("textbook", {"method": "symplectic_euler"}, dt=2e-3, duration=2.0),
        observable="angular_momentum",
        expect=Between(1e-6, 1.0),
    ),
    Claim(
        "textbook-keeps-the-cone",
        "the cone is a fixed point of the (θ, φ) ODE that every textbook method keeps exactly",
        _setup("textbook", RK4, dt=2e-3, duration=2.0, case=CLAIM_CONE),
        Vary("option:method", ("rk4", "symplectic_euler", "explicit_euler", "velocity_verlet")),
        "cone_drift",
        Between(0.0, 0.0),
    ),
    dt_order(
        "rk4-period-fourth-order",
        "RK4's θ period error on the (θ, φ) ODE is fourth order in dt",
        _setup("textbook", RK4),
        CLAIM_DTS,
        "theta_period",
        4,
    ),
    dt_order(
        "mujoco-rk4-period-fourth-order",
        "MuJoCo's RK4 θ period error on the ball joint is fourth order in dt",
        _setup("mujoco", MUJOCO_RK4),
        CLAIM_DTS,
        "theta_period",
        4,
    ),
    Claim(
        "mujoco-rk4-is-rkmk",
        "MuJoCo's RK4 on the ball joint is RK4 in the exponential chart at each step's start "
        "(ξ' = dexp⁻¹_ξ(w)), one step to rounding",
        _setup("mujoco", MUJOCO_RK4, dt=5e-3, duration=0.5),
        judge=_is_rkmk,
        keep_trajectory=True,
    ),
    Claim(
        "compound-reference",
        "the compound reference absorbs the bob's own inertia: MuJoCo's RK4 θ period error "
        "stays RK4's with ρ = 1e-2",
        _setup("mujoco", MUJOCO_RK4, dt=5e-3),
        Vary("param:bob_inertia_ratio", (rod.POINT_INERTIA_RATIO, 1e-2)),
        "theta_period",
        Between(0.0, 1e-8),
    ),
)

NUISANCES = (
    rod.bob_inertia_nuisance(
        "the engines' bob has to be a body with some inertia (Bullet's spherical link is "
        "singular without); it stays spinless and the reference is the compound pendulum of "
        "the model's own ρ",
        engines=("mujoco", "bullet"),
        observables=("theta_period", "apsidal_angle"),
        dt=5e-3,
        duration=10.0,
        case=CLAIM_GENERAL,
    ),
)


QUADRATURE_READING = {"saturation": 0.01, "reference_bound": base.quadrature_bound(1e-13)}
"""What the θ period and the apsidal angle share: off by a percent, neither is where the
leading error term dominates; each exact value is a §8 quadrature, asked of quad to 1e-13
relative."""


class Spherical(base.Scenario):
    """The spherical pendulum: turning angles, θ period, apsidal angle, the conical pendulum."""

    name = "spherical"
    bands = BANDS
    claims = CLAIMS
    nuisances = NUISANCES
    version = "1"
    summary = "point mass on a rod with a ball joint; turning angles, apsides, cone (§8)"
    params_type = SphericalParams
    default_duration = 20.0
    builders = BUILDERS
    unsupported = {
        "pymunk": "pymunk is 2-D: the spherical pendulum's bob turns about the vertical, out of "
        "any one plane",
    }
    channels = CHANNELS
    observables = (
        base.ObservableSpec(
            "theta_min",
            "rad",
            "highest turning angle θ_min (where θ̇ turns up, on the Hermite cubic of θ and θ̇), "
            "the run's farthest from §8's root",
            _theta_min,
            requires=("theta", "theta_dot"),
        ),
        base.ObservableSpec(
            "theta_max",
            "rad",
            "lowest turning angle θ_max (where θ̇ turns down, on the Hermite cubic of θ and θ̇), "
            "the run's farthest from §8's root",
            _theta_max,
            requires=("theta", "theta_dot"),
        ),
        base.ObservableSpec(
            "theta_period",
            "s",
            "period of θ (lowest to lowest), from θ's Hermite-interpolated rising crossings "
            "of the middle of its exact range over all whole periods; not for the cone",
            _theta_period,
            requires=("theta", "theta_dot"),
            # The crossings' extraction error on exact samples of the general case: 5e-14 s
            # at 2 ms, 6e-13 s at 5 ms (tests); 2e-13 s keeps it out of RK4's order fits.
            convergence_floor=2e-13,
            **QUADRATURE_READING,
        ),
        base.ObservableSpec(
            "apsidal_angle",
            "rad",
            "azimuth advanced per θ period: φ at those crossings (Hermite in φ and φ̇), "
            "its mean advance over all whole periods; not for the cone",
            _apsidal_angle,
            requires=("theta", "theta_dot", "phi", "phi_dot"),
            # Extraction error on exact samples: 1.4e-13 rad at 2 ms, 3e-12 rad at 5 ms.
            convergence_floor=5e-13,
            **QUADRATURE_READING,
        ),
        base.ObservableSpec(
            "angular_momentum",
            "1",
            "max |φ̇ sin²θ − c| / |c|: the vertical angular momentum's largest relative drift",
            _angular_momentum,
            kind=base.Kind.DEVIATION,
            requires=("theta", "phi_dot"),
            # |φ̇ sin²θ − c| / |c| is rounded at size 1.
            reference_bound=base.curve_bound(lambda run: 1.0),
        ),
        base.ObservableSpec(
            "energy_drift",
            "1",
            "max |E(t) − E0| / (m g l), E from θ, θ̇, φ̇ (the compound bob included)",
            _energy_drift,
            kind=base.Kind.DEVIATION,
            # E/(m g l) is evaluated in floats at the size of its terms, |E0|/(m g l) + 1.
            reference_bound=base.curve_bound(_energy_scale),
        ),
        base.ObservableSpec(
            "tension",
            "1",
            "max |T − T_§8| / (m g), T_§8 = m v²/l + m g cos θ at the engine's own state: the "
            "joint force solve alone, without the trajectory's error",
            _tension,
            kind=base.Kind.DEVIATION,
            requires=("tension",),
        ),
        base.ObservableSpec(
            "cone_drift",
            "rad",
            "max |θ − θ0| of the conical case (θ̇0 = 0, φ̇0 = √(g/(l cos θ0)))",
            _cone_drift,
            kind=base.Kind.DEVIATION,
            requires=("theta",),
        ),
    )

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

    def energy(self, params: SphericalParams, trajectory: base.Trajectory) -> np.ndarray:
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
                        "symplectic Euler in (θ, φ), not symplectic there "
                        "(textbook-euler-drifts), blows up on the slowest rates' swings, which "
                        "pass nearest the pole: see the failures."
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
                        "oscillation period of §8 (claim cone-nutation-period); the textbook "
                        "ODE in (θ, φ) holds the cone as a fixed point "
                        "(textbook-keeps-the-cone)."
                    ),
                    exact=_exact_theta,
                ),
            ),
            dts=dts,
            convergence_cases=(GENERAL,),
            notes=NOTES,
        )
