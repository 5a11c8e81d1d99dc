"""What the harness costs on this machine: ``mechval bench``.

Per step. For each (scenario, engine) the harness (:func:`mechval.runner.execute`) is
timed against a bare loop of the same engine, alternately, medians of ``repeats``:

- harness: the whole :func:`~mechval.runner.execute` less its comparison with the
  exact solution: input checks, build (through the engine's adapter), the step loop in
  blocks of CHECK_EVERY rows with the recording into preallocated arrays, the channels
  derived after each block, the divergence checks. The comparison, a fixed cost per
  run, is printed apart (``compare ms``), and the whole ``execute`` per step as well
  (``whole/bare``). Times are CPU time of this process (:func:`step_cost`), per row of
  runs of up to 5000 steps (:func:`pair_spec`), the build included on both sides.
- bare loop: the same adapter's build, then a plain Python loop of the engine's step
  and the same raw reads: MuJoCo ``mj_getState`` (full physics) into a preallocated
  array + ``mj_step`` + a copy of ``sensordata`` (and ``data.ctrl`` where the model has
  a control); Bullet and pymunk the scenario's raw samplers (its pybullet getters, or
  pymunk properties and arbiter impulses, as returned; the oscillator's force applied
  per step) appended to two lists around ``stepSimulation`` / ``Space.step``; textbook
  the integrator's step and copies of q and q̇. Beyond it the harness checks the inputs,
  allocates the trajectory, forms the channels per block (the scenario's vectorised
  reader: ``read_rollout``, ``derive``, ``channels``; angle unwraps stay a scalar
  loop there) and runs the divergence checks. The bare loop's raw reads, passed through
  the same reader afterwards (untimed), are checked equal to the harness's channels.

Per run. A sweep's wall time with 1 and 2 local workers
(:func:`mechval.sweep.run_sweep`), and the wall time of 10, 100 and 1000 short runs
(10 steps) stored in a fresh SQLite file, whose slope is the fixed cost per run.

Batched MuJoCo. Steps per second of one run alone, of a batch through
:func:`mechval.runner.execute_batch`, and of MuJoCo's own ``rollout`` on the same batch
without the harness.
"""

from __future__ import annotations

import math
import statistics
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mechval.engines import ENGINES
from mechval.runner import OK, RunSpec, execute, execute_batch, make_spec
from mechval.scenarios import SCENARIOS


@dataclass(frozen=True)
class StepCost:
    """The harness against the bare loop for one (scenario, engine)."""

    scenario: str
    """Scenario name."""
    engine: str
    """Engine name."""
    steps: int
    """Rows of each run (n_steps + 1)."""
    harness_us: float
    """Median µs per step of the harness: build, stepping, recording, channels, checks."""
    bare_us: float
    """Median µs per step of the bare loop: build, stepping, the same reads."""
    whole_us: float
    """Median µs per step of the whole execute (the comparison with the reference too)."""
    compare_ms: float
    """Median ms per run of the comparison with the reference (a fixed cost per run)."""

    @property
    def ratio(self) -> float:
        """Harness over bare loop, per step: the ratio of the medians."""
        return self.harness_us / self.bare_us

    @property
    def whole_ratio(self) -> float:
        """Whole execute over bare loop, per step: the ratio of the medians."""
        return self.whole_us / self.bare_us


def bare_loop(spec: RunSpec) -> np.ndarray:
    """The bare loop of ``spec``'s engine (module docstring); its channels, (n + 1, c)."""
    scenario, engine = SCENARIOS[spec.scenario], ENGINES[spec.engine]
    params = spec.validated_params()
    n_rows = spec.n_steps + 1
    values = np.full((n_rows, len(scenario.channels)), np.nan)
    with scenario.open(engine, params, spec.dt, spec.options) as simulation:
        raw = _BARE[spec.engine](simulation, n_rows, values)
        # Outside the timed loop's own work: the scenario's reader forms the channels.
        if spec.engine == "mujoco":
            simulation._scene.read_rollout(simulation.model, *raw, values)
        elif spec.engine == "textbook":
            simulation._ode.fill(*raw, values)
        else:
            simulation._model.derive(*raw, spec.dt, values)
    return values


