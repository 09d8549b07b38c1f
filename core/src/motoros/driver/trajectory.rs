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

/// Why a trajectory's `joint_names` do not map onto the controller's joints.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum JointNamesError {
    /// Not `DOF` names; `controller` lists the controller's joints.
    #[error("joint_names has {given} names, the controller has {DOF} ({})", .controller.join(" "))]
    Count { given: usize, controller: Vec<String> },
    /// No name is the controller joint `joint`; `names` is the message's list.
    #[error("joint_names [{}] lacks controller joint `{joint}`", .names.join(" "))]
    Missing { names: Vec<String>, joint: String },
    /// The controller joint `joint` is named more than once.
    #[error("joint_names lists `{joint}` more than once")]
    Repeated { joint: String },
}

/// For each controller joint, its index in `names`. Every controller joint must appear exactly
/// once; `names` may list them in any order (the driver reorders, as the real one does).
pub fn joint_order(names: &[String], controller: &[String; DOF]) -> Result<[usize; DOF], JointNamesError> {
    if names.len() != DOF {
        return Err(JointNamesError::Count { given: names.len(), controller: controller.to_vec() });
    }
    let mut order = [0usize; DOF];
    for (slot, wanted) in order.iter_mut().zip(controller) {
        let hits: Vec<usize> = names.iter().enumerate().filter(|(_, n)| *n == wanted).map(|(i, _)| i).collect();
        match hits.as_slice() {
            [i] => *slot = *i,
            [] => return Err(JointNamesError::Missing { names: names.to_vec(), joint: wanted.clone() }),
            _ => return Err(JointNamesError::Repeated { joint: wanted.clone() }),
        }
    }
    Ok(order)
}

/// `values` (one per message joint) in controller order; `None` when the length is not DOF.
pub fn reorder(values: &[f64], order: &[usize; DOF]) -> Option<JointVector> {
    (values.len() == DOF).then(|| JointVector::from_fn(|i, _| values[order[i]]))
}

/// A position outside its joint's limits: `joint` 1-based (as the message), position and
/// limits in rad.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("joint {joint} position {q_rad:.5} rad outside its limits [{lower_rad:.4}, {upper_rad:.4}] rad")]
pub struct LimitViolation {
    pub joint: usize,
    pub q_rad: f64,
    pub lower_rad: f64,
    pub upper_rad: f64,
}

/// The first joint whose position is outside its limits.
/// Not a MotoROS rule: the mock refuses such points so the robot is never commanded outside
/// its limits (the real controller would stop on a soft-limit alarm when reaching them).
pub fn limit_violation(q: &JointVector, limits: &[JointLimit; DOF]) -> Option<LimitViolation> {
    limits.iter().enumerate().find(|(j, l)| !l.contains(q[*j])).map(|(j, l)| LimitViolation {
        joint: j + 1,
        q_rad: q[j],
        lower_rad: l.lower_rad,
        upper_rad: l.upper_rad,
    })
}

/// A point the controller would not play as sent: its own velocity above the axis' maximum
/// speed (MotoROS' 3013), or the cubic MotoROS runs from the previous point to it faster than
/// that maximum, whose increments the controller refuses (5012; the rules:
/// [`crate::motoros::wire::motion_rules`]). `point` is the point's index (the start point 0),
/// `joint` 1-based in controller order, speeds in rad/s.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SegmentError {
    #[error("point {point} joint {joint}: velocity {velocity_rad_s:.5} rad/s above the controller's maximum {max_rad_s:.4} rad/s")]
    Velocity { point: usize, joint: usize, velocity_rad_s: f64, max_rad_s: f64 },
    #[error(
        "point {point} joint {joint}: the motion from point {} (time_from_start {from_s} s -> {to_s} s, whole ms) peaks at {peak_rad_s:.5} rad/s, above the controller's maximum {max_rad_s:.4} rad/s (its increments would be refused, 5012)",
        .point.saturating_sub(1)
    )]
    SpeedBetween { point: usize, joint: usize, peak_rad_s: f64, max_rad_s: f64, from_s: f64, to_s: f64 },
}

