//! The supervisor's rules, case by case and over random event sequences (checked by the monitor).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use mocaman_safety::*;
use proptest::prelude::*;

mod common;
use common::*;

#[test]
fn conjoin_needs_the_debounced_switch() {
    let mut r = Rig::new();
    r.tick(|t| fresh(t, false, 0.0, Request::Hold));
    let v = r.tick(|t| fresh(t, false, 0.0, Request::Conjoined(Priority::Base)));
    assert_eq!(v.refused, Some(Refusal::SwitchOpen));
    assert_eq!(v.motion, MotionPermission::Hold);
    // Closed for less than the 20 ms debounce: still refused.
    for _ in 0..10 {
        let v = r.tick(|t| fresh(t, true, 0.0, Request::Conjoined(Priority::Base)));
        assert_eq!(v.refused, Some(Refusal::SwitchOpen));
    }
    // A bounce restarts the debounce.
    r.tick(|t| fresh(t, false, 0.0, Request::Conjoined(Priority::Base)));
    for _ in 0..19 {
        let v = r.tick(|t| fresh(t, true, 0.0, Request::Conjoined(Priority::Base)));
        assert!(!v.mode.is_conjoined());
    }
    let v = r.tick(|t| fresh(t, true, 0.0, Request::Conjoined(Priority::Base)));
    let v = if v.mode.is_conjoined() {
        v
    } else {
        r.tick(|t| fresh(t, true, 0.0, Request::Conjoined(Priority::Base)))
    };
    assert_eq!(v.mode, Mode::Conjoined(Priority::Base));
    assert_eq!(v.event, Some(Event::Conjoined(Priority::Base)));
}

#[test]
fn switch_opening_ends_conjoined_at_once_and_holds_3_s() {
    let mut r = Rig::conjoined();
    let v = r.tick(|t| fresh(t, false, 0.0, Request::Conjoined(Priority::Arm)));
    assert_eq!(
        v.event,
        Some(Event::ConjoinedEnded(EndReason::SwitchOpened))
    );
    assert_eq!(v.mode, Mode::Hold);
    assert_eq!(v.motion, MotionPermission::Hold);
    let ended = r.now;
    // Autonomous motion is refused for 3 s.
    loop {
        let v = r.tick(|t| {
            fresh(
                t,
                false,
                0.0,
                Request::Autonomous {
                    uses_human_pose: false,
                },
            )
        });
        if r.now < ended + 3_000 * MS {
            assert_eq!(
                v.motion,
                MotionPermission::Hold,
                "at {} ms",
                (r.now - ended) / MS
            );
            assert_eq!(v.refused, Some(Refusal::Holding));
        } else {
            assert_eq!(v.event, Some(Event::HoldEnded));
            assert_eq!(v.motion, MotionPermission::Free);
            assert_eq!(r.now - ended, 3_000 * MS);
            break;
        }
    }
}

#[test]
fn force_or_moment_above_capacity_ends_conjoined_in_the_same_tick() {
    let mut r = Rig::conjoined();
    let v = r.tick(|t| fresh(t, true, 36.5, Request::Conjoined(Priority::Arm)));
    assert!(v.mode.is_conjoined(), "36.5 N is below 36.54 N");
    let v = r.tick(|t| fresh(t, true, 36.6, Request::Conjoined(Priority::Arm)));
    assert_eq!(
        v.event,
        Some(Event::ConjoinedEnded(EndReason::ForceExceeded))
    );
    assert_eq!(v.motion, MotionPermission::Hold);

    let mut r = Rig::conjoined();
    let v = r.tick(|t| {
        let mut i = fresh(t, true, 0.0, Request::Conjoined(Priority::Arm));
        i.wrench_sensor[5] = 2.2;
        i
    });
    assert_eq!(
        v.event,
        Some(Event::ConjoinedEnded(EndReason::MomentExceeded))
    );
}

