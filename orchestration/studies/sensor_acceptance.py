"""The sensor FMUs' acceptance measurements over N seeds, with 95 % confidence intervals.

    python -m subjugator.studies.sensor_acceptance --seeds 20 --out results/sensors

Cases (each seed sets the plant's and every sensor's ``seed`` and draws the initial
estimation error from the estimator's P0; the minimal-contract plant,
tests/minimal_plant/minimal_plant.py, has no seed and is deterministic, the sensors are not):

* ``dvl_minimal_plant``: the minimal-contract test plant in dvl.ssd, 0.1 m/s current;
* ``dvl_our_plant``: our plant in dvl.ssd, the same current (the 1.5x comparison);
* ``usbl``: usbl.ssd (USBL 1 Hz, 1 s latency, 5 % outliers, no DVL, 0.2 m/s current, 300 s);
* ``lbl``: lbl.ssd (four beacons, the same plant and current).

Figures per run: the true tracking error RMS over t >= 100 s (plant against guidance, as
orchestration/studies/realism.py), the estimate's north-east error RMS over t >= 100 s,
that RMS in the windows [100, 200) and [200, 300] s (growth), and the gated counts.
Per case: mean and Student-t 95 % CI of each (orchestration/studies/stats.py), and the
fraction of time the per-instant ensemble NEES (Bar-Shalom, Li and Kirubarajan 2001,
section 5.4.2) is inside its two-sided 95 % band chi2(N n)/N.  Writes each run to ``--out``/runs/ (a
re-run skips the runs there) and summary.json and summary.md into ``--out``.
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import shutil
import tempfile
from pathlib import Path

import numpy as np

from subjugator.paths import REPO, SYSTEMS_DIRECTORY
from subjugator.reports.consistency import NEES_DIM, chi2_band, nees_series
from subjugator.reports.metrics import position_error
from subjugator.studies.grid import SEED_KEY
from subjugator.studies.initial_error import initial_error_parameters
from subjugator.studies.stats import spread

MINIMAL_PLANT = REPO / "tests" / "minimal_plant" / "minimal_plant.py"
AFTER_S = 100.0
CURRENT_01 = {"plant.current_north": 0.1 * math.cos(math.radians(30.0)),
              "plant.current_east": 0.1 * math.sin(math.radians(30.0))}
#: case -> (system, its sensor components, parameters, whether the plant is the minimal one)
CASES = {
    "dvl_minimal_plant": ("dvl", ("gyro", "compass", "tilt", "depth", "dvl"), CURRENT_01, True),
    "dvl_our_plant": ("dvl", ("gyro", "compass", "tilt", "depth", "dvl"), CURRENT_01, False),
    "usbl": ("usbl", ("gyro", "compass", "tilt", "depth", "usbl"), {}, False),
    "lbl": ("lbl", ("gyro", "compass", "tilt", "depth", "lbl"), {}, False),
}


def build_minimal_plant(directory: Path) -> Path:
    """The minimal-contract test plant, built with pythonfmu into ``directory``."""
    from pythonfmu.builder import FmuBuilder
    with tempfile.TemporaryDirectory() as staging:
        script = Path(shutil.copy(MINIMAL_PLANT, Path(staging) / MINIMAL_PLANT.name))
        FmuBuilder.build_FMU(script, dest=directory)
    return directory / "MinimalContractPlant.fmu"


def run_case(job: tuple) -> dict:
    """One seed of one case: its figures and its NEES series."""
    from subjugator.api import simulate
    case, seed, plant_fmu = job
    system, _, parameters, minimal = CASES[case]
    # The seed sets the plant's noise (where it has any), every sensor's, and the initial
    # estimation error, a draw from the estimator's P0 (studies/initial_error.py).
    values = {**parameters, **initial_error_parameters(SYSTEMS_DIRECTORY / f"{system}.ssd", seed, {}),
              SEED_KEY: seed}
    run = simulate(system, parameters=values, replace={"plant": plant_fmu} if minimal else None)
    result = run.result
    t = result.column("time")
    error = position_error(result)
    xy = np.hypot(result.column("estimator.x") - result.column("plant.x"),
                  result.column("estimator.y") - result.column("plant.y"))
    after = t >= AFTER_S - 1e-9

    def rms(values: np.ndarray, mask: np.ndarray) -> float:
        return float(np.sqrt(np.mean(values[mask] ** 2))) if mask.any() else float("nan")

    nees = nees_series(result)
    out = {"case": case, "seed": seed, "ok": run.ok, "true_rms_after_100_m": rms(error, after),
           "estimate_xy_rms_after_100_m": rms(xy, after),
           "estimate_xy_rms_100_200_m": rms(xy, (t >= 100.0) & (t < 200.0)),
           "estimate_xy_rms_200_300_m": rms(xy, t >= 200.0),
           "time": t.tolist(), "nees": None if nees is None else nees[0].tolist()}
    for column in result.columns:
        if column.startswith(("estimator.fused_", "estimator.gated_")):
            out[column.removeprefix("estimator.")] = int(result.column(column)[-1])
    return out


def summarise(case: str, runs: list[dict]) -> dict:
    """Mean and 95 % CI of each figure, and the ensemble NEES's time in band."""
    row: dict = {"case": case, "system": f"systems/{CASES[case][0]}.ssd", "seeds": len(runs),
                 "ok": sum(r["ok"] for r in runs)}
    for key in ("true_rms_after_100_m", "estimate_xy_rms_after_100_m", "estimate_xy_rms_100_200_m",
                "estimate_xy_rms_200_300_m", "fused_usbl", "gated_usbl", "fused_lbl", "gated_lbl"):
        values = [r[key] for r in runs if key in r and r[key] is not None and math.isfinite(r[key])]
        if values:
            s = spread(values)
            row[key] = {"mean": s.mean, "ci95": [s.ci_low, s.ci_high], "worst": max(values)}
    series = [np.array(r["nees"]) for r in runs if r["nees"] is not None]
    if series:
        length = min(len(s) for s in series)
        ensemble = np.mean([s[1:length] for s in series], axis=0)
        low, high = chi2_band(NEES_DIM, len(series))
        row["nees_band"] = [low, high]
        row["nees_in_band_fraction"] = float(np.mean((ensemble >= low) & (ensemble <= high)))
        row["nees_above_band_fraction"] = float(np.mean(ensemble > high))
        row["nees_below_band_fraction"] = float(np.mean(ensemble < low))
    return row


