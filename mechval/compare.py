"""``mechval compare``: what got better or worse between two stored sweeps.

Two sweeps (in one results file or in two) are matched run by run on what was
run: scenario, params, engine, engine options, dt and duration. The engine's
version is what is meant to differ, so it is shown, never matched on. For each
matched pair, a status change counts first (:data:`STATUS_RANK`: ok is best);
where both are ok, each observable's error (as the report reads it,
:func:`mechval.report.data.error_of`) is compared: it got worse when the new
error exceeds the old by more than the relative ``threshold``, better the other
way. Both are first raised to a floor, the larger of the observable's
``convergence_floor`` and an absolute ``floor``, so that two errors at round-off
(1e-16 against 3e-16) do not count as a change.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass
from typing import Any

from mechval.report.data import error_name, error_of, sweep_runs
from mechval.report.suite import option_label
from mechval.runner import OK
from mechval.scenarios import SCENARIOS
from mechval.store import ResultsStore, StoredRun

DEFAULT_THRESHOLD = 0.1
"""Relative change of an error that counts (10 %): below it, run-to-run and
platform noise of the soft-contact scenarios stays out of the verdict."""

DEFAULT_FLOOR = 1e-12
"""Absolute floor of every error, in the error's units: round-off accumulated over a run
of up to 10⁷ steps is about √10⁷ · 2.2e-16 ≈ 7e-13, so changes below this are noise."""

STATUS_RANK = {OK: 0, "diverged": 1, "unsupported": 2, "error": 3, "crashed": 4}
"""Statuses from best to worst: a run that ran and diverged beats one the engine refused
(unsupported), which beats an exception (error) or a dead worker (crashed)."""

WORSE = "worse"
BETTER = "better"


def run_key(run: StoredRun) -> tuple:
    """What two runs must share to be compared."""
    spec = run.record.spec
    return (
        spec.scenario,
        spec.params_key(),
        spec.engine,
        json.dumps(dict(spec.options), sort_keys=True),
        spec.dt,
        spec.duration,
    )


@dataclass(frozen=True)
class Side:
    """One sweep of the comparison, as stored."""

    store: str
    """Path of its results file."""
    sweep: str
    """The sweep's name."""
    runs: tuple[StoredRun, ...]
    """Its runs, in the order stored."""

    @classmethod
    def load(cls, store: ResultsStore, sweep: str) -> Side:
        """The runs of ``sweep`` in ``store``.

        Raises:
            ValueError: the store holds no such sweep; the message lists those it holds.
        """
        return cls(str(store.path), sweep, tuple(sweep_runs(store, sweep)))

    def versions(self) -> dict[str, str]:
        """Engine → its stored version(s), comma-separated where a sweep holds several."""
        seen: dict[str, list[str]] = {}
        for run in self.runs:
            versions = seen.setdefault(run.record.spec.engine, [])
            if run.record.engine_version not in versions:
                versions.append(run.record.engine_version)
        return {engine: ", ".join(versions) for engine, versions in seen.items()}

    def to_json(self) -> dict[str, Any]:
        return {
            "store": self.store,
            "sweep": self.sweep,
            "runs": len(self.runs),
            "engine_versions": self.versions(),
        }


def classify(old: float | None, new: float | None, *, threshold: float, floor: float):
    """:data:`WORSE`, :data:`BETTER` or None for an error going from ``old`` to ``new``.

    None means unavailable: an error that stops being available got worse, one that
    becomes available got better. Both are raised to ``floor`` before the comparison.
    """
    if old is None and new is None:
        return None
    if old is None:
        return BETTER
    if new is None:
        return WORSE
    old, new = max(old, floor), max(new, floor)
    if new > old * (1 + threshold):
        return WORSE
    if old > new * (1 + threshold):
        return BETTER
    return None


