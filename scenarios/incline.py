"""A block released on an incline under Coulomb friction (docs/physics.md §2).

A flat box lies on a level plane under tilted gravity g(sin α, 0, −cos α) (the same
physics as a tilted plane, with exact contact geometry), so +x points down the
slope and s is the box's x. From speed v0 down the slope (negative: thrown up it) the
exact motion runs through sliding up, stopping, sticking or sliding down
(:func:`mechval.analytic.friction.incline_motion`), static and dynamic coefficient both μ.

Models: MuJoCo, a box geom on a free joint (what users build; up to four contact points,
each with its own friction pyramid); Bullet, a box on three prismatic links (reduced
coordinates: no rotation) or a free box (floating-base multibody, or pybullet's
maximal-coordinate body); pymunk, a box polygon on a segment, in the x–y plane; textbook,
s̈ = g sin α − μ g cos α sign(ṡ) with the stick rule at ṡ = 0 exactly. The box and its
builders are the sliding block's (:mod:`mechval.scenarios.block`), which the level slide
(:mod:`mechval.scenarios.slide`) lays under vertical gravity.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..analytic import friction as exact
from ..engines import contact
from ..engines.bullet_engine import BulletModel
from ..engines.mujoco_engine import MujocoModel
from ..engines.pymunk_engine import PymunkModel
from ..engines.textbook import METHODS, SecondOrderODE
from . import base, block, measure
from .claims import Between, Claim, Ratio, Setup, Slope, Unchanged, Vary
from .plan import Case, ReportPlan, Sweep, TimeSeries

CHANNELS = (
    base.ChannelSpec("s", "m", "position of the block's centre down the slope (x)"),
    base.ChannelSpec("v", "m/s", "velocity down the slope"),
    block.LIFT_CHANNEL,
    base.ChannelSpec(
        "normal_force",
        "N",
        "the plane's normal force on the block, summed over contact points (MuJoCo: "
        "touch sensor around the box; Bullet: getContactPoints normalForce after the "
        "step; pymunk: vertical part of the arbiters' total_impulse/dt after the step)",
        absent="no contact force in this model (the textbook ODE is in s alone)",
    ),
    block.LIFT_RATE_CHANNEL,
)

S, V, LIFT, NORMAL, LIFT_RATE = base.column_indices(
    CHANNELS, "s", "v", "lift", "normal_force", "lift_rate"
)

STICK_SPEED = 0.05
"""m/s: the block sticks if its speed stays at or below this over the run's second half.
A block sliding 1° past the friction angle (μ = 0.5) gains 0.19 m/s each second; a stuck
one creeps in a soft contact or chatters in a first-order integrator (up to one step's
speed change, g(sin α + μ cos α) dt ≈ 0.011 m/s at dt = 1 ms): 0.05 m/s lies between.
How fast a stuck block creeps is the creep_speed observable's to say."""


@dataclass(frozen=True)
class InclineParams(base.ScenarioParams):
    """Parameters of the block on an incline."""

    angle: float = base.param(
        0.5, "rad", "incline angle α, in [0, π/2)", between=(0.0, math.pi / 2), open_high=True
    )
    friction: float = base.param(
        0.5, "1", "Coulomb coefficient μ >= 0, static = dynamic", nonnegative=True
    )
    speed: float = base.param(0.0, "m/s", "initial speed down the slope (negative: up it)")
    mass: float = block.mass_param()
    g: float = block.g_param()
    half_width: float = block.half_width_param()


def _block(params: InclineParams) -> block.Block:
    return block.Block(
        gravity=contact.incline_gravity(params.angle, params.g),
        velocity=(params.speed, 0.0),
        friction=params.friction,
        mass=params.mass,
        columns={"x": S, "vx": V, "lift": LIFT, "normal_force": NORMAL, "vz": LIFT_RATE},
        half_size=block.half_extents(params.half_width),
    )


def build_mujoco(params: InclineParams, options) -> MujocoModel:
    """The box on a free joint under tilted gravity."""
    return block.mujoco_model(_block(params), options)


def build_bullet(p, client, params: InclineParams, options) -> BulletModel:
    """The box under tilted gravity, in the coordinates of ``options["coordinates"]``."""
    return block.bullet_model(p, client, _block(params), options)


def build_pymunk(pymunk, space, params: InclineParams, options) -> PymunkModel:
    """The box on a segment under tilted gravity, in the slope's vertical plane."""
    return block.pymunk_model(pymunk, space, _block(params), options)


def slope_acceleration(p: InclineParams):
    """s̈ as a function of ṡ: g sin α − μ g cos α sign(ṡ), and at ṡ = 0 exactly the stick
    rule (rest where static friction holds, else g(sin α − μ cos α) down)."""
    pull = p.g * math.sin(p.angle)
    grip = p.friction * p.g * math.cos(p.angle)

    def accel(v):
        if v == 0.0:
            return max(pull - grip, 0.0)
        return pull - math.copysign(grip, v)

    return accel


