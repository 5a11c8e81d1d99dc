"""The report: the quick plans of the pendulum and of a small test scenario through the
real engines, checked against the store they wrote.

One report is built per module (about 15 s on two cores); every test reads it or the
results database back, so a number that differs between them fails here. The test
scenario is the pendulum with a flag observable, pymunk unsupported, a sweep without an
exact curve, a companion sweep and a time series without an exact channel: what the
pendulum's plan does not exercise.
"""

from __future__ import annotations

import base64
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from mechval.analytic.pendulum import PendulumRegime
from mechval.cli import main
from mechval.engines import ENGINES
from mechval.report import build_report, figures, plan_suites
from mechval.report.data import ReportData, error_name, error_of
from mechval.report.sections import (
    NOT_AVAILABLE,
    cpu_model,
    error_cell,
    format_error,
    format_value,
    observable_cells,
)
from mechval.report.suite import OptionSet, Suite, params_key
from mechval.runner import OK, UNSUPPORTED
from mechval.scenarios import SCENARIOS, measure
from mechval.scenarios.base import Comparison, Kind, Measurement, ObservableSpec
from mechval.scenarios.claims import Between, Claim, Setup
from mechval.scenarios.pendulum import Pendulum
from mechval.scenarios.plan import Case, ReportPlan, Sweep, TimeSeries
from mechval.store import ResultsStore
from mechval.verdicts import verdict

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
TEST_SCENARIO = "test_swing"
NOT_IN_PYMUNK = "test scenario: not built in pymunk"


def _turns_over(run: Measurement) -> Comparison:
    over = float(np.max(np.abs(run.trajectory["theta"])) > math.pi)
    return measure.flag(over, float(run.reference.regime is PendulumRegime.ROTATION))


SWING = Case("swing θ0 = 1 rad", {"theta0": 1.0})
TURN = Case("turn θ̇0 = 10 rad/s", {"theta0": 0.0, "omega0": 10.0})


class _Swing(Pendulum):
    """The pendulum with a flag first (the index's headline), pymunk unsupported."""

    name = TEST_SCENARIO
    version = "t1"
    summary = "test: the pendulum with a flag observable"
    unsupported = {"pymunk": NOT_IN_PYMUNK}
    observables = (
        ObservableSpec(
            "turns_over",
            "1",
            "whether |θ| passes π (1) or not (0)",
            _turns_over,
            kind=Kind.FLAG,
            requires=("theta",),
        ),
        *(spec for spec in Pendulum.observables if spec.name in ("period", "phase")),
    )

    nuisances = ()  # the pendulum's are checked on its own page
    # Two claims whose truth does not hang on an engine's details: RK4's period error is
    # far below 1e-6 at dt = 10 ms (it is O((ω h)⁴) ~ 1e-9), and the same run twice is
    # unchanged; the third is false (the textbook RK4 period is no 10 % off).
    claims = (
        Claim(
            "rk4-period-small",
            "RK4's period error is below 1e-6 at dt = 10 ms",
            Setup("textbook", 0.01, 5.0, {"theta0": 1.0}, {"method": "rk4"}),
            observable="period",
            expect=Between(0, 1e-6),
        ),
        Claim(
            "rk4-period-large",
            "RK4's period is 10 % off (false, for the test)",
            Setup("textbook", 0.01, 5.0, {"theta0": 1.0}, {"method": "rk4"}),
            observable="period",
            expect=Between(0.09, 0.11),
        ),
    )

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        return ReportPlan(
            option_sets=(
                ("mujoco", {}),
                ("pymunk", {}),
                ("textbook", {}),
                ("textbook", {"method": "rk4"}),
            ),
            dt=0.01,
            duration=5.0,
            cases=(SWING, TURN),
            figure_case=SWING,
            sweeps=(
                Sweep(
                    "period",
                    "theta0",
                    (0.5, 1.0),
                    title="Period against theta0 (test)",
                    caption="The test scenario's period beside the pendulum's.",
                    companion=("pendulum", "theta0"),
                ),
                Sweep(
                    "turns_over",
                    "omega0",
                    (2.0, 10.0),
                    title="Turning over (test)",
                    caption="A flag against the initial rate, no exact curve.",
                    base={"theta0": 0.0},
                    option_sets=(("textbook", {"method": "rk4"}), ("pymunk", {})),
                ),
            ),
            time_series=(TimeSeries("theta", "Angle over time (test)", "θ, no exact curve."),),
            dts=(0.02, 0.01, 0.005),
            convergence_cases=(SWING,),
            notes=("A test scenario: the pendulum with a flag observable.",),
        )


@pytest.fixture(scope="module")
def registry():
    """The registry with the test scenario in it (worker processes fork with it)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(SCENARIOS, TEST_SCENARIO, _Swing())
        yield SCENARIOS


@pytest.fixture(scope="module")
def report(registry, tmp_path_factory):
    """A quick report of the pendulum and the test scenario: its directory, its database,
    its sweep name and the progress calls."""
    root = tmp_path_factory.mktemp("report")
    db = root / "results.sqlite"
    calls = []
    directory = build_report(
        ["pendulum", TEST_SCENARIO],
        name="quick",
        db=db,
        out_dir=root / "reports",
        jobs=2,
        quick=True,
        progress=lambda done, planned, record: calls.append((done, planned, record.status)),
    )
    with ResultsStore(db) as store:
        (sweep,) = [name for name in store.sweeps() if not name.endswith("-claims")]
    suites, _ = plan_suites(["pendulum", TEST_SCENARIO], quick=True)
    return {
        "dir": Path(directory),
        "db": db,
        "sweep": sweep,
        "calls": calls,
        "suites": {suite.name: suite for suite in suites},
    }


SCENARIO_NAMES = ("pendulum", TEST_SCENARIO)


@pytest.fixture(scope="module")
def stored(report):
    """The runs and fits of the report's sweep, read back from its database."""
    with ResultsStore(report["db"]) as store:
        return store.runs(sweep=report["sweep"]), store.convergence(sweep=report["sweep"])


