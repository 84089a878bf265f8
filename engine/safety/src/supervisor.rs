//! The safety supervisor: a pure, deterministic mode machine stepped once per control tick.
//!
//! It is trusted code, independent of any task file and of the solver: the task asks (a mode, a kind
//! of motion), the supervisor grants or refuses, and its [`Verdict`] overrides the controller's goal.
//! Inputs per tick only: no clock, no IO, no allocation. [`SupervisorState`] is `Copy + Hash + Eq`,
//! so a model checker can store and compare states. All decisions use differences of times, never
//! absolute times. The transition table is `docs/supervisor.md`.

use serde::Deserialize;

/// Settings, in SI units (seconds, newtons). Defaults: docs/spec.md §Thresholds and §Safety.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisorConfig {
    /// Interaction force above which conjoined mode ends (N). Default 36.54 N: the magnetic clamp's
    /// capacity (3 x 12.18 N, Kim et al. 2020 sec. III-A).
    pub clamp_force_limit_n: f64,
    /// Interaction moment above which conjoined mode ends (N m). Default 2.1 N m: the measured
    /// detachment moment (docs/spec.md §Clamp).
    pub clamp_moment_limit_nm: f64,
    /// Hold after conjoined mode ends, with zero base twist and a still arm (s). Default 3 s.
    pub hold_after_conjoined_s: f64,
    /// How long the switch must read closed before it counts as closed (s). Default 0.02 s.
    /// Opening counts at once (no debounce): leaving conjoined mode must not wait.
    pub switch_debounce_s: f64,
    /// FT-sensor watchdog (s). Default 0.01 s (the Mini-45 streams at 1 kHz or more).
    pub ft_timeout_s: f64,
    /// Joint-state watchdog (s). Default 0.005 s (1 kHz; libfranka aborts after 20 lost cycles).
    pub joint_state_timeout_s: f64,
    /// Human-pose (motion capture) watchdog while a motion uses it (s). Default 0.1 s (120 Hz capture).
    pub human_pose_timeout_s: f64,
    /// FT-sensor measuring range, per axis `[fx, fy, fz, tx, ty, tz]` (N, N m); a raw reading beyond it
    /// is a fault. Default: ATI Mini-45 SI-290-10 (290, 290, 580 N; 10, 10, 10 N m).
    pub ft_range: [f64; 6],
    /// How far a sensor's stamp may be ahead of the tick's time and still be accepted (s): the
    /// skew between the drivers' clocks and the tick's clock. Default 0.001 s. The ROS 2 link's
    /// stamp gate uses the same value (`staleness.stamp_skew_s`, docs/ros2.md).
    pub stamp_skew_s: f64,
}

impl Default for SupervisorConfig {
    fn default() -> Self {
        Self {
            clamp_force_limit_n: 36.54,
            clamp_moment_limit_nm: 2.1,
            hold_after_conjoined_s: 3.0,
            switch_debounce_s: 0.02,
            ft_timeout_s: 0.01,
            joint_state_timeout_s: 0.005,
            human_pose_timeout_s: 0.1,
            ft_range: [290.0, 290.0, 580.0, 10.0, 10.0, 10.0],
            stamp_skew_s: 0.001,
        }
    }
}

/// The settings in the supervisor's units (ns), checked.
#[derive(Clone, Debug, PartialEq)]
pub struct SupervisorParams {
    /// Force limit (N).
    pub force_limit_n: f64,
    /// Moment limit (N m).
    pub moment_limit_nm: f64,
    /// Hold duration (ns).
    pub hold_ns: u64,
    /// Switch debounce (ns).
    pub debounce_ns: u64,
    /// FT watchdog (ns).
    pub ft_timeout_ns: u64,
    /// Joint-state watchdog (ns).
    pub joint_timeout_ns: u64,
    /// Human-pose watchdog (ns).
    pub human_timeout_ns: u64,
    /// FT range per axis.
    pub ft_range: [f64; 6],
    /// Stamp skew allowed ahead of the tick (ns).
    pub skew_ns: u64,
}

/// A supervisor setting out of range: the field and what it must be.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("field `{field}`: {message}")]
pub struct ParamsError {
    /// The field of [`SupervisorConfig`].
    pub field: &'static str,
    /// What is wrong, with the value.
    pub message: String,
}

/// The message as text, for callers whose own errors are text (the leaves' test worlds).
impl From<ParamsError> for String {
    fn from(e: ParamsError) -> Self {
        e.to_string()
    }
}

