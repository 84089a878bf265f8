//! The gains in effect: one owner of the presets and of their ramps. A preset names the weights
//! W, the correction weights and the Cartesian stiffness K ([`preset_of`]); which preset runs
//! follows the supervisor's mode ([`preset_for`]). The goal may override them, and a task's
//! [`Ramp`] of K_z (the tree writes it, the control loop samples it at the control rate)
//! overrides K's z. The gains in effect follow their targets at the configured rates
//! ([`crate::config::GainRate`]): a target that moves slower (a task's ramp) is followed exactly,
//! a step (a preset switch) becomes a ramp. Everything else (the control loop, the leaves, the
//! ideal world of the tests) asks this module.

use crate::command::{Gains, Goal, Preset};
use crate::config::{ControllerConfig, PriorityPreset};
use crate::weighted::{NB, NV, VecN};
use mocaman_safety::{Mode, Priority};

/// A task's linear ramp of a gain over time (K_z in N/m: Grasp's and Release's), a function of
/// time so that a 100 Hz tree gives a smooth 1 kHz target; the gains in effect follow it within
/// their rate limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ramp {
    /// Value at the start.
    pub from: f64,
    /// Value at the end.
    pub to: f64,
    /// Start (ns).
    pub start_ns: u64,
    /// Duration (ns).
    pub duration_ns: u64,
}

impl Ramp {
    /// A constant.
    pub fn constant(v: f64) -> Self {
        Self {
            from: v,
            to: v,
            start_ns: 0,
            duration_ns: 0,
        }
    }
    /// The value at `now_ns`.
    pub fn at(&self, now_ns: u64) -> f64 {
        if self.duration_ns == 0 || now_ns >= self.start_ns.saturating_add(self.duration_ns) {
            return self.to;
        }
        let s = now_ns.saturating_sub(self.start_ns) as f64 / self.duration_ns as f64;
        self.from + (self.to - self.from) * s
    }
    /// Whether the ramp has ended at `now_ns`.
    pub fn done(&self, now_ns: u64) -> bool {
        now_ns >= self.start_ns.saturating_add(self.duration_ns)
    }
}

/// A vector that follows its target continuously, each entry at most `max_step` per tick: a
/// target that moves slower is followed exactly, a step becomes a ramp.
#[derive(Clone, Copy, Debug)]
struct Slew<const N: usize> {
    value: [f64; N],
}

impl<const N: usize> Slew<N> {
    fn at(value: [f64; N]) -> Self {
        Self { value }
    }
    fn step(&mut self, target: &[f64; N], max_step: &[f64; N]) -> [f64; N] {
        for i in 0..N {
            self.value[i] += (target[i] - self.value[i]).clamp(-max_step[i], max_step[i]);
        }
        self.value
    }
}

/// The hold's factor on the base's weights (ln 1e4).
const HOLD_BASE_LOG_WEIGHT: f64 = 9.210_340_371_976_184;

/// The preset that runs in the supervisor's `mode`: the priority's in conjoined mode, the
/// compliant hold's in a hold, the autonomous one otherwise.
pub fn preset_for(mode: Mode) -> Preset {
    match mode {
        Mode::Conjoined(Priority::Arm) => Preset::ArmPriority,
        Mode::Conjoined(Priority::Base) => Preset::BasePriority,
        Mode::Hold => Preset::Hold,
        _ => Preset::Autonomous,
    }
}

/// The preset's settings.
pub fn preset_of(c: &ControllerConfig, p: Preset) -> &PriorityPreset {
    match p {
        Preset::Autonomous => &c.presets.autonomous,
        Preset::ArmPriority => &c.presets.arm_priority,
        Preset::BasePriority => &c.presets.base_priority,
        Preset::Hold => &c.presets.hold,
    }
}

/// A preset's correction weights (its plan weights when it names none).
fn correction_weights_of(p: &PriorityPreset) -> [f64; NV] {
    p.correction_weights.unwrap_or(p.weights)
}

/// The gains in effect, rate-limited.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GainState {
    /// Cartesian stiffness in effect (N/m x3, N m/rad x3).
    stiffness: Slew<6>,
    /// ln of W's diagonal in effect.
    log_weights: Slew<NV>,
    /// ln of the correction weights in effect.
    log_correction_weights: Slew<NV>,
}

impl GainState {
    /// At `preset`, without a ramp.
    pub(crate) fn at(preset: &PriorityPreset) -> Self {
        Self {
            stiffness: Slew::at(preset.stiffness()),
            log_weights: Slew::at(preset.weights.map(f64::ln)),
            log_correction_weights: Slew::at(correction_weights_of(preset).map(f64::ln)),
        }
    }

    /// The stiffness in effect: (N/m x3, N m/rad x3).
    pub(crate) fn stiffness(&self) -> [f64; 6] {
        self.stiffness.value
    }

    /// The gains in effect.
    pub(crate) fn gains(&self) -> Gains {
        Gains {
            stiffness: self.stiffness.value,
            weights: self.log_weights.value.map(f64::exp),
            correction_weights: self.log_correction_weights.value.map(f64::exp),
        }
    }

    /// This tick's gains: their targets (the goal's, else the preset's) followed at the
    /// configured rates over `dt` (s). Returns K (N/m x3, N m/rad x3), W and the correction
    /// weights; during a hold both weights make the base 1e4 times dearer, at once (the base is
    /// stopped anyway).
    pub(crate) fn step(
        &mut self,
        config: &ControllerConfig,
        goal: &Goal,
        holding: bool,
        dt: f64,
    ) -> ([f64; 6], VecN, VecN) {
        let preset = preset_of(config, goal.preset);
        let rate = &config.gain_rate;
        let (kt, kr) = (
            rate.stiffness_n_per_m_per_s * dt,
            rate.stiffness_nm_per_rad_per_s * dt,
        );
        let mut k_target = goal.stiffness.unwrap_or(preset.stiffness());
        if let Some(kz) = goal.stiffness_z_n_per_m {
            k_target[2] = kz;
        }
        let k = self.stiffness.step(&k_target, &[kt, kt, kt, kr, kr, kr]);
        let lw = [rate.log_weight_per_s * dt; NV];
        let w_target = goal.weights.unwrap_or(preset.weights).map(f64::ln);
        let wc_target = goal
            .weights
            .unwrap_or(correction_weights_of(preset))
            .map(f64::ln);
        let mut lw_plan = self.log_weights.step(&w_target, &lw);
        let mut lw_corr = self.log_correction_weights.step(&wc_target, &lw);
        if holding {
            for i in 0..NB {
                lw_plan[i] += HOLD_BASE_LOG_WEIGHT;
                lw_corr[i] += HOLD_BASE_LOG_WEIGHT;
            }
        }
        (
            k,
            VecN::from_iterator(lw_plan.map(f64::exp)),
            VecN::from_iterator(lw_corr.map(f64::exp)),
        )
    }
}
