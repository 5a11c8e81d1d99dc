"""A mass on a linear spring with viscous damping, driven by F0 cos Ωt (PHYSICS.md §7).

    m ẍ = −k x − c ẋ + F0 cos Ωt,   ω² = k/m,  β = c/(2m).

Free motion (F0 = 0) is under-, critically or overdamped; a drive settles, once the free
transient has decayed, into the steady response B(Ω) cos(Ωt − δ(Ω)) whose amplitude peaks
at Ω_R = √(ω² − 2β²) (analytic/oscillator.py).

Models: MuJoCo, a slide joint whose own ``stiffness`` and ``damping`` are the spring and
the damper, driven by a ``motor`` actuator fed a control sequence (so the rollout runs it
too); Bullet, which has no joint spring, a prismatic link (reduced coordinates) or a free
body (floating-base multibody, pybullet's rigid body) with spring, damper and drive applied
as one force each step from the state at the step's start; pymunk, a ``DampedSpring`` of
rest length 0 from a static anchor at the equilibrium, the drive applied each step with
``apply_force_at_world_point``; textbook, the ODE with time carried as a second coordinate.
Every engine holds the drive constant over a step at its value at the step's start, as a
user feeding F(t_k) does; the textbook integrators evaluate it at each stage's own time.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mechval.analytic import oscillator as exact
from mechval.engines.base import no_forces, stacked
from mechval.engines.bullet_engine import BulletModel, free_multibody, set_inertia
from mechval.engines.contact import (
    bullet_spring_damper_force,
    mujoco_slide_spring,
    pymunk_damped_spring,
)
from mechval.engines.mujoco_engine import MujocoModel
from mechval.engines.pymunk_engine import PymunkModel
from mechval.engines.textbook import METHODS, SecondOrderODE
from mechval.scenarios import measure
from mechval.scenarios.bands import (
    EXPLICIT,
    MUJOCO_EULER,
    MUJOCO_RK4,
    REDUCED,
    RK4,
    SYMPLECTIC,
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
    param,
)
from mechval.scenarios.plan import Case, ReportPlan, Sweep, TimeSeries

X, V = range(2)

BODY_INERTIA = 1e-3
"""kg m²: the moments of inertia of the body in MuJoCo and Bullet, which it needs to be a
body; it slides without turning, so they enter no force."""

STEADY_RESOLUTION = 1e-4
"""The steady fit starts once the exact free transient is below this fraction of B: its
error is then at most about this (an error below it is an upper bound only). A linear
integrator's steady response at the samples is itself a sinusoid at Ω, so the fit's own
residual is what is left of the transient: it is printed in the note to show that."""

STEADY_PERIODS = 2
"""Fewest whole drive periods the steady fit needs after the transient has decayed."""


@dataclass(frozen=True)
class OscillatorParams(ScenarioParams):
    """Parameters of the driven damped oscillator; every one a finite number."""

    mass: float = param(1.0, "kg", "mass m (> 0)")
    stiffness: float = param(100.0, "N/m", "spring stiffness k (> 0): ω = √(k/m)")
    damping: float = param(2.0, "N s/m", "viscous damping c (>= 0) of the force −c ẋ: β = c/(2m)")
    x0: float = param(1.0, "m", "initial displacement from equilibrium")
    v0: float = param(0.0, "m/s", "initial velocity")
    force: float = param(0.0, "N", "drive amplitude F0 (>= 0) of the force F0 cos Ωt")
    drive: float = param(0.0, "rad/s", "drive angular frequency Ω (>= 0)")

    def __post_init__(self):
        self.require_positive("mass", self.mass)
        self.require_positive("stiffness", self.stiffness)
        for name in ("damping", "force", "drive"):
            self.require_nonnegative(name, getattr(self, name))

    @property
    def omega(self) -> float:
        """Natural angular frequency ω = √(k/m), rad/s."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def beta(self) -> float:
        """Damping rate β = c/(2m), 1/s."""
        return self.damping / (2 * self.mass)

    @property
    def forced(self) -> bool:
        """Whether a drive acts (F0 > 0)."""
        return self.force > 0

    def drive_force(self, times) -> np.ndarray:
        """F0 cos Ωt at ``times``, N."""
        return self.force * np.cos(self.drive * np.asarray(times, dtype=float))

    def drive_at(self, t: float) -> float:
        """F0 cos Ωt at one time, N (math.cos: a step loop's cost is per call)."""
        return self.force * math.cos(self.drive * t)


# --- MuJoCo: a slide joint with its own spring and damper, a motor for the drive ---------


