//! The state the callbacks fill and the control loop reads (one lock): the driver's feedback,
//! the reference, the `obstacles` markers' live set and the `obstacle_cloud`'s, and the one
//! live update the guard takes from both ([`Shared::obstacles`]).

use std::sync::{Arc, Mutex};

use motomini_dik::dik::guard::LiveUpdate;
use motomini_dik::dik::modes::supervisor::DriverFeedback;
use motomini_dik_ros::node::cloud as topic;
use rosrust_msg::motomini_dik::Reference as ReferenceMsg;

/// What the callbacks fill: the driver's feedback (safety rules in the library) and the reference.
#[derive(Default)]
pub struct Shared {
    pub feedback: DriverFeedback,
    pub reference: Option<ReferenceMsg>,
    /// The live obstacles of the `obstacles` topic as the subscriber last finished them (its
    /// spheres, or why they hold the arm) and a counter of changes: swapped in whole.
    pub live: Arc<LiveUpdate>,
    pub live_version: u64,
    /// The `obstacle_cloud` subscriber's last cloud (`cloud_input.rs`; the guard takes both
    /// through [`Shared::obstacles`]).
    pub cloud: CloudState,
}

pub type SharedState = Arc<Mutex<Shared>>;

/// The cloud's part of the shared state.
#[derive(Default)]
pub struct CloudState {
    /// The last cloud's spheres, or why it holds the arm.
    pub update: Arc<LiveUpdate>,
    /// Counts the clouds.
    pub version: u64,
    /// When the last cloud came (ROS time, s); None: none yet (no camera: no rule).
    pub received_s: Option<f64>,
    pub timeout_s: f64,
    /// Why a camera gone silent holds the arm, once noticed.
    pub stale: Option<Arc<str>>,
    /// Counts the stale holds noticed.
    pub stale_count: u64,
    /// The combined update last handed out: its sources' version, its own version and it.
    pub combined: (u64, u64, Arc<LiveUpdate>),
}

/// The markers' set and the cloud's as one: the spheres concatenated (the markers' first),
/// or, when either holds, the hold naming both reasons.
fn combine(markers: &LiveUpdate, cloud: &LiveUpdate, stale: Option<&str>) -> LiveUpdate {
    let cloud_hold = stale.or(cloud.hold.as_deref()).map(|why| format!("{}: {why}", topic::TOPIC));
    match (&markers.hold, cloud_hold) {
        (None, None) => {
            let mut spheres = Vec::with_capacity(markers.spheres.len() + cloud.spheres.len());
            spheres.extend_from_slice(&markers.spheres);
            spheres.extend_from_slice(&cloud.spheres);
            LiveUpdate { spheres, shapes: markers.shapes.clone(), ..LiveUpdate::default() }
        }
        (Some(m), None) => LiveUpdate { hold: Some(Arc::clone(m)), ..LiveUpdate::default() },
        (None, Some(c)) => LiveUpdate { hold: Some(Arc::from(c)), ..LiveUpdate::default() },
        (Some(m), Some(c)) => LiveUpdate { hold: Some(Arc::from(format!("{m}; {c}"))), ..LiveUpdate::default() },
    }
}

impl Shared {
    /// What the guard takes now (the `obstacles` markers' set and the cloud's, combined) and
    /// its version, which changes only when it does; a camera silent longer than
    /// `~cloud_timeout_s` since its last cloud is noticed here (it holds the arm).
    pub fn obstacles(&mut self, now_s: f64) -> (u64, Arc<LiveUpdate>) {
        let c = &mut self.cloud;
        if let Some(at) = c.received_s {
            let age_s = now_s - at;
            if age_s > c.timeout_s && c.stale.is_none() {
                c.stale = Some(Arc::from(format!(
                    "no cloud for {age_s:.2} s: more than ~cloud_timeout_s {} s (a stale camera is unknown space)",
                    c.timeout_s
                )));
                c.stale_count += 1;
            }
        }
        let sources = self.live_version + c.version + c.stale_count;
        if sources != c.combined.0 {
            let update = combine(&self.live, &c.update, c.stale.as_deref());
            let changed = *c.combined.2 != update;
            c.combined = (sources, c.combined.1 + u64::from(changed), Arc::new(update));
        }
        (c.combined.1, Arc::clone(&c.combined.2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use motomini_dik::arm::sphere::Sphere;
    use motomini_dik::dik::guard::LiveSphere;
    use nalgebra::Vector3;

    fn spheres(ns: &str, n: usize) -> Vec<LiveSphere> {
        (0..n)
            .map(|k| {
                let sphere = Sphere { center_m: Vector3::new(0.3, 0.1 * k as f64, 0.1), radius_m: 0.01 };
                LiveSphere::fixed(Arc::from(ns), k as i32, sphere)
            })
            .collect()
    }

    fn update(s: Vec<LiveSphere>, hold: Option<&str>) -> Arc<LiveUpdate> {
        Arc::new(LiveUpdate { spheres: s, hold: hold.map(Arc::from), ..LiveUpdate::default() })
    }

    #[test]
    fn the_markers_and_the_cloud_combine_and_either_hold_holds_naming_both() {
        let (m, c) = (update(spheres("live", 2), None), update(spheres("cloud", 3), None));
        let both = combine(&m, &c, None);
        assert_eq!(both.hold, None);
        let names: Vec<(&str, i32)> = both.spheres.iter().map(|l| (&*l.ns, l.id)).collect();
        assert_eq!(names, [("live", 0), ("live", 1), ("cloud", 0), ("cloud", 1), ("cloud", 2)]);
        let held = combine(&m, &update(vec![], Some("fields: no `z` field")), None);
        assert_eq!(held.hold.as_deref(), Some("obstacle_cloud: fields: no `z` field"));
        assert!(held.spheres.is_empty());
        let held = combine(&update(vec![], Some("markers[0]: type is 9")), &c, Some("no cloud for 0.6 s"));
        assert_eq!(held.hold.as_deref(), Some("markers[0]: type is 9; obstacle_cloud: no cloud for 0.6 s"));
    }

    #[test]
    fn an_unchanged_cloud_keeps_the_version_and_a_silent_camera_holds_until_the_next_cloud() {
        let mut s = Shared::default();
        s.cloud.timeout_s = 0.5;
        // No cloud yet: no rule, however long.
        assert_eq!(s.obstacles(100.0).0, 0);
        let cloud = |s: &mut Shared, at: f64| {
            s.cloud.update = update(spheres("cloud", 3), None);
            s.cloud.version += 1;
            s.cloud.received_s = Some(at);
            s.cloud.stale = None;
        };
        cloud(&mut s, 100.0);
        let (v1, u1) = s.obstacles(100.01);
        assert_eq!((v1, u1.spheres.len(), u1.hold.clone()), (1, 3, None));
        // The same spheres again: what the guard has does not change.
        cloud(&mut s, 100.03);
        assert_eq!(s.obstacles(100.04).0, v1);
        // Silent past the timeout: held, naming the age; once.
        let (v2, u2) = s.obstacles(100.6);
        assert!(v2 > v1);
        assert_eq!(
            u2.hold.as_deref(),
            Some("obstacle_cloud: no cloud for 0.57 s: more than ~cloud_timeout_s 0.5 s (a stale camera is unknown space)")
        );
        assert_eq!(s.obstacles(101.0).0, v2);
        // The next cloud lifts it.
        cloud(&mut s, 101.1);
        let (v3, u3) = s.obstacles(101.1);
        assert!(v3 > v2);
        assert_eq!((u3.spheres.len(), u3.hold.clone()), (3, None));
    }
}
