//! Shared test rig: the MOCA model, the controller, and a small integration harness.

#![allow(dead_code, clippy::unwrap_used, clippy::needless_range_loop)]

use mocaman_control::*;
use mocaman_robot::{Data, Model, RobotConfig, Se3, crba, nonlinear_effects};
use mocaman_safety::MotionPermission;
use nalgebra::{DMatrix, DVector};
use std::path::PathBuf;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn robot() -> (RobotConfig, Model) {
    let cfg = RobotConfig::from_file(&root().join("robots/moca/moca.ron")).unwrap();
    let model = cfg
        .load_model(&root().join("robots/moca/moca.urdf"))
        .unwrap();
    (cfg, model)
}

pub fn settings() -> ControllerConfig {
    ControllerConfig::from_file(&root().join("robots/moca/controller.ron")).unwrap()
}

pub fn controller() -> WholeBodyController {
    let (cfg, model) = robot();
    WholeBodyController::new(model, &cfg, settings(), 1e-3).unwrap()
}

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// The base at the origin and the Panda's ready pose.
pub const READY: [f64; 10] = [
    0.0,
    0.0,
    0.0,
    0.0,
    -FRAC_PI_4,
    0.0,
    -3.0 * FRAC_PI_4,
    0.0,
    FRAC_PI_2,
    FRAC_PI_4,
];

/// The EE pose at q.
pub fn ee_pose(c: &WholeBodyController, q: &[f64; 10]) -> Se3 {
    let model = c.model();
    let mut data = Data::new(model);
    mocaman_robot::forward_kinematics(model, &mut data, q);
    mocaman_robot::update_frame_placement(model, &mut data, c.ee_frame())
}

pub fn goal_at(pose: Se3, preset: Preset) -> Goal {
    Goal::hold_at(pose, preset)
}

pub fn input(q: [f64; 10], qd: [f64; 10], goal: Goal) -> ControlInput {
    ControlInput {
        q,
        qd,
        external_wrench: [0.0; 6],
        goal,
        permission: MotionPermission::Free,
    }
}

/// The plant: the base's velocity follows its commanded twist as a first-order lag with the robot
/// configuration's `velocity_lag_s` (velocity-controlled, as the simulator's base); the arm follows
/// the full rigid-body dynamics on the moving base, `M_rr qdd_r = tau + g_r (added by the robot) +
/// J_r^T F - c_r - M_rv qdd_v`. Semi-implicit Euler at dt.
pub struct Plant {
    pub model: Model,
    pub data: Data,
    pub q: [f64; 10],
    pub qd: [f64; 10],
    pub dt: f64,
    /// The base's velocity lag (s).
    pub lag_s: f64,
}

impl Plant {
    pub fn new(q: [f64; 10]) -> Self {
        let (cfg, model) = robot();
        let data = Data::new(&model);
        Self {
            model,
            data,
            q,
            qd: [0.0; 10],
            dt: 1e-3,
            lag_s: cfg.base.map_or(0.0, |b| b.velocity_lag_s),
        }
    }

    /// Apply a command with an external wrench `f_ext` at the EE frame `ee` (world-aligned).
    pub fn step(&mut self, cmd: &Command, ee: usize, f_ext: &[f64; 6]) {
        let (model, data) = (&self.model, &mut self.data);
        let yaw = self.q[2];
        let (s, c) = yaw.sin_cos();
        let t = cmd.base_twist;
        let target = [c * t[0] - s * t[1], s * t[0] + c * t[1], t[2]];
        let mut qdd_v = [0.0; 3];
        let mut v_world = [0.0; 3];
        for i in 0..3 {
            qdd_v[i] = (target[i] - self.qd[i]) / (self.lag_s + self.dt);
            v_world[i] = self.qd[i] + self.dt * qdd_v[i];
        }
        mocaman_robot::forward_kinematics(model, data, &self.q);
        mocaman_robot::frame_jacobian(model, data, ee);
        let jt_f: Vec<f64> = (0..10)
            .map(|k| (0..6).map(|r| data.frame_jacobian[(r, k)] * f_ext[r]).sum())
            .collect();
        let m = crba(model, data, &self.q).clone();
        let nle = nonlinear_effects(model, data, &self.q, &self.qd).clone();
        let mrr = DMatrix::from_fn(7, 7, |r, k| m[(3 + r, 3 + k)]);
        let rhs = DVector::from_fn(7, |r, _| {
            let coupling: f64 = (0..3).map(|k| m[(3 + r, k)] * qdd_v[k]).sum();
            // The robot adds gravity itself: the command excludes it, nle includes it.
            let g_added = {
                let mut d2 = Data::new(model);
                mocaman_robot::generalized_gravity(model, &mut d2, &self.q)[3 + r]
            };
            cmd.arm_torque_nm[r] + g_added + jt_f[3 + r] - nle[3 + r] - coupling
        });
        let qdd_r = mrr.cholesky().unwrap().solve(&rhs);
        self.qd[..3].copy_from_slice(&v_world);
        for i in 0..7 {
            self.qd[3 + i] += self.dt * qdd_r[i];
        }
        for i in 0..10 {
            self.q[i] += self.dt * self.qd[i];
        }
    }
}
