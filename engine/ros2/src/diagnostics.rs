//! The tree and the backend on the wire, as ROS 2 tools read them (rqt's runtime monitor,
//! Foxglove's diagnostics panel): `diagnostic_msgs/DiagnosticArray`.
//!
//! - [`TreeWatch`]: after each tick of the tree, one [`DiagnosticStatus`] per node whose status
//!   changed since the tick before (none changed: no message). Name: the node's path in the tree
//!   ([`node_paths`]); level: [`tree_level`] (FAILURE is `ERROR`, RUNNING, SUCCESS and IDLE are
//!   `OK`); message: `RUNNING`, `SUCCESS`, `FAILURE` or `IDLE`; hardware id: the ROS 2 node's name;
//!   values: `kind`, `t_s` (the robot's time since the first cycle, s), on a failure `reason` and
//!   `reason_node` (the path of the node where the failure started), and `count` for `Retry`
//!   (failures so far) and `Repeat` (successes so far).
//! - [`description`]: the tree as JSON (latched, once): every node's path, name, kind, behaviour,
//!   parameters, parent, children and place in the task file.
//! - [`Health`] and [`health_array`]: the backend's own health, one snapshot per second of the
//!   robot's clock taken by the control loop (plain data, no allocation), published by another
//!   thread: the control loop (cycle time mean and max, missed cycles), every input topic
//!   (accepted, rejected by reason, lost, the latest sample's age and whether it is stale), the
//!   supervisor (mode, fault) and the task, DDS (QoS mismatches, two writers).
//!
//! Pure functions, tested without DDS; the publishers are [`Publishers`] (made by the link).

use crate::error::{Ros2Error, dds};
use crate::inputs::{Counters, Reject};
use mocaman_runtime::msgs::{DiagnosticArray, DiagnosticStatus, Header, KeyValue, StringMsg, Time};
use mocaman_safety::Mode;
use mocaman_tree::{Kind, NodeId, Status, TreeSpec, TreeState};
use ros2_client::Publisher;
use serde::Serialize;

/// `diagnostic_msgs/DiagnosticStatus` levels.
pub const OK: u8 = 0;
/// See [`OK`].
pub const WARN: u8 = 1;
/// See [`OK`].
pub const ERROR: u8 = 2;
/// See [`OK`].
pub const STALE: u8 = 3;

/// The level of a tree node's status: FAILURE is `ERROR`; RUNNING, SUCCESS and IDLE (not started,
/// or halted) are `OK` (an idle node is not an alarm: a diagnostic aggregator would raise its
/// group for a `STALE` one).
pub fn tree_level(s: Status) -> u8 {
    match s {
        Status::Failure => ERROR,
        Status::Idle | Status::Running | Status::Success => OK,
    }
}

/// Every node's path in the tree, by node id: the names from the root down, joined by `/`
/// (`co_carry/reach/grasp_phase/grasp`); a name that two siblings share gets its index among
/// them (`a/b#1`).
pub fn node_paths(spec: &TreeSpec) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(spec.nodes.len());
    for (i, n) in spec.nodes.iter().enumerate() {
        let own = match n.parent {
            Some(p) => {
                let sib = &spec.node(p).children;
                let shared = sib.iter().filter(|c| spec.node(**c).name == n.name).count() > 1;
                let k = sib.iter().position(|c| c.0 as usize == i).unwrap_or(0);
                let parent = out.get(p.0 as usize).map(String::as_str).unwrap_or("");
                if shared {
                    format!("{parent}/{}#{k}", n.name)
                } else {
                    format!("{parent}/{}", n.name)
                }
            }
            None => n.name.clone(),
        };
        out.push(own);
    }
    out
}

/// A node's kind as the task file names it: the behaviour for a leaf (`WaitGesture`), else the
/// composite or decorator (`Sequence`).
pub fn kind_name(spec: &TreeSpec, id: NodeId) -> &'static str {
    match spec.node(id).kind {
        Kind::Leaf(l) => spec
            .leaves
            .get(l as usize)
            .map_or("Leaf", |x| x.manifest.name),
        k => k.name(),
    }
}

