//! Live obstacles in motion: each marker key's velocity, estimated from its successive stamped
//! poses ([`Track`]), and where the obstacle can be over a time window ([`ObstacleMotion::over`]:
//! the bound the guard certifies commands against) or is at one time
//! ([`ObstacleMotion::at`]: the estimate the measured arm is judged against).
//!
//! # The motion model
//! - A marker with no stamp (`header.stamp` 0) declares an obstacle that stands still.
//! - A stamped key's first pose: still, until its next pose (one marker period later) gives
//!   `v = (p_k - p_(k-1)) / (t_k - t_(k-1))`, the planning frame's displacement of the marker's
//!   pose over its stamps. A pose more than the timeout after the key's last one starts the
//!   estimate afresh (still). A pose stamped before the key's last is refused.
//! - A speed above [`MotionLimits::max_speed_m_s`] (`~max_obstacle_speed_m_s`, default 2 m/s,
//!   ISO 13855's approach speed of a hand) is absurd for the cell: the key is unusable and holds
//!   the arm, naming the speed.
//! - Between poses an obstacle moves at its estimated velocity. A **moving** obstacle (faster
//!   than [`STILL_SPEED_M_S`]) whose last pose is older than [`MotionLimits::timeout_s`]
//!   (`~obstacle_timeout_s`) has unknown motion: it may be anywhere within
//!   `max_speed · (t - stamp)` of its last pose (the worst case), so it grows at the largest
//!   speed until its key is updated or deleted.
//!
//! # Over a window
//! An obstacle moving at `v` from its pose at the stamp `t_0`, over `[t_a, t_b]`, sweeps the
//! solid translated along `v (t - t_0)`; the bound the guard uses is the solid moved to the
//! window's middle and grown by half the travel: a sphere's radius by `|v| (t_b - t_a) / 2`, a
//! box's half-extents by the travel's components along its own axes, a cylinder's radius by
//! the travel across its axis and its half-length by the travel along it (each halved). It
//! holds the solid at every time of the window. With unknown motion the solid stays at its
//! last pose, grown by `max_speed · (t_b - t_0)` on every side.

use nalgebra::Vector3;

use crate::arm::shape::{Obstacle, Shape};
use crate::arm::sphere::{Sphere, MAX_COORDINATE_M};

/// Default [`MotionLimits::max_speed_m_s`] (m/s): ISO 13855's approach speed of a hand or arm.
pub const DEFAULT_MAX_OBSTACLE_SPEED_M_S: f64 = 2.0;

/// Default [`MotionLimits::timeout_s`] (s): ten periods of 40 Hz markers, eight of a 30 Hz camera.
pub const DEFAULT_OBSTACLE_TIMEOUT_S: f64 = 0.25;

/// An obstacle slower than this (m/s) stands still: a detector's jitter, not motion (0.1 mm per
/// 25 ms), and no timeout applies to it.
pub const STILL_SPEED_M_S: f64 = 0.004;

/// The bounds of the motion model (the module doc): the largest believable speed and how long a
/// moving obstacle's last pose is trusted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionLimits {
    /// m/s, > 0.
    pub max_speed_m_s: f64,
    /// s, > 0.
    pub timeout_s: f64,
}

impl Default for MotionLimits {
    fn default() -> Self {
        MotionLimits { max_speed_m_s: DEFAULT_MAX_OBSTACLE_SPEED_M_S, timeout_s: DEFAULT_OBSTACLE_TIMEOUT_S }
    }
}

/// What is known of a live obstacle's motion: the stamp of the pose it was placed at and its
/// estimated velocity there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObstacleMotion {
    /// ROS time of the pose (s); 0: unstamped, the obstacle stands still.
    pub stamp_s: f64,
    /// Planning frame (m/s).
    pub velocity_m_s: Vector3<f64>,
}

/// How an obstacle's solid is placed for a check: moved by `shift_m`, grown by `travel_m / 2`
/// along the travel and by `grow_m` on every side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub shift_m: Vector3<f64>,
    pub travel_m: Vector3<f64>,
    pub grow_m: f64,
}

