"""The harness's cost per step against a bare step loop of the same engine, on every
(scenario, engine) pair; what each loop does is said in :mod:`mechval.bench`.

Every pair's bare loop is first checked to give the harness's channels bit for bit, so
both do the same work. With ``--benchmark-enable`` each pair is then timed by
:func:`mechval.bench.step_cost`: harness and bare loop alternately, in CPU time, per step
the slope between a run and its first half, medians of REPEATS, the ratio printed (no
timing is asserted: the machine is shared and noisy).

Run with timings:  python -m pytest tests/bench --benchmark-enable -s
Without --benchmark-enable (the default) only the equality checks run (short runs).
"""

import pytest

from mechval.bench import check_bare_equals_harness, default_pairs, pair_spec, step_cost

CHECK_STEPS = 100  # enough rows for a block, the contacts and the readers' state to matter
TIMED_STEPS = 5000  # large against the build, small enough for a benchmark run
REPEATS = 7


@pytest.mark.filterwarnings("ignore:Benchmark fixture was not used")  # timed only when enabled
@pytest.mark.parametrize(("scenario", "engine"), default_pairs())
def test_harness_cost_per_step(benchmark, scenario, engine):
    check_bare_equals_harness(pair_spec(scenario, engine, CHECK_STEPS))
    if benchmark.disabled:
        return
    spec = pair_spec(scenario, engine, TIMED_STEPS)
    cost = benchmark.pedantic(step_cost, args=(spec, REPEATS), rounds=1, iterations=1)
    benchmark.group = "harness-over-bare"
    benchmark.extra_info.update(
        harness_us_per_step=cost.harness_us, bare_us_per_step=cost.bare_us, ratio=cost.ratio
    )
    print(
        f"\n{scenario}-{engine}: harness {cost.harness_us:.2f} us/step, bare loop "
        f"{cost.bare_us:.2f} us/step, ratio {cost.ratio:.3f}, whole execute / bare "
        f"{cost.whole_ratio:.3f}, compare {cost.compare_ms:.2f} ms/run (medians of {REPEATS})"
    )


def test_bench_command_prints_every_table_and_column():
    """``mechval bench --quick`` runs and prints each table with its columns (its figures
    are this machine's; none is asserted)."""
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "mechval.cli", "bench", "--quick"],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert out.startswith("# --quick:") and "too short and too few to compare" in out
    for heading in (
        "harness us",
        "bare us",
        "ratio",
        "whole/bare",
        "compare ms",
        "workers",
        "speed-up",
        "ms/run",
        "single runs (mj_step loop)",
        "execute_batch (one rollout)",
        "bare mujoco rollout",
    ):
        assert heading in out, heading
    for scenario, engine in default_pairs():
        assert any(line.split()[:2] == [scenario, engine] for line in out.splitlines())
