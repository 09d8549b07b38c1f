//! The arm's volumes: every link as one or more capsules attached to the frames of the URDF
//! chain, the base column and the user's tool included, and how far each can move over a joint
//! motion.
//!
//! The capsules come from the URDF ([`super::link_volumes`]): the collision geometry of every
//! link fixed to the chain (primitives and meshes bounded by capsules,
//! [`super::capsule_fit`]), or, for the links a URDF gives no collision geometry, the skeleton
//! capsules between points of the chain ([`Chain::joint_frames`]) with the scene's radii: the
//! base column (the origin of the first joint's parent link, `base_link`, up to joint 2's
//! origin, radius `arm.base_column_radius_m`, default [`DEFAULT_BASE_COLUMN_RADIUS_M`]), then
//! shoulder (joint 1 to joint 2), upper arm (joint 2 to joint 3), forearm (joint 3 to the
//! wrist centre, joint 4) and wrist + tool (wrist centre to the tip frame), radii from the
//! scene's `arm.link_radii` ([`SKELETON_NAMES`]; the bundled `urdf/motomini.urdf` has no
//! collision geometry and gives exactly these five). Each capsule end is a point fixed in one
//! frame: the planning frame, or a joint's frame after its rotation. The clearance of a capsule
//! to a sphere is the distance between its axis segment and the sphere's centre minus both
//! radii (eq. 9 generalised to a segment, [`segment_clearance`]): [`configuration_clearance`]
//! at one configuration.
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
//! Fixed-size nalgebra types only (at most [`MAX_CAPSULES`] capsules); no heap allocation.

use nalgebra::Vector3;

pub use super::link_name::LinkName;
use super::link_volumes::{bundled_description, ArmModelError, RobotDescription};
pub use super::link_volumes::{ArmRadii, Attachment, LinkCapsule, SKELETON_NAMES};
use super::scene::{ArmParams, Scene};
pub use super::scene::{DEFAULT_BASE_COLUMN_RADIUS_M, DEFAULT_MIN_CLEARANCE_M};
use super::shape::{Obstacle, ShapeName};
use super::sphere::{segment_clearance, Sphere};
use super::srdf::DisabledPair;
use crate::kinematics::{Chain, JointVector, DOF};

/// Most capsules an arm model holds (fixed-size state, no allocation per cycle).
pub const MAX_CAPSULES: usize = 24;

/// The arm's capsules and the constants of the swept-motion bound, for one planning frame.
#[derive(Clone, Debug)]
pub struct ArmModel {
    chain: Chain,
    count: usize,
    capsules: [LinkCapsule; MAX_CAPSULES],
    radii_m: [f64; MAX_CAPSULES],
    /// Each joint's rotation axis in its own frame.
    local_axes: [Vector3<f64>; DOF],
    /// `reach_m[k][end][j]`: upper bound of |x - o_j| (m) over all configurations for the end
    /// point x of capsule k, for the joints j that move it (the link lengths from joint j).
    reach_m: [[[f64; DOF]; 2]; MAX_CAPSULES],
    /// Length (m) from the last joint's origin to the tip frame.
    tool_length_m: f64,
    /// Link pairs an SRDF's `disable_collisions` leaves out of the self-collision check
    /// ([`super::self_collision::SelfPairs::for_model`]).
    disabled_collisions: Vec<DisabledPair>,
}

/// The arm at one configuration: the capsules' end points and the joints' origins and axes.
#[derive(Clone, Copy, Debug)]
pub struct ArmState {
    pub q_rad: JointVector,
    /// Each capsule's two end points in the planning frame (m), [`ArmModel::capsule_spec`] order.
    ends_m: [[Vector3<f64>; 2]; MAX_CAPSULES],
    origins_m: [Vector3<f64>; DOF],
    axes: [Vector3<f64>; DOF],
}

impl ArmState {
    /// End points (m) of capsule `link`.
    pub fn capsule(&self, link: usize) -> (Vector3<f64>, Vector3<f64>) {
        let [a, b] = self.ends_m[link];
        (a, b)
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
    /// Its capsule (index into the model's capsules) and obstacle: an index of the spheres, then
    /// of the shapes after them (`spheres.len() + k` is shape k).
    pub link: usize,
    pub obstacle: usize,
    /// The capsule's link name (a URDF link, or a [`SKELETON_NAMES`] name).
    pub link_name: LinkName,
    /// The shape's kind and id when the obstacle is one of the shapes (None: a sphere).
    pub shape: Option<ShapeName>,
    /// The other link when the nearest thing is another volume of the arm itself
    /// ([`super::self_collision`]; `obstacle` is then [`SELF_OBSTACLE`]).
    pub other_link: Option<LinkName>,
}

/// The obstacle index of a [`Clearance`] between two of the arm's own volumes.
pub const SELF_OBSTACLE: usize = usize::MAX;

impl Clearance {
    /// Nothing near: +∞.
    pub const NONE: Clearance = Clearance {
        clearance_m: f64::INFINITY,
        link: 0,
        obstacle: 0,
        link_name: LinkName::empty(),
        shape: None,
        other_link: None,
    };

