"""FMI 2.0 conformance of every built FMU.

Each check reads the FMU as another tool would: fmpy's validator, the raw
modelDescription.xml, fmpy's own `simulate` command, and a plain fmpy
FMU2Slave host that loads every FMU into one process.
"""
from __future__ import annotations

import csv
import hashlib
import json
import math
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Iterator
from xml.etree import ElementTree

import pytest
from helpers import assert_fmpy_finished
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from subjugator.paths import FMU_DIRECTORY, REPO
from subjugator.external.servers import hil_board, ros2_node

BUILT = sorted(FMU_DIRECTORY.glob("*.fmu"))
IDS = [p.stem for p in BUILT]
FMPY = [sys.executable, "-m", "fmpy.cli"]

#: FMI 2.0 standard, section 2.2.7: legal (causality, variability) pairs and,
#: for each, the legal values of `initial` (None: the attribute must be absent).
LEGAL_INITIAL: dict[tuple[str, str], set[str | None]] = {
    ("parameter", "fixed"): {"exact"}, ("parameter", "tunable"): {"exact"},
    ("calculatedParameter", "fixed"): {"calculated", "approx"},
    ("calculatedParameter", "tunable"): {"calculated", "approx"},
    ("input", "discrete"): {None}, ("input", "continuous"): {None},
    ("output", "constant"): {"exact"},
    ("output", "discrete"): {"calculated", "exact", "approx"},
    ("output", "continuous"): {"calculated", "exact", "approx"},
    ("local", "constant"): {"exact"}, ("local", "fixed"): {"calculated", "approx"},
    ("local", "tunable"): {"calculated", "approx"},
    ("local", "discrete"): {"calculated", "exact", "approx"},
    ("local", "continuous"): {"calculated", "exact", "approx"},
    ("independent", "continuous"): {None},
}


def needs_board(path: Path) -> bool:
    """A hardware-in-the-loop proxy: it cannot initialise unless a board answers at host:port."""
    names = {v.name for v in read_model_description(str(path), validate=False).modelVariables}
    return {"host", "port", "deadline"} <= names


def needs_node(path: Path) -> bool:
    """The ROS 2 proxy: it cannot initialise unless a ROS 2 node answers on its DDS domain."""
    names = {v.name for v in read_model_description(str(path), validate=False).modelVariables}
    return {"domain_id", "deadline"} <= names


@pytest.fixture(scope="module")
def node() -> Iterator[int]:
    """`subjugator ros2-serve` on the loopback, standing in for the ROS 2 node."""
    with ros2_node() as domain:
        yield domain


@pytest.fixture(scope="module")
def board() -> Iterator[int]:
    """`subjugator hil-serve` on a free loopback port, standing in for the HIL board."""
    with hil_board() as port:
        yield port


def default_initial(causality: str, variability: str) -> str | None:
    """The `initial` an FMU means when it omits the attribute (FMI 2.0, section 2.2.7)."""
    if causality in ("input", "independent"):
        return None
    if causality == "parameter" or variability == "constant":
        return "exact"
    return "calculated"


def _xml(path: Path) -> ElementTree.Element:
    with zipfile.ZipFile(path) as archive:
        return ElementTree.fromstring(archive.read("modelDescription.xml"))


def test_fmus_are_built() -> None:
    assert len(BUILT) >= 4, f"expected the four FMUs in {FMU_DIRECTORY}; run `subjugator build`"


