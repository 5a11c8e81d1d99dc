"""The report's suite: which runs each scenario's report plan asks for.

A suite is a plan, not results: the report reads every number back from the
results store and uses the suite only to know which stored run belongs to which
table or figure. Each scenario's :meth:`~mechval.scenarios.base.Scenario.report_plan`
says what to run (:mod:`mechval.scenarios.plan`); :func:`plan_suites` turns the
plans into one list of runs, each once, for one sweep over every scenario.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from mechval.engines import ENGINES
from mechval.records import option_label as option_label  # its home is mechval.records
from mechval.runner import RunSpec, make_spec
from mechval.scenarios import SCENARIOS, Scenario, get_scenario
from mechval.scenarios.plan import Case, ReportPlan, Sweep


@dataclass(frozen=True)
class OptionSet:
    """One engine with one fully resolved set of options."""

    engine: str
    """Engine name."""
    options: Mapping[str, Any]
    """Every option of the engine (defaults filled in)."""

    @property
    def key(self) -> str:
        """Canonical identity: the engine and its options as JSON."""
        return f"{self.engine} {json.dumps(dict(self.options), sort_keys=True)}"

    @property
    def label(self) -> str:
        """Short name for tables and legends, e.g. ``mujoco RK4``, ``bullet maximal``."""
        return option_label(self.engine, self.options)

    @property
    def is_default(self) -> bool:
        """Whether these are the engine's default profile."""
        return dict(self.options) == ENGINES[self.engine].default_options()

    @classmethod
    def of(cls, spec: RunSpec) -> OptionSet:
        """The option set of a run."""
        return cls(spec.engine, dict(spec.options))


def resolve_option_sets(requested: Iterable[tuple[str, Mapping[str, Any]]]) -> list[OptionSet]:
    """The requested (engine, options) pairs resolved with each engine's ``check_options``,
    without duplicates, in the order given (the textbook default is symplectic Euler, so
    ``("textbook", {})`` and ``("textbook", {"method": "symplectic_euler"})`` are one)."""
    unique: dict[str, OptionSet] = {}
    for engine, options in requested:
        option_set = OptionSet(engine, ENGINES[engine].check_options(options))
        unique.setdefault(option_set.key, option_set)
    return list(unique.values())


def params_key(params: Mapping[str, Any]) -> str:
    """Canonical JSON of resolved params, as :meth:`RunSpec.params_key` forms it."""
    return json.dumps(dict(params), sort_keys=True)


