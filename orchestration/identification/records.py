"""A recorded run as the identification sees it: only what a real vehicle logs.

The input is the controller's commanded motor forces; the outputs are the sensors:
gyro (p q r), tilt (roll pitch), compass (yaw), pressure depth (z) and the DVL's body
velocity over ground (u v w, its valid pings).  The plant's true state (plant.u ...
plant.yaw) is never read here.  Each sensor is taken from its own FMU's outputs
(gyro.p_meas, dvl.dvl_u, ...) where the system has sensor FMUs, else from the plant's
measurement outputs (plant.p_meas, plant.dvl_u, ...); a sample counts only where its
counter rose (a fresh sample, not a held one).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from subjugator.errors import ConfigurationError
from subjugator.fmus.common.vehicle import MOTOR_NAMES
from subjugator.reports.files import find_timeseries, read_timeseries

#: Each measured quantity: (state it measures, [(value column, counter column, valid column)...]
#: in order of preference).
SENSOR_COLUMNS: dict[str, list[tuple[str, str | None, str | None]]] = {
    "u": [("dvl.dvl_u", "dvl.count_dvl", "dvl.dvl_valid"), ("plant.dvl_u", "plant.count_dvl", "plant.dvl_valid")],
    "v": [("dvl.dvl_v", "dvl.count_dvl", "dvl.dvl_valid"), ("plant.dvl_v", "plant.count_dvl", "plant.dvl_valid")],
    "w": [("dvl.dvl_w", "dvl.count_dvl", "dvl.dvl_valid"), ("plant.dvl_w", "plant.count_dvl", "plant.dvl_valid")],
    "p": [("gyro.p_meas", "gyro.count_gyro", None), ("plant.p_meas", "plant.count_gyro", None)],
    "q": [("gyro.q_meas", "gyro.count_gyro", None), ("plant.q_meas", "plant.count_gyro", None)],
    "r": [("gyro.r_meas", "gyro.count_gyro", None), ("plant.r_meas", "plant.count_gyro", None)],
    "z": [("depth.z_meas", "depth.count_depth", None), ("plant.z_meas", "plant.count_depth", None)],
    "roll": [("tilt.roll_meas", "tilt.count_tilt", None), ("plant.roll_meas", "plant.count_tilt", None)],
    "pitch": [("tilt.pitch_meas", "tilt.count_tilt", None), ("plant.pitch_meas", "plant.count_tilt", None)],
    "yaw": [("compass.yaw_meas", "compass.count_compass", None), ("plant.yaw_meas", "plant.count_compass", None)],
}
MEASURED = tuple(SENSOR_COLUMNS)
COMMAND_COLUMNS = tuple(f"controller.{m}" for m in MOTOR_NAMES)


@dataclass
class Record:
    """One run: the command at every row and each sensor's fresh samples."""

    name: str
    time: np.ndarray                     # s, every row
    commands: np.ndarray                 # N, rows x 6 motors (eq 15 order), held over each row's step
    samples: dict[str, np.ndarray]       # measured quantity -> row indices of its fresh samples
    values: dict[str, np.ndarray]        # measured quantity -> its value at every row (held between samples)
    columns: dict[str, str]              # measured quantity -> the column it came from

    @property
    def step(self) -> float:
        return float(self.time[1] - self.time[0])


def fresh_rows(counter: np.ndarray | None, valid: np.ndarray | None, rows: int) -> np.ndarray:
    """The rows where a new sample arrived (its counter rose), and was valid."""
    if counter is None:
        fresh = np.ones(rows, dtype=bool)
    else:
        fresh = np.concatenate([[False], np.diff(counter) > 0])
    if valid is not None:
        fresh &= valid > 0.5
    return np.flatnonzero(fresh)


def read_record(folder: Path | str) -> Record:
    """The run written in ``folder`` (timeseries.parquet or .csv) as a Record; one clear
    message if a column the identification needs is missing or the rows are not evenly spaced."""
    folder = Path(folder)
    result = read_timeseries(find_timeseries(folder))
    missing = [c for c in COMMAND_COLUMNS if not result.has(c)]
    if missing:
        raise ConfigurationError(f"{folder}: no commanded motor forces ({', '.join(missing)}): "
                                 "record the controller's outputs")
    time = result.column("time")
    if len(time) < 3:
        raise ConfigurationError(f"{folder}: {len(time)} rows: too short to identify anything")
    steps = np.diff(time)
    if np.max(np.abs(steps - steps[0])) > 1e-6 * max(steps[0], 1e-9):
        raise ConfigurationError(f"{folder}: rows are not evenly spaced (record with --output-interval 0)")
    commands = np.column_stack([result.column(c) for c in COMMAND_COLUMNS])
    samples, values, columns = {}, {}, {}
    for quantity, choices in SENSOR_COLUMNS.items():
        for value, counter, valid in choices:
            if result.has(value):
                counts = result.column(counter) if counter and result.has(counter) else None
                flags = result.column(valid) if valid and result.has(valid) else None
                samples[quantity] = fresh_rows(counts, flags, len(time))
                values[quantity] = result.column(value)
                columns[quantity] = value
                break
    absent = [q for q in MEASURED if q not in values]
    if absent:
        raise ConfigurationError(f"{folder}: no sensor column for {', '.join(absent)} "
                                 f"(expected e.g. {', '.join(SENSOR_COLUMNS[absent[0]][0][:1])})")
    return Record(folder.name, time, commands, samples, values, columns)
