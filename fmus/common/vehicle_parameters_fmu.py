"""The vehicle model's parameters as FMU variables, for every FMU that carries the model.

The FMI base (fmi_slave.py, fmi_variables.py) is generic and knows no vehicle.  The FMUs that
carry the model (plant, controllers, estimator) declare its parameters
here, all from one table (vehicle.parameter_table), so that their names,
units, defaults and legal ranges cannot drift apart, and read them back as
the model's VehicleParameters.
"""
from __future__ import annotations

from typing import Sequence

from .fmi_slave import SubjugatorSlave
from .fmi_variables import Block
from .vehicle import VehicleParameters, parameter_table, parameters_from_values


def declare_vehicle(slave: SubjugatorSlave, qualifier: str,
                    only: Sequence[str] | None = None) -> Block:
    """The vehicle model's parameters as a block of ``slave``, each with its legal range.

    ``qualifier`` says whose vehicle it is ("true" in the plant, "nominal"
    in a controller or estimator); ``only`` keeps a subset, in table order.
    """
    rows = [r for r in parameter_table() if only is None or r.name in only]
    return slave.declare("parameter", [r.name for r in rows], [r.value for r in rows],
                         [r.unit for r in rows], [f"{qualifier} {r.meaning}" for r in rows],
                         minimum=0.0, exclusive=[r.strictly_positive for r in rows])


def vehicle_parameters(block: Block) -> VehicleParameters:
    """The vehicle that a full block of :func:`declare_vehicle` describes, at its current values."""
    return parameters_from_values(block.as_dict())
