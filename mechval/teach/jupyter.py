"""The lesson as a Jupyter notebook: the same prose as the pages, and code cells that call
mechval.teach's functions (docs/integrator_error.ipynb), with what they use to display."""

from __future__ import annotations

import inspect
import json
from pathlib import Path

from matplotlib.figure import Figure as MplFigure

from mechval.report.render import Table, markdown_cell
from mechval.teach.common import png
from mechval.teach.exercise_set import EXERCISE_CHECK, exercises
from mechval.teach.lesson import INTRO, INTRO_TITLE, PARTS, TITLE
from mechval.teach.long_time import long_time_study
from mechval.teach.oscillator import (
    explicit_euler_step,
    leapfrog_step,
    rk4_step,
    spring,
    symplectic_euler_step,
)


def show(figure: MplFigure, caption: str) -> None:
    """Display a figure and its caption in a notebook."""
    from IPython.display import Image, Markdown, display

    display(Image(png(figure)), Markdown(f"*{caption}*"))


def show_table(table: Table) -> None:
    """Display a table in a notebook, as Markdown."""
    from IPython.display import Markdown, display

    lines = [
        f"**{table.caption}**",
        "",
        "| " + " | ".join(markdown_cell(h) for h in table.headers) + " |",
        "|" + " --- |" * len(table.headers),
        *("| " + " | ".join(markdown_cell(c) for c in row) + " |" for row in table.rows),
    ]
    display(Markdown("\n".join(lines)))


def _cell(kind: str, source: str) -> dict:
    cell = {"cell_type": kind, "metadata": {}, "source": source.splitlines(keepends=True)}
    if kind == "code":
        cell.update(execution_count=None, outputs=[])
    return cell


CODE_CHECK = """
# The same updates as mechval.teach's, and on the pendulum (F = −sin q) as one step of the
# textbook engine that the lesson's other parts run.
for method, mine in [("explicit_euler", explicit_euler_step),
                     ("symplectic_euler", symplectic_euler_step),
                     ("velocity_verlet", leapfrog_step), ("rk4", rk4_step)]:
    assert mine(0.3, -0.7, 0.1) == teach.STEPS[method](0.3, -0.7, 0.1)
    engine = teach.textbook(method, 0.1, 0.1, 2.0, 0.5).trajectory
    q, p = mine(2.0, 0.5, 0.1, force=lambda q: -np.sin(q))
    assert np.allclose((q, p), (engine["theta"][-1], engine["theta_dot"][-1]), rtol=1e-14)
print("the four updates agree with mechval.teach and with the textbook engine")
"""


def notebook() -> dict:
    """The lesson as a Jupyter notebook (nbformat 4, no outputs): the same prose, and code
    cells that call this module's functions."""
    cells = [
        _cell("markdown", f"# {TITLE}\n\n## 1. {INTRO_TITLE}\n\n{INTRO}"),
        _cell("code", "from mechval import teach"),
    ]
    for index, part in enumerate(PARTS, start=2):  # as numbered in the lesson's pages
        name = part.study.__name__
        cells.append(_cell("markdown", f"## {index}. {part.title}\n\n" + "\n\n".join(part.text)))
        if part.study is long_time_study:  # the updates, to read and run
            source = "\n\n".join(
                inspect.getsource(f).strip()
                for f in (spring, explicit_euler_step, symplectic_euler_step, leapfrog_step,
                          rk4_step)
            )  # fmt: skip
            cells.append(
                _cell("code", "import numpy as np\n\n\n" + source + "\n\n" + CODE_CHECK.strip())
            )
        code = [f"{name.removesuffix('_study')} = teach.{name}()"]
        variable = name.removesuffix("_study")
        for _, draw, caption in part.figures:
            code.append(
                f"teach.show(teach.{draw.__name__}({variable}), "
                f"teach.{caption.__name__}({variable}))"
            )
        for table in part.tables:
            code.append(f"teach.show_table(teach.{table.__name__}({variable}))")
        cells.append(_cell("code", "\n".join(code)))
    cells.append(_cell("markdown", exercises()))
    cells.append(_cell("code", EXERCISE_CHECK.strip()))
    return {
        "cells": cells,
        "metadata": {
            "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
            "language_info": {"name": "python"},
            MARK: {"written_by": "mechval teach --notebook"},
        },
        "nbformat": 4,
        "nbformat_minor": 4,
    }


def notebook_text() -> str:
    """:func:`notebook` as the JSON text of an .ipynb file."""
    return json.dumps(notebook(), indent=1, ensure_ascii=False) + "\n"


MARK = "mechval"
"""The notebook's metadata key that says mechval wrote it: only such a file is written over
(as ``report`` writes only into folders it marked), unless the caller forces it."""


def check_notebook_path(path: str | Path, *, force: bool = False) -> None:
    """Raise ValueError unless ``path`` may be written: missing, or a notebook mechval wrote,
    or ``force``. A user's own notebook there is never written over by default."""
    path = Path(path)
    if force or not path.exists():
        return
    try:
        metadata = json.loads(path.read_text(encoding="utf-8")).get("metadata", {})
    except (OSError, ValueError, AttributeError):
        metadata = {}
    if not isinstance(metadata, dict) or MARK not in metadata:
        raise ValueError(
            f"{path} exists and was not written by mechval: give another path, or --force "
            "to write over it"
        )


def write_notebook(path: str | Path, *, force: bool = False) -> Path:
    """Write :func:`notebook_text` to ``path`` (its folder made if missing), refusing to
    write over a notebook mechval did not write unless ``force``."""
    check_notebook_path(path, force=force)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(notebook_text(), encoding="utf-8")
    return path
