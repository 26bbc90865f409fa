"""The realism study's physics: the loop on a vehicle that is not its filter's model.

    subjugator study realism                        (make realism: results/realism)
    subjugator study realism --quick --out out/quick       (one case of each kind)

Each case runs its system file under the master (FMUs, Gauss-Seidel, 10 ms), 300 s,
EKF in the loop; the plant is told its effects by parameters, the estimator nothing.
Per run: the true 3-D position error RMS over t >= 100 s, the settling time (the
project's definition, orchestration/reports/metrics.py), NEES of the twelve vehicle
states against the plant's truth with the estimator's full P
(orchestration/reports/consistency.py), NIS, and the wall time.  Each acceptance case
is also run with the paper's EKF (systems/paper.ssd, same plant parameters, seed 0), for
the side-by-side figures.  Here: the cases, each run's parameters, its measurement
(:func:`measure`, in the run's process: :func:`analyse`), each case's row and the
README-ready table; the study (orchestration/studies/catalogue/realism.py) writes
``table.md``, ``summary.json`` and the figures (orchestration/studies/realism_figures.py).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from subjugator.fmus.common.vehicle import STATE_NAMES
from subjugator.engine import CoSimulation
from subjugator.engine.result import RunResult
from subjugator.paths import SYSTEMS_DIRECTORY
from subjugator.reports.consistency import NEES_DIM, nees_series
from subjugator.reports.metrics import position_error, settling_time
from subjugator.ssp import read_ssd
from subjugator.systems.definitions import REALISTIC_CURRENT

from .ensemble_consistency import consistency_arrays, ensemble_report, nees_run_fractions, nis_run
from .grid import SEED_KEY
from .runner import RunReport, RunTask, failed

#: The acceptance window: true position error RMS over t >= 100 s.
AFTER_S = 100.0
#: The largest true position error is taken from this time on, s.
SETTLED_BY_S = 15.0
SEEDS_REALISTIC = tuple(range(20))
#: Seeds of the other acceptance cases (sensor noise, and the Gauss-Markov current).
SEEDS_SHORT = tuple(range(5))
#: Initial sigma of the no-DVL preset (the paper EKF's INITIAL_STD), for drawn initial errors.
INITIAL_STD = (0.01,) * 6 + (0.1,) * 3 + (0.02,) * 3


@dataclass(frozen=True)
class Case:
    name: str
    system: str                          # systems/<system>.ssd
    parameters: dict = field(default_factory=dict)
    seeds: tuple = (0,)
    target_rms_m: float | None = None
    settle_by_s: float | None = None
    log_scales: dict = field(default_factory=dict)    # augmented state -> true value
    paper_twin: bool = True              # also run the paper's EKF on the same plant
    draw_initial_error: bool = False     # matched twin: initial error drawn from P0


def _gm_current() -> dict:
    return {"plant.current_north": REALISTIC_CURRENT[0], "plant.current_east": REALISTIC_CURRENT[1],
            "plant.current_gm_std": 0.05, "plant.current_gm_time": 100.0}


def _realistic_log_scales() -> dict:
    from subjugator.fmus.common.plant_effects import REALISTIC
    return ({f"log_drag_{d}": math.log(REALISTIC[f"drag_scale_{d}"][0]) for d in "uvwr"}
            | {f"log_added_{d}": math.log(REALISTIC[f"added_mass_scale_{d}"][0]) for d in "uvwr"})


def cases(quick: bool = False) -> list[Case]:
    """The acceptance cases (``quick``: one of each kind, for the tests)."""
    scales = (0.5, 4.0) if quick else (0.5, 0.6, 1.0, 2.0, 4.0)
    seeds = (0,) if quick else SEEDS_SHORT
    out = [Case(f"adaptive_scale_{s:g}", "adaptive", {"plant.hydro_scale": s}, seeds=seeds, target_rms_m=0.10,
                log_scales={"log_scale": math.log(s)}) for s in scales]
    out.append(Case("dvl_current", "dvl", _gm_current(), seeds=seeds, target_rms_m=0.20))
    out.append(Case("dvl_surge_drag_x2_sway_x0.5", "dvl",
                    {"plant.drag_scale_u": 2.0, "plant.drag_scale_v": 0.5}, seeds=seeds, target_rms_m=0.20,
                    log_scales={"log_drag_u": math.log(2.0), "log_drag_v": math.log(0.5)}))
    out.append(Case("realistic", "realistic", {}, seeds=(0, 1) if quick else SEEDS_REALISTIC,
                    target_rms_m=0.30, settle_by_s=15.0, log_scales=_realistic_log_scales()))
    if not quick:
        # The matched twin (consistency): adaptive.ssd as it is, its plant's Gauss-Markov
        # disturbance the one preset 0's Q is derived from (adaptive_noise.DISTURBANCE_Q).
        out.append(Case("matched_no_dvl", "adaptive", {}, seeds=SEEDS_REALISTIC,
                        log_scales={"log_scale": 0.0}, paper_twin=False, draw_initial_error=True))
    out.append(Case("paper", "paper", {}, paper_twin=False))
    return out


def _initial_error(seed: int) -> dict:
    """Matched twin: initial estimate minus truth drawn from the filter's P0, and the plant's
    surge and sway drag factors from the prior of preset 0's consider states (own streams):
    the plant is a draw of the filter's model, as the NEES band presumes."""
    from subjugator.fmus.estimator.adaptive_presets import NO_DVL_AXIS_DRAG_STD
    draw = np.random.default_rng(np.random.SeedSequence([seed, 12])).normal(0.0, INITIAL_STD)
    drag = np.random.default_rng(np.random.SeedSequence([seed, 13])).normal(0.0, NO_DVL_AXIS_DRAG_STD, 2)
    return ({f"estimator.initial_offset_{n}": float(e) for n, e in zip(STATE_NAMES, draw)}
            | {f"plant.drag_scale_{d}": float(np.exp(e)) for d, e in zip("uv", drag)})


