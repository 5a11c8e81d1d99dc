"""The lesson's exercises: their text with each answer's number computed, the notebook's cell
that checks them against runs, and the same exercises as a section of the pages."""

from __future__ import annotations

import math

from mechval.report.render import Section
from mechval.teach.oscillator import oscillate


def exercise_section() -> Section:
    """The notebook's exercises as plain paragraphs for the pages."""
    text = (
        exercises()
        .removeprefix("## Exercises\n\n")
        .replace("the cell after the answers checks", "the notebook checks")
        .replace("**", "")
        .replace("*Answer:*", "Answer:")
    )
    return Section(
        title="Exercises",
        text=tuple(line.strip() for line in text.splitlines() if line.strip()),
    )


def exercises() -> str:
    """The exercises and their answers, each answer's number computed here (the notebook's
    next cell checks them against runs)."""
    h2 = 2 * math.pi / 40
    q, p = oscillate("explicit_euler", h2, 40)
    h3 = 0.5
    return EXERCISES.format(
        rk4_limit=2 * math.sqrt(2),
        h2_squared=h2 * h2,
        growth=float(q[-1] ** 2 + p[-1] ** 2),
        phi=1 - h3 * h3 / 2,
        period_error=h3 / math.acos(1 - h3 * h3 / 2) - 1,
        leading=-h3 * h3 / 24,
    )


EXERCISES = (
    "## Exercises\n\n"
    "Each answer is below its question, and the cell after the answers checks them against "
    "runs.\n\n"
    "1. **RK4's stability limit.** On the oscillator one RK4 step multiplies q + i p by "
    "R = 1 − h²/2 + h⁴/24 − i(h − h³/6) (ω = 1), so E is multiplied by |R|² = det M. Show "
    "|R|² = 1 − h⁶/72 + h⁸/576 and find the largest stable ωh.  \n"
    "   *Answer:* |R|² = 1 when h⁸/576 = h⁶/72, that is h² = 8: ωh = 2√2 ≈ {rk4_limit:.4f}; below "
    "it |R| < 1 and RK4 damps.\n"
    "2. **Explicit Euler's energy per period.** Its map has det M = 1 + h², and it is a "
    "rotation scaled by √det M. By what factor does E grow in one period of 40 steps at "
    "h = 2π/40?  \n"
    "   *Answer:* (1 + h²)⁴⁰ = (1 + {h2_squared:.5f})⁴⁰ = {growth:.3f}: more than doubled "
    "every period.\n"
    "3. **Symplectic Euler's period.** Its map has trace 2 − h² and det 1, so its "
    "eigenvalues are e^(±iφ) with cos φ = 1 − h²/2: one step turns the phase by φ instead "
    "of h. What is the relative period error at ωh = 0.5?  \n"
    "   *Answer:* T/T_exact − 1 = h/φ − 1 = 0.5/arccos({phi:g}) − 1 = {period_error:+.4f}: "
    "the method runs fast; the leading term −h²/24 = {leading:+.4f} is the small-swing "
    "error of the period part, the rest is higher order."
)

EXERCISE_CHECK = """
import math

import numpy as np

# 1. RK4's |R|² against its map's determinant, and the limit found by bisection.
for h in (0.5, 1.3, 2.7):
    assert np.isclose(np.linalg.det(teach.step_matrix("rk4", h)), 1 - h**6 / 72 + h**8 / 576)
assert abs(teach.stability_limit("rk4") - 2 * math.sqrt(2)) < 1e-9

# 2. One period of explicit Euler: E/E0 from a run against (1 + h²)^40.
h = 2 * math.pi / 40
q, p = teach.oscillate("explicit_euler", h, 40)
assert np.isclose(q[-1] ** 2 + p[-1] ** 2, (1 + h * h) ** 40, rtol=1e-12)
print(f"2. E/E0 after one period: {q[-1] ** 2 + p[-1] ** 2:.4f}")

# 3. Symplectic Euler's period at h = 0.5 from the upward zero crossings of a 4000-step run
# (linear interpolation between steps; the spread of ~300 crossings makes it good to 1e-4).
h = 0.5
q, _ = teach.oscillate("symplectic_euler", h, 4000)
up = np.flatnonzero((q[:-1] < 0) & (q[1:] >= 0))
crossings = h * (up + q[up] / (q[up] - q[up + 1]))
measured = (crossings[-1] - crossings[0]) / (len(crossings) - 1)
predicted = 2 * math.pi * h / math.acos(1 - h * h / 2)
assert abs(measured / predicted - 1) < 1e-3
print(f"3. period error: measured {measured / (2 * math.pi) - 1:+.5f}, "
      f"predicted {predicted / (2 * math.pi) - 1:+.5f}")
"""
