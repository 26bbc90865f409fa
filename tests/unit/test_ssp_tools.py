"""What `subjugator ssp-tools` makes of another tool's rows and names before it compares
them with ours, and its verdict; the runs in Ecos itself are tests/external/test_ecos.py."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from subjugator.cli.ssp import verdict_line
from subjugator.engine.result import RunResult
from subjugator.external.ecos import read_ecos_csv
from subjugator.external.omsimulator import our_name
from subjugator.external.ssp_tools import agreement, on_communication_grid

STEP = 0.01


def _run(times, **columns) -> RunResult:
    names = ["time", *columns]
    data = np.column_stack([times, *columns.values()]).astype(float)
    return RunResult(names, data, [], 0.0, len(times) - 1)


def test_a_point_written_twice_and_a_row_just_after_it_are_one_point() -> None:
    """Points 0..3, each written twice (the second after the exchange), a row 1e-11 s
    after point 3, and one past the run: one row per point, the last written of the
    rows at the point itself."""
    times = [0.0, 0.0, 0.01, 0.01, 0.02, 0.02, 0.03, 0.03, 0.03 + 1e-11, 0.04]
    values = [1, 2, 3, 4, 5, 6, 7, 8, 99, 100]
    points, rows = on_communication_grid(_run(times, **{"plant.x": values}), 0.0, STEP, 3)
    assert points.tolist() == [0, 1, 2, 3]
    assert rows.column("plant.x").tolist() == [2, 4, 6, 8]


def test_a_row_off_the_grid_is_not_a_point() -> None:
    points, rows = on_communication_grid(_run([0.0, 0.005, 0.01], **{"plant.x": [1, 2, 3]}), 0.0, STEP, 1)
    assert points.tolist() == [0, 1] and rows.column("plant.x").tolist() == [1, 3]


@pytest.mark.parametrize("theirs, ours", [
    ("subjugator_paper.subjugator_paper.plant.x", "plant.x"),
    ("model.root.estimator.nis_dim", "estimator.nis_dim"),
    ("plant.x", "plant.x"),
    ("model.root.plant.x_dot", None),
    ("model.root.guidance.mission", None),
])
def test_a_tool_column_is_the_longest_of_ours_that_ends_it(theirs: str, ours: str | None) -> None:
    assert our_name(theirs, ["plant.x", "plant.y", "estimator.nis_dim", "controller.plant.x"]) == ours


def test_the_verdict_names_the_largest_difference_its_output_and_time() -> None:
    times = np.arange(4) * STEP
    ours = _run(times, **{"plant.x": [0, 1, 2, 3], "plant.yaw": [0, 3.1, 3.1, 3.1]})
    theirs = _run(times, **{"plant.x": [0, 1, 2.5, 3], "plant.yaw": [0, 3.1 - 2 * np.pi, 3.1, 3.1]})
    verdict = agreement(ours, theirs, 0.0, STEP, 3, {"plant.yaw"}, tolerance=1e-6)
    assert verdict["status"] == "differs"
    assert (verdict["worst_signal"], verdict["worst_max_abs_difference"]) == ("plant.x", 0.5)
    assert verdict["worst_time_s"] == pytest.approx(0.02)
    assert verdict["max_abs_difference"]["plant.yaw"] == pytest.approx(0.0, abs=1e-12)   # modulo 2 pi
    assert "differs: largest difference 0.5 in plant.x at t = 0.02 s" in verdict_line(verdict)
    assert agreement(ours, theirs, 0.0, STEP, 3, {"plant.yaw"}, tolerance=0.5)["status"] == "ok"


def test_a_run_of_zeros_is_refused_not_compared() -> None:
    times = np.arange(3) * STEP
    with pytest.raises(ValueError, match="the FMUs did not run"):
        agreement(_run(times, **{"plant.x": [0, 1, 2]}), _run(times, **{"plant.x": [0, 0, 0]}),
                  0.0, STEP, 2, set(), tolerance=10.0)


def test_runs_that_share_no_output_are_refused() -> None:
    times = np.arange(3) * STEP
    with pytest.raises(ValueError, match="0 outputs"):
        agreement(_run(times, **{"plant.x": [0, 1, 2]}), _run(times, **{"plant.y": [0, 1, 2]}),
                  0.0, STEP, 2, set(), tolerance=1.0)


def test_an_ecos_row_with_an_unquoted_string_of_commas_is_read(tmp_path: Path) -> None:
    """Ecos's layout (iterations, time, component::name[TYPE], a trailing comma), with a
    String whose JSON holds commas, as it writes a mission."""
    path = tmp_path / "square.csv"
    path.write_text('iterations, time, plant::x[REAL], guidance::mission[STR], plant::count_gyro[INT], \n'
                    '0, 0, 0.000000, {"type": "waypoints", "speed": 0.4}, 0, \n'
                    '1, 0.01, 0.001250, {"type": "waypoints", "speed": 0.4}, 1, \n', encoding="utf-8")
    run = read_ecos_csv(path)
    assert run.columns == ["time", "plant.x", "plant.count_gyro"]
    assert run.data.tolist() == [[0.0, 0.0, 0.0], [0.01, 0.00125, 1.0]]


def test_omsimulators_error_lines_mark_its_run_incomplete() -> None:
    """OMSimulator ran on after refusing an ssv:String binding (the mission): the lines it
    marks error: are kept, its warnings and info are not, and the verdict says no verdict."""
    from subjugator.cli.ssp import verdict_line
    from subjugator.external.omsimulator import tool_errors
    log = ("warning: could not load the ssd schema file\n"
           "error:   [importStartValuesHelper] Failed to import ssv:Parameter:Unknown ParameterBinding-type\n"
           "info:    Result file: r.csv\n")
    errors = tool_errors(log)
    assert errors == ["error:   [importStartValuesHelper] Failed to import ssv:Parameter:Unknown ParameterBinding-type"]
    line = verdict_line({"status": "incomplete", "error": f"omsimulator reported 1 error(s) and ran on: {errors[0]}",
                         "worst_max_abs_difference": 29.2, "worst_signal": "controller.f_zF"})
    assert line.startswith("incomplete, no verdict: omsimulator reported 1 error(s)") and "29.2" in line
