//! How MotoROS cuts a segment into increment-queue entries (`Ros_MotionServer_JointTrajDataToIncQueue`,
//! MotionServer.c ~1372-1510), in whole milliseconds as MotoROS keeps time (`JointMotionData.time`,
//! `(int)(time * 1000)`, ~2094), and how many of them are still queued part way through.
//!
//! A segment of `d` ms starts its first entry `timeLeftover_ms` after its start (the interpolation
//! period `P` when there is no leftover, ~1434-1440), then one every `P` while the calculation time is
//! before the segment's end (~1442-1474); the entry that reaches or passes the end is the end point itself
//! (~1475-1485): a partial entry unless the end falls on the tick. What it passes the end by is the
//! next segment's leftover, so the next segment's entries stay on the tick grid; a full entry taken
//! with a leftover resets it to 0 (~1468-1473); a sequence 0 sets it to 0 (~1210). A 25 ms segment at 4 ms is 6 full entries and one
//! partial one: 7 entries, so the 200-entry queue (`Q_SIZE`, CtrlGroup.h ~36) holds 28.6 points,
//! 0.714 s of motion, not 0.8 s. `Ros_MotionServer_IncMoveLoopStart` (~1758-1815) plays a partial
//! entry in the same tick as the next entry when that one is still within one period of the last
//! tick's time, so the arm keeps the segment's time; a partial entry with nothing after it in the
//! queue takes a tick of its own.

/// The entries of one segment, times relative to its start (ms).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SegmentIncrements {
    /// Time of the first entry after the segment's start (ms): the leftover, or one period.
    pub first_ms: i32,
    /// Entries before the end point, one period apart from `first_ms` on.
    pub full: u32,
    /// The segment's length (ms): the last entry's time (the end point).
    pub duration_ms: i32,
    /// The leftover the next segment starts with (ms).
    pub leftover_after_ms: i32,
}

impl SegmentIncrements {
    /// The entries of a segment of `duration_ms` (> 0) started with `leftover_ms` (0..period)
    /// of leftover, at an interpolation period of `period_ms` (> 0).
    pub fn of(duration_ms: i32, leftover_ms: i32, period_ms: i32) -> SegmentIncrements {
        let period_ms = period_ms.max(1);
        let duration_ms = duration_ms.max(1);
        let first_ms = if leftover_ms > 0 { leftover_ms } else { period_ms };
        if first_ms >= duration_ms {
            // No full entry: the end point alone; the leftover is what it passes the end by, or
            // unchanged when the end falls on it (~1480-1484: only `calc > end` sets it).
            let leftover_after_ms = if first_ms > duration_ms { first_ms - duration_ms } else { leftover_ms };
            return SegmentIncrements { first_ms, full: 0, duration_ms, leftover_after_ms };
        }
        let full = (duration_ms - 1 - first_ms) / period_ms + 1;
        let passed_ms = first_ms + full * period_ms - duration_ms;
        SegmentIncrements { first_ms, full: full as u32, duration_ms, leftover_after_ms: passed_ms }
    }

    /// Entries in all: the full ones and the end point.
    pub fn count(&self) -> usize {
        self.full as usize + 1
    }

    /// Entries whose time is after `elapsed_ms` into the segment (those not yet played).
    pub fn left_after(&self, elapsed_ms: f64, period_ms: i32) -> usize {
        const EPS_MS: f64 = 1e-6;
        if elapsed_ms + EPS_MS >= f64::from(self.duration_ms) {
            return 0;
        }
        let played_full = if elapsed_ms + EPS_MS < f64::from(self.first_ms) {
            0
        } else {
            ((elapsed_ms + EPS_MS - f64::from(self.first_ms)) / f64::from(period_ms.max(1))).floor() as usize + 1
        };
        (self.full as usize).saturating_sub(played_full) + 1
    }

