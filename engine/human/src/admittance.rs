//! The human-robot admittance interface (Kim et al. 2020, sec. III; docs/spec.md §Admittance): the
//! FT-sensor wrench turned into the desired end-effector motion of conjoined mode.
//!
//! Each tick ([`AdmittanceInterface::step`]):
//! 1. compensate: `w = w_raw - bias - w_weight(R)`, where `w_weight` is the weight of the payload the
//!    sensor carries (default the interface, 0.47 kg) at its centre of mass, in the sensor frame for
//!    the current orientation, and `bias` is set by [`AdmittanceInterface::tare`] (clamp closing);
//! 2. filter: first-order low-pass, `y += (1 - exp(-2 pi f_c dt)) (w - y)`;
//! 3. deadband: force and moment vectors shrink by the deadband (continuous, rotation invariant);
//! 4. move to the EE frame: `f_EE = R f_S`, `m_EE = R m_S + r x (R f_S)` (R, r: `ee_from_sensor`),
//!    then to world-aligned axes at the EE origin;
//! 5. admittance `A_d dv + D_d v = F` per axis at the *centre of compliance* `c` (a point fixed in
//!    the EE frame, by default the FT sensor's origin, where the clamp holds the worker's forearm):
//!    the wrench is moved there, `m_c = m_EE - (R c) x f`, and
//!    `v+ = e^(-dt D/A) v + (1 - e^(-dt D/A)) F / D` per axis; speeds saturated;
//! 6. integrate the centre's desired pose: `p+ = p + v dt`, `R+ = Exp(w dt) R` (exact for a twist
//!    held over the step); the EE's desired pose, twist and acceleration are those of the rigid body
//!    through the centre: `p_EE = p_c - R c`, `v_EE = v_c + w x (p_EE - p_c)`,
//!    `a_EE = a_c + dw x r + w x (w x r)` with `r = p_EE - p_c`.
//!
//! Why the centre of compliance (a deviation from the paper, which applies eq. 8 at the EE): with the
//! admittance at the EE origin, a pure pull at the clamp, 0.21 m from it, is also a moment about the
//! EE (7 N give 1.5 N m), which the rotational admittance (0.1 kg m^2, 0.5 N m s/rad) turns into
//! EE rotation until the worker's forearm resists it with a twist: the walks' peak moment at the
//! clamp is 0.66-1.47 N m at the EE against 0.05-0.45 N m at the clamp (the clamp lets go at
//! 2.1 N m; docs/admittance.md). At the clamp, a pull translates what the worker holds and a twist
//! of the forearm turns it.
//! `ee_from_compliance_centre_xyz_m: (0, 0, 0)` gives the paper's form.
//!
//! The tare (clamp closing) is bounded: a reading that differs from the reference bias (the tare at
//! start-up, nothing attached) by more than a few newtons means the worker already pulls, and is
//! refused (the bias stays) rather than taken as bias, which would shift every later force,
//! the clamp's 36.54 N check included.
//!
//! [`AdmittanceInterface::start`] begins conjoined mode from the current pose with zero velocity (no
//! jump). Nothing here allocates; non-finite input changes nothing and is reported.

use mocaman_robot::Se3;
use mocaman_robot::spatial::rot_about_axis;
use nalgebra::{Matrix3, Vector3, Vector6};
use serde::Deserialize;

