//! Reactive avoidance by velocity dampers (library only; no tracker mode uses it yet): the
//! joint velocity of the DLS law, changed only as far as keeping every link from approaching
//! an obstacle too fast requires.
//!
//! # The damper (Faverjon & Tournassoud, ICRA 1987; Haviland & Corke, NEO, RA-L 2021)
//! For a link capsule and an obstacle (a sphere or a shape) at clearance d (capsule surface to
//! obstacle surface, m) below the influence distance d_i, with n the unit vector from the
//! obstacle's nearest point to the link's nearest point x (the direction in which d grows:
//! [`segment_nearest`] for a sphere, [`Obstacle::nearest_on_capsule`] for a shape), the
//! clearance changes at `ḋ = nᵀ (J_p(q) q̇ - v_obs)` (J_p: the linear Jacobian of the point x,
//! [`ArmModel::capsule_point_torque`] gives the row `nᵀ J_p`; v_obs: the obstacle's velocity).
//! NEO's damper `ḋ >= -ξ (d - d_s) / (d_i - d_s)` becomes the row
//!
//! ```text
//!     -nᵀ J_p q̇  <=  ξ (d - d_s) / (d_i - d_s) - nᵀ v_obs                    (1)
//! ```
//!
//! ξ ([`DamperConfig::gain_m_s`], m/s) is the approach speed allowed at d_i; it falls linearly
//! to 0 at the stop distance d_s, below which the link must move away. d decays at most as
//! `e^(-t/T)` towards d_s, `T = (d_i - d_s) / ξ` (93 ms with the defaults): the link never
//! reaches d_s while the dampers hold (in continuous time; over a 25 ms period the clearance
//! departs from the linear rate at second order: in `core/tests/dik_dampers.rs`'s 2 s crossings
//! at 40 Hz the arm comes no closer than 7.23 mm with d_s 7 mm). A pair whose row `nᵀ J_p`
//! vanishes (no joint moves the link along n) gets no row: nothing the joints do changes ḋ.
//!
//! # The QP
//! ```text
//!     min  |J q̇ - ẋ_d|² + λ² |q̇|²   =  (q̇ - q̇_dls)ᵀ H (q̇ - q̇_dls) + const,  H = JᵀJ + λ² I
//!     s.t. every damper (1), q̇_lo <= q̇ <= q̇_hi                                 (2)
//! ```
//! the DLS objective (eq. 19) with the tracker's damping λ; its unconstrained minimum is the
//! DLS step q̇_dls = Jᵀ(JJᵀ + λ²I)⁻¹ ẋ_d ([`DamperTask::dls`]), or the step the caller already
//! has (the refined DLS, [`DamperTask::around`]) in the same metric. With the full-pose 6-DOF
//! task there is no null space: the task gives way only as far as the rows force (the slack is
//! the least-squares objective itself; no slack variable is needed). The box is the joint
//! limiter's ([`VelocityBox::of_limiter`]: velocity limits and the position limits' braking
//! over the period). Where the target lies outside the box, the QP clips it in the metric H
//! (the task's error is what is kept small), not by the limiter's uniform scaling (which keeps
//! the direction): the answer is within the box and is sent as it is, not limited again.
//!
//! # The solver
//! 6 variables and at most [`MAX_DAMPERS`] + 12 rows (at most 6 of them active at the answer):
//! a dense dual active-set method (Goldfarb-Idnani, `damper/qp.rs`) on fixed-size arrays held in
//! [`Dampers`], no allocation per solve, at most [`DamperConfig::max_iterations`] steps
//! (`benches/dampers.rs`: 2-15 µs a solve with up to 32 rows on this machine). The Rust QP crates do not fit a 40 Hz loop
//! here: Clarabel (interior point) builds CSC matrices in `Vec`s and must rebuild its KKT
//! structure whenever the number of rows changes (every cycle the dampers come and go); OSQP
//! (`osqp-sys`) builds its C library with cmake. The answer is checked against every row
//! afterwards: each met within 1e-9 (the row's violation over its norm, rad/s) or the solve
//! fails ([`DamperFail`]): the caller falls back to the halt rule for that cycle.

use nalgebra::{Matrix6, Vector3};
use thiserror::Error;

