"""A sweep on a Dask cluster of worker processes that share no filesystem with the
client, and on a cluster secured with TLS as Dask documents it.

The client's files (system file, FMUs, output folder) live in a folder of their own.
Every worker process, and every run process a worker starts, runs an audit hook
(sitecustomize.py on PYTHONPATH, written here) that logs any open, listing or
dlopen of a path in that folder; the workers' working directory is elsewhere.
The sweep must succeed with an empty log: the files reached the workers through
the sweep's worker plugin and the results came back through Dask.
"""
from __future__ import annotations

import csv
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from subjugator.cli.main import main
from subjugator.paths import FMU_DIRECTORY, PAPER_SYSTEM, REPO

AUDIT = '''import os, sys
_forbidden = os.environ.get("SUBJUGATOR_AUDIT_FORBIDDEN")
_log = os.environ.get("SUBJUGATOR_AUDIT_LOG")
if _forbidden and _log:
    _events = {"open", "os.listdir", "os.scandir", "ctypes.dlopen", "os.chdir", "os.mkdir", "os.rename",
               "os.remove", "shutil.copyfile", "shutil.rmtree"}
    def _note(text, _log=_log):
        fd = os.open(_log, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        os.write(fd, text.encode())
        os.close(fd)
    def _hook(event, args, _forbidden=_forbidden.rstrip(os.sep) + os.sep):
        if event in _events and args and isinstance(args[0], (str, bytes, os.PathLike)):
            path = os.path.abspath(os.fsdecode(args[0]))
            if (path + os.sep).startswith(_forbidden):
                _note(f"{os.getpid()} {event} {path}\\n")
    sys.addaudithook(_hook)
    _note(f"{os.getpid()} audited {os.getcwd()} {' '.join(sys.argv)}\\n", _log + ".started")
'''
STOP = "2"


def client_folder(root: Path) -> Path:
    """What the client has: a copy of the paper's system and of the FMUs it and the grid use."""
    client = root / "client"
    (client / "systems").mkdir(parents=True)
    shutil.copy2(PAPER_SYSTEM, client / "systems" / "paper.ssd")
    shutil.copytree(FMU_DIRECTORY, client / "build" / "fmus",
                    ignore=shutil.ignore_patterns("*HILProxy*", ".*"))
    return client


def table(out: Path) -> list[dict[str, str]]:
    with open(out / "table.csv", newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def sweep_args(client: Path, out: Path, scheduler: str) -> list[str]:
    return ["sweep", "--system", str(client / "systems" / "paper.ssd"), "--fmu-dir", str(client / "build" / "fmus"),
            "--grid", "plant.hydro_scale=1,2", "--grid", "controller=smc,pd", "--stop-time", STOP,
            "--tracking-bound", "inf",
            "--scheduler", scheduler, "--no-plots", "--out", str(out)]


def test_workers_never_touch_the_clients_files(tmp_path, monkeypatch) -> None:
    from distributed import Client, LocalCluster

    client = client_folder(tmp_path)
    audit = tmp_path / "audit"
    audit.mkdir()
    (audit / "sitecustomize.py").write_text(AUDIT)
    log = tmp_path / "audit.log"
    elsewhere = tmp_path / "workers"
    elsewhere.mkdir()
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(audit), str(REPO)]))
    monkeypatch.setenv("SUBJUGATOR_AUDIT_FORBIDDEN", str(client))
    monkeypatch.setenv("SUBJUGATOR_AUDIT_LOG", str(log))
    monkeypatch.chdir(elsewhere)              # the workers start here, not in the client's folder
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      local_directory=str(tmp_path / "dask")) as cluster:
        with Client(cluster) as probe:
            assert set(probe.run(os.getcwd).values()) == {str(elsewhere)}
        code = main(sweep_args(client, client / "out", cluster.scheduler_address))
    rows = table(client / "out")
    assert code == 0 and [r["status"] for r in rows] == ["ok"] * 4
    assert (client / "out" / "runs" / "r0000" / "path.csv").is_file()
    started = (tmp_path / "audit.log.started").read_text().splitlines()
    assert sum("distributed" in line or "multiprocessing" in line for line in started) >= 2
    assert sum("subjugator-runs" in line for line in started) >= 2, started      # a run process per worker
    assert not log.exists(), log.read_text()


def self_signed(directory: Path) -> tuple[Path, Path]:
    """A certificate and key for 127.0.0.1, by the openssl command line (the cryptography
    package that Security.temporary() needs is not a dependency)."""
    cert, key = directory / "cert.pem", directory / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-keyout", str(key), "-out", str(cert), "-subj", "/CN=127.0.0.1",
                    "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost"],
                   check=True, capture_output=True)
    return cert, key


