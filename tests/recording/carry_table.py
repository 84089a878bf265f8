#!/usr/bin/env python3
"""The carry-quality table of docs/results.md: every walk of tasks/walks (and co_carry's own
scenario) under every plant mismatch, run by `mocaman run tasks/co_carry.ron --scenario ...`,
measured from each run's bag by carry_metrics.py (rosbags, independent of the Rust code that
wrote it).

Mismatches (the robot's software always assumes the nominal plant): the base's velocity lag at
0 (an ideal base), 0.05 and 0.2 s (the controller assumes 0.1 s); the case 30 % heavier and
lighter; the interface 0.1 kg heavier and lighter than the 0.47 kg the admittance compensates;
the worker's arm stiffness at 200 and 800 N/m (nominal 400); and the ablation without the stiffness
raise on grasping (K_z stays 300 N/m).

Usage: carry_table.py MOCAMAN_BINARY OUT_DIR [--walks NAME,NAME] [--mismatches NAME,NAME]
Prints a Markdown table (one row per walk and mismatch) and writes OUT_DIR/carry_table.json.
"""
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import carry_metrics  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]

MISMATCHES = {
    "nominal": {},
    "ideal base (lag 0)": {"plant": "base_lag_s: Some(0.0)"},
    "base lag 0.05 s": {"plant": "base_lag_s: Some(0.05)"},
    "base lag 0.2 s": {"plant": "base_lag_s: Some(0.2)"},
    "case +30 %": {"mass_factor": 1.3},
    "case -30 %": {"mass_factor": 0.7},
    "interface +0.1 kg": {"plant": "interface_mass_kg: Some(0.57)"},
    "interface -0.1 kg": {"plant": "interface_mass_kg: Some(0.37)"},
    "worker 200 N/m": {"worker_n_per_m": 200.0},
    "worker 800 N/m": {"worker_n_per_m": 800.0},
    "no stiffness raise (ablation)": {"no_raise": True},
}


def variant(text, m):
    """The scenario text with a mismatch applied (the walks' files and co_carry's have one
    `human: (`, one `objects: [` and no `plant`)."""
    if "plant" in m:
        text = text.replace("    objects: [", f"    plant: ({m['plant']}),\n    objects: [", 1)
    if "mass_factor" in m:
        text = re.sub(
            r"mass_kg: ([0-9.]+)",
            lambda g: f"mass_kg: {float(g.group(1)) * m['mass_factor']:.3f}",
            text,
        )
    if m.get("no_raise"):
        text = text.replace("    objects: [", "    no_stiffness_raise: true,\n    objects: [", 1)
    if "worker_n_per_m" in m:
        text = text.replace("    human: (", f"    human: (\n        stiffness_n_per_m: {m['worker_n_per_m']},", 1)
    return text


def run(binary, scenario_text, out):
    out.mkdir(parents=True, exist_ok=True)
    scen = out / "scenario.in.ron"
    scen.write_text(scenario_text)
    bag = out / "bag"
    shutil.rmtree(bag, ignore_errors=True)
    r = subprocess.run(
        [binary, "run", str(ROOT / "tasks/co_carry.ron"), "--scenario", str(scen), "--out", str(bag)],
        capture_output=True,
        text=True,
    )
    status = next((l for l in r.stdout.splitlines() if l.startswith("task ")), r.stderr.strip()[:200])
    ended = "ConjoinedEnded(ForceExceeded)" in r.stdout or "ConjoinedEnded(MomentExceeded)" in r.stdout
    m, _ = carry_metrics.metrics(carry_metrics.read(bag)) if bag.exists() else (None, None)
    return status, ended, m


def main():
    args = sys.argv[1:]
    binary, out = args[0], Path(args[1])
    walks = sorted(p for p in (ROOT / "tasks/walks").glob("*.scenario.ron"))
    walks = [ROOT / "tasks/co_carry.scenario.ron"] + walks
    name_of = lambda w: w.name.removesuffix(".scenario.ron")  # noqa: E731
    if "--walks" in args:
        keep = args[args.index("--walks") + 1].split(",")
        walks = [w for w in walks if name_of(w) in keep]
    mismatches = MISMATCHES
    if "--mismatches" in args:
        keep = args[args.index("--mismatches") + 1].split(",")
        mismatches = {k: v for k, v in MISMATCHES.items() if k in keep}
    rows = []
    print("| walk | plant | result | base yaw sway (rad) | EE sway x (m) | EE sway y (m) | peak force (N) | peak on the worker (N) | peak moment (N m) | F_z (N) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for w in walks:
        name = name_of(w)
        for label, m in mismatches.items():
            slug = re.sub(r"[^a-z0-9]+", "_", label.lower().replace("+", "plus").replace("-", "minus")).strip("_")
            status, ended, metrics = run(binary, variant(w.read_text(), m), out / name / slug)
            ok = status.startswith("task `co_carry`: SUCCESS") and not ended
            result = "SUCCESS" if ok else ("conjoined ended by force" if ended else status)
            row = {"walk": name, "plant": label, "result": result, **(metrics or {})}
            rows.append(row)
            if metrics:
                print(
                    f"| {name} | {label} | {result} | {metrics['yaw_sway_rad']:.3f} | {metrics['ee_sway_x_m']:.3f} | "
                    f"{metrics['ee_sway_y_m']:.3f} | {metrics['peak_force_n']:.1f} | {metrics['peak_worker_force_n']:.1f} | "
                    f"{metrics['peak_moment_nm']:.2f} | {metrics['fz_mean_n']:+.2f} +- {metrics['fz_std_n']:.2f} |",
                    flush=True,
                )
            else:
                print(f"| {name} | {label} | {result} | - | - | - | - | - | - | - |", flush=True)
    (out / "carry_table.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
