//! The simulated world, stepped at 1 kHz: MOCA (the arm's rigid-body dynamics on a velocity-tracking
//! base), the SoftHand and the objects, the worker's wrist coupled to the interface through the
//! magnetic clamp, and the sensors (FT, joint state, motion capture, gestures).
//!
//! The arm: `M_rr qdd_r = tau_cmd + g_r + J_s,r^T F_c - (C qd + g)_r - M_rv qdd_v` with M, C and g
//! of the plant (the robot plus a held object's mass and inertia), `g_r` the gravity the Panda
//! compensates itself (its own links and the configured end-effector load, not the object:
//! docs/spec.md §Panda), `F_c` the coupling wrench at the FT sensor frame, `qdd_v` the base's
//! acceleration.
//! The base is velocity-controlled, so its motion is prescribed (a first-order lag towards the
//! commanded twist within the Robotnik limits) and the arm's accelerations follow from the
//! CRBA/RNEA split above rather than from ABA of the whole chain. Semi-implicit Euler.

use crate::human::{Coupling, wrist_at};
use crate::scenario::Scenario;
use mocaman_human::Gesture;
use mocaman_robot::{
    Data, Inertia, Model, Se3, crba, forward_kinematics, frame_jacobian, generalized_gravity, rnea,
    update_frame_placement,
};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Number of coordinates: base (3) + arm (7).
pub const NV: usize = 10;

/// Fixed settings of the simulated robot (sources in the doc of each).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimSettings {
    /// Step (s).
    pub dt_s: f64,
    /// Base velocity lag, time constant (s): the SUMMIT-XL's wheel controllers (a documented
    /// choice: 0.1 s).
    pub base_lag_s: f64,
    /// Base limits (docs/spec.md §Base): 1.5 m/s, 3 m/s^2, 3 rad/s, 3 rad/s^2.
    pub base_max_speed_m_per_s: f64,
    /// See above.
    pub base_max_accel_m_per_s2: f64,
    /// See above.
    pub base_max_yaw_rate_rad_per_s: f64,
    /// See above.
    pub base_max_yaw_accel_rad_per_s2: f64,
    /// SoftHand: time to close fully (s) (a documented choice: about 1 s for the SoftHand 2).
    pub hand_close_s: f64,
    /// A grasp succeeds when the object's grasp point is this close to the EE (m).
    pub grasp_radius_m: f64,
    /// The magnets let go above this force (N): the measured detachment force, 39.06 N
    /// (docs/spec.md §Clamp: the clamp transmits up to 36.54 N, its measured detachment is
    /// 39.06 +- 2.39 N). The supervisor's limit is the transmitted capacity, 36.54 N, so it ends
    /// conjoined mode before the mechanical fuse goes.
    pub clamp_force_limit_n: f64,
    /// ... or this moment (N m) (docs/spec.md §Clamp: measured 2.1 N m; a small margin above the
    /// supervisor's 2.1 N m for the same reason).
    pub clamp_moment_limit_nm: f64,
    /// The interface's mass outboard of the FT sensor (kg), its centre of mass in the sensor frame (m).
    pub interface_mass_kg: f64,
    /// See above.
    pub interface_com_m: [f64; 3],
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            base_lag_s: 0.1,
            base_max_speed_m_per_s: 1.5,
            base_max_accel_m_per_s2: 3.0,
            base_max_yaw_rate_rad_per_s: 3.0,
            base_max_yaw_accel_rad_per_s2: 3.0,
            hand_close_s: 1.0,
            grasp_radius_m: 0.12,
            clamp_force_limit_n: 39.06,
            clamp_moment_limit_nm: 2.2,
            interface_mass_kg: 0.47,
            interface_com_m: [0.0, 0.0, 0.03],
        }
    }
}

