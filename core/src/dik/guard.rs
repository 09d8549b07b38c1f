//! The online whole-arm clearance guard (issue 11, item 4): every cycle, between the last
//! commanded joint vector `q_prev` and the tracker's next command `q_next`, decide what is
//! sent so that no link, the base column included, ever comes within the margin of a sphere
//! (the scene's obstacles plus a live set from the `obstacles` topic), MoveIt Servo style
//! (slow down near obstacles, halt before a collision) but without stopping an arm that
//! merely grazes along an obstacle at a constant clearance.
//!
//! "The arm can be here / can move here" is [`super::validity`]'s one test, held by the guard
//! ([`Guard::validity`]): its clearance ([`Validity::clearance`]: five capsules, the base column
//! included, against every sphere), its margin ([`Validity::margin_m`], the scene's
//! `arm.min_clearance_m`) and its swept check between two commands
//! ([`Validity::check_motion_clearance`]: a certified lower bound over the joint-space segment,
//! no sampling). The joint ranges and the singularity threshold of the same test are the
//! tracker's own (the joint limiter and the loop's halt), which the guard does not repeat.
//!
//! # The rules ([`Guard::check`])
//! With `c(q)` the arm's smallest clearance, `m` the margin ([`GuardConfig::margin_m`]),
//! `d` the slow distance ([`GuardConfig::slow_distance_m`]), `T` the approach time
//! ([`GuardConfig::approach_time_s`]), `Δt` the cycle period and `c_p = c(q_prev)`:
//!
//! 1. **Approach limit (slowing).** Only the *decrease* of the clearance over the cycle is
//!    limited, to `D`:
//!    - below the slow distance, `D = (c_p - f) (1 - e^(-Δt/T))`, with the floor
//!      `f = m + APPROACH_RESERVE_M`: the approach speed is at most `(c_p - f) / T` (the brief's
//!      `(c_p - m) / T`, discretised exactly), so the clearance can at most decay exponentially
//!      towards the floor, never reach it;
//!    - at or above the slow distance there is no limit down to it and the same rule below it:
//!      `D = (c_p - d) + (d - f) (1 - e^(-Δt/T))` (a step that starts above the band cannot
//!      jump deep into it; with `d = m` the slowing is off and a step may go down to the floor);
//!    - below the floor `D = 0`.
//!
//!    If `c_p - c(q_next) <= D` the step is sent whole (moving away, or grazing at a constant
//!    clearance, is never slowed). Otherwise the step is scaled by the largest `s` in [0, 1]
//!    found (linear guess, then bisection on `[0, guess]`) with `c_p - c(q_prev + s Δq) <= D`:
//!    the same factor for all joints, the direction kept. A scale below [`HALT_SCALE`] is a
//!    halt ([`HaltReason::ApproachLimit`]). The limit is on the clearance at the commanded
//!    points; the margin (rule 2) is on the whole motion between them.
//! 2. **Halt (certification).** The possibly scaled segment `q_prev -> q_cmd` must be certified
//!    by [`Validity::check_motion_clearance`] at the margin. If it is not, the guard commands `q_prev` (zero
//!    velocity) and reports the link, the obstacle and the clearance
//!    ([`HaltReason::Collision`]). So the arm is never commanded within the margin.
//! 3. **Already inside the margin** (`c_p < m`, e.g. a live sphere dropped onto the arm): only a
//!    step that increases the clearance is sent: `c(q_next) > c_p`, and the segment certified
//!    at `c_p - ESCAPE_TOLERANCE_M` (a bound cannot certify a motion at exactly its start's
//!    clearance; the tolerance is what the whole motion may dip below the start while the
//!    arm moves away). It is sent whole ([`GuardAction::Leaving`]); any other step holds
//!    `q_prev` ([`HaltReason::InsideMargin`]).
//!
//! A non-finite `q_prev`, `q_next` or period holds `q_prev` ([`HaltReason::InvalidInput`]).
//!
//! The floor `m + APPROACH_RESERVE_M` keeps the slack the certification needs: a motion that
//! starts exactly at the margin can never be certified clear of it (the bound grows from the
//! start), so an arm driven by its own approach to within rounding of the margin could not be
//! certified moving away either. The arm comes to rest at least the reserve (10 µm) above the
//! margin; only a change of the obstacles can put it closer (then the rules still hold; an
//! arm left within ~1e-10 m above the margin stays halted until the obstacle moves).
//!
//! # Obstacles
//! The scene's spheres first, then the live set ([`Guard::apply_update`] / [`Guard::set_live`],
//! replaced wholesale; [`LiveSet::apply`] turns MarkerArray messages, as plain
//! [`MarkerInput`]s, into it: conservative bounding spheres of SPHERE, CUBE, CYLINDER,
//! SPHERE_LIST and CUBE_LIST markers, a refused marker skipped and named, at most
//! [`GuardConfig::max_live_spheres`]). Obstacle indices ([`Clearance::obstacle`],
//! [`Collision::obstacle`]) run over that list; [`Guard::obstacle_id`] names them ([`ObstacleId`]).
//!
//! **Fail safe.** What the live set cannot interpret safely (a marker frame that cannot be
//! resolved, a type or action it does not understand, more spheres than the limit) holds the
//! arm: every [`Guard::check`] halts ([`HaltReason::ObstacleInput`], HALT_FOR_COLLISION on
//! `~status` with the reason) and [`Guard::check_motion`] refuses every motion, until a usable
//! update comes.
//!
//! # Cost
//! [`Guard::check`] and [`Guard::check_path`] make no heap allocation (the obstacle list is
//! allocated when it changes); a check is a few forward kinematics passes plus the
//! certification (`benches/guard.rs`).

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use thiserror::Error;

use super::status::StatusCode;
use crate::arm::model::{ArmModel, Clearance, DEFAULT_MIN_CLEARANCE_M, LINK_NAMES};
use crate::arm::scene::Scene;
use crate::arm::sphere::{check_coordinate, Sphere, SpherePart, Unfit, MAX_COORDINATE_M};
use crate::arm::swept::Collision;
use crate::arm::validity::Validity;
use crate::kinematics::{JointVector, KinematicsError};

/// MoveIt Servo's proximity threshold (m): below it the approach is slowed.
pub const DEFAULT_SLOW_DISTANCE_M: f64 = 0.020;

/// Default approach time constant (s): in the slow band the clearance above the floor can at
/// most decay as `e^(-t/T)`, an approach speed of at most (c - floor) / T: 75 mm/s at 20 mm,
/// 25 mm/s at 10 mm, 5 mm/s at 6 mm (margin 5 mm).
pub const DEFAULT_APPROACH_TIME_S: f64 = 0.2;

/// Reserve above the margin (m) that the approach limit keeps: its floor is margin + reserve.
pub const APPROACH_RESERVE_M: f64 = 1e-5;

/// How far below its start's clearance (m) a step from inside the margin may be certified
/// (rule 3 of the module doc).
pub const ESCAPE_TOLERANCE_M: f64 = 1e-4;

/// A step scaled below this fraction is a halt ([`HaltReason::ApproachLimit`]).
pub const HALT_SCALE: f64 = 1e-3;

