//! What a person feels in a simulated co-carry, measured on whole runs (task tree, supervisor,
//! controller, world): the stiffness the task asks for is the one in effect, a tare while the worker
//! pulls is refused, the hold after an over-force is compliant, a gesture is one event.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_runtime::{RunOptions, Tick};
use mocaman_safety::{EndReason, Event, Mode};
use mocaman_sim::Scenario;
use mocaman_sim::scenario::{GestureAt, PullAt};
use mocaman_simrun::SimRun;
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn co_carry(edit: impl Fn(&mut Scenario)) -> Scenario {
    let mut s = Scenario::load(&root().join("tasks/co_carry.scenario.ron")).unwrap();
    edit(&mut s);
    s
}

/// Run `task` on `scenario` to its end (or `limit_s`), every tick to `each`.
fn run_with(
    task: &str,
    scenario: Scenario,
    opts: &RunOptions,
    limit_s: f64,
    mut each: impl FnMut(&SimRun, &Tick),
) -> SimRun {
    let mut run = SimRun::new(&root().join(task), scenario, opts).unwrap();
    while !run.done() && (run.world.now_ns() as f64) < limit_s * 1e9 {
        let t = run.step();
        each(&run, &t);
    }
    run
}

#[test]
fn the_stiffness_in_effect_is_the_tasks_ramp() {
    // co_carry's Grasp ramps K_z from the value in effect (the arm-priority preset's 300 N/m) to
    // 1800 N/m over 1 s from the tick it starts; the controller's K_z in effect must be that ramp,
    // tick by tick (it used to stay at 300 N/m for the whole second, then jump in 0.2 s).
    let grasp = |run: &SimRun| {
        let spec = run.spec();
        (0..spec.nodes.len())
            .find(|i| spec.nodes[*i].name == "grasp")
            .map(|i| mocaman_tree::NodeId(i as u16))
            .unwrap()
    };
    let mut start_ns = None;
    let mut worst: f64 = 0.0;
    let mut samples = 0;
    let run = run_with(
        "tasks/co_carry.ron",
        co_carry(|_| {}),
        &RunOptions::moca(root()),
        60.0,
        |run, t| {
            let g = grasp(run);
            if start_ns.is_none() && run.tree.state.status(g) == mocaman_tree::Status::Running {
                start_ns = Some(t.now_ns);
            }
            if let Some(s) = start_ns {
                let tau = (t.now_ns.saturating_sub(s)) as f64 * 1e-9;
                if tau <= 1.5 {
                    let expected = 300.0 + 1500.0 * tau.min(1.0);
                    worst = worst.max((t.gains.stiffness[2] - expected).abs());
                    samples += 1;
                }
            }
        },
    );
    assert_eq!(run.summary().status, "SUCCESS");
    assert!(start_ns.is_some() && samples > 1000, "{samples}");
    // One tick of the ramp (1.5 N/m) is the discretisation.
    assert!(
        worst <= 1.5 + 1e-9,
        "K_z in effect off the task's ramp by {worst} N/m"
    );
}

#[test]
fn a_tare_while_the_worker_pulls_is_refused_and_conjoined_mode_waits() {
    // The worker pulls along y while clamping (a pull rising to 20 N from 5.5 s to 6.9 s, 14 N
    // when the clamp closes at 6.5 s): the tare the clamp asks for is refused, conjoined mode
    // waits, and begins once the pull is over, with a bias that reads no pull as zero. (Had the
    // worker walked on, assuming the robot followed, the still robot would pull the clamp off:
    // the clamp is the fuse.)
    let s = co_carry(|s| {
        s.pulls.push(PullAt {
            t_s: 5.5,
            duration_s: 1.4,
            force_n: [0.0, 20.0, 0.0],
        })
    });
    let mut conjoined_at = None;
    let mut refusals = 0;
    let run = run_with(
        "tasks/co_carry.ron",
        s,
        &RunOptions::moca(root()),
        12.0,
        |_, t| {
            if let Some(Event::Conjoined(_)) = t.verdict.event {
                conjoined_at.get_or_insert(t.now_ns);
            }
            refusals += usize::from(t.verdict.mode == Mode::Autonomous && t.switch_closed);
        },
    );
    let text = run.summary().text();
    assert!(text.contains("tare refused"), "{text}");
    let c = conjoined_at.unwrap_or_else(|| panic!("never conjoined\n{text}")) as f64 * 1e-9;
    // The pull is gone after 6.9 s.
    assert!((6.9..7.0).contains(&c), "conjoined at {c} s\n{text}");
    assert!(refusals > 300, "{refusals}");
    assert!(run.summary().clamp_held, "{text}");
    assert!(text.contains("Conjoined(Arm)"), "{text}");
}