/// What the robot commands for one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuation {
    /// Arm torques without gravity (the Panda adds it) (N m).
    pub arm_torque_nm: [f64; 7],
    /// Base twist in the base frame: vx, vy (m/s), wz (rad/s).
    pub base_twist: [f64; 3],
    /// Close (true) or open the hand.
    pub hand_close: bool,
}

/// What the sensors deliver after a step (stamps in ns, the simulator's clock).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Time of this sample (ns).
    pub now_ns: u64,
    /// Joint positions (base odometry x, y, yaw in the world; arm joints).
    pub q: [f64; NV],
    /// Joint velocities (base world-frame velocity; arm).
    pub qd: [f64; NV],
    /// The latest FT sample `[f; m]` in the sensor frame (N, N m) and its stamp.
    pub ft_raw: [f64; 6],
    /// See above.
    pub ft_stamp_ns: u64,
    /// The latest motion-capture sample of the wrist and its stamp, once one has arrived.
    pub wrist: Option<(Se3, u64)>,
    /// The armband's gesture sample delivered this step: every 100 ms the pose held (`rest`
    /// when none), as a Myo driver streams it.
    pub gesture: Option<Gesture>,
    /// The clamp switch (true = closed).
    pub switch_closed: bool,
    /// SoftHand closure, 0 to 1.
    pub hand_closure: f64,
}

/// Ground truth, for recording and the summary (the robot never reads it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truth {
    /// The coupling wrench on the interface, world-aligned at the sensor origin `[f; m]`: what the
    /// worker applies (the worker feels the opposite).
    pub coupling_world: [f64; 6],
    /// The worker's wrist pose (the intended path).
    pub world_from_wrist: Se3,
    /// The EE pose.
    pub world_from_ee: Se3,
    /// The index of the held object.
    pub held: Option<usize>,
    /// The clamp let go this step (force or moment above its capacity).
    pub clamp_detached: bool,
}

/// The world.
pub struct World {
    /// The scenario.
    pub scenario: Scenario,
    /// Settings.
    pub settings: SimSettings,
    model: Model,
    held_models: Vec<Model>,
    data: Data,
    data_g: Data,
    ee: usize,
    sensor: usize,
    /// Joint positions.
    pub q: [f64; NV],
    /// Joint velocities.
    pub qd: [f64; NV],
    now_ns: u64,
    hand: f64,
    held: Option<usize>,
    /// Object grasp points in the world (m).
    pub objects_xyz: Vec<Vector3<f64>>,
    clamp_closed: bool,
    clamp_next: usize,
    /// The interface's position (the FT sensor frame's origin) at the last step, world (m):
    /// what a clamp action with `within_m` waits on. Infinite before the first step.
    world_from_sensor_xyz_m: Vector3<f64>,
    gesture_pending: Option<Gesture>,
    coupling: Coupling,
    rng: ChaCha8Rng,
    ft_raw: [f64; 6],
    ft_stamp_ns: u64,
    wrist_sample: Option<(Se3, u64)>,
    mocap_period_ns: u64,
    truth: Truth,
}

fn add_object(model: &Model, ee: usize, mass: f64, size: [f64; 3]) -> Model {
    let mut m = model.clone();
    let f = &model.frames[ee];
    let (a, b, c) = (size[0], size[1], size[2]);
    let i_box = Matrix3::from_diagonal(&Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b))
        * (mass / 12.0);
    let x = f.joint_from_frame;
    let obj = Inertia {
        mass,
        com: x.trans,
        inertia_com: x.rot * i_box * x.rot.transpose(),
    };
    m.bodies[f.parent_joint] = m.bodies[f.parent_joint].add(&obj);
    m
}

