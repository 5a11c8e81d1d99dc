"""A mass on a linear spring with viscous damping, driven by F0 cos Ωt (docs/physics.md §7).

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

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from ..analytic import oscillator as exact
from ..engines.base import no_forces, stacked
from ..engines.bullet_engine import BulletModel, Link, free_body, link_chain
from ..engines.contact import (
    bullet_spring_damper_force,
    mujoco_slide_spring,
    pymunk_damped_spring,
)
from ..engines.mujoco_engine import MujocoModel, NamedRollout
from ..engines.pymunk_engine import PymunkModel
from ..engines.textbook import METHODS, SecondOrderODE
from . import base, measure
from .bands import (
    EXPLICIT,
    MUJOCO_RK4,
    RK4,
    SYMPLECTIC,
    VERLET,
    Band,
    BandRun,
)
from .claims import Between, Claim, Nuisance, Setup, Slope, Vary
from .plan import Case, ReportPlan, Sweep, TimeSeries

CHANNELS = (
    base.ChannelSpec("x", "m", "displacement from equilibrium along the spring"),
    base.ChannelSpec("v", "m/s", "velocity ẋ"),
)

X, V = base.column_indices(CHANNELS, "x", "v")

RESOLUTION = measure.LINEAR_FIT_RESOLUTION
"""What the whole-run fits resolve (relative; the lag in rad): frequency, decay_rate,
amplitude, lag (scenarios/measure.py, shown in tests/scenarios/test_measure_oscillator.py)."""


@dataclass(frozen=True)
class OscillatorParams(base.ScenarioParams):
    """Parameters of the driven damped oscillator; every one a finite number."""

    mass: float = base.param(1.0, "kg", "mass m (> 0)", positive=True)
    stiffness: float = base.param(
        100.0, "N/m", "spring stiffness k (> 0): ω = √(k/m)", positive=True
    )
    damping: float = base.param(
        2.0, "N s/m", "viscous damping c (>= 0) of the force −c ẋ: β = c/(2m)", nonnegative=True
    )
    x0: float = base.param(1.0, "m", "initial displacement from equilibrium")
    v0: float = base.param(0.0, "m/s", "initial velocity")
    force: float = base.param(
        0.0, "N", "drive amplitude F0 (>= 0) of the force F0 cos Ωt", nonnegative=True
    )
    drive: float = base.param(0.0, "rad/s", "drive angular frequency Ω (>= 0)", nonnegative=True)
    body_inertia: float = base.param(
        1e-3,
        "kg m²",
        "moments of inertia (> 0) of the body in MuJoCo and Bullet, which need one to make a "
        "body; it slides without turning, so they enter no force (a modelling choice)",
        positive=True,
    )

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
    m, inertia = params.mass, params.body_inertia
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
        data.qpos[0], data.qvel[0] = params.x0, params.v0

    def read_rollout(model, states, sensordata, values):
        view = NamedRollout(model, states, sensordata)
        values[:, X], values[:, V] = view.qpos["x"], view.qvel["x"]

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
    inertia = (params.body_inertia,) * 3
    if coordinates == "reduced":
        slide = Link("prismatic", (1.0, 0.0, 0.0), mass=m, inertia=inertia)
        body = link_chain(p, client, (slide,))
        p.resetJointState(body, 0, params.x0, params.v0, physicsClientId=client)
    else:
        maximal = coordinates == "maximal"
        start = (params.x0, 0.0, 0.0)
        body = free_body(p, client, mass=m, position=start, maximal=maximal, inertia=inertia)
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
    velocity-level constraint (which dissipates) that the physics does not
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
    fits: dict = field(default_factory=dict, compare=False, repr=False)
    """The whole-run fits of the run this reference serves, by name ("free", "forced"):
    frequency and decay rate share one, amplitude and lag another."""

    def poles(self) -> tuple[complex, ...]:
        """The free motion's exponents p (x ∝ e^{pt}), each complex pair once (Im p > 0):
        −β + iω_d underdamped; the two real −β ± κ overdamped; −β twice at critical."""
        p = self.params
        regime = self.regime
        if regime is exact.DampingRegime.UNDERDAMPED:
            return (complex(-p.beta, self.damped_frequency),)
        if regime is exact.DampingRegime.CRITICAL:
            return (complex(-p.beta), complex(-p.beta))
        kappa = math.sqrt((p.beta - p.omega) * (p.beta + p.omega))
        return (complex(-(p.omega**2) / (p.beta + kappa)), complex(-(p.beta + kappa)))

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


# --- observables -------------------------------------------------------------------

FORCED = "the run is driven (force > 0): the motion is not the free damped oscillation"
NOT_DRIVEN = "no drive (force = 0): there is no steady forced response"


def _free_oscillation(run: base.Measurement) -> str | None:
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


def _free_fit(run: base.Measurement) -> measure.DampedOscillation:
    """The free run's whole-motion fit, made once for frequency and decay rate."""
    fits = run.reference.fits
    if "free" not in fits:
        trajectory, params = run.trajectory, run.params
        fits["free"] = measure.fit_damped_oscillation(
            trajectory.times, trajectory["x"], params.beta, run.reference.damped_frequency
        )
    return fits["free"]


def _free_note(fit: measure.DampedOscillation) -> str:
    return f"fit of e^(−βt)(a cos ω_d t + b sin ω_d t) to x; residual {fit.residual:.2g} max|x| RMS"


def _free_fitted(run: base.Measurement, read: Callable, exact: Callable) -> base.Comparison:
    """``read(fit)`` of the free run's fit against ``exact(run)``, or why the run has none
    (``exact`` is called only then: an overdamped run has no ω_d)."""
    why = _free_oscillation(run)
    if why is not None:
        return base.Comparison.unavailable(why)
    fit = _free_fit(run)
    return measure.relative(read(fit), exact(run), note=_free_note(fit))


