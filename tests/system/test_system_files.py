"""`subjugator run` reads a system from an .ssd or an .ssp alike, resolves FMUs relative
to the system file, and a copy of a project system elsewhere still finds the built FMUs."""
from __future__ import annotations

import shutil
from pathlib import Path

from helpers import subjugator

from subjugator.engine.cosimulation import component_fmu
from subjugator.paths import FMU_DIRECTORY, PAPER_SYSTEM
from subjugator.project_fmus import project_fmus
from subjugator.ssp import read_ssd


def _run(out: Path, *args: str):
    done = subjugator("run", "--no-plots", "--stop-time", "2", "--tracking-bound", "inf", "--out", str(out), *args)
    assert done.returncode == 0, done.stderr
    return done


def test_an_ssp_package_runs_as_its_ssd_does(tmp_path: Path) -> None:
    package = tmp_path / "elsewhere" / "paper.ssp"
    assert subjugator("ssp-package", "--out", str(package)).returncode == 0
    _run(tmp_path / "from_ssp", "--system", str(package))
    _run(tmp_path / "from_ssd")
    assert (tmp_path / "from_ssp" / "timeseries.csv").read_bytes() == \
        (tmp_path / "from_ssd" / "timeseries.csv").read_bytes()


def test_a_copied_system_file_finds_the_built_fmus_with_one_notice(tmp_path: Path) -> None:
    copy = Path(shutil.copy(PAPER_SYSTEM, tmp_path / "my_paper.ssd"))
    done = _run(tmp_path / "out", "--system", str(copy))
    notices = [line for line in done.stderr.splitlines() if "notice" in line]
    assert len(notices) == 1 and "guidance, controller, plant, estimator" in notices[0], done.stderr


def test_only_a_library_given_to_the_engine_finds_the_built_fmus(tmp_path: Path) -> None:
    """The engine alone knows no project: a copied file's FMUs are where it says; the
    project's library (what the command line passes) finds the built ones."""
    system = read_ssd(shutil.copy(PAPER_SYSTEM, tmp_path / "my_paper.ssd"))
    plant = system.component("plant")
    assert component_fmu(system, plant) == (tmp_path.parent / "build" / "fmus" / "SubjugatorPlant.fmu", False)
    assert component_fmu(system, plant, project_fmus()) == (FMU_DIRECTORY / "SubjugatorPlant.fmu", True)


def test_a_package_that_is_not_one_is_refused(tmp_path: Path) -> None:
    bogus = tmp_path / "bogus.ssp"
    bogus.write_text("not a zip")
    done = subjugator("run", "--no-plots", "--system", str(bogus), "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    assert done.stderr.strip().startswith(f"subjugator run: {bogus}: not a readable SSP package")
