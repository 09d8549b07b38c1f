//! `scripts/ros roslaunch motomini_dik motomini_mock.launch exit_when_done:=true` as the README
//! runs it (docs/tracking.md, "Exit status"): a run to the goal ends the launch with status 0
//! and no "has died" on the screen, and no per-point `joint_command: ACCEPTED` line there
//! either (those reach rosout.log); a run refused before motion (a data file out of reach)
//! ends it with status 2; the driver killed mid-path (roslaunch then ends the launch, the
//! driver being required) ends it with status 1, the death named; a second launch on the same
//! master ends the first, never with status 0, the second launch named. A misspelt
//! argument is refused before anything starts.
//!
//! Needs ROS (roslaunch). Each launch has its own master on a free port and its own ROS_HOME.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// Runs `scripts/ros roslaunch -p PORT motomini_dik motomini_mock.launch ARGS` with output
/// `screen`; (exit status, the screen, ROS_HOME). Killed (its process group) after 240 s.
fn launch(tag: &str, args: &[&str]) -> (Option<i32>, String, PathBuf) {
    launch_with(tag, args, |_, _, _| {})
}

/// [`launch`], calling `during(screen so far, ROS_HOME, the master's port)` every 0.1 s while
/// the launch runs.
fn launch_with(tag: &str, args: &[&str], mut during: impl FnMut(&str, &Path, &str)) -> (Option<i32>, String, PathBuf) {
    let home = std::env::temp_dir().join(format!("launch_exit_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&home);
    std::fs::create_dir_all(&home).unwrap();
    let screen = home.join("screen.txt");
    let out = std::fs::File::create(&screen).unwrap();
    let port = free_port().to_string();
    let mut child = Command::new(root().join("scripts/ros"))
        .args(["roslaunch", "-p", &port, "motomini_dik", "motomini_mock.launch"])
        .args(args)
        .env("ROS_MASTER_URI", format!("http://127.0.0.1:{port}"))
        .env("ROS_HOME", &home)
        .stdout(out.try_clone().unwrap())
        .stderr(out)
        .process_group(0)
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(240) {
            unsafe { libc::kill(-(child.id() as i32), libc::SIGKILL) };
            let _ = child.wait();
            panic!(
                "{tag}: the launch still runs after 240 s:\n{}",
                std::fs::read_to_string(&screen).unwrap_or_default()
            );
        }
        during(&std::fs::read_to_string(&screen).unwrap_or_default(), &home, &port);
        std::thread::sleep(Duration::from_millis(100));
    };
    (status.code(), std::fs::read_to_string(&screen).unwrap(), home)
}

#[test]
fn the_launch_ends_with_the_trajectory_nodes_status() {
    let (code, screen, home) = launch("goal", &["exit_when_done:=true"]);
    assert_eq!(code, Some(0), "a run to the goal:\n{screen}");
    assert!(screen.contains("exiting with status 0"), "the node did not reach the goal:\n{screen}");
    assert!(!screen.contains("has died"), "a clean finish printed as a death:\n{screen}");
    assert!(!screen.contains("joint_command: ACCEPTED"), "per-point lines on the screen:\n{screen}");
    // ... but they reach rosout (its log file).
    let logs = std::fs::read_dir(home.join("log")).unwrap().flatten().map(|e| e.path().join("rosout.log"));
    let accepted: usize =
        logs.map(|p| std::fs::read_to_string(p).unwrap_or_default().matches("joint_command: ACCEPTED").count()).sum();
    assert!(accepted > 100, "{accepted} per-point lines in rosout.log");

    let reach = root().join("test/data/refuse_reach_path.txt");
    let (code, screen, _) = launch("refused", &["exit_when_done:=true", &format!("path_file:={}", reach.display())]);
    assert_eq!(code, Some(2), "a run refused before motion:\n{screen}");
    assert!(screen.contains("refused before moving"), "{screen}");
}

#[test]
fn a_misspelt_launch_argument_is_refused_before_anything_starts() {
    let (code, screen, _) = launch("misspelt", &["pathfile:=x.txt"]);
    assert_eq!(code, Some(2), "{screen}");
    assert!(
        screen.contains(
            "roslaunch argument `pathfile:=` is not declared by motomini_mock.launch; did you mean `path_file:=`?"
        ),
        "{screen}"
    );
    assert!(!screen.contains("started roslaunch server"), "roslaunch started:\n{screen}");
}

/// The pid of the node `name` roslaunch started with its logs under `home` (its command line
/// holds `__name:=NAME` and `__log:=HOME/...`).
fn node_pid(name: &str, home: &Path) -> Option<i32> {
    let log = format!("__log:={}", home.display());
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: i32 = e.file_name().to_str()?.parse().ok()?;
        let cmdline = std::fs::read(e.path().join("cmdline")).ok()?;
        let args: Vec<&[u8]> = cmdline.split(|b| *b == 0).collect();
        let has = |a: &str| args.iter().any(|x| x.starts_with(a.as_bytes()));
        (has(&format!("__name:={name}")) && has(&log)).then_some(pid)
    })
}

