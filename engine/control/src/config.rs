//! Controller settings (RON, `robots/moca/controller.ron`), with units in the field names.

use crate::error::ControlError;
use crate::weighted::{NA, NV};
use mocaman_input::ron_file;
use serde::Deserialize;
use std::path::Path;

/// The largest settings file read (bytes).
pub const MAX_SETTINGS_BYTES: usize = 1 << 20;

/// A named priority preset: the weights W and the Cartesian impedance that go with it.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PriorityPreset {
    /// W's diagonal, (base x, y, yaw, arm joints 1-7); dimensionless, > 0. A large base weight
    /// makes base motion expensive (arm priority), a large arm weight the converse. W distributes
    /// the planned motion: the reference's acceleration and the null-space posture.
    pub weights: [f64; NV],
    /// The weights of the corrections: the EE error's feedback `-Lambda^-1 (K e + D e_v)`.
    /// Default: `weights` (the paper's law). A large base weight here makes the arm, which is
    /// torque-controlled and fast, correct the errors while the base, whose velocity loop lags,
    /// carries the planned motion (docs/controller.md, "Plan and corrections").
    #[serde(default)]
    pub correction_weights: Option<[f64; NV]>,
    /// Translational stiffness K (N/m), world axes x, y, z.
    pub stiffness_n_per_m: [f64; 3],
    /// Rotational stiffness K (N m/rad), world axes.
    pub stiffness_nm_per_rad: [f64; 3],
    /// The base follows the EE: the base's part of the plan keeps its pose relative to the EE
    /// (its heading and the EE's place in the base frame, taken when the preset begins) with this
    /// stiffness (N/m, N/m, N m/rad), critically damped against the base's virtual inertia, the
    /// EE's desired motion fed forward; the arm's corrections keep the EE on its reference. None:
    /// the base's plan is W's.
    #[serde(default)]
    pub base_follows_ee: Option<[f64; 3]>,
}

impl PriorityPreset {
    /// The stiffness as (N/m x3, N m/rad x3).
    pub fn stiffness(&self) -> [f64; 6] {
        let (t, r) = (self.stiffness_n_per_m, self.stiffness_nm_per_rad);
        [t[0], t[1], t[2], r[0], r[1], r[2]]
    }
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
    /// The supervisor's hold (after conjoined mode, after a fault reset): still base, a compliant
    /// arm, since the worker may still be clamped to it.
    pub hold: PriorityPreset,
}

/// The largest rate of change of the gains in effect.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GainRate {
    /// Translational stiffness (N/m per s).
    pub stiffness_n_per_m_per_s: f64,
    /// Rotational stiffness (N m/rad per s).
    pub stiffness_nm_per_rad_per_s: f64,
    /// The weights' logarithm (1/s).
    pub log_weight_per_s: f64,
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
    /// How fast the gains in effect follow their target: the stiffness (N/m per s, N m/rad per s)
    /// and the weights (the rate of ln w, 1/s). A target that moves slower (a task's ramp) is
    /// followed exactly; a step (a preset switch) becomes a ramp at this rate.
    pub gain_rate: GainRate,
    /// EE speed cap (m/s), for human proximity; at most the robot's `ee_speed_max_m_per_s`.
    pub ee_speed_cap_m_per_s: f64,
    /// Fraction of the joint acceleration limit assumed available for braking before a position limit.
    pub braking_fraction: f64,
    /// The controller's joint position limits lie this far inside the robot's (rad): the room for
    /// what the braking envelope cannot foresee (the coupling of the joints under the torque rate,
    /// a push), so that the robot's own limits, where a Panda stops with a reflex, are not reached.
    pub joint_limit_margin_rad: f64,
    /// Speed at which a joint beyond its position limit is driven back, per rad beyond (1/s).
    pub limit_return_gain_per_s: f64,
    /// Arm damping of the fallback command (N m s/rad), per joint.
    pub fallback_damping_nms_per_rad: [f64; NA],
}

impl ControllerConfig {
    /// Read and check a settings file; every error is at `file:line:col` with the quoted line
    /// (a value out of range at the value itself).
    pub fn from_file(path: &Path) -> Result<Self, ControlError> {
        Ok(ron_file::read_checked(
            path,
            MAX_SETTINGS_BYTES,
            &Self::check,
        )?)
    }

    /// Parse and check settings `text`, named `name` in errors (as [`Self::from_file`]).
    pub fn from_text(name: &str, text: &str) -> Result<Self, ControlError> {
        Ok(ron_file::parse_checked(name, text, &Self::check)?)
    }

    /// Check every value; an error names the field.
    pub fn validate(&self) -> Result<(), ControlError> {
        self.check()
            .map_err(|(field, message)| ControlError::Field { field, message })
    }

