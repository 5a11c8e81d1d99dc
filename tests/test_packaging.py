"""Installed names: mechval puts only ``mechval`` into a user's environment.

The repository keeps analytic/, engines/ and scenarios/ at its top level; pyproject.toml
maps them to mechval.analytic, mechval.engines and mechval.scenarios. A module that
imported the bare top-level name would work from the repository root (where the
directories are on sys.path) and break in an installed environment, so the sources are
checked here, and the installed mapping is checked from a directory outside the checkout.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAPPED = ("analytic", "engines", "scenarios")


def _sources():
    for folder in ("mechval", *MAPPED, "tests"):
        yield from sorted((ROOT / folder).rglob("*.py"))


@pytest.mark.parametrize("path", list(_sources()), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_imports_a_bare_top_level_package(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        for name in names:
            assert name.split(".")[0] not in MAPPED, (
                f"{path.relative_to(ROOT)}:{node.lineno} imports {name!r}; use mechval.{name}"
            )


def test_installed_packages_are_under_mechval_only(tmp_path):
    code = (
        "import importlib.util, mechval.engines, mechval.scenarios, mechval.analytic\n"
        "print(*[importlib.util.find_spec(n) is None for n in "
        f"{list(MAPPED)!r}])"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True
    )
    assert result.stdout.split() == ["True"] * len(MAPPED), result.stdout + result.stderr
