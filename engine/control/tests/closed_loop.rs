//! The controller in closed loop with the rigid-body dynamics (tests/common: the arm's full dynamics
//! on a base that tracks its commanded twist; the robot adds arm gravity, as the Panda does).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)] // tests

mod common;

use common::*;
use mocaman_control::*;
use mocaman_robot::Se3;
use mocaman_robot::spatial::log3;
use nalgebra::Vector3;

/// Run `seconds` of closed loop towards `goal` with an external EE wrench `f_ext`; the final state.
fn run(
    c: &mut WholeBodyController,
    plant: &mut Plant,
    goal: Goal,
    f_ext: [f64; 6],
    seconds: f64,
) -> (Se3, [f64; 10]) {
    let ee = c.ee_frame();
    let start = plant.q;
    let mut fallbacks = 0;
    for _ in 0..(seconds / plant.dt).round() as usize {
        let mut inp = input(plant.q, plant.qd, goal);
        inp.external_wrench = f_ext;
        let cmd = c.step(&inp);
        if matches!(cmd.status, StepStatus::Fallback(_)) {
            fallbacks += 1;
        }
        plant.step(&cmd, ee, &f_ext);
    }
    assert_eq!(fallbacks, 0, "the controller fell back");
    let _ = start;
    (ee_pose(c, &plant.q), plant.q)
}

#[test]
fn converges_to_the_desired_pose_without_external_force() {
    let mut c = controller();
    let mut plant = Plant::new(READY);
    let start = ee_pose(&c, &READY);
    let mut target = start;
    target.trans += Vector3::new(0.10, -0.05, 0.05);
    target.rot =
        mocaman_robot::spatial::rot_about_axis(&Vector3::new(0.0, 0.0, 1.0), 0.2) * target.rot;
    let (pose, _) = run(
        &mut c,
        &mut plant,
        goal_at(target, Preset::Autonomous),
        [0.0; 6],
        8.0,
    );
    let e_p = (pose.trans - target.trans).norm();
    let e_o = log3(&(pose.rot * target.rot.transpose())).norm();
    assert!(e_p < 1e-3, "position error {e_p} m");
    assert!(e_o < 1e-3, "orientation error {e_o} rad");
    // The soft null space (damping ratio about 0.25) settles slowly; the task has settled.
    assert!(
        plant.qd.iter().all(|v| v.abs() < 5e-2),
        "still moving: {:?}",
        plant.qd
    );
}

#[test]
fn a_constant_external_force_gives_the_static_deflection() {
    // K = (500, 500, 300) N/m in conjoined arm priority; F = (6, -4, -9) N: e = K^-1 F = (12, -8, -30) mm.
    let mut c = controller();
    let mut plant = Plant::new(READY);
    let target = ee_pose(&c, &READY);
    let f = [6.0, -4.0, -9.0, 0.0, 0.0, 0.0];
    let (pose, _) = run(
        &mut c,
        &mut plant,
        goal_at(target, Preset::ArmPriority),
        f,
        8.0,
    );
    let e = pose.trans - target.trans;
    let expected = Vector3::new(6.0 / 500.0, -4.0 / 500.0, -9.0 / 300.0);
    // The measured wrench's own acceleration is taken out of the plan, so the push moves the EE as
    // the stiffness allows and does not drift the null space (the base through its admittance): on
    // every axis the deflection has settled to K^-1 F within 2 % (measured: 12.00, -8.00, -30.00 mm
    // at 8 s; without the compensation x was 10.1 / 12 mm, still drifting).
    for i in 0..3 {
        assert!(
            (e[i] - expected[i]).abs() < 0.02 * expected[i].abs(),
            "axis {i}: {} vs {}",
            e[i],
            expected[i]
        );
    }
}

