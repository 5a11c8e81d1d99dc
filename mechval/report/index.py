"""The report's index page: every scenario against every engine, linked to its page."""

from __future__ import annotations

from collections.abc import Sequence

from mechval.engines import ENGINES
from mechval.report.claims_section import counts_text
from mechval.report.data import ReportData, error_name
from mechval.report.render import Link, Section, Table
from mechval.report.sections import NOT_AVAILABLE, error_cell, machine_text, missing_reason
from mechval.report.suite import OptionSet, Unplanned
from mechval.report.verdict_cells import matrix_section
from mechval.runner import STATUSES, UNSUPPORTED


def headline_option_set(data: ReportData, engine: str) -> OptionSet | None:
    """The engine's default profile in the plan, else its first option set there."""
    sets = [s for s in data.option_sets() if s.engine == engine]
    return next((s for s in sets if s.is_default), sets[0] if sets else None)


def headline_text(data: ReportData) -> str:
    """What the headline number of a scenario is."""
    if not data.scenario.observables or not data.plan.cases:
        return NOT_AVAILABLE
    spec = data.scenario.observables[0]
    case = data.plan.cases[0]
    return f"{spec.name} {error_name(spec)}, {case.label}, dt = {data.plan.dt:g} s"


def engine_cell(data: ReportData, engine: str) -> str:
    """Run counts by status of one engine in one scenario, and the headline error of its
    default profile; an engine that cannot run the scenario shows why."""
    counts = data.status_counts(engine)
    total = sum(counts.values())
    if total == 0:
        scenario = data.scenario
        defaults = ENGINES[engine].default_options()
        reason = scenario.unsupported_reason(engine, scenario.make_params(), defaults)
        return f"unsupported: {reason}" if reason else "not in the plan"
    unsupported = sorted(
        {
            run.record.message
            for run in data.runs
            if run.record.spec.engine == engine and run.record.status == UNSUPPORTED
        }
    )
    if counts[UNSUPPORTED] == total and len(unsupported) == 1:
        return f"unsupported: {unsupported[0]}"
    parts = [", ".join(f"{counts[status]} {status}" for status in STATUSES if counts[status])]
    option_set = headline_option_set(data, engine)
    if option_set is not None and data.scenario.observables and data.plan.cases:
        spec = data.scenario.observables[0]
        run = data.run(option_set, data.plan.cases[0].params, data.plan.dt)
        reason = missing_reason(run, spec.name)
        if reason is None:
            value = error_cell(spec, run.record.observables[spec.name])
            parts.append(f"headline ({option_set.label}) {value}")
        else:
            parts.append(f"headline ({option_set.label}) {NOT_AVAILABLE}: {reason}")
    if unsupported:
        # One reason per distinct case would repeat itself (a heading each, say): the first,
        # and how many more the scenario's page lists.
        more = f" (and {len(unsupported) - 1} more on its page)" if len(unsupported) > 1 else ""
        parts.append(f"unsupported: {unsupported[0]}{more}")
    return "; ".join(parts)


def index_sections(
    datas: Sequence[ReportData],
    unplanned: Sequence[Unplanned],
    *,
    sweep: str,
    jobs: int | None,
) -> list[Section]:
    """The sections of the index page."""
    engines = list(ENGINES)
    rows = tuple(
        (
            Link(data.scenario.name, data.scenario.name),
            ", ".join(sorted({run.record.scenario_version for run in data.runs})) or NOT_AVAILABLE,
            data.scenario.summary,
            headline_text(data),
            *(engine_cell(data, engine) for engine in engines),
        )
        for data in datas
    )
    versions: dict[str, str] = {}
    for data in datas:
        versions.update(data.versions())
    runs = sum(len(data.runs) for data in datas)
    items = [
        f"Sweep {sweep!r}: {runs} runs over {len(datas)} scenarios, every number read back "
        "from the results store.",
        "Engine versions (as stored with the runs): "
        + ", ".join(f"{name} {versions[name]}" for name in engines if name in versions)
        + ".",
        f"Machine: {machine_text()}.",
    ]
    items += timing_items(datas, jobs)
    items += [f"Not in this report: {u.name}: {u.reason}." for u in unplanned]
    return [
        matrix_section(datas),
        claims_index_section(datas),
        Section(
            "Scenarios and engines",
            (
                "One row per scenario, linked to its page; one column per engine. Each cell "
                "counts that engine's runs of the scenario by status and gives the headline "
                "error of its default profile (the scenario's first observable at its first "
                "case, as the headline column says); an engine that cannot express the "
                "scenario shows the reason.",
            ),
            tables=(
                Table(
                    "Scenario × engine: runs by status and headline error",
                    ("scenario", "version", "summary", "headline", *engines),
                    rows,
                ),
            ),
            items=tuple(items),
        ),
    ]


def timing_items(datas: Sequence[ReportData], jobs: int | None) -> list[str]:
    """The sweep's time and run counts as the store holds them (the same on every page and
    on every rendering of the sweep): the span from its start to its last stored run, and
    the sum of its runs' stored times."""
    data = datas[0] if datas else None
    if data is None or data.timing is None or data.wall_time is None:
        return []
    timing = data.timing
    pages = sum(len(d.runs) for d in datas)
    workers = f" with {jobs} worker processes" if jobs else ""
    return [
        f"Time: {data.wall_time:.0f} s wall clock for the whole sweep{workers}, from its "
        "start (its name's stamp) to its last stored run, to the second; the "
        f"sweep's {timing.runs} stored runs ({pages} on these pages; the {timing.runs - pages} "
        "others are the claims' runs and those of any scenario not drawn here) took "
        f"{timing.run_time:.1f} s together, as stored.",
    ]


def claims_index_section(datas: Sequence[ReportData]) -> Section:
    """Per scenario, how its claims stand, with the refuted ones and the findings named."""
    rows = []
    for data in datas:
        if data.claims is None:
            rows.append((Link(data.scenario.name, data.scenario.name), "not run", "—"))
            continue
        named = [f"{r.status}: {r.name}" for r in data.claims if r.status != "confirmed"]
        rows.append(
            (
                Link(data.scenario.name, data.scenario.name),
                counts_text(data.claims),
                "; ".join(named) or "—",
            )
        )
    return Section(
        "Claims: is each explanation true?",
        (
            "Every sentence of the pages that states a cause or a scaling is a claim, checked "
            "by runs that change one thing (an option, a parameter, dt); modelling choices "
            "that are not physics are scaled by 10 and 1/10. Each scenario's page prints its "
            "claims beside their evidence.",
        ),
        tables=(
            Table(
                "Claims per scenario",
                ("scenario", "claims", "not confirmed (refuted, error or finding)"),
                tuple(rows),
            ),
        ),
    )
