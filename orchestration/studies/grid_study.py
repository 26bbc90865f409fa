"""A study made of sweeps: each case a grid of parameter values (and FMUs) over one
system file, whose tables (table.csv/.md, summary.csv/.md with seeds, timing.csv,
sweep.json) and figures go into the case's own folder, as ``subjugator sweep``
writes them (orchestration/studies/sweep.py says what each holds).  The robustness
sweeps, the SMC tuning, the Monte Carlo and the benchmarks' sweeps are GridStudies of
the catalogue; ``subjugator sweep`` is one with a single case made on the command line.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path, PurePath

from subjugator.errors import ConfigurationError
from subjugator.reports.metrics import checked_tracking_bound

from .grid import Experiment, parse_grid, plan
from .study import Finished, Run, StudyOptions, Verdict, refuse, shown, system_file
from .tables import write_results


@dataclass(frozen=True)
class GridPart:
    """One sweep of a study: a grid over one system file, and the folder of its tables
    (relative to the study's output folder; "." for the study's own)."""

    folder: str
    system: str                                 # under the study's systems folder, or a path
    grid: tuple[str, ...]                       # as --grid takes them, the first varying slowest
    fixed: tuple[tuple[str, str], ...] = ()     # as --set, in order
    seeds: int | None = None                    # *.seed = 0..N-1 at every grid point
    stop_time: float | None = None              # s; None: the system's
    step: float | None = None
    algorithm: str | None = None
    tracking_bound: float | None = None
    keep: tuple[dict[str, str], ...] = ()       # as --keep-timeseries
    plots: bool = True


@dataclass(frozen=True)
class GridStudy:
    """A study whose cases are sweeps (GridParts), reported each as ``subjugator sweep`` does."""

    name: str
    summary: str
    out: str
    parts: tuple[GridPart, ...]

    def cases(self, options: StudyOptions) -> list[GridPart]:
        """The parts, with the user's stop time and seeds if given, their system files found."""
        refuse(self.name, options, stop_time=True, seeds=True)
        if options.seeds is not None and options.seeds < 1:
            raise ConfigurationError(f"seeds {options.seeds}: must be at least 1")
        return [dataclasses.replace(
            part, system=system_file(part.system, options),
            stop_time=part.stop_time if options.stop_time is None else options.stop_time,
            seeds=part.seeds if options.seeds is None else options.seeds) for part in self.parts]

    def runs(self, part: GridPart, options: StudyOptions) -> list[Run]:
        if part.seeds is not None and part.seeds < 1:
            raise ConfigurationError(f"seeds {part.seeds}: must be at least 1")
        if part.tracking_bound is not None:
            checked_tracking_bound(part.tracking_bound)
        specs = plan(parse_grid(list(part.grid)), part.seeds, fmu_dir=options.fmu_dir, fixed=list(part.fixed),
                     keep=list(part.keep))
        experiment = Experiment(part.system, part.stop_time, part.step, part.algorithm, part.tracking_bound)
        return [Run(spec, experiment, PurePath(part.folder)) for spec in specs]

    def report(self, finished: Finished) -> Verdict:
        """Each part's tables (also after Ctrl-C: an unfinished run is a row "interrupted")
        and, unless interrupted or told not to, its figures."""
        lines, passed = [], True
        for part, runs in finished.cases:
            folder = finished.out / part.folder
            about = finished.record(runs)
            reports = {r.spec.index: finished.reports[r.spec.index] for r in runs if r.spec.index in finished.reports}
            write_results(folder, [r.spec for r in runs], reports, part.seeds is not None, about)
            if finished.options.plots and part.plots and not finished.interrupted:
                from .figures import write_sweep_figures
                write_sweep_figures(folder, finished.options.command)
            lines.append(summary_line(shown(folder / "table.csv"), about))
            passed = passed and not about["failed"]
        return Verdict(lines, passed)


def summary_line(table: Path, about: dict) -> str:
    """``DIR/table.csv: N runs, F failed, ...``: a sweep's outcome in one line."""
    return (f"{table}: {about['runs']} runs, {about['failed']} failed"
            + (f", {about['tracking_lost']} lost the path" if about["tracking_lost"] else "")
            + (f", {about['resumed']} kept from before" if about["resumed"] else "")
            + (f", {about['not_run']} not run" if about["not_run"] else "")
            + f", {about['wall_time_s']:.1f} s")
