"""The report's sections, each built from :class:`~mechval.report.data.ReportData` alone."""

from __future__ import annotations

import json
import math
import os
import platform
import sys
from collections.abc import Callable

from mechval.engines import ENGINES
from mechval.report import figures
from mechval.report.data import ReportData
from mechval.report.render import Section, Table
from mechval.report.suite import Case, OptionSet
from mechval.runner import OK, STATUSES, RunRecord
from mechval.scenarios import SCENARIOS, Comparison

NOT_AVAILABLE = "n/a"
"""Printed where an observable does not exist for a run; the note says why."""

NOMINAL_ORDERS = {
    ("textbook", "explicit_euler"): 1,
    ("textbook", "symplectic_euler"): 1,
    ("textbook", "velocity_verlet"): 2,
    ("textbook", "rk4"): 4,
    ("mujoco", "Euler"): 1,
    ("mujoco", "RK4"): 4,
}
"""Global order of the integrator as its textbook states it (the phase error's order)."""


def format_value(value: float | None) -> str:
    """A measured or reference value as the tables print it (10 significant digits)."""
    return NOT_AVAILABLE if value is None else f"{value:.10g}"


def format_error(value: float | None) -> str:
    """An absolute or relative error as the tables print it (3 decimals, exponent form)."""
    return NOT_AVAILABLE if value is None else f"{value:.3e}"


def unavailable_reason(observable: str, record: RunRecord) -> str:
    """Why ``observable`` is None in ``record``: the scenario's own note on it."""
    comparison = record.observables.get(observable)
    if comparison is not None and comparison.note:
        return comparison.note
    return "the engine gives no channel this observable needs"


def _relative_note(observable: str, comparison: Comparison) -> str:
    if comparison.rel_error is not None:
        return ""
    if observable == "phase":
        return "angle: absolute (wrapped) error only"
    if comparison.reference == 0:
        return "reference 0: measured is the error"
    return ""


def header_section(data: ReportData) -> Section:
    """What was run, when, with which engines and options, on which machine."""
    suite = data.suite
    scenario = SCENARIOS["pendulum"]
    counts = data.status_counts()
    started = data.started
    physics = suite.figure_case.params
    stored_time = sum(run.record.wall_time for run in data.runs)
    wall = (
        f"{data.wall_time:.1f} s wall clock"
        + (f" with {data.jobs} worker processes" if data.jobs else "")
        + f" (sum of the stored per-run times: {stored_time:.1f} s)"
        if data.wall_time is not None
        else f"sum of the stored per-run times: {stored_time:.1f} s"
    )
    amplitudes = ", ".join(f"{a:g}" for a in suite.amplitudes)
    items = (
        f"Scenario: {scenario.name} (version {_scenario_versions(data)}): {scenario.summary}; "
        f"l = {physics['length']:g} m, m = {physics['mass']:g} kg, g = {physics['g']:g} m/s².",
        f"Sweep {data.sweep!r}, started "
        + (started.strftime("%Y-%m-%d %H:%M:%S UTC") if started else "at an unknown time")
        + ".",
        f"Amplitude sweep at dt = {suite.amplitude_dt:g} s: θ0 = {amplitudes} rad from rest, "
        + ", ".join(case.label for case in suite.extra_cases)
        + ".",
        "dt sweep: dt = "
        + ", ".join(f"{dt:g}" for dt in suite.dts)
        + " s for "
        + " and ".join(case.label for case in suite.convergence_cases)
        + f" (the dt = {suite.amplitude_dt:g} s runs are the amplitude sweep's).",
        f"Every run simulates {suite.duration:g} s; trajectories are kept for "
        f"{suite.figure_case.label} at dt = {suite.amplitude_dt:g} s only.",
        f"{len(data.runs)} runs: "
        + ", ".join(f"{counts.get(status, 0)} {status}" for status in STATUSES)
        + ".",
        f"Suite time: {wall}.",
        f"Machine: {platform.platform()}, {platform.machine() or 'unknown CPU'}, "
        f"{os.cpu_count()} CPUs; Python {sys.version.split()[0]} "
        f"({platform.python_implementation()}).",
    )
    engines_table = Table(
        "Engines, their versions (as stored with the runs) and default profiles",
        ("engine", "version", "default profile", "option sets run"),
        tuple(
            (
                name,
                version,
                ENGINES[name].profile_doc,
                "; ".join(
                    s.label + (" (default)" if s.is_default else "")
                    for s in data.option_sets()
                    if s.engine == name
                ),
            )
            for name, version in data.versions().items()
        ),
    )
    inertia_rows = []
    for option_set in data.option_sets():
        ratios = sorted(
            {
                run.record.model_info["inertia_ratio"]
                for run in data.runs_of(option_set)
                if "inertia_ratio" in run.record.model_info
            }
        )
        ratio_text = ", ".join(f"{rho:.3g}" for rho in ratios) or NOT_AVAILABLE
        shift_text = ", ".join(f"{math.sqrt(1 + rho) - 1:.3e}" for rho in ratios) or NOT_AVAILABLE
        inertia_rows.append(
            (
                option_set.label,
                json.dumps(dict(option_set.options), sort_keys=True),
                "yes" if option_set.is_default else "no",
                str(len(data.runs_of(option_set))),
                ratio_text,
                shift_text,
            )
        )
    options_table = Table(
        "Option sets: options, runs, and the bob's inertia ratio ρ = I/(m l²) of each model",
        (
            "option set",
            "options",
            "default profile",
            "runs",
            "inertia ratio ρ",
            "period shift √(1+ρ) − 1",
        ),
        tuple(inertia_rows),
    )
    return Section(
        "What was run",
        (
            "One sweep of the simple pendulum (PHYSICS.md §6) through every engine and option "
            "set below; every number in this report is read back from the results store "
            f"({data.sweep!r}), with the engine version stored beside each run.",
            "Where a model's bob turns with the rod (MuJoCo's and Bullet's bodies), its own "
            "moment of inertia I makes it a compound pendulum of equivalent length l(1 + ρ), "
            "whose period is longer by the factor √(1 + ρ). The reference of every run already "
            "uses the model's own ρ exactly, so this shift is not counted as an error; the "
            "column shows how large it would be if it were ignored.",
        ),
        tables=(engines_table, options_table),
        items=items,
    )


