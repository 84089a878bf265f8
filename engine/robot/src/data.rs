//! The preallocated workspace of the algorithms (Pinocchio's `Data`). Built once per [`Model`];
//! algorithms write their results here and never allocate.

use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion, Se3};
use nalgebra::{DMatrix, DVector, Matrix6, Matrix6xX, Vector6};

/// Results and scratch space, sized for one model. Vectors indexed by joint have `nv + 1` entries
/// (entry 0 is the universe); by frame, one entry per model frame.
#[derive(Clone, Debug)]
pub struct Data {
    /// `parent_from_joint` at the current q, per joint.
    pub parent_from_joint: Vec<Se3>,
    /// `world_from_joint`, per joint.
    pub world_from_joint: Vec<Se3>,
    /// `world_from_frame`, per frame (filled by [`crate::update_frame_placement`]).
    pub world_from_frame: Vec<Se3>,
    /// Spatial velocity of each joint frame, in that frame (m/s, rad/s).
    pub v: Vec<Motion>,
    /// Spatial acceleration of each joint frame, in that frame, without gravity (m/s^2, rad/s^2),
    /// from [`crate::forward_kinematics_second_order`].
    pub a: Vec<Motion>,
    /// Scratch: accelerations including the gravity offset (RNEA, ABA).
    pub(crate) a_gf: Vec<Motion>,
    /// Scratch: body forces (RNEA).
    pub(crate) f: Vec<Force>,
    /// Scratch: composite rigid-body inertias (CRBA).
    pub(crate) ycrb: Vec<Inertia>,
    /// Scratch for ABA: articulated inertias, bias forces, `U = IA S`, `D = S^T U`, `u`, `c = v x S qd`.
    pub(crate) aba_ia: Vec<Matrix6<f64>>,
    pub(crate) aba_pa: Vec<Vector6<f64>>,
    pub(crate) aba_u: Vec<Vector6<f64>>,
    pub(crate) aba_d: Vec<f64>,
    pub(crate) aba_uu: Vec<f64>,
    pub(crate) aba_c: Vec<Motion>,
    /// Joint-space inertia matrix M (nv x nv, kg m^2 / kg), symmetric, from [`crate::crba`].
    pub mass_matrix: DMatrix<f64>,
    /// Joint torques/forces from [`crate::rnea`] and its variants (N m or N).
    pub tau: DVector<f64>,
    /// Joint accelerations from [`crate::aba`] (rad/s^2 or m/s^2).
    pub qdd: DVector<f64>,
    /// Frame Jacobian (6 x nv), rows `[v; w]`, world-aligned axes at the frame origin,
    /// from [`crate::frame_jacobian`].
    pub frame_jacobian: Matrix6xX<f64>,
}

impl Data {
    /// Allocate a workspace for `model`.
    pub fn new(model: &Model) -> Self {
        let nj = model.joints.len();
        let nv = model.nv();
        Self {
            parent_from_joint: vec![Se3::identity(); nj],
            world_from_joint: vec![Se3::identity(); nj],
            world_from_frame: vec![Se3::identity(); model.frames.len()],
            v: vec![Motion::zero(); nj],
            a: vec![Motion::zero(); nj],
            a_gf: vec![Motion::zero(); nj],
            f: vec![Force::zero(); nj],
            ycrb: vec![Inertia::zero(); nj],
            aba_ia: vec![Matrix6::zeros(); nj],
            aba_pa: vec![Vector6::zeros(); nj],
            aba_u: vec![Vector6::zeros(); nj],
            aba_d: vec![0.0; nj],
            aba_uu: vec![0.0; nj],
            aba_c: vec![Motion::zero(); nj],
            mass_matrix: DMatrix::zeros(nv, nv),
            tau: DVector::zeros(nv),
            qdd: DVector::zeros(nv),
            frame_jacobian: Matrix6xX::zeros(nv),
        }
    }
}
