//! A simulator scenario (RON): the seed, the start, the worker's intended wrist path, the gestures
//! and clamp actions in time, the objects, the sensors' imperfections and injected faults.
//!
//! Errors name the file, line and column and quote the line, as the task loader's do: syntax and
//! type errors at the `ron` crate's span, range errors at the value (located with the task
//! reader's positions, `mocaman_input::ron_reader`), with the field's path. A byte-order mark is
//! accepted; only a regular file of at most [`MAX_SCENARIO_BYTES`] is read.
//!
//! Validation has two parts: [`Scenario::parse`] checks what needs no robot (finite values, times
//! in order, plausible coordinates: the worker's wrist and the objects within [`WORLD_EXTENT_M`]
//! horizontally and [`Z_RANGE_M`] high, angles in radians, masses, forces); and
//! [`Scenario::check_robot`] checks the start against the robot (the arm's joint limits).

use mocaman_input::RonError;
use mocaman_input::ron_file::{self, invalid};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest scenario file read (bytes).
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;
/// How far from the origin the worker, the objects and the base may be, horizontally (m): a
/// building, not a typo of `1e3`.
pub const WORLD_EXTENT_M: f64 = 100.0;
/// The height range of the worker's wrist and of the objects (m, world z): floor to overhead.
pub const Z_RANGE_M: (f64, f64) = (0.0, 3.0);
/// Largest angle written in a scenario (rad): beyond two turns it is most likely degrees.
pub const MAX_ANGLE_RAD: f64 = 2.0 * std::f64::consts::TAU;
/// Fastest average wrist speed between two waypoints (m/s): a brisk walk with the arm moving.
pub const MAX_WRIST_SPEED_M_PER_S: f64 = 3.0;
/// Largest force of a pull or of the FT bias (N), and moment of the bias (N m).
pub const MAX_FORCE_N: f64 = 1000.0;

/// A waypoint of the worker's intended wrist path (`world_from_wrist`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Time (s).
    pub t_s: f64,
    /// Wrist position in the world (m).
    pub xyz_m: [f64; 3],
    /// Wrist orientation, roll-pitch-yaw (rad).
    #[serde(default)]
    pub rpy_rad: [f64; 3],
    /// The wrist's velocity when it passes the waypoint, world-aligned `[v (m/s); w (rad/s)]`.
    /// Default zero: the worker stops there. Between waypoints the path is the quintic with these
    /// end velocities and zero end accelerations (minimum-jerk when both are zero), so a walk at
    /// a steady pace is a chain of waypoints with the same velocity.
    #[serde(default)]
    pub twist: [f64; 6],
}

/// The worker.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HumanSpec {
    /// The intended wrist path; minimum-jerk between waypoints, still before the first and after
    /// the last.
    pub path: Vec<Waypoint>,
    /// Translational stiffness of the wrist-interface coupling (N/m).
    #[serde(default = "d_k")]
    pub stiffness_n_per_m: f64,
    /// Translational damping (N s/m).
    #[serde(default = "d_d")]
    pub damping_n_s_per_m: f64,
    /// Rotational stiffness (N m/rad).
    #[serde(default = "d_kr")]
    pub rot_stiffness_nm_per_rad: f64,
    /// Rotational damping (N m s/rad).
    #[serde(default = "d_dr")]
    pub rot_damping_nm_s_per_rad: f64,
}

fn d_k() -> f64 {
    400.0
}
fn d_d() -> f64 {
    25.0
}
fn d_kr() -> f64 {
    3.0
}
fn d_dr() -> f64 {
    0.3
}

/// A gesture the worker makes at a time.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GestureAt {
    /// Time (s).
    pub t_s: f64,
    /// The gesture (`double_tap`, `wave_in`, `wave_out`, `fist`, `fingers_spread`).
    pub gesture: String,
    /// How long the worker holds it (s), default 0.5 s: the armband streams the recognised pose
    /// at 10 Hz, this one while held and `rest` otherwise.
    #[serde(default = "d_hold")]
    pub hold_s: f64,
}

fn d_hold() -> f64 {
    0.5
}

/// The plant, where it may differ from what the robot's software assumes (for testing the
/// controller against a robot it does not know exactly).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// The base's velocity lag, time constant (s); 0 is an ideal base. Default: 0.1 s, the
    /// lag the controller assumes (`velocity_lag_s` of robots/moca/moca.ron).
    #[serde(default)]
    pub base_lag_s: Option<f64>,
    /// The interface's mass outboard of the FT sensor (kg). Default: what the admittance
    /// interface compensates (0.47 kg).
    #[serde(default)]
    pub interface_mass_kg: Option<f64>,
}

