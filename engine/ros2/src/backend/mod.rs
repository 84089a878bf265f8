//! The robot backend: a task tree and the whole-body controller on the robot, through ROS 2.
//!
//! Threads (all inside [`run`]):
//! - **control** (the caller's thread): every 1 ms (trigger `Timer`) or on each arm joint state
//!   (trigger `JointStates`): drain the subscriptions ([`Link`]), [`ControlLoop::sense`], hand the
//!   [`TreeInput`] to the tree, [`ControlLoop::act`] with the tree's latest [`TreeOutput`], publish
//!   the torque, the twist and the hand; the status at 10 Hz; a tick to the recorder every 10 ms.
//! - **tree**: [`TaskRunner::tick`] every 10 ms of the robot's clock.
//! - **recorder**: writes the ticks to the bag (the simulator's layout, [`Recorder`]).
//! - **watchdog**: publishes a zero twist when no control cycle has completed for `watchdog_s`
//!   (the control loop stalled, or no joint state arrives under trigger `JointStates`); reports
//!   QoS mismatches on the subscriptions.
//!
//! Hand-offs between our threads are wait-free: `triple_buffer` for the latest [`TreeInput`] and
//! [`TreeOutput`], an `rtrb` ring for the ticks (a full ring drops the tick and counts it; the
//! control loop never waits), atomics for the heartbeat and the stop flag. The DDS calls
//! themselves (take, publish) are RustDDS's and take its internal locks.
//!
//! Stale data stops motion: the supervisor faults on a joint state or a wrench older than its
//! watchdog and the controller then commands a zero twist and damping; odometry older than
//! `staleness.odometry_s` counts as a stale joint state. On the way out (the tree completed,
//! Ctrl-C, `--duration-s`, an error) the last commands are a zero twist and a zero arm torque,
//! the torque ramped to zero within the arm's torque-rate limit ([`release_step`]).

use crate::config::{Ros2Config, Trigger};
use crate::inputs::Counters;
use crate::link::{Latest, Link};
use mocaman_robot::Se3;
use mocaman_runtime::record::Recorder;
use mocaman_runtime::sim_run::read_robot;
use mocaman_runtime::software::{
    ControlLoop, Measurements, SoftwareOptions, TaskRunner, TreeInput, TreeOutput, load_task,
};
use mocaman_runtime::track::RunTracker;
use mocaman_runtime::{RunOptions, RunSummary, Tick};
use mocaman_tree::{NodeId, Status, TreeSpec};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

const PERIOD_NS: u64 = 1_000_000;
const TREE_PERIOD_NS: u64 = 10_000_000;

/// The phases (root children) whose statuses the tree hands the control loop with its output.
pub const MAX_PHASES: usize = 32;

/// The tree's output and the status of each phase (root child; the first [`MAX_PHASES`]), so
/// that the control loop's summary knows how each phase ended.
type Handoff = (TreeOutput, [Status; MAX_PHASES]);

/// The longest release of the way out (cycles of 1 ms): then zero, whatever is left (at the
/// Panda's 1000 N m/s and its 87 N m torque limit a release takes at most 87 cycles).
pub const MAX_RELEASE_CYCLES: u32 = 200;

/// One cycle of the way out's release: each joint's torque (N m) moved toward zero by at most
/// `step_nm` (the torque-rate limit times the 1 ms period); a non-finite torque becomes zero.
pub fn release_step(tau_nm: &[f64; 7], step_nm: f64) -> [f64; 7] {
    let mut out = [0.0; 7];
    for (o, t) in out.iter_mut().zip(tau_nm) {
        *o = if t.is_finite() {
            *t - t.clamp(-step_nm, step_nm)
        } else {
            0.0
        };
    }
    out
}

/// The statuses of the root's children (the first [`MAX_PHASES`]; `Idle` beyond them).
fn phase_statuses(runner: &TaskRunner) -> [Status; MAX_PHASES] {
    let mut out = [Status::Idle; MAX_PHASES];
    for (o, c) in out.iter_mut().zip(&runner.spec.nodes[0].children) {
        *o = runner.state.status(*c);
    }
    out
}

/// What to run and how.
#[derive(Clone, Debug)]
pub struct BackendOptions {
    /// The task file.
    pub task: PathBuf,
    /// The robot description, configuration and controller settings.
    pub robot: RunOptions,
    /// The ROS 2 configuration.
    pub config: Ros2Config,
    /// The DDS domain.
    pub domain: u16,
    /// Where to write the bag; `None`: no recording.
    pub record: Option<PathBuf>,
    /// End after this much of the robot's time (s), if the tree has not completed.
    pub max_duration_s: Option<f64>,
    /// Keep the preset's K_z (the paper's ablation).
    pub no_stiffness_raise: bool,
}

/// Why the run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ended {
    /// The tree completed.
    TreeCompleted,
    /// Ctrl-C (the stop flag).
    Interrupted,
    /// `max_duration_s` passed.
    Duration,
}

/// A latency histogram with 1 us bins up to 20 ms (no allocation while recording).
#[derive(Clone, Debug)]
pub struct Histogram {
    bins: Vec<u32>,
    /// Samples above the last bin.
    pub over: u64,
    /// Samples.
    pub count: u64,
    /// Largest sample (us).
    pub max_us: f64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self {
            bins: vec![0; 20_000],
            over: 0,
            count: 0,
            max_us: 0.0,
        }
    }
}

