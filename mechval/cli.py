"""The ``mechval`` command: list, run, report, claims, teach, compare, bench, migrate.

Every input is validated before any engine is built, and the results file before
the first run; a bad one ends the command with exit status 2 and one line on
stderr that names the field and the value. Exit statuses: 0 done; 1 ``run``
finished but no run ended ok (or, with ``--check``, an observable failed its band),
``claims`` found a claim refuted or unchecked, or ``compare`` found something that got
worse (with ``--gate verdict``: a verdict that flipped from pass to fail); 2 bad input or
an unusable results file; 128 + N stopped by signal N (130 Ctrl-C, 143 SIGTERM), every
finished run kept.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import json
import math
import os
import signal
import sys
import time
from collections import Counter
from collections.abc import Iterator, Sequence

from mechval.cluster import ClusterError, DaskExecutor
from mechval.compare import DEFAULT_FLOOR, DEFAULT_THRESHOLD, Side, compare_sweeps, summary_text
from mechval.engines import ENGINES, get_engine
from mechval.engines.base import plain_number
from mechval.records import format_error, one_line, option_label
from mechval.runner import OK, RunRecord, RunSpec, make_spec
from mechval.scenarios import SCENARIOS, get_scenario
from mechval.store import DEFAULT_PATH, LOCK_TIMEOUT, ResultsStore, StoreError, migrate
from mechval.sweep import SweepInterrupted, fit_orders, held_runs, new_sweep_name, run_sweep
from mechval.verdicts import FAIL, OFF, VERDICTS, band_json, judged_json, verdict, worst

DEFAULT_DT = 0.001
"""Time step of ``mechval run`` without ``--dt``, s."""

MAX_JOBS = 256
"""Most worker processes: more is a typo, and each holds an engine in memory."""

SCHEDULER_VARIABLE = "MECHVAL_SCHEDULER"
"""Environment variable with the Dask scheduler's address, for ``--executor dask``."""


class UsageError(ValueError):
    """Bad command-line input: printed as one line, exit status 2."""


class _StoreOnce(argparse._StoreAction):
    """A single-valued option given twice is refused, not silently the last one."""

    def __call__(self, parser, namespace, values, option_string=None):
        seen = namespace.__dict__.setdefault("_given_once", set())
        if self.dest in seen:
            raise UsageError(f"{option_string} is given twice; give it once")
        seen.add(self.dest)
        super().__call__(parser, namespace, values, option_string)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.register("action", None, _StoreOnce)
        self.register("action", "store", _StoreOnce)

    def error(self, message: str):  # one line, not argparse's usage block
        raise UsageError(message)

    def parse_args(self, *args, **kwargs):
        namespace = super().parse_args(*args, **kwargs)
        namespace.__dict__.pop("_given_once", None)
        return namespace


