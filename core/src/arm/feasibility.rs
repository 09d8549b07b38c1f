//! The feasibility pass: the whole reference checked before anything moves.
//!
//! Every sample of the reference (every 25 ms, not only the data-file points) must have an IK
//! solution ([`crate::kinematics::ik`]) with its desired tool orientation (the reference's
//! orientation track R_d(t_k) when the data file has roll/pitch/yaw columns, else the held
//! R_d), inside the joint limits less the loop's margin ([`JointLimiter::usable_range_rad`]),
//! on ONE continuous joint path from the arm's configuration: sample k is solved from sample
//! k-1's solution with no restart, and a solution more than
//! [`FeasibilityOptions::max_joint_step_rad`] away from the previous one is not accepted as is:
//! the step is halved (in task space: the position halfway, the orientation slerped halfway,
//! as [`crate::reference`] interpolates them) until every piece is
//! continuous, up to [`FeasibilityOptions::max_bisections`] times. A step that stays a jump at
//! the finest split is a branch flip (elbow, wrist or shoulder changing side), which the
//! closed-loop DIK cannot follow; a step whose target has no solution there is out of reach or
//! past a joint limit; a solution where the smallest singular value of the Jacobian is below
//! the loop's halt threshold ([`FeasibilityOptions::singularity_halt`], `~singularity_halt`),
//! or a step between two samples across which det J changes sign (the joint path crosses a
//! singularity, σ = 0, between them), is a singularity the loop stops at (HALT_FOR_SINGULARITY)
//! and never leaves ([`Problem`]). The refusal names the sample's data-file line
//! ([`crate::reference::SampleSource`]), its time and the joint. The joint ranges and the σ
//! threshold are [`super::validity::JointRules::tracker`]'s: the one definition of what the
//! arm can do, which the whole-arm planner keeps too (padded). The joint ranges hold at the
//! samples, where the arm is commanded; the halfway poses of a bisection only keep the path
//! continuous (between two samples the controller interpolates the joint commands, inside the
//! box of the two).
//!
//! Timing (a warning, not a refusal: the loop's velocity scaling keeps the limits,
//! [`super::limits`]): a step of Δt = `period` between samples k-1 and k needs joint speeds
//! `|Δq_i| / Δt`; where the largest ratio to the limit in use `r_k = max_i |Δq_i| / (v_i Δt)`
//! exceeds 1 the step takes `r_k Δt` instead, so the arm arrives
//! `Σ_k max(0, r_k - 1) Δt` later than planned ([`Feasibility::delay_s`]).
//!
//! A joint path that passes is a `Vec` of one `JointVector` a sample; the solves themselves use
//! fixed-size types only.

use nalgebra::{Matrix3, Rotation3, Translation3, Vector3};

use super::limits::JointLimiter;
use super::validity::{lost_direction_joints, Invalid, JointRules};
use crate::kinematics::{ik, rotation_vector, Chain, IkError, IkOptions, JointVector, Pose, DOF};
use crate::reference::{Reference, SampleSource};

/// The arm a reference is checked or followed on, as the loop sees it: what [`check`],
/// [`preflight`], the re-timing and the trajectory computed ahead all take.
#[derive(Clone, Copy, Debug)]
pub struct ArmSetup<'a> {
    /// The kinematic chain (URDF joints, base frame, m and rad).
    pub chain: &'a Chain,
    /// The orientation R_d (base frame) held where the reference has no orientation track;
    /// with a track, the track's R_d(t) is followed instead.
    pub rotation_desired: &'a Matrix3<f64>,
    /// The loop's joint limits, their margin (rad) and velocity limits (rad/s).
    pub limiter: &'a JointLimiter,
}

impl<'a> ArmSetup<'a> {
    /// The setup of `chain` holding `rotation_desired` (R_d, base frame) within `limiter`.
    pub fn new(chain: &'a Chain, rotation_desired: &'a Matrix3<f64>, limiter: &'a JointLimiter) -> Self {
        ArmSetup { chain, rotation_desired, limiter }
    }
}

