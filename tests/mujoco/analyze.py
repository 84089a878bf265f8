#!/usr/bin/env python3
"""The carry-quality figures of a run, from its recording (PyPI `rosbags`), the same way for a
run on MuJoCo (`run.sh`: DIR/bag, DIR/truth.json, DIR/mocaman.txt) and for a run of the built-in
simulator (`mocaman run TASK --out DIR`, its summary passed with `--summary FILE`):

- sway: the project's carry metric, tests/recording/carry_metrics.py (issue 14's definition, the
  same as the summary's `carry (...)` line): over base priority, the base's yaw against the EE's
  heading and the EE in the arm-base frame (x, y), each minus its centred 2 s moving average, peak
  to peak; the peak |interaction force|;
- the interaction force (/interaction_force: the FT sensor, compensated, world axes), mean +- std
  per axis over the carry: from the start of base priority to the first `release*` leaf that is not
  a `*_cue` wait (/tree/active_node); co_drill has no base priority: while the object is held (the
  first `grasp*` leaf ended to that release leaf started);
- the worker's force while the object is held (ground truth): MuJoCo's from truth.json; the
  simulator's from its summary.

Prints one JSON object (`--json`) or a readable block; `--plots` writes DIR/plots.png (EE in the
world, the yaws, EE in the arm-base frame, the base, the force; the carry shaded, the leaves marked).

Usage: analyze.py DIR [--summary FILE] [--plots] [--json]
"""
import json
import math
import os
import re
import sys

import numpy as np
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "recording"))
import carry_metrics  # noqa: E402  (the project's carry metric)



