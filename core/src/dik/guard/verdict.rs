//! What the guard decides ([`GuardStep`], [`PathCollision`], [`MotionBlocked`]) and the texts
//! of its verdicts (the status messages).

use std::fmt;
use std::sync::Arc;

use crate::arm::model::Clearance;
use crate::arm::self_collision::SelfCollision;
use crate::arm::shape::{ShapeKind, ShapeName};
use crate::arm::swept::Collision;
use crate::dik::modes::status::StatusCode;
use crate::kinematics::JointVector;

/// Which obstacle an index of [`Guard::spheres`](super::Guard::spheres) is.
#[derive(Clone, Debug, PartialEq)]
pub enum ObstacleId {
    /// The scene's `obstacles[i]`.
    Scene(usize),
    /// A live sphere, by its marker's key.
    Live { ns: Arc<str>, id: i32 },
    /// One of the scene's `shapes`, by its kind and id.
    Shape(ShapeName),
    /// A live box or cylinder (a CUBE or CYLINDER marker), by its kind and its marker's key.
    LiveShape { kind: ShapeKind, ns: Arc<str>, id: i32 },
}

impl fmt::Display for ObstacleId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ObstacleId::Scene(i) => write!(f, "obstacles[{i}]"),
            ObstacleId::Live { ns, id } => write!(f, "live sphere (ns \"{ns}\", id {id})"),
            ObstacleId::Shape(name) => write!(f, "{name}"),
            ObstacleId::LiveShape { kind, ns, id } => write!(f, "live {kind} (ns \"{ns}\", id {id})"),
        }
    }
}

/// The measured arm came within the margin of an obstacle ([`Guard::contact`](super::Guard::contact)): a contact the
/// guard could not prevent (an obstacle faster than the arm could stop, or one that moved onto
/// a halted arm).
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// The link and its clearance (m, < `margin_m`).
    pub nearest: Clearance,
    pub obstacle: ObstacleId,
    /// The obstacle's estimated speed (m/s; 0 for one that stands still).
    pub speed_m_s: f64,
    pub margin_m: f64,
}

impl fmt::Display for Contact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the measured arm came within the margin: link `{}` {:.2} mm from {} (",
            self.nearest.link_name,
            self.nearest.clearance_m * 1e3,
            self.obstacle
        )?;
        if self.speed_m_s > 0.0 {
            write!(f, "moving at {:.3} m/s", self.speed_m_s)?;
        } else {
            f.write_str("standing still")?;
        }
        write!(f, "), margin {:.2} mm: a contact the guard could not prevent", self.margin_m * 1e3)
    }
}

/// What the guard did this cycle.
// A verdict is made every cycle: the collision (link and shape names held inline) stays in
// place rather than boxed, which would allocate on every halted cycle.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum GuardAction {
    /// The step is sent whole.
    Clear,
    /// The approach limit scaled the step ([`GuardStep::scale`] < 1).
    Slowed,
    /// The arm is inside the margin and the step, sent whole, increases the clearance.
    Leaving,
    /// `q_prev` is commanded (zero velocity).
    Halted(HaltReason),
}

/// Why the guard holds `q_prev`.
// Not boxed, as [`GuardAction`].
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum HaltReason {
    /// The (possibly scaled) step is not certified at the margin (or, inside it, at the start's
    /// clearance less [`ESCAPE_TOLERANCE_M`](super::ESCAPE_TOLERANCE_M)).
    Collision { collision: Collision, obstacle: ObstacleId },
    /// The approach limit leaves less than [`HALT_SCALE`](super::HALT_SCALE) of the step: the arm is at the floor
    /// (margin + [`APPROACH_RESERVE_M`](super::APPROACH_RESERVE_M)) and the step approaches.
    ApproachLimit,
    /// `q_prev` is inside the margin and the step does not increase the clearance.
    InsideMargin,
    /// Two checked link volumes of the arm would come within the margin of each other (or,
    /// inside it, closer): rule 4 (`arm::self_collision`).
    SelfCollision(SelfCollision),
    /// A non-finite input.
    InvalidInput(InvalidInput),
    /// The `obstacles` input cannot be used safely ([`LiveSet::hold`](super::LiveSet::hold): a marker in a frame that
    /// cannot be resolved, of a type or action that is not understood, more spheres than
    /// [`GuardConfig::max_live_spheres`]): the arm is held until a usable message comes.
    ObstacleInput(Arc<str>),
    /// The step comes near a live obstacle whose motion is unknown (a moving one not updated
    /// within `~obstacle_timeout_s`): what it is.
    UnknownMotion(Arc<str>),
}

