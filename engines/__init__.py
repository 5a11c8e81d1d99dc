"""Engine adapters behind one surface (see :mod:`engines.base`)."""

from engines.base import (
    Engine,
    EngineNotInstalled,
    OptionSpec,
    ScenarioUnsupported,
    Simulation,
    SimulationDiverged,
)
from engines.bullet_engine import BulletEngine
from engines.mujoco_engine import MujocoEngine
from engines.pymunk_engine import PymunkEngine
from engines.textbook import TextbookEngine

ENGINES: dict[str, Engine] = {
    engine.name: engine
    for engine in (MujocoEngine(), BulletEngine(), PymunkEngine(), TextbookEngine())
}
"""Every engine, by name, in the order reports list them."""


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
