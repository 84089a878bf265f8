#!/usr/bin/env python3
"""Side-by-side: one tick of the same scripted tree in mocaman and in py_trees 2.6, same run.

The tree is co_carry's shape (tasks/co_carry.ron: 22 nodes, 13 leaves) with scripted leaves, under
`Repeat(times: Forever)` so that every tick does work; both engines tick it 20,000 times. The
tree is built by the cross-check's own builders (tests/semantics/pytrees_crosscheck.py), so both
sides get the same definition. Prints each side's median and p99 per tick and the ratio
mocaman / py_trees (smaller is faster).

Usage: compare_tick.py   (run from the repository root; builds the Rust bench in release)
"""
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "tests", "semantics"))
import pytrees_crosscheck as x  # noqa: E402

R, OK = "Running", "Success"


def co_carry_shape():
    leaf = x.leaf
    return x.deco("repeat", "forever", x.seq("co_carry", True,
        x.deco("timeout", "t_call", leaf("call", R, R, OK), 1e6),
        leaf("approach", R, R, R, OK),
        x.deco("timeout", "t_clamp", leaf("clamp", R, OK), 1e6),
        x.par("reach", "SuccessOnOne", leaf("follow_reach", R), x.seq("grasp_phase", True, leaf("grasp_cue", R, R, OK), leaf("grasp", R, OK))),
        x.par("lift", "SuccessOnOne", leaf("follow_lift", R), leaf("carry_cue", R, R, OK)),
        x.par("carry", "SuccessOnOne", leaf("follow_carry", R), x.seq("release_phase", True, leaf("release_cue", R, R, OK), leaf("release", R, OK))),
        x.par("unclamp", "SuccessOnAll", leaf("follow_until", R, R, OK), leaf("wait_unclamp", R, R, R, OK))), None)


def main():
    ticks = 20000
    tree = co_carry_shape()
    # py_trees
    root = x.build(tree)
    times = []
    for k in range(ticks):
        x.CLOCK[0] = k * 0.01
        x.EVENTS.clear()
        t0 = time.perf_counter_ns()
        for _ in root.tick():
            pass
        times.append(time.perf_counter_ns() - t0)
    times.sort()
    py = {"median_ns": times[ticks // 2], "p99_ns": times[(ticks - 1) * 99 // 100]}
    # mocaman
    with tempfile.TemporaryDirectory() as wd:
        task = os.path.join(wd, "shape.ron")
        with open(task, "w") as f:
            f.write(f'Tree(name: "co_carry_shape", root:\n{x.ron(tree, 1)}\n)\n')
        out = subprocess.run(["cargo", "bench", "--quiet", "--bench", "tree_tick", "--", "--scripted", task, str(ticks)],
                             capture_output=True, text=True, check=True).stdout
        ours = json.loads([line for line in out.splitlines() if line.startswith("{")][-1])
    print(json.dumps({"ticks": ticks, "mocaman": {k: ours[k] for k in ("median_ns", "p99_ns")}, "py_trees": py,
                      "ratio_median": round(ours["median_ns"] / py["median_ns"], 4), "ratio_p99": round(ours["p99_ns"] / py["p99_ns"], 4)}))


if __name__ == "__main__":
    main()
