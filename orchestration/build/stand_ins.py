"""Stand-in FMUs: for every component of a system, a pythonfmu FMU with the same
connectors that computes nothing (its outputs keep their values), built as the
project's FMUs are (pythonfmu's builder, our FMI wrapper).

They give the floor of a system's per-step cost: the same graph, stepped by the
same master, with no model in it (benchmarks/scale.py).  Built with
``direct_store=True`` they also offer the wrapper their values list
(``fmi_direct_store``, as the project's FMUs do), so that the host's get and set
make no Python call: the floor of that wrapper path, reported beside the plain
pythonfmu one.  A stand-in also has a
parameter ``abort_at_s``: from that time on its doStep kills its own process
with SIGSEGV, which is how the tests make a run crash in native code.
"""
from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path

from pythonfmu.builder import FmuBuilder

from subjugator.build.native import wrapper as native_wrapper
from subjugator.ssp import SystemStructure, write_ssd

SCRIPT = '''"""A stand-in for component {component!r}: its connectors, no model."""
import os
import signal

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

INPUTS = {inputs!r}
OUTPUTS = {outputs!r}


class {identifier}(Fmi2Slave):
    author = "Subjugator FMI toolkit contributors"
    description = "stand-in with the connectors of {component}, computing nothing"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.values = [0.0] * (len(INPUTS) + len(OUTPUTS))
        self.abort_at_s = -1.0
        self.slices = {{}}
        for i, name in enumerate(INPUTS + OUTPUTS):
            causality = Fmi2Causality.input if i < len(INPUTS) else Fmi2Causality.output
            self.register_variable(Real(name, causality=causality, start=0.0 if i < len(INPUTS) else None,
                                        getter=lambda i=i: self.values[i],
                                        setter=lambda v, i=i: self.values.__setitem__(i, v)))
        self.register_variable(Real("abort_at_s", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable,
                                    description="kill this process (SIGSEGV) from this time on; < 0: never"))
        self.abort_reference = len(INPUTS) + len(OUTPUTS)

    def _slice(self, vrs):
        key = tuple(vrs)
        found = self.slices.get(key)
        if found is None:
            found = self.slices[key] = (slice(key[0], key[-1] + 1) if key == tuple(range(key[0], key[-1] + 1))
                                        else key)
        return found

    def get_real(self, vrs):
        if self.abort_reference in vrs:
            return super().get_real(vrs)
        found = self._slice(vrs)
        return self.values[found] if isinstance(found, slice) else [self.values[i] for i in found]

    def set_real(self, vrs, values):
        if self.abort_reference in vrs:
            return super().set_real(vrs, values)
        found = self._slice(vrs)
        if isinstance(found, slice):
            self.values[found] = values
        else:
            for i, value in zip(found, values):
                self.values[i] = value

    def do_step(self, current_time, step_size):
        if 0.0 <= self.abort_at_s <= current_time:
            os.kill(os.getpid(), signal.SIGSEGV)
        return True
'''

#: What a direct-store stand-in adds: its values list, value reference i at position i
#: (the variables are registered in that order; abort_at_s is left to set_real).
DIRECT_STORE = '''
    @property
    def fmi_direct_store(self):
        return self.values, {{i: i for i in range(len(self.values))}}, [], {{}}
'''


def identifier(component: str) -> str:
    return f"StandIn{component[:1].upper()}{component[1:]}"


def build_stand_in(system: SystemStructure, component: str, destination: Path, library: Path,
                   direct_store: bool = False) -> Path:
    """The stand-in FMU of ``component``: inputs first, then outputs, in the system's order."""
    connectors = system.component(component).connectors
    name = identifier(component)
    inputs = [c.name for c in connectors if c.kind == "input" and c.type == "Real"]
    outputs = [c.name for c in connectors if c.kind == "output" and c.type == "Real"]
    with tempfile.TemporaryDirectory(prefix=f"{name}_") as staging:
        script = Path(staging) / f"{name}.py"
        script.write_text((SCRIPT + (DIRECT_STORE if direct_store else "")).format(
            component=component, identifier=name, inputs=inputs, outputs=outputs))
        fmu = FmuBuilder.build_FMU(script, dest=destination / f"{name}.fmu")
    native_wrapper.install(fmu, library)
    return Path(fmu)


def build_stand_in_system(system: SystemStructure, destination: Path, direct_store: bool = False) -> Path:
    """Stand-ins of every component in ``destination``, and ``destination/stand_ins.ssd``:
    the same connections and experiment, no parameter bindings."""
    destination.mkdir(parents=True, exist_ok=True)
    library = native_wrapper.compile_wrapper(destination / "native")
    components = []
    for component in system.components:
        fmu = build_stand_in(system, component.name, destination, library, direct_store)
        components.append(dataclasses.replace(component, source=fmu.name, parameters={}))
    path = destination / "stand_ins.ssd"
    write_ssd(dataclasses.replace(system, name=f"{system.name}_stand_ins", components=components,
                                  base_directory=destination), path)
    return path
