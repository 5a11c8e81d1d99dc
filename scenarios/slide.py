"""A block sliding to rest on a level plane under Coulomb friction (PHYSICS.md §2).

From speed v0 at heading φ in the plane, friction −μ m g v̂ stops it after v0/(μ g) s and
v0²/(2 μ g) m on the straight line of v0, whatever φ: Coulomb friction is isotropic.
An engine whose friction is not (MuJoCo's pyramidal cone, Bullet's two friction
directions with cone_friction off) shows it as a stop distance and a path that depend on
φ. The box and its builders are the incline's (:mod:`mechval.scenarios.incline`) under
vertical gravity; the textbook ODE is ẍ = −μ g v̂ in the plane, at rest once v = 0.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from mechval.analytic import friction as exact
from mechval.engines.textbook import METHODS, SecondOrderODE
from mechval.scenarios import measure
from mechval.scenarios.bands import (
    HARD_CONTACT,
    TEXTBOOK_METHODS,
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
)
from mechval.scenarios.incline import (
    LIFT_CHANNEL,
    LIFT_OBSERVABLE,
    Block,
    block_bullet,
    block_mujoco,
    block_pymunk,
)
from mechval.scenarios.plan import Case, ReportPlan, Sweep, TimeSeries

X, Y, VX, VY, LIFT = range(5)

REST_FRACTION = 0.01
"""The block is at rest once its speed stays below this fraction of v0 (or below two steps'
speed change 2 μ g dt, if larger: a first-order integrator chatters below one step's change
about v = 0); the stop time is carried on from there to zero speed along the measured
deceleration (:func:`mechval.scenarios.measure.stop_time`)."""


@dataclass(frozen=True)
class SlideParams(ScenarioParams):
    """Parameters of the block sliding to rest."""

    speed: float = param(2.0, "m/s", "initial speed v0 (> 0)")
    direction: float = param(0.0, "rad", "heading φ of v0 in the plane, from the x axis")
    friction: float = param(0.5, "1", "Coulomb coefficient μ (> 0)")
    mass: float = param(1.0, "kg", "block mass (> 0)")
    g: float = param(9.81, "m/s²", "gravitational acceleration (> 0)")

    def __post_init__(self):
        for name in ("speed", "friction", "mass", "g"):
            self.require_positive(name, getattr(self, name))

    @property
    def velocity(self) -> tuple[float, float]:
        """v0 in the plane, m/s."""
        return (self.speed * math.cos(self.direction), self.speed * math.sin(self.direction))


def _block(params: SlideParams) -> Block:
    return Block(
        gravity=(0.0, 0.0, -params.g),
        velocity=params.velocity,
        friction=params.friction,
        mass=params.mass,
        columns={"x": X, "y": Y, "vx": VX, "vy": VY, "lift": LIFT},
    )


def build_mujoco(params: SlideParams, options):
    """The incline's free box under vertical gravity."""
    return block_mujoco(_block(params), options)


def build_bullet(p, client, params: SlideParams, options):
    """The incline's box under vertical gravity, in ``options["coordinates"]``."""
    return block_bullet(p, client, _block(params), options)


def build_pymunk(pymunk, space, params: SlideParams, options):
    """The incline's box on a level segment, sliding along x (±x only)."""
    return block_pymunk(pymunk, space, _block(params), options)


def build_textbook(params: SlideParams, options) -> SecondOrderODE:
    """ẍ = −μ g v̂ in the plane, and 0 at v = 0 exactly (static friction holds on the
    level); a step that overshoots v = 0 reverses v instead, so the block chatters there."""
    deceleration = params.friction * params.g

    def acceleration(q, v):
        speed = math.hypot(v[0], v[1])
        return np.zeros(2) if speed == 0.0 else -deceleration / speed * v

    def channels(q, v, values):
        values[:, X], values[:, Y] = q[:, 0], q[:, 1]
        values[:, VX], values[:, VY] = v[:, 0], v[:, 1]
        values[:, LIFT] = math.nan

    return SecondOrderODE(
        q0=np.zeros(2),
        v0=np.array(params.velocity),
        acceleration=acceleration,
        channels=channels,
    )


# --- observables --------------------------------------------------------------------------

