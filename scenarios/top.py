"""The torque-free asymmetric rigid body and its flip (docs/physics.md §12).

A rigid body with principal moments I1, I2, I3, no gravity and no contact, starts turning
at the body rates ω0. Euler's equations conserve the energy and the angular momentum in
space; the body rates are Jacobi elliptic functions of period T = 4 K(k²)/λ
(:func:`mechval.analytic.top.free_top`). Started near the intermediate axis, the body
flips over every half period (the Dzhanibekov effect).

Models: MuJoCo, a geom-less body on a free joint with the diagonal inertia, gravity off
(its free joint's angular velocity is in the body frame, its quaternion body to world);
Bullet, a free body (:func:`~mechval.engines.bullet_engine.free_body`) with that inertia,
its world-frame angular velocity turned into the body's by the base's orientation;
textbook, the orientation quaternion as generalised coordinates with q̈ from Euler's
equations (:func:`build_textbook`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..analytic import top as exact
from ..engines import ENGINES
from ..engines.base import stacked
from ..engines.bullet_engine import BulletModel, free_body
from ..engines.mujoco_engine import INTEGRATORS, MujocoModel, NamedRollout
from ..engines.textbook import SecondOrderODE
from . import base, measure
from .bands import Band
from .claims import Claim, Setup, Slope, Unchanged, Vary
from .plan import Case, ReportPlan, TimeSeries

CHANNELS = (
    *(
        base.ChannelSpec(f"omega{i}", "rad/s", f"body rate about principal axis {i}")
        for i in (1, 2, 3)
    ),
    *(
        base.ChannelSpec(f"L{axis}", "kg m²/s", f"angular momentum along world {axis}")
        for axis in "xyz"
    ),
)
W1, W2, W3, LX, LY, LZ = base.column_indices(
    CHANNELS, "omega1", "omega2", "omega3", "Lx", "Ly", "Lz"
)
RATES, MOMENTUM = [W1, W2, W3], [LX, LY, LZ]


@dataclass(frozen=True)
class TopParams(base.ScenarioParams):
    """Parameters of the free body."""

    I1: float = base.param(1.0, "kg m²", "principal moment I1 (> 0)", positive=True)
    I2: float = base.param(2.0, "kg m²", "principal moment I2 (> 0)", positive=True)
    I3: float = base.param(3.0, "kg m²", "principal moment I3 (> 0)", positive=True)
    omega1: float = base.param(0.1, "rad/s", "initial body rate about axis 1")
    omega2: float = base.param(1.0, "rad/s", "initial body rate about axis 2")
    omega3: float = base.param(0.1, "rad/s", "initial body rate about axis 3")

    def validate(self) -> None:
        moments = (self.I1, self.I2, self.I3)
        for name, value in zip(("I1", "I2", "I3"), moments, strict=True):
            if value > sum(moments) - value:
                raise ValueError(
                    f"parameter {name} must be at most the sum of the other two moments, "
                    f"got {value!r}"
                )
        if len(set(moments)) == 1:
            raise ValueError("parameters I1, I2, I3 must not all be equal (a spherical body)")
        exact.free_top(moments, self.rates)  # raises on the separatrix and at rest

    @property
    def moments(self) -> np.ndarray:
        return np.array([self.I1, self.I2, self.I3])

    @property
    def rates(self) -> np.ndarray:
        return np.array([self.omega1, self.omega2, self.omega3])


def _rotate(quaternions, vectors) -> np.ndarray:
    """Each row of ``vectors`` turned by its (w, x, y, z) unit quaternion."""
    w, x, y, z = (np.asarray(quaternions)[:, i] for i in range(4))
    rotation = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    return np.einsum("ijn,nj->ni", rotation, vectors)


def _momentum(p: TopParams, quaternions, rates) -> np.ndarray:
    """L in the world frame from (w, x, y, z) quaternions (body to world) and body rates."""
    return _rotate(quaternions, rates * p.moments)


def build_mujoco(params: TopParams, options) -> MujocoModel:
    """A geom-less body of mass 1 on a free joint with the principal moments as its
    diagonal inertia; gravity off."""
    diagonal = " ".join(repr(float(i)) for i in params.moments)
    xml = f"""
