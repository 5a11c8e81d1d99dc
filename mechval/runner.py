"""One run: (scenario, engine, params, dt, duration, options) → trajectory → records.

Every input is checked by :func:`make_spec` before any engine is built. A run
never raises for what happens inside the engine: it ends ``ok``, ``diverged``
(a non-finite state, a state the scenario flags as no longer physical, an energy
blow-up or the engine's own divergence report, with the time it happened),
``error`` (the engine failed; the message says how) or ``unsupported`` (the
engine cannot express the scenario; the reason). A sweep records a fifth,
``crashed``: the worker process running the run died (a segfault in an engine).
"""

from __future__ import annotations

import json
import math
import signal
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from mechval.engines import ENGINES, EngineNotInstalled, ScenarioUnsupported, SimulationDiverged
from mechval.engines import get_engine as _get_engine
from mechval.engines.base import plain_number
from mechval.scenarios import SCENARIOS, Comparison, Trajectory, get_scenario
from mechval.scenarios.bands import validated_params
from mechval.scenarios.base import ScenarioParams


class Status(StrEnum):
    """How a run ended; a string, as the store and JSON hold it."""

    OK = "ok"
    """It ran to the end and every observable was measured."""
    DIVERGED = "diverged"
    """It blew up (non-finite values, energy or state beyond the scenario's bounds)."""
    ERROR = "error"
    """The engine or the scenario raised."""
    UNSUPPORTED = "unsupported"
    """The engine cannot express the scenario; the message says why."""
    CRASHED = "crashed"
    """The worker process running it died."""


OK, DIVERGED, ERROR, UNSUPPORTED, CRASHED = Status
STATUSES = tuple(Status)

BLOWUP_FACTOR = 1e3
"""A run has diverged once |E − E0| exceeds this many times the scenario's energy scale:
no integrator error worth measuring is that large, and beyond it values soon overflow."""

MAX_STEPS = 10_000_000
"""Most steps in one run: its channels are held in memory (10⁷ rows of a few floats is a
few hundred MB); a longer run is almost always a mistyped dt."""

WHOLE_STEPS_TOLERANCE = 1e-9
"""Largest relative difference between the duration asked for and the whole number of steps
of dt that make up a run: beyond it dt does not divide the duration and the run is refused
(rounding it silently would simulate, and store, a duration nobody asked for)."""

CHECK_EVERY = 2048
"""Steps between divergence checks, and rows the engine fills in one call. The check finds
the first bad row of its block whatever the block's size, so the size only sets the cost:
a check costs ~0.2 ms (numpy calls on the block), 0.1 µs per step at 2048 rows, which is
~1% of the cheapest engine step (512 rows cost 3 to 7%, measured by ``mechval bench``);
a run that blows up is stepped at most this many steps past it, its overflow ignored."""


@dataclass(frozen=True)
class RunSpec:
    """A fully resolved, validated run; build it with :func:`make_spec`."""

    scenario: str
    """Scenario name."""
    engine: str
    """Engine name."""
    params: Mapping[str, float]
    """Every scenario parameter (defaults filled in)."""
    dt: float
    """Time step, s."""
    duration: float
    """Simulated time, s: a whole number of steps, n_steps · dt."""
    options: Mapping[str, Any]
    """Every engine option (the default profile filled in)."""

    @property
    def n_steps(self) -> int:
        """Number of steps; the trajectory has n_steps + 1 samples."""
        return max(1, round(self.duration / self.dt))

    def options_key(self) -> str:
        """The options as canonical JSON, to group runs of one option set."""
        return json.dumps(dict(self.options), sort_keys=True)

    def params_key(self) -> str:
        """The params as canonical JSON, to group runs of one physical case."""
        return json.dumps(dict(self.params), sort_keys=True)

    def validated_params(self) -> ScenarioParams:
        """The params as the scenario's validated dataclass, made once per case."""
        return validated_params(self.scenario, self.params_key())


def _check_time(name: str, value: Any) -> float:
    try:
        number = plain_number(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number) or number <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return number