class Stopped(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived: the sweep stops as on Ctrl-C and keeps what finished."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _raise_stopped(signum: int, frame) -> None:
    raise Stopped(signum)


@contextlib.contextmanager
def _stop_on_signals() -> Iterator[None]:
    """SIGINT and SIGTERM both stop a command as Ctrl-C does; the old handlers come back
    after (main() may be called in-process, by tests)."""
    previous = {number: signal.signal(number, _raise_stopped) for number in _SIGNALS}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _check_jobs(jobs: int) -> int:
    if not 1 <= jobs <= MAX_JOBS:
        raise UsageError(f"--jobs must be between 1 and {MAX_JOBS}, got {jobs}")
    return jobs


def _check_executor(args: argparse.Namespace) -> None:
    """``--executor`` and ``--scheduler`` agree; with dask, ``args.scheduler`` is the
    address (the flag, else $MECHVAL_SCHEDULER). Nothing is contacted yet."""
    if args.executor == "local":
        if args.scheduler is not None:
            raise UsageError(
                f"--scheduler {args.scheduler!r} is for --executor dask, and the executor is "
                "local (the default): add --executor dask or drop --scheduler"
            )
        return
    if args.scheduler is None:
        args.scheduler = os.environ.get(SCHEDULER_VARIABLE)
    if args.scheduler is None or not args.scheduler.strip():
        raise UsageError(
            f"--executor dask needs the scheduler's address: --scheduler ADDRESS or "
            f"{SCHEDULER_VARIABLE}=ADDRESS, got {args.scheduler!r}"
        )


@contextlib.contextmanager
def _executor(args: argparse.Namespace) -> Iterator[DaskExecutor | None]:
    """The Dask cluster the runs go to, connected and checked; None for the local pool."""
    if args.executor == "local":
        yield None
        return
    try:
        cluster = DaskExecutor(args.scheduler)
    except ClusterError as problem:
        raise UsageError(f"--scheduler: {problem}") from None
    with cluster:
        failures = cluster.allowed_failures
        if failures != 1:
            tries = "as often as it allows" if failures is None else f"{failures + 1} times"
            print(
                f"mechval: note: the Dask scheduler at {args.scheduler} tries a run whose "
                f"worker died {tries} before it is recorded crashed; set "
                "distributed.scheduler.allowed-failures to 1 there to retry it once",
                file=sys.stderr,
            )
        yield cluster


def _check_lock_timeout(raw: str) -> float:
    try:
        seconds = plain_number(raw)
    except (TypeError, ValueError):
        raise UsageError(f"--lock-timeout must be a number of seconds, got {raw!r}") from None
    if not (math.isfinite(seconds) and seconds > 0):
        raise UsageError(f"--lock-timeout must be a finite number > 0, got {raw!r}")
    return seconds


def _check_sweep(name: str | None) -> str | None:
    """A sweep name the store and one-line messages can hold, or None for a new one."""
    if name is None:
        return None
    if not name.strip() or not name.isprintable() or len(name) > 200:
        raise UsageError(f"--sweep must be a name of 1 to 200 printable characters, got {name!r}")
    return name


def _check_db(raw: str) -> str:
    if not raw.strip():
        raise UsageError(f"--db must name a file, got {raw!r}")
    return raw


def _existing_db(path: str) -> str:
    """``path``, which a command that only reads (or upgrades) a results file needs to
    exist: opening a missing one would create an empty store there."""
    if not os.path.isfile(path):
        raise UsageError(f"--db: no results file at {path!r}")
    return path


def _open_store(args: argparse.Namespace) -> ResultsStore:
    """The results file, checked before any run; a problem is a one-line --db error."""
    try:
        return ResultsStore(args.db, lock_timeout=args.lock_timeout)
    except StoreError as problem:
        raise UsageError(f"--db: {problem}") from None


def _no_duplicates(values: Sequence, flag: str) -> None:
    seen = set()
    for value in values:
        if value in seen:
            raise UsageError(f"{flag} {value} is given twice")
        seen.add(value)


def _pairs(items: Sequence[str], flag: str) -> list[tuple[str, str]]:
    """NAME=VALUE items as pairs; a name given twice is an error, not "last one wins"."""
    pairs: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise UsageError(f"{flag} expects NAME=VALUE, got {item!r}")
        if name in pairs:
            raise UsageError(f"{flag} {name} is given twice ({pairs[name]!r} and {value!r})")
        pairs[name] = value.strip()
    return list(pairs.items())


def _engine_options(items: Sequence[str]) -> dict[str, dict[str, str]]:
    """``ENGINE.KEY=VALUE`` items grouped by engine; the engine must exist."""
    grouped: dict[str, dict[str, str]] = {}
    for key, value in _pairs(items, "--option"):
        engine, dot, option = key.partition(".")
        if not dot or not option:
            raise UsageError(f"--option expects ENGINE.KEY=VALUE, got {key}={value!r}")
        get_engine(engine)
        grouped.setdefault(engine, {})[option] = value
    return grouped


def _scoped_params(items: Sequence[str], scenarios: Sequence[str]) -> dict[str, dict[str, str]]:
    """``--param`` values per selected scenario.

    ``NAME=V`` applies to every selected scenario that has a parameter NAME and is an
    error only if none has it; ``SCENARIO.NAME=V`` applies to that scenario alone (which
    must be selected and have NAME) and wins over an unscoped NAME for it.
    """
    general: dict[str, str] = {}
    scoped: dict[str, dict[str, str]] = {name: {} for name in scenarios}
    for key, value in _pairs(items, "--param"):
        owner, dot, name = key.rpartition(".")
        if not dot:
            having = [s for s in scenarios if name in get_scenario(s).params_type.field_names()]
            if not having:
                raise UsageError(
                    f"--param {name}: no selected scenario has a parameter {name!r} "
                    f"(scenarios: {', '.join(scenarios)}; see `mechval list`)"
                )
            general[name] = value
            continue
        get_scenario(owner)
        if owner not in scenarios:
            raise UsageError(
                f"--param {key} is for scenario {owner!r}, which is not selected "
                f"(scenarios: {', '.join(scenarios)})"
            )
        known = get_scenario(owner).params_type.field_names()
        if name not in known:
            raise UsageError(
                f"--param {key}: scenario {owner!r} has no parameter {name!r} "
                f"(parameters: {', '.join(known)})"
            )
        scoped[owner][name] = value
    return {
        scenario: {
            **{
                k: v
                for k, v in general.items()
                if k in get_scenario(scenario).params_type.field_names()
            },
            **scoped[scenario],
        }
        for scenario in scenarios
    }


def plan_runs(args: argparse.Namespace) -> list[RunSpec]:
    """Every (scenario, engine, dt) the filters select, validated; no engine is built."""
    scenarios = args.scenario or list(SCENARIOS)
    engines = args.engine or list(ENGINES)
    _no_duplicates(scenarios, "--scenario")
    _no_duplicates(engines, "--engine")
    for name in scenarios:
        get_scenario(name)
    for name in engines:
        get_engine(name)
    params = _scoped_params(args.param, scenarios)
    options = _engine_options(args.option)
    for engine, engine_options in options.items():
        get_engine(engine).check_options(engine_options)
        if engine not in engines:  # an option that would be silently ignored
            raise UsageError(
                f"--option {engine}.* is for engine {engine!r}, which is not selected "
                f"(engines: {', '.join(engines)})"
            )
    # The same time step twice ("0.01 1e-2") would run, and store, the same run twice:
    # refused before any run is checked (a bad dt is make_spec's to name).
    _no_duplicates([repr(_number_or_text(dt)) for dt in args.dt], "--dt")
    specs = []
    for scenario in scenarios:
        for engine in engines:
            for dt in args.dt or [DEFAULT_DT]:
                specs.append(
                    make_spec(
                        scenario,
                        engine,
                        dt=dt,
                        duration=args.duration,
                        params=params[scenario],
                        options=options.get(engine),
                    )
                )
    return specs


def _number_or_text(value: str) -> float | str:
    try:
        return plain_number(value)
    except ValueError:
        return value


def _verdict_text(record: RunRecord) -> str:
    """A record's verdicts in one cell: the worst, then the observables that fail, e.g.
    ``fail: period; 3 pass, 1 no band``."""
    judged = {name: verdict(record, name).verdict for name in record.observables}
    counts = Counter(judged.values())
    failing = [name for name, v in judged.items() if v in (FAIL, OFF)]
    text = ", ".join(f"{counts[v]} {v}" for v in VERDICTS if counts[v])
    return f"{worst(list(judged.values()))}: {', '.join(failing)}; {text}" if failing else text


def _failures(records: list[RunRecord]) -> list[str]:
    """``scenario/engine option set dt observable: why`` of every observable that fails its
    band or whose band's prediction is off."""
    failures = []
    for record in records:
        for name in record.observables:
            judged = verdict(record, name)
            if judged.verdict in (FAIL, OFF):
                spec = record.spec
                label = option_label(spec.engine, spec.options)
                failures.append(
                    f"{spec.scenario} {label} dt={spec.dt:g} {name}: {judged.verdict} "
                    f"({judged.why})"
                )
    return failures


def _print_table(records: list[RunRecord]) -> None:
    by_scenario: dict[str, list[RunRecord]] = {}
    for record in records:
        by_scenario.setdefault(record.spec.scenario, []).append(record)
    for scenario_name, members in by_scenario.items():
        names = SCENARIOS[scenario_name].observable_names
        header = [
            "engine",
            "version",
            "option set",
            "dt",
            "status",
            *[f"{n} err" for n in names],
            "verdict",
        ]
        rows = []
        for record in members:
            options = option_label(record.spec.engine, record.spec.options)
            status = record.status
            if record.diverged_at is not None:
                status += f"@{record.diverged_at:.4g}s"
            rows.append(
                [
                    record.spec.engine,
                    record.engine_version,
                    options,
                    f"{record.spec.dt:g}",
                    status,
                    *[format_error(record.observables[n].abs_error) for n in names],
                    _verdict_text(record),
                ]
            )
        widths = [
            max(len(str(cell)) for cell in column) for column in zip(header, *rows, strict=True)
        ]
        params = ", ".join(f"{k}={v:g}" for k, v in members[0].spec.params.items())
        print(f"{scenario_name} ({params})")
        for line in [header, *rows]:
            print(
                "  ".join(
                    str(cell).ljust(width) for cell, width in zip(line, widths, strict=True)
                ).rstrip()
            )
        for record in members:
            if record.message:
                print(f"  note: {record.spec.engine} {record.status}: {record.message}")


def describe_scenario(scenario) -> dict:
    """A scenario as ``mechval list --format json`` prints it."""
    params = scenario.make_params()
    return {
        "name": scenario.name,
        "version": scenario.version,
        "summary": scenario.summary,
        "params": scenario.params_type.describe(),
        "observables": [
            {"name": o.name, "unit": o.unit, "kind": str(o.kind), "doc": o.doc}
            for o in scenario.observables
        ],
        "bands": [band_json(band) for band in scenario.bands],
        "claims": [
            {"name": claim.name, "claim": claim.text, "check": claim.check}
            for claim in scenario.all_claims()
        ],
        # With its default parameters and each engine's default profile.
        "engines": {
            engine.name: scenario.unsupported_reason(engine.name, params, engine.default_options())
            or "supported"
            for engine in ENGINES.values()
        },
    }


def describe_engine(engine) -> dict:
    """An engine as ``mechval list --format json`` prints it."""
    return {
        "name": engine.name,
        "version": engine.version(),
        "installed": engine.available(),
        "install": f"python -m pip install {engine.distribution}",
        "profile": engine.profile_doc,
        "options": [
            {"name": o.name, "default": o.default, "choices": o.choices, "doc": o.doc}
            for o in engine.options
        ],
    }


def cmd_list(args: argparse.Namespace) -> int:
    """Scenarios and engines, with versions, parameters, and whether each engine imports."""
    scenarios = [describe_scenario(s) for s in SCENARIOS.values()]
    engines = [describe_engine(e) for e in ENGINES.values()]
    if args.format == "json":
        print(json.dumps({"scenarios": scenarios, "engines": engines}, indent=2))
        return 0
    print("scenarios:")
    for s in scenarios:
        params = ", ".join(
            f"{p['name']}={p['default']:g}" + ("" if p["unit"] == "1" else f" {p['unit']}")
            for p in s["params"]
        )
        print(f"  {s['name']} (v{s['version']}): {s['summary']}")
        print(f"      params: {params}")
        print(f"      observables: {', '.join(o['name'] for o in s['observables'])}")
        for engine, support in s["engines"].items():
            if support != "supported":
                print(f"      not in {engine}: {support}")
    print("engines:")
    for e in engines:
        state = "ok" if e["installed"] else f"not installed ({e['install']})"
        options = ", ".join(f"{o['name']}={o['default']}" for o in e["options"])
        print(f"  {e['name']} {e['version']}: {state}; options: {options}")
    return 0


def _print_stopped(stop: SweepInterrupted, db: str, sweep: str, after: str) -> int:
    """The one line of a sweep stopped by a signal; return the exit status, 128 + signal."""
    name = signal.Signals(stop.signum).name
    print(
        f"mechval: stopped by {name}: kept {len(stop.records)} of {stop.planned} runs in "
        f"{db} (sweep {sweep}); {after}",
        file=sys.stderr,
        flush=True,
    )
    return 128 + stop.signum


def _judged_record_json(record: RunRecord) -> dict:
    """A record as ``run --format json`` prints it: each observable with its verdict and band."""
    data = record.to_json()
    for name, observable in data["observables"].items():
        observable.update(judged_json(verdict(record, name)))
    return data


def cmd_run(args: argparse.Namespace) -> int:
    """Run the selected cases, store them, print the records."""
    specs = plan_runs(args)
    sweep_option = _check_sweep(args.sweep)

    def progress(done: int, planned: int, record: RunRecord) -> None:
        print(
            f"[{done}/{planned}] {record.spec.engine} dt={record.spec.dt:g} {record.status}",
            file=sys.stderr,
            flush=True,
        )

    with _executor(args) as executor, _open_store(args) as store:
        sweep = sweep_option or new_sweep_name(store, "run")
        held = len(held_runs(store, sweep, specs)) if sweep_option else 0
        if held:
            print(
                f"sweep {sweep}: {held} of {len(specs)} runs already stored, "
                f"running the other {len(specs) - held}",
                file=sys.stderr,
            )
        try:
            records = run_sweep(
                specs,
                store=store,
                sweep=sweep,
                jobs=args.jobs,
                progress=None if args.quiet else progress,
                executor=executor,
            )
        except SweepInterrupted as stop:
            return _print_stopped(
                stop,
                args.db,
                sweep,
                f"`mechval run` with the same options and --sweep {sweep} runs the others",
            )
        fits = fit_orders(records)
        store.add_convergence(fits, sweep)
    if args.format == "json":
        print(json.dumps([_judged_record_json(record) for record in records], indent=2))
    else:
        _print_table(records)
        for fit in fits:
            stderr = "" if fit.order_stderr is None else f" ± {fit.order_stderr:.2f}"
            options = ",".join(f"{k}={v}" for k, v in fit.options.items())
            print(
                f"order of {fit.observable} error, {fit.engine} {options}: "
                f"{fit.order:.2f}{stderr} ({fit.n_points} dt from {fit.dt_min:g} "
                f"to {fit.dt_max:g})"
            )
    new = len(records) - held
    before = f"; {held} were stored before" if held else ""
    print(f"stored {new} runs in {args.db} (sweep {sweep}{before})", file=sys.stderr)
    if args.check:
        failures = _failures(records)
        for line in failures:
            print(f"mechval: check: {line}", file=sys.stderr)
        if failures:
            return 1
    if not any(record.status == OK for record in records):
        counts = Counter(record.status for record in records)
        first = next(record for record in records if record.status != OK)
        print(
            "mechval: no run ended ok ("
            + ", ".join(f"{n} {status}" for status, n in counts.items())
            + f"); first: {first.spec.engine}: {one_line(first.message)}",
            file=sys.stderr,
        )
        return 1
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """Run every selected scenario's report plan and write the HTML and Markdown pages."""
    from mechval.report import RenderFailed, build_report

    for name in args.scenario:
        get_scenario(name)
    _no_duplicates(args.engine, "--engine")
    for name in args.engine:
        get_engine(name)
    if args.sweep is not None:
        return _render_stored(args)

    def progress(done: int, planned: int, record: RunRecord) -> None:
        spec = record.spec
        options = ",".join(f"{k}={v}" for k, v in spec.options.items())
        print(
            f"[{done}/{planned}] {spec.scenario} {spec.engine} {options} dt={spec.dt:g} "
            f"{record.status}",
            file=sys.stderr,
            flush=True,
        )

    from mechval.report import report_folders
    from mechval.report.render import check_report_name
    from mechval.report.suite import plan_suites

    if not args.out.strip():
        raise UsageError(f"--out must name a folder, got {args.out!r}")
    try:
        check_report_name(args.name)
    except ValueError as problem:
        raise UsageError(f"--name: {problem}") from None
    try:  # the folders the pages go into, before the store is opened or anything runs
        report_folders(
            args.out, plan_suites(args.scenario or None, quick=args.quick)[0], force=args.force
        )
    except ValueError as problem:
        raise UsageError(f"--out: {problem}") from None
    started = time.perf_counter()
    with _executor(args) as executor:
        try:
            directory = build_report(
                args.scenario or None,
                name=args.name,
                db=args.db,
                out_dir=args.out,
                jobs=args.jobs,
                quick=args.quick,
                progress=None if args.quiet else progress,
                force=args.force,
                lock_timeout=args.lock_timeout,
                engines=args.engine or None,
                executor=executor,
            )
        except SweepInterrupted as stop:
            return _print_stopped(stop, args.db, stop.sweep, "no report written")
        except RenderFailed as failure:
            print(
                f"mechval: error: the runs are stored in {args.db} (sweep {failure.sweep}) but "
                f"the pages were not written: {one_line(failure.__cause__)}; render them with "
                f"`mechval report --db {args.db} --sweep {failure.sweep} --out DIR`",
                file=sys.stderr,
            )
            return 1
        except StoreError as problem:
            raise UsageError(f"--db: {problem}") from None
    elapsed = time.perf_counter() - started
    print(f"wrote {directory / 'index.html'} and {directory / 'README.md'} in {elapsed:.1f} s")
    return 0


def _render_stored(args: argparse.Namespace) -> int:
    """``mechval report --sweep NAME``: write the pages of a stored sweep, running nothing."""
    from mechval.report import render_sweep, report_folders, stored_suites

    sweep = _check_sweep(args.sweep)
    if args.engine:
        raise UsageError("--engine selects what a new report runs; a stored --sweep is drawn as is")
    if args.executor != "local":
        raise UsageError(
            f"--executor {args.executor} runs a new report's runs; a stored --sweep is drawn here"
        )
    if not args.out.strip():
        raise UsageError(f"--out must name a folder, got {args.out!r}")
    started = time.perf_counter()
    _existing_db(args.db)
    with _open_store(args) as store:
        try:
            suites, unplanned = stored_suites(store, sweep, args.scenario or None, quick=args.quick)
        except StoreError as problem:
            raise UsageError(f"--db: {problem}") from None
        except ValueError as problem:
            raise UsageError(f"--sweep: {problem}") from None
        try:
            report_folders(args.out, suites, force=args.force)
        except ValueError as problem:
            raise UsageError(f"--out: {problem}") from None
        # --jobs draws the pages in parallel; the sweep's time is read from the store
        directory = render_sweep(
            store, sweep, suites, args.out, unplanned=unplanned, jobs=args.jobs, force=args.force
        )
    elapsed = time.perf_counter() - started
    print(f"wrote {directory / 'index.html'} and {directory / 'README.md'} in {elapsed:.1f} s")
    return 0


def _check_threshold(raw: str, flag: str) -> float:
    try:
        value = plain_number(raw)
    except (TypeError, ValueError):
        raise UsageError(f"{flag} must be a number, got {raw!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise UsageError(f"{flag} must be a finite number >= 0, got {raw!r}")
    return value


def cmd_compare(args: argparse.Namespace) -> int:
    """Compare two stored sweeps; exit 1 if anything got worse (``--gate error``) or only
    if a verdict went from pass to fail (``--gate verdict``)."""
    threshold = _check_threshold(args.threshold, "--threshold")
    floor = _check_threshold(args.floor, "--floor")
    lock_timeout = _check_lock_timeout(args.lock_timeout)
    dbs = [_existing_db(_check_db(db)) for db in args.dbs or [DEFAULT_PATH]]
    if len(dbs) > 2:
        raise UsageError(f"--db is given {len(dbs)} times: once (both sweeps) or twice (A, B)")
    sweeps = [_check_sweep(args.a), _check_sweep(args.b)]
    if args.out is not None:
        _check_compare_out(args.out, args.force)
    sides = []
    for sweep, db in zip(sweeps, [dbs[0], dbs[-1]], strict=True):
        try:
            with ResultsStore(db, lock_timeout=lock_timeout) as store:
                sides.append(Side.load(store, sweep))
        except StoreError as problem:
            raise UsageError(f"--db: {problem}") from None
        except ValueError as problem:
            raise UsageError(f"sweep {sweep}: {problem}") from None
    result = compare_sweeps(*sides, threshold=threshold, floor=floor, gate=args.gate)
    if args.format == "json":
        print(json.dumps(result.to_json(), indent=2))
    else:
        print("\n".join(summary_text(result)))
    if args.out is not None:
        from mechval.report.comparison import comparison_sections
        from mechval.report.render import write_report

        title = f"mechval compare: {sides[0].sweep} → {sides[1].sweep}"
        write_report(args.out, title, comparison_sections(result), force=True)
        print(f"wrote {args.out}/index.html and {args.out}/README.md", file=sys.stderr)
    return result.exit_status


def _check_compare_out(out: str, force: bool) -> None:
    from mechval.report.render import check_report_dir

    if not out.strip():
        raise UsageError(f"--out must name a folder, got {out!r}")
    try:
        check_report_dir(out, force=force)
    except ValueError as problem:
        raise UsageError(f"--out: {problem}") from None


def cmd_migrate(args: argparse.Namespace) -> int:
    """Upgrade a results file of an older mechval to this one's schema."""
    from mechval.store import SCHEMA_VERSION

    _existing_db(args.db)
    try:
        version = migrate(args.db, lock_timeout=args.lock_timeout)
    except StoreError as problem:
        raise UsageError(f"--db: {problem}") from None
    if version == SCHEMA_VERSION:
        print(f"{args.db} already has schema version {SCHEMA_VERSION}: nothing to do")
    else:
        print(f"{args.db}: schema version {version} upgraded to {SCHEMA_VERSION}, every run kept")
    return 0


def cmd_teach(args: argparse.Namespace) -> int:
    """Compute and write the lesson on integrator error (and, if asked, its notebook)."""
    from mechval import teach
    from mechval.report.render import check_report_dir

    if not args.out.strip():
        raise UsageError(f"--out must name a folder, got {args.out!r}")
    try:  # before anything runs
        check_report_dir(args.out, force=args.force)
    except ValueError as problem:
        raise UsageError(f"--out: {problem}") from None
    if args.notebook is not None and not args.notebook.endswith(".ipynb"):
        raise UsageError(f"--notebook must name an .ipynb file, got {args.notebook!r}")
    if args.notebook is not None:
        try:
            teach.check_notebook_path(args.notebook, force=args.force)
        except ValueError as problem:
            raise UsageError(f"--notebook: {problem}") from None
    started = time.perf_counter()
    directory = teach.write_lesson(args.out, force=args.force)
    print(f"lesson written to {directory}/index.html and README.md", end="")
    if args.notebook is not None:
        teach.write_notebook(args.notebook, force=args.force)
        print(f"; notebook to {args.notebook}", end="")
    print(f" ({time.perf_counter() - started:.1f} s)")
    return 0


def cmd_claims(args: argparse.Namespace) -> int:
    """Run the scenarios' claims; print each with its status and evidence. Exit 1 if any is
    refuted or could not be checked."""
    from mechval.claims import CONFIRMED, FINDING, evaluate

    scenarios = args.scenario or list(SCENARIOS)
    for name in scenarios:
        get_scenario(name)  # an unknown name is refused before any run
    _no_duplicates(scenarios, "--scenario")
    results = evaluate(scenarios, jobs=args.jobs, names=args.name)
    if args.name and not results:
        raise UsageError(f"no claim is named {', '.join(args.name)} in {', '.join(scenarios)}")
    if args.format == "json":
        print(json.dumps([result.to_json() for result in results], indent=2))
    else:
        for result in results:
            print(f"{result.status:9}  {result.scenario}/{result.name}: {result.claim}")
            print(f"           check: {result.check}")
            print(f"           evidence: {result.evidence}")
        counts = Counter(result.status for result in results)
        print(", ".join(f"{n} {status}" for status, n in counts.most_common()), file=sys.stderr)
    return 0 if all(r.status in (CONFIRMED, FINDING) for r in results) else 1


def cmd_bench(args: argparse.Namespace) -> int:
    """``mechval bench``: print the tables of :mod:`mechval.bench`."""
    from mechval import bench

    bench.main(quick=args.quick, out=lambda line: print(line, flush=True))
    return 0


Commands = argparse._SubParsersAction
"""What ``add_subparsers`` returns: each ``_add_*_parser`` adds its command to it."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``mechval``: one function per command adds its subparser, in
    the order ``mechval --help`` lists them."""
    parser = _Parser(prog="mechval", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(
        dest="command",
        required=True,
        parser_class=_Parser,
        metavar="{list,run,report,claims,teach,compare,bench,migrate}",
    )
    for add_parser in (
        _add_list_parser,
        _add_run_parser,
        _add_report_parser,
        _add_teach_parser,
        _add_compare_parser,
        _add_claims_parser,
        _add_bench_parser,
        _add_migrate_parser,
    ):
        add_parser(commands)
    return parser


def _add_list_parser(commands: Commands) -> None:
    listing = commands.add_parser("list", help="scenarios and engines with versions")
    _format_argument(listing)
    listing.set_defaults(handler=cmd_list)


def _add_run_parser(commands: Commands) -> None:
    run = commands.add_parser("run", help="run scenarios in engines and compare with the exact")
    _case_arguments(run)
    _store_arguments(run)
    _format_argument(run)
    run.add_argument(
        "--check",
        action="store_true",
        help="exit 1 if any observable fails its band (or its band's prediction is off); "
        "a known limit is within its expectation",
    )
    _jobs_argument(run, default=1)
    _executor_arguments(run)
    run.add_argument(
        "--sweep",
        default=None,
        help="name stored with these runs; a sweep the file holds is resumed: its runs are "
        "not run again (default: a new name, run-<UTC time>)",
    )
    _quiet_argument(run)
    run.set_defaults(handler=cmd_run)


def _case_arguments(run: argparse.ArgumentParser) -> None:
    """What ``mechval run`` runs: scenarios, engines, their parameters and options, dt."""
    run.add_argument("--scenario", action="append", default=[], help="scenario (repeatable)")
    run.add_argument("--engine", action="append", default=[], help="engine (repeatable)")
    run.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="scenario parameter (repeatable): NAME=VALUE for every selected scenario that "
        "has NAME, SCENARIO.NAME=VALUE for one, e.g. theta0=2.0 or bounce.height=1; "
        "see `mechval list`",
    )
    run.add_argument(
        "--dt",
        nargs="+",
        action="extend",
        default=[],
        help=f"time step(s), s (default {DEFAULT_DT})",
    )
    run.add_argument("--duration", default=None, help="simulated time, s (default: the scenario's)")
    run.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="ENGINE.KEY=VALUE",
        help="engine option (repeatable), e.g. mujoco.integrator=RK4; see `mechval list`",
    )


def _add_report_parser(commands: Commands) -> None:
    report = commands.add_parser(
        "report", help="run every scenario's report plan and write one page per scenario"
    )
    report.add_argument(
        "--scenario", action="append", default=[], help="scenario (repeatable; default: all)"
    )
    report.add_argument("--name", default="all", help="name of the sweep in the results file")
    report.add_argument(
        "--engine",
        action="append",
        default=[],
        help="run only this engine's part of the plans (repeatable; default: all)",
    )
    report.add_argument(
        "--sweep",
        default=None,
        help="render this stored sweep of --db again without running anything (--name and "
        "--engine are for new reports)",
    )
    report.add_argument(
        "--out", default="reports", help="parent folder: OUT/<scenario>/ and the OUT/index"
    )
    report.add_argument("--quick", action="store_true", help="the plans' small versions")
    report.add_argument(
        "--force",
        action="store_true",
        help="write into --out and its scenario folders even if they exist and were not "
        "written by mechval",
    )
    _store_arguments(report)
    _jobs_argument(report, default=2)
    _executor_arguments(report)
    _quiet_argument(report)
    report.set_defaults(handler=cmd_report)


def _add_teach_parser(commands: Commands) -> None:
    lesson = commands.add_parser(
        "teach", help="write the lesson on integrator error, computed from pendulum runs"
    )
    lesson.add_argument("--out", default="docs/lesson", help="folder of the lesson's pages")
    lesson.add_argument(
        "--notebook",
        default=None,
        metavar="PATH",
        help="also write the lesson's notebook there (docs/integrator_error.ipynb)",
    )
    lesson.add_argument(
        "--force",
        action="store_true",
        help="write into --out and over --notebook even if mechval did not write them",
    )
    lesson.set_defaults(handler=cmd_teach)


def _add_compare_parser(commands: Commands) -> None:
    compare = commands.add_parser(
        "compare",
        help="what got better or worse from sweep A to sweep B, with both verdicts (exit 1 if "
        "worse; with --gate verdict only if a verdict went from pass to fail)",
    )
    compare.add_argument("a", metavar="A", help="the old sweep's name")
    compare.add_argument("b", metavar="B", help="the new sweep's name")
    compare.add_argument(  # not _store_arguments: one file per side
        "--db",
        dest="dbs",
        metavar="PATH",
        action="append",
        default=[],
        help=f"results file: once for both sweeps, twice for A's then B's (default {DEFAULT_PATH})",
    )
    compare.add_argument(
        "--threshold",
        default=str(DEFAULT_THRESHOLD),
        help=f"relative change of an error that counts (default {DEFAULT_THRESHOLD:g})",
    )
    compare.add_argument(
        "--floor",
        default=str(DEFAULT_FLOOR),
        help="errors are raised to this (or the observable's convergence floor, if larger) "
        f"before comparing, so round-off does not count (default {DEFAULT_FLOOR:g})",
    )
    compare.add_argument(
        "--gate",
        choices=("error", "verdict"),
        default="error",
        help="exit 1 when anything got worse (error: an error beyond --threshold, a status, "
        "a verdict flip; the default) or only when a verdict went from pass to fail or "
        "prediction off (verdict)",
    )
    compare.add_argument("--out", default=None, help="also write the comparison page here")
    compare.add_argument(
        "--force", action="store_true", help="write into --out even if it is not mechval's"
    )
    _lock_timeout_argument(compare)
    _format_argument(compare)
    compare.set_defaults(handler=cmd_compare)


def _add_claims_parser(commands: Commands) -> None:
    claims = commands.add_parser(
        "claims", help="check the report's explanations: each claim against the runs it names"
    )
    claims.add_argument("--scenario", action="append", help="only this scenario (repeatable)")
    claims.add_argument("--name", action="append", help="only the claim of this name (repeatable)")
    _format_argument(claims)
    _jobs_argument(claims, default=os.cpu_count() or 1)
    claims.set_defaults(handler=cmd_claims)


def _add_bench_parser(commands: Commands) -> None:
    bench = commands.add_parser(
        "bench", help="the harness's cost per step and per run on this machine"
    )
    bench.add_argument("--quick", action="store_true", help="short runs, one repetition")
    bench.set_defaults(handler=cmd_bench)


def _add_migrate_parser(commands: Commands) -> None:
    upgrade = commands.add_parser(
        "migrate", help="upgrade a results file of an older mechval to this one's schema"
    )
    _store_arguments(upgrade)
    upgrade.set_defaults(handler=cmd_migrate)


def _format_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--format", choices=("table", "json"), default="table")


def _jobs_argument(parser: argparse.ArgumentParser, *, default: int) -> None:
    """``--jobs``, checked by :func:`main` (:func:`_check_jobs`) for every command."""
    parser.add_argument("--jobs", type=int, default=default, help="worker processes")


def _quiet_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def _executor_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--executor",
        choices=("local", "dask"),
        default="local",
        help="where the runs run: local worker processes (--jobs), or the tasks of a Dask "
        "cluster (--scheduler)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help=f"the Dask scheduler of --executor dask, e.g. tcp://10.0.0.5:8786 "
        f"(default ${SCHEDULER_VARIABLE})",
    )