/// The mock driver SIGKILLed 2 s into the path of a launch with `args`: (the launch's exit
/// status, its screen).
fn kill_the_driver_mid_path(tag: &str, args: &[&str], started: &str) -> (Option<i32>, String) {
    let (mut killed_at, mut tracking_since) = (None, None);
    let (code, screen, _) = launch_with(tag, args, |screen, home, _| {
        if killed_at.is_some() || !screen.contains(started) {
            return;
        }
        // 2 s into the path (the paper's run takes about 9 s).
        if tracking_since.get_or_insert_with(Instant::now).elapsed() < Duration::from_secs(2) {
            return;
        }
        if let Some(pid) = node_pid("mock_motoman_driver", home) {
            unsafe { libc::kill(pid, libc::SIGKILL) };
            killed_at = Some(pid);
        }
    });
    assert!(killed_at.is_some(), "{tag}: the driver was never found to kill:\n{screen}");
    (code, screen)
}

#[test]
fn the_driver_killed_mid_path_ends_the_launch_as_a_fault_naming_the_death() {
    for (tag, args, started) in [
        ("driver_killed", &["exit_when_done:=true"][..], " samples, planned "),
        ("driver_killed_trajectory", &["exit_when_done:=true", "mode:=trajectory"][..], "trajectory mode: "),
    ] {
        let (code, screen) = kill_the_driver_mid_path(tag, args, started);
        assert_eq!(code, Some(1), "{tag}: the driver killed mid-path:\n{screen}");
        // Named whichever comes first: roslaunch's shutdown (the driver is required) or the
        // state's timeout.
        assert!(
            screen.contains("the driver died before the shutdown: `/mock_motoman_driver`")
                || screen.contains("the driver died: `/mock_motoman_driver`"),
            "{tag}: {screen}"
        );
        assert!(screen.contains("exiting with status 1"), "{tag}: {screen}");
    }
}

/// A data file's text with every Δt (the fourth field) `factor` times longer.
fn slowed(text: &str, factor: f64) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        if line.starts_with('#') || fields.len() < 4 {
            out.push_str(line);
        } else {
            let dt: f64 = fields[3].parse().unwrap();
            out.push_str(&format!("{} {} {} {:.9}", fields[0], fields[1], fields[2], dt * factor));
            for f in &fields[4..] {
                out.push(' ');
                out.push_str(f);
            }
        }
        out.push('\n');
    }
    out
}

#[test]
fn a_second_launch_on_the_same_master_ends_the_first_never_as_done_and_names_it() {
    let second_home = std::env::temp_dir().join(format!("launch_exit_second_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&second_home);
    std::fs::create_dir_all(&second_home).unwrap();
    // The paper path at a quarter of its speed (35 s): the second launch's nodes come up while
    // the first still tracks, however busy the machine (they replace the first's by name).
    let slow_path = second_home.join("slow_path.txt");
    std::fs::write(
        &slow_path,
        slowed(&std::fs::read_to_string(root().join("config/paper_path_modified.txt")).unwrap(), 4.0),
    )
    .unwrap();
    let path_arg = format!("path_file:={}", slow_path.display());
    let (mut second, mut tracking_since) = (None, None);
    let (code, screen, _) = launch_with("first", &["exit_when_done:=true", &path_arg], |screen, _, port| {
        if second.is_some() || !screen.contains(" samples, planned ") {
            return;
        }
        if tracking_since.get_or_insert_with(Instant::now).elapsed() < Duration::from_secs(2) {
            return;
        }
        let out = std::fs::File::create(second_home.join("screen.txt")).unwrap();
        second = Some(
            Command::new(root().join("scripts/ros"))
                .args(["roslaunch", "-p", port, "motomini_dik", "motomini_mock.launch"])
                .env("ROS_MASTER_URI", format!("http://127.0.0.1:{port}"))
                .env("ROS_HOME", &second_home)
                .stdout(out.try_clone().unwrap())
                .stderr(out)
                .process_group(0)
                .spawn()
                .unwrap(),
        );
    });
    let mut second = second.expect("the second launch was never started");
    unsafe { libc::kill(-(second.id() as i32), libc::SIGKILL) };
    let _ = second.wait();
    // Shut down (3) when roslaunch ends the first launch (a required node replaced) or the
    // master shuts its trajectory node down; stopped (1) when the state stops first.
    assert!(matches!(code, Some(1 | 3)), "the first launch, after a second on its master: {code:?}\n{screen}");
    assert!(screen.contains("a second launch on this master "), "the second launch named:\n{screen}");
    assert!(screen.contains("stopping the arm: "), "{screen}");
}
