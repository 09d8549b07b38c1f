//! Path Planning Input (paper Fig. 1, section IV): the data file's `(p_e, Δt)` path becomes a
//! timed end-effector reference `(p_e, v_e)` sampled every control period; with the data file's
//! roll/pitch/yaw columns, a timed orientation `(R_d, ω_d)` as well (the orientation track).
//!
//! The velocity of segment i is the paper's one-sided average velocity
//! `v_i = (p_{i+1} - p_i) / Δt_i` (section IV, before eq. 14). The path is then split into
//! samples `period_s` apart (25 ms by default, the MotoROS state period): the sample at
//! `t_k = k period_s` lies on segment i (the one with `T_i <= t_k < T_i + Δt_i`,
//! `T_i = Σ_{j<i} Δt_j`) at `p_i + v_i (t_k - T_i)` with velocity `v_i`. The last sample is the
//! goal `p_{n-1}` with zero velocity, at the first `t_k >= T` (`T = Σ Δt_i`, the planned time).
//!
//! **Orientation track.** When every path point has roll, pitch, yaw (fixed axes, rad: `R_i =
//! Rz(yaw) Ry(pitch) Rx(roll)`, nalgebra's `from_euler_angles`), the orientation follows the
//! same rule on SO(3): the one-sided angular velocity of segment i is
//! `ω_i = log(R_{i+1} R_i^T) / Δt_i` (rad/s, base frame; `log` the rotation vector of the
//! shortest rotation, angle in [0, π]), and the sample at `t_k` on segment i has
//! `R_d(t_k) = exp([ω_i (t_k - T_i)]x) R_i` with angular velocity `ω_i`: the slerp from R_i to
//! R_{i+1} by the fraction `(t_k - T_i) / Δt_i` the position moves by. The goal sample is
//! `R_{n-1}` with `ω = 0`. `[v_d; ω_d]` is the feed-forward twist of the law
//! ([`crate::dik::law::task::task_velocity`], eq. 23 with feedforward) and `R_d` the desired
//! orientation of its task error (eq. 22, [`crate::dik::law::task::task_error`]). Either every point
//! has an orientation or none has ([`ReferenceError::MixedOrientation`]; a data file cannot mix
//! them: [`crate::datafile`] refuses lines of different widths, naming the line). Without rpy
//! there is no track, and the tracker holds one orientation (`~orientation`).
//!
//! The data file's `dt` on line i is the time of the move from point i to point i+1, so the
//! last line's `dt` does not time any move and is not used.
//!
//! Every sample knows where it comes from in the data file ([`Reference::source_of`]): the
//! move from path point i to point i+1 it lies on, and the file lines of both (1-based, set
//! with [`Reference::with_source_lines`]; without them, line = point index + 1), so an error
//! found on a sample (the feasibility pass, [`crate::arm::feasibility`]) names the line.
//!
//! [`Reference::sample_at`] gives `(p_d, v_d)` and, with a track, `(R_d, ω_d)` at any time
//! (between samples: position linear, orientation slerped, velocities of the earlier sample),
//! which the tracking loop uses for its lookahead on the reference (latency compensation).
//! It does not allocate.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use thiserror::Error;

use crate::datafile::PathPoint;

mod chord;
mod segments;

pub use chord::{align_to_period, ChordDeviation, CHORD_TOLERANCE_M, CHORD_TOLERANCE_RAD};
pub use segments::{
    path_rotations, rotation_vector_of, segment_angular_velocities, segment_velocities, slerp_shortest,
};

/// One sample of the timed reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSample {
    /// t_k from the start of the path (s).
    pub time_s: f64,
    /// Desired end-effector position p_d(t_k) (m).
    pub position_m: Vector3<f64>,
    /// Desired linear velocity v_d(t_k) (m/s).
    pub velocity_m_s: Vector3<f64>,
}

/// The desired orientation of one sample of a reference with an orientation track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientationSample {
    /// Desired tool orientation R_d(t_k), base frame.
    pub rotation: UnitQuaternion<f64>,
    /// Desired angular velocity ω_d(t_k) (rad/s, base frame): ω_i of the segment that holds
    /// t_k, zero at the goal.
    pub angular_velocity_rad_s: Vector3<f64>,
}

/// What the reference asks for at one time ([`Reference::sample_at`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired {
    /// p_d(t) (m).
    pub position_m: Vector3<f64>,
    /// v_d(t) (m/s).
    pub velocity_m_s: Vector3<f64>,
    /// R_d(t), ω_d(t) of the orientation track; None without one (the caller holds its R_d).
    pub orientation: Option<OrientationSample>,
}

impl Desired {
    /// R_d(t) as a matrix: the track's, or `held` when the reference has no track.
    #[inline]
    pub fn rotation_or(&self, held: &Matrix3<f64>) -> Matrix3<f64> {
        match &self.orientation {
            Some(o) => *o.rotation.to_rotation_matrix().matrix(),
            None => *held,
        }
    }

