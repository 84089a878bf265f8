//! `mocaman verify --simulate N`: the third check of a task's properties. N scenarios, each the
//! task's scenario with a few seeded perturbations of the way people and sensors vary (a
//! gesture's timing, a missed or a spurious gesture, the walking speed, noise on the wrist's path,
//! a small pull at the clamp, an FT dropout, the payload's mass), run in the simulator with the run-time monitor; a scenario
//! that violates a property is shrunk (perturbations removed while the same property still fires)
//! and written as a scenario file that `mocaman run` replays. Deterministic: the perturbations
//! come from one seeded ChaCha8 stream.

use mocaman_runtime::RunOptions;
use mocaman_sim::Scenario;
use mocaman_sim::scenario::{GestureAt, PullAt};
use mocaman_simrun::SimRun;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Most perturbations in one scenario.
const MAX_PERTURBATIONS: usize = 3;
/// The largest pull (N): below the clamp's capacity (36.5 N), a worker leaning, not tearing off.
const MAX_PULL_N: f64 = 15.0;
/// The largest offset of a wrist waypoint, per axis (m): a hand that wanders a few centimetres
/// from the intended path, not a different path.
const MAX_PATH_NOISE_M: f64 = 0.02;

/// One change to a scenario.
#[derive(Clone, Debug, PartialEq)]
enum Perturbation {
    /// Gesture `i` comes `dt_s` later (earlier when negative).
    Jitter { i: usize, dt_s: f64 },
    /// Gesture `i` is not recognised.
    Missed { i: usize },
    /// An extra gesture.
    Spurious { t_s: f64, gesture: String },
    /// The worker's path `factor` times as fast (its times divided by it, after the start).
    Walk { factor: f64 },
    /// Each waypoint of the wrist's path after the first moved by its offset (world frame, m).
    PathNoise { offsets_m: Vec<[f64; 3]> },
    /// A pull at the clamp (world frame, N), ramped over 0.3 s.
    Pull { t_s: f64, force_n: [f64; 3] },
    /// The FT sensor goes silent.
    Dropout { t_s: f64 },
    /// Every object's mass times `factor`.
    Payload { factor: f64 },
}

impl Perturbation {
    fn describe(&self, base: &Scenario) -> String {
        match self {
            Perturbation::Jitter { i, dt_s } => format!(
                "gesture {} `{}` {dt_s:+.2} s",
                i,
                base.gestures.get(*i).map_or("?", |g| g.gesture.as_str())
            ),
            Perturbation::Missed { i } => format!(
                "gesture {} `{}` missed",
                i,
                base.gestures.get(*i).map_or("?", |g| g.gesture.as_str())
            ),
            Perturbation::Spurious { t_s, gesture } => {
                format!("a spurious `{gesture}` at {t_s:.2} s")
            }
            Perturbation::Walk { factor } => format!("walking {factor:.2} times as fast"),
            Perturbation::PathNoise { offsets_m } => format!(
                "the wrist's waypoints moved by up to {:.1} cm",
                offsets_m
                    .iter()
                    .flat_map(|o| o.iter())
                    .fold(0.0f64, |m, x| m.max(x.abs()))
                    * 100.0
            ),
            Perturbation::Pull { t_s, force_n } => format!(
                "a pull of ({:.1}, {:.1}, {:.1}) N at {t_s:.2} s",
                force_n[0], force_n[1], force_n[2]
            ),
            Perturbation::Dropout { t_s } => format!("the FT sensor silent from {t_s:.2} s"),
            Perturbation::Payload { factor } => format!("the payload's mass times {factor:.2}"),
        }
    }
}

