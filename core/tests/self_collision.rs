//! Self-collision in the validity test ([`motomini_dik::arm::self_collision`]): the pair list
//! (adjacent, always and never touching pairs left out, reproducibly), a configuration the
//! MotoMINI's joint ranges allow where the tool hits its own arm refused naming both links, a
//! motion through such a configuration between two valid ends refused (the certified bound
//! between configurations), and an SRDF's `disable_collisions` left out.

use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::self_collision::{body_frames, Exclusion, SelfCollision, SelfPairs, NEVER_SAFETY_M};
use motomini_dik::arm::srdf;
use motomini_dik::arm::validity::{Invalid, Validity};
use motomini_dik::kinematics::JointVector;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn paper() -> Validity {
    Validity::for_scene(&Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap())
        .unwrap()
}

/// A configuration inside the tracker's joint ranges, kinematically fine (σ, range), where the
/// self-check refuses it, naming `link` and one of `others`: found by a seeded search.
fn self_colliding(v: &Validity, link: &str, others: &[&str], seed: u64) -> (JointVector, SelfCollision) {
    self_colliding_inside(v, link, others, seed, 0.0)
}

/// [`self_colliding`] at least `inset_rad` inside every joint's range.
fn self_colliding_inside(
    v: &Validity,
    link: &str,
    others: &[&str],
    seed: u64,
    inset_rad: f64,
) -> (JointVector, SelfCollision) {
    let mut rng = StdRng::seed_from_u64(seed);
    let (lo, hi) = (v.rules().lower_rad.add_scalar(inset_rad), v.rules().upper_rad.add_scalar(-inset_rad));
    for _ in 0..200_000 {
        let q = JointVector::from_fn(|i, _| rng.gen_range(lo[i]..hi[i]));
        if let Err(Invalid::SelfCollision(c)) = v.check_configuration(&q, None) {
            let names = [c.nearest.link_name.as_str(), c.nearest.other_name.as_str()];
            if names.contains(&link) && others.iter().any(|o| names.contains(o)) && c.nearest.clearance_m > -0.02 {
                return (q, c);
            }
        }
    }
    panic!("no configuration found where `{link}` hits one of {others:?}");
}

/// Two valid configurations on the same side of the singularities whose straight joint line
/// passes through a self-collision (seen at one of 20 points inside it, at fraction s): a
/// seeded search.
fn through_self_collision(v: &Validity, seed: u64) -> (JointVector, JointVector, f64) {
    let (lo, hi) = (v.rules().lower_rad, v.rules().upper_rad);
    let mut rng = StdRng::seed_from_u64(seed);
    let own = |q: &JointVector| v.self_pairs().clearance(v.model(), q).clearance_m;
    for _ in 0..200_000 {
        let q0 = JointVector::from_fn(|i, _| rng.gen_range(lo[i]..hi[i]));
        let q1 = JointVector::from_fn(|i, _| rng.gen_range(lo[i]..hi[i]));
        if v.check_configuration(&q0, None).is_err() || v.check_configuration(&q1, Some(v.side(&q0))).is_err() {
            continue;
        }
        if let Some(k) = (1..20).find(|&k| own(&q0.lerp(&q1, k as f64 / 20.0)) < v.margin_m()) {
            return (q0, q1, k as f64 / 20.0);
        }
    }
    panic!("no two valid ends around a self-collision");
}

fn adjacent(v: &Validity, a: usize, b: usize) -> bool {
    let ((a0, a1), (b0, b1)) = (body_frames(v.model(), a), body_frames(v.model(), b));
    a0.max(b0) <= a1.min(b1) + 1
}

