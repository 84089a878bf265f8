//! The admittance interface: wrench transform, compensation, model response, integration.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use mocaman_human::{AdmittanceConfig, AdmittanceFault, AdmittanceInterface};
use mocaman_robot::Se3;
use mocaman_robot::spatial::rot_about_axis;
use nalgebra::{Vector3, Vector6};
use proptest::prelude::*;

const DT: f64 = 1e-3;

/// No payload, no deadband, no filtering: the transform and the model alone.
fn bare() -> AdmittanceConfig {
    AdmittanceConfig {
        payload_mass_kg: 0.0,
        deadband_force_n: 0.0,
        deadband_moment_nm: 0.0,
        filter_cutoff_hz: 1e6,
        ..AdmittanceConfig::default()
    }
}

fn wrench_at_ee(config: AdmittanceConfig, raw: [f64; 6], world_from_ee: &Se3) -> Vector6<f64> {
    let mut a = AdmittanceInterface::new(config);
    a.step(&raw, world_from_ee, DT).unwrap().wrench_ee_world
}

#[test]
fn zero_offset_is_the_identity() {
    let c = AdmittanceConfig {
        ee_from_sensor_xyz_m: [0.0; 3],
        ..bare()
    };
    let raw = [1.0, -2.0, 3.0, 0.1, 0.2, -0.3];
    let w = wrench_at_ee(c, raw, &Se3::identity());
    assert!((w - Vector6::from_column_slice(&raw)).amax() < 1e-15, "{w}");
}

#[test]
fn a_force_at_the_offset_gives_the_expected_moment() {
    // Sensor 0.21 m along the EE's -y; 10 N along z at the sensor: m_EE = r x f = (-2.1, 0, 0) N m.
    let w = wrench_at_ee(bare(), [0.0, 0.0, 10.0, 0.0, 0.0, 0.0], &Se3::identity());
    assert!(
        (w - Vector6::new(0.0, 0.0, 10.0, -2.1, 0.0, 0.0)).amax() < 1e-12,
        "{w}"
    );
    // 5 N along x: r x f = (0, 0, 0.21 * 5) = (0, 0, 1.05).
    let w = wrench_at_ee(bare(), [5.0, 0.0, 0.0, 0.0, 0.0, 0.0], &Se3::identity());
    assert!(
        (w - Vector6::new(5.0, 0.0, 0.0, 0.0, 0.0, 1.05)).amax() < 1e-12,
        "{w}"
    );
    // A rotated sensor (90 deg about the EE's z): its x is the EE's y.
    let c = AdmittanceConfig {
        ee_from_sensor_xyz_m: [0.0; 3],
        ee_from_sensor_rpy_rad: [0.0, 0.0, std::f64::consts::FRAC_PI_2],
        ..bare()
    };
    let w = wrench_at_ee(c, [2.0, 0.0, 0.0, 0.0, 0.0, 0.3], &Se3::identity());
    assert!(
        (w - Vector6::new(0.0, 2.0, 0.0, 0.0, 0.0, 0.3)).amax() < 1e-12,
        "{w}"
    );
    // The EE rotated in the world: the wrench is reported world-aligned.
    let world_from_ee = Se3 {
        rot: rot_about_axis(&Vector3::x(), std::f64::consts::PI),
        trans: Vector3::new(1.0, 2.0, 3.0),
    };
    let w = wrench_at_ee(bare(), [0.0, 0.0, 10.0, 0.0, 0.0, 0.0], &world_from_ee);
    assert!(
        (w - Vector6::new(0.0, 0.0, -10.0, -2.1, 0.0, 0.0)).amax() < 1e-12,
        "{w}"
    );
}

proptest! {
    /// After a tare in one orientation, the payload's weight is removed in every orientation.
    #[test]
    fn tare_and_weight_compensation_cancel_in_any_orientation(
        bias in proptest::collection::vec(-5.0..5.0f64, 6),
        axis0 in (-1.0..1.0f64, -1.0..1.0f64, 0.1..1.0f64), angle0 in -3.0..3.0f64,
        axis1 in (-1.0..1.0f64, -1.0..1.0f64, 0.1..1.0f64), angle1 in -3.0..3.0f64,
    ) {
        let c = AdmittanceConfig { deadband_force_n: 0.0, deadband_moment_nm: 0.0, ..AdmittanceConfig::default() };
        let mut a = AdmittanceInterface::new(c);
        let pose = |ax: (f64, f64, f64), ang: f64| Se3 {
            rot: rot_about_axis(&Vector3::new(ax.0, ax.1, ax.2).normalize(), ang),
            trans: Vector3::zeros(),
        };
        let ee_from_sensor = a.config().ee_from_sensor();
        let raw_at = |a: &AdmittanceInterface, x: &Se3| {
            let w = Vector6::from_column_slice(&bias) + a.payload_weight(&(x.rot * ee_from_sensor.rot));
            [w[0], w[1], w[2], w[3], w[4], w[5]]
        };
        let x0 = pose(axis0, angle0);
        a.tare(&raw_at(&a, &x0), &x0).unwrap();
        let x1 = pose(axis1, angle1);
        let out = a.step(&raw_at(&a, &x1), &x1, DT).unwrap();
        prop_assert!(out.wrench_sensor.amax() < 1e-12, "{}", out.wrench_sensor);
        // The weight itself is 0.47 kg * 9.81 m/s^2.
        let w = a.payload_weight(&x1.rot);
        prop_assert!((Vector3::new(w[0], w[1], w[2]).norm() - 0.47 * 9.81).abs() < 1e-12);
    }
}

