"""A bead on the parabola z = λx² in a vertical plane turning at ω about the vertical (§9).

In the rotating plane the bead has the effective potential F = g z − ½ ω² x² per unit
mass: the vertex is stable iff ω² < 2λg, neutral at equality, unstable above. Released
at rest at x = A it oscillates with the exact period T = 4 E(−4λ²A²)/√(2λg − ω²)
(analytic/rotating_curve.py), and the Jacobi integral, the energy in the rotating frame
J = ½ m (ẋ² + ż²) + m g z − ½ m ω² x², is conserved.

Built in MuJoCo as a hinge about the vertical carrying a rotor, started at ω, and in its
frame two slide joints (x, z) coupled by a joint equality with ``polycoef``
(z − z0 = λ (x − x0)², the joints' ``ref`` 0, so z0 = x0 = 0 and the curve is z = λx²).
The rotor's moment of inertia is the parameter ``rotor_inertia`` times m A², a modelling
choice (a :class:`~mechval.scenarios.claims.Nuisance`): the rotor holds ω to 1 /
rotor_inertia, and it must not be heavier than that needs, because MuJoCo divides its
solver's convergence test by ``stat.meaninertia`` (the mean of the mass matrix's diagonal)
and a rotor of 1e8 m A² starved Newton (under one iteration a step: claim
rotor-starves-solver, and :data:`ROTOR_INERTIA`). The textbook integrators integrate
(1 + 4λ²x²) ẍ + 4λ²x ẋ² = (ω² − 2λg) x in the rotating frame.

The bands' error models are written here too: MuJoCo's documented soft-constraint law
solved exactly (:func:`soft_equality_run`, as the modified equation of its semi-implicit
integrators; the engine's pieces of the law in :mod:`~mechval.engines.mujoco_soft`), and
each textbook method's modified equation
(:func:`~mechval.engines.modified_equations.modified_equation`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from ..analytic import rotating_curve as exact
from ..engines import mujoco_soft
from ..engines.modified_equations import modified_motion
from ..engines.mujoco_engine import MujocoModel, NamedRollout, point_mass_inertia
from ..engines.textbook import METHODS, SecondOrderODE
from . import base, measure
from .bands import Band, BandRun, band_run
from .claims import (
    Claim,
    Nuisance,
    Ratio,
    Setup,
    Slope,
    Unchanged,
    Vary,
)
from .plan import Case, ReportPlan, Sweep, TimeSeries

CHANNELS = (
    base.ChannelSpec("x", "m", "bead position along the plane's horizontal axis"),
    base.ChannelSpec("z", "m", "bead height above the vertex"),
    base.ChannelSpec("x_dot", "m/s", "ẋ in the rotating frame"),
    base.ChannelSpec("z_dot", "m/s", "ż"),
    base.ChannelSpec(
        "off_curve",
        "m",
        "z − λx² from the engine's own joint positions (MuJoCo's soft equality)",
        absent="the textbook ODE is in x alone: the bead is on the curve by construction",
    ),
    base.ChannelSpec(
        "rate",
        "rad/s",
        "rate of the rotor (MuJoCo's hinge velocity)",
        absent="the textbook ODE holds ω exactly",
    ),
)

X, Z, X_DOT, Z_DOT, OFF_CURVE, RATE = base.column_indices(
    CHANNELS, "x", "z", "x_dot", "z_dot", "off_curve", "rate"
)

ROTOR_INERTIA = 1e6
"""Default of the parameter ``rotor_inertia``: the rotor's moment of inertia over m A².

