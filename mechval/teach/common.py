"""What the lesson's studies share: the pendulum's units and its runs through mechval's runner,
its exact period and motion, its energy and symplectic Euler's modified energy, the methods'
names and colours, the figures' layout and PNG footer, and :class:`Part`, one part of the
lesson."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure as MplFigure
from matplotlib.ticker import NullFormatter

from mechval import __version__
from mechval.analytic import pendulum as exact
from mechval.engines import ENGINES
from mechval.report.figures import compact_png
from mechval.runner import OK, execute, make_spec

UNITS = {"length": 1.0, "mass": 1.0, "g": 1.0}
"""g = l = m = 1: H = p²/2 − cos q, small swings at 1 rad/s."""

NAMES = {
    "explicit_euler": "explicit Euler",
    "symplectic_euler": "symplectic Euler",
    "velocity_verlet": "velocity Verlet",
    "rk4": "RK4",
}
COLOURS = {
    "explicit_euler": "tab:red",
    "symplectic_euler": "tab:blue",
    "velocity_verlet": "tab:green",
    "rk4": "tab:purple",
}


def run(
    engine: str,
    dt: float,
    duration: float,
    theta0: float,
    omega0: float = 0.0,
    *,
    units: dict[str, float] = UNITS,
    **options,
):
    """One pendulum run in ``units`` (g = l = 1 unless told), its trajectory kept;
    RuntimeError unless ok."""
    spec = make_spec(
        "pendulum",
        engine,
        dt=dt,
        duration=duration,
        params={**units, "theta0": theta0, "omega0": omega0},
        options=options,
    )
    record = execute(spec, keep_trajectory=True)
    if record.status != OK:
        raise RuntimeError(f"{engine} {options} at dt = {dt}: {record.status}: {record.message}")
    return record


def textbook(method: str, dt: float, duration: float, theta0: float, omega0: float = 0.0):
    """One run of a textbook integrator."""
    return run("textbook", dt, duration, theta0, omega0, method=method)


def exact_period(theta0: float) -> float:
    """The exact period from rest at ``theta0``, 4 K(k) in these units, s."""
    return float(exact.period(theta0, length=UNITS["length"], g=UNITS["g"]))


def exact_motion(theta0: float, omega0: float = 0.0) -> exact.PendulumMotion:
    """The exact motion from (``theta0``, ``omega0``) in these units."""
    return exact.motion(theta0, omega0, length=UNITS["length"], g=UNITS["g"])


def whole_steps(duration: float, dt: float) -> float:
    """``duration`` rounded up to a whole number of steps of ``dt`` (one that is already
    whole, to rounding, stays as it is)."""
    return dt * math.ceil(duration / dt - 1e-9)


def energy(theta, theta_dot) -> np.ndarray:
    """H = p²/2 − cos q, in units of m g l."""
    return 0.5 * np.asarray(theta_dot) ** 2 - np.cos(theta)


def modified_energy(theta, theta_dot, h: float) -> np.ndarray:
    """H̃ = H − (h/2) p sin q: what symplectic Euler (kick, then drift) conserves to O(h²).

    Derivation: with p' = p − h sin q, q' = q + h p', Taylor expansion gives
    H(q', p') − H(q, p) = (h²/2)(p² cos q − sin² q) + O(h³), and for C = p sin q,
    C(q', p') − C(q, p) = h (p² cos q − sin² q) + O(h²). So H − (h/2) C changes by
    O(h³) per step: over a bounded time, and (by backward error analysis) for
    exponentially long times, it stays within O(h²) of its start.
    """
    p = np.asarray(theta_dot)
    return energy(theta, p) - 0.5 * h * p * np.sin(theta)


def fitted_slope(dts, values) -> float:
    """Least-squares slope of log(values) against log(dts)."""
    return float(np.polyfit(np.log(dts), np.log(values), 1)[0])


def png(figure: MplFigure) -> bytes:
    """The figure as PNG bytes, with mechval's and the engines' versions added as a footer."""
    versions = ", ".join(
        f"{ENGINES[name].distribution} {ENGINES[name].version()}"
        for name in ("mujoco", "bullet", "pymunk")
    )
    figure.text(
        0.5,
        0.005,
        f"mechval {__version__}; {versions}",
        ha="center",
        va="bottom",
        fontsize=7,
        color="0.4",
    )
    return compact_png(figure)


def label_steps(axis, dts) -> None:
    """Ticks at the steps used, labelled plainly (log axes crowd their own labels)."""
    axis.set_xticks(dts, [f"{dt:g}" for dt in dts])
    axis.xaxis.set_minor_formatter(NullFormatter())
    axis.set_xlabel("step h, s")


def figure_grid(width: float, height: float, columns: int = 1, rows: int = 1, top: float = 0.92):
    """A figure of ``rows`` × ``columns`` axes with fixed margins: constrained layout
    measures every label's extent and took most of the lesson's build time."""
    figure = MplFigure(figsize=(width, height))
    axes = figure.subplots(rows, columns, squeeze=False)
    figure.subplots_adjust(
        left=0.95 / width,
        right=1 - 0.2 / width,
        bottom=0.75 / height,
        top=top,
        wspace=0.25,
        hspace=0.35,
    )
    return figure, axes


def single_axes(width: float, height: float) -> tuple[MplFigure, object]:
    """A figure of one axes, laid out as :func:`figure_grid` lays them out."""
    figure, axes = figure_grid(width, height)
    return figure, axes[0][0]


def range_of(values: np.ndarray) -> float:
    return float(np.max(values) - np.min(values))


def upward_crossings(theta) -> np.ndarray:
    """The samples at which θ has just crossed 0 upwards (θ < 0 before, θ ≥ 0 there)."""
    return np.flatnonzero((theta[:-1] < 0) & (theta[1:] >= 0)) + 1


def swing_means(theta, values) -> np.ndarray:
    """Mean of ``values`` over each whole swing (between upward crossings of θ = 0)."""
    ups = upward_crossings(theta)
    return np.array([np.mean(values[a:b]) for a, b in zip(ups[:-1], ups[1:], strict=True)])


@dataclass(frozen=True)
class Part:
    """One part of the lesson: prose, a study, its figures and tables."""

    title: str
    """Heading."""
    text: tuple[str, ...]
    """Paragraphs for the student, before the figures."""
    study: Callable[[], object]
    """Computes the part's data from runs."""
    figures: tuple[tuple[str, Callable, Callable], ...]
    """(file name, draw, caption) per figure; draw and caption take the study."""
    tables: tuple[Callable, ...] = ()
    """Functions of the study returning a :class:`Table`."""
