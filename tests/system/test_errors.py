"""Bad input of every kind gives one clear error, and nothing computed is lost.

Three tables, one row per rule:

1. FMU_PARAMETER_CASES / FMU_INPUT_CASES: each FMU's own validation, run on
   the slave classes the FMUs ship (fast, in-process).  A bad parameter makes
   initialisation fail with a log message naming component, variable, value.
2. SYSTEM_CASES: a malformed or inconsistent system file is refused by
   read_ssd or by CoSimulation.load, before any FMU is instantiated.
3. CLI_CASES: the same failures end to end, each ``subjugator run`` in its own
   subprocess (run two at a time): exactly one line on stderr naming the
   component, the FMI call, the time and the FMU's own words, a non-zero exit,
   and the rows computed before the failure in timeseries.csv.

Every row asserts the exact text (a regex only where a path or an XML parser
message is part of it).
"""
from __future__ import annotations

import csv
import re
import subprocess
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from pythonfmu.enums import Fmi2Status

from subjugator.fmus.common.fmi_slave import ModelError
from subjugator.fmus.controller.pd_fmu import SubjugatorPD
from subjugator.fmus.controller.smc_fmu import SubjugatorSMC
from subjugator.fmus.estimator.ekf_fmu import SubjugatorEKF
from subjugator.fmus.guidance.circle_fmu import SubjugatorGuidance
from subjugator.fmus.plant.plant_fmu import SubjugatorPlant
from subjugator.engine.cosimulation import CoSimulation
from subjugator.errors import ConfigurationError
from subjugator.ssp import NAMESPACES, read_ssd
from subjugator.paths import FMU_DIRECTORY, PAPER_SYSTEM, REPO
from subjugator.process import subjugator_command
from helpers import FULL_RATE_CSV_RUN

INF, NAN = float("inf"), float("nan")
ssd = lambda tag: f"{{{NAMESPACES['ssd']}}}{tag}"    # noqa: E731
ssc = lambda tag: f"{{{NAMESPACES['ssc']}}}{tag}"    # noqa: E731


def problems(slave) -> list:
    """What the slave logged above ok: its refusals (an ok line says which kernels are compiled)."""
    return [m for m in slave.log_queue if m.status != Fmi2Status.ok]


# --------------------------------------------------------------- 1. each FMU
def _variable(slave, name: str):
    return next(v for v in slave.vars.values() if v.name == name)