def _scenario_versions(data: ReportData) -> str:
    versions = sorted({run.record.scenario_version for run in data.runs})
    return ", ".join(versions) or NOT_AVAILABLE


def observable_rows(data: ReportData, case: Case) -> list[tuple[str, ...]]:
    """Rows of the observable table of ``case`` at the amplitude sweep's dt."""
    scenario = SCENARIOS["pendulum"]
    rows = []
    for option_set in data.option_sets():
        run = data.run(option_set, case, data.suite.amplitude_dt)
        if run is None:
            rows.append((option_set.label, "not run", "—", "—", "—", "—", "—", ""))
            continue
        record = run.record
        if record.status != OK:
            where = (
                f" (diverged at t = {record.diverged_at:.6g} s)"
                if record.diverged_at is not None
                else ""
            )
            rows.append(
                (option_set.label, record.status, "—", "—", "—", "—", "—", record.message + where)
            )
            continue
        for spec in scenario.observables:
            comparison = record.observables.get(
                spec.name, Comparison.unavailable("not recorded for this run")
            )
            label = f"{spec.name} ({spec.unit})"
            if comparison.measured is None:
                reason = unavailable_reason(spec.name, record)
                rows.append((option_set.label, record.status, label, *[NOT_AVAILABLE] * 4, reason))
                continue
            rows.append(
                (
                    option_set.label,
                    record.status,
                    label,
                    format_value(comparison.measured),
                    format_value(comparison.reference),
                    format_error(comparison.abs_error),
                    format_error(comparison.rel_error),
                    "; ".join(
                        n for n in (comparison.note, _relative_note(spec.name, comparison)) if n
                    ),
                )
            )
    return rows


