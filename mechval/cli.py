"""The ``mechval`` command: list, run, report.

Every input is validated before any engine is built; a bad one ends the command
with exit status 2 and one line on stderr that names the field and the value.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence

from mechval.engines import ENGINES, get_engine
from mechval.runner import RunRecord, RunSpec, make_spec
from mechval.scenarios import SCENARIOS, get_scenario
from mechval.store import DEFAULT_PATH, ResultsStore
from mechval.sweep import fit_orders, run_sweep

DEFAULT_DT = 0.001
"""Time step of ``mechval run`` without ``--dt``, s."""


class UsageError(ValueError):
    """Bad command-line input: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, not argparse's usage block
        raise UsageError(message)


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


def _format_error(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3g}"


def _print_table(records: list[RunRecord]) -> None:
    by_scenario: dict[str, list[RunRecord]] = {}
    for record in records:
        by_scenario.setdefault(record.spec.scenario, []).append(record)
    for scenario_name, members in by_scenario.items():
        names = SCENARIOS[scenario_name].observable_names
        header = ["engine", "version", "options", "dt", "status", *[f"{n} err" for n in names]]
        rows = []
        for record in members:
            options = ",".join(f"{k}={v}" for k, v in record.spec.options.items())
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
                    *[_format_error(record.observables[n].abs_error) for n in names],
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
            f"{p['name']}={p['default']:g} {p['unit']}".rstrip() for p in s["params"]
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


def cmd_run(args: argparse.Namespace) -> int:
    """Run the selected cases, store them, print the records."""
    specs = plan_runs(args)

    def progress(done: int, planned: int, record: RunRecord) -> None:
        print(
            f"[{done}/{planned}] {record.spec.engine} dt={record.spec.dt:g} {record.status}",
            file=sys.stderr,
            flush=True,
        )

    sweep = args.sweep or f"run-{time.strftime('%Y%m%dT%H%M%S')}"
    with ResultsStore(args.db) as store:
        records = run_sweep(
            specs,
            store=store,
            sweep=sweep,
            jobs=args.jobs,
            progress=None if args.quiet else progress,
        )
        fits = fit_orders(records)
        store.add_convergence(fits, sweep)
    if args.format == "json":
        print(json.dumps([record.to_json() for record in records], indent=2))
        return 0
    _print_table(records)
    for fit in fits:
        stderr = "" if fit.order_stderr is None else f" ± {fit.order_stderr:.2f}"
        options = ",".join(f"{k}={v}" for k, v in fit.options.items())
        print(
            f"order of {fit.observable} error, {fit.engine} {options}: "
            f"{fit.order:.2f}{stderr} ({fit.n_points} dt from {fit.dt_min:g} to {fit.dt_max:g})"
        )
    print(f"stored {len(records)} runs in {args.db} (sweep {sweep})", file=sys.stderr)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """Run every selected scenario's report plan and write the HTML and Markdown pages."""
    from mechval.report import build_report

    for name in args.scenario:
        get_scenario(name)

    def progress(done: int, planned: int, record: RunRecord) -> None:
        spec = record.spec
        options = ",".join(f"{k}={v}" for k, v in spec.options.items())
        print(
            f"[{done}/{planned}] {spec.scenario} {spec.engine} {options} dt={spec.dt:g} "
            f"{record.status}",
            file=sys.stderr,
            flush=True,
        )

    started = time.perf_counter()
    directory = build_report(
        args.scenario or None,
        name=args.name,
        db=args.db,
        out_dir=args.out,
        jobs=args.jobs,
        quick=args.quick,
        progress=None if args.quiet else progress,
    )
    elapsed = time.perf_counter() - started
    print(f"wrote {directory / 'index.html'} and {directory / 'README.md'} in {elapsed:.1f} s")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``mechval``."""
    parser = _Parser(prog="mechval", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(
        dest="command", required=True, parser_class=_Parser, metavar="{list,run,report}"
    )

    listing = commands.add_parser("list", help="scenarios and engines with versions")
    listing.add_argument("--format", choices=("table", "json"), default="table")
    listing.set_defaults(handler=cmd_list)

    run = commands.add_parser("run", help="run scenarios in engines and compare with the exact")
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
    run.add_argument("--db", default=DEFAULT_PATH, help="results file (SQLite)")
    run.add_argument("--format", choices=("table", "json"), default="table")
    run.add_argument("--jobs", type=int, default=1, help="worker processes")
    run.add_argument("--sweep", default=None, help="name stored with these runs")
    run.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    run.set_defaults(handler=cmd_run)

    report = commands.add_parser(
        "report", help="run every scenario's report plan and write one page per scenario"
    )
    report.add_argument(
        "--scenario", action="append", default=[], help="scenario (repeatable; default: all)"
    )
    report.add_argument("--name", default="all", help="name of the sweep in the results file")
    report.add_argument(
        "--out", default="reports", help="parent folder: OUT/<scenario>/ and the OUT/index"
    )
    report.add_argument("--quick", action="store_true", help="the plans' small versions")
    report.add_argument("--db", default=DEFAULT_PATH, help="results file (SQLite)")
    report.add_argument("--jobs", type=int, default=2, help="worker processes")
    report.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    report.set_defaults(handler=cmd_report)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mechval`` console script."""
    try:
        args = build_parser().parse_args(argv)
        if getattr(args, "jobs", 1) < 1:
            raise UsageError(f"--jobs must be >= 1, got {args.jobs}")
        return args.handler(args)
    except ValueError as error:  # UsageError and every validation error of the inputs
        print(f"mechval: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
