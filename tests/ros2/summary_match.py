#!/usr/bin/env python3
"""The summary of a ROS 2 run against the simulator's summary of the same task and scenario.

The ROS 2 run's peer (sim_peer.py) runs the simulator's physics in lock-step, so the software half
of the summary (RunTracker, engine/runtime/src/track.rs) must tell the same story: the same
phases in order, each started by the same gesture, at the same time (within 20 ms: the drivers'
clock offsets) and with the same outcome; the same clamp events; the same properties watched and
violated (the run-time monitor's line); the same supervisor events in
order, each within 20 ms (a tree tick's phase against the 1 kHz cycle can move a tare by one tick),
their figures in parentheses aside (the FT's offsets and noise move a tare's force). The
forces measured differ by the FT's noise and clock offsets, and are not compared.

Usage: summary_match.py SIM_SUMMARY.txt ROS2_REPORT.txt
"""
import re
import sys

PHASE = re.compile(r"^  (\S+)\s+(-?[0-9.]+) s\s+(-?[0-9.]+) s\s+(\S+)\s.*\[(\w+|\?)\]$")


# Two tree periods (s), with room for the decimal times' float error.
TOL_S = 0.02 + 1e-6

def parse(path):
    text = open(path, encoding="utf-8").read().splitlines()
    first = next((l for l in text if l.startswith("task `")), None)
    if first is None:
        sys.exit(f"FAILED: {path}: no summary (no line `task ...`)")
    status = re.match(r"task `[^`]+`: (\w+)", first)
    phases = [m.groups() for m in map(PHASE.match, text) if m]
    clamp = next((l for l in text if l.startswith("clamp: ")), None)
    sup = next((l for l in text if l.startswith("supervisor: ")), "")
    props = next((l for l in text if l.startswith("properties: ")), None)
    events = [re.sub(r"\s*\([^()]*\)$", "", e.strip()) for e in sup[len("supervisor: "):].split(", ")]
    return status.group(1) if status else None, phases, clamp, events, props


def main():
    sim_path, ros_path = sys.argv[1], sys.argv[2]
    sim, ros = parse(sim_path), parse(ros_path)
    bad = []
    if sim[0] != ros[0]:
        bad.append(f"status: simulator {sim[0]}, ROS 2 {ros[0]}")
    if [p[0] for p in sim[1]] != [p[0] for p in ros[1]]:
        bad.append(f"phases: simulator {[p[0] for p in sim[1]]}, ROS 2 {[p[0] for p in ros[1]]}")
    for s, r in zip(sim[1], ros[1]):
        if s[3] != r[3] or s[4] != r[4]:
            bad.append(f"phase {s[0]}: started by {s[3]} [{s[4]}] in the simulator, {r[3]} [{r[4]}] on ROS 2")
        # Two tree periods (the tree's thread runs beside the control loop on ROS 2); the
        # printed times have 10 ms steps, so exactly 20 ms must pass (4.62 - 4.60 > 0.02 in floats).
        if abs(float(s[1]) - float(r[1])) > TOL_S:
            bad.append(f"phase {s[0]}: starts at {s[1]} s in the simulator, {r[1]} s on ROS 2")
    if sim[2] != ros[2]:
        bad.append(f"clamp: simulator `{sim[2]}`, ROS 2 `{ros[2]}`")
    # The task's properties, watched at every cycle on both backends by the same monitor.
    if sim[4] is None or sim[4] != ros[4]:
        bad.append(f"properties: simulator `{sim[4]}`, ROS 2 `{ros[4]}`")
    def timed(events):
        out = []
        for e in events:
            m = re.match(r"^(-?[0-9.]+) s (.*)$", e)
            out.append((float(m.group(1)), m.group(2)) if m else (None, e))
        return out

    sim_ev, ros_ev = timed(sim[3]), timed(ros[3])
    if [e[1] for e in sim_ev] != [e[1] for e in ros_ev]:
        bad.append(f"supervisor: simulator {sim[3]}, ROS 2 {ros[3]}")
    else:
        for (ts, name), (tr, _) in zip(sim_ev, ros_ev):
            if ts is None or tr is None or abs(ts - tr) > TOL_S:
                bad.append(f"supervisor: {name} at {ts} s in the simulator, {tr} s on ROS 2")
    for b in bad:
        print(f"FAILED: summary: {b}")
    if bad:
        sys.exit(1)
    print(f"summary: ROS 2 run as the simulator's: {ros[0]}, {len(ros[1])} phases "
          f"({', '.join(f'{p[0]} [{p[4]}]' for p in ros[1])}), {len(ros[3])} supervisor events")


if __name__ == "__main__":
    main()
