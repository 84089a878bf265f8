//! The control-step benchmark's tick sequences and plant, shared by the benchmark
//! (benches/control_step.rs) and the test that pins what each sequence exercises
//! (tests/control_step_sequences.rs): the count of ticks per solver path.
//!
//! Each sequence is [`TICKS`] ticks at 1 kHz from the Panda's ready pose, on the plant the robot
//! configuration describes ([`Plant`]): the base velocity-controlled with the first-order lag
//! `velocity_lag_s` of robots/moca/moca.ron (the lag the controller leads its twist by), the arm
//! integrating the commanded accelerations.

#![allow(dead_code)] // each includer uses a part
#![allow(clippy::needless_range_loop)] // index loops over joint vectors

use mocaman_control::{
    Command, ControlInput, ControllerConfig, Goal, Preset, Reference, StepStatus,
    WholeBodyController,
};
use mocaman_robot::config::MobileBaseConfig;
use mocaman_robot::{Data, RobotConfig, Se3};
use mocaman_safety::MotionPermission;
use std::path::PathBuf;

/// Ticks per sequence (4 s at 1 kHz).
pub const TICKS: usize = 4000;

/// Control period (s).
pub const DT_S: f64 = 1e-3;

/// The Panda's ready pose on a base at the origin: (x m, y m, yaw rad, joints 1-7 rad).
pub const READY: [f64; 10] = [
    0.0,
    0.0,
    0.0,
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];

/// A benchmark sequence.
#[derive(Clone, Copy, Debug)]
pub struct Sequence {
    /// Its name in the benchmark's output and in BENCHMARKS.md.
    pub name: &'static str,
    /// A 0.3 m step of the goal in x, arm priority (else a 0.1 m quintic over 2 s, autonomous).
    pub step_goal: bool,
    /// The QP solved on every tick (`WholeBodyController::set_force_qp`).
    pub force_qp: bool,
}

/// The benchmark's sequences, in the order it prints them.
pub const SEQUENCES: [Sequence; 3] = [
    // A 0.1 m quintic EE motion over 2 s: no limit binds, the closed form is the QP's optimum.
    Sequence {
        name: "no_limit",
        step_goal: false,
        force_qp: false,
    },
    // The same ticks with the solver forced: the QP's own cost with nothing active.
    Sequence {
        name: "qp_no_limit",
        step_goal: false,
        force_qp: true,
    },
    // A 0.3 m step of the goal (arm priority): torque rate and joint limits bind.
    Sequence {
        name: "active_limits",
        step_goal: true,
        force_qp: false,
    },
];

/// The count of ticks per solver path ([`StepStatus`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    pub closed_form: usize,
    pub active_set: usize,
    pub qp: usize,
    pub fallback: usize,
}

impl Counts {
    /// Count one tick.
    pub fn add(&mut self, status: &StepStatus) {
        match status {
            StepStatus::ClosedForm => self.closed_form += 1,
            StepStatus::ActiveSet { .. } => self.active_set += 1,
            StepStatus::Qp { .. } => self.qp += 1,
            StepStatus::Fallback(_) => self.fallback += 1,
        }
    }
}

/// The benchmark's plant, as robots/moca/moca.ron describes the robot and as the simulator
/// (engine/sim/src/world.rs) integrates it: the base's world velocity follows the commanded twist
/// (within the base controller's speed and yaw-rate limits) as a first-order lag of time constant
/// `velocity_lag_s`, its acceleration within the acceleration limits; the arm follows its planned
/// joint accelerations exactly. Semi-implicit Euler at [`DT_S`].
pub struct Plant {
    /// Generalised positions (x m, y m, yaw rad, joints rad).
    pub q: [f64; 10],
    /// Generalised velocities (world-frame base velocity m/s, m/s, rad/s; joints rad/s).
    pub qd: [f64; 10],
    /// The base's velocity lag, time constant (s); a lag below one tick is an ideal base.
    pub base_lag_s: f64,
    base: MobileBaseConfig,
}

impl Plant {
    /// At rest in `q`, with the base of `base`.
    pub fn new(q: [f64; 10], base: MobileBaseConfig) -> Self {
        Self {
            q,
            qd: [0.0; 10],
            base_lag_s: base.velocity_lag_s,
            base,
        }
    }

