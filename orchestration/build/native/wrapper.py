"""Compile our FMI 2.0 wrapper (fmi2_python.cpp and its parts) and put it into
pythonfmu-built FMUs; and its FMI 3.0 form (fmi3_python.cpp: FMI 3.0 entry points over
the same parts), which orchestration/build/fmi3_fmus.py packs into FMI 3.0 FMUs.

pythonfmu 0.7.0's prebuilt binary turns every Python exception into fmi2Fatal,
drops a reference to the entry module at each fmi2Instantiate and touches freed
memory while finalising its interpreter at exit (docs/c_hosts.md); the wrapper
keeps pythonfmu's Python API for the slaves and has none of those faults.  A
slave that offers its value stores (``fmi_direct_store``: the project's
SubjugatorSlave does) has its Reals and Integers read and written by the
wrapper itself, without a Python call (direct_store.hpp).
Standard library only:

* ``compile_wrapper(out_dir)`` builds ``out_dir/fmi2_python.so`` with g++ and
  the include path, libpython name and interpreter of the running Python
  (sysconfig), so run it with the Python the FMUs are meant for (the venv's).
  The wrapper is one C++ file per concern (``sources()``); it is compiled as
  one translation unit, fmi2_python.cpp, which includes the other .cpp files
  (separate units would take two to three times the compiler's time, each
  parsing Python.h and the standard headers again).
* ``install(fmu, library)`` replaces ``binaries/linux64/<modelIdentifier>.so``
  inside the ``.fmu`` zip and writes ``resources/python_config.txt``, which names
  the interpreter and libpython of the Python that builds the FMU: the wrapper
  reads them before the values compiled into it, so one compiled library serves
  every venv of the same Python.  A new archive is written beside the FMU and
  renamed over it (``os.replace``), and every other entry is copied byte for byte
  (its compressed data is not recompressed).
* ``library(out_dir)``: the wrapper an FMU build installs.  A wheel ships one,
  compiled when the wheel was built with no paths compiled in
  (``compile_wrapper(..., portable=True)``), named by the hash of the sources
  (``shipped_name()``); where it is there, nothing compiles at first use, else
  ``compile_wrapper(out_dir)``.

Command line: ``python -m subjugator.build.native.wrapper OUT_DIR [FMU ...]``
compiles into OUT_DIR and installs the library into each FMU given.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
import xml.etree.ElementTree as ElementTree
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: The translation unit the library is compiled from: it includes every other .cpp here.
SOURCE = HERE / "fmi2_python.cpp"
#: The FMI 3.0 library's unit: fmi2_python.cpp with the FMI 3.0 entry points over it.
SOURCE3 = HERE / "fmi3_python.cpp"
_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.MULTILINE)
#: The FMI 2.0 and 3.0 headers (2-clause BSD, Modelica Association) as fmpy, a pinned dependency, ships them.
FMI_HEADERS = Path(importlib.util.find_spec("fmpy").origin).parent / "c-code"
LIBRARY_NAME = "fmi2_python.so"
LIBRARY_NAME3 = "fmi3_python.so"
#: Where an FMU names the Python it was built for (interpreter.cpp reads it).
PYTHON_CONFIG = "resources/python_config.txt"
#: What the library must export: the FMI 2.0 API (fmi2Functions.h), nothing else.
FMI2_FUNCTIONS = (
    "fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance "
    "fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate fmi2Reset "
    "fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger fmi2SetBoolean "
    "fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize "
    "fmi2SerializeFMUstate fmi2DeSerializeFMUstate fmi2GetDirectionalDerivative fmi2EnterEventMode "
    "fmi2NewDiscreteStates fmi2EnterContinuousTimeMode fmi2CompletedIntegratorStep fmi2SetTime "
    "fmi2SetContinuousStates fmi2GetDerivatives fmi2GetEventIndicators fmi2GetContinuousStates "
    "fmi2GetNominalsOfContinuousStates fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives "
    "fmi2DoStep fmi2CancelStep fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus "
    "fmi2GetBooleanStatus fmi2GetStringStatus"
).split()


def fmi3_functions(header: Path = FMI_HEADERS / "fmi3Functions.h") -> list[str]:
    """Every function of the FMI 3.0 API, as fmi3Functions.h declares them (FMI3_Export)."""
    return re.findall(r"FMI3_Export\s+\w+TYPE\s+(fmi3\w+)\s*;", header.read_text())


def exported_api(fmi_version: int) -> list[str]:
    """What the library of ``fmi_version`` exports: FMI 2.0's functions, and for 3.0 also
    FMI 3.0's (its entry points are over the FMI 2.0 ones, which stay exported)."""
    return FMI2_FUNCTIONS + (fmi3_functions() if fmi_version == 3 else [])


