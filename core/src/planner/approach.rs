//! The approach to the path's start as a planned, checked motion: when the arm is not at the
//! data file's first point (beyond the tracker's start tolerance), the motion there is planned
//! and prepended to the path, so the very checks the path gets (the feasibility pass: IK with
//! the tool orientation, joint limits, continuity, singularities, joint speeds with
//! re-timing; the clearance preflight: the whole arm against every sphere, certified between
//! samples; the online guard) cover it, and it runs as the first part of the one checked motion.
//!
//! - With a scene: the whole-arm planner ([`crate::planner::plan_whole_arm`], the planner of
//!   the paper paths) from the arm's configuration to the path's start, every link clear by
//!   `arm.min_clearance_m` plus the planner's tracking allowance.
//! - Without one: the straight tool line from the tool to the start (orientation slerped),
//!   [`STRAIGHT_STEP_M`] apart at [`STRAIGHT_SPEED_M_S`] (and [`STRAIGHT_TURN_RAD_S`] when the
//!   orientation turns). It is the line the tracker follows, and it is checked at once with
//!   the one validity test ([`Validity::check_tool_line`], the tracker's joint ranges and
//!   singularity halt with the trajectory node's defaults): one that leaves the range, crosses
//!   or reaches a singularity or has no continuous solution is refused
//!   ([`ApproachError::Invalid`]) before anything moves; the feasibility pass then checks it
//!   like any path.
//!
//! "The arm can be here / can move here" is thus decided by [`crate::arm::validity`] in both
//! cases (the planner's states and edges are that test's too).
//!
//! `~approach: refuse` refuses instead ([`ApproachError::NotAtStart`]), naming the distance.

use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use thiserror::Error;

use super::whole_arm::{plan_whole_arm_for, WholeArmError, WholeArmOptions};
use crate::arm::model::ArmModel;
use crate::arm::scene::{ArmParams, Scene};
use crate::arm::validity::Validity;
use crate::datafile::PathPoint;
use crate::kinematics::{JointVector, Pose};

/// Spacing of the straight approach's points (m).
pub const STRAIGHT_STEP_M: f64 = 0.003;
/// Tool speed of the straight approach (m/s).
pub const STRAIGHT_SPEED_M_S: f64 = 0.05;
/// Turn rate of the straight approach's orientation (rad/s).
pub const STRAIGHT_TURN_RAD_S: f64 = 0.25;

/// `~approach`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ApproachMode {
    /// Plan the approach and run it as the first part of the motion (default).
    Plan,
    /// Refuse to start away from the path's start.
    Refuse,
}

/// An `~approach` text [`ApproachMode::parse`] does not know (as given).
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("`{text}`: expected `plan` or `refuse`")]
pub struct ApproachModeError {
    pub text: String,
}

impl ApproachMode {
    pub fn parse(s: &str) -> Result<ApproachMode, ApproachModeError> {
        match s {
            "plan" => Ok(ApproachMode::Plan),
            "refuse" => Ok(ApproachMode::Refuse),
            other => Err(ApproachModeError { text: other.to_string() }),
        }
    }
}

/// A planned approach: points from the tool's pose to the path's start (the start itself is
/// the path's first point and not repeated).
#[derive(Clone, Debug, PartialEq)]
pub struct Approach {
    /// The approach's points, the arm's own tool pose first; each `dt` the time to the next.
    pub points: Vec<PathPoint>,
    /// Tool path length (m) and planned time (s), to the path's start.
    pub length_m: f64,
    pub duration_s: f64,
    /// Certified smallest whole-arm clearance (m) of the planned approach; +∞ without a scene.
    pub clearance_m: f64,
    /// Which planner: "whole-arm planner" or "straight tool line".
    pub method: &'static str,
}

impl std::fmt::Display for Approach {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "approach: {:.3} m, {:.1} s", self.length_m, self.duration_s)?;
        if self.clearance_m.is_finite() {
            write!(f, ", clearance {:.1} mm", self.clearance_m * 1e3)?;
        }
        write!(f, " ({}, {} points)", self.method, self.points.len())
    }
}

