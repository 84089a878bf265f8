//! What each sequence of the control-step benchmark (benches/control_step.rs) exercises: its ticks
//! per solver path (closed form, active set, extended active set, clarabel QP) within stated bands, so that a change of
//! the controller's behaviour, or of the benchmark's plant, cannot hide behind a benchmark that
//! silently measures another case than the one it names. BENCHMARKS.md ("Control step") times
//! these sequences.

#[path = "../benches/control_step/sequences.rs"]
mod sequences;

use sequences::{Counts, SEQUENCES, Sequence, TICKS};
use std::ops::RangeInclusive;

/// The expected ticks per solver path of a sequence (of [`TICKS`]).
struct Bands {
    closed_form: RangeInclusive<usize>,
    active_set: RangeInclusive<usize>,
    extended: RangeInclusive<usize>,
    qp: RangeInclusive<usize>,
}

/// The bands, with the counts measured on 2026-12-16 and 2026-12-25 (plant with the configuration's 0.1 s base
/// lag): the bands leave room for a retuning of the controller, not for a change of regime.
fn bands(seq: &Sequence) -> Bands {
    match seq.name {
        // Measured 4000 / 0 / 0 / 0: no limit binds, every tick is the closed form.
        "no_limit" => Bands {
            closed_form: 3990..=TICKS,
            active_set: 0..=10,
            extended: 0..=10,
            qp: 0..=10,
        },
        // The solver forced on every tick.
        "qp_no_limit" => Bands {
            closed_form: 0..=0,
            active_set: 0..=0,
            extended: 0..=0,
            qp: TICKS..=TICKS,
        },
        // Measured 3749 / 120 / 131 / 0 (2026-12-25): the limits bind during the first tenth of
        // the ticks (131 clarabel ticks before the extended path, 29 before its slack state and
        // its counted give-ups).
        "active_limits" => Bands {
            closed_form: 3600..=3850,
            active_set: 60..=250,
            extended: band(131),
            qp: band(0),
        },
        other => match STRESS.iter().find(|(name, ..)| *name == other) {
            Some(&(_, cf, a, e, q)) => Bands {
                closed_form: band(cf),
                active_set: band(a),
                extended: band(e),
                qp: band(q),
            },
            None => panic!("sequence {other}: no bands stated in tests/control_step_sequences.rs"),
        },
    }
}

/// The stress sequences' measured ticks per path (closed form, active set, extended, clarabel),
/// 2026-12-25 (on 2026-12-16, before the EE cone's slack state: 1083, 620, 241, 1 and 1468
/// clarabel ticks; before the base cones' corner, `cone_set/corner.rs`: 297 and 46 on the brisk
/// carry and all at once; before the warm start from clarabel's answer: 12 and 17; before the
/// row-relative independence test of `make_room`: 9 on the brisk carry). The goal is no clarabel
/// tick; these pin where the extended path stands today.
const STRESS: [(&str, usize, usize, usize, usize); 5] = [
    ("stress_brisk_carry", 2163, 180, 1657, 0),
    ("stress_ee_cap", 2480, 900, 620, 0),
    ("stress_joint_limit", 3213, 341, 445, 1),
    ("stress_push", 3741, 108, 151, 0),
    ("stress_all_at_once", 1390, 970, 1636, 4),
];

/// A band of +-10 % (at least +-20 ticks) around a measured count.
fn band(measured: usize) -> RangeInclusive<usize> {
    let w = (measured / 10).max(20);
    measured.saturating_sub(w)..=(measured + w).min(TICKS)
}

#[test]
fn each_benchmark_sequence_exercises_the_solver_paths_it_names() {
    let mut wrong = Vec::new();
    let mut stress_qp = 0;
    for seq in &SEQUENCES {
        let counts = sequences::run(seq, None, |c, input| c.step(input), |_, _, _, _| {})
            .unwrap_or_else(|e| panic!("sequence {}: {e}", seq.name));
        let b = bands(seq);
        let Counts {
            closed_form,
            active_set,
            extended,
            qp,
            fallback,
        } = counts;
        println!(
            "{}: {closed_form} closed form, {active_set} active set, {extended} extended, {qp} clarabel",
            seq.name
        );
        if seq.name.starts_with("stress_") {
            stress_qp += qp;
        }
        if !(b.closed_form.contains(&closed_form)
            && b.active_set.contains(&active_set)
            && b.extended.contains(&extended)
            && b.qp.contains(&qp)
            && fallback == 0)
        {
            wrong.push(format!(
                "sequence {}: {closed_form} closed form, {active_set} active set, {extended} extended, \
                 {qp} QP, {fallback} fallback ticks; expected closed form in {:?}, active set in {:?}, \
                 extended in {:?}, QP in {:?}, no fallback",
                seq.name, b.closed_form, b.active_set, b.extended, b.qp
            ));
        }
    }
    // The stress sequences' clarabel ticks together, tighter than the bands of each (measured
    // 5; 14 without the row-relative independence test of `make_room`, 30 without the warm start
    // from clarabel's answer, 344 without the base cones' corner).
    if stress_qp > STRESS_QP_MAX {
        wrong.push(format!(
            "the stress sequences reach clarabel on {stress_qp} ticks (at most {STRESS_QP_MAX})"
        ));
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The most clarabel ticks over all the stress sequences (the goal is none).
const STRESS_QP_MAX: usize = 10;

/// The shipped tasks' simulated runs (co_carry, co_drill), replayed through a fresh controller:
/// the replay commands what the run commanded on every tick, and no tick reaches clarabel or the
/// fallback (measured: every tick closed form).
#[test]
fn the_shipped_tasks_never_reach_clarabel() {
    for task in sequences::RECORDED_TASKS {
        let ticks = sequences::recorded(task).unwrap_or_else(|e| panic!("{task}: {e}"));
        let mut c = sequences::controller().unwrap_or_else(|e| panic!("{task}: {e}"));
        let mut counts = Counts::default();
        let mut differ = 0;
        for (input, recorded) in &ticks {
            let cmd = c.step(input);
            counts.add(&cmd.status);
            differ += usize::from(cmd != *recorded);
        }
        println!("{task}: {} ticks, {counts:?}", ticks.len());
        assert!(
            ticks.len() > 30_000,
            "{task}: {} ticks recorded",
            ticks.len()
        );
        assert_eq!(
            differ, 0,
            "{task}: the replay differs from the run on {differ} ticks"
        );
        assert_eq!((counts.qp, counts.fallback), (0, 0), "{task}: {counts:?}");
    }
}
