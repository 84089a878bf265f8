"""MOCA, the worker and the objects in MuJoCo (PyPI `mujoco`): a physics engine the project did
not write, built from the project's robot description and scenario files, stepped at 1 kHz.
docs/mujoco.md gives every part, value and source; in short:

- the arm: robots/moca/moca.urdf as MuJoCo's URDF compiler loads it (static links kept as
  bodies), on joints with MuJoCo's own damping and dry friction fitted to the friction Gaz et al.
  identified (IEEE RA-L 4(4), 2019; their published model), no armature (their model is link side);
  torque actuators within the URDF's effort limits; gravity compensated as the Franka does it (its
  own links and the configured end-effector load, the interface and the hand, never the held
  object), here through MuJoCo's `gravcomp` routed through the actuators; the commanded torque
  passes libfranka's default 100 Hz low-pass filter and 1000 N m/s rate limiter;
- the base: planar joints (x, y, yaw) under the Robotnik driver's command path (the latest twist
  taken every 10 ms, its own acceleration ramp) and a velocity servo per axis whose lag follows
  from its gain and the robot's real inertia; the arm's reaction forces move the base;
- the FT sensor: MuJoCo's force and torque sensors at the interface frame, measuring the
  interface (the brace side, 0.47 kg) against the flange; the SoftHand is mounted on the flange
  beside it, so it is not measured; the scenario's bias and noise are added;
- the SoftHand: a weld that activates when the hand is 95 % closed within 0.12 m of an object's
  grasp point and lets go when the hand is half open; the objects are free boxes on tables;
- the worker: a mocap body on the scenario's wrist path, coupled to the interface by the
  scenario's spring-damper while clamped; the clamp lets go above 39.06 N or 2.1 N m (the
  detachment the paper measured).
"""
import math
import os
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from scenario import load_robot, log_rot, rot_rpy, wrist_at

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
ARM = [f"panda_joint{i}" for i in range(1, 8)]
BASE = ["base_x", "base_y", "base_yaw"]

# Gaz et al. 2019, the published model's friction (their repository FrankaEmikaPandaDynModel,
# get_FrictionTorque): tau_f = phi1 / (1 + exp(-phi2 (qd + phi3))) - phi1 / (1 + exp(-phi2 phi3)).
GAZ_PHI1 = [0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489]
GAZ_PHI2 = [5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336]
GAZ_PHI3 = [0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526]


def gaz_friction_fit(v_max=1.0):
    """MuJoCo's joint friction (Coulomb `frictionloss`, N m) and `damping` (N m s/rad) per joint:
    least squares of `c sign(qd) + d qd` against the odd part of Gaz et al.'s friction over
    |qd| <= v_max (rad/s, the speeds of these tasks)."""
    v = np.linspace(-v_max, v_max, 2001)
    out = []
    for a, b, c in zip(GAZ_PHI1, GAZ_PHI2, GAZ_PHI3):
        def f(x):
            return a / (1 + np.exp(-b * (x + c))) - a / (1 + np.exp(-b * c))
        odd = (f(v) - f(-v)) / 2
        (coulomb, damping), *_ = np.linalg.lstsq(np.c_[np.sign(v), v], odd, rcond=None)
        out.append((max(coulomb, 0.0), max(damping, 0.0)))
    return out