def _frequency(run: base.Measurement) -> base.Comparison:
    return _free_fitted(run, lambda fit: fit.frequency, lambda r: r.reference.damped_frequency)


def _decay_rate(run: base.Measurement) -> base.Comparison:
    return _free_fitted(run, lambda fit: fit.decay_rate, lambda r: r.params.beta)


def _no_steady_state(params: OscillatorParams) -> str | None:
    """Why a run has no steady response to fit, or None."""
    if not params.forced:
        return NOT_DRIVEN
    if params.drive == 0:
        return (
            "a constant force (drive = 0): its steady state is a static deflection, not a sinusoid"
        )
    if params.beta == 0 and params.drive == params.omega:
        return "undamped resonance (damping = 0, drive = ω): no steady state, x grows as t"
    return None


def _steady(run: base.Measurement) -> tuple[measure.LinearResponse | None, str]:
    """(fit, note) of the whole run's steady sinusoid and transient, or (None, why)."""
    why = _no_steady_state(run.params)
    if why is not None:
        return None, why
    fits = run.reference.fits
    if "forced" not in fits:
        times, x = run.trajectory.times, run.trajectory["x"]
        fits["forced"] = measure.fit_linear_response(
            times, x, run.reference.poles(), run.params.drive
        )
    fit = fits["forced"]
    modes = "; ".join(
        f"β {-p.real:.7g}/s, ω_d {p.imag:.7g} rad/s" if p.imag else f"rate {-p.real:.7g}/s"
        for p in fit.poles
    )
    note = (
        "fit of the steady sinusoid at Ω plus the free transient over the whole run, the "
        f"transient's fitted: {modes}; residual {fit.residual:.2g} max|x| RMS"
    )
    return fit, note


def _amplitude(run: base.Measurement) -> base.Comparison:
    fit, note = _steady(run)
    if fit is None:
        return base.Comparison.unavailable(note)
    return measure.relative(fit.amplitude, float(run.reference.steady().amplitude), note=note)


def _phase_lag(run: base.Measurement) -> base.Comparison:
    fit, note = _steady(run)
    if fit is None:
        return base.Comparison.unavailable(note)
    return measure.angle(fit.lag, float(run.reference.steady().phase_lag), note=note)


def energy_balance_of(params: OscillatorParams, times, x, v) -> measure.EnergyBalance:
    """Work of the drive, the damper's dissipation and the change of ½mẋ² + ½kx² along
    sampled (x, ẋ), by Simpson's rule: the observable's sums, for a run or for a map's
    discrete motion alike."""
    return measure.energy_balance(
        times,
        params.drive_force(times) * v,
        params.damping * v * v,
        0.5 * params.mass * v * v + 0.5 * params.stiffness * x * x,
    )


def _energy_balance(run: base.Measurement) -> base.Comparison:
    params, trajectory = run.params, run.trajectory
    if not params.forced:
        return base.Comparison.unavailable("no drive (force = 0): no work to balance")
    times = trajectory.times
    balance = energy_balance_of(params, times, trajectory["x"], trajectory["v"])
    work = abs(float(balance.supplied[-1]))
    if work == 0:
        return base.Comparison.unavailable("the drive did no work over the run")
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

RESONANCE_OMEGA = math.sqrt(PHYSICS["stiffness"] / PHYSICS["mass"])
"""ω = 10 rad/s of :data:`PHYSICS`."""

RESONANCE_DRIVE = math.sqrt(PHYSICS["stiffness"] / PHYSICS["mass"] - 2 * 1.0**2)
"""Ω_R = √(ω² − 2β²) = √98 rad/s of :data:`PHYSICS` (β = 1/s)."""

