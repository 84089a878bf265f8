//! Architecture invariant: no allocation per tick in the admittance interface, the gesture decoder
//! or the supervisor.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use mocaman_human::{AdmittanceConfig, AdmittanceInterface, GestureDecoder};
use mocaman_robot::Se3;
use mocaman_safety::{
    Priority, Request, SensorSample, SupervisorConfig, SupervisorInput, SupervisorParams,
    SupervisorState,
};
use mocaman_testkit::{CountingAllocator, allocations_during};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn per_tick_work_does_not_allocate() {
    let mut a = AdmittanceInterface::new(AdmittanceConfig::default());
    let x = Se3::identity();
    a.tare(&[0.1; 6], &x).unwrap();
    a.start(&x);
    let mut d = GestureDecoder::new();
    let p = SupervisorParams::new(&SupervisorConfig::default()).unwrap();
    let mut s = SupervisorState::new();
    let names = ["rest", "fist", "fist", "waveIn", "nonsense"];
    let n = allocations_during(|| {
        for k in 0..2000u64 {
            let now = (k + 1) * 1_000_000;
            let raw = [(k % 7) as f64, 1.0, -2.0, 0.01, 0.0, 0.02];
            let o = a.step(&raw, &x, 1e-3).unwrap();
            let w = o.wrench_sensor;
            if k % 100 == 0 {
                std::hint::black_box(d.push(names[(k / 100) as usize % names.len()], now));
            }
            let i = SupervisorInput {
                now_ns: now,
                switch_closed: k > 10,
                ft_stamp_ns: now,
                ft_raw: raw,
                wrench_sensor: [w[0], w[1], w[2], w[3], w[4], w[5]],
                joints: SensorSample {
                    stamp_ns: now,
                    finite: true,
                },
                human_pose: None,
                request: if k % 500 < 400 {
                    Request::Conjoined(Priority::Arm)
                } else {
                    Request::Hold
                },
            };
            std::hint::black_box(s.step(&p, &i));
        }
    });
    assert_eq!(n, 0, "allocations in 2000 ticks");
    assert!(
        allocations_during(|| drop(std::hint::black_box(vec![1u8; 16]))) > 0,
        "the counter counts"
    );
}
