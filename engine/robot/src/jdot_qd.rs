//! The classical acceleration drift `Jdot qd` of a frame: the acceleration of the frame origin and the
//! angular acceleration, world-aligned, when `qdd = 0` (so that `xdd = J qdd + Jdot qd`).
//!
//! From the spatial acceleration `a` and velocity `v` of the frame (in the frame): classical linear
//! acceleration `a_lin + w x v_lin` (Featherstone 2008, sec. 2.11), rotated to world axes. Matches
//! Pinocchio's `getFrameClassicalAcceleration(.., LOCAL_WORLD_ALIGNED)` after
//! `forwardKinematics(q, qd, 0)`.

use crate::data::Data;
use crate::model::Model;
use nalgebra::Vector6;

/// `Jdot qd` (6, `[m/s^2; rad/s^2]`, world-aligned at the frame origin) of frame `frame_id`.
///
/// Requires [`crate::forward_kinematics_second_order`] with `qdd = None` (zero) first.
pub fn frame_jdot_qd(model: &Model, data: &Data, frame_id: usize) -> Vector6<f64> {
    let f = &model.frames[frame_id];
    let joint_from_frame = &f.joint_from_frame;
    let v = joint_from_frame.act_inv_motion(&data.v[f.parent_joint]);
    let a = joint_from_frame.act_inv_motion(&data.a[f.parent_joint]);
    let rot = data.world_from_joint[f.parent_joint].rot * joint_from_frame.rot;
    let lin = rot * (a.lin + v.ang.cross(&v.lin));
    let ang = rot * a.ang;
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}
