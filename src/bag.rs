//! A tracking run read back from a rosbag recorded with `record:=true` (launch/record.launch),
//! so the bench's figures and numbers come from the same file a user records on the real arm.
//!
//! Topics are found by message type, not by name (namespaces and remaps do not matter):
//! - `sensor_msgs/JointState`: the arm's joint positions; the actual tool path is their
//!   forward kinematics (`tool0` in `base`), timed by the header stamp.
//! - `motomini_dik/Reference`: the timed plan (positions every period, from t = 0).
//! - `motomini_dik/TrackingError`: the node's reference clock: a message stamped s with
//!   `reference_time_s` r >= 0 puts the plan's t = 0 at s - r; and the errors it reports,
//!   position and orientation (`orientation_norm_rad`, against the reference's R_d(t)).
//! - `motomini_dik/TrackingStatus`: the node's status codes and latency estimate.
//! - `geometry_msgs/PoseStamped` on a topic named `.../desired_pose`: in position mode (no
//!   reference clock) the first one, sent when the first point is commanded, is t = 0.
//!
//! Damaged bags (a truncated copy, or the `.bag.active` a killed recorder leaves, whose header
//! still says index_pos 0) are read as far as they are whole: the chunk section is scanned
//! record by record ([`scan`]), every whole chunk is read (and the chunk a killed recorder left
//! open, [`OpenChunk`]: its whole records), and [`BagDamage`] says how much was
//! skipped (bytes, and records inside chunks that do not decode). The `rosbag` crate indexes
//! its memory map with the header's offsets (it panics on a truncated file): it is only given a
//! file whose header agrees with its size (a repaired copy in the temp folder when needed), and
//! any panic inside it is caught at this boundary ([`std::panic::catch_unwind`]) and becomes a
//! [`BagError`] naming the file.
//!
//! Messages are decoded with [`rosrust::DynamicMsg`] from the definition each connection record
//! stores (the type with its dependencies after `MSG: pkg/Type` separators), without generated
//! types: `bench_report` reads a bag whatever version of the project's messages recorded it and
//! finds fields by name ([`Fields`]).

use std::collections::HashMap;
use std::fmt;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use rosbag::{ChunkRecord, MessageRecord, RosBag};
use rosrust::{DynamicMsg, MsgMessage, MsgValue};

use motomini_dik::kinematics::{Chain, JointVector, DOF};
use motomini_dik::results::series::Trajectory;

mod layout;

use layout::openable;
pub use layout::{scan, BagLayout, OpenChunk};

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

/// What a damaged bag lost (None in [`BagRun::damage`] for a whole bag).
#[derive(Debug, Clone, PartialEq)]
pub struct BagDamage {
    /// Size of the file (bytes).
    pub file_bytes: u64,
    /// Bytes of it read: the header and the whole chunk records.
    pub read_bytes: u64,
    /// Whole chunks read.
    pub chunks_read: usize,
    /// Records inside the chunks read that did not decode (the rest of such a chunk is skipped).
    pub bad_records: usize,
    /// What was wrong with the file.
    pub reason: String,
}

impl BagDamage {
    /// Bytes skipped.
    pub fn skipped_bytes(&self) -> u64 {
        self.file_bytes - self.read_bytes
    }
}

impl fmt::Display for BagDamage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "damaged bag ({}): read {} whole chunk(s), {} of {} bytes; skipped {} bytes ({:.1} % of the file)",
            self.reason,
            self.chunks_read,
            self.read_bytes,
            self.file_bytes,
            self.skipped_bytes(),
            100.0 * self.skipped_bytes() as f64 / self.file_bytes.max(1) as f64
        )?;
        if self.bad_records > 0 {
            write!(f, " and {} record(s) inside chunks that do not decode", self.bad_records)?;
        }
        Ok(())
    }
}

/// One decoded message.
#[derive(Debug, Clone)]
pub struct BagMessage {
    pub topic: String,
    pub type_name: String,
    /// Time the recorder received it (s since the epoch).
    pub record_time_s: f64,
    /// Field name -> value; read it with [`Fields`].
    pub value: MsgMessage,
}

