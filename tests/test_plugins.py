"""Scenarios and engines of other distributions, through entry points, installed for real.

tests/plugin_example (the scenario ``harmonic`` and the engine ``leapfrog``) and
tests/plugin_broken (four wrong entry points) are installed with pip into folders of
their own; mechval then runs in subprocesses with those folders on PYTHONPATH, so the
entry points are found as in any user's environment. The plugin must show wherever the
built-ins do: ``mechval list``, ``mechval run`` and the store, ``mechval report``, and
the conformance tests. About 30 s on two cores.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mechval.engines import ENGINES
from mechval.runner import OK
from mechval.scenarios import SCENARIOS
from mechval.store import ResultsStore

ROOT = Path(__file__).resolve().parents[1]
NO_MODEL = "the mechval-example distribution brings models for textbook and leapfrog only"


def _install(package: str, root: Path) -> Path:
    """pip-install tests/<package> (a copy: the build writes into its source folder) into a
    folder of its own, and return that folder."""
    source = shutil.copytree(ROOT / "tests" / package, root / "src" / package)
    target = root / f"site-{package}"
    installed = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index"]
        + ["--no-build-isolation", "--target", str(target), str(source)],
        capture_output=True,
        text=True,
    )
    # An old setuptools fails here with "invalid command 'bdist_wheel'": pip install -e '.[test]'.
    assert installed.returncode == 0, installed.stdout[-2000:] + installed.stderr[-2000:]
    return target


@pytest.fixture(scope="module")
def sites(tmp_path_factory):
    """The folders the example and the broken plugins are installed into."""
    if "harmonic" in SCENARIOS or "leapfrog" in ENGINES:
        pytest.fail("the example plugin is installed in this environment: uninstall it")
    root = tmp_path_factory.mktemp("plugins")
    return {package: _install(package, root) for package in ("plugin_example", "plugin_broken")}


def _mechval(sites, *args, plugins=("plugin_example",), cwd=None, check=True):
    """Run mechval in a subprocess with the installed ``plugins`` on PYTHONPATH."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(str(sites[p]) for p in plugins)}
    command = [sys.executable, "-m", "mechval.cli", *map(str, args)]
    result = subprocess.run(command, env=env, cwd=cwd, capture_output=True, text=True)
    if check:
        assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    return result


def test_list_shows_the_plugin_after_the_built_ins(sites, tmp_path):
    result = _mechval(sites, "list", "--format", "json", cwd=tmp_path)
    listed = json.loads(result.stdout)
    assert [s["name"] for s in listed["scenarios"]] == [*SCENARIOS, "harmonic"]
    assert [e["name"] for e in listed["engines"]] == [*ENGINES, "leapfrog"]
    harmonic = listed["scenarios"][-1]
    assert [o["name"] for o in harmonic["observables"]] == ["period", "energy_drift"]
    assert harmonic["engines"] == {
        "mujoco": NO_MODEL,
        "bullet": NO_MODEL,
        "pymunk": NO_MODEL,
        "textbook": "supported",
        "leapfrog": "supported",
    }
    leapfrog = listed["engines"][-1]
    assert (leapfrog["version"], leapfrog["installed"]) == ("0.1.0", True)  # its metadata's
    pendulum = listed["scenarios"][0]
    assert (
        pendulum["engines"]["leapfrog"] == "scenario 'pendulum' has no model for engine 'leapfrog'"
    )
    assert "PluginWarning" not in result.stderr


def test_run_stores_the_plugin_scenario_in_the_plugin_engine(sites, tmp_path):
    db = tmp_path / "runs.sqlite"
    args = ["run", "--scenario", "harmonic", "--engine", "leapfrog", "--engine", "textbook"]
    args += ["--dt", "0.01", "0.005", "--db", db, "--format", "json"]
    records = json.loads(_mechval(sites, *args, cwd=tmp_path).stdout)
    assert {(r["engine"], r["dt"], r["status"]) for r in records} == {
        (engine, dt, OK) for engine in ("leapfrog", "textbook") for dt in (0.01, 0.005)
    }
    with ResultsStore(db) as store:
        stored = [run.record for run in store.runs()]
    assert sorted((r.spec.engine, r.spec.dt) for r in stored) == sorted(
        (r["engine"], r["dt"]) for r in records
    )
    assert {r.engine_version for r in stored if r.spec.engine == "leapfrog"} == {"0.1.0"}
    # Kick-drift-kick leapfrog oscillates at exactly ω̃ = (2/h) asin(ωh/2) (ω = √(k/m) =
    # √20 rad/s by default): its period is πh / asin(ωh/2). The measured periods agree to
    # 1.32e-8 (h = 0.01 s) and 7.5e-10 (h = 0.005 s) relative, the crossings' interpolation
    # error; the bands are 2x those.
    omega = math.sqrt(20.0)
    bands = {0.01: 2.7e-8, 0.005: 1.5e-9}
    for record in stored:
        if record.spec.engine == "leapfrog":
            h = record.spec.dt
            exact = math.pi * h / math.asin(omega * h / 2)
            assert record.observables["period"].measured == pytest.approx(exact, rel=bands[h])