def seed_parameters(case: Case, seed: int) -> dict:
    """The parameters of ``case``'s run with noise seed ``seed`` (the paper system's own
    seed for its seed 0)."""
    parameters = dict(case.parameters)
    if case.system != "paper" or seed:
        parameters[SEED_KEY] = seed
    if case.draw_initial_error:
        parameters.update(_initial_error(seed))
    return parameters


def twin_parameters(case: Case, systems: Path = SYSTEMS_DIRECTORY) -> dict:
    """The parameters of ``case``'s paper-EKF twin: the same plant under systems/paper.ssd."""
    parameters = {k: v for k, v in case.parameters.items()}
    parameters.update(system_plant_parameters(case.system, systems))
    return parameters


def run_one(system: str, parameters: dict, stop_time: float) -> tuple[dict, dict]:
    """One run here, in this process (the short acceptance checks of tests/system/test_realism.py;
    the study sends every run to the run processes): its figures of merit and the series the
    figures need."""
    simulation = CoSimulation(read_ssd(SYSTEMS_DIRECTORY / f"{system}.ssd"), stop_time=stop_time,
                              parameters=parameters)
    cpu = time.process_time()
    result = simulation.run()
    cpu = time.process_time() - cpu
    if not result.ok:
        raise RuntimeError(f"{system} {parameters}: {result.error}")
    return measure(result, cpu, stop_time)


def analyse(task: RunTask, result: RunResult, wall: float, cpu: float) -> RunReport:
    """The study's analysis of a run, in the run's process: its figures of merit, and the
    NEES series (the ensemble's) or, for a case's first seed and its twin
    (``keep_timeseries``), every series the figures need."""
    spec = task.spec
    if not result.ok:
        return failed(spec, f"{task.experiment.system}: {result.error}", wall=wall)
    stop_time = task.experiment.stop_time
    metrics, series = measure(result, cpu, float(result.column("time")[-1]) if stop_time is None else stop_time)
    kept = (series if spec.keep_timeseries else {"nees": series["nees"]}) | consistency_arrays(result)
    return RunReport(spec.index, spec.run_id, "ok", metrics=metrics, arrays=kept, wall_time_s=wall)


