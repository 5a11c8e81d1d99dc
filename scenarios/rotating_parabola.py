"""A bead on the parabola z = λx² in a vertical plane turning at ω about the vertical (§9).

In the rotating plane the bead has the effective potential F = g z − ½ ω² x² per unit
mass: the vertex is stable iff ω² < 2λg, neutral at equality, unstable above. Released
at rest at x = A it oscillates with the exact period T = 4 E(−4λ²A²)/√(2λg − ω²)
(analytic/rotating_curve.py), and the Jacobi integral, the energy in the rotating frame
J = ½ m (ẋ² + ż²) + m g z − ½ m ω² x², is conserved.

Built in MuJoCo as a hinge about the vertical carrying a rotor of very large inertia,
started at ω, and in its frame two slide joints (x, z) coupled by a joint equality with
``polycoef`` (z − z0 = λ (x − x0)², the joints' ``ref`` 0, so z0 = x0 = 0 and the curve
is z = λx²). The rotor keeps ω to the ratio of the bead's inertia m x² to the rotor's
(:data:`ROTOR_INERTIA_RATIO`); its rate is a channel. The textbook integrators integrate
(1 + 4λ²x²) ẍ + 4λ²x ẋ² = (ω² − 2λg) x in the rotating frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from mechval.analytic import rotating_curve as exact
from mechval.engines.mujoco_engine import MujocoModel, point_mass_inertia
from mechval.engines.textbook import METHODS, SecondOrderODE
from mechval.scenarios import measure
from mechval.scenarios.bands import (
    EXPLICIT,
    MS,
    RK4,
    SYMPLECTIC,
    VERLET,
    Band,
    flag_band,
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

X, Z, X_DOT, Z_DOT, OFF_CURVE, RATE = range(6)

ROTOR_INERTIA_RATIO = 1e8
"""The rotor's moment of inertia over m A²: the bead's angular momentum m x² ω changes
the rate by this ratio's inverse, 1e-8 of ω (measured at the check point over a 5 s run at
dt = 1 ms: 9.90e-9 with the default equality, 9.98e-9 with the stiff one), far below every
error here, while the mass matrix (1e8 against 1) stays well conditioned."""

STABLE_BOUND = 2.0
"""A run counts as stable if |x| stays within this many amplitudes: the exact stable
motion never leaves |x| <= |A|, the unstable one grows without bound (on the parabola at
a speed that tends to √(ω² − 2λg)/(2λ)), past 2|A| within each planned run."""


@dataclass(frozen=True)
class RotatingParabolaParams(ScenarioParams):
    """Parameters of the bead on the rotating parabola; every one a finite number."""

    lam: float = param(0.8, "1/m", "λ of the curve z = λx² (> 0)")
    omega: float = param(2.0, "rad/s", "rate ω of the plane about the vertical (>= 0)")
    amplitude: float = param(0.7, "m", "release position x = A, at rest (≠ 0)")
    mass: float = param(1.0, "kg", "bead mass m (> 0)")
    g: float = param(9.81, "m/s²", "gravitational acceleration (> 0)")

    def __post_init__(self):
        for name in ("lam", "mass", "g"):
            self.require_positive(name, getattr(self, name))
        self.require_nonnegative("omega", self.omega)
        if self.amplitude == 0:
            raise ValueError(
                f"parameter amplitude must be != 0, got {self.amplitude!r}: a bead released "
                "at rest at the vertex stays there"
            )


def stability(params: RotatingParabolaParams) -> str:
    """ "stable", "neutral" or "unstable": the vertex of the rotating parabola (§9)."""
    return exact.equilibria(2.0, params.lam, params.omega, g=params.g)[0].stability


def exact_stable(params: RotatingParabolaParams) -> float:
    """1 where the bead released at rest stays bounded (ω² <= 2λg), 0 where it runs away."""
    return 0.0 if stability(params) == "unstable" else 1.0


def exact_period(params: RotatingParabolaParams) -> float:
    """T = 4 E(−4λ²A²)/√(2λg − ω²), s; only where the vertex is stable."""
    return exact.parabola_period(params.lam, params.omega, abs(params.amplitude), g=params.g)


def jacobi(params: RotatingParabolaParams, x, z, x_dot, z_dot):
    """J = ½ m (ẋ² + ż²) + m g z − ½ m ω² x², J, the energy in the rotating frame."""
    m, omega = params.mass, params.omega
    return m * (0.5 * (x_dot**2 + z_dot**2) + params.g * z - 0.5 * omega**2 * x**2)


# --- MuJoCo: a heavy rotor about z carrying slide joints x, z coupled by polycoef ------


def build_mujoco(params: RotatingParabolaParams, options) -> MujocoModel:
    """The rotor hinge (qpos 0) and the bead's slides x, z (qpos 1, 2) on z = λx²."""
    lam, m, a = params.lam, params.mass, params.amplitude
    rotor = ROTOR_INERTIA_RATIO * m * a * a
    bead = point_mass_inertia(0.0)
    xml = f"""
<mujoco model="rotating_parabola">
  <option gravity="0 0 {-params.g!r}"/>
  <worldbody>
    <body name="rotor">
      <joint name="spin" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="{rotor!r} {rotor!r} {rotor!r}"/>
      <body name="bead">
        <joint name="x" type="slide" axis="1 0 0"/>
        <joint name="z" type="slide" axis="0 0 1"/>
        <inertial pos="0 0 0" mass="{m!r}" diaginertia="{bead!r} {bead!r} {bead!r}"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint name="curve" joint1="z" joint2="x" polycoef="0 0 {lam!r} 0 0"/>
  </equality>
</mujoco>"""

    def initialise(model, data):
        data.qpos[:] = (0.0, a, lam * a * a)
        data.qvel[:] = (params.omega, 0.0, 0.0)

    def read_rollout(model, states, sensordata, values):
        # Full-physics state: [time, spin, x, z, spin rate, ẋ, ż, ...].
        x, z = states[:, 2], states[:, 3]
        values[:, X], values[:, Z] = x, z
        values[:, X_DOT], values[:, Z_DOT] = states[:, 5], states[:, 6]
        values[:, OFF_CURVE] = z - lam * x * x
        values[:, RATE] = states[:, 4]

    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
        model_info={"rotor_inertia": rotor},
    )


