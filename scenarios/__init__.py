"""The physical scenarios, one module each, gathered in one registry.

Adding a scenario is one module plus one line in :data:`SCENARIOS`; the
conformance tests pick it up by themselves. Other distributions add theirs under the
entry point group ``mechval.scenarios`` (:mod:`mechval.engines.plugins`).
"""

from mechval.engines.plugins import load_plugins
from mechval.scenarios.base import Comparison, Scenario, ScenarioParams, Trajectory
from mechval.scenarios.bounce import Bounce
from mechval.scenarios.circle_track import CircleTrack
from mechval.scenarios.cycloid import Cycloid
from mechval.scenarios.incline import Incline
from mechval.scenarios.loop import Loop
from mechval.scenarios.oscillator import Oscillator
from mechval.scenarios.pendulum import Pendulum
from mechval.scenarios.rotating_parabola import RotatingParabola
from mechval.scenarios.slide import Slide
from mechval.scenarios.spherical import Spherical
from mechval.scenarios.winding import Winding

SCENARIOS: dict[str, Scenario] = {
    scenario.name: scenario
    for scenario in (
        Pendulum(),
        Incline(),
        Slide(),
        Loop(),
        Cycloid(),
        CircleTrack(),
        Bounce(),
        RotatingParabola(),
        Winding(),
        Spherical(),
        Oscillator(),
    )
}
SCENARIOS.update(load_plugins("mechval.scenarios", Scenario, SCENARIOS))
"""Every scenario, by name: the built-ins, then plugins."""


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name``; ValueError naming the known ones otherwise."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r} (scenarios: {', '.join(SCENARIOS)})") from None


__all__ = ["SCENARIOS", "Comparison", "Scenario", "ScenarioParams", "Trajectory", "get_scenario"]