#: (FMU class, variable, bad value, the FMU's log message).  Covers, per FMU:
#: non-positive mass/inertia/step, negative drag/noise/gains, NaN/Inf,
#: saturation below zero and the Integer seed.
FMU_PARAMETER_CASES = [
    (SubjugatorPlant, "mass", 0.0, "plant: parameter mass = 0.0 must be > 0"),
    (SubjugatorPlant, "inertia_y", -1.0, "plant: parameter inertia_y = -1.0 must be > 0"),
    (SubjugatorPlant, "max_step", 0.0, "plant: parameter max_step = 0.0 must be > 0"),
    (SubjugatorPlant, "drag_u", -2.0, "plant: parameter drag_u = -2.0 must be >= 0"),
    (SubjugatorPlant, "noise_std_w", -0.1, "plant: parameter noise_std_w = -0.1 must be >= 0"),
    (SubjugatorPlant, "thrust_max", -5.0, "plant: parameter thrust_max = -5.0 must be >= 0"),
    (SubjugatorPlant, "hydro_scale", NAN, "plant: parameter hydro_scale = nan is not finite"),
    (SubjugatorPlant, "current_north", INF, "plant: parameter current_north = inf is not finite"),
    (SubjugatorPlant, "initial_x", -INF, "plant: parameter initial_x = -inf is not finite"),
    (SubjugatorPlant, "seed", -1, "plant: parameter seed = -1 must be >= 0"),
    (SubjugatorPlant, "initial_pitch", 1.5705,
     "plant: parameter initial_pitch = 1.5705 rad: pitch = 89.983 deg is within 0.57 deg of "
     "+-90 deg, where the Euler-angle rate map T (eq 5) is singular"),
    (SubjugatorSMC, "mass", -1.0, "controller: parameter mass = -1.0 must be > 0"),
    (SubjugatorSMC, "inertia_z", 0.0, "controller: parameter inertia_z = 0.0 must be > 0"),
    (SubjugatorSMC, "drag_r", -1.0, "controller: parameter drag_r = -1.0 must be >= 0"),
    (SubjugatorSMC, "lambda_u", -0.5, "controller: parameter lambda_u = -0.5 must be > 0"),
    (SubjugatorSMC, "eta_p", -5.0, "controller: parameter eta_p = -5.0 must be > 0"),
    (SubjugatorSMC, "phi_w", -0.1, "controller: parameter phi_w = -0.1 must be >= 0"),
    (SubjugatorSMC, "uncertainty_bound", -1.0, "controller: parameter uncertainty_bound = -1.0 must be >= 0"),
    (SubjugatorSMC, "thrust_max", -107.0, "controller: parameter thrust_max = -107.0 must be >= 0"),
    (SubjugatorSMC, "eta_u", NAN, "controller: parameter eta_u = nan is not finite"),
    (SubjugatorPD, "kp_u", -1.0, "controller: parameter kp_u = -1.0 must be >= 0"),
    (SubjugatorPD, "kd_q", 0.0, "controller: parameter kd_q = 0.0 must be > 0"),
    (SubjugatorPD, "thrust_max", -1.0, "controller: parameter thrust_max = -1.0 must be >= 0"),
    (SubjugatorPD, "kd_u", INF, "controller: parameter kd_u = inf is not finite"),
    (SubjugatorEKF, "mass", 0.0, "estimator: parameter mass = 0.0 must be > 0"),
    (SubjugatorEKF, "inertia_x", -3.0, "estimator: parameter inertia_x = -3.0 must be > 0"),
    (SubjugatorEKF, "drag_v", -1.0, "estimator: parameter drag_v = -1.0 must be >= 0"),
    (SubjugatorEKF, "noise_std_z", 0.0, "estimator: parameter noise_std_z = 0.0 must be > 0"),
    (SubjugatorEKF, "process_noise_u", -1e-4, "estimator: parameter process_noise_u = -0.0001 must be >= 0"),
    (SubjugatorEKF, "initial_std_x", 0.0, "estimator: parameter initial_std_x = 0.0 must be > 0"),
    (SubjugatorEKF, "thrust_max", -1.0, "estimator: parameter thrust_max = -1.0 must be >= 0"),
    (SubjugatorEKF, "initial_yaw", NAN, "estimator: parameter initial_yaw = nan is not finite"),
    (SubjugatorGuidance, "radius", 0.0, "guidance: parameter radius = 0.0 must be > 0"),
    (SubjugatorGuidance, "period", -100.0, "guidance: parameter period = -100.0 must be > 0"),
    (SubjugatorGuidance, "depth", NAN, "guidance: parameter depth = nan is not finite"),
    (SubjugatorGuidance, "phase", INF, "guidance: parameter phase = inf is not finite"),
]


@pytest.mark.parametrize("cls, name, value, message", FMU_PARAMETER_CASES,
                         ids=[f"{c.__name__}.{n}={v}" for c, n, v, _ in FMU_PARAMETER_CASES])
def test_fmu_refuses_bad_parameter_at_initialisation(cls, name, value, message) -> None:
    slave = cls(instance_name="t")
    _variable(slave, name).setter(value)
    with pytest.raises(ModelError):        # pythonfmu turns it into fmi2Fatal (docs/errors.md)
        slave.exit_initialization_mode()
    assert [(m.status, m.msg) for m in problems(slave)] == [(Fmi2Status.error, message)]


@pytest.mark.parametrize("cls", [SubjugatorPlant, SubjugatorSMC, SubjugatorPD, SubjugatorEKF,
                                 SubjugatorGuidance])
def test_fmu_accepts_its_defaults_and_steps(cls) -> None:
    slave = cls(instance_name="t")
    slave.exit_initialization_mode()
    assert slave.do_step(0.0, 0.01) is True
    assert problems(slave) == []