PEAK_AMPLITUDE = float(
    exact.resonance(RESONANCE_OMEGA, 1.0, force_amplitude=DRIVE_FORCE, mass=1.0).peak_amplitude
)
"""B_max of :data:`PHYSICS` driven by :data:`DRIVE_FORCE`, m."""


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
the peak is fitted."""


def _amplitude_of(params: OscillatorParams) -> float:
    return float(ExactOscillator(params).steady().amplitude)


def _phase_lag_of(params: OscillatorParams) -> float:
    return float(ExactOscillator(params).steady().phase_lag)


def _exact_x(params: OscillatorParams, times: np.ndarray) -> np.ndarray:
    return np.asarray(ExactOscillator(params).motion(times).x)


# --- bands: each engine's error is its own one-step map's (analytic.oscillator.step_map) --


def step_method(engine: str, options: Mapping[str, Any]) -> str:
    """The one-step map (:data:`analytic.oscillator.STEP_METHODS`) an engine's option set
    takes on this linear ODE, from its update as its documentation gives it and as the
    builders feed it: MuJoCo's Euler (eulerdamp), implicit and implicitfast take the joint
    damper implicitly and the spring explicitly, its RK4 is classical RK4, each with the
    motor's control held over the step; Bullet's multibody and rigid body are semi-implicit
    Euler, the force applied from the state at the step's start; Chipmunk moves the body,
    then applies the spring at the new position and the held drive, then decays the
    velocity along the spring by e^{−(c/m) h} (its DampedSpring's damping); the textbook
    methods are their own (the drive at each evaluation's own time)."""
    if engine == "textbook":
        return options["method"]
    if engine == "mujoco":
        return "rk4_held_drive" if options["integrator"] == "RK4" else "implicit_damper_euler"
    if engine == "bullet":
        return "symplectic_euler"
    if engine == "pymunk":
        return "exact_damper_move_first"
    raise ValueError(f"no one-step map is known for engine {engine!r}")


@functools.lru_cache(maxsize=1024)
def map_errors(
    method: str, params: OscillatorParams, dt: float, duration: float
) -> Mapping[str, float]:
    """The errors of ``method``'s own discrete motion, as each observable's kind reads them:
    its eigenvalue pair's frequency and decay rate against ω_d and β (free underdamped
    runs), its steady response's B and δ against B(Ω) and δ(Ω), and the energy balance of
    its sampled motion s_0 … s_n (closed form, :func:`analytic.oscillator.discrete_motion`)
    by the observable's own sums (driven runs). Computed, not fitted: what an engine that
    is exactly its map would show with an estimator of no error."""
    p = params
    one_step = exact.step_map(
        method, dt, p.omega, p.beta, mass=p.mass, drive_frequency=p.drive if p.forced else 0.0
    )
    reference = ExactOscillator(p)
    errors: dict[str, float] = {}
    if not p.forced and reference.regime is exact.DampingRegime.UNDERDAMPED:
        free = exact.discrete_free(one_step)
        omega_d = reference.damped_frequency
        errors["frequency"] = abs(free.frequency - omega_d) / omega_d
        errors["decay_rate"] = abs(free.decay_rate - p.beta) / p.beta if p.beta else free.decay_rate
    if _no_steady_state(p) is None:
        steady = exact.discrete_steady(one_step, force_amplitude=p.force, drive_frequency=p.drive)
        truth = reference.steady()
        errors["amplitude"] = abs(steady.amplitude / float(truth.amplitude) - 1)
        errors["phase_lag"] = float(
            measure.wrapped_angle_error(steady.phase_lag, float(truth.phase_lag))
        )
        samples = max(1, round(duration / dt)) + 1
        start = exact.map_initial_state(
            method, p.x0, p.v0, p.omega, p.beta, mass=p.mass, force_amplitude=p.force
        )
        motion = exact.discrete_motion(
            one_step, samples, start, force_amplitude=p.force, drive_frequency=p.drive
        )
        times = dt * np.arange(samples)
        balance = energy_balance_of(p, times, motion[:, 0], motion[:, 1])
        errors["energy_balance"] = float(
            np.max(np.abs(balance.residual)) / abs(balance.supplied[-1])
        )
    return errors


FIT_ROUNDING = 300 * float(np.finfo(float).eps)
"""What the bands take the whole-run fits to read on a linear engine whose own error is nil,
relative (rad for the lag), 6.7e-14: 300 ε. It matters only where an engine is exact, as
pymunk's decay rate is (claim decay-exact-damper), whose runs read 10 ε to 30 ε (the
samples' rounding through the fit); it is set at 300 ε, not 30 ε, because a band must stay
100 times above its reference's own rounding (8 ulps of β, mechval.verdicts) or the verdict
is "reference too coarse": 3 × 300 ε is 112 times 8 ε. Below the fits' stated resolution
(:data:`RESOLUTION`, their worst case in the tests)."""

FLOORS = {
    "frequency": FIT_ROUNDING,
    "decay_rate": FIT_ROUNDING,
    "amplitude": FIT_ROUNDING,
    "phase_lag": FIT_ROUNDING,
    "energy_balance": 0.0,  # the map's motion goes through the same Simpson sums
}
"""What each prediction adds to the map's own error: the estimator's rounding."""


def _map_prediction(observable: str, method: str):
    """The error model of a band: the map's own error plus the estimator's floor."""

    def predicted(r: BandRun) -> float:
        return map_errors(method, r.p, r.dt, r.duration)[observable] + FLOORS[observable]

    return predicted


_MODEL = {
    "frequency": "|arg λ/h − ω_d|/ω_d of the map's eigenvalue pair λ (analytic.oscillator."
    "step_map, discrete_free) + the fit's rounding {floor:g}",
    "decay_rate": "|−ln|λ|/h − β|/β of the map's eigenvalue pair λ (analytic.oscillator."
    "step_map, discrete_free) + the fit's rounding {floor:g}",
    "amplitude": "|B_map/B − 1|, B_map = |S_x| of the map's steady response "
    "S = F0 (e^{iΩh} I − M)⁻¹ g (analytic.oscillator.discrete_steady) + the fit's "
    "rounding {floor:g}",
    "phase_lag": "|δ_map − δ| wrapped, δ_map = −arg S_x of the map's steady response "
    "(analytic.oscillator.discrete_steady) + the fit's rounding {floor:g} rad",
    "energy_balance": "the same largest |W − D − ΔE|/W of the map's own sampled motion "
    "(analytic.oscillator.discrete_motion, closed form), Simpson's error included",
}


class _Method(NamedTuple):
    """A one-step map as the bands name it, and why each observable reads what it does."""

    engine: str
    options: Mapping[str, Any]
    method: str
    reasons: Mapping[str, tuple[str, str]]
    """observable → (reason, the claim that checks it)."""


_OBSERVABLES = ("frequency", "decay_rate", "amplitude", "phase_lag", "energy_balance")


def _eigenvalue_reasons(reason: str, claim: str) -> dict[str, tuple[str, str]]:
    """The frequency's and the decay rate's reason where one cause sets both."""
    return {"frequency": (reason, claim), "decay_rate": (reason, claim)}


def _map_reasons(label: str, its_map: str = "its map") -> dict[str, tuple[str, str]]:
    """A textbook method's steady response and energy balance: its map's, with no claim."""
    return {
        "amplitude": (f"{label}: {its_map}'s steady response", ""),
        "phase_lag": (f"{label}: {its_map}'s steady response", ""),
        "energy_balance": (f"{label}: its map's own sampled motion", ""),
    }


_SE = "semi-implicit (symplectic) Euler with the damper at the step's start velocity"
_METHODS = (
    _Method(
        "textbook",
        SYMPLECTIC,
        "symplectic_euler",
        {
            "frequency": (f"{_SE}: first order in h", "frequency-first-order"),
            "decay_rate": (
                f"{_SE}: det M = 1 − 2βh, so the decay rate −ln(1 − 2βh)/(2h) is too fast by βh",
                "decay-explicit-damper",
            ),
            **_map_reasons(_SE),
        },
    ),
    _Method(
        "textbook",
        EXPLICIT,
        "explicit_euler",
        {
            "frequency": ("explicit Euler: its map I + hA's eigenvalue pair", ""),
            "decay_rate": (
                "explicit Euler: |1 + h(−β + iω_d)|² = 1 − 2βh + ω²h², a decay rate too slow "
                "by about ω²h/2 (the undamped motion's growth)",
                "explicit-euler-decay",
            ),
            **_map_reasons("explicit Euler"),
        },
    ),
    _Method(
        "textbook",
        VERLET,
        "velocity_verlet",
        {
            **_eigenvalue_reasons(
                "velocity Verlet as written (a at the Euler-predicted velocity, kept for the "
                "next step): its three-state map's eigenvalue pair, second order in h",
                "verlet-second-order",
            ),
            **_map_reasons("velocity Verlet", "its three-state map"),
        },
    ),
    _Method(
        "textbook",
        RK4,
        "rk4",
        {
            **_eigenvalue_reasons("classical RK4: fourth order in h", "rk4-fourth-order"),
            "amplitude": (
                "classical RK4, the drive at each stage's own time: fourth order in h",
                "rk4-stage-drive-fourth-order",
            ),
            "phase_lag": ("classical RK4, the drive at each stage's time: its map's lag", ""),
            "energy_balance": (
                "classical RK4 and Simpson's sums: fourth order in h",
                "energy-balance-rk4",
            ),
        },
    ),
    _Method(
        "mujoco",
        MUJOCO_RK4,
        "rk4_held_drive",
        {
            **_eigenvalue_reasons(
                "MuJoCo's RK4: classical RK4, the joint damper explicit in its stages, fourth "
                "order in h",
                "rk4-fourth-order-mujoco",
            ),
            "amplitude": (
                "MuJoCo's RK4 with the motor's control held over each step: the hold's gain "
                "sinc(Ωh/2), an amplitude error −(Ωh)²/24",
                "held-drive-gain",
            ),
            "phase_lag": (
                "MuJoCo's RK4 with the control held over each step: the hold delays the drive "
                "by h/2, a lag error +Ωh/2 at every drive",
                "held-drive-delay",
            ),
            "energy_balance": (
                "MuJoCo's RK4: the held drive's work differs from ∫F0 cos(Ωt) ẋ dt at first "
                "order in h",
                "energy-balance-held-drive",
            ),
        },
    ),
    _Method(
        "mujoco",
        {},
        "implicit_damper_euler",
        {
            "frequency": (
                "MuJoCo's Euler (eulerdamp), implicit and implicitfast: semi-implicit Euler "
                "with the joint damper implicit, first order in h",
                "frequency-first-order-mujoco",
            ),
            "decay_rate": (
                "MuJoCo's Euler (eulerdamp), implicit and implicitfast: the damper implicit, "
                "det M = 1/(1 + 2βh), so the decay rate ln(1 + 2βh)/(2h) is too slow by βh",
                "decay-implicit-damper",
            ),
            "amplitude": (
                "MuJoCo's Euler-type steps: their map's steady response, the control held",
                "steady-is-the-map-mujoco",
            ),
            "phase_lag": (
                "MuJoCo's Euler-type steps: no delay of the held control in all, and the lag "
                "shifted by −Δω_d/β near resonance by their frequency error Δω_d",
                "lag-frequency-shift-mujoco",
            ),
            "energy_balance": (
                "MuJoCo's Euler-type steps: first order in h",
                "energy-balance-first-order-mujoco",
            ),
        },
    ),
    _Method(
        "bullet",
        {},
        "symplectic_euler",
        {
            "frequency": (
                "Bullet: semi-implicit Euler, the spring, damper and drive one force from "
                "the state at the step's start: first order in h",
                "frequency-first-order-bullet",
            ),
            "decay_rate": (
                "Bullet: the damper a force from the step's start velocity in a semi-implicit "
                "Euler step, det M = 1 − 2βh: the decay rate too fast by βh (not ωh/2)",
                "decay-explicit-damper-bullet",
            ),
            "amplitude": (
                "Bullet: semi-implicit Euler's steady response, the force held",
                "steady-is-the-map-bullet",
            ),
            "phase_lag": (
                "Bullet: semi-implicit Euler, no delay of the held force in all, and the lag "
                "shifted by −Δω_d/β near resonance by its frequency error Δω_d",
                "lag-frequency-shift-bullet",
            ),
            "energy_balance": (
                "Bullet: semi-implicit Euler, first order in h",
                "energy-balance-first-order-bullet",
            ),
        },
    ),
    _Method(
        "pymunk",
        {},
        "exact_damper_move_first",
        {
            "frequency": (
                "pymunk (Chipmunk) moves the body first, then applies the spring at the new "
                "position: first order in h",
                "frequency-first-order-pymunk",
            ),
            "decay_rate": (
                "pymunk: the DampedSpring decays the velocity along it by e^(−(c/m)h) each "
                "step (exactly, not implicitly), so det M = e^(−2βh): the decay rate is exact, "
                "its error the fit's resolution alone",
                "decay-exact-damper",
            ),
            "amplitude": (
                "pymunk: its map's steady response (moved, then kicked)",
                "steady-is-the-map-pymunk",
            ),
            "phase_lag": (
                "pymunk: the move before the kick delays the held drive by a whole step, "
                "+Ωh, and the lag shifted by −Δω_d/β near resonance by its frequency error",
                "lag-frequency-shift-pymunk",
            ),
            "energy_balance": (
                "pymunk: first order in h",
                "energy-balance-first-order-pymunk",
            ),
        },
    ),
)

_EXACT = ("exact_damper_move_first", "decay_rate")
"""The one band whose map has no error of its own."""

BANDS = tuple(
    Band(
        "oscillator",
        observable,
        entry.engine,
        reason=reason,
        options=entry.options,
        predicted=_map_prediction(observable, entry.method),
        model=_MODEL[observable].replace("{floor:g}", f"{FLOORS[observable]:.2g}"),
        # Where the map's error is nil (pymunk's decay rate) the error is rounding alone,
        # known to a factor of a few: the widest safety.
        safety=3.0 if (entry.method, observable) == _EXACT else 2.0,
        claim=claim,
    )
    for entry in _METHODS
    for observable, (reason, claim) in entry.reasons.items()
)
"""One band per observable of every option set: the error the engine's one-step map
predicts (exact for a linear engine), safety 2 (3 where the error is rounding alone)."""


# --- claims: each cause and scaling the bands, notes and captions state, with its check --

CLAIM_DRIVEN = {**PHYSICS, "x0": 1.0, "v0": 0.0, "force": DRIVE_FORCE, "drive": 10.0}
"""The claims' driven case: Ω = ω, where the lag is most sensitive to the natural
frequency; started from 1 m, so the transient is large (the whole-run fit takes it)."""

CLAIM_FREE = {**CLAIM_DRIVEN, "force": 0.0}
"""The same, undriven: its free motion gives the step's frequency error Δω_d."""

CLAIM_DURATION = 4.0
"""s: four decay times e^(−βt) of the transient; the fits need no settled window."""

CLAIM_DTS = (4e-3, 1e-3)
"""The claims' dt pair for a scaling in dt (a factor 4)."""


def _signed(record, observable: str, relative: bool = False) -> float:
    comparison = record.observables[observable]
    signed = comparison.measured - comparison.reference
    return signed / comparison.reference if relative else signed


def _decay_per_step(expected: float, scale: str = "beta"):
    """A judge: each run's signed relative decay-rate error over βh (or over ω²h/(2β) with
    ``scale="growth"``) within 0.03 of ``expected``."""

    def judge(records):
        ratios = []
        for record in records:
            p, h = record.spec.validated_params(), record.spec.dt
            unit = p.beta * h if scale == "beta" else p.omega**2 * h / (2 * p.beta)
            ratios.append(_signed(record, "decay_rate", relative=True) / unit)
        holds = all(abs(ratio - expected) <= 0.03 for ratio in ratios)
        name = "βh" if scale == "beta" else "ω²h/(2β)"
        return holds, (
            f"signed relative decay-rate errors over {name}: "
            + ", ".join(f"{r:.4f}" for r in ratios)
            + f" (expected {expected:g} ± 0.03)"
        )

    return judge


def _delay_judge(steps: float):
    """A judge of (driven run, the same run undriven): the lag error less the frequency
    shift's −Δω_d/β, in units of Ωh, within 0.05 of ``steps`` (the drive's delay)."""

    def judge(records):
        driven, free = records
        p, h = driven.spec.validated_params(), driven.spec.dt
        lag = _signed(driven, "phase_lag")
        frequency_error = _signed(free, "frequency")
        shift = -frequency_error / p.beta
        delay = (lag - shift) / (p.drive * h)
        return abs(delay - steps) <= 0.05, (
            f"lag error {lag:.5g} rad; free Δω_d {frequency_error:.5g} rad/s, −Δω_d/β "
            f"{shift:.5g} rad; the rest {delay:.4f} Ωh (expected {steps:g} ± 0.05)"
        )

    return judge


def _held_drive_judge(observable: str):
    """A judge of MuJoCo RK4 runs at several drives: the lag error over Ωh/2, or the signed
    relative amplitude error over −(Ωh)²/24 (the hold's gain sinc(Ωh/2) − 1), each within
    1 % of 1."""

    def judge(records):
        ratios = []
        for record in records:
            omega_h = record.spec.validated_params().drive * record.spec.dt
            if observable == "phase_lag":
                ratios.append(_signed(record, "phase_lag") / (omega_h / 2))
            else:
                ratios.append(_signed(record, "amplitude", relative=True) / (-(omega_h**2) / 24))
        model = "Ωh/2" if observable == "phase_lag" else "−(Ωh)²/24"
        return all(abs(ratio - 1) <= 0.01 for ratio in ratios), (
            f"{observable} errors over {model}: " + ", ".join(f"{r:.5f}" for r in ratios)
        )

    return judge


def _is_the_map(records):
    """A judge: the run's amplitude and lag are its one-step map's steady response (computed,
    analytic.oscillator.discrete_steady) to 1e-9, relative and in rad."""
    (record,) = records
    p = record.spec.validated_params()
    method = step_method(record.spec.engine, record.spec.options)
    one_step = exact.step_map(
        method, record.spec.dt, p.omega, p.beta, mass=p.mass, drive_frequency=p.drive
    )
    steady = exact.discrete_steady(one_step, force_amplitude=p.force, drive_frequency=p.drive)
    amplitude = record.observables["amplitude"].measured / steady.amplitude - 1
    lag = record.observables["phase_lag"].measured - steady.phase_lag
    return max(abs(amplitude), abs(lag)) <= 1e-9, (
        f"{method}: amplitude {record.observables['amplitude'].measured:.12g} m against the "
        f"map's {steady.amplitude:.12g} m ({amplitude:.2g} relative), lag "
        f"{record.observables['phase_lag'].measured:.12g} rad against {steady.phase_lag:.12g} "
        f"({lag:.2g} rad)"
    )


def _free(engine: str, options=None, dt: float = CLAIM_DTS[0]) -> Setup:
    return Setup(engine, dt, CLAIM_DURATION, CLAIM_FREE, dict(options or {}))


def _driven(engine: str, options=None, dt: float = CLAIM_DTS[0]) -> Setup:
    return Setup(engine, dt, CLAIM_DURATION, CLAIM_DRIVEN, dict(options or {}))


def _order_claim(name: str, text: str, setup: Setup, observable: str, order: int, dts) -> Claim:
    """The claim that ``observable``'s error falls as dt^order over the steps ``dts``."""
    return Claim(name, text, setup, Vary("dt", dts), observable, Slope(order, 0.3))


_ORDER_WORDS = {1: "first", 2: "second", 4: "fourth"}


def _frequency_order(name: str, whose: str, engine: str, options, order: int, dts) -> Claim:
    """``whose`` frequency error is of ``order`` in dt, on the free case from dts[0]."""
    text = f"{whose} frequency error is {_ORDER_WORDS[order]} order in dt"
    return _order_claim(name, text, _free(engine, options, dts[0]), "frequency", order, dts)


FREQUENCY_ORDERS = (
    ("verlet-second-order", "velocity Verlet's", "textbook", VERLET, 2, CLAIM_DTS),
    ("rk4-fourth-order", "RK4's", "textbook", RK4, 4, (8e-3, 4e-3)),
    ("rk4-fourth-order-mujoco", "MuJoCo's RK4", "mujoco", MUJOCO_RK4, 4, (8e-3, 4e-3)),
)
"""The textbook's second- and fourth-order methods' and MuJoCo's RK4's frequency claims:
(claim, whose error, engine, options, order, steps)."""


def _engine_claims(engine: str, label: str, options, *, decay: Claim, delay: float):
    """The claims every Euler-type engine's bands cite: its frequency first order, its
    decay (given), the lag's frequency shift and the drive's delay, the energy balance
    first order, and its steady response its map's."""
    suffix = f"-{engine}"
    return (
        _frequency_order(
            f"frequency-first-order{suffix}", f"{label}'s", engine, options, 1, CLAIM_DTS
        ),
        decay,
        Claim(
            f"lag-frequency-shift{suffix}",
            f"{label}'s lag error at Ω = ω is its frequency error's shift −Δω_d/β plus a "
            f"delay of the drive of {delay:g} step(s), {delay:g} Ωh",
            _driven(engine, options),
            Vary("param:force", (DRIVE_FORCE, 0.0)),
            judge=_delay_judge(delay),
        ),
        _order_claim(
            f"energy-balance-first-order{suffix}",
            f"{label}'s energy-balance residual is first order in dt",
            _driven(engine, options),
            "energy_balance",
            1,
            CLAIM_DTS,
        ),
        Claim(
            f"steady-is-the-map{suffix}",
            f"{label}'s steady amplitude and lag are its one-step map's, computed (the bands' "
            "model), to 1e-9",
            _driven(engine, options),
            judge=_is_the_map,
        ),
    )


CLAIMS = (
    *_engine_claims(
        "bullet",
        "Bullet",
        {},
        decay=Claim(
            "decay-explicit-damper-bullet",
            "Bullet's damper, a force from the step's start velocity in a semi-implicit Euler "
            "step, makes the decay rate too fast by βh",
            _free("bullet"),
            Vary("dt", CLAIM_DTS),
            judge=_decay_per_step(1.0),
        ),
        delay=0.0,
    ),
    *_engine_claims(
        "mujoco",
        "MuJoCo's Euler",
        {},
        decay=Claim(
            "decay-implicit-damper",
            "MuJoCo's Euler (eulerdamp), implicit and implicitfast integrate the joint damper "
            "implicitly: the decay rate is too slow by βh, the same in all three",
            _free("mujoco", dt=2e-3),
            Vary("option:integrator", ("Euler", "implicit", "implicitfast")),
            judge=_decay_per_step(-1.0),
        ),
        delay=0.0,
    ),
    *_engine_claims(
        "pymunk",
        "pymunk",
        {},
        decay=Claim(
            "decay-exact-damper",
            "pymunk's DampedSpring decays the velocity by e^(−(c/m)h) each step: the decay "
            "rate is exact at every dt, its error the fit's resolution",
            _free("pymunk", dt=8e-3),
            Vary("dt", (8e-3, 2e-3)),
            "decay_rate",
            Between(0.0, 10 * RESOLUTION["decay_rate"]),
        ),
        delay=1.0,
    ),
    _frequency_order(
        "frequency-first-order", "symplectic Euler's", "textbook", SYMPLECTIC, 1, CLAIM_DTS
    ),
    Claim(
        "decay-explicit-damper",
        "symplectic Euler with the damper at the step's start velocity (det M = 1 − 2βh) "
        "makes the decay rate too fast by βh",
        _free("textbook", SYMPLECTIC),
        Vary("dt", CLAIM_DTS),
        judge=_decay_per_step(1.0),
    ),
    Claim(
        "explicit-euler-decay",
        "explicit Euler's decay rate is too slow by about ω²h/2, the undamped motion's "
        "growth (|1 + h(−β + iω_d)|² = 1 − 2βh + ω²h²)",
        _free("textbook", EXPLICIT, dt=2e-3),
        Vary("dt", (2e-3, 1e-3)),
        judge=_decay_per_step(-1.0, scale="growth"),
    ),
    *(_frequency_order(*row) for row in FREQUENCY_ORDERS),
    *(
        _order_claim(name, text, _driven("textbook", RK4), observable, 4, (4e-3, 2e-3))
        for name, observable, text in (
            (
                "rk4-stage-drive-fourth-order",
                "amplitude",
                "the textbook RK4, the drive evaluated at its stages' times, has a fourth-order "
                "steady amplitude error",
            ),
            (
                "energy-balance-rk4",
                "energy_balance",
                "the textbook RK4's energy-balance residual (with Simpson's sums) is fourth order",
            ),
        )
    ),
    *(
        Claim(
            name,
            text,
            Setup("mujoco", 2e-3, CLAIM_DURATION, {**CLAIM_DRIVEN, "drive": 6.0}, MUJOCO_RK4),
            Vary("param:drive", (6.0, 14.0)),
            judge=_held_drive_judge(observable),
        )
        for name, observable, text in (
            (
                "held-drive-delay",
                "phase_lag",
                "MuJoCo's RK4 with the control held over each step lags by +Ωh/2 at every drive "
                "(the hold's delay of half a step)",
            ),
            (
                "held-drive-gain",
                "amplitude",
                "MuJoCo's RK4 with the control held over each step has the hold's gain "
                "sinc(Ωh/2): an amplitude error −(Ωh)²/24 at every drive",
            ),
        )
    ),
    _order_claim(
        "energy-balance-held-drive",
        "MuJoCo's RK4 energy-balance residual, the held drive's work, is first order in dt",
        _driven("mujoco", MUJOCO_RK4),
        "energy_balance",
        1,
        CLAIM_DTS,
    ),
)

NUISANCES = tuple(
    Nuisance(
        "body_inertia",
        f"the moments of inertia MuJoCo and Bullet need to make a body{what}",
        engines=("mujoco", "bullet"),
        observables=observables,
        low=1e-9,
        high=1e3,
        dt=2e-3,
        duration=CLAIM_DURATION,
        case=case,
    )
    for what, observables, case in (
        (
            "; it slides without turning, so they enter no force",
            ("frequency", "decay_rate"),
            CLAIM_FREE,
        ),
        (" (driven)", ("amplitude", "phase_lag"), CLAIM_DRIVEN),
    )
)


class Oscillator(base.Scenario):
    """The damped, driven linear oscillator: free regimes, resonance curve, energy."""

    name = "oscillator"
    bands = BANDS
    claims = CLAIMS
    nuisances = NUISANCES
    version = "2"
    summary = "mass on a spring and damper driven by F0 cos Ωt; free regimes and resonance (§7)"
    params_type = OscillatorParams
    default_duration = 12.0
    channels = CHANNELS
    observables = (
        base.ObservableSpec(
            "frequency",
            "rad/s",
            "damped angular frequency ω_d of a least-squares fit of the free motion "
            "e^(−βt)(a cos ω_d t + b sin ω_d t) to x over the whole run, β and ω_d fitted "
            "(nonlinear least squares from the exact values), against √(ω² − β²); exact for "
            "the samples of any linear one-step map, resolution "
            f"{RESOLUTION['frequency']:g} relative; free underdamped motion only",
            _frequency,
            requires=("x",),
            # In rad/s: ten times the fit's relative resolution at the report's ω_d ≈ 10 rad/s
            # (an order fit must not read rounding).
            convergence_floor=10 * RESOLUTION["frequency"] * RESONANCE_OMEGA,
            saturation=0.05,
        ),
        base.ObservableSpec(
            "decay_rate",
            "1/s",
            "β of the same fit, against c/(2m); resolution "
            f"{RESOLUTION['decay_rate']:g} relative; free underdamped motion only",
            _decay_rate,
            requires=("x",),
            convergence_floor=10 * RESOLUTION["decay_rate"] * PHYSICS["damping"] / 2,
            saturation=0.05,
        ),
        base.ObservableSpec(
            "amplitude",
            "m",
            "steady amplitude B of a least-squares fit of the whole linear motion to x over "
            "the whole run: B cos(Ωt − δ) plus the free transient (its decay rate and "
            "frequency fitted too, from the exact values), against B(Ω) = (F0/m)/√((ω² − "
            "Ω²)² + 4β²Ω²); exact for the samples of any linear one-step map, resolution "
            f"{RESOLUTION['amplitude']:g} relative",
            _amplitude,
            requires=("x",),
        ),
        base.ObservableSpec(
            "phase_lag",
            "rad",
            "lag δ of the same fit behind the drive's cos Ωt, against atan2(2βΩ, ω² − Ω²); "
            f"resolution {RESOLUTION['lag']:g} rad",
            _phase_lag,
            kind=base.Kind.ANGLE,
            requires=("x",),
        ),
        base.ObservableSpec(
            "energy_balance",
            "1",
            "largest |W − D − ΔE| over the run relative to the drive's total work W, with "
            "W = ∫ F0 cos(Ωt) ẋ dt and D = ∫ c ẋ² dt by Simpson's rule on the samples and "
            "ΔE the change of ½mẋ² + ½kx²: 0 for the exact motion",
            _energy_balance,
            kind=base.Kind.DEVIATION,
            requires=("x", "v"),
        ),
    )
    builders = base.Builders(
        mujoco=build_mujoco, bullet=build_bullet, pymunk=build_pymunk, textbook=build_textbook
    )

    def reference(self, params: OscillatorParams, model_info: Mapping[str, float]):
        return ExactOscillator(params)

    def initial_channels(self, params: OscillatorParams) -> Mapping[str, float]:
        return {"x": params.x0, "v": params.v0}

    def energy(self, params: OscillatorParams, trajectory: base.Trajectory) -> np.ndarray:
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
        drives, the three free regimes over time, dt = 2 ms, 12 s each, and dt from 8 to
        2 ms for the free case. Quick: the default profiles, three drives about the peak,
        dt = 4 ms."""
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
            # Driven and damped: the drive's work and the damper's loss change E physically;
            # the exact motion's energy is taken out, leaving the engine's error.
            energy_exact=lambda p, t: exact.energy(
                (m := ExactOscillator(p).motion(t)).x, m.v, mass=p.mass, omega=p.omega
            ),
            sweeps=(
                Sweep(
                    "amplitude",
                    title="Resonance curve: steady amplitude against drive frequency",
                    caption=(
                        f"The steady amplitude B(Ω) at ζ = 0.1 peaks at Ω_R = √(ω² − 2β²) "
                        f"≈ {RESONANCE_DRIVE:.4g} rad/s with B_max = F0/(2mβ√(ω² − β²)) ≈ "
                        f"{PEAK_AMPLITUDE:.4g} m. The peak table fits each option set's peak "
                        "through its three highest points. Each engine's amplitude at each "
                        "drive is its one-step map's steady response, which the bands "
                        "predict (claims steady-is-the-map-*); MuJoCo's RK4 differs from the "
                        "exact curve by the held drive's gain, −(Ωh)²/24 (claim "
                        "held-drive-gain)."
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
                        "π/2 at Ω = ω to π. Each engine's lag error is that of its one-step "
                        "map (the bands' prediction): the drive's delay in the step, +Ωh/2 "
                        "for MuJoCo's RK4 at every drive (claim held-drive-delay), none for "
                        "the semi-implicit Euler steps and a whole step for pymunk, plus, "
                        "near resonance, −Δω_d/β from the step's frequency error Δω_d "
                        "(claims lag-frequency-shift-*)."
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


def _frequency_shift_at_resonance(method: str, dt: float = 2e-3) -> float:
    """−Δω_d/β of ``method``'s map for the report's physics: the lag shift near resonance
    its frequency error makes (claims lag-frequency-shift-*), rad."""
    omega, beta = RESONANCE_OMEGA, PHYSICS["damping"] / (2 * PHYSICS["mass"])
    free = exact.discrete_free(exact.step_map(method, dt, omega, beta, mass=PHYSICS["mass"]))
    return -(free.frequency - math.sqrt(omega**2 - beta**2)) / beta


NOTES = (
    "Models. MuJoCo: a slide joint whose own stiffness and damping are k and c "
    "(engines/contact.py), driven by a motor of gear 1 whose control is F0 cos Ωt_k over "
    "step k. Bullet has no joint spring: spring, damper and drive are one force "
    "−kx − cẋ + F0 cos Ωt_k applied before each step from the state at its start, on the "
    "prismatic joint (reduced) or at the free body's centre (maximal), as users write it. "
    "pymunk: a DampedSpring of rest length 0 from a static anchor at the equilibrium, the "
    "drive applied before each step. Textbook: the ODE in (x, t), time carried as a second "
    "coordinate with velocity 1 (exact for every method), so each stage sees the drive at "
    "its own time. The body's moments of inertia in MuJoCo and Bullet (body_inertia) enter "
    "no force: scaling them by 10 and 1/10 changes no error (the nuisance claims).",
    "Each engine's step on this linear ODE is a linear one-step map s_{k+1} = M s_k + "
    "g F_k (analytic/oscillator.py, step_map), derived from its update as documented: the "
    "eigenvalues of M give its discrete frequency and decay rate, (e^{iΩh} I − M)⁻¹ g its "
    "steady amplitude and lag, computed, not fitted. The bands predict every error from "
    "it (section 3), and the runs are those maps to 1e-9 or better (claims "
    "steady-is-the-map-*). Damping is where the steps differ. MuJoCo's Euler integrates "
    "the joint damper implicitly (its eulerdamp flag, on by default), as implicit and "
    "implicitfast do: det M = 1/(1 + 2βh), a decay rate too slow by βh (claim "
    "decay-implicit-damper). Bullet applies the damper as a force from the velocity at "
    "the step's start in a semi-implicit Euler step: det M = 1 − 2βh, a decay rate too "
    "fast by βh (claim decay-explicit-damper-bullet). Chipmunk decays the velocity along "
    "its DampedSpring by e^(−(c/m)h) each step (exactly, not implicitly): det M = "
    "e^(−2βh), its decay rate exact at every dt (claim decay-exact-damper). Their "
    "frequencies are off at first order in dt (claims frequency-first-order-*); MuJoCo's "
    "RK4 is fourth order (claim rk4-fourth-order-mujoco).",
    "The estimators fit the whole run, with no window and no threshold. A linear engine's "
    "samples are exactly its map's motion: free, e^(−β_h t)(a cos ω_h t + b sin ω_h t) "
    "with the map's own β_h and ω_h; driven, that plus the steady sinusoid at Ω. So "
    "frequency and decay rate come from a least-squares fit of the first form to x, "
    "amplitude and lag from one of the second, the transient's decay rate and frequency "
    "fitted too (scipy.optimize.least_squares, from the exact values), since a first-order "
    "engine's differ from the exact ones. They recover an engine's own discrete response "
    f"to {RESOLUTION['frequency']:g} in frequency, {RESOLUTION['decay_rate']:g} in decay "
    f"rate, {RESOLUTION['amplitude']:g} in amplitude and {RESOLUTION['lag']:g} rad in lag "
    "(tests/scenarios/test_measure_oscillator.py, on exact samples and on RK4's and "
    "symplectic Euler's runs against their maps' closed forms); each note gives the fit's "
    "residual.",
    "Every engine holds the drive over a step at its value at the step's start. MuJoCo's "
    "RK4 shows the pure hold: a delay of half a step, +Ωh/2 in lag at every drive (claim "
    "held-drive-delay), and the hold's gain sinc(Ωh/2), −(Ωh)²/24 in amplitude (claim "
    "held-drive-gain). In the semi-implicit Euler steps (MuJoCo's Euler, Bullet, the "
    "textbook's) the hold and the position update with the new velocity leave no delay; "
    "Chipmunk, which moves the body before it kicks it, delays the drive by a whole step, "
    "+Ωh (claims lag-frequency-shift-*, which measure the delay). Near resonance the lag "
    "is most sensitive to the natural frequency, and an "
    "Euler-type step's frequency error Δω_d shifts it by about −Δω_d/β (claims "
    "lag-frequency-shift-*): at dt = 2 ms, "
    f"{_frequency_shift_at_resonance('symplectic_euler'):+.4f} rad for Bullet and "
    f"{_frequency_shift_at_resonance('implicit_damper_euler'):+.4f} rad for MuJoCo's Euler, "
    f"as large as the hold's Ω_R h/2 = {RESONANCE_DRIVE * 2e-3 / 2:.4f} rad. The textbook "
    "RK4 evaluates the drive at its stages and is fourth order (claim "
    "rk4-stage-drive-fourth-order).",
    "The energy balance integrates the drive's power F ẋ and the damper's c ẋ² by "
    "Simpson's rule on the samples (O(dt⁴)) and compares W − D with the change of "
    "½mẋ² + ½kx²: the held drive's work (MuJoCo's RK4, first order in dt: claim "
    "energy-balance-held-drive) and the Euler-type steps' staggered velocity or implicit "
    "damper (first order: claims energy-balance-first-order-*) show here; the textbook "
    "RK4's residual is fourth order (claim energy-balance-rk4).",
)