impl Placement {
    /// Where the obstacle was placed.
    pub const AS_IS: Placement =
        Placement { shift_m: Vector3::new(0.0, 0.0, 0.0), travel_m: Vector3::new(0.0, 0.0, 0.0), grow_m: 0.0 };
}

impl ObstacleMotion {
    /// An obstacle that stands still (unstamped).
    pub const STILL: ObstacleMotion = ObstacleMotion { stamp_s: 0.0, velocity_m_s: Vector3::new(0.0, 0.0, 0.0) };

    pub fn speed_m_s(&self) -> f64 {
        self.velocity_m_s.norm()
    }

    /// Faster than [`STILL_SPEED_M_S`].
    pub fn is_moving(&self) -> bool {
        self.stamp_s != 0.0 && self.speed_m_s() > STILL_SPEED_M_S
    }

    /// Moving, and its pose older than the timeout at `t_s`: its motion is unknown.
    pub fn is_stale(&self, t_s: f64, limits: &MotionLimits) -> bool {
        self.is_moving() && t_s - self.stamp_s > limits.timeout_s
    }

    /// The age (s) of the pose at `t_s`, never negative (a publisher's clock ahead of ours).
    fn age_s(&self, t_s: f64) -> f64 {
        (t_s - self.stamp_s).max(0.0)
    }

    /// The bound of the obstacle over `[from_s, to_s]` (the module doc).
    pub fn over(&self, from_s: f64, to_s: f64, limits: &MotionLimits) -> Placement {
        if !self.is_moving() {
            return Placement::AS_IS;
        }
        let (a, b) = (self.age_s(from_s), self.age_s(to_s.max(from_s)));
        if self.is_stale(from_s, limits) {
            return Placement { grow_m: limits.max_speed_m_s * b, ..Placement::AS_IS };
        }
        let v = self.velocity_m_s;
        Placement { shift_m: v * (0.5 * (a + b)), travel_m: v * (b - a), grow_m: 0.0 }
    }

    /// The estimate of where it is at `t_s`: extrapolated at its velocity, at most for the
    /// timeout (then its last pose extrapolated that far: the last the estimate can say).
    pub fn at(&self, t_s: f64, limits: &MotionLimits) -> Placement {
        if !self.is_moving() {
            return Placement::AS_IS;
        }
        let a = self.age_s(t_s).min(limits.timeout_s);
        Placement { shift_m: self.velocity_m_s * a, ..Placement::AS_IS }
    }
}

/// `sphere` placed by `p`.
pub fn place_sphere(sphere: &Sphere, p: &Placement) -> Sphere {
    Sphere {
        center_m: sphere.center_m + p.shift_m,
        radius_m: (sphere.radius_m + 0.5 * p.travel_m.norm() + p.grow_m).min(MAX_COORDINATE_M),
    }
}

/// A live box or cylinder placed by `p` (a sphere as [`place_sphere`]; a plane is not live and
/// stays as it is).
pub fn place_obstacle(obstacle: &Obstacle, p: &Placement) -> Obstacle {
    let shape = match obstacle.shape {
        Shape::Sphere(s) => Shape::Sphere(place_sphere(&s, p)),
        Shape::Box(mut b) => {
            let along = (b.rotation.inverse() * p.travel_m).abs();
            b.center_m += p.shift_m;
            b.half_extents_m += 0.5 * along + Vector3::repeat(p.grow_m);
            Shape::Box(b)
        }
        Shape::Cylinder(mut c) => {
            let local = c.rotation.inverse() * p.travel_m;
            c.center_m += p.shift_m;
            c.radius_m += 0.5 * local.xy().norm() + p.grow_m;
            c.half_length_m += 0.5 * local.z.abs() + p.grow_m;
            Shape::Cylinder(c)
        }
        Shape::Plane(_) => obstacle.shape,
    };
    let placed = Obstacle::new(shape, obstacle.id);
    if obstacle.under_base {
        placed.under_base()
    } else {
        placed
    }
}

/// A marker key's last stamped pose (the planning frame's position of the marker's pose) and
/// its motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Track {
    pub point_m: Vector3<f64>,
    pub motion: ObstacleMotion,
}

