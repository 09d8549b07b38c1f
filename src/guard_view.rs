//! What RViz shows of the whole-arm clearance guard, from the trajectory node's own state (no
//! second reading of a scene file): the trajectory node publishes it latched on
//! [`TOPIC`] (`~guarded_scene`, visualization_msgs/MarkerArray, in the guard's frame), and
//! config/motomini.rviz displays it.
//!
//! Every array starts with a DELETEALL, so RViz drops what is no longer guarded, then:
//! - [`NS_SCENE`]: the scene's spheres the guard checks (`obstacles[i]` of `~scene`, id `i`):
//!   none when the node runs without a scene;
//! - [`NS_SHAPES`]: the scene's `shapes` the guard checks (id `k` for `shapes[k]`, the shape's
//!   name in `text`): a box as a CUBE, a cylinder as a CYLINDER, a sphere as a SPHERE, a plane
//!   as a thin CUBE ([`PLANE_SIDE_M`] square, [`PLANE_THICKNESS_M`] thick) lying on it on its
//!   solid side;
//! - [`NS_LIVE`]: the live obstacles of the `obstacles` topic as the guard checks them (the
//!   bounding spheres of SPHERE and list markers, then the exact boxes and cylinders of CUBE and
//!   CYLINDER markers, in the guard's frame), id in order, the marker's key in `text` (`ns/id`);
//! - [`NS_LIVE_BOUND`]: for each moving live obstacle, the bound the guard certifies the
//!   commands against: where it can be while a command is carried out (from the picture's time
//!   for the delay in use, the period and `~servo_settle_s`; `motomini_dik::dik::guard`'s
//!   `motion`), fainter, its key and speed in `text` (`ns/id 0.20 m/s`);
//! - [`NS_CLEARANCE`] (once the arm moves under the guard): a text with the arm's clearance, and
//!   while the guard slows or halts the link and the obstacle;
//! - [`NS_HALT`] (after the guard halted once): the obstacle of the last halt drawn solid in
//!   its shape (id 0; none for a halt without an obstacle, e.g. an unusable `obstacles` message) and a
//!   text (id 1): the halt's count, link, obstacle and the guard's verdict.
//!
//! [`GuardState`] is what the control loop records per `~status` (no allocation: a clone of
//! the guard's verdict into a slot, its texts are `Arc`s); [`markers`] builds the array off the
//! loop, in the publishing thread (`spawn`).

use std::sync::Arc;
use std::time::Duration;

use motomini_dik::arm::link_name::LinkName;
use motomini_dik::arm::shape::{Obstacle, Shape};
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::dik::guard::{
    place_obstacle, place_sphere, GuardAction, GuardConfig, GuardStep, HaltReason, LiveShape, LiveSphere, LiveUpdate,
    MotionLimits, ObstacleId,
};
use motomini_dik::dik::modes::session::{StatusMessage, StatusReport};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use rosrust_msg::geometry_msgs::{Quaternion as RosQuaternion, Vector3 as RosVector3};
use rosrust_msg::visualization_msgs::{Marker, MarkerArray};

use crate::viz::{base_marker, color, point};

/// The topic (private to the trajectory node: `/smooth_trajectory_generation/guarded_scene`).
pub const TOPIC: &str = "~guarded_scene";
pub const NS_SCENE: &str = "guarded_scene";
pub const NS_SHAPES: &str = "guarded_shapes";
pub const NS_LIVE: &str = "guarded_live";
pub const NS_LIVE_BOUND: &str = "guarded_live_bound";
pub const NS_CLEARANCE: &str = "clearance";
pub const NS_HALT: &str = "halt";

/// Height of the texts (m) and where a text without an obstacle to stand by is drawn (m, in
/// the guard's frame: above the arm's base).
const TEXT_HEIGHT_M: f64 = 0.015;
const TEXT_HOME_M: [f64; 3] = [0.0, 0.0, 0.35];

/// Side (m) of the square a plane is drawn as, centred on its `point`, and its thickness (m).
pub const PLANE_SIDE_M: f64 = 2.0;
pub const PLANE_THICKNESS_M: f64 = 0.002;