def _page(report, scenario: str | None, name: str = "README.md") -> str:
    folder = report["dir"] if scenario is None else report["dir"] / scenario
    return (folder / name).read_text(encoding="utf-8")


def _section(markdown: str, title: str) -> str:
    """The text of the Markdown section titled ``title`` (up to the next ``## ``)."""
    start = re.search(rf"\n## \d+\. {re.escape(title)}\n", markdown).start()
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


def _run(runs, scenario: str, label: str, params: dict, dt: float):
    (match,) = [
        run
        for run in runs
        if run.record.spec.scenario == scenario
        and OptionSet.of(run.record.spec).label == label
        and run.record.spec.params_key() == params_key(params)
        and run.record.spec.dt == dt
    ]
    return match


def test_suite_deduplicates_option_sets_and_plans_each_run_once(registry):
    # The textbook default is symplectic Euler, requested twice; a sweep value that is a
    # table case (θ0 = 1) and the dt sweep's step equal to plan.dt are planned once.
    suite = Suite.of(SCENARIOS["pendulum"])
    assert len({s.key for s in suite.option_sets}) == len(suite.option_sets)
    assert len(suite.option_sets) == len(suite.plan.option_sets) - 1
    specs = suite.specs()
    keys = {(s.engine, s.options_key(), s.params_key(), s.dt) for s in specs}
    assert len(keys) == len(specs)
    plan = suite.plan
    at_dt = {suite.key(c.params) for c in (*plan.cases, plan.figure_case)}
    for sweep in plan.sweeps:
        at_dt |= {suite.key(suite.sweep_overrides(sweep, v)) for v in sweep.values}
    extra = {(suite.key(c.params), dt) for c in plan.convergence_cases for dt in plan.dts}
    extra -= {(key, plan.dt) for key in at_dt}
    assert len(specs) == len(suite.option_sets) * (len(at_dt) + len(extra))
    assert sum(suite.keeps_trajectory(s) for s in specs) == len(suite.option_sets)
    # A run's params are the defaults overridden by the case's.
    (swing,) = [s for s in Suite.of(SCENARIOS[TEST_SCENARIO]).specs() if s.dt == 0.02][:1]
    assert swing.params == {**SCENARIOS["pendulum"].make_params().as_dict(), "theta0": 1.0}


def test_pages_are_written_per_scenario_and_an_index(report):
    root = report["dir"]
    for folder in (root, *(root / name for name in SCENARIO_NAMES)):
        assert (folder / "index.html").is_file()
        assert (folder / "README.md").is_file()
    assert report["sweep"].startswith("report-quick-")


def test_progress_reports_every_run_of_the_report_and_its_claims(report, stored):
    runs, _ = stored
    with ResultsStore(report["db"]) as store:
        claim_runs = store.runs(sweep=f"{report['sweep']}-claims")
    calls = report["calls"]
    planned = sum(len(suite.specs()) for suite in report["suites"].values())
    assert len(runs) == planned
    assert len(calls) == len(runs) + len(claim_runs)
    assert [done for done, _, _ in calls] == list(range(1, len(calls) + 1))
    assert {total for _, total, _ in calls} == {len(calls)}
    assert {run.record.spec.scenario for run in runs} == set(SCENARIO_NAMES)


@pytest.mark.parametrize("scenario", [None, *SCENARIO_NAMES])
def test_html_is_self_contained(report, scenario):
    html = _page(report, scenario, "index.html")
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", html, re.IGNORECASE)
    assert "<link" not in html and "<script" not in html
    images = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', html)
    folder = report["dir"] if scenario is None else report["dir"] / scenario
    assert len(images) == len(list(folder.glob("*.png")))
    for encoded in images:
        assert base64.b64decode(encoded)[:8] == PNG_SIGNATURE


@pytest.mark.parametrize("scenario", SCENARIO_NAMES)
def test_every_section_and_every_png(report, scenario):
    plan = report["suites"][scenario].plan
    markdown = _page(report, scenario)
    titles = [
        "What was run",
        "Observables per engine and option set",
        "Bands and verdicts",
        "Claims",
        "Solver diagnostics",
        *(sweep.title for sweep in plan.sweeps),
        "Error against time step",
        "Cost against accuracy",
        "Energy over time",
        *(series.title for series in plan.time_series),
        "Unsupported and failed runs",
    ]
    found = re.findall(r"^## \d+\. (.+)$", markdown, re.MULTILINE)
    assert found == titles
    referenced = re.findall(r"!\[[^\]]*\]\(\./([^)]+\.png)\)", markdown)
    # One per sweep, one per convergence case, cost, energy and drift, one per time series.
    expected = len(plan.sweeps) + len(plan.convergence_cases) + 3 + len(plan.time_series)
    assert len(referenced) == len(set(referenced)) == expected
    folder = report["dir"] / scenario
    assert sorted(referenced) == sorted(p.name for p in folder.glob("*.png"))
    for name in referenced:
        assert (folder / name).read_bytes()[:8] == PNG_SIGNATURE


@pytest.mark.parametrize("scenario", SCENARIO_NAMES)
def test_pages_name_every_engine_version(report, stored, scenario):
    runs, _ = stored
    html, markdown = _page(report, scenario, "index.html"), _page(report, scenario)
    engines = {run.record.spec.engine for run in runs if run.record.spec.scenario == scenario}
    for name in engines:
        version = ENGINES[name].version()
        assert version in html and version in markdown
        assert f"{name} {version}" in html  # the figures' captions name "engine version"


