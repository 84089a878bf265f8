//! The `mocaman` command line, end to end.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn mocaman(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mocaman"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// `mocaman inspect` of the shipped URDF with `--state STATE` and `extra` arguments.
fn inspect(state: &str, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "inspect",
        "--urdf",
        "robots/moca/moca.urdf",
        "--state",
        state,
    ];
    args.extend(extra);
    mocaman(&args)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mocaman-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn inspect_reports_the_shipped_model() {
    let d = tmp("ok");
    let zeros = "[0,0,0,0,0,0,0,0,0,0]";
    let state = write(
        &d,
        "s.json",
        &format!("{{\"q\":{zeros},\"qd\":{zeros},\"qdd\":{zeros}}}"),
    );
    let (code, out, err) = mocaman(&[
        "inspect",
        "--urdf",
        "robots/moca/moca.urdf",
        "--config",
        "robots/moca/moca.ron",
        "--state",
        &state,
        "--frame",
        "panda_link8",
    ]);
    assert_eq!(code, 0, "{err}");
    // A state file saved with a byte-order mark reads the same.
    let bom = write(
        &d,
        "bom.json",
        &format!("\u{feff}{}", std::fs::read_to_string(&state).unwrap()),
    );
    let (code, out_bom, err) = inspect(
        &bom,
        &["--config", "robots/moca/moca.ron", "--frame", "panda_link8"],
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(out_bom, out);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "joint_names",
        "mass_matrix",
        "rnea",
        "gravity",
        "nonlinear_effects",
        "aba",
        "frame",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["joint_names"][0], "base_x");
    assert_eq!(v["joint_names"][9], "panda_joint7");
    assert_eq!(v["mass_matrix"].as_array().unwrap().len(), 10);
    assert_eq!(v["frame"]["jacobian"].as_array().unwrap().len(), 6);
    // The flange at q = 0: mount (0.2, 0, 0.4) + SPEC's (0.088, 0, 0.926).
    let t: Vec<f64> = serde_json::from_value(v["frame"]["translation"].clone()).unwrap();
    assert!(
        (t[0] - 0.288).abs() < 1e-12 && t[1].abs() < 1e-12 && (t[2] - 1.326).abs() < 1e-12,
        "{t:?}"
    );
    // The base mass appears in M's x and y entries: 125 + 1.94 + arm + interface + hand.
    let m00 = v["mass_matrix"][0][0].as_f64().unwrap();
    assert!((m00 - 143.972132).abs() < 1e-9, "{m00}");
    // Default frame with a configuration: the end effector.
    let (code, out, _) = mocaman(&[
        "inspect",
        "--urdf",
        "robots/moca/moca.urdf",
        "--config",
        "robots/moca/moca.ron",
        "--state",
        &state,
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["frame"]["name"], "moca_ee");
}

#[test]
fn inspect_rejects_bad_input_with_a_clear_error() {
    let d = tmp("bad");
    let short = write(&d, "short.json", "{\"q\":[0,0],\"qd\":[0,0],\"qdd\":[0,0]}");
    let (code, out, err) = mocaman(&[
        "inspect",
        "--urdf",
        "robots/moca/moca.urdf",
        "--state",
        &short,
    ]);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(
        err.contains("field `q`: expected 7 values in joint order [panda_joint1"),
        "{err}"
    );

    let broken = write(&d, "broken.json", "{\"q\": [0,\n 0,,]}");
    let (code, _, err) = mocaman(&[
        "inspect",
        "--urdf",
        "robots/moca/moca.urdf",
        "--state",
        &broken,
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("broken.json:2:"), "{err}");
    // The line is quoted, as in task files.
    assert!(err.contains("2 |  0,,]}"), "{err}");

    let zeros = "[0,0,0,0,0,0,0]";
    let state = write(
        &d,
        "s.json",
        &format!("{{\"q\":{zeros},\"qd\":{zeros},\"qdd\":{zeros}}}"),
    );
    let (code, _, err) = mocaman(&[
        "inspect",
        "--urdf",
        "robots/moca/moca.urdf",
        "--state",
        &state,
        "--frame",
        "panda_lnk8",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("unknown frame 'panda_lnk8'; nearest names: panda_link8"),
        "{err}"
    );

    let cfg = write(
        &d,
        "bad.ron",
        "RobotConfig(\n  gravity_m_per_s2: (0.0, 0.0, -9.81),\n  colour: 3,\n)",
    );
    let (code, _, err) = mocaman(&[
        "inspect",
        "--urdf",
        "robots/moca/moca.urdf",
        "--config",
        &cfg,
        "--state",
        &state,
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.ron:3:3") && err.contains("colour"),
        "{err}"
    );

    let (code, _, err) = mocaman(&["inspect", "--urdf", "nowhere.urdf", "--state", &state]);
    assert_eq!(code, 2);
    assert!(err.contains("nowhere.urdf: cannot read"), "{err}");
}

#[test]
fn check_accepts_the_shipped_tasks() {
    let (code, out, err) = mocaman(&[
        "check",
        "tasks/co_carry.ron",
        "tasks/co_drill.ron",
        "tasks/co_carry_recover.ron",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out.lines().filter(|l| l.starts_with("ok: ")).count(),
        3,
        "{out}"
    );
    assert!(out.contains("co_carry_recover.ron (tree `co_carry_recover`: 27 nodes, 13 leaves, 1 blackboard keys, 2 files)"), "{out}");
}

#[test]
fn check_reports_every_error_with_its_place_and_exits_1() {
    let dir = std::env::temp_dir().join(format!("mocaman-cli-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = write(
        &dir,
        "bad.ron",
        "Tree(root: Sequence(memory: true, children: [\n  Aproach(target: \"w\"),\n  Hold(duration_s: -2.0),\n]))\n",
    );
    let good = "tasks/co_drill.ron";
    let (code, out, err) = mocaman(&["check", &f, good]);
    assert_eq!(code, 1);
    assert!(
        err.contains(&format!("{f}:2:3: error: unknown node `Aproach`")),
        "{err}"
    );
    assert!(err.contains("= help: did you mean `Approach`?"), "{err}");
    assert!(
        err.contains(&format!(
            "{f}:3:20: error: `duration_s` = -2.0 is out of range [0, 3600] s"
        )),
        "{err}"
    );
    assert!(err.contains("2 |   Aproach(target: \"w\"),"), "{err}");
    assert!(err.contains(&format!("{f}: 2 errors")), "{err}");
    // The good file is still checked and reported.
    assert!(
        err.contains("ok: tasks/co_drill.ron") || out.contains("ok: tasks/co_drill.ron"),
        "{out}{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn nodes_prints_the_reference() {
    let (code, out, _) = mocaman(&["nodes"]);
    assert_eq!(code, 0);
    let doc = std::fs::read_to_string(root().join("docs/nodes.md")).unwrap();
    assert_eq!(out, doc);
    for m in mocaman_behaviours::MANIFESTS {
        assert!(
            out.contains(&format!("### {}\n", m.name)),
            "{} missing",
            m.name
        );
    }
}

#[test]
fn tick_prints_the_trace_of_a_scripted_run() {
    let (code, out, err) = mocaman(&[
        "tick",
        "tasks/co_carry.ron",
        "--script",
        "tasks/scripts/co_carry.script.ron",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert!(
        lines[0].starts_with("tree `co_carry`: 14 ticks every 0.1 s"),
        "{out}"
    );
    assert!(
        lines[6]
            .contains("grasp SUCCESS, follow_reach halted, follow_lift RUNNING, carry_cue RUNNING"),
        "{out}"
    );
    // until_complete: the run stops at the tick where the root succeeds.
    assert!(
        lines.last().unwrap().contains("SUCCESS")
            && lines.last().unwrap().contains("wait_unclamp SUCCESS"),
        "{out}"
    );
    assert_eq!(lines.len(), 13, "{out}");
}

#[test]
fn tick_rejects_scripts_outside_the_manifest() {
    let dir = std::env::temp_dir().join(format!("mocaman-cli-tick-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let s = write(
        &dir,
        "s.ron",
        "Script(ticks: 3, default: Some([Success]), leaves: {\"wait_call\": [Failure], \"folow_lift\": [Running]})",
    );
    let (code, _, err) = mocaman(&["tick", "tasks/co_carry.ron", "--script", &s]);
    assert_eq!(code, 2);
    assert!(
        err.contains("`folow_lift`, which is not a leaf of the tree (did you mean `follow_lift`?)"),
        "{err}"
    );
    assert!(
        err.contains(
            "makes `wait_call` (WaitGesture) return Failure, which its manifest does not allow"
        ),
        "{err}"
    );
    let s = write(&dir, "s2.ron", "Script(ticks: 3, leaves: {}, extra: 1)");
    let (code, _, err) = mocaman(&["tick", "tasks/co_carry.ron", "--script", &s]);
    assert_eq!(code, 2);
    assert!(err.contains("s2.ron:1:"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn export_to_dot_and_behaviortree_cpp() {
    let (code, dot, _) = mocaman(&["export", "tasks/co_carry.ron", "--to", "dot"]);
    assert_eq!(code, 0);
    assert!(dot.starts_with("digraph \"co_carry\" {"));
    assert_eq!(
        dot.matches(" -> ").count(),
        21,
        "a tree of 22 nodes has 21 edges"
    );
    let (code, xml, _) = mocaman(&["export", "tasks/co_carry_recover.ron", "--to", "btcpp"]);
    assert_eq!(code, 0);
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let root = doc.root_element();
    assert_eq!(root.attribute("BTCPP_format"), Some("4"));
    let tree = root
        .children()
        .find(|n| n.has_tag_name("BehaviorTree"))
        .unwrap();
    assert_eq!(tree.attribute("ID"), Some("co_carry_recover"));
    // Every one of the 13 leaves is there once; the parallels are subtrees that mean the same
    // (docs/tree.md, "BehaviorTree.CPP"), each with its judge.
    let model_ids: Vec<String> = root
        .children()
        .find(|n| n.has_tag_name("TreeNodesModel"))
        .unwrap()
        .children()
        .filter_map(|n| n.attribute("ID").map(str::to_string))
        .collect();
    assert_eq!(
        tree.descendants()
            .filter(|n| model_ids.iter().any(|id| n.has_tag_name(id.as_str())))
            .count(),
        13
    );
    assert!(xml.contains("<ReactiveSequence name=\"judge\">"), "{xml}");
    assert!(xml.contains("<Approach name=\"approach\""), "{xml}");
    assert!(
        xml.contains("target=\"{human_wrist}\""),
        "the remapped key: {xml}"
    );
    assert!(
        xml.contains("<RetryUntilSuccessful name=\"recover\" num_attempts=\"3\">"),
        "{xml}"
    );
    let model = root
        .children()
        .find(|n| n.has_tag_name("TreeNodesModel"))
        .unwrap();
    assert!(
        model
            .children()
            .any(|n| n.attribute("ID") == Some("Approach"))
    );
}

#[test]
fn run_executes_co_carry_in_the_simulator_with_every_phase() {
    let dir = std::env::temp_dir().join(format!("mocaman-cli-run-{}", std::process::id()));
    let bag = dir.join("bag");
    let (code, out, err) = mocaman(&["run", "tasks/co_carry.ron", "--out", bag.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("task `co_carry`: SUCCESS after"), "{out}");
    for phase in ["approach", "reach", "lift", "carry", "unclamp"] {
        assert!(
            out.lines()
                .any(|l| l.trim_start().starts_with(phase) && l.ends_with("[SUCCESS]")),
            "{phase}: {out}"
        );
    }
    assert!(
        out.contains("ConjoinedEnded(SwitchOpened)") && out.contains("HoldEnded"),
        "{out}"
    );
    // The worker's force along z while the case is held: within or below the paper's 2.71 +- 0.97 N.
    let line = out
        .lines()
        .find(|l| l.starts_with("worker's force while the object is held"))
        .unwrap();
    let mean: f64 = line
        .split("z ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(mean.abs() <= 2.71 + 0.97, "{line}");
    // The bag, and the plots.
    for f in [
        "bag_0.mcap",
        "bag_3.mcap",
        "metadata.yaml",
        "plots.png",
        "plots.svg",
        "run.ron",
        "scenario.ron",
    ] {
        assert!(bag.join(f).exists(), "{f} missing");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn two_runs_give_byte_identical_recordings_and_an_existing_out_is_refused() {
    let dir = std::env::temp_dir().join(format!("mocaman-cli-det-{}", std::process::id()));
    let (a, b) = (dir.join("a"), dir.join("b"));
    for d in [&a, &b] {
        let (code, out, err) =
            mocaman(&["run", "tasks/co_drill.ron", "--out", d.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("% less"), "{out}");
    }
    // 37 s of robot time: four files of 10 s each.
    for i in 0..4 {
        let ra = std::fs::read(a.join(format!("a_{i}.mcap"))).unwrap();
        let rb = std::fs::read(b.join(format!("b_{i}.mcap"))).unwrap();
        assert!(ra.len() > 10_000);
        assert!(ra == rb, "the recordings differ in file {i}");
    }
    assert!(!a.join("a_4.mcap").exists());
    // The drill is held: the effort plot (with MOCA-MAN and alone) is written too.
    assert!(a.join("effort.png").exists() && a.join("effort.svg").exists());
    assert_eq!(
        std::fs::read(a.join("plots.svg")).unwrap(),
        std::fs::read(b.join("plots.svg")).unwrap()
    );
    // An explicit --out that is not empty is never overwritten.
    let (code, _, err) = mocaman(&["run", "tasks/co_drill.ron", "--out", a.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("exists and is not empty"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn run_reports_a_bad_scenario_with_its_place() {
    let dir = std::env::temp_dir().join(format!("mocaman-cli-badscen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let s = write(
        &dir,
        "s.ron",
        "Scenario(seed: 1, duration_s: 5.0, humna: (path: []))",
    );
    let (code, _, err) = mocaman(&[
        "run",
        "tasks/co_carry.ron",
        "--scenario",
        &s,
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains(&format!("{s}:1:")) && err.contains("humna"),
        "{err}"
    );
    assert!(
        !dir.join("o").exists(),
        "nothing recorded for a bad scenario"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn replay_reproduces_a_recording_and_detects_a_change() {
    let dir = std::env::temp_dir().join(format!("mocaman-cli-replay-{}", std::process::id()));
    let bag = dir.join("drill");
    let (code, _, err) = mocaman(&["run", "tasks/co_drill.ron", "--out", bag.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = mocaman(&["replay", bag.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("replay: identical to the recording"), "{out}");
    // Another seed in the run's scenario: the replay no longer matches.
    let s = std::fs::read_to_string(bag.join("scenario.ron"))
        .unwrap()
        .replace("seed: 2", "seed: 3");
    std::fs::write(bag.join("scenario.ron"), s).unwrap();
    let (code, _, err) = mocaman(&["replay", bag.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("replay differs from the recording at byte"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn run_on_ros2_refuses_bad_setup_before_touching_the_network() {
    let dir = tmp("ros2-setup");
    let bad_syntax = write(
        &dir,
        "bad.ron",
        "Ros2Config(\n    control: (trigger: Sometimes),\n)\n",
    );
    let bad_value = write(&dir, "wd.ron", "Ros2Config(control: (watchdog_s: 2.0))\n");
    let task = write(
        &dir,
        "t.ron",
        "Tree(name: \"t\", root: Hold(name: \"h\", duration_s: -1.0))\n",
    );
    let out = dir.join("bag");
    let out_s = out.display().to_string();
    let ros2 = ["--backend", "ros2"];
    // (extra arguments after `run`, what the error must say)
    let cases: [(Vec<&str>, &str); 6] = [
        // A malformed configuration: file:line:col.
        (
            vec!["tasks/co_carry.ron", "--config", &bad_syntax],
            "bad.ron:2:",
        ),
        // An out-of-range field: named.
        (
            vec!["tasks/co_carry.ron", "--config", &bad_value],
            "control.watchdog_s",
        ),
        // A malformed task: its place (and, below, no recording started).
        (vec![&task, "--out", &out_s], "t.ron:1:"),
        // Options of the other backend, and a bad duration.
        (
            vec!["tasks/co_carry.ron", "--scenario", "x.ron"],
            "--scenario is for --backend sim",
        ),
        (
            vec!["tasks/co_carry.ron", "--duration-s=-1"],
            "--duration-s",
        ),
        (
            vec![
                "tasks/co_carry.ron",
                "--config",
                &bad_value,
                "--backend",
                "sim",
            ],
            "for --backend ros2",
        ),
    ];
    for (extra, want) in cases {
        let mut args = vec!["run"];
        args.extend(extra);
        if !args.contains(&"sim") {
            args.extend(ros2);
        }
        let (code, _, err) = mocaman(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    assert!(
        !out.exists(),
        "nothing may be recorded for a task that does not load"
    );
}

/// Run with standard output or error sent to `/dev/full` (Linux's full device).
fn mocaman_full(args: &[&str], stdout_full: bool) -> (i32, String) {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mocaman"));
    cmd.args(args).current_dir(root());
    let out = if stdout_full {
        cmd.stdout(full).stderr(std::process::Stdio::piped())
    } else {
        cmd.stderr(full).stdout(std::process::Stdio::piped())
    }
    .output()
    .unwrap();
    let text = if stdout_full { out.stderr } else { out.stdout };
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&text).into_owned(),
    )
}

#[test]
fn a_full_or_closed_output_is_an_error_not_a_panic() {
    // Before: `nodes` to a full device exited 101 with a panic.
    let (code, err) = mocaman_full(&["nodes"], true);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("cannot write to standard output") && !err.contains("panicked"),
        "{err}"
    );
    let d = tmp("full");
    let bad = write(&d, "bad.ron", "Tree(root: Hodl)\n");
    let (code, out) = mocaman_full(&["check", &bad], false);
    assert_eq!(code, 2, "{out}");
    // A pipe closed before anything is written: `check`'s errors cannot be delivered. The pipe's
    // reading end is closed before the child starts, so that no write can win a race with it.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let mut child = Command::new(env!("CARGO_BIN_EXE_mocaman"))
        .args(["check", &bad])
        .current_dir(root())
        .stderr(writer)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(2), "not 101 (a panic)");
}

#[test]
fn run_exits_2_when_the_task_fails_and_says_so() {
    // Before: a failed task exited 0 in the simulator.
    let d = tmp("runfail");
    let task = write(
        &d,
        "fails.ron",
        "Tree(name: \"fails\", root: Sequence(memory: true, children: [Hold(name: \"h\", duration_s: 0.05), Inverter(child: Hold(name: \"h2\", duration_s: 0.05))]))\n",
    );
    let bag = d.join("bag");
    let (code, out, err) = mocaman(&[
        "run",
        &task,
        "--scenario",
        "tasks/co_carry.scenario.ron",
        "--out",
        bag.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(out.starts_with("task `fails`: FAILURE"), "{out}");
    assert!(err.contains("error: task `fails` ended FAILURE"), "{err}");
    // The recording of the failed run is complete.
    assert!(bag.join("metadata.yaml").exists());
}

#[test]
fn numeric_options_and_non_finite_results_are_refused() {
    for (args, want) in [
        (
            vec!["verify", "tasks/co_drill.ron", "--max-states", "0"],
            "must be at least 1",
        ),
        (
            vec![
                "run",
                "tasks/co_drill.ron",
                "--backend",
                "ros2",
                "--duration-s",
                "inf",
            ],
            "inf s is not in (0, 86400] s",
        ),
    ] {
        let (code, _, err) = mocaman(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    // `qd: 1e300` overflows the dynamics: refused, not `null`s with exit 0.
    let d = tmp("inspect-inf");
    let z = "[0,0,0,0,0,0,0]";
    let state = write(
        &d,
        "s.json",
        &format!("{{\"q\":{z},\"qd\":[1e300,0,0,0,0,0,0],\"qdd\":{z}}}"),
    );
    let (code, out, err) = inspect(&state, &[]);
    assert_eq!(code, 2, "{out}");
    assert!(out.is_empty());
    assert!(
        err.contains("the results are not finite (") && err.contains("largest value is 1e300"),
        "{err}"
    );
    // A state given as a named pipe with no writer: refused at once.
    let fifo = d.join("state.json");
    assert!(mocaman_testkit::mkfifo(&fifo));
    let (code, _, err) = inspect(fifo.to_str().unwrap(), &[]);
    assert_eq!(code, 2);
    assert!(err.contains("not a regular file (a named pipe)"), "{err}");
    let (code, _, err) = mocaman(&["inspect", "--urdf", "/dev/zero", "--state", &state]);
    assert_eq!(code, 2);
    assert!(err.contains("not a regular file"), "{err}");
}

#[test]
fn exports_mean_what_the_task_means() {
    let d = tmp("export");
    let t = write(
        &d,
        "t.ron",
        "Tree(name: \"t\", root: Sequence(memory: true, children: [\n  Script(name: \"say \\\"hi\\\"\\nthere\", statuses: [Success]),\n  RunOnce(on: Success, child: Script(name: \"once\", statuses: [Failure, Success])),\n]))\n",
    );
    let (code, dot, err) = mocaman(&["export", &t, "--to", "dot"]);
    assert_eq!(code, 0, "{err}");
    // The quote and the line break are escaped inside the label (before: the quote ended it).
    assert!(
        dot.contains("label=\"say \\\"hi\\\"\\nthere\\n(Script)"),
        "{dot}"
    );
    let (code, xml, err) = mocaman(&["export", &t, "--to", "btcpp"]);
    assert_eq!(code, 0, "{err}");
    roxmltree::Document::parse(&xml).unwrap();
    // Our scripted leaf is not BT.CPP's built-in `Script`.
    assert!(xml.contains("<MocamanScript name=\"once\""), "{xml}");
    assert!(!xml.contains("<Script name"), "{xml}");
    // RunOnce(on: Success): latched on success only, not BT.CPP's RunOnce.
    assert!(
        xml.contains("_successIf=\"mocaman_once_2\" _onSuccess=\"mocaman_once_2 := true\""),
        "{xml}"
    );
    assert!(
        xml.contains("<Script code=\"mocaman_once_2 := false\"/>"),
        "{xml}"
    );
    // No BT.CPP equal: refused with the reason.
    let t2 = write(
        &d,
        "p.ron",
        "Tree(root: Parallel(policy: SuccessOnAll, synchronise: false, children: [Hold, Hold]))\n",
    );
    let (code, _, err) = mocaman(&["export", &t2, "--to", "btcpp"]);
    assert_eq!(code, 2);
    assert!(err.contains("never tick a completed child again"), "{err}");
}

#[test]
fn verify_deny_warnings_fails_on_a_warning_and_passes_the_shipped_tasks() {
    // `call_without_timeout` has one finding, a warning (`human_waits`): verified without the flag.
    let (code, out, err) = mocaman(&["verify", "tests/verify_mutants/call_without_timeout.ron"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("warning[human_waits]"), "{out}");
    let (code, out, err) = mocaman(&[
        "verify",
        "--deny-warnings",
        "tests/verify_mutants/call_without_timeout.ron",
    ]);
    assert_eq!(code, 1, "{out}{err}");
    let (code, out, err) = mocaman(&["verify", "--deny-warnings", "tasks/"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("verified: every property holds, no warnings"),
        "{out}"
    );
    // A signal property is reported as monitored only, never as holding.
    assert!(
        out.contains("gentle_carry                           monitored only"),
        "{out}"
    );
}

#[test]
fn the_simulation_search_finds_what_the_model_checker_cannot_and_its_scenario_replays() {
    // Three seeded bugs (tests/simulate_mutants/): an approach too fast for a worker standing next
    // to it. `approach_gently` reads the EE's speed: the model checker reports it monitored only
    // and finds nothing; the search in the simulator finds it, and the scenario it writes, run by
    // `mocaman run`, violates it again.
    let out = std::env::temp_dir().join(format!("mocaman-simulate-{}", std::process::id()));
    for (task, scenario) in [
        ("carry_approach_too_fast", "tasks/co_carry.scenario.ron"),
        ("drill_approach_too_fast", "tasks/co_drill.scenario.ron"),
        ("recover_approach_too_fast", "tasks/co_carry.scenario.ron"),
    ] {
        let file = format!("tests/simulate_mutants/{task}.ron");
        let (code, text, err) = mocaman(&["verify", &file, "--out", &out.display().to_string()]);
        assert_eq!(
            code, 0,
            "{task}: the model checker alone finds nothing\n{text}{err}"
        );
        assert!(
            text.contains("approach_gently                        monitored only"),
            "{text}"
        );
        let (code, text, err) = mocaman(&[
            "verify",
            &file,
            "--simulate",
            "2",
            "--scenario",
            scenario,
            "--out",
            &out.display().to_string(),
        ]);
        assert_eq!(code, 1, "{task}\n{text}{err}");
        let all = format!("{text}{err}");
        assert!(
            all.contains("simulation: `approach_gently` VIOLATED"),
            "{task}: {all}"
        );
        let found = out.join(format!("{task}.simulate.approach_gently.scenario.ron"));
        let rec = out.join(format!("{task}-replay"));
        let (code, text, err) = mocaman(&[
            "run",
            &file,
            "--scenario",
            &found.display().to_string(),
            "--out",
            &rec.display().to_string(),
        ]);
        assert_eq!(code, 2, "{task}: {text}{err}");
        let all = format!("{text}{err}");
        assert!(all.contains("  approach_gently first at"), "{task}: {all}");
        assert!(
            all.contains("violated a property: approach_gently"),
            "{task}: {all}"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}
