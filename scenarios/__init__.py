"""The physical scenarios, one module each, gathered in one registry.

Adding a scenario is one module plus one line in :data:`BUILT_IN` (its module and class,
loaded when first used, as Gymnasium registers environments); the conformance tests pick
it up by themselves. Other distributions add theirs under the entry point group
``mechval.scenarios`` (:mod:`mechval.engines.plugins`). Every scenario's declarations are
checked when it is loaded (:mod:`mechval.scenarios.declarations`).
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Iterator, MutableMapping

from ..engines.plugins import PluginWarning, load_plugins
from .base import Comparison, Scenario, ScenarioParams, Trajectory

BUILT_IN = {
    "pendulum": "mechval.scenarios.pendulum:Pendulum",
    "incline": "mechval.scenarios.incline:Incline",
    "slide": "mechval.scenarios.slide:Slide",
    "loop": "mechval.scenarios.loop:Loop",
    "cycloid": "mechval.scenarios.cycloid:Cycloid",
    "circle_track": "mechval.scenarios.circle_track:CircleTrack",
    "bounce": "mechval.scenarios.bounce:Bounce",
    "rotating_parabola": "mechval.scenarios.rotating_parabola:RotatingParabola",
    "winding": "mechval.scenarios.winding:Winding",
    "spherical": "mechval.scenarios.spherical:Spherical",
    "oscillator": "mechval.scenarios.oscillator:Oscillator",
    "rolling": "mechval.scenarios.rolling:Rolling",
    "top": "mechval.scenarios.top:Top",
}
"""The built-in scenarios in report order: name -> ``"module:Class"``."""


class ScenarioRegistry(MutableMapping[str, Scenario]):
    """Name -> scenario. An entry is a scenario or a lazy ``"module:Class"`` string, which
    is imported, made and checked (:func:`~mechval.scenarios.declarations.check_declarations`
    without its plans, which the conformance suite checks) the first time it is read."""

    def __init__(self, entries: dict[str, Scenario | str]):
        self._entries = dict(entries)

    def __getitem__(self, name: str) -> Scenario:
        entry = self._entries[name]
        if isinstance(entry, str):
            entry = self._entries[name] = _load(name, entry)
        return entry

    def __setitem__(self, name: str, scenario: Scenario | str) -> None:
        self._entries[name] = scenario

    def __delitem__(self, name: str) -> None:
        del self._entries[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)


def _load(name: str, where: str) -> Scenario:
    from .declarations import check_declarations

    module, _, attribute = where.partition(":")
    scenario = getattr(importlib.import_module(module), attribute)()
    if scenario.name != name:
        raise ValueError(f"scenario {where} is registered as {name!r} but is {scenario.name!r}")
    check_declarations(scenario, plans=False)
    return scenario


def _checked_plugins() -> dict[str, Scenario]:
    """The plugins' scenarios whose declarations hold; the others skipped, saying why."""
    from .declarations import declaration_problems

    kept = {}
    for name, scenario in load_plugins("mechval.scenarios", Scenario, BUILT_IN).items():
        problems = declaration_problems(scenario, plans=False)
        if problems:
            why = "; ".join(problems)
            warnings.warn(
                f"mechval skipped scenario plugin {name!r}: {why}", PluginWarning, stacklevel=2
            )
            continue
        kept[name] = scenario
    return kept


SCENARIOS = ScenarioRegistry(BUILT_IN)
"""Every scenario, by name: the built-ins, then plugins."""
SCENARIOS.update(_checked_plugins())


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name``; ValueError naming the known ones otherwise."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r} (scenarios: {', '.join(SCENARIOS)})") from None


__all__ = [
    "BUILT_IN",
    "SCENARIOS",
    "Comparison",
    "Scenario",
    "ScenarioParams",
    "Trajectory",
    "get_scenario",
]
