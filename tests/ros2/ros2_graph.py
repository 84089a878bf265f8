#!/usr/bin/env python3
"""ROS 2's own view of mocaman's node: rclpy (ROS 2 Jazzy from PyPI, with its default middleware
rmw_fastrtps_cpp on Fast DDS 2.14) is asked what `ros2 node list --enclaves` and
`ros2 node info` ask: the nodes with their namespaces and enclaves
(`get_node_names_and_namespaces_with_enclaves`), then the node's publishers and subscriptions
with their types. mocaman's node must be listed, in enclave `/`, with every topic of the
default configuration (docs/ros2.md's table) under its type. The answers come from ROS 2's
graph cache: the participant's USER_DATA (`enclave=/;`) and the `ros_discovery_info` topic.

Usage: ros2_graph.py [--seconds S]  (waits up to S, default 8, for the graph to settle)
Exit status 1 when a check fails.
"""
import sys
import time

import rclpy

NODE, NAMESPACE, ENCLAVE = "mocaman", "/", "/"
PUBLISHES = {
    "/effort_controller/commands": "std_msgs/msg/Float64MultiArray",
    "/robot/robotnik_base_control/cmd_vel": "geometry_msgs/msg/Twist",
    "/softhand/closure": "std_msgs/msg/Float64",
    "/mocaman/status": "std_msgs/msg/String",
    "/mocaman/tree": "diagnostic_msgs/msg/DiagnosticArray",
    "/mocaman/tree_description": "std_msgs/msg/String",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}
SUBSCRIBES = {
    "/franka/joint_states": "sensor_msgs/msg/JointState",
    "/robot/robotnik_base_control/odom": "nav_msgs/msg/Odometry",
    "/ft_sensor/wrench": "geometry_msgs/msg/WrenchStamped",
    "/moca/clamp_switch": "std_msgs/msg/Bool",
    "/myo/gesture": "std_msgs/msg/String",
    "/optitrack/wrist/pose": "geometry_msgs/msg/PoseStamped",
}


def problems(node):
    """What is wrong with ROS 2's view of mocaman's node now (empty: nothing)."""
    listed = node.get_node_names_and_namespaces_with_enclaves()
    ours = [(n, ns, e) for n, ns, e in listed if n == NODE and ns == NAMESPACE]
    if not ours:
        return [f"node {NAMESPACE}{NODE} not listed (listed: {listed})"]
    out = []
    if ours[0][2] != ENCLAVE:
        out.append(f"node {NODE} in enclave `{ours[0][2]}`, expected `{ENCLAVE}`")
    for what, expected, got in [
        ("publishes", PUBLISHES, node.get_publisher_names_and_types_by_node(NODE, NAMESPACE)),
        ("subscribes to", SUBSCRIBES, node.get_subscriber_names_and_types_by_node(NODE, NAMESPACE)),
    ]:
        got = dict((topic, types) for topic, types in got)
        for topic, ty in expected.items():
            if got.get(topic) != [ty]:
                out.append(f"node {NODE} {what} {topic} as {got.get(topic)}, expected [{ty}]")
    return out


def main():
    seconds = float(sys.argv[sys.argv.index("--seconds") + 1]) if "--seconds" in sys.argv else 8.0
    rclpy.init()
    node = rclpy.create_node("mocaman_graph_check")
    start = time.monotonic()
    found = ["nothing checked"]
    # Discovery settles within a second; the loop ends as soon as the view is right.
    while time.monotonic() - start < seconds:
        rclpy.spin_once(node, timeout_sec=0.1)
        found = problems(node)
        if not found:
            break
    listed = node.get_node_names_and_namespaces_with_enclaves()
    print(f"ROS 2 ({rclpy.get_rmw_implementation_identifier()}) lists: {listed}")
    node.destroy_node()
    rclpy.shutdown()
    if found:
        for p in found:
            print(f"FAILED: {p}")
        return 1
    print(f"ROS 2 lists node {NAMESPACE}{NODE} in enclave {ENCLAVE} with its "
          f"{len(PUBLISHES)} publications and {len(SUBSCRIBES)} subscriptions, typed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
