"""The project's FMUs as the engine takes them: for CoSimulation an FmuLibrary (the
folder the catalogue's FMUs are built into, their file names, each role's signature),
for InProcessSimulation the slave class of each model identifier.  The engine knows
no catalogue; whoever composes a run (subjugator.api, the command line, the
studies, the benchmarks) passes these in."""
from __future__ import annotations

from pathlib import Path
from typing import Callable

from subjugator.catalog import FMU_SOURCES, model_class, role_signatures
from subjugator.engine.cosimulation import FmuLibrary
from subjugator.errors import NotBatchable
from subjugator.paths import FMU_DIRECTORY


def project_fmus(directory: Path = FMU_DIRECTORY) -> FmuLibrary:
    """The catalogue's FMUs built in ``directory``, and the roles of Figure 3."""
    return FmuLibrary(directory, frozenset(s.file_name for s in FMU_SOURCES), role_signatures)


def project_model_class(model_identifier: str) -> type:
    """The slave class of one of the catalogue's FMUs, for InProcessSimulation."""
    return model_class(model_identifier)


#: The catalogue's models that an ensemble steps for all its runs in one kernel call
#: (fmus/common/ensemble_models.py), by model identifier: "module:class" of the adapter.
ENSEMBLE_MODELS = {
    "SubjugatorPlant": "subjugator.fmus.plant.plant_ensemble:PaperPlantEnsemble",
    "SubjugatorSMC": "subjugator.fmus.controller.smc_ensemble:SlidingModeEnsemble",
    "SubjugatorEKF": "subjugator.fmus.estimator.ekf_ensemble:KalmanEnsemble",
}


def project_ensemble_model(model_identifier: str) -> Callable[[list], object] | None:
    """What makes the adapter that steps the ``model_identifier`` slaves of every run of an
    ensemble at once, or None (the ensemble then steps that component run by run).  The
    adapters refuse with the FMU sources' own NotBatchable (the FMUs know nothing of the
    package); it is raised again as the engine's."""
    import importlib
    named = ENSEMBLE_MODELS.get(model_identifier)
    if named is None:
        return None
    module, _, name = named.partition(":")
    adapter = getattr(importlib.import_module(module), name)
    from subjugator.fmus.common.ensemble_models import NotBatchable as Refused

    def batched(slaves: list) -> object:
        try:
            return adapter(slaves)
        except Refused as reason:
            raise NotBatchable(str(reason)) from None
    return batched


def runs_outside(model_identifier: str) -> bool:
    """Whether the model's step talks to something outside this process (the HIL and
    ROS 2 proxies): such a run cannot share its process with others."""
    from subjugator.fmus.controller.remote_proxy_fmu import RemoteControllerProxy
    return issubclass(model_class(model_identifier), RemoteControllerProxy)