/// Velocity along axis `i` for a constant EE wrench `f` held from t = 0, one value per step (the
/// paper's form: sensor and centre of compliance at the EE).
fn response(i: usize, f: f64, seconds: f64) -> Vec<(f64, f64)> {
    let mut a = AdmittanceInterface::new(AdmittanceConfig {
        ee_from_sensor_xyz_m: [0.0; 3],
        ee_from_compliance_centre_xyz_m: [0.0; 3],
        ..bare()
    });
    a.start(&Se3::identity());
    let mut raw = [0.0; 6];
    raw[i] = f;
    let mut out = Vec::new();
    let n = (seconds / DT).round() as usize;
    for k in 1..=n {
        let o = a.step(&raw, &Se3::identity(), DT).unwrap();
        let pos = if i < 3 {
            o.world_from_ee_desired.trans[i]
        } else {
            f64::NAN
        };
        out.push((k as f64 * DT, o.twist[i]));
        if k == n && i < 3 {
            out.push((f64::INFINITY, pos));
        }
    }
    out
}

#[test]
fn step_response_has_the_papers_time_constant_and_speed() {
    // A_d = 3 kg, D_d = 20 N s/m: tau = 0.15 s; 10 N gives 0.5 m/s.
    let r = response(0, 10.0, 1.5);
    let v = |t: f64| r[(t / DT).round() as usize - 1].1;
    assert!(
        (v(0.15) - 0.5 * (1.0 - (-1.0f64).exp())).abs() < 1e-9,
        "v(tau) = {}",
        v(0.15)
    );
    assert!((v(1.5) - 0.5).abs() < 1e-4, "steady state {}", v(1.5));
    // The desired position is the integral of the velocity: x(t) = v (t - tau (1 - e^(-t/tau))).
    let x = r.last().unwrap().1;
    let expected = 0.5 * (1.5 - 0.15 * (1.0 - (-10.0f64).exp()));
    assert!((x - expected).abs() < 1e-3, "x = {x}, expected {expected}");
    // Rotation: A = 0.1 kg m^2, D = 0.5 N m s/rad: tau = 0.2 s; 0.1 N m gives 0.2 rad/s.
    let r = response(5, 0.1, 2.0);
    let w = |t: f64| r[(t / DT).round() as usize - 1].1;
    assert!(
        (w(0.2) - 0.2 * (1.0 - (-1.0f64).exp())).abs() < 1e-9,
        "w(tau) = {}",
        w(0.2)
    );
    assert!((w(2.0) - 0.2).abs() < 1e-5);
}

/// The EE `world_from_ee` of the tests below: the co-carry pose, z down, turned -45 degrees.
fn carry_pose() -> Se3 {
    Se3::from_xyz_rpy(
        &Vector3::new(0.9, -0.1, 0.95),
        &Vector3::new(std::f64::consts::PI, 0.0, -std::f64::consts::FRAC_PI_4),
    )
}

#[test]
fn a_pull_at_the_clamp_translates_what_the_worker_holds() {
    // The default centre of compliance is the sensor (the clamp): a pure force there moves the
    // desired EE without turning it, at F / D_d, the EE and the centre as one rigid body.
    let x0 = carry_pose();
    let mut a = AdmittanceInterface::new(bare());
    a.start(&x0);
    let f_world = Vector3::new(6.0, 0.0, 0.0);
    let f_sensor = (x0.rot * a.config().ee_from_sensor().rot).transpose() * f_world;
    let raw = [f_sensor.x, f_sensor.y, f_sensor.z, 0.0, 0.0, 0.0];
    for _ in 0..2000 {
        a.step(&raw, &x0, DT).unwrap();
    }
    let o = a.output();
    assert!(
        (o.world_from_ee_desired.rot - x0.rot).amax() < 1e-12,
        "{:?}",
        o.world_from_ee_desired.rot
    );
    assert!((o.twist[0] - 6.0 / 20.0).abs() < 1e-4, "{:?}", o.twist);
    assert!(o.twist.fixed_rows::<3>(3).amax() < 1e-12, "{:?}", o.twist);
    // The paper's form (the centre at the EE): the same pull is a moment about the EE, r x f
    // = 0.21 m x 6 N, and turns it (the swing a walking worker felt).
    let mut paper = AdmittanceInterface::new(AdmittanceConfig {
        ee_from_compliance_centre_xyz_m: [0.0; 3],
        ..bare()
    });
    paper.start(&x0);
    for _ in 0..2000 {
        paper.step(&raw, &x0, DT).unwrap();
    }
    let w = paper.output().twist;
    // (5 N m s/rad worth of moment: the angular speed saturates at 1 rad/s.)
    assert!(w[5].abs() > 0.99, "the paper's form turns: {w:?}");
}

