//! The benchmarks' baseline: the same ROS 2 link as `mocaman run --backend ros2`, but each joint
//! state answered at once with a zero torque command: no supervisor, controller, tree or threads.
//! tests/ros2/rate_peer.py `--pingpong` against it measures the two DDS hops alone.
//! Usage: echo [--seconds S] (default 60)

use mocaman_ros2::{Ros2Config, link::Link};
use std::time::{Duration, Instant};

fn main() {
    let seconds: f64 = std::env::args()
        .skip_while(|a| a != "--seconds")
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let cfg = Ros2Config::default();
    let run = || -> Result<u64, String> {
        let mut link = Link::new(&cfg, 0).map_err(|e| e.to_string())?;
        let mut poll = mio::Poll::new().map_err(|e| e.to_string())?;
        link.register_joint_states(poll.registry(), mio::Token(0))
            .map_err(|e| e.to_string())?;
        let mut events = mio::Events::with_capacity(8);
        let t0 = Instant::now();
        let mut answered = 0u64;
        while t0.elapsed() < Duration::from_secs_f64(seconds) {
            let _ = poll.poll(&mut events, Some(Duration::from_millis(5)));
            if link.poll_on_joint_states().is_some() && link.latest.new_arm {
                link.publish_torque(&[0.0; 7]).map_err(|e| e.to_string())?;
                answered += 1;
            }
        }
        Ok(answered)
    };
    match run() {
        Ok(n) => println!("echo: answered {n} joint states"),
        Err(e) => {
            eprintln!("echo: {e}");
            std::process::exit(2);
        }
    }
}