@pytest.mark.parametrize("scenario", SCENARIO_NAMES)
def test_observable_tables_match_the_store(report, stored, scenario):
    runs, _ = stored
    suite = report["suites"][scenario]
    observables = {spec.name: spec for spec in suite.scenario.observables}
    tables = _tables(_section(_page(report, scenario), "Observables per engine and option set"))
    rows_seen = 0
    for case in suite.plan.cases:
        (caption,) = [c for c in tables if c.startswith(case.label + ",")]
        for label, status, observable, *cells in tables[caption]:
            run = _run(runs, scenario, label, suite.params(case.params), suite.plan.dt)
            assert status == run.record.status
            rows_seen += 1
            # the verdict and band columns, right after the errors: tests/test_verdicts.py
            judged, _band = cells.pop(4), cells.pop(4)
            if run.record.status != OK:
                assert run.record.message in cells[-1]
                continue
            spec = observables[observable.split(" (")[0]]
            comparison = run.record.observables[spec.name]
            assert judged == verdict(run.record, spec.name).verdict
            if comparison.measured is None:
                assert cells[:4] == [NOT_AVAILABLE] * 4 and cells[4] == comparison.note
            else:
                assert tuple(cells) == observable_cells(spec, comparison)
                assert cells[0] == format_value(comparison.measured)
    ok_sets = {
        OptionSet.of(run.record.spec).key
        for run in runs
        if run.record.spec.scenario == scenario and run.record.status == OK
    }
    assert rows_seen >= len(suite.plan.cases) * len(ok_sets) * len(observables)


def test_observable_table_spot_values(report, stored):
    # Two values looked up by hand: MuJoCo's default period at θ0 = 1, and RK4's phase error.
    runs, _ = stored
    suite = report["suites"]["pendulum"]
    markdown = _page(report, "pendulum")
    oscillation = suite.params({"theta0": 1.0, "omega0": 0.0})
    mujoco = _run(runs, "pendulum", "mujoco Euler", oscillation, suite.plan.dt).record
    period = mujoco.observables["period"]
    row = (
        f"| mujoco Euler | ok | period (s) | {format_value(period.measured)} | "
        f"{format_value(period.reference)} | {format_error(period.abs_error)} |"
    )
    assert row in markdown
    # T(θ0 = 1) = 2.139137600558689 s (docs/physics.md §6); ρ = 2e-15 lengthens it by 1e-15.
    assert period.reference == pytest.approx(2.139137600558689, rel=1e-14)
    rk4 = _run(runs, "pendulum", "textbook rk4", oscillation, suite.plan.dt).record
    assert format_error(rk4.observables["phase"].abs_error) in markdown


def test_kinds_read_as_declared(report):
    pendulum = _section(_page(report, "pendulum"), "Observables per engine and option set")
    assert "angle: absolute (wrapped) error only" in pendulum
    assert "deviation: reference 0, measured is the error" in pendulum
    flags = _tables(_section(_page(report, TEST_SCENARIO), "Observables per engine and option set"))
    turns = {
        caption.split(",")[0]: {row[0]: row for row in rows if row[2] == "turns_over (1)"}
        for caption, rows in flags.items()
    }
    # RK4 turns over on the rotation and not on the swing, as the exact motion does.
    assert turns[TURN.label]["textbook rk4"][5] == "match"
    assert turns[SWING.label]["textbook rk4"][5] == "match"
    assert turns[SWING.label]["textbook rk4"][-1] == "flag: match or mismatch"  # the note


def test_unavailable_observables_say_why(report):
    section = _section(_page(report, "pendulum"), "Observables per engine and option set")
    assert "no constraint force in this model (the textbook ODE is in θ alone)" in section
    assert "no rod in this model (the textbook ODE is in θ alone)" in section
    assert "undefined on the separatrix" in section
    separatrix = [
        row for caption, rows in _tables(section).items() for row in rows if "separatrix" in caption
    ]
    assert all(row[3] == NOT_AVAILABLE for row in separatrix if row[2] == "period (s)")


@pytest.mark.parametrize("scenario", SCENARIO_NAMES)
def test_sweep_tables_match_the_store(report, stored, scenario):
    runs, _ = stored
    suite = report["suites"][scenario]
    markdown = _page(report, scenario)
    for sweep in suite.plan.sweeps:
        spec = suite.scenario.observable(sweep.observable)
        (rows,) = _tables(_section(markdown, sweep.title)).values()
        labels = [s.label for s in suite.sweep_option_sets(sweep)]
        assert [row[0] for row in rows] == labels
        for row in rows:
            for value, cell in zip(sweep.values, row[1:-1], strict=True):
                params = suite.params(suite.sweep_overrides(sweep, value))
                record = _run(runs, scenario, row[0], params, suite.plan.dt).record
                if record.status != OK:
                    assert cell == record.status
                    assert record.message in row[-1]
                else:
                    assert cell == error_cell(spec, record.observables[sweep.observable])
        assert error_name(spec) in markdown


def test_unsupported_reasons_stand_where_the_results_would(report, stored):
    runs, _ = stored
    unsupported = [
        r for r in runs if r.record.spec.scenario == TEST_SCENARIO and r.record.status != OK
    ]
    assert unsupported and {r.record.status for r in unsupported} == {UNSUPPORTED}
    assert {r.record.message for r in unsupported} == {NOT_IN_PYMUNK}
    markdown = _page(report, TEST_SCENARIO)
    observables = _tables(_section(markdown, "Observables per engine and option set"))
    for rows in observables.values():
        (pymunk,) = [row for row in rows if row[0] == "pymunk"]
        assert pymunk[1] == UNSUPPORTED and NOT_IN_PYMUNK in pymunk[-1]  # the note, last
        assert pymunk[-3:-1] == [UNSUPPORTED, "—"]  # verdict unsupported, no band shown
    for title in ("Period against theta0 (test)", "Turning over (test)"):
        (rows,) = _tables(_section(markdown, title)).values()
        (pymunk,) = [row for row in rows if row[0] == "pymunk"]
        assert pymunk[1:-1] == [UNSUPPORTED] * (len(pymunk) - 2)
        assert NOT_IN_PYMUNK in pymunk[-1]
    (convergence,) = _tables(_section(markdown, "Error against time step")).values()
    assert all(NOT_IN_PYMUNK in row[-1] for row in convergence if row[0] == "pymunk")
    failures = _section(markdown, "Unsupported and failed runs")
    assert failures.count(NOT_IN_PYMUNK) == len(unsupported)
    assert f"unsupported: {NOT_IN_PYMUNK}" in _page(report, None)


