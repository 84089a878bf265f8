//! The supervisor's rules, case by case and over random event sequences (checked by the monitor).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use mocaman_safety::*;
use proptest::prelude::*;

const MS: u64 = 1_000_000;

/// An autonomous motion that does not use the human pose, and the approach, which does.
const FREE: Request = Request::Autonomous {
    uses_human_pose: false,
};
const APPROACH: Request = Request::Autonomous {
    uses_human_pose: true,
};

fn params() -> SupervisorParams {
    SupervisorParams::new(&SupervisorConfig::default()).unwrap()
}

/// Inputs with every sensor fresh at `now`.
fn fresh(now: u64, switch: bool, force_n: f64, request: Request) -> SupervisorInput {
    SupervisorInput {
        now_ns: now,
        switch_closed: switch,
        ft_stamp_ns: now,
        ft_raw: [force_n, 0.0, 0.0, 0.0, 0.0, 0.0],
        wrench_sensor: [force_n, 0.0, 0.0, 0.0, 0.0, 0.0],
        joints: SensorSample {
            stamp_ns: now,
            finite: true,
        },
        human_pose: Some(SensorSample {
            stamp_ns: now,
            finite: true,
        }),
        request,
    }
}

struct Rig {
    p: SupervisorParams,
    s: SupervisorState,
    m: SafetyMonitor,
    now: u64,
}

impl Rig {
    fn new() -> Self {
        let p = params();
        let m = SafetyMonitor::new(&p);
        Self {
            p,
            s: SupervisorState::new(),
            m,
            now: 0,
        }
    }
    fn tick(&mut self, f: impl FnOnce(u64) -> SupervisorInput) -> Verdict {
        self.now += MS;
        let i = f(self.now);
        let v = self.s.step(&self.p, &i);
        self.m.observe(&i, &v).unwrap_or_else(|e| panic!("{e:?}"));
        v
    }
    /// Ready, switch closed and debounced, conjoined with arm priority.
    fn conjoined() -> Self {
        let mut r = Rig::new();
        let v = r.tick(|t| fresh(t, false, 0.0, Request::Hold));
        assert_eq!(v.event, Some(Event::Ready));
        for _ in 0..25 {
            r.tick(|t| fresh(t, true, 0.0, Request::Hold));
        }
        let v = r.tick(|t| fresh(t, true, 0.0, Request::Conjoined(Priority::Arm)));
        assert_eq!(v.mode, Mode::Conjoined(Priority::Arm));
        assert_eq!(v.motion, MotionPermission::Follow);
        r
    }
}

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
    assert!(
        SupervisorParams::new(&c)
            .unwrap_err()
            .contains("stamp_skew_s")
    );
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
                assert!(e.contains("hold_after_conjoined_s"), "{e}");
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

// The monitor on its own, fed hand-made verdicts: each property flags the verdict that breaks it
// and passes the one just inside it (so a monitor that never reports, or reports too early, fails).

fn verdict(mode: Mode, motion: MotionPermission) -> Verdict {
    Verdict {
        mode,
        motion,
        event: None,
        refused: None,
    }
}

const AUTO_HOLD: Verdict = Verdict {
    mode: Mode::Autonomous,
    motion: MotionPermission::Hold,
    event: None,
    refused: None,
};

/// A monitor that has seen one tick of fresh data at 1 ms.
fn monitor() -> SafetyMonitor {
    let mut m = SafetyMonitor::new(&params());
    m.observe(&fresh(MS, false, 0.0, Request::Hold), &AUTO_HOLD)
        .unwrap();
    m
}

/// A change that makes one sensor's data bad.
type Spoil = fn(&mut SupervisorInput);

fn bad_data(e: Result<(), Violation>) -> Option<&'static str> {
    match e {
        Err(Violation::BadDataDidNotStop { what, .. }) => Some(what),
        Ok(()) => None,
        Err(e) => panic!("{e:?}"),
    }
}

