"""Exceptions raised by nsea-control.

Every error a user can cause derives from :class:`NseaError`; the CLI turns it into one line
(``error: ...``) and exit status 2.
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "DesignError",
    "DesignFieldError",
    "NseaError",
    "OutputError",
    "ProfileRangeError",
    "SimulationError",
]


class NseaError(Exception):
    """Base class of all errors that stem from user input or an infeasible request."""


class ConfigError(NseaError, ValueError):
    """A configuration value, a data file or a function argument is invalid.

    Parameters
    ----------
    key : str
        Dotted name of the offending field (``"lqr.R"``) or ``"line N"`` for a data file.
    problem : str
        What is wrong with the value.
    allowed : str, optional
        The allowed range or set of values.
    source : str, optional
        File the value came from (config path, CSV path, ``"--set"``, or ``"argument"``).
    """

    def __init__(self, key: str, problem: str, allowed: str = "", source: str = "") -> None:
        self.key = key
        self.problem = problem
        self.allowed = allowed
        self.source = source
        super().__init__(self._format())

    def _format(self) -> str:
        parts = [p for p in (self.source, self.key) if p]
        text = ": ".join([*parts, self.problem])
        if self.allowed:
            text += f" (allowed: {self.allowed})"
        return text

    def with_source(self, source: str) -> ConfigError:
        """Return a copy of this error attributed to ``source`` (kept if already set)."""
        return type(self)(self.key, self.problem, self.allowed, self.source or source)


class OutputError(ConfigError):
    """An output folder cannot take a run: a bad ``--out``, or the system refused a write.

    ``key`` is the path as the user gave it (``results/step`` or ``results/step/step.csv``),
    never the staging folder the run was built in; ``source`` is ``"--out"`` from the CLI.
    """


class DesignError(NseaError, ValueError):
    """A design cannot be built: magnets that do not fit, an unstabilisable plant, a failed fit."""


class DesignFieldError(ConfigError, DesignError):
    """A config field (or argument) makes the design infeasible: magnets that do not fit, an
    element or profile that is not a spring (stiffness <= 0 somewhere in its range).

    Both a :class:`ConfigError` (it names the key, the source and the allowed range, so the CLI
    prints ``error: <file>: element.b_mm: ... (allowed: ...)``) and a :class:`DesignError`.
    """


class ProfileRangeError(NseaError, ValueError):
    """A deflection or torque lies outside the valid range of an element profile."""


class SimulationError(NseaError, RuntimeError):
    """A simulation request cannot be carried out (bad level, bad time grid, ...)."""
