//! The `obstacles` topic: live obstacles for the whole-arm clearance guard
//! (`motomini_dik::dik::guard`), as a thin copy of the message's fields into the library's
//! [`MarkerInput`]s (the rules and their tests live there, `LiveSet`). ROS message types only,
//! no node logic.
//!
//! # Topic contract
//! - **Topic** `obstacles` (relative: remappable, resolved in the node's namespace),
//!   `visualization_msgs/MarkerArray`; RViz can display the same messages.
//! - **Frame**: an added marker's `header.frame_id` is the planning frame, the scene file's
//!   `frame` (`base`, the controller's robot frame, in config/paper_scene.yaml; a leading `/`
//!   is accepted), or any frame `/tf` and `/tf_static` join to it ([`super::frames`]): the
//!   marker is placed in the planning frame by the transforms at its `header.stamp` (a `/tf`
//!   transform on the way at most 0.5 s from it; stamp 0: the newest), once, when the message
//!   comes. A marker whose frame cannot be placed **holds the arm** (below), naming why; a
//!   transform that comes later does not place it: the next message of its key does.
//! - **Markers**: each marker is keyed by (`ns`, `id`), applied in order:
//!   - `action` ADD/MODIFY (0): sets the key's obstacle of `type` SPHERE (2; its bounding
//!     sphere, an ellipsoid by its largest diameter), CUBE (1; the exact box: the pose's centre
//!     and orientation, `scale` its full sides), CYLINDER (3; the exact cylinder about the
//!     pose's z axis: `scale.x` = `scale.y` its diameter, else the marker is refused,
//!     `scale.z` its height), or a bounding sphere per `points` element of SPHERE_LIST (7) and
//!     CUBE_LIST (6) (placed by the pose); `pose.position` finite within 10 m of the frame's
//!     origin, `scale` > 0 on every axis, `pose.orientation` finite (all zero: the identity);
//!   - DELETE (2): removes the key (an unknown key is ignored);
//!   - DELETEALL (3): removes every live obstacle (the scene's obstacles stay).
//!
//!   Colour, lifetime and frame_locked are ignored: an obstacle stays until it is deleted.
//! - **Motion**: a key's velocity comes from its successive `header.stamp`ed poses (an
//!   unstamped marker stands still); the guard certifies each command against where a moving
//!   obstacle can be until the command is carried out, and a moving key not updated within
//!   `~obstacle_timeout_s` has unknown motion (it grows at `~max_obstacle_speed_m_s`; a faster
//!   estimate holds the arm). `motomini_dik::dik::guard`'s `motion` has the rules.
//!   At most `~max_live_spheres` (64) live obstacles, spheres, boxes and cylinders together.
//! - **Refused marker** (a bad position, scale, point or orientation): logged by index and
//!   field, e.g. `markers[2] (ns "live", id 7): scale.x is NaN`, and skipped: the message's
//!   other markers apply.
//! - **Hold**: a marker in a frame that cannot be resolved, of another type (ARROW, TEXT,
//!   MESH...: not understood as a volume) or with an unknown action, or more spheres than
//!   the limit, make the guard hold the arm (HALT_FOR_COLLISION on `~status`, with the
//!   reason) until a usable marker of that key, its DELETE, or a DELETEALL (or, for too many,
//!   deletions) come; held longer than `~collision_halt_timeout_s`, the node stops.
//! - **Meaning**: every link of the arm, the base column included, keeps the scene's
//!   `arm.min_clearance_m` from every live obstacle as from the scene's obstacles: the guard
//!   slows the approach below 20 mm and halts before the margin.
//! - **Cost**: a message is parsed and applied in the subscriber's thread, in time linear in
//!   its markers (10,000 in about 2 ms, core/benches/guard.rs), and handed to the control
//!   loop as a finished set (one swap under the lock the loop takes).

use motomini_dik::dik::guard::{
    ApplyReport, LiveSet, MarkerInput, MARKER_ADD, MARKER_CUBE, MARKER_CUBE_LIST, MARKER_CYLINDER, MARKER_DELETE,
    MARKER_DELETEALL, MARKER_SPHERE, MARKER_SPHERE_LIST,
};
use motomini_dik::frames::FrameTree;
use rosrust_msg::visualization_msgs::{Marker, MarkerArray};

/// The topic's name.
pub const TOPIC: &str = "obstacles";

// The library's constants are the message's.
const _: () = assert!(
    Marker::SPHERE as i32 == MARKER_SPHERE
        && Marker::CUBE as i32 == MARKER_CUBE
        && Marker::CYLINDER as i32 == MARKER_CYLINDER
        && Marker::SPHERE_LIST as i32 == MARKER_SPHERE_LIST
        && Marker::CUBE_LIST as i32 == MARKER_CUBE_LIST
        && Marker::ADD as i32 == MARKER_ADD
        && Marker::MODIFY as i32 == MARKER_ADD
        && Marker::DELETE as i32 == MARKER_DELETE
        && Marker::DELETEALL as i32 == MARKER_DELETEALL
);

/// The `points` of every marker as plain arrays (m), for [`marker_inputs`] to borrow.
pub fn marker_points(msg: &MarkerArray) -> Vec<Vec<[f64; 3]>> {
    msg.markers.iter().map(|m| m.points.iter().map(|p| [p.x, p.y, p.z]).collect()).collect()
}

/// The fields of one marker the live set reads (`points_m`: its points, [`marker_points`]).
pub fn marker_input<'a>(m: &'a Marker, points_m: &'a [[f64; 3]]) -> MarkerInput<'a> {
    let o = &m.pose.orientation;
    MarkerInput {
        frame_id: &m.header.frame_id,
        stamp_s: m.header.stamp.seconds(),
        ns: &m.ns,
        id: m.id,
        kind: m.type_,
        action: m.action,
        position_m: [m.pose.position.x, m.pose.position.y, m.pose.position.z],
        orientation_xyzw: [o.x, o.y, o.z, o.w],
        scale_m: [m.scale.x, m.scale.y, m.scale.z],
        points_m,
    }
}

/// The markers of a message as [`MarkerInput`]s (`points`: [`marker_points`] of it).
pub fn marker_inputs<'a>(msg: &'a MarkerArray, points: &'a [Vec<[f64; 3]>]) -> Vec<MarkerInput<'a>> {
    msg.markers.iter().zip(points).map(|(m, p)| marker_input(m, p)).collect()
}

/// Applies one message to the subscriber's live set (planning frame `frame`; a marker in another
/// frame placed by `frames`, the `/tf` and `/tf_static` transforms).
pub fn apply_to_set(set: &mut LiveSet, frame: &str, frames: &FrameTree, msg: &MarkerArray) -> ApplyReport {
    let points = marker_points(msg);
    set.apply_in(frame, frames, &marker_inputs(msg, &points))
}