    /// Time (ms from the segment's start) of its `k`-th entry, k = 1..=count.
    pub fn entry_ms(&self, k: usize, period_ms: i32) -> i32 {
        if k > self.full as usize {
            self.duration_ms
        } else {
            self.first_ms + (k as i32 - 1) * period_ms
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Entry counts of `n` equal segments of `d` ms from a sequence 0 (leftover 0), 4 ms period:
    /// each segment's count, by the source's loop (~1436-1485) worked by hand.
    fn counts(d: i32, n: usize) -> Vec<usize> {
        let mut leftover = 0;
        (0..n)
            .map(|_| {
                let s = SegmentIncrements::of(d, leftover, 4);
                leftover = s.leftover_after_ms;
                s.count()
            })
            .collect()
    }

    #[test]
    fn a_25_ms_segment_is_7_entries_and_200_entries_hold_0_714_s() {
        // 0-25: 4, 8, .., 24 full, 25 partial (passes by 3); 25-50: 28 .. 48, 50 (passes by 2);
        // 50-75: 52 .. 72, 75 (by 1); 75-100: 76 .. 96, 100 on the tick. Always 6 + 1.
        assert_eq!(counts(25, 8), vec![7; 8]);
        let s = SegmentIncrements::of(25, 0, 4);
        assert_eq!((s.first_ms, s.full, s.leftover_after_ms), (4, 6, 3));
        let s = SegmentIncrements::of(25, 3, 4);
        assert_eq!((s.first_ms, s.full, s.leftover_after_ms), (3, 6, 2));
        // The queue's 200 entries at 7 a point: 28 points and 4 entries, 0.714 s of motion.
        let points = 200.0f64 / 7.0;
        assert!((points * 0.025 - 0.714).abs() < 0.001);
    }

    #[test]
    fn a_4_ms_segment_is_1_entry_on_the_grid_and_2_off_it() {
        assert_eq!(counts(4, 5), vec![1; 5]);
        // After a partial entry (leftover 3): 3 full, 7 the end point, passing by 3 again.
        let s = SegmentIncrements::of(4, 3, 4);
        assert_eq!((s.count(), s.first_ms, s.leftover_after_ms), (2, 3, 3));
    }

    #[test]
    fn a_10_ms_segment_is_3_entries() {
        // 0-10: 4, 8, 10 (by 2); 10-20: 12, 16, 20 (on the tick); 20-30 as the first.
        assert_eq!(counts(10, 6), vec![3; 6]);
        assert_eq!(SegmentIncrements::of(10, 0, 4).leftover_after_ms, 2);
        assert_eq!(SegmentIncrements::of(10, 2, 4).leftover_after_ms, 0);
    }

    #[test]
    fn a_1e_4_s_segment_is_no_entry_or_one_whole_millisecond() {
        // (int)(t * 1000) of float times: 1e-4 s apart, most points fall in the same ms (no
        // motion, no entry: the caller drops them), one in ten crosses into the next ms: 1 ms,
        // 1 entry, the end point, which passes the end by 3 ms.
        let ms = |t: f64| (t as f32 * 1000.0f32) as i32;
        let crossings =
            (1..=100).filter(|k| ms(0.1 + 1e-4 * f64::from(*k)) > ms(0.1 + 1e-4 * f64::from(k - 1))).count();
        assert!((9..=11).contains(&crossings), "{crossings} of 100 cross a ms");
        let s = SegmentIncrements::of(1, 0, 4);
        assert_eq!((s.count(), s.first_ms, s.leftover_after_ms), (1, 4, 3));
        // With a leftover of 3, two 1 ms segments: 1 entry each, the leftover 2 then 1.
        let s = SegmentIncrements::of(1, 3, 4);
        assert_eq!((s.count(), s.leftover_after_ms), (1, 2));
        // The end on the leftover (3 ms segment, leftover 3): the leftover stays (~1480-1484).
        assert_eq!(SegmentIncrements::of(3, 3, 4).leftover_after_ms, 3);
    }

    #[test]
    fn entries_left_part_way_through() {
        let s = SegmentIncrements::of(25, 0, 4);
        assert_eq!(s.left_after(0.0, 4), 7);
        assert_eq!(s.left_after(3.9, 4), 7);
        assert_eq!(s.left_after(4.0, 4), 6);
        assert_eq!(s.left_after(24.0, 4), 1, "the partial entry");
        assert_eq!(s.left_after(25.0, 4), 0);
        assert_eq!((s.entry_ms(1, 4), s.entry_ms(6, 4), s.entry_ms(7, 4)), (4, 24, 25));
    }
}