/// How far the base and the arm moved for the same EE motion: 0.3 m along x on a fifth-order
/// polynomial over 2 s (`s = 10t^3 - 15t^4 + 6t^5`, the paper's approach profile), with velocity and
/// acceleration feed-forward; measured at 2.5 s, right after the motion. (Long after it, the soft null
/// space slowly returns the arm to its posture and the base takes the displacement over, whatever
/// the priority: the priority decides how a motion is executed.)
fn split(preset: Preset) -> (f64, f64) {
    let mut c = controller();
    let mut plant = Plant::new(READY);
    let start = ee_pose(&c, &READY);
    let (distance, duration) = (0.3, 2.0);
    let ee = c.ee_frame();
    for k in 0..2500 {
        let t = (k as f64 * 1e-3 / duration).min(1.0);
        let s = 10.0 * t.powi(3) - 15.0 * t.powi(4) + 6.0 * t.powi(5);
        let sd = (30.0 * t.powi(2) - 60.0 * t.powi(3) + 30.0 * t.powi(4)) / duration;
        let sdd = (60.0 * t - 180.0 * t.powi(2) + 120.0 * t.powi(3)) / (duration * duration);
        let mut goal = goal_at(start, preset);
        goal.reference.world_from_ee.trans.x += distance * s;
        if t < 1.0 {
            goal.reference.twist[0] = distance * sd;
            goal.reference.accel[0] = distance * sdd;
        }
        let cmd = c.step(&input(plant.q, plant.qd, goal));
        assert!(
            !matches!(cmd.status, StepStatus::Fallback(_)),
            "{:?}",
            cmd.status
        );
        plant.step(&cmd, ee, &[0.0; 6]);
    }
    let q = plant.q;
    let pose = ee_pose(&c, &q);
    let mut target = start;
    target.trans.x += distance;
    // Base priority lags: the base's virtual damping is not compensated (paper eq. 1), so while the
    // base carries the EE at v the task sees a drag D_adm v (16 N at 0.2 m/s, 3 cm against K = 500
    // N/m), which decays once the motion ends.
    assert!(
        (pose.trans - target.trans).norm() < 1.5e-2,
        "{preset:?} did not reach: {:?}, base {:?}",
        (pose.trans - target.trans).as_slice(),
        &q[..3]
    );
    let base = ((q[0] - READY[0]).powi(2) + (q[1] - READY[1]).powi(2)).sqrt();
    // The EE displacement the arm made on its own: the EE with the base put back at the origin.
    let mut arm_only = q;
    arm_only[..3].copy_from_slice(&[0.0; 3]);
    let arm_tip = (ee_pose(&c, &arm_only).trans - start.trans).norm();
    (base, arm_tip)
}

#[test]
fn arm_priority_moves_the_arm_and_base_priority_the_base() {
    let (base_a, arm_a) = split(Preset::ArmPriority);
    let (base_b, arm_b) = split(Preset::BasePriority);
    println!(
        "0.3 m EE motion: arm priority: base {base_a:.3} m, arm {arm_a:.3} m; base priority: base {base_b:.3} m, arm {arm_b:.3} m"
    );
    assert!(
        arm_a > base_a,
        "arm priority should move mostly the arm: base {base_a} arm {arm_a}"
    );
    assert!(
        base_b > arm_b,
        "base priority should move mostly the base: base {base_b} arm {arm_b}"
    );
}

/// The active-set path against clarabel on the states an arm-priority step of the goal reaches
/// (0.3 m and 0.4 rad: the joint and torque limits binding, the task relaxed at first), and the
/// torque-rate limit after a jump in the previous torque: wherever it answers, clarabel solving the
/// same QP agrees to within its own accuracy; and it answers on a good share of the limited ticks.
/// (Ticks where a cone binds, the base's acceleration or the EE's speed, go to clarabel.)
#[test]
fn the_active_set_path_equals_clarabel_on_the_ticks_it_answers() {
    let mut c = controller();
    c.set_cross_check(true);
    let mut plant = Plant::new(READY);
    let ee = c.ee_frame();
    let mut target = ee_pose(&c, &READY);
    target.trans += Vector3::new(0.3, 0.1, 0.0);
    target.rot =
        mocaman_robot::spatial::rot_about_axis(&Vector3::new(0.0, 0.0, 1.0), 0.4) * target.rot;
    let goal = goal_at(target, Preset::ArmPriority);
    let (mut fast, mut extended, mut qp) = (0, 0, 0);
    for k in 0..4000 {
        if k % 500 == 250 {
            // A torque jump: the rate limit binds for a few ticks.
            c.set_previous_torque([3.0, -3.0, 3.0, -3.0, 1.0, -1.0, 1.0]);
        }
        let cmd = c.step(&input(plant.q, plant.qd, goal));
        match cmd.status {
            StepStatus::ActiveSet { .. } => fast += 1,
            StepStatus::Extended { .. } => extended += 1,
            StepStatus::Qp { .. } => qp += 1,
            StepStatus::Fallback(f) => panic!("fallback {f:?}"),
            StepStatus::ClosedForm => {}
        }
        plant.step(&cmd, ee, &[0.0; 6]);
    }
    let err = c.active_set_error().unwrap_or(f64::INFINITY);
    println!("{:?}", mocaman_control::cone_set_failures());
    println!(
        "active set {fast} ticks, extended {extended}, clarabel {qp}, largest difference {err:e}"
    );
    assert!(
        err < 1e-4,
        "the active-set path differs from clarabel by {err:e}"
    );
    assert!(
        fast >= 100,
        "the active-set path answered {fast} ticks (clarabel {qp})"
    );
}
