"""The realism study (``make realism``): the loop on a vehicle that is not its filter's
model.  The acceptance cases (systems/adaptive.ssd at five scales, systems/dvl.ssd
with a current and with per-axis drag, systems/realistic.ssd over 20 seeds, a matched
twin over 20 seeds, systems/paper.ssd), each beside the paper's EKF on the same
plant, 300 s; ``table.md``, ``summary.json`` and the figures.  The cases and what is
measured are orchestration/studies/realism.py's; each run's analysis runs in its run
process and keeps its NEES series (every series the figures need for a case's first
seed and its twin) in its run folder, from which the report is made.
See results/realism/README.md.
"""
from __future__ import annotations

import json
from pathlib import Path

from subjugator.errors import ConfigurationError

from .. import realism
from ..grid import Experiment, RunSpec
from ..records import read_arrays
from ..study import Finished, Run, StudyOptions, Verdict, refuse, shown, system_file

ANALYSIS = "subjugator.studies.realism:analyse"
STOP_TIME_S = 300.0
TWIN = "paper_ekf"


class RealismStudy:
    """Cases: realism.cases(); runs: each case's seeds, then its paper-EKF twin."""

    name = "realism"
    summary = ("the loop on a vehicle that is not its filter's model (adaptive EKF, DVL, realistic plant) "
               "beside the paper's EKF, 300 s; --quick: one case of each kind")
    out = "results/realism"

    def cases(self, options: StudyOptions) -> list[realism.Case]:
        refuse(self.name, options, quick=True, stop_time=True)
        if options.stop_time is not None and options.stop_time < realism.SETTLED_BY_S:
            raise ConfigurationError(f"study realism: --stop-time {options.stop_time:g}: at least "
                                     f"{realism.SETTLED_BY_S:g} s (its largest error after {realism.SETTLED_BY_S:g} s)")
        return realism.cases(options.quick)

    def runs(self, case: realism.Case, options: StudyOptions) -> list[Run]:
        stop = STOP_TIME_S if options.stop_time is None else options.stop_time
        runs = []
        for seed in case.seeds:
            spec = RunSpec(0, f"{case.name}.seed{seed}", (("case", case.name), ("seed", str(seed))),
                           tuple(realism.seed_parameters(case, seed).items()), (),
                           keep_timeseries=seed == case.seeds[0])
            runs.append(Run(spec, Experiment(system_file(f"{case.system}.ssd", options), stop, analysis=ANALYSIS)))
        if case.paper_twin:
            spec = RunSpec(0, f"{case.name}.{TWIN}", (("case", case.name), ("estimator", TWIN)),
                           tuple(realism.twin_parameters(case, options.systems).items()), (), keep_timeseries=True)
            runs.append(Run(spec, Experiment(system_file("paper.ssd", options), stop, analysis=ANALYSIS)))
        return runs

    def report(self, finished: Finished) -> Verdict:
        """The table, summary.json and figures, once every run is complete."""
        runs = [run for _, case_runs in finished.cases for run in case_runs]
        missing = [run for run in runs if getattr(finished.reports.get(run.spec.index), "status", None) != "ok"]
        if finished.interrupted or missing:
            return _incomplete(finished, runs, missing)
        from ..realism_figures import case_figure, overview_figures
        out, plots = finished.out, finished.options.plots
        rows, ensembles = [], {}
        for case, case_runs in finished.cases:
            seeded, twin = case_runs[:len(case.seeds)], case_runs[len(case.seeds):]
            metrics = [finished.reports[run.spec.index].metrics | {"seed": seed}
                       for run, seed in zip(seeded, case.seeds)]
            kept = [read_arrays(out, run.spec) for run in seeded]
            twin_metrics = finished.reports[twin[0].spec.index].metrics if twin else None
            row, ensemble = realism.case_row(case, metrics, kept, twin_metrics)
            rows.append(row)
            ensembles[case.name] = ensemble
            if plots:
                case_figure(case, read_arrays(out, seeded[0].spec), read_arrays(out, twin[0].spec) if twin else None,
                            ensemble, out / f"{case.name}.png")
        summary = realism.summary(rows, runs[0].experiment.stop_time)
        (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
        table = realism.table(rows, summary)
        (out / "table.md").write_text(table)
        if plots:
            overview_figures(rows, ensembles, out)
        return Verdict([*table.rstrip("\n").split("\n"), f"{shown(out / 'table.md')}: {len(runs)} runs"],
                       all(r["pass"] is not False for r in rows))


def _incomplete(finished: Finished, runs: list[Run], missing: list[Run]) -> Verdict:
    """No table from part of the runs: what is missing, and how to finish it."""
    failed = [run for run in missing if run.spec.index in finished.reports]
    lines = [f"{shown(finished.out)}: {len(runs) - len(missing)} of {len(runs)} runs complete"
             + (f", {len(failed)} failed" if failed else "") + "; no table written"]
    for run in failed:
        lines.append(f"{run.spec.run_id}: {finished.reports[run.spec.index].reason} "
                     f"({shown(Path(finished.folder(run)) / 'runs' / run.spec.run_id)})")
    return Verdict(lines, False)


STUDY = RealismStudy()
