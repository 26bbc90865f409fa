"""The Doppler velocity log as an FMU: body-frame velocity over ground with bottom lock.

A bottom-tracking DVL measures the vehicle's velocity over the seabed along its body
axes (over ground, so the water current does not enter), with white noise per ping, a
bias (turn-on and walk, each axis) and bottom lock: lost when the altitude above the
seabed (``seabed_depth`` - z) is outside [``min_altitude``, ``max_altitude``], and
otherwise a two-state Markov chain per ping (fmus/common/sensor_models.py lock_step).
A ping without lock is still published (its counter advances) with ``dvl_valid`` 0.
Defaults: 5 Hz, 0.01 m/s per ping, altitude 0.3-50 m (a 600 kHz-1 MHz DVL: Nortek
DVL1000, Teledyne Pathfinder), lock lost about once in 100 s for 2 s (a pool).
"""
from __future__ import annotations

import numpy as np

from ..common.sensor_models import lock_step
from .clocked_sensor_fmu import ClockedSensorFmu


class SubjugatorDVL(ClockedSensorFmu):
    """DVL: true u v w and depth in; velocity, altitude, validity and counter out."""

    component = "dvl"
    description = "Bottom-tracking DVL: body velocity over ground, altitude, bottom lock, dropouts, own rate."
    truth = ("u", "v", "w", "z")
    counter = "count_dvl"
    stream = 15
    period_default = 0.2
    dropout_default = 0.02

    def declare_measurement(self) -> None:
        self.measurement_output = self.declare(
            "output", ["dvl_u", "dvl_v", "dvl_w", "dvl_altitude"], [None] * 4, ["m/s", "m/s", "m/s", "m"],
            [f"DVL velocity over ground along body {a} (held between pings)" for a in "xyz"]
            + ["altitude above the seabed at the ping"])
        self.valid_output = self.declare_integers(
            "output", ["dvl_valid"], [None], ["1 if the published ping had bottom lock, else 0"])
        self.noise = self.declare("parameter", ["noise_std"], [0.01], "m/s",
                                  ["standard deviation of each velocity component's noise, per ping"], minimum=0.0)
        self.geometry = self.declare(
            "parameter", ["seabed_depth", "min_altitude", "max_altitude"], [10.0, 0.3, 50.0], "m",
            ["depth of the (flat) seabed", "smallest altitude with bottom lock", "largest altitude with bottom lock"],
            minimum=0.0)
        self.lock = self.declare("parameter", ["lock_loss_rate", "outage_mean"], [0.01, 2.0], ["1/s", "s"],
                                 ["rate (Poisson) at which bottom lock is lost", "mean duration of a lock outage"],
                                 minimum=0.0, exclusive=[False, True])
        self.declare_bias(3, "m/s", "m2/s3")

    def setup_sensor(self) -> None:
        self.noise_std = self.noise.get_floats()[0]
        self.seabed, self.min_altitude, self.max_altitude = self.geometry.get_floats()
        self.loss_rate, self.outage_mean = self.lock.get_floats()
        self.period = max(self.timing.get_floats()[0], 0.01)
        self.locked, self.valid = True, 0

    def measure(self, truth: np.ndarray, time: float) -> list[float]:
        altitude = self.seabed - float(truth[3])
        self.locked = lock_step(self.locked, self.random.random(), self.loss_rate, self.outage_mean, self.period)
        in_range = self.min_altitude <= altitude <= self.max_altitude
        velocity = truth[:3] + self.bias + self.noise_std * self.random.standard_normal(3)
        return [*velocity.tolist(), altitude, float(self.locked and in_range)]

    def publish(self, stamp: float, values: list[float]) -> None:
        self.measurement_output.set_floats(values[:4])
        self.valid_output.set_ints([int(values[4])] if len(values) > 4 else [0])
        self.stamp.set_floats([stamp])
        self.count_output.set_ints([self.count])

    def sensor_state(self) -> dict:
        return {"locked": self.locked}

    def restore_sensor_state(self, state: dict) -> None:
        self.locked = bool(state["locked"])
