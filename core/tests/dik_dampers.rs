//! The velocity dampers (`dik::law::damper`) on the MotoMINI: the DLS step where nothing is
//! near, every returned joint velocity checked against an independent recomputation of the
//! clearances' rates (finite differences of the capsule-sphere clearance, the sphere moved by
//! its velocity), a sphere driven at the tool, a 2 s loop at 40 Hz with a sphere crossing the
//! tool's path (the DLS loop alone enters the stop distance, the damped one does not), the
//! infeasible case, and no allocation per solve.

use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::arm::model::ArmModel;
use motomini_dik::arm::shape::{Cuboid, Obstacle, Plane, Shape, ShapeId};
use motomini_dik::arm::sphere::{segment_clearance, Sphere};
use motomini_dik::dik::law::damper::{
    DamperConfig, DamperConfigError, DamperFail, DamperObstacles, DamperStep, DamperTask, Dampers, VelocityBox,
    MAX_DAMPERS,
};
use motomini_dik::dik::law::task::{dls_refined, task_error, task_velocity};
use motomini_dik::dik::Preset;
use motomini_dik::kinematics::{ik, tool_down_pose, tool_down_rotation, IkOptions, JointVector};
use motomini_dik_test_support::alloc::allocations;
use nalgebra::{Rotation3, Vector3, Vector6};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const DT_S: f64 = 0.025;
const DAMPING: f64 = 0.05;
const MARGIN_M: f64 = 0.005;

fn model() -> ArmModel {
    ArmModel::with_default_radii("base").unwrap()
}

fn dampers() -> Dampers {
    Dampers::new(DamperConfig::with_margin(MARGIN_M)).unwrap()
}

/// The tool-down configuration at `p` (m).
fn q_at(model: &ArmModel, p: &Vector3<f64>) -> JointVector {
    ik(model.chain(), &tool_down_pose(p), &JointVector::new(0.0, 0.3, 0.0, 0.0, -1.2, 0.0), &IkOptions::default())
        .unwrap()
        .q_rad
}

/// The smallest clearance (m) of every capsule to the spheres at `q`, recomputed from the
/// capsule ends alone.
fn clearance(model: &ArmModel, q: &JointVector, spheres: &[Sphere]) -> f64 {
    let state = model.state(q);
    let mut lowest = f64::INFINITY;
    for link in 0..model.capsule_count() {
        let (a, b) = state.capsule(link);
        for s in spheres {
            lowest = lowest.min(segment_clearance(&a, &b, s, model.radii_m()[link]));
        }
    }
    lowest
}

/// Every damper row holds at `qdot`, recomputed independently: its pair's clearance from the
/// capsule ends and the sphere, and the clearance's rate by finite differences (the arm moved
/// by `qdot`, the sphere by its velocity, over h) at least the damper's bound. Every pair
/// within d_i is counted.
fn assert_dampers_hold(
    model: &ArmModel,
    dampers: &Dampers,
    step: &DamperStep,
    q: &JointVector,
    spheres: &[Sphere],
    v: &[Vector3<f64>],
) {
    const H: f64 = 1e-6;
    let config = dampers.config();
    // Central differences: the arm at q ∓ q̇ h, the sphere at c ∓ v h.
    let states = [model.state(q), model.state(&(q - step.qdot_rad_s * H)), model.state(&(q + step.qdot_rad_s * H))];
    let pair = |link: usize, s: &Sphere, at: usize| {
        let (a, b) = states[at].capsule(link);
        segment_clearance(&a, &b, s, model.radii_m()[link])
    };
    for damper in dampers.dampers() {
        let (s, v) = (&spheres[damper.obstacle], v[damper.obstacle]);
        let d = pair(damper.link, s, 0);
        assert!((d - damper.clearance_m).abs() < 1e-12, "{d} {damper:?}");
        let moved = |sign: f64| Sphere { center_m: s.center_m + v * (sign * H), ..*s };
        let rate = (pair(damper.link, &moved(1.0), 2) - pair(damper.link, &moved(-1.0), 1)) / (2.0 * H);
        let bound = -config.gain_m_s * (d - config.stop_m) / (config.influence_m - config.stop_m);
        assert!(rate >= bound - 1e-6, "link {}: ḋ {rate} below the damper's {bound} at d {d}", damper.link);
        let modelled = damper.rate_m_s(&step.qdot_rad_s);
        assert!((rate - modelled).abs() < 1e-6, "ḋ {rate} vs the row's {modelled}: {damper:?}");
    }
    let within = (0..model.capsule_count())
        .map(|link| spheres.iter().filter(|s| pair(link, s, 0) < config.influence_m).count())
        .sum::<usize>();
    assert_eq!(within, step.within_influence);
}

