"""What a newcomer waits for: installing the toolkit, and its first run against a later one.

Two measurements, each in a fresh venv whose dependencies pip resolves from its index
as a user's ``pip install`` does:

* **the wheel** (``make wheel``'s: kernels compiled in, repaired to a manylinux tag):
  the time of ``pip install``, then the whole process of the default ``subjugator run``
  twice from an empty folder.  The first builds the FMUs into the data folder (no kernel
  may compile: the wheel carries them); the ratio first / later is the figure of merit
  (at most 2);
* **the sdist** (``make sdist``'s): the time of ``pip install`` of it, which compiles
  every kernel, in parallel, and whether every kernel's twin is then installed (at most
  5 minutes on 2 cores).

Wall times depend on the machine's load, which is recorded beside them
(benchmarks/machine.py).  Writes ``install.json`` and ``install.md`` into ``--out``:

    python -m benchmarks.install --out results/benchmarks [--wheel W] [--sdist S] [--skip-sdist]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import venv
from pathlib import Path

from benchmarks.machine import describe
from subjugator.build.kernels import find_kernels
from subjugator.paths import FMU_SOURCES_DIRECTORY, REPO

#: The ratio a first run may cost against a later one.
FIRST_RUN_RATIO_LIMIT = 2.0
#: What installing the sdist may take on 2 cores, in seconds.
SDIST_INSTALL_LIMIT_S = 300.0


def _timed(command: list[str], **options) -> tuple[subprocess.CompletedProcess, float, float]:
    """``command``'s result, its wall time and the CPU time of its process tree, in seconds."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, **options)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return done, wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _checked(done: subprocess.CompletedProcess, what: str) -> None:
    if done.returncode != 0:
        raise SystemExit(f"benchmarks.install: {what} failed (exit {done.returncode}): "
                         f"{(done.stderr or done.stdout).strip().splitlines()[-1:]}")


def _built(target: str, pattern: str) -> Path:
    """``make target``'s product in dist/."""
    _checked(subprocess.run(["make", target], cwd=REPO, capture_output=True, text=True), f"make {target}")
    (product,) = sorted((REPO / "dist").glob(pattern))
    return product


def _fresh_venv(root: Path) -> Path:
    venv.create(root, with_pip=True)
    return root / "bin" / "python"


def measure_wheel(wheel: Path, root: Path) -> dict:
    python = _fresh_venv(root / "wheel-venv")
    install, install_s, _ = _timed([str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                                    str(wheel)])
    _checked(install, "pip install of the wheel")
    work = root / "empty-folder"
    work.mkdir()
    env = {**os.environ, "SUBJUGATOR_HOME": str(root / "home")}
    env.pop("SUBJUGATOR_KERNELS", None)
    script = str(python.parent / "subjugator")
    first, first_s, first_cpu = _timed([script, "run", "--out", "first"], cwd=work, env=env)
    later, later_s, later_cpu = _timed([script, "run", "--out", "later"], cwd=work, env=env)
    log = (work / "first" / "fmu_log.txt").read_text(encoding="utf-8") if (work / "first").is_dir() else ""
    return {
        "wheel": wheel.name, "pip_install_s": round(install_s, 2),
        "first_run": {"exit": first.returncode, "wall_s": round(first_s, 2), "cpu_s": round(first_cpu, 2),
                      "built_fmus": "first use: building" in first.stderr,
                      "compiled_a_kernel": "compiling" in first.stderr and "kernel" in first.stderr},
        "later_run": {"exit": later.returncode, "wall_s": round(later_s, 2), "cpu_s": round(later_cpu, 2)},
        "first_over_later": round(first_s / later_s, 3),
        "python_kernels_in_fmus": "runs on the Python source" in log,
    }


