//! The robot configuration (RON): the mobile base and its mount, limits that a URDF cannot hold,
//! the base admittance of the whole-body controller, and the names of the frames the controller uses.
//!
//! The shipped file `robots/moca/moca.ron` gives every value with its source. Position, velocity and
//! effort limits of the arm come from the URDF only (one source of truth); this file adds what URDF
//! has no place for. Unknown fields are errors, so a typo never silently falls back to a default.

use crate::error::ModelError;
use crate::spatial::{Inertia, Se3};
use mocaman_input::ron_file;
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use std::path::Path;

/// A rigid body's inertial parameters (all in the frame it is attached to).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InertialConfig {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass (m).
    pub com_m: [f64; 3],
    /// Rotational inertia about the centre of mass, (ixx, iyy, izz, ixy, ixz, iyz) (kg m^2).
    pub inertia_kg_m2: [f64; 6],
}

/// The holonomic mobile base placed in front of the URDF's root link.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MobileBaseConfig {
    /// Name of the chassis link frame (on the yaw joint, at the floor below the base centre).
    pub link_name: String,
    /// Names of the x, y, yaw joints (world-frame translation along X, Y; rotation about Z).
    pub joint_names: (String, String, String),
    /// Position of the URDF root link (the arm base) in the chassis frame (m).
    pub mount_xyz_m: [f64; 3],
    /// Orientation of the URDF root link in the chassis frame, roll-pitch-yaw (rad).
    pub mount_rpy_rad: [f64; 3],
    /// Chassis inertial parameters in the chassis frame.
    pub chassis: InertialConfig,
    /// Base controller speed limit (m/s).
    pub max_speed_m_per_s: f64,
    /// Base controller acceleration limit (m/s^2).
    pub max_accel_m_per_s2: f64,
    /// Base controller yaw-rate limit (rad/s).
    pub max_yaw_rate_rad_per_s: f64,
    /// Base controller yaw acceleration limit (rad/s^2).
    pub max_yaw_accel_rad_per_s2: f64,
    /// The base driver's command watchdog (s): without a new twist it stops.
    pub command_watchdog_s: f64,
    /// Time constant of the base's velocity loop (s): its velocity follows the commanded twist as
    /// a first-order lag. The controller leads its command by it; 0 (the default): no lead.
    #[serde(default)]
    pub velocity_lag_s: f64,
}

impl MobileBaseConfig {
    /// `chassis_from_arm_base`.
    pub fn mount(&self) -> Se3 {
        Se3::from_xyz_rpy(
            &Vector3::from(self.mount_xyz_m),
            &Vector3::from(self.mount_rpy_rad),
        )
    }

    /// The chassis inertia in the chassis frame.
    pub fn chassis_inertia(&self) -> Inertia {
        let [xx, yy, zz, xy, xz, yz] = self.chassis.inertia_kg_m2;
        Inertia {
            mass: self.chassis.mass_kg,
            com: Vector3::from(self.chassis.com_m),
            inertia_com: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }
}

/// Arm limits that URDF cannot express (position, velocity and effort come from the URDF).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArmLimitsConfig {
    /// Joint acceleration limits, one per arm joint in URDF order (rad/s^2).
    pub joint_accel_max_rad_per_s2: Vec<f64>,
    /// Torque rate limit (N m/s), the same for every joint.
    pub torque_rate_max_nm_per_s: f64,
    /// End-effector translational speed limit (m/s): the controller's EE speed cap (a cone of
    /// its QP) may not exceed it. The Panda's other Cartesian limits (2.5 rad/s, 13 m/s^2,
    /// 25 rad/s^2) bind libfranka's Cartesian motion generators, not its torque interface, which
    /// this controller drives: they have no field here (docs/controller.md, "Limits").
    pub ee_speed_max_m_per_s: f64,
}

/// The virtual admittance of the velocity-controlled base (paper eq. 1), diagonal, (x, y, yaw).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BaseAdmittanceConfig {
    /// Virtual inertia `M_adm` (kg, kg, kg m^2).
    pub inertia: [f64; 3],
    /// Virtual damping `D_adm` (N s/m, N s/m, N m s/rad).
    pub damping: [f64; 3],
}

/// Names of the frames the controller and the admittance interface use.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FramesConfig {
    /// The controlled end-effector frame.
    pub end_effector: String,
    /// The force-torque sensor frame.
    pub ft_sensor: String,
    /// The arm base frame (the URDF's root link).
    pub arm_base: String,
}

/// The whole robot configuration file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// Gravity in the world frame (m/s^2).
    pub gravity_m_per_s2: [f64; 3],
    /// True on the real Panda: the robot adds arm gravity itself, the controller must not.
    pub robot_compensates_arm_gravity: bool,
    /// The mobile base; `None` for a fixed-base arm.
    pub base: Option<MobileBaseConfig>,
    /// Arm limits beyond the URDF.
    pub arm_limits: ArmLimitsConfig,
    /// Base virtual admittance.
    pub base_admittance: BaseAdmittanceConfig,
    /// Frame names.
    pub frames: FramesConfig,
}

