//! Real-time scheduling for the control thread, where the system permits it: SCHED_FIFO at a
//! given priority (else a raised nice value for the thread), and the process's memory locked
//! (`mlockall`), so a loaded machine neither preempts the loop for ordinary work nor pages its
//! memory out. What could not be had is reported for a clear warning, never an error: the loop
//! runs either way.

use std::fmt;

/// Nice value asked for when SCHED_FIFO is not permitted.
pub const FALLBACK_NICE: i32 = -10;

/// The scheduling the control thread obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheduling {
    /// SCHED_FIFO at `priority`.
    Fifo { priority: i32 },
    /// SCHED_FIFO at `priority` refused (OS error `fifo_errno`); nice `nice` obtained instead.
    Nice { nice: i32, priority: i32, fifo_errno: i32 },
}

impl fmt::Display for Scheduling {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Scheduling::Fifo { priority } => write!(f, "SCHED_FIFO priority {priority}"),
            Scheduling::Nice { nice, priority, fifo_errno } => {
                write!(f, "nice {nice} (SCHED_FIFO {priority}: {})", os_error(fifo_errno))
            }
        }
    }
}

/// Why the control thread runs at normal priority.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SchedulingError {
    #[error("~realtime_priority 0: not asked")]
    NotAsked,
    /// SCHED_FIFO at `priority` and nice `nice` both refused (their OS errors).
    #[error("SCHED_FIFO {priority}: {}; nice {nice}: {}", os_error(*.fifo_errno), os_error(*.nice_errno))]
    Refused { priority: i32, fifo_errno: i32, nice: i32, nice_errno: i32 },
}

/// The memory lock obtained (`mlockall`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MemoryLock {
    /// Current and future pages (the memory-lock limit is unlimited).
    CurrentAndFuture,
    /// The current pages only: a limited lock on future pages would make later allocations fail.
    Current,
}

impl fmt::Display for MemoryLock {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MemoryLock::CurrentAndFuture => "current and future pages",
            MemoryLock::Current => "current pages; the memory-lock limit is not unlimited",
        })
    }
}

/// Why the memory is not locked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MemoryLockError {
    #[error("not asked")]
    NotAsked,
    /// `mlockall` for `lock` refused (its OS error).
    #[error("mlockall ({lock}): {}", os_error(*.errno))]
    Refused { lock: MemoryLock, errno: i32 },
}

/// What [`request`] obtained.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Realtime {
    /// The scheduling obtained, or why none.
    pub scheduling: Result<Scheduling, SchedulingError>,
    /// The memory lock obtained, or why none.
    pub memory: Result<MemoryLock, MemoryLockError>,
}

impl Realtime {
    /// True when SCHED_FIFO and the memory lock were both obtained.
    pub fn is_full(&self) -> bool {
        matches!(self.scheduling, Ok(Scheduling::Fifo { .. })) && self.memory.is_ok()
    }
}

impl fmt::Display for Realtime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.scheduling {
            Ok(s) => write!(f, "control thread: {s}")?,
            Err(e) => write!(f, "control thread: normal priority ({e})")?,
        }
        match &self.memory {
            Ok(m) => write!(f, "; memory locked ({m})"),
            Err(e) => write!(f, "; memory not locked ({e})"),
        }
    }
}

/// The OS's text of error number `errno`.
fn os_error(errno: i32) -> std::io::Error {
    std::io::Error::from_raw_os_error(errno)
}

/// The calling thread's last OS error number.
fn last_errno() -> i32 {
    std::io::Error::last_os_error().raw_os_error().unwrap_or(0)
}

