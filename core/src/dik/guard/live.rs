//! The guard's live input: the `obstacles` topic's markers as spheres, exact boxes and
//! cylinders ([`LiveSet`], [`MarkerInput`], the `MARKER_*` constants), and the live set's count
//! rule.

use std::collections::BTreeMap;
use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use thiserror::Error;

use super::config::DEFAULT_MAX_LIVE_SPHERES;
use super::motion::{MotionLimits, ObstacleMotion, Track, TrackProblem};
use crate::arm::shape::{Cuboid, Cylinder, Obstacle, Shape, ShapeId};
use crate::arm::sphere::{check_coordinate, Sphere, Unfit, MAX_COORDINATE_M};
use crate::frames::{FrameError, FrameTree};

/// `visualization_msgs/Marker` constants the live set reads (the ROS side checks they match).
pub const MARKER_CUBE: i32 = 1;
pub const MARKER_SPHERE: i32 = 2;
pub const MARKER_CYLINDER: i32 = 3;
pub const MARKER_CUBE_LIST: i32 = 6;
pub const MARKER_SPHERE_LIST: i32 = 7;
/// ADD and MODIFY (same value): add or replace the obstacle (ns, id).
pub const MARKER_ADD: i32 = 0;
/// Remove the obstacle (ns, id).
pub const MARKER_DELETE: i32 = 2;
/// Remove every live obstacle.
pub const MARKER_DELETEALL: i32 = 3;

/// One live sphere and the marker it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveSphere {
    /// The marker's namespace and id (the sphere's key).
    pub ns: Arc<str>,
    pub id: i32,
    /// Where it was at `motion.stamp_s`.
    pub sphere: Sphere,
    /// Its key's motion ([`super::motion`]).
    pub motion: ObstacleMotion,
}

impl LiveSphere {
    /// A live sphere that stands still (no motion known), keyed by `ns`/`id`.
    pub fn fixed(ns: Arc<str>, id: i32, sphere: Sphere) -> LiveSphere {
        LiveSphere { ns, id, sphere, motion: ObstacleMotion::STILL }
    }
}

/// One live box or cylinder (an exact CUBE or CYLINDER marker) and the marker it came from;
/// the obstacle's id is `ns/id` (cut to [`crate::arm::shape::MAX_ID_BYTES`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LiveShape {
    /// The marker's namespace and id (the shape's key).
    pub ns: Arc<str>,
    pub id: i32,
    /// Where it was at `motion.stamp_s`.
    pub obstacle: Obstacle,
    /// Its key's motion ([`super::motion`]).
    pub motion: ObstacleMotion,
}

impl LiveShape {
    /// A live box or cylinder that stands still, keyed by `ns`/`id`.
    pub fn fixed(ns: Arc<str>, id: i32, obstacle: Obstacle) -> LiveShape {
        LiveShape { ns, id, obstacle, motion: ObstacleMotion::STILL }
    }
}

/// The live set's count rule, for the subscriber's set ([`LiveSet::hold`]) and the guard's
/// ([`super::Guard::set_live_obstacles`]): at most `limit` live obstacles, spheres and shapes
/// together.
pub(super) fn within_limit(spheres: usize, shapes: usize, limit: usize) -> Result<(), LiveSetError> {
    let count = spheres + shapes;
    if count > limit {
        return Err(match shapes {
            0 => LiveSetError::TooMany { count, limit },
            _ => LiveSetError::TooManyObstacles { count, shapes, limit },
        });
    }
    Ok(())
}

/// A finite coordinate within [`MAX_COORDINATE_M`] ([`check_coordinate`]), or the problem.
fn coordinate(v: f64) -> Result<(), String> {
    check_coordinate(v).map_err(|unfit| coordinate_problem(v, unfit))
}