/// Why a pose cannot be taken: (the field, the problem).
#[derive(Clone, Debug, PartialEq)]
pub enum TrackProblem {
    /// Refused (the key keeps its obstacle).
    Refused(&'static str, String),
    /// Absurd (the key holds the arm); the track moves on to the new pose.
    Absurd(Track, &'static str, String),
}

impl Track {
    /// The key's track after a pose at `point_m` stamped `stamp_s` (0: unstamped), after
    /// `prev` (the module doc's rules).
    pub fn next(
        prev: Option<&Track>,
        point_m: Vector3<f64>,
        stamp_s: f64,
        limits: &MotionLimits,
    ) -> Result<Track, TrackProblem> {
        let still = |stamp_s| Track { point_m, motion: ObstacleMotion { stamp_s, velocity_m_s: Vector3::zeros() } };
        let Some(prev) = prev.filter(|p| p.motion.stamp_s != 0.0 && stamp_s != 0.0) else {
            return Ok(still(stamp_s));
        };
        let dt = stamp_s - prev.motion.stamp_s;
        if dt < 0.0 {
            return Err(TrackProblem::Refused(
                "header.stamp",
                format!("is {stamp_s:.3} s, {:.3} s before the key's last pose ({:.3} s): an obstacle's poses come in time order", -dt, prev.motion.stamp_s),
            ));
        }
        if dt == 0.0 {
            return Ok(Track { point_m, motion: prev.motion });
        }
        if dt > limits.timeout_s {
            return Ok(still(stamp_s));
        }
        let velocity = (point_m - prev.point_m) / dt;
        let track = Track { point_m, motion: ObstacleMotion { stamp_s, velocity_m_s: velocity } };
        let speed = velocity.norm();
        if speed > limits.max_speed_m_s {
            return Err(TrackProblem::Absurd(
                track,
                "pose",
                format!(
                    "moved {:.1} mm in {:.1} ms since the key's last pose: {speed:.2} m/s, faster than ~max_obstacle_speed_m_s {} m/s (a jump or a wrong stamp?), its motion cannot be bounded",
                    (point_m - prev.point_m).norm() * 1e3,
                    dt * 1e3,
                    limits.max_speed_m_s
                ),
            ));
        }
        Ok(track)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::shape::{Cuboid, Cylinder, ShapeId};
    use nalgebra::Rotation3;

    const LIMITS: MotionLimits = MotionLimits { max_speed_m_s: 2.0, timeout_s: 0.25 };

    fn moving(v: [f64; 3]) -> ObstacleMotion {
        ObstacleMotion { stamp_s: 10.0, velocity_m_s: Vector3::from(v) }
    }

    #[test]
    fn the_bound_over_a_window_holds_the_sphere_at_every_time_of_it() {
        let s = Sphere { center_m: Vector3::new(0.3, 0.0, 0.1), radius_m: 0.02 };
        let m = moving([0.0, 0.2, 0.0]);
        let b = place_sphere(&s, &m.over(10.05, 10.30, &LIMITS));
        for k in 0..=50 {
            let t = 10.05 + 0.25 * f64::from(k) / 50.0;
            let c = s.center_m + m.velocity_m_s * (t - 10.0);
            assert!((c - b.center_m).norm() + s.radius_m <= b.radius_m + 1e-12, "t {t}");
        }
        // Half the travel: 0.2 m/s over 0.25 s is 50 mm, the radius grows by 25 mm.
        assert!((b.radius_m - 0.045).abs() < 1e-12);
        // At one time: moved, not grown.
        let at = place_sphere(&s, &m.at(10.1, &LIMITS));
        assert!((at.center_m.y - 0.02).abs() < 1e-12 && at.radius_m == 0.02);
        // Unstamped or still: as placed.
        assert_eq!(ObstacleMotion::STILL.over(10.0, 11.0, &LIMITS), Placement::AS_IS);
        assert_eq!(moving([0.001, 0.0, 0.0]).over(10.0, 11.0, &LIMITS), Placement::AS_IS);
    }

    #[test]
    fn a_moving_obstacle_not_updated_within_the_timeout_grows_at_the_largest_speed() {
        let s = Sphere { center_m: Vector3::new(0.3, 0.0, 0.1), radius_m: 0.02 };
        let m = moving([0.1, 0.0, 0.0]);
        assert!(!m.is_stale(10.25, &LIMITS) && m.is_stale(10.26, &LIMITS));
        let b = place_sphere(&s, &m.over(10.3, 10.4, &LIMITS));
        assert_eq!(b.center_m, s.center_m);
        assert!((b.radius_m - (0.02 + 2.0 * 0.4)).abs() < 1e-12);
        // The estimate stops at the timeout.
        let at = place_sphere(&s, &m.at(20.0, &LIMITS));
        assert!((at.center_m.x - 0.325).abs() < 1e-12);
    }

    #[test]
    fn a_box_and_a_cylinder_bound_their_sweep() {
        let turn = Rotation3::from_euler_angles(0.3, -0.2, 0.9);
        let cuboid = Cuboid {
            center_m: Vector3::new(0.3, 0.1, 0.2),
            rotation: turn,
            half_extents_m: Vector3::new(0.05, 0.02, 0.03),
        };
        let cylinder =
            Cylinder { center_m: Vector3::new(0.3, 0.1, 0.2), rotation: turn, radius_m: 0.02, half_length_m: 0.06 };
        let m = moving([0.15, -0.1, 0.05]);
        let p = m.over(10.0, 10.3, &LIMITS);
        for shape in [Shape::Box(cuboid), Shape::Cylinder(cylinder)] {
            let o = Obstacle::new(shape, ShapeId::new("o").unwrap());
            let bound = place_obstacle(&o, &p);
            // Every point of the solid at every time of the window is inside the bound.
            let probes = [[1.0, 1.0, 1.0], [-1.0, 1.0, -1.0], [1.0, -1.0, 1.0], [0.0, 0.0, -1.0], [0.7, -0.7, 1.0]];
            for k in 0..=30 {
                let shift = m.velocity_m_s * (0.3 * f64::from(k) / 30.0);
                for d in probes {
                    let local = match shape {
                        Shape::Box(b) => b.half_extents_m.component_mul(&Vector3::from(d)),
                        Shape::Cylinder(c) => {
                            let r = Vector3::new(d[0], d[1], 0.0);
                            let r = if r.norm() > 0.0 { r / r.norm() * c.radius_m } else { r };
                            Vector3::new(r.x, r.y, d[2] * c.half_length_m)
                        }
                        _ => unreachable!(),
                    };
                    let x = cuboid.center_m + turn * local + shift;
                    assert!(bound.signed_distance(&x) <= 1e-12, "{:?} k {k} d {d:?}", o.kind());
                }
            }
        }
    }

    #[test]
    fn the_velocity_comes_from_successive_stamped_poses() {
        let p = |x: f64| Vector3::new(x, 0.0, 0.1);
        let a = Track::next(None, p(0.3), 10.0, &LIMITS).unwrap();
        assert_eq!(a.motion.velocity_m_s, Vector3::zeros());
        let b = Track::next(Some(&a), p(0.305), 10.025, &LIMITS).unwrap();
        assert!((b.motion.velocity_m_s.x - 0.2).abs() < 1e-9 && b.motion.stamp_s == 10.025);
        // Unstamped: still, whatever came before.
        assert_eq!(Track::next(Some(&b), p(0.4), 0.0, &LIMITS).unwrap().motion, ObstacleMotion::STILL);
        // Long after the last pose: the estimate starts afresh.
        assert_eq!(Track::next(Some(&b), p(0.4), 11.0, &LIMITS).unwrap().motion.velocity_m_s, Vector3::zeros());
        // Out of order: refused; a jump: absurd, naming the speed.
        let Err(TrackProblem::Refused(field, why)) = Track::next(Some(&b), p(0.31), 10.0, &LIMITS) else { panic!() };
        assert_eq!(field, "header.stamp");
        assert!(why.contains("before the key's last pose"), "{why}");
        let Err(TrackProblem::Absurd(track, _, why)) = Track::next(Some(&b), p(0.5), 10.05, &LIMITS) else { panic!() };
        assert!(why.contains("moved 195.0 mm in 25.0 ms since the key's last pose: 7.80 m/s, faster than ~max_obstacle_speed_m_s 2 m/s"), "{why}");
        assert_eq!(track.point_m, p(0.5));
    }
}
