//! The checks before anything moves, as ONE typed verdict ([`Verdict`]): what the trajectory
//! node decides before robot_enable (nothing has moved, the servos are as they were).
//!
//! 1. A degenerate path (total length under `degenerate_path_m` and a turn under the
//!    orientation tolerance, e.g. one point): [`Verdict::AlreadyAtGoal`] when the tool is at its
//!    goal, refused otherwise ([`Refusal::Degenerate`]: a single point has no timing for a move).
//! 2. Reach ([`super::feasibility`]): IK with the tool orientation (the reference's R_d(t) or
//!    the held one) inside the joint limits in force, on a continuous joint path clear of
//!    singularities, at every reference sample ([`Refusal::Infeasible`], naming the line).
//! 3. Joint speeds: a reference faster than the joints allow is re-timed along its path
//!    ([`super::retime`], the arrival delay exact), or refused ([`Refusal::Retime`]).
//! 4. Clearance: the obstacles input usable ([`Refusal::ObstaclesUnusable`]), and the whole arm
//!    along the joint path, continuously between samples, by the core's one validity test
//!    ([`Validity::check_path`] with the guard's arm, every sphere known now and its margin):
//!    refused ([`Refusal::Clearance`], naming the line, the link and the sphere) or, with
//!    [`OnPathCollision::Guard`], started with the blocking point reported ([`Clearance::Blocked`]).
//!    The arm against itself ([`crate::arm::self_collision`]) is checked with or without
//!    obstacles, and a path where two of its link volumes come within the margin is refused in
//!    either mode (no obstacle moving away can clear it: the guard would halt there).

use std::fmt;
use std::sync::Arc;

use crate::datafile::PathPoint;
use crate::kinematics::JointVector;
use crate::reference::Reference;

use super::retime;
use crate::arm::feasibility::{self, ArmSetup, FeasibilityOptions, Infeasible};
use crate::arm::validity::{Invalid, JointRules, Validity};
use crate::dik::guard::Guard;
use crate::dik::modes::status::StatusCode;

/// `~on_path_collision`: what the preflight does with a path that comes within the margin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnPathCollision {
    /// Refuse it before anything moves (default).
    Refuse,
    /// Start, and let the online guard halt the arm.
    Guard,
}

/// What the preflight checks.
pub struct Input<'a> {
    /// The arm: its chain, the loop's limiter and the held R_d (base frame) when the
    /// reference has no orientation track.
    pub arm: ArmSetup<'a>,
    pub reference: &'a Reference,
    /// The data file's points and the line of each (for re-timing).
    pub points: &'a [PathPoint],
    pub lines: &'a [usize],
    /// Where the arm is (rad).
    pub q_arm_rad: JointVector,
    /// `~degenerate_path_m` and the orientation tolerance of "at the goal" (rad).
    pub degenerate_path_m: f64,
    pub orientation_tolerance_rad: f64,
    pub options: FeasibilityOptions,
    /// The guard with every sphere known now (the scene's and the live ones).
    pub guard: &'a Guard,
    pub on_path_collision: OnPathCollision,
}

/// The joint speeds asked for more than the limits: the reference re-timed along its path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Retiming {
    pub rounds: usize,
    /// Arrival later than the data file's plan (s), the new duration and the planned one (s).
    pub delay_s: f64,
    pub duration_s: f64,
    pub planned_s: f64,
}

/// A path that comes within the margin of a sphere (or whose motion is not one the arm can do).
#[derive(Clone, Debug, PartialEq)]
pub struct Blocked {
    /// The reference sample the motion goes to (1-based segment end) and its time (s).
    pub sample: usize,
    pub time_s: f64,
    /// Its data-file line ("line N", "line N-M"), if the reference has a path index.
    pub at: Option<String>,
    /// Why, in words: the link and the sphere (or what the arm cannot do there).
    pub why: String,
}

/// The clearance part of a [`Go`].
#[derive(Clone, Debug, PartialEq)]
pub enum Clearance {
    /// No spheres (no scene, none live yet): the guard checks live ones as they come (the
    /// path was checked against the arm itself).
    NoSpheres,
    /// The whole arm keeps at least `lowest_m` from the `spheres` along the whole path.
    Clear { lowest_m: f64, spheres: usize, margin_m: f64 },
    /// [`OnPathCollision::Guard`]: started although the path is blocked there.
    Blocked(Blocked),
}

