"""The system file in another co-simulation engine: OSP libcosim.

systems/paper.ssd, unmodified, and an .ssp package of it run in libcosim
(libcosimpy), and give the trajectories of ``subjugator run --algorithm
jacobi``.  Every simulation runs in its own process (pythonfmu FMUs do not
unload cleanly): compare_engines starts one for libcosim and one for the
fmpy master.  What remains between the two engines is the clock: libcosim
counts integer nanoseconds, our master multiplies k * h in floating point;
test_the_remaining_difference_is_the_clock shows that.
"""
from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from lxml import etree

from subjugator.fmus.common.scenario import STEP_SIZE
from subjugator.fmus.guidance.circle_path import circle_reference
from subjugator.external.libcosim import COMPARED_SIGNALS, compare_engines, run_libcosim
from subjugator.reports.files import read_timeseries
from subjugator.errors import SystemFileError
from subjugator.ssp import read_ssd, write_ssd
from subjugator.systems import write_system_files
from subjugator.paths import REPO, SYSTEMS_DIRECTORY
from subjugator.process import subjugator_command
from helpers import with_full_rate_csv

PAPER = SYSTEMS_DIRECTORY / "paper.ssd"
STOP_TIME = 20.0          # s: 2000 steps of the paper's scenario; the full 300 s is in docs/libcosim.md
TOLERANCE = 0.0           # 1e-9 was asked for; with the same clock they agree exactly
SCHEMA = Path(fmpy.__file__).parent / "ssp" / "schema" / "SystemStructureDescription.xsd"


