//! The tree and the backend as ROS 2 diagnostics (`mocaman_ros2::diagnostics`): a status change
//! gives exactly one DiagnosticArray naming the changed nodes only; a tick without a change gives
//! none (and allocates nothing); the description lists every node; the health statuses name
//! their fields and raise their levels.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use mocaman_ros2::diagnostics::{
    ERROR, Health, HealthContext, HealthWindow, InputHealth, OK, Totals, TreeWatch, WARN,
    description, health_array, node_paths,
};
use mocaman_ros2::link::INPUT_ROLES;
use mocaman_ros2::{Counters, Reject};
use mocaman_runtime::msgs::DiagnosticArray;
use mocaman_runtime::software::load_task;
use mocaman_safety::{FaultKind, Mode, Priority};
use mocaman_testkit::{CountingAllocator, allocations_during};
use mocaman_tree::{NodeId, Reason, Status, TreeSpec, TreeState};
use std::path::Path;

#[global_allocator]
static A: CountingAllocator = CountingAllocator;

fn co_carry() -> TreeSpec {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/co_carry.ron");
    load_task(&root).expect("co_carry loads")
}

fn id(spec: &TreeSpec, path: &str) -> usize {
    node_paths(spec)
        .iter()
        .position(|p| p == path)
        .unwrap_or_else(|| panic!("no node {path}"))
}

fn value<'a>(a: &'a DiagnosticArray, status: usize, key: &str) -> Option<&'a str> {
    a.status[status]
        .values
        .iter()
        .find(|kv| kv.key == key)
        .map(|kv| kv.value.as_str())
}

#[test]
fn a_status_change_gives_one_array_with_the_changed_nodes_only() {
    let spec = co_carry();
    let mut state = TreeState::new(&spec);
    let t0 = 1_000_000_000;
    let mut watch = TreeWatch::new(&spec, "mocaman", t0);
    // Nothing ran yet: every node is idle, as the watch starts.
    assert!(watch.changes(&spec, &state, t0).is_none());
    // The first tick: the root, the call's timeout and its wait run.
    let (root, call, wait) = (
        id(&spec, "co_carry"),
        id(&spec, "co_carry/call"),
        id(&spec, "co_carry/call/wait_call"),
    );
    for n in [root, call, wait] {
        state.nodes[n].status = Status::Running;
    }
    let a = watch
        .changes(&spec, &state, t0 + 10_000_000)
        .expect("three nodes started");
    let names: Vec<&str> = a.status.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        ["co_carry", "co_carry/call", "co_carry/call/wait_call"]
    );
    for s in &a.status {
        assert_eq!((s.level, s.message.as_str()), (OK, "RUNNING"));
        assert_eq!(s.hardware_id, "mocaman");
    }
    assert_eq!(
        (a.header.stamp.sec, a.header.stamp.nanosec),
        (1, 10_000_000)
    );
    assert_eq!(value(&a, 0, "kind"), Some("Sequence"));
    assert_eq!(value(&a, 2, "kind"), Some("WaitGesture"));
    assert_eq!(value(&a, 2, "t_s"), Some("0.010"));
    // A tick with no change: nothing, and nothing allocated.
    let mut none = true;
    let n = allocations_during(|| {
        none = watch.changes(&spec, &state, t0 + 20_000_000).is_none();
    });
    assert!(none, "a tick without a change publishes nothing");
    assert_eq!(n, 0, "a tick without a change allocates");
    // The wait fails (its reason), its timeout with it: exactly those two.
    state.nodes[wait].status = Status::Failure;
    state.nodes[wait].reason = Some(Reason {
        node: NodeId(wait as u16),
        text: "no gesture",
    });
    state.nodes[call].status = Status::Failure;
    state.nodes[call].reason = state.nodes[wait].reason;
    let a = watch
        .changes(&spec, &state, t0 + 30_000_000)
        .expect("two nodes failed");
    let names: Vec<&str> = a.status.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["co_carry/call", "co_carry/call/wait_call"]);
    assert_eq!(
        (a.status[1].level, a.status[1].message.as_str()),
        (ERROR, "FAILURE")
    );
    assert_eq!(value(&a, 1, "reason"), Some("no gesture"));
    assert_eq!(value(&a, 0, "reason_node"), Some("co_carry/call/wait_call"));
    // Idle again (halted): OK, IDLE.
    state.nodes[wait].status = Status::Idle;
    let a = watch.changes(&spec, &state, t0 + 40_000_000).expect("one");
    assert_eq!(a.status.len(), 1);
    assert_eq!(
        (a.status[0].level, a.status[0].message.as_str()),
        (OK, "IDLE")
    );
}