fn assert_in_box(qdot: &JointVector, bounds: &VelocityBox) {
    for i in 0..6 {
        assert!(qdot[i] >= bounds.lo_rad_s[i] - 1e-9 && qdot[i] <= bounds.hi_rad_s[i] + 1e-9, "joint {i}: {qdot}");
    }
}

#[test]
fn the_config_is_validated_by_field() {
    let ok = DamperConfig::with_margin(MARGIN_M);
    assert!((ok.stop_m - 0.007).abs() < 1e-15 && ok.influence_m == 0.10 && ok.gain_m_s == 1.0);
    let bad = |c: DamperConfig| Dampers::new(c).unwrap_err();
    assert!(matches!(bad(DamperConfig { stop_m: -0.001, ..ok }), DamperConfigError::Stop { .. }));
    assert!(matches!(bad(DamperConfig { influence_m: 0.007, ..ok }), DamperConfigError::Influence { .. }));
    assert!(matches!(bad(DamperConfig { gain_m_s: f64::NAN, ..ok }), DamperConfigError::Gain { .. }));
    assert_eq!(bad(DamperConfig { max_iterations: 0, ..ok }), DamperConfigError::MaxIterations);
    assert!(bad(DamperConfig { influence_m: f64::INFINITY, ..ok }).to_string().starts_with("influence_m"));
}

#[test]
fn with_nothing_within_the_influence_distance_the_step_is_the_dls_step() {
    let model = model();
    let q = q_at(&model, &Vector3::new(0.207, 0.1, 0.015));
    let (_, j) = model.chain().forward_and_jacobian(&q);
    let twist = Vector6::new(0.05, -0.03, 0.02, 0.0, 0.1, 0.0);
    let task = DamperTask::dls(&j, DAMPING, &twist).unwrap();
    let limiter = JointLimiter::with_defaults(model.chain()).unwrap();
    let bounds = VelocityBox::of_limiter(&limiter, &q, DT_S);
    let mut d = dampers();
    let far = [Sphere { center_m: Vector3::new(-0.3, -0.3, 0.3), radius_m: 0.03 }];
    for spheres in [&[][..], &far[..]] {
        let obstacles = DamperObstacles { spheres, shapes: &[] };
        let step = d.solve(&model, &q, &task, &bounds, &obstacles, |_| Vector3::zeros()).unwrap();
        assert_eq!(step.qdot_rad_s, task.qdot_target_rad_s);
        assert_eq!((step.count, step.active, step.iterations, step.nearest), (0, 0, 0, None));
    }
    // Around the tracker's refined DLS step: that step, unchanged.
    let refined = dls_refined(&j, DAMPING, &twist, 2).unwrap();
    let around = DamperTask::around(&j, DAMPING, &refined);
    let obstacles = DamperObstacles { spheres: &far, shapes: &[] };
    let step = d.solve(&model, &q, &around, &bounds, &obstacles, |_| Vector3::zeros()).unwrap();
    assert_eq!(step.qdot_rad_s, refined);
    // The target is the DLS objective's minimum: J q̇ misses the twist only by the damping.
    assert!((j * task.qdot_target_rad_s - twist).norm() < 0.3 * twist.norm());
}