    /// The first value out of range: (field, what is wrong).
    fn check(&self) -> Result<(), (String, String)> {
        let presets = [
            ("autonomous", &self.presets.autonomous),
            ("arm_priority", &self.presets.arm_priority),
            ("base_priority", &self.presets.base_priority),
            ("hold", &self.presets.hold),
        ];
        for (name, p) in presets {
            let positive_weights = |w: &[f64; NV]| w.iter().all(|w| w.is_finite() && *w > 0.0);
            if !positive_weights(&p.weights) {
                return Err((
                    format!("presets.{name}.weights"),
                    "every weight must be finite and > 0".into(),
                ));
            }
            if !p.correction_weights.as_ref().is_none_or(positive_weights) {
                return Err((
                    format!("presets.{name}.correction_weights"),
                    "every weight must be finite and > 0".into(),
                ));
            }
            if !p
                .base_follows_ee
                .is_none_or(|k| k.iter().all(|k| k.is_finite() && *k > 0.0))
            {
                return Err((
                    format!("presets.{name}.base_follows_ee"),
                    "every stiffness must be finite and > 0".into(),
                ));
            }
            if !p
                .stiffness_n_per_m
                .iter()
                .chain(&p.stiffness_nm_per_rad)
                .all(|k| k.is_finite() && *k >= 0.0)
            {
                return Err((
                    format!("presets.{name}"),
                    "stiffness must be finite and >= 0".into(),
                ));
            }
        }
        let nonneg = |name: &str, v: &[f64]| {
            if v.iter().all(|x| x.is_finite() && *x >= 0.0) {
                Ok(())
            } else {
                Err((name.to_string(), "values must be finite and >= 0".into()))
            }
        };
        nonneg("null_space_stiffness", &self.null_space_stiffness)?;
        nonneg("null_space_damping", &self.null_space_damping)?;
        nonneg(
            "fallback_damping_nms_per_rad",
            &self.fallback_damping_nms_per_rad,
        )?;
        if !self.posture.iter().all(|x| x.is_finite()) {
            return Err(("posture".into(), "values must be finite".into()));
        }
        let positive = [
            ("damping_ratio", self.damping_ratio),
            (
                "gain_rate.stiffness_n_per_m_per_s",
                self.gain_rate.stiffness_n_per_m_per_s,
            ),
            (
                "gain_rate.stiffness_nm_per_rad_per_s",
                self.gain_rate.stiffness_nm_per_rad_per_s,
            ),
            (
                "gain_rate.log_weight_per_s",
                self.gain_rate.log_weight_per_s,
            ),
            ("ee_speed_cap_m_per_s", self.ee_speed_cap_m_per_s),
            ("limit_return_gain_per_s", self.limit_return_gain_per_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err((name.to_string(), format!("{v} must be finite and > 0")));
            }
        }
        if !(self.joint_limit_margin_rad.is_finite()
            && (0.0..=0.1).contains(&self.joint_limit_margin_rad))
        {
            return Err((
                "joint_limit_margin_rad".into(),
                format!("{} must be in [0, 0.1] rad", self.joint_limit_margin_rad),
            ));
        }
        if !(self.braking_fraction > 0.0 && self.braking_fraction <= 1.0) {
            return Err((
                "braking_fraction".into(),
                format!("{} must be in (0, 1]", self.braking_fraction),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The robot's settings with `from` replaced by `to`, written to a file of its own.
    fn edited(name: &str, from: &str, to: &str) -> std::path::PathBuf {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/moca/controller.ron");
        let text = std::fs::read_to_string(root).unwrap_or_default();
        assert!(text.contains(from), "{from} is not in controller.ron");
        let path = std::env::temp_dir().join(format!("mocaman-{}-{name}.ron", std::process::id()));
        std::fs::write(&path, text.replacen(from, to, 1)).unwrap_or_default();
        path
    }

    #[test]
    fn a_value_out_of_range_is_placed_at_its_value_and_quoted() {
        let path = edited("range", "braking_fraction: 0.3", "braking_fraction: 2.0");
        let e = ControllerConfig::from_file(&path)
            .map(|_| ())
            .unwrap_err()
            .to_string();
        let at = format!(
            "{}:68:23: `braking_fraction`: 2 must be in (0, 1]",
            path.display()
        );
        assert!(e.starts_with(&at), "{e}");
        assert!(e.contains("68 |     braking_fraction: 2.0,"), "{e}");
        let _ = std::fs::remove_file(path);
    }

    #[test]
    fn a_type_error_is_placed() {
        let path = edited(
            "type",
            "braking_fraction: 0.3",
            "braking_fraction: \"high\"",
        );
        let e = ControllerConfig::from_file(&path)
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&format!("{}:68:22: Expected float", path.display())),
            "{e}"
        );
        let _ = std::fs::remove_file(path);
    }
}
