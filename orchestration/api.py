"""The toolkit from Python: load a system, set parameters, replace blocks, run, and get
the results as arrays, a DataFrame, metrics and figures.  Many runs in one process.

    from subjugator import api
    run = api.simulate("paper", parameters={"plant.hydro_scale": 0.6}, stop_time=60)
    print(run.metrics["itae_m_s2"])
    frame = run.to_dataframe()           # pip install 'subjugator-fmi[pandas]'
    run.plot("out/scale06")

Everything here is the command line's machinery (subjugator.engine) with
typed values; errors are those of subjugator.errors.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from subjugator.build.first_use import ensure_built
from subjugator.catalog import resolve_fmu
from subjugator.engine import DEFAULT_ALGORITHM, Algorithm, CoSimulation, Observer, RunResult
from subjugator.paths import FMU_DIRECTORY, SYSTEMS_DIRECTORY
from subjugator.project_fmus import project_fmus
from subjugator.reports.files import DEFAULT_FORMAT, interval_steps, write_json, write_timeseries
from subjugator.reports.metrics import compute_metrics
from subjugator.ssp import SystemStructure
from subjugator.ssp.package import open_system


def system_path(name_or_path: str | Path) -> Path:
    """A project system by name ("paper", "truth_feedback") or any .ssd/.ssp path."""
    ensure_built()
    candidate = SYSTEMS_DIRECTORY / f"{name_or_path}.ssd"
    return candidate if candidate.is_file() else Path(name_or_path)


def load_system(name_or_path: str | Path) -> SystemStructure:
    """The system structure (components, connections, bindings, experiment) of a file."""
    with open_system(system_path(name_or_path)) as system:
        return system


@dataclass
class Run:
    """One finished run: its recorded signals, metrics, FMU messages and notices."""

    result: RunResult

    @property
    def ok(self) -> bool:
        return self.result.ok

    @property
    def step_size(self) -> float:
        """The communication step, s (from the recorded times)."""
        time = self.result.column("time")
        return float(time[1] - time[0]) if len(time) > 1 else 0.0

    @property
    def metrics(self) -> dict[str, object]:
        return compute_metrics(self.result)

    def __getitem__(self, signal: str) -> np.ndarray:
        """One signal over time, e.g. run["plant.x"] (m); run["time"] (s)."""
        return self.result.column(signal)

    def to_structured(self) -> np.ndarray:
        """A numpy structured array, one field per signal."""
        dtype = [(name, np.float64) for name in self.result.columns]
        return np.rec.fromarrays(self.result.data.T, dtype=dtype) if len(self.result.data) else np.zeros(0, dtype)

    def to_dataframe(self):
        """A pandas DataFrame indexed by time.  pandas is an optional extra of the toolkit
        (``pip install 'subjugator-fmi[pandas]'``): an ImportError says so where it is missing."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Run.to_dataframe needs pandas, an optional extra of the toolkit: "
                              "pip install 'subjugator-fmi[pandas]'") from None
        return pd.DataFrame(self.result.data, columns=self.result.columns).set_index("time")

    def save(self, directory: str | Path, *, format: str = DEFAULT_FORMAT,
             output_interval: float | None = None) -> Path:
        """timeseries.<format> and metrics.json into ``directory``, as `subjugator run` writes them
        (``output_interval`` in s as its --output-interval: None about 0.1 s, 0 every step)."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        every = interval_steps(output_interval, self.step_size) if self.step_size else 1
        write_timeseries(self.result, directory / f"timeseries.{format}", every=every)
        write_json(self.metrics, directory / "metrics.json")
        return directory

    def plot(self, directory: str | Path, command: str = "subjugator.api") -> list[Path]:
        """The run's figures (Figures 4-7 and the top-down path) into ``directory``."""
        from subjugator.reports.plots import write_figures
        Path(directory).mkdir(parents=True, exist_ok=True)
        return write_figures(self.result, Path(directory), command)


def simulate(system: str | Path | SystemStructure = "paper", *, parameters: Mapping[str, object] | None = None,
             replace: Mapping[str, str | Path] | None = None, stop_time: float | None = None,
             step_size: float | None = None, algorithm: str | Algorithm = DEFAULT_ALGORITHM,
             bounds: Mapping[str, float] | None = None, observers: Sequence[Observer] = (),
             fmu_directory: Path = FMU_DIRECTORY) -> Run:
    """Run a system (a project system's name, a file, or a SystemStructure) to its stop time.

    ``parameters``: ``{"plant.hydro_scale": 0.6}`` (SI units); ``replace``:
    ``{"controller": "pd"}`` (a catalogue alias or an .fmu path); ``algorithm``: a name
    of subjugator.engine.ALGORITHMS or an Algorithm.  A failure
    does not raise: ``run.ok`` is False and ``run.result.error`` says why,
    with the rows computed so far kept.
    """
    structure = system if isinstance(system, SystemStructure) else load_system(system)
    replacements = {name: resolve_fmu(value, fmu_directory) for name, value in (replace or {}).items()}
    simulation = CoSimulation(structure, algorithm=algorithm, step_size=step_size, stop_time=stop_time,
                              parameters=parameters, replacements=replacements, bounds=bounds, observers=observers,
                              library=project_fmus())
    return Run(simulation.run())


def observability() -> list:
    """The local observability of each sensor set along the nominal circle (rank, smallest
    singular values, unobservable directions; orchestration/studies/observability.py)."""
    from subjugator.studies.observability import analyse
    return analyse()
