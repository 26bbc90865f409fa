"""The contract of our FMI 2.0 wrapper (orchestration/build/native), as the FMUs of
build/fmus carry it.

The wrapper replaces pythonfmu 0.7.0's binary as binaries/linux64/<Id>.so and keeps
pythonfmu's Python API.  Checked here: what the library exports and what it does not
link; that its one translation unit includes every part, each compiling alone; that
installing it changes nothing else in an FMU; what each fmi2Get* converts and the
message for a value it cannot; the FMI status of each kind of failure (fmi2Error
where the instance is still usable, fmi2Discard for a refused step) with the
instance still terminable and freeable; the log (failures always
reported, even with loggingOn = false; '%' escaped for printf loggers); FMU state
round trips; a slave whose numpy cannot be imported, in a C host and in a Python
host; and no reference or memory leak over instantiate/free cycles.

Most calls go through tests/c/fmi_script.c, a C host that runs one FMI call per
command, prints every status and log line, and ends with exit().  The plain probe
slave tests/external/wrapper_probe/probe_slave.py (no project code) is built here
with pythonfmu's FmuBuilder, which puts pythonfmu's own binary in, and then given
our wrapper with subjugator.build.native.wrapper.install.
"""
from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import textwrap
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from fmpy import read_model_description
from pythonfmu import FmuBuilder

from c_fmu import build_script_host, libpython
from helpers import hil_board
from subjugator.build.native import wrapper

PROBES = Path(__file__).resolve().parent / "wrapper_probe"
PROJECT_FMUS = ("SubjugatorPlant", "SubjugatorSMC", "SubjugatorPD", "SubjugatorEKF",
                "SubjugatorGuidance", "SubjugatorHILProxy")


class Unzipped:
    """An FMU unzipped for a host: its directory, model identifier, GUID and value references."""

    def __init__(self, fmu: Path, directory: Path) -> None:
        self.fmu = fmu
        self.directory = directory
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(directory)
        description = read_model_description(str(directory / "modelDescription.xml"), validate=False)
        self.guid = description.guid
        self.identifier = description.coSimulation.modelIdentifier
        self.vr = {v.name: v.valueReference for v in description.modelVariables}