def _check_steps(dt: float, duration: float) -> int:
    """The whole number of steps of ``dt`` in ``duration``; ValueError if too many or not whole."""
    ratio = duration / dt  # a float first: inf for a subnormal dt, where round() would raise
    if not ratio <= MAX_STEPS:
        raise ValueError(
            f"dt = {dt!r} and duration = {duration!r} give {ratio:.3g} steps; "
            f"at most {MAX_STEPS:.0e} are allowed"
        )
    n_steps = round(ratio)
    if abs(n_steps * dt - duration) > WHOLE_STEPS_TOLERANCE * duration:
        shorter, longer = math.floor(ratio) * dt, math.ceil(ratio) * dt
        raise ValueError(
            f"dt = {dt!r} does not divide duration = {duration!r} ({ratio:.10g} steps): "
            f"choose a dt that does, or duration = {shorter:.12g} or {longer:.12g}"
        )
    return n_steps


def make_spec(
    scenario: str,
    engine: str,
    *,
    dt: float,
    duration: float | None = None,
    params: Mapping[str, Any] | None = None,
    options: Mapping[str, Any] | None = None,
) -> RunSpec:
    """Validate a run's inputs and resolve its defaults; no engine is built.

    Raises:
        ValueError: an unknown scenario, engine, parameter or option, a value that is
            not a number, a time step that is not > 0, exceeds the duration, does not
            divide it or makes more than :data:`MAX_STEPS` steps, or parameters the
            scenario rejects; the message names the field and value.
    """
    chosen = get_scenario(scenario)
    chosen_engine = _get_engine(engine)
    resolved_params = chosen.make_params(params)
    dt = _check_time("dt", dt)
    duration = chosen.default_duration if duration is None else _check_time("duration", duration)
    if dt > duration:
        raise ValueError(f"dt = {dt!r} is larger than the duration {duration!r}")
    n_steps = _check_steps(dt, duration)
    resolved_options = chosen_engine.check_options(options)
    chosen.check_run(resolved_params, dt, duration, chosen_engine.name, resolved_options)
    return RunSpec(
        scenario=chosen.name,
        engine=chosen_engine.name,
        params=resolved_params.as_dict(),
        dt=dt,
        duration=n_steps * dt,  # what the run simulates: a whole number of steps
        options=resolved_options,
    )


@dataclass
class RunRecord:
    """What one run produced; one row of the results store."""

    spec: RunSpec
    """What was run."""
    scenario_version: str
    """Version of the scenario's models and reference."""
    engine_version: str
    """Version of the engine package."""
    status: Status
    """One of :data:`STATUSES`: ok, diverged, error, unsupported, crashed."""
    observables: dict[str, Comparison]
    """Every observable of the scenario; unavailable ones are all None."""
    message: str = ""
    """Why a run is not ok (the exception, the divergence, the missing capability)."""
    diverged_at: float | None = None
    """Simulated time at which divergence was detected, s."""
    wall_time: float = 0.0
    """Seconds of wall-clock time for building and stepping."""
    model_info: dict[str, float] = field(default_factory=dict)
    """Facts of the built model the reference used (the bob's inertia ratio, say)."""
    trajectory: Trajectory | None = None
    """The sampled channels, kept only when asked for."""
    diagnostics: dict[str, float] = field(default_factory=dict)
    """What the engine's solver did and the settings it ran with, as the engine reports
    them (:meth:`mechval.engines.base.Simulation.diagnostics`): MuJoCo's solver
    iterations per step (``solver_iterations_mean``, ``solver_iterations_max``) and
    warning counts, Bullet's and pymunk's iteration settings. Empty for a run that did
    not step to its end or its divergence (an error, unsupported, crashed)."""

    def to_json(self) -> dict[str, Any]:
        """The record as plain JSON types, NaN and inf as null."""
        return {
            "scenario": self.spec.scenario,
            "scenario_version": self.scenario_version,
            "engine": self.spec.engine,
            "engine_version": self.engine_version,
            "params": dict(self.spec.params),
            "dt": self.spec.dt,
            "duration": self.spec.duration,
            "n_steps": self.spec.n_steps,
            "options": dict(self.spec.options),
            "status": self.status,
            "message": self.message,
            "diverged_at": self.diverged_at,
            "wall_time": self.wall_time,
            "model_info": dict(self.model_info),
            "diagnostics": {name: _json_number(v) for name, v in self.diagnostics.items()},
            "observables": {
                name: {
                    "measured": _json_number(comparison.measured),
                    "reference": _json_number(comparison.reference),
                    "abs_error": _json_number(comparison.abs_error),
                    "rel_error": _json_number(comparison.rel_error),
                    "note": comparison.note,
                    "reference_bound": _json_number(comparison.reference_bound),
                }
                for name, comparison in self.observables.items()
            },
        }