NO_LATERAL = "pymunk is 2-D: the plane has one horizontal axis, so no lateral coordinate"


def _plane(trajectory: Trajectory, position: str) -> np.ndarray:
    """The lateral channel where the model has one, else zeros (pymunk's one axis)."""
    if trajectory.has(position):
        return trajectory[position]
    return np.zeros_like(trajectory.times)


def _stop_time(run: Measurement) -> Comparison:
    params, trajectory = run.params, run.trajectory
    times = trajectory.times
    speed = np.hypot(trajectory["vx"], _plane(trajectory, "vy"))
    dt = times[1] - times[0]
    threshold = max(REST_FRACTION * params.speed, 2 * params.friction * params.g * dt)
    stopped = measure.stop_time(times, speed, threshold)
    if stopped is None:
        return Comparison.unavailable(f"still faster than {threshold:.3g} m/s at the end")
    return measure.relative(stopped, run.reference.stop_time)


def _stop_distance(run: Measurement) -> Comparison:
    trajectory = run.trajectory
    stop, end = run.reference.stop_time, trajectory.times[-1]
    if stop > end:
        # The distance at the end is not the stop distance while the block still slides.
        return Comparison.unavailable(
            f"the exact stop v0/(μ g) = {stop:.4g} s is after the run's end at {end:.4g} s"
        )
    x, y = trajectory["x"], _plane(trajectory, "y")
    along = measure.line_offsets(x, y, (x[0], y[0]), run.params.direction).along
    return measure.relative(along[-1], run.reference.stop_distance)


def _path_deviation(run: Measurement) -> Comparison:
    trajectory = run.trajectory
    x, y = trajectory["x"], trajectory["y"]
    across = measure.line_offsets(x, y, (x[0], y[0]), run.params.direction).across
    return measure.deviation(trajectory.times, across)


# --- the report's plan --------------------------------------------------------------------

FRICTION = 0.5
"""μ of every case of the report."""

SPEED = 2.0
"""v0 of the cases, m/s: it stops after 0.41 s and 0.41 m."""


def _case(direction: float, label: str, speed: float = SPEED) -> Case:
    return Case(
        f"v0 = {speed:g} m/s at φ = {label}",
        {"speed": speed, "direction": direction, "friction": FRICTION},
    )


OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"cone": "elliptic"}),
    ("mujoco", {"cone": "elliptic", "noslip_iterations": 10}),
    ("bullet", {}),
    ("bullet", {"cone_friction": "off"}),
    ("bullet", {"coordinates": "floating_base"}),
    ("bullet", {"coordinates": "maximal"}),
    ("pymunk", {}),
    ("textbook", {}),
    *(("textbook", {"method": method}) for method in METHODS),
)
"""Default profiles first; MuJoCo's elliptic cone (isotropic) and no-slip on it, Bullet's
two-direction pyramid and its free boxes, the four textbook methods."""

QUICK_OPTION_SETS = (
    ("mujoco", {}),
    ("mujoco", {"cone": "elliptic"}),
    ("bullet", {}),
    ("bullet", {"cone_friction": "off"}),
    ("pymunk", {}),
    ("textbook", {}),
)
"""The quick plan's: each default profile, and the isotropic and anisotropic variants."""


# --- bands: what a careful user should expect of each engine (mechval.scenarios.bands) ---