# --- textbook: the ODE in x in the rotating frame -------------------------------------


def build_textbook(params: RotatingParabolaParams, options) -> SecondOrderODE:
    """(1 + 4λ²x²) ẍ = (ω² − 2λg) x − 4λ²x ẋ²; z = λx² and ż = 2λxẋ follow."""
    lam2 = 4.0 * params.lam**2
    stiffness = params.omega**2 - 2.0 * params.lam * params.g

    def acceleration(q, v):
        return (stiffness * q - lam2 * q * v * v) / (1.0 + lam2 * q * q)

    def channels(q, v, values):
        x, x_dot = q[:, 0], v[:, 0]
        values[:, X], values[:, Z] = x, params.lam * x * x
        values[:, X_DOT], values[:, Z_DOT] = x_dot, 2.0 * params.lam * x * x_dot
        values[:, OFF_CURVE] = math.nan
        values[:, RATE] = math.nan

    return SecondOrderODE(
        q0=np.array([params.amplitude]),
        v0=np.array([0.0]),
        acceleration=acceleration,
        channels=channels,
    )


# --- observables -------------------------------------------------------------------


def _period(run: Measurement) -> Comparison:
    if run.reference["stability"] != "stable":
        return Comparison.unavailable(
            f"the vertex is {run.reference['stability']} (ω² >= 2λg): no oscillation"
        )
    trajectory = run.trajectory
    period = measure.oscillation_period(trajectory.times, trajectory["x"], trajectory["x_dot"])
    if period is None:
        return Comparison.unavailable("fewer than two upward crossings of x = 0 in the run")
    return measure.relative(period, run.reference["period"])


