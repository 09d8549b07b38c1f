//! The arm's volumes: every link as a capsule, the base column included, between points of the
//! URDF chain, and how far each can move over a joint motion.
//!
//! Five capsules ([`LINK_NAMES`]) between points of the URDF chain ([`Chain::joint_frames`]):
//! the base column (the origin of the first joint's parent link, `base_link`, up to joint 2's
//! origin, radius [`ArmModel`]'s `base_column_radius_m`, default
//! [`DEFAULT_BASE_COLUMN_RADIUS_M`]), then the four capsules of `planner::arm`: shoulder
//! (joint 1 to joint 2), upper arm (joint 2 to joint 3), forearm (joint 3 to the wrist centre,
//! joint 4) and wrist + tool (wrist centre to `tool0`), radii from the scene's
//! `arm.link_radii`. The clearance of a capsule to a sphere is the distance between its axis
//! segment and the sphere's centre minus both radii (eq. 9 generalised to a segment,
//! [`segment_clearance`]): [`configuration_clearance`] at one configuration.
//!
//! The bound on the swept motion ([`ArmModel::swept_bound_m`]): on the joint-space segment
//! q(s) = q_a + s Δq, s in [0, 1], a point x moved by joints 0..n moves at
//! `dx/ds = Σ_j Δq_j z_j × (x - o_j)`, so `|dx/ds| <= Σ_j |Δq_j| r_j(s)` with r_j the distance
//! of x from joint j's axis. r_j(s) is at most r_j(0) plus the motion of x relative to joint
//! j's frame (joints j+1..n), and at most the chain length from o_j to x (the link lengths,
//! constant): `r_j <= min(L_j(x), r_j(0) + Σ_{i>j} |Δq_i| L_i(x))`. Integrated,
//! `|x(s) - x(0)| <= s B_a(x)`. Every point of a capsule is a convex combination of its end
//! points, so the capsule moves by at most the larger of its ends' bounds
//! ([`super::swept`] certifies a motion with it).
//!
//! Fixed-size nalgebra types only; no heap allocation.

use nalgebra::Vector3;

use super::scene::{ArmParams, Scene};
pub use super::scene::{DEFAULT_BASE_COLUMN_RADIUS_M, DEFAULT_MIN_CLEARANCE_M};
use super::shape::{Obstacle, ShapeName};
use super::sphere::{segment_clearance, Sphere};
use crate::kinematics::{Chain, JointVector, KinematicsError, DOF, MOTOMINI_URDF};

/// Names of the capsules, in [`ArmModel::radii_m`] order.
pub const LINK_NAMES: [&str; 5] = ["base_column", "shoulder", "upper_arm", "forearm", "wrist_tool"];

/// Number of capsule end points: the column's foot, joint 1..4 origins, the tool point.
const ENDS: usize = 6;
/// End points of each capsule, indices into the end points.
const CAPSULE_ENDS: [(usize, usize); 5] = [(0, 2), (1, 2), (2, 3), (3, 4), (4, 5)];
/// Number of joints that move each end point: the foot and joint 1's origin are fixed, joint
/// k's origin is moved by the joints before it, the tool point by all of them.
const MOVED_BY: [usize; ENDS] = [0, 0, 1, 2, 3, DOF];

/// The arm's capsules and the constants of the swept-motion bound, for one planning frame.
#[derive(Clone, Debug)]
pub struct ArmModel {
    chain: Chain,
    radii_m: [f64; 5],
    /// Foot of the base column (the first joint's parent link origin) in the planning frame (m).
    column_foot_m: Vector3<f64>,
    /// Each joint's rotation axis in its own frame.
    local_axes: [Vector3<f64>; DOF],
    /// `tool0`'s origin in the last joint's frame (m).
    tip_local_m: Vector3<f64>,
    /// `reach_m[e][j]`: upper bound of |x_e - o_j| (m) over all configurations, for the joints
    /// j that move end point e (the link lengths from joint j to the point).
    reach_m: [[f64; DOF]; ENDS],
}

/// The arm at one configuration: the capsules' end points and the joints' origins and axes.
#[derive(Clone, Copy, Debug)]
pub struct ArmState {
    pub q_rad: JointVector,
    /// [column foot, joint 1, joint 2, joint 3, wrist centre (joint 4), tool0] in the planning frame (m).
    pub ends_m: [Vector3<f64>; ENDS],
    origins_m: [Vector3<f64>; DOF],
    axes: [Vector3<f64>; DOF],
}

