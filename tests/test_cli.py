"""The mechval command, through a real subprocess, as a user types it."""

import json
import math
import sqlite3
import subprocess
import sys

import pytest

from mechval.engines import ENGINES
from mechval.scenarios import SCENARIOS

MECHVAL = [sys.executable, "-m", "mechval.cli"]


def mechval(*args, cwd, check=True):
    result = subprocess.run([*MECHVAL, *args], cwd=cwd, capture_output=True, text=True, timeout=300)
    if check:
        assert result.returncode == 0, result.stderr
    return result


def test_run_prints_json_records_and_stores_them(tmp_path):
    # The acceptance command.
    result = mechval(
        "run",
        "--scenario",
        "pendulum",
        "--engine",
        "mujoco",
        "--param",
        "theta0=2.0",
        "--dt",
        "0.001",
        "--duration",
        "20",
        "--format",
        "json",
        cwd=tmp_path,
    )
    records = json.loads(result.stdout)
    assert len(records) == 1
    record = records[0]
    for key in (
        "scenario",
        "engine",
        "engine_version",
        "params",
        "dt",
        "duration",
        "options",
        "status",
        "observables",
    ):
        assert key in record
    assert record["status"] == "ok"
    assert record["params"]["theta0"] == 2.0
    assert record["options"] == ENGINES["mujoco"].default_options()
    assert set(record["observables"]) == {
        "period",
        "energy_drift",
        "tension",
        "tension_residual",
        "constraint_violation",
        "phase",
    }
    period = record["observables"]["period"]
    assert set(period) == {
        "measured",
        "reference",
        "abs_error",
        "rel_error",
        "note",
        "reference_bound",
        "verdict",
        "why",
        "band",
    }
    # Judged by its band as the report judges it: the band's id, prediction and tolerance.
    if period["band"] is not None:
        assert period["band"]["id"].startswith("B")
        assert set(period["band"]) == {
            "id",
            "tolerance",
            "predicted",
            "model",
            "reason",
            "known_limit",
        }
    assert period["verdict"] in ("pass", "fail", "prediction off", "known limit", "no band")
    # A closed form (K(k)): 8 ulps of the larger of measured and reference.
    assert period["reference_bound"] == 8 * math.ulp(max(period["measured"], period["reference"]))
    assert period["abs_error"] == pytest.approx(abs(period["measured"] - period["reference"]))
    # The exact period at 2 rad: mpmath at 30 digits, 4/sqrt(9.81) ellipk(sin(1)**2)
    # (MuJoCo's bob inertia ratio, 2e-15, shifts it by 1e-15 relative).
    assert period["reference"] == pytest.approx(2.66587094283492586482591039312, rel=1e-14)
    with sqlite3.connect(tmp_path / "mechval-results.sqlite") as db:
        assert db.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 1


def test_unavailable_observables_are_null_not_zero(tmp_path):
    result = mechval(
        "run",
        "--engine",
        "textbook",
        "--dt",
        "0.01",
        "--duration",
        "2",
        "--format",
        "json",
        "--db",
        str(tmp_path / "r.sqlite"),
        cwd=tmp_path,
    )
    tension = json.loads(result.stdout)[0]["observables"]["tension"]
    assert {k: tension[k] for k in ("measured", "reference", "abs_error", "rel_error")} == {
        "measured": None,
        "reference": None,
        "abs_error": None,
        "rel_error": None,
    }
    assert "no constraint force" in tension["note"]


def test_dt_sweep_table_prints_fitted_orders(tmp_path):
    result = mechval(
        "run",
        "--engine",
        "textbook",
        "--option",
        "textbook.method=rk4",
        "--dt",
        "0.02",
        "0.01",
        "0.005",
        "--duration",
        "10",
        "--quiet",
        cwd=tmp_path,
    )
    assert "order of period error, textbook" in result.stdout
    order_line = next(
        line for line in result.stdout.splitlines() if line.startswith("order of phase")
    )
    order = float(order_line.rsplit(": ", 1)[1].split()[0])
    assert 3.5 < order < 4.5  # RK4


def test_list_names_engines_with_versions(tmp_path):
    result = mechval("list", "--format", "json", cwd=tmp_path)
    listing = json.loads(result.stdout)
    engines = {e["name"]: e for e in listing["engines"]}
    assert set(engines) == {"mujoco", "bullet", "pymunk", "textbook"}
    assert all(e["installed"] and e["version"] != "not installed" for e in engines.values())
    assert all(o["doc"] for e in engines.values() for o in e["options"])
    scenarios = {s["name"]: s for s in listing["scenarios"]}
    assert listing["scenarios"][0]["name"] == "pendulum"
    for name, scenario in scenarios.items():
        assert scenario["version"] and scenario["summary"], name
        assert {p["name"] for p in scenario["params"]} == set(
            SCENARIOS[name].params_type.field_names()
        )
        assert all(p["unit"] for p in scenario["params"]), name
        assert [o["name"] for o in scenario["observables"]] == list(
            SCENARIOS[name].observable_names
        )
        assert set(scenario["engines"]) == set(engines), name
    assert scenarios["pendulum"]["engines"]["mujoco"] == "supported"


