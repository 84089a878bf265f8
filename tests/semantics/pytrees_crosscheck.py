#!/usr/bin/env python3
"""Cross-check mocaman's tree semantics against py_trees 2.6, scenario by scenario.

Each scenario is one tree of scripted leaves (a leaf returns a given list of statuses, one per tick,
then repeats the last). The script writes the tree as a mocaman task file, runs
`mocaman tick FILE --script S --json`, builds the same tree from py_trees' own composites and
decorators, ticks it the same number of times (py_trees' clock patched to the same simulated time),
and compares, tick by tick: the root's status and the ordered list of events (every node ticked,
with its status, and every running leaf halted).

Where mocaman differs on purpose (docs/tree.md: a leaf whose halt takes several ticks), the
expected mocaman trace is derived from py_trees' by the documented rule and compared to that.

Usage: pytrees_crosscheck.py MOCAMAN_BINARY [--random N] [--seed S]
"""
import importlib.metadata
import json
import os
import random
import subprocess
import sys
import tempfile

import py_trees
from py_trees import common, composites, decorators
from py_trees.behaviour import Behaviour

EVENTS = []
CLOCK = [0.0]
decorators.time.monotonic = lambda: CLOCK[0]  # py_trees' Timeout reads time.monotonic()

ST = {"Running": common.Status.RUNNING, "Success": common.Status.SUCCESS, "Failure": common.Status.FAILURE}


class ScriptLeaf(Behaviour):
    def __init__(self, name, statuses):
        super().__init__(name)
        self.statuses = statuses
        self.cursor = 0

    def update(self):
        s = self.statuses[min(self.cursor, len(self.statuses) - 1)]
        self.cursor += 1
        return ST[s]

    def terminate(self, new_status):
        if new_status == common.Status.INVALID and self.status == common.Status.RUNNING:
            EVENTS.append(["halt", self.name])


# ---- scenario trees: ("kind", name, params..., children) -------------------------------------
def leaf(name, *statuses, halt_ticks=0):
    return ("leaf", name, list(statuses), halt_ticks)


def cond(name, *statuses):
    return ("cond", name, list(statuses))


def seq(name, memory, *children):
    return ("seq", name, memory, list(children))


def sel(name, memory, *children):
    return ("sel", name, memory, list(children))


def par(name, policy, *children, synchronise=True):
    return ("par", name, policy, synchronise, list(children))


def deco(kind, name, child, arg=None):
    return (kind, name, arg, child)


def ron(node, ind=0):
    pad = "    " * ind
    k = node[0]
    if k == "leaf":
        sts = ", ".join(node[2])
        extra = f", halt_ticks: {node[3]}" if node[3] else ""
        return f'{pad}Script(name: "{node[1]}", statuses: [{sts}]{extra})'
    if k == "cond":
        return f'{pad}ScriptCondition(name: "{node[1]}", statuses: [{", ".join(node[2])}])'
    if k in ("seq", "sel"):
        kind = "Sequence" if k == "seq" else "Fallback"
        kids = ",\n".join(ron(c, ind + 1) for c in node[3])
        return f'{pad}{kind}(name: "{node[1]}", memory: {str(node[2]).lower()}, children: [\n{kids}\n{pad}])'
    if k == "par":
        pol = node[2]
        sync = f", synchronise: {str(node[3]).lower()}" if pol == "SuccessOnAll" else ""
        kids = ",\n".join(ron(c, ind + 1) for c in node[4])
        return f'{pad}Parallel(name: "{node[1]}", policy: {pol}{sync}, children: [\n{kids}\n{pad}])'
    if k == "guard":
        return f'{pad}Guard(name: "{node[1]}", condition: {ron(node[2]).strip()}, child:\n{ron(node[3], ind + 1)})'
    name, arg, child = node[1], node[2], node[3]
    field = {
        "inverter": ("Inverter", ""),
        "force_success": ("ForceSuccess", ""),
        "force_failure": ("ForceFailure", ""),
        "retry": ("Retry", f"attempts: {arg}, "),
        "repeat": ("Repeat", f"times: {'Forever' if arg is None else arg}, "),
        "timeout": ("Timeout", f"timeout_s: {arg}, "),
        "runonce": ("RunOnce", f"on: {arg}, "),
    }[k]
    return f'{pad}{field[0]}(name: "{name}", {field[1]}child:\n{ron(child, ind + 1)})'