#[test]
fn the_desired_twist_is_the_derivative_of_the_desired_pose() {
    // A force and a moment off the centre: the EE's twist is the rigid body's through the centre.
    let x0 = carry_pose();
    let mut a = AdmittanceInterface::new(bare());
    a.start(&x0);
    let raw = [2.0, -3.0, 1.0, 0.05, -0.02, 0.08];
    let mut last = *a.output();
    for k in 0..1500 {
        let o = *a.step(&raw, &x0, DT).unwrap();
        if k > 0 {
            let dv = (o.world_from_ee_desired.trans - last.world_from_ee_desired.trans) / DT;
            let dw = mocaman_robot::spatial::log3(
                &(o.world_from_ee_desired.rot * last.world_from_ee_desired.rot.transpose()),
            ) / DT;
            // The pose moves with this step's twist (the integration is explicit in the twist).
            for i in 0..3 {
                assert!(
                    (dv[i] - o.twist[i]).abs() < 2e-3 * (1.0 + o.twist[i].abs()),
                    "{k}: {dv} vs {}",
                    o.twist
                );
                assert!(
                    (dw[i] - o.twist[3 + i]).abs() < 1e-6,
                    "{k}: {dw} vs {}",
                    o.twist
                );
            }
        }
        last = o;
    }
}