def measure(result: RunResult, cpu: float, stop_time: float) -> tuple[dict, dict]:
    """A complete run's figures of merit (``cpu``: its CPU time, s; ``stop_time``: its
    end, s) and the series the figures need."""
    t = result.column("time")
    error = position_error(result)
    after = t >= min(AFTER_S, 0.5 * stop_time) - 1e-9     # (a short run: its second half)
    settle = settling_time(t, error)
    nees, full = nees_series(result)
    figures = {"time": t, "error": error, "nees": nees}
    for source in ("plant", "estimator"):
        for a in "xy":
            figures[f"{source}.{a}"] = result.column(f"{source}.{a}")
    figures["guidance.x_d"], figures["guidance.y_d"] = result.column("guidance.x_d"), result.column("guidance.y_d")
    for column in result.columns:
        if column.startswith(("estimator.log_", "estimator.sigma_", "estimator.current_", "estimator.gyro_",
                              "estimator.compass_", "estimator.force_", "plant.current_true",
                              "plant.gyro_bias_true", "plant.compass_bias_true")):
            figures[column] = result.column(column)
    metrics = {
        "rms_after_100_m": float(np.sqrt(np.mean(error[after] ** 2))),
        "settling_time_s": settle,
        "max_error_after_15_s_m": float(np.max(error[t >= SETTLED_BY_S])) if (t >= SETTLED_BY_S).any() else None,
        "final_error_m": float(error[-1]),
        "ekf_xy_rms_m": float(np.sqrt(np.mean((result.column("estimator.x") - result.column("plant.x")) ** 2
                                              + (result.column("estimator.y") - result.column("plant.y")) ** 2))),
        "nees_mean": float(np.mean(nees[1:])), "nees_max": float(np.max(nees[1:])),
        "nees_in_band": nees_run_fractions(nees[1:], NEES_DIM).inside,
        "nees_covariance": "full" if full else "diagonal",
        "wall_time_s": result.wall_time_s, "cpu_time_s": cpu, "steps": result.steps,
    }
    if "estimator.nis_dim" in result.columns:
        dim = result.column("estimator.nis_dim")[1:]
        metrics["nis_per_measurement"] = float(np.sum(result.column("estimator.nis")[1:]) / max(np.sum(dim), 1))
    return metrics, figures


def _aggregate(case: Case, runs: list[dict]) -> dict:
    rms = [r["rms_after_100_m"] for r in runs]
    settle = [r["settling_time_s"] for r in runs]
    row = {"case": case.name, "system": f"systems/{case.system}.ssd", "seeds": len(runs),
           "rms_after_100_mean_m": float(np.mean(rms)), "rms_after_100_worst_m": float(np.max(rms)),
           "settling_worst_s": None if any(s is None for s in settle) else float(max(settle)),
           "max_error_after_15_s_worst_m": float(max(r["max_error_after_15_s_m"] for r in runs)),
           "nees_mean": float(np.mean([r["nees_mean"] for r in runs])),
           "nees_worst_run_max": float(max(r["nees_max"] for r in runs)),
           "wall_time_mean_s": float(np.mean([r["wall_time_s"] for r in runs])),
           "cpu_time_mean_s": float(np.mean([r["cpu_time_s"] for r in runs])),
           "target_rms_m": case.target_rms_m}
    if "nis_per_measurement" in runs[0]:
        row["nis_per_measurement"] = float(np.mean([r["nis_per_measurement"] for r in runs]))
    verdicts = []
    if case.target_rms_m is not None:
        verdicts.append(row["rms_after_100_worst_m"] <= case.target_rms_m)
    if case.settle_by_s is not None:
        verdicts.append(row["settling_worst_s"] is not None and row["settling_worst_s"] <= case.settle_by_s)
    if case.system != "paper" and not case.draw_initial_error:
        verdicts.append(row["nees_worst_run_max"] < 3 * NEES_DIM)     # the acceptance: NEES below 3n
    row["verdicts"] = verdicts
    return row


#: The ensemble NEES must be inside its per-instant 95 % band this share of the time: on the
#: matched twin, where the plant is a draw of the filter's model ...
MATCHED_NEES_INSIDE = 0.90
#: ... and on the realistic plant, which is not (Bar-Shalom et al. 2001, section 5.4.2).
REALISTIC_NEES_INSIDE = 0.80


def case_row(case: Case, runs: list[dict], kept: list[dict], twin: dict | None) -> tuple[dict, np.ndarray]:
    """``case``'s row of the table (its seeds' metrics ``runs``, the arrays each kept, the
    paper-EKF twin's metrics) and the ensemble-average NEES series.  The consistency
    verdict is per instant: the share of the time the ensemble NEES is inside its band."""
    row = _aggregate(case, runs)
    row["runs"] = runs
    nees_all = [k["nees"] for k in kept]
    ensemble = np.mean(nees_all, axis=0)
    row["nees_ensemble_max"] = float(np.max(ensemble[1:]))
    row["consistency"] = ensemble_report(nees_all, NEES_DIM, [nis_run(k) for k in kept])
    row["nees_ensemble_band_95"] = tuple(row["consistency"]["nees_band_95"])
    row["nees_covariance"] = runs[0]["nees_covariance"]
    inside = row["consistency"]["nees"]["inside"]
    if case.draw_initial_error:
        row["verdicts"].append(inside >= MATCHED_NEES_INSIDE)
    elif case.system == "realistic":
        row["verdicts"].append(inside >= REALISTIC_NEES_INSIDE)
    verdicts = row.pop("verdicts")
    row["pass"] = all(verdicts) if verdicts else None
    if twin is not None:
        row["paper_ekf"] = twin
    return row, ensemble