/// Default largest live set (spheres, [`GuardConfig::max_live_spheres`], the node's
/// `~max_live_spheres`): bounds the per-cycle cost (`benches/guard.rs` times it).
pub const DEFAULT_MAX_LIVE_SPHERES: usize = 64;

/// Upper bound of [`GuardConfig::max_live_spheres`]: the per-cycle check is linear in the spheres
/// (64 live ones: about 10 µs on this machine, `benches/guard.rs`), 1024 keep it well under the cycle.
pub const MAX_LIVE_SPHERES_LIMIT: usize = 1024;

/// Bisections of the scale when the linear guess does not hold (resolution 2^-12 of it).
const SCALE_BISECTIONS: usize = 12;

/// `visualization_msgs/Marker` constants the live set reads (the ROS side checks they match).
pub const MARKER_CUBE: i32 = 1;
pub const MARKER_SPHERE: i32 = 2;
pub const MARKER_CYLINDER: i32 = 3;
pub const MARKER_CUBE_LIST: i32 = 6;
pub const MARKER_SPHERE_LIST: i32 = 7;
/// ADD and MODIFY (same value): add or replace the sphere (ns, id).
pub const MARKER_ADD: i32 = 0;
/// Remove the sphere (ns, id).
pub const MARKER_DELETE: i32 = 2;
/// Remove every live sphere.
pub const MARKER_DELETEALL: i32 = 3;

/// The guard's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct GuardConfig {
    /// Clearance no link may come within (m), >= 0: the scene's `arm.min_clearance_m`. Default
    /// [`DEFAULT_MIN_CLEARANCE_M`] (5 mm).
    pub margin_m: f64,
    /// Below this clearance (m) the approach is slowed, >= `margin_m` (equal: no slowing).
    /// Default [`DEFAULT_SLOW_DISTANCE_M`] (20 mm).
    pub slow_distance_m: f64,
    /// Time constant of the approach limit (s), > 0. Default [`DEFAULT_APPROACH_TIME_S`].
    pub approach_time_s: f64,
    /// Most live spheres the guard checks, in [1, [`MAX_LIVE_SPHERES_LIMIT`]]. Default
    /// [`DEFAULT_MAX_LIVE_SPHERES`]. More on the `obstacles` topic hold the arm ([`LiveSet`]).
    pub max_live_spheres: usize,
}

impl Default for GuardConfig {
    fn default() -> Self {
        GuardConfig {
            margin_m: DEFAULT_MIN_CLEARANCE_M,
            slow_distance_m: DEFAULT_SLOW_DISTANCE_M,
            approach_time_s: DEFAULT_APPROACH_TIME_S,
            max_live_spheres: DEFAULT_MAX_LIVE_SPHERES,
        }
    }
}

impl GuardConfig {
    /// The defaults with the scene's margin (`arm.min_clearance_m`).
    pub fn for_scene(scene: &Scene) -> GuardConfig {
        GuardConfig { margin_m: scene.arm.min_clearance_m, ..GuardConfig::default() }
    }

    /// Every field finite and consistent; the error names the field.
    pub fn validate(&self) -> Result<(), GuardError> {
        let err = |field: &'static str, message: String| Err(GuardError::Config { field, message });
        if !(self.margin_m.is_finite() && (0.0..=MAX_COORDINATE_M).contains(&self.margin_m)) {
            return err(
                "margin_m",
                format!("{} must be a finite clearance in [0, {MAX_COORDINATE_M}] m", self.margin_m),
            );
        }
        if !self.slow_distance_m.is_finite() || self.slow_distance_m > MAX_COORDINATE_M {
            return err(
                "slow_distance_m",
                format!("{} must be a finite distance <= {MAX_COORDINATE_M} m", self.slow_distance_m),
            );
        }
        if self.slow_distance_m < self.margin_m {
            return err(
                "slow_distance_m",
                format!("{} m must be >= margin_m ({} m): the approach is slowed before the margin (equal turns the slowing off)", self.slow_distance_m, self.margin_m),
            );
        }
        if !(self.approach_time_s.is_finite() && self.approach_time_s > 0.0) {
            return err("approach_time_s", format!("{} must be a finite time > 0 (s)", self.approach_time_s));
        }
        if !(1..=MAX_LIVE_SPHERES_LIMIT).contains(&self.max_live_spheres) {
            return err(
                "max_live_spheres",
                format!("{} must be in [1, {MAX_LIVE_SPHERES_LIMIT}] (spheres)", self.max_live_spheres),
            );
        }
        Ok(())
    }
}

/// Why a guard cannot be built or configured.
#[derive(Debug, Error)]
pub enum GuardError {
    #[error("guard `{field}`: {message}")]
    Config { field: &'static str, message: String },
    #[error("guard obstacles[{index}]: {message}")]
    Obstacle { index: usize, message: String },
    #[error(transparent)]
    Model(#[from] KinematicsError),
}

/// One live sphere and the marker it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveSphere {
    /// The marker's namespace and id (the sphere's key).
    pub ns: Arc<str>,
    pub id: i32,
    pub sphere: Sphere,
}

/// Which obstacle an index of [`Guard::spheres`] is.
#[derive(Clone, Debug, PartialEq)]
pub enum ObstacleId {
    /// The scene's `obstacles[i]`.
    Scene(usize),
    /// A live sphere, by its marker's key.
    Live { ns: Arc<str>, id: i32 },
}

impl fmt::Display for ObstacleId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ObstacleId::Scene(i) => write!(f, "obstacles[{i}]"),
            ObstacleId::Live { ns, id } => write!(f, "live sphere (ns \"{ns}\", id {id})"),
        }
    }
}

/// What the guard did this cycle.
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
#[derive(Clone, Debug, PartialEq)]
pub enum HaltReason {
    /// The (possibly scaled) step is not certified at the margin (or, inside it, at the start's
    /// clearance less [`ESCAPE_TOLERANCE_M`]).
    Collision { collision: Collision, obstacle: ObstacleId },
    /// The approach limit leaves less than [`HALT_SCALE`] of the step: the arm is at the floor
    /// (margin + [`APPROACH_RESERVE_M`]) and the step approaches.
    ApproachLimit,
    /// `q_prev` is inside the margin and the step does not increase the clearance.
    InsideMargin,
    /// A non-finite input.
    InvalidInput(InvalidInput),
    /// The `obstacles` input cannot be used safely ([`LiveSet::hold`]: a marker in a frame that
    /// cannot be resolved, of a type or action that is not understood, more spheres than
    /// [`GuardConfig::max_live_spheres`]): the arm is held until a usable message comes.
    ObstacleInput(Arc<str>),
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
    /// Where it is: link ([`LINK_NAMES`]) and obstacle index ([`Guard::spheres`]) at `q_cmd`.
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
            Some(o) => write!(f, "link `{}` {:.2} mm from {o}", LINK_NAMES[self.0.link], self.0.clearance_m * 1e3),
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
                LINK_NAMES[c.link],
                c.margin_m * 1e3,
                c.s,
                c.clearance_m * 1e3
            ),
            GuardAction::Halted(HaltReason::Collision { collision: c, obstacle }) => {
                let what = if c.unresolved { "cannot be certified clear of" } else { "would come within" };
                write!(
                    f,
                    "halted for collision: link `{}` {what} {:.2} mm of {obstacle} at s = {:.3} of the step (clearance there {:.2} mm)",
                    LINK_NAMES[c.link],
                    c.margin_m * 1e3,
                    c.s,
                    c.clearance_m * 1e3
                )
            }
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
        }
    }
}