def test_index_has_a_cell_per_scenario_and_engine(report, stored):
    runs, _ = stored
    index = _page(report, None)
    (rows,) = _tables(_section(index, "Scenarios and engines")).values()
    assert [row[0] for row in rows] == [f"[{name}]({name}/README.md)" for name in SCENARIO_NAMES]
    summary = _section(index, "Scenarios and engines")
    header = re.search(r"^\| scenario \|.*$", summary, re.MULTILINE).group(0)
    assert header.split("|")[5:-1] == [f" {name} " for name in ENGINES]
    for row in rows:
        assert len(row) == 4 + len(ENGINES) and all(row[4:])
        scenario = row[0][1:].split("]")[0]
        for engine, cell in zip(ENGINES, row[4:], strict=True):
            mine = [
                r
                for r in runs
                if r.record.spec.scenario == scenario and r.record.spec.engine == engine
            ]
            ok = sum(r.record.status == OK for r in mine)
            if not mine:
                assert cell == "not in the plan"
            elif ok:
                assert cell.startswith(f"{ok} ok")
            else:
                assert cell.startswith("unsupported: ")
    suite = report["suites"]["pendulum"]
    case = suite.plan.cases[0]
    mujoco = _run(runs, "pendulum", "mujoco Euler", suite.params(case.params), suite.plan.dt)
    first = suite.scenario.observables[0]
    assert (
        f"headline (mujoco Euler) {error_cell(first, mujoco.record.observables[first.name])}"
        in index
    )
    html = _page(report, None, "index.html")
    assert all(f'href="{name}/index.html"' in html for name in SCENARIO_NAMES)


def test_convergence_shows_fitted_orders(report, stored):
    _, fits = stored
    fits = [fit for fit in fits if fit.scenario == "pendulum"]
    assert fits, "the quick plan's three time steps must give order fits"
    suite = report["suites"]["pendulum"]
    (rows,) = _tables(_section(_page(report, "pendulum"), "Error against time step")).values()
    shown = {(row[0], row[1], row[2]): row for row in rows}
    for fit in fits:
        label = OptionSet(fit.engine, fit.options).label
        (case,) = [c for c in suite.plan.convergence_cases if suite.params(c.params) == fit.params]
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


def test_header_notes_model_info_and_coincidences(report, stored):
    runs, _ = stored
    markdown = _page(report, "pendulum")
    header = _section(markdown, "What was run")
    mine = [r for r in runs if r.record.spec.scenario == "pendulum"]
    assert f"{len(mine)} runs: " in header
    assert ENGINES["bullet"].profile_doc in header
    for note in report["suites"]["pendulum"].plan.notes:
        assert note in header
    options = next(rows for c, rows in _tables(header).items() if c.startswith("Option sets"))
    ratio = {row[0]: row[-1] for row in options}
    assert ratio["bullet maximal"] == "0.001"  # Bullet's free bob has ρ = 1e-3
    # MuJoCo's Euler and Bullet's reduced coordinates are the same symplectic Euler.
    coincide = [line for line in markdown.splitlines() if "coincide" in line]
    assert any("mujoco Euler" in line and "bullet reduced" in line for line in coincide)


def _cost_runs(report, runs, scenario: str):
    """The stored ok runs the cost figure draws: the first dt-swept case at every dt."""
    suite = report["suites"][scenario]
    case = suite.plan.convergence_cases[0]
    dts = {*suite.plan.dts, suite.plan.dt}
    return [
        run
        for run in runs
        if run.record.spec.scenario == scenario
        and run.record.status == OK
        and run.record.spec.params_key() == suite.key(case.params)
        and run.record.spec.dt in dts
    ]


@pytest.mark.parametrize("scenario", SCENARIO_NAMES)
def test_cost_figure_has_a_point_per_ok_run_and_a_falling_frontier(report, stored, scenario):
    runs, _ = stored
    with ResultsStore(report["db"]) as store:
        data = ReportData.load(store, report["sweep"], report["suites"][scenario])
    panels = figures.cost_panels(data)
    # The first observable and the sweeps' (period for both), less flags: the test
    # scenario's first observable and its second sweep's are a flag, which no cost buys.
    assert [spec.name for spec, _, _ in panels] == ["period"]
    for spec, case, points in panels:
        assert case == report["suites"][scenario].plan.convergence_cases[0]
        expected = {
            (OptionSet.of(run.record.spec).key, run.record.spec.dt): (
                run.record.wall_time / run.record.spec.duration
            )
            for run in _cost_runs(report, runs, scenario)
            if error_of(spec, run.record.observables[spec.name]) is not None
        }
        assert expected, f"{scenario}: the quick plan must give {spec.name} in some ok run"
        assert {(p.option_set.key, p.dt): p.cost for p in points} == expected
        assert len(points) == len(expected)
        frontier = figures.pareto_frontier(points)
        costs = [p.cost for p in frontier]
        errors = [p.error for p in frontier]
        assert costs == sorted(costs)
        assert all(later < earlier for earlier, later in zip(errors, errors[1:], strict=False))
        for point in points:  # every run off the frontier is beaten by one on it in both
            assert any(f.cost <= point.cost and f.error <= point.error for f in frontier)
    assert (report["dir"] / scenario / "cost_vs_error.png").read_bytes()[:8] == PNG_SIGNATURE


@pytest.mark.parametrize("scenario", SCENARIO_NAMES)
def test_cost_table_names_the_cheapest_run_at_each_error(report, stored, scenario):
    """Each row of the cheapest-run table against a brute-force search of the stored runs."""
    runs, _ = stored
    spec = SCENARIOS[scenario].observable("period")
    section = _section(_page(report, scenario), "Cost against accuracy")
    (rows,) = [rows for caption, rows in _tables(section).items() if caption.startswith("period")]
    assert rows
    candidates = [
        (run.record.wall_time / run.record.spec.duration, run)
        for run in _cost_runs(report, runs, scenario)
        if error_of(spec, run.record.observables["period"]) is not None
    ]
    engines = [(c, run) for c, run in candidates if run.record.spec.engine != "textbook"]
    for level, *every, engine_cells in (row[:5] + [row[5:]] for row in rows):
        for cells, pool in ((every, candidates), (engine_cells, engines)):
            label, dt, cost, error = cells
            within = [
                (c, run)
                for c, run in pool
                if error_of(spec, run.record.observables["period"]) <= float(level)
            ]
            if not within:  # the engines alone may not reach a level a textbook run does
                assert label == "no engine setting reaches it" and pool is engines
                continue
            best_cost, best = min(within, key=lambda item: item[0])
            assert label == OptionSet.of(best.record.spec).label
            assert float(dt) == best.record.spec.dt
            assert cost == f"{best_cost:.3g}"
            assert error == format_error(error_of(spec, best.record.observables["period"]))
    assert f"{cpu_model()}, {os.cpu_count()} CPUs" in section  # where the times were taken


