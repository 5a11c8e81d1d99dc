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
from dataclasses import dataclass

import numpy as np

from mechval.analytic import pendulum as exact
from mechval.engines.bullet_engine import BulletModel
from mechval.engines.mujoco_engine import MujocoModel
from mechval.engines.pymunk_engine import PymunkModel
from mechval.engines.textbook import SecondOrderODE
from mechval.scenarios.base import (
    ChannelSpec,
    Comparison,
    ObservableSpec,
    Scenario,
    ScenarioParams,
    Trajectory,
)

# ρ = I/(m l²) of the bob's own inertia in each model. MuJoCo and Bullet's
# multibody take a point mass as near as MuJoCo allows (its bodies need I > 1e-15
# kg m²): at ρ ~ 1e-15 the bob stays on the point mass's separatrix to within the
# rounding of the initial conditions (ρ = 1e-9 had lifted it into a rotation).
# Bullet's point-to-point constraint needs a body inertia that is not tiny, so
# there the compound reference matters.
POINT_INERTIA_RATIO = 1e-15
SMALLEST_INERTIA = 2e-15
"""kg m²: above MuJoCo's mjMINVAL for the inertia of a moving body."""
# The smaller ρ, the worse conditioned Bullet's three p2p rows (lever l against
# inertia I) and the slower its PGS solve converges: at θ0 = 1, dt = 1 ms, default
# profile, ρ = 1e-3 / 1e-2 / 1e-1 gave tension residual 0.48 / 0.16 / 0.018 m g at
# the first step and period error 4.1e-4 / 2.9e-5 / 9.3e-6. 1e-3 keeps the bob close
# to a point mass (its √(1+ρ) period shift is in the reference either way).
BULLET_MAXIMAL_INERTIA_RATIO = 1e-3

THETA, THETA_DOT, TENSION, ROD_LENGTH, ENERGY = range(5)


@dataclass(frozen=True)
class PendulumParams(ScenarioParams):
    """Parameters of the pendulum; every one a finite number."""

    length: float = 1.0
    """Rod length l, pivot to the bob, m (> 0)."""
    mass: float = 1.0
    """Bob mass m, kg (> 0)."""
    g: float = 9.81
    """Gravitational acceleration, m/s² (> 0)."""
    theta0: float = 1.0
    """Initial angle from the downward vertical, rad."""
    omega0: float = 0.0
    """Initial angular velocity θ̇(0), rad/s."""

    def __post_init__(self):
        for name in ("length", "mass", "g"):
            self.require_positive(name, getattr(self, name))
        if exact.is_upright_at_rest(self.theta0, self.omega0):
            raise ValueError(
                f"parameter theta0 = {self.theta0!r} with omega0 = 0 is the unstable upright "
                "equilibrium, which has no period (choose |theta0| < pi or omega0 != 0)"
            )


def _unwrapped(previous: float, angle: float) -> float:
    """``angle`` shifted by a multiple of 2π to lie within π of ``previous``."""
    return previous + (angle - previous + math.pi) % (2 * math.pi) - math.pi


def _point_inertia(params: PendulumParams) -> float:
    """The bob's own moment of inertia in the reduced-coordinate models, kg m²."""
    return max(POINT_INERTIA_RATIO * params.mass * params.length**2, SMALLEST_INERTIA)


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

    def read_state(model, data, row):
        row[THETA] = data.qpos[0]
        row[THETA_DOT] = data.qvel[0]

    def read_sensors(model, data, row):
        # The force sensor gives the parent's force on the bob in the site frame,
        # which turns with the rod: +z points from the bob to the pivot.
        sensors = data.sensordata
        row[TENSION] = sensors[2]
        x, y, z = sensors[3], sensors[4], sensors[5]
        row[ROD_LENGTH] = math.sqrt(x * x + y * y + z * z)

    def read_rollout(model, states, sensordata, values):
        # Full-physics state: [time, qpos, qvel, ...]; sensors: force (3), position (3).
        values[:, THETA] = states[:, 1]
        values[:, THETA_DOT] = states[:, 2]
        values[:, TENSION] = sensordata[:, 2]
        x, y, z = sensordata[:, 3], sensordata[:, 4], sensordata[:, 5]
        values[:, ROD_LENGTH] = np.sqrt(x * x + y * y + z * z)  # as read_sensors, bit for bit

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_state=read_state,
        read_sensors=read_sensors,
        read_rollout=read_rollout,
        model_info={"inertia_ratio": inertia / (m * l * l)},
    )