def observables_section(data: ReportData) -> Section:
    """Every observable per option set for the table cases, at the finest dt."""
    scenario = SCENARIOS["pendulum"]
    suite = data.suite
    tables = tuple(
        Table(
            f"{case.label}, dt = {suite.amplitude_dt:g} s, {suite.duration:g} s",
            (
                "option set",
                "status",
                "observable (unit)",
                "measured",
                "reference",
                "abs error",
                "rel error",
                "note",
            ),
            tuple(observable_rows(data, case)),
        )
        for case in suite.table_cases
    )
    return Section(
        "Observables per engine and option set",
        (
            "Each observable measured from the engine's trajectory beside the exact value from "
            "analytic/, with the absolute and relative error. Errors that are already "
            "differences (energy drift, tension error, constraint violation) have reference 0 "
            f"and no relative error. '{NOT_AVAILABLE}' marks an observable that does not exist "
            "for that run, with the reason; a run that did not end ok shows its status and "
            "message instead.",
        ),
        tables=tables,
        items=tuple(f"{spec.name} ({spec.unit}): {spec.doc}." for spec in scenario.observables),
    )


def period_section(data: ReportData) -> Section:
    """Period against amplitude, with the relative errors as a table."""
    suite = data.suite
    rows = []
    for option_set in data.option_sets():
        cells = [option_set.label]
        for theta0 in suite.amplitudes:
            run = data.run(option_set, Case(theta0), suite.amplitude_dt)
            ok = run is not None and run.record.status == OK
            period = run.record.observables.get("period") if ok else None
            cells.append(format_error(period.rel_error) if period else NOT_AVAILABLE)
        rows.append(tuple(cells))
    table = Table(
        f"Relative period error |T − T_exact|/T_exact at dt = {suite.amplitude_dt:g} s",
        ("option set", *(f"θ0 = {a:g}" for a in suite.amplitudes)),
        tuple(rows),
    )
    missing = [
        f"{option_set.label} at θ0 = {theta0:g}: {reason}"
        for option_set in data.option_sets()
        for theta0 in suite.amplitudes
        if (reason := _missing_period(data, option_set, Case(theta0))) is not None
    ]
    return Section(
        "Period against amplitude",
        (
            "The pendulum's period grows with amplitude, from 2π√(l/g) at small swings to "
            "infinity at θ0 = π (the separatrix), as 4√(l/g) K(sin²(θ0/2)). The top panel shows "
            "the exact curve with every option set's measured periods; at this scale they lie "
            "on it. The bottom panel shows what the top cannot: the relative error on a log "
            "axis, where each decade is a factor of ten. Larger amplitudes are harder: the "
            "motion lingers near the top, where the nonlinearity is strongest.",
        ),
        tables=(table,),
        figures=(figures.period_figure(data),),
        items=(
            *(f"No point: {line}." for line in missing),
            *(f"Note: {line}." for line in _period_notes(data)),
        ),
    )


def _period_notes(data: ReportData) -> list[str]:
    """The scenario's notes on measured periods of the amplitude sweep (a run that went
    over the top and was measured per turn, say), round-off floor remarks left out."""
    notes = []
    for option_set in data.option_sets():
        for theta0 in data.suite.amplitudes:
            run = data.run(option_set, Case(theta0), data.suite.amplitude_dt)
            period = run.record.observables.get("period") if run is not None else None
            if period is None or period.measured is None or not period.note:
                continue
            kept = [n for n in period.note.split("; ") if "round-off floor" not in n]
            if kept:
                notes.append(f"{option_set.label} at θ0 = {theta0:g}: {'; '.join(kept)}")
    return notes


def _missing_period(data: ReportData, option_set: OptionSet, case: Case) -> str | None:
    """Why the period figure has no point for ``option_set`` on ``case``; None if it has one."""
    run = data.run(option_set, case, data.suite.amplitude_dt)
    if run is None:
        return "not run"
    if run.record.status != OK:
        return f"{run.record.status}: {run.record.message}"
    period = run.record.observables.get("period")
    if period is None or period.measured is None:
        return unavailable_reason("period", run.record)
    return None


SATURATED = {"phase": 0.3, "period": 0.01}
"""Largest error (phase in rad, period relative) below which a fit is taken as asymptotic:
a phase error is wrapped to [0, π] and saturates; a period off by percents is not yet in
the range where the leading error term dominates."""


