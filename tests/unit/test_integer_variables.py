"""Integer inputs and outputs (sample counters, validity flags) in the FMI base and the engine.

A counter unit publishes an Integer output that a listener reads through an Integer
input; the engine carries it in its float64 vector of latest outputs, exactly.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from fmpy import read_model_description

from subjugator.fmus.common.fmi_slave import SubjugatorSlave
from subjugator.engine import InProcessSimulation
from subjugator.ssp import Component, Connection, Connector, SystemStructure


class Counter(SubjugatorSlave):
    """count rises by `stride` at each step; flag is 1 on odd counts."""

    component = "counter"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.declare_integer("stride", 1, "increment per step", minimum=1)
        self.level = self.declare("output", ["level"], [None], "1", ["count as a Real"])
        self.counts = self.declare_integers("output", ["count", "flag"], [None, None],
                                            ["samples so far", "1 on an odd count"], minimum=0)

    def setup(self) -> None:
        self.counts.set([0, 0])
        self.level.set([0.0])

    def step(self, current_time: float, step_size: float) -> None:
        count = int(self.counts.get()[0]) + self.stride
        self.counts.set(np.array([count, count % 2]))
        self.level.set([float(count)])


class Listener(SubjugatorSlave):
    """seen = the last count received; refuses a flag outside 0/1."""

    component = "listener"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.received = self.declare_integers("input", ["count_in"], [0], ["a counter"], minimum=0)
        self.flag = self.declare_integers("input", ["flag_in"], [0], ["a 0/1 flag"], minimum=0, maximum=1)
        self.seen = self.declare("output", ["seen", "flag_seen"], [None, None], "1",
                                 ["count_in as a Real", "flag_in as a Real"])

    def step(self, current_time: float, step_size: float) -> None:
        self.seen.set([float(self.received.get()[0]), float(self.flag.get()[0])])


def _system() -> SystemStructure:
    counter = Component("counter", "counter.fmu", [Connector("count", "output", "Integer"),
                                                   Connector("flag", "output", "Integer")])
    listener = Component("listener", "listener.fmu", [Connector("count_in", "input", "Integer"),
                                                      Connector("flag_in", "input", "Integer")])
    return SystemStructure("integers", [counter, listener],
                           [Connection("counter", "count", "listener", "count_in"),
                            Connection("counter", "flag", "listener", "flag_in")], 0.0, 0.05, 0.01)


def test_an_integer_output_reaches_an_integer_input_exactly() -> None:
    result = InProcessSimulation(_system(), classes={"counter": Counter, "listener": Listener},
                                 parameters={"counter.stride": 3}).run()
    assert result.ok, result.error
    count = result.column("counter.count")
    assert count.tolist() == [0.0, 3.0, 6.0, 9.0, 12.0, 15.0]
    assert result.column("counter.flag").tolist() == [0.0, 1.0, 0.0, 1.0, 0.0, 1.0]
    # Gauss-Seidel: the listener steps after the counter and sees this step's count
    assert result.column("listener.seen")[1:].tolist() == count[1:].tolist()
    assert result.column("listener.flag_seen")[1:].tolist() == result.column("counter.flag")[1:].tolist()
    # Real outputs come first in a unit's columns, then Integer ones
    assert result.columns.index("counter.level") < result.columns.index("counter.count")


def test_an_integer_input_out_of_its_range_is_refused_naming_it() -> None:
    listener = Listener(instance_name="l")
    listener.exit_initialization_mode()
    listener.set_integer([_vr(listener, "flag_in")], [2])
    assert listener.do_step(0.0, 0.01) is False
    assert "input flag_in = 2 is outside [0, 1]" in listener.log_queue[-1].msg


def _vr(slave: SubjugatorSlave, name: str) -> int:
    return next(v.value_reference for v in slave.vars.values() if v.name == name)


def test_get_and_set_integer_mix_the_store_and_integer_parameters() -> None:
    counter = Counter(instance_name="c")
    stride, count, flag = (_vr(counter, n) for n in ("stride", "count", "flag"))
    counter.set_integer([count, flag], [7, 1])
    assert counter.get_integer([flag, count]) == [1, 7]
    counter.set_integer([stride], [4])
    assert counter.get_integer([stride, count]) == [4, 7] and counter.stride == 4


def test_the_fmu_state_keeps_the_integers() -> None:
    counter = Counter(instance_name="c")
    counter.exit_initialization_mode()
    counter.do_step(0.0, 0.01)
    saved = counter._get_fmu_state()
    counter.do_step(0.01, 0.01)
    counter._set_fmu_state(saved)
    assert counter.get_integer([_vr(counter, "count")]) == [1]


def test_the_model_description_of_integers_validates(tmp_path: Path) -> None:
    from xml.etree.ElementTree import ElementTree
    listener = Listener(instance_name="l")
    path = tmp_path / "modelDescription.xml"
    ElementTree(listener.to_xml()).write(path, encoding="utf-8", xml_declaration=True)
    md = read_model_description(str(path), validate=True)          # fmpy's schema and rules
    variables = {v.name: v for v in md.modelVariables}
    assert variables["flag_in"].type == "Integer" and variables["flag_in"].variability == "discrete"
    assert (variables["flag_in"].min, variables["flag_in"].max) == ("0", "1")
    assert variables["flag_in"].start == "0"
    outputs = [u.variable.name for u in md.outputs]
    assert outputs == ["seen", "flag_seen"]
    counter = Counter(instance_name="c")
    ElementTree(counter.to_xml()).write(path, encoding="utf-8", xml_declaration=True)
    md = read_model_description(str(path), validate=True)
    assert [u.variable.name for u in md.initialUnknowns] == ["level", "count", "flag"]
    assert all(u.dependencies == [md.modelVariables[0]] for u in md.initialUnknowns)   # on stride alone


def test_the_plants_counters_travel_through_an_ssd_file(tmp_path: Path) -> None:
    """Integer connectors written and read back by orchestration/ssp, checked against the
    plant's variables and run: the listener sees each step's gyro count."""
    from subjugator.fmus.plant.plant_fmu import SubjugatorPlant
    from subjugator.ssp import read_ssd, write_ssd
    from subjugator.systems import Part, component
    plant = component(Part("plant", "SubjugatorPlant"))
    assert {c.name: c.type for c in plant.connectors}["count_gyro"] == "Integer"
    listener = Component("listener", "listener.fmu", [Connector("count_in", "input", "Integer"),
                                                      Connector("flag_in", "input", "Integer")])
    system = SystemStructure("counters", [plant, listener],
                             [Connection("plant", "count_gyro", "listener", "count_in"),
                              Connection("plant", "dvl_valid", "listener", "flag_in")], 0.0, 0.05, 0.01)
    write_ssd(system, tmp_path / "counters.ssd", {"N": {"kg": 1, "m": 1, "s": -2}, "m/s": {"m": 1, "s": -1},
                                                  "rad/s": {"rad": 1, "s": -1}, "m": {"m": 1}, "rad": {"rad": 1}})
    read = read_ssd(tmp_path / "counters.ssd")
    assert {c.name: c.type for c in read.component("plant").connectors}["dvl_valid"] == "Integer"
    result = InProcessSimulation(read, classes={"plant": SubjugatorPlant, "listener": Listener}).run()
    assert result.ok, result.error
    assert result.column("listener.seen").tolist() == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    assert result.column("plant.count_gyro").tolist() == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
