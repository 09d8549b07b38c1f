//! Position mode (paper Fig. 13, the traditional route): every data-file point becomes its own
//! `joint_path_command` from where the controller's command stands to the point's IK solution,
//! with zero velocity at both ends, awaited until the arm is there and at rest. The rules of one
//! such move, without ROS; the node sends and awaits.

use nalgebra::{Matrix3, Rotation3, Translation3, Vector3};

use crate::kinematics::{ik, Chain, IkError, IkOptions, JointVector, Pose, DOF};

/// Shortest move duration (s): a point the arm is nearly at still gets a real trajectory.
pub const MIN_MOVE_S: f64 = 0.05;
/// Duration of the move to the path's first point (s) when it has no planned Δt: the arm is
/// usually there already (then the move is skipped), else the speed limits set the time.
pub const FIRST_MOVE_S: f64 = 0.1;
/// The firmware's cubic has zero velocity at both ends: its peak speed is this many times the
/// mean, so a move needs `PEAK_TO_MEAN |Δq_j| / v_max,j` at least.
pub const PEAK_TO_MEAN: f64 = 2.0;
/// The same cubic's acceleration peaks (at both ends) at this many times `|Δq| / T²`, so a move
/// needs `sqrt(PEAK_ACCEL_FACTOR |Δq_j| / a_max,j)` at least.
pub const PEAK_ACCEL_FACTOR: f64 = 6.0;
/// robot_status must report the arm at rest this long after the move's end (s): it lags the
/// motion's start, so an earlier "not in motion" may be from before the move.
pub const STATUS_LAG_S: f64 = 0.05;

/// The joint configuration of path point `position_m` with the tool orientation
/// `rotation_desired`, from the previous point's solution `seed` (one continuous branch).
pub fn point_configuration(
    chain: &Chain,
    position_m: &Vector3<f64>,
    rotation_desired: &Matrix3<f64>,
    seed: &JointVector,
) -> Result<JointVector, IkError> {
    let target = Pose::from_parts(Translation3::from(*position_m), Rotation3::from_matrix_unchecked(*rotation_desired));
    ik(chain, &target, seed, &IkOptions::default()).map(|s| s.q_rad)
}

/// Where a move must start: where the controller's command stands. After an awaited point
/// that is the point exactly as sent (`last_sent`), as long as the feedback agrees with it
/// within motoman_driver's start tolerance; otherwise (the first point, or the arm moved) the
/// mean of the resting feedback `q_rest`. MotoROS checks a trajectory's first point against
/// the commanded position (30 pulses, else 3011), the driver against the feedback
/// (`start_tolerance_rad`: motoman_driver's 1e-4 rad, `controller::PATH_START_TOLERANCE_RAD`,
/// passed in by whoever drives that driver).
pub fn move_start(
    last_sent: Option<JointVector>,
    q_measured: &JointVector,
    q_rest: &JointVector,
    start_tolerance_rad: f64,
) -> JointVector {
    match last_sent {
        Some(q) if (q - q_measured).amax() < start_tolerance_rad => q,
        _ => *q_rest,
    }
}

/// Duration of the move `q_start -> q_goal` (s): the planned Δt of the point (`planned_s`, None
/// for the path's first point), or longer when a joint would exceed `velocity_limits_rad_s`
/// (the firmware's cubic peaks at [`PEAK_TO_MEAN`] times the mean speed) or `accel_limits_rad_s2`
/// (its acceleration at [`PEAK_ACCEL_FACTOR`] `|Δq| / T²`), at least [`MIN_MOVE_S`].
pub fn move_duration_s(
    planned_s: Option<f64>,
    q_start: &JointVector,
    q_goal: &JointVector,
    velocity_limits_rad_s: &JointVector,
    accel_limits_rad_s2: &JointVector,
) -> f64 {
    let needed = (0..DOF)
        .map(|j| {
            let dq = (q_goal[j] - q_start[j]).abs();
            (PEAK_TO_MEAN * dq / velocity_limits_rad_s[j]).max((PEAK_ACCEL_FACTOR * dq / accel_limits_rad_s2[j]).sqrt())
        })
        .fold(0.0, f64::max);
    planned_s.unwrap_or(FIRST_MOVE_S).max(needed).max(MIN_MOVE_S)
}

