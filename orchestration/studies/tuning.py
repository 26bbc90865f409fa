"""Tuning as a procedure: controller gains and estimator noise chosen by an optimiser over
the tuning scenarios of the library (orchestration/studies/scenarios/library.toml),
never the held-out ones, re-runnable with one command:

    python -m subjugator.studies.tuning smc --budget 40 --seeds 4    (make tune)

Each target is a candidate (controller + estimator) and its knobs; a knob is one
optimised variable z, the log of a factor applied to the default of each parameter it
sets (so the start is z = 0, the shipped defaults, and every value stays positive).
The optimiser is scipy.optimize.minimize's Nelder-Mead (Nelder and Mead, Computer
Journal 7, 1965) on z, from the defaults, initial simplex steps of log 1.5, at most
``budget`` objective evaluations.  The objectives:

* controllers: J = mean_s [ mean_k ITAE(s, k) / ITAE_0(s) ] + 0.25 mean_s [ mean_k
  TV(s, k) / TV_0(s) ], s the tuning scenarios, k the seeds, ITAE_0 and TV_0 the
  defaults' means on s (so that every scenario weighs alike), TV the thrust's total
  variation after settling; any failed run makes J = 1e6;
* estimator noise: J = 1 - mean_{s,c} (the share of instants the ensemble NEES of
  scenario s under controller c is inside its 95 % band), the consistency criterion of
  the evaluation; c runs over the target's candidates, so that a filter meant for any
  controller is not tuned to one controller's thrust pattern.

Each evaluation is a study of its own (every run in a run process, on any executor),
in ``<out>/<target>/evaluations/<digest of its parameters>``, so a rerun with the same
budget repeats nothing (its runs are kept).  ``history.csv`` lists every evaluation,
``result.json`` the best.
"""
from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from subjugator.fmus.controller.flpd_law import K_POSE, K_VELOCITY
from subjugator.fmus.controller.pd_law import KD, KP
from subjugator.fmus.controller.sliding_mode import ETA, LAMBDA, PHI

from .scenarios import TUNING, Scenario, scenario_set
from .study import ExecutorOptions, Finished, Run, StudyOptions

PENALTY = 1e6
TV_WEIGHT = 0.25
STEP = math.log(1.5)


@dataclass(frozen=True)
class Knob:
    name: str
    parameters: tuple[str, ...]
    defaults: tuple[float, ...]

    def values(self, z: float) -> dict[str, float]:
        return {p: float(d * math.exp(z)) for p, d in zip(self.parameters, self.defaults)}


def _knob(name: str, prefix: str, dofs: str, defaults: tuple[float, ...]) -> Knob:
    index = ["uvwpqr".index(d) for d in dofs]
    return Knob(name, tuple(f"{prefix}_{d}" for d in dofs), tuple(defaults[i] for i in index))


@dataclass(frozen=True)
class Target:
    name: str
    candidates: tuple[str, ...]    # controller+estimator pairs, as the evaluation names them
    knobs: tuple[Knob, ...]
    objective: str             # "control" or "consistency"
    plants: tuple[str, ...] = ()   # only the tuning scenarios on these plants (all if empty)

    def scenarios(self) -> list[Scenario]:
        return [s for s in scenario_set(TUNING) if not self.plants or s.plant in self.plants]


#: The adaptive EKF's noise factors (FMU parameters, 1 = the preset's derived values).
ADAPTIVE_NOISE = (Knob("process_noise_scale", ("estimator.process_noise_scale",), (1.0,)),
                  Knob("thrust_uncertainty_scale", ("estimator.thrust_uncertainty_scale",), (1.0,)))