def _bare_mujoco(simulation, n_rows, values):
    import mujoco

    model, data = simulation.model, simulation.data
    kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
    states = np.empty((n_rows, mujoco.mj_stateSize(model, kind)))
    sensors = np.empty((n_rows, model.nsensordata))
    controls = simulation.controls(n_rows)
    get_state, step, sensordata = mujoco.mj_getState, mujoco.mj_step, data.sensordata
    for k in range(n_rows):
        get_state(model, data, states[k], kind)
        if controls is not None:
            data.ctrl[:] = controls[k]
        step(model, data)
        sensors[k] = sensordata
    return states, sensors


def _bare_bullet(simulation, n_rows, values):
    model, p, client = simulation._model, simulation._p, simulation._client
    sample, sample_forces, step = model.sample, model.sample_forces, p.stepSimulation
    samples, force_samples = [], []
    for _ in range(n_rows):
        samples.append(sample())
        step(physicsClientId=client)
        force_samples.append(sample_forces())
    return samples, force_samples


def _bare_pymunk(simulation, n_rows, values):
    model, step, dt = simulation._model, simulation.space.step, simulation._dt
    sample, sample_forces = model.sample, model.sample_forces
    samples, force_samples = [], []
    for _ in range(n_rows):
        samples.append(sample())
        step(dt)
        force_samples.append(sample_forces())
    return samples, force_samples


def _bare_textbook(simulation, n_rows, values):
    q, v = np.empty((n_rows, len(simulation._q))), np.empty((n_rows, len(simulation._v)))
    step = simulation._step
    for k in range(n_rows):
        q[k], v[k] = simulation._q, simulation._v
        step()
    return q, v


_BARE: dict[str, Callable] = {
    "mujoco": _bare_mujoco,
    "bullet": _bare_bullet,
    "pymunk": _bare_pymunk,
    "textbook": _bare_textbook,
}


def check_bare_equals_harness(spec: RunSpec) -> None:
    """Raise AssertionError unless the bare loop's channels equal the harness's, bit for bit."""
    record = execute(spec, keep_trajectory=True)
    if record.status != OK:
        raise AssertionError(f"{spec.scenario} in {spec.engine}: {record.status} {record.message}")
    bare = bare_loop(spec)
    if not np.array_equal(bare, record.trajectory.values, equal_nan=True):
        raise AssertionError(f"{spec.scenario} in {spec.engine}: bare loop != harness")


def step_cost(spec: RunSpec, repeats: int) -> StepCost:
    """Harness and bare loop of ``spec``, timed alternately ``repeats`` times; medians.

    Timed in this process's CPU time (``time.process_time``), not wall time: on a machine
    shared with other work, wall time adds whatever the scheduler gave to others (medians
    of wall time varied by ±20% between runs here; CPU time does not count the waits).
    The harness's time is the whole ``execute`` less its comparison with the reference,
    timed by repeating that comparison on the run's trajectory; both sides include the
    build, so the harness's own fixed costs (input checks, allocation) are in its figure.
    """
    scenario = SCENARIOS[spec.scenario]
    params = spec.validated_params()
    cpu = time.process_time
    harness, whole, bare, compare = [], [], [], []
    for repetition in range(repeats):
        # Which side goes first alternates, so that neither always runs on a warmer cache.
        if repetition % 2:
            bare.append(_cpu_seconds(bare_loop, spec))
        started = cpu()
        record = execute(spec, keep_trajectory=True)
        whole.append(cpu() - started)
        if record.status != OK:  # it stopped early: its time per step would mean nothing
            raise RuntimeError(f"{spec.scenario} in {spec.engine}: {record.status}")
        started = cpu()
        scenario.compare(params, record.trajectory)
        compare.append(cpu() - started)
        harness.append(whole[-1] - compare[-1])
        if not repetition % 2:
            bare.append(_cpu_seconds(bare_loop, spec))
    steps = spec.n_steps + 1
    return StepCost(
        scenario=spec.scenario,
        engine=spec.engine,
        steps=steps,
        harness_us=1e6 * statistics.median(harness) / steps,
        bare_us=1e6 * statistics.median(bare) / steps,
        whole_us=1e6 * statistics.median(whole) / steps,
        compare_ms=1e3 * statistics.median(compare),
    )