def build_textbook(params: InclineParams, options) -> SecondOrderODE:
    """s̈ = g sin α − μ g cos α sign(ṡ); at ṡ = 0 exactly it stays at rest where static
    friction can hold it (tan α <= μ), else it starts down at g(sin α − μ cos α). The
    right-hand side jumps at ṡ = 0, which a step almost never lands on: how each method
    chatters or creeps there is what it shows."""
    accel = slope_acceleration(params)

    def acceleration(q, v):
        return np.array([accel(v[0])])

    def channels(q, v, values):
        values[:, S] = q[:, 0]
        values[:, V] = v[:, 0]
        values[:, LIFT] = math.nan
        values[:, NORMAL] = math.nan
        values[:, LIFT_RATE] = math.nan

    return SecondOrderODE(
        q0=np.array([0.0]),
        v0=np.array([params.speed]),
        acceleration=acceleration,
        channels=channels,
    )


# --- observables ------------------------------------------------------------------------


def incline_motion(params: InclineParams, times) -> exact.InclineMotion:
    """The exact motion at ``times`` (static = dynamic coefficient μ)."""
    return exact.incline_motion(
        times,
        params.angle,
        params.speed,
        static_friction=params.friction,
        dynamic_friction=params.friction,
        g=params.g,
    )


def _second_half(run: base.Measurement) -> tuple[float, str | None]:
    """Half the run's time, and what the exact block does over the second half: "rest",
    "slides" (down the slope, at g(sin α − μ cos α)), or None (still in its first phase)."""
    params, times = run.params, run.trajectory.times
    half = 0.5 * times[-1]
    motion = run.reference(times[-1])
    if motion.stop_time <= half:
        return half, "rest" if motion.sticks else "slides"
    if not exact.sticks_on_incline(params.angle, params.friction) and params.speed >= 0:
        return half, "slides"  # from the start, never stopping
    return half, None


def _sticks(run: base.Measurement) -> base.Comparison:
    half, phase = _second_half(run)
    if phase is None:
        return base.Comparison.unavailable(
            "the exact block is still in its first phase at half time"
        )
    speeds = np.abs(run.trajectory["v"][run.trajectory.times >= half])
    fastest = float(np.max(speeds))
    return measure.flag(
        float(fastest <= STICK_SPEED),
        float(phase == "rest"),
        note=f"largest speed over the second half {fastest:.3g} m/s (sticks at or below "
        f"{STICK_SPEED:g} m/s)",
    )


def _creep_speed(run: base.Measurement) -> base.Comparison:
    half, phase = _second_half(run)
    if phase != "rest":
        return base.Comparison.unavailable("the exact block is not at rest over the second half")
    creep = measure.mean_rate(run.trajectory.times, run.trajectory["s"], half)
    where = "down the slope" if creep > 0 else "up the slope" if creep < 0 else "not at all"
    return base.Comparison.of(abs(creep), 0.0, kind=base.Kind.DEVIATION, note=f"creeps {where}")


def _acceleration(run: base.Measurement) -> base.Comparison:
    half, phase = _second_half(run)
    if phase != "slides":
        return base.Comparison.unavailable("the exact block does not slide over the second half")
    params, trajectory = run.params, run.trajectory
    times, v = trajectory.times, trajectory["v"]
    window = times >= half
    # Sliding down, friction acts up the slope: v + μ v_z rises at g(sin α − μ cos α).
    line = measure.fit_line(
        times[window], block.hop_free_speed(trajectory, v, params.friction)[window]
    )
    plain = measure.fit_line(times[window], v[window])
    exact_acceleration = exact.incline_acceleration(params.angle, params.friction, g=params.g)
    return measure.relative(
        line.slope,
        exact_acceleration,
        note=f"slope of v + μ v_z; largest residual of the fit {line.residual:.3g} m/s; "
        f"the slope of v alone {plain.slope:.10g} m/s²",
    )


def _displacement(run: base.Measurement) -> base.Comparison:
    s = run.trajectory["s"]
    return measure.relative(s[-1] - s[0], run.reference(run.trajectory.times[-1]).s)


def _weight_and_window(params: InclineParams, trajectory: base.Trajectory):
    """m g cos α, and the normal force's mean over the second half net of the box's
    vertical momentum (:func:`~mechval.scenarios.measure.net_window_force`).

    The plain mean over a window is the load plus m Δv_z / T, the box's vertical momentum
    at the window's ends (a box that hops); net of it, the mean is the force the plane
    carries, which the rigid block's m g cos α is."""
    times = trajectory.times
    window = measure.net_window_force(
        times, trajectory["normal_force"], trajectory["lift_rate"], params.mass, 0.5 * times[-1]
    )
    return params.mass * params.g * math.cos(params.angle), window


def _normal_force(run: base.Measurement) -> base.Comparison:
    times, force = run.trajectory.times, run.trajectory["normal_force"]
    weight, window = _weight_and_window(run.params, run.trajectory)
    # Row k holds the force of the step from row k, so row 0 holds the first step's. The box
    # starts exactly touching the plane (distance 0), and MuJoCo and Bullet apply no contact
    # force in that step (measured: N = 0 in row 0 for each of their option sets in the
    # report, at α = 0.3, 0.8 and 1° below the friction angle), so over every row the largest
    # deviation would always be the whole weight at t = 0. It is taken from row 1 on, the
    # contact's response once it carries the block (pymunk's row 0 is a force, 9.3688 N at
    # α = 0.3, left out alike).
    worst = 1 + int(np.argmax(np.abs(force[1:] - weight)))
    return measure.relative(
        window.mean,
        weight,
        note=f"mean over the second half net of m Δv_z / T; the plain mean {window.raw_mean:.10g}"
        f" N carries m Δv_z / T = {window.momentum_term:.3g} N; largest |N − m g cos α| after "
        f"the first step {abs(force[worst] - weight):.3g} N at t = {times[worst]:.4g} s",
    )