/// Why there is no approach.
#[derive(Debug, Error)]
pub enum ApproachError {
    #[error("the tool is {distance_m:.4} m and {angle_rad:.4} rad from the path's start (start tolerance {tolerance_m} m, {tolerance_rad} rad) and ~approach is refuse: move the arm to the start, or use ~approach: plan")]
    NotAtStart { distance_m: f64, angle_rad: f64, tolerance_m: f64, tolerance_rad: f64 },
    #[error("the approach to the path's start could not be planned: {0}")]
    Planner(#[from] WholeArmError),
    /// The straight tool line to the start is not one the tracker can follow (`reason`: which
    /// joint and bound, which singularity, where).
    #[error("the straight approach to the path's start (the tool line from the tool to it) cannot be followed: {reason}; give a scene (the whole-arm planner plans around it) or move the arm nearer the start")]
    Invalid { reason: String },
}

/// The points of the approach of the arm `model` (its chain and link volumes: the user's
/// `robot_description`, the tool included) from `q_arm_rad` to the path's first point `start`
/// (its orientation `start_rotation`), or None when the tool is within the start tolerance
/// (`tolerance_m`, `tolerance_rad`) of it. `scene`: plan the whole arm against it.
#[allow(clippy::too_many_arguments)]
pub fn plan(
    model: &ArmModel,
    q_arm_rad: &JointVector,
    start: &PathPoint,
    start_rotation: &Matrix3<f64>,
    scene: Option<&Scene>,
    mode: ApproachMode,
    tolerance_m: f64,
    tolerance_rad: f64,
) -> Result<Option<Approach>, ApproachError> {
    let pose = model.chain().forward(q_arm_rad);
    let from = pose.translation.vector;
    let to = start.position_m;
    let r_from = UnitQuaternion::from_rotation_matrix(&pose.rotation);
    let r_to = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*start_rotation));
    let distance_m = (to - from).norm();
    let angle_rad = r_from.angle_to(&r_to);
    if distance_m <= tolerance_m && angle_rad <= tolerance_rad {
        return Ok(None);
    }
    if mode == ApproachMode::Refuse {
        return Err(ApproachError::NotAtStart { distance_m, angle_rad, tolerance_m, tolerance_rad });
    }
    let with_rpy = start.rpy_rad.is_some();
    match scene {
        Some(scene) => around_scene(scene, model, q_arm_rad, (&from, &to), with_rpy).map(Some),
        None => {
            let line = ToolLine { from, to, r_from, r_to, distance_m, angle_rad };
            straight(model, q_arm_rad, &line, with_rpy).map(Some)
        }
    }
}

/// The approach of `model` by the whole-arm planner against `scene`, from the tool at `from` to
/// the path's start `to` (the path's own first point left out).
fn around_scene(
    scene: &Scene,
    model: &ArmModel,
    q_arm_rad: &JointVector,
    (from, to): (&Vector3<f64>, &Vector3<f64>),
    with_rpy: bool,
) -> Result<Approach, ApproachError> {
    let mut s = scene.clone();
    s.start_m = *from;
    s.goal_m = *to;
    let options = WholeArmOptions { start_q_rad: Some(*q_arm_rad), ..WholeArmOptions::default() };
    let plan = plan_whole_arm_for(&s, model.clone(), &options)?;
    let mut points = plan.path_points();
    points.pop(); // the path's own first point follows
    for (p, rpy) in points.iter_mut().zip(&plan.rpy_rad) {
        p.rpy_rad = with_rpy.then_some(*rpy);
    }
    Ok(Approach {
        length_m: plan.path_length_m(),
        duration_s: plan.total_time_s(),
        clearance_m: plan.min_clearance_m(),
        points,
        method: "whole-arm planner",
    })
}

/// The straight tool line from the tool's pose to the path's start.
struct ToolLine {
    from: Vector3<f64>,
    to: Vector3<f64>,
    r_from: UnitQuaternion<f64>,
    r_to: UnitQuaternion<f64>,
    distance_m: f64,
    angle_rad: f64,
}

/// The approach on the straight tool line, checked by the tracker's rules (with `model`'s
/// self-collision) before anything moves, at the straight speeds, in steps of at most
/// [`STRAIGHT_STEP_M`] and 0.01 rad.
fn straight(
    model: &ArmModel,
    q_arm_rad: &JointVector,
    line: &ToolLine,
    with_rpy: bool,
) -> Result<Approach, ApproachError> {
    let ToolLine { from, to, r_from, r_to, distance_m, angle_rad } = *line;
    let rpy_of = |q: &UnitQuaternion<f64>| {
        let (r, p, y) = q.euler_angles();
        Vector3::new(r, p, y)
    };
    // The tracker's rules on the tool line itself, before anything moves.
    let arm = ArmParams::default();
    let validity = Validity::with_tracker_rules(model.clone(), Vec::new(), arm.min_clearance_m)
        .map_err(|e| ApproachError::Invalid { reason: e.to_string() })?;
    let target = Pose::from_parts(Translation3::from(to), r_to.to_rotation_matrix());
    validity
        .check_tool_line(q_arm_rad, &target)
        .map_err(|why| ApproachError::Invalid { reason: validity.explain(&why) })?;
    let time_s = (distance_m / STRAIGHT_SPEED_M_S).max(angle_rad / STRAIGHT_TURN_RAD_S);
    let n = ((distance_m / STRAIGHT_STEP_M).ceil() as usize).max((angle_rad / 0.01).ceil() as usize).max(1);
    let points = (0..n)
        .map(|k| {
            let f = k as f64 / n as f64;
            let q = r_from.slerp(&r_to, f);
            PathPoint {
                position_m: from + (to - from) * f,
                rpy_rad: with_rpy.then(|| rpy_of(&q)),
                dt_s: time_s / n as f64,
            }
        })
        .collect();
    Ok(Approach {
        points,
        length_m: distance_m,
        duration_s: time_s,
        clearance_m: f64::INFINITY,
        method: "straight tool line",
    })
}

