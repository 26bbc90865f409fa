"""The toolkit as users install it: a platform wheel built from the checkout (as
``make wheel`` builds it, auditwheel's repair included), installed into a fresh venv,
run from a folder that is not the checkout.  It installs one import package,
``subjugator``, carries every kernel and the FMI wrapper compiled, and builds its FMUs
and system files on first use into the user's data folder, never into site-packages,
compiling nothing.

The wheel is built in the checkout, as pip builds a local folder: the kernels' twins
that ``make build`` compiled (cached by content hash beside their sources) go into
it as they are, and only a missing one compiles.  The fresh venv takes the pinned
dependencies from the project's venv (a .pth file), so that the test installs only
our wheel."""
from __future__ import annotations

import ast
import json
import os
import resource
import subprocess
import sys
import sysconfig
import time
import venv
import zipfile
from pathlib import Path

import pytest

from subjugator.build.kernels import find_kernels
from subjugator.build.native import wrapper
from subjugator.catalog import FMU_SOURCES
from subjugator.paths import FMU_SOURCES_DIRECTORY, REPO

#: The import names the wheel must not install (the repository's folder names).
FOLDER_NAMES = ("orchestration", "fmus")
EXAMPLES = ("api_tour.ipynb", "api_tour.py")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel of ``make wheel``: pip wheel, then auditwheel repair."""
    root = tmp_path_factory.mktemp("wheel")
    compiled = {k: v for k, v in os.environ.items() if k != "SUBJUGATOR_KERNELS"}   # =python: a pure wheel
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--wheel-dir",
                            str(root / "unrepaired"), str(REPO)], capture_output=True, text=True, timeout=1200,
                           env=compiled)
    assert built.returncode == 0, built.stderr
    (unrepaired,) = (root / "unrepaired").glob("subjugator_fmi-*.whl")
    repaired = subprocess.run([sys.executable, "-m", "auditwheel", "repair", "--patcher", "none",
                               "--wheel-dir", str(root), str(unrepaired)], capture_output=True, text=True,
                              timeout=300)
    assert repaired.returncode == 0, repaired.stderr
    (wheel,) = root.glob("subjugator_fmi-*.whl")
    return wheel


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> dict:
    root = tmp_path_factory.mktemp("installed")
    environment = root / "venv"
    venv.create(environment, with_pip=False)
    site = Path(sysconfig.get_path("platlib", vars={"platbase": str(environment), "base": str(environment)}))
    (site / "project_dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    python = environment / "bin" / "python"
    done = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                           str(wheel)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    home = root / "home"
    # pythran: every kernel must load its compiled twin, or the FMU fails (fmus/common/compiled.py).
    env = {**os.environ, "SUBJUGATOR_HOME": str(home), "SUBJUGATOR_KERNELS": "pythran"}
    work = root / "elsewhere"
    work.mkdir()
    return {"python": python, "script": environment / "bin" / "subjugator", "home": home, "env": env,
            "work": work, "site": site}


def _run(installed: dict, *args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([str(installed["script"]), *args], cwd=installed["work"], env=env or installed["env"],
                          capture_output=True, text=True, timeout=600)


def _python(installed: dict, code: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(installed["python"]), "-c", code], cwd=installed["work"], env=installed["env"],
                          capture_output=True, text=True, timeout=600)


def _package_files(installed: dict) -> set[Path]:
    return {p for p in (installed["site"] / "subjugator").rglob("*") if "__pycache__" not in p.parts}


def _timed(installed: dict, *args: str) -> tuple[subprocess.CompletedProcess, float, float]:
    """A `subjugator` run, its wall time and the CPU time of its process tree (the
    compilers it waits for included), both in seconds."""
    cpu = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = _run(installed, *args)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return done, wall, (after.ru_utime - cpu.ru_utime) + (after.ru_stime - cpu.ru_stime)


@pytest.fixture(scope="module")
def first_use(installed) -> dict:
    """The installation's first `subjugator run` (it builds the FMUs) and a later one, timed."""
    before = _package_files(installed)
    first, first_wall, first_cpu = _timed(installed, "run", "--stop-time", "2", "--tracking-bound", "inf", "--no-plots", "--out", "first")
    later, later_wall, later_cpu = _timed(installed, "run", "--stop-time", "2", "--tracking-bound", "inf", "--no-plots", "--out", "later")
    print(f"first subjugator run {first_wall:.2f} s ({first_cpu:.2f} s CPU), "
          f"a later one {later_wall:.2f} s ({later_cpu:.2f} s CPU)")
    return {"first": first, "later": later, "added_to_package": _package_files(installed) - before}


def _imported_top_levels(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_bytes())):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_no_module_imports_the_folder_names() -> None:
    """In the checkout ``fmus`` and ``orchestration`` also import (the checkout is on
    sys.path), as second copies of modules that an installed toolkit does not have:
    every import goes through ``subjugator``."""
    folders = ("orchestration", "fmus", "tests", "benchmarks", "examples")
    offenders = sorted(str(p.relative_to(REPO)) for folder in folders for p in (REPO / folder).rglob("*.py")
                       if "__pycache__" not in p.parts and _imported_top_levels(p) & set(FOLDER_NAMES))
    assert not offenders, offenders


def test_the_wheel_installs_one_import_package_subjugator(wheel) -> None:
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
        (top_level,) = [n for n in names if n.endswith(".dist-info/top_level.txt")]
        declared = archive.read(top_level).decode().split()
    tops = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert tops == {"subjugator"} and declared == ["subjugator"], (tops, declared)
    assert "subjugator/fmus/common/compiled.py" in names and "subjugator/api.py" in names


