"""A scenario's report plan: which runs its report makes and which figures it draws.

A plan is data, written in the scenario's module beside its physics
(:meth:`mechval.scenarios.base.Scenario.report_plan`); ``mechval.report`` turns it
into runs, stores them, and draws the generic sections (what was run, observable
tables, error against dt, energy over time, failures) and the figures the plan
declares: an observable against a parameter beside its exact curve
(:class:`Sweep`), and channels against time beside the exact solution
(:class:`TimeSeries`). Nothing here imports the harness: a plan is how the
scenario asks, the report is how it is answered.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Case:
    """One physical case of the scenario."""

    label: str
    """How the report names it, e.g. ``oscillation θ0 = 1 rad``."""
    params: Mapping[str, float] = field(default_factory=dict)
    """Parameters that differ from the scenario's defaults."""


@dataclass(frozen=True)
class Sweep:
    """A figure and table: one observable against one parameter, every option set's
    measured values beside the exact curve."""

    observable: str
    """Observable on the y axis."""
    param: str
    """Parameter on the x axis."""
    values: tuple[float, ...]
    """Values of ``param`` that are run."""
    title: str
    """Section title, e.g. ``Period against amplitude``."""
    caption: str
    """What a reader should see in the figure, in a sentence or two."""
    base: Mapping[str, float] = field(default_factory=dict)
    """The other parameters of every run of the sweep (overrides of the defaults)."""
    exact: Callable[[Any], float] | None = None
    """The exact observable as a function of the scenario's params (drawn as a curve on
    a fine grid of ``param``); None: the stored references are drawn as points."""
    option_sets: tuple[tuple[str, Mapping[str, Any]], ...] | None = None
    """Option sets run in this sweep; None: every option set of the plan."""
    companion: tuple[str, str] | None = None
    """(scenario, param) of another scenario whose same observable is drawn on the same
    axes for contrast (the cycloid's flat period beside the circle's rising one)."""
    peak: bool = False
    """Whether the report also gives, per option set, the peak of the measured values (the
    parabola through the highest point and its neighbours) against the exact curve's peak,
    with both errors (a resonance curve's Ω_R and B_max)."""


@dataclass(frozen=True)
class TimeSeries:
    """A figure: one channel against time, per option set, of the figure case or of the
    series' own cases."""

    channel: str
    """The channel drawn."""
    title: str
    """Section title."""
    caption: str
    """What a reader should see."""
    exact: Callable[[Any, np.ndarray], np.ndarray] | None = None
    """The exact channel as a function of (params, times); None if there is none."""
    cases: tuple[Case, ...] = ()
    """Cases drawn, each in its own panel against its exact curve (their trajectories are
    kept); empty: the plan's figure case, one panel per option set."""


SECTIONS = (
    "header",
    "observables",
    "bands",
    "claims",
    "diagnostics",
    "sweeps",
    "convergence",
    "cost",
    "energy",
    "time_series",
    "failures",
)
"""The names of a page's sections, in page order, for :attr:`ReportPlan.sections`: what was
run, the observable tables, bands and verdicts, claims, solver diagnostics, one section per
:class:`Sweep`, error against dt, cost against accuracy, energy over time, one section per
:class:`TimeSeries`, and the runs that did not end ok."""


@dataclass(frozen=True)
class ReportPlan:
    """Every run of one scenario's report and what each table and figure takes from it."""

    option_sets: tuple[tuple[str, Mapping[str, Any]], ...]
    """(engine, options) pairs in report order: each engine's default profile first, then
    the options that matter for this scenario; resolved and deduplicated by the report."""
    dt: float
    """Time step of the tables, sweeps and time series, s."""
    duration: float
    """Simulated time of every run, s."""
    cases: tuple[Case, ...]
    """The cases of the observable tables."""
    figure_case: Case | None = None
    """The case whose trajectories are kept for the time-series and energy figures."""
    sweeps: tuple[Sweep, ...] = ()
    """Observable-against-parameter figures."""
    time_series: tuple[TimeSeries, ...] = ()
    """Channel-against-time figures of the figure case."""
    dts: tuple[float, ...] = ()
    """Time steps of the convergence sweep, s, largest first; empty: none."""
    convergence_cases: tuple[Case, ...] = ()
    """The cases swept in dt."""
    notes: tuple[str, ...] = ()
    """The scenario's own paragraphs for the top of its page (what the models are, what
    to know to read the numbers)."""
    energy_figure: bool = True
    """Whether the energy section draws the figure case's energy against time. A
    dissipative case (friction, an impact with e < 1, a damper) loses energy physically:
    E(t) − E0 is that loss, not an error, so a plan without an exact E(t)
    (:attr:`energy_exact`) switches the figures off and says why in :attr:`energy_note`."""
    energy_exact: Callable[[Any, np.ndarray], np.ndarray] | None = None
    """The exact total energy E_exact(t), J, as a function of (params, times); given, the
    energy figures plot the error (E − E_exact(t))/E_s instead of the change (E − E0)/E_s
    (a driven or damped motion whose energy is known in closed form)."""
    energy_note: str = ""
    """Why the energy figures are left out (``energy_figure`` False), in a sentence the
    energy section prints."""
    sections: frozenset[str] | None = None
    """The sections the page draws, by name (:data:`SECTIONS`; any collection of them,
    stored as a frozenset); None: every section. A section switched off is not drawn, but
    the plan's runs stay as declared (a dt sweep without its section still runs)."""

    def __post_init__(self):
        if self.sections is None:
            return
        if isinstance(self.sections, str):  # iterating it would name its letters
            raise ValueError(
                f"sections must be a collection of section names, not the string "
                f"{self.sections!r}; the known ones: {', '.join(SECTIONS)}"
            )
        unknown = sorted(set(self.sections) - set(SECTIONS))
        if unknown:
            raise ValueError(
                f"unknown section {', '.join(map(repr, unknown))} in the report plan's "
                f"sections; the known ones: {', '.join(SECTIONS)}"
            )
        object.__setattr__(self, "sections", frozenset(self.sections))  # frozen: once, here
