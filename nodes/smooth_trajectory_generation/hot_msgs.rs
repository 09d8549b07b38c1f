//! The messages the node publishes every cycle, as types that hold no heap data of their own,
//! so building one allocates nothing: `trajectory_msgs/JointTrajectory` with at most one point
//! (`joint_command`), `motomini_dik/TrackingStatus` (its text inline up to [`TEXT_INLINE`]
//! bytes), `motomini_dik/TrackingError` and `geometry_msgs/PoseStamped`. Each encodes exactly
//! as the rosrust_msg type of the same ROS type (same md5sum, definition, bytes: the tests
//! below), so subscribers see the standard messages. The joint names and the frame are shared
//! (`Arc`), the numbers fixed-size arrays.
//!
//! What still allocates per message is rosrust's own `Publisher::send`: it encodes the message
//! into a new `Vec<u8>` in an `Arc` for its subscriber threads (`RosMsg::encode_vec`).

use std::fmt::{self, Write as _};
use std::io;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use motomini_dik::kinematics::DOF;
use rosrust::{Clock, Duration, Message, RosMsg, Time};
use rosrust_msg::geometry_msgs::PoseStamped;
use rosrust_msg::motomini_dik::{TrackingError, TrackingStatus};
use rosrust_msg::trajectory_msgs::JointTrajectory;

/// Bytes of a `~status` text kept inline; a longer one (a stop's reason) goes to the heap.
pub const TEXT_INLINE: usize = 256;

fn put_str(w: &mut impl io::Write, s: &str) -> io::Result<()> {
    (s.len() as u32).encode(&mut *w)?;
    w.write_all(s.as_bytes())
}

fn put_f64s(w: &mut impl io::Write, v: &[f64]) -> io::Result<()> {
    (v.len() as u32).encode(&mut *w)?;
    v.iter().try_for_each(|x| x.encode(&mut *w))
}

/// A std_msgs/Header with a shared frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HotHeader {
    pub seq: u32,
    pub stamp: Time,
    pub frame_id: Arc<str>,
}

impl HotHeader {
    fn encode(&self, w: &mut impl io::Write) -> io::Result<()> {
        self.seq.encode(&mut *w)?;
        self.stamp.encode(&mut *w)?;
        put_str(w, &self.frame_id)
    }

    /// As rosrust's generated messages do: the publisher's sequence number and, when unset, now.
    fn set(&mut self, clock: &Arc<dyn Clock>, seq: &Arc<AtomicUsize>) {
        if self.seq == 0 {
            self.seq = seq.fetch_add(1, Ordering::SeqCst) as u32;
        }
        if self.stamp.nanos() == 0 {
            self.stamp = clock.now();
        }
    }
}

/// Decoding is not on the node's path (it only publishes these); it goes through the standard
/// type and keeps what fits.
fn decoded<M: RosMsg, T>(r: impl io::Read, f: impl FnOnce(M) -> T) -> io::Result<T> {
    M::decode(r).map(f)
}

macro_rules! same_ros_type {
    ($hot:ty, $std:ty, $header:ident) => {
        impl Message for $hot {
            fn msg_definition() -> String {
                <$std>::msg_definition()
            }
            fn md5sum() -> String {
                <$std>::md5sum()
            }
            fn msg_type() -> String {
                <$std>::msg_type()
            }
            fn set_header(&mut self, clock: &Arc<dyn Clock>, seq: &Arc<AtomicUsize>) {
                self.$header.set(clock, seq)
            }
        }
    };
}

/// One streamed point, or none (the empty message: MotoROS stops at once).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CommandPoint {
    pub positions: [f64; DOF],
    pub velocities: [f64; DOF],
    pub time_from_start: Duration,
}

/// `trajectory_msgs/JointTrajectory` (`joint_command`) with zero or one point.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointCommand {
    pub header: HotHeader,
    pub joint_names: Arc<[String]>,
    pub point: Option<CommandPoint>,
}

impl RosMsg for JointCommand {
    fn encode<W: io::Write>(&self, mut w: W) -> io::Result<()> {
        self.header.encode(&mut w)?;
        (self.joint_names.len() as u32).encode(&mut w)?;
        self.joint_names.iter().try_for_each(|n| put_str(&mut w, n))?;
        (self.point.is_some() as u32).encode(&mut w)?;
        if let Some(p) = &self.point {
            put_f64s(&mut w, &p.positions)?;
            put_f64s(&mut w, &p.velocities)?;
            put_f64s(&mut w, &[])?;
            put_f64s(&mut w, &[])?;
            p.time_from_start.encode(&mut w)?;
        }
        Ok(())
    }

    fn decode<R: io::Read>(r: R) -> io::Result<Self> {
        decoded(r, |m: JointTrajectory| JointCommand {
            header: HotHeader { seq: m.header.seq, stamp: m.header.stamp, frame_id: m.header.frame_id.into() },
            joint_names: m.joint_names.into(),
            point: m.points.first().map(|p| CommandPoint {
                positions: std::array::from_fn(|j| p.positions.get(j).copied().unwrap_or(f64::NAN)),
                velocities: std::array::from_fn(|j| p.velocities.get(j).copied().unwrap_or(f64::NAN)),
                time_from_start: p.time_from_start,
            }),
        })
    }
}
same_ros_type!(JointCommand, JointTrajectory, header);

