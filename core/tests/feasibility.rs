//! The feasibility pass (issue 12, "refuse before moving") on the project's data files.
//!
//! - the paper paths pass, and how long the pass takes on them (printed);
//! - row 1 of the issue: one line of config/paper_path_modified.txt replaced by
//!   `0.6 0 0.1 0.08` (out of reach, mid-path) is refused, naming that line, the sample's time
//!   and the joint;
//! - a degenerate path (one point) passes: the node ends it at once;
//! - a branch flip (the wrist turned over between two samples) is refused as one.

use std::time::Instant;

use motomini_dik::arm::feasibility::{check, ArmSetup, FeasibilityOptions, Problem};
use motomini_dik::datafile;
use motomini_dik::reference::Reference;

#[path = "common/tracker_fixture.rs"]
mod tracker_fixture;
use tracker_fixture::setup;

fn reference_of_text(text: &str, file: &str) -> Reference {
    let n = datafile::parse_numbered(text, file).unwrap();
    Reference::from_path(&n.points, 0.025).unwrap().with_source_lines(&n.lines).unwrap()
}

#[test]
fn the_paper_paths_pass_and_the_pass_is_fast() {
    let (chain, limiter, rd, q) = setup();
    for name in ["paper_path_modified.txt", "paper_path_traditional.txt"] {
        let file = format!("{}/../config/{name}", env!("CARGO_MANIFEST_DIR"));
        let r = reference_of_text(&std::fs::read_to_string(&file).unwrap(), &file);
        let started = Instant::now();
        let f = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &FeasibilityOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let elapsed = started.elapsed();
        println!(
            "feasibility {name}: {} samples ({:.2} s planned) in {:.2} ms; max joint step {:.4} rad; worst speed ratio {:.3} (joint {}); delay {:.3} s",
            r.samples().len(),
            r.duration_s(),
            elapsed.as_secs_f64() * 1e3,
            f.max_joint_step_rad,
            f.worst_speed_ratio,
            chain.joint_names()[f.worst_joint],
            f.delay_s
        );
        assert_eq!(f.q_rad.len(), r.samples().len());
        assert!(f.max_joint_step_rad < 0.05, "{name}: {}", f.max_joint_step_rad);
        assert!(elapsed.as_secs_f64() < 1.0, "{name}: the pass took {elapsed:?}");
    }
}

#[test]
fn an_out_of_reach_point_mid_path_is_refused_naming_line_time_and_joint() {
    let (chain, limiter, rd, q) = setup();
    let file = format!("{}/../config/paper_path_modified.txt", env!("CARGO_MANIFEST_DIR"));
    let mut lines: Vec<String> = std::fs::read_to_string(&file).unwrap().lines().map(String::from).collect();
    // Line 61 (1-based) of the file, a point mid-path.
    lines[60] = "0.6 0 0.1 0.08".into();
    let text = lines.join("\n");
    let r = reference_of_text(&text, "modified.txt");
    let e = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &FeasibilityOptions::default()).unwrap_err();
    let message = e.to_string();
    println!("refused: {message}");
    assert_eq!(e.line(), Some(61), "{message}");
    assert!(message.starts_with("line 61 (on the move from line 60)"), "{message}");
    assert!(message.contains(&format!("t = {:.3} s", e.time_s)), "{message}");
    // The sample lies on the move from line 60 to line 61 (on the reference's clock: the spike
    // is re-timed so its point is a sample, reference::CHORD_TOLERANCE_M).
    let n = datafile::parse_numbered(&text, "m").unwrap();
    let (t60, t61) = (r.path_times_s()[55], r.path_times_s()[56]);
    assert_eq!(n.lines[56], 61);
    assert!(e.time_s > t60 && e.time_s <= t61 + 1e-9, "{} not in ({t60}, {t61}]", e.time_s);
    let joint = e.joint().unwrap_or_else(|| panic!("no joint named: {message}"));
    assert!(message.contains(chain.joint_names()[joint]), "{message}");
}

#[test]
fn a_goal_beyond_any_reach_is_refused_at_the_first_sample_out_of_reach() {
    let (chain, limiter, rd, q) = setup();
    let r = reference_of_text("0.207 0.1 0.015 1.0\n2 2 2 0.1\n", "far.txt");
    let e = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &FeasibilityOptions::default()).unwrap_err();
    println!("refused: {e}");
    assert_eq!(e.line(), Some(2));
    assert!(e.time_s < 1.0, "refused at the first sample out of reach, not at the goal: {e}");
}

#[test]
fn a_one_point_path_passes() {
    let (chain, limiter, rd, q) = setup();
    let r = reference_of_text("0.207 0.1 0.015 0.5\n", "one.txt");
    let f = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &FeasibilityOptions::default()).unwrap();
    assert_eq!(f.q_rad.len(), 1);
    assert_eq!(r.path_length_m(), 0.0);
}

#[test]
fn a_wrist_flip_between_samples_is_a_branch_flip() {
    let (chain, limiter, rd, q) = setup();
    let r = reference_of_text("0.207 0.1 0.015 0.5\n0.2 0.1 0.015 0.1\n", "p.txt");
    // A continuity bound below the normal step, no bisection: every step is a "jump".
    let options = FeasibilityOptions { max_joint_step_rad: 1e-4, max_bisections: 0, ..FeasibilityOptions::default() };
    let e = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &options).unwrap_err();
    assert!(matches!(e.problem, Problem::BranchFlip { .. }), "{e}");
    assert!(e.to_string().contains("not a continuous joint path"), "{e}");
    // With bisection the same path is continuous.
    let options = FeasibilityOptions { max_joint_step_rad: 1e-3, ..FeasibilityOptions::default() };
    check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &options).unwrap();
}

#[test]
fn a_path_through_the_wrist_singularity_is_refused_as_one() {
    let (chain, limiter, rd, q) = setup();
    // Down in front of the arm: joint_5_b passes pi/2 (joints 4 and 6 aligned).
    let r = reference_of_text("0.207 0.1 0.015 0.4\n0.1294 0.0 -0.1179 0.1\n", "wrist.txt");
    let e = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &FeasibilityOptions::default()).unwrap_err();
    println!("refused: {e}");
    assert!(matches!(e.problem, Problem::Singular { .. }), "{e}");
    assert_eq!(e.line(), Some(2));
    assert!(e.to_string().contains("`joint_4_r`") && e.to_string().contains("`joint_6_t`"), "{e}");
    // With the singularity check off (~singularity_halt 0 is refused by the node) it is reachable.
    check(
        &ArmSetup::new(&chain, &rd, &limiter),
        &r,
        &q,
        &FeasibilityOptions { singularity_halt: 0.0, ..FeasibilityOptions::default() },
    )
    .unwrap();
}

#[test]
fn the_projects_test_data_files_pass() {
    let (chain, limiter, rd, q) = setup();
    for name in ["test/data/short_path.txt", "test/data/refuse_one_point.txt", "test/data/refuse_tiny_path.txt"] {
        let file = format!("{}/../{name}", env!("CARGO_MANIFEST_DIR"));
        let r = reference_of_text(&std::fs::read_to_string(&file).unwrap(), &file);
        check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &FeasibilityOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let file = format!("{}/../test/data/refuse_reach_path.txt", env!("CARGO_MANIFEST_DIR"));
    let r = reference_of_text(&std::fs::read_to_string(&file).unwrap(), &file);
    assert_eq!(
        check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &FeasibilityOptions::default()).unwrap_err().line(),
        Some(61)
    );
}