def summary(rows: list[dict], stop_time: float) -> dict:
    """summary.json: every case's row, and the realistic run's cost over the paper run's."""
    found = {"stop_time_s": stop_time, "cases": rows}
    paper = next((r for r in rows if r["case"] == "paper"), None)
    realistic = next((r for r in rows if r["case"] == "realistic"), None)
    if paper and realistic:
        found["realistic_over_paper_wall_time"] = realistic["wall_time_mean_s"] / paper["wall_time_mean_s"]
        found["realistic_over_paper_cpu_time"] = realistic["cpu_time_mean_s"] / paper["cpu_time_mean_s"]
    return found


def system_plant_parameters(system: str, systems: Path = SYSTEMS_DIRECTORY) -> dict:
    """The plant bindings a system file makes beyond systems/paper.ssd's, as overrides
    for the paper-EKF twin (the same plant, with the paper's estimator)."""
    if system == "paper":
        return {}
    bound = next(c for c in read_ssd(systems / f"{system}.ssd").components if c.name == "plant")
    paper = next(c for c in read_ssd(systems / "paper.ssd").components if c.name == "plant")
    return {f"plant.{k}": v for k, (_, v) in bound.parameters.items() if paper.parameters.get(k, (None, None))[1] != v}


def _f(value, digits: int = 3) -> str:
    return "never" if value is None else f"{value:.{digits}f}"


def _share(fractions: dict) -> str:
    return " / ".join(f"{100 * fractions[k]:.0f} %" for k in ("inside", "above", "below"))


def _white(row: dict) -> str:
    """How many of the case's sensor sets pass the NIS whiteness test, of those tested."""
    tested = [s["whiteness"]["white"] for s in row["consistency"].get("nis_per_sensor", {}).values()
              if s.get("whiteness")]
    return f"{sum(tested)} of {len(tested)}" if tested else "-"


def table(rows: list[dict], summary: dict) -> str:
    lines = ["| case | system | seeds | true error RMS t >= 100 s, mean / worst [m] | target | settling worst [s] "
             "| max error after 15 s, worst [m] | NEES (n = 12): run mean / worst run max (3n = 36) "
             "| NEES ensemble per instant: in band / over / under [95 % band] | NIS per measurement | NIS white (sensor sets) | paper EKF, same plant: RMS [m] "
             "| wall time per run [s] | verdict |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        band = r["nees_ensemble_band_95"]
        twin = r.get("paper_ekf")
        verdict = {True: "pass", False: "FAIL", None: ""}[r["pass"]]
        lines.append(
            f"| {r['case']} | {r['system']} | {r['seeds']} | {_f(r['rms_after_100_mean_m'])} / "
            f"{_f(r['rms_after_100_worst_m'])} | {'' if r['target_rms_m'] is None else '<= %.2f' % r['target_rms_m']} "
            f"| {_f(r['settling_worst_s'], 2)} | {_f(r['max_error_after_15_s_worst_m'])} "
            f"| {r['nees_mean']:.1f} / {r['nees_worst_run_max']:.1f}"
            f"{' (diagonal P)' if r.get('nees_covariance') == 'diagonal' else ''} "
            f"| {_share(r['consistency']['nees'])} [{band[0]:.1f}, {band[1]:.1f}] "
            f"| {_f(r.get('nis_per_measurement'), 2) if 'nis_per_measurement' in r else '-'} | {_white(r)} "
            f"| {_f(twin['rms_after_100_m']) if twin else '-'} | {r['wall_time_mean_s']:.2f} | {verdict} |")
    ratio = summary.get("realistic_over_paper_wall_time")
    if ratio is not None:
        lines.append("")
        lines.append(f"Mean 300 s realistic run over the paper run, in this study (the runs' mean wall times, "
                     f"not paired): wall {ratio:.2f}, CPU {summary['realistic_over_paper_cpu_time']:.2f} (target "
                     "<= 1.5 wall); paired measurement: results/benchmarks/adaptive_ekf.md.")
    return "\n".join(lines) + "\n"
