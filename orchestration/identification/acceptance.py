"""``make identify``: fly the experiments, identify, and score the result against the truth.

    python -m subjugator.identification.acceptance --out results/identification

Flies experiments.FIT_MISSIONS and HELD_OUT_MISSIONS on systems/realistic.ssd (runs/, not
in git), identifies from the fit runs alone (identified.ssv, report.md), then scores, in
acceptance.md and acceptance.json:

* each drag and added mass against the realistic plant's truth: within 10 % or within
  2 sigma, and 2 sigma at most 20 % of the value;
* the inertia: the identified total M_ii minus the assumed added inertia, against the
  physical set (vehicle.NOMINAL) and the paper's printed one, within 15 %;
* the free run over 60 s of the held-out run against the plant's true position and
  heading (the one place the true state is read: to score, never to fit), at most 0.3 m
  and 5 deg, beside the same free run of the model with the true parameters (the floor the
  plant's unmodelled forces and current set);
* the loop closed: the held-out mission flown with the controller's and estimator's
  nominal model from the .ssv, from the true parameters and from the default (nominal)
  model, each one run (ITAE of the true position error, no confidence interval).
"""
from __future__ import annotations

import argparse
import json
import pickle
from pathlib import Path

import numpy as np

from subjugator.fmus.common.vehicle import DOF, NOMINAL, PAPER_PRINTED
from subjugator.reports.files import find_timeseries, read_timeseries

from . import experiments, model, report
from .identify import MAX_RELATIVE_SIGMA, fit_runs, undetermined, write_parameters
from .records import read_record

FREE_RUN_S = 60.0
POSITION_LIMIT_M = 0.3
HEADING_LIMIT_DEG = 5.0


def fly_all(runs: Path, reuse: bool, extra: dict | None = None) -> tuple[list[Path], list[Path]]:
    """The fit and held-out run folders, flown unless ``reuse`` finds them."""
    folders = {}
    for k, (name, spec) in enumerate({**experiments.FIT_MISSIONS, **experiments.HELD_OUT_MISSIONS}.items()):
        folder = runs / name
        if not (reuse and (folder / "timeseries.parquet").is_file()):
            experiments.fly(name, spec, folder, seed=k + 1, extra=extra)
        folders[name] = folder
    return ([folders[n] for n in experiments.FIT_MISSIONS], [folders[n] for n in experiments.HELD_OUT_MISSIONS])


def true_theta() -> np.ndarray:
    truth = experiments.truth()
    theta = model.start_vector()
    for name in model.NAMES:
        theta[model.INDEX[name]] = truth[name]
    return theta


def free_run_error(theta: np.ndarray, folder: Path, deadband: float, current: tuple[float, float]) -> dict:
    """Position (3-D) and heading error of the model's free run against the plant's truth."""
    from . import output_error
    record = read_record(folder)
    truth = read_timeseries(find_timeseries(folder))
    start, end = output_error.windows(record, FREE_RUN_S)[0]
    state = np.array([truth.column(f"plant.{n}")[start] for n in ("u", "v", "w", "p", "q", "r", "x", "y", "z",
                                                                    "roll", "pitch", "yaw")])
    states, _ = model.Simulator(theta, record.step, deadband, current).run(state, record.commands[start:end + 1])
    position = np.column_stack([truth.column(f"plant.{a}")[start:end + 1] for a in "xyz"])
    heading = truth.column("plant.yaw")[start:end + 1]
    position_error = np.linalg.norm(states[:, 6:9] - position, axis=1)
    heading_error = np.degrees(np.abs((states[:, 11] - heading + np.pi) % (2 * np.pi) - np.pi))
    return {"seconds": float(record.time[end] - record.time[start]), "max_position_m": float(position_error.max()),
            "final_position_m": float(position_error[-1]), "max_heading_deg": float(heading_error.max())}


