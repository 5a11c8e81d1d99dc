"""Where the engines' integrators sit: the pendulum in MuJoCo (Euler, RK4), Bullet and pymunk
compared sample by sample with the four textbook methods, and on the engines' own compound
pendulum."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure as MplFigure

from mechval.engines import ENGINES
from mechval.engines.textbook import METHODS
from mechval.report.render import Table
from mechval.teach.common import COLOURS, NAMES, UNITS, Part, figure_grid, run, textbook

EXACT_ZERO = 1e-17
"""Where a log axis draws a difference that is exactly zero (bit for bit)."""


@dataclass(frozen=True)
class EngineStudy:
    """θ(t) of the engines against the four textbook methods at one h."""

    h: float
    """Step, s."""
    duration: float
    """Simulated time, s."""
    theta0: float
    """Start, from rest, rad."""
    times: np.ndarray
    """Sample times, s."""
    engines: dict[str, np.ndarray]
    """θ(t) per engine configuration, by label."""
    methods: dict[str, np.ndarray]
    """θ(t) per textbook method (point mass, the scenario's g/l)."""
    differences: dict[str, dict[str, float]]
    """max |θ_engine − θ_method| over the run, rad, by engine label then method."""
    inertia_ratio: float
    """ρ = I/(m l²) of the bob in MuJoCo and Bullet (MuJoCo's smallest inertia)."""
    compound_differences: dict[str, np.ndarray]
    """|θ_engine − θ_method|(t) with the method run on the engines' own compound pendulum,
    length l(1 + ρ): symplectic Euler for MuJoCo Euler and Bullet, RK4 for MuJoCo RK4."""
    versions: dict[str, str]
    """Engine versions."""


MUJOCO_EULER, MUJOCO_RK4, BULLET, PYMUNK = (
    "MuJoCo Euler",
    "MuJoCo RK4",
    "Bullet multibody",
    "pymunk",
)
ENGINE_RUNS = {
    MUJOCO_EULER: ("mujoco", {"integrator": "Euler"}),
    MUJOCO_RK4: ("mujoco", {"integrator": "RK4"}),
    BULLET: ("bullet", {"coordinates": "reduced"}),
    PYMUNK: ("pymunk", {}),
}
COMPOUND_METHOD = {MUJOCO_EULER: "symplectic_euler", BULLET: "symplectic_euler", MUJOCO_RK4: "rk4"}
"""The method each engine configuration is compared with on its own compound pendulum."""


def engine_study(h=0.01, duration=20.0, theta0=1.0) -> EngineStudy:
    """The engines and the four methods, all from rest at ``theta0`` at step ``h``."""
    engines, infos = {}, {}
    for label, (engine, options) in ENGINE_RUNS.items():
        record = run(engine, h, duration, theta0, **options)
        engines[label] = record.trajectory["theta"]
        infos[label] = record.model_info
        times = record.trajectory.times
    methods = {m: textbook(m, h, duration, theta0).trajectory["theta"] for m in METHODS}
    rho = infos[MUJOCO_EULER]["inertia_ratio"]
    if infos[BULLET]["inertia_ratio"] != rho:
        raise RuntimeError(f"MuJoCo's ρ {rho} and Bullet's {infos[BULLET]['inertia_ratio']}")
    # The same equation as the engines' models: θ̈ = −g/(l(1 + ρ)) sin θ.
    compound_units = {**UNITS, "length": UNITS["length"] * (1 + rho)}
    compound = {
        method: run(
            "textbook", h, duration, theta0, units=compound_units, method=method
        ).trajectory["theta"]
        for method in COMPOUND_METHOD.values()
    }
    return EngineStudy(
        h=h,
        duration=duration,
        theta0=theta0,
        times=times,
        engines=engines,
        methods=methods,
        differences={
            label: {m: float(np.max(np.abs(theta - methods[m]))) for m in METHODS}
            for label, theta in engines.items()
        },
        inertia_ratio=rho,
        compound_differences={
            label: np.abs(engines[label] - compound[method])
            for label, method in COMPOUND_METHOD.items()
        },
        versions={name: ENGINES[name].version() for name in ("mujoco", "bullet", "pymunk")},
    )


def identical_steps(differences: np.ndarray) -> int:
    """How many samples from the start are equal bit for bit."""
    nonzero = np.flatnonzero(differences)
    return int(nonzero[0]) if nonzero.size else len(differences)


def engine_table(study: EngineStudy) -> Table:
    """max |θ_engine − θ_method| for each engine and method; the nearest one marked."""
    rows = []
    for label, row in study.differences.items():
        nearest = min(row, key=row.get)
        cells = [f"{row[m]:.2e}" + (" (nearest)" if m == nearest else "") for m in METHODS]
        rows.append((label, *cells))
    return Table(
        caption=(
            f"max |θ_engine(t) − θ_method(t)| in rad over {study.duration:g} s at h = "
            f"{study.h:g} s, from rest at θ0 = {study.theta0:g} rad (mujoco "
            f"{study.versions['mujoco']}, pybullet {study.versions['bullet']}, pymunk "
            f"{study.versions['pymunk']})"
        ),
        headers=("engine", *(NAMES[m] for m in METHODS)),
        rows=tuple(rows),
    )


def draw_engines(study: EngineStudy) -> MplFigure:
    """|θ_engine − θ_method|(t) against each method, log scale, one panel per engine."""
    figure, axes = figure_grid(11, 7.2, columns=2, rows=2)
    for axis, (label, theta) in zip(axes.flat, study.engines.items(), strict=True):
        for method in METHODS:
            difference = np.abs(theta - study.methods[method])
            axis.semilogy(
                study.times,
                np.maximum(difference, EXACT_ZERO),
                color=COLOURS[method],
                linewidth=1,
                label=f"− {NAMES[method]}",
            )
        if label in study.compound_differences:
            difference = study.compound_differences[label]
            axis.semilogy(
                study.times,
                np.maximum(difference, EXACT_ZERO),
                color="black",
                linewidth=1,
                label=f"− {NAMES[COMPOUND_METHOD[label]]} on l(1 + ρ)",
            )
        axis.axhline(EXACT_ZERO, color="0.6", linestyle=":")
        axis.set_ylim(EXACT_ZERO / 3, 3)
        axis.set_title(f"{label} (θ_engine − θ_method)", fontsize=10)
        axis.set_xlabel("t, s")
        axis.set_ylabel("|Δθ|, rad; 0 drawn at 1e-17")
        axis.legend(fontsize=7, loc="center right")
        axis.grid(True, alpha=0.3)
    figure.suptitle(f"each engine against the four methods, h = {study.h:g} s")
    return figure


def _second_nearest(row: dict[str, float]) -> tuple[str, float]:
    """The method second nearest to an engine, and its distance."""
    method = sorted(row, key=row.get)[1]
    return NAMES[method], row[method]


def engines_caption(study: EngineStudy) -> str:
    """What to see in :func:`draw_engines`, with the measured differences."""
    d = study.differences
    steps = {label: identical_steps(diff) for label, diff in study.compound_differences.items()}
    largest = {label: float(diff.max()) for label, diff in study.compound_differences.items()}
    ulps = max(largest.values()) / float(np.spacing(1.0))
    mujoco_bullet = float(np.max(np.abs(study.engines[MUJOCO_EULER] - study.engines[BULLET])))
    n = len(study.times)
    next_name, next_distance = _second_nearest(d[MUJOCO_EULER])
    rk4_next_name, rk4_next_distance = _second_nearest(d[MUJOCO_RK4])
    pymunk_nearest = min(d[PYMUNK], key=d[PYMUNK].get)
    return (
        f"Each panel is one engine, each line its distance from one textbook method, "
        f"sample by sample; an exact zero is drawn at {EXACT_ZERO:g}. MuJoCo's Euler and "
        f"Bullet's multibody are symplectic Euler: at most "
        f"{d[MUJOCO_EULER]['symplectic_euler']:.2g} and {d[BULLET]['symplectic_euler']:.2g} "
        f"rad from it, against {next_distance:.2g} rad from the next nearest method "
        f"({next_name}). What is left is the engines' bob: MuJoCo accepts no body inertia "
        f"below a floor, so the bob has ρ = I/(m l²) = {study.inertia_ratio:.2g} (Bullet's "
        f"model takes the same), its period is √(1 + ρ) longer and the phase difference "
        f"grows with time. Run on that same compound pendulum, length l(1 + ρ) (black), "
        f"symplectic Euler agrees with MuJoCo and with Bullet bit for bit for the first "
        f"{steps[MUJOCO_EULER]} and {steps[BULLET]} of {n} samples, and after that differs "
        f"by at most {largest[MUJOCO_EULER]:.2g} and {largest[BULLET]:.2g} rad: "
        f"{ulps:.0f} units in the last place of 1 or fewer, the size of rounding, not of a "
        f"different method. MuJoCo and Bullet differ from each other by at most "
        f"{mujoco_bullet:.2g} rad. MuJoCo's RK4 is the classical RK4: "
        f"{d[MUJOCO_RK4]['rk4']:.2g} rad from the textbook's ({rk4_next_distance:.2g} from "
        f"{rk4_next_name}), and {largest[MUJOCO_RK4]:.2g} rad on the compound pendulum, "
        f"bit for bit for the first {steps[MUJOCO_RK4]} samples. pymunk, a free 2-D body held "
        f"on a pin joint by an iterative impulse solver, is none of the four: "
        f"{d[PYMUNK][pymunk_nearest]:.2g} rad from the nearest ({NAMES[pymunk_nearest]})."
    )


PART = Part(
    "The engines among the four methods",
    (
        "The same pendulum in MuJoCo (integrator Euler, and RK4), in Bullet as a "
        "reduced-coordinate multibody, and in pymunk (a 2-D body on a pin joint), at the "
        "same h and from the same start, compared sample by sample with the four textbook "
        "methods.",
    ),
    engine_study,
    (("engines.png", draw_engines, engines_caption),),
    (engine_table,),
)