def test_companion_is_drawn_and_missing_channels_say_why(report):
    markdown = _page(report, TEST_SCENARIO)
    sweep = _section(markdown, "Period against theta0 (test)")
    assert "scenario pendulum against theta0" in sweep
    series = _section(markdown, "Angle over time (test)")
    assert "Not shown: pymunk: unsupported: " + NOT_IN_PYMUNK in series


def test_failures_list_every_run_that_did_not_end_ok(report, stored):
    runs, _ = stored
    for scenario in SCENARIO_NAMES:
        failures = _section(_page(report, scenario), "Unsupported and failed runs")
        failed = [r for r in runs if r.record.spec.scenario == scenario and r.record.status != OK]
        if failed:
            for run in failed:
                assert run.record.message.split("\n")[0][:40] in failures
        else:
            mine = sum(r.record.spec.scenario == scenario for r in runs)
            assert f"None: all {mine} runs ended ok." in failures


def test_cli_scenario_selects(registry, tmp_path, capsys):
    out = tmp_path / "reports"
    status = main(
        [
            "report",
            "--quick",
            "--quiet",
            "--scenario",
            TEST_SCENARIO,
            "--db",
            str(tmp_path / "r.sqlite"),
            "--out",
            str(out),
        ]
    )
    assert status == 0
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == [TEST_SCENARIO]
    index = (out / "README.md").read_text(encoding="utf-8")
    (rows,) = _tables(_section(index, "Scenarios and engines")).values()
    assert [row[0] for row in rows] == [f"[{TEST_SCENARIO}]({TEST_SCENARIO}/README.md)"]
    with ResultsStore(tmp_path / "r.sqlite") as store:
        assert {run.record.spec.scenario for run in store.runs()} == {TEST_SCENARIO}
    assert main(["report", "--scenario", "no_such_scenario"]) == 2
    assert "unknown scenario 'no_such_scenario'" in capsys.readouterr().err


# --- a sweep's peak, and time series of their own cases (the oscillator's quick plan) ---


@pytest.fixture(scope="module")
def resonance_report(tmp_path_factory):
    """A quick report of the oscillator: a sweep with ``peak`` set, a time series with
    three cases of its own."""
    root = tmp_path_factory.mktemp("resonance")
    directory = build_report(
        ["oscillator"], name="peak", db=root / "results.sqlite", out_dir=root / "out", quick=True
    )
    return Path(directory) / "oscillator", root / "results.sqlite"


def test_sweep_peak_table_gives_each_option_set_against_the_exact_peak(resonance_report):
    folder, _ = resonance_report
    markdown = (folder / "README.md").read_text(encoding="utf-8")
    (caption,) = [name for name in _tables(markdown) if name.startswith("Peak of amplitude")]
    rows = _tables(markdown)[caption]
    plan = SCENARIOS["oscillator"].report_plan(quick=True)
    assert [row[0] for row in rows] == [
        OptionSet(e, ENGINES[e].check_options(o)).label for e, o in plan.option_sets
    ]
    # The exact peak is the refined maximum of B(Ω): Ω_R = √(ω² − 2β²) = √98, B_max =
    # F0/(2mβ√(ω² − β²)) = 10/(2√99) (docs/physics.md §7), to the 10 digits printed.
    for row in rows:
        assert float(row[2]) == pytest.approx(math.sqrt(98), rel=1e-9)
        assert float(row[6]) == pytest.approx(10 / (2 * math.sqrt(99)), rel=1e-9)
        measured, error = float(row[1]), float(row[3])
        assert error == pytest.approx(abs(measured - math.sqrt(98)), rel=1e-3)
        assert "in drive" in row[9]  # the sampling bias of the three points


def test_time_series_cases_are_kept_and_drawn_in_their_own_panels(resonance_report):
    folder, db = resonance_report
    assert (folder / "x_vs_time.png").read_bytes().startswith(PNG_SIGNATURE)
    suite = Suite.of(SCENARIOS["oscillator"], quick=True)
    (series,) = suite.plan.time_series
    assert len(series.cases) == 3
    with ResultsStore(db) as store:
        runs = store.runs()
        for case in series.cases:
            kept = [
                run
                for run in runs
                if run.record.spec.params_key() == suite.key(case.params)
                and run.record.spec.dt == suite.plan.dt
            ]
            assert len(kept) == len(suite.option_sets)
            assert all(store.trajectory(run.id) is not None for run in kept)
    markdown = (folder / "README.md").read_text(encoding="utf-8")
    assert "One column per case" in _section(markdown, series.title)


# --- a stored sweep rendered again (`mechval report --sweep`), running nothing ---


def test_a_stored_sweep_renders_again_to_the_same_pages(report, registry, tmp_path, capsys):
    """The pages of the report's sweep, rendered from its database alone, are the report's
    pages but for the wall time (measured by the run, not stored). The quick plans are found
    from the stored runs: no --quick is needed."""
    again = tmp_path / "again"
    argv = ["report", "--db", str(report["db"]), "--sweep", report["sweep"], "--out", str(again)]
    assert main(argv) == 0
    first = sorted(p.relative_to(report["dir"]) for p in report["dir"].rglob("*") if p.is_file())
    second = sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    assert first == second
    for name in first:
        old, new = (report["dir"] / name).read_bytes(), (again / name).read_bytes()
        if name.suffix in (".md", ".html"):
            old, new = _without_wall_time(old.decode()), _without_wall_time(new.decode())
        assert old == new, name


