"""Ecos, the co-simulation engine of the ``ecospy`` package: its command line on the
project's .ssp, its CSV read as a RunResult, and the set-up it needs on Linux.

The wheel ships its binaries (``ecos``, ``proxyfmu``, ``libecosc.so``) without their
exec bits, and ``libecosc.so`` links against ``libtbb.so.12``, which the wheel does not
ship (Debian's ``libtbb12``).  ``python -m subjugator.external.ecos`` (run by the
Makefile's set-up) provides both: the package is found without importing it, since
the import itself loads ``libecosc.so``.
"""
from __future__ import annotations

import ctypes
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from subjugator.engine.result import RunResult
from subjugator.ssp.model import PARAMETER_SET_NAME

#: The wheel's executables, in its ``binaries`` folder.
EXECUTABLES = ("ecos", "proxyfmu")
#: The shared library Ecos's binaries need beside the wheel, and Debian's package of it.
TBB_LIBRARY, TBB_PACKAGE = "libtbb.so.12", "libtbb12"
#: Longest an Ecos run may take (s).
TIMEOUT_S = 900


def binaries_directory() -> Path | None:
    """The installed ecospy's ``binaries`` folder, or None without ecospy."""
    spec = importlib.util.find_spec("ecospy")
    if spec is None or not spec.origin:
        return None
    folder = Path(spec.origin).parent / "binaries"
    return folder if folder.is_dir() else None


def make_executable(folder: Path) -> list[Path]:
    """Set the exec bits of the wheel's executables; the ones found."""
    found = [folder / name for name in EXECUTABLES if (folder / name).is_file()]
    for path in found:
        mode = path.stat().st_mode
        if mode & 0o111 != 0o111:
            path.chmod(mode | 0o111)
    return found


def tbb_missing() -> bool:
    """Whether the dynamic loader cannot find libtbb.so.12."""
    try:
        ctypes.CDLL(TBB_LIBRARY)
    except OSError:
        return True
    return False


def install_tbb() -> None:
    """``apt-get install libtbb12`` (after ``apt-get update`` if the package lists are
    stale); a failure raises RuntimeError with one line saying what to do."""
    apt = shutil.which("apt-get")
    if apt is None or os.geteuid() != 0:
        raise RuntimeError(f"Ecos needs {TBB_LIBRARY}: install {TBB_PACKAGE} as root "
                           f"(apt-get install {TBB_PACKAGE} on Debian or Ubuntu)")
    install = [apt, "install", "-y", "-q", TBB_PACKAGE]
    if subprocess.run(install, capture_output=True).returncode:
        subprocess.run([apt, "update", "-q"], capture_output=True)
        done = subprocess.run(install, capture_output=True, text=True)
        if done.returncode:
            raise RuntimeError(f"apt-get install {TBB_PACKAGE} failed: {done.stderr.strip()[-300:]}")


def set_up() -> list[str]:
    """Everything Ecos needs that pip does not install; what was done, one line each."""
    folder = binaries_directory()
    if folder is None:
        return ["ecospy is not installed: nothing to set up"]
    done = [f"executable: {', '.join(p.name for p in make_executable(folder))} in {folder}"]
    if tbb_missing():
        install_tbb()
        done.append(f"installed {TBB_PACKAGE}")
    return done


def ecos_executable() -> Path | None:
    """ecospy's bundled ``ecos`` command line (made executable), or one on PATH."""
    folder = binaries_directory()
    if folder is not None and (folder / "ecos").is_file():
        make_executable(folder)
        return folder / "ecos"
    found = shutil.which("ecos")
    return Path(found) if found else None


def read_ecos_csv(path: Path) -> RunResult:
    """Ecos's CSV (``iterations, time, plant::x[REAL], ..., guidance::mission[STR]``) with
    our column names ("plant.x"), its numbers only (the iteration counter dropped).

    Ecos writes a String variable unquoted, so a mission's JSON spreads over as many
    fields as it has commas: with one String column, the fields a row has beyond the
    header's are that column's; with more, a row cannot be read and is refused."""
    with open(path, encoding="utf-8") as handle:
        header = [h.strip() for h in handle.readline().split(",") if h.strip()]   # a row may end in a comma
        lines = [line.rstrip("\n").rstrip().rstrip(",") for line in handle if line.strip()]
    strings = [i for i, h in enumerate(header) if h.endswith("[STR]")]
    rows = []
    for line in lines:
        fields = line.split(",")
        extra = len(fields) - len(header)
        if extra:
            if len(strings) != 1 or extra < 0:
                raise ValueError(f"{path}: a row of {len(fields)} fields under {len(header)} columns "
                                 f"({len(strings)} of them Strings) cannot be read")
            fields = fields[:strings[0] + 1] + fields[strings[0] + 1 + extra:]
        rows.append(fields)
    names = [h.split("[")[0].replace("::", ".") for h in header]
    keep = [i for i, name in enumerate(names) if name != "iterations" and i not in strings]
    data = np.array([[float(row[i]) for i in keep] for row in rows]).reshape(-1, len(keep))
    return RunResult([names[i] for i in keep], data, [], 0.0, max(len(data) - 1, 0))


def run_ecos(ssp: Path, out: Path, stop_time: float, step: float) -> RunResult:
    """``ecos simulate`` of the package with its parameter set, in ``out``."""
    executable = ecos_executable()
    if executable is None:
        raise RuntimeError("Ecos is not installed (pip install ecospy)")
    out.mkdir(parents=True, exist_ok=True)
    command = [str(executable), "simulate", "--path", str(ssp), "--stopTime", repr(stop_time),
               "--stepSize", repr(step), "--noParallel", "--parameterSet", PARAMETER_SET_NAME]
    # Ecos unpacks the package into $TMPDIR/ecos_ssp_<uuid> and leaves it there: a
    # temporary directory of our own, removed after the run, takes it.
    with tempfile.TemporaryDirectory(prefix="subjugator_ecos_") as scratch:
        done = subprocess.run(command, cwd=out, capture_output=True, text=True, timeout=TIMEOUT_S,
                              env={**os.environ, "TMPDIR": scratch})
    (out / "ecos.log").write_text(done.stdout + done.stderr, encoding="utf-8")
    if done.returncode:
        raise RuntimeError(f"ecos exited with {done.returncode}: {(done.stderr or done.stdout).strip()[-400:]}")
    return read_ecos_csv(out / f"{ssp.stem}.csv")


def main() -> int:
    try:
        for line in set_up():
            print(f"ecos set-up: {line}")
    except RuntimeError as error:
        print(f"ecos set-up: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
