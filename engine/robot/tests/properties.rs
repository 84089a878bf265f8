//! Property tests of the rigid-body algorithms on the shipped MOCA model (with its mobile base) and on
//! a fixture with every supported joint type and unaligned axes.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use mocaman_robot::spatial::log3;
use mocaman_robot::{
    Data, Model, RobotConfig, aba, crba, forward_kinematics, forward_kinematics_second_order,
    frame_jacobian, frame_jdot_qd, frame_velocity, generalized_gravity, integrate, load_urdf_file,
    rnea, update_frame_placement,
};
use nalgebra::{DMatrix, DVector, Vector3, Vector6};
use proptest::prelude::*;
use std::path::PathBuf;
use std::sync::OnceLock;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn moca() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        let cfg = RobotConfig::from_file(&root().join("robots/moca/moca.ron"))
            .unwrap_or_else(|e| panic!("{e}"));
        cfg.load_model(&root().join("robots/moca/moca.urdf"))
            .unwrap_or_else(|e| panic!("{e}"))
    })
}

fn mixed() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        load_urdf_file(&root().join("tests/fixtures/urdf/mixed_joints.urdf"), None)
            .unwrap_or_else(|e| panic!("{e}"))
    })
}

fn arm_only() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        load_urdf_file(&root().join("robots/moca/moca.urdf"), None)
            .unwrap_or_else(|e| panic!("{e}"))
    })
}

