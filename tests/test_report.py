"""The report: a quick suite through the real engines, checked against the store it wrote.

One report is built per module (about 10 s on two cores); every test reads it or
the results database back, so a number that differs between them fails here.
"""

from __future__ import annotations

import base64
import re
from pathlib import Path

import pytest

from mechval.engines import ENGINES
from mechval.report import build_report, default_suite
from mechval.report.sections import NOT_AVAILABLE, format_error, format_value
from mechval.report.suite import Case, OptionSet, option_sets
from mechval.scenarios import SCENARIOS
from mechval.store import ResultsStore

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """A quick report: its directory, its database, its sweep name and the progress calls."""
    root = tmp_path_factory.mktemp("report")
    db = root / "results.sqlite"
    calls = []
    directory = build_report(
        "quick",
        db=db,
        out_dir=root / "reports",
        jobs=2,
        quick=True,
        progress=lambda done, planned, record: calls.append((done, planned, record.status)),
    )
    with ResultsStore(db) as store:
        (sweep,) = store.sweeps()
    return {"dir": Path(directory), "db": db, "sweep": sweep, "calls": calls}


@pytest.fixture(scope="module")
def stored(report):
    """The runs and fits of the report's sweep, read back from its database."""
    with ResultsStore(report["db"]) as store:
        return store.runs(sweep=report["sweep"]), store.convergence(sweep=report["sweep"])


def _html(report) -> str:
    return (report["dir"] / "index.html").read_text(encoding="utf-8")


def _markdown(report) -> str:
    return (report["dir"] / "README.md").read_text(encoding="utf-8")


def _section(markdown: str, number: int) -> str:
    """The text of Markdown section ``number`` (up to the next ``## ``)."""
    start = markdown.index(f"\n## {number}. ")
    end = markdown.find("\n## ", start + 1)
    return markdown[start : end if end >= 0 else None]


def _tables(text: str) -> dict[str, list[list[str]]]:
    """Markdown tables by their bold caption: rows of cells, header and rule dropped."""
    tables: dict[str, list[list[str]]] = {}
    caption = None
    for line in text.splitlines():
        if line.startswith("**") and line.endswith("**"):
            caption = line.strip("*")
            tables[caption] = []
        elif line.startswith("|") and caption is not None:
            cells = [cell.strip() for cell in re.split(r"(?<!\\)\|", line)[1:-1]]
            tables[caption].append(cells)
    return {name: rows[2:] for name, rows in tables.items()}


def _run(runs, label: str, case: Case, dt: float):
    (match,) = [
        run
        for run in runs
        if OptionSet(run.record.spec.engine, run.record.spec.options).label == label
        and case.matches(run.record.spec.params)
        and run.record.spec.dt == dt
    ]
    return match


def test_suite_deduplicates_option_sets_and_reuses_finest_runs():
    # The textbook default is symplectic Euler, requested twice; the dt sweep's finest
    # step is the amplitude sweep's, so those runs are not planned twice.
    sets = option_sets()
    assert len({s.key for s in sets}) == len(sets) == 9
    suite = default_suite()
    specs = suite.specs()
    cases = len(suite.amplitude_cases) + len(suite.convergence_cases) * (len(suite.dts) - 1)
    assert len(specs) == len(sets) * cases == 162
    keys = {(s.engine, s.options_key(), s.params_key(), s.dt) for s in specs}
    assert len(keys) == len(specs)
    assert sum(suite.keeps_trajectory(s) for s in specs) == len(sets)


def test_directory_holds_both_reports(report):
    assert report["dir"].name == "quick"
    assert (report["dir"] / "index.html").is_file()
    assert (report["dir"] / "README.md").is_file()
    assert report["sweep"].startswith("report-quick-")


def test_progress_reports_every_run(report, stored):
    runs, _ = stored
    calls = report["calls"]
    assert len(calls) == len(runs) == len(default_suite(quick=True).specs())
    assert [done for done, _, _ in calls] == list(range(1, len(runs) + 1))
    assert {planned for _, planned, _ in calls} == {len(runs)}


def test_html_is_self_contained(report):
    html = _html(report)
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", html, re.IGNORECASE)
    assert "<link" not in html and "<script" not in html
    images = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', html)
    pngs = sorted(report["dir"].glob("*.png"))
    assert len(images) == len(pngs) >= 6
    for encoded in images:
        assert base64.b64decode(encoded)[:8] == PNG_SIGNATURE


def test_reports_name_every_engine_version(report, stored):
    runs, _ = stored
    html, markdown = _html(report), _markdown(report)
    engines = {run.record.spec.engine for run in runs}
    assert engines == set(ENGINES)
    for name in engines:
        version = ENGINES[name].version()
        assert version in html and version in markdown
        assert f"{name} {version}" in html  # the figures' captions name "engine version"