def measure_sdist(sdist: Path, root: Path) -> dict:
    python = _fresh_venv(root / "sdist-venv")
    install, install_s, install_cpu = _timed([str(python), "-m", "pip", "install", "-v",
                                              "--disable-pip-version-check", str(sdist)])
    _checked(install, "pip install of the sdist")
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('platlib'))"],
                               capture_output=True, text=True, check=True).stdout.strip())
    # A kernel's twin is named by its source's hash: the same names as the checkout's.
    expected = {k.twin.relative_to(FMU_SOURCES_DIRECTORY).as_posix() for k in find_kernels()}
    installed = {p.relative_to(site / "subjugator" / "fmus").as_posix()
                 for p in (site / "subjugator" / "fmus").rglob("*.so")}
    compile_lines = [line.split("subjugator: kernel ", 1)[1] for line in (install.stdout + install.stderr).splitlines()
                     if "subjugator: kernel " in line and "compiled in" in line]
    return {"sdist": sdist.name, "pip_install_s": round(install_s, 2), "pip_install_cpu_s": round(install_cpu, 2),
            "kernels_expected": sorted(expected), "kernels_missing": sorted(expected - installed),
            "kernel_compiles": compile_lines}


def report(result: dict) -> str:
    machine = result["machine"]
    lines = ["# Installing the toolkit, and its first run", "",
             f"Made by `python -m benchmarks.install --out results/benchmarks` on {machine['cpu_model']}, "
             f"{machine['logical_cores']} logical cores, Python {machine['python']}; load average at the start "
             f"{machine['load_average_1_5_15_min'][0]:.1f} (other processes lengthen every wall time).", ""]
    wheel = result.get("wheel")
    if wheel:
        verdict = "met" if wheel["first_over_later"] <= FIRST_RUN_RATIO_LIMIT else "NOT met"
        lines += ["## The wheel", "",
                  f"`pip install {wheel['wheel']}` into a fresh venv (dependencies from the index): "
                  f"{wheel['pip_install_s']:.1f} s.", "",
                  "| `subjugator run` (default, with figures), from an empty folder | exit | wall (s) | CPU (s) |",
                  "|---|---|---|---|",
                  f"| first (builds the FMUs) | {wheel['first_run']['exit']} | {wheel['first_run']['wall_s']:.2f} | "
                  f"{wheel['first_run']['cpu_s']:.2f} |",
                  f"| later | {wheel['later_run']['exit']} | {wheel['later_run']['wall_s']:.2f} | "
                  f"{wheel['later_run']['cpu_s']:.2f} |", "",
                  f"First / later: **{wheel['first_over_later']:.2f}** (limit {FIRST_RUN_RATIO_LIMIT:g}: {verdict}). "
                  f"A kernel compiled at first use: {'yes' if wheel['first_run']['compiled_a_kernel'] else 'no'}; "
                  f"FMUs on Python kernels: {'yes' if wheel['python_kernels_in_fmus'] else 'no'}.", ""]
    sdist = result.get("sdist")
    if sdist:
        verdict = "met" if sdist["pip_install_s"] <= SDIST_INSTALL_LIMIT_S and not sdist["kernels_missing"] else "NOT met"
        lines += ["## The sdist", "",
                  f"`pip install {sdist['sdist']}` into a fresh venv: **{sdist['pip_install_s']:.1f} s** wall, "
                  f"{sdist['pip_install_cpu_s']:.1f} s CPU (limit {SDIST_INSTALL_LIMIT_S:g} s: {verdict}); "
                  f"kernels not installed compiled: {', '.join(sdist['kernels_missing']) or 'none'}.", "",
                  "Each kernel's compile, as setup.py reported it:", ""]
        lines += [f"- {line}" for line in sdist["kernel_compiles"]] + [""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.install", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="folder for install.json and install.md")
    parser.add_argument("--wheel", type=Path, help="a built wheel (default: make wheel)")
    parser.add_argument("--sdist", type=Path, help="a built sdist (default: make sdist)")
    parser.add_argument("--skip-sdist", action="store_true", help="measure the wheel only")
    options = parser.parse_args(argv)
    result = {"machine": describe()}
    with tempfile.TemporaryDirectory(prefix="subjugator-install-") as directory:
        root = Path(directory)
        result["wheel"] = measure_wheel(options.wheel or _built("wheel", "subjugator_fmi-*.whl"), root)
        print(json.dumps(result["wheel"]), flush=True)
        if not options.skip_sdist:
            result["sdist"] = measure_sdist(options.sdist or _built("sdist", "subjugator_fmi-*.tar.gz"), root)
            print(json.dumps({k: v for k, v in result["sdist"].items() if k != "kernel_compiles"}), flush=True)
    options.out.mkdir(parents=True, exist_ok=True)
    (options.out / "install.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    (options.out / "install.md").write_text(report(result), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