# --- Bullet: a multibody revolute link, or a free body on a point-to-point joint ---


def build_bullet(p, client, params: PendulumParams, options) -> BulletModel:
    """The pendulum in Bullet, in the coordinates chosen by ``options["coordinates"]``."""
    p.setGravity(0, 0, -params.g, physicsClientId=client)
    if options["coordinates"] == "reduced":
        return _bullet_multibody(p, client, params)
    return _bullet_point_to_point(p, client, params)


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
    # Bullet's defaults are not physics: a velocity motor holds the joint, links damp.
    p.setJointMotorControl2(body, 0, p.VELOCITY_CONTROL, force=0, physicsClientId=client)
    for link in (-1, 0):
        p.changeDynamics(
            body, link, linearDamping=0, angularDamping=0, jointDamping=0, physicsClientId=client
        )
    p.changeDynamics(body, 0, localInertiaDiagonal=[inertia] * 3, physicsClientId=client)
    p.enableJointForceTorqueSensor(body, 0, True, physicsClientId=client)
    p.resetJointState(body, 0, params.theta0, params.omega0, physicsClientId=client)

    def read_state(row):
        theta, theta_dot, _, _ = p.getJointState(body, 0, physicsClientId=client)
        row[THETA] = theta
        row[THETA_DOT] = theta_dot
        position = p.getLinkState(body, 0, computeForwardKinematics=1, physicsClientId=client)[0]
        row[ROD_LENGTH] = math.sqrt(sum(c * c for c in position))

    def read_forces(row):
        # Joint reaction in the link frame, which turns with the rod: +z is bob → pivot.
        row[TENSION] = p.getJointState(body, 0, physicsClientId=client)[2][2]

    return BulletModel(read_state, read_forces, model_info={"inertia_ratio": inertia / (m * l * l)})