<mujoco model="top">
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="top">
      <freejoint name="free"/>
      <inertial pos="0 0 0" mass="1" diaginertia="{diagonal}"/>
    </body>
  </worldbody>
</mujoco>"""

    def initialise(model, data):
        data.qvel[3:6] = params.rates  # the free joint's angular velocity is the body's

    def read_rollout(model, states, sensordata, values):
        view = NamedRollout(model, states, sensordata)
        rates = view.qvel["free"][:, 3:6]
        values[:, RATES] = rates
        values[:, MOMENTUM] = _momentum(params, view.qpos["free"][:, 3:7], rates)

    return MujocoModel(xml=xml, initialise=initialise, read_rollout=read_rollout)


def build_bullet(p, client, params: TopParams, options) -> BulletModel:
    """A free body of mass 1 with the principal moments (floating-base multibody, or
    maximal coordinates); gravity off."""
    p.setGravity(0.0, 0.0, 0.0, physicsClientId=client)
    body = free_body(
        p,
        client,
        mass=1.0,
        position=(0.0, 0.0, 0.0),
        maximal=options["coordinates"] == "maximal",
        inertia=tuple(float(i) for i in params.moments),
    )
    p.resetBaseVelocity(body, [0.0] * 3, list(params.rates), physicsClientId=client)

    def sample():
        orientation = p.getBasePositionAndOrientation(body, physicsClientId=client)[1]
        return orientation, p.getBaseVelocity(body, physicsClientId=client)[1]

    def derive(samples, force_samples, dt, values):
        xyzw = stacked([where for where, _ in samples], 4)
        world = stacked([rate for _, rate in samples], 3)
        wxyz = xyzw[:, [3, 0, 1, 2]]
        # world = R body, so body = Rᵀ world: read R from the conjugate quaternion.
        conjugate = wxyz * np.array([1.0, -1.0, -1.0, -1.0])
        rates = _rotate(conjugate, world)
        values[:, RATES] = rates
        values[:, MOMENTUM] = _momentum(params, wxyz, rates)

    return BulletModel(sample, lambda: None, derive)


def _product(p, q) -> np.ndarray:
    """Quaternion products p ⊗ q of (w, x, y, z) rows (or single quaternions)."""
    pw, pv, qw, qv = p[..., :1], p[..., 1:], q[..., :1], q[..., 1:]
    vector = pw * qv + qw * pv + np.cross(pv, qv)
    return np.concatenate([pw * qw - np.sum(pv * qv, axis=-1, keepdims=True), vector], axis=-1)


def _conjugate(q) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def _quaternion_rates(q, q_dot) -> np.ndarray:
    """The body rates of q̇ = ½ q ⊗ (0, ω): ω = 2 q* ⊗ q̇ / |q|² (its vector part)."""
    norm2 = np.sum(q * q, axis=-1, keepdims=True)
    return (2.0 * _product(_conjugate(q), q_dot) / norm2)[..., 1:]


def build_textbook(params: TopParams, options) -> SecondOrderODE:
    """The orientation quaternion q as the generalised coordinates: q̇ = ½ q ⊗ (0, ω), so
    q̈ = ½ q̇ ⊗ (0, ω) + ½ q ⊗ (0, ω̇) with ω from (q, q̇) and ω̇ from Euler's equations.
    The exact flow keeps |q| = 1; a method's drift off it is read as ω from q̇/|q|²."""

    i1, i2, i3 = (float(i) for i in params.moments)

    def acceleration(q, v):
        # Plain floats: numpy's small-array calls would cost ten times the arithmetic.
        qw, qx, qy, qz = q.tolist()
        vw, vx, vy, vz = v.tolist()
        scale = 2.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
        # ω = 2 q* ⊗ q̇ / |q|², its vector part.
        w1 = scale * (qw * vx - qx * vw - qy * vz + qz * vy)
        w2 = scale * (qw * vy - qy * vw - qz * vx + qx * vz)
        w3 = scale * (qw * vz - qz * vw - qx * vy + qy * vx)
        a1, a2, a3 = (i2 - i3) * w2 * w3 / i1, (i3 - i1) * w3 * w1 / i2, (i1 - i2) * w1 * w2 / i3
        # ½ q̇ ⊗ (0, ω) + ½ q ⊗ (0, ω̇)
        return 0.5 * np.array(
            [
                -(vx * w1 + vy * w2 + vz * w3) - (qx * a1 + qy * a2 + qz * a3),
                vw * w1 + vy * w3 - vz * w2 + qw * a1 + qy * a3 - qz * a2,
                vw * w2 + vz * w1 - vx * w3 + qw * a2 + qz * a1 - qx * a3,
                vw * w3 + vx * w2 - vy * w1 + qw * a3 + qx * a2 - qy * a1,
            ]
        )

    def channels(q, v, values):
        rates = _quaternion_rates(q, v)
        unit = q / np.linalg.norm(q, axis=1, keepdims=True)
        values[:, RATES] = rates
        values[:, MOMENTUM] = _momentum(params, unit, rates)

    return SecondOrderODE(
        q0=np.array([1.0, 0.0, 0.0, 0.0]),
        v0=np.r_[0.0, 0.5 * params.rates],
        acceleration=acceleration,
        channels=channels,
    )