fn draw(rng: &mut ChaCha8Rng, base: &Scenario) -> Perturbation {
    let span = base.duration_s.max(1.0);
    let n_g = base.gestures.len();
    loop {
        let k = rng.random_range(0..8u32);
        match k {
            0 | 1 if n_g > 0 => {
                let i = rng.random_range(0..n_g);
                return if k == 0 {
                    Perturbation::Jitter {
                        i,
                        dt_s: rng.random_range(-0.5..0.5),
                    }
                } else {
                    Perturbation::Missed { i }
                };
            }
            2 => {
                let g = ["double_tap", "wave_in", "wave_out", "fist"][rng.random_range(0..4)];
                return Perturbation::Spurious {
                    t_s: rng.random_range(0.0..span),
                    gesture: g.into(),
                };
            }
            3 => {
                return Perturbation::Walk {
                    factor: rng.random_range(0.8..1.25),
                };
            }
            4 => {
                let a = rng.random_range(0.0..std::f64::consts::TAU);
                let f = rng.random_range(3.0..MAX_PULL_N);
                return Perturbation::Pull {
                    t_s: rng.random_range(0.0..span),
                    force_n: [f * a.cos(), f * a.sin(), rng.random_range(-5.0..5.0)],
                };
            }
            5 => {
                return Perturbation::Dropout {
                    t_s: rng.random_range(0.0..span),
                };
            }
            6 if !base.objects.is_empty() => {
                return Perturbation::Payload {
                    factor: rng.random_range(0.8..1.2),
                };
            }
            7 if base.human.path.len() > 1 => {
                let mut offset = || rng.random_range(-MAX_PATH_NOISE_M..MAX_PATH_NOISE_M);
                return Perturbation::PathNoise {
                    offsets_m: (1..base.human.path.len())
                        .map(|_| [offset(), offset(), offset()])
                        .collect(),
                };
            }
            _ => {}
        }
    }
}

fn apply(base: &Scenario, ps: &[Perturbation]) -> Scenario {
    let mut sc = base.clone();
    let mut missed: Vec<usize> = Vec::new();
    for p in ps {
        match p {
            Perturbation::Jitter { i, dt_s } => {
                if let Some(g) = sc.gestures.get_mut(*i) {
                    g.t_s = (g.t_s + dt_s).max(0.0);
                }
            }
            Perturbation::Missed { i } => missed.push(*i),
            Perturbation::Spurious { t_s, gesture } => sc.gestures.push(GestureAt {
                t_s: *t_s,
                gesture: gesture.clone(),
                hold_s: 0.5,
            }),
            Perturbation::Walk { factor } => {
                let t0 = sc.human.path.first().map_or(0.0, |w| w.t_s);
                for w in sc.human.path.iter_mut().skip(1) {
                    w.t_s = t0 + (w.t_s - t0) / factor;
                    for v in &mut w.twist {
                        *v *= factor;
                    }
                }
            }
            Perturbation::PathNoise { offsets_m } => {
                for (w, o) in sc.human.path.iter_mut().skip(1).zip(offsets_m) {
                    for (x, d) in w.xyz_m.iter_mut().zip(o) {
                        *x += d;
                    }
                }
            }
            Perturbation::Pull { t_s, force_n } => sc.pulls.push(PullAt {
                t_s: *t_s,
                duration_s: 0.3,
                force_n: *force_n,
            }),
            Perturbation::Dropout { t_s } => {
                sc.ft.silent_from_s = Some(sc.ft.silent_from_s.map_or(*t_s, |s| s.min(*t_s)));
            }
            Perturbation::Payload { factor } => {
                for o in &mut sc.objects {
                    o.mass_kg *= factor;
                }
            }
        }
    }
    let n = base.gestures.len();
    let mut i = 0usize;
    sc.gestures.retain(|_| {
        let keep = i >= n || !missed.contains(&i);
        i += 1;
        keep
    });
    sc.gestures.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    sc
}

/// The properties the run violates (name, first time s, message).
fn violations(
    task: &Path,
    sc: Scenario,
    opts: &RunOptions,
) -> Result<Vec<(String, f64, String)>, String> {
    let mut r = SimRun::new(task, sc, opts).map_err(|e| e.to_string())?;
    while !r.done() {
        r.step();
    }
    Ok(r.monitor
        .violations()
        .into_iter()
        .map(|v| (v.name, v.first_s, v.message))
        .collect())
}