def test_markdown_references_valid_pngs(report):
    markdown = _markdown(report)
    referenced = re.findall(r"!\[[^\]]*\]\(\./([^)]+\.png)\)", markdown)
    assert len(referenced) >= 6
    for name in referenced:
        path = report["dir"] / name
        assert path.is_file(), name
        assert path.read_bytes()[:8] == PNG_SIGNATURE


def test_observable_tables_match_the_store(report, stored):
    runs, _ = stored
    suite = default_suite(quick=True)
    tables = _tables(_section(_markdown(report), 2))
    checked = 0
    for case in suite.table_cases:
        (caption,) = [c for c in tables if c.startswith(case.label + ",")]
        for label, status, observable, measured, reference, abs_error, rel_error, _ in tables[
            caption
        ]:
            run = _run(runs, label, case, suite.amplitude_dt)
            assert status == run.record.status
            name = observable.split(" (")[0]
            comparison = run.record.observables[name]
            assert measured == format_value(comparison.measured)
            assert reference == format_value(comparison.reference)
            assert abs_error == format_error(comparison.abs_error)
            assert rel_error == format_error(comparison.rel_error)
            checked += 1
    observables = len(SCENARIOS["pendulum"].observables)
    assert checked == len(suite.table_cases) * len(suite.option_sets) * observables


def test_observable_table_spot_values(report, stored):
    # Two values looked up by hand: MuJoCo's default period at θ0 = 1, and RK4's phase error.
    runs, _ = stored
    suite = default_suite(quick=True)
    markdown = _markdown(report)
    mujoco = _run(runs, "mujoco Euler", Case(1.0), suite.amplitude_dt).record
    period = mujoco.observables["period"]
    row = (
        f"| mujoco Euler | ok | period (s) | {format_value(period.measured)} | "
        f"{format_value(period.reference)} | {format_error(period.abs_error)} |"
    )
    assert row in markdown
    # T(θ0 = 1) = 2.139137600558689 s (PHYSICS.md §6); ρ = 2e-15 lengthens it by 1e-15.
    assert period.reference == pytest.approx(2.139137600558689, rel=1e-14)
    rk4 = _run(runs, "textbook rk4", Case(1.0), suite.amplitude_dt).record
    assert format_error(rk4.observables["phase"].abs_error) in markdown


def test_unavailable_observables_say_why(report):
    section = _section(_markdown(report), 2)
    assert "no constraint force in this model (the textbook ODE is in θ alone)" in section
    assert "no rod in this model (the textbook ODE is in θ alone)" in section
    assert "undefined on the separatrix" in section
    separatrix = [
        row for caption, rows in _tables(section).items() for row in rows if "separatrix" in caption
    ]
    assert all(row[3] == NOT_AVAILABLE for row in separatrix if row[2] == "period (s)")


def test_convergence_shows_fitted_orders(report, stored):
    _, fits = stored
    assert fits, "the quick suite's three time steps must give order fits"
    (rows,) = _tables(_section(_markdown(report), 4)).values()
    shown = {(row[0], row[1], row[2]): row for row in rows}
    for fit in fits:
        label = OptionSet(fit.engine, fit.options).label
        case = Case(fit.params["theta0"], fit.params["omega0"])
        row = shown[(label, case.label, fit.observable)]
        assert row[3] == f"{fit.order:.2f}"
        assert row[5] == str(fit.n_points)
    orders = {
        (OptionSet(f.engine, f.options).label, f.observable, f.params["omega0"]): f.order
        for f in fits
    }
    # Nominal orders on the oscillation θ0 = 1 at dt 0.02 … 0.005 s: RK4 4, Verlet 2, and
    # symplectic Euler's period 2 (it is conjugate to Verlet), its phase 1.
    assert 3.5 < orders[("textbook rk4", "phase", 0.0)] < 4.5
    assert 1.8 < orders[("textbook velocity_verlet", "phase", 0.0)] < 2.2
    assert 1.8 < orders[("textbook symplectic_euler", "period", 0.0)] < 2.2
    assert 0.8 < orders[("textbook symplectic_euler", "phase", 0.0)] < 1.3
    assert "convergence_1.png" in _markdown(report)


def test_header_and_failures(report, stored):
    runs, _ = stored
    markdown = _markdown(report)
    header = _section(markdown, 1)
    assert f"{len(runs)} runs: " in header
    assert ENGINES["bullet"].profile_doc in header
    # Bullet's maximal-coordinates bob has ρ = 1e-3: √(1.001) − 1 = 4.999e-04.
    assert "| 0.001 | 4.999e-04 |" in header
    failures = _section(markdown, 7)
    failed = [run for run in runs if run.record.status != "ok"]
    if failed:
        for run in failed:
            assert run.record.message.split("\n")[0][:40] in failures
    else:
        assert f"None: all {len(runs)} runs ended ok." in failures