# --- the report's plan --------------------------------------------------------------------

FRICTION = 0.5
"""μ of every case of the report: friction angle atan 0.5 = 26.57°."""

FRICTION_ANGLE = math.atan(FRICTION)

DEGREE = math.pi / 180


def _case(label: str, angle: float, speed: float = 0.0) -> Case:
    return Case(label, {"angle": angle, "friction": FRICTION, "speed": speed})


BELOW = _case("from rest 1° below the friction angle", FRICTION_ANGLE - DEGREE)
"""Must stick: tan α/μ = 0.9567, so static friction holds with 4.3 % of its limit to spare,
where soft contacts creep."""
ABOVE = _case("from rest 1° above the friction angle", FRICTION_ANGLE + DEGREE)
"""Must slide, slowly: a = 0.19 m/s²."""
STEEP = _case("from rest at α = 0.8 rad", 0.8)
"""Slides at a = 3.6 m/s²."""
THROWN_DOWN = _case("thrown down at 1 m/s, α = 0.3 rad: slows and sticks", 0.3, 1.0)
"""Decelerates at 1.8 m/s², stops after 0.56 s, then must stick."""
THROWN_UP_STICKS = _case("thrown up at 2 m/s, α = 0.3 rad: stops and sticks", 0.3, -2.0)
"""Decelerates at 7.6 m/s², stops after 0.26 s, 0.26 m up, then must stick."""
THROWN_UP_RETURNS = _case("thrown up at 2 m/s, α = 0.8 rad: stops and slides back", 0.8, -2.0)
"""Decelerates at 10.5 m/s², stops after 0.19 s, then slides back down at 3.6 m/s²."""

OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"noslip_iterations": 10}),
    ("mujoco", {"cone": "elliptic"}),
    ("mujoco", {"cone": "elliptic", "impratio": 10}),
    ("mujoco", {"cone": "elliptic", "noslip_iterations": 10}),
    *block.BULLET_OPTION_SETS,
    ("pymunk", {}),
    ("pymunk", {"iterations": 50}),
    *block.TEXTBOOK_OPTION_SETS,
)
"""Default profiles first; then MuJoCo's friction options (no-slip on the pyramid, the
elliptic cone, its impratio, no-slip on it), Bullet's two-direction pyramid and its free
boxes, pymunk's iterations, the four textbook methods."""


QUICK_OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"cone": "elliptic", "noslip_iterations": 10}),
    ("bullet", {}),
    ("pymunk", {}),
    ("textbook", {}),
)
"""The quick plan's: each default profile, and MuJoCo's best."""

NO_EFFECT = (("mujoco", {"noslip_iterations": 10}), ("pymunk", {"iterations": 50}))
"""Option sets that change little here (no-slip leaves MuJoCo's pyramid as it is; 50
pymunk iterations only its 1e-5 m lift): in the tables, left out of the sweeps."""

SWEEP_OPTION_SETS = tuple(pair for pair in OPTION_SETS if pair not in NO_EFFECT)
"""The displacement sweep's."""

CREEP_OPTION_SETS = tuple(
    (engine, options)
    for engine, options in SWEEP_OPTION_SETS
    if engine == "mujoco" or options.get("coordinates") == "floating_base" or not options
)
"""The creep sweep's: the models that creep (MuJoCo's, Bullet's free box) beside each
default profile."""


def _exact_displacement(params: InclineParams, duration: float) -> float:
    return float(incline_motion(params, duration).s)


@dataclass(frozen=True)
class _Size(block.PlanSize):
    """What the full and the quick plan differ in."""

    angles: tuple[float, ...]
    """The displacement sweep's angles."""
    below: tuple[float, ...]
    """The creep sweep's angles, below the friction angle."""
    sweep_sets: tuple
    creep_sets: tuple
    convergence_cases: tuple[Case, ...]


FULL = _Size(
    angles=(0.2, 0.35, 0.42, FRICTION_ANGLE - DEGREE, FRICTION_ANGLE + DEGREE, 0.55, 0.7, 0.9),
    below=tuple(FRICTION_ANGLE - d * DEGREE for d in (8, 4, 2, 1, 0.5)),
    cases=(BELOW, ABOVE, STEEP, THROWN_DOWN, THROWN_UP_STICKS, THROWN_UP_RETURNS),
    dts=(0.004, 0.002, 0.001),
    duration=1.5,
    option_sets=OPTION_SETS,
    sweep_sets=SWEEP_OPTION_SETS,
    creep_sets=CREEP_OPTION_SETS,
    convergence_cases=(STEEP, THROWN_UP_RETURNS),
)
"""Six cases, 8 angles and 5 below the friction angle, 1.5 s each, 15 option sets."""

QUICK = _Size(
    angles=(0.3, 0.8),
    below=(FRICTION_ANGLE - 2 * DEGREE,),
    cases=(BELOW,),
    dts=(0.002, 0.001),
    duration=0.5,
    option_sets=QUICK_OPTION_SETS,
    sweep_sets=QUICK_OPTION_SETS,
    creep_sets=QUICK_OPTION_SETS,
    convergence_cases=(THROWN_UP_RETURNS,),
)
"""The default profiles and MuJoCo's best, one case, a few angles, 0.5 s each."""


