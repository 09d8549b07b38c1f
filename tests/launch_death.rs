//! The trajectory node stops the arm when its launch dies: `kill -9` of the roslaunch of
//! launch/motomini_real.launch (robot_ip 127.0.0.1; streaming mode, and trajectory mode where
//! the stop is the driver's `stop_motion`) while the arm moves along the paper path on
//! the TCP emulator (scripts/motoros_sim, started outside the launch, as a real controller
//! is); the emulator's own `status` (its control port) shows the arm stopped within 0.5 s,
//! and the node says why (`motomini_dik::dik::launch_watch`: the Ctrl-C path).
//!
//! Needs ROS (roslaunch) and the emulator's ports 127.0.0.1:50240-50243: the test takes
//! /tmp/motomini-rostest.lock (as the rostests are run) for its whole run, unless a process
//! above it (`flock /tmp/motomini-rostest.lock scripts/test`) already holds it.

use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::os::unix::io::AsRawFd;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The emulator's `status` line: (in_motion, joint positions).
fn status(port: u16) -> Option<(bool, Vec<f64>)> {
    let mut s = TcpStream::connect(("127.0.0.1", port)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(1))).ok()?;
    s.write_all(b"status\n").ok()?;
    let mut line = String::new();
    BufReader::new(s).read_line(&mut line).ok()?;
    let in_motion = line.contains("in_motion=yes");
    let q = line
        .split("q=[")
        .nth(1)?
        .trim_end()
        .trim_end_matches(']')
        .split(',')
        .map(|x| x.parse().ok())
        .collect::<Option<Vec<f64>>>()?;
    Some((in_motion, q))
}

fn moved(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// The children of `pid` (from /proc), to end them by PID after the launch is killed.
fn children_of(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(p) = entry.file_name().to_string_lossy().parse::<u32>() else { continue };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{p}/stat")) else { continue };
        // pid (comm) state ppid ...: comm may hold spaces, so split after the last ')'.
        let after = stat.rsplit(')').next().unwrap_or("");
        if after.split_whitespace().nth(1).and_then(|x| x.parse::<u32>().ok()) == Some(pid) {
            out.push(p);
        }
    }
    out
}

struct Cleanup(Vec<u32>, Vec<Child>);