/// The worker closes or opens the clamp at a time.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ClampAt {
    /// Time (s).
    pub t_s: f64,
    /// True: the worker clamps the interface to the forearm; false: opens it.
    pub closed: bool,
    /// When closing: the worker closes it at `t_s` or later, once the interface (the FT sensor
    /// frame's origin) is within this distance of the wrist (m); the clamp actions after it wait
    /// with it. None (the default): at `t_s`, wherever the robot is (a clamp closed far from the
    /// wrist is pulled off at once by the coupling). `mocaman verify` writes it into its
    /// counterexamples, since the model lets the worker clamp at any time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub within_m: Option<f64>,
}

/// One step of a trace that drives a simulated run (a counterexample of the model checker,
/// `mocaman_simrun::replay`): the run goes on until its tree's running leaves are
/// `running_before`, then for `advance_ns`, then the step's events happen.
#[derive(Clone, Debug, PartialEq)]
pub struct DrivenStep {
    /// The tree's running leaves before the step (node indices, ascending).
    pub running_before: Vec<usize>,
    /// The time the step waits before its events (ns): the model's advance to a deadline.
    pub advance_ns: u64,
    /// A gesture the worker makes.
    pub gesture: Option<String>,
    /// The worker closes (true) or opens (false) the clamp.
    pub clamp_closed: Option<bool>,
    /// The FT sensor goes silent.
    pub ft_silent: bool,
    /// A pull above the clamp's capacity.
    pub force_over: bool,
}

/// An object the hand can grasp.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Name.
    pub name: String,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Box size (m).
    pub size_m: [f64; 3],
    /// Where its grasp point rests in the world (m).
    pub xyz_m: [f64; 3],
}

/// A pull: a force the worker adds at the clamp, ramped linearly from zero to `force_n` over
/// `duration_s` from `t_s`, then gone (a ramp, so that it crosses the supervisor's limit before
/// the magnets' detachment force, as a real pull does).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PullAt {
    /// Start (s).
    pub t_s: f64,
    /// Ramp duration (s).
    pub duration_s: f64,
    /// The force at the end of the ramp, world frame (N).
    pub force_n: [f64; 3],
}

impl PullAt {
    /// The pull's force at `t_s` (N, world frame).
    pub fn force_at(&self, t_s: f64) -> [f64; 3] {
        if t_s < self.t_s || t_s > self.t_s + self.duration_s || self.duration_s <= 0.0 {
            return [0.0; 3];
        }
        let a = (t_s - self.t_s) / self.duration_s;
        self.force_n.map(|f| f * a)
    }
}

/// The FT sensor's imperfections and faults.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FtSpec {
    /// Constant bias `[f; m]` (N, N m), removed by the tare.
    #[serde(default)]
    pub bias: [f64; 6],
    /// Noise standard deviation, force (N). Default: the Mini-45's resolution, 1/16 N.
    #[serde(default = "d_fn")]
    pub noise_force_n: f64,
    /// Noise standard deviation, moment (N m). Default: the Mini-45's resolution, 1/752 N m.
    #[serde(default = "d_mn")]
    pub noise_moment_nm: f64,
    /// The sensor goes silent from this time (s), if set.
    #[serde(default)]
    pub silent_from_s: Option<f64>,
}

fn d_fn() -> f64 {
    1.0 / 16.0
}
fn d_mn() -> f64 {
    1.0 / 752.0
}

impl Default for FtSpec {
    fn default() -> Self {
        Self {
            bias: [0.0; 6],
            noise_force_n: d_fn(),
            noise_moment_nm: d_mn(),
            silent_from_s: None,
        }
    }
}

/// Motion capture of the wrist.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MocapSpec {
    /// Rate (Hz).
    #[serde(default = "d_rate")]
    pub rate_hz: f64,
    /// Position noise, standard deviation (m).
    #[serde(default = "d_mocap_noise")]
    pub noise_m: f64,
}

fn d_rate() -> f64 {
    100.0
}
fn d_mocap_noise() -> f64 {
    0.0005
}

impl Default for MocapSpec {
    fn default() -> Self {
        Self {
            rate_hz: d_rate(),
            noise_m: d_mocap_noise(),
        }
    }
}

/// The robot's start.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// Base pose in the world: x (m), y (m), yaw (rad).
    #[serde(default)]
    pub base: [f64; 3],
    /// Arm joints (rad). Default: the ready pose.
    #[serde(default = "d_ready")]
    pub arm_rad: [f64; 7],
}