# --- observables ------------------------------------------------------------------------


def _rates(trajectory: base.Trajectory) -> np.ndarray:
    return np.column_stack([trajectory[f"omega{i}"] for i in (1, 2, 3)])


def _world_momentum(trajectory: base.Trajectory) -> np.ndarray:
    return np.column_stack([trajectory[f"L{axis}"] for axis in "xyz"])


def _energy(p: TopParams, rates) -> np.ndarray:
    return 0.5 * np.sum(p.moments * rates**2, axis=1)


def _period(run: base.Measurement) -> base.Comparison:
    top, times = run.reference, run.trajectory.times
    rates = _rates(run.trajectory)
    slopes = exact.euler_rhs(run.params.moments, rates.T).T
    measured = measure.oscillation_period(times, rates[:, top.b], slopes[:, top.b])
    if measured is None:
        return base.Comparison.unavailable(
            f"fewer than two upward zero crossings of omega{top.b + 1} in the run"
        )
    return measure.relative(
        measured,
        top.period,
        note=f"mean spacing of omega{top.b + 1}'s upward zero crossings (the intermediate "
        "axis's rate, the sn component), Hermite-interpolated with Euler's ω̇",
    )


def _energy_drift(run: base.Measurement) -> base.Comparison:
    energy = _energy(run.params, _rates(run.trajectory))
    drift = np.abs(energy - run.reference.energy) / run.reference.energy
    return measure.deviation(run.trajectory.times, drift, note="|E(t) − E0| / E0")


def _momentum_drift(run: base.Measurement) -> base.Comparison:
    start = run.params.moments * run.params.rates  # the body starts with its axes on the world's
    change = np.linalg.norm(_world_momentum(run.trajectory) - start, axis=1)
    return measure.deviation(
        run.trajectory.times, change / run.reference.momentum, note="|L(t) − L0| / |L0|"
    )


def _momentum_direction(run: base.Measurement) -> base.Comparison:
    momentum = _world_momentum(run.trajectory)
    start = run.params.moments * run.params.rates
    cross = np.linalg.norm(np.cross(momentum, start), axis=1)
    angle = np.arctan2(cross, momentum @ start)
    return measure.deviation(run.trajectory.times, angle, note="angle between L(t) and L0")