    /// The obstacle as refusals name it: `obstacles[i]` for a sphere, the kind and id of a
    /// shape, `link `…`` for another volume of the arm.
    pub fn obstacle_name(&self) -> String {
        match (self.other_link, self.shape) {
            (Some(link), _) => format!("link `{link}`"),
            (None, Some(name)) => name.to_string(),
            (None, None) => format!("obstacles[{}]", self.obstacle),
        }
    }
}

impl ArmModel {
    /// The MotoMINI (`urdf/motomini.urdf`) in planning frame `frame`, with the capsule radii
    /// [shoulder, upper_arm, forearm, wrist_tool] (`arm.link_radii`) and the base column's radius (m).
    pub fn new(frame: &str, link_radii_m: [f64; 4], base_column_radius_m: f64) -> Result<ArmModel, ArmModelError> {
        let radii = ArmRadii::new(link_radii_m, base_column_radius_m);
        ArmModel::from_description(&bundled_description(), frame, crate::kinematics::DEFAULT_TIP_FRAME, &radii)
    }

    /// The arm of a URDF (`robot_description`) from `frame` to `tip_frame`: every link's
    /// collision geometry bounded by capsules, the skeleton capsules of `radii` where a URDF
    /// gives none ([`super::link_volumes`]). Refused, naming the source, link and field, for
    /// a tip frame not in the chain, an unsupported joint, a mesh that cannot be read, or a
    /// moving link without collision geometry beside links with it.
    pub fn from_description(
        description: &RobotDescription,
        frame: &str,
        tip_frame: &str,
        radii: &ArmRadii,
    ) -> Result<ArmModel, ArmModelError> {
        let (chain, capsules) = super::link_volumes::link_capsules(description, frame, tip_frame, radii)?;
        ArmModel::from_capsules(chain, &capsules, description.source_name)
    }

    /// The model of `capsules` on `chain` (at most [`MAX_CAPSULES`]; `source_name` names the
    /// URDF in the refusal).
    pub fn from_capsules(chain: Chain, capsules: &[LinkCapsule], source_name: &str) -> Result<ArmModel, ArmModelError> {
        if capsules.len() > MAX_CAPSULES {
            return Err(ArmModelError::TooManyCapsules {
                source_name: source_name.to_string(),
                count: capsules.len(),
                max: MAX_CAPSULES,
            });
        }
        let q0 = JointVector::zeros();
        let frames = chain.joint_frames(&q0);
        let (tip, jacobian) = chain.forward_and_jacobian(&q0);
        let local_axes = std::array::from_fn(|j| {
            let world = Vector3::new(jacobian[(3, j)], jacobian[(4, j)], jacobian[(5, j)]);
            frames[j].rotation.inverse() * world
        });
        let tool_length_m = (tip.translation.vector - frames[DOF - 1].translation.vector).norm();
        // Link lengths: |o_m - o_{m-1}| is the same at every configuration.
        let o = |j: usize| frames[j].translation.vector;
        let link_m: [f64; DOF] = std::array::from_fn(|m| if m == 0 { 0.0 } else { (o(m) - o(m - 1)).norm() });
        // A point fixed in frame k (joint k's, k >= 1) is link_m[j+1..k] plus its offset from o_{k-1}.
        let reach = |end: &Attachment| -> [f64; DOF] {
            std::array::from_fn(|j| {
                if j < end.frame {
                    link_m[j + 1..end.frame].iter().sum::<f64>() + end.local_m.norm()
                } else {
                    0.0
                }
            })
        };
        let none = LinkCapsule {
            link: LinkName::empty(),
            a: Attachment { frame: 0, local_m: Vector3::zeros() },
            b: Attachment { frame: 0, local_m: Vector3::zeros() },
            radius_m: 0.0,
        };
        let mut model = ArmModel {
            chain,
            count: capsules.len(),
            capsules: [none; MAX_CAPSULES],
            radii_m: [0.0; MAX_CAPSULES],
            local_axes,
            reach_m: [[[0.0; DOF]; 2]; MAX_CAPSULES],
            tool_length_m,
            disabled_collisions: Vec::new(),
        };
        for (k, c) in capsules.iter().enumerate() {
            model.capsules[k] = *c;
            model.radii_m[k] = c.radius_m;
            model.reach_m[k] = [reach(&c.a), reach(&c.b)];
        }
        Ok(model)
    }

