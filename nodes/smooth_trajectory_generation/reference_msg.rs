//! The `reference` message as the library's types: the `Reference` (with its orientation
//! track), the data file's path points and lines, the held tool orientation.

use motomini_dik::datafile::PathPoint;
use motomini_dik::dik::checks::retime;
use motomini_dik::kinematics::JointVector;
use motomini_dik::reference::{OrientationSample, Reference, ReferenceSample};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use rosrust_msg::geometry_msgs::Quaternion as QuaternionMsg;
use rosrust_msg::motomini_dik::Reference as ReferenceMsg;

use crate::Node;

/// A message quaternion as a unit quaternion (normalised; a zero or non-finite one is an error).
fn unit_quaternion(o: &QuaternionMsg) -> Option<UnitQuaternion<f64>> {
    let q = Quaternion::new(o.w, o.x, o.y, o.z);
    let n = q.norm();
    (n.is_finite() && n > 0.5).then(|| UnitQuaternion::from_quaternion(q))
}

/// The Reference (with its orientation track when `per_point_orientation`) from the message.
pub fn reference_from_msg(msg: &ReferenceMsg) -> Result<Reference, String> {
    let samples = msg
        .points
        .iter()
        .map(|p| ReferenceSample {
            time_s: p.time_from_start_s,
            position_m: Vector3::new(p.position.x, p.position.y, p.position.z),
            velocity_m_s: Vector3::new(p.velocity.x, p.velocity.y, p.velocity.z),
        })
        .collect();
    let lines: Vec<usize> = msg.path_lines.iter().map(|&l| l as usize).collect();
    let mut reference = Reference::from_samples(msg.period_s, msg.duration_s, samples)
        .map_err(|e| format!("reference from {}: {e}", msg.path_file))?;
    if msg.per_point_orientation {
        if msg.hold_current_orientation {
            return Err(format!("reference from {}: per_point_orientation and hold_current_orientation are both set: one orientation rule only", msg.path_file));
        }
        let mut track = Vec::with_capacity(msg.points.len());
        for (k, p) in msg.points.iter().enumerate() {
            let rotation = unit_quaternion(&p.orientation).ok_or_else(|| {
                format!(
                    "reference from {}: point {k}: orientation ({}, {}, {}, {}) is not a rotation (zero or not finite)",
                    msg.path_file, p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w
                )
            })?;
            track.push(OrientationSample {
                rotation,
                angular_velocity_rad_s: Vector3::new(p.angular_velocity.x, p.angular_velocity.y, p.angular_velocity.z),
            });
        }
        reference = reference.with_orientations(track).map_err(|e| format!("reference from {}: {e}", msg.path_file))?;
        if !(msg.path_orientations.is_empty() || msg.path_orientations.len() == msg.path_points.len()) {
            return Err(format!(
                "reference from {}: {} path_orientations for {} path_points",
                msg.path_file,
                msg.path_orientations.len(),
                msg.path_points.len()
            ));
        }
        if let Some(i) = msg.path_orientations.iter().position(|o| unit_quaternion(o).is_none()) {
            return Err(format!(
                "reference from {}: path point {i}: orientation is not a rotation (zero or not finite)",
                msg.path_file
            ));
        }
    }
    if msg.path_times_s.is_empty() {
        return Ok(reference);
    }
    reference.with_path(&msg.path_times_s, &lines).map_err(|e| format!("reference from {}: {e}", msg.path_file))
}

/// Path points and the data-file line of each (0: the approach's).
pub type PathWithLines = (Vec<PathPoint>, Vec<usize>);

/// The data file's path points and lines as the message carries them (`dik::checks::retime`'s rule).
pub fn msg_path(msg: &ReferenceMsg, period_s: f64) -> PathWithLines {
    let positions: Vec<Vector3<f64>> = msg.path_points.iter().map(|q| Vector3::new(q.x, q.y, q.z)).collect();
    let rotations: Option<Vec<UnitQuaternion<f64>>> = (msg.per_point_orientation
        && msg.path_orientations.len() == positions.len())
    .then(|| msg.path_orientations.iter().filter_map(unit_quaternion).collect());
    let points = retime::path_points_from(&positions, &msg.path_times_s, rotations.as_deref(), period_s);
    let mut lines: Vec<usize> = msg.path_lines.iter().map(|&l| l as usize).collect();
    if lines.len() != points.len() {
        lines = (1..=points.len()).collect();
    }
    (points, lines)
}

impl Node {
    /// The held R_d: the arm's (`hold_current_orientation`) or the message's `orientation`; with
    /// `per_point_orientation`, the first point's (the loop follows the track, not this).
    pub fn desired_rotation(&self, msg: &ReferenceMsg) -> Matrix3<f64> {
        if msg.per_point_orientation {
            if let Some(q) = msg.points.first().and_then(|p| unit_quaternion(&p.orientation)) {
                return *q.to_rotation_matrix().matrix();
            }
        }
        if msg.hold_current_orientation {
            let q = self.shared.lock().unwrap().feedback.joint.map(|j| j.q).unwrap_or_else(JointVector::zeros);
            return *self.chain.forward(&q).rotation.matrix();
        }
        let o = &msg.orientation;
        *UnitQuaternion::from_quaternion(Quaternion::new(o.w, o.x, o.y, o.z)).to_rotation_matrix().matrix()
    }
}
