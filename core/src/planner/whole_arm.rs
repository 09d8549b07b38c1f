//! Whole-arm planning (issue 11, item 1): a joint path on which every link, the base column
//! included, stays at least the scene's `arm.min_clearance_m` from every sphere, certified **continuously**
//! segment by segment ([`crate::arm::swept::segment_clear`]), and the end-effector path it gives
//! (tool point and rpy per sample, with Δt) for the paper's data file.
//!
//! The paper (§III) plans the end-effector point only and names the arm's body as its open
//! problem. Here the arm's configuration is planned, in the joint space, with the paper's
//! end-effector objective kept:
//!
//! 1. **Field** ([`field`]): the modified APF in the joint space. The attraction of eqs. (2)/(3)
//!    acts on the tool point, the Gaussian repulsion of eqs. (7)/(8) on the point of every
//!    capsule nearest to every sphere (Khatib's points subject to potential), each mapped to
//!    the joints through its point's Jacobian (`J_xᵀ F`). The joint step is the one that moves
//!    the tool by `λ F` in the task space (eq. 12, λ of eq. 13), with the tool orientation kept
//!    on the constraint ([`constraint`]). Every step is certified by the continuous check.
//! 2. **RRT-Connect** (`whole_arm/rrt.rs`) in the joint space where the field stalls (a local minimum:
//!    the arm's repulsion and the attraction cancel): the start configuration(s) (and the
//!    field's path) against every collision-free IK solution of the goal pose, each new state
//!    projected onto the orientation constraint (projection-based constrained planning, as
//!    OMPL's ProjectedStateSpace), each edge certified by the continuous check.
//! 3. **Shortcutting** (`whole_arm/shortcut.rs`) of the sampled path with straight tool lines (the
//!    orientation interpolated on the constraint), kept where they shorten the tool's path
//!    and pass the continuous check.
//!
//! The output samples lie on the certified joint path (every path vertex kept, the segments
//! between subdivided to `output_step_m` of tool motion). Tracking the samples' tool poses with
//! the DIK follows this joint path to second order in the sample spacing (4 µm on the paper
//! scene at 3 mm samples); the online guard ([`crate::arm::model::configuration_clearance`]) checks
//! every commanded point.
//!
//! **What the arm can do** is [`crate::arm::validity`]'s one test, the tracker's own rules:
//! every state inside the joint limiter's usable range less an interpolation pad, σ of the
//! Jacobian at or above the loop's halt threshold with det J of the start's sign (the side of
//! the singularities), every link `arm.min_clearance_m` plus the tracking allowance from every
//! sphere. Field steps, tree edges and shortcut steps are valid joint segments
//! ([`Validity::check_joint_step`]); every **written** segment is then checked as the motion
//! the tracker makes between the two points, the straight tool line
//! ([`Validity::check_segment`]; a failing one is split, up to [`REPAIR_SPLITS`] times), and
//! the written path goes through the trajectory node's feasibility pass
//! ([`crate::arm::feasibility::check`], seeded from the plan's own first configuration). A
//! path refused there, or no path, is planned again with the next seed (every other attempt
//! without the field), up to [`WholeArmOptions::replans`] times; the error names the stage
//! and the reason ([`WholeArmError::NotTrackable`], [`WholeArmError::NoPath`]).
//!
//! **Refused before any search** ([`WholeArmError::Scene`], [`WholeArmError::Impossible`]):
//! a start or goal pose whose every IK solution (the other wrist included) puts a link within
//! the margin or is not one the tracker can hold (which link, which sphere, which joint or
//! singularity), and start and goal whose solutions are all on opposite sides of a
//! singularity (every joint path between them crosses σ = 0, where the loop halts), and start
//! and goal between which joint 1 must turn through a value where the base column or the
//! shoulder (which only joint 1 moves) is within the margin of a sphere
//! ([`Validity::check_first_joint_sweep`]: joint 1's range is one interval, so every path
//! passes that value, whatever the other joints do). Start and
//! goal are always the IK solutions of `arm.tool_rpy` itself: with a tilt allowance the path
//! may tilt on the way, its first and last samples do not (the field's end, within the goal
//! tolerance and maybe tilted, is joined to the goal configuration by a tool line).
//!
//! Why not openrr's `rrt` crate: its `dual_rrt_connect` takes a point check (`is_free(&[N])`)
//! and extends along straight lines, one start and one goal; here the edges need the
//! continuous check, the new states the projection onto the orientation constraint, and the
//! goal is a set of IK solutions. RRT-Connect itself is small (Kuffner & LaValle 2000).

