"""A scenario's declarations are checked before any run: every built-in passes, and a typo
in any one of them (a plan, a band, a claim, a nuisance, a channel) is refused with a
message naming the wrong name and the known ones."""

from __future__ import annotations

import dataclasses

import pytest

from mechval.scenarios import SCENARIOS
from mechval.scenarios.base import ObservableSpec
from mechval.scenarios.claims import Vary
from mechval.scenarios.declarations import check_declarations, declaration_problems

TYPO = "rnage"


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_every_scenario_declares_only_what_it_has(name):
    assert declaration_problems(SCENARIOS[name]) == []


def _variant(scenario, **attributes):
    """The scenario with some class attributes (or methods) replaced."""
    return type(f"Typo{type(scenario).__name__}", (type(scenario),), attributes)()


def _plan_variant(scenario, change):
    original = type(scenario).report_plan

    def report_plan(self, *, quick=False):
        return change(original(self, quick=quick))

    return _variant(scenario, report_plan=report_plan)


def _first(items, why):
    if not items:
        pytest.skip(f"this scenario declares no {why}")
    return items[0]


def _typo_in_first(s, field: str, why: str, **change):
    """The scenario with the first item of its plans' ``field`` (sweeps, time series)
    changed as ``change`` says."""
    _first(getattr(s.report_plan(), field), why)

    def change_plan(plan):
        items = getattr(plan, field)
        if not items:
            return plan
        return dataclasses.replace(
            plan, **{field: (dataclasses.replace(items[0], **change), *items[1:])}
        )

    return _plan_variant(s, change_plan)


def typo_in_sweep_param(s):
    return _typo_in_first(s, "sweeps", "sweep", param=TYPO)


def typo_in_sweep_observable(s):
    return _typo_in_first(s, "sweeps", "sweep", observable=TYPO)


def typo_in_time_series_channel(s):
    return _typo_in_first(s, "time_series", "time series", channel=TYPO)


def typo_in_case_param(s):
    return _plan_variant(
        s,
        lambda plan: dataclasses.replace(
            plan, cases=(dataclasses.replace(plan.cases[0], params={TYPO: 1.0}), *plan.cases[1:])
        ),
    )


def typo_in_plan_option(s):
    return _plan_variant(
        s,
        lambda plan: dataclasses.replace(
            plan,
            option_sets=((plan.option_sets[0][0], {TYPO: 1}), *plan.option_sets[1:]),
        ),
    )


def typo_in_band_observable(s):
    band = _first(s.bands, "band")
    return _variant(s, bands=(dataclasses.replace(band, observable=TYPO), *s.bands[1:]))


def typo_in_band_option(s):
    band = _first(s.bands, "band")
    return _variant(s, bands=(dataclasses.replace(band, options={TYPO: 1}), *s.bands[1:]))


def typo_in_band_param(s):
    band = _first(s.bands, "band")
    return _variant(s, bands=(dataclasses.replace(band, params={TYPO: (0.0, 1.0)}), *s.bands[1:]))


def typo_in_claim_vary(s):
    claim = _first([c for c in s.claims if c.vary is not None], "varied claim")
    typo = dataclasses.replace(claim, vary=Vary(f"param:{TYPO}", claim.vary.values))
    return _variant(s, claims=(typo, *(c for c in s.claims if c is not claim)))


def typo_in_claim_observable(s):
    claim = _first([c for c in s.claims if c.observable], "claim on an observable")
    typo = dataclasses.replace(claim, observable=TYPO)
    return _variant(s, claims=(typo, *(c for c in s.claims if c is not claim)))


def typo_in_nuisance_param(s):
    nuisance = _first(s.nuisances, "nuisance")
    return _variant(s, nuisances=(dataclasses.replace(nuisance, param=TYPO), *s.nuisances[1:]))


def typo_in_required_channel(s):
    spec: ObservableSpec = s.observables[0]
    typo = dataclasses.replace(spec, requires=(TYPO,))
    return _variant(s, observables=(typo, *s.observables[1:]))


TYPOS = [
    typo_in_sweep_param,
    typo_in_sweep_observable,
    typo_in_time_series_channel,
    typo_in_case_param,
    typo_in_plan_option,
    typo_in_band_observable,
    typo_in_band_option,
    typo_in_band_param,
    typo_in_claim_vary,
    typo_in_claim_observable,
    typo_in_nuisance_param,
    typo_in_required_channel,
]


@pytest.mark.parametrize("make_typo", TYPOS, ids=lambda f: f.__name__)
@pytest.mark.parametrize("name", list(SCENARIOS))
def test_a_typo_in_any_declaration_is_refused_naming_it(name, make_typo):
    variant = make_typo(SCENARIOS[name])
    with pytest.raises(ValueError, match=rf"(?s)declares what it does not have.*'{TYPO}'"):
        check_declarations(variant)


def test_a_params_class_with_its_own_post_init_is_refused():
    scenario = SCENARIOS["pendulum"]

    @dataclasses.dataclass(frozen=True)
    class Params(scenario.params_type):
        def __post_init__(self):  # replaces the declared rules' checks
            pass

    with pytest.raises(ValueError, match="defines __post_init__"):
        check_declarations(_variant(scenario, params_type=Params))
