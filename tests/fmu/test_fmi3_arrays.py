"""The arrays of our FMUs' FMI 3.0 forms (fmus/common/fmi3_arrays.py): the six thrusts
and the 12-state estimate as views of the FMI 2.0 scalars, the estimators' error
covariance as a 12 x 12 matrix; the wrapper's array path (native/arrays3.cpp) and the
master's elements (orchestration/engine/fmi3_elements.py).  That systems of both
versions connect through the elements is tests/system/test_paper_timeseries_hash.py's
mixed case."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave

from subjugator.engine.fmi3_elements import ArrayElement, transfers

THRUSTS = {"f_xL": 40.0, "f_xR": 40.0, "f_yT": 0.0, "f_yB": 0.0, "f_zF": 5.0, "f_zB": 0.0}
STATES = ["u", "v", "w", "p", "q", "r", "x", "y", "z", "roll", "pitch", "yaw"]


@pytest.mark.parametrize("name", ["SubjugatorEKF.fmu", "SubjugatorAdaptiveEKF.fmu"])
def test_the_estimate_and_the_covariance_are_the_fmi2_outputs_as_arrays(fmu_directory, fmu3_directory,
                                                                        name: str) -> None:
    """The same thrusts in; the ``estimate`` array equals the twelve scalars of the FMI 2.0
    run to the bit, and the ``covariance`` matrix is symmetric with the ``P_*`` on its
    diagonal, at every output point."""
    outputs2 = STATES + [f"P_{s}" for s in STATES]
    fmi2 = simulate_fmu(str(fmu_directory / name), stop_time=2.0, output_interval=0.1, start_values=THRUSTS,
                        output=outputs2)
    fmi3 = simulate_fmu(str(fmu3_directory / name), stop_time=2.0, output_interval=0.1,
                        start_values={"thrust": np.array(list(THRUSTS.values()))},
                        output=["estimate", "covariance"] + [f"P_{s}" for s in STATES])
    estimate = np.column_stack([fmi2[s] for s in STATES])
    assert np.array_equal(fmi3["estimate"].reshape(len(fmi3), 12), estimate)
    assert np.any(estimate[-1] != 0.0)
    covariance = fmi3["covariance"].reshape(len(fmi3), 12, 12)
    variances = np.column_stack([fmi2[f"P_{s}"] for s in STATES])
    assert np.array_equal(np.diagonal(covariance, axis1=1, axis2=2), variances)
    assert np.array_equal(covariance, np.transpose(covariance, (0, 2, 1)))


def test_the_wrapper_refuses_a_wrong_number_of_values_and_setting_a_computed_array(fmu3_directory,
                                                                                 tmp_path) -> None:
    path = fmu3_directory / "SubjugatorEKF.fmu"
    description = read_model_description(str(path))
    variables = {v.name: v for v in description.modelVariables}
    messages: list[str] = []
    slave = FMU3Slave(guid=description.guid, unzipDirectory=extract(str(path), str(tmp_path / "ekf")),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="ekf")
    slave.instantiate(logMessage=lambda env, status, category, message: messages.append(message.decode()))
    try:
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        thrust, covariance = variables["thrust"].valueReference, variables["covariance"].valueReference
        assert len(slave.getFloat64([covariance], nValues=144)) == 144
        assert slave.getFloat64([thrust, variables["P_u"].valueReference], nValues=7)[-1] == 0.01 ** 2
        with pytest.raises(Exception):
            slave.getFloat64([thrust], nValues=5)
        assert messages[-1] == ("fmi3GetFloat64: 5 values were passed for 6 (the scalars and the arrays' "
                                "elements asked for)")
        with pytest.raises(Exception):
            slave.setFloat64([covariance], [0.0] * 144)
        assert messages[-1] == (f"fmi3SetFloat64: value reference {covariance} is an output array, "
                                f"which cannot be set")
        slave.terminate()
    finally:
        slave.freeInstance()


def test_an_input_array_partly_connected_sends_its_start_for_the_other_elements() -> None:
    """Elements 1 and 5 of a six-element input connected, and one scalar: one call, seven
    values, the unconnected four at their starts."""
    starts = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    elements = [ArrayElement(f"e{i}", 7, "Float64", "input", "continuous", "N", str(starts[i]), "", i, 6, starts)
                for i in (0, 4)]

    class Scalar:
        name, valueReference, type = "s", 3, "Float64"

    (transfer,) = transfers([(elements[0], 10), (Scalar(), 11), (elements[1], 12)])
    assert (transfer.size, transfer.count, list(transfer.references)) == (2, 7, [7, 3])
    assert list(transfer.slots) == [0, 6, 4] and list(transfer.positions) == [10, 11, 12]
    latest = np.arange(20, dtype=float)
    transfer.values[transfer.slots] = latest[transfer.positions]
    assert list(transfer.values) == [10.0, 2.0, 3.0, 4.0, 12.0, 6.0, 11.0]