def build_mujoco(params: OscillatorParams, options) -> MujocoModel:
    """A body on a slide joint along x (stiffness k, damping c) driven by a motor of gear 1,
    its control F0 cos Ωt_k over step k."""
    m, inertia = params.mass, BODY_INERTIA
    xml = f"""
<mujoco model="oscillator">
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="mass">
      <joint name="x" type="slide" axis="1 0 0"
             {mujoco_slide_spring(params.stiffness, params.damping)}/>
      <inertial pos="0 0 0" mass="{m!r}" diaginertia="{inertia!r} {inertia!r} {inertia!r}"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="drive" joint="x" gear="1"/>
  </actuator>
</mujoco>"""

    def initialise(model, data):
        data.qpos[0] = params.x0
        data.qvel[0] = params.v0

    def read_rollout(model, states, sensordata, values):
        # Full-physics state: [time, qpos, qvel, ...].
        values[:, X] = states[:, 1]
        values[:, V] = states[:, 2]

    def control(times):
        return params.drive_force(times)[:, np.newaxis]

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
        control=control,
    )


# --- Bullet: the spring, damper and drive as one explicit force per step -----------------


def build_bullet(p, client, params: OscillatorParams, options) -> BulletModel:
    """A prismatic link along x on a fixed base (``reduced``, forced by TORQUE_CONTROL on
    the joint), or a free body (``floating_base`` multibody or ``maximal`` rigid body,
    forced by applyExternalForce at its centre). Gravity is off, so a free body started on
    the x axis with forces along x stays on it."""
    m, k, c = params.mass, params.stiffness, params.damping
    dt = p.getPhysicsEngineParameters(physicsClientId=client)["fixedTimeStep"]
    p.setGravity(0, 0, 0, physicsClientId=client)
    coordinates = options["coordinates"]
    if coordinates == "reduced":
        body = p.createMultiBody(
            baseMass=0,
            basePosition=[0, 0, 0],
            linkMasses=[m],
            linkCollisionShapeIndices=[-1],
            linkVisualShapeIndices=[-1],
            linkPositions=[[0, 0, 0]],
            linkOrientations=[[0, 0, 0, 1]],
            linkInertialFramePositions=[[0, 0, 0]],
            linkInertialFrameOrientations=[[0, 0, 0, 1]],
            linkParentIndices=[0],
            linkJointTypes=[p.JOINT_PRISMATIC],
            linkJointAxis=[[1, 0, 0]],
            physicsClientId=client,
        )
        free_multibody(p, client, body)
        set_inertia(p, client, body, 0, m, [BODY_INERTIA] * 3)
        p.resetJointState(body, 0, params.x0, params.v0, physicsClientId=client)
    else:
        flag = {"useMaximalCoordinates": 1} if coordinates == "maximal" else {}
        body = p.createMultiBody(
            baseMass=m, basePosition=[params.x0, 0, 0], physicsClientId=client, **flag
        )
        free_multibody(p, client, body)
        set_inertia(p, client, body, -1, m, [BODY_INERTIA] * 3)
        p.resetBaseVelocity(body, [params.v0, 0, 0], [0, 0, 0], physicsClientId=client)
    clock = {"step": 0}

    def state() -> tuple[float, float]:
        if coordinates == "reduced":
            x, v, *_ = p.getJointState(body, 0, physicsClientId=client)
            return x, v
        (x, _, _), _ = p.getBasePositionAndOrientation(body, physicsClientId=client)
        (v, _, _), _ = p.getBaseVelocity(body, physicsClientId=client)
        return x, v

    def sample_and_apply_force():
        # The only hook before stepSimulation: sample the state, then apply the force of
        # this state and of the drive at t_k = k dt for the step about to be taken
        # (Bullet clears applied forces after each step).
        x, v = state()
        force = bullet_spring_damper_force(k, c, x, v) + params.drive_at(clock["step"] * dt)
        clock["step"] += 1
        if coordinates == "reduced":
            p.setJointMotorControl2(body, 0, p.TORQUE_CONTROL, force=force, physicsClientId=client)
        else:
            p.applyExternalForce(
                body, -1, [force, 0, 0], [x, 0, 0], p.WORLD_FRAME, physicsClientId=client
            )
        return x, v

    def derive(samples, force_samples, dt, values):
        values[:, [X, V]] = stacked(samples, 2)

    # No constraint or contact force to read.
    return BulletModel(sample_and_apply_force, no_forces, derive)


# --- pymunk: a DampedSpring from a static anchor, the drive applied each step -----------


