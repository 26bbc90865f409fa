"""Missions for the guidance role, free of FMI: waypoints, station keeping, depth and
heading steps and a lawnmower survey, as a reference pose whose rate and acceleration
are continuous.

A mission is a small JSON object (module docstring of mission_fmu.py says how the
FMU gets it).  Every kind is reduced here to one list of waypoints, NED positions
with an optional heading, speed and hold time, and mission_trajectory.py makes of
the list the reference: minimum-jerk segments from one pose to the next, which
stop at every waypoint, within the mission's limits.

Kinds (``"type"``), with their keys; lengths in m, speeds in m/s, times in s,
angles in degrees, z is the depth (NED, down, >= 0):

* ``waypoints``: ``waypoints`` [{x, y, z, heading_deg?, speed?, hold?}, ...];
* ``station_keeping``: x, y, z, heading_deg?: go there and stay;
* ``depth_steps``: depths [...], dwell, x?, y?, heading_deg?: a smoothed step
  from depth to depth at one point, dwell s at each;
* ``heading_steps``: headings_deg [...], dwell, x?, y?, z?: the same in heading;
* ``lawnmower``: origin {x, y}, depth, length, spacing, lanes, direction_deg?:
  ``lanes`` parallel lanes of ``length`` in ``direction_deg`` (0 = north),
  ``spacing`` apart to starboard of the first, flown alternately;
* ``excitation``: channels [{dof, signal, amplitude, offset?, ...}, ...], duration,
  ramp?, envelope?: PRBS, chirp and zig-zag rates for system identification
  (excitation.py says every key); the limits below do not apply to it.

Every kind also takes the limits (LIMITS: speed, acceleration, yaw_rate_deg,
yaw_acceleration_deg), ``hold`` (the default hold at each waypoint), ``start``
{x, y, z, heading_deg} (where the reference begins: the vehicle's initial pose,
the origin at the surface heading north by default) and ``name``.  Anything
else is refused by name (MissionError).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .excitation import MISSION_KEYS as EXCITATION_KEYS
from .excitation import Excitation, ExcitationError
from .mission_trajectory import Mission, Waypoint, trajectory

#: The default limits of the reference (peaks of each segment's profile).  0.4 m/s
#: and 0.1 m/s^2 leave the motors room to correct: the vehicle's top speed is
#: 0.65 m/s sideways or down (214 N against 472-501 kg/m of drag) and 1 m/s ahead;
#: 0.1 m/s^2 is 11 N on 115 kg.  30 deg/s is a third of the vehicle's top yaw rate.
LIMITS = {"speed": 0.4, "acceleration": 0.1, "yaw_rate_deg": 30.0, "yaw_acceleration_deg": 20.0}
COMMON_KEYS = {"type", "name", "start", "hold", *LIMITS}
WAYPOINT_KEYS = {"x", "y", "z", "heading_deg", "speed", "hold"}
KIND_KEYS = {
    "waypoints": {"waypoints"},
    "station_keeping": {"x", "y", "z", "heading_deg"},
    "depth_steps": {"depths", "dwell", "x", "y", "heading_deg"},
    "heading_steps": {"headings_deg", "dwell", "x", "y", "z"},
    "lawnmower": {"origin", "depth", "length", "spacing", "lanes", "direction_deg"},
    "excitation": EXCITATION_KEYS,
}
REQUIRED = {
    "waypoints": ("waypoints",),
    "station_keeping": ("x", "y", "z"),
    "depth_steps": ("depths",),
    "heading_steps": ("headings_deg",),
    "lawnmower": ("origin", "depth", "length", "spacing", "lanes"),
    "excitation": ("channels", "duration"),
}
#: Dwell at each step of a depth or heading step mission unless given (s).
DEFAULT_DWELL_S = 20.0

#: The missions shipped with the FMU, by name (the FMU's ``mission`` parameter takes
#: a name, inline JSON or a file).  The square: 6 m sides at 2 m, then at 6 m depth.
EXAMPLES: dict[str, dict] = {
    "square": {
        "type": "waypoints", "name": "square 6 m at 2 m then 6 m depth", "speed": 0.4,
        "waypoints": [{"x": 0.0, "y": 0.0, "z": 2.0}, {"x": 6.0, "y": 0.0, "z": 2.0},
                      {"x": 6.0, "y": 6.0, "z": 2.0}, {"x": 0.0, "y": 6.0, "z": 2.0},
                      {"x": 0.0, "y": 0.0, "z": 2.0}, {"x": 0.0, "y": 0.0, "z": 6.0},
                      {"x": 6.0, "y": 0.0, "z": 6.0}, {"x": 6.0, "y": 6.0, "z": 6.0},
                      {"x": 0.0, "y": 6.0, "z": 6.0}, {"x": 0.0, "y": 0.0, "z": 6.0}]},
    "station_keeping": {"type": "station_keeping", "name": "hold 3 m deep, heading 45 deg",
                        "x": 2.0, "y": 1.0, "z": 3.0, "heading_deg": 45.0},
    "depth_steps": {"type": "depth_steps", "name": "depth steps 2, 4, 3 m", "x": 0.0, "y": 0.0,
                    "depths": [2.0, 4.0, 3.0], "dwell": 30.0},
    "heading_steps": {"type": "heading_steps", "name": "heading steps at 3 m", "z": 3.0,
                      "headings_deg": [90.0, -90.0, 0.0], "dwell": 30.0},
    "lawnmower": {"type": "lawnmower", "name": "survey 4 lanes of 8 m, 2 m apart, 3 m deep",
                  "origin": {"x": 0.0, "y": 0.0}, "depth": 3.0, "length": 8.0, "spacing": 2.0,
                  "lanes": 4},
}


class MissionError(ValueError):
    """A mission that cannot be flown; the text names the key and the value."""


#: How much of a mission text an error message quotes.
QUOTED = 60


def quoted_mission(mission: object) -> str:
    """The mission parameter as an error message quotes it: on one line, at most QUOTED characters."""
    text = " ".join(str(mission).split())
    return text if len(text) <= QUOTED else text[:QUOTED - 3] + "..."


# ----------------------------------------------------------------------- reading
def _number(value: object, where: str, minimum: float | None = None, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise MissionError(f"{where} = {value!r}: expected a finite number")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise MissionError(f"{where} = {value!r}: must be {'>' if strict else '>='} {minimum:g}")
    return float(value)


def _depth(value: object, where: str) -> float:
    depth = _number(value, where)
    if depth < 0.0:
        raise MissionError(f"{where} = {value!r}: a depth must be >= 0 m (NED z, down; 0 is the surface)")
    return depth


def _object(value: object, where: str, allowed: set[str]) -> dict:
    if not isinstance(value, dict):
        raise MissionError(f"{where} = {_short(value)}: expected a JSON object")
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise MissionError(f"{where}: unknown key {unknown[0]!r}; known: {', '.join(sorted(allowed))}")
    return value


def _list(value: object, where: str) -> list:
    if not isinstance(value, list) or not value:
        raise MissionError(f"{where} = {_short(value)}: expected a non-empty list")
    return value


def _short(value: object, length: int = 60) -> str:
    text = json.dumps(value) if not isinstance(value, str) else repr(value)
    return text if len(text) <= length else text[:length - 3] + "..."


def read_mission(text: str, base: Path | None = None) -> dict:
    """The mission object that ``text`` gives: inline JSON (it starts with ``{``), the
    name of one of EXAMPLES, or the path of a JSON file (relative to ``base``, by
    default the working directory)."""
    stripped = text.strip()
    if stripped.startswith("{"):
        try:
            data = json.loads(stripped)
        except json.JSONDecodeError as error:
            raise MissionError(f"not valid JSON: {error}") from None
    elif stripped in EXAMPLES:
        data = json.loads(json.dumps(EXAMPLES[stripped]))          # a copy
    else:
        path = Path(stripped)
        if base is not None and not path.is_absolute():
            path = base / path
        if not stripped or not path.is_file():
            raise MissionError(f"neither inline JSON, a mission name ({', '.join(EXAMPLES)}) "
                               f"nor a file: {str(path)!r} does not exist")
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
            raise MissionError(f"{str(path)!r}: not a JSON mission: {error}") from None
    if not isinstance(data, dict):
        raise MissionError(f"expected a JSON object, got {_short(data)}")
    return data


def load_mission(text: str, base: Path | None = None) -> Mission:
    """read_mission, then build_mission."""
    return build_mission(read_mission(text, base))


# ---------------------------------------------------------------------- building
def waypoints_of(data: dict) -> tuple[str, np.ndarray, list[Waypoint], dict[str, float]]:
    """The mission's name, start pose (x, y, z, psi), waypoints and limits."""
    kind = data.get("type", "waypoints")
    if kind not in KIND_KEYS:
        raise MissionError(f"type = {kind!r}: expected one of {', '.join(KIND_KEYS)}")
    _object(data, "mission", COMMON_KEYS | KIND_KEYS[kind])
    for key in REQUIRED[kind]:
        if key not in data:
            raise MissionError(f"{kind} mission: {key!r} is missing")
    limits = {k: _number(data.get(k, v), k, 0.0, strict=True) for k, v in LIMITS.items()}
    hold = _number(data.get("hold", 0.0), "hold", 0.0)
    start_data = _object(data.get("start", {}), "start", {"x", "y", "z", "heading_deg"})
    start = np.array([_number(start_data.get("x", 0.0), "start.x"), _number(start_data.get("y", 0.0), "start.y"),
                      _depth(start_data.get("z", 0.0), "start.z"),
                      math.radians(_number(start_data.get("heading_deg", 0.0), "start.heading_deg"))])
    name = str(data.get("name", kind))
    speed = limits["speed"]

    def point(x, y, z, heading=None, hold_s=hold, where="mission", peak=speed) -> Waypoint:
        return Waypoint(_number(x, f"{where}.x"), _number(y, f"{where}.y"), _depth(z, f"{where}.z"),
                        None if heading is None else math.radians(_number(heading, f"{where}.heading_deg")),
                        peak, hold_s)

    if kind == "waypoints":
        points = []
        for i, item in enumerate(_list(data["waypoints"], "waypoints")):
            where = f"waypoints[{i}]"
            item = _object(item, where, WAYPOINT_KEYS)
            for key in ("x", "y", "z"):
                if key not in item:
                    raise MissionError(f"{where}: {key!r} is missing")
            points.append(point(item["x"], item["y"], item["z"], item.get("heading_deg"),
                                _number(item.get("hold", hold), f"{where}.hold", 0.0), where,
                                _number(item.get("speed", speed), f"{where}.speed", 0.0, strict=True)))
    elif kind == "station_keeping":
        points = [point(data["x"], data["y"], data["z"], data.get("heading_deg"))]
    elif kind == "depth_steps":
        dwell = _number(data.get("dwell", DEFAULT_DWELL_S), "dwell", 0.0)
        x, y = data.get("x", start[0]), data.get("y", start[1])
        heading = data.get("heading_deg", math.degrees(start[3]))
        points = [point(x, y, depth, heading, dwell, f"depths[{i}]")
                  for i, depth in enumerate(_list(data["depths"], "depths"))]
    elif kind == "heading_steps":
        dwell = _number(data.get("dwell", DEFAULT_DWELL_S), "dwell", 0.0)
        x, y, z = data.get("x", start[0]), data.get("y", start[1]), data.get("z", start[2])
        points = [point(x, y, z, heading, dwell, f"headings_deg[{i}]")
                  for i, heading in enumerate(_list(data["headings_deg"], "headings_deg"))]
    elif kind == "lawnmower":
        points = _lawnmower(data, point)
    else:
        points = []              # an excitation is no list of waypoints (build_mission)
    return name, start, points, limits


def _lawnmower(data: dict, point) -> list[Waypoint]:
    origin = _object(data["origin"], "origin", {"x", "y"})
    x0, y0 = _number(origin.get("x", 0.0), "origin.x"), _number(origin.get("y", 0.0), "origin.y")
    depth = _depth(data["depth"], "depth")
    length = _number(data["length"], "length", 0.0, strict=True)
    spacing = _number(data["spacing"], "spacing", 0.0, strict=True)
    lanes = data["lanes"]
    if isinstance(lanes, bool) or not isinstance(lanes, int) or lanes < 1:
        raise MissionError(f"lanes = {lanes!r}: expected a whole number >= 1")
    direction = math.radians(_number(data.get("direction_deg", 0.0), "direction_deg"))
    along = np.array([math.cos(direction), math.sin(direction)])
    across = np.array([-along[1], along[0]])              # to starboard of the lanes' direction
    points = [point(x0, y0, depth, where="origin")]
    for lane in range(lanes):
        base = np.array([x0, y0]) + lane * spacing * across
        ends = (base, base + length * along) if lane % 2 == 0 else (base + length * along, base)
        for end in ends:
            if points and math.hypot(end[0] - points[-1].x, end[1] - points[-1].y) < 1e-9:
                continue
            points.append(point(float(end[0]), float(end[1]), depth, where=f"lane {lane}"))
    return points


def build_mission(data: dict) -> Mission | Excitation:
    """The reference of a mission object: its waypoints (:func:`waypoints_of`) as
    minimum-jerk segments (mission_trajectory.trajectory), or an excitation's rates
    integrated (excitation.Excitation)."""
    if data.get("type") == "excitation":
        name, start, _, _ = waypoints_of({**data, "channels": [], "type": "excitation"})
        try:
            return Excitation(name, start, data)
        except ExcitationError as error:
            raise MissionError(str(error)) from None
    return trajectory(*waypoints_of(data))
