"""Thruster-monitor FMU: fault detection, isolation and each motor's effectiveness
(law: thruster_monitor.py), for the QP allocation's box limits.

Inputs: the fed-back state (the estimator's, named as the state is), the six motor
commands, ``command_<motor>`` (the controller's outputs), and the measured body rates
``p_meas``, ``q_meas``, ``r_meas`` (a gyro's), which only the response test reads: it runs
when ``response_test`` = 1 (with the rates unconnected, held at 0, both gains of every
pair fall to 0 at once, and the test says nothing: it is silent, not wrong, so leave it at
0 there).  Outputs:
``effectiveness_<motor>`` (1 healthy, 0 dead), which the SMC, PD and FLPD FMUs' inputs of
the same names take (with ``allocation`` = 4, the QP, it allocates within them), the test
statistics ``residual_<motor>`` (N) and ``response_gain_<motor>`` (1), the Integer outputs
``fault_detected``, ``fault_motor`` (1-6, 0 none) and ``detected_by`` (0 none, 1 the residual
bank, 2 the response test) and ``detection_time`` (s, -1 before a detection).
"""
from __future__ import annotations

import numpy as np

from ..common.controller_interface import EFFECTIVENESS_NAMES
from ..common.fmi_slave import ModelError, SubjugatorSlave
from ..common.scenario import PAPER_EXPERIMENT
from ..common.thruster_model import DATASHEET_TIME_CONSTANT
from ..common.vehicle import (MOTOR_MEANINGS, MOTOR_NAMES, STATE_MEANINGS, STATE_NAMES, STATE_UNITS,
                              VehicleDynamics, allocation_matrix)
from ..common.vehicle_parameters_fmu import declare_vehicle, vehicle_parameters
from .thruster_monitor import (ARMING_TIME, EXCITATION, FAST_TIME, PERSISTENCE, SLOW_TIME, THRESHOLD,
                               MonitorSettings, ThrusterMonitor)
from .thruster_response import (FILTER_TIME, RESPONSE_PERSISTENCE, RESPONSE_THRESHOLD, WINDOW_TIME,
                                ResponseSettings, ResponseTest)

COMMAND_NAMES = tuple(f"command_{m}" for m in MOTOR_NAMES)
RATE_NAMES = ("p_meas", "q_meas", "r_meas")
#: response_gain_<motor> without the response test: no gain is believed.
NO_RESPONSE_GAINS = np.ones(len(MOTOR_NAMES))


