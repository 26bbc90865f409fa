"""``subjugator sweep``: run a grid of parameter values over a system, in parallel.

Each run is its own process (``python -m orchestration.cli run ... --no-plots``)
because pythonfmu FMUs do not unload cleanly within one; the sweep itself only
starts processes, waits for them and collects their metrics.  Runs execute on
local worker threads (``--workers N``, each waiting on one child process) or on
a Dask distributed cluster (``--scheduler ADDRESS``; the workers must see this
repository and the output directory at the same paths).

Grid keys:

* ``component.variable=v1,v2,...``: a parameter, passed on as ``--set``;
* ``a.x+b.y=v1,v2``: several parameters that take the same value together
  (e.g. the three linear PD gains);
* ``component=alias,...``: the FMU of a component, passed on as ``--replace``;
  the aliases are CONTROLLER_ALIASES (``smc``, ``pd``), anything else is a path.

Results in DIR: table.csv and table.md, one row per run in grid order (the
first ``--grid`` varies slowest, seeds fastest), with its parameters, status,
reason if failed, and metrics.  They hold no wall times and no paths, so the
same grid gives the same table bit for bit whichever executor and worker count
ran it; wall times go to timing.csv.  With ``--seeds N`` every grid point runs
over plant.seed = 0..N-1 and summary.csv/.md give the mean and the sample
standard deviation (ddof = 1) of every metric over its successful runs.
"""
from __future__ import annotations

import argparse
import csv
import itertools
import json
import math
import os
import shlex
import statistics
import subprocess
import sys
import threading
import time as clock
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from orchestration.build.fmus import DEFAULT_DESTINATION
from orchestration.paths import REPO
from orchestration.engine.cosimulation import ALGORITHMS
from orchestration.ssp.structure import SystemFileError
from orchestration.studies.run_summary import METRIC_NAMES, summarise_run
from orchestration.paths import PAPER_SYSTEM

#: Controller FMU aliases a grid value may name, as files of --fmu-dir.
CONTROLLER_ALIASES = {"smc": "SubjugatorSMC.fmu", "pd": "SubjugatorPD.fmu"}
#: The metrics of metrics.json that the table keeps, then this module's own.
RUN_METRICS = ("iae_m_s", "itae_m_s2", "settling_time_s", "final_position_error_m",
               "max_abs_thrust_N", "thrust_total_variation_N_per_s", "ekf_xy_error_rms_m",
               "ekf_xy_error_max_m", "steps")
METRICS = RUN_METRICS + METRIC_NAMES
SEED_KEY = "plant.seed"