    /// The MotoMINI in planning frame `frame` with the default capsules ([`ArmParams::default`]'s
    /// `link_radii` and base column): the arm model wherever no scene gives one.
    pub fn with_default_radii(frame: &str) -> Result<ArmModel, ArmModelError> {
        let arm = ArmParams::default();
        ArmModel::new(frame, arm.link_radii, arm.base_column_radius_m)
    }

    /// The arm of `scene` (its frame and `arm.link_radii`) with the given base column radius (m).
    pub fn for_scene(scene: &Scene, base_column_radius_m: f64) -> Result<ArmModel, ArmModelError> {
        ArmModel::new(&scene.frame, scene.arm.link_radii, base_column_radius_m)
    }

    /// The same arm with the link pairs of an SRDF's `disable_collisions` ([`super::srdf`])
    /// left out of the self-collision check, wherever the model goes.
    pub fn with_disabled_collisions(mut self, disabled: &[DisabledPair]) -> ArmModel {
        self.disabled_collisions.extend_from_slice(disabled);
        self
    }

    /// The SRDF pairs left out of the self-collision check.
    pub fn disabled_collisions(&self) -> &[DisabledPair] {
        &self.disabled_collisions
    }

    /// The chain from the planning frame to the tip frame.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Number of capsules.
    pub fn capsule_count(&self) -> usize {
        self.count
    }

    /// Capsule `k` as built (its link, ends and radius).
    pub fn capsule_spec(&self, k: usize) -> &LinkCapsule {
        &self.capsules[k]
    }

    /// The link name of capsule `k`.
    pub fn link_name(&self, k: usize) -> LinkName {
        self.capsules[k].link
    }

    /// Capsule radii (m), capsule order.
    pub fn radii_m(&self) -> &[f64] {
        &self.radii_m[..self.count]
    }

    /// The arm at `q_rad`: one pass over the chain.
    pub fn state(&self, q_rad: &JointVector) -> ArmState {
        let frames = self.chain.joint_frames(q_rad);
        let origins_m: [Vector3<f64>; DOF] = std::array::from_fn(|j| frames[j].translation.vector);
        let axes = std::array::from_fn(|j| frames[j].rotation * self.local_axes[j]);
        let place = |end: &Attachment| {
            if end.frame == 0 {
                end.local_m
            } else {
                let f = &frames[end.frame - 1];
                f.translation.vector + f.rotation * end.local_m
            }
        };
        let mut ends_m = [[Vector3::zeros(); 2]; MAX_CAPSULES];
        for (k, c) in self.capsules[..self.count].iter().enumerate() {
            ends_m[k] = [place(&c.a), place(&c.b)];
        }
        ArmState { q_rad: *q_rad, ends_m, origins_m, axes }
    }

    /// The capsules' end points (m) at `q_rad`, capsule order (unused entries zero).
    pub fn capsules(&self, q_rad: &JointVector) -> [(Vector3<f64>, Vector3<f64>); MAX_CAPSULES] {
        let state = self.state(q_rad);
        std::array::from_fn(|k| state.capsule(k))
    }

    /// Length (m) from the wrist's last joint origin to the tip frame (0.04 m on the MotoMINI
    /// to `tool0`): how far a tilt of the tool by 1 rad moves the wrist relative to the tool point.
    pub fn tool_length_m(&self) -> f64 {
        self.tool_length_m
    }