BANDS = (
    *(
        Band(
            "slide",
            observable,
            engine,
            tolerance,
            why,
            options,
        )
        for observable, tolerance, why_hard, why_textbook in (
            (
                "stop_time",
                1e-9,
                "while it slides its friction impulse is μ m g dt each step exactly: the "
                "speed falls linearly and the stop, interpolated between samples, is exact "
                "to rounding",
                "the speed falls linearly (constant deceleration μ g): every method "
                "integrates it exactly and the stop is interpolated exactly",
            ),
            (
                "stop_distance",
                1e-2,
                "the stop is a jump of the force: the last step is first order across it, "
                "an error of order v0 h / (2 s) with s = v0²/(2 μ g) = 0.41 m: 2.4e-3 at "
                "h = 1 ms",
                "the stop is a jump of the force that every method, RK4 included, crosses "
                "in one step at first order: of order v0 h / (2 s) = 2.4e-3 at h = 1 ms",
            ),
        )
        for engine, options, why in (
            *((engine, {}, f"{engine}: {why_hard}") for engine in HARD_CONTACT),
            *(("textbook", method, why_textbook) for method in TEXTBOOK_METHODS),
        )
    ),
    *(
        Band(
            "slide",
            observable,
            "mujoco",
            5e-2,
            "MuJoCo's friction is soft and regularised: the block decelerates a little less "
            "than μ g and comes to rest over the contact's time constant (0.02 s), of order "
            "0.02 s / 0.41 s = 5e-2 of the stop; at headings off the axes the pyramidal cone "
            "(MuJoCo's default) is not isotropic and brakes differently (ENGINE_NOTES.md): "
            "that fails here",
        )
        for observable in ("stop_time", "stop_distance")
    ),
    *(
        Band(
            "slide",
            "path_deviation",
            engine,
            1e-12,
            "friction opposes the velocity, so the block moves on a straight line: only "
            "rounding moves it off (1e-12 m)",
        )
        for engine in ("mujoco", "bullet", "textbook")
    ),
)


