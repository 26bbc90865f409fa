"""The mission study (``make missions``): the four mission systems (square, station
keeping, depth steps, survey), EKF in the loop, each the system's own run.  Each
mission's folder holds what ``subjugator run --system systems/<name>.ssd`` writes:
metrics.json, fmu_log.txt, timeseries.parquet and the figures, made from the run's
full series, which its run folder keeps.  See results/missions/README.md.
"""
from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from subjugator.engine.result import RunResult

from ..grid import Experiment, RunSpec
from ..records import read_arrays, run_folder
from ..runner import COMPLETE, RunReport, RunTask, sweep_report
from ..study import Finished, Run, StudyOptions, Verdict, refuse, shown, system_file

MISSIONS = ("square", "station_keeping", "steps", "survey")
ANALYSIS = "subjugator.studies.catalogue.missions:with_series"


@dataclass(frozen=True)
class Mission:
    name: str
    system: str         # the system file


class MissionsStudy:
    """Cases: the missions; runs: one each; report: each mission's folder."""

    name = "missions"
    summary = "the four mission systems (square, station keeping, depth steps, survey), EKF in the loop"
    out = "results/missions"

    def cases(self, options: StudyOptions) -> list[Mission]:
        refuse(self.name, options, stop_time=True)
        return [Mission(name, system_file(f"{name}.ssd", options)) for name in MISSIONS]

    def runs(self, case: Mission, options: StudyOptions) -> list[Run]:
        spec = RunSpec(0, case.name, (("mission", case.name),), (), (), keep_timeseries=True)
        return [Run(spec, Experiment(case.system, options.stop_time, analysis=ANALYSIS))]

    def report(self, finished: Finished) -> Verdict:
        lines, passed = [], True
        for case, (run,) in finished.cases:
            report = finished.reports.get(run.spec.index)
            folder = finished.out / case.name
            if report is None:
                lines.append(f"{shown(folder)}: not run")
                passed = False
                continue
            _write_mission(finished, run, report, folder)
            if report.status == "ok":
                metrics = report.metrics
                lines.append(f"{shown(folder / 'metrics.json')}: settling {metrics.get('settling_time_s')} s, "
                             f"wall {report.wall_time_s:.2f} s for {metrics.get('steps')} steps")
            else:
                lines.append(f"{shown(folder)}: {report.status}: {report.reason}")
                passed = False
        return Verdict(lines, passed)


def _write_mission(finished: Finished, run: Run, report: RunReport, folder: Path) -> None:
    """What ``subjugator run`` writes, from the run's folder."""
    from subjugator.reports.files import clear_run_outputs, interval_steps, write_timeseries
    folder.mkdir(parents=True, exist_ok=True)
    clear_run_outputs(folder)
    source = run_folder(finished.out / run.home, run.spec)
    for name in ("metrics.json", "fmu_log.txt"):
        if (source / name).is_file():
            shutil.copyfile(source / name, folder / name)
    kept = read_arrays(finished.out / run.home, run.spec)
    if not kept:
        return
    columns, data = [str(c) for c in kept["columns"]], kept["data"]
    order = list(dict.fromkeys(name.split(".")[0] for name in columns[1:]))
    result = RunResult(columns, data, order, report.wall_time_s, max(len(data) - 1, 0))
    step = float(data[1, 0] - data[0, 0]) if len(data) > 1 else 1.0
    write_timeseries(result, folder / "timeseries.parquet", every=interval_steps(None, step))
    if report.status in COMPLETE and finished.options.plots:
        from subjugator.reports.plots import write_figures
        write_figures(result, folder, finished.options.command)


def with_series(task: RunTask, result: RunResult, wall: float, cpu: float) -> RunReport:
    """The sweep's analysis, with the run's full series kept (arrays.npz) for its figures."""
    report = sweep_report(task, result, wall, cpu)
    if report.series is not None:
        report.arrays = {"data": report.series, "columns": np.array(report.series_columns)}
        report.series, report.series_columns = None, []
    return report


STUDY = MissionsStudy()
