//! A ROS-free joint trajectory (the fields of trajectory_msgs/JointTrajectory the driver reads),
//! the mapping of its joint names onto the controller's, and the validation rules of both
//! motion routes: the PC-side driver's rules for `joint_path_command` (the firmware's own
//! point checks are in [`crate::motoros::emulator::firmware`]).

use crate::kinematics::{JointLimit, JointVector, DOF};

/// One point as received: any length (validation decides), time in seconds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrajectoryPoint {
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub time_from_start_s: f64,
}

/// A trajectory as received on `joint_path_command` / `joint_command` or by the service.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    pub joint_names: Vec<String>,
    pub points: Vec<TrajectoryPoint>,
}

/// A checked point in controller joint order: position (rad), velocity (rad/s), time (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointPoint {
    pub q: JointVector,
    pub qd: JointVector,
    pub time_from_start_s: f64,
}

/// For each controller joint, its index in `names`. Every controller joint must appear exactly
/// once; `names` may list them in any order (the driver reorders, as the real one does).
pub fn joint_order(names: &[String], controller: &[String; DOF]) -> Result<[usize; DOF], String> {
    if names.len() != DOF {
        return Err(format!(
            "joint_names has {} names, the controller has {DOF} ({})",
            names.len(),
            controller.join(" ")
        ));
    }
    let mut order = [0usize; DOF];
    for (slot, wanted) in order.iter_mut().zip(controller) {
        let hits: Vec<usize> = names.iter().enumerate().filter(|(_, n)| *n == wanted).map(|(i, _)| i).collect();
        match hits.as_slice() {
            [i] => *slot = *i,
            [] => return Err(format!("joint_names [{}] lacks controller joint `{wanted}`", names.join(" "))),
            _ => return Err(format!("joint_names lists `{wanted}` more than once")),
        }
    }
    Ok(order)
}

/// `values` (one per message joint) in controller order; `None` when the length is not DOF.
pub fn reorder(values: &[f64], order: &[usize; DOF]) -> Option<JointVector> {
    (values.len() == DOF).then(|| JointVector::from_fn(|i, _| values[order[i]]))
}

/// The first joint (1-based) whose position is outside its limits, with a message.
/// Not a MotoROS rule: the mock refuses such points so the robot is never commanded outside
/// its limits (the real controller would stop on a soft-limit alarm when reaching them).
pub fn limit_violation(q: &JointVector, limits: &[JointLimit; DOF]) -> Option<String> {
    limits.iter().enumerate().find(|(j, l)| !l.contains(q[*j])).map(|(j, l)| {
        format!(
            "joint {} position {:.5} rad outside its limits [{:.4}, {:.4}] rad",
            j + 1,
            q[j],
            l.lower_rad,
            l.upper_rad
        )
    })
}

