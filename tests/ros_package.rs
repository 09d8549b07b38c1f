//! The package as ROS tools see it: package.xml declares every dependency rosdep must install
//! (test/check_package_deps.py against launch pkg=, Python imports, message and Rust message
//! packages), and every launch argument has a doc and docs/launch-args.md is what
//! `roslaunch --ros-args` prints (scripts/launch_args_doc --check).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"))
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn checker() -> PathBuf {
    root().join("test/check_package_deps.py")
}

#[test]
fn package_xml_declares_every_dependency() {
    let o = run(Command::new("/usr/bin/python3").arg(checker()));
    assert!(o.status.success(), "{}", text(&o));
    // The uses it found are real: the checker names what it checked.
    for dep in ["rosbag", "rospy", "actionlib", "std_msgs", "trajectory_msgs", "sensor_msgs", "python3-yaml"] {
        assert!(text(&o).contains(dep), "{dep} not among the checked uses: {}", text(&o));
    }
}

#[test]
fn a_package_xml_missing_a_dependency_fails_the_check() {
    let xml = std::fs::read_to_string(root().join("package.xml")).unwrap();
    let dir = std::env::temp_dir().join(format!("ros_package_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (dep, used_by) in [("rosbag", "launch/record.launch"), ("actionlib", "test/trajectory_action_peer.py")] {
        let line = xml.lines().find(|l| l.contains(&format!(">{dep}<"))).expect("declared");
        let cut = xml.replace(line, "");
        let path = dir.join(format!("package_without_{dep}.xml"));
        std::fs::write(&path, cut).unwrap();
        let o = run(Command::new("/usr/bin/python3").arg(checker()).arg(&path));
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains(&format!("  {dep} (used by")), "{}", text(&o));
        assert!(text(&o).contains(used_by), "{}", text(&o));
    }
    let o = run(Command::new("/usr/bin/python3").arg(checker()).arg(dir.join("none.xml")));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn every_launch_argument_has_a_doc_and_docs_launch_args_md_is_current() {
    let o = run(Command::new(root().join("scripts/launch_args_doc")).arg("--check"));
    assert!(o.status.success(), "{}", text(&o));
    let doc = std::fs::read_to_string(root().join("docs/launch-args.md")).unwrap();
    for launch in std::fs::read_dir(root().join("launch")).unwrap() {
        let name = launch.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".launch") {
            assert!(doc.contains(&format!("## {name}")), "{name} missing from docs/launch-args.md");
        }
    }
    assert!(!doc.contains("undocumented"), "an undocumented argument in docs/launch-args.md");
    assert!(doc.contains("Optional Arguments:"), "{doc}");
}

/// rosrun searches the whole package folder, dot-folders (.target/) included: each name finds
/// one executable, the wrapper in scripts/ (the cargo binaries are NAME-bin), so
/// `rosrun motomini_dik apf_plan` runs without asking which one.
#[test]
fn rosrun_finds_one_executable_per_name() {
    let o = run(Command::new(root().join("scripts/ros"))
        .args(["rosrun", "motomini_dik", "apf_plan", "--help"])
        .stdin(std::process::Stdio::null()));
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(!t.contains("non-unique"), "rosrun asked:\n{t}");
    assert!(t.contains("Usage: apf_plan"), "{t}");
}