def _json_number(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else value


class _DivergenceCheck:
    """Finds the first row whose state is non-finite, flagged by the scenario's
    ``state_violation`` or past the energy blow-up, block by block."""

    def __init__(self, scenario, params, values: np.ndarray, times: np.ndarray, info: dict):
        self.scenario, self.params, self.times, self.info = scenario, params, times, info
        self.values = values
        # The channels an engine measures are finite at t = 0; the others stay NaN.
        self.columns = np.flatnonzero(np.isfinite(values[0]))
        first = Trajectory(times[:1], values[:1], scenario.channel_names, info)
        self.energy0 = float(scenario.energy(params, first)[0])
        self.limit = BLOWUP_FACTOR * scenario.energy_scale(params)

    def first_bad(self, start: int, stop: int) -> tuple[int, str] | None:
        """The first bad row in rows start..stop-1 and why, or None."""
        finite = np.all(np.isfinite(self.values[start:stop, self.columns]), axis=1)
        nonfinite = np.flatnonzero(~finite)
        # The state is judged first, and energy only where it is finite: the energy of a
        # non-finite state means nothing, and a scenario's energy may refuse it (ValueError).
        end = int(nonfinite[0]) if nonfinite.size else stop - start
        found = [(end, "non-finite state")] if nonfinite.size else []
        if end > 0:
            head = Trajectory(
                self.times[start : start + end],
                self.values[start : start + end],
                self.scenario.channel_names,
                self.info,
            )
            violation = self.scenario.state_violation(self.params, head)
            if violation is not None and np.any(violation):
                found.append((int(np.argmax(violation)), self.scenario.state_violation_reason))
            with np.errstate(all="ignore"):
                energy = self.scenario.energy(self.params, head)
                blown = ~np.isfinite(energy) | (np.abs(energy - self.energy0) > self.limit)
            if np.any(blown):
                why = f"|E - E0| > {BLOWUP_FACTOR:g} x the energy scale"
                found.append((int(np.argmax(blown)), why))
        if not found:
            return None
        row, reason = min(found, key=lambda hit: hit[0])  # the earliest; ties: listed order
        return start + row, reason


def execute(spec: RunSpec, *, keep_trajectory: bool = False) -> RunRecord:
    """Run ``spec`` to its end or its divergence and compare it with the reference."""
    return _execute(spec, keep_trajectory, None)


def _execute(spec: RunSpec, keep_trajectory: bool, opened) -> RunRecord:
    """:func:`execute`, or with ``opened`` (a simulation already stepped by
    :func:`execute_batch`, whose advance_all reads its share of the batch) instead of a
    fresh one."""
    scenario = SCENARIOS[spec.scenario]
    engine = ENGINES[spec.engine]
    params = spec.validated_params()
    record = RunRecord(
        spec=spec,
        scenario_version=scenario.version,
        engine_version=engine.version(),
        status=OK,
        observables={
            name: Comparison.unavailable("the run did not end ok")
            for name in scenario.observable_names
        },
    )
    n = spec.n_steps
    last = 0  # rows filled and valid
    values = np.empty((0, len(scenario.channels)))
    times = np.empty(0)
    # The engine's package is imported before the clock starts: the first run in a process
    # would otherwise pay for the import (0.26 s for MuJoCo), which is no cost of the run.
    engine.available()
    started = time.perf_counter()
    try:
        engine.require()
        reason = scenario.unsupported_reason(spec.engine, params, spec.options)
        if reason is not None:
            raise ScenarioUnsupported(reason)
        values = np.full((n + 1, len(scenario.channels)), np.nan)
        times = spec.dt * np.arange(n + 1)
        with opened or scenario.open(engine, params, spec.dt, spec.options) as simulation:
            record.model_info = dict(simulation.model_info)
            # A run that overflows is recorded as diverged (the state is judged after each
            # block): numpy's warnings on the way there would only be noise on stderr.
            with np.errstate(all="ignore"):
                last = _step_all(simulation, scenario, params, values, times, record)
            # After the last step, before the engine is closed: what its solver did.
            record.diagnostics = {k: float(v) for k, v in simulation.diagnostics().items()}
    except ScenarioUnsupported as reason:
        record.status, record.message = UNSUPPORTED, str(reason)
    except EngineNotInstalled as missing:
        record.status, record.message = ERROR, str(missing)
    except Exception as failure:  # an engine error must not end a sweep
        record.status, record.message = ERROR, f"{type(failure).__name__}: {failure}"
    record.wall_time = time.perf_counter() - started
    trajectory = Trajectory(times[:last], values[:last], scenario.channel_names, record.model_info)
    if record.status == OK:
        try:
            record.observables = _flag_unresolved(scenario, scenario.compare(params, trajectory))
        except Exception as failure:
            record.status = ERROR
            record.message = f"comparison failed: {type(failure).__name__}: {failure}"
    if keep_trajectory and record.status in (OK, DIVERGED):
        record.trajectory = trajectory
    return record


def execute_batch(
    specs: Sequence[RunSpec], *, keep_trajectory: bool = False, threads: int = 1
) -> list[RunRecord]:
    """Execute ``specs``, the runs that can share one call of their engine's batched path
    (MuJoCo's ``mujoco.rollout.rollout``) in one call (on up to ``threads`` threads), the
    rest one by one; records in spec order, each as :func:`execute` gives it.

    Runs batch together when they are runs of one scenario and engine with the same batch
    key (:meth:`Engine.batch_key`: for MuJoCo the same dt, n_steps and options, ``stepping``
    aside) and the engine lets their built models share (:meth:`Engine.may_share`: MuJoCo's
    same size signature, models that differ only in initial state, controls or parameters
    that change no array size). Each run's channels are then bit-identical to its run alone
    (tested).
    Inside a rollout MuJoCo's bad-acceleration reset is not seen: such a run is judged by
    the finite and energy checks alone, as with ``stepping=rollout``. A run's wall_time is
    its own build, reading and checks plus an equal share of the rollout. Its diagnostics
    have the solver's settings only: a rollout reports no solver iterations, and the
    warning counters of the threads' MjData are shared by the batch's runs.
    """
    records: list[RunRecord | None] = [None] * len(specs)
    for group in _batch_groups(specs):
        batch = _execute_group([specs[i] for i in group], keep_trajectory, threads)
        for index, record in zip(group, batch, strict=True):
            records[index] = record
    return [
        record if record is not None else execute(spec, keep_trajectory=keep_trajectory)
        for spec, record in zip(specs, records, strict=True)
    ]


def _batch_key(spec: RunSpec):
    """What runs must share to run in one batch of their engine, or None for a run that
    cannot (the engine has no batched path: :meth:`Engine.batch_key`)."""
    engine = ENGINES.get(spec.engine)
    key = None if engine is None else engine.batch_key(spec.dt, spec.n_steps, spec.options)
    return None if key is None else (spec.scenario, spec.engine, key)


def _batch_groups(specs: Sequence[RunSpec]) -> list[list[int]]:
    """Indices of the specs that may share a batch, groups of two or more."""
    groups: dict[Any, list[int]] = {}
    for index, spec in enumerate(specs):
        key = _batch_key(spec)
        if key is not None:
            groups.setdefault(key, []).append(index)
    return [group for group in groups.values() if len(group) > 1]


def _execute_group(
    specs: list[RunSpec], keep_trajectory: bool, threads: int
) -> list[RunRecord | None]:
    """Records of one batch group, None for a run left to :func:`execute` (it does not
    build, is unsupported, or its engine will not batch it with the first)."""
    engine, scenario = ENGINES[specs[0].engine], SCENARIOS[specs[0].scenario]
    started = time.perf_counter()
    opened, members = [], []
    for index, spec in enumerate(specs):
        params = spec.validated_params()
        if scenario.unsupported_reason(spec.engine, params, spec.options) is not None:
            continue
        try:
            simulation = scenario.open(engine, params, spec.dt, spec.options)
        except Exception:
            continue  # execute() records why
        if opened and not engine.may_share(opened[0], simulation):
            simulation.close()
            continue
        opened.append(simulation)
        members.append(index)
    records: list[RunRecord | None] = [None] * len(specs)
    if len(opened) < 2:  # nothing to share: execute() runs them
        for simulation in opened:
            simulation.close()
        return records
    shares = engine.run_together(opened, specs[0].n_steps + 1, threads)
    share_of_time = (time.perf_counter() - started) / len(opened)
    for index, simulation, share in zip(members, opened, shares, strict=True):
        simulation.take_batched(share)
        record = _execute(specs[index], keep_trajectory, simulation)
        record.wall_time += share_of_time
        records[index] = record
    return records


def _flag_unresolved(scenario, observables: dict[str, Comparison]) -> dict[str, Comparison]:
    """Note the errors at or below the observable's round-off floor: there the reference and
    the extraction are no sharper than the engine, so the error is an upper bound only."""
    flagged = dict(observables)
    for spec in scenario.observables:
        comparison = flagged.get(spec.name)
        floor = spec.convergence_floor
        if comparison is None or comparison.abs_error is None or floor is None:
            continue
        if comparison.abs_error <= floor:
            note = f"at the round-off floor ({floor:g} {spec.unit}): an upper bound only"
            joined = "; ".join(n for n in (comparison.note, note) if n)
            flagged[spec.name] = comparison._replace(note=joined)
    return flagged


def _step_all(simulation, scenario, params, values, times, record: RunRecord) -> int:
    """Advance through every row, checking for divergence; return the rows kept."""
    n_rows = len(values)
    info = dict(simulation.model_info)
    if simulation.batched:  # the engine's own loop: check the whole run once, after it
        simulation.advance_all(values)
        check = _DivergenceCheck(scenario, params, values, times, info)
        return _diverged_at(record, times, check.first_bad(0, n_rows), n_rows)
    check = None
    for start in range(0, n_rows, CHECK_EVERY):
        stop = min(start + CHECK_EVERY, n_rows)
        try:
            simulation.advance_block(values[start:stop])  # the step loop runs in the adapter
        except SimulationDiverged as blowup:
            return _engine_diverged(record, times, blowup, start)
        check = check or _DivergenceCheck(scenario, params, values, times, info)
        bad = check.first_bad(start, stop)
        if bad is not None:
            return _diverged_at(record, times, bad, n_rows)
    return n_rows


def _engine_diverged(record: RunRecord, times, blowup: SimulationDiverged, start: int) -> int:
    """Record the engine's own divergence report at its row; return the rows kept."""
    row = start + blowup.row
    record.status, record.message = DIVERGED, str(blowup)
    record.diverged_at = float(times[row])
    return row


def _diverged_at(record: RunRecord, times, bad: tuple[int, str] | None, n_rows: int) -> int:
    """Record a divergence at the bad row (if any) and why; return the rows kept."""
    if bad is None:
        return n_rows
    row, reason = bad
    record.status = DIVERGED
    record.diverged_at = float(times[row])
    record.message = f"{reason} at t = {record.diverged_at:.6g} s"
    return row


def crashed_record(spec: RunSpec, exitcode: int | None) -> RunRecord:
    """The record of a run whose worker process died before it reported (a segfault in the
    engine, say): status ``crashed``, the signal or exit status in the message.

    Args:
        spec: the run the worker was executing.
        exitcode: the worker's exit code as :class:`multiprocessing.Process` gives it:
            -N for death by signal N.
    """
    scenario = SCENARIOS[spec.scenario]
    if exitcode is not None and exitcode < 0:
        try:
            how = f"killed by {signal.Signals(-exitcode).name} (signal {-exitcode})"
        except ValueError:
            how = f"killed by signal {-exitcode}"
    else:
        how = f"exited with status {exitcode}"
    return RunRecord(
        spec=spec,
        scenario_version=scenario.version,
        engine_version=ENGINES[spec.engine].version(),
        status=CRASHED,
        observables={
            name: Comparison.unavailable("the run did not end ok")
            for name in scenario.observable_names
        },
        message=f"the worker process running it died: {how}",
    )
