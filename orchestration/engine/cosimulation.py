"""The master algorithm: a system's FMUs under fmpy, in the one stepping loop.

Gauss-Seidel (the default) steps the components one after the other in the
order of the connection graph (.schedule.stepping_order): in Figure 3,
guidance, controller, plant, estimator, with the loop cut at the estimator's
output.  Jacobi steps every component with the outputs of the previous
communication point, as libcosim's fixed-step algorithm does.

The engine knows FMU files, not the project: what it may know beyond the system
file (where the built FMUs are, which role an FMU plays) is an FmuLibrary that
whoever composes the run passes in (subjugator.project_fmus for the project's).
"""
from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree as ET
from typing import Callable, Mapping

from subjugator.errors import CoSimulationError, ReplacementError, SystemFileError

from .checks import RoleSignatures, check_system_fits
from .fmu3_instance import DEFAULT_FMI3, Fmi3Options, Fmu3Instance
from .fmu_instance import FmuInstance
from .manipulators import closest
from .simulation import Simulation
from .units import Unit


@dataclass(frozen=True)
class FmuLibrary:
    """FMUs a run may know beyond its system file: a folder of built ones (``directory``,
    holding ``file_names``) that a system file copied away from its FMU folder falls back
    to, and each role's inputs and outputs (``roles``, asked only when a replacement is
    refused), so that the refusal names the role the FMU looks like.  The default knows
    none: every FMU is where the file says, and a refusal names no role."""

    directory: Path | None = None
    file_names: frozenset[str] = frozenset()
    roles: Callable[[], RoleSignatures] | None = None

    def built(self, path: Path) -> Path | None:
        """The built FMU of the same file name as ``path``, if the library has one."""
        if self.directory is None or path.name not in self.file_names:
            return None
        built = self.directory / path.name
        return built if built.is_file() else None


#: No built FMUs, no roles.
NO_LIBRARY = FmuLibrary()


def component_fmu(system, component, library: FmuLibrary = NO_LIBRARY) -> tuple[Path, bool]:
    """The component's FMU, relative to the system file, and whether it is the library's
    built one instead.  A system file copied away from the checkout (its FMU folder does
    not exist there) that names one of the library's FMUs finds the built one (the caller
    gives the notice); a folder that exists is never second-guessed."""
    path = system.source_path(component)
    if not path.parent.is_dir():
        built = library.built(path)
        if built is not None:
            return built, True
    return path, False


def fmi_version(path: Path) -> str:
    """The fmiVersion attribute of the FMU's modelDescription.xml ("2.0", "3.0"), read
    from the root element alone."""
    with zipfile.ZipFile(path) as archive, archive.open("modelDescription.xml") as description:
        for _, element in ET.iterparse(description, events=("start",)):
            return element.get("fmiVersion", "")
    return ""


class CoSimulation(Simulation):
    """A system of FMUs, FMI 2.0 and 3.0 alike; ``replacements`` maps a component to another
    FMU file, ``library`` is what the run may know of FMUs beyond the system file
    (FmuLibrary), ``fmi3`` how the FMI 3.0 FMUs run (event mode, early return)."""

    def __init__(self, system, *, replacements: Mapping[str, Path] | None = None,
                 library: FmuLibrary = NO_LIBRARY, fmi3: Fmi3Options = DEFAULT_FMI3, **options) -> None:
        super().__init__(system, **options)
        self.replacements = {name: Path(path) for name, path in (replacements or {}).items()}
        self.library = library
        self.fmi3 = fmi3

    def _load_units(self) -> dict[str, Unit]:
        components = [c.name for c in self.system.components]
        for name in self.replacements:
            if name not in components:
                close = closest(name, components)
                raise ReplacementError(f"replacement {name}: no component of the system has that name; "
                                       + (f"closest: {', '.join(close)}; " if close else "")
                                       + f"components are {', '.join(components)}")
        units: dict[str, Unit] = {}
        self._fallbacks: list[str] = []
        try:
            for component in self.system.components:
                units[component.name] = self._load(component.name, self.replacements.get(component.name)
                                                   or self._source(component))
            check_system_fits(self.system, {name: unit.variables for name, unit in units.items()},
                              self._replaced(), self.library.roles)
            if self._fallbacks:
                self.notices.append(f"the FMUs of {', '.join(self._fallbacks)} are not where the system file "
                                    f"says (relative to it); using the project's built ones in "
                                    f"{self.library.directory}")
        except Exception:
            for unit in units.values():
                unit.release()
            raise
        return units

    def _replaced(self) -> frozenset[str]:
        return frozenset(self.replacements)

    def _source(self, component) -> Path:
        path, fell_back = component_fmu(self.system, component, self.library)
        if fell_back:
            self._fallbacks.append(component.name)
        return path

    def _load(self, name: str, path: Path) -> FmuInstance:
        refused = ReplacementError if name in self.replacements else SystemFileError
        if not Path(path).is_file():
            raise refused(f"component {name!r}: FMU {path} does not exist")
        try:
            if fmi_version(Path(path)).startswith("3."):
                return Fmu3Instance(name, Path(path), self.fmi3)
            return FmuInstance(name, Path(path))
        except CoSimulationError as error:
            raise refused(f"component {name!r}: {error.fmu_messages[0]}") from None
        except Exception as error:    # not a zip, no or bad modelDescription.xml
            text = " ".join(str(error).split()) or type(error).__name__
            raise refused(f"component {name!r}: {path} is not a usable FMU ({text})") from None