/// The tree's statuses as last published; [`TreeWatch::changes`] gives what changed since.
pub struct TreeWatch {
    paths: Vec<String>,
    last: Vec<Status>,
    hardware_id: String,
    t0_ns: u64,
}

impl TreeWatch {
    /// Every node idle (the tree before its first tick); `hardware_id` the ROS 2 node's name,
    /// `t0_ns` the first cycle's time (the `t_s` values count from it).
    pub fn new(spec: &TreeSpec, hardware_id: &str, t0_ns: u64) -> Self {
        Self {
            paths: node_paths(spec),
            last: vec![Status::Idle; spec.nodes.len()],
            hardware_id: hardware_id.to_string(),
            t0_ns,
        }
    }

    /// The nodes whose status differs from the last call's (or from idle, the first time), one
    /// status each, in node order, stamped `now_ns` (the tick's time); `None` when none changed
    /// (then nothing is allocated).
    pub fn changes(
        &mut self,
        spec: &TreeSpec,
        state: &TreeState,
        now_ns: u64,
    ) -> Option<DiagnosticArray> {
        let changed = |(i, s): (usize, &Status)| state.nodes.get(i).is_some_and(|n| n.status != *s);
        if !self.last.iter().enumerate().any(changed) {
            return None;
        }
        let t_s = now_ns.saturating_sub(self.t0_ns) as f64 * 1e-9;
        let mut status = Vec::new();
        for (i, (last, n)) in self.last.iter_mut().zip(&state.nodes).enumerate() {
            if n.status == *last {
                continue;
            }
            *last = n.status;
            let id = NodeId(i as u16);
            let mut values = vec![
                kv("kind", kind_name(spec, id)),
                kv("t_s", format!("{t_s:.3}")),
            ];
            if n.status == Status::Failure
                && let Some(r) = n.reason
            {
                values.push(kv("reason", r.text));
                let at = self.paths.get(r.node.0 as usize).map_or("", String::as_str);
                values.push(kv("reason_node", at));
            }
            if matches!(spec.node(id).kind, Kind::Retry { .. } | Kind::Repeat { .. }) {
                values.push(kv("count", n.count.to_string()));
            }
            status.push(DiagnosticStatus {
                level: tree_level(n.status),
                name: self.paths[i].clone(),
                message: n.status.name().to_string(),
                hardware_id: self.hardware_id.clone(),
                values,
            });
        }
        Some(DiagnosticArray {
            header: header(now_ns),
            status,
        })
    }
}

fn kv(key: &str, value: impl Into<String>) -> KeyValue {
    KeyValue {
        key: key.to_string(),
        value: value.into(),
    }
}

fn header(now_ns: u64) -> Header {
    Header {
        stamp: Time::from_ns(now_ns),
        frame_id: String::new(),
    }
}

#[derive(Serialize)]
struct NodeJson<'a> {
    id: usize,
    path: &'a str,
    name: &'a str,
    kind: &'static str,
    detail: String,
    parent: Option<u16>,
    children: Vec<u16>,
    location: String,
}

#[derive(Serialize)]
struct TreeJson<'a> {
    tree: &'a str,
    hardware_id: &'a str,
    nodes: Vec<NodeJson<'a>>,
}