    /// ω_d(t) (rad/s): the track's, or zero (a held orientation does not turn).
    #[inline]
    pub fn angular_velocity_rad_s(&self) -> Vector3<f64> {
        self.orientation.map(|o| o.angular_velocity_rad_s).unwrap_or_else(Vector3::zeros)
    }

    /// The same at rest: zero linear and angular velocity (the start before the clock runs,
    /// the goal after it).
    #[inline]
    pub fn at_rest(mut self) -> Desired {
        self.velocity_m_s = Vector3::zeros();
        if let Some(o) = &mut self.orientation {
            o.angular_velocity_rad_s = Vector3::zeros();
        }
        self
    }
}

/// Where a reference sample comes from: the move from data-file point `from_point` to
/// `to_point` (equal when the sample sits on the point itself, e.g. the start or the goal).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleSource {
    pub from_point: usize,
    pub to_point: usize,
    /// Data-file lines (1-based) of those points.
    pub from_line: usize,
    pub to_line: usize,
}

impl std::fmt::Display for SampleSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.from_line == self.to_line {
            write!(f, "line {}", self.to_line)
        } else {
            write!(f, "line {} (on the move from line {})", self.to_line, self.from_line)
        }
    }
}

/// Why a path cannot become a reference.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ReferenceError {
    #[error("period {0} s must be finite and > 0")]
    BadPeriod(f64),
    #[error("the path has no points")]
    Empty,
    #[error("path point {index}: dt {dt_s} s must be finite and > 0")]
    BadDt { index: usize, dt_s: f64 },
    #[error("path point {index}: position is not finite")]
    NonFinite { index: usize },
    #[error("sample {index}: time {time_s} s is not after the previous sample's")]
    NotIncreasing { index: usize, time_s: f64 },
    #[error("samples are not {period_s} s apart (sample {index} at {time_s} s)")]
    NotUniform { index: usize, time_s: f64, period_s: f64 },
    #[error("the planned path is {duration_s} s long: more than {max} samples of {period_s} s")]
    TooLong { duration_s: f64, period_s: f64, max: usize },
    #[error("path points: {times} times and {lines} line numbers, or times not increasing from 0")]
    BadPathIndex { times: usize, lines: usize },
    #[error("path point {index}: {}, unlike path point 0: roll, pitch, yaw on every point or on none", if *has_rpy { "has roll, pitch, yaw" } else { "has no roll, pitch, yaw" })]
    MixedOrientation { index: usize, has_rpy: bool },
    #[error("path point {index}: roll, pitch, yaw are not finite")]
    NonFiniteRpy { index: usize },
    #[error("orientation track: {orientations} orientations for {samples} samples (one per sample)")]
    BadOrientationTrack { samples: usize, orientations: usize },
    #[error("sample {index}: orientation or angular velocity is not finite")]
    NonFiniteOrientation { index: usize },
}

/// Upper bound on the number of samples (one hour at 25 ms): guards against a typo'd `dt`.
pub const MAX_SAMPLES: usize = 144_000;

/// The timed end-effector reference: samples `period_s` apart, starting at t = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    period_s: f64,
    duration_s: f64,
    /// The data file's Σ dt (s): `duration_s` unless re-timed.
    planned_duration_s: f64,
    /// How far the plain sampling would have cut the path, when it was re-timed.
    chords_avoided: Option<ChordDeviation>,
    samples: Vec<ReferenceSample>,
    /// Planned time of each data-file point from the start (s); empty if unknown.
    path_times_s: Vec<f64>,
    /// Data-file line of each point (1-based); same length as `path_times_s`.
    path_lines: Vec<usize>,
    /// The orientation track, one per sample; empty: no track (one orientation is held).
    orientations: Vec<OrientationSample>,
}

impl Reference {
    /// Samples the path every `period_s` (see the module doc for the rule), keeping its geometry:
    /// when the samples would cut the path to chords (a path point more than
    /// [`CHORD_TOLERANCE_M`] off the sampled polyline, or its orientation more than
    /// [`CHORD_TOLERANCE_RAD`] off the sampled track; e.g. `dt` shorter than the period), the
    /// moves are re-timed ([`align_to_period`]): every path point becomes a sample, and the
    /// reference arrives [`Reference::delay_s`] later than planned.
    pub fn from_path(points: &[PathPoint], period_s: f64) -> Result<Reference, ReferenceError> {
        let plain = Reference::sample_path(points, period_s)?;
        let d = plain.chord_deviation(points);
        if d.max_m <= CHORD_TOLERANCE_M && d.max_rad <= CHORD_TOLERANCE_RAD {
            return Ok(plain);
        }
        let mut aligned = Reference::sample_path(&align_to_period(points, period_s), period_s)?;
        aligned.planned_duration_s = plain.duration_s;
        aligned.chords_avoided = Some(d);
        Ok(aligned)
    }

    /// The data file's planned time Σ dt (s); [`Reference::duration_s`] is longer when the
    /// reference was re-timed.
    pub fn planned_duration_s(&self) -> f64 {
        self.planned_duration_s
    }

    /// How much later than planned the reference arrives (s): 0 unless re-timed.
    pub fn delay_s(&self) -> f64 {
        self.duration_s - self.planned_duration_s
    }

