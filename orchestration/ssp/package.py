"""A system file and its FMUs as one .ssp archive (``subjugator ssp-package``), and
reading a system from either form (``open_system``).

An .ssp (SSP 1.0, section 7) is a zip with SystemStructure.ssd at its root
and the FMUs under resources/.  It is what another tool (libcosim, a
commercial SSP importer) needs to run the system without this repository:
the .ssd in systems/ refers to ../build/fmus/*.fmu, which exists only in a
built checkout.  The packaged .ssd is the same system, written by the same
write_ssd, with its sources rewritten to resources/<file>.fmu.
"""
from __future__ import annotations

import dataclasses
import tempfile
import zipfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from subjugator.errors import SystemFileError
from subjugator.ssp import SystemStructure, read_ssd, write_ssd

SSD_NAME = "SystemStructure.ssd"
RESOURCES = "resources"


def package_system(system: SystemStructure) -> tuple[SystemStructure, dict[str, Path]]:
    """The system with sources inside the package, and archive name -> FMU file."""
    files: dict[str, Path] = {}
    components = []
    for component in system.components:
        fmu = system.source_path(component)
        if not fmu.is_file():
            raise SystemFileError(f"component {component.name!r}: FMU {fmu} does not exist "
                                  f"(run `subjugator build` first)")
        name = f"{RESOURCES}/{fmu.name}"
        if files.get(name, fmu) != fmu:
            raise SystemFileError(f"two different FMUs are both named {fmu.name}: {files[name]} and {fmu}")
        files[name] = fmu
        components.append(dataclasses.replace(component, source=name))
    return dataclasses.replace(system, components=components), files


def write_ssp_package(ssd: Path | str, destination: Path | str) -> Path:
    """Write ``destination`` (.ssp) from the system file ``ssd`` and the FMUs it names."""
    destination = Path(destination)
    if destination.suffix != ".ssp":
        raise SystemFileError(f"{destination}: an SSP package must end in .ssp")
    packaged, files = package_system(read_ssd(ssd))
    destination.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as directory:
        structure = Path(directory) / SSD_NAME
        write_ssd(packaged, structure)
        with zipfile.ZipFile(destination, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.write(structure, SSD_NAME)
            for name, fmu in files.items():
                archive.write(fmu, name)
    return destination


@contextmanager
def open_system(path: Path | str) -> Iterator[SystemStructure]:
    """The system of an .ssd file, or of an .ssp package unpacked for as long as the
    context lasts (its FMUs under resources/, found relative to its SystemStructure.ssd)."""
    path = Path(path)
    if path.suffix.lower() != ".ssp":
        yield read_ssd(path)
        return
    with tempfile.TemporaryDirectory(prefix="subjugator_ssp_") as directory:
        try:
            with zipfile.ZipFile(path) as archive:
                archive.extractall(directory)
        except (zipfile.BadZipFile, OSError) as error:
            raise SystemFileError(f"{path}: not a readable SSP package ({error})") from None
        structure = Path(directory) / SSD_NAME
        if not structure.is_file():
            raise SystemFileError(f"{path}: an SSP package needs {SSD_NAME} at its root")
        yield read_ssd(structure)
