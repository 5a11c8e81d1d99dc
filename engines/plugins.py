"""Scenarios and engine adapters of other distributions, registered through entry points.

A distribution adds to mechval's registries by declaring, in its ``pyproject.toml``::

    [project.entry-points."mechval.scenarios"]
    harmonic = "mechval_example.scenario:Harmonic"

    [project.entry-points."mechval.engines"]
    leapfrog = "mechval_example.engine:LeapfrogEngine"

Each entry point names a :class:`~mechval.scenarios.base.Scenario` (or
:class:`~mechval.engines.base.Engine`) subclass, which is instantiated with no
arguments, or an instance of one; the entry point's name must be the object's
``name``, the key it is listed, run and stored under. Plugins are added after the
built-ins, in the order ``importlib.metadata`` finds them.

A plugin that fails to load (its module raises on import, the object is missing or
of the wrong type, its name differs from the entry point's) or whose name is taken
(by a built-in or an earlier plugin) is skipped with a :class:`PluginWarning`
naming the entry point and its distribution. A warning and not an error: the
registries are built when mechval is imported, so an error would stop every
command, the built-ins' included, because of one package in the environment; the
warning goes to stderr (``mechval list --format json`` keeps a clean stdout) and
says which plugin is missing and why. A :class:`PluginWarning` is a ``UserWarning``, so
``python -W error::UserWarning`` makes it an error (the category by its own name cannot
be given to ``-W``: resolving it imports the registries, which warn before the filter is
set).

Plugin modules load while ``mechval.engines`` or ``mechval.scenarios`` is being
imported: an engine module imports from ``mechval.engines.base`` only, a scenario
module from ``mechval.engines.*`` and ``mechval.scenarios.*`` submodules (and its own
engine's module), never the registries themselves.
"""

from __future__ import annotations

import importlib.metadata
import warnings
from collections.abc import Mapping
from typing import TypeVar

T = TypeVar("T")


class PluginWarning(UserWarning):
    """An entry point of group mechval.scenarios or mechval.engines was skipped, and why."""


def _origin(entry_point: importlib.metadata.EntryPoint) -> str:
    """The entry point and its distribution, as the warnings name them."""
    dist = entry_point.dist
    distribution = f"{dist.name} {dist.version}" if dist is not None else "an unknown distribution"
    return (
        f"entry point {entry_point.name!r} = {entry_point.value!r} in group "
        f"{entry_point.group!r} of distribution {distribution!r}"
    )


def load_plugins(group: str, kind: type[T], taken: Mapping[str, T]) -> dict[str, T]:
    """The objects the entry points of ``group`` name, by name, each an instance of ``kind``
    whose name is not in ``taken``; every other entry point is skipped with a
    :class:`PluginWarning` that says why (the built-ins are never touched)."""
    found: dict[str, T] = {}
    for entry_point in importlib.metadata.entry_points(group=group):
        try:
            loaded = entry_point.load()
            plugin = loaded() if isinstance(loaded, type) else loaded
        except Exception as error:  # whatever a third-party import raises, it is skipped
            _skip(entry_point, f"it failed to load: {type(error).__name__}: {error}")
            continue
        if not isinstance(plugin, kind):
            named = type(plugin).__name__
            _skip(
                entry_point, f"it names a {named}, not an instance or subclass of {kind.__name__}"
            )
            continue
        name = getattr(plugin, "name", None)
        if name != entry_point.name:
            _skip(entry_point, f"its object's name is {name!r}, not the entry point's")
            continue
        if name in taken or name in found:
            owner = "a built-in" if name in taken else "an earlier plugin"
            _skip(entry_point, f"the name {name!r} is taken by {owner}, which is kept")
            continue
        found[name] = plugin
    return found


def _skip(entry_point: importlib.metadata.EntryPoint, why: str) -> None:
    warnings.warn(f"mechval skipped {_origin(entry_point)}: {why}", PluginWarning, stacklevel=3)
