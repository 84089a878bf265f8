//! What each sequence of the control-step benchmark (benches/control_step.rs) exercises: its ticks
//! per solver path (closed form, active set, clarabel QP) within stated bands, so that a change of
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

/// The bands, with the counts measured on 2026-12-16 (plant with the configuration's 0.1 s base
/// lag): the bands leave room for a retuning of the controller, not for a change of regime.
fn bands(seq: &Sequence) -> Bands {
    match seq.name {
        // Measured 4000 / 0 / 0: no limit binds, every tick is the closed form.
        "no_limit" => Bands {
            closed_form: 3990..=TICKS,
            active_set: 0..=10,
            qp: 0..=10,
        },
        // The solver forced on every tick.
        "qp_no_limit" => Bands {
            closed_form: 0..=0,
            active_set: 0..=0,
            qp: TICKS..=TICKS,
        },
        // Measured 3749 / 120 / 131: the limits bind during the first tenth of the ticks.
        "active_limits" => Bands {
            closed_form: 3600..=3850,
            active_set: 60..=250,
            qp: 60..=250,
        },
        other => panic!("sequence {other}: no bands stated in tests/control_step_sequences.rs"),
    }
}

#[test]
fn each_benchmark_sequence_exercises_the_solver_paths_it_names() {
    let mut wrong = Vec::new();
    for seq in &SEQUENCES {
        let counts = sequences::run(seq, None, |c, input| c.step(input), |_, _, _, _| {})
            .unwrap_or_else(|e| panic!("sequence {}: {e}", seq.name));
        let b = bands(seq);
        let Counts {
            closed_form,
            active_set,
            qp,
            fallback,
        } = counts;
        if !(b.closed_form.contains(&closed_form)
            && b.active_set.contains(&active_set)
            && b.qp.contains(&qp)
            && fallback == 0)
        {
            wrong.push(format!(
                "sequence {}: {closed_form} closed form, {active_set} active set, {qp} QP, \
                 {fallback} fallback ticks; expected closed form in {:?}, active set in {:?}, \
                 QP in {:?}, no fallback",
                seq.name, b.closed_form, b.active_set, b.qp
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
