"""The help reads as plain text: each default said once, no reStructuredText markup, one
convention for output folders (out/<command>), the HIL port defined once in code; and
the summary of a run gives the combined settling time and the true and estimated errors."""
from __future__ import annotations

import json
import re
from pathlib import Path

from helpers import subjugator

from subjugator.fmus.common.hil_protocol import DEFAULT_PORT
from subjugator.cli.main import parser
from subjugator.paths import REPO


def _commands() -> list[str]:
    subparsers = next(a for a in parser()._actions if a.dest == "command")
    return list(subparsers.choices)


def _help(*args: str) -> str:
    done = subjugator(*args, "--help")
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_no_help_repeats_a_default_or_shows_markup() -> None:
    for command in ["", *_commands()]:
        text = _help(*([command] if command else []))
        flat = " ".join(text.split())
        assert "(default: None)" not in flat and "(default: [])" not in flat, command
        assert not re.search(r"default: [^()]*\(default:", flat), (command, flat)
        assert "`" not in text, (command, [line for line in text.splitlines() if "`" in line])


def test_every_command_writing_a_folder_defaults_to_out_slash_its_name() -> None:
    for command in ("run", "paper", "sweep", "compare", "libcosim", "ssp-tools"):
        flat = " ".join(_help(command).split())
        assert f"(default: out/{command})" in flat, (command, re.findall(r"--out [^-]*", flat))


def test_the_hil_port_is_written_once_in_code_and_the_help_and_docs_use_it() -> None:
    assert f"--port {DEFAULT_PORT}" in _help("hil-serve") and f"default: {DEFAULT_PORT}" in " ".join(
        _help("hil-serve").split())
    literal = re.compile(rf"\b{DEFAULT_PORT}\b")
    holders = [p.relative_to(REPO).as_posix() for p in (REPO / "orchestration").rglob("*.py")
               if literal.search(p.read_text(encoding="utf-8"))]
    holders += [p.relative_to(REPO).as_posix() for p in (REPO / "fmus").rglob("*.py")
                if literal.search(p.read_text(encoding="utf-8"))]
    assert holders == ["fmus/common/hil_protocol.py"], holders
    # the default, the parameter table and the quick start (an error example elsewhere names
    # a port where nothing listens, on purpose)
    text = (REPO / "docs" / "hil_protocol.md").read_text()
    ports = re.findall(r"(?:default \*\*|\| `port` +\| Integer +\| `|controller\.port=)(\d+)", text)
    ports += re.findall(r"hil-serve --port (\d+) &", text)
    assert len(ports) >= 4 and set(ports) == {str(DEFAULT_PORT)}, ports


def test_the_summary_line_gives_the_combined_settling_time_and_both_errors(tmp_path: Path) -> None:
    done = subjugator("run", "--stop-time", "20", "--no-plots", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    (line,) = done.stdout.splitlines()
    assert f"settled in {metrics['settling_time_combined_s']:g} s (position and velocity)" in line, line
    assert f"final position error {metrics['final_position_error_m']:.3g} m (true)" in line, line
    assert f"{metrics['final_estimated_position_error_m']:.3g} m (EKF estimate)" in line, line