/// The guard as the control loop last reported it (`record`, per `~status`).
#[derive(Clone, Debug, Default)]
pub struct GuardState {
    /// The arm's clearance of the last command (m); NaN before the first, or without a guard.
    pub clearance_m: Option<f64>,
    /// The guard's last verdict that slowed or halted the arm while it still does so (the
    /// link and obstacle of the clearance text); None once a cycle is clear.
    pub near: Option<GuardStep>,
    /// The last halt's verdict, and how many halts began.
    pub last_halt: Option<GuardStep>,
    pub halts: u64,
    /// The delay in use at the last `~status` (s): the moving obstacles' window starts with it.
    pub delay_s: f64,
    halted: bool,
    /// Changes counted, for the publisher to see one.
    pub version: u64,
}

impl GuardState {
    /// Records one `~status`: its clearance, and the guard's verdict when it slowed or halted.
    /// No heap allocation (the verdict's texts are shared `Arc`s).
    pub fn record(&mut self, r: &StatusReport<'_>) {
        self.delay_s = r.latency_used_s;
        let clearance = r.clearance_m.is_finite().then_some(r.clearance_m);
        let mut changed = clearance.map(|c| (c * 1e4).round()) != self.clearance_m.map(|c| (c * 1e4).round());
        self.clearance_m = clearance;
        match r.message {
            StatusMessage::Guard(_, step) => {
                let halt = step.action.is_halt();
                if halt && !self.halted {
                    self.halts += 1;
                    changed = true;
                }
                if halt {
                    if self.last_halt.as_ref() != Some(step) {
                        changed = true;
                    }
                    self.last_halt = Some(step.clone());
                }
                self.halted = halt;
                if self.near.as_ref().map(|n| &n.action) != Some(&step.action) {
                    changed = true;
                }
                self.near = Some(step.clone());
            }
            _ if r.clearance_m.is_finite() || self.near.is_some() => {
                changed |= self.near.take().is_some();
                self.halted = false;
            }
            _ => {}
        }
        if changed {
            self.version += 1;
        }
    }
}

/// What one array shows: the guard's frame, spheres and shapes, the live set as the loop takes
/// it, the loop's last report.
pub struct Picture<'a> {
    pub frame: &'a str,
    pub scene: &'a [Sphere],
    /// The scene's shapes ([`motomini_dik::dik::guard::Guard::scene_shapes`]).
    pub shapes: &'a [Obstacle],
    pub live: &'a LiveUpdate,
    pub state: &'a GuardState,
    /// The moving obstacles' window `[from, to]` (s) and the motion model's bounds; None: the
    /// bounds are not drawn.
    pub window: Option<(f64, f64, MotionLimits)>,
}

fn sphere_marker(frame: &str, ns: &str, id: i32, s: &Sphere, rgba: [f32; 4]) -> Marker {
    shape_marker(frame, ns, id, &Shape::Sphere(*s), rgba)
}

fn orientation(r: &UnitQuaternion<f64>) -> RosQuaternion {
    RosQuaternion { x: r.i, y: r.j, z: r.k, w: r.w }
}

/// The marker RViz draws `shape` as: a SPHERE, a CUBE (a box; a plane as a thin square plate
/// on its solid side), a CYLINDER.
fn shape_marker(frame: &str, ns: &str, id: i32, shape: &Shape, rgba: [f32; 4]) -> Marker {
    let (kind, center, rotation, size) = match shape {
        Shape::Sphere(s) => (Marker::SPHERE, s.center_m, Rotation3::identity(), Vector3::repeat(2.0 * s.radius_m)),
        Shape::Box(b) => (Marker::CUBE, b.center_m, b.rotation, 2.0 * b.half_extents_m),
        Shape::Cylinder(c) => {
            let d = 2.0 * c.radius_m;
            (Marker::CYLINDER, c.center_m, c.rotation, Vector3::new(d, d, 2.0 * c.half_length_m))
        }
        Shape::Plane(p) => {
            // The plate's z along the normal: its top face on the plane.
            let rotation = Rotation3::rotation_between(&Vector3::z(), &p.normal)
                .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
            let center = p.point_m - 0.5 * PLANE_THICKNESS_M * p.normal;
            (Marker::CUBE, center, rotation, Vector3::new(PLANE_SIDE_M, PLANE_SIDE_M, PLANE_THICKNESS_M))
        }
    };
    let mut m = base_marker(frame, ns, id, kind);
    m.pose.position = point(&center);
    m.pose.orientation = orientation(&UnitQuaternion::from_rotation_matrix(&rotation));
    m.scale = RosVector3 { x: size.x, y: size.y, z: size.z };
    m.color = color(rgba[0], rgba[1], rgba[2], rgba[3]);
    m
}

