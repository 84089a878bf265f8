//! The supervisor's limits, ranges, stamp window, refusals and settings exactly at and just past
//! their edges (each test kills mutants that the rules' tests let through: docs/verify.md).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use mocaman_safety::*;

mod common;
use common::*;

/// The clamp check takes the Euclidean norm of the force and of the moment: a pull along several
/// axes at once, each component well below the limit, is over it when the norm is, and a pull
/// whose norm is just below the limit is not. Exactly at the limit is not over (`>`).
#[test]
fn the_clamp_check_uses_the_norm_over_all_three_axes() {
    let p = params();
    let (f, m) = (
        Some(EndReason::ForceExceeded),
        Some(EndReason::MomentExceeded),
    );
    for (w, want) in [
        // Force (limit 36.54 N): 22 N on each axis is 38.11 N, 21 N on each is 36.37 N.
        ([22.0, 22.0, 22.0, 0.0, 0.0, 0.0], f),
        ([-22.0, 22.0, -22.0, 0.0, 0.0, 0.0], f),
        ([21.0, 21.0, 21.0, 0.0, 0.0, 0.0], None),
        // One large and two small components: 36.50 N (within), 36.59 N (over).
        ([36.0, 6.0, 0.5, 0.0, 0.0, 0.0], None),
        ([0.5, 6.5, 36.0, 0.0, 0.0, 0.0], f),
        ([6.5, 36.0, 0.5, 0.0, 0.0, 0.0], f),
        // Moment (limit 2.1 N m): 2.17 N m and 2.08 N m; 2.09 N m and 2.12 N m.
        ([0.0, 0.0, 0.0, 1.25, 1.25, 1.25], m),
        ([0.0, 0.0, 0.0, 1.2, 1.2, 1.2], None),
        ([0.0, 0.0, 0.0, 2.05, 0.4, 0.1], None),
        ([0.0, 0.0, 0.0, 0.1, 0.45, 2.07], m),
        ([0.0, 0.0, 0.0, 0.45, 2.07, 0.1], m),
        // Force first when both are over; NaN counts as over (fail-safe).
        ([40.0, 0.0, 0.0, 3.0, 0.0, 0.0], f),
        ([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], f),
        ([0.0, 0.0, 0.0, 0.0, f64::NAN, 0.0], m),
    ] {
        assert_eq!(SupervisorState::over_limit(&p, &w), want, "{w:?}");
    }
    // Exactly at the limit, along any axis: not over (sqrt(x * x) == |x| exactly); the next
    // float above it is.
    for axis in 0..6 {
        let (limit, reason) = if axis < 3 {
            (p.force_limit_n, f)
        } else {
            (p.moment_limit_nm, m)
        };
        let mut w = [0.0; 6];
        w[axis] = limit;
        assert_eq!(SupervisorState::over_limit(&p, &w), None, "axis {axis}");
        w[axis] = limit.next_up();
        assert_eq!(SupervisorState::over_limit(&p, &w), reason, "axis {axis}");
    }
}

/// The same, through the mode machine: a diagonal pull ends conjoined mode, and conjoined mode
/// cannot start under one; a diagonal pull just within the limit keeps it.
#[test]
fn a_pull_along_several_axes_ends_conjoined_mode() {
    let with = |t: u64, w: [f64; 6], request: Request| {
        let mut i = fresh(t, true, 0.0, request);
        i.ft_raw = w;
        i.wrench_sensor = w;
        i
    };
    let arm = Request::Conjoined(Priority::Arm);
    for (w, end) in [
        ([21.0, 21.0, 21.0, 1.2, 1.2, 1.2], None), // 36.37 N, 2.08 N m
        (
            [22.0, 22.0, 22.0, 0.0, 0.0, 0.0],
            Some(EndReason::ForceExceeded),
        ), // 38.11 N
        (
            [0.0, 0.0, 0.0, 1.25, 1.25, 1.25],
            Some(EndReason::MomentExceeded),
        ), // 2.17 N m
    ] {
        let mut r = Rig::conjoined();
        let v = r.tick(|t| with(t, w, arm));
        assert_eq!(v.event, end.map(Event::ConjoinedEnded), "{w:?}");
        assert_eq!(v.mode.is_conjoined(), end.is_none(), "{w:?}");
    }
    // Starting conjoined mode under a diagonal pull over the limit is refused.
    let mut r = Rig::new();
    for _ in 0..30 {
        r.tick(|t| fresh(t, true, 0.0, Request::Hold));
    }
    let v = r.tick(|t| with(t, [22.0, 22.0, 22.0, 0.0, 0.0, 0.0], arm));
    assert_eq!(v.refused, Some(Refusal::ForceTooHigh));
    assert_eq!(v.mode, Mode::Autonomous);
    let v = r.tick(|t| with(t, [21.0, 21.0, 21.0, 0.0, 0.0, 0.0], arm));
    assert_eq!(v.mode, Mode::Conjoined(Priority::Arm));
}