/// Random configurations, spheres near the arm with random velocities and random twists: every
/// answer meets the box and every damper (finite differences), or the solve says why not.
#[test]
fn every_answer_meets_every_damper_and_the_box() {
    let model = model();
    let config = DamperConfig::with_margin(MARGIN_M);
    let limiter = JointLimiter::with_defaults(model.chain()).unwrap();
    let mut d = Dampers::new(config).unwrap();
    let mut rng = StdRng::seed_from_u64(11);
    let (mut solved, mut active, mut infeasible) = (0, 0, 0);
    for _ in 0..300 {
        let p = Vector3::new(rng.gen_range(0.15..0.25), rng.gen_range(-0.1..0.1), rng.gen_range(-0.05..0.08));
        let q = q_at(&model, &p);
        let state = model.state(&q);
        let spheres: Vec<Sphere> = (0..rng.gen_range(1..6))
            .map(|_| {
                let link = rng.gen_range(2..model.capsule_count());
                let (a, b) = state.capsule(link);
                let on = a + (b - a) * rng.gen_range(0.0..1.0);
                let dir = Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0));
                let radius_m = rng.gen_range(0.01..0.03);
                let gap = model.radii_m()[link] + radius_m + rng.gen_range(0.01..0.08);
                Sphere { center_m: on + dir.normalize() * gap, radius_m }
            })
            .collect();
        let v: Vec<Vector3<f64>> = spheres.iter().map(|_| Vector3::from_fn(|_, _| rng.gen_range(-0.2..0.2))).collect();
        let (_, j) = model.chain().forward_and_jacobian(&q);
        let twist = Vector6::from_fn(|k, _| if k < 3 { rng.gen_range(-0.1..0.1) } else { rng.gen_range(-0.5..0.5) });
        let task = DamperTask::dls(&j, DAMPING, &twist).unwrap();
        let bounds = VelocityBox::of_limiter(&limiter, &q, DT_S);
        let obstacles = DamperObstacles { spheres: &spheres, shapes: &[] };
        match d.solve(&model, &q, &task, &bounds, &obstacles, |i| v[i]) {
            Ok(step) => {
                solved += 1;
                active += usize::from(step.active_dampers > 0);
                assert_in_box(&step.qdot_rad_s, &bounds);
                assert_dampers_hold(&model, &d, &step, &q, &spheres, &v);
                for damper in d.dampers() {
                    assert!(damper.rate_m_s(&step.qdot_rad_s) >= damper.min_rate_m_s - 1e-9);
                }
            }
            Err(DamperFail::Infeasible { .. }) => {
                infeasible += 1;
                // Not a false alarm: with the spheres still and every movable link beyond
                // d_s, standing still meets every row, and the solve finds an answer.
                let apart = (0..model.capsule_count()).all(|link| {
                    let (a, b) = state.capsule(link);
                    spheres.iter().all(|s| segment_clearance(&a, &b, s, model.radii_m()[link]) > config.stop_m)
                });
                if apart {
                    d.solve(&model, &q, &task, &bounds, &obstacles, |_| Vector3::zeros()).unwrap();
                }
            }
            Err(e) => panic!("{e}"),
        }
    }
    println!("{solved} solved ({active} with an active damper), {infeasible} infeasible");
    assert!(solved > 150 && active > 50, "{solved} solved, {active} with an active damper");
}

/// A sphere driven at the tool at 0.2 m/s while the task holds the tool still: the arm gives way.
#[test]
fn a_sphere_driven_at_the_tool_pushes_the_link_away() {
    let model = model();
    let config = DamperConfig::with_margin(MARGIN_M);
    let q = q_at(&model, &Vector3::new(0.2, 0.0, 0.02));
    let state = model.state(&q);
    let wrist_tool = model.capsule_count() - 1;
    let (_, tip) = state.capsule(wrist_tool);
    // 20 mm from the tool's side (tool radius 5 mm, sphere 10 mm), coming along -y at 0.2 m/s.
    let sphere = Sphere { center_m: tip + Vector3::new(0.0, 0.035, 0.0), radius_m: 0.01 };
    let v = [Vector3::new(0.0, -0.2, 0.0)];
    let (_, j) = model.chain().forward_and_jacobian(&q);
    let task = DamperTask::dls(&j, DAMPING, &Vector6::zeros()).unwrap();
    let bounds = VelocityBox::of_limiter(&JointLimiter::with_defaults(model.chain()).unwrap(), &q, DT_S);
    let spheres = [sphere];
    let obstacles = DamperObstacles { spheres: &spheres, shapes: &[] };
    let mut d = Dampers::new(config).unwrap();
    let step: DamperStep = d.solve(&model, &q, &task, &bounds, &obstacles, |i| v[i]).unwrap();
    assert!(step.active_dampers >= 1, "{step:?}");
    let tool_v = j.fixed_view::<3, 6>(0, 0) * step.qdot_rad_s;
    assert!(tool_v.y < -0.05, "the tool gives way along -y: {tool_v}");
    assert_dampers_hold(&model, &d, &step, &q, &spheres, &v);
    let nearest = step.nearest.unwrap();
    assert!((nearest.clearance_m - 0.02).abs() < 1e-3, "{nearest:?}");
}

