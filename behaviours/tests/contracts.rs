//! Every leaf's contract (`src/contract.rs`, what the model checker runs in its place) against the
//! real leaf, on a table of worlds: the real behaviour runs for several ticks through every
//! sequence of worlds drawn from the table (supervisor mode, debounced clamp switch, hand closure,
//! the gesture of the tick, why conjoined mode last ended, the blackboard, the time between
//! ticks), and at every tick
//! - the status it returns must be one its contract allows in that world;
//! - what it writes to the goal and the blackboard must be what its contract commands there: a
//!   command the model acts on (mode, priority, hand, blackboard) must be written exactly when its
//!   facts hold; one the model does not act on (reference, stiffness, tare) may be left out, but
//!   nothing may be written that the contract does not name.
//!
//! The worlds keep one invariant of the supervisor: it is never conjoined while the switch is
//! open (the safety property `never_conjoined_unclamped` of docs/verify.md).
//!
//! `monitor_in_sim.rs` (in verify/) checks the statuses along simulated runs of co_carry; this
//! table reaches the leaves and the worlds those runs never do.

use mocaman_behaviours::contract::{Contract, LeafFacts, Set, World, allowed, holds};
use mocaman_behaviours::{
    Behaviour, Ctx, HandCommand, ModeRequest, MotionGoal, Ramp, Registry, Snapshot, TaskGoal,
    contract_of, leaf,
};
use mocaman_human::Gesture;
use mocaman_robot::Se3;
use mocaman_safety::{EndReason, FaultKind, Mode, Priority};
use mocaman_tree::{Blackboard, KeyId, LeafSpec, LeafStatus, TreeSpec, Value, load_str};
use std::path::Path;

/// One world of the table, as a leaf sees it at a tick.
#[derive(Clone, Copy, Debug)]
struct W {
    mode: Mode,
    clamp_closed: bool,
    hand_closure: f64,
    gesture: Option<Gesture>,
    conjoined_end: Option<EndReason>,
}

fn worlds() -> Vec<W> {
    let modes = [
        Mode::Autonomous,
        Mode::Hold,
        Mode::Conjoined(Priority::Arm),
        Mode::Conjoined(Priority::Base),
        Mode::Fault(FaultKind::FtStale),
    ];
    let mut out = Vec::new();
    for mode in modes {
        for clamp_closed in [false, true] {
            // The supervisor's invariant: never conjoined with the switch open.
            if mode.is_conjoined() && !clamp_closed {
                continue;
            }
            for hand_closure in [0.0, 0.5, 1.0] {
                for gesture in [None, Some(Gesture::Fist)] {
                    for conjoined_end in [
                        None,
                        Some(EndReason::SwitchOpened),
                        Some(EndReason::ForceExceeded),
                    ] {
                        out.push(W {
                            mode,
                            clamp_closed,
                            hand_closure,
                            gesture,
                            conjoined_end,
                        });
                    }
                }
            }
        }
    }
    out
}

/// Times between ticks (s): the tree's period, and steps past the trajectories, holds and hand
/// timeouts of the leaves' parameters below.
const DT_S: [f64; 3] = [0.01, 0.7, 5.0];

/// The leaves, each alone in a tree with the blackboard it reads and writes.
const LEAVES: &[&str] = &[
    r#"Clamp(name: "l", priority: arm)"#,
    r#"Clamp(name: "l", priority: base)"#,
    r#"MoveTo(name: "l", target: "target")"#,
    r#"Hold(name: "l", duration_s: 0.5)"#,
    r#"Hold(name: "l")"#,
    r#"SetPriority(name: "l", priority: base)"#,
    r#"SetPriority(name: "l", priority: arm)"#,
    r#"IsConjoined(name: "l")"#,
    r#"CheckBool(name: "l", key: "flag")"#,
    r#"CheckBool(name: "l", key: "flag", expect: false)"#,
    r#"SetBool(name: "l", key: "flag", value: true)"#,
    r#"SetBool(name: "l", key: "flag", value: false)"#,
    r#"RecordPose(name: "l", pose: "stored")"#,
    r#"Approach(name: "l", target: "target")"#,
    r#"WaitGesture(name: "l", gesture: fist)"#,
    r#"Conjoined(name: "l", priority: base)"#,
    r#"Conjoined(name: "l", priority: arm, on_unclamp: success)"#,
    r#"Grasp(name: "l", stiffness_z_n_per_m: 1800.0, ramp_s: 1.0)"#,
    r#"Release(name: "l")"#,
    r#"Unclamp(name: "l")"#,
];

