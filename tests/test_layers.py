"""The four floors point one way: analytic <- engines <- scenarios <- mechval.

Derived from the source's imports (every import statement, a function's lazy ones
included), with the package-dir mapping of pyproject.toml that makes ``scenarios/`` the
package ``mechval.scenarios``. A module may import its own floor or those below it; an
import of a floor above is an arrow that points back, and fails here naming the line.
"""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FLOORS = ("analytic", "engines", "scenarios", "mechval")
"""Bottom to top: the exact references, the engine adapters, the scenarios, the harness."""


def _package_dirs() -> dict[str, str]:
    """Package name -> folder, from pyproject.toml's [tool.setuptools.package-dir]."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return config["tool"]["setuptools"]["package-dir"]


PACKAGE_DIRS = _package_dirs()


def floor_of_module(module: str) -> str | None:
    """The floor (top folder) a dotted module name lives in; None outside mechval."""
    best = None
    for package, folder in PACKAGE_DIRS.items():
        if module == package or module.startswith(package + "."):
            if best is None or len(package) > len(best[0]):
                best = (package, folder)
    return None if best is None else best[1].split("/")[0]


def module_name(path: Path) -> str:
    """The dotted name a source file is imported as, through the package-dir mapping."""
    relative = path.relative_to(ROOT).with_suffix("")
    folder, *rest = relative.parts
    package = next(name for name, where in PACKAGE_DIRS.items() if where == folder)
    parts = [package, *rest]
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module) of every import in ``path``, relative ones resolved."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module_name(path)
    if path.name != "__init__.py":
        package = package.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join([*base, node.module] if node.module else base)
            else:
                module = node.module
            found.append((node.lineno, module))
    return found


def sources() -> list[Path]:
    return sorted(path for floor in FLOORS for path in (ROOT / floor).rglob("*.py"))


def upward_arrows() -> list[str]:
    """Every import of a floor above the importing file's, as ``file:line floor -> module``."""
    rank = {floor: index for index, floor in enumerate(FLOORS)}
    arrows = []
    for path in sources():
        here = path.relative_to(ROOT).parts[0]
        for line, module in imported_modules(path):
            there = floor_of_module(module)
            if there is not None and rank[there] > rank[here]:
                arrows.append(f"{path.relative_to(ROOT)}:{line} {here} -> {module}")
    return arrows


def test_every_arrow_points_down():
    assert upward_arrows() == []


def test_the_mapping_covers_every_floor():
    # A floor missing from pyproject's mapping would make its imports invisible here.
    assert {floor_of_module(f"mechval.{f}" if f != "mechval" else "mechval") for f in FLOORS} == {
        *FLOORS
    }


@pytest.mark.parametrize(
    ("source", "line"),
    [
        ("engines/example.py", "from mechval.scenarios.base import Scenario"),
        ("analytic/example.py", "from ..engines import base"),
        ("scenarios/example.py", "import mechval.verdicts"),
    ],
)
def test_an_upward_import_is_seen(tmp_path, monkeypatch, source, line):
    # The check must fail on the arrows it exists to catch, absolute and relative.
    fake_root = tmp_path / "repo"
    for floor in FLOORS:
        (fake_root / floor).mkdir(parents=True)
    (fake_root / "pyproject.toml").write_text((ROOT / "pyproject.toml").read_text())
    (fake_root / source).write_text(line + "\n")
    monkeypatch.setattr(__import__(__name__, fromlist=["ROOT"]), "ROOT", fake_root)
    (arrow,) = upward_arrows()
    assert arrow.startswith(f"{source}:1 ")