impl Histogram {
    /// Add a sample (ns).
    pub fn add(&mut self, ns: u64) {
        let us = ns / 1000;
        match self.bins.get_mut(us as usize) {
            Some(b) => *b += 1,
            None => self.over += 1,
        }
        self.count += 1;
        self.max_us = self.max_us.max(ns as f64 * 1e-3);
    }
    /// The `p` quantile (0..1) in us (the bin's upper edge); `None` when empty.
    pub fn quantile_us(&self, p: f64) -> Option<f64> {
        if self.count == 0 {
            return None;
        }
        let want = ((self.count as f64) * p).ceil().max(1.0) as u64;
        let mut seen = 0u64;
        for (i, b) in self.bins.iter().enumerate() {
            seen += u64::from(*b);
            if seen >= want {
                return Some(i as f64 + 1.0);
            }
        }
        Some(self.max_us)
    }
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct Report {
    /// The task's name.
    pub task: String,
    /// The tree's status at the end, and the failure reason.
    pub status: Status,
    /// See above.
    pub reason: Option<String>,
    /// Why it ended.
    pub ended: Ended,
    /// The robot's time from the first cycle to the last (s).
    pub duration_s: f64,
    /// Control cycles run.
    pub cycles: u64,
    /// Timer periods with no cycle (the loop was late by a whole period or more).
    pub missed_cycles: u64,
    /// How late each cycle started against its deadline (trigger `Timer`).
    pub lateness: Histogram,
    /// The compute time of a cycle: from its start to the last command published.
    pub cycle_time: Histogram,
    /// From a wrench arriving (DDS reception) to the torque command of that cycle published.
    pub latency: Histogram,
    /// Commands published: arm torque, base twist, hand; and publications that failed.
    pub published: [u64; 3],
    /// See above.
    pub publish_errors: u64,
    /// Incoming messages accepted and rejected, by topic and reason.
    pub counters: Counters,
    /// QoS mismatches found on the subscriptions.
    pub qos_mismatches: Vec<String>,
    /// Input topics found with two writers.
    pub conflicts: Vec<String>,
    /// How the start-up went: what it waited for, and how long.
    pub startup: String,
    /// Times the watchdog found the control loop silent and stopped the base.
    pub watchdog_stops: u64,
    /// The longest wall time between two control cycles (ms), and when (the robot's time, s).
    pub longest_gap_ms: (f64, f64),
    /// The simulator's summary of the run (phases with their gesture and force, clamp and
    /// supervisor events, active limits, fallbacks; on the robot's clock: from the first cycle).
    pub summary: RunSummary,
    /// The control thread's scheduling (`SCHED_FIFO 80`, or `normal` and why).
    pub scheduling: String,
    /// The way out's release: the cycles it took, the largest torque step between two commands
    /// from the last cycle's command to the final zero (N m), and the rate limit per cycle (N m).
    pub release: (u32, f64, f64),
    /// The bag, and the ticks the recorder could not take (its ring was full).
    pub recording: Option<PathBuf>,
    /// See above.
    pub recording_dropped: u64,
}

/// Put the calling thread under SCHED_FIFO at `priority`; the scheduling in effect, as text.
pub fn realtime(priority: Option<u8>) -> String {
    use thread_priority::{
        RealtimeThreadSchedulePolicy, ThreadPriority, ThreadPriorityValue, ThreadSchedulePolicy,
        set_thread_priority_and_policy, thread_native_id,
    };
    let Some(p) = priority else {
        return "normal".into();
    };
    let value = match ThreadPriorityValue::try_from(p) {
        Ok(v) => v,
        Err(e) => return format!("normal (priority {p}: {e})"),
    };
    match set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    ) {
        Ok(()) => format!("SCHED_FIFO {p}"),
        Err(e) => {
            format!("normal (SCHED_FIFO {p} refused: {e:?}; it needs root or an rtprio limit)")
        }
    }
}

/// A setup error, or a failure at run time, with what and where.
pub type BackendError = String;