#[test]
fn an_infeasible_box_with_dampers_fails_without_a_panic() {
    let model = model();
    let q = q_at(&model, &Vector3::new(0.2, 0.0, 0.02));
    let (_, tip) = model.state(&q).capsule(model.capsule_count() - 1);
    let spheres = [Sphere { center_m: tip + Vector3::new(0.0, 0.03, 0.0), radius_m: 0.01 }];
    let (_, j) = model.chain().forward_and_jacobian(&q);
    let task = DamperTask::dls(&j, DAMPING, &Vector6::zeros()).unwrap();
    let held = VelocityBox { lo_rad_s: JointVector::zeros(), hi_rad_s: JointVector::zeros() };
    let obstacles = DamperObstacles { spheres: &spheres, shapes: &[] };
    let mut d = dampers();
    let e = d.solve(&model, &q, &task, &held, &obstacles, |_| Vector3::new(0.0, -0.2, 0.0)).unwrap_err();
    assert!(matches!(e, DamperFail::Infeasible { .. }), "{e}");
    // Standing still is fine when the sphere is still.
    assert!(d.solve(&model, &q, &task, &held, &obstacles, |_| Vector3::zeros()).is_ok());
    // A NaN target, a zero damping, an inverted box: named, no panic.
    let bad = DamperTask::around(&j, DAMPING, &JointVector::repeat(f64::NAN));
    assert!(matches!(d.solve(&model, &q, &bad, &held, &obstacles, |_| Vector3::zeros()), Err(DamperFail::Input(_))));
    let bad = DamperTask::around(&j, 0.0, &JointVector::zeros());
    assert!(matches!(d.solve(&model, &q, &bad, &held, &obstacles, |_| Vector3::zeros()), Err(DamperFail::Input(_))));
    let nan = |_| Vector3::new(f64::NAN, 0.0, 0.0);
    assert!(matches!(d.solve(&model, &q, &task, &held, &obstacles, nan), Err(DamperFail::Input(_))));
    let inverted = VelocityBox { lo_rad_s: JointVector::repeat(0.1), hi_rad_s: JointVector::zeros() };
    assert!(matches!(
        d.solve(&model, &q, &task, &inverted, &obstacles, |_| Vector3::zeros()),
        Err(DamperFail::Input(_))
    ));
}

