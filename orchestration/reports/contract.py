"""The parts of docs/interfaces.md that say what a third party must provide: the
connectors each system connects per role, the thruster map with every sign, the
guidance geometry, and the rules for replacements.  Generated from the code and
the committed system files, so that they cannot drift from what runs."""
from __future__ import annotations

from pathlib import Path

from subjugator.fmus.common.vehicle import MOTOR_MEANINGS, MOTOR_NAMES, NOMINAL, THRUST_MAX, allocation_matrix
from subjugator.catalog import aliases
from subjugator.systems import plant_contract
from subjugator.paths import SYSTEMS_DIRECTORY
from subjugator.ssp import read_ssd

WRENCH = ("X (surge force, N)", "Y (sway force, N)", "Z (heave force, N, positive down)",
          "K (roll moment, N m)", "M (pitch moment, N m)", "N (yaw moment, N m)")


def replacement_rules() -> list[str]:
    return [
        "## What a replacement must provide",
        "",
        "`subjugator run --replace ROLE=FILE.fmu` (or an alias: "
        + ", ".join(f"`{a}`" for a in sorted(aliases())) + ") runs a system with another FMU in a role. "
        "The master checks it before anything is instantiated:",
        "",
        "- it must have every connector **that the system connects** for that role (the table below), "
        "with the same name, causality (input/output), type (Real, or Integer for counters and flags) and, where both give one, unit; "
        "connectors the system declares but does not connect are not needed;",
        "- its parameters are its own: the system file's parameter bindings of a variable it does not "
        "have are dropped with a one-line notice naming them (`--strict-bindings` refuses them instead);",
        "- an input the system does not connect needs a start value;",
        "- a metric whose signals it does not offer is reported in metrics.json under `unavailable` "
        "(e.g. `max_abs_thrust_N` needs the plant's `applied_f_*`), not as a failure;",
        "- a refusal names the role the FMU looks like, the number of problems and the first of them; "
        "the same command with `--check` lists them all, one a line.",
        "",
        "Outputs are read after `fmi2DoStep`, so none may depend directly on an input (ModelStructure "
        "`dependencies=\"\"`). A pythonfmu FMU validates clean (`fmpy validate`) only if every output "
        "has `initial=\"exact\"` and a start value, and every parameter an explicit `variability` "
        "(`fixed` or `tunable`); pythonfmu 0.7.0 writes no InitialUnknowns, which `fmpy validate` "
        "requires (our FMUs add them in `fmus/common/fmi_model_description.py`). The master itself "
        "needs none of that: `tests/external/third_party/third_party_plant.py` is a plant written from "
        "this document alone, importing nothing of this project (another model: Fossen's Coriolis terms, "
        "25 % more surge drag), that `tests/external/test_third_party_plant.py` builds with pythonfmu "
        "and flies in `systems/truth_feedback.ssd` and `systems/paper.ssd`.",
        "",
    ]


def connected_connectors() -> list[str]:
    """Per system file and role, the inputs and outputs the system connects."""
    lines = ["### Connected connectors per system", ""]
    for path in sorted(SYSTEMS_DIRECTORY.glob("*.ssd")):
        system = read_ssd(path)
        lines += [f"`systems/{path.name}`:", ""]
        for component in system.components:
            inputs = [c.end_connector for c in system.connections if c.end_element == component.name]
            outputs = list(dict.fromkeys(c.start_connector for c in system.connections
                                         if c.start_element == component.name))
            lines.append(f"- **{component.name}** (`{Path(component.source).stem}` in this file): "
                         f"inputs {_names(inputs)}; outputs {_names(outputs)}")
        lines.append("")
    return lines


def _names(names: list[str]) -> str:
    return ", ".join(f"`{n}`" for n in names) if names else "none"


def thruster_map() -> list[str]:
    """B of eq 14 for the nominal vehicle, with each motor's axis and sign."""
    b = allocation_matrix(NOMINAL)
    lines = [
        "## Thruster map (eq 14)",
        "",
        f"tau = B f: the six motor forces f (N, each limited to +-{THRUST_MAX:g} N, eq 15 order) give the "
        "body-frame force and moment tau = [X Y Z K M N]. A positive motor force pushes the vehicle "
        "along the motor's positive axis: surge motors forward (+x body), sway motors to starboard "
        "(+y body), heave motors **up** (-z body: Z = -(f_zF + f_zB)). With the nominal geometry "
        f"(length {NOMINAL.length:g} m, width {NOMINAL.width:g} m; lever arms half of each):",
        "",
        "| | " + " | ".join(f"`{m}`" for m in MOTOR_NAMES) + " |",
        "|---|" + "---|" * len(MOTOR_NAMES),
    ]
    for label, row in zip(WRENCH, b):
        lines.append(f"| {label} | " + " | ".join(f"{v:+g}" if v else "0" for v in row) + " |")
    lines += ["", "Motors: " + "; ".join(f"`{n}` {m}" for n, m in zip(MOTOR_NAMES, MOTOR_MEANINGS)) + ". "
              "So more thrust on the left surge motor than on the right yaws the vehicle to starboard "
              "(N > 0), more on the front heave motor than on the back pitches the nose up (M > 0), and more "
              "on the top sway motor than on the bottom rolls it starboard side down (K > 0). The roll and "
              "yaw lever arms are both w/2, as eq 14 prints them.", ""]
    return lines


def guidance_geometry() -> list[str]:
    return [
        "## Guidance: the paper's circle",
        "",
        "`SubjugatorGuidance` (`fmus/guidance/circle_path.py`) publishes, in the NED world frame, "
        "x_d = R cos(w t + phase), y_d = R sin(w t + phase), z_d = depth, with w = 2 pi / period: the "
        "circle's centre is the origin (x, y) = (0, 0) at z = depth; at t = 0 (phase 0) the desired "
        "position is (R, 0), due north of the centre, and it moves north -> east -> south -> west, which "
        "is **clockwise seen from above** (looking down +z) and counter-clockwise in a plot with x to "
        "the right and y up. The desired heading is tangent to the path, yaw_d = w t + phase + pi/2 "
        "(0 rad = north, positive towards east), roll_d = pitch_d = 0. `*_dot` and `*_ddot` are the "
        "exact first and second time derivatives (yaw_d_dot = w). The paper's scenario: R = 6 m, "
        "depth 4 m, period 100 s, from rest at the origin on the surface.",
        "",
        "## The controller's `s_*` outputs",
        "",
        "The sliding-mode controller outputs its sliding variables s (eq 19, body frame, m/s and rad/s); "
        "the PD outputs its error combination s = x_b_dot + (K_p/K_d) x_b, its counterpart. No system "
        "connects them: they are recorded for analysis only. A controller of another kind may leave them "
        "out, or output any body-frame error rate it finds useful; the HIL proxy passes on the s values "
        "of the board's reply (docs/hil_protocol.md), which a board without them sends as zeros.",
        "",
    ]


def contract_lines() -> list[str]:
    return (plant_contract.contract_lines() + replacement_rules() + connected_connectors() + thruster_map()
            + guidance_geometry())