/// Which input was not finite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InvalidInput {
    QPrev(usize),
    QNext(usize),
    Period,
}

impl GuardAction {
    /// The `TrackingStatus` code this action sets, `None` for [`GuardAction::Clear`] (the
    /// tracker's own code stands): DECELERATE_FOR_COLLISION for slowed and leaving,
    /// HALT_FOR_COLLISION for a halt.
    pub fn status_code(&self) -> Option<StatusCode> {
        match self {
            GuardAction::Clear => None,
            GuardAction::Slowed | GuardAction::Leaving => Some(StatusCode::DecelerateForCollision),
            GuardAction::Halted(_) => Some(StatusCode::HaltForCollision),
        }
    }

    pub fn is_halt(&self) -> bool {
        matches!(self, GuardAction::Halted(_))
    }
}

/// The guard's verdict for one cycle. Its `Display` is the status message text.
#[derive(Clone, Debug, PartialEq)]
pub struct GuardStep {
    /// What to send (rad): `q_prev + scale (q_next - q_prev)`, `q_prev` on a halt.
    pub q_cmd: JointVector,
    /// Fraction of the step sent, in [0, 1] (the velocity scale).
    pub scale: f64,
    /// The arm's smallest clearance at `q_cmd` (m); +∞ without obstacles.
    pub clearance_m: f64,
    /// Where it is: link (its name in [`Clearance::link_name`]) and obstacle index ([`Guard::spheres`](super::Guard::spheres)) at `q_cmd`.
    pub nearest: Clearance,
    /// The obstacle of `nearest`; `None` without obstacles.
    pub obstacle: Option<ObstacleId>,
    /// The clearance at `q_prev` (m).
    pub clearance_prev_m: f64,
    /// Certified lower bound of the clearance over the commanded motion `q_prev -> q_cmd` (m);
    /// on a halt the clearance at `q_prev`.
    pub certified_m: f64,
    /// The largest clearance decrease the approach limit allowed this cycle (m); +∞ when
    /// there was no limit to compute (inside the margin, no obstacles, invalid input).
    pub allowed_decrease_m: f64,
    /// The margin (m).
    pub margin_m: f64,
    pub action: GuardAction,
}

impl GuardStep {
    /// See [`GuardAction::status_code`].
    pub fn status_code(&self) -> Option<StatusCode> {
        self.action.status_code()
    }
}

struct Nearest<'a>(&'a Clearance, &'a Option<ObstacleId>);

impl fmt::Display for Nearest<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.1 {
            Some(o) => write!(f, "link `{}` {:.2} mm from {o}", self.0.link_name, self.0.clearance_m * 1e3),
            None => write!(f, "no obstacles"),
        }
    }
}