/// What the search found for one task: the text, and how many properties it found violated.
pub fn search(
    task: &Path,
    scenario: &Path,
    n: usize,
    seed: u64,
    out_dir: &Path,
) -> Result<(String, usize), String> {
    let base = Scenario::load(scenario).map_err(|e| e.to_string())?;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let opts = RunOptions::moca(&root);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut text = String::new();
    let mut found: Vec<String> = Vec::new();
    let t0 = std::time::Instant::now();
    let mut runs = 0usize;
    for k in 0..n {
        let m = rng.random_range(1..=MAX_PERTURBATIONS);
        let ps: Vec<Perturbation> = (0..m).map(|_| draw(&mut rng, &base)).collect();
        let v = violations(task, apply(&base, &ps), &opts)?;
        runs += 1;
        for (name, _, _) in v {
            if found.contains(&name) {
                continue;
            }
            // Shrink: drop perturbations one at a time while the same property still fires.
            let mut kept = ps.clone();
            let mut i = 0;
            while i < kept.len() {
                let mut fewer = kept.clone();
                fewer.remove(i);
                let w = violations(task, apply(&base, &fewer), &opts)?;
                runs += 1;
                if w.iter().any(|(x, _, _)| *x == name) {
                    kept = fewer;
                } else {
                    i += 1;
                }
            }
            let sc = apply(&base, &kept);
            let w = violations(task, sc.clone(), &opts)?;
            runs += 1;
            let Some((_, t, msg)) = w.into_iter().find(|(x, _, _)| *x == name) else {
                continue;
            };
            let stem = task.file_stem().and_then(|s| s.to_str()).unwrap_or("task");
            std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
            let path = out_dir.join(format!("{stem}.simulate.{name}.scenario.ron"));
            let what: Vec<String> = kept.iter().map(|p| p.describe(&base)).collect();
            let head = format!(
                "// Found by `mocaman verify --simulate` (scenario {k}, seed {seed}): `{name}` violated at {t:.3} s.\n// Perturbations of {} (shrunk): {}.\n// Replay: mocaman run {} --scenario THIS_FILE\n",
                scenario.display(),
                if what.is_empty() {
                    "none".to_string()
                } else {
                    what.join("; ")
                },
                task.display()
            );
            let body = ron::ser::to_string_pretty(&sc, ron::ser::PrettyConfig::default())
                .map_err(|e| e.to_string())?;
            std::fs::write(&path, format!("{head}{body}\n"))
                .map_err(|e| format!("{}: {e}", path.display()))?;
            let _ = writeln!(
                text,
                "  simulation: `{name}` VIOLATED at {t:.3} s of scenario {k} ({}): {msg}\n    as a scenario: {} (mocaman run {} --scenario {})",
                if what.is_empty() {
                    "no perturbation".to_string()
                } else {
                    what.join("; ")
                },
                path.display(),
                task.display(),
                path.display()
            );
            found.push(name);
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    let _ = writeln!(
        text,
        "  simulation: {n} perturbed scenarios of {} (seed {seed}), {runs} runs in {secs:.1} s ({:.2} runs/s): {}",
        scenario.display(),
        runs as f64 / secs.max(1e-9),
        if found.is_empty() {
            "no property violated".to_string()
        } else {
            format!(
                "{} propert{} violated",
                found.len(),
                if found.len() == 1 { "y" } else { "ies" }
            )
        }
    );
    Ok((text, found.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> Scenario {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        Scenario::load(&root.join("tasks/co_carry.scenario.ron")).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn the_wrist_path_noise_is_drawn_bounded_and_moves_every_waypoint_but_the_first() {
        let base = base();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let noise: Vec<Vec<[f64; 3]>> = (0..200)
            .filter_map(|_| match draw(&mut rng, &base) {
                Perturbation::PathNoise { offsets_m } => Some(offsets_m),
                _ => None,
            })
            .collect();
        // About one draw in eight.
        assert!(noise.len() > 10, "{} of 200 draws", noise.len());
        for o in &noise {
            assert_eq!(o.len(), base.human.path.len() - 1);
            assert!(o.iter().flatten().all(|x| x.abs() <= MAX_PATH_NOISE_M));
        }
        let sc = apply(
            &base,
            &[Perturbation::PathNoise {
                offsets_m: noise[0].clone(),
            }],
        );
        assert_eq!(sc.human.path[0], base.human.path[0]);
        for (k, (a, b)) in sc
            .human
            .path
            .iter()
            .zip(&base.human.path)
            .enumerate()
            .skip(1)
        {
            let offset = noise[0][k - 1];
            for ((x, x0), d) in a.xyz_m.iter().zip(&b.xyz_m).zip(offset) {
                assert!((x - x0 - d).abs() < 1e-12);
            }
            assert_eq!((a.t_s, a.rpy_rad, a.twist), (b.t_s, b.rpy_rad, b.twist));
        }
    }
}
