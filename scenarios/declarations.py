"""Every declaration of a scenario checked before any run.

A scenario is declarations: parameters, channels, observables, builders, bands, claims,
nuisances and its report plans. A name in one that the others do not know (a plan's sweep
of ``"rnage"``, a band for an observable that does not exist, a claim varying an option
the engine lacks) would otherwise surface late, as an error after many runs or as a check
that quietly matches nothing. :func:`check_declarations` reads them all at once and
raises one ValueError listing each problem with the known names; the registry and the
conformance suite call it for every scenario, plugins' included.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping
from typing import TYPE_CHECKING, Any

from ..engines import ENGINES
from .base import ChannelSpec, ObservableSpec, Scenario, ScenarioParams

if TYPE_CHECKING:
    from .plan import ReportPlan


def _unknown(kind: str, name: str, known: Iterable[str]) -> str:
    return f"unknown {kind} {name!r} (known: {', '.join(known) or 'none'})"


class _Problems:
    """The problems found so far, each prefixed with where it was found."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.found: list[str] = []
        self.params = scenario.params_type.field_names()
        self.channels = tuple(spec.name for spec in scenario.channels)
        self.observables = tuple(spec.name for spec in scenario.observables)
        self.engines = tuple(scenario.builders)

    def add(self, where: str, problem: str) -> None:
        self.found.append(f"{where}: {problem}")

    def name_in(self, where: str, kind: str, name: str, known: tuple[str, ...]) -> bool:
        if name in known:
            return True
        self.add(where, _unknown(kind, name, known))
        return False

    def attempt(self, where: str, action: Callable[[], Any]) -> None:
        """Run ``action`` (a constructor that validates), recording its ValueError."""
        try:
            action()
        except (ValueError, TypeError) as error:
            self.add(where, str(error))

    def params_mapping(self, where: str, values: Mapping[str, Any]) -> None:
        self.attempt(where, lambda: self.scenario.make_params(values))

    def options(self, where: str, engine: str, options: Mapping[str, Any]) -> None:
        if self.name_in(where, "engine", engine, tuple(ENGINES)):
            self.attempt(where, lambda: ENGINES[engine].check_options(options))

    def built_engine(self, where: str, engine: str) -> bool:
        """Whether ``engine`` has a builder here (a declaration for it needs one)."""
        return self.name_in(where, "engine", engine, self.engines)


def _check_params(problems: _Problems) -> None:
    params_type = problems.scenario.params_type
    where = f"params {params_type.__name__}"
    if not (isinstance(params_type, type) and issubclass(params_type, ScenarioParams)):
        problems.add(where, "params_type must be a ScenarioParams dataclass")
        return
    if "__post_init__" in vars(params_type):
        problems.add(
            where,
            "defines __post_init__, which replaces the checks of the declared rules: "
            "declare each rule in param(...) and rules across fields in validate()",
        )
    for f in dataclasses.fields(params_type):
        if "unit" not in f.metadata:
            problems.add(where, f"field {f.name!r} is not declared with param(...)")
    problems.params_mapping(f"{where} defaults", {})


def _check_specs(problems: _Problems) -> None:
    scenario = problems.scenario
    for kind, specs, spec_type in (
        ("channel", scenario.channels, ChannelSpec),
        ("observable", scenario.observables, ObservableSpec),
    ):
        names = [getattr(spec, "name", None) for spec in specs]
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            problems.add(f"{kind}s", f"repeated names {', '.join(map(str, repeated))}")
        for spec in specs:
            if not isinstance(spec, spec_type):
                problems.add(f"{kind}s", f"{spec!r} is not a {spec_type.__name__}")
    for spec in scenario.observables:
        for channel in spec.requires:
            problems.name_in(
                f"observable {spec.name!r} requires", "channel", channel, problems.channels
            )
    if not scenario.default_duration > 0:
        problems.add("default_duration", f"must be > 0, got {scenario.default_duration!r}")


def _check_engines(problems: _Problems) -> None:
    scenario = problems.scenario
    for engine, builder in scenario.builders.items():
        problems.name_in("builders", "engine", engine, tuple(ENGINES))
        if not callable(builder):
            problems.add("builders", f"the builder for {engine!r} is not callable")
    for engine in scenario.unsupported:
        problems.name_in("unsupported", "engine", engine, tuple(ENGINES))
        if engine in scenario.builders:
            problems.add("unsupported", f"{engine!r} has a builder and is declared unsupported")
    problems.params_mapping("conformance_params", scenario.conformance_params)
    for pair in scenario.equal_at_start:
        for channel in pair:
            problems.name_in("equal_at_start", "channel", channel, problems.channels)
    try:
        defaults = scenario.make_params({})
    except (ValueError, TypeError):
        return  # reported by the params check
    for channel in scenario.initial_channels(defaults):
        problems.name_in("initial_channels", "channel", channel, problems.channels)


def _check_bands(problems: _Problems) -> None:
    scenario = problems.scenario
    for index, band in enumerate(scenario.bands):
        where = f"band {index} ({band.observable}, {band.engine})"
        if band.scenario != scenario.name:
            problems.add(where, f"is declared for scenario {band.scenario!r}")
        problems.name_in(where, "observable", band.observable, problems.observables)
        if problems.built_engine(where, band.engine):
            problems.attempt(where, lambda band=band: _known_options(band.engine, band.options))
        for name in band.params:
            problems.name_in(where, "parameter", name, problems.params)
        claim_names = tuple(claim.name for claim in scenario.claims)
        if band.claim:
            problems.name_in(where, "claim", band.claim, claim_names)


