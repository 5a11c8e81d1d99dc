"""The solver diagnostics of a scenario's page: did each engine's solver converge?

Every record carries what its engine reports of its solver (``RunRecord.diagnostics``):
MuJoCo its iterations per step and its warnings, Bullet and pymunk their iteration
settings (and Bullet's per-step report where asked for). A number whose solver stopped
short is the solver's, not the model's: this section lets a reader see which.
"""

from __future__ import annotations

import math

from mechval.report.data import ReportData
from mechval.report.render import Section, Table

SETTINGS = (
    ("solver_tolerance", "tolerance"),
    ("solver_iteration_limit", "iteration limit"),
    ("solver_iterations", "iterations"),
    ("iterations", "iterations"),
    ("erp", "ERP"),
    ("collision_slop", "collision slop"),
)
"""Diagnostics that are settings, as the table names them."""


def _settings_text(diagnostics: dict[str, float]) -> str:
    parts = [f"{label} {diagnostics[key]:g}" for key, label in SETTINGS if key in diagnostics]
    return ", ".join(parts) or "—"


def _diagnostics_row(label: str, runs: list) -> tuple[str, ...]:
    """One option set's row: its runs' iterations, warnings and settings."""
    means = [
        r.diagnostics["solver_iterations_mean"]
        for r in runs
        if math.isfinite(r.diagnostics.get("solver_iterations_mean", math.nan))
    ]
    maxima = [
        r.diagnostics["solver_iterations_max"]
        for r in runs
        if math.isfinite(r.diagnostics.get("solver_iterations_max", math.nan))
    ]
    warnings = {
        key.removeprefix("warnings_"): sum(r.diagnostics.get(key, 0.0) for r in runs)
        for key in runs[0].diagnostics
        if key.startswith("warnings_")
    }
    raised = ", ".join(f"{name} {count:g}" for name, count in warnings.items() if count)
    return (
        label,
        str(len(runs)),
        f"{sum(means) / len(means):.3g}" if means else "not reported",
        f"{max(maxima):g}" if maxima else "not reported",
        raised or ("none" if warnings else "not reported"),
        _settings_text(runs[0].diagnostics),
    )


def diagnostics_section(data: ReportData) -> Section | None:
    """Per option set over its runs of the page: iterations per step (mean of the runs'
    means, largest of their maxima), warnings raised, and the solver's settings."""
    rows = []
    for option_set in data.option_sets():
        runs = [run.record for run in data.runs_of(option_set) if run.record.diagnostics]
        if runs:
            rows.append(_diagnostics_row(option_set.label, runs))
    if not rows:
        return None
    return Section(
        "Solver diagnostics",
        (
            "What each engine reports of its solver over this page's runs. MuJoCo's Newton "
            "solver stops when its improvement falls below its tolerance (scaled by the "
            "model's mean inertia) or at its iteration limit: a mean near zero on a model "
            "with constraints means it barely iterated, and the claims of this page check "
            "that every MuJoCo error stands at tolerance 0. Bullet and pymunk iterate a fixed "
            "number of times (their settings are shown); Bullet's per-step report "
            "(bullet.solver_analytics=1) gives the iterations it used and the residual left.",
        ),
        tables=(
            Table(
                f"Solver diagnostics of {data.scenario.name} per option set",
                (
                    "option set",
                    "runs",
                    "iterations per step (mean)",
                    "most in a step",
                    "warnings",
                    "settings",
                ),
                tuple(rows),
            ),
        ),
    )