/// Checks point `point` (`to`) after the point before it (`from`), as the controller plays it:
/// each velocity within the joint's speed limit (`limits`, the controller's maximum speed), and
/// the cubic between them, over their time difference in MotoROS' whole milliseconds, never
/// faster (so no increment passes [`max_increment_rad`](crate::motoros::wire::motion_rules::max_increment_rad)).
/// A time difference of 0 ms gives no motion (MotoROS plays nothing) and is not checked here.
pub fn check_segment(
    point: usize,
    from: &JointPoint,
    to: &JointPoint,
    limits: &[JointLimit; DOF],
) -> Result<(), SegmentError> {
    use crate::motoros::wire::motion_rules::{cubic_peak_speed_rad_s, max_increment_rad, time_ms};
    for (j, l) in limits.iter().enumerate() {
        // The bound on the increment over any period, per second of it.
        let max_rad_s = max_increment_rad(l.velocity_rad_s, 1.0);
        if to.qd[j].abs() > max_rad_s {
            return Err(SegmentError::Velocity { point, joint: j + 1, velocity_rad_s: to.qd[j], max_rad_s });
        }
    }
    let (t0, t1) = (time_ms(from.time_from_start_s as f32), time_ms(to.time_from_start_s as f32));
    if t1 <= t0 {
        return Ok(());
    }
    let duration_s = f64::from(t1 - t0) / 1000.0;
    for (j, l) in limits.iter().enumerate() {
        let max_rad_s = max_increment_rad(l.velocity_rad_s, 1.0);
        let peak_rad_s = cubic_peak_speed_rad_s(from.q[j], from.qd[j], to.q[j], to.qd[j], duration_s);
        // Within the f32 rounding of the wire.
        if peak_rad_s > max_rad_s * (1.0 + 1e-6) {
            return Err(SegmentError::SpeedBetween {
                point,
                joint: j + 1,
                peak_rad_s,
                max_rad_s,
                from_s: f64::from(t0) / 1000.0,
                to_s: f64::from(t1) / 1000.0,
            });
        }
    }
    Ok(())
}