/// The largest robot configuration file read (bytes).
pub const MAX_ROBOT_CONFIG_BYTES: usize = 1 << 20;

impl RobotConfig {
    /// Read and check a configuration file: a regular file within [`MAX_ROBOT_CONFIG_BYTES`],
    /// every error at `file:line:col` with the quoted line (a value out of range placed at the
    /// value), as every RON file of mocaman reads (`mocaman_input::ron_file`).
    pub fn from_file(path: &Path) -> Result<Self, ModelError> {
        Ok(ron_file::read_checked(
            path,
            MAX_ROBOT_CONFIG_BYTES,
            &Self::check,
        )?)
    }

    /// Parse and check configuration text; `file` labels the errors.
    pub fn from_str_labelled(text: &str, file: &str) -> Result<Self, ModelError> {
        Ok(ron_file::parse_checked(file, text, &Self::check)?)
    }

    /// Check every value: the first bad one's field (a path: `base.chassis.mass_kg`) and why.
    fn check(&self) -> Result<(), (String, String)> {
        let bad = |field: &str, why: &str| (field.to_string(), why.to_string());
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(field, &format!("{v} must be finite and > 0")))
            }
        };
        if !self.gravity_m_per_s2.iter().all(|g| g.is_finite()) {
            return Err(bad("gravity_m_per_s2", "must be finite"));
        }
        if let Some(b) = &self.base {
            positive("base.chassis.mass_kg", b.chassis.mass_kg)?;
            positive("base.max_speed_m_per_s", b.max_speed_m_per_s)?;
            positive("base.max_accel_m_per_s2", b.max_accel_m_per_s2)?;
            positive("base.max_yaw_rate_rad_per_s", b.max_yaw_rate_rad_per_s)?;
            positive("base.max_yaw_accel_rad_per_s2", b.max_yaw_accel_rad_per_s2)?;
            positive("base.command_watchdog_s", b.command_watchdog_s)?;
            if !(b.velocity_lag_s.is_finite() && (0.0..=1.0).contains(&b.velocity_lag_s)) {
                return Err(bad(
                    "base.velocity_lag_s",
                    &format!("{} must be in [0, 1] s", b.velocity_lag_s),
                ));
            }
            let finite = b
                .mount_xyz_m
                .iter()
                .chain(&b.mount_rpy_rad)
                .chain(&b.chassis.com_m)
                .chain(&b.chassis.inertia_kg_m2)
                .all(|v| v.is_finite());
            if !finite {
                return Err(bad("base", "mount and chassis values must be finite"));
            }
        }
        let l = &self.arm_limits;
        for (i, a) in l.joint_accel_max_rad_per_s2.iter().enumerate() {
            positive(&format!("arm_limits.joint_accel_max_rad_per_s2[{i}]"), *a)?;
        }
        positive(
            "arm_limits.torque_rate_max_nm_per_s",
            l.torque_rate_max_nm_per_s,
        )?;
        positive("arm_limits.ee_speed_max_m_per_s", l.ee_speed_max_m_per_s)?;
        for i in 0..3 {
            positive(
                &format!("base_admittance.inertia[{i}]"),
                self.base_admittance.inertia[i],
            )?;
            positive(
                &format!("base_admittance.damping[{i}]"),
                self.base_admittance.damping[i],
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MOCA: &str = include_str!("../../../robots/moca/moca.ron");

    #[test]
    fn the_shipped_configuration_reads() {
        assert!(RobotConfig::from_str_labelled(MOCA, "moca.ron").is_ok());
    }

    #[test]
    fn a_value_out_of_range_is_placed_at_the_value() {
        let text = MOCA.replace(
            "torque_rate_max_nm_per_s: 1000.0",
            "torque_rate_max_nm_per_s: -1000.0",
        );
        let e = RobotConfig::from_str_labelled(&text, "moca.ron")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "moca.ron:41:35: `arm_limits.torque_rate_max_nm_per_s`: -1000 must be finite and > 0"
            ),
            "{e}"
        );
        assert!(
            e.contains("41 |         torque_rate_max_nm_per_s: -1000.0,"),
            "{e}"
        );
        // An element of an array: placed at the element.
        let text = MOCA.replace("[15.0, 7.5, 10.0,", "[15.0, 7.5, 0.0,");
        let e = RobotConfig::from_str_labelled(&text, "moca.ron")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("moca.ron:39:49: `arm_limits.joint_accel_max_rad_per_s2[2]`"),
            "{e}"
        );
    }

    #[test]
    fn a_syntax_error_is_placed_and_quoted() {
        let text = MOCA.replace("velocity_lag_s: 0.1,", "velocity_lag_s: 0.1.,");
        let e = RobotConfig::from_str_labelled(&text, "moca.ron")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("moca.ron:35:"), "{e}");
        assert!(e.contains("35 |         velocity_lag_s: 0.1.,"), "{e}");
    }

    #[test]
    fn a_file_that_is_not_a_regular_file_is_refused() {
        let e = RobotConfig::from_file(Path::new("/dev/null/none"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("cannot read `/dev/null/none`"), "{e}");
        let e = RobotConfig::from_file(Path::new("/tmp"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`/tmp`"), "{e}");
    }
}
