//! The ROS 2 link against a misbehaving driver (tests/ros2/fastdds/peer.cpp `load`: joint states
//! at 10 kHz, a JointState with 10^5 joints and a wrench with a 1 MB frame id every 100 ms). For
//! `--seconds` it polls at 1 kHz as the control loop does, then checks what holds whatever the
//! timing: every joint state the writer sent between the first and the last one taken is
//! accounted for (accepted, rejected or lost: sequence gaps); the oversized messages were refused
//! as `Oversized`; the excess superseded, and what was checked fresh (the poll keeps up); the
//! staging buffers never grew; the peak memory grew by less than 200 MB. The control cycle's
//! budget is checked by counting its work, not by timing it: no poll took more messages than
//! [`Link::take_bound`] (16 depths a topic) nor checked more stamps than [`Link::check_bound`]
//! (the depths), and no poll allocated more than [`ALLOCATIONS_PER_POLL`] times on the control
//! thread (a 10^5-joint JointState decoded in full would take 10^5). Prints the poll time
//! (information, not a check). Exit status 1 when a check fails. Run inside a private network
//! namespace.

use mocaman_ros2::{Reject, Ros2Config, backend::wall_ns, link::Link};
use mocaman_testkit::{CountingAllocator, allocations_during};
use std::time::{Duration, Instant};

#[global_allocator]
static A: CountingAllocator = CountingAllocator;

/// The most allocations a poll may make on the control thread: the take bound (16 depths of six
/// topics, 720 messages) at a few allocations per message (names, arrays, the sample), with
/// room; a single oversized message decoded in full would make 10^5.
const ALLOCATIONS_PER_POLL: usize = 20_000;

/// Peak resident memory (kB), from /proc/self/status.
fn peak_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        })
        .unwrap_or(0)
}

fn main() {
    let seconds: f64 = std::env::args()
        .skip_while(|a| a != "--seconds")
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5.0);
    let cfg = Ros2Config::default();
    let mut link = match Link::new(&cfg, 0) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let staging0 = link.staging_capacity();
    let peak0 = peak_kb();
    let mut worst_take = 0usize;
    let mut worst_check = 0usize;
    let mut worst_allocations = 0usize;
    let mut poll_us: Vec<u32> = Vec::with_capacity(20_000);
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs_f64(seconds) {
        let start = Instant::now();
        let allocations = allocations_during(|| {
            link.poll(wall_ns);
        });
        poll_us.push(start.elapsed().as_micros().min(u128::from(u32::MAX)) as u32);
        worst_take = worst_take.max(link.taken_last_poll());
        worst_check = worst_check.max(link.checked_last_poll());
        worst_allocations = worst_allocations.max(allocations);
        std::thread::sleep(Duration::from_millis(1));
    }
    poll_us.sort_unstable();
    let q = |p: f64| {
        poll_us
            .get(((poll_us.len() as f64 - 1.0) * p) as usize)
            .copied()
    };
    let c = &link.counters;
    for (role, t) in &c.topics {
        println!(
            "{role}: accepted {}, rejected {:?}, lost {}",
            t.accepted, t.rejected, t.lost
        );
    }
    let peak = peak_kb();
    println!(
        "polls: {}, time median {:?} us, p99 {:?} us, max {:?} us; most in one poll: {worst_take} messages taken (bound {}), {worst_check} stamps checked (bound {}), {worst_allocations} allocations (bound {ALLOCATIONS_PER_POLL}); peak memory {} MB -> {} MB",
        poll_us.len(),
        q(0.5),
        q(0.99),
        poll_us.last(),
        link.take_bound(),
        link.check_bound(),
        peak0 / 1024,
        peak / 1024
    );
    let mut failed = Vec::new();
    let js = c.topics.get("joint_states").cloned().unwrap_or_default();
    let rejected = |why: Reject| js.rejected.get(&why).copied().unwrap_or(0);
    let refused_in_decoding = rejected(Reject::Oversized) + rejected(Reject::Undecodable);
    let seen_rejected: u64 = js.rejected.values().sum::<u64>() - refused_in_decoding;
    match link.sequence_span("joint_states") {
        Some((first, last)) => {
            let span = (last - first + 1) as u64;
            let accounted = js.accepted + seen_rejected + js.lost;
            println!(
                "joint states: sequence numbers {first}..={last} ({span}): {} accepted + {seen_rejected} rejected + {} lost = {accounted}",
                js.accepted, js.lost
            );
            if accounted != span {
                failed.push(format!(
                    "{accounted} joint states accounted for, {span} sent"
                ));
            }
            if rejected(Reject::Superseded) == 0 {
                failed.push("at 10 kHz against 1 kHz polls, nothing was superseded".into());
            }
            if rejected(Reject::Stale) * 10 > js.accepted {
                failed.push("the joint states taken were stale: the poll fell behind".into());
            }
        }
        None => failed.push("no joint state taken".into()),
    }
    if rejected(Reject::Oversized) == 0 {
        failed.push("no JointState with 10^5 joints refused as Oversized".into());
    }
    if c.rejected("wrench", Reject::Oversized) == 0 {
        failed.push("no wrench with a 1 MB frame id refused as Oversized".into());
    }
    let depth = cfg.topics.joint_states.qos.depth as usize;
    if worst_take > link.take_bound() {
        failed.push(format!(
            "a poll took {worst_take} messages, more than the depths allow ({})",
            link.take_bound()
        ));
    }
    if worst_check > link.check_bound() {
        failed.push(format!(
            "a poll checked {worst_check} stamps, more than the depths ({})",
            link.check_bound()
        ));
    }
    if worst_allocations > ALLOCATIONS_PER_POLL {
        failed.push(format!(
            "a poll allocated {worst_allocations} times (at most {ALLOCATIONS_PER_POLL})"
        ));
    }
    if link.staging_capacity() != staging0 {
        failed.push(format!(
            "the staging buffers grew: {} -> {}",
            staging0,
            link.staging_capacity()
        ));
    }
    if peak.saturating_sub(peak0) > 200 * 1024 {
        failed.push(format!("peak memory grew by {} MB", (peak - peak0) / 1024));
    }
    if failed.is_empty() {
        println!(
            "ros2 link under load: excess dropped and counted, oversized refused, at most {depth} joint states checked a poll, each poll's work within its counted budget, bounded memory"
        );
    } else {
        for f in &failed {
            eprintln!("FAILED: {f}");
        }
        std::process::exit(1);
    }
}
