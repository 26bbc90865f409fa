"""What a folder of FMUs was built with, kept beside them (``.build-record.json``): compiled
kernels or Python ones, and why Python.  An FMU built with Python kernels computes the same
results, slower; the record lets every run say so while it lasts (first_use) and
`subjugator doctor` report it, instead of a fallback that nobody sees."""
from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

RECORD_NAME = ".build-record.json"
COMPILED, PYTHON = "compiled", "python"


@dataclass(frozen=True)
class BuildRecord:
    kernels: str                  # COMPILED or PYTHON
    reason: str | None = None     # why Python: the compile's last error line, or the request
    requested: bool = False       # Python kernels were asked for (--no-compile, SUBJUGATOR_KERNELS=python)
    timed_out: bool = False       # the compile was stopped at its timeout
    fmus: tuple[str, ...] = ()
    interpreter: str = ""         # the Python that built them (its compiled kernels' suffix)
    built_at: str = ""

    @property
    def python_kernels(self) -> bool:
        return self.kernels == PYTHON


def record_path(directory: Path) -> Path:
    return Path(directory) / RECORD_NAME


def write_record(directory: Path, kernels: str, fmus: list[Path], *, reason: str | None = None,
                 requested: bool = False, timed_out: bool = False) -> BuildRecord:
    from subjugator.fmus.common import compiled
    record = BuildRecord(kernels, reason, requested, timed_out, tuple(sorted(p.name for p in fmus)),
                         f"{sys.executable} ({compiled.EXT_SUFFIX})", time.strftime("%Y-%m-%d %H:%M:%S %z"))
    path = record_path(directory)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(asdict(record), indent=2) + "\n", encoding="utf-8")
    partial.replace(path)
    return record


def read_record(directory: Path) -> BuildRecord | None:
    """The folder's record; None if it has none (built before records were kept, or by hand)
    or it cannot be read."""
    try:
        data = json.loads(record_path(directory).read_text(encoding="utf-8"))
        data["fmus"] = tuple(data.get("fmus", ()))
        return BuildRecord(**data)
    except (OSError, ValueError, TypeError):
        return None
