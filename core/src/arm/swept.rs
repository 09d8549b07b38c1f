//! Continuous whole-arm clearance: every link capsule of the [`ArmModel`], the base column
//! included, against every sphere and shape ([`super::shape`]), certified **between** two
//! configurations by a bound on the swept motion (no sampling), for the whole-arm planner
//! (`planner::whole_arm`) and the online guard (through [`super::validity`]).
//!
//! Each capsule's clearance is certified by [`super::bisection`]: the bound holds for any
//! obstacle, since a capsule's distance to a fixed set changes by at most the capsule's motion
//! (it is 1-Lipschitz in it), and a shape's clearance is never above the true one
//! ([`super::shape`]). A midpoint below the margin is a [`Collision`]; a piece the bound cannot
//! decide within [`bisection::MAX_BISECTION_DEPTH`] halvings is an unresolved one: the segment is
//! never called clear without a proof.
//!
//! Fixed-size nalgebra types only; no heap allocation.

use thiserror::Error;

use super::bisection::{self, lower_bound, Distances, MotionBounds};
use super::model::{ArmModel, ArmState, Clearance, LinkName, MAX_CAPSULES};
use super::shape::{Obstacle, ShapeName};
use super::sphere::Sphere;
use crate::kinematics::JointVector;

/// Why [`segment_clear`] does not certify a segment.
#[derive(Clone, Copy, Debug, PartialEq, Error)]
#[error("{}", describe(self))]
pub struct Collision {
    /// Where on the segment (0 at its start, 1 at its end).
    pub s: f64,
    /// The configuration there (rad).
    pub q_rad: JointVector,
    /// The capsule (index into the model's) and obstacle closest there (an index of the spheres,
    /// then of the shapes after them), and their clearance (m).
    pub link: usize,
    /// The capsule's link name.
    pub link_name: LinkName,
    pub obstacle: usize,
    /// The shape's kind and id when the obstacle is a shape (None: a sphere).
    pub shape: Option<ShapeName>,
    pub clearance_m: f64,
    /// The margin asked for (m).
    pub margin_m: f64,
    /// True when no configuration below the margin was found but the bound could not certify
    /// the piece within [`bisection::MAX_BISECTION_DEPTH`] bisections (clearance within ~2^-24 of the
    /// segment's motion of the margin).
    pub unresolved: bool,
}

impl Collision {
    /// The obstacle as refusals name it: `obstacles[i]` for a sphere, the kind and id of a shape.
    pub fn obstacle_name(&self) -> String {
        match self.shape {
            Some(name) => name.to_string(),
            None => format!("obstacles[{}]", self.obstacle),
        }
    }
}

fn describe(c: &Collision) -> String {
    let what = if c.unresolved { "cannot be certified clear of" } else { "comes within the margin of" };
    let obstacle = c.obstacle_name();
    format!(
        "link `{}` {what} {obstacle} at s = {:.4} of the segment: clearance {:.4} mm, margin {:.4} mm",
        c.link_name,
        c.s,
        c.clearance_m * 1e3,
        c.margin_m * 1e3
    )
}

/// A configuration with its clearances, a node of the bisection.
#[derive(Clone, Copy)]
struct Node {
    state: ArmState,
    per_link_m: [f64; MAX_CAPSULES],
    worst: Clearance,
}

/// Certifies the joint-space segment `q_a -> q_b` (linear in the joints): every capsule stays
/// at least `margin_m` from every sphere over the whole motion. `Ok` is a certified lower
/// bound (m, >= margin) of the smallest clearance over the segment; `Err` is the first place
/// found below the margin (or where the bound could not decide, [`Collision::unresolved`]).
pub fn segment_clear(
    model: &ArmModel,
    q_a: &JointVector,
    q_b: &JointVector,
    spheres: &[Sphere],
    margin_m: f64,
) -> Result<f64, Collision> {
    segment_clear_among(model, q_a, q_b, spheres, &[], margin_m)
}

/// The obstacles of one check: spheres, then shapes; and how many capsules the model has.
struct World<'a> {
    spheres: &'a [Sphere],
    shapes: &'a [Obstacle],
    capsules: usize,
}

