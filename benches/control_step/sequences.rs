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

/// What a sequence drives (its goal, the measured wrench, its settings).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A 0.1 m quintic EE motion over 2 s, autonomous preset.
    Quintic,
    /// A 0.3 m step of the goal in x, arm priority.
    Step,
    /// Stress: a brisk carry in base priority, the EE's reference 3 m along x in 2 s (peak 2.8
    /// m/s, 4.3 m/s^2), with the EE cap at the robot's 1.7 m/s: the base's speed and acceleration
    /// limits (the cones) and the EE cap.
    BriskCarry,
    /// Stress: the EE's speed cap (1 m/s, the worker near), the reference 0.6 m along y in 0.8 s
    /// and back (peak 1.4 m/s), arm priority.
    EeCap,
    /// Stress: a joint at its position limit while the torque rate binds: a goal step 0.45 m out
    /// and 0.25 m down (the elbow, joint 4, stretches to its limit), arm priority.
    JointLimit,
    /// Stress: a push against the torque limit: the goal turned 1 rad about x (the wrist's
    /// torques at their 12 N m) and a measured push of 40 N and 4 N m at the EE, arm priority.
    Push,
    /// Stress: all at once: the brisk carry (3 m in 2.5 s, base priority, default EE cap), the
    /// goal turned 0.8 rad and stepped 0.3 m out, a 30 N sideways push.
    AllAtOnce,
}

/// A benchmark sequence.
#[derive(Clone, Copy, Debug)]
pub struct Sequence {
    /// Its name in the benchmark's output and in BENCHMARKS.md.
    pub name: &'static str,
    /// What it drives.
    pub kind: Kind,
    /// The QP solved on every tick (`WholeBodyController::set_force_qp`).
    pub force_qp: bool,
}

/// The benchmark's sequences, in the order it prints them.
pub const SEQUENCES: [Sequence; 8] = [
    // A 0.1 m quintic EE motion over 2 s: no limit binds, the closed form is the QP's optimum.
    Sequence {
        name: "no_limit",
        kind: Kind::Quintic,
        force_qp: false,
    },
    // The same ticks with the solver forced: the QP's own cost with nothing active.
    Sequence {
        name: "qp_no_limit",
        kind: Kind::Quintic,
        force_qp: true,
    },
    // A 0.3 m step of the goal (arm priority): torque rate and joint limits bind.
    Sequence {
        name: "active_limits",
        kind: Kind::Step,
        force_qp: false,
    },
    Sequence {
        name: "stress_brisk_carry",
        kind: Kind::BriskCarry,
        force_qp: false,
    },
    Sequence {
        name: "stress_ee_cap",
        kind: Kind::EeCap,
        force_qp: false,
    },
    Sequence {
        name: "stress_joint_limit",
        kind: Kind::JointLimit,
        force_qp: false,
    },
    Sequence {
        name: "stress_push",
        kind: Kind::Push,
        force_qp: false,
    },
    Sequence {
        name: "stress_all_at_once",
        kind: Kind::AllAtOnce,
        force_qp: false,
    },
];

/// The shipped tasks whose simulated runs the benchmark replays (`recorded`).
pub const RECORDED_TASKS: [&str; 2] = ["co_carry", "co_drill"];

/// The quintic's position, speed and acceleration shares at `t` of `duration` (s).
fn quintic(t: f64, duration: f64) -> (f64, f64, f64) {
    let u = (t / duration).clamp(0.0, 1.0);
    let s = 10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5);
    if u >= 1.0 {
        return (1.0, 0.0, 0.0);
    }
    let sd = (30.0 * u.powi(2) - 60.0 * u.powi(3) + 30.0 * u.powi(4)) / duration;
    let sdd = (60.0 * u - 180.0 * u.powi(2) + 120.0 * u.powi(3)) / (duration * duration);
    (s, sd, sdd)
}

/// The measured wrench at the EE at tick `k` (world-aligned, N and N m).
pub fn wrench(seq: &Sequence, k: usize) -> [f64; 6] {
    let ramp = ((k as f64 * DT_S - 0.5) / 0.5).clamp(0.0, 1.0);
    match seq.kind {
        Kind::Push => [-40.0 * ramp, 0.0, 0.0, 4.0 * ramp, 0.0, 0.0],
        Kind::AllAtOnce => [0.0, 30.0 * ramp, 0.0, 0.0, 0.0, 0.0],
        _ => [0.0; 6],
    }
}

/// The count of ticks per solver path ([`StepStatus`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    pub closed_form: usize,
    pub active_set: usize,
    /// The extended active-set path (cones, many limits, relaxed rows).
    pub extended: usize,
    /// Clarabel.
    pub qp: usize,
    pub fallback: usize,
}