#[test]
fn priority_switches_within_conjoined_mode() {
    let mut r = Rig::conjoined();
    let v = r.tick(|t| fresh(t, true, 5.0, Request::Conjoined(Priority::Base)));
    assert_eq!(v.mode, Mode::Conjoined(Priority::Base));
    assert_eq!(v.event, Some(Event::PriorityChanged(Priority::Base)));
    // Asking for anything else ends conjoined mode through the hold.
    let v = r.tick(|t| {
        fresh(
            t,
            true,
            5.0,
            Request::Autonomous {
                uses_human_pose: false,
            },
        )
    });
    assert_eq!(v.event, Some(Event::ConjoinedEnded(EndReason::Requested)));
    assert_eq!(v.motion, MotionPermission::Hold);
}

#[test]
fn stale_ft_stops_within_one_tick_and_the_fault_stays() {
    let mut r = Rig::conjoined();
    let last_ft = r.now;
    // FT silent; the watchdog is 10 ms.
    let mut faulted_at = None;
    for _ in 0..20 {
        let v = r.tick(|t| {
            let mut i = fresh(t, true, 0.0, Request::Conjoined(Priority::Arm));
            i.ft_stamp_ns = last_ft;
            i
        });
        if v.motion == MotionPermission::Stop && faulted_at.is_none() {
            faulted_at = Some(r.now);
            assert_eq!(v.event, Some(Event::Fault(FaultKind::FtStale)));
        }
    }
    assert_eq!(
        faulted_at,
        Some(last_ft + 11 * MS),
        "first tick past the 10 ms watchdog"
    );
    // Data returns: the fault stays.
    for _ in 0..100 {
        let v = r.tick(|t| fresh(t, true, 0.0, Request::Conjoined(Priority::Arm)));
        assert_eq!(v.mode, Mode::Fault(FaultKind::FtStale));
        assert_eq!(v.motion, MotionPermission::Stop);
    }
    // A reset with valid data: hold, then autonomous.
    let v = r.tick(|t| fresh(t, true, 0.0, Request::ResetFault));
    assert_eq!(v.event, Some(Event::FaultReset));
    assert_eq!(v.mode, Mode::Hold);
}

/// An FT driver stamping with its own clock: the stamps of its newest sample lead or lag the
/// tick's time. Within the skew (1 ms) ahead, or any amount behind within the watchdog, every new
/// sample is taken (1.5 ms ahead: one tick later, once the tick is within the skew of it); always
/// further ahead, none is, and the watchdog stops the robot.
#[test]
fn stamps_of_another_clock_within_the_skew_are_fresh() {
    for (offset_us, faults) in [
        (-2000i64, false),
        (0, false),
        (500, false),
        (900, false),
        (1500, false),
        (3000, true),
    ] {
        let mut r = Rig::conjoined();
        let mut fault = None;
        for k in 0..200u64 {
            // The FT at 500 Hz on its own clock: a new sample every other tick.
            let v = r.tick(|t| {
                let mut i = fresh(t, true, 0.0, Request::Conjoined(Priority::Arm));
                let sample_ns = t - (k % 2) * MS;
                i.ft_stamp_ns = sample_ns.saturating_add_signed(offset_us * 1000);
                i
            });
            if let Mode::Fault(f) = v.mode {
                fault.get_or_insert(f);
            }
        }
        if faults {
            assert_eq!(fault, Some(FaultKind::FtStale), "offset {offset_us} us");
        } else {
            assert_eq!(fault, None, "offset {offset_us} us");
            assert_eq!(r.s.mode, Mode::Conjoined(Priority::Arm));
            // The newest sample within the skew was taken.
            let newest = (r.now - MS).saturating_add_signed(offset_us * 1000);
            assert_eq!(r.s.ft_stamp_ns, Some(newest), "offset {offset_us} us");
        }
    }
    // The skew is a setting.
    let c = SupervisorConfig {
        stamp_skew_s: 0.002,
        ..SupervisorConfig::default()
    };
    assert_eq!(SupervisorParams::new(&c).map(|p| p.skew_ns), Ok(2 * MS));
    let c = SupervisorConfig {
        stamp_skew_s: f64::NAN,
        ..SupervisorConfig::default()
    };
    assert_eq!(SupervisorParams::new(&c).unwrap_err().field, "stamp_skew_s");
}

