"""Access to the copied project model (``/work/realism/base``, a snapshot of commit ff314ed).

Every module of this prototype imports the project's model from that copy only:
the vehicle constants and allocation B (``fmus/common/vehicle.py``), the
kinematics/dynamics kernel with its RK4 (``fmus/common/rigid_body.py``, its
Pythran twin if it loads), the sensor definition of eq 35
(``fmus/common/measurement.py``), the paper's EKF (``fmus/estimator/kalman.py``),
the sliding-mode law (``fmus/controller/sliding_mode.py``) and the circle
(``fmus/guidance/circle.py``).

Three of those files also declare FMI variables and therefore import
``pythonfmu`` (``estimator/ekf.py``, ``guidance/circle.py``,
``common/scenario.py``).  To stay free of FMI at run time, the few names needed
from them (the EKF's default Q and P0, the circle function, the scenario
constants) are taken out of their source text with ``ast``, unchanged, instead
of importing the modules.
"""
from __future__ import annotations

import ast
import math
import sys
from pathlib import Path

import numpy as np

BASE = Path(__file__).resolve().parent / "base"
if str(BASE) not in sys.path:
    sys.path.insert(0, str(BASE))

from fmus.common import vehicle, measurement                      # noqa: E402
from fmus.common.kinematics import rigid_body, wrap_angle          # noqa: E402
from fmus.common.compiled import describe                          # noqa: E402


def _module_tree(relative: str) -> ast.Module:
    return ast.parse((BASE / relative).read_text(), filename=relative)


def constant_from(relative: str, name: str):
    """The value of the module-level assignment ``name = <expression>`` in a copied file,
    evaluated without importing the file (the expression may only use literals)."""
    for node in _module_tree(relative).body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == name
                                                for t in node.targets):
            return eval(compile(ast.Expression(node.value), relative, "eval"), {"__builtins__": {}})
    raise KeyError(f"{name} not found in {relative}")


def function_from(relative: str, name: str, namespace: dict):
    """The function ``name`` of a copied file, compiled from its unchanged source in
    ``namespace`` (which must provide the names it uses)."""
    for node in _module_tree(relative).body:
        if isinstance(node, ast.FunctionDef) and node.name == name:
            module = ast.Module(body=[node], type_ignores=[])
            scope = dict(namespace)
            exec(compile(module, relative, "exec"), scope)
            return scope[name]
    raise KeyError(f"function {name} not found in {relative}")


#: The paper EKF's defaults (fmus/estimator/ekf.py): Q of eq 37 and the initial sigma.
PROCESS_NOISE = np.array(constant_from("fmus/estimator/ekf.py", "PROCESS_NOISE"), float)
INITIAL_STD = np.array(constant_from("fmus/estimator/ekf.py", "INITIAL_STD"), float)
#: The paper's scenario (fmus/common/scenario.py, IV.B).
CIRCLE_RADIUS = constant_from("fmus/common/scenario.py", "CIRCLE_RADIUS")
CIRCLE_DEPTH = constant_from("fmus/common/scenario.py", "CIRCLE_DEPTH")
CIRCLE_PERIOD = constant_from("fmus/common/scenario.py", "CIRCLE_PERIOD")
STOP_TIME = constant_from("fmus/common/scenario.py", "STOP_TIME")
STEP_SIZE = constant_from("fmus/common/scenario.py", "STEP_SIZE")
#: circle_reference(time, radius, depth, period, phase=0) of fmus/guidance/circle.py, unchanged.
circle_reference = function_from("fmus/guidance/circle.py", "circle_reference",
                                 {"math": math, "np": np, "wrap_angle": wrap_angle})

NOMINAL = vehicle.NOMINAL
STATE_NAMES = vehicle.STATE_NAMES
