"""Estimator FMU: the adaptive, multi-rate, DVL-aided EKF, a drop-in for the estimator
role beside the paper's SubjugatorEKF (which stays unchanged).

Written from docs/interfaces.md alone: it reads the plant's sensor outputs, the DVL's
and the sample counters, and the controller's motor commands; none of the plant's
parameters.  Its model is the nominal vehicle (the ``nominal`` parameters, as the
paper EKF's), augmented (fmus/estimator/adaptive_kalman.py).

A counter input (``count_<group>``, samples since initialisation) that differs from
the last one seen marks that group's sample as new, and only new samples are fused:
multi-rate sensors and dropouts need nothing more, and a counter, unlike a pulse,
survives any communication step.  A counter left unconnected keeps its start value
-1, which means "a new sample at every step" (a plant without counters, as the
paper's).  The DVL is fused only when new and ``dvl_valid`` is 1; unconnected,
``dvl_valid`` stays 0 and the filter runs without it.  A sensor group the system does not
connect at all is switched off by ``fuse_<group>`` = 0 (a system without a heave sensor).

Absolute position fixes (USBL, LBL, GPS: fmus/estimator/aiding_ports_fmu.py) are fused when
their counter changes, at their stamped instant (fmus/estimator/delayed_fusion.py:
stored states and re-propagation), each gated by its NIS; the fused and gated counts
are outputs.

Its FMI 3.0 form runs the measurement update of a step that fuses a DVL ping in event
mode, at a tick of its DVL update clock (fmus/estimator/dvl_update_clock_fmu.py).
"""
from __future__ import annotations

import dataclasses
from operator import ne

import numpy as np

from ..common.fmi_slave import ModelError
from ..common.kinematics import rigid_body_kernel
from ..common.vehicle import STATE_MEANINGS, STATE_NAMES, STATE_UNITS
from ..common.vehicle_parameters_fmu import vehicle_parameters
from ..common.measurement import SENSOR_GROUPS
from .adaptive_kalman import AUGMENTED_MEANINGS, AUGMENTED_UNITS, ROW_GROUP, AdaptiveEKF, adaptive_flow_kernel
from .adaptive_presets import PRESETS
from .aiding_ports_fmu import AidingPorts
from .delayed_fusion import DelayedFusion
from .dvl_update_clock_fmu import DvlUpdateClock, PendingUpdate
from .estimator_fmu import EstimatorFmu
from .position_aiding import AidingCounts, Fix

#: Standard deviation of one DVL velocity component per ping (m/s): the single-ping
#: precision class of 600 kHz-1.2 MHz bottom-tracking DVLs (e.g. Nortek DVL1000,
#: Teledyne Pathfinder), as the plant's realistic DVL (plant_effects.REALISTIC).
DVL_NOISE_STD = 0.01
PRESET_NAMES = tuple(p.name for p in PRESETS)
#: The vehicle-state pairs (i < j) whose correlation coefficient is an output, for NEES.
PAIRS = tuple((i, j) for i in range(12) for j in range(i + 1, 12))
#: The sensor group of each measurement row, as the filter's fuse mask takes it.
ROW_GROUPS = np.array(ROW_GROUP, dtype=np.int64)