def build_pymunk(pymunk, space, params: OscillatorParams, options) -> PymunkModel:
    """A body that cannot turn (moment inf) on a DampedSpring of rest length 0 from the
    static body's anchor at the equilibrium (0, 0). No groove: the spring's force is −k
    times the displacement vector and its damping acts along it, so a body started on the
    x axis moving along it stays on it exactly, and a groove joint would only add a
    velocity-level constraint (which dissipates, ENGINE_NOTES) that the physics does not
    have. The drive is applied before each step; pymunk resets forces after it."""
    body = pymunk.Body(params.mass, math.inf)
    body.position = (params.x0, 0.0)
    body.velocity = (params.v0, 0.0)
    spring = pymunk.DampedSpring(
        space.static_body,
        body,
        (0.0, 0.0),
        (0.0, 0.0),
        **pymunk_damped_spring(params.stiffness, params.damping),
    )
    space.add(body, spring)
    clock = {"step": 0}

    def sample_and_apply_force():
        x, v = body.position.x, body.velocity.x
        # The space knows dt after its first step (0 before it: t_0 = 0 needs none).
        force = params.drive_at(clock["step"] * space.current_time_step)
        clock["step"] += 1
        body.apply_force_at_world_point((force, 0.0), body.position)
        return x, v

    def derive(samples, force_samples, dt, values):
        values[:, [X, V]] = stacked(samples, 2)

    return PymunkModel(sample_and_apply_force, no_forces, derive)


# --- textbook: ẍ = (F0 cos Ωt − c ẋ − k x)/m, with t as a coordinate ----------------------


def build_textbook(params: OscillatorParams, options) -> SecondOrderODE:
    """The ODE in q = (x, t), q̇ = (ẋ, 1): the acceleration depends on t, and the methods
    take a(q, q̇) only, so time is carried as a second coordinate whose velocity is 1 and
    whose acceleration is 0, which every method integrates exactly (up to the rounding of
    t + h): each stage then sees the drive at its own time."""
    m, k, c = params.mass, params.stiffness, params.damping

    def acceleration(q, v):
        x, t = q
        return np.array([(params.drive_at(t) - c * v[0] - k * x) / m, 0.0])

    def channels(q, v, values):
        values[:, X] = q[:, 0]
        values[:, V] = v[:, 0]

    return SecondOrderODE(
        q0=np.array([params.x0, 0.0]),
        v0=np.array([params.v0, 1.0]),
        acceleration=acceleration,
        channels=channels,
    )


# --- the exact motion ------------------------------------------------------------------


@dataclass(frozen=True)
class ExactOscillator:
    """The exact motion of a run's params (analytic/oscillator.py)."""

    params: OscillatorParams
    """The run's parameters."""

    @property
    def regime(self) -> exact.DampingRegime:
        """Under-, critically or overdamped."""
        return exact.damping_regime(self.params.omega, self.params.beta)

    @property
    def damped_frequency(self) -> float:
        """√(ω² − β²), rad/s (underdamped only)."""
        omega, beta = self.params.omega, self.params.beta
        return math.sqrt((omega - beta) * (omega + beta))

    def steady(self) -> exact.SteadyResponse:
        """B(Ω) and δ(Ω) of the steady response."""
        p = self.params
        return exact.steady_response(p.omega, p.beta, p.drive, force_amplitude=p.force, mass=p.mass)

    def resonance(self) -> exact.Resonance:
        """Ω_R and B_max."""
        p = self.params
        return exact.resonance(p.omega, p.beta, force_amplitude=p.force, mass=p.mass)

    def motion(self, times) -> exact.ForcedMotion:
        """x, ẋ and the particular solution at ``times``."""
        p = self.params
        return exact.forced_response(
            times,
            p.omega,
            p.beta,
            p.x0,
            p.v0,
            drive_frequency=p.drive,
            force_amplitude=p.force,
            mass=p.mass,
        )

    def transient(self, times) -> np.ndarray:
        """The free motion x − x_p that the drive's steady response leaves, from
        (x0 − x_p(0), v0 − ẋ_p(0)), formed on its own (no cancellation of x and x_p)."""
        p = self.params
        start = self.motion(0.0)
        return np.asarray(
            exact.free_response(
                times,
                p.omega,
                p.beta,
                p.x0 - float(start.x_particular),
                p.v0 - float(start.v_particular),
            ).x
        )


# --- observables -------------------------------------------------------------------

FORCED = "the run is driven (force > 0): the motion is not the free damped oscillation"
NOT_DRIVEN = "no drive (force = 0): there is no steady forced response"


def _free_oscillation(run: Measurement) -> str | None:
    """Why the run has no free oscillation to measure, or None."""
    if run.params.forced:
        return FORCED
    regime = run.reference.regime
    if regime is not exact.DampingRegime.UNDERDAMPED:
        named = "critically damped" if regime is exact.DampingRegime.CRITICAL else "overdamped"
        return f"{named} motion: x crosses 0 at most once, there is nothing periodic"
    if run.params.x0 == 0 and run.params.v0 == 0:
        return "released at rest at equilibrium: no motion"
    return None


