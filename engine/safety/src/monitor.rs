//! The safety properties as a run-time monitor over a trace of (input, verdict) pairs.
//!
//! The monitor keeps its own record of sensor freshness and of the switch, written separately from
//! the supervisor, and checks on every tick:
//! 1. never conjoined unless the switch has read closed for the debounce time, without a gap;
//! 2. never conjoined with the interaction force or moment above the clamp capacity (so a force above
//!    the threshold ends conjoined mode in the same tick);
//! 3. within the hold time after conjoined mode ends, the motion is `Hold` or `Stop` (zero base twist,
//!    arm still), and nothing autonomous starts;
//! 4. a tick with stale, non-finite (whatever its stamp) or out-of-range data, or a clock going
//!    backwards, commands `Stop`;
//! 5. a fault never clears without a `ResetFault` request;
//! 6. `Free` motion only in autonomous mode, `Follow` only in conjoined mode.
//!
//! The property tests here, the model checker and the simulator's concrete runs use this same code.

use crate::supervisor::{
    Mode, MotionPermission, Request, SupervisorInput, SupervisorParams, Verdict,
};

/// A broken property, with the tick time (ns).
#[derive(Clone, Debug, PartialEq)]
pub enum Violation {
    /// Property 1.
    ConjoinedWithSwitchOpen {
        /// Tick time (ns).
        now_ns: u64,
    },
    /// Property 2.
    ConjoinedAboveClampCapacity {
        /// Tick time (ns).
        now_ns: u64,
        /// Force (N) and moment (N m) norms.
        force_n: f64,
        /// Moment norm (N m).
        moment_nm: f64,
    },
    /// Property 3.
    MotionDuringHold {
        /// Tick time (ns).
        now_ns: u64,
        /// When conjoined mode ended (ns).
        ended_ns: u64,
        /// What was allowed.
        motion: MotionPermission,
    },
    /// Property 4.
    BadDataDidNotStop {
        /// Tick time (ns).
        now_ns: u64,
        /// Which data.
        what: &'static str,
        /// What was allowed.
        motion: MotionPermission,
    },
    /// Property 5.
    FaultClearedWithoutReset {
        /// Tick time (ns).
        now_ns: u64,
    },
    /// Property 6.
    MotionInWrongMode {
        /// Tick time (ns).
        now_ns: u64,
        /// The mode.
        mode: Mode,
        /// What was allowed.
        motion: MotionPermission,
    },
}

/// Freshness of one sensor, tracked by the monitor.
#[derive(Clone, Copy, Debug, Default)]
struct Freshness {
    newest_ns: Option<u64>,
}

impl Freshness {
    /// Record a sample; true when it is newer than every earlier one and not more than `skew`
    /// ahead of `now`.
    fn record(&mut self, stamp: u64, now: u64, skew: u64) -> bool {
        if stamp <= now.saturating_add(skew) && self.newest_ns.is_none_or(|n| stamp > n) {
            self.newest_ns = Some(stamp);
            return true;
        }
        false
    }
    fn stale(&self, now: u64, timeout: u64) -> bool {
        match self.newest_ns {
            Some(n) => now.saturating_sub(n) > timeout,
            None => true,
        }
    }
}

