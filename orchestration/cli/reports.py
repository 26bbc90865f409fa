"""``subjugator plot DIR`` and ``subjugator compare DIR DIR ...``: figures and a metrics
table from runs already on disk."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from subjugator.errors import ConfigurationError

from . import options

#: The metrics the comparison table shows, with their units.
COMPARED_METRICS = (("settling_time_s", "settling, s"), ("iae_m_s", "IAE, m s"), ("itae_m_s2", "ITAE, m s^2"),
                    ("final_position_error_m", "final error, m"), ("max_abs_thrust_N", "max thrust, N"),
                    ("thrust_total_variation_N_per_s", "thrust TV, N/s"), ("ekf_xy_error_rms_m", "EKF x-y RMS, m"))


def command_plot(args: argparse.Namespace) -> int:
    from subjugator.reports.files import find_timeseries, read_timeseries
    from subjugator.reports.plots import write_figures
    directory = Path(args.directory)
    series = read_timeseries(find_timeseries(directory))
    _say_if_decimated(series, directory)
    for figure in write_figures(series, directory, options.invocation()):
        print(figure)
    return 0


def _say_if_decimated(series, directory: Path) -> None:
    """A file written at an output interval holds fewer rows than the run had steps: say so,
    since its figures (the thrust of Figure 6 above all) then show every n-th step only."""
    path = directory / "metrics.json"
    steps = json.loads(path.read_text(encoding="utf-8")).get("steps") if path.is_file() else None
    rows = len(series.data) - 1
    if steps and 0 < rows < steps:
        print(f"subjugator plot: notice: {directory} holds {rows} of the run's {steps} steps (its output interval); "
              "the figures show those rows; rerun with --output-interval 0 for every step", file=sys.stderr)


def command_compare(args: argparse.Namespace) -> int:
    from subjugator.reports.comparison import compare_figure
    from subjugator.reports.files import find_timeseries, read_timeseries, write_json
    runs = [Path(d) for d in args.directories]
    labels = args.label or [d.name or str(d) for d in runs]
    if len(labels) != len(runs):
        raise ConfigurationError(f"--label: {len(labels)} labels for {len(runs)} runs")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    metrics = [_metrics(d) for d in runs]
    figure = compare_figure([read_timeseries(find_timeseries(d)) for d in runs], labels,
                            out / "compare.png", options.invocation())
    table = _table(labels, metrics)
    (out / "compare.md").write_text(table + "\n", encoding="utf-8")
    write_json({"command": options.invocation(), "runs": {label: str(d) for label, d in zip(labels, runs)},
                "metrics": {label: m for label, m in zip(labels, metrics)}}, out / "compare.json")
    print(table)
    print(figure)
    return 0


def _metrics(directory: Path) -> dict:
    path = directory / "metrics.json"
    if not path.is_file():
        raise ConfigurationError(f"{directory}: no metrics.json (not a run's folder?)")
    return json.loads(path.read_text(encoding="utf-8"))


def _table(labels: list[str], metrics: list[dict]) -> str:
    lines = ["| run | " + " | ".join(title for _, title in COMPARED_METRICS) + " |",
             "|---|" + "---|" * len(COMPARED_METRICS)]
    for label, values in zip(labels, metrics):
        cells = [_cell(values.get(key)) for key, _ in COMPARED_METRICS]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _cell(value: object) -> str:
    return "-" if value is None else f"{value:.4g}" if isinstance(value, float) else str(value)


def register(commands) -> None:
    plot = commands.add_parser("plot", help="the figures of a run already on disk (its timeseries file)",
                               formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                               epilog="example: subjugator plot out/scale06")
    plot.add_argument("directory", help="a run's output folder")
    plot.set_defaults(handler=command_plot)
    compare = commands.add_parser("compare", help="overlay runs' paths and errors, and table their metrics",
                                  formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                                  epilog="example: subjugator compare out/smc out/pd --label SMC --label PD")
    compare.add_argument("directories", nargs="+", help="run output folders")
    compare.add_argument("--label", action="append", default=[], help="a label per run, in order (default: folder names)")
    compare.add_argument("--out", default="out/compare", help="where compare.png, compare.md and compare.json go")
    compare.set_defaults(handler=command_compare)