/// The wall clock (ns since the Unix epoch, 0 before it): the cycle's time under trigger `Timer`,
/// the drivers' stamps' clock.
pub fn wall_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// The measurements of a cycle at `now_ns` from the latest samples; `None` until the arm, the
/// base and the wrench have each been received once.
pub fn measurements(
    latest: &Latest,
    now_ns: u64,
    cfg: &Ros2Config,
    hand_closure: f64,
) -> Option<Measurements> {
    let (arm, base, (ft_stamp_ns, ft_raw)) = (latest.arm?, latest.base?, latest.wrench?);
    let yaw = base.pose[2];
    let (sy, cy) = yaw.sin_cos();
    let [vx, vy, wz] = base.twist;
    let mut q = [0.0; 10];
    let mut qd = [0.0; 10];
    q[..3].copy_from_slice(&base.pose);
    q[3..].copy_from_slice(&arm.q);
    qd[..3].copy_from_slice(&[cy * vx - sy * vy, sy * vx + cy * vy, wz]);
    qd[3..].copy_from_slice(&arm.qd);
    let age = |stamp: u64| now_ns.saturating_sub(stamp) as f64 * 1e-9;
    let base_fresh = age(base.stamp_ns) <= cfg.staleness.odometry_s;
    let arm_fresh = age(arm.stamp_ns) <= cfg.staleness.joint_states_s;
    if !(base_fresh && arm_fresh) {
        // No damping on stale velocities: the supervisor stops the robot on the stale stamp.
        qd = [0.0; 10];
    }
    let wrist = latest.human_pose.map(|(t, p, w)| {
        let rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            w[0], w[1], w[2], w[3],
        ))
        .to_rotation_matrix()
        .into_inner();
        (
            Se3 {
                rot,
                trans: nalgebra::Vector3::new(p[0], p[1], p[2]),
            },
            t,
        )
    });
    Some(Measurements {
        now_ns,
        q,
        qd,
        joints_stamp_ns: if base_fresh { arm.stamp_ns } else { 0 },
        ft_raw,
        ft_stamp_ns,
        switch_closed: latest.clamp_closed.unwrap_or(false),
        wrist,
        gesture: latest.gestures.last().copied(),
        hand_closure,
    })
}

/// Whether the arm, the base and the wrench are each within their staleness at `now_ns` (the
/// start-up waits for it: the supervisor would not be ready otherwise).
pub fn fresh(latest: &Latest, now_ns: u64, cfg: &Ros2Config) -> bool {
    let s = &cfg.staleness;
    let ok = |stamp: u64, max_s: f64| now_ns.saturating_sub(stamp) as f64 * 1e-9 <= max_s;
    latest.arm.is_some_and(|a| ok(a.stamp_ns, s.joint_states_s))
        && latest.base.is_some_and(|b| ok(b.stamp_ns, s.odometry_s))
        && latest.wrench.is_some_and(|w| ok(w.0, s.wrench_s))
}

/// The status line: `mode=... node=... tree=... fault=...`, the fault read from the mode (the
/// fault's kind in [`Mode::Fault`], else `-`).
///
/// [`Mode::Fault`]: mocaman_safety::Mode::Fault
pub fn status_line(mode: &mocaman_safety::Mode, node: &str, tree: Status) -> String {
    let fault = match mode {
        mocaman_safety::Mode::Fault(f) => format!("{f:?}"),
        _ => "-".into(),
    };
    format!(
        "mode={mode:?} node={} tree={} fault={fault}",
        if node.is_empty() { "-" } else { node },
        tree.name(),
    )
}

fn node_name(spec: &TreeSpec, leaf: Option<u16>) -> &str {
    leaf.map(|n| spec.node(NodeId(n)).name.as_str())
        .unwrap_or("")
}

struct Shared {
    stop: Arc<AtomicBool>,
    done: AtomicBool,
    /// Wall time of the last completed control cycle (ns since the run began).
    heartbeat_ns: AtomicU64,
    /// Between the first control cycle and the last: a silence then is a stall, and counted.
    cycling: AtomicBool,
    watchdog_stops: AtomicU64,
}

