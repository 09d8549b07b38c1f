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
    CloudConfig, CloudReducer, CloudReduction, Guard, GuardConfig, DEFAULT_CLOUD_MAX_VOLUMES, DEFAULT_CLOUD_MIN_POINTS,
    DEFAULT_CLOUD_SELF_PADDING_M, DEFAULT_CLOUD_VOXEL_M, MAX_LIVE_SPHERES_LIMIT,
};
use motomini_dik::frames::FrameTree;
use motomini_dik_ros::node::cloud as topic;
use rosrust_msg::sensor_msgs::PointCloud2;

use crate::now_s;
use crate::params::{param_f64, param_positive, param_whole};
use crate::shared::Shared;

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