impl ArmState {
    /// End points (m) of capsule `link` ([`LINK_NAMES`] order).
    pub fn capsule(&self, link: usize) -> (Vector3<f64>, Vector3<f64>) {
        let (a, b) = CAPSULE_ENDS[link];
        (self.ends_m[a], self.ends_m[b])
    }

    /// Origin (m) and unit axis of joint `j` at this configuration.
    pub fn joint(&self, j: usize) -> (Vector3<f64>, Vector3<f64>) {
        (self.origins_m[j], self.axes[j])
    }
}

/// The smallest clearance of the arm at a configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Smallest capsule-surface to sphere-surface distance (m); +∞ without spheres, < 0 inside.
    pub clearance_m: f64,
    /// Its capsule ([`LINK_NAMES`]) and obstacle: an index of the spheres, then of the shapes
    /// after them (`spheres.len() + k` is shape k).
    pub link: usize,
    pub obstacle: usize,
    /// The shape's kind and id when the obstacle is one of the shapes (None: a sphere).
    pub shape: Option<ShapeName>,
}

impl Clearance {
    /// Nothing near: +∞.
    pub const NONE: Clearance = Clearance { clearance_m: f64::INFINITY, link: 0, obstacle: 0, shape: None };

    /// The obstacle as refusals name it: `obstacles[i]` for a sphere, the kind and id of a shape.
    pub fn obstacle_name(&self) -> String {
        match self.shape {
            Some(name) => name.to_string(),
            None => format!("obstacles[{}]", self.obstacle),
        }
    }
}

const URDF_NAME: &str = "urdf/motomini.urdf";

/// The bundled URDF, parsed once per process (parsing takes ~0.5 ms; a plan a few).
fn motomini_robot() -> Result<&'static urdf_rs::Robot, KinematicsError> {
    static ROBOT: std::sync::OnceLock<Result<urdf_rs::Robot, String>> = std::sync::OnceLock::new();
    ROBOT
        .get_or_init(|| urdf_rs::read_from_string(MOTOMINI_URDF).map_err(|e| e.to_string()))
        .as_ref()
        .map_err(|message| KinematicsError::Read { source_name: URDF_NAME.into(), message: message.clone() })
}

impl ArmModel {
    /// The MotoMINI (`urdf/motomini.urdf`) in planning frame `frame`, with the capsule radii
    /// [shoulder, upper_arm, forearm, wrist_tool] (`arm.link_radii`) and the base column's radius (m).
    pub fn new(frame: &str, link_radii_m: [f64; 4], base_column_radius_m: f64) -> Result<ArmModel, KinematicsError> {
        let robot = motomini_robot()?;
        let chain = Chain::from_robot(robot, URDF_NAME, frame, "tool0")?;
        // The base column's foot: the origin of the first joint's parent link, from a second
        // chain rooted there (T_frame_parent = T_frame_tool * T_parent_tool^-1 at any q).
        let first = chain.joint_names()[0];
        let parent = robot
            .joints
            .iter()
            .find(|j| j.name == first)
            .map(|j| j.parent.link.clone())
            .unwrap_or_else(|| frame.to_string());
        let column_foot_m = if parent == frame {
            Vector3::zeros()
        } else {
            let from_parent = Chain::from_robot(robot, URDF_NAME, &parent, "tool0")?;
            let q0 = JointVector::zeros();
            (chain.forward(&q0) * from_parent.forward(&q0).inverse()).translation.vector
        };
        let q0 = JointVector::zeros();
        let frames = chain.joint_frames(&q0);
        let (tip, jacobian) = chain.forward_and_jacobian(&q0);
        let local_axes = std::array::from_fn(|j| {
            let world = Vector3::new(jacobian[(3, j)], jacobian[(4, j)], jacobian[(5, j)]);
            frames[j].rotation.inverse() * world
        });
        let tip_local_m =
            frames[DOF - 1].rotation.inverse() * (tip.translation.vector - frames[DOF - 1].translation.vector);
        // Link lengths: |o_m - o_{m-1}| and |tip - o_5| are the same at every configuration.
        let o = |j: usize| frames[j].translation.vector;
        let link_m: [f64; DOF] = std::array::from_fn(|m| if m == 0 { 0.0 } else { (o(m) - o(m - 1)).norm() });
        let tip_link_m = tip_local_m.norm();
        let mut reach_m = [[0.0; DOF]; ENDS];
        for (e, row) in reach_m.iter_mut().enumerate() {
            for (j, r) in row.iter_mut().enumerate().take(MOVED_BY[e]) {
                // End e >= 2 is joint (e - 1)'s origin; the tool point follows joint 6's origin.
                *r = if e == ENDS - 1 {
                    link_m[j + 1..].iter().sum::<f64>() + tip_link_m
                } else {
                    link_m[j + 1..e].iter().sum::<f64>()
                };
            }
        }
        let column = base_column_radius_m;
        let [shoulder, upper, fore, wrist] = link_radii_m;
        Ok(ArmModel {
            chain,
            radii_m: [column, shoulder, upper, fore, wrist],
            column_foot_m,
            local_axes,
            tip_local_m,
            reach_m,
        })
    }

