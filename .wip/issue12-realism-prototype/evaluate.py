"""Run every acceptance case (with its seeds), then write results/summary.json and results/table.md.

    /work/main/.venv/bin/python evaluate.py            # all groups (about an hour on 1 core)
    /work/main/.venv/bin/python evaluate.py realistic  # one group
    /work/main/.venv/bin/python evaluate.py --summary  # only re-aggregate the stored runs

Each run is stored as results/runs/<case>_seed<k>.json (metrics) and .npz (the NEES and
true-error time series at every point; for seed 0 also the signals every 0.1 s, for figures.py).  A stored
run is not run again (delete it to recompute).  Runs are sequential: one core.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

import cases
from closed_loop import run
from stats import nees_band

HERE = Path(__file__).resolve().parent
RUNS = HERE / "results" / "runs"
SCALES = (0.5, 0.6, 1.0, 2.0, 4.0)
DECIMATE = 10      # stored signals of seed 0: every 10th communication point

#: group -> list of (case factory, seeds, acceptance limit on the RMS true error in m or None)
GROUPS = {
    "paper": [(lambda s: cases.paper(), [0], None)]
             + [(lambda s, k=k: cases.paper_scaled(k), [0], None) for k in SCALES]
             + [(cases.paper_current, [0], None)],
    "no_dvl": [(lambda s, k=k: cases.no_dvl(k, s), [0, 1, 2, 3, 4], 0.10) for k in SCALES],
    "dvl": [(cases.dvl_current, [0, 1, 2, 3, 4], 0.20), (cases.dvl_axes, [0, 1, 2, 3, 4], 0.20)],
    "realistic": [(cases.realistic, list(range(20)), 0.30), (cases.realistic_no_dvl, [0], None)],
    "matched": [(cases.matched_no_dvl, list(range(20)), None), (cases.matched_dvl, list(range(20)), None)],
    "ablation": [(cases.ablation_no_lag_model, [0], None), (cases.ablation_compass_estimated, [0], None),
                 (cases.ablation_added_mass_estimated, [0], None),
                 (cases.ablation_no_thrust_uncertainty, [0], None),
                 (cases.cross_realistic_filter_on_current, [0], None)]
                + [(lambda s, k=k: cases.no_dvl_perfect_start(k, s), [0], None) for k in SCALES],
}


def run_one(factory, seed: int) -> dict:
    case = factory(seed)
    path = RUNS / f"{case.name}_seed{seed}.json"
    if path.exists():
        return json.loads(path.read_text())
    rec = run(case)
    m = dict(rec["metrics"])
    m.update(case=case.name, seed=seed, estimator=case.estimator, names=rec["names"],
             nees_all_names=rec["nees_all_names"])
    RUNS.mkdir(parents=True, exist_ok=True)
    true_error = np.linalg.norm(rec["true"][:, 6:9] - rec["desired"][:, :3], axis=1)
    keep = {"time": rec["time"], "nees_vehicle": rec["nees_vehicle"], "nees_all": rec["nees_all"],
            "true_error": true_error}
    if seed == 0:     # the full signals for the figures, every 10th point (0.1 s)
        keep["time_dec"] = rec["time"][::DECIMATE]
        keep.update({k: rec[k][::DECIMATE] for k in ("desired", "true", "estimate", "sigma", "forces",
                                                      "truth_aug")})
    np.savez_compressed(path.with_suffix(".npz"), names=np.array(rec["names"]), **keep)
    path.write_text(json.dumps(m, indent=1))
    print(f"{case.name} seed {seed}: rms {m['true_error_rms_after_100s_m']:.4f} m, settle "
          f"{m['settling_time_s']}, NEES12 mean/max {m['nees_vehicle_mean']:.1f}/{m['nees_vehicle_max']:.1f}, "
          f"step {m['estimator_step_us']:.0f} us, wall {m['wall_time_s']:.0f} s", flush=True)
    return m


def summarise_case(name: str, runs: list[dict], limit: float | None) -> dict:
    rms = np.array([r["true_error_rms_after_100s_m"] for r in runs])
    settle = [r["settling_time_s"] for r in runs]
    out = {"case": name, "estimator": runs[0]["estimator"], "seeds": [r["seed"] for r in runs],
           "rms_mean_m": float(rms.mean()), "rms_worst_m": float(rms.max()),
           "final_error_worst_m": float(max(r["true_error_final_m"] for r in runs)),
           "settling_worst_s": None if any(s is None for s in settle) else float(max(settle)),
           "max_error_after_15s_worst_m": float(max(r["max_true_error_after_15s_m"] for r in runs)),
           "estimator_xy_rms_mean_m": float(np.mean([r["estimator_xy_error_rms_m"] for r in runs])),
           "estimator_xy_sigma_final_mean_m": float(np.mean([r["estimator_xy_sigma_final_m"] for r in runs])),
           "estimator_step_us_mean": float(np.mean([r["estimator_step_us"] for r in runs])),
           "limit_m": limit}
    if limit is not None:
        out["rms_pass"] = bool(rms.max() <= limit)
    # NEES: per-run maxima, and the ensemble average over the seeds at each time
    for key, dim in (("nees_vehicle", 12), ("nees_all", runs[0]["nees_all_dim"])):
        series = np.array([np.load(RUNS / f"{name}_seed{r['seed']}.npz")[key] for r in runs])
        average = series.mean(axis=0)[1:]
        out[f"{key}_dim"] = dim
        out[f"{key}_run_max_worst"] = float(series[:, 1:].max())
        out[f"{key}_average_max"] = float(average.max())
        out[f"{key}_average_mean"] = float(average.mean())
        out[f"{key}_below_3n"] = bool(average.max() < 3 * dim) if len(runs) > 1 else bool(series[:, 1:].max() < 3 * dim)
        if len(runs) >= 2:
            lo, hi = nees_band(dim, len(runs))
            out[f"{key}_band"] = [lo, hi]
            out[f"{key}_fraction_in_band"] = float(np.mean((average >= lo) & (average <= hi)))
            out[f"{key}_time_average_in_band"] = bool(lo <= average.mean() <= hi)
    out["nis_per_dof_mean"] = float(np.mean([r.get("nis_per_dof_mean") or np.nan for r in runs]))
    if "settling_time_s" in runs[0]:
        out["settle_pass_15s"] = bool(out["settling_worst_s"] is not None and out["settling_worst_s"] <= 15.0)
    aug = [n for n in runs[0]["names"][12:]]
    out["augmented_final_mean"] = {n: float(np.mean([r[f"final_{n}"] for r in runs])) for n in aug}
    out["augmented_final_sigma_mean"] = {n: float(np.mean([r[f"final_sigma_{n}"] for r in runs])) for n in aug}
    return out


def _f(value, digits=3) -> str:
    if value is None:
        return "never"
    if isinstance(value, float) and math.isnan(value):
        return "-"
    return f"{value:.{digits}f}"


def markdown(table: list[dict]) -> str:
    """The results table of README.md."""
    head = ("| case | estimator | seeds | true error RMS t>=100 s, mean / worst [m] | target | "
            "settling worst [s] | final error worst [m] | NEES 12 vehicle states: average / max of average / "
            "worst run max (3n = 36) | NEES all states with a truth: n, average / max of average | "
            "NIS per dof | step [us] |")
    lines = [head, "|" + "---|" * 11]
    for r in table:
        target = "" if r["limit_m"] is None else (f"<= {r['limit_m']:.2f} " + ("pass" if r["rms_pass"] else "FAIL"))
        band = ""
        if "nees_vehicle_band" in r and r["case"].startswith("matched"):
            band = f" (band {r['nees_vehicle_band'][0]:.1f}-{r['nees_vehicle_band'][1]:.1f})"
        band_all = ""
        if "nees_all_band" in r and r["case"].startswith("matched"):
            band_all = f" (band {r['nees_all_band'][0]:.1f}-{r['nees_all_band'][1]:.1f})"
        lines.append(
            f"| {r['case']} | {r['estimator']} | {len(r['seeds'])} | {_f(r['rms_mean_m'])} / {_f(r['rms_worst_m'])} | "
            f"{target} | {_f(r['settling_worst_s'], 2)} | {_f(r['final_error_worst_m'])} | "
            f"{r['nees_vehicle_average_mean']:.1f}{band} / {r['nees_vehicle_average_max']:.1f} / "
            f"{r['nees_vehicle_run_max_worst']:.1f} | {r['nees_all_dim']}: {r['nees_all_average_mean']:.1f}{band_all} / "
            f"{r['nees_all_average_max']:.1f} (3n = {3 * r['nees_all_dim']}) | {_f(r['nis_per_dof_mean'], 2)} | "
            f"{r['estimator_step_us_mean']:.0f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    summary_only = "--summary" in argv
    groups = [a for a in argv if not a.startswith("--")] or list(GROUPS)
    if not summary_only:
        for g in groups:
            for factory, seeds, _ in GROUPS[g]:
                for s in seeds:
                    run_one(factory, s)
    table = []
    for g, entries in GROUPS.items():
        for factory, seeds, limit in entries:
            name = factory(0).name
            runs = [json.loads((RUNS / f"{name}_seed{s}.json").read_text())
                    for s in seeds if (RUNS / f"{name}_seed{s}.json").exists()]
            if runs:
                table.append(dict(summarise_case(name, runs, limit), group=g))
    (HERE / "results" / "summary.json").write_text(json.dumps(table, indent=1))
    (HERE / "results" / "table.md").write_text(markdown(table))
    print(json.dumps([{k: v for k, v in row.items() if not isinstance(v, dict)} for row in table], indent=0)[:6000])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