fn tree(leaf: &str) -> Result<TreeSpec, String> {
    let src = format!(
        r#"Tree(name: "t", blackboard: {{
            "target": Pose(external: "human_wrist", doc: "a pose"),
            "flag": Bool(init: false, doc: "a flag"),
            "stored": Pose(doc: "a pose written"),
        }}, root: {leaf})"#
    );
    load_str("t.ron", &src, Path::new("."), &Registry).map_err(|d| format!("{leaf}: {d:?}"))
}

/// The blackboards a leaf may start with: empty, the flag set either way, the target near the
/// EE (reached) or 2 m away (never reached: the EE does not move in the table).
fn blackboards(spec: &TreeSpec) -> Vec<Blackboard> {
    let key = |n: &str| {
        spec.keys
            .iter()
            .position(|k| k.name == n)
            .map(|i| KeyId(i as u16))
    };
    let (target, flag) = (key("target"), key("flag"));
    let mut empty = spec.blackboard();
    for k in [target, flag].into_iter().flatten() {
        empty.clear(k);
    }
    let mut out = vec![empty.clone()];
    for v in [true, false] {
        let mut b = empty.clone();
        if let Some(k) = flag {
            b.set(k, Value::Bool(v));
        }
        out.push(b);
    }
    for x_m in [0.0, 2.0] {
        let mut b = empty.clone();
        let mut pose = mocaman_behaviours::pose_from_se3(&Se3::identity());
        pose.xyz_m[0] = x_m;
        if let Some(k) = target {
            b.set(k, Value::Pose(pose));
        }
        out.push(b);
    }
    out
}

/// Two goals before each call that differ in every resource, so that a command the leaf does not
/// write shows against one of them.
fn goals_before() -> [TaskGoal; 2] {
    let a = TaskGoal::initial(Se3::identity());
    let b = TaskGoal {
        mode: ModeRequest::Conjoined,
        priority: Priority::Base,
        motion: MotionGoal::Follow,
        stiffness_z_n_per_m: Some(Ramp::constant(1000.0)),
        hand: HandCommand::Close,
        tare_ft: false,
    };
    [a, b]
}

fn snapshot(w: &W) -> Snapshot {
    Snapshot {
        gesture: w.gesture,
        clamp_closed: w.clamp_closed,
        mode: w.mode,
        conjoined_end: w.conjoined_end,
        hand_closure: w.hand_closure,
        ..Snapshot::at_rest(Se3::identity(), 300.0)
    }
}

/// The resource a goal field belongs to, for the messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Field {
    Mode,
    Priority,
    Reference,
    Stiffness,
    Hand,
    Tare,
}

fn field_of(s: Set) -> Option<Field> {
    Some(match s {
        Set::ModeHold | Set::ModeAutonomous | Set::ModeAutonomousHuman | Set::ModeConjoined => {
            Field::Mode
        }
        Set::PriorityFromParam => Field::Priority,
        Set::ReferenceHold | Set::ReferenceTrajectory | Set::ReferenceFollow => Field::Reference,
        Set::StiffnessRamp => Field::Stiffness,
        Set::HandClose | Set::HandOpen => Field::Hand,
        Set::TareFt => Field::Tare,
        Set::PortFromParam | Set::PortMeasured => return None,
    })
}

/// Whether the goal holds what `s` writes (of a leaf whose `priority` parameter is `priority`).
fn goal_has(g: &TaskGoal, s: Set, priority: Priority) -> bool {
    match s {
        Set::ModeHold => g.mode == ModeRequest::Hold,
        Set::ModeAutonomous => {
            g.mode
                == ModeRequest::Autonomous {
                    uses_human_pose: false,
                }
        }
        Set::ModeAutonomousHuman => {
            g.mode
                == ModeRequest::Autonomous {
                    uses_human_pose: true,
                }
        }
        Set::ModeConjoined => g.mode == ModeRequest::Conjoined,
        Set::PriorityFromParam => g.priority == priority,
        Set::ReferenceHold => matches!(g.motion, MotionGoal::Hold(_)),
        Set::ReferenceTrajectory => matches!(g.motion, MotionGoal::Trajectory(_)),
        Set::ReferenceFollow => g.motion == MotionGoal::Follow,
        Set::StiffnessRamp => g.stiffness_z_n_per_m.is_some(),
        Set::HandClose => g.hand == HandCommand::Close,
        Set::HandOpen => g.hand == HandCommand::Open,
        Set::TareFt => g.tare_ft,
        Set::PortFromParam | Set::PortMeasured => true,
    }
}

