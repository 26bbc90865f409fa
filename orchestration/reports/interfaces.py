"""Write docs/interfaces.md, the contract a third party builds a block against.

The document is generated once from the FMU classes themselves (their
``specs``, the Real variables declared with SubjugatorSlave.declare, their
``integer_specs`` (Integer inputs and outputs), and pythonfmu's registry for
the Integer parameters such as the plant's seed),
so its names, causalities, units and start values are those the built FMUs
carry; each FMU's FMI 3.0 form, where it differs, follows its table (interfaces3.py).  tests/fmu/test_interfaces.py compares the committed document with the
FMUs in build/fmus: a change to an FMU's interface fails that test until
``subjugator interfaces`` is run again and the new contract committed.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from subjugator.catalog import FMU_SOURCES, FmuSource, model_class
from subjugator.paths import INTERFACES_DOCUMENT
from subjugator.reports.contract import contract_lines
from subjugator.reports.interfaces3 import fmi3_section

DEFAULT_DOCUMENT = INTERFACES_DOCUMENT
COLUMNS = ("name", "causality", "variability", "type", "unit", "frame", "start", "meaning")
#: Written in the unit column of a variable that has none (FMI 2.0 gives units to Real only).
NO_UNIT = "-"
NO_START = "-"

BODY, WORLD, EULER_RATE, MOTOR, PATH, NONE = ("body", "NED world", "Euler-angle derivative", "body (motor axis)",
                                             "path", "none")
#: Frame of a signal, from its name (the paper's Figure 2 and eqs 3-6): the
#: body velocities and the sliding variable are in the body frame, the pose and
#: the reference position, velocity and acceleration are in the NED world
#: frame, the reference's attitude rates are time derivatives of the Euler
#: angles (no frame's angular velocity), each motor force acts along its
#: own body-fixed motor axis.  The regexes are tried in order on the whole
#: name; a state's measurement, estimate variance, initial value, initial or
#: noise standard deviation shares the state's frame.  Coefficients
#: (mass, drag, gains, noise densities of a DOF) and scalars have none.
_STATE = r"(?:initial_std_|initial_|noise_std_|P_)?"
FRAME_RULES: tuple[tuple[str, str], ...] = (
    (rf"{_STATE}[uvwpqr](?:_meas)?", BODY),
    (r"dvl_[uvw]|gyro_bias_true_[pqr]|cg_[xyz]", BODY),
    (r"(?:sigma_)?(?:gyro_bias_[pqr]|force_bias_[wpq])", BODY),      # the adaptive EKF's estimates
    (r"compass_bias_true|(?:sigma_)?compass_bias", WORLD),
    (r"sigma_current_(?:north|east)", WORLD),
    (r"s_[uvwpqr]", BODY),
    (rf"{_STATE}(?:x|y|z|roll|pitch|yaw)(?:_meas)?", WORLD),
    (r"(?:roll|pitch|yaw)_d_d?dot", EULER_RATE),
    (r"(?:x|y|z|roll|pitch|yaw)_d(?:_dot|_ddot)?", WORLD),
    (r"current_(?:true_)?(?:north|east|down)", WORLD),
    (r"(?:applied_|thrust_|command_|effectiveness_|residual_)?f_(?:xL|xR|yT|yB|zF|zB)", MOTOR),
    # the position sensors' fixes and the positions they are taken from
    (r"cross_track_error|los_integral", PATH),
    (r"usbl_(?:range|bearing|elevation)|lbl_range_\d|gps_(?:north|east)|dvl_altitude", WORLD),
    (r"(?:usbl_)?transceiver_(?:north|east|down)|(?:lbl_)?beacon_\d_(?:north|east|down)", WORLD),
)
FRAME_MEANINGS = {
    WORLD: "North-East-Down, fixed to the earth (x north, y east, z down); Euler angles "
           "roll, pitch, yaw of the body relative to it (eqs 3-6)",
    EULER_RATE: "a first or second time derivative of a z-y-x Euler angle (roll phi, pitch theta, "
                "yaw psi), not a component of an angular velocity or acceleration in the NED world "
                "or the body frame; eq 5 relates the first derivatives to the body rates, "
                "[phi_dot theta_dot psi_dot] = T(phi, theta) [p q r], and T is the identity only at "
                "zero roll and pitch",
    BODY: "fixed to the vehicle: x forward, y starboard, z down (Figure 2)",
    MOTOR: "the force of one motor along its own body-fixed thrust axis; B of eq 14 maps "
           "the six to the body-frame force and moment tau",
    PATH: "the straight path segment flown: along-track along the segment, cross-track "
          "horizontal and to starboard of it (Fossen 2021, ch. 12)",
    NONE: "a coefficient or scalar: no direction",
}


def frame_of(name: str) -> str:
    for pattern, frame in FRAME_RULES:
        if re.fullmatch(pattern, name):
            return frame
    return NONE


@dataclass(frozen=True)
class ContractRow:
    name: str
    causality: str
    variability: str
    type: str
    unit: str
    frame: str
    start: str
    meaning: str

    def cells(self) -> tuple[str, ...]:
        return (f"`{self.name}`", self.causality, self.variability, self.type, self.unit,
                self.frame, self.start, self.meaning.replace("|", "\\|"))


def _format_start(value: object) -> str:
    if value is None:
        return NO_START
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def model_instance(source: FmuSource):
    """An instance of the FMU's class, for what it declares."""
    return model_class(source.model_identifier)(instance_name="interface_doc")