/// The path may run.
#[derive(Clone, Debug, PartialEq)]
pub struct Go {
    /// The IK joint path of every reference sample (of the re-timed reference, if any).
    pub q_path: Vec<JointVector>,
    /// The reference re-timed for the joint speed limits, when it had to be.
    pub retimed: Option<(Reference, Retiming)>,
    /// The warning on the reference as received, when its timing needs more than the limits.
    pub timing_warning: Option<String>,
    pub samples: usize,
    pub max_joint_step_rad: f64,
    pub clearance: Clearance,
}

/// Why the path is refused before anything moves.
#[derive(Clone, Debug, PartialEq)]
pub enum Refusal {
    /// A degenerate path the tool is not at (`points` path points).
    Degenerate {
        points: usize,
        path_length_m: f64,
        degenerate_path_m: f64,
        distance_m: f64,
        angle_rad: f64,
    },
    Infeasible(Box<Infeasible>),
    Retime(String),
    /// The obstacles input cannot be used safely (why).
    ObstaclesUnusable(Arc<str>),
    Clearance(Blocked),
}

impl Refusal {
    /// The `~status` code of the refusal.
    pub fn code(&self) -> StatusCode {
        match self {
            Refusal::ObstaclesUnusable(_) | Refusal::Clearance(_) => StatusCode::StoppedCollision,
            _ => StatusCode::StoppedFault,
        }
    }
}

/// The words every refusal carries.
pub const REFUSED: &str = "refused before moving (robot_enable not called, nothing sent)";

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refusal::Degenerate { points, path_length_m, degenerate_path_m, distance_m, angle_rad } => write!(
                f,
                "{REFUSED}: a degenerate path ({points} point(s), {:.3} mm long, under ~degenerate_path_m {} mm) has no timing for a move, and the tool is {:.2} mm, {angle_rad:.4} rad from its point: give a path from the arm's position",
                path_length_m * 1e3,
                degenerate_path_m * 1e3,
                distance_m * 1e3
            ),
            Refusal::Infeasible(e) => write!(f, "{REFUSED}: {e}"),
            Refusal::Retime(e) => write!(f, "{REFUSED}: {e}"),
            Refusal::ObstaclesUnusable(why) => {
                write!(f, "{REFUSED}: the obstacles input cannot be used safely: {why}")
            }
            Refusal::Clearance(b) => write!(
                f,
                "{b}: {REFUSED}; ~on_path_collision: guard would start and halt there"
            ),
        }
    }
}

impl fmt::Display for Blocked {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} (reference sample {} at t = {:.3} s)",
            self.at.as_deref().unwrap_or("line ?"),
            self.why,
            self.sample,
            self.time_s
        )
    }
}

/// What the checks before any motion decided.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    Go(Box<Go>),
    /// A degenerate path the tool is at: the run is over, nothing moves.
    AlreadyAtGoal {
        points: usize,
        path_length_m: f64,
        distance_m: f64,
    },
    Refuse(Refusal),
}

