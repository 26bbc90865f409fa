"""The catalogue of the project's FMUs: where each model class lives, which FMU
plays each role of Figure 3 by default, and the short names (aliases) every
command accepts in place of an FMU path."""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from .errors import ReplacementError
from .paths import FMU_DIRECTORY


@dataclass(frozen=True)
class FmuSource:
    """Where one FMU's model class lives in ``fmus/``."""

    model_identifier: str
    role: str                  # sub-package of fmus/: plant, controller, estimator, guidance, sensor
    modules: tuple[str, ...]   # its modules that the FMU needs; the first holds the class
    class_name: str
    aliases: tuple[str, ...] = ()

    @property
    def package(self) -> str:
        """The FMU's own top-level package: unique, so FMUs never share a module name."""
        return f"{self.model_identifier.lower()}_fmu"

    @property
    def module(self) -> str:
        """The module of the model class, as imported from the checkout."""
        return f"subjugator.fmus.{self.role}.{self.modules[0]}"

    @property
    def file_name(self) -> str:
        return f"{self.model_identifier}.fmu"


FMU_SOURCES: tuple[FmuSource, ...] = (
    FmuSource("SubjugatorGuidance", "guidance", ("circle_fmu", "circle_path"), "SubjugatorGuidance", ("circle",)),
    FmuSource("SubjugatorMission", "guidance", ("mission_fmu", "mission"), "SubjugatorMission", ("mission",)),
    FmuSource("SubjugatorLOS", "guidance", ("los_fmu", "los"), "SubjugatorLOS", ("los",)),
    FmuSource("SubjugatorSMC", "controller", ("smc_fmu", "sliding_mode"), "SubjugatorSMC", ("smc",)),
    FmuSource("SubjugatorPD", "controller", ("pd_fmu", "pd_law"), "SubjugatorPD", ("pd",)),
    FmuSource("SubjugatorFLPD", "controller", ("flpd_fmu", "flpd_law"), "SubjugatorFLPD", ("flpd",)),
    FmuSource("SubjugatorHILProxy", "controller", ("hil_proxy_fmu",), "SubjugatorHILProxy", ("hil",)),
    FmuSource("SubjugatorROS2Proxy", "controller", ("ros2_proxy_fmu",), "SubjugatorROS2Proxy", ("ros2",)),
    FmuSource("SubjugatorPlant", "plant", ("plant_fmu",), "SubjugatorPlant", ("plant",)),
    FmuSource("SubjugatorThrusterFault", "plant", ("fault_fmu", "thruster_fault"), "SubjugatorThrusterFault",
              ("faults",)),
    FmuSource("SubjugatorEKF", "estimator", ("ekf_fmu", "kalman"), "SubjugatorEKF", ("ekf",)),
    FmuSource("SubjugatorThrusterMonitor", "estimator", ("thruster_monitor_fmu", "thruster_monitor"),
              "SubjugatorThrusterMonitor", ("monitor",)),
    FmuSource("SubjugatorAdaptiveEKF", "estimator", ("adaptive_ekf_fmu", "adaptive_kalman"),
              "SubjugatorAdaptiveEKF", ("adaptive",)),
    FmuSource("SubjugatorGyro", "sensor", ("inertial_fmu",), "SubjugatorGyro", ("gyro",)),
    FmuSource("SubjugatorCompass", "sensor", ("inertial_fmu",), "SubjugatorCompass", ("compass",)),
    FmuSource("SubjugatorTilt", "sensor", ("inertial_fmu",), "SubjugatorTilt", ("tilt",)),
    FmuSource("SubjugatorDepth", "sensor", ("depth_fmu",), "SubjugatorDepth", ("depth",)),
    FmuSource("SubjugatorDVL", "sensor", ("dvl_fmu",), "SubjugatorDVL", ("dvl",)),
    FmuSource("SubjugatorUSBL", "sensor", ("acoustic_fmu",), "SubjugatorUSBL", ("usbl",)),
    FmuSource("SubjugatorLBL", "sensor", ("acoustic_fmu",), "SubjugatorLBL", ("lbl",)),
    FmuSource("SubjugatorGPS", "sensor", ("gps_fmu",), "SubjugatorGPS", ("gps",)),
)

#: The FMU that plays each role of Figure 3 in the project's systems.
DEFAULT_FMUS: dict[str, str] = {"guidance": "SubjugatorGuidance", "controller": "SubjugatorSMC",
                                "plant": "SubjugatorPlant", "estimator": "SubjugatorEKF"}


def source(model_identifier: str) -> FmuSource:
    """The catalogue entry of an FMU, by model identifier."""
    for entry in FMU_SOURCES:
        if entry.model_identifier == model_identifier:
            return entry
    known = ", ".join(s.model_identifier for s in FMU_SOURCES)
    raise ReplacementError(f"no FMU {model_identifier!r} in the catalogue; known: {known}")


def aliases() -> dict[str, FmuSource]:
    """Every alias, mapped to its FMU."""
    return {alias: entry for entry in FMU_SOURCES for alias in entry.aliases}


def resolve_fmu(value: str | Path, fmu_directory: Path = FMU_DIRECTORY) -> Path:
    """An alias (``smc``, ``pd``, ...) as its built FMU in ``fmu_directory``, or a path.

    A bare word that is no alias is refused, naming the aliases, rather than
    looked up as a file that cannot exist.
    """
    text = str(value)
    known = aliases()
    if text in known:
        return (fmu_directory / known[text].file_name).resolve()
    path = Path(text)
    if path.suffix.lower() != ".fmu" and len(path.parts) == 1:
        raise ReplacementError(f"{text!r} is neither an FMU alias nor a .fmu file; "
                               f"aliases: {', '.join(sorted(known))}")
    return path.resolve()


def default_fmu(role: str, fmu_directory: Path = FMU_DIRECTORY) -> Path:
    """The built FMU that plays ``role`` in the project's systems."""
    return fmu_directory / source(DEFAULT_FMUS[role]).file_name


@cache
def model_class(model_identifier: str) -> type:
    """The slave class behind a catalogued FMU, imported from the checkout."""
    entry = source(model_identifier)
    return getattr(importlib.import_module(entry.module), entry.class_name)


@cache
def role_signatures() -> dict[str, frozenset[tuple[str, str]]]:
    """Each role's inputs and outputs as {(name, causality)}, from its default FMU's class."""
    signatures = {}
    for role, identifier in DEFAULT_FMUS.items():
        slave = model_class(identifier)(instance_name=f"{role}-signature")
        signatures[role] = frozenset((s.name, s.causality) for s in slave.specs + slave.integer_specs
                                     if s.causality in ("input", "output"))
    return signatures