    /// Whether [`Reference::from_path`] re-timed the path to keep its geometry, and how far
    /// the plain sampling would have cut it.
    pub fn chords_avoided(&self) -> Option<ChordDeviation> {
        self.chords_avoided
    }

    /// A one-line account of a re-timing ([`Reference::from_path`]), naming the line of the path
    /// point the plain sampling would have cut most; None if not re-timed.
    pub fn retiming_note(&self) -> Option<String> {
        let d = self.chords_avoided?;
        let line = self.path_lines.get(d.point_m).copied().unwrap_or(d.point_m + 1);
        let angle = if d.max_rad > 0.0 { format!(", {:.4} rad off an orientation", d.max_rad) } else { String::new() };
        Some(format!(
            "sampled every {} s the path would be cut to chords ({:.3} mm off its point on line {line}{angle}): re-timed so every path point is a sample (each move a whole number of periods): arrives {:.3} s later than planned ({:.3} s instead of {:.3} s)",
            self.period_s,
            d.max_m * 1e3,
            self.delay_s(),
            self.duration_s,
            self.planned_duration_s
        ))
    }

    /// The plain sampling of the module doc.
    fn sample_path(points: &[PathPoint], period_s: f64) -> Result<Reference, ReferenceError> {
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(ReferenceError::BadPeriod(period_s));
        }
        if points.is_empty() {
            return Err(ReferenceError::Empty);
        }
        for (index, p) in points.iter().enumerate() {
            if !p.position_m.iter().all(|v| v.is_finite()) {
                return Err(ReferenceError::NonFinite { index });
            }
            if index + 1 < points.len() && !(p.dt_s.is_finite() && p.dt_s > 0.0) {
                return Err(ReferenceError::BadDt { index, dt_s: p.dt_s });
            }
        }
        let rotations = path_rotations(points)?;
        let angular_velocities = rotations.as_ref().map(|r| segment_angular_velocities(points, r));
        let velocities = segment_velocities(points);
        let duration_s: f64 = points[..points.len() - 1].iter().map(|p| p.dt_s).sum();
        // Number of periods to reach (or pass) T; the small tolerance keeps T = k * period exact.
        let last = (duration_s / period_s - 1e-9).ceil().max(0.0);
        if last >= MAX_SAMPLES as f64 {
            return Err(ReferenceError::TooLong { duration_s, period_s, max: MAX_SAMPLES });
        }
        let last = last as usize;
        let goal = points[points.len() - 1].position_m;
        let mut samples = Vec::with_capacity(last + 1);
        let mut orientations = Vec::with_capacity(if rotations.is_some() { last + 1 } else { 0 });
        let mut segment = 0usize;
        let mut segment_start_s = 0.0;
        for k in 0..=last {
            let time_s = k as f64 * period_s;
            if k == last || velocities.is_empty() {
                samples.push(ReferenceSample { time_s, position_m: goal, velocity_m_s: Vector3::zeros() });
                if let Some(r) = &rotations {
                    orientations
                        .push(OrientationSample { rotation: r[r.len() - 1], angular_velocity_rad_s: Vector3::zeros() });
                }
                continue;
            }
            while segment + 1 < velocities.len() && time_s >= segment_start_s + points[segment].dt_s {
                segment_start_s += points[segment].dt_s;
                segment += 1;
            }
            let v = velocities[segment];
            let along_s = (time_s - segment_start_s).min(points[segment].dt_s);
            samples.push(ReferenceSample {
                time_s,
                position_m: points[segment].position_m + v * along_s,
                velocity_m_s: v,
            });
            if let (Some(r), Some(w)) = (&rotations, &angular_velocities) {
                // R_d = exp([ω_i (t_k - T_i)]x) R_i: the slerp by the position's fraction.
                let omega = w[segment];
                orientations.push(OrientationSample {
                    rotation: UnitQuaternion::from_scaled_axis(omega * along_s) * r[segment],
                    angular_velocity_rad_s: omega,
                });
            }
        }
        let mut path_times_s = Vec::with_capacity(points.len());
        let mut t = 0.0;
        for (i, p) in points.iter().enumerate() {
            path_times_s.push(t);
            if i + 1 < points.len() {
                t += p.dt_s;
            }
        }
        let path_lines = (1..=points.len()).collect();
        Ok(Reference {
            period_s,
            duration_s,
            planned_duration_s: duration_s,
            chords_avoided: None,
            samples,
            path_times_s,
            path_lines,
            orientations,
        })
    }

    /// The data-file line of each path point (`datafile::read_numbered`'s `lines`).
    pub fn with_source_lines(mut self, lines: &[usize]) -> Result<Reference, ReferenceError> {
        if lines.len() != self.path_times_s.len() {
            return Err(ReferenceError::BadPathIndex { times: self.path_times_s.len(), lines: lines.len() });
        }
        self.path_lines = lines.to_vec();
        Ok(self)
    }

    /// The path points' planned times (s from the start, increasing from 0) and data-file lines,
    /// for a reference made with [`Reference::from_samples`] (e.g. from the ROS message). Empty
    /// `lines`: line = point index + 1.
    pub fn with_path(mut self, path_times_s: &[f64], lines: &[usize]) -> Result<Reference, ReferenceError> {
        let bad = || ReferenceError::BadPathIndex { times: path_times_s.len(), lines: lines.len() };
        if path_times_s.is_empty() || !(lines.is_empty() || lines.len() == path_times_s.len()) {
            return Err(bad());
        }
        if path_times_s[0] != 0.0
            || path_times_s.windows(2).any(|w| !(w[1] >= w[0]))
            || !path_times_s.iter().all(|t| t.is_finite())
        {
            return Err(bad());
        }
        self.path_times_s = path_times_s.to_vec();
        self.path_lines = if lines.is_empty() { (1..=path_times_s.len()).collect() } else { lines.to_vec() };
        Ok(self)
    }

    /// Where the sample at `time_s` comes from in the data file; `None` if the reference has
    /// no path index (from samples alone).
    pub fn source_of(&self, time_s: f64) -> Option<SampleSource> {
        let n = self.path_times_s.len();
        if n == 0 {
            return None;
        }
        const ON_POINT_S: f64 = 1e-9;
        // Last point at or before time_s.
        let i = self.path_times_s.partition_point(|t| *t <= time_s + ON_POINT_S).saturating_sub(1);
        let (from_point, to_point) =
            if (time_s - self.path_times_s[i]).abs() <= ON_POINT_S || i + 1 >= n { (i, i) } else { (i, i + 1) };
        Some(SampleSource {
            from_point,
            to_point,
            from_line: self.path_lines[from_point],
            to_line: self.path_lines[to_point],
        })
    }

    /// Length of the sampled path, Σ |p_{k+1} - p_k| (m): 0 for a one-point data file.
    pub fn path_length_m(&self) -> f64 {
        self.samples.windows(2).fold(0.0, |length, w| length + (w[1].position_m - w[0].position_m).norm())
    }

    /// A reference from samples received over ROS; checks they start at 0 and are uniform.
    pub fn from_samples(
        period_s: f64,
        duration_s: f64,
        samples: Vec<ReferenceSample>,
    ) -> Result<Reference, ReferenceError> {
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(ReferenceError::BadPeriod(period_s));
        }
        if samples.is_empty() {
            return Err(ReferenceError::Empty);
        }
        for (index, s) in samples.iter().enumerate() {
            if !(s.position_m.iter().chain(s.velocity_m_s.iter()).all(|v| v.is_finite()) && s.time_s.is_finite()) {
                return Err(ReferenceError::NonFinite { index });
            }
            if index > 0 && s.time_s <= samples[index - 1].time_s {
                return Err(ReferenceError::NotIncreasing { index, time_s: s.time_s });
            }
            if (s.time_s - index as f64 * period_s).abs() > 1e-6 {
                return Err(ReferenceError::NotUniform { index, time_s: s.time_s, period_s });
            }
        }
        Ok(Reference {
            period_s,
            duration_s,
            planned_duration_s: duration_s,
            chords_avoided: None,
            samples,
            path_times_s: Vec::new(),
            path_lines: Vec::new(),
            orientations: Vec::new(),
        })
    }

    /// The orientation track of a reference made with [`Reference::from_samples`] (e.g. from
    /// the ROS message): one [`OrientationSample`] per sample, finite. Empty: no track.
    pub fn with_orientations(mut self, orientations: Vec<OrientationSample>) -> Result<Reference, ReferenceError> {
        if !orientations.is_empty() && orientations.len() != self.samples.len() {
            return Err(ReferenceError::BadOrientationTrack {
                samples: self.samples.len(),
                orientations: orientations.len(),
            });
        }
        for (index, o) in orientations.iter().enumerate() {
            if !(o.rotation.coords.iter().chain(o.angular_velocity_rad_s.iter()).all(|v| v.is_finite())) {
                return Err(ReferenceError::NonFiniteOrientation { index });
            }
        }
        self.orientations = orientations;
        Ok(self)
    }

    /// True when every sample has its own desired orientation (the data file's rpy columns);
    /// false: the tracker holds one orientation.
    pub fn has_orientation_track(&self) -> bool {
        !self.orientations.is_empty()
    }

    /// The orientation track, one per sample (empty without one).
    pub fn orientations(&self) -> &[OrientationSample] {
        &self.orientations
    }

    /// Desired orientation of the goal (the last sample's), if the reference has a track.
    pub fn goal_rotation(&self) -> Option<UnitQuaternion<f64>> {
        self.orientations.last().map(|o| o.rotation)
    }

    /// Total turn of the sampled orientation, Σ angle(R_{k+1} R_k^T) (rad): 0 without a track.
    pub fn path_angle_rad(&self) -> f64 {
        self.orientations
            .windows(2)
            .fold(0.0, |angle, w| angle + rotation_vector_of(&(w[1].rotation * w[0].rotation.inverse())).norm())
    }

    /// Sample spacing (s).
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Planned time of the whole path, T = Σ Δt_i (s): when the goal should be reached.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Time of each data-file point on the reference's clock (s): Σ dt of the points before it.
    pub fn path_times_s(&self) -> &[f64] {
        &self.path_times_s
    }

    /// All samples, t = 0, period, 2 period, ...
    pub fn samples(&self) -> &[ReferenceSample] {
        &self.samples
    }

    /// First desired position (the path's start).
    pub fn start_m(&self) -> Vector3<f64> {
        self.samples[0].position_m
    }

    /// Last desired position (the goal).
    pub fn goal_m(&self) -> Vector3<f64> {
        self.samples[self.samples.len() - 1].position_m
    }

    /// The sample `k` as a [`Desired`] (with its orientation, if the reference has a track).
    pub fn desired_of_sample(&self, k: usize) -> Desired {
        let s = &self.samples[k];
        Desired {
            position_m: s.position_m,
            velocity_m_s: s.velocity_m_s,
            orientation: self.orientations.get(k).copied(),
        }
    }

    /// `(p_d, v_d)` and, with a track, `(R_d, ω_d)` at time `t_s`: position linear between the
    /// two samples around `t_s`, orientation slerped between them (the shortest rotation),
    /// velocities of the earlier one. Before 0: the start at rest; after the last sample: the
    /// goal at rest. No allocation.
    pub fn sample_at(&self, t_s: f64) -> Desired {
        if !(t_s > 0.0) {
            let start = self.desired_of_sample(0);
            return if t_s == 0.0 { start } else { start.at_rest() };
        }
        let x = t_s / self.period_s;
        let last = self.samples.len() - 1;
        if !(x < last as f64) {
            return self.desired_of_sample(last).at_rest();
        }
        let k = x.floor() as usize; // < last
        let a = &self.samples[k];
        let b = &self.samples[k + 1];
        let f = x - k as f64;
        let orientation = match (self.orientations.get(k), self.orientations.get(k + 1)) {
            (Some(oa), Some(ob)) => Some(OrientationSample {
                rotation: slerp_shortest(&oa.rotation, &ob.rotation, f),
                angular_velocity_rad_s: oa.angular_velocity_rad_s,
            }),
            _ => None,
        };
        Desired {
            position_m: a.position_m + (b.position_m - a.position_m) * f,
            velocity_m_s: a.velocity_m_s,
            orientation,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn pt(x: f64, y: f64, z: f64, dt_s: f64) -> PathPoint {
        PathPoint { position_m: Vector3::new(x, y, z), rpy_rad: None, dt_s }
    }

    #[test]
    fn one_sided_velocity_of_each_segment() {
        let path = [pt(0.0, 0.0, 0.0, 0.5), pt(0.1, 0.0, 0.0, 0.25), pt(0.1, 0.05, 0.0, 9.0)];
        let v = segment_velocities(&path);
        assert_eq!(v.len(), 2);
        assert!((v[0] - Vector3::new(0.2, 0.0, 0.0)).norm() < 1e-12);
        assert!((v[1] - Vector3::new(0.0, 0.2, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn samples_are_period_apart_on_the_path_and_end_at_rest_on_the_goal() {
        // T = 0.5 + 0.25 = 0.75 s = 30 periods; the last line's dt (9 s) times no move.
        let path = [pt(0.0, 0.0, 0.0, 0.5), pt(0.1, 0.0, 0.0, 0.25), pt(0.1, 0.05, 0.0, 9.0)];
        let r = Reference::from_path(&path, 0.025).unwrap();
        assert!((r.duration_s() - 0.75).abs() < 1e-12);
        assert_eq!(r.samples().len(), 31);
        for (k, s) in r.samples().iter().enumerate() {
            assert!((s.time_s - k as f64 * 0.025).abs() < 1e-12);
        }
        // t = 0.25 s: halfway along the first segment, moving at 0.2 m/s in x.
        let s = r.samples()[10];
        assert!((s.position_m - Vector3::new(0.05, 0.0, 0.0)).norm() < 1e-12);
        assert!((s.velocity_m_s - Vector3::new(0.2, 0.0, 0.0)).norm() < 1e-12);
        // t = 0.5 s: start of the second segment.
        let s = r.samples()[20];
        assert!((s.position_m - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-12);
        assert!((s.velocity_m_s - Vector3::new(0.0, 0.2, 0.0)).norm() < 1e-12);
        let last = r.samples()[30];
        assert_eq!(last.position_m, Vector3::new(0.1, 0.05, 0.0));
        assert_eq!(last.velocity_m_s, Vector3::zeros());
        // Consecutive samples differ by v * period: the velocity is the one that reaches the next sample.
        for w in r.samples()[..30].windows(2) {
            let predicted = w[0].position_m + w[0].velocity_m_s * 0.025;
            assert!((predicted - w[1].position_m).norm() < 1e-12);
        }
    }

    #[test]
    fn duration_not_a_multiple_of_the_period_ends_on_the_goal_after_t() {
        let path = [pt(0.0, 0.0, 0.0, 0.11), pt(0.011, 0.0, 0.0, 1.0)];
        let r = Reference::from_path(&path, 0.025).unwrap();
        assert_eq!(r.samples().len(), 6); // 0, .025, .05, .075, .1, .125 (first t >= 0.11)
        let s4 = r.samples()[4];
        assert!((s4.position_m.x - 0.01).abs() < 1e-12);
        assert_eq!(r.samples()[5].position_m.x, 0.011);
    }

    #[test]
    fn single_point_path_holds_the_point() {
        let r = Reference::from_path(&[pt(0.2, 0.0, 0.1, 1.0)], 0.025).unwrap();
        assert_eq!(r.samples().len(), 1);
        assert_eq!(r.duration_s(), 0.0);
        let d = r.sample_at(3.0);
        assert_eq!(
            (d.position_m, d.velocity_m_s, d.orientation),
            (Vector3::new(0.2, 0.0, 0.1), Vector3::zeros(), None)
        );
    }

    #[test]
    fn every_sample_knows_its_data_file_line() {
        // Points on lines 2, 3, 5 (a comment and a blank line in between).
        let path = [pt(0.0, 0.0, 0.0, 0.5), pt(0.1, 0.0, 0.0, 0.25), pt(0.1, 0.05, 0.0, 9.0)];
        let r = Reference::from_path(&path, 0.025).unwrap().with_source_lines(&[2, 3, 5]).unwrap();
        let at = |t: f64| r.source_of(t).unwrap();
        assert_eq!((at(0.0).from_line, at(0.0).to_line), (2, 2));
        assert_eq!((at(0.1).from_line, at(0.1).to_line), (2, 3));
        assert_eq!((at(0.5).from_line, at(0.5).to_line), (3, 3));
        assert_eq!((at(0.6).from_line, at(0.6).to_line), (3, 5));
        assert_eq!((at(0.75).from_line, at(0.75).to_line), (5, 5));
        assert_eq!(at(0.6).to_string(), "line 5 (on the move from line 3)");
        assert!(Reference::from_path(&path, 0.025).unwrap().with_source_lines(&[1]).is_err());
        // From samples (the ROS message): the same with the path's times.
        let m = Reference::from_samples(r.period_s(), r.duration_s(), r.samples().to_vec()).unwrap();
        assert_eq!(m.source_of(0.1), None);
        let m = m.with_path(&[0.0, 0.5, 0.75], &[2, 3, 5]).unwrap();
        assert_eq!(m.source_of(0.6), r.source_of(0.6));
        assert!((r.path_length_m() - 0.15).abs() < 1e-12);
    }

    #[test]
    fn sample_at_interpolates_and_clamps() {
        let path = [pt(0.0, 0.0, 0.0, 1.0), pt(1.0, 0.0, 0.0, 1.0)];
        let r = Reference::from_path(&path, 0.1).unwrap();
        let d = r.sample_at(0.55);
        assert!((d.position_m.x - 0.55).abs() < 1e-12 && (d.velocity_m_s.x - 1.0).abs() < 1e-12);
        assert_eq!(
            r.sample_at(-1.0),
            Desired { position_m: Vector3::zeros(), velocity_m_s: Vector3::zeros(), orientation: None }
        );
        assert_eq!(
            r.sample_at(5.0),
            Desired { position_m: Vector3::new(1.0, 0.0, 0.0), velocity_m_s: Vector3::zeros(), orientation: None }
        );
    }

    #[test]
    fn bad_inputs_are_named() {
        assert_eq!(Reference::from_path(&[pt(0.0, 0.0, 0.0, 1.0)], 0.0), Err(ReferenceError::BadPeriod(0.0)));
        assert_eq!(Reference::from_path(&[], 0.025), Err(ReferenceError::Empty));
        assert_eq!(
            Reference::from_path(&[pt(0.0, 0.0, 0.0, 0.0), pt(1.0, 0.0, 0.0, 1.0)], 0.025),
            Err(ReferenceError::BadDt { index: 0, dt_s: 0.0 })
        );
        assert_eq!(
            Reference::from_path(&[pt(0.0, f64::NAN, 0.0, 1.0)], 0.025),
            Err(ReferenceError::NonFinite { index: 0 })
        );
        assert!(matches!(
            Reference::from_path(&[pt(0.0, 0.0, 0.0, 1e9), pt(1.0, 0.0, 0.0, 1.0)], 0.025),
            Err(ReferenceError::TooLong { .. })
        ));
        let s = |t: f64| ReferenceSample { time_s: t, position_m: Vector3::zeros(), velocity_m_s: Vector3::zeros() };
        assert_eq!(
            Reference::from_samples(0.025, 0.05, vec![s(0.0), s(0.025), s(0.025)]),
            Err(ReferenceError::NotIncreasing { index: 2, time_s: 0.025 })
        );
        assert!(matches!(
            Reference::from_samples(0.025, 0.05, vec![s(0.0), s(0.03)]),
            Err(ReferenceError::NotUniform { index: 1, .. })
        ));
        assert!(Reference::from_samples(0.025, 0.025, vec![s(0.0), s(0.025)]).is_ok());
    }

    fn pt_rpy(x: f64, roll: f64, pitch: f64, yaw: f64, dt_s: f64) -> PathPoint {
        PathPoint { position_m: Vector3::new(x, 0.0, 0.0), rpy_rad: Some(Vector3::new(roll, pitch, yaw)), dt_s }
    }

    fn angle_between(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
        rotation_vector_of(&(b * a.inverse())).norm()
    }

    #[test]
    fn a_path_without_rpy_has_no_orientation_track_and_is_unchanged() {
        let path = [pt(0.0, 0.0, 0.0, 0.5), pt(0.1, 0.0, 0.0, 0.25), pt(0.1, 0.05, 0.0, 9.0)];
        let r = Reference::from_path(&path, 0.025).unwrap();
        assert!(!r.has_orientation_track());
        assert!(r.orientations().is_empty());
        assert_eq!(r.goal_rotation(), None);
        assert_eq!(r.path_angle_rad(), 0.0);
        let d = r.sample_at(0.3);
        assert_eq!(d.orientation, None);
        let held = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        assert_eq!(d.rotation_or(&held), held);
        assert_eq!(d.angular_velocity_rad_s(), Vector3::zeros());
    }

    #[test]
    fn orientation_is_slerped_like_the_position_with_the_one_sided_angular_velocity() {
        // Tool down (roll π), tilted 30° about y over the first move (1 s), yaw 90° over the
        // second (0.5 s).
        let tilt = 30f64.to_radians();
        let path =
            [pt_rpy(0.0, PI, 0.0, 0.0, 1.0), pt_rpy(0.1, PI, tilt, 0.0, 0.5), pt_rpy(0.1, PI, tilt, FRAC_PI_2, 0.1)];
        let r = Reference::from_path(&path, 0.025).unwrap();
        assert!(r.has_orientation_track());
        assert_eq!(r.orientations().len(), r.samples().len());
        let rot = |p: &PathPoint| {
            let a = p.rpy_rad.unwrap();
            UnitQuaternion::from_euler_angles(a.x, a.y, a.z)
        };
        let (r0, r1, r2) = (rot(&path[0]), rot(&path[1]), rot(&path[2]));
        // Segment 0: ω_0 = log(R_1 R_0^T) / 1 s, 30° about the base's y (a fixed-axis pitch).
        let w0 = rotation_vector_of(&(r1 * r0.inverse()));
        assert!((w0.norm() - tilt).abs() < 1e-12 && (w0.normalize() - Vector3::y()).norm() < 1e-12, "{w0}");
        // The midpoint of segment 0 (t = 0.5 s, sample 20): halfway in angle, equally far from both ends.
        let mid = r.orientations()[20];
        assert!((angle_between(&r0, &mid.rotation) - tilt / 2.0).abs() < 1e-12);
        assert!((angle_between(&mid.rotation, &r1) - tilt / 2.0).abs() < 1e-12);
        assert!((mid.rotation.angle_to(&r0.slerp(&r1, 0.5))) < 1e-12, "nalgebra's slerp agrees");
        assert!((mid.angular_velocity_rad_s - w0).norm() < 1e-12);
        // Segment 1 (from t = 1 s, sample 40): yaw 90° in 0.5 s, about the base's z.
        let s = r.orientations()[40];
        assert!(angle_between(&s.rotation, &r1) < 1e-12);
        assert!(
            (s.angular_velocity_rad_s - Vector3::z() * (FRAC_PI_2 / 0.5)).norm() < 1e-12,
            "{}",
            s.angular_velocity_rad_s
        );
        // The goal: R_2 at rest.
        let goal = r.orientations().last().unwrap();
        assert!(angle_between(&goal.rotation, &r2) < 1e-12);
        assert_eq!(goal.angular_velocity_rad_s, Vector3::zeros());
        assert_eq!(r.goal_rotation(), Some(goal.rotation));
        // Consecutive samples: R_{k+1} = exp([ω_k period]x) R_k, as p_{k+1} = p_k + v_k period.
        for w in r.orientations()[..r.samples().len() - 1].windows(2) {
            let predicted = UnitQuaternion::from_scaled_axis(w[0].angular_velocity_rad_s * 0.025) * w[0].rotation;
            assert!(angle_between(&predicted, &w[1].rotation) < 1e-12);
        }
        assert!((r.path_angle_rad() - (tilt + FRAC_PI_2)).abs() < 1e-9, "{}", r.path_angle_rad());
    }

    #[test]
    fn orientation_takes_the_shortest_rotation() {
        // Yaw from 170° to -170°: 20° through 180°, not 340° back through 0.
        let path = [pt_rpy(0.0, PI, 0.0, 170f64.to_radians(), 1.0), pt_rpy(0.1, PI, 0.0, -170f64.to_radians(), 0.1)];
        let r = Reference::from_path(&path, 0.1).unwrap();
        let w = r.orientations()[0].angular_velocity_rad_s;
        assert!((w.norm() - 20f64.to_radians()).abs() < 1e-12, "{w}");
        assert!(r
            .orientations()
            .windows(2)
            .all(|w| angle_between(&w[0].rotation, &w[1].rotation) < 2.1f64.to_radians()));
    }

    #[test]
    fn sample_at_slerps_the_orientation_and_rests_at_both_ends() {
        let tilt = 0.4;
        let path = [pt_rpy(0.0, PI, 0.0, 0.0, 1.0), pt_rpy(1.0, PI, tilt, 0.0, 1.0)];
        let r = Reference::from_path(&path, 0.1).unwrap();
        let r0 = r.orientations()[0].rotation;
        let d = r.sample_at(0.55);
        let o = d.orientation.unwrap();
        assert!((angle_between(&r0, &o.rotation) - 0.55 * tilt).abs() < 1e-12);
        assert!((o.angular_velocity_rad_s - Vector3::y() * tilt).norm() < 1e-12);
        assert!((d.angular_velocity_rad_s() - Vector3::y() * tilt).norm() < 1e-12);
        // At 0 the start moving, before it at rest; after the end the goal at rest.
        assert_eq!(r.sample_at(0.0).orientation, Some(r.orientations()[0]));
        assert_eq!(r.sample_at(-1.0).angular_velocity_rad_s(), Vector3::zeros());
        assert_eq!(r.sample_at(f64::INFINITY), r.sample_at(5.0));
        let end = r.sample_at(5.0);
        assert_eq!(end.orientation.unwrap().rotation, r.goal_rotation().unwrap());
        assert_eq!(end.angular_velocity_rad_s(), Vector3::zeros());
        // The matrix form is the quaternion's.
        let m = d.rotation_or(&Matrix3::identity());
        assert!((m - o.rotation.to_rotation_matrix().into_inner()).norm() < 1e-12);
    }

    #[test]
    fn mixed_rpy_is_an_error_naming_the_first_point_that_differs() {
        let path = [pt_rpy(0.0, PI, 0.0, 0.0, 1.0), pt_rpy(0.1, PI, 0.0, 0.0, 1.0), pt(0.2, 0.0, 0.0, 1.0)];
        let e = Reference::from_path(&path, 0.025).unwrap_err();
        assert_eq!(e, ReferenceError::MixedOrientation { index: 2, has_rpy: false });
        assert_eq!(
            e.to_string(),
            "path point 2: has no roll, pitch, yaw, unlike path point 0: roll, pitch, yaw on every point or on none"
        );
        let path = [pt(0.0, 0.0, 0.0, 1.0), pt_rpy(0.1, PI, 0.0, 0.0, 1.0)];
        assert_eq!(
            Reference::from_path(&path, 0.025),
            Err(ReferenceError::MixedOrientation { index: 1, has_rpy: true })
        );
        let path = [pt_rpy(0.0, PI, f64::NAN, 0.0, 1.0)];
        assert_eq!(Reference::from_path(&path, 0.025), Err(ReferenceError::NonFiniteRpy { index: 0 }));
        // In a data file the mix is a line of the other width: the data file's error names it.
        let e = crate::datafile::parse("0 0 0 3.14159 0 0 1\n# c\n0.1 0 0 1\n", "p.txt").unwrap_err().to_string();
        assert!(e.starts_with("p.txt:3: 4 fields, but line 1 has 7"), "{e}");
    }

    #[test]
    fn the_orientation_track_survives_the_message_round_trip() {
        let path = [pt_rpy(0.0, PI, 0.0, 0.0, 0.5), pt_rpy(0.1, PI, 0.3, 0.2, 0.1)];
        let r = Reference::from_path(&path, 0.025).unwrap();
        let m = Reference::from_samples(r.period_s(), r.duration_s(), r.samples().to_vec()).unwrap();
        assert!(!m.has_orientation_track());
        let m = m.with_orientations(r.orientations().to_vec()).unwrap();
        assert_eq!(m.sample_at(0.31), r.sample_at(0.31));
        let short = r.orientations()[..3].to_vec();
        assert_eq!(
            Reference::from_samples(r.period_s(), r.duration_s(), r.samples().to_vec())
                .unwrap()
                .with_orientations(short),
            Err(ReferenceError::BadOrientationTrack { samples: r.samples().len(), orientations: 3 })
        );
        let mut bad = r.orientations().to_vec();
        bad[4].angular_velocity_rad_s.x = f64::INFINITY;
        assert_eq!(
            Reference::from_samples(r.period_s(), r.duration_s(), r.samples().to_vec()).unwrap().with_orientations(bad),
            Err(ReferenceError::NonFiniteOrientation { index: 4 })
        );
    }

    #[test]
    fn rotation_vector_of_is_the_shortest_and_exact_near_zero() {
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 1e-9));
        assert!((rotation_vector_of(&q) - Vector3::new(0.0, 0.0, 1e-9)).norm() < 1e-21);
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.1));
        assert!((rotation_vector_of(&q) - Vector3::new(0.3, -0.2, 0.1)).norm() < 1e-12);
        // -q is the same rotation.
        let minus = UnitQuaternion::new_unchecked(-q.into_inner());
        assert!((rotation_vector_of(&minus) - Vector3::new(0.3, -0.2, 0.1)).norm() < 1e-12);
        let half_turn = UnitQuaternion::from_scaled_axis(Vector3::new(PI, 0.0, 0.0));
        assert!((rotation_vector_of(&half_turn).norm() - PI).abs() < 1e-12);
    }
}
