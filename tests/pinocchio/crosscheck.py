#!/usr/bin/env python3
"""Cross-check `mocaman inspect` against Pinocchio (PyPI `pin`) on random states.

For each model, random (q, qd, qdd, tau) states are written to a JSON file, `mocaman inspect` is run on
each, and every output is compared with Pinocchio's own result for the same model, built by
Pinocchio's own URDF parser:

    mass_matrix       pin.crba (upper triangle, symmetrised)
    rnea              pin.rnea
    gravity           pin.computeGeneralizedGravity
    nonlinear_effects pin.nonLinearEffects
    aba               pin.aba (tau given)
    frame placement   pin.updateFramePlacements -> data.oMf
    jacobian          pin.computeFrameJacobian(.., LOCAL_WORLD_ALIGNED)
    jdot_qd           pin.getFrameClassicalAcceleration(.., LOCAL_WORLD_ALIGNED) after
                      pin.forwardKinematics(q, qd, 0)

The MOCA model is our URDF plus the mobile base of the RON configuration; on the Pinocchio side the
base is built here with Pinocchio's own joints (PX, PY, RZ) and `appendModel`, from the numbers read
out of the RON file, so that no code of ours composes the Pinocchio model.

Joints are matched by name (the two libraries may order siblings differently); continuous joints are
converted (ours: an angle; Pinocchio: cos, sin). Agreement: max |ours - pin| <= tol * max(1, max |pin|)
per quantity and state (relative, absolute near zero). Exits 1 on any disagreement.
"""

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))


def erd_path(rel):
    """A file shipped by PyPI example-robot-data (installed under cmeel.prefix)."""
    import cmeel  # noqa: F401  (present with pin)

    base = os.path.join(sys.prefix, "lib", f"python{sys.version_info.major}.{sys.version_info.minor}",
                        "site-packages", "cmeel.prefix", "share", "example-robot-data", "robots")
    path = os.path.join(base, rel)
    if not os.path.exists(path):
        raise SystemExit(f"example-robot-data file not found: {path}")
    return path


def ron_vector(text, field):
    m = re.search(field + r"\s*:\s*[\(\[]([^\)\]]*)[\)\]]", text)
    if not m:
        raise SystemExit(f"field {field} not found in the RON configuration")
    return [float(x) for x in m.group(1).split(",") if x.strip()]


def ron_scalar(text, field):
    m = re.search(field + r"\s*:\s*([-0-9.eE+]+)", text)
    if not m:
        raise SystemExit(f"field {field} not found in the RON configuration")
    return float(m.group(1))


def ron_names(text):
    m = re.search(r'joint_names\s*:\s*\(\s*"([^"]+)"\s*,\s*"([^"]+)"\s*,\s*"([^"]+)"\s*\)', text)
    link = re.search(r'link_name\s*:\s*"([^"]+)"', text)
    return list(m.groups()), link.group(1)


def rpy_matrix(r, p, y):
    return pin.rpy.rpyToMatrix(r, p, y)


