//! The fifth-order point-to-point trajectory of the autonomous approach (docs/spec.md §Modes).
//!
//! `s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`, `tau = t / T`, from `world_from_start` to
//! `world_from_goal`: position on the straight line, orientation about the fixed axis of
//! `log3(R_start^T R_goal)`. Peak speed `1.875 d / T`, peak acceleration `(10 / sqrt 3) d / T^2`
//! (at `tau = (3 - sqrt 3) / 6`), so the duration is chosen from the speed and acceleration limits.

use crate::command::Reference;
use mocaman_robot::spatial::{Se3, log3, rot_about_axis};
use nalgebra::Vector3;

/// Peak of `ds/dtau`.
pub const PEAK_SPEED_FACTOR: f64 = 1.875;
/// Peak of `|d2s/dtau2|` (`10 / sqrt 3`).
pub const PEAK_ACCEL_FACTOR: f64 = 5.773_502_691_896_258;

/// Limits that set the duration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuinticLimits {
    /// Largest EE speed (m/s).
    pub max_speed_m_per_s: f64,
    /// Largest EE acceleration (m/s^2).
    pub max_accel_m_per_s2: f64,
    /// Largest EE angular speed (rad/s).
    pub max_angular_speed_rad_per_s: f64,
    /// Shortest duration (s).
    pub min_duration_s: f64,
}

/// A planned quintic from one pose to another.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuinticPose {
    /// Start pose.
    pub world_from_start: Se3,
    /// Goal pose.
    pub world_from_goal: Se3,
    /// Start time (ns).
    pub start_ns: u64,
    /// Duration (s).
    pub duration_s: f64,
    /// Rotation axis (unit, start frame) times angle (rad).
    axis_angle_start: Vector3<f64>,
}

impl QuinticPose {
    /// Plan from `start` to `goal` at `start_ns`, the duration from the limits.
    pub fn plan(start: Se3, goal: Se3, start_ns: u64, limits: &QuinticLimits) -> Self {
        let d = (goal.trans - start.trans).norm();
        let aa = log3(&(start.rot.transpose() * goal.rot));
        let angle = aa.norm();
        let t_speed = PEAK_SPEED_FACTOR * d / limits.max_speed_m_per_s.max(1e-9);
        let t_accel = (PEAK_ACCEL_FACTOR * d / limits.max_accel_m_per_s2.max(1e-9)).sqrt();
        let t_ang = PEAK_SPEED_FACTOR * angle / limits.max_angular_speed_rad_per_s.max(1e-9);
        let duration_s = t_speed
            .max(t_accel)
            .max(t_ang)
            .max(limits.min_duration_s)
            .max(1e-3);
        Self {
            world_from_start: start,
            world_from_goal: goal,
            start_ns,
            duration_s,
            axis_angle_start: aa,
        }
    }

    /// End time (ns).
    pub fn end_ns(&self) -> u64 {
        self.start_ns.saturating_add((self.duration_s * 1e9) as u64)
    }

    /// The reference at `now_ns` (clamped to the start and the goal outside the duration).
    pub fn sample(&self, now_ns: u64) -> Reference {
        let t = now_ns.saturating_sub(self.start_ns) as f64 * 1e-9;
        let tau = (t / self.duration_s).clamp(0.0, 1.0);
        let (s, ds, dds) = if t >= self.duration_s {
            (1.0, 0.0, 0.0)
        } else {
            let (t2, t3) = (tau * tau, tau * tau * tau);
            let s = 10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2;
            let ds = (30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2) / self.duration_s;
            let dds = (60.0 * tau - 180.0 * t2 + 120.0 * t3) / (self.duration_s * self.duration_s);
            (s, ds, dds)
        };
        let dp = self.world_from_goal.trans - self.world_from_start.trans;
        let angle = self.axis_angle_start.norm();
        let rot = if angle > 1e-12 {
            self.world_from_start.rot * rot_about_axis(&(self.axis_angle_start / angle), s * angle)
        } else {
            self.world_from_start.rot
        };
        let w_dir = self.world_from_start.rot * self.axis_angle_start;
        let pose = Se3 {
            rot,
            trans: self.world_from_start.trans + dp * s,
        };
        let v = dp * ds;
        let w = w_dir * ds;
        let a = dp * dds;
        let dw = w_dir * dds;
        Reference {
            world_from_ee: pose,
            twist: [v.x, v.y, v.z, w.x, w.y, w.z],
            accel: [a.x, a.y, a.z, dw.x, dw.y, dw.z],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_hold_and_ends_match() {
        let start = Se3::identity();
        let goal = Se3::from_xyz_rpy(&Vector3::new(0.6, 0.2, -0.1), &Vector3::new(0.3, -0.2, 0.9));
        let lim = QuinticLimits {
            max_speed_m_per_s: 0.25,
            max_accel_m_per_s2: 0.5,
            max_angular_speed_rad_per_s: 0.5,
            min_duration_s: 0.5,
        };
        let q = QuinticPose::plan(start, goal, 1_000_000_000, &lim);
        let mut vmax: f64 = 0.0;
        let mut amax: f64 = 0.0;
        let mut wmax: f64 = 0.0;
        let n = 2000;
        for i in 0..=n {
            let t = 1_000_000_000 + (q.duration_s * 1e9 * i as f64 / n as f64) as u64;
            let r = q.sample(t);
            vmax = vmax.max(Vector3::new(r.twist[0], r.twist[1], r.twist[2]).norm());
            wmax = wmax.max(Vector3::new(r.twist[3], r.twist[4], r.twist[5]).norm());
            amax = amax.max(Vector3::new(r.accel[0], r.accel[1], r.accel[2]).norm());
        }
        assert!(
            vmax <= 0.25 + 1e-9 && amax <= 0.5 + 1e-6 && wmax <= 0.5 + 1e-9,
            "{vmax} {amax} {wmax}"
        );
        // one of the limits is reached
        assert!(vmax > 0.249 || amax > 0.499 || wmax > 0.499);
        let end = q.sample(q.end_ns() + 1);
        assert!((end.world_from_ee.trans - goal.trans).norm() < 1e-12);
        assert!((end.world_from_ee.rot - goal.rot).norm() < 1e-9);
        // velocity is the derivative of position (central differences)
        let t = 1_000_000_000 + (q.duration_s * 0.37e9) as u64;
        let h = 100_000u64;
        let (a, b, m) = (q.sample(t - h), q.sample(t + h), q.sample(t));
        let fd = (b.world_from_ee.trans - a.world_from_ee.trans) / (2.0 * h as f64 * 1e-9);
        assert!((fd - Vector3::new(m.twist[0], m.twist[1], m.twist[2])).norm() < 1e-6);
        let dr = log3(&(b.world_from_ee.rot * a.world_from_ee.rot.transpose()))
            / (2.0 * h as f64 * 1e-9);
        assert!((dr - Vector3::new(m.twist[3], m.twist[4], m.twist[5])).norm() < 1e-6);
    }
}