/// Where a text above `shape` stands (a plane: above its point).
fn above(shape: &Shape) -> Vector3<f64> {
    let (center, reach) = match shape {
        Shape::Sphere(s) => (s.center_m, s.radius_m),
        Shape::Box(b) => (b.center_m, b.half_extents_m.norm()),
        Shape::Cylinder(c) => (c.center_m, c.radius_m.hypot(c.half_length_m)),
        Shape::Plane(p) => (p.point_m, 0.0),
    };
    center + Vector3::new(0.0, 0.0, reach + 2.0 * TEXT_HEIGHT_M)
}

fn text_marker(frame: &str, ns: &str, id: i32, at: &Vector3<f64>, text: String) -> Marker {
    let mut m = base_marker(frame, ns, id, Marker::TEXT_VIEW_FACING);
    m.pose.position = point(at);
    m.scale = RosVector3 { x: 0.0, y: 0.0, z: TEXT_HEIGHT_M };
    m.color = color(1.0, 1.0, 1.0, 1.0);
    m.text = text;
    m
}

/// The shape an obstacle of the guard's verdict is.
fn obstacle_shape(p: &Picture<'_>, id: &ObstacleId) -> Option<Shape> {
    match id {
        ObstacleId::Scene(i) => p.scene.get(*i).map(|s| Shape::Sphere(*s)),
        ObstacleId::Live { ns, id } => {
            p.live.spheres.iter().find(|l| l.ns == *ns && l.id == *id).map(|l| Shape::Sphere(l.sphere))
        }
        ObstacleId::Shape(name) => p.shapes.iter().find(|o| o.name() == *name).map(|o| o.shape),
        ObstacleId::LiveShape { ns, id, .. } => {
            p.live.shapes.iter().find(|l| l.ns == *ns && l.id == *id).map(|l| l.obstacle.shape)
        }
    }
}

/// The bounds of the moving live obstacles over the picture's window ([`NS_LIVE_BOUND`]).
fn bound_markers(p: &Picture<'_>) -> Vec<Marker> {
    const BOUND_RGBA: [f32; 4] = [1.0, 0.55, 0.0, 0.2];
    let Some((from, to, limits)) = p.window else { return Vec::new() };
    let spheres = p.live.spheres.iter().enumerate().filter(|(_, l)| l.motion.is_moving()).map(|(i, l)| {
        let s = place_sphere(&l.sphere, &l.motion.over(from, to, &limits));
        (i, Shape::Sphere(s), &l.ns, l.id, l.motion.speed_m_s())
    });
    let base = p.live.spheres.len();
    let shapes = p.live.shapes.iter().enumerate().filter(|(_, l)| l.motion.is_moving()).map(|(k, l)| {
        let o = place_obstacle(&l.obstacle, &l.motion.over(from, to, &limits));
        (base + k, o.shape, &l.ns, l.id, l.motion.speed_m_s())
    });
    spheres
        .chain(shapes)
        .map(|(i, shape, ns, id, speed)| {
            let mut m = shape_marker(p.frame, NS_LIVE_BOUND, i as i32, &shape, BOUND_RGBA);
            m.text = format!("{ns}/{id} {speed:.2} m/s");
            m
        })
        .collect()
}

/// The link and obstacle a verdict names (a collision's own, else the nearest).
fn link_and_obstacle(step: &GuardStep) -> Option<(LinkName, &ObstacleId)> {
    match &step.action {
        GuardAction::Halted(HaltReason::Collision { collision, obstacle }) => Some((collision.link_name, obstacle)),
        GuardAction::Halted(
            HaltReason::InvalidInput(_) | HaltReason::ObstacleInput(_) | HaltReason::UnknownMotion(_),
        ) => None,
        _ => step.obstacle.as_ref().map(|o| (step.nearest.link_name, o)),
    }
}

/// Where a text about `obstacle` stands: above it, or above the arm's base.
fn text_place(p: &Picture<'_>, obstacle: Option<&ObstacleId>) -> Vector3<f64> {
    match obstacle.and_then(|o| obstacle_shape(p, o)) {
        Some(s) => above(&s),
        None => Vector3::from(TEXT_HOME_M),
    }
}

fn clearance_text(p: &Picture<'_>) -> Option<Marker> {
    let state = p.state;
    let near = state.near.as_ref().and_then(link_and_obstacle);
    let c = state.clearance_m?;
    let text = match near {
        Some((link, obstacle)) => format!("clearance {:.1} mm: link `{link}` to {obstacle}", c * 1e3),
        None => format!("clearance {:.1} mm", c * 1e3),
    };
    Some(text_marker(p.frame, NS_CLEARANCE, 0, &text_place(p, near.map(|n| n.1)), text))
}

