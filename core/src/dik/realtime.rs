//! Real-time scheduling for the control thread, where the system permits it: SCHED_FIFO at a
//! given priority (else a raised nice value for the thread), and the process's memory locked
//! (`mlockall`), so a loaded machine neither preempts the loop for ordinary work nor pages its
//! memory out. What could not be had is reported for a clear warning, never an error: the loop
//! runs either way.

use std::fmt;

/// Nice value asked for when SCHED_FIFO is not permitted.
pub const FALLBACK_NICE: i32 = -10;

/// What [`request`] obtained.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Realtime {
    /// The scheduling obtained ("SCHED_FIFO priority 50", "nice -10"), or why none.
    pub scheduling: Result<String, String>,
    /// The memory lock obtained ("current and future pages", "current pages"), or why none.
    pub memory: Result<String, String>,
}

impl Realtime {
    /// True when SCHED_FIFO and the memory lock were both obtained.
    pub fn is_full(&self) -> bool {
        matches!(&self.scheduling, Ok(s) if s.starts_with("SCHED_FIFO")) && self.memory.is_ok()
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

fn os_error(what: &str) -> String {
    format!("{what}: {}", std::io::Error::last_os_error())
}

/// Asks for SCHED_FIFO at `priority` (1..=99) for the calling thread, else nice
/// [`FALLBACK_NICE`] for it; and locks the process's memory (current and future pages when the
/// memory-lock limit is unlimited, else the current ones only: a limited lock on future pages
/// would make later allocations fail). `priority` 0 asks for nothing.
pub fn request(priority: i32) -> Realtime {
    if priority == 0 {
        return Realtime { scheduling: Err("~realtime_priority 0: not asked".into()), memory: Err("not asked".into()) };
    }
    let scheduling = {
        let param = libc::sched_param { sched_priority: priority.clamp(1, 99) };
        // SAFETY: sets the calling thread's policy with a valid sched_param.
        let r = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
        if r == 0 {
            Ok(format!("SCHED_FIFO priority {}", param.sched_priority))
        } else {
            let fifo = format!("SCHED_FIFO {}: {}", param.sched_priority, std::io::Error::from_raw_os_error(r));
            // SAFETY: gettid has no preconditions; setpriority on this thread's id only.
            let tid = unsafe { libc::syscall(libc::SYS_gettid) } as libc::id_t;
            if unsafe { libc::setpriority(libc::PRIO_PROCESS, tid, FALLBACK_NICE) } == 0 {
                Ok(format!("nice {FALLBACK_NICE} ({fifo})"))
            } else {
                Err(format!("{fifo}; {}", os_error(&format!("nice {FALLBACK_NICE}"))))
            }
        }
    };
    let memory = {
        let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
        // SAFETY: getrlimit writes into the given struct.
        let unlimited =
            unsafe { libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut limit) } == 0 && limit.rlim_cur == libc::RLIM_INFINITY;
        let (flags, what) = if unlimited {
            (libc::MCL_CURRENT | libc::MCL_FUTURE, "current and future pages")
        } else {
            (libc::MCL_CURRENT, "current pages; the memory-lock limit is not unlimited")
        };
        // SAFETY: mlockall only changes this process's paging.
        if unsafe { libc::mlockall(flags) } == 0 {
            Ok(what.to_string())
        } else {
            Err(os_error(&format!("mlockall ({what})")))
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
        assert!(none.scheduling.is_err() && !none.is_full());
        // In a thread of its own: the test harness's threads keep their scheduling.
        let got = std::thread::spawn(|| request(10)).join().unwrap();
        println!("{got}");
        let text = got.to_string();
        assert!(text.starts_with("control thread: "), "{text}");
        match &got.scheduling {
            Ok(s) => assert!(s.starts_with("SCHED_FIFO priority 10") || s.starts_with("nice -10"), "{s}"),
            Err(e) => assert!(e.contains("SCHED_FIFO 10") && e.contains("nice -10"), "{e}"),
        }
    }
}
