//! Spheres that move while the arm tracks a path (the guard in its halt mode), for the tests
//! (`core/tests/dik_moving_obstacles.rs`) and the benchmark (`core/benches/moving_obstacles.rs`):
//! each sphere's true centre over time, published every cycle (40 Hz) as a SPHERE marker on
//! the session's live input, stamped (the guard knows its velocity) or not (each a still
//! obstacle where it is); the measured arm judged against the true spheres every cycle.

use motomini_dik::arm::model::obstacle_clearance;
use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::datafile::PathPoint;
use motomini_dik::dik::guard::{
    Guard, GuardConfig, LiveSet, LiveUpdate, MarkerInput, MARKER_ADD, MARKER_DELETE, MARKER_SPHERE,
};
use motomini_dik::dik::law::tracker::Avoidance;
use motomini_dik::dik::TrackerConfig;
use motomini_dik::kinematics::{Chain, JointVector};
use motomini_dik::reference::Reference;
use nalgebra::{UnitQuaternion, Vector3};

use super::{auto_config, q_at, q_at_pose, simulate_among, RunResult, SimPlant};

/// How a sphere moves.
#[derive(Clone, Debug)]
pub enum Motion {
    /// A straight line at constant velocity, through `through_m` at `at_s`.
    Line { through_m: Vector3<f64>, velocity_m_s: Vector3<f64>, at_s: f64 },
    /// From `start_m` at `from_s`, a velocity of constant speed whose direction turns by a
    /// deterministic pseudo-random step every `every_s` (`seed`).
    Walk { start_m: Vector3<f64>, speed_m_s: f64, from_s: f64, every_s: f64, seed: u64 },
    /// From `start_m` at `from_s`, towards the tool at `speed_m_s`, stopping `keep_m` from it.
    Follow { start_m: Vector3<f64>, speed_m_s: f64, from_s: f64, keep_m: f64 },
}

/// One moving sphere, in the cell from `appears_s` to `leaves_s` (then deleted).
#[derive(Clone, Debug)]
pub struct MovingSphere {
    pub radius_m: f64,
    pub motion: Motion,
    pub appears_s: f64,
    pub leaves_s: f64,
    /// Where it is (the last cycle's centre), for the walk and the follower.
    pub center_m: Vector3<f64>,
    pub last_s: f64,
}

impl MovingSphere {
    pub fn new(radius_m: f64, motion: Motion, appears_s: f64, leaves_s: f64) -> MovingSphere {
        let center_m = match &motion {
            Motion::Line { through_m, velocity_m_s, at_s } => through_m + velocity_m_s * (appears_s - at_s),
            Motion::Walk { start_m, .. } | Motion::Follow { start_m, .. } => *start_m,
        };
        MovingSphere { radius_m, motion, appears_s, leaves_s, center_m, last_s: appears_s }
    }

    /// Its centre at `t_s` (called once per cycle, in time order), the tool at `tool_m`.
    pub fn advance(&mut self, t_s: f64, tool_m: &Vector3<f64>) -> Vector3<f64> {
        let dt = (t_s - self.last_s).max(0.0);
        self.last_s = t_s;
        self.center_m = match &self.motion {
            Motion::Line { through_m, velocity_m_s, at_s } => through_m + velocity_m_s * (t_s - at_s),
            Motion::Walk { speed_m_s, from_s, every_s, seed, .. } => {
                let k = ((t_s - from_s).max(0.0) / every_s).floor() as u64;
                self.center_m + walk_direction(*seed, k) * (speed_m_s * dt)
            }
            Motion::Follow { speed_m_s, keep_m, .. } => {
                let to = tool_m - self.center_m;
                let d = to.norm();
                if d > *keep_m {
                    self.center_m + to / d * (speed_m_s * dt).min(d - keep_m)
                } else {
                    self.center_m
                }
            }
        };
        self.center_m
    }
}

