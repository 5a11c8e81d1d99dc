"""The report's sections, each built from :class:`~mechval.report.data.ReportData` alone.

Every section works for any scenario from its declarations (channels, observables
with their kinds and fit limits) and its report plan (cases, sweeps, time series);
nothing here knows a scenario by name. The longer sections read their facts into a plain
dataclass first (:func:`what_was_run`, :func:`fitted_orders`) and lay them out after
(:func:`draw_header`); :func:`build_sections` draws the sections the plan names
(:attr:`~mechval.scenarios.plan.ReportPlan.sections`).
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from datetime import datetime
from typing import Any

from mechval.engines import ENGINES
from mechval.report import figures, verdict_cells
from mechval.report.claims_section import claims_section
from mechval.report.data import ReportData, error_name
from mechval.report.diagnostics_section import diagnostics_section
from mechval.report.render import Cell, Section, Table
from mechval.report.suite import OptionSet
from mechval.runner import DIVERGED, OK, STATUSES, RunRecord
from mechval.scenarios import measure
from mechval.scenarios.base import Comparison, Kind, ObservableSpec
from mechval.scenarios.plan import Case, ReportPlan, Sweep
from mechval.store import ConvergenceFit, StoredRun
from mechval.verdicts import error_of

NOT_AVAILABLE = "n/a"
"""Printed where an observable does not exist for a run; the note says why."""

NOT_RUN = "not run"
"""Printed where the plan has no such run."""

NOMINAL_ORDERS = {
    ("textbook", "explicit_euler"): 1,
    ("textbook", "symplectic_euler"): 1,
    ("textbook", "velocity_verlet"): 2,
    ("textbook", "rk4"): 4,
    ("mujoco", "Euler"): 1,
    ("mujoco", "RK4"): 4,
}
"""Global order of the integrator as its textbook states it (of a state's error at a
fixed time)."""

AGREEMENT_DIGITS = 8
"""Digits to which two engines' results must agree in every run to be called the same
method (MuJoCo's Euler and Bullet's reduced coordinates agree to 2e-10 on the pendulum)."""

KIND_NOTES = {
    Kind.DEVIATION: "deviation: reference 0, measured is the error",
    Kind.ANGLE: "angle: absolute (wrapped) error only",
    Kind.FLAG: "flag: match or mismatch",
}
"""What the note column says of an observable of each kind without a relative error."""


def format_value(value: float | None) -> str:
    """A measured or reference value as the tables print it (10 significant digits)."""
    return NOT_AVAILABLE if value is None else f"{value:.10g}"


def format_error(value: float | None) -> str:
    """An absolute or relative error as the tables print it (3 decimals, exponent form)."""
    return NOT_AVAILABLE if value is None else f"{value:.3e}"


def format_flag(abs_error: float | None) -> str:
    """A flag's error as the tables print it."""
    if abs_error is None:
        return NOT_AVAILABLE
    return "match" if abs_error == 0 else "mismatch"


def error_cell(spec: ObservableSpec, comparison: Comparison | None) -> str:
    """The error an observable's kind reads (:func:`error_of`), formatted."""
    if spec.kind is Kind.FLAG:
        return format_flag(None if comparison is None else comparison.abs_error)
    return format_error(error_of(spec, comparison))


def unavailable_reason(observable: str, record: RunRecord) -> str:
    """Why ``observable`` is None in ``record``: the scenario's own note on it."""
    comparison = record.observables.get(observable)
    if comparison is not None and comparison.note:
        return comparison.note
    return "the engine gives no channel this observable needs"


def run_failure(record: RunRecord) -> str:
    """A run that did not end ok: its status, message and where it diverged."""
    where = (
        f" (diverged at t = {record.diverged_at:.6g} s)" if record.diverged_at is not None else ""
    )
    return f"{record.status}: {record.message}{where}"


def missing_reason(run: StoredRun | None, observable: str) -> str | None:
    """Why a run gives no value of ``observable``: not run, its failure, or the observable's
    note; None if it has one."""
    if run is None:
        return NOT_RUN
    if run.record.status != OK:
        return run_failure(run.record)
    comparison = run.record.observables.get(observable)
    if comparison is None or comparison.measured is None:
        return unavailable_reason(observable, run.record)
    return None


