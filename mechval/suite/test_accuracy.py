"""Accuracy of the installed engines against the bands: one test per band (see
:mod:`mechval.suite`). Run: ``pytest --pyargs mechval.suite [--mechval-engine NAME]``."""

from __future__ import annotations

import pytest

from mechval.engines import ENGINES
from mechval.runner import OK, UNSUPPORTED, make_spec
from mechval.suite import checks, known_limits, run
from mechval.verdicts import COARSE, KNOWN_LIMIT, PASS, UNAVAILABLE, verdict


def _engines(config) -> tuple[str, ...] | None:
    chosen = config.getoption("mechval_engine", default=None)
    return tuple(chosen) if chosen else None


def pytest_generate_tests(metafunc):
    engines = _engines(metafunc.config)
    if "check" in metafunc.fixturenames:
        selected = checks(engines)
        metafunc.parametrize("check", selected, ids=[c.id for c in selected])
    if "limit" in metafunc.fixturenames:
        params = [
            pytest.param(
                (scenario, engine),
                marks=pytest.mark.xfail(reason=f"{engine}: {reason}", strict=True),
                id=f"{scenario}-{engine}",
            )
            for scenario, engine, reason in known_limits(engines)
        ]
        metafunc.parametrize("limit", params)


def _require_installed(engine: str) -> None:
    adapter = ENGINES[engine]
    if not adapter.available():
        pytest.skip(f"{engine} is not installed: pip install {adapter.distribution}")


def test_within_band(check):
    """The band's observable of every report case it judges is within the band, as the
    report judges it: a failure or a prediction off in any case FAILS; a known limit, or a
    case within its prediction that the reference is too coarse to certify, is an xfail
    saying so."""
    if not check.specs:
        pytest.skip(f"B{check.number}: {check.why}")
    _require_installed(check.band.engine)
    judged_cases, limits, failures = 0, [], []
    for spec in check.specs:
        record = run(spec)
        if record.status == UNSUPPORTED:
            continue  # a case the engine cannot express (pymunk's one horizontal axis)
        judged = verdict(record, check.band.observable, band=check.band)
        if judged.verdict == UNAVAILABLE:
            continue  # no such observable in this case (a block that sticks has no slide)
        judged_cases += 1
        if judged.verdict == PASS:
            continue
        if judged.verdict == KNOWN_LIMIT:  # within the engine's measured shortfall
            limits.append(f"known limit: {judged.why}")
        elif judged.verdict == COARSE and judged.error <= judged.tolerance:
            # Within its prediction, but the reference's own bound is too close to the band
            # to certify a pass (RK4 at the quadrature's resolution).
            limits.append(f"reference too coarse: {judged.why}")
        else:
            failures.append(
                f"{judged.verdict}: {judged.why} (dt = {spec.dt:g} s, params "
                f"{dict(spec.params)}, options {dict(spec.options)}); predicted "
                f"{judged.predicted}, tolerance {judged.tolerance} by the model "
                f"{check.band.model}"
            )
    assert judged_cases, f"{check.id}: no case of the plans has this observable"
    assert not failures, f"{check.id}: " + "; ".join(failures) + f"; band: {check.band.reason}"
    if limits:
        pytest.xfail(f"{check.id} " + "; ".join(limits))


KNOWN_LIMIT_RUN = {"dt": 1e-3, "duration": 0.1}
"""A known limit's run: any short run shows whether the engine can build the scenario."""


def test_known_limit(limit):
    """A scenario the engine cannot express (xfail, with the reason); the day it can, the
    test passes unexpectedly and fails strictly: then write its bands."""
    scenario, engine = limit
    _require_installed(engine)
    record = run(make_spec(scenario, engine, **KNOWN_LIMIT_RUN))
    assert record.status == OK, record.message
