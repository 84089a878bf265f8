//! Run a task tree in the simulator: one thread, fixed 1 ms steps, the tree every 10 ms.
//!
//! Per step: the sensors; the admittance interface (compensated wrench, desired pose); the safety
//! supervisor (mode, permission); on conjoined-mode edges the admittance interface starts or stops
//! (tared when the Clamp leaf asks); every 10 ms the tree; the goal to a controller `Goal`; the
//! whole-body controller; the actuation to the world. Deterministic: no clock, no threads.

use crate::summary::{AxisStats, PhaseSummary, RunSummary};
use mocaman_behaviours::{
    Behaviour, Ctx, Driver, HandCommand, MotionGoal, Registry, Snapshot, TaskGoal, build,
    pose_from_se3,
};
use mocaman_control::{
    ControlInput, ControllerConfig, Goal, Preset, Reference, StepStatus, WholeBodyController,
};
use mocaman_human::{AdmittanceConfig, AdmittanceInterface};
use mocaman_robot::{Data, Model, RobotConfig, Se3, forward_kinematics, update_frame_placement};
use mocaman_safety::{
    Event, Mode, Priority, SensorSample, SupervisorConfig, SupervisorInput, SupervisorParams,
    SupervisorState, Verdict,
};
use mocaman_sim::{Actuation, Scenario, SimSettings, World};
use mocaman_tree::{Blackboard, KeyId, Kind, Status, TreeSpec, TreeState, Value};
use std::path::{Path, PathBuf};

/// Ticks of the 1 kHz loop per tree tick (100 Hz).
pub const TREE_EVERY: u64 = 10;
const DT_NS: u64 = 1_000_000;

/// Setup errors.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The task file.
    #[error("{0}")]
    Task(String),
    /// The scenario.
    #[error("{0}")]
    Scenario(#[from] mocaman_sim::ScenarioError),
    /// The robot description or configuration.
    #[error("{0}")]
    Robot(String),
}

/// Options of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// The robot description (URDF), configuration and controller settings.
    pub urdf: PathBuf,
    /// See above.
    pub robot_config: PathBuf,
    /// See above.
    pub controller_config: PathBuf,
}

impl RunOptions {
    /// The shipped MOCA under `root`.
    pub fn moca(root: &Path) -> Self {
        let d = root.join("robots/moca");
        Self {
            urdf: d.join("moca.urdf"),
            robot_config: d.join("moca.ron"),
            controller_config: d.join("controller.ron"),
        }
    }
}

/// What one 1 ms step produced (for the recording and the plots).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tick {
    /// Time (ns).
    pub now_ns: u64,
    /// Measured joint positions and velocities.
    pub q: [f64; 10],
    /// See above.
    pub qd: [f64; 10],
    /// The commanded arm torque (N m) and base twist (body frame).
    pub arm_torque_nm: [f64; 7],
    /// See above.
    pub base_twist: [f64; 3],
    /// Measured EE pose and the reference the controller was given.
    pub world_from_ee: Se3,
    /// See above.
    pub world_from_ee_desired: Se3,
    /// The EE in the arm-base frame, measured and desired.
    pub arm_base_from_ee: Se3,
    /// See above.
    pub arm_base_from_ee_desired: Se3,
    /// The raw FT reading (sensor frame) and the compensated interaction force in world axes (N).
    pub ft_raw: [f64; 6],
    /// See above.
    pub force_world: [f64; 3],
    /// The worker's wrist (ground truth) and the force the worker applies (ground truth, N).
    pub world_from_wrist: Se3,
    /// See above.
    pub human_force_world: [f64; 3],
    /// The supervisor's verdict.
    pub verdict: Verdict,
    /// The supervisor's mode before this step.
    pub mode_before: Mode,
    /// The clamp's switch as the sensors report it (true = closed).
    pub switch_closed: bool,
    /// The interaction wrench the supervisor read is over the clamp capacity.
    pub force_over: bool,
    /// The tree's status after this step.
    pub tree_status: Status,
    /// The index of the root child running (the phase), if any.
    pub phase: Option<usize>,
    /// The deepest running leaf (node id), if any.
    pub active_leaf: Option<u16>,
    /// A gesture delivered this step.
    pub gesture: Option<mocaman_human::Gesture>,
    /// K_z in effect (N/m).
    pub stiffness_z_n_per_m: f64,
    /// An object is held.
    pub holding: bool,
    /// While holding and conjoined: |the worker's force| with MOCA-MAN (ground truth, N) and the
    /// force needed alone along the same wrist path, `|m (a - g)|` (N).
    pub effort_with_robot_n: Option<f64>,
    /// See above.
    pub effort_alone_n: Option<f64>,
    /// The limits that bound the controller's command this step.
    pub active: mocaman_control::ActiveLimits,
    /// How the controller solved this step.
    pub solve: mocaman_control::StepStatus,
}

