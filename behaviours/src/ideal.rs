//! An ideal world to run task trees against the real behaviours and the real supervisor, for tests
//! and benchmarks: the EE follows its reference exactly and the worker reacts to the robot from a
//! script. It checks task logic and the leaves' protocol with the supervisor; physics is the
//! simulator's job.

use crate::driver::Driver;
use crate::goal::{Ctx, HandCommand, MotionGoal, Snapshot, TaskGoal};
use crate::pose::pose_from_se3;
use mocaman_control::{ControllerConfig, preset_for, preset_of};
use mocaman_human::Gesture;
use mocaman_robot::Se3;
use mocaman_safety::{
    Mode, Priority, SensorSample, SupervisorConfig, SupervisorInput, SupervisorParams,
    SupervisorState,
};
use mocaman_tree::{KeyId, Status, TreeSpec, TreeState, Value};
use nalgebra::Vector3;

/// The controller settings whose presets give the ideal controller's K_z without a task's ramp:
/// the shipped ones (`robots/moca/controller.ron`).
const SETTINGS: &str = include_str!("../../robots/moca/controller.ron");
/// K_z of the preset that runs in `mode` (N/m), asked of the controller's gains.
fn preset_kz(settings: &ControllerConfig, mode: Mode) -> f64 {
    preset_of(settings, preset_for(mode)).stiffness()[2]
}

/// One millisecond (ns).
pub const MS: u64 = 1_000_000;

/// What the worker does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Act {
    /// Make a gesture.
    Gesture(Gesture),
    /// Close (true) or open the clamp.
    Clamp(bool),
}

/// When the worker acts (then after a delay).
#[derive(Clone, Copy, Debug)]
pub enum When {
    /// At this time (ns).
    At(u64),
    /// When the EE is within 1 cm of the wrist.
    NearWrist,
    /// When conjoined (with this priority, if given).
    Conjoined(Option<Priority>),
    /// When the hand has closed.
    HandClosed,
    /// When the hand has opened.
    HandOpen,
    /// When the supervisor is autonomous.
    Autonomous,
}

/// One step of the worker's script: when, the delay after it (ms), and what.
pub type Step = (When, u64, Act);

/// The ideal world: the EE is where the goal says whenever the supervisor lets it move, the
/// hand moves at 2 /s, the sensors are always fresh, the interaction force is zero.
pub struct IdealWorld {
    /// See the type.
    pub spec: TreeSpec,
    /// See the type.
    pub state: TreeState,
    /// See the type.
    pub bb: mocaman_tree::Blackboard,
    /// See the type.
    pub leaves: Vec<Box<dyn crate::leaf::Behaviour>>,
    /// See the type.
    pub cx: Ctx,
    /// See the type.
    pub sup: SupervisorState,
    /// See the type.
    pub params: SupervisorParams,
    /// See the type.
    pub wrist: Se3,
    /// See the type.
    pub clamp: bool,
    /// See the type.
    pub now: u64,
    /// See the type.
    pub log: Vec<String>,
    /// The controller settings (the presets).
    settings: ControllerConfig,
}

impl IdealWorld {
    /// The robot at its start pose, the worker's wrist 0.6 m ahead.
    pub fn new(spec: TreeSpec) -> Result<Self, String> {
        let leaves = crate::build(&spec).map_err(|e| e.join("\n"))?;
        let settings = ControllerConfig::from_text("robots/moca/controller.ron", SETTINGS)
            .map_err(|e| e.to_string())?;
        let state = TreeState::new(&spec);
        let bb = spec.blackboard();
        let ee = Se3::from_xyz_rpy(
            &Vector3::new(0.088, 0.0, 0.926),
            &Vector3::new(std::f64::consts::PI, 0.0, 0.0),
        );
        let wrist = Se3::from_xyz_rpy(
            &Vector3::new(0.6, 0.1, 0.95),
            &Vector3::new(std::f64::consts::PI, 0.0, 0.3),
        );
        Ok(Self {
            spec,
            state,
            bb,
            leaves,
            cx: Ctx {
                snapshot: Snapshot::at_rest(ee, preset_kz(&settings, Mode::Autonomous)),
                goal: TaskGoal::initial(ee),
            },
            sup: SupervisorState::new(),
            params: SupervisorParams::new(&SupervisorConfig::default())?,
            wrist,
            clamp: false,
            now: 0,
            log: Vec::new(),
            settings,
        })
    }

    fn holds(&self, w: When) -> bool {
        let s = &self.cx.snapshot;
        match w {
            When::At(t) => self.now >= t,
            When::NearWrist => (s.world_from_ee.trans - self.wrist.trans).norm() < 0.01,
            When::Conjoined(None) => s.mode.is_conjoined(),
            When::Conjoined(Some(p)) => s.mode == Mode::Conjoined(p),
            When::HandClosed => s.hand_closure >= 0.99,
            When::HandOpen => s.hand_closure <= 0.01,
            When::Autonomous => s.mode == Mode::Autonomous,
        }
    }