def cpu_model() -> str:
    """The CPU's model name (Linux's /proc/cpuinfo, macOS's sysctl), else what the platform
    module knows."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    if sys.platform == "darwin":
        found = subprocess.run(
            ["sysctl", "-n", "machdep.cpu.brand_string"], capture_output=True, text=True
        )
        if found.returncode == 0 and found.stdout.strip():
            return found.stdout.strip()
    return platform.processor() or "unknown CPU model"


def machine_text() -> str:
    """The machine and Python the report ran on."""
    return (
        f"{platform.platform()}, {platform.machine() or 'unknown CPU'}, {cpu_model()}, "
        f"{os.cpu_count()} CPUs; Python {sys.version.split()[0]} "
        f"({platform.python_implementation()})"
    )


def _overrides(params: Mapping[str, float]) -> str:
    return ", ".join(f"{name} = {value:g}" for name, value in params.items()) or "defaults"


@dataclass(frozen=True)
class EngineUse:
    """One engine of a page: its stored version, default profile and option sets run."""

    name: str
    version: str
    """As stored with the runs."""
    profile: str
    """What its default profile is (the engine's ``profile_doc``)."""
    option_sets: tuple[tuple[str, bool], ...]
    """(label, whether the default profile) of each option set of it with a stored run."""


@dataclass(frozen=True)
class OptionSetUse:
    """One option set of a page: its options, runs and what its built models reported."""

    label: str
    options: Mapping[str, Any]
    is_default: bool
    runs: int
    """Its stored runs."""
    model_info: tuple[tuple[float, ...], ...]
    """Per key of :attr:`WhatWasRun.info_keys`, the distinct values its runs' models
    reported (``model_info``), sorted; empty where none reported that key."""


@dataclass(frozen=True)
class CaseUse:
    """One case of the plan and where the page uses it."""

    label: str
    params: Mapping[str, float]
    """Its overrides of the scenario's defaults."""
    roles: tuple[str, ...]
    """Of "tables", "dt sweep", "figures over time"."""


@dataclass(frozen=True)
class WhatWasRun:
    """What a page's first section says was run: :func:`what_was_run`'s data, which
    :func:`draw_header` lays out."""

    scenario: str
    summary: str
    scenario_versions: tuple[str, ...]
    """The scenario versions stored with the runs; empty: no run."""
    sweep: str
    started: datetime | None
    """When the sweep started (its name's stamp); None: unknown."""
    plan: ReportPlan
    kept_cases: tuple[str, ...]
    """Labels of the cases whose trajectories are kept, each once."""
    runs: int
    """Stored runs of the scenario."""
    status_counts: Mapping[str, int]
    """Runs per status, every status of :data:`~mechval.runner.STATUSES` in its order."""
    run_time: float
    """Sum of the scenario's stored per-run times, s."""
    wall_time: float | None
    """The whole sweep's wall-clock seconds as the store says (None: unknown)."""
    jobs: int | None
    machine: str
    engines: tuple[EngineUse, ...]
    info_keys: tuple[str, ...]
    """Every ``model_info`` key any run reported, sorted."""
    option_sets: tuple[OptionSetUse, ...]
    cases: tuple[CaseUse, ...]
    """The table cases, then the dt sweep's, the figure case and the series' cases, each
    once."""
    params: tuple[Mapping[str, Any], ...]
    """The scenario's parameters (:meth:`ScenarioParams.describe`)."""


def what_was_run(data: ReportData) -> WhatWasRun:
    """The facts of the page's first section, read from ``data`` (and this machine)."""
    plan = data.plan
    counts = data.status_counts()
    kept = (plan.figure_case, *data.suite.series_cases())
    info_keys = tuple(sorted({key for run in data.runs for key in run.record.model_info}))
    return WhatWasRun(
        scenario=data.scenario.name,
        summary=data.scenario.summary,
        scenario_versions=tuple(sorted({run.record.scenario_version for run in data.runs})),
        sweep=data.sweep,
        started=data.started,
        plan=plan,
        kept_cases=tuple(dict.fromkeys(case.label for case in kept if case)),
        runs=len(data.runs),
        status_counts={status: counts.get(status, 0) for status in STATUSES},
        run_time=sum(run.record.wall_time for run in data.runs),
        wall_time=data.wall_time,
        jobs=data.jobs,
        machine=machine_text(),
        engines=tuple(
            EngineUse(
                name,
                version,
                ENGINES[name].profile_doc,
                tuple((s.label, s.is_default) for s in data.option_sets() if s.engine == name),
            )
            for name, version in data.versions().items()
        ),
        info_keys=info_keys,
        option_sets=tuple(_option_set_use(data, s, info_keys) for s in data.option_sets()),
        cases=_case_uses(data),
        params=tuple(data.scenario.params_type.describe()),
    )


def _option_set_use(
    data: ReportData, option_set: OptionSet, info_keys: tuple[str, ...]
) -> OptionSetUse:
    runs = data.runs_of(option_set)
    info = tuple(
        tuple(sorted({run.record.model_info[key] for run in runs if key in run.record.model_info}))
        for key in info_keys
    )
    return OptionSetUse(
        option_set.label, dict(option_set.options), option_set.is_default, len(runs), info
    )


def _case_uses(data: ReportData) -> tuple[CaseUse, ...]:
    plan = data.plan
    cases = list(plan.cases) + [c for c in plan.convergence_cases if c not in plan.cases]
    if plan.figure_case is not None and plan.figure_case not in cases:
        cases.append(plan.figure_case)
    series_cases = data.suite.series_cases()
    cases += [c for c in series_cases if c not in cases]
    return tuple(
        CaseUse(
            case.label,
            case.params,
            tuple(
                role
                for role, member in (
                    ("tables", case in plan.cases),
                    ("dt sweep", case in plan.convergence_cases),
                    ("figures over time", case == plan.figure_case or case in series_cases),
                )
                if member
            ),
        )
        for case in cases
    )


def header_section(data: ReportData) -> Section:
    """What was run: scenario, plan, engines and option sets, counts, machine, time."""
    return draw_header(what_was_run(data))


def draw_header(run: WhatWasRun) -> Section:
    """The page's first section, "What was run", from :func:`what_was_run`'s facts."""
    return Section(
        "What was run",
        (
            f"One sweep of the scenario {run.scenario} through every engine and option set "
            "below; every number in this report is read back from the results store "
            f"({run.sweep!r}), with the engine version stored beside each run.",
            *run.plan.notes,
        ),
        tables=_header_tables(run),
        items=_header_items(run),
    )


def _header_items(run: WhatWasRun) -> tuple[str, ...]:
    plan = run.plan
    versions = ", ".join(run.scenario_versions or (NOT_AVAILABLE,))
    started = run.started.strftime("%Y-%m-%d %H:%M:%S UTC") if run.started else None
    items = [
        f"Scenario: {run.scenario} (version {versions}): {run.summary}.",
        f"Sweep {run.sweep!r}, started {started or 'at an unknown time'}.",
        f"Table cases at dt = {plan.dt:g} s: " + "; ".join(c.label for c in plan.cases) + ".",
        *(
            f"Sweep '{sweep.title}': {sweep.observable} against {sweep.param} = "
            + ", ".join(f"{v:g}" for v in sweep.values)
            + f" at dt = {plan.dt:g} s."
            for sweep in plan.sweeps
        ),
    ]
    if plan.dts:
        items.append(
            "dt sweep: dt = "
            + ", ".join(f"{dt:g}" for dt in plan.dts)
            + " s for "
            + "; ".join(case.label for case in plan.convergence_cases)
            + "."
        )
    kept = (
        f"trajectories are kept for {'; '.join(run.kept_cases)} at dt = {plan.dt:g} s only"
        if run.kept_cases
        else "no trajectory is kept"
    )
    counts = ", ".join(f"{count} {status}" for status, count in run.status_counts.items())
    items += [
        f"Every run simulates {plan.duration:g} s; {kept}.",
        f"{run.runs} runs: {counts}.",
        f"Time: {_wall_text(run)}.",
        f"Machine: {run.machine}.",
    ]
    return tuple(items)


def _wall_text(run: WhatWasRun) -> str:
    if run.wall_time is None:
        return f"sum of this scenario's stored per-run times: {run.run_time:.1f} s"
    workers = f" with {run.jobs} worker processes" if run.jobs else ""
    return (
        f"the whole report's sweep took {run.wall_time:.1f} s wall clock{workers}; the sum "
        f"of this scenario's stored per-run times is {run.run_time:.1f} s"
    )


def _header_tables(run: WhatWasRun) -> tuple[Table, ...]:
    engines = Table(
        "Engines, their versions (as stored with the runs) and default profiles",
        ("engine", "version", "default profile", "option sets run"),
        tuple(
            (
                engine.name,
                engine.version,
                engine.profile,
                "; ".join(
                    label + (" (default)" if default else "")
                    for label, default in engine.option_sets
                ),
            )
            for engine in run.engines
        ),
    )
    options = Table(
        "Option sets: options, runs, and the facts each built model reports (model_info)",
        ("option set", "options", "default profile", "runs", *run.info_keys),
        tuple(
            (
                use.label,
                json.dumps(dict(use.options), sort_keys=True),
                "yes" if use.is_default else "no",
                str(use.runs),
                *(
                    ", ".join(f"{v:.3g}" for v in values) or NOT_AVAILABLE
                    for values in use.model_info
                ),
            )
            for use in run.option_sets
        ),
    )
    cases = Table(
        "Cases and their parameters (overrides of the defaults below)",
        ("case", "parameters", "in"),
        tuple((case.label, _overrides(case.params), ", ".join(case.roles)) for case in run.cases),
    )
    params = Table(
        "Parameters of the scenario: defaults, units, meaning",
        ("parameter", "default", "unit", "meaning"),
        tuple((p["name"], f"{p['default']:g}", p["unit"], p["doc"]) for p in run.params),
    )
    return (engines, options, cases, params)


OBSERVABLE_HEADERS = (
    "option set",
    "status",
    "observable (unit)",
    "measured",
    "reference",
    "abs error",
    "rel error",
    "verdict",
    "band",
    "note",
)
"""Columns of an observable table: the verdict and band beside the errors they judge, the
note (free text, wrapped) last so that a long one does not push them off the page."""


def observable_cells(spec: ObservableSpec, comparison: Comparison) -> tuple[str, ...]:
    """measured, reference, abs error, rel error, note of one observable, as its kind reads:
    a flag's error is match or mismatch; an observable without a relative error says why."""
    if spec.kind is Kind.FLAG:
        abs_error = format_flag(comparison.abs_error)
    else:
        abs_error = format_error(comparison.abs_error)
    notes = [comparison.note] if comparison.note else []
    if comparison.rel_error is None:
        if spec.kind in KIND_NOTES:
            notes.append(KIND_NOTES[spec.kind])
        elif comparison.reference == 0:
            notes.append("reference 0: no relative error")
    return (
        format_value(comparison.measured),
        format_value(comparison.reference),
        abs_error,
        format_error(comparison.rel_error),
        "; ".join(notes),
    )


def observable_rows(data: ReportData, case: Case) -> list[tuple[str | Cell, ...]]:
    """Rows of the observable table of ``case`` at the plan's dt, each with its verdict and
    band; an option set's first row carries the anchor the index links to."""
    rows = []
    blank = ("—",) * 5
    case_index = data.plan.cases.index(case)
    for option_set in data.option_sets():
        anchored = Cell(option_set.label, anchor=verdict_cells.row_anchor(case_index, option_set))
        run = data.run(option_set, case.params, data.plan.dt)
        if run is None:
            rows.append((anchored, NOT_RUN, *blank, "—", "—", ""))
            continue
        record = run.record
        if record.status != OK:
            judged = verdict_cells.status_verdict_cells(
                list(data.verdicts.of_run(run, data.scenario.observable_names).values())
            )
            rows.append((anchored, record.status, *blank, *judged, run_failure(record)))
            continue
        for spec in data.scenario.observables:
            comparison = record.observables.get(
                spec.name, Comparison.unavailable("not recorded for this run")
            )
            label = f"{spec.name} ({spec.unit})"
            first = anchored if spec is data.scenario.observables[0] else option_set.label
            judged = verdict_cells.observable_verdict_cells(data.verdicts.of(run, spec.name))
            if comparison.measured is None:
                reason = unavailable_reason(spec.name, record)
                rows.append((first, record.status, label, *[NOT_AVAILABLE] * 4, *judged, reason))
                continue
            *errors, note = observable_cells(spec, comparison)
            rows.append((first, record.status, label, *errors, *judged, note))
    return rows


def observables_section(data: ReportData) -> Section:
    """Every observable per option set for the table cases, at the plan's dt."""
    plan = data.plan
    tables = tuple(
        Table(
            f"{case.label}, dt = {plan.dt:g} s, {plan.duration:g} s",
            OBSERVABLE_HEADERS,
            tuple(observable_rows(data, case)),
        )
        for case in plan.cases
    )
    return Section(
        "Observables per engine and option set",
        (
            "Each observable measured from the engine's trajectory beside the exact value "
            "from analytic/, with the absolute and relative error. A deviation (an error "
            "already, such as a largest drift) has reference 0 and no relative error; an "
            "angle's error is wrapped to [0, π]; a flag matches or does not. "
            f"'{NOT_AVAILABLE}' marks an observable that does not exist for that run, with the "
            "reason; a run that did not end ok (unsupported, diverged, error) shows its "
            "status and its reason instead.",
            *coincidences(data),
        ),
        tables=tables,
        items=tuple(
            f"{spec.name} ({spec.unit}, {spec.kind.value}): {spec.doc}."
            for spec in data.scenario.observables
        ),
    )


def coincidences(data: ReportData) -> list[str]:
    """Sentences naming option sets of different engines whose relative and angle
    observables agree to :data:`AGREEMENT_DIGITS` digits in every common run, one sentence
    per group of option sets that agree with each other."""
    compared = [s.name for s in data.scenario.observables if s.kind in (Kind.RELATIVE, Kind.ANGLE)]
    if not compared:
        return []
    groups: list[list[OptionSet]] = []
    for option_set in data.option_sets():
        group = next(
            (
                g
                for g in groups
                if all(
                    member.engine != option_set.engine
                    and _same_results(data, member, option_set, compared)
                    for member in g
                )
            ),
            None,
        )
        if group is None:
            groups.append([option_set])
        else:
            group.append(option_set)
    return [
        f"{', '.join(s.label for s in group[:-1])} and {group[-1].label} give the same "
        f"{', '.join(compared)} to {AGREEMENT_DIGITS} significant digits in every run: their "
        "points and lines coincide in every figure."
        for group in groups
        if len(group) > 1
    ]


def _same_results(
    data: ReportData, first: OptionSet, second: OptionSet, observables: list[str]
) -> bool:
    compared = 0
    tolerance = 10.0**-AGREEMENT_DIGITS
    for run in data.runs_of(first):
        spec = run.record.spec
        other = data.run(second, spec.params, spec.dt)
        if other is None or run.record.status != OK or other.record.status != OK:
            continue
        for name in observables:
            a = run.record.observables.get(name)
            b = other.record.observables.get(name)
            if a is None or b is None or (a.measured is None) != (b.measured is None):
                return False
            if a.measured is not None and not math.isclose(
                a.measured, b.measured, rel_tol=tolerance, abs_tol=tolerance
            ):
                return False
        compared += 1
    return compared > 0


def sweep_section(
    data: ReportData, sweep: Sweep, filename: str, companion: tuple[ReportData, Sweep] | None
) -> Section:
    """One observable against one parameter: the figure and a table of errors, with the
    reason for every missing point."""
    spec = data.scenario.observable(sweep.observable)
    rows, missing, notes = _sweep_rows(data, sweep)
    table = Table(
        f"{spec.name}: {error_name(spec)} at dt = {data.plan.dt:g} s",
        ("option set", *(f"{sweep.param} = {v:g}" for v in sweep.values), "why missing"),
        tuple(rows),
    )
    tables = (table, peak_table(data, sweep)) if sweep.peak else (table,)
    text = [
        sweep.caption,
        "In the HTML each error is coloured by its verdict against its band (green pass, red "
        "fail, grey no band); hovering it shows the band and its reason.",
    ]
    if companion is not None:
        text.append(
            f"The same observable of scenario {companion[0].scenario.name} against "
            f"{companion[1].param} is drawn on the same axes for contrast (crosses, grey "
            "dashed exact curve); its own page has its table."
        )
    return Section(
        sweep.title,
        tuple(text),
        tables=tables,
        figures=(figures.sweep_figure(data, sweep, filename, companion),),
        items=(
            *(f"No point: {line}." for line in missing),
            *(f"Note: {line}." for line in notes),
        ),
    )


def _sweep_rows(data: ReportData, sweep: Sweep) -> tuple[list[tuple], list[str], list[str]]:
    """(rows of a sweep's error table, its missing points, its measurements' notes): per
    option set, each value's error coloured by its verdict, or the run's status."""
    spec = data.scenario.observable(sweep.observable)
    rows, missing, notes = [], [], []
    for option_set in data.suite.sweep_option_sets(sweep):
        cells = [option_set.label]
        reasons = {}
        for value in sweep.values:
            run = data.run(option_set, data.suite.sweep_overrides(sweep, value), data.plan.dt)
            reason = missing_reason(run, sweep.observable)
            if reason is None:
                comparison = run.record.observables[sweep.observable]
                judged = data.verdicts.of(run, spec.name)
                cells.append(verdict_cells.coloured(judged, error_cell(spec, comparison)))
                if comparison.note:
                    notes.append(
                        f"{option_set.label} at {sweep.param} = {value:g}: {comparison.note}"
                    )
                continue
            cells.append(
                run.record.status if run is not None and run.record.status != OK else NOT_AVAILABLE
            )
            reasons[value] = reason
        why = ""
        if reasons:
            distinct = set(reasons.values())
            why = (
                distinct.pop()
                if len(distinct) == 1 and len(reasons) == len(sweep.values)
                else "; ".join(f"{sweep.param} = {v:g}: {r}" for v, r in reasons.items())
            )
            missing += [
                f"{option_set.label} at {sweep.param} = {v:g}: {r}" for v, r in reasons.items()
            ]
        rows.append((*cells, why))
    return rows, missing, notes


def peak_table(data: ReportData, sweep: Sweep) -> Table:
    """Per option set, the peak of its measured points against the exact curve's, with the
    errors of both coordinates and the bias the sweep's spacing alone gives.

    The measured peak is the vertex of the parabola through the option set's highest point
    and its two neighbours in the param (:func:`~mechval.scenarios.measure.sample_peak`);
    the exact peak is the largest value of ``sweep.exact`` on its fine grid, refined
    (:func:`~mechval.report.figures.exact_peak`). The same vertex through the exact values
    at the option set's own points is the sampling bias: the part of the error that denser
    points would remove, not the engine's.
    """
    spec = data.scenario.observable(sweep.observable)
    exact = figures.exact_peak(data, sweep) if sweep.exact is not None else None
    rows = [
        _peak_row(data, sweep, option_set, exact)
        for option_set in data.suite.sweep_option_sets(sweep)
    ]
    unit = next(p["unit"] for p in data.scenario.params_type.describe() if p["name"] == sweep.param)
    return Table(
        f"Peak of {spec.name} against {sweep.param}: the vertex of the parabola through each "
        "option set's highest point and its two neighbours, against the exact curve's "
        "largest value (fine grid, refined by a bounded Brent search); sampling bias: the "
        "same vertex through the exact values at the same points, absolute",
        (
            "option set",
            f"{sweep.param} at peak ({unit})",
            "exact",
            "abs error",
            "rel error",
            f"peak {spec.name} ({spec.unit})",
            "exact",
            "abs error",
            "rel error",
            "sampling bias",
            "why missing",
        ),
        tuple(rows),
    )


def _peak_row(
    data: ReportData, sweep: Sweep, option_set: OptionSet, exact: tuple[float, float] | None
) -> tuple[str, ...]:
    """One option set's row of :func:`peak_table`: its peak against the exact one's."""
    spec = data.scenario.observable(sweep.observable)
    xs, measured, _, _ = figures.sweep_points(data, sweep, option_set)
    found = measure.sample_peak(xs, measured) if len(xs) >= 3 else None
    if found is None or exact is None:
        why = (
            "no exact curve, or its largest value is at an end of the range"
            if exact is None
            else "no peak inside the measured points (fewer than three, or the largest at an end)"
        )
        cells = [format_value(found[0]) if found else NOT_AVAILABLE] + [NOT_AVAILABLE] * 3
        cells += [format_value(found[1]) if found else NOT_AVAILABLE] + [NOT_AVAILABLE] * 3
        return (option_set.label, *cells, NOT_AVAILABLE, why)
    cells = []
    for got, want in zip(found, exact, strict=True):
        error = abs(got - want)
        relative = error / abs(want) if want != 0 else None
        cells += [format_value(got), format_value(want), format_error(error)]
        cells.append(format_error(relative))
    biased = measure.sample_peak(xs, [figures.exact_at(data, sweep, x) for x in xs])
    bias = (
        NOT_AVAILABLE
        if biased is None
        else f"{format_error(abs(biased[0] - exact[0]))} in {sweep.param}, "
        f"{format_error(abs(biased[1] - exact[1]))} in {spec.name}"
    )
    return (option_set.label, *cells, bias, "")


def _saturation_note(
    data: ReportData, option_set: OptionSet, case: Case, spec: ObservableSpec
) -> str:
    """A warning where the errors of a fit exceed the observable's ``saturation``: out of
    the asymptotic range, the slope is not an order."""
    if spec.saturation is None:
        return ""
    errors = [
        error
        for dt in data.plan.dts
        if (run := data.run(option_set, case.params, dt)) is not None
        and run.record.status == OK
        and (error := error_of(spec, run.record.observables.get(spec.name))) is not None
    ]
    worst = max(errors, default=0.0)
    if worst <= spec.saturation:
        return ""
    return (
        f"{error_name(spec)} up to {worst:.2g} (above {spec.saturation:g}): not in the "
        "asymptotic range, the slope is not an order"
    )


ORDER_MISMATCH = 0.5
"""How far a fitted order may lie from the method's nominal order before the table flags
it (beyond its stderr): a slope that far off is not the method's asymptotic order."""


def _order_note(order: float, stderr: float | None, nominal: int) -> str:
    """A flag where a fitted order is off its method's nominal one by more than
    :data:`ORDER_MISMATCH` (and its stderr): "" otherwise."""
    off = abs(order - nominal) - (stderr or 0.0)
    if off <= ORDER_MISMATCH:
        return ""
    if order < nominal:
        return (
            f"fitted order {order:.2f} is below the nominal {nominal} by more than "
            f"{ORDER_MISMATCH:g}: these errors are not the integrator's alone (a constraint's, "
            "a contact's, an estimator's), or not yet asymptotic"
        )
    return (
        f"fitted order {order:.2f} is above the nominal {nominal} by more than "
        f"{ORDER_MISMATCH:g}: this observable converges faster than the state (as a "
        "symplectic method's period does), or the fit is not asymptotic"
    )


@dataclass(frozen=True)
class FittedOrder:
    """One row of the fitted-orders table (:func:`fitted_orders`): an option set's stored
    fit of one observable in one dt-swept case."""

    option_set: str
    case: str
    observable: str
    fit: ConvergenceFit | None
    """The stored fit; None: fewer than three points in range."""
    nominal: int | None
    """The method's textbook order (:data:`NOMINAL_ORDERS`); None: not known."""
    notes: tuple[str, ...]
    """What the note column flags: saturation, an order far off the nominal, or (no fit)
    the runs that failed."""


def fitted_orders(data: ReportData) -> list[FittedOrder] | None:
    """Every option set's fits of every fitted observable in the dt-swept cases; None if
    the plan has no dt sweep or no observable with a convergence floor."""
    plan = data.plan
    fitted = [spec for spec in data.scenario.observables if spec.fitted]
    if not plan.dts or not plan.convergence_cases or not fitted:
        return None
    rows = []
    for case in plan.convergence_cases:
        for option_set in data.option_sets():
            choice = next(iter(option_set.options.values()), None)
            nominal = NOMINAL_ORDERS.get((option_set.engine, choice))
            failed = [
                run.record
                for dt in plan.dts
                if (run := data.run(option_set, case.params, dt)) is not None
                and run.record.status != OK
            ]
            for spec in fitted:
                fit = data.fit(option_set, case.params, spec.name)
                notes = [_saturation_note(data, option_set, case, spec)]
                if fit is not None and nominal is not None:
                    notes.append(_order_note(fit.order, fit.order_stderr, nominal))
                if fit is None and failed:
                    notes.append(
                        "; ".join(sorted({f"dt = {r.spec.dt:g}: {run_failure(r)}" for r in failed}))
                    )
                found = tuple(n for n in notes if n)
                rows.append(
                    FittedOrder(option_set.label, case.label, spec.name, fit, nominal, found)
                )
    return rows


def _fitted_order_row(row: FittedOrder) -> tuple[str, ...]:
    fit = row.fit
    fitted_cells = (
        ("not fitted", "—", "< 3", "—")
        if fit is None
        else (
            f"{fit.order:.2f}",
            NOT_AVAILABLE if fit.order_stderr is None else f"{fit.order_stderr:.2f}",
            str(fit.n_points),
            f"{fit.dt_min:g} – {fit.dt_max:g}",
        )
    )
    nominal = "—" if row.nominal is None else str(row.nominal)
    return (row.option_set, row.case, row.observable, *fitted_cells, nominal, "; ".join(row.notes))


def convergence_section(data: ReportData) -> Section | None:
    """Error against dt, with the stored fitted orders, of every observable with a
    convergence floor; None if the plan has no dt sweep or no such observable."""
    rows = fitted_orders(data)
    if rows is None:
        return None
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
        tuple(_fitted_order_row(row) for row in rows),
    )
    return Section(
        "Error against time step",
        (
            "Halving dt divides the error of an order-p method by 2^p, so on log-log axes its "
            "errors fall on a line of slope p. The grey guides show slopes 1, 2 and 4. Orders "
            "are fitted by least squares over the points above the observable's round-off "
            "floor (dotted) and below its ceiling; below the floor the error is "
            "floating-point noise, not the method's, and those points are drawn hollow.",
            "The nominal order column is the method's global order as its textbook states "
            "it. A slope is an order only in the asymptotic range: where the errors exceed "
            "the observable's saturation limit the note column flags the fit, and it flags a "
            f"fitted order more than {ORDER_MISMATCH:g} (beyond its stderr) off the nominal "
            "one.",
        ),
        tables=(table,),
        figures=tuple(
            figures.convergence_figure(data, case, f"convergence_{i + 1}.png")
            for i, case in enumerate(data.plan.convergence_cases)
        ),
    )