/// Settings of [`check`].
#[derive(Clone, Debug, PartialEq)]
pub struct FeasibilityOptions {
    /// Largest change of any joint (rad) between two solves that still counts as the same,
    /// continuous joint path. A normal step of the MotoMINI between samples is ~0.01 rad.
    pub max_joint_step_rad: f64,
    /// A step with a larger change is split in halves up to this many times (2^n pieces).
    pub max_bisections: usize,
    /// The IK settings of every solve (tolerances, iterations). `restarts` is used for the
    /// first sample only (the start may be far from the seed); later solves use none.
    pub ik: IkOptions,
    /// The loop's halt threshold on the smallest singular value σ of the Jacobian
    /// ([`super::singularity::SingularityRule::halt`]): a joint path with σ below it is refused. 0: not checked.
    pub singularity_halt: f64,
}

impl Default for FeasibilityOptions {
    fn default() -> Self {
        FeasibilityOptions {
            max_joint_step_rad: 0.25,
            max_bisections: 8,
            ik: IkOptions::default(),
            singularity_halt: super::singularity::SingularityRule::default().halt,
        }
    }
}

/// What is wrong at the refused sample.
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    /// Beyond the sphere any configuration reaches (m from the first joint's origin).
    OutOfReach { distance_m: f64, reach_m: f64 },
    /// The continuous joint path needs `joint` past its limit (rad), less `margin_rad`.
    JointLimit { joint: usize, limit_rad: f64, upper: bool, margin_rad: f64 },
    /// Reachable only by a jump of `joint` from `from_rad` to `to_rad`: another arm
    /// configuration (a branch flip), not a continuous joint path.
    BranchFlip { joint: usize, from_rad: f64, to_rad: f64 },
    /// No solution within the limits and no joint at a limit to blame (best residuals).
    NoSolution { position_error_m: f64, orientation_error_rad: f64 },
    /// The joint path passes a singularity: σ_min of the Jacobian below the halt threshold;
    /// `joints`: those that move along the lost direction (the right singular vector).
    Singular { sigma: f64, halt: f64, joints: Vec<usize> },
}

/// Why the reference is refused: the first sample the arm cannot follow.
#[derive(Clone, Debug, PartialEq)]
pub struct Infeasible {
    /// Index of the sample and its time t_k (s).
    pub sample: usize,
    pub time_s: f64,
    /// Its data-file line (None if the reference has no path index).
    pub source: Option<SampleSource>,
    /// The sample's desired tool position (m) ...
    pub position_m: Vector3<f64>,
    /// ... and orientation as fixed-axis roll, pitch, yaw (rad, base frame), when the
    /// reference has an orientation track (None: the held orientation).
    pub rpy_rad: Option<Vector3<f64>>,
    pub problem: Problem,
    /// Joint names of the chain, for the message.
    pub joint_names: [String; DOF],
}

impl Infeasible {
    /// The joint the problem is about, if any.
    pub fn joint(&self) -> Option<usize> {
        match self.problem {
            Problem::JointLimit { joint, .. } | Problem::BranchFlip { joint, .. } => Some(joint),
            Problem::Singular { ref joints, .. } => joints.first().copied(),
            _ => None,
        }
    }

    /// The data-file line of the sample (the point it moves towards), if known.
    pub fn line(&self) -> Option<usize> {
        self.source.map(|s| s.to_line)
    }
}

