"""The paper's Figure 3 loop in one process: guidance -> SMC on the estimate -> plant -> estimator.

The stepping is that of the project's master and in-process loop (Gauss-Seidel at a fixed
10 ms step on the master's nanosecond time grid, order guidance, controller, plant,
estimator; the loop is cut at the estimator's output, so the controller sees the estimate
of t with the reference of t+h).  The guidance (``circle_reference``), the sliding-mode
law (``SlidingModeController`` with the default gains) and the paper's EKF
(``ContinuousEKF``, stepped as ``SubjugatorEKF.step`` does) are the copied project code,
unchanged.  ``verify_paper_run.py`` shows that :func:`run` with the defaults reproduces
today's paper run bit for bit.

Evaluation quantities that need the truth (NEES) are computed here, outside the filter.
"""
from __future__ import annotations

import argparse
import json
import time as clock
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

import basepath
from basepath import vehicle, measurement
from fmus.controller.sliding_mode import (ETA, LAMBDA, PHI, UNCERTAINTY_BOUND, SlidingModeController,
                                          SlidingModeGains)
from fmus.estimator.kalman import ContinuousEKF
from adaptive_ekf import AdaptiveEKF, AdaptiveEKFConfig
from plant_effects import EffectsPlant, PlantEffects

HERE = Path(__file__).resolve().parent
ANGLES = (9, 10, 11)


class PaperEKF:
    """Today's estimator: ContinuousEKF with the FMU's defaults, stepped as SubjugatorEKF.step."""

    def __init__(self, initial_state=(0.0,) * 12) -> None:
        nominal = basepath.NOMINAL
        noise = np.array([measurement.NOISE_STD[n] for n in measurement.MEASURED_STATES])
        self.filter = ContinuousEKF(nominal, np.array(basepath.PROCESS_NOISE), noise ** 2,
                                    np.array(initial_state, float), np.diag(basepath.INITIAL_STD ** 2))
        self.allocation = vehicle.VehicleDynamics(nominal).allocation
        self.thrust_max = nominal.thrust_max
        self.names = basepath.STATE_NAMES
        self.last_nis = (0.0, 0)

    def step(self, forces, measured, counters, dvl_velocity, dvl_valid, h) -> None:
        tau = self.allocation @ vehicle.saturate(np.asarray(forces, float), self.thrust_max)
        self.filter.step(tau, measured, h)

    @property
    def state(self) -> np.ndarray:
        return self.filter.state

    @property
    def x(self) -> np.ndarray:
        return self.filter.state

    @property
    def P(self) -> np.ndarray:
        return self.filter.covariance


@dataclass(frozen=True)
class Case:
    """One closed-loop run."""

    name: str = "paper"
    effects: PlantEffects = field(default_factory=PlantEffects)
    estimator: str = "paper"                  # "paper" (today's EKF) or "adaptive"
    ekf: AdaptiveEKFConfig = field(default_factory=AdaptiveEKFConfig)
    initial_offset: tuple | str = (0.0,) * 12  # estimate - truth at t = 0 (12 states), or "draw":
                                              # drawn from the filter's P0 (consistency runs)
    stop_time: float = basepath.STOP_TIME     # s
    step_size: float = basepath.STEP_SIZE     # s
    record_every: int = 1


def make_estimator(case: Case, truth0: np.ndarray):
    if case.estimator == "paper":
        offset = np.zeros(12) if isinstance(case.initial_offset, str) else np.array(case.initial_offset)
        return PaperEKF(truth0 + offset)
    config = case.ekf
    if isinstance(case.initial_offset, str):          # draw the initial error from P0 (seeded)
        probe = AdaptiveEKF(config)
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([case.effects.seed, 99])))
        draw = rng.standard_normal(probe.n) * np.sqrt(np.diag(probe.P))
        initial = truth0 + draw[:12]
        est = AdaptiveEKF(replace(config, initial_state=tuple(initial)))
        # Augmented states whose truth is fixed (the scales: the plant's are nominal) start at a
        # draw about it; those the plant itself draws from the same prior (current, biases)
        # start at the prior mean, or the error would have twice the prior variance.
        for i, name in enumerate(est.names[12:], start=12):
            if name.startswith("log_"):
                est.x[i] += draw[i]
        return est
    return AdaptiveEKF(replace(config, initial_state=tuple(truth0 + np.array(case.initial_offset))))