use crate::arm::limits::JointLimiter;
use crate::arm::model::{ArmModel, ArmState, DEFAULT_MIN_CLEARANCE_M};
use crate::arm::shape::Obstacle;
use crate::arm::sphere::{segment_nearest, Sphere};
use crate::kinematics::{damped_least_squares, DlsError, Jacobian, JointVector, DOF};

mod qp;

use qp::{Qp, QpFail};

/// Most damper rows a solve keeps (the closest pairs; [`DamperStep::dropped`] says how many
/// more were within d_i).
pub const MAX_DAMPERS: usize = 32;

/// Default influence distance d_i (m): a tabletop arm (NEO's 0.3 m suits a Panda's reach).
pub const DEFAULT_INFLUENCE_M: f64 = 0.10;

/// Default stop distance above the margin (m): d_s = margin + this.
pub const DEFAULT_STOP_ABOVE_MARGIN_M: f64 = 0.002;

/// Default ξ (m/s): NEO's gain.
pub const DEFAULT_GAIN_M_S: f64 = 1.0;

/// Default step budget of one solve (`benches/dampers.rs`: 32 rows built, 3 steps).
pub const DEFAULT_MAX_ITERATIONS: usize = 200;

/// A row counts as met within this (its violation over its norm, rad/s).
pub const FEASIBILITY_TOLERANCE: f64 = 1e-9;

/// The dampers' parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DamperConfig {
    /// d_i (m), > `stop_m`: pairs closer than this get a damper.
    pub influence_m: f64,
    /// d_s (m), >= 0: the clearance a link may approach at most (asymptotically).
    pub stop_m: f64,
    /// ξ (m/s), > 0: the approach speed allowed at d_i.
    pub gain_m_s: f64,
    /// Step budget of one solve, >= 1.
    pub max_iterations: usize,
}

impl DamperConfig {
    /// The defaults with d_s = `margin_m` + [`DEFAULT_STOP_ABOVE_MARGIN_M`] (the guard's margin).
    pub fn with_margin(margin_m: f64) -> DamperConfig {
        DamperConfig {
            influence_m: DEFAULT_INFLUENCE_M,
            stop_m: margin_m + DEFAULT_STOP_ABOVE_MARGIN_M,
            gain_m_s: DEFAULT_GAIN_M_S,
            max_iterations: DEFAULT_MAX_ITERATIONS,
        }
    }

    /// Each field finite and in range; the error names the first one that is not.
    pub fn validate(&self) -> Result<(), DamperConfigError> {
        if !(self.stop_m.is_finite() && self.stop_m >= 0.0) {
            return Err(DamperConfigError::Stop { stop_m: self.stop_m });
        }
        if !(self.influence_m.is_finite() && self.influence_m > self.stop_m) {
            return Err(DamperConfigError::Influence { influence_m: self.influence_m, stop_m: self.stop_m });
        }
        if !(self.gain_m_s.is_finite() && self.gain_m_s > 0.0) {
            return Err(DamperConfigError::Gain { gain_m_s: self.gain_m_s });
        }
        if self.max_iterations == 0 {
            return Err(DamperConfigError::MaxIterations);
        }
        Ok(())
    }
}

impl Default for DamperConfig {
    /// [`DamperConfig::with_margin`] of the scene's default margin ([`DEFAULT_MIN_CLEARANCE_M`]).
    fn default() -> Self {
        DamperConfig::with_margin(DEFAULT_MIN_CLEARANCE_M)
    }
}

/// A [`DamperConfig`] field out of range; the message starts with the field's name.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
pub enum DamperConfigError {
    #[error("stop_m {stop_m} must be finite and >= 0 (m)")]
    Stop { stop_m: f64 },
    #[error("influence_m {influence_m} must be finite and > stop_m {stop_m} (m)")]
    Influence { influence_m: f64, stop_m: f64 },
    #[error("gain_m_s {gain_m_s} must be finite and > 0 (m/s)")]
    Gain { gain_m_s: f64 },
    #[error("max_iterations must be >= 1")]
    MaxIterations,
}