def _frequency(run: Measurement) -> Comparison:
    why = _free_oscillation(run)
    if why is not None:
        return Comparison.unavailable(why)
    trajectory = run.trajectory
    period = measure.oscillation_period(trajectory.times, trajectory["x"], trajectory["v"])
    if period is None:
        return Comparison.unavailable("fewer than two upward crossings of x = 0 in the run")
    return measure.relative(2 * math.pi / period, run.reference.damped_frequency)


def _decay_rate(run: Measurement) -> Comparison:
    why = _free_oscillation(run)
    if why is not None:
        return Comparison.unavailable(why)
    times, x = run.trajectory.times, run.trajectory["x"]
    found = sorted(measure.extrema(times, x, maxima=True) + measure.extrema(times, x, maxima=False))
    rate = measure.decay_rate([e.time for e in found], [e.value for e in found])
    if rate is None:
        return Comparison.unavailable("fewer than two extrema of x in the run")
    return measure.relative(rate, run.params.beta, note=f"from {len(found)} extrema")


class SteadyWindow(NamedTuple):
    """The samples the steady response is fitted on."""

    start: int
    """Index of the window's first sample."""
    periods: int
    """Whole drive periods it spans, up to the run's last sample."""
    settled: float
    """From when the exact transient stays below STEADY_RESOLUTION · B, s."""


def steady_window(run: Measurement) -> SteadyWindow | str:
    """The last whole drive periods of the run after the exact transient has fallen below
    STEADY_RESOLUTION · B (chosen from β through the exact transient, so that the fit is
    not spoilt by it); or why there is none."""
    params, reference = run.params, run.reference
    if not params.forced:
        return NOT_DRIVEN
    if params.drive == 0:
        return (
            "a constant force (drive = 0): its steady state is a static deflection, not a sinusoid"
        )
    if params.beta == 0 and params.drive == params.omega:
        return "undamped resonance (damping = 0, drive = ω): no steady state, x grows as t"
    times = run.trajectory.times
    amplitude = float(reference.steady().amplitude)
    threshold = STEADY_RESOLUTION * amplitude
    settled = measure.rest_time(times, np.abs(reference.transient(times)), threshold)
    period = 2 * math.pi / params.drive
    if settled is None:
        return (
            f"the exact transient does not fall below {STEADY_RESOLUTION:g} B in the run "
            f"(it decays as e^(−βt), β = {params.beta:g}/s): no steady window"
        )
    start, periods = measure.whole_periods(times, settled, period)
    if periods < STEADY_PERIODS:
        return (
            f"the exact transient falls below {STEADY_RESOLUTION:g} B only at t = "
            f"{settled:.3g} s, leaving {periods} whole drive period(s) of the run "
            f"(at least {STEADY_PERIODS} needed)"
        )
    return SteadyWindow(start, periods, settled)


def _steady(run: Measurement) -> tuple[measure.Sinusoid | None, str]:
    """(fit, note) of the steady window, or (None, why)."""
    window = steady_window(run)
    if isinstance(window, str):
        return None, window
    start, periods, settled = window
    times, x = run.trajectory.times, run.trajectory["x"]
    fit = measure.fit_sinusoid(times[start:], x[start:], run.params.drive)
    note = (
        f"fitted over the last {periods} drive periods, from t = {times[start]:.4g} s; the "
        f"exact transient e^(−βt)·(initial) is below {STEADY_RESOLUTION:g} B from "
        f"t = {settled:.4g} s; fit residual {fit.residual / max(fit.amplitude, 1e-300):.2g} B "
        "RMS"
    )
    return fit, note


def _amplitude(run: Measurement) -> Comparison:
    fit, note = _steady(run)
    if fit is None:
        return Comparison.unavailable(note)
    comparison = measure.relative(fit.amplitude, float(run.reference.steady().amplitude))
    if comparison.rel_error <= STEADY_RESOLUTION:
        note += f"; at the window's resolution ({STEADY_RESOLUTION:g} B): an upper bound only"
    return comparison._replace(note=note)


def _phase_lag(run: Measurement) -> Comparison:
    fit, note = _steady(run)
    if fit is None:
        return Comparison.unavailable(note)
    return measure.angle(fit.lag, float(run.reference.steady().phase_lag), note=note)


def _energy_balance(run: Measurement) -> Comparison:
    params, trajectory = run.params, run.trajectory
    if not params.forced:
        return Comparison.unavailable("no drive (force = 0): no work to balance")
    times, v = trajectory.times, trajectory["v"]
    balance = measure.energy_balance(
        times,
        params.drive_force(times) * v,
        params.damping * v * v,
        run.scenario.energy(params, trajectory),
    )
    work = abs(float(balance.supplied[-1]))
    if work == 0:
        return Comparison.unavailable("the drive did no work over the run")
    note = (
        f"work of the drive {balance.supplied[-1]:.6g} J, dissipated "
        f"{balance.dissipated[-1]:.6g} J, change of energy {balance.change[-1]:.6g} J "
        "(Simpson's rule on the samples)"
    )
    return measure.deviation(times, np.abs(balance.residual) / work, note=note)


