#!/usr/bin/env python3
"""The robot over DDS, played by PyPI `cyclonedds` (an independent DDS) with the simulator's
physics behind a pipe (engine/ros2/examples/sim_bridge.rs). Lock-step: for each 1 ms step the
peer publishes the wrench, odometry, wrist pose, clamp switch and gestures, then the arm joint
state, all stamped with the simulator's clock; `mocaman run --backend ros2` (trigger
`JointStates`) runs one control cycle per joint state and answers with the torque, the twist and
the hand; the peer hands those to the physics and steps. A step with no answer within 0.2 s is
asked again with the same joint state (the backend then repeats its last command).

Checks: the status topic reports `tree=SUCCESS` before the scenario's duration, every command is
finite, the clamp was never pulled off, no object is held at the end. With `--stall-at S` the
peer stops publishing at simulated time S and checks instead that the base is commanded a zero
twist within the base's own 0.5 s watchdog (the backend's watchdog publishes it).

Then, with `--interrupt PID`, it sends the backend SIGINT (Ctrl-C) and checks that the last torque
command is zero, reached from the last command before the silence (at least 2 N m: mid-carry)
within the Panda's torque-rate limit: no joint's torque changes by more than 1 N m from one 1 ms
command to the next.

With `--expect-failure` (a seeded bug run over DDS) the status topic must report `tree=FAILURE`
instead, and an object may still be held at the end.

Usage: sim_peer.py --bridge BIN --scenario FILE [--codes] [--expect-failure] [--stall-at S [--interrupt PID]]
Exit status 1 when a check fails.
"""
import collections
import json
import math
import os
import signal
import subprocess
import sys
import time

from cyclonedds.core import ReadCondition, SampleState, ViewState, InstanceState, WaitSet
from cyclonedds.domain import DomainParticipant
from cyclonedds.util import duration

from ros_msgs import (Bool, Drivers, Float64, Float64MultiArray, JointState, Odometry, PoseStamped,
                      String, Twist, WrenchStamped, stamp)

CODES = {"fist": "3"}  # the driver code tests/ros2/carry.ron maps back to the gesture