fn seconds_to_ns(field: &'static str, s: f64) -> Result<u64, ParamsError> {
    if s.is_finite() && (0.0..1e6).contains(&s) {
        Ok((s * 1e9).round() as u64)
    } else {
        Err(ParamsError {
            field,
            message: format!("{s} s must be finite, >= 0 and < 1e6"),
        })
    }
}

impl SupervisorParams {
    /// Check and convert a configuration; the error names the field.
    pub fn new(c: &SupervisorConfig) -> Result<Self, ParamsError> {
        for (field, v) in [
            ("clamp_force_limit_n", c.clamp_force_limit_n),
            ("clamp_moment_limit_nm", c.clamp_moment_limit_nm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ParamsError {
                    field,
                    message: format!("{v} must be finite and > 0"),
                });
            }
        }
        if !c.ft_range.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(ParamsError {
                field: "ft_range",
                message: "every value must be finite and > 0".into(),
            });
        }
        Ok(Self {
            force_limit_n: c.clamp_force_limit_n,
            moment_limit_nm: c.clamp_moment_limit_nm,
            hold_ns: seconds_to_ns("hold_after_conjoined_s", c.hold_after_conjoined_s)?,
            debounce_ns: seconds_to_ns("switch_debounce_s", c.switch_debounce_s)?,
            ft_timeout_ns: seconds_to_ns("ft_timeout_s", c.ft_timeout_s)?,
            joint_timeout_ns: seconds_to_ns("joint_state_timeout_s", c.joint_state_timeout_s)?,
            human_timeout_ns: seconds_to_ns("human_pose_timeout_s", c.human_pose_timeout_s)?,
            ft_range: c.ft_range,
            skew_ns: seconds_to_ns("stamp_skew_s", c.stamp_skew_s)?,
        })
    }
}

/// Which mechanism has the larger mobility in conjoined mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Priority {
    /// The arm moves more (precise work within reach).
    Arm,
    /// The base moves more (carrying over distance).
    Base,
}

/// Why the supervisor stopped the robot. A fault stays until [`Request::ResetFault`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FaultKind {
    /// No FT sample within the watchdog.
    FtStale,
    /// An FT sample with a non-finite value.
    FtNonFinite,
    /// An FT sample beyond the sensor's range.
    FtOutOfRange,
    /// No joint state within the watchdog.
    JointStateStale,
    /// A joint state with a non-finite value.
    JointStateNonFinite,
    /// No human pose within the watchdog while a motion uses it.
    HumanPoseStale,
    /// A human pose with a non-finite value.
    HumanPoseNonFinite,
    /// The tick time went backwards.
    ClockBackwards,
}

/// The supervisor's mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Mode {
    /// Waiting for every sensor to deliver fresh, valid data; nothing moves.
    Startup,
    /// The robot may act on its own.
    Autonomous,
    /// Human and robot coupled through the clamp; the EE follows the admittance model.
    Conjoined(Priority),
    /// Still (zero base twist, arm holding its pose) until the hold time has passed.
    Hold,
    /// Stopped (arm damping only, zero base twist) until reset.
    Fault(FaultKind),
}

impl Mode {
    /// True in conjoined mode.
    pub fn is_conjoined(&self) -> bool {
        matches!(self, Mode::Conjoined(_))
    }
}

/// What the task asks for this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Request {
    /// Stay still.
    Hold,
    /// Move on its own; `uses_human_pose` when the motion tracks the human (the approach).
    Autonomous {
        /// The motion depends on motion capture, which is then watched.
        uses_human_pose: bool,
    },
    /// Be (or stay) conjoined with this priority.
    Conjoined(Priority),
    /// Clear a fault (granted only when every sensor is fresh and valid).
    ResetFault,
}

/// What the controller may do this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MotionPermission {
    /// Autonomous motion allowed.
    Free,
    /// Follow the admittance model (conjoined).
    Follow,
    /// Zero base twist, arm holds its pose.
    Hold,
    /// Arm damping only, zero base twist.
    Stop,
}

/// Why conjoined mode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EndReason {
    /// The clamp switch opened.
    SwitchOpened,
    /// The interaction force exceeded the clamp capacity.
    ForceExceeded,
    /// The interaction moment exceeded the clamp capacity.
    MomentExceeded,
    /// The task asked for another mode.
    Requested,
}

/// Why a request was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Refusal {
    /// Conjoined mode needs the (debounced) switch closed.
    SwitchOpen,
    /// Conjoined mode cannot start with the force above the clamp capacity.
    ForceTooHigh,
    /// Nothing moves during the hold.
    Holding,
    /// Nothing moves while faulted.
    Faulted,
    /// Nothing moves before the sensors are ready.
    NotReady,
    /// A reset was asked but a sensor is still stale or invalid.
    SensorsNotValid,
}