@dataclass(frozen=True)
class GridAxis:
    """One ``--grid`` option: the names it sets and its values, in order."""

    key: str                 # as written, the table's column name
    names: tuple[str, ...]   # component.variable, or a component name (replacement)
    values: tuple[str, ...]


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs, picklable for Dask."""

    index: int
    run_id: str
    settings: tuple[tuple[str, str], ...]     # (grid key, value) for the table
    command: tuple[str, ...]
    run_dir: str
    keep_timeseries: bool = False


@dataclass
class RunOutcome:
    index: int
    run_id: str
    status: str                       # "ok" or "failed"
    reason: str
    metrics: dict = field(default_factory=dict)
    wall_time_s: float = 0.0


def parse_grid(items: list[str]) -> list[GridAxis]:
    """``--grid`` options to axes; a clear error for anything malformed."""
    axes = []
    for item in items:
        key, sep, values = item.partition("=")
        key = key.strip()
        names = tuple(n.strip() for n in key.split("+"))
        listed = tuple(v.strip() for v in values.split(",") if v.strip())
        if not sep or not key or not all(names) or not listed:
            raise SystemFileError(f"--grid {item!r}: expected NAME=V1,V2,... (NAME: component.variable, "
                                  "a+b for names that move together, or a component for its FMU)")
        if any("." not in n for n in names) and len(names) > 1:
            raise SystemFileError(f"--grid {item!r}: a component's FMU cannot be linked with '+'")
        axes.append(GridAxis(key, names, listed))
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise SystemFileError(f"--grid: a key is given twice among {', '.join(keys)}")
    return axes


def resolve_fmu(value: str, fmu_dir: Path) -> Path:
    """An alias of CONTROLLER_ALIASES in ``fmu_dir``, or a path."""
    if value in CONTROLLER_ALIASES:
        return (fmu_dir / CONTROLLER_ALIASES[value]).resolve()
    return Path(value).resolve()


def plan(axes: list[GridAxis], seeds: int | None, *, system: Path, out: Path, fmu_dir: Path,
         stop_time: float | None, step: float | None, fixed: list[str],
         keep: list[dict[str, str]], algorithm: str | None = None) -> list[RunSpec]:
    """The runs of the grid, in grid order, each with its full command line."""
    if seeds is not None and any(SEED_KEY in a.names for a in axes):
        raise SystemFileError(f"--seeds and --grid {SEED_KEY} both set the noise seed; use one")
    combos = list(itertools.product(*[a.values for a in axes]))
    seed_values = [str(s) for s in range(seeds)] if seeds is not None else [None]
    specs = []
    width = max(4, len(str(len(combos) * len(seed_values) - 1)))
    for combo in combos:
        for seed in seed_values:
            index = len(specs)
            run_id = f"r{index:0{width}d}"
            run_dir = out / "runs" / run_id
            settings = [(a.key, v) for a, v in zip(axes, combo)]
            command = [sys.executable, "-m", "orchestration.cli", "run", "--system", str(system),
                       "--no-plots", "--out", str(run_dir)]
            if stop_time is not None:
                command += ["--stop-time", repr(stop_time)]
            if step is not None:
                command += ["--step", repr(step)]
            if algorithm is not None:
                command += ["--algorithm", algorithm]
            for item in fixed:
                command += ["--set", item]
            for axis, value in zip(axes, combo):
                for name in axis.names:
                    if "." in name:
                        command += ["--set", f"{name}={value}"]
                    else:
                        command += ["--replace", f"{name}={resolve_fmu(value, fmu_dir)}"]
            if seed is not None:
                settings.append((SEED_KEY, seed))
                command += ["--set", f"{SEED_KEY}={seed}"]
            keep_series = any(all(dict(settings).get(k) == v for k, v in want.items()) for want in keep)
            specs.append(RunSpec(index, run_id, tuple(settings), tuple(command), str(run_dir),
                                 keep_series))
    return specs


def _failure_reason(run_dir: Path, stderr: str, code: int) -> str:
    """The run's own error (metrics.json), else the last line it printed, without paths."""
    reason = ""
    metrics_file = run_dir / "metrics.json"
    if metrics_file.is_file():
        reason = str(json.loads(metrics_file.read_text()).get("error") or "")
    if not reason:
        lines = [line for line in stderr.strip().splitlines() if line.strip()]
        reason = lines[-1] if lines else f"exit code {code}"
    return " ".join(reason.replace(str(run_dir), "<run>").split())


def _child_environment() -> dict[str, str]:
    """One BLAS thread per run unless the user says otherwise: the sweep's
    parallelism is across runs, and the runs' matrices are 12 x 12 at most."""
    env = dict(os.environ)
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(name, "1")
    return env


def execute(spec: RunSpec) -> RunOutcome:
    """One run: its process, then its metrics.  Never raises: a failure is an outcome."""
    run_dir = Path(spec.run_dir)
    start = clock.perf_counter()
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        done = subprocess.run(list(spec.command), cwd=REPO, capture_output=True, text=True,
                              env=_child_environment())
        (run_dir / "stderr.txt").write_text(done.stderr, encoding="utf-8")
        metrics: dict = {}
        metrics_file = run_dir / "metrics.json"
        if metrics_file.is_file():
            recorded = json.loads(metrics_file.read_text())
            metrics = {k: recorded.get(k) for k in RUN_METRICS}
        metrics.update(summarise_run(run_dir, spec.keep_timeseries))
        wall = clock.perf_counter() - start
        if done.returncode != 0:
            return RunOutcome(spec.index, spec.run_id, "failed",
                              _failure_reason(run_dir, done.stderr, done.returncode), metrics, wall)
        return RunOutcome(spec.index, spec.run_id, "ok", "", metrics, wall)
    except Exception as error:  # a broken run must not stop the sweep
        return RunOutcome(spec.index, spec.run_id, "failed", f"{type(error).__name__}: {error}", {},
                          clock.perf_counter() - start)


class Progress:
    """A plain-text progress line on stderr: done, running, failed, ETA."""

    def __init__(self, total: int, stream=sys.stderr) -> None:
        self.total, self.stream = total, stream
        self.done = self.failed = self.running = 0
        self.start = clock.perf_counter()
        self.lock = threading.Lock()
        self.interactive = hasattr(stream, "isatty") and stream.isatty()

    def started(self) -> None:
        with self.lock:
            self.running += 1
            self._show()

    def finished(self, outcome: RunOutcome, running: int | None = None) -> None:
        with self.lock:
            self.done += 1
            self.failed += outcome.status != "ok"
            self.running = max(0, self.running - 1) if running is None else running
            self._show(outcome)

    def _show(self, outcome: RunOutcome | None = None) -> None:
        elapsed = clock.perf_counter() - self.start
        eta = elapsed / self.done * (self.total - self.done) if self.done else math.nan
        width = 30
        filled = int(width * self.done / self.total) if self.total else width
        line = (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} done, "
                f"{self.running} running, {self.failed} failed, "
                f"ETA {'?' if math.isnan(eta) else _duration(eta)}")
        if self.interactive:
            self.stream.write("\r" + line + ("\n" if self.done == self.total else ""))
        elif outcome is not None:
            note = "" if outcome.status == "ok" else f" ({outcome.run_id} failed: {outcome.reason})"
            self.stream.write(line + note + "\n")
        self.stream.flush()