    /// The MotoMINI in planning frame `frame` with the default capsules ([`ArmParams::default`]'s
    /// `link_radii` and base column): the arm model wherever no scene gives one.
    pub fn with_default_radii(frame: &str) -> Result<ArmModel, KinematicsError> {
        let arm = ArmParams::default();
        ArmModel::new(frame, arm.link_radii, arm.base_column_radius_m)
    }

    /// The arm of `scene` (its frame and `arm.link_radii`) with the given base column radius (m).
    pub fn for_scene(scene: &Scene, base_column_radius_m: f64) -> Result<ArmModel, KinematicsError> {
        ArmModel::new(&scene.frame, scene.arm.link_radii, base_column_radius_m)
    }

    /// The chain from the planning frame to `tool0`.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Capsule radii (m), [`LINK_NAMES`] order.
    pub fn radii_m(&self) -> &[f64; 5] {
        &self.radii_m
    }

    /// The arm at `q_rad`: one pass over the chain.
    pub fn state(&self, q_rad: &JointVector) -> ArmState {
        let frames = self.chain.joint_frames(q_rad);
        let origins_m: [Vector3<f64>; DOF] = std::array::from_fn(|j| frames[j].translation.vector);
        let axes = std::array::from_fn(|j| frames[j].rotation * self.local_axes[j]);
        let tip = origins_m[DOF - 1] + frames[DOF - 1].rotation * self.tip_local_m;
        ArmState {
            q_rad: *q_rad,
            ends_m: [self.column_foot_m, origins_m[0], origins_m[1], origins_m[2], origins_m[3], tip],
            origins_m,
            axes,
        }
    }

    /// The five capsules' end points (m) at `q_rad`, [`LINK_NAMES`] order.
    pub fn capsules(&self, q_rad: &JointVector) -> [(Vector3<f64>, Vector3<f64>); 5] {
        let state = self.state(q_rad);
        std::array::from_fn(|k| state.capsule(k))
    }

    /// Length (m) from the wrist's last joint origin to `tool0` (0.04 m on the MotoMINI): how
    /// far a tilt of the tool by 1 rad moves the wrist relative to the tool point.
    pub fn tool_length_m(&self) -> f64 {
        self.tip_local_m.norm()
    }

    /// Joint torques `J_xᵀ F` of a force `force` (N, or any force-like field value) acting at
    /// the point `(1 - t) a + t b` of capsule `link` (Khatib's point subject to potential):
    /// column i of the point's linear Jacobian is `z_i × (x - o_i)`, taken per end point and
    /// combined with the same weights as the point.
    pub fn capsule_point_torque(&self, state: &ArmState, link: usize, t: f64, force: &Vector3<f64>) -> JointVector {
        let (ea, eb) = CAPSULE_ENDS[link];
        let mut tau = JointVector::zeros();
        for (e, w) in [(ea, 1.0 - t), (eb, t)] {
            if w == 0.0 {
                continue;
            }
            let x = state.ends_m[e];
            for i in 0..MOVED_BY[e] {
                tau[i] += w * force.dot(&state.axes[i].cross(&(x - state.origins_m[i])));
            }
        }
        tau
    }

    /// Per-capsule smallest clearance to the spheres and the shapes, and the overall smallest.
    pub(super) fn clearances(
        &self,
        state: &ArmState,
        spheres: &[Sphere],
        shapes: &[Obstacle],
    ) -> ([f64; 5], Clearance) {
        let mut per = [f64::INFINITY; 5];
        let mut worst = Clearance::NONE;
        for (k, c) in per.iter_mut().enumerate() {
            let (a, b) = state.capsule(k);
            nearest(&a, &b, self.radii_m[k], k, spheres, shapes, c, &mut worst);
        }
        (per, worst)
    }

