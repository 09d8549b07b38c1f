//! What MotoROS makes of consecutive JOINT_TRAJ_PT_FULL points, axis by axis: the rules both the
//! PC-side driver (to refuse a point before it is sent) and the emulated controller (to fault as
//! the controller would) use, so that they cannot disagree.
//!
//! - The point's time becomes whole milliseconds, truncated (`Ros_MotionServer_ConvertToJointMotionData`,
//!   MotionServer.c ~2094: `time * 1000` to an int) — [`time_ms`].
//! - MotoROS checks only the point's own velocity against the axis' maximum speed
//!   (`Ros_MotionServer_AddTrajPointFull` ~1313, `Ros_MotionServer_InitTrajPointFull` ~1253:
//!   `abs(vel) > maxSpeed`, 3013), never the motion between points.
//! - The motion between point k-1 and point k is one cubic per axis through both points'
//!   positions and velocities over their time difference; accelerations are ignored
//!   (`Ros_MotionServer_JointTrajDataToIncQueue` ~1372-1480: `accCoef1`, `accCoef2` ~1423). It is
//!   sampled every interpolation period and each sample's difference to the last becomes an
//!   increment for `mpExRcsIncrementMove`; the controller refuses an increment above the axis'
//!   per-period maximum ([`max_increment_rad`]) and MotoROS then reports 5012
//!   (`Ros_MotionServer_IncMoveLoopStart` ~2004-2051, `bMpIncMoveError`). The maximum speed
//!   MotoROS checks velocities against is that same maximum increment per period
//!   (CtrlGroup.c ~149: `maxSpeed = maxIncrement * 1000 / interpolPeriod`). An increment is the cubic's mean
//!   speed over a period times the period, so it stays within the maximum whenever the cubic's
//!   peak speed ([`cubic_peak_speed_rad_s`]) is at most the maximum speed.
//!
//! Per axis and in `f64`/`f32` only, so the wire still depends on nothing else in the crate.

/// MotoROS' time of a point (ms): `time_s * 1000` in `f32`, truncated towards zero.
pub fn time_ms(time_s: f32) -> i32 {
    (time_s * 1000.0f32) as i32
}

/// The largest increment (rad) the controller takes for one axis in one interpolation period
/// of `period_s`: the axis' maximum speed `max_speed_rad_s` over the period. One more and
/// `mpExRcsIncrementMove` refuses it (5012).
pub fn max_increment_rad(max_speed_rad_s: f64, period_s: f64) -> f64 {
    max_speed_rad_s * period_s
}

/// The highest |speed| (rad/s) of the cubic from (`q0_rad`, `v0_rad_s`) to (`q1_rad`,
/// `v1_rad_s`) over `duration_s` (> 0), MotoROS' segment between two points: `v(t) = v0 + c1 t +
/// c2 t²/2` with `c1 = 6 Δq/T² - 2 (v1 + 2 v0)/T`, `c2 = -12 Δq/T³ + 6 (v0 + v1)/T²`; the larger
/// of the ends' and, when it lies inside the segment, the vertex's. NaN for a duration <= 0.
pub fn cubic_peak_speed_rad_s(q0_rad: f64, v0_rad_s: f64, q1_rad: f64, v1_rad_s: f64, duration_s: f64) -> f64 {
    if !(duration_s > 0.0) {
        return f64::NAN;
    }
    let (t, dq) = (duration_s, q1_rad - q0_rad);
    let c1 = 6.0 * dq / (t * t) - 2.0 * (v1_rad_s + 2.0 * v0_rad_s) / t;
    let c2 = -12.0 * dq / (t * t * t) + 6.0 * (v0_rad_s + v1_rad_s) / (t * t);
    let ends = v0_rad_s.abs().max(v1_rad_s.abs());
    if c2 == 0.0 {
        return ends;
    }
    let vertex_s = -c1 / c2;
    if vertex_s > 0.0 && vertex_s < t {
        ends.max((v0_rad_s + c1 * vertex_s + c2 * vertex_s * vertex_s / 2.0).abs())
    } else {
        ends
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_are_truncated_to_whole_milliseconds() {
        assert_eq!(time_ms(0.004), 4);
        assert_eq!(time_ms(0.0049), 4);
        assert_eq!(time_ms(1.2345), 1234);
    }

    #[test]
    fn the_peak_speed_is_the_cubics() {
        // Rest to rest over 1 rad in 1 s: the cubic's 1.5 times the mean, at mid-segment.
        assert!((cubic_peak_speed_rad_s(0.0, 0.0, 1.0, 0.0, 1.0) - 1.5).abs() < 1e-12);
        // Consistent velocities (a straight line): the velocity itself.
        assert!((cubic_peak_speed_rad_s(0.0, 2.0, 0.008, 2.0, 0.004) - 2.0).abs() < 1e-9);
        // Slow at both points, far apart: mid-segment at 1.5 times the mean (2.5 rad/s) less a
        // quarter of the two velocities, faster than either velocity and the mean.
        let peak = cubic_peak_speed_rad_s(0.0, 0.5, 0.01, 0.5, 0.004);
        assert!((peak - 3.5).abs() < 1e-9, "{peak}");
        // Samples of the cubic never step faster than the peak (what an increment is).
        let (q0, v0, q1, v1, t) = (0.1, -0.5, 0.13, 3.0, 0.024);
        let peak = cubic_peak_speed_rad_s(q0, v0, q1, v1, t);
        let c1 = 6.0 * (q1 - q0) / (t * t) - 2.0 * (v1 + 2.0 * v0) / t;
        let c2 = -12.0 * (q1 - q0) / (t * t * t) + 6.0 * (v0 + v1) / (t * t);
        let q = |s: f64| q0 + v0 * s + c1 * s * s / 2.0 + c2 * s * s * s / 6.0;
        assert!((q(t) - q1).abs() < 1e-12);
        for k in 0..240 {
            let (a, b) = (k as f64 * 1e-4, (k + 1) as f64 * 1e-4);
            assert!((q(b) - q(a)).abs() <= max_increment_rad(peak, 1e-4) * (1.0 + 1e-9));
        }
        assert!(cubic_peak_speed_rad_s(0.0, 0.0, 1.0, 0.0, 0.0).is_nan());
    }
}
