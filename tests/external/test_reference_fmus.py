"""The Modelica Reference-FMUs (tests/reference_fmus/) under our master, against fmpy's own
simulate_fmu: every co-simulation Reference-FMU that fmpy runs, each as a one-component SSP
system, and chains of them through Feedthrough, whose outputs equal its inputs, so that a
connected input that reaches its FMU late shows as a difference at once.

fmpy steps from t_k to (k + 1) h in floating point, our master on an integer nanosecond grid
(subjugator.engine.schedule); the step sizes differ by an ulp here and there, so the
comparison allows a relative 1e-9 and reports how many values are bit-identical.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from subjugator.engine import CoSimulation
from subjugator.ssp import Component, Connection, Connector, SystemStructure, read_ssd, write_ssd

RELATIVE = 1e-9
ABSOLUTE = 1e-12


@dataclass(frozen=True)
class Case:
    """A Reference-FMU and the experiment both hosts run it over."""

    model: str
    stop_time: float
    step_size: float
    versions: tuple[int, ...] = (2, 3)


#: Every Reference-FMU with a co-simulation interface.  Clocks has none (scheduled execution
#: only).  Stair asks to terminate at 9 s (fmi2Discard with fmi2Terminated; FMI 3.0's
#: terminateSimulation), which fmpy honours as the end and our master takes for a failure,
#: so it runs to 8.8 s.  Roberts' default stop time is 1e8 s at a 1e-3 s internal step.
CASES = (
    Case("BouncingBall", 3.0, 0.01),
    Case("Dahlquist", 10.0, 0.1),
    Case("Feedthrough", 2.0, 0.01),
    Case("Resource", 1.0, 0.1),
    Case("Stair", 8.8, 0.2),
    Case("VanDerPol", 20.0, 0.01),
    Case("Roberts", 1.0, 0.01, (3,)),
)


def write_system(path: Path, components: list[Component], connections: list[Connection],
                 stop_time: float, step_size: float) -> SystemStructure:
    """Write the system as an .ssd and read it back: the master runs what the file says."""
    write_ssd(SystemStructure(path.stem, components, connections, 0.0, stop_time, step_size), path)
    return read_ssd(path)


def master_run(system: SystemStructure):
    result = CoSimulation(system).run()
    assert result.ok, result.error
    return result


def fmpy_run(fmu: Path, case: Case, start_values: dict | None = None) -> np.ndarray:
    return simulate_fmu(str(fmu), fmi_type="CoSimulation", start_time=0.0, stop_time=case.stop_time,
                        output_interval=case.step_size, start_values=start_values or {})


def recorded_outputs(fmu: Path) -> list[str]:
    """The outputs our master records: Real and Integer ones (FMI 3.0: floats and integers)."""
    kinds = ("Real", "Integer", "Enumeration", "Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16",
             "Int32", "UInt32", "Int64", "UInt64")
    return [v.name for v in read_model_description(str(fmu)).modelVariables
            if v.causality == "output" and v.type in kinds and not v.dimensions]


def assert_same(ours: np.ndarray, theirs: np.ndarray, what: str) -> int:
    """Equal within RELATIVE; the number of bit-identical values."""
    assert ours.shape == theirs.shape, f"{what}: {ours.shape} rows here, {theirs.shape} in fmpy"
    np.testing.assert_allclose(ours, theirs.astype(float), rtol=RELATIVE, atol=ABSOLUTE, err_msg=what)
    return int(np.sum(ours == theirs))


def single(fmu: Path, case: Case, tmp_path: Path) -> SystemStructure:
    return write_system(tmp_path / f"{case.model}.ssd", [Component(case.model, str(fmu))], [],
                        case.stop_time, case.step_size)


@pytest.mark.parametrize("case", [c for c in CASES if 2 in c.versions], ids=lambda c: c.model)
def test_each_fmi2_reference_fmu_runs_as_fmpy_runs_it(reference_fmus, case: Case, tmp_path) -> None:
    fmu = reference_fmus[2] / f"{case.model}.fmu"
    ours = master_run(single(fmu, case, tmp_path))
    theirs = fmpy_run(fmu, case)
    outputs = recorded_outputs(fmu)
    assert outputs, f"{case.model} has no output to compare"
    assert_same(ours.column("time"), theirs["time"], "time")
    for name in outputs:
        assert_same(ours.column(f"{case.model}.{name}"), theirs[name], f"{case.model}.{name}")


def test_a_feedthrough_chain_passes_every_value_on_from_initialization(reference_fmus, tmp_path) -> None:
    """Stair's counter and VanDerPol's x0 through two Feedthroughs in a row: each Feedthrough's
    output at every communication point, t = 0 included, is the value at its input, which is
    the output of the FMU before it.  At t = 0 that holds only if the master sets connected
    inputs before it leaves initialization mode (FMI 2.0, 4.2.4: the outputs of
    fmi2ExitInitializationMode depend on the inputs set in initialization mode)."""
    fmus = reference_fmus[2]
    case = Case("chain", 8.8, 0.2)
    components = [
        Component("stair", str(fmus / "Stair.fmu"), [Connector("counter", "output", "Integer")]),
        Component("vdp", str(fmus / "VanDerPol.fmu"), [Connector("x0", "output", "Real")]),
        Component("first", str(fmus / "Feedthrough.fmu"),
                  [Connector("Int32_input", "input", "Integer"), Connector("Float64_continuous_input", "input", "Real"),
                   Connector("Int32_output", "output", "Integer"),
                   Connector("Float64_continuous_output", "output", "Real")]),
        Component("second", str(fmus / "Feedthrough.fmu"),
                  [Connector("Int32_input", "input", "Integer"), Connector("Float64_continuous_input", "input", "Real")]),
    ]
    connections = [Connection("stair", "counter", "first", "Int32_input"),
                   Connection("vdp", "x0", "first", "Float64_continuous_input"),
                   Connection("first", "Int32_output", "second", "Int32_input"),
                   Connection("first", "Float64_continuous_output", "second", "Float64_continuous_input")]
    ours = master_run(write_system(tmp_path / "chain.ssd", components, connections, case.stop_time,
                                   case.step_size))
    stair = fmpy_run(fmus / "Stair.fmu", case)
    vdp = fmpy_run(fmus / "VanDerPol.fmu", case)
    assert_same(ours.column("stair.counter"), stair["counter"], "stair.counter")
    assert_same(ours.column("vdp.x0"), vdp["x0"], "vdp.x0")
    for name in ("first", "second"):
        assert_same(ours.column(f"{name}.Int32_output"), stair["counter"], f"{name}.Int32_output")
        assert_same(ours.column(f"{name}.Float64_continuous_output"), vdp["x0"], f"{name}.Float64_continuous_output")
