//! The online whole-arm clearance guard and its rules (the room's doc has them).

use std::sync::Arc;

use super::config::{GuardConfig, GuardError};
use super::live::{coordinate_problem, within_limit, LiveSetError, LiveShape, LiveSphere, LiveUpdate};
use super::verdict::{GuardAction, GuardStep, HaltReason, InvalidInput, MotionBlocked, ObstacleId, PathCollision};
use crate::arm::model::{ArmModel, Clearance};
use crate::arm::scene::Scene;
use crate::arm::self_collision::SelfPairs;
use crate::arm::shape::{Obstacle, Shape};
use crate::arm::sphere::{Sphere, SpherePart, Unfit, MAX_COORDINATE_M};
use crate::arm::swept::Collision;
use crate::arm::validity::Validity;
use crate::kinematics::JointVector;

/// Reserve above the margin (m) that the approach limit keeps: its floor is margin + reserve.
pub const APPROACH_RESERVE_M: f64 = 1e-5;

/// How far below its start's clearance (m) a step from inside the margin may be certified
/// (rule 3 of the module doc).
pub const ESCAPE_TOLERANCE_M: f64 = 1e-4;

/// A step scaled below this fraction is a halt ([`HaltReason::ApproachLimit`]).
pub const HALT_SCALE: f64 = 1e-3;

/// Bisections of the scale when the linear guess does not hold (resolution 2^-12 of it).
const SCALE_BISECTIONS: usize = 12;