/// One 2 s run at 40 Hz: the tool tracks a straight line (tool down, -y at 50 mm/s) while a
/// 15 mm sphere crosses it at `sphere_v`, 5 mm below the tool's tip, where the tool is at
/// `t_cross_s`. `damped`: the dampers' step; else the DLS step scaled by the joint limiter.
/// `(the arm's smallest clearance, the tool's largest distance from its reference, its final
/// distance (m), failed solves)`.
fn crossing_run(damped: bool, sphere_v: Vector3<f64>, t_cross_s: f64) -> (f64, f64, f64, usize) {
    let model = model();
    let config = DamperConfig::with_margin(MARGIN_M);
    let limiter = JointLimiter::with_defaults(model.chain()).unwrap();
    let gains = Preset::Fast.gains();
    let start = Vector3::new(0.207, 0.1, 0.015);
    let line_v = Vector3::new(0.0, -0.05, 0.0);
    let crossing = start + line_v * t_cross_s + Vector3::new(0.0, 0.0, -0.005);
    let sphere_at = |t: f64| Sphere { center_m: crossing + sphere_v * (t - t_cross_s), radius_m: 0.015 };
    let r_d = *tool_down_rotation().matrix();
    let mut q = q_at(&model, &start);
    let mut d = Dampers::new(config).unwrap();
    let (mut lowest, mut off_path, mut failed) = (f64::INFINITY, 0.0f64, 0);
    for k in 0..80 {
        let t = k as f64 * DT_S;
        let spheres = [sphere_at(t)];
        lowest = lowest.min(clearance(&model, &q, &spheres));
        let (pose, j) = model.chain().forward_and_jacobian(&q);
        let e = task_error(&(start + line_v * t), &r_d, &pose);
        off_path = off_path.max(e.fixed_rows::<3>(0).norm());
        let v_d = Vector6::new(line_v.x, line_v.y, line_v.z, 0.0, 0.0, 0.0);
        let twist = task_velocity(&gains, &v_d, &e, (0.1, 1.0));
        let task = DamperTask::dls(&j, DAMPING, &twist).unwrap();
        let qdot = if damped {
            let bounds = VelocityBox::of_limiter(&limiter, &q, DT_S);
            let obstacles = DamperObstacles { spheres: &spheres, shapes: &[] };
            match d.solve(&model, &q, &task, &bounds, &obstacles, |_| sphere_v) {
                Ok(step) => step.qdot_rad_s,
                Err(_) => {
                    failed += 1;
                    JointVector::zeros()
                }
            }
        } else {
            limiter.limit(&q, &task.qdot_target_rad_s, DT_S).qdot_rad_s
        };
        q += qdot * DT_S;
    }
    lowest = lowest.min(clearance(&model, &q, &[sphere_at(2.0)]));
    let end = (start + line_v * 2.0 - model.chain().forward(&q).translation.vector).norm();
    (lowest, off_path, end, failed)
}

/// The crossing at 0.1 m/s (+x, at t = 1 s) and at 0.2 m/s (-x, from outside, at t = 1.5 s):
/// the DLS loop alone runs the tool into the sphere, the damped loop keeps every link outside
/// d_s (less 0.5 mm for the discrete period) and gives up the path only while it must.
#[test]
fn a_crossing_sphere_stays_outside_the_stop_distance_with_the_dampers_only() {
    let stop_m = DamperConfig::with_margin(MARGIN_M).stop_m;
    for (sphere_v, t_cross_s) in [(Vector3::new(0.1, 0.0, 0.0), 1.0), (Vector3::new(-0.2, 0.0, 0.0), 1.5)] {
        let (dls, _, _, _) = crossing_run(false, sphere_v, t_cross_s);
        let (damped, off_path, end, failed) = crossing_run(true, sphere_v, t_cross_s);
        println!(
            "2 s crossing at {:.1} m/s: smallest clearance DLS only {:.2} mm, with dampers {:.2} mm (d_s {:.1} mm); damped tool at most {:.1} mm off its reference, {:.2} mm at the end",
            sphere_v.norm(),
            dls * 1e3,
            damped * 1e3,
            stop_m * 1e3,
            off_path * 1e3,
            end * 1e3
        );
        assert!(dls < stop_m - 0.005, "the DLS loop alone comes within {dls} m");
        assert_eq!(failed, 0);
        assert!(damped > stop_m - 5e-4, "with dampers the arm comes within {damped} m (d_s {stop_m})");
    }
}