# --- the report's plan -------------------------------------------------------------

PHYSICS = {"mass": 1.0, "stiffness": 100.0, "damping": 2.0}
"""m = 1 kg, k = 100 N/m (ω = 10 rad/s), c = 2 N s/m (β = 1/s, ζ = β/ω = 0.1)."""

DRIVE_FORCE = 10.0
"""F0 of the driven runs, N: B_max = F0/(2mβ√(ω² − β²)) ≈ 0.503 m at ζ = 0.1."""

RESONANCE_DRIVE = math.sqrt(PHYSICS["stiffness"] / PHYSICS["mass"] - 2 * 1.0**2)
"""Ω_R = √(ω² − 2β²) = √98 rad/s of :data:`PHYSICS` (β = 1/s)."""


def free(label: str, damping: float) -> Case:
    """Released from x0 = 1 m at rest, undriven, with damping c."""
    return Case(label, {**PHYSICS, "damping": damping, "x0": 1.0, "v0": 0.0, "force": 0.0})


UNDERDAMPED = free("free, underdamped ζ = 0.1", PHYSICS["damping"])
CRITICAL = free("free, critically damped ζ = 1", 20.0)
OVERDAMPED = free("free, overdamped ζ = 2.5", 50.0)
DRIVEN = {**PHYSICS, "x0": 0.0, "v0": 0.0, "force": DRIVE_FORCE}
"""Driven from rest at equilibrium; the sweeps vary the drive."""
RESONANT = Case("driven at Ω_R = √98 rad/s from rest", {**DRIVEN, "drive": RESONANCE_DRIVE})

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"integrator": "implicit"}),
    ("mujoco", {"integrator": "implicitfast"}),
    ("mujoco", {"integrator": "RK4"}),
    ("bullet", {}),
    ("bullet", {"coordinates": "maximal"}),
    ("pymunk", {}),
    ("textbook", {}),
    *(("textbook", {"method": method}) for method in METHODS),
)
"""Each engine's default profile first, then what matters for a spring and a damper: the
MuJoCo integrators (Euler integrates joint damping implicitly, as implicit and
implicitfast do; RK4 explicitly), Bullet's rigid body beside its multibody, the four
textbook methods."""

SWEEP_OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"integrator": "RK4"}),
    ("bullet", {}),
    ("pymunk", {}),
    ("textbook", {}),
)
"""The resonance curve's option sets: the default profiles and MuJoCo's RK4 (its drive is
held over each step as Euler's is). MuJoCo's implicit integrators and Bullet's rigid body
give the default profiles' numbers here (the tables show it); the textbook's RK4 runs the
table cases only, its steps cost most."""

DRIVES = (6.0, 8.0, 9.0, 9.5, 9.8, 9.9, 10.0, 10.5, 11.0, 12.0, 14.0)
"""Ω of the resonance curve, rad/s: 0.1 rad/s apart (a tenth of β) about Ω_R ≈ 9.90, where
the peak is fitted; 6 rad/s leaves two whole drive periods after the transient."""


def _amplitude_of(params: OscillatorParams) -> float:
    return float(ExactOscillator(params).steady().amplitude)


def _phase_lag_of(params: OscillatorParams) -> float:
    return float(ExactOscillator(params).steady().phase_lag)


def _exact_x(params: OscillatorParams, times: np.ndarray) -> np.ndarray:
    return np.asarray(ExactOscillator(params).motion(times).x)


# --- bands: what a careful user should expect of each engine (mechval.scenarios.bands) ---

_OSCILLATOR_DT = 2e-3
"""The oscillator's report dt, s: its bands are stated there (ω = 10 rad/s, ζ = 0.1)."""


def _oscillator(observable: str, engine: str, options, tolerance, order, reason) -> Band:
    return Band(
        "oscillator",
        observable,
        engine,
        tolerance,
        reason,
        options,
        dt_max=2 * _OSCILLATOR_DT,
        order=order,
        at_dt=_OSCILLATOR_DT,
    )


_SEMI_IMPLICIT = (
    ("textbook", SYMPLECTIC),
    ("mujoco", MUJOCO_EULER),
    ("bullet", REDUCED),
    ("pymunk", {}),
)
"""Symplectic (semi-implicit) Euler: the textbook method, MuJoCo's Euler, Bullet's
multibody and pymunk's body update."""