#: (FMU class, input, bad value, the FMU's log message at t = 0.5 s).
FMU_INPUT_CASES = [
    (SubjugatorPlant, "f_xL", NAN, "plant at t = 0.5 s: input f_xL = nan is not finite"),
    (SubjugatorPlant, "f_zB", -INF, "plant at t = 0.5 s: input f_zB = -inf is not finite"),
    (SubjugatorSMC, "pitch", NAN, "controller at t = 0.5 s: input pitch = nan is not finite"),
    (SubjugatorSMC, "yaw_d_ddot", INF, "controller at t = 0.5 s: input yaw_d_ddot = inf is not finite"),
    (SubjugatorPD, "x_d", NAN, "controller at t = 0.5 s: input x_d = nan is not finite"),
    (SubjugatorEKF, "z_meas", INF, "estimator at t = 0.5 s: input z_meas = inf is not finite"),
    (SubjugatorEKF, "f_yT", NAN, "estimator at t = 0.5 s: input f_yT = nan is not finite"),
]


@pytest.mark.parametrize("cls, name, value, message", FMU_INPUT_CASES,
                         ids=[f"{c.__name__}.{n}={v}" for c, n, v, _ in FMU_INPUT_CASES])
def test_fmu_refuses_non_finite_input_and_keeps_its_state(cls, name, value, message) -> None:
    slave = cls(instance_name="t")
    slave.exit_initialization_mode()
    before = slave._get_fmu_state()
    _variable(slave, name).setter(value)
    assert slave.do_step(0.5, 0.01) is False          # fmi2Discard
    assert [(m.status, m.msg) for m in problems(slave)] == [(Fmi2Status.error, message)]
    after = slave._get_fmu_state()
    after["real"][slave._real_index[_variable(slave, name).value_reference]] = before["real"][
        slave._real_index[_variable(slave, name).value_reference]]
    assert after == before                            # nothing advanced: the step was refused whole


@pytest.mark.parametrize("step", [0.0, -0.01, NAN])
def test_fmu_refuses_a_bad_communication_step(step: float) -> None:
    slave = SubjugatorPlant(instance_name="t")
    slave.exit_initialization_mode()
    assert slave.do_step(0.0, step) is False
    assert [m.msg for m in problems(slave)] == [f"plant at t = 0 s: communication step size = {step!r} must be positive"]


def test_singularity_while_stepping_names_the_pitch() -> None:
    slave = SubjugatorPlant(instance_name="t")
    _variable(slave, "initial_pitch").setter(1.55)
    _variable(slave, "initial_q").setter(1.0)          # pitching up at 57 deg/s, 1.2 deg from 90
    slave.exit_initialization_mode()
    assert slave.do_step(0.0, 0.01) is True
    assert slave.do_step(0.01, 0.01) is False
    assert [m.msg for m in problems(slave)] == [
        "plant at t = 0.01 s: KinematicSingularity: pitch = 89.661 deg is within 0.57 deg of +-90 deg, "
        "where the Euler-angle rate map T (eq 5) is singular"]


# ------------------------------------------------------------ 2. system files
def write_variant(directory: Path, edit=None, name: str = "variant.ssd", sources: dict | None = None) -> Path:
    """systems/paper.ssd with absolute FMU paths, changed by ``edit(root)``."""
    for prefix, uri in NAMESPACES.items():
        ET.register_namespace(prefix, uri)
    tree = ET.parse(PAPER_SYSTEM)
    root = tree.getroot()
    for component in root.iter(ssd("Component")):
        source = (sources or {}).get(component.get("name"))
        component.set("source", str(source or (PAPER_SYSTEM.parent / component.get("source")).resolve()))
    if edit is not None:
        edit(root)
    path = directory / name
    tree.write(path, xml_declaration=True, encoding="utf-8")
    return path


def _component(root: ET.Element, name: str) -> ET.Element:
    return next(c for c in root.iter(ssd("Component")) if c.get("name") == name)


def _connector(root: ET.Element, component: str, name: str) -> ET.Element:
    return next(c for c in _component(root, component).iter(ssd("Connector")) if c.get("name") == name)


