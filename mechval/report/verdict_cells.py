"""Verdicts in the report: cells, row anchors, the bands section and the index matrix.

Every verdict comes from :func:`mechval.verdicts.verdict`, computed from the stored record
as the page is drawn; this module only lays verdicts out.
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
from mechval.scenarios.bands import Band, all_bands
from mechval.scenarios.base import Kind, ObservableSpec
from mechval.store import StoredRun
from mechval.verdicts import FAIL, PASS, VERDICTS, Verdict, verdict, worst


def slug(text: str) -> str:
    """``text`` as an HTML id or class part: letters, digits and dashes."""
    return re.sub(r"[^A-Za-z0-9]+", "-", text).strip("-").lower()


def css_class(name: str) -> str:
    """The class that colours a verdict's cell, e.g. ``verdict-no-band``."""
    return f"verdict-{slug(name)}"


def band_number(band: Band) -> int:
    """A band's number, B1 first: its place in :func:`~mechval.scenarios.bands.all_bands`."""
    return all_bands().index(band) + 1


def band_text(judged: Verdict) -> str:
    """A verdict's band at the record's dt as the tables print it: ``<= 4e-06 (B3)``; the
    bands section has its reason."""
    if judged.band is None or judged.tolerance is None:
        return "—"
    return f"<= {judged.tolerance:.3g} (B{band_number(judged.band)})"


def tolerance_text(band: Band, spec: ObservableSpec) -> str:
    """A band's tolerance with what it is on: ``4e-06 relative``, ``0.01 m``, ``0 (match)``."""
    if spec.kind is Kind.FLAG:
        return "0 (must match)"
    if spec.kind is Kind.RELATIVE:
        return f"{band.tolerance:.3g} relative"
    unit = "" if spec.unit == "1" else f" {spec.unit}"
    return f"{band.tolerance:.3g}{unit}"


def verdict_cell(judged: Verdict) -> Cell:
    """A verdict, coloured, with what decided it (and the band's reason) on hover."""
    title = judged.why + (
        f"; band B{band_number(judged.band)}: {judged.band.reason}" if judged.band else ""
    )
    return Cell(judged.verdict, css_class(judged.verdict), title)


def coloured(run: StoredRun, observable: str, text: str) -> Cell:
    """``text`` (a formatted error of ``observable`` in ``run``) coloured by its verdict, with
    the verdict, what decided it and the band's reason on hover."""
    judged = verdict(run.record, observable)
    cell = verdict_cell(judged)
    return Cell(text, cell.css_class, f"{judged.verdict}: {cell.title}")


def row_anchor(case_index: int, option_set: OptionSet) -> str:
    """The id of an option set's first row in the observable table of case ``case_index``
    (0-based) on the scenario's page."""
    return f"rows-{case_index + 1}-{slug(option_set.label)}"


def judged_run(run: StoredRun, data: ReportData) -> dict[str, Verdict]:
    """Every observable of a stored run, judged."""
    return {spec.name: verdict(run.record, spec.name) for spec in data.scenario.observables}


def bands_section(data: ReportData) -> Section:
    """The bands that judge this scenario's records (every one of the table, the scenario's
    part of it), each with its tolerance, scope and reason."""
    bands = list(data.scenario.bands)
    rows = tuple(
        (
            f"B{band_number(band)}",
            band.observable,
            band.engine,
            band.scope,
            tolerance_text(band, data.scenario.observable(band.observable)),
            band.reason,
        )
        for band in bands
    )
    return Section(
        "Bands and verdicts",
        (
            "Each observable of each run is judged against the band of its engine, option "
            "set and dt (mechval/scenarios/bands.py, first match wins), when the page is "
            "drawn: pass (within the band), fail (outside it, or the run diverged, errored "
            "or crashed where a band expects a value), no band (none is written for it), "
            "reference too coarse (the reference's own error bound is not at least 100 times "
            "below the band, so a pass could not be told from the reference's error), "
            "unsupported (the engine cannot express the case: a known limit) or unavailable "
            "(the observable does not exist for that run; the note says why). The "
            "observable tables show each verdict and its band's number; hovering a verdict "
            "shows what decided it.",
        ),
        tables=(
            Table(
                f"Bands of {data.scenario.name}: tolerance on the error the observable's kind "
                "reads, and why",
                ("band", "observable", "engine", "applies to", "tolerance", "reason"),
                rows,
            ),
        )
        if rows
        else (),
        items=()
        if rows
        else ("No band is written for this scenario yet: every verdict is 'no band'.",),
    )


# --- the index's matrix -----------------------------------------------------------------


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
        for name, judged in judged_run(run, data).items():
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
    lines = [f"{headline.label}: {summary.verdict or 'not run'}"]
    if summary.worst_failure is not None:
        case, name, judged = summary.worst_failure
        lines.append(f"{name} {judged.error:.3g} > band {judged.tolerance:.3g} ({case})")
    lines.append(f"[{counts_text(summary.counts)}]")
    others = []
    for option_set in sets:
        if option_set is headline:
            continue
        other = summarise(data, option_set)
        if other.verdict is not None:
            others.append(f"{option_set.label}: {other.verdict}")
    if others:
        lines.append("other option sets: " + "; ".join(others))
    text = " ".join(lines)
    href = f"{folder}/index.html#{summary.anchor}"
    return Cell(text, css_class(summary.verdict or "no band"), text, href)


def matrix_section(datas: Sequence[ReportData]) -> Section:
    """The scenario × engine matrix of verdicts, the index's first section."""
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
            "its band: its colour is the worst verdict among them (fail red, reference too "
            "coarse amber, pass green, unavailable or no band grey, unsupported hatched), "
            "so a single failing observable makes the cell red. The cell names that option "
            "set and its worst verdict, then for a failure the observable furthest outside "
            "its band (error > band, and the case), the counts of every verdict, and the "
            "worst verdict of each other option set of the engine on the same cases. Each "
            "cell links to the rows it judges on the scenario's page (the first failing "
            "row, if any); that page's 'Bands and verdicts' section gives every band's "
            "reason.",
            f"'{PASS}' means within a band written from the physics and the engine's "
            "documented behaviour (mechval/scenarios/bands.py), not tuned to the results.",
        ),
        tables=(
            Table(
                "Scenario × engine: worst verdict of the default profile (counts, failures)",
                ("scenario", *engines),
                rows,
            ),
        ),
    )


def observable_verdict_cells(run: StoredRun | None, observable: str) -> tuple[Cell | str, str]:
    """(verdict cell, band text) of one row of an observable table."""
    if run is None:
        return "—", "—"
    judged = verdict(run.record, observable)
    return verdict_cell(judged), band_text(judged)


def status_verdict_cells(run: StoredRun, observables: Sequence[str]) -> tuple[Cell | str, str]:
    """(verdict cell, band text) of a run that did not end ok: its worst verdict over the
    observables (fail where any has a band; unsupported, the engine's limit)."""
    judged = [verdict(run.record, name) for name in observables]
    name = worst([j.verdict for j in judged])
    if name is None:
        return "—", "—"
    chosen = next(j for j in judged if j.verdict == name)
    return verdict_cell(chosen), band_text(chosen)
