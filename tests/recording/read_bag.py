#!/usr/bin/env python3
"""Read a mocaman recording with PyPI `rosbags` (an independent rosbag2/MCAP reader) and decode
every message with its ROS 2 Jazzy type store. Fails if a message does not decode, a topic is
missing or empty, or the decoded values are implausible.

Usage: read_bag.py BAG_DIR [--expect-success] [--robot] [--expect-property NAME]...
  --robot: a recording of the robot (`--backend ros2`): /worker_force, the simulator's ground
  truth, must be there and empty
  --expect-property NAME: the run violated the task's property NAME: /mocaman/properties
  (std_msgs/String, written at the first violation) holds exactly one line `NAME at T s: ...`
  for it, and none for a property not named. Without it, the topic must not be there.
"""
import math
import sys
from pathlib import Path

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

PROPERTIES = "/mocaman/properties"
EXPECTED = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/ft_sensor/wrench": "geometry_msgs/msg/WrenchStamped",
    "/interaction_force": "geometry_msgs/msg/WrenchStamped",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/ee_pose": "geometry_msgs/msg/PoseStamped",
    "/ee_pose_desired": "geometry_msgs/msg/PoseStamped",
    "/human_wrist": "geometry_msgs/msg/PoseStamped",
    "/base_pose": "geometry_msgs/msg/PoseStamped",
    "/arm_torque_cmd": "std_msgs/msg/Float64MultiArray",
    "/supervisor/mode": "std_msgs/msg/String",
    "/tree/active_node": "std_msgs/msg/String",
    "/controller/gains": "std_msgs/msg/Float64MultiArray",
    "/worker_force": "geometry_msgs/msg/WrenchStamped",
}


def main():
    bag = Path(sys.argv[1])
    store = get_typestore(Stores.ROS2_JAZZY)
    counts = {t: 0 for t in EXPECTED}
    modes = set()
    last_stamp = {}
    want_props = sorted(a for k, a in zip(sys.argv, sys.argv[1:]) if k == "--expect-property")
    props = []
    with Reader(bag) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        for t, ty in EXPECTED.items():
            assert topics.get(t) == ty, f"{t}: {topics.get(t)} != {ty}"
        if want_props:
            assert topics.get(PROPERTIES) == "std_msgs/msg/String", f"{PROPERTIES}: {topics.get(PROPERTIES)}"
        else:
            assert PROPERTIES not in topics, f"{PROPERTIES} recorded, but no violation was expected"
        counts[PROPERTIES] = 0
        for conn, stamp, raw in reader.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype)
            counts[conn.topic] += 1
            assert stamp >= last_stamp.get(conn.topic, -1), f"{conn.topic}: time goes back"
            last_stamp[conn.topic] = stamp
            if conn.topic == "/joint_states":
                assert len(msg.name) == 10 and len(msg.position) == 10 and all(math.isfinite(x) for x in msg.position)
                assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == stamp
            elif conn.topic == "/ee_pose":
                q = msg.pose.orientation
                assert abs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0) < 1e-9
            elif conn.topic == "/supervisor/mode":
                modes.add(msg.data.split("(")[0])
            elif conn.topic == "/controller/gains":
                assert len(msg.data) == 26 and all(math.isfinite(x) and x >= 0 for x in msg.data)
            elif conn.topic == "/arm_torque_cmd":
                assert len(msg.data) == 7 and all(abs(x) <= 87.0 for x in msg.data)
            elif conn.topic == PROPERTIES:
                props.append((stamp, msg.data))
    # Each violated property once.
    names = sorted(line.split(" at ")[0] for _, line in props)
    assert names == want_props, f"{PROPERTIES}: {names}, expected {want_props}: {props}"
    counts.pop(PROPERTIES)
    truth_only = {"/worker_force"} if "--robot" in sys.argv else set()
    for t, n in counts.items():
        if t in truth_only:
            assert n == 0, f"{t}: a robot's recording has no ground truth, found {n} messages"
        else:
            assert n > 0, f"{t}: no messages"
    total = sum(counts.values())
    if "--expect-success" in sys.argv:
        assert {"Autonomous", "Conjoined", "Hold"} <= modes, modes
    print(f"rosbags: {bag}: {len(counts)} topics, {total} messages decoded, modes {sorted(modes)}"
          + (f", violated: {', '.join(names)}" if names else ""))


if __name__ == "__main__":
    main()