/// Settings of the admittance interface. Defaults: docs/spec.md §Interface and §Admittance.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct AdmittanceConfig {
    /// Position of the FT-sensor frame in the EE frame (m). Default (0, -0.21, 0) (docs/spec.md
    /// §Interface).
    pub ee_from_sensor_xyz_m: [f64; 3],
    /// Orientation of the FT-sensor frame in the EE frame, roll-pitch-yaw (rad). Default: parallel.
    pub ee_from_sensor_rpy_rad: [f64; 3],
    /// Mass the sensor carries, compensated in every orientation (kg). Default 0.47 (the interface).
    pub payload_mass_kg: f64,
    /// Its centre of mass in the sensor frame (m). Default (0, 0.105, -0.15): the lumped interface
    /// body of `robots/moca/moca.urdf` seen from the sensor frame.
    pub payload_com_m: [f64; 3],
    /// Gravity in the world frame (m/s^2).
    pub gravity_m_per_s2: [f64; 3],
    /// Low-pass cut-off (Hz). Default 15 Hz: above the 1-2 Hz of guiding motion, below the sensor noise.
    pub filter_cutoff_hz: f64,
    /// Force deadband (N). Default 0.5 N (about 8 counts of the Mini-45's 1/16 N resolution).
    pub deadband_force_n: f64,
    /// Moment deadband (N m). Default 0.02 N m.
    pub deadband_moment_nm: f64,
    /// `A_d` diagonal (kg, kg, kg, kg m^2, kg m^2, kg m^2). Default: the paper's (3, 3, 3, 0.1, 0.1, 0.1).
    pub inertia: [f64; 6],
    /// `D_d` diagonal (N s/m x3, N m s/rad x3). Default: the paper's (20, 20, 20, 0.5, 0.5, 0.5).
    pub damping: [f64; 6],
    /// Saturation of the desired EE speed (m/s). Default 1.0.
    pub max_speed_m_per_s: f64,
    /// Saturation of the desired EE angular speed (rad/s). Default 1.0.
    pub max_angular_speed_rad_per_s: f64,
    /// The centre of compliance in the EE frame (m), where the admittance model applies.
    /// Default: the FT sensor's origin, (0, -0.21, 0) (the clamp); (0, 0, 0) is the paper's EE.
    pub ee_from_compliance_centre_xyz_m: [f64; 3],
    /// The largest force difference a tare may have from the reference bias (N); beyond it, or
    /// beyond `tare_max_moment_nm`, the tare is refused. Default 5 N: a few newtons, several times
    /// a Mini-45's drift over a task, a fraction of a worker's deliberate pull.
    pub tare_max_force_n: f64,
    /// The largest moment difference a tare may have from the reference bias (N m). Default 0.5.
    pub tare_max_moment_nm: f64,
}

impl Default for AdmittanceConfig {
    fn default() -> Self {
        Self {
            ee_from_sensor_xyz_m: [0.0, -0.21, 0.0],
            ee_from_sensor_rpy_rad: [0.0, 0.0, 0.0],
            payload_mass_kg: 0.47,
            payload_com_m: [0.0, 0.105, -0.15],
            gravity_m_per_s2: [0.0, 0.0, -9.81],
            filter_cutoff_hz: 15.0,
            deadband_force_n: 0.5,
            deadband_moment_nm: 0.02,
            inertia: [3.0, 3.0, 3.0, 0.1, 0.1, 0.1],
            damping: [20.0, 20.0, 20.0, 0.5, 0.5, 0.5],
            max_speed_m_per_s: 1.0,
            max_angular_speed_rad_per_s: 1.0,
            ee_from_compliance_centre_xyz_m: [0.0, -0.21, 0.0],
            tare_max_force_n: 5.0,
            tare_max_moment_nm: 0.5,
        }
    }
}

/// A value of [`AdmittanceConfig`] out of range: the field and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("field `{field}`: {message}")]
pub struct AdmittanceConfigError {
    /// The field (`damping[2]`; `offsets` for the offsets, centre of mass and gravity together).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl AdmittanceConfig {
    /// Check every value; the error names the field.
    pub fn validate(&self) -> Result<(), AdmittanceConfigError> {
        let bad = |field: String, message: String| Err(AdmittanceConfigError { field, message });
        let finite = self
            .ee_from_sensor_xyz_m
            .iter()
            .chain(&self.ee_from_sensor_rpy_rad)
            .chain(&self.payload_com_m)
            .chain(&self.gravity_m_per_s2)
            .chain(&self.ee_from_compliance_centre_xyz_m)
            .all(|v| v.is_finite());
        if !finite {
            return bad(
                "offsets".into(),
                "the offsets, the centre of mass and gravity must be finite".into(),
            );
        }
        let checks = [
            ("payload_mass_kg", self.payload_mass_kg, true),
            ("filter_cutoff_hz", self.filter_cutoff_hz, false),
            ("deadband_force_n", self.deadband_force_n, true),
            ("deadband_moment_nm", self.deadband_moment_nm, true),
            ("tare_max_force_n", self.tare_max_force_n, false),
            ("tare_max_moment_nm", self.tare_max_moment_nm, false),
            ("max_speed_m_per_s", self.max_speed_m_per_s, false),
            (
                "max_angular_speed_rad_per_s",
                self.max_angular_speed_rad_per_s,
                false,
            ),
        ];
        for (name, v, zero_ok) in checks {
            if !(v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0))) {
                return bad(name.into(), format!("{v} must be finite and > 0"));
            }
        }
        for i in 0..6 {
            if !(self.inertia[i].is_finite() && self.inertia[i] > 0.0) {
                return bad(format!("inertia[{i}]"), "must be finite and > 0".into());
            }
            if !(self.damping[i].is_finite() && self.damping[i] > 0.0) {
                return bad(format!("damping[{i}]"), "must be finite and > 0".into());
            }
        }
        Ok(())
    }

    /// `ee_from_sensor`.
    pub fn ee_from_sensor(&self) -> Se3 {
        Se3::from_xyz_rpy(
            &Vector3::from(self.ee_from_sensor_xyz_m),
            &Vector3::from(self.ee_from_sensor_rpy_rad),
        )
    }
}