/// co_carry_recover on co_carry's scenario with a jerk of the worker's wrist in the carry: 0.2 m
/// sideways in 0.3 s at 22 s, then staying there (slower or shorter steps the admittance follows
/// within the clamp's capacity). The supervisor ends conjoined mode above the
/// clamp's 36.54 N; in the 3 s hold the worker, still clamped, feels the arm's hold stiffness in
/// series with their own arm. Returns the mean and largest |worker's force| in the hold (N) and
/// whether the clamp held.
fn hold_after_a_jerk(controller: PathBuf) -> (f64, f64, bool) {
    let s = co_carry(|s| {
        let i = s.human.path.iter().position(|w| w.t_s >= 22.0).unwrap();
        let a = mocaman_sim::human::wrist_at(&s.human.path, 22.0).0;
        let rpy = s.human.path[i].rpy_rad;
        s.human.path.truncate(i);
        let w = |t_s: f64, dy: f64| mocaman_sim::scenario::Waypoint {
            t_s,
            xyz_m: [a.trans.x, a.trans.y + dy, a.trans.z],
            rpy_rad: rpy,
            twist: [0.0; 6],
        };
        s.human
            .path
            .extend([w(22.0, 0.0), w(22.3, 0.2), w(40.0, 0.2)]);
        s.duration_s = 30.0;
    });
    let opts = RunOptions {
        controller_config: controller,
        ..RunOptions::moca(root())
    };
    let mut hold: Option<u64> = None;
    let (mut sum, mut n, mut peak) = (0.0, 0, 0.0f64);
    let run = run_with("tasks/co_carry_recover.ron", s, &opts, 26.0, |_, t| {
        if let Some(Event::ConjoinedEnded(r)) = t.verdict.event {
            assert_eq!(r, EndReason::ForceExceeded);
            hold.get_or_insert(t.now_ns);
        }
        if let Some(h) = hold
            && t.now_ns > h + 500_000_000
            && t.now_ns < h + 3_000_000_000
        {
            let f = t.human_force_world;
            let norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            sum += norm;
            n += 1;
            peak = peak.max(norm);
        }
    });
    assert!(hold.is_some(), "{}", run.summary().text());
    (sum / n as f64, peak, run.summary().clamp_held)
}

#[test]
fn the_hold_after_an_over_force_is_compliant() {
    let (mean, peak, held) = hold_after_a_jerk(root().join("robots/moca/controller.ron"));
    // The ablation: the same hold with the autonomous preset's 800 N/m (what the hold used).
    let text = std::fs::read_to_string(root().join("robots/moca/controller.ron")).unwrap();
    let stiff = text.replace(
        "            stiffness_n_per_m: (100.0, 100.0, 300.0),\n            stiffness_nm_per_rad: (5.0, 5.0, 5.0),",
        "            stiffness_n_per_m: (800.0, 800.0, 800.0),\n            stiffness_nm_per_rad: (40.0, 40.0, 40.0),",
    );
    assert_ne!(stiff, text, "the hold preset's stiffness was not found");
    let dir = std::env::temp_dir().join(format!("mocaman-stiff-hold-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("controller.ron");
    std::fs::write(&path, stiff).unwrap();
    let (mean_stiff, peak_stiff, held_stiff) = hold_after_a_jerk(path);
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "worker's force in the hold: compliant {mean:.1} N (peak {peak:.1}, clamp held {held}), at 800 N/m {mean_stiff:.1} N (peak {peak_stiff:.1}, clamp held {held_stiff})"
    );
    // Compliant: the worker stays clamped, well below the clamp's capacity; stiff: the hold pulls
    // until the magnets let go.
    assert!(
        held && peak < 20.0,
        "compliant hold: peak {peak} N, held {held}"
    );
    assert!(
        !held_stiff && peak_stiff > 36.54,
        "stiff hold: peak {peak_stiff} N"
    );
}

#[test]
fn a_held_gesture_is_one_event_and_one_gesture_ends_one_phase() {
    // Two phases in a row that each wait for a wave: one wave (held 1 s, ten samples of the
    // armband's stream) ends the first only; the second waits for the next wave.
    let task = root().join("tests/fixtures/tasks/two_waves.ron");
    let s = |waves: &[f64]| {
        co_carry(|s| {
            s.gestures
                .retain(|g| g.gesture != "wave_out" && g.t_s < 20.0);
            for t in waves {
                s.gestures.push(GestureAt {
                    t_s: *t,
                    gesture: "wave_out".into(),
                    hold_s: 1.0,
                });
            }
            s.gestures.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        })
    };
    let phases = |waves: &[f64]| {
        let mut run = SimRun::new(&task, s(waves), &RunOptions::moca(root())).unwrap();
        let mut events = 0;
        while !run.done() && run.world.now_ns() < 30_000_000_000 {
            let t = run.step();
            events += usize::from(t.gesture == Some(mocaman_human::Gesture::WaveOut));
        }
        (run.summary(), events)
    };
    let (one, events) = phases(&[15.5]);
    assert_eq!(events, 1, "a wave held for 1 s is one event");
    let names: Vec<_> = one.phases.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        ["call", "approach", "clamp", "first", "second"],
        "{}",
        one.text()
    );
    assert_eq!(one.phases[4].outcome, "RUNNING", "{}", one.text());
    let (two, events) = phases(&[15.5, 18.0]);
    assert_eq!(events, 2);
    assert_eq!(two.phases[4].outcome, "SUCCESS", "{}", two.text());
    assert!(
        (two.phases[4].duration_s - 2.5).abs() < 0.2,
        "{}",
        two.text()
    );
}
