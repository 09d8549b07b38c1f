//! A tracking run read back from a rosbag recorded with `record:=true` (launch/record.launch),
//! so the bench's figures and numbers come from the same file a user records on the real arm.
//!
//! Topics are found by message type, not by name (namespaces and remaps do not matter):
//! - `sensor_msgs/JointState`: the arm's joint positions; the actual tool path is their
//!   forward kinematics (`tool0` in `base`), timed by the header stamp.
//! - `motomini_dik/Reference`: the timed plan (positions every period, from t = 0).
//! - `motomini_dik/TrackingError`: the node's reference clock: a message stamped s with
//!   `reference_time_s` r >= 0 puts the plan's t = 0 at s - r.
//! - `motomini_dik/TrackingStatus`: the node's status codes and latency estimate.
//! - `geometry_msgs/PoseStamped` on a topic named `.../desired_pose`: in position mode (no
//!   reference clock) the first one, sent when the first point is commanded, is t = 0.

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use rosbag::{ChunkRecord, MessageRecord, RosBag};

use super::rosmsg::{Schema, Value};
use super::series::Trajectory;
use crate::kinematics::{Chain, JointVector, DOF};

/// A bag that cannot be read or does not hold a run.
#[derive(Debug)]
pub struct BagError {
    pub file: PathBuf,
    pub reason: String,
}

impl fmt::Display for BagError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.reason)
    }
}

impl std::error::Error for BagError {}

/// One decoded message.
#[derive(Debug, Clone)]
pub struct BagMessage {
    pub topic: String,
    pub type_name: String,
    /// Time the recorder received it (s since the epoch).
    pub record_time_s: f64,
    pub value: Value,
}

/// Every message of the bag whose type satisfies `wanted`, decoded, in recording order.
pub fn read_messages(path: &Path, wanted: impl Fn(&str) -> bool) -> Result<Vec<BagMessage>, BagError> {
    let fail = |reason: String| BagError { file: path.to_path_buf(), reason };
    let bag = RosBag::new(path).map_err(|e| fail(format!("cannot open: {e}")))?;
    let mut connections: HashMap<u32, (String, String, Option<Schema>)> = HashMap::new();
    let mut out = Vec::new();
    for record in bag.chunk_records() {
        let ChunkRecord::Chunk(chunk) = record.map_err(|e| fail(format!("bad chunk: {e}")))? else {
            continue;
        };
        for msg in chunk.messages() {
            match msg.map_err(|e| fail(format!("bad record: {e}")))? {
                MessageRecord::Connection(c) => {
                    let schema = if wanted(c.tp) {
                        Some(Schema::parse(c.tp, c.message_definition).map_err(|e| fail(format!("topic {}: {e}", c.topic)))?)
                    } else {
                        None
                    };
                    connections.insert(c.id, (c.topic.to_string(), c.tp.to_string(), schema));
                }
                MessageRecord::MessageData(m) => {
                    let Some((topic, ty, Some(schema))) = connections.get(&m.conn_id) else {
                        continue;
                    };
                    let value = schema.decode(m.data).map_err(|e| fail(format!("topic {topic}: {e}")))?;
                    out.push(BagMessage {
                        topic: topic.clone(),
                        type_name: ty.clone(),
                        record_time_s: m.time as f64 * 1e-9, // rosbag gives nanoseconds
                        value,
                    });
                }
            }
        }
    }
    out.sort_by(|a, b| a.record_time_s.total_cmp(&b.record_time_s));
    Ok(out)
}

/// What a run's t = 0 is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeOrigin {
    /// The node's reference clock (streaming: `TrackingError.reference_time_s`).
    ReferenceClock,
    /// The first desired pose (position mode: the first point commanded).
    FirstDesiredPose,
    /// No clock in the bag: the first joint state.
    FirstJointState,
}

/// A status sample of the trajectory node.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusSample {
    pub t_s: f64,
    pub code: i64,
    pub latency_estimate_s: f64,
}

