"""The lesson assembled: its parts in order, each computed and drawn as a report section, and
the pages written."""

from __future__ import annotations

from pathlib import Path

from mechval.report.render import Figure, Section, write_report
from mechval.teach import (
    energy_drift,
    engines,
    growth,
    long_time,
    orders,
    period,
    portrait,
    stability,
)
from mechval.teach.common import png
from mechval.teach.exercise_set import exercise_section

PARTS = (
    orders.PART,
    energy_drift.PART,
    long_time.PART,
    growth.PART,
    stability.PART,
    portrait.PART,
    period.PART,
    engines.PART,
)
"""The lesson's parts, in the order of its pages and its notebook."""

TITLE = "A lesson on integrator error: the pendulum"
INTRO_TITLE = "About this lesson"
INTRO = (
    "How four textbook integrators (explicit Euler, symplectic Euler, velocity Verlet, "
    "RK4) err on the pendulum, measured against its exact solution, and where the engines' "
    "own integrators sit among them. Units g = l = m = 1: H = p²/2 − cos q, small swings "
    "take 2π s. Every number here was computed when the lesson was built "
    "(`mechval teach`); the notebook docs/integrator_error.ipynb runs the same functions "
    "of mechval.teach."
)


def sections(parts=PARTS) -> list[Section]:
    """Every part computed and drawn, as report sections."""
    result = []
    for part in parts:
        study = part.study()
        result.append(
            Section(
                title=part.title,
                text=part.text,
                tables=tuple(table(study) for table in part.tables),
                figures=tuple(
                    Figure(filename, caption(study), png(draw(study)))
                    for filename, draw, caption in part.figures
                ),
            )
        )
    return result


def write_lesson(out: str | Path, *, force: bool = False) -> Path:
    """Compute every part and write index.html, README.md and the PNGs into ``out``."""
    intro = Section(title=INTRO_TITLE, text=(INTRO,))
    return write_report(out, TITLE, [intro, *sections(), exercise_section()], force=force)
