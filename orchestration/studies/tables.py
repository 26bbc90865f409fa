"""A sweep's tables: one row per run (table.csv), and with --seeds the mean, spread and
95 % Student-t confidence interval over the seeds of each grid point (summary.csv).
They hold no wall times and no paths, so the same grid gives the same tables bit
for bit whichever executor and worker count ran it.  The .csv files keep every
digit (shortest round-trip text); the .md twins round to 4 significant digits."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from .grid import SEED_KEY, RunSpec
from .run_summary import METRIC_NAMES
from .runner import COMPLETE, RUN_METRICS, RunReport
from .stats import CONFIDENCE, spread

METRICS = RUN_METRICS + METRIC_NAMES
#: The statistics summary.csv gives per metric.
STATISTICS = ("n", "mean", "std", "ci95_low", "ci95_high")
#: How a run that did not finish appears (an interrupted sweep; --resume reruns it).
NOT_RUN = "not run: the sweep was interrupted"


def _cell(value: object) -> str:
    """Shortest round-trip text of a value: identical inputs, identical bytes."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def rounded(text: str) -> str:
    """A table.csv cell as table.md shows it: integers as they are, other numbers to 4
    significant digits (fixed-point between 1e-3 and 1e6, trailing zeros dropped), anything
    else unchanged."""
    if not text or text.lstrip("-").isdigit():
        return text
    try:
        value = float(text)
    except ValueError:
        return text
    if value == 0.0 or not math.isfinite(value):
        return f"{value:g}"
    magnitude = math.floor(math.log10(abs(value)))
    if -3 <= magnitude < 6:
        fixed = f"{value:.{max(0, 3 - magnitude)}f}"
        return fixed.rstrip("0").rstrip(".") if "." in fixed else fixed
    return f"{value:.3e}"


def table_rows(specs: list[RunSpec], reports: dict[int, RunReport]) -> tuple[list[str], list[list[str]]]:
    keys = [k for k, _ in specs[0].settings] if specs else []
    header = ["run"] + keys + ["status", "reason"] + list(METRICS)
    rows = []
    for spec in specs:
        report = reports.get(spec.index)
        status, reason, metrics = ((report.status, report.reason, report.metrics) if report
                                   else ("interrupted", NOT_RUN, {}))
        rows.append([spec.run_id] + [v for _, v in spec.settings] + [status, reason]
                    + [_cell(metrics.get(m)) for m in METRICS])
    return header, rows


def summary_rows(specs: list[RunSpec], reports: dict[int, RunReport]) -> tuple[list[str], list[list[str]]]:
    """Per grid point: runs, failed, tracking lost, and per metric over its complete seeds
    (tracking lost included: leaving them out would flatter the point) that have it (n: a
    reaching time needs a run that reaches) the mean, the sample std (ddof 1) and the
    Student-t interval of the mean."""
    groups: dict[tuple, list[RunReport | None]] = {}
    for spec in specs:
        point = tuple((k, v) for k, v in spec.settings if k != SEED_KEY)
        groups.setdefault(point, []).append(reports.get(spec.index))
    keys = [k for k, _ in next(iter(groups))] if groups else []
    header = keys + ["runs", "failed", "tracking_lost"] + [f"{m}_{s}" for m in METRICS for s in STATISTICS]
    rows = []
    for point, members in groups.items():
        ok = [r for r in members if r is not None and r.status in COMPLETE]
        lost = sum(r.status == "tracking_lost" for r in ok)
        row = [v for _, v in point] + [str(len(members)), str(len(members) - len(ok)), str(lost)]
        for metric in METRICS:
            found = spread([float(r.metrics[metric]) for r in ok if r.metrics.get(metric) is not None])
            row += [str(found.count), _cell(found.mean), _cell(found.std), _cell(found.ci_low), _cell(found.ci_high)]
        rows.append(row)
    return header, rows


def write_table(header: list[str], rows: list[list[str]], csv_path: Path, title: str, figures_from: int) -> None:
    """table.csv as computed, and its .md twin with the columns from ``figures_from`` on rounded."""
    with open(csv_path, "w", newline="", encoding="utf-8") as handle:
        csv.writer(handle, lineterminator="\n").writerows([header] + rows)
    lines = [f"# {title}", "", "| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for row in rows:
        cells = row[:figures_from] + [rounded(c) for c in row[figures_from:]]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    csv_path.with_suffix(".md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def write_results(out: Path, specs: list[RunSpec], reports: dict[int, RunReport], seeds: bool,
                  about: dict) -> None:
    """table.csv/.md (and summary.csv/.md) are free of paths, commands and wall
    times, so they compare bit for bit; sweep.json and timing.csv hold the rest."""
    header, rows = table_rows(specs, reports)
    write_table(header, rows, out / "table.csv", "Sweep: one row per run (command in sweep.json)",
                header.index("reason") + 1)
    with open(out / "timing.csv", "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(["run", "wall_time_s"])
        writer.writerows([[s.run_id, f"{reports[s.index].wall_time_s:.3f}" if s.index in reports else ""]
                          for s in specs])
    if seeds:
        header, rows = summary_rows(specs, reports)
        write_table(header, rows, out / "summary.csv",
                    f"Sweep: mean, sample std (ddof 1) and {CONFIDENCE:.0%} Student-t interval of the mean "
                    "over the seeds of each grid point (complete runs, tracking lost included)",
                    header.index("tracking_lost") + 1)
    (out / "sweep.json").write_text(json.dumps(about, indent=2) + "\n", encoding="utf-8")
