//! The local-minimum escape of the APF planners: where it starts (the tangent of the blocking
//! sphere, or the arm's constraint) and how its direction is carried along the surface.

use nalgebra::Vector3;

use super::Fields;
use crate::arm::scene::Scene;
use crate::planner::field;

/// An escape under way.
pub(super) struct Escape {
    /// The obstacle being followed (the nearest one, updated every step).
    obstacle: usize,
    tangent: Vector3<f64>,
    pub(super) steps: usize,
    /// d(p, goal) where the stall was detected.
    pub(super) hit_goal_distance_m: f64,
    /// Arm-aware stalls (the arm, not the end-effector, is blocked): the escape direction. It
    /// starts as the attraction's part off the arm's push (straight up when they
    /// are opposed) and is turned off the push at every step (it follows the arm's constraint).
    pub(super) arm: Option<Vector3<f64>>,
}

impl Escape {
    /// The escape that starts at `p` (the point of last progress) from the fields there: along
    /// the nearest sphere's tangent, or, when the arm's repulsion `f_arm` dominates the
    /// end-effector's, along the arm's constraint (the attraction without its part against the
    /// arm's push, or straight up when they are opposed). `incoming` is the step that led to p.
    pub(super) fn start(
        scene: &Scene,
        p: &Vector3<f64>,
        f: &Fields,
        f_arm: &Vector3<f64>,
        r_thick: f64,
        incoming: &Vector3<f64>,
    ) -> Escape {
        let sphere = &scene.obstacles[f.nearest];
        let normal = (p - sphere.center_m).normalize();
        let ee_rep = f.f_rep - f_arm;
        let arm = (f_arm.norm() > ee_rep.norm()).then(|| {
            let push = f_arm.normalize();
            let slide = f.f_att - f.f_att.dot(&push) * push;
            if slide.norm() > 0.2 * f.f_att.norm() {
                slide.normalize()
            } else {
                Vector3::z()
            }
        });
        Escape {
            obstacle: f.nearest,
            tangent: escape_tangent(scene, p, &normal, f.nearest, r_thick, incoming),
            steps: 0,
            hit_goal_distance_m: f.d_goal,
            arm,
        }
    }
}

/// The escape direction at the start of an escape: the goal direction's tangential part on
/// the blocking sphere; for a head-on stall (no tangential part), the tangent with the most
/// room from the other obstacles that does not turn back against the `incoming` step.
fn escape_tangent(
    scene: &Scene,
    p: &Vector3<f64>,
    normal: &Vector3<f64>,
    blocking: usize,
    r_thick: f64,
    incoming: &Vector3<f64>,
) -> Vector3<f64> {
    let to_goal = (scene.goal_m - p).normalize();
    let tangential = to_goal - to_goal.dot(normal) * normal;
    if tangential.norm() > 0.2 {
        return tangential.normalize();
    }
    // Head-on: candidates in the tangent plane, scored by the clearance they lead to.
    let a = normal.cross(&Vector3::z());
    let a = if a.norm() < 0.1 { normal.cross(&Vector3::x()) } else { a };
    let a = a.normalize();
    let b = normal.cross(&a);
    let probe = 0.05;
    let mut best = (f64::NEG_INFINITY, a);
    for k in 0..8 {
        let angle = k as f64 * std::f64::consts::FRAC_PI_4;
        let t = angle.cos() * a + angle.sin() * b;
        let q = p + probe * t;
        let room = scene
            .obstacles
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != blocking)
            .map(|(_, s)| field::surface_distance(&q, s, r_thick).0)
            .fold(f64::INFINITY, f64::min);
        // Prefer room; never turn back (no zig-zag); among equal room prefer going up (+z).
        let back = if t.dot(incoming) < 0.0 { 1.0 } else { 0.0 };
        let score = room.min(1.0) - back + 1e-3 * t.z;
        if score > best.0 {
            best = (score, t);
        }
    }
    best.1
}

/// Carries the escape tangent along the surface being followed: projects it on the tangent
/// plane, at p, of the nearest sphere (switching spheres where a cluster's spheres meet).
pub(super) fn carried_tangent(scene: &Scene, e: &mut Escape, nearest: usize, p: &Vector3<f64>) -> Vector3<f64> {
    if nearest != usize::MAX {
        e.obstacle = nearest;
    }
    let sphere = &scene.obstacles[e.obstacle];
    let normal = (p - sphere.center_m).normalize();
    let t = e.tangent - e.tangent.dot(&normal) * normal;
    if t.norm() > 1e-9 {
        e.tangent = t.normalize();
    }
    e.tangent
}
