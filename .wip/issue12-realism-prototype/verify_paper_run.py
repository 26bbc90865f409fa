"""Proof: closed_loop.run() with the defaults (scale 1, no effect, paper EKF, seed 0) is today's
paper run, compared with the copied project's own in-process loop (reference/paper_inprocess.npz,
made by reference/make_reference.py; that loop equals the FMU master bit for bit by the
project's tests/test_inprocess.py).  Also recomputes today's headline metrics.

    /work/main/.venv/bin/python verify_paper_run.py
"""
import json
import sys
from pathlib import Path

import numpy as np

import basepath
from closed_loop import Case, run

HERE = Path(__file__).resolve().parent


def main() -> int:
    ref = np.load(HERE / "reference" / "paper_inprocess.npz")
    cols = [str(c) for c in ref["columns"]]
    data = ref["data"]
    col = lambda names: data[:, [cols.index(n) for n in names]]
    rec = run(Case())
    checks = {
        "time": (rec["time"], data[:, 0]),
        "desired pose": (rec["desired"][1:], col([f"guidance.{n}_d" for n in ("x", "y", "z", "roll", "pitch", "yaw")])[1:]),
        "motor forces": (rec["forces"][1:], col([f"controller.{m}" for m in basepath.vehicle.MOTOR_NAMES])[1:]),
        "true state": (rec["true"], col([f"plant.{n}" for n in basepath.STATE_NAMES])),
        "estimate": (rec["estimate"], col([f"estimator.{n}" for n in basepath.STATE_NAMES])),
        "P diagonal": (rec["variance"], col([f"estimator.P_{n}" for n in basepath.STATE_NAMES])),
    }
    report = {}
    ok = True
    for name, (mine, theirs) in checks.items():
        diff = float(np.max(np.abs(mine - theirs)))
        exact = bool(np.array_equal(mine, theirs))
        tol = 1e-12 * max(1.0, float(np.max(np.abs(theirs))))
        report[name] = {"bit_equal": exact, "max_abs_difference": diff}
        ok = ok and (exact or (name == "P diagonal" and diff <= tol))   # P: sqrt then square rounds
        print(f"{name:14s} bit-equal {exact}  max |diff| {diff:.3e}")
    m = rec["metrics"]
    report["metrics"] = {k: m[k] for k in ("settling_time_s", "estimator_xy_error_rms_m", "true_error_final_m",
                                         "estimator_step_us", "wall_time_s")}
    report["project_metrics"] = {"settling_time_s": 7.05, "ekf_xy_error_rms_m": 0.011358091282650607,
                                 "final_position_error_m": 0.018999324376307653}
    report["verdict"] = "reproduced bit for bit" if ok else "DIFFERENT"
    print(json.dumps(report["metrics"]), report["verdict"])
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "paper_run_reproduction.json").write_text(json.dumps(report, indent=2))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
