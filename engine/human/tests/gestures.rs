//! Gesture events: edges, not samples.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use mocaman_human::{Gesture, GestureDecoder};

const MS: u64 = 1_000_000;

#[test]
fn a_held_gesture_is_one_event_and_rest_separates_repeats() {
    let mut d = GestureDecoder::new();
    let stream = [
        "rest",
        "fist",
        "fist",
        "fist",
        "rest",
        "fist",
        "doubleTap",
        "double_tap",
        "waveIn",
        "waveOut",
    ];
    let events: Vec<Gesture> = stream
        .iter()
        .enumerate()
        .filter_map(|(k, n)| d.push(n, k as u64 * 100 * MS).map(|e| e.gesture))
        .collect();
    assert_eq!(
        events,
        [
            Gesture::Rest,
            Gesture::Fist,
            Gesture::Rest,
            Gesture::Fist,
            Gesture::DoubleTap,
            Gesture::WaveIn,
            Gesture::WaveOut
        ]
    );
}

#[test]
fn unknown_names_and_old_samples_are_ignored_and_counted() {
    let mut d = GestureDecoder::new();
    assert!(d.push("thumbs_up", 0).is_none());
    assert!(d.push("FIST", MS).is_none(), "names are case-sensitive");
    assert_eq!(d.unknown_count(), 2);
    assert!(d.push("fist", 10 * MS).is_some());
    assert!(
        d.push("wave_in", 5 * MS).is_none(),
        "older than the last accepted sample"
    );
    assert_eq!(d.out_of_order_count(), 1);
    assert_eq!(d.current(), Some(Gesture::Fist));
    let e = d.push("wave_in", 11 * MS).unwrap();
    assert_eq!((e.gesture, e.stamp_ns), (Gesture::WaveIn, 11 * MS));
}

#[test]
fn names_round_trip() {
    for g in Gesture::ALL {
        assert_eq!(Gesture::parse(g.name()), Some(g));
        assert_eq!(g.to_string(), g.name());
    }
}
