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

/// The wrist pose and world-aligned twist `[v; w]` at `t_s` on the path: minimum-jerk between
/// consecutive waypoints (position on the line, orientation about the fixed axis), still outside.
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
            let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
            let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / dur;
            let dp = pb.trans - pa.trans;
            let aa = log3(&(pa.rot.transpose() * pb.rot));
            let angle = aa.norm();
            let rot = if angle > 1e-12 {
                pa.rot * rot_about_axis(&(aa / angle), s * angle)
            } else {
                pa.rot
            };
            let w = pa.rot * aa * ds;
            let v = dp * ds;
            return (
                Se3 {
                    rot,
                    trans: pa.trans + dp * s,
                },
                [v.x, v.y, v.z, w.x, w.y, w.z],
            );
        }
    }
    (
        path.last().map(pose).unwrap_or_else(Se3::identity),
        [0.0; 6],
    )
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
