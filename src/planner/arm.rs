//! Whole-arm clearance (beyond the paper, which keeps only the end-effector clear and names the
//! arm's body as its open problem): the arm's links as capsules between the URDF joint frames,
//! checked against the spheres at every point of a planned path, with an IK pass along it.
//!
//! Capsules ([`LINK_NAMES`]), from [`Chain::joint_frames`] and [`Chain::forward`]:
//! shoulder (joint 1 origin to joint 2 origin), upper arm (joint 2 to joint 3), forearm
//! (joint 3 to the wrist centre, joint 4) and wrist + tool (wrist centre to the `tool0`
//! origin). Radii come from the scene's `arm.link_radii`. The base column below joint 1 is
//! fixed and not checked (obstacles sit above the table).
//!
//! IK: every path point with the scene's tool orientation (`arm.tool_rpy`, default tool down),
//! seeded by the previous point's solution (the first from q = 0), so the joint path is
//! continuous; [`ArmReport::max_joint_step_rad`] shows it. Path points are about a step
//! (a few mm) apart, so checking at the points covers the motion between them to within that.

use nalgebra::{Rotation3, Translation3, Vector3};
use thiserror::Error;

use super::apf::segment_clearance;
use super::scene::{Scene, Sphere};
use crate::kinematics::{ik, Chain, IkError, IkOptions, JointVector, KinematicsError, Pose, MOTOMINI_URDF};

/// Names of the capsules, in `arm.link_radii` order.
pub const LINK_NAMES: [&str; 4] = ["shoulder", "upper_arm", "forearm", "wrist_tool"];

/// Result of [`check_path`].
#[derive(Clone, Debug)]
pub struct ArmReport {
    /// Smallest capsule-to-sphere-surface distance over the path (m); < 0 is a collision.
    pub min_clearance_m: f64,
    /// Capsule, obstacle and path point of that minimum.
    pub link: usize,
    pub obstacle: usize,
    pub point: usize,
    /// Smallest link clearance at every path point (m).
    pub clearance_per_point_m: Vec<f64>,
    /// IK solution of every path point (rad).
    pub q_rad: Vec<JointVector>,
    /// Largest change of any joint between consecutive points (rad).
    pub max_joint_step_rad: f64,
}

/// Why the arm check could not run.
#[derive(Debug, Error)]
pub enum ArmError {
    #[error("arm model: {0}")]
    Kinematics(#[from] KinematicsError),
    #[error("path point {point} at [{:.4}, {:.4}, {:.4}] m has no IK solution: {source}", position_m.x, position_m.y, position_m.z)]
    Ik { point: usize, position_m: Vector3<f64>, source: IkError },
}

/// The four capsules' end points (m, planning frame) at joint positions `q`.
pub fn capsules(chain: &Chain, q: &JointVector) -> [(Vector3<f64>, Vector3<f64>); 4] {
    let frames = chain.joint_frames(q);
    let tip = chain.forward(q).translation.vector;
    let o = |i: usize| frames[i].translation.vector;
    [(o(0), o(1)), (o(1), o(2)), (o(2), o(3)), (o(3), tip)]
}

/// Smallest clearance of the capsules to the spheres at `q`: (clearance m, link, obstacle).
pub fn link_clearance(chain: &Chain, q: &JointVector, spheres: &[Sphere], radii_m: &[f64; 4]) -> (f64, usize, usize) {
    let mut best = (f64::INFINITY, 0, 0);
    for (link, (a, b)) in capsules(chain, q).iter().enumerate() {
        for (j, sphere) in spheres.iter().enumerate() {
            let c = segment_clearance(a, b, sphere, radii_m[link]);
            if c < best.0 {
                best = (c, link, j);
            }
        }
    }
    best
}

/// The MotoMINI chain from the scene's frame to `tool0`.
pub fn chain_for(scene: &Scene) -> Result<Chain, KinematicsError> {
    Chain::from_urdf_str(MOTOMINI_URDF, "urdf/motomini.urdf", &scene.frame, "tool0")
}

/// IK along `positions_m` and the capsule clearance at every point.
pub fn check_path(scene: &Scene, positions_m: &[Vector3<f64>]) -> Result<ArmReport, ArmError> {
    let chain = chain_for(scene)?;
    let [roll, pitch, yaw] = scene.arm.tool_rpy;
    let rotation = Rotation3::from_euler_angles(roll, pitch, yaw);
    let options = IkOptions::default();
    let mut seed = JointVector::zeros();
    let mut report = ArmReport {
        min_clearance_m: f64::INFINITY,
        link: 0,
        obstacle: 0,
        point: 0,
        clearance_per_point_m: Vec::with_capacity(positions_m.len()),
        q_rad: Vec::with_capacity(positions_m.len()),
        max_joint_step_rad: 0.0,
    };
    for (i, p) in positions_m.iter().enumerate() {
        let target = Pose::from_parts(Translation3::from(*p), rotation);
        let solution = ik(&chain, &target, &seed, &options)
            .map_err(|source| ArmError::Ik { point: i, position_m: *p, source })?;
        let q = solution.q_rad;
        if i > 0 {
            report.max_joint_step_rad = report.max_joint_step_rad.max((q - seed).amax());
        }
        let (c, link, obstacle) = link_clearance(&chain, &q, &scene.obstacles, &scene.arm.link_radii);
        if c < report.min_clearance_m {
            report.min_clearance_m = c;
            report.link = link;
            report.obstacle = obstacle;
            report.point = i;
        }
        report.clearance_per_point_m.push(c);
        report.q_rad.push(q);
        seed = q;
    }
    Ok(report)
}
