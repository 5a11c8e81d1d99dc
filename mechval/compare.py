"""``mechval compare``: what got better or worse between two stored sweeps.

Two sweeps (in one results file or in two) are matched run by run on what was
run: scenario, params, engine, engine options, dt and duration. The engine's
version is what is meant to differ, so it is shown, never matched on. Where the
sweeps differ only in one engine's options, one option set on each side (a settings
change: MuJoCo's ``tolerance`` 1e-8 against 0), that engine's runs are matched
without their options (:func:`option_change`), and the output names both sets. For each
matched pair, a status change counts first (:data:`STATUS_RANK`: ok is best);
where both are ok, each observable's error (as the report reads it,
:func:`mechval.verdicts.error_of`) is compared: it got worse when the new
error exceeds the old by more than the relative ``threshold``, better the other
way. Both are first raised to a floor, the larger of the observable's
``convergence_floor`` and an absolute ``floor``, so that two errors at round-off
(1e-16 against 3e-16) do not count as a change.

Every change carries both runs' verdicts (:func:`mechval.verdicts.verdict`, by the
bands of this mechval, so both sides are judged alike). A *flip*, a verdict that
went from passing (pass, or within a known limit) to failing (fail, or prediction
off: the error left its band's model), is worse whatever the threshold and is listed
first; ``gate="verdict"`` makes only flips an exit status of 1.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass
from typing import Any

from mechval.records import error_name, format_error, one_line, option_label, sweep_runs
from mechval.runner import OK
from mechval.scenarios import SCENARIOS
from mechval.store import ResultsStore, StoredRun
from mechval.verdicts import FAIL, KNOWN_LIMIT, OFF, PASS, error_of, verdict, worst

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

GATE_ERROR = "error"
"""Exit 1 when anything got worse: an error beyond the threshold, a status, a flip."""
GATE_VERDICT = "verdict"
"""Exit 1 only on a flip: a verdict that went from passing to failing."""
GATES = (GATE_ERROR, GATE_VERDICT)

PASSING = (PASS, KNOWN_LIMIT)
"""Verdicts that meet their band (a known limit meets its expectation)."""
FAILING = (FAIL, OFF)
"""Verdicts that do not: outside the band, or far below its prediction (its model is off)."""

ANY_OPTIONS = "*"
"""What stands for the options in the key of a run whose engine's options are not matched."""


def options_key(options) -> str:
    return json.dumps(dict(options), sort_keys=True)


def run_key(run: StoredRun, loose: str | None = None) -> tuple:
    """What two runs must share to be compared; a run of engine ``loose`` is matched
    without its options (see :func:`option_change`)."""
    spec = run.record.spec
    return (
        spec.scenario,
        spec.params_key(),
        spec.engine,
        ANY_OPTIONS if spec.engine == loose else options_key(spec.options),
        spec.dt,
        spec.duration,
    )


def engine_label(engine: str, options) -> str:
    """An option set's short label (``mujoco Euler tolerance=0``), or the engine's name
    for an engine this mechval does not know."""
    try:
        return option_label(engine, options)
    except KeyError:
        return engine


@dataclass(frozen=True)
class OptionChange:
    """The one engine whose option set differs between the sweeps, and both sets."""

    engine: str
    a: dict[str, Any]
    """Sweep A's option set."""
    b: dict[str, Any]
    """Sweep B's."""

    def differences(self) -> dict[str, tuple[Any, Any]]:
        """Option → (A's value, B's value), for each option whose value differs."""
        names = list(dict.fromkeys([*self.a, *self.b]))
        return {n: (self.a.get(n), self.b.get(n)) for n in names if self.a.get(n) != self.b.get(n)}

    def text(self, arrow: str = "->") -> str:
        """Both sets in one line: A's label and the values that differ, ``arrow``, B's."""
        changes = self.differences()
        a = ", ".join(f"{n}={values[0]!r}" for n, values in changes.items())
        b = ", ".join(f"{n}={values[1]!r}" for n, values in changes.items())
        return (
            f"A {engine_label(self.engine, self.a)} ({a}) {arrow} "
            f"B {engine_label(self.engine, self.b)} ({b})"
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "engine": self.engine,
            "a": self.a,
            "b": self.b,
            "a_label": engine_label(self.engine, self.a),
            "b_label": engine_label(self.engine, self.b),
            "differences": {n: list(pair) for n, pair in self.differences().items()},
        }


