//! The planner's point-by-point record ([`Trace`]) and what drove each step ([`StepKind`]).

use nalgebra::Vector3;

use crate::datafile::PathPoint;

/// Everything the planner computed, point by point (the data behind the paper's Figs. 10-12).
///
/// Point `i` is `positions[i]`; `positions[0]` is the start. Per point: the forces acting
/// there and its distances (eq. 9) to every obstacle. Per step `i` (from point `i` to `i+1`):
/// its λ, its clearance to every obstacle (minimum of eq. 9 over the segment) and whether it
/// which rule drove it ([`StepKind`]). The buffers are reused by [`plan_into`](super::plan_into)
/// (no allocation once warm).
#[derive(Clone, Debug, Default)]
pub struct Trace {
    pub n_obstacles: usize,
    pub positions_m: Vec<Vector3<f64>>,
    /// F_att at each point (eq. 3).
    pub f_att: Vec<Vector3<f64>>,
    /// Σ F_rep at each point (eq. 8).
    pub f_rep: Vec<Vector3<f64>>,
    /// F_all = F_att + F_rep at each point (eq. 11).
    pub f_total: Vec<Vector3<f64>>,
    /// d(p, goal) at each point (eq. 5).
    pub goal_distance_m: Vec<f64>,
    /// Eq. (9) distance of point i to obstacle j at `[i * n_obstacles + j]`.
    pub distances_m: Vec<f64>,
    /// λ of step i (s): the Δt of point i in the data file.
    pub lambda_s: Vec<f64>,
    /// Minimum eq. (9) distance over the segment of step i to obstacle j, `[i * n_obstacles + j]`.
    pub step_clearance_m: Vec<f64>,
    /// What drove step i.
    pub step_kind: Vec<StepKind>,
}

/// What drove a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepKind {
    /// The field: `λ F_all` (eq. 12), shell-limited for the modified planner.
    Field,
    /// Goal capture (modified): `λ F_att` on a free straight line near the goal.
    Capture,
    /// Local-minimum escape along an obstacle's surface.
    Escape,
}

impl Trace {
    pub(super) fn clear(&mut self, n_obstacles: usize) {
        self.n_obstacles = n_obstacles;
        self.positions_m.clear();
        self.f_att.clear();
        self.f_rep.clear();
        self.f_total.clear();
        self.goal_distance_m.clear();
        self.distances_m.clear();
        self.lambda_s.clear();
        self.step_clearance_m.clear();
        self.step_kind.clear();
    }

    /// Keeps points 0..k and steps 0..k (step k-1 led to point k, which is dropped).
    pub(super) fn truncate_to(&mut self, k: usize) {
        let n = self.n_obstacles;
        self.positions_m.truncate(k);
        self.f_att.truncate(k);
        self.f_rep.truncate(k);
        self.f_total.truncate(k);
        self.goal_distance_m.truncate(k);
        self.distances_m.truncate(k * n);
        self.lambda_s.truncate(k);
        self.step_clearance_m.truncate(k * n);
        self.step_kind.truncate(k);
    }

    /// Number of steps (iterations) taken.
    pub fn iterations(&self) -> usize {
        self.lambda_s.len()
    }

    /// Distances (eq. 9) of point i to every obstacle.
    pub fn distances_at(&self, i: usize) -> &[f64] {
        &self.distances_m[i * self.n_obstacles..(i + 1) * self.n_obstacles]
    }

    /// Eq. (9) distance to obstacle j at every point.
    pub fn distance_series(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        self.distances_m.iter().skip(j).step_by(self.n_obstacles.max(1)).copied()
    }

    /// Path length Σ |p_{i+1} - p_i| (m).
    pub fn path_length_m(&self) -> f64 {
        self.positions_m.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// Total planned time Σ λ (s): the paper's Table II "Time".
    pub fn total_time_s(&self) -> f64 {
        self.lambda_s.iter().sum()
    }

    /// Minimum clearance (eq. 9 over every step's segment) to obstacle j (m); +∞ with no step.
    pub fn min_clearance_m(&self, j: usize) -> f64 {
        self.step_clearance_m.iter().skip(j).step_by(self.n_obstacles.max(1)).copied().fold(f64::INFINITY, f64::min)
    }

    /// Minimum clearance over all obstacles (m).
    pub fn min_clearance_all_m(&self) -> f64 {
        (0..self.n_obstacles).map(|j| self.min_clearance_m(j)).fold(f64::INFINITY, f64::min)
    }

    /// The path as data-file points: point i with Δt = λ of the step leaving it; the last
    /// point (no step leaves it) repeats the last step's λ. Empty when no step was taken.
    pub fn path_points(&self) -> Vec<PathPoint> {
        let n = self.iterations();
        if n == 0 {
            return Vec::new();
        }
        (0..=n)
            .map(|i| PathPoint { position_m: self.positions_m[i], rpy_rad: None, dt_s: self.lambda_s[i.min(n - 1)] })
            .collect()
    }

    /// Number of escape steps.
    pub fn escape_steps(&self) -> usize {
        self.step_kind.iter().filter(|k| **k == StepKind::Escape).count()
    }
}
