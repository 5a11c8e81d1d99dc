"""Claims: every sentence that states a cause or a scaling, with the runs that check it.

A report's explanations ("first order in dt", "independent of the solver tolerance",
"the loss grows with the number of pieces") are claims about the engines. Each is
declared here, beside its scenario, as data: the runs it compares (one option,
parameter or dt changed from a base run) and what it expects of them (unchanged within
x, a log-log slope, a ratio in a range, a sign). ``mechval claims`` runs them
(:mod:`mechval.claims`), the report prints each beside its evidence, and the tests fail
on a refuted one. Nothing here imports the harness: a claim is how the scenario asks.

A modelling choice that is not physics (a rotor's inertia, a body's size, a track
piece's thickness) is a :class:`Nuisance`: the harness scales it by 10 and 1/10 and
checks the headline errors do not move by more than 10 % (a claim generated for it),
unless the scenario declares the sensitivity a finding of the engine.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

CONFIRMED = "confirmed"
REFUTED = "refuted"
FINDING = "finding"
"""A sensitivity the scenario reports as the engine's (no expectation to meet)."""


@dataclass(frozen=True)
class Setup:
    """One run of a claim: the engine, dt and what differs from the scenario's defaults."""

    engine: str
    """Engine name."""
    dt: float
    """Time step, s."""
    duration: float | None = None
    """Simulated time, s; None: the scenario's default duration."""
    params: Mapping[str, float] = field(default_factory=dict)
    """Parameters that differ from the scenario's defaults."""
    options: Mapping[str, Any] = field(default_factory=dict)
    """Engine options that differ from its default profile."""

    def with_value(self, what: str, value: Any) -> Setup:
        """This setup with one thing changed: ``dt``, ``duration``, ``param:NAME`` or
        ``option:NAME``."""
        if what in ("dt", "duration"):
            return replace(self, **{what: value})
        kind, _, name = what.partition(":")
        if kind == "param" and name:
            return replace(self, params={**self.params, name: value})
        if kind == "option" and name:
            return replace(self, options={**self.options, name: value})
        raise ValueError(
            f"a claim varies 'dt', 'duration', 'param:NAME' or 'option:NAME', got {what!r}"
        )


@dataclass(frozen=True)
class Vary:
    """The one thing a claim changes, and the values it takes (the first is the base's)."""

    what: str
    """``dt``, ``duration``, ``param:NAME`` or ``option:NAME``."""
    values: tuple[Any, ...]
    """The values run, in order; at least two."""

    def __post_init__(self) -> None:
        if len(self.values) < 2:
            raise ValueError(f"a claim varies {self.what} over at least two values")


class Expectation:
    """What a claim expects of the quantity over the varied values."""

    def judge(self, xs: list[Any], ys: list[float]) -> tuple[bool, str]:
        """Whether ``ys`` (one per varied value ``xs``) meet it, and the evidence in words."""
        raise NotImplementedError

    def describe(self) -> str:
        """The expectation in words."""
        raise NotImplementedError


