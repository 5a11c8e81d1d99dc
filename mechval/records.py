"""How a stored run's errors and options are read: the names and texts both the report
and ``mechval compare`` (and ``mechval run``'s table) give them.

These sit below :mod:`mechval.compare` and :mod:`mechval.report`, which both read stored
runs the same way: the report's pages and the comparison name an option set, an error and
a sweep alike, and neither imports the other for it. (The error itself is
:func:`mechval.verdicts.error_of`.)
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from typing import Any

from mechval.engines import ENGINES
from mechval.scenarios.base import Kind, ObservableSpec
from mechval.store import ResultsStore, StoredRun


def option_label(engine: str, options: Mapping[str, Any]) -> str:
    """``engine``, the value of its first choice option (the integrator, the coordinates),
    then any other option that differs from the default profile."""
    parts = [engine]
    first_choice = next((spec for spec in ENGINES[engine].options if spec.choices), None)
    for spec in ENGINES[engine].options:
        value = options.get(spec.name, spec.default)
        if spec is first_choice:
            parts.append(str(value))
        elif value != spec.default:
            shown = f"{value:g}" if isinstance(value, numbers.Real) else str(value)
            parts.append(shown if spec.choices else f"{spec.name}={shown}")
    return " ".join(parts)


def error_name(spec: ObservableSpec) -> str:
    """What :func:`mechval.verdicts.error_of` gives for ``spec``, in words."""
    return {
        Kind.RELATIVE: "relative error",
        Kind.DEVIATION: "deviation (reference 0)",
        Kind.ANGLE: "wrapped absolute error",
        Kind.FLAG: "mismatch (0 match, 1 mismatch)",
    }[spec.kind]


def sweep_runs(store: ResultsStore, sweep: str) -> list[StoredRun]:
    """The runs of stored sweep ``sweep``, in the order stored.

    Raises:
        ValueError: the store holds no such sweep; the message lists those it holds.
    """
    runs = store.runs(sweep=sweep)
    if not runs:
        held = store.sweeps()
        raise ValueError(
            f"{store.path} holds no sweep {sweep!r}; it holds "
            + (", ".join(held) if held else "no sweep at all")
        )
    return runs


def format_error(value: float | None) -> str:
    """An error as the terminal's tables and lines print it (``mechval run``, ``compare``)."""
    return "n/a" if value is None else f"{value:.3g}"


def one_line(text) -> str:
    """``text`` (a run's message, an exception) on one line: an engine's may span several."""
    return " ".join(line.strip() for line in str(text).splitlines())