def _connections(root: ET.Element) -> ET.Element:
    return next(root.iter(ssd("Connections")))


def _remove_connection(root: ET.Element, end: str, connector: str) -> None:
    node = _connections(root)
    for c in list(node):
        if c.get("endElement") == end and c.get("endConnector") == connector:
            node.remove(c)


def _add_connection(root: ET.Element, a: str, b: str, c: str, d: str) -> None:
    ET.SubElement(_connections(root), ssd("Connection"), startElement=a, startConnector=b,
                  endElement=c, endConnector=d)


def _retype(root, component, name, type_name):
    connector = _connector(root, component, name)
    for child in list(connector):
        connector.remove(child)
    ET.SubElement(connector, ssc(type_name))


def _bind(root, component, name, type_name, value):
    parameters = next(_component(root, component).iter(f"{{{NAMESPACES['ssv']}}}Parameters"))
    p = ET.SubElement(parameters, f"{{{NAMESPACES['ssv']}}}Parameter", name=name)
    ET.SubElement(p, f"{{{NAMESPACES['ssv']}}}{type_name}", value=value)


def _without_start(directory: Path, identifier: str, variable: str) -> Path:
    """A copy of an FMU whose input ``variable`` has no start value (pythonfmu always writes one)."""
    target = directory / f"{identifier}_nostart.fmu"
    with zipfile.ZipFile(FMU_DIRECTORY / f"{identifier}.fmu") as source, zipfile.ZipFile(target, "w") as out:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                text = data.decode("utf-8")
                block = re.search(rf'<ScalarVariable name="{variable}".*?</ScalarVariable>', text, re.S).group(0)
                text = text.replace(block, re.sub(r' start="[^"]*"', "", block))
                data = text.encode("utf-8")
            out.writestr(item, data)
    return target


def _write(tmp: Path, name: str, text: str) -> Path:
    (tmp / name).write_text(text)
    return tmp / name


def _edited(edit):
    """A case that edits paper.ssd."""
    return lambda tmp: (write_variant(tmp, edit), {})


def _options(**options):
    """A case that keeps paper.ssd and passes CoSimulation options (--set, --bound)."""
    return lambda tmp: (write_variant(tmp), options)


