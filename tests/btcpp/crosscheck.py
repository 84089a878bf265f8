"""Cross-check the BehaviorTree.CPP export against BehaviorTree.CPP itself.

For each tree: `mocaman export --to btcpp` writes it as BT.CPP XML; tests/btcpp/oracle (built from
BT.CPP's source by tests/btcpp/build.sh) loads that file into BT.CPP, stands a scripted leaf in
for every leaf, and ticks it; `mocaman tick --json` runs the task file with the same scripts. The
two runs must agree on what the leaves did, in order (every leaf tick with its status, every halt
of a running leaf), and on how the root ended.

Ticks are not compared one to one: where BT.CPP's `RetryUntilSuccessful` and `Repeat` start the
next attempt in the same tick, mocaman (as py_trees) starts it on the next tick (docs/tree.md,
"BehaviorTree.CPP"). When neither run completes within the cap, the shorter sequence of leaf
events must be a prefix of the longer.

Trees: the py_trees cross-check's written scenarios and random trees (tests/semantics/), and the
shipped tasks under scripts where leaves fail. Trees with a `Timeout` are left out (BT.CPP's
timeout runs on a wall-clock timer thread, mocaman's on the tick's time), and so are those the
export refuses by design (`Parallel(SuccessOnAll, synchronise: false)`), each counted.

Usage: crosscheck.py MOCAMAN ORACLE [--random N] [--seed S]
The last line: `BehaviorTree.CPP 4.8.2: N trees, ... M differ`.
"""

import json
import os
import random
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tests", "semantics"))
import pytrees_crosscheck as pt  # noqa: E402  (the scenario trees and their RON)

CAP = 60
LETTER = {"Running": "R", "Success": "S", "Failure": "F"}


def has_kind(tree, kind):
    if tree[0] == kind:
        return True
    return any(isinstance(c, tuple) and has_kind(c, kind) for c in tree[1:]) or any(
        isinstance(c, list) and any(isinstance(x, tuple) and has_kind(x, kind) for x in c) for c in tree[1:]
    )


def unsynchronised_all(tree):
    if tree[0] == "par" and tree[2] == "SuccessOnAll" and not tree[3]:
        return True
    for c in tree[1:]:
        if isinstance(c, tuple) and unsynchronised_all(c):
            return True
        if isinstance(c, list) and any(isinstance(x, tuple) and unsynchronised_all(x) for x in c):
            return True
    return False


def export(binary, task, wd, idx):
    r = subprocess.run([binary, "export", task, "--to", "btcpp"], capture_output=True, text=True)
    if r.returncode != 0:
        return None, r.stderr
    xml = os.path.join(wd, f"t{idx}.xml")
    with open(xml, "w") as f:
        f.write(r.stdout)
    root = ET.fromstring(r.stdout)
    model = os.path.join(wd, f"t{idx}.model")
    ids = set()
    with open(model, "w") as f:
        for n in root.find("TreeNodesModel"):
            ids.add(n.get("ID"))
            f.write(f"{n.tag} {n.get('ID')} {' '.join(p.get('name') for p in n)}\n")
    leaves = set()
    for el in root.find("BehaviorTree").iter():
        if el.tag in ids:
            name = el.get("name", el.tag)
            leaves.add(name[len("Mocaman"):] if name.startswith("Mocaman") else name)
    return (xml, model, leaves), None


def run_oracle(oracle, xml, model, script_lines, wd, idx):
    script = os.path.join(wd, f"t{idx}.oracle-script")
    with open(script, "w") as f:
        f.write("\n".join(script_lines) + "\n")
    r = subprocess.run([oracle, xml, model, script, str(CAP)], capture_output=True, text=True)
    events, status, done = [], None, False
    for line in r.stdout.splitlines():
        p = line.split(" ", 2)
        if p[0] == "leaf":
            events.append(("tick", p[1], p[2]))
        elif p[0] == "halt":
            events.append(("halt", p[1]))
        elif p[0] == "root":
            status = p[2]
            done = status != "RUNNING"
        elif p[0] == "error":
            raise RuntimeError(f"BT.CPP refused the export: {line}")
    if r.returncode != 0:
        raise RuntimeError(f"oracle exit {r.returncode}: {r.stderr}")
    return events, status, done


def run_mocaman(binary, task, leaves, ron_script, wd, idx):
    script = os.path.join(wd, f"t{idx}.script.ron")
    with open(script, "w") as f:
        f.write(ron_script.replace("TICKS", str(CAP)))
    r = subprocess.run([binary, "tick", task, "--script", script, "--json"], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"mocaman tick failed:\n{r.stderr}")
    ticks = json.loads(r.stdout)["ticks"]
    events = []
    for t in ticks:
        for e in t["events"]:
            if e[0] == "tick" and e[1] in leaves:
                events.append(("tick", e[1], e[2]))
            elif e[0] == "halt" and e[1] in leaves:
                events.append(("halt", e[1]))
    status = ticks[-1]["status"]
    return events, status, status != "RUNNING"


