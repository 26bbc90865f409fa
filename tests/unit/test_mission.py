"""Missions (fmus/guidance/mission.py): the reference is continuous up to its second
derivative, keeps its limits, passes through the waypoints, and a mission that
cannot be flown is refused with a message that names the key and the value."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from subjugator.fmus.guidance.mission import (EXAMPLES, LIMITS, MissionError, build_mission, load_mission,
                                   read_mission)
from subjugator.fmus.guidance.mission_fmu import SubjugatorMission

H = 1e-4


def unwrapped(poses: np.ndarray) -> np.ndarray:
    out = poses.copy()
    out[:, 5] = np.unwrap(poses[:, 5])
    return out


def sample(mission, times):
    values = [mission.reference(float(t)) for t in times]
    return tuple(np.array([v[i] for v in values]) for i in range(3))


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_rate_and_acceleration_are_the_derivatives_of_the_pose(name: str) -> None:
    """Central differences of pose and rate against the published rate and acceleration,
    at random times, including times within H of every junction."""
    mission = load_mission(name)
    rng = np.random.default_rng(3)
    junctions = [s.start_time for s in mission.segments] + [mission.end_time]
    times = np.concatenate([rng.uniform(0.0, mission.end_time + 10.0, 400),
                            np.array(junctions) + 3 * H, np.array(junctions) - 3 * H])
    times = times[times > 3 * H]
    for t in times:
        before, at, after = (mission.reference(t + d) for d in (-H, 0.0, H))
        pose_rate = unwrapped(np.array([after[0], before[0]]))
        np.testing.assert_allclose((pose_rate[0] - pose_rate[1]) / (2 * H), at[1], atol=1e-6)
        np.testing.assert_allclose((after[1] - before[1]) / (2 * H), at[2], atol=1e-4)


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_pose_rate_and_acceleration_are_continuous_at_every_junction(name: str) -> None:
    """Across each junction between segments the pose, its rate and its acceleration
    change by no more than their next derivative allows over 2 eps (the jerk may jump)."""
    mission = load_mission(name)
    eps = 1e-7
    for segment in mission.segments[1:]:
        t = segment.start_time
        left, right = mission.reference(t - eps), mission.reference(t + eps)
        poses = unwrapped(np.array([left[0], right[0]]))
        assert np.max(np.abs(poses[1] - poses[0])) < 1e-9
        assert np.max(np.abs(right[1] - left[1])) < 1e-9
        assert np.max(np.abs(right[2] - left[2])) < 1e-5      # jerk at most ~1e-1 m/s^3 here


def test_the_reference_keeps_its_limits_and_rests_at_the_waypoints() -> None:
    mission = load_mission("square")
    times = np.linspace(0.0, mission.end_time, 30001)
    pose, rate, acceleration = sample(mission, times)
    assert np.max(np.linalg.norm(rate[:, :3], axis=1)) <= LIMITS["speed"] * (1 + 1e-9)
    assert np.max(np.linalg.norm(acceleration[:, :3], axis=1)) <= LIMITS["acceleration"] * (1 + 1e-9)
    assert np.max(np.abs(rate[:, 5])) <= math.radians(LIMITS["yaw_rate_deg"]) * (1 + 1e-9)
    assert np.max(np.abs(acceleration[:, 5])) <= math.radians(LIMITS["yaw_acceleration_deg"]) * (1 + 1e-9)
    corners = {(round(s.end[0], 9), round(s.end[1], 9), round(s.end[2], 9)) for s in mission.segments}
    for waypoint in EXAMPLES["square"]["waypoints"]:
        assert (waypoint["x"], waypoint["y"], waypoint["z"]) in corners
    for segment in mission.segments:                     # at rest at every junction
        _, r, a = mission.reference(segment.start_time + segment.duration)
        np.testing.assert_allclose(r, 0.0, atol=1e-12)
        np.testing.assert_allclose(a, 0.0, atol=1e-12)


def test_without_a_heading_the_vehicle_faces_the_way_it_goes() -> None:
    """Square: north (0 deg), then east (90), south (180), west (-90); each side flown
    at the heading of its direction, the turn done on the spot before it."""
    mission = load_mission("square")
    sides = [s for s in mission.segments if np.linalg.norm(s.end[:2] - s.start[:2]) > 1.0]
    for side in sides:
        direction = math.atan2(*(side.end[1::-1] - side.start[1::-1]))
        assert side.start[3] == pytest.approx(side.end[3])
        assert math.cos(side.start[3] - direction) == pytest.approx(1.0)
    turns = [s for s in mission.segments if np.allclose(s.start[:3], s.end[:3])
             and abs(s.end[3] - s.start[3]) > 0.1]
    assert [round(math.degrees(t.end[3] - t.start[3])) for t in turns] == [90] * 7


def test_station_keeping_goes_there_and_stays() -> None:
    mission = load_mission(json.dumps({"type": "station_keeping", "x": 2.0, "y": -1.0, "z": 3.0,
                                       "heading_deg": 45.0}))
    for t in (mission.end_time, mission.end_time + 1000.0):
        pose, rate, acceleration = mission.reference(t)
        np.testing.assert_allclose(pose, [2.0, -1.0, 3.0, 0.0, 0.0, math.radians(45.0)], atol=1e-12)
        np.testing.assert_allclose(np.concatenate([rate, acceleration]), 0.0, atol=1e-12)
    pose, rate, _ = mission.reference(0.0)                  # starts where the vehicle is
    np.testing.assert_allclose(pose, 0.0, atol=1e-12)
    np.testing.assert_allclose(rate, 0.0, atol=1e-12)


def test_depth_and_heading_steps_hold_each_step_for_the_dwell() -> None:
    depth = load_mission("depth_steps")
    holds = [s for s in depth.segments if np.allclose(s.start, s.end)]
    assert [h.end[2] for h in holds] == [2.0, 4.0, 3.0]
    assert all(h.duration == 30.0 for h in holds)
    heading = load_mission("heading_steps")
    holds = [s for s in heading.segments if np.allclose(s.start, s.end)]
    assert [round(math.degrees(math.remainder(h.end[3], 2 * math.pi))) for h in holds] == [90, -90, 0]
    assert all(h.end[2] == 3.0 for h in holds)


def test_the_lawnmower_flies_its_lanes_alternately() -> None:
    mission = load_mission(json.dumps({"type": "lawnmower", "origin": {"x": 1.0, "y": 2.0}, "depth": 3.0,
                                       "length": 8.0, "spacing": 2.0, "lanes": 3}))
    ends = []
    for s in mission.segments:
        point = (round(float(s.end[0]), 9), round(float(s.end[1]), 9))
        if not ends or ends[-1] != point:
            ends.append(point)
    assert ends == [(0.0, 0.0), (1.0, 2.0), (9.0, 2.0), (9.0, 4.0), (1.0, 4.0), (1.0, 6.0), (9.0, 6.0)]
    assert all(s.end[2] == 3.0 for s in mission.segments[1:])


def test_a_mission_file_and_a_name_give_the_same_mission(tmp_path) -> None:
    path = tmp_path / "square.json"
    path.write_text(json.dumps(EXAMPLES["square"]))
    from_file, by_name = load_mission(str(path)), load_mission("square")
    assert len(from_file.segments) == len(by_name.segments)
    assert from_file.end_time == by_name.end_time
    assert read_mission("square.json", base=tmp_path) == EXAMPLES["square"]


BAD = [
    ('{"type": "waypoints", "waypoints": [{"x": 0, "y": 0, "z": -1}]}',
     r"waypoints\[0\]\.z = -1: a depth must be >= 0 m"),
    ('{"waypoints": [{"x": 0, "y": 0}]}', r"waypoints\[0\]: 'z' is missing"),
    ('{"waypoints": [{"x": 0, "y": 0, "z": 1, "hedaing_deg": 4}]}', r"unknown key 'hedaing_deg'"),
    ('{"waypoints": []}', r"waypoints = \[\]: expected a non-empty list"),
    ('{"waypoints": [{"x": "north", "y": 0, "z": 1}]}', r"waypoints\[0\]\.x = 'north': expected a finite number"),
    ('{"type": "circle"}', r"type = 'circle': expected one of"),
    ('{"type": "station_keeping", "x": 1, "y": 1}', r"'z' is missing"),
    ('{"type": "station_keeping", "x": 1, "y": 1, "z": 1, "speed": 0}', r"speed = 0: must be > 0"),
    ('{"type": "lawnmower", "origin": {"x": 0, "y": 0}, "depth": 2, "length": 5, "spacing": 1, "lanes": 0}',
     r"lanes = 0: expected a whole number >= 1"),
    ('{"type": "depth_steps", "depths": [1, 2], "dwell": -5}', r"dwell = -5: must be >= 0"),
    ('{"waypoints": [{"x": 0, "y": 0, "z": 1}], ', r"not valid JSON"),
    ("no_such_mission.json", r"neither inline JSON, a mission name .* nor a file: 'no_such_mission.json'"),
    ('["a list"]', r"neither inline JSON"),
]


@pytest.mark.parametrize("text, message", BAD)
def test_a_bad_mission_is_refused_by_name(text: str, message: str) -> None:
    with pytest.raises(MissionError, match=message):
        load_mission(text)


def test_a_json_file_that_is_no_object_is_refused(tmp_path) -> None:
    path = tmp_path / "list.json"
    path.write_text("[1, 2]")
    with pytest.raises(MissionError, match=r"expected a JSON object, got \[1, 2\]"):
        load_mission(str(path))


def test_the_fmu_names_component_variable_and_value() -> None:
    """The FMU refuses a bad mission at initialisation, and its log names the component,
    the parameter, the value (shortened) and what is wrong."""
    slave = SubjugatorMission(instance_name="mission-test")
    refs = {v.name: v.value_reference for v in slave.vars.values()}
    bad = '{"type": "waypoints", "waypoints": [{"x": 0, "y": 0, "z": 2}, {"x": 5, "y": 0, "z": -1}]}'
    slave.set_string([refs["mission"]], [bad])
    with pytest.raises(Exception):
        slave.exit_initialization_mode()
    texts = [m.msg for m in slave.log_queue]
    assert any(t.startswith("guidance: parameter mission = '{\"type\": \"waypoints\"")
               and "waypoints[1].z = -1: a depth must be >= 0 m" in t for t in texts), texts


def test_the_fmu_publishes_the_mission_reference() -> None:
    slave = SubjugatorMission(instance_name="mission-test")
    refs = {v.name: v.value_reference for v in slave.vars.values()}
    slave.set_string([refs["mission"]], ["square"])
    slave.setup_experiment(0.0, 300.0, None)
    slave.exit_initialization_mode()
    mission = build_mission(EXAMPLES["square"])
    for t in (0.0, 0.01, 0.02):
        if t > 0:
            assert slave.do_step(t - 0.01, 0.01)
        names = [f"{n}_d" for n in ("x", "y", "z", "roll", "pitch", "yaw")]
        values = slave.get_real([refs[n] for n in names])
        np.testing.assert_allclose(values, mission.reference(t)[0], atol=1e-15)