/// A number (any numeric or bool field) as f64; `time` and `duration` in seconds.
fn number(v: &MsgValue) -> Option<f64> {
    Some(match *v {
        MsgValue::Bool(b) => b as u8 as f64,
        MsgValue::I8(i) => i as f64,
        MsgValue::I16(i) => i as f64,
        MsgValue::I32(i) => i as f64,
        MsgValue::I64(i) => i as f64,
        MsgValue::U8(u) => u as f64,
        MsgValue::U16(u) => u as f64,
        MsgValue::U32(u) => u as f64,
        MsgValue::U64(u) => u as f64,
        MsgValue::F32(f) => f as f64,
        MsgValue::F64(f) => f,
        // sec + nsec * 1e-9 (not ros_message's `seconds()`, nsec / 1e9, which can differ in the
        // last bit): the times the reports were made with.
        MsgValue::Time(t) => t.sec as f64 + t.nsec as f64 * 1e-9,
        MsgValue::Duration(d) => d.sec as f64 + d.nsec as f64 * 1e-9,
        _ => return None,
    })
}

/// Fields of a decoded message by path (`header.stamp`, `position.x`).
pub trait Fields {
    /// Field `path`; None if a name on the way is missing or not a message.
    fn field(&self, path: &str) -> Option<&MsgValue>;

    /// Field `path` as f64 (numbers and bools; `time` and `duration` in seconds).
    fn f64_at(&self, path: &str) -> Option<f64> {
        number(self.field(path)?)
    }

    /// Field `path`, an array of numbers, as f64s.
    fn f64s_at(&self, path: &str) -> Option<Vec<f64>> {
        self.field(path)?.as_slice()?.iter().map(number).collect()
    }

    /// Field `path`, an array of strings.
    fn strs_at(&self, path: &str) -> Option<Vec<String>> {
        self.field(path)?.as_slice()?.iter().map(|v| v.as_str().map(str::to_string)).collect()
    }

    /// Field `path`, an array (of messages: read each with [`Fields`]).
    fn items_at(&self, path: &str) -> Option<&[MsgValue]> {
        self.field(path)?.as_slice()
    }
}

impl Fields for MsgMessage {
    fn field(&self, path: &str) -> Option<&MsgValue> {
        let (first, rest) = path.split_once('.').map_or((path, None), |(a, b)| (a, Some(b)));
        let v = self.get(first)?;
        match rest {
            None => Some(v),
            Some(rest) => v.field(rest),
        }
    }
}

impl Fields for MsgValue {
    fn field(&self, path: &str) -> Option<&MsgValue> {
        self.as_map()?.field(path)
    }
}

/// The decoder of a connection's type, from the definition its connection record holds.
fn decoder(type_name: &str, definition: &str) -> Result<DynamicMsg, String> {
    DynamicMsg::new(type_name, definition).map_err(|e| e.iter().map(|e| e.to_string()).collect::<Vec<_>>().join(": "))
}

/// Decodes one serialized message (a message data record's bytes); every byte must be used.
fn decode(msg: &DynamicMsg, bytes: &[u8]) -> Result<MsgMessage, String> {
    let mut r = Cursor::new(bytes);
    let value = msg.decode(&mut r).map_err(|e| format!("{} bytes that do not fit the definition: {e}", bytes.len()))?;
    match bytes.len() - r.position() as usize {
        0 => Ok(value),
        left => Err(format!("{left} bytes left after the message")),
    }
}

/// Every message of the bag whose type satisfies `wanted`, decoded, in recording order.
/// A damaged bag gives what its whole chunks hold (see [`read_messages_checked`] for what was
/// skipped).
pub fn read_messages(path: &Path, wanted: impl Fn(&str) -> bool) -> Result<Vec<BagMessage>, BagError> {
    read_messages_checked(path, wanted).map(|(m, _)| m)
}

/// Like [`read_messages`], with the damage of a damaged bag. Never panics: a panic inside the
/// `rosbag` crate is an error naming the file.
pub fn read_messages_checked(
    path: &Path,
    wanted: impl Fn(&str) -> bool,
) -> Result<(Vec<BagMessage>, Option<BagDamage>), BagError> {
    let fail = |reason: String| BagError { file: path.to_path_buf(), reason };
    let (file, _copy, damage) = openable(path).map_err(fail)?;
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| decode_all(&file, &wanted))) {
        Ok(Ok((msgs, bad_records))) => {
            let damage = match (damage, bad_records) {
                (Some(d), n) => Some(BagDamage { bad_records: n, ..d }),
                (None, 0) => None,
                (None, n) => {
                    let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
                    Some(BagDamage {
                        file_bytes: bytes,
                        read_bytes: bytes,
                        chunks_read: 0,
                        bad_records: n,
                        reason: "records inside chunks that do not decode".into(),
                    })
                }
            };
            Ok((msgs, damage))
        }
        Ok(Err(reason)) => Err(fail(reason)),
        Err(panic) => {
            let what = panic_text(panic.as_ref());
            Err(fail(format!(
                "the rosbag reader failed on this file (a panic inside the rosbag crate: {what}): the bag is damaged"
            )))
        }
    }
}