#: id -> (case: tmp -> (system file, CoSimulation options), how to match, expected text).
#: "file": the text is "<path of the system file>: " + expected (read_ssd's own checks);
#: "exact": the text is expected; "regex": expected matches the whole text.
SYSTEM_CASES = {
    "bad_xml": (lambda tmp: (_write(tmp, "bad.ssd", "<ssd:System"), {}),
                "file", "not well-formed XML (unclosed token: line 1, column 0)"),
    "missing_file": (lambda tmp: (tmp / "absent.ssd", {}), "file", "cannot be read (No such file or directory)"),
    "wrong_root": (lambda tmp: (_write(tmp, "root.ssd", "<a/>"), {}),
                   "file", "root element is a, not ssd:SystemStructureDescription"),
    "unknown_component": (_edited(lambda root: (_remove_connection(root, "controller", "x_d"),
                                                _add_connection(root, "sonar", "range", "controller", "x_d"))),
                          "file", "connection sonar.range -> controller.x_d: no component named 'sonar'"),
    "undeclared_connector": (_edited(lambda root: (_remove_connection(root, "plant", "f_xL"),
                                                   _add_connection(root, "controller", "f_xl", "plant", "f_xL"))),
                             "file", "connection controller.f_xl -> plant.f_xL: component 'controller' "
                                     "declares no connector 'f_xl'"),
    "connection_from_an_input": (_edited(lambda root: (_remove_connection(root, "plant", "f_xL"),
                                                       _add_connection(root, "controller", "x_d", "plant", "f_xL"))),
                                 "file", "connection controller.x_d -> plant.f_xL: controller.x_d is declared "
                                         "input, not output"),
    "connection_type_mismatch": (_edited(lambda root: _retype(root, "controller", "f_xL", "Integer")),
                                 "file", "connection controller.f_xL -> plant.f_xL: type Integer does not "
                                         "match Real; connection controller.f_xL -> estimator.f_xL: type "
                                         "Integer does not match Real"),
    "two_writers": (_edited(lambda root: _add_connection(root, "controller", "f_xR", "plant", "f_xL")),
                    "file", "input plant.f_xL has two writers: controller.f_xL -> plant.f_xL and "
                            "controller.f_xR -> plant.f_xL"),
    "duplicate_connector": (_edited(lambda root: _connector(root, "plant", "u").set("name", "v")),
                            "file", "component 'plant': connector 'v' is declared twice"),
    "duplicate_component": (_edited(lambda root: _component(root, "estimator").set("name", "plant")),
                            "file", "component names used twice: plant"),
    "infinite_stop_time": (_edited(lambda root: next(root.iter(ssd("DefaultExperiment"))).set("stopTime", "inf")),
                           "file", "DefaultExperiment: stopTime='inf' is not a finite number"),
    "connector_missing_in_fmu": (
        _edited(lambda root: ET.SubElement(ET.SubElement(
            next(_component(root, "plant").iter(ssd("Connectors"))), ssd("Connector"),
            name="sonar_range", kind="output"), ssc("Real"))),
        "exact", "the system does not fit its FMUs: component 'plant': connector 'sonar_range' "
                 "(output Real) is not a variable of its FMU"),
    "connector_kind_differs_from_fmu": (
        _edited(lambda root: _connector(root, "plant", "applied_f_xL").set("kind", "input")),
        "exact", "the system does not fit its FMUs: component 'plant': connector 'applied_f_xL' is "
                 "declared input, the FMU's variable is output"),
    "connector_type_differs_from_fmu": (
        _edited(lambda root: _retype(root, "plant", "applied_f_xL", "Boolean")),
        "exact", "the system does not fit its FMUs: component 'plant': connector 'applied_f_xL' is "
                 "declared Boolean, the FMU's variable is Real"),
    "unknown_parameter_binding": (_edited(lambda root: _bind(root, "plant", "sonar_gain", "Real", "1.0")),
                                  "exact", "parameter binding plant.sonar_gain: the FMU has no such variable"),
    "binding_of_wrong_type": (_edited(lambda root: _bind(root, "guidance", "phase", "Boolean", "true")),
                              "exact", "parameter binding guidance.phase = True: the FMU's variable is Real"),
    "binding_twice": (_edited(lambda root: _bind(root, "guidance", "radius", "Real", "7.0")),
                      "file", "component 'guidance': parameter 'radius' is bound twice"),
    "no_step_size": (_edited(lambda root: next(root.iter(f"{{{NAMESPACES['osp']}}}FixedStepAlgorithm"))
                             .attrib.pop("baseStepSize")),
                     "exact", "system 'subjugator_paper' gives no communication step (osp:FixedStepAlgorithm "
                              "baseStepSize) and none was given"),
    "stop_before_start": (_edited(lambda root: next(root.iter(ssd("DefaultExperiment"))).set("stopTime", "-1")),
                          "file", "DefaultExperiment: stopTime=-1.0 is not after startTime=0.0"),
    "binding_of_an_output": (_edited(lambda root: _bind(root, "plant", "pitch", "Real", "0.1")),
                             "exact", "parameter binding plant.pitch: the FMU's variable is output, "
                                      "not a parameter"),
    "input_without_start": (
        lambda tmp: (write_variant(tmp, lambda root: _remove_connection(root, "controller", "x_d"),
                                   sources={"controller": _without_start(tmp, "SubjugatorSMC", "x_d")}), {}),
        "exact", "the system does not fit its FMUs: input controller.x_d is not connected and has no "
                 "start value"),
    "fmu_file_missing": (lambda tmp: (write_variant(tmp, sources={"plant": tmp / "Nowhere.fmu"}), {}),
                         "regex", r"component 'plant': FMU .*/Nowhere\.fmu does not exist"),
    "fmu_not_a_zip": (lambda tmp: (write_variant(tmp, sources={"plant": _write(tmp, "Broken.fmu", "no zip")}), {}),
                      "regex", r"component 'plant': .*/Broken\.fmu is not a usable FMU \(File is not a zip file\)"),
    "set_unknown_name": (_options(parameters={"plant.mas": "30"}),
                         "exact", "parameter plant.mas: plant has no parameter 'mas'; closest: mass "
                                  "(every name: subjugator run --list-parameters)"),
    "set_unknown_component": (_options(parameters={"boat.mass": "30"}),
                              "exact", "parameter boat.mass: no component 'boat'; components are guidance, "
                                       "controller, plant, estimator"),
    "set_unparsable_real": (_options(parameters={"plant.mass": "heavy"}),
                            "exact", "parameter plant.mass=heavy: not a valid Real value"),
    "set_unparsable_integer": (_options(parameters={"plant.seed": "1.5"}),
                               "exact", "parameter plant.seed=1.5: not a valid Integer value"),
    "bound_unknown_signal": (_options(bounds={"plant.depth": 10.0}),
                             "regex", r"bound plant\.depth: no such signal; closest: [a-z_.]+(, [a-z_.]+)* "
                                      r"\(every signal: subjugator run --list-signals\)"),
    "bound_not_positive": (_options(bounds={"plant.pitch": -1.0}),
                           "exact", "bound plant.pitch=-1.0: the bound must be a positive number"),
}