#[test]
fn the_pair_list_leaves_out_adjacent_always_and_never_touching_links_reproducibly() {
    let v = paper();
    let m = v.model();
    let pairs = v.self_pairs();
    let names: Vec<(String, String)> = pairs
        .pairs()
        .iter()
        .map(|&(a, b)| (m.link_name(a as usize).to_string(), m.link_name(b as usize).to_string()))
        .collect();
    // The bundled MotoMINI's skeleton capsules: the tool against the column, the shoulder and
    // the upper arm; the forearm against the column and the shoulder.
    for (a, b) in [
        ("base_column", "forearm"),
        ("base_column", "wrist_tool"),
        ("shoulder", "forearm"),
        ("shoulder", "wrist_tool"),
        ("upper_arm", "wrist_tool"),
    ] {
        assert!(pairs.is_checked(m, a, b) && pairs.is_checked(m, b, a), "{a}-{b} not checked: {names:?}");
    }
    for &(a, b) in pairs.pairs() {
        assert!(!adjacent(&v, a as usize, b as usize), "adjacent pair checked: {names:?}");
    }
    let reason = |a: &str, b: &str| {
        pairs.excluded().iter().find(|e| (e.link_a == a && e.link_b == b) || (e.link_a == b && e.link_b == a)).cloned()
    };
    for (a, b) in
        [("base_column", "shoulder"), ("shoulder", "upper_arm"), ("upper_arm", "forearm"), ("forearm", "wrist_tool")]
    {
        assert_eq!(reason(a, b).map(|e| e.why), Some(Exclusion::Adjacent), "{a}-{b}");
    }
    // The column's top is joint 2's origin, where the upper arm starts: they always overlap.
    assert!(
        matches!(reason("base_column", "upper_arm").map(|e| e.why), Some(Exclusion::Always { farthest_m }) if farthest_m <= 0.0)
    );
    // "Never" only far beyond the margin.
    assert!(pairs.safety_m() >= NEVER_SAFETY_M.max(5.0 * v.margin_m()));
    for e in pairs.excluded() {
        if let Exclusion::Never { closest_m } = e.why {
            assert!(closest_m >= pairs.safety_m(), "{e:?}");
        }
    }
    // Reproducible: sampled again from scratch, the same list; the cached one is the same.
    assert_eq!(SelfPairs::sampled(m, pairs.safety_m()), *pairs);
    assert_eq!(SelfPairs::for_model(m, v.margin_m()), *pairs);
}

#[test]
fn the_tool_hitting_the_base_column_or_the_upper_arm_is_refused_naming_both_links() {
    let v = paper();
    let (q, c) = self_colliding(&v, "wrist_tool", &["base_column", "upper_arm"], 11);
    assert!(v.rules().check_range(&q).is_ok());
    assert!(c.nearest.clearance_m < v.margin_m() && c.margin_m == v.margin_m(), "{c}");
    let text = v.explain(&Invalid::SelfCollision(c));
    assert!(text.starts_with("`wrist_tool` would") || text.contains("of `wrist_tool`"), "{text}");
    assert!(text.contains("`base_column`") || text.contains("`upper_arm`"), "{text}");
    assert!(text.contains("(margin 5.0 mm)"), "{text}");
    // clearance() reports the same distance, between the same two links.
    let clearance = v.clearance(&q);
    assert_eq!(clearance.clearance_m, c.nearest.clearance_m);
    assert_eq!((clearance.link_name, clearance.other_link), (c.nearest.link_name, Some(c.nearest.other_name)));
    assert!(clearance.obstacle_name().starts_with("link `"), "{}", clearance.obstacle_name());
    // And a path through it is refused at that point.
    let e = v.check_path(&[q]).unwrap_err();
    assert!(matches!(e, (0, Invalid::SelfCollision(_))), "{e:?}");
    // The guard's test leaves self-collision to the path check.
    let guard_test = v.clone().without_self_collision();
    assert!(guard_test.self_pairs().pairs().is_empty());
    assert!(guard_test.check_configuration(&q, None).is_ok());
}

#[test]
fn adjacent_links_are_never_reported() {
    let v = paper();
    let mut rng = StdRng::seed_from_u64(5);
    let (lo, hi) = (v.rules().lower_rad, v.rules().upper_rad);
    let mut refused = 0;
    for _ in 0..20_000 {
        let q = JointVector::from_fn(|i, _| rng.gen_range(lo[i]..hi[i]));
        let own = v.self_pairs().clearance(v.model(), &q);
        assert!(!adjacent(&v, own.link, own.other), "{own:?}");
        if let Err(Invalid::SelfCollision(c)) = v.check_configuration(&q, None) {
            assert!(!adjacent(&v, c.nearest.link, c.nearest.other), "{c}");
            assert_ne!(c.nearest.link_name, c.nearest.other_name);
            refused += 1;
        }
    }
    assert!(refused > 0, "the joint ranges allow self-collisions: some of 20000 samples must be refused");
}