#[test]
fn the_monitor_reports_staleness_at_the_first_tick_past_each_watchdog() {
    let p = params();
    // FT (10 ms), joint state (5 ms), human pose (100 ms, only while a motion uses it).
    for (what, timeout) in [
        ("FT sensor", p.ft_timeout_ns),
        ("joint state", p.joint_timeout_ns),
        ("human pose", p.human_timeout_ns),
    ] {
        let input = |now: u64| {
            let mut i = fresh(now, false, 0.0, APPROACH);
            match what {
                "FT sensor" => i.ft_stamp_ns = MS,
                "joint state" => i.joints.stamp_ns = MS,
                _ => {
                    i.human_pose = Some(SensorSample {
                        stamp_ns: MS,
                        finite: true,
                    })
                }
            }
            i
        };
        let mut m = monitor();
        let auto_free = verdict(Mode::Autonomous, MotionPermission::Free);
        // Exactly the watchdog old: still fresh.
        assert_eq!(
            bad_data(m.observe(&input(MS + timeout), &auto_free)),
            None,
            "{what}"
        );
        // One nanosecond older: stale, and motion must stop.
        assert_eq!(
            bad_data(m.observe(&input(MS + timeout + 1), &auto_free)),
            Some(what),
            "{what}"
        );
        // Stopping is what the property asks.
        let stop = verdict(Mode::Fault(FaultKind::FtStale), MotionPermission::Stop);
        assert_eq!(bad_data(m.observe(&input(MS + timeout + 2), &stop)), None);
    }
    // The human pose is not watched while no motion uses it, even when none ever arrived.
    let mut m = SafetyMonitor::new(&p);
    let mut i = fresh(MS, false, 0.0, FREE);
    i.human_pose = None;
    let auto_free = verdict(Mode::Autonomous, MotionPermission::Free);
    assert_eq!(bad_data(m.observe(&i, &auto_free)), None);
    i.request = APPROACH;
    i.now_ns += MS;
    assert_eq!(bad_data(m.observe(&i, &auto_free)), Some("human pose"));
}

#[test]
fn the_monitor_takes_stamps_within_the_skew_only() {
    let p = params();
    let skew = p.skew_ns;
    for (ahead, taken) in [(skew, true), (skew + 1, false)] {
        let mut m = monitor();
        // A stamp `ahead` of the tick at 2 ms, then silence: stale after the watchdog from
        // that stamp if it was taken, else from the one at 1 ms.
        let mut i = fresh(2 * MS, false, 0.0, Request::Hold);
        i.ft_stamp_ns = 2 * MS + ahead;
        m.observe(&i, &AUTO_HOLD).unwrap();
        let newest = if taken { 2 * MS + ahead } else { MS };
        for (now, stale) in [
            (newest + p.ft_timeout_ns, false),
            (newest + p.ft_timeout_ns + 1, true),
        ] {
            let mut i = fresh(now, false, 0.0, Request::Hold);
            i.ft_stamp_ns = MS;
            let e = m.observe(&i, &AUTO_HOLD);
            assert_eq!(
                bad_data(e),
                stale.then_some("FT sensor"),
                "{ahead} ns ahead, at {now}"
            );
        }
    }
    // An older stamp does not refresh; the same stamp again is not a new sample, so its reading
    // is not range-checked again (as in the supervisor); a new one out of range is flagged.
    let mut m = monitor();
    let mut i = fresh(2 * MS, false, 0.0, Request::Hold);
    i.ft_stamp_ns = MS;
    i.ft_raw[0] = 300.0;
    assert_eq!(bad_data(m.observe(&i, &AUTO_HOLD)), None);
    let mut i = fresh(3 * MS, false, 0.0, Request::Hold);
    i.ft_stamp_ns = MS - 1;
    m.observe(&i, &AUTO_HOLD).unwrap();
    let mut i = fresh(MS + p.ft_timeout_ns + 1, false, 0.0, Request::Hold);
    i.ft_stamp_ns = MS - 1;
    assert_eq!(bad_data(m.observe(&i, &AUTO_HOLD)), Some("FT sensor"));
    let mut m = monitor();
    let mut i = fresh(2 * MS, false, 0.0, Request::Hold);
    i.ft_raw[0] = 300.0;
    assert_eq!(bad_data(m.observe(&i, &AUTO_HOLD)), Some("FT sensor"));
}

