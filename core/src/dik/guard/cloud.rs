//! The guard's depth camera input: a `sensor_msgs/PointCloud2` ([`CloudInput`], its fields as
//! plain values) reduced to a bounded set of live spheres ([`CloudReducer::reduce`]) the guard
//! keeps every link clear of, like the `obstacles` topic's markers.
//!
//! # The reduction
//! 1. **Fields.** `x`, `y`, `z` are read, each FLOAT32 (7) or FLOAT64 (8) with count 1, at
//!    its offset within `point_step`, little or big endian as `is_bigendian` says; other fields
//!    (rgb, intensity...) are ignored. Point `i` of the cloud (row `i / width`, column
//!    `i % width`) starts at `row * row_step + column * point_step`.
//! 2. **Placement.** Each point is moved into the planning frame by the cloud frame's pose
//!    there (the caller's [`FrameTree::lookup`] at the cloud's stamp, [`CloudReducer::reduce_in`]).
//! 3. **No return, out of range.** A point with a NaN or infinite coordinate is a "no return"
//!    pixel in a cloud that says `is_dense: false` (an organized depth image): skipped and
//!    counted ([`CloudReduction::no_return`]); in a cloud that says `is_dense: true` it is a
//!    broken promise, and the cloud holds the arm, naming the point. A point farther than
//!    [`MAX_CLOUD_RANGE_M`] from the planning frame's origin (a wall across the room, not
//!    the tabletop arm's workspace) is skipped and counted ([`CloudReduction::out_of_range`]).
//! 4. **Self filter.** A point inside one of the arm's own capsules ([`ArmModel`] at the arm's
//!    joint vector), each padded by [`CloudConfig::self_filter_padding_m`], is the arm seen by
//!    the camera: skipped and counted ([`CloudReduction::self_points`]). The capsules are
//!    placed once per cloud; a point first meets their common bounding box.
//! 5. **Voxels.** The rest are binned into a grid of cubes of side [`CloudConfig::voxel_m`]
//!    aligned at the planning frame's origin; a voxel with fewer than
//!    [`CloudConfig::min_points_per_voxel`] points is noise (its points are counted in
//!    [`CloudReduction::sparse_points`]). More occupied voxels than
//!    [`CloudConfig::max_volumes`]: the voxel is doubled (the counts of the fine voxels summed
//!    into the coarse ones) until they fit, up to [`MAX_VOXEL_M`]; still too many holds the arm.
//! 6. **Volumes.** Each kept voxel is its bounding sphere (its centre, half its diagonal plus
//!    [`BOUND_SLACK_M`]), a [`LiveSphere`] of namespace [`CLOUD_NS`], id = its rank in voxel
//!    order: every kept point is inside one of them.
//!
//! Bad input is never a panic and never ignored: a missing field, a field of another type or
//! count, offsets beyond `point_step`, `row_step` below `width * point_step`, `data` not
//! `height * row_step` bytes, a frame the transforms do not place, a NaN in a dense cloud:
//! each gives [`CloudReduction::update`] a hold naming the field (the guard halts the arm).
//!
//! # Cost
//! Linear in the points (one pass, a hash map of voxels) plus the occupied voxels per
//! coarsening; the reducer owns its maps and clears them per cloud (no reallocation once they
//! have grown to their largest). 100,000 points: `benches/cloud.rs`.
//!
//! # Files
//! The reducer is this file; the message's fields and their checks `cloud_layout.rs`; the
//! tests `cloud_tests.rs`.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Vector3};
use thiserror::Error;

#[path = "cloud_layout.rs"]
mod layout;

use layout::{layout, Layout};
pub use layout::{CloudField, CloudInput, POINT_FIELD_FLOAT32, POINT_FIELD_FLOAT64};

use super::live::{LiveSphere, LiveUpdate};
use crate::arm::model::{ArmModel, MAX_CAPSULES};
use crate::arm::sphere::{Sphere, MAX_COORDINATE_M};
use crate::frames::{FrameError, FrameTree};
use crate::kinematics::JointVector;

/// The namespace of the cloud's spheres (their ids are 0, 1, ...): obstacles named `cloud/k`.
pub const CLOUD_NS: &str = "cloud";