def _value_text(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _g(values) -> str:
    return ", ".join(f"{value:.3g}" for value in values)


@dataclass(frozen=True)
class Unchanged(Expectation):
    """Every value within ``within`` (relative) of the first, or within ``floor`` of it."""

    within: float
    floor: float = 0.0
    """An absolute change that counts as unchanged (an estimator's resolution)."""

    def judge(self, xs, ys):
        base = ys[0]
        changes = [abs(y - base) / abs(base) if base else math.inf for y in ys[1:]]
        ok = all(
            abs(y - base) <= self.within * abs(base) or abs(y - base) <= self.floor for y in ys[1:]
        )
        largest = max(changes)
        return ok, f"values {_g(ys)}; largest relative change {largest:.3g}"

    def describe(self):
        floor = f" (or by at most {self.floor:.3g})" if self.floor else ""
        return f"changes by at most {self.within:.3g} relative{floor}"


@dataclass(frozen=True)
class Slope(Expectation):
    """The least-squares slope of log|y| against log x is ``p`` ± ``tolerance``."""

    p: float
    tolerance: float = 0.3

    def judge(self, xs, ys):
        x, y = np.log(np.abs(np.asarray(xs, float))), np.log(np.abs(np.asarray(ys, float)))
        if not np.all(np.isfinite(y)):
            return False, f"values {_g(ys)}: a zero or non-finite value has no log"
        slope = float(np.polyfit(x, y, 1)[0])
        return abs(slope - self.p) <= self.tolerance, f"values {_g(ys)}; slope {slope:.3g}"

    def describe(self):
        return f"log-log slope {self.p:g} ± {self.tolerance:g}"


@dataclass(frozen=True)
class Ratio(Expectation):
    """The last value over the first lies in [low, high]."""

    low: float
    high: float

    def judge(self, xs, ys):
        ratio = ys[-1] / ys[0] if ys[0] else math.inf
        return self.low <= ratio <= self.high, f"values {_g(ys)}; ratio {ratio:.3g}"

    def describe(self):
        return f"last / first in [{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class Sign(Expectation):
    """Every value has the sign ``sign`` (+1 or −1), strictly."""

    sign: int

    def judge(self, xs, ys):
        ok = all(y * self.sign > 0 for y in ys)
        return ok, f"values {_g(ys)}"

    def describe(self):
        return "every value positive" if self.sign > 0 else "every value negative"


@dataclass(frozen=True)
class Between(Expectation):
    """Every value lies in [low, high]."""

    low: float
    high: float

    def judge(self, xs, ys):
        return all(self.low <= y <= self.high for y in ys), f"values {_g(ys)}"

    def describe(self):
        return f"every value in [{self.low:g}, {self.high:g}]"


QUANTITIES = ("error", "signed", "measured")
"""What a claim reads of its observable in each run: the error its kind reads (relative
for a relative observable), the signed error measured − reference, or the measured value."""


@dataclass(frozen=True)
class Claim:
    """One sentence of the report that states a cause or a scaling, and its check.

    The check runs ``base`` with each value of ``vary`` and reads ``quantity`` of
    ``observable`` in every run; ``expect`` judges the values. A check that needs more
    than one observable, or the channels, gives ``judge`` instead: it is handed the
    records of :meth:`setups` (trajectories kept if ``keep_trajectory``) and returns
    (holds, evidence in words).
    """

    name: str
    """Short key, unique within the scenario, e.g. ``period-first-order``."""
    text: str
    """The sentence as the report prints it."""
    base: Setup
    """The run every other differs from in one thing."""
    vary: Vary | None = None
    """What changes, and its values; None: ``base`` alone (a sign, a range)."""
    observable: str = ""
    """The observable read (with ``expect``)."""
    expect: Expectation | None = None
    """What the values must do."""
    quantity: str = "error"
    """One of :data:`QUANTITIES`."""
    judge: Callable[[list[Any]], tuple[bool, str]] | None = None
    """Instead of ``observable``/``expect``: judges the records of :meth:`setups`."""
    keep_trajectory: bool = False
    """Whether ``judge`` needs the runs' channels."""
    finding: bool = False
    """A sensitivity reported as the engine's own (a nuisance the engine depends on): its
    status is ``finding`` with the evidence, whatever the expectation says."""

    def __post_init__(self) -> None:
        if (self.judge is None) == (self.expect is None):
            raise ValueError(f"claim {self.name!r}: give either expect (with observable) or judge")
        if self.expect is not None and not self.observable:
            raise ValueError(f"claim {self.name!r}: an expectation needs its observable")
        if self.quantity not in QUANTITIES:
            raise ValueError(f"claim {self.name!r}: quantity must be one of {QUANTITIES}")

    def setups(self) -> tuple[Setup, ...]:
        """Every run of the check, in order: the base with each varied value."""
        if self.vary is None:
            return (self.base,)
        return tuple(self.base.with_value(self.vary.what, value) for value in self.vary.values)

    @property
    def check(self) -> str:
        """What is run and expected, in words."""
        varied = (
            f"{self.vary.what} over {', '.join(_value_text(v) for v in self.vary.values)}"
            if self.vary is not None
            else "one run"
        )
        where = f"{self.base.engine}, dt = {self.base.dt:g} s"
        if self.base.options:
            where += ", " + ", ".join(f"{k}={v}" for k, v in self.base.options.items())
        if self.expect is None:
            return f"{where}; {varied}"
        return f"{where}; {varied}: {self.quantity} of {self.observable} {self.expect.describe()}"


NUISANCE_FACTOR = 10.0
"""How far a nuisance is scaled each way: x10 and x1/10."""

NUISANCE_WITHIN = 0.10
"""How far a headline error may move when a nuisance is scaled by 10 or 1/10."""


@dataclass(frozen=True)
class Nuisance:
    """A modelling choice that is not physics, held in a scenario parameter.

    The harness checks that scaling it by 10 and 1/10 (within its range) moves no
    headline error by more than :data:`NUISANCE_WITHIN`, in every engine whose model
    uses it; a scenario that finds the engine sensitive says so in ``finding``, and the
    report shows the sensitivity instead.
    """

    param: str
    """The scenario parameter that holds it."""
    doc: str
    """What it is, and why it is not physics."""
    engines: tuple[str, ...]
    """Engines whose model uses it."""
    observables: tuple[str, ...]
    """The headline observables whose errors must not move."""
    low: float
    """Smallest value it may take."""
    high: float
    """Largest value it may take."""
    dt: float
    """Time step of the check, s."""
    duration: float | None = None
    """Simulated time of the check, s; None: the scenario's default."""
    case: Mapping[str, float] = field(default_factory=dict)
    """Parameters of the case checked (besides the nuisance)."""
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    """Engine → options of the checked runs (default profile where absent)."""
    floor: Mapping[str, float] = field(default_factory=dict)
    """Observable → an absolute change of its error that counts as none (its estimator's
    resolution)."""
    finding: str = ""
    """Non-empty: the engine's errors depend on it, a finding, in words."""

    def claims(self, default: float) -> tuple[Claim, ...]:
        """The checks: for each engine and observable, the error unchanged within
        :data:`NUISANCE_WITHIN` at the default, x10 and x1/10 (clipped to the range)."""
        values = (
            default,
            min(default * NUISANCE_FACTOR, self.high),
            max(default / NUISANCE_FACTOR, self.low),
        )
        claims = []
        for engine in self.engines:
            base = Setup(
                engine,
                self.dt,
                self.duration,
                {**self.case, self.param: default},
                dict(self.options.get(engine, {})),
            )
            for observable in self.observables:
                claims.append(
                    Claim(
                        f"nuisance-{self.param}-{engine}-{observable}",
                        self.finding
                        or (
                            f"{self.param} is a modelling choice ({self.doc}): {engine}'s "
                            f"{observable} error does not depend on it"
                        ),
                        base,
                        Vary(f"param:{self.param}", values),
                        observable,
                        Unchanged(NUISANCE_WITHIN, self.floor.get(observable, 0.0)),
                        finding=bool(self.finding),
                    )
                )
        return tuple(claims)
