//! The run's outcome for the launch (docs/tracking.md, "Exit status"). roslaunch returns 0
//! whatever its nodes did, and prints a node that ends by itself, even at the goal, as a red
//! "REQUIRED process ... has died!". `scripts/ros roslaunch ...` therefore names a file in
//! `MOTOMINI_DIK_OUTCOME_FILE`; the node writes its exit status there and, when it ends by
//! itself (goal, fault, refusal: not a signal), ends its launch with SIGINT (what Ctrl-C does),
//! then waits for roslaunch's own SIGINT so that roslaunch sees a shutdown, not a death. The
//! wrapper exits with the status in the file. Without the variable (rostest, a plain roslaunch)
//! nothing changes.

use std::time::{Duration, Instant};

/// The variable naming the outcome file (set by `scripts/ros` for `roslaunch`).
pub const OUTCOME_FILE_ENV: &str = "MOTOMINI_DIK_OUTCOME_FILE";

/// How long the node waits for roslaunch's SIGINT after sending its own (roslaunch escalates
/// to SIGTERM after 15 s; its shutdown starts within a few 0.1 s).
const WAIT_FOR_LAUNCH_S: f64 = 10.0;

/// True when process `pid` runs roslaunch (its command line names it).
fn is_roslaunch(pid: u32) -> bool {
    let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
    cmdline.split(|b| *b == 0).take(2).any(|a| a.ends_with(b"/roslaunch") || a == b"roslaunch")
}

/// Writes `code` for the wrapper (when it asked) and, when the node ended `by_itself`, ends the
/// launch that started it; returns once `signalled()` (roslaunch's SIGINT came) or after
/// [`WAIT_FOR_LAUNCH_S`].
pub fn report(code: i32, by_itself: bool, signalled: impl Fn() -> bool) {
    let Some(path) = std::env::var_os(OUTCOME_FILE_ENV).filter(|p| !p.is_empty()) else { return };
    let tmp = std::path::PathBuf::from(format!("{}.tmp", path.to_string_lossy()));
    if let Err(e) = std::fs::write(&tmp, format!("{code}\n")).and_then(|_| std::fs::rename(&tmp, &path)) {
        eprintln!("smooth_trajectory_generation: cannot write the outcome file {}: {e}", path.to_string_lossy());
        return;
    }
    let parent = std::os::unix::process::parent_id();
    if !by_itself || !is_roslaunch(parent) {
        return;
    }
    println!("smooth_trajectory_generation: ending the launch (status {code})");
    // SAFETY: kill(2) with a valid signal number has no memory effects.
    unsafe { libc::kill(parent as i32, libc::SIGINT) };
    let t0 = Instant::now();
    while !signalled() && t0.elapsed().as_secs_f64() < WAIT_FOR_LAUNCH_S {
        std::thread::sleep(Duration::from_millis(20));
    }
}
