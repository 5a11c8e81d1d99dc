"""Every band is a prediction, checked both ways on a real run of the report's case.

A band states an error model; the run its suite check makes (:mod:`mechval.suite`: the
report plan's case at the plan's dt) must land within the tolerance (at most 3 times the
prediction) and not over 100 times below the prediction ("prediction off": the model is
wrong and the band could not fail). A band that is a known limit of the engine is held to
its prediction the same way; where the reference's own bound cannot certify a band that
narrow ("reference too coarse"), the prediction must still hold both ways. The full report
judges every record again on its pages.
"""

from __future__ import annotations

import pytest

from mechval.runner import UNSUPPORTED
from mechval.scenarios.bands import PREDICTION_OFF
from mechval.suite import checks, run
from mechval.verdicts import COARSE, KNOWN_LIMIT, PASS, UNAVAILABLE, verdict

CHECKS = checks()


@pytest.mark.parametrize("check", CHECKS, ids=[c.id for c in CHECKS])
def test_the_prediction_holds_on_every_report_case(check):
    if not check.specs:
        pytest.skip(check.why)
    judged_cases = 0
    for spec in check.specs:  # every case of the plans inside the band's ranges
        record = run(spec)
        if record.status == UNSUPPORTED:
            continue
        judged = verdict(record, check.band.observable, band=check.band)
        if judged.verdict == UNAVAILABLE:
            continue
        judged_cases += 1
        where = (
            f"{check.id}: {judged.verdict}: {judged.why}; predicted {judged.predicted}, "
            f"tolerance {judged.tolerance}, measured {judged.error} (dt = {spec.dt:g} s, "
            f"params {dict(spec.params)}, options {dict(spec.options)}); model: "
            f"{check.band.model}"
        )
        if judged.verdict == COARSE:
            # The reference cannot certify a band this narrow (RK4 at the quadrature's own
            # resolution): the prediction must still hold both ways.
            assert judged.predicted / PREDICTION_OFF <= judged.error <= judged.tolerance, where
        else:
            assert judged.verdict in (PASS, KNOWN_LIMIT), where
    assert judged_cases, f"{check.id}: no case of the plans has this observable"
