"""``subjugator build``'s output folders: a build elsewhere keeps its FMI 3.0 FMUs beside
its FMI 2.0 ones, never in the checkout's build/fmus3, whose FMUs must stay the FMI 3.0
forms of build/fmus (tests/fmu/test_fmi3_fmus.py compares their GUIDs)."""
from __future__ import annotations

import argparse
from pathlib import Path

from subjugator.cli.build import fmi3_directory
from subjugator.paths import FMU3_DIRECTORY, FMU_DIRECTORY


def _args(out: Path, out3: Path | None = None) -> argparse.Namespace:
    return argparse.Namespace(out=str(out), out3=None if out3 is None else str(out3))


def test_the_default_build_writes_the_checkouts_fmi3_folder() -> None:
    assert fmi3_directory(_args(FMU_DIRECTORY)) == FMU3_DIRECTORY


def test_a_build_elsewhere_writes_its_fmi3_fmus_beside_its_fmi2_ones(tmp_path: Path) -> None:
    assert fmi3_directory(_args(tmp_path / "fmus")) == tmp_path / "fmus3"
    assert fmi3_directory(_args(tmp_path / "fmus", tmp_path / "other")) == tmp_path / "other"
