"""One planned run, in the process that calls :func:`perform`: the co-simulation, then
its experiment's analysis (a sweep's: metrics and the compact path), returned as a
RunReport that any other process (or machine) can write to a run folder.  No file of
the run is written here.

The sweep's figures match those of ``subjugator run`` followed by reading its
timeseries.csv back (17 significant digits: every float round-trips), so a
sweep's table is the same bit for bit whichever process ran which run.
"""
from __future__ import annotations

import importlib
import json
import time as clock
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from subjugator.engine.algorithms import algorithm_named
from subjugator.engine.cosimulation import CoSimulation
from subjugator.engine.result import RunResult
from subjugator.errors import ConfigurationError
from subjugator.project_fmus import project_fmus
from subjugator.reports.metrics import TRACKING_BOUND_M, run_metrics
from subjugator.ssp import SystemStructure

from .grid import Experiment, RunSpec
from .run_summary import path_summary

#: The metrics of metrics.json that the table keeps (then run_summary's own).
RUN_METRICS = ("iae_m_s", "itae_m_s2", "settling_time_s", "final_position_error_m",
               "max_abs_thrust_N", "thrust_total_variation_N_per_s", "ekf_xy_error_rms_m",
               "ekf_xy_error_max_m", "steps", "settling_time_velocity_s", "settling_time_heading_s",
               "settling_time_heading_10deg_s", "settling_time_combined_s",
               "max_position_error_after_settling_m", "thrust_total_variation_whole_run_N_per_s",
               "motor_reversals_whole_run", "motor_reversals_after_settling", "saturation_time_max_s")


@dataclass
class RunTask:
    """A run as a run process receives it: the system with every FMU a file of this
    machine, and the replacements' files likewise."""

    spec: RunSpec
    experiment: Experiment
    system: SystemStructure | None              # None on its way to a Dask worker (.cluster)
    replacements: dict[str, str]
    command: str = ""                  # the equivalent `subjugator run`, for metrics.json


#: The statuses of a run that went to its stop time: its metrics are complete and count in
#: a sweep's statistics.  "tracking_lost" is such a run whose vehicle left the path
#: (orchestration/reports/metrics.py: tracking_lost, as ``subjugator run`` reports it).
COMPLETE = ("ok", "tracking_lost")


@dataclass
class RunReport:
    """What a run leaves, as data: the table's figures and the run folder's contents."""

    index: int
    run_id: str
    status: str                          # "ok", "tracking_lost", "failed" or "interrupted"
    reason: str = ""
    metrics: dict = field(default_factory=dict)
    record: dict = field(default_factory=dict)        # metrics.json
    path_columns: list[str] = field(default_factory=list)
    path: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    series_columns: list[str] = field(default_factory=list)
    series: np.ndarray | None = None                  # the full time series, if kept
    arrays: dict[str, np.ndarray] = field(default_factory=dict)   # what a study keeps of the run (arrays.npz)
    fmu_log: list[str] = field(default_factory=list)
    output: str = ""                                  # what the run said (the CLI's stderr)
    wall_time_s: float = 0.0


def failed(spec: RunSpec, reason: str, output: str = "", wall: float = 0.0) -> RunReport:
    """A run that left nothing but its reason (a dead process, a refused start)."""
    return RunReport(spec.index, spec.run_id, "failed", " ".join(reason.split()), output=output,
                     wall_time_s=wall)


def analysis(name: str) -> Callable[[RunTask, RunResult, float, float], RunReport]:
    """The function ``module:function`` names (an Experiment's analysis)."""
    module, _, function = name.partition(":")
    return getattr(importlib.import_module(module), function)


def perform(task: RunTask) -> RunReport:
    """Run ``task`` here and analyse it; never raises: a failure is a report with its reason."""
    start = clock.perf_counter()
    spec, experiment = task.spec, task.experiment
    try:
        simulation = CoSimulation(task.system, algorithm=algorithm_named(experiment.algorithm),
                                  step_size=experiment.step, stop_time=experiment.stop_time,
                                  parameters=dict(spec.parameters),
                                  replacements={c: Path(p) for c, p in task.replacements.items()},
                                  library=project_fmus())
        cpu = clock.process_time()
        result = simulation.run()
        cpu = clock.process_time() - cpu
    except ConfigurationError as error:             # what `subjugator run` prints before exit 2
        return failed(spec, f"subjugator run: {error}", wall=clock.perf_counter() - start)
    except Exception as error:                      # a bug: one line, as the CLI's
        return failed(spec, f"subjugator run: internal error: {type(error).__name__}: {error}",
                      wall=clock.perf_counter() - start)
    wall = clock.perf_counter() - start
    try:
        return analysis(experiment.analysis)(task, result, wall, cpu)
    except Exception as error:                      # a bug of the analysis: the run's failure, in one line
        return failed(spec, f"analysis {experiment.analysis}: internal error: {type(error).__name__}: {error}",
                      wall=wall)