/// Why [`validate_path`] refuses a `joint_path_command`: motoman_driver's messages, each
/// beginning `Validation failed: `; `point` is the trajectory point's index.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PathError {
    #[error("Validation failed: {0}")]
    JointNames(#[source] JointNamesError),
    #[error("Validation failed: Missing position data for trajectory pt {point}")]
    MissingPositions { point: usize },
    #[error("Validation failed: Missing velocity data for trajectory pt {point}")]
    MissingVelocities { point: usize },
    #[error("Validation failed: position data of trajectory pt {point} has {given} values, {DOF} required")]
    PositionCount { point: usize, given: usize },
    #[error("Validation failed: velocity data of trajectory pt {point} has {given} values, {DOF} required")]
    VelocityCount { point: usize, given: usize },
    #[error("Validation failed: non-finite value in trajectory pt {point}")]
    NonFinite { point: usize },
    #[error("Validation failed: Max velocity exceeded for trajectory pt {point}")]
    MaxVelocity { point: usize },
    #[error("Validation failed: Missing valid timestamp data for trajectory pt {point}")]
    Timestamp { point: usize },
    /// The point's time_from_start is not after the previous point's.
    #[error("Validation failed: time_from_start of trajectory pt {point} is not after pt {}", .point.saturating_sub(1))]
    NotAfterPrevious { point: usize },
    #[error("Validation failed: trajectory pt {point}: {limit}")]
    OutsideLimits {
        point: usize,
        #[source]
        limit: LimitViolation,
    },
    #[error("Validation failed: Trajectory is empty")]
    Empty,
    #[error("Validation failed: Trajectory doesn't start at current position.")]
    StartNotCurrent,
    /// Not motoman_driver's: the controller would refuse the motion to this point (5012).
    #[error("Validation failed: {0}")]
    Segment(#[source] SegmentError),
}

/// The PC-side driver's validation of a whole `joint_path_command` trajectory (motoman_driver's
/// messages, and [`check_segment`] between consecutive points), against the current position `current_q`. `start_tolerance_rad` is the driver's
/// 1e-4 rad. Returns the points in controller order.
pub fn validate_path(
    traj: &Trajectory,
    controller: &[String; DOF],
    limits: &[JointLimit; DOF],
    current_q: &JointVector,
    start_tolerance_rad: f64,
) -> Result<Vec<JointPoint>, PathError> {
    let order = joint_order(&traj.joint_names, controller).map_err(PathError::JointNames)?;
    let mut points = Vec::with_capacity(traj.points.len());
    for (n, p) in traj.points.iter().enumerate() {
        if p.positions.is_empty() {
            return Err(PathError::MissingPositions { point: n });
        }
        if p.velocities.is_empty() {
            return Err(PathError::MissingVelocities { point: n });
        }
        let q = reorder(&p.positions, &order).ok_or(PathError::PositionCount { point: n, given: p.positions.len() })?;
        let qd =
            reorder(&p.velocities, &order).ok_or(PathError::VelocityCount { point: n, given: p.velocities.len() })?;
        if !q.iter().chain(qd.iter()).all(|x| x.is_finite()) || !p.time_from_start_s.is_finite() {
            return Err(PathError::NonFinite { point: n });
        }
        if (0..DOF).any(|j| qd[j].abs() > limits[j].velocity_rad_s) {
            return Err(PathError::MaxVelocity { point: n });
        }
        if n > 0 && p.time_from_start_s <= 0.0 {
            return Err(PathError::Timestamp { point: n });
        }
        if n > 0 && p.time_from_start_s <= traj.points[n - 1].time_from_start_s {
            // A segment of zero or negative duration cannot be interpolated.
            return Err(PathError::NotAfterPrevious { point: n });
        }
        if let Some(limit) = limit_violation(&q, limits) {
            return Err(PathError::OutsideLimits { point: n, limit });
        }
        let point = JointPoint { q, qd, time_from_start_s: p.time_from_start_s };
        if let Some(from) = points.last() {
            check_segment(n, from, &point, limits).map_err(PathError::Segment)?;
        }
        points.push(point);
    }
    let Some(first) = points.first() else {
        return Err(PathError::Empty);
    };
    if (first.q - current_q).amax() > start_tolerance_rad {
        return Err(PathError::StartNotCurrent);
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
        assert_eq!(e, JointNamesError::Missing { names: bad.clone(), joint: "joint_3_u".into() });
        assert_eq!(
            e.to_string(),
            "joint_names [joint_1_s joint_2_l joint_3 joint_4_r joint_5_b joint_6_t] lacks controller joint `joint_3_u`"
        );
        let e = joint_order(&bad[..5], &names()).unwrap_err();
        assert!(matches!(e, JointNamesError::Count { given: 5, .. }), "{e:?}");
        assert!(e.to_string().starts_with("joint_names has 5 names, the controller has 6 (joint_1_s joint_2_l"), "{e}");
        bad[2] = "joint_2_l".into();
        let e = joint_order(&bad, &names()).unwrap_err();
        assert_eq!(e, JointNamesError::Repeated { joint: "joint_2_l".into() });
        assert_eq!(e.to_string(), "joint_names lists `joint_2_l` more than once");
    }

    #[test]
    fn path_rules_and_their_messages() {
        let l = limits();
        let here = JointVector::repeat(0.1);
        let ok = traj(vec![pt(0.1, 0.0, 0.0), pt(0.2, 0.1, 1.0), pt(0.3, 0.0, 2.0)]);
        assert_eq!(validate_path(&ok, &names(), &l, &here, 1e-4).unwrap().len(), 3);

        let check = |t: Trajectory, want: &str| {
            let e = validate_path(&t, &names(), &l, &here, 1e-4).unwrap_err().to_string();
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

    #[test]
    fn a_segment_faster_than_the_controller_plays_is_refused_naming_point_joint_and_speed() {
        let l = limits();
        let vmax = l[0].velocity_rad_s;
        let at = |q: f64, qd: f64, t: f64| JointPoint {
            q: JointVector::from_element(q),
            qd: JointVector::from_element(qd),
            time_from_start_s: t,
        };
        // Rest to rest: the cubic peaks at 1.5 times the mean speed.
        let dq = vmax * 0.1 / 1.5;
        assert_eq!(check_segment(3, &at(0.0, 0.0, 1.0), &at(dq * 0.99, 0.0, 1.1), &l), Ok(()));
        let e = check_segment(3, &at(0.0, 0.0, 1.0), &at(dq * 1.01, 0.0, 1.1), &l).unwrap_err();
        let SegmentError::SpeedBetween { point: 3, joint: 1, peak_rad_s, max_rad_s, .. } = e else { panic!("{e:?}") };
        assert!((peak_rad_s - 1.01 * vmax).abs() < 1e-6 && max_rad_s == vmax, "{e}");
        // MotoROS' whole milliseconds: 0.1049 s after is 104 ms, not 104.9 (within the maximum
        // over 104.9 ms, above it over 104).
        let e = check_segment(3, &at(0.0, 0.0, 1.0), &at(dq * 1.045, 0.0, 1.1049), &l).unwrap_err();
        assert!(e.to_string().contains("(time_from_start 1 s -> 1.104 s, whole ms)"), "{e}");
        // The point's own velocity (MotoROS' 3013).
        let e = check_segment(1, &at(0.0, 0.0, 0.0), &at(0.0, -vmax * 1.1, 1.0), &l).unwrap_err();
        assert!(matches!(e, SegmentError::Velocity { point: 1, joint: 1, .. }), "{e:?}");
        // A path with such a segment is refused by the validation.
        let names = names();
        let t = traj(vec![pt(0.0, 0.0, 0.0), pt(0.0, 0.0, 0.05), pt(dq * 2.0, 0.0, 0.1)]);
        let e = validate_path(&t, &names, &l, &JointVector::zeros(), 1e-4).unwrap_err();
        assert!(matches!(e, PathError::Segment(SegmentError::SpeedBetween { point: 2, .. })), "{e:?}");
        assert!(e.to_string().starts_with("Validation failed: point 2 joint 1: the motion from point 1"), "{e}");
    }

    #[test]
    fn path_errors_name_the_point_and_the_joint() {
        let l = limits();
        let here = JointVector::repeat(0.1);
        let ok = traj(vec![pt(0.1, 0.0, 0.0), pt(0.2, 0.1, 1.0), pt(0.3, 0.0, 2.0)]);
        let err = |t: &Trajectory| validate_path(t, &names(), &l, &here, 1e-4).unwrap_err();
        let mut t = ok.clone();
        t.points[2].time_from_start_s = 0.5;
        assert_eq!(err(&t), PathError::NotAfterPrevious { point: 2 });
        assert_eq!(err(&t).to_string(), "Validation failed: time_from_start of trajectory pt 2 is not after pt 1");
        let mut t = ok.clone();
        t.points[1].velocities.pop();
        assert_eq!(err(&t), PathError::VelocityCount { point: 1, given: 5 });
        let mut t = ok.clone();
        t.points[2].positions[1] = 1.6;
        let e = err(&t);
        let PathError::OutsideLimits { point: 2, limit } = e.clone() else { panic!("{e:?}") };
        assert_eq!((limit.joint, limit.q_rad), (2, 1.6));
        assert_eq!(
            e.to_string(),
            format!(
                "Validation failed: trajectory pt 2: joint 2 position 1.60000 rad outside its limits [{:.4}, {:.4}] rad",
                l[1].lower_rad, l[1].upper_rad
            )
        );
        let mut t = ok.clone();
        t.joint_names[0] = "s".into();
        assert!(matches!(err(&t), PathError::JointNames(JointNamesError::Missing { .. })));
        assert!(err(&t).to_string().starts_with("Validation failed: joint_names [s joint_2_l"));
    }
}
