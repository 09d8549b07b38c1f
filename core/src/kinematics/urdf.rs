//! Reading a [`Chain`] from a URDF (`urdf-rs`): the frames, the joint path between them, the
//! fixed joints folded into the revolute joints' origins, and each joint's axis and limits
//! checked. The chain's hot path is in `chain.rs`.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Rotation3, Translation3, Vector3};

use super::chain::{Revolute, DEFAULT_BASE_FRAME, DEFAULT_TIP_FRAME, MOTOMINI_URDF};
use super::error::JointProblem;
use super::{Chain, JointLimit, KinematicsError, Pose, DOF};

pub(crate) fn pose_from_urdf(origin: &urdf_rs::Pose) -> Pose {
    let rotation = Rotation3::from_euler_angles(origin.rpy[0], origin.rpy[1], origin.rpy[2]);
    Pose::from_parts(Translation3::new(origin.xyz[0], origin.xyz[1], origin.xyz[2]), rotation)
}

pub(crate) fn joint_kind(joint_type: &urdf_rs::JointType) -> &'static str {
    match joint_type {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Continuous => "continuous",
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Fixed => "fixed",
        urdf_rs::JointType::Floating => "floating",
        urdf_rs::JointType::Planar => "planar",
        urdf_rs::JointType::Spherical => "spherical",
    }
}

/// The revolute joints between the frames with the fixed transforms around them folded in.
struct Folded {
    base_to_first: Pose,
    revolutes: Vec<Revolute>,
    /// The fixed transform after the last revolute joint (to the tip).
    last_to_tip: Pose,
}

impl Chain {
    /// The bundled MotoMINI URDF from `base` to `tool0`.
    pub fn motomini() -> Result<Chain, KinematicsError> {
        Chain::from_urdf_str(MOTOMINI_URDF, "urdf/motomini.urdf", DEFAULT_BASE_FRAME, DEFAULT_TIP_FRAME)
    }

    /// Reads a chain from a URDF file between `base_frame` and `tip_frame`.
    pub fn from_urdf_file(path: impl AsRef<Path>, base_frame: &str, tip_frame: &str) -> Result<Chain, KinematicsError> {
        let path = path.as_ref();
        let source_name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| KinematicsError::Read { source_name: source_name.clone(), message: e.to_string() })?;
        Chain::from_urdf_str(&text, &source_name, base_frame, tip_frame)
    }

    /// Reads a chain from URDF text; `source_name` names it in errors (a path, or `robot_description`).
    pub fn from_urdf_str(
        urdf_xml: &str,
        source_name: &str,
        base_frame: &str,
        tip_frame: &str,
    ) -> Result<Chain, KinematicsError> {
        let robot = urdf_rs::read_from_string(urdf_xml)
            .map_err(|e| KinematicsError::Read { source_name: source_name.to_string(), message: e.to_string() })?;
        Chain::from_robot(&robot, source_name, base_frame, tip_frame)
    }

    /// Builds a chain from a parsed URDF model.
    pub fn from_robot(
        robot: &urdf_rs::Robot,
        source_name: &str,
        base_frame: &str,
        tip_frame: &str,
    ) -> Result<Chain, KinematicsError> {
        check_frames(robot, source_name, base_frame, tip_frame)?;
        let (up, down) = joint_path(robot, source_name, base_frame, tip_frame)?;
        let prefix = base_prefix(&up, source_name, base_frame)?;
        let folded = fold_joints(&down, prefix, source_name)?;
        let count = folded.revolutes.len();
        let joints: [Revolute; DOF] =
            folded.revolutes.try_into().map_err(|r: Vec<Revolute>| KinematicsError::WrongJointCount {
                source_name: source_name.to_string(),
                base: base_frame.to_string(),
                tip: tip_frame.to_string(),
                found: count,
                names: r.iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(", "),
            })?;
        Ok(Chain::from_parts(base_frame, tip_frame, folded.base_to_first, joints, folded.last_to_tip))
    }
}

/// Both frames are links of the model.
fn check_frames(
    robot: &urdf_rs::Robot,
    source_name: &str,
    base_frame: &str,
    tip_frame: &str,
) -> Result<(), KinematicsError> {
    for frame in [base_frame, tip_frame] {
        if !robot.links.iter().any(|l| l.name == frame) {
            return Err(KinematicsError::UnknownFrame {
                source_name: source_name.to_string(),
                frame: frame.to_string(),
                links: robot.links.iter().map(|l| l.name.as_str()).collect::<Vec<_>>().join(", "),
            });
        }
    }
    Ok(())
}

