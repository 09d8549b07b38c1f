//! A goal's tolerances with joint_trajectory_controller's meaning of each value, resolved per
//! controller joint; the success rule, the path and goal-time violations, and the trajectory's
//! desired position at a time (for the path tolerance).

use super::validation::finite_vector;
use super::{error_code, InMotion, Running, TrajectoryAction};
use crate::kinematics::{JointVector, DOF};
use crate::motoros::driver::trajectory::Trajectory;

/// `control_msgs/JointTolerance` (one joint's bound): position (rad), velocity (rad/s),
/// acceleration (rad/s²); > 0 a bound, 0 the server's default, < 0 none.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointTolerance {
    pub name: String,
    pub position: f64,
    pub velocity: f64,
    pub acceleration: f64,
}

/// The tolerances of a `FollowJointTrajectoryGoal`, as received.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GoalTolerances {
    pub path: Vec<JointTolerance>,
    pub goal: Vec<JointTolerance>,
    /// `goal_time_tolerance` (s): > 0 a deadline after the last point's time, 0 none.
    pub goal_time_s: f64,
}

/// A goal's tolerances resolved per controller joint (rad; infinity: not checked).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Bounds {
    pub(super) path_rad: JointVector,
    pub(super) goal_rad: JointVector,
    /// Deadline after the last point's time_from_start (s), if any.
    pub(super) goal_time_s: Option<f64>,
}

impl TrajectoryAction {
    /// §4.7's success rule for the running goal at feedback `q`, with the goal's tolerance.
    pub(super) fn reached(&self, r: &Running, q: &JointVector, now_s: f64) -> bool {
        let checking = r.moved || now_s - r.accepted_s >= 0.5 * r.duration_s;
        checking && within_each(q, &r.target_q, &r.bounds.goal_rad) && self.in_motion != InMotion::True
    }

    /// A path or goal-time tolerance the running goal breaks at feedback `q` (received at
    /// `q_s`): (error code, text naming the joint, the error and the bound).
    pub(super) fn violation(&self, r: &Running, q: &JointVector, q_s: f64, now_s: f64) -> Option<(i32, String)> {
        if let Some(t0) = r.started_s {
            if r.bounds.path_rad.iter().any(|b| b.is_finite()) {
                let t = (q_s - t0).max(0.0);
                if let Some(want) = desired_at(&r.trajectory, t) {
                    if let Some(j) = (0..DOF).find(|&j| (q[j] - want[j]).abs() > r.bounds.path_rad[j]) {
                        let text = format!(
                            "path tolerance violated: {} is {:.4} rad from the trajectory at {:.2} s after motion started (path_tolerance {} rad)",
                            self.config.joint_names[j],
                            (q[j] - want[j]).abs(),
                            t,
                            r.bounds.path_rad[j]
                        );
                        return Some((error_code::PATH_TOLERANCE_VIOLATED, text));
                    }
                }
            }
        }
        let limit = r.bounds.goal_time_s?;
        let late = now_s - r.accepted_s - r.duration_s;
        if late <= limit {
            return None;
        }
        let worst = (0..DOF)
            .filter(|&j| (q[j] - r.target_q[j]).abs() > r.bounds.goal_rad[j])
            .map(|j| {
                format!(
                    "{} {:.4} rad (goal_tolerance {})",
                    self.config.joint_names[j],
                    (q[j] - r.target_q[j]).abs(),
                    r.bounds.goal_rad[j]
                )
            })
            .collect::<Vec<_>>();
        let what = if worst.is_empty() { format!("still in motion ({:?})", self.in_motion) } else { worst.join(", ") };
        let text = format!(
            "goal tolerance violated: not at the last point {:.2} s after its time_from_start {:.2} s (goal_time_tolerance {} s, counted from acceptance): {}",
            late, r.duration_s, limit, what
        );
        Some((error_code::GOAL_TOLERANCE_VIOLATED, text))
    }

