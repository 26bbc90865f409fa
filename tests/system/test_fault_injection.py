"""The thruster-fault block in a system (systems/realistic_faults.ssd, realistic_fdi.ssd):
set from the parameters as --set sets them, it kills the motor at its time, and the
monitor in realistic_fdi.ssd isolates that motor and tells the controller's QP."""
from __future__ import annotations

import numpy as np

from subjugator import api

DEAD_FRONT_HEAVE = {"faults.fault_kind": 3, "faults.fault_motor": 5, "faults.fault_time": 35.0}


def test_the_fault_block_kills_its_motor_at_its_time() -> None:
    run = api.simulate("realistic_faults", parameters=DEAD_FRONT_HEAVE, stop_time=36.0)
    assert run.ok, run.result.error
    t = np.asarray(run["time"])
    delivered, commanded = np.asarray(run["faults.f_zF"]), np.asarray(run["controller.f_zF"])
    before, after = t < 35.0, t > 35.0
    assert np.array_equal(delivered[before], commanded[before])
    assert np.all(delivered[after] == 0.0) and np.any(commanded[after] != 0.0)
    assert np.array_equal(np.asarray(run["faults.f_zB"]), np.asarray(run["controller.f_zB"]))


def test_the_monitor_isolates_the_dead_motor_and_the_qp_leaves_it_out() -> None:
    run = api.simulate("realistic_fdi", parameters=DEAD_FRONT_HEAVE, stop_time=45.0)
    assert run.ok, run.result.error
    t = np.asarray(run["time"])
    detected = np.asarray(run["monitor.fault_detected"]) > 0
    assert detected.any()
    assert 35.0 < t[np.argmax(detected)] < 45.0
    assert np.asarray(run["monitor.fault_motor"])[-1] == 5
    after = t > t[np.argmax(detected)] + 0.02
    assert np.all(np.asarray(run["controller.f_zF"])[after] == 0.0)       # the QP's box [0, 0]
