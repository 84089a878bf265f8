//! A misbehaving driver's oversized messages cost bounded memory: decoding a JointState with 10^5
//! joints, or a header with a 1 MB frame id, stops at the limit with a handful of allocations
//! (the standard decoding builds all 10^5 names first).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use byteorder::LittleEndian;
use mocaman_ros2::wire::{self, JointStateIn, MAX_ELEMENTS};
use mocaman_runtime::msgs::{Header, JointState, Time};
use mocaman_testkit::{CountingAllocator, allocations_during};

#[global_allocator]
static A: CountingAllocator = CountingAllocator;

fn bytes(n: usize, frame: usize) -> Vec<u8> {
    let m = JointState {
        header: Header {
            stamp: Time::from_ns(1),
            frame_id: "f".repeat(frame),
        },
        name: (0..n).map(|i| format!("joint_{i}")).collect(),
        position: vec![0.0; n],
        velocity: vec![0.0; n],
        effort: vec![0.0; n],
    };
    cdr_encoding::to_vec::<_, LittleEndian>(&m).unwrap()
}

#[test]
fn oversized_joint_states_are_refused_with_bounded_allocations() {
    let big = bytes(100_000, 8);
    let mut r = None;
    let n = allocations_during(|| {
        r = Some(cdr_encoding::from_bytes::<JointStateIn, LittleEndian>(&big).is_err());
    });
    assert_eq!(r, Some(true));
    assert!(wire::take_oversized());
    assert!(n <= 2 * MAX_ELEMENTS + 8, "{n} allocations");
    // The standard decoding of the same bytes builds every name.
    let n_std = allocations_during(|| {
        let _ = cdr_encoding::from_bytes::<JointState, LittleEndian>(&big);
    });
    assert!(n_std > 100_000, "{n_std}");

    let long_frame = bytes(7, 1 << 20);
    let n = allocations_during(|| {
        r = Some(cdr_encoding::from_bytes::<JointStateIn, LittleEndian>(&long_frame).is_err());
    });
    assert_eq!(r, Some(true));
    assert!(wire::take_oversized());
    assert!(n <= 2, "{n} allocations for a refused 1 MB frame id");
}