def build(node):
    k = node[0]
    if k == "leaf":
        return ScriptLeaf(node[1], node[2])
    if k in ("seq", "sel"):
        cls = composites.Sequence if k == "seq" else composites.Selector
        return cls(name=node[1], memory=node[2], children=[build(c) for c in node[3]])
    if k == "par":
        pol = common.ParallelPolicy.SuccessOnAll(synchronise=node[3]) if node[2] == "SuccessOnAll" else common.ParallelPolicy.SuccessOnOne()
        return composites.Parallel(name=node[1], policy=pol, children=[build(c) for c in node[4]])
    if k == "guard":
        cname, statuses = node[2][1], node[2][2]
        state = {"i": 0}

        def check():
            s = statuses[min(state["i"], len(statuses) - 1)]
            state["i"] += 1
            EVENTS.append(["tick", cname, ST[s].name])
            return s == "Success"

        return decorators.EternalGuard(name=node[1], child=build(node[3]), condition=check)
    name, arg, child = node[1], node[2], build(node[3])
    if k == "inverter":
        return decorators.Inverter(name=name, child=child)
    if k == "force_success":
        return decorators.FailureIsSuccess(name=name, child=child)
    if k == "force_failure":
        return decorators.SuccessIsFailure(name=name, child=child)
    if k == "retry":
        return decorators.Retry(name=name, child=child, num_failures=arg)
    if k == "repeat":
        return decorators.Repeat(name=name, child=child, num_success=-1 if arg is None else arg)
    if k == "timeout":
        return decorators.Timeout(name=name, child=child, duration=arg)
    if k == "runonce":
        pol = common.OneShotPolicy.ON_COMPLETION if arg == "Completion" else common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION
        return decorators.OneShot(name=name, child=child, policy=pol)
    raise ValueError(k)


def run_pytrees(tree, ticks, period):
    root = build(tree)
    out = []
    for k in range(ticks):
        CLOCK[0] = k * period
        EVENTS.clear()
        for node in root.tick():
            EVENTS.append(["tick", node.name, node.status.name])
        out.append({"status": root.status.name, "events": list(EVENTS)})
    return out


def run_mocaman(binary, tree, ticks, period, workdir, idx):
    task = os.path.join(workdir, f"s{idx}.ron")
    script = os.path.join(workdir, f"s{idx}.script.ron")
    with open(task, "w") as f:
        f.write(f'Tree(name: "scenario_{idx}", root:\n{ron(tree, 1)}\n)\n')
    with open(script, "w") as f:
        f.write(f"Script(period_s: {period}, ticks: {ticks})\n")
    r = subprocess.run([binary, "tick", task, "--script", script, "--json"], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"mocaman tick failed on scenario {idx}:\n{r.stderr}\n{open(task).read()}")
    return [{"status": t["status"], "events": t["events"]} for t in json.loads(r.stdout)["ticks"]], task


def halt_ticks_of(tree, out=None):
    out = {} if out is None else out
    if tree[0] == "leaf" and tree[3]:
        out[tree[1]] = tree[3]
    for c in tree[3] if tree[0] in ("seq", "sel") else tree[4] if tree[0] == "par" else [tree[3]] if tree[0] not in ("leaf", "cond") else []:
        halt_ticks_of(c, out)
    return out


def expected_with_slow_halts(py, slow, ticks):
    """The documented difference: a leaf whose halt takes h ticks finishes halting at the start of the
    h-th tick after the one that asked, before the tree is ticked; the h - 1 ticks in between only
    drive the halt (status RUNNING, no node ticked). Then the tree goes on as py_trees would."""
    out, i = [], 0
    while len(out) < ticks and i < len(py):
        t = py[i]
        evs = [e for e in t["events"]]
        out.append({"status": t["status"], "events": evs})
        pending = max([slow.get(e[1], 0) - 1 for e in evs if e[0] == "halt"] + [0])
        for _ in range(pending):
            if len(out) < ticks:
                out.append({"status": "RUNNING", "events": []})
        i += 1
    return out[:ticks]


