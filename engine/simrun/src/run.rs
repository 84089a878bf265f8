//! Run a task tree in the simulator: one thread, fixed 1 ms steps, the tree every 10 ms.
//!
//! Per step: the world's sensors as [`Measurements`]; [`ControlLoop::sense`] (kinematics, the
//! admittance interface, the supervisor); every 10 ms [`TaskRunner::tick`]; [`ControlLoop::act`]
//! (the whole-body controller); the actuation to the world. The robot's software is the same as
//! on the robot (`mocaman_runtime::software`); only the world and the statistics of its ground truth are
//! the simulator's. Deterministic: no clock, no threads.

use mocaman_human::AdmittanceConfig;
use mocaman_robot::{Model, RobotConfig};
use mocaman_runtime::carry::{CarrySample, carry_metrics};
use mocaman_runtime::monitor::PropertyMonitor;
use mocaman_runtime::software::{
    ControlLoop, Measurements, Sensed, SoftwareOptions, TaskRunner, load_task,
};
use mocaman_runtime::summary::RunSummary;
use mocaman_runtime::track::RunTracker;
use mocaman_runtime::{RunError, RunOptions, Tick, read_robot};
use mocaman_safety::{Mode, Priority, SupervisorParams};
use mocaman_sim::{Actuation, Scenario, SimSettings, World};
use mocaman_tree::{Status, TreeSpec};
use std::path::Path;

/// Ticks of the 1 kHz loop per tree tick (100 Hz).
pub const TREE_EVERY: u64 = 10;
const DT_NS: u64 = 1_000_000;
/// The moving average that separates a walk's slow motion from sway (s).
pub const CARRY_WINDOW_S: f64 = 2.0;

/// A task running in the simulator.
pub struct SimRun {
    /// The task tree.
    pub tree: TaskRunner,
    /// The world.
    pub world: World,
    control: ControlLoop,
    /// Tree status after the last tree tick.
    pub status: Status,
    /// The failure reason, if it failed.
    pub reason: Option<String>,
    tracker: RunTracker,
    wrist_hist: [Option<nalgebra::Vector3<f64>>; 2],
    carry: Vec<CarrySample>,
    /// The task's properties, watched at every step.
    pub monitor: PropertyMonitor,
    /// What the monitor was handed at the latest step (the measurements and what `sense` made of
    /// them), so that a test or a benchmark can step a copy of it with the run's frames.
    observed: Option<(Measurements, Sensed)>,
}

/// The simulated world of `scenario` for the robot `model` (loaded with `cfg`): its FT sensor
/// carries the admittance interface's payload, as on MOCA. `mocaman run` and the ROS 2 interop
/// test's physics bridge both build it here.
pub fn simulated_world(
    scenario: Scenario,
    cfg: &RobotConfig,
    model: &Model,
) -> Result<World, RunError> {
    let frame = |name: &str| model.frame_id(name).map_err(RunError::Robot);
    let (ee, sensor) = (
        frame(&cfg.frames.end_effector)?,
        frame(&cfg.frames.ft_sensor)?,
    );
    // The plant as the robot's software assumes it, unless the scenario says otherwise.
    let adm = AdmittanceConfig::default();
    let plant = &scenario.plant;
    let nominal_lag_s = cfg.base.as_ref().map_or(0.1, |b| b.velocity_lag_s);
    let settings = SimSettings {
        base_lag_s: plant.base_lag_s.unwrap_or(nominal_lag_s),
        interface_mass_kg: plant.interface_mass_kg.unwrap_or(adm.payload_mass_kg),
        interface_com_m: adm.payload_com_m,
        ..SimSettings::default()
    };
    Ok(World::new(scenario, settings, model.clone(), ee, sensor))
}

impl SimRun {
    /// Load the task and the scenario, build the world and the robot's software.
    pub fn new(task: &Path, scenario: Scenario, opts: &RunOptions) -> Result<Self, RunError> {
        let spec = load_task(task)?;
        let monitor =
            PropertyMonitor::new(mocaman_props::properties_of(&spec).map_err(RunError::Task)?);
        let (cfg, model, settings) = read_robot(opts)?;
        let opts = SoftwareOptions {
            no_stiffness_raise: scenario.no_stiffness_raise,
        };
        let world = simulated_world(scenario, &cfg, &model)?;
        let mut control = ControlLoop::new(model, &cfg, settings, &world.q, opts)?;
        let world_from_ee = control.world_from_ee(&world.q);
        let k0 = control.initial_stiffness_z_n_per_m();
        let tree = TaskRunner::new(spec, world_from_ee, k0)?;
        let tracker = RunTracker::new(tree.spec.name.clone());
        Ok(Self {
            tree,
            world,
            control,
            status: Status::Running,
            reason: None,
            tracker,
            wrist_hist: [None, None],
            carry: Vec::new(),
            monitor,
            observed: None,
        })
    }

    /// The task.
    pub fn spec(&self) -> &TreeSpec {
        &self.tree.spec
    }

    /// The supervisor's parameters (the monitor reads the clamp's capacity from them).
    pub fn supervisor_params(&self) -> &SupervisorParams {
        &self.control.params
    }

    /// What [`SimRun::monitor`] was handed at the latest step, besides the tree (`self.tree`: its
    /// spec, state, blackboard and output) and whether it had finished (`self.status`): the
    /// measurements and what the control loop's `sense` made of them. None before the first step.
    pub fn observed(&self) -> Option<(&Measurements, &Sensed)> {
        self.observed.as_ref().map(|(m, s)| (m, s))
    }

