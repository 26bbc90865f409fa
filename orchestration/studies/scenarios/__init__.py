"""The scenario library (library.toml beside this file): each scenario named and declared
once, with its set, guidance, plant, parameters, initial condition and duration.

The sets are read through :func:`scenario_set` only, by name: the tuning code asks for
``TUNING`` and nothing else (tests/unit/test_scenarios.py checks it), the evaluation
for ``HELD_OUT`` unless told otherwise.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from subjugator.fmus.common.vehicle import STATE_NAMES
from subjugator.errors import ConfigurationError

LIBRARY = Path(__file__).resolve().parent / "library.toml"
TUNING = "tuning"
HELD_OUT = "held_out"
SETS = (TUNING, HELD_OUT)
GUIDANCE = ("circle", "square", "station_keeping", "steps", "survey")
PLANTS = ("paper", "adaptive", "dvl", "realistic", "usbl")
FIELDS = {"name", "set", "guidance", "plant", "duration_s", "parameters", "initial"}


@dataclass(frozen=True)
class Scenario:
    """One scenario of the library."""

    name: str
    set: str
    guidance: str
    plant: str
    duration_s: float
    parameters: tuple[tuple[str, object], ...] = ()     # (component.variable, value)
    initial: tuple[tuple[str, float], ...] = ()         # (state, value), SI

    def run_parameters(self) -> dict[str, object]:
        """Its --set parameters: the declared ones, then the initial condition, plant and estimate alike."""
        out = dict(self.parameters)
        for state, value in self.initial:
            out[f"plant.initial_{state}"] = value
            out[f"estimator.initial_{state}"] = value
        return out


def _scenario(entry: dict, where: str) -> Scenario:
    name = entry.get("name")
    unknown = set(entry) - FIELDS
    if not isinstance(name, str) or not name:
        raise ConfigurationError(f"{where}: a scenario has no name")
    if unknown:
        raise ConfigurationError(f"{where}: scenario {name}: unknown field {sorted(unknown)[0]!r}")
    for field, allowed in (("set", SETS), ("guidance", GUIDANCE), ("plant", PLANTS)):
        if entry.get(field) not in allowed:
            raise ConfigurationError(f"{where}: scenario {name}: {field} = {entry.get(field)!r}; "
                                     f"expected one of {', '.join(allowed)}")
    duration = entry.get("duration_s")
    if not isinstance(duration, (int, float)) or not duration > 0:
        raise ConfigurationError(f"{where}: scenario {name}: duration_s = {duration!r}; expected seconds > 0")
    parameters = entry.get("parameters", {})
    if any("." not in key for key in parameters):
        raise ConfigurationError(f"{where}: scenario {name}: parameters are component.variable = value")
    initial = entry.get("initial", {})
    bad = sorted(set(initial) - set(STATE_NAMES))
    if bad:
        raise ConfigurationError(f"{where}: scenario {name}: initial {bad[0]!r} is no state; "
                                 f"states: {', '.join(STATE_NAMES)}")
    return Scenario(name, entry["set"], entry["guidance"], entry["plant"], float(duration),
                    tuple(parameters.items()), tuple((k, float(v)) for k, v in initial.items()))


def load(path: Path = LIBRARY) -> list[Scenario]:
    """Every scenario of the library file, in its order; one line for anything malformed."""
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise ConfigurationError(f"scenario library {path}: {error}") from None
    scenarios = [_scenario(entry, str(path)) for entry in data.get("scenario", [])]
    names = [s.name for s in scenarios]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ConfigurationError(f"scenario library {path}: scenario {twice[0]!r} is declared twice")
    return scenarios


def scenario_set(name: str, path: Path = LIBRARY) -> list[Scenario]:
    """The scenarios of one set (``TUNING`` or ``HELD_OUT``)."""
    if name not in SETS:
        raise ConfigurationError(f"scenario set {name!r}: expected one of {', '.join(SETS)}")
    return [s for s in load(path) if s.set == name]
