"""Engine adapters behind one surface (see :mod:`mechval.engines.base`)."""

from mechval.engines.base import (
    Engine,
    EngineNotInstalled,
    OptionSpec,
    ScenarioUnsupported,
    Simulation,
    SimulationDiverged,
)
from mechval.engines.bullet_engine import BulletEngine
from mechval.engines.mujoco_engine import MujocoEngine
from mechval.engines.pymunk_engine import PymunkEngine
from mechval.engines.textbook import TextbookEngine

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