impl std::fmt::Display for Infeasible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(s) = &self.source {
            write!(f, "{s}, ")?;
        }
        let p = &self.position_m;
        write!(
            f,
            "reference sample {} at t = {:.3} s, tool at [{:.4}, {:.4}, {:.4}] m",
            self.sample, self.time_s, p.x, p.y, p.z
        )?;
        match &self.rpy_rad {
            Some(a) => write!(f, ", orientation rpy [{:.4}, {:.4}, {:.4}] rad (the data file's): ", a.x, a.y, a.z)?,
            None => write!(f, ": ")?,
        }
        match &self.problem {
            Problem::OutOfReach { distance_m, reach_m } => write!(
                f,
                "out of the arm's reach ({distance_m:.4} m from the first joint, reach {reach_m:.4} m): no joint reaches it"
            ),
            Problem::JointLimit { joint, limit_rad, upper, margin_rad } => write!(
                f,
                "joint `{}` would have to pass its {} limit {:.4} rad (the loop stops {} rad inside it): out of reach with the tool orientation on this arm configuration",
                self.joint_names[*joint],
                if *upper { "upper" } else { "lower" },
                limit_rad,
                margin_rad
            ),
            Problem::BranchFlip { joint, from_rad, to_rad } => write!(
                f,
                "reachable only by a jump of joint `{}` from {:.3} to {:.3} rad (another arm configuration): not a continuous joint path",
                self.joint_names[*joint], from_rad, to_rad
            ),
            Problem::Singular { sigma, halt, joints } => {
                let joints = joints.iter().map(|&j| format!("`{}`", self.joint_names[j])).collect::<Vec<_>>().join(", ");
                if *sigma == 0.0 {
                    write!(f, "the joint path crosses a singularity since the previous sample (det J changes sign: the smallest singular value passes 0, below the loop's halt threshold {halt}, ~singularity_halt), where the loop stops (HALT_FOR_SINGULARITY) and cannot go on (joints {joints} lose a direction)")
                } else {
                    write!(f, "the joint path passes a singularity: the smallest singular value of the Jacobian is {sigma:.4}, below the loop's halt threshold {halt} (~singularity_halt), where the loop stops (HALT_FOR_SINGULARITY) and cannot go on (joints {joints} lose a direction)")
                }
            }
            Problem::NoSolution { position_error_m, orientation_error_rad } => write!(
                f,
                "no joint configuration within the limits reaches it with the tool orientation (best residuals {:.2} mm, {:.4} rad)",
                position_error_m * 1e3,
                orientation_error_rad
            ),
        }
    }
}

impl std::error::Error for Infeasible {}

/// A reference that passed: its joint path and what the joint speed limits do to its timing.
#[derive(Clone, Debug, PartialEq)]
pub struct Feasibility {
    /// IK solution of every sample (rad), one continuous joint path.
    pub q_rad: Vec<JointVector>,
    /// Largest change of any joint between consecutive samples (rad).
    pub max_joint_step_rad: f64,
    /// Largest `|Δq_i| / (v_i Δt)` over the path (1 = a joint exactly at its limit in use) ...
    pub worst_speed_ratio: f64,
    /// ... the joint, sample, its time (s) and data-file line.
    pub worst_joint: usize,
    pub worst_sample: usize,
    pub worst_time_s: f64,
    pub worst_source: Option<SampleSource>,
    /// How much later than planned the arm arrives because of the joint speed limits (s).
    pub delay_s: f64,
    /// The planned time T (s).
    pub planned_s: f64,
}

impl Feasibility {
    /// The up-front warning where the planned timing needs more than the joint speed limits
    /// (None when it does not).
    pub fn timing_warning(&self, joint_names: &[&str; DOF]) -> Option<String> {
        if self.worst_speed_ratio <= 1.0 {
            return None;
        }
        Some(format!(
            "the planned timing needs joint `{}` at {:.2} times its speed limit{}, t = {:.3} s: the joint speed limits slow the motion there, and the arm will arrive about {:.2} s later than planned ({:.2} s instead of {:.2} s)",
            joint_names[self.worst_joint],
            self.worst_speed_ratio,
            self.worst_source.map(|s| format!(" at {s}")).unwrap_or_default(),
            self.worst_time_s,
            self.delay_s,
            self.planned_s + self.delay_s,
            self.planned_s
        ))
    }
}

/// How one continuation step failed.
enum StepFailure {
    /// No solution from `from` (the last good configuration).
    Ik { error: IkError, from: JointVector },
    /// A solution only by a jump.
    Jump { from: JointVector, to: JointVector },
    /// A solution outside the usable range (the margin).
    Margin { q: JointVector },
    /// A solution at a singularity (σ_min below the halt threshold).
    Singular { q: JointVector, sigma: f64 },
}

struct Solver<'a> {
    chain: &'a Chain,
    /// The joint ranges and σ threshold in force: [`JointRules::tracker`], the one definition.
    rules: JointRules,
    options: &'a FeasibilityOptions,
    local: IkOptions,
}

/// The pose halfway from `a` to `b`: the position halfway, the orientation slerped halfway
/// along the shortest rotation (`exp([log(R_b R_a^T) / 2]x) R_a`).
fn midpoint(a: &Pose, b: &Pose) -> Pose {
    let half = rotation_vector(&(b.rotation.matrix() * a.rotation.matrix().transpose())) * 0.5;
    Pose::from_parts(
        Translation3::from((a.translation.vector + b.translation.vector) * 0.5),
        Rotation3::new(half) * a.rotation,
    )
}

