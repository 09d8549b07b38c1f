//! RViz markers of a run's paths, as plain message values (no ROS master needed to build or
//! test them): start and goal, the planned path and the actual tool path as lines, in the
//! planning frame. `nodes/scene_visualizer.rs` publishes them latched on
//! `visualization_marker_array` (the topic config/motomini.rviz displays). The obstacles are
//! drawn from the clearance guard's own state by the trajectory node (`guard_view`).

use nalgebra::Vector3;
use rosrust_msg::geometry_msgs::{Point, Pose, Quaternion, Vector3 as RosVector3};
use rosrust_msg::std_msgs::{ColorRGBA, Header};
use rosrust_msg::visualization_msgs::{Marker, MarkerArray};

/// Namespaces of the markers (RViz lists them under the MarkerArray display).
pub const NS_ENDPOINTS: &str = "start_goal";
pub const NS_PLANNED: &str = "planned_path";
pub const NS_ACTUAL: &str = "actual_path";

/// Line widths (m): the planned path is a wide translucent band, the actual tool path a thin
/// line drawn inside it, so both stay visible where they overlap.
pub const PLANNED_WIDTH_M: f64 = 0.008;
pub const ACTUAL_WIDTH_M: f64 = 0.003;

pub(crate) fn color(r: f32, g: f32, b: f32, a: f32) -> ColorRGBA {
    ColorRGBA { r, g, b, a }
}

pub(crate) fn point(p: &Vector3<f64>) -> Point {
    Point { x: p.x, y: p.y, z: p.z }
}

pub(crate) fn base_marker(frame: &str, ns: &str, id: i32, kind: u8) -> Marker {
    Marker {
        header: Header { frame_id: frame.to_string(), ..Default::default() },
        ns: ns.to_string(),
        id,
        type_: kind as i32,
        action: Marker::ADD as i32,
        pose: Pose { orientation: Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }, ..Default::default() },
        ..Default::default()
    }
}

/// The path's start (green) and goal (blue) as 1 cm spheres (none for an empty path).
pub fn endpoint_markers(frame: &str, planned: &[Vector3<f64>]) -> Vec<Marker> {
    let (Some(start), Some(goal)) = (planned.first(), planned.last()) else { return Vec::new() };
    [(0, start, color(0.17, 0.63, 0.17, 1.0)), (1, goal, color(0.12, 0.47, 0.71, 1.0))]
        .into_iter()
        .map(|(id, p, c)| {
            let mut m = base_marker(frame, NS_ENDPOINTS, id, Marker::SPHERE);
            m.pose.position = point(p);
            m.scale = RosVector3 { x: 0.01, y: 0.01, z: 0.01 };
            m.color = c;
            m
        })
        .collect()
}

/// A path as a LINE_STRIP (`width_m` wide). RViz needs at least two points to draw a strip;
/// an empty or one-point path gives a marker with no points (drawn as nothing, replacing an
/// older one).
pub fn path_marker(frame: &str, ns: &str, points: &[Vector3<f64>], rgba: [f32; 4], width_m: f64) -> Marker {
    let mut m = base_marker(frame, ns, 0, Marker::LINE_STRIP);
    m.scale = RosVector3 { x: width_m, y: 0.0, z: 0.0 };
    m.color = color(rgba[0], rgba[1], rgba[2], rgba[3]);
    if points.len() >= 2 {
        m.points = points.iter().map(point).collect();
    }
    m
}

/// Planned path: light blue, translucent; actual tool path: orange.
pub const PLANNED_RGBA: [f32; 4] = [0.3, 0.6, 1.0, 0.35];
pub const ACTUAL_RGBA: [f32; 4] = [1.0, 0.5, 0.05, 1.0];

/// The paths as one array: start, goal, planned and actual path.
pub fn marker_array(frame: &str, planned: &[Vector3<f64>], actual: &[Vector3<f64>]) -> MarkerArray {
    let mut markers = endpoint_markers(frame, planned);
    markers.push(path_marker(frame, NS_PLANNED, planned, PLANNED_RGBA, PLANNED_WIDTH_M));
    markers.push(path_marker(frame, NS_ACTUAL, actual, ACTUAL_RGBA, ACTUAL_WIDTH_M));
    MarkerArray { markers }
}

