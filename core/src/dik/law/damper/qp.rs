//! The dampers' QP: `min (x - x0)ᵀ H (x - x0)` subject to `a_i x <= b_i` (i < m <= [`MAX_ROWS`]),
//! x in R^6, H symmetric positive definite, by the dual active-set method of Goldfarb & Idnani
//! (Math. Programming 27, 1983), written out for six variables on fixed-size arrays.
//!
//! With `H = L Lᵀ` (Cholesky) and `z = Lᵀ (x - x0)` the problem is the projection of the origin
//! onto `{z : n_i·z <= c_i}`, `n_i = L⁻¹ a_iᵀ / |L⁻¹ a_iᵀ|`, `c_i = (b_i - a_i x0) / |L⁻¹ a_iᵀ|`
//! (unit rows: the tolerances are distances). The method starts at the unconstrained minimum
//! z = 0 (dual feasible) and, while a constraint is violated, takes the most violated one, p:
//! with N the active normals (linearly independent, at most 6), the primal direction
//! `d = (I - N N⁺) n_p` and the dual one `r = N⁺ n_p` move `z ← z - t d`, the active
//! multipliers `u ← u - t r` and `u_p ← u_p + t`, by the full step `t = (n_p·z - c_p) / |d|²`
//! (p becomes active) or the partial step at which an active multiplier reaches zero (that
//! constraint leaves the set, and p is stepped on). Where n_p lies in the span of N (`d = 0`)
//! and no active multiplier decreases, the dual is unbounded: the constraints are infeasible.
//! Every step raises the dual objective, so the method ends after finitely many steps; the
//! caller's budget bounds them. N⁺ comes from a modified Gram-Schmidt QR of the active normals,
//! recomputed per step (k <= 6: ~200 flops). No heap allocation.

use nalgebra::{Cholesky, Matrix6};

use super::MAX_DAMPERS;
use crate::kinematics::{JointVector, DOF};

/// Most rows: the dampers and the joint velocity box (two per joint).
pub const MAX_ROWS: usize = MAX_DAMPERS + 2 * DOF;

/// A constraint is met in z-space within this (the x-space check is the caller's).
const TOLERANCE_Z: f64 = 1e-12;

/// n_p is taken to be in the span of the active normals when |d|² is below this (unit rows:
/// |d| < 1e-8; a nearer-dependent row would make the active set ill-conditioned).
const DEPENDENT_D2: f64 = 1e-16;

/// Why the QP has no answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum QpFail {
    /// H is not positive definite (or not finite).
    NotDefinite,
    /// Row `row` cannot be met together with the active ones.
    Infeasible { row: usize },
    /// The step budget ran out.
    Budget { iterations: usize },
}

/// The minimiser, the steps taken and the active rows.
#[derive(Clone, Copy, Debug)]
pub(super) struct QpSolution {
    pub x: JointVector,
    pub iterations: usize,
    pub active: [usize; DOF],
    pub active_count: usize,
}

/// The rows and the solver's working arrays (no allocation per solve).
#[derive(Clone, Debug)]
pub(super) struct Qp {
    a: [JointVector; MAX_ROWS],
    b: [f64; MAX_ROWS],
    rows: usize,
    n: [JointVector; MAX_ROWS],
    c: [f64; MAX_ROWS],
}

impl Qp {
    pub fn new() -> Qp {
        Qp {
            a: [JointVector::zeros(); MAX_ROWS],
            b: [0.0; MAX_ROWS],
            rows: 0,
            n: [JointVector::zeros(); MAX_ROWS],
            c: [0.0; MAX_ROWS],
        }
    }

    pub fn clear(&mut self) {
        self.rows = 0;
    }

    /// Adds `a x <= b` (at most [`MAX_ROWS`]; `a` non-zero).
    pub fn push(&mut self, a: &JointVector, b: f64) {
        debug_assert!(self.rows < MAX_ROWS);
        self.a[self.rows] = *a;
        self.b[self.rows] = b;
        self.rows += 1;
    }

    /// Largest violation `(a_i x - b_i) / |a_i|` over the rows (0 when all are met; NaN at
    /// the first row that is not a number) and its row.
    pub fn worst_violation(&self, x: &JointVector) -> (f64, usize) {
        let mut worst = (0.0, 0);
        for i in 0..self.rows {
            let v = (self.a[i].dot(x) - self.b[i]) / self.a[i].norm();
            if v.is_nan() {
                return (v, i);
            }
            if v > worst.0 {
                worst = (v, i);
            }
        }
        worst
    }