#[test]
fn a_tare_beyond_its_bound_is_refused_and_the_bias_stays() {
    let x0 = carry_pose();
    let mut a = AdmittanceInterface::new(AdmittanceConfig::default());
    let rest = [1.5, -0.7, 3.0, 0.05, 0.02, -0.01]; // the sensor's own bias (and the payload)
    let weight = a.payload_weight(&(x0.rot * a.config().ee_from_sensor().rot));
    let raw_at = |extra: [f64; 6]| {
        let mut r = [0.0; 6];
        for i in 0..6 {
            r[i] = rest[i] + weight[i] + extra[i];
        }
        r
    };
    a.tare_reference(&raw_at([0.0; 6]), &x0).unwrap();
    // Drift of 2 N: taken.
    a.tare(&raw_at([2.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &x0)
        .unwrap();
    assert!((a.bias_from_reference().0 - 2.0).abs() < 1e-12);
    // The worker pulls 12 N while clamping: refused (12 N from the reference), the bias stays,
    // the pull reads as a pull.
    let pull = [0.0, 12.0, 0.0, 0.0, 0.0, 0.0];
    match a.tare(&raw_at(pull), &x0) {
        Err(AdmittanceFault::TareRefused { force_n, .. }) => {
            assert!((force_n - 12.0).abs() < 1e-9, "{force_n}")
        }
        other => panic!("{other:?}"),
    }
    assert!((a.bias_from_reference().0 - 2.0).abs() < 1e-12);
    let o = a.step(&raw_at(pull), &x0, DT).unwrap();
    assert!(
        (o.wrench_sensor[1] - 12.0).abs() < 1e-9,
        "{}",
        o.wrench_sensor
    );
    assert!(
        (o.wrench_sensor[0] + 2.0).abs() < 1e-9,
        "{}",
        o.wrench_sensor
    );
    // A moment of 0.6 N m is refused too (bound 0.5 N m).
    let twist = [0.0, 0.0, 0.0, 0.0, 0.0, 0.6];
    assert!(matches!(
        a.tare(&raw_at(twist), &x0),
        Err(AdmittanceFault::TareRefused { .. })
    ));
    // Without a reference the first tare becomes it, whatever it reads.
    let mut b = AdmittanceInterface::new(AdmittanceConfig::default());
    b.tare(&raw_at([30.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &x0)
        .unwrap();
    assert_eq!(b.bias_from_reference(), (0.0, 0.0));
}

#[test]
fn rotation_integrates_on_so3() {
    let mut a = AdmittanceInterface::new(AdmittanceConfig {
        ee_from_sensor_xyz_m: [0.0; 3],
        max_angular_speed_rad_per_s: 0.2,
        ..bare()
    });
    a.start(&Se3::identity());
    // A large moment about z saturates the angular speed at 0.2 rad/s: after 5 s, 1 rad about z.
    for _ in 0..5000 {
        a.step(&[0.0, 0.0, 0.0, 0.0, 0.0, 5.0], &Se3::identity(), DT)
            .unwrap();
    }
    let r = a.output().world_from_ee_desired.rot;
    assert!((r.transpose() * r - nalgebra::Matrix3::identity()).amax() < 1e-12);
    let angle = r[(1, 0)].atan2(r[(0, 0)]);
    // The speed ramps up with tau = 0.2 s before saturating: a little less than 1 rad.
    assert!(angle > 0.95 && angle < 1.0, "{angle}");
}

#[test]
fn start_does_not_jump_and_speeds_saturate() {
    let mut a = AdmittanceInterface::new(bare());
    let x = Se3::from_xyz_rpy(&Vector3::new(0.5, -0.2, 1.0), &Vector3::new(0.1, 0.2, 0.3));
    a.step(&[0.0; 6], &x, DT).unwrap();
    a.start(&x);
    assert_eq!(a.output().world_from_ee_desired, x);
    let o = a.step(&[0.0; 6], &x, DT).unwrap();
    assert!((o.world_from_ee_desired.trans - x.trans).norm() < 1e-15);
    for _ in 0..3000 {
        a.step(&[200.0, 100.0, 0.0, 0.0, 0.0, 0.0], &x, DT).unwrap();
    }
    let v = a.output().twist;
    assert!(
        (Vector3::new(v[0], v[1], v[2]).norm() - 1.0).abs() < 1e-12,
        "saturated at 1 m/s: {v}"
    );
    a.stop();
    assert_eq!(a.output().twist, Vector6::zeros());
}

#[test]
fn deadband_and_filter() {
    let mut a = AdmittanceInterface::new(AdmittanceConfig {
        payload_mass_kg: 0.0,
        ee_from_sensor_xyz_m: [0.0; 3],
        ..AdmittanceConfig::default()
    });
    // Below the 0.5 N deadband: no motion input.
    let o = a
        .step(&[0.4, 0.0, 0.0, 0.0, 0.0, 0.0], &Se3::identity(), DT)
        .unwrap();
    assert_eq!(o.wrench_ee_world, Vector6::zeros());
    // A step from 0 to 10 N through the 15 Hz filter: about 1 - e^(-2 pi 15 t) of it after t.
    let mut a = AdmittanceInterface::new(AdmittanceConfig {
        payload_mass_kg: 0.0,
        deadband_force_n: 0.0,
        ..AdmittanceConfig::default()
    });
    a.step(&[0.0; 6], &Se3::identity(), DT).unwrap();
    let mut f = 0.0;
    for _ in 0..10 {
        f = a
            .step(&[10.0, 0.0, 0.0, 0.0, 0.0, 0.0], &Se3::identity(), DT)
            .unwrap()
            .wrench_ee_world[0];
    }
    let expected = 10.0 * (1.0 - (-2.0 * std::f64::consts::PI * 15.0 * 0.01f64).exp());
    assert!((f - expected).abs() < 1e-9, "{f} vs {expected}");
    // The unfiltered wrench (for the supervisor) is the step itself.
    assert_eq!(a.output().wrench_sensor[0], 10.0);
}

#[test]
fn non_finite_input_changes_nothing() {
    let mut a = AdmittanceInterface::new(bare());
    a.start(&Se3::identity());
    a.step(&[10.0, 0.0, 0.0, 0.0, 0.0, 0.0], &Se3::identity(), DT)
        .unwrap();
    let before = *a.output();
    let mut nan_pose = Se3::identity();
    nan_pose.trans.x = f64::NAN;
    assert_eq!(
        a.step(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], &Se3::identity(), DT)
            .err(),
        Some(AdmittanceFault::NonFiniteInput)
    );
    assert_eq!(
        a.step(&[0.0; 6], &nan_pose, DT).err(),
        Some(AdmittanceFault::NonFiniteInput)
    );
    assert_eq!(
        a.step(&[0.0; 6], &Se3::identity(), f64::NAN).err(),
        Some(AdmittanceFault::NonFiniteInput)
    );
    assert_eq!(
        a.tare(&[f64::INFINITY; 6], &Se3::identity()).err(),
        Some(AdmittanceFault::NonFiniteInput)
    );
    assert_eq!(*a.output(), before);
}

#[test]
fn config_validation_names_the_field() {
    let c = AdmittanceConfig {
        damping: [20.0, 20.0, 0.0, 0.5, 0.5, 0.5],
        ..AdmittanceConfig::default()
    };
    assert_eq!(
        c.validate().unwrap_err().to_string(),
        "field `damping[2]`: must be finite and > 0"
    );
    assert!(AdmittanceConfig::default().validate().is_ok());
}