#: The realistic preset's noise is tuned under every controller of the evaluation: its
#: thrust uncertainty covers what the motor curve misses, which depends on how often and
#: how hard a controller reverses the motors.
EVERY_CONTROLLER_ADAPTIVE = ("smc+adaptive", "pd+adaptive", "flpd+adaptive")
PAPER_EKF_Q = (1e-6, 1e-6, 1e-4, 1e-4, 1e-4, 1e-4)     # the paper EKF's process_noise_* defaults (m2/s3, rad2/s3)
TARGETS = {t.name: t for t in (
    Target("smc", ("smc+ekf",), (_knob("lambda_linear", "controller.lambda", "uvw", LAMBDA),
                              _knob("lambda_angular", "controller.lambda", "pqr", LAMBDA),
                              _knob("eta_linear", "controller.eta", "uvw", ETA),
                              _knob("eta_angular", "controller.eta", "pqr", ETA),
                              _knob("phi", "controller.phi", "uvwpqr", PHI)), "control"),
    Target("pd", ("pd+ekf",), (_knob("kp_linear", "controller.kp", "uvw", KP), _knob("kd_linear", "controller.kd", "uvw", KD),
                            _knob("kp_angular", "controller.kp", "pqr", KP),
                            _knob("kd_angular", "controller.kd", "pqr", KD)), "control"),
    Target("flpd", ("flpd+ekf",), (_knob("k_pose_linear", "controller.k_pose", "uvw", K_POSE),
                                _knob("k_velocity_linear", "controller.k_velocity", "uvw", K_VELOCITY),
                                _knob("k_pose_angular", "controller.k_pose", "pqr", K_POSE),
                                _knob("k_velocity_angular", "controller.k_velocity", "pqr", K_VELOCITY)), "control"),
    Target("ekf_noise", ("smc+ekf",), (_knob("q_linear", "estimator.process_noise", "uvw", PAPER_EKF_Q),
                                    _knob("q_angular", "estimator.process_noise", "pqr", PAPER_EKF_Q)),
           "consistency"),
    # One target per adaptive preset, each on the tuning scenarios of the plant it is for:
    # preset 0 (no DVL) on the paper's plant, 1 on the DVL plant, 2 on the realistic plant.
    Target("adaptive_no_dvl", ("smc+adaptive",), ADAPTIVE_NOISE[:1], "consistency", ("paper",)),
    Target("adaptive_dvl", ("smc+adaptive",), ADAPTIVE_NOISE, "consistency", ("dvl",)),
    Target("adaptive_realistic", EVERY_CONTROLLER_ADAPTIVE, ADAPTIVE_NOISE, "consistency", ("realistic",)),
    # usbl.ssd runs preset 2 with USBL fixes and no DVL: its own factor on preset 2's Q.
    Target("adaptive_usbl", ("smc+adaptive",), ADAPTIVE_NOISE[:1], "consistency", ("usbl",)))}


class TuningBatch:
    """One objective evaluation as a study: the tuning scenarios x seeds, one candidate, fixed parameters."""

    name = "tuning-batch"
    summary = "one evaluation of a tuning objective"
    out = "results/tuning"

    def __init__(self, target: Target, parameters: dict[str, float], seeds: int, stop_time: float | None):
        self.target, self.parameters, self.seeds, self.stop_time = target, parameters, seeds, stop_time

    def cases(self, options: StudyOptions) -> list[Scenario]:
        return self.target.scenarios()

    def runs(self, case: Scenario, options: StudyOptions) -> list[Run]:
        from .catalogue.evaluate import EvaluateStudy
        return [_with(run, self.parameters) for candidate in self.target.candidates
                for run in EvaluateStudy().candidate_runs(case, candidate, range(self.seeds), options, self.stop_time)]

    def report(self, finished: Finished):
        from .study import Verdict
        return Verdict([], True)


def _with(run: Run, parameters: dict[str, float]) -> Run:
    import dataclasses
    return dataclasses.replace(run, spec=dataclasses.replace(
        run.spec, parameters=run.spec.parameters + tuple(parameters.items())))


def _digest(parameters: dict[str, float]) -> str:
    return hashlib.sha256(json.dumps(sorted(parameters.items())).encode()).hexdigest()[:12]


def _scores(finished: Finished) -> dict[str, dict]:
    """Per scenario and candidate (``scenario candidate``): the runs' metrics (None where one
    failed) and, for consistency, the NEES arrays."""
    from .records import read_arrays
    per: dict[str, dict] = {}
    for case, runs in finished.cases:
        for run in runs:
            report = finished.reports.get(run.spec.index)
            good = report is not None and report.status == "ok"
            entry = per.setdefault(f"{case.name} {dict(run.spec.settings)['candidate']}", {"metrics": [], "nees": []})
            entry["metrics"].append(report.metrics if good else None)
            if good:
                entry["nees"].append(read_arrays(finished.out, run.spec).get("nees"))
    return per