/// The first segment of a path that is not certified ([`Guard::check_path`]).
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
            LINK_NAMES[c.link],
            c.margin_m * 1e3,
            self.obstacle,
            c.s,
            c.clearance_m * 1e3
        )
    }
}

impl std::error::Error for PathCollision {}

/// The online whole-arm clearance guard: the validity test (arm model, obstacles, margin) and
/// the rules.
#[derive(Clone, Debug)]
pub struct Guard {
    /// The test, its spheres the scene's, then the live ones; its margin `config.margin_m`.
    validity: Validity,
    frame: String,
    config: GuardConfig,
    scene_count: usize,
    live: Vec<LiveSphere>,
    /// Why the `obstacles` input holds the arm ([`LiveUpdate::hold`]); None: usable.
    hold: Option<Arc<str>>,
}

impl Guard {
    /// A guard for `model` (built in planning frame `frame`) against the fixed spheres `scene_spheres`.
    pub fn new(
        model: ArmModel,
        frame: &str,
        scene_spheres: &[Sphere],
        config: GuardConfig,
    ) -> Result<Guard, GuardError> {
        config.validate()?;
        for (index, s) in scene_spheres.iter().enumerate() {
            if let Err((field, problem)) = check_sphere(s) {
                return Err(GuardError::Obstacle { index, message: format!("{field} {problem}") });
            }
        }
        let validity = Validity::with_tracker_rules(model, scene_spheres.to_vec(), config.margin_m)
            .map_err(|e| GuardError::Config { field: "model", message: e.to_string() })?;
        Ok(Guard {
            validity,
            frame: frame.to_string(),
            config,
            scene_count: scene_spheres.len(),
            live: Vec::new(),
            hold: None,
        })
    }

    /// The guard of `scene`: its frame, capsule radii, base column and obstacles.
    pub fn for_scene(scene: &Scene, config: GuardConfig) -> Result<Guard, GuardError> {
        let model = ArmModel::new(&scene.frame, scene.arm.link_radii, scene.arm.base_column_radius_m)?;
        Guard::new(model, &scene.frame, &scene.obstacles, config)
    }

    /// The guard without a scene: the default capsules in planning frame `frame`
    /// ([`ArmModel::with_default_radii`]), no fixed spheres; live spheres only.
    pub fn without_scene(frame: &str, config: GuardConfig) -> Result<Guard, GuardError> {
        Guard::new(ArmModel::with_default_radii(frame)?, frame, &[], config)
    }

    pub fn config(&self) -> &GuardConfig {
        &self.config
    }

    pub fn model(&self) -> &ArmModel {
        self.validity.model()
    }

    /// The validity test the guard decides by: its clearance, margin and swept check, against
    /// every obstacle ([`Guard::spheres`]).
    pub fn validity(&self) -> &Validity {
        &self.validity
    }

    /// The planning frame: the frame live markers must be in.
    pub fn frame(&self) -> &str {
        &self.frame
    }

    /// Every obstacle the guard checks: the scene's, then the live set.
    pub fn spheres(&self) -> &[Sphere] {
        self.validity.spheres()
    }

    pub fn scene_spheres(&self) -> &[Sphere] {
        &self.validity.spheres()[..self.scene_count]
    }

    pub fn live(&self) -> &[LiveSphere] {
        &self.live
    }

    /// Which obstacle index `i` of [`Guard::spheres`] is.
    pub fn obstacle_id(&self, i: usize) -> ObstacleId {
        if i < self.scene_count {
            ObstacleId::Scene(i)
        } else {
            let l = &self.live[i - self.scene_count];
            ObstacleId::Live { ns: Arc::clone(&l.ns), id: l.id }
        }
    }

    /// Replaces the live set wholesale; an invalid sphere (named in the error) or more than
    /// [`GuardConfig::max_live_spheres`] leave it unchanged.
    pub fn set_live(&mut self, live: Vec<LiveSphere>) -> Result<(), LiveSetError> {
        let limit = self.config.max_live_spheres;
        if live.len() > limit {
            return Err(LiveSetError::TooMany { count: live.len(), limit });
        }
        for (index, l) in live.iter().enumerate() {
            if let Err((field, problem)) = check_sphere(&l.sphere) {
                return Err(LiveSetError::Sphere { index, ns: l.ns.to_string(), id: l.id, field, problem });
            }
        }
        let spheres = self.validity.spheres_mut();
        spheres.truncate(self.scene_count);
        spheres.extend(live.iter().map(|l| l.sphere));
        self.live = live;
        Ok(())
    }

    /// Takes what the `obstacles` subscriber left ([`LiveSet::snapshot`]): its hold, and its
    /// spheres when it does not hold (holding, the last spheres stay: the guard halts anyway).
    /// An invalid set (see [`Guard::set_live`]) holds the arm too and is returned as the error.
    pub fn apply_update(&mut self, update: LiveUpdate) -> Result<(), LiveSetError> {
        if let Some(why) = update.hold {
            self.hold = Some(why);
            return Ok(());
        }
        match self.set_live(update.spheres) {
            Ok(()) => {
                self.hold = None;
                Ok(())
            }
            Err(e) => {
                self.hold = Some(Arc::from(format!("the live set is refused: {e}")));
                Err(e)
            }
        }
    }

    /// Why the `obstacles` input holds the arm (every [`Guard::check`] halts), if it does.
    pub fn hold(&self) -> Option<&str> {
        self.hold.as_deref()
    }

    /// Empties the live set (and lifts a hold).
    pub fn clear_live(&mut self) {
        self.validity.spheres_mut().truncate(self.scene_count);
        self.live.clear();
        self.hold = None;
    }

    /// The arm's smallest clearance at `q_rad` against every obstacle.
    pub fn clearance(&self, q_rad: &JointVector) -> Clearance {
        self.validity.clearance(q_rad)
    }

    fn obstacle_of(&self, c: &Clearance) -> Option<ObstacleId> {
        (!self.spheres().is_empty()).then(|| self.obstacle_id(c.obstacle))
    }

    /// The largest clearance decrease allowed this cycle from clearance `c_prev` (m).
    fn allowed_decrease(&self, c_prev: f64, dt_s: f64) -> f64 {
        let floor = self.validity.margin_m() + APPROACH_RESERVE_M;
        let top = self.config.slow_distance_m.max(floor);
        let k = -(-dt_s / self.config.approach_time_s).exp_m1();
        if c_prev >= top {
            (c_prev - top) + (top - floor) * k
        } else if c_prev >= floor {
            (c_prev - floor) * k
        } else {
            0.0
        }
    }

