//! The backend's threads other than the control loop, and what they share with it: the
//! watchdog (a zero twist when the control cycles stop; the QoS mismatches), the tree (its
//! leaves built and ticked there; its status changes published), the recorder (the bag), the
//! diagnostics (the health snapshots published), and the control thread's real-time scheduling.
//!
//! Hand-offs are wait-free: `triple_buffer` for the latest [`TreeInput`] and [`Handoff`], `rtrb`
//! rings for the ticks and the health snapshots, atomics in [`Shared`] for the heartbeat and the
//! stop flag.

use super::clock::TREE_PERIOD_NS;
use crate::diagnostics::{Health, HealthContext, Publishers, TreeWatch, description, health_array};
use crate::error::Ros2Error;
use crate::link::{Discovery, TwistStop};
use mocaman_robot::Se3;
use mocaman_runtime::Tick;
use mocaman_runtime::record::Recorder;
use mocaman_runtime::software::{TaskRunner, TreeInput, TreeOutput};
use mocaman_tree::{NodeId, Status, TreeSpec};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The phases (root children) whose statuses the tree hands the control loop with its output.
pub const MAX_PHASES: usize = 32;

/// The tree's output and the status of each phase (root child; the first [`MAX_PHASES`]), so
/// that the control loop's summary knows how each phase ended.
pub(crate) type Handoff = (TreeOutput, [Status; MAX_PHASES]);

/// The tree's node statuses and blackboard after its latest tick, for the property monitor of the
/// control thread (`mocaman_runtime::monitor`): written in place into the triple buffer's back
/// buffer (sized at the start: no allocation on either side).
pub(crate) type TreeView = (mocaman_tree::TreeState, mocaman_tree::Blackboard);

/// The statuses of the root's children (the first [`MAX_PHASES`]; `Idle` beyond them).
fn phase_statuses(runner: &TaskRunner) -> [Status; MAX_PHASES] {
    let mut out = [Status::Idle; MAX_PHASES];
    for (o, c) in out.iter_mut().zip(&runner.spec.nodes[0].children) {
        *o = runner.state.status(*c);
    }
    out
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

pub(crate) fn node_name(spec: &TreeSpec, leaf: Option<u16>) -> &str {
    leaf.map(|n| spec.node(NodeId(n)).name.as_str())
        .unwrap_or("")
}

/// What the control loop and the other threads share (atomics only).
pub(crate) struct Shared {
    pub(crate) stop: Arc<AtomicBool>,
    pub(crate) done: AtomicBool,
    /// Wall time of the last completed control cycle (ns since the run began).
    pub(crate) heartbeat_ns: AtomicU64,
    /// Between the first control cycle and the last: a silence then is a stall, and counted.
    pub(crate) cycling: AtomicBool,
    pub(crate) watchdog_stops: AtomicU64,
}

impl Shared {
    pub(crate) fn new(stop: Arc<AtomicBool>) -> Self {
        Self {
            stop,
            done: AtomicBool::new(false),
            heartbeat_ns: AtomicU64::new(0),
            cycling: AtomicBool::new(false),
            watchdog_stops: AtomicU64::new(0),
        }
    }
}

/// The watchdog thread's body until the run is done: the base stops even when the control loop
/// does not run (a zero twist every 10 ms after `watchdog_ns` without a cycle, `t_wall0` the
/// run's start); the QoS mismatches found, each once (also added to `found` as they are found,
/// for the diagnostics).
pub(crate) fn watchdog(
    sh: &Shared,
    disc: &Mutex<Discovery>,
    found_shared: &Mutex<Vec<String>>,
    twist_stop: &TwistStop,
    t_wall0: Instant,
    watchdog_ns: u64,
    realtime_priority: Option<u8>,
) -> Vec<String> {
    let _ = realtime(realtime_priority);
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
                if let Ok(mut f) = found_shared.lock() {
                    f.push(m.clone());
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
}

/// What the tree thread publishes with: the publishers (`None`: nothing published), the ROS 2
/// node's name (the statuses' hardware id), the first cycle's time (ns).
pub(crate) struct TreeWire<'a> {
    pub(crate) publishers: Option<&'a Publishers>,
    pub(crate) node: String,
    pub(crate) t0_ns: u64,
}

/// The tree thread's body: the task's leaves built here (they never leave it), a tick every
/// 10 ms of the cycles' clock on the latest [`TreeInput`], each output handed back with the
/// phases' statuses; the tree's status, reason and phases at the end. The tree's description is
/// published first (latched), then after each tick the nodes whose status changed
/// ([`TreeWatch`]): off the control thread.
pub(crate) fn tree(
    sh: &Shared,
    spec: TreeSpec,
    world_from_ee: Se3,
    k0: f64,
    mut tin_r: triple_buffer::Output<Option<TreeInput>>,
    (mut tout_w, mut view_w): (
        triple_buffer::Input<Option<Handoff>>,
        triple_buffer::Input<TreeView>,
    ),
    wire: TreeWire<'_>,
) -> Result<(Status, Option<String>, [Status; MAX_PHASES]), Ros2Error> {
    let mut watch = TreeWatch::new(&spec, &wire.node, wire.t0_ns);
    if let Some(p) = wire.publishers
        && let Err(e) = p.publish_description(description(&spec, &wire.node))
    {
        eprintln!("warning: {e}");
    }
    let mut runner = TaskRunner::new(spec, world_from_ee, k0)?;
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
            if let Some(p) = wire.publishers
                && let Some(a) = watch.changes(&runner.spec, &runner.state, input.now_ns)
            {
                // A failed publication is not the tree's failure; the status topic still tells.
                let _ = p.publish_tree(a);
            }
            let phases = phase_statuses(&runner);
            {
                let (state, bb) = view_w.input_buffer_mut();
                for (d, s) in state.nodes.iter_mut().zip(&runner.state.nodes) {
                    d.status = s.status;
                }
                for k in 0..runner.bb.len() {
                    let k = mocaman_tree::KeyId(k as u16);
                    if let Some(v) = runner.bb.get(k) {
                        bb.set(k, v);
                    }
                }
            }
            view_w.publish();
            tout_w.write(Some((out, phases)));
            next_ns = Some((input.now_ns / TREE_PERIOD_NS + 1) * TREE_PERIOD_NS);
            if out.status != Status::Running {
                return Ok((out.status, runner.reason.clone(), phases));
            }
        }
        std::thread::sleep(Duration::from_micros(500));
    }
}

