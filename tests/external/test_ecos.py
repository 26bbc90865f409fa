"""Every system file the toolkit ships, in an independent master: Ecos (the ecospy
package's command line, a C++ host of FMI 2.0 with a fixed-step Jacobi algorithm),
against ``subjugator run --algorithm jacobi`` of the same .ssp.

Ecos writes six decimals, so its values are ours to 5e-7; every output of every
system must agree to 1e-6 (in its SI unit) at every communication point, which
includes the position to 1e-6 m.  Ecos returns zeros with no error when the FMUs'
Python cannot import numpy: each run must first be shown to have moved the vehicle.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from helpers import subjugator
from subjugator.external.ecos import binaries_directory, run_ecos, tbb_missing
from subjugator.external.libcosim import angle_signals
from subjugator.external.ssp_tools import agreement, jacobi_run
from subjugator.paths import SYSTEMS_DIRECTORY
from subjugator.ssp.package import open_system, write_ssp_package

SHIPPED = sorted(SYSTEMS_DIRECTORY.glob("*.ssd"))
STOP_TIME = 5.0            # s: 500 communication steps of each system
TOLERANCE = 1e-6           # m in position, and each output in its SI unit
POSITION = ("plant.x", "plant.y", "plant.z")


def test_ecos_is_set_up() -> None:
    """What `make setup` provides (python -m subjugator.external.ecos): the wheel, its
    exec bits and libtbb12."""
    folder = binaries_directory()
    assert folder is not None, "ecospy is not installed (it is in the test extra of pyproject.toml)"
    assert not tbb_missing(), "libtbb.so.12 is missing: run `make setup` (python -m subjugator.external.ecos)"


def test_every_shipped_system_is_checked() -> None:
    assert {p.stem for p in SHIPPED} >= {"paper", "realistic", "adaptive", "dvl", "truth_feedback"}


@pytest.mark.parametrize("system", SHIPPED, ids=lambda p: p.stem)
def test_ecos_agrees_with_our_jacobi_run(system: Path, tmp_path: Path) -> None:
    package = write_ssp_package(system, tmp_path / f"{system.stem}.ssp")
    with open_system(package) as structure:
        start, step, angles = structure.start_time, structure.step_size, angle_signals(structure)
    ours = jacobi_run(package, tmp_path / "jacobi", STOP_TIME)
    theirs = run_ecos(package, tmp_path / "ecos", STOP_TIME, step)
    travelled = np.abs(theirs.data[:, [theirs.columns.index(n) for n in POSITION]]).max(axis=0)
    assert np.all(np.isfinite(travelled)) and travelled.max() > 0.1, (
        f"Ecos's position never left 0 ({dict(zip(POSITION, travelled))}): did its FMUs run?")
    tolerance = TOLERANCE
    verdict = agreement(ours, theirs, start, step, round((STOP_TIME - start) / step), angles, tolerance)
    assert verdict["points_compared"] >= 500 and verdict["outputs_compared"] > 50
    for name in POSITION:
        assert verdict["max_abs_difference"][name] <= tolerance, (name, verdict["max_abs_difference"][name])
    print(f"{system.stem}: position {max(verdict['max_abs_difference'][n] for n in POSITION):.2g} m, "
          f"largest {verdict['worst_max_abs_difference']:.2g} in {verdict['worst_signal']}")
    assert verdict["status"] == "ok", (f"{verdict['worst_signal']} differs by "
                                       f"{verdict['worst_max_abs_difference']:.3g} at t = {verdict['worst_time_s']} s")


def test_ssp_tools_gives_a_verdict_and_exits_nonzero_when_ecos_differs(tmp_path: Path) -> None:
    """Ecos's six decimals leave up to 5e-7: ok at the default tolerance, differs at 1e-9."""
    for tolerance, verdict, code in ((None, "ok", 0), ("1e-9", "differs", 1)):
        out = tmp_path / verdict
        done = subjugator("ssp-tools", "--stop-time", "1", "--out", str(out),
                          *(("--tolerance", tolerance) if tolerance else ()))
        assert done.returncode == code, done.stdout + done.stderr
        line = next(line for line in done.stdout.splitlines() if line.startswith("ecos:"))
        assert line.startswith(f"ecos: {verdict}: largest difference "), line
        assert " at t = " in line and "(tolerance " in line
