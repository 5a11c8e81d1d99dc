"""Engine adapters behind one surface (see :mod:`mechval.engines.base`): the built-ins and
those other distributions register under the entry point group ``mechval.engines``
(:mod:`mechval.engines.plugins`)."""

from .base import (
    Engine,
    EngineNotInstalled,
    OptionSpec,
    ScenarioUnsupported,
    Simulation,
    SimulationDiverged,
)
from .bullet_engine import BulletEngine
from .mujoco_engine import MujocoEngine
from .plugins import load_plugins
from .pymunk_engine import PymunkEngine
from .textbook import TextbookEngine

ENGINES: dict[str, Engine] = {
    engine.name: engine
    for engine in (MujocoEngine(), BulletEngine(), PymunkEngine(), TextbookEngine())
}
ENGINES.update(load_plugins("mechval.engines", Engine, ENGINES))
"""Every engine, by name, in the order reports list them: the built-ins, then plugins."""


def get_engine(name: str) -> Engine:
    """The engine called ``name``; ValueError naming the known ones otherwise."""
    try:
        return ENGINES[name]
    except KeyError:
        raise ValueError(f"unknown engine {name!r} (engines: {', '.join(ENGINES)})") from None


__all__ = [
    "ENGINES",
    "Engine",
    "EngineNotInstalled",
    "OptionSpec",
    "ScenarioUnsupported",
    "Simulation",
    "SimulationDiverged",
    "get_engine",
]
