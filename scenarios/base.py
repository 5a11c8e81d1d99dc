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
from enum import StrEnum
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import numpy as np

from ..engines.base import Engine, ScenarioUnsupported, Simulation, plain_number

if TYPE_CHECKING:
    from ..engines.bullet_engine import BulletBuilder
    from ..engines.mujoco_engine import MujocoBuilder
    from ..engines.pymunk_engine import PymunkBuilder
    from ..engines.textbook import TextbookBuilder
    from .bands import Band
    from .claims import Claim, Nuisance
    from .plan import ReportPlan


@dataclass(frozen=True)
class ChannelSpec:
    """One quantity sampled at every step."""

    name: str
    """Key in the trajectory, e.g. ``theta``."""
    unit: str
    """SI unit, e.g. ``rad``."""
    doc: str
    """What it is and how each engine measures it."""
    absent: str = ""
    """Why a model that leaves it out (all NaN) has none, e.g. "the textbook ODE is in θ
    alone": the note of every observable that requires it."""


def column_indices(channels: tuple[ChannelSpec, ...], *names: str) -> tuple[int, ...]:
    """The columns of ``names`` in a trajectory of ``channels``, derived from the declared
    order, so that a reader's indices cannot drift from the channel list:
    ``X, VX = column_indices(CHANNELS, "x", "vx")``. ValueError naming an unknown one."""
    order = [spec.name for spec in channels]
    unknown = [name for name in names if name not in order]
    if unknown:
        raise ValueError(f"no channel {unknown[0]!r} (channels: {', '.join(order)})")
    return tuple(order.index(name) for name in names)


class Kind(StrEnum):
    """How an observable's error is formed and read."""

    RELATIVE = "relative"
    """A value with an exact reference: absolute and relative error (a period)."""
    DEVIATION = "deviation"
    """Already an error, e.g. max |x − x_exact|: reference 0, measured is the error."""
    ANGLE = "angle"
    """An angle: absolute error wrapped to [0, π], no relative error."""
    FLAG = "flag"
    """A yes/no or a category coded as a number: error 0 if it matches, else 1."""


@dataclass(frozen=True)
class Measurement:
    """What an observable's ``measure`` function is given: one run, and its reference."""

    params: ScenarioParams
    """The run's validated parameters."""
    trajectory: Trajectory
    """The sampled channels."""
    reference: Any
    """The scenario's exact reference for this run's model (:meth:`Scenario.reference`)."""
    scenario: Scenario
    """The scenario, for its energy and helpers."""


@dataclass(frozen=True)
class ObservableSpec:
    """One number extracted from a trajectory and compared with the exact one, declared
    so that the runner, the store, the order fits and the report treat every observable
    alike."""

    name: str
    """Key in the records, e.g. ``period``."""
    unit: str
    """Unit of measured and reference values."""
    doc: str
    """Definition, as the report prints it."""
    measure: Callable[[Measurement], Comparison]
    """Measures the observable in one run (with :mod:`mechval.scenarios.measure`)."""
    kind: Kind = Kind.RELATIVE
    """How its error is formed and read."""
    requires: tuple[str, ...] = ()
    """Channels it needs; where a model leaves one out, the observable is unavailable with
    that channel's ``absent`` reason and ``measure`` is not called."""
    convergence_floor: float | None = None
    """Errors below this are round-off, left out of order fits; None: never fitted."""
    convergence_ceiling: float | None = None
    """Errors above this have left the asymptotic range (a wrapped angle saturates at π),
    left out of order fits; None: no ceiling."""
    saturation: float | None = None
    """Largest error (relative for RELATIVE, absolute otherwise) for which an order fit is
    taken as asymptotic; the report flags fits above it. None: no such limit."""
    reference_bound: Callable[[Measurement, Comparison], float] | None = None
    """The reference's own error bound, in the observable's unit, from the run and its
    comparison (a quadrature's tolerance: :func:`quadrature_bound`; a deviation from an
    exact curve: that curve's rounding, :func:`curve_bound`); None: the reference is a
    closed form, good to :data:`CLOSED_FORM_ULPS` ulps (:func:`closed_form_bound`)."""

    @property
    def fitted(self) -> bool:
        """Whether order fits in dt are made for it."""
        return self.convergence_floor is not None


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
    reference_bound: float | None = None
    """Bound on the reference's own error, in the observable's unit (absolute); None where
    there is no reference (unavailable) or it was stored by a mechval that kept none."""

    @classmethod
    def unavailable(cls, why: str) -> Comparison:
        """The engine gives no channel this observable needs, or it does not apply: say why."""
        return cls(None, None, None, None, why)

    @classmethod
    def of(
        cls, measured: float, reference: float, *, kind: Kind = Kind.RELATIVE, note: str = ""
    ) -> Comparison:
        """Compare ``measured`` with ``reference`` as an observable of ``kind`` does."""
        measured, reference = float(measured), float(reference)
        if kind is Kind.ANGLE:
            abs_error = abs((measured - reference + math.pi) % (2 * math.pi) - math.pi)
        elif kind is Kind.FLAG:
            abs_error = 0.0 if measured == reference else 1.0
        else:
            abs_error = abs(measured - reference)
        relative = kind is Kind.RELATIVE and reference != 0
        rel_error = abs_error / abs(reference) if relative else None
        return cls(measured, reference, abs_error, rel_error, note)