/// A task running in the simulator.
pub struct SimRun {
    /// The task.
    pub spec: TreeSpec,
    /// The tree's run-time state.
    pub state: TreeState,
    bb: Blackboard,
    leaves: Vec<Box<dyn Behaviour>>,
    cx: Ctx,
    /// The world.
    pub world: World,
    controller: WholeBodyController,
    admittance: AdmittanceInterface,
    sup: SupervisorState,
    params: SupervisorParams,
    model: Model,
    data: Data,
    ee: usize,
    sensor: usize,
    arm_base: usize,
    presets: ControllerConfig,
    wrist_key: Option<KeyId>,
    ee_key: Option<KeyId>,
    sensor_from_ee: Se3,
    gesture_latch: Option<mocaman_human::Gesture>,
    last_verdict: Verdict,
    last_tau: [f64; 7],
    no_stiffness_raise: bool,
    /// Tree status after the last tree tick.
    pub status: Status,
    /// The failure reason, if it failed.
    pub reason: Option<String>,
    summary: RunSummary,
    phase_open: Option<(usize, f64)>,
    last_gesture: Option<(f64, String)>,
    last_switch: bool,
    wrist_hist: [Option<nalgebra::Vector3<f64>>; 2],
    /// When set, every leaf tick is recorded here (tests of the leaves against their contracts).
    pub leaf_calls: Option<Vec<mocaman_behaviours::LeafCall>>,
}

fn read_model(opts: &RunOptions) -> Result<(RobotConfig, Model), RunError> {
    let cfg =
        RobotConfig::from_file(&opts.robot_config).map_err(|e| RunError::Robot(e.to_string()))?;
    let model = cfg
        .load_model(&opts.urdf)
        .map_err(|e| RunError::Robot(e.to_string()))?;
    Ok((cfg, model))
}