def yaw_of(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def read(bag):
    store = get_typestore(Stores.ROS2_JAZZY)
    series = {"base": [], "ee": [], "force": [], "mode": [], "node": []}
    with Reader(bag) as r:
        for c, t, raw in r.messages():
            if c.topic not in ("/base_pose", "/ee_pose", "/interaction_force", "/supervisor/mode", "/tree/active_node"):
                continue
            m = store.deserialize_cdr(raw, c.msgtype)
            ts = t * 1e-9
            if c.topic == "/base_pose":
                p, q = m.pose.position, m.pose.orientation
                series["base"].append((ts, p.x, p.y, yaw_of(q)))
            elif c.topic == "/ee_pose":
                p, q = m.pose.position, m.pose.orientation
                series["ee"].append((ts, p.x, p.y, p.z, yaw_of(q)))
            elif c.topic == "/interaction_force":
                f = m.wrench.force
                series["force"].append((ts, f.x, f.y, f.z))
            elif c.topic == "/supervisor/mode":
                if not series["mode"] or series["mode"][-1][1] != m.data:
                    series["mode"].append((ts, m.data))
            elif not series["node"] or series["node"][-1][1] != m.data:
                series["node"].append((ts, m.data))
    return {k: (v if k in ("mode", "node") else np.array(v, dtype=float)) for k, v in series.items()}


def first(events, pred, after=-math.inf):
    return next((t for t, v in events if t >= after and pred(v)), None)


def window(s):
    """(start, end, kind) of the carry (s): base priority up to the first release leaf, else the
    object held (the first grasp leaf ended to the first release leaf started). The leaves are
    known by their names in the shipped tasks (`grasp`, `grasp_drill`, `release`, `release_drill`;
    `release_cue` is the gesture wait before it)."""
    base = first(s["mode"], lambda v: v.startswith("Conjoined(Base"))
    release = first(s["node"], lambda v: v.startswith("release") and not v.endswith("_cue"))
    if base is not None and release is not None and release > base:
        return base, release, "base priority"
    grasp = first(s["node"], lambda v: v.startswith("grasp"))
    grasp_end = first(s["node"], lambda v: not v.startswith("grasp"), after=grasp) if grasp is not None else None
    if grasp_end is not None and release is not None and release > grasp_end:
        return grasp_end, release, "held (arm priority)"
    return None, None, "none"


def figures(d, summary=None):
    bag = os.path.join(d, "bag") if os.path.isdir(os.path.join(d, "bag")) else d
    s = read(bag)
    t0, t1, kind = window(s)
    out = {"carry": {"kind": kind, "from_s": t0, "to_s": t1}}
    b, e, f = s["base"], s["ee"], s["force"]
    n = min(len(b), len(e))
    b, e = b[:n], e[:n]
    t = b[:, 0]
    yaw_rel = np.unwrap(b[:, 3]) - np.unwrap(e[:, 4])
    (mx, my, mz), myaw = carry_metrics.mount()  # the arm base on the chassis (robots/moca/moca.ron)
    c, sn = np.cos(b[:, 3]), np.sin(b[:, 3])
    ax_, ay_ = b[:, 1] + c * mx - sn * my, b[:, 2] + sn * mx + c * my
    ca, sa = np.cos(b[:, 3] + myaw), np.sin(b[:, 3] + myaw)
    dx, dy = e[:, 1] - ax_, e[:, 2] - ay_
    ee_arm = np.c_[ca * dx + sa * dy, -sa * dx + ca * dy, e[:, 3] - mz]
    sway, _ = carry_metrics.metrics(carry_metrics.read(bag))
    if sway is not None:
        out["sway"] = {k: round(v, 4) for k, v in sway.items() if not math.isnan(v)}
    if t0 is not None:
        fsel = (f[:, 0] >= t0) & (f[:, 0] <= t1)
        out["force_carry_n"] = {ax: [round(float(f[fsel, k + 1].mean()), 2), round(float(f[fsel, k + 1].std()), 2)]
                                for k, ax in enumerate("xyz")}
    conj = [(tm, v) for tm, v in s["mode"]]
    c0 = first(conj, lambda v: v.startswith("Conjoined"))
    c1 = first(conj, lambda v: not v.startswith("Conjoined"), after=c0 or math.inf) if c0 is not None else None
    if c0 is not None:
        fsel = (f[:, 0] >= c0) & (f[:, 0] <= (c1 or math.inf))
        out["force_peak_conjoined_n"] = round(float(np.linalg.norm(f[fsel, 1:], axis=1).max()), 2)
    truth = os.path.join(d, "truth.json")
    if os.path.exists(truth):
        with open(truth) as fh:
            tr = json.load(fh)
        ts = np.array(tr["series"]["t"])
        held = np.array(tr["series"]["held"], dtype=bool)
        cp = np.array(tr["series"]["coupling"]).reshape(-1, 6)
        if held.any():
            norm = np.linalg.norm(cp[held, :3], axis=1)
            out["worker_held_n"] = {"z": [round(float(cp[held, 2].mean()), 2), round(float(cp[held, 2].std()), 2)],
                                    "norm_mean": round(float(norm.mean()), 2), "norm_peak": round(float(norm.max()), 2),
                                    "held_s": round(float(held.sum() * np.median(np.diff(ts))), 2)}
        out["run"] = {k: tr["figures"][k] for k in ("sim_s", "wall_s", "real_time_factor", "success")}
    if summary and os.path.exists(summary):
        with open(summary) as fh:
            text = fh.read()
        m = re.search(r"worker's force while the object is held: z ([-+\d.]+) \+- ([\d.]+) N", text)
        m2 = re.search(r"with MOCA-MAN ([\d.]+) N \(peak ([\d.]+) N\)", text)
        if m and m2:
            out["worker_held_n"] = {"z": [float(m.group(1)), float(m.group(2))], "norm_mean": float(m2.group(1)),
                                    "norm_peak": float(m2.group(2))}
    out["_series"] = (t, yaw_rel, ee_arm, b, e, f, s)
    return out


def plot(d, fig_in):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t, yaw_rel, ee_arm, b, e, f, s = fig_in["_series"]
    fig, ax = plt.subplots(5, 1, figsize=(10, 13), sharex=True)
    for k, lab in enumerate("xyz"):
        ax[0].plot(e[:, 0], e[:, k + 1], label=f"EE {lab}")
    ax[0].set_ylabel("EE in the world (m)")
    ax[1].plot(t, np.unwrap(e[:, 4]), label="EE yaw")
    ax[1].plot(t, np.unwrap(b[:, 3]), label="base yaw")
    ax[1].plot(t, yaw_rel, label="base - EE yaw")
    ax[1].set_ylabel("yaw (rad)")
    for k, lab in enumerate(("forward", "lateral", "up")):
        ax[2].plot(t, ee_arm[:, k], label=f"EE {lab}")
    ax[2].set_ylabel("EE in the arm base (m)")
    ax[3].plot(b[:, 0], b[:, 1], label="base x")
    ax[3].plot(b[:, 0], b[:, 2], label="base y")
    ax[3].set_ylabel("base in the world (m)")
    for k, lab in enumerate("xyz"):
        ax[4].plot(f[:, 0], f[:, k + 1], label=f"F{lab}", lw=0.8)
    ax[4].set_ylabel("interaction force (N)")
    ax[4].set_xlabel("time (s)")
    t0, t1 = fig_in["carry"]["from_s"], fig_in["carry"]["to_s"]
    for a in ax:
        if t0 is not None:
            a.axvspan(t0, t1, color="0.92", zorder=0)
        for tm, v in s["node"]:
            a.axvline(tm, color="0.8", lw=0.5, zorder=0)
        a.legend(loc="upper right", fontsize=7)
        a.grid(alpha=0.3)
    for tm, v in s["node"]:
        if v:
            ax[0].text(tm, ax[0].get_ylim()[1], v, rotation=90, fontsize=6, va="top")
    fig.suptitle(f"{os.path.basename(os.path.abspath(d))}: the carry shaded ({fig_in['carry']['kind']})")
    fig.tight_layout()
    path = os.path.join(d, "plots.png")
    fig.savefig(path, dpi=90)
    return path


def main():
    a = sys.argv[1:]
    if not a or a[0].startswith("-"):
        sys.exit("usage: analyze.py DIR [--summary FILE] [--plots] [--json]")
    d = a[0]
    summary = a[a.index("--summary") + 1] if "--summary" in a else os.path.join(d, "mocaman.txt")
    out = figures(d, summary)
    if "--plots" in a:
        out["plots"] = plot(d, out)
    out.pop("_series")
    if "--json" in a:
        print(json.dumps(out))
        return
    print(f"analyze: {d}: carry ({out['carry']['kind']}) {out['carry']['from_s']} .. {out['carry']['to_s']} s")
    for k, v in out.items():
        if k != "carry":
            print(f"  {k}: {v}")
    if out["carry"]["from_s"] is None:
        print("FAILED: no carry in the recording", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
