//! The immutable robot description (Pinocchio's `Model`): a kinematic tree of 1-DoF joints with the
//! rigid bodies they carry, and named frames.
//!
//! Indexing follows Pinocchio: joint 0 is the universe (the fixed world), joints `1..=nv` are the
//! movable joints in depth-first order (every parent before its children), and joint `i` drives the
//! generalised velocity `qd[i - 1]`. Every joint is one-dimensional, so `nq == nv`: a continuous joint
//! is an unbounded angle (Pinocchio stores it as (cos, sin), nq = 2; the cross-check converts).
//! Fixed URDF joints are merged: their child's inertia is added to the moving parent body and their
//! links become frames, as Pinocchio does.

use crate::error::ModelError;
use crate::spatial::{Inertia, Motion, Se3, rot_about_axis};
use nalgebra::{Matrix3, Vector3};

/// The kind of a movable joint; the axis is a unit vector in the joint frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis (revolute or continuous URDF joint), q in rad.
    Revolute,
    /// Translation along the axis, q in m.
    Prismatic,
}

/// An axis aligned with a coordinate axis gets a cheaper joint transform.
#[derive(Clone, Copy, Debug, PartialEq)]
enum AxisShape {
    X,
    Y,
    Z,
    Other,
}

/// Position, velocity and effort limits of one joint (from the URDF `<limit>`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m); `-inf` for a continuous joint.
    pub lower: f64,
    /// Upper position limit (rad or m); `+inf` for a continuous joint.
    pub upper: f64,
    /// Speed limit (rad/s or m/s); `+inf` when not given.
    pub velocity: f64,
    /// Effort limit (N m or N); `+inf` when not given.
    pub effort: f64,
}

impl JointLimits {
    /// No limits at all.
    pub fn unlimited() -> Self {
        Self {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity: f64::INFINITY,
            effort: f64::INFINITY,
        }
    }
}

/// One movable joint.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Name (from the URDF, or from the base configuration).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    axis_shape: AxisShape,
    /// Index of the parent joint (0 = universe).
    pub parent: usize,
    /// Placement of this joint's frame in its parent joint's frame at q = 0 (`parent_from_joint`).
    pub parent_from_joint: Se3,
    /// Limits.
    pub limits: JointLimits,
    /// True for a URDF `continuous` joint or the base yaw (no position limit).
    pub continuous: bool,
}

impl Joint {
    /// A new joint; `axis` need not be normalised but must not be zero.
    pub fn new(
        name: &str,
        kind: JointKind,
        axis: Vector3<f64>,
        parent: usize,
        parent_from_joint: Se3,
        limits: JointLimits,
        continuous: bool,
    ) -> Option<Self> {
        let norm = axis.norm();
        if !(norm.is_finite() && norm > 1e-12) {
            return None;
        }
        let axis = axis / norm;
        let axis_shape = if axis == Vector3::x() {
            AxisShape::X
        } else if axis == Vector3::y() {
            AxisShape::Y
        } else if axis == Vector3::z() {
            AxisShape::Z
        } else {
            AxisShape::Other
        };
        Some(Self {
            name: name.to_string(),
            kind,
            axis,
            axis_shape,
            parent,
            parent_from_joint,
            limits,
            continuous,
        })
    }

    /// The motion subspace `S` (6x1) in the joint frame: `[0; axis]` or `[axis; 0]`.
    #[inline]
    pub fn motion_subspace(&self) -> Motion {
        match self.kind {
            JointKind::Revolute => Motion {
                lin: Vector3::zeros(),
                ang: self.axis,
            },
            JointKind::Prismatic => Motion {
                lin: self.axis,
                ang: Vector3::zeros(),
            },
        }
    }

    /// `S^T f` for a force in the joint frame (N m or N).
    #[inline]
    pub fn project_force(&self, f: &crate::spatial::Force) -> f64 {
        match self.kind {
            JointKind::Revolute => self.axis.dot(&f.ang),
            JointKind::Prismatic => self.axis.dot(&f.lin),
        }
    }