/// Why a step or a tare changed nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AdmittanceFault {
    /// The raw wrench, the pose or dt was not finite (or dt <= 0).
    NonFiniteInput,
    /// The tare differs from the reference bias by more than its bound: the force and moment
    /// differences (N, N m). The bias stays as it was.
    TareRefused {
        /// |force difference| (N).
        force_n: f64,
        /// |moment difference| (N m).
        moment_nm: f64,
    },
}

/// What one step produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdmittanceOutput {
    /// Desired EE pose, `world_from_ee_desired`.
    pub world_from_ee_desired: Se3,
    /// Desired EE twist `[v; w]`, world-aligned at the EE origin (m/s, rad/s).
    pub twist: Vector6<f64>,
    /// Desired EE acceleration `[dv; dw]` (m/s^2, rad/s^2), the feed-forward of the controller.
    pub accel: Vector6<f64>,
    /// Interaction wrench at the sensor frame, bias and payload weight removed, not filtered
    /// `[f; m]` (N, N m): what the supervisor compares with the clamp capacity.
    pub wrench_sensor: Vector6<f64>,
    /// Filtered, dead-banded interaction wrench at the EE origin, world-aligned `[f; m]` (N, N m):
    /// the input of the admittance model.
    pub wrench_ee_world: Vector6<f64>,
}

/// The admittance interface: configuration plus its state (filter, bias, desired motion).
#[derive(Clone, Debug)]
pub struct AdmittanceInterface {
    config: AdmittanceConfig,
    ee_from_sensor: Se3,
    bias: Vector6<f64>,
    filtered: Vector6<f64>,
    filter_primed: bool,
    active: bool,
    output: AdmittanceOutput,
    /// The bias of the reference tare (start-up), against which later tares are bounded.
    reference_bias: Option<Vector6<f64>>,
    /// The centre of compliance in the EE frame (m).
    ee_from_centre: Vector3<f64>,
    /// The centre's desired pose (`world_from_centre_desired`) and twist `[v; w]`, world-aligned.
    world_from_centre_desired: Se3,
    centre_twist: Vector6<f64>,
}

fn split(w: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (
        Vector3::new(w[0], w[1], w[2]),
        Vector3::new(w[3], w[4], w[5]),
    )
}