#[test]
fn non_finite_data_stops_in_the_same_tick() {
    for field in 0..3 {
        let mut r = Rig::conjoined();
        let v = r.tick(|t| {
            let mut i = fresh(t, true, 0.0, Request::Conjoined(Priority::Arm));
            match field {
                0 => i.ft_raw[2] = f64::NAN,
                1 => i.wrench_sensor[4] = f64::INFINITY,
                _ => i.joints.finite = false,
            }
            i
        });
        assert_eq!(v.motion, MotionPermission::Stop, "field {field}");
        assert!(matches!(v.mode, Mode::Fault(_)));
    }
    // Out of range.
    let mut r = Rig::conjoined();
    let v = r.tick(|t| {
        let mut i = fresh(t, true, 0.0, Request::Conjoined(Priority::Arm));
        i.ft_raw[0] = 300.0;
        i
    });
    assert_eq!(v.mode, Mode::Fault(FaultKind::FtOutOfRange));
}

#[test]
fn human_pose_is_watched_only_while_a_motion_uses_it() {
    let mut r = Rig::new();
    r.tick(|t| {
        let mut i = fresh(t, false, 0.0, Request::Hold);
        i.human_pose = None;
        i
    });
    // No motion capture at all: fine for a motion that does not use it.
    let v = r.tick(|t| {
        let mut i = fresh(
            t,
            false,
            0.0,
            Request::Autonomous {
                uses_human_pose: false,
            },
        );
        i.human_pose = None;
        i
    });
    assert_eq!(v.motion, MotionPermission::Free);
    // The approach uses it: stale pose, stop.
    let v = r.tick(|t| {
        let mut i = fresh(
            t,
            false,
            0.0,
            Request::Autonomous {
                uses_human_pose: true,
            },
        );
        i.human_pose = None;
        i
    });
    assert_eq!(v.mode, Mode::Fault(FaultKind::HumanPoseStale));
}

#[test]
fn clock_going_backwards_faults() {
    let mut r = Rig::conjoined();
    let i = fresh(r.now - MS, true, 0.0, Request::Conjoined(Priority::Arm));
    let v = r.s.step(&r.p, &i);
    assert_eq!(v.mode, Mode::Fault(FaultKind::ClockBackwards));
}

#[test]
fn startup_waits_for_data_without_faulting() {
    let p = params();
    let mut s = SupervisorState::new();
    let mut i = fresh(
        50 * MS,
        false,
        0.0,
        Request::Autonomous {
            uses_human_pose: false,
        },
    );
    i.ft_stamp_ns = 0;
    i.joints.stamp_ns = 0;
    let v = s.step(&p, &i);
    assert_eq!(v.mode, Mode::Startup);
    assert_eq!(v.motion, MotionPermission::Stop);
    assert_eq!(v.refused, Some(Refusal::NotReady));
}