    /// The minimiser of `(x - x0)ᵀ H (x - x0)` over the rows (module doc), within `budget` steps.
    pub fn solve(&mut self, h: &Matrix6<f64>, x0: &JointVector, budget: usize) -> Result<QpSolution, QpFail> {
        let chol = Cholesky::new(*h).ok_or(QpFail::NotDefinite)?;
        let l = chol.l();
        for i in 0..self.rows {
            let mut m = self.a[i];
            if !l.solve_lower_triangular_mut(&mut m) {
                return Err(QpFail::NotDefinite);
            }
            let norm = m.norm();
            self.n[i] = m / norm;
            self.c[i] = (self.b[i] - self.a[i].dot(x0)) / norm;
        }
        let mut set = ActiveSet::default();
        let mut z = JointVector::zeros();
        let mut iterations = 0;
        while let Some(p) = self.most_violated(&z, &set) {
            let mut u_p = 0.0;
            loop {
                iterations += 1;
                if iterations > budget {
                    return Err(QpFail::Budget { iterations: budget });
                }
                let n_p = self.n[p];
                let (d, r) = set.directions(&self.n, &n_p);
                let drop = set.first_to_zero(&r);
                let d2 = d.norm_squared();
                if d2 <= DEPENDENT_D2 {
                    let Some((k, t)) = drop else {
                        return Err(QpFail::Infeasible { row: p });
                    };
                    set.step(&r, t);
                    u_p += t;
                    set.remove(k);
                    continue;
                }
                let full = (n_p.dot(&z) - self.c[p]) / d2;
                match drop {
                    Some((k, t)) if t < full => {
                        z -= t * d;
                        set.step(&r, t);
                        u_p += t;
                        set.remove(k);
                    }
                    _ => {
                        z -= full * d;
                        set.step(&r, full);
                        set.add(p, u_p + full);
                        break;
                    }
                }
            }
        }
        // x = x0 + L⁻ᵀ z.
        let mut y = z;
        if !l.tr_solve_lower_triangular_mut(&mut y) {
            return Err(QpFail::NotDefinite);
        }
        Ok(QpSolution { x: x0 + y, iterations, active: set.rows, active_count: set.count })
    }

    /// The most violated inactive row beyond [`TOLERANCE_Z`].
    fn most_violated(&self, z: &JointVector, set: &ActiveSet) -> Option<usize> {
        let mut best = (TOLERANCE_Z, None);
        for i in 0..self.rows {
            let s = self.n[i].dot(z) - self.c[i];
            if s > best.0 && !set.rows[..set.count].contains(&i) {
                best = (s, Some(i));
            }
        }
        best.1
    }
}

/// The active rows and their multipliers.
#[derive(Clone, Copy, Debug, Default)]
struct ActiveSet {
    rows: [usize; DOF],
    u: [f64; DOF],
    count: usize,
}

impl ActiveSet {
    /// `(d, r)`: the part of `n_p` orthogonal to the active normals and its coefficients on
    /// them (`n_p = d + Σ r_j n_j`), by a modified Gram-Schmidt QR of the active normals.
    fn directions(&self, n: &[JointVector; MAX_ROWS], n_p: &JointVector) -> (JointVector, [f64; DOF]) {
        let k = self.count;
        let mut q = [JointVector::zeros(); DOF];
        let mut r_mat = [[0.0; DOF]; DOF];
        for j in 0..k {
            let mut v = n[self.rows[j]];
            for i in 0..j {
                r_mat[i][j] = q[i].dot(&v);
                v -= r_mat[i][j] * q[i];
            }
            r_mat[j][j] = v.norm();
            q[j] = v / r_mat[j][j];
        }
        let mut d = *n_p;
        let mut w = [0.0; DOF];
        for j in 0..k {
            w[j] = q[j].dot(&d);
            d -= w[j] * q[j];
        }
        // R r = w, back substitution.
        let mut r = [0.0; DOF];
        for j in (0..k).rev() {
            let mut s = w[j];
            for i in j + 1..k {
                s -= r_mat[j][i] * r[i];
            }
            r[j] = s / r_mat[j][j];
        }
        (d, r)
    }