/// The verdict on `input` (the module's checks, in order).
pub fn check(input: &Input) -> Verdict {
    let i = input;
    let points = i.points.len();
    let verdict = feasibility::preflight(
        &i.arm,
        i.reference,
        &i.q_arm_rad,
        i.degenerate_path_m,
        i.orientation_tolerance_rad,
        &i.options,
    );
    let f = match verdict {
        feasibility::Preflight::Go(f) => f,
        feasibility::Preflight::AlreadyAtGoal { path_length_m, distance_m } => {
            return Verdict::AlreadyAtGoal { points, path_length_m, distance_m }
        }
        feasibility::Preflight::DegenerateElsewhere { path_length_m, distance_m, angle_rad } => {
            let degenerate_path_m = i.degenerate_path_m;
            return Verdict::Refuse(Refusal::Degenerate {
                points,
                path_length_m,
                degenerate_path_m,
                distance_m,
                angle_rad,
            });
        }
        feasibility::Preflight::Refuse(e) => return Verdict::Refuse(Refusal::Infeasible(Box::new(e))),
    };
    let mut go = Go {
        samples: i.reference.samples().len(),
        max_joint_step_rad: f.max_joint_step_rad,
        timing_warning: None,
        retimed: None,
        q_path: Vec::new(),
        clearance: Clearance::NoSpheres,
    };
    if f.worst_speed_ratio <= 1.0 || points < 2 {
        go.q_path = f.q_rad;
    } else {
        // Faster than the joints allow: slowed along the path, not cut short by the loop.
        go.timing_warning = f.timing_warning(&i.arm.chain.joint_names());
        match retime::follow_joint_speeds(&i.arm, i.points, i.lines, i.reference.period_s(), &i.q_arm_rad, &i.options) {
            Ok(r) => {
                let t = Retiming {
                    rounds: r.rounds,
                    delay_s: r.delay_s(),
                    duration_s: r.reference.duration_s(),
                    planned_s: r.planned_s,
                };
                go.q_path = r.feasibility.q_rad;
                go.retimed = Some((r.reference, t));
            }
            Err(e) => return Verdict::Refuse(Refusal::Retime(e.to_string())),
        }
    }
    let reference = go.retimed.as_ref().map(|(r, _)| r).unwrap_or(i.reference);
    match clearance(i, reference, &go.q_path) {
        Ok(c) => go.clearance = c,
        Err(refusal) => return Verdict::Refuse(refusal),
    }
    Verdict::Go(Box::new(go))
}

/// Step 4: the obstacles input, then the whole arm along `q_path` by [`Validity::check_path`].
fn clearance(i: &Input, reference: &Reference, q_path: &[JointVector]) -> Result<Clearance, Refusal> {
    let guard = i.guard;
    if let Some(why) = guard.hold() {
        return Err(Refusal::ObstaclesUnusable(why.into()));
    }
    let margin_m = guard.config().margin_m;
    let rules = JointRules::tracker(i.arm.limiter, i.options.singularity_halt);
    // Without obstacles the arm is still checked against itself.
    let validity = Validity::new(rules, guard.model().clone(), guard.spheres().to_vec(), margin_m)
        .with_shapes(guard.validity().shapes().to_vec());
    let (segment, why) = match validity.check_path(q_path) {
        Ok(_) if !guard.has_obstacles() => return Ok(Clearance::NoSpheres),
        Ok(report) => {
            return Ok(Clearance::Clear { lowest_m: report.clearance_m, spheres: guard.spheres().len(), margin_m })
        }
        Err(e) => e,
    };
    // Nothing that moves clears the arm's own volumes: such a path is refused in either mode.
    let own = matches!(why, Invalid::SelfCollision(_));
    let why = match why {
        Invalid::Collision(c) => {
            let what = if c.unresolved { "cannot be certified clear of" } else { "comes within" };
            format!(
                "the whole arm would come too close to {}: path segment {segment} (point {segment} to {}): link `{}` {what} {:.2} mm of {} at s = {:.3} (clearance there {:.2} mm)",
                if c.shape.is_some() { "an obstacle" } else { "a sphere" },
                segment + 1,
                c.link_name,
                c.margin_m * 1e3,
                guard.obstacle_id(c.obstacle),
                c.s,
                c.clearance_m * 1e3
            )
        }
        Invalid::SelfCollision(c) => format!(
            "the arm would come too close to itself: path segment {segment} (point {segment} to {}): {c}",
            segment + 1
        ),
        other => format!("the motion between samples is not one the arm can do: {}", validity.explain(&other)),
    };
    let time_s = (segment + 1) as f64 * reference.period_s();
    let at = reference.source_of(time_s).map(|src| src.to_string());
    let blocked = Blocked { sample: segment + 1, time_s, at, why };
    match i.on_path_collision {
        _ if own => Err(Refusal::Clearance(blocked)),
        OnPathCollision::Refuse => Err(Refusal::Clearance(blocked)),
        OnPathCollision::Guard => Ok(Clearance::Blocked(blocked)),
    }
}