/// Points farther than this from the planning frame's origin (m) are skipped and counted:
/// half [`MAX_COORDINATE_M`], so that a voxel's sphere, up to [`MAX_VOXEL_M`], stays a sphere
/// the guard takes (centre and radius within [`MAX_COORDINATE_M`]).
pub const MAX_CLOUD_RANGE_M: f64 = 0.5 * MAX_COORDINATE_M;

/// The largest voxel the coarsening goes to (m).
pub const MAX_VOXEL_M: f64 = 4.0;

/// Added to a voxel's half diagonal (m): a point on a voxel's corner is inside its sphere
/// whatever the rounding.
pub const BOUND_SLACK_M: f64 = 1e-9;

/// Defaults of [`CloudConfig`].
pub const DEFAULT_CLOUD_VOXEL_M: f64 = 0.02;
pub const DEFAULT_CLOUD_MAX_VOLUMES: usize = 128;
pub const DEFAULT_CLOUD_MIN_POINTS: usize = 2;
pub const DEFAULT_CLOUD_SELF_PADDING_M: f64 = 0.01;

/// Range of [`CloudConfig::voxel_m`] (m).
pub const CLOUD_VOXEL_RANGE_M: (f64, f64) = (0.001, 1.0);
/// Largest [`CloudConfig::max_volumes`] (the guard's own limit, [`super::MAX_LIVE_SPHERES_LIMIT`]).
pub const CLOUD_MAX_VOLUMES_LIMIT: usize = super::MAX_LIVE_SPHERES_LIMIT;
/// Largest [`CloudConfig::self_filter_padding_m`] (m).
pub const CLOUD_MAX_SELF_PADDING_M: f64 = 0.5;

/// The reducer's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct CloudConfig {
    /// Side of the finest voxel (m), in [`CLOUD_VOXEL_RANGE_M`]. Default 0.02.
    pub voxel_m: f64,
    /// Most spheres a cloud becomes, in [1, [`CLOUD_MAX_VOLUMES_LIMIT`]]. Default 128.
    pub max_volumes: usize,
    /// Fewest points a voxel needs to be kept (fewer: noise), >= 1. Default 2.
    pub min_points_per_voxel: usize,
    /// Padding of the arm's capsules for the self filter (m), in [0,
    /// [`CLOUD_MAX_SELF_PADDING_M`]]. Default 0.01.
    pub self_filter_padding_m: f64,
}

impl Default for CloudConfig {
    fn default() -> Self {
        CloudConfig {
            voxel_m: DEFAULT_CLOUD_VOXEL_M,
            max_volumes: DEFAULT_CLOUD_MAX_VOLUMES,
            min_points_per_voxel: DEFAULT_CLOUD_MIN_POINTS,
            self_filter_padding_m: DEFAULT_CLOUD_SELF_PADDING_M,
        }
    }
}

/// A [`CloudConfig`] refused, naming the field.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("cloud `{field}`: {message}")]
pub struct CloudConfigError {
    pub field: &'static str,
    pub message: String,
}

impl CloudConfig {
    /// Every field finite and in its range; the error names the field.
    pub fn validate(&self) -> Result<(), CloudConfigError> {
        let err = |field: &'static str, message: String| Err(CloudConfigError { field, message });
        let (lo, hi) = CLOUD_VOXEL_RANGE_M;
        if !(self.voxel_m.is_finite() && (lo..=hi).contains(&self.voxel_m)) {
            return err("voxel_m", format!("{} must be a voxel side in [{lo}, {hi}] m", self.voxel_m));
        }
        if !(1..=CLOUD_MAX_VOLUMES_LIMIT).contains(&self.max_volumes) {
            return err(
                "max_volumes",
                format!("{} must be in [1, {CLOUD_MAX_VOLUMES_LIMIT}] (spheres)", self.max_volumes),
            );
        }
        if !(1..=u32::MAX as usize).contains(&self.min_points_per_voxel) {
            return err("min_points_per_voxel", format!("{} must be >= 1 (points)", self.min_points_per_voxel));
        }
        let pad = self.self_filter_padding_m;
        if !(pad.is_finite() && (0.0..=CLOUD_MAX_SELF_PADDING_M).contains(&pad)) {
            return err(
                "self_filter_padding_m",
                format!("{pad} must be a finite padding in [0, {CLOUD_MAX_SELF_PADDING_M}] m"),
            );
        }
        Ok(())
    }
}