    /// One cycle: from the last commanded `q_prev`, the tracker's next command `q_next` and
    /// the cycle period `dt_s` (s), what to send and why (the module doc's rules). No heap allocation.
    pub fn check(&self, q_prev: &JointVector, q_next: &JointVector, dt_s: f64) -> GuardStep {
        let margin = self.validity.margin_m();
        let invalid = if let Some(j) = q_prev.iter().position(|v| !v.is_finite()) {
            Some(InvalidInput::QPrev(j))
        } else if let Some(j) = q_next.iter().position(|v| !v.is_finite()) {
            Some(InvalidInput::QNext(j))
        } else if !(dt_s.is_finite() && dt_s > 0.0) {
            Some(InvalidInput::Period)
        } else {
            None
        };
        let prev = self.clearance(q_prev);
        let c_prev = prev.clearance_m;
        let hold = |reason: HaltReason, allowed: f64| GuardStep {
            q_cmd: *q_prev,
            scale: 0.0,
            clearance_m: c_prev,
            nearest: prev,
            obstacle: self.obstacle_of(&prev),
            clearance_prev_m: c_prev,
            certified_m: c_prev,
            allowed_decrease_m: allowed,
            margin_m: margin,
            action: GuardAction::Halted(reason),
        };
        if let Some(what) = invalid {
            return hold(HaltReason::InvalidInput(what), f64::INFINITY);
        }
        if let Some(why) = &self.hold {
            return hold(HaltReason::ObstacleInput(Arc::clone(why)), f64::INFINITY);
        }
        if self.spheres().is_empty() {
            return GuardStep {
                q_cmd: *q_next,
                scale: 1.0,
                clearance_m: f64::INFINITY,
                nearest: prev,
                obstacle: None,
                clearance_prev_m: f64::INFINITY,
                certified_m: f64::INFINITY,
                allowed_decrease_m: f64::INFINITY,
                margin_m: margin,
                action: GuardAction::Clear,
            };
        }
        let next = self.clearance(q_next);
        let collision_halt = |collision: Collision, allowed: f64| {
            let obstacle = self.obstacle_id(collision.obstacle);
            hold(HaltReason::Collision { collision, obstacle }, allowed)
        };

        if c_prev < margin {
            // Rule 3: inside the margin, only a step that increases the clearance.
            if next.clearance_m <= c_prev {
                return hold(HaltReason::InsideMargin, f64::INFINITY);
            }
            return match self.validity.certify_clearance(q_prev, q_next, c_prev - ESCAPE_TOLERANCE_M) {
                Err(collision) => collision_halt(collision, f64::INFINITY),
                Ok(lb) => GuardStep {
                    q_cmd: *q_next,
                    scale: 1.0,
                    clearance_m: next.clearance_m,
                    nearest: next,
                    obstacle: self.obstacle_of(&next),
                    clearance_prev_m: c_prev,
                    certified_m: lb,
                    allowed_decrease_m: f64::INFINITY,
                    margin_m: margin,
                    action: GuardAction::Leaving,
                },
            };
        }

        // Rule 1: the approach limit.
        let allowed = self.allowed_decrease(c_prev, dt_s);
        let dq = q_next - q_prev;
        let decrease = c_prev - next.clearance_m;
        let (scale, q_cmd, at_cmd) = if decrease <= allowed {
            (1.0, *q_next, next)
        } else {
            let holds = |s: f64| -> Option<Clearance> {
                let c = self.clearance(&(q_prev + s * dq));
                (c_prev - c.clearance_m <= allowed).then_some(c)
            };
            let guess = allowed / decrease;
            let mut found = if guess >= HALT_SCALE { holds(guess).map(|c| (guess, c)) } else { None };
            if found.is_none() && guess >= HALT_SCALE {
                let (mut lo, mut hi) = (0.0, guess);
                for _ in 0..SCALE_BISECTIONS {
                    let mid = 0.5 * (lo + hi);
                    match holds(mid) {
                        Some(c) => {
                            lo = mid;
                            found = Some((mid, c));
                        }
                        None => hi = mid,
                    }
                }
            }
            match found {
                Some((s, c)) if s >= HALT_SCALE => (s, q_prev + s * dq, c),
                _ => return hold(HaltReason::ApproachLimit, allowed),
            }
        };
        // Rule 2: certify the motion actually commanded.
        match self.validity.check_motion_clearance(q_prev, &q_cmd) {
            Err(collision) => collision_halt(collision, allowed),
            Ok(lb) => GuardStep {
                q_cmd,
                scale,
                clearance_m: at_cmd.clearance_m,
                nearest: at_cmd,
                obstacle: self.obstacle_of(&at_cmd),
                clearance_prev_m: c_prev,
                certified_m: lb,
                allowed_decrease_m: allowed,
                margin_m: margin,
                action: if scale < 1.0 { GuardAction::Slowed } else { GuardAction::Clear },
            },
        }
    }

    /// Checks a whole joint path before anything moves (trajectory mode's ahead path, the
    /// feasibility pass's IK samples): every segment `path[i] -> path[i + 1]` certified at the
    /// margin against the current obstacles. `Ok` is the smallest certified lower bound (m,
    /// +∞ for an empty path or no obstacles); `Err` the first segment that is not certified. A
    /// one-point path checks that configuration. No heap allocation.
    #[allow(clippy::result_large_err)] // boxing the error would allocate on the failing path
    pub fn check_path(&self, path: &[JointVector]) -> Result<f64, PathCollision> {
        let fail = |segment: usize, collision: Collision| PathCollision {
            segment,
            obstacle: self.obstacle_id(collision.obstacle),
            collision,
        };
        match path {
            [] => Ok(f64::INFINITY),
            [q] => self.validity.check_motion_clearance(q, q).map_err(|c| fail(0, c)),
            _ => {
                let mut lowest = f64::INFINITY;
                for (i, w) in path.windows(2).enumerate() {
                    let lb = self.validity.check_motion_clearance(&w[0], &w[1]).map_err(|c| fail(i, c))?;
                    lowest = lowest.min(lb);
                }
                Ok(lowest)
            }
        }
    }
}

impl Guard {
    /// A motion before (or while) it runs: refused while the `obstacles` input holds the arm
    /// ([`Guard::hold`]), else [`Guard::check_path`].
    pub fn check_motion(&self, path: &[JointVector]) -> Result<f64, MotionBlocked> {
        if let Some(why) = &self.hold {
            return Err(MotionBlocked::Hold(Arc::clone(why)));
        }
        self.check_path(path).map_err(|c| MotionBlocked::Collision(Box::new(c)))
    }
}

/// Why [`Guard::check_motion`] refuses a motion.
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

/// [`Sphere::check`] in the guard's words: (field, problem).
fn check_sphere(s: &Sphere) -> Result<(), (&'static str, String)> {
    const AXES: [&str; 3] = ["center_m.x", "center_m.y", "center_m.z"];
    s.check().map_err(|fault| {
        let v = fault.value;
        match fault.part {
            SpherePart::Center(k) => (AXES[k], coordinate_problem(v, fault.unfit)),
            SpherePart::Radius if fault.unfit == Unfit::NotFinite => ("radius_m", format!("is {v}")),
            SpherePart::Radius => ("radius_m", format!("is {v} m: must be in (0, {MAX_COORDINATE_M}] m")),
        }
    })
}

/// A finite coordinate within [`MAX_COORDINATE_M`] ([`check_coordinate`]), or the problem.
fn coordinate(v: f64) -> Result<(), String> {
    check_coordinate(v).map_err(|unfit| coordinate_problem(v, unfit))
}

