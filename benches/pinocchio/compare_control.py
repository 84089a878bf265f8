#!/usr/bin/env python3
"""Side-by-side benchmark of one control step: ours (`cargo bench --bench control_step`) vs the C++
reference (benches/pinocchio/control_step.cpp: Pinocchio's dynamics, the weighted inverse in Eigen, and
a proxsuite dense warm-started solve of the same QP, exported tick by tick from our controller).

The tick sequence is `active_limits` (a 0.3 m goal step under arm priority: torque-rate and joint
limits bind at the start, then the closed form holds). Ours uses its fast path where no limit binds;
the reference solves the QP on every tick. Also printed: ours with the solver forced on every tick.
Rounds alternate the programs; the ratio is taken per round. The first round also cross-checks the
solvers: where no cone binds, both solve the same QP, and their accelerations x are compared. Needs PyPI pin, proxsuite, cmeel-eigen,
cmeel-simde, cmeel-urdfdom-headers (scripts/requirements-peers.txt), and runs with the venv's python.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
import compare  # noqa: E402  (build helpers and the RON readers)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()
    out_dir = os.path.join(ROOT, "target", "pinocchio-bench")
    os.makedirs(out_dir, exist_ok=True)
    cpp = compare.build_cpp(out_dir, "control_step.cpp", "pinocchio_control_step")
    rust = compare.build_rust("control_step")
    dump = os.path.join(out_dir, "control_qp_dump.txt")
    subprocess.run([rust, "--dump", dump], check=True, capture_output=True, cwd=ROOT)
    urdf = os.path.join(ROOT, "robots", "moca", "moca.urdf")
    ratios, forced_ratios, ours, ref = [], [], [], []
    for r in range(args.rounds):
        lines = subprocess.run([rust], check=True, capture_output=True, text=True, cwd=ROOT).stdout.splitlines()
        seq = {j["sequence"]: j for j in map(json.loads, lines)}
        b = json.loads(subprocess.run([cpp, urdf, *compare.base_args(), dump, "1"], check=True,
                                      capture_output=True, text=True).stdout)
        a, forced = seq["active_limits"], seq["qp_no_limit"]
        ours.append(a)
        ref.append(b)
        ratios.append(a["median_ns"] / b["median_ns"])
        forced_ratios.append(forced["median_ns"] / b["median_ns"])
        print(f"round {r + 1}: mocaman median {a['median_ns']:.0f} ns p99.9 {a['p99_9_ns']:.0f} "
              f"({a['closed_form']} closed form, {a['qp']} QP) | solver forced median {forced['median_ns']:.0f} | "
              f"reference median {b['median_ns']:.0f} ns p99.9 {b['p99_9_ns']:.0f} "
              f"({b['iterations_per_solve']:.1f} iterations, {b['failures']} failures) | "
              f"ratio {ratios[-1]:.3f}, forced {forced_ratios[-1]:.3f}")
        if r == 0:
            print(f"cross-check: on {b['compared']} ticks where both solved and no cone binds, proxsuite's x "
                  f"against clarabel's (relative): median {b['median_rel_diff_x']:.1e}, p99 "
                  f"{b['p99_rel_diff_x']:.1e}, max {b['max_rel_diff_x']:.1e}; {b['over_1e-6']} ticks over 1e-6")
    print(f"summary: ratio mocaman/reference median {statistics.median(ratios):.3f} "
          f"(min {min(ratios):.3f}, max {max(ratios):.3f}); solver forced on every tick: "
          f"{statistics.median(forced_ratios):.3f}")


if __name__ == "__main__":
    main()