CLOSED_FORM_ULPS = 8
"""Ulps of its value a closed-form reference is taken to be good to: a few roundings of
libm and scipy.special (elliptic integrals, square roots), each within 1-2 ulps."""


def closed_form_bound(comparison: Comparison) -> float:
    """The rounding of a closed-form reference: :data:`CLOSED_FORM_ULPS` ulps of the larger
    of |reference| and |measured| (a deviation's reference is 0: its compared curve is
    of the measured deviation's size or smaller, rounded at that size); 0 for a flag."""
    if comparison.measured is None or comparison.reference is None:
        return 0.0
    size = max(abs(comparison.measured), abs(comparison.reference))
    return CLOSED_FORM_ULPS * math.ulp(size) if math.isfinite(size) else math.inf


def quadrature_bound(relative_tolerance: float) -> Callable[[Measurement, Comparison], float]:
    """The bound of a reference computed by adaptive quadrature asked for
    ``relative_tolerance`` (scipy's ``quad`` warns where it cannot reach it): that
    tolerance times |reference|, and never below :func:`closed_form_bound`."""

    def bound(run: Measurement, comparison: Comparison) -> float:
        if comparison.reference is None:
            return 0.0
        quadrature = relative_tolerance * abs(comparison.reference)
        return max(quadrature, closed_form_bound(comparison))

    return bound


def curve_bound(
    scale: Callable[[Measurement], float],
) -> Callable[[Measurement, Comparison], float]:
    """The bound of a deviation from an exact curve (or a conservation law) evaluated in
    floating point: :data:`CLOSED_FORM_ULPS` ulps of the curve's largest size,
    ``scale(run)`` in the observable's unit (the deviation itself is far smaller)."""

    def bound(run: Measurement, comparison: Comparison) -> float:
        return max(CLOSED_FORM_ULPS * math.ulp(abs(scale(run))), closed_form_bound(comparison))

    return bound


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


def with_reference_bound(
    spec: ObservableSpec, run: Measurement, comparison: Comparison
) -> Comparison:
    """``comparison`` with its reference's error bound filled in from ``spec`` (left as it
    is where the measure function set one, or where there is no reference)."""
    if comparison.reference_bound is not None or comparison.reference is None:
        return comparison
    if spec.kind is Kind.FLAG:
        return comparison._replace(reference_bound=0.0)  # a category is exact or not
    if spec.reference_bound is None:
        return comparison._replace(reference_bound=closed_form_bound(comparison))
    return comparison._replace(reference_bound=float(spec.reference_bound(run, comparison)))