def closed_loop(folder: Path, spec: dict, overrides: dict[str, object], seed: int, extra: dict | None) -> float:
    """ITAE (m s^2) of the true position error of the held-out mission flown with ``overrides``."""
    from subjugator import api
    values = experiments.parameters("closed_loop", spec, seed, {**(extra or {}), **overrides})
    run = api.simulate("realistic", parameters=values, replace={"guidance": "mission"}, stop_time=spec["duration"])
    return float(run.metrics["itae_m_s2"])


def score(result, held_out: list[Path], deadband: float) -> dict:
    truth = experiments.truth()
    fit = result.fit
    rows = []
    for kind in ("added_mass", "drag", "linear_damping"):
        for d in DOF:
            name = f"{kind}_{d}"
            i = model.INDEX[name]
            value, sigma, true = float(fit.theta[i]), float(fit.sigma[i]), truth[name]
            error = (value - true) / true
            rows.append({"name": name, "estimate": value, "sigma": sigma, "truth": true, "error": error,
                         "within": abs(error) <= 0.10 or abs(value - true) <= 2 * sigma,
                         "narrow": 2 * sigma <= 0.20 * abs(value), "scored": kind != "linear_damping"})
    for name in ("buoyancy_ratio", "cg_x", "cg_y", "cg_z", "thruster_time_constant", "reverse_thrust_ratio"):
        i = model.INDEX[name]
        rows.append({"name": name, "estimate": float(fit.theta[i]), "sigma": float(fit.sigma[i]), "truth": truth[name],
                     "error": None, "within": abs(fit.theta[i] - truth[name]) <= 2 * fit.sigma[i] or
                     abs(fit.theta[i] - truth[name]) <= 0.1 * abs(truth[name]), "narrow": None, "scored": False})
    inertia = []
    for k, (axis, d) in enumerate(zip("xyz", "pqr")):
        total = NOMINAL.inertia[k] + fit.theta[model.INDEX[f"added_mass_{d}"]]
        estimate = total - NOMINAL.added_mass[3 + k]
        inertia.append({"axis": axis, "total": total, "estimate": estimate, "physical": NOMINAL.inertia[k],
                        "paper_printed": PAPER_PRINTED.inertia[k],
                        "error": (estimate - NOMINAL.inertia[k]) / NOMINAL.inertia[k]})
    from subjugator.systems.definitions import REALISTIC_CURRENT
    current = (REALISTIC_CURRENT[0], REALISTIC_CURRENT[1])       # the constant part (the plant adds a drift)
    fitted = report.mean_current(fit)
    free = {folder.name: {"identified (fit runs' mean current)": free_run_error(fit.theta, folder, deadband, fitted),
                          "identified (true constant current)": free_run_error(fit.theta, folder, deadband, current),
                          "true parameters (true constant current)": free_run_error(true_theta(), folder, deadband, current)}
            for folder in held_out}
    return {"parameters": rows, "inertia": inertia, "free_run": free}


def _plain(value: object) -> object:
    """A numpy scalar as the Python number or bool json writes."""
    return value.item()