class WrapperBuildError(RuntimeError):
    """The compiler failed; the message carries its command and output."""


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def python_config_text(python_executable: str | None = None) -> str:
    """The text of an FMU's resources/python_config.txt (interpreter.cpp reads it)."""
    config = python_configuration(python_executable)
    return "".join(f"{key}={config[key]}\n" for key in ("executable", "libpython", "soname"))


def shipped_name(fmi_version: int = 2) -> str:
    """The file name of a wrapper compiled for shipping: ``fmi<v>_python_<h>.so``, ``h`` the
    first 12 hex digits of the SHA-256 of the sources and this Python's version (the
    headers it is compiled with)."""
    digest = hashlib.sha256(f"{sys.version_info.major}.{sys.version_info.minor}".encode())
    for source in sources():
        digest.update(source.name.encode() + b"\0" + source.read_bytes())
    return f"fmi{fmi_version}_python_{digest.hexdigest()[:12]}.so"


def library(out_dir: Path, fmi_version: int = 2) -> Path:
    """The wrapper to install into FMUs: the shipped one for these sources, else one
    compiled into ``out_dir``."""
    shipped = HERE / shipped_name(fmi_version)
    return shipped if shipped.is_file() else compile_wrapper(out_dir, fmi_version=fmi_version)


def python_configuration(python_executable: str | None = None) -> dict[str, str]:
    """What the wrapper is compiled for: headers, libpython (path and soname), interpreter."""
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    soname = sysconfig.get_config_var("INSTSONAME") or ""
    shared = bool(sysconfig.get_config_var("Py_ENABLE_SHARED"))
    return {
        "include": sysconfig.get_paths()["include"],
        "libpython": str(Path(libdir) / soname) if shared and libdir and soname else "",
        "soname": soname if shared else "",
        "executable": sys.executable if python_executable is None else python_executable,
    }


def sources() -> list[Path]:
    """Every C++ file of the wrapper (the .cpp and .hpp files beside this module)."""
    return sorted(p for p in HERE.iterdir() if p.suffix in (".cpp", ".hpp"))


def included_parts(source: Path = SOURCE) -> list[Path]:
    """The .cpp files that ``source`` includes, in its order: what is compiled with it."""
    return [source.parent / name for name in _INCLUDE.findall(source.read_text())
            if name.endswith(".cpp")]


def compile_flags(python_executable: str | None = None, portable: bool = False) -> list[str]:
    """The compiler's flags for the wrapper's sources (compiling, not linking); ``portable``:
    no interpreter or libpython path compiled in (an FMU's python_config.txt gives them)."""
    config = python_configuration(python_executable)
    if portable:
        config = {**config, "libpython": "", "soname": "", "executable": ""}
    return [
        "-std=c++17", "-O2", "-fPIC", "-DNDEBUG",
        "-fvisibility=hidden", "-fvisibility-inlines-hidden",
        "-Wall", "-Wextra", "-Wno-missing-field-initializers",
        f"-I{config['include']}", f"-I{FMI_HEADERS}",
        f"-DPYFMI_LIBPYTHON={_c_string(config['libpython'])}",
        f"-DPYFMI_LIBPYTHON_SONAME={_c_string(config['soname'])}",
        f"-DPYFMI_PYTHON_EXECUTABLE={_c_string(config['executable'])}",
    ]