/// The PC-side driver's validation of a whole `joint_path_command` trajectory (motoman_driver's
/// messages), against the current position `current_q`. `start_tolerance_rad` is the driver's
/// 1e-4 rad. Returns the points in controller order.
pub fn validate_path(
    traj: &Trajectory,
    controller: &[String; DOF],
    limits: &[JointLimit; DOF],
    current_q: &JointVector,
    start_tolerance_rad: f64,
) -> Result<Vec<JointPoint>, String> {
    let order = joint_order(&traj.joint_names, controller).map_err(|e| format!("Validation failed: {e}"))?;
    let mut points = Vec::with_capacity(traj.points.len());
    for (n, p) in traj.points.iter().enumerate() {
        if p.positions.is_empty() {
            return Err(format!("Validation failed: Missing position data for trajectory pt {n}"));
        }
        if p.velocities.is_empty() {
            return Err(format!("Validation failed: Missing velocity data for trajectory pt {n}"));
        }
        let q = reorder(&p.positions, &order).ok_or_else(|| {
            format!(
                "Validation failed: position data of trajectory pt {n} has {} values, {DOF} required",
                p.positions.len()
            )
        })?;
        let qd = reorder(&p.velocities, &order).ok_or_else(|| {
            format!(
                "Validation failed: velocity data of trajectory pt {n} has {} values, {DOF} required",
                p.velocities.len()
            )
        })?;
        if !q.iter().chain(qd.iter()).all(|x| x.is_finite()) || !p.time_from_start_s.is_finite() {
            return Err(format!("Validation failed: non-finite value in trajectory pt {n}"));
        }
        if (0..DOF).any(|j| qd[j].abs() > limits[j].velocity_rad_s) {
            return Err(format!("Validation failed: Max velocity exceeded for trajectory pt {n}"));
        }
        if n > 0 && p.time_from_start_s <= 0.0 {
            return Err(format!("Validation failed: Missing valid timestamp data for trajectory pt {n}"));
        }
        if n > 0 && p.time_from_start_s <= traj.points[n - 1].time_from_start_s {
            // A segment of zero or negative duration cannot be interpolated.
            return Err(format!("Validation failed: time_from_start of trajectory pt {n} is not after pt {}", n - 1));
        }
        if let Some(e) = limit_violation(&q, limits) {
            return Err(format!("Validation failed: trajectory pt {n}: {e}"));
        }
        points.push(JointPoint { q, qd, time_from_start_s: p.time_from_start_s });
    }
    let Some(first) = points.first() else {
        return Err("Validation failed: Trajectory is empty".into());
    };
    if (first.q - current_q).amax() > start_tolerance_rad {
        return Err("Validation failed: Trajectory doesn't start at current position.".into());
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Chain;
    use crate::robot::MOTOMINI_JOINT_NAMES;

    fn names() -> [String; DOF] {
        MOTOMINI_JOINT_NAMES.map(String::from)
    }

    fn limits() -> [JointLimit; DOF] {
        Chain::motomini().unwrap().limits().clone()
    }

    fn pt(q: f64, qd: f64, t: f64) -> TrajectoryPoint {
        TrajectoryPoint { positions: vec![q; 6], velocities: vec![qd; 6], time_from_start_s: t }
    }

    fn traj(points: Vec<TrajectoryPoint>) -> Trajectory {
        Trajectory { joint_names: names().to_vec(), points }
    }

    #[test]
    fn names_in_any_order_are_mapped() {
        let mut shuffled = names().to_vec();
        shuffled.reverse();
        let order = joint_order(&shuffled, &names()).unwrap();
        let q = reorder(&[6.0, 5.0, 4.0, 3.0, 2.0, 1.0], &order).unwrap();
        assert_eq!(q, JointVector::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0));
    }

    #[test]
    fn unknown_or_missing_names_are_named() {
        let mut bad = names().to_vec();
        bad[2] = "joint_3".into();
        let e = joint_order(&bad, &names()).unwrap_err();
        assert!(e.contains("joint_3_u"), "{e}");
        assert!(joint_order(&bad[..5], &names()).unwrap_err().contains("5 names"));
    }

    #[test]
    fn path_rules_and_their_messages() {
        let l = limits();
        let here = JointVector::repeat(0.1);
        let ok = traj(vec![pt(0.1, 0.0, 0.0), pt(0.2, 0.1, 1.0), pt(0.3, 0.0, 2.0)]);
        assert_eq!(validate_path(&ok, &names(), &l, &here, 1e-4).unwrap().len(), 3);

        let check = |t: Trajectory, want: &str| {
            let e = validate_path(&t, &names(), &l, &here, 1e-4).unwrap_err();
            assert!(e.contains(want), "{e:?} lacks {want:?}");
        };
        let mut t = ok.clone();
        t.points[1].velocities.clear();
        check(t, "Missing velocity data for trajectory pt 1");
        let mut t = ok.clone();
        t.points[2].positions.clear();
        check(t, "Missing position data for trajectory pt 2");
        let mut t = ok.clone();
        t.points[1].velocities[3] = 11.0;
        check(t, "Max velocity exceeded for trajectory pt 1");
        let mut t = ok.clone();
        t.points[1].time_from_start_s = 0.0;
        check(t, "Missing valid timestamp data for trajectory pt 1");
        let mut t = ok.clone();
        t.points[2].time_from_start_s = 0.5;
        check(t, "is not after pt 1");
        let mut t = ok.clone();
        t.points[0].positions[4] += 2e-4;
        check(t, "Trajectory doesn't start at current position.");
        let mut t = ok.clone();
        t.points[0].positions[4] += 0.9e-4; // inside the driver's 1e-4 rad
        assert!(validate_path(&t, &names(), &l, &here, 1e-4).is_ok());
        let mut t = ok.clone();
        t.points[2].positions[1] = 1.6; // L upper limit 1.5707
        check(t, "outside its limits");
        check(traj(vec![]), "Trajectory is empty");
    }
}
