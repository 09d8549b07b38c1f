//! Moving obstacles, seeded and reproducible: whole-arm runs on the simulated plant of the mock
//! (0.18 s delay, 20 ms servo lag) among 1-3 spheres of 20-50 mm radius moving at
//! 0.05-0.25 m/s: a straight crossing of the path, a random walk, or a follower of the tool;
//! 40 Hz markers. The paths: the whole-arm paper run (config/paper_scene.yaml,
//! config/paper_path_whole_arm.txt), and the whole-arm plans of random scenes
//! (`planner::random::random_scene` with the paper scene's parameters; a seed without a plan is
//! skipped). Each episode is run with four controllers: the guard in halt mode, its markers
//! stamped (the guard knows each sphere's velocity and certifies every command against where it
//! can be while the command is carried out) and unstamped (each marker a still obstacle where
//! it is: the guard before velocity estimation); damp mode, stamped (velocity dampers steer the
//! arm around the spheres, `dik::law::damper`); and scale mode, stamped (MoveIt Servo's
//! exponential slowing near the live spheres, `dik::law::proximity`). The measured arm is judged
//! against the true spheres every cycle.
//!
//! Success: DONE within 30 s, no link ever inside the margin (5 mm), no fault. Reported per
//! mode, scene kind and motion: success %, contacts (runs that ended STOPPED_COLLISION as a
//! contact), the smallest clearance over every run, the median time to the goal of the
//! successes, and the session cycle's step time (wall time: mean, p99).
//!
//! `motomini_cargo bench -p motomini_dik --bench moving_obstacles [-- --episodes N
//! --random-scenes M --seed S]` (defaults 200, N, 1): N paper-scene episodes, then M on random
//! scenes (their own random stream: the paper episodes do not depend on M).

// A benchmark reads top to bottom as one scenario: the 80-line rule (clippy.toml) is for the
// library, the nodes and the tools.
#![allow(clippy::too_many_lines)]

#[path = "../tests/common/mod.rs"]
mod common;

use common::moving::{paper_scene, path_point, planned_q, run_among, whole_arm_path, Motion, MovingSphere, Outcome};
use motomini_dik::arm::model::{obstacle_clearance, ArmModel};
use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::datafile::PathPoint;
use motomini_dik::dik::guard::{Guard, GuardConfig};
use motomini_dik::dik::law::tracker::Avoidance;
use motomini_dik::dik::StatusCode;
use motomini_dik::planner::random::random_scene;
use motomini_dik::planner::whole_arm::{plan_whole_arm, WholeArmOptions};
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const DELAY_S: f64 = 0.18;
const MAX_S: f64 = 30.0;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    Line,
    Walk,
    Follow,
}

const KINDS: [Kind; 3] = [Kind::Line, Kind::Walk, Kind::Follow];

fn random_direction(rng: &mut StdRng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0));
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            return v / n;
        }
    }
}

/// Clearance (m) a sphere must have from the planned arm when it appears: one that appears
/// inside or at the arm cannot be avoided by any controller.
const APPEAR_CLEAR_M: f64 = 0.05;

/// One episode's spheres, all of motion `kind`, each appearing at least [`APPEAR_CLEAR_M`] from
/// the planned arm.
fn episode(rng: &mut StdRng, kind: Kind, path: &[PathPoint], model: &ArmModel) -> Vec<MovingSphere> {
    let duration_s: f64 = path.iter().map(|p| p.dt_s).sum();
    let n = rng.gen_range(1..=3);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let s = sphere(rng, kind, duration_s, path);
        let q = planned_q(path, s.appears_s.clamp(0.0, duration_s));
        let at = Sphere { center_m: s.center_m, radius_m: s.radius_m };
        if obstacle_clearance(model, &q, &[at], &[]).clearance_m >= APPEAR_CLEAR_M {
            out.push(s);
        }
    }
    out
}

