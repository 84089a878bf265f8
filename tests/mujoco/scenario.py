"""The project's scenario files and robot configuration, read by the MuJoCo plant on its own
(`ron.py`), with the fields, defaults and meaning of engine/sim/src/scenario.rs and docs/sim.md:
a wrong type, an unknown or missing field is an error naming `file:line:col`.

Also the worker's intended wrist path: minimum jerk between waypoints (position along the line,
orientation about the fixed axis of the relative rotation), still before the first waypoint and
after the last.
"""
import math

import numpy as np

from ron import RonError, load

F64, U64, BOOL, STR = "f64", "u64", "bool", "str"


def arr(n, ty=F64):
    return ("arr", n, ty)


def vec(ty):
    return ("vec", ty)


def opt(ty):
    return ("opt", ty)


READY = [0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4]
REQUIRED = object()

# Field: (type, default). Structs are dicts; `REQUIRED` marks a field without a default.
WAYPOINT = {"t_s": (F64, REQUIRED), "xyz_m": (arr(3), REQUIRED), "rpy_rad": (arr(3), [0.0] * 3),
            "twist": (arr(6), [0.0] * 6)}
HUMAN = {
    "path": (vec(WAYPOINT), REQUIRED),
    "stiffness_n_per_m": (F64, 400.0),
    "damping_n_s_per_m": (F64, 25.0),
    "rot_stiffness_nm_per_rad": (F64, 3.0),
    "rot_damping_nm_s_per_rad": (F64, 0.3),
}
GESTURE = {"t_s": (F64, REQUIRED), "gesture": (STR, REQUIRED), "hold_s": (F64, 0.5)}
CLAMP = {"t_s": (F64, REQUIRED), "closed": (BOOL, REQUIRED), "within_m": (opt(F64), None)}
OBJECT = {"name": (STR, REQUIRED), "mass_kg": (F64, REQUIRED), "size_m": (arr(3), REQUIRED),
          "xyz_m": (arr(3), REQUIRED)}
PULL = {"t_s": (F64, REQUIRED), "duration_s": (F64, REQUIRED), "force_n": (arr(3), REQUIRED)}
FT = {"bias": (arr(6), [0.0] * 6), "noise_force_n": (F64, 1.0 / 16.0),
      "noise_moment_nm": (F64, 1.0 / 752.0), "silent_from_s": (opt(F64), None)}
MOCAP = {"rate_hz": (F64, 100.0), "noise_m": (F64, 0.0005)}
START = {"base": (arr(3), [0.0] * 3), "arm_rad": (arr(7), READY)}
PLANT = {"base_lag_s": (opt(F64), None), "interface_mass_kg": (opt(F64), None)}
SCENARIO = {
    "seed": (U64, REQUIRED),
    "duration_s": (F64, REQUIRED),
    "start": (START, {}),
    "human": (HUMAN, REQUIRED),
    "gestures": (vec(GESTURE), []),
    "clamp": (vec(CLAMP), []),
    "objects": (vec(OBJECT), []),
    "pulls": (vec(PULL), []),
    "ft": (FT, {}),
    "mocap": (MOCAP, {}),
    "no_stiffness_raise": (BOOL, False),
    "plant": (PLANT, {}),
}
GESTURES = ("double_tap", "wave_in", "wave_out", "fist", "fingers_spread")


def _err(path, node, message):
    return RonError(path, node.line, node.col, message)


