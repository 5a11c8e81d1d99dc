"""A scenario named as a built-in."""

from mechval.scenarios.pendulum import Pendulum

__all__ = ["Pendulum"]
