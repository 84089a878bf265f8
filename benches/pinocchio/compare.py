#!/usr/bin/env python3
"""Side-by-side benchmark: our dynamics bundle vs the same bundle through Pinocchio's C++ library.

Builds benches/pinocchio/bundle.cpp against the PyPI `pin` wheel's precompiled libraries (headers from
the wheel, `cmeel-eigen`, `cmeel-urdfdom-headers`), builds our bench (`cargo bench --no-run`), then
runs the two programs alternately in many short rounds on the same machine and prints each round and
the median ratio ours / Pinocchio (below 1 means we are faster). Short interleaved rounds matter:
on these shared machines the speed of both drifts by up to 60 % within a minute, and only a ratio of
neighbouring runs is stable.

With --instructions it also counts, under valgrind's callgrind, the instructions of one bundle on each
side (the difference between runs of 3000 and 1000 calls, so set-up cancels): a figure that does not
depend on the machine's load. Run it with the venv's python (scripts/venv.sh makes it).
"""

import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tests", "pinocchio"))
import crosscheck  # noqa: E402  (the RON readers)


def prefix():
    import cmeel  # noqa: F401
    p = os.path.join(sys.prefix, "lib", f"python{sys.version_info.major}.{sys.version_info.minor}",
                     "site-packages", "cmeel.prefix")
    if not os.path.isdir(os.path.join(p, "include", "pinocchio")):
        raise SystemExit(f"pinocchio headers not found under {p}")
    return p


def build_cpp(out_dir, source="bundle.cpp", exe_name="pinocchio_bundle"):
    p = prefix()
    exe = os.path.join(out_dir, exe_name)
    defines = ["PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", "PINOCCHIO_WITH_URDFDOM",
               "BOOST_MPL_LIMIT_LIST_SIZE=30", "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
               "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "NDEBUG"]
    cmd = ["g++", "-std=c++17", "-O3", os.path.join(HERE, source), "-o", exe,
           "-I", os.path.join(p, "include"), "-I", os.path.join(p, "include", "eigen3"),
           "-I", os.path.join(p, "include", "urdfdom"), "-I", os.path.join(p, "include", "urdfdom_headers"),
           *[f"-D{d}" for d in defines],
           "-L", os.path.join(p, "lib"), "-lpinocchio_default", "-lpinocchio_parsers",
           f"-Wl,-rpath,{os.path.join(p, 'lib')}"]
    subprocess.run(cmd, check=True)
    return exe


def build_rust(bench="dynamics_bundle"):
    """Build `cargo bench --bench BENCH` without running it; its executable's path."""
    res = subprocess.run(["cargo", "bench", "--bench", bench, "--no-run", "--message-format=json"],
                         cwd=ROOT, check=True, capture_output=True, text=True)
    for line in res.stdout.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") and \
                msg["target"]["name"] == bench:
            return msg["executable"]
    raise SystemExit(f"bench executable {bench} not found")


def base_args():
    text = open(os.path.join(ROOT, "robots", "moca", "moca.ron")).read()
    vals = (crosscheck.ron_vector(text, "mount_xyz_m") + crosscheck.ron_vector(text, "mount_rpy_rad")
            + [crosscheck.ron_scalar(text, "mass_kg")] + crosscheck.ron_vector(text, "com_m")
            + crosscheck.ron_vector(text, "inertia_kg_m2"))
    return [repr(v) for v in vals]


def instructions_per_call(prefix_cmd, rust_style):
    """Instructions of one bundle: callgrind totals at 3000 and 1000 calls, differenced."""
    totals = []
    for calls in (1000, 3000):
        cmd = ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", *prefix_cmd, str(calls)]
        res = subprocess.run(cmd, capture_output=True, text=True, check=True)
        m = re.search(r"Collected : (\d+)", res.stderr)
        if not m:
            raise SystemExit(f"callgrind printed no total:\n{res.stderr[-2000:]}")
        totals.append(int(m.group(1)))
    return (totals[1] - totals[0]) / 2000.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--calls", type=int, default=50000)
    ap.add_argument("--instructions", action="store_true", help="also count instructions (callgrind)")
    args = ap.parse_args()
    out_dir = os.path.join(ROOT, "target", "pinocchio-bench")
    os.makedirs(out_dir, exist_ok=True)
    cpp = build_cpp(out_dir)
    rust = build_rust()
    urdf = os.path.join(ROOT, "robots", "moca", "moca.urdf")
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")),
               platform.processor())
    print(f"machine: {cpu}, {os.cpu_count()} cores; rounds {args.rounds}, {args.calls} calls each")
    ratios, ours, theirs = [], [], []
    for r in range(args.rounds):
        a = json.loads(subprocess.run([rust, "--calls", str(args.calls)], check=True,
                                      capture_output=True, text=True).stdout)
        b = json.loads(subprocess.run([cpp, urdf, *base_args(), str(args.calls)], check=True,
                                      capture_output=True, text=True).stdout)
        if abs(a["checksum"] - b["checksum"]) > 1e-6 * abs(b["checksum"]):
            raise SystemExit(f"checksums differ: {a['checksum']} vs {b['checksum']}: not the same work")
        ours.append(a)
        theirs.append(b)
        ratios.append(a["median_ns"] / b["median_ns"])
        print(f"round {r + 1}: mocaman median {a['median_ns']:.0f} ns p99 {a['p99_ns']:.0f} ns | "
              f"pinocchio median {b['median_ns']:.0f} ns p99 {b['p99_ns']:.0f} ns | ratio {ratios[-1]:.3f}")
    med = lambda xs, k: statistics.median(x[k] for x in xs)  # noqa: E731
    print(f"ratio per round: min {min(ratios):.3f}, median {statistics.median(ratios):.3f}, "
          f"max {max(ratios):.3f}")
    if args.instructions:
        ia = instructions_per_call([rust, "--calls"], [])
        ib = instructions_per_call([cpp, urdf, *base_args()], None)
        print(f"instructions per bundle (callgrind): mocaman {ia:.0f}, pinocchio {ib:.0f}, "
              f"ratio {ia / ib:.3f}")
    print(f"summary: mocaman median {med(ours, 'median_ns'):.0f} ns (p99 {med(ours, 'p99_ns'):.0f}), "
          f"pinocchio median {med(theirs, 'median_ns'):.0f} ns (p99 {med(theirs, 'p99_ns'):.0f}), "
          f"ratio mocaman/pinocchio {statistics.median(ratios):.3f}")


if __name__ == "__main__":
    main()
