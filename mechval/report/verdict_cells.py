"""Verdicts in the report: cells, row anchors, the bands section and the index matrix.

Every verdict is read from the data's verdict table
(:class:`~mechval.report.verdict_table.VerdictTable`), judged once from the stored records
when the sweep is loaded; this module only lays verdicts out.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from mechval.engines import ENGINES
from mechval.report.data import ReportData
from mechval.report.render import Cell, Section, Table
from mechval.report.suite import OptionSet
from mechval.runner import UNSUPPORTED
from mechval.scenarios.bands import Band
from mechval.scenarios.base import Kind, ObservableSpec
from mechval.store import StoredRun
from mechval.verdicts import (
    FAIL,
    KNOWN_LIMIT,
    NO_BAND,
    OFF,
    PASS,
    UNAVAILABLE,
    UNSUPPORTED_VERDICT,
    VERDICTS,
    Verdict,
    band_number,
    worst,
)


def slug(text: str) -> str:
    """``text`` as an HTML id or class part: letters, digits and dashes."""
    return re.sub(r"[^A-Za-z0-9]+", "-", text).strip("-").lower()


def css_class(name: str) -> str:
    """The class that colours a verdict's cell, e.g. ``verdict-no-band``."""
    return f"verdict-{slug(name)}"


def band_text(judged: Verdict) -> str:
    """A verdict's band at the record's dt as the tables print it: ``<= 4e-06 (B3)``; the
    bands section has its reason."""
    if judged.band is None or judged.tolerance is None:
        return "—"
    return f"<= {judged.tolerance:.3g} (B{band_number(judged.band)})"


def value_text(value: float | None, spec: ObservableSpec) -> str:
    """An error on the scale its kind reads: ``4e-06 rel``, ``0.01 m``, ``0 (match)``."""
    if value is None:
        return "—"
    if spec.kind is Kind.FLAG:
        return "0 (must match)" if value == 0 else f"{value:.3g}"
    if spec.kind is Kind.RELATIVE:
        return f"{value:.3g} rel"
    unit = "" if spec.unit == "1" else f" {spec.unit}"
    return f"{value:.3g}{unit}"


def verdict_cell(judged: Verdict) -> Cell:
    """A verdict, coloured, with what decided it (and the band's reason) on hover."""
    title = judged.why + (
        f"; band B{band_number(judged.band)}: {judged.band.reason}" if judged.band else ""
    )
    return Cell(judged.verdict, css_class(judged.verdict), title)


def coloured(judged: Verdict, text: str) -> Cell:
    """``text`` (a formatted error of an observable of a run) coloured by its verdict
    ``judged``, with the verdict, what decided it and the band's reason on hover."""
    cell = verdict_cell(judged)
    return Cell(text, cell.css_class, f"{judged.verdict}: {cell.title}")


def row_anchor(case_index: int, option_set: OptionSet) -> str:
    """The id of an option set's first row in the observable table of case ``case_index``
    (0-based) on the scenario's page."""
    return f"rows-{case_index + 1}-{slug(option_set.label)}"


@dataclass(frozen=True)
class BandRecord:
    """One band of a page and the records it judged (:func:`band_records`)."""

    band: Band
    spec: ObservableSpec
    """The observable it judges."""
    worst: Verdict | None
    """The verdict of the record nearest to failing (largest error against its
    tolerance); None: the band judged no record with an error."""
    ratios: tuple[float, ...]
    """Measured over predicted error of each record it judged (where it predicts)."""
    counts: Counter
    """Its verdicts by name."""


def band_records(data: ReportData) -> list[BandRecord]:
    """The scenario's own bands (not a parent's), each with what it judged on the page."""
    found = []
    for band in (b for b in data.scenario.bands if b.scenario == data.scenario.name):
        judged = data.verdicts.judged_by(band)
        # The record nearest to failing: the largest error against its tolerance.
        worst_record = max(
            judged, key=lambda j: j.error / j.tolerance if j.tolerance else j.error, default=None
        )
        ratios = tuple(j.error / j.predicted for j in judged if j.predicted)
        counts = Counter(j.verdict for j in judged)
        found.append(
            BandRecord(
                band, data.scenario.observable(band.observable), worst_record, ratios, counts
            )
        )
    return found


def _band_row(record: BandRecord) -> tuple[str, ...]:
    band, spec, worst_record = record.band, record.spec, record.worst
    ratios = record.ratios
    spread = f"{min(ratios):.2g} to {max(ratios):.2g}" if ratios else "—"
    return (
        f"B{band_number(band)}",
        band.observable,
        band.engine,
        band.scope,
        value_text(worst_record.predicted if worst_record else None, spec),
        value_text(worst_record.tolerance if worst_record else None, spec),
        value_text(worst_record.error if worst_record else None, spec),
        spread,
        ", ".join(f"{n} {v}" for v, n in record.counts.most_common()) or "no record",
    )