def _stable(run: Measurement) -> Comparison:
    reach = float(np.max(np.abs(run.trajectory["x"]))) / abs(run.params.amplitude)
    measured = 1.0 if reach <= STABLE_BOUND else 0.0
    note = f"max |x| = {reach:.3g} |A|; exact: the vertex is {run.reference['stability']}"
    return measure.flag(measured, exact_stable(run.params), note=note)


def _constraint_violation(run: Measurement) -> Comparison:
    return measure.deviation(run.trajectory.times, np.abs(run.trajectory["off_curve"]))


def _jacobi_drift(run: Measurement) -> Comparison:
    t = run.trajectory
    j = jacobi(run.params, t["x"], t["z"], t["x_dot"], t["z_dot"])
    scale = run.scenario.energy_scale(run.params)
    return measure.deviation(t.times, np.abs(j - run.reference["jacobi"]) / scale)


def _rate_variation(run: Measurement) -> Comparison:
    rate = run.trajectory["rate"]
    if run.params.omega == 0:
        return measure.deviation(run.trajectory.times, np.abs(rate))
    return measure.deviation(run.trajectory.times, np.abs(rate / run.params.omega - 1.0))


# --- the report's plan -------------------------------------------------------------

PHYSICS = {"lam": 0.8, "mass": 1.0, "g": 9.81}
"""λ = 0.8 /m, m = 1 kg, g = 9.81 m/s²: ω_c = √(2λg) = 3.962 rad/s."""

CRITICAL = math.sqrt(2 * PHYSICS["lam"] * PHYSICS["g"])

CHECK = Case("ω = 2, A = 0.7 (T = 2.3210 s)", {**PHYSICS, "omega": 2.0, "amplitude": 0.7})
"""PHYSICS.md's check point: T = 2.3210169179673 s."""
STILL = Case("ω = 0, A = 0.7", {**PHYSICS, "omega": 0.0, "amplitude": 0.7})
UNSTABLE = Case("ω = 5 > ω_c, A = 0.1", {**PHYSICS, "omega": 5.0, "amplitude": 0.1})

STIFF_EQUALITY = {"equality_solref_timeconst": 0.002, "equality_impedance": 0.9999}
"""MuJoCo's equality at 2 dt (1 ms steps) and an impedance of 0.9999: at the check point
the period error falls from 4.3e-3 to 6e-5 (the impedance, not the time constant, sets
it: timeconst 5 ms alone doubled the error) and |z − λx²| from 4e-3 m to 2e-5 m. With the
default equality the integrator matters too: implicitfast at 1 ms gives 1.6e-5, below
the stiff equality's 6.4e-5 (under Euler), though its bead still leaves the curve by
3.9 mm."""

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", STIFF_EQUALITY),
    ("mujoco", {"integrator": "implicitfast"}),
    ("bullet", {}),
    ("pymunk", {}),
    ("textbook", {}),
    *(("textbook", {"method": method}) for method in METHODS),
)
"""MuJoCo's default profile (its default soft equality), the stiff equality, and
implicitfast (which damps the soft equality's spring differently); Bullet and pymunk, to
show why they have no model; the textbook methods."""

SWEEP_OPTION_SETS = (("mujoco", {}), ("mujoco", STIFF_EQUALITY), ("textbook", {}))
"""The sweeps run MuJoCo's two equalities and the default textbook method, to keep the
report's time (RK4, at round-off in the tables, costs half the plan's time per run)."""

# The longest period in the plan, A = 0.9 at ω = 2, is 2.577 s: its second upward crossing
# of x = 0 comes at 7T/4 = 4.51 s (4.53 s in MuJoCo's default, 0.4% slower).
DURATION = 5.0