#[test]
fn a_motion_through_a_self_collision_between_two_valid_ends_is_refused() {
    // Without the scene's spheres: only the arm against itself.
    let paper = paper();
    let v = Validity::new(paper.rules().clone(), paper.model().clone(), vec![], paper.margin_m());
    let (lo, hi) = (v.rules().lower_rad, v.rules().upper_rad);
    let mut rng = StdRng::seed_from_u64(3);
    let own = |q: &JointVector| v.self_pairs().clearance(v.model(), q).clearance_m;
    let (q0, q1, s_hit) = through_self_collision(&v, 2);
    assert!(own(&q0) >= v.margin_m() && own(&q1) >= v.margin_m());
    match v.check_joint_segment(&q0, &q1, None) {
        Err(Invalid::SelfCollision(c)) => {
            assert!(c.s > 0.0 && c.s < 1.0 && !c.unresolved, "{c} (collision seen at s = {s_hit})");
            assert!(c.nearest.clearance_m < v.margin_m() && own(&c.q_rad) == c.nearest.clearance_m, "{c}");
        }
        other => panic!("{other:?}"),
    }
    // The certified bound itself: refused at the margin; at a floor below every distance on
    // the motion, a lower bound no higher than the distance where it collides.
    assert!(v.self_pairs().certify(v.model(), &q0, &q1, v.margin_m()).is_err());
    let lowest = v.self_pairs().certify(v.model(), &q0, &q1, -1.0).unwrap();
    assert!(lowest <= own(&q0.lerp(&q1, s_hit)), "{lowest}");
    // Any motion certified at the margin really keeps it at dense samples.
    let mut certified = 0;
    for _ in 0..300 {
        let qa = JointVector::from_fn(|i, _| rng.gen_range(lo[i]..hi[i]));
        let qb = qa + JointVector::from_fn(|_, _| rng.gen_range(-0.3..0.3));
        if let Ok(bound) = v.self_pairs().certify(v.model(), &qa, &qb, v.margin_m()) {
            certified += 1;
            for k in 0..=200 {
                let d = own(&qa.lerp(&qb, k as f64 / 200.0));
                assert!(d >= bound - 1e-12 && d >= v.margin_m(), "{d} < {bound}");
            }
        }
    }
    assert!(certified > 100, "{certified}");
}

#[test]
fn an_srdf_disable_collisions_pair_is_left_out() {
    let v = paper();
    let (q, c) = self_colliding(&v, "wrist_tool", &["base_column"], 31);
    let (a, b) = (c.nearest.link_name.to_string(), c.nearest.other_name.to_string());
    let text = format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"motomini\">\n  <disable_collisions link1=\"{a}\" link2=\"{b}\" reason=\"User\"/>\n</robot>\n"
    );
    let disabled = srdf::parse(&text, "test.srdf").unwrap();
    let without = v.clone().with_srdf_exclusions(&disabled);
    assert!(v.self_pairs().is_checked(v.model(), &a, &b));
    assert!(!without.self_pairs().is_checked(v.model(), &a, &b));
    assert_eq!(without.self_pairs().pairs().len(), v.self_pairs().pairs().len() - 1);
    let e = without.self_pairs().excluded().last().unwrap();
    assert_eq!(
        (e.link_a.as_str(), e.link_b.as_str(), &e.why),
        (a.as_str(), b.as_str(), &Exclusion::Srdf { reason: "User".into() })
    );
    // The same pairs carried by the arm model (the node's `robot_description_semantic`): every
    // validity test made from that model leaves them out.
    let model = v.model().clone().with_disabled_collisions(&disabled);
    let from_model = Validity::new(v.rules().clone(), model, vec![], v.margin_m());
    assert_eq!(from_model.self_pairs(), without.self_pairs());
    let own = without.self_pairs().clearance(without.model(), &q);
    assert!(
        own.clearance_m > c.nearest.clearance_m
            || (own.link_name, own.other_name) != (c.nearest.link_name, c.nearest.other_name)
    );
}

