//! The control loop (the caller's thread): the start-up (nothing commanded until every command
//! topic has a subscriber and every input is fresh), then every cycle: the [`Measurements`] from
//! the latest samples, [`ControlLoop::sense`], the [`TreeInput`] to the tree, [`ControlLoop::act`]
//! with the tree's latest [`TreeOutput`], the commands published, the status at 10 Hz and a tick
//! to the recorder every 10 ms; and the way out, the torque released within its rate limit
//! ([`release_step`]).
//!
//! [`TreeInput`]: mocaman_runtime::software::TreeInput
//! [`TreeOutput`]: mocaman_runtime::software::TreeOutput

use super::clock::{Metronome, PERIOD_NS, TREE_PERIOD_NS, Waiter, Wake, wall_ns};
use super::report::{Ended, Histogram, Report, status_line};
use super::threads::{self, Handoff, MAX_PHASES, Shared, node_name, realtime};
use crate::config::Ros2Config;
use crate::diagnostics::{Health, HealthWindow, Publishers, Totals};
use crate::error::Ros2Error;
use crate::inputs::Counters;
use crate::link::{Discovery, INPUT_ROLES, Latest, Link};
use mocaman_robot::Se3;
use mocaman_runtime::record::Recorder;
use mocaman_runtime::software::{
    ControlLoop, Measurements, SoftwareOptions, TreeInput, TreeOutput,
};
use mocaman_runtime::track::RunTracker;
use mocaman_runtime::{RunSummary, Tick};
use mocaman_safety::Mode;
use mocaman_tree::{Status, TreeSpec};
use std::sync::Mutex;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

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

/// What the control thread takes over from [`super::run`].
pub(crate) struct ControlParts<'a> {
    /// Keep the preset's K_z (`BackendOptions::no_stiffness_raise`).
    pub(crate) no_stiffness_raise: bool,
    /// End after this much of the robot's time (s).
    pub(crate) max_duration_s: Option<f64>,
    pub(crate) robot_cfg: &'a mocaman_robot::RobotConfig,
    pub(crate) model: mocaman_robot::Model,
    pub(crate) settings: mocaman_control::ControllerConfig,
    pub(crate) spec: TreeSpec,
    pub(crate) tin_w: triple_buffer::Input<Option<TreeInput>>,
    pub(crate) tin_r: triple_buffer::Output<Option<TreeInput>>,
    pub(crate) tout_w: triple_buffer::Input<Option<Handoff>>,
    pub(crate) tout_r: triple_buffer::Output<Option<Handoff>>,
    pub(crate) view_w: triple_buffer::Input<threads::TreeView>,
    pub(crate) view_r: triple_buffer::Output<threads::TreeView>,
    pub(crate) ticks_w: rtrb::Producer<Tick>,
    pub(crate) ticks_r: rtrb::Consumer<Tick>,
    /// A property's first violation (the bag's time in ns since the start, its text), to the
    /// recorder's `/mocaman/properties`.
    pub(crate) violations_w: rtrb::Producer<(u64, String)>,
    pub(crate) violations_r: rtrb::Consumer<(u64, String)>,
    pub(crate) recorder: Option<Recorder>,
    /// The health snapshots, one per second of the robot's clock, to the diagnostics thread.
    pub(crate) health_w: rtrb::Producer<Health>,
    /// The tree's diagnostics publishers (`None`: not published).
    pub(crate) tree_publishers: Option<&'a Publishers>,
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

/// The start-up: wait (cycle by cycle, commanding nothing) until every command topic has a
/// matched reader (a driver that started first then gets the first command) and every input has
/// delivered fresh data; the first cycle's measurements and how long it took (s).
fn startup(
    cfg: &Ros2Config,
    link: &mut Link,
    waiter: &mut Waiter,
    discovery: &Mutex<Discovery>,
    sh: &Shared,
) -> Result<(Measurements, f64), Ros2Error> {
    let startup = Instant::now();
    let first = loop {
        if sh.stop.load(Ordering::Acquire) {
            return Err(Ros2Error::InterruptedAtStartup);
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
            return Err(Ros2Error::Startup {
                why: why.join("; "),
                timeout_s: cfg.control.startup_timeout_s,
                rejected: format!("{:?}", link.counters.topics),
            });
        }
    };
    Ok((first, startup.elapsed().as_secs_f64()))
}

