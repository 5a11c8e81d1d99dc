"""Broken mechval plugins, for mechval's tests."""
