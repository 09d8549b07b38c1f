//! Seeded random scenes for the benchmark: 1 to 6 spheres between a start and a goal inside
//! the MotoMINI's reach.
//!
//! Start and goal are drawn in the `base` frame in a cylindrical shell the arm reaches with its
//! tool pointing down: distance from the base axis 0.16 to 0.28 m, azimuth ±90° (in front of
//! the robot), height -0.12 to 0.08 m, at least 0.1 m apart (tool-down IK finds every point of
//! this shell; it fails below about 0.14 m from the axis at heights -0.12 to 0 m, and below
//! -0.18 m; `tests/planner_random.rs` checks all 1000 scenes' start and goal). Each sphere has a radius of
//! 0.01 to 0.035 m and a centre on the start-goal segment (at 15 % to 85 % of it) moved
//! sideways by up to 1.2 radii, so about half of them sit on the straight line (the
//! traditional planner's local minima). Start and goal keep at least 0.02 m (2 d0) of
//! eq.-(9) clearance from every sphere; spheres may overlap each other.
//!
//! The generator is SplitMix64: the same seed gives the same scene on every machine.

use nalgebra::Vector3;

use crate::arm::scene::Scene;
use crate::arm::sphere::Sphere;

/// Minimum eq.-(9) clearance of start and goal from every sphere (m).
pub const ENDPOINT_CLEARANCE_M: f64 = 0.02;

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny, well-mixed, seedable generator.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