impl World {
    /// The world of a scenario; `model` is the robot (URDF + configuration), `ee` and `sensor` its
    /// EE and FT-sensor frame ids.
    pub fn new(
        scenario: Scenario,
        settings: SimSettings,
        model: Model,
        ee: usize,
        sensor: usize,
    ) -> Self {
        let mut q = [0.0; NV];
        q[..3].copy_from_slice(&scenario.start.base);
        q[3..].copy_from_slice(&scenario.start.arm_rad);
        let held_models = scenario
            .objects
            .iter()
            .map(|o| add_object(&model, ee, o.mass_kg, o.size_m))
            .collect();
        let objects_xyz = scenario
            .objects
            .iter()
            .map(|o| Vector3::from(o.xyz_m))
            .collect();
        let data = Data::new(&model);
        let data_g = Data::new(&model);
        let coupling = Coupling::from_spec(&scenario.human);
        let rng = ChaCha8Rng::seed_from_u64(scenario.seed);
        let mocap_period_ns = (1e9 / scenario.mocap.rate_hz).round() as u64;
        let w0 = wrist_at(&scenario.human.path, 0.0).0;
        let mut w = Self {
            scenario,
            settings,
            model,
            held_models,
            data,
            data_g,
            ee,
            sensor,
            q,
            qd: [0.0; NV],
            now_ns: 0,
            hand: 0.0,
            held: None,
            objects_xyz,
            clamp_closed: false,
            clamp_next: 0,
            world_from_sensor_xyz_m: Vector3::repeat(f64::INFINITY),
            gesture_pending: None,
            coupling,
            rng,
            ft_raw: [0.0; 6],
            ft_stamp_ns: 0,
            wrist_sample: None,
            mocap_period_ns: mocap_period_ns.max(1),
            truth: Truth {
                coupling_world: [0.0; 6],
                world_from_wrist: w0,
                world_from_ee: Se3::identity(),
                held: None,
                clamp_detached: false,
            },
        };
        w.measure();
        w
    }

    /// Time (ns).
    pub fn now_ns(&self) -> u64 {
        self.now_ns
    }

    /// Ground truth after the last step.
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    /// The sensors after the last step.
    pub fn sensors(&mut self) -> Sensors {
        let gesture = self.gesture_pending.take();
        Sensors {
            now_ns: self.now_ns,
            q: self.q,
            qd: self.qd,
            ft_raw: self.ft_raw,
            ft_stamp_ns: self.ft_stamp_ns,
            wrist: self.wrist_sample,
            gesture,
            switch_closed: self.clamp_closed,
            hand_closure: self.hand,
        }
    }