def pin_model_with_base(urdf, ron):
    """Pinocchio model: PX, PY, RZ base joints carrying the chassis, the URDF appended at the mount."""
    text = open(ron).read()
    names, link = ron_names(text)
    mount_xyz = ron_vector(text, "mount_xyz_m")
    mount_rpy = ron_vector(text, "mount_rpy_rad")
    mass = ron_scalar(text, "mass_kg")
    com = ron_vector(text, "com_m")
    ixx, iyy, izz, ixy, ixz, iyz = ron_vector(text, "inertia_kg_m2")
    gravity = ron_vector(text, "gravity_m_per_s2")

    base = pin.Model()
    ident = pin.SE3.Identity()
    jx = base.addJoint(0, pin.JointModelPX(), ident, names[0])
    jy = base.addJoint(jx, pin.JointModelPY(), ident, names[1])
    jyaw = base.addJoint(jy, pin.JointModelRZ(), ident, names[2])
    inertia = pin.Inertia(mass, np.array(com),
                          np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
    base.appendBodyToJoint(jyaw, inertia, ident)
    fid = base.addFrame(pin.Frame(link, jyaw, ident, pin.FrameType.BODY))
    arm = pin.buildModelFromUrdf(urdf)
    mount = pin.SE3(rpy_matrix(*mount_rpy), np.array(mount_xyz))
    model = pin.appendModel(base, arm, fid, mount)
    # The URDF root link (panda_link0) is rigidly attached to the chassis: Pinocchio's fixed-base URDF
    # parser keeps its inertia on the universe, and appendModel moves it onto the yaw body.
    expected = mass + arm.inertias[0].mass
    if abs(model.inertias[jyaw].mass - expected) > 1e-12:
        raise SystemExit(f"appendModel: yaw body mass {model.inertias[jyaw].mass}, expected {expected}")
    model.gravity = pin.Motion(np.array(gravity), np.zeros(3))
    return model


class Mapping:
    """Our joint order and coordinates <-> Pinocchio's."""

    def __init__(self, model, our_names):
        self.model = model
        self.ids = []
        for name in our_names:
            if not model.existJointName(name):
                raise SystemExit(f"joint {name} not in the Pinocchio model")
            self.ids.append(model.getJointId(name))
        self.v_idx = [model.joints[i].idx_v for i in self.ids]

    def q_pin(self, q):
        out = pin.neutral(self.model)
        for k, jid in enumerate(self.ids):
            j = self.model.joints[jid]
            if j.nq == 2:
                out[j.idx_q] = math.cos(q[k])
                out[j.idx_q + 1] = math.sin(q[k])
            else:
                out[j.idx_q] = q[k]
        return out

    def v_pin(self, v):
        out = np.zeros(self.model.nv)
        for k, idx in enumerate(self.v_idx):
            out[idx] = v[k]
        return out

    def v_ours(self, v_pin):
        return np.array([v_pin[i] for i in self.v_idx])

    def m_ours(self, m_pin):
        return m_pin[np.ix_(self.v_idx, self.v_idx)]

    def cols_ours(self, j_pin):
        return j_pin[:, self.v_idx]


def limits(model, mapping, names, rng):
    """A random state within the position limits (unbounded joints: [-pi, pi]; base x, y: [-3, 3] m)."""
    q = []
    for jid in mapping.ids:
        j = model.joints[jid]
        lo = model.lowerPositionLimit[j.idx_q]
        hi = model.upperPositionLimit[j.idx_q]
        if j.nq == 2 or not (np.isfinite(lo) and np.isfinite(hi)) or abs(lo) > 1e3 or abs(hi) > 1e3:
            lo, hi = (-3.0, 3.0) if j.shortname().startswith("JointModelP") else (-math.pi, math.pi)
        q.append(rng.uniform(lo, hi))
    nv = len(names)
    return (np.array(q), rng.uniform(-2.0, 2.0, nv), rng.uniform(-5.0, 5.0, nv),
            rng.uniform(-20.0, 20.0, nv))


def compare(ours, ref, tol):
    ours = np.asarray(ours, dtype=float)
    ref = np.asarray(ref, dtype=float)
    if ours.shape != ref.shape:
        return float("inf")
    return float(np.max(np.abs(ours - ref)) / max(1.0, float(np.max(np.abs(ref)))))


def check_model(label, mocaman, urdf, config, frames, n_states, seed, tol, workdir):
    model = pin_model_with_base(urdf, config) if config else pin.buildModelFromUrdf(urdf)
    data = model.createData()
    rng = np.random.default_rng(seed)
    worst = {}
    failures = 0
    # One call at q = 0 learns our joint order.
    zeros = [0.0] * model.nv
    probe = run_inspect(mocaman, urdf, config, {"q": zeros, "qd": zeros, "qdd": zeros}, frames[0],
                        workdir)
    names = probe["joint_names"]
    mapping = Mapping(model, names)
    for k in range(n_states):
        frame = frames[k % len(frames)]
        q, qd, qdd, tau = limits(model, mapping, names, rng)
        state = {"q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(), "tau": tau.tolist()}
        out = run_inspect(mocaman, urdf, config, state, frame, workdir)
        qp, vp, ap, taup = mapping.q_pin(q), mapping.v_pin(qd), mapping.v_pin(qdd), mapping.v_pin(tau)

        m = pin.crba(model, data, qp)
        m = np.triu(m) + np.triu(m, 1).T
        ref = {
            "mass_matrix": mapping.m_ours(m),
            "rnea": mapping.v_ours(pin.rnea(model, data, qp, vp, ap)),
            "gravity": mapping.v_ours(pin.computeGeneralizedGravity(model, data, qp)),
            "nonlinear_effects": mapping.v_ours(pin.nonLinearEffects(model, data, qp, vp)),
            "aba": mapping.v_ours(pin.aba(model, data, qp, vp, taup)),
        }
        fid = model.getFrameId(frame)
        pin.forwardKinematics(model, data, qp, vp, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        ref["translation"] = data.oMf[fid].translation
        ref["rotation"] = data.oMf[fid].rotation
        ref["jdot_qd"] = pin.getFrameClassicalAcceleration(
            model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).vector
        ref["jacobian"] = mapping.cols_ours(
            pin.computeFrameJacobian(model, data, qp, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
        got = {key: out[key] for key in ("mass_matrix", "rnea", "gravity", "nonlinear_effects", "aba")}
        got.update({key: out["frame"][key] for key in ("translation", "rotation", "jacobian", "jdot_qd")})
        if out["frame"]["name"] != frame:
            print(f"  {label}: asked frame {frame}, got {out['frame']['name']}")
            failures += 1
        for key, r in ref.items():
            e = compare(got[key], r, tol)
            worst[key] = max(worst.get(key, 0.0), e)
            if not e <= tol:
                failures += 1
                if failures <= 5:
                    print(f"  {label} state {k} frame {frame}: {key} differs by {e:.3e}")
    summary = ", ".join(f"{key} {v:.1e}" for key, v in worst.items())
    status = "ok" if failures == 0 else f"FAILED ({failures} mismatches)"
    print(f"{label}: nv={model.nv}, {n_states} states, frames {frames}: {status}")
    print(f"  worst relative error: {summary}")
    return failures == 0, max(worst.values())


def run_inspect(mocaman, urdf, config, state, frame, workdir):
    path = os.path.join(workdir, "state.json")
    with open(path, "w") as f:
        json.dump(state, f)
    cmd = [mocaman, "inspect", "--urdf", urdf, "--state", path, "--frame", frame]
    if config:
        cmd += ["--config", config]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f"mocaman inspect failed: {' '.join(cmd)}\n{res.stderr}")
    return json.loads(res.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mocaman", required=True, help="path to the mocaman binary")
    ap.add_argument("--states", type=int, default=100)
    ap.add_argument("--seed", type=int, default=20261213)
    ap.add_argument("--tol", type=float, default=1e-9)
    args = ap.parse_args()
    moca_urdf = os.path.join(ROOT, "robots", "moca", "moca.urdf")
    moca_ron = os.path.join(ROOT, "robots", "moca", "moca.ron")
    cases = [
        ("moca (URDF + base from moca.ron)", moca_urdf, moca_ron,
         ["moca_ee", "moca_ft_sensor", "panda_link8", "panda_link4", "moca_base"]),
        ("example-robot-data panda.urdf", erd_path("panda_description/urdf/panda.urdf"), None,
         ["panda_hand", "panda_leftfinger", "panda_link5"]),
        ("example-robot-data ur5_robot.urdf", erd_path("ur_description/urdf/ur5_robot.urdf"), None,
         ["tool0", "wrist_2_link", "forearm_link"]),
        ("tests/fixtures/urdf/mixed_joints.urdf", os.path.join(ROOT, "tests", "fixtures", "urdf",
                                                              "mixed_joints.urdf"), None,
         ["tip", "bracket", "turret"]),
    ]
    ok = True
    with tempfile.TemporaryDirectory() as workdir:
        for i, (label, urdf, cfg, frames) in enumerate(cases):
            good, _ = check_model(label, args.mocaman, urdf, cfg, frames, args.states, args.seed + i,
                                  args.tol, workdir)
            ok &= good
    print(f"pinocchio cross-check: {'all models agree' if ok else 'DISAGREEMENT'} (tolerance {args.tol:g})")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
