#!/usr/bin/env python3
"""Carry quality from a mocaman recording, read with PyPI `rosbags` (independent of the Rust code
that wrote it): how much the robot sways under the worker while they carry together.

Over the samples of the carry (`/supervisor/mode` is `Conjoined(Base)`), each signal is split into
a centred 2 s moving average (the walk's slow motion, a turn the worker leads) and the residual
(sway); reported as the residual's peak to peak:
- the base's yaw (`/base_pose`) relative to the EE's heading (`/ee_pose`, its x axis on the floor);
- the EE in the arm-base frame (`/base_pose` and the mount of robots/moca/moca.ron), x and y;
and the largest |interaction force| and |moment| (`/interaction_force`, measured) and, when the bag
has it, the largest |force on the worker| (`/worker_force`, the simulator's ground truth); the
measured F_z's mean and standard deviation (the paper's figure) and the worker's mean F_z.
Same definitions as engine/runtime/src/carry.rs (the window narrows symmetrically at the ends).

Usage: carry_metrics.py BAG_DIR [--json] [--csv FILE] [--expect-rust "SUMMARY LINE"]
  --json          print one JSON object instead of the text line
  --csv FILE      also write the carry's samples (t, base yaw, EE heading, EE in the arm base)
  --check-summary FILE  compare with the `carry (...)` line of a `mocaman run` summary (1e-3)
"""
import json
import math
import re
import sys
from pathlib import Path

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

ROOT = Path(__file__).resolve().parents[2]
WINDOW_S = 2.0


def mount():
    """base_from_arm_base from robots/moca/moca.ron: (xyz, yaw); the shipped mount has no roll or pitch."""
    text = (ROOT / "robots/moca/moca.ron").read_text()
    xyz = [float(v) for v in re.search(r"mount_xyz_m:\s*\(([^)]*)\)", text).group(1).split(",")]
    rpy = [float(v) for v in re.search(r"mount_rpy_rad:\s*\(([^)]*)\)", text).group(1).split(",")]
    assert abs(rpy[0]) < 1e-12 and abs(rpy[1]) < 1e-12, "this script handles a mount turned about z only"
    return xyz, rpy[2]


def quat_to_rot(q):
    x, y, z, w = q.x, q.y, q.z, q.w
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]


def unwrap(xs):
    out = list(xs)
    for i in range(1, len(out)):
        d = out[i] - out[i - 1]
        out[i] -= round(d / (2 * math.pi)) * 2 * math.pi
    return out


def residual_peak_to_peak(t, x, window_s=WINDOW_S):
    n = len(x)
    if n == 0:
        return 0.0
    t0, t1 = t[0], t[-1]
    lo = hi = 0
    prefix = [0.0]
    for v in x:
        prefix.append(prefix[-1] + v)
    rmin, rmax = math.inf, -math.inf
    for i in range(n):
        half = min(0.5 * window_s, t[i] - t0, t1 - t[i])
        while t[lo] < t[i] - half - 1e-12:
            lo += 1
        while hi < n and t[hi] <= t[i] + half + 1e-12:
            hi += 1
        r = x[i] - (prefix[hi] - prefix[lo]) / (hi - lo)
        rmin, rmax = min(rmin, r), max(rmax, r)
    return rmax - rmin


def read(bag):
    store = get_typestore(Stores.ROS2_JAZZY)
    by_stamp = {}
    with Reader(bag) as reader:
        for conn, stamp, raw in reader.messages():
            if conn.topic not in ("/base_pose", "/ee_pose", "/supervisor/mode", "/interaction_force", "/worker_force"):
                continue
            msg = store.deserialize_cdr(raw, conn.msgtype)
            by_stamp.setdefault(stamp, {})[conn.topic] = msg
    return [by_stamp[s] | {"t": s * 1e-9} for s in sorted(by_stamp)]


