//! The frame Jacobian: `[v; w] = J qd`, with `v` the velocity of the frame origin and `w` the angular
//! velocity, both in world-aligned axes (Pinocchio's `LOCAL_WORLD_ALIGNED`).
//!
//! Column of joint i: revolute `[a x (p_f - p_i); a]`, prismatic `[a; 0]`, with `a` the joint axis
//! and `p_i` its origin in the world (Siciliano et al., "Robotics", 2009, eq. 3.30).

use crate::data::Data;
use crate::model::{JointKind, Model};

/// Frame Jacobian (6 x nv) of frame `frame_id`, after [`crate::forward_kinematics`]; written to
/// `data.frame_jacobian`. Also updates `data.world_from_frame[frame_id]`.
pub fn frame_jacobian(model: &Model, data: &mut Data, frame_id: usize) {
    let world_from_frame = crate::forward_kinematics::update_frame_placement(model, data, frame_id);
    let p_f = world_from_frame.trans;
    data.frame_jacobian.fill(0.0);
    let mut i = model.frames[frame_id].parent_joint;
    while i > 0 {
        let j = &model.joints[i];
        let o = &data.world_from_joint[i];
        let axis = o.rot * j.axis;
        let mut col = data.frame_jacobian.column_mut(i - 1);
        match j.kind {
            JointKind::Revolute => {
                let lin = axis.cross(&(p_f - o.trans));
                col[0] = lin.x;
                col[1] = lin.y;
                col[2] = lin.z;
                col[3] = axis.x;
                col[4] = axis.y;
                col[5] = axis.z;
            }
            JointKind::Prismatic => {
                col[0] = axis.x;
                col[1] = axis.y;
                col[2] = axis.z;
            }
        }
        i = j.parent;
    }
}