/// The tree's description (the latched topic's JSON): `{"tree", "hardware_id", "nodes": [{"id",
/// "path", "name", "kind", "detail", "parent", "children", "location"}]}`, the nodes depth-first
/// (node 0 the root); `kind` as in [`kind_name`], `detail` the node's parameters (`Timeout {
/// timeout_ns: 120000000000 }`, a leaf's parameters by name), `location` its `file:line:col`.
pub fn description(spec: &TreeSpec, hardware_id: &str) -> String {
    let paths = node_paths(spec);
    let nodes = spec
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let id = NodeId(i as u16);
            let detail = match n.kind {
                Kind::Leaf(l) => spec.leaves.get(l as usize).map_or(String::new(), |x| {
                    let p: Vec<String> = x
                        .manifest
                        .params
                        .iter()
                        .zip(&x.params)
                        .filter_map(|(s, v)| v.as_ref().map(|v| format!("{}: {v:?}", s.name)))
                        .collect();
                    p.join(", ")
                }),
                k => format!("{k:?}"),
            };
            NodeJson {
                id: i,
                path: &paths[i],
                name: &n.name,
                kind: kind_name(spec, id),
                detail,
                parent: n.parent.map(|p| p.0),
                children: n.children.iter().map(|c| c.0).collect(),
                location: spec.location(id),
            }
        })
        .collect();
    let t = TreeJson {
        tree: &spec.name,
        hardware_id,
        nodes,
    };
    serde_json::to_string(&t).unwrap_or_default()
}

/// The stamped inputs whose latest sample's age is reported: joint states, odometry, wrench,
/// motion capture (indices into the link's input roles, `link::INPUT_ROLES`).
pub const STAMPED: [usize; 4] = [0, 1, 2, 5];

/// One input topic's counters and freshness in a [`Health`] snapshot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InputHealth {
    /// Messages accepted.
    pub accepted: u64,
    /// Messages rejected, by reason (in [`Reject::ALL`]'s order).
    pub rejected: [u64; 13],
    /// Sequence numbers never taken (gaps).
    pub lost: u64,
    /// The latest accepted sample's age at the snapshot's time (ns); `None` for an unstamped
    /// topic or before any sample.
    pub age_ns: Option<u64>,
    /// The latest sample is older than the topic's staleness (or none was ever accepted, for a
    /// stamped topic).
    pub stale: bool,
}

/// The backend's health at one cycle (taken once per second of the robot's clock by the control
/// loop: plain data, `Copy`, no allocation), what [`health_array`] publishes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Health {
    /// The cycle's time (the robot's clock, ns): the message's stamp.
    pub now_ns: u64,
    /// The robot's time since the first cycle (s).
    pub t_s: f64,
    /// Control cycles run since the first.
    pub cycles: u64,
    /// Cycles since the last snapshot, their compute time summed and the largest (ns).
    pub window_cycles: u64,
    /// See above.
    pub window_cycle_time_sum_ns: u64,
    /// See above.
    pub window_cycle_time_max_ns: u64,
    /// Timer periods with no cycle since the first (trigger `Timer`; 0 under `JointStates`).
    pub missed_cycles: u64,
    /// Command publications that failed since the first cycle.
    pub publish_errors: u64,
    /// Ticks the recorder could not take (its ring was full).
    pub recording_dropped: u64,
    /// Snapshots before this one that could not be handed over (the ring was full).
    pub health_dropped: u64,
    /// The input topics, in the order of the link's input roles (`link::INPUT_ROLES`).
    pub inputs: [InputHealth; 6],
    /// Input topics found with two writers.
    pub conflicts: u32,
    /// The supervisor's mode.
    pub mode: Mode,
    /// The tree's status (as the control loop last read it) and its deepest running leaf.
    pub tree: Status,
    /// See above.
    pub active_leaf: Option<u16>,
}

impl InputHealth {
    /// The counters of `role` (no allocation).
    pub fn counted(counters: &Counters, role: &str) -> Self {
        let mut out = Self::default();
        if let Some(c) = counters.topics.get(role) {
            out.accepted = c.accepted;
            out.lost = c.lost;
            for (r, n) in &c.rejected {
                if let Some(i) = Reject::ALL.iter().position(|x| x == r) {
                    out.rejected[i] = *n;
                }
            }
        }
        out
    }
    fn rejected_total(&self) -> u64 {
        self.rejected.iter().sum()
    }
}