    /// True once the tree has completed or the scenario's duration has passed.
    pub fn done(&self) -> bool {
        self.status != Status::Running
            || self.world.now_ns() as f64 * 1e-9 >= self.world.scenario.duration_s
    }

    /// One 1 ms step.
    pub fn step(&mut self) -> Tick {
        let now = self.world.now_ns();
        let t_s = now as f64 * 1e-9;
        let s = self.world.sensors();
        let m = Measurements {
            now_ns: now,
            q: s.q,
            qd: s.qd,
            joints_stamp_ns: now,
            ft_raw: s.ft_raw,
            ft_stamp_ns: s.ft_stamp_ns,
            switch_closed: s.switch_closed,
            wrist: s.wrist,
            gesture: s.gesture,
            hand_closure: s.hand_closure,
        };
        let sensed = self.control.sense(&m, &self.tree.out);
        self.tracker.sensed(t_s, &sensed);
        let v = sensed.verdict;
        let detached = self.world.truth().clamp_detached;
        if detached {
            let summary = self.tracker.summary_mut();
            summary
                .clamp_events
                .push((t_s, "pulled off (force above the clamp's capacity)".into()));
            summary.clamp_held = false;
        }
        self.tracker.switch(t_s, s.switch_closed, detached);
        // The tree at 100 Hz.
        if now.is_multiple_of(TREE_EVERY * DT_NS) && self.status == Status::Running {
            let out = self.tree.tick(&sensed.tree_input);
            if out.status != Status::Running {
                self.status = out.status;
                self.reason = self.tree.reason.clone();
            }
        }
        let out = self.tree.out;
        // The task's properties, over what the software saw this step and the tree after its
        // latest tick; a property marked `on_violation: hold` holds the robot from the next step.
        if self.monitor.observe(
            &self.control.params,
            &self.tree.spec,
            &self.tree.state,
            &self.tree.bb,
            &m,
            &sensed,
            &out,
            self.status != Status::Running,
        ) {
            self.control.property_hold = true;
        }
        self.observed = Some((m, sensed));
        let acted = self.control.act(&m, &sensed, &out);
        let cmd = acted.command;
        self.tracker.acted(&acted);
        self.world.step(&Actuation {
            arm_torque_nm: cmd.arm_torque_nm,
            base_twist: cmd.base_twist,
            hand_close: acted.hand_close,
        });
        // Statistics.
        let ws = sensed.wrench_sensor;
        let f_world = sensed.world_from_sensor.rot * nalgebra::Vector3::new(ws[0], ws[1], ws[2]);
        let truth = *self.world.truth();
        let phase = self.tree.phase();
        let (spec, state) = (&self.tree.spec, &self.tree.state);
        let root = &spec.nodes[0].children;
        self.tracker.phase(
            t_s,
            phase,
            &[f_world.x, f_world.y, f_world.z],
            |i| root.get(i).map(|c| spec.node(*c).name.clone()),
            |i| root.get(i).map(|c| state.status(*c)),
        );
        let w = truth.world_from_wrist.trans;
        let wrist_accel = match self.wrist_hist {
            [Some(p1), Some(p2)] => Some((w - p1 * 2.0 + p2) / 1e-6),
            _ => None,
        };
        self.wrist_hist = [Some(w), self.wrist_hist[0]];
        let mut effort = (None, None);
        if let (Some(i), true) = (truth.held, v.mode.is_conjoined()) {
            let summary = self.tracker.summary_mut();
            for k in 0..3 {
                summary.human_force_holding[k].add(-truth.coupling_world[k]);
            }
            let c = &truth.coupling_world;
            let with = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            summary.force_with_robot.add(with);
            effort.0 = Some(with);
            if let (Some(a), Some(o)) = (wrist_accel, self.world.scenario.objects.get(i)) {
                let g = self.control.model().gravity;
                let alone = ((a - g) * o.mass_kg).norm();
                summary.force_alone.add(alone);
                effort.1 = Some(alone);
            }
        }
        let mut tick = Tick::from_software(&m, &sensed, &acted, &self.control.params);
        if v.mode == Mode::Conjoined(Priority::Base) && now.is_multiple_of(TREE_EVERY * DT_NS) {
            let c = &truth.coupling_world;
            self.carry.push(CarrySample {
                t_s,
                base_yaw_rad: m.q[2],
                world_from_ee: sensed.world_from_ee,
                arm_base_from_ee_xyz_m: tick.arm_base_from_ee.trans.into(),
                force_n: f_world.norm(),
                moment_nm: nalgebra::Vector3::from(tick.moment_world).norm(),
                worker_force_n: (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt(),
            });
        }
        tick.tree_status = self.status;
        tick.phase = phase;
        tick.active_leaf = self.tree.active_leaf();
        tick.world_from_wrist = truth.world_from_wrist;
        tick.human_force_world = [
            -truth.coupling_world[0],
            -truth.coupling_world[1],
            -truth.coupling_world[2],
        ];
        tick.holding = truth.held.is_some();
        tick.effort_with_robot_n = effort.0;
        tick.effort_alone_n = effort.1;
        tick
    }

    /// The summary so far.
    pub fn summary(&self) -> RunSummary {
        let (spec, state) = (&self.tree.spec, &self.tree.state);
        let root = &spec.nodes[0].children;
        let mut s = self.tracker.summary(
            self.status,
            self.reason.clone(),
            self.world.now_ns() as f64 * 1e-9,
            |i| root.get(i).map(|c| state.status(*c)),
        );
        s.carry = carry_metrics(&self.carry, CARRY_WINDOW_S);
        s.properties = self
            .monitor
            .set()
            .defs()
            .iter()
            .map(|d| d.name.clone())
            .collect();
        s.property_violations = self.monitor.violations();
        s
    }
}
