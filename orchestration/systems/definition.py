"""The record of one project system: what a system file says, in the project's terms
(FMUs by catalogue identifier, parameters by name, connections in groups of signals
of one name at both ends).  A definition is data only; .builder turns every one into
an SSP SystemStructure by the same code, reading each FMU's connectors, units and
parameter types from its model class."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from subjugator.fmus.common.scenario import STEP_SIZE

#: libcosim's worker threads (osp:FixedStepAlgorithm numWorkerThreads).  0 runs
#: every FMU call in the calling thread: our pythonfmu FMUs share one Python
#: interpreter, so threads cannot step them in parallel anyway, idle libcosim
#: workers busy-wait (a core each), and an FMU error raised in a worker ends
#: the process (std::terminate) instead of reaching the caller as an error.
LIBCOSIM_WORKER_THREADS = 0


@dataclass(frozen=True)
class Part:
    """One component: its name in the system, the FMU that plays it (a model identifier
    of subjugator.catalog), the parameters the file binds (typed by the FMU's own
    declaration), and the FMU's inputs and outputs the file leaves undeclared."""

    name: str
    fmu: str
    parameters: Mapping[str, object] = field(default_factory=dict)
    undeclared: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Link:
    """Connections from ``source`` to ``target``, one per signal name: the same name at both
    ends, or ``target_names`` (one per name) at the target's."""

    source: str
    target: str
    names: tuple[str, ...]
    target_names: tuple[str, ...] | None = None


@dataclass(frozen=True)
class SystemDefinition:
    """One system file: its file name, system name, components, connections and experiment."""

    file: str
    name: str
    parts: tuple[Part, ...]
    links: tuple[Link, ...]
    stop_time: float
    step_size: float = STEP_SIZE
    start_time: float = 0.0
    worker_threads: int = LIBCOSIM_WORKER_THREADS