def subjugator(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(subjugator_command(*with_full_rate_csv(args)), cwd=REPO,
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp("engines")
    return compare_engines(PAPER, out, STOP_TIME), out


# ------------------------------------------------------------- the file itself
def test_committed_system_files_are_the_generated_ones(tmp_path):
    for written in write_system_files(tmp_path):
        committed = SYSTEMS_DIRECTORY / written.name
        assert committed.read_text() == written.read_text(), \
            f"{committed} is stale: run `subjugator systems` and commit it"


@pytest.mark.parametrize("name", ["paper.ssd", "truth_feedback.ssd"])
def test_system_file_is_valid_ssp_1_0_with_what_libcosim_needs(name):
    path = SYSTEMS_DIRECTORY / name
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    document = etree.parse(str(path))
    assert schema.validate(document), str(schema.error_log)
    # libcosim's parser (boost property_tree) matches element names as text.
    root = document.getroot()
    assert root.prefix == "ssd" and all(
        element.prefix in ("ssd", "ssc", "ssv", "osp", "oms") for element in root.iter(etree.Element))
    for connector in root.iter("{*}Connector"):
        typed = [child for child in connector if child.prefix == "ssc"]
        assert len(typed) == 1 and etree.QName(typed[0]).localname == "Real", connector.get("name")
    assert read_ssd(path).step_size == STEP_SIZE


def test_read_then_write_gives_the_same_file(tmp_path):
    system = read_ssd(PAPER)
    write_ssd(system, tmp_path / "again.ssd")
    assert (tmp_path / "again.ssd").read_text() == PAPER.read_text()


# --------------------------------------------------------- the two engines agree
def test_libcosim_gives_the_trajectories_of_the_jacobi_master(paper_run):
    agreement, out = paper_run
    assert agreement["steps"] == round(STOP_TIME / STEP_SIZE)
    assert set(agreement["issue_signals"]) == set(COMPARED_SIGNALS)
    libcosim = read_timeseries(out / "libcosim" / "timeseries.csv")
    jacobi = read_timeseries(out / "jacobi" / "timeseries.csv")
    assert libcosim.columns == jacobi.columns and len(libcosim.data) == len(jacobi.data)
    worse = {n: d for n, d in agreement["max_abs_difference"].items() if not d <= TOLERANCE}
    assert not worse, f"libcosim and the Jacobi master differ by more than {TOLERANCE}: {worse}"
    # The comparison is of a vehicle that moves: it heads out to the 6 m circle and turns.
    assert np.ptp(jacobi.column("plant.x")) > 3.0 and np.ptp(jacobi.column("plant.yaw")) > 1.0
    assert np.abs(jacobi.column("controller.f_xL")).max() > 10.0


def test_the_remaining_difference_is_the_clock(paper_run):
    """libcosim's guidance outputs are circle_reference on libcosim's nanosecond clock, bit for bit.

    libcosim calls fmi2DoStep(t_k, t_k+1 - t_k) with t_k = k * 10^7 ns / 10^9;
    the guidance publishes the path at t_k + dt_k.  Our master's clock is
    k * h in binary floating point, an ulp away at some points.
    """
    _, out = paper_run
    libcosim = read_timeseries(out / "libcosim" / "timeseries.csv")
    jacobi = read_timeseries(out / "jacobi" / "timeseries.csv")
    guidance = {name: value for name, (_, value) in read_ssd(PAPER).component("guidance").parameters.items()}
    nanoseconds = round(STEP_SIZE * 1e9)
    k = np.arange(len(libcosim.data) - 1)
    start, end = (k * nanoseconds) / 1e9, ((k + 1) * nanoseconds) / 1e9
    np.testing.assert_array_equal(libcosim.column("time"), np.append(start[:1], end))
    published = start + (end - start)
    x_d = [circle_reference(t, guidance["radius"], guidance["depth"], guidance["period"])[0][0]
           for t in published]
    np.testing.assert_array_equal(libcosim.column("guidance.x_d")[1:], x_d)
    # The master's path differs from it by rounding only: a few ulps of the 6 m radius.
    assert np.abs(jacobi.column("guidance.x_d") - libcosim.column("guidance.x_d")).max() < 1e-13


def test_parameter_bindings_reach_both_engines(paper_run, tmp_path):
    """A variant file with another radius and noise seed: both engines apply the ssv values."""
    system = read_ssd(PAPER)
    components = []
    for component in system.components:
        parameters = dict(component.parameters)
        if component.name == "guidance":
            parameters["radius"] = ("Real", 3.0)
        if component.name == "plant":
            parameters["seed"] = ("Integer", 7)
        components.append(dataclasses.replace(component, source=str(system.source_path(component)),
                                              parameters=parameters))
    variant = tmp_path / "variant.ssd"
    write_ssd(dataclasses.replace(system, components=components), variant)
    agreement = compare_engines(variant, tmp_path / "out", 1.0)
    assert agreement["worst_max_abs_difference"] <= TOLERANCE, agreement["worst_signal"]
    changed = read_timeseries(tmp_path / "out" / "libcosim" / "timeseries.csv")
    default = read_timeseries(paper_run[1] / "libcosim" / "timeseries.csv")
    assert changed.column("guidance.x_d")[0] == 3.0 and default.column("guidance.x_d")[0] == 6.0
    assert changed.column("plant.z_meas")[0] != default.column("plant.z_meas")[0]


# ------------------------------------------------------------- the .ssp package
def test_ssp_package_runs_in_libcosim_like_the_ssd(paper_run, tmp_path):
    package = tmp_path / "paper.ssp"
    done = subjugator("ssp-package", "--out", str(package))
    assert done.returncode == 0, done.stderr
    with zipfile.ZipFile(package) as archive:
        names = set(archive.namelist())
        structure = archive.read("SystemStructure.ssd")
    sources = {c.source for c in read_ssd(PAPER).components}
    assert names == {"SystemStructure.ssd"} | {f"resources/{Path(s).name}" for s in sources}
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    assert schema.validate(etree.fromstring(structure)), str(schema.error_log)

    done = subjugator("libcosim", "--system", str(package), "--stop-time", "2", "--out", str(tmp_path / "ssp"))
    assert done.returncode == 0, done.stderr
    from_package = read_timeseries(tmp_path / "ssp" / "timeseries.csv")
    from_ssd = read_timeseries(paper_run[1] / "libcosim" / "timeseries.csv")
    assert from_package.columns == from_ssd.columns
    np.testing.assert_array_equal(from_package.data, from_ssd.data[:len(from_package.data)])


def test_a_file_without_step_size_is_refused_by_name(tmp_path):
    system = dataclasses.replace(read_ssd(PAPER), step_size=None)
    path = tmp_path / "no_step.ssd"
    write_ssd(system, path)
    with pytest.raises(SystemFileError, match="osp:FixedStepAlgorithm"):
        run_libcosim(path, 1.0)


@pytest.mark.parametrize("name", ["paper.ssd", "truth_feedback.ssd"])
def test_system_file_reads_in_other_ssp_tools(name):
    """What OMSimulator and Ecos need beside libcosim (docs/ssp_tools.md): names that are
    valid identifiers, OMSimulator's fixed-step master on the system, and one parameter-set
    name for every component, so that a tool applying a set by name applies them all."""
    root = etree.parse(str(SYSTEMS_DIRECTORY / name)).getroot()
    identifier = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
    names = [root.get("name")] + [e.get("name") for e in root.iter("{*}System", "{*}Component", "{*}Connector")]
    assert all(identifier.fullmatch(n) for n in names), [n for n in names if not identifier.fullmatch(n)]
    master = root.find("{*}System/{*}Annotations/{*}Annotation[@type='org.openmodelica']//{*}FixedStepMaster")
    assert master is not None and float(master.get("stepSize")) == 0.01
    assert {s.get("name") for s in root.iter("{*}ParameterSet")} == {"scenario"}


def test_libcosim_takes_the_run_commands_set_replace_and_step(tmp_path):
    """--set, --replace and --step become a variant system file that both engines run."""
    done = subprocess.run(subjugator_command("libcosim", "--set", "plant.hydro_scale=2", "--replace", "controller=pd",
                                             "--compare", "--stop-time", "2", "--out", str(tmp_path)),
                          cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    variant = read_ssd(tmp_path / "system.ssd")
    assert variant.component("plant").parameters["hydro_scale"] == ("Real", 2.0)
    assert variant.component("controller").source.endswith("SubjugatorPD.fmu")
    assert json.loads((tmp_path / "agreement.json").read_text())["worst_max_abs_difference"] == 0.0
    refused = subprocess.run(subjugator_command("libcosim", "--algorithm", "gauss-seidel", "--out", str(tmp_path)),
                             cwd=REPO, capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and "libcosim's fixed-step algorithm is jacobi" in refused.stderr


def test_libcosim_and_its_comparison_show_progress_when_asked(tmp_path):
    """Quiet off a terminal, a bar with --progress: libcosim's steps, then the comparison's runs."""
    done = subjugator("libcosim", "--stop-time", "10", "--out", str(tmp_path / "alone"))
    assert done.returncode == 0 and "step" not in done.stderr.replace("steps in libcosim", ""), done.stderr
    done = subjugator("libcosim", "--stop-time", "10", "--progress", "--out", str(tmp_path / "alone"))
    assert done.returncode == 0 and "1000/1000" in done.stderr, done.stderr
    done = subjugator("libcosim", "--compare", "--stop-time", "10", "--progress", "--out", str(tmp_path / "cmp"))
    assert done.returncode == 0, done.stderr
    assert "2/2 finished, libcosim, jacobi" in done.stderr.replace("jacobi, libcosim", "libcosim, jacobi")
    assert json.loads((tmp_path / "cmp" / "agreement.json").read_text())["worst_max_abs_difference"] == 0.0