/// The task of one cycle: the Jacobian at the predicted joints, the damping λ and the
/// unconstrained step the QP stays nearest to in the metric `H = JᵀJ + λ² I`.
#[derive(Clone, Copy, Debug)]
pub struct DamperTask<'a> {
    pub jacobian: &'a Jacobian,
    /// λ (> 0: H positive definite at a singularity too).
    pub damping: f64,
    pub qdot_target_rad_s: JointVector,
}

impl<'a> DamperTask<'a> {
    /// The DLS objective exactly (module doc, eq. 2): the target is `Jᵀ(JJᵀ + λ²I)⁻¹ ẋ_d`.
    pub fn dls(jacobian: &'a Jacobian, damping: f64, twist: &nalgebra::Vector6<f64>) -> Result<Self, DlsError> {
        let qdot_target_rad_s = damped_least_squares(jacobian, damping, twist)?;
        Ok(DamperTask { jacobian, damping, qdot_target_rad_s })
    }

    /// Around a step the caller computed (e.g. the tracker's refined DLS), in the same metric.
    pub fn around(jacobian: &'a Jacobian, damping: f64, qdot_rad_s: &JointVector) -> Self {
        DamperTask { jacobian, damping, qdot_target_rad_s: *qdot_rad_s }
    }
}

/// The joint velocity box `lo <= q̇ <= hi` (rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityBox {
    pub lo_rad_s: JointVector,
    pub hi_rad_s: JointVector,
}

impl VelocityBox {
    /// What `limiter` lets each joint do alone over a step of `dt_s` from the commanded `q_rad`:
    /// its velocity limit, and towards a position limit the braking speed (the limiter's own
    /// rule, [`JointLimiter::limit`], asked per joint and direction). Contains 0.
    pub fn of_limiter(limiter: &JointLimiter, q_rad: &JointVector, dt_s: f64) -> VelocityBox {
        let v = limiter.velocity_limits_rad_s();
        let mut lo_rad_s = JointVector::zeros();
        let mut hi_rad_s = JointVector::zeros();
        for i in 0..DOF {
            let mut probe = JointVector::zeros();
            probe[i] = v[i];
            hi_rad_s[i] = limiter.limit(q_rad, &probe, dt_s).qdot_rad_s[i];
            probe[i] = -v[i];
            lo_rad_s[i] = limiter.limit(q_rad, &probe, dt_s).qdot_rad_s[i];
        }
        VelocityBox { lo_rad_s, hi_rad_s }
    }

    /// The box narrowed to what `limiter`'s acceleration limits allow from the last command's
    /// velocity `prev_qdot_rad_s` over `dt_s` ([`JointLimiter::limit_smooth`]'s box): the QP's
    /// answer is then one the limiter sends unchanged, so its dampers hold for what is sent. A
    /// joint whose two boxes do not meet keeps the point of its box nearest the reachable speed.
    pub fn within_acceleration(
        mut self,
        limiter: &JointLimiter,
        prev_qdot_rad_s: &JointVector,
        dt_s: f64,
    ) -> VelocityBox {
        let a = limiter.accel_limits_rad_s2();
        for i in 0..DOF {
            let p = if prev_qdot_rad_s[i].is_finite() { prev_qdot_rad_s[i] } else { 0.0 };
            let h = a[i] * dt_s.max(0.0);
            let (lo, hi) = ((p - h).max(self.lo_rad_s[i]), (p + h).min(self.hi_rad_s[i]));
            if lo <= hi {
                (self.lo_rad_s[i], self.hi_rad_s[i]) = (lo, hi);
            } else {
                let v = p.clamp(self.lo_rad_s[i], self.hi_rad_s[i]);
                (self.lo_rad_s[i], self.hi_rad_s[i]) = (v, v);
            }
        }
        self
    }
}

/// The obstacles of one cycle, indexed as the guard indexes them: the spheres, then the shapes
/// (`spheres.len() + k` is shape k).
#[derive(Clone, Copy, Debug)]
pub struct DamperObstacles<'a> {
    pub spheres: &'a [Sphere],
    pub shapes: &'a [Obstacle],
}