/// The joints from the base frame up to the lowest common ancestor of the two frames, and
/// from there down to the tip frame (in that order): the tree walked upwards from each frame,
/// the common part dropped.
fn joint_path<'r>(
    robot: &'r urdf_rs::Robot,
    source_name: &str,
    base_frame: &str,
    tip_frame: &str,
) -> Result<(Vec<&'r urdf_rs::Joint>, Vec<&'r urdf_rs::Joint>), KinematicsError> {
    // The joint whose child is each link: the tree, walked upwards.
    let parent_joint: HashMap<&str, &urdf_rs::Joint> =
        robot.joints.iter().map(|j| (j.child.link.as_str(), j)).collect();
    let ancestors = |start: &str| -> Vec<&urdf_rs::Joint> {
        let mut path = Vec::new();
        let mut link = start;
        while let Some(joint) = parent_joint.get(link) {
            if path.len() > robot.joints.len() {
                break; // a cycle: not a tree
            }
            path.push(*joint);
            link = joint.parent.link.as_str();
        }
        path
    };
    let up_from_base = ancestors(base_frame);
    let up_from_tip = ancestors(tip_frame);
    let root_of = |path: &[&urdf_rs::Joint], start: &str| -> String {
        path.last().map(|j| j.parent.link.clone()).unwrap_or_else(|| start.to_string())
    };
    if root_of(&up_from_base, base_frame) != root_of(&up_from_tip, tip_frame) {
        return Err(KinematicsError::NoPath {
            source_name: source_name.to_string(),
            base: base_frame.to_string(),
            tip: tip_frame.to_string(),
        });
    }
    // Drop the common part above the lowest common ancestor.
    let mut up = up_from_base;
    let mut down = up_from_tip;
    while let (Some(a), Some(b)) = (up.last(), down.last()) {
        if a.name == b.name {
            up.pop();
            down.pop();
        } else {
            break;
        }
    }
    down.reverse();
    Ok((up, down))
}

/// Upwards from the base frame: fixed joints only, inverted (the transform from the base
/// frame to the common ancestor).
fn base_prefix(up: &[&urdf_rs::Joint], source_name: &str, base_frame: &str) -> Result<Pose, KinematicsError> {
    let mut prefix = Pose::identity();
    for joint in up {
        if !matches!(joint.joint_type, urdf_rs::JointType::Fixed) {
            return Err(KinematicsError::MovingJointAboveBase {
                source_name: source_name.to_string(),
                joint: joint.name.clone(),
                kind: joint_kind(&joint.joint_type).to_string(),
                base: base_frame.to_string(),
            });
        }
        prefix *= pose_from_urdf(&joint.origin).inverse();
    }
    Ok(prefix)
}

/// Downwards to the tip: revolute joints collected, fixed ones folded in (`prefix`: the
/// transform from the base frame to the first of `down`'s parents).
fn fold_joints(down: &[&urdf_rs::Joint], prefix: Pose, source_name: &str) -> Result<Folded, KinematicsError> {
    let mut revolutes: Vec<Revolute> = Vec::with_capacity(DOF);
    let mut base_to_first = Pose::identity();
    let mut pending = prefix; // fixed transform not yet assigned to a joint
    for joint in down {
        match joint.joint_type {
            urdf_rs::JointType::Fixed => pending *= pose_from_urdf(&joint.origin),
            urdf_rs::JointType::Revolute => {
                let origin = if revolutes.is_empty() {
                    base_to_first = pending;
                    pose_from_urdf(&joint.origin)
                } else {
                    pending * pose_from_urdf(&joint.origin)
                };
                pending = Pose::identity();
                revolutes.push(revolute(joint, origin, source_name)?);
            }
            ref other => {
                return Err(KinematicsError::UnsupportedJoint {
                    source_name: source_name.to_string(),
                    joint: joint.name.clone(),
                    kind: joint_kind(other).to_string(),
                })
            }
        }
    }
    Ok(Folded { base_to_first, revolutes, last_to_tip: pending })
}

/// One revolute joint at `origin` (fixed joints before it folded in), its axis and limits
/// checked.
fn revolute(joint: &urdf_rs::Joint, origin: Pose, source_name: &str) -> Result<Revolute, KinematicsError> {
    let bad = |problem: JointProblem| KinematicsError::BadJoint {
        source_name: source_name.to_string(),
        joint: joint.name.clone(),
        problem,
    };
    let axis = Vector3::new(joint.axis.xyz[0], joint.axis.xyz[1], joint.axis.xyz[2]);
    if !axis.iter().all(|v| v.is_finite()) || axis.norm() < 1e-9 {
        return Err(bad(JointProblem::Axis(axis.into())));
    }
    let l = &joint.limit;
    if !(l.lower.is_finite() && l.upper.is_finite()) || l.lower >= l.upper {
        return Err(bad(JointProblem::Limits { lower: l.lower, upper: l.upper }));
    }
    if !(l.velocity.is_finite() && l.velocity > 0.0) {
        return Err(bad(JointProblem::Velocity(l.velocity)));
    }
    let limit = JointLimit { lower_rad: l.lower, upper_rad: l.upper, velocity_rad_s: l.velocity };
    Ok(Revolute::new(joint.name.clone(), &origin, axis, limit))
}