impl Distances for World<'_> {
    type Node = Node;
    type Failure = Collision;

    fn node(&self, model: &ArmModel, q_rad: &JointVector) -> Node {
        let state = model.state(q_rad);
        let (per_link_m, worst) = model.clearances(&state, self.spheres, self.shapes);
        Node { state, per_link_m, worst }
    }

    fn state(node: &Node) -> &ArmState {
        &node.state
    }

    fn worst_m(node: &Node) -> f64 {
        node.worst.clearance_m
    }

    fn lower_bound_m(&self, a: &Node, b: &Node, bound_a: &MotionBounds, bound_b: &MotionBounds) -> f64 {
        (0..self.capsules)
            .map(|k| lower_bound(a.per_link_m[k], b.per_link_m[k], bound_a[k], bound_b[k]))
            .fold(f64::INFINITY, f64::min)
    }

    fn failure(&self, node: &Node, s: f64, margin_m: f64, unresolved: bool) -> Collision {
        Collision {
            s,
            q_rad: node.state.q_rad,
            link: node.worst.link,
            link_name: node.worst.link_name,
            obstacle: node.worst.obstacle,
            shape: node.worst.shape,
            clearance_m: node.worst.clearance_m,
            margin_m,
            unresolved,
        }
    }
}

/// [`segment_clear`] against the spheres and the shapes (obstacle indices of the shapes after
/// the spheres'). No heap allocation.
pub fn segment_clear_among(
    model: &ArmModel,
    q_a: &JointVector,
    q_b: &JointVector,
    spheres: &[Sphere],
    shapes: &[Obstacle],
    margin_m: f64,
) -> Result<f64, Collision> {
    if spheres.is_empty() && shapes.is_empty() {
        return Ok(f64::INFINITY);
    }
    let world = World { spheres, shapes, capsules: model.capsule_count() };
    bisection::certify(&world, model, q_a, q_b, margin_m)
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::arm::model::{configuration_clearance, DEFAULT_BASE_COLUMN_RADIUS_M};

    fn model() -> ArmModel {
        ArmModel::new("base", [0.035, 0.025, 0.02, 0.005], DEFAULT_BASE_COLUMN_RADIUS_M).unwrap()
    }

    #[test]
    fn a_motion_through_a_sphere_is_a_collision_and_one_beside_it_is_clear() {
        let m = model();
        let q_a = JointVector::new(-0.6, 0.3, -0.2, 0.0, -0.5, 0.0);
        let q_b = JointVector::new(0.6, 0.3, -0.2, 0.0, -0.5, 0.0);
        // Sphere at the forearm's height on the arc the forearm sweeps (q1 = 0 in between).
        let mid = m.state(&JointVector::new(0.0, 0.3, -0.2, 0.0, -0.5, 0.0));
        let (f0, f1) = mid.capsule(3);
        let centre = 0.5 * (f0 + f1);
        let spheres = [Sphere { center_m: centre + Vector3::new(0.0, 0.0, 0.045), radius_m: 0.03 }];
        let e = segment_clear(&m, &q_a, &q_b, &spheres, 0.005).unwrap_err();
        assert!(!e.unresolved && e.clearance_m < 0.005 && e.s > 0.0 && e.s < 1.0, "{e}");
        // Both ends are clear: only the motion between them collides.
        assert!(configuration_clearance(&m, &q_a, &spheres).clearance_m > 0.005);
        assert!(configuration_clearance(&m, &q_b, &spheres).clearance_m > 0.005);
        let far = [Sphere { center_m: centre + Vector3::new(0.0, 0.0, 0.2), radius_m: 0.03 }];
        let lb = segment_clear(&m, &q_a, &q_b, &far, 0.005).unwrap();
        assert!(lb >= 0.005 && lb <= configuration_clearance(&m, &q_a, &far).clearance_m);
    }

    #[test]
    fn boxes_cylinders_and_the_table_are_certified_like_spheres_and_named_by_kind_and_id() {
        use crate::arm::model::obstacle_clearance;
        use crate::arm::shape::{Cuboid, Cylinder, Obstacle, Plane, Shape, ShapeId};
        use nalgebra::Rotation3;
        let m = model();
        let q_a = JointVector::new(-0.6, 0.3, -0.2, 0.0, -0.5, 0.0);
        let q_b = JointVector::new(0.6, 0.3, -0.2, 0.0, -0.5, 0.0);
        let mid = m.state(&JointVector::new(0.0, 0.3, -0.2, 0.0, -0.5, 0.0));
        let (f0, f1) = mid.capsule(3);
        let centre = 0.5 * (f0 + f1) + Vector3::new(0.0, 0.0, 0.045);
        let rotation = Rotation3::from_euler_angles(0.2, 0.1, 0.7);
        let id = |t| ShapeId::new(t).unwrap();
        let block = Obstacle::new(
            Shape::Box(Cuboid { center_m: centre, rotation, half_extents_m: Vector3::new(0.03, 0.02, 0.025) }),
            id("block"),
        );
        let post = Obstacle::new(
            Shape::Cylinder(Cylinder { center_m: centre, rotation, radius_m: 0.025, half_length_m: 0.03 }),
            id("post"),
        );
        for (shape, name) in [(block, "box `block`"), (post, "cylinder `post`")] {
            let e = segment_clear_among(&m, &q_a, &q_b, &[], &[shape], 0.005).unwrap_err();
            assert!(!e.unresolved && e.s > 0.0 && e.s < 1.0 && e.obstacle == 0, "{e}");
            assert!(e.to_string().contains(&format!("comes within the margin of {name} at s")), "{e}");
            // Indices of shapes follow the spheres'.
            let far = [Sphere { center_m: Vector3::new(0.0, 0.5, 0.5), radius_m: 0.01 }];
            assert_eq!(segment_clear_among(&m, &q_a, &q_b, &far, &[shape], 0.005).unwrap_err().obstacle, 1);
            // Lifted out of the way it is certified, by a bound below every sampled clearance.
            let mut lifted = shape;
            match &mut lifted.shape {
                Shape::Box(b) => b.center_m.z += 0.2,
                Shape::Cylinder(c) => c.center_m.z += 0.2,
                _ => unreachable!(),
            }
            let lb = segment_clear_among(&m, &q_a, &q_b, &[], &[lifted], 0.005).unwrap();
            for k in 0..=200 {
                let q = q_a + (q_b - q_a) * (k as f64 / 200.0);
                assert!(lb <= obstacle_clearance(&m, &q, &[], &[lifted]).clearance_m + 1e-12);
            }
        }
        // A wall 20 mm beyond the tool (solid outward from the base), and the joint motion
        // that stretches the tool outward most.
        // The tool point: the far end of the last capsule (the wrist and tool).
        let tool = |q: &JointVector| m.state(q).capsule(m.capsule_count() - 1).1;
        let tool_a = tool(&q_a);
        let out = Vector3::new(tool_a.x, tool_a.y, 0.0).normalize();
        let down = [(1, 0.4), (1, -0.4), (2, 0.4), (2, -0.4)]
            .iter()
            .map(|&(j, d)| {
                let mut q = q_a;
                q[j] += d;
                q
            })
            .max_by(|p, q| out.dot(&tool(p)).total_cmp(&out.dot(&tool(q))))
            .unwrap();
        let state_a = m.state(&q_a);
        let reach = (0..m.capsule_count())
            .flat_map(|k| {
                let (a, b) = state_a.capsule(k);
                [a, b]
            })
            .map(|e| out.dot(&e))
            .fold(f64::NEG_INFINITY, f64::max);
        let wall = Obstacle::new(Shape::Plane(Plane { point_m: (reach + 0.04) * out, normal: -out }), id("wall"));
        let e = segment_clear_among(&m, &q_a, &down, &[], &[wall], 0.005).unwrap_err();
        assert!(e.s > 0.0 && e.to_string().contains("comes within the margin of plane `wall`"), "{e}");
        assert!(segment_clear_among(&m, &q_a, &q_a, &[], &[wall], 0.005).is_ok());
    }
}