def _sweeps(size: _Size) -> tuple[Sweep, ...]:
    """Displacement against angle through the friction angle; creep below it."""
    base = {"friction": FRICTION, "speed": 0.0}
    return (
        Sweep(
            "displacement",
            "angle",
            size.angles,
            title="Displacement against incline angle",
            caption=(
                f"From rest, μ = {FRICTION:g}: nothing moves up to the friction angle "
                f"atan μ = {FRICTION_ANGLE / DEGREE:.2f}°, beyond it the block slides "
                "½ g(sin α − μ cos α) T². A model that creeps shows a displacement "
                "below the kink, one that holds too hard shows none above it."
            ),
            base=base,
            exact=functools.partial(_exact_displacement, duration=size.duration),
            option_sets=size.sweep_sets,
        ),
        Sweep(
            "creep_speed",
            "angle",
            size.below,
            title="Creep below the friction angle",
            caption=(
                "Mean speed over the second half of blocks that must stick, from 8° "
                "to 0.5° below the friction angle: 0 exactly. Soft contacts let a "
                "held block slip at a speed that grows with the tangential load; "
                "on MuJoCo's elliptic cone impratio shrinks it and the no-slip "
                "post-solver removes it, on the pyramid no-slip leaves it."
            ),
            base=base,
            exact=lambda params: 0.0,
            option_sets=size.creep_sets,
        ),
    )


TIME_SERIES = (
    TimeSeries(
        "v",
        "Velocity of a block thrown up a steep slope",
        (
            "Thrown up at 2 m/s on α = 0.8 rad: friction and gravity together "
            "stop it, then it slides back at g(sin α − μ cos α). The kink at the "
            "stop is where the friction force flips."
        ),
        exact=lambda params, times: incline_motion(params, times).v,
    ),
)

ENERGY_NOTE = (
    "Coulomb friction turns μ m g cos α of energy per metre slid into heat, so "
    "E(t) − E0 is the physical loss; the displacement and velocity against the "
    "exact motion measure the engines"
)

NOTES = (
    "Gravity is tilted over a level plane (+x down the slope), the same physics "
    "as a tilted plane with exact contact geometry. Static and dynamic "
    "coefficients are one μ, set by each engine's own rule: MuJoCo takes the "
    "max of the two geoms' (both carry μ), Bullet and pymunk the product (the "
    "plane carries 1).",
    "MuJoCo's block is a box on a free joint, as users build it: four contact "
    "points, each with its own pyramid (or elliptic cone). Its contacts are "
    "soft: a held block slips slowly under a tangential load (creep_speed), "
    "which the elliptic cone with a large impratio shrinks (about as 1/impratio) "
    "and the no-slip post-solver removes on the elliptic cone (it leaves the "
    "pyramid's). Sliding fast, the free box rocks and hops (the lift "
    "observable), which a rigid box would not; its sliding friction is still "
    "μ N at every step, in the air N = 0. A plain mean of N over a window, or "
    "a plain fit of v, reads the box's vertical momentum at the window's ends "
    "(m Δv_z / T, percents): the normal force is the mean net of it and the "
    "acceleration the slope of v + μ v_z, in which it cancels. What is left of "
    "MuJoCo's normal force error is its solver stopping at its tolerance. "
    "Bullet's default block moves on prismatic joints (it cannot turn) and its "
    "contact manifold holds one point; floating_base and maximal are free "
    "boxes, on three. pymunk's box slides in the slope's vertical plane.",
    f"A block sticks when its speed stays at or below {STICK_SPEED:g} m/s over "
    "the second half; creep_speed says how fast a stuck one still moves. The "
    "textbook ODE's friction jumps at ṡ = 0, which a step almost never lands "
    "on: a block that comes to rest chatters about ṡ = 0 with a speed of order "
    "g dt, and its mean drift is its creep speed; from rest it stays exactly "
    "at rest.",
)


# --- the bands' error models: the steppers' exact discrete answers ----------------------


def discrete_positions(p: InclineParams, dt: float, duration: float, stepper: str) -> np.ndarray:
    """s at every sample time of a run, as the stepper computes it on the incline: the
    engines' hard contacts and the textbook methods, each in its own update, in 1-D.

    - ``implicit``: Bullet's block on joints; friction solves for the end-of-step velocity
      within |f| <= μ N (the velocity-level Coulomb law: it stops the block in the step
      that would reverse it, and holds it where it can), then x += v dt. Its first step
      has no contact yet (the box starts touching, at distance 0): it falls free, and the
      second step's normal impulse, which also stops that fall, allows twice the friction.
    - ``implicit_ahead``: pymunk's: the same friction, but the body moves with the velocity
      from before the step's impulse, x += v dt first; it is in contact from the start.
    - a textbook method: its update (engines/textbook.py) on s̈ = g sin α − μ g cos α
      sign(ṡ), the stick rule at ṡ = 0 exactly.
    """
    n = round(duration / dt)
    if stepper not in ("implicit", "implicit_ahead"):
        return block.method_positions(stepper, slope_acceleration(p), dt, n, p.speed)
    pull = p.g * math.sin(p.angle)
    grip = p.friction * p.g * math.cos(p.angle)

    def implicit(v, capacity=1.0):
        free = v + dt * pull
        limit = capacity * dt * grip
        return 0.0 if abs(free) <= limit else free - math.copysign(limit, free)

    s = np.empty(n + 1)
    x, v = 0.0, p.speed
    s[0] = x
    for k in range(n):
        if stepper == "implicit":
            v = v + dt * pull if k == 0 else implicit(v, 2.0 if k == 1 else 1.0)
            x = x + dt * v
        else:
            x = x + dt * v
            v = implicit(v)
        s[k + 1] = x
    return s


