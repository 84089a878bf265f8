//! The ROS 2 link against a peer playing the robot (tests/ros2/robot_peer.py, PyPI `cyclonedds`):
//! for `--seconds` it polls every input topic and publishes every output topic at 100 Hz, then
//! prints the counters and checks them against what the peer sends: good messages on every input
//! accepted, each kind of malformed message rejected with its reason, and a writer whose QoS the
//! configuration does not accept reported as a QoS mismatch. Exit status 1 when a
//! check fails. Run inside a private network namespace (scripts/test.sh, stage `ros2`).

use mocaman_ros2::{Reject, Ros2Config, backend::wall_ns, link::Link};
use std::time::{Duration, Instant};

fn main() {
    let seconds: f64 = std::env::args()
        .skip_while(|a| a != "--seconds")
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(6.0);
    let cfg = match std::env::args().skip_while(|a| a != "--config").nth(1) {
        Some(p) => match Ros2Config::load(std::path::Path::new(&p)) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(2);
            }
        },
        None => Ros2Config::default(),
    };
    let domain = match cfg.domain(std::env::var("ROS_DOMAIN_ID").ok().as_deref()) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let mut link = match Link::new(&cfg, domain) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let mut qos = link.discovery();
    let mut mismatches = Vec::new();
    let t0 = Instant::now();
    let mut k = 0u32;
    let mut gestures = Vec::new();
    let mut tick = 0u32;
    while t0.elapsed() < Duration::from_secs_f64(seconds) {
        // Poll at 1 kHz (the control rate: the joint-state watchdog is 5 ms), publish at 100 Hz.
        tick += 1;
        link.poll(wall_ns);
        gestures.extend(link.latest.gestures.iter().copied());
        std::thread::sleep(Duration::from_millis(1));
        if tick.is_multiple_of(100) {
            mismatches.extend(qos.poll());
        }
        if !tick.is_multiple_of(10) {
            continue;
        }
        k += 1;
        let v = f64::from(k) * 1e-3;
        let sent = [
            link.publish_torque(&[v, -v, v, -v, v, -v, v]),
            link.publish_twist(0.1, 0.0, 0.05),
            link.publish_hand(0.5),
            link.publish_status(&format!("mode=Autonomous node=link_check tick={k}")),
        ];
        for s in sent {
            if let Err(e) = s {
                eprintln!("{e}");
            }
        }
    }
    let c = &link.counters;
    for (role, t) in &c.topics {
        println!(
            "{role}: accepted {}, rejected {:?}, lost {}",
            t.accepted, t.rejected, t.lost
        );
    }
    let accepted = |r: &str| c.topics.get(r).map_or(0, |t| t.accepted);
    let mut failed = Vec::new();
    for r in ["joint_states", "odometry", "wrench", "human_pose"] {
        if accepted(r) < 50 {
            failed.push(format!("{r}: only {} accepted", accepted(r)));
        }
    }
    if accepted("clamp_switch") < 1 || accepted("gestures") < 1 {
        failed.push("no clamp switch or gesture accepted".into());
    }
    if !gestures.contains(&mocaman_human::Gesture::Fist) {
        failed.push(format!(
            "gestures seen {gestures:?}: no fist (sent as driver code?)"
        ));
    }
    for (r, why) in [
        ("joint_states", Reject::WrongLength),
        ("joint_states", Reject::UnknownJoint),
        ("joint_states", Reject::NonFinite),
        ("joint_states", Reject::OutOfOrder),
        ("joint_states", Reject::Stale),
        ("wrench", Reject::NonFinite),
        ("gestures", Reject::UnknownGesture),
        ("human_pose", Reject::NotUnitQuaternion),
        ("odometry", Reject::FromTheFuture),
    ] {
        if c.rejected(r, why) < 1 {
            failed.push(format!("{r}: no message rejected as {why:?}"));
        }
    }
    mismatches.extend(qos.poll());
    for (role, m) in &mismatches {
        println!("QoS mismatch ({role}): {m}");
    }
    // The peer's second clamp-switch writer is best effort; the configuration wants reliable.
    if !mismatches.iter().any(|(r, _)| *r == "clamp_switch") {
        failed
            .push("the best-effort clamp-switch writer was not reported as a QoS mismatch".into());
    }
    if mismatches.iter().any(|(r, _)| *r != "clamp_switch") {
        failed.push(format!("QoS mismatches on other topics: {mismatches:?}"));
    }
    for c in &link.conflicts {
        println!("two writers: {c}");
    }
    if !link.conflicts.is_empty() {
        failed.push("an input topic had two writers".into());
    }
    let l = &link.latest;
    if l.arm.is_none_or(|a| a.q.iter().any(|q| !q.is_finite())) {
        failed.push("no good arm sample kept".into());
    }
    if failed.is_empty() {
        println!(
            "ros2 link: every input accepted, every malformed message rejected with its reason"
        );
    } else {
        for f in &failed {
            eprintln!("FAILED: {f}");
        }
        std::process::exit(1);
    }
}
