"""Every shipped system in the independent masters: `subjugator ssp-tools` on each
systems/*.ssd, one table of verdicts (results/ssp_tools/README.md).

    python -m subjugator.external.ssp_tools_survey --out results/ssp_tools [--stop-time 20]

Each system is packed as an .ssp and run to the stop time by our master (Jacobi, as
the other tools), by Ecos's command line and by OMSimulator's (``OMSimulator`` on PATH,
built from its public source: docs/ssp_tools.md); every shared output is compared on
the communication grid against the tolerance.  A tool that is not installed is said to
be so, not counted as agreeing.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

from subjugator.paths import REPO
from subjugator.ssp.package import write_ssp_package

from .ssp_tools import DEFAULT_TOLERANCE, compare_tools

SYSTEMS = REPO / "systems"
TOOLS = ("ecos", "omsimulator")


def survey(out: Path, stop_time: float, tolerance: float) -> dict:
    """The ssp-tools report of every shipped system, by its name."""
    reports = {}
    with tempfile.TemporaryDirectory(prefix="ssp_tools_survey_") as scratch:
        for system in sorted(SYSTEMS.glob("*.ssd")):
            work = Path(scratch) / system.stem
            work.mkdir()
            package = work / "system.ssp"
            write_ssp_package(system, package)
            started = time.perf_counter()
            report = compare_tools(package, work, stop_time, tolerance)
            report["wall_time_s"] = round(time.perf_counter() - started, 1)
            report["system"] = f"systems/{system.name}"
            reports[system.stem] = report
            print(f"{system.stem}: " + ", ".join(f"{t} {report['tools'][t]['status']}" for t in TOOLS),
                  flush=True)
    return reports


def _cell(outcome: dict) -> str:
    if outcome["status"] == "incomplete":
        return (f"incomplete, no verdict: {outcome['error'][:120]} (largest difference "
                f"{outcome['worst_max_abs_difference']:.2g})").replace("|", "/")
    if outcome["status"] in ("ok", "differs"):
        return (f"{outcome['status']}: {outcome['worst_max_abs_difference']:.2g} "
                f"({outcome['worst_signal']}, t = {outcome['worst_time_s']:g} s)")
    return f"{outcome['status']} {outcome.get('error', '')}".strip().replace("|", "/")[:160]


def readme(summary: dict) -> str:
    rows = ["| system | outputs compared | Ecos 0.7 (command line) | OMSimulator (command line) |",
            "|---|---|---|---|"]
    for name, report in summary["systems"].items():
        tools = report["tools"]
        compared = max((o.get("outputs_compared", 0) for o in tools.values()), default=0)
        rows.append(f"| `{name}` | {compared} | {_cell(tools['ecos'])} | {_cell(tools['omsimulator'])} |")
    verdicts = [o["status"] for r in summary["systems"].values() for o in r["tools"].values()]
    incomplete = verdicts.count("incomplete")
    return "\n".join([
        "# Our master against two independent SSP masters", "",
        f"Written by `{summary['command']}` on {summary['date']} ({summary['platform']}, "
        f"{summary['cpu_count']} CPUs).", "",
        f"Every shipped system (`systems/*.ssd`), packed as an .ssp, run for {summary['stop_time_s']:g} s by our "
        "master (Jacobi, the other tools' algorithm), by Ecos's command line and by OMSimulator's; every "
        "output the tools share compared at every communication point.  A cell is the verdict against the "
        f"tolerance {summary['tolerance']:g} (each output in its SI unit), the largest difference, its "
        "output and time.  Ecos writes its CSV with 7 significant digits, so 5e-7 is its rounding; "
        "OMSimulator's own results carry full precision.", "",
        *rows, "",
        f"Verdicts: {verdicts.count('ok')} ok, {verdicts.count('differs')} differ, {incomplete} incomplete, "
        f"{len(verdicts) - verdicts.count('ok') - verdicts.count('differs') - incomplete} other, "
        f"of {len(verdicts)}.  Incomplete: the tool reported errors and ran on without part of the "
        "system (OMSimulator's commit refuses ssv:String parameters, so a mission system runs its "
        "default mission there); its difference is no verdict on our master.", "",
        "OMSimulator was built from its public source (docs/ssp_tools.md says how) and put on PATH; the "
        "suite cannot build it (over 30 minutes of compilation), so this table is the record of that "
        "comparison, and `tests/external/test_ecos.py` checks every system against Ecos in the suite.", "",
        "Full reports: `agreement.json` in this directory.", ""])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="results/ssp_tools")
    parser.add_argument("--stop-time", type=float, default=20.0, help="s")
    parser.add_argument("--tolerance", type=float, default=DEFAULT_TOLERANCE)
    args = parser.parse_args()
    out = REPO / args.out
    out.mkdir(parents=True, exist_ok=True)
    systems = survey(out, args.stop_time, args.tolerance)
    options = "" if args.stop_time == 20.0 else f" --stop-time {args.stop_time:g}"
    summary = {"command": f"python -m subjugator.external.ssp_tools_survey --out {args.out}{options}",
               "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "platform": platform.platform(),
               "cpu_count": os.cpu_count(), "stop_time_s": args.stop_time, "tolerance": args.tolerance,
               "systems": systems}
    (out / "agreement.json").write_text(json.dumps(summary, indent=1, default=str) + "\n", encoding="utf-8")
    (out / "README.md").write_text(readme(summary), encoding="utf-8")
    print(out / "README.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