def strip_halt_progress(trace):
    return [{"status": t["status"], "events": [e for e in t["events"] if e[0] not in ("halt_pending", "halt_done")]} for t in trace]


def scenarios():
    S = []
    R, OK, F = "Running", "Success", "Failure"
    # Sequence, with and without memory.
    S.append(("seq all succeed", seq("s", True, leaf("a", OK), leaf("b", OK), leaf("c", OK)), 3))
    S.append(("seq memory resumes at running child", seq("s", True, leaf("a", OK), leaf("b", R, R, OK), leaf("c", OK)), 5))
    S.append(("seq no memory re-ticks earlier children", seq("s", False, leaf("a", OK), leaf("b", R, R, OK), leaf("c", OK)), 5))
    S.append(("seq no memory: earlier child fails, running later child halted", seq("s", False, leaf("a", OK, OK, F, OK), leaf("b", R), leaf("c", OK)), 5))
    S.append(("seq no memory: earlier child runs, later child halted", seq("s", False, leaf("a", OK, R, OK), leaf("b", R, R, R, OK)), 6))
    S.append(("seq memory: failure restarts from first", seq("s", True, leaf("a", OK), leaf("b", R, F, OK), leaf("c", OK)), 5))
    S.append(("seq memory: first child failure", seq("s", True, leaf("a", F, OK), leaf("b", OK)), 3))
    # Fallback (Selector).
    S.append(("fallback first success", sel("f", True, leaf("a", OK), leaf("b", OK)), 2))
    S.append(("fallback all fail", sel("f", True, leaf("a", F), leaf("b", F), leaf("c", F)), 3))
    S.append(("fallback memory resumes", sel("f", True, leaf("a", F, OK), leaf("b", R, R, OK)), 5))
    S.append(("fallback no memory: higher priority preempts and halts", sel("f", False, leaf("a", F, F, OK, F), leaf("b", R, R, R, R)), 5))
    S.append(("fallback no memory: higher priority runs, lower halted", sel("f", False, leaf("a", F, R, R, F), leaf("b", R)), 5))
    S.append(("fallback memory: earlier children reset on resume", sel("f", True, leaf("a", F, OK), leaf("b", F, R, R, OK), leaf("c", R, OK)), 6))
    # Parallel.
    S.append(("parallel all succeed, synchronised", par("p", "SuccessOnAll", leaf("a", OK, F), leaf("b", R, R, OK)), 4))
    S.append(("parallel all, not synchronised, re-ticks succeeded", par("p", "SuccessOnAll", leaf("a", OK, R, OK), leaf("b", R, R, OK), synchronise=False), 5))
    S.append(("parallel all: a failure halts the running", par("p", "SuccessOnAll", leaf("a", R, F), leaf("b", R), leaf("c", R)), 3))
    S.append(("parallel one: first success halts the running", par("p", "SuccessOnOne", leaf("a", R, R, OK), leaf("b", R)), 4))
    S.append(("parallel one: failure wins over success", par("p", "SuccessOnOne", leaf("a", OK), leaf("b", F)), 2))
    S.append(("parallel restarts after completion", par("p", "SuccessOnAll", leaf("a", OK, R, OK), leaf("b", OK)), 4))
    # Decorators.
    S.append(("inverter", seq("s", True, deco("inverter", "i1", leaf("a", R, F)), deco("inverter", "i2", leaf("b", OK))), 3))
    S.append(("force success", seq("s", True, deco("force_success", "fs", leaf("a", R, F)), leaf("b", OK)), 3))
    S.append(("force failure", seq("s", True, deco("force_failure", "ff", leaf("a", R, OK)), leaf("b", OK)), 3))
    S.append(("retry until success", deco("retry", "r", leaf("a", F, F, OK), 3), 4))
    S.append(("retry exhausted", deco("retry", "r", leaf("a", R, F, F, F, OK), 3), 7))
    S.append(("retry of a sequence", deco("retry", "r", seq("s", True, leaf("a", OK), leaf("b", F, R, OK)), 2), 6))
    S.append(("repeat n times", deco("repeat", "rp", leaf("a", OK, R, OK, OK), 3), 5))
    S.append(("repeat: failure ends it", deco("repeat", "rp", leaf("a", OK, F), 5), 4))
    S.append(("repeat forever", deco("repeat", "rp", leaf("a", OK, R), None), 5))
    S.append(("timeout fires and halts", deco("timeout", "t", leaf("a", R), 0.25), 5))
    S.append(("timeout: child finishes in time", deco("timeout", "t", leaf("a", R, OK), 0.25), 4))
    S.append(("timeout: child finishes on the deadline tick", deco("timeout", "t", leaf("a", R, R, R, OK), 0.2), 5))
    S.append(("timeout restarts with its child", seq("s", True, deco("timeout", "t", leaf("a", R, OK, R, R, R, R), 0.15), leaf("b", OK)), 8))
    S.append(("run once on completion", seq("s", True, deco("runonce", "o", leaf("a", R, F, OK), "Completion"), leaf("b", OK)), 5))
    S.append(("run once on success: failure lets it run again", seq("s", False, deco("runonce", "o", leaf("a", F, R, OK, F), "Success"), leaf("b", R)), 6))
    S.append(("run once halted is not latched", sel("f", False, leaf("p", F, F, OK, F, F), deco("runonce", "o", leaf("a", R, R, R, OK), "Completion")), 6))
    # Reactive guard (py_trees EternalGuard).
    S.append(("guard true keeps ticking", deco_guard("g", cond("c", OK), leaf("a", R, R, OK)), 4))
    S.append(("guard false halts the child", deco_guard("g", cond("c", OK, OK, F, OK), leaf("a", R)), 5))
    S.append(("guard false before start", deco_guard("g", cond("c", F, OK), leaf("a", R, OK)), 4))
    S.append(("guard in a sequence without memory", seq("s", False, leaf("x", OK), deco_guard("g", cond("c", OK, OK, F), leaf("a", R))), 4))
    # Halting through nested composites.
    S.append(("nested halt: parallel under fallback", sel("f", False, leaf("hi", F, F, OK), par("p", "SuccessOnAll", leaf("a", R), seq("s", True, leaf("b", OK), leaf("c", R)))), 4))
    S.append(("nested halt: decorators halt their child", sel("f", False, leaf("hi", F, OK), deco("retry", "r", deco("inverter", "i", leaf("a", R)), 3)), 3))
    S.append(("deep: sequence of fallbacks", seq("s", True, sel("f1", True, leaf("a", F), leaf("b", R, OK)), sel("f2", False, leaf("c", R, F), leaf("d", R, OK))), 6))
    S.append(("co_carry-like phases", seq("root", True, leaf("call", R, OK), leaf("approach", R, R, OK),
                par("reach", "SuccessOnOne", leaf("follow", R), seq("g", True, leaf("cue", R, OK), leaf("grasp", R, OK))),
                par("carry", "SuccessOnOne", leaf("follow2", R), leaf("cue2", R, R, OK))), 10))
    S.append(("recovery-like retry with run-once phases", deco("retry", "recover", seq("attempt", True, leaf("engage", OK),
                deco("runonce", "once", par("reach", "SuccessOnOne", leaf("follow", R, R, F, R), leaf("cue", R, R, R, OK)), "Success"),
                par("carry", "SuccessOnOne", leaf("follow2", R, F, R), leaf("cue2", R, R, R, R, OK))), 3), 12))
    return S