fn changed(before: &TaskGoal, after: &TaskGoal) -> Vec<Field> {
    [
        (before.mode != after.mode, Field::Mode),
        (before.priority != after.priority, Field::Priority),
        (before.motion != after.motion, Field::Reference),
        (
            before.stiffness_z_n_per_m != after.stiffness_z_n_per_m,
            Field::Stiffness,
        ),
        (before.hand != after.hand, Field::Hand),
        (before.tare_ft != after.tare_ft, Field::Tare),
    ]
    .into_iter()
    .filter_map(|(c, f)| c.then_some(f))
    .collect()
}

/// The commands the model acts on: the others (reference, stiffness, tare) it leaves out.
fn model_acts_on(s: Set) -> bool {
    !matches!(
        field_of(s),
        Some(Field::Reference | Field::Stiffness | Field::Tare)
    )
}

struct Case<'a> {
    leaf: &'a str,
    spec: &'a LeafSpec,
    contract: &'a Contract,
    facts: LeafFacts,
    priority: Priority,
}

/// What the real leaf did in one call against what its contract commands there (`Ok` or why not).
fn check_commands(
    c: &Case,
    cmds: &[mocaman_behaviours::contract::Command],
    w: &World,
    goal: (&TaskGoal, &TaskGoal),
    bb: (&Blackboard, &Blackboard),
) -> Result<(), String> {
    let (before, after) = goal;
    let fired: Vec<Set> = cmds
        .iter()
        .filter(|x| x.when.iter().all(|f| holds(*f, w, &c.facts, bb.0)))
        .map(|x| x.set)
        .collect();
    for f in changed(before, after) {
        let named = fired
            .iter()
            .any(|s| field_of(*s) == Some(f) && goal_has(after, *s, c.priority));
        if !named {
            return Err(format!(
                "wrote {f:?} ({:?}), which the contract does not command here (it commands {fired:?})",
                after
            ));
        }
    }
    for s in &fired {
        if model_acts_on(*s) && !goal_has(after, *s, c.priority) {
            return Err(format!(
                "did not write {s:?}, which the contract commands here"
            ));
        }
    }
    // The blackboard: a key may change only where a port command fired.
    let wrote_bb = (0..bb.0.len()).any(|i| {
        let k = KeyId(i as u16);
        bb.0.get(k) != bb.1.get(k)
    });
    let port_cmd = fired
        .iter()
        .any(|s| matches!(s, Set::PortFromParam | Set::PortMeasured));
    if wrote_bb && !port_cmd {
        return Err("wrote the blackboard, which the contract does not command here".into());
    }
    if port_cmd {
        let out_port = c.spec.port("key").or_else(|| c.spec.port("pose"));
        let Some(k) = out_port else {
            return Err("a port command without a bound port".into());
        };
        let want = fired.iter().find_map(|s| match s {
            Set::PortFromParam => Some(c.spec.bool("value").map(Value::Bool)),
            _ => None,
        });
        match (want, bb.1.get(k)) {
            (Some(v), got) if got != v => {
                return Err(format!("wrote {got:?} to the port, the contract {v:?}"));
            }
            (None, None) => return Err("did not write the measured value to its port".into()),
            _ => {}
        }
    }
    Ok(())
}

/// Runs one leaf through one sequence of (world, time step) from one blackboard; `Err` names the
/// first tick where the leaf leaves its contract.
fn run(
    c: &Case,
    seq: &[(W, f64)],
    bb0: &Blackboard,
    goal0: &TaskGoal,
) -> Result<Vec<LeafStatus>, String> {
    let entry = leaf(c.spec.manifest.name).ok_or("no entry")?;
    let mut b: Box<dyn Behaviour> = (entry.make)(c.spec)?;
    let mut bb = bb0.clone();
    let start_ns = 1_000_000_000u64;
    let mut now_ns = start_ns;
    let mut statuses = Vec::new();
    // Each tick starts from `goal0` (what the leaf must write is then seen), but for the
    // stiffness ramp: the leaf's own stays in the goal from one tick to the next, as in the
    // runtime (the leaf owns its resources: `one_commander_per_resource`), and Grasp's and
    // Release's success reads its end there.
    let mut ramp = goal0.stiffness_z_n_per_m;
    for (i, (w, dt_s)) in seq.iter().enumerate() {
        let mut snap = snapshot(w);
        // The drivers' gesture rule: the leaf that starts in a tick does not see its gesture.
        if i == 0 {
            snap.gesture = None;
        }
        let world = World::of(&snap, now_ns - start_ns);
        let mut cx = Ctx {
            snapshot: snap,
            goal: TaskGoal {
                stiffness_z_n_per_m: ramp,
                ..*goal0
            },
        };
        let at = |what: &str, e: String, st: &[LeafStatus]| {
            format!(
                "`{}` at tick {i} ({what}) in {world:?} after {st:?}: {e}",
                c.leaf
            )
        };
        if i == 0 {
            let bb_before = bb.clone();
            b.start(&mut cx, &bb, now_ns);
            check_commands(
                c,
                c.contract.on_start,
                &world,
                (goal0, &cx.goal),
                (&bb_before, &bb),
            )
            .map_err(|e| at("start", e, &statuses))?;
        }
        let goal_before = cx.goal;
        let bb_before = bb.clone();
        let status = b.tick(&mut cx, &mut bb, now_ns);
        check_commands(
            c,
            c.contract.on_tick,
            &world,
            (&goal_before, &cx.goal),
            (&bb_before, &bb),
        )
        .map_err(|e| at("tick", e, &statuses))?;
        let a = allowed(c.contract, c.spec.manifest.outcomes, &world, &c.facts, &bb);
        if !a.allows(status) {
            return Err(at(
                "tick",
                format!("returned {status:?}, its contract allows {a:?}"),
                &statuses,
            ));
        }
        statuses.push(status);
        ramp = cx.goal.stiffness_z_n_per_m;
        if status != LeafStatus::Running {
            break;
        }
        now_ns += (dt_s * 1e9) as u64;
    }
    Ok(statuses)
}