impl Solver<'_> {
    fn in_range(&self, q: &JointVector) -> bool {
        self.rules.check_range(q).is_ok()
    }

    /// From `q_from` (a solution at `a`) continuously to `b`: the solution at `b`. The joint
    /// ranges are checked where the arm is commanded (`commanded`: `b` is a sample), not at the
    /// halfway poses of a bisection: between two samples the controller interpolates the joint
    /// commands, so the arm passes through neither the IK solutions of those poses nor anything
    /// outside the box of two in-range samples.
    // The failure carries the IK's diagnosis (its best configuration and residuals) to
    // `diagnose`; it is built once per refused path, never on the accepted samples' path.
    #[allow(clippy::result_large_err)]
    fn continue_to(
        &self,
        q_from: &JointVector,
        a: &Pose,
        b: &Pose,
        depth: usize,
        commanded: bool,
    ) -> Result<JointVector, StepFailure> {
        let failure = match ik(self.chain, b, q_from, &self.local) {
            Ok(s) if (s.q_rad - q_from).amax() <= self.options.max_joint_step_rad => {
                if commanded && !self.in_range(&s.q_rad) {
                    return Err(StepFailure::Margin { q: s.q_rad });
                }
                if let Err(Invalid::Singular { sigma, .. }) = self.rules.check_kinematics(self.chain, &s.q_rad, None) {
                    return Err(StepFailure::Singular { q: s.q_rad, sigma });
                }
                return Ok(s.q_rad);
            }
            Ok(s) => StepFailure::Jump { from: *q_from, to: s.q_rad },
            Err(error) => StepFailure::Ik { error, from: *q_from },
        };
        if depth >= self.options.max_bisections {
            return Err(failure);
        }
        let mid = midpoint(a, b);
        let q_mid = self.continue_to(q_from, a, &mid, depth + 1, false)?;
        self.continue_to(&q_mid, &mid, b, depth + 1, commanded)
    }

    /// The problem behind a failed step.
    fn diagnose(&self, failure: StepFailure, b: &Pose, margin_rad: f64) -> Problem {
        let limits = self.chain.limits();
        let at_limit = |q: &JointVector| -> Option<(usize, bool)> {
            (0..DOF).find_map(|i| {
                let tol = 1e-6 * (limits[i].upper_rad - limits[i].lower_rad);
                if q[i] >= limits[i].upper_rad - tol {
                    Some((i, true))
                } else if q[i] <= limits[i].lower_rad + tol {
                    Some((i, false))
                } else {
                    None
                }
            })
        };
        let limit_problem = |(joint, upper): (usize, bool)| Problem::JointLimit {
            joint,
            limit_rad: if upper { limits[joint].upper_rad } else { limits[joint].lower_rad },
            upper,
            margin_rad,
        };
        match failure {
            StepFailure::Singular { q, sigma } => Problem::Singular {
                sigma,
                halt: self.options.singularity_halt,
                joints: lost_direction_joints(self.chain, &q),
            },
            StepFailure::Margin { q } => match self.rules.check_range(&q) {
                Err(Invalid::JointRange { joint, upper, .. }) => limit_problem((joint, upper)),
                _ => limit_problem((0, false)),
            },
            StepFailure::Jump { from, to } => {
                let joint =
                    (0..DOF).max_by(|&i, &j| (to[i] - from[i]).abs().total_cmp(&(to[j] - from[j]).abs())).unwrap_or(0);
                Problem::BranchFlip { joint, from_rad: from[joint], to_rad: to[joint] }
            }
            // The distance of the sample itself: the IK error's is of the bisection's last
            // midpoint (1/256 of the way to a point 1e9 m away).
            StepFailure::Ik { error: IkError::Unreachable { reach_m, .. }, .. } => {
                let (centre, _) = self.chain.reach_bound();
                Problem::OutOfReach { distance_m: (b.translation.vector - centre).norm(), reach_m }
            }
            StepFailure::Ik { error, from } => {
                let (best, residuals) = match &error {
                    IkError::NotConverged { best_q_rad, position_error_m, orientation_error_rad, .. } => {
                        (JointVector::from_column_slice(best_q_rad), (*position_error_m, *orientation_error_rad))
                    }
                    _ => (from, (f64::NAN, f64::NAN)),
                };
                if let Some(l) = at_limit(&best) {
                    return limit_problem(l);
                }
                // Not blocked by a limit on this configuration: is it reachable on another?
                if let Ok(s) = ik(self.chain, b, &from, &self.options.ik) {
                    let joint = (0..DOF)
                        .max_by(|&i, &j| (s.q_rad[i] - from[i]).abs().total_cmp(&(s.q_rad[j] - from[j]).abs()))
                        .unwrap_or(0);
                    return Problem::BranchFlip { joint, from_rad: from[joint], to_rad: s.q_rad[joint] };
                }
                Problem::NoSolution { position_error_m: residuals.0, orientation_error_rad: residuals.1 }
            }
        }
    }
}

