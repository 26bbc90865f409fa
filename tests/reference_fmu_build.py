"""Build the Modelica Reference-FMUs (tests/reference_fmus/source/) with CMake, as FMI 2.0
and as FMI 3.0 co-simulation (and model-exchange) FMUs, cached under build/.

They are the fixtures by which our master is checked against fmpy's own simulate_fmu:
hand-written C FMUs of the standard's authors, every variable type, events, early return.
A build is kept in build/reference_fmus/fmi<N>/ with the hash of the sources and flags it was
built from; it is redone when either changes.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

TESTS = Path(__file__).resolve().parent
SOURCE = TESTS / "reference_fmus" / "source"
#: Beside the checkout's build/fmus/ (the tests run from a checkout).
BUILD = TESTS.parent / "build" / "reference_fmus"
#: gcc 12 at -O2 flags the upstream Resource model's strncpy (bound equal to the buffer) and
#: the upstream CMakeLists turns warnings into errors; the warning stays shown.
C_FLAGS = "-Wno-error=stringop-truncation"
CONFIGURATION = "Release"


def source_hash() -> str:
    """The hash of every source file's path and content, and of the build flags."""
    digest = hashlib.sha256(f"{C_FLAGS}|{CONFIGURATION}".encode())
    for path in sorted(p for p in SOURCE.rglob("*") if p.is_file()):
        digest.update(str(path.relative_to(SOURCE)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def build_reference_fmus(fmi_version: int) -> Path:
    """The folder of the Reference-FMUs built for FMI ``fmi_version`` (2 or 3), built if needed."""
    if fmi_version not in (2, 3):
        raise ValueError(f"the Reference-FMUs build as FMI 2 or 3, not {fmi_version!r}")
    cmake = shutil.which("cmake")
    if cmake is None:
        raise RuntimeError("cmake is not on PATH: the Reference-FMUs are built with CMake (apt-get install cmake)")
    work = BUILD / f"fmi{fmi_version}"
    stamp = work / "source-hash"
    fmus = work / "fmus"
    wanted = source_hash()
    if stamp.is_file() and stamp.read_text() == wanted and any(fmus.glob("*.fmu")):
        return fmus
    shutil.rmtree(work, ignore_errors=True)
    for command in ([cmake, "-S", str(SOURCE), "-B", str(work), f"-DFMI_VERSION={fmi_version}",
                     f"-DCMAKE_BUILD_TYPE={CONFIGURATION}", f"-DCMAKE_C_FLAGS={C_FLAGS}"],
                    [cmake, "--build", str(work), "--parallel", "2"]):
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(command)} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    stamp.write_text(wanted)
    return fmus


#: An FMU of our own on the Reference-FMUs' framework: a sample-and-hold with a periodic
#: input clock (tests/c/clocked_sampler/), which no Reference-FMU has in co-simulation.
SAMPLER = TESTS / "c" / "clocked_sampler"


def build_clocked_sampler(destination: Path) -> Path:
    """Compile the clocked sampler with the framework's fmi3Functions.c and cosimulation.c
    and zip it as ``destination``/ClockedSampler.fmu."""
    destination.mkdir(parents=True, exist_ok=True)
    library = destination / "ClockedSampler.so"
    command = [os.environ.get("CC", "cc"), "-O2", "-Wall", "-Wextra", "-shared", "-fPIC",
               "-Werror", "-fvisibility=hidden", "-DFMI_VERSION=3", "-DDISABLE_PREFIX", f"-I{SOURCE / 'include'}",
               f"-I{SAMPLER}", str(SAMPLER / "model.c"), str(SOURCE / "src" / "fmi3Functions.c"),
               str(SOURCE / "src" / "cosimulation.c"), "-o", str(library), "-lm"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{done.stderr}")
    fmu = destination / "ClockedSampler.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.write(SAMPLER / "modelDescription.xml", "modelDescription.xml")
        archive.write(library, "binaries/x86_64-linux/ClockedSampler.so")
        for source in ("config.h", "model.c"):
            archive.write(SAMPLER / source, f"sources/{source}")
    return fmu