    /// One tick under `cmd`.
    pub fn step(&mut self, cmd: &Command) {
        let b = &self.base;
        let (s, c) = self.q[2].sin_cos();
        let tw = cmd.base_twist;
        let mut target = [c * tw[0] - s * tw[1], s * tw[0] + c * tw[1], tw[2]];
        let vn = target[0].hypot(target[1]);
        if vn > b.max_speed_m_per_s {
            target[0] *= b.max_speed_m_per_s / vn;
            target[1] *= b.max_speed_m_per_s / vn;
        }
        target[2] = target[2].clamp(-b.max_yaw_rate_rad_per_s, b.max_yaw_rate_rad_per_s);
        let lag_s = self.base_lag_s.max(DT_S);
        let mut a = [0.0; 3];
        for i in 0..3 {
            a[i] = (target[i] - self.qd[i]) / lag_s;
        }
        let an = a[0].hypot(a[1]);
        if an > b.max_accel_m_per_s2 {
            a[0] *= b.max_accel_m_per_s2 / an;
            a[1] *= b.max_accel_m_per_s2 / an;
        }
        a[2] = a[2].clamp(-b.max_yaw_accel_rad_per_s2, b.max_yaw_accel_rad_per_s2);
        for i in 0..3 {
            self.qd[i] += DT_S * a[i];
        }
        for i in 3..10 {
            self.qd[i] += DT_S * cmd.qdd[i];
        }
        for i in 0..10 {
            self.q[i] += DT_S * self.qd[i];
        }
    }
}

/// The goal of tick `k` of a sequence that starts with the EE at `world_from_ee_start`.
pub fn goal(seq: &Sequence, k: usize, world_from_ee_start: Se3) -> Goal {
    let t = (k as f64 * DT_S / 2.0).min(1.0);
    let mut goal = Goal {
        reference: Reference {
            world_from_ee: world_from_ee_start,
            twist: [0.0; 6],
            accel: [0.0; 6],
        },
        preset: if seq.step_goal {
            Preset::ArmPriority
        } else {
            Preset::Autonomous
        },
        weights: None,
        stiffness: None,
        stiffness_z_n_per_m: None,
    };
    if seq.step_goal {
        goal.reference.world_from_ee.trans.x += 0.3;
    } else {
        let s = 10.0 * t.powi(3) - 15.0 * t.powi(4) + 6.0 * t.powi(5);
        let sd = (30.0 * t.powi(2) - 60.0 * t.powi(3) + 30.0 * t.powi(4)) / 2.0;
        goal.reference.world_from_ee.trans.x += 0.1 * s;
        goal.reference.twist[0] = if t < 1.0 { 0.1 * sd } else { 0.0 };
    }
    goal
}

/// Run `seq` on MOCA (robots/moca) with `plant_base_lag_s` overriding the plant's lag when given
/// (`None`: the configuration's). `step` computes each tick's command from the controller and
/// its input (the benchmark times it there); `after` sees the command and the state it was
/// computed from, before the plant moves. Returns the ticks per solver path.
pub fn run(
    seq: &Sequence,
    plant_base_lag_s: Option<f64>,
    mut step: impl FnMut(&mut WholeBodyController, &ControlInput) -> Command,
    mut after: impl FnMut(usize, &Plant, &WholeBodyController, &Command),
) -> Result<Counts, String> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cfg =
        RobotConfig::from_file(&root.join("robots/moca/moca.ron")).map_err(|e| e.to_string())?;
    let model = cfg
        .load_model(&root.join("robots/moca/moca.urdf"))
        .map_err(|e| e.to_string())?;
    let settings = ControllerConfig::from_file(&root.join("robots/moca/controller.ron"))
        .map_err(|e| e.to_string())?;
    let base = cfg
        .base
        .clone()
        .ok_or("robots/moca/moca.ron: no mobile base")?;
    let mut data = Data::new(&model);
    let ee = model
        .frame_id(&cfg.frames.end_effector)
        .map_err(|e| e.to_string())?;
    mocaman_robot::forward_kinematics(&model, &mut data, &READY);
    let start = mocaman_robot::update_frame_placement(&model, &mut data, ee);
    let mut c = WholeBodyController::new(model, &cfg, settings, DT_S).map_err(|e| e.to_string())?;
    c.set_force_qp(seq.force_qp);
    let mut plant = Plant::new(READY, base);
    if let Some(lag_s) = plant_base_lag_s {
        plant.base_lag_s = lag_s;
    }
    let mut counts = Counts::default();
    for k in 0..TICKS {
        let input = ControlInput {
            q: plant.q,
            qd: plant.qd,
            external_wrench: [0.0; 6],
            goal: goal(seq, k, start),
            permission: MotionPermission::Free,
        };
        let cmd = step(&mut c, &input);
        counts.add(&cmd.status);
        after(k, &plant, &c, &cmd);
        plant.step(&cmd);
    }
    Ok(counts)
}