COST_LEVELS = 8
"""Most error levels the cheapest-run table lists, plus the smallest (beyond that many
decades, every second or third)."""


def error_levels(points: list[figures.CostPoint]) -> list[float]:
    """Powers of ten from the one at or above the largest error of ``points`` down to the one
    at or above the smallest (at most :data:`COST_LEVELS`, the smallest kept), for the
    cheapest-run table: every level is reached by some run."""
    errors = [max(p.error, figures.SMALLEST_ERROR) for p in points]
    top = math.ceil(math.log10(max(errors)))
    bottom = math.ceil(math.log10(min(errors)))
    exponents = range(top, bottom - 1, -1)
    step = max(1, math.ceil(len(exponents) / COST_LEVELS))
    chosen = list(exponents[::step])
    if chosen[-1] != bottom:
        chosen.append(bottom)
    return [10.0**e for e in chosen]


TEXTBOOK = figures.TEXTBOOK


def _cheapest_cells(best, *, none: str = "no run reaches it") -> tuple[str, str, str, str]:
    """A cost table's cells for the cheapest run of an error level, or ``none``."""
    if best is None:
        return (none, "—", "—", "—")
    return (best.option_set.label, f"{best.dt:g}", f"{best.cost:.3g}", format_error(best.error))


def cheapest_table(spec: ObservableSpec, case: Case, points) -> Table:
    """Per error level of ``points`` (one observable's cost points in ``case``), the
    cheapest run that reaches it, of every option set and of the engines alone."""
    # The engines alone: a textbook integrator is no setting an engine's user can choose.
    engine_points = [p for p in points if p.option_set.engine != TEXTBOOK]
    rows = []
    for level in error_levels(points):
        rows.append(
            (
                f"{level:.0e}",
                *_cheapest_cells(figures.cheapest_within(points, level)),
                *_cheapest_cells(
                    figures.cheapest_within(engine_points, level),
                    none="no engine setting reaches it",
                ),
            )
        )
    return Table(
        f"{spec.name}: the cheapest run with {error_name(spec)} at most each level, "
        f"of every option set and of the engines alone, {case.label}",
        (
            f"{error_name(spec)} at most",
            "cheapest option set",
            "dt (s)",
            "wall s per simulated s",
            "its error",
            "cheapest engine setting",
            "dt (s)",
            "wall s per simulated s",
            "its error",
        ),
        tuple(rows),
    )


