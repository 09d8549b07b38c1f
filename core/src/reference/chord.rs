//! How far the sampled reference would cut the path to chords ([`ChordDeviation`]), and the
//! re-timing that keeps the path's geometry ([`align_to_period`]).

use nalgebra::{UnitQuaternion, Vector3};

use super::{rotation_vector_of, slerp_shortest, Reference};
use crate::datafile::PathPoint;

/// How far the reference sampled every period would leave the data file's geometry: the
/// largest distance of a path point from the chord between the two samples around it (m),
/// and the largest angle between a path point's orientation and the slerp there (rad).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChordDeviation {
    pub max_m: f64,
    /// The path point (index) of `max_m`.
    pub point_m: usize,
    pub max_rad: f64,
    /// The path point (index) of `max_rad`.
    pub point_rad: usize,
}

/// Largest distance (m) a path point may lie off the sampled polyline before the reference is
/// re-timed so that every path point is a sample ([`Reference::from_path`]): a quarter of the
/// 1 mm the tool may deviate from the planned polyline (the paper paths: at most 0.10 mm).
pub const CHORD_TOLERANCE_M: f64 = 2.5e-4;
/// Largest angle (rad) a path point's orientation may lie off the sampled track (the same rule).
pub const CHORD_TOLERANCE_RAD: f64 = 1e-3;

/// The path with every move's `dt` rounded up to a whole number of periods, at least one: each
/// path point falls on a sample, so the samples are the path's own points and the motion between
/// two samples is on one move (the last line's `dt`, which times no move, is kept).
pub fn align_to_period(points: &[PathPoint], period_s: f64) -> Vec<PathPoint> {
    let n = points.len();
    points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let dt_s = if i + 1 < n { (p.dt_s / period_s - 1e-9).ceil().max(1.0) * period_s } else { p.dt_s };
            PathPoint { dt_s, ..p.clone() }
        })
        .collect()
}

/// Distance (m) of `p` from the segment `a`-`b`.
fn distance_to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 { ((p - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + ab * t)).norm()
}

impl Reference {
    /// How far from the path points the samples pass ([`ChordDeviation`]); `points` are the
    /// path this reference was sampled from.
    pub fn chord_deviation(&self, points: &[PathPoint]) -> ChordDeviation {
        let mut d = ChordDeviation::default();
        let last = self.samples.len() - 1;
        for (i, t) in self.path_times_s.iter().enumerate().take(points.len()) {
            let x = t / self.period_s;
            let k = (x.floor() as usize).min(last);
            if (x - x.round()).abs() < 1e-9 || k >= last {
                continue; // on a sample
            }
            let (a, b) = (&self.samples[k], &self.samples[k + 1]);
            let off = distance_to_segment(&points[i].position_m, &a.position_m, &b.position_m);
            if off > d.max_m {
                d.max_m = off;
                d.point_m = i;
            }
            if let (Some(oa), Some(ob), Some(rpy)) =
                (self.orientations.get(k), self.orientations.get(k + 1), points[i].rpy_rad)
            {
                let r = UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z);
                let at = slerp_shortest(&oa.rotation, &ob.rotation, x - k as f64);
                let angle = rotation_vector_of(&(r * at.inverse())).norm();
                if angle > d.max_rad {
                    d.max_rad = angle;
                    d.point_rad = i;
                }
            }
        }
        d
    }
}
