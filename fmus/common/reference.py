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
