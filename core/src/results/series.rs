//! A sampled end-effector position trajectory: the plan or the arm's actual motion.

use nalgebra::Vector3;

use crate::datafile::PathPoint;

/// What is wrong with a series handed to [`Trajectory::new`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SeriesError {
    /// Times and positions differ in length.
    #[error("{times} times but {positions} positions")]
    LengthMismatch { times: usize, positions: usize },
    /// Fewer than one sample.
    #[error("no samples")]
    Empty,
    /// A time or coordinate is NaN or infinite (sample index).
    #[error("sample {index}: time or position is not finite")]
    NonFinite { index: usize },
    /// Times are not strictly increasing at this sample index.
    #[error("sample {index}: time is not greater than the previous sample's")]
    NotIncreasing { index: usize },
}

/// Positions `p_m` (m) at strictly increasing times `t_s` (s), linearly interpolated between
/// samples and held constant outside them (the plan holds its goal after its last sample).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    t_s: Vec<f64>,
    p_m: Vec<Vector3<f64>>,
}

impl Trajectory {
    /// Checks lengths, finiteness and strictly increasing times.
    pub fn new(t_s: Vec<f64>, p_m: Vec<Vector3<f64>>) -> Result<Self, SeriesError> {
        if t_s.len() != p_m.len() {
            return Err(SeriesError::LengthMismatch { times: t_s.len(), positions: p_m.len() });
        }
        if t_s.is_empty() {
            return Err(SeriesError::Empty);
        }
        for (i, (t, p)) in t_s.iter().zip(&p_m).enumerate() {
            if !t.is_finite() || !p.iter().all(|c| c.is_finite()) {
                return Err(SeriesError::NonFinite { index: i });
            }
            if i > 0 && *t <= t_s[i - 1] {
                return Err(SeriesError::NotIncreasing { index: i });
            }
        }
        Ok(Self { t_s, p_m })
    }

    /// The data file's path as planned: point i at t_i = dt_0 + ... + dt_(i-1), so the first
    /// point is at t = 0 and each point's dt is the time of the move to the next one; the
    /// last point's dt moves nowhere and is not counted.
    pub fn from_path_points(points: &[PathPoint]) -> Result<Self, SeriesError> {
        let mut t = 0.0;
        let mut t_s = Vec::with_capacity(points.len());
        for p in points {
            t_s.push(t);
            t += p.dt_s;
        }
        Self::new(t_s, points.iter().map(|p| p.position_m).collect())
    }

    /// Sample times (s).
    pub fn times_s(&self) -> &[f64] {
        &self.t_s
    }

