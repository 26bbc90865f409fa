"""The Python-kernel fallback of an installed toolkit is never silent and never permanent:
when the kernels do not compile at first use, the FMUs are built with Python kernels and
that is recorded; every run warns in one line while it is so and tries the compile
again; once the kernels compile, the FMUs are rebuilt with them.  `subjugator doctor`
says which kernels are compiled for this interpreter, which are not and why (the last
line of the compile log), and the FMUs' build state.

An installed toolkit is stood in for by first_use with its folders in tmp_path (as the
toolkit installed from a wheel has them in the user's data folder), and Pythran by a
stand-in compiler that fails as a machine without a C++ compiler does."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from helpers import subjugator

from subjugator.build.kernels import find_kernels
from subjugator.catalog import FMU_SOURCES
from subjugator.paths import REPO

STAND_IN = '''import sys
from pathlib import Path
with open(sys.argv[1], "a") as calls:
    calls.write(" ".join(sys.argv[2:]) + "\\n")
print("compiling (stand-in)")
print("error: no C++ compiler found (stand-in for pythran)", file=sys.stderr)
raise SystemExit(1)
'''

#: One process of the installed toolkit: ensure_built (what every run calls first), then
#: the doctor's report, with the folders in ``root`` and, for "fail", the stand-in Pythran
#: and a twin suffix no kernel has been compiled for (so every kernel must be compiled).
DRIVER = '''import json, sys
from pathlib import Path
root, phase = Path(sys.argv[1]), sys.argv[2]
import subjugator.fmus.common.compiled as compiled
from subjugator.build import first_use, kernels, doctor
if phase == "fail":
    compiled.EXT_SUFFIX = ".stand-in-interpreter.so"
    kernels.PYTHRAN_COMMAND = (sys.executable, str(root / "stand_in.py"), str(root / "calls.txt"))
kernels.COMPILE_LOG_DIRECTORY = root / "logs"
first_use.IN_CHECKOUT = False
first_use.FMU_DIRECTORY = root / "fmus"
first_use.SYSTEMS_DIRECTORY = root / "systems"
first_use.ensure_built()
lines, ok = doctor.report(root / "fmus", root / "logs")
print(json.dumps({"lines": lines, "ok": ok}))
'''


def _installed(root: Path, phase: str) -> tuple[subprocess.CompletedProcess, dict]:
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    environment.pop("SUBJUGATOR_KERNELS", None)
    done = subprocess.run([sys.executable, str(root / "driver.py"), str(root), phase], cwd=root,
                          env=environment, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done, json.loads(done.stdout.splitlines()[-1])


def _calls(root: Path) -> int:
    path = root / "calls.txt"
    return len(path.read_text().splitlines()) if path.exists() else 0


def _fmu_times(root: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in (root / "fmus").glob("*.fmu")}


def test_the_fallback_warns_on_every_run_retries_and_ends_when_the_kernels_compile(tmp_path: Path) -> None:
    (tmp_path / "stand_in.py").write_text(STAND_IN)
    (tmp_path / "driver.py").write_text(DRIVER)
    kernel_names = [k.name() for k in find_kernels()]

    first, report = _installed(tmp_path, "fail")
    assert _calls(tmp_path) == len(kernel_names)                  # every kernel was tried
    assert sorted(_fmu_times(tmp_path)) == sorted(s.file_name for s in FMU_SOURCES)
    warned = [line for line in first.stderr.splitlines() if "Python kernels" in line]
    assert len(warned) == 1 and "subjugator build" in warned[0], first.stderr
    assert not report["ok"]
    for name in kernel_names:
        assert any(line.strip() == f"{name}: not compiled: error: no C++ compiler found (stand-in for pythran) "
                                   f"(log: {tmp_path / 'logs' / name}.log)" for line in report["lines"]), report
    fmu_line = next(line for line in report["lines"] if line.startswith("FMUs in "))
    assert "Python kernels" in fmu_line and "no C++ compiler found" in fmu_line, fmu_line
    built = _fmu_times(tmp_path)

    second, _ = _installed(tmp_path, "fail")                      # the next run tries again
    assert _calls(tmp_path) == 2 * len(kernel_names)
    warned = [line for line in second.stderr.splitlines() if "Python kernels" in line]
    assert len(warned) == 1 and "first use" not in second.stderr, second.stderr
    assert _fmu_times(tmp_path) == built                          # nothing rebuilt while it fails

    third, report = _installed(tmp_path, "pass")                  # the kernels compile now
    assert "Python kernels" not in third.stderr and report["ok"], (third.stderr, report)
    assert all(f"{name}: compiled" in " ".join(report["lines"]) for name in kernel_names)
    assert all(_fmu_times(tmp_path)[name] > built[name] for name in built)   # rebuilt with them
    fmu_line = next(line for line in report["lines"] if line.startswith("FMUs in "))
    assert "compiled kernels" in fmu_line, fmu_line

    fourth, _ = _installed(tmp_path, "pass")                      # and left alone from then on
    assert fourth.stderr == "" and _fmu_times(tmp_path) != built


def test_doctor_reports_the_checkouts_kernels_fmus_and_versions() -> None:
    done = subjugator("doctor")
    lines = done.stdout.splitlines()
    assert done.returncode == 0, done.stdout + done.stderr
    for kernel in find_kernels():
        assert any(line.strip().startswith(f"{kernel.name()}: compiled ({kernel.twin.name})") for line in lines), lines
    assert any(line.startswith("FMUs in ") for line in lines)
    assert any(line.startswith("versions: ") and "fmpy 0.3.32" in line and "pythonfmu 0.7.0" in line
               for line in lines), lines
