"""The attitude sensors as FMUs: the rate gyro, the compass and the tilt sensor.

Each measures its true states plus a bias (turn-on value and random walk) plus white
Gaussian noise (the standard MEMS gyro model, Farrell 2008, "Aided Navigation", section
4.9), at its own rate.  Their defaults are the paper plant's noise (fmus/common/measurement.py
NOISE_STD: a MEMS gyro 0.005 rad/s, a tilt sensor 0.5 deg, a compass disturbed by the
motors' fields 1 deg) and the realistic levels' rates and biases
(fmus/common/plant_effects.py REALISTIC: gyro at the step, AHRS at 20 Hz).  No
accelerometer: the estimators model the dynamics from the commanded forces instead
(the paper's eq 35 has none).
"""
from __future__ import annotations

import numpy as np

from ..common.measurement import NOISE_STD
from ..common.sensor_models import COMPASS_BIAS, GYRO_BIAS
from .sensor_fmu import SensorFmu


class AttitudeSensor(SensorFmu):
    """truth + bias + noise, for the states of ``truth``."""

    unit = "rad"
    walk_unit = "rad2/s"
    bias_default = (0.0, 0.0)

    def declare_measurement(self) -> None:
        names = [f"{n}_meas" for n in self.truth]
        self.measurement_output = self.declare(
            "output", names, [None] * len(names), self.unit,
            [f"measured {n} (bias and noise included)" for n in self.truth])
        self.noise = self.declare("parameter", ["noise_std"], [NOISE_STD[self.truth[0]]], self.unit,
                                  ["standard deviation of each axis' white noise, per sample"], minimum=0.0)
        self.declare_bias(len(self.truth), self.unit, self.walk_unit, *self.bias_default)

    def setup_sensor(self) -> None:
        self.noise_std = self.noise.get_floats()[0]

    def measure(self, truth: np.ndarray, time: float) -> list[float]:
        noise = self.noise_std * self.random.standard_normal(len(self.truth))
        return (truth + self.bias + noise).tolist()


class SubjugatorGyro(AttitudeSensor):
    """Three-axis rate gyro: p q r with bias and noise."""

    component = "gyro"
    description = "Three-axis rate gyro (p q r): turn-on bias, bias random walk, white noise, own rate."
    truth = ("p", "q", "r")
    counter = "count_gyro"
    stream = 11
    unit = "rad/s"
    walk_unit = "rad2/s3"
    bias_default = GYRO_BIAS               # fmus/common/sensor_models.py


class SubjugatorCompass(AttitudeSensor):
    """Magnetic compass: heading with bias and noise."""

    component = "compass"
    description = "Magnetic compass (heading): residual calibration bias, its drift, white noise, own rate."
    truth = ("yaw",)
    counter = "count_compass"
    stream = 12
    period_default = 0.05
    bias_default = COMPASS_BIAS            # fmus/common/sensor_models.py


class SubjugatorTilt(AttitudeSensor):
    """Inclinometer: roll and pitch with noise (bias off by default)."""

    component = "tilt"
    description = "Tilt sensor (roll, pitch): white noise, optional bias, own rate."
    truth = ("roll", "pitch")
    counter = "count_tilt"
    stream = 13
    period_default = 0.05
