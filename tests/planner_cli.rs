//! `apf_plan`: arguments, summary, exit codes, and no file at --out on failure.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use motomini_dik::datafile;

fn tmp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("apf_plan_cli_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_apf_plan-bin")).args(args).output().unwrap()
}

fn paper_scene() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/config/paper_scene.yaml").to_string()
}

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn write_scene(dir: &Path, body: &str) -> String {
    let path = dir.join("scene.yaml");
    std::fs::write(&path, body).unwrap();
    path.display().to_string()
}

#[test]
fn modified_plan_writes_the_data_file_and_the_summary() {
    let dir = tmp_dir("ok");
    let out = dir.join("path.txt");
    let o = run(&[
        "--scene",
        &paper_scene(),
        "--out",
        out.to_str().unwrap(),
        "--allow-arm-collision",
        "--svg",
        dir.join("fig").to_str().unwrap(),
    ]);
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{stderr}");
    for needle in [
        "iterations:     110",
        "path length:",
        "clearance obstacles[0]",
        "clearance obstacles[1]",
        "total time:",
        "planning time:",
        "arm:",
    ] {
        assert!(stdout.contains(needle), "missing `{needle}` in\n{stdout}");
    }
    assert!(stderr.contains("WARNING: arm link `forearm` collides with obstacles[1]"), "{stderr}");
    let points = datafile::read(&out).unwrap();
    assert_eq!(points.len(), 111);
    assert!((points[0].position_m - nalgebra::Vector3::new(0.207, 0.1, 0.015)).norm() < 1e-9);
    for f in ["modified_path.svg", "modified_position.svg", "modified_forces.svg", "modified_distance.svg"] {
        let svg = std::fs::read_to_string(dir.join("fig").join(f)).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("<polyline"), "{f}");
    }
}

#[test]
fn arm_collision_is_refused_without_the_flag_and_nothing_is_written() {
    let dir = tmp_dir("arm");
    let out = dir.join("path.txt");
    let o = run(&["--scene", &paper_scene(), "--out", out.to_str().unwrap()]);
    let (_, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(6), "{stderr}");
    assert!(stderr.contains("arm link `forearm` collides with obstacles[1]"), "{stderr}");
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "no temporary file left");
}

#[test]
fn traditional_with_lambda_reports_table_ii_time() {
    let dir = tmp_dir("trad");
    let out = dir.join("trad.txt");
    let o = run(&[
        "--scene",
        &paper_scene(),
        "--method",
        "traditional",
        "--lambda",
        "0.1",
        "--out",
        out.to_str().unwrap(),
        "--allow-arm-collision",
    ]);
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    let points = datafile::read(&out).unwrap();
    assert!(points.iter().all(|p| p.dt_s == 0.1));
    let n = points.len() - 1;
    assert!(stdout.contains(&format!("iterations:     {n}")));
    assert!(stdout.contains(&format!("total time:     {:.2} s", n as f64 * 0.1)), "{stdout}");
}

#[test]
fn local_minimum_exits_3_with_the_reason_and_no_file() {
    let dir = tmp_dir("minimum");
    let scene = write_scene(&dir, "start: [0.30, 0.0, -0.05]\ngoal: [0.17, 0.0, -0.05]\nobstacles: [{center: [0.235, 0.0, -0.05], radius: 0.03}]\n");
    let out = dir.join("path.txt");
    let o = run(&["--scene", &scene, "--method", "traditional", "--out", out.to_str().unwrap()]);
    let (_, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("local minimum"), "{stderr}");
    assert!(!out.exists());
    // The modified planner escapes it (and this sphere is clear of the arm).
    let o = run(&["--scene", &scene, "--out", out.to_str().unwrap()]);
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stdout}{stderr}");
    assert!(stdout.contains("escapes:"), "{stdout}");
}

