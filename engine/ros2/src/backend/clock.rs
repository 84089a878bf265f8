//! The clocks of the control loop: the wall clock (the drivers' stamps' clock under trigger
//! `Timer`), the 1 kHz [`Metronome`], and what wakes a cycle under each trigger ([`Waiter`]).

use crate::config::Trigger;
use crate::link::Link;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// The control period (ns).
pub const PERIOD_NS: u64 = 1_000_000;
/// The tree's period (ns): it ticks every 10 ms of the cycles' clock.
pub const TREE_PERIOD_NS: u64 = 10_000_000;

/// The wall clock (ns since the Unix epoch, 0 before it): the cycle's time under trigger `Timer`,
/// the drivers' stamps' clock.
pub fn wall_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// What woke the control loop.
pub(crate) enum Wake {
    /// A cycle at `now_ns`; under `Timer`, how late it started against its deadline.
    Cycle { now_ns: u64, late_ns: Option<u64> },
    /// Nothing new (trigger `JointStates`: no joint state within 5 ms).
    Nothing,
}

/// A 1 kHz timer on the monotonic clock: sleeps to 150 us before each deadline, then spins.
#[derive(Clone, Copy, Debug)]
pub struct Metronome {
    deadline: Instant,
    /// Periods with no tick: the caller was late by a whole period or more.
    pub missed: u64,
}

impl Metronome {
    /// Deadlines every 1 ms from now.
    pub fn new() -> Self {
        Self {
            deadline: Instant::now(),
            missed: 0,
        }
    }
    /// Wait for the next deadline; how late the wake-up was. A tick late by a whole period or
    /// more skips the periods it missed (and counts them) rather than run them back to back.
    pub fn tick(&mut self) -> Duration {
        let period = Duration::from_nanos(PERIOD_NS);
        self.deadline += period;
        let now = Instant::now();
        if self.deadline > now + Duration::from_micros(200) {
            std::thread::sleep(self.deadline - now - Duration::from_micros(150));
        }
        while Instant::now() < self.deadline {
            std::hint::spin_loop();
        }
        let late = Instant::now().saturating_duration_since(self.deadline);
        if late >= period {
            let skipped = (late.as_nanos() / period.as_nanos()) as u32;
            self.missed += u64::from(skipped);
            self.deadline += period * skipped;
        }
        late
    }
}

impl Default for Metronome {
    fn default() -> Self {
        Self::new()
    }
}

/// Waits for the next cycle.
pub(crate) struct Waiter {
    pub(crate) trigger: Trigger,
    pub(crate) metronome: Metronome,
    pub(crate) poll: mio::Poll,
    pub(crate) events: mio::Events,
}

impl Waiter {
    /// Sleep to the next deadline (`Timer`: sleep, then spin the last 150 us) or wait for a joint
    /// state (`JointStates`), then drain the subscriptions.
    pub(crate) fn wait(&mut self, link: &mut Link) -> Wake {
        match self.trigger {
            Trigger::Timer => {
                let late = self.metronome.tick();
                let now_ns = link.poll(wall_ns);
                Wake::Cycle {
                    now_ns,
                    late_ns: Some(late.as_nanos() as u64),
                }
            }
            Trigger::JointStates => {
                let _ = self
                    .poll
                    .poll(&mut self.events, Some(Duration::from_millis(5)));
                match link.poll_on_joint_states() {
                    Some(now_ns) if link.latest.new_arm => Wake::Cycle {
                        now_ns,
                        late_ns: None,
                    },
                    _ => Wake::Nothing,
                }
            }
        }
    }
}