/// Something that happened this tick (for the log, the recording and the summary).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Event {
    /// Every sensor became ready.
    Ready,
    /// Conjoined mode began.
    Conjoined(Priority),
    /// The priority changed within conjoined mode.
    PriorityChanged(Priority),
    /// Conjoined mode ended (a hold begins).
    ConjoinedEnded(EndReason),
    /// The hold ended.
    HoldEnded,
    /// A fault.
    Fault(FaultKind),
    /// A fault was reset (a hold begins).
    FaultReset,
}

/// One sensor's sample as it arrives: its stamp and whether all its values are finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorSample {
    /// Time of measurement (ns, same clock as the tick).
    pub stamp_ns: u64,
    /// All values finite.
    pub finite: bool,
}

/// The supervisor's inputs for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupervisorInput {
    /// Tick time (ns).
    pub now_ns: u64,
    /// The clamp switch, raw (true = closed).
    pub switch_closed: bool,
    /// The latest FT sample's stamp.
    pub ft_stamp_ns: u64,
    /// The latest raw FT reading `[f; m]` in the sensor frame (N, N m), for the finite and range checks.
    pub ft_raw: [f64; 6],
    /// The interaction wrench at the sensor, bias and payload weight removed, unfiltered (N, N m).
    pub wrench_sensor: [f64; 6],
    /// The latest joint state (arm joints and base odometry).
    pub joints: SensorSample,
    /// The latest human pose (motion capture), if any has arrived.
    pub human_pose: Option<SensorSample>,
    /// What the task asks.
    pub request: Request,
}

/// What the supervisor decided this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Verdict {
    /// The mode after this tick.
    pub mode: Mode,
    /// What the controller may do.
    pub motion: MotionPermission,
    /// What happened, if anything.
    pub event: Option<Event>,
    /// The request refused, if it was.
    pub refused: Option<Refusal>,
}

/// The supervisor's state: small, `Copy`, hashable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SupervisorState {
    /// Current mode.
    pub mode: Mode,
    /// End of the current hold (ns), meaningful in [`Mode::Hold`].
    pub hold_until_ns: u64,
    /// The debounced switch (true = closed).
    pub switch_closed: bool,
    /// Since when the raw switch reads closed (ns).
    pub switch_closed_since_ns: Option<u64>,
    /// The previous tick's time (ns).
    pub last_now_ns: Option<u64>,
    /// Stamp of the last accepted FT sample (ns).
    pub ft_stamp_ns: Option<u64>,
    /// Stamp of the last accepted joint state (ns).
    pub joint_stamp_ns: Option<u64>,
    /// Stamp of the last accepted human pose (ns).
    pub human_stamp_ns: Option<u64>,
}

impl Default for SupervisorState {
    fn default() -> Self {
        Self::new()
    }
}

/// Accept a stamp unless it is older than the last accepted one or more than `skew` ahead of `now`
/// (another clock's stamp a little ahead of the tick's is fresh data, not data from the future).
/// Returns whether the sample is new (accepted and later than before).
fn accept(last: &mut Option<u64>, stamp: u64, now: u64, skew: u64) -> bool {
    if stamp > now.saturating_add(skew) || last.is_some_and(|l| stamp < l) {
        return false;
    }
    let new = last != &Some(stamp);
    *last = Some(stamp);
    new
}

/// Older than `timeout` at `now`; a stamp ahead of `now` (within the skew) has age zero.
fn stale(last: Option<u64>, now: u64, timeout: u64) -> bool {
    last.is_none_or(|l| now.saturating_sub(l) > timeout)
}

fn norm3(a: f64, b: f64, c: f64) -> f64 {
    (a * a + b * b + c * c).sqrt()
}

impl SupervisorState {
    /// The initial state: [`Mode::Startup`], switch open, nothing received.
    pub fn new() -> Self {
        Self {
            mode: Mode::Startup,
            hold_until_ns: 0,
            switch_closed: false,
            switch_closed_since_ns: None,
            last_now_ns: None,
            ft_stamp_ns: None,
            joint_stamp_ns: None,
            human_stamp_ns: None,
        }
    }

