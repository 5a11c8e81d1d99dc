"""The adapter surface every engine presents to the harness.

An :class:`Engine` knows its name, version, options and how to open a
:class:`Simulation` of a scenario; the scenario supplies, per engine, a builder
that lays its bodies into the engine and says how to read its channels. The
harness then calls :meth:`Simulation.advance_block` once per block of rows: the step
loop runs inside the adapter, and channels derived from the raw reads are computed
vectorised after the block.
"""

from __future__ import annotations

import functools
import importlib
import importlib.metadata
import itertools
import re
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np


@functools.cache
def _distribution_version(distribution: str) -> str:
    """Installed version of a distribution; cached, since reading its metadata costs ms."""
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


class EngineNotInstalled(RuntimeError):
    """The engine's Python package does not import; the message says how to install it."""


class ScenarioUnsupported(RuntimeError):
    """The engine cannot express the scenario; the message gives the physical reason."""


class SimulationDiverged(RuntimeError):
    """The engine itself reported a blow-up (MuJoCo's bad-acceleration reset, say)."""

    def __init__(self, message: str, row: int = 0):
        super().__init__(message)
        self.row = row
        """Row of the block whose step blew up: the rows before it are filled and valid."""


def stacked(rows, width: int) -> np.ndarray:
    """An (n, width) float array of n rows of ``width`` numbers each (pybullet's tuples,
    pymunk's Vec2d), for a scenario's derive: the values copied as they are, without
    numpy's probing of each row as a sequence (np.array on such a list is 3 to 8 times
    slower, a few µs per step of a Bullet or pymunk run)."""
    flat = np.fromiter(itertools.chain.from_iterable(rows), float, count=len(rows) * width)
    return flat.reshape(-1, width)


_PLAIN_NUMBER = re.compile(
    r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:inf|infinity|nan)",
    re.IGNORECASE,
)


def plain_number(raw: Any) -> float:
    """``raw`` as a float: a number, or text written plainly in ASCII (``2.5``, ``-1e-3``;
    ``inf`` and ``nan`` too, for the caller's own finiteness message). Python's float()
    also takes ``1_0`` and full-width or other scripts' digits; a user who typed those
    most likely meant something else, so they are refused.

    Raises:
        ValueError: text that is not such a number, or a value that is not a number.
    """
    if isinstance(raw, bool):
        raise ValueError(f"not a number: {raw!r}")
    if isinstance(raw, str):
        if not _PLAIN_NUMBER.fullmatch(raw.strip()):
            raise ValueError(f"not a plain decimal number: {raw!r}")
        return float(raw)
    return float(raw)


def no_forces() -> None:
    """A Bullet or pymunk model's sample_forces where it has no force to read after a step."""
    return None


@dataclass(frozen=True)
class OptionSpec:
    """One engine option that a user may set with ``--option ENGINE.NAME=VALUE``."""

    name: str
    """Key after the engine's name, e.g. ``integrator``."""
    default: Any
    """Value of the default profile."""
    doc: str
    """What it changes in the engine, in one line."""
    choices: tuple[str, ...] | None = None
    """Allowed values of a string option; None for a number."""
    minimum: float | None = None
    """Smallest allowed value of a numeric option."""
    maximum: float | None = None
    """Largest allowed value of a numeric option."""
    integer: bool = False
    """Whether a numeric option must be a whole number."""

    def parse(self, engine: str, raw: Any) -> Any:
        """Turn a user's value (a string from the CLI, or already typed) into the option's type.

        A numeric option whose default is None (the engine's own value, which its API
        does not report) also takes ``default``, meaning that.
        """
        label = f"option {engine}.{self.name}"
        if self.choices is None and self.default is None and raw in (None, "default"):
            return None
        if self.choices is not None:
            value = str(raw)
            if value not in self.choices:
                raise ValueError(f"{label} must be one of {', '.join(self.choices)}, got {raw!r}")
            return value
        try:
            number = plain_number(raw)
        except (TypeError, ValueError):
            raise ValueError(f"{label} must be a number, got {raw!r}") from None
        if not np.isfinite(number):
            raise ValueError(f"{label} must be finite, got {raw!r}")
        if self.integer:
            if number != int(number):
                raise ValueError(f"{label} must be a whole number, got {raw!r}")
            number = int(number)
        if self.minimum is not None and number < self.minimum:
            raise ValueError(f"{label} must be >= {self.minimum}, got {raw!r}")
        if self.maximum is not None and number > self.maximum:
            raise ValueError(f"{label} must be <= {self.maximum}, got {raw!r}")
        return number