impl SimRun {
    /// Load the task and the scenario, build the world and the robot's software.
    pub fn new(task: &Path, scenario: Scenario, opts: &RunOptions) -> Result<Self, RunError> {
        let spec = mocaman_tree::load_file(task, &Registry).map_err(|ds| {
            RunError::Task(
                ds.iter()
                    .map(|d| d.to_string())
                    .collect::<Vec<_>>()
                    .join("\n\n"),
            )
        })?;
        let leaves = build(&spec).map_err(|e| RunError::Task(e.join("\n")))?;
        let (cfg, model) = read_model(opts)?;
        let settings =
            ControllerConfig::from_file(&opts.controller_config).map_err(RunError::Robot)?;
        let ee = model
            .frame_id(&cfg.frames.end_effector)
            .map_err(|e| RunError::Robot(e.to_string()))?;
        let sensor = model
            .frame_id(&cfg.frames.ft_sensor)
            .map_err(|e| RunError::Robot(e.to_string()))?;
        let arm_base = model
            .frame_id(&cfg.frames.arm_base)
            .map_err(|e| RunError::Robot(e.to_string()))?;
        let controller = WholeBodyController::new(model.clone(), &cfg, settings.clone(), 1e-3)
            .map_err(|e| RunError::Robot(e.to_string()))?;
        let adm_cfg = AdmittanceConfig::default();
        let sim_settings = SimSettings {
            interface_mass_kg: adm_cfg.payload_mass_kg,
            interface_com_m: adm_cfg.payload_com_m,
            ..SimSettings::default()
        };
        let no_stiffness_raise = scenario.no_stiffness_raise;
        let world = World::new(scenario, sim_settings, model.clone(), ee, sensor);
        let params =
            SupervisorParams::new(&SupervisorConfig::default()).map_err(RunError::Robot)?;
        let mut data = Data::new(&model);
        forward_kinematics(&model, &mut data, &world.q);
        let world_from_ee = update_frame_placement(&model, &mut data, ee);
        let world_from_sensor = update_frame_placement(&model, &mut data, sensor);
        let sensor_from_ee = world_from_sensor.inverse().mul(&world_from_ee);
        let k0 = settings.presets.autonomous.stiffness_n_per_m[2];
        let state = TreeState::new(&spec);
        let bb = spec.blackboard();
        let wrist_key = spec
            .keys
            .iter()
            .position(|k| k.external == Some("human_wrist"))
            .map(|i| KeyId(i as u16));
        let ee_key = spec
            .keys
            .iter()
            .position(|k| k.external == Some("ee_pose"))
            .map(|i| KeyId(i as u16));
        let summary = RunSummary {
            task: spec.name.clone(),
            status: "RUNNING".into(),
            clamp_held: true,
            ..RunSummary::default()
        };
        Ok(Self {
            state,
            bb,
            leaves,
            cx: Ctx {
                snapshot: Snapshot::at_rest(world_from_ee),
                goal: TaskGoal::initial(world_from_ee, k0),
            },
            world,
            controller,
            admittance: AdmittanceInterface::new(adm_cfg),
            sup: SupervisorState::new(),
            params,
            model,
            data,
            ee,
            sensor,
            arm_base,
            presets: settings,
            wrist_key,
            ee_key,
            sensor_from_ee,
            gesture_latch: None,
            last_verdict: Verdict {
                mode: Mode::Startup,
                motion: mocaman_safety::MotionPermission::Stop,
                event: None,
                refused: None,
            },
            last_tau: [0.0; 7],
            no_stiffness_raise,
            status: Status::Running,
            reason: None,
            spec,
            summary,
            phase_open: None,
            last_gesture: None,
            last_switch: false,
            wrist_hist: [None, None],
            leaf_calls: None,
        })
    }

    /// True once the tree has completed or the scenario's duration has passed.
    pub fn done(&self) -> bool {
        self.status != Status::Running
            || self.world.now_ns() as f64 * 1e-9 >= self.world.scenario.duration_s
    }

    fn phase_of(&self) -> Option<usize> {
        let root = &self.spec.nodes[0];
        if matches!(root.kind, Kind::Leaf(_)) {
            return None;
        }
        root.children
            .iter()
            .position(|c| self.state.status(*c) == Status::Running)
    }

    fn active_leaf(&self) -> Option<u16> {
        (0..self.spec.nodes.len())
            .rev()
            .find(|i| {
                matches!(self.spec.nodes[*i].kind, Kind::Leaf(_))
                    && self.state.nodes[*i].status == Status::Running
            })
            .map(|i| i as u16)
    }