def _stepper(r) -> str:
    return r.options.get("method", "implicit")


def model_displacement(r, stepper: str | None = None) -> float:
    """The displacement's error the stepper gives: relative, absolute (m) where the exact
    block does not move (as the observable reads it)."""
    s = discrete_positions(r.p, r.dt, r.duration, stepper or _stepper(r))
    exact_s = float(incline_motion(r.p, r.duration).s)
    error = abs(s[-1] - exact_s)
    return error / abs(exact_s) if exact_s else error


def model_creep(r, stepper: str | None = None) -> float:
    """The creep speed the stepper gives over the second half, m/s."""
    s = discrete_positions(r.p, r.dt, r.duration, stepper or _stepper(r))
    times = r.dt * np.arange(len(s))
    return abs(measure.mean_rate(times, s, 0.5 * times[-1]))


# --- claims: each explanation of the page, with the runs that check it -----------------

SLIDE_WINDOW = 0.75
"""s: the second half of the report's 1.5 s runs, over which the sliding claims look."""


def _friction_is_mu_n(records) -> tuple[bool, str]:
    """Over the second half of each run, every step's change of v + μ v_z against
    g(sin α − μ cos α) dt: zero where friction is μ N against the motion at every step."""
    worst = []
    for record in records:
        params, trajectory = record.spec.validated_params(), record.trajectory
        times = trajectory.times
        u = block.hop_free_speed(trajectory, trajectory["v"], params.friction)
        late = times >= times[-1] - SLIDE_WINDOW
        step = np.diff(u[late]) / np.diff(times[late])
        a = exact.incline_acceleration(params.angle, params.friction, g=params.g)
        worst.append(float(np.max(np.abs(step - a))) / a)
    return max(worst) < 1e-9, (
        "largest |Δ(v + μ v_z)/dt − g(sin α − μ cos α)| / a over the second half, per run: "
        + ", ".join(f"{w:.3g}" for w in worst)
    )


def _plain_mean_reads_momentum(records) -> tuple[bool, str]:
    """The plain mean's error is m Δv_z / T (to 1e-12 N) and large, the net mean's small."""
    lines, holds = [], True
    for record in records:
        comparison = record.observables["normal_force"]
        weight, window = _weight_and_window(record.spec.validated_params(), record.trajectory)
        identity = abs((window.raw_mean - weight) - window.momentum_term - (window.mean - weight))
        plain = abs(window.raw_mean - weight) / weight
        holds &= identity < 1e-12 and plain > 1e-3 and comparison.rel_error < 1e-6
        lines.append(
            f"plain mean off by {plain:.3g} of m g cos α, m Δv_z/T = {window.momentum_term:.3g} "
            f"N, net mean off by {comparison.rel_error:.3g}"
        )
    return holds, "; ".join(lines)


def _solver_residual(records) -> tuple[bool, str]:
    """At MuJoCo's default tolerance the net mean is off by the solver's residual (below
    1e-6); at tolerance 0 by rounding only (below 1e-12)."""
    default, converged = (r.observables["normal_force"].rel_error for r in records)
    return default < 1e-6 and converged < 1e-12, (
        f"net normal force off by {default:.3g} at the default tolerance, {converged:.3g} at "
        "tolerance 0"
    )


STEEP_PARAMS = {"angle": 0.8, "friction": 0.5}

THROWN = ({"speed": (-100.0, -0.1)}, {"speed": (0.1, 100.0)})
"""Parameter ranges of the thrown cases, up and down the slope."""
HELD_FROM_REST = {"speed": (0.0, 0.0), "angle": (0.0, math.atan(0.5))}
"""From rest, held (μ = 0.5 in every case of the report)."""
SLIDING_FROM_REST = {"speed": (0.0, 0.0), "angle": (math.atan(0.5), math.pi / 2)}
"""From rest, sliding."""
BELOW_PARAMS = {"angle": math.atan(0.5) - math.pi / 180, "friction": 0.5}
DOWN_PARAMS = {"angle": 0.3, "friction": 0.5, "speed": 1.0}


def _setup(engine: str, params: Mapping[str, float] = STEEP_PARAMS, **options) -> Setup:
    """A claim's run: ``engine`` at dt = 1 ms for the report's 1.5 s, under ``options``."""
    return Setup(engine, 1e-3, duration=1.5, params=params, options=options)


CONES = Vary("option:cone", ("pyramidal", "elliptic"))
"""MuJoCo's two friction cones."""


