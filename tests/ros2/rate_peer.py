#!/usr/bin/env python3
"""A fast robot over DDS for the benchmarks (PyPI `cyclonedds`): a robot at rest, its arm joint
state, odometry and wrench stamped with the wall clock.

- `--rate-s S`: publishes all three at 1 kHz for S seconds (paced on the wall clock) and counts
  the torque commands it receives; prints `published N, received M torque commands`.
- `--pingpong N`: N times, publishes the wrench, the odometry and then the joint state, and waits
  for the next torque command; prints the round trip's median and p99 (us). Against
  `mocaman run --backend ros2` with trigger `JointStates` this is one full control cycle plus two
  DDS hops; against `examples/echo` it is the two hops alone.

Usage: rate_peer.py (--rate-s S | --pingpong N) [--skip K]
"""
import math
import sys
import time

from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import DomainParticipant
from cyclonedds.util import duration

from ros_msgs import (SENSOR, Float64MultiArray, JointState, Odometry, WrenchStamped, reader, stamp,
                      writer)

Q_ARM = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
NAMES = [f"panda_joint{i}" for i in range(1, 8)]


def main():
    dp = DomainParticipant(0)

    # Only the torque is read: the twist and hand commands then have no reader to load.
    w_js = writer(dp, "/franka/joint_states", JointState, SENSOR)
    w_odom = writer(dp, "/robot/robotnik_base_control/odom", Odometry, SENSOR)
    w_ft = writer(dp, "/ft_sensor/wrench", WrenchStamped, SENSOR)
    r_tau = reader(dp, "/effort_controller/commands", Float64MultiArray)
    ws = WaitSet(dp)
    ws.attach(ReadCondition(r_tau, SampleState.Any | ViewState.Any | InstanceState.Any))

    def publish(now):
        ft = WrenchStamped(header=stamp(now))
        ft.wrench.force.z = 4.6
        ft.wrench.torque.x = 0.48
        w_ft.write(ft)
        w_odom.write(Odometry(header=stamp(now), child_frame_id="base_link"))
        w_js.write(JointState(header=stamp(now), name=NAMES, position=Q_ARM, velocity=[0.0] * 7,
                              effort=[0.0] * 7))

    def received():
        n = 0
        for s in r_tau.take(N=200):
            if isinstance(s, Float64MultiArray):
                n += 1
        return n

    if "--rate-s" in sys.argv:
        seconds = float(sys.argv[sys.argv.index("--rate-s") + 1])
        period = 1e-3
        start = time.perf_counter()
        k = got = 0
        late = 0
        while True:
            target = start + k * period
            now = time.perf_counter()
            if now - start > seconds:
                break
            if target - now > 3e-4:
                time.sleep(target - now - 2e-4)
            while time.perf_counter() < target:
                pass
            if time.perf_counter() - target > 1e-3:
                late += 1
            publish(time.time_ns())
            k += 1
            got += received()
        t_end = time.time()
        while time.time() - t_end < 1.0:
            got += received()
            time.sleep(0.01)
        print(f"rate peer (cyclonedds): published {k} joint states, odometry and wrenches at 1 kHz "
              f"({late} sent more than 1 ms late), received {got} torque commands")
        return
    n = int(sys.argv[sys.argv.index("--pingpong") + 1])
    skip = int(sys.argv[sys.argv.index("--skip") + 1]) if "--skip" in sys.argv else 200
    rtts = []
    k = 0
    t_last = time.time_ns()
    while len(rtts) < n + skip:
        received()
        now = max(time.time_ns(), t_last + 1_000_000)  # stamps at least 1 ms apart
        t_last = now
        t0 = time.perf_counter()
        publish(now)
        ok = False
        while time.perf_counter() - t0 < 0.5:
            ws.wait(duration(milliseconds=100))
            if received() > 0:
                ok = True
                break
        k += 1
        if ok:
            rtts.append((time.perf_counter() - t0) * 1e6)
        while time.perf_counter() - t0 < 1e-3:
            pass  # at most 1 kHz
    rtts = sorted(rtts[skip:])
    med = rtts[len(rtts) // 2]
    p99 = rtts[min(len(rtts) - 1, math.ceil(len(rtts) * 0.99) - 1)]
    print(f"pingpong (cyclonedds): {len(rtts)} round trips ({k} sent): median {med:.0f} us, p99 {p99:.0f} us")


if __name__ == "__main__":
    main()