class Slide(Scenario):
    """A block sliding to rest on the level: the same stop whatever the heading."""

    name = "slide"
    bands = BANDS
    version = "1"
    summary = "block sliding to rest on a level plane: v0/(μg), v0²/(2μg), straight, any heading"
    params_type = SlideParams
    default_duration = 1.0
    channels = (
        ChannelSpec("x", "m", "position of the block's centre along the plane's x axis"),
        ChannelSpec("y", "m", "position along the plane's y axis", absent=NO_LATERAL),
        ChannelSpec("vx", "m/s", "velocity along x"),
        ChannelSpec("vy", "m/s", "velocity along y", absent=NO_LATERAL),
        LIFT_CHANNEL,
    )
    observables = (
        ObservableSpec(
            "stop_time",
            "s",
            "when the speed reaches 0, from the line fitted to it just before it stays "
            f"below max({REST_FRACTION:g} v0, 2 μ g dt); exact v0/(μ g)",
            _stop_time,
            requires=("vx",),
            # Round-off of the fitted line's root.
            convergence_floor=1e-12,
        ),
        ObservableSpec(
            "stop_distance",
            "m",
            "distance slid along the heading of v0 by the end of the run, once the exact "
            "stop v0/(μ g) is within it; exact v0²/(2 μ g)",
            _stop_distance,
            requires=("x",),
            # ~10³ steps of rounding of a position under a metre.
            convergence_floor=1e-12,
            saturation=0.1,
        ),
        ObservableSpec(
            "path_deviation",
            "m",
            "largest distance of the block's centre from the straight line of v0; exact 0",
            _path_deviation,
            kind=Kind.DEVIATION,
            requires=("x", "y"),
            # The line's offsets are rounded at the size of the stop distance v0²/(2 μ g).
            reference_bound=curve_bound(
                lambda run: run.params.speed**2 / (2 * run.params.friction * run.params.g)
            ),
        ),
        LIFT_OBSERVABLE,
    )
    builders = {
        "mujoco": build_mujoco,
        "bullet": build_bullet,
        "pymunk": build_pymunk,
        "textbook": build_textbook,
    }

    def unsupported_reason(self, engine, params, options) -> str | None:
        """pymunk slides along its one horizontal axis only: headings 0 and π."""
        if engine == "pymunk" and params.direction % math.pi != 0:
            return (
                f"pymunk is 2-D with one horizontal axis: it cannot slide at heading "
                f"{params.direction:g} rad (only 0 or π)"
            )
        return super().unsupported_reason(engine, params, options)

    def reference(self, params: SlideParams, model_info: Mapping[str, float]):
        """The exact slide (positions and velocities as functions of time, stop, distance)."""
        return exact.slide_to_stop(
            0.0, np.array(params.velocity), dynamic_friction=params.friction, g=params.g
        )

    def initial_channels(self, params: SlideParams) -> Mapping[str, float]:
        vx, vy = params.velocity
        return {"x": 0.0, "y": 0.0, "vx": vx, "vy": vy, "lift": 0.0}

    def energy(self, params: SlideParams, trajectory: Trajectory) -> np.ndarray:
        """Kinetic energy of the block's centre, J."""
        vx, vy = trajectory["vx"], _plane(trajectory, "vy")
        return 0.5 * params.mass * (vx**2 + vy**2)

    def energy_scale(self, params: SlideParams) -> float:
        return 0.5 * params.mass * params.speed**2

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Full: headings 0, π/4 and π, stop distance against heading (5, over [0, π/2]) and
        against v0 (4), dt from 4 to 1 ms at φ = 0, 1 s each, dt 1 ms, 12 option sets.
        Quick: six option sets, headings 0 and π/4, 0.6 s each."""
        if quick:
            directions: tuple[float, ...] = (0.0, math.pi / 4)
            speeds: tuple[float, ...] = (1.0,)
            dts: tuple[float, ...] = (0.002, 0.001)
            duration = 0.6
            option_sets = QUICK_OPTION_SETS
        else:
            directions = tuple(k * math.pi / 8 for k in range(5))
            speeds = (0.5, 1.0, 2.0, 3.0)
            dts = (0.004, 0.002, 0.001)
            duration = 1.0
            option_sets = OPTION_SETS
        along_x, diagonal = _case(0.0, "0"), _case(math.pi / 4, "π/4")
        return ReportPlan(
            option_sets=option_sets,
            dt=min(dts),
            duration=duration,
            cases=(along_x, diagonal) if quick else (along_x, diagonal, _case(math.pi, "π")),
            figure_case=diagonal,
            sweeps=(
                Sweep(
                    "stop_distance",
                    "direction",
                    directions,
                    title="Stop distance against heading",
                    caption=(
                        f"v0 = {SPEED:g} m/s, μ = {FRICTION:g}: Coulomb friction is isotropic, "
                        "so the stop distance v0²/(2μg) is the same at every heading (flat "
                        "line). A friction pyramid whose edges lie along x and y holds "
                        "harder on its diagonals or softer, and the points bend with φ."
                    ),
                    base={"speed": SPEED, "friction": FRICTION},
                    exact=lambda params: exact.stopping_distance(
                        params.speed, params.friction, g=params.g
                    ),
                ),
                Sweep(
                    "stop_distance",
                    "speed",
                    speeds,
                    title="Stop distance against initial speed",
                    caption=(
                        "Along x, the stop distance grows as v0²/(2μg): a soft contact's "
                        "start-up transient or a solver's lag shows as an offset that does "
                        "not scale with v0²."
                    ),
                    base={"direction": 0.0, "friction": FRICTION},
                    exact=lambda params: exact.stopping_distance(
                        params.speed, params.friction, g=params.g
                    ),
                ),
            ),
            time_series=(
                TimeSeries(
                    "y",
                    "Lateral position sliding at φ = π/4",
                    (
                        "Exactly, y rises as x does (along the diagonal) and stops at "
                        "v0²/(2μg) sin φ. Friction that is weaker along one axis than "
                        "along the other turns the path off the diagonal."
                    ),
                    exact=lambda params, times: exact.slide_to_stop(
                        times,
                        np.array(params.velocity),
                        dynamic_friction=params.friction,
                        g=params.g,
                    ).position[..., 1],
                ),
            ),
            dts=dts,
            convergence_cases=(along_x,),
            notes=(
                "The block is the incline's box (20 × 20 × 10 cm) under vertical gravity, "
                "with μ by each engine's own combination rule. MuJoCo's is a free box with "
                "four contact points; its default pyramidal cone has its edges along the "
                "contact frame's axes, so friction is not isotropic: the elliptic cone is. "
                "Bullet's default box rides three prismatic joints (it cannot turn); with "
                "cone_friction off it applies two independent friction directions. pymunk "
                "slides along its one horizontal axis only (headings 0 and π).",
                "The stop time comes from the speed's last approach to zero (the line fitted "
                f"to it just before it stays below max({REST_FRACTION:g} v0, 2 μ g dt), "
                "carried to zero), so the textbook integrators' chatter about v = 0, "
                "below one step's speed change μ g dt, does not count as sliding.",
            ),
        )