def test_the_wheel_is_a_manylinux_wheel_for_this_python(wheel) -> None:
    interpreter = f"cp{sys.version_info.major}{sys.version_info.minor}"
    python_tag, abi_tag, platform_tag = wheel.name.removesuffix(".whl").split("-")[-3:]
    assert (python_tag, abi_tag) == (interpreter, interpreter)
    assert platform_tag.startswith("manylinux_") and platform_tag.endswith("_x86_64"), platform_tag


def test_the_wheel_carries_each_kernel_compiled_as_its_source_hashes(wheel) -> None:
    """Each kernel's current twin beside its source, no other compiled file, no FMU."""
    with zipfile.ZipFile(wheel) as archive:
        compiled = {n for n in archive.namelist() if n.endswith((".so", ".pyd"))}
        names = set(archive.namelist())
    expected = {f"subjugator/fmus/{k.twin.relative_to(FMU_SOURCES_DIRECTORY).as_posix()}" for k in find_kernels()}
    expected |= {f"subjugator/build/native/{wrapper.shipped_name(v)}" for v in (2, 3)}   # the FMI wrappers
    assert len(expected) > 1 and compiled == expected
    assert {f"subjugator/build/native/{p.name}" for p in wrapper.sources()} <= names   # every .cpp and .hpp
    assert not [n for n in names if n.endswith(".fmu")]


def test_subjugator_imports_in_the_fresh_venv_and_the_folder_names_do_not(installed) -> None:
    done = _python(installed, "import subjugator.api, subjugator.fmus.common.compiled as c; print(c.__file__)")
    assert done.returncode == 0, done.stderr
    assert Path(done.stdout.strip()).is_relative_to(installed["site"] / "subjugator" / "fmus")
    for name in FOLDER_NAMES:
        refused = _python(installed, f"import {name}")
        assert refused.returncode != 0 and f"No module named '{name}'" in refused.stderr, (name, refused.stderr)


def test_the_examples_are_installed_where_paths_says(installed) -> None:
    done = _python(installed, "from subjugator.paths import EXAMPLES_DIRECTORY; print(EXAMPLES_DIRECTORY)")
    assert done.returncode == 0, done.stderr
    directory = Path(done.stdout.strip())
    assert directory == installed["site"] / "subjugator" / "examples"
    for name in EXAMPLES:
        assert (directory / name).read_bytes() == (REPO / "examples" / name).read_bytes(), name


def test_the_first_run_builds_the_fmus_once_from_the_shipped_kernels(installed, first_use) -> None:
    first, later = first_use["first"], first_use["later"]
    assert first.returncode == 0, first.stderr
    assert f"first use: building the {len(FMU_SOURCES)} FMUs into" in first.stderr
    assert later.returncode == 0 and "first use" not in later.stderr, later.stderr
    home = installed["home"]
    built = sorted((home / "build" / "fmus").glob("*.fmu"))
    assert [p.name for p in built] == sorted(f"{s.model_identifier}.fmu" for s in FMU_SOURCES)
    assert (home / "systems" / "paper.ssd").is_file()
    metrics = json.loads((installed["work"] / "first" / "metrics.json").read_text())
    assert metrics["status"] == "ok" and metrics["steps"] == 200


def test_the_first_run_compiles_no_kernel(installed, first_use) -> None:
    """Nothing was added to the installed package (a compiled kernel would be), the
    FMUs carry the shipped twins, and the run's kernels loaded them (SUBJUGATOR_KERNELS=pythran
    fails a kernel that has none; the FMUs log which run compiled)."""
    assert first_use["first"].returncode == 0, first_use["first"].stderr
    assert not first_use["added_to_package"], sorted(map(str, first_use["added_to_package"]))
    assert not (installed["home"] / "build" / "native").exists(), "the FMI wrapper was compiled at first use"
    shipped_wrapper = (installed["site"] / "subjugator" / "build" / "native" / wrapper.shipped_name()).read_bytes()
    for fmu in (installed["home"] / "build" / "fmus").glob("*.fmu"):
        with zipfile.ZipFile(fmu) as archive:
            assert archive.read(f"binaries/linux64/{fmu.stem}.so") == shipped_wrapper, fmu.name
    shipped = {p.name for p in (installed["site"] / "subjugator" / "fmus").rglob("*.so")}   # the kernels
    carried = set()
    for fmu in (installed["home"] / "build" / "fmus").glob("*.fmu"):
        with zipfile.ZipFile(fmu) as archive:
            carried |= {Path(n).name for n in archive.namelist() if n.startswith("resources/") and n.endswith(".so")}
    assert shipped and carried == shipped
    log = (installed["work"] / "first" / "fmu_log.txt").read_text()
    for role in ("controller", "plant", "estimator"):
        assert f"{role}: compiled kernels:" in log, log
    assert "runs on the Python source" not in log, log


def test_the_api_of_an_installed_toolkit(installed, first_use) -> None:
    code = "from subjugator import api; r = api.simulate('paper', stop_time=1); print(r.ok, r.metrics['steps'])"
    done = _python(installed, code)
    assert done.returncode == 0 and done.stdout.split() == ["True", "100"], done.stderr
    assert _run(installed, "--version").stdout.startswith("subjugator 1.")


def test_build_writes_into_the_data_folder_not_site_packages(installed, first_use) -> None:
    """Last: it rebuilds the FMUs (without twins) in the data folder the runs above used."""
    without_twins = {k: v for k, v in installed["env"].items() if k != "SUBJUGATOR_KERNELS"}
    done = _run(installed, "build", "--no-compile", env=without_twins)
    assert done.returncode == 0, done.stderr
    assert all(Path(line).is_relative_to(installed["home"]) for line in done.stdout.split())