    /// Sample positions (m).
    pub fn positions_m(&self) -> &[Vector3<f64>] {
        &self.p_m
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Always false: a trajectory has at least one sample.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Time of the first sample (s).
    pub fn start_s(&self) -> f64 {
        self.t_s[0]
    }

    /// Time of the last sample (s).
    pub fn end_s(&self) -> f64 {
        self.t_s[self.t_s.len() - 1]
    }

    /// Last position (the goal of a plan).
    pub fn last(&self) -> Vector3<f64> {
        self.p_m[self.p_m.len() - 1]
    }

    /// Position at time `t_s`: linear between samples, the first/last sample outside them.
    pub fn at(&self, t_s: f64) -> Vector3<f64> {
        let n = self.t_s.len();
        if t_s <= self.t_s[0] {
            return self.p_m[0];
        }
        if t_s >= self.t_s[n - 1] {
            return self.p_m[n - 1];
        }
        // First index with time > t_s; it is in 1..n.
        let i = self.t_s.partition_point(|&t| t <= t_s);
        let (t0, t1) = (self.t_s[i - 1], self.t_s[i]);
        let a = (t_s - t0) / (t1 - t0);
        self.p_m[i - 1] + (self.p_m[i] - self.p_m[i - 1]) * a
    }

    /// One-sided velocity of sample i (m/s): (p_(i+1) - p_i) / (t_(i+1) - t_i), the paper's
    /// section IV rule; zero at the last sample.
    pub fn velocity(&self, i: usize) -> Vector3<f64> {
        if i + 1 >= self.t_s.len() {
            return Vector3::zeros();
        }
        (self.p_m[i + 1] - self.p_m[i]) / (self.t_s[i + 1] - self.t_s[i])
    }

    /// Length of the polyline through the samples (m).
    pub fn path_length_m(&self) -> f64 {
        self.p_m.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// The same trajectory with every time shifted by `offset_s` (t -> t + offset_s).
    pub fn shifted(&self, offset_s: f64) -> Self {
        Self { t_s: self.t_s.iter().map(|t| t + offset_s).collect(), p_m: self.p_m.clone() }
    }

    /// Resampled every `period_s` from the first sample to the last (the last one included).
    pub fn resampled(&self, period_s: f64) -> Self {
        assert!(period_s > 0.0, "resampling period must be positive");
        let n = ((self.end_s() - self.start_s()) / period_s).floor() as usize;
        let mut t_s: Vec<f64> = (0..=n).map(|k| self.start_s() + k as f64 * period_s).collect();
        if self.end_s() - t_s[n] > 1e-9 {
            t_s.push(self.end_s());
        }
        let p_m = t_s.iter().map(|&t| self.at(t)).collect();
        Self { t_s, p_m }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line() -> Trajectory {
        Trajectory::new(
            vec![0.0, 1.0, 3.0],
            vec![Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0), Vector3::new(1.0, 2.0, 0.0)],
        )
        .unwrap()
    }

    #[test]
    fn interpolates_and_holds_the_ends() {
        let tr = line();
        assert_eq!(tr.at(-1.0), Vector3::zeros());
        assert!((tr.at(0.5) - Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-12);
        assert!((tr.at(2.0) - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
        assert_eq!(tr.at(1.0), Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(tr.at(9.0), Vector3::new(1.0, 2.0, 0.0));
    }

    #[test]
    fn length_velocity_resampling() {
        let tr = line();
        assert!((tr.path_length_m() - 3.0).abs() < 1e-12);
        assert_eq!(tr.velocity(1), Vector3::new(0.0, 1.0, 0.0));
        assert_eq!(tr.velocity(2), Vector3::zeros());
        let r = tr.resampled(0.4);
        assert_eq!(r.len(), 9); // 0, 0.4, ..., 2.8 and the end 3.0
        assert_eq!(r.end_s(), 3.0);
        assert!((r.at(2.0) - tr.at(2.0)).norm() < 1e-12);
    }

    #[test]
    fn rejects_bad_series() {
        let p = Vector3::zeros();
        assert_eq!(Trajectory::new(vec![], vec![]), Err(SeriesError::Empty));
        assert_eq!(Trajectory::new(vec![0.0, 0.0], vec![p, p]), Err(SeriesError::NotIncreasing { index: 1 }));
        assert_eq!(Trajectory::new(vec![0.0, f64::NAN], vec![p, p]), Err(SeriesError::NonFinite { index: 1 }));
        let e = Trajectory::new(vec![0.0], vec![p, p]).unwrap_err();
        assert_eq!(e, SeriesError::LengthMismatch { times: 1, positions: 2 });
        assert_eq!(e.to_string(), "1 times but 2 positions");
        assert_eq!(
            SeriesError::NotIncreasing { index: 3 }.to_string(),
            "sample 3: time is not greater than the previous sample's"
        );
    }

    #[test]
    fn data_file_times_accumulate_dt() {
        let pts: Vec<PathPoint> = [(0.0, 0.5), (1.0, 0.25), (2.0, 0.1)]
            .iter()
            .map(|&(x, dt)| PathPoint { position_m: Vector3::new(x, 0.0, 0.0), rpy_rad: None, dt_s: dt })
            .collect();
        let tr = Trajectory::from_path_points(&pts).unwrap();
        assert_eq!(tr.times_s(), &[0.0, 0.5, 0.75]);
    }
}