#[test]
fn a_solve_does_not_allocate() {
    let model = model();
    let q = q_at(&model, &Vector3::new(0.207, 0.1, 0.015));
    let state = model.state(&q);
    let spheres: Vec<Sphere> = (0..16)
        .map(|i| {
            let (a, b) = state.capsule(2 + i % (model.capsule_count() - 2));
            let angle = i as f64 * 0.7;
            Sphere { center_m: (a + b) / 2.0 + Vector3::new(angle.cos(), angle.sin(), 0.3) * 0.06, radius_m: 0.01 }
        })
        .collect();
    let (_, j) = model.chain().forward_and_jacobian(&q);
    let task = DamperTask::dls(&j, DAMPING, &Vector6::new(0.0, 0.05, 0.0, 0.0, 0.0, 0.0)).unwrap();
    let bounds = VelocityBox::of_limiter(&JointLimiter::with_defaults(model.chain()).unwrap(), &q, DT_S);
    let obstacles = DamperObstacles { spheres: &spheres, shapes: &[] };
    let mut d = dampers();
    let first = d.solve(&model, &q, &task, &bounds, &obstacles, |_| Vector3::new(0.0, -0.1, 0.0)).unwrap();
    assert!(first.count >= 8, "{first:?}");
    let before = allocations();
    let probe = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > before, "counting allocator not active");
    drop(probe);
    let before_solves = allocations();
    for _ in 0..100 {
        let step = d.solve(&model, &q, &task, &bounds, &obstacles, |_| Vector3::new(0.0, -0.1, 0.0));
        std::hint::black_box(step.unwrap());
    }
    assert_eq!(allocations() - before_solves, 0, "allocations in 100 solves");
}

/// The shapes after the spheres in the obstacle indices: a box coming at the tool gets a
/// damper that holds (central differences of the box's clearance, the box moved by its
/// velocity), and a table plane under the base gets none on the links only joint 1 moves.
#[test]
fn shapes_get_dampers_after_the_spheres_and_the_table_spares_the_base() {
    let model = model();
    let q = q_at(&model, &Vector3::new(0.2, 0.0, 0.02));
    let state = model.state(&q);
    let (_, tip) = state.capsule(model.capsule_count() - 1);
    let cube = |center_m: Vector3<f64>| {
        Obstacle::new(
            Shape::Box(Cuboid { center_m, rotation: Rotation3::identity(), half_extents_m: Vector3::repeat(0.01) }),
            ShapeId::new("cube").unwrap(),
        )
    };
    let box_at = tip + Vector3::new(0.0, 0.035, 0.0);
    let table = Obstacle::new(
        Shape::Plane(Plane { point_m: Vector3::new(0.0, 0.0, -0.05), normal: Vector3::z() }),
        ShapeId::new("table").unwrap(),
    )
    .under_base();
    let spheres = [Sphere { center_m: Vector3::new(-0.4, -0.4, 0.4), radius_m: 0.02 }];
    let shapes = [cube(box_at), table];
    let v_box = Vector3::new(0.0, -0.2, 0.0);
    let velocity = |i: usize| if i == 1 { v_box } else { Vector3::zeros() };
    let (_, j) = model.chain().forward_and_jacobian(&q);
    let task = DamperTask::dls(&j, DAMPING, &Vector6::zeros()).unwrap();
    let bounds = VelocityBox::of_limiter(&JointLimiter::with_defaults(model.chain()).unwrap(), &q, DT_S);
    let mut d = dampers();
    let obstacles = DamperObstacles { spheres: &spheres, shapes: &shapes };
    let step = d.solve(&model, &q, &task, &bounds, &obstacles, velocity).unwrap();
    assert!(step.active_dampers >= 1, "{step:?}");
    let base_links: Vec<usize> = model.first_joint_links().collect();
    assert!(d.dampers().iter().all(|r| r.obstacle == 1 || (r.obstacle == 2 && !base_links.contains(&r.link))));
    let on_box = d.dampers().iter().find(|r| r.obstacle == 1 && r.link == model.capsule_count() - 1).unwrap();
    const H: f64 = 1e-6;
    let config = d.config();
    let rate = {
        let at = |sign: f64| {
            let (a, b) = model.state(&(q + step.qdot_rad_s * (sign * H))).capsule(on_box.link);
            cube(box_at + v_box * (sign * H)).capsule_clearance(&a, &b, model.radii_m()[on_box.link])
        };
        (at(1.0) - at(-1.0)) / (2.0 * H)
    };
    let bound = -config.gain_m_s * (on_box.clearance_m - config.stop_m) / (config.influence_m - config.stop_m);
    assert!(rate >= bound - 1e-6, "ḋ {rate} below {bound}");
    assert!((rate - on_box.rate_m_s(&step.qdot_rad_s)).abs() < 1e-5, "ḋ {rate} vs {on_box:?}");
}