class SubjugatorAdaptiveEKF(DvlUpdateClock, EstimatorFmu):
    """Adaptive EKF: sensors, DVL, counters and motor forces in; estimate, P, augmented
    states with their sigmas, and the NIS out."""

    kernels = (rigid_body_kernel, adaptive_flow_kernel)
    aided = True
    description = ("Adaptive multi-rate EKF: the paper's estimator role plus online "
                   "hydrodynamic log-scales, NED current and sensor biases, DVL-aided when connected.")

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.correlation_output = self.declare(
            "output", [f"rho_{STATE_NAMES[i]}_{STATE_NAMES[j]}" for i, j in PAIRS], [None] * len(PAIRS),
            "1", [f"correlation coefficient of the {STATE_NAMES[i]} and {STATE_NAMES[j]} errors "
                  "(P_ij / (sigma_i sigma_j); with P_* the full covariance, for NEES)" for i, j in PAIRS])
        names = tuple(AUGMENTED_UNITS)
        self.augmented_output = self.declare(
            "output", names, [None] * len(names), [AUGMENTED_UNITS[n] for n in names],
            [f"estimated {AUGMENTED_MEANINGS[n]} (0 if the preset has no such state)" for n in names])
        self.augmented_sigma_output = self.declare(
            "output", [f"sigma_{n}" for n in names], [None] * len(names),
            [AUGMENTED_UNITS[n] for n in names],
            [f"standard deviation of the estimated {AUGMENTED_MEANINGS[n]} (0 if no such state)"
             for n in names])
        self.nis_output = self.declare(
            "output", ["nis"], [None], "1",
            ["normalised innovation squared r' S^-1 r of this step's update (0 without new samples)"])
        self.nis_dim_output = self.declare_integers(
            "output", ["nis_dim"], [None], ["number of measurements fused this step (the NIS's chi-square dimension)"])
        self.declare_integer("preset", 0, "filter configuration: 0 no DVL (one global log scale; surge and "
                             "sway drag considered in P), 1 DVL (per-axis scales, current), "
                             "2 realistic (plus biases, Coriolis, thruster lag)", minimum=0)
        self.noise_std = self.declare_noise_std()
        self.noise_scales = self.declare(
            "parameter", ["process_noise_scale", "thrust_uncertainty_scale"], [1.0, 1.0], "1",
            ["factor on the preset's process noise of the vehicle states (its Q derived from the plant's "
             "unmodelled forces: fmus/estimator/adaptive_presets.py)",
             "factor on the preset's relative thrust uncertainty (the thrust-proportional process noise)"],
            minimum=0.0)
        self.dvl_std = self.declare(
            "parameter", ["noise_std_dvl"], [DVL_NOISE_STD], "m/s",
            ["assumed standard deviation of each DVL velocity component per ping"],
            minimum=0.0, exclusive=True)
        self.initial_state = self.declare_initial_state("initial {state} of the vehicle (as the plant's)")
        self.initial_offset = self.declare(
            "parameter", [f"initial_offset_{n}" for n in STATE_NAMES], [0.0] * 12, STATE_UNITS,
            [f"initial estimate minus initial_{n}: an offset from the truth, to show convergence"
             for n in STATE_NAMES])
        self.initial_std = self.declare_initial_std()
        self.vehicle = self.declare_nominal_vehicle()
        for group in SENSOR_GROUPS:
            self.declare_integer(f"fuse_{group}", 1, f"1: fuse the {group} sensor's samples; 0: the system has "
                                 f"no {group} sensor (its inputs are ignored)")
        self.aiding = AidingPorts(self)
        ports = self.ports
        blocks = (ports.estimate, ports.variance, self.correlation_output, self.augmented_output,
                  self.augmented_sigma_output, self.nis_output)
        #: Every Real output, one run of the store in the kernel's output order: one write a step.
        self.published = self.joined(*blocks)
        #: The sensor, DVL and motor inputs are one run of the store (ports.inputs): one array
        #: a step, whose two slices are the filter's measurement and forces.
        self._forces_at = ports.forces.start - ports.measurements.start
        self._counts = slice(ports.counts.start, ports.counts.stop)
        self._valid = ports.dvl_valid.start
        self._nis_dim = self.nis_dim_output.start
        self._aiding_counts = slice(self.aiding.counts.start, self.aiding.counts.stop)
        self.declare_update_clock()

    def build_filter(self) -> AdaptiveEKF:
        if self.preset >= len(PRESETS):
            raise ModelError(f"parameter preset = {self.preset!r} must be one of "
                             + ", ".join(f"{i} ({n})" for i, n in enumerate(PRESET_NAMES)))
        preset = PRESETS[self.preset]
        q_scale, thrust_scale = self.noise_scales.get_floats()
        config = dataclasses.replace(preset, process_noise=tuple(q_scale * q for q in preset.process_noise),
                                     disturbance_std=tuple(q_scale ** 0.5 * s for s in preset.disturbance_std),
                                     thrust_uncertainty=thrust_scale * preset.thrust_uncertainty)
        return AdaptiveEKF(
            config, vehicle_parameters(self.vehicle), self.noise_std.get(),
            float(self.dvl_std.get()[0]), self.initial_state.get() + self.initial_offset.get(),
            self.initial_std.get())

    def setup(self) -> None:
        self.seen = self.ports.counts.get().tolist()
        self.enabled = np.array([getattr(self, f"fuse_{g}") == 1 for g in SENSOR_GROUPS] + [True])
        self.aiding_model = self.aiding.model()
        self.aiding_seen = self.aiding.counts.get().tolist()
        self.aiding_counts = AidingCounts()
        #: The filter's rows to fuse (AdaptiveEKF.rows), and whether they hold the DVL's, for
        #: each step's key (see _new_rows): a few recur.
        self._fuse: dict[tuple, tuple] = {}
        self.setup_update_clock()
        super().setup()
        self.fusion = DelayedFusion(self.filter, self.aiding.horizon.get_floats()[0])

    def step(self, current_time: float, step_size: float) -> None:
        self.check_no_update_pending()
        rows, dvl = self._new_rows()
        inputs = self.ports.inputs.get()
        end = current_time + step_size
        if self.clocked and self.update_ticks_at(end):
            # the update runs in event mode at the tick (tick), of this step's inputs
            measurement = inputs[:self._forces_at].copy()
            self.fusion.predict(end, inputs[self._forces_at:], measurement, step_size)
            self._pending = PendingUpdate(measurement, rows, self._integer[self._aiding_counts], current_time,
                                          step_size)
            return
        if dvl and self.clocked:
            self.refuse_ping_off_the_clock(end)
        self.fusion.step(end, inputs[self._forces_at:], inputs[:self._forces_at], rows, step_size)
        self._after_update(self._integer[self._aiding_counts], current_time, step_size)

    def tick(self) -> None:
        """At a tick of the DVL update clock (event mode): the update of the step that ended
        here, then its position fixes and the outputs."""
        if self._pending is None:
            return
        measurement, rows, counts, current_time, step_size = self._pending
        self._pending = None
        self.fusion.correct(measurement, rows)
        self._after_update(counts, current_time, step_size)

    def _after_update(self, counts: list[int], current_time: float, step_size: float) -> None:
        """After a step's update: the new position fixes (``counts`` their counters), the outputs."""
        if counts != self.aiding_seen:
            self._fuse_aiding(counts, current_time, step_size)
        self.publish()

    def _new_rows(self) -> tuple[tuple, bool]:
        """The rows of the step's new samples (AdaptiveEKF.rows), and whether the DVL's are among them."""
        integers = self._integer
        counts = integers[self._counts]
        # A group's sample is new when its count changed since the last step, or at every
        # step when the count is -1 (unconnected); the DVL's only with bottom lock.  The key
        # says all of that; the negative counts are looked at only when there are any.
        key = (tuple(map(ne, counts, self.seen)), integers[self._valid] == 1,
               -1 in counts and tuple(c < 0 for c in counts))
        self.seen = counts
        entry = self._fuse.get(key)
        if entry is None:
            changed, valid, negative = key
            new = np.array(changed) | np.array(negative or [False] * len(changed))
            new[-1] &= valid
            new &= self.enabled
            entry = self._fuse[key] = (self.filter.rows(new.take(ROW_GROUPS)), bool(new[-1]))
        return entry

    def _fuse_aiding(self, counts: list[int], current_time: float, step_size: float) -> None:
        """The new USBL, LBL and GPS fixes, each fused at its stamp."""
        a, model, tally = self.aiding, self.aiding_model, self.aiding_counts
        new_usbl, new_lbl, new_gps = (c != s for c, s in zip(counts, self.aiding_seen))
        self.aiding_seen = counts
        fixes = []
        if new_usbl:
            values = a.usbl.get()
            fixes.append((values[3], Fix("usbl", model, values[:3], tally)))
        if new_lbl:
            values = a.lbl.get()
            fixes.append((values[-1], Fix("lbl", model, values[:-1], tally, a.lbl_valid.get() == 1)))
        if new_gps:
            values = a.gps.get()
            fixes.append((values[2], Fix("gps", model, values[:2], tally)))
        for stamp, fix in sorted(fixes, key=lambda f: f[0]):
            self.fusion.fuse(float(stamp), fix, current_time, step_size)

    def internal_state(self) -> dict:
        ekf = self.filter
        return {"x": ekf.x.tolist(), "P": ekf.P.tolist(), "thrust": ekf.thrust.tolist(),
                "seen": [int(c) for c in self.seen], "nis": ekf.nis, "nis_dim": ekf.nis_dim,
                "sensitivity": ekf.sensitivity.tolist() if ekf.n_consider else [],
                "aiding_seen": list(self.aiding_seen), "fused": dict(self.aiding_counts.fused),
                "gated": dict(self.aiding_counts.gated), "in_a_row": dict(self.aiding_counts.in_a_row)}

    def restore_internal_state(self, state: dict) -> None:
        ekf = self.filter
        ekf.x = np.array(state["x"], dtype=float)
        ekf.P = np.array(state["P"], dtype=float)
        ekf.thrust = np.array(state["thrust"], dtype=float)
        ekf.nis, ekf.nis_dim = float(state["nis"]), int(state["nis_dim"])
        self.seen = [int(c) for c in state["seen"]]
        self.aiding_seen = [int(c) for c in state["aiding_seen"]]
        self.aiding_counts = AidingCounts(dict(state["fused"]), dict(state["gated"]),
                                          dict(state["in_a_row"]))
        if ekf.n_consider:
            ekf.sensitivity = np.array(state["sensitivity"], dtype=float).reshape(ekf.n, ekf.n_consider)
        ekf.outputs = ekf.current_outputs()

    def covariance_matrix(self):
        """The 12 states' block of the reported covariance (its augmented states' left out)."""
        return self.filter.reported_covariance()[:12, :12]

    def publish(self) -> None:
        """Every Real output in one store write (they are one run of the store, in the
        kernel's output order), and nis_dim."""
        self.published.set_floats(self.filter.outputs.tolist())
        self._integer[self._nis_dim] = self.filter.nis_dim
        tally = getattr(self, "aiding_counts", None)
        if tally is not None:
            self.aiding.outcome.set_ints([getattr(tally, what)[s] for s in ("usbl", "lbl", "gps")
                                          for what in ("fused", "gated")])
