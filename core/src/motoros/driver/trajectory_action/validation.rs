//! The action server's own checks before a goal is accepted (feedback received, points given,
//! the controller's joint names in some order), and the trajectory in controller joint order.

use super::{error_code, TrajectoryAction};
use crate::kinematics::{JointVector, DOF};
use crate::motoros::driver::trajectory::{joint_order, reorder, JointNamesError, Trajectory, TrajectoryPoint};

impl TrajectoryAction {
    /// The action server's own checks before a goal is accepted: the trajectory in controller
    /// joint order, or Err(error code, text).
    pub(super) fn check_goal(&self, traj: &Trajectory) -> Result<Trajectory, (i32, String)> {
        if self.feedback.is_none() {
            return Err((error_code::INVALID_GOAL, "Waiting for (initialization) feedback".into()));
        }
        if traj.points.is_empty() {
            return Err((error_code::INVALID_GOAL, "Empty trajectory".into()));
        }
        controller_order(traj, &self.config.joint_names)
            .map_err(|e| (error_code::INVALID_JOINTS, format!("Joint names do not match: {e}")))
    }
}

/// `traj` with its joints in controller order: names replaced, and every positions / velocities
/// vector of `DOF` values reordered (other lengths are left for the driver's validation to refuse).
pub fn controller_order(traj: &Trajectory, controller: &[String; DOF]) -> Result<Trajectory, JointNamesError> {
    let order = joint_order(&traj.joint_names, controller)?;
    let pick = |v: &Vec<f64>| reorder(v, &order).map(|x| x.as_slice().to_vec()).unwrap_or_else(|| v.clone());
    Ok(Trajectory {
        joint_names: controller.to_vec(),
        points: traj
            .points
            .iter()
            .map(|p| TrajectoryPoint {
                positions: pick(&p.positions),
                velocities: pick(&p.velocities),
                time_from_start_s: p.time_from_start_s,
            })
            .collect(),
    })
}

/// `DOF` finite values as a vector, else None.
pub(super) fn finite_vector(v: &[f64]) -> Option<JointVector> {
    (v.len() == DOF && v.iter().all(|x| x.is_finite())).then(|| JointVector::from_row_slice(v))
}
