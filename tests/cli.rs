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