class Params:
    """The plant's own parameters (docs/mujoco.md has the sources); the mismatch study varies
    them with `--set name=value`."""

    def __init__(self):
        # The base: the Robotnik driver (RobotnikAutomation/summit_xl_common,
        # summit_xl_control/config/summit_xl_steel_omni_control.yaml): speed and acceleration
        # limits, odometry at 100 Hz; the driver's loop takes the latest twist
        # at that rate. The velocity servo's time constant is the plant's own (no identification
        # is published): 0.15 s.
        self.base_lag_s = 0.15
        self.base_speed_m_per_s = 1.5
        self.base_accel_m_per_s2 = 3.0
        self.base_yaw_rate_rad_per_s = 3.0
        self.base_yaw_accel_rad_per_s2 = 3.0
        self.base_loop_s = 0.01
        # libfranka's defaults: torque low-pass 100 Hz, rate limit 1000 N m/s.
        self.torque_cutoff_hz = 100.0
        self.torque_rate_nm_per_s = 1000.0
        # Friction scale (1 = Gaz et al.), armature (kg m^2, 0 = Gaz et al.'s link-side model).
        self.friction_scale = 1.0
        self.armature_kg_m2 = 0.0
        # The held object's mass against the scenario's (the mismatch study).
        self.payload_scale = 1.0
        # The interface's mass outboard of the FT sensor (kg); None: the URDF's (0.47 kg).
        self.interface_mass_kg = None
        # The SoftHand: full closure in 1 s; grasp within 0.12 m at 95 % closure; release at 50 %.
        self.hand_close_s = 1.0
        self.grasp_radius_m = 0.12
        # The magnetic clamp (Kim et al. 2020: measured detachment 39.06 N, 2.1 N m).
        self.clamp_force_n = 39.06
        self.clamp_moment_nm = 2.1
        # Simulation step (s).
        self.dt_s = 0.001

    def from_scenario(self, scenario):
        """The scenario's `plant` departures (the same fields the built-in simulator honours):
        the base's lag (0, an ideal base, is one step here) and the interface's mass."""
        plant = scenario["plant"]
        if plant["base_lag_s"] is not None:
            self.base_lag_s = max(plant["base_lag_s"], self.dt_s)
        if plant["interface_mass_kg"] is not None:
            self.interface_mass_kg = plant["interface_mass_kg"]

    def set(self, text):
        name, _, value = text.partition("=")
        if not hasattr(self, name) or name.startswith("_"):
            raise ValueError(f"--set {text}: unknown parameter `{name}` ({', '.join(sorted(vars(self)))})")
        try:
            v = float(value)
        except ValueError:
            raise ValueError(f"--set {text}: `{value}` is not a number") from None
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"--set {text}: must be finite and >= 0")
        if v == 0 and name in ("base_lag_s", "base_loop_s", "hand_close_s", "dt_s"):
            raise ValueError(f"--set {text}: must be > 0")
        setattr(self, name, v)


def _pose(el):
    p = np.array([float(x) for x in el.get("pos", "0 0 0").split()])
    q = np.array([float(x) for x in el.get("quat", "1 0 0 0").split()])
    return p, q


def _compose(a, b):
    (pa, qa), (pb, qb) = a, b
    p, q = np.zeros(3), np.zeros(4)
    mujoco.mju_rotVecQuat(p, pb, qa)
    mujoco.mju_mulQuat(q, qa, qb)
    return pa + p, q


def _set_pose(el, pose):
    p, q = pose
    el.set("pos", " ".join(f"{x:.9g}" for x in p))
    el.set("quat", " ".join(f"{x:.9g}" for x in q))


def urdf_velocity_limits(urdf):
    """The arm joints' speed limits (rad/s) from the URDF's `<limit velocity=...>`."""
    root = ET.parse(urdf).getroot()
    lim = {j.get("name"): float(j.find("limit").get("velocity")) for j in root.iter("joint")
           if j.find("limit") is not None}
    return [lim[j] for j in ARM]