/// One sphere of motion `kind` near the path.
fn sphere(rng: &mut StdRng, kind: Kind, duration_s: f64, path: &[PathPoint]) -> MovingSphere {
    {
        {
            let radius = rng.gen_range(0.02..0.05);
            let speed = rng.gen_range(0.05..0.25);
            let on_path_s = rng.gen_range(1.0..duration_s - 1.0);
            let (point, tangent) = path_point(path, on_path_s);
            match kind {
                Kind::Line => {
                    // Across the path: a random direction without its component along it.
                    let d = random_direction(rng);
                    let across = (d - tangent * tangent.dot(&d)).normalize();
                    let at_s = on_path_s + rng.gen_range(-0.5..0.5);
                    let span = 0.25 / speed;
                    let motion = Motion::Line { through_m: point, velocity_m_s: across * speed, at_s };
                    MovingSphere::new(radius, motion, at_s - span, at_s + span)
                }
                Kind::Walk => {
                    let start_m = point + random_direction(rng) * rng.gen_range(0.08..0.15);
                    let from_s = rng.gen_range(0.0..duration_s * 0.5);
                    let seed = rng.gen();
                    let motion = Motion::Walk { start_m, speed_m_s: speed, from_s, every_s: 0.5, seed };
                    MovingSphere::new(radius, motion, from_s, from_s + rng.gen_range(2.0..6.0))
                }
                Kind::Follow => {
                    let start_m = point + random_direction(rng) * 0.25;
                    let from_s = rng.gen_range(0.0..duration_s * 0.5);
                    let keep_m = radius + rng.gen_range(0.04..0.10);
                    let motion = Motion::Follow { start_m, speed_m_s: speed, from_s, keep_m };
                    MovingSphere::new(radius, motion, from_s, from_s + rng.gen_range(2.0..6.0))
                }
            }
        }
    }
}

#[derive(Default)]
struct Tally {
    runs: usize,
    successes: usize,
    contacts: usize,
    min_clearance_m: f64,
    times_to_goal_s: Vec<f64>,
    cycle_times_s: Vec<f64>,
}

impl Tally {
    fn add(&mut self, o: &Outcome, margin_m: f64) {
        if self.runs == 0 {
            self.min_clearance_m = f64::INFINITY;
        }
        self.runs += 1;
        let contact = o.run.stopped.as_ref().is_some_and(|s| {
            s.code == StatusCode::StoppedCollision && s.why.contains("the measured arm came within the margin")
        });
        self.contacts += usize::from(contact);
        if o.run.done && o.min_clearance_m >= margin_m && o.run.stopped.is_none() {
            self.successes += 1;
            self.times_to_goal_s.push(o.run.cycle_times_s.len() as f64 * 0.025);
        }
        self.min_clearance_m = self.min_clearance_m.min(o.min_clearance_m);
        self.cycle_times_s.extend_from_slice(&o.run.cycle_times_s);
    }

    fn row(&mut self, label: &str) {
        let pct = |k: usize| 100.0 * k as f64 / self.runs.max(1) as f64;
        self.times_to_goal_s.sort_by(f64::total_cmp);
        self.cycle_times_s.sort_by(f64::total_cmp);
        let median_goal = self.times_to_goal_s.get(self.times_to_goal_s.len() / 2).copied().unwrap_or(f64::NAN);
        let n = self.cycle_times_s.len().max(1);
        let mean = self.cycle_times_s.iter().sum::<f64>() / n as f64;
        let p99 = self.cycle_times_s.get((n * 99) / 100).copied().unwrap_or(f64::NAN);
        println!(
            "| {label} | {} | {:.1} % | {:.1} % | {:.2} | {:.2} | {:.1} / {:.1} |",
            self.runs,
            pct(self.successes),
            pct(self.contacts),
            self.min_clearance_m * 1e3,
            median_goal,
            mean * 1e6,
            p99 * 1e6
        );
    }
}

