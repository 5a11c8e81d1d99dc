"""The benchmark suite users run (``pytest --pyargs mechval.suite``): a quick subset of it,
in a subprocess as a user runs it, so that CI proves it collects, runs and judges."""

import os
import subprocess
import sys

from mechval.scenarios.bands import all_bands
from mechval.suite import checks, known_limits


def _suite(*args: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "--pyargs",
            "mechval.suite",
            "-p",
            "no:cacheprovider",
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=cwd,  # outside the checkout: the installed package is what runs
    )


def test_the_textbook_pendulum_checks_pass_and_known_limits_xfail(tmp_path):
    result = _suite(
        "--mechval-engine", "textbook", "-k", "pendulum", "-rA", "--benchmark-disable", cwd=tmp_path
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    expected = [c for c in checks(("textbook",)) if c.band.scenario == "pendulum"]
    assert expected, "the band table has textbook pendulum bands"
    for check in expected:
        assert f"PASSED test_accuracy.py::test_within_band[{check.id}]" in result.stdout
    assert "test_pendulum_speed[textbook]" in result.stdout  # the benchmark, run once
    assert "mujoco" not in result.stdout.split("short test summary info")[-1]


def test_known_limits_are_xfails_with_their_reason(tmp_path):
    result = _suite("--mechval-engine", "pymunk", "-k", "known_limit", "-rA", cwd=tmp_path)
    assert result.returncode == 0, result.stdout[-3000:]
    limits = known_limits(("pymunk",))
    assert limits, "pymunk has scenarios it cannot express (it is 2-D)"
    for scenario, engine, reason in limits:
        assert f"XFAIL test_accuracy.py::test_known_limit[{scenario}-{engine}] - {engine}: " in (
            result.stdout
        )
        assert reason[:60] in result.stdout


TIGHT_BAND_PLUGIN = """
from dataclasses import replace

from mechval.scenarios import SCENARIOS


def pytest_configure(config):
    # The textbook RK4 pendulum's period band, predicting 1e-20: far below what RK4 does.
    pendulum = SCENARIOS["pendulum"]
    pendulum.bands = tuple(
        replace(band, predicted=lambda run: 1e-20, model="1e-20 (a test's wrong model)")
        if (band.observable, band.engine, dict(band.options)) == ("period", "textbook", RK4)
        else band
        for band in pendulum.bands
    )


RK4 = {"method": "rk4"}
"""


def test_an_engine_outside_its_band_fails(tmp_path):
    """A band whose prediction the engine misses fails its check, with the band's model and
    reason in the message (the band is made wrong by a plugin: every real band holds)."""
    (tmp_path / "tight_band.py").write_text(TIGHT_BAND_PLUGIN)
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "--pyargs",
            "mechval.suite",
            "-p",
            "no:cacheprovider",
            "-p",
            "tight_band",
            "--mechval-engine",
            "textbook",
            "-k",
            "pendulum and period and rk4",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(tmp_path)},
    )
    assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-2000:]
    assert "1 failed" in result.stdout
    assert "pendulum-period-textbook-rk4-B" in result.stdout
    assert "fail:" in result.stdout and "1e-20 (a test's wrong model)" in result.stdout


def test_an_unknown_engine_is_refused(tmp_path):
    result = _suite("--mechval-engine", "nosuch", cwd=tmp_path)
    assert result.returncode != 0
    assert "--mechval-engine: unknown engine 'nosuch'" in result.stdout + result.stderr


def test_every_band_has_a_check():
    assert len(checks()) == len(all_bands())