/// A reading exactly at the sensor's range on an axis is in range; just beyond it is a fault
/// (`FtOutOfRange`), on every axis, with the per-axis ranges (z has twice the range of x and y).
#[test]
fn the_range_check_is_strict_on_every_axis() {
    let p = params();
    for axis in 0..6 {
        for (value, faults) in [
            (p.ft_range[axis], false),
            (-p.ft_range[axis], false),
            (p.ft_range[axis].next_up(), true),
            (-p.ft_range[axis].next_up(), true),
        ] {
            let mut r = Rig::new();
            r.tick(|t| fresh(t, false, 0.0, Request::Hold));
            let v = r.tick(|t| {
                let mut i = fresh(t, false, 0.0, Request::Hold);
                i.ft_raw[axis] = value;
                i
            });
            let expected = if faults {
                Mode::Fault(FaultKind::FtOutOfRange)
            } else {
                Mode::Autonomous
            };
            assert_eq!(v.mode, expected, "axis {axis}, {value}");
        }
    }
    // z reads up to 580 N: 300 N along z is in range (along x it is not, see above).
    let mut r = Rig::new();
    let v = r.tick(|t| {
        let mut i = fresh(t, false, 0.0, Request::Hold);
        i.ft_raw[2] = 300.0;
        i
    });
    assert_eq!(v.event, Some(Event::Ready));
}

/// The stamp window of every sensor: a stamp up to the skew (1 ms) ahead of the tick is taken,
/// one nanosecond further is not; a stamp older than the last taken one is not taken (the
/// stamp stays), an equal one is taken again but is not a new sample (its reading is not
/// range-checked again).
#[test]
fn the_stamp_window_edges() {
    let skew = params().skew_ns;
    // FT.
    for (ahead, taken) in [(0, true), (skew - 1, true), (skew, true), (skew + 1, false)] {
        let mut r = Rig::new();
        r.tick(|t| fresh(t, false, 0.0, Request::Hold));
        let before = r.s.ft_stamp_ns;
        r.tick(|t| {
            let mut i = fresh(t, false, 0.0, Request::Hold);
            i.ft_stamp_ns = t + ahead;
            i
        });
        let want = if taken { Some(r.now + ahead) } else { before };
        assert_eq!(r.s.ft_stamp_ns, want, "FT {ahead} ns ahead");
    }
    // Joint state and human pose: the same window.
    for (ahead, taken) in [(skew, true), (skew + 1, false)] {
        let mut r = Rig::new();
        r.tick(|t| fresh(t, false, 0.0, Request::Hold));
        let before = (r.s.joint_stamp_ns, r.s.human_stamp_ns);
        r.s.step(&r.p, &{
            let mut i = fresh(r.now + MS, false, 0.0, Request::Hold);
            i.joints.stamp_ns = r.now + MS + ahead;
            i.human_pose = Some(SensorSample {
                stamp_ns: r.now + MS + ahead,
                finite: true,
            });
            i
        });
        let t = r.now + MS + ahead;
        let want = if taken { (Some(t), Some(t)) } else { before };
        assert_eq!(
            (r.s.joint_stamp_ns, r.s.human_stamp_ns),
            want,
            "{ahead} ns ahead"
        );
    }
    // Older than the last taken: not taken, for each sensor.
    let mut r = Rig::new();
    r.tick(|t| fresh(t, false, 0.0, Request::Hold));
    let last = r.now;
    let v = r.tick(|t| {
        let mut i = fresh(t, false, 0.0, Request::Hold);
        i.ft_stamp_ns = last - 1;
        i.joints.stamp_ns = last - 1;
        i.human_pose = Some(SensorSample {
            stamp_ns: last - 1,
            finite: true,
        });
        i
    });
    assert_eq!(v.mode, Mode::Autonomous);
    assert_eq!(
        (r.s.ft_stamp_ns, r.s.joint_stamp_ns, r.s.human_stamp_ns),
        (Some(last), Some(last), Some(last))
    );
    // The same stamp again: taken (the stamp stays), not new, so a reading out of range that
    // comes with it is not range-checked again; a new stamp with it faults.
    let v = r.tick(|t| {
        let mut i = fresh(t, false, 0.0, Request::Hold);
        i.ft_stamp_ns = last;
        i.ft_raw[0] = 300.0;
        i
    });
    assert_eq!(v.mode, Mode::Autonomous);
    assert_eq!(r.s.ft_stamp_ns, Some(last));
    let v = r.tick(|t| {
        let mut i = fresh(t, false, 0.0, Request::Hold);
        i.ft_raw[0] = 300.0;
        i
    });
    assert_eq!(v.mode, Mode::Fault(FaultKind::FtOutOfRange));
}