/// What one cloud became ([`CloudReducer::reduce`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CloudReduction {
    /// The cloud's spheres ([`CLOUD_NS`], ids 0..), or why the arm must be held (then no
    /// spheres; the reason names the field or the point).
    pub update: LiveUpdate,
    /// The voxel side used (m): [`CloudConfig::voxel_m`] or a doubling of it.
    pub voxel_m: f64,
    /// Points in the cloud (`height * width`).
    pub points: usize,
    /// Points with a NaN or infinite coordinate in a cloud that is not dense: skipped.
    pub no_return: usize,
    /// Points beyond [`MAX_CLOUD_RANGE_M`] of the planning frame's origin: skipped.
    pub out_of_range: usize,
    /// Points inside the arm's padded capsules: skipped.
    pub self_points: usize,
    /// Points in voxels with fewer than [`CloudConfig::min_points_per_voxel`]: dropped as noise.
    pub sparse_points: usize,
}

impl CloudReduction {
    /// A cloud that holds the arm for `why`.
    fn hold(why: String, points: usize) -> CloudReduction {
        CloudReduction {
            update: LiveUpdate { hold: Some(Arc::from(why)), ..LiveUpdate::default() },
            points,
            ..CloudReduction::default()
        }
    }

    /// The skipped points worth a log line, e.g. "1234 of 100000 points had no return (NaN or
    /// infinite)"; None when none was skipped for no return or range.
    pub fn skipped_note(&self) -> Option<String> {
        let mut parts = Vec::new();
        if self.no_return > 0 {
            parts.push(format!("{} of {} points had no return (NaN or infinite)", self.no_return, self.points));
        }
        if self.out_of_range > 0 {
            parts.push(format!(
                "{} of {} points were beyond {MAX_CLOUD_RANGE_M} m of the planning frame's origin",
                self.out_of_range, self.points
            ));
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }
}

/// A voxel's key: its three grid indices packed into 21 bits each.
type Key = u64;

const KEY_BITS: u32 = 21;
const KEY_BIAS: i64 = 1 << (KEY_BITS - 1);
const KEY_MASK: u64 = (1 << KEY_BITS) - 1;

fn pack(i: [i64; 3]) -> Key {
    i.iter().fold(0, |k, &v| (k << KEY_BITS) | ((v + KEY_BIAS) as u64 & KEY_MASK))
}

fn unpack(k: Key) -> [i64; 3] {
    [2, 1, 0].map(|s| ((k >> (s * KEY_BITS)) & KEY_MASK) as i64 - KEY_BIAS)
}

/// A multiplicative hash of a key (the keys are already well spread over their bits).
#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ u64::from(b)).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        }
    }

    fn write_u64(&mut self, v: u64) {
        self.0 = (v ^ (v >> 29)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

type VoxelMap = HashMap<Key, u32, BuildHasherDefault<KeyHasher>>;

/// The arm's capsules at one configuration, padded, with their common bounding box.
struct SelfFilter {
    count: usize,
    a: [Vector3<f64>; MAX_CAPSULES],
    ab: [Vector3<f64>; MAX_CAPSULES],
    inv_len2: [f64; MAX_CAPSULES],
    r2: [f64; MAX_CAPSULES],
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

impl SelfFilter {
    fn new(model: &ArmModel, q: &JointVector, padding_m: f64) -> SelfFilter {
        let state = model.state(q);
        let mut f = SelfFilter {
            count: model.capsule_count(),
            a: [Vector3::zeros(); MAX_CAPSULES],
            ab: [Vector3::zeros(); MAX_CAPSULES],
            inv_len2: [0.0; MAX_CAPSULES],
            r2: [0.0; MAX_CAPSULES],
            lo: Vector3::repeat(f64::INFINITY),
            hi: Vector3::repeat(f64::NEG_INFINITY),
        };
        for (k, &radius) in model.radii_m().iter().enumerate() {
            let (a, b) = state.capsule(k);
            let r = radius + padding_m;
            let ab = b - a;
            let len2 = ab.norm_squared();
            f.a[k] = a;
            f.ab[k] = ab;
            f.inv_len2[k] = if len2 > 0.0 { 1.0 / len2 } else { 0.0 };
            f.r2[k] = r * r;
            f.lo = f.lo.inf(&(a.inf(&b) - Vector3::repeat(r)));
            f.hi = f.hi.sup(&(a.sup(&b) + Vector3::repeat(r)));
        }
        f
    }

    /// True when `p` is inside a padded capsule.
    #[inline]
    fn contains(&self, p: &Vector3<f64>) -> bool {
        if (0..3).any(|k| p[k] < self.lo[k] || p[k] > self.hi[k]) {
            return false;
        }
        (0..self.count).any(|k| {
            let ap = p - self.a[k];
            let t = (ap.dot(&self.ab[k]) * self.inv_len2[k]).clamp(0.0, 1.0);
            (ap - t * self.ab[k]).norm_squared() <= self.r2[k]
        })
    }
}

/// The per-point counts of one pass.
#[derive(Default)]
struct Counts {
    no_return: usize,
    out_of_range: usize,
    self_points: usize,
}

/// Reduces clouds to live spheres ([`CloudReducer::reduce`]; the module's doc has the rules),
/// keeping its voxel maps from one cloud to the next.
#[derive(Debug)]
pub struct CloudReducer {
    config: CloudConfig,
    ns: Arc<str>,
    /// Points per finest voxel.
    fine: VoxelMap,
    /// Points per voxel of the current coarsening.
    coarse: VoxelMap,
    /// The kept voxels' keys, sorted.
    kept: Vec<Key>,
}

impl CloudReducer {
    /// A reducer of `config` (validated).
    pub fn new(config: CloudConfig) -> Result<CloudReducer, CloudConfigError> {
        config.validate()?;
        Ok(CloudReducer {
            config,
            ns: Arc::from(CLOUD_NS),
            fine: VoxelMap::default(),
            coarse: VoxelMap::default(),
            kept: Vec::new(),
        })
    }

    pub fn config(&self) -> &CloudConfig {
        &self.config
    }

    /// [`CloudReducer::reduce`] with the cloud placed in planning frame `frame` by `frames` at
    /// its stamp (a leading `/` of its frame is ignored; the planning frame itself: no
    /// transform). A frame the transforms do not place holds the arm, naming why.
    pub fn reduce_in(
        &mut self,
        frame: &str,
        frames: &FrameTree,
        cloud: &CloudInput<'_>,
        model: &ArmModel,
        q: &JointVector,
    ) -> CloudReduction {
        let cloud_frame = cloud.frame_id.strip_prefix('/').unwrap_or(cloud.frame_id);
        let placed = if cloud_frame == frame {
            Isometry3::identity()
        } else {
            match frames.lookup(frame, cloud_frame, cloud.stamp_s) {
                Ok(placed) => placed,
                Err(e) => {
                    let why = match e {
                        FrameError::Unconnected { .. } if frames.is_empty() => "no transform is known".to_string(),
                        e => e.to_string(),
                    };
                    let points = cloud.height as usize * cloud.width as usize;
                    return CloudReduction::hold(
                        format!("header.frame_id is `{}`, not the planning frame `{frame}`: {why}, the cloud cannot be placed", cloud.frame_id),
                        points,
                    );
                }
            }
        };
        self.reduce(cloud, &placed, model, q)
    }

    /// The cloud's spheres in the planning frame (`placed`: the cloud frame's pose there), the
    /// arm's own points (`model` at `q`) removed; or a hold naming the bad field or point.
    pub fn reduce(
        &mut self,
        cloud: &CloudInput<'_>,
        placed: &Isometry3<f64>,
        model: &ArmModel,
        q: &JointVector,
    ) -> CloudReduction {
        let points = cloud.height as usize * cloud.width as usize;
        let layout = match layout(cloud) {
            Ok(layout) => layout,
            Err(why) => return CloudReduction::hold(why, points),
        };
        let filter = SelfFilter::new(model, q, self.config.self_filter_padding_m);
        let counts = match self.bin(cloud, &layout, placed, &filter) {
            Ok(counts) => counts,
            Err(why) => return CloudReduction::hold(why, points),
        };
        let (voxel_m, sparse_points) = match self.coarsen() {
            Ok(found) => found,
            Err(why) => return CloudReduction::hold(why, points),
        };
        let radius_m = 0.5 * 3f64.sqrt() * voxel_m + BOUND_SLACK_M;
        let spheres = self
            .kept
            .iter()
            .enumerate()
            .map(|(id, &key)| {
                let centre = Vector3::from(unpack(key).map(|i| (i as f64 + 0.5) * voxel_m));
                LiveSphere::fixed(Arc::clone(&self.ns), id as i32, Sphere { center_m: centre, radius_m })
            })
            .collect();
        CloudReduction {
            update: LiveUpdate { spheres, ..LiveUpdate::default() },
            voxel_m,
            points,
            no_return: counts.no_return,
            out_of_range: counts.out_of_range,
            self_points: counts.self_points,
            sparse_points,
        }
    }

    /// One pass over the points into the finest voxels.
    fn bin(
        &mut self,
        cloud: &CloudInput<'_>,
        layout: &Layout,
        placed: &Isometry3<f64>,
        filter: &SelfFilter,
    ) -> Result<Counts, String> {
        self.fine.clear();
        let mut counts = Counts::default();
        let inv = 1.0 / self.config.voxel_m;
        // (key, points) of the voxel of the points just seen.
        let mut run: (Key, u32) = (0, 0);
        let (width, step, row_step) = (cloud.width as usize, cloud.point_step as usize, cloud.row_step as usize);
        for row in 0..cloud.height as usize {
            let row_data = &cloud.data[row * row_step..row * row_step + width * step];
            for (column, point) in row_data.chunks_exact(step.max(1)).take(width).enumerate() {
                let raw = layout.read(point);
                if !raw.iter().all(|v| v.is_finite()) {
                    if cloud.is_dense {
                        let index = row * width + column;
                        return Err(format!(
                            "point {index} (row {row}, column {column}) is ({}, {}, {}) in a cloud that says is_dense: true",
                            raw[0], raw[1], raw[2]
                        ));
                    }
                    counts.no_return += 1;
                    continue;
                }
                let p = (placed * Point3::from(raw)).coords;
                if !(p.norm_squared() <= MAX_CLOUD_RANGE_M * MAX_CLOUD_RANGE_M) {
                    counts.out_of_range += 1;
                    continue;
                }
                if filter.contains(&p) {
                    counts.self_points += 1;
                    continue;
                }
                // Neighbouring pixels mostly share a voxel: counted together, one map access.
                let key = pack([0, 1, 2].map(|k| (p[k] * inv).floor() as i64));
                if key != run.0 {
                    self.flush(run);
                    run = (key, 0);
                }
                run.1 += 1;
            }
        }
        self.flush(run);
        Ok(counts)
    }

    /// Adds a run of `run.1` points in voxel `run.0` to the finest voxels.
    fn flush(&mut self, run: (Key, u32)) {
        if run.1 > 0 {
            *self.fine.entry(run.0).or_insert(0) += run.1;
        }
    }

    /// The kept voxels at the finest voxel that gives at most `max_volumes` of them (sorted in
    /// `kept`): the voxel side and the points dropped as noise.
    fn coarsen(&mut self) -> Result<(f64, usize), String> {
        let min = self.config.min_points_per_voxel as u64;
        let mut voxel_m = self.config.voxel_m;
        let mut level = 0u32;
        loop {
            let map = if level == 0 {
                &self.fine
            } else {
                self.coarse.clear();
                for (&key, &n) in &self.fine {
                    let coarse = pack(unpack(key).map(|i| i >> level));
                    *self.coarse.entry(coarse).or_insert(0) += n;
                }
                &self.coarse
            };
            let kept = map.values().filter(|&&n| u64::from(n) >= min).count();
            if kept <= self.config.max_volumes {
                self.kept.clear();
                self.kept.extend(map.iter().filter(|(_, &n)| u64::from(n) >= min).map(|(&k, _)| k));
                self.kept.sort_unstable();
                let sparse = map.values().filter(|&&n| u64::from(n) < min).map(|&n| n as usize).sum();
                return Ok((voxel_m, sparse));
            }
            if 2.0 * voxel_m > MAX_VOXEL_M {
                return Err(format!(
                    "{kept} occupied voxels even at voxel {voxel_m} m: more than max_volumes {}",
                    self.config.max_volumes
                ));
            }
            voxel_m *= 2.0;
            level += 1;
        }
    }
}

#[cfg(test)]
#[path = "cloud_tests.rs"]
mod tests;