The rotor and the bead share the angular momentum (I + m x²) Ω, so while |x| <= |A| the
rate varies by at most m A² / I = 1 / rotor_inertia (the observable rate_variation, and
its band). The rate's variation shifts the period in proportion to 1 / rotor_inertia
(claim ``rotor-shift-scales``): at this default by about 1 % of the smallest MuJoCo
period error here, the stiff equality's. A rotor 100 times heavier, 1e8 m A², starves
MuJoCo's solver: its convergence test is divided by stat.meaninertia (the mean of the
mass matrix's diagonal at qpos0, here about I / 3), so Newton stops after under one
iteration a step and the period error grows more than ten-fold (claim
``rotor-starves-solver``). 1e6 is the lightest value whose rate variation stays within
1e-6; at it the solver converges (claim ``rotor-converges``), and 10 times heavier or
lighter moves no headline error by 10 % (the rotor_inertia nuisance's claims)."""

EQUALITY_SOLREF = (0.02, 1.0)
"""The curve's equality's solref (time constant τ s, damping ratio): MuJoCo's default,
written into the model so that the bands' model (:func:`soft_equality_run`) is derived
from the same numbers."""

EQUALITY_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
"""The equality's solimp (d0, d_width, width m, midpoint, power): MuJoCo's default."""

STABLE_BOUND = 2.0
"""A run counts as stable if |x| stays within this many amplitudes: the exact stable
motion never leaves |x| <= |A|, the unstable one grows without bound (on the parabola at
a speed that tends to √(ω² − 2λg)/(2λ)), past 2|A| within each planned run."""


@dataclass(frozen=True)
class RotatingParabolaParams(base.ScenarioParams):
    """Parameters of the bead on the rotating parabola; every one a finite number."""

    lam: float = base.param(0.8, "1/m", "λ of the curve z = λx² (> 0)", positive=True)
    omega: float = base.param(
        2.0, "rad/s", "rate ω of the plane about the vertical (>= 0)", nonnegative=True
    )
    amplitude: float = base.param(0.7, "m", "release position x = A, at rest (≠ 0)")
    mass: float = base.param(1.0, "kg", "bead mass m (> 0)", positive=True)
    g: float = base.param(9.81, "m/s²", "gravitational acceleration (> 0)", positive=True)
    rotor_inertia: float = base.param(
        ROTOR_INERTIA,
        "1",
        "MuJoCo's rotor: its moment of inertia over m A² (> 0), a modelling choice that holds "
        "ω to 1 / rotor_inertia while |x| <= |A|",
        positive=True,
    )

    def validate(self) -> None:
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


# --- MuJoCo: a rotor about z carrying slide joints x, z coupled by polycoef ------------


def rotor_inertia(params: RotatingParabolaParams) -> float:
    """The rotor's moment of inertia, kg m²: rotor_inertia x m A²."""
    return params.rotor_inertia * params.mass * params.amplitude**2


def build_mujoco(params: RotatingParabolaParams, options) -> MujocoModel:
    """The rotor hinge (qpos 0) and the bead's slides x, z (qpos 1, 2) on z = λx²."""
    lam, m, a = params.lam, params.mass, params.amplitude
    rotor = rotor_inertia(params)
    bead = point_mass_inertia(0.0)
    solref = " ".join(f"{value!r}" for value in EQUALITY_SOLREF)
    solimp = " ".join(f"{value!r}" for value in EQUALITY_SOLIMP)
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
    <joint name="curve" joint1="z" joint2="x" polycoef="0 0 {lam!r} 0 0"
           solref="{solref}" solimp="{solimp}"/>
  </equality>
</mujoco>"""

    def initialise(model, data):
        data.qpos[:] = (0.0, a, lam * a * a)
        data.qvel[:] = (params.omega, 0.0, 0.0)

    def read_rollout(model, states, sensordata, values):
        view = NamedRollout(model, states, sensordata)
        x, z = view.qpos["x"], view.qpos["z"]
        values[:, X], values[:, Z] = x, z
        values[:, X_DOT], values[:, Z_DOT] = view.qvel["x"], view.qvel["z"]
        values[:, OFF_CURVE] = z - lam * x * x
        values[:, RATE] = view.qvel["spin"]

    info = {"rotor_inertia": rotor}
    return MujocoModel(xml=xml, initialise=initialise, read_rollout=read_rollout, model_info=info)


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


# --- the bands' error models: MuJoCo's soft equality, the textbook methods ---------------

MODEL_RTOL = 1e-11
"""rtol of the textbook models' DOP853 solves: their periods are read to ~1e-10, below every
error they predict (the smallest, velocity Verlet's at 1 ms, is 1e-7)."""

SOFT_LAW_RTOL = 1e-10
"""rtol of the soft law's LSODA solves (stiff where τ is short: the stiff option set's
spring is 500 rad/s against the bead's 3): their period errors agree with DOP853's at
rtol 1e-11 to 1e-3 of themselves, at a tenth of the cost."""

FLOW_STEP = 1e-6
"""s: the step along the flow of the central difference that gives ȧ of the soft law's
acceleration (its truncation ~1e-12 and its rounding ~1e-9 of ȧ)."""


class SoftEqualityRun(NamedTuple):
    """The bead held on the curve by MuJoCo's soft-constraint law, solved exactly."""

    period_error: float | None
    """Signed relative error of the period read by the run's estimator; None: no period."""
    violation: float
    """max |z − λx²|, m."""
    jacobi_drift: float
    """max |J − J0| / (m g λ A²) while |x| <= STABLE_BOUND |A|."""
    rate_variation: float
    """max |Ω/ω − 1| of the rotor (max |Ω| where ω = 0: 0)."""


def _soft_law_rhs(
    params: RotatingParabolaParams,
    timeconst: float,
    dampratio: float,
    solimp: tuple[float, ...],
    step: float,
) -> Callable:
    """The right-hand side (x, z, ẋ, ż) → its rate of :func:`soft_equality_run`'s flow: the
    soft law itself (``step`` 0), or its symplectic-Euler modified equation at h = ``step``."""
    lam, omega, g, m, a = params.lam, params.omega, params.g, params.mass, params.amplitude
    d_width = solimp[1]
    stiffness = 1.0 / (d_width**2 * timeconst**2 * dampratio**2)
    damping = 2.0 / (d_width * timeconst)
    diag_approx = 2.0 / m
    rotor = rotor_inertia(params)
    momentum = (rotor + m * a * a) * omega

    def acceleration(x, z, vx, vz):
        omega2 = (momentum / (rotor + m * x * x)) ** 2
        r = z - lam * x * x
        d = mujoco_soft.impedance(r, solimp)
        aref = -damping * (vz - 2.0 * lam * x * vx) - stiffness * d * r
        unconstrained = -2.0 * lam * x * omega2 * x - g  # J a0
        inverse_mass = (1.0 + 4.0 * lam * lam * x * x) / m  # J M⁻¹ Jᵀ
        force = (aref - unconstrained) / ((1.0 - d) / d * diag_approx + inverse_mass)
        return omega2 * x - 2.0 * lam * x * force / m, -g + force / m

    def rhs(t, y):
        x, z, vx, vz = y
        ax, az = acceleration(x, z, vx, vz)
        if not step:
            return (vx, vz, ax, az)
        e = FLOW_STEP
        ahead = acceleration(x + e * vx, z + e * vz, vx + e * ax, vz + e * az)
        behind = acceleration(x - e * vx, z - e * vz, vx - e * ax, vz - e * az)
        half = 0.5 * step
        return (
            vx + half * ax,
            vz + half * az,
            ax - half * (ahead[0] - behind[0]) / (2.0 * e),
            az - half * (ahead[1] - behind[1]) / (2.0 * e),
        )

    return rhs


def _model_period(params: RotatingParabolaParams, times, x, x_dot) -> float | None:
    """Signed relative error of the period a model's samples give, read as a run's is; None
    where the vertex is not stable or the samples cross x = 0 upwards fewer than twice."""
    if stability(params) != "stable":
        return None
    measured = measure.oscillation_period(times, x, x_dot)
    return None if measured is None else measured / exact_period(params) - 1.0


def _model_drift(params: RotatingParabolaParams, x, z, x_dot, z_dot) -> float:
    """max |J − J0| / (m g λ A²) of a model's samples while |x| <= STABLE_BOUND |A|."""
    lam, a = params.lam, params.amplitude
    rows = bounded_rows(params, x)
    j = jacobi(params, x[rows], z[rows], x_dot[rows], z_dot[rows])
    drift = np.max(np.abs(j - jacobi(params, a, lam * a * a, 0.0, 0.0)))
    return float(drift / (params.mass * params.g * lam * a * a))


@functools.lru_cache(maxsize=512)
def soft_equality_run(
    params: RotatingParabolaParams,
    timeconst: float,
    dampratio: float,
    solimp: tuple[float, ...],
    step: float,
    duration: float,
    sample: float,
) -> SoftEqualityRun:
    """The bead and the rotor under MuJoCo's soft-constraint law (Computation: "Soft
    constraints"), solved by LSODA and sampled every ``sample`` s.

    The rotor turns freely and shares the bead's angular momentum: Ω = (I + m A²) ω /
    (I + m x²). In the rotating frame the bead's unconstrained acceleration is
    a0 = (Ω² x, −g); the
    equality's residual is r = z − λx², its Jacobian J = (−2λx, 1). MuJoCo's solver makes
    J q̈ the blend of the unconstrained J a0 and the reference acceleration
    aref = −b J q̇ − k d(r) r (b = 2 / (d_width τ), k = 1 / (d_width² τ² ζ²)) weighted by
    the regulariser R = (1 − d)/d · Â, where Â = 2/m is its approximation of J M⁻¹ Jᵀ
    (the two slides' inverse weights at qpos0, exact 1/m at x = 0): the constraint force
    is f = (aref − J a0) / (R + J M⁻¹ Jᵀ). J̇ q̇ = −2λẋ², the curve's curvature, is not in
    aref: the spring holds it, so the bead sags by 2λẋ²τ² (2 − d_width) where it crosses
    the vertex (claim sag-at-vertex).

    With ``step`` = h > 0 it is the flow MuJoCo's semi-implicit integrators follow: the
    modified equation of symplectic Euler, q̇ = v + (h/2) a, v̇ = a − (h/2) ȧ
    (:func:`~mechval.engines.modified_equations.modified_equation`), ȧ taken by a central
    difference along the flow. Its velocity lags the position's rate by (h/2) a, so the
    solver sees the constraint velocity J q̇ + (h/2) J̇ q̇ and the sag shrinks by the factor
    1 − h/(d_width τ) (at the stiff option set's τ = 2h, to a half); and its energy error is
    first order, as symplectic Euler's. With ``step`` = 0 (RK4, fourth order) the law itself.
    """
    lam, m, a = params.lam, params.mass, params.amplitude
    times = sample * np.arange(round(duration / sample) + 1)
    solution = solve_ivp(
        _soft_law_rhs(params, timeconst, dampratio, solimp, step),
        (0.0, times[-1]),
        (a, lam * a * a, 0.0, 0.0),
        method="LSODA",
        rtol=SOFT_LAW_RTOL,
        atol=1e-13,
        t_eval=times,
    )
    x, z, vx, vz = solution.y
    rotor = rotor_inertia(params)
    rate = 0.0 if params.omega == 0 else np.max(np.abs(m * (a * a - x * x) / (rotor + m * x * x)))
    return SoftEqualityRun(
        _model_period(params, times, x, vx),
        float(np.max(np.abs(z - lam * x * x))),
        _model_drift(params, x, z, vx, vz),
        float(rate),
    )


def mujoco_model_run(run: BandRun) -> SoftEqualityRun:
    """:func:`soft_equality_run` for a MuJoCo run's options: the equality's solref and
    solimp as the model writes them or the options override them, the time constant
    raised to 2 dt as MuJoCo's refsafe does, its semi-implicit integrators' step."""
    timeconst = run.options.get("equality_solref_timeconst") or EQUALITY_SOLREF[0]
    impedance = run.options.get("equality_impedance")
    solimp = EQUALITY_SOLIMP if impedance is None else (impedance, impedance, *EQUALITY_SOLIMP[2:])
    return soft_equality_run(
        run.p,
        mujoco_soft.safe_timeconst(timeconst, run.dt),
        EQUALITY_SOLREF[1],
        tuple(solimp),
        run.dt if mujoco_soft.is_semi_implicit(run.options) else 0.0,
        run.duration,
        run.dt,
    )


def _jet(params: RotatingParabolaParams, x: float, v: float) -> tuple[float, ...]:
    """The textbook ODE's a = (S x − c x v²)/(1 + c x²) (c = 4λ², S = ω² − 2λg) with its
    partial derivatives (a, a_x, a_v, a_xx, a_xv, a_vv), for the modified equations."""
    c = 4.0 * params.lam**2
    s = params.omega**2 - 2.0 * params.lam * params.g
    mass = 1.0 + c * x * x  # the position-dependent mass, over m
    load = s - c * v * v
    return (
        load * x / mass,
        load * (1.0 - c * x * x) / mass**2,
        -2.0 * c * x * v / mass,
        -2.0 * c * x * load * (3.0 - c * x * x) / mass**3,
        -2.0 * c * v * (1.0 - c * x * x) / mass**2,
        -2.0 * c * x / mass,
    )


class TextbookModelRun(NamedTuple):
    """A textbook method's run as its modified equation predicts it."""

    period_error: float | None
    """Signed relative error of the period read by the run's estimator; None: no period."""
    jacobi_drift: float
    """max |J − J0| / (m g λ A²) while |x| <= STABLE_BOUND |A|."""


@functools.lru_cache(maxsize=512)
def textbook_model_run(
    params: RotatingParabolaParams, method: str, dt: float, duration: float
) -> TextbookModelRun:
    """The modified equation of ``method`` at step dt
    (:func:`~mechval.engines.modified_equations.modified_motion`) solved by DOP853 and
    sampled every dt, read as a run is; z = λx² and ż = 2λxẋ on the curve."""
    lam = params.lam
    start = (params.amplitude, 0.0)
    jet = functools.partial(_jet, params)
    times, x, v = modified_motion(method, dt, jet, start, duration, rtol=MODEL_RTOL)
    return TextbookModelRun(
        _model_period(params, times, x, v),
        _model_drift(params, x, lam * x * x, v, 2.0 * lam * x * v),
    )


# --- observables -------------------------------------------------------------------


def _period(run: base.Measurement) -> base.Comparison:
    if run.reference["stability"] != "stable":
        return base.Comparison.unavailable(
            f"the vertex is {run.reference['stability']} (ω² >= 2λg): no oscillation"
        )
    trajectory = run.trajectory
    period = measure.oscillation_period(trajectory.times, trajectory["x"], trajectory["x_dot"])
    if period is None:
        return base.Comparison.unavailable("fewer than two upward crossings of x = 0 in the run")
    return measure.relative(period, run.reference["period"])


def _stable(run: base.Measurement) -> base.Comparison:
    reach = float(np.max(np.abs(run.trajectory["x"]))) / abs(run.params.amplitude)
    measured = 1.0 if reach <= STABLE_BOUND else 0.0
    note = f"max |x| = {reach:.3g} |A|; exact: the vertex is {run.reference['stability']}"
    return measure.flag(measured, exact_stable(run.params), note=note)


def _constraint_violation(run: base.Measurement) -> base.Comparison:
    return measure.deviation(run.trajectory.times, np.abs(run.trajectory["off_curve"]))


def bounded_rows(params: RotatingParabolaParams, x) -> np.ndarray:
    """The rows up to the first where |x| leaves STABLE_BOUND |A| (all of a bounded run)."""
    out = np.abs(np.asarray(x)) > STABLE_BOUND * abs(params.amplitude)
    end = int(np.argmax(out)) if out.any() else len(out)
    return np.arange(len(out)) < end


def _jacobi_drift(run: base.Measurement) -> base.Comparison:
    t = run.trajectory
    rows = bounded_rows(run.params, t["x"])
    j = jacobi(run.params, t["x"][rows], t["z"][rows], t["x_dot"][rows], t["z_dot"][rows])
    scale = run.scenario.energy_scale(run.params)
    note = ""
    if not rows.all():
        note = (
            f"compared while |x| <= {STABLE_BOUND:g} |A|, up to t = {t.times[rows][-1]:.3g} s "
            "(the bead runs away)"
        )
    return measure.deviation(t.times[rows], np.abs(j - run.reference["jacobi"]) / scale, note)


def _rate_variation(run: base.Measurement) -> base.Comparison:
    rate = run.trajectory["rate"]
    if run.params.omega == 0:
        return measure.deviation(run.trajectory.times, np.abs(rate))
    return measure.deviation(run.trajectory.times, np.abs(rate / run.params.omega - 1.0))


OBSERVABLES = (
    base.ObservableSpec(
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
    base.ObservableSpec(
        "stable",
        "1",
        f"1 if |x| stays within {STABLE_BOUND:g} |A| over the run, else 0; exact: 1 iff ω² <= 2λg",
        _stable,
        kind=base.Kind.FLAG,
        requires=("x",),
    ),
    base.ObservableSpec(
        "constraint_violation",
        "m",
        "max |z − λx²| of the engine's own joints",
        _constraint_violation,
        kind=base.Kind.DEVIATION,
        requires=("off_curve",),
    ),
    base.ObservableSpec(
        "jacobi_drift",
        "1",
        f"max |J(t) − J(0)| / (m g λ A²), J the energy in the rotating frame, while |x| "
        f"<= {STABLE_BOUND:g} |A| (beyond it a run-away bead's J grows as x², and MuJoCo's "
        "free rotor slows by m x² / I)",
        _jacobi_drift,
        kind=base.Kind.DEVIATION,
        requires=("x", "z", "x_dot", "z_dot"),
    ),
    base.ObservableSpec(
        "rate_variation",
        "1",
        "max |Ω(t)/ω − 1| of the rotor's rate (max |Ω| in rad/s where ω = 0)",
        _rate_variation,
        kind=base.Kind.DEVIATION,
        requires=("rate",),
    ),
)


# --- the report's plan -------------------------------------------------------------

PHYSICS = {"lam": 0.8, "mass": 1.0, "g": 9.81}
"""λ = 0.8 /m, m = 1 kg, g = 9.81 m/s²: ω_c = √(2λg) = 3.962 rad/s."""

CRITICAL = math.sqrt(2 * PHYSICS["lam"] * PHYSICS["g"])

CHECK = Case("ω = 2, A = 0.7 (T = 2.3210 s)", {**PHYSICS, "omega": 2.0, "amplitude": 0.7})
"""docs/physics.md's check point: T = 2.3210169179673 s."""
STILL = Case("ω = 0, A = 0.7", {**PHYSICS, "omega": 0.0, "amplitude": 0.7})
UNSTABLE = Case("ω = 5 > ω_c, A = 0.1", {**PHYSICS, "omega": 5.0, "amplitude": 0.1})

STIFF_EQUALITY = {"equality_solref_timeconst": 0.002, "equality_impedance": 0.9999}
"""MuJoCo's equality at τ = 2 ms (2 dt at the report's 1 ms steps; MuJoCo raises a shorter
τ to 2 dt) and an impedance of 0.9999: the sag falls with τ² (claim
sag-timeconst-squared), the period error mostly with the time constant (claims
period-timeconst, period-impedance)."""

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", STIFF_EQUALITY),
    ("mujoco", {"integrator": "implicitfast"}),
    ("mujoco", {"integrator": "RK4"}),
    ("bullet", {}),
    ("pymunk", {}),
    ("textbook", {}),
    *(("textbook", {"method": method}) for method in METHODS),
)
"""MuJoCo's default profile (its default soft equality), the stiff equality, and two other
integrators (the period error is the same for all: claim period-same-integrator; RK4
follows the soft law without Euler's lag: claims soft-law-rk4, soft-law-lag); Bullet and
pymunk, to show why they have no model; the textbook methods."""

SWEEP_OPTION_SETS = (("mujoco", {}), ("mujoco", STIFF_EQUALITY), ("textbook", {}))
"""The sweeps run MuJoCo's two equalities and the default textbook method, to keep the
report's time (RK4, at round-off in the tables, costs half the plan's time per run)."""

# The longest period in the plan, A = 0.9 at ω = 2, is 2.577 s: its second upward crossing
# of x = 0 comes at 7T/4 = 4.51 s (every model's period is within 1 % of it).
DURATION = 5.0

NOTES = (
    "MuJoCo: the rotor is a hinge about the vertical started at ω, with a moment of "
    "inertia rotor_inertia × m A² (the parameter, 1e6 by default: a modelling choice, "
    "declared a nuisance). It shares the bead's angular momentum, so its rate varies by at "
    "most 1 / rotor_inertia while |x| <= |A| (the rate_variation observable; claim "
    "rate-inverse-rotor), which shifts the period by 1 % of the smallest MuJoCo error here "
    "(claim rotor-shift-scales). It is no heavier than that because MuJoCo divides its "
    "solver's convergence test by stat.meaninertia: a rotor of 1e8 m A² starves Newton "
    "(claim rotor-starves-solver), while at the default tolerance 0 changes nothing (claim "
    "rotor-converges). The bead rides on two slide joints in the rotor's frame, held on "
    "z = λx² by a joint equality with polycoef, soft like every MuJoCo constraint (its "
    "default solref (0.02 s, 1) and solimp (0.9, 0.95, 0.001, 0.5, 2) written into the "
    "model). Its solver holds the curve's curvature term J̇q̇ = −2λẋ² only through the "
    "equality's spring k = 1/(d_width τ)² (and its regulariser, 2(1 − d)/d of the bead's "
    "inverse mass there), so the bead sags below the curve by 2λẋ²τ² (2 − d_width) where it "
    "crosses the vertex (claim sag-at-vertex): second order in "
    "the time constant (claim sag-timeconst-squared), barely changed by the impedance "
    "(claim sag-impedance).",
    "The sag changes the curve the bead runs on, and so its period: with the default "
    "equality the period error is the same for every integrator (claim "
    "period-same-integrator), is set by the time constant more than by the impedance "
    "(claims period-timeconst, period-impedance), and changes sign at large amplitude "
    "(claim period-sign). The bands predict MuJoCo's errors from its documented soft-"
    "constraint law solved exactly, which its RK4 follows (claim soft-law-rk4); its "
    "semi-implicit integrators (Euler, implicit, implicitfast) follow the law's symplectic-"
    "Euler modified equation, whose velocity lags by half a step and sags less by "
    "1 − h/(d_width τ) (claim soft-law-lag). The stiff option set (τ = 2 ms, impedance "
    "0.9999) is the adapter's equality_solref_timeconst and equality_impedance, applied to "
    "every equality; MuJoCo raises a time constant below 2 dt to 2 dt (at dt = 4 ms the "
    "stiff set's τ is 8 ms).",
    "The Jacobi integral J = ½ m (ẋ² + ż²) + m g z − ½ m ω² x² is the bead's energy in "
    "the rotating frame at the nominal ω; its drift is quoted in units of m g λ A² (the "
    "release height's potential energy), while |x| stays within "
    f"{STABLE_BOUND:g} |A|: beyond that a run-away bead's J grows as x² and MuJoCo's free "
    "rotor slows by m x² / I, so the drift would be the model's rather than the engine's. "
    f"A bead is judged stable if |x| stays within {STABLE_BOUND:g} |A| over the run; the "
    "exact answer is ω² <= 2λg (at equality every x is an equilibrium, so a bead released "
    "at rest stays put). The textbook methods' bands predict each error from the method's "
    "modified equation; their orders are claims.",
    "Bullet and pymunk have no model: pymunk is two-dimensional, with no rotating frame, "
    "and Bullet has neither a joint that follows a curve nor a nonlinear coupling of two "
    "joints (its gear constraint ties two joints' velocities by a constant ratio).",
)


# --- bands: each model's error, predicted (mechval.scenarios.bands) ----------------------

PERIOD_FLOOR = 1e-12
"""Relative: the period estimator's floor, the rounding of the crossing times it is read
from (half the observable's convergence floor)."""

BAND_DT_MAX = 5e-3
"""s: the modified equations and the lag are first terms in h; the report's steps reach
4 ms (Ω h <= 0.016, h / τ <= 0.2 at MuJoCo's default τ)."""


def _linear_rate(p: RotatingParabolaParams) -> float:
    """Ω = √(2λg − ω²), rad/s: the small oscillation's angular frequency (0 if unstable)."""
    return math.sqrt(max(2.0 * p.lam * p.g - p.omega**2, 0.0))


def _period_prediction(error: float | None) -> float:
    """|error| + the estimator's floor; 0 (must be exact, so a measured period fails)
    where the model has no period to predict."""
    return 0.0 if error is None else abs(error) + PERIOD_FLOOR


def _textbook_model(run: BandRun) -> TextbookModelRun:
    return textbook_model_run(run.p, run.options["method"], run.dt, run.duration)


SOFT_LAW = (
    "MuJoCo's soft-constraint law for the equality, solved by LSODA "
    "(soft_equality_run: its solref and solimp as built or overridden, τ raised to 2 dt by "
    "refsafe; for the semi-implicit integrators, as symplectic Euler's modified equation)"
)


def _soft_law_band(observable: str, what: str, predicted, model: str, safety: float) -> Band:
    return Band(
        "rotating_parabola",
        observable,
        "mujoco",
        reason=(
            f"MuJoCo's equality is soft: its solver holds the curve's curvature term J̇q̇ = "
            f"−2λẋ² only through the equality's spring, so the bead sags below the curve by "
            f"2λẋ²τ² (2 − d_width) where it crosses the vertex (claim sag-at-vertex); {what}"
        ),
        dt_max=BAND_DT_MAX,
        predicted=predicted,
        model=f"{model}, from {SOFT_LAW}",
        safety=safety,
        claim="soft-law-rk4",
    )


def _modified_band(observable: str, method: str, predicted, why: str, safety: float) -> Band:
    return Band(
        "rotating_parabola",
        observable,
        "textbook",
        reason=why,
        options={"method": method},
        dt_max=BAND_DT_MAX,
        predicted=predicted,
        model=(
            f"the {observable} of {method}'s modified equation at the run's h "
            "(modified_equation: its first terms in h, solved by DOP853 and read as a run)"
        ),
        safety=safety,
    )


STABLE_REASON = (
    "the vertex is stable iff ω² < 2 λ g; the report's cases are at ω = 0, 2 and 5 rad/s "
    "and its stability sweep at 3.5 and 4.5 rad/s against ω_c = 3.96 rad/s, where no model's "
    "error moves the threshold"
)

BANDS = (
    *(
        Band(
            "rotating_parabola",
            "stable",
            engine,
            reason=STABLE_REASON,
            predicted=lambda run: 0.0,
            model="0: the flag must match",
            safety=1.0,
        )
        for engine in ("mujoco", "textbook")
    ),
    _soft_law_band(
        "constraint_violation",
        "the band is that sag as the law predicts it",
        lambda run: mujoco_model_run(run).violation,
        "the largest |z − λx²|",
        1.5,
    ),
    _soft_law_band(
        "period",
        "the bead runs on the sagged curve, and its period error changes sign at large "
        "amplitude (claim period-sign)",
        lambda run: _period_prediction(mujoco_model_run(run).period_error),
        "|the period's relative error| + 1e-12 (the crossings' rounding)",
        3.0,
    ),
    _soft_law_band(
        "jacobi_drift",
        "the band is the law's energy drift",
        lambda run: mujoco_model_run(run).jacobi_drift,
        "the largest |J − J0| / (m g λ A²)",
        2.0,
    ),
    Band(
        "rotating_parabola",
        "rate_variation",
        "mujoco",
        reason=(
            "the rotor shares the bead's angular momentum: (I + m x²) Ω = (I + m A²) ω, so "
            "Ω/ω − 1 = m (A² − x²) / (I + m x²), at most 1 / rotor_inertia while |x| <= |A| "
            "and more where the bead runs away"
        ),
        params={"omega": (1e-12, math.inf)},  # at ω = 0 the rate is 0 exactly: no band
        predicted=lambda run: mujoco_model_run(run).rate_variation,
        model=("max |m (A² − x²) / (I + m x²)| along the soft law's motion (soft_equality_run)"),
        safety=1.5,
    ),
    *(
        _modified_band(
            "period",
            method,
            lambda run: _period_prediction(_textbook_model(run).period_error),
            f"{why}; the modified equation carries the error's dependence on the amplitude",
            safety,
        )
        for method, why, safety in (
            (
                "symplectic_euler",
                "the bead's ODE has a position-dependent mass m (1 + 4λ²x²) and so an "
                "acceleration that depends on ẋ: there symplectic Euler is not symplectic and "
                "its period error is first order, vanishing with the amplitude (claims "
                "symplectic-first-order, symplectic-amplitude)",
                1.5,
            ),
            (
                "explicit_euler",
                "explicit Euler's period error is first order (claim explicit-first-order)",
                1.5,
            ),
            (
                "velocity_verlet",
                "velocity Verlet's period error is second order (claim verlet-second-order)",
                3.0,
            ),
        )
    ),
    Band(
        "rotating_parabola",
        "period",
        "textbook",
        reason=(
            "RK4's period error is fourth order (claim rk4-fourth-order); at 1 ms it is at "
            "the crossings' rounding"
        ),
        options={"method": "rk4"},
        dt_max=BAND_DT_MAX,
        predicted=lambda run: (_linear_rate(run.p) * run.dt) ** 4 / 120 + PERIOD_FLOOR,
        model=(
            "(Ω h)⁴/120 + 1e-12, Ω = √(2λg − ω²): RK4 on the small oscillation lags its phase "
            "by (Ω h)⁵/120 a step (e^{iθ} less its θ⁵ term), plus the crossings' rounding"
        ),
        safety=3.0,
    ),
    *(
        _modified_band(
            "jacobi_drift",
            method,
            lambda run: _textbook_model(run).jacobi_drift,
            f"the Jacobi integral is conserved by the ODE; {why}",
            safety,
        )
        for method, why, safety in (
            (
                "symplectic_euler",
                "symplectic Euler's error in it is first order here (claim "
                "symplectic-jacobi-first-order)",
                1.5,
            ),
            (
                "explicit_euler",
                "explicit Euler's is first order (claim explicit-jacobi-first-order)",
                1.5,
            ),
            (
                "velocity_verlet",
                "velocity Verlet's is second order (claim verlet-jacobi-second-order)",
                2.0,
            ),
        )
    ),
)
"""RK4's Jacobi drift has no band: its error model would need RK4's fifth-order local
error (nine elementary differentials of the ODE); the runs show it is fourth order
(claim ``rk4-jacobi-fourth-order``)."""


# --- claims: every cause and scaling the page states, with its check ------------------

CHECK_PARAMS = {**PHYSICS, "omega": 2.0, "amplitude": 0.7}


def _signed_period(record) -> float:
    """The run's signed relative period error."""
    period = record.observables["period"]
    return (period.measured - period.reference) / period.reference


def _starved(records):
    """rotor_inertia 1e6, then 1e8: Newton's iterations a step, and the period errors."""
    light, heavy = records
    iterations = [r.diagnostics.get("solver_iterations_mean", math.nan) for r in records]
    errors = [abs(_signed_period(r)) for r in records]
    ratio = errors[1] / errors[0]
    holds = iterations[0] >= 1.0 and iterations[1] < 1.0 and 10.0 <= ratio <= 100.0
    return holds, (
        f"Newton iterations a step {iterations[0]:.3g} (1e6) and {iterations[1]:.3g} (1e8); "
        f"period errors {errors[0]:.3g} and {errors[1]:.3g}, ratio {ratio:.3g} (expected "
        "iterations >= 1 then < 1, ratio in [10, 100])"
    )


def _rotor_shift(records):
    """Stiff equality, rotor_inertia 1e4, 1e5, 1e6: the period's shift falls as 1/I."""
    errors = [_signed_period(r) for r in records]
    coarse, fine = errors[0] - errors[1], errors[1] - errors[2]
    # A shift c / rotor_inertia: c/1e4 − c/1e5 = 10 (c/1e5 − c/1e6), c/1e6 = fine / 9.
    at_default = fine / 9.0
    share = abs(at_default / errors[2])
    holds = 8.0 <= coarse / fine <= 12.0 and share <= 0.02
    return holds, (
        f"period errors {', '.join(f'{e:.5g}' for e in errors)} at 1e4, 1e5, 1e6; steps "
        f"{coarse:.3g}, {fine:.3g} (ratio {coarse / fine:.3g}, 10 for 1/I); the shift at 1e6 "
        f"{at_default:.3g}, {share:.2%} of its error (expected ratio in [8, 12], share <= 2 %)"
    )


def _period_signs(records):
    """Amplitudes 0.5, 0.7, 0.9: signed period errors +, +, −."""
    errors = [_signed_period(r) for r in records]
    holds = errors[0] > 0 and errors[1] > 0 and errors[2] < 0
    return holds, (
        "signed period errors "
        + ", ".join(f"{e:+.3g}" for e in errors)
        + " at A = 0.5, 0.7, 0.9 (expected +, +, −)"
    )


def _sag_at_vertex(records):
    """The sag where the bead crosses the vertex against 2λẋ²τ² (2 − d_width): there
    |r| > width, d = d_width, J M⁻¹ Jᵀ = 1/m and the regulariser R = (1 − d)/d · 2/m, so the
    spring k d r = 2λẋ² (1 + R m) holds r = 2λẋ² (d_width τ)² (2 − d)/d."""
    (record,) = records
    p = record.spec.params
    t = record.trajectory
    crossings = np.flatnonzero(np.sign(t["x"][1:]) != np.sign(t["x"][:-1]))
    timeconst, d_width = EQUALITY_SOLREF[0], EQUALITY_SOLIMP[1]
    expected = 2.0 * p["lam"] * t["x_dot"][crossings] ** 2 * timeconst**2 * (2.0 - d_width)
    ratios = -t["off_curve"][crossings] / expected
    holds = len(ratios) >= 2 and bool(np.all(np.abs(ratios - 1.0) <= 0.1))
    return holds, (
        f"at {len(ratios)} crossings of x = 0, −(z − λx²) / (2λẋ²τ² (2 − d_width)) = "
        + ", ".join(f"{r:.3g}" for r in ratios)
        + " (expected within 10 % of 1)"
    )


def _follows_soft_law(records):
    """MuJoCo's RK4 against :func:`soft_equality_run`: sag, Jacobi drift, period error."""

    (record,) = records
    model = mujoco_model_run(band_run(record))
    pairs = {
        "sag": (record.observables["constraint_violation"].measured, model.violation),
        "Jacobi drift": (record.observables["jacobi_drift"].measured, model.jacobi_drift),
        "period error": (_signed_period(record), model.period_error),
    }
    shares = {name: abs(run / law - 1.0) for name, (run, law) in pairs.items()}
    holds = all(share <= 0.01 for share in shares.values())
    return holds, "; ".join(
        f"{name} {run:.5g} against the law's {law:.5g} ({shares[name]:.2%})"
        for name, (run, law) in pairs.items()
    ) + " (expected within 1 %)"


def _lag_factor(records):
    """RK4, then Euler, at τ = 8 ms, impedance 0.9999, h = 2 ms: Euler's sag over RK4's
    against 1 − h/(d_width τ)."""
    rk4, euler = records
    ratio = (
        euler.observables["constraint_violation"].measured
        / rk4.observables["constraint_violation"].measured
    )
    expected = 1.0 - euler.spec.dt / (0.9999 * LAG_CHECK["equality_solref_timeconst"])
    holds = abs(ratio / expected - 1.0) <= 0.02
    return holds, (
        f"Euler's sag over RK4's {ratio:.4g}; 1 − h/(d_width τ) = {expected:.4g} (expected "
        "within 2 %)"
    )


LAG_CHECK = {"equality_solref_timeconst": 0.008, "equality_impedance": 0.9999}
"""τ = 8 ms = 4 h at h = 2 ms, impedance 0.9999 (no leak): where the lag is a quarter."""

CLAIM_DTS = (4e-3, 2e-3, 1e-3)
"""s: the convergence sweep's steps."""


def _at_check(engine: str, options=None, dt: float = 1e-3) -> Setup:
    """A claim's run at the check point (ω = 2, A = 0.7) over the plan's duration."""
    return Setup(engine, dt, DURATION, CHECK_PARAMS, dict(options or {}))


def _order_claim(name: str, text: str, method: str, observable: str, order: int, dts) -> Claim:
    """A textbook method's error in ``observable`` falls as dt^order over the steps ``dts``."""
    setup = _at_check("textbook", {"method": method}, dts[0])
    return Claim(name, text, setup, Vary("dt", dts), observable, Slope(order, 0.3))


ORDERS = (
    ("symplectic_euler", "symplectic", "symplectic Euler", 1, "first", CLAIM_DTS, CLAIM_DTS),
    ("explicit_euler", "explicit", "explicit Euler", 1, "first", CLAIM_DTS, CLAIM_DTS),
    ("velocity_verlet", "verlet", "velocity Verlet", 2, "second", (2e-3, 1e-3, 5e-4), CLAIM_DTS),
    ("rk4", "rk4", "RK4", 4, "fourth", (8e-3, 4e-3, 2e-3), (8e-3, 4e-3, 2e-3)),
)
"""Each textbook method's order claims: (method, the claims' prefix, its name, its order in
figures and in words, the steps of its period claim, of its Jacobi claim)."""

MUJOCO_CLAIMS = (
    Claim(
        "rotor-converges",
        "with the rotor at its default inertia (1e6 m A²) MuJoCo's solver converges at its "
        "default tolerance: tolerance 0 moves the default profile's period error by under 1 %",
        _at_check("mujoco"),
        Vary("option:tolerance", (1e-8, 0.0)),
        "period",
        Unchanged(0.01),
        quantity="signed",
    ),
    Claim(
        "rotor-starves-solver",
        "a rotor 100 times heavier (1e8 m A²) starves MuJoCo's solver: its convergence test "
        "is divided by stat.meaninertia, Newton stops after under one iteration a step, and "
        "the period error grows more than ten-fold",
        _at_check("mujoco"),
        Vary("param:rotor_inertia", (ROTOR_INERTIA, 1e8)),
        judge=_starved,
    ),
    Claim(
        "rotor-shift-scales",
        "the rotor's rate variation shifts the period in proportion to 1 / rotor_inertia: "
        "at the default by under 2 % of the smallest MuJoCo period error (the stiff "
        "equality's)",
        _at_check("mujoco", STIFF_EQUALITY),
        Vary("param:rotor_inertia", (1e4, 1e5, ROTOR_INERTIA)),
        judge=_rotor_shift,
    ),
    Claim(
        "rate-inverse-rotor",
        "the rotor's rate varies by 1 / rotor_inertia: ten times lighter, ten times more",
        _at_check("mujoco"),
        Vary("param:rotor_inertia", (ROTOR_INERTIA, ROTOR_INERTIA / 10)),
        "rate_variation",
        Ratio(9.5, 10.5),
    ),
    Claim(
        "period-same-integrator",
        "MuJoCo's period error with its default equality is the same for every integrator "
        "(Euler, implicit, implicitfast, RK4) to 1 % at 1 ms",
        _at_check("mujoco"),
        Vary("option:integrator", ("Euler", "implicit", "implicitfast", "RK4")),
        "period",
        Unchanged(0.01),
        quantity="signed",
    ),
    Claim(
        "period-timeconst",
        "the stiff option set's time constant alone (2 ms) divides the default profile's "
        "period error by more than 5",
        _at_check("mujoco"),
        Vary(
            "option:equality_solref_timeconst", (None, STIFF_EQUALITY["equality_solref_timeconst"])
        ),
        "period",
        Ratio(0.0, 0.2),
    ),
    Claim(
        "period-impedance",
        "its impedance alone (0.9999) divides it by less than 2.5: the time constant, more "
        "than the impedance, sets the period error",
        _at_check("mujoco"),
        Vary("option:equality_impedance", (None, STIFF_EQUALITY["equality_impedance"])),
        "period",
        Ratio(0.4, 1.0),
    ),
    Claim(
        "period-sign",
        "MuJoCo's period error with its default equality changes sign at large amplitude: "
        "slow at A = 0.5 and 0.7, fast at A = 0.9",
        _at_check("mujoco"),
        Vary("param:amplitude", (0.5, 0.7, 0.9)),
        judge=_period_signs,
    ),
    Claim(
        "sag-timeconst-squared",
        "the bead's sag off the curve is second order in the equality's time constant",
        _at_check("mujoco", {"integrator": "RK4"}),
        Vary("option:equality_solref_timeconst", (0.02, 0.01, 0.005)),
        "constraint_violation",
        Slope(2, 0.3),
        quantity="measured",
    ),
    Claim(
        "sag-at-vertex",
        "MuJoCo's solver holds the curve's curvature term J̇q̇ = −2λẋ² only through the "
        "equality's spring k = 1/(d_width τ)² and its regulariser: where the bead crosses the "
        "vertex it sags by 2λẋ²τ² (2 − d_width)",
        _at_check("mujoco", {"integrator": "RK4"}),
        judge=_sag_at_vertex,
        keep_trajectory=True,
    ),
    Claim(
        "sag-impedance",
        "the impedance barely changes the sag: 0.9999 instead of MuJoCo's default (0.9, 0.95) "
        "changes it by under 20 %",
        _at_check("mujoco"),
        Vary("option:equality_impedance", (None, STIFF_EQUALITY["equality_impedance"])),
        "constraint_violation",
        Unchanged(0.2),
        quantity="measured",
    ),
    Claim(
        "soft-law-rk4",
        "MuJoCo's RK4 follows the soft-constraint law the bands solve (soft_equality_run) "
        "to 1 %: the sag, the Jacobi drift and the period error",
        _at_check("mujoco", {"integrator": "RK4"}),
        judge=_follows_soft_law,
    ),
    Claim(
        "soft-law-lag",
        "MuJoCo's Euler sags less than the law by the factor 1 − h/(d_width τ): its "
        "velocity lags the position's rate by half a step",
        _at_check("mujoco", {**LAG_CHECK, "integrator": "RK4"}, dt=2e-3),
        Vary("option:integrator", ("RK4", "Euler")),
        judge=_lag_factor,
    ),
)
"""The rotor's, the soft equality's and its law's claims, at the check point in MuJoCo."""

CLAIMS = (
    *MUJOCO_CLAIMS,
    _order_claim(
        "symplectic-first-order",
        "symplectic Euler's period error is first order in dt here (the acceleration depends on ẋ)",
        "symplectic_euler",
        "period",
        1,
        CLAIM_DTS,
    ),
    Claim(
        "symplectic-amplitude",
        "symplectic Euler's first-order period error vanishes with the amplitude: at "
        "A = 0.1 it is over 100 times below A = 0.7's",
        _at_check("textbook", {"method": "symplectic_euler"}),
        Vary("param:amplitude", (0.7, 0.1)),
        "period",
        Ratio(0.0, 0.01),
    ),
    *(
        _order_claim(
            f"{prefix}-{word}-order",
            f"{label}'s period error is {word} order in dt",
            method,
            "period",
            order,
            dts,
        )
        for method, prefix, label, order, word, dts, _ in ORDERS[1:]
    ),
    *(
        _order_claim(
            f"{prefix}-jacobi-{word}-order",
            f"{label}'s error in the Jacobi integral is {word} order in dt",
            method,
            "jacobi_drift",
            order,
            dts,
        )
        for method, prefix, label, order, word, _, dts in ORDERS
    ),
)


NUISANCES = (
    Nuisance(
        "rotor_inertia",
        "the rotor that holds ω in MuJoCo is a modelling choice: the reference turns at ω "
        "exactly, which a rotor of any inertia large against m A² approximates; from 1e4 "
        "(ω varies by 1e-4) to 1e7 (heavier starves the solver: claim rotor-starves-solver)",
        engines=("mujoco",),
        observables=("period", "constraint_violation", "jacobi_drift"),
        low=1e4,
        high=1e7,
        dt=1e-3,
        duration=DURATION,
        case=CHECK_PARAMS,
    ),
)


class RotatingParabola(base.Scenario):
    """A bead on a parabola in a plane turning about the vertical: stability and period."""

    name = "rotating_parabola"
    bands = BANDS
    claims = CLAIMS
    nuisances = NUISANCES
    version = "2"
    summary = "bead on z = λx² turning at ω about the vertical; stable iff ω² < 2λg, T from E (§9)"
    params_type = RotatingParabolaParams
    default_duration = DURATION
    channels = CHANNELS
    observables = OBSERVABLES
    builders = base.Builders(mujoco=build_mujoco, textbook=build_textbook)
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

    def energy(self, params: RotatingParabolaParams, trajectory: base.Trajectory) -> np.ndarray:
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
                        "The period grows with amplitude as 4 E(−4λ²A²)/√(2λg − ω²). "
                        "MuJoCo's soft equality lets the bead sag off the curve: with its "
                        "default the period is slow up to A = 0.7 and fast at 0.9 (claim "
                        "period-sign); the error panel shows by how much."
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
                        "the curve by 2λẋ²τ² (2 − d_width) where it crosses the vertex (claim "
                        "sag-at-vertex); the stiff option set's 10 times shorter time "
                        "constant holds it over 100 times closer (claim "
                        "sag-timeconst-squared)."
                    ),
                    exact=lambda params, times: np.zeros_like(times),
                ),
            ),
            dts=() if quick else (0.004, 0.002, 0.001),
            convergence_cases=() if quick else (CHECK,),
            notes=NOTES,
        )
