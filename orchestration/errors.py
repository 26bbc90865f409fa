"""The errors of the toolkit, by who must act on them.

A :class:`ConfigurationError` is found before a run starts (the system file,
a parameter, a replacement FMU, the experiment's times, a bound): the user
fixes the input; the command line exits with 2.  The others end a run that
had started; what it computed up to then is kept.
"""
from __future__ import annotations


class ConfigurationError(ValueError):
    """The run cannot start as configured; the text names what and why."""


class SystemFileError(ConfigurationError):
    """A system file that cannot be read, or that contradicts itself or its FMUs."""


class ExperimentError(ConfigurationError):
    """A start, stop time or communication step that cannot be run."""


class ParameterError(ConfigurationError):
    """A parameter override naming no parameter of its component, or of the wrong type."""


class ReplacementError(ConfigurationError):
    """A replacement FMU that does not exist, cannot be loaded or does not fit its role;
    ``details`` lists every problem where the message names only the first."""

    def __init__(self, message: str, details: list[str] | None = None) -> None:
        super().__init__(message)
        self.details = list(details or [])


class BoundError(ConfigurationError):
    """A divergence bound on a signal that does not exist, or that is not a positive number."""


class CoSimulationError(RuntimeError):
    """A failed FMI call: names the component, the call, the time and the FMU's own words."""

    def __init__(self, component: str, call: str, time: float | None, status: str,
                 messages: list[str]) -> None:
        self.component, self.call, self.time, self.status = component, call, time, status
        self.fmu_messages = messages
        when = "" if time is None else f" at t = {time:.6g} s"
        said = "; ".join(messages) if messages else "the FMU logged no message"
        super().__init__(f"{component}: {call}{when} returned {status}: {said}")


class DivergenceError(RuntimeError):
    """A recorded signal left its bounds or became non-finite."""


class NotBatchable(Exception):
    """Why an ensemble (orchestration/engine/ensemble.py) steps a component's runs one by
    one: the adapter its composer gave for them refused these slaves."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT), honoured between two communication steps."""


#: What ends a run that had started, keeping its rows (KeyboardInterrupt: a second Ctrl-C).
RUN_FAILURES = (CoSimulationError, DivergenceError, ConfigurationError, KeyboardInterrupt)