@pytest.mark.parametrize("case", list(SYSTEM_CASES))
def test_bad_system_is_refused_before_any_fmu_is_instantiated(case: str, tmp_path: Path) -> None:
    make, how, expected = SYSTEM_CASES[case]
    path, options = make(tmp_path)
    simulation = None
    with pytest.raises(ConfigurationError) as caught:
        simulation = CoSimulation(read_ssd(path), stop_time=0.1, **options)
        simulation.prepare()
    if simulation is not None:
        assert all(u.slave is None for u in simulation.units.values()), "an FMU was instantiated"
    text = str(caught.value)
    if how == "file":
        assert text == f"{path}: {expected}"
    elif how == "exact":
        assert text == expected
    else:
        assert re.fullmatch(expected, text), text


def test_the_unchanged_system_passes_the_same_checks(tmp_path: Path) -> None:
    simulation = CoSimulation(read_ssd(write_variant(tmp_path)), stop_time=0.1,
                              parameters={"plant.seed": "3"}, bounds={"plant.pitch": 1.0})
    execution = simulation.prepare()
    assert sorted(execution.units) == ["controller", "estimator", "guidance", "plant"]
    for unit in execution.units.values():
        unit.release()


# --------------------------------------------------------------- 3. the CLI
def _cli(args: list[str], out: Path) -> subprocess.CompletedProcess:
    return subprocess.run(subjugator_command(*FULL_RATE_CSV_RUN, "--no-plots",
                           "--out", str(out), *args), capture_output=True, text=True, timeout=120, cwd=REPO)


def _nan_input_system(tmp: Path) -> Path:
    """paper.ssd with plant.f_xL left unconnected, so that --set can put NaN on it."""
    return write_variant(tmp, lambda root: _remove_connection(root, "plant", "f_xL"), name="nan_input.ssd")