def _without_wall_time(page: str) -> str:
    """The page without the lines that give the sweep's wall-clock time (`Time: ...`)."""
    return "\n".join(line for line in page.splitlines() if "Time: " not in line)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--sweep", "nosuch"], "--sweep: {db} holds no sweep 'nosuch'; it holds {sweep}"),
        (
            ["--sweep", "{sweep}", "--scenario", "bounce"],
            "--sweep: sweep '{sweep}' has no run of scenario 'bounce'; it has runs of pendulum, "
            f"{TEST_SCENARIO}",
        ),
        (["--sweep", "{sweep}", "--engine", "mujoco"], "--engine selects what a new report runs"),
    ],
)
def test_rendering_a_stored_sweep_refuses_what_it_does_not_hold(
    report, registry, tmp_path, capsys, extra, message
):
    names = {"db": report["db"], "sweep": report["sweep"]}
    argv = ["report", "--db", str(report["db"]), "--out", str(tmp_path / "out")]
    assert main([*argv, *(arg.format(**names) for arg in extra)]) == 2
    err = capsys.readouterr().err
    assert message.format(**names) in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_a_report_whose_pages_fail_renders_afterwards_from_its_stored_runs(tmp_path, capsys):
    """--out under a file passes the folder checks but cannot be created: the runs are
    stored, the message names the sweep, and `--sweep` then writes the pages. --engine
    runs one engine's part of the plan."""
    db = str(tmp_path / "results.sqlite")
    (tmp_path / "a-file").write_text("not a folder")
    bad = str(tmp_path / "a-file" / "sub" / "out")
    argv = ["report", "--scenario", "pendulum", "--engine", "textbook", "--quick", "--quiet"]
    assert main([*argv, "--db", db, "--out", bad, "--jobs", "1"]) == 1
    err = capsys.readouterr().err
    with ResultsStore(db) as store:
        (sweep,) = [name for name in store.sweeps() if not name.endswith("-claims")]
        runs = store.runs(sweep=sweep)
        held = len(store.runs())  # the report's runs and its claims' textbook runs
    assert f"the runs are stored in {db} (sweep {sweep}) but the pages were not written" in err
    assert f"`mechval report --db {db} --sweep {sweep} --out DIR`" in err
    plan = [s for s in Suite.of(SCENARIOS["pendulum"], quick=True).specs()]
    assert len(runs) == sum(spec.engine == "textbook" for spec in plan) > 0
    assert {run.record.spec.engine for run in runs} == {"textbook"}
    good = tmp_path / "good"
    assert main(["report", "--db", db, "--sweep", sweep, "--out", str(good)]) == 0
    page = (good / "pendulum" / "README.md").read_text(encoding="utf-8")
    assert f"Sweep {sweep!r}" in page and "textbook" in page
    with ResultsStore(db) as store:
        assert len(store.runs()) == held  # rendering ran nothing


def _point(cost: float, error: float, dt: float = 0.01) -> figures.CostPoint:
    return figures.CostPoint(OptionSet("textbook", {"method": "rk4"}), dt, cost, error)


@pytest.mark.parametrize(
    ("points", "frontier"),
    [
        ([(1, 1e-3), (2, 1e-5), (4, 1e-4), (8, 1e-7)], [(1, 1e-3), (2, 1e-5), (8, 1e-7)]),
        # The same cost: the more accurate one only; the same error: the cheaper one only.
        ([(1, 1e-3), (1, 1e-4), (3, 1e-4)], [(1, 1e-4)]),
        # An exact 0 ends the frontier: nothing costlier can beat it.
        ([(5, 0.0), (1, 1e-2), (9, 1e-9)], [(1, 1e-2), (5, 0.0)]),
    ],
    ids=["dominated point dropped", "ties", "exact zero"],
)
def test_pareto_frontier_keeps_the_points_nothing_beats(points, frontier):
    found = figures.pareto_frontier([_point(c, e) for c, e in points])
    assert [(p.cost, p.error) for p in found] == frontier
    # Within any error, the cheapest run; within the smallest, the frontier's last point.
    for tolerance, expected in ((math.inf, frontier[0]), (frontier[-1][1], frontier[-1])):
        best = figures.cheapest_within([_point(c, e) for c, e in points], tolerance)
        assert (best.cost, best.error) == expected
    assert figures.cheapest_within([_point(1, 1e-3)], 1e-4) is None


@pytest.mark.parametrize(
    ("errors", "levels"),
    [
        ([3e-2, 4e-5], [1e-1, 1e-2, 1e-3, 1e-4]),  # every level reached by some run
        ([2e-3, 1e-3], [1e-2, 1e-3]),  # a power of ten itself is reached
        # 0 is drawn at 1e-17: 18 decades, every third listed (at most 8), and the floor.
        ([0.5, 0.0], [1.0, 1e-3, 1e-6, 1e-9, 1e-12, 1e-15, 1e-17]),
    ],
    ids=["decades", "power of ten", "exact zero: every third decade, down to the floor"],
)
def test_error_levels_span_the_errors_by_decades(errors, levels):
    from mechval.report.sections import error_levels

    found = error_levels([_point(1.0, e) for e in errors])
    assert found == pytest.approx(levels, rel=1e-12)


def test_claims_are_judged_on_their_stored_runs_and_printed_with_their_evidence(report):
    """The test scenario's true claim is confirmed and its false one refuted, each with the
    measured error in its evidence; the index counts them."""
    section = _section(_page(report, TEST_SCENARIO), "Claims")
    (rows,) = _tables(section).values()
    by_name = {row[1]: row for row in rows}
    assert by_name["rk4-period-small"][0] == "confirmed"
    assert by_name["rk4-period-large"][0] == "refuted"
    assert "values " in by_name["rk4-period-small"][4]
    with ResultsStore(report["db"]) as store:
        held = store.runs(sweep=f"{report['sweep']}-claims", scenario=TEST_SCENARIO)
    assert len(held) == 1  # both claims read the one run
    index = _section(_page(report, None), "Claims: is each explanation true?")
    assert "1 refuted, 1 confirmed" in index and "refuted: rk4-period-large" in index