def test_a_scoped_param_applies_to_its_scenario_alone(tmp_path):
    result = mechval(
        "run",
        "--scenario",
        "pendulum",
        "--engine",
        "textbook",
        "--param",
        "theta0=0.5",
        "--param",
        "pendulum.theta0=0.25",
        "--duration",
        "1",
        "--quiet",
        "--format",
        "json",
        cwd=tmp_path,
    )
    (record,) = json.loads(result.stdout)
    assert record["params"]["theta0"] == 0.25  # the scoped value wins for its scenario


BAD_INPUTS = [
    pytest.param(["--scenario", "nope"], "unknown scenario 'nope'", id="unknown-scenario"),
    pytest.param(["--engine", "ode"], "unknown engine 'ode'", id="unknown-engine"),
    pytest.param(["--param", "theta0=abc"], "parameter theta0 must be a number", id="nan-param"),
    pytest.param(["--param", "theta0"], "--param expects NAME=VALUE", id="param-syntax"),
    pytest.param(
        ["--param", "bob=1"], "no selected scenario has a parameter 'bob'", id="unknown-param"
    ),
    pytest.param(
        ["--param", "pendulum.bob=1"],
        "scenario 'pendulum' has no parameter 'bob'",
        id="scoped-unknown",
    ),
    pytest.param(["--param", "nope.theta0=1"], "unknown scenario 'nope'", id="scoped-scenario"),
    pytest.param(["--param", f"theta0={math.pi!r}"], "upright equilibrium", id="theta0-is-pi"),
    pytest.param(["--dt", "0"], "dt must be a finite number > 0", id="dt-zero"),
    pytest.param(["--dt", "-0.01"], "dt must be a finite number > 0", id="dt-negative"),
    pytest.param(["--dt", "30", "--duration", "20"], "larger than the duration", id="dt>T"),
    pytest.param(["--param", "length=-1"], "parameter length must be > 0", id="length<0"),
    pytest.param(["--param", "mass=0"], "parameter mass must be > 0", id="mass-zero"),
    pytest.param(["--duration", "inf"], "duration must be a finite number", id="duration-inf"),
    pytest.param(["--dt", "1e-12"], "steps; at most 1e+07 are allowed", id="too-many-steps"),
    pytest.param(["--duration", "1e300"], "steps; at most", id="duration-huge"),
    pytest.param(
        ["--option", "mujoco.integrator=Verlet"],
        "option mujoco.integrator must be one of",
        id="bad-option-value",
    ),
    pytest.param(["--option", "bullet.speed=2"], "has no option 'speed'", id="unknown-option"),
    pytest.param(["--option", "havok.x=1"], "unknown engine 'havok'", id="option-engine"),
    pytest.param(
        ["--engine", "pymunk", "--option", "mujoco.integrator=RK4"],
        "which is not selected",
        id="option-for-unselected-engine",
    ),
    pytest.param(
        ["--param", "theta0=1", "--param", "theta0=2"],
        "--param theta0 is given twice",
        id="param-twice",
    ),
]


@pytest.mark.parametrize(("args", "message"), BAD_INPUTS)
def test_bad_input_exits_with_one_clear_line(tmp_path, args, message):
    result = mechval("run", *args, cwd=tmp_path, check=False)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert message in lines[0]
    assert result.stdout == ""
    # Rejected before any engine was built, or any store was opened.
    assert not (tmp_path / "mechval-results.sqlite").exists()


def test_run_table_gives_verdicts_and_check_exits_1_on_a_failure(tmp_path, capsys):
    """The table names the option set by its short label and gives each record's verdicts;
    --check exits 0 while every band holds and 1 (naming the observable) once one fails:
    here the textbook RK4 period band made to predict 1e-20 (every real band holds)."""
    from dataclasses import replace

    from mechval.cli import main
    from mechval.scenarios.bands import _by_coordinates

    argv = [
        "run",
        "--scenario",
        "pendulum",
        "--engine",
        "textbook",
        "--option",
        "textbook.method=rk4",
        "--duration",
        "5",
        "--db",
        str(tmp_path / "r.sqlite"),
        "--quiet",
        "--check",
    ]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "textbook rk4" in out and "{" not in out  # the label, not the dictionary
    assert "verdict" in out.splitlines()[1] and " pass" in out
    pendulum = SCENARIOS["pendulum"]
    wrong = tuple(
        replace(b, predicted=lambda run: 1e-20, model="1e-20 (wrong)")
        if (b.observable, b.engine, dict(b.options)) == ("period", "textbook", {"method": "rk4"})
        else b
        for b in pendulum.bands
    )
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(pendulum, "bands", wrong)
        _by_coordinates.cache_clear()
        try:
            assert main(argv) == 1
        finally:
            _by_coordinates.cache_clear()
    captured = capsys.readouterr()
    assert "fail: period" in captured.out
    assert "mechval: check: pendulum textbook rk4 dt=0.001 period: fail" in captured.err