fn join(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

fn shrink(v: &Vector3<f64>, band: f64) -> Vector3<f64> {
    let n = v.norm();
    if n <= band {
        Vector3::zeros()
    } else {
        v * ((n - band) / n)
    }
}

fn saturate(v: &Vector3<f64>, max: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > max { v * (max / n) } else { *v }
}

/// Re-orthonormalise a rotation (Gram-Schmidt on the columns) against rounding drift.
fn orthonormalize(r: &Matrix3<f64>) -> Matrix3<f64> {
    let x = r.column(0).normalize();
    let y = (r.column(1) - x * x.dot(&r.column(1))).normalize();
    let z = x.cross(&y);
    Matrix3::from_columns(&[x, y, z])
}

impl AdmittanceInterface {
    /// A new interface; `config` must have passed [`AdmittanceConfig::validate`].
    pub fn new(config: AdmittanceConfig) -> Self {
        let ee_from_sensor = config.ee_from_sensor();
        let ee_from_centre = Vector3::from(config.ee_from_compliance_centre_xyz_m);
        Self {
            config,
            ee_from_sensor,
            reference_bias: None,
            ee_from_centre,
            world_from_centre_desired: Se3::identity(),
            centre_twist: Vector6::zeros(),
            bias: Vector6::zeros(),
            filtered: Vector6::zeros(),
            filter_primed: false,
            active: false,
            output: AdmittanceOutput {
                world_from_ee_desired: Se3::identity(),
                twist: Vector6::zeros(),
                accel: Vector6::zeros(),
                wrench_sensor: Vector6::zeros(),
                wrench_ee_world: Vector6::zeros(),
            },
        }
    }

    /// The configuration.
    pub fn config(&self) -> &AdmittanceConfig {
        &self.config
    }

    /// The payload weight as a wrench in the sensor frame `[f; m]` for the sensor orientation
    /// `world_from_sensor_rot`.
    pub fn payload_weight(&self, world_from_sensor_rot: &Matrix3<f64>) -> Vector6<f64> {
        let g = Vector3::from(self.config.gravity_m_per_s2);
        let f = world_from_sensor_rot.tr_mul(&(g * self.config.payload_mass_kg));
        let m = Vector3::from(self.config.payload_com_m).cross(&f);
        join(&f, &m)
    }

    /// The reference tare (start-up, nothing attached): take the current raw reading (the payload
    /// weight removed) as the sensor bias and as the reference later tares are bounded against.
    pub fn tare_reference(
        &mut self,
        raw_sensor: &[f64; 6],
        world_from_ee: &Se3,
    ) -> Result<(), AdmittanceFault> {
        let bias = self.bias_of(raw_sensor, world_from_ee)?;
        self.reference_bias = Some(bias);
        self.set_bias(bias);
        Ok(())
    }

    /// Tare (the clamp closing, before the worker pulls): take the current raw reading (the payload
    /// weight removed) as the sensor bias, if it is within `tare_max_force_n` and
    /// `tare_max_moment_nm` of the reference bias (without a reference it becomes the reference).
    /// A refused or non-finite tare leaves the bias unchanged.
    pub fn tare(
        &mut self,
        raw_sensor: &[f64; 6],
        world_from_ee: &Se3,
    ) -> Result<(), AdmittanceFault> {
        let bias = self.bias_of(raw_sensor, world_from_ee)?;
        let Some(reference) = self.reference_bias else {
            return self.tare_reference(raw_sensor, world_from_ee);
        };
        let (df, dm) = split(&(bias - reference));
        let (force_n, moment_nm) = (df.norm(), dm.norm());
        if force_n > self.config.tare_max_force_n || moment_nm > self.config.tare_max_moment_nm {
            return Err(AdmittanceFault::TareRefused { force_n, moment_nm });
        }
        self.set_bias(bias);
        Ok(())
    }

    /// How far the bias in use is from the reference bias: |force| (N), |moment| (N m).
    pub fn bias_from_reference(&self) -> (f64, f64) {
        let d = self
            .reference_bias
            .map_or(Vector6::zeros(), |r| self.bias - r);
        let (f, m) = split(&d);
        (f.norm(), m.norm())
    }

    fn bias_of(
        &self,
        raw_sensor: &[f64; 6],
        world_from_ee: &Se3,
    ) -> Result<Vector6<f64>, AdmittanceFault> {
        if !(raw_sensor.iter().all(|v| v.is_finite()) && pose_finite(world_from_ee)) {
            return Err(AdmittanceFault::NonFiniteInput);
        }
        let rot = world_from_ee.rot * self.ee_from_sensor.rot;
        Ok(Vector6::from_column_slice(raw_sensor) - self.payload_weight(&rot))
    }

    fn set_bias(&mut self, bias: Vector6<f64>) {
        self.bias = bias;
        self.filtered = Vector6::zeros();
        self.filter_primed = true;
    }

    /// Begin conjoined mode: the desired pose starts at `world_from_ee` with zero velocity.
    pub fn start(&mut self, world_from_ee: &Se3) {
        self.active = true;
        self.output.world_from_ee_desired = *world_from_ee;
        self.output.twist = Vector6::zeros();
        self.output.accel = Vector6::zeros();
        self.world_from_centre_desired = Se3 {
            rot: world_from_ee.rot,
            trans: world_from_ee.trans + world_from_ee.rot * self.ee_from_centre,
        };
        self.centre_twist = Vector6::zeros();
    }

    /// End conjoined mode: the desired velocity drops to zero.
    pub fn stop(&mut self) {
        self.active = false;
        self.output.twist = Vector6::zeros();
        self.output.accel = Vector6::zeros();
        self.centre_twist = Vector6::zeros();
    }

    /// True between [`Self::start`] and [`Self::stop`].
    pub fn is_active(&self) -> bool {
        self.active
    }

    /// The last output.
    pub fn output(&self) -> &AdmittanceOutput {
        &self.output
    }

    /// One tick: `raw_sensor` `[f; m]` in the sensor frame (N, N m), the measured `world_from_ee`,
    /// `dt_s` > 0. While inactive, only the wrenches are updated and the desired pose follows the
    /// measured one.
    pub fn step(
        &mut self,
        raw_sensor: &[f64; 6],
        world_from_ee: &Se3,
        dt_s: f64,
    ) -> Result<&AdmittanceOutput, AdmittanceFault> {
        if !(raw_sensor.iter().all(|v| v.is_finite())
            && pose_finite(world_from_ee)
            && dt_s.is_finite()
            && dt_s > 0.0)
        {
            return Err(AdmittanceFault::NonFiniteInput);
        }
        let c = &self.config;
        let rot_ws = world_from_ee.rot * self.ee_from_sensor.rot;
        let w = Vector6::from_column_slice(raw_sensor) - self.bias - self.payload_weight(&rot_ws);
        self.output.wrench_sensor = w;
        if self.filter_primed {
            let alpha = 1.0 - (-2.0 * std::f64::consts::PI * c.filter_cutoff_hz * dt_s).exp();
            self.filtered += (w - self.filtered) * alpha;
        } else {
            self.filtered = w;
            self.filter_primed = true;
        }
        let (f_s, m_s) = split(&self.filtered);
        let (f_s, m_s) = (
            shrink(&f_s, c.deadband_force_n),
            shrink(&m_s, c.deadband_moment_nm),
        );
        let f_e = self.ee_from_sensor.rot * f_s;
        let m_e = self.ee_from_sensor.rot * m_s + self.ee_from_sensor.trans.cross(&f_e);
        let wrench = join(&(world_from_ee.rot * f_e), &(world_from_ee.rot * m_e));
        self.output.wrench_ee_world = wrench;
        if !self.active {
            self.output.world_from_ee_desired = *world_from_ee;
            return Ok(&self.output);
        }
        // The wrench about the centre of compliance (world-aligned).
        let (f_w, m_w) = split(&wrench);
        let m_c = m_w - (world_from_ee.rot * self.ee_from_centre).cross(&f_w);
        let wrench_c = join(&f_w, &m_c);
        let mut v = self.centre_twist;
        for i in 0..6 {
            let decay = (-dt_s * c.damping[i] / c.inertia[i]).exp();
            v[i] = decay * v[i] + (1.0 - decay) * wrench_c[i] / c.damping[i];
        }
        let (lin, ang) = split(&v);
        let (lin, ang) = (
            saturate(&lin, c.max_speed_m_per_s),
            saturate(&ang, c.max_angular_speed_rad_per_s),
        );
        self.centre_twist = join(&lin, &ang);
        let mut acc = Vector6::zeros();
        for i in 0..6 {
            acc[i] = (wrench_c[i] - c.damping[i] * self.centre_twist[i]) / c.inertia[i];
        }
        let pose = &mut self.world_from_centre_desired;
        pose.trans += lin * dt_s;
        let angle = ang.norm() * dt_s;
        if angle > 0.0 {
            pose.rot = orthonormalize(&(rot_about_axis(&(ang / ang.norm()), angle) * pose.rot));
        }
        // The EE moves with the centre as one rigid body.
        let r = -(pose.rot * self.ee_from_centre);
        let (a_lin, a_ang) = split(&acc);
        self.output.world_from_ee_desired = Se3 {
            rot: pose.rot,
            trans: pose.trans + r,
        };
        self.output.twist = join(&(lin + ang.cross(&r)), &ang);
        self.output.accel = join(
            &(a_lin + a_ang.cross(&r) + ang.cross(&ang.cross(&r))),
            &a_ang,
        );
        Ok(&self.output)
    }
}

fn pose_finite(x: &Se3) -> bool {
    x.rot.iter().chain(x.trans.iter()).all(|v| v.is_finite())
}