NOTES = (
    "MuJoCo: the rotor is a hinge about the vertical with a moment of inertia 1e8 m A², "
    "started at ω; the bead's changing m x² ω makes its rate vary by about 1e-8 of ω (the "
    "rate_variation observable). The bead rides on two slide joints in the rotor's frame, "
    "held on z = λx² by a joint equality with polycoef. That equality is soft: with "
    "MuJoCo's default solref (0.02 s, 1) and solimp (0.9, 0.95) the bead leaves the curve "
    "by millimetres, the Jacobi integral drifts by about a percent and the period is long "
    "by a few parts in a thousand, set by the impedance below 1 more than by the time "
    "constant. The stiff option set (timeconst 2 dt, impedance 0.9999) is the adapter's "
    "equality_solref_timeconst and equality_impedance, applied to every equality. "
    "MuJoCo's period error depends on the integrator as well as on the soft equality "
    "(measured at the check point, default solref, dt = 4 / 2 / 1 ms): Euler 1.8e-3 / "
    "2.8e-3 / 4.3e-3 and RK4 3.5e-3 / 4.6e-3 / 5.0e-3, growing as dt falls; implicit and "
    "implicitfast 1.3e-4 / 1.1e-4 / 1.6e-5, which at 1 ms is below the stiff equality's "
    "6.4e-5. The bead leaves the curve by 3.4 to 4.3 mm in every one of these runs: the "
    "soft equality's violation barely depends on the integrator, its effect on the "
    "period does.",
    "The Jacobi integral J = ½ m (ẋ² + ż²) + m g z − ½ m ω² x² is the bead's energy in "
    "the rotating frame at the nominal ω; its drift is quoted in units of m g λ A² (the "
    "release height's potential energy); a bead that runs away reaches energies of order "
    "(x/A)² times that scale (x/A ≈ 80 in the unstable case), and its drift grows with "
    "them. A bead is judged stable if |x| stays within "
    f"{STABLE_BOUND:g} |A| over the run; the exact answer is ω² <= 2λg (at equality every x "
    "is an equilibrium, so a bead released at rest stays put).",
    "Bullet and pymunk have no model: pymunk is two-dimensional, with no rotating frame, "
    "and Bullet has neither a joint that follows a curve nor a nonlinear coupling of two "
    "joints (its gear constraint ties two joints' velocities by a constant ratio).",
)


# --- bands: what a careful user should expect of each engine (mechval.scenarios.bands) ---

BANDS = (
    *flag_band(
        "rotating_parabola",
        "stable",
        ("mujoco", "textbook"),
        "the vertex is stable iff ω² < 2 λ g; the report's cases are at ω = 0, 2 and "
        "5 rad/s against ω_c = 3.96 rad/s, far from the threshold",
    ),
    Band(
        "rotating_parabola",
        "constraint_violation",
        "mujoco",
        1e-4,
        "a stiff equality (time constant 0.002 s) sags by about g τ² = 4e-5 m",
        {"equality_solref_timeconst": 0.002},
    ),
    Band(
        "rotating_parabola",
        "constraint_violation",
        "mujoco",
        1e-2,
        "the bead is held on the curve by MuJoCo's soft equality constraint (time constant "
        "τ = 0.02 s): it sags off the curve by about g τ² = 4e-3 m",
    ),
    Band(
        "rotating_parabola",
        "period",
        "mujoco",
        1e-2,
        "the soft equality lets the bead off the curve by g τ² = 4e-3 m (τ = 0.02 s), which "
        "changes the curve it moves on and its period by a few 1e-3",
    ),
    *(
        Band(
            "rotating_parabola",
            "period",
            "textbook",
            1e-2,
            "the bead's ODE has a position-dependent mass, m (1 + 4 λ² x²): there "
            "symplectic Euler is not symplectic and is first order like explicit Euler: "
            "period error of order ω h = 3e-3 at h = 1 ms",
            method,
            dt_max=5 * MS,
            order=1,
        )
        for method in (SYMPLECTIC, EXPLICIT)
    ),
    Band(
        "rotating_parabola",
        "period",
        "textbook",
        1e-5,
        "velocity Verlet is second order even with a position-dependent mass: (ω h)² = 1e-5",
        VERLET,
        dt_max=5 * MS,
        order=2,
    ),
    Band(
        "rotating_parabola",
        "period",
        "textbook",
        1e-10,
        "RK4: period error O((ω h)⁴) = 1e-10 at ω = 2.7 rad/s, h = 1 ms",
        RK4,
        dt_max=5 * MS,
        order=4,
    ),
)

