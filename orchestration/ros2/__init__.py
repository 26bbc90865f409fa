"""The toolkit's ROS 2 boundary: runs as ROS 2 messages (rosbag2 MCAP files, a live
Foxglove view) and a ROS 2 controller node in the loop over DDS (docs/ros2.md).

Nothing here needs a ROS installation: the messages are serialised with rosbags' type
store, the DDS traffic goes through the cyclonedds Python binding.  Frames are
converted from the toolkit's NED/FRD to ROS's ENU/FLU in fmus/common/ros_frames.py
only (the ROS 2 proxy FMU ships it too).
"""