    /// Run at 1 kHz (tree at 100 Hz) with the worker's reactive script until the tree completes or
    /// `limit_s`. `around_tick` wraps each tree tick (to count allocations or time it).
    pub fn run(
        &mut self,
        script: &[Step],
        limit_s: f64,
        around_tick: &mut dyn FnMut(&mut dyn FnMut()),
    ) -> Status {
        let human_key: Option<KeyId> = self.spec.key("human_wrist");
        let mut step = 0usize;
        let mut armed_at: Option<u64> = None;
        let mut gesture: Option<Gesture> = None;
        while (self.now as f64) < limit_s * 1e9 {
            // The worker.
            if let Some((when, delay_ms, act)) = script.get(step) {
                if armed_at.is_none() && self.holds(*when) {
                    armed_at = Some(self.now);
                }
                if armed_at.is_some_and(|t| self.now >= t + delay_ms * MS) {
                    match act {
                        Act::Gesture(g) => gesture = Some(*g),
                        Act::Clamp(c) => self.clamp = *c,
                    }
                    self.log
                        .push(format!("{:.2} s: worker {act:?}", self.now as f64 * 1e-9));
                    step += 1;
                    armed_at = None;
                }
            }
            // The supervisor, every ms, with fresh valid sensors.
            let fresh = SensorSample {
                stamp_ns: self.now,
                finite: true,
            };
            let input = SupervisorInput {
                now_ns: self.now,
                switch_closed: self.clamp,
                ft_stamp_ns: self.now,
                ft_raw: [0.0; 6],
                wrench_sensor: [0.0; 6],
                joints: fresh,
                human_pose: Some(fresh),
                request: self.cx.goal.request(),
            };
            let before = self.sup.mode;
            let v = self.sup.step(&self.params, &input);
            if v.mode != before {
                self.log.push(format!(
                    "{:.2} s: mode {:?}",
                    self.now as f64 * 1e-9,
                    v.mode
                ));
            }
            if let Some(mocaman_safety::Event::ConjoinedEnded(r)) = v.event {
                self.cx.snapshot.conjoined_end = Some(r);
            }
            self.cx.snapshot.mode = v.mode;
            // The ideal controller's K_z follows the task's exactly, else its mode's preset's at once.
            self.cx.snapshot.stiffness_z_n_per_m = self
                .cx
                .goal
                .stiffness_z_n_per_m
                .map_or(preset_kz(&self.settings, v.mode), |r| r.at(self.now));
            self.cx.snapshot.clamp_closed = self.sup.switch_closed;
            // The ideal robot: the EE is where the goal says (when the supervisor lets it move).
            if matches!(
                v.motion,
                mocaman_safety::MotionPermission::Free | mocaman_safety::MotionPermission::Follow
            ) {
                self.cx.snapshot.world_from_ee = match self.cx.goal.motion {
                    MotionGoal::Hold(p) => p,
                    MotionGoal::Trajectory(q) => q.sample(self.now).world_from_ee,
                    MotionGoal::Follow => self.wrist,
                };
            }
            let target = if self.cx.goal.hand == HandCommand::Close {
                1.0
            } else {
                0.0
            };
            let c = &mut self.cx.snapshot.hand_closure;
            *c += (target - *c).clamp(-0.002, 0.002);
            // The tree, every 10 ms.
            if self.now.is_multiple_of(10 * MS) {
                self.cx.snapshot.gesture = gesture.take();
                if let Some(k) = human_key {
                    self.bb.set(k, Value::Pose(pose_from_se3(&self.wrist)));
                }
                let (spec, state, bb, leaves, cx, now) = (
                    &self.spec,
                    &mut self.state,
                    &mut self.bb,
                    &mut self.leaves,
                    &mut self.cx,
                    self.now,
                );
                let mut r = None;
                around_tick(&mut || {
                    let mut d = Driver::new(&mut leaves[..], &mut *cx);
                    r = Some(state.tick(spec, bb, &mut d, now, &mut ()));
                });
                self.cx.goal.tare_ft = false;
                let Some(r) = r else { return Status::Running };
                if r.status != Status::Running {
                    let why = r
                        .reason
                        .map(|x| format!(" ({}: {})", self.spec.node(x.node).name, x.text))
                        .unwrap_or_default();
                    self.log.push(format!(
                        "{:.2} s: tree {:?}{why}",
                        self.now as f64 * 1e-9,
                        r.status
                    ));
                    return r.status;
                }
            }
            self.now += MS;
        }
        Status::Running
    }
}

/// The worker of the co-carrying task (docs/spec.md §Co-carrying): calls MOCA, clamps when it has
/// reached the wrist, grasps, switches to base priority, releases, unclamps.
pub fn co_carry_worker() -> Vec<Step> {
    vec![
        (When::At(500 * MS), 0, Act::Gesture(Gesture::DoubleTap)),
        (When::NearWrist, 500, Act::Clamp(true)),
        (When::Conjoined(None), 1000, Act::Gesture(Gesture::Fist)),
        (When::HandClosed, 1500, Act::Gesture(Gesture::WaveOut)),
        (
            When::Conjoined(Some(Priority::Base)),
            2000,
            Act::Gesture(Gesture::Fist),
        ),
        (When::HandOpen, 1000, Act::Clamp(false)),
    ]
}