def cost_section(data: ReportData) -> Section | None:
    """Error against cost per headline observable (:func:`~figures.cost_panels`), its
    Pareto frontier, and per error level the cheapest run that reaches it; None if no
    case of the plan gives a point."""
    plot = figures.cost_plot(data)
    figure = figures.draw_cost(plot, "cost_vs_error.png")
    if figure is None:
        return None
    panels = [(panel.spec, panel.case, panel.points) for panel in plot.panels]
    tables = [cheapest_table(spec, case, points) for spec, case, points in panels]
    timed = sum(point.cost * data.plan.duration for _, _, points in panels for point in points)
    workers = f"{data.jobs} worker processes" if data.jobs else "an unknown number of processes"
    return Section(
        "Cost against accuracy",
        (
            "Which engine and settings are cheapest at the accuracy you need: every option "
            "set's runs of one case at each time step (the first case swept in dt that "
            "measures the observable), their error against their cost, with the frontier of "
            "runs that nothing beats in both. The tables give the cheapest run of every option "
            "set and, apart, of the engines' settings alone (a textbook integrator is not a "
            "setting an engine's user can choose), and say where no engine setting reaches "
            "an error level. Cost is the stored wall-clock time of the run "
            "(building the model and stepping it, measured in this sweep) per simulated "
            "second. The runs shared the machine with the rest of the sweep "
            f"({workers}): close costs may change places from one report to the next.",
            "An error at the round-off floor is an upper bound only: there every run is "
            "equally accurate and the cheapest wins.",
        ),
        tables=tuple(tables),
        figures=(figure,),
        items=(
            f"Machine: {machine_text()}.",
            f"Stored wall-clock time of the runs drawn: {timed:.2f} s.",
        ),
    )


