//! Controller settings (RON, `robots/moca/controller.ron`), with units in the field names.

use crate::weighted::{NA, NV};
use serde::Deserialize;
use std::path::Path;

/// A named priority preset: the weights W and the Cartesian impedance that go with it.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PriorityPreset {
    /// W's diagonal, (base x, y, yaw, arm joints 1-7); dimensionless, > 0. A large base weight
    /// makes base motion expensive (arm priority), a large arm weight the converse.
    pub weights: [f64; NV],
    /// Translational stiffness K (N/m), world axes x, y, z.
    pub stiffness_n_per_m: [f64; 3],
    /// Rotational stiffness K (N m/rad), world axes.
    pub stiffness_nm_per_rad: [f64; 3],
}

/// The presets named in goals.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Presets {
    /// Autonomous motion (the approach).
    pub autonomous: PriorityPreset,
    /// Conjoined, arm priority (reaching, grasping, drilling).
    pub arm_priority: PriorityPreset,
    /// Conjoined, base priority (carrying over distance).
    pub base_priority: PriorityPreset,
}

/// Every controller setting.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// The priority presets.
    pub presets: Presets,
    /// Damping ratio of the Cartesian impedance: `D_i = 2 zeta sqrt(K_i Lambda_ii)`.
    pub damping_ratio: f64,
    /// Null-space joint stiffness `K_n` diagonal (base N/m, N/m, N m/rad; arm N m/rad).
    pub null_space_stiffness: [f64; NV],
    /// Null-space joint damping `D_n` diagonal (N s/m or N m s/rad).
    pub null_space_damping: [f64; NV],
    /// The null-space equilibrium `q_d0` (m, m, rad, rad x7); entries whose stiffness is zero are unused.
    pub posture: [f64; NV],
    /// Duration of a stiffness or weight change (s).
    pub ramp_s: f64,
    /// EE speed cap (m/s), for human proximity; at most the Panda's 1.7 m/s.
    pub ee_speed_cap_m_per_s: f64,
    /// Fraction of the joint acceleration limit assumed available for braking before a position limit.
    pub braking_fraction: f64,
    /// Speed at which a joint beyond its position limit is driven back, per rad beyond (1/s).
    pub limit_return_gain_per_s: f64,
    /// Arm damping of the fallback command (N m s/rad), per joint.
    pub fallback_damping_nms_per_rad: [f64; NA],
}

impl ControllerConfig {
    /// Read and check a settings file; errors name `file:line:col` or the field.
    pub fn from_file(path: &Path) -> Result<Self, String> {
        let label = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("{label}: cannot read: {e}"))?;
        let cfg: ControllerConfig = ron::from_str(&text).map_err(|e| {
            format!(
                "{label}:{}:{}: {}",
                e.span.start.line, e.span.start.col, e.code
            )
        })?;
        cfg.validate().map_err(|e| format!("{label}: {e}"))?;
        Ok(cfg)
    }

    /// Check every value.
    pub fn validate(&self) -> Result<(), String> {
        let presets = [
            ("autonomous", &self.presets.autonomous),
            ("arm_priority", &self.presets.arm_priority),
            ("base_priority", &self.presets.base_priority),
        ];
        for (name, p) in presets {
            if !p.weights.iter().all(|w| w.is_finite() && *w > 0.0) {
                return Err(format!(
                    "field `presets.{name}.weights`: every weight must be finite and > 0"
                ));
            }
            if !p
                .stiffness_n_per_m
                .iter()
                .chain(&p.stiffness_nm_per_rad)
                .all(|k| k.is_finite() && *k >= 0.0)
            {
                return Err(format!(
                    "field `presets.{name}`: stiffness must be finite and >= 0"
                ));
            }
        }
        let nonneg = |name: &str, v: &[f64]| {
            if v.iter().all(|x| x.is_finite() && *x >= 0.0) {
                Ok(())
            } else {
                Err(format!("field `{name}`: values must be finite and >= 0"))
            }
        };
        nonneg("null_space_stiffness", &self.null_space_stiffness)?;
        nonneg("null_space_damping", &self.null_space_damping)?;
        nonneg(
            "fallback_damping_nms_per_rad",
            &self.fallback_damping_nms_per_rad,
        )?;
        if !self.posture.iter().all(|x| x.is_finite()) {
            return Err("field `posture`: values must be finite".into());
        }
        let positive = [
            ("damping_ratio", self.damping_ratio),
            ("ramp_s", self.ramp_s),
            ("ee_speed_cap_m_per_s", self.ee_speed_cap_m_per_s),
            ("limit_return_gain_per_s", self.limit_return_gain_per_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("field `{name}`: {v} must be finite and > 0"));
            }
        }
        if !(self.braking_fraction > 0.0 && self.braking_fraction <= 1.0) {
            return Err(format!(
                "field `braking_fraction`: {} must be in (0, 1]",
                self.braking_fraction
            ));
        }
        if self.ee_speed_cap_m_per_s > 1.7 {
            return Err("field `ee_speed_cap_m_per_s`: above the Panda's 1.7 m/s".into());
        }
        Ok(())
    }
}
