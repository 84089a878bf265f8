//! The robot's software, apart from any world: the same code runs against the simulator
//! (`mocaman-simrun`) and against the robot (the ROS 2 backend, `mocaman-ros2`).
//!
//! Two parts, so that the backend can run them on two threads:
//! - [`ControlLoop`], every 1 ms: the admittance interface, the safety supervisor, the whole-body
//!   controller. [`ControlLoop::sense`] reads the [`Measurements`] and gives the [`TreeInput`];
//!   [`ControlLoop::act`] turns the tree's latest [`TreeOutput`] into the actuation.
//! - [`TaskRunner`], every 10 ms: the task tree, reading the latest [`TreeInput`] and writing a
//!   [`TreeOutput`].
//!
//! Both hand-off types are `Copy`, so a backend can pass them through wait-free buffers. One-shot
//! events cross as sequence numbers (a gesture, a tare request), so that a reader that sees the
//! same value twice, or misses one, can tell.

use crate::error::RunError;
use mocaman_behaviours::{
    Behaviour, Ctx, Driver, HandCommand, LeafCall, MotionGoal, Registry, Snapshot, TaskGoal, build,
    pose_from_se3,
};
use mocaman_control::{
    Command, ControlInput, ControllerConfig, Gains, Goal, Preset, Reference, WholeBodyController,
    preset_for,
};
use mocaman_human::{
    AdmittanceConfig, AdmittanceFault, AdmittanceInterface, Gesture, GestureDecoder,
};
use mocaman_robot::{Model, RobotConfig, Se3};
use mocaman_safety::{
    EndReason, Event, Mode, MotionPermission, Request, SensorSample, SupervisorConfig,
    SupervisorInput, SupervisorParams, SupervisorState, Verdict,
};
use mocaman_tree::{Blackboard, KeyId, Kind, Status, TreeSpec, TreeState, Value};
use std::path::Path;

/// What the robot's sensors report for one control cycle. Times are the robot's clock (ns), the
/// clock of the messages' stamps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurements {
    /// The cycle's time (ns).
    pub now_ns: u64,
    /// Base `[x (m), y (m), yaw (rad)]` in the world frame, then the 7 arm joints (rad).
    pub q: [f64; 10],
    /// Their rates: base in world axes (m/s, rad/s), arm (rad/s).
    pub qd: [f64; 10],
    /// When the joint state (arm and base) was measured (ns); 0 when it is stale or missing.
    pub joints_stamp_ns: u64,
    /// Raw FT reading in the sensor frame, `[f (N); m (N m)]`.
    pub ft_raw: [f64; 6],
    /// When it was measured (ns).
    pub ft_stamp_ns: u64,
    /// The clamp's switch (true = closed).
    pub switch_closed: bool,
    /// The worker's wrist pose `world_from_wrist` and its stamp (ns), if any arrived.
    pub wrist: Option<(Se3, u64)>,
    /// The armband's latest gesture sample since the previous cycle: the pose it recognises,
    /// `rest` included, streamed at about 10 Hz while held (the control loop decodes the stream
    /// into events: a held fist is one event).
    pub gesture: Option<Gesture>,
    /// SoftHand closure, 0 (open) to 1 (closed).
    pub hand_closure: f64,
}

/// What the control loop hands the tree each cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TreeInput {
    /// The cycle's time (ns).
    pub now_ns: u64,
    /// The snapshot the leaves read (its `gesture` is the latest one, see `gesture_seq`).
    pub snapshot: Snapshot,
    /// Counts the gestures so far: the tree delivers `snapshot.gesture` once per new value.
    pub gesture_seq: u32,
    /// The worker's wrist in the EE's convention (`world_from_wrist * sensor_from_ee`), when its
    /// latest sample is within the supervisor's human-pose watchdog.
    pub wrist_fresh: Option<Se3>,
}

