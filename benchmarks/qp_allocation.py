"""Solve time of the QP allocation (fmus/controller/qp_allocation.py), against a fresh allocator per call and the kernel's pairs allocation.

    python -m benchmarks.qp_allocation [--steps 20000] [--json FILE] [--markdown FILE]

Two demand sequences at the controller's 100 Hz: ``smooth`` (each DOF a sum of two
sines near its capacity: what a controller asks for from step to step) and ``random``
(independent normal demands, more of them beyond the motors: more active bounds); the
table gives the share of each beyond the motors.  Timed per call, in this interpreter:
``QpAllocator.commands`` (the linear term, DAQP's set-up and solve, the command: the
cost a controller step pays), and DAQP's own solve time and iterations (its ``info``);
a fresh allocator per call (its Hessian formed, then solved), and the pairs allocation,
the compiled kernel's mode 3.
One healthy run, and one with a heave motor dead (the box [0, 0]).  The figures are
microseconds per call: median and 99th percentile; the machine is shared, so the
ratios measured in one run say more than the absolute figures.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("SUBJUGATOR_KERNELS", "pythran")

import numpy as np  # noqa: E402

from benchmarks.machine import describe  # noqa: E402
from subjugator.fmus.common.vehicle import NOMINAL, allocation_matrix  # noqa: E402
from subjugator.fmus.controller.allocation import PAIRS, allocate  # noqa: E402
from subjugator.fmus.controller.qp_allocation import QpAllocator  # noqa: E402

H = 0.01
B = allocation_matrix(NOMINAL)
B_INVERSE = np.linalg.inv(B)
T = float(NOMINAL.thrust_max)
#: Demand amplitudes, N (X Y Z) and N.m (K M N): near each DOF's capacity.
AMPLITUDE = np.array([200.0, 200.0, 200.0, 25.0, 40.0, 40.0])
DEAD_HEAVE = (1.0, 1.0, 1.0, 1.0, 0.0, 1.0)


def demands(kind: str, steps: int, seed: int = 0) -> np.ndarray:
    """The demanded wrenches, one row a step (see the module docstring)."""
    rng = np.random.default_rng(seed)
    if kind == "smooth":
        t = H * np.arange(steps)[:, None]
        w1, w2 = rng.uniform(0.1, 0.5, 6), rng.uniform(0.5, 2.0, 6)
        return AMPLITUDE * (0.8 * np.sin(w1 * t + rng.uniform(0, 6, 6)) + 0.4 * np.sin(w2 * t))
    return rng.normal(0.0, AMPLITUDE, (steps, 6))


def beyond_the_motors(tau: np.ndarray) -> float:
    """The share of demands whose exact allocation B^-1 tau exceeds the limit."""
    return float(np.mean(np.max(np.abs(tau @ B_INVERSE.T), axis=1) > T))


def _percentiles(samples: list[float]) -> dict:
    a = np.asarray(samples) * 1e6
    return {"median_us": round(float(np.median(a)), 1), "p99_us": round(float(np.percentile(a, 99)), 1)}


def time_sequence(tau: np.ndarray, effectiveness=None) -> dict:
    """Per-call times of the QP (whole call and DAQP's solve), of a fresh allocator per
    call on a tenth of the sequence, and of the pairs kernel."""
    qp = QpAllocator(B, T)
    if effectiveness is not None:
        qp.set_effectiveness(effectiveness)
    calls, solves, iterations = [], [], []
    for row in tau:
        start = time.perf_counter()
        qp.commands(row)
        calls.append(time.perf_counter() - start)
        solves.append(qp.last_info["solve_time"])
        iterations.append(qp.last_info["iterations"])
    cold = []
    for row in tau[:: 10]:
        start = time.perf_counter()
        fresh = QpAllocator(B, T)
        if effectiveness is not None:
            fresh.set_effectiveness(effectiveness)
        fresh.commands(row)
        cold.append(time.perf_counter() - start)
    pairs = []
    for row in tau:
        start = time.perf_counter()
        allocate(row, B_INVERSE, T, PAIRS)
        pairs.append(time.perf_counter() - start)
    result = {"call": _percentiles(calls), "fresh_allocator_call": _percentiles(cold),
              "pairs_kernel_call": _percentiles(pairs), "beyond_the_motors": round(beyond_the_motors(tau), 3)}
    result["daqp_solve"] = _percentiles(solves)
    result["daqp_iterations_median"] = float(np.median(iterations))
    result["daqp_iterations_max"] = int(np.max(iterations))
    return result


def markdown(results: dict, command: str) -> str:
    lines = ["# QP allocation: solve time", "", "Measured by", "", f"    {command}", "",
             "(`benchmarks/qp_allocation.py`; its docstring says what is timed).  Targets: median at most",
             "200 us and 99th percentile at most 1 ms for the call.  The machine was shared",
             f"(2 cores; load average {results['machine']['load_average_1_5_15_min'][0]:.1f} at the start),",
             "so the ratios in one row say more than the absolute figures.", "",
             "| sequence | motors | beyond the motors | call: median / p99 us | DAQP solve: median / p99 us "
             "| DAQP iterations: median / max | fresh allocator: median / p99 us | pairs kernel: median / p99 us |",
             "|---|---|---|---|---|---|---|---|"]
    for key, r in results["runs"].items():
        sequence, motors = key.split(" / ")
        solve = r["daqp_solve"]
        lines.append(f"| {sequence} | {motors} | {r['beyond_the_motors']:.0%} | "
                     f"{r['call']['median_us']} / {r['call']['p99_us']} | "
                     f"{solve['median_us']} / {solve['p99_us']} | {r['daqp_iterations_median']:g} / {r['daqp_iterations_max']} | "
                     f"{r['fresh_allocator_call']['median_us']} / {r['fresh_allocator_call']['p99_us']} | "
                     f"{r['pairs_kernel_call']['median_us']} / {r['pairs_kernel_call']['p99_us']} |")
    m = results["machine"]
    lines += ["", f"Machine: {m['cpu_model']}, {m['logical_cores']} logical cores, Python {m['python']}, "
                  f"numpy {m['numpy']}, daqp {results['daqp']}.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--json", default=None)
    parser.add_argument("--markdown", default=None)
    args = parser.parse_args(argv)
    from importlib import metadata
    results = {"machine": describe(), "daqp": metadata.version("daqp"), "steps": args.steps, "runs": {}}
    for kind in ("smooth", "random"):
        tau = demands(kind, args.steps)
        results["runs"][f"{kind} / six healthy"] = time_sequence(tau)
        results["runs"][f"{kind} / front heave motor dead"] = time_sequence(tau, DEAD_HEAVE)
    print(json.dumps(results["runs"], indent=1))
    command = "python -m benchmarks.qp_allocation" + (f" --steps {args.steps}" if args.steps != 20000 else "")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
        command += f" --json {args.json}"
    if args.markdown:
        command += f" --markdown {args.markdown}"
        Path(args.markdown).write_text(markdown(results, command), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
