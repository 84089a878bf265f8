//! The MOCA robot model and its rigid-body algorithms.
//!
//! Model/Data split as in Pinocchio: [`Model`] is the immutable description built once from URDF
//! ([`urdf`]) and configuration ([`config`]); [`Data`] is the preallocated workspace. Algorithms have
//! the form `algo(&model, &mut data, inputs)`, one file each, are named as in the literature and never
//! allocate. Conventions: spatial vectors `[linear; angular]`, SI units, q in the model's joint order.

pub mod aba;
pub mod config;
pub mod crba;
pub mod data;
pub mod error;
pub mod forward_kinematics;
pub mod frame_jacobian;
pub mod integrate;
pub mod jdot_qd;
pub mod model;
pub mod rnea;
pub mod spatial;
pub mod urdf;

pub use aba::aba;
pub use config::RobotConfig;
pub use crba::crba;
pub use data::Data;
pub use error::{Location, ModelError, UrdfError, UrdfProblem};
pub use forward_kinematics::{
    forward_kinematics, forward_kinematics_second_order, frame_velocity, update_frame_placement,
    update_frame_placements,
};
pub use frame_jacobian::frame_jacobian;
pub use integrate::integrate;
pub use jdot_qd::frame_jdot_qd;
pub use model::{Frame, FrameKind, Joint, JointKind, JointLimits, Model};
pub use rnea::{generalized_gravity, nonlinear_effects, rnea};
pub use spatial::{Force, Inertia, Motion, Se3};
pub use urdf::{MAX_URDF_BYTES, load_urdf_file, model_from_urdf_str};
