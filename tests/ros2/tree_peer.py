#!/usr/bin/env python3
"""The tree and the backend's health on the wire, as a ROS 2 tool reads them, over PyPI
`cyclonedds` (an independent DDS): `/mocaman/tree` and `/diagnostics`
(diagnostic_msgs/DiagnosticArray, decoded from their CDR) and the latched
`/mocaman/tree_description` (std_msgs/String, JSON).

Watch (during a run): subscribe to the tree and the diagnostics at once, and to the description
only once the first tree message has arrived, so that the description can only come from the
writer's transient-local history; record every message; end 1.5 s after the root finished
(SUCCESS or FAILURE), 1.5 s after the process PID ended, after 20 s without a message once some
came, or after S seconds.

  tree_peer.py --watch OUT.json [--seconds S] [--until-pid PID]

Check (after the run), against the run's report (its summary, `mocaman run` standard output):
- the description arrived, late-joined, and lists every node whose status came;
- every tree message's statuses are changes (each node's status differs from the last one seen
  for it, from IDLE), the level is ERROR exactly for FAILURE, the hardware id the node's name;
- the root's last status is the run's (`task ...: SUCCESS`); the root's children that ran, in the
  order they started, are the summary's phases, each starting (its `t_s`) within 20 ms of the
  summary's start and ending with the summary's outcome;
- `/diagnostics` came once per second of the robot's clock (stamps 1 s apart, within 5 ms), at
  least one per second of the run but the last, each with the statuses and fields named in
  docs/ros2.md (cycle time mean and max, missed cycles, rejected messages by reason, stale
  inputs, QoS mismatches, supervisor mode and fault); its counters never decrease and never
  exceed the report's.

  tree_peer.py --check OUT.json REPORT.txt

Check a silence (the drivers went silent mid-run): after the normal diagnostics, the control
loop's status (OK, or WARN on a machine whose stalls exceed the 1 ms period) turned `ERROR`,
`no control cycle for ... s`, the other statuses still there.

  tree_peer.py --check-silence OUT.json

Exit status 1 when a check fails.
"""
import json
import os
import re
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.util import duration

from ros_msgs import DiagnosticArray, String, reader

NODE = "mocaman"
LEVELS = {"RUNNING": 0, "SUCCESS": 0, "IDLE": 0, "FAILURE": 2}
CONTROL_KEYS = ["trigger", "cycles", "cycle time mean (us)", "cycle time max (us)", "missed cycles",
                "publish errors", "watchdog stops"]
INPUT_KEYS = ["accepted", "rejected", "lost"] + [f"rejected {r}" for r in (
    "WrongLength", "UnknownJoint", "MissingJoint", "NonFinite", "FromTheFuture", "OutOfOrder",
    "Stale", "UnknownGesture", "NotUnitQuaternion", "Undecodable", "Oversized", "Superseded",
    "SecondWriter")]
INPUTS = ["/franka/joint_states", "/robot/robotnik_base_control/odom", "/ft_sensor/wrench",
          "/moca/clamp_switch", "/myo/gesture", "/optitrack/wrist/pose"]
STAMPED = ["/franka/joint_states", "/robot/robotnik_base_control/odom", "/ft_sensor/wrench",
           "/optitrack/wrist/pose"]


def arg(name, default=None):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def as_dict(a):
    return {"stamp_ns": a.header.stamp.sec * 1_000_000_000 + a.header.stamp.nanosec,
            "wall_s": time.monotonic(),
            "status": [{"level": s.level, "name": s.name, "message": s.message,
                        "hardware_id": s.hardware_id,
                        "values": {kv.key: kv.value for kv in s.values}} for s in a.status]}


def watch(out, seconds, until_pid):
    dp = DomainParticipant(0)
    deep = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile,
               Policy.History.KeepLast(100))
    r_tree = reader(dp, "/mocaman/tree", DiagnosticArray, deep)
    r_diag = reader(dp, "/diagnostics", DiagnosticArray, deep)
    latched = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.TransientLocal,
                  Policy.History.KeepLast(1))
    r_desc = None
    # Ready: the readers exist. interop.sh starts the run only then, so that the tree's first
    # status change (at 0 s) is not published before anyone can read it.
    open(out + ".ready", "w", encoding="utf-8").close()
    got = {"tree": [], "diagnostics": [], "description": None, "description_after_tree": False}
    start = last = time.monotonic()
    finished = None
    while time.monotonic() - start < seconds:
        new = False
        for a in r_tree.take(N=100):
            if isinstance(a, DiagnosticArray):
                got["tree"].append(as_dict(a))
                new = True
                for s in a.status:
                    if "/" not in s.name and s.message in ("SUCCESS", "FAILURE") and finished is None:
                        finished = time.monotonic()
        for a in r_diag.take(N=100):
            if isinstance(a, DiagnosticArray):
                got["diagnostics"].append(as_dict(a))
                new = True
        if got["tree"] and r_desc is None:
            # Late: the description must come from the writer's history (transient local).
            r_desc = reader(dp, "/mocaman/tree_description", String, latched)
            got["description_after_tree"] = True
        if r_desc is not None:
            for s in r_desc.take(N=10):
                if isinstance(s, String):
                    got["description"] = s.data
        now = time.monotonic()
        if new:
            last = now
        if finished is not None and now - finished > 1.5:
            break
        if until_pid is not None and finished is None and not os.path.exists(f"/proc/{until_pid}"):
            finished = now
        if (got["tree"] or got["diagnostics"]) and now - last > 20:
            break
        time.sleep(0.01)
    json.dump(got, open(out, "w", encoding="utf-8"))
    print(f"tree peer: {len(got['tree'])} tree messages, {len(got['diagnostics'])} diagnostics, "
          f"description {'received' if got['description'] else 'MISSING'}")
    return 0