def _band_reason(band: Band) -> tuple[str, str, str]:
    return (
        f"B{band_number(band)}",
        f"{band.model} (safety {band.safety:g})",
        band.reason
        + (f" (claim {band.claim})" if band.claim else "")
        + (f". Known limit: {band.known_limit}" if band.known_limit else ""),
    )


def bands_section(data: ReportData) -> Section:
    """The bands that judge this scenario's records, each with its error model and, over
    the records it judges, the prediction, tolerance and measured error side by side."""
    records = band_records(data)
    rows = [_band_row(record) for record in records]
    why = [_band_reason(record.band) for record in records]
    return Section(
        "Bands and verdicts",
        (
            "A band is a prediction: an error model (a formula in dt, the parameters and the "
            "engine's documented settings, or a property of the engine that a claim "
            "measures), the error it predicts for each run, and a safety factor of at most 3 "
            "that makes the tolerance. Each observable of each run is judged when the page is "
            "drawn by the first band of its engine, option set, dt and case: pass (within "
            "the tolerance), fail (outside it, or the run diverged, errored or crashed where "
            "a band expects a value), prediction off (over 100 times below the prediction: "
            "the error model is wrong, and the band could not fail), no band, reference too "
            "coarse (the reference's own bound is not 100 times below the tolerance), "
            "unsupported or unavailable (the note says why). Below, each band's prediction, "
            "tolerance and measured error are those of the record nearest to failing; "
            "measured / predicted spans every record the band judges.",
        ),
        tables=(
            Table(
                f"Bands of {data.scenario.name}: predicted against measured, on the error "
                "the observable's kind reads",
                (
                    "band",
                    "observable",
                    "engine",
                    "applies to",
                    "predicted",
                    "tolerance",
                    "measured",
                    "measured / predicted",
                    "verdicts",
                ),
                tuple(rows),
            ),
            Table(
                f"Bands of {data.scenario.name}: each error model and its reason",
                ("band", "error model", "reason"),
                tuple(why),
            ),
        )
        if rows
        else (),
        items=()
        if rows
        else ("No band is written for this scenario yet: every verdict is 'no band'.",),
    )


# --- the index's matrix -----------------------------------------------------------------


MOSTLY_UNBANDED = "mostly unbanded"
"""A summary's name where most of the observables it measured have no band: whatever the
judged few say, the cell does not vouch for the engine (it is not green)."""

UNJUDGED = frozenset({NO_BAND, UNAVAILABLE, UNSUPPORTED_VERDICT})
"""Verdicts that judge nothing: no band, or nothing measured."""

NOT_MEASURED = frozenset({UNAVAILABLE, UNSUPPORTED_VERDICT})
"""Verdicts of an observable the run did not measure."""


@dataclass(frozen=True)
class CellSummary:
    """What one (scenario, engine) cell of the matrix aggregates."""

    verdict: str | None
    """Worst verdict of the headline records; None: none."""
    counts: Counter
    """Verdicts of the headline records by name."""
    worst_failure: tuple[str, str, Verdict] | None
    """(option set label, observable, verdict) of the largest failure relative to its
    band among the headline records, for the cell's text; None: no failure with a number."""
    anchor: str
    """The anchor on the scenario page the cell links to: the first failing row's, else
    the headline option set's first row."""

    @property
    def measured(self) -> int:
        """Observables (of every headline record) that were measured: not unavailable or
        unsupported."""
        return sum(n for name, n in self.counts.items() if name not in NOT_MEASURED)

    @property
    def judged(self) -> int:
        """Measured observables that a band judged."""
        return sum(n for name, n in self.counts.items() if name not in UNJUDGED)

    @property
    def mostly_unbanded(self) -> bool:
        """Whether over half of the measured observables have no band."""
        return self.measured > 0 and self.counts[NO_BAND] * 2 > self.measured

    @property
    def shown(self) -> str | None:
        """What the cell says and is coloured by: the worst verdict, except that a cell
        whose measured observables are mostly without a band and that has no failure is
        "mostly unbanded", not the pass of its few judged ones."""
        if self.mostly_unbanded and self.verdict not in (FAIL, OFF):
            return MOSTLY_UNBANDED
        return self.verdict

    @property
    def judged_text(self) -> str:
        """``judged 9 of 17`` (observables with a band among those measured)."""
        return f"judged {self.judged} of {self.measured}"