impl fmt::Display for GuardStep {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let near = Nearest(&self.nearest, &self.obstacle);
        let margin = self.margin_m * 1e3;
        match &self.action {
            GuardAction::Clear => write!(f, "whole arm clear: {near}"),
            GuardAction::Slowed => write!(
                f,
                "approach slowed (scale {:.3}): {near}, the clearance may fall by at most {:.3} mm this cycle (margin {margin:.2} mm)",
                self.scale,
                self.allowed_decrease_m * 1e3
            ),
            GuardAction::Leaving => write!(f, "inside the margin ({margin:.2} mm), moving away: {near} (was {:.2} mm)", self.clearance_prev_m * 1e3),
            GuardAction::Halted(HaltReason::Collision { collision: c, obstacle }) if c.margin_m < self.margin_m => write!(
                f,
                "halted inside the margin ({margin:.2} mm): moving away, link `{}` would come closer to {obstacle} than {:.2} mm at s = {:.3} of the step (clearance there {:.2} mm)",
                c.link_name,
                c.margin_m * 1e3,
                c.s,
                c.clearance_m * 1e3
            ),
            GuardAction::Halted(HaltReason::Collision { collision: c, obstacle }) => {
                let what = if c.unresolved { "cannot be certified clear of" } else { "would come within" };
                write!(
                    f,
                    "halted for collision: link `{}` {what} {:.2} mm of {obstacle} at s = {:.3} of the step (clearance there {:.2} mm)",
                    c.link_name,
                    c.margin_m * 1e3,
                    c.s,
                    c.clearance_m * 1e3
                )
            }
            GuardAction::Halted(HaltReason::SelfCollision(c)) => write!(f, "halted for self-collision: {c}"),
            GuardAction::Halted(HaltReason::ApproachLimit) => {
                write!(f, "halted at the margin ({margin:.2} mm): {near}, and the step approaches")
            }
            GuardAction::Halted(HaltReason::InsideMargin) => write!(
                f,
                "halted inside the margin ({margin:.2} mm): {near}; only a step that increases the clearance is allowed"
            ),
            GuardAction::Halted(HaltReason::InvalidInput(what)) => match what {
                InvalidInput::QPrev(j) => write!(f, "halted: q_prev[{j}] is not finite"),
                InvalidInput::QNext(j) => write!(f, "halted: the next command's joint {j} is not finite"),
                InvalidInput::Period => write!(f, "halted: the cycle period is not a finite time > 0"),
            },
            GuardAction::Halted(HaltReason::ObstacleInput(why)) => {
                write!(f, "halted: the obstacles input cannot be used safely, holding the arm until a usable message: {why}")
            }
            GuardAction::Halted(HaltReason::UnknownMotion(why)) => write!(f, "halted: {why}"),
        }
    }
}

/// The first segment of a path that is not certified ([`Guard::check_path`](super::Guard::check_path)).
#[derive(Clone, Debug, PartialEq)]
pub struct PathCollision {
    /// The segment `path[segment] -> path[segment + 1]` (0 for a one-point path).
    pub segment: usize,
    pub collision: Collision,
    pub obstacle: ObstacleId,
}

impl fmt::Display for PathCollision {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.collision;
        let what = if c.unresolved { "cannot be certified clear of" } else { "comes within" };
        write!(
            f,
            "path segment {} (point {} to {}): link `{}` {what} {:.2} mm of {} at s = {:.3} (clearance there {:.2} mm)",
            self.segment,
            self.segment,
            self.segment + 1,
            c.link_name,
            c.margin_m * 1e3,
            self.obstacle,
            c.s,
            c.clearance_m * 1e3
        )
    }
}

impl std::error::Error for PathCollision {}

/// Why [`Guard::check_motion`](super::Guard::check_motion) refuses a motion.
#[derive(Clone, Debug, PartialEq)]
pub enum MotionBlocked {
    /// The `obstacles` input cannot be used safely (the reason).
    Hold(Arc<str>),
    /// A segment comes within the margin.
    Collision(Box<PathCollision>),
}

impl MotionBlocked {
    /// The first segment not certified (None for a hold).
    pub fn segment(&self) -> Option<usize> {
        match self {
            MotionBlocked::Hold(_) => None,
            MotionBlocked::Collision(c) => Some(c.segment),
        }
    }
}

impl fmt::Display for MotionBlocked {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MotionBlocked::Hold(why) => write!(f, "the obstacles input cannot be used safely: {why}"),
            MotionBlocked::Collision(c) => c.fmt(f),
        }
    }
}

impl std::error::Error for MotionBlocked {}
