"""``subjugator hil-serve``: the sliding-mode law behind the HIL protocol, standing in
for a controller board.  Its modules are imported when the command runs, so that
every other command starts without the vehicle model (about 0.1 s)."""
from __future__ import annotations

import argparse

from subjugator.errors import ConfigurationError

from . import options


class _PortHelp(options.HelpFormatter):
    """The help with {port} as the protocol's port (fmus/common/hil_protocol.py), imported
    only when the help is printed."""

    def format_help(self) -> str:
        from subjugator.fmus.common.hil_protocol import DEFAULT_PORT
        return super().format_help().replace("{port}", str(DEFAULT_PORT))


def command_hil_serve(args: argparse.Namespace) -> int:
    from subjugator.fmus.common.hil_protocol import DEFAULT_PORT
    from subjugator.external.hil_board import serve

    port = DEFAULT_PORT if args.port is None else args.port
    if not 0 <= port <= 65535:
        raise ConfigurationError(f"--port {port}: must be 0 (any free port) to 65535")
    if args.report_every < 0:
        raise ConfigurationError(f"--report-every {args.report_every}: must be >= 0")
    try:
        return serve(args.host, port, args.report_every, args.vehicle)
    except OSError as error:              # the port is taken, or the address is not this machine's
        raise ConfigurationError(f"cannot listen on udp://{args.host}:{port}: "
                                 f"{error.strerror or error}") from None


def register(commands) -> None:
    parser = commands.add_parser(
        "hil-serve", help="run the sliding-mode controller behind the HIL UDP protocol (stands in for the board)",
        formatter_class=_PortHelp,
        epilog="example: subjugator hil-serve --port {port} & subjugator run --replace controller=hil "
               "--set controller.port={port} --out out/hil")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on")
    parser.add_argument("--port", type=int, default=None,
                        help="UDP port to listen on (0: any free port; default: {port}, the protocol's "
                             "DEFAULT_PORT in fmus/common/hil_protocol.py)")
    parser.add_argument("--report-every", type=int, default=0, metavar="N",
                        help="print a progress line every N served requests (0: never)")
    parser.add_argument("--vehicle", choices=("paper_printed", "physical"), default="paper_printed",
                        help="the vehicle model of the board's SMC: that of the system it stands in for "
                             "(paper.ssd: paper_printed; every other system: physical)")
    parser.set_defaults(handler=command_hil_serve)