BANDS = (
    *(
        _oscillator(
            "frequency",
            engine,
            options,
            3e-3,
            1,
            "semi-implicit Euler with damping is first order in the frequency: the damper's "
            "force at the old velocity shifts ω_d by about ζ ω h / 2 = 1e-3 (ζ = 0.1, "
            "ω = 10 rad/s, h = 2 ms)",
        )
        for engine, options in _SEMI_IMPLICIT
    ),
    *(
        _oscillator(
            "decay_rate",
            engine,
            options,
            5e-3,
            1,
            "semi-implicit Euler's damping at the old velocity is first order: decay rate "
            "off by about ω h / 2 of ζ ω, 1e-2 at worst; pymunk's damped spring is applied "
            "implicitly",
        )
        for engine, options in _SEMI_IMPLICIT
    ),
    _oscillator(
        "frequency",
        "textbook",
        EXPLICIT,
        5e-3,
        1,
        "explicit Euler: first order, frequency off by O(ω h) = 2e-2 of which the symmetric "
        "part cancels to about 2e-3",
    ),
    _oscillator(
        "decay_rate",
        "textbook",
        EXPLICIT,
        0.15,
        1,
        "explicit Euler grows an undamped amplitude by √(1 + (ω h)²) per step, a growth "
        "rate ω² h / 2 = 0.1 /s that the damping's ζ ω = 1 /s must overcome: a decay rate "
        "0.1 too slow, relative 0.1",
    ),
    *(
        _oscillator(
            observable,
            engine,
            options,
            1e-7,
            4,
            "RK4: errors O((ω h)⁴) = 1.6e-7 per radian of phase, the frequency and decay "
            "rate far better than that: 1e-7",
        )
        for observable in ("frequency", "decay_rate")
        for engine, options in (("textbook", RK4), ("mujoco", MUJOCO_RK4))
    ),
)

BANDS += (
    *(
        _oscillator(
            "amplitude",
            engine,
            options,
            5e-3,
            1,
            "semi-implicit Euler takes the damper's force at the old velocity: the effective "
            "damping, and the resonant amplitude B ∝ 1/(c Ω), are off at first order, about "
            "ω h / 2 = 1e-2 at worst, 1e-3 measured in the frequency",
        )
        for engine, options in _SEMI_IMPLICIT
    ),
    *(
        _oscillator(
            "amplitude",
            engine,
            options,
            3e-4,
            0,
            "RK4's steady response is exact to O((Ω h)⁴) = 1.6e-7; the steady fit resolves "
            "B only to 1e-4 (what is left of the transient, STEADY_RESOLUTION): 3e-4",
        )
        for engine, options in (("textbook", RK4), ("mujoco", MUJOCO_RK4))
    ),
    _oscillator(
        "energy_balance",
        "textbook",
        RK4,
        1e-7,
        4,
        "work, dissipation and energy balance for the exact motion; RK4's trajectory is off "
        "by O((ω h)⁴) = 1.6e-7 of a radian's motion, and Simpson's rule on its samples is "
        "fourth order too",
    ),
    *(
        _oscillator(
            "energy_balance",
            "textbook",
            method,
            tolerance,
            1,
            why,
        )
        for method, tolerance, why in (
            (
                SYMPLECTIC,
                5e-3,
                "symplectic Euler's energy is off by O(ω h) without secular growth: the "
                "balance is off by about ω h / 2 = 1e-2 of the energy at worst",
            ),
            (
                EXPLICIT,
                0.2,
                "explicit Euler gains energy at the rate ω² h / 2 = 0.1 /s of the energy: "
                "about 10 % of the drive's work over the run",
            ),
        )
    ),
)


