"""The claims section of a scenario's page: each explanation beside its evidence.

The claims were judged when the page's data was loaded (:func:`mechval.report.data.
load_claims`), on the runs stored in the report's claims sweep; this module lays them out.
"""

from __future__ import annotations

from collections import Counter

from mechval.claims import STATUSES
from mechval.report.data import ReportData
from mechval.report.render import Cell, Section, Table


def status_cell(status: str) -> Cell:
    """A claim's status, coloured as a verdict is (confirmed green, refuted red)."""
    colour = {"confirmed": "pass", "refuted": "fail", "error": "fail", "finding": "no-band"}
    return Cell(status, f"verdict-{colour.get(status, 'no-band')}", status)


def counts_text(claims) -> str:
    """``5 confirmed, 1 finding``, worst first."""
    counts = Counter(result.status for result in claims)
    return ", ".join(f"{counts[s]} {s}" for s in STATUSES if counts[s]) or "none"


def claims_section(data: ReportData) -> Section:
    """Every claim of the scenario with what was run, the status and the numbers."""
    text = (
        "Every sentence of this page that states a cause or a scaling is a claim, checked by "
        "runs that change one thing (an option, a parameter or dt) from a base run: "
        "confirmed (the expectation holds), refuted (it does not: the sentence is wrong), "
        "finding (a sensitivity the engine has, reported as its own), or error (its runs "
        "could not be made or read). Modelling choices that are not physics are scaled by "
        "10 and 1/10 and must move no headline error by more than 10 %. `mechval claims "
        f"--scenario {data.scenario.name}` runs them again.",
    )
    if data.claims is None:
        return Section(
            "Claims",
            text,
            items=("The claims were not run with this sweep: `mechval claims` runs them.",),
        )
    rows = tuple(
        (status_cell(result.status), result.name, result.claim, result.check, result.evidence)
        for result in data.claims
    )
    return Section(
        "Claims",
        text,
        tables=(
            Table(
                f"Claims of {data.scenario.name}: {counts_text(data.claims)}",
                ("status", "claim", "says", "check", "evidence"),
                rows,
            ),
        )
        if rows
        else (),
        items=() if rows else ("This scenario declares no claim.",),
    )