/// Checks the whole `reference` on `arm` with its orientation track, or, without one, the
/// arm's held orientation R_d, from the arm's joint positions `q_arm_rad` (the seed of the
/// first sample), with the joint limits and velocity limits of the arm's limiter (the loop's).
/// See the module doc.
// The refusal names the sample, its line, pose and joint names: built once, when refusing.
#[allow(clippy::result_large_err)]
pub fn check(
    arm: &ArmSetup,
    reference: &Reference,
    q_arm_rad: &JointVector,
    options: &FeasibilityOptions,
) -> Result<Feasibility, Infeasible> {
    let ArmSetup { chain, rotation_desired, limiter } = *arm;
    let rules = JointRules::tracker(limiter, options.singularity_halt);
    let walk = Walk {
        chain,
        reference,
        limiter,
        solver: Solver { chain, rules, options, local: IkOptions { restarts: 0, ..options.ik.clone() } },
        held: Rotation3::from_matrix_unchecked(*rotation_desired),
        joint_names: chain.joint_names().map(|s| s.to_string()),
    };
    let samples = reference.samples();
    let mut q_path: Vec<JointVector> = Vec::with_capacity(samples.len());
    let first = walk.target(0);
    let q0 = walk.first_joints(q_arm_rad, &first)?;
    q_path.push(q0);

    let mut report = Feasibility {
        q_rad: Vec::new(),
        max_joint_step_rad: 0.0,
        worst_speed_ratio: 0.0,
        worst_joint: 0,
        worst_sample: 0,
        worst_time_s: 0.0,
        worst_source: reference.source_of(0.0),
        delay_s: 0.0,
        planned_s: reference.duration_s(),
    };
    let vmax = limiter.velocity_limits_rad_s();
    let mut det_prev = chain.jacobian(&q0).determinant();
    let mut a = first;
    for k in 1..samples.len() {
        let b = walk.target(k);
        let q_prev = q_path[k - 1];
        let q = walk.next_joints(k, &q_prev, &a, &b, &mut det_prev)?;
        a = b;
        report.record_step(reference, k, &(q - q_prev), vmax);
        q_path.push(q);
    }
    report.q_rad = q_path;
    Ok(report)
}

/// One check's inputs: the solver, the held orientation and the names its refusals carry.
struct Walk<'a> {
    chain: &'a Chain,
    reference: &'a Reference,
    limiter: &'a JointLimiter,
    solver: Solver<'a>,
    held: Rotation3<f64>,
    joint_names: [String; DOF],
}

