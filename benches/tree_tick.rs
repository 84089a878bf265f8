//! Benchmark: one tick of a shipped task tree with the real behaviours, over a whole run.
//!
//! `co_carry.ron` (and the other shipped tasks) runs in the ideal world of
//! `mocaman_behaviours::ideal` with the worker's script of tests/tree_runtime.rs; every tree tick
//! (100 Hz, about 2000 per run) is timed alone. Output: one JSON line per task with the tick count,
//! median, p99 and max (ns). Run: `cargo bench --bench tree_tick`.
//!
//! `cargo bench --bench tree_tick -- --scripted FILE TICKS` instead times TICKS ticks of a tree of
//! scripted leaves (the side-by-side comparison with py_trees, benches/pytrees/compare_tick.py).

use mocaman_behaviours::Registry;
use mocaman_behaviours::ideal::{IdealWorld, MS};
use std::time::Instant;

fn scripted(file: &str, ticks: usize) {
    let spec = match mocaman_tree::load_file(std::path::Path::new(file), &Registry) {
        Ok(s) => s,
        Err(d) => {
            eprintln!("{}", d[0]);
            std::process::exit(1);
        }
    };
    let Ok(mut leaves) = mocaman_behaviours::build(&spec) else {
        std::process::exit(1)
    };
    let mut state = mocaman_tree::TreeState::new(&spec);
    let mut bb = spec.blackboard();
    let at = mocaman_robot::Se3::identity();
    let mut cx = mocaman_behaviours::Ctx {
        snapshot: mocaman_behaviours::Snapshot::at_rest(at, 300.0),
        goal: mocaman_behaviours::TaskGoal::initial(at),
    };
    let mut times: Vec<f64> = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let mut d = mocaman_behaviours::Driver::new(&mut leaves, &mut cx);
        let t0 = Instant::now();
        state.tick(&spec, &mut bb, &mut d, k as u64 * 10 * MS, &mut ());
        times.push(t0.elapsed().as_nanos() as f64);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{{\"scripted\": \"{file}\", \"ticks\": {ticks}, \"median_ns\": {:.0}, \"p99_ns\": {:.0}}}",
        times[ticks / 2],
        times[(ticks - 1) * 99 / 100]
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--scripted") {
        let file = args.get(i + 1).cloned().unwrap_or_default();
        let ticks = args
            .get(i + 2)
            .and_then(|t| t.parse().ok())
            .unwrap_or(20_000);
        scripted(&file, ticks);
        return;
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let script = mocaman_behaviours::ideal::co_carry_worker();
    for task in ["co_carry.ron", "co_carry_recover.ron"] {
        let spec = match mocaman_tree::load_file(&root.join("tasks").join(task), &Registry) {
            Ok(s) => s,
            Err(d) => {
                eprintln!("{}", d[0]);
                std::process::exit(1);
            }
        };
        let mut all: Vec<f64> = Vec::new();
        // Repeat the run to collect enough ticks; the first run warms the caches.
        for rep in 0..6 {
            let Ok(mut w) = IdealWorld::new(spec.clone()) else {
                std::process::exit(1)
            };
            let mut times: Vec<f64> = Vec::with_capacity(4096);
            let status = w.run(&script, 60.0, &mut |tick| {
                let t0 = Instant::now();
                tick();
                times.push(t0.elapsed().as_nanos() as f64);
            });
            if status != mocaman_tree::Status::Success {
                eprintln!("{task}: the run did not succeed: {status:?}");
                std::process::exit(1);
            }
            if rep > 0 {
                all.extend(times);
            }
        }
        all.sort_by(f64::total_cmp);
        let q = |p: f64| all[((all.len() - 1) as f64 * p).round() as usize];
        println!(
            "{{\"task\": \"{task}\", \"ticks\": {}, \"median_ns\": {:.0}, \"p99_ns\": {:.0}, \"max_ns\": {:.0}}}",
            all.len(),
            q(0.5),
            q(0.99),
            all[all.len() - 1]
        );
    }
}