BANDS += (
    Band(
        "rotating_parabola",
        "jacobi_drift",
        "textbook",
        1e-9,
        "the Jacobi integral is conserved in the rotating frame; RK4's error in it is "
        "O((ω h)⁴) per period, slowly secular: < 1e-9 over 5 s at h = 1 ms",
        RK4,
        dt_max=5 * MS,
        order=4,
    ),
    Band(
        "rotating_parabola",
        "jacobi_drift",
        "textbook",
        1e-3,
        "velocity Verlet is second order: the Jacobi integral is off by O((ω h)²) = 1e-5, "
        "more where the unstable case's x grows and the rate with it: 1e-3",
        VERLET,
        dt_max=5 * MS,
        order=2,
    ),
)


class RotatingParabola(Scenario):
    """A bead on a parabola in a plane turning about the vertical: stability and period."""

    name = "rotating_parabola"
    bands = BANDS
    version = "1"
    summary = "bead on z = λx² turning at ω about the vertical; stable iff ω² < 2λg, T from E (§9)"
    params_type = RotatingParabolaParams
    default_duration = DURATION
    channels = (
        ChannelSpec("x", "m", "bead position along the plane's horizontal axis"),
        ChannelSpec("z", "m", "bead height above the vertex"),
        ChannelSpec("x_dot", "m/s", "ẋ in the rotating frame"),
        ChannelSpec("z_dot", "m/s", "ż"),
        ChannelSpec(
            "off_curve",
            "m",
            "z − λx² from the engine's own joint positions (MuJoCo's soft equality)",
            absent="the textbook ODE is in x alone: the bead is on the curve by construction",
        ),
        ChannelSpec(
            "rate",
            "rad/s",
            "rate of the rotor (MuJoCo's hinge velocity)",
            absent="the textbook ODE holds ω exactly",
        ),
    )
    observables = (
        ObservableSpec(
            "period",
            "s",
            "mean spacing of the upward crossings of x = 0 over the run, against "
            "4 E(−4λ²A²)/√(2λg − ω²); only where the vertex is stable",
            _period,
            requires=("x", "x_dot"),
            # RK4 at dt = 1 ms: 6e-13 relative (1.4e-12 s), at the crossings' rounding.
            convergence_floor=2e-12,
            saturation=0.01,
        ),
        ObservableSpec(
            "stable",
            "1",
            f"1 if |x| stays within {STABLE_BOUND:g} |A| over the run, else 0; exact: 1 iff "
            "ω² <= 2λg",
            _stable,
            kind=Kind.FLAG,
            requires=("x",),
        ),
        ObservableSpec(
            "constraint_violation",
            "m",
            "max |z − λx²| of the engine's own joints",
            _constraint_violation,
            kind=Kind.DEVIATION,
            requires=("off_curve",),
        ),
        ObservableSpec(
            "jacobi_drift",
            "1",
            "max |J(t) − J(0)| / (m g λ A²), J the energy in the rotating frame",
            _jacobi_drift,
            kind=Kind.DEVIATION,
            requires=("x", "z", "x_dot", "z_dot"),
        ),
        ObservableSpec(
            "rate_variation",
            "1",
            "max |Ω(t)/ω − 1| of the rotor's rate (max |Ω| in rad/s where ω = 0)",
            _rate_variation,
            kind=Kind.DEVIATION,
            requires=("rate",),
        ),
    )
    builders = {"mujoco": build_mujoco, "textbook": build_textbook}
    unsupported = {
        "bullet": "Bullet has no joint that follows a curve and no nonlinear coupling of two "
        "joints (its gear constraint ties two joints' velocities by a constant ratio); a "
        "faceted track in a rotating multibody would measure contact on moving pieces, not "
        "the bead on z = λx²",
        "pymunk": "pymunk is 2-D: a plane turning about an axis in itself needs three "
        "dimensions, and pymunk has no rotating frame (no centrifugal or Coriolis force)",
    }

    def reference(self, params: RotatingParabolaParams, model_info: Mapping[str, float]):
        kind = stability(params)
        a = params.amplitude
        return {
            "stability": kind,
            "period": exact_period(params) if kind == "stable" else None,
            "jacobi": jacobi(params, a, params.lam * a * a, 0.0, 0.0),
        }

    def initial_channels(self, params: RotatingParabolaParams) -> Mapping[str, float]:
        a = params.amplitude
        return {
            "x": a,
            "z": params.lam * a * a,
            "x_dot": 0.0,
            "z_dot": 0.0,
            "off_curve": 0.0,
            "rate": params.omega,
        }

    def energy(self, params: RotatingParabolaParams, trajectory: Trajectory) -> np.ndarray:
        """The Jacobi integral (conserved in the rotating frame), J."""
        t = trajectory
        return jacobi(params, t["x"], t["z"], t["x_dot"], t["z_dot"])

    def energy_scale(self, params: RotatingParabolaParams) -> float:
        """m g λ A², the potential energy of the release height, J."""
        return params.mass * params.g * params.lam * params.amplitude**2

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: the check point, ω = 0 and an unstable ω, stability across ω_c and the
        period against A, dt = 1 ms, 5 s; the check point at dt = 4, 2, 1 ms. Quick:
        MuJoCo's two profiles and the default textbook method, 2.5 s at dt = 2 ms."""
        if quick:
            option_sets = SWEEP_OPTION_SETS
            dt, duration = 2e-3, 2.5
            omegas: tuple[float, ...] = (2.0, 5.0)
            amplitudes: tuple[float, ...] = (0.3, 0.7)
            sweep_option_sets = option_sets
        else:
            option_sets, dt, duration = OPTION_SETS, 1e-3, DURATION
            sweep_option_sets = SWEEP_OPTION_SETS
            omegas = (0.0, 2.0, 3.5, 4.5, 6.0)
            amplitudes = (0.1, 0.3, 0.5, 0.7, 0.9)
        return ReportPlan(
            option_sets=option_sets,
            dt=dt,
            duration=duration,
            cases=(CHECK, STILL, UNSTABLE),
            figure_case=CHECK,
            sweeps=(
                Sweep(
                    "stable",
                    "omega",
                    omegas,
                    title="Stability of the vertex against ω",
                    caption=(
                        f"1: the bead stays within {STABLE_BOUND:g} |A| of the vertex, 0: it "
                        f"runs away. The exact step is at ω_c = √(2λg) = {CRITICAL:.3f} "
                        "rad/s; every model switches there."
                    ),
                    base={**PHYSICS, "amplitude": 0.1},
                    exact=exact_stable,
                    option_sets=sweep_option_sets,
                ),
                Sweep(
                    "period",
                    "amplitude",
                    amplitudes,
                    title="Period against amplitude at ω = 2 rad/s",
                    caption=(
                        "The period grows with amplitude as 4 E(−4λ²A²)/√(2λg − ω²): the "
                        "bead's path along the steepening curve lengthens faster than its "
                        "speed. MuJoCo's default soft equality makes it slower; the error "
                        "panel shows by how much."
                    ),
                    base={**PHYSICS, "omega": 2.0},
                    exact=exact_period,
                    option_sets=sweep_option_sets,
                ),
            ),
            time_series=(
                TimeSeries(
                    "off_curve",
                    "Distance from the curve over time",
                    (
                        "z − λx² of MuJoCo's bead: its soft equality lets the bead sag below "
                        "the curve where the load is largest (at the vertex, fastest) and "
                        "the stiff option set holds it about 200 times closer."
                    ),
                    exact=lambda params, times: np.zeros_like(times),
                ),
            ),
            dts=() if quick else (0.004, 0.002, 0.001),
            convergence_cases=() if quick else (CHECK,),
            notes=NOTES,
        )