def param(
    default: float,
    unit: str,
    doc: str,
    *,
    integer: bool = False,
    positive: bool = False,
    nonnegative: bool = False,
    at_least: float | None = None,
    between: tuple[float, float] | None = None,
    open_high: bool = False,
) -> Any:
    """A scenario parameter: its default, SI unit and meaning (``mechval list`` prints them),
    and the rule its value must keep, checked when the parameters are made (a ValueError
    naming the field and the value): ``positive`` (> 0), ``nonnegative`` (>= 0),
    ``at_least`` a minimum, ``between`` (low, high) inclusive (high open with ``open_high``).

    ``integer`` parameters (a number of track pieces) must be whole numbers and are
    stored as ints.
    """
    rule = {
        "positive": positive,
        "nonnegative": nonnegative,
        "at_least": at_least,
        "between": between,
        "open_high": open_high,
    }
    return field(
        default=default, metadata={"unit": unit, "doc": doc, "integer": integer, "rule": rule}
    )


@dataclass(frozen=True)
class ScenarioParams:
    """Base of every scenario's parameters: build from a mapping of names to numbers.

    Declare each field with :func:`param`, with the rule its value keeps (``positive=True``);
    rules across fields go in :meth:`validate`, with the ``require_*`` helpers, which raise
    ``ValueError`` naming the field and the value. A subclass does not define
    ``__post_init__`` (the scenario check refuses it): this one runs both.
    """

    def __post_init__(self):
        for f in dataclasses.fields(self):
            rule = f.metadata.get("rule")
            if rule:
                self._check_rule(f.name, getattr(self, f.name), rule)
        self.validate()

    def validate(self) -> None:
        """Rules that involve several parameters (none by default): raise ValueError."""
        return None

    @classmethod
    def _check_rule(cls, name: str, value: float, rule: Mapping[str, Any]) -> None:
        if rule["positive"]:
            cls.require_positive(name, value)
        if rule["nonnegative"]:
            cls.require_nonnegative(name, value)
        if rule["at_least"] is not None:
            cls.require_at_least(name, value, rule["at_least"])
        if rule["between"] is not None:
            low, high = rule["between"]
            cls.require_between(name, value, low, high, open_high=rule["open_high"])

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the parameters, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def describe(cls) -> list[dict[str, Any]]:
        """Each parameter's name, default, unit and meaning, in declaration order."""
        return [
            {
                "name": f.name,
                "default": f.default,
                "unit": f.metadata.get("unit", ""),
                "doc": f.metadata.get("doc", ""),
            }
            for f in dataclasses.fields(cls)
        ]

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]):
        """Parse ``values`` (strings from the CLI or numbers), naming a bad field.

        Raises:
            ValueError: an unknown name, a value that is not a finite number (or not a
                whole number where one is needed), or a value the scenario rejects.
        """
        fields = {f.name: f for f in dataclasses.fields(cls)}
        parsed = {}
        for name, raw in values.items():
            if name not in fields:
                raise ValueError(f"unknown parameter {name!r} (parameters: {', '.join(fields)})")
            try:
                number = plain_number(raw)
            except (TypeError, ValueError):
                raise ValueError(f"parameter {name} must be a number, got {raw!r}") from None
            if not math.isfinite(number):
                raise ValueError(f"parameter {name} must be finite, got {raw!r}")
            if fields[name].metadata.get("integer"):
                if number != int(number):
                    raise ValueError(f"parameter {name} must be a whole number, got {raw!r}")
                number = int(number)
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

    @staticmethod
    def require_nonnegative(name: str, value: float) -> None:
        """Raise naming ``name`` unless ``value`` >= 0."""
        if not value >= 0:
            raise ValueError(f"parameter {name} must be >= 0, got {value!r}")

    @staticmethod
    def require_between(
        name: str, value: float, low: float, high: float, *, open_high: bool = False
    ) -> None:
        """Raise naming ``name`` unless low <= value <= high (< high if ``open_high``)."""
        inside = low <= value < high if open_high else low <= value <= high
        if not inside:
            bracket = ")" if open_high else "]"
            raise ValueError(
                f"parameter {name} must be in [{low:g}, {high:g}{bracket}, got {value!r}"
            )

    @staticmethod
    def require_at_least(name: str, value: float, minimum: float) -> None:
        """Raise naming ``name`` unless ``value`` >= ``minimum``."""
        if not value >= minimum:
            raise ValueError(f"parameter {name} must be >= {minimum:g}, got {value!r}")