#[test]
fn the_paths_are_unique_and_the_description_lists_every_node() {
    let spec = co_carry();
    let paths = node_paths(&spec);
    let mut sorted = paths.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), spec.nodes.len(), "{paths:?}");
    let d: serde_json::Value = serde_json::from_str(&description(&spec, "mocaman")).unwrap();
    assert_eq!(d["tree"], "co_carry");
    let nodes = d["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), spec.nodes.len());
    let phases: Vec<&str> = nodes[0]["children"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            nodes[c.as_u64().unwrap() as usize]["name"]
                .as_str()
                .unwrap()
        })
        .collect();
    assert_eq!(
        phases,
        [
            "call", "approach", "clamp", "reach", "lift", "carry", "unclamp"
        ]
    );
    let grasp = &nodes[id(&spec, "co_carry/reach/grasp_phase/grasp")];
    assert_eq!(grasp["kind"], "Grasp");
    assert!(
        grasp["detail"]
            .as_str()
            .unwrap()
            .contains("stiffness_z_n_per_m"),
        "{grasp}"
    );
    assert!(
        grasp["location"]
            .as_str()
            .unwrap()
            .contains("co_carry.ron:")
    );
}

fn health(mode: Mode) -> Health {
    let mut c = Counters::default();
    c.count::<()>("wrench", &Ok(()));
    c.count::<()>("wrench", &Err(Reject::NonFinite));
    c.count::<()>("wrench", &Err(Reject::NonFinite));
    let mut inputs = [InputHealth::default(); 6];
    inputs[2] = InputHealth::counted(&c, "wrench");
    inputs[2].age_ns = Some(20_000_000);
    inputs[2].stale = true;
    Health {
        now_ns: 2_000_000_000,
        t_s: 1.0,
        cycles: 1000,
        window_cycles: 1000,
        window_cycle_time_sum_ns: 100_000_000,
        window_cycle_time_max_ns: 400_000,
        missed_cycles: 0,
        publish_errors: 0,
        recording_dropped: 0,
        health_dropped: 0,
        inputs,
        conflicts: 0,
        mode,
        tree: Status::Running,
        active_leaf: None,
    }
}

fn cx() -> HealthContext {
    HealthContext {
        node: "mocaman".into(),
        roles: mocaman_ros2::link::INPUT_ROLES,
        topics: std::array::from_fn(|i| format!("/in{i}")),
        trigger: "JointStates".into(),
        scheduling: "normal".into(),
        period_ns: 1_000_000,
    }
}

#[test]
fn the_health_names_its_fields_and_raises_its_levels() {
    let h = health(Mode::Conjoined(Priority::Arm));
    let a = health_array(&h, None, &cx(), &[], 0, None, "follow_reach");
    let names: Vec<&str> = a.status.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "mocaman: control loop",
            "mocaman: input /in0",
            "mocaman: input /in1",
            "mocaman: input /in2",
            "mocaman: input /in3",
            "mocaman: input /in4",
            "mocaman: input /in5",
            "mocaman: supervisor",
            "mocaman: task",
            "mocaman: dds",
        ]
    );
    assert_eq!(a.status[0].level, OK);
    assert_eq!(value(&a, 0, "cycle time mean (us)"), Some("100.0"));
    assert_eq!(value(&a, 0, "cycle time max (us)"), Some("400.0"));
    assert_eq!(value(&a, 0, "missed cycles"), Some("0"));
    assert_eq!(value(&a, 3, "rejected NonFinite"), Some("2"));
    assert_eq!(value(&a, 3, "accepted"), Some("1"));
    assert_eq!(value(&a, 3, "age (ms)"), Some("20.0"));
    assert_eq!(
        (a.status[3].level, value(&a, 3, "stale")),
        (WARN, Some("true"))
    );
    assert_eq!(value(&a, 7, "mode"), Some("Conjoined(Arm)"));
    assert_eq!(value(&a, 7, "fault"), Some("-"));
    assert_eq!(value(&a, 7, "stale inputs"), Some("/in2"));
    assert_eq!(value(&a, 8, "node"), Some("follow_reach"));
    assert_eq!(a.status[9].level, OK);
    // Rejections since the last snapshot warn, a fault is an error, and so are a QoS mismatch
    // (a warning) and a silent control loop.
    let mut prev = health(Mode::Autonomous);
    prev.inputs[2].stale = false;
    let mut fresh = prev;
    fresh.inputs[2].rejected[3] += 1;
    let a = health_array(&fresh, Some(&prev), &cx(), &[], 0, None, "");
    assert_eq!(a.status[3].level, WARN);
    assert_eq!(a.status[3].message, "1 rejected in the last second");
    let a = health_array(&prev, Some(&prev), &cx(), &[], 0, None, "");
    assert_eq!(a.status[3].level, OK, "no new rejection, fresh");
    let h = health(Mode::Fault(FaultKind::FtStale));
    let m = ["/in2: a publisher offers ...".to_string()];
    let a = health_array(&h, None, &cx(), &m, 3, Some(2.5), "");
    assert_eq!(
        (a.status[7].level, value(&a, 7, "fault")),
        (ERROR, Some("FtStale"))
    );
    assert_eq!(a.status[0].level, ERROR);
    assert_eq!(a.status[0].message, "no control cycle for 2.5 s");
    assert_eq!(value(&a, 0, "watchdog stops"), Some("3"));
    assert_eq!(a.status[9].level, WARN);
    assert_eq!(value(&a, 9, "QoS mismatches"), Some("1"));
    assert_eq!(value(&a, 9, "QoS mismatch 1"), Some(m[0].as_str()));
}

