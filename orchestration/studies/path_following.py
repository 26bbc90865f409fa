"""Path following against trajectory tracking on the survey, in a cross current, over seeds.

    python -m subjugator.studies.path_following [--seeds 20] [--out results/evaluation/path_following]
        [--workers 2]

Part of the evaluation study (`make evaluate` runs it after the candidates' evaluation).

Two paths, flown on the realistic chain of realistic.ssd (its plant, sensor FMUs and
adaptive EKF with the DVL; the SMC) in a 0.2 m/s current setting east, across them:

* ``survey``: the lawnmower of survey.ssd (mission.EXAMPLES["lawnmower"]: four lanes of 8 m
  north-south, 2 m apart, 3 m deep), 250 s, judged from 30 s on; a lane takes 20 s, less
  than the integral LOS needs to settle, so this is the transient;
* ``line``: one lane of 60 m north at 3 m (as tests/system/test_ilos_current.py's, there
  with the true state fed back), 200 s, judged from 60 s on: after convergence;

each by three guidance laws:

* ``tracking``: the mission guidance (SubjugatorMission), a reference that moves along the
  lanes in time: trajectory tracking, today's missions;
* ``los``: SubjugatorLOS with no integral (los_integral_gain 0), fed the estimated position;
* ``ilos``: the same with los_integral_gain of los_survey.ssd (integral LOS, Fossen 2021,
  Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed., section 12.4).

No parameter of any of them was chosen on this scenario.  Per seed (plant.seed, which draws
the plant's and the sensors' noise and the current's drift) every law runs, so that the
comparison is paired.  The cross-track error is the horizontal distance of the *true*
position from the lane being flown (and, beside it, of the estimated position, which is
what the guidance steers: the difference is the navigation's), read where the vehicle is on a lane's straight part
(its projection at least ``END_MARGIN`` from both ends), from the scenario's judged time on; per run its
RMS and its largest value.  Over seeds: mean, 95 % percentile-bootstrap interval and worst
case; the laws compared pairwise by the Wilcoxon signed-rank test, Holm-adjusted.  Writes
``summary.md`` and ``summary.json``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from subjugator.fmus.guidance.mission import EXAMPLES, waypoints_of
from subjugator.paths import REPO

from .inference import bootstrap_ci, holm, paired_test
from .seed_study import run_jobs, shown, write_summary

LAWS = ("tracking", "los", "ilos")
CURRENT_EAST = 0.2          # m/s, across the north-south lanes
LINE = {"type": "waypoints", "name": "one lane of 60 m north, 3 m deep", "start": {"x": 0.0, "y": 0.0, "z": 3.0},
        "waypoints": [{"x": 0.0, "y": 0.0, "z": 3.0}, {"x": 60.0, "y": 0.0, "z": 3.0}]}
#: scenario: (mission, stop time s, judged from s): the descent and the approach, or the
#: integral's transient, are over by then.
SCENARIOS = {"survey": (EXAMPLES["lawnmower"], 250.0, 30.0), "line": (LINE, 200.0, 60.0)}
END_MARGIN = 1.0            # m: the turns at the lanes' ends are not the lane


def lanes(mission: dict) -> list[tuple[np.ndarray, np.ndarray]]:
    """The mission's lanes as (start, end) pairs of north-east points, m: its legs longer
    than 4 m (a survey's 2 m steps between lanes are not lanes)."""
    _, _, points, _ = waypoints_of(mission)
    xy = [np.array([p.x, p.y]) for p in points]
    return [(a, b) for a, b in zip(xy, xy[1:]) if np.linalg.norm(b - a) > 4.0]


def cross_track(mission: dict, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Per sample, the distance from the nearest lane where the point is on its straight
    part; NaN elsewhere (a turn, the approach)."""
    best = np.full(x.shape, np.nan)
    for a, b in lanes(mission):
        direction = (b - a) / np.linalg.norm(b - a)
        along = (x - a[0]) * direction[0] + (y - a[1]) * direction[1]
        across = np.abs(-(x - a[0]) * direction[1] + (y - a[1]) * direction[0])
        inside = (along >= END_MARGIN) & (along <= np.linalg.norm(b - a) - END_MARGIN) & (across < 1.0)
        best = np.where(inside & ~(best <= across), across, best)
    return best


def system(scenario: str, law: str):
    """realistic.ssd's chain with ``scenario``'s path flown by ``law`` (an in-memory structure)."""
    from subjugator.paths import SYSTEMS_DIRECTORY
    from subjugator.systems.builder import build_system
    from subjugator.systems.definition import Link, Part
    from subjugator.systems.definitions import LOS_INTEGRAL_GAIN, REALISTIC_SYSTEM

    path, stop_time, _ = SCENARIOS[scenario]
    mission = Part("guidance", "SubjugatorMission", {"mission": json.dumps(path, separators=(", ", ": "))})
    if law == "tracking":
        guidance, extra = mission, ()
    else:
        gain = LOS_INTEGRAL_GAIN if law == "ilos" else 0.0
        guidance = Part("guidance", "SubjugatorLOS", {**mission.parameters, "los_integral_gain": gain})
        extra = (Link("estimator", "guidance", ("x", "y", "z")),)
    parts = tuple(guidance if p.name == "guidance" else p for p in REALISTIC_SYSTEM.parts)
    definition = dataclasses.replace(REALISTIC_SYSTEM, file=f"{scenario}_realistic_{law}.ssd",
                                     name=f"subjugator_{scenario}_realistic_{law}", parts=parts,
                                     links=REALISTIC_SYSTEM.links + extra, stop_time=stop_time)
    return dataclasses.replace(build_system(definition), base_directory=SYSTEMS_DIRECTORY)


def _run(job: tuple[str, str, int]) -> dict:
    from subjugator import api

    scenario, law, seed = job
    run = api.simulate(system(scenario, law), parameters={"plant.seed": seed, "plant.current_north": 0.0,
                                                          "plant.current_east": CURRENT_EAST})
    record = {"scenario": scenario, "law": law, "seed": seed}
    if not run.ok:
        return {**record, "error": str(run.result.error)}
    t = np.asarray(run["time"])
    mission, _, judged = SCENARIOS[scenario]
    for prefix, source in (("", "plant"), ("estimated_", "estimator")):
        error = cross_track(mission, np.asarray(run[f"{source}.x"]), np.asarray(run[f"{source}.y"]))
        kept = (t >= judged) & np.isfinite(error)
        record.update({f"{prefix}samples": int(kept.sum()), f"{prefix}rms_m": float(np.sqrt(np.mean(error[kept] ** 2))),
                       f"{prefix}max_m": float(np.max(error[kept]))})
    return record


def summarise(rows: list[dict]) -> dict:
    """Per scenario, as :func:`summarise_scenario`."""
    return {scenario: summarise_scenario([r for r in rows if r["scenario"] == scenario]) for scenario in SCENARIOS}


def summarise_scenario(rows: list[dict]) -> dict:
    ok = [r for r in rows if "error" not in r]
    seeds = sorted({r["seed"] for r in ok if all(any(o["law"] == law and o["seed"] == r["seed"] for o in ok)
                                                    for law in LAWS)})
    value = {(r["law"], r["seed"]): r for r in ok}
    summary: dict = {"failed_runs": len(rows) - len(ok), "paired_seeds": len(seeds), "laws": {}}
    for law in LAWS:
        rms = [value[law, s]["rms_m"] for s in seeds]
        worst = max(seeds, key=lambda s: value[law, s]["max_m"]) if seeds else None
        estimated = [value[law, s]["estimated_rms_m"] for s in seeds]
        summary["laws"][law] = {"rms_mean_m": float(np.mean(rms)), "rms_ci": bootstrap_ci(rms),
                                "max_m": value[law, worst]["max_m"] if seeds else None, "worst_seed": worst,
                                "within_0_2_m": sum(value[law, s]["max_m"] <= 0.2 for s in seeds),
                                "estimated_rms_mean_m": float(np.mean(estimated)),
                                "estimated_rms_ci": bootstrap_ci(estimated),
                                "estimated_max_m": max(value[law, s]["estimated_max_m"] for s in seeds)}
    pairs = [("ilos", "tracking"), ("los", "tracking"), ("ilos", "los")]
    tests = [paired_test([value[a, s]["rms_m"] for s in seeds], [value[b, s]["rms_m"] for s in seeds])
             for a, b in pairs]
    adjusted = holm([t.wilcoxon_p_value for t in tests])
    summary["comparisons"] = [{"a": a, "b": b, "mean_difference": t.mean_difference, "a_larger": t.a_larger,
                               "p_wilcoxon": t.wilcoxon_p_value, "p_holm": p}
                              for (a, b), t, p in zip(pairs, tests, adjusted)]
    return summary


def markdown(summary: dict, command: str) -> str:
    names = {"tracking": "trajectory tracking (mission guidance)", "los": "LOS", "ilos": "integral LOS"}
    lines = ["# Path following against trajectory tracking in a 0.2 m/s cross current", "",
             "Made by", "", f"    {command}", "",
             "(`orchestration/studies/path_following.py`; its docstring says what runs and how the "
             "cross-track error is read).", ""]
    for scenario, (path, _, judged) in SCENARIOS.items():
        result = summary[scenario]
        lines += [f"## {scenario}: {path['name']}, from {judged:g} s", "",
                  f"{result['paired_seeds']} paired seeds; failed runs: {result['failed_runs']}.", "",
                  "| guidance | true cross-track error RMS, mean [95 % CI] | largest, worst seed | runs within "
                  "0.2 m | of the estimated position: RMS mean [95 % CI], largest |",
                  "|---|---|---|---|---|"]
        for law in LAWS:
            s = result["laws"][law]
            lines.append(f"| {names[law]} | {s['rms_mean_m']:.3f} [{s['rms_ci'][0]:.3f}, {s['rms_ci'][1]:.3f}] m "
                         f"| {s['max_m']:.3f} m (seed {s['worst_seed']}) | {s['within_0_2_m']} of "
                         f"{result['paired_seeds']} | {s['estimated_rms_mean_m']:.3f} "
                         f"[{s['estimated_rms_ci'][0]:.3f}, {s['estimated_rms_ci'][1]:.3f}] m, "
                         f"{s['estimated_max_m']:.3f} m |")
        lines += ["", "| comparison (RMS) | mean difference | Wilcoxon p, Holm | verdict |", "|---|---|---|---|"]
        for c in result["comparisons"]:
            verdict = (f"{names[c['b']]} lower" if c["a_larger"] else f"{names[c['a']]} lower") \
                if c["p_holm"] < 0.05 else "not significant"
            lines.append(f"| {names[c['a']]} - {names[c['b']]} | {c['mean_difference']:+.3f} m | "
                         f"{c['p_holm']:.2g} | {verdict} |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--out", type=Path, default=REPO / "results" / "evaluation" / "path_following")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    jobs = [(scenario, law, seed) for scenario in SCENARIOS for seed in range(args.seeds) for law in LAWS]
    rows = run_jobs(_run, jobs, args.workers)
    summary = summarise(rows)
    command = f"python -m subjugator.studies.path_following --seeds {args.seeds} --out {shown(args.out)}"
    write_summary(args.out, rows, summary, markdown(summary, command))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