fn halt_markers(p: &Picture<'_>, out: &mut Vec<Marker>) {
    let Some(halt) = &p.state.last_halt else { return };
    let named = link_and_obstacle(halt);
    if let Some(s) = named.and_then(|(_, o)| obstacle_shape(p, o)) {
        out.push(shape_marker(p.frame, NS_HALT, 0, &s, [0.9, 0.0, 0.9, 0.9]));
    }
    let head = match named {
        Some((link, obstacle)) => format!("halt {}: link `{link}`, {obstacle}", p.state.halts),
        None => format!("halt {}", p.state.halts),
    };
    let at = text_place(p, named.map(|n| n.1)) + Vector3::new(0.0, 0.0, 1.5 * TEXT_HEIGHT_M);
    out.push(text_marker(p.frame, NS_HALT, 1, &at, format!("{head}: {halt}")));
}

/// The whole array (see the module's documentation).
pub fn markers(p: &Picture<'_>) -> MarkerArray {
    let live_count = p.live.spheres.len() + p.live.shapes.len();
    let mut out = Vec::with_capacity(4 + p.scene.len() + p.shapes.len() + live_count);
    let mut clear = base_marker(p.frame, "", 0, Marker::SPHERE);
    clear.action = Marker::DELETEALL as i32;
    out.push(clear);
    for (i, s) in p.scene.iter().enumerate() {
        out.push(sphere_marker(p.frame, NS_SCENE, i as i32, s, [0.84, 0.15, 0.16, 0.55]));
    }
    for (k, o) in p.shapes.iter().enumerate() {
        let alpha = if matches!(o.shape, Shape::Plane(_)) { 0.3 } else { 0.55 };
        let mut m = shape_marker(p.frame, NS_SHAPES, k as i32, &o.shape, [0.84, 0.15, 0.16, alpha]);
        m.text = o.name().to_string();
        out.push(m);
    }
    const LIVE_RGBA: [f32; 4] = [1.0, 0.55, 0.0, 0.55];
    for (i, l) in p.live.spheres.iter().enumerate() {
        let LiveSphere { ns, id, sphere, .. } = l;
        let mut m = sphere_marker(p.frame, NS_LIVE, i as i32, sphere, LIVE_RGBA);
        m.text = format!("{ns}/{id}");
        out.push(m);
    }
    for (k, l) in p.live.shapes.iter().enumerate() {
        let LiveShape { ns, id, obstacle, .. } = l;
        let mut m = shape_marker(p.frame, NS_LIVE, (p.live.spheres.len() + k) as i32, &obstacle.shape, LIVE_RGBA);
        m.text = format!("{ns}/{id}");
        out.push(m);
    }
    out.extend(bound_markers(p));
    if let Some(why) = &p.live.hold {
        let text = format!("obstacles input holds the arm: {why}");
        out.push(text_marker(p.frame, NS_LIVE, -1, &Vector3::from(TEXT_HOME_M), text));
    }
    out.extend(clearance_text(p));
    halt_markers(p, &mut out);
    MarkerArray { markers: out }
}

