"""Shared fixtures: every (scenario, engine) pair, skipped visibly where impossible."""

import os

import pytest
from hypothesis import settings

from mechval.engines import ENGINES
from mechval.scenarios import SCENARIOS

# CI runs the same examples every time (a red CI must be reproducible); locally hypothesis
# keeps exploring new ones.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

PAIRS = [(s, e) for s in SCENARIOS for e in ENGINES]


def require_pair(scenario: str, engine: str) -> None:
    """Skip, with the reason shown, where the engine is missing or cannot express the scenario."""
    if not ENGINES[engine].available():
        pytest.skip(f"{engine} is not installed: pip install {ENGINES[engine].distribution}")
    chosen = SCENARIOS[scenario]
    defaults = ENGINES[engine].default_options()
    reason = chosen.unsupported_reason(engine, chosen.make_params(), defaults)
    if reason:
        pytest.skip(f"{scenario} is not expressible in {engine}: {reason}")
