"""Names of the reference signals that guidance sends to a controller."""
from .vehicle import STATE_MEANINGS, STATE_NAMES

POSE_NAMES = STATE_NAMES[6:]                       # x y z roll pitch yaw
POSE_UNITS = ("m",) * 3 + ("rad",) * 3
POSE_MEANINGS = STATE_MEANINGS[6:]
REFERENCE_POSE = tuple(f"{n}_d" for n in POSE_NAMES)
REFERENCE_RATE = tuple(f"{n}_d_dot" for n in POSE_NAMES)
REFERENCE_ACCELERATION = tuple(f"{n}_d_ddot" for n in POSE_NAMES)
RATE_UNITS = ("m/s",) * 3 + ("rad/s",) * 3
ACCELERATION_UNITS = ("m/s2",) * 3 + ("rad/s2",) * 3


def declare_reference_outputs(slave):
    """Declare a guidance FMU's eighteen reference outputs on ``slave`` (a SubjugatorSlave),
    in the order every controller reads them; returns the pose, rate and acceleration blocks."""
    pose = slave.declare("output", REFERENCE_POSE, [None] * 6, POSE_UNITS,
                         [f"desired {m}" for m in POSE_MEANINGS])
    rate = slave.declare("output", REFERENCE_RATE, [None] * 6, RATE_UNITS,
                         [f"time derivative of the desired {m}" for m in POSE_MEANINGS])
    acceleration = slave.declare("output", REFERENCE_ACCELERATION, [None] * 6, ACCELERATION_UNITS,
                                 [f"second time derivative of the desired {m}" for m in POSE_MEANINGS])
    return pose, rate, acceleration