def _creep_claims() -> tuple[Claim, ...]:
    """MuJoCo's held block: its creep against impratio, no-slip and the tangential load."""
    elliptic = _setup("mujoco", BELOW_PARAMS, cone="elliptic")
    no_slip = Vary("option:noslip_iterations", (0, 10))
    eight_below = math.atan(0.5) - 8 * math.pi / 180
    return (
        Claim(
            "impratio-shrinks-creep",
            "MuJoCo's held block creeps under a tangential load; with the elliptic cone a "
            "large impratio shrinks the creep (about as 1/impratio)",
            elliptic,
            Vary("option:impratio", (1.0, 10.0)),
            "creep_speed",
            Ratio(0.05, 0.2),
        ),
        Claim(
            "noslip-removes-elliptic-creep",
            "the no-slip post-solver all but removes the elliptic cone's creep",
            elliptic,
            no_slip,
            "creep_speed",
            Ratio(0.0, 0.01),
        ),
        Claim(
            "noslip-leaves-the-pyramid",
            "no-slip leaves MuJoCo's pyramidal creep as it is on this free box",
            _setup("mujoco", BELOW_PARAMS),
            no_slip,
            "creep_speed",
            Unchanged(1e-6),
        ),
        Claim(
            "creep-grows-with-load",
            "a soft contact lets a held block slip at a speed that grows with the tangential "
            "load: MuJoCo's default creeps faster nearer the friction angle",
            _setup("mujoco", {**BELOW_PARAMS, "angle": eight_below}),
            Vary("param:angle", (eight_below, BELOW_PARAMS["angle"])),
            "creep_speed",
            Ratio(2.0, math.inf),
        ),
    )


CLAIMS = (
    Claim(
        "friction-is-mu-n",
        "MuJoCo's sliding friction is μ N at every step, with the pyramidal cone and the "
        "elliptic one: v + μ v_z rises at g(sin α − μ cos α) exactly, in the air as on the "
        "plane, so the acceleration net of the hop is exact to rounding (B54's 'falls "
        "short of μ N by a regularisation share', the former band's words, was wrong)",
        _setup("mujoco"),
        CONES,
        judge=_friction_is_mu_n,
        keep_trajectory=True,
    ),
    Claim(
        "plain-mean-reads-momentum",
        "the plain mean normal force over a window of a box that hops reads the box's "
        "vertical momentum at the window's ends, m Δv_z / T, not a force error; "
        "net of it the mean is m g cos α",
        _setup("mujoco"),
        CONES,
        judge=_plain_mean_reads_momentum,
        keep_trajectory=True,
    ),
    Claim(
        "normal-force-solver-residual",
        "what is left of MuJoCo's net normal force error is its Newton solver "
        "stopping at its tolerance: the touch sensor reports the solve's force, the step "
        "the solve's acceleration; at tolerance 0 it is rounding",
        _setup("mujoco", {"angle": math.atan(0.5) + math.pi / 180, "friction": 0.5}),
        Vary("option:tolerance", (1e-8, 0.0)),
        judge=_solver_residual,
    ),
    *(
        Claim(
            f"hard-contact-carries-the-load-{label}",
            f"{engine}'s normal force, net of the box's vertical momentum, is m g cos α to "
            "rounding, sliding or held",
            _setup(engine, **options),
            Vary("param:angle", (0.8, BELOW_PARAMS["angle"])),
            "normal_force",
            Between(0.0, 1e-13),
        )
        for engine, label, options in (
            ("bullet", "bullet", {}),
            ("bullet", "bullet-free-box", {"coordinates": "floating_base"}),
            ("pymunk", "pymunk", {}),
        )
    ),
    *block.exact_claims(
        "acceleration-exact",
        "the sliding acceleration is exact to the rounding of the fitted slope (an "
        "acceleration this exact has no band: its error is within 100 times the reference's "
        "own rounding)",
        {
            "mujoco": "MuJoCo's friction is μ N at every step, net of the hop (friction-is-mu-n)",
            "bullet": "Bullet's block on prismatic joints slides with friction impulse μ N dt "
            "each step",
            "pymunk": "pymunk's friction impulse is μ N dt each step while it slides",
            "textbook": "every method integrates a constant force exactly",
        },
        "acceleration",
        1e-12,
        duration=1.5,
        params=STEEP_PARAMS,
    ),
    Claim(
        "displacement-exact-from-rest",
        "velocity Verlet and RK4 integrate a constant acceleration exactly: from rest, "
        "sliding, their displacement is exact to rounding",
        _setup("textbook"),
        Vary("option:method", ("velocity_verlet", "rk4")),
        "displacement",
        Between(0.0, 1e-12),
    ),
    *(
        Claim(
            f"hard-contact-holds-{engine}",
            f"{engine}'s velocity-level friction holds a block from rest below the friction "
            "angle: it moves only as it settles on the plane",
            _setup(engine, BELOW_PARAMS),
            Vary("dt", (2e-3, 1e-3)),
            "displacement",
            Between(0.0, bound),
        )
        for engine, bound in (("bullet", 1e-4), ("pymunk", 1e-7))
    ),
    *_creep_claims(),
    Claim(
        "mujoco-box-hops",
        "sliding fast, MuJoCo's free box rocks and hops: its centre rises by millimetres "
        "(a rigid box would not leave the plane)",
        _setup("mujoco"),
        CONES,
        "lift",
        Between(1e-3, 0.1),
    ),
    Claim(
        "textbook-chatter-first-order",
        "a textbook block that comes to rest chatters about ṡ = 0 at a speed of order g dt: "
        "its mean drift, the creep speed, is first order in dt",
        _setup("textbook", DOWN_PARAMS),
        Vary("dt", (4e-3, 2e-3, 1e-3)),
        "creep_speed",
        Slope(1.0, 0.3),
    ),
    Claim(
        "textbook-holds-from-rest",
        "from rest below the friction angle the textbook stick rule holds the block exactly",
        _setup("textbook", BELOW_PARAMS),
        Vary("option:method", METHODS),
        "creep_speed",
        Between(0.0, 0.0),
    ),
    Claim(
        "bullet-free-box-second-order",
        "Bullet's free box slides a little faster than g(sin α − μ cos α), by an error "
        "second order in dt (its box turns on three contact points)",
        _setup("bullet", coordinates="floating_base"),
        Vary("dt", (4e-3, 2e-3, 1e-3)),
        "acceleration",
        Slope(2.0, 0.3),
    ),
)