def build_mjcf(scenario, params, robot_ron=None, urdf=None):
    """The MJCF text of the plant for a scenario."""
    robot = load_robot(robot_ron or os.path.join(ROOT, "robots/moca/moca.ron"))
    urdf = urdf or os.path.join(ROOT, "robots/moca/moca.urdf")
    with open(urdf, encoding="utf-8") as f:
        text = f.read()
    # MuJoCo's URDF compiler, with the static links kept as bodies (the interface must stay a
    # body of its own for the FT sensor); the file itself is loaded as it is.
    i = text.index(">", text.index("<robot")) + 1
    text = text[:i] + '<mujoco><compiler fusestatic="false" discardvisual="true"/></mujoco>' + text[i:]
    arm = mujoco.MjModel.from_xml_string(text)
    tmp = os.path.join(os.environ.get("TMPDIR", "/tmp"), f"moca_urdf_{os.getpid()}.xml")
    mujoco.mj_saveLastXML(tmp, arm)
    tree = ET.parse(tmp)
    os.remove(tmp)
    arm_root = tree.getroot().find("worldbody").find("body")
    bodies = {b.get("name"): b for b in arm_root.iter("body")}
    # The saved XML rounds to 6 digits: the inertials again at full precision, from the URDF.
    for link in ET.fromstring(text).iter("link"):
        inertial = link.find("inertial")
        body = bodies.get(link.get("name"))
        if inertial is None or body is None:
            continue
        origin = inertial.find("origin")
        xyz = origin.get("xyz", "0 0 0") if origin is not None else "0 0 0"
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        i = inertial.find("inertia")
        ixx, iyy, izz, ixy, ixz, iyz = (float(i.get(k)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"))
        r = rot_rpy(rpy)
        t = r @ np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]) @ r.T  # in the link frame
        for old in body.findall("inertial"):
            body.remove(old)
        exact = ET.Element("inertial", pos=xyz, mass=inertial.find("mass").get("value"),
                           fullinertia=" ".join(repr(float(v)) for v in (t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2])))
        body.insert(0, exact)
    parents = {c: p for p in arm_root.iter("body") for c in p.findall("body")}
    link0 = bodies[robot["arm_base"]]
    iface, hand, ee, ft = bodies["moca_interface"], bodies["softhand"], bodies[robot["ee"]], bodies[robot["ft"]]
    flange = parents[iface]
    # The sensor frame in the interface's frame (URDF chain interface -> hand -> EE -> sensor).
    sensor_in_iface = _compose(_compose(_pose(hand), _pose(ee)), _pose(ft))
    # The SoftHand hangs on the flange beside the interface, not through the FT sensor.
    iface.remove(hand)
    _set_pose(hand, _compose(_pose(iface), _pose(hand)))
    flange.append(hand)
    # The sensor frame becomes a site of the interface.
    parents[ft].remove(ft)
    _set_pose(ET.SubElement(iface, "site", name="ft"), sensor_in_iface)
    ET.SubElement(ee, "site", name="ee")
    if params.interface_mass_kg is not None:
        # The interface heavier or lighter than described: mass and inertia scaled together.
        inertial = iface.find("inertial")
        k = params.interface_mass_kg / float(inertial.get("mass"))
        inertial.set("mass", repr(params.interface_mass_kg))
        inertial.set("fullinertia", " ".join(repr(float(v) * k) for v in inertial.get("fullinertia").split()))
    # Gravity compensation of the robot's own bodies, through the actuators (the Franka's).
    for name, b in bodies.items():
        if name != robot["arm_base"] and b is not ft:
            b.set("gravcomp", "1")
    fit = gaz_friction_fit()
    for j in arm_root.iter("joint"):
        k = ARM.index(j.get("name"))
        coulomb, damping = fit[k]
        j.set("frictionloss", f"{coulomb * params.friction_scale:.6g}")
        j.set("damping", f"{damping * params.friction_scale:.6g}")
        j.set("armature", f"{params.armature_kg_m2:.6g}")
        j.set("actuatorgravcomp", "true")

    m = ET.Element("mujoco", model="moca_mujoco")
    ET.SubElement(m, "compiler", angle="radian", autolimits="true")
    g = robot["gravity"]
    ET.SubElement(m, "option", timestep=f"{params.dt_s}", integrator="implicitfast",
                  gravity=f"{g[0]} {g[1]} {g[2]}", cone="elliptic")
    world = ET.SubElement(m, "worldbody")
    ET.SubElement(world, "geom", name="floor", type="plane", size="20 20 0.1")
    # The base: planar joints; its chassis from moca.ron; the arm on the mount.
    base = ET.SubElement(world, "body", name="moca_base")
    ET.SubElement(base, "joint", name="base_x", type="slide", axis="1 0 0")
    ET.SubElement(base, "joint", name="base_y", type="slide", axis="0 1 0")
    ET.SubElement(base, "joint", name="base_yaw", type="hinge", axis="0 0 1")
    ixx, iyy, izz, ixy, ixz, iyz = robot["chassis_inertia"]
    ET.SubElement(base, "inertial", pos=" ".join(map(str, robot["chassis_com"])),
                  mass=str(robot["chassis_mass"]),
                  fullinertia=f"{ixx} {iyy} {izz} {ixy} {ixz} {iyz}")
    arm_root.tag = "body"
    link0.set("pos", " ".join(map(str, robot["mount_xyz"])))
    r = robot["mount_rpy"]
    link0.set("euler", f"{r[0]} {r[1]} {r[2]}")
    link0.attrib.pop("quat", None)
    base.append(link0)
    # The worker's wrist.
    wrist = ET.SubElement(world, "body", name="wrist", mocap="true")
    ET.SubElement(wrist, "site", name="wrist", size="0.02")
    # The objects, free boxes whose frame is the grasp point (the top face's centre), each on a
    # table whose top is the box's bottom.
    equality = ET.SubElement(m, "equality")
    for k, o in enumerate(scenario["objects"]):
        (x, y, z), (a, b, c) = o["xyz_m"], o["size_m"]
        top = z - c
        ET.SubElement(world, "geom", name=f"table_{k}", type="box", size=f"0.35 0.35 {top / 2}",
                      pos=f"{x} {y} {top / 2}", rgba="0.6 0.5 0.4 1")
        body = ET.SubElement(world, "body", name=f"object_{k}", pos=f"{x} {y} {z}")
        ET.SubElement(body, "freejoint", name=f"object_{k}")
        ET.SubElement(body, "geom", type="box", size=f"{a / 2} {b / 2} {c / 2}", pos=f"0 0 {-c / 2}",
                      mass=str(o["mass_kg"] * params.payload_scale))
        ET.SubElement(equality, "weld", name=f"grasp_{k}", body1="softhand", body2=f"object_{k}",
                      active="false")
    act = ET.SubElement(m, "actuator")
    for j in ARM:
        ET.SubElement(act, "motor", name=j, joint=j)
    for j in BASE:
        ET.SubElement(act, "velocity", name=j, joint=j, kv="1")  # gains set in Plant from the inertia
    sens = ET.SubElement(m, "sensor")
    ET.SubElement(sens, "force", name="ft_force", site="ft")
    ET.SubElement(sens, "torque", name="ft_torque", site="ft")
    ET.indent(m)
    return ET.tostring(m, encoding="unicode")


