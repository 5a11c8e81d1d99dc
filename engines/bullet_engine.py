"""Bullet (pybullet) behind the common surface, each run in its own DIRECT client.

A scenario's Bullet builder is called as ``builder(p, client, params, options)``
with the pybullet module and a fresh client id, lays its bodies there and returns
a :class:`BulletModel`. Joint reaction forces read after ``stepSimulation``
belong to the state at the start of the step, so they share its row.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from mechval.engines.base import Engine, OptionSpec, Simulation


@dataclass(frozen=True)
class BulletModel:
    """What a scenario gives Bullet."""

    read_state: Callable
    """read_state(row): channels of the current state."""
    read_forces: Callable
    """read_forces(row) after stepSimulation: forces of the state before it."""
    model_info: dict[str, float] = field(default_factory=dict)
    """Facts of the model for the reference (the bob's inertia, say)."""


class BulletSimulation(Simulation):
    """A pybullet DIRECT client owned by this run; closed by :meth:`close`."""

    def __init__(self, p, builder, params, dt: float, options: dict, channels):
        self.channels = channels
        self._p = p
        self._client = p.connect(p.DIRECT)
        try:
            p.resetSimulation(physicsClientId=self._client)
            p.setPhysicsEngineParameter(
                fixedTimeStep=dt,
                numSubSteps=0,
                numSolverIterations=options["solver_iterations"],
                erp=options["erp"],
                physicsClientId=self._client,
            )
            self._model = builder(p, self._client, params, options)
        except BaseException:
            self.close()
            raise
        self.model_info = dict(self._model.model_info)

    def advance(self, row: np.ndarray) -> None:
        self._model.read_state(row)
        self._p.stepSimulation(physicsClientId=self._client)
        self._model.read_forces(row)

    def close(self) -> None:
        if self._client is not None and self._p.isConnected(physicsClientId=self._client):
            self._p.disconnect(physicsClientId=self._client)
        self._client = None


class BulletEngine(Engine):
    """The Bullet Physics SDK through pybullet."""

    name = "bullet"
    module = "pybullet"
    distribution = "pybullet"
    options = (
        OptionSpec(
            "coordinates",
            "reduced",
            "reduced: a Featherstone multibody joint; maximal: a free body held by a "
            "point-to-point constraint (where constraint drift and ERP show)",
            choices=("reduced", "maximal"),
        ),
        OptionSpec(
            "solver_iterations",
            50,
            "sequential-impulse solver iterations",
            minimum=1,
            integer=True,
        ),
        OptionSpec("erp", 0.2, "error reduction parameter of non-contact constraints", minimum=0.0),
    )
    profile_doc = (
        "pybullet's defaults: 50 solver iterations, ERP 0.2, no sub-steps; pendulums in "
        "reduced (multibody) coordinates. Two defaults that are not physics are switched "
        "off by the scenarios: link damping (0.04) and the joint's velocity motor."
    )

    def _open(self, builder, params, dt, options, channels):
        p = self.require()
        return BulletSimulation(p, builder, params, dt, options, channels)
