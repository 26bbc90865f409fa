"""The toolkit as users install it: a wheel built from the checkout, installed into a
fresh venv, run from a folder that is not the checkout.  It builds its FMUs and system
files on first use into the user's data folder, never into site-packages.

The fresh venv takes the pinned dependencies from the project's venv (a .pth file), so
that the test installs only our wheel and needs no network beyond building it."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

from orchestration.build.native import wrapper
from orchestration.catalog import FMU_SOURCES
from orchestration.paths import REPO


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> dict:
    root = tmp_path_factory.mktemp("installed")
    wheels = root / "wheels"
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--wheel-dir",
                            str(wheels), str(REPO)], capture_output=True, text=True, timeout=600)
    assert built.returncode == 0, built.stderr
    (wheel,) = wheels.glob("subjugator_fmi-*.whl")
    environment = root / "venv"
    venv.create(environment, with_pip=False)
    site = Path(sysconfig.get_path("purelib", vars={"base": str(environment)}))
    (site / "project_dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    python = environment / "bin" / "python"
    done = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                           str(wheel)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    home = root / "home"
    env = {**os.environ, "SUBJUGATOR_HOME": str(home), "SUBJUGATOR_KERNELS": "python"}  # no Pythran: fast
    work = root / "elsewhere"
    work.mkdir()
    return {"python": python, "script": environment / "bin" / "subjugator", "home": home, "env": env,
            "work": work, "site": site}


def _run(installed: dict, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(installed["script"]), *args], cwd=installed["work"], env=installed["env"],
                          capture_output=True, text=True, timeout=600)


def test_the_wheel_holds_the_sources_and_no_compiled_or_built_files(installed) -> None:
    package = installed["site"] / "orchestration"
    shipped = {p.name for p in (package / "build" / "native").iterdir()}
    assert {p.name for p in wrapper.sources()} <= shipped       # every .cpp and .hpp of the wrapper
    assert not list(installed["site"].glob("fmus/**/*.so")) and not (installed["site"] / "build").exists()


def test_an_installed_toolkit_runs_from_anywhere_building_its_fmus_once(installed) -> None:
    first = _run(installed, "run", "--stop-time", "2", "--tracking-bound", "inf", "--no-plots", "--out", "first")
    assert first.returncode == 0, first.stderr
    assert f"first use: building the {len(FMU_SOURCES)} FMUs into" in first.stderr
    home = installed["home"]
    assert sorted(p.name for p in (home / "build" / "fmus").glob("*.fmu")) == sorted(
        f"{s.model_identifier}.fmu" for s in FMU_SOURCES)
    assert (home / "systems" / "paper.ssd").is_file()
    metrics = json.loads((installed["work"] / "first" / "metrics.json").read_text())
    assert metrics["status"] == "ok" and metrics["steps"] == 200
    again = _run(installed, "run", "--stop-time", "2", "--tracking-bound", "inf", "--no-plots", "--replace",
                 "controller=pd", "--out", "again")
    assert again.returncode == 0 and "first use" not in again.stderr, again.stderr
    assert _run(installed, "--version").stdout.startswith("subjugator 1.")


def test_build_writes_into_the_data_folder_not_site_packages(installed) -> None:
    done = _run(installed, "build", "--no-compile")
    assert done.returncode == 0, done.stderr
    assert all(Path(line).is_relative_to(installed["home"]) for line in done.stdout.split())


def test_the_api_of_an_installed_toolkit(installed) -> None:
    code = "from orchestration import api; r = api.simulate('paper', stop_time=1); print(r.ok, r.metrics['steps'])"
    done = subprocess.run([str(installed["python"]), "-c", code], cwd=installed["work"], env=installed["env"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0 and done.stdout.split() == ["True", "100"], done.stderr
