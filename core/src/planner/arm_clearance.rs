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
//! [`ArmField`] turns the same capsule clearances (and the joint-limit margins) into
//! repulsive forces on the end-effector for arm-aware planning (`PlanOptions::arm_aware`).
//!
//! IK: every path point with the scene's tool orientation (`arm.tool_rpy`, default tool down),
//! seeded by the previous point's solution (the first from q = 0), so the joint path is
//! continuous; [`ArmReport::max_joint_step_rad`] shows it. Path points are about a step
//! (a few mm) apart, so checking at the points covers the motion between them to within that.

use nalgebra::{Rotation3, Translation3, Vector3};
use thiserror::Error;

use crate::arm::scene::Scene;
use crate::arm::sphere::{segment_clearance, Sphere};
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
        let solution =
            ik(&chain, &target, &seed, &options).map_err(|source| ArmError::Ik { point: i, position_m: *p, source })?;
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

/// Closest point to `c` on the segment a -> b.
#[inline]
fn closest_on_segment(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> Vector3<f64> {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 { ((c - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    a + t * ab
}

/// Whole-arm repulsion for the modified planner (`PlanOptions::arm_aware`).
///
/// At every iteration the arm follows the end-effector point by IK (tool orientation fixed,
/// seeded by the previous solution). For every capsule-sphere pair the clearance d_l (capsule
/// surface to sphere surface) is turned into a force on the end-effector: the Gaussian
/// profile of eq. (8) in d_l, along the direction g in which moving the end-effector (with
/// the orientation held) increases d_l fastest. g comes from the chain: with n the unit normal
/// at the capsule's closest point x and J_x the linear Jacobian of x (joints up to the
/// capsule's link), ∂d_l/∂q = J_x^T n, and holding the tool orientation δq = J^{-1} [δp; 0],
/// so ∂d_l/∂p is the linear part of J^{-T} J_x^T n (damped: `dls` with J^T).
#[derive(Clone, Debug)]
pub struct ArmField {
    chain: Chain,
    rotation: Rotation3<f64>,
    options: IkOptions,
    /// The current IK solution (rad).
    pub q_rad: JointVector,
}

/// The arm's repulsion peaks at this multiple of the end-effector's (eq. 8 at d = d0).
pub const ARM_GAIN: f64 = 1.5;
/// Joint-limit margin (rad) at which the joint-limit repulsion peaks.
pub const JOINT_MARGIN_RAD: f64 = 0.1;

/// The Gaussian profile of eq. (8) normalised to peak 1 at `d = s`, held at 1 below `s` (a
/// link or joint closer than `s` is pushed at full strength, never less).
#[inline]
fn plateau_gaussian(d: f64, s: f64) -> f64 {
    if d <= s {
        1.0
    } else {
        (d / s) * (0.5 - d * d / (2.0 * s * s)).exp()
    }
}

/// Unit end-effector direction that increases a quantity with joint gradient `dq` fastest
/// while the tool orientation is held: the linear part of J^{-T} dq (damped), normalised.
fn task_direction(jacobian: &crate::kinematics::Jacobian, dq: &nalgebra::Vector6<f64>) -> Vector3<f64> {
    match crate::kinematics::damped_least_squares(&jacobian.transpose(), 1e-3, dq) {
        Ok(y) => {
            let g = Vector3::new(y[0], y[1], y[2]);
            let norm = g.norm();
            if norm > 1e-9 {
                g / norm
            } else {
                Vector3::zeros()
            }
        }
        Err(_) => Vector3::zeros(),
    }
}

/// Joints that move a point of capsule k: joints 0..=k for the shoulder, upper arm and
/// forearm, every joint for the wrist + tool.
const CAPSULE_JOINTS: [usize; 4] = [1, 2, 3, 6];

impl ArmField {
    /// The arm of `scene`, its IK solved at the start.
    pub fn new(scene: &Scene) -> Result<ArmField, ArmError> {
        let chain = chain_for(scene)?;
        let [roll, pitch, yaw] = scene.arm.tool_rpy;
        let rotation = Rotation3::from_euler_angles(roll, pitch, yaw);
        let target = Pose::from_parts(Translation3::from(scene.start_m), rotation);
        let q = ik(&chain, &target, &JointVector::zeros(), &IkOptions::default())
            .map_err(|source| ArmError::Ik { point: 0, position_m: scene.start_m, source })?
            .q_rad;
        let options = IkOptions { max_iterations: 30, restarts: 0, ..IkOptions::default() };
        Ok(ArmField { chain, rotation, options, q_rad: q })
    }

    /// Moves the arm to end-effector position `p` (IK from the current q). On failure q is kept.
    pub fn follow(&mut self, p: &Vector3<f64>) -> Result<(), IkError> {
        let target = Pose::from_parts(Translation3::from(*p), self.rotation);
        let solution = ik(&self.chain, &target, &self.q_rad, &self.options)?;
        self.q_rad = solution.q_rad;
        Ok(())
    }

    /// (smallest capsule clearance (m), its link, its sphere, repulsive force on the
    /// end-effector) at the current q, with the modified planner's `k_rep`, `d0`.
    pub fn repulsion(
        &self,
        spheres: &[Sphere],
        radii_m: &[f64; 4],
        k_rep: f64,
        d0: f64,
    ) -> (f64, usize, usize, Vector3<f64>) {
        let (_, jacobian) = self.chain.forward_and_jacobian(&self.q_rad);
        let frames = self.chain.joint_frames(&self.q_rad);
        let caps = capsules(&self.chain, &self.q_rad);
        let mut force = Vector3::zeros();
        let mut best = (f64::INFINITY, 0, 0);
        // Peak of the end-effector's Gaussian repulsion (eq. 8 at d = d0), times ARM_GAIN.
        let peak = ARM_GAIN * k_rep / d0 * (-0.5f64).exp();
        for (link, (a, b)) in caps.iter().enumerate() {
            for (j, sphere) in spheres.iter().enumerate() {
                let x = closest_on_segment(a, b, &sphere.center_m);
                let offset = x - sphere.center_m;
                let dist = offset.norm();
                let d = dist - sphere.radius_m - radii_m[link];
                if d < best.0 {
                    best = (d, link, j);
                }
                if d > 4.0 * d0 || dist == 0.0 {
                    continue;
                }
                let n = offset / dist;
                // ∂d/∂q_i = n · (z_i × (x - o_i)) for the joints that move x.
                let mut dd_dq = nalgebra::Vector6::zeros();
                for i in 0..CAPSULE_JOINTS[link] {
                    let z = jacobian.fixed_view::<3, 1>(3, i).into_owned();
                    let o = frames[i].translation.vector;
                    dd_dq[i] = n.dot(&z.cross(&(x - o)));
                }
                let magnitude = peak * plateau_gaussian(d, d0);
                force += magnitude * task_direction(&jacobian, &dd_dq);
            }
        }
        // Joint limits: the tool-down workspace ends where a joint reaches its limit.
        for (i, limit) in self.chain.limits().iter().enumerate() {
            let q = self.q_rad[i];
            for (margin, sign) in [(q - limit.lower_rad, 1.0), (limit.upper_rad - q, -1.0)] {
                if margin > 4.0 * JOINT_MARGIN_RAD {
                    continue;
                }
                let mut dm_dq = nalgebra::Vector6::zeros();
                dm_dq[i] = sign;
                force += peak * plateau_gaussian(margin, JOINT_MARGIN_RAD) * task_direction(&jacobian, &dm_dq);
            }
        }
        (best.0, best.1, best.2, force)
    }
}