def _cpu_seconds(function, *args) -> float:
    """CPU seconds of this process spent in ``function(*args)``."""
    started = time.process_time()
    function(*args)
    return time.process_time() - started


def default_pairs() -> list[tuple[str, str]]:
    """Every (scenario, engine) pair the engine supports with default parameters, for the
    engines that have a bare loop here (the built-in ones)."""
    pairs = []
    for name, scenario in SCENARIOS.items():
        for engine in _BARE:
            options = ENGINES[engine].default_options()
            if not ENGINES[engine].available():
                continue
            if scenario.unsupported_reason(engine, scenario.make_params(), options) is None:
                pairs.append((name, engine))
    return pairs


def pair_spec(scenario: str, engine: str, n_steps: int) -> RunSpec:
    """``n_steps`` of ``scenario`` at its report's dt (stiff contact needs its small dt), or
    fewer: at most the scenario's default duration, halved until the run ends ok (the
    spherical pendulum in symplectic Euler at dt = 5 ms blows up at 13.6 s of its 20 s; a
    run that diverges stops early and its time per step would mean nothing)."""
    chosen = SCENARIOS[scenario]
    dt = chosen.report_plan(quick=True).dt
    n_steps = min(n_steps, math.floor(chosen.default_duration / dt))
    while True:
        spec = make_spec(scenario, engine, dt=dt, duration=n_steps * dt)
        if n_steps <= 1 or execute(spec).status == OK:
            return spec
        n_steps //= 2


def sweep_wall_times(specs: list[RunSpec], jobs: Iterable[int] = (1, 2)) -> dict[int, float]:
    """Seconds of :func:`mechval.sweep.run_sweep` over ``specs`` with each number of workers."""
    from mechval.sweep import run_sweep

    times = {}
    for workers in jobs:
        started = time.perf_counter()
        run_sweep(specs, jobs=workers)
        times[workers] = time.perf_counter() - started
    return times


def pendulum_specs(count: int, n_steps: int, largest: float) -> list[RunSpec]:
    """``count`` MuJoCo pendulum runs of ``n_steps`` at dt = 1 ms, θ0 spread evenly from
    0.1 rad to below ``largest``: one model, runs that differ only in their initial state."""
    return [
        make_spec(
            "pendulum",
            "mujoco",
            dt=1e-3,
            duration=n_steps * 1e-3,
            params={"theta0": 0.1 + (largest - 0.1) * i / count},
        )
        for i in range(count)
    ]


def run_count_wall_times(counts: Iterable[int], n_steps: int = 10) -> dict[int, float]:
    """Seconds of ``count`` short pendulum runs (MuJoCo, ``n_steps`` each, θ0 varied) stored
    one by one in a fresh SQLite file: engine start, model compile, compare, store writes."""
    from mechval.store import ResultsStore
    from mechval.sweep import run_sweep

    times = {}
    for count in counts:
        specs = pendulum_specs(count, n_steps, largest=2.1)
        with tempfile.TemporaryDirectory() as folder:
            with ResultsStore(Path(folder) / "bench.sqlite") as store:
                started = time.perf_counter()
                run_sweep(specs, store=store, sweep=f"bench-{count}")
                times[count] = time.perf_counter() - started
    return times


@dataclass(frozen=True)
class BatchThroughput:
    """Steps per second of one MuJoCo batch, three ways."""

    runs: int
    """Runs in the batch."""
    steps: int
    """Rows of each run."""
    single: float
    """Steps/s of the runs executed one by one (mj_step loop, harness)."""
    batched: float
    """Steps/s of :func:`mechval.runner.execute_batch` (one rollout, harness)."""
    rollout: float
    """Steps/s of MuJoCo's own rollout on the same models and states, no harness."""


