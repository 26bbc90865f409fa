"""The in-process loop (orchestration/engine/inprocess.py), the yardstick of the FMI boundary's
cost in benchmarks/: it must compute exactly what the master computes through the FMUs,
or the ratio it measures compares different work."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from subjugator.catalog import model_class
from subjugator.engine.inprocess import InProcessSimulation
from subjugator.errors import ConfigurationError
from subjugator.reports.files import read_timeseries
from subjugator.ssp import read_ssd
from subjugator.paths import PAPER_SYSTEM
from subjugator.project_fmus import project_model_class

from helpers import subjugator

STOP = 3.0   # s: 300 steps, enough for the closed loop to move every signal


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_same_columns_and_bits_as_the_master(tmp_path: Path, algorithm: str) -> None:
    """Same columns in the same order, and every value equal to the last bit (the
    master writes 17 significant digits), for both stepping algorithms."""
    done = subjugator("run", "--no-plots", "--stop-time", str(STOP), "--tracking-bound", "inf",
                      "--algorithm", algorithm,
                      "--set", "plant.hydro_scale=1.3", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    master = read_timeseries(tmp_path / "timeseries.csv")
    result = InProcessSimulation(read_ssd(PAPER_SYSTEM), model_classes=project_model_class, stop_time=STOP, algorithm=algorithm,
                                 parameters={"plant.hydro_scale": 1.3}).run()
    assert result.ok, result.error
    assert result.columns == master.columns
    assert result.data.shape == master.data.shape == (301, len(master.columns))
    moving = np.ptp(master.data, axis=0) > 0
    assert moving.sum() > 40, "the comparison must cover signals that change"
    np.testing.assert_array_equal(result.data, master.data)


def test_unknown_parameter_is_named() -> None:
    with pytest.raises(ConfigurationError, match=r"plant\.no_such_thing"):
        InProcessSimulation(read_ssd(PAPER_SYSTEM), model_classes=project_model_class, stop_time=0.1,
                            parameters={"plant.no_such_thing": 1.0}).prepare()


def test_a_run_without_slave_classes_says_which_component_lacks_one() -> None:
    with pytest.raises(ConfigurationError, match=r"component 'guidance': no slave class for \S+\.fmu"):
        InProcessSimulation(read_ssd(PAPER_SYSTEM), stop_time=0.1).prepare()


def test_unknown_model_identifier_lists_the_known_ones() -> None:
    with pytest.raises(ConfigurationError, match="SubjugatorPlant"):
        model_class("NoSuchFmu")


def test_refused_initialisation_ends_the_run_with_the_models_reason() -> None:
    """A non-finite parameter is refused at initialisation; the run reports it and keeps no rows."""
    result = InProcessSimulation(read_ssd(PAPER_SYSTEM), model_classes=project_model_class, stop_time=0.1,
                                 parameters={"plant.hydro_scale": float("nan")}).run()
    assert not result.ok
    assert "plant" in str(result.error) and "hydro_scale" in str(result.error)
    assert len(result.data) == 0