def energy_section(data: ReportData) -> Section | None:
    """Energy error over time of the figure case, and its largest excursion per option set."""
    plan = data.plan
    if plan.figure_case is None:
        return None
    if not plan.energy_figure:
        return Section(
            "Energy over time",
            (
                f"Left out for the figure case, {plan.figure_case.label}: "
                f"{plan.energy_note or 'the plan draws no energy figure'}. Its energy "
                "falls physically, and without the exact E(t) the fall is not an error: "
                "drawn as (E − E0)/E_s it would read as one.",
            ),
        )
    shown = [
        figure for figure in (figures.energy_figure(data), figures.drift_figure(data)) if figure
    ]
    missing = [
        f"{option_set.label}: {reason}"
        for option_set in data.option_sets()
        if data.trajectory(option_set, plan.figure_case.params, plan.dt) is None
        and (reason := _no_trajectory(data, option_set)) is not None
    ]
    return Section(
        "Energy over time",
        (
            (
                "The energy error (E − E_exact(t))/E_s along the figure case, "
                f"{plan.figure_case.label}: the motion is driven or damped, so its energy "
                "changes physically; E_exact(t) is the exact solution's energy, and what is "
                "left is the engine's error (E_s the scenario's energy scale)."
                if plan.energy_exact is not None
                else "Total energy (in units of the scenario's energy scale E_s) along the "
                f"figure case, {plan.figure_case.label}, which conserves it. Explicit Euler "
                "gains energy every step and RK4 loses a little; symplectic methods keep the "
                "error bounded and oscillating without drift."
            ),
            "Because the errors span many decades, each option set has its own panel and y "
            "scale; the bar chart compares their largest excursions on one log axis.",
        ),
        figures=tuple(shown),
        items=tuple(f"No trajectory: {line}." for line in missing),
    )