/// A unit direction for step `k` of walk `seed` (splitmix64 to a point on the sphere).
fn walk_direction(seed: u64, k: u64) -> Vector3<f64> {
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ k.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    let mut next = || {
        x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let z = 2.0 * next() - 1.0;
    let phi = std::f64::consts::TAU * next();
    let r = (1.0 - z * z).sqrt();
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

/// What a run among moving spheres gave: the result and the measured arm's smallest clearance
/// from the spheres' true positions (m, every cycle).
pub struct Outcome {
    pub run: RunResult,
    pub min_clearance_m: f64,
}

pub fn paper_scene() -> Scene {
    Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap()
}

pub fn whole_arm_path() -> Vec<PathPoint> {
    motomini_dik::datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_whole_arm.txt")).unwrap()
}

pub fn start_q(path: &[PathPoint]) -> JointVector {
    match path[0].rpy_rad {
        Some(r) => q_at_pose(&path[0].position_m, &UnitQuaternion::from_euler_angles(r.x, r.y, r.z)),
        None => q_at(&path[0].position_m),
    }
}

/// The reference's point at reference time `t_s` and its unit tangent there.
pub fn path_point(path: &[PathPoint], t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
    let reference = Reference::from_path(path, 0.025).unwrap();
    let p = reference.sample_at(t_s).position_m;
    let tangent = reference.sample_at(t_s + 0.05).position_m - reference.sample_at(t_s - 0.05).position_m;
    (p, tangent.normalize())
}

/// The planned arm at reference time `t_s` of `path` (the IK of the reference's pose there).
pub fn planned_q(path: &[PathPoint], t_s: f64) -> JointVector {
    let reference = Reference::from_path(path, 0.025).unwrap();
    let d = reference.sample_at(t_s);
    let held = *motomini_dik::kinematics::tool_down_rotation().matrix();
    let rotation = UnitQuaternion::from_matrix(&d.rotation_or(&held));
    q_at_pose(&d.position_m, &rotation)
}

/// `path` tracked on `scene` (the guard on it, obstacles met by `avoidance`) among `spheres`,
/// their markers `stamped` or not, on the simulated plant of the mock with `delay_s`, for at
/// most `max_s`.
pub fn run_among(
    scene: &Scene,
    path: &[PathPoint],
    spheres: &mut [MovingSphere],
    (stamped, avoidance): (bool, Avoidance),
    delay_s: f64,
    max_s: f64,
) -> Outcome {
    let config = GuardConfig::for_scene(scene);
    let guard = Guard::for_scene(scene, config.clone()).unwrap();
    let model = guard.model().clone();
    let chain = Chain::motomini().unwrap();
    let mut set = LiveSet::new(config.max_live_spheres).with_motion_limits(config.motion_limits());
    let mut min_clearance = f64::INFINITY;
    let mut gone = vec![false; spheres.len()];
    let mut truth: Vec<Sphere> = Vec::with_capacity(spheres.len());
    let mut obstacles = |t: f64, q: &JointVector| -> Option<LiveUpdate> {
        let tool = chain.forward(q).translation.vector;
        let mut markers = Vec::with_capacity(spheres.len());
        truth.clear();
        for (k, s) in spheres.iter_mut().enumerate() {
            if t < s.appears_s || gone[k] {
                continue;
            }
            let c = s.advance(t, &tool);
            truth.push(Sphere { center_m: c, radius_m: s.radius_m });
            let action = if t > s.leaves_s {
                gone[k] = true;
                MARKER_DELETE
            } else {
                MARKER_ADD
            };
            markers.push(MarkerInput {
                frame_id: "base",
                stamp_s: if stamped { t } else { 0.0 },
                ns: "moving",
                id: k as i32,
                kind: MARKER_SPHERE,
                action,
                position_m: c.into(),
                orientation_xyzw: [0.0; 4],
                scale_m: [2.0 * s.radius_m; 3],
                points_m: &[],
            });
        }
        if !truth.is_empty() {
            min_clearance = min_clearance.min(obstacle_clearance(&model, q, &truth, &[]).clearance_m);
        }
        if markers.is_empty() {
            return None;
        }
        let report = set.apply("base", &markers);
        assert!(report.refused.is_empty() && report.unusable == 0, "{report:?}");
        Some(set.snapshot())
    };
    let config = TrackerConfig { avoidance, ..auto_config() };
    let run =
        simulate_among(path, config, start_q(path), SimPlant::mock(delay_s), max_s, Some(guard), &mut obstacles, true);
    Outcome { run, min_clearance_m: min_clearance }
}
