"""``subjugator export RUN --format mcap``: a run already on disk as a rosbag2 folder of
ROS 2 messages (docs/ros2.md), from its time series file."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from subjugator.reports.files import BAG_FOLDER

EXPORT_FORMATS = ("mcap",)


def command_export(args: argparse.Namespace) -> int:
    from subjugator.reports.files import find_timeseries, read_timeseries
    from subjugator.ros2.bag import write_bag
    run = Path(args.run)
    series = read_timeseries(find_timeseries(run))
    target = Path(args.out) if args.out else run / BAG_FOLDER
    counts = write_bag(series, target, every=1)
    print(f"{target}: {sum(counts.values())} ROS 2 messages on {len(counts)} topics "
          f"({', '.join(f'{name} {n}' for name, n in counts.items())})")
    if len(series.data) > 1 and series.data[1, 0] - series.data[0, 0] > 0:
        interval = series.data[1, 0] - series.data[0, 0]
        print(f"subjugator export: notice: the sensors are logged at most once per row of {find_timeseries(run)} "
              f"(every {interval:g} s); `subjugator run --format mcap` logs them at their own rates",
              file=sys.stderr)
    return 0


def register(commands) -> None:
    export = commands.add_parser("export", help="convert a run already on disk (its time series) to a ROS 2 log",
                                 epilog="example: subjugator export out/paper --format mcap")
    export.add_argument("run", metavar="RUN", help="a run's output folder")
    export.add_argument("--format", choices=EXPORT_FORMATS, required=True,
                        help=f"mcap: a rosbag2 folder (MCAP, CDR) of ROS 2 messages, RUN/{BAG_FOLDER}/ "
                             "unless --out says where")
    export.add_argument("--out", default=None, metavar="DIR",
                        help=f"the rosbag2 folder to write (replaced if it is one); default RUN/{BAG_FOLDER}")
    export.set_defaults(handler=command_export)