def objective_value(target: Target, scores: dict[str, dict], reference: dict[str, dict] | None) -> float:
    """J of the module docstring from one evaluation's ``scores`` (``reference``: the defaults')."""
    if any(m is None for s in scores.values() for m in s["metrics"]):
        return PENALTY
    if target.objective == "consistency":
        from subjugator.reports.consistency import NEES_DIM
        from .ensemble_consistency import nees_fractions
        inside = [nees_fractions(s["nees"], NEES_DIM).inside for s in scores.values() if len(s["nees"]) >= 2]
        return 1.0 - float(np.mean(inside)) if inside else PENALTY
    reference = reference or scores
    itae = [np.mean([m["itae_m_s2"] for m in s["metrics"]]) / np.mean([m["itae_m_s2"] for m in reference[n]["metrics"]])
            for n, s in scores.items()]
    tv = [np.mean([m["thrust_tv_N_per_s"] for m in s["metrics"]])
          / np.mean([m["thrust_tv_N_per_s"] for m in reference[n]["metrics"]]) for n, s in scores.items()]
    return float(np.mean(itae) + TV_WEIGHT * np.mean(tv))


def tune(target: Target, out: Path, budget: int, seeds: int, stop_time: float | None,
         executor: ExecutorOptions, options: StudyOptions) -> dict:
    """Nelder-Mead from the defaults; every evaluation's row in history.csv; the best returned."""
    from scipy.optimize import minimize
    from .launch import run_study
    folder = out / target.name
    history: list[dict] = []
    reference: dict[str, dict] | None = None
    executor = ExecutorOptions(executor.workers, executor.scheduler, True, False, executor.runs_per_process)

    def evaluate(z: np.ndarray) -> float:
        nonlocal reference
        parameters = {p: v for knob, value in zip(target.knobs, z) for p, v in knob.values(float(value)).items()}
        batch = TuningBatch(target, parameters, seeds, stop_time)
        finished, _ = run_study(batch, folder / "evaluations" / _digest(parameters), options, executor)
        scores = _scores(finished)
        if reference is None:
            reference = scores
        value = objective_value(target, scores, reference)
        history.append({"evaluation": len(history), "objective": value,
                        **{k.name: float(k.defaults[0] * math.exp(v)) for k, v in zip(target.knobs, z)}})
        return value

    simplex = np.vstack([np.zeros(len(target.knobs)), STEP * np.eye(len(target.knobs))])
    found = minimize(evaluate, np.zeros(len(target.knobs)), method="Nelder-Mead",
                     options={"maxfev": budget, "initial_simplex": simplex, "xatol": 0.02, "fatol": 1e-3})
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "history.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(history[0]))
        writer.writeheader()
        writer.writerows(history)
    best = min(history, key=lambda row: row["objective"])
    result = {"target": target.name, "candidates": list(target.candidates), "objective": target.objective,
              "scenario_set": TUNING, "scenarios": [s.name for s in target.scenarios()], "seeds": seeds,
              "stop_time_s": stop_time, "budget": budget, "evaluations": len(history),
              "default_objective": history[0]["objective"], "best": best,
              "best_parameters": {p: v for knob in target.knobs for p, v in
                                  knob.values(math.log(best[knob.name] / knob.defaults[0])).items()},
              "optimiser": "scipy.optimize.minimize Nelder-Mead on log factors", "message": str(found.message)}
    (folder / "result.json").write_text(json.dumps(result, indent=1) + "\n")
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m subjugator.studies.tuning", description=__doc__.split("\n\n")[0])
    parser.add_argument("targets", nargs="+", choices=sorted(TARGETS), help="what to tune")
    parser.add_argument("--budget", type=int, default=40, help="objective evaluations per target (default 40)")
    parser.add_argument("--seeds", type=int, default=4, help="noise seeds per tuning scenario (default 4)")
    parser.add_argument("--stop-time", type=float, default=None, help="every run's duration, s (default: the scenario's)")
    parser.add_argument("--workers", type=int, default=None, help="local run processes (default: one per core)")
    parser.add_argument("--scheduler", default=None, help="a Dask scheduler's address")
    parser.add_argument("--out", type=Path, default=Path("results/tuning"))
    args = parser.parse_args(argv)
    options = StudyOptions(plots=False, command="python -m subjugator.studies.tuning " + " ".join(argv or []))
    for name in args.targets:
        result = tune(TARGETS[name], args.out.resolve(), args.budget, args.seeds, args.stop_time,
                      ExecutorOptions(args.workers, args.scheduler), options)
        print(f"{name}: objective {result['default_objective']:.4g} at the defaults, {result['best']['objective']:.4g} "
              f"best of {result['evaluations']} evaluations -> {args.out / name / 'result.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
