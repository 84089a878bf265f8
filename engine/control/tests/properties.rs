//! Property tests of the law and the QP (docs/spec.md §Controller), over random states within and
//! at limits.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)] // tests

mod common;

use common::*;
use mocaman_control::weighted::{Mat6N, MatN, VecN};
use mocaman_control::*;
use mocaman_robot::{Data, crba, forward_kinematics, frame_jacobian};
use nalgebra::{SVector, Vector6};
use proptest::prelude::*;

/// Random arm configuration within the joint limits, with a random base pose.
fn configuration() -> impl Strategy<Value = [f64; 10]> {
    let lo = [
        -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
    ];
    let hi = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
    let arm: Vec<BoxedStrategy<f64>> = (0..7).map(|i| (lo[i]..hi[i]).boxed()).collect();
    ((-2.0..2.0f64, -2.0..2.0f64, -3.1..3.1f64), arm).prop_map(|((x, y, yaw), arm)| {
        let mut q = [x, y, yaw, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        q[3..].copy_from_slice(&arm);
        q
    })
}

/// M (block-diagonal, MOCA's) and J at q.
fn m_and_j(q: &[f64; 10]) -> (MatN, Mat6N) {
    let (cfg, model) = robot();
    let mut data = Data::new(&model);
    let ee = model.frame_id("moca_ee").unwrap();
    forward_kinematics(&model, &mut data, q);
    frame_jacobian(&model, &mut data, ee);
    let j = Mat6N::from_fn(|r, c| data.frame_jacobian[(r, c)]);
    let mf = crba(&model, &mut data, q).clone();
    let mut m = MatN::zeros();
    for i in 0..3 {
        m[(i, i)] = cfg.base_admittance.inertia[i];
    }
    for r in 3..10 {
        for c in 3..10 {
            m[(r, c)] = mf[(r, c)];
        }
    }
    (m, j)
}

fn weights() -> impl Strategy<Value = [f64; 10]> {
    proptest::array::uniform10(0.05..20.0f64)
}

fn wrench() -> impl Strategy<Value = [f64; 6]> {
    proptest::array::uniform6(-50.0..50.0f64)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// (null space) J M^-1 N tau0 = 0 for every tau0 and every W.
    #[test]
    fn null_space_consistency(q in configuration(), w in weights(), tau0 in proptest::array::uniform10(-50.0..50.0f64)) {
        let (m, j) = m_and_j(&q);
        let wi = weighted_inverse(&m, &j, &VecN::from(w)).unwrap();
        let n = wi.null_space_projector(&m, &j);
        let t = VecN::from(tau0);
        let leak = j * wi.m_inv * (n * t);
        prop_assert!(leak.amax() < 1e-9 * t.amax().max(1.0), "J M^-1 N tau0 = {leak}");
    }

    /// (a) W = I gives tau = J^T F exactly; (b) every W gives the same task acceleration.
    #[test]
    fn identity_weights_give_the_transpose_and_all_weights_the_same_task_acceleration(
        q in configuration(), w in weights(), f in wrench()
    ) {
        let (m, j) = m_and_j(&q);
        let f = SVector::<f64, 6>::from(f);
        let wi = weighted_inverse(&m, &j, &VecN::repeat(1.0)).unwrap();
        let tau_i = wi.task_torque(&m, &f);
        let jt_f = j.transpose() * f;
        prop_assert!((tau_i - jt_f).amax() < 1e-9 * jt_f.amax().max(1.0), "W=I: {tau_i} vs J^T F {jt_f}");
        let ww = weighted_inverse(&m, &j, &VecN::from(w)).unwrap();
        let tau_w = ww.task_torque(&m, &f);
        let acc_w = j * ww.m_inv * tau_w;
        let acc = wi.lambda_inv * f;
        prop_assert!((acc_w - acc).amax() < 1e-8 * acc.amax().max(1.0), "task acceleration {acc_w} vs {acc}");
    }

    /// (c) one weight per block: raising the base weight never raises the base's share of the motion
    /// in its own metric, and likewise for the arm; (d) large w_b = arm priority and conversely.
    #[test]
    fn block_weights_are_monotone(q in configuration(), f in wrench(), wb in 0.1..10.0f64, wa in 0.1..10.0f64, factor in 1.01..50.0f64) {
        let (m, j) = m_and_j(&q);
        let f = SVector::<f64, 6>::from(f);
        let shares = |wb: f64, wa: f64| {
            let mut w = VecN::repeat(wa);
            for i in 0..3 { w[i] = wb; }
            let wi = weighted_inverse(&m, &j, &w).unwrap();
            let qdd = wi.jbar_w * (wi.lambda_inv * f);
            let base: f64 = (0..3).map(|i| qdd[i] * m[(i, i)] * qdd[i]).sum();
            let arm_qdd = qdd.fixed_rows::<7>(3);
            let arm = (arm_qdd.transpose() * m.fixed_view::<7, 7>(3, 3) * arm_qdd)[0];
            (base, arm)
        };
        let (b1, a1) = shares(wb, wa);
        let (b2, _) = shares(wb * factor, wa);
        let (_, a3) = shares(wb, wa * factor);
        let tol = 1e-9 * (b1 + a1).max(1e-12);
        prop_assert!(b2 <= b1 + tol, "raising w_b raised the base share: {b1} -> {b2}");
        prop_assert!(a3 <= a1 + tol, "raising w_a raised the arm share: {a1} -> {a3}");
        // (d) extreme weights.
        let (b_arm_prio, a_arm_prio) = shares(1e4, 1.0);
        let (b_base_prio, a_base_prio) = shares(1.0, 1e4);
        prop_assert!(b_arm_prio <= b_base_prio + tol && a_base_prio <= a_arm_prio + tol);
    }
}

/// A state where no limit binds: near the ready pose, slow, the goal close by.
fn benign() -> impl Strategy<Value = ([f64; 10], [f64; 10], [f64; 6], f64)> {
    (
        proptest::array::uniform10(-0.3..0.3f64),
        proptest::array::uniform10(-0.02..0.02f64),
        proptest::array::uniform6(-0.003..0.003f64),
        -3.0..3.0f64,
    )
        .prop_map(|(dq, qd, dx, yaw)| {
            let mut q = READY;
            for i in 0..10 {
                q[i] += dq[i];
            }
            q[2] = yaw;
            (q, qd, dx, yaw)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// With no limit active, the QP's command equals the closed-form law to 1e-6.
    #[test]
    fn qp_equals_the_closed_form_when_no_limit_is_active((q, qd, dx, _yaw) in benign(), preset in 0..3usize) {
        let mut c = controller();
        let mut pose = ee_pose(&c, &q);
        pose.trans.x += dx[0];
        pose.trans.y += dx[1];
        pose.trans.z += dx[2];
        let preset = [Preset::Autonomous, Preset::ArmPriority, Preset::BasePriority][preset];
        let inp = input(q, qd, goal_at(pose, preset));
        // Gains at the preset (no ramp in progress).
        c.reset_with_preset(preset, [0.0; 7]);
        let (tau_cf, qdd_cf) = c.closed_form_torque(&inp).unwrap();
        // Only states where the closed form binds no limit (the fast path's own check says so).
        let mut c2 = controller();
        c2.reset_with_preset(preset, tau_cf);
        let fast = c2.step(&inp);
        prop_assume!(fast.status == StepStatus::ClosedForm, "a limit binds the closed form here");
        for i in 0..7 {
            prop_assert!((fast.arm_torque_nm[i] - tau_cf[i]).abs() <= 1e-12 * tau_cf[i].abs().max(1.0));
        }
        // The previous torque equal to the closed form's, so that the rate limit does not bind.
        c.set_previous_torque(tau_cf);
        c.set_force_qp(true);
        let cmd = c.step(&inp);
        prop_assert!(matches!(cmd.status, StepStatus::Qp { .. }), "{:?}", cmd.status);
        prop_assert!(!cmd.active.any(), "a limit is active: {:?}", cmd.active);
        for i in 0..7 {
            // Clarabel's interior-point solution is accurate to about 1e-5 relative at its
            // default tolerances (docs/controller.md): the bound is its accuracy.
            prop_assert!((cmd.arm_torque_nm[i] - tau_cf[i]).abs() <= 1e-5 * tau_cf[i].abs().max(1.0),
                "joint {i}: QP {} vs closed form {}", cmd.arm_torque_nm[i], tau_cf[i]);
        }
        for i in 0..10 {
            prop_assert!((cmd.qdd[i] - qdd_cf[i]).abs() <= 1e-5 * qdd_cf[i].abs().max(1.0), "qdd {i}");
        }
    }
}

/// Anything: states within, at and beyond the limits, fast, far goals, any previous torque.
fn any_state() -> impl Strategy<Value = ([f64; 10], [f64; 10], [f64; 7], [f64; 6])> {
    let lo = [-2.95, -1.8, -2.95, -3.1, -2.95, -0.05, -2.95];
    let hi = [2.95, 1.8, 2.95, -0.03, 2.95, 3.8, 2.95];
    let arm: Vec<BoxedStrategy<f64>> = (0..7).map(|i| (lo[i]..hi[i]).boxed()).collect();
    (
        arm,
        proptest::array::uniform10(-2.5..2.5f64),
        proptest::array::uniform7(-90.0..90.0f64),
        proptest::array::uniform6(-0.5..0.5f64),
    )
        .prop_map(|(arm, qd, tau, dx)| {
            let mut q = [0.3, -0.2, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
            q[3..].copy_from_slice(&arm);
            (q, qd, tau, dx)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// No command exceeds the torque, torque-rate, base speed and base acceleration limits.
    #[test]
    fn no_command_exceeds_a_limit((q, qd, prev, dx) in any_state(), preset in 0..3usize) {
        let mut c = controller();
        let mut pose = ee_pose(&c, &q);
        pose.trans += nalgebra::Vector3::new(dx[0], dx[1], dx[2]);
        let preset = [Preset::Autonomous, Preset::ArmPriority, Preset::BasePriority][preset];
        c.set_previous_torque(prev);
        let (cfg, model) = robot();
        let mut data = Data::new(&model);
        let g = mocaman_robot::generalized_gravity(&model, &mut data, &q).clone();
        let cmd = c.step(&input(q, qd, goal_at(pose, preset)));
        let tau_max = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];
        for i in 0..7 {
            let t = cmd.arm_torque_nm[i];
            prop_assert!(t.is_finite());
            // The robot adds gravity: the total torque is t + g.
            let total = t + g[3 + i];
            let prev_total_ok = (prev[i] + g[3 + i]).abs() <= tau_max[i];
            if prev_total_ok {
                prop_assert!(total.abs() <= tau_max[i] + 1e-9, "joint {i}: total torque {total}");
            }
            prop_assert!((t - prev[i]).abs() <= 1.0 + 1e-9, "joint {i}: rate {} N m per tick", t - prev[i]);
        }
        let b = cfg.base.unwrap();
        let [vx, vy, wz] = cmd.base_twist;
        prop_assert!((vx * vx + vy * vy).sqrt() <= b.max_speed_m_per_s + 1e-9);
        prop_assert!(wz.abs() <= b.max_yaw_rate_rad_per_s + 1e-9);
        // From rest, one tick plans a body velocity change of at most a_max dt per axis; the command
        // leads it by the base's velocity lag (a_max (dt + lag)), so that the base's velocity,
        // a first-order lag behind the command, changes by at most a_max dt.
        let lead = 1e-3 + b.velocity_lag_s;
        prop_assert!(vx.abs() <= b.max_accel_m_per_s2 * lead + 1e-9 && vy.abs() <= b.max_accel_m_per_s2 * lead + 1e-9);
        prop_assert!(wz.abs() <= b.max_yaw_accel_rad_per_s2 * lead + 1e-9);
        let realised = |v: f64| v * 1e-3 / lead;
        prop_assert!(realised(vx).abs() <= b.max_accel_m_per_s2 * 1e-3 + 1e-9);
        prop_assert!(realised(wz).abs() <= b.max_yaw_accel_rad_per_s2 * 1e-3 + 1e-9);
    }
}

/// States inside the braking envelope the controller keeps invariant: |qd| within the speed limit and
/// low enough to stop before the position limit at half the joint's acceleration limit.
fn within_envelope() -> impl Strategy<Value = ([f64; 10], [f64; 10], [f64; 6])> {
    let lo = [
        -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
    ];
    let hi = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
    let vmax = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
    let amax = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];
    let arm: Vec<BoxedStrategy<(f64, f64)>> = (0..7)
        .map(|i| {
            (lo[i]..=hi[i], -1.0..1.0f64)
                .prop_map(move |(qi, s): (f64, f64)| {
                    let to_limit: f64 = if s > 0.0 { hi[i] - qi } else { qi - lo[i] };
                    let v_env = (2.0 * 0.5 * amax[i] * to_limit.max(0.0))
                        .sqrt()
                        .min(to_limit.max(0.0) / 1e-3)
                        .min(vmax[i]);
                    (qi, s * v_env * 0.3)
                })
                .boxed()
        })
        .collect();
    (arm, proptest::array::uniform6(-0.05..0.05f64)).prop_map(|(arm, dx)| {
        let mut q = [0.0; 10];
        let mut qd = [0.0; 10];
        for (i, (qi, vi)) in arm.into_iter().enumerate() {
            q[3 + i] = qi;
            qd[3 + i] = vi;
        }
        (q, qd, dx)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// From within the position and velocity limits (and the braking envelope), the next state stays
    /// within them; from beyond a position limit, the command moves back.
    #[test]
    fn next_state_stays_within_the_joint_limits((q, qd, dx) in within_envelope()) {
        let mut c = controller();
        let mut pose = ee_pose(&c, &q);
        pose.trans += nalgebra::Vector3::new(dx[0], dx[1], dx[2]);
        // A torque history consistent with the state: the Coriolis-only torque (zero acceleration).
        let (_, model) = robot();
        let mut data = Data::new(&model);
        let nle = mocaman_robot::nonlinear_effects(&model, &mut data, &q, &qd).clone();
        let g = mocaman_robot::generalized_gravity(&model, &mut data, &q).clone();
        let mut prev = [0.0; 7];
        for i in 0..7 { prev[i] = nle[3 + i] - g[3 + i]; }
        c.set_previous_torque(prev);
        let cmd = c.step(&input(q, qd, goal_at(pose, Preset::ArmPriority)));
        prop_assert!(!matches!(cmd.status, StepStatus::Fallback(_)), "{:?}", cmd.status);
        let lo = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973];
        let hi = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
        let vmax = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
        for i in 0..7 {
            let v_next = qd[3 + i] + 1e-3 * cmd.qdd[3 + i];
            let q_next = q[3 + i] + 1e-3 * v_next;
            prop_assert!(v_next.abs() <= vmax[i] + 1e-9, "joint {i} speed {v_next}");
            prop_assert!(q_next >= lo[i] - 1e-9 && q_next <= hi[i] + 1e-9, "joint {i} at {q_next}");
        }
    }
}

#[test]
fn beyond_a_position_limit_the_command_moves_back() {
    let lo = [
        -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
    ];
    let hi = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
    let (_, model) = robot();
    let mut data = Data::new(&model);
    for joint in 0..7 {
        for (side, beyond) in [(1.0, hi[joint] + 0.03), (-1.0, lo[joint] - 0.03)] {
            // One joint beyond a limit, the others at the ready pose.
            let mut q = READY;
            q[3 + joint] = beyond;
            let mut c = controller();
            let pose = ee_pose(&c, &q);
            let nle = mocaman_robot::nonlinear_effects(&model, &mut data, &q, &[0.0; 10]).clone();
            let g = mocaman_robot::generalized_gravity(&model, &mut data, &q).clone();
            let mut prev = [0.0; 7];
            for i in 0..7 {
                prev[i] = nle[3 + i] - g[3 + i];
            }
            c.set_previous_torque(prev);
            let cmd = c.step(&input(q, [0.0; 10], goal_at(pose, Preset::ArmPriority)));
            assert!(cmd.active.joint, "joint {joint}: {cmd:?}");
            assert!(
                cmd.qdd[3 + joint] * side < 0.0,
                "joint {joint} beyond its {} limit must move back: qdd {}",
                if side > 0.0 { "upper" } else { "lower" },
                cmd.qdd[3 + joint]
            );
        }
    }
}

#[test]
fn non_finite_input_gives_the_fallback_never_nan() {
    let mut c = controller();
    let pose = ee_pose(&c, &READY);
    let mut qd = [0.0; 10];
    qd[5] = f64::NAN;
    let cmd = c.step(&input(READY, qd, goal_at(pose, Preset::Autonomous)));
    assert_eq!(
        cmd.status,
        StepStatus::Fallback(FallbackReason::NonFiniteInput)
    );
    assert!(cmd.arm_torque_nm.iter().all(|t| t.is_finite()));
    assert_eq!(cmd.base_twist, [0.0; 3]);
    let mut g = goal_at(pose, Preset::Autonomous);
    g.reference.world_from_ee.trans.x = f64::INFINITY;
    let cmd = c.step(&input(READY, [0.0; 10], g));
    assert_eq!(
        cmd.status,
        StepStatus::Fallback(FallbackReason::NonFiniteInput)
    );
    // Stop from the supervisor: damping only, zero twist.
    let mut inp = input(READY, [0.1; 10], goal_at(pose, Preset::Autonomous));
    inp.permission = mocaman_safety::MotionPermission::Stop;
    let cmd = c.step(&inp);
    assert_eq!(cmd.status, StepStatus::Fallback(FallbackReason::Stopped));
    assert_eq!(cmd.base_twist, [0.0; 3]);
    // Damping: opposite to the joint velocity (rate-limited from the previous torque, 0).
    assert!(
        cmd.arm_torque_nm
            .iter()
            .all(|t| *t < 0.0 && *t >= -1.0 - 1e-12),
        "{:?}",
        cmd.arm_torque_nm
    );
}

#[test]
fn stiffness_changes_ramp_over_0_2_s() {
    let mut c = controller();
    let pose = ee_pose(&c, &READY);
    let mut g = goal_at(pose, Preset::ArmPriority);
    let mut k = [500.0, 500.0, 300.0, 30.0, 30.0, 30.0];
    g.stiffness = Some(k);
    for _ in 0..400 {
        c.step(&input(READY, [0.0; 10], g));
    }
    assert_eq!(c.stiffness(), k);
    k[2] = 1800.0;
    g.stiffness = Some(k);
    let mut seen = Vec::new();
    for _ in 0..300 {
        c.step(&input(READY, [0.0; 10], g));
        seen.push(c.stiffness()[2]);
    }
    assert!(
        (seen[99] - (300.0 + 1500.0 * 0.5)).abs() < 10.0,
        "half-way after 0.1 s: {}",
        seen[99]
    );
    assert!(
        seen[198] < 1800.0 && seen[201] == 1800.0,
        "done after 0.2 s: {} {}",
        seen[198],
        seen[201]
    );
    assert!(seen.windows(2).all(|w| w[1] >= w[0]), "monotone");
    let _ = Vector6::<f64>::zeros();
}

#[test]
fn the_gains_follow_a_moving_target_exactly() {
    // A task's ramp, K_z 300 -> 1800 N/m over 1 s, handed over a new target every tick: the
    // stiffness in effect is the target on every tick (the old ramp restarted on every new
    // target and stayed at 300 N/m until the target stopped moving).
    let mut c = controller();
    let pose = ee_pose(&c, &READY);
    let mut g = goal_at(pose, Preset::ArmPriority);
    for _ in 0..400 {
        c.step(&input(READY, [0.0; 10], g));
    }
    assert_eq!(c.stiffness()[2], 300.0);
    let mut worst: f64 = 0.0;
    for k in 0..=1200 {
        let target = 300.0 + 1500.0 * (k as f64 / 1000.0).min(1.0);
        g.stiffness_z_n_per_m = Some(target);
        c.step(&input(READY, [0.0; 10], g));
        worst = worst.max((c.stiffness()[2] - target).abs());
    }
    assert!(
        worst < 1e-9,
        "K_z in effect off its moving target by {worst} N/m"
    );
    // The weights follow a moving target too: the in-effect gains are reported with it.
    let gains = c.gains();
    assert_eq!(gains.stiffness[2], 1800.0);
    assert!((gains.weights[0] - 20.0).abs() < 1e-9, "{gains:?}");
}

/// A diagonal move of the goal: the base's commanded acceleration never exceeds the base's own
/// limit, a bound on the norm (a per-axis bound in the base frame would allow sqrt(2) times it
/// along a diagonal). With an ideal base (no lag to lead) the twist is the planned velocity.
#[test]
fn the_base_acceleration_is_bounded_in_its_norm() {
    let (mut cfg, model) = robot();
    if let Some(b) = cfg.base.as_mut() {
        b.velocity_lag_s = 0.0;
    }
    let mut c = WholeBodyController::new(model, &cfg, settings(), 1e-3).unwrap();
    let mut plant = Plant::new(READY);
    plant.lag_s = 0.0;
    let ee = c.ee_frame();
    let mut target = ee_pose(&c, &READY);
    target.trans += nalgebra::Vector3::new(2.0, 2.0, 0.0);
    let goal = goal_at(target, Preset::Autonomous);
    let a_max = cfg.base.as_ref().unwrap().max_accel_m_per_s2;
    let (mut prev, mut worst): ([f64; 2], f64) = ([0.0; 2], 0.0);
    for _ in 0..1500 {
        let cmd = c.step(&input(plant.q, plant.qd, goal));
        let (s, co) = plant.q[2].sin_cos();
        let t = cmd.base_twist;
        let v = [co * t[0] - s * t[1], s * t[0] + co * t[1]];
        let a = ((v[0] - prev[0]).powi(2) + (v[1] - prev[1]).powi(2)).sqrt() / 1e-3;
        worst = worst.max(a);
        prev = v;
        plant.step(&cmd, ee, &[0.0; 6]);
    }
    println!("largest base acceleration {worst:.4} m/s^2 (limit {a_max})");
    assert!(worst <= a_max * (1.0 + 1e-6), "{worst} m/s^2 above {a_max}");
    assert!(worst > 0.9 * a_max, "the limit never bound: {worst}");
}

/// Random states within the braking envelope near a joint's limit, moving towards it, with a goal
/// beyond the limit and a random push at the EE (up to 40 N and 2 N m, the clamp's capacity, held
/// for the whole second): over a closed-loop second on the full rigid-body plant no joint passes
/// the robot's position limit (the URDF's, where a Panda stops with a reflex). The controller's own
/// limits lie `joint_limit_margin_rad` inside; the QP's joint rows are soft (an exact penalty, for
/// states beyond a limit), and this is the evidence that from within they hold the robot's limits
/// (docs/controller.md, "Joint limits"). Every joint is checked, not only the one driven: the
/// counterexamples found so far were other joints, coupled through M under the torque rate.
fn near_a_limit() -> impl Strategy<Value = (usize, bool, f64, f64, [f64; 6])> {
    (
        0..7usize,
        any::<bool>(),
        0.0..1.0f64,
        0.0..1.0f64,
        proptest::array::uniform6(-1.0..1.0f64),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn no_joint_passes_its_position_limit_under_a_push((joint, upper, gap, speed, push) in near_a_limit()) {
        let robot_lo = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973];
        let robot_hi = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
        let margin = settings().joint_limit_margin_rad;
        let brake = settings().braking_fraction;
        let vmax = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
        let amax = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];
        let mut q = READY;
        // Within 0.2 rad of the controller's limit, moving towards it no faster than its envelope.
        let d = 0.2 * gap;
        let side = if upper { 1.0 } else { -1.0 };
        q[3 + joint] = if upper { robot_hi[joint] - margin - d } else { robot_lo[joint] + margin + d };
        let v_env = (2.0 * brake * amax[joint] * d).sqrt().min(d / 1e-3).min(vmax[joint]);
        let mut plant = Plant::new(q);
        plant.qd[3 + joint] = side * v_env * speed;
        let mut c = controller();
        let ee = c.ee_frame();
        // A goal that drives the joint on past its limit: where the EE would be 0.5 rad beyond.
        let mut beyond = q;
        beyond[3 + joint] += side * 0.5;
        let goal = goal_at(ee_pose(&c, &beyond), Preset::ArmPriority);
        let f = [40.0 * push[0] / 3f64.sqrt(), 40.0 * push[1] / 3f64.sqrt(), 40.0 * push[2] / 3f64.sqrt(),
                 2.0 * push[3] / 3f64.sqrt(), 2.0 * push[4] / 3f64.sqrt(), 2.0 * push[5] / 3f64.sqrt()];
        let (mut worst, mut which) = (f64::NEG_INFINITY, 0);
        for _ in 0..1000 {
            let mut inp = input(plant.q, plant.qd, goal);
            inp.external_wrench = f;
            let cmd = c.step(&inp);
            prop_assert!(!matches!(cmd.status, StepStatus::Fallback(_)), "{:?}", cmd.status);
            plant.step(&cmd, ee, &f);
            for i in 0..7 {
                let beyond = (plant.q[3 + i] - robot_hi[i]).max(robot_lo[i] - plant.q[3 + i]);
                if beyond > worst {
                    (worst, which) = (beyond, i);
                }
            }
        }
        prop_assert!(worst <= 0.0, "joint {which} passed the robot's limit by {worst} rad (joint {joint} driven, push {f:?})");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// Reweighting an inverse (reusing M^-1) gives the inverse built from scratch with those weights.
    #[test]
    fn a_reweighted_inverse_is_the_inverse_of_the_new_weights(q in configuration(), w in weights(), w2 in weights()) {
        let (m, j) = m_and_j(&q);
        let (w, w2) = (VecN::from_column_slice(&w), VecN::from_column_slice(&w2));
        let Some(a) = weighted_inverse(&m, &j, &w) else { return Ok(()) };
        let Some(fresh) = weighted_inverse(&m, &j, &w2) else { return Ok(()) };
        let re = a.reweighted(&j, &w2).unwrap();
        let scale = fresh.jbar_w.amax().max(1.0);
        prop_assert!((re.jbar_w - fresh.jbar_w).amax() <= 1e-9 * scale);
        prop_assert!((re.lambda_w - fresh.lambda_w).amax() <= 1e-9 * fresh.lambda_w.amax().max(1.0));
        prop_assert_eq!(re.lambda, fresh.lambda);
    }
}

/// A small deterministic generator (xorshift64*) for the seeded random states below.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Over random states (arm anywhere within and near its limits, fast joints, the base already
/// moving up to past its speed limit, far goals in every preset, any previous torque, pushes up to
/// 60 N and 8 N m), three ticks each: on every tick the active-set or extended path answers,
/// clarabel solves the same data, and the two agree to 1e-5 relative (clarabel's accuracy) in
/// every acceleration, with the same active limits. The cones must be among what it covers.
/// (Not a proptest: a fixed seed, so that the coverage it reaches is stated and asserted.)
#[test]
fn the_fast_paths_agree_with_clarabel_over_random_states() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let lo = [-2.95, -1.8, -2.95, -3.1, -2.95, -0.05, -2.95];
    let hi = [2.95, 1.8, 2.95, -0.03, 2.95, 3.8, 2.95];
    let (mut compared, mut extended, mut cones) = (0usize, 0usize, 0usize);
    let mut failures = Vec::new();
    let mut statuses = std::collections::BTreeMap::new();
    for case in 0..400 {
        let mut c = controller();
        let mut q = [0.3, -0.2, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut qd = [0.0; 10];
        for i in 0..7 {
            q[3 + i] = rng.range(lo[i], hi[i]);
            qd[3 + i] = rng.range(-2.0, 2.0);
        }
        let v = [
            rng.range(-1.1, 1.1),
            rng.range(-1.1, 1.1),
            rng.range(-1.0, 1.0),
        ];
        qd[..3].copy_from_slice(&v);
        let mut pose = ee_pose(&c, &q);
        let reach = [0.05, 0.3, 1.0][case % 3];
        pose.trans += nalgebra::Vector3::new(
            rng.range(-reach, reach),
            rng.range(-reach, reach),
            rng.range(-reach, reach),
        );
        let preset = [
            Preset::Autonomous,
            Preset::ArmPriority,
            Preset::BasePriority,
        ][case % 3];
        let mut goal = goal_at(pose, preset);
        goal.reference.twist = [
            rng.range(-1.5, 1.5),
            rng.range(-1.5, 1.5),
            0.0,
            0.0,
            0.0,
            0.0,
        ];
        c.set_base_velocity(v);
        let mut inp = input(q, qd, goal);
        // The previous torque near what the law commands now (the robot's torque is continuous),
        // a few N m off on some joints: the torque rate binds there.
        let Some((tau_cf, _)) = c.closed_form_torque(&inp) else {
            continue;
        };
        let prev: [f64; 7] = std::array::from_fn(|i| {
            let off = if rng.next() < 0.3 {
                rng.range(-4.0, 4.0)
            } else {
                0.0
            };
            (tau_cf[i] + off).clamp(-80.0, 80.0)
        });
        c.set_previous_torque(prev);
        if case % 2 == 1 {
            inp.external_wrench =
                std::array::from_fn(|i| rng.range(-1.0, 1.0) * if i < 3 { 60.0 } else { 8.0 });
        }
        for tick in 0..3 {
            let cmd = c.step(&inp);
            *statuses
                .entry(
                    format!("{:?}", cmd.status)
                        .split(' ')
                        .next()
                        .unwrap_or("")
                        .to_string(),
                )
                .or_insert(0usize) += 1;
            if !matches!(
                cmd.status,
                StepStatus::ActiveSet { .. } | StepStatus::Extended { .. }
            ) {
                continue;
            }
            let Some(reference) = c.reference_solve() else {
                continue;
            };
            let (x, active) = (reference.x, reference.active);
            compared += 1;
            extended += usize::from(matches!(cmd.status, StepStatus::Extended { .. }));
            cones +=
                usize::from(cmd.active.base_accel || cmd.active.base_speed || cmd.active.ee_speed);
            let d = (0..10)
                .map(|i| (x[i] - cmd.qdd[i]).abs() / x[i].abs().max(1.0))
                .fold(0.0, f64::max);
            // 1e-5 relative, clarabel's accuracy. Where the task is relaxed its exact penalty rho
            // (up to 1e7) makes the cost 1e11-1e12 and flat along directions in which `x` moves
            // by 2e-5 to 3.3e-5 (measured on 3 of about 1000 ticks) for a change of the cost of
            // 2e-10: there the answer agrees when it is as optimal as the reference, its cost
            // within 2e-9 relative of the reference's and its rows met to 1e-6.
            let gap = (reference.own_cost - reference.cost) / reference.cost.abs().max(1.0);
            let as_optimal = gap.abs() <= 2e-9 && reference.own_violation <= 1e-6;
            let agrees = d <= 1e-5 || (cmd.active.task_relaxed && d <= 1e-4 && as_optimal);
            if !agrees || active != cmd.active {
                failures.push(format!(
                    "case {case} tick {tick} ({:?}): relative difference {d:e}, active {:?} vs clarabel's {active:?}; cost {:e} vs the reference's {:e} (relative gap {gap:e}), infeasibility {:e} vs {:e}",
                    cmd.status,
                    cmd.active,
                    reference.own_cost,
                    reference.cost,
                    reference.own_violation,
                    reference.violation
                ));
            }
        }
    }
    println!("{statuses:?} {:?}", mocaman_control::cone_set_failures());
    println!(
        "compared {compared} ticks ({extended} extended, {cones} with a cone active); {} differ",
        failures.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Measured: 57 of the 1200 ticks answered by a fast path, all extended, all with a cone
    // active; the rest go to clarabel, the path's budget of linear solves spent: these are cold
    // starts from random states, with no previous tick to warm-start from (docs/controller.md).
    assert!(
        compared >= 50 && cones >= 50,
        "coverage: {compared} compared, {extended} extended, {cones} with a cone"
    );
}