/// A duration in the settings must be finite, >= 0 and < 1e6 s; the message names the field.
#[test]
fn durations_out_of_bounds_are_refused_by_name() {
    for (value, ok) in [
        (-1.0, false),
        (-1e-9, false),
        (1e6, false),
        (0.0, true),
        (3.0, true),
    ] {
        let c = SupervisorConfig {
            hold_after_conjoined_s: value,
            ..SupervisorConfig::default()
        };
        match SupervisorParams::new(&c) {
            Ok(p) => {
                assert!(ok, "{value} s accepted");
                assert_eq!(p.hold_ns, (value * 1e9) as u64);
            }
            Err(e) => {
                assert!(!ok, "{value} s refused: {e}");
                assert_eq!(e.field, "hold_after_conjoined_s", "{e}");
            }
        }
    }
}

/// What a fault refuses: nothing for `Hold`, `Faulted` for a motion, `SensorsNotValid` for a
/// reset while a sensor is still bad; a reset with valid data begins the hold.
#[test]
fn a_fault_says_why_it_refuses() {
    let mut r = Rig::new();
    r.tick(|t| fresh(t, false, 0.0, Request::Hold));
    let v = r.tick(|t| {
        let mut i = fresh(t, false, 0.0, Request::Hold);
        i.joints.finite = false;
        i
    });
    assert_eq!(v.event, Some(Event::Fault(FaultKind::JointStateNonFinite)));
    let v = r.tick(|t| fresh(t, false, 0.0, Request::Hold));
    assert_eq!((v.motion, v.refused), (MotionPermission::Stop, None));
    let v = r.tick(|t| fresh(t, false, 0.0, FREE));
    assert_eq!(v.refused, Some(Refusal::Faulted));
    let v = r.tick(|t| {
        let mut i = fresh(t, false, 0.0, Request::ResetFault);
        i.joints.finite = false;
        i
    });
    assert_eq!(v.refused, Some(Refusal::SensorsNotValid));
    assert_eq!(v.mode, Mode::Fault(FaultKind::JointStateNonFinite));
    let v = r.tick(|t| fresh(t, false, 0.0, Request::ResetFault));
    assert_eq!(v.event, Some(Event::FaultReset));
    assert_eq!(
        (v.mode, v.motion, v.refused),
        (Mode::Hold, MotionPermission::Hold, None)
    );
}

/// Before the sensors are ready, only staleness waits; bad values fault at once. Two ticks at the
/// same time are not a clock going backwards. A non-finite human pose faults while the motion
/// uses it.
#[test]
fn startup_faults_on_bad_values_and_a_repeated_time_is_not_backwards() {
    let mut r = Rig::new();
    let v = r.tick(|t| {
        let mut i = fresh(t, false, 0.0, Request::Hold);
        i.wrench_sensor[0] = f64::NAN;
        i
    });
    assert_eq!(v.mode, Mode::Fault(FaultKind::FtNonFinite));
    assert_eq!(v.event, Some(Event::Fault(FaultKind::FtNonFinite)));

    let mut r = Rig::new();
    r.tick(|t| fresh(t, false, 0.0, Request::Hold));
    let i = fresh(r.now, false, 0.0, FREE);
    let v = r.s.step(&r.p, &i);
    assert_eq!(
        (v.mode, v.motion),
        (Mode::Autonomous, MotionPermission::Free)
    );

    let v = r.tick(|t| {
        let mut i = fresh(t, false, 0.0, APPROACH);
        i.human_pose = Some(SensorSample {
            stamp_ns: t,
            finite: false,
        });
        i
    });
    assert_eq!(v.mode, Mode::Fault(FaultKind::HumanPoseNonFinite));
}
