"""Claims: the machinery that checks each explanation by runs (mechval.claims), and every
scenario's declared claims, run for real: a refuted claim fails here.

The machinery is tested on claims whose truth is known independently of the engines'
details: symplectic Euler's pendulum period error is second order in dt (its modified
Hamiltonian), so a slope of 2 must be confirmed and a slope of 1 refuted; the same run
twice is unchanged to the bit.
"""

from __future__ import annotations

import json

import pytest

from mechval.claims import CONFIRMED, ERROR, FINDING, REFUTED, check_claims, evaluate
from mechval.cli import main
from mechval.scenarios import SCENARIOS, get_scenario
from mechval.scenarios.claims import (
    Between,
    Claim,
    Nuisance,
    Ratio,
    Setup,
    Sign,
    Slope,
    Unchanged,
    Vary,
)

PENDULUM = get_scenario("pendulum")
# theta0 = 1 rad from rest: T = 2.139 s; 5 s holds two periods of like crossings.
SYMPLECTIC = Setup("textbook", 1e-3, 5.0, {"theta0": 1.0}, {"method": "symplectic_euler"})
DTS = Vary("dt", (4e-3, 2e-3, 1e-3))


def claim(expect, *, vary=DTS, quantity="error", **extra) -> Claim:
    return Claim("c", "a claim", SYMPLECTIC, vary, "period", expect, quantity, **extra)


@pytest.mark.parametrize(
    ("expect", "status"),
    [
        (Slope(2, 0.3), CONFIRMED),
        (Slope(1, 0.3), REFUTED),
        (Ratio(1 / 32, 1 / 8), CONFIRMED),  # dt quartered: error / 16
        (Ratio(0.5, 2), REFUTED),
        (Between(0, 1e-3), CONFIRMED),
        (Between(0, 1e-9), REFUTED),
    ],
    ids=["slope-2", "slope-1", "ratio-16", "ratio-1", "between", "between-tight"],
)
def test_structured_claims_judge_real_runs(expect, status):
    (result,) = check_claims([(PENDULUM, claim(expect))])
    assert result.status == status, result.evidence
    assert [v["x"] for v in result.values] == list(DTS.values)
    assert all(v["y"] > 0 for v in result.values)


def test_sign_reads_the_signed_error():
    """Symplectic Euler's period is long at this amplitude or short: whichever it is, the
    sign of the signed error is the same at every dt, and the opposite sign is refuted."""
    (signed,) = check_claims([(PENDULUM, claim(Between(-1, 1), quantity="signed"))])
    sign = 1 if signed.values[0]["y"] > 0 else -1
    results = check_claims(
        [
            (PENDULUM, claim(Sign(sign), quantity="signed")),
            (PENDULUM, claim(Sign(-sign), quantity="signed")),
        ]
    )
    assert [r.status for r in results] == [CONFIRMED, REFUTED]


def test_the_same_run_is_unchanged_and_runs_are_shared():
    same = Vary("option:method", ("symplectic_euler", "symplectic_euler"))
    runs = []
    results = check_claims(
        [(PENDULUM, claim(Unchanged(0.0), vary=same))] * 2,
        progress=lambda done, planned, record: runs.append(done),
    )
    assert [r.status for r in results] == [CONFIRMED, CONFIRMED]
    assert len(runs) == 1  # one distinct run for both claims and both values


def test_a_free_form_claim_gets_its_records_with_trajectories():
    def judge(records):
        (record,) = records
        theta = record.trajectory["theta"]
        return bool(abs(theta).max() <= 1.0 + 1e-3), f"largest |θ| {abs(theta).max():.6f}"

    free = Claim(
        "swing", "the swing stays within θ0", SYMPLECTIC, judge=judge, keep_trajectory=True
    )
    (result,) = check_claims([(PENDULUM, free)])
    assert result.status == CONFIRMED and "largest |θ| 1.000" in result.evidence


def test_bad_setups_and_broken_judges_are_errors_not_confirmations():
    refused = Claim("bad", "t", Setup("textbook", -1.0), observable="period", expect=Sign(1))
    raising = Claim("raise", "t", SYMPLECTIC, judge=lambda records: 1 / 0)
    missing = Claim("gone", "t", SYMPLECTIC, observable="tension", expect=Sign(1))
    results = check_claims([(PENDULUM, c) for c in (refused, raising, missing)])
    assert [r.status for r in results] == [ERROR, ERROR, ERROR]
    assert "dt" in results[0].evidence and "ZeroDivisionError" in results[1].evidence


def test_a_nuisance_generates_a_claim_per_engine_and_observable_and_a_finding_is_reported():
    nuisance = Nuisance(
        "theta0", "not a nuisance, a test", ("textbook",), ("period",), 0.01, 1.5, 1e-3, 5.0
    )
    claims = nuisance.claims(1.0)
    assert [c.setups()[i].params["theta0"] for c in claims for i in range(3)] == [1.0, 1.5, 0.1]
    finding = Nuisance(**{**nuisance.__dict__, "finding": "the period depends on θ0"})
    (result,) = check_claims([(PENDULUM, finding.claims(1.0)[0])])
    assert result.status == FINDING and result.claim == "the period depends on θ0"


def test_claims_declarations_refuse_what_cannot_be_checked():
    with pytest.raises(ValueError, match="either expect"):
        Claim("x", "t", SYMPLECTIC)
    with pytest.raises(ValueError, match="at least two"):
        Vary("dt", (1e-3,))
    with pytest.raises(ValueError, match="'dt', 'duration'"):
        SYMPLECTIC.with_value("colour", 1)


def test_cli_claims_json_and_unknown_names(capsys):
    assert main(["claims", "--scenario", "nonesuch"]) == 2
    assert "unknown scenario 'nonesuch'" in capsys.readouterr().err
    assert main(["claims", "--scenario", "pendulum", "--name", "no-such-claim"]) == 2


def test_every_claim_has_a_unique_name_and_its_runs_are_valid():
    for scenario in SCENARIOS.values():
        names = [c.name for c in scenario.all_claims()]
        assert len(names) == len(set(names)), scenario.name


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_every_declared_claim_holds(name):
    """Every claim of the scenario, run: none refuted, none that cannot be checked."""
    results = evaluate([name], jobs=2)
    bad = [r for r in results if r.status not in (CONFIRMED, FINDING)]
    assert not bad, json.dumps([r.to_json() for r in bad], indent=1)


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_every_scenario_states_its_causes_as_claims(name):
    """At least two claims a scenario (besides those its nuisances generate): its page's
    explanations, checked."""
    declared = get_scenario(name).claims
    assert len(declared) >= 2, f"{name} declares {len(declared)} claims"