/// The monitor's state.
#[derive(Clone, Debug)]
pub struct SafetyMonitor {
    params: SupervisorParams,
    prev_mode: Mode,
    prev_now: Option<u64>,
    switch_closed_since: Option<u64>,
    conjoined_ended_ns: Option<u64>,
    ft: Freshness,
    joints: Freshness,
    human: Freshness,
    ticks: u64,
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl SafetyMonitor {
    /// A monitor for a supervisor with these parameters, starting in [`Mode::Startup`].
    pub fn new(params: &SupervisorParams) -> Self {
        Self {
            params: params.clone(),
            prev_mode: Mode::Startup,
            prev_now: None,
            switch_closed_since: None,
            conjoined_ended_ns: None,
            ft: Freshness::default(),
            joints: Freshness::default(),
            human: Freshness::default(),
            ticks: 0,
        }
    }

    /// Ticks observed.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Check one tick.
    pub fn observe(&mut self, i: &SupervisorInput, v: &Verdict) -> Result<(), Violation> {
        self.ticks += 1;
        let now = i.now_ns;
        let p = &self.params;
        let clock_back = self.prev_now.is_some_and(|t| now < t);
        if !clock_back {
            self.prev_now = Some(now);
        }
        if i.switch_closed {
            self.switch_closed_since.get_or_insert(now);
        } else {
            self.switch_closed_since = None;
        }
        let ft_new = self.ft.record(i.ft_stamp_ns, now, self.params.skew_ns);
        self.joints
            .record(i.joints.stamp_ns, now, self.params.skew_ns);
        if let Some(h) = i.human_pose {
            self.human.record(h.stamp_ns, now, self.params.skew_ns);
        }

        // 1.
        if v.mode.is_conjoined() {
            let debounced = self
                .switch_closed_since
                .is_some_and(|since| now.saturating_sub(since) >= p.debounce_ns);
            if !debounced {
                return Err(Violation::ConjoinedWithSwitchOpen { now_ns: now });
            }
            // 2.
            let (f, m) = (norm(&i.wrench_sensor[..3]), norm(&i.wrench_sensor[3..]));
            let within = |value: f64, limit: f64| value <= limit; // false for NaN
            if !(within(f, p.force_limit_n) && within(m, p.moment_limit_nm)) {
                return Err(Violation::ConjoinedAboveClampCapacity {
                    now_ns: now,
                    force_n: f,
                    moment_nm: m,
                });
            }
        }
        // 3.
        if self.prev_mode.is_conjoined() && !v.mode.is_conjoined() {
            self.conjoined_ended_ns = Some(now);
        }
        if let Some(ended) = self.conjoined_ended_ns
            && now < ended.saturating_add(p.hold_ns)
            && !matches!(v.motion, MotionPermission::Hold | MotionPermission::Stop)
        {
            return Err(Violation::MotionDuringHold {
                now_ns: now,
                ended_ns: ended,
                motion: v.motion,
            });
        }
        // 4.
        let ft_bad_value = !i
            .ft_raw
            .iter()
            .chain(&i.wrench_sensor)
            .all(|x| x.is_finite())
            || (ft_new && i.ft_raw.iter().zip(&p.ft_range).any(|(x, r)| x.abs() > *r));
        let uses_human = matches!(
            i.request,
            Request::Autonomous {
                uses_human_pose: true
            }
        );
        let bad = if clock_back {
            Some("tick clock")
        } else if ft_bad_value || self.ft.stale(now, p.ft_timeout_ns) {
            Some("FT sensor")
        } else if !i.joints.finite || self.joints.stale(now, p.joint_timeout_ns) {
            Some("joint state")
        } else if uses_human
            && (i.human_pose.is_some_and(|h| !h.finite)
                || self.human.stale(now, p.human_timeout_ns))
        {
            Some("human pose")
        } else {
            None
        };
        if let Some(what) = bad
            && v.motion != MotionPermission::Stop
        {
            return Err(Violation::BadDataDidNotStop {
                now_ns: now,
                what,
                motion: v.motion,
            });
        }
        // 5.
        if matches!(self.prev_mode, Mode::Fault(_))
            && !matches!(v.mode, Mode::Fault(_))
            && i.request != Request::ResetFault
        {
            return Err(Violation::FaultClearedWithoutReset { now_ns: now });
        }
        // 6.
        let consistent = match v.motion {
            MotionPermission::Free => v.mode == Mode::Autonomous,
            MotionPermission::Follow => v.mode.is_conjoined(),
            MotionPermission::Hold | MotionPermission::Stop => true,
        };
        if !consistent {
            return Err(Violation::MotionInWrongMode {
                now_ns: now,
                mode: v.mode,
                motion: v.motion,
            });
        }
        self.prev_mode = v.mode;
        Ok(())
    }
}
