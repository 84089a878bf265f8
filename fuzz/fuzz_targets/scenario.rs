//! The scenario reader on any text: a validated scenario or a located error, never a panic; a
//! valid scenario is also checked against MOCA's arm limits.
#![no_main]
use libfuzzer_sys::fuzz_target;

/// The Panda's joint limits (rad), as in robots/moca/moca.urdf.
const LIMITS: [(f64, f64); 7] = [
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
];

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match mocaman_sim::Scenario::parse("fuzz.ron", text) {
        Ok(s) => {
            let limits: Vec<(String, f64, f64)> = LIMITS
                .iter()
                .enumerate()
                .map(|(i, (lo, hi))| (format!("panda_joint{}", i + 1), *lo, *hi))
                .collect();
            if let Err(e) = s.check_robot("fuzz.ron", text, &limits) {
                let _ = e.to_string();
            }
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