#[test]
fn collision_and_iteration_limit_have_their_own_exit_codes() {
    let dir = tmp_dir("codes");
    let body =
        "start: [0.25, 0.0, 0.0]\ngoal: [0.10, 0.0, 0.0]\nobstacles: [{center: [0.175, 0.0, 0.0], radius: 0.03}]\n";
    let scene = write_scene(&dir, body);
    let out = dir.join("path.txt");
    let o = run(&["--scene", &scene, "--method", "traditional", "--lambda", "13", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4), "{}", text(&o).1);
    assert!(text(&o).1.contains("collision"));
    let scene = write_scene(&dir, &format!("{body}max_iterations: 5\n"));
    let o = run(&["--scene", &scene, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(5));
    assert!(text(&o).1.contains("iteration limit"));
    assert!(!out.exists());
}

#[test]
fn bad_arguments_and_bad_scenes_exit_2_naming_the_problem() {
    let dir = tmp_dir("bad");
    let out = dir.join("p.txt");
    let o = run(&["--scene", &paper_scene()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("--out PATH is required"));
    let o = run(&["--scene", &paper_scene(), "--out", out.to_str().unwrap(), "--method", "fast"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("invalid value 'fast' for '--method <METHOD>'"), "{}", text(&o).1);
    let o = run(&["--scene", &paper_scene(), "--out", out.to_str().unwrap(), "--lambda", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("-1 must be a finite number > 0"), "{}", text(&o).1);
    let o = run(&["--scene", &paper_scene(), "--out", out.to_str().unwrap(), "--bogus"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("unexpected argument '--bogus'"), "{}", text(&o).1);
    let scene = write_scene(
        &dir,
        "start: [0.2, 0.1, 0.0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: [{center: [0.15, 0, 0], radius: -0.02}]\n",
    );
    let o = run(&["--scene", &scene, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("key `obstacles[0].radius`"), "{}", text(&o).1);
    let o = run(&["--scene", "/nonexistent.yaml", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("/nonexistent.yaml: cannot read"));
    assert!(!out.exists());
}

#[test]
fn arm_aware_flag_plans_around_the_arm_instead_of_refusing() {
    let dir = tmp_dir("arm_aware");
    let scene = write_scene(&dir, "start: [0.2152, 0.1064, -0.1144]\ngoal: [0.1061, 0.2017, -0.0191]\nobstacles: [{center: [0.1846, 0.1734, -0.0541], radius: 0.0299}]\n");
    let out = dir.join("path.txt");
    let o = run(&["--scene", &scene, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(6), "{}", text(&o).1);
    assert!(!out.exists());
    let o = run(&["--scene", &scene, "--out", out.to_str().unwrap(), "--arm-aware"]);
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stdout}{stderr}");
    assert!(!stderr.contains("WARNING"));
    assert!(datafile::read(&out).unwrap().len() > 10);
}

#[test]
fn whole_arm_plan_keeps_every_link_clear_and_writes_the_file() {
    let dir = tmp_dir("whole_arm");
    let out = dir.join("path.txt");
    let o = run(&["--scene", &paper_scene(), "--whole-arm", "--out", out.to_str().unwrap()]);
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{stderr}");
    for needle in [
        "whole-arm planner",
        "arm clearance:",
        "certified over the whole motion",
        "path length:",
        "feasibility:",
        "orientation constant (no rpy columns)",
    ] {
        assert!(stdout.contains(needle), "missing `{needle}` in\n{stdout}");
    }
    let file = std::fs::read_to_string(&out).unwrap();
    assert!(file.starts_with("# whole-arm path, apf_plan --scene"), "{file}");
    assert!(file.contains("arm clearance 8.00 mm certified continuously"), "{file}");
    let points = datafile::read(&out).unwrap();
    assert!(points.len() > 50 && points.iter().all(|p| p.rpy_rad.is_none()));
    let length: f64 = points.windows(2).map(|w| (w[1].position_m - w[0].position_m).norm()).sum();
    assert!(length <= 0.60, "tool-down whole-arm path {length} m");
    let start = nalgebra::Vector3::new(0.207, 0.1, 0.015);
    let goal = nalgebra::Vector3::new(0.096, -0.201, -0.14);
    assert!((points[0].position_m - start).norm() < 1e-4 && (points.last().unwrap().position_m - goal).norm() < 1e-3);
}

#[test]
fn whole_arm_with_a_tilt_writes_the_rpy_columns() {
    let dir = tmp_dir("whole_arm_tilt");
    let scene = std::fs::read_to_string(paper_scene()).unwrap() + "arm: {tool_tilt_max_deg: 30}\n";
    let scene = write_scene(&dir, &scene);
    let out = dir.join("path.txt");
    let o = run(&["--scene", &scene, "--whole-arm", "--out", out.to_str().unwrap()]);
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("varies (rpy columns written)"), "{stdout}");
    let file = std::fs::read_to_string(&out).unwrap();
    assert!(file.contains("x y z (m) roll pitch yaw (rad, fixed axes) dt (s)"), "{file}");
    let points = datafile::read(&out).unwrap();
    assert!(points.iter().all(|p| p.rpy_rad.is_some()));
    let length: f64 = points.windows(2).map(|w| (w[1].position_m - w[0].position_m).norm()).sum();
    assert!(length <= 0.50, "tilted whole-arm path {length} m");
}

#[test]
fn whole_arm_bad_input_exits_2_naming_the_key_or_flag() {
    let dir = tmp_dir("whole_arm_bad");
    let out = dir.join("path.txt");
    let cases: [(&str, &[&str], &str); 4] = [
        ("arm: {tool_tilt_max_deg: 120}\n", &[], "key `arm.tool_tilt_max_deg`: 120 is out of range"),
        ("arm: {tool_yaw: sideways}\n", &[], "tool_yaw"),
        // The tool straight up at the start: beyond joint 5's range.
        ("arm: {tool_rpy: [0, 0, 0]}\n", &[], "scene key `arm.tool_rpy`"),
        ("", &["--method", "traditional"], "--method is an option of the end-effector planners, not of --whole-arm"),
    ];
    for (extra, flags, needle) in cases {
        let scene = write_scene(&dir, &(std::fs::read_to_string(paper_scene()).unwrap() + extra));
        let mut args = vec!["--scene", scene.as_str(), "--whole-arm", "--out", out.to_str().unwrap()];
        args.extend_from_slice(flags);
        let o = run(&args);
        let (stdout, stderr) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{extra}{flags:?}: {stdout}\n{stderr}");
        assert!(stderr.contains(needle), "{extra}{flags:?}: missing `{needle}` in {stderr}");
        assert!(!out.exists());
    }
    // A start pose where every IK solution puts a link inside a sphere.
    let scene = write_scene(&dir, "start: [0.207, 0.1, 0.015]\ngoal: [0.096, -0.201, -0.14]\nobstacles: [{center: [0.15, 0.07, 0.10], radius: 0.04}]\n");
    let o = run(&["--scene", &scene, "--whole-arm", "--out", out.to_str().unwrap()]);
    let (_, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("scene key `start`: the arm collides at the start pose in every IK solution"), "{stderr}");
    let o = run(&["--scene", &paper_scene(), "--seed", "3", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("--seed is an option of --whole-arm"));
}
