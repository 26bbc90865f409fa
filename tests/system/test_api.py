"""The Python API (subjugator.api): what `subjugator run` computes, many runs in one
process, and the documented examples (a script and a notebook) run as they are."""
from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

from helpers import subjugator

from subjugator.paths import REPO

EXAMPLES = REPO / "examples"


def _python(code: str, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code, *args], cwd=cwd, capture_output=True, text=True, timeout=300)


def test_api_runs_are_the_command_lines_and_repeat_in_one_process(tmp_path: Path) -> None:
    assert subjugator("run", "--no-plots", "--stop-time", "5", "--tracking-bound", "inf",
                      "--set", "plant.hydro_scale=0.6",
                      "--replace", "controller=pd", "--out", str(tmp_path / "cli")).returncode == 0
    code = textwrap.dedent("""
        import sys, numpy as np
        from subjugator import api
        from subjugator.reports.files import read_timeseries
        runs = [api.simulate("paper", stop_time=5, parameters={"plant.hydro_scale": 0.6}, replace={"controller": "pd"})
                for _ in range(3)]
        cli = read_timeseries(sys.argv[1])
        assert all(r.ok for r in runs) and runs[0].result.columns == cli.columns
        assert all(np.array_equal(r.result.data, cli.data) for r in runs), "not the command line's run"
        table = runs[0].to_structured()
        assert np.array_equal(table["plant.x"], runs[0]["plant.x"])
        print("ok")
    """)
    done = _python(code, tmp_path, str(tmp_path / "cli" / "timeseries.csv"))
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr   # and a clean exit


def test_a_failed_api_run_keeps_its_rows_and_says_why(tmp_path: Path) -> None:
    code = textwrap.dedent("""
        from subjugator import api
        run = api.simulate("paper", stop_time=2, bounds={"plant.pitch": 0.001})
        assert not run.ok and "exceeds its bound" in str(run.result.error), run.result.error
        assert 1 < len(run.result.data) < 201
        print("ok")
    """)
    done = _python(code, tmp_path)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr


def test_the_example_script_runs(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, str(EXAMPLES / "api_tour.py"), "--stop-time", "10", "--out",
                           str(tmp_path)], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "smc   1.0" in done.stdout and (tmp_path / "smc_nominal" / "fig4_position.png").is_file()


def test_the_notebook_runs_in_a_jupyter_kernel(tmp_path: Path) -> None:
    """examples/api_tour.ipynb executed by nbclient in an IPython kernel, as Jupyter runs it
    (shortened to 5 s of simulated time); any cell that raises fails the test."""
    import nbclient
    import nbformat
    notebook = nbformat.read(EXAMPLES / "api_tour.ipynb", as_version=4)
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert len(code) >= 5 and "STOP = 30.0" in code[0].source
    code[0].source = code[0].source.replace("STOP = 30.0", "STOP = 5.0")
    nbclient.NotebookClient(notebook, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = {i: "".join(o.get("data", {}).get("text/plain", "") for o in cell.outputs) for i, cell in enumerate(code)}
    assert "'guidance', 'controller', 'plant', 'estimator'" in outputs[0], outputs[0]
    assert "settling_time_s" in outputs[1]
    assert (tmp_path / "out" / "notebook_nominal" / "path_xy.png").is_file()
