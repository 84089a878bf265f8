//! Carry quality: how much the robot sways under the worker while they carry together, measured
//! the way `tests/recording/carry_metrics.py` measures it from a recording's `/base_pose`,
//! `/ee_pose` and the forces (the two are cross-checked in CI).
//!
//! Over the samples of the carry (conjoined with base priority), each signal is split into its
//! slow part, a centred moving average over `window_s` (2 s: a step of a walk, a turn the worker
//! leads), and the residual, what is left: sway. Reported as the residual's peak to peak:
//! - the base's yaw relative to the EE's heading (rad): a turn the worker leads moves both, so
//!   it cancels; a base that swings under a steady EE does not;
//! - the EE's position in the arm-base frame, forward (x) and lateral (y) (m): how much the arm
//!   moves on the base while the worker walks straight;
//!
//! and the largest interaction force (N) and moment (N m) the FT sensor measures (compensated) and,
//! in the simulator, the largest force on the worker (ground truth at the clamp).

use mocaman_robot::Se3;

/// One sample of the carry (the recording's rate, 100 Hz, is enough).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarrySample {
    /// Time (s).
    pub t_s: f64,
    /// The base's yaw in the world (rad).
    pub base_yaw_rad: f64,
    /// `world_from_ee`, measured.
    pub world_from_ee: Se3,
    /// The EE in the arm-base frame, `arm_base_from_ee` translation (m).
    pub arm_base_from_ee_xyz_m: [f64; 3],
    /// |measured interaction force| (N) and |moment| about the sensor (N m), FT sensor
    /// compensated: what the supervisor compares with the clamp's capacity.
    pub force_n: f64,
    /// See above.
    pub moment_nm: f64,
    /// |the worker's force| (N), ground truth; NaN when unknown (a robot run).
    pub worker_force_n: f64,
}

/// The EE's heading in the world (rad): the yaw of its x axis projected on the floor.
pub fn heading_rad(world_from_x: &Se3) -> f64 {
    let r = &world_from_x.rot;
    r[(1, 0)].atan2(r[(0, 0)])
}

/// Carry quality over one carry.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CarryMetrics {
    /// The carry's duration (s).
    pub duration_s: f64,
    /// Peak to peak of the residual of the base's yaw relative to the EE's heading (rad).
    pub yaw_sway_rad: f64,
    /// Peak to peak of the residual of the EE in the arm-base frame, x (forward) and y (m).
    pub ee_sway_m: [f64; 2],
    /// The largest |measured interaction force| (N) and moment (N m).
    pub peak_force_n: f64,
    /// See above.
    pub peak_moment_nm: f64,
    /// The largest |worker's force| (N), ground truth; NaN when unknown.
    pub peak_worker_force_n: f64,
}

/// Add multiples of 2 pi so that consecutive values differ by less than pi.
fn unwrap(x: &mut [f64]) {
    for i in 1..x.len() {
        let d = x[i] - x[i - 1];
        x[i] -= (d / std::f64::consts::TAU).round() * std::f64::consts::TAU;
    }
}

/// Peak to peak of `x - moving_average(x)` for samples at times `t`: the average is centred on
/// each sample over `window_s`, the window narrowed symmetrically near the ends of the series (so
/// that a linear trend leaves no residual anywhere, ends included).
pub fn residual_peak_to_peak(t: &[f64], x: &[f64], window_s: f64) -> f64 {
    let n = x.len().min(t.len());
    if n == 0 {
        return 0.0;
    }
    // Prefix sums: each window's mean in O(1).
    let mut prefix = vec![0.0; n + 1];
    for i in 0..n {
        prefix[i + 1] = prefix[i] + x[i];
    }
    let (mut lo, mut hi) = (0usize, 0usize);
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    let (t0, t1) = (t[0], t[n - 1]);
    for i in 0..n {
        let half = (0.5 * window_s).min(t[i] - t0).min(t1 - t[i]);
        while t[lo] < t[i] - half - 1e-12 {
            lo += 1;
        }
        while hi < n && t[hi] <= t[i] + half + 1e-12 {
            hi += 1;
        }
        let mean = (prefix[hi] - prefix[lo]) / (hi - lo) as f64;
        let r = x[i] - mean;
        min = min.min(r);
        max = max.max(r);
    }
    max - min
}