/// The problem of an unfit coordinate `v`.
pub(super) fn coordinate_problem(v: f64, unfit: Unfit) -> String {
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
    /// `header.stamp` (s); 0: unset (the newest transforms place it).
    pub stamp_s: f64,
    pub ns: &'a str,
    pub id: i32,
    /// `type`.
    pub kind: i32,
    pub action: i32,
    /// `pose.position` (m).
    pub position_m: [f64; 3],
    /// `pose.orientation` as (x, y, z, w); all zero (an unset pose) is the identity.
    pub orientation_xyzw: [f64; 4],
    /// `scale` (m): a SPHERE's diameters, a CUBE's full sides along its own axes, a
    /// CYLINDER's diameters (x, y, equal) and height (z, along its own z axis); of every
    /// element of a list.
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
    #[error("live shapes[{index}] (ns \"{ns}\", id {id}): {field} {problem}")]
    Shape { index: usize, ns: String, id: i32, field: &'static str, problem: String },
    #[error("{count} live spheres: at most {limit} (~max_live_spheres)")]
    TooMany { count: usize, limit: usize },
    /// Too many with boxes or cylinders among them.
    #[error("{count} live obstacles ({shapes} of them boxes or cylinders): at most {limit} (~max_live_spheres)")]
    TooManyObstacles { count: usize, shapes: usize, limit: usize },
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
    /// Every live box and cylinder (in (ns, id) order); empty while holding.
    pub shapes: Vec<LiveShape>,
    /// Why the arm must be held ([`LiveSet::hold`]); None: the spheres are the whole picture.
    pub hold: Option<Arc<str>>,
}

/// What a marker key (ns, id) stands for.
#[derive(Clone, Debug, PartialEq)]
enum Entry {
    /// Its spheres (a SPHERE's bounding sphere, a list's elements').
    Spheres(Vec<Sphere>),
    /// Its exact box or cylinder (a CUBE, a CYLINDER).
    Shape(Obstacle),
    /// It cannot be interpreted safely: why (the marker and the field).
    Unusable(String),
}

/// The live obstacles as the `obstacles` topic has left them (the subscriber's state), keyed
/// by marker (ns, id). Each message is applied marker by marker, in order, in time linear in
/// its markers (ordered maps, no search over the set; `benches/guard.rs`: 10,000 markers):
///
/// - ADD/MODIFY (0) sets the key's obstacle: SPHERE (2) its bounding sphere (radius = the
///   largest `scale` / 2: an ellipsoid is bounded too), CUBE (1) the exact box (centre and
///   orientation the pose's, full sides `scale`), CYLINDER (3) the exact cylinder (axis the
///   pose's z, diameter `scale.x` = `scale.y`, unequal diameters refused; height `scale.z`),
///   SPHERE_LIST (7) / CUBE_LIST (6) one bounding sphere per point (radius the largest
///   `scale` / 2, resp. |scale| / 2; `points` placed by the marker's pose). An all-zero
///   orientation is the identity; colour, lifetime and frame_locked are ignored (an obstacle
///   stays until deleted).
/// - DELETE (2) removes the key (an unknown key is ignored), DELETEALL (3) every key.
/// - A **refused** marker (a non-finite or out-of-range position, scale or point, a non-finite
///   orientation, a CYLINDER's unequal diameters) is skipped and reported ([`ApplyReport::refused`], by index and field): the
///   key keeps what it had and the message's other markers apply.
/// - A marker that **cannot be interpreted safely** (`header.frame_id` not the planning frame
///   and not placed by the transforms known, [`LiveSet::apply_in`]; a type that is not a volume above; an unknown action) makes its
///   key *unusable*: while any key is unusable, or the set has more obstacles (spheres and
///   shapes) than its limit,
///   [`LiveSet::hold`] says why and the guard holds the arm. A later usable marker of that key
///   (or DELETE of it, or DELETEALL) lifts it.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveSet {
    limit: usize,
    motion_limits: MotionLimits,
    markers: BTreeMap<Arc<str>, BTreeMap<i32, Entry>>,
    /// Every key's last placed pose and motion (kept while the key is unusable, so that the
    /// next pose is estimated from the last one).
    tracks: BTreeMap<Arc<str>, BTreeMap<i32, Track>>,
    /// Spheres over every usable key.
    spheres: usize,
    /// Boxes and cylinders over every usable key.
    shapes: usize,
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
        LiveSet {
            limit,
            motion_limits: MotionLimits::default(),
            markers: BTreeMap::new(),
            tracks: BTreeMap::new(),
            spheres: 0,
            shapes: 0,
            unusable: 0,
        }
    }

    /// The same set with the motion model's bounds `limits` (`~max_obstacle_speed_m_s`,
    /// `~obstacle_timeout_s`; [`super::motion`]).
    pub fn with_motion_limits(mut self, limits: MotionLimits) -> LiveSet {
        self.motion_limits = limits;
        self
    }

    /// The key's motion (still when it has no track).
    fn motion_of(&self, ns: &str, id: i32) -> ObstacleMotion {
        self.tracks.get(ns).and_then(|ids| ids.get(&id)).map_or(ObstacleMotion::STILL, |t| t.motion)
    }

    /// How many spheres the usable keys stand for.
    pub fn sphere_count(&self) -> usize {
        self.spheres
    }

    /// How many boxes and cylinders the usable keys stand for.
    pub fn shape_count(&self) -> usize {
        self.shapes
    }

    /// Every live box and cylinder, in (ns, id) order.
    pub fn shapes(&self) -> Vec<LiveShape> {
        let mut out = Vec::with_capacity(self.shapes);
        for (ns, ids) in &self.markers {
            for (&id, entry) in ids {
                if let Entry::Shape(obstacle) = entry {
                    let motion = self.motion_of(ns, id);
                    out.push(LiveShape { ns: Arc::clone(ns), id, obstacle: *obstacle, motion });
                }
            }
        }
        out
    }

    /// Every live sphere, in (ns, id) order (the points of a list in their order).
    pub fn spheres(&self) -> Vec<LiveSphere> {
        let mut out = Vec::with_capacity(self.spheres);
        for (ns, ids) in &self.markers {
            for (&id, entry) in ids {
                if let Entry::Spheres(list) = entry {
                    let motion = self.motion_of(ns, id);
                    out.extend(list.iter().map(|&sphere| LiveSphere { ns: Arc::clone(ns), id, sphere, motion }));
                }
            }
        }
        out
    }

    /// Why the arm must be held, if it must: the first unusable marker (and how many more),
    /// or too many obstacles.
    pub fn hold(&self) -> Option<String> {
        if self.unusable > 0 {
            let first = self
                .markers
                .values()
                .flat_map(|ids| ids.values())
                .find_map(|e| match e {
                    Entry::Unusable(why) => Some(why.as_str()),
                    Entry::Spheres(_) | Entry::Shape(_) => None,
                })
                .unwrap_or_default();
            return Some(match self.unusable {
                1 => first.to_string(),
                n => format!("{first} (and {} more unusable markers)", n - 1),
            });
        }
        within_limit(self.spheres, self.shapes, self.limit).err().map(|e| e.to_string())
    }

    /// What the guard takes ([`Guard::apply_update`]).
    pub fn snapshot(&self) -> LiveUpdate {
        match self.hold() {
            Some(why) => LiveUpdate { spheres: Vec::new(), shapes: Vec::new(), hold: Some(Arc::from(why)) },
            None => LiveUpdate { spheres: self.spheres(), shapes: self.shapes(), hold: None },
        }
    }

    fn set(&mut self, ns: &str, id: i32, entry: Entry) {
        match &entry {
            Entry::Spheres(list) => self.spheres += list.len(),
            Entry::Shape(_) => self.shapes += 1,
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
            Some(Entry::Shape(_)) => self.shapes -= 1,
            Some(Entry::Unusable(_)) => self.unusable -= 1,
            None => {}
        }
    }

    /// Applies one message in planning frame `frame` (a leading `/` of a marker's frame is
    /// ignored), marker by marker (the type's doc has the rules), with no transforms known: a
    /// marker in another frame holds the arm.
    pub fn apply(&mut self, frame: &str, markers: &[MarkerInput<'_>]) -> ApplyReport {
        self.apply_in(frame, &FrameTree::default(), markers)
    }

    /// [`LiveSet::apply`] with the transforms of `frames` (`/tf`, `/tf_static`): a marker in
    /// another frame is placed in `frame` at its stamp ([`FrameTree::lookup`]); one the tree
    /// cannot place (no chain to `frame`, a `/tf` transform too far from its stamp) holds the arm,
    /// naming why.
    pub fn apply_in(&mut self, frame: &str, frames: &FrameTree, markers: &[MarkerInput<'_>]) -> ApplyReport {
        let mut report = ApplyReport::default();
        for (index, m) in markers.iter().enumerate() {
            let name = || format!("markers[{index}] (ns \"{}\", id {})", m.ns, m.id);
            match m.action {
                MARKER_ADD => {
                    match marker_entry(m, frame, frames).and_then(|(entry, point)| self.track(m, point, entry)) {
                        Ok(entry) => self.set(m.ns, m.id, entry),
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
                    }
                }
                MARKER_DELETE => {
                    let old = self.markers.get_mut(m.ns).and_then(|ids| ids.remove(&m.id));
                    self.forget(old);
                    if let Some(ids) = self.tracks.get_mut(m.ns) {
                        ids.remove(&m.id);
                    }
                }
                MARKER_DELETEALL => *self = LiveSet::new(self.limit).with_motion_limits(self.motion_limits),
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

impl LiveSet {
    /// The key's track after marker `m` placed at `point_m` ([`Track::next`]): `entry` when
    /// its pose can be taken, else refused, or unusable for an absurd speed.
    fn track(&mut self, m: &MarkerInput<'_>, point_m: Vector3<f64>, entry: Entry) -> Result<Entry, MarkerProblem> {
        let prev = self.tracks.get(m.ns).and_then(|ids| ids.get(&m.id));
        let (track, outcome) = match Track::next(prev, point_m, m.stamp_s, &self.motion_limits) {
            Ok(track) => (track, Ok(entry)),
            Err(TrackProblem::Refused(field, problem)) => return Err(MarkerProblem::Refused(field, problem)),
            Err(TrackProblem::Absurd(track, field, problem)) => (track, Err(MarkerProblem::Unusable(field, problem))),
        };
        match self.tracks.get_mut(m.ns) {
            Some(ids) => {
                ids.insert(m.id, track);
            }
            None => {
                self.tracks.insert(Arc::from(m.ns), BTreeMap::from([(m.id, track)]));
            }
        }
        outcome
    }
}

/// Why an ADD marker gives no obstacle: refused (skipped) or unusable (hold), (field, problem).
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

/// Largest difference (m) between a CYLINDER's `scale.x` and `scale.y` read as equal (rounding).
pub const CYLINDER_DIAMETER_TOLERANCE_M: f64 = 1e-9;

/// The marker's orientation (finite; all zero is the identity), or the problem.
fn orientation(m: &MarkerInput<'_>) -> Result<UnitQuaternion<f64>, MarkerProblem> {
    let [qx, qy, qz, qw] = m.orientation_xyzw;
    if ![qx, qy, qz, qw].iter().all(|v| v.is_finite()) {
        return Err(MarkerProblem::Refused("pose.orientation", format!("({qx}, {qy}, {qz}, {qw}) is not finite")));
    }
    let norm = (qx * qx + qy * qy + qz * qz + qw * qw).sqrt();
    Ok(if norm == 0.0 {
        UnitQuaternion::identity()
    } else {
        UnitQuaternion::from_quaternion(Quaternion::new(qw, qx, qy, qz))
    })
}

/// What an ADD marker stands for: its bounding spheres (SPHERE, the lists) or its exact box or
/// cylinder (CUBE, CYLINDER); and where its pose is in `frame` (the point its motion is
/// estimated from).
fn marker_entry(m: &MarkerInput<'_>, frame: &str, frames: &FrameTree) -> Result<(Entry, Vector3<f64>), MarkerProblem> {
    use MarkerProblem::{Refused, Unusable};
    let marker_frame = m.frame_id.strip_prefix('/').unwrap_or(m.frame_id);
    let placed = if marker_frame == frame {
        Isometry3::identity()
    } else {
        frames.lookup(frame, marker_frame, m.stamp_s).map_err(|e| {
            let why = match e {
                FrameError::Unconnected { .. } if frames.is_empty() => "no transform is known".to_string(),
                e => e.to_string(),
            };
            Unusable(
                "header.frame_id",
                format!("is `{}`, not the planning frame `{frame}`: {why}, the obstacle cannot be placed", m.frame_id),
            )
        })?
    };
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
    let centre = placed * Point3::from(m.position_m);
    for (k, field) in POSITION.iter().enumerate() {
        coordinate(centre[k])
            .map_err(|p| Refused(field, format!("places it, in `{frame}`, at a coordinate that {p}")))?;
    }
    let centre = centre.coords;
    let [x, y, z] = m.scale_m;
    match m.kind {
        MARKER_SPHERE => {
            Ok((Entry::Spheres(vec![Sphere { center_m: centre, radius_m: 0.5 * x.max(y).max(z) }]), centre))
        }
        MARKER_CUBE | MARKER_CYLINDER => {
            let rotation = Rotation3::from(placed.rotation * orientation(m)?);
            let shape = if m.kind == MARKER_CUBE {
                Shape::Box(Cuboid { center_m: centre, rotation, half_extents_m: 0.5 * Vector3::new(x, y, z) })
            } else {
                if (x - y).abs() > CYLINDER_DIAMETER_TOLERANCE_M {
                    return Err(Refused(
                        "scale.y",
                        format!("is {y} m but scale.x is {x} m: a CYLINDER's diameters must be equal (an elliptic cylinder is not an obstacle the guard checks)"),
                    ));
                }
                Shape::Cylinder(Cylinder {
                    center_m: centre,
                    rotation,
                    radius_m: 0.5 * x.max(y),
                    half_length_m: 0.5 * z,
                })
            };
            let id = ShapeId::truncated(&format!("{}/{}", m.ns, m.id));
            Ok((Entry::Shape(Obstacle::new(shape, id)), centre))
        }
        _ => list_spheres(m, centre, placed.rotation).map(|list| (Entry::Spheres(list), centre)),
    }
}

/// The bounding spheres of a SPHERE_LIST or CUBE_LIST's elements.
fn list_spheres(
    m: &MarkerInput<'_>,
    centre: Vector3<f64>,
    placed: UnitQuaternion<f64>,
) -> Result<Vec<Sphere>, MarkerProblem> {
    let [x, y, z] = m.scale_m;
    let radius_m = 0.5
        * match m.kind {
            MARKER_SPHERE_LIST => x.max(y).max(z),
            _ => (x * x + y * y + z * z).sqrt(),
        };
    let rotation = placed * orientation(m)?;
    let mut out = Vec::with_capacity(m.points_m.len());
    for (k, p) in m.points_m.iter().enumerate() {
        let c = centre + rotation * Vector3::from(*p);
        for (a, axis) in ["x", "y", "z"].iter().enumerate() {
            if let Err(problem) = coordinate(c[a]) {
                return Err(MarkerProblem::Refused(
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
    use super::super::test_markers::{add, set_of};
    use super::*;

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
        assert_eq!(set.snapshot(), LiveUpdate { spheres: set.spheres(), shapes: vec![], hold: None });
    }

    #[test]
    fn ellipsoids_and_lists_get_conservative_bounding_spheres() {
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
        let (set, report) = set_of(&[ellipsoid, list, cubes]);
        assert_eq!(report, ApplyReport::default());
        assert_eq!(set.shape_count(), 0);
        let s: Vec<Sphere> = set.spheres().iter().map(|l| l.sphere).collect();
        assert_eq!(s.len(), 5);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(s[0].radius_m, 0.015));
        assert!((s[1].center_m - Vector3::new(0.2, 0.1, 0.1)).norm() < 1e-12, "{:?}", s[1]);
        assert!((s[2].center_m - Vector3::new(0.2, 0.0, 0.3)).norm() < 1e-12);
        assert!(close(s[1].radius_m, 0.01));
        // No orientation (all zero) is the identity; a cube element's corners are inside.
        assert!((s[3].center_m - Vector3::new(0.1, 0.3, 0.1)).norm() < 1e-12);
        assert!(close(s[3].radius_m, 0.5 * 3f64.sqrt() * 0.02));
    }

    #[test]
    fn cubes_and_cylinders_are_exact_shapes_in_their_pose() {
        // A 0.6 x 0.4 x 0.02 m table top turned 90 degrees about z, and an upright post.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let cube = MarkerInput {
            kind: MARKER_CUBE,
            scale_m: [0.6, 0.4, 0.02],
            orientation_xyzw: [0.0, 0.0, h, h],
            ..add("table", 1, [0.3, 0.0, -0.1], 0.0)
        };
        // Lying along x: turned 90 degrees about y.
        let cylinder = MarkerInput {
            kind: MARKER_CYLINDER,
            scale_m: [0.04, 0.04, 0.2],
            orientation_xyzw: [0.0, h, 0.0, h],
            ..add("post", 2, [0.3, 0.2, 0.1], 0.0)
        };
        let (mut set, report) = set_of(&[cube, cylinder, add("ball", 3, [0.0, 0.3, 0.2], 0.02)]);
        assert_eq!(report, ApplyReport::default());
        assert_eq!((set.sphere_count(), set.shape_count()), (1, 2));
        let shapes = set.shapes();
        assert_eq!(shapes.len(), 2);
        assert_eq!((&*shapes[0].ns, shapes[0].id, &*shapes[1].ns), ("post", 2, "table"));
        assert_eq!(shapes[1].obstacle.name().to_string(), "box `table/1`");
        assert_eq!(shapes[0].obstacle.name().to_string(), "cylinder `post/2`");
        let (post, table) = (&shapes[0].obstacle, &shapes[1].obstacle);
        // The table: 0.2 m half-width along x after the turn, 0.3 m along y, top at -0.09 m.
        let at = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        assert!((table.signed_distance(&at(0.3, 0.0, 0.0)) - 0.09).abs() < 1e-12);
        assert!((table.signed_distance(&at(0.55, 0.0, -0.1)) - 0.05).abs() < 1e-12);
        assert!((table.signed_distance(&at(0.3, 0.35, -0.1)) - 0.05).abs() < 1e-12);
        // Its bounding sphere (radius 0.36 m) would hold (0.3, 0, 0.2); the exact box is 0.29 m away.
        assert!(table.signed_distance(&at(0.3, 0.0, 0.2)) > 0.28);
        // The post: radius 0.02 m about the x axis through (0.3, 0.2, 0.1), 0.1 m each way.
        assert!((post.signed_distance(&at(0.3, 0.2, 0.15)) - 0.03).abs() < 1e-12);
        assert!((post.signed_distance(&at(0.45, 0.2, 0.1)) - 0.05).abs() < 1e-12);
        assert!((post.signed_distance(&at(0.3, 0.25, 0.1)) - 0.03).abs() < 1e-12);
        // The same keys replace, delete and clear as spheres do.
        let delete = MarkerInput { action: MARKER_DELETE, ..cylinder };
        set.apply("base", &[delete]);
        assert_eq!((set.sphere_count(), set.shape_count()), (1, 1));
        let snap = set.snapshot();
        assert_eq!((snap.spheres.len(), snap.shapes.len(), snap.hold), (1, 1, None));
        // A sphere replacing a cube key, then DELETEALL.
        set.apply("base", &[add("table", 1, [0.3, 0.0, -0.1], 0.02)]);
        assert_eq!((set.sphere_count(), set.shape_count()), (2, 0));
        set.apply("base", &[MarkerInput { action: MARKER_DELETEALL, ..delete }, cube]);
        assert_eq!((set.sphere_count(), set.shape_count()), (0, 1));
    }

    #[test]
    fn a_cylinder_of_unequal_diameters_or_a_shape_of_bad_numbers_is_refused() {
        let post =
            MarkerInput { kind: MARKER_CYLINDER, scale_m: [0.04, 0.04, 0.2], ..add("post", 2, [0.3, 0.2, 0.1], 0.0) };
        let cases: Vec<(MarkerInput, &str)> = vec![
            (
                MarkerInput { scale_m: [0.04, 0.03, 0.2], ..post },
                "markers[1] (ns \"post\", id 2): scale.y is 0.03 m but scale.x is 0.04 m: a CYLINDER's diameters must be equal",
            ),
            (
                MarkerInput { orientation_xyzw: [0.0, f64::NAN, 0.0, 1.0], ..post },
                "markers[1] (ns \"post\", id 2): pose.orientation (0, NaN, 0, 1) is not finite",
            ),
            (
                MarkerInput { kind: MARKER_CUBE, scale_m: [0.04, -0.03, 0.2], ..post },
                "markers[1] (ns \"post\", id 2): scale.y is -0.03 m: an obstacle's size must be > 0",
            ),
            (MarkerInput { kind: MARKER_CUBE, position_m: [0.1, f64::NAN, 0.0], ..post }, "pose.position.y is NaN"),
        ];
        for (bad, expected) in cases {
            let (set, report) = set_of(&[post, bad]);
            assert_eq!(report.refused.len(), 1, "{report:?}");
            let e = report.refused[0].to_string();
            assert!(e.contains(expected), "{e} does not contain {expected}");
            // Skipped: the key keeps its earlier cylinder.
            assert_eq!(set.shapes().len(), 1);
            assert_eq!(set.shapes()[0].obstacle.kind(), crate::arm::shape::ShapeKind::Cylinder);
            assert_eq!(set.hold(), None);
        }
        // Equal within rounding is equal.
        let (set, report) = set_of(&[MarkerInput { scale_m: [0.04, 0.04 + 1e-12, 0.2], ..post }]);
        assert_eq!((report.refused.len(), set.shape_count()), (0, 1));
    }

    #[test]
    fn shapes_count_against_the_limit_with_the_spheres() {
        let mut set = LiveSet::new(2);
        let cube = MarkerInput { kind: MARKER_CUBE, ..add("box", 1, [0.3, 0.0, 0.1], 0.02) };
        set.apply("base", &[add("a", 1, [0.3, 0.1, 0.1], 0.02), add("a", 2, [0.3, 0.2, 0.1], 0.02)]);
        assert_eq!(set.hold(), None);
        set.apply("base", &[cube]);
        assert_eq!(
            set.hold().unwrap(),
            "3 live obstacles (1 of them boxes or cylinders): at most 2 (~max_live_spheres)"
        );
        let snap = set.snapshot();
        assert!(snap.spheres.is_empty() && snap.shapes.is_empty() && snap.hold.is_some());
        set.apply("base", &[MarkerInput { action: MARKER_DELETE, ..cube }]);
        assert_eq!(set.hold(), None);
    }

    #[test]
    fn stamped_poses_give_each_key_its_velocity_and_an_absurd_one_holds() {
        let mut set = LiveSet::default();
        let at = |ns: &'static str, t: f64, x: f64| MarkerInput { stamp_s: t, ..add(ns, 1, [x, 0.0, 0.2], 0.02) };
        set.apply("base", &[at("a", 10.0, 0.3), at("b", 0.0, 0.3)]);
        set.apply("base", &[at("a", 10.025, 0.305), at("b", 0.0, 0.305)]);
        let s = set.spheres();
        assert!((s[0].motion.velocity_m_s.x - 0.2).abs() < 1e-9 && s[0].motion.stamp_s == 10.025);
        // Unstamped: still wherever it is put.
        assert_eq!(s[1].motion, ObstacleMotion::STILL);
        // A list moves with its pose; a box too.
        let list = MarkerInput {
            kind: MARKER_SPHERE_LIST,
            points_m: &[[0.0, 0.0, 0.0], [0.0, 0.05, 0.0]],
            ..at("a", 10.05, 0.31)
        };
        set.apply("base", &[list]);
        let s = set.spheres();
        assert_eq!(s.len(), 3);
        assert!(s[..2].iter().all(|l| (l.motion.velocity_m_s.x - 0.2).abs() < 1e-9));
        // Out of order: refused, the key keeps its sphere; a jump: the key holds the arm.
        let report = set.apply("base", &[at("a", 10.0, 0.3)]);
        assert!(
            report.refused[0].to_string().contains("header.stamp is 10.000 s, 0.050 s before the key's last pose"),
            "{:?}",
            report.refused
        );
        set.apply("base", &[at("a", 10.075, 0.5)]);
        assert!(
            set.hold()
                .unwrap()
                .contains("(ns \"a\", id 1): pose moved 190.0 mm in 25.0 ms since the key's last pose: 7.60 m/s"),
            "{:?}",
            set.hold()
        );
        // Its next pose is judged from the jump's: still again, usable.
        set.apply("base", &[at("a", 10.1, 0.5)]);
        assert_eq!(set.hold(), None);
        // DELETE forgets the track: the next pose is a first one.
        set.apply("base", &[MarkerInput { action: MARKER_DELETE, ..at("a", 10.1, 0.5) }, at("a", 10.125, 0.6)]);
        assert_eq!(set.spheres()[0].motion.velocity_m_s, Vector3::zeros());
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
    fn a_marker_in_a_camera_frame_is_placed_in_the_planning_frame_by_the_transforms() {
        use crate::arm::shape::Shape;
        use crate::frames::FrameTree;
        let mut frames = FrameTree::default();
        // camera_link 0.3 m ahead of base and 0.5 m up, a quarter turn about z.
        let h = std::f64::consts::FRAC_PI_4;
        frames.set("base", "camera_link", [0.3, 0.0, 0.5], [0.0, 0.0, h.sin(), h.cos()], 0.0, true).unwrap();
        let sphere = MarkerInput { frame_id: "camera_link", ..add("cam", 1, [0.1, 0.0, -0.3], 0.04) };
        let cube = MarkerInput {
            frame_id: "/camera_link",
            id: 2,
            kind: MARKER_CUBE,
            scale_m: [0.2, 0.1, 0.05],
            ..add("cam", 2, [0.0, 0.0, -0.4], 0.0)
        };
        let mut set = LiveSet::new(DEFAULT_MAX_LIVE_SPHERES);
        let report = set.apply_in("base", &frames, &[sphere, cube]);
        assert_eq!(report, ApplyReport::default());
        assert_eq!(set.hold(), None);
        let snap = set.snapshot();
        // (0.1, 0, -0.3) in camera_link: (0, 0.1, -0.3) turned, (0.3, 0.1, 0.2) in base.
        assert!((snap.spheres[0].sphere.center_m - Vector3::new(0.3, 0.1, 0.2)).norm() < 1e-12);
        let Shape::Box(b) = snap.shapes[0].obstacle.shape else { panic!("a box") };
        assert!((b.center_m - Vector3::new(0.3, 0.0, 0.1)).norm() < 1e-12);
        // The box's long side (x in camera_link) lies along y of base.
        assert!((b.rotation * Vector3::x() - Vector3::y()).norm() < 1e-12);
        // A frame the transforms do not reach holds the arm, naming why.
        let far = MarkerInput { frame_id: "odom", ..add("cam", 3, [0.1, 0.0, 0.2], 0.02) };
        set.apply_in("base", &frames, &[far]);
        assert_eq!(
            set.hold().unwrap(),
            "markers[0] (ns \"cam\", id 3): header.frame_id is `odom`, not the planning frame `base`: no transform from `odom` to `base` is known (/tf, /tf_static: `odom` is under `odom`, `base` under `base`), the obstacle cannot be placed"
        );
        // Placed beyond the coordinate bound in base: refused, naming the field.
        frames.set("base", "far_camera", [9.99, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], 0.0, true).unwrap();
        let beyond = MarkerInput { frame_id: "far_camera", ..add("cam", 4, [0.5, 0.0, 0.0], 0.02) };
        let report = set.apply_in("base", &frames, &[beyond]);
        assert_eq!(report.refused.len(), 1);
        assert!(
            report.refused[0].to_string().contains("pose.position.x places it, in `base`, at a coordinate that is"),
            "{}",
            report.refused[0]
        );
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
}
