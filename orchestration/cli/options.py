"""Options that several commands share, and their parsing into the engine's typed
values.  Only the command line knows flag names: a mistake in a flag's text is
a ConfigurationError that names the flag."""
from __future__ import annotations

import argparse
import json
import re
import shlex
import sys
import textwrap
from pathlib import Path

from subjugator.catalog import aliases, resolve_fmu
from subjugator.engine.algorithms import ALGORITHMS, DEFAULT_ALGORITHM
from subjugator.errors import ConfigurationError
from subjugator.paths import FMU_DIRECTORY, PAPER_SYSTEM


def default_out(command: str) -> str:
    """Where a command writes when --out is not given: out/<command>, for every command
    that writes a folder of results."""
    return f"out/{command}"


#: reStructuredText's inline markup in docstrings used as help: ``literal`` and `title`.
_MARKUP = re.compile(r"``([^`]+)``|`([^`]+)`")


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """The help of every command: plain text (docstrings' ``markup`` removed), the
    description's and epilog's own line breaks kept (long lines wrapped, indented as
    they start), and an option's default added once, only where its help does not say
    it and the default is a value (not None, empty or False)."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        lines = []
        for lead, item in _items(_plain(text)):
            hanging = " " * (lead + 2 if lead or item.startswith(("* ", "- ")) else 0)
            lines.extend(textwrap.wrap(item, width, initial_indent=indent + " " * lead,
                                       subsequent_indent=indent + hanging, break_on_hyphens=False) or [""])
        return "\n".join(lines)

    def _get_help_string(self, action: argparse.Action) -> str:
        text = _plain(action.help or "")
        if "default" in text or action.default in (None, False, [], "", argparse.SUPPRESS):
            return text
        if action.option_strings or action.nargs in (argparse.OPTIONAL, argparse.ZERO_OR_MORE):
            return text + " (default: %(default)s)"
        return text


def _items(text: str) -> list[tuple[int, str]]:
    """The text as (indent, one logical line): prose lines of a paragraph are joined (so
    they are wrapped anew), a bullet ("* ", "- ") keeps its indented continuation lines,
    an indented line (an example) stands alone, a blank line stays."""
    items: list[list] = []     # [indent, is bullet, text]
    for line in text.splitlines():
        stripped = line.strip()
        lead = len(line) - len(line.lstrip())
        bullet = stripped.startswith(("* ", "- "))
        previous = items[-1] if items and items[-1][2] else None
        if previous and stripped and not bullet and (
                (lead == 0 and previous[0] == 0 and not previous[1])
                or (previous[1] and lead == previous[0] + 2)):
            previous[2] += " " + stripped
        else:
            items.append([lead, bullet, stripped])
    return [(lead, item) for lead, _, item in items]


def _plain(text: str) -> str:
    return _MARKUP.sub(lambda m: m.group(1) or m.group(2), text)


class CommandParser(argparse.ArgumentParser):
    """A command's parser: always with :class:`HelpFormatter` (or a subclass a command
    gives), so that every command's help follows one convention."""

    def __init__(self, *args, formatter_class=None, **kwargs) -> None:
        if not (isinstance(formatter_class, type) and issubclass(formatter_class, HelpFormatter)):
            formatter_class = HelpFormatter
        super().__init__(*args, formatter_class=formatter_class, **kwargs)


def invocation() -> str:
    """This command as the user typed it, for the records and the figures."""
    return "subjugator " + " ".join(shlex.quote(a) for a in sys.argv[1:])


def pairs(items: list[str], option: str) -> dict[str, str]:
    """NAME=VALUE items of a repeatable option (a later NAME wins)."""
    found = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise ConfigurationError(f"{option} {item!r}: expected NAME=VALUE")
        found[key.strip()] = value.strip()
    return found


def bounds(items: list[str], files: list[str]) -> dict[str, float]:
    """--bounds FILE (a JSON object {"plant.pitch": 1.4, ...}) then --bound NAME=VALUE, SI units."""
    raw: dict[str, object] = {}
    for name in files:
        try:
            loaded = json.loads(Path(name).read_text(encoding="utf-8"))
        except (OSError, ValueError) as error:
            raise ConfigurationError(f"--bounds {name}: cannot be read as JSON ({error})") from None
        if not isinstance(loaded, dict):
            raise ConfigurationError(f"--bounds {name}: expected a JSON object of signal: bound")
        raw.update(loaded)
    raw.update(pairs(items, "--bound"))
    found = {}
    for key, value in raw.items():
        try:
            found[key] = float(value)
        except (TypeError, ValueError):
            raise ConfigurationError(f"--bound {key}={value!r}: not a number") from None
    return found


def replacements(items: list[str], fmu_directory: Path) -> dict[str, Path]:
    """--replace COMPONENT=FMU, where FMU is a path or an alias of the catalogue."""
    return {component: resolve_fmu(value, fmu_directory) for component, value in pairs(items, "--replace").items()}


def add_system_options(parser: argparse.ArgumentParser, *, system_default: str | None = str(PAPER_SYSTEM)) -> None:
    """--system, --stop-time, --step, --algorithm, --set, --replace, --fmu-dir."""
    parser.add_argument("--system", default=system_default,
                        help="SSP system structure file (.ssd or .ssp); default: %(default)s")
    parser.add_argument("--stop-time", type=float, default=None, metavar="SECONDS",
                        help="end of the run, s; default: the system's")
    parser.add_argument("--step", type=float, default=None, metavar="SECONDS",
                        help="communication step, s; default: the system's")
    parser.add_argument("--algorithm", choices=tuple(ALGORITHMS), default=None,
                        help="master algorithm: gauss-seidel steps the components in turn, each seeing "
                             "the outputs of those before it; jacobi steps all of them on the previous "
                             f"step's outputs (libcosim's); default: {DEFAULT_ALGORITHM.name}")
    parser.add_argument("--set", action="append", default=[], metavar="COMPONENT.VARIABLE=VALUE",
                        help="set a parameter, e.g. plant.hydro_scale=0.6 (repeatable)")
    parser.add_argument("--replace", action="append", default=[], metavar="COMPONENT=FMU",
                        help="use another FMU for a component: a path, or an alias ("
                             + ", ".join(sorted(aliases())) + "), e.g. controller=pd (repeatable)")
    parser.add_argument("--fmu-dir", default=str(FMU_DIRECTORY), metavar="DIR",
                        help="where the aliases' FMUs are found; default: %(default)s")