def markdown(rows: list[dict], seeds: int | str) -> str:
    def cell(row: dict, key: str) -> str:
        v = row.get(key)
        return "-" if v is None else f"{v['mean']:.3f} [{v['ci95'][0]:.3f}, {v['ci95'][1]:.3f}]"

    lines = [f"# Sensor FMUs: acceptance measurements ({seeds} seeds, mean [95 % CI])", "",
             "| case | system | ok | true error RMS t>=100 s (m) | estimate x-y RMS t>=100 s (m) | "
             "est. x-y RMS 100-200 s | est. x-y RMS 200-300 s | NEES in band | above | below |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['case']} | {r['system']} | {r['ok']}/{r['seeds']} | {cell(r, 'true_rms_after_100_m')} | "
                     f"{cell(r, 'estimate_xy_rms_after_100_m')} | {cell(r, 'estimate_xy_rms_100_200_m')} | "
                     f"{cell(r, 'estimate_xy_rms_200_300_m')} | {r.get('nees_in_band_fraction', float('nan')):.3f} | "
                     f"{r.get('nees_above_band_fraction', float('nan')):.3f} | "
                     f"{r.get('nees_below_band_fraction', float('nan')):.3f} |")
    lines += ["", "Gated (outlier) and fused fix counts, mean per run: "
              + "; ".join(f"{r['case']}: " + ", ".join(f"{k} {r[k]['mean']:.1f}" for k in
                                                       ("fused_usbl", "gated_usbl", "fused_lbl", "gated_lbl") if k in r)
                          for r in rows if any(k in r for k in ("fused_usbl", "fused_lbl"))), ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--out", type=Path, default=REPO / "results" / "sensors")
    parser.add_argument("--cases", default=",".join(CASES))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--summarise", action="store_true",
                        help="no runs: summarise the runs already in OUT/runs/ (an interrupted study's)")
    args = parser.parse_args(argv)
    cases = args.cases.split(",")
    runs_folder = args.out / "runs"
    runs_folder.mkdir(parents=True, exist_ok=True)
    if not args.summarise:
        plant = build_minimal_plant(args.out)
        jobs = [(case, seed, str(plant)) for case in cases for seed in range(args.seeds)
                if not (runs_folder / f"{case}_{seed}.json").is_file()]           # resumable
        with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
            for run in pool.imap(run_case, jobs, chunksize=1):      # each run saved as it ends
                (runs_folder / f"{run['case']}_{run['seed']}.json").write_text(json.dumps(run))
                print(json.dumps({k: v for k, v in run.items() if k not in ("time", "nees")}), flush=True)
        plant.unlink()
    runs = [json.loads(p.read_text()) for p in sorted(runs_folder.glob("*.json"))]
    rows = [summarise(case, [r for r in runs if r["case"] == case]) for case in cases]
    rows = [r for r in rows if r["seeds"]]
    seeds = sorted({r["seeds"] for r in rows})
    (args.out / "summary.json").write_text(json.dumps(rows, indent=2) + "\n")
    (args.out / "summary.md").write_text(markdown(rows, "/".join(map(str, seeds))))
    print((args.out / "summary.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