#[test]
fn the_health_window_snapshots_each_second_without_allocating() {
    let t0 = 5_000_000_000;
    let mut w = HealthWindow::new(t0);
    for ns in [100_000, 300_000, 200_000] {
        w.cycle(ns);
    }
    assert!(
        !w.due(t0 + 999_999_999),
        "due a second after the first cycle"
    );
    assert!(w.due(t0 + 1_000_000_000));
    let mut c = Counters::default();
    c.count::<()>("wrench", &Ok(()));
    c.count::<()>("wrench", &Err(Reject::Stale));
    c.count::<()>("gestures", &Err(Reject::UnknownGesture));
    let now = t0 + 1_000_000_000;
    let totals = Totals {
        cycles: 1001,
        missed_cycles: 2,
        ..Totals::default()
    };
    // Joint states 1 ms old (fresh), no odometry yet, the wrench 20 ms old (stale at 10 ms).
    let fresh = [
        (Some(now - 1_000_000), 0.005),
        (None, 0.1),
        (Some(now - 20_000_000), 0.01),
        (None, 0.0),
        (None, 0.0),
        (None, 0.1),
    ];
    let status = (Mode::Autonomous, Status::Running, Some(2));
    let mut h = None;
    let n = allocations_during(|| {
        h = Some(w.snapshot(now, totals, &c, &INPUT_ROLES, fresh, status));
    });
    assert_eq!(n, 0, "the control loop's snapshot allocates");
    let h = h.expect("a snapshot");
    assert_eq!((h.now_ns, h.t_s), (now, 1.0));
    assert_eq!(
        (
            h.window_cycles,
            h.window_cycle_time_sum_ns,
            h.window_cycle_time_max_ns
        ),
        (3, 600_000, 300_000)
    );
    assert_eq!((h.cycles, h.missed_cycles), (1001, 2));
    let [js, odom, ft, clamp, gest, pose] = h.inputs;
    assert_eq!((js.age_ns, js.stale), (Some(1_000_000), false));
    assert_eq!((odom.age_ns, odom.stale), (None, true), "none yet is stale");
    assert_eq!(
        (ft.age_ns, ft.stale, ft.accepted),
        (Some(20_000_000), true, 1)
    );
    assert_eq!(ft.rejected[6], 1, "Stale, in Reject::ALL's order");
    assert_eq!((clamp.stale, gest.stale), (false, false), "unstamped");
    assert_eq!(gest.rejected[7], 1, "UnknownGesture");
    assert!(pose.stale);
    // The window restarts; the next snapshot is due a second later.
    assert!(!w.due(now + 999_999_999) && w.due(now + 1_000_000_000));
    w.cycle(50_000);
    let h = w.snapshot(now + 1_000_000_000, totals, &c, &INPUT_ROLES, fresh, status);
    assert_eq!((h.window_cycles, h.window_cycle_time_max_ns), (1, 50_000));
}
