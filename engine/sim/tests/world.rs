//! The simulated world: determinism, the clamp's capacity, the FT sensor, scenario errors.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use mocaman_robot::RobotConfig;
use mocaman_sim::{Actuation, Scenario, SimSettings, World};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn world(text: &str) -> World {
    let cfg = RobotConfig::from_file(&root().join("robots/moca/moca.ron")).unwrap();
    let model = cfg
        .load_model(&root().join("robots/moca/moca.urdf"))
        .unwrap();
    let ee = model.frame_id(&cfg.frames.end_effector).unwrap();
    let s = model.frame_id(&cfg.frames.ft_sensor).unwrap();
    World::new(
        Scenario::parse("t.ron", text).unwrap(),
        SimSettings::default(),
        model,
        ee,
        s,
    )
}

const STILL: &str =
    "Scenario(seed: 3, duration_s: 5.0, human: (path: [(t_s: 0.0, xyz_m: (1.1, 0.25, 0.96))]))";

fn idle() -> Actuation {
    Actuation {
        arm_torque_nm: [0.0; 7],
        base_twist: [0.0; 3],
        hand_close: false,
    }
}

#[test]
fn the_same_seed_gives_the_same_world_bit_for_bit() {
    let run = |text: &str| {
        let mut w = world(text);
        let mut out = Vec::new();
        for k in 0..500 {
            let a = Actuation {
                arm_torque_nm: [0.5 * (k as f64 * 0.01).sin(); 7],
                base_twist: [0.1, 0.0, 0.05],
                hand_close: k > 200,
            };
            w.step(&a);
            let s = w.sensors();
            out.extend(s.q.iter().chain(s.ft_raw.iter()).map(|v| v.to_bits()));
        }
        out
    };
    assert_eq!(run(STILL), run(STILL));
    assert_ne!(
        run(STILL),
        run(&STILL.replace("seed: 3", "seed: 4")),
        "the noise depends on the seed"
    );
}

#[test]
fn the_panda_holds_itself_against_gravity_and_the_base_tracks_its_twist() {
    let mut w = world(STILL);
    let q0 = w.q;
    for _ in 0..1000 {
        w.step(&idle());
    }
    for i in 3..10 {
        assert!(
            (w.q[i] - q0[i]).abs() < 1e-6,
            "joint {i} drifted by {}",
            w.q[i] - q0[i]
        );
    }
    // A body-frame twist of 0.5 m/s forward: first-order lag with 0.1 s, within 3 m/s^2.
    for _ in 0..1000 {
        w.step(&Actuation {
            base_twist: [0.5, 0.0, 0.0],
            ..idle()
        });
    }
    assert!(
        (w.qd[0] - 0.5).abs() < 1e-3 && w.qd[1].abs() < 1e-9,
        "{:?}",
        &w.qd[..3]
    );
}

#[test]
fn a_pull_above_the_clamp_capacity_detaches_it() {
    // Clamped at 0.1 s; the wrist then moves 0.8 m away in 0.3 s; the arm is only gravity-compensated.
    let text = "Scenario(seed: 1, duration_s: 5.0, human: (path: [(t_s: 0.0, xyz_m: (0.6554, 0.1485, 0.8103), rpy_rad: (3.14159265, 0.0, -0.78539816)), (t_s: 0.2, xyz_m: (0.6554, 0.1485, 0.8103), rpy_rad: (3.14159265, 0.0, -0.78539816)), (t_s: 0.5, xyz_m: (1.4554, 0.1485, 0.8103), rpy_rad: (3.14159265, 0.0, -0.78539816))], rot_stiffness_nm_per_rad: 0.0, rot_damping_nm_s_per_rad: 0.0), clamp: [(t_s: 0.1, closed: true)])";
    let mut w = world(text);
    let mut peak: f64 = 0.0;
    let mut detached_at = None;
    for k in 0..1000 {
        w.step(&idle());
        let t = w.truth();
        let f = (t.coupling_world[0].powi(2)
            + t.coupling_world[1].powi(2)
            + t.coupling_world[2].powi(2))
        .sqrt();
        peak = peak.max(f);
        if t.clamp_detached {
            detached_at = Some(k);
            assert!(!w.sensors().switch_closed);
            break;
        }
        assert!(w.sensors().switch_closed || k < 100);
    }
    assert!(detached_at.is_some(), "never detached (peak {peak} N)");
    // The magnets hold up to their measured detachment force, 39.06 N.
    assert!(
        peak <= 39.06,
        "a transmitted force above the detachment force: {peak} N"
    );
    assert!(peak > 36.54, "detached early at {peak} N");
}

#[test]
fn the_ft_sensor_reads_the_interface_weight_and_can_go_silent() {
    let mut w = world(&STILL.replace("human:", "ft: (bias: (1.0, 0.0, 0.0, 0.0, 0.0, 0.0), noise_force_n: 0.0, noise_moment_nm: 0.0, silent_from_s: Some(0.5)), human:"));
    w.step(&idle());
    let s = w.sensors();
    let f = (s.ft_raw[0] - 1.0).hypot(s.ft_raw[1]).hypot(s.ft_raw[2]);
    assert!((f - 0.47 * 9.81).abs() < 0.05, "weight {f}");
    for _ in 0..600 {
        w.step(&idle());
    }
    let s = w.sensors();
    assert_eq!(s.ft_stamp_ns, 499_000_000, "no sample from 0.5 s on");
}

#[test]
fn scenario_errors_name_the_place() {
    let e = Scenario::parse(
        "s.ron",
        "Scenario(seed: 1, duration_s: 5.0, humna: (path: []))",
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("s.ron:1:") && e.contains("humna"), "{e}");
    let e = Scenario::parse("s.ron", "Scenario(seed: 1, duration_s: 5.0, human: (path: [(t_s: 0.0, xyz_m: (0, 0, 1))]), gestures: [(t_s: 1.0, gesture: \"fsit\")])").unwrap_err().to_string();
    assert!(
        e.contains("`gestures[0].gesture`") && e.contains("unknown gesture `fsit`"),
        "{e}"
    );
    let e = Scenario::parse("s.ron", "Scenario(seed: 1, duration_s: 5.0, human: (path: [(t_s: 1.0, xyz_m: (0, 0, 1)), (t_s: 0.5, xyz_m: (0, 0, 1))]))").unwrap_err().to_string();
    assert!(e.contains("`human.path[1].t_s`"), "{e}");
    let e = Scenario::parse(
        "s.ron",
        "Scenario(seed: 1, duration_s: -5.0, human: (path: [(t_s: 0.0, xyz_m: (0, 0, 1))]))",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`duration_s`"), "{e}");
    let e = Scenario::parse("s.ron", "Scenario(seed: 1, duration_s: 5.0, human: (path: [(t_s: 0.0, xyz_m: (0, 0, 1))]), objects: [(name: \"x\", mass_kg: 300.0, size_m: (1, 1, 1), xyz_m: (0, 0, 0))])").unwrap_err().to_string();
    assert!(e.contains("`objects[0].mass_kg`"), "{e}");
}