/// Asks for SCHED_FIFO at `priority` (1..=99) for the calling thread, else nice
/// [`FALLBACK_NICE`] for it; and locks the process's memory (current and future pages when the
/// memory-lock limit is unlimited, else the current ones only: a limited lock on future pages
/// would make later allocations fail). `priority` 0 asks for nothing.
pub fn request(priority: i32) -> Realtime {
    if priority == 0 {
        return Realtime { scheduling: Err(SchedulingError::NotAsked), memory: Err(MemoryLockError::NotAsked) };
    }
    let scheduling = {
        let param = libc::sched_param { sched_priority: priority.clamp(1, 99) };
        let priority = param.sched_priority;
        // SAFETY: sets the calling thread's policy with a valid sched_param.
        let r = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
        if r == 0 {
            Ok(Scheduling::Fifo { priority })
        } else {
            // SAFETY: gettid has no preconditions; setpriority on this thread's id only.
            let tid = unsafe { libc::syscall(libc::SYS_gettid) } as libc::id_t;
            if unsafe { libc::setpriority(libc::PRIO_PROCESS, tid, FALLBACK_NICE) } == 0 {
                Ok(Scheduling::Nice { nice: FALLBACK_NICE, priority, fifo_errno: r })
            } else {
                Err(SchedulingError::Refused { priority, fifo_errno: r, nice: FALLBACK_NICE, nice_errno: last_errno() })
            }
        }
    };
    let memory = {
        let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
        // SAFETY: getrlimit writes into the given struct.
        let unlimited =
            unsafe { libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut limit) } == 0 && limit.rlim_cur == libc::RLIM_INFINITY;
        let (flags, lock) = if unlimited {
            (libc::MCL_CURRENT | libc::MCL_FUTURE, MemoryLock::CurrentAndFuture)
        } else {
            (libc::MCL_CURRENT, MemoryLock::Current)
        };
        // SAFETY: mlockall only changes this process's paging.
        if unsafe { libc::mlockall(flags) } == 0 {
            Ok(lock)
        } else {
            Err(MemoryLockError::Refused { lock, errno: last_errno() })
        }
    };
    Realtime { scheduling, memory }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_reports_what_it_got_and_zero_asks_nothing() {
        let none = request(0);
        assert_eq!(none.scheduling, Err(SchedulingError::NotAsked));
        assert!(!none.is_full());
        assert_eq!(
            none.to_string(),
            "control thread: normal priority (~realtime_priority 0: not asked); memory not locked (not asked)"
        );
        // In a thread of its own: the test harness's threads keep their scheduling.
        let got = std::thread::spawn(|| request(10)).join().unwrap();
        println!("{got}");
        let text = got.to_string();
        assert!(text.starts_with("control thread: "), "{text}");
        match &got.scheduling {
            Ok(s @ Scheduling::Fifo { priority }) => {
                assert_eq!(*priority, 10);
                assert_eq!(s.to_string(), "SCHED_FIFO priority 10");
            }
            Ok(s @ Scheduling::Nice { nice, priority, .. }) => {
                assert_eq!((*nice, *priority), (-10, 10));
                assert!(s.to_string().starts_with("nice -10 (SCHED_FIFO 10: "), "{s}");
            }
            Err(e) => {
                assert!(matches!(e, SchedulingError::Refused { priority: 10, nice: -10, .. }), "{e:?}");
                let e = e.to_string();
                assert!(e.contains("SCHED_FIFO 10") && e.contains("nice -10"), "{e}");
            }
        }
    }

    #[test]
    fn refusals_name_the_call_and_the_os_error() {
        let eperm = std::io::Error::from_raw_os_error(libc::EPERM).to_string();
        let e = SchedulingError::Refused { priority: 50, fifo_errno: libc::EPERM, nice: -10, nice_errno: libc::EACCES };
        let eacces = std::io::Error::from_raw_os_error(libc::EACCES).to_string();
        assert_eq!(e.to_string(), format!("SCHED_FIFO 50: {eperm}; nice -10: {eacces}"));
        let m = MemoryLockError::Refused { lock: MemoryLock::Current, errno: libc::ENOMEM };
        assert!(m.to_string().starts_with("mlockall (current pages; the memory-lock limit is not unlimited): "), "{m}");
        let rt = Realtime {
            scheduling: Ok(Scheduling::Nice { nice: -10, priority: 50, fifo_errno: libc::EPERM }),
            memory: Ok(MemoryLock::CurrentAndFuture),
        };
        assert!(!rt.is_full());
        assert_eq!(
            rt.to_string(),
            format!("control thread: nice -10 (SCHED_FIFO 50: {eperm}); memory locked (current and future pages)")
        );
    }
}