def compare(ours, theirs):
    (ea, sa, da), (eb, sb, db) = ours, theirs
    if da and db:
        if ea != eb or sa != sb:
            return "differ"
        return None
    if da != db:
        return f"one completes ({'mocaman' if da else 'BT.CPP'}: {sa if da else sb}), the other not"
    n = min(len(ea), len(eb))
    return None if ea[:n] == eb[:n] else "differ (prefix)"


def first_difference(a, b):
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return f"event {i}: mocaman {x}, BT.CPP {y}"
    return f"lengths {len(a)} and {len(b)}"


def shipped_cases():
    """The shipped tasks under scripts where leaves run a tick, fail, or succeed."""
    R, S, F = "Running", "Success", "Failure"
    cases = []
    scripts = {
        "all succeed after a tick": ({}, [R, S]),
        "reach fails once, then succeeds": ({"follow_reach": [R, F, R, S]}, [R, S]),
        "the grasp cue fails once": ({"grasp": [F, S]}, [R, S]),
        "the carry fails every time": ({"follow_carry": [R, F]}, [R, S]),
        "approach fails": ({"approach": [F]}, [S]),
    }
    for task in ["co_carry", "co_drill", "co_carry_recover"]:
        for name, (leaves, default) in scripts.items():
            cases.append((f"{task}: {name}", os.path.join(ROOT, "tasks", f"{task}.ron"), leaves, default))
    return cases


def main():
    binary, oracle = sys.argv[1], sys.argv[2]
    n_random = 300
    seed = 20261216
    if "--random" in sys.argv:
        n_random = int(sys.argv[sys.argv.index("--random") + 1])
    if "--seed" in sys.argv:
        seed = int(sys.argv[sys.argv.index("--seed") + 1])
    failures, compared, events = [], 0, 0
    skipped_timeout, refused = 0, 0
    with tempfile.TemporaryDirectory() as wd:
        cases = []
        for name, tree, _ticks in pt.scenarios():
            cases.append((name, tree))
        rng = random.Random(seed)
        for i in range(n_random):
            pt.LEAF_ID[0] = 0
            cases.append((f"random #{i} (seed {seed})", pt.random_tree(rng, 4)))
        idx = 0
        for name, tree in cases:
            idx += 1
            if has_kind(tree, "timeout"):
                skipped_timeout += 1
                continue
            task = os.path.join(wd, f"t{idx}.ron")
            with open(task, "w") as f:
                f.write(f'Tree(name: "t{idx}", root:\n{pt.ron(tree, 1)}\n)\n')
            exported, err = export(binary, task, wd, idx)
            if exported is None:
                if unsynchronised_all(tree) and "never tick a completed child again" in err:
                    refused += 1
                    continue
                failures.append(f"{name}: export failed: {err}")
                continue
            xml, model, leaves = exported
            ours = run_mocaman(binary, task, leaves, "Script(ticks: TICKS, until_complete: true)\n", wd, idx)
            theirs = run_oracle(oracle, xml, model, [], wd, idx)
            compared += 1
            events += len(ours[0])
            why = compare(ours, theirs)
            if why:
                failures.append(f"{name}: {why}: {first_difference(ours[0], theirs[0])}; root {ours[1]} vs {theirs[1]}\n{open(task).read()}")
        for name, task, leaf_scripts, default in shipped_cases():
            idx += 1
            exported, err = export(binary, task, wd, idx)
            if exported is None:
                failures.append(f"{name}: export failed: {err}")
                continue
            xml, model, leaves = exported
            leaf_scripts = {k: v for k, v in leaf_scripts.items() if k in leaves}
            if not leaf_scripts and not name.endswith("all succeed after a tick"):
                continue  # that leaf is not in this task
            lst = lambda xs: "[" + ", ".join(xs) + "]"  # noqa: E731
            ron_leaves = ", ".join(f'"{k}": {lst(v)}' for k, v in leaf_scripts.items())
            ron_script = f"Script(ticks: TICKS, until_complete: true, default: Some({lst(default)}), leaves: {{{ron_leaves}}})\n"
            oracle_script = [f"leaf {k} {','.join(LETTER[s] for s in v)}" for k, v in leaf_scripts.items()]
            oracle_script.append(f"default {','.join(LETTER[s] for s in default)}")
            ours = run_mocaman(binary, task, leaves, ron_script, wd, idx)
            theirs = run_oracle(oracle, xml, model, oracle_script, wd, idx)
            compared += 1
            events += len(ours[0])
            why = compare(ours, theirs)
            if why:
                failures.append(f"{name}: {why}: {first_difference(ours[0], theirs[0])}; root {ours[1]} vs {theirs[1]}")
    print(
        f"BehaviorTree.CPP 4.8.2: {compared} trees compared ({len(pt.scenarios())} written, {n_random} random, "
        f"{len(shipped_cases())} shipped-task runs; left out: {skipped_timeout} with a Timeout, {refused} refused by design), "
        f"{events} leaf events, {len(failures)} differ"
    )
    for f in failures:
        print(f.splitlines()[0])
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