/// The online whole-arm clearance guard: the validity test (arm model, obstacles, margin) and
/// the rules.
#[derive(Clone, Debug)]
pub struct Guard {
    /// The test, its spheres the scene's, then the live ones, its shapes likewise; its margin
    /// `config.margin_m`.
    pub(super) validity: Validity,
    pub(super) frame: String,
    pub(super) config: GuardConfig,
    pub(super) scene_count: usize,
    pub(super) scene_shape_count: usize,
    pub(super) live: Vec<LiveSphere>,
    pub(super) live_shapes: Vec<LiveShape>,
    /// Why the `obstacles` input holds the arm ([`LiveUpdate::hold`]); None: usable.
    pub(super) hold: Option<Arc<str>>,
    /// The first live obstacle of unknown motion at the last [`Guard::place_live_over`] (its
    /// index) and what a halt it causes says (made once when it becomes stale).
    pub(super) stale: Option<(usize, Arc<str>)>,
    /// The link-volume pairs of rule 4 (`super::self_check`), the margin's.
    pub(super) self_pairs: SelfPairs,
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
        // The obstacle rules' test; rule 4 (self-collision) has its own pairs (`super::self_check`).
        let validity = Validity::with_tracker_rules(model, scene_spheres.to_vec(), config.margin_m)
            .map_err(|e| GuardError::Config { field: "model", message: e.to_string() })?;
        let self_pairs = validity.self_pairs().clone();
        Ok(Guard {
            validity: validity.without_self_collision(),
            self_pairs,
            frame: frame.to_string(),
            config,
            scene_count: scene_spheres.len(),
            scene_shape_count: 0,
            live: Vec::new(),
            live_shapes: Vec::new(),
            hold: None,
            stale: None,
        })
    }

    /// The guard of `scene`: its frame, capsule radii, base column, obstacles and shapes.
    pub fn for_scene(scene: &Scene, config: GuardConfig) -> Result<Guard, GuardError> {
        let model = ArmModel::new(&scene.frame, scene.arm.link_radii, scene.arm.base_column_radius_m)?;
        Guard::new(model, &scene.frame, &scene.obstacles, config).map(|g| g.with_shapes(scene.shapes.clone()))
    }

    /// The same guard with the fixed shapes `shapes` (checked by the scene parser) besides its
    /// spheres (its live shapes dropped).
    pub fn with_shapes(mut self, shapes: Vec<Obstacle>) -> Guard {
        self.scene_shape_count = shapes.len();
        self.live_shapes.clear();
        self.validity = self.validity.with_shapes(shapes);
        self
    }

    /// Whether the guard has any obstacle to keep the arm from (spheres or shapes).
    pub fn has_obstacles(&self) -> bool {
        !(self.validity.spheres().is_empty() && self.validity.shapes().is_empty())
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

    /// The scene's shapes (boxes, cylinders, planes; [`Guard::with_shapes`]).
    pub fn scene_shapes(&self) -> &[Obstacle] {
        &self.validity.shapes()[..self.scene_shape_count]
    }

    /// The live boxes and cylinders (after the scene's shapes in the obstacle indices).
    pub fn live_shapes(&self) -> &[LiveShape] {
        &self.live_shapes
    }

    /// Which obstacle index `i` of [`Guard::spheres`] (then of the shapes after them: the
    /// scene's, then the live ones) is.
    pub fn obstacle_id(&self, i: usize) -> ObstacleId {
        let spheres = self.validity.spheres().len();
        if i >= spheres {
            let k = i - spheres;
            match k.checked_sub(self.scene_shape_count) {
                None => ObstacleId::Shape(self.validity.shapes()[k].name()),
                Some(j) => {
                    let l = &self.live_shapes[j];
                    ObstacleId::LiveShape { kind: l.obstacle.kind(), ns: Arc::clone(&l.ns), id: l.id }
                }
            }
        } else if i < self.scene_count {
            ObstacleId::Scene(i)
        } else {
            let l = &self.live[i - self.scene_count];
            ObstacleId::Live { ns: Arc::clone(&l.ns), id: l.id }
        }
    }

    /// Replaces the live set wholesale with the spheres `live` (no live shapes); see
    /// [`Guard::set_live_obstacles`].
    pub fn set_live(&mut self, live: Vec<LiveSphere>) -> Result<(), LiveSetError> {
        self.set_live_obstacles(live, Vec::new())
    }

    /// Replaces the live set wholesale: spheres `live` and boxes and cylinders `shapes`; an
    /// invalid one (named in the error) or more than [`GuardConfig::max_live_spheres`]
    /// together leave it unchanged. Allocates only when the set grows past what it held.
    pub fn set_live_obstacles(&mut self, live: Vec<LiveSphere>, shapes: Vec<LiveShape>) -> Result<(), LiveSetError> {
        within_limit(live.len(), shapes.len(), self.config.max_live_spheres)?;
        for (index, l) in live.iter().enumerate() {
            if let Err((field, problem)) = check_sphere(&l.sphere) {
                return Err(LiveSetError::Sphere { index, ns: l.ns.to_string(), id: l.id, field, problem });
            }
        }
        for (index, l) in shapes.iter().enumerate() {
            if let Err((field, problem)) = check_live_shape(&l.obstacle) {
                return Err(LiveSetError::Shape { index, ns: l.ns.to_string(), id: l.id, field, problem });
            }
        }
        let spheres = self.validity.spheres_mut();
        spheres.truncate(self.scene_count);
        spheres.extend(live.iter().map(|l| l.sphere));
        let all_shapes = self.validity.shapes_mut();
        all_shapes.truncate(self.scene_shape_count);
        all_shapes.extend(shapes.iter().map(|l| l.obstacle));
        self.live = live;
        self.live_shapes = shapes;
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
        match self.set_live_obstacles(update.spheres, update.shapes) {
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
        self.validity.shapes_mut().truncate(self.scene_shape_count);
        self.live.clear();
        self.live_shapes.clear();
        self.hold = None;
        self.stale = None;
    }

    /// The arm's smallest clearance at `q_rad` against every obstacle.
    pub fn clearance(&self, q_rad: &JointVector) -> Clearance {
        self.validity.clearance(q_rad)
    }

    /// The arm's smallest clearance at `q_rad` against the live obstacles alone (where they are
    /// placed), the ones no plan knew: +∞ without any.
    pub fn live_clearance(&self, q_rad: &JointVector) -> Clearance {
        let spheres = &self.validity.spheres()[self.scene_count..];
        let shapes = &self.validity.shapes()[self.scene_shape_count..];
        crate::arm::model::obstacle_clearance(self.validity.model(), q_rad, spheres, shapes)
    }

    fn obstacle_of(&self, c: &Clearance) -> Option<ObstacleId> {
        self.has_obstacles().then(|| self.obstacle_id(c.obstacle))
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
        let step = self.check_rules(q_prev, q_next, dt_s);
        let mut step = self.check_self(q_prev, step);
        // A halt by an obstacle of unknown motion says so.
        if let (Some((i, note)), GuardAction::Halted(reason)) = (&self.stale, &step.action) {
            let by = match reason {
                HaltReason::Collision { collision, .. } => collision.obstacle,
                HaltReason::ApproachLimit | HaltReason::InsideMargin => step.nearest.obstacle,
                _ => usize::MAX,
            };
            if by == *i {
                step.action = GuardAction::Halted(HaltReason::UnknownMotion(Arc::clone(note)));
            }
        }
        step
    }

    fn check_rules(&self, q_prev: &JointVector, q_next: &JointVector, dt_s: f64) -> GuardStep {
        let invalid = invalid_input(q_prev, q_next, dt_s);
        let prev = self.clearance(q_prev);
        if let Some(what) = invalid {
            return self.halted(q_prev, prev, HaltReason::InvalidInput(what), f64::INFINITY);
        }
        if let Some(why) = &self.hold {
            return self.halted(q_prev, prev, HaltReason::ObstacleInput(Arc::clone(why)), f64::INFINITY);
        }
        if !self.has_obstacles() {
            return self.unobstructed(q_next, prev);
        }
        let next = self.clearance(q_next);
        if prev.clearance_m < self.validity.margin_m() {
            return self.leave_margin(q_prev, q_next, prev, next);
        }
        // Rule 1: the approach limit.
        let allowed = self.allowed_decrease(prev.clearance_m, dt_s);
        match self.approach_limit(q_prev, q_next, prev.clearance_m, next, allowed) {
            Some(step) => self.certified_step(q_prev, prev, step, allowed),
            None => self.halted(q_prev, prev, HaltReason::ApproachLimit, allowed),
        }
    }

    /// `q_prev` held (zero velocity) for `reason`, the arm at clearance `prev`.
    pub(super) fn halted(&self, q_prev: &JointVector, prev: Clearance, reason: HaltReason, allowed: f64) -> GuardStep {
        let c_prev = prev.clearance_m;
        GuardStep {
            q_cmd: *q_prev,
            scale: 0.0,
            clearance_m: c_prev,
            nearest: prev,
            obstacle: self.obstacle_of(&prev),
            clearance_prev_m: c_prev,
            certified_m: c_prev,
            allowed_decrease_m: allowed,
            margin_m: self.validity.margin_m(),
            action: GuardAction::Halted(reason),
        }
    }

    /// `q_prev` held because the step is not certified ([`HaltReason::Collision`]).
    fn collision_halt(&self, q_prev: &JointVector, prev: Clearance, collision: Collision, allowed: f64) -> GuardStep {
        let obstacle = self.obstacle_id(collision.obstacle);
        self.halted(q_prev, prev, HaltReason::Collision { collision, obstacle }, allowed)
    }

    /// No obstacles: the step is sent whole.
    fn unobstructed(&self, q_next: &JointVector, prev: Clearance) -> GuardStep {
        GuardStep {
            q_cmd: *q_next,
            scale: 1.0,
            clearance_m: f64::INFINITY,
            nearest: prev,
            obstacle: None,
            clearance_prev_m: f64::INFINITY,
            certified_m: f64::INFINITY,
            allowed_decrease_m: f64::INFINITY,
            margin_m: self.validity.margin_m(),
            action: GuardAction::Clear,
        }
    }

    /// Rule 3: inside the margin, only a step that increases the clearance, certified at the
    /// start's clearance less [`ESCAPE_TOLERANCE_M`].
    fn leave_margin(&self, q_prev: &JointVector, q_next: &JointVector, prev: Clearance, next: Clearance) -> GuardStep {
        let c_prev = prev.clearance_m;
        if next.clearance_m <= c_prev {
            return self.halted(q_prev, prev, HaltReason::InsideMargin, f64::INFINITY);
        }
        match self.validity.certify_clearance(q_prev, q_next, c_prev - ESCAPE_TOLERANCE_M) {
            Err(collision) => self.collision_halt(q_prev, prev, collision, f64::INFINITY),
            Ok(lb) => GuardStep {
                q_cmd: *q_next,
                scale: 1.0,
                clearance_m: next.clearance_m,
                nearest: next,
                obstacle: self.obstacle_of(&next),
                clearance_prev_m: c_prev,
                certified_m: lb,
                allowed_decrease_m: f64::INFINITY,
                margin_m: self.validity.margin_m(),
                action: GuardAction::Leaving,
            },
        }
    }

    /// Rule 1: the step within the approach limit `allowed` (m) from clearance `c_prev`: the
    /// whole step, or the largest scale found (linear guess, then bisection) with its command
    /// and clearance; None below [`HALT_SCALE`].
    fn approach_limit(
        &self,
        q_prev: &JointVector,
        q_next: &JointVector,
        c_prev: f64,
        next: Clearance,
        allowed: f64,
    ) -> Option<(f64, JointVector, Clearance)> {
        let dq = q_next - q_prev;
        let decrease = c_prev - next.clearance_m;
        if decrease <= allowed {
            return Some((1.0, *q_next, next));
        }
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
            Some((s, c)) if s >= HALT_SCALE => Some((s, q_prev + s * dq, c)),
            _ => None,
        }
    }

    /// Rule 2: the motion actually commanded, `(scale, q_cmd, clearance at q_cmd)`, certified
    /// at the margin, else held.
    fn certified_step(
        &self,
        q_prev: &JointVector,
        prev: Clearance,
        (scale, q_cmd, at_cmd): (f64, JointVector, Clearance),
        allowed: f64,
    ) -> GuardStep {
        match self.validity.check_motion_clearance(q_prev, &q_cmd) {
            Err(collision) => self.collision_halt(q_prev, prev, collision, allowed),
            Ok(lb) => GuardStep {
                q_cmd,
                scale,
                clearance_m: at_cmd.clearance_m,
                nearest: at_cmd,
                obstacle: self.obstacle_of(&at_cmd),
                clearance_prev_m: prev.clearance_m,
                certified_m: lb,
                allowed_decrease_m: allowed,
                margin_m: self.validity.margin_m(),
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

/// The first input that is not finite (a period must be a finite time > 0), if any.
fn invalid_input(q_prev: &JointVector, q_next: &JointVector, dt_s: f64) -> Option<InvalidInput> {
    if let Some(j) = q_prev.iter().position(|v| !v.is_finite()) {
        Some(InvalidInput::QPrev(j))
    } else if let Some(j) = q_next.iter().position(|v| !v.is_finite()) {
        Some(InvalidInput::QNext(j))
    } else if !(dt_s.is_finite() && dt_s > 0.0) {
        Some(InvalidInput::Period)
    } else {
        None
    }
}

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

/// A live box or cylinder that can be checked, or the field and the problem.
fn check_live_shape(o: &Obstacle) -> Result<(), (&'static str, String)> {
    const AXES: [&str; 3] = ["center_m.x", "center_m.y", "center_m.z"];
    let (center, sizes): (_, [(&'static str, f64); 3]) = match &o.shape {
        Shape::Sphere(s) => return check_sphere(s),
        Shape::Box(b) => (
            b.center_m,
            [
                ("half_extents_m.x", b.half_extents_m.x),
                ("half_extents_m.y", b.half_extents_m.y),
                ("half_extents_m.z", b.half_extents_m.z),
            ],
        ),
        Shape::Cylinder(c) => {
            (c.center_m, [("radius_m", c.radius_m), ("half_length_m", c.half_length_m), ("radius_m", c.radius_m)])
        }
        Shape::Plane(_) => {
            return Err(("shape", "is a plane: live obstacles are spheres, boxes and cylinders".to_string()))
        }
    };
    for (k, axis) in AXES.iter().enumerate() {
        if let Err(unfit) = crate::arm::sphere::check_coordinate(center[k]) {
            return Err((axis, coordinate_problem(center[k], unfit)));
        }
    }
    for (field, v) in sizes {
        if !(v > 0.0 && v <= MAX_COORDINATE_M) {
            return Err((field, format!("is {v} m: must be in (0, {MAX_COORDINATE_M}] m")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::test_markers::{add, set_of};
    use super::*;
    use crate::dik::guard::{MarkerInput, DEFAULT_SLOW_DISTANCE_M};
    use crate::dik::modes::status::StatusCode;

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

    #[test]
    fn a_moving_sphere_is_judged_where_it_can_be_while_the_command_is_carried_out() {
        let model = ArmModel::new("base", [0.035, 0.025, 0.02, 0.005], 0.055).unwrap();
        let mut g = Guard::new(model, "base", &[], GuardConfig::default()).unwrap();
        let q = JointVector::from_row_slice(&[0.0, 0.3, -0.3, 0.0, -1.2, 0.0]);
        let q_next = q + JointVector::repeat(0.001);
        let tool = g.model().chain().forward(&q).translation.vector;
        // A 10 mm sphere 60 mm above the tool, falling at 0.2 m/s (two stamped poses 25 ms apart).
        let at = |t: f64| [tool.x, tool.y, tool.z + 0.065 - 0.2 * (t - 10.0)];
        let mut set = super::super::live::LiveSet::default();
        for t in [9.975, 10.0] {
            set.apply("base", &[MarkerInput { stamp_s: t, ..add("fall", 1, at(t), 0.02) }]);
        }
        g.apply_update(set.snapshot()).unwrap();
        assert!(g.has_moving_live());
        assert!((g.obstacle_motion(0).speed_m_s() - 0.2).abs() < 1e-9);
        // Where it is now the step is clear; over the next 0.3 s it can reach the tool.
        g.place_live_at(10.0);
        assert_eq!(g.check(&q, &q_next, 0.025).action, GuardAction::Clear);
        g.place_live_over(10.0, 10.3);
        let v = g.check(&q, &q_next, 0.025);
        assert!(v.action.is_halt(), "{v:?}");
        // The measured arm: clear of it now, within the margin once it has fallen 55 mm.
        assert_eq!(g.contact(&q, 10.0), None);
        let contact = g.contact(&q, 10.25).expect("a contact");
        assert!((contact.speed_m_s - 0.2).abs() < 1e-9);
        assert!(
            contact.to_string().contains("from live sphere (ns \"fall\", id 1) (moving at 0.200 m/s), margin 5.00 mm"),
            "{contact}"
        );
        // Unknown motion after the timeout: it grows from its last pose at 2 m/s, and the halt
        // says why.
        g.place_live_over(10.3, 10.4);
        assert!(g.spheres()[0].radius_m > 0.8);
        let v = g.check(&q, &q_next, 0.025);
        assert!(matches!(v.action, GuardAction::Halted(HaltReason::UnknownMotion(_))), "{v:?}");
        assert!(v.to_string().contains("halted: live sphere (ns \"fall\", id 1), last seen moving at 0.200 m/s, has had no pose for more than ~obstacle_timeout_s (0.25 s): its motion is unknown"), "{v}");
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
        let two = LiveUpdate { spheres: [set.spheres(), set.spheres()].concat(), shapes: vec![], hold: None };
        assert_eq!(g.apply_update(two).unwrap_err(), LiveSetError::TooMany { count: 2, limit: 1 });
        assert!(g.hold().unwrap().contains("2 live spheres: at most 1"));
    }

    #[test]
    fn live_boxes_and_cylinders_are_checked_after_the_scene_shapes_and_named_by_their_marker() {
        use crate::arm::shape::{Plane, ShapeId, ShapeKind};
        use crate::dik::guard::{MARKER_CUBE, MARKER_CYLINDER};
        use nalgebra::Vector3;
        let model = ArmModel::new("base", [0.035, 0.025, 0.02, 0.005], 0.055).unwrap();
        let floor = Obstacle::new(
            Shape::Plane(Plane { point_m: Vector3::new(0.0, 0.0, -1.0), normal: Vector3::z() }),
            ShapeId::new("floor").unwrap(),
        );
        let mut g = Guard::new(model, "base", &[], GuardConfig::default()).unwrap().with_shapes(vec![floor]);
        let q = JointVector::from_row_slice(&[0.0, 0.3, -0.3, 0.0, -1.2, 0.0]);
        let without = g.clearance(&q);
        assert_eq!(g.obstacle_id(without.obstacle).to_string(), "plane `floor`");
        // A box round the arm's reach and a post far away: the box is nearest, inside the margin.
        let cube = MarkerInput { kind: MARKER_CUBE, scale_m: [0.6, 0.6, 0.6], ..add("c", 1, [0.2, 0.0, 0.2], 0.0) };
        let post =
            MarkerInput { kind: MARKER_CYLINDER, scale_m: [0.02, 0.02, 0.1], ..add("p", 2, [0.0, 2.0, 0.0], 0.0) };
        let (set, _) = set_of(&[cube, post, add("s", 3, [0.0, -2.0, 0.0], 0.02)]);
        g.apply_update(set.snapshot()).unwrap();
        assert_eq!((g.live().len(), g.live_shapes().len(), g.scene_shapes().len()), (1, 2, 1));
        assert_eq!(g.validity().shapes().len(), 3);
        let c = g.clearance(&q);
        assert!(c.clearance_m < 0.0, "{c:?}");
        let id = g.obstacle_id(c.obstacle);
        assert_eq!(id, ObstacleId::LiveShape { kind: ShapeKind::Box, ns: "c".into(), id: 1 });
        assert_eq!(id.to_string(), "live box (ns \"c\", id 1)");
        let last = g.spheres().len() + 2;
        assert_eq!(g.obstacle_id(last).to_string(), "live cylinder (ns \"p\", id 2)");
        let v = g.check(&q, &(q + JointVector::repeat(1e-4)), 0.025);
        assert!(v.action.is_halt(), "{v:?}");
        assert_eq!(v.obstacle, Some(id));
        // The live shapes count against the limit with the spheres; clearing leaves the scene's.
        let small = GuardConfig { max_live_spheres: 2, ..GuardConfig::default() };
        let mut tight = Guard::new(g.model().clone(), "base", &[], small).unwrap().with_shapes(vec![floor]);
        let e = tight.apply_update(set.snapshot()).unwrap_err();
        assert_eq!(e.to_string(), "3 live obstacles (2 of them boxes or cylinders): at most 2 (~max_live_spheres)");
        g.clear_live();
        assert_eq!(g.validity().shapes().len(), 1);
        assert_eq!(g.clearance(&q), without);
    }
}