#: id -> (arguments, exact stderr line with {out} for the output directory, exit code,
#:        number of rows kept in timeseries.csv, or None when there is none).
CLI_CASES = {
    "plant_parameter": (["--set", "plant.mass=-1"],
                        "subjugator run: failed: plant: fmi2ExitInitializationMode at t = 0 s returned error: "
                        "plant: parameter mass = -1.0 must be > 0", 1, None),
    "controller_gain": (["--set", "controller.eta_u=-1"],
                        "subjugator run: failed: controller: fmi2ExitInitializationMode at t = 0 s returned "
                        "error: controller: parameter eta_u = -1.0 must be > 0", 1, None),
    "estimator_noise_nan": (["--set", "estimator.noise_std_z=nan"],
                            "subjugator run: failed: estimator: fmi2ExitInitializationMode at t = 0 s returned "
                            "error: estimator: parameter noise_std_z = nan is not finite", 1, None),
    "guidance_radius": (["--set", "guidance.radius=0"],
                        "subjugator run: failed: guidance: fmi2ExitInitializationMode at t = 0 s returned "
                        "error: guidance: parameter radius = 0.0 must be > 0", 1, None),
    "integer_seed": (["--set", "plant.seed=-7"],
                     "subjugator run: failed: plant: fmi2ExitInitializationMode at t = 0 s returned error: "
                     "plant: parameter seed = -7 must be >= 0", 1, None),
    "pitch_90_at_start": (["--set", "plant.initial_pitch=1.5705"],
                          "subjugator run: failed: plant: fmi2ExitInitializationMode at t = 0 s returned error: "
                          "plant: parameter initial_pitch = 1.5705 rad: pitch = 89.983 deg is within 0.57 deg "
                          "of +-90 deg, where the Euler-angle rate map T (eq 5) is singular", 1, None),
    "pitch_90_while_stepping": (["--set", "plant.initial_pitch=1.55", "--set", "plant.initial_q=1"],
                                "subjugator run: failed: plant: fmi2DoStep at t = 0.01 s returned discard: "
                                "plant at t = 0.01 s: KinematicSingularity: pitch = 89.626 deg is within 0.57 "
                                "deg of +-90 deg, where the Euler-angle rate map T (eq 5) is singular; 1 steps "
                                "run, 2 rows kept in {out}/timeseries.csv (every step)", 1, 2),
    "nan_input": (["--system", "{nan_system}", "--set", "plant.f_xL=nan", "--stop-time", "1"],
                  "subjugator run: failed: plant: fmi2DoStep at t = 0 s returned discard: plant at t = 0 s: "
                  "input f_xL = nan is not finite; 0 steps run, 1 rows kept in {out}/timeseries.csv (every step)",
                  1, 1),
    "bound_exceeded": (["--bound", "plant.pitch=0.001", "--stop-time", "2"],
                       "subjugator run: failed: plant.pitch = 0.00113611 exceeds its bound 0.001 at t = 0.05 s; "
                       "4 steps run, 5 rows kept in {out}/timeseries.csv (every step)", 1, 5),
    "bounds_file": (["--bounds", "{bounds_file}", "--stop-time", "2"],
                    "subjugator run: failed: plant.pitch = 0.00113611 exceeds its bound 0.001 at t = 0.05 s; "
                    "4 steps run, 5 rows kept in {out}/timeseries.csv (every step)", 1, 5),
    "non_finite_signal": (["--set", "guidance.radius=1e308", "--set", "guidance.period=0.001"],
                          "subjugator run: failed: guidance.x_d_dot became nan at t = 0 s", 1, 0),
    "set_unparsable": (["--set", "plant.hydro_scale=big"],
                       "subjugator run: parameter plant.hydro_scale=big: not a valid Real value", 2, None),
    "unknown_alias": (["--replace", "controller=lqr"],
                      "subjugator run: 'lqr' is neither an FMU alias nor a .fmu file; aliases: adaptive, "
                      "circle, compass, depth, dvl, ekf, faults, flpd, gps, gyro, hil, lbl, los, mission, monitor, pd, plant, "
                      "ros2, smc, tilt, usbl", 2, None),
    "set_a_connected_input": (["--set", "plant.f_xL=50"],
                              "subjugator run: parameter plant.f_xL: an input connected to "
                              "controller.f_xL, which would overwrite the value", 2, None),
    "step_does_not_divide_the_run": (["--step", "0.003", "--stop-time", "1"],
                                     "subjugator run: step size 0.003 s does not divide the run from 0 s to "
                                     "1 s into a whole number of steps", 2, None),
    "set_without_value": (["--set", "plant.hydro_scale"],
                          "subjugator run: --set 'plant.hydro_scale': expected NAME=VALUE", 2, None),
    "bound_unparsable": (["--bound", "plant.pitch=steep"],
                         "subjugator run: --bound plant.pitch='steep': not a number", 2, None),
    "step_not_positive": (["--step", "0"],
                          "subjugator run: step size 0.0 must be a positive number of seconds", 2, None),
    "system_not_xml": (["--system", "{not_xml}"],
                       "subjugator run: {not_xml}: not well-formed XML (syntax error: line 1, column 0)", 2, None),
    "broken_fmu": (["--replace", "controller={not_xml}"],
                   "subjugator run: component 'controller': {not_xml} is not a usable FMU "
                   "(File is not a zip file)", 2, None),
}


