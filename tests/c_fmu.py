"""Build the C programs of tests/c/ with the system's C compiler.

Three things are built here, all against the FMI 2.0 headers that fmpy ships
(fmpy/c-code/): the C host fmu_host, the scriptable C host fmi_script (one FMI
call per command, every status printed, exit() at the end), and the C
controller FMU SubjugatorCPD (a shared library zipped with its hand-written
modelDescription.xml).  docs/c_hosts.md gives the same commands for use
outside the tests.
"""
from __future__ import annotations

import os
import subprocess
import sysconfig
import zipfile
from pathlib import Path

import fmpy

C_SOURCES = Path(__file__).resolve().parent / "c"
HOST_SOURCE = C_SOURCES / "fmu_host.c"
SCRIPT_HOST_SOURCE = C_SOURCES / "fmi_script.c"
PD_SOURCES = C_SOURCES / "pd_controller_fmu"
PD_IDENTIFIER = "SubjugatorCPD"
#: fmpy's copy of the FMI 2.0 (and 1.0, 3.0) standard headers.
FMI_HEADERS = Path(fmpy.__file__).resolve().parent / "c-code"


def compiler() -> str:
    """The system's C compiler: $CC if set, else ``cc``."""
    return os.environ.get("CC", "cc")


def _compile(arguments: list[str]) -> None:
    done = subprocess.run([compiler(), *arguments], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{compiler()} {' '.join(arguments)} failed:\n{done.stderr}")


def build_host(destination: Path) -> Path:
    """Compile tests/c/fmu_host.c into ``destination``/fmu_host."""
    destination.mkdir(parents=True, exist_ok=True)
    executable = destination / "fmu_host"
    _compile(["-std=c99", "-O2", "-Wall", "-Wextra", f"-I{FMI_HEADERS}",
              str(HOST_SOURCE), "-o", str(executable), "-ldl"])
    return executable


def build_script_host(destination: Path) -> Path:
    """Compile tests/c/fmi_script.c into ``destination``/fmi_script."""
    destination.mkdir(parents=True, exist_ok=True)
    executable = destination / "fmi_script"
    _compile(["-std=c99", "-O2", "-Wall", "-Wextra", f"-I{FMI_HEADERS}",
              str(SCRIPT_HOST_SOURCE), "-o", str(executable), "-ldl"])
    return executable


def build_pd_fmu(destination: Path) -> Path:
    """Compile the C PD controller and zip it as ``destination``/SubjugatorCPD.fmu.

    The archive holds modelDescription.xml, binaries/linux64/SubjugatorCPD.so
    and the C source under sources/ (FMI 2.0, section 2.1).
    """
    destination.mkdir(parents=True, exist_ok=True)
    library = destination / f"{PD_IDENTIFIER}.so"
    _compile(["-std=c99", "-O2", "-Wall", "-Wextra", "-shared", "-fPIC",
              "-fvisibility=hidden", f"-I{FMI_HEADERS}", str(PD_SOURCES / "pd_controller.c"),
              "-o", str(library), "-lm"])
    fmu = destination / f"{PD_IDENTIFIER}.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.write(PD_SOURCES / "modelDescription.xml", "modelDescription.xml")
        archive.write(library, f"binaries/linux64/{PD_IDENTIFIER}.so")
        archive.write(PD_SOURCES / "pd_controller.c", "sources/pd_controller.c")
    return fmu


def libpython() -> Path:
    """The shared libpython of the interpreter running the tests (the venv's base).

    pythonfmu 0.7.0's own binary leaves every Py* symbol undefined, expecting
    the host to provide them (a C host had to preload this file); our wrapper
    loads it itself.  The tests still preload it to show that the old recipe
    does no harm, and to run pythonfmu's binary for comparison.
    """
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        raise RuntimeError("this Python is built without --enable-shared: there is no "
                           "libpython shared library for a C host to preload")
    return Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")


def site_packages() -> Path:
    """The venv's site-packages, where numpy (pinned) lives: where the interpreter our
    wrapper starts in a C host finds it, with no PYTHONPATH."""
    return Path(sysconfig.get_paths()["purelib"])
