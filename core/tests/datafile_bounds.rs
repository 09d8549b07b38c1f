//! Data-file values beyond their bounds: an angle beyond ±2π is refused by line and column
//! before anything else looks at it, and the refusal of a point out of the arm's reach gives
//! the refused sample's true distance (not the distance of a midpoint of the pass's bisection).

use motomini_dik::arm::feasibility::{check, ArmSetup, FeasibilityOptions, Problem};
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::datafile;
use motomini_dik::kinematics::{tool_down_rotation, Chain, JointVector};
use motomini_dik::reference::Reference;

const MOCK_START: [f64; 6] =
    [0.4500297738086902, 0.4612176557953227, -0.13579926600132586, 0.0, 0.5970169217966892, -0.4500297738086963];

#[test]
fn a_pitch_of_1e9_is_refused_by_line_and_column() {
    let text = "0.207 0.1 0.015 0 3.14159 0 0.5\n0.2 0.1 0.015 0 1e9 0 0.5\n0.1 0.1 0.015 0 3.14159 0 0.5\n";
    let e = datafile::parse_numbered(text, "pitch.txt").unwrap_err().to_string();
    assert_eq!(e, "pitch.txt:2:17: field `pitch`: `1e9` rad is beyond ±2π (±6.2832 rad): roll, pitch and yaw are radians in [-2π, 2π]");
}

#[test]
fn a_z_of_1e9_is_refused_with_the_samples_true_distance() {
    let chain = Chain::motomini().unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let text = "0.207 0.1 0.015 0.5\n0.207 0.1 1e9 0.5\n0.1 0.1 0.015 0.5\n";
    let n = datafile::parse_numbered(text, "z.txt").unwrap();
    let r = Reference::from_path(&n.points, 0.025).unwrap().with_source_lines(&n.lines).unwrap();
    let q = JointVector::from_column_slice(&MOCK_START);
    let e =
        check(&ArmSetup::new(&chain, tool_down_rotation().matrix(), &limiter), &r, &q, &FeasibilityOptions::default())
            .unwrap_err();
    let text = e.to_string();
    println!("{text}");
    let (centre, reach) = chain.reach_bound();
    let sample = r.samples()[e.sample].position_m;
    let true_distance = (sample - centre).norm();
    match e.problem {
        Problem::OutOfReach { distance_m, reach_m } => {
            assert_eq!(distance_m, true_distance);
            assert_eq!(reach_m, reach);
        }
        ref other => panic!("{other:?}"),
    }
    assert!(text.starts_with("line 2 (on the move from line 1), reference sample 1"), "{text}");
    assert!(text.contains(&format!("({true_distance:.4} m from the first joint")), "{text}");
    // The sample lies 1/20 of the way (0.025 s of 0.5 s) to z = 1e9: 5e7 m away.
    assert!((true_distance - 5e7).abs() < 1.0, "{true_distance}");
}