def option_sets(runs) -> dict[str, dict[str, dict[str, Any]]]:
    """Engine → its option sets in ``runs`` (keyed by :func:`options_key`)."""
    sets: dict[str, dict[str, dict[str, Any]]] = {}
    for run in runs:
        spec = run.record.spec
        sets.setdefault(spec.engine, {})[options_key(spec.options)] = dict(spec.options)
    return sets


def option_change(a_runs, b_runs) -> OptionChange | None:
    """The settings change between two sweeps, where there is one to match across.

    That is: of the engines both sweeps ran, exactly one has other option sets in B than
    in A, and it has one set on each side. Its runs are then matched without their
    options. Anything else (two engines changed, an engine with several sets on a side,
    where it would be a guess which set stands for which) is None: runs match on their
    options as they are.
    """
    sets_a, sets_b = option_sets(a_runs), option_sets(b_runs)
    differing = [e for e in sets_a if e in sets_b and sets_a[e].keys() != sets_b[e].keys()]
    if len(differing) != 1:
        return None
    (engine,) = differing
    if len(sets_a[engine]) != 1 or len(sets_b[engine]) != 1:
        return None
    return OptionChange(engine, *(next(iter(s[engine].values())) for s in (sets_a, sets_b)))


def _why_unmatched(a_runs, b_runs) -> str:
    """Why no option change was matched across, for the message of a refusal."""
    sets_a, sets_b = option_sets(a_runs), option_sets(b_runs)
    differing = [e for e in sets_a if e in sets_b and sets_a[e].keys() != sets_b[e].keys()]
    if not differing:
        return ""
    counts = ", ".join(f"{e} (A {len(sets_a[e])}, B {len(sets_b[e])})" for e in differing)
    return (
        f"; the option sets differ for {counts}: runs pair across options only where one "
        "engine's options differ, one option set on each side"
    )


def verdict_of(record, observable: str) -> str | None:
    """``observable``'s verdict in ``record``; None for a scenario or observable this
    mechval does not know (a results file of another version)."""
    if observable_spec(record.spec.scenario, observable) is None:
        return None
    return verdict(record, observable).verdict


def is_flip(old: str | None, new: str | None) -> bool:
    """A verdict that went from passing to failing."""
    return old in PASSING and new in FAILING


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
    old_verdict: str | None = None
    """A's verdict of the observable; for a status change the worst of A's run."""
    new_verdict: str | None = None
    """B's verdict."""
    flipped: tuple[str, ...] = ()
    """The observables whose verdict went from passing to failing (for a status change,
    every such observable of the run; else the observable itself or nothing)."""

    @property
    def flip(self) -> bool:
        """A verdict went from passing to failing: worse whatever the threshold."""
        return bool(self.flipped)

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
            "old_verdict": self.old_verdict,
            "new_verdict": self.new_verdict,
            "flip": self.flip,
            "flipped": list(self.flipped),
            "new_options": dict(self.new.record.spec.options),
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


