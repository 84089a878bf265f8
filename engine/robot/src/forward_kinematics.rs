//! Forward kinematics: joint placements, and optionally joint velocities and accelerations.
//!
//! Featherstone 2008, sec. 4.2 (the forward pass of RNEA without forces).

use crate::data::Data;
use crate::model::Model;
use crate::spatial::Motion;

/// Place joint `i` (>= 1) at coordinate `qi`: writes `data.parent_from_joint[i]` and
/// `data.world_from_joint[i]` (the parent must be placed already) and returns `parent_from_joint`.
/// The first step of every algorithm's forward pass.
#[inline]
pub(crate) fn place_joint(
    model: &Model,
    data: &mut Data,
    i: usize,
    qi: f64,
) -> crate::spatial::Se3 {
    let j = &model.joints[i];
    let li = j.parent_from_joint.mul(&j.joint_transform(qi));
    data.parent_from_joint[i] = li;
    data.world_from_joint[i] = data.world_from_joint[j.parent].mul(&li);
    li
}

/// Joint placements for configuration `q` (nv, rad or m).
///
/// Writes `data.parent_from_joint` and `data.world_from_joint`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    for i in 1..model.joints.len() {
        place_joint(model, data, i, q[i - 1]);
    }
}

/// Joint placements, velocities and accelerations for `q`, `qd` (rad/s or m/s) and `qdd`
/// (rad/s^2 or m/s^2; `None` = zero, which gives the drift terms used by `Jdot qd`).
///
/// Writes `data.parent_from_joint`, `data.world_from_joint`, and `data.v`, `data.a` (each joint's
/// spatial velocity and acceleration in its own frame; `a` excludes gravity).
pub fn forward_kinematics_second_order(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: Option<&[f64]>,
) {
    data.v[0] = Motion::zero();
    data.a[0] = Motion::zero();
    for i in 1..model.joints.len() {
        let j = &model.joints[i];
        let li = place_joint(model, data, i, q[i - 1]);
        let s = j.motion_subspace();
        let vj = s.scale(qd[i - 1]);
        let v = li.act_inv_motion(&data.v[j.parent]).add(&vj);
        let mut a = li
            .act_inv_motion(&data.a[j.parent])
            .add(&v.cross_motion(&vj));
        if let Some(qdd) = qdd {
            a = a.add(&s.scale(qdd[i - 1]));
        }
        data.v[i] = v;
        data.a[i] = a;
    }
}

/// `world_from_frame` of frame `frame_id`, after [`forward_kinematics`]. Also stored in
/// `data.world_from_frame[frame_id]`.
pub fn update_frame_placement(
    model: &Model,
    data: &mut Data,
    frame_id: usize,
) -> crate::spatial::Se3 {
    let f = &model.frames[frame_id];
    let o = data.world_from_joint[f.parent_joint].mul(&f.joint_from_frame);
    data.world_from_frame[frame_id] = o;
    o
}

/// The twist of frame `frame_id` after [`forward_kinematics_second_order`]: the linear velocity
/// of its origin (m/s) and its angular velocity (rad/s), both in world-aligned axes (Pinocchio's
/// `getFrameVelocity(.., LOCAL_WORLD_ALIGNED)`; equal to `J qd` of [`crate::frame_jacobian`]).
/// Also updates `data.world_from_frame[frame_id]`. Allocation-free.
pub fn frame_velocity(model: &Model, data: &mut Data, frame_id: usize) -> Motion {
    let f = &model.frames[frame_id];
    let in_frame = f.joint_from_frame.act_inv_motion(&data.v[f.parent_joint]);
    let world_from_frame = update_frame_placement(model, data, frame_id);
    Motion {
        lin: world_from_frame.rot * in_frame.lin,
        ang: world_from_frame.rot * in_frame.ang,
    }
}

/// All frame placements, after [`forward_kinematics`].
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for i in 0..model.frames.len() {
        update_frame_placement(model, data, i);
    }
}