impl Walk<'_> {
    /// The desired pose of sample k: its position, and R_d(t_k) of the track or the held R_d.
    fn target(&self, k: usize) -> Pose {
        let rotation = match self.reference.orientations().get(k) {
            Some(o) => o.rotation.to_rotation_matrix(),
            None => self.held,
        };
        Pose::from_parts(Translation3::from(self.reference.samples()[k].position_m), rotation)
    }

    /// The refusal of sample k for `problem`.
    fn refuse(&self, k: usize, problem: Problem) -> Infeasible {
        let samples = self.reference.samples();
        Infeasible {
            sample: k,
            time_s: samples[k].time_s,
            source: self.reference.source_of(samples[k].time_s),
            position_m: samples[k].position_m,
            rpy_rad: self.reference.orientations().get(k).map(|o| {
                let (r, p, y) = o.rotation.euler_angles();
                Vector3::new(r, p, y)
            }),
            problem,
            joint_names: self.joint_names.clone(),
        }
    }

    /// First sample: from the arm's configuration, continuously if it is near (the arm at the
    /// start), otherwise the solution nearest the seed (the approach moves it there).
    // The refusal is built once, when refusing.
    #[allow(clippy::result_large_err)]
    fn first_joints(&self, q_arm_rad: &JointVector, first: &Pose) -> Result<JointVector, Infeasible> {
        let solver = &self.solver;
        let margin = self.limiter.margin_rad();
        match solver.continue_to(q_arm_rad, first, first, solver.options.max_bisections, true) {
            Ok(q) => Ok(q),
            Err(_) => match ik(self.chain, first, q_arm_rad, &solver.options.ik) {
                Ok(s) if solver.in_range(&s.q_rad) => Ok(s.q_rad),
                Ok(s) => Err(self.refuse(0, solver.diagnose(StepFailure::Margin { q: s.q_rad }, first, margin))),
                Err(error) => {
                    Err(self.refuse(0, solver.diagnose(StepFailure::Ik { error, from: *q_arm_rad }, first, margin)))
                }
            },
        }
    }

    /// Sample k (pose `b`) continued from the previous one (`q_prev` at pose `a`); refused
    /// where the Jacobian's determinant changes sign since `det_prev` (updated).
    #[allow(clippy::result_large_err)]
    fn next_joints(
        &self,
        k: usize,
        q_prev: &JointVector,
        a: &Pose,
        b: &Pose,
        det_prev: &mut f64,
    ) -> Result<JointVector, Infeasible> {
        let solver = &self.solver;
        let q = solver
            .continue_to(q_prev, a, b, 0, true)
            .map_err(|f| self.refuse(k, solver.diagnose(f, b, self.limiter.margin_rad())))?;
        let det = self.chain.jacobian(&q).determinant();
        if solver.options.singularity_halt > 0.0 && det * *det_prev < 0.0 {
            // σ_min passed 0 between the samples: name the joints at the nearer one.
            let at = if det.abs() < det_prev.abs() { q } else { *q_prev };
            return Err(self.refuse(
                k,
                solver.diagnose(StepFailure::Singular { q: at, sigma: 0.0 }, b, self.limiter.margin_rad()),
            ));
        }
        *det_prev = det;
        Ok(q)
    }
}

impl Feasibility {
    /// The joint step `dq` into sample k against the velocity limits `vmax` over a period:
    /// the largest step, the worst speed ratio and where, and the delay it costs.
    fn record_step(&mut self, reference: &Reference, k: usize, dq: &JointVector, vmax: &JointVector) {
        let period_s = reference.period_s();
        let time_s = reference.samples()[k].time_s;
        self.max_joint_step_rad = self.max_joint_step_rad.max(dq.amax());
        let (joint, ratio) = (0..DOF).map(|i| (i, dq[i].abs() / (vmax[i] * period_s))).fold((0, 0.0), |best, c| {
            if c.1 > best.1 {
                c
            } else {
                best
            }
        });
        if ratio > self.worst_speed_ratio {
            self.worst_speed_ratio = ratio;
            self.worst_joint = joint;
            self.worst_sample = k;
            self.worst_time_s = time_s;
            self.worst_source = reference.source_of(time_s);
        }
        if ratio > 1.0 {
            self.delay_s += (ratio - 1.0) * period_s;
        }
    }
}

/// What the trajectory node decides before robot_enable ([`preflight`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Preflight {
    /// The reference can be followed: enable the servos and track (the joint path and timing).
    Go(Feasibility),
    /// A degenerate path (total length under the tolerance, e.g. one point) the tool is already
    /// at: the run is over, nothing moves (distance to its goal, m).
    AlreadyAtGoal { path_length_m: f64, distance_m: f64 },
    /// A degenerate path the tool is not at: a single point has no timing for a move.
    DegenerateElsewhere { path_length_m: f64, distance_m: f64, angle_rad: f64 },
    /// The arm cannot follow the reference.
    Refuse(Infeasible),
}

impl Preflight {
    /// True when the node may call robot_enable and send points.
    pub fn may_move(&self) -> bool {
        matches!(self, Preflight::Go(_))
    }
}