OBSERVABLES = (
    base.ObservableSpec(
        "period",
        "s",
        "mean spacing of the intermediate axis's body rate's upward zero crossings, against "
        "T = 4 K(k²)/λ",
        _period,
        requires=("omega1", "omega2", "omega3"),
        convergence_floor=1e-10,
    ),
    *(
        base.ObservableSpec(
            name, unit, doc, measure_fn, kind=base.Kind.DEVIATION, requires=requires
        )
        for name, unit, doc, measure_fn, requires in (
            (
                "energy_drift",
                "1",
                "largest |E(t) − E0| / E0 over the run, E = ½ Σ I_i ω_i² from the body "
                "rates; exact 0",
                _energy_drift,
                ("omega1", "omega2", "omega3"),
            ),
            (
                "momentum_drift",
                "1",
                "largest |L(t) − L0| / |L0| of the angular momentum in the world frame; exact 0",
                _momentum_drift,
                ("Lx", "Ly", "Lz"),
            ),
            (
                "momentum_direction",
                "rad",
                "largest angle between L(t) and L0 in the world frame; exact 0",
                _momentum_direction,
                ("Lx", "Ly", "Lz"),
            ),
        )
    ),
)


# --- the report's plan --------------------------------------------------------------------


NEAR_INTERMEDIATE = Case("near the intermediate axis: ω0 = (0.1, 1, 0.1) rad/s", {})
"""The Dzhanibekov flip: k² = 0.9806, T = 22.996 s (I = 1, 2, 3 kg m²)."""
NEAR_LARGEST = Case(
    "near the largest axis: ω0 = (0.3, 0.3, 1) rad/s",
    {"omega1": 0.3, "omega2": 0.3, "omega3": 1.0},
)
"""L² > 2E I2: ω3 keeps its sign (dn); k² = 6/103, T = 6.284 s."""
NEAR_SMALLEST = Case(
    "near the smallest axis: ω0 = (1, 0.3, 0.2) rad/s",
    {"omega1": 1.0, "omega2": 0.3, "omega3": 0.2},
)
"""L² < 2E I2: ω1 keeps its sign; k² = 0.1927, T = 10.989 s."""

OPTION_SETS = (
    ("mujoco", {}),
    *(("mujoco", {"integrator": name}) for name in INTEGRATORS if name != "Euler"),
    ("bullet", {}),
    ("bullet", {"coordinates": "maximal"}),
    ("textbook", {}),
)
"""Default profiles first; MuJoCo's other integrators; Bullet's maximal-coordinate body.
The textbook's other methods are left out for the report's 30 s budget (its Python steps
cost 10 to 40 times MuJoCo's); claims textbook-verlet-second-order and
textbook-rk4-fourth-order run Verlet and RK4."""
QUICK_OPTION_SETS = (("mujoco", {}), ("bullet", {}), ("textbook", {}))

DURATION = 60.0
"""s: the flip's case, T = 23 s, crosses zero upwards two or three times."""

TIME_SERIES = (
    TimeSeries(
        "omega2",
        "Body rate about the intermediate axis: the flip",
        (
            "Started near the intermediate axis (ω0 = (0.1, 1, 0.1) rad/s, I = 1, 2, 3 kg m²), "
            "the body turns over every half period T/2 = 11.5 s: ω2 = B sn(λ (t − t0), k²) "
            "swings between ±B."
        ),
        exact=lambda params, times: exact.body_rates(
            exact.free_top(params.moments, params.rates), times
        )[:, 1],
    ),
)

