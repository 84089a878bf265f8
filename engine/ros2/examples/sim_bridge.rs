//! The simulator's physics behind a pipe, for a peer that plays the robot over DDS
//! (tests/ros2/sim_peer.py): the same `World` as `mocaman run`, stepped in lock-step with the
//! peer. Per step it writes the sensors as one JSON line on stdout and reads the actuation as one
//! JSON line on stdin:
//!
//! - out: `{"t": ns, "q": [10], "qd": [10], "ft": [6], "ft_t": ns, "switch": bool,
//!   "wrist": [x, y, z, qw, qx, qy, qz, stamp_ns] | null, "gesture": "name" | null,
//!   "held": bool, "detached": bool}`; after the scenario's duration `{"end": true}`.
//! - in: `{"tau": [7], "twist": [3], "hand": 0..1}` (torque without gravity; body-frame twist).
//!
//! Usage: sim_bridge SCENARIO.ron

use mocaman_runtime::RunOptions;
use mocaman_runtime::read_robot;
use mocaman_sim::{Actuation, Scenario};
use mocaman_simrun::simulated_world;
use serde::Deserialize;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
struct Act {
    tau: [f64; 7],
    twist: [f64; 3],
    hand: f64,
}

fn main() {
    if let Err(e) = bridge() {
        eprintln!("sim_bridge: {e}");
        std::process::exit(2);
    }
}

fn bridge() -> Result<(), String> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: sim_bridge SCENARIO.ron")?;
    let scenario = Scenario::load(Path::new(&path)).map_err(|e| e.to_string())?;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let (cfg, model, _) = read_robot(&RunOptions::moca(&root)).map_err(|e| e.to_string())?;
    let duration_ns = (scenario.duration_s * 1e9) as u64;
    let mut world = simulated_world(scenario, &cfg, &model).map_err(|e| e.to_string())?;
    let stdin = std::io::stdin();
    let mut lines = stdin.lock().lines();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    loop {
        if world.now_ns() >= duration_ns {
            writeln!(out, "{{\"end\": true}}").map_err(|e| e.to_string())?;
            out.flush().map_err(|e| e.to_string())?;
            return Ok(());
        }
        let s = world.sensors();
        let truth = world.truth();
        let wrist = s.wrist.map(|(p, t)| {
            let q = nalgebra::UnitQuaternion::from_matrix(&p.rot);
            [
                p.trans.x, p.trans.y, p.trans.z, q.w, q.i, q.j, q.k, t as f64,
            ]
        });
        let line = serde_json::json!({
            "t": s.now_ns,
            "q": s.q,
            "qd": s.qd,
            "ft": s.ft_raw,
            "ft_t": s.ft_stamp_ns,
            "switch": s.switch_closed,
            "wrist": wrist,
            "gesture": s.gesture.map(|g| g.name()),
            "held": truth.held.is_some(),
            "detached": truth.clamp_detached,
        });
        writeln!(out, "{line}").map_err(|e| e.to_string())?;
        out.flush().map_err(|e| e.to_string())?;
        let Some(input) = lines.next() else {
            return Ok(()); // the peer is done
        };
        let input = input.map_err(|e| e.to_string())?;
        let act: Act =
            serde_json::from_str(&input).map_err(|e| format!("stdin line `{input}`: {e}"))?;
        world.step(&Actuation {
            arm_torque_nm: act.tau,
            base_twist: act.twist,
            hand_close: act.hand > 0.5,
        });
    }
}
