//! The `obstacles` topic: live spheres for the whole-arm clearance guard
//! (`motomini_dik::dik::guard`), as a thin copy of the message's fields into the library's
//! [`MarkerInput`]s (the rules and their tests live there). ROS message types only, no node
//! logic: a node includes it with `#[path = "common/obstacles.rs"] mod obstacles;`.
//!
//! # Topic contract
//! - **Topic** `obstacles` (relative: remappable, resolved in the node's namespace),
//!   `visualization_msgs/MarkerArray`; RViz can display the same messages.
//! - **Frame**: every added marker's `header.frame_id` must be the planning frame, the scene
//!   file's `frame` (`base`, the controller's robot frame, in config/paper_scene.yaml; a
//!   leading `/` is accepted). Markers are not transformed (no tf lookup).
//! - **Markers**: each marker is one sphere keyed by (`ns`, `id`), applied in order:
//!   - `action` ADD/MODIFY (0): adds the sphere, or replaces the one with that key. It must be
//!     `type` SPHERE (2) with a finite `pose.position` within 10 m of the frame's origin and a
//!     uniform `scale` x = y = z > 0, its diameter (radius = scale.x / 2);
//!   - DELETE (2): removes the sphere with that key (an unknown key is ignored);
//!   - DELETEALL (3): removes every live sphere (the scene's obstacles stay).
//!
//!   Orientation, colour, lifetime and frame_locked are ignored: a sphere stays until it is
//!   deleted. At most 64 live spheres.
//! - **Validity**: one invalid marker refuses the whole message and the last good set stays;
//!   the error names the marker, e.g. `markers[2] (ns "live", id 7): scale.x is NaN`.
//! - **Meaning**: every link of the arm, the base column included, keeps the scene's
//!   `arm.min_clearance_m` from every live sphere as from the scene's obstacles: the guard
//!   slows the approach below 20 mm and halts before the margin.
#![allow(dead_code)] // each node uses what it needs

use motomini_dik::dik::guard::{
    Guard, LiveSet, LiveSetError, MarkerInput, MARKER_ADD, MARKER_DELETE, MARKER_DELETEALL, MARKER_SPHERE,
};
use rosrust_msg::visualization_msgs::{Marker, MarkerArray};

/// The topic's name.
pub const TOPIC: &str = "obstacles";

// The library's constants are the message's.
const _: () = assert!(
    Marker::SPHERE as i32 == MARKER_SPHERE
        && Marker::ADD as i32 == MARKER_ADD
        && Marker::MODIFY as i32 == MARKER_ADD
        && Marker::DELETE as i32 == MARKER_DELETE
        && Marker::DELETEALL as i32 == MARKER_DELETEALL
);

/// The fields of one marker the live set reads.
pub fn marker_input(m: &Marker) -> MarkerInput<'_> {
    MarkerInput {
        frame_id: &m.header.frame_id,
        ns: &m.ns,
        id: m.id,
        kind: m.type_,
        action: m.action,
        position_m: [m.pose.position.x, m.pose.position.y, m.pose.position.z],
        scale_m: [m.scale.x, m.scale.y, m.scale.z],
    }
}

/// The markers of a message as [`MarkerInput`]s.
pub fn marker_inputs(msg: &MarkerArray) -> Vec<MarkerInput<'_>> {
    msg.markers.iter().map(marker_input).collect()
}

/// Applies one message to the subscriber's live set (planning frame `frame`); on an error the
/// set is unchanged. The caller hands `set.spheres().to_vec()` to the guard's `set_live`.
pub fn apply_to_set(set: &mut LiveSet, frame: &str, msg: &MarkerArray) -> Result<(), LiveSetError> {
    set.apply(frame, &marker_inputs(msg))
}

/// Applies one message to the guard's live set directly (when the guard lives where the
/// messages arrive); on an error the set is unchanged.
pub fn apply_to_guard(guard: &mut Guard, msg: &MarkerArray) -> Result<(), LiveSetError> {
    guard.apply_markers(&marker_inputs(msg))
}