NOTES = (
    "The body starts with its principal axes on the world's axes, so L0 = (I1 ω1, I2 ω2, "
    "I3 ω3); the world-frame L is the body's I ω turned by the orientation.",
    "MuJoCo's body is geom-less on a free joint, its inertia diagonal; the free joint's "
    "angular velocity is in the body frame. Bullet's is a free body "
    "(engines/bullet_engine.free_body: the floating-base multibody, or the maximal-"
    "coordinate body) with that inertia; the multibody's velocity cap is raised, and the "
    "rates here (1 rad/s) are far below the 100 rad/s default cap anyway. The multibody "
    "steps the free body exactly as MuJoCo's Euler does, the maximal-coordinate body as "
    "MuJoCo's implicit integrator (claims bullet-reduced-is-mujoco-euler, "
    "bullet-maximal-is-mujoco-implicit); pybullet's API has no setting that changes it.",
    "The textbook model's generalised coordinates are the orientation quaternion q, "
    "q̇ = ½ q ⊗ (0, ω), q̈ from Euler's equations; the methods step (q, q̇) as any "
    "second-order ODE, so symplectic Euler and Verlet are not symplectic here (the "
    "acceleration depends on q̇), and |q| drifts off 1 (ω is read as 2 q* ⊗ q̇/|q|²). "
    "Velocity Verlet is second order, RK4 fourth (claims textbook-verlet-second-order, "
    "textbook-rk4-fourth-order); no band.",
)


def _plan(quick: bool) -> ReportPlan:
    return ReportPlan(
        option_sets=QUICK_OPTION_SETS if quick else OPTION_SETS,
        dt=1e-3,
        duration=30.0 if quick else DURATION,
        cases=(NEAR_INTERMEDIATE,) if quick else (NEAR_INTERMEDIATE, NEAR_LARGEST, NEAR_SMALLEST),
        figure_case=NEAR_INTERMEDIATE,
        time_series=TIME_SERIES,
        dts=(8e-3, 4e-3) if quick else (8e-3, 4e-3, 2e-3),
        convergence_cases=(NEAR_SMALLEST,),
        notes=NOTES,
    )


# --- bands: predictions of each engine's error (mechval.scenarios.bands) -----------------


def step_energy(r) -> float:
    """The energy drift of one explicit (or one linearised implicit) gyroscopic step per
    sample, over E0: Σ ½ h² ω̇ᵀ I ω̇ along the exact motion. An explicit step
    ω' = ω + h ω̇ gains exactly ½ h² ω̇ᵀ I ω̇ (ω · I ω̇ = 0 torque-free), every step, so
    the drift is monotone and largest at the end; a backward step loses as much to first
    order."""
    p, top = r.p, exact.free_top(r.p.moments, r.p.rates)
    times = r.dt * np.arange(round(r.duration / r.dt))
    slopes = exact.euler_rhs(p.moments, exact.body_rates(top, times).T)
    return 0.5 * r.dt**2 * float(np.sum(p.moments[:, None] * slopes**2)) / top.energy


FIRST_ORDER = (
    ("mujoco", {"integrator": "Euler"}, "gains", "mujoco-euler-is-explicit"),
    ("mujoco", {"integrator": "implicit"}, "loses", "mujoco-implicit-loses"),
    ("mujoco", {"integrator": "implicitfast"}, "loses", "mujoco-implicitfast-loses"),
    ("bullet", {"coordinates": "reduced"}, "gains", "bullet-reduced-is-mujoco-euler"),
    ("bullet", {"coordinates": "maximal"}, "loses", "bullet-maximal-loses"),
)
"""The first-order option sets: how each treats the gyroscopic term ω × I ω, and the claim
that checks it."""

_REASONS = {
    "gains": "the gyroscopic term is stepped explicitly, ω' = ω + h ω̇: the energy gains "
    "½ h² ω̇ᵀ I ω̇ every step (ω · I ω̇ = 0), first order in dt over a fixed time",
    "loses": "the energy falls in every step (the claim) by about ½ h² ω̇ᵀ I ω̇, as a "
    "backward step's would: first order in dt over a fixed time",
}