/// A `~status` text: inline when it fits [`TEXT_INLINE`] bytes (every per-cycle text), else
/// on the heap.
// The inline variant is the point (no heap per cycle); boxing it would allocate.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Text {
    Inline { bytes: [u8; TEXT_INLINE], len: usize },
    Heap(String),
}

impl Default for Text {
    fn default() -> Self {
        Text::Inline { bytes: [0; TEXT_INLINE], len: 0 }
    }
}

impl Text {
    /// `value` formatted (inline if it fits).
    pub fn of(value: &impl fmt::Display) -> Text {
        let mut text = Text::default();
        if write!(text, "{value}").is_err() {
            return Text::Heap(value.to_string());
        }
        text
    }

    pub fn as_str(&self) -> &str {
        match self {
            Text::Inline { bytes, len } => std::str::from_utf8(&bytes[..*len]).unwrap_or(""),
            Text::Heap(s) => s,
        }
    }
}

impl fmt::Write for Text {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        match self {
            Text::Inline { bytes, len } => {
                let end = *len + s.len();
                if end > TEXT_INLINE {
                    return Err(fmt::Error); // does not fit: the caller formats it on the heap
                }
                bytes[*len..end].copy_from_slice(s.as_bytes());
                *len = end;
                Ok(())
            }
            Text::Heap(h) => h.write_str(s),
        }
    }
}

/// `motomini_dik/TrackingStatus` (`~status`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Status {
    pub header: HotHeader,
    pub code: i8,
    pub message: Text,
    pub velocity_scale: f64,
    pub min_singular_value: f64,
    pub damping: f64,
    pub latency_used_s: f64,
    pub latency_estimate_s: f64,
    pub limiting_joint: i8,
    pub clearance_m: f64,
}

impl RosMsg for Status {
    fn encode<W: io::Write>(&self, mut w: W) -> io::Result<()> {
        self.header.encode(&mut w)?;
        self.code.encode(&mut w)?;
        put_str(&mut w, self.message.as_str())?;
        for v in [self.velocity_scale, self.min_singular_value, self.damping, self.latency_used_s] {
            v.encode(&mut w)?;
        }
        self.latency_estimate_s.encode(&mut w)?;
        self.limiting_joint.encode(&mut w)?;
        self.clearance_m.encode(&mut w)
    }

    fn decode<R: io::Read>(r: R) -> io::Result<Self> {
        decoded(r, |m: TrackingStatus| Status {
            header: HotHeader { seq: m.header.seq, stamp: m.header.stamp, frame_id: m.header.frame_id.into() },
            code: m.code,
            message: Text::Heap(m.message),
            velocity_scale: m.velocity_scale,
            min_singular_value: m.min_singular_value,
            damping: m.damping,
            latency_used_s: m.latency_used_s,
            latency_estimate_s: m.latency_estimate_s,
            limiting_joint: m.limiting_joint,
            clearance_m: m.clearance_m,
        })
    }
}
same_ros_type!(Status, TrackingStatus, header);

/// `motomini_dik/TrackingError` (`~tracking_error`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Error {
    pub header: HotHeader,
    pub position_m: [f64; 3],
    pub position_norm_m: f64,
    pub orientation_rad: [f64; 3],
    pub orientation_norm_rad: f64,
    pub reference_time_s: f64,
}

impl RosMsg for Error {
    fn encode<W: io::Write>(&self, mut w: W) -> io::Result<()> {
        self.header.encode(&mut w)?;
        self.position_m.iter().try_for_each(|v| v.encode(&mut w))?;
        self.position_norm_m.encode(&mut w)?;
        self.orientation_rad.iter().try_for_each(|v| v.encode(&mut w))?;
        self.orientation_norm_rad.encode(&mut w)?;
        self.reference_time_s.encode(&mut w)
    }

    fn decode<R: io::Read>(r: R) -> io::Result<Self> {
        decoded(r, |m: TrackingError| Error {
            header: HotHeader { seq: m.header.seq, stamp: m.header.stamp, frame_id: m.header.frame_id.into() },
            position_m: [m.position_m.x, m.position_m.y, m.position_m.z],
            position_norm_m: m.position_norm_m,
            orientation_rad: [m.orientation_rad.x, m.orientation_rad.y, m.orientation_rad.z],
            orientation_norm_rad: m.orientation_norm_rad,
            reference_time_s: m.reference_time_s,
        })
    }
}
same_ros_type!(Error, TrackingError, header);

/// `geometry_msgs/PoseStamped` (`~desired_pose`, `~actual_pose`): position (m) and the
/// orientation quaternion (x, y, z, w).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pose {
    pub header: HotHeader,
    pub position: [f64; 3],
    pub orientation: [f64; 4],
}

impl RosMsg for Pose {
    fn encode<W: io::Write>(&self, mut w: W) -> io::Result<()> {
        self.header.encode(&mut w)?;
        self.position.iter().chain(self.orientation.iter()).try_for_each(|v| v.encode(&mut w))
    }

    fn decode<R: io::Read>(r: R) -> io::Result<Self> {
        decoded(r, |m: PoseStamped| Pose {
            header: HotHeader { seq: m.header.seq, stamp: m.header.stamp, frame_id: m.header.frame_id.into() },
            position: [m.pose.position.x, m.pose.position.y, m.pose.position.z],
            orientation: [m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w],
        })
    }
}
same_ros_type!(Pose, PoseStamped, header);

#[cfg(test)]
use motomini_dik_test_support::alloc;

#[cfg(test)]
#[path = "hot_msgs_tests.rs"]
mod tests;