class Plant:
    """One scenario's world in MuJoCo. `sense()` gives what the drivers publish at the current
    time; `step(tau, twist, hand)` applies one command for one step."""

    def __init__(self, scenario, params=None):
        self.s = scenario
        self.p = params or Params()
        self.xml = build_mjcf(scenario, self.p)
        self.m = mujoco.MjModel.from_xml_string(self.xml)
        self.d = mujoco.MjData(self.m)
        m, d, p = self.m, self.d, self.p
        self.qadr = [m.jnt_qposadr[m.joint(j).id] for j in BASE + ARM]
        self.vadr = [m.jnt_dofadr[m.joint(j).id] for j in BASE + ARM]
        for k, j in enumerate(BASE):
            d.qpos[self.qadr[k]] = scenario["start"]["base"][k]
        for k, j in enumerate(ARM):
            d.qpos[self.qadr[3 + k]] = scenario["start"]["arm_rad"][k]
        mujoco.mj_forward(m, d)
        # The base servo: gain = the robot's inertia along each base joint at the start / the lag.
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        self.base_inertia = [full[a, a] for a in self.vadr[:3]]
        self.base_act = [m.actuator(j).id for j in BASE]
        self.arm_act = [m.actuator(j).id for j in ARM]
        self.set_base_lag(p.base_lag_s)
        self.ft_site = m.site("ft").id
        self.ee_site = m.site("ee").id
        self.iface = m.body("moca_interface").id
        self.hand_body = m.body("softhand").id
        self.wrist_mocap = m.body_mocapid[m.body("wrist").id]
        self.objects = [m.body(f"object_{k}").id for k in range(len(scenario["objects"]))]
        self.welds = [m.equality(f"grasp_{k}").id for k in range(len(scenario["objects"]))]
        self.sensor_adr = (m.sensor_adr[m.sensor("ft_force").id], m.sensor_adr[m.sensor("ft_torque").id])
        self.rng = np.random.default_rng(scenario["seed"])
        self.step_ns = int(round(p.dt_s * 1e9))
        self.now_ns = 0
        self.tau_last = np.zeros(7)      # libfranka's last commanded torque (tau_J_d)
        self.twist_cmd = np.zeros(3)     # the latest twist the driver received (body frame)
        self.twist_set = np.zeros(3)     # the driver's ramped set point (body frame)
        self.hand = 0.0
        self.held = None
        self.clamp_closed = False
        self.clamp_next = 0
        self.detached_at = None
        self.coupling = np.zeros(6)      # the worker's wrench on the interface, world, at the sensor
        self.ft = np.zeros(6)
        self.ft_stamp = 0
        self.wrist_sample = None
        self.mocap_period_ns = max(1, int(round(1e9 / scenario["mocap"]["rate_hz"])))
        self.reflexes = []
        self.vmax = urdf_velocity_limits(os.path.join(ROOT, "robots/moca/moca.urdf"))
        self.max_torque_rate = 0.0
        self._wrist(0.0)
        self._measure()

    def set_base_lag(self, lag_s):
        for k, a in enumerate(self.base_act):
            self.m.actuator_gainprm[a, 0] = self.base_inertia[k] / lag_s
            self.m.actuator_biasprm[a, 2] = -self.base_inertia[k] / lag_s

    # --- what the drivers publish
    def q(self):
        return np.array([self.d.qpos[a] for a in self.qadr])

    def qd(self):
        return np.array([self.d.qvel[a] for a in self.vadr])

    def sense(self):
        """The current sample: time (ns), q and qd (10), FT (6, sensor frame) and its stamp,
        the clamp switch, the latest wrist sample (position, quaternion wxyz, stamp) or None, a
        gesture delivered now or None, and the truth for the records."""
        t_s = self.now_ns * 1e-9
        gesture = None
        if self.now_ns % 100_000_000 == 0:
            # The armband's 10 Hz stream: the pose held now (the latest gesture begun and not
            # yet released, `hold_s`), else `rest`.
            held = [g for g in self.s["gestures"] if g["t_s"] <= t_s < g["t_s"] + g["hold_s"]]
            gesture = held[-1]["gesture"] if held else "rest"
        return {
            "t": self.now_ns, "q": self.q(), "qd": self.qd(), "ft": self.ft.copy(), "ft_t": self.ft_stamp,
            "switch": self.clamp_closed, "wrist": self.wrist_sample, "gesture": gesture,
            "effort": np.array([self.d.actuator_force[a] for a in self.arm_act]),
        }

    # --- one step
    def step(self, tau, twist, hand):
        """Apply the arm torque without gravity (7, N m), the base twist (body frame: vx, vy m/s,
        wz rad/s) and the hand's closure target (0..1) for one step."""
        m, d, p = self.m, self.d, self.p
        t_s = self.now_ns * 1e-9
        dt = p.dt_s
        # The clamp as the scenario's worker operates it.
        cl = self.s["clamp"]
        while self.clamp_next < len(cl) and cl[self.clamp_next]["t_s"] <= t_s:
            c = cl[self.clamp_next]
            # `within_m`: the worker closes the clamp once the interface is that near the wrist
            # (the later clamp actions wait with it).
            if c["closed"] and c["within_m"] is not None:
                wrist = wrist_at(self.s["human"]["path"], t_s)[0]
                if np.linalg.norm(np.asarray(wrist) - d.site_xpos[self.ft_site]) > c["within_m"]:
                    break
            self.clamp_closed = c["closed"] and self.detached_at is None
            self.clamp_next += 1
        # libfranka: low-pass then rate limit against the last command; the robot adds gravity.
        tau = np.asarray(tau, dtype=float)
        if p.torque_cutoff_hz > 0:
            a = 2 * math.pi * dt * p.torque_cutoff_hz
            a = a / (a + 1)
            tau = a * tau + (1 - a) * self.tau_last
        step_max = p.torque_rate_nm_per_s * dt
        self.max_torque_rate = max(self.max_torque_rate, float(np.max(np.abs(tau - self.tau_last))) / dt)
        tau = np.clip(tau, self.tau_last - step_max, self.tau_last + step_max)
        self.tau_last = tau
        for k, a in enumerate(self.arm_act):
            d.ctrl[a] = tau[k]
        # The base driver: the latest twist every loop period; the
        # set point ramps within the acceleration limits; the servo follows it.
        self.twist_cmd = np.array(twist, dtype=float)
        loop_ns = max(1, int(round(p.base_loop_s * 1e9)))
        if self.now_ns % loop_ns == 0:
            target = self.twist_cmd.copy()
            vn = math.hypot(target[0], target[1])
            if vn > p.base_speed_m_per_s:
                target[:2] *= p.base_speed_m_per_s / vn
            target[2] = max(-p.base_yaw_rate_rad_per_s, min(p.base_yaw_rate_rad_per_s, target[2]))
            lim = np.array([p.base_accel_m_per_s2, p.base_accel_m_per_s2, p.base_yaw_accel_rad_per_s2]) * p.base_loop_s
            self.twist_set = self.twist_set + np.clip(target - self.twist_set, -lim, lim)
        yaw = d.qpos[self.qadr[2]]
        c, s = math.cos(yaw), math.sin(yaw)
        vb = self.twist_set
        world = [c * vb[0] - s * vb[1], s * vb[0] + c * vb[1], vb[2]]
        for k, a in enumerate(self.base_act):
            d.ctrl[a] = world[k]
        # The SoftHand.
        rate = dt / p.hand_close_s
        self.hand = min(hand, self.hand + rate) if hand > self.hand else max(hand, self.hand - rate)
        self._grasp()
        # The worker and the clamp, then physics.
        self._couple(t_s)
        mujoco.mj_step(m, d)
        self.now_ns += self.step_ns
        self._wrist(self.now_ns * 1e-9)
        self._measure()
        self._reflexes()

    def _grasp(self):
        m, d = self.m, self.d
        ee = d.site_xpos[self.ee_site]
        if self.held is None and self.hand >= 0.95:
            near = [(np.linalg.norm(d.xpos[b] - ee), k) for k, b in enumerate(self.objects)]
            near = [x for x in near if x[0] <= self.p.grasp_radius_m]
            if near:
                k = min(near)[1]
                # The weld holds the object where it is relative to the hand.
                ph, qh = d.xpos[self.hand_body], d.xquat[self.hand_body]
                po, qo = d.xpos[self.objects[k]], d.xquat[self.objects[k]]
                qh_inv = np.zeros(4)
                mujoco.mju_negQuat(qh_inv, qh)
                rel_p, rel_q = np.zeros(3), np.zeros(4)
                mujoco.mju_rotVecQuat(rel_p, po - ph, qh_inv)
                mujoco.mju_mulQuat(rel_q, qh_inv, qo)
                e = self.welds[k]
                m.eq_data[e, 0:3] = 0.0
                m.eq_data[e, 3:6] = rel_p
                m.eq_data[e, 6:10] = rel_q
                m.eq_data[e, 10] = 1.0
                d.eq_active[e] = 1
                self.held = k
        elif self.held is not None and self.hand <= 0.5:
            d.eq_active[self.welds[self.held]] = 0
            self.held = None

    def _wrist(self, t_s):
        p, r, v, w = wrist_at(self.s["human"]["path"], t_s)
        self.wrist_pose = (p, r, v, w)
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, r.flatten())
        self.d.mocap_pos[self.wrist_mocap] = p
        self.d.mocap_quat[self.wrist_mocap] = q

    def _couple(self, t_s):
        """The worker's wrench on the interface at the sensor frame, applied on the interface body."""
        m, d, h = self.m, self.d, self.s["human"]
        d.xfrc_applied[:] = 0.0
        self.coupling = np.zeros(6)
        if not self.clamp_closed:
            return
        p_w, r_w, v_w, w_w = self.wrist_pose
        p_s = d.site_xpos[self.ft_site].copy()
        r_s = d.site_xmat[self.ft_site].reshape(3, 3)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, self.ft_site, vel, 0)
        w_s, v_s = vel[:3], vel[3:]
        f = h["stiffness_n_per_m"] * (p_w - p_s) + h["damping_n_s_per_m"] * (v_w - v_s)
        mom = h["rot_stiffness_nm_per_rad"] * log_rot(r_w @ r_s.T) + h["rot_damping_nm_s_per_rad"] * (w_w - w_s)
        for pull in self.s["pulls"]:
            if pull["t_s"] <= t_s <= pull["t_s"] + pull["duration_s"] and pull["duration_s"] > 0:
                f = f + np.array(pull["force_n"]) * (t_s - pull["t_s"]) / pull["duration_s"]
        if np.linalg.norm(f) > self.p.clamp_force_n or np.linalg.norm(mom) > self.p.clamp_moment_nm:
            self.clamp_closed = False
            self.detached_at = (t_s, float(np.linalg.norm(f)), float(np.linalg.norm(mom)))
            return
        self.coupling = np.r_[f, mom]
        com = d.xipos[self.iface]
        d.xfrc_applied[self.iface, :3] = f
        d.xfrc_applied[self.iface, 3:] = mom + np.cross(p_s - com, f)

    def _measure(self):
        """The sensors after a step: MuJoCo's FT sensor at the current state, with bias and noise."""
        m, d, s = self.m, self.d, self.s
        t_s = self.now_ns * 1e-9
        mujoco.mj_forward(m, d)
        silent = s["ft"]["silent_from_s"] is not None and t_s >= s["ft"]["silent_from_s"]
        if not silent:
            fa, ta = self.sensor_adr
            # MuJoCo reports the force the parent (the flange) exerts on the interface; the
            # sensor reads the load the interface puts on it: the opposite.
            raw = -np.r_[d.sensordata[fa:fa + 3], d.sensordata[ta:ta + 3]]
            noise = np.r_[self.rng.normal(0, s["ft"]["noise_force_n"], 3),
                          self.rng.normal(0, s["ft"]["noise_moment_nm"], 3)]
            self.ft = raw + np.array(s["ft"]["bias"]) + noise
            self.ft_stamp = self.now_ns
        if self.now_ns % self.mocap_period_ns == 0:
            p, r, _, _ = self.wrist_pose
            p = p + self.rng.normal(0, s["mocap"]["noise_m"], 3)
            q = np.zeros(4)
            mujoco.mju_mat2Quat(q, r.flatten())
            self.wrist_sample = (p, q, self.now_ns)

    def _reflexes(self):
        """What would stop the real Panda (its reflexes): a joint beyond its speed limit or
        position range. Counted; the peer fails the run on any."""
        m, d = self.m, self.d
        for k, j in enumerate(ARM):
            jid = m.joint(j).id
            lo, hi = m.jnt_range[jid]
            q, qd = d.qpos[self.qadr[3 + k]], d.qvel[self.vadr[3 + k]]
            vmax = self.vmax[k]
            if abs(qd) > vmax or q < lo - 1e-3 or q > hi + 1e-3:
                if len(self.reflexes) < 10:
                    self.reflexes.append(f"{j} at {self.now_ns * 1e-9:.3f} s: q {q:.3f}, qd {qd:.3f}")

    def truth(self):
        """Ground truth for the records: the worker's wrench (world, at the sensor), the EE and
        sensor positions, the held object, the hand."""
        d = self.d
        return {
            "coupling": self.coupling.copy(),
            "ee": d.site_xpos[self.ee_site].copy(),
            "held": self.held,
            "hand": self.hand,
            "clamp": self.clamp_closed,
            "objects": [d.xpos[b].copy() for b in self.objects],
        }
