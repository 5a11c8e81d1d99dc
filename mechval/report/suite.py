"""The report's default suite: which pendulum runs it makes, and which keep trajectories.

The suite is a plan, not results: the report reads every number back from the
results store and uses the plan only to know which stored runs belong to which
table or figure (the amplitude sweep, the dt sweeps, the figure case).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from mechval.engines import ENGINES
from mechval.engines.textbook import METHODS
from mechval.runner import RunSpec, make_spec

SCENARIO = "pendulum"
"""The one scenario the report covers for now."""

PHYSICS = {"length": 1.0, "mass": 1.0, "g": 9.81}
"""l = 1 m, m = 1 kg, g = 9.81 m/s² for every run."""

ROTATION_OMEGA0 = 10.0
"""θ̇0 of the rotation case, rad/s (from θ0 = 0): e ≈ 4.1, well above the separatrix."""

REQUESTED_OPTION_SETS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("mujoco", {}),
    ("mujoco", {"integrator": "RK4"}),
    ("bullet", {}),
    ("bullet", {"coordinates": "maximal"}),
    ("pymunk", {}),
    ("textbook", {}),
    *(("textbook", {"method": method}) for method in METHODS),
)
"""Each engine's default profile, then the variants the report compares; duplicates
(the textbook default is symplectic Euler) are dropped once resolved."""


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


def option_label(engine: str, options: Mapping[str, Any]) -> str:
    """``engine``, the value of its first choice option (the integrator, the coordinates),
    then any other option that differs from the default profile."""
    parts = [engine]
    first_choice = next((spec for spec in ENGINES[engine].options if spec.choices), None)
    for spec in ENGINES[engine].options:
        value = options.get(spec.name, spec.default)
        if spec is first_choice:
            parts.append(str(value))
        elif value != spec.default:
            parts.append(str(value) if spec.choices else f"{spec.name}={value:g}")
    return " ".join(parts)


def option_sets(
    requested: Sequence[tuple[str, Mapping[str, Any]]] = REQUESTED_OPTION_SETS,
) -> list[OptionSet]:
    """The requested option sets, resolved and without duplicates, in the order given."""
    unique: dict[str, OptionSet] = {}
    for engine, options in requested:
        option_set = OptionSet(engine, ENGINES[engine].check_options(options))
        unique.setdefault(option_set.key, option_set)
    return list(unique.values())


@dataclass(frozen=True)
class Case:
    """One physical case: the initial conditions, with l, m, g from :data:`PHYSICS`."""

    theta0: float
    """Initial angle from the downward vertical, rad."""
    omega0: float = 0.0
    """Initial angular velocity, rad/s."""

    @property
    def params(self) -> dict[str, float]:
        """Every scenario parameter of the case."""
        return {**PHYSICS, "theta0": self.theta0, "omega0": self.omega0}

    @property
    def label(self) -> str:
        """Which regime and initial conditions, as the report names the case."""
        if self.omega0 == 0.0:
            return f"oscillation θ0 = {self.theta0:g} rad"
        separatrix = 2 * math.sqrt(PHYSICS["g"] / PHYSICS["length"])
        if self.theta0 == 0.0 and self.omega0 == separatrix:
            return "separatrix θ̇0 = 2√(g/l)"
        return f"rotation θ0 = {self.theta0:g}, θ̇0 = {self.omega0:g} rad/s"

    def matches(self, params: Mapping[str, float]) -> bool:
        """Whether stored ``params`` are this case's (JSON keeps floats exactly)."""
        return all(params.get(name) == value for name, value in self.params.items())


SEPARATRIX = Case(0.0, 2 * math.sqrt(PHYSICS["g"] / PHYSICS["length"]))
"""θ0 = 0 with exactly the energy of the upright position: θ → π only as t → ∞."""

ROTATION = Case(0.0, ROTATION_OMEGA0)
"""A full rotation, one turn every 0.709 s."""


@dataclass(frozen=True)
class Suite:
    """The runs of one report and what each table and figure takes from them."""

    option_sets: tuple[OptionSet, ...]
    """Engines and their options, in report order."""
    amplitudes: tuple[float, ...]
    """θ0 of the oscillation cases of the amplitude sweep, rad."""
    extra_cases: tuple[Case, ...]
    """The rotation and the separatrix, run beside the amplitude sweep."""
    amplitude_dt: float
    """Time step of the amplitude sweep (the finest of the dt sweep), s."""
    dts: tuple[float, ...]
    """Time steps of the convergence sweep, s, largest first."""
    convergence_cases: tuple[Case, ...]
    """The cases swept in dt."""
    table_cases: tuple[Case, ...]
    """The cases of the observable table."""
    figure_case: Case
    """The case whose trajectories the energy and tension figures plot."""
    duration: float
    """Simulated time of every run, s."""

    @property
    def amplitude_cases(self) -> tuple[Case, ...]:
        """Every case run at :attr:`amplitude_dt`."""
        return tuple(Case(theta0) for theta0 in self.amplitudes) + self.extra_cases

    def specs(self) -> list[RunSpec]:
        """Every run, each once: the dt sweeps reuse the amplitude sweep's finest runs."""
        planned: dict[tuple, RunSpec] = {}
        for option_set in self.option_sets:
            for case in self.amplitude_cases:
                self._add(planned, option_set, case, self.amplitude_dt)
            for case in self.convergence_cases:
                for dt in self.dts:
                    self._add(planned, option_set, case, dt)
        return list(planned.values())

    def _add(self, planned: dict, option_set: OptionSet, case: Case, dt: float) -> None:
        key = (option_set.key, case, dt)
        if key not in planned:
            planned[key] = make_spec(
                SCENARIO,
                option_set.engine,
                dt=dt,
                duration=self.duration,
                params=case.params,
                options=option_set.options,
            )

    def keeps_trajectory(self, spec: RunSpec) -> bool:
        """Whether ``spec`` is a run the figures plot over time (the figure case, finest dt)."""
        return spec.dt == self.amplitude_dt and self.figure_case.matches(spec.params)


def default_suite(*, quick: bool = False) -> Suite:
    """The report's suite; ``quick`` is a small one with short runs, for tests.

    Full: 8 amplitudes from 0.1 to 3.1 rad, the rotation and the separatrix at
    dt = 0.001 s, and dt in (0.02, 0.01, 0.005, 0.002, 0.001) s for θ0 = 1 and the
    rotation, 20 s each, for every option set. Quick: 3 amplitudes at dt = 0.005 s,
    dt in (0.02, 0.01, 0.005) s, 5 s each.
    """
    if quick:
        amplitudes: tuple[float, ...] = (0.5, 1.0, 2.0)
        dts: tuple[float, ...] = (0.02, 0.01, 0.005)
        duration = 5.0
    else:
        amplitudes = (0.1, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.1)
        dts = (0.02, 0.01, 0.005, 0.002, 0.001)
        duration = 20.0
    oscillation = Case(1.0)
    return Suite(
        option_sets=tuple(option_sets()),
        amplitudes=amplitudes,
        extra_cases=(ROTATION, SEPARATRIX),
        amplitude_dt=min(dts),
        dts=dts,
        convergence_cases=(oscillation, ROTATION),
        table_cases=(oscillation, ROTATION, SEPARATRIX),
        figure_case=Case(2.0),
        duration=duration,
    )