/// What the control loop counts in total, for a [`Health`] snapshot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Totals {
    /// Control cycles run since the first.
    pub cycles: u64,
    /// Timer periods with no cycle (trigger `Timer`).
    pub missed_cycles: u64,
    /// Command publications that failed.
    pub publish_errors: u64,
    /// Ticks the recorder could not take.
    pub recording_dropped: u64,
    /// Input topics found with two writers.
    pub conflicts: u32,
}

/// The health's window on the control thread: the cycles since the last snapshot, their compute
/// time summed and the largest, and the next snapshot's time (each second of the robot's clock
/// from the first cycle). Plain counters: neither [`HealthWindow::cycle`] nor
/// [`HealthWindow::snapshot`] allocates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HealthWindow {
    t0_ns: u64,
    next_ns: u64,
    cycles: u64,
    sum_ns: u64,
    max_ns: u64,
    dropped: u64,
}

impl HealthWindow {
    /// The window from the first cycle's time `t0_ns`; the first snapshot is due a second later.
    pub fn new(t0_ns: u64) -> Self {
        Self {
            t0_ns,
            next_ns: t0_ns + 1_000_000_000,
            cycles: 0,
            sum_ns: 0,
            max_ns: 0,
            dropped: 0,
        }
    }

    /// A cycle that computed for `compute_ns`.
    pub fn cycle(&mut self, compute_ns: u64) {
        self.cycles += 1;
        self.sum_ns += compute_ns;
        self.max_ns = self.max_ns.max(compute_ns);
    }

    /// Whether a snapshot is due at the cycle's time `now_ns`.
    pub fn due(&self, now_ns: u64) -> bool {
        now_ns >= self.next_ns
    }

    /// A snapshot could not be handed over (counted in the next one).
    pub fn dropped(&mut self) {
        self.dropped += 1;
    }

