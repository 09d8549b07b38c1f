//! The trajectory node stops the arm when its launch dies: `kill -9` of the roslaunch of
//! launch/motomini_real.launch (robot_ip 127.0.0.1; streaming mode, and trajectory mode where
//! the stop is the driver's `stop_motion`) while the arm moves along the paper path on
//! the TCP emulator (scripts/motoros_sim, started outside the launch, as a real controller
//! is); the emulator's own `status` (its control port) shows the queue emptied (`stops`) within
//! the stop's bound (one control period to notice, `stop_answer_s` for the driver to answer
//! `stop_motion`), the arm at rest where that stop left it (`stop_rest`: the motion committed
//! then, nothing queued played after it), and the node says why
//! (`motomini_dik::os::launch_watch`: the Ctrl-C path).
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

use motomini_dik::dik::modes::session::DEFAULT_PERIOD_S;
use motomini_dik::motoros::driver::motoman::STOP_ANSWER_S;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The emulator's `status` line: (in_motion, joint positions).
/// The emulator's `status` line, the fields this test reads.
struct EmulatorStatus {
    in_motion: bool,
    q: Vec<f64>,
    /// How often the queue was emptied, and where the last emptying brings the arm to rest (rad).
    stops: u64,
    stop_rest: Vec<f64>,
}

fn joints_field(line: &str, key: &str) -> Option<Vec<f64>> {
    let text = line.split(&format!(" {key}=[")).nth(1)?.split(']').next()?;
    text.split(',').map(|x| x.parse().ok()).collect()
}

fn status(port: u16) -> Option<EmulatorStatus> {
    let mut s = TcpStream::connect(("127.0.0.1", port)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(1))).ok()?;
    s.write_all(b"status\n").ok()?;
    let mut line = String::new();
    BufReader::new(s).read_line(&mut line).ok()?;
    let stops = line.split(" stops=").nth(1)?.split(' ').next()?.parse().ok()?;
    Some(EmulatorStatus {
        in_motion: line.contains("in_motion=yes"),
        q: joints_field(&line, "q")?,
        stops,
        stop_rest: joints_field(&line, "stop_rest")?,
    })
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

/// What a run leaves to end, whether it passes or panics: the launch's processes (by PID: roslaunch
/// starts each node in a session of its own), the launch while it lives (its nodes found at the
/// end), and the children this test started. A node left running would connect to the next
/// test's emulator on the same ports.
struct Cleanup(Vec<u32>, Vec<Child>, Option<u32>);