/// Run `opts.task` on the robot until the tree completes, `stop` is set (Ctrl-C), or
/// `max_duration_s` passes.
pub fn run(opts: &BackendOptions, stop: Arc<AtomicBool>) -> Result<Report, BackendError> {
    let cfg = &opts.config;
    let spec = load_task(&opts.task)?;
    let (robot_cfg, model, settings) = read_robot(&opts.robot).map_err(|e| e.to_string())?;
    let mut link = Link::new(cfg, opts.domain)?;
    let twist_stop = link
        .take_twist_stop()
        .ok_or("the watchdog's publisher is gone")?;
    let discovery = std::sync::Mutex::new(link.discovery());
    let recorder = match &opts.record {
        Some(dir) => Some(Recorder::create(dir)?),
        None => None,
    };
    let t_wall0 = Instant::now();
    let shared = Shared {
        stop,
        done: AtomicBool::new(false),
        heartbeat_ns: AtomicU64::new(0),
        cycling: AtomicBool::new(false),
        watchdog_stops: AtomicU64::new(0),
    };
    let (tin_w, tin_r) = triple_buffer::triple_buffer(&None::<TreeInput>);
    let (tout_w, tout_r) = triple_buffer::triple_buffer(&None::<Handoff>);
    let (ticks_w, ticks_r) = rtrb::RingBuffer::<Tick>::new(1024);
    let poll = mio::Poll::new().map_err(|e| format!("mio: {e}"))?;
    if cfg.control.trigger == Trigger::JointStates {
        link.register_joint_states(poll.registry(), mio::Token(0))
            .map_err(|e| format!("cannot wait on {}: {e}", cfg.topics.joint_states.name))?;
    }
    let watchdog_ns = (cfg.control.watchdog_s * 1e9) as u64;
    std::thread::scope(|scope| -> Result<Report, BackendError> {
        // The watchdog: the base stops even when this loop does not run.
        let sh = &shared;
        let rt = cfg.control.realtime_priority;
        let disc = &discovery;
        let watchdog = scope.spawn(move || {
            let _ = realtime(rt);
            // Each mismatch once; while running, also on standard error when it is found.
            let take_mismatches = |seen: &mut Vec<String>, warn: bool| {
                let found = match disc.lock() {
                    Ok(mut d) => d.poll(),
                    Err(_) => Vec::new(),
                };
                for (_, m) in found {
                    if !seen.contains(&m) {
                        if warn {
                            eprintln!("warning: QoS mismatch: {m}");
                        }
                        seen.push(m);
                    }
                }
            };
            let mut mismatches: Vec<String> = Vec::new();
            let mut silent = false;
            let mut k = 0u32;
            while !sh.done.load(Ordering::Acquire) {
                std::thread::sleep(Duration::from_millis(5));
                k = k.wrapping_add(1);
                let now = t_wall0.elapsed().as_nanos() as u64;
                let beat = sh.heartbeat_ns.load(Ordering::Acquire);
                if now.saturating_sub(beat) > watchdog_ns {
                    // Before the first cycle and after the last, the base is kept stopped too,
                    // but only a silence between them is a stall.
                    if !silent && sh.cycling.load(Ordering::Acquire) {
                        sh.watchdog_stops.fetch_add(1, Ordering::Relaxed);
                        silent = true;
                    }
                    if k.is_multiple_of(2) {
                        let _ = twist_stop.publish_zero();
                    }
                } else {
                    silent = false;
                }
                if k.is_multiple_of(20) {
                    take_mismatches(&mut mismatches, true);
                }
            }
            take_mismatches(&mut mismatches, false);
            mismatches
        });
        let waiter = Waiter {
            trigger: cfg.control.trigger,
            metronome: Metronome::new(),
            poll,
            events: mio::Events::with_capacity(16),
        };
        let result = control(
            opts,
            &mut link,
            waiter,
            disc,
            sh,
            t_wall0,
            ControlParts {
                robot_cfg: &robot_cfg,
                model,
                settings,
                spec,
                tin_w,
                tin_r,
                tout_w,
                tout_r,
                ticks_w,
                ticks_r,
                recorder,
            },
            scope,
        );
        shared.done.store(true, Ordering::Release);
        let mismatches = watchdog.join().unwrap_or_default();
        let mut report = result?;
        report.qos_mismatches = mismatches;
        report.watchdog_stops = shared.watchdog_stops.load(Ordering::Relaxed);
        report.counters = link.counters.clone();
        report.conflicts = link.conflicts.clone();
        Ok(report)
    })
}

struct ControlParts<'a> {
    robot_cfg: &'a mocaman_robot::RobotConfig,
    model: mocaman_robot::Model,
    settings: mocaman_control::ControllerConfig,
    spec: TreeSpec,
    tin_w: triple_buffer::Input<Option<TreeInput>>,
    tin_r: triple_buffer::Output<Option<TreeInput>>,
    tout_w: triple_buffer::Input<Option<Handoff>>,
    tout_r: triple_buffer::Output<Option<Handoff>>,
    ticks_w: rtrb::Producer<Tick>,
    ticks_r: rtrb::Consumer<Tick>,
    recorder: Option<Recorder>,
}

/// What woke the control loop.
enum Wake {
    /// A cycle at `now_ns`; under `Timer`, how late it started against its deadline.
    Cycle { now_ns: u64, late_ns: Option<u64> },
    /// Nothing new (trigger `JointStates`: no joint state within 5 ms).
    Nothing,
}

/// A 1 kHz timer on the monotonic clock: sleeps to 150 us before each deadline, then spins.
#[derive(Clone, Copy, Debug)]
pub struct Metronome {
    deadline: Instant,
    /// Periods with no tick: the caller was late by a whole period or more.
    pub missed: u64,
}

impl Metronome {
    /// Deadlines every 1 ms from now.
    pub fn new() -> Self {
        Self {
            deadline: Instant::now(),
            missed: 0,
        }
    }
    /// Wait for the next deadline; how late the wake-up was. A tick late by a whole period or
    /// more skips the periods it missed (and counts them) rather than run them back to back.
    pub fn tick(&mut self) -> Duration {
        let period = Duration::from_nanos(PERIOD_NS);
        self.deadline += period;
        let now = Instant::now();
        if self.deadline > now + Duration::from_micros(200) {
            std::thread::sleep(self.deadline - now - Duration::from_micros(150));
        }
        while Instant::now() < self.deadline {
            std::hint::spin_loop();
        }
        let late = Instant::now().saturating_duration_since(self.deadline);
        if late >= period {
            let skipped = (late.as_nanos() / period.as_nanos()) as u32;
            self.missed += u64::from(skipped);
            self.deadline += period * skipped;
        }
        late
    }
}

impl Default for Metronome {
    fn default() -> Self {
        Self::new()
    }
}

/// Waits for the next cycle.
struct Waiter {
    trigger: Trigger,
    metronome: Metronome,
    poll: mio::Poll,
    events: mio::Events,
}