class Oscillator(Scenario):
    """The damped, driven linear oscillator: free regimes, resonance curve, energy."""

    name = "oscillator"
    bands = BANDS
    version = "1"
    summary = "mass on a spring and damper driven by F0 cos Ωt; free regimes and resonance (§7)"
    params_type = OscillatorParams
    default_duration = 12.0
    channels = (
        ChannelSpec("x", "m", "displacement from equilibrium along the spring"),
        ChannelSpec("v", "m/s", "velocity ẋ"),
    )
    observables = (
        ObservableSpec(
            "frequency",
            "rad/s",
            "damped angular frequency 2π/T from upward crossings of x = 0 over all whole "
            "periods, against √(ω² − β²); free underdamped motion only",
            _frequency,
            requires=("x", "v"),
            # The Hermite crossings give 2e-12 rad/s on exact samples at dt = 2 ms and
            # 2e-10 at 4 ms (tests); RK4's own error at 2 ms is ~1e-8 rad/s.
            convergence_floor=1e-11,
            saturation=0.05,
        ),
        ObservableSpec(
            "decay_rate",
            "1/s",
            "β from a least-squares line through log|x| at every extremum (all lie on "
            "C e^(−βt) exactly), against c/(2m); free underdamped motion only",
            _decay_rate,
            requires=("x",),
            # The extrema's parabolic vertices give 2e-9 /s on exact samples at dt = 2 ms
            # (2.5e-8 at 4 ms, tests): RK4's 8e-9 at 2 ms is the last point above it.
            convergence_floor=3e-9,
            saturation=0.05,
        ),
        ObservableSpec(
            "amplitude",
            "m",
            "steady amplitude B of a least-squares sinusoid at Ω fitted to x over the last "
            f"whole drive periods after the exact transient is below {STEADY_RESOLUTION:g} B, "
            "against B(Ω) = (F0/m)/√((ω² − Ω²)² + 4β²Ω²)",
            _amplitude,
            requires=("x",),
        ),
        ObservableSpec(
            "phase_lag",
            "rad",
            "lag δ of the same fit behind the drive's cos Ωt, against atan2(2βΩ, ω² − Ω²)",
            _phase_lag,
            kind=Kind.ANGLE,
            requires=("x",),
        ),
        ObservableSpec(
            "energy_balance",
            "1",
            "largest |W − D − ΔE| over the run relative to the drive's total work W, with "
            "W = ∫ F0 cos(Ωt) ẋ dt and D = ∫ c ẋ² dt by Simpson's rule on the samples and "
            "ΔE the change of ½mẋ² + ½kx²: 0 for the exact motion",
            _energy_balance,
            kind=Kind.DEVIATION,
            requires=("x", "v"),
        ),
    )
    builders = {
        "mujoco": build_mujoco,
        "bullet": build_bullet,
        "pymunk": build_pymunk,
        "textbook": build_textbook,
    }

    def reference(self, params: OscillatorParams, model_info: Mapping[str, float]):
        return ExactOscillator(params)

    def initial_channels(self, params: OscillatorParams) -> Mapping[str, float]:
        return {"x": params.x0, "v": params.v0}

    def energy(self, params: OscillatorParams, trajectory: Trajectory) -> np.ndarray:
        """½ m ẋ² + ½ k x² (the spring's energy and the kinetic)."""
        x, v = trajectory["x"], trajectory["v"]
        return 0.5 * params.mass * v * v + 0.5 * params.stiffness * x * x

    def energy_scale(self, params: OscillatorParams) -> float:
        """The larger of the initial energy and the steady response's ½(k + mΩ²)B²; at the
        undamped resonance (B infinite) the secular motion's energy after 100 periods; the
        smallest normal float if nothing moves (which every engine keeps exactly)."""
        initial = 0.5 * params.mass * params.v0**2 + 0.5 * params.stiffness * params.x0**2
        steady = 0.0
        if params.forced:
            if params.beta == 0 and params.drive == params.omega:
                time = 100 * 2 * math.pi / params.omega
                steady = params.force**2 * time**2 / (8 * params.mass)
            else:
                amplitude = _amplitude_of(params)
                steady = 0.5 * (params.stiffness + params.mass * params.drive**2) * amplitude**2
        return max(initial, steady, np.finfo(float).tiny)

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: the free underdamped and the resonant case, the resonance curve through 11
        drives, the three free regimes over time, dt = 2 ms, 12 s each (the transient
        below 1e-4 B by about 9.5 s), and dt from 8 to 2 ms for the free case. Quick: the
        default profiles, three drives about the peak, dt = 4 ms."""
        if quick:
            option_sets = tuple(s for s in OPTION_SETS if not s[1])
            sweep_sets = None
            drives: tuple[float, ...] = (9.7, 9.9, 10.1)
            dt, dts = 4e-3, ()
        else:
            option_sets, sweep_sets, drives = OPTION_SETS, SWEEP_OPTION_SETS, DRIVES
            dt, dts = 2e-3, (8e-3, 4e-3, 2e-3)
        sweep = {
            "param": "drive",
            "values": drives,
            "base": DRIVEN,
            "option_sets": sweep_sets,
        }
        return ReportPlan(
            option_sets=option_sets,
            dt=dt,
            duration=12.0,
            cases=(UNDERDAMPED, RESONANT),
            figure_case=RESONANT,
            sweeps=(
                Sweep(
                    "amplitude",
                    title="Resonance curve: steady amplitude against drive frequency",
                    caption=(
                        "The steady amplitude B(Ω) at ζ = 0.1 peaks at Ω_R = √(ω² − 2β²) "
                        "≈ 9.90 rad/s with B_max = F0/(2mβ√(ω² − β²)) ≈ 0.503 m. The peak "
                        "table fits each option set's peak through its three highest "
                        "points: an engine whose effective damping differs from c moves "
                        "B_max by the same fraction, a frequency error moves Ω_R."
                    ),
                    exact=_amplitude_of,
                    peak=True,
                    **sweep,
                ),
                Sweep(
                    "phase_lag",
                    title="Resonance curve: phase lag against drive frequency",
                    caption=(
                        "The lag δ(Ω) of the response behind the drive rises from 0 through "
                        "π/2 at Ω = ω to π. Each engine's lag error is that of its "
                        "one-step map (measured at Ω_R, dt = 2 ms, Ω dt/2 = 0.0099): the "
                        "drive held over each step at its value at the step's start lags "
                        "by +Ω dt/2 (MuJoCo RK4 +0.0099, Euler +0.0097, its implicit "
                        "damper); the symplectic-Euler position update after the kick "
                        "adds −Ω dt (Bullet, textbook: −0.0099); Chipmunk moves before it "
                        "kicks: +3Ω dt/2 (pymunk +0.0297)."
                    ),
                    exact=_phase_lag_of,
                    **sweep,
                ),
            ),
            time_series=(
                TimeSeries(
                    "x",
                    "Free motion in the three damping regimes",
                    (
                        "x(t) released from 1 m at rest: underdamped (ζ = 0.1), critically "
                        "damped (ζ = 1, the fastest return without overshoot) and "
                        "overdamped (ζ = 2.5), each panel against its exact solution."
                    ),
                    exact=_exact_x,
                    cases=(UNDERDAMPED, CRITICAL, OVERDAMPED),
                ),
            ),
            dts=dts,
            convergence_cases=(UNDERDAMPED,) if dts else (),
            notes=NOTES,
        )


NOTES = (
    "Models. MuJoCo: a slide joint whose own stiffness and damping are k and c "
    "(engines/contact.py), driven by a motor of gear 1 whose control is F0 cos Ωt_k over "
    "step k. Bullet has no joint spring: spring, damper and drive are one force "
    "−kx − cẋ + F0 cos Ωt_k applied before each step from the state at its start, on the "
    "prismatic joint (reduced) or at the free body's centre (maximal), as users write it. "
    "pymunk: a DampedSpring of rest length 0 from a static anchor at the equilibrium, the "
    "drive applied before each step. Textbook: the ODE in (x, t), time carried as a second "
    "coordinate with velocity 1 (exact for every method), so each stage sees the drive at "
    "its own time.",
    "Damping is where the integrators differ. MuJoCo's Euler integrates joint damping "
    "implicitly (unless its eulerdamp flag is disabled, which this harness does not do), "
    "as implicit and implicitfast do; its RK4 integrates it explicitly. Bullet's is an "
    "explicit force in a semi-implicit Euler step; Chipmunk moves the body before it "
    "applies the spring and decays the relative velocity by its damping exactly over the "
    "step. A different effective damping moves B_max by the same fraction.",
    "The steady fit: a linear integrator driven at Ω responds, at its samples, with a "
    "sinusoid at Ω plus its own decaying transient, so the fit's residual is what is left "
    "of the transient. The window is chosen from β: the last whole drive periods after the "
    f"exact transient e^(−βt)·(initial) has fallen below {STEADY_RESOLUTION:g} B (about "
    "9.5 s here); errors in B or δ below about that fraction are not resolved. Every note "
    "gives the window and the fit's residual.",
    "Every engine holds the drive over a step at its value at the step's start (a "
    "zero-order hold), which acts like the drive delayed by half a step: +Ω dt/2 "
    f"≈ {RESONANCE_DRIVE * 2e-3 / 2:.2g} rad at Ω_R and dt = 2 ms that no integrator "
    "order removes. Only MuJoCo's RK4 shows the pure hold (measured +0.00991); its Euler "
    "adds the implicit damper's small shift (+0.00966). A symplectic-Euler step moves the "
    "position with the new velocity, which leads by a further Ω dt: Bullet and the "
    "textbook symplectic Euler lag by −Ω dt/2 in all (measured −0.00994). Chipmunk moves "
    "the body first and then kicks it at the new position, a further +Ω dt: +3Ω dt/2 in "
    "all (measured +0.0297). Each of these is the lag of the engine's one-step map, "
    "derived from its step as written and checked against the runs (the test's _map); "
    "the measured values are those of the resonant case at 12 s. The textbook RK4 "
    "evaluates the drive at its stages and is fourth order.",
    "The energy balance integrates the drive's power F ẋ and the damper's c ẋ² by "
    "Simpson's rule on the samples (O(dt⁴)) and compares W − D with the change of "
    "½mẋ² + ½kx²: an engine whose own dissipation or work differs from the damper's and "
    "the drive's (an implicit damper, a held drive, a staggered velocity) shows it here.",
)
