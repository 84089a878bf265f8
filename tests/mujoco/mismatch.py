#!/usr/bin/env python3
"""The mismatch study: a task on the MuJoCo plant with the plant's parameters varied one at a
time (`peer.py --set NAME=VALUE`) while the controller keeps its own assumptions; per case, whether
the task still succeeds (the peer's checks: success, clamp held, nothing held, no reflex) and the
carry-quality figures (analyze.py). Prints a Markdown table (docs/mujoco.md has the last one).

Usage: mismatch.py BIN PYTHON OUT_DIR [TASK] [--case NAME=VALUE[,NAME=VALUE]]... [--table-only]
Without --case: the default cases below. `--table-only`: no runs, the table of the runs already
in OUT_DIR. Not a CI stage (one to two minutes per case).
"""
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
CASES = [
    "",  # nominal
    "base_lag_s=0.05", "base_lag_s=0.1", "base_lag_s=0.3", "base_lag_s=0.5", "base_lag_s=1",
    "base_lag_s=0.1,base_loop_s=0.001",
    "payload_scale=0.7", "payload_scale=1.3", "payload_scale=1.6", "payload_scale=2.5",
    "friction_scale=0", "friction_scale=0.25", "friction_scale=0.5", "friction_scale=2", "friction_scale=4",
    "torque_cutoff_hz=0",
]


def main():
    a = sys.argv[1:]
    if len(a) < 3:
        sys.exit(__doc__)
    bin_, python, out = a[:3]
    rest = a[3:]
    task = rest[0] if rest and not rest[0].startswith("--") else "co_carry"
    cases = [rest[i + 1] for i, x in enumerate(rest) if x == "--case"] or CASES
    os.makedirs(out, exist_ok=True)
    rows = []
    for case in cases:
        name = case.replace("=", "_").replace(",", "+") or "nominal"
        d = os.path.join(out, name)
        peer_args = [x for kv in case.split(",") if kv for x in ("--set", kv)]
        if "--table-only" in rest:
            with open(os.path.join(out, f"{name}.log")) as f:
                log = f.read()
            ok = f"mujoco: {task} on MuJoCo over DDS: all passed" in log
        else:
            r = subprocess.run(["bash", os.path.join(HERE, "run.sh"), bin_, python, d, task, "--", *peer_args],
                               capture_output=True, text=True)
            log = r.stdout + r.stderr
            ok = r.returncode == 0
            with open(os.path.join(out, f"{name}.log"), "w") as f:
                f.write(log)
        # The reason: the peer's own line (`FAILED: [...]`) before run.sh's.
        fail = sorted((ln for ln in log.splitlines() if ln.startswith("FAILED")), key=lambda ln: not ln.startswith("FAILED: ["))
        fig = {}
        run_dir = os.path.join(d, task)
        if os.path.isdir(os.path.join(run_dir, "bag")):
            j = subprocess.run([python, os.path.join(HERE, "analyze.py"), run_dir, "--json"],
                               capture_output=True, text=True)
            if j.returncode == 0:
                fig = json.loads(j.stdout.splitlines()[-1])
        rows.append((case or "nominal", ok, fail[:1], fig))
        print(f"mismatch: {case or 'nominal'}: {'success' if ok else 'FAILED ' + str(fail[:1])}", flush=True)
    print(f"\n| plant ({task}) | result | base yaw against the EE, sway (rad) | EE in the arm base x / y, sway (m) | "
          f"F_z carry (N) | peak \\|F\\| carry (N) | worker while held, mean / peak (N) |")
    print("|---|---|---|---|---|---|---|")
    for case, ok, fail, fig in rows:
        sw = fig.get("sway", {})
        fz = fig.get("force_carry_n", {}).get("z", ["-", "-"])
        wh = fig.get("worker_held_n", {})
        res = "success" if ok else ("failed: " + (fail[0][8:] if fail else "?"))
        print(f"| {case} | {res} | {sw.get('yaw_sway_rad', '-')} | {sw.get('ee_sway_x_m', '-')} / "
              f"{sw.get('ee_sway_y_m', '-')} | {fz[0]} +- {fz[1]} | {round(sw['peak_force_n'], 2) if 'peak_force_n' in sw else '-'} | "
              f"{wh.get('norm_mean', '-')} / {wh.get('norm_peak', '-')} |")


if __name__ == "__main__":
    main()