    /// The joint's own motion `joint_at_0_from_joint_at_q` for coordinate `q` (rad or m).
    #[inline]
    pub fn joint_transform(&self, q: f64) -> Se3 {
        match self.kind {
            JointKind::Revolute => {
                let rot = match self.axis_shape {
                    AxisShape::X | AxisShape::Y | AxisShape::Z => {
                        let (s, c) = q.sin_cos();
                        match self.axis_shape {
                            AxisShape::X => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
                            AxisShape::Y => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
                            _ => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
                        }
                    }
                    AxisShape::Other => rot_about_axis(&self.axis, q),
                };
                Se3 {
                    rot,
                    trans: Vector3::zeros(),
                }
            }
            JointKind::Prismatic => Se3 {
                rot: Matrix3::identity(),
                trans: self.axis * q,
            },
        }
    }
}

/// What a frame marks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// A URDF link (or the configured mobile-base link).
    Link,
    /// A movable joint's own frame.
    Joint,
    /// A URDF fixed joint.
    FixedJoint,
}

/// A named frame rigidly attached to a joint.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Unique name.
    pub name: String,
    /// The joint that carries it (0 = universe).
    pub parent_joint: usize,
    /// Its placement in the parent joint's frame (`joint_from_frame`).
    pub joint_from_frame: Se3,
    /// What it marks.
    pub kind: FrameKind,
}

/// The robot description. Built once (from URDF, see [`crate::urdf`]); never changed by algorithms.
#[derive(Clone, Debug)]
pub struct Model {
    /// Robot name.
    pub name: String,
    /// Joints; index 0 is the universe placeholder.
    pub joints: Vec<Joint>,
    /// The body carried by each joint, in that joint's frame; index 0 is the fixed world's (unused).
    pub bodies: Vec<Inertia>,
    /// Named frames.
    pub frames: Vec<Frame>,
    /// Gravity in the world frame (m/s^2).
    pub gravity: Vector3<f64>,
    /// Non-fatal remarks made while loading (e.g. an ignored `<mimic>`).
    pub warnings: Vec<String>,
}

impl Model {
    /// Number of generalised velocities (= coordinates).
    pub fn nv(&self) -> usize {
        self.joints.len() - 1
    }

    /// Names of the movable joints in `q` order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints[1..].iter().map(|j| j.name.as_str()).collect()
    }

    /// Index of the frame called `name`, or an error that suggests the nearest names.
    pub fn frame_id(&self, name: &str) -> Result<usize, ModelError> {
        if let Some(i) = self.frames.iter().position(|f| f.name == name) {
            return Ok(i);
        }
        let mut names: Vec<(usize, &str)> = self
            .frames
            .iter()
            .map(|f| (edit_distance(&f.name, name), f.name.as_str()))
            .collect();
        names.sort();
        Err(ModelError::UnknownFrame {
            name: name.to_string(),
            suggestions: names.iter().take(3).map(|(_, n)| n.to_string()).collect(),
        })
    }

    /// Total mass of the moving bodies (kg).
    pub fn total_mass(&self) -> f64 {
        self.bodies[1..].iter().map(|b| b.mass).sum()
    }

    /// Check that every joint moves some inertia, so that M is positive definite.
    pub(crate) fn check_subtree_inertia(&self) -> Result<(), ModelError> {
        let n = self.nv();
        let mut composite = self.bodies.clone();
        for i in (1..=n).rev() {
            let j = &self.joints[i];
            let s = j.motion_subspace();
            let inertia_about_axis = s.dot_force(&composite[i].mul_motion(&s));
            if inertia_about_axis.is_nan() || inertia_about_axis <= 1e-12 {
                return Err(ModelError::MasslessSubtree {
                    joint: j.name.clone(),
                });
            }
            if j.parent > 0 {
                let moved = j.parent_from_joint.act_inertia(&composite[i]);
                composite[j.parent] = composite[j.parent].add(&moved);
            }
        }
        Ok(())
    }
}

/// Levenshtein distance, for "did you mean" suggestions.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}