fn d_ready() -> [f64; 7] {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    [
        0.0,
        -FRAC_PI_4,
        0.0,
        -3.0 * FRAC_PI_4,
        0.0,
        FRAC_PI_2,
        FRAC_PI_4,
    ]
}

impl Default for StartSpec {
    fn default() -> Self {
        Self {
            base: [0.0; 3],
            arm_rad: d_ready(),
        }
    }
}

/// A scenario.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Scenario")]
pub struct Scenario {
    /// Seed of every random draw (sensor noise).
    pub seed: u64,
    /// Longest run (s).
    pub duration_s: f64,
    /// The robot's start.
    #[serde(default)]
    pub start: StartSpec,
    /// The worker.
    pub human: HumanSpec,
    /// Gestures in time (delivered at the gesture module's 10 Hz).
    #[serde(default)]
    pub gestures: Vec<GestureAt>,
    /// Clamp actions in time.
    #[serde(default)]
    pub clamp: Vec<ClampAt>,
    /// Objects.
    #[serde(default)]
    pub objects: Vec<ObjectSpec>,
    /// Pulls: forces the worker adds at the clamp (e.g. pulling the forearm away).
    #[serde(default)]
    pub pulls: Vec<PullAt>,
    /// The FT sensor.
    #[serde(default)]
    pub ft: FtSpec,
    /// Motion capture.
    #[serde(default)]
    pub mocap: MocapSpec,
    /// Disable the stiffness raise on grasp (K_z stays at the preset's), to see what the worker
    /// would feel without it.
    #[serde(default)]
    pub no_stiffness_raise: bool,
    /// The plant's departures from the software's model.
    #[serde(default)]
    pub plant: PlantSpec,
}

/// A scenario error: where and what (the shared reader's, `mocaman_input::ron_file`).
pub type ScenarioError = RonError;

