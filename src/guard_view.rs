//! What RViz shows of the whole-arm clearance guard, from the trajectory node's own state (no
//! second reading of a scene file): the trajectory node publishes it latched on
//! [`TOPIC`] (`~guarded_scene`, visualization_msgs/MarkerArray, in the guard's frame), and
//! config/motomini.rviz displays it.
//!
//! Every array starts with a DELETEALL, so RViz drops what is no longer guarded, then:
//! - [`NS_SCENE`]: the scene's spheres the guard checks (`obstacles[i]` of `~scene`, id `i`):
//!   none when the node runs without a scene;
//! - [`NS_LIVE`]: the live spheres of the `obstacles` topic as the guard checks them (the
//!   conservative bounding spheres of the markers, in the guard's frame), id in order, the
//!   marker's key in `text` (`ns/id`);
//! - [`NS_CLEARANCE`] (once the arm moves under the guard): a text with the arm's clearance, and
//!   while the guard slows or halts the link and the obstacle;
//! - [`NS_HALT`] (after the guard halted once): the obstacle of the last halt drawn solid
//!   (id 0; none for a halt without an obstacle, e.g. an unusable `obstacles` message) and a
//!   text (id 1): the halt's count, link, obstacle and the guard's verdict.
//!
//! [`GuardState`] is what the control loop records per `~status` (no allocation: a clone of
//! the guard's verdict into a slot, its texts are `Arc`s); [`markers`] builds the array off the
//! loop, in the publishing thread (`spawn`).

use std::sync::Arc;
use std::time::Duration;

use motomini_dik::arm::link_name::LinkName;
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::dik::guard::{GuardAction, GuardStep, HaltReason, LiveSphere, LiveUpdate, ObstacleId};
use motomini_dik::dik::modes::session::{StatusMessage, StatusReport};
use nalgebra::Vector3;
use rosrust_msg::geometry_msgs::Vector3 as RosVector3;
use rosrust_msg::visualization_msgs::{Marker, MarkerArray};

use crate::viz::{base_marker, color, point};

/// The topic (private to the trajectory node: `/smooth_trajectory_generation/guarded_scene`).
pub const TOPIC: &str = "~guarded_scene";
pub const NS_SCENE: &str = "guarded_scene";
pub const NS_LIVE: &str = "guarded_live";
pub const NS_CLEARANCE: &str = "clearance";
pub const NS_HALT: &str = "halt";

/// Height of the texts (m) and where a text without an obstacle to stand by is drawn (m, in
/// the guard's frame: above the arm's base).
const TEXT_HEIGHT_M: f64 = 0.015;
const TEXT_HOME_M: [f64; 3] = [0.0, 0.0, 0.35];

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
    halted: bool,
    /// Changes counted, for the publisher to see one.
    pub version: u64,
}

