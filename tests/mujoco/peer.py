#!/usr/bin/env python3
"""MOCA's drivers over DDS (PyPI `cyclonedds`) with MuJoCo's physics behind them (plant.py), in
lock-step with `mocaman run --backend ros2` (trigger `JointStates`): per 1 ms step the peer
publishes the FT sensor's wrench, the base odometry (every 10 ms, the Robotnik driver's 100 Hz),
the wrist's motion capture (at the scenario's rate), the clamp switch and the gestures, then the
arm joint state, all stamped with the plant's clock; the backend runs one control cycle per joint
state and answers with the torque, the twist and the hand; the plant applies them for one step.
A step with no answer within 0.2 s is asked again with the same joint state.

Checks: `tree=SUCCESS` on the status topic before the scenario's duration, finite commands, the
clamp never pulled off (the worker's force or moment beyond the magnets'), nothing held at the
end, no Panda reflex (a joint beyond its speed or position limit).

Writes OUT/truth.json: the plant's ground truth at 100 Hz (the worker's wrench on the interface,
the held object, the clamp) and the run's figures, for analyze.py.

Usage: peer.py --scenario FILE [--out DIR] [--set NAME=VALUE]... [--codes]
Exit status 1 when a check fails, 2 on a bad scenario or parameter.
"""
import json
import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "ros2"))

from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.util import duration  # noqa: E402
import numpy as np  # noqa: E402

from plant import ARM, Params, Plant  # noqa: E402
from ron import RonError  # noqa: E402
from ros_msgs import (Bool, Drivers, Float64, Float64MultiArray, JointState, Odometry,  # noqa: E402
                      PoseStamped, String, Twist, WrenchStamped, stamp)
from scenario import load_scenario  # noqa: E402

CODES = {"fist": "3"}  # the Myo driver's code for a fist, as tests/ros2/carry.ron maps it


def args():
    a = sys.argv[1:]
    out = {"scenario": None, "out": None, "set": [], "codes": False}
    i = 0
    while i < len(a):
        if a[i] in ("--scenario", "--out", "--set") and i + 1 < len(a):
            if a[i] == "--set":
                out["set"].append(a[i + 1])
            else:
                out[a[i][2:]] = a[i + 1]
            i += 2
        elif a[i] == "--codes":
            out["codes"] = True
            i += 1
        else:
            sys.exit(f"usage: peer.py --scenario FILE [--out DIR] [--set NAME=VALUE]... [--codes] (got `{a[i]}`)")
    if out["scenario"] is None:
        sys.exit("usage: peer.py --scenario FILE [--out DIR] [--set NAME=VALUE]... [--codes]")
    return out


class Link:
    """The drivers' endpoints and the last commands received."""

    def __init__(self, codes):
        self.dp = DomainParticipant(0)
        self.io = Drivers(self.dp)
        self.ws = WaitSet(self.dp)
        self.ws.attach(ReadCondition(self.io.hand, SampleState.Any | ViewState.Any | InstanceState.Any))
        self.codes = codes
        self.tau, self.twist, self.hand = np.zeros(7), np.zeros(3), 0.0
        self.status, self.modes, self.success, self.failure = "", [], False, None
        self.bad = []
        self.switch_sent = None
        self.wrist_sent = None

    def take(self):
        """Drain the commands; returns how many torques, twists and hand closures arrived."""
        got = [0, 0, 0]
        for s in self.io.torque.take(N=50):
            if isinstance(s, Float64MultiArray):
                got[0] += 1
                if len(s.data) != 7 or not all(math.isfinite(v) for v in s.data):
                    self.bad.append(f"torque command {list(s.data)}")
                else:
                    self.tau = np.array(s.data)
        for s in self.io.twist.take(N=50):
            if isinstance(s, Twist):
                got[1] += 1
                tw = [s.linear.x, s.linear.y, s.angular.z]
                if all(math.isfinite(v) for v in tw):
                    self.twist = np.array(tw)
                else:
                    self.bad.append(f"twist command {tw}")
        for s in self.io.hand.take(N=50):
            if isinstance(s, Float64):
                got[2] += 1
                if math.isfinite(s.data):
                    self.hand = min(1.0, max(0.0, s.data))
        for s in self.io.status.take(N=50):
            if isinstance(s, String):
                self.status = s.data
                mode = s.data.split()[0]
                if not self.modes or self.modes[-1] != mode:
                    self.modes.append(mode)
                if "tree=SUCCESS" in s.data:
                    self.success = True
                elif "tree=FAILURE" in s.data:
                    self.failure = s.data
        return got

    def publish(self, x, step, joints_only=False):
        t, q, qd = x["t"], x["q"], x["qd"]
        io = self.io
        if not joints_only:
            ft = WrenchStamped(header=stamp(int(x["ft_t"])))
            f = ft.wrench
            f.force.x, f.force.y, f.force.z, f.torque.x, f.torque.y, f.torque.z = map(float, x["ft"])
            io.wrench.write(ft)
            if t % 10_000_000 == 0:  # the Robotnik driver's odometry, 100 Hz
                o = Odometry(header=stamp(t), child_frame_id="base_link")
                o.pose.pose.position.x, o.pose.pose.position.y = float(q[0]), float(q[1])
                o.pose.pose.orientation.z, o.pose.pose.orientation.w = math.sin(q[2] / 2), math.cos(q[2] / 2)
                c, s = math.cos(q[2]), math.sin(q[2])
                o.twist.twist.linear.x = float(c * qd[0] + s * qd[1])
                o.twist.twist.linear.y = float(-s * qd[0] + c * qd[1])
                o.twist.twist.angular.z = float(qd[2])
                io.odometry.write(o)
            w = x["wrist"]
            if w is not None and w[2] != self.wrist_sent:
                self.wrist_sent = w[2]
                p = PoseStamped(header=stamp(int(w[2])))
                p.pose.position.x, p.pose.position.y, p.pose.position.z = map(float, w[0])
                o = p.pose.orientation
                o.w, o.x, o.y, o.z = map(float, w[1])
                io.pose.write(p)
            if x["switch"] != self.switch_sent or step % 100 == 0:
                self.switch_sent = x["switch"]
                io.clamp.write(Bool(data=bool(x["switch"])))
            if x["gesture"] is not None:
                g = x["gesture"]
                io.gestures.write(String(data=CODES.get(g, g) if self.codes else g))
        io.joint_states.write(JointState(header=stamp(t), name=ARM, position=[float(v) for v in q[3:]],
                                         velocity=[float(v) for v in qd[3:]],
                                         effort=[float(v) for v in x["effort"]]))