    /// Bound (m) on how far each capsule moves over the joint motion `dq_rad` from `state`
    /// (the module doc's B, the larger of the capsule's two ends).
    pub fn swept_bound_m(&self, state: &ArmState, dq_rad: &JointVector) -> [f64; 5] {
        let dq = dq_rad.abs();
        let mut end_bound = [0.0; ENDS];
        for (e, bound) in end_bound.iter_mut().enumerate() {
            let n = MOVED_BY[e];
            let x = state.ends_m[e];
            let reach = &self.reach_m[e];
            // Motion of x relative to joint j's frame: joints j+1..n, accumulated from the end.
            let mut relative = 0.0;
            let mut sum = 0.0;
            for j in (0..n).rev() {
                let offset = x - state.origins_m[j];
                let r_axis = offset.cross(&state.axes[j]).norm();
                sum += dq[j] * reach[j].min(r_axis + relative);
                relative += dq[j] * reach[j];
            }
            *bound = sum;
        }
        std::array::from_fn(|k| {
            let (a, b) = CAPSULE_ENDS[k];
            end_bound[a].max(end_bound[b])
        })
    }
}

/// The capsules only joint 1 moves (both ends fixed or moved by joint 1 alone, [`LINK_NAMES`]
/// order): the base column and the shoulder. Their clearance is a function of joint 1 alone
/// ([`first_joint_clearance`]), whatever the other joints do.
pub const FIRST_JOINT_LINKS: [usize; 2] = [0, 1];

/// Smallest clearance (m) of the [`FIRST_JOINT_LINKS`] capsules to every sphere with joint 1 at
/// `q1_rad` (the other joints do not move them). No heap allocation.
pub fn first_joint_clearance(model: &ArmModel, q1_rad: f64, spheres: &[Sphere], shapes: &[Obstacle]) -> Clearance {
    let mut q = JointVector::zeros();
    q[0] = q1_rad;
    let state = model.state(&q);
    let mut worst = Clearance { link: FIRST_JOINT_LINKS[0], ..Clearance::NONE };
    for &k in &FIRST_JOINT_LINKS {
        let (a, b) = state.capsule(k);
        let mut lowest = f64::INFINITY;
        nearest(&a, &b, model.radii_m[k], k, spheres, shapes, &mut lowest, &mut worst);
    }
    worst
}

/// The capsule `link` (axis a -> b, radius r) against every sphere and shape: lowers `lowest`
/// (the capsule's smallest clearance so far) and `worst` (the arm's). A shape whose bounding
/// sphere is no nearer than `lowest` is skipped ([`Obstacle::bound_clearance`]). No heap allocation.
#[allow(clippy::too_many_arguments)]
#[inline]
fn nearest(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    r: f64,
    link: usize,
    spheres: &[Sphere],
    shapes: &[Obstacle],
    lowest: &mut f64,
    worst: &mut Clearance,
) {
    for (j, sphere) in spheres.iter().enumerate() {
        let d = segment_clearance(a, b, sphere, r);
        if d < *lowest {
            *lowest = d;
        }
        if d < worst.clearance_m {
            *worst = Clearance { clearance_m: d, link, obstacle: j, shape: None };
        }
    }
    for (j, shape) in shapes.iter().enumerate() {
        if (link == 0 && shape.under_base) || shape.bound_clearance(a, b, r) >= *lowest {
            continue;
        }
        let d = shape.capsule_clearance_below(a, b, r, *lowest);
        if d < *lowest {
            *lowest = d;
        }
        if d < worst.clearance_m {
            *worst = Clearance { clearance_m: d, link, obstacle: spheres.len() + j, shape: Some(shape.name()) };
        }
    }
}

/// Largest distance (m) of a [`FIRST_JOINT_LINKS`] capsule's end from joint 1's axis: how far
/// those capsules move per rad of joint 1 (their clearance changes at most this fast).
pub fn first_joint_radius_m(model: &ArmModel) -> f64 {
    let state = model.state(&JointVector::zeros());
    let (o, axis) = state.joint(0);
    FIRST_JOINT_LINKS
        .iter()
        .flat_map(|&k| {
            let (a, b) = state.capsule(k);
            [a, b]
        })
        .map(|x| (x - o).cross(&axis).norm())
        .fold(0.0, f64::max)
}