/// What the tree hands the control loop after each tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TreeOutput {
    /// The goal the leaves wrote (its `tare_ft` is always false: see `tare_seq`).
    pub goal: TaskGoal,
    /// Counts the tare requests so far: the control loop tares once per new value.
    pub tare_seq: u32,
    /// Counts the fault resets asked for so far (an operator's, outside the tree): the control
    /// loop asks the supervisor for `ResetFault` once per new value (granted only with valid
    /// sensors).
    pub reset_seq: u32,
    /// The tree's status after the tick.
    pub status: Status,
    /// The deepest running leaf, if any.
    pub active_leaf: Option<u16>,
    /// The root child running (the phase), if any.
    pub phase: Option<usize>,
}

/// What [`ControlLoop::sense`] found this cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensed {
    /// The EE, the FT sensor and the arm's base in the world frame (forward kinematics).
    pub world_from_ee: Se3,
    /// See above.
    pub world_from_sensor: Se3,
    /// See above.
    pub world_from_arm_base: Se3,
    /// The EE origin's speed (m/s): the norm of `J(q) qd` from the measured joint rates and
    /// base twist, the same in every backend whatever rate each measurement arrives at.
    pub ee_speed_m_per_s: f64,
    /// The compensated interaction wrench in the sensor frame (NaN when the interface refused
    /// the reading) and at the EE in world axes, `[f (N); m (N m)]`.
    pub wrench_sensor: [f64; 6],
    /// See above.
    pub wrench_ee_world: [f64; 6],
    /// A tare taken or refused this cycle.
    pub tare: Option<TareOutcome>,
    /// A gesture event decoded this cycle (an onset; `rest` is not one).
    pub gesture_event: Option<Gesture>,
    /// The supervisor's verdict and its mode before this cycle.
    pub verdict: Verdict,
    /// See above.
    pub mode_before: Mode,
    /// What the tree reads.
    pub tree_input: TreeInput,
}

/// A tare the tree asked for (the clamp closing), as the control loop handled it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TareOutcome {
    /// Taken: the force and moment it differs from the reference bias by (N, N m).
    Taken {
        /// N.
        force_n: f64,
        /// N m.
        moment_nm: f64,
    },
    /// Refused (the worker pulls while clamping): the differences (N, N m). Conjoined mode waits
    /// until a tare is taken; the control loop tries again every cycle.
    Refused {
        /// N.
        force_n: f64,
        /// N m.
        moment_nm: f64,
    },
}

/// What [`ControlLoop::act`] commanded this cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Acted {
    /// The controller's command (arm torque, body-frame base twist, status, active limits).
    pub command: Command,
    /// The reference the controller was given.
    pub reference: Reference,
    /// The gains in effect (the controller's, after their rate limit).
    pub gains: Gains,
    /// Close the hand.
    pub hand_close: bool,
}

/// Setup of the robot's software.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SoftwareOptions {
    /// Keep the preset's K_z instead of the task's (the paper's ablation).
    pub no_stiffness_raise: bool,
}

/// The 1 kHz part: admittance interface, supervisor, controller. Owns no world and no clock.
/// The robot's model and the cycle's one forward-kinematics pass are the controller's:
/// [`ControlLoop::sense`] runs the pass and reads the frames it needs from it, the controller's
/// step uses it.
pub struct ControlLoop {
    controller: WholeBodyController,
    admittance: AdmittanceInterface,
    sup: SupervisorState,
    /// The supervisor's parameters.
    pub params: SupervisorParams,
    ee: usize,
    sensor: usize,
    arm_base: usize,
    sensor_from_ee: Se3,
    no_stiffness_raise: bool,
    tare_seen: u32,
    reset_seen: u32,
    /// A tare asked for and not yet taken: conjoined mode waits for it.
    tare_pending: bool,
    /// The reference tare (start-up) is taken.
    tare_reference: bool,
    decoder: GestureDecoder,
    gesture_seq: u32,
    last_gesture: Option<Gesture>,
    conjoined_end: Option<EndReason>,
    /// A property marked `on_violation: hold` was violated: the supervisor is asked to hold.
    pub property_hold: bool,
}

