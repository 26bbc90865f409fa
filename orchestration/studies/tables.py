"""A sweep's tables: one row per run, and the mean and spread over seeds per grid
point.  They hold no wall times and no paths, so the same grid gives the same
tables bit for bit whichever executor and worker count ran it."""
from __future__ import annotations

import csv
import json
import math
import statistics
from pathlib import Path

from .executors import RUN_METRICS, RunOutcome
from .grid import SEED_KEY, RunSpec
from .run_summary import METRIC_NAMES

METRICS = RUN_METRICS + METRIC_NAMES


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


