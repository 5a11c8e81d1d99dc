"""The period against amplitude: each method's measured period from small swings to near the
top, against the exact 4K(k)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure as MplFigure
from matplotlib.ticker import NullFormatter

from mechval.engines.textbook import METHODS
from mechval.teach.common import (
    COLOURS,
    NAMES,
    Part,
    exact_period,
    figure_grid,
    textbook,
    whole_steps,
)


@dataclass(frozen=True)
class PeriodStudy:
    """Each method's period against the amplitude at one h, and the exact period."""

    h: float
    """Step, s."""
    amplitudes: np.ndarray
    """θ0, from rest, rad."""
    exact_periods: np.ndarray
    """4 K(k), s."""
    periods: dict[str, np.ndarray]
    """Measured period per method (crossings over whole periods of the run), s."""
    errors: dict[str, np.ndarray]
    """Signed relative error (measured − exact)/exact per method."""
    went_over: dict[str, np.ndarray]
    """Which runs gained enough energy to turn over the top (measured per turn)."""
    harmonic_error: float
    """Symplectic Euler's and Verlet's relative period error on the harmonic oscillator,
    h/arccos(1 − h²/2) − 1 ≈ −h²/24: their small-swing limit."""


def period_study(h=0.05, amplitudes=(0.1, 0.5, 1.0, 1.5, 2.0, 2.5, 2.8, 3.0, 3.1)) -> PeriodStudy:
    """Runs of 2.2 exact periods (two whole measured periods) per amplitude and method."""
    exact_periods = np.array([exact_period(theta0) for theta0 in amplitudes])
    periods, errors, went_over = {}, {}, {}
    for method in METHODS:
        measured, over = [], []
        for theta0, period in zip(amplitudes, exact_periods, strict=True):
            record = textbook(method, h, whole_steps(2.2 * period, h), theta0)
            measured.append(record.observables["period"].measured)
            # Past ±π it turns over: the period observable then measures the time per turn.
            over.append(bool(np.max(np.abs(record.trajectory["theta"])) >= math.pi))
        periods[method] = np.array(measured)
        errors[method] = periods[method] / exact_periods - 1
        went_over[method] = np.array(over)
    return PeriodStudy(
        h=h,
        amplitudes=np.array(amplitudes),
        exact_periods=exact_periods,
        periods=periods,
        errors=errors,
        went_over=went_over,
        harmonic_error=h / math.acos(1 - h * h / 2) - 1,
    )


def draw_periods(study: PeriodStudy) -> MplFigure:
    """Top: the exact period and the measured ones; bottom: the signed relative error on a
    symmetric log scale (linear within ±``linear`` of zero), so its sign changes show."""
    figure, axes = figure_grid(9, 8.5, rows=2)
    figure.subplots_adjust(bottom=1.3 / 8.5)  # room for the lower legend, below its axes
    top, bottom = axes[:, 0]
    fine = np.linspace(study.amplitudes[0], study.amplitudes[-1], 300)
    top.plot(fine, [exact_period(a) for a in fine], color="0.3", label="exact 4K(k), k = sin(θ0/2)")
    for method in METHODS:
        over = study.went_over[method]
        style = {"color": COLOURS[method], "linestyle": "none"}
        top.plot(
            study.amplitudes[~over],
            study.periods[method][~over],
            marker="o",
            markerfacecolor="none",
            label=NAMES[method],
            **style,
        )
        signed = study.errors[method]
        bottom.plot(
            study.amplitudes, signed, color=COLOURS[method], marker="o", label=NAMES[method]
        )
        if over.any():
            top.plot(
                study.amplitudes[over],
                study.periods[method][over],
                marker="x",
                label=f"{NAMES[method]}: went over the top (time per turn)",
                **style,
            )
            bottom.plot(study.amplitudes[over], signed[over], "kx", markersize=9)
    bottom.axhline(
        study.harmonic_error,
        color="0.5",
        linestyle=":",
        label=f"h/arccos(1 − h²/2) − 1 = {study.harmonic_error:.3g}",
    )
    bottom.axhline(0, color="black", linewidth=0.8)
    smallest = min(float(np.min(np.abs(e[e != 0]))) for e in study.errors.values())
    bottom.set_yscale("symlog", linthresh=smallest)
    decades = [10.0**k for k in range(math.ceil(math.log10(smallest)), 1, 2)]
    bottom.set_yticks([-d for d in decades[::-1]] + [0] + decades)
    bottom.yaxis.set_minor_formatter(NullFormatter())
    top.set_ylabel("period, s")
    top.set_title(f"period against amplitude, h = {study.h:g} s")
    bottom.set_ylabel("(T − T_exact) / T_exact")
    bottom.set_title(f"signed; linear within ±{smallest:.1g}, logarithmic outside", fontsize=9)
    bottom.set_xlabel("amplitude θ0, rad")
    top.legend(fontsize=7)
    bottom.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.2))
    for axis in (top, bottom):
        axis.grid(True, alpha=0.3)
    return figure


def _sign_changes(values: np.ndarray, amplitudes: np.ndarray) -> str:
    flips = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))
    return " and ".join(f"{amplitudes[i]:g}–{amplitudes[i + 1]:g}" for i in flips)


def periods_caption(study: PeriodStudy) -> str:
    """What to see in :func:`draw_periods`."""
    a = study.amplitudes
    se, vv, rk = (study.errors[m] for m in ("symplectic_euler", "velocity_verlet", "rk4"))
    ee_over = a[study.went_over["explicit_euler"]]
    over_text = (
        f"from θ0 = {ee_over.min():g} rad it gains enough energy within two swings to go "
        f"over the top (×: its time per turn is what is measured then)"
        if ee_over.size
        else "it never goes over the top here"
    )
    flips = {m: _sign_changes(study.errors[m], a) for m in METHODS}
    flip_text = "; ".join(
        f"{NAMES[m]}'s changes sign between θ0 = {where} rad (from "
        f"{'fast to slow' if study.errors[m][0] < 0 else 'slow to fast'})"
        for m, where in flips.items()
        if where and m != "explicit_euler"
    )
    return (
        f"The exact period grows from {study.exact_periods[0]:.4g} s at θ0 = {a[0]:g} rad to "
        f"{study.exact_periods[-1]:.4g} s at {a[-1]:g} rad and is infinite at π. At h = "
        f"{study.h:g} s, small swings: symplectic Euler's relative error {se[0]:+.3g} and "
        f"Verlet's {vv[0]:+.3g} are both close to the harmonic oscillator's "
        f"{study.harmonic_error:+.3g} (≈ −h²/24: both methods run fast); {flip_text}. RK4's "
        f"error, {abs(rk[0]):.2g} at θ0 = {a[0]:g}, is {abs(rk[-1]) / abs(rk[0]):.0f} times "
        f"larger at θ0 = {a[-1]:g}, where the bob lingers near the top. Explicit Euler is "
        f"far worse ({abs(study.errors['explicit_euler'][0]):.2g} already at θ0 = {a[0]:g}, "
        f"{abs(study.errors['explicit_euler'][0] / se[0]):.0f} times symplectic Euler's) and "
        f"{over_text}."
    )


PART = Part(
    "The period against amplitude",
    (
        "The exact period from rest at θ0 is 4K(k), k = sin(θ0/2) in these units: 2π for "
        "small swings, and infinite at θ0 = π. Each method's period is measured from its "
        "crossings of θ = 0 over two whole periods, at one h.",
    ),
    period_study,
    (("period_vs_amplitude.png", draw_periods, periods_caption),),
)