/// Decodes every wanted message of a bag whose header agrees with its size; the count of
/// records that do not decode (the rest of their chunk skipped).
/// The message of a caught panic (`payload` from [`std::panic::catch_unwind`]): its `String`
/// or `&str`, else `unknown`.
pub fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "unknown".into())
}

fn decode_all(file: &Path, wanted: &dyn Fn(&str) -> bool) -> Result<(Vec<BagMessage>, usize), String> {
    let bag = RosBag::new(file).map_err(|e| format!("cannot open: {e}"))?;
    let mut connections: HashMap<u32, (String, String, Option<DynamicMsg>)> = HashMap::new();
    let mut out = Vec::new();
    let mut bad_records = 0;
    for record in bag.chunk_records() {
        let chunk = match record {
            Ok(ChunkRecord::Chunk(chunk)) => chunk,
            Ok(_) => continue,
            Err(_) => {
                // The section's records were checked whole by `scan`: stop at the first that is not.
                bad_records += 1;
                break;
            }
        };
        for msg in chunk.messages() {
            let Ok(msg) = msg else {
                bad_records += 1;
                break;
            };
            match msg {
                MessageRecord::Connection(c) => {
                    let msg = if wanted(c.tp) {
                        Some(decoder(c.tp, c.message_definition).map_err(|e| format!("topic {}: {e}", c.topic))?)
                    } else {
                        None
                    };
                    connections.insert(c.id, (c.topic.to_string(), c.tp.to_string(), msg));
                }
                MessageRecord::MessageData(m) => {
                    let Some((topic, ty, Some(msg))) = connections.get(&m.conn_id) else {
                        continue;
                    };
                    let value = decode(msg, m.data).map_err(|e| format!("topic {topic}: {e}"))?;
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
    Ok((out, bad_records))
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
    /// |e_o|, the orientation error against R_d(t), as the node reported it (t, rad).
    pub reported_orientation_error: Vec<(f64, f64)>,
    /// The node's reference time of each measurement (t, r): `tracking_error`'s stamp and
    /// `reference_time_s`, by stamp (`results::metrics::error_series_on_clock`).
    pub reference_clock: Vec<(f64, f64)>,
    pub status: Vec<StatusSample>,
    /// Epoch time (s) of t = 0.
    pub t0_epoch_s: f64,
    /// Where t = 0 comes from.
    pub t0_source: TimeOrigin,
    /// Topics found (name -> type).
    pub topics: Vec<(String, String)>,
    /// What a damaged bag lost (None: the bag is whole).
    pub damage: Option<BagDamage>,
}

fn type_is(ty: &str, suffix: &str) -> bool {
    ty.rsplit('/').next() == Some(suffix)
}

/// The message types a run is read from: joint states, the desired poses and the trajectory
/// node's reference, tracking errors and status.
fn is_run_type(ty: &str) -> bool {
    ty == "sensor_msgs/JointState"
        || ty == "geometry_msgs/PoseStamped"
        || ["Reference", "TrackingError", "TrackingStatus"]
            .iter()
            .any(|s| type_is(ty, s) && ty.starts_with("motomini_dik/"))
}

/// The topics of `msgs` (name, type), in the order they first appear.
fn topics_of(msgs: &[BagMessage]) -> Vec<(String, String)> {
    let mut topics: Vec<(String, String)> = Vec::new();
    for m in msgs {
        if !topics.iter().any(|(t, _)| *t == m.topic) {
            topics.push((m.topic.clone(), m.type_name.clone()));
        }
    }
    topics
}

/// The joint states' tool positions (epoch stamp s, m) by `chain`'s forward kinematics, by
/// stamp; a repeated stamp adds nothing.
fn tool_positions(msgs: &[BagMessage], chain: &Chain) -> Result<Vec<(f64, Vector3<f64>)>, String> {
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
                return Err(format!("topic {}: joint_states has no joint `{n}` (has {msg_names:?})", m.topic));
            };
            q[i] = *pos.get(j).ok_or_else(|| format!("topic {}: fewer positions than names", m.topic))?;
        }
        states.push((stamp, chain.forward(&q).translation.vector));
    }
    states.sort_by(|a, b| a.0.total_cmp(&b.0));
    states.dedup_by(|b, a| b.0 <= a.0);
    Ok(states)
}

/// A `TrackingError` message: (epoch stamp s, reference time s, |p_d - p| m, |e_o| rad if the
/// message has it).
type ErrorSample = (f64, f64, f64, Option<f64>);

/// The trajectory node's tracking errors, in bag order.
fn tracking_errors(msgs: &[BagMessage]) -> Vec<ErrorSample> {
    msgs.iter()
        .filter(|m| type_is(&m.type_name, "TrackingError"))
        .filter_map(|m| {
            Some((
                m.value.f64_at("header.stamp")?,
                m.value.f64_at("reference_time_s")?,
                m.value.f64_at("position_norm_m")?,
                m.value.f64_at("orientation_norm_rad"),
            ))
        })
        .collect()
}

/// The run's t = 0 (epoch s) and where it comes from: the node's reference clock, else the
/// first desired pose, else the first joint state (`first_state_s`).
fn time_origin(msgs: &[BagMessage], errors: &[ErrorSample], first_state_s: f64) -> (f64, TimeOrigin) {
    let clock = errors.iter().find(|(_, r, _, _)| *r >= 0.0).map(|(s, r, _, _)| s - r);
    let first_desired = msgs
        .iter()
        .filter(|m| m.type_name == "geometry_msgs/PoseStamped" && m.topic.ends_with("desired_pose"))
        .find_map(|m| m.value.f64_at("header.stamp").filter(|s| *s > 0.0));
    match (clock, first_desired) {
        (Some(t), _) => (t, TimeOrigin::ReferenceClock),
        (None, Some(t)) => (t, TimeOrigin::FirstDesiredPose),
        (None, None) => (first_state_s, TimeOrigin::FirstJointState),
    }
}

/// The plan from the first `Reference` message, if there is one.
fn planned_path(msgs: &[BagMessage]) -> Result<Option<Trajectory>, String> {
    let Some(m) = msgs.iter().find(|m| type_is(&m.type_name, "Reference")) else {
        return Ok(None);
    };
    let pts = m.value.items_at("points").ok_or_else(|| "Reference without points".to_string())?;
    let mut t = Vec::with_capacity(pts.len());
    let mut p = Vec::with_capacity(pts.len());
    for pt in pts {
        let (Some(ts), Some(x), Some(y), Some(z)) =
            (pt.f64_at("time_from_start_s"), pt.f64_at("position.x"), pt.f64_at("position.y"), pt.f64_at("position.z"))
        else {
            return Err(format!("topic {}: a reference point lacks time_from_start_s or position", m.topic));
        };
        t.push(ts);
        p.push(Vector3::new(x, y, z));
    }
    Ok(Some(Trajectory::new(t, p).map_err(|e| format!("topic {}: {e}", m.topic))?))
}

/// The trajectory node's status samples, times relative to `t0` (epoch s).
fn status_samples(msgs: &[BagMessage], t0: f64) -> Vec<StatusSample> {
    msgs.iter()
        .filter(|m| type_is(&m.type_name, "TrackingStatus"))
        .filter_map(|m| {
            Some(StatusSample {
                t_s: m.value.f64_at("header.stamp").filter(|s| *s > 0.0).unwrap_or(m.record_time_s) - t0,
                code: m.value.f64_at("code")? as i64,
                latency_estimate_s: m.value.f64_at("latency_estimate_s").unwrap_or(f64::NAN),
            })
        })
        .collect()
}

/// The node's reference clock (t, r) from its tracking errors, by stamp; a repeated stamp adds
/// nothing.
fn reference_clock(errors: &[ErrorSample], t0: f64) -> Vec<(f64, f64)> {
    let mut c: Vec<(f64, f64)> = errors.iter().map(|(s, r, _, _)| (s - t0, *r)).collect();
    c.sort_by(|a, b| a.0.total_cmp(&b.0));
    c.dedup_by(|b, a| b.0 <= a.0);
    c
}

/// Reads the run in `path`; the tool path is `chain`'s forward kinematics.
pub fn read_run(path: &Path, chain: &Chain) -> Result<BagRun, BagError> {
    let fail = |reason: String| BagError { file: path.to_path_buf(), reason };
    let (msgs, damage) = read_messages_checked(path, is_run_type)?;
    let topics = topics_of(&msgs);
    let states = tool_positions(&msgs, chain).map_err(fail)?;
    if states.len() < 2 {
        return Err(fail(format!("fewer than 2 joint states (topics: {topics:?})")));
    }
    let errors = tracking_errors(&msgs);
    let (t0, t0_source) = time_origin(&msgs, &errors, states[0].0);
    let actual = Trajectory::new(states.iter().map(|s| s.0 - t0).collect(), states.iter().map(|s| s.1).collect())
        .map_err(|e| fail(format!("joint states: {e}")))?;
    let planned = planned_path(&msgs).map_err(fail)?;
    Ok(BagRun {
        planned,
        actual,
        reported_error: errors.iter().map(|(s, _, e, _)| (s - t0, *e)).collect(),
        reported_orientation_error: errors.iter().filter_map(|(s, _, _, o)| o.map(|o| (s - t0, o))).collect(),
        reference_clock: reference_clock(&errors, t0),
        status: status_samples(&msgs, t0),
        t0_epoch_s: t0,
        t0_source,
        topics,
        damage,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_caught_panic_says_its_message_or_unknown() {
        let caught = |f: fn()| std::panic::catch_unwind(f).unwrap_err();
        assert_eq!(panic_text(caught(|| panic!("record {} is short", 3)).as_ref()), "record 3 is short");
        assert_eq!(panic_text(caught(|| panic!("a literal")).as_ref()), "a literal");
        assert_eq!(panic_text(caught(|| std::panic::panic_any(7_u8)).as_ref()), "unknown");
    }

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
        // The fixture's orientation errors: 0.0001 k rad (make_synthetic_run_bag.py).
        assert_eq!(run.reported_orientation_error.len(), 120);
        assert!(
            (run.reported_orientation_error[30].1 - 0.003).abs() < 1e-12,
            "{:?}",
            run.reported_orientation_error[30]
        );
        assert_eq!(run.reported_orientation_error[30].0, run.reported_error[30].0);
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

    /// A definition as a bag stores it: a comment, constants (numeric and string, whose value
    /// may hold a `#`), `Header`, an array of a nested message from another package, a fixed
    /// array, time and duration.
    const STAMPED: &str = "# a comment\nint8 MODE_A=1\nint8 MODE_B = -2  # comment\nstring S = a # b\nHeader header\ngeometry_msgs/Point[] points\nfloat64[3] gains\nstring name\nduration d\n\
================================================================================\n\
MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n\
================================================================================\n\
MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";

    fn encode_stamped() -> Vec<u8> {
        let mut b = Vec::new();
        b.extend(7u32.to_le_bytes());
        b.extend(12u32.to_le_bytes());
        b.extend(500_000_000u32.to_le_bytes());
        b.extend(4u32.to_le_bytes());
        b.extend(b"base");
        b.extend(2u32.to_le_bytes());
        for v in [0.1f64, 0.2, 0.3, 1.0, 2.0, 3.0] {
            b.extend(v.to_le_bytes());
        }
        for v in [2.0f64, 3.25, 0.05] {
            b.extend(v.to_le_bytes());
        }
        b.extend(3u32.to_le_bytes());
        b.extend(b"abc");
        b.extend((-1i32).to_le_bytes());
        b.extend(500_000_000i32.to_le_bytes());
        b
    }

    #[test]
    fn decodes_nested_arrays_headers_and_skips_constants() {
        let msg = decoder("pkg/Stamped", STAMPED).unwrap();
        let v = decode(&msg, &encode_stamped()).unwrap();
        assert_eq!(v.f64_at("header.seq"), Some(7.0));
        assert_eq!(v.f64_at("header.stamp"), Some(12.5));
        assert_eq!(v.field("header.frame_id"), Some(&MsgValue::String("base".into())));
        let pts = v.items_at("points").unwrap();
        assert_eq!(pts.len(), 2);
        assert_eq!(pts[1].f64_at("y"), Some(2.0));
        assert_eq!(v.f64s_at("gains"), Some(vec![2.0, 3.25, 0.05]));
        assert_eq!(v.strs_at("name"), None);
        assert_eq!(v.field("name").and_then(MsgValue::as_str), Some("abc"));
        assert_eq!(v.f64_at("d"), Some(-0.5));
        assert_eq!(v.field("nope"), None);
        assert_eq!(v.field("name.x"), None);
        assert_eq!(v.len(), 5, "constants are not fields: {:?}", v.keys().collect::<Vec<_>>());
    }

    #[test]
    fn short_or_long_bytes_are_errors() {
        let msg = decoder("pkg/Stamped", STAMPED).unwrap();
        let b = encode_stamped();
        let e = decode(&msg, &b[..b.len() - 1]).unwrap_err();
        assert!(e.contains("do not fit the definition"), "{e}");
        let mut long = b.clone();
        long.push(0);
        assert_eq!(decode(&msg, &long).unwrap_err(), "1 bytes left after the message");
    }

    #[test]
    fn undefined_nested_type_is_an_error() {
        let msg = decoder("pkg/T", "Missing m\n").unwrap();
        let e = decode(&msg, &[]).unwrap_err();
        assert!(e.contains("Missing message dependency: pkg/Missing"), "{e}");
        let e = decoder("pkg/T", "float64 x y z\n").unwrap_err();
        assert!(e.contains("Failed to parse message pkg/T"), "{e}");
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