    /// The active row whose multiplier reaches zero first along `u - t r` (`r_j > 0`), and t.
    fn first_to_zero(&self, r: &[f64; DOF]) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for j in 0..self.count {
            if r[j] > 0.0 {
                let t = (self.u[j] / r[j]).max(0.0);
                match best {
                    Some((_, b)) if b <= t => {}
                    _ => best = Some((j, t)),
                }
            }
        }
        best
    }

    fn step(&mut self, r: &[f64; DOF], t: f64) {
        for j in 0..self.count {
            self.u[j] -= t * r[j];
        }
    }

    fn remove(&mut self, k: usize) {
        for j in k..self.count - 1 {
            self.rows[j] = self.rows[j + 1];
            self.u[j] = self.u[j + 1];
        }
        self.count -= 1;
    }

    fn add(&mut self, row: usize, u: f64) {
        self.rows[self.count] = row;
        self.u[self.count] = u;
        self.count += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(i: usize) -> JointVector {
        JointVector::from_fn(|k, _| if k == i { 1.0 } else { 0.0 })
    }

    #[test]
    fn the_unconstrained_minimum_stands_when_no_row_is_violated() {
        let mut qp = Qp::new();
        qp.push(&e(0), 1.0);
        let x0 = JointVector::new(0.5, 0.0, 0.0, 0.0, 0.0, 0.0);
        let s = qp.solve(&Matrix6::identity(), &x0, 10).unwrap();
        assert_eq!((s.x, s.iterations, s.active_count), (x0, 0, 0));
    }

    #[test]
    fn a_box_clips_and_a_coupled_row_projects_in_the_metric() {
        let mut qp = Qp::new();
        for i in 0..DOF {
            qp.push(&e(i), 1.0);
            qp.push(&-e(i), 1.0);
        }
        let x0 = JointVector::new(2.0, -3.0, 0.5, 0.0, 0.0, 0.0);
        let s = qp.solve(&Matrix6::identity(), &x0, 50).unwrap();
        assert!((s.x - JointVector::new(1.0, -1.0, 0.5, 0.0, 0.0, 0.0)).norm() < 1e-12, "{}", s.x);
        assert_eq!(s.active_count, 2);
        // x0 + x1 <= 0 from x0 = (1, 1): the Euclidean projection (0, 0).
        let mut qp = Qp::new();
        qp.push(&(e(0) + e(1)), 0.0);
        let s = qp.solve(&Matrix6::identity(), &(e(0) + e(1)), 10).unwrap();
        assert!(s.x.norm() < 1e-12, "{}", s.x);
        // With H = diag(4, 1, ..): the cheaper joint moves more, 4 x0' = x1' = multiplier.
        let mut h = Matrix6::identity();
        h[(0, 0)] = 4.0;
        let s = qp.solve(&h, &(e(0) + e(1)), 10).unwrap();
        assert!((s.x[0] - 0.6).abs() < 1e-12 && (s.x[1] + 0.6).abs() < 1e-12, "{}", s.x);
    }

    #[test]
    fn contradicting_rows_are_infeasible_and_the_budget_is_kept() {
        let mut qp = Qp::new();
        qp.push(&e(0), -1.0);
        qp.push(&-e(0), -1.0);
        assert!(matches!(qp.solve(&Matrix6::identity(), &JointVector::zeros(), 10), Err(QpFail::Infeasible { .. })));
        let mut qp = Qp::new();
        qp.push(&e(0), -1.0);
        qp.push(&e(1), -1.0);
        assert_eq!(
            qp.solve(&Matrix6::identity(), &JointVector::zeros(), 1).unwrap_err(),
            QpFail::Budget { iterations: 1 }
        );
        assert_eq!(qp.solve(&Matrix6::zeros(), &JointVector::zeros(), 1).unwrap_err(), QpFail::NotDefinite);
    }

    #[test]
    fn a_row_that_is_not_a_number_is_the_worst() {
        let mut qp = Qp::new();
        qp.push(&e(0), 1.0);
        qp.push(&e(1), f64::NAN);
        qp.push(&e(2), -5.0);
        let (v, row) = qp.worst_violation(&JointVector::zeros());
        assert!(v.is_nan() && row == 1);
        qp.rows = 1;
        qp.push(&e(2), -5.0);
        assert_eq!(qp.worst_violation(&JointVector::zeros()), (5.0, 1));
    }
}