/// The recorder thread's body: the ticks and the properties' first violations from their rings
/// into the bag, in time order, until the run is done; the bag's folder (`None` without a
/// recording).
///
/// The control thread pushes a cycle's violations before that cycle's tick, so popping the ticks
/// first and the violations after gets every violation older than the ticks popped; a violation
/// newer than the last of them waits for the next ticks (or the end).
pub(crate) fn recorder(
    sh: &Shared,
    recorder: Option<Recorder>,
    spec: &TreeSpec,
    mut ticks_r: rtrb::Consumer<Tick>,
    mut violations_r: rtrb::Consumer<(u64, String)>,
) -> Result<Option<PathBuf>, Ros2Error> {
    let Some(mut rec) = recorder else {
        return Ok(None);
    };
    let mut batch: Vec<Tick> = Vec::with_capacity(1024);
    let mut pending: std::collections::VecDeque<(u64, String)> = Default::default();
    loop {
        let finished = sh.done.load(Ordering::Acquire);
        batch.clear();
        while let Ok(t) = ticks_r.pop() {
            batch.push(t);
        }
        while let Ok(v) = violations_r.pop() {
            pending.push_back(v);
        }
        for t in &batch {
            while pending.front().is_some_and(|(ns, _)| *ns <= t.now_ns) {
                if let Some((ns, line)) = pending.pop_front() {
                    rec.property_violation(ns, &line)?;
                }
            }
            let mode = format!("{:?}", t.verdict.mode);
            rec.record(t, &mode, node_name(spec, t.active_leaf))?;
        }
        if finished {
            while let Some((ns, line)) = pending.pop_front() {
                rec.property_violation(ns, &line)?;
            }
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(Some(rec.finish()?))
}

/// The diagnostics thread's body until the run is done: each health snapshot from the control
/// loop published on the diagnostics topic as it arrives (one per second of the robot's clock),
/// with the QoS mismatches the watchdog found; while the control loop is silent (cycles began
/// and none completed for 1 s of wall time), the last snapshot again every second, its control
/// loop's status `ERROR` ("no control cycle for ... s"), so that the silence shows in the tools.
pub(crate) fn diagnostics(
    sh: &Shared,
    publishers: &Publishers,
    cx: &HealthContext,
    spec: &TreeSpec,
    mismatches: &Mutex<Vec<String>>,
    t_wall0: Instant,
    mut health_r: rtrb::Consumer<Health>,
) {
    let mut prev: Option<Health> = None;
    let mut last_publish = Instant::now();
    let publish = |h: &Health, prev: Option<&Health>, silent_s: Option<f64>| {
        let m = mismatches.lock().map(|m| m.clone()).unwrap_or_default();
        let stops = sh.watchdog_stops.load(Ordering::Relaxed);
        let leaf = node_name(spec, h.active_leaf);
        let _ = publishers.publish_health(health_array(h, prev, cx, &m, stops, silent_s, leaf));
    };
    while !sh.done.load(Ordering::Acquire) {
        while let Ok(h) = health_r.pop() {
            publish(&h, prev.as_ref(), None);
            prev = Some(h);
            last_publish = Instant::now();
        }
        let now = t_wall0.elapsed().as_nanos() as u64;
        let silent_ns = now.saturating_sub(sh.heartbeat_ns.load(Ordering::Acquire));
        if sh.cycling.load(Ordering::Acquire)
            && silent_ns > 1_000_000_000
            && last_publish.elapsed() >= Duration::from_secs(1)
            && let Some(h) = prev
        {
            publish(&h, Some(&h), Some(silent_ns as f64 * 1e-9));
            last_publish = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}