/// A number as written in messages: plain, or with an exponent when very large or small.
fn num(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A value out of range before it is located: the field and what is wrong.
type Bad = (String, String);

impl Scenario {
    /// Read and validate a scenario file (without a robot; see [`Scenario::check_robot`]).
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = ron_file::read_text(path, MAX_SCENARIO_BYTES)?;
        Self::parse(&path.display().to_string(), &text)
    }

    /// Parse and validate scenario text (`path` names it in errors; a byte-order mark is
    /// skipped).
    pub fn parse(path: &str, text: &str) -> Result<Self, ScenarioError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        ron_file::parse_checked(path, text, &Self::validate)
    }

    /// Check the start against the robot: each arm joint within its limits (`limits`: the
    /// model's `(name, lower, upper)` for the arm joints in `start.arm_rad`'s order, rad).
    /// `text` is the scenario's text, to locate the value (`""`: no position).
    pub fn check_robot(
        &self,
        path: &str,
        text: &str,
        limits: &[(String, f64, f64)],
    ) -> Result<(), ScenarioError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if limits.len() != self.start.arm_rad.len() {
            return Err(invalid(
                path,
                text,
                "start.arm_rad",
                format!(
                    "the robot has {} arm joints, the scenario gives {}",
                    limits.len(),
                    self.start.arm_rad.len()
                ),
            ));
        }
        for (i, (q, (name, lo, hi))) in self.start.arm_rad.iter().zip(limits).enumerate() {
            if !(lo..=hi).contains(&q) {
                return Err(invalid(
                    path,
                    text,
                    &format!("start.arm_rad[{i}]"),
                    format!(
                        "{q} rad is outside joint `{name}`'s limits [{lo}, {hi}] rad (the robot's description)"
                    ),
                ));
            }
        }
        Ok(())
    }

    fn validate(&self) -> Result<(), Bad> {
        let bad = |field: &str, message: String| (field.to_string(), message);
        let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 3600.0) {
            return Err(bad(
                "duration_s",
                format!("{} is not in (0, 3600] s", self.duration_s),
            ));
        }
        if self.human.path.is_empty() {
            return Err(bad("human.path", "needs at least one waypoint".into()));
        }
        let mut last = f64::NEG_INFINITY;
        for (i, w) in self.human.path.iter().enumerate() {
            if !(finite(&[w.t_s]) && finite(&w.xyz_m) && finite(&w.rpy_rad) && finite(&w.twist)) {
                return Err(bad(
                    &format!("human.path[{i}]"),
                    "every value must be finite".into(),
                ));
            }
            if w.t_s <= last {
                return Err(bad(
                    &format!("human.path[{i}].t_s"),
                    format!("{} is not after the previous waypoint ({last})", w.t_s),
                ));
            }
            last = w.t_s;
        }
        for (name, v, lo, hi) in [
            (
                "human.stiffness_n_per_m",
                self.human.stiffness_n_per_m,
                1.0,
                1e5,
            ),
            (
                "human.damping_n_s_per_m",
                self.human.damping_n_s_per_m,
                0.0,
                1e4,
            ),
            (
                "human.rot_stiffness_nm_per_rad",
                self.human.rot_stiffness_nm_per_rad,
                0.0,
                1e3,
            ),
            (
                "human.rot_damping_nm_s_per_rad",
                self.human.rot_damping_nm_s_per_rad,
                0.0,
                1e2,
            ),
            ("ft.noise_force_n", self.ft.noise_force_n, 0.0, 100.0),
            ("ft.noise_moment_nm", self.ft.noise_moment_nm, 0.0, 10.0),
            ("mocap.rate_hz", self.mocap.rate_hz, 1.0, 1000.0),
            ("mocap.noise_m", self.mocap.noise_m, 0.0, 0.1),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(bad(name, format!("{v} is not in [{lo}, {hi}]")));
            }
        }
        for (i, g) in self.gestures.iter().enumerate() {
            if mocaman_human::Gesture::parse(&g.gesture).is_none() {
                return Err(bad(
                    &format!("gestures[{i}].gesture"),
                    format!(
                        "unknown gesture `{}` (double_tap, wave_in, wave_out, fist, fingers_spread)",
                        g.gesture
                    ),
                ));
            }
            if !(g.t_s.is_finite() && g.t_s >= 0.0) {
                return Err(bad(
                    &format!("gestures[{i}].t_s"),
                    "must be a finite time >= 0".into(),
                ));
            }
            if !(g.hold_s.is_finite() && (0.1..=10.0).contains(&g.hold_s)) {
                return Err(bad(
                    &format!("gestures[{i}].hold_s"),
                    format!(
                        "{} is not in [0.1, 10] s (the armband samples at 10 Hz)",
                        g.hold_s
                    ),
                ));
            }
        }
        for (i, c) in self.clamp.iter().enumerate() {
            if !(c.t_s.is_finite() && c.t_s >= 0.0) {
                return Err(bad(
                    &format!("clamp[{i}].t_s"),
                    "must be a finite time >= 0".into(),
                ));
            }
            if let Some(r) = c.within_m
                && !(r.is_finite() && r > 0.0 && r <= 1.0)
            {
                return Err(bad(
                    &format!("clamp[{i}].within_m"),
                    format!("{r} is not in (0, 1] m"),
                ));
            }
        }
        for (i, o) in self.objects.iter().enumerate() {
            if !(o.mass_kg.is_finite() && o.mass_kg > 0.0 && o.mass_kg <= 20.0) {
                return Err(bad(
                    &format!("objects[{i}].mass_kg"),
                    format!(
                        "{} is not in (0, 20] kg (the Panda's payload is 3 kg; MOCA-MAN shares the load)",
                        o.mass_kg
                    ),
                ));
            }
            if !(finite(&o.size_m) && o.size_m.iter().all(|s| *s > 0.0) && finite(&o.xyz_m)) {
                return Err(bad(
                    &format!("objects[{i}]"),
                    "size must be positive and every value finite".into(),
                ));
            }
        }
        if !(finite(&self.ft.bias)
            && self
                .ft
                .silent_from_s
                .is_none_or(|t| t.is_finite() && t >= 0.0))
        {
            return Err(bad("ft", "bias and silent_from_s must be finite".into()));
        }
        for (i, p) in self.pulls.iter().enumerate() {
            if !(finite(&[p.t_s, p.duration_s])
                && finite(&p.force_n)
                && p.t_s >= 0.0
                && p.duration_s > 0.0)
            {
                return Err(bad(
                    &format!("pulls[{i}]"),
                    "t_s must be >= 0, duration_s > 0 and every value finite".into(),
                ));
            }
        }
        for (name, v, hi) in [
            ("plant.base_lag_s", self.plant.base_lag_s, 1.0),
            ("plant.interface_mass_kg", self.plant.interface_mass_kg, 5.0),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && (0.0..=hi).contains(&v))
            {
                return Err(bad(name, format!("{v} is not in [0, {hi}]")));
            }
        }
        if !(finite(&self.start.base) && finite(&self.start.arm_rad)) {
            return Err(bad("start", "every value must be finite".into()));
        }
        self.validate_plausible()
    }

    /// Coordinates, angles, speeds and forces a real cell can have (after `validate`'s finite
    /// checks): a value far outside is a typo or a unit slip, not a scenario.
    fn validate_plausible(&self) -> Result<(), Bad> {
        let bad = |field: String, message: String| Err((field, message));
        let place = |field: String, xyz: &[f64; 3], z: bool| -> Result<(), Bad> {
            for (k, axis) in ["x", "y"].iter().enumerate() {
                if xyz[k].abs() > WORLD_EXTENT_M {
                    return bad(
                        format!("{field}[{k}]"),
                        format!(
                            "{axis} = {} m is farther than {WORLD_EXTENT_M} m from the origin",
                            num(xyz[k])
                        ),
                    );
                }
            }
            if z && !(Z_RANGE_M.0..=Z_RANGE_M.1).contains(&xyz[2]) {
                return bad(
                    format!("{field}[2]"),
                    format!(
                        "z = {} m is outside [{}, {}] m (floor to overhead)",
                        num(xyz[2]),
                        Z_RANGE_M.0,
                        Z_RANGE_M.1
                    ),
                );
            }
            Ok(())
        };
        let angles = |field: String, xs: &[f64]| -> Result<(), Bad> {
            for (k, a) in xs.iter().enumerate() {
                if a.abs() > MAX_ANGLE_RAD {
                    return bad(
                        format!("{field}[{k}]"),
                        format!(
                            "{} rad is more than two turns: angles are in radians (degrees? {} deg is {:.4} rad)",
                            num(*a),
                            num(*a),
                            a.to_radians()
                        ),
                    );
                }
            }
            Ok(())
        };
        let mut prev: Option<&Waypoint> = None;
        for (i, w) in self.human.path.iter().enumerate() {
            if !(0.0..=self.duration_s.max(3600.0)).contains(&w.t_s) {
                return bad(
                    format!("human.path[{i}].t_s"),
                    format!("{} s is not a time in the run (>= 0 s)", w.t_s),
                );
            }
            place(format!("human.path[{i}].xyz_m"), &w.xyz_m, true)?;
            angles(format!("human.path[{i}].rpy_rad"), &w.rpy_rad)?;
            let speed = w.twist[..3].iter().map(|x| x * x).sum::<f64>().sqrt();
            let spin = w.twist[3..].iter().map(|x| x * x).sum::<f64>().sqrt();
            if speed > MAX_WRIST_SPEED_M_PER_S || spin > std::f64::consts::TAU {
                return bad(
                    format!("human.path[{i}].twist"),
                    format!(
                        "{} m/s and {} rad/s: a wrist moves at most {MAX_WRIST_SPEED_M_PER_S} m/s and a turn per second",
                        num(speed),
                        num(spin)
                    ),
                );
            }
            if let Some(p) = prev {
                let d = (0..3)
                    .map(|k| (w.xyz_m[k] - p.xyz_m[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let v = d / (w.t_s - p.t_s);
                if v > MAX_WRIST_SPEED_M_PER_S {
                    return bad(
                        format!("human.path[{i}].t_s"),
                        format!(
                            "the wrist would move {d:.3} m in {:.3} s ({v:.1} m/s on average, more than {MAX_WRIST_SPEED_M_PER_S} m/s)",
                            w.t_s - p.t_s
                        ),
                    );
                }
            }
            prev = Some(w);
        }
        place("start.base".into(), &self.start.base, false)?;
        angles("start.base".into(), &self.start.base[2..])
            .map_err(|(_, m)| ("start.base[2]".to_string(), m))?;
        angles("start.arm_rad".into(), &self.start.arm_rad)?;
        for (i, o) in self.objects.iter().enumerate() {
            place(format!("objects[{i}].xyz_m"), &o.xyz_m, true)?;
            if let Some(k) = o.size_m.iter().position(|s| *s > 5.0) {
                return bad(
                    format!("objects[{i}].size_m[{k}]"),
                    format!(
                        "{} m is larger than an object the hand can hold (5 m)",
                        num(o.size_m[k])
                    ),
                );
            }
        }
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        for (i, p) in self.pulls.iter().enumerate() {
            if norm(&p.force_n) > MAX_FORCE_N {
                return bad(
                    format!("pulls[{i}].force_n"),
                    format!("{:.1} N is more than {MAX_FORCE_N} N", norm(&p.force_n)),
                );
            }
        }
        if norm(&self.ft.bias[..3]) > MAX_FORCE_N || norm(&self.ft.bias[3..]) > MAX_FORCE_N / 10.0 {
            return bad(
                "ft.bias".into(),
                format!(
                    "more than {MAX_FORCE_N} N or {} N m: the sensor's range is far smaller",
                    MAX_FORCE_N / 10.0
                ),
            );
        }
        Ok(())
    }
}
