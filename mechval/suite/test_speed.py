"""Speed: one pytest-benchmark per engine, the pendulum at θ0 = 1 rad, dt = 1 ms, 2 s
(2000 steps, the harness's whole run: build, step, compare). Medians are printed by
pytest-benchmark; with ``--benchmark-disable`` each runs once as a plain test."""

from __future__ import annotations

import pytest

from mechval.engines import ENGINES
from mechval.runner import OK, execute, make_spec

pytest.importorskip("pytest_benchmark", reason="the speed benchmarks need pytest-benchmark")


def pytest_generate_tests(metafunc):
    if "engine" in metafunc.fixturenames:
        chosen = metafunc.config.getoption("mechval_engine", default=None)
        metafunc.parametrize("engine", [e for e in ENGINES if not chosen or e in chosen])


def test_pendulum_speed(benchmark, engine):
    adapter = ENGINES[engine]
    if not adapter.available():
        pytest.skip(f"{engine} is not installed: pip install {adapter.distribution}")
    spec = make_spec("pendulum", engine, dt=1e-3, duration=2.0, params={"theta0": 1.0})
    record = benchmark.pedantic(execute, args=(spec,), rounds=5, iterations=1, warmup_rounds=1)
    assert record.status == OK
