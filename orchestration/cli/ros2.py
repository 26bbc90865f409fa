"""``subjugator ros2-serve``: the reference ROS 2 controller node (orchestration/ros2/
controller_node.py).  Its modules are imported when the command runs, so that the other
commands start without cyclonedds."""
from __future__ import annotations

import argparse


def command_ros2_serve(args: argparse.Namespace) -> int:
    from subjugator.errors import ConfigurationError
    if not 0 <= args.domain_id <= 232:
        raise ConfigurationError(f"--domain-id {args.domain_id}: a DDS domain is 0 to 232")
    from subjugator.ros2.controller_node import serve
    return serve(args.domain_id)


def register(commands) -> None:
    parser = commands.add_parser(
        "ros2-serve", help="the reference ROS 2 controller node (the SMC over DDS) for the ROS 2 proxy FMU",
        epilog="example: subjugator ros2-serve &  subjugator run --replace controller=ros2 --real-time 1 "
               "(docs/ros2.md)")
    parser.add_argument("--domain-id", type=int, default=0, metavar="N",
                        help="DDS domain (ROS_DOMAIN_ID); the network is CYCLONEDDS_URI's")
    parser.set_defaults(handler=command_ros2_serve)
