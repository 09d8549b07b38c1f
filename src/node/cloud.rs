//! The `obstacle_cloud` topic: a depth camera's view for the whole-arm clearance guard, as a
//! thin copy of a `sensor_msgs/PointCloud2`'s fields into the library's [`CloudInput`] (the
//! reduction's rules and their tests live there, `motomini_dik::dik::guard::CloudReducer`).
//! ROS message types only, no node logic.
//!
//! # Topic contract
//! - **Topic** `obstacle_cloud` (relative: remappable, resolved in the node's namespace),
//!   `sensor_msgs/PointCloud2`, queue 1 (a late cloud is replaced by the next one).
//! - **Fields**: `x`, `y`, `z` FLOAT32 or FLOAT64, count 1, either endian; other fields are
//!   ignored. An organized cloud (`height` > 1, a depth image) or not.
//! - **Frame**: `header.frame_id` the planning frame or any frame `/tf`, `/tf_static` join to
//!   it, placed at `header.stamp` as the `obstacles` markers are ([`super::frames`]).
//! - **Reduction** (in the subscriber's thread, off the control loop): points inside the
//!   arm's own capsules at its latest measured joints (padded by `~cloud_self_padding_m`) are
//!   removed, the rest binned into voxels of `~cloud_voxel_m`; a voxel with fewer than
//!   `~cloud_min_points` points is noise; each kept voxel becomes its bounding sphere, a live
//!   sphere of namespace `cloud` (ids 0, 1, ...); more than `~cloud_max_volumes` voxels: the
//!   voxel is doubled until they fit. A cloud replaces the previous cloud's spheres whole.
//! - **Skipped and counted** (logged at most once a second): NaN or infinite points of a
//!   cloud with `is_dense: false` ("no return" pixels), points beyond 5 m of the planning
//!   frame's origin. A cloud that comes before the first `joint_states` is skipped whole (the
//!   arm's own points cannot be told from obstacles; the arm does not move without them).
//! - **Hold** (HALT_FOR_COLLISION on `~status`, naming the field): a missing or mistyped
//!   x/y/z field, offsets beyond `point_step`, `row_step` < `width * point_step`, `data` not
//!   `height * row_step` bytes, a frame the transforms do not place, a NaN point in a cloud
//!   that says `is_dense: true`; and, once a cloud has come, no new one for longer than `~cloud_timeout_s` (a stale camera
//!   is unknown space). The next usable cloud lifts it.

use motomini_dik::dik::guard::{CloudField, CloudInput, POINT_FIELD_FLOAT32, POINT_FIELD_FLOAT64};
use rosrust_msg::sensor_msgs::{PointCloud2, PointField};

/// The topic's name.
pub const TOPIC: &str = "obstacle_cloud";

// The library's constants are the message's.
const _: () = assert!(PointField::FLOAT32 == POINT_FIELD_FLOAT32 && PointField::FLOAT64 == POINT_FIELD_FLOAT64);

/// The message's fields as [`CloudField`]s, for [`cloud_input`] to borrow.
pub fn cloud_fields(msg: &PointCloud2) -> Vec<CloudField<'_>> {
    msg.fields
        .iter()
        .map(|f| CloudField { name: &f.name, offset: f.offset, datatype: f.datatype, count: f.count })
        .collect()
}

/// The fields of the message the reducer reads (`fields`: [`cloud_fields`] of it).
pub fn cloud_input<'a>(msg: &'a PointCloud2, fields: &'a [CloudField<'a>]) -> CloudInput<'a> {
    CloudInput {
        frame_id: &msg.header.frame_id,
        stamp_s: msg.header.stamp.seconds(),
        height: msg.height,
        width: msg.width,
        point_step: msg.point_step,
        row_step: msg.row_step,
        is_bigendian: msg.is_bigendian,
        is_dense: msg.is_dense,
        fields,
        data: &msg.data,
    }
}