def summary_class(name: str | None) -> str:
    """The class of a summary cell: a verdict's; "mostly unbanded" has its own class and, for
    a template without it, the grey of "no band" (never the green of a pass)."""
    if name == MOSTLY_UNBANDED:
        return f"{css_class(MOSTLY_UNBANDED)} {css_class(NO_BAND)}"
    return css_class(name or NO_BAND)


def headline_records(data: ReportData, option_set: OptionSet) -> Iterable[tuple[int, StoredRun]]:
    """(case index, run) of an option set's runs of the table cases at the plan's dt."""
    for index, case in enumerate(data.plan.cases):
        run = data.run(option_set, case.params, data.plan.dt)
        if run is not None:
            yield index, run


def summarise(data: ReportData, option_set: OptionSet) -> CellSummary:
    """The verdicts of ``option_set``'s table cases at the plan's dt, summarised."""
    counts: Counter = Counter()
    failures = []
    anchor = row_anchor(0, option_set)
    first_failure = None
    for index, run in headline_records(data, option_set):
        for name, judged in data.verdicts.of_run(run, data.scenario.observable_names).items():
            counts[judged.verdict] += 1
            if judged.verdict == FAIL:
                first_failure = first_failure or row_anchor(index, option_set)
                if judged.error is not None and judged.band is not None:
                    excess = judged.error / judged.tolerance if judged.tolerance else float("inf")
                    failures.append(
                        (excess, data.suite.label_of(run.record.spec.params), name, judged)
                    )
    worst_failure = None
    if failures:
        _, case, name, judged = max(failures, key=lambda f: f[0])
        worst_failure = (case, name, judged)
    return CellSummary(worst(list(counts)), counts, worst_failure, first_failure or anchor)


def counts_text(counts: Counter) -> str:
    """``3 pass, 1 fail, 2 no band``, worst first."""
    return ", ".join(f"{counts[name]} {name}" for name in VERDICTS if counts[name])


def failure_text(summary: CellSummary) -> str | None:
    """The worst failure of a summary: ``period 0.01 > band 1e-11 (case)``; None: none."""
    if summary.worst_failure is None:
        return None
    case, name, judged = summary.worst_failure
    return f"{name} {judged.error:.3g} > band {judged.tolerance:.3g} ({case})"


def matrix_cell(data: ReportData, engine: str) -> Cell:
    """One cell of the index's matrix (see :func:`matrix_section` for what it means)."""
    folder = data.scenario.name
    sets = [s for s in data.option_sets() if s.engine == engine]
    if not sets:
        scenario = data.scenario
        reason = scenario.unsupported_reason(
            engine, scenario.make_params(), ENGINES[engine].default_options()
        )
        text = f"unsupported: {reason}" if reason else "not in the plan"
        return Cell(text, css_class("unsupported" if reason else "no band"), text)
    headline = next((s for s in sets if s.is_default), sets[0])
    runs = list(headline_records(data, headline))
    if runs and all(run.record.status == UNSUPPORTED for _, run in runs):
        reason = runs[0][1].record.message
        text = f"unsupported: {reason}"
        href = f"{folder}/index.html#{row_anchor(0, headline)}"
        return Cell(text, css_class("unsupported"), text, href)
    summary = summarise(data, headline)
    lines = [f"{headline.label}: {summary.shown or 'not run'}, {summary.judged_text}"]
    failure = failure_text(summary)
    if failure is not None:
        lines.append(f"worst failure: {failure}")
    lines.append(f"[{counts_text(summary.counts)}]")
    others = []
    for option_set in sets:
        if option_set is headline:
            continue
        other = summarise(data, option_set)
        if other.verdict is not None:
            others.append(f"{option_set.label}: {other.shown}")
    if others:
        lines.append("other option sets: " + "; ".join(others))
    text = " ".join(lines)
    href = f"{folder}/index.html#{summary.anchor}"
    return Cell(text, summary_class(summary.shown), text, href)


