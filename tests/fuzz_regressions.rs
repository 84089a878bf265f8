//! Every input the fuzzers (fuzz/, `bash scripts/fuzz.sh`) found to crash a reader, replayed
//! through the same calls as the fuzz targets: `fuzz/regressions/TARGET/*`. With them, the
//! shipped files the corpora start from, so that each target's calls run here on every test run.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_behaviours::Registry;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn inputs(target: &str, seeds: &[&str]) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let dir = root().join("fuzz/regressions").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    files.extend(seeds.iter().map(|s| root().join(s)));
    files.sort();
    for f in files {
        if f.file_name().is_some_and(|n| n == ".gitkeep") {
            continue;
        }
        let bytes = std::fs::read(&f).unwrap();
        if let Ok(text) = String::from_utf8(bytes) {
            out.push((f, text));
        }
    }
    out
}

#[test]
fn ron_reader_inputs() {
    let ins = inputs(
        "ron_reader",
        &["tasks/co_carry.ron", "robots/moca/moca.ron"],
    );
    assert!(ins.len() >= 2);
    for (f, text) in ins {
        for r in [
            mocaman_tree::ron_reader::parse(&text),
            mocaman_tree::ron_reader::parse_positions(&text),
        ] {
            if let Err(e) = r {
                assert!(e.pos.offset <= text.len(), "{}", f.display());
            }
        }
    }
}

#[test]
fn task_inputs() {
    let empty = std::env::temp_dir().join(format!("mocaman-fuzzreg-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let ins = inputs("task", &["tasks/co_carry.ron", "tasks/co_drill.ron"]);
    let mut loaded = 0;
    for (_, text) in ins {
        match mocaman_tree::load_str("fuzz.ron", &text, &empty, &Registry) {
            Ok(spec) => {
                loaded += 1;
                let _ = mocaman_behaviours::build(&spec);
                let _ = mocaman_tree::export::to_dot(&spec);
                let _ = mocaman_tree::export::to_btcpp_xml(&spec);
            }
            Err(ds) => ds.iter().for_each(|d| {
                let _ = d.to_string();
            }),
        }
    }
    assert!(loaded >= 2, "the shipped tasks load");
}

#[test]
fn scenario_inputs() {
    let ins = inputs(
        "scenario",
        &["tasks/co_carry.scenario.ron", "tasks/co_drill.scenario.ron"],
    );
    let ok = ins
        .iter()
        .filter(|(_, t)| mocaman_sim::Scenario::parse("fuzz.ron", t).is_ok())
        .count();
    assert!(ok >= 2);
}

#[test]
fn urdf_inputs() {
    let ins = inputs("urdf", &["robots/moca/moca.urdf"]);
    let ok = ins
        .iter()
        .filter(|(_, t)| mocaman_robot::model_from_urdf_str(t, "fuzz.urdf", None).is_ok())
        .count();
    assert!(ok >= 1);
}

#[test]
fn state_inputs() {
    // Through the command line (inspect's own code), as the `state` target drives it.
    let ins = inputs("state", &["tests/fixtures/state/moca_ready.json"]);
    for (f, _) in ins {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_mocaman"))
            .args(["inspect", "--urdf", "robots/moca/moca.urdf", "--config"])
            .arg(Path::new("robots/moca/moca.ron"))
            .arg("--state")
            .arg(&f)
            .current_dir(root())
            .output()
            .unwrap();
        let code = out.status.code();
        assert!(
            code == Some(0) || code == Some(2),
            "{}: {code:?}",
            f.display()
        );
        assert!(!String::from_utf8_lossy(&out.stdout).contains("null"));
    }
}
