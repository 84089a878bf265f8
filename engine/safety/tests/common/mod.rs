//! What the supervisor's tests share: the request constants, the settings, fresh inputs.

// Each test file uses its own part of this.
#![allow(dead_code)]

use mocaman_safety::*;

pub const MS: u64 = 1_000_000;

/// An autonomous motion that does not use the human pose, and the approach, which does.
pub const FREE: Request = Request::Autonomous {
    uses_human_pose: false,
};
pub const APPROACH: Request = Request::Autonomous {
    uses_human_pose: true,
};

pub fn params() -> SupervisorParams {
    SupervisorParams::new(&SupervisorConfig::default()).unwrap()
}

/// Inputs with every sensor fresh at `now`.
pub fn fresh(now: u64, switch: bool, force_n: f64, request: Request) -> SupervisorInput {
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

pub struct Rig {
    pub p: SupervisorParams,
    pub s: SupervisorState,
    pub m: SafetyMonitor,
    pub now: u64,
}

impl Rig {
    pub fn new() -> Self {
        let p = params();
        let m = SafetyMonitor::new(&p);
        Self {
            p,
            s: SupervisorState::new(),
            m,
            now: 0,
        }
    }
    pub fn tick(&mut self, f: impl FnOnce(u64) -> SupervisorInput) -> Verdict {
        self.now += MS;
        let i = f(self.now);
        let v = self.s.step(&self.p, &i);
        self.m.observe(&i, &v).unwrap_or_else(|e| panic!("{e:?}"));
        v
    }
    /// Ready, switch closed and debounced, conjoined with arm priority.
    pub fn conjoined() -> Self {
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
