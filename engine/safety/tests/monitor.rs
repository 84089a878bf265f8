//! The test monitor (`SafetyMonitor`) on its own.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use mocaman_safety::*;

mod common;
use common::*;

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