    /// The snapshot at the cycle's time `now_ns`: the window's figures, the `totals`, each input's
    /// counters and, for the stamped ones, the age of its latest sample against its staleness
    /// (`freshness`: the latest stamp, ns, `None` before any, and the staleness, s; in the input
    /// roles' order); `status`
    /// the supervisor's mode, the tree's status and its deepest running leaf. The window restarts
    /// and the next snapshot is due a second later.
    pub fn snapshot(
        &mut self,
        now_ns: u64,
        totals: Totals,
        counters: &Counters,
        roles: &[&'static str; 6],
        freshness: [(Option<u64>, f64); 6],
        status: (Mode, Status, Option<u16>),
    ) -> Health {
        let inputs = std::array::from_fn(|i| {
            let (age_ns, stale) = match (STAMPED.contains(&i), freshness[i].0) {
                (false, _) => (None, false),
                (true, None) => (None, true),
                (true, Some(t)) => {
                    let a = now_ns.saturating_sub(t);
                    (Some(a), a as f64 * 1e-9 > freshness[i].1)
                }
            };
            InputHealth {
                age_ns,
                stale,
                ..InputHealth::counted(counters, roles[i])
            }
        });
        let h = Health {
            now_ns,
            t_s: now_ns.saturating_sub(self.t0_ns) as f64 * 1e-9,
            cycles: totals.cycles,
            window_cycles: self.cycles,
            window_cycle_time_sum_ns: self.sum_ns,
            window_cycle_time_max_ns: self.max_ns,
            missed_cycles: totals.missed_cycles,
            publish_errors: totals.publish_errors,
            recording_dropped: totals.recording_dropped,
            health_dropped: self.dropped,
            inputs,
            conflicts: totals.conflicts,
            mode: status.0,
            tree: status.1,
            active_leaf: status.2,
        };
        self.next_ns = now_ns + 1_000_000_000;
        self.cycles = 0;
        self.sum_ns = 0;
        self.max_ns = 0;
        h
    }
}

/// What a [`Health`] snapshot is published with: the names and figures that do not change per
/// cycle, and those other threads know.
#[derive(Clone, Debug)]
pub struct HealthContext {
    /// The ROS 2 node's name: the statuses' hardware id and their names' prefix.
    pub node: String,
    /// The input topics' roles (`link::INPUT_ROLES`) and names, in that order.
    pub roles: [&'static str; 6],
    /// See above.
    pub topics: [String; 6],
    /// The control trigger (`Timer`, `JointStates`) and the control thread's scheduling.
    pub trigger: String,
    /// See above.
    pub scheduling: String,
    /// The control period (ns): a cycle's compute time above it is a warning.
    pub period_ns: u64,
}

/// The health statuses of a snapshot `h` (`prev` the one published before it: messages rejected
/// since then make a topic's status `WARN`); `qos_mismatches` as the watchdog found them,
/// `watchdog_stops` its stops so far; `silent_s`: the control loop has run no cycle for this long
/// (wall clock, s), its status then `ERROR`.
///
/// Statuses, each named `<node>: <part>`, hardware id the node: `control loop` (`cycles`,
/// `cycle time mean (us)`, `cycle time max (us)` over the last second, `missed cycles`, ...),
/// `input <topic>` per input (`accepted`, `rejected <Reason>` per reason, `rejected`, `lost`,
/// `age (ms)`, `stale`), `supervisor` (`mode`, `fault`), `task` (`tree`, `node`), `dds` (`QoS
/// mismatches`, `two writers`).
pub fn health_array(
    h: &Health,
    prev: Option<&Health>,
    cx: &HealthContext,
    qos_mismatches: &[String],
    watchdog_stops: u64,
    silent_s: Option<f64>,
    leaf_name: &str,
) -> DiagnosticArray {
    let mut out = Vec::with_capacity(10);
    let status = |part: &str, level: u8, message: String, values: Vec<KeyValue>| DiagnosticStatus {
        level,
        name: format!("{}: {part}", cx.node),
        message,
        hardware_id: cx.node.clone(),
        values,
    };
    // The control loop.
    let mean_us = if h.window_cycles > 0 {
        h.window_cycle_time_sum_ns as f64 / h.window_cycles as f64 * 1e-3
    } else {
        0.0
    };
    let max_us = h.window_cycle_time_max_ns as f64 * 1e-3;
    let missed_window = h
        .missed_cycles
        .saturating_sub(prev.map_or(0, |p| p.missed_cycles));
    let (level, message) = match silent_s {
        Some(s) => (ERROR, format!("no control cycle for {s:.1} s")),
        None if missed_window > 0 || h.window_cycle_time_max_ns > cx.period_ns => (
            WARN,
            format!("{missed_window} cycles missed, cycle time max {max_us:.0} us"),
        ),
        None => (
            OK,
            format!(
                "{} cycles, cycle time mean {mean_us:.0} us",
                h.window_cycles
            ),
        ),
    };
    out.push(status(
        "control loop",
        level,
        message,
        vec![
            kv("trigger", cx.trigger.as_str()),
            kv("scheduling", cx.scheduling.as_str()),
            kv("time since the first cycle (s)", format!("{:.3}", h.t_s)),
            kv("cycles", h.cycles.to_string()),
            kv("cycles in the last second", h.window_cycles.to_string()),
            kv("cycle time mean (us)", format!("{mean_us:.1}")),
            kv("cycle time max (us)", format!("{max_us:.1}")),
            kv("missed cycles", h.missed_cycles.to_string()),
            kv(
                "missed cycles in the last second",
                missed_window.to_string(),
            ),
            kv("publish errors", h.publish_errors.to_string()),
            kv("watchdog stops", watchdog_stops.to_string()),
            kv("recording ticks dropped", h.recording_dropped.to_string()),
            kv("health snapshots dropped", h.health_dropped.to_string()),
        ],
    ));
    // The inputs.
    let stale: Vec<&str> = STAMPED
        .iter()
        .filter(|i| h.inputs[**i].stale)
        .map(|i| cx.topics[*i].as_str())
        .collect();
    for (i, x) in h.inputs.iter().enumerate() {
        let new_rejects = x
            .rejected_total()
            .saturating_sub(prev.map_or(0, |p| p.inputs[i].rejected_total()));
        let stamped = STAMPED.contains(&i);
        let mut values = vec![
            kv("role", cx.roles[i]),
            kv("accepted", x.accepted.to_string()),
            kv("rejected", x.rejected_total().to_string()),
        ];
        for (r, n) in Reject::ALL.iter().zip(&x.rejected) {
            values.push(kv(&format!("rejected {r:?}"), n.to_string()));
        }
        values.push(kv("lost", x.lost.to_string()));
        if stamped {
            values.push(kv(
                "age (ms)",
                x.age_ns
                    .map_or("-".to_string(), |a| format!("{:.1}", a as f64 * 1e-6)),
            ));
            values.push(kv("stale", x.stale.to_string()));
        }
        let (level, message) = if stamped && x.stale {
            (WARN, "stale".to_string())
        } else if new_rejects > 0 {
            (WARN, format!("{new_rejects} rejected in the last second"))
        } else {
            (OK, format!("{} accepted", x.accepted))
        };
        out.push(status(
            &format!("input {}", cx.topics[i]),
            level,
            message,
            values,
        ));
    }
    // The supervisor, the task.
    let fault = match h.mode {
        Mode::Fault(f) => format!("{f:?}"),
        _ => "-".to_string(),
    };
    let level = if matches!(h.mode, Mode::Fault(_)) {
        ERROR
    } else {
        OK
    };
    out.push(status(
        "supervisor",
        level,
        format!("{:?}", h.mode),
        vec![
            kv("mode", format!("{:?}", h.mode)),
            kv("fault", fault),
            kv(
                "stale inputs",
                if stale.is_empty() {
                    "-".to_string()
                } else {
                    stale.join(", ")
                },
            ),
        ],
    ));
    out.push(status(
        "task",
        tree_level(h.tree),
        h.tree.name().to_string(),
        vec![
            kv("tree", h.tree.name()),
            kv("node", if leaf_name.is_empty() { "-" } else { leaf_name }),
        ],
    ));
    // DDS.
    let mut values = vec![
        kv("QoS mismatches", qos_mismatches.len().to_string()),
        kv("two writers", h.conflicts.to_string()),
    ];
    for (i, m) in qos_mismatches.iter().enumerate() {
        values.push(kv(&format!("QoS mismatch {}", i + 1), m.as_str()));
    }
    let bad = !qos_mismatches.is_empty() || h.conflicts > 0;
    out.push(status(
        "dds",
        if bad { WARN } else { OK },
        if bad {
            format!(
                "{} QoS mismatches, {} topics with two writers",
                qos_mismatches.len(),
                h.conflicts
            )
        } else {
            "no QoS mismatch, one writer per input".to_string()
        },
        values,
    ));
    DiagnosticArray {
        header: header(h.now_ns),
        status: out,
    }
}

/// The diagnostics' publishers (made with the link's node, taken once by the backend).
pub struct Publishers {
    pub(crate) tree: Publisher<DiagnosticArray>,
    pub(crate) tree_description: Publisher<StringMsg>,
    pub(crate) health: Publisher<DiagnosticArray>,
}

impl Publishers {
    /// Publish the tree's status changes.
    pub fn publish_tree(&self, a: DiagnosticArray) -> Result<(), Ros2Error> {
        self.tree.publish(a).map_err(dds("tree"))
    }
    /// Publish the tree's description (latched).
    pub fn publish_description(&self, json: String) -> Result<(), Ros2Error> {
        self.tree_description
            .publish(StringMsg { data: json })
            .map_err(dds("tree description"))
    }
    /// Publish the backend's health.
    pub fn publish_health(&self, a: DiagnosticArray) -> Result<(), Ros2Error> {
        self.health.publish(a).map_err(dds("diagnostics"))
    }
}