def _store_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--db", default=DEFAULT_PATH, help="results file (SQLite)")
    _lock_timeout_argument(parser)


def _lock_timeout_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--lock-timeout",
        default=str(LOCK_TIMEOUT),
        metavar="SECONDS",
        help=f"how long to wait for another process's lock on --db (default {LOCK_TIMEOUT:g})",
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mechval`` console script."""
    try:
        args = build_parser().parse_args(argv)
        if hasattr(args, "jobs"):
            _check_jobs(args.jobs)
        if hasattr(args, "executor"):
            _check_executor(args)
        if hasattr(args, "db"):
            args.db = _check_db(args.db)
            args.lock_timeout = _check_lock_timeout(args.lock_timeout)
        if args.command in ("run", "report", "claims"):
            with _stop_on_signals():
                return args.handler(args)
        return args.handler(args)
    except ValueError as error:  # UsageError and every validation error of the inputs
        print(f"mechval: error: {one_line(error)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as interrupt:  # a signal outside a sweep: nothing to keep
        signum = getattr(interrupt, "signum", signal.SIGINT)
        print(f"mechval: stopped by {signal.Signals(signum).name}", file=sys.stderr)
        return 128 + signum
    except OSError as failure:
        if failure.errno not in _OUTPUT_ERRORS:
            raise
        where = failure.filename or "stdout"
        if where == "stdout":
            _silence_stdout()
        why = "the reader closed it" if isinstance(failure, BrokenPipeError) else failure.strerror
        print(f"mechval: error: could not write to {where}: {why}", file=sys.stderr)
        return 1


_OUTPUT_ERRORS = {errno.EPIPE, errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO, errno.EFBIG}
"""Errors of a write whose output is lost (a closed pipe, a full disk or quota, a read-only
file system): the user hears of it in one line and a non-zero exit, not a traceback."""


def _silence_stdout() -> None:
    """Point stdout at the null device, so that Python's flush at exit does not fail again
    with a traceback."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    sys.exit(main())