/// The problem of an unfit coordinate `v`.
fn coordinate_problem(v: f64, unfit: Unfit) -> String {
    match unfit {
        Unfit::NotFinite => format!("is {v}"),
        Unfit::NotPositive | Unfit::Beyond => {
            format!("is {v:e} m: beyond {MAX_COORDINATE_M} m from the frame's origin (units are metres)")
        }
    }
}

/// One `visualization_msgs/Marker` of an `obstacles` message, as the plain values the live
/// set reads (`src/node/obstacles.rs` copies them from the message).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarkerInput<'a> {
    /// `header.frame_id`.
    pub frame_id: &'a str,
    pub ns: &'a str,
    pub id: i32,
    /// `type`.
    pub kind: i32,
    pub action: i32,
    /// `pose.position` (m).
    pub position_m: [f64; 3],
    /// `pose.orientation` as (x, y, z, w); all zero (an unset pose) is the identity.
    pub orientation_xyzw: [f64; 4],
    /// `scale` (m): a SPHERE's diameters, a CUBE's sides, a CYLINDER's diameters (x, y) and
    /// height (z); of every element of a list.
    pub scale_m: [f64; 3],
    /// `points` (m, in the marker's pose): the elements of a SPHERE_LIST or CUBE_LIST.
    pub points_m: &'a [[f64; 3]],
}

/// A marker refused (it is skipped: the message's other markers apply), or a live set the
/// guard refuses.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum LiveSetError {
    #[error("markers[{index}] (ns \"{ns}\", id {id}): {field} {problem}")]
    Marker { index: usize, ns: String, id: i32, field: &'static str, problem: String },
    #[error("live[{index}] (ns \"{ns}\", id {id}): {field} {problem}")]
    Sphere { index: usize, ns: String, id: i32, field: &'static str, problem: String },
    #[error("{count} live spheres: at most {limit} (~max_live_spheres)")]
    TooMany { count: usize, limit: usize },
}

/// What one message did ([`LiveSet::apply`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ApplyReport {
    /// The markers refused, in order (each names its index and field); skipped.
    pub refused: Vec<LiveSetError>,
    /// Markers of this message that cannot be used safely (the set holds the arm for them).
    pub unusable: usize,
}

/// What the guard takes from the live set ([`Guard::apply_update`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LiveUpdate {
    /// Every live sphere (in (ns, id) order); empty while holding for too many.
    pub spheres: Vec<LiveSphere>,
    /// Why the arm must be held ([`LiveSet::hold`]); None: the spheres are the whole picture.
    pub hold: Option<Arc<str>>,
}

/// What a marker key (ns, id) stands for.
#[derive(Clone, Debug, PartialEq)]
enum Entry {
    /// Its conservative bounding spheres.
    Spheres(Vec<Sphere>),
    /// It cannot be interpreted safely: why (the marker and the field).
    Unusable(String),
}

/// The live obstacles as the `obstacles` topic has left them (the subscriber's state), keyed
/// by marker (ns, id). Each message is applied marker by marker, in order, in time linear in
/// its markers (ordered maps, no search over the set; `benches/guard.rs`: 10,000 markers):
///
/// - ADD/MODIFY (0) sets the key's obstacle: SPHERE (2) its bounding sphere (radius = the
///   largest `scale` / 2: an ellipsoid is bounded too), CUBE (1) the sphere through its corners
///   (radius = |scale| / 2), CYLINDER (3) the sphere through its rims (radius =
///   sqrt(max(scale.x, scale.y)^2 + scale.z^2) / 2), SPHERE_LIST (7) / CUBE_LIST (6) one such
///   sphere per point (`points`, placed by the marker's pose). Orientation only places a list's
///   points; colour, lifetime and frame_locked are ignored (an obstacle stays until deleted).
/// - DELETE (2) removes the key (an unknown key is ignored), DELETEALL (3) every key.
/// - A **refused** marker (a non-finite or out-of-range position, scale or point, a non-finite
///   orientation) is skipped and reported ([`ApplyReport::refused`], by index and field): the
///   key keeps what it had and the message's other markers apply.
/// - A marker that **cannot be interpreted safely** (`header.frame_id` not the planning frame:
///   no transform is known; a type that is not a volume above; an unknown action) makes its
///   key *unusable*: while any key is unusable, or the set has more spheres than its limit,
///   [`LiveSet::hold`] says why and the guard holds the arm. A later usable marker of that key
///   (or DELETE of it, or DELETEALL) lifts it.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveSet {
    limit: usize,
    markers: BTreeMap<Arc<str>, BTreeMap<i32, Entry>>,
    /// Spheres over every usable key.
    spheres: usize,
    /// Unusable keys.
    unusable: usize,
}

impl Default for LiveSet {
    fn default() -> Self {
        LiveSet::new(DEFAULT_MAX_LIVE_SPHERES)
    }
}

impl LiveSet {
    /// An empty set that holds beyond `limit` spheres ([`GuardConfig::max_live_spheres`]).
    pub fn new(limit: usize) -> LiveSet {
        LiveSet { limit, markers: BTreeMap::new(), spheres: 0, unusable: 0 }
    }

    /// How many spheres the usable keys stand for.
    pub fn sphere_count(&self) -> usize {
        self.spheres
    }

    /// Every live sphere, in (ns, id) order (the points of a list in their order).
    pub fn spheres(&self) -> Vec<LiveSphere> {
        let mut out = Vec::with_capacity(self.spheres);
        for (ns, ids) in &self.markers {
            for (&id, entry) in ids {
                if let Entry::Spheres(list) = entry {
                    out.extend(list.iter().map(|&sphere| LiveSphere { ns: Arc::clone(ns), id, sphere }));
                }
            }
        }
        out
    }

    /// Why the arm must be held, if it must: the first unusable marker (and how many more),
    /// or too many spheres.
    pub fn hold(&self) -> Option<String> {
        if self.unusable > 0 {
            let first = self
                .markers
                .values()
                .flat_map(|ids| ids.values())
                .find_map(|e| match e {
                    Entry::Unusable(why) => Some(why.as_str()),
                    Entry::Spheres(_) => None,
                })
                .unwrap_or_default();
            return Some(match self.unusable {
                1 => first.to_string(),
                n => format!("{first} (and {} more unusable markers)", n - 1),
            });
        }
        (self.spheres > self.limit)
            .then(|| LiveSetError::TooMany { count: self.spheres, limit: self.limit }.to_string())
    }

    /// What the guard takes ([`Guard::apply_update`]).
    pub fn snapshot(&self) -> LiveUpdate {
        match self.hold() {
            Some(why) => LiveUpdate { spheres: Vec::new(), hold: Some(Arc::from(why)) },
            None => LiveUpdate { spheres: self.spheres(), hold: None },
        }
    }

    fn set(&mut self, ns: &str, id: i32, entry: Entry) {
        match &entry {
            Entry::Spheres(list) => self.spheres += list.len(),
            Entry::Unusable(_) => self.unusable += 1,
        }
        let old = match self.markers.get_mut(ns) {
            Some(ids) => ids.insert(id, entry),
            None => {
                self.markers.insert(Arc::from(ns), BTreeMap::from([(id, entry)]));
                None
            }
        };
        self.forget(old);
    }