def summary_of(report):
    text = open(report, encoding="utf-8").read().splitlines()
    first = next(l for l in text if l.startswith("task `"))
    status = re.match(r"task `[^`]+`: (\w+)", first).group(1)
    phase = re.compile(r"^  (\S+)\s+(-?[0-9.]+) s\s+(-?[0-9.]+) s\s+(\S+)\s.*\[(\w+|\?)\]$")
    phases = [m.groups() for m in map(phase.match, text) if m]
    cycles = int(re.search(r"\): (\d+) cycles", "\n".join(text)).group(1))
    counts = {}
    for l in text:
        m = re.match(r"^  (\w+): (\d+) accepted", l)
        if m:
            counts[m.group(1)] = int(m.group(2))
    return status, phases, cycles, counts


def check(path, report):
    got = json.load(open(path, encoding="utf-8"))
    status, phases, cycles, counts = summary_of(report)
    bad = []
    # The description: late-joined, every node of the stream in it.
    if not got["description"]:
        bad.append("no tree description (transient local) for a subscriber that came late")
        desc = {"nodes": []}
    else:
        desc = json.loads(got["description"])
    paths = [n["path"] for n in desc["nodes"]]
    root = desc["nodes"][0] if desc["nodes"] else {"children": [], "path": ""}
    children = [paths[c] for c in root["children"]]
    # The tree stream: changes only, levels, hardware id.
    last = {}
    history = {}  # path -> [(status, t_s)]
    prev_stamp = 0
    for a in got["tree"]:
        if a["stamp_ns"] < prev_stamp:
            bad.append(f"tree stamps go back: {a['stamp_ns']} after {prev_stamp}")
        prev_stamp = a["stamp_ns"]
        if not a["status"]:
            bad.append("an empty tree message (nothing changed, yet published)")
        for s in a["status"]:
            name, msg = s["name"], s["message"]
            if name not in paths:
                bad.append(f"tree status for `{name}`, not in the description")
            if last.get(name, "IDLE") == msg:
                bad.append(f"`{name}` published {msg} again without a change")
            last[name] = msg
            if LEVELS.get(msg) != s["level"]:
                bad.append(f"`{name}` {msg} at level {s['level']}")
            if s["hardware_id"] != NODE:
                bad.append(f"`{name}` hardware id `{s['hardware_id']}`")
            if msg == "FAILURE" and "reason" not in s["values"]:
                bad.append(f"`{name}` FAILURE without a reason")
            history.setdefault(name, []).append((msg, float(s["values"].get("t_s", "nan"))))
    if last.get(root["path"]) != status:
        bad.append(f"the root's last status {last.get(root['path'])}, the run's {status}")
    started = sorted((next((t for m, t in history[c] if m == "RUNNING"), None), c)
                     for c in children if c in history and any(m == "RUNNING" for m, _ in history[c]))
    ran = [c.split("/")[-1] for _, c in started]
    if ran != [p[0] for p in phases]:
        bad.append(f"phases on the wire {ran}, in the summary {[p[0] for p in phases]}")
    for (t, c), p in zip(started, phases):
        if abs(t - float(p[1])) > 0.02 + 1e-6:  # two tree periods, float error aside
            bad.append(f"phase {p[0]} RUNNING at {t} s on the wire, {p[1]} s in the summary")
        if history[c][-1][0] != p[4]:
            bad.append(f"phase {p[0]} ended {history[c][-1][0]} on the wire, [{p[4]}] in the summary")
    # The diagnostics: once per second of the robot's clock, fields named.
    diags = got["diagnostics"]
    duration_s = float(re.search(r"after ([0-9.]+) s", open(report, encoding="utf-8").read()).group(1))
    if len(diags) < int(duration_s) - 1:
        bad.append(f"{len(diags)} diagnostics in a run of {duration_s} s")
    gaps = [(b["stamp_ns"] - a["stamp_ns"]) * 1e-9 for a, b in zip(diags, diags[1:])]
    off = [g for g in gaps if abs(g - 1.0) > 0.005]
    if off:
        bad.append(f"diagnostics not 1 s apart on the robot's clock: {off[:5]}")
    prev = {}
    for a in diags:
        by = {s["name"]: s for s in a["status"]}
        need = {f"{NODE}: control loop": CONTROL_KEYS, f"{NODE}: supervisor": ["mode", "fault", "stale inputs"],
                f"{NODE}: task": ["tree", "node"], f"{NODE}: dds": ["QoS mismatches", "two writers"]}
        for t in INPUTS:
            need[f"{NODE}: input {t}"] = INPUT_KEYS + (["age (ms)", "stale"] if t in STAMPED else [])
        for name, keys in need.items():
            if name not in by:
                bad.append(f"diagnostics without `{name}`")
                continue
            missing = [k for k in keys if k not in by[name]["values"]]
            if missing:
                bad.append(f"`{name}` without {missing}")
            if by[name]["hardware_id"] != NODE:
                bad.append(f"`{name}` hardware id `{by[name]['hardware_id']}`")
        for name, s in by.items():
            for k in ("cycles", "accepted"):
                if k in s["values"]:
                    v = int(s["values"][k])
                    if v < prev.get((name, k), 0):
                        bad.append(f"`{name}` {k} went down to {v}")
                    prev[(name, k)] = v
        sup = by.get(f"{NODE}: supervisor")
        if sup and (sup["level"] == 2) != sup["values"].get("mode", "").startswith("Fault("):
            bad.append(f"supervisor level {sup['level']} with mode {sup['values'].get('mode')}")
    if prev.get((f"{NODE}: control loop", "cycles"), 0) > cycles:
        bad.append(f"diagnostics count more cycles than the run's {cycles}")
    for role, n in counts.items():
        for t, r in zip(INPUTS, ["joint_states", "odometry", "wrench", "clamp_switch", "gestures", "human_pose"]):
            if r == role and prev.get((f"{NODE}: input {t}", "accepted"), 0) > n:
                bad.append(f"diagnostics count more {role} accepted than the run's {n}")
    for b in bad[:30]:
        print(f"FAILED: tree peer: {b}")
    if len(bad) > 30:
        print(f"FAILED: tree peer: ... and {len(bad) - 30} more")
    if bad:
        return 1
    wall = [b["wall_s"] - a["wall_s"] for a, b in zip(diags, diags[1:])]
    mean_wall = sum(wall) / len(wall) if wall else float("nan")
    last_control = next(s for s in diags[-1]["status"] if s["name"] == f"{NODE}: control loop")["values"]
    print(f"tree peer: the description late-joined ({len(paths)} nodes); {len(got['tree'])} tree messages, "
          f"changes only; root {status}; phases {', '.join(f'{p[0]} [{p[4]}]' for p in phases)} as in the "
          f"summary; {len(diags)} diagnostics 1 s apart on the robot's clock ({mean_wall:.2f} s apart on "
          f"the wall clock), the last: {last_control['cycles']} cycles, cycle time mean "
          f"{last_control['cycle time mean (us)']} us, max {last_control['cycle time max (us)']} us")
    return 0