BANDS = tuple(
    Band(
        "top",
        "energy_drift",
        engine,
        reason=_REASONS[how],
        options=options,
        predicted=step_energy,
        model="Σ ½ h² ω̇ᵀ I ω̇ / E0 along the exact motion (≈ (h/2E0) ∫ ω̇ᵀ I ω̇ dt)",
        safety=2.0,
        claim=claim,
    )
    for engine, options, how, claim in FIRST_ORDER
)
"""MuJoCo's RK4 is at its rounding at dt 1 ms (claim mujoco-rk4-fourth-order): no band. The
period and the world-frame momentum carry the orientation's integration too: no band."""


# --- claims: each explanation of the page, with the runs that check it -----------------

CLAIM_DURATION = 20.0
"""s: the claims' runs, a third of the report's (their budget)."""


def _setup(engine: str, dt: float = 1e-3, **options) -> Setup:
    """A claim's run near the smallest axis (T = 11 s), 20 s."""
    return Setup(
        engine, dt, duration=CLAIM_DURATION, params=dict(NEAR_SMALLEST.params), options=options
    )


def _energy_sign(sign: float):
    def judge(records) -> tuple[bool, str]:
        (record,) = records
        p = record.spec.validated_params()
        energy = _energy(p, _rates(record.trajectory))
        change = np.diff(energy)
        holds = bool(np.all(np.sign(change) == sign))
        return holds, (
            f"E(end) − E0 = {energy[-1] - energy[0]:.4g} J; steps with the other sign: "
            f"{int(np.sum(np.sign(change) != sign))} of {len(change)}"
        )

    return judge


def _mujoco_twin(params: TopParams, dt: float, n_steps: int, options) -> base.Trajectory:
    """The body in MuJoCo under ``options`` (the rest of its default profile), every row."""
    engine = ENGINES["mujoco"]
    scenario = Top()
    values = np.full((n_steps + 1, len(scenario.channels)), np.nan)
    with scenario.open(engine, params, dt, engine.check_options(options)) as simulation:
        simulation.advance_block(values)
    return base.Trajectory(dt * np.arange(n_steps + 1), values, scenario.channel_names)


def _same_as_mujoco(options: Mapping[str, str]):
    """The run's body rates against MuJoCo's under ``options``, sample by sample."""

    def judge(records) -> tuple[bool, str]:
        # The claim's second run, MuJoCo at the same setup, stepped here through the engine
        # layer (a claim varies no engine; the harness above is not imported from here).
        (record,) = records
        spec = record.spec
        twin = _mujoco_twin(spec.validated_params(), spec.dt, spec.n_steps, options)
        gap = float(np.max(np.abs(_rates(record.trajectory) - _rates(twin))))
        return gap < 1e-9, f"largest |ω − ω_MuJoCo| over {spec.duration:g} s: {gap:.3g} rad/s"

    return judge


_CHANGE = {"gains": "rises", "loses": "falls"}


def _step_claims() -> tuple[Claim, ...]:
    """Each first-order option set: the sign of its energy change, every step."""
    return tuple(
        Claim(
            claim,
            f"{engine} under {options}: the free body's energy {_CHANGE[how]} in every step",
            _setup(engine, **options),
            judge=_energy_sign(1.0 if how == "gains" else -1.0),
            keep_trajectory=True,
        )
        for engine, options, how, claim in FIRST_ORDER
        if claim != "bullet-reduced-is-mujoco-euler"
    )