class SubjugatorThrusterMonitor(SubjugatorSlave):
    """State and motor commands in; detection, isolation and effectiveness out."""

    component = "monitor"
    description = ("Thruster fault detection and isolation for Subjugator: a residual bank on the "
                   "nominal model, and each motor's effectiveness for a reconfigured allocation.")
    default_experiment = PAPER_EXPERIMENT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.state = self.declare("input", STATE_NAMES, [0.0] * 12, STATE_UNITS,
                                  [f"fed-back {m} (estimated)" for m in STATE_MEANINGS])
        self.commands = self.declare("input", COMMAND_NAMES, [0.0] * 6, "N",
                                     [f"force commanded to the {m}" for m in MOTOR_MEANINGS])
        self.rates = self.declare("input", RATE_NAMES, [0.0] * 3, "rad/s",
                                  [f"measured {a} rate (a gyro's), read by the response test only"
                                   for a in ("roll", "pitch", "yaw")])
        self.effectiveness = self.declare("output", EFFECTIVENESS_NAMES, [None] * 6, "1",
                                          [f"estimated effectiveness of the {m}: 1 healthy, 0 dead"
                                           for m in MOTOR_MEANINGS])
        self.residuals = self.declare("output", [f"residual_{m}" for m in MOTOR_NAMES], [None] * 6, "N",
                                      [f"test statistic g of the {m}: the force it failed to deliver, fast "
                                       "mean less the baseline (thruster_monitor.py)" for m in MOTOR_MEANINGS])
        self.gains = self.declare("output", [f"response_gain_{m}" for m in MOTOR_NAMES], [None] * 6, "1",
                                  [f"response test: the gain of the {m}'s command in its measured rate, 1 "
                                   "where not believed (thruster_response.py)" for m in MOTOR_MEANINGS])
        self.detection = self.declare("output", ["detection_time"], [None], "s",
                                      ["time the fault was detected; -1 before a detection"])
        self.flags = self.declare_integers("output", ["fault_detected", "fault_motor", "detected_by"],
                                           [None, None, None],
                                           ["1 once a motor is declared failed",
                                            "the motor declared failed, 1-6 in eq 15's order; 0 none",
                                            "the test that declared it: 1 the residual bank, 2 the "
                                            "response test; 0 none"])
        self.thresholds = self.declare("parameter", [f"threshold_{m}" for m in MOTOR_NAMES], THRESHOLD, "N",
                                       [f"detection threshold T_j of the {m}'s residual" for m in MOTOR_MEANINGS],
                                       minimum=0.0, exclusive=True)
        self.times = self.declare(
            "parameter", ["fast_time", "slow_time", "persistence", "arming_time", "excitation"],
            [FAST_TIME, SLOW_TIME, PERSISTENCE, ARMING_TIME, EXCITATION], ["s", "s", "s", "s", "N2.s"],
            ["time constant of the residual's fast filter", "time constant of the baseline (slow) filter",
             "how long a residual must stay above its threshold", "time from which the bank decides",
             "command energy sum f^2 h before an effectiveness other than 0 is believed"],
            minimum=0.0, exclusive=[True, True, False, False, False])
        self.declare_integer("response_test", 0, "1: the response test on the measured rates p_meas, "
                             "q_meas, r_meas beside the residual bank (connect a gyro's); 0: the bank alone")
        self.response_thresholds = self.declare(
            "parameter", [f"response_threshold_{m}" for m in MOTOR_NAMES], RESPONSE_THRESHOLD, "1",
            [f"response test: the {m}'s gain below which it is suspect" for m in MOTOR_MEANINGS], minimum=0.0)
        self.response_times = self.declare(
            "parameter", ["response_filter_time", "response_window_time", "response_persistence",
                          "motor_time_constant"],
            [FILTER_TIME, WINDOW_TIME, RESPONSE_PERSISTENCE, DATASHEET_TIME_CONSTANT], "s",
            ["response test: the state-variable filter's time constant",
             "response test: the forgetting time of its least squares",
             "response test: how long a gain must stay below its threshold",
             "the motors' first-order time constant the response test assumes"],
            minimum=0.0, exclusive=[True, True, False, True])
        self.vehicle = declare_vehicle(self, "nominal")

    def setup(self) -> None:
        nominal = vehicle_parameters(self.vehicle)
        dynamics = VehicleDynamics(nominal)
        fast, slow, persistence, arming, excitation = (float(v) for v in self.times.get())
        settings = MonitorSettings(fast, slow, tuple(float(v) for v in self.thresholds.get()), persistence,
                                   arming, excitation)
        allocation = allocation_matrix(nominal)
        self.law = ThrusterMonitor(dynamics.mass_diagonal, dynamics.drag, allocation, settings,
                                   self._response_test(dynamics.mass_diagonal[3:], allocation[3:]))
        self._publish()

    def _response_test(self, inertia, arms) -> ResponseTest | None:
        if self.response_test not in (0, 1):
            raise ModelError(f"parameter response_test = {self.response_test!r}: must be 0 (the residual "
                             "bank alone) or 1 (the response test beside it)")
        if not self.response_test:
            return None
        filter_time, window_time, persistence, lag = (float(v) for v in self.response_times.get())
        thresholds = tuple(float(v) for v in self.response_thresholds.get())
        return ResponseTest(inertia, arms, ResponseSettings(filter_time=filter_time, window_time=window_time,
                                                            threshold=thresholds, persistence=persistence,
                                                            lag=lag))

    def step(self, current_time: float, step_size: float) -> None:
        self.law.update(current_time + step_size, self.state.get()[:6], self.commands.get(), step_size,
                        self.rates.get())
        self._publish()

    def _publish(self) -> None:
        law = self.law
        self.effectiveness.set(law.effectiveness)
        self.residuals.set(law.statistic)
        self.gains.set(law.response.gain if law.response is not None else NO_RESPONSE_GAINS)
        self.detection.set(np.array([law.detection_time if law.failed >= 0 else -1.0]))
        self.flags.set([int(law.failed >= 0), law.failed + 1, law.detected_by])

    def internal_state(self) -> dict:
        law = self.law
        return {"fast": law.fast.tolist(), "slow": law.slow.tolist(), "above": law.above.tolist(),
                "failed": law.failed, "detection_time": law.detection_time,
                "effectiveness": law.effectiveness.tolist(), "baseline": law._baseline.tolist(),
                "moment": law._moment.tolist(), "statistic": law.statistic.tolist(),
                "previous": None if law._previous is None else law._previous.tolist(),
                "detected_by": law.detected_by,
                "response": None if law.response is None else law.response.internal_state()}

    def restore_internal_state(self, state: dict) -> None:
        law = self.law
        for name in ("fast", "slow", "above", "effectiveness", "statistic"):
            setattr(law, name, np.array(state[name], float))
        law.failed, law.detection_time = int(state["failed"]), float(state["detection_time"])
        law._baseline, law._moment = np.array(state["baseline"], float), np.array(state["moment"], float)
        law._previous = None if state["previous"] is None else np.array(state["previous"], float)
        law.detected_by = int(state["detected_by"])
        if law.response is not None:
            law.response.restore_internal_state(state["response"])
