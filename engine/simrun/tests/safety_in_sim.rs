//! The safety behaviour of a full simulated run (task tree, supervisor, controller, world): a pull
//! above the clamp's capacity ends conjoined mode and holds for 3 s; an FT sensor that goes silent
//! stops the robot. The scenarios are co_carry's with one change each.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_runtime::RunOptions;
use mocaman_safety::{EndReason, Event, FaultKind, Mode, MotionPermission};
use mocaman_sim::Scenario;
use mocaman_simrun::SimRun;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn scenario(edit: impl Fn(&mut Scenario)) -> Scenario {
    let mut s = Scenario::load(&root().join("tasks/co_carry.scenario.ron")).unwrap();
    edit(&mut s);
    s
}

#[test]
fn a_pull_above_the_clamp_capacity_ends_conjoined_mode_and_holds_3_s() {
    // Two seconds after clamping, the worker's wrist jerks 0.3 m sideways in 0.3 s.
    let s = scenario(|s| {
        let w = s.human.path[0].clone();
        s.human.path.truncate(1);
        let mut a = w.clone();
        a.t_s = 8.5;
        let mut b = w.clone();
        b.t_s = 8.8;
        b.xyz_m[1] += 0.3;
        s.human.path.extend([a, b]);
    });
    let mut run = SimRun::new(
        &root().join("tasks/co_carry.ron"),
        s,
        &RunOptions::moca(root()),
    )
    .unwrap();
    let mut ended_at = None;
    let mut conjoined = false;
    while !run.done() && run.world.now_ns() < 20_000_000_000 {
        let t = run.step();
        conjoined |= t.verdict.mode.is_conjoined();
        if let Some(Event::ConjoinedEnded(r)) = t.verdict.event {
            assert_eq!(r, EndReason::ForceExceeded);
            ended_at = Some(t.now_ns);
        }
        if let Some(e) = ended_at
            && t.now_ns < e + 3_000_000_000
        {
            assert!(
                matches!(
                    t.verdict.motion,
                    MotionPermission::Hold | MotionPermission::Stop
                ),
                "moved during the hold at {} ns",
                t.now_ns
            );
            assert!(!t.verdict.mode.is_conjoined());
        }
    }
    assert!(conjoined, "never conjoined");
    let e = ended_at.expect("conjoined mode never ended");
    assert!((8.5e9..9.0e9).contains(&(e as f64)), "ended at {e} ns");
    let summary = run.summary();
    assert_eq!(summary.status, "FAILURE", "{}", summary.text());
    // The supervisor's 36.54 N limit ends conjoined mode before the magnets' 39.06 N let go, and
    // the conjoined leaf fails with that reason (the run then ends with the tree).
    assert!(
        summary.text().contains("clamp force exceeded"),
        "{}",
        summary.text()
    );
}

#[test]
fn an_ft_sensor_that_goes_silent_stops_the_robot() {
    let s = scenario(|s| s.ft.silent_from_s = Some(3.0));
    let mut run = SimRun::new(
        &root().join("tasks/co_carry.ron"),
        s,
        &RunOptions::moca(root()),
    )
    .unwrap();
    let mut fault_at = None;
    while !run.done() && run.world.now_ns() < 6_000_000_000 {
        let t = run.step();
        if t.verdict.mode == Mode::Fault(FaultKind::FtStale) && fault_at.is_none() {
            fault_at = Some(t.now_ns);
        }
        if fault_at.is_some() {
            assert_eq!(t.verdict.motion, MotionPermission::Stop);
            assert_eq!(t.base_twist, [0.0; 3], "the base must stop");
        }
    }
    // The last sample is at 2.999 s; the FT timeout is 10 ms.
    let f = fault_at.expect("no fault");
    assert!(
        (3_009_000_000..=3_011_000_000).contains(&f),
        "fault at {f} ns"
    );
    let summary = run.summary();
    assert_eq!(summary.status, "FAILURE");
    assert!(
        summary
            .reason
            .unwrap_or_default()
            .contains("supervisor fault")
    );
}

#[test]
fn two_runs_of_the_same_scenario_are_identical() {
    let go = || {
        let mut run = SimRun::new(
            &root().join("tasks/co_carry.ron"),
            scenario(|_| {}),
            &RunOptions::moca(root()),
        )
        .unwrap();
        let mut bits = Vec::new();
        while run.world.now_ns() < 8_000_000_000 {
            let t = run.step();
            bits.extend(
                t.q.iter()
                    .chain(t.arm_torque_nm.iter())
                    .chain(t.ft_raw.iter())
                    .map(|v| v.to_bits()),
            );
        }
        bits
    };
    assert_eq!(go(), go());
}

/// The controller does not know the object's mass: it holds it on its impedance (the sag is
/// weight / K_z), and the joint limits bound the realised acceleration (with the estimated
/// disturbance), so an unknown load does not saturate them (it did before: a 2.8 kg load made the
/// arm fall).
#[test]
fn the_controller_holds_an_unknown_3_1_kg_load_on_its_stiffness() {
    use mocaman_control::{ControlInput, Goal, Preset, WholeBodyController};
    use mocaman_robot::{Data, forward_kinematics, update_frame_placement};
    use mocaman_sim::{Actuation, SimSettings, World};
    let (cfg, model, settings) = mocaman_runtime::read_robot(&RunOptions::moca(root())).unwrap();
    let ee = model.frame_id(&cfg.frames.end_effector).unwrap();
    let s = model.frame_id(&cfg.frames.ft_sensor).unwrap();
    let mut ctl = WholeBodyController::new(model.clone(), &cfg, settings.clone(), 1e-3).unwrap();
    let text = "Scenario(seed: 1, duration_s: 10.0, human: (path: [(t_s: 0.0, xyz_m: (0, 0, 0))]), objects: [(name: \"case\", mass_kg: 3.1, size_m: (0.44, 0.34, 0.14), xyz_m: (0.5069, 0.0, 0.8103))])";
    let mut w = World::new(
        Scenario::parse("x", text).unwrap(),
        SimSettings::default(),
        model.clone(),
        ee,
        s,
    );
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &w.q);
    let p0 = update_frame_placement(&model, &mut data, ee);
    let a = &settings.presets.autonomous;
    let k = [
        a.stiffness_n_per_m[0],
        a.stiffness_n_per_m[1],
        1800.0,
        a.stiffness_nm_per_rad[0],
        a.stiffness_nm_per_rad[1],
        a.stiffness_nm_per_rad[2],
    ];
    for _ in 0..4000 {
        let sn = w.sensors();
        let goal = Goal {
            stiffness: Some(k),
            ..Goal::hold_at(p0, Preset::Autonomous)
        };
        let cmd = ctl.step(&ControlInput {
            q: sn.q,
            qd: sn.qd,
            external_wrench: [0.0; 6],
            goal,
            permission: MotionPermission::Free,
        });
        w.step(&Actuation {
            arm_torque_nm: cmd.arm_torque_nm,
            base_twist: cmd.base_twist,
            hand_close: true,
        });
    }
    let t = w.truth();
    assert_eq!(t.held, Some(0), "the hand closed on the case");
    let sag = p0.trans.z - t.world_from_ee.trans.z;
    let expected = 3.1 * 9.81 / 1800.0;
    assert!(
        (sag - expected).abs() < 0.3 * expected,
        "sag {sag} m, expected about {expected} m"
    );
    let qd: f64 = w.qd[3..].iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(qd < 0.05, "still moving: |qd| = {qd}");
}