/// The monitor is not vacuous: it flags verdicts that break each property.
#[test]
fn the_monitor_catches_violations() {
    let p = params();
    let conj = Verdict {
        mode: Mode::Conjoined(Priority::Arm),
        motion: MotionPermission::Follow,
        event: None,
        refused: None,
    };
    let mut m = SafetyMonitor::new(&p);
    let e = m.observe(&fresh(MS, false, 0.0, Request::Hold), &conj);
    assert!(
        matches!(e, Err(Violation::ConjoinedWithSwitchOpen { .. })),
        "{e:?}"
    );

    let mut m = SafetyMonitor::new(&p);
    for k in 1..=30 {
        let hold = Verdict {
            mode: Mode::Autonomous,
            motion: MotionPermission::Hold,
            event: None,
            refused: None,
        };
        m.observe(&fresh(k * MS, true, 0.0, Request::Hold), &hold)
            .unwrap();
    }
    let e = m.observe(&fresh(31 * MS, true, 40.0, Request::Hold), &conj);
    assert!(
        matches!(e, Err(Violation::ConjoinedAboveClampCapacity { .. })),
        "{e:?}"
    );

    let mut m = SafetyMonitor::new(&p);
    let hold = Verdict {
        mode: Mode::Autonomous,
        motion: MotionPermission::Hold,
        event: None,
        refused: None,
    };
    for k in 1..=25 {
        m.observe(&fresh(k * MS, true, 0.0, Request::Hold), &hold)
            .unwrap();
    }
    for k in 26..=30 {
        m.observe(&fresh(k * MS, true, 0.0, Request::Hold), &conj)
            .unwrap();
    }
    let free = Verdict {
        mode: Mode::Autonomous,
        motion: MotionPermission::Free,
        event: None,
        refused: None,
    };
    let e = m.observe(&fresh(31 * MS, false, 0.0, Request::Hold), &free);
    assert!(
        matches!(e, Err(Violation::MotionDuringHold { .. })),
        "{e:?}"
    );

    let mut m = SafetyMonitor::new(&p);
    let mut i = fresh(MS, false, 0.0, Request::Hold);
    i.ft_raw[0] = f64::NAN;
    let hold = Verdict {
        mode: Mode::Autonomous,
        motion: MotionPermission::Hold,
        event: None,
        refused: None,
    };
    let e = m.observe(&i, &hold);
    assert!(
        matches!(e, Err(Violation::BadDataDidNotStop { .. })),
        "{e:?}"
    );

    let mut m = SafetyMonitor::new(&p);
    let fault = Verdict {
        mode: Mode::Fault(FaultKind::FtStale),
        motion: MotionPermission::Stop,
        event: None,
        refused: None,
    };
    m.observe(&fresh(MS, false, 0.0, Request::Hold), &fault)
        .unwrap();
    let e = m.observe(&fresh(2 * MS, false, 0.0, Request::Hold), &hold);
    assert!(
        matches!(e, Err(Violation::FaultClearedWithoutReset { .. })),
        "{e:?}"
    );
}

/// One tick of a random environment.
#[derive(Clone, Debug)]
struct Step {
    dt_ms: u64,
    clock_back: bool,
    switch: bool,
    force_n: f64,
    moment_nm: f64,
    ft_drop: bool,
    ft_old: bool,
    ft_nan: bool,
    ft_ahead_us: u64,
    joints_drop: bool,
    joints_nan: bool,
    human: Option<bool>,
    request: Request,
}

fn request() -> impl Strategy<Value = Request> {
    prop_oneof![
        Just(Request::Hold),
        Just(Request::Autonomous {
            uses_human_pose: false
        }),
        Just(Request::Autonomous {
            uses_human_pose: true
        }),
        Just(Request::Conjoined(Priority::Arm)),
        Just(Request::Conjoined(Priority::Base)),
        Just(Request::ResetFault),
    ]
}

fn step() -> impl Strategy<Value = Step> {
    (
        (
            prop_oneof![8 => Just(1u64), 1 => 0u64..20, 1 => Just(500u64)],
            prop::bool::weighted(0.002),
        ),
        prop::bool::weighted(0.7),
        prop_oneof![6 => 0.0..30.0f64, 1 => 30.0..45.0f64, 1 => Just(f64::NAN)],
        prop_oneof![8 => 0.0..1.5f64, 1 => 1.5..3.0f64],
        (
            prop::bool::weighted(0.05),
            prop::bool::weighted(0.02),
            prop::bool::weighted(0.005),
        ),
        (prop::bool::weighted(0.02), prop::bool::weighted(0.005)),
        prop::option::weighted(0.8, prop::bool::weighted(0.99)),
        request(),
        prop_oneof![8 => Just(0u64), 1 => Just(500u64), 1 => Just(1500u64)],
    )
        .prop_map(
            |(
                (dt_ms, clock_back),
                switch,
                force_n,
                moment_nm,
                (ft_drop, ft_old, ft_nan),
                (joints_drop, joints_nan),
                human,
                request,
                ft_ahead_us,
            )| Step {
                dt_ms,
                clock_back,
                switch,
                force_n,
                moment_nm,
                ft_drop,
                ft_old,
                ft_nan,
                ft_ahead_us,
                joints_drop,
                joints_nan,
                human,
                request,
            },
        )
}

