//! The worker: a wrist that follows the scenario's intended path, coupled to the interface (at the
//! FT sensor frame) by a spring-damper while clamped.
//!
//! Coupling defaults (scenario `human`): 400 N/m and 25 N s/m translational, 3 N m/rad and
//! 0.3 N m s/rad rotational: a relaxed human arm's endpoint stiffness is a few hundred N/m
//! (Mussa-Ivaldi, Hogan and Bizzi, J. Neurosci. 1985: 200-800 N/m; Perreault et al., J. Neurophysiol.
//! 2001), with damping ratios around 0.2-0.5 for the arm's effective mass of about 2 kg (Tsuji et
//! al., Biol. Cybern. 1995: 5-30 N s/m). The rotational values are small: the clamp on the forearm
//! transmits little torque (its measured release moment is 2.1 N m).

use crate::scenario::{HumanSpec, Waypoint};
use mocaman_robot::Se3;
use mocaman_robot::spatial::{log3, rot_about_axis, rot_from_rpy};
use nalgebra::Vector3;

/// The wrist pose and world-aligned twist `[v; w]` at `t_s` on the path: between consecutive
/// waypoints the quintic with the waypoints' velocities at its ends and zero end accelerations
/// (minimum-jerk when both velocities are zero); still before the first waypoint and after the
/// last (at the last one's pose). The orientation is `R_a Exp(phi)`, `phi` the same quintic from 0
/// to `log(R_a^T R_b)` with the end angular velocities in `R_a`'s frame: exact when the rotation
/// keeps one axis (a turn about the vertical), an approximation of the end angular velocities
/// otherwise.
pub fn wrist_at(path: &[Waypoint], t_s: f64) -> (Se3, [f64; 6]) {
    let pose = |w: &Waypoint| Se3 {
        rot: rot_from_rpy(&Vector3::from(w.rpy_rad)),
        trans: Vector3::from(w.xyz_m),
    };
    let Some(first) = path.first() else {
        return (Se3::identity(), [0.0; 6]);
    };
    if t_s <= first.t_s || path.len() == 1 {
        return (pose(first), [0.0; 6]);
    }
    for pair in path.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        if t_s < b.t_s {
            let (pa, pb) = (pose(a), pose(b));
            let dur = b.t_s - a.t_s;
            let tau = (t_s - a.t_s) / dur;
            let h = Hermite::at(tau);
            let v3 = |x: &[f64; 6], k: usize| Vector3::new(x[k], x[k + 1], x[k + 2]);
            let (va, vb) = (v3(&a.twist, 0) * dur, v3(&b.twist, 0) * dur);
            let trans = pa.trans * h.p0 + va * h.v0 + vb * h.v1 + pb.trans * h.p1;
            let v = (pa.trans * h.dp0 + va * h.dv0 + vb * h.dv1 + pb.trans * h.dp1) / dur;
            let aa = log3(&(pa.rot.transpose() * pb.rot));
            let (wa, wb) = (
                pa.rot.transpose() * v3(&a.twist, 3) * dur,
                pa.rot.transpose() * v3(&b.twist, 3) * dur,
            );
            let phi = wa * h.v0 + wb * h.v1 + aa * h.p1;
            let dphi = (wa * h.dv0 + wb * h.dv1 + aa * h.dp1) / dur;
            let angle = phi.norm();
            let rot = if angle > 1e-12 {
                pa.rot * rot_about_axis(&(phi / angle), angle)
            } else {
                pa.rot
            };
            let w = pa.rot * dphi;
            return (Se3 { rot, trans }, [v.x, v.y, v.z, w.x, w.y, w.z]);
        }
    }
    (
        path.last().map(pose).unwrap_or_else(Se3::identity),
        [0.0; 6],
    )
}

/// The quintic Hermite basis on [0, 1] with zero end accelerations: the weights of the start and
/// end values (`p0`, `p1`) and of the start and end slopes (`v0`, `v1`), and their derivatives.
struct Hermite {
    p0: f64,
    p1: f64,
    v0: f64,
    v1: f64,
    dp0: f64,
    dp1: f64,
    dv0: f64,
    dv1: f64,
}

impl Hermite {
    fn at(t: f64) -> Self {
        let (t2, t3, t4, t5) = (t * t, t * t * t, t * t * t * t, t * t * t * t * t);
        let p1 = 10.0 * t3 - 15.0 * t4 + 6.0 * t5;
        let dp1 = 30.0 * t2 - 60.0 * t3 + 30.0 * t4;
        Self {
            p0: 1.0 - p1,
            p1,
            v0: t - 6.0 * t3 + 8.0 * t4 - 3.0 * t5,
            v1: -4.0 * t3 + 7.0 * t4 - 3.0 * t5,
            dp0: -dp1,
            dp1,
            dv0: 1.0 - 18.0 * t2 + 32.0 * t3 - 15.0 * t4,
            dv1: -12.0 * t2 + 28.0 * t3 - 15.0 * t4,
        }
    }
}