/// The checks before any motion, in the node's order: a degenerate path (shorter than
/// `degenerate_path_m` in total and, with an orientation track, turning less than
/// `orientation_tolerance_rad` in total: a turn in place is a motion) ends the run if the tool
/// is within `degenerate_path_m` and `orientation_tolerance_rad` of its goal (the goal's
/// orientation of the track, or the arm's held R_d), and is refused otherwise; any other
/// reference goes through [`check`] from the arm's joint positions `q_arm_rad`.
pub fn preflight(
    arm: &ArmSetup,
    reference: &Reference,
    q_arm_rad: &JointVector,
    degenerate_path_m: f64,
    orientation_tolerance_rad: f64,
    options: &FeasibilityOptions,
) -> Preflight {
    let path_length_m = reference.path_length_m();
    if path_length_m < degenerate_path_m && reference.path_angle_rad() < orientation_tolerance_rad {
        let pose = arm.chain.forward(q_arm_rad);
        let distance_m = (reference.goal_m() - pose.translation.vector).norm();
        let goal_rotation = reference
            .goal_rotation()
            .map(|q| q.to_rotation_matrix())
            .unwrap_or_else(|| Rotation3::from_matrix_unchecked(*arm.rotation_desired));
        let angle_rad = crate::kinematics::orientation_error(&goal_rotation, &pose.rotation).norm();
        return if distance_m < degenerate_path_m && angle_rad < orientation_tolerance_rad {
            Preflight::AlreadyAtGoal { path_length_m, distance_m }
        } else {
            Preflight::DegenerateElsewhere { path_length_m, distance_m, angle_rad }
        };
    }
    match check(arm, reference, q_arm_rad, options) {
        Ok(f) => Preflight::Go(f),
        Err(e) => Preflight::Refuse(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::tracker_fixture::{pt, setup};

    #[test]
    fn a_reachable_path_passes_with_a_continuous_joint_path() {
        let (chain, limiter, rd, q) = setup();
        let path = [pt(0.207, 0.1, 0.015, 1.0), pt(0.2, 0.0, 0.02, 1.0), pt(0.15, -0.1, -0.05, 0.1)];
        let r = Reference::from_path(&path, 0.025).unwrap();
        let f = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &FeasibilityOptions::default()).unwrap();
        assert_eq!(f.q_rad.len(), r.samples().len());
        assert!(f.max_joint_step_rad < 0.1, "{}", f.max_joint_step_rad);
        assert!((f.q_rad[0] - q).amax() < 1e-4, "the start is the arm's configuration");
        assert_eq!(f.delay_s, 0.0);
        assert!(f.timing_warning(&chain.joint_names()).is_none());
    }

    #[test]
    fn an_out_of_reach_point_names_its_line_time_and_joint() {
        let (chain, limiter, rd, q) = setup();
        let path =
            [pt(0.207, 0.1, 0.015, 0.5), pt(0.25, 0.05, 0.05, 0.5), pt(0.6, 0.0, 0.1, 0.5), pt(0.2, 0.0, 0.0, 0.1)];
        let r = Reference::from_path(&path, 0.025).unwrap().with_source_lines(&[3, 4, 5, 6]).unwrap();
        let e = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &FeasibilityOptions::default()).unwrap_err();
        let text = e.to_string();
        assert_eq!(e.line(), Some(5), "{text}");
        assert!(e.time_s > 0.5 && e.time_s < 1.0, "{text}");
        assert!(text.starts_with("line 5 (on the move from line 4), reference sample"), "{text}");
        assert!(e.joint().is_some() || matches!(e.problem, Problem::OutOfReach { .. }), "{text}");
    }

    #[test]
    fn planned_timing_beyond_the_joint_speeds_is_a_warning_with_the_delay() {
        let (chain, limiter, rd, q) = setup();
        // 20 cm in 50 ms: 4 m/s.
        let path = [pt(0.207, 0.1, 0.015, 0.05), pt(0.207, -0.1, 0.015, 0.1)];
        let r = Reference::from_path(&path, 0.025).unwrap();
        let f = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q, &FeasibilityOptions::default()).unwrap();
        assert!(f.worst_speed_ratio > 1.0);
        assert!(f.delay_s > 0.05, "{}", f.delay_s);
        let w = f.timing_warning(&chain.joint_names()).unwrap();
        assert!(w.contains("later than planned") && w.contains("joint `joint_1_s`"), "{w}");
    }
}