def convert(path, node, ty, where):
    """The Python value of `node` checked against `ty` (`where` names the field in errors)."""
    if isinstance(ty, dict):
        if node.kind != "struct" or node.items:
            raise _err(path, node, f"`{where}`: expected a struct `(field: value, ...)`")
        out = {}
        for k, v in node.fields.items():
            if k not in ty:
                raise RonError(path, getattr(v, "key_line", v.line), getattr(v, "key_col", v.col),
                               f"`{where or node.name or 'the file'}`: unknown field `{k}`, expected one of {', '.join(ty)}")
            out[k] = convert(path, v, ty[k][0], f"{where}.{k}" if where else k)
        for k, (fty, default) in ty.items():
            if k not in out:
                if default is REQUIRED:
                    raise _err(path, node, f"`{where or 'the file'}`: missing field `{k}`")
                out[k] = convert_default(fty, default)
        return out
    if ty == F64:
        if node.kind != "num":
            raise _err(path, node, f"`{where}`: expected a number")
        v = float(node.value)
        if not math.isfinite(v):
            raise _err(path, node, f"`{where}`: {v} is not finite")
        return v
    if ty == U64:
        if node.kind != "num" or not isinstance(node.value, int) or node.value < 0:
            raise _err(path, node, f"`{where}`: expected an unsigned integer")
        return node.value
    if ty == BOOL:
        if node.kind != "bool":
            raise _err(path, node, f"`{where}`: expected true or false")
        return node.value
    if ty == STR:
        if node.kind != "str":
            raise _err(path, node, f"`{where}`: expected a string")
        return node.value
    kind = ty[0]
    if kind == "arr":
        if node.kind not in ("tuple", "list") or len(node.items) != ty[1]:
            raise _err(path, node, f"`{where}`: expected {ty[1]} values `(a, b, ...)`")
        return [convert(path, v, ty[2], f"{where}[{i}]") for i, v in enumerate(node.items)]
    if kind == "vec":
        if node.kind != "list":
            raise _err(path, node, f"`{where}`: expected a list `[...]`")
        return [convert(path, v, ty[1], f"{where}[{i}]") for i, v in enumerate(node.items)]
    if kind == "opt":
        if node.kind == "none":
            return None
        if node.kind != "some":
            raise _err(path, node, f"`{where}`: expected `Some(...)` or `None`")
        return convert(path, node.value, ty[1], where)
    raise ValueError(ty)


def convert_default(ty, default):
    if isinstance(ty, dict):
        return {k: convert_default(t, default.get(k, d)) for k, (t, d) in ty.items()}
    return default


def load_scenario(path):
    """Read and check a scenario file (RonError with the place on any problem)."""
    node = load(path)
    if node.kind != "struct" or node.name not in (None, "Scenario"):
        raise _err(path, node, "expected `Scenario(...)`")
    s = convert(path, node, SCENARIO, "")
    if not 0 < s["duration_s"] <= 3600:
        raise _err(path, node.fields["duration_s"], f"`duration_s`: {s['duration_s']} is not in (0, 3600] s")
    if not s["human"]["path"]:
        raise _err(path, node.fields["human"], "`human.path`: needs at least one waypoint")
    last = -math.inf
    for i, (w, n) in enumerate(zip(s["human"]["path"], node.fields["human"].fields["path"].items)):
        if w["t_s"] <= last:
            raise _err(path, n, f"`human.path[{i}].t_s`: {w['t_s']} is not after the previous waypoint")
        last = w["t_s"]
    for i, g in enumerate(s["gestures"]):
        n = node.fields["gestures"].items[i]
        if g["gesture"] not in GESTURES:
            raise _err(path, n, f"`gestures[{i}].gesture`: unknown gesture `{g['gesture']}` ({', '.join(GESTURES)})")
        if not 0.1 <= g["hold_s"] <= 10:
            raise _err(path, n, f"`gestures[{i}].hold_s`: {g['hold_s']} is not in [0.1, 10] s")
    for k, hi in (("base_lag_s", 1.0), ("interface_mass_kg", 5.0)):
        v = s["plant"][k]
        if v is not None and not 0 <= v <= hi:
            raise _err(path, node.fields["plant"], f"`plant.{k}`: {v} is not in [0, {hi}]")
    for i, o in enumerate(s["objects"]):
        if not (0 < o["mass_kg"] <= 20 and all(0 < x <= 2 for x in o["size_m"])):
            raise _err(path, node.fields["objects"].items[i], f"`objects[{i}]`: mass in (0, 20] kg and size in (0, 2] m")
    if s["mocap"]["rate_hz"] < 1 or s["mocap"]["rate_hz"] > 1000:
        raise _err(path, node, "`mocap.rate_hz`: not in [1, 1000]")
    return s


def load_robot(path):
    """The parts of robots/moca/moca.ron the plant builds from: gravity, the base's chassis and
    mount, the frame names. (The base's limits and lag are the controller's side: not read.)"""
    node = load(path)
    if node.kind != "struct" or node.name != "RobotConfig":
        raise _err(path, node, "expected `RobotConfig(...)`")

    def get(n, *keys):
        for k in keys:
            if n.kind == "some":
                n = n.value
            if k not in n.fields:
                raise _err(path, n, f"missing field `{k}`")
            n = n.fields[k]
        return n

    def num(n, where):
        return convert(path, n, F64, where)

    def nums(n, k, where):
        return convert(path, n, arr(k), where)

    return {
        "gravity": nums(get(node, "gravity_m_per_s2"), 3, "gravity_m_per_s2"),
        "mount_xyz": nums(get(node, "base", "mount_xyz_m"), 3, "base.mount_xyz_m"),
        "mount_rpy": nums(get(node, "base", "mount_rpy_rad"), 3, "base.mount_rpy_rad"),
        "chassis_mass": num(get(node, "base", "chassis", "mass_kg"), "base.chassis.mass_kg"),
        "chassis_com": nums(get(node, "base", "chassis", "com_m"), 3, "base.chassis.com_m"),
        "chassis_inertia": nums(get(node, "base", "chassis", "inertia_kg_m2"), 6, "base.chassis.inertia_kg_m2"),
        "ee": convert(path, get(node, "frames", "end_effector"), STR, "frames.end_effector"),
        "ft": convert(path, get(node, "frames", "ft_sensor"), STR, "frames.ft_sensor"),
        "arm_base": convert(path, get(node, "frames", "arm_base"), STR, "frames.arm_base"),
    }


