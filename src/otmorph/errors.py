"""Exceptions and warnings that otmorph raises for bad input and numerical trouble."""

from __future__ import annotations

from pathlib import Path


class OtmorphError(ValueError):
    """Base class of the errors otmorph reports to users."""


class InputFileError(OtmorphError):
    """An input file is missing, unreadable or does not hold what it should.

    The message always names the file, what was expected and what was found.
    """

    def __init__(self, path: str | Path, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class ConfigError(OtmorphError):
    """The workflow configuration is invalid; the message names the key."""

    def __init__(self, key: str, problem: str):
        self.key = key
        self.problem = problem
        super().__init__(f"config key '{key}': {problem}")


class ConfigErrors(ConfigError):
    """Every problem of a configuration at once, one :class:`ConfigError` per line.

    ``key`` and ``problem`` are the first error's; ``errors`` holds them all.
    """

    def __init__(self, errors: list[ConfigError]):
        if not errors:
            raise ValueError("errors: expected at least one ConfigError, received none")
        self.errors = list(errors)
        super().__init__(errors[0].key, errors[0].problem)
        self.args = ("\n".join(str(error) for error in self.errors),)

    def __str__(self) -> str:
        return self.args[0]


class AlignmentError(OtmorphError):
    """No alignment of a scan onto its predecessor reaches the acceptance figures.

    The message names both scans and gives the best candidate's figures.
    """


class NumericalWarning(UserWarning):
    """Numerical trouble (non-convergence, degenerate data); the message gives the figures."""