@pytest.mark.parametrize("path", BUILT, ids=IDS)
def test_fmpy_validate_finds_no_problem(path: Path) -> None:
    assert validate_fmu(str(path)) == []
    # and the command line a user would type says so too
    done = subprocess.run(FMPY + ["validate", str(path)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "No problems found" in done.stdout


@pytest.mark.parametrize("path", BUILT, ids=IDS)
def test_variables_are_complete_and_legal(path: Path) -> None:
    """Read from the raw XML: fmpy fills in a default `initial`, which would hide an illegal one."""
    root = _xml(path)
    defined_units = {u.get("name") for u in root.iter("Unit")}
    problems = []
    for v in root.find("ModelVariables").findall("ScalarVariable"):
        name, typed = v.get("name"), v[0]
        causality = v.get("causality", "local")
        variability = v.get("variability", "continuous")
        initial = v.get("initial")
        if not v.get("description"):
            problems.append(f"{name}: no description")
        if typed.tag == "Real":
            if not typed.get("unit"):
                problems.append(f"{name}: no unit")
            elif typed.get("unit") not in defined_units:
                problems.append(f"{name}: unit {typed.get('unit')!r} not in UnitDefinitions")
        legal = LEGAL_INITIAL.get((causality, variability))
        if legal is None:
            problems.append(f"{name}: causality {causality} with variability {variability}")
            continue
        if initial is not None and initial not in legal:
            problems.append(f"{name}: initial {initial} with {causality}/{variability}")
        effective = initial or default_initial(causality, variability)
        needs_start = causality in ("input", "parameter") or effective in ("exact", "approx")
        if needs_start != (typed.get("start") is not None):
            problems.append(f"{name}: start {typed.get('start')!r} with {causality}/{variability}, "
                            f"initial {initial}")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", BUILT, ids=IDS)
def test_model_structure_and_default_experiment(path: Path) -> None:
    root = _xml(path)
    variables = root.find("ModelVariables").findall("ScalarVariable")
    outputs = {i + 1 for i, v in enumerate(variables) if v.get("causality") == "output"}
    assert outputs, f"{path.name} has no output"
    structure = root.find("ModelStructure")
    listed = structure.find("Outputs")
    assert listed is not None, "ModelStructure has no Outputs"
    unknowns = listed.findall("Unknown")
    assert {int(u.get("index")) for u in unknowns} == outputs
    # Computed only in doStep: no output depends directly on an input.
    assert all(u.get("dependencies") == "" for u in unknowns), \
        [(u.get("index"), u.get("dependencies")) for u in unknowns if u.get("dependencies") != ""]
    initial = structure.find("InitialUnknowns")
    assert initial is not None, "ModelStructure has no InitialUnknowns"
    calculated = {i + 1 for i, v in enumerate(variables)
                  if v.get("causality") == "output" and v.get("initial") in ("calculated", "approx")}
    assert {int(u.get("index")) for u in initial.findall("Unknown")} == calculated
    experiment = root.find("DefaultExperiment")
    assert experiment is not None, "no DefaultExperiment"
    start, stop, step = (float(experiment.get(k)) for k in ("startTime", "stopTime", "stepSize"))
    assert start < stop and 0.0 < step <= stop - start


def test_identifiers_and_packages_are_unique() -> None:
    identifiers, guids, packages = {}, {}, {}
    runtime: dict[str, set[str]] = {}
    for path in BUILT:
        md = read_model_description(str(path), validate=False)
        identifier = md.coSimulation.modelIdentifier
        assert identifier == path.stem, f"{path.name} has modelIdentifier {identifier}"
        assert identifier not in identifiers, f"{identifier} in {path} and {identifiers[identifier]}"
        identifiers[identifier] = path
        assert md.guid not in guids, f"{path.name} and {guids[md.guid]} share GUID {md.guid}"
        guids[md.guid] = path.name
        with zipfile.ZipFile(path) as archive:
            names = [n for n in archive.namelist() if n.startswith("resources/")]
            tops = {n.split("/")[1] for n in names if n.count("/") >= 2 or n.endswith(".py")}
            for n in names:
                if n.startswith("resources/pythonfmu/") and n.endswith(".py"):
                    runtime.setdefault(n, set()).add(hashlib.sha256(archive.read(n)).hexdigest())
        for top in tops - {"pythonfmu"}:
            assert top not in packages, f"module {top!r} is in both {path.name} and {packages[top]}"
            packages[top] = path.name
    # pythonfmu's own runtime is in every FMU under one name: harmless only if identical.
    assert runtime and all(len(h) == 1 for h in runtime.values()), \
        [n for n, h in runtime.items() if len(h) > 1]


ONE_PROCESS_HOST = r"""
import json, math, shutil, sys, tempfile
from pathlib import Path
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

report, slaves = {}, []
root = Path(tempfile.mkdtemp()).resolve()
integers = json.loads(sys.argv[1])      # identifier -> {Integer parameter: value}
for path in sys.argv[2:]:
    md = read_model_description(path, validate=False)
    ident = md.coSimulation.modelIdentifier
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(path, unzipdir=str(root / ident)),
                      modelIdentifier=ident, instanceName=ident)
    slave.instantiate()
    by_name = {v.name: v.valueReference for v in md.modelVariables}
    for name, value in integers.get(ident, {}).items():
        slave.setInteger([by_name[name]], [value])
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slaves.append((ident, md, slave))
for ident, md, slave in slaves:
    slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    values = slave.getReal([v.valueReference for v in outputs])
    resources = root / ident / "resources"
    # the FMU's own Python packages (pythonfmu's runtime is shared and identical)
    own = sorted(p.name for p in resources.iterdir() if p.is_dir() and p.name != "pythonfmu"
                 and (p / "__init__.py").is_file()) if resources.is_dir() else []
    files = sorted({str(Path(m.__file__).resolve()) for n, m in list(sys.modules.items())
                    if n.split(".")[0] in own and getattr(m, "__file__", None)})
    report[ident] = {"outputs": len(values), "finite": all(map(math.isfinite, values)),
                     "python": (resources / "slavemodule.txt").is_file(), "packages": own,
                     "package_files": files, "root": str(root / ident)}
for ident, md, slave in slaves:
    slave.terminate()
    slave.freeInstance()
shutil.rmtree(root, ignore_errors=True)
print(json.dumps(report), flush=True)
# and a normal interpreter exit: our wrapper runs nothing at exit (tests/external/test_clean_exit.py)
"""


def test_all_fmus_load_and_step_in_one_process(board: int, node: int) -> None:
    integers = {p.stem: {"port": board} for p in BUILT if needs_board(p)}
    integers.update({p.stem: {"domain_id": node} for p in BUILT if needs_node(p)})
    done = subprocess.run([sys.executable, "-c", ONE_PROCESS_HOST, json.dumps(integers), *map(str, BUILT)],
                          capture_output=True, text=True, timeout=120, cwd="/")
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert sorted(report) == sorted(IDS)
    for ident, entry in report.items():
        assert entry["outputs"] > 0 and entry["finite"], (ident, entry)
        # A Python FMU runs its own copy of the model, loaded from its own unzip directory.
        if entry["python"]:
            assert entry["packages"] and entry["package_files"], f"{ident}: no package imported"
        assert all(f.startswith(entry["root"] + "/") for f in entry["package_files"]), (ident, entry)


@pytest.mark.parametrize("path", BUILT, ids=IDS)
def test_fmpy_simulate_runs_with_defaults(path: Path, tmp_path: Path, board: int, node: int) -> None:
    """`fmpy simulate X.fmu` with no option: the DefaultExperiment, 0-300 s.

    fmpy steps a co-simulation FMU at its output interval, here 0.32 s (the
    10 ms stepSize doubled until at most 1000 rows); the whole 300 s takes
    0.3-2.5 s per FMU, so the full default experiment is run.  The
    hardware-in-the-loop proxy gets two non-default values: the port of the
    stand-in board, which listens on a free port so as not to meet another run,
    and max_miss_share = 1, so that a burst of missed deadlines on a busy
    machine (counted, but not what this test is about) cannot fail the run; the
    ROS 2 proxy gets its stand-in node's domain and the same max_miss_share.
    """
    out = tmp_path / "out.csv"
    port = ["--start-values", "port", str(board), "max_miss_share", "1"] if needs_board(path) else \
        ["--start-values", "domain_id", str(node), "max_miss_share", "1"] if needs_node(path) else []
    done = subprocess.run(FMPY + ["simulate", str(path), "--output-file", str(out), *port],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert_fmpy_finished(done, out)
    with out.open() as handle:
        rows = list(csv.reader(handle))
    header, data = rows[0], [[float(x) for x in r] for r in rows[1:]]
    md = read_model_description(str(path), validate=False)
    assert set(header[1:]) == {v.name for v in md.modelVariables if v.causality == "output"}
    assert data[0][0] == 0.0 and math.isclose(data[-1][0], float(md.defaultExperiment.stopTime))
    assert all(math.isfinite(x) for r in data for x in r)