def run_label(run: StoredRun, new: StoredRun | None = None, arrow: str = "->") -> str:
    """One line naming a run: scenario, option set (A's, then B's where ``new`` has
    another), params, dt."""
    spec = run.record.spec
    engine = engine_label(spec.engine, spec.options)
    if new is not None and dict(new.record.spec.options) != dict(spec.options):
        engine += f" {arrow} {engine_label(spec.engine, new.record.spec.options)}"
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
    options: OptionChange | None = None
    """The one engine's option sets matched across, or None: runs matched on options."""
    gate: str = GATE_ERROR
    """What makes the exit status 1: :data:`GATE_ERROR` or :data:`GATE_VERDICT`."""

    @property
    def worse(self) -> list[Change]:
        """What got worse, the flips first."""
        worse = [c for c in self.changes if c.direction == WORSE]
        return [c for c in worse if c.flip] + [c for c in worse if not c.flip]

    @property
    def better(self) -> list[Change]:
        return [c for c in self.changes if c.direction == BETTER]

    @property
    def flips(self) -> list[Change]:
        """The changes whose verdict went from passing to failing."""
        return [c for c in self.worse if c.flip]

    @property
    def flipped(self) -> int:
        """How many verdicts flipped (a status change may flip several observables)."""
        return sum(len(c.flipped) for c in self.flips)

    @property
    def exit_status(self) -> int:
        """1 if anything got worse (gate error) or a verdict flipped (gate verdict)."""
        return 1 if (self.flips if self.gate == GATE_VERDICT else self.worse) else 0

    def to_json(self) -> dict[str, Any]:
        return {
            "a": self.a.to_json(),
            "b": self.b.to_json(),
            "threshold": self.threshold,
            "floor": self.floor,
            "gate": self.gate,
            "options_changed": None if self.options is None else self.options.to_json(),
            "matched": self.matched,
            "compared": self.compared,
            "worse": [c.to_json() for c in self.worse],
            "better": [c.to_json() for c in self.better],
            "flips": len(self.flips),
            "verdicts_flipped": self.flipped,
            "only_in_a": [describe_run(r) for r in self.only_a],
            "only_in_b": [describe_run(r) for r in self.only_b],
            "exit_status": self.exit_status,
        }


def compare_sweeps(
    a: Side,
    b: Side,
    *,
    threshold: float = DEFAULT_THRESHOLD,
    floor: float = DEFAULT_FLOOR,
    gate: str = GATE_ERROR,
) -> SweepComparison:
    """Match the runs of ``a`` and ``b`` and list what got better or worse.

    A sweep that holds one key twice (a sweep resumed under another engine version) is
    read with its last run of that key. Where the sweeps differ in one engine's option
    set (:func:`option_change`), that engine's runs match without their options.

    Raises:
        ValueError: no run of ``a`` matches one of ``b`` (nothing to compare), or an
            unknown ``gate``.
    """
    if gate not in GATES:
        raise ValueError(f"gate must be one of {', '.join(GATES)}, got {gate!r}")
    changed = option_change(a.runs, b.runs)
    old, new = _paired_runs(a, b, None if changed is None else changed.engine)
    keys = [key for key in old if key in new]
    changes: list[Change] = []
    compared = 0
    for key in keys:
        pair_changes, pair_compared = _compare_pair(
            old[key], new[key], threshold=threshold, floor=floor
        )
        changes += pair_changes
        compared += pair_compared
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
        options=changed,
        gate=gate,
    )


def _paired_runs(a: Side, b: Side, loose: str | None) -> tuple[dict, dict]:
    """Each side's runs by :func:`run_key` (the last run of a key held twice), engine
    ``loose`` matched without its options.

    Raises:
        ValueError: no key is on both sides.
    """
    old = {run_key(run, loose): run for run in a.runs}
    new = {run_key(run, loose): run for run in b.runs}
    if not any(key in new for key in old):
        raise ValueError(
            f"no run of sweep {a.sweep!r} ({len(old)} runs) matches one of sweep "
            f"{b.sweep!r} ({len(new)} runs) in scenario, params, engine, options, dt and "
            "duration" + _why_unmatched(a.runs, b.runs)
        )
    return old, new


def _compare_pair(
    before: StoredRun, after: StoredRun, *, threshold: float, floor: float
) -> tuple[list[Change], int]:
    """What changed from run ``before`` to its match ``after``, and how many errors were
    compared: a status change alone where the statuses differ, else (both ok) each
    observable's error that changed."""
    names = list(dict.fromkeys([*before.record.observables, *after.record.observables]))
    verdicts = {n: (verdict_of(before.record, n), verdict_of(after.record, n)) for n in names}
    if before.record.status != after.record.status:
        return [_status_change(before, after, verdicts)], 0
    if before.record.status != OK:
        return [], 0
    changes = []
    compared = 0
    for name, comparison in before.record.observables.items():
        spec = observable_spec(before.record.spec.scenario, name)
        old_error = error_for(spec, comparison)
        new_error = error_for(spec, after.record.observables.get(name))
        if old_error is None and new_error is None:
            continue
        compared += 1
        change = _error_change(
            before,
            after,
            name,
            (old_error, new_error),
            verdicts[name],
            threshold,
            floor_of(spec, floor),
        )
        if change is not None:
            changes.append(change)
    return changes, compared