def truth_vector(estimator, plant: EffectsPlant) -> tuple[np.ndarray, np.ndarray]:
    """The true value of each filter state where it is defined (mask False where it is not).

    A log-scale state's truth is defined when the plant's scales it stands for are one
    number: equal over its DOFs (and, for "both", added mass equal to drag), with no linear
    damping on them (which no scale of the quadratic drag can represent)."""
    names = estimator.names
    t = plant.truth()
    e = plant.effects
    la, ld = t["log_added_mass_scale"], t["log_drag_scale"]
    linear = np.asarray(e.linear_damping) != 0.0
    values, known = np.zeros(len(names)), np.zeros(len(names), bool)
    values[:12], known[:12] = t["state"], True
    scales = {s[0]: s for s in getattr(getattr(estimator, "config", None), "scales", ())}
    for i, n in enumerate(names[12:], start=12):
        if n in scales:
            _, what, dofs = scales[n]
            k = [vehicle.DOF.index(d) for d in dofs]
            pool = ([] if what == "added" else list(ld[k])) + ([] if what == "drag" else list(la[k]))
            ok = np.ptp(pool) < 1e-12 and (what == "added" or not linear[k].any())
            values[i], known[i] = pool[0], bool(ok)
        elif n in ("current_north", "current_east"):
            values[i], known[i] = t["current_ned"][0 if n.endswith("north") else 1], True
        elif n.startswith("gyro_bias_"):
            values[i], known[i] = t["gyro_bias"]["pqr".index(n[-1])], True
        elif n == "compass_bias":
            values[i], known[i] = t["compass_bias"], True
    return values, known


def nees(x: np.ndarray, p: np.ndarray, truth: np.ndarray, index: np.ndarray) -> float:
    error = x[index] - truth[index]
    for k, i in enumerate(index):
        if i in ANGLES:
            error[k] = basepath.wrap_angle(float(error[k]))
    sub = p[np.ix_(index, index)]
    return float(error @ np.linalg.solve(sub, error))