/// The approach's points, then the path's (data-file `lines` for the path; 0 for the approach's).
pub fn prepend(approach: &Approach, path: &[PathPoint], lines: &[usize]) -> (Vec<PathPoint>, Vec<usize>) {
    let points: Vec<PathPoint> = approach.points.iter().chain(path).cloned().collect();
    let lines = std::iter::repeat(0).take(approach.points.len()).chain(lines.iter().copied()).collect();
    (points, lines)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::feasibility::{check, ArmSetup, FeasibilityOptions};
    use crate::arm::limits::JointLimiter;
    use crate::kinematics::{ik, tool_down_pose, tool_down_rotation, Chain, IkOptions};
    use crate::reference::Reference;

    fn scene() -> Scene {
        Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap()
    }

    fn q_at(chain: &Chain, p: &Vector3<f64>) -> JointVector {
        ik(chain, &tool_down_pose(p), &crate::robot::paper_start_q(), &IkOptions::default()).unwrap().q_rad
    }

    /// The bundled MotoMINI's capsules with the paper scene's radii.
    fn bare() -> ArmModel {
        let sc = scene();
        ArmModel::for_scene(&sc, sc.arm.base_column_radius_m).unwrap()
    }

    fn start_of(p: Vector3<f64>) -> PathPoint {
        PathPoint { position_m: p, rpy_rad: None, dt_s: 0.05 }
    }

    #[test]
    fn at_the_start_there_is_no_approach_and_refuse_names_the_distance() {
        let chain = Chain::motomini().unwrap();
        let sc = scene();
        let rd = *tool_down_rotation().matrix();
        let q = q_at(&chain, &sc.start_m);
        let at = plan(&bare(), &q, &start_of(sc.start_m), &rd, None, ApproachMode::Refuse, 1e-3, 0.01).unwrap();
        assert!(at.is_none());
        let q_goal = q_at(&chain, &sc.goal_m);
        let e = plan(&bare(), &q_goal, &start_of(sc.start_m), &rd, Some(&sc), ApproachMode::Refuse, 1e-3, 0.01)
            .unwrap_err();
        let d = (sc.goal_m - sc.start_m).norm();
        assert!(e.to_string().starts_with(&format!("the tool is {d:.4} m and")), "{e}");
    }

    #[test]
    fn the_straight_approach_is_a_tool_line_checked_like_a_path() {
        let chain = Chain::motomini().unwrap();
        let sc = scene();
        let rd = *tool_down_rotation().matrix();
        let from = sc.start_m + Vector3::new(0.0, 0.0, 0.05);
        let q = q_at(&chain, &from);
        let a = plan(&bare(), &q, &start_of(sc.start_m), &rd, None, ApproachMode::Plan, 1e-3, 0.01).unwrap().unwrap();
        assert!((a.points[0].position_m - from).norm() < 1e-6);
        assert!((a.length_m - 0.05).abs() < 1e-6 && (a.duration_s - 1.0).abs() < 1e-6, "{a}");
        assert_eq!(a.points.len(), 17);
        assert!(a.to_string().starts_with("approach: 0.050 m, 1.0 s (straight tool line"), "{a}");
    }

    #[test]
    fn a_straight_approach_across_the_wrist_singularity_is_refused_before_anything_moves() {
        // Tool down low near the base (det J > 0) to higher up in front (det J < 0): the tool
        // line between them crosses the wrist singularity, where the loop halts.
        let chain = Chain::motomini().unwrap();
        let rd = *tool_down_rotation().matrix();
        let from = Vector3::new(0.14, 0.05, -0.12);
        let to = Vector3::new(0.22, 0.0, 0.0);
        let q = ik(&chain, &tool_down_pose(&from), &JointVector::zeros(), &IkOptions::default()).unwrap().q_rad;
        let e = plan(&bare(), &q, &start_of(to), &rd, None, ApproachMode::Plan, 1e-3, 0.01).unwrap_err();
        assert!(matches!(e, ApproachError::Invalid { .. }), "{e}");
        let text = e.to_string();
        assert!(text.contains("singularity") && text.contains("give a scene"), "{text}");
        // The same tool line judged by the validity test directly: refused the same way.
        let paper = Validity::for_scene(&scene()).unwrap();
        let v = Validity::new(paper.rules().clone(), paper.model().clone(), Vec::new(), paper.margin_m());
        let target = tool_down_pose(&to);
        assert!(v.check_tool_line(&q, &target).is_err());
        // A short straight approach on one side of it is planned, and the tool line lands on
        // the tool-down pose of the start.
        let near = Vector3::new(0.12, -0.05, -0.14);
        let a = plan(&bare(), &q, &start_of(near), &rd, None, ApproachMode::Plan, 1e-3, 0.01).unwrap().unwrap();
        assert!((a.length_m - (near - from).norm()).abs() < 1e-6, "{a}");
        let (end, _) = v.check_tool_line(&q, &tool_down_pose(&near)).unwrap();
        assert!((chain.forward(&end).translation.vector - near).norm() < 1e-9);
    }

    #[test]
    fn from_the_paper_goal_the_whole_arm_approach_clears_the_paper_scene() {
        let chain = Chain::motomini().unwrap();
        let sc = scene();
        let rd = *tool_down_rotation().matrix();
        let q_goal = q_at(&chain, &sc.goal_m);
        println!("q at the paper goal: {:?}", q_goal.as_slice());
        let path =
            crate::datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_whole_arm.txt")).unwrap();
        let a = plan(&bare(), &q_goal, &path[0], &rd, Some(&sc), ApproachMode::Plan, 1e-3, 0.01).unwrap().unwrap();
        println!("{a}");
        assert!(a.clearance_m >= sc.arm.min_clearance_m, "{a}");
        assert!((a.points[0].position_m - sc.goal_m).norm() < 1e-6);
        // Prepended, the whole motion passes the path's own checks from the arm's configuration.
        let lines: Vec<usize> = (1..=path.len()).collect();
        let (points, lines) = prepend(&a, &path, &lines);
        let r = Reference::from_path(&points, 0.025).unwrap().with_source_lines(&lines).unwrap();
        let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
        let f = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q_goal, &FeasibilityOptions::default()).unwrap();
        // The online guard's test (the scene's arm, spheres and margin): every segment certified.
        let validity = Validity::for_scene(&sc).unwrap();
        let lowest = f
            .q_rad
            .windows(2)
            .map(|w| validity.check_motion_clearance(&w[0], &w[1]).unwrap())
            .fold(f64::INFINITY, f64::min);
        println!(
            "whole motion: {} samples, {:.3} s, clearance {:.2} mm",
            r.samples().len(),
            r.duration_s(),
            lowest * 1e3
        );
        assert!((f.q_rad[0] - q_goal).amax() < 1e-3);
    }

    #[test]
    fn the_approach_plans_the_arm_it_is_given_a_gripper_past_the_flange_included() {
        use crate::arm::link_volumes::{plain_mesh_path, RobotDescription};
        use crate::arm::model::ArmRadii;
        let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../urdf/motomini_gripper.urdf");
        let xml = std::fs::read_to_string(file).unwrap();
        let description = RobotDescription { urdf_xml: &xml, source_name: file, mesh_path: &plain_mesh_path };
        let sc = scene();
        let gripper = ArmModel::from_description(&description, "base", "tool0", &ArmRadii::of(&sc.arm)).unwrap();
        assert_eq!(gripper.link_name(gripper.capsule_count() - 1), "gripper");
        let chain = Chain::motomini().unwrap();
        let rd = *tool_down_rotation().matrix();
        let q_goal = q_at(&chain, &sc.goal_m);
        let path =
            crate::datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_whole_arm.txt")).unwrap();
        let a = plan(&gripper, &q_goal, &path[0], &rd, Some(&sc), ApproachMode::Plan, 1e-3, 0.01).unwrap().unwrap();
        // The approach's joint path, judged with the gripper's volume against the scene: every
        // segment certified at the margin (the planner kept the gripper clear, not the flange).
        let rules = Validity::for_scene(&sc).unwrap().rules().clone();
        let with_gripper = Validity::new(rules, gripper.clone(), sc.obstacles.clone(), sc.arm.min_clearance_m);
        let mut q = q_goal;
        let mut joints = vec![q_goal];
        for p in &a.points[1..] {
            let pose = tool_down_pose(&p.position_m);
            q = ik(gripper.chain(), &pose, &q, &IkOptions::default()).unwrap().q_rad;
            joints.push(q);
        }
        let report = with_gripper
            .check_path(&joints)
            .unwrap_or_else(|(i, e)| panic!("segment {i}: {}", with_gripper.explain(&e)));
        println!("{a}; certified on the gripper model: {report:?}");
    }
}