def main():
    a = args()
    params = Params()
    try:
        scenario = load_scenario(a["scenario"])
        params.from_scenario(scenario)
        for s in a["set"]:
            params.set(s)
    except (RonError, ValueError) as e:
        print(f"mujoco peer: {e}", file=sys.stderr)
        sys.exit(2)
    plant = Plant(scenario, params)
    link = Link(a["codes"])
    duration_ns = int(scenario["duration_s"] * 1e9)
    rec = {"t": [], "coupling": [], "held": [], "clamp": [], "base": [], "ee": []}
    steps = asks = 0
    t_wall = time.time()
    t_first = None
    while plant.now_ns < duration_ns:
        x = plant.sense()
        if plant.now_ns % 10_000_000 == 0:
            tr = plant.truth()
            rec["t"].append(plant.now_ns * 1e-9)
            rec["coupling"].append([round(float(v), 5) for v in tr["coupling"]])
            rec["held"].append(tr["held"] is not None)
            rec["clamp"].append(tr["clamp"])
            rec["base"].append([round(float(v), 6) for v in x["q"][:3]])
            rec["ee"].append([round(float(v), 6) for v in tr["ee"]])
        link.publish(x, steps)
        got, tries = [0, 0, 0], 0
        while min(got) == 0:
            link.ws.wait(duration(milliseconds=200))
            got = [u + v for u, v in zip(got, link.take())]
            if min(got) == 0:
                tries += 1
                asks += 1
                if tries > 75:
                    link.bad.append(f"no answer at {plant.now_ns * 1e-9:.3f} s after {tries} asks")
                    break
                link.publish(x, steps, joints_only=tries % 2 == 1)
        if t_first is None:
            t_first = time.time()  # lock-step from the first answer (the backend's start-up apart)
        if link.bad and link.bad[-1].startswith("no answer"):
            break
        steps += 1
        if link.success or link.failure:
            break
        plant.step(link.tau, link.twist, link.hand)
        if plant.detached_at is not None:
            t, f, m = plant.detached_at
            link.bad.append(f"the clamp was pulled off at {t:.3f} s ({f:.1f} N, {m:.2f} N m)")
            break
    wall = time.time() - (t_first or t_wall)
    sim_s = plant.now_ns * 1e-9
    link.take()
    held = np.array(rec["held"], dtype=bool)
    coupling = np.array(rec["coupling"]).reshape(-1, 6)
    f_held = np.linalg.norm(coupling[held, :3], axis=1) if held.any() else np.zeros(1)
    figures = {
        "steps": steps, "sim_s": round(sim_s, 3), "wall_s": round(wall, 2),
        "real_time_factor": round(sim_s / wall, 3) if wall > 0 else None, "asks": asks,
        "success": link.success, "modes": link.modes, "last_status": link.status,
        "worker_force_held_n": {"mean": round(float(f_held.mean()), 3), "peak": round(float(f_held.max()), 3),
                                "z_mean": round(float(coupling[held, 2].mean()) if held.any() else 0.0, 3)},
        "worker_force_peak_n": round(float(np.linalg.norm(coupling[:, :3], axis=1).max()), 3),
        "max_torque_rate_cmd_nm_per_s": round(plant.max_torque_rate, 1),
        "reflexes": plant.reflexes, "detached": plant.detached_at, "held_at_end": plant.held is not None,
        "params": vars(params),
    }
    print(f"mujoco peer: {steps} lock-step steps, {sim_s:.3f} s simulated in {wall:.1f} s "
          f"({figures['real_time_factor']}x real time, {asks} steps asked again); "
          f"modes {' -> '.join(m[5:] for m in link.modes)}; last status `{link.status}`")
    print(f"mujoco peer: worker's force while holding: mean {figures['worker_force_held_n']['mean']:.2f} N, "
          f"peak {figures['worker_force_held_n']['peak']:.2f} N; peak over the run "
          f"{figures['worker_force_peak_n']:.2f} N; commanded torque rate up to "
          f"{plant.max_torque_rate:.0f} N m/s (libfranka limits it to {params.torque_rate_nm_per_s:.0f})")
    if a["out"]:
        os.makedirs(a["out"], exist_ok=True)
        with open(os.path.join(a["out"], "truth.json"), "w") as f:
            json.dump({"figures": figures, "series": rec}, f)
    if not link.success:
        link.bad.append(f"no tree=SUCCESS on the status topic (last `{link.status}`, failure {link.failure})")
    if plant.held is not None:
        link.bad.append("an object is still held at the end")
    if plant.reflexes:
        link.bad.append(f"Panda reflexes: {plant.reflexes[:3]}")
    if link.bad:
        print(f"FAILED: {link.bad[:5]}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
