//! The depth camera's view for the clearance guard: the `obstacle_cloud` subscriber (each
//! `sensor_msgs/PointCloud2` reduced to live spheres in the subscriber's own thread, off the
//! control loop: `motomini_dik::dik::guard::CloudReducer`, the arm's own points removed at its
//! latest measured joints), its parameters (`~cloud_*`), and what the loop's guard takes
//! ([`Shared::obstacles`]): the `obstacles` markers' set and the cloud's, combined into one
//! update (spheres concatenated; either's hold holds, both named), with the camera's
//! staleness rule (`~cloud_timeout_s`).

use std::sync::{Arc, Mutex};
use std::time::Instant;

use motomini_dik::arm::model::ArmModel;
use motomini_dik::dik::guard::{
    CloudConfig, CloudReducer, CloudReduction, Guard, GuardConfig, LiveUpdate, DEFAULT_CLOUD_MAX_VOLUMES,
    DEFAULT_CLOUD_MIN_POINTS, DEFAULT_CLOUD_SELF_PADDING_M, DEFAULT_CLOUD_VOXEL_M, MAX_LIVE_SPHERES_LIMIT,
};
use motomini_dik::frames::FrameTree;
use motomini_dik_ros::node::cloud as topic;
use rosrust_msg::sensor_msgs::PointCloud2;

use crate::callbacks::Shared;
use crate::config::{param_positive, param_whole};
use crate::now_s;
use crate::params::param_f64;

/// Default `~cloud_timeout_s` (s): a camera silent longer than this holds the arm.
pub const DEFAULT_CLOUD_TIMEOUT_S: f64 = 0.5;

/// At most one repeated cloud line (a hold, skipped points) per this (s).
const CLOUD_LOG_PERIOD_S: f64 = 1.0;

/// The reduction time is summed up once per this (s).
const CLOUD_STATS_PERIOD_S: f64 = 10.0;

/// `~cloud_*`.
#[derive(Clone, Debug)]
pub struct CloudParams {
    pub config: CloudConfig,
    pub timeout_s: f64,
}

/// `~cloud_voxel_m`, `~cloud_max_volumes`, `~cloud_min_points`, `~cloud_self_padding_m`,
/// `~cloud_timeout_s`; the ranges are the library's ([`CloudConfig::validate`]), the refusal
/// named by its parameter.
pub fn read_params() -> Result<CloudParams, String> {
    let config = CloudConfig {
        voxel_m: param_f64(
            "~cloud_voxel_m",
            DEFAULT_CLOUD_VOXEL_M,
            "obstacle_cloud: side of the voxels the points are binned into (m), in [0.001, 1]",
        )?,
        max_volumes: param_whole(
            "~cloud_max_volumes",
            DEFAULT_CLOUD_MAX_VOLUMES,
            0.0,
            u32::MAX as f64,
            "obstacle_cloud: most spheres a cloud becomes (more voxels: the voxel is doubled until they fit)",
        )?,
        min_points_per_voxel: param_whole(
            "~cloud_min_points",
            DEFAULT_CLOUD_MIN_POINTS,
            0.0,
            u32::MAX as f64,
            "obstacle_cloud: fewest points a voxel needs to be an obstacle (fewer: noise), >= 1",
        )?,
        self_filter_padding_m: param_f64(
            "~cloud_self_padding_m",
            DEFAULT_CLOUD_SELF_PADDING_M,
            "obstacle_cloud: padding of the arm's capsules within which points are the arm itself (m), in [0, 0.5]",
        )?,
    };
    config.validate().map_err(|e| {
        let name = match e.field {
            "voxel_m" => "~cloud_voxel_m",
            "max_volumes" => "~cloud_max_volumes",
            "min_points_per_voxel" => "~cloud_min_points",
            _ => "~cloud_self_padding_m",
        };
        format!("parameter {name}: {}", e.message)
    })?;
    let timeout_s = param_positive(
        "~cloud_timeout_s",
        DEFAULT_CLOUD_TIMEOUT_S,
        "obstacle_cloud: once a cloud has come, no new one for longer than this holds the arm (s)",
    )?;
    Ok(CloudParams { config, timeout_s })
}

/// Sets the guard's live limit to `~max_live_spheres` + `~cloud_max_volumes` (the markers'
/// set keeps its own, returned: `guard`'s limit when called).
pub fn with_cloud_limit(guard: &mut GuardConfig, cloud: &CloudParams) -> Result<usize, String> {
    let markers = guard.max_live_spheres;
    guard.max_live_spheres = markers + cloud.config.max_volumes;
    if guard.max_live_spheres > MAX_LIVE_SPHERES_LIMIT {
        return Err(format!(
            "parameters ~max_live_spheres ({markers}) + ~cloud_max_volumes ({}): {} live spheres together, at most {MAX_LIVE_SPHERES_LIMIT}",
            cloud.config.max_volumes, guard.max_live_spheres
        ));
    }
    Ok(markers)
}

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
    stale: Option<Arc<str>>,
    /// Counts the stale holds noticed.
    stale_count: u64,
    /// The combined update last handed out: its sources' version, its own version and it.
    combined: (u64, u64, Arc<LiveUpdate>),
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

