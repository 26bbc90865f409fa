"""The paper scenario's whole time series, every signal at every 10 ms step, is pinned by
its SHA-256: a refactoring that moves any value by one bit fails here; so does an FMI 3.0
run of the same FMUs that differs from the FMI 2.0 run by one bit.

The hash is of the float64 values of the pinned columns, in that order, row by row.  A run
that gains columns still passes on the pinned ones; a pinned column that is missing is
named, so that a renamed column is told apart from a changed value.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from helpers import subjugator

#: The columns pinned: every column of the paper run's CSV when the hash was taken.
PINNED_COLUMNS = (
    'time', 'guidance.x_d', 'guidance.y_d', 'guidance.z_d', 'guidance.roll_d',
    'guidance.pitch_d', 'guidance.yaw_d', 'guidance.x_d_dot', 'guidance.y_d_dot',
    'guidance.z_d_dot', 'guidance.roll_d_dot', 'guidance.pitch_d_dot', 'guidance.yaw_d_dot',
    'guidance.x_d_ddot', 'guidance.y_d_ddot', 'guidance.z_d_ddot', 'guidance.roll_d_ddot',
    'guidance.pitch_d_ddot', 'guidance.yaw_d_ddot', 'controller.f_xL', 'controller.f_xR',
    'controller.f_yT', 'controller.f_yB', 'controller.f_zF', 'controller.f_zB',
    'controller.s_u', 'controller.s_v', 'controller.s_w', 'controller.s_p', 'controller.s_q',
    'controller.s_r', 'plant.u', 'plant.v', 'plant.w', 'plant.p', 'plant.q', 'plant.r',
    'plant.x', 'plant.y', 'plant.z', 'plant.roll', 'plant.pitch', 'plant.yaw', 'plant.w_meas',
    'plant.p_meas', 'plant.q_meas', 'plant.r_meas', 'plant.z_meas', 'plant.roll_meas',
    'plant.pitch_meas', 'plant.yaw_meas', 'plant.applied_f_xL', 'plant.applied_f_xR',
    'plant.applied_f_yT', 'plant.applied_f_yB', 'plant.applied_f_zF', 'plant.applied_f_zB',
    'plant.dvl_u', 'plant.dvl_v', 'plant.dvl_w', 'plant.current_true_north',
    'plant.current_true_east', 'plant.current_true_down', 'plant.gyro_bias_true_p',
    'plant.gyro_bias_true_q', 'plant.gyro_bias_true_r', 'plant.compass_bias_true',
    'plant.thrust_f_xL', 'plant.thrust_f_xR', 'plant.thrust_f_yT', 'plant.thrust_f_yB',
    'plant.thrust_f_zF', 'plant.thrust_f_zB', 'plant.dvl_valid', 'plant.count_heave',
    'plant.count_gyro', 'plant.count_depth', 'plant.count_tilt', 'plant.count_compass',
    'plant.count_dvl', 'estimator.u', 'estimator.v', 'estimator.w', 'estimator.p',
    'estimator.q', 'estimator.r', 'estimator.x', 'estimator.y', 'estimator.z', 'estimator.roll',
    'estimator.pitch', 'estimator.yaw', 'estimator.P_u', 'estimator.P_v', 'estimator.P_w',
    'estimator.P_p', 'estimator.P_q', 'estimator.P_r', 'estimator.P_x', 'estimator.P_y',
    'estimator.P_z', 'estimator.P_roll', 'estimator.P_pitch', 'estimator.P_yaw'
)
#: SHA-256 of the float64 values of PINNED_COLUMNS over the full-rate series (300 s, 30,001 rows).
PAPER_TIMESERIES_SHA256 = "9d87df872c3a52ddcec5c7845475b91d0f8cbdf592144faca99dd5a9a96c4a00"


def paper_timeseries(out: Path, *options: str) -> tuple[str, np.ndarray]:
    """The header and the values of ``subjugator run OPTIONS`` (the paper scenario) at every step."""
    done = subjugator("run", "--no-plots", "--out", str(out), *options)
    assert done.returncode == 0, done.stderr
    path = out / "timeseries.csv"
    header = path.read_text(encoding="utf-8").split("\n", 1)[0]
    return header, np.loadtxt(path, delimiter=",", skiprows=1, dtype=np.float64)


def pinned_hash(header: str, values: np.ndarray) -> str:
    """The SHA-256 of the pinned columns' float64 values, row by row."""
    columns = header.split(",")
    missing = [name for name in PINNED_COLUMNS if name not in columns]
    assert not missing, f"pinned columns missing from the run: {missing}"
    assert values.shape == (30001, len(columns))
    pinned = values[:, [columns.index(name) for name in PINNED_COLUMNS]]
    return hashlib.sha256(np.ascontiguousarray(pinned).tobytes()).hexdigest()


def test_the_paper_time_series_is_bit_identical_to_its_pinned_hash(tmp_path: Path) -> None:
    assert pinned_hash(*paper_timeseries(tmp_path)) == PAPER_TIMESERIES_SHA256


FMI3_FORMS = {"guidance": "SubjugatorGuidance", "controller": "SubjugatorSMC", "plant": "SubjugatorPlant",
              "estimator": "SubjugatorEKF"}


@pytest.mark.parametrize("replaced", [tuple(FMI3_FORMS), ("plant", "estimator")], ids=["all", "mixed"])
def test_the_paper_run_through_fmi3_fmus_is_bit_identical_to_the_fmi2_run(fmu3_directory, replaced: tuple[str, ...],
                                                                          tmp_path: Path) -> None:
    """Every component, or the plant and the estimator only (a mixed FMI 2.0/3.0 system),
    replaced by its FMI 3.0 form (build/fmus3/): the same pinned hash."""
    options = [f"--replace={name}={fmu3_directory / f'{FMI3_FORMS[name]}.fmu'}" for name in replaced]
    assert pinned_hash(*paper_timeseries(tmp_path, *options)) == PAPER_TIMESERIES_SHA256