impl Drop for Cleanup {
    fn drop(&mut self) {
        for &p in &self.0 {
            unsafe { libc::kill(p as i32, libc::SIGTERM) };
        }
        for c in &mut self.1 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

const LOCK: &str = "/tmp/motomini-rostest.lock";

/// A process above this one is `flock /tmp/motomini-rostest.lock ...` (it holds the lock for
/// the command it runs, this test included: waiting for it would never end).
fn an_ancestor_holds_the_lock() -> bool {
    let mut pid = std::process::id();
    for _ in 0..64 {
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else { return false };
        let Some(ppid) = stat.rsplit(')').next().and_then(|a| a.split_whitespace().nth(1)).and_then(|p| p.parse().ok())
        else {
            return false;
        };
        if ppid <= 1 {
            return false;
        }
        let cmdline = std::fs::read(format!("/proc/{ppid}/cmdline")).unwrap_or_default();
        let args: Vec<&[u8]> = cmdline.split(|b| *b == 0).collect();
        if args.first().is_some_and(|a| a.ends_with(b"flock")) && args.iter().any(|a| *a == LOCK.as_bytes()) {
            return true;
        }
        pid = ppid;
    }
    false
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

#[test]
fn kill_9_of_the_launch_stops_the_arm_within_half_a_second() {
    kill_9_stops_the_arm("streaming");
}

/// Trajectory mode: the node's shutdown path calls `stop_motion` (looked up before the motion,
/// so it reaches the driver whatever happened to the launch).
#[test]
fn kill_9_of_the_launch_stops_the_arm_in_trajectory_mode_too() {
    kill_9_stops_the_arm("trajectory");
}

/// `kill -9` of the launch in `mode` (streaming, trajectory), the arm 1.5 s into the path.
fn kill_9_stops_the_arm(mode: &str) {
    // One at a time in this process too (the emulator's ports; the file lock may be an ancestor's).
    static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let lock = std::fs::File::create(LOCK).unwrap();
    // Run under `flock LOCK scripts/test` (an ancestor holds it for us): proceed; else wait.
    if unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 && !an_ancestor_holds_the_lock() {
        assert_eq!(unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX) }, 0);
    }
    let tmp = std::env::temp_dir().join(format!("launch_death_{mode}_{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let ros_env = |c: &mut Command| {
        c.env("ROS_PACKAGE_PATH", root())
            .env("ROS_HOME", tmp.join("ros"))
            .env("PATH", format!("/usr/bin:/bin:{}", std::env::var("PATH").unwrap_or_default()));
    };
    let mut cleanup = Cleanup(Vec::new(), Vec::new());
    let sim_log = std::fs::File::create(tmp.join("sim.log")).unwrap();
    let sim = Command::new(env!("CARGO_BIN_EXE_motoros_sim-bin"))
        .stdout(sim_log.try_clone().unwrap())
        .stderr(sim_log)
        .spawn()
        .unwrap();
    cleanup.1.push(sim);
    let t0 = Instant::now();
    while status(50243).is_none() {
        assert!(t0.elapsed() < Duration::from_secs(10), "the emulator did not start");
        std::thread::sleep(Duration::from_millis(50));
    }
    let port = free_port();
    let log_path: PathBuf = tmp.join("launch.log");
    let log = std::fs::File::create(&log_path).unwrap();
    let mut launch = Command::new("roslaunch");
    ros_env(&mut launch);
    launch
        .args(["-p", &port.to_string(), "motomini_dik", "motomini_real.launch", "robot_ip:=127.0.0.1"])
        .arg(format!("mode:={mode}"))
        .env("ROS_MASTER_URI", format!("http://127.0.0.1:{port}"))
        .stdout(log.try_clone().unwrap())
        .stderr(log)
        .process_group(0);
    let mut launch = launch.spawn().expect("roslaunch (ROS installed?)");
    let launch_pid = launch.id();
    // The arm moving along the path, 1.5 s in.
    let (_, q_start) = status(50243).unwrap();
    let t0 = Instant::now();
    loop {
        let (_, q) = status(50243).unwrap();
        if moved(&q, &q_start) > 0.01 {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(90),
            "the arm did not move; launch log:\n{}",
            std::fs::read_to_string(&log_path).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(1500));
    let (in_motion, q_before) = status(50243).unwrap();
    assert!(in_motion, "the arm is not in motion before the kill");
    // The launch's processes (nodes, master): ended by PID at the end, whatever happens.
    cleanup.0 = children_of(launch_pid);
    let killed_at = Instant::now();
    unsafe { libc::kill(launch_pid as i32, libc::SIGKILL) };
    let _ = launch.wait();
    // The arm at rest: not in motion and the joints still for 100 ms.
    let mut last = q_before.clone();
    let mut still_since: Option<Instant> = None;
    let stopped_after = loop {
        let (in_motion, q) = status(50243).expect("the emulator answers");
        let now = Instant::now();
        if !in_motion && moved(&q, &last) < 1e-6 {
            let since = *still_since.get_or_insert(now);
            if now - since >= Duration::from_millis(100) {
                break since - killed_at;
            }
        } else {
            still_since = None;
        }
        last = q;
        assert!(killed_at.elapsed() < Duration::from_secs(10), "the arm still moves 10 s after the kill");
        std::thread::sleep(Duration::from_millis(10));
    };
    let (_, q_after) = status(50243).unwrap();
    println!(
        "{mode}: arm at rest {stopped_after:?} after kill -9 of roslaunch ({:.4} rad moved since)",
        moved(&q_after, &q_before)
    );
    // The node's own account: the launch watch, then the Ctrl-C path's exit.
    let t0 = Instant::now();
    let text = loop {
        let text = std::fs::read_to_string(&log_path).unwrap_or_default();
        if text.contains("exiting with status") || t0.elapsed() > Duration::from_secs(5) {
            break text;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(
        text.contains("the launch died: parent process") && text.contains("stopping the arm"),
        "the node did not say why; launch log:\n{text}"
    );
    assert!(text.contains("exiting with status"), "the node did not exit; launch log:\n{text}");
    assert!(stopped_after < Duration::from_millis(500), "the arm stopped {stopped_after:?} after the kill");
}
