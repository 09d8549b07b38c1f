//! The benchmarks' timing: the thread's CPU time and the batch statistics. The thread's CPU time: this 2-core machine is shared, and other work preempts a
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

/// The `p` quantile (0..=1) of `sorted` (NaN when empty).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// (median, p99) in µs of `f`'s thread CPU time, from `batches` batches of `per_batch` calls
/// (each batch's mean).
pub fn time_us(batches: usize, per_batch: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut means = Vec::with_capacity(batches);
    for _ in 0..batches {
        let t0 = thread_cpu_time_ns();
        for _ in 0..per_batch {
            f();
        }
        means.push((thread_cpu_time_ns() - t0) as f64 / 1e3 / per_batch as f64);
    }
    means.sort_by(f64::total_cmp);
    (percentile(&means, 0.5), percentile(&means, 0.99))
}