class Simulation(ABC):
    """One running model of a scenario in an engine. Use it as a context manager."""

    channels: tuple[str, ...]
    """Names of the values :meth:`advance_block` writes, in row order."""
    model_info: dict[str, float]
    """Facts of the built model the reference must know (the bob's inertia, say)."""

    def advance_block(self, values: np.ndarray) -> None:
        """Fill every row of ``values`` (the next ``len(values)`` samples), stepping once per
        row: row k holds the channels at the current time, then the engine steps.

        Constraint forces that an engine only computes while stepping belong to
        the state at the start of that step, so they land in the same row as it. The
        built-in adapters run their step loop here and form the block's channels at once;
        by default (a plugin engine's simplest form) it calls :meth:`advance` per row.

        Raises:
            SimulationDiverged: the engine reported a blow-up at the step of row ``row``
                (its attribute); the rows before it are filled.
        """
        for k, row in enumerate(values):
            try:
                self.advance(row)
            except SimulationDiverged as blowup:
                raise SimulationDiverged(str(blowup), row=k) from blowup

    def advance(self, row: np.ndarray) -> None:
        """Write every channel at the current time into ``row``, then take one step: what
        an engine that does not implement :meth:`advance_block` implements instead."""
        raise NotImplementedError(f"{type(self).__name__} implements neither advance method")

    batched: bool = False
    """Whether :meth:`advance_all` runs the whole run in the engine's own loop."""

    def advance_all(self, values: np.ndarray) -> None:
        """Fill every row of ``values`` as :meth:`advance_block` would, in one engine call.

        Only simulations with :attr:`batched` set implement it (MuJoCo's rollout).
        """
        raise NotImplementedError(f"{type(self).__name__} has no batched path")

    def take_batched(self, share: Any) -> None:
        """Take this run's ``share`` of :meth:`Engine.run_together`'s result; the run is
        then read from it by :meth:`advance_all` instead of stepped (engines with a batched
        path only)."""
        raise NotImplementedError(f"{type(self).__name__} has no batched path")

    def diagnostics(self) -> dict[str, float]:
        """What the engine's solver did over the steps taken so far, and the settings it
        ran with as the engine reads them back: MuJoCo's iterations per step and warning
        counts, Bullet's and pymunk's iteration settings. The runner copies it into the
        record after the last step (a diverged run included). Nothing by default."""
        return {}

    def close(self) -> None:
        """Release the engine's resources (a Bullet client, say); nothing by default."""
        return None

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Engine(ABC):
    """An engine behind the common surface: name, version, options, simulations."""

    name: str
    """Short name used on the command line and in the results store."""
    module: str
    """Python module to import."""
    distribution: str
    """PyPI distribution that provides it (for the install hint and the version)."""
    options: tuple[OptionSpec, ...] = ()
    """Options a user may set; their defaults form the engine's default profile."""
    profile_doc: str = ""
    """What the default profile is and why, one paragraph."""

    def batch_key(self, dt: float, n_steps: int, options: Mapping[str, Any]) -> Any:
        """What runs of one scenario must share to run together in the engine's own
        batched path (:meth:`run_together`), as a hashable value; None (the default): the
        engine has none, every run steps alone."""
        return None

    def may_share(self, first: Simulation, other: Simulation) -> bool:
        """Whether built ``other`` may join a batch with built ``first`` (same batch key):
        their models must agree where the batched path needs them to."""
        return True

    def run_together(self, simulations: list[Simulation], n_rows: int, threads: int) -> list:
        """Run every simulation for ``n_rows`` rows in one call of the engine's batched path,
        on up to ``threads`` threads; one share per simulation (:meth:`Simulation.take_batched`)."""
        raise NotImplementedError(f"engine {self.name!r} has no batched path")

    def available(self) -> bool:
        """Whether the engine's package imports here."""
        try:
            importlib.import_module(self.module)
        except ImportError:
            return False
        return True

    def require(self):
        """Import and return the engine's module, or raise :class:`EngineNotInstalled`."""
        try:
            return importlib.import_module(self.module)
        except ImportError as error:
            raise EngineNotInstalled(
                f"engine {self.name!r} needs the Python package {self.distribution!r}: "
                f"install it with `python -m pip install {self.distribution}` ({error})"
            ) from error

    def version(self) -> str:
        """Version of the installed engine package, or "not installed"."""
        return _distribution_version(self.distribution)

    def default_options(self) -> dict[str, Any]:
        """The default profile as a mapping of option name to value."""
        return {spec.name: spec.default for spec in self.options}

    def check_options(self, options: Mapping[str, Any] | None) -> dict[str, Any]:
        """Validate user options against :attr:`options` and fill in the defaults.

        Raises:
            ValueError: an unknown option or a bad value, naming both.
        """
        known = {spec.name: spec for spec in self.options}
        resolved = self.default_options()
        for key, raw in (options or {}).items():
            if key not in known:
                names = ", ".join(known) or "none"
                raise ValueError(f"engine {self.name!r} has no option {key!r} (options: {names})")
            resolved[key] = known[key].parse(self.name, raw)
        return resolved

    def open(
        self,
        builder: Callable,
        params: Any,
        dt: float,
        options: Mapping[str, Any],
        channels: tuple[str, ...],
    ) -> Simulation:
        """Build the model ``builder`` lays out (the scenario's builder for this engine, of
        the adapter's builder protocol) with ``params`` at time step ``dt`` under checked
        ``options``, sampling ``channels``. The scenario hands the builder down
        (:meth:`mechval.scenarios.base.Scenario.open`): the engine knows no scenario.

        Raises:
            EngineNotInstalled: the engine's package is missing.
        """
        self.require()
        return self._open(builder, params, dt, dict(options), tuple(channels))

    @abstractmethod
    def _open(
        self, builder, params: Any, dt: float, options: dict[str, Any], channels: tuple[str, ...]
    ) -> Simulation:
        """Engine-specific: set up the world, call ``builder`` in it, return the simulation."""