def deco_guard(name, c, child):
    return ("guard", name, c, child)


LEAF_ID = [0]


def random_tree(rng, depth):
    if depth == 0 or rng.random() < 0.3:
        LEAF_ID[0] += 1
        n = rng.randint(1, 4)
        sts = [rng.choice(["Running", "Success", "Failure"]) for _ in range(n)]
        return leaf(f"l{LEAF_ID[0]}", *sts)
    LEAF_ID[0] += 1
    name = f"n{LEAF_ID[0]}"
    k = rng.choice(["seq", "sel", "par", "inverter", "force_success", "force_failure", "retry", "repeat", "timeout", "runonce", "guard"])
    if k in ("seq", "sel"):
        kids = [random_tree(rng, depth - 1) for _ in range(rng.randint(1, 3))]
        return (seq if k == "seq" else sel)(name, rng.random() < 0.5, *kids)
    if k == "par":
        kids = [random_tree(rng, depth - 1) for _ in range(rng.randint(1, 3))]
        pol = rng.choice(["SuccessOnAll", "SuccessOnOne"])
        return par(name, pol, *kids, synchronise=rng.random() < 0.7)
    if k == "guard":
        LEAF_ID[0] += 1
        c = cond(f"c{LEAF_ID[0]}", *[rng.choice(["Success", "Success", "Failure"]) for _ in range(rng.randint(1, 4))])
        return deco_guard(name, c, random_tree(rng, depth - 1))
    arg = {"retry": rng.randint(1, 3), "repeat": rng.choice([1, 2, 3, None]), "timeout": rng.choice([0.15, 0.25, 0.45]),
           "runonce": rng.choice(["Completion", "Success"])}.get(k)
    return deco(k, name, random_tree(rng, depth - 1), arg)