/// A small deterministic generator (xorshift64): the same sequences on every run.
struct Rng(u64);
impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

/// Every pair of worlds (with every time step between them), and 300 longer random walks through
/// the table; from every blackboard and both goals. Returns the number of ticks checked.
fn check_leaf(src: &str) -> Result<usize, String> {
    let spec = tree(src)?;
    let l = spec.leaves.first().ok_or("no leaf")?;
    let contract = contract_of(l.manifest.name).ok_or("no contract")?;
    let c = Case {
        leaf: src,
        spec: l,
        contract,
        facts: LeafFacts::of(l),
        priority: if l.choice("priority") == Some("base") {
            Priority::Base
        } else {
            Priority::Arm
        },
    };
    let ws = worlds();
    let mut seqs: Vec<Vec<(W, f64)>> = Vec::new();
    for a in &ws {
        for b in &ws {
            for dt in DT_S {
                seqs.push(vec![(*a, dt), (*b, dt)]);
            }
        }
    }
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for _ in 0..300 {
        let n = 3 + rng.below(6);
        seqs.push(
            (0..n)
                .map(|_| (ws[rng.below(ws.len())], DT_S[rng.below(DT_S.len())]))
                .collect(),
        );
    }
    let mut ticks = 0;
    for bb in blackboards(&spec) {
        for g in goals_before() {
            for s in &seqs {
                ticks += run(&c, s, &bb, &g)?.len();
            }
        }
    }
    Ok(ticks)
}

#[test]
fn every_leaf_in_the_table_stays_within_its_contract() {
    let mut failures = Vec::new();
    for src in LEAVES {
        match check_leaf(src) {
            Ok(ticks) => assert!(ticks > 10_000, "{src}: only {ticks} ticks checked"),
            Err(e) => failures.push(e),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The case issue 17 names: a Clamp that starts when the supervisor is already conjoined.
#[test]
fn clamp_started_while_conjoined_is_allowed_by_its_contract() {
    let conjoined = W {
        mode: Mode::Conjoined(Priority::Arm),
        clamp_closed: true,
        hand_closure: 0.0,
        gesture: None,
        conjoined_end: None,
    };
    let spec = tree(r#"Clamp(name: "l", priority: base)"#).unwrap();
    let l = &spec.leaves[0];
    let c = Case {
        leaf: "Clamp",
        spec: l,
        contract: contract_of("Clamp").unwrap(),
        facts: LeafFacts::of(l),
        priority: Priority::Base,
    };
    let goal = TaskGoal::initial(Se3::identity());
    let statuses = run(
        &c,
        &[(conjoined, 0.01), (conjoined, 0.01)],
        &spec.blackboard(),
        &goal,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(statuses, [LeafStatus::Success]);
}

/// The table covers every leaf of `LEAVES` but the scripted test leaves (whose statuses are their
/// parameters: `verify/tests/model_vs_engine.rs`).
#[test]
fn the_table_has_every_shipped_leaf() {
    for l in mocaman_behaviours::LEAVES {
        let name = l.manifest.name;
        if name == "Script" || name == "ScriptCondition" {
            continue;
        }
        assert!(
            LEAVES.iter().any(|s| s.starts_with(&format!("{name}("))),
            "{name} is not in the table of behaviours/tests/contracts.rs"
        );
    }
}
