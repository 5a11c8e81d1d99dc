"""An engine entry point that names no engine (an engine module imports no scenario)."""

NOT_AN_ENGINE = "leapfrog"