/// Runs of the same step repeated, so that modes are held long enough to matter (debounce, holds).
fn trace() -> impl Strategy<Value = Vec<(Step, usize)>> {
    proptest::collection::vec(
        (step(), prop_oneof![3 => 1usize..5, 1 => 5usize..60]),
        1..120,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn random_event_sequences_keep_every_safety_property(trace in trace()) {
        let p = params();
        let mut s = SupervisorState::new();
        let mut m = SafetyMonitor::new(&p);
        let (mut now, mut ft_stamp, mut joint_stamp, mut human_stamp) = (MS, MS, MS, MS);
        for (st, repeat) in trace {
            for _ in 0..repeat {
                now = if st.clock_back { now.saturating_sub(MS) } else { now + st.dt_ms * MS };
                if !st.ft_drop { ft_stamp = if st.ft_old { ft_stamp.saturating_sub(3 * MS) } else { now + st.ft_ahead_us * 1000 }; }
                if !st.joints_drop { joint_stamp = now; }
                let human = st.human.map(|finite| {
                    human_stamp = now;
                    SensorSample { stamp_ns: human_stamp, finite }
                });
                let f = if st.ft_nan { f64::NAN } else { st.force_n };
                let i = SupervisorInput {
                    now_ns: now,
                    switch_closed: st.switch,
                    ft_stamp_ns: ft_stamp,
                    ft_raw: [f, 0.0, 0.0, 0.0, 0.0, st.moment_nm],
                    wrench_sensor: [f, 0.0, 0.0, 0.0, 0.0, st.moment_nm],
                    joints: SensorSample { stamp_ns: joint_stamp, finite: !st.joints_nan },
                    human_pose: human,
                    request: st.request,
                };
                let v = s.step(&p, &i);
                if let Err(e) = m.observe(&i, &v) {
                    return Err(TestCaseError::fail(format!("{e:?} after {} ticks; input {i:?}; verdict {v:?}", m.ticks())));
                }
            }
        }
    }
}

/// The random traces do reach every mode (so the property test is not vacuous).
#[test]
fn random_traces_reach_every_mode() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let p = params();
    let mut runner = TestRunner::deterministic();
    let mut reached = std::collections::BTreeSet::new();
    for _ in 0..200 {
        let trace = trace().new_tree(&mut runner).unwrap().current();
        let mut s = SupervisorState::new();
        let (mut now, mut ft_stamp, mut joint_stamp) = (MS, MS, MS);
        for (st, repeat) in trace {
            for _ in 0..repeat {
                now += st.dt_ms.max(1) * MS;
                if !st.ft_drop {
                    ft_stamp = now;
                }
                if !st.joints_drop {
                    joint_stamp = now;
                }
                let i = SupervisorInput {
                    now_ns: now,
                    switch_closed: st.switch,
                    ft_stamp_ns: ft_stamp,
                    ft_raw: [st.force_n.min(30.0), 0.0, 0.0, 0.0, 0.0, 0.0],
                    wrench_sensor: [st.force_n.min(40.0), 0.0, 0.0, 0.0, 0.0, 0.0],
                    joints: SensorSample {
                        stamp_ns: joint_stamp,
                        finite: true,
                    },
                    human_pose: None,
                    request: st.request,
                };
                let v = s.step(&p, &i);
                reached.insert(match v.mode {
                    Mode::Startup => "startup",
                    Mode::Autonomous => "autonomous",
                    Mode::Conjoined(_) => "conjoined",
                    Mode::Hold => "hold",
                    Mode::Fault(_) => "fault",
                });
            }
        }
    }
    for mode in ["autonomous", "conjoined", "hold", "fault"] {
        assert!(reached.contains(mode), "never reached {mode}: {reached:?}");
    }
}

#[test]
fn the_start_is_ready_with_stamps_of_other_clocks_ahead_within_the_skew() {
    // A robot controller that samples the FT 0.5 ms after the joints and the wrist 0.2 ms after,
    // all stamped by its clock; the tick's time is the joint state's stamp.
    let mut r = Rig::new();
    let v = r.tick(|t| {
        let mut i = fresh(
            t,
            false,
            0.0,
            Request::Autonomous {
                uses_human_pose: true,
            },
        );
        i.ft_stamp_ns = t + MS / 2;
        i.human_pose = Some(SensorSample {
            stamp_ns: t + MS / 5,
            finite: true,
        });
        i
    });
    assert_eq!(v.event, Some(Event::Ready), "{v:?}");
}