@dataclass(frozen=True)
class Change:
    """One run's status, or one observable's error, that got better or worse."""

    direction: str
    """:data:`WORSE` or :data:`BETTER`."""
    old: StoredRun
    """The run in sweep A."""
    new: StoredRun
    """The matching run in sweep B."""
    observable: str | None = None
    """The observable whose error changed; None for a status change."""
    old_error: float | None = None
    """A's error (as :func:`error_of` reads it), None if unavailable."""
    new_error: float | None = None
    """B's error."""
    floor: float | None = None
    """The floor both errors were raised to."""

    @property
    def what(self) -> str:
        """The observable's error in words, or ``status``."""
        if self.observable is None:
            return "status"
        spec = observable_spec(self.old.record.spec.scenario, self.observable)
        return f"{self.observable} ({error_name(spec) if spec else 'absolute error'})"

    @property
    def ratio(self) -> float | None:
        """New over old error, both raised to the floor; None where either is missing."""
        if self.old_error is None or self.new_error is None:
            return None
        old, new = max(self.old_error, self.floor), max(self.new_error, self.floor)
        return math.inf if old == 0 else new / old

    def to_json(self) -> dict[str, Any]:
        return {
            "direction": self.direction,
            **describe_run(self.old),
            "observable": self.observable,
            "old_error": _finite(self.old_error),
            "new_error": _finite(self.new_error),
            "ratio": _finite(self.ratio),
            "floor": self.floor,
            "old_status": self.old.record.status,
            "new_status": self.new.record.status,
            "old_message": self.old.record.message,
            "new_message": self.new.record.message,
            "old_engine_version": self.old.record.engine_version,
            "new_engine_version": self.new.record.engine_version,
            "old_scenario_version": self.old.record.scenario_version,
            "new_scenario_version": self.new.record.scenario_version,
        }