def run(case: Case = Case(), progress: bool = False) -> dict:
    """Run one case; returns the recorded signals (numpy arrays) and the metrics."""
    radius, depth, period = basepath.CIRCLE_RADIUS, basepath.CIRCLE_DEPTH, basepath.CIRCLE_PERIOD
    gains = SlidingModeGains(np.array(LAMBDA, float), np.array(ETA, float), np.array(PHI, float),
                             float(UNCERTAINTY_BOUND))
    controller = SlidingModeController(basepath.NOMINAL, gains)
    plant = EffectsPlant(case.effects)
    estimator = make_estimator(case, plant.state.copy())
    names = estimator.names
    steps = int(round((case.stop_time - 0.0) / case.step_size))
    tick = round(case.step_size * 1e9)
    times = [(k * tick) / 1e9 for k in range(steps + 1)]     # the master's nanosecond grid

    rows = steps // case.record_every + 1
    rec = {"time": np.empty(rows), "desired": np.empty((rows, 6)), "true": np.empty((rows, 12)),
           "estimate": np.empty((rows, len(names))), "sigma": np.empty((rows, len(names))), "variance": np.empty((rows, len(names))),
           "forces": np.empty((rows, 6)), "truth_aug": np.full((rows, len(names)), np.nan),
           "nees_vehicle": np.empty(rows), "nees_all": np.empty(rows), "nis": np.zeros(rows),
           "nis_dim": np.zeros(rows, int)}
    nees_all_index = None

    def record(r: int, t: float, desired_pose: np.ndarray, forces: np.ndarray) -> None:
        nonlocal nees_all_index
        rec["time"][r] = t
        rec["desired"][r] = desired_pose
        rec["true"][r] = plant.state
        rec["estimate"][r] = estimator.x
        rec["variance"][r] = np.diag(estimator.P)
        rec["sigma"][r] = np.sqrt(rec["variance"][r])
        rec["forces"][r] = forces
        truth, known = truth_vector(estimator, plant)
        rec["truth_aug"][r, known] = truth[known]
        if nees_all_index is None:
            nees_all_index = np.nonzero(known)[0]
        rec["nees_vehicle"][r] = nees(estimator.x, estimator.P, truth, np.arange(12))
        rec["nees_all"][r] = nees(estimator.x, estimator.P, truth, nees_all_index)
        rec["nis"][r], rec["nis_dim"][r] = estimator.last_nis

    pose0, _, _ = basepath.circle_reference(times[0], radius, depth, period)
    record(0, times[0], pose0, np.zeros(6))
    estimate = estimator.state.copy()
    estimator_time = 0.0
    wall = clock.perf_counter()
    for k in range(steps):
        t, h = times[k], times[k + 1] - times[k]
        pose, rate, acceleration = basepath.circle_reference(t + h, radius, depth, period)
        forces, _ = controller.compute(estimate, pose, rate, acceleration)
        plant.step(forces, h)
        start = clock.perf_counter()
        estimator.step(forces, plant.measurement, plant.counters, plant.dvl_velocity, plant.dvl_valid, h)
        estimator_time += clock.perf_counter() - start
        estimate = estimator.state.copy()
        if (k + 1) % case.record_every == 0:
            record((k + 1) // case.record_every, times[k + 1], pose, forces)
        if progress and k % 5000 == 0:
            print(f"  t = {t:.0f} s", flush=True)
    rec["wall_time_s"] = clock.perf_counter() - wall
    rec["estimator_step_us"] = 1e6 * estimator_time / steps
    rec["names"] = list(names)
    rec["nees_all_names"] = [names[i] for i in nees_all_index]
    rec["metrics"] = metrics(rec)
    if hasattr(estimator, "nis_log"):
        log = np.array(estimator.nis_log) if estimator.nis_log else np.zeros((0, 3))
        rec["metrics"]["nis_per_dof_mean"] = float(np.sum(log[:, 1]) / np.sum(log[:, 2])) if len(log) else None
        rec["metrics"]["updates"] = int(len(log))
        rec["metrics"]["rejected_updates"] = int(getattr(estimator, "rejected", 0))
    return rec


def settling_time(time: np.ndarray, error: np.ndarray, band: float = 0.5, window_end: float = 100.0):
    """The project's definition (orchestration/reports/metrics.py): earliest time after which
    the error stays below ``band`` up to the end of the first lap."""
    inside = time <= window_end + 1e-9
    outside = np.nonzero((error >= band) & inside)[0]
    if len(outside) == 0:
        return float(time[0])
    last = outside[-1]
    if last + 1 >= len(time) or not inside[last + 1]:
        return None
    return float(time[last + 1])


def metrics(rec: dict) -> dict:
    t = rec["time"]
    true_error = np.linalg.norm(rec["true"][:, 6:9] - rec["desired"][:, :3], axis=1)
    est_xy = np.hypot(rec["estimate"][:, 6] - rec["true"][:, 6], rec["estimate"][:, 7] - rec["true"][:, 7])
    sig_xy = np.hypot(rec["sigma"][:, 6], rec["sigma"][:, 7])
    late = t >= 100.0 - 1e-9
    if not late.any():                       # a short run: the whole of it
        late = np.ones_like(t, bool)
    n_all = len(rec["nees_all_names"])
    out = {
        "true_error_rms_after_100s_m": float(np.sqrt(np.mean(true_error[late] ** 2))),
        "true_error_max_after_100s_m": float(np.max(true_error[late])),
        "true_error_final_m": float(true_error[-1]),
        "settling_time_s": settling_time(t, true_error),
        "max_true_error_after_15s_m": float(np.max(true_error[t >= min(15.0, t[-1])])),
        "estimator_xy_error_rms_m": float(np.sqrt(np.mean(est_xy ** 2))),
        "estimator_xy_error_rms_after_100s_m": float(np.sqrt(np.mean(est_xy[late] ** 2))),
        "estimator_xy_error_final_m": float(est_xy[-1]),
        "estimator_xy_sigma_final_m": float(sig_xy[-1]),
        "nees_vehicle_mean": float(np.mean(rec["nees_vehicle"][1:])),
        "nees_vehicle_max": float(np.max(rec["nees_vehicle"][1:])),
        "nees_all_dim": n_all,
        "nees_all_mean": float(np.mean(rec["nees_all"][1:])),
        "nees_all_max": float(np.max(rec["nees_all"][1:])),
        "estimator_step_us": rec["estimator_step_us"],
        "wall_time_s": rec["wall_time_s"],
    }
    names = rec["names"]
    for i, n in enumerate(names[12:], start=12):
        out[f"final_{n}"] = float(rec["estimate"][-1, i])
        out[f"final_sigma_{n}"] = float(rec["sigma"][-1, i])
    return out


def save(rec: dict, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {k: v for k, v in rec.items() if isinstance(v, np.ndarray)}
    np.savez_compressed(path, names=np.array(rec["names"]), nees_all_names=np.array(rec["nees_all_names"]),
                        **arrays)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("case", nargs="?", default="paper", help="a case name of cases.py, or 'paper'")
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--stop-time", type=float, default=None)
    parser.add_argument("--save", type=Path, default=None, help="write the recorded signals (.npz)")
    args = parser.parse_args()
    import cases
    case = cases.CASES[args.case]() if args.case in cases.CASES else Case()
    if args.seed is not None:
        case = replace(case, effects=replace(case.effects, seed=args.seed))
    if args.stop_time is not None:
        case = replace(case, stop_time=args.stop_time)
    result = run(case, progress=True)
    print(json.dumps(result["metrics"], indent=1))
    if args.save:
        save(result, args.save)
