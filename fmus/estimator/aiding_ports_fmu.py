"""The adaptive EKF's variables for absolute position aiding (fmus/estimator/position_aiding.py):
the USBL, LBL and GPS sensor FMUs' outputs as inputs, what the filter assumes of them, and
the fused and gated counts.

Each aiding sensor is fused only when its counter changes, so an unconnected one (counter
at its start value 0) is never fused; its fix is fused at its stamp ``<sensor>_time``
(fmus/estimator/delayed_fusion.py).  The parameters' defaults are the sensor FMUs'
(fmus/sensor/acoustic_fmu.py, gps_fmu.py); a system binds the same values to both.
"""
from __future__ import annotations

import numpy as np

from ..common.fmi_slave import SubjugatorSlave
from ..common.sensor_models import BEACON_COUNT, BEACONS, TRANSCEIVER
from .position_aiding import AidingModel

AIDING_SENSORS = ("usbl", "lbl", "gps")
AXES = ("north", "east", "down")


class AidingPorts:
    """The aiding inputs, parameters and counts of one estimator instance."""

    def __init__(self, slave: SubjugatorSlave) -> None:
        beacons = range(1, BEACON_COUNT + 1)
        self.usbl = slave.declare(
            "input", ["usbl_range", "usbl_bearing", "usbl_elevation", "usbl_time"], [0.0] * 4,
            ["m", "rad", "rad", "s"], ["USBL slant range", "USBL bearing from north", "USBL elevation (down)",
                                       "USBL ping instant of that fix"])
        self.lbl = slave.declare(
            "input", [f"lbl_range_{k}" for k in beacons] + ["lbl_time"], [0.0] * (BEACON_COUNT + 1),
            ["m"] * BEACON_COUNT + ["s"], [f"LBL range to beacon {k}" for k in beacons]
            + ["LBL interrogation instant"])
        self.gps = slave.declare("input", ["gps_north", "gps_east", "gps_time"], [0.0] * 3, ["m", "m", "s"],
                                 ["GPS fix north", "GPS fix east", "GPS fix instant"])
        self.counts = slave.declare_integers(
            "input", [f"count_{s}" for s in AIDING_SENSORS], [0] * 3,
            [f"{s} fixes since initialisation (0, unconnected: never fused)" for s in AIDING_SENSORS], minimum=0)
        self.lbl_valid = slave.declare_integers(
            "input", [f"lbl_valid_{k}" for k in beacons], [0] * BEACON_COUNT,
            [f"1 if beacon {k} replied to the last interrogation" for k in beacons], minimum=0, maximum=1)
        self.transceiver = slave.declare(
            "parameter", [f"usbl_transceiver_{a}" for a in AXES], list(TRANSCEIVER), "m",
            [f"assumed USBL transceiver position, NED {a}" for a in AXES])
        self.beacons = slave.declare(
            "parameter", [f"lbl_beacon_{k}_{a}" for k in beacons for a in AXES], [c for b in BEACONS for c in b],
            "m", [f"assumed LBL beacon {k} position, NED {a}" for k in beacons for a in AXES])
        self.noise = slave.declare(
            "parameter", ["noise_std_usbl_range", "noise_std_usbl_range_per_m", "noise_std_usbl_angle",
                          "noise_std_lbl_range", "lbl_sound_speed_std", "noise_std_gps"],
            [0.1, 0.005, np.radians(0.5), 0.05, 0.003, 1.5], ["m", "1", "rad", "m", "1", "m"],
            ["assumed USBL range sigma at zero range", "its growth per metre of range",
             "assumed USBL bearing and elevation sigma", "assumed LBL range sigma",
             "assumed relative sound-speed error (a range-proportional LBL sigma)", "assumed GPS sigma per axis"],
            minimum=0.0, exclusive=True)
        self.horizon = slave.declare(
            "parameter", ["fusion_horizon"], [3.0], "s",
            ["longest measurement delay fused at its own instant (stored steps; older fixes fuse on arrival)"],
            minimum=0.0)
        self.outcome = slave.declare_integers(
            "output", [f"{what}_{s}" for s in AIDING_SENSORS for what in ("fused", "gated")], [None] * 6,
            [f"{s} {'fixes' if s != 'lbl' else 'ranges'} {what} since initialisation"
             + (" (NIS outside the gate: outliers)" if what == "gated" else "")
             for s in AIDING_SENSORS for what in ("fused", "gated")])

    def model(self) -> AidingModel:
        n = self.noise.get_floats()
        return AidingModel(self.transceiver.get(), (n[0], n[1], n[2]), self.beacons.get().reshape(BEACON_COUNT, 3),
                           n[3], n[4], n[5])
