#!/usr/bin/env python3
"""Checks of the MuJoCo plant on its own (no DDS, no controller), run by run.sh before the tasks:
each asserts a property the plant must have for the lock-step runs to mean anything.

1. The FT sensor at rest reads the interface's weight and its moment about the sensor origin
   (0.47 kg; the centre of mass the URDF gives, 0.105 m and 0.15 m from the sensor frame).
2. The Panda's gravity compensation: zero torque holds the arm still (2 s).
3. The worker's spring-damper: a wrist 2 cm from the sensor pulls with 400 N/m x 2 cm on the
   sensor, beside the interface's weight.
4. The clamp lets go beyond 39.06 N.
5. The base: a 0.5 m/s step reaches 63 % after the ramp (0.5 / 3 s) plus about the lag.
6. The grasp: the hand closed at an object's grasp point welds it; half open, it lets go.
7. libfranka's rate limit: a 10 N m step is applied at 1 N m per ms.
8. A Panda reflex is reported when a joint exceeds its speed limit.
9. The scenario reader names the place of an error.
10. With MOCAMAN (the binary): MuJoCo's model is the project's robot: its mass matrix, gravity and
    EE and sensor-frame placement over the 10 coordinates agree with `mocaman inspect` (the
    project's dynamics, cross-checked against Pinocchio) at random states, so that what differs in
    the runs is the plant's physics around the model, not a model loaded differently.

Usage: plant_checks.py [MOCAMAN]   (exit status 1 when a check fails)
"""
import math
import os
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from plant import ARM, Params, Plant  # noqa: E402
from ron import RonError  # noqa: E402
from scenario import load_scenario  # noqa: E402

ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
results = []


def check(name, ok, detail):
    results.append(ok)
    print(f"  {'ok' if ok else 'FAILED'}: {name}: {detail}")


def scenario(**changes):
    s = load_scenario(os.path.join(ROOT, "tasks/co_carry.scenario.ron"))
    s["ft"]["noise_force_n"] = 0.0
    s["ft"]["noise_moment_nm"] = 0.0
    s["gestures"], s["clamp"] = [], []
    s.update(changes)
    return s


def main():
    zero3, zero7 = np.zeros(3), np.zeros(7)
    p = Plant(scenario())
    f, m = p.ft[:3], p.ft[3:]
    w = 0.47 * 9.81
    check("FT at rest", abs(np.linalg.norm(f) - w) < 0.01 and abs(m[0] - 0.105 * w) < 0.005,
          f"force {np.round(f, 3)} N (|f| {np.linalg.norm(f):.3f}, weight {w:.3f}), moment {np.round(m, 4)} N m")
    q0 = p.q()
    for _ in range(2000):
        p.step(zero7, zero3, 0.0)
    dq = float(np.max(np.abs(p.q() - q0)))
    check("gravity compensation", dq < 1e-4, f"zero torque for 2 s: the joints moved {dq:.2e} rad")

    # The worker: the wrist 2 cm beside the sensor, the clamp closed; the arm made immovable
    # (a huge armature) so that the interface does not accelerate and the sensor reads statics.
    still = Params()
    still.armature_kg_m2 = 1e9
    p = Plant(scenario(), still)
    site = p.d.site_xpos[p.ft_site].copy()
    r = p.d.site_xmat[p.ft_site].reshape(3, 3)
    path = [{"t_s": 0.0, "xyz_m": list(site + [0.02, 0, 0]), "rpy_rad": list(rpy_of(r))}]
    p.s["human"]["path"] = path
    p.clamp_closed = True
    p._wrist(0.0)
    p._couple(0.0)
    p._measure()
    f_world = r @ p.ft[:3] - np.array([0, 0, -w])
    check("coupling", abs(f_world[0] - 8.0) < 0.05 and abs(p.coupling[0] - 8.0) < 0.05,
          f"coupling {np.round(p.coupling[:3], 3)} N; the sensor, weight removed, world axes: {np.round(f_world, 3)} N")
    p.s["human"]["path"] = [{"t_s": 0.0, "xyz_m": list(site + [0.1, 0, 0]), "rpy_rad": list(rpy_of(r))}]
    p._wrist(0.0)
    p._couple(0.0)
    check("clamp lets go", p.detached_at is not None and not p.clamp_closed,
          f"40 N on the clamp: detached {p.detached_at}")

    # The base: a step of 0.5 m/s forward.
    p = Plant(scenario())
    lag = p.p.base_lag_s
    t63 = None
    for k in range(1500):
        p.step(zero7, [0.5, 0, 0], 0.0)
        if t63 is None and p.qd()[0] >= 0.63 * 0.5:
            t63 = (k + 1) * 1e-3
    ramp = 0.5 / 3.0
    ok = t63 is not None and ramp < t63 < ramp + 1.5 * lag
    check("base step", ok, f"63 % of 0.5 m/s after {t63} s (ramp {ramp:.3f} s, lag {lag} s); "
          f"after 1.5 s {p.qd()[0]:.3f} m/s")

    # The grasp: the object moved to the EE, the hand closed, then opened.
    p = Plant(scenario())
    ee = p.d.site_xpos[p.ee_site].copy()
    obj = p.objects[0]
    adr = p.m.jnt_qposadr[p.m.body_jntadr[obj]]
    p.d.qpos[adr:adr + 3] = ee
    import mujoco
    mujoco.mj_forward(p.m, p.d)
    held, rel0 = None, None
    for _ in range(1000):
        p.step(zero7, zero3, 1.0)
        if held is None and p.held is not None:
            held, rel0 = p.held, float(np.linalg.norm(p.d.xpos[obj] - p.d.site_xpos[p.ee_site]))
    for _ in range(300):
        p.step(zero7, zero3, 1.0)
    rel1 = float(np.linalg.norm(p.d.xpos[obj] - p.d.site_xpos[p.ee_site]))
    for _ in range(600):
        p.step(zero7, zero3, 0.0)
    active = int(p.d.eq_active[p.welds[0]])
    check("grasp and release", held == 0 and rel0 is not None and abs(rel1 - rel0) < 0.005
          and p.held is None and active == 0,
          f"welded at 95 % closure ({held}), the object {(rel0 or math.nan) * 1000:.1f} mm from the EE, "
          f"0.3 s later {rel1 * 1000:.1f} mm; opened: held {p.held}, weld active {active}")

    # libfranka's rate limit.
    p = Plant(scenario())
    p.p.torque_cutoff_hz = 0.0
    steps = []
    for _ in range(5):
        p.step([10.0] + [0.0] * 6, zero3, 0.0)
        steps.append(round(float(p.tau_last[0]), 6))
    check("torque rate limit", steps == [1.0, 2.0, 3.0, 4.0, 5.0], f"10 N m commanded, applied {steps}")

    # A reflex: joint 7 driven beyond 2.61 rad/s.
    p = Plant(scenario())
    for _ in range(1500):
        p.step([0.0] * 6 + [12.0], zero3, 0.0)
    check("reflex reported", bool(p.reflexes), f"{p.reflexes[:1]}")

    # The scenario reader.
    with tempfile.NamedTemporaryFile("w", suffix=".ron", delete=False) as t:
        t.write("Scenario(\n    seed: 1,\n    duration_s: 10.0,\n    human: (path: [(t_s: 0.0, xyz_m: (1.0, 2.0))]),\n)\n")
    try:
        load_scenario(t.name)
        check("scenario error", False, "a 2-value xyz_m was accepted")
    except RonError as e:
        check("scenario error", (e.line, e.col) == (4, 38) and "xyz_m" in e.message, str(e))
    os.remove(t.name)
    if len(sys.argv) > 1:
        same_model(sys.argv[1])
    passed = sum(results)
    print(f"plant checks: {passed} of {len(results)} passed")
    if passed != len(results):
        sys.exit(1)