impl ControlLoop {
    /// The software for `model` (loaded with `cfg`), the EE at `q0` at the start.
    pub fn new(
        model: Model,
        cfg: &RobotConfig,
        settings: ControllerConfig,
        q0: &[f64; 10],
        opts: SoftwareOptions,
    ) -> Result<Self, RunError> {
        let ee = model.frame_id(&cfg.frames.end_effector)?;
        let sensor = model.frame_id(&cfg.frames.ft_sensor)?;
        let arm_base = model.frame_id(&cfg.frames.arm_base)?;
        let mut controller = WholeBodyController::new(model, cfg, settings, 1e-3)?;
        let params = SupervisorParams::new(&SupervisorConfig::default())?;
        controller.forward_kinematics(q0, &[0.0; 10]);
        let world_from_ee = controller.world_from_frame(ee);
        let world_from_sensor = controller.world_from_frame(sensor);
        Ok(Self {
            controller,
            admittance: AdmittanceInterface::new(AdmittanceConfig::default()),
            sup: SupervisorState::new(),
            params,
            ee,
            sensor,
            arm_base,
            sensor_from_ee: world_from_sensor.inverse().mul(&world_from_ee),
            no_stiffness_raise: opts.no_stiffness_raise,
            tare_seen: 0,
            reset_seen: 0,
            tare_pending: false,
            tare_reference: false,
            decoder: GestureDecoder::new(),
            gesture_seq: 0,
            last_gesture: None,
            conjoined_end: None,
            property_hold: false,
        })
    }

    /// The EE pose at `q` (forward kinematics), for the first snapshot.
    pub fn world_from_ee(&mut self, q: &[f64; 10]) -> Se3 {
        self.controller.forward_kinematics(q, &[0.0; 10]);
        self.controller.world_from_frame(self.ee)
    }

    /// The gains in effect (the controller's).
    pub fn gains(&self) -> Gains {
        self.controller.gains()
    }

    /// The K_z in effect (N/m), where the tree's first stiffness ramp starts.
    pub fn initial_stiffness_z_n_per_m(&self) -> f64 {
        self.controller.stiffness()[2]
    }

    /// The robot model (the controller's).
    pub fn model(&self) -> &Model {
        self.controller.model()
    }

    /// The supervisor's state.
    pub fn supervisor(&self) -> &SupervisorState {
        &self.sup
    }

