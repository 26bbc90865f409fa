"""The pressure depth sensor as an FMU: depth from a quantised, noisy pressure.

The transducer reads p = p_atm + rho g z (fmus/common/sensor_models.py) plus a bias
(turn-on and walk) and white noise, quantised to its resolution; the sensor reports
both that pressure and the depth it implies.  Defaults: a 30 bar pressure sensor of a
student AUV (Blue Robotics Bar30, MS5837-30BA: resolution 0.2 mbar = 20 Pa, 2 mm of
water), 200 Pa (2 cm) of noise per sample, at 10 Hz, in fresh water.
"""
from __future__ import annotations

import numpy as np

from ..common.sensor_models import ATMOSPHERE, depth_from_pressure, pressure_at_depth, quantised
from ..common.vehicle import RHO_WATER
from .clocked_sensor_fmu import ClockedSensorFmu


class SubjugatorDepth(ClockedSensorFmu):
    """Pressure sensor: true depth in, pressure and depth out."""

    component = "depth"
    description = "Pressure depth sensor: hydrostatic pressure with bias, noise and quantisation, to depth."
    truth = ("z",)
    counter = "count_depth"
    stream = 14
    period_default = 0.1

    def declare_measurement(self) -> None:
        self.measurement_output = self.declare(
            "output", ["z_meas", "pressure"], [None, None], ["m", "Pa"],
            ["measured depth, (p - p_atm) / (rho g)", "measured absolute pressure (quantised)"])
        self.water = self.declare("parameter", ["density", "atmosphere"], [RHO_WATER, ATMOSPHERE], ["kg/m3", "Pa"],
                                  ["water density assumed and true (fresh water)", "atmospheric pressure at the surface"],
                                  minimum=0.0, exclusive=True)
        self.transducer = self.declare(
            "parameter", ["noise_std", "resolution"], [200.0, 20.0], "Pa",
            ["standard deviation of the pressure noise, per sample", "pressure resolution (quantisation step)"],
            minimum=0.0)
        self.declare_bias(1, "Pa", "Pa2/s")

    def setup_sensor(self) -> None:
        self.density, self.atmosphere = self.water.get_floats()
        self.noise_std, self.resolution = self.transducer.get_floats()

    def measure(self, truth: np.ndarray, time: float) -> list[float]:
        pressure = pressure_at_depth(float(truth[0]), self.density, self.atmosphere) + float(self.bias[0])
        pressure = quantised(pressure + self.noise_std * self.random.standard_normal(), self.resolution)
        return [depth_from_pressure(pressure, self.density, self.atmosphere), pressure]
