//! The cycle's one forward-kinematics pass: what `forward_kinematics` computed before the step
//! (for the admittance interface and the supervisor) is what the step uses, and a step never uses
//! a pass of another state or one an earlier step has used (its algorithms overwrite the
//! velocities and accelerations).

#![allow(clippy::unwrap_used)]

mod common;
use common::*;
use mocaman_control::*;

/// A moving state near the ready pose: tick `k` of a slow sway.
fn state(k: usize) -> ([f64; 10], [f64; 10]) {
    let mut q = READY;
    let mut qd = [0.0; 10];
    for i in 0..10 {
        let w = 0.7 + 0.13 * i as f64;
        let t = k as f64 * 1e-3;
        q[i] += 0.05 * (w * t).sin();
        qd[i] = 0.05 * w * (w * t).cos() + 0.02;
    }
    (q, qd)
}

fn goal(c: &WholeBodyController) -> Goal {
    let mut pose = ee_pose(c, &READY);
    pose.trans.x += 0.05;
    goal_at(pose, Preset::ArmPriority)
}

#[test]
fn the_step_uses_the_cycles_pass_and_only_at_its_state() {
    // Reference: a controller that runs its own pass in every step.
    let mut own = controller();
    let mut shared = controller();
    let g = goal(&own);
    for k in 0..200 {
        let (q, qd) = state(k);
        // Tick k % 4 == 2 steps twice at one state (as `act` and then `stop` would).
        let steps = if k % 4 == 2 { 2 } else { 1 };
        match k % 4 {
            // The cycle's pass at this state, then the step: it uses the pass.
            0 | 2 => shared.forward_kinematics(&q, &qd),
            // A pass at another state: the step must run its own.
            1 => {
                let (q1, qd1) = state(k + 1000);
                shared.forward_kinematics(&q1, &qd1);
            }
            _ => {}
        }
        for s in 0..steps {
            let expected = own.step(&input(q, qd, g));
            let got = shared.step(&input(q, qd, g));
            assert_eq!(
                got.arm_torque_nm, expected.arm_torque_nm,
                "tick {k}, step {s}"
            );
            assert_eq!(got.base_twist, expected.base_twist, "tick {k}, step {s}");
        }
        // The frames read from the pass are the model's placements at q.
        shared.forward_kinematics(&q, &qd);
        let ee = shared.world_from_frame(shared.ee_frame());
        let want = ee_pose(&shared, &q);
        assert_eq!((ee.trans, ee.rot), (want.trans, want.rot), "tick {k}");
    }
}