def _saturation_note(data: ReportData, option_set: OptionSet, case: Case, observable: str) -> str:
    """A warning where the errors of a fit are too large for its slope to be the order."""
    worst = 0.0
    for dt in data.suite.dts:
        run = data.run(option_set, case, dt)
        value = run.record.observables.get(observable) if run and run.record.status == OK else None
        if value is None:
            continue
        error = value.abs_error if observable == "phase" else value.rel_error
        if error is not None:
            worst = max(worst, error)
    if worst <= SATURATED[observable]:
        return ""
    if observable == "phase":
        return f"phase errors up to {worst:.2g} rad: wrapped and saturated, slope is not an order"
    return f"relative errors up to {worst:.2g}: not in the asymptotic range"


def convergence_section(data: ReportData) -> Section:
    """Error against dt, with fitted orders."""
    suite = data.suite
    rows = []
    for case in suite.convergence_cases:
        for option_set in data.option_sets():
            choice = next(iter(option_set.options.values()), None)
            nominal = NOMINAL_ORDERS.get((option_set.engine, choice))
            for observable in ("period", "phase"):
                fit = data.fit(option_set, case, observable)
                fitted = (
                    ("not fitted", "—", "< 3", "—")
                    if fit is None
                    else (
                        f"{fit.order:.2f}",
                        NOT_AVAILABLE if fit.order_stderr is None else f"{fit.order_stderr:.2f}",
                        str(fit.n_points),
                        f"{fit.dt_min:g} – {fit.dt_max:g}",
                    )
                )
                rows.append(
                    (
                        option_set.label,
                        case.label,
                        observable,
                        *fitted,
                        "—" if nominal is None else str(nominal),
                        _saturation_note(data, option_set, case, observable),
                    )
                )
    table = Table(
        "Fitted orders of convergence (slope of log error against log dt, from the store)",
        (
            "option set",
            "case",
            "observable",
            "fitted order",
            "stderr",
            "points",
            "dt range (s)",
            "nominal order",
            "note",
        ),
        tuple(rows),
    )
    return Section(
        "Error against time step",
        (
            "Halving dt divides the error of an order-p method by 2^p, so on log-log axes its "
            "errors fall on a line of slope p. The grey guides show slopes 1, 2 and 4. Orders "
            "are fitted by least squares over the points above the observable's round-off "
            "floor (dotted); below it the error is floating-point noise, not the method's, and "
            "those points are drawn hollow.",
            "Symplectic (semi-implicit) Euler, which MuJoCo's Euler and Bullet's multibody "
            "integrator also are for this undamped system, is conjugate to velocity Verlet by "
            "a half kick: its period, which conjugation does not change, converges at order 2, "
            "while its phase at a fixed time converges at order 1, the size of that half kick "
            "(h/2)θ̈(0). A run started at θ0 = 0, as the rotation is, has θ̈(0) = 0: the kick "
            "vanishes and its phase converges at order 2 as well. The nominal order "
            "column is the method's global order as its textbook states it (the phase's).",
            "A slope is an order only in the asymptotic range. Where the phase error is a "
            "sizeable fraction of a radian the wrapped error saturates, and the fitted slope "
            "(even a negative one) means nothing; the note column flags those fits.",
            *_coincidences(data),
        ),
        tables=(table,),
        figures=tuple(
            figures.convergence_figure(data, case, f"convergence_{i + 1}.png")
            for i, case in enumerate(suite.convergence_cases)
        ),
    )


AGREEMENT_DIGITS = 8
"""Digits to which two engines' periods and phases must agree to be called the same method
(MuJoCo's Euler and Bullet's multibody agree to 2e-10 even on the separatrix)."""


def _coincidences(data: ReportData) -> list[str]:
    """Sentences naming option sets of two engines whose results agree on every common run."""
    sets = data.option_sets()
    notes = []
    for i, first in enumerate(sets):
        for second in sets[i + 1 :]:
            if first.engine == second.engine:
                continue
            if _same_results(data, first, second):
                notes.append(
                    f"{first.label} and {second.label} give the same period and phase to "
                    f"{AGREEMENT_DIGITS} significant digits in every run: their lines coincide."
                )
    return notes