def _no_trajectory(data: ReportData, option_set: OptionSet, case: Case | None = None) -> str | None:
    case = data.plan.figure_case if case is None else case
    run = data.run(option_set, case.params, data.plan.dt)
    if run is None:
        return NOT_RUN
    if run.record.status not in (OK, DIVERGED):
        return run_failure(run.record)
    return "no trajectory stored"


def time_series_sections(data: ReportData) -> list[Section]:
    """One section per time series of the plan: of its own cases, one panel each, or of
    the figure case (a series without cases and a plan without figure case draw nothing)."""
    plan = data.plan
    sections = []
    for i, series in enumerate(plan.time_series):
        if not series.cases and plan.figure_case is None:
            continue
        filename = _unique(
            f"{series.channel}_vs_time.png", i, [s.channel for s in plan.time_series]
        )
        if series.cases:
            figure = figures.case_series_figure(data, series, filename)
        else:
            figure = figures.time_series_figure(data, series, filename)
        missing = []
        for case in series.cases or (plan.figure_case,):
            where = f", {case.label}" if series.cases else ""
            for option_set in data.option_sets():
                stored = data.trajectory(option_set, case.params, plan.dt)
                if stored is None:
                    reason = _no_trajectory(data, option_set, case)
                    missing.append(f"{option_set.label}{where}: {reason}")
                elif not stored[1].has(series.channel):
                    channel = data.scenario.channel(series.channel)
                    absent = channel.absent or f"no {series.channel} channel"
                    missing.append(f"{option_set.label}{where}: {absent}")
        sections.append(
            Section(
                series.title,
                (series.caption,),
                figures=() if figure is None else (figure,),
                items=tuple(f"Not shown: {line}." for line in missing),
            )
        )
    return sections


