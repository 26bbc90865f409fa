"""The files a system's runs need, named by content: the system's FMUs and the runs'
replacement FMUs, found once on the client.  Runs refer to them by key, never by
the client's paths, so that a run can be carried out where those paths mean
nothing (a Dask worker on another machine): there each key is a file that the
sweep's worker plugin wrote (.cluster), here it is the client's own file."""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from fmpy import read_model_description

from subjugator.engine.cosimulation import component_fmu
from subjugator.errors import SystemFileError
from subjugator.project_fmus import project_fmus
from subjugator.ssp import SystemStructure

from .grid import Experiment, RunSpec
from .runner import RunTask


def content_key(path: Path) -> str:
    """``<sha256, 20 hex digits>/<file name>``: the same bytes, the same key, anywhere."""
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:20]
    return f"{digest}/{path.name}"


@dataclass
class Bundle:
    """The system with every component's source a key, and each key's client file."""

    system: SystemStructure
    files: dict[str, Path]                       # key -> the client's file
    keys: dict[str, str]                         # a client path (as planned) -> key
    identities: dict[str, str]                   # key -> the FMU's model identifier
    fallbacks: list[str]                         # components whose FMU is the built one (a copied file)

    @functools.cached_property
    def digest(self) -> str:
        """One name for the system and its files (on a cluster, where its system is kept)."""
        text = "\n".join(sorted(self.files)).encode() + pickle.dumps(self.system)
        return hashlib.sha256(text).hexdigest()[:16]

    def task(self, spec: RunSpec, experiment: Experiment, command: str,
             where: Callable[[str], Path]) -> tuple[RunTask, dict[str, str]] | str:
        """The run as a run process takes it, with ``where(key)`` for each file, and the
        FMUs it loads by model identifier; or the reason it cannot run (a missing file)."""
        replacements = {}
        for component, path in spec.replacements:
            key = self.keys.get(path)
            if key is None:
                return f"component {component!r}: FMU {path} does not exist"
            replacements[component] = str(where(key))
        system = localised(self.system, where)
        used = [c.source for c in self.system.components if c.name not in replacements]
        used += [self.keys[p] for _, p in spec.replacements]
        identities = {self.identities[k]: k for k in used if k in self.identities}
        return RunTask(spec, experiment, system, replacements, command), identities


def localised(system: SystemStructure, where: Callable[[str], Path]) -> SystemStructure:
    """``system`` (its sources keys) with each source the file ``where`` says."""
    components = [dataclasses.replace(c, source=str(where(c.source))) for c in system.components]
    return dataclasses.replace(system, components=components)


def _identity(path: Path) -> str | None:
    try:
        description = read_model_description(str(path), validate=False)
    except Exception:            # not an FMU: the run that loads it says so
        return None
    return description.coSimulation.modelIdentifier if description.coSimulation else None


def collect(system: SystemStructure, specs: list[RunSpec]) -> Bundle:
    """Find every FMU the runs need, as CoSimulation would (the system file's, with the
    built-FMU fallback for a copied system file, and each existing replacement)."""
    files: dict[str, Path] = {}
    keys: dict[str, str] = {}
    notices: list[str] = []   # components that fell back to the built FMUs
    components = []
    library = project_fmus()
    for component in system.components:
        path, fell_back = component_fmu(system, component, library)
        if fell_back:
            notices.append(component.name)
        if not path.is_file():
            raise SystemFileError(f"component {component.name!r}: FMU {path} does not exist")
        key = content_key(path)
        files[key] = path
        components.append(dataclasses.replace(component, source=key))
    for path in sorted({p for spec in specs for _, p in spec.replacements}):
        if Path(path).is_file():
            keys[path] = content_key(Path(path))
            files[keys[path]] = Path(path)
    identities = {key: name for key, path in files.items() if (name := _identity(path))}
    return Bundle(dataclasses.replace(system, components=components), files, keys, identities, notices)