def contract_rows(source: FmuSource, slave=None) -> list[ContractRow]:
    """Every variable of one FMU, in value-reference order, from its class (``slave``:
    an instance of it, if made already)."""
    slave = slave or model_instance(source)
    specs = {s.name: s for s in slave.specs}
    integer_specs = {s.name: s for s in getattr(slave, "integer_specs", [])}
    rows = []
    for variable in slave.vars.values():
        spec = specs.get(variable.name)
        kind = type(variable).__name__
        if spec is not None:
            unit, start = spec.unit, spec.start
        elif variable.name in integer_specs:          # an Integer input or output: no unit in FMI 2.0
            unit, start = NO_UNIT, integer_specs[variable.name].start
        else:
            unit = NO_UNIT
            start = getattr(slave, variable.name) if variable.causality.name != "output" else None
        rows.append(ContractRow(variable.name, variable.causality.name, variable.variability.name,
                                kind, unit, frame_of(variable.name), _format_start(start),
                                variable.description or ""))
    return rows


def _table(rows: list[ContractRow]) -> list[str]:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(row.cells()) + " |" for row in rows]
    return lines


def render(sources: tuple[FmuSource, ...] = FMU_SOURCES) -> str:
    lines = [
        "# Interface contract of the Subjugator FMUs",
        "",
        "Generated by `subjugator interfaces` (orchestration/reports/interfaces.py) from the FMU classes; "
        "do not edit by hand. `tests/fmu/test_interfaces.py` checks that every FMU in `build/fmus` "
        "has exactly these variables, with these causalities, variabilities, types, units, start "
        "values and meanings.",
        "",
        "All values are SI, angles in radians.",
        "",
        *contract_lines(),
        "## Frames",
        "",
    ]
    lines += [f"- **{frame}**: {meaning}." for frame, meaning in FRAME_MEANINGS.items()]
    lines += ["", "Every FMU is FMI 2.0 co-simulation (`build/fmus`); outputs change only in `fmi2DoStep` "
              "(their ModelStructure dependencies are empty), parameters are `fixed` and set in "
              "initialisation mode, before the connected inputs.", "",
              "Every FMU is also FMI 3.0 co-simulation (`build/fmus3`, `subjugator build --fmi 3`), made from "
              "the same class: the same variables, but where its section's *FMI 3.0 form* says otherwise "
              "(orchestration/reports/interfaces3.py): an array in place of scalars (an array that names its "
              "elements: our master connects each element by the name it replaces, so FMI 2.0 and 3.0 FMUs "
              "connect in one system), an array or a periodic input clock it adds, and the outputs that clock "
              "clocks.", ""]
    for source in sources:
        slave = model_instance(source)
        rows = contract_rows(source, slave)
        counts = {c: sum(r.causality == c for r in rows) for c in ("input", "output", "parameter")}
        lines += [f"## {source.role}: `{source.model_identifier}`", "",
                  f"{counts['input']} inputs, {counts['output']} outputs, "
                  f"{counts['parameter']} parameters.", ""]
        lines += _table(rows) + [""]
        lines += fmi3_section(slave)
    return "\n".join(lines)


def write_document(path: Path = DEFAULT_DOCUMENT) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render())
    return path