/// What the subscriber keeps between clouds: the reducer and its log lines' timing.
struct Reducing {
    reducer: CloudReducer,
    /// When a hold or skip line was last logged, and the clouds since not logged.
    logged_s: f64,
    held_back: u64,
    /// Reduction times (ms) since the last summary, and when that was.
    times_ms: Vec<f64>,
    summed_s: f64,
}

impl Reducing {
    /// `line` (an error if `hold`, else information: no-return pixels are a depth camera's
    /// normal) unless a line was logged less than
    /// [`CLOUD_LOG_PERIOD_S`] ago (then counted, and said with the next one).
    fn log_line(&mut self, now_s: f64, hold: bool, line: &str) {
        if now_s - self.logged_s < CLOUD_LOG_PERIOD_S {
            self.held_back += 1;
            return;
        }
        let more = match self.held_back {
            0 => String::new(),
            n => format!(" (and {n} clouds not logged in the last {CLOUD_LOG_PERIOD_S} s)"),
        };
        if hold {
            rosrust::ros_err!("{}: {line}{more}", topic::TOPIC);
        } else {
            rosrust::ros_info!("{}: {line}{more}", topic::TOPIC);
        }
        (self.logged_s, self.held_back) = (now_s, 0);
    }

    /// The cloud's hold or skipped points, at most once per [`CLOUD_LOG_PERIOD_S`]; the
    /// reduction time summed up once per [`CLOUD_STATS_PERIOD_S`].
    fn log(&mut self, now_s: f64, r: &CloudReduction, took_ms: f64) {
        match (&r.update.hold, r.skipped_note()) {
            (Some(why), _) => self.log_line(now_s, true, &format!("holding the arm: {why}")),
            (None, Some(note)) => self.log_line(now_s, false, &format!("{note}: skipped")),
            (None, None) => {}
        }
        self.times_ms.push(took_ms);
        if now_s - self.summed_s >= CLOUD_STATS_PERIOD_S {
            self.times_ms.sort_by(f64::total_cmp);
            let (median, max) = (self.times_ms[self.times_ms.len() / 2], self.times_ms[self.times_ms.len() - 1]);
            rosrust::ros_info!(
                "{}: {} clouds in {:.0} s reduced in median {median:.1} ms, max {max:.1} ms; the last: {} points, {} of the arm, {} spheres at voxel {} m",
                topic::TOPIC,
                self.times_ms.len(),
                now_s - self.summed_s,
                r.points,
                r.self_points,
                r.update.spheres.len(),
                r.voxel_m
            );
            self.times_ms.clear();
            self.summed_s = now_s;
        }
    }
}

/// The cloud of `msg` reduced with the arm at `q`.
fn reduce(
    reducer: &mut CloudReducer,
    msg: &PointCloud2,
    frame: &str,
    frames: &FrameTree,
    model: &ArmModel,
    q: &motomini_dik::kinematics::JointVector,
) -> CloudReduction {
    let fields = topic::cloud_fields(msg);
    let input = topic::cloud_input(msg, &fields);
    reducer.reduce_in(frame, frames, &input, model, q)
}

/// The `obstacle_cloud` subscriber: each cloud reduced in this subscriber's thread (the arm's
/// model and planning frame the guard's, its joints the latest measured, the transforms
/// `frames`'), then swapped into the shared state whole.
pub fn subscribe(
    shared: &Arc<Mutex<Shared>>,
    params: &CloudParams,
    guard: &Guard,
    frames: Arc<Mutex<FrameTree>>,
) -> Result<rosrust::Subscriber, String> {
    let reducer = CloudReducer::new(params.config.clone()).map_err(|e| format!("{}: {e}", topic::TOPIC))?;
    shared.lock().unwrap().cloud.timeout_s = params.timeout_s;
    let (model, frame) = (guard.model().clone(), guard.frame().to_string());
    let started_s = now_s();
    let state = Mutex::new(Reducing {
        reducer,
        logged_s: f64::NEG_INFINITY,
        held_back: 0,
        times_ms: Vec::new(),
        summed_s: started_s,
    });
    let shared = Arc::clone(shared);
    rosrust::subscribe(topic::TOPIC, 1, move |msg: PointCloud2| {
        let received_s = now_s();
        let mut state = state.lock().unwrap();
        // Before the first joint_states the arm's own points cannot be told from obstacles: the
        // cloud is skipped (as if none had come; the arm does not move without joint_states).
        let Some(q) = shared.lock().unwrap().feedback.joint.map(|j| j.q) else {
            state.log_line(
                received_s,
                false,
                "no joint_states yet: the cloud is skipped (the arm's own points cannot be told from obstacles)",
            );
            return;
        };
        // The transforms copied: the reduction does not keep /tf waiting.
        let tree = frames.lock().unwrap().clone();
        let started = Instant::now();
        let reduction = reduce(&mut state.reducer, &msg, &frame, &tree, &model, &q);
        let took_ms = started.elapsed().as_secs_f64() * 1e3;
        state.log(received_s, &reduction, took_ms);
        let mut s = shared.lock().unwrap();
        s.cloud.update = Arc::new(reduction.update);
        s.cloud.version += 1;
        s.cloud.received_s = Some(received_s);
        s.cloud.stale = None;
    })
    .map_err(|e| format!("subscribe {}: {e}", topic::TOPIC))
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