@dataclass(frozen=True)
class Builders(Mapping[str, Callable]):
    """A scenario's model in each engine, each of that engine's builder protocol (its
    adapter says how it is called); read as a mapping of engine name to builder, the
    engines without one left out. ``others``: builders for plugin engines, by name."""

    mujoco: MujocoBuilder | None = None
    bullet: BulletBuilder | None = None
    pymunk: PymunkBuilder | None = None
    textbook: TextbookBuilder | None = None
    others: Mapping[str, Callable] = field(default_factory=dict)

    def _present(self) -> dict[str, Callable]:
        named = {
            "mujoco": self.mujoco,
            "bullet": self.bullet,
            "pymunk": self.pymunk,
            "textbook": self.textbook,
        }
        return {name: b for name, b in {**named, **self.others}.items() if b is not None}

    def __getitem__(self, engine: str) -> Callable:
        return self._present()[engine]

    def __iter__(self):
        return iter(self._present())

    def __len__(self) -> int:
        return len(self._present())


class Scenario(ABC):
    """One physical situation, written once, built in every engine that can express it.

    A subclass declares its params, channels and observables (each observable with the
    function that measures it), one builder per engine, the exact reference
    (:meth:`reference`), its energy for drift and blow-up checks, and its report plan.
    The generic :meth:`compare` does the rest.
    """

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
    builders: ClassVar[Builders | Mapping[str, Callable]]
    """Engine name → builder (:class:`Builders`, typed by each engine's protocol)."""
    unsupported: ClassVar[Mapping[str, str]] = {}
    """Engine name → why the scenario cannot be expressed there, whatever the params."""
    bands: ClassVar[tuple[Band, ...]] = ()
    """Its tolerance bands, first match wins (:mod:`mechval.scenarios.bands`)."""
    claims: ClassVar[tuple[Claim, ...]] = ()
    """Its report's explanations as checked claims (:mod:`mechval.scenarios.claims`)."""
    nuisances: ClassVar[tuple[Nuisance, ...]] = ()
    """Its modelling choices that are not physics, each held in a parameter."""
    conformance_params: ClassVar[Mapping[str, float]] = {}
    """Parameters whose initial state gives every channel a value of its own (zeros
    aside), so that the conformance suite's check of row 0 fails on two swapped channels."""
    equal_at_start: ClassVar[tuple[tuple[str, str], ...]] = ()
    """Pairs of channels equal at t = 0 whatever the parameters (a straight string's length
    and its end's height), which that check cannot tell apart."""

    def all_claims(self) -> tuple[Claim, ...]:
        """Its declared claims, then those generated for its nuisances."""
        defaults = {row["name"]: row["default"] for row in self.params_type.describe()}
        generated = tuple(
            claim
            for nuisance in self.nuisances
            for claim in nuisance.claims(defaults[nuisance.param])
        )
        return (*self.claims, *generated)

    @property
    def channel_names(self) -> tuple[str, ...]:
        """Names of :attr:`channels`, in row order."""
        return tuple(spec.name for spec in self.channels)

    @property
    def observable_names(self) -> tuple[str, ...]:
        """Names of :attr:`observables`."""
        return tuple(spec.name for spec in self.observables)

    def channel(self, name: str) -> ChannelSpec:
        """The channel called ``name``; ValueError naming the known ones otherwise."""
        return self._named("channel", name, self.channels)

    def observable(self, name: str) -> ObservableSpec:
        """The observable called ``name``; ValueError naming the known ones otherwise."""
        return self._named("observable", name, self.observables)

    def _named(self, kind: str, name: str, declared: tuple) -> Any:
        for spec in declared:
            if spec.name == name:
                return spec
        known = ", ".join(spec.name for spec in declared)
        raise ValueError(f"scenario {self.name!r} has no {kind} {name!r} ({kind}s: {known})")

    def make_params(self, values: Mapping[str, Any] | None = None) -> ScenarioParams:
        """Validated parameters from user values, defaults for the rest."""
        return self.params_type.from_mapping(values or {})

    def unsupported_reason(
        self, engine: str, params: ScenarioParams, options: Mapping[str, Any]
    ) -> str | None:
        """Why ``engine`` with ``options`` cannot express these ``params``; None if it can.

        Override to add reasons that depend on the parameters or options (pymunk slides
        along its one horizontal axis only, say); call this base for the static ones.
        """
        if engine in self.unsupported:
            return self.unsupported[engine]
        if engine not in self.builders:
            return f"scenario {self.name!r} has no model for engine {engine!r}"
        return None

    def builder(self, engine: str) -> Callable:
        """The builder for ``engine``, or :class:`ScenarioUnsupported` with the reason."""
        if engine in self.unsupported:
            raise ScenarioUnsupported(self.unsupported[engine])
        if engine not in self.builders:
            raise ScenarioUnsupported(f"scenario {self.name!r} has no model for engine {engine!r}")
        return self.builders[engine]

    def open(
        self, engine: Engine, params: ScenarioParams, dt: float, options: Mapping[str, Any]
    ) -> Simulation:
        """Build this scenario with ``params`` in ``engine`` at time step ``dt`` under its
        checked ``options``.

        Raises:
            EngineNotInstalled: the engine's package is missing.
            ScenarioUnsupported: the scenario cannot be expressed in this engine.
        """
        return engine.open(self.builder(engine.name), params, dt, options, self.channel_names)

    def check_run(
        self,
        params: ScenarioParams,
        dt: float,
        duration: float,
        engine: str,
        options: Mapping[str, Any],
    ) -> None:
        """Scenario-specific checks of a run before any engine is built (none by default):
        raise ValueError naming the field and value where ``dt`` cannot resolve what the
        model with these options must resolve (a contact's oscillation, say)."""
        return None

    @abstractmethod
    def reference(self, params: ScenarioParams, model_info: Mapping[str, float]) -> Any:
        """The exact solution for ``params`` and the built model's facts, from ``analytic/``;
        handed to every observable's ``measure`` as ``Measurement.reference``."""

    @abstractmethod
    def initial_channels(self, params: ScenarioParams) -> Mapping[str, float]:
        """Exact values of channels at t = 0, which row 0 of every model that measures
        them must hold (the conformance tests check it): the initial state as built."""

    @abstractmethod
    def energy(self, params: ScenarioParams, trajectory: Trajectory) -> np.ndarray:
        """Total mechanical energy along the trajectory, J (for drift and blow-up)."""

    @abstractmethod
    def energy_scale(self, params: ScenarioParams) -> float:
        """A natural energy of the motion, J: drifts are quoted in its units."""

    @abstractmethod
    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Which runs the report makes and which figures it draws (quick: a small plan with
        short runs, for tests)."""

    def compare(self, params: ScenarioParams, trajectory: Trajectory) -> dict[str, Comparison]:
        """Every observable of :attr:`observables`, measured and exact.

        An observable whose required channel the model leaves out is unavailable, with
        that channel's ``absent`` reason; the others are measured by their ``measure``.
        """
        reference = self.reference(params, trajectory.model_info)
        context = Measurement(params, trajectory, reference, self)
        results = {}
        for spec in self.observables:
            missing = [name for name in spec.requires if not trajectory.has(name)]
            if missing:
                why = self.channel(missing[0]).absent or f"this model has no {missing[0]} channel"
                results[spec.name] = Comparison.unavailable(why)
            else:
                results[spec.name] = with_reference_bound(spec, context, spec.measure(context))
        return results

    state_violation_reason: ClassVar[str] = "the state is no longer physical"
    """What :meth:`state_violation` flags, in words, for the run's divergence message."""

    def state_violation(self, params: ScenarioParams, trajectory: Trajectory) -> np.ndarray | None:
        """Per row, whether the state is no longer the scenario's (a rod stretched to many
        times its length, say), which energy alone can miss; None: no such check (default).

        A run is judged diverged at the first flagged row, with :attr:`state_violation_reason`.
        """
        return None
