//! The robot's software without a world, as the ROS 2 backend drives it: stale joint data stops
//! motion (a zero base twist at once), and the one-shot hand-offs (gestures, tare requests) are
//! delivered once per new sequence number.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_control::{FallbackReason, StepStatus};
use mocaman_human::Gesture;
use mocaman_runtime::RunOptions;
use mocaman_runtime::sim_run::read_robot;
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