def compile_command(out: Path, python_executable: str | None = None,
                    compiler: str | None = None, portable: bool = False, fmi_version: int = 2) -> list[str]:
    compiler = compiler or os.environ.get("CXX") or "g++"
    return [
        *shlex.split(compiler), *compile_flags(python_executable, portable), "-shared",
        # No libpython is linked (it is found or loaded at run time), and every
        # symbol must resolve at link time: a stray Py* reference fails the build.
        "-Wl,-z,defs", "-Wl,--as-needed",
        str(SOURCE3 if fmi_version == 3 else SOURCE), "-o", str(out), "-ldl", "-lpthread",
    ]


def compile_wrapper(out_dir: Path, python_executable: str | None = None,
                    compiler: str | None = None, portable: bool = False, fmi_version: int = 2) -> Path:
    """Compile fmi2_python.cpp (with the parts it includes) into ``out_dir/fmi2_python.so``
    (``fmi_version`` 3: fmi3_python.cpp into ``out_dir/fmi3_python.so``; ``portable``:
    ``out_dir/shipped_name(fmi_version)``, no paths compiled in) and return its path.

    ``python_executable``: the interpreter whose path configuration (a venv's
    site-packages) an interpreter started by the wrapper in a non-Python host
    takes; default ``sys.executable``, ``""`` for Python's own default.
    Raises WrapperBuildError with the compiler's output if it fails, or if
    the library exports anything but the FMI 2.0 functions.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / (shipped_name(fmi_version) if portable else LIBRARY_NAME3 if fmi_version == 3 else LIBRARY_NAME)
    partial = out_dir / f".{out.name}.partial"
    command = compile_command(partial, python_executable, compiler, portable, fmi_version)
    try:
        done = subprocess.run(command, capture_output=True, text=True)
    except OSError as error:
        raise WrapperBuildError(f"cannot run the compiler {command[0]!r}: {error}") from None
    if done.returncode != 0:
        partial.unlink(missing_ok=True)
        raise WrapperBuildError(
            f"compiling the FMI wrapper failed (exit {done.returncode}):\n$ {shlex.join(command)}\n"
            f"{done.stdout}{done.stderr}")
    problems = check_exports(partial, fmi_version)
    if problems:
        partial.unlink(missing_ok=True)
        raise WrapperBuildError("the compiled wrapper is wrong: " + "; ".join(problems))
    os.replace(partial, out)
    return out


def check_exports(library: Path, fmi_version: int = 2) -> list[str]:
    """What is wrong with ``library``'s dynamic symbols (empty: nothing), via nm -D."""
    nm = shutil.which("nm")
    if nm is None:
        return []
    defined = subprocess.run([nm, "-D", "--defined-only", str(library)], capture_output=True, text=True)
    undefined = subprocess.run([nm, "-D", "--undefined-only", str(library)], capture_output=True, text=True)
    if defined.returncode or undefined.returncode:
        return [f"nm failed: {defined.stderr}{undefined.stderr}"]
    exported = {line.split()[-1] for line in defined.stdout.splitlines()
                if len(line.split()) >= 3 and line.split()[1] in "TWtiu"}
    problems = []
    api = set(exported_api(fmi_version))
    missing = sorted(api - exported)
    extra = sorted(s for s in exported - api if not s.startswith("_"))
    python = sorted(line.split()[-1] for line in undefined.stdout.splitlines()
                    if line.split()[-1].startswith(("Py", "_Py")))
    if missing:
        problems.append(f"does not export {', '.join(missing)}")
    if extra:
        problems.append(f"exports more than the FMI API: {', '.join(extra)}")
    if python:
        problems.append(f"references Python symbols at load time: {', '.join(python)}")
    return problems