def _known_options(engine: str, options: Mapping[str, Any]) -> None:
    """A band narrows on option values, which need not be one run's: check the names only."""
    known = {spec.name for spec in ENGINES[engine].options}
    for name in options:
        if name not in known:
            raise ValueError(_unknown(f"option of {engine}", name, sorted(known)))


def _check_claims(problems: _Problems) -> None:
    scenario = problems.scenario
    nuisances_known = all(n.param in problems.params for n in scenario.nuisances)
    claims = scenario.all_claims() if nuisances_known else scenario.claims
    names = [claim.name for claim in claims]
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        problems.add("claims", f"repeated names {', '.join(repeated)}")
    for claim in scenario.claims:
        where = f"claim {claim.name!r}"
        base = claim.base
        if claim.observable:
            problems.name_in(where, "observable", claim.observable, problems.observables)
        if not problems.built_engine(where, base.engine):
            continue
        problems.options(where, base.engine, base.options)
        problems.params_mapping(where, base.params)
        if claim.vary is not None:
            _check_vary(problems, where, base.engine, claim.vary.what)
    for nuisance in scenario.nuisances:
        where = f"nuisance {nuisance.param!r}"
        problems.name_in(where, "parameter", nuisance.param, problems.params)
        for engine in nuisance.engines:
            problems.built_engine(where, engine)
        for engine, options in nuisance.options.items():
            problems.options(where, engine, options)
        for observable in (*nuisance.observables, *nuisance.floor):
            problems.name_in(where, "observable", observable, problems.observables)
        problems.params_mapping(where, nuisance.case)


def _check_vary(problems: _Problems, where: str, engine: str, what: str) -> None:
    kind, _, name = what.partition(":")
    if kind == "param":
        problems.name_in(where, "parameter", name, problems.params)
    elif kind == "option":
        known = tuple(spec.name for spec in ENGINES[engine].options)
        problems.name_in(where, f"option of {engine}", name, known)
    elif what not in ("dt", "duration"):
        problems.add(where, f"varies {what!r}: 'dt', 'duration', 'param:NAME' or 'option:NAME'")


def _check_plan(problems: _Problems, plan: ReportPlan, label: str) -> None:
    modelled = (*problems.engines, *problems.scenario.unsupported)
    for engine, options in plan.option_sets:
        # A plan may run an engine that cannot express the scenario: the report says why.
        if problems.name_in(f"{label} option set", "engine", engine, modelled):
            problems.options(f"{label} option set", engine, options)
    cases = [*plan.cases, *plan.convergence_cases]
    if plan.figure_case is not None:
        cases.append(plan.figure_case)
    for case in cases:
        problems.params_mapping(f"{label} case {case.label!r}", case.params)
    for sweep in plan.sweeps:
        where = f"{label} sweep {sweep.title!r}"
        problems.name_in(where, "observable", sweep.observable, problems.observables)
        if problems.name_in(where, "parameter", sweep.param, problems.params):
            for value in sweep.values:
                problems.params_mapping(where, {**sweep.base, sweep.param: value})
        for engine, options in sweep.option_sets or ():
            if problems.built_engine(where, engine):
                problems.options(where, engine, options)
        if sweep.companion is not None:
            _check_companion(problems, where, sweep.companion, sweep.observable)
    for series in plan.time_series:
        where = f"{label} time series {series.title!r}"
        problems.name_in(where, "channel", series.channel, problems.channels)
        for case in series.cases:
            problems.params_mapping(f"{where} case {case.label!r}", case.params)
    if list(plan.dts) != sorted(plan.dts, reverse=True) or any(dt <= 0 for dt in plan.dts):
        problems.add(f"{label} dts", f"must be positive, largest first, got {plan.dts!r}")


def _check_companion(
    problems: _Problems, where: str, companion: tuple[str, str], observable: str
) -> None:
    from . import SCENARIOS  # the registry calls this module

    name, param = companion
    if problems.name_in(f"{where} companion", "scenario", name, tuple(SCENARIOS)):
        other = SCENARIOS[name]
        problems.name_in(f"{where} companion", "parameter", param, other.params_type.field_names())
        known = other.observable_names
        problems.name_in(f"{where} companion", "observable", observable, known)


def declaration_problems(scenario: Scenario, *, plans: bool = True) -> list[str]:
    """Every problem of ``scenario``'s declarations, each naming where and the known names;
    ``plans``: its report plans too (those of other scenarios' companions need the
    registry, so the registry checks plans after it is built)."""
    problems = _Problems(scenario)
    _check_params(problems)
    _check_specs(problems)
    _check_engines(problems)
    _check_bands(problems)
    _check_claims(problems)
    if plans:
        for quick in (False, True):
            label = "quick plan" if quick else "plan"
            try:
                plan = scenario.report_plan(quick=quick)
            except (ValueError, TypeError, KeyError) as error:
                problems.add(label, f"could not be built: {error}")
                continue
            _check_plan(problems, plan, label)
    return problems.found


def check_declarations(scenario: Scenario, *, plans: bool = True) -> None:
    """Raise ValueError listing every problem of ``scenario``'s declarations, if any."""
    found = declaration_problems(scenario, plans=plans)
    if found:
        raise ValueError(
            f"scenario {scenario.name!r} declares what it does not have:\n  " + "\n  ".join(found)
        )
