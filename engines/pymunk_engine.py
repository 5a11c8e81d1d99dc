"""pymunk (Chipmunk2D) behind the common surface. pymunk is two-dimensional.

A scenario's pymunk builder is called as ``builder(pymunk, space, params, options)``
with a fresh Space (gravity and iterations set by the scene) and returns a
:class:`PymunkModel`. Constraint impulses after ``Space.step`` are those applied
during the step; they share the row of the state at its start, although Chipmunk
moves the bodies first and solves its constraints at the new positions with the
old velocities, so they belong to neither state exactly (the residual this leaves
is within one step's change of the force: tests/test_accuracy.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .base import Engine, OptionSpec, Simulation


class PymunkBuilder(Protocol):
    """A scenario's pymunk model: ``builder(pymunk, space, params, options)`` adds its
    bodies and constraints to the fresh ``space``."""

    def __call__(
        self, pymunk: Any, space: Any, params: Any, options: dict[str, Any], /
    ) -> PymunkModel: ...


@dataclass(frozen=True)
class PymunkModel:
    """What a scenario gives pymunk: raw samplers for the step loop, one vectorised reader.

    Per step the adapter calls ``sample()`` (the state before the step, as pymunk's
    properties return it), ``Space.step``, then ``sample_forces()`` (the impulses applied
    in the step); after each block of steps ``derive`` forms every channel at once.
    """

    sample: Callable[[], Any]
    """sample(): raw reads of the state before the step (a model that applies a force each
    step, the oscillator's drive, applies it here)."""
    sample_forces: Callable[[], Any]
    """sample_forces() after Space.step: raw reads of the impulses applied in the step."""
    derive: Callable[[list, list, float, np.ndarray], None]
    """derive(samples, force_samples, dt, values): fill the block's rows ``values``
    (n, channels) from the n samples of each kind; called once per block, in order."""
    model_info: dict[str, float] = field(default_factory=dict)
    """Facts of the model for the reference."""


def signed_force(impulse, dt: float, pulling):
    """The force a pymunk constraint applied during a step, signed (element-wise).

    pymunk's ``impulse`` is a magnitude only: a rod in compression reads positive, as in
    tension. ``pulling`` is any quantity whose sign says which way it acted (> 0 pulling
    the bodies together, e.g. the velocity change it caused towards the anchor).
    """
    return np.copysign(np.asarray(impulse) / dt, pulling)


class PymunkSimulation(Simulation):
    """A pymunk Space, rebuilt for every run (``Space.copy`` is not bit-identical)."""

    def __init__(self, pymunk, builder, params, dt: float, options: dict, channels):
        self.channels = channels
        self._dt = dt
        self.space = pymunk.Space()
        self.space.iterations = options["iterations"]
        self.space.collision_slop = options["collision_slop"]
        self._model = builder(pymunk, self.space, params, options)
        self.model_info = dict(self._model.model_info)

    def advance_block(self, values: np.ndarray) -> None:
        sample, sample_forces, step, dt = (
            self._model.sample,
            self._model.sample_forces,
            self.space.step,
            self._dt,
        )
        samples, force_samples = [], []
        for _ in range(len(values)):
            samples.append(sample())
            step(dt)
            force_samples.append(sample_forces())
        self._model.derive(samples, force_samples, dt, values)

    def diagnostics(self) -> dict[str, float]:
        """The Space's solver settings as pymunk reads them back after the run (Chipmunk
        keeps some in single precision, the slop among them): ``iterations`` (a fixed
        count: Chipmunk reports no convergence), ``collision_slop``, ``collision_bias``
        (the share of overlap left after one second), ``collision_persistence`` (steps a
        contact's impulse is kept for warm starting) and ``damping`` (velocity kept per
        second; 1: none)."""
        space = self.space
        return {
            "iterations": float(space.iterations),
            "collision_slop": float(space.collision_slop),
            "collision_bias": float(space.collision_bias),
            "collision_persistence": float(space.collision_persistence),
            "damping": float(space.damping),
        }


class PymunkEngine(Engine):
    """pymunk, the Python wrapper of Chipmunk2D; scenes are in the x–y plane, y up."""

    name = "pymunk"
    module = "pymunk"
    distribution = "pymunk"
    options = (
        OptionSpec("iterations", 10, "constraint solver iterations", minimum=1, integer=True),
        OptionSpec(
            "collision_slop",
            0.1,
            "overlap allowed between shapes before a contact pushes them apart, m "
            "(pymunk's default 0.1, sized for pixels; 0 for exact contact geometry)",
            minimum=0.0,
        ),
    )
    profile_doc = (
        "pymunk's defaults: 10 solver iterations, no damping, collision slop 0.1 (pymunk "
        "sizes it for pixels: on metre scales it lets shapes overlap visibly)."
    )

    def _open(self, builder, params, dt, options, channels):
        pymunk = self.require()
        return PymunkSimulation(pymunk, builder, params, dt, options, channels)
