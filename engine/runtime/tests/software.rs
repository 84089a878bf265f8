//! The robot's software without a world, as the ROS 2 backend drives it: stale joint data stops
//! motion (a zero base twist at once), and the one-shot hand-offs (gestures, tare requests) are
//! delivered once per new sequence number.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_control::{FallbackReason, StepStatus};
use mocaman_human::Gesture;
use mocaman_runtime::RunOptions;
use mocaman_runtime::monitor::PropertyMonitor;
use mocaman_runtime::read_robot;
use mocaman_runtime::software::{
    ControlLoop, Measurements, SoftwareOptions, TaskRunner, load_task,
};
use mocaman_safety::{FaultKind, Mode, MotionPermission};
use mocaman_tree::Status;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

const Q0: [f64; 10] = [0.0, 0.0, 0.0, 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// The shipped MOCA's control loop, and co_carry's tree, at rest at `Q0`.
fn software() -> (ControlLoop, TaskRunner) {
    let (cfg, model, settings) = read_robot(&RunOptions::moca(root())).unwrap();
    let mut c = ControlLoop::new(model, &cfg, settings, &Q0, SoftwareOptions::default()).unwrap();
    let spec = load_task(&root().join("tasks/co_carry.ron")).unwrap();
    let ee = c.world_from_ee(&Q0);
    let tree = TaskRunner::new(spec, ee, c.initial_stiffness_z_n_per_m()).unwrap();
    (c, tree)
}

fn at(now_ns: u64, joints_stamp_ns: u64) -> Measurements {
    Measurements {
        now_ns,
        q: Q0,
        qd: [0.0; 10],
        joints_stamp_ns,
        ft_raw: [0.0, 0.0, 4.6, 0.48, 0.0, 0.0],
        ft_stamp_ns: now_ns,
        switch_closed: false,
        wrist: None,
        gesture: None,
        hand_closure: 0.0,
    }
}

#[test]
fn stale_joint_states_stop_the_base_at_once_and_fault() {
    let (mut c, mut tree) = software();
    let mut out = tree.out;
    // Fresh data for 1 s: the supervisor becomes ready; the tree waits for the call.
    let ms = 1_000_000u64;
    for k in 0..1000u64 {
        let m = at(k * ms, k * ms);
        let s = c.sense(&m, &out);
        if k % 10 == 0 {
            out = tree.tick(&s.tree_input);
        }
        let a = c.act(&m, &s, &out);
        assert!(
            !matches!(a.command.status, StepStatus::Fallback(_)),
            "{k} ms: {:?}",
            a.command.status
        );
    }
    assert_eq!(out.status, Status::Running);
    assert_eq!(c.supervisor().mode, Mode::Autonomous);
    // The joint states stop arriving: the stamp stays at 999 ms while the clock runs on.
    let mut stopped_at = None;
    for k in 1000..1100u64 {
        let m = at(k * ms, 999 * ms);
        let s = c.sense(&m, &out);
        let a = c.act(&m, &s, &out);
        if s.verdict.motion == MotionPermission::Stop {
            assert_eq!(a.command.base_twist, [0.0; 3]);
            assert_eq!(
                a.command.status,
                StepStatus::Fallback(FallbackReason::Stopped)
            );
            stopped_at.get_or_insert(k);
        }
    }
    let k = stopped_at.expect("stale joint states never stopped the robot");
    let timeout_ms = c.params.joint_timeout_ns / ms;
    assert!(
        k <= 999 + timeout_ms + 1,
        "stopped at {k} ms, the watchdog is {timeout_ms} ms"
    );
    assert_eq!(c.supervisor().mode, Mode::Fault(FaultKind::JointStateStale));
}

#[test]
fn a_held_gesture_is_one_event_and_after_a_rest_the_next_one_is_new() {
    // The armband streams the recognised pose at 10 Hz: a fist held for 0.5 s is five samples,
    // one gesture for the tree; `rest` is no event; the next fist is a new one.
    let (mut c, tree) = software();
    let out = tree.out;
    let mut seqs = Vec::new();
    let samples = [
        Gesture::DoubleTap,
        Gesture::DoubleTap,
        Gesture::DoubleTap,
        Gesture::DoubleTap,
        Gesture::DoubleTap,
        Gesture::Rest,
        Gesture::Rest,
        Gesture::DoubleTap,
    ];
    for (k, g) in samples.iter().enumerate() {
        // A sample every 100 ms, cycles without one in between.
        for ms in 0..100u64 {
            let now = (k as u64 * 100 + ms) * 1_000_000;
            let mut m = at(now, now);
            m.gesture = (ms == 0).then_some(*g);
            let s = c.sense(&m, &out);
            if ms == 0 {
                seqs.push((s.tree_input.gesture_seq, s.gesture_event));
            } else {
                assert_eq!(s.gesture_event, None);
            }
        }
    }
    let events: Vec<_> = seqs.iter().filter_map(|(_, e)| *e).collect();
    assert_eq!(events, [Gesture::DoubleTap, Gesture::DoubleTap], "{seqs:?}");
    assert_eq!(seqs[4].0, seqs[0].0, "a held gesture repeats no event");
    assert_eq!(seqs[7].0, seqs[0].0.wrapping_add(1), "{seqs:?}");
}

#[test]
fn a_tick_without_a_wrist_measurement_records_and_the_bag_closes() {
    // On the robot the wrist may not be tracked: the tick carries NaN, and the recorder must
    // write it (as NaN) rather than hang converting it to a quaternion.
    let (mut c, tree) = software();
    let out = tree.out;
    let m = at(0, 0);
    let s = c.sense(&m, &out);
    let a = c.act(&m, &s, &out);
    let t = mocaman_runtime::Tick::from_software(&m, &s, &a, &c.params);
    assert!(t.world_from_wrist.trans.x.is_nan());
    let dir = std::env::temp_dir().join(format!("mocaman-nan-wrist-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut rec = mocaman_runtime::record::Recorder::create(&dir).unwrap();
    rec.record(&t, "Autonomous", "").unwrap();
    let bag = rec.finish().unwrap();
    assert!(bag.join("metadata.yaml").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_fault_is_reset_once_per_new_reset_sequence_number() {
    // An operator's reset crosses to the control loop as a sequence number, as a tare does: the
    // supervisor is asked for `ResetFault` in the one cycle that sees a new value.
    let (mut c, tree) = software();
    let mut out = tree.out;
    let ms = 1_000_000u64;
    for k in 0..20u64 {
        let m = at(k * ms, k * ms);
        c.sense(&m, &out);
    }
    // Stale joints: a fault that stays.
    for k in 20..40u64 {
        let m = at(k * ms, 19 * ms);
        c.sense(&m, &out);
    }
    assert_eq!(c.supervisor().mode, Mode::Fault(FaultKind::JointStateStale));
    // Fresh again: still faulted until a reset is asked for.
    let m = at(40 * ms, 40 * ms);
    c.sense(&m, &out);
    assert_eq!(c.supervisor().mode, Mode::Fault(FaultKind::JointStateStale));
    out.reset_seq = out.reset_seq.wrapping_add(1);
    let s = c.sense(&at(41 * ms, 41 * ms), &out);
    assert_eq!(s.verdict.event, Some(mocaman_safety::Event::FaultReset));
    assert_eq!(c.supervisor().mode, Mode::Hold);
    // The same value again asks for nothing: a later fault stays.
    for k in 42..60u64 {
        c.sense(&at(k * ms, 41 * ms), &out);
    }
    let s = c.sense(&at(60 * ms, 60 * ms), &out);
    assert_eq!(s.verdict.event, None);
    assert_eq!(c.supervisor().mode, Mode::Fault(FaultKind::JointStateStale));
}

#[test]
fn a_cancelled_tree_halts_every_node_and_is_not_ticked_again() {
    let (mut c, mut tree) = software();
    let mut out = tree.out;
    let ms = 1_000_000u64;
    let mut input = None;
    for k in 0..500u64 {
        let m = at(k * ms, k * ms);
        let s = c.sense(&m, &out);
        if k % 10 == 0 {
            out = tree.tick(&s.tree_input);
        }
        input = Some(s.tree_input);
    }
    assert_eq!(out.status, Status::Running);
    assert!(
        tree.active_leaf().is_some(),
        "a leaf runs (the call's wait)"
    );
    let input = input.unwrap();
    let cancelled = tree.cancel(&input);
    assert_eq!(cancelled.status, Status::Idle);
    assert_eq!((cancelled.active_leaf, cancelled.phase), (None, None));
    assert_eq!(tree.reason.as_deref(), Some("cancelled"));
    assert!(
        tree.state.nodes.iter().all(|n| n.status == Status::Idle),
        "every node halted: {:?}",
        tree.state
            .nodes
            .iter()
            .map(|n| n.status)
            .collect::<Vec<_>>()
    );
    // Later ticks do not restart it.
    let mut later = input;
    later.now_ns += 10 * ms;
    assert_eq!(tree.tick(&later).status, Status::Idle);
    assert!(tree.state.nodes.iter().all(|n| n.status == Status::Idle));
}

#[test]
fn a_backend_topic_is_recorded_in_every_file_and_listed() {
    use mocaman_runtime::record::{ExtraTopic, Recorder, SPLIT_NS};
    let (mut c, tree) = software();
    let out = tree.out;
    let m = at(0, 0);
    let s = c.sense(&m, &out);
    let a = c.act(&m, &s, &out);
    let mut t = mocaman_runtime::Tick::from_software(&m, &s, &a, &c.params);
    let dir = std::env::temp_dir().join(format!("mocaman-extra-topic-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut rec = Recorder::create(&dir).unwrap();
    let topic = rec
        .add_topic(ExtraTopic {
            name: "/softhand/closure".into(),
            ty: "std_msgs/msg/Float64".into(),
            schema: "float64 data\n".into(),
        })
        .unwrap();
    let msg = mocaman_runtime::msgs::cdr(&mocaman_runtime::msgs::Float64Msg { data: 0.5 }).unwrap();
    for k in 0..3u64 {
        t.now_ns = k * SPLIT_NS;
        rec.record(&t, "Autonomous", "").unwrap();
        rec.put_cdr(topic, t.now_ns, k as u32 + 7, &msg).unwrap();
    }
    let bag = rec.finish().unwrap();
    let meta = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
    assert!(
        meta.contains("name: /softhand/closure\n        type: std_msgs/msg/Float64\n        serialization_format: cdr\n        offered_qos_profiles: ''\n      message_count: 3"),
        "{meta}"
    );
    // Each of the three files has the channel and its message, with the sequence given.
    for k in 0..3u64 {
        let bytes = std::fs::read(bag.join(format!(
            "{}_{k}.mcap",
            bag.file_name().unwrap().to_string_lossy()
        )))
        .unwrap();
        let found: Vec<(String, u32, Vec<u8>)> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .filter(|m| m.channel.topic == "/softhand/closure")
            .map(|m| (m.channel.topic.clone(), m.sequence, m.data.to_vec()))
            .collect();
        assert_eq!(
            found,
            vec![("/softhand/closure".to_string(), k as u32 + 7, msg.clone())]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// On ROS 2 the base's pose comes with the odometry, at 100 Hz, and is held between samples, while
/// its twist is the measured one. The EE speed the properties read is `J(q) qd`: 0.3 m/s at every
/// cycle, for a base driving at 0.3 m/s with the arm still. It was a difference of successive
/// poses, which read each step of the held pose as a burst of 3 m/s; in CI's MuJoCo run it made
/// co_carry's `gentle_carry` (the EE below 1 m/s) fire.
#[test]
fn the_ee_speed_is_the_measured_rates_whatever_rate_the_base_pose_arrives_at() {
    let src = std::fs::read_to_string(root().join("tasks/co_carry.ron")).unwrap();
    let at_props = src.find("properties: [").unwrap() + "properties: [".len();
    let added = r#"
        Property(name: "below_half", doc: "the EE below 0.5 m/s", check: Never(EeSpeed(above_m_per_s: 0.5))),
        Property(name: "below_quarter", doc: "the EE below 0.25 m/s", check: Never(EeSpeed(above_m_per_s: 0.25))),
"#;
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("co_carry_ee_speed.ron");
    std::fs::write(
        &path,
        format!("{}{added}{}", &src[..at_props], &src[at_props..]),
    )
    .unwrap();
    let (mut c, _) = software();
    let spec = load_task(&path).unwrap();
    let ee = c.world_from_ee(&Q0);
    let mut tree = TaskRunner::new(spec, ee, c.initial_stiffness_z_n_per_m()).unwrap();
    let mut monitor = PropertyMonitor::new(mocaman_props::properties_of(&tree.spec).unwrap());
    let (ms, v_m_per_s) = (1_000_000u64, 0.3);
    for k in 0..2000u64 {
        let mut m = at(k * ms, k * ms);
        // The odometry's pose, sampled every 10 ms and held; its twist, every cycle.
        m.q[0] = v_m_per_s * ((k / 10 * 10) as f64 * 1e-3);
        m.qd[0] = v_m_per_s;
        let s = c.sense(&m, &tree.out);
        assert!(
            (s.ee_speed_m_per_s - v_m_per_s).abs() < 1e-9,
            "{k} ms: the EE's speed {} m/s",
            s.ee_speed_m_per_s
        );
        if k % 10 == 0 {
            tree.tick(&s.tree_input);
        }
        monitor.observe(
            &c.params,
            &tree.spec,
            &tree.state,
            &tree.bb,
            &m,
            &s,
            &tree.out,
            false,
        );
    }
    let violated: Vec<String> = monitor.violations().into_iter().map(|v| v.name).collect();
    assert_eq!(violated, vec!["below_quarter".to_string()]);
}
