"""FMI 3.0 co-simulation FMUs of our blocks, made from their FMI 2.0 FMUs.

An FMI 3.0 FMU here holds what the FMI 2.0 one holds (the slave's Python package, its
compiled kernels, the byte code, the shim under resources/), with two things changed:

* modelDescription.xml is the FMI 3.0 description that fmus/common/fmi3_model_description.py
  makes from the FMI 2.0 one, which the model classes generate: one source for both;
* the binary is the wrapper's FMI 3.0 form (orchestration/build/native/fmi3_python.cpp), at
  binaries/x86_64-linux/<modelIdentifier>.so, FMI 3.0's platform tuple.

The same Python slave answers both, through the same wrapper code, so an FMI 3.0 run
computes what the FMI 2.0 run computes, bit for bit.
"""
from __future__ import annotations

import os
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from subjugator.fmus.common.fmi3_model_description import fmi3_model_description
from subjugator.build.native import wrapper as native_wrapper

#: FMI 3.0's platform tuple of this machine's binaries (FMI 3.0, section 2.5.1.1).
PLATFORM = "x86_64-linux"


def fmi3_fmu(fmi2_fmu: Path, destination: Path, library: Path) -> Path:
    """``destination``/<same file name>: the FMI 3.0 FMU of the FMI 2.0 ``fmi2_fmu``, its
    binary ``library`` (the wrapper compiled with fmi_version=3)."""
    destination.mkdir(parents=True, exist_ok=True)
    target = destination / Path(fmi2_fmu).name
    partial = destination / f".{target.name}.partial"
    with zipfile.ZipFile(fmi2_fmu) as source:
        fmi2 = ET.fromstring(source.read("modelDescription.xml"))
        identifier = fmi2.find("CoSimulation").get("modelIdentifier")
        description = ET.tostring(fmi3_model_description(fmi2), encoding="unicode")
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("modelDescription.xml", '<?xml version="1.0" encoding="UTF-8"?>\n' + description)
            archive.write(library, f"binaries/{PLATFORM}/{identifier}.so")
            for entry in source.infolist():
                if entry.filename == "modelDescription.xml" or entry.filename.startswith("binaries/"):
                    continue
                archive.writestr(entry, source.read(entry))
    os.replace(partial, target)
    return target


def build_fmi3(fmi2_fmus: list[Path], destination: Path, wrapper_directory: Path) -> list[Path]:
    """The FMI 3.0 FMU of each of ``fmi2_fmus`` in ``destination``, the wrapper compiled once."""
    library = native_wrapper.library(wrapper_directory, fmi_version=3)
    return [fmi3_fmu(path, destination, library) for path in fmi2_fmus]