#[test]
fn the_monitor_flags_bad_values_of_each_sensor() {
    let p = params();
    let auto_free = verdict(Mode::Autonomous, MotionPermission::Free);
    // Range: exactly at it is fine, beyond it is not, per axis.
    for axis in 0..6 {
        for (value, bad) in [
            (p.ft_range[axis], false),
            (p.ft_range[axis].next_up(), true),
        ] {
            let mut m = monitor();
            let mut i = fresh(2 * MS, false, 0.0, FREE);
            i.ft_raw[axis] = -value;
            let e = m.observe(&i, &auto_free);
            assert_eq!(bad_data(e), bad.then_some("FT sensor"), "axis {axis}");
        }
    }
    // Non-finite values, fresh stamps.
    let cases: [(Spoil, &str); 4] = [
        (|i| i.wrench_sensor[1] = f64::NAN, "FT sensor"),
        (|i| i.ft_raw[4] = f64::NEG_INFINITY, "FT sensor"),
        (|i| i.joints.finite = false, "joint state"),
        (
            |i| {
                i.human_pose = Some(SensorSample {
                    stamp_ns: i.now_ns,
                    finite: false,
                })
            },
            "human pose",
        ),
    ];
    for (spoil, what) in cases {
        let mut m = monitor();
        let mut i = fresh(2 * MS, false, 0.0, APPROACH);
        spoil(&mut i);
        assert_eq!(bad_data(m.observe(&i, &auto_free)), Some(what));
        let mut m = monitor();
        let stop = verdict(Mode::Fault(FaultKind::FtNonFinite), MotionPermission::Stop);
        assert_eq!(bad_data(m.observe(&i, &stop)), None, "{what}");
    }
    // A non-finite pose is fine while no motion uses it; valid data with free motion is fine.
    let mut m = monitor();
    let mut i = fresh(2 * MS, false, 0.0, FREE);
    i.human_pose = Some(SensorSample {
        stamp_ns: i.now_ns,
        finite: false,
    });
    assert_eq!(bad_data(m.observe(&i, &auto_free)), None);
    let mut m = monitor();
    assert_eq!(
        bad_data(m.observe(&fresh(2 * MS, false, 0.0, APPROACH), &auto_free)),
        None
    );
}

#[test]
fn the_monitor_flags_a_clock_going_backwards_only() {
    let mut m = monitor();
    let auto_free = verdict(Mode::Autonomous, MotionPermission::Free);
    m.observe(&fresh(5 * MS, false, 0.0, FREE), &auto_free)
        .unwrap();
    // The same time again is not backwards.
    m.observe(&fresh(5 * MS, false, 0.0, FREE), &auto_free)
        .unwrap();
    let back = fresh(5 * MS - 1, false, 0.0, FREE);
    assert_eq!(bad_data(m.observe(&back, &auto_free)), Some("tick clock"));
    let stop = verdict(
        Mode::Fault(FaultKind::ClockBackwards),
        MotionPermission::Stop,
    );
    assert_eq!(bad_data(m.observe(&back, &stop)), None);
    assert_eq!(m.ticks(), 5);
}

#[test]
fn the_monitor_checks_the_debounce_and_the_clamp_capacity_to_the_edge() {
    let p = params();
    let conj = verdict(Mode::Conjoined(Priority::Arm), MotionPermission::Follow);
    // Switch closed from 2 ms: conjoined 1 ns before 2 ms + debounce is flagged.
    let mut m = monitor();
    m.observe(&fresh(2 * MS, true, 0.0, Request::Hold), &AUTO_HOLD)
        .unwrap();
    let early = fresh(2 * MS + p.debounce_ns - 1, true, 0.0, Request::Hold);
    let e = m.observe(&early, &conj);
    assert!(
        matches!(e, Err(Violation::ConjoinedWithSwitchOpen { .. })),
        "{e:?}"
    );
    let conjoined_monitor = || {
        let mut m = monitor();
        m.observe(&fresh(2 * MS, true, 0.0, Request::Hold), &AUTO_HOLD)
            .unwrap();
        m.observe(
            &fresh(2 * MS + p.debounce_ns, true, 0.0, Request::Hold),
            &conj,
        )
        .unwrap();
        m
    };
    // Capacity: the norms, to the edge.
    let lim_f = p.force_limit_n;
    let lim_m = p.moment_limit_nm;
    for (w, over) in [
        ([lim_f, 0.0, 0.0, 0.0, 0.0, 0.0], false),
        ([0.0, 0.0, 0.0, 0.0, 0.0, lim_m], false),
        ([21.0, 21.0, 21.0, 1.2, 1.2, 1.2], false),
        ([lim_f.next_up(), 0.0, 0.0, 0.0, 0.0, 0.0], true),
        ([22.0, 22.0, 22.0, 0.0, 0.0, 0.0], true),
        ([0.0, 0.0, 0.0, 0.0, lim_m.next_up(), 0.0], true),
        ([0.0, 0.0, 0.0, 1.25, 1.25, 1.25], true),
    ] {
        let mut m = conjoined_monitor();
        let mut i = fresh(3 * MS + p.debounce_ns, true, 0.0, Request::Hold);
        i.wrench_sensor = w;
        let e = m.observe(&i, &conj);
        assert_eq!(
            matches!(e, Err(Violation::ConjoinedAboveClampCapacity { .. })),
            over,
            "{w:?}: {e:?}"
        );
        if !over {
            assert_eq!(e, Ok(()), "{w:?}");
        }
    }
}