impl Drop for Cleanup {
    fn drop(&mut self) {
        if let Some(launch) = self.2 {
            self.0.extend(children_of(launch));
            unsafe { libc::kill(launch as i32, libc::SIGKILL) };
        }
        for &p in &self.0 {
            unsafe { libc::kill(p as i32, libc::SIGTERM) };
        }
        // Then SIGKILL what has not ended 3 s later (signal 0: is it still there).
        let t0 = Instant::now();
        while self.0.iter().any(|&p| unsafe { libc::kill(p as i32, 0) } == 0) && t0.elapsed() < Duration::from_secs(3) {
            std::thread::sleep(Duration::from_millis(50));
        }
        for &p in &self.0 {
            unsafe { libc::kill(p as i32, libc::SIGKILL) };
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
fn kill_9_of_the_launch_stops_the_arm_within_the_stop_bound() {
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
    let mut cleanup = Cleanup(Vec::new(), Vec::new(), None);
    cleanup.1.push(start_emulator(&tmp));
    let log_path: PathBuf = tmp.join("launch.log");
    let mut launch = start_launch(mode, &tmp, &log_path);
    let launch_pid = launch.id();
    cleanup.2 = Some(launch_pid);
    wait_for_motion(&log_path);
    std::thread::sleep(Duration::from_millis(1500));
    let before = status(50243).unwrap();
    assert!(before.in_motion, "the arm is not in motion before the kill");
    // The launch's processes (nodes, master): ended by PID at the end, whatever happens.
    cleanup.0 = children_of(launch_pid);
    let killed_at = Instant::now();
    unsafe { libc::kill(launch_pid as i32, libc::SIGKILL) };
    let _ = launch.wait();
    cleanup.2 = None;
    let stopped = wait_for_stop(before.stops, killed_at);
    let at_rest_after = wait_at_rest(before.q.clone(), killed_at);
    let after = status(50243).unwrap();
    let off_rest = moved(&after.q, &after.stop_rest);
    println!(
        "{mode}: queue emptied {stopped:?} and the arm at rest {at_rest_after:?} after kill -9 of roslaunch \
         ({:.4} rad moved since, {off_rest:.1e} rad from where the stop brings it to rest)",
        moved(&after.q, &before.q)
    );
    // The node's own account: the launch watch, then the Ctrl-C path's exit.
    let text = node_account(&log_path);
    assert!(
        text.contains("the launch died: parent process") && text.contains("stopping the arm"),
        "the node did not say why; launch log:\n{text}"
    );
    assert!(text.contains("exiting with status"), "the node did not exit; launch log:\n{text}");
    // The model's bound on the reaction: the control loop notices its parent's death at its next
    // period, and the driver answers stop_motion within `stop_answer_s` whatever its link does.
    let bound = Duration::from_secs_f64(DEFAULT_PERIOD_S + STOP_ANSWER_S);
    assert!(stopped < bound, "the queue was emptied {stopped:?} after the kill (bound {bound:?})");
    assert!(
        off_rest < 1e-6,
        "the arm is {off_rest:.2e} rad from where the stop brings it to rest: queued motion played"
    );
}

/// scripts/motoros_sim on its default ports, logging into `tmp`, once its control port answers.
fn start_emulator(tmp: &Path) -> Child {
    let sim_log = std::fs::File::create(tmp.join("sim.log")).unwrap();
    let sim = Command::new(env!("CARGO_BIN_EXE_motoros_sim-bin"))
        .stdout(sim_log.try_clone().unwrap())
        .stderr(sim_log)
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while status(50243).is_none() {
        assert!(t0.elapsed() < Duration::from_secs(10), "the emulator did not start");
        std::thread::sleep(Duration::from_millis(50));
    }
    sim
}

/// roslaunch of motomini_real.launch against the emulator, on a private master, in its own
/// process group, its output into `log_path`.
fn start_launch(mode: &str, tmp: &Path, log_path: &Path) -> Child {
    let port = free_port();
    let log = std::fs::File::create(log_path).unwrap();
    let mut launch = Command::new("roslaunch");
    launch
        .env("ROS_PACKAGE_PATH", root())
        .env("ROS_HOME", tmp.join("ros"))
        .env("PATH", format!("/usr/bin:/bin:{}", std::env::var("PATH").unwrap_or_default()))
        .args(["-p", &port.to_string(), "motomini_dik", "motomini_real.launch", "robot_ip:=127.0.0.1"])
        .arg(format!("mode:={mode}"))
        .env("ROS_MASTER_URI", format!("http://127.0.0.1:{port}"))
        .stdout(log.try_clone().unwrap())
        .stderr(log)
        .process_group(0);
    launch.spawn().expect("roslaunch (ROS installed?)")
}

/// Waits until the emulated arm has moved 0.01 rad from where it stood.
fn wait_for_motion(log_path: &Path) {
    let q_start = status(50243).unwrap().q;
    let t0 = Instant::now();
    loop {
        let q = status(50243).unwrap().q;
        if moved(&q, &q_start) > 0.01 {
            return;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(90),
            "the arm did not move; launch log:\n{}",
            std::fs::read_to_string(log_path).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// How long after `killed_at` the emulator's queue was emptied more often than `stops` (the
/// node's stop_motion reached the controller).
fn wait_for_stop(stops: u64, killed_at: Instant) -> Duration {
    loop {
        let st = status(50243).expect("the emulator answers");
        if st.stops > stops {
            return killed_at.elapsed();
        }
        assert!(killed_at.elapsed() < Duration::from_secs(10), "no stop reached the emulator 10 s after the kill");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// How long after `killed_at` the arm was at rest: not in motion and the joints still for 100 ms.
fn wait_at_rest(mut last: Vec<f64>, killed_at: Instant) -> Duration {
    let mut still_since: Option<Instant> = None;
    loop {
        let st = status(50243).expect("the emulator answers");
        let now = Instant::now();
        if !st.in_motion && moved(&st.q, &last) < 1e-6 {
            let since = *still_since.get_or_insert(now);
            if now - since >= Duration::from_millis(100) {
                return since - killed_at;
            }
        } else {
            still_since = None;
        }
        last = st.q;
        assert!(killed_at.elapsed() < Duration::from_secs(10), "the arm still moves 10 s after the kill");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The launch log once the node has said it exits (or after 20 s).
fn node_account(log_path: &Path) -> String {
    let t0 = Instant::now();
    loop {
        let text = std::fs::read_to_string(log_path).unwrap_or_default();
        if text.contains("exiting with status") || t0.elapsed() > Duration::from_secs(20) {
            return text;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}
