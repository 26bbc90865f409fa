"""Preallocated ctypes buffers for the per-step value transfers of one FMU.

A port is a fixed list of value references with the buffer that fmi2GetReal or
fmi2SetReal (fmi2GetInteger, fmi2SetInteger) reads or writes, so that a step
converts no Python list per variable.
"""
from __future__ import annotations

import ctypes

import numpy as np
from fmpy.fmi2 import fmi2Integer, fmi2Real, fmi2ValueReference


class RealPort:
    """A fixed list of Real value references with its preallocated buffers.

    ``values``, if given, is the float64 array the buffer is to be: the
    master passes a slice of its one vector of every output, so that
    fmi2GetReal writes straight into it and nothing is copied afterwards.
    """

    def __init__(self, value_references: list[int], values: np.ndarray | None = None) -> None:
        self.size = len(value_references)
        self.references = (fmi2ValueReference * self.size)(*value_references)
        #: The count as a ctypes object: the per-step calls carry no argtypes to convert it.
        self.count = ctypes.c_size_t(self.size)
        if values is None:
            self.buffer = (fmi2Real * self.size)()
            self.values = np.ctypeslib.as_array(self.buffer) if self.size else np.zeros(0)
        else:
            if values.dtype != np.float64 or values.shape != (self.size,) or not values.flags.c_contiguous:
                raise ValueError(f"a port of {self.size} Reals needs a contiguous float64 array of that "
                                 f"length, not {values.dtype} {values.shape}")
            self.buffer = (fmi2Real * self.size).from_buffer(values)   # shares values' memory
            self.values = values


class IntegerPort:
    """A fixed list of Integer value references (counters, flags) with its buffer; the
    master's vector holds their values as float64 (exact below 2**53)."""

    def __init__(self, value_references: list[int]) -> None:
        self.size = len(value_references)
        self.references = (fmi2ValueReference * self.size)(*value_references)
        self.count = ctypes.c_size_t(self.size)
        self.buffer = (fmi2Integer * self.size)()
        self.values = np.ctypeslib.as_array(self.buffer) if self.size else np.zeros(0, dtype=np.int32)
