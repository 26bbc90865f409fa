"""The acoustic positioning sensors as FMUs: USBL and LBL (fmus/common/sensor_models.py
holds their geometry, which the estimator shares).

USBL: a transceiver at a stated NED position (a ship's hull, a pool's wall) pings the
vehicle's transponder and measures its range, bearing and elevation.  Each fix is
stamped at the ping instant and published ``latency`` later (two-way travel plus
processing, 0.5-2 s); the range's noise grows with range (sensor_models.usbl_noise_std),
the angles' is constant; and with probability ``outlier_rate`` a fix is a multipath
return: a reflected path, longer by U(0, ``outlier_range_max``) m and arriving from
another direction (angles off by N(0, ``outlier_angle_std``)).  Defaults: 1 Hz, 1 s
latency, 0.1 m + 0.5 % of range, 0.5 deg (a compact USBL such as the Blueprint
SeaTrac X150: range 0.1 m, bearing 0.1-1 deg), 5 % outliers up to 5 m.  Its FMI 3.0
form publishes at the ticks of a clock (fmus/sensor/clocked_sensor_fmu.py), ``latency``
after each ping.

LBL: ranges to three or four seabed beacons at stated positions, from the two-way travel
time at an assumed sound speed: a sound-speed error e = c_true / c_assumed - 1 scales
every range by 1 + e; each beacon's reply is lost with probability ``dropout``
(its ``lbl_valid_<k>`` 0).  Defaults: 1 Hz, 0.05 m, e = 0.2 % (a 3 m/s error of 1480 m/s).
"""
from __future__ import annotations

import numpy as np

from ..common.fmi_slave import ModelError
from ..common.sensor_models import (BEACON_COUNT, BEACONS, TRANSCEIVER, slant_ranges, usbl_measurement,
                                    usbl_noise_std)
from .clocked_sensor_fmu import ClockedSensorFmu
from .sensor_fmu import SensorFmu


class SubjugatorUSBL(ClockedSensorFmu):
    """USBL: true position in; range, bearing, elevation, ping instant and counter out."""

    component = "usbl"
    description = ("USBL: range, bearing and elevation from a transceiver at a stated position, stamped at the "
                   "ping, delayed, range-dependent noise, multipath outliers.")
    truth = ("x", "y", "z")
    counter = "count_usbl"
    stream = 16
    period_default, latency_default = 1.0, 1.0

    def declare_measurement(self) -> None:
        self.measurement_output = self.declare(
            "output", ["usbl_range", "usbl_bearing", "usbl_elevation"], [None] * 3, ["m", "rad", "rad"],
            ["slant range from the transceiver", "bearing from the transceiver, from north towards east",
             "elevation below the transceiver's horizontal plane (positive down)"])
        self.place = self.declare("parameter", [f"transceiver_{a}" for a in ("north", "east", "down")],
                                  list(TRANSCEIVER), "m", [f"transceiver position, NED {a}" for a in
                                                           ("north", "east", "down")])
        self.noise = self.declare(
            "parameter", ["range_std", "range_std_per_m", "angle_std", "outlier_rate", "outlier_range_max",
                          "outlier_angle_std"], [0.1, 0.005, np.radians(0.5), 0.05, 5.0, np.radians(5.0)],
            ["m", "1", "rad", "1", "m", "rad"],
            ["range noise at zero range", "growth of the range noise per metre of range",
             "bearing and elevation noise", "probability that a fix is a multipath outlier",
             "largest extra path of an outlier", "angle error of an outlier"], minimum=0.0)

    def setup_sensor(self) -> None:
        self.transceiver = self.place.get()
        (self.range_std, self.per_m, self.angle_std, self.outlier_rate, self.outlier_range,
         self.outlier_angle) = self.noise.get_floats()

    def measure(self, truth: np.ndarray, time: float) -> list[float]:
        fix = usbl_measurement(truth, self.transceiver)
        fix += usbl_noise_std(fix[0], self.range_std, self.per_m, self.angle_std) * self.random.standard_normal(3)
        if self.outlier_rate > 0.0 and self.random.random() < self.outlier_rate:
            fix[0] += self.outlier_range * self.random.random()
            fix[1:] += self.outlier_angle * self.random.standard_normal(2)
        return fix.tolist()


class SubjugatorLBL(SensorFmu):
    """LBL: true position in; ranges to the beacons, their validity, instant and counter out."""

    component = "lbl"
    description = "LBL: slant ranges to 3-4 seabed beacons at stated positions, sound-speed error, dropouts."
    truth = ("x", "y", "z")
    counter = "count_lbl"
    stream = 17
    period_default = 1.0
    dropout_default = 0.0

    def declare_measurement(self) -> None:
        k = range(1, BEACON_COUNT + 1)
        self.measurement_output = self.declare(
            "output", [f"lbl_range_{i}" for i in k], [None] * BEACON_COUNT, "m",
            [f"slant range to beacon {i}" for i in k])
        self.valid_output = self.declare_integers(
            "output", [f"lbl_valid_{i}" for i in k], [None] * BEACON_COUNT,
            [f"1 if beacon {i} replied to the published interrogation, else 0" for i in k])
        self.place = self.declare(
            "parameter", [f"beacon_{i}_{a}" for i in k for a in ("north", "east", "down")],
            [c for b in BEACONS for c in b], "m",
            [f"beacon {i} position, NED {a}" for i in k for a in ("north", "east", "down")])
        self.declare_integer("beacons", BEACON_COUNT, f"number of beacons fitted (3 or {BEACON_COUNT}; the "
                             "first ones)", minimum=3)
        self.noise = self.declare(
            "parameter", ["range_std", "sound_speed_error", "beacon_dropout"], [0.05, 0.002, 0.05], ["m", "1", "1"],
            ["range noise per reply", "true over assumed sound speed, minus 1 (scales every range)",
             "probability that one beacon's reply is lost"], minimum=None)

    def setup_sensor(self) -> None:
        if self.beacons > BEACON_COUNT:
            raise ModelError(f"parameter beacons = {self.beacons!r} must be <= {BEACON_COUNT}")
        self.positions = self.place.get().reshape(BEACON_COUNT, 3)
        self.range_std, self.speed_error, self.beacon_dropout = self.noise.get_floats()
        if not 0.0 <= self.beacon_dropout <= 1.0 or self.range_std < 0.0:
            raise ModelError(f"parameters range_std = {self.range_std!r}, beacon_dropout = "
                             f"{self.beacon_dropout!r} must be >= 0 (a probability <= 1)")

    def measure(self, truth: np.ndarray, time: float) -> list[float]:
        ranges = slant_ranges(truth, self.positions) * (1.0 + self.speed_error)
        ranges += self.range_std * self.random.standard_normal(BEACON_COUNT)
        replied = (self.random.random(BEACON_COUNT) >= self.beacon_dropout) & (np.arange(BEACON_COUNT) < self.beacons)
        return ranges.tolist() + replied.astype(float).tolist()

    def publish(self, stamp: float, values: list[float]) -> None:
        self.measurement_output.set_floats(values[:BEACON_COUNT])
        flags = values[BEACON_COUNT:] or [0.0] * BEACON_COUNT
        self.valid_output.set_ints([int(v) for v in flags])
        self.stamp.set_floats([stamp])
        self.count_output.set_ints([self.count])
