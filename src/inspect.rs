//! `mocaman inspect`: a model's dynamics at one state, as JSON.

use mocaman_robot::{
    Data, FrameKind, Model, RobotConfig, aba, crba, forward_kinematics_second_order,
    frame_jacobian, frame_jdot_qd, generalized_gravity, load_urdf_file, nonlinear_effects, rnea,
};
use serde::Deserialize;
use serde_json::{Value, json};
use std::path::Path;

/// The state file: generalised positions, velocities, accelerations and (optional) torques.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    #[serde(default)]
    tau: Option<Vec<f64>>,
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Value {
    json!(
        (0..m.nrows())
            .map(|r| m.row(r).iter().copied().collect::<Vec<f64>>())
            .collect::<Vec<_>>()
    )
}

/// Run the verb; the JSON text, or a message naming the file and what is wrong.
pub fn run(
    urdf: &Path,
    config: Option<&Path>,
    state_path: &Path,
    frame: Option<&str>,
) -> Result<String, String> {
    let (model, default_frame) = match config {
        Some(c) => {
            let cfg = RobotConfig::from_file(c).map_err(|e| e.to_string())?;
            let model = cfg.load_model(urdf).map_err(|e| e.to_string())?;
            (model, Some(cfg.frames.end_effector.clone()))
        }
        None => (load_urdf_file(urdf, None).map_err(|e| e.to_string())?, None),
    };
    for w in &model.warnings {
        crate::output::stderr_line(&format!("warning: {}: {w}", urdf.display()));
    }
    let label = state_path.display().to_string();
    let text = read_state_text(state_path)?;
    evaluate(&model, default_frame.as_deref(), &text, &label, frame)
}

/// The JSON for one state (`text`, the state file's content; `label` names it in messages).
/// Separate from the reading so that `fuzz/` can drive it with any text.
pub fn evaluate(
    model: &Model,
    default_frame: Option<&str>,
    text: &str,
    label: &str,
    frame: Option<&str>,
) -> Result<String, String> {
    let state: State = serde_json::from_str(text).map_err(|e| {
        // The line quoted with a caret, as the task loader's diagnostics.
        let pos = mocaman_tree::ron_reader::Pos {
            line: e.line() as u32,
            col: e.column() as u32,
            offset: 0,
        };
        let quoted = mocaman_tree::Diagnostic::new(label, text, pos, "").to_string();
        let excerpt = quoted
            .split_once('\n')
            .map_or(String::new(), |(_, rest)| format!("\n{rest}"));
        format!("{label}:{}:{}: {e}{excerpt}", e.line(), e.column())
    })?;
    let nv = model.nv();
    let tau = state.tau.clone().unwrap_or_else(|| vec![0.0; nv]);
    for (name, v) in [
        ("q", &state.q),
        ("qd", &state.qd),
        ("qdd", &state.qdd),
        ("tau", &tau),
    ] {
        if v.len() != nv {
            return Err(format!(
                "{label}: field `{name}`: expected {nv} values in joint order [{}], got {}",
                model.joint_names().join(", "),
                v.len()
            ));
        }
    }
    let frame_id = match frame.or(default_frame) {
        Some(name) => model.frame_id(name).map_err(|e| e.to_string())?,
        None => last_link(model),
    };
    let mut data = Data::new(model);
    let (q, qd, qdd) = (&state.q[..], &state.qd[..], &state.qdd[..]);
    let mass_matrix = rows(crba(model, &mut data, q));
    let tau_rnea: Vec<f64> = rnea(model, &mut data, q, qd, qdd).iter().copied().collect();
    let gravity: Vec<f64> = generalized_gravity(model, &mut data, q)
        .iter()
        .copied()
        .collect();
    let nle: Vec<f64> = nonlinear_effects(model, &mut data, q, qd)
        .iter()
        .copied()
        .collect();
    let qdd_aba: Vec<f64> = aba(model, &mut data, q, qd, &tau).iter().copied().collect();
    forward_kinematics_second_order(model, &mut data, q, qd, None);
    frame_jacobian(model, &mut data, frame_id);
    let jdot_qd: Vec<f64> = frame_jdot_qd(model, &data, frame_id)
        .iter()
        .copied()
        .collect();
    let placement = data.world_from_frame[frame_id];
    let jac = &data.frame_jacobian;
    let jacobian: Vec<Vec<f64>> = (0..6)
        .map(|r| jac.row(r).iter().copied().collect())
        .collect();
    let rotation: Vec<Vec<f64>> = (0..3)
        .map(|r| placement.rot.row(r).iter().copied().collect())
        .collect();
    // A state far outside the model's range (qd = 1e300) overflows: refuse rather than print
    // `null`s (JSON has no infinity) with exit 0.
    let frame_values: Vec<f64> = jacobian
        .iter()
        .chain(&rotation)
        .flatten()
        .copied()
        .chain([placement.trans.x, placement.trans.y, placement.trans.z])
        .collect();
    let matrix_values: Vec<f64> = mass_matrix
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(Value::as_array)
        .flatten()
        .filter_map(Value::as_f64)
        .collect();
    let bad: Vec<&str> = [
        ("mass_matrix", matrix_values.as_slice()),
        ("rnea", &tau_rnea),
        ("gravity", &gravity),
        ("nonlinear_effects", &nle),
        ("aba", &qdd_aba),
        ("frame", &frame_values),
        ("jdot_qd", &jdot_qd),
    ]
    .iter()
    .filter(|(_, v)| v.iter().any(|x| !x.is_finite()))
    .map(|(n, _)| *n)
    .collect();
    if !bad.is_empty() || matrix_values.len() != nv * nv {
        let largest = q
            .iter()
            .chain(qd)
            .chain(qdd)
            .chain(&tau)
            .fold(0.0f64, |m, x| m.max(x.abs()));
        return Err(format!(
            "{label}: the results are not finite ({}): the state is outside what the model can evaluate (its largest value is {largest:e})",
            bad.join(", ")
        ));
    }
    let out = json!({
        "joint_names": model.joint_names(),
        "mass_matrix": mass_matrix,
        "rnea": tau_rnea,
        "gravity": gravity,
        "nonlinear_effects": nle,
        "aba": qdd_aba,
        "frame": {
            "name": model.frames[frame_id].name,
            "translation": [placement.trans.x, placement.trans.y, placement.trans.z],
            "rotation": rotation,
            "jacobian": jacobian,
            "jdot_qd": jdot_qd,
        },
    });
    serde_json::to_string_pretty(&out).map_err(|e| e.to_string())
}

/// Largest state file (bytes): a few numbers per joint.
const MAX_STATE_BYTES: usize = 1 << 20;

fn read_state_text(path: &Path) -> Result<String, String> {
    use mocaman_tree::source;
    let label = path.display().to_string();
    Ok(if label == "-" {
        source::read_limited(std::io::stdin().lock(), MAX_STATE_BYTES)
            .and_then(source::text)
            .map_err(|e| format!("standard input: {e}"))?
    } else {
        source::read_text(path, MAX_STATE_BYTES)
            .map_err(|e| format!("{label}: cannot read: {e}"))?
    })
}

/// The last link frame in model order: for a serial chain, its tip.
fn last_link(model: &Model) -> usize {
    model
        .frames
        .iter()
        .rposition(|f| f.kind == FrameKind::Link)
        .unwrap_or(0)
}
