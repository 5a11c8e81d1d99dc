"""The engine ``leapfrog``: kick-drift-kick leapfrog on a point mass under a force.

An engine module loads while ``mechval.engines`` is being imported, so it imports from
``mechval.engines.base`` only. A scenario's builder for ``leapfrog`` is called as
``builder(params, options)`` and returns a :class:`ForceModel`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from mechval.engines.base import Engine, OptionSpec, Simulation


@dataclass(frozen=True)
class ForceModel:
    """What a scenario gives the leapfrog engine."""

    mass: float
    """Mass of the point, kg."""
    q0: np.ndarray
    """Initial position, m, shape (n,)."""
    v0: np.ndarray
    """Initial velocity, m/s, shape (n,)."""
    force: Callable[[np.ndarray], np.ndarray]
    """Force at a position, N, shape (n,)."""
    write_channels: Callable[[np.ndarray, np.ndarray, np.ndarray], None]
    """write_channels(q, v, row): fill a trajectory row from the state."""
    model_info: dict[str, float] = field(default_factory=dict)
    """Facts of the model for the reference."""


class LeapfrogSimulation(Simulation):
    """Kick-drift-kick leapfrog, ``substeps`` substeps per time step."""

    def __init__(self, model: ForceModel, dt: float, substeps: int, channels: tuple[str, ...]):
        self.channels = channels
        self.model_info = dict(model.model_info)
        self._model = model
        self._h = dt / substeps
        self._substeps = substeps
        self._q = np.array(model.q0, dtype=float)
        self._v = np.array(model.v0, dtype=float)

    def advance(self, row: np.ndarray) -> None:
        self._model.write_channels(self._q, self._v, row)
        h, m, force = self._h, self._model.mass, self._model.force
        for _ in range(self._substeps):
            self._v = self._v + 0.5 * h * force(self._q) / m
            self._q = self._q + h * self._v
            self._v = self._v + 0.5 * h * force(self._q) / m


class LeapfrogEngine(Engine):
    """Leapfrog (velocity Verlet) on a point mass, with substeps."""

    name = "leapfrog"
    module = "numpy"  # what must import for the engine to run
    distribution = "mechval-example"  # its version is the engine's version
    options = (
        OptionSpec("substeps", 1, "leapfrog substeps per time step", minimum=1, integer=True),
    )
    profile_doc = "One kick-drift-kick leapfrog step per time step (order 2, symplectic)."

    def _open(self, builder, params, dt, options, channels):
        return LeapfrogSimulation(builder(params, options), dt, options["substeps"], channels)