def _status_change(
    before: StoredRun, after: StoredRun, verdicts: dict[str, tuple[str | None, str | None]]
) -> Change:
    """The change of a pair whose statuses differ (:data:`STATUS_RANK`): worse if any
    observable's verdict flipped, whatever the statuses."""
    rank_before = STATUS_RANK.get(before.record.status, len(STATUS_RANK))
    rank_after = STATUS_RANK.get(after.record.status, len(STATUS_RANK))
    direction = WORSE if rank_after > rank_before else BETTER
    flipped = tuple(n for n, pair in verdicts.items() if is_flip(*pair))
    summary = [  # the worst of each run's verdicts
        worst([pair[side] for pair in verdicts.values() if pair[side] is not None])
        for side in (0, 1)
    ]
    return Change(
        WORSE if flipped else direction,
        before,
        after,
        old_verdict=summary[0],
        new_verdict=summary[1],
        flipped=flipped,
    )


def _error_change(
    before: StoredRun,
    after: StoredRun,
    name: str,
    errors: tuple[float | None, float | None],
    verdicts: tuple[str | None, str | None],
    threshold: float,
    observable_floor: float,
) -> Change | None:
    """Observable ``name``'s change between two ok runs, None if it did not change: its
    error beyond ``threshold`` (:func:`classify`), or its verdict flipping either way."""
    old_error, new_error = errors
    direction = classify(old_error, new_error, threshold=threshold, floor=observable_floor)
    old_verdict, new_verdict = verdicts
    flipped = (name,) if is_flip(old_verdict, new_verdict) else ()
    if flipped:  # the band says worse: whatever the threshold
        direction = WORSE
    elif direction is None and is_flip(new_verdict, old_verdict):
        direction = BETTER  # a failure that now passes, within the threshold
    if direction is None:
        return None
    return Change(
        direction,
        before,
        after,
        name,
        old_error,
        new_error,
        observable_floor,
        old_verdict,
        new_verdict,
        flipped,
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


def verdicts_text(change: Change, arrow: str = "->") -> str:
    """A's and B's verdict, and which observables flipped for a status change."""
    text = f"verdict {change.old_verdict or 'n/a'} {arrow} {change.new_verdict or 'n/a'}"
    if change.flip:
        text += " FLIP" if change.observable else f" FLIP ({', '.join(change.flipped)})"
    return text


def change_text(change: Change) -> str:
    """One line of a change, as ``mechval compare`` prints it."""
    head = f"{change.direction:6}  {run_label(change.old, change.new)}, "
    head += f"{change.old.record.spec.engine} " + versions_text(change, "->") + ": "
    if change.observable is None:
        why = change.new.record.message or change.old.record.message
        text = f"status {change.old.record.status} -> {change.new.record.status}"
        text += f"; {verdicts_text(change)}"
        return head + text + (f" ({one_line(why)})" if why else "")
    ratio = change.ratio
    factor = "" if ratio is None else f" (x{ratio:.3g})"
    return (
        head
        + f"{change.what} {format_error(change.old_error)} -> "
        + f"{format_error(change.new_error)}{factor}; {verdicts_text(change)}"
    )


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
    if result.options is not None:
        lines.append(
            f"options of {result.options.engine} differ, its runs matched across them: "
            f"{result.options.text()}"
        )
    lines += [change_text(c) for c in (*result.worse, *result.better)]
    for name, runs in (("A", result.only_a), ("B", result.only_b)):
        lines += [f"only in {name}: {run_label(run)}, {run.record.spec.engine}" for run in runs]
    per_status = Counter(c.direction for c in result.changes)
    lines.append(
        f"{result.matched} runs matched, {result.compared} errors compared: "
        f"{per_status[WORSE]} worse, {per_status[BETTER]} better; "
        f"{len(result.only_a)} runs only in A, {len(result.only_b)} only in B; "
        f"{result.flipped} verdicts flipped from pass to fail; gate {result.gate}: "
        f"exit {result.exit_status}"
    )
    return lines