def rot_rpy(rpy):
    """R = Rz(yaw) Ry(pitch) Rx(roll) (URDF's convention)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def log_rot(r):
    """The rotation vector of a rotation matrix (rad)."""
    c = max(-1.0, min(1.0, (np.trace(r) - 1) / 2))
    angle = math.acos(c)
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        return w / 2
    if math.pi - angle < 1e-6:
        # Near pi: the axis from the symmetric part.
        a = np.sqrt(np.maximum((np.diag(r) + 1) / 2, 0))
        k = int(np.argmax(a))
        axis = (r[:, k] + r[k, :]) / 2
        axis[k] = a[k] ** 2
        axis /= np.linalg.norm(axis)
        if np.dot(axis, w) < 0:
            axis = -axis
        return axis * angle
    return w * angle / (2 * math.sin(angle))


def rot_axis(axis, angle):
    """Rodrigues: rotation about a unit axis."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def _quintic_basis():
    """The quintic on [0, 1] with given end values and slopes and zero end accelerations, as
    weights of (p0, v0, p1, v1): solved once from its six end conditions."""
    rows = []
    for t, d in ((0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2)):
        rows.append([math.factorial(k) / math.factorial(k - d) * t ** (k - d) if k >= d else 0.0 for k in range(6)])
    inv = np.linalg.inv(np.array(rows))
    # Columns of inv for the conditions p0, v0, (a0 = 0), p1, v1, (a1 = 0).
    return inv[:, [0, 1, 3, 4]]


_BASIS = _quintic_basis()


def _hermite(tau):
    """(weights, derivative weights) of (p0, v0, p1, v1) at tau in [0, 1]."""
    powers = np.array([tau ** k for k in range(6)])
    dpowers = np.array([k * tau ** (k - 1) if k else 0.0 for k in range(6)])
    return powers @ _BASIS, dpowers @ _BASIS


def wrist_at(path, t):
    """(position, rotation, linear velocity, angular velocity), world frame, at `t` (s): between
    waypoints the quintic with the waypoints' velocities (`twist`) at its ends and zero end
    accelerations (minimum jerk when both are zero), still outside; the orientation R_a Exp(phi),
    phi the same quintic from 0 to log(R_a^T R_b) with the end angular velocities in R_a's frame,
    its velocity taken as R_a dphi/dt (the scenario's definition, engine/sim/src/human.rs)."""
    def pose(w):
        return np.array(w["xyz_m"]), rot_rpy(w["rpy_rad"])
    zero = np.zeros(3)
    if t <= path[0]["t_s"] or len(path) == 1:
        p, r = pose(path[0])
        return p, r, zero, zero
    for a, b in zip(path, path[1:]):
        if t < b["t_s"]:
            (pa, ra), (pb, rb) = pose(a), pose(b)
            dur = b["t_s"] - a["t_s"]
            h, dh = _hermite((t - a["t_s"]) / dur)
            va, vb = np.array(a["twist"][:3]) * dur, np.array(b["twist"][:3]) * dur
            p = h[0] * pa + h[1] * va + h[2] * pb + h[3] * vb
            v = (dh[0] * pa + dh[1] * va + dh[2] * pb + dh[3] * vb) / dur
            aa = log_rot(ra.T @ rb)
            wa, wb = ra.T @ np.array(a["twist"][3:]) * dur, ra.T @ np.array(b["twist"][3:]) * dur
            phi = h[1] * wa + h[2] * aa + h[3] * wb
            dphi = (dh[1] * wa + dh[2] * aa + dh[3] * wb) / dur
            angle = np.linalg.norm(phi)
            r = ra @ rot_axis(phi / angle, angle) if angle > 1e-12 else ra
            return p, r, v, ra @ dphi
    p, r = pose(path[-1])
    return p, r, zero, zero