def test_report_gives_the_plugin_scenario_a_page(sites, tmp_path):
    out = tmp_path / "reports"
    args = ["report", "--quick", "--quiet", "--scenario", "harmonic", "--out", out]
    _mechval(sites, *args, "--db", tmp_path / "report.sqlite", cwd=tmp_path)
    page = (out / "harmonic" / "README.md").read_text(encoding="utf-8")
    assert "leapfrog 0.1.0" in page and "leapfrog substeps=4" in page
    assert re.search(r"^## \d+\. Cost against accuracy$", page, re.MULTILINE)
    assert (out / "harmonic" / "cost_vs_error.png").is_file()
    assert "[harmonic](harmonic/README.md)" in (out / "README.md").read_text(encoding="utf-8")


def test_conformance_tests_cover_the_plugin(sites):
    env = {**os.environ, "PYTHONPATH": str(sites["plugin_example"])}
    command = [sys.executable, "-m", "pytest", "-v", "-p", "no:cacheprovider"]
    command += ["tests/test_conformance.py", "-k", "harmonic or leapfrog"]
    result = subprocess.run(command, env=env, cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    outcomes = {}
    for line in result.stdout.splitlines():
        if "::" in line and (" PASSED" in line or " SKIPPED" in line):
            test, outcome = line.split("::", 1)[1].split()[:2]
            outcomes[test] = outcome
    for method in ("default", "explicit_euler", "velocity_verlet", "rk4"):
        assert outcomes[f"test_builds_runs_and_is_deterministic[harmonic-textbook-{method}]"] == (
            "PASSED"
        )
    for test in (
        "test_builds_runs_and_is_deterministic[harmonic-leapfrog-default]",
        "test_initial_row_is_the_initial_condition[harmonic-leapfrog]",
        "test_observables_are_formed_as_their_kind_says[harmonic-leapfrog]",
        "test_scenario_declares_what_the_harness_needs[harmonic]",
        "test_engine_reports_name_version_and_default_profile[leapfrog]",
    ):
        assert outcomes[test] == "PASSED", test
    # Where the plugin brings no model, the pair is skipped visibly, as for the built-ins.
    assert outcomes["test_initial_row_is_the_initial_condition[harmonic-mujoco]"] == "SKIPPED"
    assert outcomes["test_initial_row_is_the_initial_condition[pendulum-leapfrog]"] == "SKIPPED"


def test_broken_plugins_are_skipped_with_a_warning_naming_each(sites, tmp_path):
    both = ("plugin_example", "plugin_broken")
    result = _mechval(sites, "list", "--format", "json", plugins=both, cwd=tmp_path)
    listed = json.loads(result.stdout)  # stdout stays clean JSON: the warnings go to stderr
    assert [s["name"] for s in listed["scenarios"]] == [*SCENARIOS, "harmonic"]
    assert [e["name"] for e in listed["engines"]] == [*ENGINES, "leapfrog"]
    warnings = [line for line in result.stderr.splitlines() if "PluginWarning" in line]
    origin = "in group {group!r} of distribution 'mechval-broken 0.2.0'"
    expected = {
        "pendulum": "the name 'pendulum' is taken by a built-in, which is kept",
        "renamed": "its object's name is 'pendulum', not the entry point's",
        "needs_missing": "it failed to load: ModuleNotFoundError: No module named "
        "'mechval_broken_dependency_that_is_not_installed'",
        "not_an_engine": "it names a str, not an instance or subclass of Engine",
    }
    assert len(warnings) == len(expected), result.stderr
    for name, why in expected.items():
        group = "mechval.engines" if name == "not_an_engine" else "mechval.scenarios"
        line = next(line for line in warnings if f"entry point {name!r}" in line)
        assert origin.format(group=group) in line and line.endswith(why), line
    # The built-in pendulum, not the clashing plugin, is what runs.
    args = ["run", "--scenario", "pendulum", "--engine", "textbook", "--dt", "0.01"]
    run = _mechval(sites, *args, "--duration", "1", "--db", tmp_path / "r.sqlite", plugins=both)
    assert "pendulum" in run.stdout and "ok" in run.stdout


@pytest.mark.parametrize(
    "path", ["pyproject.toml", "mechval_example/scenario.py", "mechval_example/engine.py"]
)
def test_readme_shows_the_tested_example_verbatim(path):
    example = (ROOT / "tests" / "plugin_example" / path).read_text(encoding="utf-8")
    assert example.strip() in (ROOT / "README.md").read_text(encoding="utf-8"), path