def metrics(rows):
    (mx, my, mz), myaw = mount()
    t, base_yaw, ee_heading, ab_x, ab_y, force, moment, worker, fz, worker_fz = [], [], [], [], [], [], [], [], [], []
    for r in rows:
        mode = r.get("/supervisor/mode")
        if mode is None or mode.data != "Conjoined(Base)" or "/base_pose" not in r or "/ee_pose" not in r:
            continue
        b = r["/base_pose"].pose
        yaw = 2 * math.atan2(b.orientation.z, b.orientation.w)
        e = r["/ee_pose"].pose
        rot = quat_to_rot(e.orientation)
        # The arm base in the world: the base pose, then the mount.
        c, s = math.cos(yaw), math.sin(yaw)
        ax = b.position.x + c * mx - s * my
        ay = b.position.y + s * mx + c * my
        ayaw = yaw + myaw
        dx, dy = e.position.x - ax, e.position.y - ay
        ca, sa = math.cos(ayaw), math.sin(ayaw)
        t.append(r["t"])
        base_yaw.append(yaw)
        ee_heading.append(math.atan2(rot[1][0], rot[0][0]))
        ab_x.append(ca * dx + sa * dy)
        ab_y.append(-sa * dx + ca * dy)
        f = r["/interaction_force"].wrench.force
        force.append(math.sqrt(f.x * f.x + f.y * f.y + f.z * f.z))
        fz.append(f.z)
        tq = r["/interaction_force"].wrench.torque
        moment.append(math.sqrt(tq.x * tq.x + tq.y * tq.y + tq.z * tq.z))
        w = r.get("/worker_force")
        worker.append(math.sqrt(w.wrench.force.x ** 2 + w.wrench.force.y ** 2 + w.wrench.force.z ** 2) if w else math.nan)
        worker_fz.append(w.wrench.force.z if w else math.nan)
    if not t:
        return None, None
    rel = [b - e for b, e in zip(unwrap(base_yaw), unwrap(ee_heading))]
    m = {
        "duration_s": t[-1] - t[0],
        "yaw_sway_rad": residual_peak_to_peak(t, rel),
        "ee_sway_x_m": residual_peak_to_peak(t, ab_x),
        "ee_sway_y_m": residual_peak_to_peak(t, ab_y),
        "peak_force_n": max(force),
        "peak_moment_nm": max(moment),
        "peak_worker_force_n": max(worker) if not all(math.isnan(w) for w in worker) else math.nan,
        "fz_mean_n": sum(fz) / len(fz),
        "fz_std_n": math.sqrt(max(0.0, sum(v * v for v in fz) / len(fz) - (sum(fz) / len(fz)) ** 2)),
        "worker_fz_mean_n": sum(worker_fz) / len(worker_fz),
    }
    return m, list(zip(t, base_yaw, ee_heading, ab_x, ab_y, force))


def main():
    args = sys.argv[1:]
    bag = Path(args[0])
    m, series = metrics(read(bag))
    if m is None:
        print(f"{bag}: no carry (no Conjoined(Base) sample)")
        sys.exit(1)
    if "--csv" in args:
        with open(args[args.index("--csv") + 1], "w") as f:
            f.write("t_s,base_yaw_rad,ee_heading_rad,arm_base_ee_x_m,arm_base_ee_y_m,force_n\n")
            for row in series:
                f.write(",".join(f"{v:.6f}" for v in row) + "\n")
    if "--check-summary" in args:
        text = Path(args[args.index("--check-summary") + 1]).read_text()
        line = next(l for l in text.splitlines() if l.startswith("carry ("))
        nums = [float(v) for v in re.findall(r"[-+]?\d+\.\d+", line.split("):", 1)[1])]
        ours = [m["yaw_sway_rad"], m["ee_sway_x_m"], m["ee_sway_y_m"], m["peak_force_n"]]
        ours_moment = m["peak_moment_nm"]
        assert abs(ours_moment - nums[5]) <= 1.5e-3 + 1e-3 * abs(nums[5]), f"moment: bag {ours_moment:.4f} != summary {nums[5]:.4f}"
        for a, b, name in zip(ours, nums[:4], ["yaw", "x", "y", "force"]):
            assert abs(a - b) <= 1.5e-3 + 1e-3 * abs(b), f"{name}: bag {a:.4f} != summary {b:.4f}"
        print(f"carry metrics: bag (rosbags) and summary (Rust) agree: {line}")
    if "--json" in args:
        print(json.dumps(m))
    else:
        print(
            f"{bag}: carry {m['duration_s']:.1f} s: base yaw against the EE {m['yaw_sway_rad']:.3f} rad, "
            f"EE in the arm base x {m['ee_sway_x_m']:.3f} m y {m['ee_sway_y_m']:.3f} m; peak force measured "
            f"{m['peak_force_n']:.2f} N, on the worker {m['peak_worker_force_n']:.2f} N; peak moment {m['peak_moment_nm']:.2f} N m"
        )


if __name__ == "__main__":
    main()