impl Waiter {
    /// Sleep to the next deadline (`Timer`: sleep, then spin the last 150 us) or wait for a joint
    /// state (`JointStates`), then drain the subscriptions.
    fn wait(&mut self, link: &mut Link) -> Wake {
        match self.trigger {
            Trigger::Timer => {
                let late = self.metronome.tick();
                let now_ns = link.poll(wall_ns);
                Wake::Cycle {
                    now_ns,
                    late_ns: Some(late.as_nanos() as u64),
                }
            }
            Trigger::JointStates => {
                let _ = self
                    .poll
                    .poll(&mut self.events, Some(Duration::from_millis(5)));
                match link.poll_on_joint_states() {
                    Some(now_ns) if link.latest.new_arm => Wake::Cycle {
                        now_ns,
                        late_ns: None,
                    },
                    _ => Wake::Nothing,
                }
            }
        }
    }
}

fn publish(link: &Link, report: &mut Report, tau: &[f64; 7], tw: &[f64; 3], hand: f64) {
    for (i, r) in [
        link.publish_torque(tau),
        link.publish_twist(tw[0], tw[1], tw[2]),
        link.publish_hand(hand),
    ]
    .into_iter()
    .enumerate()
    {
        match r {
            Ok(()) => report.published[i] += 1,
            Err(_) => report.publish_errors += 1,
        }
    }
}

/// Report the input topics newly found with two writers, on standard error.
fn report_conflicts(link: &mut Link) {
    for c in &link.conflicts[link.conflicts_reported..] {
        eprintln!("warning: {c}");
    }
    link.conflicts_reported = link.conflicts.len();
}