    /// The goal's tolerances per controller joint, joint_trajectory_controller's rules; Err
    /// (INVALID_JOINTS / INVALID_GOAL, text) for a name that is no controller joint or a NaN.
    pub(super) fn bounds(&self, t: &GoalTolerances) -> Result<Bounds, (i32, String)> {
        if !(t.goal_time_s.is_finite() && t.goal_time_s >= 0.0) {
            return Err((
                error_code::INVALID_GOAL,
                format!("goal_time_tolerance {} s: expected a time >= 0", t.goal_time_s),
            ));
        }
        let resolve = |list: &[JointTolerance], field: &str, default: f64| -> Result<JointVector, (i32, String)> {
            let mut out = JointVector::repeat(default);
            for tol in list {
                let Some(j) = self.config.joint_names.iter().position(|n| n == &tol.name) else {
                    return Err((
                        error_code::INVALID_JOINTS,
                        format!("{field}: joint `{}` is not one of {}", tol.name, self.config.joint_names.join(", ")),
                    ));
                };
                for (what, v) in
                    [("position", tol.position), ("velocity", tol.velocity), ("acceleration", tol.acceleration)]
                {
                    if !v.is_finite() {
                        return Err((
                            error_code::INVALID_GOAL,
                            format!("{field} of {}: {what} = {v}: expected a number", tol.name),
                        ));
                    }
                }
                out[j] = match tol.position {
                    p if p > 0.0 => p,
                    p if p < 0.0 => f64::INFINITY,
                    _ => default,
                };
            }
            Ok(out)
        };
        Ok(Bounds {
            path_rad: resolve(&t.path, "path_tolerance", f64::INFINITY)?,
            goal_rad: resolve(&t.goal, "goal_tolerance", self.config.goal_threshold_rad)?,
            goal_time_s: (t.goal_time_s > 0.0).then_some(t.goal_time_s),
        })
    }
}

/// Every joint of `q` within `threshold_rad` of `target`.
pub fn within(q: &JointVector, target: &JointVector, threshold_rad: f64) -> bool {
    (q - target).amax() <= threshold_rad
}

/// Every joint of `q` within its own bound of `target` (rad; infinity: any).
fn within_each(q: &JointVector, target: &JointVector, bounds_rad: &JointVector) -> bool {
    (0..DOF).all(|j| (q[j] - target[j]).abs() <= bounds_rad[j])
}

/// The lines to log for the tolerances of an accepted goal that are not checked.
pub fn unhonoured(t: &GoalTolerances) -> Vec<String> {
    let mut notes = Vec::new();
    for (field, list) in [("path_tolerance", &t.path), ("goal_tolerance", &t.goal)] {
        for tol in list {
            for (what, v) in [("velocity", tol.velocity), ("acceleration", tol.acceleration)] {
                if v != 0.0 {
                    notes.push(format!(
                        "{field} of {}: {what} {v} is not checked (only position tolerances are)",
                        tol.name
                    ));
                }
            }
        }
    }
    notes
}

/// The trajectory's position `t_s` after its start (controller order): linear between points,
/// cubic Hermite where both ends give `DOF` velocities; the first point before it starts, the
/// last after it ends. None when a point has no `DOF` finite positions.
pub fn desired_at(traj: &Trajectory, t_s: f64) -> Option<JointVector> {
    let first = traj.points.first()?;
    if t_s <= first.time_from_start_s {
        return finite_vector(&first.positions);
    }
    for w in traj.points.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if t_s > b.time_from_start_s {
            continue;
        }
        let (qa, qb) = (finite_vector(&a.positions)?, finite_vector(&b.positions)?);
        let h = b.time_from_start_s - a.time_from_start_s;
        if h <= 0.0 {
            return Some(qb);
        }
        let s = (t_s - a.time_from_start_s) / h;
        return Some(match (finite_vector(&a.velocities), finite_vector(&b.velocities)) {
            (Some(va), Some(vb)) => {
                let (s2, s3) = (s * s, s * s * s);
                qa * (2.0 * s3 - 3.0 * s2 + 1.0)
                    + va * ((s3 - 2.0 * s2 + s) * h)
                    + qb * (-2.0 * s3 + 3.0 * s2)
                    + vb * ((s3 - s2) * h)
            }
            _ => qa + (qb - qa) * s,
        });
    }
    finite_vector(&traj.points.last()?.positions)
}