/// The carry's metrics, `None` without samples.
pub fn carry_metrics(samples: &[CarrySample], window_s: f64) -> Option<CarryMetrics> {
    let (first, last) = (samples.first()?, samples.last()?);
    let t: Vec<f64> = samples.iter().map(|s| s.t_s).collect();
    let mut base: Vec<f64> = samples.iter().map(|s| s.base_yaw_rad).collect();
    let mut ee: Vec<f64> = samples
        .iter()
        .map(|s| heading_rad(&s.world_from_ee))
        .collect();
    unwrap(&mut base);
    unwrap(&mut ee);
    let rel: Vec<f64> = base.iter().zip(&ee).map(|(b, e)| b - e).collect();
    let axis = |k: usize| -> Vec<f64> {
        samples
            .iter()
            .map(|s| s.arm_base_from_ee_xyz_m[k])
            .collect()
    };
    let peak = |f: fn(&CarrySample) -> f64| samples.iter().map(f).fold(f64::NAN, f64::max);
    Some(CarryMetrics {
        duration_s: last.t_s - first.t_s,
        yaw_sway_rad: residual_peak_to_peak(&t, &rel, window_s),
        ee_sway_m: [
            residual_peak_to_peak(&t, &axis(0), window_s),
            residual_peak_to_peak(&t, &axis(1), window_s),
        ],
        peak_force_n: peak(|s| s.force_n),
        peak_moment_nm: peak(|s| s.moment_nm),
        peak_worker_force_n: peak(|s| s.worker_force_n),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ramp_has_no_residual_and_a_sine_its_full_swing() {
        let t: Vec<f64> = (0..2001).map(|i| i as f64 * 0.01).collect();
        let ramp: Vec<f64> = t.iter().map(|t| 0.3 * t).collect();
        // A linear trend is its own centred average, at the ends too.
        let pp = residual_peak_to_peak(&t, &ramp, 2.0);
        assert!(pp < 1e-9, "{pp}");
        // A 0.7 Hz sine of amplitude 0.1 survives the 2 s average almost whole.
        let sine: Vec<f64> = t
            .iter()
            .map(|t| 0.1 * (std::f64::consts::TAU * 0.7 * t).sin())
            .collect();
        let pp = residual_peak_to_peak(&t, &sine, 2.0);
        assert!((0.19..0.26).contains(&pp), "{pp}");
    }

    #[test]
    fn a_turn_led_by_the_worker_is_not_sway() {
        // Base and EE turn together through 90 degrees (and past +-pi): no relative sway.
        let samples: Vec<CarrySample> = (0..1000)
            .map(|i| {
                let t = i as f64 * 0.01;
                let yaw = 2.5 + 0.6 * t.min(5.0);
                let rot = nalgebra::Rotation3::from_euler_angles(std::f64::consts::PI, 0.0, yaw);
                CarrySample {
                    t_s: t,
                    base_yaw_rad: yaw,
                    world_from_ee: Se3 {
                        rot: *rot.matrix(),
                        trans: nalgebra::Vector3::zeros(),
                    },
                    arm_base_from_ee_xyz_m: [0.5, 0.0, 0.4],
                    force_n: 1.0,
                    moment_nm: 0.1,
                    worker_force_n: f64::NAN,
                }
            })
            .collect();
        let m = carry_metrics(&samples, 2.0).unwrap();
        assert!(m.yaw_sway_rad < 1e-9, "{m:?}");
        assert_eq!(m.ee_sway_m, [0.0, 0.0]);
        assert_eq!(m.peak_force_n, 1.0);
        assert!(m.peak_worker_force_n.is_nan());
    }
}
