//! Benchmark: the dynamics bundle of one control tick on the 10-DoF MOCA model:
//! forward kinematics with velocities, EE placement, EE Jacobian, `Jdot qd`, CRBA, RNEA.
//!
//! The same bundle through Pinocchio's C++ library is `benches/pinocchio/bundle.cpp`; run both side by
//! side with `python3 benches/pinocchio/compare.py` (it builds and alternates them). Each call is timed
//! alone with a monotonic clock (about 20 ns of overhead, the same on both sides) over a fixed
//! sequence of states from SplitMix64, identical to the C++ one.
//!
//! Output: one JSON line `{"impl": "mocaman", "calls": N, "median_ns": .., "p99_ns": .., "checksum": ..}`.

use mocaman_robot::{
    Data, RobotConfig, crba, forward_kinematics_second_order, frame_jacobian, frame_jdot_qd, rnea,
};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

/// SplitMix64 (Steele, Lea, Flood 2014), mapped to [0, 1).
struct SplitMix(u64);
impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn main() {
    let calls: usize = std::env::args()
        .skip_while(|a| a != "--calls")
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(200_000);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cfg = match RobotConfig::from_file(&root.join("robots/moca/moca.ron")) {
        Ok(c) => c,
        Err(e) => return eprintln!("{e}"),
    };
    let model = match cfg.load_model(&root.join("robots/moca/moca.urdf")) {
        Ok(m) => m,
        Err(e) => return eprintln!("{e}"),
    };
    let ee = match model.frame_id(&cfg.frames.end_effector) {
        Ok(f) => f,
        Err(e) => return eprintln!("{e}"),
    };
    let nv = model.nv();
    // 1024 states: q within limits (base x, y in [-1, 1] m, yaw in [-pi, pi]), qd in [-1, 1], qdd in [-2, 2].
    let mut rng = SplitMix(42);
    let states: Vec<[Vec<f64>; 3]> = (0..1024)
        .map(|_| {
            let q = model.joints[1..]
                .iter()
                .map(|j| {
                    if j.limits.lower.is_finite() {
                        rng.uniform(j.limits.lower, j.limits.upper)
                    } else if j.kind == mocaman_robot::JointKind::Prismatic {
                        rng.uniform(-1.0, 1.0)
                    } else {
                        rng.uniform(-std::f64::consts::PI, std::f64::consts::PI)
                    }
                })
                .collect();
            let qd = (0..nv).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let qdd = (0..nv).map(|_| rng.uniform(-2.0, 2.0)).collect();
            [q, qd, qdd]
        })
        .collect();
    let mut data = Data::new(&model);
    let mut checksum = 0.0;
    let bundle = |data: &mut Data, s: &[Vec<f64>; 3]| {
        forward_kinematics_second_order(&model, data, &s[0], &s[1], None);
        frame_jacobian(&model, data, ee);
        let drift = frame_jdot_qd(&model, data, ee);
        crba(&model, data, &s[0]);
        rnea(&model, data, &s[0], &s[1], &s[2]);
        black_box(&drift);
        data.tau[0] + data.mass_matrix[(3, 3)] + data.frame_jacobian[(0, 3)] + drift[0]
    };
    for i in 0..20_000 {
        checksum += bundle(&mut data, &states[i % states.len()]);
    }
    let mut times = Vec::with_capacity(calls);
    for i in 0..calls {
        let s = &states[i % states.len()];
        let t = Instant::now();
        let c = bundle(&mut data, black_box(s));
        times.push(t.elapsed().as_nanos() as f64);
        checksum += c;
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let p99 = times[times.len() * 99 / 100];
    println!(
        "{{\"impl\": \"mocaman\", \"calls\": {calls}, \"median_ns\": {median:.0}, \"p99_ns\": {p99:.0}, \"checksum\": {checksum:.6e}}}"
    );
}