impl GuardState {
    /// Records one `~status`: its clearance, and the guard's verdict when it slowed or halted.
    /// No heap allocation (the verdict's texts are shared `Arc`s).
    pub fn record(&mut self, r: &StatusReport<'_>) {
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

/// What one array shows: the guard's frame and spheres, the live set as the loop takes it,
/// the loop's last report.
pub struct Picture<'a> {
    pub frame: &'a str,
    pub scene: &'a [Sphere],
    pub live: &'a LiveUpdate,
    pub state: &'a GuardState,
}

fn sphere_marker(frame: &str, ns: &str, id: i32, s: &Sphere, rgba: [f32; 4]) -> Marker {
    let mut m = base_marker(frame, ns, id, Marker::SPHERE);
    m.pose.position = point(&s.center_m);
    let d = 2.0 * s.radius_m;
    m.scale = RosVector3 { x: d, y: d, z: d };
    m.color = color(rgba[0], rgba[1], rgba[2], rgba[3]);
    m
}

fn text_marker(frame: &str, ns: &str, id: i32, at: &Vector3<f64>, text: String) -> Marker {
    let mut m = base_marker(frame, ns, id, Marker::TEXT_VIEW_FACING);
    m.pose.position = point(at);
    m.scale = RosVector3 { x: 0.0, y: 0.0, z: TEXT_HEIGHT_M };
    m.color = color(1.0, 1.0, 1.0, 1.0);
    m.text = text;
    m
}

/// The sphere an obstacle of the guard's verdict is.
fn obstacle_sphere<'a>(p: &'a Picture<'_>, id: &ObstacleId) -> Option<&'a Sphere> {
    match id {
        ObstacleId::Scene(i) => p.scene.get(*i),
        ObstacleId::Live { ns, id } => p.live.spheres.iter().find(|l| l.ns == *ns && l.id == *id).map(|l| &l.sphere),
        // The scene's boxes, cylinders and planes are not drawn (yet): their halts are named in text.
        ObstacleId::Shape(_) => None,
    }
}

/// The link and obstacle a verdict names (a collision's own, else the nearest).
fn link_and_obstacle(step: &GuardStep) -> Option<(LinkName, &ObstacleId)> {
    match &step.action {
        GuardAction::Halted(HaltReason::Collision { collision, obstacle }) => Some((collision.link_name, obstacle)),
        GuardAction::Halted(HaltReason::InvalidInput(_) | HaltReason::ObstacleInput(_)) => None,
        _ => step.obstacle.as_ref().map(|o| (step.nearest.link_name, o)),
    }
}

/// Where a text about `obstacle` stands: above it, or above the arm's base.
fn text_place(p: &Picture<'_>, obstacle: Option<&ObstacleId>) -> Vector3<f64> {
    match obstacle.and_then(|o| obstacle_sphere(p, o)) {
        Some(s) => s.center_m + Vector3::new(0.0, 0.0, s.radius_m + 2.0 * TEXT_HEIGHT_M),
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
    if let Some(s) = named.and_then(|(_, o)| obstacle_sphere(p, o)) {
        out.push(sphere_marker(p.frame, NS_HALT, 0, s, [0.9, 0.0, 0.9, 0.9]));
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
    let mut out = Vec::with_capacity(3 + p.scene.len() + p.live.spheres.len());
    let mut clear = base_marker(p.frame, "", 0, Marker::SPHERE);
    clear.action = Marker::DELETEALL as i32;
    out.push(clear);
    for (i, s) in p.scene.iter().enumerate() {
        out.push(sphere_marker(p.frame, NS_SCENE, i as i32, s, [0.84, 0.15, 0.16, 0.55]));
    }
    for (i, l) in p.live.spheres.iter().enumerate() {
        let LiveSphere { ns, id, sphere } = l;
        let mut m = sphere_marker(p.frame, NS_LIVE, i as i32, sphere, [1.0, 0.55, 0.0, 0.55]);
        m.text = format!("{ns}/{id}");
        out.push(m);
    }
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
/// shuts down.
pub fn spawn<S, F>(frame: String, scene: Vec<Sphere>, state: S, live: F, period: Duration) -> Result<(), String>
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
                let mut array = markers(&Picture { frame: &frame, scene: &scene, live: &live_set, state: &state });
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
            nearest: Clearance { clearance_m: 0.0052, link, obstacle: 0, link_name, shape: None },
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
    fn no_scene_no_live_is_only_the_clearing() {
        let live = LiveUpdate::default();
        let state = GuardState::default();
        let a = markers(&Picture { frame: "base", scene: &[], live: &live, state: &state });
        assert_eq!(a.markers.len(), 1);
        assert_eq!(a.markers[0].action, Marker::DELETEALL as i32);
    }

    #[test]
    fn scene_and_live_spheres_as_guarded() {
        let scene = [sphere(0.2, 0.03), sphere(-0.2, 0.05)];
        let live =
            LiveUpdate { spheres: vec![LiveSphere { ns: "cam".into(), id: 7, sphere: sphere(0.3, 0.02) }], shapes: vec![], hold: None };
        let state = GuardState::default();
        let a = markers(&Picture { frame: "base", scene: &scene, live: &live, state: &state });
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
        let a = markers(&Picture { frame: "base", scene: &scene, live: &live, state: &state });
        assert_eq!(by_ns(&a, NS_CLEARANCE)[0].text, "clearance 50.0 mm");

        let step = halt_on(ObstacleId::Scene(1), 3);
        state.record(&report(StatusMessage::Guard(StatusCode::HaltForCollision, &step), 0.0052));
        state.record(&report(StatusMessage::Guard(StatusCode::HaltForCollision, &step), 0.0052));
        assert_eq!(state.halts, 1, "one halt held two cycles is one halt");
        let a = markers(&Picture { frame: "base", scene: &scene, live: &live, state: &state });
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
        let a = markers(&Picture { frame: "base", scene: &scene, live: &live, state: &state });
        assert_eq!(by_ns(&a, NS_CLEARANCE)[0].text, "clearance 30.0 mm");
        assert_eq!(by_ns(&a, NS_HALT).len(), 2);
        // A second halt, on a live sphere.
        let live =
            LiveUpdate { spheres: vec![LiveSphere { ns: "cam".into(), id: 7, sphere: sphere(0.3, 0.02) }], shapes: vec![], hold: None };
        let step = halt_on(ObstacleId::Live { ns: "cam".into(), id: 7 }, 2);
        state.record(&report(StatusMessage::Guard(StatusCode::HaltForCollision, &step), 0.0052));
        assert_eq!(state.halts, 2);
        let a = markers(&Picture { frame: "base", scene: &scene, live: &live, state: &state });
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
        let a = markers(&Picture { frame: "base", scene: &[], live: &live, state: &state });
        let l = by_ns(&a, NS_LIVE);
        assert_eq!(l.len(), 1);
        assert_eq!(l[0].type_, Marker::TEXT_VIEW_FACING as i32);
        assert!(l[0].text.contains("frame `world`"));
    }
}