    /// One step with the given actuation.
    pub fn step(&mut self, act: &Actuation) {
        let dt = self.settings.dt_s;
        let t_s = self.now_ns as f64 * 1e-9;
        // Scripted clamp actions and gestures (gestures reach the robot at 10 Hz).
        while let Some(c) = self.scenario.clamp.get(self.clamp_next) {
            if c.t_s > t_s {
                break;
            }
            if c.closed
                && let Some(r) = c.within_m
                && (wrist_at(&self.scenario.human.path, t_s).0.trans - self.world_from_sensor_xyz_m)
                    .norm()
                    > r
            {
                break;
            }
            self.clamp_closed = c.closed;
            self.clamp_next += 1;
        }
        // The armband's 10 Hz stream: the pose held now (the latest gesture begun and not yet
        // released), else `rest`.
        if self.now_ns.is_multiple_of(100_000_000) {
            let held = self
                .scenario
                .gestures
                .iter()
                .rev()
                .find(|g| g.t_s <= t_s && t_s < g.t_s + g.hold_s);
            self.gesture_pending = Some(
                held.and_then(|g| Gesture::parse(&g.gesture))
                    .unwrap_or(Gesture::Rest),
            );
        }
        // Base: first-order lag towards the commanded twist, within the limits.
        let s = self.settings;
        let (sy, cy) = self.q[2].sin_cos();
        let t = act.base_twist;
        let mut target = [cy * t[0] - sy * t[1], sy * t[0] + cy * t[1], t[2]];
        let vn = (target[0] * target[0] + target[1] * target[1]).sqrt();
        if vn > s.base_max_speed_m_per_s {
            target[0] *= s.base_max_speed_m_per_s / vn;
            target[1] *= s.base_max_speed_m_per_s / vn;
        }
        target[2] = target[2].clamp(
            -s.base_max_yaw_rate_rad_per_s,
            s.base_max_yaw_rate_rad_per_s,
        );
        let mut qdd = [0.0; NV];
        let mut a = [0.0; 3];
        // A lag below one step is an ideal base: it reaches the command within the step.
        let lag_s = s.base_lag_s.max(dt);
        for i in 0..3 {
            a[i] = (target[i] - self.qd[i]) / lag_s;
        }
        let an = (a[0] * a[0] + a[1] * a[1]).sqrt();
        if an > s.base_max_accel_m_per_s2 {
            a[0] *= s.base_max_accel_m_per_s2 / an;
            a[1] *= s.base_max_accel_m_per_s2 / an;
        }
        a[2] = a[2].clamp(
            -s.base_max_yaw_accel_rad_per_s2,
            s.base_max_yaw_accel_rad_per_s2,
        );
        qdd[..3].copy_from_slice(&a);
        // Arm dynamics on the moving base.
        let coupling = self.truth.coupling_world;
        let model = match self.held {
            Some(i) => &self.held_models[i],
            None => &self.model,
        };
        // `measure` left the sensor frame's Jacobian at this q in `data` (the held object changes
        // inertia, not kinematics): no second forward pass here.
        let mut jt_f = [0.0; NV];
        for (k, v) in jt_f.iter_mut().enumerate() {
            *v = (0..6)
                .map(|r| self.data.frame_jacobian[(r, k)] * coupling[r])
                .sum();
        }
        let m = crba(model, &mut self.data, &self.q);
        let mrr: SMatrix<f64, 7, 7> = SMatrix::from_fn(|r, c| m[(3 + r, 3 + c)]);
        let bias = rnea(model, &mut self.data, &self.q, &self.qd, &qdd);
        let mut rhs: SVector<f64, 7> = SVector::zeros();
        for r in 0..7 {
            rhs[r] = -bias[3 + r];
        }
        // The Panda's own gravity compensation: of the robot without the object.
        let g_free = generalized_gravity(&self.model, &mut self.data_g, &self.q);
        for r in 0..7 {
            rhs[r] += act.arm_torque_nm[r] + g_free[3 + r] + jt_f[3 + r];
        }
        let qdd_r = match mrr.cholesky() {
            Some(ch) => ch.solve(&rhs),
            None => SVector::zeros(),
        };
        for i in 0..3 {
            self.qd[i] += a[i] * dt;
        }
        for i in 0..7 {
            self.qd[3 + i] += qdd_r[i] * dt;
        }
        for i in 0..NV {
            self.q[i] += self.qd[i] * dt;
        }
        // The hand, grasp and release.
        let rate = dt / s.hand_close_s;
        self.hand = if act.hand_close {
            (self.hand + rate).min(1.0)
        } else {
            (self.hand - rate).max(0.0)
        };
        self.now_ns += (dt * 1e9).round() as u64;
        self.measure();
    }