/// One damper row (module doc, eq. 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Damper {
    /// The capsule (model index) and the obstacle (spheres, then shapes).
    pub link: usize,
    pub obstacle: usize,
    /// d (m).
    pub clearance_m: f64,
    /// n: from the obstacle to the link (unit).
    pub away: Vector3<f64>,
    /// `nᵀ J_p`: ḋ = row · q̇ - nᵀ v_obs.
    pub row: JointVector,
    /// The least ḋ allowed, `-ξ (d - d_s) / (d_i - d_s)` (m/s).
    pub min_rate_m_s: f64,
    /// `nᵀ v_obs` (m/s).
    pub obstacle_rate_m_s: f64,
}

impl Damper {
    /// ḋ (m/s) at joint velocity `qdot_rad_s`.
    pub fn rate_m_s(&self, qdot_rad_s: &JointVector) -> f64 {
        self.row.dot(qdot_rad_s) - self.obstacle_rate_m_s
    }
}

/// The nearest pair within d_i: capsule, obstacle, clearance (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DamperNearest {
    pub link: usize,
    pub obstacle: usize,
    pub clearance_m: f64,
}

/// A solved cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DamperStep {
    /// The joint velocity (rad/s): every damper and the box met within [`FEASIBILITY_TOLERANCE`].
    pub qdot_rad_s: JointVector,
    /// Rows at their bound at the answer (dampers and box).
    pub active: usize,
    /// Of them, dampers.
    pub active_dampers: usize,
    /// Damper rows built (at most [`MAX_DAMPERS`]).
    pub count: usize,
    /// Pairs within d_i, those of links no joint moves along n included.
    pub within_influence: usize,
    /// Pairs within d_i left without a row because [`MAX_DAMPERS`] closer ones were kept.
    pub dropped: usize,
    pub nearest: Option<DamperNearest>,
    /// QP steps taken.
    pub iterations: usize,
}

/// Why a cycle has no damped step: the caller halts for that cycle.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
pub enum DamperFail {
    #[error(
        "the damper QP ran out of its budget of {iterations} steps (worst row violated by {worst_violation:.3e} rad/s)"
    )]
    Budget { iterations: usize, worst_violation: f64 },
    /// The box and the dampers cannot all be met; `row`: the one found contradicting those
    /// active when the solve stopped.
    #[error("the dampers and the joint velocity box cannot all be met ({row} contradicts the rows at their bound)")]
    Infeasible { row: DamperRow },
    /// The Jacobian, the damping, the target, the box or a near obstacle's velocity is not
    /// finite, the damping is not > 0, or the box has lo > hi.
    #[error("bad damper input: {0}")]
    Input(&'static str),
}

/// A row of the QP (2): a damper ([`Dampers::dampers`] index) or a side of the joint velocity box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DamperRow {
    Damper(usize),
    /// `q̇_j <= q̇_hi,j` (joint index).
    Upper(usize),
    /// `q̇_j >= q̇_lo,j`.
    Lower(usize),
}

impl DamperRow {
    /// Row `row` of a QP with `dampers` damper rows, then two box rows per joint (upper, lower).
    fn of(row: usize, dampers: usize) -> DamperRow {
        match row.checked_sub(dampers) {
            None => DamperRow::Damper(row),
            Some(k) if k % 2 == 0 => DamperRow::Upper(k / 2),
            Some(k) => DamperRow::Lower(k / 2),
        }
    }
}

impl std::fmt::Display for DamperRow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DamperRow::Damper(k) => write!(f, "damper {k}"),
            DamperRow::Upper(j) => write!(f, "joint {j}'s upper velocity bound"),
            DamperRow::Lower(j) => write!(f, "joint {j}'s lower velocity bound"),
        }
    }
}

/// The dampers' configuration and buffers: one [`Dampers::solve`] per cycle, no allocation.
#[derive(Clone, Debug)]
pub struct Dampers {
    config: DamperConfig,
    dampers: [Damper; MAX_DAMPERS],
    count: usize,
    qp: Qp,
}

impl Dampers {
    pub fn new(config: DamperConfig) -> Result<Dampers, DamperConfigError> {
        config.validate()?;
        let none = Damper {
            link: 0,
            obstacle: 0,
            clearance_m: f64::INFINITY,
            away: Vector3::zeros(),
            row: JointVector::zeros(),
            min_rate_m_s: 0.0,
            obstacle_rate_m_s: 0.0,
        };
        Ok(Dampers { config, dampers: [none; MAX_DAMPERS], count: 0, qp: Qp::new() })
    }

