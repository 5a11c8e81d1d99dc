"""What a scenario is: parameters, channels, observables, reference, engine builders.

A scenario module holds one physical situation: a frozen parameter dataclass
that validates itself, the channels every engine must sample, the observables
compared with the exact reference from ``analytic/``, and one builder per engine
(the textbook integrators' builder is the scenario's ODE). An engine that cannot
express the scenario is listed in ``unsupported`` with the physical reason.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, NamedTuple

import numpy as np

from mechval.engines.base import ScenarioUnsupported


@dataclass(frozen=True)
class ChannelSpec:
    """One quantity sampled at every step."""

    name: str
    """Key in the trajectory, e.g. ``theta``."""
    unit: str
    """SI unit, e.g. ``rad``."""
    doc: str
    """What it is and how each engine measures it."""


@dataclass(frozen=True)
class ObservableSpec:
    """One number extracted from a trajectory and compared with the exact one."""

    name: str
    """Key in the records, e.g. ``period``."""
    unit: str
    """Unit of measured and reference values."""
    doc: str
    """Definition, as the report prints it."""
    convergence_floor: float | None = None
    """Errors below this are round-off, left out of order fits; None: never fitted."""
    convergence_ceiling: float | None = None
    """Errors above this have left the asymptotic range (a wrapped angle saturates at π),
    left out of order fits; None: no ceiling."""


class Comparison(NamedTuple):
    """An observable measured in a run beside its exact value; None where not available."""

    measured: float | None
    """Value extracted from the engine's trajectory."""
    reference: float | None
    """Exact value from ``analytic/``."""
    abs_error: float | None
    """|measured − reference| (wrapped for angles)."""
    rel_error: float | None
    """abs_error/|reference|; None where the reference is 0 or the ratio means nothing."""
    note: str = ""
    """Why a value is missing, or what a reader must know to read it."""

    @classmethod
    def unavailable(cls, why: str) -> Comparison:
        """The engine gives no channel this observable needs, or it does not apply: say why."""
        return cls(None, None, None, None, why)

    @classmethod
    def of(
        cls,
        measured: float,
        reference: float,
        abs_error: float | None = None,
        *,
        relative: bool = True,
        note: str = "",
    ) -> Comparison:
        """Compare ``measured`` with ``reference``; ``abs_error`` defaults to their distance."""
        measured, reference = float(measured), float(reference)
        if abs_error is None:
            abs_error = abs(measured - reference)
        abs_error = float(abs_error)
        rel_error = abs_error / abs(reference) if relative and reference != 0 else None
        return cls(measured, reference, abs_error, rel_error, note)


@dataclass
class Trajectory:
    """Channels sampled at times ``t_k = k dt``, k = 0..n_steps (rows aligned in time)."""

    times: np.ndarray
    """Sample times, s, shape (n,)."""
    values: np.ndarray
    """Channel values, shape (n, len(channels)); NaN where the engine gives none."""
    channels: tuple[str, ...]
    """Column names of ``values``."""
    model_info: dict[str, float] = field(default_factory=dict)
    """Facts of the built model that the reference needs (the bob's inertia, say)."""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[:, self.channels.index(name)]

    def has(self, name: str) -> bool:
        """Whether the engine measured channel ``name`` (it is present and not all NaN)."""
        return name in self.channels and not np.all(np.isnan(self[name]))


@dataclass(frozen=True)
class ScenarioParams:
    """Base of every scenario's parameters: build from a mapping of names to numbers."""

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the parameters, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]):
        """Parse ``values`` (strings from the CLI or numbers), naming a bad field.

        Raises:
            ValueError: an unknown name, a value that is not a finite number, or a
                value the scenario rejects.
        """
        known = cls.field_names()
        parsed = {}
        for name, raw in values.items():
            if name not in known:
                raise ValueError(f"unknown parameter {name!r} (parameters: {', '.join(known)})")
            try:
                number = float(raw)
            except (TypeError, ValueError):
                raise ValueError(f"parameter {name} must be a number, got {raw!r}") from None
            if not math.isfinite(number):
                raise ValueError(f"parameter {name} must be finite, got {raw!r}")
            parsed[name] = number
        return cls(**parsed)

    def as_dict(self) -> dict[str, float]:
        """The parameters as plain numbers, for records and JSON."""
        return dataclasses.asdict(self)

    @staticmethod
    def require_positive(name: str, value: float) -> None:
        """Raise naming ``name`` unless ``value`` > 0."""
        if not value > 0:
            raise ValueError(f"parameter {name} must be > 0, got {value!r}")


class Scenario(ABC):
    """One physical situation, written once, built in every engine that can express it."""

    name: ClassVar[str]
    """Registry key, e.g. ``pendulum``."""
    version: ClassVar[str]
    """Bumped whenever its models, channels or reference change; stored with each run."""
    summary: ClassVar[str]
    """One line for ``mechval list`` and the report."""
    params_type: ClassVar[type[ScenarioParams]]
    """The frozen dataclass of its parameters."""
    channels: ClassVar[tuple[ChannelSpec, ...]]
    """What every engine samples each step."""
    observables: ClassVar[tuple[ObservableSpec, ...]]
    """What is compared with the reference."""
    default_duration: ClassVar[float]
    """Simulated time of a run when the user gives none, s."""
    builders: ClassVar[Mapping[str, Callable]]
    """Engine name → builder; the builder's type is defined by that engine's adapter."""
    unsupported: ClassVar[Mapping[str, str]] = {}
    """Engine name → why the scenario cannot be expressed there."""

    @property
    def channel_names(self) -> tuple[str, ...]:
        """Names of :attr:`channels`, in row order."""
        return tuple(spec.name for spec in self.channels)

    @property
    def observable_names(self) -> tuple[str, ...]:
        """Names of :attr:`observables`."""
        return tuple(spec.name for spec in self.observables)

    def make_params(self, values: Mapping[str, Any] | None = None) -> ScenarioParams:
        """Validated parameters from user values, defaults for the rest."""
        return self.params_type.from_mapping(values or {})

    def builder(self, engine: str) -> Callable:
        """The builder for ``engine``, or :class:`ScenarioUnsupported` with the reason."""
        if engine in self.unsupported:
            raise ScenarioUnsupported(self.unsupported[engine])
        if engine not in self.builders:
            raise ScenarioUnsupported(f"scenario {self.name!r} has no model for engine {engine!r}")
        return self.builders[engine]

    def check_run(self, params: ScenarioParams, dt: float, duration: float) -> None:
        """Scenario-specific checks of a run's time step and duration (none by default)."""
        return None

    @abstractmethod
    def energy(self, params: ScenarioParams, trajectory: Trajectory) -> np.ndarray:
        """Total mechanical energy along the trajectory, J (for drift and blow-up)."""

    @abstractmethod
    def energy_scale(self, params: ScenarioParams) -> float:
        """A natural energy of the motion, J: drifts are quoted in its units."""

    @abstractmethod
    def compare(self, params: ScenarioParams, trajectory: Trajectory) -> dict[str, Comparison]:
        """Every observable of :attr:`observables`, measured and exact."""