/// Publishes the picture latched on [`TOPIC`] now and whenever the loop's state (`state`) or
/// the live set (`live`: its version and set) changed, checked every `period`, until rosrust
/// shuts down. `motion`: the guard's settings and the loop's period, for the moving obstacles'
/// window ([`GuardConfig::command_window_s`]) and bounds ([`NS_LIVE_BOUND`]).
pub fn spawn<S, F>(
    frame: String,
    scene: Vec<Sphere>,
    shapes: Vec<Obstacle>,
    state: S,
    live: F,
    period: Duration,
    motion: (GuardConfig, f64),
) -> Result<(), String>
where
    S: Fn() -> GuardState + Send + 'static,
    F: Fn() -> (u64, Arc<LiveUpdate>) + Send + 'static,
{
    let mut publisher =
        rosrust::publish::<MarkerArray>(TOPIC, 2).map_err(|e| format!("cannot advertise {TOPIC}: {e}"))?;
    publisher.set_latching(true);
    std::thread::spawn(move || {
        let mut seen: Option<(u64, u64)> = None;
        while rosrust::is_ok() {
            let (live_version, live_set) = live();
            let state = state();
            if seen != Some((state.version, live_version)) {
                seen = Some((state.version, live_version));
                let now_s = rosrust::now().seconds();
                let (config, period_s) = &motion;
                let window_s = config.command_window_s(state.delay_s, *period_s);
                let window = Some((now_s, now_s + window_s, config.motion_limits()));
                let picture =
                    Picture { frame: &frame, scene: &scene, shapes: &shapes, live: &live_set, state: &state, window };
                let mut array = markers(&picture);
                let stamp = rosrust::now();
                for m in &mut array.markers {
                    m.header.stamp = stamp;
                }
                if let Err(e) = publisher.send(array) {
                    rosrust::ros_warn!("cannot publish {TOPIC}: {e}");
                }
            }
            std::thread::sleep(period);
        }
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use motomini_dik::arm::model::Clearance;
    use motomini_dik::arm::swept::Collision;
    use motomini_dik::dik::StatusCode;
    use motomini_dik::kinematics::JointVector;

    fn sphere(x: f64, r: f64) -> Sphere {
        Sphere { center_m: Vector3::new(x, 0.0, 0.1), radius_m: r }
    }

    fn halt_on(obstacle: ObstacleId, link: usize) -> GuardStep {
        let link_name = LinkName::new(motomini_dik::arm::model::SKELETON_NAMES[link]).unwrap();
        let collision = Collision {
            s: 0.5,
            q_rad: JointVector::zeros(),
            link,
            link_name,
            obstacle: 0,
            shape: None,
            clearance_m: 0.004,
            margin_m: 0.005,
            unresolved: false,
        };
        GuardStep {
            q_cmd: JointVector::zeros(),
            scale: 0.0,
            clearance_m: 0.0052,
            nearest: Clearance { clearance_m: 0.0052, link, obstacle: 0, link_name, shape: None, other_link: None },
            obstacle: Some(obstacle.clone()),
            clearance_prev_m: 0.0052,
            certified_m: 0.0052,
            allowed_decrease_m: f64::INFINITY,
            margin_m: 0.005,
            action: GuardAction::Halted(HaltReason::Collision { collision, obstacle }),
        }
    }

    fn report(message: StatusMessage<'_>, clearance_m: f64) -> StatusReport<'_> {
        let mut r = StatusReport::stopped(StatusCode::NoWarning, message, 0.0, None);
        r.clearance_m = clearance_m;
        r
    }

    fn by_ns<'a>(a: &'a MarkerArray, ns: &str) -> Vec<&'a Marker> {
        a.markers.iter().filter(|m| m.ns == ns).collect()
    }

    #[test]
    fn a_moving_live_sphere_is_drawn_with_the_bound_the_guard_checks() {
        use motomini_dik::dik::guard::ObstacleMotion;
        let mut falling = LiveSphere::fixed("cam".into(), 7, sphere(0.3, 0.02));
        falling.motion = ObstacleMotion { stamp_s: 10.0, velocity_m_s: Vector3::new(0.0, 0.0, -0.2) };
        let still = LiveSphere::fixed("cam".into(), 8, sphere(0.1, 0.02));
        let live = LiveUpdate { spheres: vec![falling, still], ..LiveUpdate::default() };
        let state = GuardState::default();
        let window = Some((10.0, 10.3, MotionLimits::default()));
        let a = markers(&Picture { frame: "base", scene: &[], shapes: &[], live: &live, state: &state, window });
        assert_eq!(by_ns(&a, NS_LIVE).len(), 2);
        let bound = by_ns(&a, NS_LIVE_BOUND);
        assert_eq!(bound.len(), 1, "only the moving one");
        assert_eq!(bound[0].text, "cam/7 0.20 m/s");
        // 60 mm of travel: the radius grows by 30 mm, the centre is 30 mm lower.
        assert!((bound[0].scale.x - 2.0 * 0.05).abs() < 1e-9, "{:?}", bound[0].scale);
        assert!((bound[0].pose.position.z - (sphere(0.3, 0.02).center_m.z - 0.03)).abs() < 1e-9);
        // Without a window: not drawn.
        let a = markers(&Picture { frame: "base", scene: &[], shapes: &[], live: &live, state: &state, window: None });
        assert!(by_ns(&a, NS_LIVE_BOUND).is_empty());
    }

    #[test]
    fn no_scene_no_live_is_only_the_clearing() {
        let live = LiveUpdate::default();
        let state = GuardState::default();
        let a = markers(&Picture { frame: "base", scene: &[], shapes: &[], live: &live, state: &state, window: None });
        assert_eq!(a.markers.len(), 1);
        assert_eq!(a.markers[0].action, Marker::DELETEALL as i32);
    }

    #[test]
    fn scene_and_live_spheres_as_guarded() {
        let scene = [sphere(0.2, 0.03), sphere(-0.2, 0.05)];
        let live = LiveUpdate {
            spheres: vec![LiveSphere::fixed("cam".into(), 7, sphere(0.3, 0.02))],
            shapes: vec![],
            hold: None,
        };
        let state = GuardState::default();
        let a =
            markers(&Picture { frame: "base", scene: &scene, shapes: &[], live: &live, state: &state, window: None });
        let s = by_ns(&a, NS_SCENE);
        assert_eq!(s.len(), 2);
        assert!((s[1].pose.position.x + 0.2).abs() < 1e-12 && (s[1].scale.x - 0.1).abs() < 1e-12);
        let l = by_ns(&a, NS_LIVE);
        assert_eq!(l.len(), 1);
        assert_eq!(l[0].text, "cam/7");
        assert!((l[0].scale.z - 0.04).abs() < 1e-12);
        assert!(a.markers.iter().all(|m| m.header.frame_id == "base"));
        assert!(by_ns(&a, NS_CLEARANCE).is_empty() && by_ns(&a, NS_HALT).is_empty());
    }

    #[test]
    fn a_halt_names_link_and_obstacle_and_stays_after_the_arm_moves_on() {
        let scene = [sphere(0.2, 0.03), sphere(-0.2, 0.05)];
        let live = LiveUpdate::default();
        let mut state = GuardState::default();
        state.record(&report(StatusMessage::Name(StatusCode::NoWarning), 0.05));
        assert_eq!(state.version, 1);
        let a =
            markers(&Picture { frame: "base", scene: &scene, shapes: &[], live: &live, state: &state, window: None });
        assert_eq!(by_ns(&a, NS_CLEARANCE)[0].text, "clearance 50.0 mm");

        let step = halt_on(ObstacleId::Scene(1), 3);
        state.record(&report(StatusMessage::Guard(StatusCode::HaltForCollision, &step), 0.0052));
        state.record(&report(StatusMessage::Guard(StatusCode::HaltForCollision, &step), 0.0052));
        assert_eq!(state.halts, 1, "one halt held two cycles is one halt");
        let a =
            markers(&Picture { frame: "base", scene: &scene, shapes: &[], live: &live, state: &state, window: None });
        assert_eq!(by_ns(&a, NS_CLEARANCE)[0].text, "clearance 5.2 mm: link `forearm` to obstacles[1]");
        let halt = by_ns(&a, NS_HALT);
        assert_eq!(halt.len(), 2);
        assert_eq!(halt[0].type_, Marker::SPHERE as i32);
        assert!((halt[0].pose.position.x + 0.2).abs() < 1e-12);
        assert!(
            halt[1].text.starts_with("halt 1: link `forearm`, obstacles[1]: halted for collision"),
            "{}",
            halt[1].text
        );

        // Clear again: the clearance text loses the link, the last halt stays drawn.
        state.record(&report(StatusMessage::Name(StatusCode::NoWarning), 0.03));
        let a =
            markers(&Picture { frame: "base", scene: &scene, shapes: &[], live: &live, state: &state, window: None });
        assert_eq!(by_ns(&a, NS_CLEARANCE)[0].text, "clearance 30.0 mm");
        assert_eq!(by_ns(&a, NS_HALT).len(), 2);
        // A second halt, on a live sphere.
        let live = LiveUpdate {
            spheres: vec![LiveSphere::fixed("cam".into(), 7, sphere(0.3, 0.02))],
            shapes: vec![],
            hold: None,
        };
        let step = halt_on(ObstacleId::Live { ns: "cam".into(), id: 7 }, 2);
        state.record(&report(StatusMessage::Guard(StatusCode::HaltForCollision, &step), 0.0052));
        assert_eq!(state.halts, 2);
        let a =
            markers(&Picture { frame: "base", scene: &scene, shapes: &[], live: &live, state: &state, window: None });
        let halt = by_ns(&a, NS_HALT);
        assert!((halt[0].pose.position.x - 0.3).abs() < 1e-12);
        assert!(
            halt[1].text.starts_with("halt 2: link `upper_arm`, live sphere (ns \"cam\", id 7)"),
            "{}",
            halt[1].text
        );
    }

    #[test]
    fn a_held_obstacles_input_is_said() {
        let live = LiveUpdate { spheres: vec![], shapes: vec![], hold: Some("markers[0]: frame `world`".into()) };
        let state = GuardState::default();
        let a = markers(&Picture { frame: "base", scene: &[], shapes: &[], live: &live, state: &state, window: None });
        let l = by_ns(&a, NS_LIVE);
        assert_eq!(l.len(), 1);
        assert_eq!(l[0].type_, Marker::TEXT_VIEW_FACING as i32);
        assert!(l[0].text.contains("frame `world`"));
    }

    fn scene_shapes() -> Vec<Obstacle> {
        use motomini_dik::arm::shape::{Cuboid, Cylinder, Plane, ShapeId};
        let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3);
        let id = |s: &str| ShapeId::new(s).unwrap();
        vec![
            Obstacle::new(
                Shape::Plane(Plane { point_m: Vector3::new(0.0, 0.0, -0.16), normal: Vector3::z() }),
                id("table"),
            )
            .under_base(),
            Obstacle::new(
                Shape::Box(Cuboid {
                    center_m: Vector3::new(0.2, 0.15, -0.1),
                    rotation: turn,
                    half_extents_m: Vector3::new(0.03, 0.02, 0.06),
                }),
                id("left_box"),
            ),
            Obstacle::new(
                Shape::Cylinder(Cylinder {
                    center_m: Vector3::new(0.1, -0.25, -0.1),
                    rotation: Rotation3::identity(),
                    radius_m: 0.02,
                    half_length_m: 0.06,
                }),
                id("post"),
            ),
            Obstacle::new(
                Shape::Plane(Plane { point_m: Vector3::new(0.0, -0.3, 0.0), normal: Vector3::y() }),
                id("wall"),
            ),
        ]
    }

    #[test]
    fn scene_shapes_and_live_shapes_are_drawn_in_their_shape() {
        let shapes = scene_shapes();
        let (set, _) = {
            use motomini_dik::dik::guard::{LiveSet, MarkerInput, MARKER_ADD, MARKER_CYLINDER};
            let mut set = LiveSet::new(8);
            let post = MarkerInput {
                frame_id: "base",
                stamp_s: 0.0,
                ns: "cam",
                id: 3,
                kind: MARKER_CYLINDER,
                action: MARKER_ADD,
                position_m: [0.3, 0.1, 0.05],
                orientation_xyzw: [0.0; 4],
                scale_m: [0.04, 0.04, 0.1],
                points_m: &[],
            };
            let report = set.apply("base", &[post]);
            (set, report)
        };
        let mut live = set.snapshot();
        live.spheres.push(LiveSphere::fixed("cam".into(), 7, sphere(0.3, 0.02)));
        let state = GuardState::default();
        let a =
            markers(&Picture { frame: "base", scene: &[], shapes: &shapes, live: &live, state: &state, window: None });
        let s = by_ns(&a, NS_SHAPES);
        assert_eq!(s.len(), 4);
        let texts: Vec<&str> = s.iter().map(|m| m.text.as_str()).collect();
        assert_eq!(texts, ["plane `table`", "box `left_box`", "cylinder `post`", "plane `wall`"]);
        // The table: a thin plate whose top face is the plane.
        assert_eq!(s[0].type_, Marker::CUBE as i32);
        assert!((s[0].pose.position.z + 0.16 + 0.5 * PLANE_THICKNESS_M).abs() < 1e-12);
        assert_eq!((s[0].scale.x, s[0].scale.y, s[0].scale.z), (PLANE_SIDE_M, PLANE_SIDE_M, PLANE_THICKNESS_M));
        // The box: full sides, turned 0.3 rad about z.
        assert_eq!(s[1].type_, Marker::CUBE as i32);
        assert!((s[1].scale.x - 0.06).abs() < 1e-12 && (s[1].scale.y - 0.04).abs() < 1e-12);
        assert!((s[1].scale.z - 0.12).abs() < 1e-12);
        let o = &s[1].pose.orientation;
        assert!((o.z - 0.15f64.sin()).abs() < 1e-12 && (o.w - 0.15f64.cos()).abs() < 1e-12, "{o:?}");
        // The cylinder: diameters and height.
        assert_eq!(s[2].type_, Marker::CYLINDER as i32);
        assert!((s[2].scale.x - 0.04).abs() < 1e-12 && (s[2].scale.z - 0.12).abs() < 1e-12);
        // The wall: the plate's z turned onto the normal (y), behind the plane.
        let w = &s[3];
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            w.pose.orientation.w,
            w.pose.orientation.x,
            w.pose.orientation.y,
            w.pose.orientation.z,
        ));
        assert!((q * Vector3::z() - Vector3::y()).norm() < 1e-12);
        assert!((w.pose.position.y + 0.3 + 0.5 * PLANE_THICKNESS_M).abs() < 1e-12);
        // Live: the sphere, then the exact cylinder, each with its marker's key.
        let l = by_ns(&a, NS_LIVE);
        assert_eq!(l.len(), 2);
        assert_eq!((l[0].type_, l[0].id, l[0].text.as_str()), (Marker::SPHERE as i32, 0, "cam/7"));
        assert_eq!((l[1].type_, l[1].id, l[1].text.as_str()), (Marker::CYLINDER as i32, 1, "cam/3"));
        assert!((l[1].scale.x - 0.04).abs() < 1e-12 && (l[1].scale.z - 0.1).abs() < 1e-12);
        assert!((l[1].pose.position.x - 0.3).abs() < 1e-12 && (l[1].pose.orientation.w - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_halt_on_a_scene_shape_or_a_live_shape_draws_that_shape() {
        let shapes = scene_shapes();
        let mut state = GuardState::default();
        let live = LiveUpdate::default();
        let step = halt_on(ObstacleId::Shape(shapes[1].name()), 4);
        state.record(&report(StatusMessage::Guard(StatusCode::HaltForCollision, &step), 0.0052));
        let a =
            markers(&Picture { frame: "base", scene: &[], shapes: &shapes, live: &live, state: &state, window: None });
        let halt = by_ns(&a, NS_HALT);
        assert_eq!(halt.len(), 2);
        assert_eq!(halt[0].type_, Marker::CUBE as i32);
        assert!((halt[0].pose.position.y - 0.15).abs() < 1e-12 && (halt[0].scale.z - 0.12).abs() < 1e-12);
        assert!(halt[1].text.starts_with("halt 1: link `wrist_tool`, box `left_box`"), "{}", halt[1].text);
        // The text stands above the box.
        assert!(halt[1].pose.position.z > -0.1 + 0.06);
        // A halt on the table draws the plate.
        let step = halt_on(ObstacleId::Shape(shapes[0].name()), 2);
        state.record(&report(StatusMessage::Name(StatusCode::NoWarning), 0.03));
        state.record(&report(StatusMessage::Guard(StatusCode::HaltForCollision, &step), 0.0052));
        let a =
            markers(&Picture { frame: "base", scene: &[], shapes: &shapes, live: &live, state: &state, window: None });
        let halt = by_ns(&a, NS_HALT);
        assert_eq!((halt[0].type_, halt[0].scale.z), (Marker::CUBE as i32, PLANE_THICKNESS_M));
        // A live box.
        use motomini_dik::arm::shape::{Cuboid, ShapeId, ShapeKind};
        let cube = Obstacle::new(
            Shape::Box(Cuboid {
                center_m: Vector3::new(0.25, 0.0, 0.1),
                rotation: Rotation3::identity(),
                half_extents_m: Vector3::repeat(0.02),
            }),
            ShapeId::new("cam/9").unwrap(),
        );
        let live = LiveUpdate { spheres: vec![], shapes: vec![LiveShape::fixed("cam".into(), 9, cube)], hold: None };
        let step = halt_on(ObstacleId::LiveShape { kind: ShapeKind::Box, ns: "cam".into(), id: 9 }, 3);
        state.record(&report(StatusMessage::Name(StatusCode::NoWarning), 0.03));
        state.record(&report(StatusMessage::Guard(StatusCode::HaltForCollision, &step), 0.0052));
        assert_eq!(state.halts, 3);
        let a =
            markers(&Picture { frame: "base", scene: &[], shapes: &shapes, live: &live, state: &state, window: None });
        let halt = by_ns(&a, NS_HALT);
        assert_eq!(halt[0].type_, Marker::CUBE as i32);
        assert!((halt[0].pose.position.x - 0.25).abs() < 1e-12 && (halt[0].scale.x - 0.04).abs() < 1e-12);
        assert!(halt[1].text.starts_with("halt 3: link `forearm`, live box (ns \"cam\", id 9)"), "{}", halt[1].text);
    }
}