    pub fn config(&self) -> &DamperConfig {
        &self.config
    }

    /// The damper rows of the last solve (in no particular order).
    pub fn dampers(&self) -> &[Damper] {
        &self.dampers[..self.count]
    }

    /// The damped joint velocity at the predicted joints `q_rad` (module doc): the dampers of
    /// every capsule of `model` against every obstacle within d_i, `velocity_of(i)` obstacle
    /// i's velocity (m/s, planning frame; the guard's `obstacle_motion(i).velocity_m_s`), the
    /// QP (2) around `task` in `bounds`. No allocation.
    pub fn solve(
        &mut self,
        model: &ArmModel,
        q_rad: &JointVector,
        task: &DamperTask<'_>,
        bounds: &VelocityBox,
        obstacles: &DamperObstacles<'_>,
        velocity_of: impl Fn(usize) -> Vector3<f64>,
    ) -> Result<DamperStep, DamperFail> {
        check_input(task, bounds)?;
        let (within_influence, dropped, nearest) = self.build(model, q_rad, obstacles, velocity_of);
        if !self.dampers[..self.count].iter().all(|d| d.obstacle_rate_m_s.is_finite()) {
            return Err(DamperFail::Input("an obstacle's velocity is not finite"));
        }
        self.qp.clear();
        for d in &self.dampers[..self.count] {
            self.qp.push(&-d.row, -d.min_rate_m_s - d.obstacle_rate_m_s);
        }
        for i in 0..DOF {
            let mut e = JointVector::zeros();
            e[i] = 1.0;
            self.qp.push(&e, bounds.hi_rad_s[i]);
            self.qp.push(&-e, -bounds.lo_rad_s[i]);
        }
        let j = task.jacobian;
        let h: Matrix6<f64> = j.transpose() * j + Matrix6::identity() * (task.damping * task.damping);
        let count = self.count;
        let solution = self.qp.solve(&h, &task.qdot_target_rad_s, self.config.max_iterations).map_err(|e| match e {
            QpFail::NotDefinite => DamperFail::Input("JᵀJ + λ²I is not positive definite"),
            QpFail::Infeasible { row } => DamperFail::Infeasible { row: DamperRow::of(row, count) },
            QpFail::Budget { iterations } => {
                DamperFail::Budget { iterations, worst_violation: self.qp.worst_violation(&task.qdot_target_rad_s).0 }
            }
        })?;
        let (worst, _) = self.qp.worst_violation(&solution.x);
        if !(worst <= FEASIBILITY_TOLERANCE) {
            return Err(DamperFail::Budget { iterations: solution.iterations, worst_violation: worst });
        }
        let active = &solution.active[..solution.active_count];
        Ok(DamperStep {
            qdot_rad_s: solution.x,
            active: solution.active_count,
            active_dampers: active.iter().filter(|&&r| r < count).count(),
            count,
            within_influence,
            dropped,
            nearest,
            iterations: solution.iterations,
        })
    }

    /// The damper rows at `q_rad` (the closest [`MAX_DAMPERS`] movable pairs within d_i):
    /// `(pairs within d_i, pairs dropped over MAX_DAMPERS, the nearest of them)`.
    fn build(
        &mut self,
        model: &ArmModel,
        q_rad: &JointVector,
        obstacles: &DamperObstacles<'_>,
        velocity_of: impl Fn(usize) -> Vector3<f64>,
    ) -> (usize, usize, Option<DamperNearest>) {
        self.count = 0;
        let state = model.state(q_rad);
        let d_i = self.config.influence_m;
        let mut within = (0, 0);
        let mut nearest: Option<DamperNearest> = None;
        let spheres = obstacles.spheres.len();
        for link in 0..model.capsule_count() {
            let (a, b) = state.capsule(link);
            let r = model.radii_m()[link];
            let on_base = model.first_joint_links().any(|k| k == link);
            for (j, sphere) in obstacles.spheres.iter().enumerate() {
                let near = segment_nearest(&a, &b, sphere, r);
                if near.clearance_m < d_i {
                    let pair = Pair { link, obstacle: j, t: near.t, clearance_m: near.clearance_m, away: near.away };
                    self.consider(model, &state, &pair, &velocity_of, &mut within, &mut nearest);
                }
            }
            for (k, shape) in obstacles.shapes.iter().enumerate() {
                if (on_base && shape.under_base) || shape.bound_clearance(&a, &b, r) >= d_i {
                    continue;
                }
                if shape.capsule_clearance_below(&a, &b, r, d_i) >= d_i {
                    continue;
                }
                let (t, clearance_m, away) = shape.nearest_on_capsule(&a, &b, r);
                if clearance_m < d_i {
                    let pair = Pair { link, obstacle: spheres + k, t, clearance_m, away };
                    self.consider(model, &state, &pair, &velocity_of, &mut within, &mut nearest);
                }
            }
        }
        (within.0, within.1, nearest)
    }