    fn forget(&mut self, old: Option<Entry>) {
        match old {
            Some(Entry::Spheres(list)) => self.spheres -= list.len(),
            Some(Entry::Unusable(_)) => self.unusable -= 1,
            None => {}
        }
    }

    /// Applies one message in planning frame `frame` (a leading `/` of a marker's frame is
    /// ignored), marker by marker (the type's doc has the rules).
    pub fn apply(&mut self, frame: &str, markers: &[MarkerInput<'_>]) -> ApplyReport {
        let mut report = ApplyReport::default();
        for (index, m) in markers.iter().enumerate() {
            let name = || format!("markers[{index}] (ns \"{}\", id {})", m.ns, m.id);
            match m.action {
                MARKER_ADD => match marker_spheres(m, frame) {
                    Ok(list) => self.set(m.ns, m.id, Entry::Spheres(list)),
                    Err(MarkerProblem::Refused(field, problem)) => report.refused.push(LiveSetError::Marker {
                        index,
                        ns: m.ns.to_string(),
                        id: m.id,
                        field,
                        problem,
                    }),
                    Err(MarkerProblem::Unusable(field, problem)) => {
                        report.unusable += 1;
                        self.set(m.ns, m.id, Entry::Unusable(format!("{}: {field} {problem}", name())));
                    }
                },
                MARKER_DELETE => {
                    let old = self.markers.get_mut(m.ns).and_then(|ids| ids.remove(&m.id));
                    self.forget(old);
                }
                MARKER_DELETEALL => *self = LiveSet::new(self.limit),
                a => {
                    report.unusable += 1;
                    let why = format!("{}: action is {a}: only ADD/MODIFY ({MARKER_ADD}), DELETE ({MARKER_DELETE}) and DELETEALL ({MARKER_DELETEALL}) are understood", name());
                    self.set(m.ns, m.id, Entry::Unusable(why));
                }
            }
        }
        report
    }
}

/// Why an ADD marker gives no spheres: refused (skipped) or unusable (hold), (field, problem).
enum MarkerProblem {
    Refused(&'static str, String),
    Unusable(&'static str, String),
}

/// A finite, positive, bounded scale component (m), or the problem.
fn scale_component(v: f64) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("is {v}"));
    }
    if v <= 0.0 {
        return Err(format!("is {v} m: an obstacle's size must be > 0"));
    }
    if v > 2.0 * MAX_COORDINATE_M {
        return Err(format!(
            "is {v:e} m: a size beyond {} m is not an obstacle of a tabletop arm",
            2.0 * MAX_COORDINATE_M
        ));
    }
    Ok(())
}