fn reachable_point(rng: &mut SplitMix64) -> Vector3<f64> {
    let rho = rng.range(0.16, 0.28);
    let phi = rng.range(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
    let z = rng.range(-0.12, 0.08);
    Vector3::new(rho * phi.cos(), rho * phi.sin(), z)
}

/// The random scene of `seed`; parameters (fields, tolerance, limits) are copied from
/// `template` (e.g. the paper scene), only start, goal and obstacles are drawn.
pub fn random_scene(seed: u64, template: &Scene) -> Scene {
    let mut rng = SplitMix64::new(seed);
    let r_thick = template.modified.r_thick.max(template.traditional.r_thick);
    loop {
        let start = reachable_point(&mut rng);
        let goal = reachable_point(&mut rng);
        let line = goal - start;
        if line.norm() < 0.1 {
            continue;
        }
        let axis = line.normalize();
        let helper = if axis.z.abs() < 0.9 { Vector3::z() } else { Vector3::x() };
        let u = axis.cross(&helper).normalize();
        let v = axis.cross(&u);
        let count = 1 + (rng.next_u64() % 6) as usize;
        let draw = |rng: &mut SplitMix64, _: usize| {
            let radius_m = rng.range(0.01, 0.035);
            let t = rng.range(0.15, 0.85);
            let angle = rng.range(0.0, std::f64::consts::TAU);
            let offset = rng.range(0.0, 1.2 * radius_m);
            let center_m = start + t * line + offset * (angle.cos() * u + angle.sin() * v);
            Sphere { center_m, radius_m }
        };
        let ends = Ends { start, goal, r_thick };
        if let Some(scene) = with_spheres(template, &ends, count, 100, &mut rng, draw) {
            return scene;
        }
    }
}

/// A second, differently drawn family ([`random_scene_wide`]): start and goal uniform in a box
/// of the workspace in front of the robot, x 0.10 to 0.30 m, y ±0.25 m, z -0.10 to 0.14 m (points
/// the tool-down IK cannot reach are drawn too: such scenes are not feasible and not counted);
/// 2 to 8 spheres of radius 0.012 to 0.05 m, half of them around the start-goal segment raised
/// 0.02 to 0.12 m above it (where the forearm and the wrist pass, not the tool), the others
/// anywhere in the box. Start and goal keep [`ENDPOINT_CLEARANCE_M`] from every sphere.
pub fn random_scene_wide(seed: u64, template: &Scene) -> Scene {
    // A stream apart from `random_scene`'s for the same seed.
    let mut rng = SplitMix64::new(seed ^ 0xA5A5_5A5A_0F0F_F0F0);
    let r_thick = template.modified.r_thick.max(template.traditional.r_thick);
    let point =
        |rng: &mut SplitMix64| Vector3::new(rng.range(0.10, 0.30), rng.range(-0.25, 0.25), rng.range(-0.10, 0.14));
    loop {
        let start = point(&mut rng);
        let goal = point(&mut rng);
        if (goal - start).norm() < 0.08 {
            continue;
        }
        let count = 2 + (rng.next_u64() % 7) as usize;
        let draw = |rng: &mut SplitMix64, drawn: usize| {
            let radius_m = rng.range(0.012, 0.05);
            let center_m = if drawn % 2 == 0 {
                let t = rng.range(0.1, 0.9);
                start
                    + t * (goal - start)
                    + Vector3::new(rng.range(-0.03, 0.03), rng.range(-0.03, 0.03), rng.range(0.02, 0.12))
            } else {
                point(rng)
            };
            Sphere { center_m, radius_m }
        };
        let ends = Ends { start, goal, r_thick };
        if let Some(scene) = with_spheres(template, &ends, count, 200, &mut rng, draw) {
            return scene;
        }
    }
}

/// A drawn start and goal, and the end-effector thickness the spheres must clear them by.
struct Ends {
    start: Vector3<f64>,
    goal: Vector3<f64>,
    r_thick: f64,
}

/// The retry tail of both families: draws spheres (`draw(rng, spheres kept so far)`), keeping
/// those that leave start and goal [`ENDPOINT_CLEARANCE_M`] clear, until `count` are kept or
/// `attempts` were drawn; the scene (`template`'s parameters) with all `count`, or None (the
/// caller draws start and goal again).
fn with_spheres(
    template: &Scene,
    ends: &Ends,
    count: usize,
    attempts: usize,
    rng: &mut SplitMix64,
    mut draw: impl FnMut(&mut SplitMix64, usize) -> Sphere,
) -> Option<Scene> {
    let mut obstacles = Vec::with_capacity(count);
    let mut drawn = 0;
    while obstacles.len() < count && drawn < attempts {
        drawn += 1;
        let sphere = draw(rng, obstacles.len());
        let clear =
            |p: &Vector3<f64>| (p - sphere.center_m).norm() - sphere.radius_m - ends.r_thick >= ENDPOINT_CLEARANCE_M;
        if clear(&ends.start) && clear(&ends.goal) {
            obstacles.push(sphere);
        }
    }
    if obstacles.len() < count {
        return None;
    }
    let mut scene = template.clone();
    scene.start_m = ends.start;
    scene.goal_m = ends.goal;
    scene.obstacles = obstacles;
    Some(scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn template() -> Scene {
        Scene::parse("start: [0.2, 0.1, 0.0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: []\n", "t").unwrap()
    }

    #[test]
    fn scenes_are_reproducible_and_respect_their_bounds() {
        let t = template();
        assert_eq!(random_scene(7, &t), random_scene(7, &t));
        assert_ne!(random_scene(7, &t), random_scene(8, &t));
        let mut counts = [0usize; 7];
        for seed in 0..300 {
            let s = random_scene(seed, &t);
            counts[s.obstacles.len()] += 1;
            assert!((s.goal_m - s.start_m).norm() >= 0.1);
            for p in [s.start_m, s.goal_m] {
                let rho = p.xy().norm();
                assert!((0.16..0.28).contains(&rho) && (-0.12..0.08).contains(&p.z) && p.x >= -1e-12);
                for o in &s.obstacles {
                    assert!((p - o.center_m).norm() - o.radius_m - 0.005 >= ENDPOINT_CLEARANCE_M - 1e-12);
                }
            }
        }
        assert_eq!(counts[0], 0);
        assert!(counts[1..].iter().all(|c| *c > 20), "{counts:?}");
    }

    #[test]
    fn wide_scenes_are_reproducible_and_respect_their_bounds() {
        let t = template();
        assert_eq!(random_scene_wide(7, &t), random_scene_wide(7, &t));
        assert_ne!(random_scene_wide(7, &t), random_scene(7, &t));
        for seed in 0..300 {
            let s = random_scene_wide(seed, &t);
            assert!((2..=8).contains(&s.obstacles.len()));
            assert!((s.goal_m - s.start_m).norm() >= 0.08);
            for p in [s.start_m, s.goal_m] {
                assert!((0.10..0.30).contains(&p.x) && (-0.25..0.25).contains(&p.y) && (-0.10..0.14).contains(&p.z));
                for o in &s.obstacles {
                    assert!((0.012..0.05).contains(&o.radius_m));
                    assert!((p - o.center_m).norm() - o.radius_m - 0.005 >= ENDPOINT_CLEARANCE_M - 1e-12);
                }
            }
        }
    }
}