def _finite(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else value


def observable_spec(scenario: str, observable: str):
    chosen = SCENARIOS.get(scenario)
    if chosen is None:  # a scenario of another mechval: read as absolute errors
        return None
    return next((o for o in chosen.observables if o.name == observable), None)


def describe_run(run: StoredRun) -> dict[str, Any]:
    """What identifies a run, as plain JSON types."""
    spec = run.record.spec
    return {
        "scenario": spec.scenario,
        "engine": spec.engine,
        "options": dict(spec.options),
        "params": dict(spec.params),
        "dt": spec.dt,
        "duration": spec.duration,
    }


def run_label(run: StoredRun) -> str:
    """One line naming a run: scenario, option set, params, dt."""
    spec = run.record.spec
    try:
        engine = option_label(spec.engine, spec.options)
    except KeyError:  # an engine this mechval does not know
        engine = spec.engine
    params = ", ".join(f"{k}={v:g}" for k, v in spec.params.items())
    return f"{spec.scenario} [{engine}] ({params}) dt={spec.dt:g} T={spec.duration:g}"


@dataclass(frozen=True)
class SweepComparison:
    """What got better or worse from sweep A to sweep B."""

    a: Side
    b: Side
    threshold: float
    floor: float
    matched: int
    """Pairs of runs matched."""
    compared: int
    """Pairs of errors compared (both runs ok)."""
    changes: tuple[Change, ...]
    only_a: tuple[StoredRun, ...]
    """Runs of A with no match in B."""
    only_b: tuple[StoredRun, ...]
    """Runs of B with no match in A."""
    pairs: tuple[tuple[StoredRun, StoredRun], ...] = ()
    """Every matched pair, for the figures."""

    @property
    def worse(self) -> list[Change]:
        return [c for c in self.changes if c.direction == WORSE]

    @property
    def better(self) -> list[Change]:
        return [c for c in self.changes if c.direction == BETTER]

    @property
    def exit_status(self) -> int:
        """1 if anything got worse, else 0."""
        return 1 if self.worse else 0

    def to_json(self) -> dict[str, Any]:
        return {
            "a": self.a.to_json(),
            "b": self.b.to_json(),
            "threshold": self.threshold,
            "floor": self.floor,
            "matched": self.matched,
            "compared": self.compared,
            "worse": [c.to_json() for c in self.worse],
            "better": [c.to_json() for c in self.better],
            "only_in_a": [describe_run(r) for r in self.only_a],
            "only_in_b": [describe_run(r) for r in self.only_b],
            "exit_status": self.exit_status,
        }


def compare_sweeps(
    a: Side, b: Side, *, threshold: float = DEFAULT_THRESHOLD, floor: float = DEFAULT_FLOOR
) -> SweepComparison:
    """Match the runs of ``a`` and ``b`` and list what got better or worse.

    A sweep that holds one key twice (a sweep resumed under another engine version) is
    read with its last run of that key.

    Raises:
        ValueError: no run of ``a`` matches one of ``b`` (nothing to compare).
    """
    old = {run_key(run): run for run in a.runs}
    new = {run_key(run): run for run in b.runs}
    keys = [key for key in old if key in new]
    if not keys:
        raise ValueError(
            f"no run of sweep {a.sweep!r} ({len(old)} runs) matches one of sweep "
            f"{b.sweep!r} ({len(new)} runs) in scenario, params, engine, options, dt and "
            "duration"
        )
    changes: list[Change] = []
    compared = 0
    for key in keys:
        before, after = old[key], new[key]
        rank_before = STATUS_RANK.get(before.record.status, len(STATUS_RANK))
        rank_after = STATUS_RANK.get(after.record.status, len(STATUS_RANK))
        if before.record.status != after.record.status:
            direction = WORSE if rank_after > rank_before else BETTER
            changes.append(Change(direction, before, after))
            continue
        if before.record.status != OK:
            continue
        for name, comparison in before.record.observables.items():
            spec = observable_spec(before.record.spec.scenario, name)
            old_error = error_for(spec, comparison)
            new_error = error_for(spec, after.record.observables.get(name))
            if old_error is None and new_error is None:
                continue
            compared += 1
            observable_floor = floor_of(spec, floor)
            direction = classify(old_error, new_error, threshold=threshold, floor=observable_floor)
            if direction is not None:
                changes.append(
                    Change(direction, before, after, name, old_error, new_error, observable_floor)
                )
    return SweepComparison(
        a=a,
        b=b,
        threshold=threshold,
        floor=floor,
        matched=len(keys),
        compared=compared,
        changes=tuple(changes),
        only_a=tuple(run for key, run in old.items() if key not in new),
        only_b=tuple(run for key, run in new.items() if key not in old),
        pairs=tuple((old[key], new[key]) for key in keys),
    )


def floor_of(spec, floor: float) -> float:
    """The floor an observable's errors are raised to: ``floor``, or its convergence floor
    (below which its errors are round-off) where that is larger."""
    return max(floor, (spec.convergence_floor if spec else None) or 0.0)


def error_for(spec, comparison) -> float | None:
    if comparison is None:
        return None
    if spec is None:
        return None if comparison.measured is None else comparison.abs_error
    return error_of(spec, comparison)


def format_error(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3g}"


def versions_text(change: Change, arrow: str) -> str:
    """The engine's versions of A and B (one where they agree), and the scenario's where
    they differ: then the reference may have changed, not the engine."""
    old, new = change.old.record, change.new.record
    text = old.engine_version
    if new.engine_version != old.engine_version:
        text += f" {arrow} {new.engine_version}"
    if new.scenario_version != old.scenario_version:
        text += f", scenario v{old.scenario_version} {arrow} v{new.scenario_version}"
    return text


def change_text(change: Change) -> str:
    """One line of a change, as ``mechval compare`` prints it."""
    head = f"{change.direction:6}  {run_label(change.old)}, {change.old.record.spec.engine} "
    head += versions_text(change, "->") + ": "
    if change.observable is None:
        why = change.new.record.message or change.old.record.message
        text = f"status {change.old.record.status} -> {change.new.record.status}"
        return head + text + (f" ({_one_line(why)})" if why else "")
    ratio = change.ratio
    factor = "" if ratio is None else f" (x{ratio:.3g})"
    return (
        head
        + f"{change.what} {format_error(change.old_error)} -> "
        + f"{format_error(change.new_error)}{factor}"
    )


def _one_line(text: str) -> str:
    return " ".join(line.strip() for line in str(text).splitlines())


def summary_text(result: SweepComparison) -> list[str]:
    """The lines ``mechval compare`` prints."""
    lines = []
    for name, side in (("A", result.a), ("B", result.b)):
        versions = ", ".join(f"{e} {v}" for e, v in side.versions().items())
        runs = f"{len(side.runs)} runs; {versions}"
        lines.append(f"{name}: sweep {side.sweep} in {side.store} ({runs})")
    lines.append(
        f"threshold {result.threshold:g} relative, floor {result.floor:g} absolute (or the "
        "observable's convergence floor, if larger)"
    )
    lines += [change_text(c) for c in (*result.worse, *result.better)]
    for name, runs in (("A", result.only_a), ("B", result.only_b)):
        lines += [f"only in {name}: {run_label(run)}, {run.record.spec.engine}" for run in runs]
    per_status = Counter(c.direction for c in result.changes)
    lines.append(
        f"{result.matched} runs matched, {result.compared} errors compared: "
        f"{per_status[WORSE]} worse, {per_status[BETTER]} better; "
        f"{len(result.only_a)} runs only in A, {len(result.only_b)} only in B"
    )
    return lines
