//! The benchmarks' baseline for missed cycles: the control loop's own 1 kHz timer
//! (`backend::Metronome`) under the same scheduling, with no work and no DDS. Whatever it misses
//! is the machine's (a VM's stalls), not the controller's.
//! Usage: timer_baseline [--seconds S] [--fifo PRIORITY]

use mocaman_ros2::backend::{Histogram, Metronome, realtime};
use std::time::{Duration, Instant};

fn arg(name: &str) -> Option<String> {
    std::env::args().skip_while(|a| a != name).nth(1)
}

fn main() {
    let seconds: f64 = arg("--seconds")
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let fifo: Option<u8> = arg("--fifo").and_then(|s| s.parse().ok());
    let scheduling = realtime(fifo);
    let mut m = Metronome::new();
    let mut late = Histogram::default();
    let t0 = Instant::now();
    let mut ticks = 0u64;
    while t0.elapsed() < Duration::from_secs_f64(seconds) {
        late.add(m.tick().as_nanos() as u64);
        ticks += 1;
    }
    println!(
        "timer baseline ({scheduling}): {ticks} ticks in {seconds} s, {} missed; lateness median {:.0} us, p99 {:.0} us, max {:.0} us",
        m.missed,
        late.quantile_us(0.5).unwrap_or(f64::NAN),
        late.quantile_us(0.99).unwrap_or(f64::NAN),
        late.max_us
    );
}
