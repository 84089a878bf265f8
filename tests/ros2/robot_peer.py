#!/usr/bin/env python3
"""A peer playing MOCA's drivers over DDS with PyPI `cyclonedds` (an independent DDS: Eclipse
Cyclone DDS, the default RMW of several ROS 2 releases), with ROS 2's type names
(`pkg::msg::dds_::Type_`), topic mangling (`rt/...`) and XCDR1: it publishes joint states,
odometry, the FT wrench, the clamp switch, gestures (as a driver code, mapped in the
configuration, and by name) and the wrist pose at 100 Hz, mixing in malformed messages (wrong
array lengths, an unknown joint, NaN, old and out-of-order stamps, a stamp from the future, an
unknown gesture, a non-unit quaternion) and a second clamp-switch writer with a QoS the
configuration does not accept; it subscribes to the torque, twist, hand and status
topics and checks what arrives. Exit status 1 when a check fails.

Usage: robot_peer.py [--seconds S]
"""
import math
import sys
import time

from cyclonedds.domain import DomainParticipant

from ros_msgs import (SENSOR, Bool, Drivers, Float64, Float64MultiArray, JointState,
                      Odometry, PoseStamped, String, Twist, WrenchStamped, stamp, writer)


def main():
    seconds = float(sys.argv[sys.argv.index("--seconds") + 1]) if "--seconds" in sys.argv else 6.0
    sensor = SENSOR
    dp = DomainParticipant(0)

    d = Drivers(dp)
    w_js, w_odom, w_ft, w_clamp = d.joint_states, d.odometry, d.wrench, d.clamp
    w_gest, w_pose = d.gestures, d.pose
    r_tau, r_twist, r_hand, r_status = d.torque, d.twist, d.hand, d.status
    # A second switch driver with a QoS the configuration does not expect (best effort where the
    # link subscribes reliably): DDS matches nothing, and the link must report it.
    # (Its own participant: one participant's topic has one QoS.)
    dp_be = DomainParticipant(0)
    w_clamp_be = writer(dp_be, "/moca/clamp_switch", Bool, sensor)

    names = [f"panda_joint{i}" for i in range(1, 8)]
    got = {"tau": 0, "twist": 0, "hand": 0, "status": 0}
    bad = []
    t0 = time.time()
    k = 0
    # Let discovery finish before the malformed messages (best-effort ones sent earlier are lost).
    while time.time() - t0 < seconds:
        k += 1
        now = time.time_ns()
        js = JointState(header=stamp(now), name=names + ["panda_finger_joint1"],
                        position=[0.1 * i for i in range(8)], velocity=[0.0] * 8, effort=[0.0] * 8)
        odom = Odometry(header=stamp(now), child_frame_id="base_link")
        odom.pose.pose.position.x = 0.01 * k
        ft = WrenchStamped(header=stamp(now))
        ft.wrench.force.z = -4.6
        pose = PoseStamped(header=stamp(now))
        pose.pose.position.x = 0.6
        phase = k % 50
        if k > 100 and phase == 10:
            js = JointState(header=stamp(now), name=names, position=[0.0] * 7, velocity=[0.0] * 6)
        elif k > 100 and phase == 20:
            js = JointState(header=stamp(now), name=names[:6] + ["panda_joint9"], position=[0.0] * 7, velocity=[0.0] * 7)
        elif k > 100 and phase == 30:
            js.position[2] = math.nan
            ft.wrench.torque.x = math.inf
        elif k > 100 and phase == 40:
            js.header = stamp(now - 50_000_000)  # older than the last: out of order
            odom.header = stamp(now + 500_000_000)  # from the future
            pose.pose.orientation.w = 2.0  # not a unit quaternion
        elif k > 100 and phase == 45:
            # After a 40 ms pause: newer than the last accepted, older than the 5 ms watchdog.
            js.header = stamp(now - 20_000_000)
        if not (k > 100 and 41 <= phase <= 44):
            w_js.write(js)
        w_odom.write(odom)
        w_ft.write(ft)
        w_pose.write(pose)
        if k % 20 == 0:
            w_clamp.write(Bool(data=True))
            w_clamp_be.write(Bool(data=False))
        if k > 100 and k % 60 == 0:
            w_gest.write(String(data="3"))  # a driver code: fist in the configuration
            w_gest.write(String(data="fist"))
            w_gest.write(String(data="thumbs_up"))  # unknown
        for s in r_tau.take(N=100):
            if not isinstance(s, Float64MultiArray):
                continue  # the writer's end (an invalid sample carrying no data)
            got["tau"] += 1
            if len(s.data) != 7 or not all(math.isfinite(v) for v in s.data):
                bad.append(f"torque {s.data}")
        for s in r_twist.take(N=100):
            if not isinstance(s, Twist):
                continue
            got["twist"] += 1
            if abs(s.linear.x - 0.1) > 1e-12:
                bad.append(f"twist {s}")
        for s in r_hand.take(N=100):
            if not isinstance(s, Float64):
                continue
            got["hand"] += 1
        for s in r_status.take(N=100):
            if not isinstance(s, String):
                continue
            got["status"] += 1
            if not s.data.startswith("mode="):
                bad.append(f"status {s.data}")
        time.sleep(0.01)
    print(f"robot peer (cyclonedds): received {got}")
    if bad or min(got.values()) < 50:
        print(f"FAILED: {bad[:5]} {got}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