def _unique(filename: str, index: int, names: list[str]) -> str:
    """``filename``, numbered where two figures of one kind would share it."""
    if len(set(names)) == len(names):
        return filename
    stem, dot, ext = filename.rpartition(".")
    return f"{stem}_{index + 1}{dot}{ext}"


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
            OptionSet.of(run.record.spec).label,
            data.suite.label_of(run.record.spec.params),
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


@dataclass(frozen=True)
class Companions:
    """Other scenarios of the same report, for the sweeps that draw a companion."""

    data: Mapping[str, ReportData]
    """Scenario name → its data, for every scenario in the report."""

    def of(self, sweep: Sweep) -> tuple[ReportData, Sweep] | None:
        """The companion's data and same-observable sweep of ``sweep``, if in the report."""
        if sweep.companion is None:
            return None
        name, param = sweep.companion
        other = self.data.get(name)
        if other is None:
            return None
        match = next(
            (s for s in other.plan.sweeps if s.observable == sweep.observable and s.param == param),
            None,
        )
        return None if match is None else (other, match)


def build_sections(data: ReportData, companions: Companions | None = None) -> list[Section]:
    """Every section of one scenario's page, in order: those the plan draws
    (:attr:`ReportPlan.sections`, every one where None)."""
    companions = companions or Companions({})
    drawn = data.plan.sections
    sections: list[Section | None] = []
    for name, build in SECTION_BUILDERS.items():
        if drawn is None or name in drawn:
            sections += build(data, companions)
    return [section for section in sections if section is not None]