/// The spring-damper between the wrist and the interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coupling {
    /// N/m.
    pub k: f64,
    /// N s/m.
    pub d: f64,
    /// N m/rad.
    pub kr: f64,
    /// N m s/rad.
    pub dr: f64,
}

impl Coupling {
    /// From the scenario.
    pub fn from_spec(h: &HumanSpec) -> Self {
        Self {
            k: h.stiffness_n_per_m,
            d: h.damping_n_s_per_m,
            kr: h.rot_stiffness_nm_per_rad,
            dr: h.rot_damping_nm_s_per_rad,
        }
    }

    /// The wrench the wrist applies to the interface, world-aligned at the sensor origin `[f; m]`,
    /// from the wrist pose and twist and the sensor frame's pose and twist (world-aligned).
    pub fn wrench(
        &self,
        world_from_wrist: &Se3,
        wrist_twist: &[f64; 6],
        world_from_sensor: &Se3,
        sensor_twist: &[f64; 6],
    ) -> [f64; 6] {
        let dx = world_from_wrist.trans - world_from_sensor.trans;
        let dr = log3(&(world_from_wrist.rot * world_from_sensor.rot.transpose()));
        let mut w = [0.0; 6];
        for i in 0..3 {
            w[i] = self.k * dx[i] + self.d * (wrist_twist[i] - sensor_twist[i]);
            w[3 + i] = self.kr * dr[i] + self.dr * (wrist_twist[3 + i] - sensor_twist[3 + i]);
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wp(t_s: f64, xyz_m: [f64; 3], yaw: f64, twist: [f64; 6]) -> Waypoint {
        Waypoint {
            t_s,
            xyz_m,
            rpy_rad: [std::f64::consts::PI, 0.0, yaw],
            twist,
        }
    }

    /// The reported twist is the derivative of the pose (finite differences), the path passes
    /// each waypoint with its velocity, and a turn about the vertical keeps the roll and pitch.
    #[test]
    fn the_twist_is_the_derivative_of_the_pose_and_waypoints_keep_their_velocity() {
        let (v, w) = (0.5, 0.3);
        let path = [
            wp(0.0, [0.0, 0.0, 1.0], 0.0, [0.0; 6]),
            wp(2.0, [0.5, 0.0, 1.0], 0.0, [v, 0.0, 0.0, 0.0, 0.0, w]),
            wp(4.0, [1.5, 0.2, 1.0], 0.6, [v, 0.1, 0.0, 0.0, 0.0, w]),
            wp(6.0, [2.0, 0.3, 1.0], 0.9, [0.0; 6]),
        ];
        for k in 1..600 {
            let t = k as f64 * 0.01;
            let h = 1e-6;
            let (a, tw) = wrist_at(&path, t);
            let (b, _) = wrist_at(&path, t + h);
            let dv = (b.trans - a.trans) / h;
            let dw = log3(&(b.rot * a.rot.transpose())) / h;
            for i in 0..3 {
                assert!((dv[i] - tw[i]).abs() < 1e-4, "t {t}: v {dv:?} vs {tw:?}");
                assert!(
                    (dw[i] - tw[3 + i]).abs() < 1e-4,
                    "t {t}: w {dw:?} vs {tw:?}"
                );
            }
            // Roll and pitch stay: the EE-like z axis points down throughout.
            assert!((a.rot[(2, 2)] + 1.0).abs() < 1e-9, "t {t}");
        }
        let (_, at2) = wrist_at(&path, 2.0);
        assert!(
            (at2[0] - v).abs() < 1e-9 && (at2[5] - w).abs() < 1e-9,
            "{at2:?}"
        );
        let (end, still) = wrist_at(&path, 7.0);
        assert_eq!(still, [0.0; 6]);
        assert!((end.trans - Vector3::new(2.0, 0.3, 1.0)).norm() < 1e-12);
    }

    /// Without velocities a segment is the minimum-jerk profile (the approach's).
    #[test]
    fn zero_velocities_give_the_minimum_jerk_profile() {
        let path = [
            wp(0.0, [0.0, 0.0, 1.0], 0.0, [0.0; 6]),
            wp(2.0, [1.0, 0.0, 1.0], 0.0, [0.0; 6]),
        ];
        for k in 0..=20 {
            let tau = k as f64 / 20.0;
            let s = tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau);
            let (p, _) = wrist_at(&path, 2.0 * tau);
            assert!((p.trans.x - s).abs() < 1e-12, "{tau}");
        }
    }
}
