"""The physics the code cites is in the repository: every "docs/physics.md §N" the code,
the tests and the README cite is a section of docs/physics.md."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CITATION = re.compile(r"docs/physics\.md,? §(\d+)")


def test_every_cited_section_of_the_physics_exists():
    sections = set(re.findall(r"^## §(\d+) ", (ROOT / "docs/physics.md").read_text(), re.M))
    # Numbered from §1 without a gap, so that a section cannot silently go missing.
    assert sections == {str(n) for n in range(1, len(sections) + 1)}
    cited = {}
    for path in [ROOT / "README.md", *ROOT.glob("*/**/*.py")]:
        if ".venv" in path.parts:
            continue
        for number in CITATION.findall(path.read_text(encoding="utf-8")):
            cited.setdefault(number, path)
    assert cited, "the code cites its physics"
    missing = {n: str(p) for n, p in cited.items() if n not in sections}
    assert not missing, f"cited sections that docs/physics.md does not have: {missing}"