def test_solver_diagnostics_are_read_back_per_option_set(report, stored):
    """MuJoCo's pendulum has no constraint rows: its Newton solver does 0 iterations a step,
    and the table says so with the tolerance it ran at; pymunk reports its settings only."""
    runs, _ = stored
    section = _section(_page(report, "pendulum"), "Solver diagnostics")
    (rows,) = _tables(section).values()
    by_label = {row[0]: row for row in rows}
    mujoco = by_label["mujoco Euler"]
    stored_means = {
        run.record.diagnostics["solver_iterations_mean"]
        for run in runs
        if run.record.spec.scenario == "pendulum"
        and OptionSet.of(run.record.spec).label == "mujoco Euler"
    }
    assert stored_means == {0.0} and mujoco[2] == "0" and "tolerance 1e-08" in mujoco[5]
    assert by_label["pymunk"][2] == "not reported" and "iterations 10" in by_label["pymunk"][5]


@pytest.mark.parametrize(
    ("cell", "number"),
    [
        ("4e-06 rel", True),
        ("0.016 to 0.97", True),
        ("-0.5", True),
        ("0.000125 s", True),
        ("6 pass", False),  # a count of verdicts is text
        ("1: the bounce lost (the ball rests on its contact)", False),  # a note
        ("n/a", False),
    ],
)
def test_only_numbers_are_aligned_as_numbers(cell, number):
    from mechval.report.render import is_number

    assert is_number(cell) is number


def test_a_page_folder_keeps_only_the_figures_its_page_shows(tmp_path):
    """A figure the plan no longer draws does not linger beside the page that dropped it;
    a folder mechval did not mark as its own keeps every file (written into with --force)."""
    from mechval.report.render import Figure, Section, write_report

    def page(*names):
        figures = tuple(Figure(name, "a figure", PNG_SIGNATURE) for name in names)
        return [Section("A section", ("text",), figures=figures)]

    folder = tmp_path / "page"
    write_report(folder, "t", page("kept.png", "dropped.png"))
    write_report(folder, "t", page("kept.png"))
    assert sorted(p.name for p in folder.glob("*.png")) == ["kept.png"]
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "their.png").write_bytes(PNG_SIGNATURE)
    write_report(theirs, "t", page("kept.png"), force=True)
    assert sorted(p.name for p in theirs.glob("*.png")) == ["kept.png", "their.png"]


@pytest.mark.parametrize(
    ("order", "stderr", "nominal", "flagged"),
    [
        (1.04, 0.02, 1, ""),
        (0.26, 0.05, 1, "below"),
        (-0.7, 0.1, 1, "below"),
        (2.00, 0.0, 1, "above"),  # symplectic Euler's period: second order
        (1.26, 0.70, 1, ""),  # within its stderr
    ],
)
def test_fitted_orders_far_from_the_nominal_are_flagged(order, stderr, nominal, flagged):
    from mechval.report.sections import _order_note

    note = _order_note(order, stderr, nominal)
    assert (flagged in note) if flagged else note == ""


# --- the report as data, then drawing -------------------------------------------------------


@pytest.fixture(scope="module")
def datas(report):
    """Each scenario's part of the report's sweep, loaded back from its store."""
    with ResultsStore(report["db"]) as store:
        return {
            name: ReportData.load(store, report["sweep"], suite)
            for name, suite in report["suites"].items()
        }


@pytest.mark.parametrize("scenario", SCENARIO_NAMES)
def test_the_verdict_table_judges_every_stored_run_and_observable_once(datas, scenario):
    data = datas[scenario]
    names = data.scenario.observable_names
    assert len(data.verdicts.verdicts) == len(data.runs) * len(names)
    for run in data.runs:
        for name in names:
            assert data.verdicts.of(run, name) == verdict(run.record, name)
    for band in (b for b in data.scenario.bands if b.scenario == scenario):
        by_band = data.verdicts.judged_by(band)
        assert all(j.band is band and j.error is not None for j in by_band)
        assert len(by_band) == sum(
            verdict(run.record, band.observable).band is band
            and verdict(run.record, band.observable).error is not None
            for run in data.runs
        )


def test_the_pages_and_the_index_read_the_verdict_table_and_judge_nothing(datas, monkeypatch):
    from mechval import verdicts
    from mechval.report.index import index_sections
    from mechval.report.sections import Companions, build_sections

    def judged_again(record, observable):
        raise AssertionError(f"{observable} of a {record.spec.scenario} run judged again")

    # Every verdict looks its band up here unless it is given one: a section that judged a
    # record itself, instead of reading the table, would call it.
    monkeypatch.setattr(verdicts, "band_of", judged_again)
    for data in datas.values():
        sections = build_sections(data, Companions(datas))
        assert any(section.title == "Bands and verdicts" for section in sections)
    assert index_sections(list(datas.values()), (), sweep="s", jobs=1)


def test_what_was_run_holds_the_header_facts(datas):
    from mechval.report.sections import draw_header, header_section, what_was_run

    data = datas[TEST_SCENARIO]
    facts = what_was_run(data)
    assert facts.runs == len(data.runs) == sum(facts.status_counts.values())
    assert facts.status_counts == {
        status: data.status_counts().get(status, 0) for status in facts.status_counts
    }
    assert [use.label for use in facts.option_sets] == [s.label for s in data.option_sets()]
    assert [use.runs for use in facts.option_sets] == [
        len(data.runs_of(s)) for s in data.option_sets()
    ]
    assert all(len(use.model_info) == len(facts.info_keys) for use in facts.option_sets)
    assert [engine.name for engine in facts.engines] == list(data.versions())
    # SWING is a table case, the dt sweep's case and the figure case; TURN a table case.
    roles = {case.label: case.roles for case in facts.cases}
    assert roles == {
        SWING.label: ("tables", "dt sweep", "figures over time"),
        TURN.label: ("tables",),
    }
    assert facts.kept_cases == (SWING.label,)
    assert draw_header(facts) == header_section(data)


