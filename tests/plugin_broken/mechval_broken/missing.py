"""A plugin module whose dependency is not installed."""

import mechval_broken_dependency_that_is_not_installed  # noqa: F401

Scenario = None