def compare(name, ours, theirs):
    for k, (a, b) in enumerate(zip(ours, theirs)):
        if a != b:
            return f"{name}: tick {k + 1} differs\n  mocaman : {a}\n  py_trees: {b}"
    if len(ours) != len(theirs):
        return f"{name}: {len(ours)} ticks vs {len(theirs)}"
    return None


def main():
    binary = sys.argv[1]
    n_random = 300
    seed = 20261213
    if "--random" in sys.argv:
        n_random = int(sys.argv[sys.argv.index("--random") + 1])
    if "--seed" in sys.argv:
        seed = int(sys.argv[sys.argv.index("--seed") + 1])
    period = 0.1
    failures = []
    count = 0
    events = 0
    with tempfile.TemporaryDirectory() as wd:
        cases = [(n, t, k, False) for (n, t, k) in scenarios()]
        rng = random.Random(seed)
        for i in range(n_random):
            LEAF_ID[0] = 0
            cases.append((f"random #{i} (seed {seed})", random_tree(rng, 4), rng.randint(4, 12), False))
        # The documented difference: halts that take several ticks.
        R, OK, F = "Running", "Success", "Failure"
        cases.append(("slow halt: fallback preempts a leaf whose halt takes 2 ticks",
                      sel("f", False, leaf("hi", F, F, OK, F, F, F), leaf("slow", R, halt_ticks=2)), 8, True))
        cases.append(("slow halt: parallel completes while a leaf halts in 3 ticks",
                      seq("s", True, par("p", "SuccessOnOne", leaf("a", R, OK), leaf("slow", R, halt_ticks=3)), leaf("b", R, R, OK)), 9, True))
        for idx, (name, tree, ticks, slow) in enumerate(cases):
            ours, task = run_mocaman(binary, tree, ticks, period, wd, idx)
            theirs = run_pytrees(tree, ticks, period)
            if slow:
                theirs = expected_with_slow_halts(theirs, halt_ticks_of(tree), ticks)
                ours = strip_halt_progress(ours)
            err = compare(name, ours, theirs)
            count += 1
            events += sum(len(t["events"]) for t in ours)
            if err:
                failures.append(err + "\n" + open(task).read())
    print(f"py_trees {importlib.metadata.version('py_trees')}: {count} scenarios ({len(scenarios())} written, {n_random} random, 2 documented differences), {events} events compared, {len(failures)} differ")
    for f in failures[:5]:
        print(f)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
