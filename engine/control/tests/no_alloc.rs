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
