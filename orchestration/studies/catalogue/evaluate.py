"""The evaluation (``make evaluate``, ``subjugator study evaluate``): every candidate
(SMC, PD and the feedback-linearising cascaded PD, each with the paper EKF and with the
adaptive EKF) over the held-out scenarios of the library
(orchestration/studies/scenarios/library.toml) x N noise seeds (default 20), paired:
the same scenarios and seeds for every candidate.  A seed sets every noise of the run
(``*.seed``: the plant's and each sensor FMU's) and the initial estimation error, a draw
from the estimator's own P0 (orchestration/studies/initial_error.py), the same for every
candidate of that seed.  Each run is measured in its run
process (orchestration/studies/evaluation.py); the report (report.md, summary.json,
figures) is made from the run folders.  ``--seeds N`` changes the seed count,
``--stop-time`` every scenario's duration, ``--quick`` runs two scenarios with two seeds.
"""
from __future__ import annotations

import json
from pathlib import PurePath

from subjugator.errors import ConfigurationError

from .. import evaluation
from ..candidate_systems import candidate_system
from ..grid import SEED_KEY, Experiment, RunSpec
from ..initial_error import initial_error_parameters
from ..records import read_arrays
from ..scenarios import HELD_OUT, Scenario, scenario_set
from ..study import Finished, Run, StudyOptions, Verdict, refuse, shown

ANALYSIS = "subjugator.studies.evaluation:analyse"
SEEDS = 20
QUICK_SCENARIOS = ("realistic", "station_keeping")
QUICK_SEEDS = 2


class EvaluateStudy:
    """Cases: the held-out scenarios; runs: every candidate x seed of a scenario."""

    name = "evaluate"
    summary = ("SMC, PD and feedback-linearising PD, each with the paper and the adaptive EKF, over the held-out "
               "scenarios x 20 seeds, paired: means, bootstrap CIs, worst cases, paired tests, consistency")
    out = "results/evaluation"
    scenario_set = HELD_OUT

    def cases(self, options: StudyOptions) -> list[Scenario]:
        refuse(self.name, options, quick=True, stop_time=True, seeds=True)
        if options.seeds is not None and options.seeds < 2:
            raise ConfigurationError(f"study {self.name}: --seeds {options.seeds}: at least 2 (paired tests)")
        scenarios = scenario_set(self.scenario_set)
        return [s for s in scenarios if s.name in QUICK_SCENARIOS] if options.quick else scenarios

    def seeds(self, options: StudyOptions) -> range:
        return range(options.seeds if options.seeds is not None else QUICK_SEEDS if options.quick else SEEDS)

    def runs(self, case: Scenario, options: StudyOptions) -> list[Run]:
        return [run for candidate in evaluation.CANDIDATES
                for run in self.candidate_runs(case, candidate, self.seeds(options), options, options.stop_time)]

    @staticmethod
    def candidate_runs(case: Scenario, candidate: str, seeds: range, options: StudyOptions,
                       stop_time: float | None) -> list[Run]:
        """``candidate`` (controller+estimator) on ``case`` with each seed; the scenario's
        duration unless ``stop_time``."""
        stop = case.duration_s if stop_time is None else stop_time
        controller, estimator = candidate.split("+")
        system, extra = candidate_system(case, estimator, options.systems, options.fmu_dir.parent / "evaluation_systems")
        runs = []
        for seed in seeds:
            parameters = {**extra, **case.run_parameters(),
                          **initial_error_parameters(system, seed, dict(case.initial)), SEED_KEY: seed}
            spec = RunSpec(0, f"{case.name}.{candidate}.seed{seed}",
                           (("scenario", case.name), ("candidate", candidate), ("seed", str(seed))),
                           tuple(parameters.items()), (("controller", _fmu(controller, options)),))
            runs.append(Run(spec, Experiment(str(system), stop, analysis=ANALYSIS), PurePath(".")))
        return runs

    def report(self, finished: Finished) -> Verdict:
        from ..evaluation_report import write_report
        observed: dict[str, dict] = {c: {} for c in evaluation.CANDIDATES}
        arrays: dict[tuple[str, str], list[dict]] = {}
        missing = 0
        for case, runs in finished.cases:
            for run in runs:
                settings = dict(run.spec.settings)
                key = (settings["scenario"], int(settings["seed"]))
                report = finished.reports.get(run.spec.index)
                if report is None:
                    missing += 1
                    continue
                ok = report.status == "ok"
                observed[settings["candidate"]][key] = report.metrics if ok else None
                if ok:
                    arrays.setdefault((case.name, settings["candidate"]), []).append(
                        read_arrays(finished.out, run.spec))
        if finished.interrupted or missing:
            return Verdict([f"{shown(finished.out)}: {missing} runs not done; no report written "
                            "(--resume finishes them)"], False)
        meta = {"scenario_set": self.scenario_set, "seeds": len(self.seeds(finished.options)),
                "scenarios": [c.name for c, _ in finished.cases], "command": finished.options.command,
                "wall_time_s": finished.about.get("wall_time_s"), "workers": finished.about.get("workers"),
                "runs": sum(len(runs) for _, runs in finished.cases), "kept_from_before": len(finished.resumed),
                "durations_s": {c.name: (c.duration_s if finished.options.stop_time is None
                                         else finished.options.stop_time) for c, _ in finished.cases}}
        summary = write_report(finished.out, observed, arrays, meta, finished.options.plots)
        (finished.out / "summary.json").write_text(json.dumps(summary, indent=1, default=float) + "\n")
        failed = sum(r["failed"] for r in summary["metrics"] if r["metric"] == "itae_m_s2")
        return Verdict([f"{shown(finished.out / 'report.md')}: {len(self.seeds(finished.options))} seeds x "
                        f"{len(finished.cases)} scenarios x {len(evaluation.CANDIDATES)} candidates, "
                        f"{failed} runs failed"], failed == 0)


def _fmu(alias: str, options: StudyOptions) -> str:
    from subjugator.catalog import resolve_fmu
    return str(resolve_fmu(alias, options.fmu_dir))


STUDY = EvaluateStudy()