def clean_environment(**extra: str) -> dict[str, str]:
    """This environment without anything that tells a C host where Python is."""
    environment = {k: v for k, v in os.environ.items()
                   if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    environment.update(extra)
    return environment


class Script:
    """The result of one fmi_script run: its calls with their statuses, log lines and values."""

    def __init__(self, done: subprocess.CompletedProcess) -> None:
        self.returncode = done.returncode
        self.stdout = done.stdout
        self.stderr = done.stderr
        self.calls = re.findall(r"^CALL (\S+) (\S+)", done.stdout, re.M)
        self.logs = re.findall(r"^LOG (\d) (\S+) (.*)$", done.stdout, re.M)

    def status(self, call: str, occurrence: int = 0) -> str:
        return [s for c, s in self.calls if c == call][occurrence]

    def statuses(self, call: str) -> list[str]:
        return [s for c, s in self.calls if c == call]

    def log_text(self) -> str:
        return "\n".join(f"{s} {c} {m}" for s, c, m in self.logs)


def run_script(host: Path, fmu: Unzipped, *commands: str, quiet: bool = False,
               env: dict[str, str] | None = None) -> Script:
    command = [str(host), *(["-q"] if quiet else []), str(fmu.directory), fmu.identifier, fmu.guid, *commands]
    done = subprocess.run(command, capture_output=True, text=True, timeout=120,
                          env=env if env is not None else clean_environment())
    return Script(done)


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def library(fmu_directory: Path, tmp_path_factory) -> Path:
    """Our wrapper as the built FMUs carry it (one library, the same in each)."""
    binaries = {}
    for name in PROJECT_FMUS:
        with zipfile.ZipFile(fmu_directory / f"{name}.fmu") as archive:
            binaries[name] = archive.read(f"binaries/linux64/{name}.so")
    assert len(set(binaries.values())) == 1, "the FMUs carry different binaries"
    path = tmp_path_factory.mktemp("wrapper") / wrapper.LIBRARY_NAME
    path.write_bytes(next(iter(binaries.values())))
    return path


@pytest.fixture(scope="module")
def script_host(tmp_path_factory) -> Path:
    return build_script_host(tmp_path_factory.mktemp("script_host"))


@pytest.fixture(scope="module")
def pythonfmu_built(tmp_path_factory) -> dict[str, Path]:
    """The probes built by pythonfmu's FmuBuilder alone: pythonfmu 0.7.0's own binary inside."""
    root = tmp_path_factory.mktemp("pythonfmu_built")
    return {Path(script).stem: Path(FmuBuilder.build_FMU(PROBES / script, dest=root))
            for script in ("probe_slave.py", "numpy_probe.py")}


@pytest.fixture(scope="module")
def ours(tmp_path_factory, library, pythonfmu_built, fmu_directory) -> dict[str, Unzipped]:
    """identifier -> Unzipped: the project's FMUs as built, and the probes with our wrapper installed."""
    root = tmp_path_factory.mktemp("ours")
    out = {name: Unzipped(fmu_directory / f"{name}.fmu", root / name) for name in PROJECT_FMUS}
    for built in pythonfmu_built.values():
        fmu = root / built.name
        shutil.copy2(built, fmu)
        wrapper.install(fmu, library)
        unzipped = Unzipped(fmu, root / built.stem)
        out[unzipped.identifier] = unzipped
    return out


@pytest.fixture(scope="module")
def theirs(tmp_path_factory, pythonfmu_built) -> dict[str, Unzipped]:
    """identifier -> Unzipped: the probes with pythonfmu's own binary, for comparison."""
    root = tmp_path_factory.mktemp("theirs")
    out = {}
    for built in pythonfmu_built.values():
        unzipped = Unzipped(built, root / built.stem)
        out[unzipped.identifier] = unzipped
    return out


# ------------------------------------------------------------------ the library
def test_exports_exactly_the_fmi2_api_and_no_python_symbol(library):
    assert wrapper.check_exports(library) == []
    undefined = subprocess.run(["nm", "-D", "--undefined-only", str(library)], capture_output=True,
                               text=True, check=True).stdout
    assert "Py" not in undefined                      # found at run time, not by the loader
    assert "__cxa_atexit" not in undefined            # no static destructor: nothing runs at exit
    needed = subprocess.run(["readelf", "-d", str(library)], capture_output=True, text=True, check=True).stdout
    assert "libpython" not in needed


def test_compile_error_carries_the_compiler_output(tmp_path, monkeypatch):
    broken = tmp_path / "broken.cpp"
    broken.write_text("this is not C++\n")
    monkeypatch.setattr(wrapper, "SOURCE", broken)
    with pytest.raises(wrapper.WrapperBuildError) as error:
        wrapper.compile_wrapper(tmp_path / "out")
    assert "broken.cpp" in str(error.value) and "error" in str(error.value)
    assert not (tmp_path / "out" / wrapper.LIBRARY_NAME).exists()


def test_the_translation_unit_includes_every_part_and_each_part_compiles_alone():
    """fmi2_python.cpp includes every other .cpp of the wrapper once (none is left out of
    the library), but for the FMI 3.0 unit's own: fmi3_python.cpp includes fmi2_python.cpp,
    clocks3.cpp, arrays3.cpp and not_provided3.cpp.  Each part includes what it uses: it compiles on its own."""
    parts = wrapper.included_parts()
    own3 = wrapper.included_parts(wrapper.SOURCE3)
    assert own3 == [wrapper.SOURCE, wrapper.HERE / "clocks3.cpp", wrapper.HERE / "arrays3.cpp",
                    wrapper.HERE / "not_provided3.cpp"]
    parts += own3[1:]
    assert len(parts) == len(set(parts))
    assert set(parts) == {p for p in wrapper.sources() if p.suffix == ".cpp"} - {wrapper.SOURCE, wrapper.SOURCE3}
    compiler = shlex.split(os.environ.get("CXX") or "g++")
    flags = wrapper.compile_flags()

    def syntax_check(part: Path) -> subprocess.CompletedProcess:
        return subprocess.run([*compiler, *flags, "-fsyntax-only", str(part)], capture_output=True, text=True)

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        for part, done in zip(parts, pool.map(syntax_check, parts)):
            assert done.returncode == 0 and not done.stderr, f"{part.name}:\n{done.stderr}"


def _stored_bytes(raw: bytes, info: zipfile.ZipInfo) -> bytes:
    """An entry's bytes as stored in the archive (compressed), from its local header."""
    offset = info.header_offset
    name_length = int.from_bytes(raw[offset + 26:offset + 28], "little")
    extra_length = int.from_bytes(raw[offset + 28:offset + 30], "little")
    start = offset + 30 + name_length + extra_length
    return raw[start:start + info.compress_size]


def test_install_replaces_only_the_binary_byte_for_byte(tmp_path, library, pythonfmu_built):
    source = pythonfmu_built["probe_slave"]
    fmu = tmp_path / source.name
    fmu.write_bytes(source.read_bytes())
    wrapper.install(fmu, library)
    target = "binaries/linux64/WrapperProbe.so"
    with zipfile.ZipFile(source) as before, zipfile.ZipFile(fmu) as after:
        assert [i.filename for i in before.infolist()] + [wrapper.PYTHON_CONFIG] == \
            [i.filename for i in after.infolist()]
        assert after.read(wrapper.PYTHON_CONFIG).decode() == wrapper.python_config_text()
        assert before.read(target) != library.read_bytes()      # pythonfmu's binary was there
        assert after.read(target) == library.read_bytes()
        assert after.testzip() is None
        raw_before, raw_after = source.read_bytes(), fmu.read_bytes()
        for a, b in zip(before.infolist(), after.infolist()):
            if a.filename == target:
                continue
            for field in ("CRC", "compress_size", "file_size", "compress_type", "date_time", "external_attr"):
                assert getattr(a, field) == getattr(b, field), (a.filename, field)
            assert _stored_bytes(raw_before, a) == _stored_bytes(raw_after, b), a.filename
    assert sorted(p.name for p in tmp_path.iterdir()) == [fmu.name]   # no partial file left


def test_a_portable_wrapper_finds_python_from_the_fmus_config(tmp_path, script_host, pythonfmu_built):
    """The wrapper a wheel ships has no path compiled in: in a C host it loads the libpython
    and takes the venv (numpy) that the FMU's resources/python_config.txt names, and
    without that file it cannot start Python and says so."""
    portable = wrapper.compile_wrapper(tmp_path / "portable", portable=True)
    assert portable.name == wrapper.shipped_name()
    assert str(Path(sys.executable).parent).encode() not in portable.read_bytes()
    fmu = tmp_path / pythonfmu_built["numpy_probe"].name
    shutil.copy2(pythonfmu_built["numpy_probe"], fmu)
    wrapper.install(fmu, portable)
    probe = Unzipped(fmu, tmp_path / "with_config")
    r = run_script(script_host, probe, "setup", "enter", "exit", "step", "0", "0.1", "term", "free")
    assert r.returncode == 0 and r.status("fmi2DoStep") == "0", r.stdout + r.stderr
    (probe.directory / wrapper.PYTHON_CONFIG).unlink()
    r = run_script(script_host, probe, "free", quiet=True)
    assert r.calls[0] == ("fmi2Instantiate", "NULL"), r.stdout + r.stderr
    assert "libpython could not be loaded" in r.log_text(), r.log_text()


# ---------------------------------------------------------- the probe slave
def test_probe_statuses_state_and_reset(script_host, ours):
    probe = ours["WrapperProbe"]
    r = run_script(script_host, probe, "setup", "real", "0=1.5", "enter", "exit", "step", "0", "0.1", "getreal", "1",
                   "real", "0=1e7", "getreal", "0",                         # set_real raises: fmi2Error, x kept
                   "int", "2=1", "step", "0.1", "0.1", "status",            # do_step raises: fmi2Error
                   "int", "2=2", "step", "0.2", "0.1", "status",            # do_step False: fmi2Discard
                   "int", "2=5", "getreal", "1",                            # wrong length: fmi2Error
                   "int", "2=0", "getstate", "real", "0=3", "step", "0.3", "0.1", "getreal", "1",
                   "serialize", "setstate", "getreal", "1",
                   "str", "6=h\u00e9llo %d", "getstr", "6", "reset", "getstr", "6", "term", "free")
    assert r.returncode == 0, r.stderr
    assert r.statuses("fmi2DoStep") == ["0", "3", "2", "0"]
    assert r.statuses("fmi2SetReal") == ["0", "3", "0"]
    assert r.statuses("fmi2GetReal") == ["0", "0", "3", "0", "0"]
    assert r.status("fmi2GetFMUstate") == "0" and r.status("fmi2SetFMUstate") == "0"
    assert r.status("fmi2SerializeFMUstate") == "0" and r.status("fmi2DeSerializeFMUstate") == "0"
    assert r.status("fmi2Reset") == "0"
    log = r.log_text()
    assert "3 logStatusError Python error in fmi2SetReal (set_real): ValueError: x = 10000000.0 is out of range" in log
    assert "3 logStatusError Python error in fmi2DoStep (do_step): RuntimeError: mode 1 raises at t = 0.1" in log
    assert "2 logStatusDiscard fmi2DoStep: do_step(0.2, 0.1) returned False" in log
    assert "returned 2 values for 1 value references" in log
    assert "constructed with instance_name,logger,resources,visible visible=0" in log
    assert f"resources={probe.directory}/resources" in log
    assert "VALUE terminated 1 0" in r.stdout              # pythonfmu's fmi2Terminated after a discard
    assert "VALUE lastSuccessfulTime 0.20000000000000001 0" in r.stdout
    assert "VALUE 0 1.5" in r.stdout                       # the refused value did not land
    assert "VALUE 6 h\u00e9llo %d" in r.stdout
    assert r.stdout.count("VALUE 6 probe") == 1            # after fmi2Reset: a new slave


def test_getters_convert_what_converts_and_name_the_value_that_does_not(script_host, ours):
    """fmi2Get* takes a value of another type where Python converts it (an int as a Real,
    str() as a String, truth as a Boolean) and otherwise gives fmi2Error naming the value
    reference and what is wrong with its value; the instance stays usable."""
    probe = ours["WrapperProbe"]
    r = run_script(script_host, probe, "setup", "enter", "exit",
                   "int", "2=8", "getreal", "1", "getint", "4", "getbool", "5", "getstr", "6",
                   "int", "2=9", "getreal", "1", "getint", "4", "getbool", "5", "getstr", "6",
                   "int", "2=10", "getint", "4",
                   "int", "2=0", "getreal", "1", "getint", "4", "getbool", "5", "getstr", "6", "term", "free")
    assert r.returncode == 0, r.stderr
    assert r.statuses("fmi2GetReal") == ["0", "3", "0"]
    assert r.statuses("fmi2GetInteger") == ["0", "3", "3", "0"]
    assert r.statuses("fmi2GetBoolean") == ["0", "3", "0"]
    assert r.statuses("fmi2GetString") == ["0", "3", "0"]
    assert [line for line in r.stdout.splitlines() if line.startswith("VALUE ")] == [
        "VALUE 1 3", "VALUE 4 1", "VALUE 5 1", "VALUE 6 42",
        "VALUE 1 0", "VALUE 4 7", "VALUE 5 1", "VALUE 6 probe"]
    log = r.log_text()
    for expected in (
            "3 logStatusError Python error in fmi2GetReal (get_real): the value of value reference 1 "
            "is not a Real: TypeError: must be real number, not str",
            "3 logStatusError Python error in fmi2GetInteger (get_integer): the value of value reference 4 "
            "is not an Integer: TypeError: 'str' object cannot be interpreted as an integer",
            "3 logStatusError Python error in fmi2GetBoolean (get_boolean): the value of value reference 5 "
            "has no truth value: TypeError: a NoTruthValue is neither true nor false [probe_slave.py:",
            "3 logStatusError Python error in fmi2GetString (get_string): the value of value reference 6 "
            "is not a String: ValueError: an Unprintable cannot be shown [probe_slave.py:",
            "3 logStatusError Python error in fmi2GetInteger (get_integer): the value of value reference 4 "
            "= 1099511627776 does not fit an fmi2Integer"):
        assert expected in log, log


def test_state_restores_the_output(script_host, ours):
    r = run_script(script_host, ours["WrapperProbe"], "setup", "enter", "exit", "real", "0=1", "step", "0", "1",
                   "getstate", "real", "0=5", "step", "1", "1", "getreal", "1", "setstate", "getreal", "1",
                   "serialize", "real", "0=7", "step", "2", "1", "setstate", "getreal", "1", "freestate", "free")
    assert r.returncode == 0, r.stderr
    assert [v for v in r.stdout.splitlines() if v.startswith("VALUE 1 ")] == ["VALUE 1 10", "VALUE 1 2", "VALUE 1 2"]


def test_logging_honours_logging_on_but_always_reports_failures(script_host, ours):
    probe = ours["WrapperProbe"]
    loud = run_script(script_host, probe, "setup", "enter", "exit", "int", "2=4", "step", "0", "1", "free")
    quiet = run_script(script_host, probe, "setup", "enter", "exit", "int", "2=4", "step", "0", "1",
                       "int", "2=3", "enter", "exit", "free", quiet=True)
    assert loud.returncode == 0 and quiet.returncode == 0, loud.stderr + quiet.stderr
    assert "0 logAll probe: ok message 100% sure" in loud.log_text()    # '%' escaped for the printf logger
    assert "1 logStatusWarning probe: a warning" in loud.log_text()
    assert "0 logAll probe: custom category" in loud.log_text()
    # loggingOn = false: pythonfmu drops the slave's messages; failures still get through.
    assert "ok message" not in quiet.log_text() and "a warning" not in quiet.log_text()
    assert "3 logStatusError probe: an error message" in quiet.log_text()
    assert "3 logStatusError probe: refusing to initialise" in quiet.log_text()
    assert "Python error in fmi2ExitInitializationMode (exit_initialization_mode): ArithmeticError" in quiet.log_text()
    assert quiet.status("fmi2ExitInitializationMode", 1) == "3"


def test_value_reference_lists_are_never_changed_under_a_slave(ours):
    """In a Python host (fmpy): the probe keeps (mode 6) or changes (mode 7) the lists it gets."""
    code = textwrap.dedent("""
        import gc, sys
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave
        directory, identifier, guid = sys.argv[1:4]
        s = FMU2Slave(guid=guid, unzipDirectory=directory, modelIdentifier=identifier, instanceName='p')
        s.instantiate(); s.setupExperiment(startTime=0); s.enterInitializationMode(); s.exitInitializationMode()
        slave = next(o for o in gc.get_objects() if type(o).__name__ == 'WrapperProbe')
        s.setInteger([2], [6])
        for k in range(5):
            assert s.getReal([0, 1]) == [0.0, 0.0]
        assert len(slave.kept) == 5 and len({id(v) for v, _ in slave.kept}) == 5
        assert all(v == copy == [0, 1] for v, copy in slave.kept)
        s.setInteger([2], [7])
        for k in range(5):
            assert s.getReal([0, 1]) == [0.0, 0.0], k
        s.setInteger([2], [0])
        assert s.getReal([0, 1]) == [0.0, 0.0]
        s.terminate(); s.freeInstance()
        print('ok')
    """)
    probe = ours["WrapperProbe"]
    done = subprocess.run([sys.executable, "-c", code, str(probe.directory), probe.identifier, probe.guid],
                          capture_output=True, text=True, env=clean_environment(), timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr


# ----------------------------------------------------- the project's FMUs
def test_the_direct_store_reads_and_writes_what_the_slave_holds(ours):
    """fmpy's calls on the plant go to its store (fmi_direct_store) with no Python call: what
    setReal/setInteger write is what the slave holds, as Python floats and ints, what the slave
    holds is what getReal/getInteger read, and a list with a reference outside the store (the
    Integer parameter seed) still takes the slave's own method."""
    code = textwrap.dedent("""
        import gc, sys
        from fmpy.fmi2 import FMU2Slave
        directory, identifier, guid, inputs, counts, seed = sys.argv[1:7]
        inputs, counts, seed = [int(v) for v in inputs.split(",")], [int(v) for v in counts.split(",")], int(seed)
        s = FMU2Slave(guid=guid, unzipDirectory=directory, modelIdentifier=identifier, instanceName='p')
        s.instantiate(); s.setupExperiment(startTime=0); s.enterInitializationMode()
        s.setInteger([seed], [5])
        s.exitInitializationMode()
        slave = next(o for o in gc.get_objects() if type(o).__name__ == identifier)
        calls = []       # the slave's host-access methods that run (the wrapper holds them bound)
        access = {"get_real", "set_real", "get_integer", "set_integer"}
        sys.setprofile(lambda frame, event, arg: calls.append(frame.f_code.co_name)
                       if event == "call" and frame.f_code.co_name in access else None)
        values = [1.5 + k for k in range(len(inputs))]
        s.setReal(inputs[::-1], values[::-1])
        assert [slave._real[slave._real_index[vr]] for vr in inputs] == values
        assert all(type(slave._real[slave._real_index[vr]]) is float for vr in inputs)
        assert s.getReal(inputs) == values
        slave._real[slave._real_index[inputs[2]]] = -7.25
        assert s.getReal([inputs[2], inputs[0]]) == [-7.25, 1.5]
        s.doStep(0.0, 0.01)
        held = [slave._integer[slave._integer_index[vr]] for vr in counts]
        assert s.getInteger(counts) == held and held[0] == 1
        assert calls == [], calls
        assert s.getInteger(counts + [seed]) == held + [5]
        assert calls and set(calls) == {"get_integer"}, calls
        sys.setprofile(None)
        s.terminate(); s.freeInstance()
        print('ok')
    """)
    plant = ours["SubjugatorPlant"]
    inputs = ",".join(str(plant.vr[n]) for n in ("f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB"))
    counts = ",".join(str(plant.vr[n]) for n in ("count_heave", "count_gyro", "count_depth"))
    done = subprocess.run([sys.executable, "-c", code, str(plant.directory), plant.identifier, plant.guid,
                           inputs, counts, str(plant.vr["seed"])],
                          capture_output=True, text=True, env=clean_environment(), timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stdout + done.stderr


def test_bad_parameter_is_an_error_and_the_instance_can_be_terminated_and_freed(script_host, ours):
    plant = ours["SubjugatorPlant"]
    r = run_script(script_host, plant, "setup", "real", f"{plant.vr['mass']}=-1", "enter", "exit", "term", "free",
                   quiet=True)
    assert r.returncode == 0, r.stderr          # and the process ended with exit(), cleanly
    assert r.status("fmi2SetReal") == "0"       # the slave checks parameters at initialisation
    assert r.status("fmi2ExitInitializationMode") == "3"
    assert r.status("fmi2Terminate") == "0"
    assert ("fmi2FreeInstance", "done") in r.calls
    assert "3 logStatusError plant: parameter mass = -1.0 must be > 0" in r.log_text()
    assert ("3 logStatusError Python error in fmi2ExitInitializationMode (exit_initialization_mode): "
            "ModelError: parameter mass = -1.0 must be > 0") in r.log_text()


def test_out_of_range_pitch_is_an_error(script_host, ours):
    plant = ours["SubjugatorPlant"]
    r = run_script(script_host, plant, "setup", "real", f"{plant.vr['initial_pitch']}=1.5705", "enter", "exit",
                   "term", "free")
    assert r.returncode == 0, r.stderr
    assert r.status("fmi2ExitInitializationMode") == "3" and r.status("fmi2Terminate") == "0"
    assert "singular" in r.log_text()


def test_non_finite_input_is_discarded_with_the_reason(script_host, ours):
    plant = ours["SubjugatorPlant"]
    r = run_script(script_host, plant, "setup", "enter", "exit", "step", "0", "0.01",
                   "real", f"{plant.vr['f_xL']}=nan", "step", "0.01", "0.01", "status", "term", "free", quiet=True)
    assert r.returncode == 0, r.stderr
    assert r.statuses("fmi2DoStep") == ["0", "2"]                       # the slave's do_step returns False
    assert r.status("fmi2Terminate") == "0"
    assert "3 logStatusError plant at t = 0.01 s: input f_xL = nan is not finite" in r.log_text()
    assert "returned False" not in r.log_text()                          # the slave said why: no second line
    assert "VALUE lastSuccessfulTime 0.01 0" in r.stdout


def test_unreachable_board_is_an_error(script_host, ours):
    hil = ours["SubjugatorHILProxy"]
    r = run_script(script_host, hil, "setup", "int", f"{hil.vr['port']}=9", "real", f"{hil.vr['init_timeout']}=0.3",
                   "enter", "exit", "term", "free", quiet=True)
    assert r.returncode == 0, r.stderr
    assert r.status("fmi2ExitInitializationMode") == "3" and r.status("fmi2Terminate") == "0"
    assert "no reply from the board at udp://127.0.0.1:9" in r.log_text()


def test_hil_proxy_state_is_refused_with_an_error_not_fatal(script_host, ours):
    hil = ours["SubjugatorHILProxy"]
    with hil_board() as port:    # an initialised proxy, stepping against a board
        r = run_script(script_host, hil, "setup", "int", f"{hil.vr['port']}={port}",
                       "real", f"{hil.vr['max_miss_share']}=1", "enter", "exit",     # misses only counted
                       "steps", "3", "0.01", "getstate", "steps", "2", "0.01", "term", "free", quiet=True)
    assert r.returncode == 0, r.stderr
    assert r.status("fmi2ExitInitializationMode") == "0"
    assert r.status("fmi2GetFMUstate") == "3"
    assert r.statuses("fmi2DoStep*") == ["0", "0"]                      # still usable after the refusal
    assert r.status("fmi2Terminate") == "0" and ("fmi2FreeInstance", "done") in r.calls
    assert "fmi2GetFMUstate is not supported (canGetAndSetFMUstate=false)" in r.log_text()


def test_plant_state_round_trip_is_exact(script_host, ours):
    plant = ours["SubjugatorPlant"]
    x = plant.vr["x"]
    r = run_script(script_host, plant, "setup", "enter", "exit", "real", f"{plant.vr['f_xL']}=40",
                   "steps", "50", "0.01", "getstate", "serialize", "steps", "50", "0.01", "getreal", str(x),
                   "setstate", "steps", "50", "0.01", "getreal", str(x), "free")
    assert r.returncode == 0, r.stdout + r.stderr
    values = [line for line in r.stdout.splitlines() if line.startswith(f"VALUE {x} ")]
    assert len(values) == 2 and values[0] == values[1] and float(values[0].split()[2]) > 0


# -------------------------------------------------------------- no numpy
def stdlib_only_home(root: Path) -> Path:
    """A PYTHONHOME with the standard library and no site-packages: an interpreter without numpy.

    (PYTHONPATH pointing nowhere does not hide numpy: the venv, or the base
    installation, still has it.)"""
    stdlib = Path(sysconfig.get_paths()["stdlib"])
    home = root / "home"
    target = home / "lib" / stdlib.name
    target.mkdir(parents=True)
    for entry in stdlib.iterdir():
        if entry.name != "site-packages":
            (target / entry.name).symlink_to(entry)
    return home


def test_c_host_without_numpy_logs_why_and_returns_null(script_host, ours, theirs, tmp_path):
    environment = clean_environment(PYTHONHOME=str(stdlib_only_home(tmp_path)))
    for name, module in (("SubjugatorGuidance", "SubjugatorGuidance"), ("NumpyProbe", "numpy_probe")):
        fmu = ours[name]
        r = run_script(script_host, fmu, "free", quiet=True, env=environment)
        assert r.calls[0] == ("fmi2Instantiate", "NULL") and r.returncode == 3, r.stdout + r.stderr
        assert (f"3 logStatusError fmi2Instantiate: cannot import module '{module}' from "
                f"{fmu.directory}/resources: ModuleNotFoundError: No module named 'numpy'") in r.log_text()
    # pythonfmu's binary, same interpreter (which it needs preloaded): NULL and not a word.
    r = run_script(script_host, theirs["NumpyProbe"], "free", quiet=True,
                   env={**environment, "LD_PRELOAD": str(libpython())})
    assert r.calls[0] == ("fmi2Instantiate", "NULL")
    assert r.logs == []


def test_python_host_without_numpy_logs_why(ours):
    """A Python process where numpy cannot be imported (python -I, numpy hidden), FMU loaded with ctypes."""
    code = textwrap.dedent("""
        import ctypes, sys, importlib.abc
        class NoNumpy(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name == "numpy" or name.startswith("numpy."):
                    raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        sys.meta_path.insert(0, NoNumpy())
        directory, identifier, guid = sys.argv[1:4]
        LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
        class Callbacks(ctypes.Structure):
            _fields_ = [("logger", LOGGER), ("allocate", ctypes.c_void_p), ("free", ctypes.c_void_p),
                        ("step", ctypes.c_void_p), ("env", ctypes.c_void_p)]
        seen = []
        logger = LOGGER(lambda env, name, status, category, message: seen.append((status, category, message)))
        library = ctypes.CDLL(f"{directory}/binaries/linux64/{identifier}.so")
        library.fmi2Instantiate.restype = ctypes.c_void_p
        callbacks = Callbacks(logger, None, None, None, None)
        c = library.fmi2Instantiate(identifier.encode(), 1, guid.encode(), f"file://{directory}/resources".encode(),
                                    ctypes.byref(callbacks), 0, 0)
        assert c is None, c
        print(seen)
    """)
    guidance = ours["SubjugatorGuidance"]
    done = subprocess.run([sys.executable, "-I", "-c", code, str(guidance.directory), guidance.identifier,
                           guidance.guid], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "ModuleNotFoundError: No module named 'numpy'" in done.stdout
    assert "(3, b'logStatusError'" in done.stdout


# ------------------------------------------------------ reference counting
def test_no_reference_or_memory_leaks_in_a_python_host(ours):
    """Instantiate/free cycles and per-step calls leave allocated blocks and refcounts unchanged."""
    code = textwrap.dedent("""
        import gc, sys
        from fmpy.fmi2 import FMU2Slave
        directory, identifier, guid = sys.argv[1:4]
        def cycle(steps):
            s = FMU2Slave(guid=guid, unzipDirectory=directory, modelIdentifier=identifier, instanceName="p")
            s.instantiate(); s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
            for k in range(steps):
                s.setReal([45, 46], [1.0, 2.0]); s.doStep(k * 0.01, 0.01); s.getReal(list(range(12)))
            state = s.getFMUstate(); blob = s.serializeFMUstate(state); s.freeFMUstate(state)
            state = s.deSerializeFMUstate(blob); s.setFMUstate(state); s.freeFMUstate(state)
            s.terminate(); s.fmi2FreeInstance(s.component)   # keep the library loaded between cycles
        cycle(10)
        module = sys.modules[identifier]
        cls = next(v for v in vars(module).values() if isinstance(v, type) and v.__name__ == identifier)
        def counts():
            gc.collect()
            return (sys.getallocatedblocks(), sys.getrefcount(module.__dict__), sys.getrefcount(cls))
        for i in range(60):        # warm-up: interpreter caches fill during the first cycles
            cycle(20)
        before = counts()
        batches = []
        for batch in range(3):
            start = counts()
            for i in range(100):
                cycle(20)
            batches.append(counts()[0] - start[0])
        after = counts()
        start = counts()[0]
        cycle(5000)                # one instance, 5000 steps of 3 calls each
        steps = counts()[0] - start
        print(before, after, batches, steps)
        assert after[1:] == before[1:], (before, after)       # module dict and class: no reference gained or lost
        assert sorted(batches)[1] < 60, batches               # a leak of a block per cycle adds 100 to every
                                                              # batch; the caches' noise, up to +-70 in one
                                                              # batch, does not hold in two of three
        assert abs(steps) < 40, steps                         # nothing per call
    """)
    plant = ours["SubjugatorPlant"]
    assert (plant.vr["f_xL"], plant.vr["f_xR"]) == (45, 46)      # the inputs the cycles set
    done = subprocess.run([sys.executable, "-c", code, str(plant.directory), plant.identifier, plant.guid],
                          capture_output=True, text=True, env=clean_environment(), timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