def same_model(mocaman):
    """MuJoCo's M(q), g(q) and frame placements against `mocaman inspect` at random states."""
    import json
    import subprocess
    import mujoco
    p = Plant(scenario())
    m, d = p.m, p.d
    rng = np.random.default_rng(7)
    worst = {"M": 0.0, "g": 0.0, "ee": 0.0, "ft": 0.0}
    for _ in range(5):
        q = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-3, 3), [rng.uniform(lo, hi) for lo, hi in m.jnt_range[[m.joint(j).id for j in ARM]]]]
        for k, a in enumerate(p.qadr):
            d.qpos[a] = q[k]
        d.qvel[:] = 0
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        mm = full[np.ix_(p.vadr, p.vadr)]
        g = np.array([d.qfrc_bias[a] for a in p.vadr])
        state = json.dumps({"q": list(q), "qd": [0.0] * 10, "qdd": [0.0] * 10})
        out = {}
        for frame in ("moca_ee", "moca_ft_sensor"):
            r = subprocess.run([mocaman, "inspect", "--urdf", os.path.join(ROOT, "robots/moca/moca.urdf"),
                                "--config", os.path.join(ROOT, "robots/moca/moca.ron"), "--state", "-",
                                "--frame", frame], input=state, capture_output=True, text=True, check=True)
            out[frame] = json.loads(r.stdout)
        ref = out["moca_ee"]
        worst["M"] = max(worst["M"], float(np.max(np.abs(mm - np.array(ref["mass_matrix"])))))
        worst["g"] = max(worst["g"], float(np.max(np.abs(g - np.array(ref["gravity"])))))
        worst["ee"] = max(worst["ee"], float(np.linalg.norm(d.site_xpos[p.ee_site] - np.array(ref["frame"]["translation"]))))
        worst["ft"] = max(worst["ft"], float(np.linalg.norm(d.site_xpos[p.ft_site] - np.array(out["moca_ft_sensor"]["frame"]["translation"]))))
    ok = worst["M"] < 1e-9 and worst["g"] < 1e-9 and worst["ee"] < 1e-9 and worst["ft"] < 1e-9
    check("the same model as mocaman inspect", ok,
          f"5 random states: max |M diff| {worst['M']:.1e}, |g diff| {worst['g']:.1e}, "
          f"EE {worst['ee']:.1e} m, sensor frame {worst['ft']:.1e} m")


def rpy_of(r):
    return (math.atan2(r[2, 1], r[2, 2]), -math.asin(max(-1, min(1, r[2, 0]))), math.atan2(r[1, 0], r[0, 0]))


if __name__ == "__main__":
    main()