def write_acceptance(scores: dict, loop: dict, out: Path, refused: list[str]) -> None:
    verdict = (f"`subjugator identify` refuses this fit, and no identified.ssv is written: the 1-sigma of "
               f"{', '.join(refused)} exceeds {MAX_RELATIVE_SIGMA:.0%} of the estimate.  The scores below are of "
               "the fit all the same." if refused else "The fit passes the identification's own checks.")
    lines = ["# Identification acceptance", "",
             "Scored against the realistic plant's true parameters (plant_effects.REALISTIC on vehicle.NOMINAL).", "",
             verdict, "",
             "| parameter | estimate | 1-sigma | truth | error | within 10 % or 2 sigma | 2 sigma <= 20 % |",
             "|---|---|---|---|---|---|---|"]
    for r in scores["parameters"]:
        error = f"{100 * r['error']:+.1f} %" if r["error"] is not None else "-"
        narrow = "-" if r["narrow"] is None else ("yes" if r["narrow"] else "**no**")
        within = "yes" if r["within"] else "**no**"
        label = r["name"] + ("" if r["scored"] else " (not in the criterion)")
        lines.append(f"| {label} | {r['estimate']:.4g} | {r['sigma']:.3g} | {r['truth']:.4g} | {error} | "
                     f"{within} | {narrow} |")
    scored = [r for r in scores["parameters"] if r["scored"]]
    met = sum(r["within"] and r["narrow"] for r in scored)
    lines += ["", f"Drag and added mass meeting both parts of the criterion: {met} of {len(scored)}.", "",
              "## Inertia", "", model.split_note(), "",
              "| axis | total M_ii | inertia (total - assumed added) | physical set | paper as printed | error |",
              "|---|---|---|---|---|---|"]
    for r in scores["inertia"]:
        lines.append(f"| {r['axis']} | {r['total']:.4g} | {r['estimate']:.4g} | {r['physical']:.4g} | "
                     f"{r['paper_printed']:.4g} | {100 * r['error']:+.1f} % |")
    lines += ["", f"## Free run over {FREE_RUN_S:g} s of the held-out run (limits {POSITION_LIMIT_M} m, "
              f"{HEADING_LIMIT_DEG} deg)", "", "| run | model | seconds | max position error, m | max heading error, deg |",
              "|---|---|---|---|---|"]
    for run, cases in scores["free_run"].items():
        for label, e in cases.items():
            lines.append(f"| {run} | {label} | {e['seconds']:.1f} | {e['max_position_m']:.3f} | "
                         f"{e['max_heading_deg']:.2f} |")
    lines += ["", "## The loop closed on the identified model", "",
              "The held-out mission on systems/realistic.ssd, one run each (seed 1), ITAE of the true position "
              "error (m s^2):", ""] + [f"- {k}: {v:.4g}" for k, v in loop.items()]
    (out / "acceptance.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    (out / "acceptance.json").write_text(json.dumps({**scores, "closed_loop_itae": loop, "refused": refused}, default=_plain,
                                                    indent=2) + "\n",
                                         encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="results/identification")
    parser.add_argument("--reuse", action="store_true", help="keep run folders already flown")
    parser.add_argument("--max-nfev", type=int, default=40)
    parser.add_argument("--quiet-plant", action="store_true",
                        help="the plant without its unmodelled forces and current drift (experiments.QUIET_PLANT)")
    parser.add_argument("--reuse-fit", action="store_true",
                        help="take the fit from runs/fit.pickle (written by the last fit) instead of fitting")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    extra = experiments.QUIET_PLANT if args.quiet_plant else None
    fit_folders, held_out = fly_all(out / "runs", args.reuse, extra)
    deadband = experiments.truth()["thruster_deadband"]
    saved = out / "runs" / "fit.pickle"
    if args.reuse_fit and saved.is_file():
        result = pickle.loads(saved.read_bytes())
    else:
        result = fit_runs(fit_folders, deadband=deadband, max_nfev=args.max_nfev)
        saved.write_bytes(pickle.dumps(result))
    refused = undetermined(result)
    if refused:       # what `subjugator identify` would refuse: no .ssv, the scores still written
        (out / "identified.ssv").unlink(missing_ok=True)
    else:
        write_parameters(result, out / "identified.ssv")
    command = (f"python -m subjugator.identification.acceptance --out {out}" + (" --quiet-plant" if extra else "")
               + f" --max-nfev {args.max_nfev}")
    report.write_report(result, [read_record(f) for f in held_out], out, command, deadband)
    scores = score(result, held_out, deadband)
    spec = experiments.HELD_OUT_MISSIONS["held_out"]
    truth = experiments.truth()
    model_names = [f"{k}_{d}" for k in ("added_mass", "drag") for d in DOF]
    identified = {f"{c}.{n}": float(result.fit.theta[model.INDEX[n]]) for c in ("controller", "estimator")
                  for n in model_names}
    true_model = {f"{c}.{n}": truth[n] for c in ("controller", "estimator") for n in model_names}
    loop = {"identified model (its added mass and drag)": closed_loop(out, spec, identified, 31, extra),
            "true model": closed_loop(out, spec, true_model, 31, extra),
            "default nominal model": closed_loop(out, spec, {}, 31, extra)}
    write_acceptance(scores, loop, out, refused)
    print(out / "acceptance.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
