"""The sliding-mode controller with and without its integral action, paired over seeds on
held-out scenarios of the evaluation's library, with 95 % confidence intervals.

    python -m subjugator.studies.integral_comparison [--seeds 20] [--rate 0.5]
        [--out results/integral_smc] [--workers 2]

Each (scenario, seed) runs twice with the paper's EKF, the same noise (plant.seed) and
everything else equal: once as shipped, once with controller.integral_rate_<dof> = rate
for every DOF (fmus/controller/integral_action.py).  Metrics on the plant's truth, from
the evaluation (orchestration/studies/evaluation.py ``measure``): ITAE, the RMS of the
position error over the second half, and here also the mean depth error z - z_d over
the second half (a buoyancy offset shows there).  Per metric: the mean of each with its
95 % percentile-bootstrap interval, and the paired difference (integral - plain) with its
interval and the Wilcoxon signed-rank p-value.  Writes ``summary.md`` and ``summary.json``.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from subjugator.paths import REPO

from .candidate_systems import candidate_system
from .inference import bootstrap_ci, paired_test
from .scenarios import HELD_OUT, scenario_set
from .seed_study import run_jobs, shown, write_summary

#: The held-out scenarios compared: an offset in buoyancy and mass, a constant current, a
#: station to hold, the hydrodynamics four times nominal.
SCENARIOS = ("mass_minus_10_heavy", "current_0.3_constant", "station_keeping", "scale_4")
METRICS = (("itae_m_s2", "ITAE", "m s^2"), ("rms_error_m", "true error RMS, 2nd half", "m"),
           ("depth_error_m", "mean depth error z - z_d, 2nd half", "m"))


def _run(job: tuple[str, int, float]) -> dict:
    """One run's metrics: (scenario name, seed, integral rate)."""
    from subjugator import api
    from .evaluation import measure

    name, seed, rate = job
    (scenario,) = [s for s in scenario_set(HELD_OUT) if s.name == name]
    generated = REPO / "build" / "generated_systems"
    system, extra = candidate_system(scenario, "ekf", REPO / "systems", generated)
    parameters = {**extra, **scenario.run_parameters(), "plant.seed": seed}
    if rate > 0.0:
        parameters.update({f"controller.integral_rate_{d}": rate for d in "uvwpqr"})
    run = api.simulate(system, parameters=parameters, stop_time=scenario.duration_s)
    if not run.ok:
        return {"scenario": name, "seed": seed, "rate": rate, "error": str(run.result.error)}
    metrics, _ = measure(run.result)
    t = np.asarray(run["time"])
    depth = np.asarray(run["plant.z"]) - np.asarray(run["guidance.z_d"])
    metrics["depth_error_m"] = float(np.mean(depth[t >= 0.5 * t[-1]]))
    return {"scenario": name, "seed": seed, "rate": rate,
            **{key: metrics[key] for key, _, _ in METRICS}}


def summarise(rows: list[dict], rate: float) -> list[dict]:
    """Per scenario (and all together) and metric: means, intervals, paired difference."""
    out = []
    for scenario in (*SCENARIOS, "all"):
        chosen = [r for r in rows if scenario in ("all", r["scenario"]) and "error" not in r]
        plain = {(r["scenario"], r["seed"]): r for r in chosen if r["rate"] == 0.0}
        integral = {(r["scenario"], r["seed"]): r for r in chosen if r["rate"] == rate}
        keys = sorted(set(plain) & set(integral))
        for key, label, unit in METRICS:
            a = [plain[k][key] for k in keys]
            b = [integral[k][key] for k in keys]
            if not keys:
                continue
            difference = np.subtract(b, a)
            test = paired_test(b, a)
            out.append({"scenario": scenario, "metric": key, "label": label, "unit": unit, "pairs": len(keys),
                        "plain_mean": float(np.mean(a)), "plain_ci": bootstrap_ci(a),
                        "integral_mean": float(np.mean(b)), "integral_ci": bootstrap_ci(b),
                        "difference_mean": float(np.mean(difference)), "difference_ci": bootstrap_ci(difference),
                        "wilcoxon_p": test.wilcoxon_p_value})
    return out


def _number(value: float) -> str:
    return "nan" if not math.isfinite(value) else f"{value:.4g}"


def markdown(summary: list[dict], command: str, seeds: int, rate: float, failures: int) -> str:
    lines = ["# The SMC with and without its integral action", "", "Made by", "", f"    {command}", "",
             f"(`orchestration/studies/integral_comparison.py`).  {seeds} seeds (plant.seed 0-{seeds - 1}) on each "
             "held-out scenario, the paper's EKF in the loop, paired: the same seed with and without "
             f"`controller.integral_rate_<dof> = {rate}` 1/s.  Metrics on the plant's truth.  Intervals: 95 % "
             "percentile bootstrap of the mean; p: two-sided Wilcoxon signed-rank on the paired differences "
             f"(integral - plain).  Failed runs: {failures}.", "",
             "| scenario | metric | pairs | plain: mean [95 % CI] | integral: mean [95 % CI] "
             "| difference: mean [95 % CI] | Wilcoxon p |", "|---|---|---|---|---|---|---|"]
    for r in summary:
        ci = {k: f"[{_number(r[k][0])}, {_number(r[k][1])}]" for k in ("plain_ci", "integral_ci", "difference_ci")}
        lines.append(f"| {r['scenario']} | {r['label']} ({r['unit']}) | {r['pairs']} | {_number(r['plain_mean'])} "
                     f"{ci['plain_ci']} | {_number(r['integral_mean'])} {ci['integral_ci']} | "
                     f"{_number(r['difference_mean'])} {ci['difference_ci']} | {r['wilcoxon_p']:.3g} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--rate", type=float, default=0.5, help="integral rate omega_I of every DOF, 1/s")
    parser.add_argument("--out", type=Path, default=REPO / "results" / "integral_smc")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    jobs = [(name, seed, rate) for name in SCENARIOS for seed in range(args.seeds) for rate in (0.0, args.rate)]
    rows = run_jobs(_run, jobs, args.workers)
    failures = sum("error" in r for r in rows)
    summary = summarise(rows, args.rate)
    command = (f"python -m subjugator.studies.integral_comparison --seeds {args.seeds} --rate {args.rate} "
               f"--out {shown(args.out)}")
    write_summary(args.out, rows, summary, markdown(summary, command, args.seeds, args.rate, failures))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