/// The way out: a zero twist at once and the arm's torque (`last_cmd`: torque, twist, hand)
/// ramped to zero within `torque_rate_max_nm_per_s`, one step per 1 ms (the robot compensates
/// gravity), never a step; the hand as it is; then zero commands and the final status (the
/// supervisor's `mode`, the tree's status) a few times, so that reliable readers have them.
fn way_out(
    link: &Link,
    report: &mut Report,
    last_cmd: ([f64; 7], [f64; 3], f64),
    torque_rate_max_nm_per_s: f64,
    mode: &Mode,
    tree_status: Status,
) {
    // Leave the robot commanded to stop: zero twist at once; the arm's torque ramped to zero
    // within the torque-rate limit, one step per 1 ms (the robot compensates gravity), never a
    // step; the hand as it is.
    let (mut tau, _, h) = last_cmd;
    let step_nm = torque_rate_max_nm_per_s * PERIOD_NS as f64 * 1e-9;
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
        publish(link, report, &tau, &[0.0; 3], h);
        release_cycles += 1;
    }
    report.release = (release_cycles, largest_nm, step_nm);
    // Then zero and the final status, a few times, so that reliable readers have them.
    let final_status = status_line(mode, "", tree_status);
    for _ in 0..5 {
        publish(link, report, &[0.0; 7], &[0.0; 3], h);
        let _ = link.publish_status(&final_status);
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The control thread: the start-up, the cycles until the tree completes, Ctrl-C or the
/// duration, the way out; the tree's and the recorder's threads are spawned on `scope` and
/// joined here.
#[allow(clippy::too_many_arguments)] // the control thread's parts, each borrowed differently
pub(crate) fn control<'scope>(
    cfg: &Ros2Config,
    link: &mut Link,
    mut waiter: Waiter,
    discovery: &Mutex<Discovery>,
    sh: &'scope Shared,
    t_wall0: Instant,
    parts: ControlParts<'scope>,
    scope: &'scope std::thread::Scope<'scope, '_>,
) -> Result<Report, Ros2Error> {
    let ControlParts {
        no_stiffness_raise,
        max_duration_s,
        robot_cfg,
        model,
        settings,
        spec,
        mut tin_w,
        tin_r,
        tout_w,
        mut tout_r,
        view_w,
        mut view_r,
        mut ticks_w,
        ticks_r,
        mut violations_w,
        violations_r,
        recorder,
        mut health_w,
        tree_publishers,
    } = parts;
    let mut last_now: Option<u64> = None;
    let scheduling = realtime(cfg.control.realtime_priority);
    if scheduling.contains("refused") {
        eprintln!("warning: control thread: {scheduling}");
    }
    let (first, startup_s) = startup(cfg, link, &mut waiter, discovery, sh)?;
    let soft = SoftwareOptions { no_stiffness_raise };
    let mut control = ControlLoop::new(model, robot_cfg, settings, &first.q, soft)?;
    // One clock policy: the supervisor's watchdogs and skew are the link's.
    control.params =
        mocaman_safety::SupervisorParams::new(&cfg.supervisor()).map_err(Ros2Error::Staleness)?;
    let world_from_ee = control.world_from_ee(&first.q);
    let k0 = control.initial_stiffness_z_n_per_m();
    let task_name = spec.name.clone();
    let tree_spec = spec.clone();
    // The tree's thread: its leaves are built there and never leave it.
    let wire = threads::TreeWire {
        publishers: tree_publishers,
        node: cfg.node_name.clone(),
        t0_ns: first.now_ns,
    };
    let tree = scope.spawn(move || {
        threads::tree(
            sh,
            tree_spec,
            world_from_ee,
            k0,
            tin_r,
            (tout_w, view_w),
            wire,
        )
    });
    // The recorder's thread.
    let rec_spec = spec.clone();
    let recorder_thread =
        scope.spawn(move || threads::recorder(sh, recorder, &rec_spec, ticks_r, violations_r));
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
    let mut monitor = mocaman_runtime::monitor::PropertyMonitor::new(
        mocaman_props::properties_of(&spec).map_err(mocaman_runtime::RunError::Task)?,
    );
    // The violations' times in the run's time, as everywhere in the summary.
    monitor.set_origin(t0_ns);
    let root = &spec.nodes[0].children;
    let phase_name = |i: usize| root.get(i).map(|c| spec.node(*c).name.clone());
    let mut phases = [Status::Idle; MAX_PHASES];
    let mut m = first;
    let mut hand = 0.0f64;
    let mut next_record_ns = t0_ns;
    let mut next_status_ns = t0_ns;
    let mut health = HealthWindow::new(t0_ns);
    let mut last_cmd: ([f64; 7], [f64; 3], f64);
    let mut end_out;
    let max_ns = max_duration_s.map(|s| (s * 1e9) as u64);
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
        // The task's properties over this cycle and the tree's latest tick (as in the simulator);
        // a property marked `on_violation: hold` holds the robot from the next cycle.
        {
            let (state, bb) = view_r.read();
            if monitor.observe(
                &control.params,
                &spec,
                state,
                bb,
                &m,
                &sensed,
                &out,
                out.status != Status::Running,
            ) {
                control.property_hold = true;
            }
        }
        // A property violated for the first time in this cycle: its line to the recorder, as the
        // simulator writes it (`mocaman run`). `first_violated_at` allocates nothing unless one
        // was, which happens at most once per property in a run.
        for v in monitor.first_violated_at(m.now_ns) {
            let line = format!("{} at {:.3} s: {}", v.name, v.first_s, v.message);
            if violations_w
                .push((m.now_ns.saturating_sub(t0_ns), line))
                .is_err()
            {
                report.recording_dropped += 1;
            }
        }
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
        let compute_ns = start.elapsed().as_nanos() as u64;
        report.cycle_time.add(compute_ns);
        report.cycles += 1;
        health.cycle(compute_ns);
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
        if health.due(m.now_ns) {
            // Once a second: the counters copied into a plain snapshot (no allocation).
            let (l, s) = (&link.latest, &cfg.staleness);
            let totals = Totals {
                cycles: report.cycles,
                missed_cycles: waiter.metronome.missed,
                publish_errors: report.publish_errors,
                recording_dropped: report.recording_dropped,
                conflicts: link.conflicts.len() as u32,
            };
            let h = health.snapshot(
                m.now_ns,
                totals,
                &link.counters,
                &INPUT_ROLES,
                [
                    (l.arm.map(|a| a.stamp_ns), s.joint_states_s),
                    (l.base.map(|b| b.stamp_ns), s.odometry_s),
                    (l.wrench.map(|w| w.0), s.wrench_s),
                    (None, 0.0),
                    (None, 0.0),
                    (l.human_pose.map(|p| p.0), s.human_pose_s),
                ],
                (sensed.verdict.mode, out.status, out.active_leaf),
            );
            if health_w.push(h).is_err() {
                health.dropped();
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
    way_out(
        link,
        &mut report,
        last_cmd,
        robot_cfg.arm_limits.torque_rate_max_nm_per_s,
        &control.supervisor().mode,
        end_out.status,
    );
    sh.done.store(true, Ordering::Release);
    let (status, reason, last_phases) = tree.join().map_err(|_| Ros2Error::Panicked("tree"))??;
    report.recording = recorder_thread
        .join()
        .map_err(|_| Ros2Error::Panicked("recorder"))??;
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
    summary.properties = monitor
        .set()
        .defs()
        .iter()
        .map(|d| d.name.clone())
        .collect();
    summary.property_violations = monitor.violations();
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
}