    /// Sensor checks for this tick: the first fault found, in a fixed order.
    fn sensor_fault(&mut self, p: &SupervisorParams, i: &SupervisorInput) -> Option<FaultKind> {
        let now = i.now_ns;
        let skew = p.skew_ns;
        let ft_new = accept(&mut self.ft_stamp_ns, i.ft_stamp_ns, now, skew);
        accept(&mut self.joint_stamp_ns, i.joints.stamp_ns, now, skew);
        if let Some(h) = i.human_pose {
            accept(&mut self.human_stamp_ns, h.stamp_ns, now, skew);
        }
        // Non-finite values fault whatever their stamp: a rejected (old) sample's values must not
        // reach the thresholds either.
        let ft_finite = i
            .ft_raw
            .iter()
            .chain(&i.wrench_sensor)
            .all(|v| v.is_finite());
        if !ft_finite {
            return Some(FaultKind::FtNonFinite);
        }
        if ft_new && i.ft_raw.iter().zip(&p.ft_range).any(|(v, r)| v.abs() > *r) {
            return Some(FaultKind::FtOutOfRange);
        }
        if stale(self.ft_stamp_ns, now, p.ft_timeout_ns) {
            return Some(FaultKind::FtStale);
        }
        if !i.joints.finite {
            return Some(FaultKind::JointStateNonFinite);
        }
        if stale(self.joint_stamp_ns, now, p.joint_timeout_ns) {
            return Some(FaultKind::JointStateStale);
        }
        if matches!(
            i.request,
            Request::Autonomous {
                uses_human_pose: true
            }
        ) {
            if i.human_pose.is_some_and(|h| !h.finite) {
                return Some(FaultKind::HumanPoseNonFinite);
            }
            if stale(self.human_stamp_ns, now, p.human_timeout_ns) {
                return Some(FaultKind::HumanPoseStale);
            }
        }
        None
    }

    /// Whether an interaction wrench `[f; m]` is over the clamp capacity, and which limit.
    /// Fail-safe comparisons: a NaN counts as over the limit.
    pub fn over_limit(p: &SupervisorParams, w: &[f64; 6]) -> Option<EndReason> {
        let over = |value: f64, limit: f64| value.is_nan() || value > limit;
        if over(norm3(w[0], w[1], w[2]), p.force_limit_n) {
            Some(EndReason::ForceExceeded)
        } else if over(norm3(w[3], w[4], w[5]), p.moment_limit_nm) {
            Some(EndReason::MomentExceeded)
        } else {
            None
        }
    }

    /// One tick. Never panics; the verdict always says what the controller may do.
    pub fn step(&mut self, p: &SupervisorParams, i: &SupervisorInput) -> Verdict {
        let now = i.now_ns;
        let mut verdict = Verdict {
            mode: self.mode,
            motion: MotionPermission::Stop,
            event: None,
            refused: None,
        };
        // The clock.
        let clock_fault = self.last_now_ns.is_some_and(|l| now < l);
        if !clock_fault {
            self.last_now_ns = Some(now);
        }
        // The switch: closing is debounced, opening is immediate.
        if i.switch_closed {
            let since = *self.switch_closed_since_ns.get_or_insert(now);
            if now.saturating_sub(since) >= p.debounce_ns {
                self.switch_closed = true;
            }
        } else {
            self.switch_closed_since_ns = None;
            self.switch_closed = false;
        }
        let fault = if clock_fault {
            Some(FaultKind::ClockBackwards)
        } else {
            self.sensor_fault(p, i)
        };
        // A fault stays until a reset with valid sensors.
        if let Mode::Fault(kind) = self.mode {
            if i.request == Request::ResetFault && fault.is_none() {
                self.mode = Mode::Hold;
                self.hold_until_ns = now.saturating_add(p.hold_ns);
                verdict.event = Some(Event::FaultReset);
                verdict.motion = MotionPermission::Hold;
            } else {
                verdict.refused =
                    (i.request != Request::Hold).then_some(if i.request == Request::ResetFault {
                        Refusal::SensorsNotValid
                    } else {
                        Refusal::Faulted
                    });
                self.mode = Mode::Fault(kind);
            }
            verdict.mode = self.mode;
            return verdict;
        }
        if let Some(kind) = fault {
            if self.mode == Mode::Startup && kind_is_staleness(kind) {
                // Not ready yet: nothing has moved, nothing to fault.
                verdict.refused = (i.request != Request::Hold).then_some(Refusal::NotReady);
                return verdict;
            }
            self.mode = Mode::Fault(kind);
            verdict.mode = self.mode;
            verdict.event = Some(Event::Fault(kind));
            return verdict;
        }
        if self.mode == Mode::Startup {
            self.mode = Mode::Autonomous;
            verdict.event = Some(Event::Ready);
        }
        match self.mode {
            Mode::Conjoined(priority) => {
                let end = if !self.switch_closed && !seeded::on(seeded::KEEP_CONJOINED_UNCLAMPED) {
                    Some(EndReason::SwitchOpened)
                } else if let Some(r) = Self::over_limit(p, &i.wrench_sensor)
                    .filter(|_| !seeded::on(seeded::IGNORE_FORCE_OVER))
                {
                    Some(r)
                } else {
                    match i.request {
                        Request::Conjoined(q) => {
                            if q != priority {
                                self.mode = Mode::Conjoined(q);
                                verdict.event = Some(Event::PriorityChanged(q));
                            }
                            None
                        }
                        _ => Some(EndReason::Requested),
                    }
                };
                match end {
                    Some(reason) if seeded::on(seeded::NO_HOLD_AFTER_CONJOINED) => {
                        self.mode = Mode::Autonomous;
                        verdict.event = Some(Event::ConjoinedEnded(reason));
                        self.autonomous(p, i, &mut verdict);
                    }
                    Some(reason) => {
                        self.mode = Mode::Hold;
                        self.hold_until_ns = now.saturating_add(p.hold_ns);
                        verdict.event = Some(Event::ConjoinedEnded(reason));
                        verdict.motion = MotionPermission::Hold;
                    }
                    None => verdict.motion = MotionPermission::Follow,
                }
            }
            Mode::Hold => {
                if now >= self.hold_until_ns {
                    self.mode = Mode::Autonomous;
                    verdict.event = Some(Event::HoldEnded);
                    self.autonomous(p, i, &mut verdict);
                } else {
                    verdict.motion = MotionPermission::Hold;
                    verdict.refused = (i.request != Request::Hold).then_some(Refusal::Holding);
                }
            }
            Mode::Autonomous => self.autonomous(p, i, &mut verdict),
            Mode::Startup | Mode::Fault(_) => {}
        }
        verdict.mode = self.mode;
        verdict
    }

