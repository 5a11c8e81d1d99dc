"""pytest plugin of mechval: fixtures for users' own accuracy checks."""
