//! The node stops the arm when its launch dies: the parent (roslaunch) killed, even with
//! SIGKILL, or the ROS master gone. Either takes the Ctrl-C path (the node's shutdown flag: the
//! loop stops the arm, then the node exits).
//!
//! Two signals, both cheap: the kernel's parent-death signal ([`request_parent_death_signal`]:
//! `prctl(PR_SET_PDEATHSIG, SIGTERM)`, SIGTERM the moment the parent dies), and a watch the node
//! polls ([`LaunchWatch::observe`]): the parent pid changed (re-parented to init or a subreaper:
//! covers a parent that died before the prctl), or the master unreachable on
//! [`MASTER_MISSES`] polls in a row.

use std::fmt;

/// Master polls in a row that must fail before the master counts as lost.
pub const MASTER_MISSES: usize = 3;

/// Why the launch counts as dead.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LaunchLost {
    /// The parent process is gone: the node was re-parented (`was` -> `now`).
    ParentDied { was: u32, now: u32 },
    /// The ROS master did not answer `misses` polls in a row.
    MasterLost { misses: usize },
}

impl fmt::Display for LaunchLost {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LaunchLost::ParentDied { was, now } => {
                write!(f, "the launch died: parent process {was} is gone (re-parented to {now})")
            }
            LaunchLost::MasterLost { misses } => {
                write!(f, "the launch died: the ROS master did not answer {misses} polls in a row")
            }
        }
    }
}

/// The watch's state: the parent at start and the master's recent misses.
#[derive(Clone, Debug)]
pub struct LaunchWatch {
    parent_pid: u32,
    misses: usize,
}

impl LaunchWatch {
    /// Watching the parent `parent_pid` (the node's `getppid()` at start).
    pub fn new(parent_pid: u32) -> LaunchWatch {
        LaunchWatch { parent_pid, misses: 0 }
    }

    /// One poll: the parent pid now, and whether the master answered (None: not polled this
    /// time). Some when the launch counts as dead.
    pub fn observe(&mut self, parent_pid_now: u32, master_answered: Option<bool>) -> Option<LaunchLost> {
        if parent_pid_now != self.parent_pid {
            return Some(LaunchLost::ParentDied { was: self.parent_pid, now: parent_pid_now });
        }
        match master_answered {
            Some(true) => self.misses = 0,
            Some(false) => {
                self.misses += 1;
                if self.misses >= MASTER_MISSES {
                    return Some(LaunchLost::MasterLost { misses: self.misses });
                }
            }
            None => {}
        }
        None
    }
}

/// The parent's pid now (`getppid`).
pub fn parent_pid() -> u32 {
    // SAFETY: getppid has no preconditions and cannot fail.
    unsafe { libc::getppid() as u32 }
}

/// `prctl(PR_SET_PDEATHSIG)` failed: the OS error.
#[derive(Debug, thiserror::Error)]
#[error("prctl(PR_SET_PDEATHSIG): {0}")]
pub struct ParentDeathSignalError(#[source] pub std::io::Error);

/// Asks the kernel for SIGTERM when the parent dies (Linux `PR_SET_PDEATHSIG`); the error says
/// why it could not (the watch still sees a re-parenting).
pub fn request_parent_death_signal() -> Result<(), ParentDeathSignalError> {
    // SAFETY: prctl(PR_SET_PDEATHSIG, sig) only sets this process's parent-death signal.
    let r = unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong, 0, 0, 0) };
    if r == 0 {
        Ok(())
    } else {
        Err(ParentDeathSignalError(std::io::Error::last_os_error()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_parent_is_a_dead_launch() {
        let mut w = LaunchWatch::new(1234);
        assert_eq!(w.observe(1234, Some(true)), None);
        assert_eq!(w.observe(1, None), Some(LaunchLost::ParentDied { was: 1234, now: 1 }));
        assert!(LaunchLost::ParentDied { was: 1234, now: 1 }.to_string().contains("parent process 1234 is gone"));
    }

    #[test]
    fn the_master_is_lost_after_misses_in_a_row_only() {
        let mut w = LaunchWatch::new(7);
        for _ in 0..MASTER_MISSES - 1 {
            assert_eq!(w.observe(7, Some(false)), None);
        }
        assert_eq!(w.observe(7, Some(true)), None, "an answer resets the count");
        assert_eq!(w.observe(7, None), None, "no poll is no miss");
        for _ in 0..MASTER_MISSES - 1 {
            assert_eq!(w.observe(7, Some(false)), None);
        }
        assert_eq!(w.observe(7, Some(false)), Some(LaunchLost::MasterLost { misses: MASTER_MISSES }));
    }

    #[test]
    fn the_parent_death_signal_can_be_requested_and_the_parent_read() {
        request_parent_death_signal().unwrap();
        let ppid = parent_pid();
        assert!(ppid > 0);
        assert_eq!(LaunchWatch::new(ppid).observe(parent_pid(), None), None);
    }
}