@dataclass(frozen=True)
class Suite:
    """The runs of one scenario's report and what each table and figure takes from them."""

    scenario: Scenario
    """The scenario."""
    plan: ReportPlan
    """Its report plan."""
    option_sets: tuple[OptionSet, ...]
    """The plan's option sets, resolved and deduplicated, in report order."""

    @classmethod
    def of(cls, scenario: Scenario, *, quick: bool = False) -> Suite:
        """The suite of ``scenario``'s report plan."""
        plan = scenario.report_plan(quick=quick)
        return cls(scenario, plan, tuple(resolve_option_sets(plan.option_sets)))

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self.scenario.name

    def params(self, overrides: Mapping[str, Any]) -> dict[str, Any]:
        """A run's params: the scenario's defaults overridden by ``overrides``."""
        return self.scenario.make_params(overrides).as_dict()

    def key(self, overrides: Mapping[str, Any]) -> str:
        """The canonical key of the run params of ``overrides``."""
        return params_key(self.params(overrides))

    def sweep_overrides(self, sweep: Sweep, value: float) -> dict[str, Any]:
        """The params of the sweep's run at ``value`` (overrides of the defaults)."""
        return {**sweep.base, sweep.param: value}

    def sweep_option_sets(self, sweep: Sweep) -> tuple[OptionSet, ...]:
        """The option sets of ``sweep``: its own, or every option set of the plan."""
        if sweep.option_sets is None:
            return self.option_sets
        return tuple(resolve_option_sets(sweep.option_sets))

    def all_option_sets(self) -> tuple[OptionSet, ...]:
        """The plan's option sets, then those that only a sweep runs, in report order."""
        ordered = list(self.option_sets)
        for sweep in self.plan.sweeps:
            ordered += [s for s in self.sweep_option_sets(sweep) if s not in ordered]
        return tuple(ordered)

    def specs(self) -> list[RunSpec]:
        """Every run of the plan, each once: table cases, the figure case and every sweep's
        values at ``plan.dt``, the convergence cases at every ``plan.dts``."""
        plan = self.plan
        planned: dict[tuple, RunSpec] = {}
        at_dt = [case.params for case in plan.cases]
        if plan.figure_case is not None:
            at_dt.append(plan.figure_case.params)
        at_dt += [case.params for case in self.series_cases()]
        for option_set in self.option_sets:
            for overrides in at_dt:
                self._add(planned, option_set, overrides, plan.dt)
            for case in plan.convergence_cases:
                for dt in plan.dts:
                    self._add(planned, option_set, case.params, dt)
        for sweep in plan.sweeps:
            for option_set in self.sweep_option_sets(sweep):
                for value in sweep.values:
                    self._add(planned, option_set, self.sweep_overrides(sweep, value), plan.dt)
        return list(planned.values())

    def _add(
        self, planned: dict, option_set: OptionSet, overrides: Mapping[str, Any], dt: float
    ) -> None:
        key = (option_set.key, self.key(overrides), dt)
        if key not in planned:
            planned[key] = make_spec(
                self.name,
                option_set.engine,
                dt=dt,
                duration=self.plan.duration,
                params=overrides,
                options=option_set.options,
            )

    def series_cases(self) -> tuple[Case, ...]:
        """The cases the time series draw in their own panels, each once, in plan order."""
        found: list[Case] = []
        for series in self.plan.time_series:
            found += [case for case in series.cases if case not in found]
        return tuple(found)

    def keeps_trajectory(self, spec: RunSpec) -> bool:
        """Whether ``spec`` is a run the figures plot over time: the figure case or a time
        series' own case, at plan.dt."""
        kept = list(self.series_cases())
        if self.plan.figure_case is not None:
            kept.append(self.plan.figure_case)
        return (
            spec.scenario == self.name
            and spec.dt == self.plan.dt
            and any(spec.params_key() == self.key(case.params) for case in kept)
        )

    def label_of(self, params: Mapping[str, Any]) -> str:
        """How the report names a run's params: its case's label, or the sweep point."""
        key = params_key(params)
        plan = self.plan
        cases = (*plan.cases, *plan.convergence_cases, *self.series_cases())
        if plan.figure_case is not None:
            cases += (plan.figure_case,)
        for case in cases:
            if self.key(case.params) == key:
                return case.label
        for sweep in plan.sweeps:
            for value in sweep.values:
                if self.key(self.sweep_overrides(sweep, value)) == key:
                    return f"{sweep.title}: {sweep.param} = {value:g}"
        return ", ".join(f"{name} = {value:g}" for name, value in params.items())


@dataclass(frozen=True)
class Unplanned:
    """A selected scenario the report could not plan, and why."""

    name: str
    """The scenario's name."""
    reason: str
    """Why it has no suite (no report plan, or the plan failed)."""


def plan_suites(
    names: Sequence[str] | None = None, *, quick: bool = False
) -> tuple[list[Suite], list[Unplanned]]:
    """The suites of the scenarios ``names`` (every registered scenario if None), and the
    scenarios that could not be planned with the reason (a scenario may be mid-change)."""
    suites, unplanned = [], []
    for name in names or list(SCENARIOS):
        scenario = get_scenario(name)
        try:
            suite = Suite.of(scenario, quick=quick)
            suite.specs()  # a case the scenario rejects fails here, not in the sweep
        except NotImplementedError as error:
            unplanned.append(Unplanned(name, str(error)))
            continue
        except Exception as error:  # a broken plan must not take the other scenarios down
            unplanned.append(
                Unplanned(name, f"its report plan failed: {type(error).__name__}: {error}")
            )
            continue
        suites.append(suite)
    return suites, unplanned


def all_specs(suites: Sequence[Suite]) -> list[RunSpec]:
    """Every run of every suite, for one sweep."""
    return [spec for suite in suites for spec in suite.specs()]


def trajectory_keeper(suites: Sequence[Suite]) -> Callable[[RunSpec], bool]:
    """Whether a run of any of ``suites`` keeps its trajectory."""
    by_name = {suite.name: suite for suite in suites}

    def keeps(spec: RunSpec) -> bool:
        suite = by_name.get(spec.scenario)
        return suite is not None and suite.keeps_trajectory(spec)

    return keeps
