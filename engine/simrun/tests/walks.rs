//! The carry walks of tasks/walks under every plant mismatch: each completes, conjoined mode never
//! ends on a force or moment, the clamp holds, and the carry's sway (engine/runtime/src/carry.rs)
//! and peak force stay within the targets. The same table, measured from the bags by an
//! independent reader, is tests/recording/carry_table.py's (docs/results.md).
//!
//! Mismatches: the robot's software always assumes the nominal plant (base lag 0.1 s, interface
//! 0.47 kg, the case's weight unknown to it, a worker of 400 N/m).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_runtime::RunOptions;
use mocaman_safety::{EndReason, Event};
use mocaman_sim::Scenario;
use mocaman_simrun::SimRun;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// (label, the change).
type Mismatch = (&'static str, fn(&mut Scenario));

const MISMATCHES: [Mismatch; 10] = [
    ("nominal", |_| {}),
    ("ideal base (lag 0)", |s| s.plant.base_lag_s = Some(0.0)),
    ("base lag 0.05 s", |s| s.plant.base_lag_s = Some(0.05)),
    ("base lag 0.2 s", |s| s.plant.base_lag_s = Some(0.2)),
    ("case +30 %", |s| {
        s.objects.iter_mut().for_each(|o| o.mass_kg *= 1.3)
    }),
    ("case -30 %", |s| {
        s.objects.iter_mut().for_each(|o| o.mass_kg *= 0.7)
    }),
    ("interface +0.1 kg", |s| {
        s.plant.interface_mass_kg = Some(0.57)
    }),
    ("interface -0.1 kg", |s| {
        s.plant.interface_mass_kg = Some(0.37)
    }),
    ("worker 200 N/m", |s| s.human.stiffness_n_per_m = 200.0),
    ("worker 800 N/m", |s| s.human.stiffness_n_per_m = 800.0),
];

/// The sway targets (rad, m), the peak force (N) and the peak moment (N m: half the clamp's
/// 2.1 N m; the centre of compliance at the clamp keeps it below 0.5 N m, at the EE it reaches
/// 1.5 N m in the 90 degree turn).
const YAW_SWAY_RAD: f64 = 0.05;
const EE_SWAY_M: f64 = 0.05;
const PEAK_FORCE_N: f64 = 15.0;
const PEAK_MOMENT_NM: f64 = 1.05;

/// Every mismatch on one walk; `peak_n` is the walk's peak-force bound.
fn walk(name: &str, peak_n: f64) {
    let path = root().join(format!("tasks/walks/{name}.scenario.ron"));
    let mut failures = Vec::new();
    for (label, change) in MISMATCHES {
        let mut s = Scenario::load(&path).unwrap();
        change(&mut s);
        let mut run = SimRun::new(
            &root().join("tasks/co_carry.ron"),
            s,
            &RunOptions::moca(root()),
        )
        .unwrap();
        let mut ended = None;
        while !run.done() {
            let t = run.step();
            if let Some(Event::ConjoinedEnded(r)) = t.verdict.event
                && r != EndReason::SwitchOpened
            {
                ended = Some(r);
            }
        }
        let summary = run.summary();
        let Some(c) = summary.carry else {
            failures.push(format!("{label}: no carry\n{}", summary.text()));
            continue;
        };
        let text = summary.text();
        let line = text
            .lines()
            .find(|l| l.starts_with("carry ("))
            .unwrap_or("");
        println!("{name}, {label}: {}, {line}", summary.status);
        let ok = summary.status == "SUCCESS"
            && ended.is_none()
            && summary.clamp_held
            && c.yaw_sway_rad <= YAW_SWAY_RAD
            && c.ee_sway_m.iter().all(|v| *v <= EE_SWAY_M)
            && c.peak_force_n <= peak_n
            && c.peak_moment_nm <= PEAK_MOMENT_NM;
        if !ok {
            failures.push(format!(
                "{label}: ended {ended:?}, {c:?}\n{}",
                summary.text()
            ));
        }
    }
    assert!(failures.is_empty(), "{name}:\n{}", failures.join("\n\n"));
}

#[test]
fn straight_at_0_2_m_per_s() {
    walk("straight_0.2", PEAK_FORCE_N);
}

#[test]
fn straight_at_0_5_m_per_s() {
    walk("straight_0.5", PEAK_FORCE_N);
}

/// At 0.75 m/s the paper's admittance itself asks for more than 15 N: D_d v = 20 N s/m x 0.75 m/s
/// = 15 N at a steady pace, plus the 0.5 N deadband. The bound is that, plus 1 N.
#[test]
fn straight_at_0_75_m_per_s() {
    walk("straight_0.75", 20.0 * 0.75 + 0.5 + 1.0);
}

#[test]
fn stop_and_go() {
    walk("stop_and_go", PEAK_FORCE_N);
}

#[test]
fn diagonal() {
    walk("diagonal", PEAK_FORCE_N);
}

#[test]
fn sideways_steps() {
    walk("sideways", PEAK_FORCE_N);
}

#[test]
fn a_45_degree_turn() {
    walk("turn_45", PEAK_FORCE_N);
}

#[test]
fn a_90_degree_turn_at_0_6_rad_per_s() {
    walk("turn_90", PEAK_FORCE_N);
}

#[test]
fn a_5_kg_case() {
    walk("case_5kg", PEAK_FORCE_N);
}