    /// Counts the pair within d_i (`within`: pairs, dropped ones) and keeps its damper when its link moves and it is among the
    /// closest [`MAX_DAMPERS`].
    fn consider(
        &mut self,
        model: &ArmModel,
        state: &ArmState,
        pair: &Pair,
        velocity_of: &impl Fn(usize) -> Vector3<f64>,
        within: &mut (usize, usize),
        nearest: &mut Option<DamperNearest>,
    ) {
        within.0 += 1;
        if nearest.map_or(true, |n| pair.clearance_m < n.clearance_m) {
            *nearest = Some(DamperNearest { link: pair.link, obstacle: pair.obstacle, clearance_m: pair.clearance_m });
        }
        let row = model.capsule_point_torque(state, pair.link, pair.t, &pair.away);
        if pair.away == Vector3::zeros() || row.norm() < IMMOVABLE_ROW {
            return;
        }
        let c = &self.config;
        let damper = Damper {
            link: pair.link,
            obstacle: pair.obstacle,
            clearance_m: pair.clearance_m,
            away: pair.away,
            row,
            min_rate_m_s: -c.gain_m_s * (pair.clearance_m - c.stop_m) / (c.influence_m - c.stop_m),
            obstacle_rate_m_s: pair.away.dot(&velocity_of(pair.obstacle)),
        };
        if self.count < MAX_DAMPERS {
            self.dampers[self.count] = damper;
            self.count += 1;
            return;
        }
        let (far, far_d) = self.dampers.iter().enumerate().fold((0, f64::NEG_INFINITY), |best, (i, d)| {
            if d.clearance_m > best.1 {
                (i, d.clearance_m)
            } else {
                best
            }
        });
        within.1 += 1;
        if pair.clearance_m < far_d {
            self.dampers[far] = damper;
        }
    }
}

/// A row `nᵀ J_p` shorter than this (m/rad) belongs to a link no joint moves along n.
const IMMOVABLE_ROW: f64 = 1e-9;

/// A capsule-obstacle pair within d_i: where on the capsule's axis (t) and n.
struct Pair {
    link: usize,
    obstacle: usize,
    t: f64,
    clearance_m: f64,
    away: Vector3<f64>,
}

/// The solve's inputs finite, λ > 0 and every box lo <= hi.
fn check_input(task: &DamperTask<'_>, bounds: &VelocityBox) -> Result<(), DamperFail> {
    if !task.jacobian.iter().all(|v| v.is_finite()) {
        return Err(DamperFail::Input("the Jacobian is not finite"));
    }
    if !(task.damping.is_finite() && task.damping > 0.0) {
        return Err(DamperFail::Input("the damping must be finite and > 0"));
    }
    if !task.qdot_target_rad_s.iter().all(|v| v.is_finite()) {
        return Err(DamperFail::Input("the target joint velocity is not finite"));
    }
    if !(bounds.lo_rad_s.iter().chain(bounds.hi_rad_s.iter()).all(|v| v.is_finite())) {
        return Err(DamperFail::Input("the velocity box is not finite"));
    }
    if (0..DOF).any(|i| !(bounds.lo_rad_s[i] <= bounds.hi_rad_s[i])) {
        return Err(DamperFail::Input("the velocity box has lo > hi"));
    }
    Ok(())
}