def _duration(seconds: float) -> str:
    minutes, secs = divmod(int(round(seconds)), 60)
    return f"{minutes}m{secs:02d}s" if minutes else f"{secs}s"


def run_local(specs: list[RunSpec], workers: int, progress: Progress) -> list[RunOutcome]:
    def task(spec: RunSpec) -> RunOutcome:
        progress.started()
        return execute(spec)

    outcomes = []
    with ThreadPoolExecutor(max_workers=workers) as pool:
        for future in as_completed([pool.submit(task, s) for s in specs]):
            outcome = future.result()
            progress.finished(outcome)
            outcomes.append(outcome)
    return outcomes


def run_dask(specs: list[RunSpec], scheduler: str, progress: Progress) -> list[RunOutcome]:
    from distributed import Client, as_completed as dask_completed

    with Client(scheduler) as client:
        slots = sum(client.nthreads().values()) or 1
        progress.running = min(slots, len(specs))
        futures = client.map(execute, specs, pure=False)
        outcomes = []
        for future in dask_completed(futures):
            outcome = future.result()
            outcomes.append(outcome)
            progress.finished(outcome, running=min(slots, len(specs) - len(outcomes)))
    return outcomes


# ------------------------------------------------------------------ tables
def _cell(value: object) -> str:
    """Shortest round-trip text of a value: identical inputs, identical bytes."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def table_rows(specs: list[RunSpec], outcomes: list[RunOutcome]) -> tuple[list[str], list[list[str]]]:
    by_index = {o.index: o for o in outcomes}
    keys = [k for k, _ in specs[0].settings] if specs else []
    header = ["run"] + keys + ["status", "reason"] + list(METRICS)
    rows = []
    for spec in specs:
        outcome = by_index[spec.index]
        rows.append([spec.run_id] + [v for _, v in spec.settings] + [outcome.status, outcome.reason]
                    + [_cell(outcome.metrics.get(m)) for m in METRICS])
    return header, rows


def summary_rows(specs: list[RunSpec], outcomes: list[RunOutcome]) -> tuple[list[str], list[list[str]]]:
    """Mean and sample std of every metric per grid point, over its successful seeds."""
    by_index = {o.index: o for o in outcomes}
    groups: dict[tuple, list[RunOutcome]] = {}
    for spec in specs:
        point = tuple((k, v) for k, v in spec.settings if k != SEED_KEY)
        groups.setdefault(point, []).append(by_index[spec.index])
    keys = [k for k, _ in next(iter(groups))] if groups else []
    header = keys + ["runs", "failed"] + [f"{m}_{s}" for m in METRICS for s in ("mean", "std")]
    rows = []
    for point, members in groups.items():
        row = [v for _, v in point] + [str(len(members)), str(sum(o.status != "ok" for o in members))]
        for metric in METRICS:
            values = [float(o.metrics[metric]) for o in members
                      if o.status == "ok" and o.metrics.get(metric) is not None]
            mean = statistics.fmean(values) if values else None
            std = statistics.stdev(values) if len(values) > 1 else None
            row += [_cell(mean), _cell(std)]
        rows.append(row)
    return header, rows


def write_table(header: list[str], rows: list[list[str]], csv_path: Path, title: str) -> None:
    with open(csv_path, "w", newline="", encoding="utf-8") as handle:
        csv.writer(handle, lineterminator="\n").writerows([header] + rows)
    lines = [f"# {title}", "", "| " + " | ".join(header) + " |",
             "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in rows]
    csv_path.with_suffix(".md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def write_results(out: Path, specs: list[RunSpec], outcomes: list[RunOutcome], seeds: bool,
                  about: dict) -> None:
    """table.csv/.md (and summary.csv/.md) are free of paths, commands and wall
    times, so they compare bit for bit; sweep.json and timing.csv hold the rest."""
    header, rows = table_rows(specs, outcomes)
    write_table(header, rows, out / "table.csv", "Sweep: one row per run (command in sweep.json)")
    by_index = {o.index: o for o in outcomes}
    with open(out / "timing.csv", "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(["run", "wall_time_s"])
        writer.writerows([[s.run_id, f"{by_index[s.index].wall_time_s:.3f}"] for s in specs])
    if seeds:
        header, rows = summary_rows(specs, outcomes)
        write_table(header, rows, out / "summary.csv",
                    "Sweep: mean and sample std (ddof 1) over seeds per grid point, successful runs")
    (out / "sweep.json").write_text(json.dumps(about, indent=2) + "\n", encoding="utf-8")


# --------------------------------------------------------------------- CLI
def _keep_filters(items: list[str]) -> list[dict[str, str]]:
    filters = []
    for item in items:
        pairs = {}
        for part in item.split(","):
            key, sep, value = part.partition("=")
            if not sep:
                raise SystemFileError(f"--keep-timeseries {item!r}: expected KEY=VALUE[,KEY=VALUE]")
            pairs[key.strip()] = value.strip()
        filters.append(pairs)
    return filters


def command_sweep(args: argparse.Namespace) -> int:
    command = "subjugator " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    axes = parse_grid(args.grid)
    if args.seeds is not None and args.seeds < 1:
        raise SystemFileError(f"--seeds {args.seeds}: must be at least 1")
    if args.workers is not None and args.workers < 1:
        raise SystemFileError(f"--workers {args.workers}: must be at least 1")
    workers = args.workers or os.cpu_count() or 1
    out = Path(args.out).resolve()
    system = Path(args.system).resolve()
    if not system.is_file():
        raise SystemFileError(f"--system {args.system}: no such file")
    specs = plan(axes, args.seeds, system=system, out=out, fmu_dir=Path(args.fmu_dir),
                 stop_time=args.stop_time, step=args.step, fixed=args.set,
                 keep=_keep_filters(args.keep_timeseries), algorithm=args.algorithm)
    out.mkdir(parents=True, exist_ok=True)
    progress = Progress(len(specs))
    if args.scheduler:
        outcomes = run_dask(specs, args.scheduler, progress)
    else:
        outcomes = run_local(specs, workers, progress)
    elapsed = clock.perf_counter() - progress.start
    write_results(out, specs, outcomes, args.seeds is not None, {
        "command": command, "executor": f"dask {args.scheduler}" if args.scheduler else "local",
        "workers": None if args.scheduler else workers, "runs": len(specs),
        "failed": sum(o.status != "ok" for o in outcomes), "wall_time_s": elapsed})
    if not args.no_plots and any("plant.hydro_scale" in a.names for a in axes):
        from orchestration.studies.figures import write_sweep_figures
        write_sweep_figures(out, command)
    failed = sum(o.status != "ok" for o in outcomes)
    print(f"{out / 'table.csv'}: {len(specs)} runs, {failed} failed, {elapsed:.1f} s")
    return 0


def register(commands) -> None:
    sweep = commands.add_parser("sweep", help="run a grid of parameter values, in parallel")
    sweep.add_argument("--grid", action="append", required=True, metavar="NAME=V1,V2,...",
                       help="a grid axis: component.variable, a+b (move together), or a component "
                            "and FMU aliases (controller=smc,pd); repeatable, first varies slowest")
    sweep.add_argument("--system", default=str(PAPER_SYSTEM), help="SSP system structure file (.ssd)")
    sweep.add_argument("--stop-time", type=float, default=None, help="s; default: the system's")
    sweep.add_argument("--step", type=float, default=None, help="communication step, s")
    sweep.add_argument("--algorithm", choices=ALGORITHMS, default=None,
                       help="master algorithm of every run (default: subjugator run's, gauss-seidel)")
    sweep.add_argument("--set", action="append", default=[], metavar="COMPONENT.VARIABLE=VALUE",
                       help="a parameter for every run (repeatable)")
    sweep.add_argument("--seeds", type=int, default=None, metavar="N",
                       help=f"repeat every grid point over {SEED_KEY} = 0..N-1; writes summary.csv")
    sweep.add_argument("--workers", type=int, default=None,
                       help="local parallel runs (default: the number of cores)")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on this Dask distributed scheduler instead of local processes")
    sweep.add_argument("--fmu-dir", default=str(DEFAULT_DESTINATION),
                       help="where the FMU aliases (smc, pd) are found")
    sweep.add_argument("--keep-timeseries", action="append", default=[], metavar="KEY=V[,KEY=V]",
                       help="keep the full timeseries.csv of the runs that match (repeatable)")
    sweep.add_argument("--no-plots", action="store_true", help="skip the figures")
    sweep.add_argument("--out", required=True, help="output directory")
    sweep.set_defaults(handler=command_sweep)