/// The actual tool path, thinned: a point is kept when it is at least `min_step_m` from the
/// last kept one, up to `max_points` (then every other point is dropped and the step doubled),
/// so a long run stays a small marker. The newest position is always the line's end.
#[derive(Debug, Clone)]
pub struct PathTrace {
    points: Vec<Vector3<f64>>,
    /// The newest position and whether it is also the last kept point.
    tip: Option<Vector3<f64>>,
    min_step_m: f64,
    max_points: usize,
}

impl PathTrace {
    pub fn new(min_step_m: f64, max_points: usize) -> Self {
        Self { points: Vec::new(), tip: None, min_step_m, max_points: max_points.max(2) }
    }

    /// Adds a tool position; true when it was kept as a point of the line (it is the line's
    /// end until the next push either way).
    pub fn push(&mut self, p: Vector3<f64>) -> bool {
        self.tip = Some(p);
        if self.points.last().is_some_and(|last| (p - last).norm() < self.min_step_m) {
            return false;
        }
        if self.points.len() >= self.max_points {
            let last = *self.points.last().expect("max_points >= 2");
            let mut i = 0;
            self.points.retain(|_| {
                i += 1;
                i % 2 == 1
            });
            if self.points.last() != Some(&last) {
                self.points.push(last);
            }
            self.min_step_m *= 2.0;
        }
        self.points.push(p);
        true
    }

    /// The line: the kept points, then the newest position if it was not kept.
    pub fn points(&self) -> Vec<Vector3<f64>> {
        let mut out = self.points.clone();
        if let Some(tip) = self.tip {
            if out.last() != Some(&tip) {
                out.push(tip);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_markers() {
        let planned =
            [Vector3::new(0.207, 0.1, 0.015), Vector3::new(0.15, 0.0, 0.0), Vector3::new(0.096, -0.201, -0.14)];
        let a = marker_array("base", &planned, &[]);
        // start, goal, 2 paths.
        assert_eq!(a.markers.len(), 4);
        let ends: Vec<&Marker> = a.markers.iter().filter(|m| m.ns == NS_ENDPOINTS).collect();
        assert_eq!(ends.len(), 2);
        assert!((ends[0].pose.position.x - 0.207).abs() < 1e-12);
        assert!((ends[1].pose.position.z + 0.14).abs() < 1e-12);
        assert!(a.markers.iter().all(|m| m.header.frame_id == "base" && m.pose.orientation.w == 1.0));
        let ids: Vec<(String, i32)> = a.markers.iter().map(|m| (m.ns.clone(), m.id)).collect();
        let mut unique = ids.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), ids.len(), "ns/id pairs must be unique: {ids:?}");
        let line = a.markers.iter().find(|m| m.ns == NS_PLANNED).unwrap();
        assert_eq!(line.type_, Marker::LINE_STRIP as i32);
        assert_eq!(line.points.len(), 3);
        assert!(a.markers.iter().find(|m| m.ns == NS_ACTUAL).unwrap().points.is_empty());
        // No planned path: no endpoints, two empty lines.
        assert_eq!(marker_array("base", &[], &[]).markers.len(), 2);
    }

    #[test]
    fn path_trace_thins_and_stays_bounded() {
        let mut t = PathTrace::new(0.001, 100);
        assert!(t.push(Vector3::zeros()));
        assert!(!t.push(Vector3::new(0.0005, 0.0, 0.0)));
        for k in 1..=1000 {
            t.push(Vector3::new(0.001 * k as f64, 0.0, 0.0));
        }
        assert!(t.points().len() <= 101, "{}", t.points().len());
        assert!(t.points().len() > 25);
        assert_eq!(t.points()[0], Vector3::zeros());
        assert!((t.points().last().unwrap().x - 1.0).abs() < 1e-12);
        // Still ordered along the motion.
        assert!(t.points().windows(2).all(|w| w[1].x > w[0].x));
    }
}
