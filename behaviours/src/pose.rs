//! Blackboard poses and rigid transforms.

use mocaman_robot::Se3;
use mocaman_tree::PoseValue;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// `world_from_x` of a blackboard pose (the quaternion is normalised; None when not finite or zero).
pub fn se3_from_pose(p: &PoseValue) -> Option<Se3> {
    let [w, x, y, z] = p.quat_wxyz;
    if !p
        .xyz_m
        .iter()
        .chain(p.quat_wxyz.iter())
        .all(|v| v.is_finite())
    {
        return None;
    }
    let q = Quaternion::new(w, x, y, z);
    if q.norm() < 1e-9 {
        return None;
    }
    let r = UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .into_inner();
    Some(Se3 {
        rot: r,
        trans: Vector3::new(p.xyz_m[0], p.xyz_m[1], p.xyz_m[2]),
    })
}

/// The blackboard pose of `world_from_x`.
pub fn pose_from_se3(t: &Se3) -> PoseValue {
    let q = UnitQuaternion::from_matrix(&t.rot);
    PoseValue {
        xyz_m: [t.trans.x, t.trans.y, t.trans.z],
        quat_wxyz: [q.w, q.i, q.j, q.k],
    }
}
