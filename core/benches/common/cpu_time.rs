//! The benchmark thread's CPU time: this 2-core machine is shared, and other work preempts a
//! benchmark, so the benchmarks time with `CLOCK_THREAD_CPUTIME_ID`, not the wall clock.
#![allow(dead_code)]

/// CPU time of the calling thread (ns).
pub fn thread_cpu_time_ns() -> u64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}