impl Counts {
    /// Count one tick.
    pub fn add(&mut self, status: &StepStatus) {
        match status {
            StepStatus::ClosedForm => self.closed_form += 1,
            StepStatus::ActiveSet { .. } => self.active_set += 1,
            StepStatus::Extended { .. } => self.extended += 1,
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
    let t_s = k as f64 * DT_S;
    let preset = match seq.kind {
        Kind::Quintic => Preset::Autonomous,
        Kind::BriskCarry | Kind::AllAtOnce => Preset::BasePriority,
        _ => Preset::ArmPriority,
    };
    let mut goal = Goal::hold_at(world_from_ee_start, preset);
    let r = &mut goal.reference;
    let turn = |r: &mut Reference, axis: [f64; 3], angle: f64| {
        let axis = nalgebra::Vector3::new(axis[0], axis[1], axis[2]);
        r.world_from_ee.rot =
            mocaman_robot::spatial::rot_about_axis(&axis, angle) * r.world_from_ee.rot;
    };
    // A quintic move of `dist` (m) along world axis `axis` over `dur` (s), from `t0` (s).
    let along = |r: &mut Reference, axis: usize, dist: f64, dur: f64, t0: f64| {
        let (s, sd, sdd) = quintic(t_s - t0, dur);
        if t_s >= t0 {
            r.world_from_ee.trans[axis] += dist * s;
            r.twist[axis] += dist * sd;
            r.accel[axis] += dist * sdd;
        }
    };
    match seq.kind {
        Kind::Quintic => along(r, 0, 0.1, 2.0, 0.0),
        Kind::Step => r.world_from_ee.trans.x += 0.3,
        Kind::BriskCarry => along(r, 0, 3.0, 2.0, 0.2),
        Kind::EeCap => {
            along(r, 1, 0.6, 0.8, 0.2);
            along(r, 1, -0.6, 0.8, 1.5);
        }
        Kind::JointLimit => {
            r.world_from_ee.trans.x += 0.45;
            r.world_from_ee.trans.z -= 0.25;
        }
        Kind::Push => turn(r, [1.0, 0.0, 0.0], 1.0),
        Kind::AllAtOnce => {
            along(r, 0, 3.0, 2.5, 0.2);
            r.world_from_ee.trans.x += 0.3;
            turn(r, [1.0, 0.0, 0.0], 0.8);
        }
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
    mut after: impl FnMut(usize, &Plant, &mut WholeBodyController, &Command),
) -> Result<Counts, String> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cfg =
        RobotConfig::from_file(&root.join("robots/moca/moca.ron")).map_err(|e| e.to_string())?;
    let model = cfg
        .load_model(&root.join("robots/moca/moca.urdf"))
        .map_err(|e| e.to_string())?;
    let mut settings = ControllerConfig::from_file(&root.join("robots/moca/controller.ron"))
        .map_err(|e| e.to_string())?;
    if seq.kind == Kind::BriskCarry {
        settings.ee_speed_cap_m_per_s = 1.7;
    }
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
            external_wrench: wrench(seq, k),
            goal: goal(seq, k, start),
            permission: MotionPermission::Free,
        };
        let cmd = step(&mut c, &input);
        counts.add(&cmd.status);
        after(k, &plant, &mut c, &cmd);
        plant.step(&cmd);
    }
    Ok(counts)
}

/// The controller's inputs and commands, tick by tick, of a simulated run of the shipped task
/// `tasks/{task}.ron` with its scenario (as `mocaman run` runs it), recorded through the
/// control crate's diagnostics (`record_inputs`).
pub fn recorded(task: &str) -> Result<Vec<(ControlInput, Command)>, String> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let task_path = root.join(format!("tasks/{task}.ron"));
    let scen_path = root.join(format!("tasks/{task}.scenario.ron"));
    let text =
        std::fs::read_to_string(&scen_path).map_err(|e| format!("{}: {e}", scen_path.display()))?;
    let scen = mocaman_sim::Scenario::parse(&scen_path.display().to_string(), &text)
        .map_err(|e| e.to_string())?;
    let opts = mocaman_runtime::RunOptions::moca(&root);
    let mut run =
        mocaman_simrun::SimRun::new(&task_path, scen, &opts).map_err(|e| e.to_string())?;
    let _ = mocaman_control::take_recorded_inputs();
    mocaman_control::record_inputs(true);
    while !run.done() {
        run.step();
    }
    mocaman_control::record_inputs(false);
    Ok(mocaman_control::take_recorded_inputs())
}

/// A fresh controller as the simulated run builds it, for replaying [`recorded`] inputs.
pub fn controller() -> Result<WholeBodyController, String> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let opts = mocaman_runtime::RunOptions::moca(&root);
    let (cfg, model, settings) = mocaman_runtime::read_robot(&opts).map_err(|e| e.to_string())?;
    WholeBodyController::new(model, &cfg, settings, DT_S).map_err(|e| e.to_string())
}
