"""The GPS receiver as an FMU: north and east fixes, at the surface only.

Radio does not pass through water: the antenna has a fix only while the vehicle's depth
is at most ``max_depth`` (the antenna's height above the waterline).  Defaults: 1 Hz,
1.5 m per axis (a consumer receiver, u-blox M8: 2.5 m CEP), 0.2 s latency.
"""
from __future__ import annotations

import numpy as np

from .sensor_fmu import SensorFmu


class SubjugatorGPS(SensorFmu):
    """GPS: true position in; north, east, fix instant and counter out (surface only)."""

    component = "gps"
    description = "GPS receiver: north and east fixes with noise, only at the surface, own rate and latency."
    truth = ("x", "y", "z")
    counter = "count_gps"
    stream = 18
    period_default, latency_default = 1.0, 0.2

    def declare_measurement(self) -> None:
        self.measurement_output = self.declare("output", ["gps_north", "gps_east"], [None, None], "m",
                                               ["fix, NED north", "fix, NED east"])
        self.noise = self.declare("parameter", ["noise_std", "max_depth"], [1.5, 0.1], "m",
                                  ["standard deviation of each axis' fix error", "largest depth with a fix"],
                                  minimum=0.0)

    def setup_sensor(self) -> None:
        self.noise_std, self.max_depth = self.noise.get_floats()

    def available(self, truth: np.ndarray) -> bool:
        return float(truth[2]) <= self.max_depth

    def measure(self, truth: np.ndarray, time: float) -> list[float]:
        return (truth[:2] + self.noise_std * self.random.standard_normal(2)).tolist()