    /// First half of a cycle: the gesture stream decoded, kinematics, a tare the tree asked for
    /// (before the wrench is compensated and checked, so that the coupling counts from the new
    /// bias), the admittance interface, the supervisor (with the request of the tree's latest
    /// `out`; a conjoined request waits while a tare is refused), the interface started or
    /// stopped on conjoined-mode edges.
    pub fn sense(&mut self, m: &Measurements, out: &TreeOutput) -> Sensed {
        let now = m.now_ns;
        let gesture_event = m
            .gesture
            .and_then(|g| self.decoder.push_gesture(g, now))
            .map(|e| e.gesture)
            .filter(|g| *g != Gesture::Rest);
        if let Some(g) = gesture_event {
            self.gesture_seq = self.gesture_seq.wrapping_add(1);
            self.last_gesture = Some(g);
        }
        // The cycle's one forward-kinematics pass, the controller's: `act`'s step uses it.
        self.controller.forward_kinematics(&m.q, &m.qd);
        let world_from_ee = self.controller.world_from_frame(self.ee);
        let world_from_sensor = self.controller.world_from_frame(self.sensor);
        let world_from_arm_base = self.controller.world_from_frame(self.arm_base);
        let ee_speed_m_per_s = self.controller.world_velocity_of_frame(self.ee).norm();
        if out.tare_seq != self.tare_seen {
            self.tare_seen = out.tare_seq;
            self.tare_pending = true;
        }
        let mut tare = None;
        if self.tare_pending {
            match self.admittance.tare(&m.ft_raw, &world_from_ee) {
                Ok(()) => {
                    self.tare_pending = false;
                    let (force_n, moment_nm) = self.admittance.bias_from_reference();
                    tare = Some(TareOutcome::Taken { force_n, moment_nm });
                }
                Err(AdmittanceFault::TareRefused { force_n, moment_nm }) => {
                    tare = Some(TareOutcome::Refused { force_n, moment_nm });
                }
                Err(AdmittanceFault::NonFiniteInput) => {}
            }
        }
        let (wrench_sensor, wrench_ee_world) =
            match self.admittance.step(&m.ft_raw, &world_from_ee, 1e-3) {
                Ok(o) => {
                    let w = o.wrench_sensor;
                    let e = o.wrench_ee_world;
                    (
                        [w[0], w[1], w[2], w[3], w[4], w[5]],
                        [e[0], e[1], e[2], e[3], e[4], e[5]],
                    )
                }
                Err(_) => ([f64::NAN; 6], [0.0; 6]),
            };
        let request = match out.goal.request() {
            // A property marked `on_violation: hold` was violated (`monitor.rs`): hold, whatever
            // the tree asks, until the run ends.
            _ if self.property_hold => Request::Hold,
            _ if out.reset_seq != self.reset_seen => {
                self.reset_seen = out.reset_seq;
                Request::ResetFault
            }
            Request::Conjoined(_) if self.tare_pending && !self.sup.mode.is_conjoined() => {
                Request::Hold
            }
            r => r,
        };
        let input = SupervisorInput {
            now_ns: now,
            switch_closed: m.switch_closed,
            ft_stamp_ns: m.ft_stamp_ns,
            ft_raw: m.ft_raw,
            wrench_sensor,
            joints: SensorSample {
                stamp_ns: m.joints_stamp_ns,
                finite: m.q.iter().chain(m.qd.iter()).all(|v| v.is_finite()),
            },
            human_pose: m.wrist.map(|(p, stamp)| SensorSample {
                stamp_ns: stamp,
                finite: p.trans.iter().all(|v| v.is_finite()),
            }),
            request,
        };
        let was = self.sup.mode;
        let v = self.sup.step(&self.params, &input);
        if let Some(Event::ConjoinedEnded(r)) = v.event {
            self.conjoined_end = Some(r);
        }
        // The reference tare: when the sensors are first ready (nothing attached yet).
        if !self.tare_reference && v.event == Some(Event::Ready) {
            self.tare_reference = self
                .admittance
                .tare_reference(&m.ft_raw, &world_from_ee)
                .is_ok();
        }
        if v.mode.is_conjoined() && !was.is_conjoined() {
            self.admittance.start(&world_from_ee);
        } else if !v.mode.is_conjoined() && self.admittance.is_active() {
            self.admittance.stop();
        }
        let wrist_fresh = match m.wrist {
            Some((p, stamp)) if now.saturating_sub(stamp) <= self.params.human_timeout_ns => {
                Some(p.mul(&self.sensor_from_ee))
            }
            _ => None,
        };
        Sensed {
            world_from_ee,
            world_from_sensor,
            world_from_arm_base,
            ee_speed_m_per_s,
            wrench_sensor,
            wrench_ee_world,
            tare,
            gesture_event,
            verdict: v,
            mode_before: was,
            tree_input: TreeInput {
                now_ns: now,
                snapshot: Snapshot {
                    world_from_ee,
                    gesture: self.last_gesture,
                    clamp_closed: self.sup.switch_closed,
                    mode: v.mode,
                    conjoined_end: self.conjoined_end,
                    hand_closure: m.hand_closure,
                    stiffness_z_n_per_m: self.controller.stiffness()[2],
                },
                gesture_seq: self.gesture_seq,
                wrist_fresh,
            },
        }
    }