def perform_ensemble(tasks: list[RunTask]) -> list[RunReport]:
    """Run ``tasks`` (one system, one experiment, other parameters) together here, as one
    ensemble (orchestration/engine/ensemble.py), and analyse each; never raises.  Each run's
    result is the one :func:`perform` would give through the FMUs, to round-off
    (tests/system/test_ensemble.py); its wall and CPU time are its share of the ensemble's."""
    from subjugator.engine.ensemble import EnsembleSimulation
    from subjugator.project_fmus import project_ensemble_model, project_model_class

    start = clock.perf_counter()
    experiment = tasks[0].experiment
    try:
        replaced = {c: project_model_class(Path(p).stem) for c, p in tasks[0].replacements.items()}
        ensemble = EnsembleSimulation(tasks[0].system, [dict(t.spec.parameters) for t in tasks],
                                      model_classes=project_model_class, classes=replaced,
                                      adapters=project_ensemble_model,
                                      algorithm=algorithm_named(experiment.algorithm), step_size=experiment.step,
                                      stop_time=experiment.stop_time)
        cpu = clock.process_time()
        results = ensemble.run()
        cpu = (clock.process_time() - cpu) / len(tasks)
    except ConfigurationError as error:
        return [failed(t.spec, f"subjugator run: {error}") for t in tasks]
    except Exception as error:                      # a bug: one line per run, as the CLI's
        return [failed(t.spec, f"subjugator run: internal error: {type(error).__name__}: {error}")
                for t in tasks]
    wall = (clock.perf_counter() - start) / len(tasks)
    reports = []
    for task, result in zip(tasks, results):
        try:
            reports.append(analysis(task.experiment.analysis)(task, result, wall, cpu))
        except Exception as error:
            reports.append(failed(task.spec, f"analysis {task.experiment.analysis}: internal error: "
                                             f"{type(error).__name__}: {error}", wall=wall))
    return reports


def sweep_report(task: RunTask, result: RunResult, wall: float, cpu: float = 0.0) -> RunReport:
    """A sweep's analysis: metrics.json as ``subjugator run`` writes it, the table's metrics
    (RUN_METRICS and run_summary's), the compact path, and the full series if kept."""
    spec = task.spec
    bound = task.experiment.tracking_bound
    record = run_metrics(result, task.command, algorithm_named(task.experiment.algorithm).name,
                         TRACKING_BOUND_M if bound is None else bound)
    record = json.loads(json.dumps(record))          # as metrics.json holds it: plain JSON values
    metrics = {k: record.get(k) for k in RUN_METRICS} if len(result.data) else {}
    names: list[str] = []
    rows = np.empty((0, 0))
    if len(result.data):
        columns = {n: result.data[:, i] for i, n in enumerate(result.columns)}
        extra, names, rows = path_summary(columns)
        metrics.update(extra)
    status = record["status"] if record["status"] in COMPLETE else "failed"
    report = RunReport(spec.index, spec.run_id, status, metrics=metrics,
                       record=record, path_columns=names, path=rows, wall_time_s=wall,
                       fmu_log=[f"{name}\t{m.status}\t{m.category}\t{m.text}"
                                for name, kept in result.messages.items() for m in kept],
                       output="".join(f"subjugator run: notice: {n}\n" for n in result.notices))
    if status == "tracking_lost":                   # complete, its metrics kept; the line says why
        report.reason = " ".join(str(record["tracking_lost"]).split())
        report.output += f"subjugator run: {record['tracking_lost']}\n"
    if not result.ok:
        report.reason = " ".join(str(record.get("error") or "").split())
        report.output += f"subjugator run: failed: {record.get('error')}\n"
    if spec.keep_timeseries and len(result.data):
        report.series_columns, report.series = list(result.columns), result.data
    return report