def batch_throughput(runs: int, n_steps: int, threads: int, repeats: int) -> BatchThroughput:
    """The pendulum in MuJoCo at ``runs`` amplitudes: one by one, batched, bare rollout."""
    from mechval.engines.mujoco_engine import rollout_together

    specs = pendulum_specs(runs, n_steps, largest=2.6)
    scenario, engine = SCENARIOS["pendulum"], ENGINES["mujoco"]

    def bare_rollout():
        simulations = [scenario.open(engine, s.validated_params(), s.dt, s.options) for s in specs]
        rollout_together(simulations, n_steps + 1, threads)

    single, batched, rollout = [], [], []
    for _ in range(repeats):
        for function, bucket in (
            (lambda: [execute(s) for s in specs], single),
            (lambda: execute_batch(specs, threads=threads), batched),
            (bare_rollout, rollout),
        ):
            started = time.perf_counter()
            function()
            bucket.append(time.perf_counter() - started)
    total = runs * (n_steps + 1)
    return BatchThroughput(
        runs=runs,
        steps=n_steps + 1,
        single=total / statistics.median(single),
        batched=total / statistics.median(batched),
        rollout=total / statistics.median(rollout),
    )


def main(*, quick: bool, out=print) -> None:
    """Measure and print every table of ``mechval bench`` (module docstring)."""
    n_steps, repeats = (200, 1) if quick else (5000, 9)
    pairs = default_pairs()
    if quick:
        out(
            "# --quick: one repetition of short runs, to show that every table is measured; "
            "its figures are too short and too few to compare (run `mechval bench` for those)"
        )
    out(
        f"# per step: up to {n_steps} steps per run (at most the scenario's default duration), "
        f"CPU time, medians of {repeats} alternate repetitions"
    )
    out(
        f"{'scenario':<18} {'engine':<9} {'steps':>6} {'harness us':>10} {'bare us':>8} "
        f"{'ratio':>6} {'whole/bare':>10} {'compare ms':>10}"
    )
    for scenario, engine in pairs:
        cost = step_cost(pair_spec(scenario, engine, n_steps), repeats)
        out(
            f"{scenario:<18} {engine:<9} {cost.steps:>6} {cost.harness_us:>10.2f} "
            f"{cost.bare_us:>8.2f} "
            f"{cost.ratio:>6.3f} {cost.whole_ratio:>10.3f} {cost.compare_ms:>10.2f}"
        )
    copies = 1 if quick else 8  # enough runs that two workers pay for their start
    sweep_specs = [pair_spec(s, e, 20 if quick else n_steps) for s, e in pairs] * copies
    walls = sweep_wall_times(sweep_specs)
    out(f"\n# sweep: {len(sweep_specs)} runs (every pair above x {copies}), local workers")
    out(f"{'workers':>7} {'wall s':>8} {'speed-up':>8}")
    for workers, seconds in walls.items():
        out(f"{workers:>7} {seconds:>8.3f} {walls[1] / seconds:>8.2f}")
    counts = (10, 20) if quick else (10, 100, 1000)
    out("\n# runs against wall time: pendulum in MuJoCo, 10 steps each, stored in SQLite")
    out(f"{'runs':>5} {'wall s':>8} {'ms/run':>7}")
    for count, seconds in run_count_wall_times(counts).items():
        out(f"{count:>5} {seconds:>8.3f} {1e3 * seconds / count:>7.2f}")
    runs, steps = (4, 200) if quick else (32, 5000)
    batch = batch_throughput(runs, steps, threads=2, repeats=repeats)
    out(f"\n# batched MuJoCo: pendulum, {batch.runs} runs x {batch.steps} steps, 2 threads")
    out(f"{'path':<28} {'steps/s':>10}")
    out(f"{'single runs (mj_step loop)':<28} {batch.single:>10.0f}")
    out(f"{'execute_batch (one rollout)':<28} {batch.batched:>10.0f}")
    out(f"{'bare mujoco rollout':<28} {batch.rollout:>10.0f}")