/// The conservative bounding spheres of an ADD marker.
fn marker_spheres(m: &MarkerInput<'_>, frame: &str) -> Result<Vec<Sphere>, MarkerProblem> {
    use MarkerProblem::{Refused, Unusable};
    let marker_frame = m.frame_id.strip_prefix('/').unwrap_or(m.frame_id);
    if marker_frame != frame {
        return Err(Unusable(
            "header.frame_id",
            format!(
                "is `{}`, not the planning frame `{frame}`: no transform is known, the obstacle cannot be placed",
                m.frame_id
            ),
        ));
    }
    let list = matches!(m.kind, MARKER_SPHERE_LIST | MARKER_CUBE_LIST);
    if !matches!(m.kind, MARKER_SPHERE | MARKER_CUBE | MARKER_CYLINDER) && !list {
        return Err(Unusable(
            "type",
            format!("is {}: an obstacle is a SPHERE ({MARKER_SPHERE}), CUBE ({MARKER_CUBE}), CYLINDER ({MARKER_CYLINDER}), SPHERE_LIST ({MARKER_SPHERE_LIST}) or CUBE_LIST ({MARKER_CUBE_LIST})", m.kind),
        ));
    }
    const POSITION: [&str; 3] = ["pose.position.x", "pose.position.y", "pose.position.z"];
    for (k, field) in POSITION.iter().enumerate() {
        coordinate(m.position_m[k]).map_err(|p| Refused(field, p))?;
    }
    const SCALE: [&str; 3] = ["scale.x", "scale.y", "scale.z"];
    for (k, field) in SCALE.iter().enumerate() {
        scale_component(m.scale_m[k]).map_err(|p| Refused(field, p))?;
    }
    let [x, y, z] = m.scale_m;
    let radius_m = 0.5
        * match m.kind {
            MARKER_SPHERE | MARKER_SPHERE_LIST => x.max(y).max(z),
            MARKER_CYLINDER => x.max(y).hypot(z),
            _ => (x * x + y * y + z * z).sqrt(),
        };
    let centre = Vector3::from(m.position_m);
    if !list {
        return Ok(vec![Sphere { center_m: centre, radius_m }]);
    }
    let [qx, qy, qz, qw] = m.orientation_xyzw;
    if ![qx, qy, qz, qw].iter().all(|v| v.is_finite()) {
        return Err(Refused("pose.orientation", format!("({qx}, {qy}, {qz}, {qw}) is not finite")));
    }
    let norm = (qx * qx + qy * qy + qz * qz + qw * qw).sqrt();
    let rotation = if norm == 0.0 {
        UnitQuaternion::identity()
    } else {
        UnitQuaternion::from_quaternion(Quaternion::new(qw, qx, qy, qz))
    };
    let mut out = Vec::with_capacity(m.points_m.len());
    for (k, p) in m.points_m.iter().enumerate() {
        let c = centre + rotation * Vector3::from(*p);
        for (a, axis) in ["x", "y", "z"].iter().enumerate() {
            if let Err(problem) = coordinate(c[a]) {
                return Err(Refused(
                    "points",
                    format!("[{k}].{axis} places an element at a coordinate that {problem}"),
                ));
            }
        }
        out.push(Sphere { center_m: c, radius_m });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn add<'a>(ns: &'a str, id: i32, p: [f64; 3], d: f64) -> MarkerInput<'a> {
        MarkerInput {
            frame_id: "base",
            ns,
            id,
            kind: MARKER_SPHERE,
            action: MARKER_ADD,
            position_m: p,
            orientation_xyzw: [0.0; 4],
            scale_m: [d; 3],
            points_m: &[],
        }
    }

    #[test]
    fn config_defaults_are_valid_and_errors_name_the_field() {
        GuardConfig::default().validate().unwrap();
        assert_eq!(GuardConfig::default().margin_m, DEFAULT_MIN_CLEARANCE_M);
        let e = GuardConfig { approach_time_s: 0.0, ..GuardConfig::default() }.validate().unwrap_err().to_string();
        assert!(e.starts_with("guard `approach_time_s`: 0"), "{e}");
    }

    #[test]
    fn allowed_decrease_is_continuous_at_the_band_edge_and_zero_at_the_floor() {
        let model = ArmModel::new("base", [0.035, 0.025, 0.02, 0.005], 0.055).unwrap();
        let g = Guard::new(model, "base", &[], GuardConfig::default()).unwrap();
        let below = g.allowed_decrease(DEFAULT_SLOW_DISTANCE_M - 1e-12, 0.025);
        let above = g.allowed_decrease(DEFAULT_SLOW_DISTANCE_M + 1e-12, 0.025);
        assert!((below - above).abs() < 1e-11, "{below} {above}");
        assert_eq!(g.allowed_decrease(0.005 + APPROACH_RESERVE_M, 0.025), 0.0);
        assert_eq!(g.allowed_decrease(0.005, 0.025), 0.0);
        // Never more than the excess above the floor.
        for c in [0.006, 0.01, 0.019] {
            assert!(g.allowed_decrease(c, 1.0) < c - 0.005 - APPROACH_RESERVE_M);
        }
    }

    fn set_of(markers: &[MarkerInput<'_>]) -> (LiveSet, ApplyReport) {
        let mut set = LiveSet::new(DEFAULT_MAX_LIVE_SPHERES);
        let report = set.apply("base", markers);
        (set, report)
    }

    #[test]
    fn markers_add_replace_delete_and_clear() {
        let (mut set, report) = set_of(&[
            add("a", 1, [0.1, 0.0, 0.2], 0.04),
            add("a", 2, [0.2, 0.0, 0.2], 0.02),
            add("b", 1, [0.0, 0.1, 0.2], 0.02),
        ]);
        assert_eq!(report, ApplyReport::default());
        assert_eq!(set.spheres().len(), 3);
        assert_eq!(set.spheres()[0].sphere.radius_m, 0.02);
        // MODIFY (= ADD) replaces in place; DELETE removes by (ns, id) only.
        let mut modify = add("a", 1, [0.1, 0.0, 0.3], 0.06);
        modify.frame_id = "/base";
        let delete = MarkerInput { action: MARKER_DELETE, kind: 0, frame_id: "", ..add("a", 2, [0.0; 3], 0.0) };
        set.apply("base", &[modify, delete]);
        assert_eq!(set.spheres().len(), 2);
        assert_eq!(set.spheres()[0].sphere, Sphere { center_m: Vector3::new(0.1, 0.0, 0.3), radius_m: 0.03 });
        assert_eq!((&*set.spheres()[1].ns, set.spheres()[1].id), ("b", 1));
        let clear = MarkerInput { action: MARKER_DELETEALL, ..delete };
        set.apply("base", &[clear, add("c", 0, [0.0, 0.0, 0.3], 0.01)]);
        assert_eq!(set.spheres().len(), 1);
        assert_eq!(&*set.spheres()[0].ns, "c");
        assert_eq!(set.snapshot(), LiveUpdate { spheres: set.spheres(), hold: None });
    }

    #[test]
    fn cubes_cylinders_and_lists_get_conservative_bounding_spheres() {
        let cube = MarkerInput { kind: MARKER_CUBE, scale_m: [0.02, 0.04, 0.04], ..add("c", 1, [0.3, 0.0, 0.1], 0.0) };
        let cylinder =
            MarkerInput { kind: MARKER_CYLINDER, scale_m: [0.03, 0.02, 0.08], ..add("c", 2, [0.3, 0.1, 0.1], 0.0) };
        let ellipsoid = MarkerInput { scale_m: [0.02, 0.03, 0.01], ..add("c", 3, [0.3, 0.2, 0.1], 0.0) };
        let points = [[0.1, 0.0, 0.0], [0.0, 0.0, 0.2]];
        // Turned 90 degrees about z: the point (0.1, 0, 0) lands at (0, 0.1, 0) from the pose.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let list = MarkerInput {
            kind: MARKER_SPHERE_LIST,
            orientation_xyzw: [0.0, 0.0, h, h],
            points_m: &points,
            ..add("c", 4, [0.2, 0.0, 0.1], 0.02)
        };
        let cubes = MarkerInput { kind: MARKER_CUBE_LIST, points_m: &points, ..add("c", 5, [0.0, 0.3, 0.1], 0.02) };
        let (set, report) = set_of(&[cube, cylinder, ellipsoid, list, cubes]);
        assert_eq!(report, ApplyReport::default());
        let s: Vec<Sphere> = set.spheres().iter().map(|l| l.sphere).collect();
        assert_eq!(s.len(), 7);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(s[0].radius_m, 0.5 * (0.02f64.powi(2) + 2.0 * 0.04f64.powi(2)).sqrt()), "{s:?}");
        assert!(close(s[1].radius_m, 0.5 * 0.03f64.hypot(0.08)));
        assert!(close(s[2].radius_m, 0.015));
        assert!((s[3].center_m - Vector3::new(0.2, 0.1, 0.1)).norm() < 1e-12, "{:?}", s[3]);
        assert!((s[4].center_m - Vector3::new(0.2, 0.0, 0.3)).norm() < 1e-12);
        assert!(close(s[3].radius_m, 0.01));
        // No orientation (all zero) is the identity; a cube element's corners are inside.
        assert!((s[5].center_m - Vector3::new(0.1, 0.3, 0.1)).norm() < 1e-12);
        assert!(close(s[5].radius_m, 0.5 * 3f64.sqrt() * 0.02));
        // Every corner of the cube lies in its sphere, every rim point of the cylinder in its.
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let corner = Vector3::new(0.3 + sx * 0.01, sy * 0.02, 0.1 + sz * 0.02);
                    assert!((corner - s[0].center_m).norm() <= s[0].radius_m + 1e-15);
                }
            }
            let rim = Vector3::new(0.3 + 0.015, 0.1, 0.1 + sx * 0.04);
            assert!((rim - s[1].center_m).norm() <= s[1].radius_m + 1e-15);
        }
    }

    #[test]
    fn a_refused_marker_is_named_and_skipped_and_the_others_apply() {
        let (mut set, _) = set_of(&[add("live", 1, [0.1, 0.0, 0.2], 0.04)]);
        let cases: Vec<(MarkerInput, &str)> = vec![
            (add("live", 7, [0.1, 0.0, 0.2], f64::NAN), "markers[2] (ns \"live\", id 7): scale.x is NaN"),
            (add("live", 7, [0.1, f64::INFINITY, 0.2], 0.02), "markers[2] (ns \"live\", id 7): pose.position.y is inf"),
            (
                add("live", 7, [0.1, 0.0, -1e3], 0.02),
                "markers[2] (ns \"live\", id 7): pose.position.z is -1e3 m: beyond 10 m",
            ),
            (
                add("live", 7, [0.1, 0.0, 0.2], -0.02),
                "markers[2] (ns \"live\", id 7): scale.x is -0.02 m: an obstacle's size must be > 0",
            ),
            (add("live", 7, [0.1, 0.0, 0.2], 0.0), "scale.x is 0 m"),
            (
                MarkerInput {
                    kind: MARKER_SPHERE_LIST,
                    points_m: &[[0.0, 0.0, 20.0]],
                    ..add("live", 7, [0.1, 0.0, 0.2], 0.02)
                },
                "markers[2] (ns \"live\", id 7): points [0].z places an element at a coordinate that is 2.02e1 m",
            ),
            (
                MarkerInput {
                    kind: MARKER_CUBE_LIST,
                    orientation_xyzw: [f64::NAN, 0.0, 0.0, 1.0],
                    ..add("live", 7, [0.1, 0.0, 0.2], 0.02)
                },
                "markers[2] (ns \"live\", id 7): pose.orientation (NaN, 0, 0, 1) is not finite",
            ),
        ];
        for (bad, expected) in cases {
            let before = set.clone();
            let report =
                set.apply("base", &[add("live", 2, [0.2, 0.0, 0.2], 0.02), add("live", 1, [0.3, 0.0, 0.2], 0.02), bad]);
            assert_eq!(report.refused.len(), 1, "{report:?}");
            let e = report.refused[0].to_string();
            assert!(e.contains(expected), "{e} does not contain {expected}");
            assert_eq!(report.unusable, 0);
            // The valid markers of the same message applied; the refused key is untouched.
            assert_eq!(set.spheres().len(), 2);
            assert_eq!(set.spheres()[0].sphere.center_m.x, 0.3);
            assert_eq!(set.spheres()[1].id, 2);
            assert!(!set.spheres().iter().any(|l| l.id == 7));
            assert_eq!(set.hold(), None);
            set = before;
        }
    }

    #[test]
    fn an_unresolvable_frame_an_unknown_type_or_action_or_too_many_spheres_hold() {
        let cases: Vec<(MarkerInput, &str)> = vec![
            (
                MarkerInput { frame_id: "world", ..add("live", 7, [0.1, 0.0, 0.2], 0.02) },
                "markers[1] (ns \"live\", id 7): header.frame_id is `world`, not the planning frame `base`",
            ),
            (MarkerInput { frame_id: "", ..add("live", 7, [0.1, 0.0, 0.2], 0.02) }, "header.frame_id is ``"),
            (
                MarkerInput { kind: 9, ..add("live", 7, [0.1, 0.0, 0.2], 0.02) },
                "markers[1] (ns \"live\", id 7): type is 9",
            ),
            (MarkerInput { kind: 42, ..add("live", 7, [0.1, 0.0, 0.2], 0.02) }, "type is 42"),
            (
                MarkerInput { action: 1, ..add("live", 7, [0.1, 0.0, 0.2], 0.02) },
                "markers[1] (ns \"live\", id 7): action is 1",
            ),
        ];
        for (bad, expected) in cases {
            let (mut set, report) = set_of(&[add("live", 1, [0.3, 0.0, 0.2], 0.02), bad]);
            assert_eq!(report.unusable, 1);
            assert!(report.refused.is_empty());
            let why = set.hold().expect("holds");
            assert!(why.contains(expected), "{why} does not contain {expected}");
            // The valid marker applied; the snapshot holds.
            assert_eq!(set.sphere_count(), 1);
            let snap = set.snapshot();
            assert_eq!(snap.hold.as_deref(), Some(why.as_str()));
            // A message without the key does not lift it; a usable marker of the key does.
            set.apply("base", &[add("other", 1, [0.3, 0.1, 0.2], 0.02)]);
            assert!(set.hold().is_some());
            set.apply("base", &[add("live", 7, [0.1, 0.0, 0.2], 0.02)]);
            assert_eq!(set.hold(), None);
            assert_eq!(set.sphere_count(), 3);
        }
        // DELETE of the key and DELETEALL lift it too.
        let world = MarkerInput { frame_id: "world", ..add("live", 7, [0.1, 0.0, 0.2], 0.02) };
        let (mut set, _) = set_of(&[world]);
        let delete = MarkerInput { action: MARKER_DELETE, ..world };
        set.apply("base", &[delete]);
        assert_eq!(set.hold(), None);
        set.apply("base", &[world, world, MarkerInput { id: 8, ..world }]);
        assert_eq!(set.hold().unwrap(), "markers[1] (ns \"live\", id 7): header.frame_id is `world`, not the planning frame `base`: no transform is known, the obstacle cannot be placed (and 1 more unusable markers)");
        set.apply("base", &[MarkerInput { action: MARKER_DELETEALL, ..world }]);
        assert_eq!(set.hold(), None);
        // Beyond the limit the set holds; deleting back under it lifts the hold.
        let many: Vec<MarkerInput> =
            (0..=DEFAULT_MAX_LIVE_SPHERES as i32).map(|i| add("many", i, [0.0, 0.0, 0.5], 0.01)).collect();
        let (mut set, report) = set_of(&many);
        assert_eq!(report, ApplyReport::default());
        assert_eq!(
            set.hold().unwrap(),
            LiveSetError::TooMany { count: DEFAULT_MAX_LIVE_SPHERES + 1, limit: DEFAULT_MAX_LIVE_SPHERES }.to_string()
        );
        assert!(set.snapshot().spheres.is_empty());
        set.apply("base", &[MarkerInput { action: MARKER_DELETE, ..many[3] }]);
        assert_eq!(set.hold(), None);
        assert_eq!(set.snapshot().spheres.len(), DEFAULT_MAX_LIVE_SPHERES);
    }

    #[test]
    fn a_holding_guard_halts_every_step_and_refuses_every_motion() {
        let model = ArmModel::new("base", [0.035, 0.025, 0.02, 0.005], 0.055).unwrap();
        let mut g = Guard::new(model, "base", &[], GuardConfig::default()).unwrap();
        let q = JointVector::from_row_slice(&[0.0, 0.3, -0.3, 0.0, -1.2, 0.0]);
        let q_next = q + JointVector::repeat(0.001);
        assert_eq!(g.check(&q, &q_next, 0.025).action, GuardAction::Clear);
        let (set, _) = set_of(&[MarkerInput { frame_id: "world", ..add("live", 7, [0.1, 0.0, 0.2], 0.02) }]);
        g.apply_update(set.snapshot()).unwrap();
        let v = g.check(&q, &q_next, 0.025);
        assert!(matches!(&v.action, GuardAction::Halted(HaltReason::ObstacleInput(_))), "{v:?}");
        assert_eq!(v.q_cmd, q);
        assert_eq!(v.status_code(), Some(StatusCode::HaltForCollision));
        assert!(
            v.to_string().contains(
                "holding the arm until a usable message: markers[0] (ns \"live\", id 7): header.frame_id is `world`"
            ),
            "{v}"
        );
        let e = g.check_motion(&[q, q_next]).unwrap_err();
        assert!(matches!(e, MotionBlocked::Hold(_)) && e.segment().is_none(), "{e}");
        // A usable update lifts the hold.
        let (set, _) = set_of(&[add("live", 7, [0.1, 0.0, 0.2], 0.02)]);
        g.apply_update(set.snapshot()).unwrap();
        assert_eq!(g.hold(), None);
        assert_eq!(g.live().len(), 1);
        assert!(g.check_motion(&[q, q_next]).is_ok());
        // A set the guard cannot take (over its own limit) holds too.
        let small = GuardConfig { max_live_spheres: 1, ..GuardConfig::default() };
        g = Guard::new(g.model().clone(), "base", &[], small).unwrap();
        let two = LiveUpdate { spheres: [set.spheres(), set.spheres()].concat(), hold: None };
        assert_eq!(g.apply_update(two).unwrap_err(), LiveSetError::TooMany { count: 2, limit: 1 });
        assert!(g.hold().unwrap().contains("2 live spheres: at most 1"));
    }
}