def arg(name, default=None):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def main():
    bridge = subprocess.Popen([arg("--bridge"), arg("--scenario")], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True, bufsize=1)
    stall_at = float(arg("--stall-at", "inf"))
    # The drivers' clocks: each stamps with its own, offset from the joint states' (us). Every
    # clock reads the simulated time plus 1 s, so that no driver behind the joint states stamps
    # a time before 0 at the start (ROS times are not negative).
    epoch = 1_000_000_000
    ft_off = epoch + int(float(arg("--ft-offset-us", "0")) * 1000)
    odom_off = epoch + int(float(arg("--odom-offset-us", "0")) * 1000)
    pose_off = epoch + int(float(arg("--pose-offset-us", "0")) * 1000)
    dp = DomainParticipant(0)

    d = Drivers(dp, torque_depth=1000)
    w_js, w_odom, w_ft, w_clamp = d.joint_states, d.odometry, d.wrench, d.clamp
    w_gest, w_pose = d.gestures, d.pose
    r_tau, r_twist, r_hand, r_status = d.torque, d.twist, d.hand, d.status
    ws = WaitSet(dp)
    ws.attach(ReadCondition(r_hand, SampleState.Any | ViewState.Any | InstanceState.Any))

    names = [f"panda_joint{i}" for i in range(1, 8)]
    act = {"tau": [0.0] * 7, "twist": [0.0] * 3, "hand": 0.0}
    last = {"wrist_t": None, "switch": None}
    status = {"last": "", "success": False, "failure": None, "modes": []}
    bad = []
    steps = asks = 0
    recent = collections.deque(maxlen=200)  # |twist| commanded over the last 200 steps
    t_wall = time.time()
    d = {}
    taus = []  # every torque command, in order, once `taus` holds the one before Ctrl-C

    def take_commands():
        got = [0, 0, 0]
        for s in r_tau.take(N=50):
            if isinstance(s, Float64MultiArray):
                got[0] += 1
                if len(s.data) != 7 or not all(math.isfinite(v) for v in s.data):
                    bad.append(f"torque {s.data}")
                act["tau"] = list(s.data)
                if taus:
                    taus.append(act["tau"])
        for s in r_twist.take(N=50):
            if isinstance(s, Twist):
                got[1] += 1
                act["twist"] = [s.linear.x, s.linear.y, s.angular.z]
        for s in r_hand.take(N=50):
            if isinstance(s, Float64):
                got[2] += 1
                act["hand"] = s.data
        for s in r_status.take(N=50):
            if isinstance(s, String):
                status["last"] = s.data
                mode = s.data.split()[0]
                if not status["modes"] or status["modes"][-1] != mode:
                    status["modes"].append(mode)
                if "tree=SUCCESS" in s.data:
                    status["success"] = True
                elif "tree=FAILURE" in s.data:
                    status["failure"] = s.data
        return got

    def publish_state(d, joints_only=False):
        t = d["t"]
        q, qd = d["q"], d["qd"]
        if not joints_only:
            ft = WrenchStamped(header=stamp(d["ft_t"] + ft_off))
            f = d["ft"]
            ft.wrench.force.x, ft.wrench.force.y, ft.wrench.force.z = f[0], f[1], f[2]
            ft.wrench.torque.x, ft.wrench.torque.y, ft.wrench.torque.z = f[3], f[4], f[5]
            w_ft.write(ft)
            odom = Odometry(header=stamp(t + odom_off), child_frame_id="base_link")
            odom.pose.pose.position.x, odom.pose.pose.position.y = q[0], q[1]
            odom.pose.pose.orientation.z = math.sin(q[2] / 2)
            odom.pose.pose.orientation.w = math.cos(q[2] / 2)
            c, s = math.cos(q[2]), math.sin(q[2])
            odom.twist.twist.linear.x = c * qd[0] + s * qd[1]  # body frame
            odom.twist.twist.linear.y = -s * qd[0] + c * qd[1]
            odom.twist.twist.angular.z = qd[2]
            w_odom.write(odom)
            if d["wrist"] is not None and d["wrist"][7] != last["wrist_t"]:
                x, y, z, qw, qx, qy, qz, wt = d["wrist"]
                last["wrist_t"] = wt
                p = PoseStamped(header=stamp(int(wt) + pose_off))
                p.pose.position.x, p.pose.position.y, p.pose.position.z = x, y, z
                o = p.pose.orientation
                o.w, o.x, o.y, o.z = qw, qx, qy, qz
                w_pose.write(p)
            if d["switch"] != last["switch"] or steps % 100 == 0:
                last["switch"] = d["switch"]
                w_clamp.write(Bool(data=d["switch"]))
            if d["gesture"] is not None and "--codes" in sys.argv:
                w_gest.write(String(data=CODES.get(d["gesture"], d["gesture"])))
            elif d["gesture"] is not None:
                w_gest.write(String(data=d["gesture"]))
        w_js.write(JointState(header=stamp(epoch + t), name=names, position=q[3:], velocity=qd[3:],
                              effort=[0.0] * 7))

    while True:
        d = json.loads(bridge.stdout.readline())
        if d.get("end"):
            break
        if d["detached"]:
            bad.append(f"the clamp was pulled off at {d['t'] * 1e-9:.3f} s")
            break
        if d["t"] * 1e-9 >= stall_at:
            break
        publish_state(d)
        got = [0, 0, 0]
        tries = 0
        while min(got) == 0:
            ws.wait(duration(milliseconds=200))
            g = take_commands()
            got = [a + b for a, b in zip(got, g)]
            if min(got) == 0:
                tries += 1
                asks += 1
                if tries > 50:
                    bad.append(f"no answer at {d['t'] * 1e-9:.3f} s after {tries} asks")
                    break
                publish_state(d, joints_only=tries % 2 == 1)
        if bad and bad[-1].startswith("no answer"):
            break
        steps += 1
        recent.append(max(abs(v) for v in act["twist"]))
        if status["success"] or status["failure"]:
            break
        bridge.stdin.write(json.dumps(act) + "\n")
    sim_s = d.get("t", 0) * 1e-9
    wall = time.time() - t_wall
    if stall_at != float("inf"):
        # Silence: the backend's watchdog must command a zero twist well within 0.5 s.
        t_stop = time.time()
        zero_after = None
        while time.time() - t_stop < 2.0:
            for s in r_twist.take(N=50):
                if isinstance(s, Twist) and s.linear.x == 0.0 and s.linear.y == 0.0 and s.angular.z == 0.0:
                    if zero_after is None and time.time() - t_stop > 0.01:
                        zero_after = time.time() - t_stop
            take_commands()
            time.sleep(0.002)
        moving = max(recent, default=0.0)
        # Then Ctrl-C: the backend must leave the robot commanded to stop (zero twist, zero
        # torque), the torque ramped there within the Panda's rate limit (1000 N m/s: 1 N m per
        # 1 ms command) from the last command before the silence (mid-carry), never a step.
        final = {"tau": None, "status": None}
        pid = arg("--interrupt")
        if pid is not None:
            take_commands()
            taus.append(act["tau"])
            os.kill(int(pid), signal.SIGINT)
            t_int = time.time()
            while time.time() - t_int < 3.0:
                take_commands()
                final["status"] = status["last"]
                time.sleep(0.005)
            final["tau"] = taus[-1] if len(taus) > 1 else None
            steps_nm = [max(abs(a - b) for a, b in zip(x, y)) for x, y in zip(taus, taus[1:])]
            final["from"] = max(abs(v) for v in taus[0])
            final["step"] = max(steps_nm, default=float("nan"))
        print(f"sim peer (cyclonedds): stalled at {sim_s:.3f} s, the base commanded up to {moving:.3f} in the last 0.2 s; "
              f"zero twist after {zero_after:.3f} s of silence; after Ctrl-C: torque {final['tau']} "
              f"(from {final.get('from', float('nan')):.2f} N m in {len(taus) - 1} commands, "
              f"largest step {final.get('step', float('nan')):.3f} N m), "
              f"status `{final['status']}`" if zero_after is not None else
              f"sim peer (cyclonedds): stalled at {sim_s:.3f} s; no zero twist")
        bridge.stdin.close()
        bridge.wait()
        if zero_after is None or zero_after >= 0.5:
            print(f"FAILED: no zero twist within 0.5 s of silence ({zero_after})", file=sys.stderr)
            sys.exit(1)
        if moving < 1e-3:
            print("FAILED: the base was not moving when the peer went silent: nothing shown", file=sys.stderr)
            sys.exit(1)
        if pid is not None and (final["tau"] is None or any(v != 0.0 for v in final["tau"])):
            print(f"FAILED: after Ctrl-C the last torque is {final['tau']}, not zero", file=sys.stderr)
            sys.exit(1)
        if pid is not None and final["from"] < 2.0:
            print(f"FAILED: the torque before Ctrl-C was {final['from']:.2f} N m: no ramp shown", file=sys.stderr)
            sys.exit(1)
        if pid is not None and not final["step"] <= 1.0 + 1e-9:
            print(f"FAILED: after Ctrl-C the torque stepped by {final['step']:.3f} N m in one command "
                  "(the rate limit: 1 N m per 1 ms command)", file=sys.stderr)
            sys.exit(1)
        return
    take_commands()
    print(f"sim peer (cyclonedds): {steps} lock-step steps, {sim_s:.3f} s simulated in {wall:.1f} s "
          f"({asks} steps asked again); modes {' -> '.join(m[5:] for m in status['modes'])}; "
          f"held at the end: {d.get('held')}; last status `{status['last']}`")
    bridge.stdin.close()
    bridge.wait()
    if "--expect-failure" in sys.argv:
        if status["success"] or not status["failure"]:
            bad.append(f"no tree=FAILURE on the status topic (last `{status['last']}`)")
    else:
        if not status["success"]:
            bad.append(f"no tree=SUCCESS on the status topic (last `{status['last']}`, failure {status['failure']})")
        if d.get("held"):
            bad.append("an object is still held at the end")
    if bad:
        print(f"FAILED: {bad[:5]}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