def matrix_section(datas: Sequence[ReportData]) -> Section:
    """The scenario × engine matrix of verdicts, the index's first section, and below it
    the settings table (:func:`settings_table`)."""
    engines = list(ENGINES)
    rows = tuple(
        (data.scenario.name, *(matrix_cell(data, engine) for engine in engines)) for data in datas
    )
    return Section(
        "Verdicts: which engine is within its band",
        (
            "One row per scenario, one column per engine. A cell judges the engine's default "
            "profile (its first option set in the plan where the default is not run) on the "
            "scenario's table cases at the plan's dt, every observable of every case against "
            "its band: its colour is the worst verdict among them (fail red, prediction off "
            "violet, reference too coarse amber, known limit orange, pass green, unavailable "
            "or no band grey, unsupported hatched), "
            "so a single failing observable makes the cell red. "
            f"'judged k of n' counts the observables a band judged (k) among those the runs "
            "measured (n: not unavailable, not unsupported). A cell where most measured "
            f"observables have no band (over half of n) says '{MOSTLY_UNBANDED}' and is grey, "
            "not green, whatever its judged few say: it does not vouch for the engine "
            "(a failure among them still shows as a failure). The cell names that option "
            "set and what it shows, its worst failure (the observable furthest outside "
            "its band: error > band, and the case), the counts of every verdict, and what "
            "each other option set of the engine shows on the same cases. Each "
            "cell links to the rows it judges on the scenario's page (the first failing "
            "row, if any); that page's 'Bands and verdicts' section gives every band's "
            "reason.",
            f"'{PASS}' means within a band whose error model comes from the physics, the "
            "engine's documented settings or a property a claim measures (each scenario's "
            "BANDS), and not over 100 times below its prediction.",
            "Below the matrix, the settings table answers 'which one setting for all of "
            "these scenarios?': one row per option set of each engine in the plans, one "
            "column per scenario, each cell what that option set shows on the scenario's "
            "table cases (as above), or 'not run' where the scenario's plan does not run it "
            "there ('unsupported' where the engine cannot express the scenario); option sets run "
            "only in a dt or parameter sweep are left out. The last column counts the "
            f"scenarios where it shows '{PASS}' or '{KNOWN_LIMIT}' (within a band that "
            "predicts a measured shortfall) among those it ran.",
        ),
        tables=(
            Table(
                "Scenario × engine: the default profile's verdict, judged k of n, worst "
                "failure, counts",
                ("scenario", *engines),
                rows,
            ),
            settings_table(datas),
        ),
        items=(
            f"Legend: {', '.join(VERDICTS[:5])}: the worst verdict of the observables judged; "
            f"{MOSTLY_UNBANDED}: over half of the measured observables have no band (grey); "
            "not run: the plan does not run that option set on the scenario's table cases.",
        ),
    )


WITHIN = frozenset({PASS, KNOWN_LIMIT})
"""What a settings table's last column counts as within the bands."""


def settings_table(datas: Sequence[ReportData]) -> Table:
    """Per engine, each option set that the plans run, against every scenario: what its
    table cases show there (:meth:`CellSummary.shown`, with judged k of n), or 'not run'."""
    option_sets: dict[str, OptionSet] = {}
    for engine in ENGINES:
        for data in datas:
            for option_set in data.option_sets():
                if option_set.engine == engine:
                    option_sets.setdefault(option_set.key, option_set)
    rows = []
    for option_set in option_sets.values():
        cells: list[Cell | str] = []
        within = ran = 0
        for data in datas:
            summary = summarise(data, option_set)
            if summary.verdict is None:
                scenario = data.scenario
                reason = scenario.unsupported_reason(
                    option_set.engine, scenario.make_params(), dict(option_set.options)
                )
                cells.append(
                    Cell("unsupported", css_class(UNSUPPORTED_VERDICT), reason)
                    if reason
                    else "not run"
                )
                continue
            ran += 1
            within += summary.shown in WITHIN
            failure = failure_text(summary)
            # Nothing measured (every run unsupported, say): no count to give.
            text = f"{summary.shown} ({summary.judged_text})" if summary.measured else summary.shown
            title = f"{data.scenario.name}, {option_set.label}: {counts_text(summary.counts)}"
            cells.append(
                Cell(
                    text, summary_class(summary.shown), title + (f"; {failure}" if failure else "")
                )
            )
        if ran:  # an option set of a dt or parameter sweep alone is no candidate setting
            rows.append((option_set.engine, option_set.label, *cells, f"{within} of {ran}"))
    return Table(
        "Option set × scenario: what each setting shows on the scenario's table cases",
        ("engine", "option set", *(data.scenario.name for data in datas), "pass or known limit"),
        tuple(rows),
        compact=True,
    )


def observable_verdict_cells(judged: Verdict | None) -> tuple[Cell | str, str]:
    """(verdict cell, band text) of one row of an observable table; None: no run."""
    if judged is None:
        return "—", "—"
    return verdict_cell(judged), band_text(judged)


def status_verdict_cells(judged: Sequence[Verdict]) -> tuple[Cell | str, str]:
    """(verdict cell, band text) of a run that did not end ok, from its observables'
    verdicts ``judged``: the worst of them (fail where any has a band; unsupported, the
    engine's limit)."""
    name = worst([j.verdict for j in judged])
    if name is None:
        return "—", "—"
    chosen = next(j for j in judged if j.verdict == name)
    return verdict_cell(chosen), band_text(chosen)
