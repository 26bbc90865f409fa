"""A run's rows as ROS 2 messages (rosbags' ROS 2 Humble type store), the topics of
:mod:`.topics`, with the frames converted by fmus/common/ros_frames.py.

The conversion is made per block of rows with numpy (all the rows of a run for a log,
the latest rows for a live view); the messages are then one object per row and topic,
which rosbags serialises to CDR, the encoding of ROS 2's DDS layer and of its MCAP logs.
"""
from __future__ import annotations

from typing import Iterator

import numpy as np

from subjugator.fmus.common.vehicle import NOMINAL, allocation_matrix

from subjugator.fmus.common import ros_frames as frames
from .topics import (BODY_FRAME, ESTIMATE_BODY_FRAME, MOTORS, POSE, VELOCITY, WORLD_FRAME, Topic,
                     topics_for)

#: The ROS distribution whose message definitions the files carry (the types used here
#: are the same from Humble to Rolling).
DISTRIBUTION = "ROS2_HUMBLE"


def typestore():
    """rosbags' ROS 2 type store, loaded once (about 50 ms)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_typestore
        _TYPESTORE = get_typestore(getattr(Stores, DISTRIBUTION))
    return _TYPESTORE


_TYPESTORE = None


def nanoseconds(time_s: float) -> int:
    """Simulated time as integer nanoseconds, the stamp and the log time of a message."""
    return int(round(time_s * 1e9))


class RunMessages:
    """The messages of the rows of one run, by the columns it recorded."""

    def __init__(self, columns: list[str]) -> None:
        self.columns = list(columns)
        self.topics = topics_for(self.columns)
        self.names = {topic.name for topic in self.topics}
        self._index = {name: i for i, name in enumerate(self.columns)}
        self._types = typestore().types
        #: B of eq 14: the commanded wrench of the motor forces, tau = B f.
        self.allocation = allocation_matrix(NOMINAL)

    def topic(self, name: str) -> Topic:
        return next(t for t in self.topics if t.name == name)

    def _block(self, rows: np.ndarray, component: str, names: tuple[str, ...]) -> list[np.ndarray]:
        return [rows[:, self._index[f"{component}.{n}"]] for n in names]

    # ------------------------------------------------------------ message objects
    def _header(self, t_ns: int, frame: str):
        types = self._types
        sec, nanosec = divmod(t_ns, 1_000_000_000)
        return types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                                            frame_id=frame)

    def _vector(self, values) -> object:
        return self._types["geometry_msgs/msg/Vector3"](x=float(values[0]), y=float(values[1]), z=float(values[2]))

    def _pose(self, position, quaternion) -> object:
        types = self._types
        return types["geometry_msgs/msg/Pose"](
            position=types["geometry_msgs/msg/Point"](x=float(position[0]), y=float(position[1]),
                                                     z=float(position[2])),
            orientation=types["geometry_msgs/msg/Quaternion"](x=float(quaternion[0]), y=float(quaternion[1]),
                                                             z=float(quaternion[2]), w=float(quaternion[3])))

    def _pose_blocks(self, rows: np.ndarray, component: str, suffix: str = "") -> tuple[np.ndarray, np.ndarray]:
        x, y, z, roll, pitch, yaw = self._block(rows, component, tuple(n + suffix for n in POSE))
        return (np.column_stack(frames.world_to_enu(x, y, z)),
                np.column_stack(frames.attitude_to_enu_flu(roll, pitch, yaw)))

    def _odometry(self, rows: np.ndarray, component: str, child: str, times: list[int]) -> Iterator:
        types = self._types
        position, attitude = self._pose_blocks(rows, component)
        u, v, w, p, q, r = self._block(rows, component, VELOCITY)
        linear = np.column_stack(frames.body_to_flu(u, v, w))
        angular = np.column_stack(frames.body_to_flu(p, q, r))
        covariance = np.zeros((len(rows), 2, 36))
        if component == "estimator":
            # Pose covariance over (x, y, z, rotation about x, y, z) of ENU, twist over the
            # FLU body axes: a half-turn mapping only reorders the variances (north <-> east).
            px, py, pz, proll, ppitch, pyaw = self._block(rows, component, tuple(f"P_{n}" for n in POSE))
            pose_variances = np.column_stack([py, px, pz, proll, ppitch, pyaw])
            twist_variances = np.column_stack(self._block(rows, component, tuple(f"P_{n}" for n in VELOCITY)))
            covariance[:, 0, ::7] = pose_variances
            covariance[:, 1, ::7] = twist_variances
        for i, t_ns in enumerate(times):
            yield types["nav_msgs/msg/Odometry"](
                header=self._header(t_ns, WORLD_FRAME), child_frame_id=child,
                pose=types["geometry_msgs/msg/PoseWithCovariance"](pose=self._pose(position[i], attitude[i]),
                                                                  covariance=covariance[i, 0]),
                twist=types["geometry_msgs/msg/TwistWithCovariance"](
                    twist=types["geometry_msgs/msg/Twist"](linear=self._vector(linear[i]),
                                                           angular=self._vector(angular[i])),
                    covariance=covariance[i, 1]))

    def _transforms(self, rows: np.ndarray, times: list[int]) -> Iterator:
        types = self._types
        bodies = [("plant", BODY_FRAME)]
        if "/estimate/odometry" in self.names:
            bodies.append(("estimator", ESTIMATE_BODY_FRAME))
        poses = [(child, *self._pose_blocks(rows, component)) for component, child in bodies]
        for i, t_ns in enumerate(times):
            transforms = [types["geometry_msgs/msg/TransformStamped"](
                header=self._header(t_ns, WORLD_FRAME), child_frame_id=child,
                transform=types["geometry_msgs/msg/Transform"](
                    translation=self._vector(position[i]),
                    rotation=types["geometry_msgs/msg/Quaternion"](*(float(c) for c in attitude[i]))))
                for child, position, attitude in poses]
            yield types["tf2_msgs/msg/TFMessage"](transforms=transforms)

    def _wrenches(self, rows: np.ndarray, times: list[int]) -> Iterator:
        types = self._types
        tau = np.column_stack(self._block(rows, "controller", MOTORS)) @ self.allocation.T   # eq 14
        force = np.column_stack(frames.body_to_flu(*tau[:, :3].T))
        moment = np.column_stack(frames.body_to_flu(*tau[:, 3:].T))
        for i, t_ns in enumerate(times):
            yield types["geometry_msgs/msg/WrenchStamped"](
                header=self._header(t_ns, BODY_FRAME),
                wrench=types["geometry_msgs/msg/Wrench"](force=self._vector(force[i]), torque=self._vector(moment[i])))

    def _thrusts(self, rows: np.ndarray, times: list[int]) -> Iterator:
        types = self._types
        forces = np.column_stack(self._block(rows, "controller", MOTORS))
        layout = types["std_msgs/msg/MultiArrayLayout"](
            dim=[types["std_msgs/msg/MultiArrayDimension"](label=" ".join(MOTORS), size=len(MOTORS),
                                                           stride=len(MOTORS))], data_offset=0)
        for i in range(len(times)):
            yield types["std_msgs/msg/Float64MultiArray"](layout=layout, data=forces[i].copy())

    def _reference_poses(self, rows: np.ndarray, times: list[int]) -> list:
        types = self._types
        position, attitude = self._pose_blocks(rows, "guidance", "_d")
        return [types["geometry_msgs/msg/PoseStamped"](header=self._header(t_ns, WORLD_FRAME),
                                                       pose=self._pose(position[i], attitude[i]))
                for i, t_ns in enumerate(times)]

    def _errors(self, rows: np.ndarray, times: list[int]) -> Iterator:
        types = self._types
        truth = np.column_stack(frames.world_to_enu(*self._block(rows, "plant", ("x", "y", "z"))))
        desired = np.column_stack(frames.world_to_enu(*self._block(rows, "guidance", ("x_d", "y_d", "z_d"))))
        error = truth - desired
        for i, t_ns in enumerate(times):
            yield types["geometry_msgs/msg/Vector3Stamped"](header=self._header(t_ns, WORLD_FRAME),
                                                            vector=self._vector(error[i]))

    def _imu(self, rows: np.ndarray, times: list[int]) -> Iterator:
        types = self._types
        rates = np.column_stack(frames.body_to_flu(*self._block(rows, "plant", ("p_meas", "q_meas", "r_meas"))))
        attitude = np.column_stack(frames.attitude_to_enu_flu(
            *self._block(rows, "plant", ("roll_meas", "pitch_meas", "yaw_meas"))))
        unknown, absent = np.zeros(9), np.zeros(9)
        absent[0] = -1.0          # sensor_msgs/Imu: -1 in the first element, no such measurement
        for i, t_ns in enumerate(times):
            yield types["sensor_msgs/msg/Imu"](
                header=self._header(t_ns, BODY_FRAME),
                orientation=types["geometry_msgs/msg/Quaternion"](*(float(c) for c in attitude[i])),
                orientation_covariance=unknown, angular_velocity=self._vector(rates[i]),
                angular_velocity_covariance=unknown, linear_acceleration=self._vector((0.0, 0.0, 0.0)),
                linear_acceleration_covariance=absent)

    def _depth(self, rows: np.ndarray, times: list[int]) -> Iterator:
        types = self._types
        (depth,) = self._block(rows, "plant", ("z_meas",))
        for i, t_ns in enumerate(times):
            yield types["geometry_msgs/msg/PointStamped"](
                header=self._header(t_ns, WORLD_FRAME),
                point=types["geometry_msgs/msg/Point"](x=float("nan"), y=float("nan"), z=-float(depth[i])))

    def _dvl(self, rows: np.ndarray, times: list[int]) -> Iterator:
        types = self._types
        velocity = np.column_stack(frames.body_to_flu(*self._block(rows, "plant", ("dvl_u", "dvl_v", "dvl_w"))))
        for i, t_ns in enumerate(times):
            yield types["geometry_msgs/msg/Vector3Stamped"](header=self._header(t_ns, BODY_FRAME),
                                                            vector=self._vector(velocity[i]))

    # ------------------------------------------------------------------- rows
    def sample_rows(self, topic: Topic, rows: np.ndarray, before: float | None = None) -> np.ndarray:
        """Indices of ``rows`` where ``topic``'s sample counter rose (a new sample), against
        the row before (``before``: the counter's value before the block; None: no sample
        yet before the first row); the DVL's only with bottom lock."""
        counter = rows[:, self._index[topic.rate]]
        previous = np.concatenate([[0.0 if before is None else before], counter[:-1]])
        new = counter > previous
        if topic.name == "/dvl":
            new &= rows[:, self._index["plant.dvl_valid"]] > 0.5
        return np.flatnonzero(new)

    def messages(self, topic: Topic, rows: np.ndarray) -> Iterator[tuple[int, object]]:
        """(time in ns, message) of ``topic`` for every row of ``rows`` (a path: one message)."""
        times = [nanoseconds(t) for t in rows[:, 0]]
        if not times:
            return iter(())
        name = topic.name
        if name == "/reference/path":
            path = self._types["nav_msgs/msg/Path"](header=self._header(times[0], WORLD_FRAME),
                                                    poses=self._reference_poses(rows, times))
            return iter([(times[0], path)])
        made = {"/truth/odometry": lambda: self._odometry(rows, "plant", BODY_FRAME, times),
                "/estimate/odometry": lambda: self._odometry(rows, "estimator", ESTIMATE_BODY_FRAME, times),
                "/tf": lambda: self._transforms(rows, times),
                "/controller/wrench": lambda: self._wrenches(rows, times),
                "/controller/thrusts": lambda: self._thrusts(rows, times),
                "/reference/pose": lambda: iter(self._reference_poses(rows, times)),
                "/tracking/error": lambda: self._errors(rows, times),
                "/imu": lambda: self._imu(rows, times),
                "/depth": lambda: self._depth(rows, times),
                "/dvl": lambda: self._dvl(rows, times)}[name]()
        return zip(times, made)