    /// Second half of a cycle: the goal of the tree's latest `out` to the controller.
    pub fn act(&mut self, m: &Measurements, s: &Sensed, out: &TreeOutput) -> Acted {
        let now = m.now_ns;
        let v = s.verdict;
        let preset = preset_for(v.mode);
        let reference = match out.goal.motion {
            MotionGoal::Hold(p) => Reference::at_rest(p),
            MotionGoal::Trajectory(q) => q.sample(now),
            MotionGoal::Follow => {
                let o = self.admittance.output();
                let (tw, ac) = (o.twist, o.accel);
                Reference {
                    world_from_ee: o.world_from_ee_desired,
                    twist: [tw[0], tw[1], tw[2], tw[3], tw[4], tw[5]],
                    accel: [ac[0], ac[1], ac[2], ac[3], ac[4], ac[5]],
                }
            }
        };
        // The task's K_z ramp (a function of time, evaluated at the control rate), unless the
        // ablation keeps the preset's.
        let stiffness_z_n_per_m = out
            .goal
            .stiffness_z_n_per_m
            .filter(|_| !self.no_stiffness_raise)
            .map(|r| r.at(now));
        let goal = Goal {
            reference,
            preset,
            weights: None,
            stiffness: None,
            stiffness_z_n_per_m,
        };
        let command = self.controller.step(&ControlInput {
            q: m.q,
            qd: m.qd,
            external_wrench: s.wrench_ee_world,
            goal,
            permission: v.motion,
        });
        Acted {
            command,
            reference,
            gains: self.controller.gains(),
            hand_close: out.goal.hand == HandCommand::Close,
        }
    }

    /// The command that stops the robot now: zero base twist, damped arm (no goal, no QP).
    pub fn stop(&mut self, m: &Measurements) -> Command {
        self.controller.step(&ControlInput {
            q: m.q,
            qd: m.qd,
            external_wrench: [0.0; 6],
            goal: Goal::hold_at(Se3::identity(), Preset::Autonomous),
            permission: MotionPermission::Stop,
        })
    }
}

/// The 100 Hz part: the task tree and its leaves.
pub struct TaskRunner {
    /// The task.
    pub spec: TreeSpec,
    /// The tree's run-time state.
    pub state: TreeState,
    /// The blackboard.
    pub bb: Blackboard,
    leaves: Vec<Box<dyn Behaviour>>,
    cx: Ctx,
    wrist_key: Option<KeyId>,
    ee_key: Option<KeyId>,
    gesture_seen: u32,
    tare_seq: u32,
    /// The last output.
    pub out: TreeOutput,
    /// The failure reason, once it failed: `node: text`.
    pub reason: Option<String>,
    /// When set, every leaf tick is recorded here (tests of the leaves against their contracts).
    pub leaf_calls: Option<Vec<LeafCall>>,
}

/// Load and check a task file; every diagnostic when it does not load.
pub fn load_task(task: &Path) -> Result<TreeSpec, RunError> {
    let spec = mocaman_tree::load_file(task, &Registry).map_err(RunError::Task)?;
    // Its properties too: a property that does not compile is an error of the task file.
    mocaman_props::properties_of(&spec).map_err(RunError::Task)?;
    Ok(spec)
}

impl TaskRunner {
    /// The tree of `spec`, its goal holding at `world_from_ee` with the presets' stiffness (K_z
    /// `kz_n_per_m` in effect).
    pub fn new(spec: TreeSpec, world_from_ee: Se3, kz_n_per_m: f64) -> Result<Self, RunError> {
        let leaves = build(&spec).map_err(RunError::Leaves)?;
        let key = |name: &str| {
            spec.keys
                .iter()
                .position(|k| k.external == Some(name))
                .map(|i| KeyId(i as u16))
        };
        let (wrist_key, ee_key) = (key("human_wrist"), key("ee_pose"));
        let goal = TaskGoal::initial(world_from_ee);
        Ok(Self {
            state: TreeState::new(&spec),
            bb: spec.blackboard(),
            leaves,
            cx: Ctx {
                snapshot: Snapshot::at_rest(world_from_ee, kz_n_per_m),
                goal,
            },
            wrist_key,
            ee_key,
            gesture_seen: 0,
            tare_seq: 0,
            out: TreeOutput {
                goal,
                tare_seq: 0,
                reset_seq: 0,
                status: Status::Running,
                active_leaf: None,
                phase: None,
            },
            reason: None,
            leaf_calls: None,
            spec,
        })
    }