def sweep_sections(data: ReportData, companions: Companions) -> list[Section]:
    """One section per sweep of the plan, each figure's file named after its sweep."""
    sweeps = data.plan.sweeps
    names = [f"{s.observable}_vs_{s.param}.png" for s in sweeps]
    return [
        sweep_section(data, sweep, _unique(names[i], i, names), companions.of(sweep))
        for i, sweep in enumerate(sweeps)
    ]


SECTION_BUILDERS: dict[str, Callable[[ReportData, Companions], list[Section | None]]] = {
    "header": lambda data, _: [header_section(data)],
    "observables": lambda data, _: [observables_section(data)],
    "bands": lambda data, _: [verdict_cells.bands_section(data)],
    "claims": lambda data, _: [claims_section(data)],
    "diagnostics": lambda data, _: [diagnostics_section(data)],
    "sweeps": sweep_sections,
    "convergence": lambda data, _: [convergence_section(data)],
    "cost": lambda data, _: [cost_section(data)],
    "energy": lambda data, _: [energy_section(data)],
    "time_series": lambda data, _: time_series_sections(data),
    "failures": lambda data, _: [failures_section(data)],
}
"""Each section of :data:`~mechval.scenarios.plan.SECTIONS`, by name, in page order: what
builds it from a page's data (None, or no section, where the plan gives it nothing)."""
