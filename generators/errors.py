"""Errors a generator raises for bad parameters; the CLI maps them to file, key and line."""
from __future__ import annotations


class ParamError(ValueError):
    """A parameter value the generator cannot use.

    ``key`` is the dotted path inside the object's ``params`` (``"rules.B"``,
    ``"iterations"``), so the CLI can point at the line of the config.
    """

    def __init__(self, key: str, message: str) -> None:
        super().__init__(message)
        self.key = key
        self.message = message


class BudgetError(ParamError):
    """A stage would exceed the memory budget; the message carries the estimate."""


class SimulationError(RuntimeError):
    """A simulation became unstable (NaN, Inf, explosion); the message says what to change."""

    def __init__(self, message: str, key: str = "") -> None:
        super().__init__(message)
        self.key = key
        self.message = message