    /// One tick at `input.now_ns`; a completed tree is not ticked again. A cancelled tree's
    /// pending halts are driven instead ([`TaskRunner::cancel`]).
    pub fn tick(&mut self, input: &TreeInput) -> TreeOutput {
        if self.out.status != Status::Running {
            if !self.state.pending.is_empty() {
                self.cx.snapshot = input.snapshot;
                self.cx.snapshot.gesture = None;
                let mut d = Driver::new(&mut self.leaves, &mut self.cx);
                self.state
                    .drive_halts(&self.spec, &mut self.bb, &mut d, input.now_ns, &mut ());
                self.out.goal = self.cx.goal;
            }
            return self.out;
        }
        let now = input.now_ns;
        self.cx.snapshot = input.snapshot;
        self.cx.snapshot.gesture = if input.gesture_seq != self.gesture_seen {
            self.gesture_seen = input.gesture_seq;
            input.snapshot.gesture
        } else {
            None
        };
        if let Some(k) = self.wrist_key {
            match input.wrist_fresh {
                Some(p) => {
                    self.bb.set(k, Value::Pose(pose_from_se3(&p)));
                }
                None => self.bb.clear(k),
            }
        }
        if let Some(k) = self.ee_key {
            self.bb
                .set(k, Value::Pose(pose_from_se3(&input.snapshot.world_from_ee)));
        }
        let snapshot = self.cx.snapshot;
        let d = Driver::new(&mut self.leaves, &mut self.cx);
        let r = match &mut self.leaf_calls {
            None => {
                let mut d = d;
                self.state
                    .tick(&self.spec, &mut self.bb, &mut d, now, &mut ())
            }
            Some(calls) => {
                let mut rec = mocaman_behaviours::Recorder::new(d, calls, snapshot);
                self.state
                    .tick(&self.spec, &mut self.bb, &mut rec, now, &mut ())
            }
        };
        if r.status != Status::Running {
            self.reason = r
                .reason
                .map(|x| format!("{}: {}", self.spec.node(x.node).name, x.text));
        }
        if self.cx.goal.tare_ft {
            self.cx.goal.tare_ft = false;
            self.tare_seq = self.tare_seq.wrapping_add(1);
        }
        self.out = TreeOutput {
            goal: self.cx.goal,
            tare_seq: self.tare_seq,
            reset_seq: self.out.reset_seq,
            status: r.status,
            active_leaf: self.active_leaf(),
            phase: self.phase(),
        };
        self.out
    }

    /// Halt the running tree at `input.now_ns` with its halting protocol (every running node,
    /// children first; a leaf that needs more ticks to halt is driven by the following
    /// [`TaskRunner::tick`]s, within its manifest's bound). The tree is then `Idle`, its reason
    /// `cancelled`, and it is not ticked again; the goal is what the halted leaves left. A tree
    /// that has completed is left as it is.
    pub fn cancel(&mut self, input: &TreeInput) -> TreeOutput {
        if self.out.status != Status::Running {
            return self.out;
        }
        self.cx.snapshot = input.snapshot;
        self.cx.snapshot.gesture = None;
        let mut d = Driver::new(&mut self.leaves, &mut self.cx);
        self.state
            .halt(&self.spec, &mut self.bb, &mut d, input.now_ns, &mut ());
        self.reason = Some("cancelled".into());
        self.out = TreeOutput {
            goal: self.cx.goal,
            status: Status::Idle,
            active_leaf: None,
            phase: None,
            ..self.out
        };
        self.out
    }

    /// The root child running (the phase), if any.
    pub fn phase(&self) -> Option<usize> {
        let root = &self.spec.nodes[0];
        if matches!(root.kind, Kind::Leaf(_)) {
            return None;
        }
        root.children
            .iter()
            .position(|c| self.state.status(*c) == Status::Running)
    }

    /// The deepest running leaf (node id), if any.
    pub fn active_leaf(&self) -> Option<u16> {
        (0..self.spec.nodes.len())
            .rev()
            .find(|i| {
                matches!(self.spec.nodes[*i].kind, Kind::Leaf(_))
                    && self.state.nodes[*i].status == Status::Running
            })
            .map(|i| i as u16)
    }
}
