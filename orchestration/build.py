"""Build the FMUs with pythonfmu, each self-contained and with unique module names.

pythonfmu imports every FMU's script into one shared interpreter by module
name, so two FMUs whose modules share a name collide in one process.  Each
FMU here therefore carries its own copy of the vehicle model inside a
package named after the FMU (``subjugatorplant_fmu.common.vehicle`` and
``subjugatorekf_fmu.common.vehicle`` are different modules), and the script
pythonfmu loads is a one-line shim that imports the model class from it.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from pythonfmu.builder import FmuBuilder

REPO = Path(__file__).resolve().parent.parent
SOURCES = REPO / "fmus"
DEFAULT_DESTINATION = REPO / "build" / "fmus"


@dataclass(frozen=True)
class FmuSource:
    """Where one FMU's model class lives in ``fmus/``."""

    model_identifier: str
    role: str                  # sub-package of fmus/: plant, controller, estimator, guidance
    modules: tuple[str, ...]   # its modules that the FMU needs; the first holds the class
    class_name: str

    @property
    def package(self) -> str:
        return f"{self.model_identifier.lower()}_fmu"


FMU_SOURCES = (
    FmuSource("SubjugatorGuidance", "guidance", ("circle",), "SubjugatorGuidance"),
    FmuSource("SubjugatorSMC", "controller", ("smc", "sliding_mode"), "SubjugatorSMC"),
    FmuSource("SubjugatorPD", "controller", ("pd", "sliding_mode"), "SubjugatorPD"),
    FmuSource("SubjugatorHILProxy", "controller", ("hil_proxy",), "SubjugatorHILProxy"),
    FmuSource("SubjugatorPlant", "plant", ("plant",), "SubjugatorPlant"),
    FmuSource("SubjugatorEKF", "estimator", ("ekf", "kalman"), "SubjugatorEKF"),
)


def _copy_package(source: Path, destination: Path, only: set[str] | None = None) -> None:
    destination.mkdir(parents=True)
    for path in source.iterdir():
        if path.suffix == ".py" and (only is None or path.name in only):
            shutil.copy2(path, destination / path.name)


def build_fmu(spec: FmuSource, destination: Path = DEFAULT_DESTINATION) -> Path:
    """Stage ``spec``'s sources under a unique package and let pythonfmu zip them."""
    destination.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"{spec.package}_") as staging_dir:
        staging = Path(staging_dir)
        package = staging / spec.package
        _copy_package(SOURCES, package, only={"__init__.py"})
        _copy_package(SOURCES / "common", package / "common")
        _copy_package(SOURCES / spec.role, package / spec.role,
                      only={"__init__.py", *(f"{m}.py" for m in spec.modules)})
        shim = staging / f"{spec.model_identifier}.py"
        shim.write_text(
            f'"""pythonfmu entry point of {spec.model_identifier}; the model is in {spec.package}/."""\n'
            f"from {spec.package}.{spec.role}.{spec.modules[0]} import {spec.class_name}  # noqa: F401\n")
        # Zip beside the target, then rename: a reader never sees a half-written FMU.
        target = destination / f"{spec.model_identifier}.fmu"
        partial = staging / target.name
        FmuBuilder.build_FMU(shim, dest=partial, project_files=[package])
        shutil.move(partial, destination / f".{target.name}.partial")
        os.replace(destination / f".{target.name}.partial", target)
        return target


def build_all(destination: Path = DEFAULT_DESTINATION,
              sources: tuple[FmuSource, ...] = FMU_SOURCES) -> list[Path]:
    return [build_fmu(spec, destination) for spec in sources]