    /// One 1 ms step.
    pub fn step(&mut self) -> Tick {
        let now = self.world.now_ns();
        let t_s = now as f64 * 1e-9;
        let s = self.world.sensors();
        if let Some(g) = s.gesture {
            self.gesture_latch = Some(g);
            self.last_gesture = Some((t_s, g.name().to_string()));
        }
        forward_kinematics(&self.model, &mut self.data, &s.q);
        let world_from_ee = update_frame_placement(&self.model, &mut self.data, self.ee);
        let world_from_sensor = update_frame_placement(&self.model, &mut self.data, self.sensor);
        let world_from_arm_base =
            update_frame_placement(&self.model, &mut self.data, self.arm_base);
        // Admittance interface: compensated wrench (and, when active, the desired pose).
        let (wrench_sensor, wrench_ee_world) =
            match self.admittance.step(&s.ft_raw, &world_from_ee, 1e-3) {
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
        let fresh = SensorSample {
            stamp_ns: now,
            finite: s.q.iter().chain(s.qd.iter()).all(|v| v.is_finite()),
        };
        let input = SupervisorInput {
            now_ns: now,
            switch_closed: s.switch_closed,
            ft_stamp_ns: s.ft_stamp_ns,
            ft_raw: s.ft_raw,
            wrench_sensor,
            joints: fresh,
            human_pose: s.wrist.map(|(p, stamp)| SensorSample {
                stamp_ns: stamp,
                finite: p.trans.iter().all(|v| v.is_finite()),
            }),
            request: self.cx.goal.request(),
        };
        let was = self.sup.mode;
        let v = self.sup.step(&self.params, &input);
        if let Some(e) = v.event {
            self.summary.supervisor.push((t_s, format!("{e:?}")));
            if let Event::ConjoinedEnded(r) = e {
                self.cx.snapshot.conjoined_end = Some(r);
            }
        }
        if let Some(r) = v.refused
            && self.last_verdict.refused != Some(r)
        {
            self.summary
                .supervisor
                .push((t_s, format!("refused {r:?}")));
        }
        if self.world.truth().clamp_detached {
            self.summary
                .clamp_events
                .push((t_s, "pulled off (force above the clamp's capacity)".into()));
            self.summary.clamp_held = false;
        }
        if s.switch_closed != self.last_switch {
            self.last_switch = s.switch_closed;
            if !self.world.truth().clamp_detached {
                self.summary.clamp_events.push((
                    t_s,
                    if s.switch_closed {
                        "closed".into()
                    } else {
                        "opened".into()
                    },
                ));
            }
        }
        // Conjoined-mode edges drive the admittance interface (tared on the Clamp leaf's request).
        if self.cx.goal.tare_ft {
            let _ = self.admittance.tare(&s.ft_raw, &world_from_ee);
            self.cx.goal.tare_ft = false;
        }
        if v.mode.is_conjoined() && !was.is_conjoined() {
            self.admittance.start(&world_from_ee);
        } else if !v.mode.is_conjoined() && self.admittance.is_active() {
            self.admittance.stop();
        }
        self.last_verdict = v;
        // The tree at 100 Hz.
        if now.is_multiple_of(TREE_EVERY * DT_NS) && self.status == Status::Running {
            self.cx.snapshot.world_from_ee = world_from_ee;
            self.cx.snapshot.gesture = self.gesture_latch.take();
            self.cx.snapshot.clamp_closed = self.sup.switch_closed;
            self.cx.snapshot.mode = v.mode;
            self.cx.snapshot.hand_closure = s.hand_closure;
            if let Some(k) = self.wrist_key {
                match s.wrist {
                    Some((p, stamp))
                        if now.saturating_sub(stamp) <= self.params.human_timeout_ns =>
                    {
                        self.bb
                            .set(k, Value::Pose(pose_from_se3(&p.mul(&self.sensor_from_ee))));
                    }
                    _ => self.bb.clear(k),
                }
            }
            if let Some(k) = self.ee_key {
                self.bb.set(k, Value::Pose(pose_from_se3(&world_from_ee)));
            }
            let snapshot = self.cx.snapshot;
            let d = Driver {
                leaves: &mut self.leaves,
                cx: &mut self.cx,
            };
            let r = match &mut self.leaf_calls {
                None => {
                    let mut d = d;
                    self.state
                        .tick(&self.spec, &mut self.bb, &mut d, now, &mut ())
                }
                Some(calls) => {
                    let mut rec = mocaman_behaviours::Recorder {
                        inner: d,
                        calls,
                        snapshot,
                    };
                    self.state
                        .tick(&self.spec, &mut self.bb, &mut rec, now, &mut ())
                }
            };
            if r.status != Status::Running {
                self.status = r.status;
                self.reason = r
                    .reason
                    .map(|x| format!("{}: {}", self.spec.node(x.node).name, x.text));
            }
        }
        // The goal for the controller.
        let preset = match v.mode {
            Mode::Conjoined(Priority::Arm) => Preset::ArmPriority,
            Mode::Conjoined(Priority::Base) => Preset::BasePriority,
            _ => Preset::Autonomous,
        };
        let reference = match self.cx.goal.motion {
            MotionGoal::Hold(p) => Reference {
                world_from_ee: p,
                twist: [0.0; 6],
                accel: [0.0; 6],
            },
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
        let p = match preset {
            Preset::Autonomous => self.presets.presets.autonomous.clone(),
            Preset::ArmPriority => self.presets.presets.arm_priority.clone(),
            Preset::BasePriority => self.presets.presets.base_priority.clone(),
        };
        let mut k = [
            p.stiffness_n_per_m[0],
            p.stiffness_n_per_m[1],
            p.stiffness_n_per_m[2],
            p.stiffness_nm_per_rad[0],
            p.stiffness_nm_per_rad[1],
            p.stiffness_nm_per_rad[2],
        ];
        let kz = self.cx.goal.stiffness_z_n_per_m.at(now);
        if !self.no_stiffness_raise {
            k[2] = kz;
        }
        let goal = Goal {
            reference,
            preset,
            weights: None,
            stiffness: Some(k),
        };
        let cmd = self.controller.step(&ControlInput {
            q: s.q,
            qd: s.qd,
            external_wrench: wrench_ee_world,
            goal,
            permission: v.motion,
        });
        let a = cmd.active;
        for (i, on) in [
            a.torque,
            a.joint,
            a.base_accel,
            a.base_speed,
            a.ee_speed,
            a.task_relaxed,
        ]
        .into_iter()
        .enumerate()
        {
            self.summary.limits[i] += u64::from(on);
        }
        if matches!(cmd.status, StepStatus::Fallback(_)) {
            self.summary.fallbacks += 1;
        }
        self.last_tau = cmd.arm_torque_nm;
        self.world.step(&Actuation {
            arm_torque_nm: cmd.arm_torque_nm,
            base_twist: cmd.base_twist,
            hand_close: self.cx.goal.hand == HandCommand::Close,
        });
        // Statistics.
        let f_world = world_from_sensor.rot
            * nalgebra::Vector3::new(wrench_sensor[0], wrench_sensor[1], wrench_sensor[2]);
        let truth = *self.world.truth();
        let phase = self.phase_of();
        self.track_phase(phase, t_s, &f_world);
        let w = truth.world_from_wrist.trans;
        let wrist_accel = match self.wrist_hist {
            [Some(p1), Some(p2)] => Some((w - p1 * 2.0 + p2) / 1e-6),
            _ => None,
        };
        self.wrist_hist = [Some(w), self.wrist_hist[0]];
        let mut effort = (None, None);
        if let (Some(i), true) = (truth.held, v.mode.is_conjoined()) {
            for k in 0..3 {
                self.summary.human_force_holding[k].add(-truth.coupling_world[k]);
            }
            let c = &truth.coupling_world;
            let with = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            self.summary.force_with_robot.add(with);
            effort.0 = Some(with);
            if let (Some(a), Some(o)) = (wrist_accel, self.world.scenario.objects.get(i)) {
                let g = self.model.gravity;
                let alone = ((a - g) * o.mass_kg).norm();
                self.summary.force_alone.add(alone);
                effort.1 = Some(alone);
            }
        }
        let arm_base_from_world = world_from_arm_base.inverse();
        Tick {
            now_ns: now,
            q: s.q,
            qd: s.qd,
            arm_torque_nm: cmd.arm_torque_nm,
            base_twist: cmd.base_twist,
            world_from_ee,
            world_from_ee_desired: reference.world_from_ee,
            arm_base_from_ee: arm_base_from_world.mul(&world_from_ee),
            arm_base_from_ee_desired: arm_base_from_world.mul(&reference.world_from_ee),
            ft_raw: s.ft_raw,
            force_world: [f_world.x, f_world.y, f_world.z],
            world_from_wrist: truth.world_from_wrist,
            human_force_world: [
                -truth.coupling_world[0],
                -truth.coupling_world[1],
                -truth.coupling_world[2],
            ],
            verdict: v,
            mode_before: was,
            switch_closed: s.switch_closed,
            force_over: SupervisorState::over_limit(&self.params, &wrench_sensor).is_some(),
            tree_status: self.status,
            phase,
            active_leaf: self.active_leaf(),
            gesture: s.gesture,
            stiffness_z_n_per_m: if self.no_stiffness_raise {
                p.stiffness_n_per_m[2]
            } else {
                kz
            },
            holding: truth.held.is_some(),
            effort_with_robot_n: effort.0,
            effort_alone_n: effort.1,
            active: cmd.active,
            solve: cmd.status,
        }
    }

    fn track_phase(&mut self, phase: Option<usize>, t_s: f64, f: &nalgebra::Vector3<f64>) {
        let open = self.phase_open.map(|p| p.0);
        if open != phase {
            if let Some((i, _)) = self.phase_open {
                let outcome = self.spec.nodes[0]
                    .children
                    .get(i)
                    .map(|c| self.state.status(*c).name())
                    .unwrap_or("?");
                if let Some(p) = self.summary.phases.last_mut() {
                    p.outcome = if outcome == "RUNNING" || outcome == "IDLE" {
                        "SUCCESS".into()
                    } else {
                        outcome.into()
                    };
                }
            }
            if let Some(i) = phase {
                let name = self.spec.nodes[0]
                    .children
                    .get(i)
                    .map(|c| self.spec.node(*c).name.clone())
                    .unwrap_or_default();
                let gesture = self
                    .last_gesture
                    .as_ref()
                    .filter(|(t, _)| t_s - t <= 1.0)
                    .map(|(_, g)| g.clone());
                self.summary.phases.push(PhaseSummary {
                    name,
                    start_s: t_s,
                    duration_s: 0.0,
                    gesture,
                    force: [AxisStats::default(); 3],
                    outcome: "RUNNING".into(),
                });
            }
            self.phase_open = phase.map(|i| (i, t_s));
        }
        if let (Some(_), Some(p)) = (phase, self.summary.phases.last_mut()) {
            p.duration_s = t_s - p.start_s;
            for i in 0..3 {
                p.force[i].add(f[i]);
            }
        }
    }

    /// The summary so far.
    pub fn summary(&self) -> RunSummary {
        let mut s = self.summary.clone();
        s.status = self.status.name().to_string();
        s.reason = self.reason.clone();
        s.sim_time_s = self.world.now_ns() as f64 * 1e-9;
        if let (Some(p), Some((i, _))) = (s.phases.last_mut(), self.phase_open) {
            let st = self.spec.nodes[0]
                .children
                .get(i)
                .map(|c| self.state.status(*c).name())
                .unwrap_or("?");
            p.outcome = if self.status == Status::Running {
                "RUNNING".into()
            } else {
                st.into()
            };
        }
        if let (Some(p), true) = (
            s.phases.last_mut(),
            self.status != Status::Running && self.phase_open.is_none(),
        ) && p.outcome == "RUNNING"
        {
            p.outcome = self.status.name().into();
        }
        s
    }
}