/// Smallest clearance (m) of every capsule, the base column included, to every sphere at
/// configuration `q_rad`: the per-point check of an online guard.
pub fn configuration_clearance(model: &ArmModel, q_rad: &JointVector, spheres: &[Sphere]) -> Clearance {
    model.clearances(&model.state(q_rad), spheres, &[]).1
}

/// [`configuration_clearance`] against the spheres and the shapes (indices of the shapes after
/// the spheres'). No heap allocation.
pub fn obstacle_clearance(model: &ArmModel, q_rad: &JointVector, spheres: &[Sphere], shapes: &[Obstacle]) -> Clearance {
    model.clearances(&model.state(q_rad), spheres, shapes).1
}

#[cfg(test)]
mod tests {
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    use super::*;

    fn model() -> ArmModel {
        ArmModel::new("base", [0.035, 0.025, 0.02, 0.005], DEFAULT_BASE_COLUMN_RADIUS_M).unwrap()
    }

    #[test]
    fn capsules_follow_the_urdf_and_the_column_stands_on_base_link() {
        let m = model();
        let c = m.capsules(&JointVector::zeros());
        // `base` is 0.103 m above base_link; joint 2 is 0.02 m forward of joint 1.
        assert!((c[0].0 - Vector3::new(0.0, 0.0, -0.103)).norm() < 1e-12, "{:?}", c[0].0);
        assert!((c[0].1 - Vector3::new(0.02, 0.0, 0.0)).norm() < 1e-12);
        assert!((c[4].1 - Vector3::new(0.185, 0.0, 0.125)).norm() < 1e-9);
        let in_base_link = ArmModel::new("base_link", [0.035, 0.025, 0.02, 0.005], 0.055).unwrap();
        assert!(in_base_link.capsules(&JointVector::zeros())[0].0.norm() < 1e-12);
    }

    #[test]
    fn the_first_joint_links_move_with_joint_1_alone() {
        // Both ends of each are moved by joint 1 at most.
        for &k in &FIRST_JOINT_LINKS {
            let (a, b) = CAPSULE_ENDS[k];
            assert!(MOVED_BY[a] <= 1 && MOVED_BY[b] <= 1, "link {k}");
        }
        let m = model();
        let spheres = [Sphere { center_m: Vector3::new(0.09, 0.02, -0.01), radius_m: 0.015 }];
        let mut rng = StdRng::seed_from_u64(7);
        let limits = m.chain().limits().clone();
        for _ in 0..50 {
            let q = JointVector::from_fn(|i, _| rng.gen_range(limits[i].lower_rad..limits[i].upper_rad));
            let c = first_joint_clearance(&m, q[0], &spheres, &[]);
            let state = m.state(&q);
            let direct = FIRST_JOINT_LINKS
                .iter()
                .map(|&k| {
                    let (a, b) = state.capsule(k);
                    segment_clearance(&a, &b, &spheres[0], m.radii_m()[k])
                })
                .fold(f64::INFINITY, f64::min);
            assert!((c.clearance_m - direct).abs() < 1e-12, "{c:?} {direct}");
        }
        // Joint 2's origin is 0.02 m off joint 1's axis.
        assert!((first_joint_radius_m(&m) - 0.02).abs() < 1e-9, "{}", first_joint_radius_m(&m));
    }

    #[test]
    fn the_bound_covers_every_sampled_motion() {
        let m = model();
        let mut rng = StdRng::seed_from_u64(3);
        let limits = m.chain().limits().clone();
        for _ in 0..300 {
            let q_a = JointVector::from_fn(|i, _| rng.gen_range(limits[i].lower_rad..limits[i].upper_rad));
            let dq = JointVector::from_fn(|_, _| rng.gen_range(-0.3..0.3));
            let start = m.state(&q_a);
            let bound = m.swept_bound_m(&start, &dq);
            for k in 1..=50 {
                let s = k as f64 / 50.0;
                let here = m.state(&(q_a + s * dq));
                for link in 0..5 {
                    let (a0, b0) = start.capsule(link);
                    let (a1, b1) = here.capsule(link);
                    let moved = (a1 - a0).norm().max((b1 - b0).norm());
                    assert!(
                        moved <= s * bound[link] + 1e-12,
                        "link {link}: moved {moved} > {} at s {s}",
                        s * bound[link]
                    );
                }
            }
        }
    }
}
