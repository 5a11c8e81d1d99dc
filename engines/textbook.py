"""Textbook integrators on a scenario's equations of motion in generalised coordinates.

The scenario's builder for ``textbook`` returns a :class:`SecondOrderODE`
q̈ = a(q, q̇); the methods are the four every course teaches, written plainly so
that their error is exactly the textbook's:

- ``explicit_euler``  (order 1, energy grows),
- ``symplectic_euler`` (semi-implicit: velocity first, order 1, energy bounded),
- ``velocity_verlet`` (order 2, symplectic for a(q)),
- ``rk4`` (classical Runge-Kutta, order 4, not symplectic).

No constraint force exists in generalised coordinates, so a scenario's textbook
model leaves such channels out (NaN) and their observables are recorded as
unavailable, with that reason.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .base import Engine, OptionSpec, Simulation, _distribution_version

METHODS = ("explicit_euler", "symplectic_euler", "velocity_verlet", "rk4")


class TextbookBuilder(Protocol):
    """A scenario's equations of motion: ``builder(params, options)`` returns them in
    generalised coordinates for the textbook integrators."""

    def __call__(self, params: Any, options: dict[str, Any], /) -> SecondOrderODE: ...


@dataclass(frozen=True)
class SecondOrderODE:
    """What a scenario gives the textbook integrators."""

    q0: np.ndarray
    """Initial generalised coordinates, shape (n,)."""
    v0: np.ndarray
    """Initial generalised velocities, shape (n,)."""
    acceleration: Callable[[np.ndarray, np.ndarray], np.ndarray]
    """q̈ = a(q, q̇), both arguments and result of shape (n,)."""
    write_channels: Callable[[np.ndarray, np.ndarray, np.ndarray], None] | None = None
    """write_channels(q, q̇, row): fill one trajectory row from one state. A model gives
    this or :attr:`channels`; this per-row form costs Python per step."""
    model_info: dict[str, float] = field(default_factory=dict)
    """Facts of the model for the reference (none for an exact point mass)."""
    channels: Callable[[np.ndarray, np.ndarray, np.ndarray], None] | None = None
    """channels(q, q̇, values): fill the rows ``values`` (n, channels) from the states q, q̇
    of shape (n, dof) at once, vectorised; called once per block of steps (preferred)."""

    def __post_init__(self):
        if (self.write_channels is None) == (self.channels is None):
            raise ValueError("a SecondOrderODE needs one of write_channels and channels")

    def fill(self, q: np.ndarray, v: np.ndarray, values: np.ndarray) -> None:
        """Fill ``values`` from the states q, q̇ (n, dof) with whichever form the model has."""
        if self.channels is not None:
            self.channels(q, v, values)
            return
        for q_row, v_row, row in zip(q, v, values, strict=True):
            self.write_channels(q_row, v_row, row)


class TextbookSimulation(Simulation):
    """Steps a :class:`SecondOrderODE` with one of :data:`METHODS`."""

    def __init__(self, ode: SecondOrderODE, dt: float, method: str, channels: tuple[str, ...]):
        self.channels = channels
        self.model_info = dict(ode.model_info)
        self._ode = ode
        self._dt = dt
        self._q = np.array(ode.q0, dtype=float)
        self._v = np.array(ode.v0, dtype=float)
        self._step = getattr(self, f"_{method}")
        self._cached_acceleration = None  # velocity Verlet reuses a(q_{k+1}) in step k+1

    def advance_block(self, values: np.ndarray) -> None:
        n = len(values)
        q, v = np.empty((n, len(self._q))), np.empty((n, len(self._v)))
        step = self._step
        for k in range(n):
            q[k], v[k] = self._q, self._v
            step()
        self._ode.fill(q, v, values)

    def _explicit_euler(self) -> None:
        a = self._ode.acceleration(self._q, self._v)
        self._q = self._q + self._dt * self._v
        self._v = self._v + self._dt * a

    def _symplectic_euler(self) -> None:
        self._v = self._v + self._dt * self._ode.acceleration(self._q, self._v)
        self._q = self._q + self._dt * self._v

    def _velocity_verlet(self) -> None:
        dt, accel = self._dt, self._ode.acceleration
        a0 = self._cached_acceleration
        if a0 is None:
            a0 = accel(self._q, self._v)
        self._q = self._q + dt * self._v + 0.5 * dt * dt * a0
        # a(q, q̇) with q̇ predicted by Euler: exact Verlet when a does not depend on q̇.
        a1 = accel(self._q, self._v + dt * a0)
        self._v = self._v + 0.5 * dt * (a0 + a1)
        self._cached_acceleration = a1

    def _rk4(self) -> None:
        dt, accel, q, v = self._dt, self._ode.acceleration, self._q, self._v
        k1q, k1v = v, accel(q, v)
        k2q, k2v = v + 0.5 * dt * k1v, accel(q + 0.5 * dt * k1q, v + 0.5 * dt * k1v)
        k3q, k3v = v + 0.5 * dt * k2v, accel(q + 0.5 * dt * k2q, v + 0.5 * dt * k2v)
        k4q, k4v = v + dt * k3v, accel(q + dt * k3q, v + dt * k3v)
        self._q = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        self._v = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)


class TextbookEngine(Engine):
    """The four textbook integrators of :data:`METHODS` on the scenario's ODE."""

    name = "textbook"
    module = "numpy"
    distribution = "numpy"
    options = (OptionSpec("method", "symplectic_euler", "integration method", choices=METHODS),)
    profile_doc = (
        "Symplectic (semi-implicit) Euler, the method most game and robotics engines use; "
        "the report also runs the other three."
    )

    def version(self) -> str:
        return f"mechval {_distribution_version('mechval')}"

    def _open(self, builder, params, dt, options, channels):
        return TextbookSimulation(builder(params, options), dt, options["method"], channels)
