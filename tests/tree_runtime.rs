//! The shipped tasks driven end to end through the real behaviours and the real safety supervisor,
//! in the ideal world of `mocaman_behaviours::ideal` (the EE follows its reference exactly) with a
//! worker who reacts to the robot. Also: a tick does not allocate.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_behaviours::ideal::{Act, IdealWorld, MS, Step, When};
use mocaman_behaviours::{HandCommand, MotionGoal, Registry};
use mocaman_human::Gesture;
use mocaman_safety::{Mode, Priority};
use mocaman_testkit::{CountingAllocator, allocations_during};
use mocaman_tree::{Status, load_file};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

struct World {
    w: IdealWorld,
    max_tick_allocs: usize,
}

impl std::ops::Deref for World {
    type Target = IdealWorld;
    fn deref(&self) -> &IdealWorld {
        &self.w
    }
}

impl World {
    fn new(task: &str) -> Self {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tasks")
            .join(task);
        let spec = load_file(&path, &Registry)
            .map_err(|d| format!("{d:?}"))
            .unwrap();
        Self {
            w: IdealWorld::new(spec).unwrap(),
            max_tick_allocs: 0,
        }
    }
    fn run(&mut self, script: &[Step], limit_s: f64) -> Status {
        let mut max = 0;
        let s = self.w.run(script, limit_s, &mut |tick| {
            max = max.max(allocations_during(tick));
        });
        self.max_tick_allocs = self.max_tick_allocs.max(max);
        s
    }
}

fn carry_script() -> Vec<Step> {
    mocaman_behaviours::ideal::co_carry_worker()
}

#[test]
fn co_carry_runs_phases_a_to_f() {
    let mut w = World::new("co_carry.ron");
    let status = w.run(&carry_script(), 60.0);
    let log = w.log.join("\n");
    assert_eq!(status, Status::Success, "{log}");
    // The priority switched to base for the carry and K_z is back at 300 N/m, hand open.
    assert!(log.contains("mode Conjoined(Base)"), "{log}");
    let kz = |w: &World| w.cx.goal.stiffness_z_n_per_m.map(|r| r.at(w.now));
    assert_eq!(kz(&w), Some(300.0));
    assert_eq!(w.cx.goal.hand, HandCommand::Open);
    // Unclamping ends conjoined mode, holds 3 s, and the task succeeds once autonomous.
    let opened = w
        .log
        .iter()
        .position(|l| l.contains("Clamp(false)"))
        .unwrap();
    assert!(w.log[opened + 1].contains("mode Hold"), "{log}");
    assert!(w.log[opened + 2].contains("mode Autonomous"), "{log}");
    let t = |l: &str| l.split(' ').next().unwrap().parse::<f64>().unwrap();
    assert!(
        t(&w.log[opened + 2]) - t(&w.log[opened]) >= 3.0 - 1e-9,
        "{log}"
    );
    assert_eq!(w.max_tick_allocs, 0, "a tick allocated");
}

#[test]
fn co_carry_stiffness_rises_while_holding() {
    let mut w = World::new("co_carry.ron");
    let mut script = carry_script();
    script.truncate(4); // stop after the wave: the case is held, base priority
    let status = w.run(&script, 20.0);
    assert_eq!(status, Status::Running);
    assert_eq!(
        w.cx.goal.stiffness_z_n_per_m.map(|r| r.at(w.now)),
        Some(1800.0)
    );
    assert_eq!(w.cx.goal.hand, HandCommand::Close);
    assert_eq!(w.cx.snapshot.mode, Mode::Conjoined(Priority::Base));
    assert_eq!(w.cx.goal.motion, MotionGoal::Follow);
}

#[test]
fn co_drill_runs() {
    let mut w = World::new("co_drill.ron");
    let script = vec![
        (When::At(500 * MS), 0, Act::Gesture(Gesture::DoubleTap)),
        (When::NearWrist, 500, Act::Clamp(true)),
        (When::Conjoined(None), 1000, Act::Gesture(Gesture::Fist)),
        (When::HandClosed, 5000, Act::Gesture(Gesture::Fist)),
        (When::HandOpen, 1000, Act::Clamp(false)),
    ];
    let status = w.run(&script, 60.0);
    let log = w.log.join("\n");
    assert_eq!(status, Status::Success, "{log}");
    assert!(
        !log.contains("Conjoined(Base)"),
        "the drill task stays in arm priority:\n{log}"
    );
    assert_eq!(w.max_tick_allocs, 0);
}

#[test]
fn co_carry_fails_when_the_clamp_opens_mid_carry() {
    let mut w = World::new("co_carry.ron");
    let mut script = carry_script();
    script.truncate(4);
    script.push((
        When::Conjoined(Some(Priority::Base)),
        1000,
        Act::Clamp(false),
    ));
    let status = w.run(&script, 30.0);
    let log = w.log.join("\n");
    assert_eq!(status, Status::Failure, "{log}");
    assert!(log.contains("follow_carry: left conjoined mode"), "{log}");
}

#[test]
fn co_carry_recover_resumes_after_the_clamp_opens_mid_carry() {
    let mut w = World::new("co_carry_recover.ron");
    let mut script = carry_script();
    script.truncate(4);
    script.extend([
        // The clamp lets go during the carry.
        (
            When::Conjoined(Some(Priority::Base)),
            1000,
            Act::Clamp(false),
        ),
        // After the 3 s hold MOCA re-approaches; the worker clamps again.
        (When::Autonomous, 1000, Act::Clamp(true)),
        // The carry resumes with base priority (reach and lift are not repeated); release, unclamp.
        (
            When::Conjoined(Some(Priority::Base)),
            2000,
            Act::Gesture(Gesture::Fist),
        ),
        (When::HandOpen, 1000, Act::Clamp(false)),
    ]);
    let status = w.run(&script, 90.0);
    let log = w.log.join("\n");
    if std::env::var_os("MOCAMAN_SHOW_LOG").is_some() {
        eprintln!("{log}");
    }
    assert_eq!(status, Status::Success, "{log}");
    // Conjoined twice, the grasp not repeated (one fist before the accident, one after).
    assert_eq!(
        w.log
            .iter()
            .filter(|l| l.contains("mode Conjoined(Arm)"))
            .count(),
        2,
        "{log}"
    );
    assert_eq!(w.max_tick_allocs, 0);
}