/// What a run's bag holds, with times relative to the plan's start (t = 0) when the node's
/// reference clock is in the bag, else relative to the first joint state.
#[derive(Debug, Clone)]
pub struct BagRun {
    /// The plan from the `Reference` message, if recorded.
    pub planned: Option<Trajectory>,
    /// Forward kinematics of every joint state.
    pub actual: Trajectory,
    /// |p_d - p| as the node reported it (t, m).
    pub reported_error: Vec<(f64, f64)>,
    pub status: Vec<StatusSample>,
    /// Epoch time (s) of t = 0.
    pub t0_epoch_s: f64,
    /// Where t = 0 comes from.
    pub t0_source: TimeOrigin,
    /// Topics found (name -> type).
    pub topics: Vec<(String, String)>,
}

fn type_is(ty: &str, suffix: &str) -> bool {
    ty.rsplit('/').next() == Some(suffix)
}

/// Reads the run in `path`; the tool path is `chain`'s forward kinematics.
pub fn read_run(path: &Path, chain: &Chain) -> Result<BagRun, BagError> {
    let fail = |reason: String| BagError { file: path.to_path_buf(), reason };
    let msgs = read_messages(path, |ty| {
        ty == "sensor_msgs/JointState"
            || ty == "geometry_msgs/PoseStamped"
            || ["Reference", "TrackingError", "TrackingStatus"].iter().any(|s| type_is(ty, s) && ty.starts_with("motomini_dik/"))
    })?;
    let mut topics: Vec<(String, String)> = Vec::new();
    for m in &msgs {
        if !topics.iter().any(|(t, _)| *t == m.topic) {
            topics.push((m.topic.clone(), m.type_name.clone()));
        }
    }
    // Joint states -> tool positions.
    let names = chain.joint_names();
    let mut states: Vec<(f64, Vector3<f64>)> = Vec::new();
    for m in msgs.iter().filter(|m| m.type_name == "sensor_msgs/JointState") {
        let stamp = m.value.f64_at("header.stamp").filter(|s| *s > 0.0).unwrap_or(m.record_time_s);
        let (Some(msg_names), Some(pos)) = (m.value.strs_at("name"), m.value.f64s_at("position")) else {
            continue;
        };
        let mut q = JointVector::zeros();
        for (i, n) in names.iter().enumerate().take(DOF) {
            let Some(j) = msg_names.iter().position(|m| m == n) else {
                return Err(fail(format!("topic {}: joint_states has no joint `{n}` (has {msg_names:?})", m.topic)));
            };
            q[i] = *pos.get(j).ok_or_else(|| fail(format!("topic {}: fewer positions than names", m.topic)))?;
        }
        states.push((stamp, chain.forward(&q).translation.vector));
    }
    // By stamp; a repeated stamp adds nothing.
    states.sort_by(|a, b| a.0.total_cmp(&b.0));
    states.dedup_by(|b, a| b.0 <= a.0);
    if states.len() < 2 {
        return Err(fail(format!("fewer than 2 joint states (topics: {topics:?})")));
    }
    // The reference clock.
    let errors: Vec<(f64, f64, f64)> = msgs
        .iter()
        .filter(|m| type_is(&m.type_name, "TrackingError"))
        .filter_map(|m| {
            Some((m.value.f64_at("header.stamp")?, m.value.f64_at("reference_time_s")?, m.value.f64_at("position_norm_m")?))
        })
        .collect();
    let clock = errors.iter().find(|(_, r, _)| *r >= 0.0).map(|(s, r, _)| s - r);
    let first_desired = msgs
        .iter()
        .filter(|m| m.type_name == "geometry_msgs/PoseStamped" && m.topic.ends_with("desired_pose"))
        .find_map(|m| m.value.f64_at("header.stamp").filter(|s| *s > 0.0));
    let (t0, t0_source) = match (clock, first_desired) {
        (Some(t), _) => (t, TimeOrigin::ReferenceClock),
        (None, Some(t)) => (t, TimeOrigin::FirstDesiredPose),
        (None, None) => (states[0].0, TimeOrigin::FirstJointState),
    };
    let actual = Trajectory::new(states.iter().map(|s| s.0 - t0).collect(), states.iter().map(|s| s.1).collect())
        .map_err(|e| fail(format!("joint states: {e}")))?;
    let planned = match msgs.iter().find(|m| type_is(&m.type_name, "Reference")) {
        None => None,
        Some(m) => {
            let pts = m.value.items_at("points").ok_or_else(|| fail("Reference without points".into()))?;
            let mut t = Vec::with_capacity(pts.len());
            let mut p = Vec::with_capacity(pts.len());
            for pt in pts {
                let (Some(ts), Some(x), Some(y), Some(z)) = (
                    pt.f64_at("time_from_start_s"),
                    pt.f64_at("position.x"),
                    pt.f64_at("position.y"),
                    pt.f64_at("position.z"),
                ) else {
                    return Err(fail(format!("topic {}: a reference point lacks time_from_start_s or position", m.topic)));
                };
                t.push(ts);
                p.push(Vector3::new(x, y, z));
            }
            Some(Trajectory::new(t, p).map_err(|e| fail(format!("topic {}: {e}", m.topic)))?)
        }
    };
    let status = msgs
        .iter()
        .filter(|m| type_is(&m.type_name, "TrackingStatus"))
        .filter_map(|m| {
            Some(StatusSample {
                t_s: m.value.f64_at("header.stamp").filter(|s| *s > 0.0).unwrap_or(m.record_time_s) - t0,
                code: m.value.f64_at("code")? as i64,
                latency_estimate_s: m.value.f64_at("latency_estimate_s").unwrap_or(f64::NAN),
            })
        })
        .collect();
    Ok(BagRun {
        planned,
        actual,
        reported_error: errors.iter().map(|(s, _, e)| (s - t0, *e)).collect(),
        status,
        t0_epoch_s: t0,
        t0_source,
        topics,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("test/data/synthetic_run.bag")
    }

    /// test/data/make_synthetic_run_bag.py: q = Q0 + W (t - 100.5) from epoch 100.5 s.
    const Q0: [f64; 6] = [0.0, 0.2, -0.1, 0.0, -1.2, 0.0];
    const W: [f64; 6] = [0.1, -0.05, 0.08, 0.0, 0.1, 0.0];

    #[test]
    fn reads_the_synthetic_run() {
        let chain = Chain::motomini().unwrap();
        let run = read_run(&fixture(), &chain).unwrap();
        assert_eq!(run.t0_source, TimeOrigin::ReferenceClock);
        assert!((run.t0_epoch_s - 100.5).abs() < 1e-6, "{}", run.t0_epoch_s);
        assert_eq!(run.actual.len(), 120);
        assert!((run.actual.start_s() + 0.5).abs() < 1e-6);
        // Joint names were reversed in the bag: FK must match the script's q(t) anyway.
        for (&t, p) in run.actual.times_s().iter().zip(run.actual.positions_m()) {
            let q = JointVector::from_fn(|i, _| Q0[i] + W[i] * t.max(0.0));
            assert!((chain.forward(&q).translation.vector - p).norm() < 1e-9, "t {t}");
        }
        let planned = run.planned.as_ref().unwrap();
        assert_eq!(planned.times_s(), &[0.0, 0.025, 0.05]);
        assert!((planned.last() - Vector3::new(0.18, 0.1, 0.015)).norm() < 1e-12);
        assert_eq!(run.reported_error.len(), 120);
        assert!((run.reported_error[30].1 - 0.030).abs() < 1e-12);
        assert!((run.reported_error[30].0 - 0.25).abs() < 1e-6);
        assert_eq!(run.status.first().map(|s| s.code), Some(11));
        assert_eq!(run.status.last().map(|s| s.code), Some(13));
        assert_eq!(run.status[0].latency_estimate_s, 0.2);
        assert_eq!(run.topics.len(), 4);
    }

    #[test]
    fn record_times_are_the_recorders_clock() {
        // The script writes joint states 1 ms after their stamp, from epoch 100 s.
        let msgs = read_messages(&fixture(), |t| t == "sensor_msgs/JointState").unwrap();
        assert_eq!(msgs.len(), 120);
        assert!((msgs[0].record_time_s - 100.001).abs() < 1e-6, "{}", msgs[0].record_time_s);
        assert!((msgs[119].record_time_s - (100.001 + 119.0 * 0.025)).abs() < 1e-6);
        assert!(msgs.windows(2).all(|w| w[1].record_time_s > w[0].record_time_s));
    }

    #[test]
    fn missing_or_wrong_files_name_the_file() {
        let chain = Chain::motomini().unwrap();
        let e = read_run(Path::new("/nonexistent/run.bag"), &chain).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/run.bag: cannot open"), "{e}");
        let e = read_run(&Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml"), &chain).unwrap_err();
        assert!(e.to_string().contains("Cargo.toml: cannot open"), "{e}");
    }
}