def _same_results(data: ReportData, first: OptionSet, second: OptionSet) -> bool:
    compared = 0
    for run in data.runs_of(first):
        spec = run.record.spec
        other = data.run(second, _case_of(spec.params), spec.dt)
        if other is None or run.record.status != OK or other.record.status != OK:
            continue
        for name in ("period", "phase"):
            a = run.record.observables.get(name)
            b = other.record.observables.get(name)
            if a is None or b is None or (a.measured is None) != (b.measured is None):
                return False
            if a.measured is not None and not math.isclose(
                a.measured,
                b.measured,
                rel_tol=10.0**-AGREEMENT_DIGITS,
                abs_tol=10.0**-AGREEMENT_DIGITS,
            ):
                return False
        compared += 1
    return compared > 0


def _case_of(params) -> Case:
    return Case(params["theta0"], params["omega0"])


def energy_section(data: ReportData) -> Section:
    """Energy error over time from the stored trajectories, and the drift per case."""
    return Section(
        "Energy over time",
        (
            "Total energy should be constant. Explicit Euler gains energy every step (the "
            "numerical orbit spirals outwards) and RK4 loses a little; symplectic methods "
            "(symplectic Euler, Verlet, MuJoCo's and Bullet's semi-implicit Euler) keep the "
            "error bounded and oscillating at the step's frequency, without drift. Because the "
            "errors span ten decades, each option set has its own panel and y scale; the bar "
            "chart compares their largest excursions on one log axis.",
        ),
        figures=(figures.energy_figure(data), figures.drift_figure(data)),
    )


def tension_section(data: ReportData) -> Section:
    """Rod tension of the engines that measure a constraint force."""
    figure = figures.tension_figure(data)
    missing = [s.label for s in data.option_sets() if not _has_tension(data, s)]
    text = [
        "The rod's tension is the constraint force that keeps the bob on its circle: "
        "T = m(l θ̇² + g cos θ) exactly. Comparing the engine's own constraint force with "
        "this formula evaluated at the engine's own state (θ, θ̇) tests the force solver "
        "independently of the trajectory's accumulated error, which the exact solution's "
        "tension over time (grey) also shows: the difference between the grey and dashed "
        "curves is the phase error, not the force error.",
    ]
    if missing:
        text.append(
            "No tension is shown for "
            + ", ".join(missing)
            + ": the textbook integrators integrate θ̈ = −(g/l) sin θ in generalised "
            "coordinates, where the rod and its force do not exist."
        )
    return Section(
        "Rod tension over time",
        tuple(text),
        figures=() if figure is None else (figure,),
    )


def _has_tension(data: ReportData, option_set: OptionSet) -> bool:
    run = data.run(option_set, data.suite.figure_case, data.suite.amplitude_dt)
    trajectory = data.trajectories.get(run.id) if run is not None else None
    return trajectory is not None and trajectory.has("tension")


def failures_section(data: ReportData) -> Section:
    """Runs that did not end ok, with their reasons."""
    failed = [run for run in data.runs if run.record.status != OK]
    if not failed:
        return Section(
            "Unsupported and failed runs",
            (f"None: all {len(data.runs)} runs ended ok.",),
        )
    rows = tuple(
        (
            OptionSet(run.record.spec.engine, run.record.spec.options).label,
            _case_of(run.record.spec.params).label,
            f"{run.record.spec.dt:g}",
            run.record.status,
            NOT_AVAILABLE if run.record.diverged_at is None else f"{run.record.diverged_at:.6g}",
            run.record.message,
        )
        for run in failed
    )
    return Section(
        "Unsupported and failed runs",
        (
            f"{len(failed)} of {len(data.runs)} runs did not end ok. A divergence is a result "
            "(explicit Euler with a large step gains energy until it blows up), not a harness "
            "failure; an unsupported run says why the engine cannot express the scenario.",
        ),
        tables=(
            Table(
                "Runs that did not end ok",
                ("option set", "case", "dt (s)", "status", "diverged at t (s)", "message"),
                rows,
            ),
        ),
    )


SECTIONS: tuple[Callable[[ReportData], Section], ...] = (
    header_section,
    observables_section,
    period_section,
    convergence_section,
    energy_section,
    tension_section,
    failures_section,
)
"""The report's sections, in order."""


def build_sections(data: ReportData) -> list[Section]:
    """Every section of the report of ``data``."""
    return [make(data) for make in SECTIONS]