def check_silence(path):
    diags = json.load(open(path, encoding="utf-8"))["diagnostics"]
    control = [next((s for s in a["status"] if s["name"] == f"{NODE}: control loop"), None) for a in diags]
    ok = [i for i, c in enumerate(control) if c and c["level"] in (0, 1)]
    silent = [i for i, c in enumerate(control)
              if c and c["level"] == 2 and c["message"].startswith("no control cycle for")]
    bad = []
    if not ok:
        bad.append("no diagnostics with the control loop OK or WARN before the silence")
    if not silent or (ok and silent[0] < ok[0]):
        bad.append(f"no control loop ERROR `no control cycle for ... s` after the silence: {[c and (c['level'], c['message']) for c in control[-5:]]}")
    elif len(diags[silent[0]]["status"]) != len(diags[ok[0]]["status"]):
        bad.append("the silent diagnostics lack statuses of the normal ones")
    for b in bad:
        print(f"FAILED: tree peer: {b}")
    if bad:
        return 1
    print(f"tree peer: the silence on /diagnostics: `{control[silent[0]]['message']}` (ERROR) after "
          f"{len(ok)} normal ones, {len(silent)} while silent")
    return 0


if __name__ == "__main__":
    if "--watch" in sys.argv:
        sys.exit(watch(arg("--watch"), float(arg("--seconds", "300")), arg("--until-pid")))
    if "--check-silence" in sys.argv:
        sys.exit(check_silence(arg("--check-silence")))
    if "--check" in sys.argv:
        i = sys.argv.index("--check")
        sys.exit(check(sys.argv[i + 1], sys.argv[i + 2]))
    sys.exit(__doc__)