#[allow(clippy::too_many_arguments)] // the control thread's parts, each borrowed differently
fn control<'scope>(
    opts: &BackendOptions,
    link: &mut Link,
    mut waiter: Waiter,
    discovery: &std::sync::Mutex<crate::link::Discovery>,
    sh: &'scope Shared,
    t_wall0: Instant,
    parts: ControlParts<'_>,
    scope: &'scope std::thread::Scope<'scope, '_>,
) -> Result<Report, BackendError> {
    let cfg = &opts.config;
    let ControlParts {
        robot_cfg,
        model,
        settings,
        spec,
        mut tin_w,
        mut tin_r,
        mut tout_w,
        mut tout_r,
        mut ticks_w,
        mut ticks_r,
        mut recorder,
    } = parts;
    let mut last_now: Option<u64> = None;
    let scheduling = realtime(cfg.control.realtime_priority);
    if scheduling.contains("refused") {
        eprintln!("warning: control thread: {scheduling}");
    }
    // Start-up: command nothing until every command topic has a matched reader (a driver that
    // started first then gets the first command) and every input has delivered fresh data.
    let startup = Instant::now();
    let first = loop {
        if sh.stop.load(Ordering::Acquire) {
            return Err("interrupted before the robot's data arrived".into());
        }
        let woke = waiter.wait(link);
        report_conflicts(link);
        let unmatched: Vec<String> = match discovery.lock() {
            Ok(mut d) => {
                for (_, m) in d.poll() {
                    eprintln!("warning: QoS mismatch: {m}");
                }
                d.unmatched_commands()
                    .iter()
                    .map(|t| t.to_string())
                    .collect()
            }
            Err(_) => Vec::new(),
        };
        if let Wake::Cycle { now_ns, .. } = woke
            && unmatched.is_empty()
            && let Some(m) = measurements(&link.latest, now_ns, cfg, 0.0)
            && fresh(&link.latest, now_ns, cfg)
        {
            break m;
        }
        if startup.elapsed().as_secs_f64() > cfg.control.startup_timeout_s {
            let l = &link.latest;
            let t = &cfg.topics;
            let missing: Vec<&str> = [
                (l.arm.is_none(), t.joint_states.name.as_str()),
                (l.base.is_none(), t.odometry.name.as_str()),
                (l.wrench.is_none(), t.wrench.name.as_str()),
            ]
            .into_iter()
            .filter(|x| x.0)
            .map(|x| x.1)
            .collect();
            let mut why = Vec::new();
            if !missing.is_empty() {
                why.push(format!("no data on {}", missing.join(", ")));
            }
            if !unmatched.is_empty() {
                why.push(format!("no subscriber on {}", unmatched.join(", ")));
            }
            if why.is_empty() {
                why.push("no fresh data on every input at once".into());
            }
            return Err(format!(
                "start-up: {} after {} s (control.startup_timeout_s); nothing was commanded; rejected so far: {:?}",
                why.join("; "),
                cfg.control.startup_timeout_s,
                link.counters.topics
            ));
        }
    };
    let startup_s = startup.elapsed().as_secs_f64();
    let soft = SoftwareOptions {
        no_stiffness_raise: opts.no_stiffness_raise,
    };
    let mut control = ControlLoop::new(model, robot_cfg, settings, &first.q, soft)?;
    // One clock policy: the supervisor's watchdogs and skew are the link's.
    control.params = mocaman_safety::SupervisorParams::new(&cfg.supervisor())
        .map_err(|e| format!("staleness: {e}"))?;
    let world_from_ee = control.world_from_ee(&first.q);
    let k0 = control.initial_stiffness_z_n_per_m();
    let task_name = spec.name.clone();
    let tree_spec = spec.clone();
    // The tree's thread: its leaves are built there and never leave it.
    let tree = scope.spawn(
        move || -> Result<(Status, Option<String>, [Status; MAX_PHASES]), String> {
            let mut runner = TaskRunner::new(tree_spec, world_from_ee, k0)?;
            let mut next_ns: Option<u64> = None;
            loop {
                if sh.stop.load(Ordering::Acquire) || sh.done.load(Ordering::Acquire) {
                    return Ok((
                        runner.out.status,
                        runner.reason.clone(),
                        phase_statuses(&runner),
                    ));
                }
                if let Some(input) = *tin_r.read()
                    && next_ns.is_none_or(|n| input.now_ns >= n)
                {
                    let out = runner.tick(&input);
                    let phases = phase_statuses(&runner);
                    tout_w.write(Some((out, phases)));
                    next_ns = Some((input.now_ns / TREE_PERIOD_NS + 1) * TREE_PERIOD_NS);
                    if out.status != Status::Running {
                        return Ok((out.status, runner.reason.clone(), phases));
                    }
                }
                std::thread::sleep(Duration::from_micros(500));
            }
        },
    );
    // The recorder's thread.
    let rec_spec = spec.clone();
    let recorder_thread = scope.spawn(move || -> Result<Option<PathBuf>, String> {
        let Some(mut rec) = recorder.take() else {
            return Ok(None);
        };
        let mut write = |t: Tick| {
            let mode = format!("{:?}", t.verdict.mode);
            rec.record(&t, &mode, node_name(&rec_spec, t.active_leaf))
        };
        loop {
            let finished = sh.done.load(Ordering::Acquire);
            while let Ok(t) = ticks_r.pop() {
                write(t)?;
            }
            if finished {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        rec.finish().map(Some)
    });
    let initial_out = TreeOutput {
        goal: mocaman_behaviours::TaskGoal::initial(world_from_ee),
        tare_seq: 0,
        reset_seq: 0,
        status: Status::Running,
        active_leaf: None,
        phase: None,
    };
    let mut report = Report {
        task: task_name,
        status: Status::Running,
        reason: None,
        ended: Ended::Interrupted,
        duration_s: 0.0,
        cycles: 0,
        missed_cycles: 0,
        lateness: Histogram::default(),
        cycle_time: Histogram::default(),
        latency: Histogram::default(),
        published: [0; 3],
        publish_errors: 0,
        counters: Counters::default(),
        qos_mismatches: Vec::new(),
        conflicts: Vec::new(),
        summary: RunSummary::default(),
        release: (0, 0.0, 0.0),
        startup: format!(
            "every command topic had a subscriber and every input fresh data after {startup_s:.3} s"
        ),
        watchdog_stops: 0,
        longest_gap_ms: (0.0, 0.0),
        scheduling: String::new(),
        recording: None,
        recording_dropped: 0,
    };
    report.scheduling = scheduling;
    let t0_ns = first.now_ns;
    let mut tracker = RunTracker::new(spec.name.clone());
    let root = &spec.nodes[0].children;
    let phase_name = |i: usize| root.get(i).map(|c| spec.node(*c).name.clone());
    let mut phases = [Status::Idle; MAX_PHASES];
    let mut m = first;
    let mut hand = 0.0f64;
    let mut next_record_ns = t0_ns;
    let mut next_status_ns = t0_ns;
    let mut last_cmd: ([f64; 7], [f64; 3], f64);
    let mut end_out;
    let max_ns = opts.max_duration_s.map(|s| (s * 1e9) as u64);
    let ended = loop {
        let start = Instant::now();
        let out = match *tout_r.read() {
            Some((out, p)) => {
                phases = p;
                out
            }
            None => initial_out,
        };
        end_out = out;
        let sensed = control.sense(&m, &out);
        let t_s = m.now_ns.saturating_sub(t0_ns) as f64 * 1e-9;
        tracker.sensed(t_s, &sensed);
        tracker.switch(t_s, m.switch_closed, false);
        tin_w.write(Some(sensed.tree_input));
        let acted = control.act(&m, &sensed, &out);
        let cmd = acted.command;
        tracker.acted(&acted);
        let ws = sensed.wrench_sensor;
        let f_world = sensed.world_from_sensor.rot * nalgebra::Vector3::new(ws[0], ws[1], ws[2]);
        tracker.phase(
            t_s,
            out.phase,
            &[f_world.x, f_world.y, f_world.z],
            phase_name,
            |i| phases.get(i).copied(),
        );
        let target = if acted.hand_close { 1.0 } else { 0.0 };
        publish(
            link,
            &mut report,
            &cmd.arm_torque_nm,
            &cmd.base_twist,
            target,
        );
        last_cmd = (cmd.arm_torque_nm, cmd.base_twist, target);
        if let Some(r) = link.latest.wrench_received_ns {
            report.latency.add(wall_ns().saturating_sub(r));
        }
        report.cycle_time.add(start.elapsed().as_nanos() as u64);
        report.cycles += 1;
        let beat = t_wall0.elapsed().as_nanos() as u64;
        let gap_ms = beat.saturating_sub(sh.heartbeat_ns.load(Ordering::Relaxed)) as f64 * 1e-6;
        if report.cycles > 1 && gap_ms > report.longest_gap_ms.0 {
            report.longest_gap_ms = (gap_ms, m.now_ns.saturating_sub(t0_ns) as f64 * 1e-9);
        }
        sh.heartbeat_ns.store(beat, Ordering::Release);
        sh.cycling.store(true, Ordering::Release);
        let rel_ns = m.now_ns.saturating_sub(t0_ns);
        if m.now_ns >= next_status_ns {
            next_status_ns = m.now_ns + 100_000_000;
            let line = status_line(
                &sensed.verdict.mode,
                node_name(&spec, out.active_leaf),
                out.status,
            );
            if link.publish_status(&line).is_err() {
                report.publish_errors += 1;
            }
        }
        if m.now_ns >= next_record_ns {
            next_record_ns = (m.now_ns / TREE_PERIOD_NS + 1) * TREE_PERIOD_NS;
            let mut t = Tick::from_software(&m, &sensed, &acted, &control.params);
            t.now_ns = rel_ns;
            t.tree_status = out.status;
            t.phase = out.phase;
            t.active_leaf = out.active_leaf;
            if ticks_w.push(t).is_err() {
                report.recording_dropped += 1;
            }
        }
        report.duration_s = rel_ns as f64 * 1e-9;
        if out.status != Status::Running {
            break Ended::TreeCompleted;
        }
        if sh.stop.load(Ordering::Acquire) {
            break Ended::Interrupted;
        }
        if max_ns.is_some_and(|d| rel_ns >= d) {
            break Ended::Duration;
        }
        // The next cycle.
        loop {
            match waiter.wait(link) {
                Wake::Cycle { now_ns, late_ns } => {
                    if link.conflicts.len() > link.conflicts_reported {
                        report_conflicts(link);
                    }
                    if let Some(l) = late_ns {
                        report.lateness.add(l);
                    }
                    if last_now.is_some_and(|t| now_ns <= t) {
                        // The same joint state again (a peer repeating itself): answer with the
                        // last command, run no cycle.
                        let (tau, tw, h) = last_cmd;
                        publish(link, &mut report, &tau, &tw, h);
                        continue;
                    }
                    let dt = last_now.map_or(1e-3, |t| (now_ns - t) as f64 * 1e-9);
                    last_now = Some(now_ns);
                    let rate = dt / cfg.control.hand_close_s;
                    hand = if acted.hand_close {
                        (hand + rate).min(1.0)
                    } else {
                        (hand - rate).max(0.0)
                    };
                    match measurements(&link.latest, now_ns, cfg, hand) {
                        Some(x) => m = x,
                        None => continue,
                    }
                    break;
                }
                Wake::Nothing => {
                    if sh.stop.load(Ordering::Acquire) {
                        break;
                    }
                }
            }
        }
        if sh.stop.load(Ordering::Acquire) {
            break Ended::Interrupted;
        }
    };
    sh.cycling.store(false, Ordering::Release);
    // Leave the robot commanded to stop: zero twist at once; the arm's torque ramped to zero
    // within the torque-rate limit, one step per 1 ms (the robot compensates gravity), never a
    // step; the hand as it is.
    let h = last_cmd.2;
    let step_nm = robot_cfg.arm_limits.torque_rate_max_nm_per_s * PERIOD_NS as f64 * 1e-9;
    let mut tau = last_cmd.0;
    let mut largest_nm = 0.0f64;
    let mut release_cycles = 0u32;
    let mut metronome = Metronome::new();
    while tau.iter().any(|t| *t != 0.0) {
        let next = if release_cycles >= MAX_RELEASE_CYCLES {
            [0.0; 7]
        } else {
            release_step(&tau, step_nm)
        };
        for (a, b) in tau.iter().zip(&next) {
            largest_nm = largest_nm.max((a - b).abs());
        }
        tau = next;
        metronome.tick();
        publish(link, &mut report, &tau, &[0.0; 3], h);
        release_cycles += 1;
    }
    report.release = (release_cycles, largest_nm, step_nm);
    // Then zero and the final status, a few times, so that reliable readers have them.
    let final_status = status_line(&control.supervisor().mode, "", end_out.status);
    for _ in 0..5 {
        publish(link, &mut report, &[0.0; 7], &[0.0; 3], h);
        let _ = link.publish_status(&final_status);
        std::thread::sleep(Duration::from_millis(20));
    }
    sh.done.store(true, Ordering::Release);
    let (status, reason, last_phases) = tree
        .join()
        .map_err(|_| "the tree's thread panicked".to_string())??;
    report.recording = recorder_thread
        .join()
        .map_err(|_| "the recorder's thread panicked".to_string())??;
    report.status = if ended == Ended::TreeCompleted {
        end_out.status
    } else {
        status
    };
    report.reason = reason;
    report.ended = ended;
    // The tree's last statuses (it may have ticked once more than the control loop read).
    phases = last_phases;
    let mut summary = tracker.summary(
        report.status,
        report.reason.clone(),
        report.duration_s,
        |i| phases.get(i).copied(),
    );
    summary.clock = "robot time";
    report.summary = summary;
    report.missed_cycles = waiter.metronome.missed;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::{ArmSample, BaseSample};
    use mocaman_human::Gesture;

    fn latest(arm_stamp: u64, base_stamp: u64) -> Latest {
        Latest {
            arm: Some(ArmSample {
                stamp_ns: arm_stamp,
                q: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7],
                qd: [1.0; 7],
                tau: [0.0; 7],
            }),
            base: Some(BaseSample {
                stamp_ns: base_stamp,
                pose: [1.0, 2.0, std::f64::consts::FRAC_PI_2],
                twist: [0.5, 0.0, 0.1],
            }),
            wrench: Some((arm_stamp, [0.0, 0.0, 4.6, 0.0, 0.0, 0.0])),
            clamp_closed: Some(true),
            gestures: vec![Gesture::Fist, Gesture::WaveOut],
            human_pose: Some((arm_stamp, [0.6, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0])),
            wrench_received_ns: None,
            new_arm: true,
        }
    }

    #[test]
    fn measurements_map_the_streams_onto_the_model() {
        let cfg = Ros2Config::default();
        let now = 1_000_000_000;
        let m = measurements(&latest(now, now), now, &cfg, 0.25).expect("all streams present");
        assert_eq!(m.q[..3], [1.0, 2.0, std::f64::consts::FRAC_PI_2]);
        assert_eq!(m.q[3..], [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]);
        // The body-frame forward speed becomes world +y at yaw 90 degrees.
        assert!(m.qd[0].abs() < 1e-12 && (m.qd[1] - 0.5).abs() < 1e-12 && m.qd[2] == 0.1);
        assert_eq!(m.joints_stamp_ns, now);
        assert!(m.switch_closed);
        assert_eq!(m.gesture, Some(Gesture::WaveOut), "the newest gesture");
        assert_eq!(m.hand_closure, 0.25);
        let (w, t) = m.wrist.expect("a wrist pose");
        assert_eq!((t, w.trans.x), (now, 0.6));
        assert!((w.rot - nalgebra::Matrix3::identity()).norm() < 1e-12);
    }

    #[test]
    fn stale_odometry_reads_as_stale_joints_and_no_velocity_is_trusted() {
        let cfg = Ros2Config::default();
        let now = 1_000_000_000;
        let old = now - 200_000_000; // 0.2 s > staleness.odometry_s 0.1
        let m = measurements(&latest(now, old), now, &cfg, 0.0).expect("present");
        assert_eq!(m.joints_stamp_ns, 0, "the supervisor must see stale joints");
        assert_eq!(m.qd, [0.0; 10]);
        let m = measurements(&latest(old, now), now, &cfg, 0.0).expect("present");
        assert_eq!(
            m.joints_stamp_ns, old,
            "the arm's own stamp: the supervisor judges it"
        );
        assert_eq!(m.qd, [0.0; 10]);
        let mut l = latest(now, now);
        l.wrench = None;
        assert!(
            measurements(&l, now, &cfg, 0.0).is_none(),
            "no cycle without a wrench"
        );
    }

    #[test]
    fn the_release_ramps_every_joint_to_zero_within_the_rate_limit() {
        // The simulated carry's largest torque (17.7 N m on joint 2) and both signs.
        let mut tau = [0.4, -17.7, 3.0, 0.0, -0.999, 1.0, 87.0];
        let step = 1.0;
        let mut cycles = 0;
        while tau.iter().any(|t| *t != 0.0) {
            let next = release_step(&tau, step);
            for (a, b) in tau.iter().zip(&next) {
                assert!((a - b).abs() <= step, "a step of {} N m", (a - b).abs());
                assert!(
                    b.abs() <= a.abs() && a * b >= 0.0,
                    "{a} -> {b}: not toward zero"
                );
            }
            tau = next;
            cycles += 1;
            assert!(cycles <= MAX_RELEASE_CYCLES, "the release does not end");
        }
        assert_eq!(cycles, 87, "the largest torque sets the length");
        assert_eq!(
            release_step(&[f64::NAN, f64::INFINITY, 0.5, 0.0, 0.0, 0.0, 0.0], step),
            [0.0; 7],
            "non-finite torques are not ramped from"
        );
    }

    #[test]
    fn the_histogram_gives_quantiles_without_allocating() {
        let mut h = Histogram::default();
        assert_eq!(h.quantile_us(0.5), None);
        for us in 1..=100u64 {
            h.add(us * 1000 - 1);
        }
        h.add(50_000_000);
        assert_eq!(h.count, 101);
        assert_eq!(h.over, 1);
        assert_eq!(h.quantile_us(0.5), Some(51.0));
        assert_eq!(h.quantile_us(0.99), Some(100.0));
        assert_eq!(h.max_us, 50_000.0);
    }

    #[test]
    fn the_status_line_names_mode_node_tree_and_fault() {
        use mocaman_safety::{FaultKind, Mode, Priority};
        assert_eq!(
            status_line(&Mode::Conjoined(Priority::Arm), "carry", Status::Running),
            "mode=Conjoined(Arm) node=carry tree=RUNNING fault=-"
        );
        // The fault is read from the mode: the final status of a faulted run names it too.
        assert_eq!(
            status_line(&Mode::Fault(FaultKind::FtStale), "", Status::Failure),
            "mode=Fault(FtStale) node=- tree=FAILURE fault=FtStale"
        );
    }
}