NUISANCES = (
    block.size_nuisance(
        "the size of the engines' box: the exact block is a point, and a box small or large "
        "enough to stay flat is the same block",
        ("mujoco", "pymunk"),
        ("acceleration", "normal_force"),
        duration=1.5,
        case=STEEP_PARAMS,
        # Both errors are rounding (the acceleration) or MuJoCo's solver residual (the
        # normal force) where the box slides: changes below these are no change.
        floor={"acceleration": 1e-12, "normal_force": 1e-6},
    ),
    block.size_nuisance(
        "the size of the engines' box, for a held block",
        ("mujoco", "bullet"),
        ("creep_speed",),
        duration=1.5,
        case=BELOW_PARAMS,
        options={"bullet": {"coordinates": "floating_base"}},
    ),
    block.size_nuisance(
        "the size of the engines' box, for the hard contacts' displacement",
        ("bullet", "pymunk"),
        ("displacement",),
        duration=1.5,
        case=STEEP_PARAMS,
    ),
    block.size_nuisance(
        "the size of the engines' box, for MuJoCo's sliding box",
        ("mujoco",),
        ("displacement",),
        duration=1.5,
        case=STEEP_PARAMS,
        finding="MuJoCo's sliding box hops, and how long it flies (with no friction) depends "
        "on its size: the displacement's error moves by tens of percent between a 2 cm and "
        "a 2 m box",
    ),
    block.size_nuisance(
        "the size of the engines' box, for Bullet's free box",
        ("bullet",),
        ("acceleration",),
        duration=1.5,
        case=STEEP_PARAMS,
        options={"bullet": {"coordinates": "floating_base"}},
        finding="Bullet's free box slides faster than g(sin α − μ cos α) by an error that "
        "depends on its size: a 2 m box's is far smaller than a 20 cm one's",
    ),
)


# --- bands: predictions of each engine's error (mechval.scenarios.bands) -----------------


_band = functools.partial(block.band, "incline")


def _stepper_bands(observable: str, error_model, rows) -> tuple:
    """Bands whose error model is a stepper's exact discrete answer (``error_model`` with
    that stepper): one per row of (engine, options, stepper, params, reason, model,
    claim)."""
    return tuple(
        _band(
            observable,
            engine,
            reason,
            functools.partial(error_model, stepper=stepper),
            model,
            options=options,
            params=params,
            claim=claim,
        )
        for engine, options, stepper, params, reason, model, claim in rows
    )


BANDS = (
    *(
        _band(
            "sticks",
            engine,
            "whether the block sticks is tan α <= μ; every case of the report is 1° or more "
            "from the friction angle, far beyond what any integrator or contact error of "
            "these engines can move",
            lambda r: 0.0,
            "0: the flag must match",
        )
        for engine in ("mujoco", "bullet", "pymunk", "textbook")
    ),
    # --- displacement and creep: the steppers' exact discrete answers
    *_stepper_bands(
        "displacement",
        model_displacement,
        (
            *(
                (
                    "textbook",
                    {"method": method},
                    method,
                    {},
                    "a first-order method lags a constant acceleration by a dt/2 per unit time "
                    "and crosses the stop, a jump of the force, in one step, then chatters "
                    "about ṡ = 0: its exact discrete answer",
                    "the method's own update stepped on the incline's ODE for the run's steps",
                    "textbook-chatter-first-order",
                )
                for method in ("symplectic_euler", "explicit_euler")
            ),
            *(
                (
                    "textbook",
                    {"method": method},
                    method,
                    params,
                    "a constant acceleration is integrated exactly; the stop, a jump of the "
                    "force, is crossed in one step at first order, then the block chatters "
                    "about ṡ = 0: its exact discrete answer (from rest, sliding, it is exact "
                    "to rounding: claim displacement-exact-from-rest)",
                    "the method's own update stepped on the incline's ODE for the run's steps",
                    "textbook-chatter-first-order",
                )
                for method in ("velocity_verlet", "rk4")
                for params in THROWN + (HELD_FROM_REST,)
            ),
            (
                "bullet",
                {"coordinates": "reduced"},
                "implicit",
                {},
                "Bullet's block on joints: semi-implicit Euler with the velocity-level "
                "Coulomb law (friction up to μ N solves for the step's end velocity: it "
                "stops the block in the step that would reverse it and holds it where it "
                "can); its first step, before the contact is found, falls free",
                "that law stepped for the run's steps, the first free and the second with "
                "twice the friction (its normal impulse also stops the fall)",
                "hard-contact-holds-bullet",
            ),
            *(
                (
                    "pymunk",
                    {},
                    "implicit_ahead",
                    params,
                    "pymunk: the velocity-level Coulomb law, the body moved with the velocity "
                    "from before the step's impulse (held from rest it creeps by its collision "
                    "slop's 1e-8 m, which this model does not hold: no band there)",
                    "that law stepped for the run's steps, x += v dt first",
                    "hard-contact-holds-pymunk",
                )
                for params in THROWN + (SLIDING_FROM_REST,)
            ),
        ),
    ),
    *_stepper_bands(
        "creep_speed",
        model_creep,
        (
            *(
                (
                    "textbook",
                    {"method": method},
                    method,
                    {},
                    "a block that comes to rest chatters about ṡ = 0 (no step lands on it): "
                    "its mean drift over the second half, of order g dt; from rest the stick "
                    "rule holds it exactly",
                    "the method's own update stepped on the incline's ODE: its drift over the "
                    "second half, m/s",
                    "textbook-chatter-first-order",
                )
                for method in METHODS
            ),
            (
                "bullet",
                {"coordinates": "reduced"},
                "implicit",
                {},
                "the velocity-level Coulomb law holds the block at v = 0 exactly once it "
                "stops: no creep",
                "0 m/s: the law's exact discrete answer",
                "hard-contact-holds-bullet",
            ),
        ),
    ),
)


