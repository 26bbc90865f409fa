"""What a run's results need to be traced back to what made them: the system file and
its SHA-256, the seeds, the parameter overrides, the replaced blocks, the toolkit's
version and git commit (metrics.json's ``provenance``), and what each recorded signal
is (the unit and meaning its FMU declares, the frame of the interface contract), which
the Parquet time series carries as field metadata.

A result without these cannot be reproduced from its folder alone: two runs of the
same command differ in nothing the folder shows when the system file or the FMUs
changed between them.
"""
from __future__ import annotations

import hashlib
import subprocess
from pathlib import Path
from typing import Mapping, Sequence

from subjugator.engine.manipulators import Binding
from subjugator.engine.units import VariableInfo
from subjugator.paths import IN_CHECKOUT, REPO

#: The toolkit's distribution name, as importlib.metadata knows it.
DISTRIBUTION = "subjugator-fmi"
#: What the time column is.
TIME_COLUMN = {"unit": "s", "description": "simulation time"}


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def toolkit_version() -> str | None:
    """The installed toolkit's version (an editable install of a checkout has one too)."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return None


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):      # no git on this machine
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def git_commit() -> str | None:
    """The checkout's commit (git rev-parse HEAD); None when installed or without git."""
    return _git("rev-parse", "HEAD") if IN_CHECKOUT else None


def git_dirty() -> bool | None:
    """Whether the checkout's tracked files differ from its commit; None when it cannot be told."""
    if not IN_CHECKOUT:
        return None
    status = _git("status", "--porcelain", "--untracked-files=no")
    return None if status is None else bool(status)


def seeds(variables: Mapping[str, Mapping[str, VariableInfo]], bindings: Sequence[Binding]) -> dict[str, int]:
    """Every Integer parameter named seed* with the value the run gave it: the last binding
    of it (system file, then overrides), else its declared start."""
    found: dict[str, int] = {}
    for component, fmu in variables.items():
        for variable in fmu.values():
            if variable.causality == "parameter" and variable.type == "Integer" and variable.name.startswith("seed"):
                found[f"{component}.{variable.name}"] = int(variable.start) if variable.start is not None else None
    for binding in bindings:
        name = f"{binding.component}.{binding.variable}"
        if name in found:
            found[name] = int(binding.value)
    return found


def run_provenance(system_file: Path, variables: Mapping[str, Mapping[str, VariableInfo]],
                   bindings: Sequence[Binding], parameters: Mapping[str, str],
                   replacements: Mapping[str, Path], stop_time: float, step_size: float) -> dict[str, object]:
    """metrics.json's ``provenance``: ``parameters`` are the overrides as given (--set),
    ``bindings`` every binding applied (for the seeds)."""
    system_file = Path(system_file).resolve()
    return {
        "system_file": str(system_file),
        "system_file_sha256": sha256_of(system_file),
        "stop_time_s": stop_time,
        "step_size_s": step_size,
        "seeds": seeds(variables, bindings),
        "parameters": dict(parameters),
        "replaced": {name: {"fmu": str(Path(path).resolve()), "sha256": sha256_of(path)}
                     for name, path in replacements.items()},
        "toolkit_version": toolkit_version(),
        "git_commit": git_commit(),
        "git_dirty": git_dirty(),
    }


def signal_descriptions(variables: Mapping[str, Mapping[str, VariableInfo]],
                        columns: Sequence[str]) -> dict[str, dict[str, str]]:
    """Per recorded column, its unit and meaning as its FMU declares them, and its frame by the
    interface contract's naming rules (docs/interfaces.md); "time" is the simulation time."""
    from subjugator.reports.interfaces import NONE, frame_of
    described: dict[str, dict[str, str]] = {}
    for column in columns:
        if column == "time":
            described[column] = dict(TIME_COLUMN)
            continue
        component, _, name = column.partition(".")
        variable = variables.get(component, {}).get(name)
        entry = {}
        if variable is not None and variable.unit:
            entry["unit"] = variable.unit
        if variable is not None and variable.description:
            entry["description"] = variable.description
        frame = frame_of(name)
        if frame != NONE:
            entry["frame"] = frame
        described[column] = entry
    return described
