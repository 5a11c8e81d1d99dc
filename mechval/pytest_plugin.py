"""pytest plugin of mechval: fixtures for users' own accuracy checks.

Registered through the ``pytest11`` entry point, so installing mechval makes the
fixtures available in any test suite::

    def test_period(mechval_run):
        record = mechval_run("pendulum", "mujoco", dt=1e-3, params={"theta0": 2.0})
        assert record.observables["period"].rel_error < 1e-6

An engine that is not installed turns into a visible skip, not a failure. The option
``--mechval-engine NAME`` (repeatable) selects the engines of the benchmark suite,
``pytest --pyargs mechval.suite`` (:mod:`mechval.suite`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import pytest

from mechval.engines import ENGINES, get_engine
from mechval.runner import RunRecord, execute, make_spec
from mechval.store import ResultsStore


def pytest_addoption(parser):
    """``--mechval-engine NAME`` (repeatable): the engines the benchmark suite checks."""
    parser.addoption(
        "--mechval-engine",
        action="append",
        dest="mechval_engine",
        metavar="NAME",
        help="engine for `pytest --pyargs mechval.suite` to check (repeatable; default all)",
    )


def pytest_configure(config):
    """Refuse an unknown ``--mechval-engine`` before anything is collected."""
    unknown = [name for name in config.getoption("mechval_engine") or () if name not in ENGINES]
    if unknown:
        raise pytest.UsageError(
            f"--mechval-engine: unknown engine {unknown[0]!r} (engines: {', '.join(ENGINES)})"
        )


@pytest.fixture
def mechval_store(tmp_path) -> ResultsStore:
    """A fresh results store (a real SQLite file) in the test's temporary folder."""
    with ResultsStore(tmp_path / "mechval-results.sqlite") as store:
        yield store


@pytest.fixture
def mechval_run(request) -> Callable[..., RunRecord]:
    """Run one case and return its :class:`~mechval.runner.RunRecord`.

    Call it as ``mechval_run(scenario, engine, *, dt, duration=None, params=None,
    options=None, keep_trajectory=False)``; inputs are validated as by the CLI.
    If the test also uses ``mechval_store``, every run is stored there.
    """

    def run(
        scenario: str,
        engine: str,
        *,
        dt: float,
        duration: float | None = None,
        params: Mapping[str, Any] | None = None,
        options: Mapping[str, Any] | None = None,
        keep_trajectory: bool = False,
    ) -> RunRecord:
        adapter = get_engine(engine)
        if not adapter.available():
            pytest.skip(f"{engine} is not installed: pip install {adapter.distribution}")
        spec = make_spec(scenario, engine, dt=dt, duration=duration, params=params, options=options)
        record = execute(spec, keep_trajectory=keep_trajectory)
        if "mechval_store" in request.fixturenames:
            request.getfixturevalue("mechval_store").add_run(record, sweep="pytest")
        return record

    return run