mod configurations;
pub mod constraint;
pub mod field;
mod rrt;
mod shortcut;
mod written;

use configurations::{common_side, first_joint_passage, pose_solutions, start_configurations, valid_solutions};
use written::output;

pub use constraint::{tool_axis, ToolConstraint};
pub use field::FieldOutcome;
pub use written::{MIN_DT_S, REPAIR_SPLITS};

use nalgebra::{Rotation3, Vector3};
use thiserror::Error;

use super::random::SplitMix64;
use crate::arm::feasibility::{self, ArmSetup, FeasibilityOptions, Infeasible};
use crate::arm::limits::{JointLimiter, LimiterError};
use crate::arm::model::{obstacle_clearance, ArmModel, Clearance};
use crate::arm::scene::{Scene, ToolYaw};
use crate::arm::singularity::SingularityRule;
use crate::arm::validity::{Invalid, JointRules, Validity, REFERENCE_PERIOD_S};
use crate::datafile::PathPoint;
use crate::kinematics::{Chain, JointVector, KinematicsError};
use crate::reference::{Reference, ReferenceError};

/// Options of [`plan_whole_arm`]: how it searches. What the path must satisfy (the margin, the
/// tool's tilt and yaw, the base column) are the scene's `arm.*` keys ([`super::ArmParams`]).
#[derive(Clone, Debug, PartialEq)]
pub struct WholeArmOptions {
    /// Clearance planned beyond the scene's `arm.min_clearance_m` (m), >= 0: the tracked arm
    /// deviates from the planned joint path by the tracking error (about 1 mm at the tool on
    /// the mock), and the trajectory node's online guard halts at `arm.min_clearance_m`, so
    /// the path keeps this much more. Start and goal poses need it too. Default
    /// [`DEFAULT_TRACKING_ALLOWANCE_M`].
    pub tracking_allowance_m: f64,
    /// The arm's configuration at the start (rad; e.g. the joint state the trajectory will
    /// start from); it must put the tool at `start` with an admissible orientation. Default
    /// `None`: the IK solutions of the start pose (the one from q = 0 first).
    pub start_q_rad: Option<JointVector>,
    /// Largest change of any joint (rad) in one field step or one tree edge. Default 0.1.
    pub joint_step_max_rad: f64,
    /// Length of the straight tool-line steps of shortcuts (m). Default 0.005.
    pub line_step_m: f64,
    /// Spacing of the output samples along the tool's path (m): about the modified planner's
    /// step. Default 0.003.
    pub output_step_m: f64,
    /// Tool speed where the orientation turns (rad/s): Δt of a sample is at least its turn
    /// over this speed. Default 0.5.
    pub tool_angular_speed_rad_s: f64,
    /// Run the field first. Default true; false plans with RRT-Connect only.
    pub use_field: bool,
    /// RRT-Connect iterations (random samples) before giving up. Default 4000.
    pub rrt_iterations_max: usize,
    /// Shortcut attempts on a sampled path. Default 60.
    pub shortcut_attempts: usize,
    /// Seed of the sampling planner: the same seed gives the same path. Default 1.
    pub seed: u64,
    /// Further attempts (seeds `seed + 1`, ..., every other one without the field) when a
    /// path is refused by the tool-line check or the feasibility pass, or none is found. Default 3.
    pub replans: usize,
}

impl Default for WholeArmOptions {
    fn default() -> Self {
        WholeArmOptions {
            tracking_allowance_m: DEFAULT_TRACKING_ALLOWANCE_M,
            start_q_rad: None,
            joint_step_max_rad: 0.1,
            line_step_m: 0.005,
            output_step_m: 0.003,
            tool_angular_speed_rad_s: 0.5,
            use_field: true,
            rrt_iterations_max: 4000,
            shortcut_attempts: 60,
            seed: 1,
            replans: 3,
        }
    }
}