    /// Joint torques `J_xᵀ F` of a force `force` (N, or any force-like field value) acting at
    /// the point `(1 - t) a + t b` of capsule `link` (Khatib's point subject to potential):
    /// column i of the point's linear Jacobian is `z_i × (x - o_i)`, taken per end point and
    /// combined with the same weights as the point.
    pub fn capsule_point_torque(&self, state: &ArmState, link: usize, t: f64, force: &Vector3<f64>) -> JointVector {
        let c = &self.capsules[link];
        let mut tau = JointVector::zeros();
        for (e, (end, w)) in [(c.a, 1.0 - t), (c.b, t)].into_iter().enumerate() {
            if w == 0.0 {
                continue;
            }
            let x = state.ends_m[link][e];
            for i in 0..end.frame {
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
    ) -> ([f64; MAX_CAPSULES], Clearance) {
        let mut per = [f64::INFINITY; MAX_CAPSULES];
        let mut worst = Clearance::NONE;
        for (k, c) in per.iter_mut().enumerate().take(self.count) {
            let (a, b) = state.capsule(k);
            nearest(&a, &b, self.radii_m[k], self.link_of(k), spheres, shapes, c, &mut worst);
        }
        (per, worst)
    }

    /// Bound (m) on how far each capsule moves over the joint motion `dq_rad` from `state`
    /// (the module doc's B, the larger of the capsule's two ends).
    pub fn swept_bound_m(&self, state: &ArmState, dq_rad: &JointVector) -> [f64; MAX_CAPSULES] {
        let dq = dq_rad.abs();
        let mut out = [0.0; MAX_CAPSULES];
        for (k, bound) in out.iter_mut().enumerate().take(self.count) {
            let c = &self.capsules[k];
            for (e, end) in [c.a, c.b].iter().enumerate() {
                let x = state.ends_m[k][e];
                let reach = &self.reach_m[k][e];
                // Motion of x relative to joint j's frame: joints j+1..n, accumulated from the end.
                let mut relative = 0.0;
                let mut sum = 0.0;
                for j in (0..end.frame).rev() {
                    let offset = x - state.origins_m[j];
                    let r_axis = offset.cross(&state.axes[j]).norm();
                    sum += dq[j] * reach[j].min(r_axis + relative);
                    relative += dq[j] * reach[j];
                }
                *bound = f64::max(*bound, sum);
            }
        }
        out
    }

    /// The capsules only joint 1 moves (both ends in the planning frame or joint 1's frame):
    /// their clearance is a function of joint 1 alone ([`first_joint_clearance`]).
    pub fn first_joint_links(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.count).filter(|&k| self.on_base(k))
    }

    /// Whether only joint 1 moves capsule `k` (both ends fixed in the planning frame or in
    /// joint 1's): it stands on the base.
    fn on_base(&self, k: usize) -> bool {
        self.capsules[k].a.frame <= 1 && self.capsules[k].b.frame <= 1
    }

    /// Capsule `k` as [`nearest`] judges it.
    fn link_of(&self, k: usize) -> CapsuleOf {
        CapsuleOf { index: k, name: self.capsules[k].link, on_base: self.on_base(k) }
    }
}

/// Smallest clearance (m) of the capsules only joint 1 moves ([`ArmModel::first_joint_links`]:
/// on the MotoMINI the base column and the shoulder) to every sphere and shape with joint 1 at
/// `q1_rad` (the other joints do not move them). No heap allocation.
pub fn first_joint_clearance(model: &ArmModel, q1_rad: f64, spheres: &[Sphere], shapes: &[Obstacle]) -> Clearance {
    let mut q = JointVector::zeros();
    q[0] = q1_rad;
    let state = model.state(&q);
    let mut worst = Clearance::NONE;
    for k in model.first_joint_links() {
        let (a, b) = state.capsule(k);
        let mut lowest = f64::INFINITY;
        nearest(&a, &b, model.radii_m[k], model.link_of(k), spheres, shapes, &mut lowest, &mut worst);
    }
    worst
}

/// Which capsule [`nearest`] judges: its index, link name, and whether only joint 1 moves it
/// ([`ArmModel::first_joint_links`]: it stands on the base, so a plane under the base is not
/// checked against it).
#[derive(Clone, Copy)]
struct CapsuleOf {
    index: usize,
    name: LinkName,
    on_base: bool,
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
    link: CapsuleOf,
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
            *worst = Clearance {
                clearance_m: d,
                link: link.index,
                obstacle: j,
                link_name: link.name,
                shape: None,
                other_link: None,
            };
        }
    }
    for (j, shape) in shapes.iter().enumerate() {
        if (link.on_base && shape.under_base) || shape.bound_clearance(a, b, r) >= *lowest {
            continue;
        }
        let d = shape.capsule_clearance_below(a, b, r, *lowest);
        if d < *lowest {
            *lowest = d;
        }
        if d < worst.clearance_m {
            *worst = Clearance {
                clearance_m: d,
                link: link.index,
                obstacle: spheres.len() + j,
                link_name: link.name,
                shape: Some(shape.name()),
                other_link: None,
            };
        }
    }
}

/// Largest distance (m) of a [`ArmModel::first_joint_links`] capsule's end from joint 1's axis:
/// how far those capsules move per rad of joint 1 (their clearance changes at most this fast).
pub fn first_joint_radius_m(model: &ArmModel) -> f64 {
    let state = model.state(&JointVector::zeros());
    let (o, axis) = state.joint(0);
    model
        .first_joint_links()
        .flat_map(|k| {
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
        let m = model();
        // The base column and the shoulder, moved by joint 1 at most.
        assert_eq!(m.first_joint_links().collect::<Vec<_>>(), [0, 1]);
        let spheres = [Sphere { center_m: Vector3::new(0.09, 0.02, -0.01), radius_m: 0.015 }];
        let mut rng = StdRng::seed_from_u64(7);
        let limits = m.chain().limits().clone();
        for _ in 0..50 {
            let q = JointVector::from_fn(|i, _| rng.gen_range(limits[i].lower_rad..limits[i].upper_rad));
            let c = first_joint_clearance(&m, q[0], &spheres, &[]);
            let state = m.state(&q);
            let direct = m
                .first_joint_links()
                .map(|k| {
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
                for link in 0..m.capsule_count() {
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