#[test]
fn the_preflight_refuses_a_path_where_the_arm_hits_itself_with_or_without_obstacles() {
    use motomini_dik::arm::feasibility::{ArmSetup, FeasibilityOptions};
    use motomini_dik::arm::limits::JointLimiter;
    use motomini_dik::datafile::PathPoint;
    use motomini_dik::dik::checks::preflight::{check, Input, OnPathCollision, Refusal, Verdict};
    use motomini_dik::dik::guard::{Guard, GuardConfig};
    use motomini_dik::reference::Reference;
    use nalgebra::Vector3;

    // No scene: the guard has no obstacles, the path is still checked against the arm itself.
    let guard = Guard::without_scene("base", GuardConfig::default()).unwrap();
    assert!(!guard.has_obstacles());
    let chain = guard.model().chain().clone();
    let limiter = JointLimiter::with_defaults(&chain).unwrap();
    let paper = paper();
    let v = Validity::new(paper.rules().clone(), guard.model().clone(), vec![], guard.config().margin_m);
    let (q_hit, _) = self_colliding_inside(&v, "wrist_tool", &["base_column", "upper_arm", "shoulder"], 41, 0.1);
    // A 4 mm tool line from the arm's own pose at q_hit, the tool's orientation kept.
    let tool = chain.forward(&q_hit);
    let rd = *tool.rotation.matrix();
    let points: Vec<PathPoint> = (0..3)
        .map(|k| PathPoint {
            position_m: tool.translation.vector + Vector3::new(0.002 * k as f64, 0.0, 0.0),
            rpy_rad: None,
            dt_s: 0.5,
        })
        .collect();
    let reference = Reference::from_path(&points, 0.025).unwrap();
    for mode in [OnPathCollision::Refuse, OnPathCollision::Guard] {
        let input = Input {
            arm: ArmSetup::new(&chain, &rd, &limiter),
            reference: &reference,
            points: &points,
            lines: &[],
            q_arm_rad: q_hit,
            degenerate_path_m: 0.001,
            orientation_tolerance_rad: 0.01,
            options: FeasibilityOptions::default(),
            guard: &guard,
            on_path_collision: mode,
        };
        match check(&input) {
            Verdict::Refuse(Refusal::Clearance(blocked)) => {
                assert!(blocked.why.starts_with("the arm would come too close to itself"), "{}", blocked.why);
                assert!(blocked.why.contains("`wrist_tool`"), "{}", blocked.why);
            }
            other => panic!("{mode:?}: {other:?}"),
        }
    }
}

#[test]
fn a_urdf_tool_is_adjacent_to_the_wrist_and_checked_against_the_arm() {
    use motomini_dik::arm::link_volumes::{plain_mesh_path, RobotDescription};
    use motomini_dik::arm::model::{ArmModel, ArmRadii};
    use motomini_dik::arm::scene::ArmParams;

    let name = "urdf/motomini_gripper.urdf";
    let xml = std::fs::read_to_string(format!("{}/../{name}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let description = RobotDescription { urdf_xml: &xml, source_name: name, mesh_path: &plain_mesh_path };
    let model =
        ArmModel::from_description(&description, "base", "tool0", &ArmRadii::of(&ArmParams::default())).unwrap();
    let pairs = SelfPairs::for_model(&model, 0.005);
    let why = |a: &str, b: &str| {
        pairs.excluded().iter().find(|e| (e.link_a == a && e.link_b == b) || (e.link_a == b && e.link_b == a)).cloned()
    };
    // The gripper is fixed past the flange: adjacent to the wrist, not checked against it.
    assert_eq!(why("wrist_tool", "gripper").map(|e| e.why), Some(Exclusion::Adjacent));
    assert!(!pairs.is_checked(&model, "gripper", "wrist_tool"));
    // Folded by joints 3 and 5 it reaches the upper arm: that pair is checked.
    assert!(pairs.is_checked(&model, "gripper", "upper_arm"), "{:?}", pairs.excluded());
    for &(a, b) in pairs.pairs() {
        assert_ne!(model.link_name(a as usize), model.link_name(b as usize));
    }
}

#[test]
fn the_guard_halts_a_command_through_a_self_collision_naming_both_links() {
    use motomini_dik::dik::guard::{Guard, GuardAction, GuardConfig, HaltReason};

    let guard = Guard::without_scene("base", GuardConfig::default()).unwrap();
    let paper = paper();
    let v = Validity::new(paper.rules().clone(), guard.model().clone(), vec![], guard.config().margin_m);
    let (q0, q1, _) = through_self_collision(&v, 7);
    // No obstacles: only rule 4 stops the command; q_prev is held.
    let step = guard.check(&q0, &q1, 0.025);
    match &step.action {
        GuardAction::Halted(HaltReason::SelfCollision(c)) => {
            assert!(c.s > 0.0 && c.s < 1.0 && c.nearest.clearance_m < guard.config().margin_m, "{c}");
            assert_ne!(c.nearest.link_name, c.nearest.other_name);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(step.q_cmd, q0);
    assert!(step.to_string().starts_with("halted for self-collision: `"), "{step}");
    // A small step from the same valid configuration, away from it, is sent whole.
    let small = q0 + (q0 - q1) * (0.005 / (q1 - q0).amax());
    if v.check_configuration(&small, None).is_ok() {
        let sent = guard.check(&q0, &small, 0.025);
        assert!(!sent.action.is_halt(), "{sent}");
        assert_eq!(sent.q_cmd, small);
    }
}
