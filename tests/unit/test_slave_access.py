"""get_real/set_real by value reference: any order, any subset, the same answer as per variable.

The slaves resolve each list of value references once (a slice of their
store for a block of consecutive variables, positions otherwise); these
tests make sure the shortcut never changes what a host reads or writes.
"""
from __future__ import annotations

import pytest

from subjugator.fmus.plant.plant_fmu import SubjugatorPlant


def _references(slave: SubjugatorPlant, causality: str) -> list[int]:
    return [v.value_reference for v in slave.vars.values()
            if v.causality.name == causality and type(v).__name__ == "Real"]


@pytest.mark.parametrize("order", ["block", "reversed", "every_other", "repeated"])
def test_set_then_get_agrees_with_the_variables_themselves(order: str) -> None:
    slave = SubjugatorPlant(instance_name="access")
    inputs = _references(slave, "input")
    chosen = {"block": inputs, "reversed": inputs[::-1], "every_other": inputs[::2],
              "repeated": inputs[:2] + inputs[:1]}[order]
    values = [float(10 * i + 1) for i in range(len(chosen))]
    for _ in range(2):                         # the second pass goes through the remembered access
        slave.set_real(chosen, values)
        expected = {}
        for vr, value in zip(chosen, values):
            expected[vr] = value               # a repeated reference keeps its last value
        assert slave.get_real(chosen) == [expected[vr] for vr in chosen]
        assert [slave.vars[vr].getter() for vr in chosen] == [expected[vr] for vr in chosen]
        assert len(slave._real) == len(slave.specs)     # the store never grows or shrinks


def test_outputs_read_in_any_order() -> None:
    slave = SubjugatorPlant(instance_name="access")
    outputs = _references(slave, "output")
    for position, vr in enumerate(outputs):
        slave.vars[vr].setter(float(position))
    assert slave.get_real(outputs[::-1]) == [float(p) for p in range(len(outputs))][::-1]
    assert slave.get_real(outputs[3:4]) == [3.0]


def test_an_unknown_reference_is_refused() -> None:
    slave = SubjugatorPlant(instance_name="access")
    with pytest.raises(KeyError):
        slave.get_real([10 ** 6])


def test_the_last_list_is_remembered_by_its_items_not_its_identity() -> None:
    """A host may change the list it passed (the native wrapper reuses one): the slave
    keeps a copy, so the same object with other items, or another list of the same
    length, is resolved again; Integer inputs likewise."""
    slave = SubjugatorPlant(instance_name="access")
    outputs = _references(slave, "output")
    for position, vr in enumerate(outputs):
        slave.vars[vr].setter(float(position))
    asked = outputs[:4]
    assert slave.get_real(asked) == [0.0, 1.0, 2.0, 3.0]
    asked[:] = outputs[4:8]                      # the same list object, other references
    assert slave.get_real(asked) == [4.0, 5.0, 6.0, 7.0]
    assert slave.get_real(outputs[:4]) == [0.0, 1.0, 2.0, 3.0]
    inputs = _references(slave, "input")
    slave.set_real(inputs[:2], [1.5, 2.5])
    slave.set_real(inputs[2:4], [3.5, 4.5])      # same length, other references
    assert slave.get_real(inputs[:4]) == [1.5, 2.5, 3.5, 4.5]
    counters = [v.value_reference for v in slave.vars.values()
                if type(v).__name__ == "Integer" and v.causality.name == "output"]
    slave._integer[:] = list(range(len(slave._integer)))
    first = slave.get_integer(counters[:2])
    assert slave.get_integer(counters[2:4]) != first and slave.get_integer(counters[:2]) == first
    seed = next(v.value_reference for v in slave.vars.values() if v.name == "seed")
    assert slave.get_integer([seed]) == [slave.seed]          # a parameter: pythonfmu's getter


def test_a_list_over_two_blocks_reads_and_writes_as_runs() -> None:
    """The plant's Real outputs in value-reference order are two runs of its store (its
    master port): read as two slices, the same values as variable by variable; written
    likewise, from a list or a tuple; a scattered list keeps its positions."""
    from subjugator.fmus.common.fmi_variables import Runs
    slave = SubjugatorPlant(instance_name="access")
    outputs = _references(slave, "output")
    slave.get_real(outputs)
    assert isinstance(slave._last_get_real[1], Runs) and len(slave._last_get_real[1]) == 2
    for position, vr in enumerate(outputs):
        slave.vars[vr].setter(float(position))
    assert slave.get_real(outputs) == [float(p) for p in range(len(outputs))]
    written = tuple(float(-p) for p in range(len(outputs)))
    slave.set_real(outputs, written)
    assert [slave.vars[vr].getter() for vr in outputs] == list(written)
    scattered = outputs[::3]
    assert slave.get_real(scattered) == list(written[::3])
    assert not isinstance(slave._last_get_real[1], Runs)


def test_the_direct_store_is_offered_only_while_the_host_access_is_the_base_classes() -> None:
    """The FMI wrapper reads and writes fmi_direct_store's lists instead of calling get_real
    and the others; a slave that overrides one of them must keep the host on its method."""
    slave = SubjugatorPlant(instance_name="access")
    reals, real_index, integers, integer_index = slave.fmi_direct_store
    assert reals is slave._real and integers is slave._integer
    assert all(slave.get_real([vr]) == [reals[p]] for vr, p in real_index.items())
    assert all(slave.get_integer([vr]) == [integers[p]] for vr, p in integer_index.items())

    class Filtering(SubjugatorPlant):
        def set_real(self, vrs, values):
            super().set_real(vrs, [min(v, 1.0) for v in values])

    assert Filtering(instance_name="filtering").fmi_direct_store is None