/// The move is over: its time has passed (`elapsed_s` since it was sent), the arm is within
/// `tolerance_rad` of `q_goal` on every joint, and a robot_status received more than
/// [`STATUS_LAG_S`] after the move's planned end says it is not in motion
/// (`status_at_rest_since_s`: the receive time of the latest such status, on the same clock as
/// `sent_s`).
pub fn move_settled(
    elapsed_s: f64,
    duration_s: f64,
    q: &JointVector,
    q_goal: &JointVector,
    tolerance_rad: f64,
    sent_s: f64,
    status_at_rest_since_s: Option<f64>,
) -> bool {
    elapsed_s > duration_s
        && (q - q_goal).amax() < tolerance_rad
        && status_at_rest_since_s.is_some_and(|t| t > sent_s + duration_s + STATUS_LAG_S)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tool_down_rotation;

    #[test]
    fn a_point_is_solved_from_the_previous_solution_and_reached() {
        let chain = Chain::motomini().unwrap();
        let p = Vector3::new(0.207, 0.1, 0.015);
        let rd = *tool_down_rotation().matrix();
        let q = point_configuration(&chain, &p, &rd, &JointVector::new(0.4, 0.3, -0.3, 0.0, -0.3, 0.4)).unwrap();
        assert!((chain.forward(&q).translation.vector - p).norm() < 1e-6);
        let far = point_configuration(&chain, &Vector3::new(2.0, 0.0, 0.0), &rd, &q).unwrap_err();
        assert!(matches!(far, IkError::Unreachable { .. }), "{far}");
    }

    #[test]
    fn a_move_starts_at_the_command_sent_while_the_feedback_agrees_else_at_the_rest() {
        let sent = JointVector::from_element(0.3);
        let rest = JointVector::from_element(0.30001);
        // Feedback settling towards the sent point: the sent point, exactly.
        assert_eq!(move_start(Some(sent), &(sent + JointVector::from_element(5e-5)), &rest, 1e-4), sent);
        // The arm is elsewhere (moved, or the first point): the resting mean.
        assert_eq!(move_start(Some(sent), &(sent + JointVector::from_element(1e-3)), &rest, 1e-4), rest);
        assert_eq!(move_start(None, &sent, &rest, 1e-4), rest);
    }

    #[test]
    fn the_duration_is_the_planned_one_unless_a_joint_needs_longer() {
        let v = JointVector::from_element(1.0);
        let acc = JointVector::from_element(10.0);
        let a = JointVector::zeros();
        let small = JointVector::from_element(0.01);
        assert_eq!(move_duration_s(Some(0.3), &a, &small, &v, &acc), 0.3);
        // 0.5 rad at 1 rad/s with the cubic's peak of twice the mean: 1 s.
        let big = JointVector::new(0.0, 0.5, 0.0, 0.0, 0.0, 0.0);
        assert!((move_duration_s(Some(0.3), &a, &big, &v, &acc) - 1.0).abs() < 1e-12);
        // 0.06 rad within 10 rad/s²: the cubic's 6 Δq / T² needs T = 0.19 s (speed: 0.12 s).
        let quick = JointVector::new(0.0, 0.0, 0.06, 0.0, 0.0, 0.0);
        let t = move_duration_s(Some(0.1), &a, &quick, &v, &acc);
        assert!((t - 0.036f64.sqrt()).abs() < 1e-12, "{t}");
        assert!((PEAK_ACCEL_FACTOR * 0.06 / (t * t) - 10.0).abs() < 1e-9);
        assert_eq!(move_duration_s(None, &a, &a, &v, &acc), FIRST_MOVE_S);
        assert_eq!(move_duration_s(Some(0.0), &a, &a, &v, &acc), MIN_MOVE_S);
    }

    #[test]
    fn settled_needs_the_time_the_position_and_a_late_enough_status_at_rest() {
        let g = JointVector::from_element(0.2);
        let near = g + JointVector::from_element(1e-4);
        assert!(move_settled(1.1, 1.0, &near, &g, 1e-3, 10.0, Some(11.1)));
        assert!(!move_settled(0.9, 1.0, &near, &g, 1e-3, 10.0, Some(11.1)), "too early");
        assert!(
            !move_settled(1.1, 1.0, &(g + JointVector::from_element(2e-3)), &g, 1e-3, 10.0, Some(11.1)),
            "not there"
        );
        assert!(!move_settled(1.1, 1.0, &near, &g, 1e-3, 10.0, Some(11.02)), "status from before the end");
        assert!(!move_settled(1.1, 1.0, &near, &g, 1e-3, 10.0, None), "no status at rest");
    }
}