/// More pairs within d_i than [`MAX_DAMPERS`]: the closest are kept, and the step says how
/// many were left out.
#[test]
fn over_the_cap_the_closest_dampers_are_kept() {
    let model = model();
    let q = q_at(&model, &Vector3::new(0.2, 0.0, 0.02));
    let (_, tip) = model.state(&q).capsule(model.capsule_count() - 1);
    // 40 small spheres on a ring about the tool, 20-60 mm from its axis, above the tip.
    let spheres: Vec<Sphere> = (0..40)
        .map(|i| {
            let a = i as f64 * 0.157;
            let r = 0.02 + 0.001 * i as f64;
            Sphere { center_m: tip + Vector3::new(r * a.cos(), r * a.sin(), 0.01), radius_m: 0.003 }
        })
        .collect();
    let (_, j) = model.chain().forward_and_jacobian(&q);
    let task = DamperTask::dls(&j, DAMPING, &Vector6::zeros()).unwrap();
    let bounds = VelocityBox::of_limiter(&JointLimiter::with_defaults(model.chain()).unwrap(), &q, DT_S);
    let mut d = dampers();
    let obstacles = DamperObstacles { spheres: &spheres, shapes: &[] };
    let step = d.solve(&model, &q, &task, &bounds, &obstacles, |_| Vector3::zeros()).unwrap();
    assert_eq!(step.count, MAX_DAMPERS);
    assert!(step.dropped > 0 && step.within_influence >= step.count + step.dropped, "{step:?}");
    let kept_farthest = d.dampers().iter().map(|r| r.clearance_m).fold(f64::NEG_INFINITY, f64::max);
    let state = model.state(&q);
    let mut all: Vec<f64> = (1..model.capsule_count())
        .flat_map(|link| {
            let (a, b) = state.capsule(link);
            spheres.iter().map(move |s| (a, b, *s, link)).collect::<Vec<_>>()
        })
        .map(|(a, b, s, link)| segment_clearance(&a, &b, &s, model.radii_m()[link]))
        .filter(|c| *c < d.config().influence_m)
        .collect();
    all.sort_by(f64::total_cmp);
    assert!(kept_farthest <= all[MAX_DAMPERS - 1] + 1e-12, "{kept_farthest} {:?}", &all[..MAX_DAMPERS]);
}

/// The box is the limiter's per joint: the velocity limit, and the braking speed towards a
/// position limit (none at the margin); it holds 0, and a step in it (its corners included)
/// passes the limiter unscaled.
#[test]
fn the_velocity_box_is_the_limiters_per_joint() {
    let model = model();
    let limiter = JointLimiter::with_defaults(model.chain()).unwrap();
    let v = *limiter.velocity_limits_rad_s();
    let (lower, upper) = limiter.usable_range_rad();
    let mut q = (lower + upper) * 0.5;
    let free = VelocityBox::of_limiter(&limiter, &q, DT_S);
    for i in 0..6 {
        assert!(
            -v[i] <= free.lo_rad_s[i] && free.lo_rad_s[i] < 0.0 && 0.0 < free.hi_rad_s[i] && free.hi_rad_s[i] <= v[i]
        );
    }
    // Both corners of the box pass the limiter unscaled: it is the limiter's own set.
    assert_eq!(limiter.limit(&q, &free.hi_rad_s, DT_S).scale, 1.0);
    assert_eq!(limiter.limit(&q, &free.lo_rad_s, DT_S).scale, 1.0);
    q[1] = upper[1] - 1e-3;
    q[4] = upper[4];
    let near = VelocityBox::of_limiter(&limiter, &q, DT_S);
    assert!(near.hi_rad_s[1] > 0.0 && near.hi_rad_s[1] <= 1e-3 / DT_S + 1e-12, "{}", near.hi_rad_s[1]);
    assert_eq!(near.hi_rad_s[4], 0.0);
    assert!(near.lo_rad_s[4] < 0.0 && near.lo_rad_s[1] < 0.0);
    let inside = (near.lo_rad_s + near.hi_rad_s) * 0.5;
    assert_eq!(limiter.limit(&q, &inside, DT_S).scale, 1.0);
}