/// A state with q within the position limits (unbounded: +-pi, base translation: +-3 m).
fn state(model: &'static Model) -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>)> {
    let nv = model.nv();
    let qs: Vec<BoxedStrategy<f64>> = model.joints[1..]
        .iter()
        .map(|j| {
            let (lo, hi) = if j.limits.lower.is_finite() && j.limits.upper.is_finite() {
                (j.limits.lower, j.limits.upper)
            } else if j.kind == mocaman_robot::JointKind::Prismatic {
                (-3.0, 3.0)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            (lo..=hi).boxed()
        })
        .collect();
    (
        qs,
        proptest::collection::vec(-2.0..2.0f64, nv),
        proptest::collection::vec(-5.0..5.0f64, nv),
    )
}

fn close(a: &DVector<f64>, b: &DVector<f64>, tol: f64) -> bool {
    (a - b).amax() <= tol * b.amax().max(1.0)
}

fn mass_matrix_is_spd(model: &Model, q: &[f64]) -> Result<(), TestCaseError> {
    let mut data = Data::new(model);
    let m = crba(model, &mut data, q).clone();
    prop_assert!((&m - m.transpose()).amax() == 0.0, "M not symmetric");
    let eig = m.clone().symmetric_eigen().eigenvalues;
    prop_assert!(eig.min() > 0.0, "M not positive definite: {eig}");
    prop_assert!(m.cholesky().is_some());
    Ok(())
}

fn aba_inverts_rnea(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<(), TestCaseError> {
    let mut data = Data::new(model);
    let tau: Vec<f64> = rnea(model, &mut data, q, qd, qdd).iter().copied().collect();
    let back = aba(model, &mut data, q, qd, &tau).clone();
    prop_assert!(
        close(&back, &DVector::from_column_slice(qdd), 1e-9),
        "aba(rnea(qdd)) = {back} != {qdd:?}"
    );
    Ok(())
}

fn columns_of_m_from_rnea(model: &Model, q: &[f64]) -> Result<(), TestCaseError> {
    let nv = model.nv();
    let mut data = Data::new(model);
    let m = crba(model, &mut data, q).clone();
    let g = generalized_gravity(model, &mut data, q).clone();
    let zero = vec![0.0; nv];
    for i in 0..nv {
        let mut e = vec![0.0; nv];
        e[i] = 1.0;
        let col = rnea(model, &mut data, q, &zero, &e) - &g;
        prop_assert!(close(&col, &m.column(i).into_owned(), 1e-12), "column {i}");
    }
    Ok(())
}

fn finite_differences(
    model: &Model,
    frame: usize,
    q: &[f64],
    qd: &[f64],
) -> Result<(), TestCaseError> {
    let nv = model.nv();
    let h = 1e-6;
    let mut data = Data::new(model);
    let (mut qp, mut qm) = (vec![0.0; nv], vec![0.0; nv]);
    integrate(q, qd, h, &mut qp);
    integrate(q, qd, -h, &mut qm);
    let qdv = DVector::from_column_slice(qd);

    forward_kinematics(model, &mut data, &qp);
    let xp = update_frame_placement(model, &mut data, frame);
    frame_jacobian(model, &mut data, frame);
    let jp = &data.frame_jacobian * &qdv;
    forward_kinematics(model, &mut data, &qm);
    let xm = update_frame_placement(model, &mut data, frame);
    frame_jacobian(model, &mut data, frame);
    let jm = &data.frame_jacobian * &qdv;

    forward_kinematics_second_order(model, &mut data, q, qd, None);
    frame_jacobian(model, &mut data, frame);
    let twist = &data.frame_jacobian * &qdv;
    let jdot_qd = frame_jdot_qd(model, &data, frame);
    let v = frame_velocity(model, &mut data, frame);
    let v = Vector6::new(v.lin.x, v.lin.y, v.lin.z, v.ang.x, v.ang.y, v.ang.z);

    let v_fd = (xp.trans - xm.trans) / (2.0 * h);
    let w_fd = log3(&(xp.rot * xm.rot.transpose())) / (2.0 * h);
    let fd = Vector6::new(v_fd.x, v_fd.y, v_fd.z, w_fd.x, w_fd.y, w_fd.z);
    let tw = Vector6::from_iterator(twist.iter().copied());
    prop_assert!(
        (fd - tw).amax() < 1e-6 * tw.amax().max(1.0),
        "J qd {tw} vs finite difference {fd}"
    );
    prop_assert!(
        (v - tw).amax() < 1e-9 * tw.amax().max(1.0),
        "the forward pass's frame velocity {v} vs J qd {tw}"
    );
    let acc_fd = (jp - jm) / (2.0 * h);
    let acc = Vector6::from_iterator(acc_fd.iter().copied());
    prop_assert!(
        (acc - jdot_qd).amax() < 1e-5 * jdot_qd.amax().max(1.0),
        "Jdot qd {jdot_qd} vs {acc}"
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn moca_mass_matrix_spd((q, _qd, _qdd) in state(moca())) { mass_matrix_is_spd(moca(), &q)?; }

    #[test]
    fn mixed_mass_matrix_spd((q, _qd, _qdd) in state(mixed())) { mass_matrix_is_spd(mixed(), &q)?; }

    #[test]
    fn moca_aba_inverts_rnea((q, qd, qdd) in state(moca())) { aba_inverts_rnea(moca(), &q, &qd, &qdd)?; }

    #[test]
    fn mixed_aba_inverts_rnea((q, qd, qdd) in state(mixed())) { aba_inverts_rnea(mixed(), &q, &qd, &qdd)?; }

    #[test]
    fn moca_columns_of_m((q, _qd, _qdd) in state(moca())) { columns_of_m_from_rnea(moca(), &q)?; }

    #[test]
    fn mixed_columns_of_m((q, _qd, _qdd) in state(mixed())) { columns_of_m_from_rnea(mixed(), &q)?; }

    #[test]
    fn moca_jacobian_and_drift_match_finite_differences((q, qd, _qdd) in state(moca())) {
        for name in ["moca_ee", "moca_ft_sensor", "panda_link4"] {
            let frame = moca().frame_id(name).map_err(|e| TestCaseError::fail(e.to_string()))?;
            finite_differences(moca(), frame, &q, &qd)?;
        }
    }

    #[test]
    fn mixed_jacobian_and_drift_match_finite_differences((q, qd, _qdd) in state(mixed())) {
        for name in ["tip", "bracket"] {
            let frame = mixed().frame_id(name).map_err(|e| TestCaseError::fail(e.to_string()))?;
            finite_differences(mixed(), frame, &q, &qd)?;
        }
    }
}

/// docs/spec.md §Panda: the flange (panda_link8) in the arm base at q = 0 and at the ready pose.
#[test]
fn spec_fk_check_poses() {
    let model = arm_only();
    let flange = model
        .frame_id("panda_link8")
        .unwrap_or_else(|e| panic!("{e}"));
    let pi = std::f64::consts::PI;
    let cases = [
        ([0.0; 7], Vector3::new(0.088, 0.0, 0.926), 1e-12),
        (
            [
                0.0,
                -pi / 4.0,
                0.0,
                -3.0 * pi / 4.0,
                0.0,
                pi / 2.0,
                pi / 4.0,
            ],
            Vector3::new(0.3069, 0.0, 0.5903),
            5e-5,
        ),
    ];
    let mut data = Data::new(model);
    for (q, expected, tol) in cases {
        forward_kinematics(model, &mut data, &q);
        let x = update_frame_placement(model, &mut data, flange);
        assert!(
            (x.trans - expected).amax() < tol,
            "q = {q:?}: flange at {}, expected {expected}",
            x.trans
        );
    }
    // With the base: the same flange pose, moved by the mount and the base pose.
    let m = moca();
    let flange = m.frame_id("panda_link8").unwrap_or_else(|e| panic!("{e}"));
    let mut data = Data::new(m);
    let q = [1.0, -0.5, pi / 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    forward_kinematics(m, &mut data, &q);
    let x = update_frame_placement(m, &mut data, flange);
    // Base at (1, -0.5) rotated by 90 deg: the mount (0.2, 0, 0.4) + (0.088, 0, 0.926) turns to +y.
    assert!(
        (x.trans - Vector3::new(1.0, -0.5 + 0.288, 1.326)).amax() < 1e-12,
        "{}",
        x.trans
    );
}

/// The Jacobian's base columns: x and y translate the EE, yaw turns it about the base axis.
#[test]
fn base_columns_of_the_whole_body_jacobian() {
    let m = moca();
    let ee = m.frame_id("moca_ee").unwrap_or_else(|e| panic!("{e}"));
    let mut data = Data::new(m);
    let q = [0.3, 0.2, 0.4, 0.1, -0.3, 0.2, -1.8, 0.1, 1.5, 0.7];
    forward_kinematics(m, &mut data, &q);
    frame_jacobian(m, &mut data, ee);
    let p = data.world_from_frame[ee].trans;
    let j: DMatrix<f64> = DMatrix::from_iterator(6, m.nv(), data.frame_jacobian.iter().copied());
    let col = |i: usize| Vector6::from_iterator(j.column(i).iter().copied());
    assert_eq!(col(0), Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0));
    assert_eq!(col(1), Vector6::new(0.0, 1.0, 0.0, 0.0, 0.0, 0.0));
    let r = Vector3::new(p.x - 0.3, p.y - 0.2, 0.0);
    let expected = Vector3::z().cross(&r);
    assert!((col(2) - Vector6::new(expected.x, expected.y, 0.0, 0.0, 0.0, 1.0)).amax() < 1e-12);
}

/// Total mass: chassis 125 + panda_link0 1.94 + Gaz links 16.06 + interface 0.47 + hand 0.5 kg.
#[test]
fn moca_total_mass() {
    let expected = 125.0 + 1.94 + 16.062132 + 0.47 + 0.5;
    assert!(
        (moca().total_mass() - expected).abs() < 1e-9,
        "{}",
        moca().total_mass()
    );
}