    /// Kinematics, coupling, hand-object contact and sensors at the current state.
    fn measure(&mut self) {
        let s = self.settings;
        let t_s = self.now_ns as f64 * 1e-9;
        let model = match self.held {
            Some(i) => &self.held_models[i],
            None => &self.model,
        };
        forward_kinematics(model, &mut self.data, &self.q);
        let world_from_ee = update_frame_placement(model, &mut self.data, self.ee);
        let world_from_sensor = update_frame_placement(model, &mut self.data, self.sensor);
        self.world_from_sensor_xyz_m = world_from_sensor.trans;
        frame_jacobian(model, &mut self.data, self.sensor);
        let mut v_s = [0.0; 6];
        for (r, v) in v_s.iter_mut().enumerate() {
            *v = (0..NV)
                .map(|k| self.data.frame_jacobian[(r, k)] * self.qd[k])
                .sum();
        }
        // Grasp when closed near an object; release when the hand opens.
        if self.held.is_none() && self.hand >= 0.95 {
            let near = self
                .objects_xyz
                .iter()
                .enumerate()
                .map(|(i, p)| (i, (p - world_from_ee.trans).norm()))
                .filter(|(_, d)| *d <= s.grasp_radius_m)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((i, _)) = near {
                self.held = Some(i);
            }
        } else if let Some(i) = self.held {
            self.objects_xyz[i] = world_from_ee.trans;
            if self.hand <= 0.5 {
                self.held = None;
            }
        }
        // The worker's wrist and the coupling through the clamp.
        let (world_from_wrist, wrist_twist) = wrist_at(&self.scenario.human.path, t_s);
        let mut wrench = [0.0; 6];
        let mut detached = false;
        if self.clamp_closed {
            wrench =
                self.coupling
                    .wrench(&world_from_wrist, &wrist_twist, &world_from_sensor, &v_s);
            for p in &self.scenario.pulls {
                let f = p.force_at(t_s);
                for i in 0..3 {
                    wrench[i] += f[i];
                }
            }
            let f = Vector3::new(wrench[0], wrench[1], wrench[2]).norm();
            let m = Vector3::new(wrench[3], wrench[4], wrench[5]).norm();
            if f > s.clamp_force_limit_n || m > s.clamp_moment_limit_nm {
                self.clamp_closed = false;
                detached = true;
                wrench = [0.0; 6];
            }
        }
        // FT sensor: the coupling wrench and the interface's weight, in the sensor frame, plus the
        // bias and noise; nothing new once it has gone silent.
        let silent = self.scenario.ft.silent_from_s.is_some_and(|t0| t_s >= t0);
        if !silent {
            let r_ws = world_from_sensor.rot;
            let g = model.gravity;
            let f_w = Vector3::new(wrench[0], wrench[1], wrench[2]) + g * s.interface_mass_kg;
            let m_w = Vector3::new(wrench[3], wrench[4], wrench[5]);
            let f_s = r_ws.transpose() * f_w;
            let weight_s = r_ws.transpose() * (g * s.interface_mass_kg);
            let m_s = r_ws.transpose() * m_w + Vector3::from(s.interface_com_m).cross(&weight_s);
            let nf = Normal::new(0.0, s_or(self.scenario.ft.noise_force_n)).ok();
            let nm = Normal::new(0.0, s_or(self.scenario.ft.noise_moment_nm)).ok();
            let b = self.scenario.ft.bias;
            for i in 0..3 {
                let e = nf.map(|n| n.sample(&mut self.rng)).unwrap_or(0.0);
                self.ft_raw[i] = f_s[i] + b[i] + e;
            }
            for i in 0..3 {
                let e = nm.map(|n| n.sample(&mut self.rng)).unwrap_or(0.0);
                self.ft_raw[3 + i] = m_s[i] + b[3 + i] + e;
            }
            self.ft_stamp_ns = self.now_ns;
        }
        // Motion capture at its rate.
        if self.now_ns.is_multiple_of(self.mocap_period_ns) {
            let n = Normal::new(0.0, s_or(self.scenario.mocap.noise_m)).ok();
            let mut p = world_from_wrist;
            for i in 0..3 {
                p.trans[i] += n.map(|n| n.sample(&mut self.rng)).unwrap_or(0.0);
            }
            self.wrist_sample = Some((p, self.now_ns));
        }
        self.truth = Truth {
            coupling_world: wrench,
            world_from_wrist,
            world_from_ee,
            held: self.held,
            clamp_detached: detached,
        };
    }
}

/// A standard deviation usable by `Normal` (a tiny positive floor for 0).
fn s_or(x: f64) -> f64 {
    x.max(1e-300)
}