#[test]
fn the_monitor_checks_the_hold_to_the_nanosecond() {
    let p = params();
    let conj = verdict(Mode::Conjoined(Priority::Arm), MotionPermission::Follow);
    let auto_free = verdict(Mode::Autonomous, MotionPermission::Free);
    // Free motion right after the start, with no conjoined mode before: fine.
    let mut m = SafetyMonitor::new(&p);
    m.observe(&fresh(MS, false, 0.0, FREE), &auto_free).unwrap();
    m.observe(&fresh(2 * MS, false, 0.0, FREE), &auto_free)
        .unwrap();
    // Conjoined from 1 ms + debounce, ended at `end`.
    let mut m = SafetyMonitor::new(&p);
    m.observe(&fresh(MS, true, 0.0, Request::Hold), &AUTO_HOLD)
        .unwrap();
    let end = MS + p.debounce_ns + MS;
    m.observe(&fresh(end - MS, true, 0.0, Request::Hold), &conj)
        .unwrap();
    let hold = verdict(Mode::Hold, MotionPermission::Hold);
    m.observe(&fresh(end, false, 0.0, Request::Hold), &hold)
        .unwrap();
    // Within the hold: Hold and Stop are fine, Free is not, up to the last nanosecond.
    for (t, v) in [
        (end + MS, hold),
        (end + 2 * MS, verdict(Mode::Hold, MotionPermission::Stop)),
    ] {
        m.observe(&fresh(t, false, 0.0, Request::Hold), &v).unwrap();
    }
    let last = end + p.hold_ns - 1;
    let mut probe = m.clone();
    let e = probe.observe(&fresh(last, false, 0.0, FREE), &auto_free);
    assert!(
        matches!(e, Err(Violation::MotionDuringHold { ended_ns, .. }) if ended_ns == end),
        "{e:?}"
    );
    m.observe(&fresh(last, false, 0.0, FREE), &hold).unwrap();
    // The hold over: free motion is fine.
    m.observe(&fresh(end + p.hold_ns, false, 0.0, FREE), &auto_free)
        .unwrap();
}

#[test]
fn the_monitor_checks_faults_clear_only_on_reset_and_motion_matches_the_mode() {
    let stop = verdict(Mode::Fault(FaultKind::FtStale), MotionPermission::Stop);
    // Staying faulted is fine, whatever the request.
    let mut m = monitor();
    m.observe(&fresh(2 * MS, false, 0.0, Request::Hold), &stop)
        .unwrap();
    m.observe(&fresh(3 * MS, false, 0.0, FREE), &stop).unwrap();
    let mut cleared = m.clone();
    // Cleared on a reset: fine; cleared otherwise: flagged.
    cleared
        .observe(&fresh(4 * MS, false, 0.0, Request::ResetFault), &AUTO_HOLD)
        .unwrap();
    let e = m.observe(&fresh(4 * MS, false, 0.0, FREE), &AUTO_HOLD);
    assert!(
        matches!(e, Err(Violation::FaultClearedWithoutReset { .. })),
        "{e:?}"
    );
    // Free only when autonomous, Follow only when conjoined.
    for (mode, motion, ok) in [
        (Mode::Autonomous, MotionPermission::Free, true),
        (Mode::Hold, MotionPermission::Free, false),
        (Mode::Startup, MotionPermission::Free, false),
        (Mode::Autonomous, MotionPermission::Follow, false),
        (Mode::Hold, MotionPermission::Hold, true),
        (Mode::Startup, MotionPermission::Stop, true),
    ] {
        let mut m = monitor();
        let e = m.observe(&fresh(2 * MS, false, 0.0, FREE), &verdict(mode, motion));
        if ok {
            assert_eq!(e, Ok(()), "{mode:?} {motion:?}");
        } else {
            assert!(
                matches!(e, Err(Violation::MotionInWrongMode { .. })),
                "{mode:?} {motion:?}: {e:?}"
            );
        }
    }
}
