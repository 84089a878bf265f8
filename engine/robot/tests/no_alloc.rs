//! Architecture invariant: after `Data::new`, no algorithm allocates. A counting global allocator
//! counts the allocations made by this thread while each algorithm runs.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use mocaman_robot::{
    Data, RobotConfig, aba, crba, forward_kinematics, forward_kinematics_second_order,
    frame_jacobian, frame_jdot_qd, generalized_gravity, integrate, nonlinear_effects, rnea,
    update_frame_placement, update_frame_placements,
};
use mocaman_testkit::{CountingAllocator, allocations_during};
use std::path::PathBuf;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// One algorithm call on the workspace.
type Algorithm<'a> = dyn FnMut(&mut Data) + 'a;

#[test]
fn no_algorithm_allocates_after_setup() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cfg = RobotConfig::from_file(&root.join("robots/moca/moca.ron")).unwrap();
    let model = cfg.load_model(&root.join("robots/moca/moca.urdf")).unwrap();
    let ee = model.frame_id("moca_ee").unwrap();
    let mut data = Data::new(&model);
    let q = [0.1, -0.2, 0.3, 0.2, -0.4, 0.1, -2.0, 0.3, 1.6, 0.5];
    let qd = [0.2, 0.1, -0.3, 0.5, -0.2, 0.4, 0.1, -0.6, 0.3, 0.2];
    let qdd = [1.0, -0.5, 0.2, 0.3, 0.1, -0.4, 0.6, 0.2, -0.1, 0.5];
    let mut q_next = [0.0; 10];
    let algorithms: [(&str, &mut Algorithm); 12] = [
        ("forward_kinematics", &mut |d| {
            forward_kinematics(&model, d, &q)
        }),
        ("forward_kinematics_second_order", &mut |d| {
            forward_kinematics_second_order(&model, d, &q, &qd, None)
        }),
        ("update_frame_placement", &mut |d| {
            update_frame_placement(&model, d, ee);
        }),
        ("update_frame_placements", &mut |d| {
            update_frame_placements(&model, d)
        }),
        ("frame_jacobian", &mut |d| frame_jacobian(&model, d, ee)),
        ("frame_jdot_qd", &mut |d| {
            std::hint::black_box(frame_jdot_qd(&model, d, ee));
        }),
        ("crba", &mut |d| {
            crba(&model, d, &q);
        }),
        ("rnea", &mut |d| {
            rnea(&model, d, &q, &qd, &qdd);
        }),
        ("nonlinear_effects", &mut |d| {
            nonlinear_effects(&model, d, &q, &qd);
        }),
        ("generalized_gravity", &mut |d| {
            generalized_gravity(&model, d, &q);
        }),
        ("aba", &mut |d| {
            aba(&model, d, &q, &qd, &qdd);
        }),
        ("integrate", &mut |_| integrate(&q, &qd, 1e-3, &mut q_next)),
    ];
    let mut counts = Vec::new();
    for (name, f) in algorithms {
        let n = allocations_during(|| {
            for _ in 0..10 {
                f(&mut data);
            }
        });
        counts.push((name, n));
    }
    let offenders: Vec<_> = counts.iter().filter(|(_, n)| *n > 0).collect();
    assert!(
        offenders.is_empty(),
        "allocations per 10 calls: {offenders:?}"
    );
    // The counter itself works: building a Data allocates.
    assert!(allocations_during(|| drop(Data::new(&model))) > 0);
}