/// Default [`WholeArmOptions::tracking_allowance_m`] (m).
pub const DEFAULT_TRACKING_ALLOWANCE_M: f64 = 0.003;
/// Tolerance (m, rad) within which `start_q_rad` must put the tool on the start pose.
pub const START_Q_TOLERANCE: f64 = 1e-4;
/// The data file gets rpy columns when a sample's orientation differs from the nominal one by
/// more than this (rad); below it the orientation is constant (the tracker holds `arm.tool_rpy`).
pub const ORIENTATION_CONSTANT_TOLERANCE_RAD: f64 = 1e-3;

/// Which planner produced the path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WholeArmMethod {
    /// The joint-space modified field reached the goal.
    Field,
    /// The field stalled; RRT-Connect with shortcutting found the path.
    RrtConnect,
}

/// How the plan went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WholeArmStats {
    pub method: WholeArmMethod,
    pub field_outcome: FieldOutcome,
    /// Field iterations (steps taken).
    pub field_iterations: usize,
    /// RRT-Connect iterations (random samples) and tree nodes (both trees).
    pub rrt_iterations: usize,
    pub rrt_nodes: usize,
    pub shortcut_attempts: usize,
    pub shortcuts_accepted: usize,
    /// Collision-free IK solutions of the start and goal poses found.
    pub start_solutions: usize,
    pub goal_solutions: usize,
    /// Attempts made (1: the first plan passed) and the seed of the one written.
    pub attempts: usize,
    pub seed: u64,
    /// Output segments split because their tool line failed the check.
    pub repaired_segments: usize,
}

/// A whole-arm plan: the joint path and its end-effector path, sample by sample.
#[derive(Clone, Debug)]
pub struct WholeArmPlan {
    /// Joint configuration of every sample (rad): the tool line the tracker follows between
    /// consecutive samples is valid ([`Validity::check_segment`], clearance certified).
    pub q_rad: Vec<JointVector>,
    /// Tool point (`tool0`'s origin, m) of every sample, by forward kinematics.
    pub positions_m: Vec<Vector3<f64>>,
    /// Tool orientation of every sample as fixed-axis roll, pitch, yaw (rad; the data file's
    /// columns), unwrapped to be continuous along the path.
    pub rpy_rad: Vec<Vector3<f64>>,
    /// Δt of every sample (s): the time of the move to the next sample (the last repeats the
    /// one before), at the speed of the modified attraction, eq. (3): `k_att α e^{α d(p, goal)}`.
    pub dt_s: Vec<f64>,
    /// Certified lower bound of the clearance over each segment as the tracker moves it (m,
    /// >= `arm.min_clearance_m` plus the tracking allowance).
    pub segment_clearance_m: Vec<f64>,
    /// Largest tilt of the tool axis from the nominal orientation over the samples (rad).
    pub max_tilt_rad: f64,
    /// Largest angle between a sample's orientation and the nominal one (rad).
    pub max_orientation_change_rad: f64,
    pub stats: WholeArmStats,
}