@pytest.fixture(scope="module")
def cli_runs(tmp_path_factory) -> dict[str, tuple[subprocess.CompletedProcess, Path, dict]]:
    tmp = tmp_path_factory.mktemp("cli")
    names = {"nan_system": str(_nan_input_system(tmp)), "not_xml": str(tmp / "garbage.txt"),
             "bounds_file": str(tmp / "bounds.json")}
    (tmp / "garbage.txt").write_text("this is not XML\n")
    (tmp / "bounds.json").write_text('{"plant.pitch": 0.001}\n')

    def one(case: str):
        out = tmp / case
        args = [a.format(**names) for a in CLI_CASES[case][0]]
        return case, (_cli(args, out), out, names)

    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(pool.map(one, CLI_CASES))


@pytest.mark.parametrize("case", list(CLI_CASES))
def test_cli_failure_is_one_line_with_exit_code_and_kept_rows(case: str, cli_runs) -> None:
    _, expected, code, rows = CLI_CASES[case]
    done, out, names = cli_runs[case]
    assert done.stderr.splitlines() == [expected.format(out=out, **names)], done.stderr
    assert done.returncode == code
    assert "Traceback" not in done.stdout + done.stderr
    timeseries = out / "timeseries.csv"
    if rows is None or rows == 0:
        assert not timeseries.exists()
    else:
        with open(timeseries, encoding="utf-8") as handle:
            table = list(csv.reader(handle))
        assert table[0][0] == "time" and len(table) - 1 == rows
        assert float(table[-1][0]) == pytest.approx(0.01 * (rows - 1))


# ------------------------------------------------------------------ Ctrl-C
def _has_loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def test_ctrl_c_stops_cleanly_and_keeps_the_rows(tmp_path: Path) -> None:
    """SIGINT to a running `subjugator run`: one line, exit 130, every FMU terminated and
    freed, the rows so far on disk.  Paced at 4x real time so that 300 s cannot finish first."""
    import json
    import signal
    import time
    out = tmp_path / "interrupted"
    process = subprocess.Popen(subjugator_command(*FULL_RATE_CSV_RUN, "--no-plots",
                                "--real-time", "4", "--out", str(out)),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)
    deadline = time.monotonic() + 60
    while not _has_loaded(process.pid, "SubjugatorEKF.so") and time.monotonic() < deadline:
        time.sleep(0.05)                 # the last FMU of the system is loaded: the run has begun
    time.sleep(1.5)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    match = re.fullmatch(r"subjugator run: failed: interrupted \(SIGINT\) at t = ([0-9.]+) s; "
                         r"(\d+) steps run, \d+ rows kept in (.*)/timeseries\.csv \(every step\)", lines[0])
    assert match, lines[0]
    t, steps = float(match.group(1)), int(match.group(2))
    assert match.group(3) == str(out)
    assert 0.0 < t < 300.0 and steps == round(t / 0.01)
    table = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)
    assert table.shape[0] == steps + 1 and table[-1, 0] == pytest.approx(t)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "interrupted"
    assert metrics["fmus_released"] == ["guidance", "controller", "plant", "estimator"]


def test_every_command_takes_the_catalogue_aliases(tmp_path: Path) -> None:
    """`run --replace controller=pd` takes the alias as `sweep --grid controller=pd` does
    (kp_u is a parameter of the PD only: the SMC would refuse it)."""
    done = subprocess.run(subjugator_command(*FULL_RATE_CSV_RUN, "--no-plots", "--stop-time", "1",
                                             "--tracking-bound", "inf", "--replace",
                                             "controller=pd", "--set", "controller.kp_u=100",
                                             "--out", str(tmp_path)),
                          capture_output=True, text=True, timeout=120, cwd=REPO)
    assert done.returncode == 0, done.stderr
