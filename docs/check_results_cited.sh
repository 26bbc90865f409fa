#!/bin/sh
# Every file under results/ that a page cites is tracked by git.
#
#   sh docs/check_results_cited.sh        (from the checkout's root; exit 1 on a miss)
#
# Pages: README.md, docs/**/*.md, results/**/*.md, and the tests (a test that reads
# a committed result needs it in git); not CHANGELOG.md, which names files that are gone.  A cite is a path
# "results/..." anywhere, or, inside results/<folder>/, a path relative to the page
# (`sign_function/metrics.json`, ![..](fig.png)).  Files that the commands write
# again and git does not keep (run folders, time series, logs, per-run tables) may
# be named without being tracked: names under runs/, or with a placeholder (<id>, *).
exec python3 - "$@" <<'EOF'
import os
import re
import subprocess
import sys
from pathlib import Path

REGENERATED = {"timeseries.parquet", "timeseries.csv", "fmu_log.txt", "timing.csv", "table.csv",
               "stderr.txt", "outcome.json", "path.csv"}
FILE = r"[A-Za-z0-9_.\-/<>*]+"
tracked = set(subprocess.run(["git", "ls-files", "results"], capture_output=True, text=True,
                             check=True).stdout.split())
folders = {str(Path(f).parent) for f in tracked} | {str(p) for f in tracked for p in Path(f).parents}


def exists(path: str) -> bool:
    path = path.rstrip("/").rstrip(".,;:)")
    return path in tracked or path in folders


def found_below(folder: Path, rel: str) -> bool:
    """A name relative to a results page: the page's folder or any folder below it holds it."""
    rel = rel.rstrip("/")
    return any(f == f"{folder}/{rel}" or f.startswith(f"{folder}/") and f.endswith(f"/{rel}")
               for f in tracked | folders)


def excused(path: str) -> bool:
    return ("/runs/" in f"/{path}/" or any(c in path for c in "<*") or Path(path).name in REGENERATED)


pages = [Path("README.md"), *Path("docs").rglob("*.md"),
         *(Path(f) for f in tracked if f.endswith(".md")), *Path("tests").rglob("*.py")]
missing, checked = [], 0
for page in (p for p in pages if p.exists()):
    text = page.read_text(encoding="utf-8")
    if page.suffix == ".py":      # REPO / "results" / "paper" / "metrics.json"
        text += "\n".join("results/" + "/".join(re.findall(r'"([^"]+)"', m))
                          for m in re.findall(r'"results"((?:\s*/\s*"[^"]+")+)', text))
    cites = set(re.findall(r"(?<![\w/.])(results/" + FILE + ")", text))
    if page.parts[0] == "results" and page.suffix == ".md":
        here = page.parent
        for rel in re.findall(r"`(" + FILE + r")`|\]\((" + FILE + r")\)", text):
            rel = rel[0] or rel[1]
            if rel.startswith(("results/", "/", ".venv", "docs/", "fmus/", "orchestration/",
                               "systems/", "tests/", "benchmarks/", "examples/", "inputs/", "build/")):
                continue
            if rel.startswith(".") and not rel.startswith("../"):
                continue        # `.md`, `.ssp`: a suffix, not a file
            if "/" in rel or re.search(r"\.(png|json|md|csv|txt|parquet)$", rel):
                target = os.path.normpath(here / rel)
                if not (exists(target) or found_below(here, rel) or excused(rel)):
                    missing.append(f"{page}: {rel} (relative to {here}/)")
                checked += 1
    for cite in sorted(cites):
        cite = cite.rstrip(".,;:)")
        checked += 1
        if not exists(cite) and not excused(cite):
            missing.append(f"{page}: {cite}")
print(f"{checked} cites of results/ checked in {len(pages)} pages; {len(tracked)} files tracked")
for line in missing:
    print("not tracked:", line)
sys.exit(1 if missing else 0)
EOF