class Incline(base.Scenario):
    """A block on an incline: sticks below the friction angle, slides above it."""

    name = "incline"
    bands = BANDS
    claims = CLAIMS
    nuisances = NUISANCES
    version = "2"
    summary = "block on an incline with Coulomb friction: sticks iff tan α <= μ, else slides (§2)"
    params_type = InclineParams
    default_duration = 2.0
    channels = CHANNELS
    observables = (
        base.ObservableSpec(
            "sticks",
            "1",
            f"1 if the block's speed stays at or below {STICK_SPEED:g} m/s over the run's "
            "second half, else 0; exact: 1 iff tan α <= μ",
            _sticks,
            kind=base.Kind.FLAG,
            requires=("v",),
        ),
        base.ObservableSpec(
            "creep_speed",
            "m/s",
            "mean speed over the run's second half where the exact block is at rest there: "
            "(s(T) − s(T/2))/(T/2), exact 0",
            _creep_speed,
            kind=base.Kind.DEVIATION,
            requires=("s",),
        ),
        base.ObservableSpec(
            "acceleration",
            "m/s²",
            "slope of a line fitted to v + μ v_z over the second half where the exact block "
            "slides down there (the sum takes out the vertical momentum of a box that hops, "
            "which friction μ N reads; v alone where there is no v_z), against "
            "g(sin α − μ cos α)",
            _acceleration,
            requires=("v",),
            # Round-off of a fit to exact samples of a line.
            convergence_floor=1e-12,
        ),
        base.ObservableSpec(
            "displacement",
            "m",
            "s(T) − s(0) through every phase, against the exact phases",
            _displacement,
            requires=("s",),
            # ~10⁴ steps of rounding of a position of a few metres.
            convergence_floor=1e-11,
            saturation=0.1,
        ),
        block.LIFT_OBSERVABLE,
        base.ObservableSpec(
            "normal_force",
            "N",
            "mean normal force over the second half net of the box's vertical momentum "
            "change, (Σ N dt − m Δv_z)/T, against m g cos α (the plain mean reads m Δv_z/T "
            "of a box that hops)",
            _normal_force,
            requires=("normal_force", "lift_rate"),
        ),
    )
    builders = base.Builders(
        mujoco=build_mujoco, bullet=build_bullet, pymunk=build_pymunk, textbook=build_textbook
    )

    def reference(self, params: InclineParams, model_info: Mapping[str, float]):
        """The exact motion as a function of time."""
        return functools.partial(incline_motion, params)

    def initial_channels(self, params: InclineParams) -> Mapping[str, float]:
        return {"s": 0.0, "v": params.speed, "lift": 0.0, "lift_rate": 0.0}

    def energy(self, params: InclineParams, trajectory: base.Trajectory) -> np.ndarray:
        """Kinetic energy along the slope less the work gravity did, J (friction takes it)."""
        s, v = trajectory["s"], trajectory["v"]
        return params.mass * (0.5 * v**2 - params.g * math.sin(params.angle) * s)

    def energy_scale(self, params: InclineParams) -> float:
        return params.mass * (0.5 * params.speed**2 + params.g * 2 * params.half_width)

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: six cases, displacement against angle (8 angles) and creep against angle
        below the friction angle (5, for the models that creep), dt from 4 to 1 ms for two
        cases, 1.5 s each, dt 1 ms, 15 option sets. Quick: the default profiles and MuJoCo's
        best, one case, a few angles, one case in dt, 0.5 s each."""
        size = QUICK if quick else FULL
        return block.report_plan(
            size,
            ENERGY_NOTE,
            figure_case=THROWN_UP_RETURNS,
            sweeps=_sweeps(size),
            time_series=TIME_SERIES,
            convergence_cases=size.convergence_cases,
            notes=NOTES,
        )
