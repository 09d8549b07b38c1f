//! `apf_plan` refuses before anything moves (issue 12): a path the arm cannot follow is not
//! written (exit 7) unless `--allow-infeasible`, which writes it with a WARNING header line;
//! a failed run leaves nothing at `--out` (an earlier file is removed); a scene `frame` that is
//! not a frame of the arm and absurd coordinates are refused as scene keys.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use motomini_dik::arm::feasibility::{check, ArmSetup, FeasibilityOptions};
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::datafile;
use motomini_dik::kinematics::{tool_down_rotation, Chain};
use motomini_dik::reference::Reference;

fn tmp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("refuse_apf_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_apf_plan-bin")).args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn scene(dir: &Path, body: &str) -> String {
    let p = dir.join("scene.yaml");
    std::fs::write(&p, body).unwrap();
    p.display().to_string()
}

const FAR_GOAL: &str =
    "start: [0.207, 0.1, 0.015]\ngoal: [2, 2, 2]\nobstacles: [{center: [0.15, 0.0, 0.3], radius: 0.02}]\n";

#[test]
fn a_goal_out_of_reach_is_refused_even_with_allow_arm_collision() {
    let dir = tmp_dir("far");
    let out = dir.join("path.txt");
    let o = run(&["--scene", &scene(&dir, FAR_GOAL), "--out", out.to_str().unwrap(), "--allow-arm-collision"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(7), "{e}");
    assert!(e.contains("the arm cannot follow the path: line 8 (on the move from line 7), reference sample"), "{e}");
    // The APF path runs straight out: the arm stretches (the elbow singularity) on the way.
    assert!(e.contains("`joint_3_u`"), "{e}");
    // The end-effector method's refusal points to the planner that plans the arm.
    assert!(e.contains("`apf_plan --scene FILE --whole-arm --out PATH` plans the arm's configuration"), "{e}");
    assert!(!out.exists());
}

#[test]
fn whole_arm_start_and_goal_across_the_wrist_singularity_are_refused_before_planning() {
    let dir = tmp_dir("across");
    let out = dir.join("path.txt");
    std::fs::write(&out, "earlier\n").unwrap();
    let body = "start: [0.14, 0.05, -0.12]\ngoal: [0.22, 0.0, 0.0]\nobstacles: []\narm: {tool_tilt_max_deg: 30}\n";
    let o = run(&["--scene", &scene(&dir, body), "--whole-arm", "--out", out.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("no whole-arm path can be tracked: start [0.1400, 0.0500, -0.1200] m and goal [0.2200, 0.0000, 0.0000] m are on opposite sides of a singularity"), "{e}");
    assert!(e.contains("wrist singularity") && e.contains("move the goal or the start"), "{e}");
    assert!(!out.exists(), "nothing at --out after a refusal");
}

#[test]
fn whole_arm_a_turn_of_joint_1_past_a_sphere_beside_the_base_column_is_refused_before_planning() {
    // Start on the left, goal on the right, a sphere 0.096 m from the base axis between them at
    // the column's height: joint_1_s must turn past it, and there the base column is within the
    // margin of it whatever the other joints do.
    let dir = tmp_dir("column");
    let out = dir.join("path.txt");
    let body = "start: [0.030, 0.230, -0.071]\ngoal: [0.147, -0.111, 0.068]\nobstacles: [{center: [0.087, 0.040, 0.011], radius: 0.019}]\n";
    let o = run(&["--scene", &scene(&dir, body), "--whole-arm", "--out", out.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    for needle in [
        "no whole-arm path can be tracked: `joint_1_s` must turn from 1.4",
        "the base column (which only `joint_1_s` moves, whatever the other joints do) is",
        "from obstacles[0], within the margin 8.00 mm",
        "move obstacles[0] away from the base",
    ] {
        assert!(e.contains(needle), "`{needle}` not in: {e}");
    }
    assert!(!out.exists(), "nothing at --out after a refusal");
}

#[test]
fn allow_infeasible_writes_the_path_with_a_warning_in_its_header() {
    let dir = tmp_dir("far_allowed");
    let out = dir.join("path.txt");
    let o = run(&[
        "--scene",
        &scene(&dir, FAR_GOAL),
        "--out",
        out.to_str().unwrap(),
        "--allow-arm-collision",
        "--allow-infeasible",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let warning = text.lines().nth(4).unwrap();
    assert!(
        warning.starts_with("# WARNING: the arm cannot follow this path (the trajectory node will refuse it): line 8"),
        "{text}"
    );
    assert!(warning.ends_with("written with --allow-infeasible"), "{warning}");
    // Tracked anyway, the node's pass refuses it before robot_enable, at the same line.
    let n = datafile::read_numbered(&out).unwrap();
    let chain = Chain::motomini().unwrap();
    let r = Reference::from_path(&n.points, 0.025).unwrap().with_source_lines(&n.lines).unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let q0 = motomini_dik::robot::paper_start_q();
    let e =
        check(&ArmSetup::new(&chain, tool_down_rotation().matrix(), &limiter), &r, &q0, &FeasibilityOptions::default())
            .unwrap_err();
    assert_eq!(e.line(), Some(8), "{e}");
    assert!(e.time_s < 1.0, "refused at {} s, not after the motion", e.time_s);
}

#[test]
fn a_written_path_passes_the_pass_the_node_runs_and_its_lines_are_the_files() {
    let dir = tmp_dir("paper");
    let out = dir.join("path.txt");
    let paper = concat!(env!("CARGO_MANIFEST_DIR"), "/config/paper_scene.yaml");
    let o = run(&["--scene", paper, "--out", out.to_str().unwrap(), "--allow-arm-collision"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.lines().nth(4).unwrap().starts_with("# feasibility: all 353 samples"), "{text}");
    assert!(text.lines().nth(5).unwrap().starts_with("# timing: within the joint speed limits"), "{text}");
    let n = datafile::read_numbered(&out).unwrap();
    assert_eq!(n.lines[0], 7, "the first point is on line 7, after the 6 header lines");
    // The node's pass on the file as path_planning_input would publish it.
    let chain = Chain::motomini().unwrap();
    let r = Reference::from_path(&n.points, 0.025).unwrap().with_source_lines(&n.lines).unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let q0 = motomini_dik::robot::paper_start_q();
    check(&ArmSetup::new(&chain, tool_down_rotation().matrix(), &limiter), &r, &q0, &FeasibilityOptions::default())
        .unwrap();
}

#[test]
fn a_failed_run_leaves_nothing_at_out() {
    let dir = tmp_dir("stale");
    let out = dir.join("path.txt");
    // Infeasible (7), a bad scene (2), a bad argument (2): each removes the earlier file.
    for args in [
        vec!["--scene".to_string(), scene(&dir, FAR_GOAL), "--allow-arm-collision".into()],
        vec!["--scene".to_string(), scene(&dir, "start: [0, 0]\n")],
        vec!["--scene".to_string(), scene(&dir, FAR_GOAL), "--lambda".into(), "-1".into()],
    ] {
        std::fs::write(&out, "0 0 0 1\n").unwrap();
        let mut a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        a.extend(["--out", out.to_str().unwrap()]);
        let o = run(&a);
        let e = stderr(&o);
        assert_ne!(o.status.code(), Some(0), "{e}");
        assert!(!out.exists(), "{args:?}: the earlier file is still there\n{e}");
        assert!(e.contains("removed") && e.contains("nothing is at PATH after a failure"), "{e}");
    }
}

#[test]
fn a_frame_not_of_the_arm_and_absurd_coordinates_are_scene_keys() {
    let dir = tmp_dir("keys");
    let out = dir.join("path.txt");
    let cases = [
        (
            "frame: tool0\nstart: [0.207, 0.1, 0.015]\ngoal: [0.1, -0.2, -0.1]\nobstacles: []\n",
            "key `frame`: `tool0` is not a frame of the arm",
        ),
        ("start: [1e300, 0, 0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: []\n", "key `start[0]`: 1e300 m is beyond 10 m"),
        ("start: [.nan, 0, 0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: []\n", "key `start[0]`: NaN is not a finite number"),
    ];
    for (body, needle) in cases {
        let o = run(&["--scene", &scene(&dir, body), "--out", out.to_str().unwrap()]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(needle), "`{needle}` not in {e}");
    }
}