def test_a_tls_cluster_works_through_dasks_own_configuration(tmp_path) -> None:
    import dask
    from distributed import Client, LocalCluster
    from distributed.security import Security

    cert, key = self_signed(tmp_path)
    security = Security(tls_ca_file=str(cert), tls_scheduler_cert=str(cert), tls_scheduler_key=str(key),
                        tls_worker_cert=str(cert), tls_worker_key=str(key), tls_client_cert=str(cert),
                        tls_client_key=str(key), require_encryption=True)
    client = client_folder(tmp_path)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, protocol="tls://", security=security,
                      host="127.0.0.1", dashboard_address=None, local_directory=str(tmp_path / "dask")) as cluster:
        assert cluster.scheduler_address.startswith("tls://127.0.0.1:")
        with pytest.raises(Exception):          # no certificate, no connection
            Client(cluster.scheduler_address, timeout="2s")
        settings = {"distributed.comm.tls.ca-file": str(cert), "distributed.comm.tls.client.cert": str(cert),
                    "distributed.comm.tls.client.key": str(key), "distributed.comm.require-encryption": True}
        with dask.config.set(settings):
            code = main(sweep_args(client, client / "out", cluster.scheduler_address))
    assert code == 0 and [r["status"] for r in table(client / "out")] == ["ok"] * 4


def test_a_run_that_crashes_on_a_worker_takes_neither_the_worker_nor_the_other_runs(tmp_path, paper_system) -> None:
    from distributed import Client, LocalCluster

    from subjugator.build.stand_ins import build_stand_in_system
    from subjugator.ssp import read_ssd

    system = build_stand_in_system(read_ssd(paper_system), tmp_path / "stand_ins")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                      local_directory=str(tmp_path / "dask")) as cluster:
        with Client(cluster) as probe:
            before = set(probe.scheduler_info()["workers"])
            code = main(["sweep", "--system", str(system), "--grid", "guidance.abort_at_s=-1,0.05,-2",
                         "--stop-time", "0.2", "--tracking-bound", "inf", "--scheduler", cluster.scheduler_address,
                         "--no-plots",
                         "--out", str(tmp_path / "out")])
            after = set(probe.scheduler_info()["workers"])
    rows = table(tmp_path / "out")
    assert code == 1 and [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert rows[1]["reason"].startswith("the run's process died (SIGSEGV)")
    assert before == after                    # the same worker, never restarted


def profiler_running(dask_worker) -> bool:
    return dask_worker.periodic_callbacks["profile"].is_running()


def run_folders(dask_worker) -> list[str]:
    try:
        return sorted(os.listdir(os.path.join(dask_worker.local_directory, "subjugator-runs")))
    except FileNotFoundError:
        return []


def test_two_sweeps_of_one_system_share_a_cluster_at_once(tmp_path) -> None:
    """Each sweep has its own worker plugin and run processes: the one that ends first
    neither ends the other's runs nor takes its plugin; the workers' profiler is paused
    while any sweep runs and running again after."""
    import time

    from distributed import Client, LocalCluster

    from subjugator.process import subjugator_command

    client = client_folder(tmp_path)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None,
                      local_directory=str(tmp_path / "dask")) as cluster, Client(cluster) as probe:
        assert all(probe.run(profiler_running).values())
        commands = [subjugator_command(*sweep_args(client, tmp_path / name, cluster.scheduler_address))
                    + ["--seeds", "2"] for name in ("first", "second")]
        for command in commands:
            command[command.index("--stop-time") + 1] = "30"
        sweeps = [subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                  for command in commands]
        seen = set()
        while any(s.poll() is None for s in sweeps):
            seen.update(probe.run(profiler_running).values())
            time.sleep(0.05)
        said = [s.communicate()[1] for s in sweeps]
        assert [s.returncode for s in sweeps] == [0, 0], said
        assert False in seen                   # paused while the sweeps ran
        assert all(probe.run(profiler_running).values())
        left = probe.run(lambda dask_worker: [n for n in dask_worker.plugins if n.startswith("subjugator")])
        assert list(left.values()) == [[]]      # both plugins gone with their sweeps
        assert list(probe.run(run_folders).values()) == [[]]       # and their run folders
    first, second = table(tmp_path / "first"), table(tmp_path / "second")
    assert len(first) == 8 and [r["status"] for r in first] == ["ok"] * 8
    assert (tmp_path / "first" / "table.csv").read_bytes() == (tmp_path / "second" / "table.csv").read_bytes()