fn arg(name: &str, default: u64) -> u64 {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().position(|a| a == name) {
        Some(i) => args
            .get(i + 1)
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{name} needs a whole number, e.g. {name} {default}")),
        None => default,
    }
}

/// The four controllers of every episode: (label, markers stamped, avoidance).
fn modes() -> [(&'static str, bool, Avoidance); 4] {
    [
        ("damp, velocity known (stamped)", true, Avoidance::damp()),
        ("scale (MoveIt Servo-style), stamped", true, Avoidance::scale()),
        ("halt, velocity known (stamped)", true, Avoidance::Halt),
        ("halt, judged where it is (unstamped)", false, Avoidance::Halt),
    ]
}

/// A random scene (`planner::random::random_scene` of the paper scene's parameters) from
/// `seed` on whose whole-arm plan the spheres move, with that plan; the next seed where none is
/// planned.
fn random_planned(mut seed: u64, template: &Scene) -> (Scene, Vec<PathPoint>) {
    loop {
        let scene = random_scene(seed, template);
        if let Ok(plan) = plan_whole_arm(&scene, &WholeArmOptions::default()) {
            return (scene, plan.path_points());
        }
        seed += 1_000_003;
    }
}

/// Results per label: each run counted under its mode and motion, its scene kind, and all.
#[derive(Default)]
struct Tallies(Vec<(String, Tally)>);

impl Tallies {
    fn add(&mut self, label: String, o: &Outcome, margin_m: f64) {
        let i = match self.0.iter().position(|(l, _)| *l == label) {
            Some(i) => i,
            None => {
                self.0.push((label, Tally::default()));
                self.0.len() - 1
            }
        };
        self.0[i].1.add(o, margin_m);
    }
}

fn main() {
    let episodes = arg("--episodes", 200);
    let random_scenes = arg("--random-scenes", episodes);
    let seed = arg("--seed", 1);
    let paper = paper_scene();
    let paper_path = whole_arm_path();
    let margin = paper.arm.min_clearance_m;
    let mut rng = StdRng::seed_from_u64(seed);
    // The random scenes draw from a stream of their own: the paper episodes stay those of
    // `--seed` whatever `--random-scenes` is.
    let mut random_rng = StdRng::seed_from_u64(seed ^ 0x5eed_5eed_5eed_5eed);
    let mut tallies = Tallies::default();
    for e in 0..episodes + random_scenes {
        let kind = KINDS[(e % 3) as usize];
        let (scene, path, place, rng) = if e < episodes {
            (paper.clone(), paper_path.clone(), "paper scene", &mut rng)
        } else {
            let (scene, path) = random_planned(random_rng.gen(), &paper);
            (scene, path, "random scenes", &mut random_rng)
        };
        let model = Guard::for_scene(&scene, GuardConfig::for_scene(&scene)).unwrap().model().clone();
        let spheres = episode(rng, kind, &path, &model);
        for (mode, stamped, avoidance) in modes() {
            let o = run_among(&scene, &path, &mut spheres.clone(), (stamped, avoidance), DELAY_S, MAX_S);
            tallies.add(format!("{mode}, {place}, {kind:?}"), &o, margin);
            tallies.add(format!("{mode}, {place}"), &o, margin);
            tallies.add(format!("{mode}, all"), &o, margin);
        }
    }
    println!(
        "moving obstacles: {episodes} paper-scene and {random_scenes} random-scene episodes, seed {seed}, whole-arm plans, margin {:.1} mm",
        margin * 1e3
    );
    println!("| mode, scene, motion | runs | success | contacts | min clearance (mm) | median time to goal (s) | step mean / p99 (µs) |");
    println!("|---|---|---|---|---|---|---|");
    tallies.0.sort_by(|a, b| a.0.cmp(&b.0));
    for (label, t) in &mut tallies.0 {
        t.row(label);
    }
}