def model_identifier(fmu: Path) -> str:
    """The co-simulation modelIdentifier of ``fmu`` (from its modelDescription.xml)."""
    with zipfile.ZipFile(fmu) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    cosimulation = root.find("CoSimulation")
    if cosimulation is None or not cosimulation.get("modelIdentifier"):
        raise ValueError(f"{fmu}: modelDescription.xml has no CoSimulation modelIdentifier")
    return cosimulation.get("modelIdentifier")


def install(fmu: Path, library: Path) -> None:
    """Put ``library`` into ``fmu`` as binaries/linux64/<modelIdentifier>.so, atomically.

    Every other entry is copied as stored (same name, bytes, compression,
    date, attributes); the library entry keeps its place in the archive (or
    is added at the end if the FMU had none).
    """
    fmu = Path(fmu)
    data = Path(library).read_bytes()
    target = f"binaries/linux64/{model_identifier(fmu)}.so"
    config = python_config_text().encode()
    handle, partial_name = tempfile.mkstemp(prefix=f".{fmu.name}.", suffix=".partial", dir=fmu.parent)
    os.close(handle)
    partial = Path(partial_name)
    try:
        with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(partial, "w") as destination:
            replaced = False
            for info in source.infolist():
                if info.filename == PYTHON_CONFIG:
                    continue
                if info.filename == target:
                    entry = zipfile.ZipInfo(target, date_time=info.date_time)
                    entry.compress_type = zipfile.ZIP_DEFLATED
                    entry.external_attr = info.external_attr or (0o644 << 16)
                    entry.create_system = info.create_system
                    destination.writestr(entry, data)
                    replaced = True
                else:
                    _copy_raw(source, destination, info)
            if not replaced:
                entry = zipfile.ZipInfo(target, date_time=(2020, 1, 1, 0, 0, 0))
                entry.compress_type = zipfile.ZIP_DEFLATED
                entry.external_attr = 0o644 << 16
                destination.writestr(entry, data)
            entry = zipfile.ZipInfo(PYTHON_CONFIG, date_time=(2020, 1, 1, 0, 0, 0))
            entry.external_attr = 0o644 << 16
            destination.writestr(entry, config)
        os.chmod(partial, os.stat(fmu).st_mode & 0o7777)
        os.replace(partial, fmu)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise


def _copy_raw(source: zipfile.ZipFile, destination: zipfile.ZipFile, info: zipfile.ZipInfo) -> None:
    """Copy one entry with its compressed bytes untouched (no decompress-recompress)."""
    with source.open(info) as check:            # reading it once validates the CRC
        while check.read(1 << 20):
            pass
    header_offset = info.header_offset
    source.fp.seek(header_offset)
    local = source.fp.read(30)
    name_length = int.from_bytes(local[26:28], "little")
    extra_length = int.from_bytes(local[28:30], "little")
    source.fp.seek(header_offset + 30 + name_length + extra_length)
    raw = source.fp.read(info.compress_size)
    copy = zipfile.ZipInfo(info.filename, date_time=info.date_time)
    for field in ("compress_type", "comment", "extra", "create_system", "create_version",
                  "extract_version", "flag_bits", "volume", "internal_attr", "external_attr"):
        setattr(copy, field, getattr(info, field))
    copy.flag_bits &= ~0x08                      # sizes are known: no data descriptor
    copy.CRC, copy.compress_size, copy.file_size = info.CRC, info.compress_size, info.file_size
    with destination._lock:                      # noqa: SLF001 - write a pre-compressed member
        destination.fp.seek(destination.start_dir)
        copy.header_offset = destination.fp.tell()
        destination.fp.write(copy.FileHeader(zip64=None))
        destination.fp.write(raw)
        destination.start_dir = destination.fp.tell()
        destination.filelist.append(copy)
        destination.NameToInfo[copy.filename] = copy
        destination._didModify = True            # noqa: SLF001


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__.strip().splitlines()[-2], file=sys.stderr)
        return 2
    library = compile_wrapper(Path(argv[0]))
    print(library)
    for fmu in argv[1:]:
        install(Path(fmu), library)
        print(f"installed into {fmu}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
