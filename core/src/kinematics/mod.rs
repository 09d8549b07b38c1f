//! Kinematics of a 6-DOF serial arm built from a URDF.
//!
//! [`Chain`] is read from a URDF with `urdf-rs` between a chosen base frame (default `base`,
//! the YRC1000micro robot frame) and tip frame (default `tool0`). No kinematic number is
//! written in Rust: origins, axes and limits all come from the file.
//!
//! The hot path ([`Chain::forward`], [`Chain::jacobian`], [`Chain::forward_and_jacobian`])
//! uses fixed-size nalgebra types only and never allocates.
//!
//! Also here: [`orientation_error`] (the rotation-vector orientation error of the DIK law,
//! `e = [p_d - p; orientation_error(R_d, R)]`), the tool-down orientation
//! ([`tool_down_rotation`], [`tool_down_pose`]) and numeric inverse kinematics ([`ik`]).

mod chain;
pub mod dls;
mod error;
mod ik;
mod joints;
mod orientation;
mod urdf;
pub(crate) use urdf::{joint_kind, pose_from_urdf};

pub use chain::{Chain, JointLimit, DEFAULT_BASE_FRAME, DEFAULT_TIP_FRAME, MOTOMINI_URDF};
pub use dls::{damped_least_squares, DlsError};
pub use error::{JointProblem, KinematicsError};
pub use ik::{ik, IkError, IkOptions, IkSolution};
pub use joints::{joint_vector_by_name, JointNamesError};
pub use orientation::{
    orientation_error, rotation_vector, tool_down_pose, tool_down_pose_with_yaw, tool_down_rotation, AsRotationMatrix,
};

use nalgebra::{IsometryMatrix3, Matrix6, Vector6};

/// Number of joints of the arm.
pub const DOF: usize = 6;

/// Joint positions (rad) or velocities (rad/s), in URDF chain order.
pub type JointVector = Vector6<f64>;

/// 6x6 geometric Jacobian: rows 0-2 linear velocity (m/s), rows 3-5 angular velocity (rad/s),
/// both expressed in the base frame, for the tip frame's origin.
pub type Jacobian = Matrix6<f64>;

/// Rigid transform with a rotation-matrix rotation (no quaternion normalisation on the hot path).
pub type Pose = IsometryMatrix3<f64>;