def test_the_figures_data_steps_hold_what_is_drawn(datas):
    data = datas[TEST_SCENARIO]
    sweep = data.plan.sweeps[0]  # period against theta0, with the pendulum as companion
    plot = figures.sweep_plot(data, sweep, (datas["pendulum"], datas["pendulum"].plan.sweeps[0]))
    drawn = {points.label: points for points in plot.series}
    for option_set in data.suite.sweep_option_sets(sweep):
        xs, measured, errors, _ = figures.sweep_points(data, sweep, option_set)
        if not xs:
            assert option_set.label not in drawn
            continue
        points = drawn[option_set.label]
        assert (points.xs, points.measured) == (tuple(xs), tuple(measured))
        assert points.errors == tuple(max(e, figures.SMALLEST_ERROR) for e in errors)
    assert plot.companion is not None and plot.companion.scenario == "pendulum"
    assert plot.companion.series, "the pendulum's periods are drawn beside the test's"
    assert plot.curve is None  # the test sweep has no exact curve: references are drawn
    assert plot.references and [x for x, _ in plot.references] == sorted(sweep.values)

    convergence = figures.convergence_plot(data, SWING)
    fitted = [spec.name for spec in data.scenario.observables if spec.fitted]
    assert [panel.observable for panel in convergence.panels] == fitted
    assert convergence.dt_range == (min(data.plan.dts), max(data.plan.dts))
    for panel in convergence.panels:
        assert panel.lines and panel.guide_anchor is not None
        for line in panel.lines:
            assert line.dts == tuple(sorted(line.dts, reverse=True))
            assert all(e > 0 for e in line.errors)
            assert all(e <= panel.floor for _, e in line.below_floor)

    cost = figures.cost_plot(data)
    assert [(p.spec, p.case, list(p.points)) for p in cost.panels] == figures.cost_panels(data)
    for panel in cost.panels:
        assert list(panel.frontier) == figures.pareto_frontier(list(panel.points))
        assert sum(len(line.costs) for line in panel.lines) == len(panel.points)
        # The engines' frontier leaves the textbook integrators out, and is drawn only
        # where it is not the frontier itself.
        engines = [p for p in panel.points if p.option_set.engine != figures.TEXTBOOK]
        expected = figures.pareto_frontier(engines)
        if expected == list(panel.frontier):
            assert panel.engine_frontier == ()
        else:
            assert list(panel.engine_frontier) == expected


def test_a_plan_names_the_sections_it_draws(datas):
    import dataclasses

    from mechval.report.sections import SECTION_BUILDERS, build_sections
    from mechval.scenarios.plan import SECTIONS

    assert tuple(SECTION_BUILDERS) == SECTIONS  # every name builds, in page order
    data = datas[TEST_SCENARIO]

    def drawn(sections) -> list[str]:
        plan = dataclasses.replace(data.plan, sections=sections)
        suite = dataclasses.replace(data.suite, plan=plan)
        return [s.title for s in build_sections(dataclasses.replace(data, suite=suite))]

    every = drawn(None)
    assert drawn(SECTIONS) == every
    assert drawn({"header", "failures"}) == ["What was run", "Unsupported and failed runs"]
    sweeps = [sweep.title for sweep in data.plan.sweeps]
    assert drawn(["sweeps"]) == sweeps
    without = [t for t in every if t not in ("Cost against accuracy", *sweeps)]
    assert drawn(set(SECTIONS) - {"cost", "sweeps"}) == without
    assert drawn(()) == []


@pytest.mark.parametrize("sections", [{"header", "costs"}, "header"])
def test_an_unknown_section_name_is_refused_when_the_plan_is_built(sections):
    with pytest.raises(ValueError, match="the known ones: header, observables, bands") as found:
        ReportPlan((("textbook", {}),), 0.01, 1.0, (SWING,), sections=sections)
    assert repr("costs" if isinstance(sections, set) else sections) in str(found.value)
    plan = ReportPlan((("textbook", {}),), 0.01, 1.0, (SWING,), sections=["cost", "header"])
    assert plan.sections == frozenset({"cost", "header"})


def test_the_sections_data_steps_hold_what_is_laid_out(datas):
    from mechval.report.sections import fitted_orders
    from mechval.report.verdict_cells import band_records

    data = datas[TEST_SCENARIO]
    rows = fitted_orders(data)
    fitted = [spec.name for spec in data.scenario.observables if spec.fitted]
    assert len(rows) == len(data.plan.convergence_cases) * len(data.option_sets()) * len(fitted)
    by_label = {s.label: s for s in data.option_sets()}
    for row in rows:
        case = next(c for c in data.plan.convergence_cases if c.label == row.case)
        assert row.fit == data.fit(by_label[row.option_set], case.params, row.observable)
        assert all(row.notes)  # only what the note column prints
    pendulum = datas["pendulum"]
    records = band_records(pendulum)
    own = [band for band in pendulum.scenario.bands if band.scenario == "pendulum"]
    assert own and [record.band for record in records] == own
    assert any(record.worst is not None for record in records)
    for record in records:
        judged = pendulum.verdicts.judged_by(record.band)
        assert sum(record.counts.values()) == len(judged)
        assert len(record.ratios) == sum(1 for j in judged if j.predicted)
        assert (record.worst in judged) if judged else record.worst is None


@pytest.mark.parametrize("versions", ["mujoco 1.0", "object"])
def test_the_figure_footer_names_the_engine_versions(versions):
    from matplotlib.figure import Figure as MplFigure

    class Versions:  # as mechval.report.comparison passes them: by versions_text()
        def versions_text(self) -> str:
            return "mujoco 1.0"

    figure = MplFigure(figsize=(3, 2), layout="constrained")
    figure.subplots()
    png = figures._png(figure, versions if versions != "object" else Versions())
    assert png[:8] == PNG_SIGNATURE
    assert [t.get_text() for t in figure.texts] == ["engine versions: mujoco 1.0"]


def test_a_header_may_break_after_an_underscore_and_stays_escaped():
    # A table with a column per scenario fits the page by breaking rotating_parabola.
    from mechval.report.render import breakable_header

    assert str(breakable_header("rotating_parabola")) == "rotating_<wbr>parabola"
    assert str(breakable_header("a<b")) == "a&lt;b"