impl WholeArmPlan {
    /// Length of the tool's path Σ |p_{i+1} - p_i| (m).
    pub fn path_length_m(&self) -> f64 {
        self.positions_m.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// Certified smallest clearance over the whole path (m).
    pub fn min_clearance_m(&self) -> f64 {
        self.segment_clearance_m.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Total time Σ Δt (s), the last sample's excluded.
    pub fn total_time_s(&self) -> f64 {
        self.dt_s.iter().rev().skip(1).sum()
    }

    /// True when the orientation is not constant (beyond [`ORIENTATION_CONSTANT_TOLERANCE_RAD`]).
    pub fn orientation_varies(&self) -> bool {
        self.max_orientation_change_rad > ORIENTATION_CONSTANT_TOLERANCE_RAD
    }

    /// The path as data-file points: rpy columns filled when the orientation is not constant.
    pub fn path_points(&self) -> Vec<PathPoint> {
        let with_rpy = self.orientation_varies();
        (0..self.q_rad.len())
            .map(|i| PathPoint {
                position_m: self.positions_m[i],
                rpy_rad: with_rpy.then_some(self.rpy_rad[i]),
                dt_s: self.dt_s[i],
            })
            .collect()
    }
}

/// Why no whole-arm plan was made.
#[derive(Debug, Error)]
pub enum WholeArmError {
    #[error("whole-arm option `{field}`: {message}")]
    Option { field: &'static str, message: String },
    #[error("scene key `{key}`: {message}")]
    Scene { key: &'static str, message: String },
    #[error("arm model: {0}")]
    Kinematics(#[from] KinematicsError),
    #[error("arm model: {0}")]
    Arm(#[from] crate::arm::link_volumes::ArmModelError),
    #[error(
        "no whole-arm path found: the field {field} ({field_iterations} steps), and RRT-Connect \
         found no connection in {rrt_iterations} iterations ({rrt_nodes} nodes); {attempts} attempt(s) \
         with seeds from {first_seed} (every other one without the field) found none either"
    )]
    NoPath {
        field: FieldOutcome,
        field_iterations: usize,
        rrt_iterations: usize,
        rrt_nodes: usize,
        attempts: usize,
        first_seed: u64,
    },
    #[error("the planned path fails its final check (the tool line the tracker follows, continuous clearance) at output segment {segment}: {reason}")]
    Uncertified { segment: usize, reason: String },
    /// Refused before planning: no path the tracker can follow exists (e.g. start and goal on
    /// opposite sides of a singularity).
    #[error("no whole-arm path can be tracked: {reason}")]
    Impossible { reason: String },
    /// Every attempt's path was refused by a check after planning; `stage` names the check
    /// ("tool-line check" or "feasibility pass"), `reason` the last refusal.
    #[error("the planned path is not one the tracker can follow after {attempts} attempt(s) (seeds {first_seed}..): the {stage} refuses it: {reason}")]
    NotTrackable { stage: &'static str, attempts: usize, first_seed: u64, reason: String },
}

/// Everything the planners share: the scene, the validity test (the tracker's rules, padded,
/// with the scene's spheres and the margin), the side of the singularities, the constraint.
pub(crate) struct Problem<'a> {
    pub scene: &'a Scene,
    pub validity: Validity,
    /// Sign of det J every state keeps (the start's and the goal's side of the singularities).
    pub side: f64,
    pub constraint: ToolConstraint,
    pub options: &'a WholeArmOptions,
}

impl Problem<'_> {
    pub fn chain(&self) -> &Chain {
        self.validity.chain()
    }

    pub fn model(&self) -> &ArmModel {
        self.validity.model()
    }

    /// The planner's edge test from a valid state `a` (every caller's a is a start, a goal or a
    /// state this test accepted): the straight joint segment a -> b valid
    /// ([`Validity::check_joint_step`]: b in the padded ranges, σ and det J on the side, the
    /// motion certified clear).
    #[inline]
    pub fn check(&self, a: &JointVector, b: &JointVector) -> Result<f64, Invalid> {
        self.validity.check_joint_step(a, b, self.side)
    }

    /// The clearance the path keeps (m): the scene's `arm.min_clearance_m` plus the tracking
    /// allowance.
    #[inline]
    pub fn margin_m(&self) -> f64 {
        self.validity.margin_m()
    }

    pub fn clearance(&self, q: &JointVector) -> Clearance {
        obstacle_clearance(self.model(), q, &self.scene.obstacles, &self.scene.shapes)
    }

    /// Tool point (m) at q.
    #[inline]
    pub fn tool_point(&self, q: &JointVector) -> Vector3<f64> {
        self.chain().forward(q).translation.vector
    }
}

fn option_error(field: &'static str, message: impl Into<String>) -> WholeArmError {
    WholeArmError::Option { field, message: message.into() }
}

fn check_options(o: &WholeArmOptions) -> Result<(), WholeArmError> {
    let positive = |field: &'static str, v: f64, unit: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(option_error(field, format!("{v} must be a finite value > 0 ({unit})")))
        }
    };
    if !(o.tracking_allowance_m.is_finite() && o.tracking_allowance_m >= 0.0) {
        return Err(option_error(
            "tracking_allowance_m",
            format!("{} must be a finite value >= 0 (m)", o.tracking_allowance_m),
        ));
    }
    positive("joint_step_max_rad", o.joint_step_max_rad, "rad")?;
    positive("line_step_m", o.line_step_m, "m")?;
    positive("output_step_m", o.output_step_m, "m")?;
    positive("tool_angular_speed_rad_s", o.tool_angular_speed_rad_s, "rad/s")?;
    if o.rrt_iterations_max == 0 {
        return Err(option_error("rrt_iterations_max", "must be >= 1"));
    }
    Ok(())
}

/// Plans a whole-arm path for `scene` (start to goal, the end-effector objective of the
/// modified planner, every link clear of every sphere by the scene's `arm.min_clearance_m`).
///
/// Errors name the field: an option (`joint_step_max_rad`, ...), the scene key
/// `start` or `goal` (the arm collides there in every IK solution, or the point is out of
/// reach), `arm.tool_rpy` (no IK solution with that orientation), or no path.
pub fn plan_whole_arm(scene: &Scene, options: &WholeArmOptions) -> Result<WholeArmPlan, WholeArmError> {
    let model = ArmModel::for_scene(scene, scene.arm.base_column_radius_m)?;
    plan_whole_arm_for(scene, model, options)
}

/// [`plan_whole_arm`] for the arm `model` (built from the user's `robot_description`,
/// [`ArmModel::from_description`], in the scene's frame): every capsule of it, the tool's
/// included, keeps the clearance.
pub fn plan_whole_arm_for(
    scene: &Scene,
    model: ArmModel,
    options: &WholeArmOptions,
) -> Result<WholeArmPlan, WholeArmError> {
    check_options(options)?;
    // The tracker's rules (the trajectory node's joint limiter and singularity halt), padded.
    let limiter = JointLimiter::with_defaults(model.chain())
        .map_err(|message| WholeArmError::Scene { key: "arm", message: format!("joint limiter: {message}") })?;
    let rules = JointRules::tracker(&limiter, SingularityRule::default().halt).padded();
    let margin_m = scene.arm.min_clearance_m + options.tracking_allowance_m;
    let validity = Validity::new(rules, model, scene.obstacles.clone(), margin_m).with_shapes(scene.shapes.clone());
    let [roll, pitch, yaw] = scene.arm.tool_rpy;
    let constraint = ToolConstraint {
        nominal: Rotation3::from_euler_angles(roll, pitch, yaw),
        tilt_max_rad: scene.arm.tool_tilt_max_deg.to_radians(),
        yaw_free: scene.arm.tool_yaw == ToolYaw::Free,
    };
    let mut problem = Problem { scene, validity, side: 1.0, constraint, options };
    // Refused at once, before any search: no valid start or goal, or no common side.
    let starts = start_configurations(&problem)?;
    let goal_found = pose_solutions(&problem, &scene.goal_m, "goal", &starts)?;
    let goals = valid_solutions(&problem, goal_found, "goal")?;
    let (starts, goals, side) = common_side(&problem, starts, goals)?;
    problem.side = side;
    let (starts, goals) = first_joint_passage(&problem, starts, goals)?;

    // The first attempt's error for "no path" (it ran the field), the last one's otherwise.
    let mut last: Option<WholeArmError> = None;
    for attempt in 0..=options.replans {
        let seed = options.seed.wrapping_add(attempt as u64);
        let use_field = options.use_field && attempt % 2 == 0;
        let plan = match plan_once(&problem, &starts, &goals, seed, use_field) {
            Ok(plan) => plan,
            Err(e) => {
                if !matches!((&last, &e), (Some(WholeArmError::NoPath { .. }), WholeArmError::NoPath { .. })) {
                    last = Some(e);
                }
                continue;
            }
        };
        let mut plan = plan;
        plan.stats.attempts = attempt + 1;
        match tracker_check(&problem, &plan) {
            Ok(()) => return Ok(plan),
            Err(reason) => {
                last = Some(WholeArmError::NotTrackable {
                    stage: "feasibility pass",
                    attempts: attempt + 1,
                    first_seed: options.seed,
                    reason: reason.to_string(),
                })
            }
        }
    }
    Err(match last.expect("at least one attempt") {
        WholeArmError::NotTrackable { stage, reason, .. } => {
            WholeArmError::NotTrackable { stage, attempts: options.replans + 1, first_seed: options.seed, reason }
        }
        WholeArmError::Uncertified { segment, reason } => WholeArmError::NotTrackable {
            stage: "tool-line check",
            attempts: options.replans + 1,
            first_seed: options.seed,
            reason: format!("output segment {segment}: {reason}"),
        },
        WholeArmError::NoPath { field, field_iterations, rrt_iterations, rrt_nodes, .. } => WholeArmError::NoPath {
            field,
            field_iterations,
            rrt_iterations,
            rrt_nodes,
            attempts: options.replans + 1,
            first_seed: options.seed,
        },
        other => other,
    })
}

/// The trajectory node's feasibility pass ([`feasibility::check`], its defaults) on the path as
/// written, seeded from the plan's own first configuration.
fn tracker_check(problem: &Problem, plan: &WholeArmPlan) -> Result<(), TrackerCheckError> {
    let points = plan.path_points();
    let reference = Reference::from_path(&points, REFERENCE_PERIOD_S).map_err(TrackerCheckError::Reference)?;
    let chain = problem.chain();
    let limiter = JointLimiter::with_defaults(chain)?;
    let rd = *problem.constraint.nominal.matrix();
    feasibility::check(
        &ArmSetup::new(chain, &rd, &limiter),
        &reference,
        &plan.q_rad[0],
        &FeasibilityOptions::default(),
    )
    .map_err(|e| TrackerCheckError::Infeasible(Box::new(e)))?;
    Ok(())
}

/// Why [`tracker_check`] refuses a plan (the `reason` of [`WholeArmError::NotTrackable`]).
#[derive(Debug, Error)]
enum TrackerCheckError {
    #[error("reference: {0}")]
    Reference(#[source] ReferenceError),
    #[error(transparent)]
    Limiter(#[from] LimiterError),
    #[error(transparent)]
    Infeasible(Box<Infeasible>),
}

/// One search with `seed`: the field (if `use_field`) then RRT-Connect and shortcuts, the
/// output resampled and every output segment checked as the tool line the tracker follows.
fn plan_once(
    problem: &Problem,
    starts: &[JointVector],
    goals: &[JointVector],
    seed: u64,
    use_field: bool,
) -> Result<WholeArmPlan, WholeArmError> {
    let mut stats = WholeArmStats {
        method: WholeArmMethod::Field,
        field_outcome: FieldOutcome::NotRun,
        field_iterations: 0,
        rrt_iterations: 0,
        rrt_nodes: 0,
        shortcut_attempts: 0,
        shortcuts_accepted: 0,
        start_solutions: starts.len(),
        goal_solutions: goals.len(),
        attempts: 1,
        seed,
        repaired_segments: 0,
    };
    let mut field_path: Vec<JointVector> = Vec::new();
    if use_field {
        let outcome = field::descend(problem, &starts[0], &mut field_path);
        stats.field_outcome = outcome;
        stats.field_iterations = field_path.len().saturating_sub(1);
    }
    // The field ends within the goal tolerance, maybe tilted: the path ends on a goal
    // configuration itself (arm.tool_rpy at the goal point), by a tool line.
    let mut reached = None;
    if stats.field_outcome == FieldOutcome::Reached {
        let last = *field_path.last().expect("the field's path holds the start");
        let mut line = Vec::new();
        for goal in goals {
            if (goal - last).amax() < 1e-12 || shortcut::tool_line(problem, &last, goal, &mut line) {
                let mut path = field_path.clone();
                path.extend_from_slice(&line);
                reached = Some(path);
                break;
            }
        }
    }
    let path = match reached {
        Some(path) => path,
        None => {
            stats.method = WholeArmMethod::RrtConnect;
            let mut rng = SplitMix64::new(seed);
            let found = rrt::connect_trees(problem, starts, goals, &field_path, &mut rng);
            stats.rrt_iterations = found.iterations;
            stats.rrt_nodes = found.nodes;
            let Some(mut path) = found.path else {
                return Err(WholeArmError::NoPath {
                    field: stats.field_outcome,
                    field_iterations: stats.field_iterations,
                    rrt_iterations: found.iterations,
                    rrt_nodes: found.nodes,
                    attempts: 1,
                    first_seed: seed,
                });
            };
            let s = shortcut::shorten(problem, &mut path, &mut rng);
            stats.shortcut_attempts = s.attempts;
            stats.shortcuts_accepted = s.accepted;
            path
        }
    };
    output(problem, &path, stats)
}