CLAIMS = (
    *_step_claims(),
    *(
        Claim(
            f"energy-first-order-{engine}-{next(iter(options.values()))}",
            f"{engine}'s energy drift under {options} is first order in dt",
            _setup(engine, **options),
            Vary("dt", (4e-3, 2e-3, 1e-3)),
            "energy_drift",
            Slope(1.0, 0.1),
        )
        for engine, options, _, _ in FIRST_ORDER
    ),
    Claim(
        "bullet-reduced-is-mujoco-euler",
        "Bullet's floating-base multibody steps the free body as MuJoCo's Euler does: the "
        "same body rates to 1e-9",
        _setup("bullet", coordinates="reduced"),
        judge=_same_as_mujoco({"integrator": "Euler"}),
        keep_trajectory=True,
    ),
    Claim(
        "bullet-maximal-is-mujoco-implicit",
        "Bullet's maximal-coordinate body steps the free body as MuJoCo's implicit "
        "integrator does: the same body rates to 1e-9",
        _setup("bullet", coordinates="maximal"),
        judge=_same_as_mujoco({"integrator": "implicit"}),
        keep_trajectory=True,
    ),
    *(
        Claim(
            f"textbook-{name}-{order}-order",
            f"the textbook's {method.replace('_', ' ')} keeps the world-frame angular momentum "
            f"to {order} order in dt",
            _setup("textbook", 8e-3, method=method),
            Vary("dt", (8e-3, 4e-3, 2e-3)),
            "momentum_drift",
            Slope(slope, within),
        )
        for name, method, order, slope, within in (
            ("verlet", "velocity_verlet", "second", 2.0, 0.1),
            ("rk4", "rk4", "fourth", 4.0, 0.3),
        )
    ),
    Claim(
        "mujoco-rk4-fourth-order",
        "MuJoCo's RK4 keeps the world-frame angular momentum to fourth order in dt",
        _setup("mujoco", 0.1, integrator="RK4"),
        Vary("dt", (0.1, 0.05, 0.025)),
        "momentum_drift",
        Slope(4.0, 0.2),
    ),
    Claim(
        "mujoco-implicitfast-is-implicit",
        "MuJoCo's implicit and implicitfast integrators step this free body alike: the same "
        "energy drift to 1e-9",
        _setup("mujoco", integrator="implicit"),
        Vary("option:integrator", ("implicit", "implicitfast")),
        "energy_drift",
        Unchanged(1e-9),
    ),
)


class Top(base.Scenario):
    """A torque-free asymmetric rigid body: elliptic body rates, the intermediate-axis flip."""

    name = "top"
    bands = BANDS
    claims = CLAIMS
    version = "1"
    summary = (
        "torque-free asymmetric rigid body: body rates Jacobi elliptic of period 4K(k²)/λ, "
        "the flip near the intermediate axis (§12)"
    )
    params_type = TopParams
    default_duration = DURATION
    channels = CHANNELS
    observables = OBSERVABLES
    builders = base.Builders(mujoco=build_mujoco, bullet=build_bullet, textbook=build_textbook)
    # Every channel its own initial value (I1 = 1 would make Lx = ω1).
    conformance_params = {"I1": 1.2, "omega1": 0.7, "omega2": 1.1, "omega3": 0.3}
    unsupported = {
        "pymunk": "pymunk is 2-D: a planar body turns about one axis, with no Euler coupling",
    }

    def reference(self, params: TopParams, model_info: Mapping[str, float]) -> exact.FreeTop:
        """The elliptic solution through the initial body rates."""
        return exact.free_top(params.moments, params.rates)

    def initial_channels(self, params: TopParams) -> Mapping[str, float]:
        momentum = params.moments * params.rates
        rates = {f"omega{i + 1}": float(params.rates[i]) for i in range(3)}
        return {**rates, **{f"L{a}": float(momentum[i]) for i, a in enumerate("xyz")}}

    def energy(self, params: TopParams, trajectory: base.Trajectory) -> np.ndarray:
        """½ Σ I_i ω_i² from the body rates, J."""
        return _energy(params, _rates(trajectory))

    def energy_scale(self, params: TopParams) -> float:
        return float(0.5 * np.sum(params.moments * params.rates**2))

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: three cases (near each axis), 60 s at dt 1 ms, the smallest-axis case in dt
        from 8 to 2 ms, six option sets. Quick: the flip for 30 s, the default profiles."""
        return _plan(quick)
