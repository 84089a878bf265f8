//! Architecture invariant: `step` allocates nothing in our code after warm-up. The closed-form path
//! (no limit active) is checked to allocate zero; the QP path's allocations, all inside clarabel's
//! `solve`, are measured and bounded here, and documented in docs/controller.md.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests

mod common;

use common::*;
use mocaman_control::*;
use mocaman_testkit::{CountingAllocator, allocations_during};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn step_allocations() {
    let mut c = controller();
    let pose = ee_pose(&c, &READY);
    let inp = input(READY, [0.0; 10], goal_at(pose, Preset::Autonomous));
    // Warm-up: the first QP solve builds the solver (a one-time allocation).
    c.set_force_qp(true);
    c.step(&inp);
    c.set_force_qp(false);
    c.step(&inp);
    let closed = allocations_during(|| {
        for _ in 0..1000 {
            let cmd = c.step(&inp);
            assert_eq!(cmd.status, StepStatus::ClosedForm);
        }
    });
    assert_eq!(closed, 0, "allocations in 1000 closed-form steps");
    c.set_force_qp(true);
    let mut iterations = 0;
    let qp = allocations_during(|| {
        for _ in 0..100 {
            if let StepStatus::Qp { iterations: it } = c.step(&inp).status {
                iterations += it;
            }
        }
    });
    let per_solve = qp as f64 / 100.0;
    println!(
        "clarabel: {per_solve} allocations per solve ({} iterations per solve)",
        iterations as f64 / 100.0
    );
    // Measured: clarabel allocates in `solve` (its timers and per-solve bookkeeping); a bound, so that
    // a change on either side shows.
    assert!(
        per_solve <= 1.0,
        "{per_solve} allocations per QP step (measured: 1)"
    );
}

/// Along an arm-priority step of the goal (the joint and torque limits binding), the only
/// allocations are clarabel's, one per tick it solves: the active-set path allocates nothing.
#[test]
fn the_active_set_path_allocates_nothing() {
    let mut c = controller();
    let mut plant = Plant::new(READY);
    let ee = c.ee_frame();
    let mut target = ee_pose(&c, &READY);
    target.trans += nalgebra::Vector3::new(0.3, 0.1, 0.0);
    let goal = goal_at(target, Preset::ArmPriority);
    for _ in 0..200 {
        let cmd = c.step(&input(plant.q, plant.qd, goal));
        plant.step(&cmd, ee, &[0.0; 6]);
    }
    let (mut fast, mut qp, mut allocations) = (0usize, 0usize, 0u64);
    for _ in 0..2000 {
        let inp = input(plant.q, plant.qd, goal);
        let mut cmd = None;
        // Only the controller's step is counted (the test plant allocates).
        allocations += allocations_during(|| cmd = Some(c.step(&inp))) as u64;
        let Some(cmd) = cmd else { continue };
        match cmd.status {
            StepStatus::ActiveSet { .. } | StepStatus::Extended { .. } => fast += 1,
            StepStatus::Qp { .. } => qp += 1,
            _ => {}
        }
        plant.step(&cmd, ee, &[0.0; 6]);
    }
    println!("active set {fast}, clarabel {qp}, allocations {allocations}");
    assert!(fast >= 100, "the active-set path answered {fast} ticks");
    assert!(
        allocations as usize <= qp,
        "{allocations} allocations in 2000 ticks with {qp} clarabel solves"
    );
}

/// The extended active-set path (cones, many limits, relaxed rows) allocates nothing: along an
/// arm-priority step with jumps of the previous torque (the torque rate binds on every joint at
/// once, the task relaxes, the base's acceleration cone binds), every tick it answers is counted.
#[test]
fn the_extended_path_allocates_nothing() {
    let mut c = controller();
    let mut plant = Plant::new(READY);
    let ee = c.ee_frame();
    let mut target = ee_pose(&c, &READY);
    target.trans += nalgebra::Vector3::new(0.3, 0.1, 0.0);
    target.rot =
        mocaman_robot::spatial::rot_about_axis(&nalgebra::Vector3::new(0.0, 0.0, 1.0), 0.4)
            * target.rot;
    let goal = goal_at(target, Preset::ArmPriority);
    // Warm-up: clarabel built.
    c.set_force_qp(true);
    c.step(&input(plant.q, plant.qd, goal));
    c.set_force_qp(false);
    let (mut extended, mut allocations) = (0usize, 0u64);
    for k in 0..4000 {
        if k % 500 == 250 {
            c.set_previous_torque([3.0, -3.0, 3.0, -3.0, 1.0, -1.0, 1.0]);
        }
        let inp = input(plant.q, plant.qd, goal);
        let mut cmd = None;
        let n = allocations_during(|| cmd = Some(c.step(&inp))) as u64;
        let Some(cmd) = cmd else { continue };
        if let StepStatus::Extended { .. } = cmd.status {
            extended += 1;
            allocations += n;
        }
        plant.step(&cmd, ee, &[0.0; 6]);
    }
    println!("extended {extended} ticks, allocations on them {allocations}");
    assert!(
        extended >= 100,
        "the extended path answered {extended} ticks"
    );
    assert_eq!(allocations, 0, "allocations on {extended} extended ticks");
}
