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
//! - **diagnostics**: publishes the control loop's health snapshots (one per second of the
//!   robot's clock, through an `rtrb` ring) on `/diagnostics` ([`crate::diagnostics`]); the tree
//!   thread publishes the tree's status changes and its description.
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
//!
//! The files: [`cycle`] the control loop (the start-up, the cycle, the way out), [`threads`] the
//! other threads and what they share, [`clock`] the clocks and the wait for a cycle, [`report`]
//! what the run did.

mod clock;
mod cycle;
mod report;
mod threads;

pub use clock::{Metronome, PERIOD_NS, TREE_PERIOD_NS, wall_ns};
pub use cycle::{MAX_RELEASE_CYCLES, fresh, measurements, release_step};
pub use report::{Ended, Histogram, Report, status_line};
pub use threads::{MAX_PHASES, realtime};

use crate::config::{Ros2Config, Trigger};
use crate::diagnostics::{Health, HealthContext};
use crate::error::Ros2Error;
use crate::link::INPUT_ROLES;
use crate::link::Link;
use clock::Waiter;
use cycle::ControlParts;
use mocaman_runtime::record::Recorder;
use mocaman_runtime::software::{TreeInput, load_task};
use mocaman_runtime::{RunOptions, Tick, read_robot};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
use threads::{Handoff, Shared};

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

/// Run `opts.task` on the robot until the tree completes, `stop` is set (Ctrl-C), or
/// `max_duration_s` passes.
pub fn run(opts: &BackendOptions, stop: Arc<AtomicBool>) -> Result<Report, Ros2Error> {
    let cfg = &opts.config;
    let spec = load_task(&opts.task)?;
    let (robot_cfg, model, settings) = read_robot(&opts.robot)?;
    let mut link = Link::new(cfg, opts.domain)?;
    let twist_stop = link.take_twist_stop().ok_or_else(|| Ros2Error::Dds {
        what: "base twist (watchdog)".into(),
        message: "the watchdog's publisher was taken already".into(),
    })?;
    let discovery = std::sync::Mutex::new(link.discovery());
    let diag_publishers = link.take_diagnostics();
    let mismatches = std::sync::Mutex::new(Vec::<String>::new());
    let (health_w, health_r) = rtrb::RingBuffer::<Health>::new(16);
    let recorder = match &opts.record {
        Some(dir) => Some(Recorder::create(dir)?),
        None => None,
    };
    let t_wall0 = Instant::now();
    let shared = Shared::new(stop);
    let (tin_w, tin_r) = triple_buffer::triple_buffer(&None::<TreeInput>);
    let (tout_w, tout_r) = triple_buffer::triple_buffer(&None::<Handoff>);
    let (view_w, view_r) =
        triple_buffer::triple_buffer(&(mocaman_tree::TreeState::new(&spec), spec.blackboard()));
    let (ticks_w, ticks_r) = rtrb::RingBuffer::<Tick>::new(1024);
    // The properties' first violations (the bag's time, the summary's line), to the recorder: at
    // most one per property in a run.
    let (violations_w, violations_r) = rtrb::RingBuffer::<(u64, String)>::new(64);
    let wait_error = |e: std::io::Error| Ros2Error::Wait {
        topic: cfg.topics.joint_states.name.clone(),
        message: e.to_string(),
    };
    let poll = mio::Poll::new().map_err(wait_error)?;
    if cfg.control.trigger == Trigger::JointStates {
        link.register_joint_states(poll.registry(), mio::Token(0))
            .map_err(wait_error)?;
    }
    let watchdog_ns = (cfg.control.watchdog_s * 1e9) as u64;
    std::thread::scope(|scope| -> Result<Report, Ros2Error> {
        // The watchdog: the base stops even when the control loop does not run.
        let sh = &shared;
        let rt = cfg.control.realtime_priority;
        let disc = &discovery;
        let stop_twist = &twist_stop;
        let found = &mismatches;
        let watchdog = scope.spawn(move || {
            threads::watchdog(sh, disc, found, stop_twist, t_wall0, watchdog_ns, rt)
        });
        let diag_spec = spec.clone();
        let diag_cx = HealthContext {
            node: cfg.node_name.clone(),
            roles: INPUT_ROLES,
            topics: std::array::from_fn(|i| {
                cfg.topics
                    .all()
                    .iter()
                    .find(|t| t.0 == INPUT_ROLES[i])
                    .map(|t| t.1.name.clone())
                    .unwrap_or_default()
            }),
            trigger: format!("{:?}", cfg.control.trigger),
            scheduling: match cfg.control.realtime_priority {
                Some(p) => format!("SCHED_FIFO {p} requested"),
                None => "normal".into(),
            },
            period_ns: PERIOD_NS,
        };
        let diag_pubs = diag_publishers.as_ref();
        let diag = scope.spawn(move || {
            if let Some(p) = diag_pubs {
                threads::diagnostics(sh, p, &diag_cx, &diag_spec, found, t_wall0, health_r);
            }
        });
        let waiter = Waiter {
            trigger: cfg.control.trigger,
            metronome: Metronome::new(),
            poll,
            events: mio::Events::with_capacity(16),
        };
        let result = cycle::control(
            cfg,
            &mut link,
            waiter,
            disc,
            sh,
            t_wall0,
            ControlParts {
                no_stiffness_raise: opts.no_stiffness_raise,
                max_duration_s: opts.max_duration_s,
                robot_cfg: &robot_cfg,
                model,
                settings,
                spec,
                tin_w,
                tin_r,
                tout_w,
                tout_r,
                view_w,
                view_r,
                ticks_w,
                ticks_r,
                violations_w,
                violations_r,
                recorder,
                health_w,
                tree_publishers: diag_publishers.as_ref(),
            },
            scope,
        );
        shared.done.store(true, Ordering::Release);
        let _ = diag.join();
        let mismatches = watchdog.join().unwrap_or_default();
        let mut report = result?;
        report.qos_mismatches = mismatches;
        report.watchdog_stops = shared.watchdog_stops.load(Ordering::Relaxed);
        report.counters = link.counters.clone();
        report.conflicts = link.conflicts.clone();
        Ok(report)
    })
}
