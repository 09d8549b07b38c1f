//! # The robot: the MotoMINI's description as the rest of the crate names it
//!
//! The joint names the controller reports and the paper's start pose. The kinematic chain and
//! its limits come from the URDF (`kinematics::Chain`); these are the facts that are not in it.

use crate::kinematics::JointVector;

/// The joint names MotoROS reports for a MotoMINI (`controller_joint_names`), in chain order.
pub const MOTOMINI_JOINT_NAMES: [&str; 6] =
    ["joint_1_s", "joint_2_l", "joint_3_u", "joint_4_r", "joint_5_b", "joint_6_t"];

/// The paper's start pose as joint values (rad): tool0 at (0.207, 0.1, 0.015) m in `base` with
/// the tool's z axis pointing straight down and its x axis along +x of `base`
/// (`kinematics::tool_down_pose`). Computed with `kinematics::ik` from q = 0 on the bundled
/// URDF (joint 4's 4e-15 rad rounded to 0); `config/mock_driver.yaml` holds the same numbers (a test checks both and the FK).
pub const PAPER_START_Q_RAD: [f64; 6] =
    [0.4500297738086902, 0.4612176557953227, -0.13579926600132586, 0.0, 0.5970169217966892, -0.4500297738086963];

/// [`PAPER_START_Q_RAD`] as a [`JointVector`].
pub fn paper_start_q() -> JointVector {
    JointVector::from_row_slice(&PAPER_START_Q_RAD)
}