    fn autonomous(&mut self, p: &SupervisorParams, i: &SupervisorInput, verdict: &mut Verdict) {
        match i.request {
            Request::Autonomous { .. } => verdict.motion = MotionPermission::Free,
            Request::Hold | Request::ResetFault => verdict.motion = MotionPermission::Hold,
            Request::Conjoined(q) => {
                if !self.switch_closed {
                    verdict.motion = MotionPermission::Hold;
                    verdict.refused = Some(Refusal::SwitchOpen);
                } else if Self::over_limit(p, &i.wrench_sensor).is_some() {
                    verdict.motion = MotionPermission::Hold;
                    verdict.refused = Some(Refusal::ForceTooHigh);
                } else {
                    self.mode = Mode::Conjoined(q);
                    // A hold that just ended and a conjoin in the same tick: report the conjoin.
                    verdict.event = Some(Event::Conjoined(q));
                    verdict.motion = MotionPermission::Follow;
                }
            }
        }
    }
}

fn kind_is_staleness(k: FaultKind) -> bool {
    matches!(
        k,
        FaultKind::FtStale | FaultKind::JointStateStale | FaultKind::HumanPoseStale
    )
}

/// Supervisor rules switched off on request, in test builds only (feature `seeded-faults`): the
/// seeded faults that show the properties restating the rules can fail
/// (`verify/tests/supervisor_faults.rs`). Without the feature, [`seeded::on`] is `false` and the
/// rules always apply.
pub mod seeded {
    /// No rule switched off.
    pub const NONE: u8 = 0;
    /// Conjoined mode does not end when the clamp's switch opens.
    pub const KEEP_CONJOINED_UNCLAMPED: u8 = 1;
    /// A wrench above the clamp's capacity does not end conjoined mode.
    pub const IGNORE_FORCE_OVER: u8 = 2;
    /// Conjoined mode ends straight into autonomous mode, without the 3 s hold.
    pub const NO_HOLD_AFTER_CONJOINED: u8 = 3;

    #[cfg(feature = "seeded-faults")]
    static FAULT: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(NONE);

    /// Switch rule `fault` off (one at a time; [`NONE`] restores every rule). Only with the
    /// feature; a process-wide setting (nextest runs each test in its own process).
    #[cfg(feature = "seeded-faults")]
    pub fn set(fault: u8) {
        FAULT.store(fault, std::sync::atomic::Ordering::Relaxed);
    }

    /// Whether rule `fault` is switched off.
    #[inline]
    pub fn on(fault: u8) -> bool {
        #[cfg(feature = "seeded-faults")]
        {
            FAULT.load(std::sync::atomic::Ordering::Relaxed) == fault
        }
        #[cfg(not(feature = "seeded-faults"))]
        {
            let _ = fault;
            false
        }
    }
}