def _bullet_point_to_point(p, client, params: PendulumParams) -> BulletModel:
    l, m, theta0, omega0 = params.length, params.mass, params.theta0, params.omega0
    inertia = BULLET_MAXIMAL_INERTIA_RATIO * m * l * l
    anchor = p.createMultiBody(baseMass=0, basePosition=[0, 0, 0], physicsClientId=client)
    position = [l * math.sin(theta0), 0.0, -l * math.cos(theta0)]
    bob = p.createMultiBody(baseMass=m, basePosition=position, physicsClientId=client)
    p.changeDynamics(
        bob,
        -1,
        linearDamping=0,
        angularDamping=0,
        localInertiaDiagonal=[inertia] * 3,
        physicsClientId=client,
    )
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
    state = {"theta": theta0, "x": position[0], "z": position[2], "r": l}

    def read_state(row):
        (x, y, z), _ = p.getBasePositionAndOrientation(bob, physicsClientId=client)
        (vx, vy, vz), (wx, wy, wz) = p.getBaseVelocity(bob, physicsClientId=client)
        r2 = x * x + z * z
        state["theta"] = _unwrapped(state["theta"], math.atan2(x, -z))
        state.update(x=x, z=z, r=math.sqrt(r2 + y * y))
        row[THETA] = state["theta"]
        row[THETA_DOT] = (-z * vx + x * vz) / r2
        row[ROD_LENGTH] = state["r"]
        # The free bob's own energy: a stretched rod or a radial velocity shows here,
        # where E from θ and θ̇ with the nominal l would miss them.
        speed2, spin2 = vx * vx + vy * vy + vz * vz, wx * wx + wy * wy + wz * wz
        row[ENERGY] = 0.5 * m * speed2 + 0.5 * inertia * spin2 + m * params.g * z

    def read_forces(row):
        # Constraint force on the bob, world frame; tension is its part towards the pivot.
        fx, _, fz = p.getConstraintState(constraint, physicsClientId=client)
        row[TENSION] = -(fx * state["x"] + fz * state["z"]) / state["r"]

    return BulletModel(
        read_state, read_forces, model_info={"inertia_ratio": BULLET_MAXIMAL_INERTIA_RATIO}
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
    before = {"theta": theta0}

    def read_state(row):
        x, y = bob.position
        vx, vy = bob.velocity
        r2 = x * x + y * y
        before["theta"] = _unwrapped(before["theta"], math.atan2(x, -y))
        before.update(x=x, y=y, vx=vx, vy=vy, r=math.sqrt(r2))
        row[THETA] = before["theta"]
        row[THETA_DOT] = (-y * vx + x * vy) / r2
        row[ROD_LENGTH] = before["r"]
        spin = bob.angular_velocity
        row[ENERGY] = 0.5 * m * (vx * vx + vy * vy) + 0.5 * bob.moment * spin * spin + m * g * y

    def read_forces(row, dt):
        # pymunk's impulse is unsigned; the velocity change it caused, less gravity's,
        # points towards the pivot under tension and away from it under compression.
        vx, vy = bob.velocity
        outward = (vx - before["vx"]) * before["x"] + (vy - before["vy"] + g * dt) * before["y"]
        row[TENSION] = math.copysign(joint.impulse / dt, -outward)

    # The pin acts at the centre of mass: the bob's inertia does not enter the swing.
    return PymunkModel(read_state, read_forces, model_info={"inertia_ratio": 0.0})


# --- textbook: θ̈ = −(g/l) sin θ -------------------------------------------------------


def build_textbook(params: PendulumParams, options) -> SecondOrderODE:
    """The ODE in θ; no constraint force or rod exists in generalised coordinates."""
    stiffness = params.g / params.length

    def acceleration(q, v):
        return -stiffness * np.sin(q)

    def write_channels(q, v, row):
        row[THETA] = q[0]
        row[THETA_DOT] = v[0]
        row[TENSION] = math.nan
        row[ROD_LENGTH] = math.nan

    return SecondOrderODE(
        q0=np.array([params.theta0]),
        v0=np.array([params.omega0]),
        acceleration=acceleration,
        write_channels=write_channels,
        model_info={"inertia_ratio": 0.0},
    )


# --- observables -------------------------------------------------------------------


def _hermite_root(t0, t1, y0, y1, dy0, dy1) -> float:
    """Root in [t0, t1] of the cubic Hermite interpolant of y (values and slopes)."""
    h = t1 - t0
    # y(s) on s in [0, 1]: coefficients of the Hermite cubic.
    a = 2 * y0 - 2 * y1 + h * (dy0 + dy1)
    b = -3 * y0 + 3 * y1 - h * (2 * dy0 + dy1)
    c = h * dy0
    d = y0
    roots = np.roots([a, b, c, d]) if abs(a) > 1e-300 else np.roots([b, c, d])
    real = [r.real for r in roots if abs(r.imag) < 1e-9 and -1e-9 <= r.real <= 1 + 1e-9]
    if not real:  # the cubic missed: fall back to the chord
        return t0 + h * y0 / (y0 - y1)
    s = min(real, key=lambda r: abs(r - y0 / (y0 - y1)))
    return t0 + h * s


def crossing_times(times, y, dy, *, upward: bool = True) -> np.ndarray:
    """Times where y crosses 0 (upward or downward), by cubic Hermite interpolation.

    Using the slope dy as well as y keeps the interpolation error at O(dt⁴), below
    the error of every integrator measured here.
    """
    if upward:
        hits = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    else:
        hits = np.flatnonzero((y[:-1] > 0) & (y[1:] <= 0))
    return np.array(
        [_hermite_root(times[k], times[k + 1], y[k], y[k + 1], dy[k], dy[k + 1]) for k in hits]
    )


def measured_period(times, theta, theta_dot, regime: exact.PendulumRegime, centre: float):
    """Period from crossings over all whole periods of the run, or None with fewer than two.

    Oscillation: upward crossings of θ through the centre of the swing. Rotation:
    crossings of θ through the bottom, θ = centre + 2πn, once per turn.
    """
    if regime is exact.PendulumRegime.ROTATION:
        direction = 1.0 if theta[-1] >= theta[0] else -1.0  # the sense it turns in, net
        turns = np.floor(direction * (theta - centre) / (2 * np.pi))
        hits = np.flatnonzero(np.diff(turns) == 1)
        crossings = np.array(
            [
                _hermite_root(
                    times[k],
                    times[k + 1],
                    direction * (theta[k] - centre) - 2 * np.pi * turns[k + 1],
                    direction * (theta[k + 1] - centre) - 2 * np.pi * turns[k + 1],
                    direction * theta_dot[k],
                    direction * theta_dot[k + 1],
                )
                for k in hits
            ]
        )
    else:
        crossings = crossing_times(times, theta - centre, theta_dot)
    if len(crossings) < 2:
        return None
    return (crossings[-1] - crossings[0]) / (len(crossings) - 1)


def _largest_deviation(times: np.ndarray, deviation: np.ndarray) -> Comparison:
    """max |deviation| with where it happened and the median: a solver's start-up transient
    (Bullet's point-to-point rows take ~15 steps to converge) dominates the max alone."""
    worst = int(np.argmax(deviation))
    largest = float(deviation[worst])
    note = f"largest at t = {times[worst]:.4g} s; median {float(np.median(deviation)):.3g}"
    return Comparison.of(largest, 0.0, largest, note=note)


class Pendulum(Scenario):
    """The simple pendulum in its three regimes: oscillation, rotation, separatrix."""

    name = "pendulum"
    version = "2"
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
            "the bob; Bullet: joint reaction or point-to-point constraint force; pymunk: "
            "pin joint impulse/dt, signed from the velocity change); textbook integrators "
            "have no constraint force",
        ),
        ChannelSpec(
            "rod_length",
            "m",
            "distance pivot–bob from the bob's world position; the textbook integrators "
            "work in θ alone and have none",
        ),
        ChannelSpec(
            "energy",
            "J",
            "total mechanical energy from the free bob's world velocity, spin and height "
            "(Bullet maximal, pymunk), where the rod can stretch; reduced-coordinate models "
            "leave it out and E comes from θ and θ̇ exactly",
        ),
    )
    observables = (
        ObservableSpec(
            "period",
            "s",
            "period of the oscillation (or of one turn) from interpolated crossings over "
            "all whole periods of the run; not defined on the separatrix",
            # Rounding of ~2e4 steps accumulates to ~N·ε ≈ 4e-12 in θ at worst; the crossing
            # extraction itself is exact to 1e-14 s on exact samples (tests): 5e-13 s.
            convergence_floor=5e-13,
        ),
        ObservableSpec(
            "energy_drift",
            "1",
            "max |E(t) − E0| / (m g l): E from the free bob's own state where the model has "
            "one, from θ and θ̇ (compound bob included) in reduced coordinates",
        ),
        ObservableSpec(
            "tension",
            "1",
            "max |T(t) − T_exact(t)| / (m g), T_exact the exact solution's tension at the "
            "same time: the force as a user reads it, the trajectory's error included",
        ),
        ObservableSpec(
            "tension_residual",
            "1",
            "max |T − m(l θ̇² + g cos θ)| / (m g) at the engine's own state: the constraint "
            "force solve alone, without the trajectory's error",
        ),
        ObservableSpec("constraint_violation", "m", "max |r − l| of the distance pivot–bob"),
        ObservableSpec(
            "phase",
            "rad",
            "θ at the final time; the error is |θ − θ_exact| wrapped to [0, π]",
            # N·ε ≈ 4e-12 rad of accumulated rounding over ~2e4 steps, rounded up.
            convergence_floor=5e-12,
            # Past 1 rad the wrapped error no longer grows with dt: out of the asymptotic range.
            convergence_ceiling=1.0,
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
        return exact.motion(
            params.theta0,
            params.omega0,
            length=params.length,
            g=params.g,
            inertia_ratio=inertia_ratio,
        )

    @staticmethod
    def _measured_regime(reference: exact.PendulumMotion, theta: np.ndarray):
        """The regime the engine's motion shows. An oscillation whose energy grew until it
        went over the top is measured as the rotation it became (time per turn), so that
        its period error shows instead of going missing."""
        went_over = np.max(np.abs(theta - reference.centre)) >= np.pi
        if reference.regime is exact.PendulumRegime.OSCILLATION and went_over:
            return exact.PendulumRegime.ROTATION
        return reference.regime

    def _period(self, params, reference, times, theta, theta_dot) -> Comparison:
        """The period measured in the regime the engine shows, with what a reader must know."""
        point_mass = self.motion(params)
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
        regime = self._measured_regime(reference, theta)
        if regime is not reference.regime:
            notes.append(
                "the run gained enough energy to go over the top: measured as the time per "
                "turn of the rotation it became"
            )
        period = measured_period(times, theta, theta_dot, regime, reference.centre)
        if period is None:
            return Comparison.unavailable("fewer than two crossings in the run")
        return Comparison.of(period, reference.period, note="; ".join(notes))

    def energy(self, params: PendulumParams, trajectory: Trajectory) -> np.ndarray:
        """The engine's own energy where it has a free bob, else E from θ and θ̇."""
        if trajectory.has("energy"):
            return trajectory["energy"]
        rho = trajectory.model_info.get("inertia_ratio", 0.0)
        e = exact.energy(trajectory["theta"], trajectory["theta_dot"], params.length, params.g, rho)
        return self.energy_scale(params) * np.asarray(e)

    def energy_scale(self, params: PendulumParams) -> float:
        return params.mass * params.g * params.length

    def compare(self, params: PendulumParams, trajectory: Trajectory) -> dict[str, Comparison]:
        rho = trajectory.model_info.get("inertia_ratio", 0.0)
        reference = self.motion(params, rho)
        times, theta, theta_dot = trajectory.times, trajectory["theta"], trajectory["theta_dot"]
        results: dict[str, Comparison] = {}

        results["period"] = self._period(params, reference, times, theta, theta_dot)

        scale = self.energy_scale(params)
        drift = np.max(np.abs(self.energy(params, trajectory) / scale - reference.energy))
        results["energy_drift"] = Comparison.of(drift, 0.0, drift)

        if trajectory.has("tension"):
            tension = trajectory["tension"] / (params.mass * params.g)
            own_state = params.length * theta_dot**2 / params.g + np.cos(theta)
            for name, deviation in (
                ("tension", np.abs(tension - reference.tension_over_weight(times))),
                ("tension_residual", np.abs(tension - own_state)),
            ):
                results[name] = _largest_deviation(times, deviation)
        else:
            why = "no constraint force in this model (the textbook ODE is in θ alone)"
            results["tension"] = Comparison.unavailable(why)
            results["tension_residual"] = Comparison.unavailable(why)

        if trajectory.has("rod_length"):
            violation = np.max(np.abs(trajectory["rod_length"] - params.length))
            results["constraint_violation"] = Comparison.of(violation, 0.0, violation)
        else:
            results["constraint_violation"] = Comparison.unavailable(
                "no rod in this model (the textbook ODE is in θ alone)"
            )

        final, final_exact = theta[-1], float(reference.theta(times[-1]))
        wrapped = abs((final - final_exact + np.pi) % (2 * np.pi) - np.pi)
        unstable = reference.regime is exact.PendulumRegime.SEPARATRIX
        note = (
            "on the separatrix the exact motion creeps up to the top for ever; the smallest "
            "error decides whether a run falls back or goes over, so this measures that"
            if unstable
            else ""
        )
        results["phase"] = Comparison.of(final, final_exact, wrapped, relative=False, note=note)
        return results
