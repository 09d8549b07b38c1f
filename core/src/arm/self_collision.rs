//! Self-collision: the pairs of link volumes that are checked against each other like an
//! obstacle, chosen once from the arm model as MoveIt's SRDF `disable_collisions` list is
//! chosen, and the certified self-distance of a configuration and of a joint motion.
//!
//! **The pair list** ([`SelfPairs::for_model`]): every pair of capsules of two different links
//! ([`super::model::LinkCapsule::link`]) is checked except, each recorded with its reason
//! ([`ExcludedPair`]):
//! - **Adjacent**: the links share a joint. A link's place on the chain is the range of frames
//!   its capsules are fixed in ([`body_frames`]: a URDF link's frame; the skeleton capsules'
//!   own link, the wrist + tool spanning joints 4-6); links whose ranges overlap or are one
//!   frame apart are adjacent (a fixed joint, as a tool on the flange, is frame 0 apart);
//! - **Always**: the two links' volumes overlap (distance ≤ 0) at every sample: checking them
//!   would refuse every configuration (skeleton capsules meeting at a joint's origin);
//! - **Never**: the closest the two links come over the sampling stays at or above the safety
//!   distance [`SelfPairs::safety_m`] = max([`NEVER_SAFETY_M`], [`NEVER_SAFETY_MARGINS`] ×
//!   margin). Sampling is a heuristic: a pair that comes near touching somewhere is never
//!   excluded, only one whose sampled closest approach is many margins away;
//! - **Srdf**: listed in an SRDF's `<disable_collisions>` ([`super::srdf`],
//!   [`SelfPairs::exclude`]), with the file's reason.
//!
//! The sampling is dense and reproducible: [`SAMPLE_COUNT`] configurations uniform in the URDF
//! joint limits from the fixed seed [`SAMPLE_SEED`] (splitmix64), plus q = 0. The list of a
//! model is computed once per process (a small cache keyed by the capsules, the joint limits
//! and the safety distance).
//!
//! **The distance** of a checked pair is the distance between the two capsule axes less both
//! radii ([`segment_distance_m`]). Over a joint motion both capsules move, each by at most its
//! [`ArmModel::swept_bound_m`], so the pair's distance changes by at most the sum of the two
//! bounds: [`SelfPairs::certify`] bounds the motion between two configurations with the one
//! bisection [`super::swept`] uses for obstacles ([`super::bisection`]). The hot path is fixed arrays, no heap allocation.

use std::sync::Mutex;

use nalgebra::Vector3;

use super::bisection::{self, lower_bound, Distances, MotionBounds};
use super::model::{ArmModel, ArmState, Clearance, LinkName, MAX_CAPSULES, SELF_OBSTACLE, SKELETON_NAMES};
use crate::kinematics::{JointVector, DOF};

/// Smallest safety distance (m) a pair's sampled closest approach must keep to be excluded as
/// "Never".
pub const NEVER_SAFETY_M: f64 = 0.05;
/// The safety distance is at least this many margins.
pub const NEVER_SAFETY_MARGINS: f64 = 5.0;
/// Configurations sampled (besides q = 0).
pub const SAMPLE_COUNT: usize = 20_000;
/// The sampling's fixed seed.
pub const SAMPLE_SEED: u64 = 0x4d6f_746f_4d49_4e49;
/// Most checked capsule pairs a model may have: every pair of [`MAX_CAPSULES`] capsules.
pub const MAX_SELF_PAIRS: usize = MAX_CAPSULES * (MAX_CAPSULES - 1) / 2;

/// Why a pair of links is not checked.
#[derive(Clone, Debug, PartialEq)]
pub enum Exclusion {
    /// The links share a joint.
    Adjacent,
    /// The sampled closest approach (m) stays at or above the safety distance.
    Never { closest_m: f64 },
    /// The volumes overlap at every sample; `farthest_m` the largest sampled distance (≤ 0).
    Always { farthest_m: f64 },
    /// An SRDF's `disable_collisions`, with its `reason`.
    Srdf { reason: String },
}

/// A pair of links not checked, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct ExcludedPair {
    pub link_a: String,
    pub link_b: String,
    pub why: Exclusion,
}

/// The smallest self-distance at a configuration: capsules `link` and `other` (indices into
/// the model's capsules), their names and the distance (m; +∞ without checked pairs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelfClearance {
    pub clearance_m: f64,
    pub link: usize,
    pub link_name: LinkName,
    pub other: usize,
    pub other_name: LinkName,
}

impl SelfClearance {
    /// This self-distance as a [`Clearance`]: its link, the other link (obstacle
    /// [`SELF_OBSTACLE`]).
    pub fn as_clearance(&self) -> Clearance {
        Clearance {
            clearance_m: self.clearance_m,
            link: self.link,
            obstacle: SELF_OBSTACLE,
            link_name: self.link_name,
            shape: None,
            other_link: Some(self.other_name),
        }
    }

    /// No checked pair: +∞.
    pub const NONE: SelfClearance = SelfClearance {
        clearance_m: f64::INFINITY,
        link: 0,
        link_name: LinkName::empty(),
        other: 0,
        other_name: LinkName::empty(),
    };
}

/// Two checked volumes closer than the floor somewhere on a motion (or not certified apart).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("{}", describe(self))]
pub struct SelfCollision {
    /// Where on the motion (0 at its start, 1 at its end), and the configuration there (rad).
    pub s: f64,
    pub q_rad: JointVector,
    /// The two volumes and their distance there (m).
    pub nearest: SelfClearance,
    /// The floor asked for (m).
    pub margin_m: f64,
    /// True when no configuration below the floor was found but the bound could not certify
    /// the motion within [`bisection::MAX_BISECTION_DEPTH`] bisections.
    pub unresolved: bool,
}

fn describe(c: &SelfCollision) -> String {
    let n = &c.nearest;
    let (a, b, margin_mm) = (n.link_name, n.other_name, c.margin_m * 1e3);
    let what = if c.unresolved {
        format!("`{a}` cannot be certified farther than the margin from `{b}`")
    } else if n.clearance_m < 0.0 {
        format!("`{a}` would overlap `{b}` by {:.1} mm", -n.clearance_m * 1e3)
    } else {
        format!("`{a}` would come within {:.1} mm of `{b}`", n.clearance_m * 1e3)
    };
    format!("{what} (margin {margin_mm:.1} mm) at s = {:.4} of the motion", c.s)
}

/// The checked capsule pairs of a model and the excluded link pairs.
#[derive(Clone, Debug, PartialEq)]
pub struct SelfPairs {
    count: usize,
    pairs: [(u8, u8); MAX_SELF_PAIRS],
    excluded: Vec<ExcludedPair>,
    safety_m: f64,
}

/// Frames (first, last) a capsule of `model` is fixed in: the skeleton capsules' own link
/// (base column 0, shoulder 1, upper arm 2, forearm 3, wrist + tool 4..=DOF), a URDF
/// capsule's frames.
pub fn body_frames(model: &ArmModel, k: usize) -> (usize, usize) {
    let c = model.capsule_spec(k);
    match SKELETON_NAMES.iter().position(|n| *n == c.link.as_str()) {
        Some(4) => (4, DOF),
        Some(g) => (g, g),
        None => (c.a.frame.min(c.b.frame), c.a.frame.max(c.b.frame)),
    }
}

/// Distance (m) between segments p1-q1 and p2-q2 (closest points, clamped to both segments).
#[inline]
pub fn segment_distance_m(p1: &Vector3<f64>, q1: &Vector3<f64>, p2: &Vector3<f64>, q2: &Vector3<f64>) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    const TINY: f64 = 1e-24;
    let (s, t) = if a <= TINY && e <= TINY {
        (0.0, 0.0)
    } else if a <= TINY {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= TINY {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let s = if denom > 1e-12 * a * e { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let t = (b * s + f) / e;
            if t < 0.0 {
                ((-c / a).clamp(0.0, 1.0), 0.0)
            } else if t > 1.0 {
                (((b - c) / a).clamp(0.0, 1.0), 1.0)
            } else {
                (s, t)
            }
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// splitmix64: the sampling's reproducible generator.
struct SplitMix(u64);

impl SplitMix {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One candidate link pair of the sampling: its capsule pairs, closest and farthest distance.
struct Candidate {
    links: (LinkName, LinkName),
    capsules: Vec<(u8, u8)>,
    closest_m: f64,
    farthest_m: f64,
}

type CacheEntry = (Vec<u64>, SelfPairs);
static CACHE: Mutex<Vec<CacheEntry>> = Mutex::new(Vec::new());
const CACHE_ENTRIES: usize = 32;

impl SelfPairs {
    /// No pair checked (self-collision off).
    pub fn none() -> SelfPairs {
        SelfPairs { count: 0, pairs: [(0, 0); MAX_SELF_PAIRS], excluded: Vec::new(), safety_m: NEVER_SAFETY_M }
    }

    /// The pair list of `model` for the margin `margin_m` (m) (module doc), less the model's
    /// SRDF pairs ([`ArmModel::disabled_collisions`]).
    pub fn for_model(model: &ArmModel, margin_m: f64) -> SelfPairs {
        let safety_m = NEVER_SAFETY_M.max(NEVER_SAFETY_MARGINS * margin_m);
        let key = cache_key(model, safety_m);
        let cached =
            CACHE.lock().unwrap_or_else(|e| e.into_inner()).iter().find(|(k, _)| *k == key).map(|e| e.1.clone());
        let mut pairs = match cached {
            Some(pairs) => pairs,
            None => {
                let pairs = SelfPairs::sampled(model, safety_m);
                let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
                if cache.len() >= CACHE_ENTRIES {
                    cache.remove(0);
                }
                cache.push((key, pairs.clone()));
                pairs
            }
        };
        pairs.exclude(model, model.disabled_collisions());
        pairs
    }

    /// The pair list of `model` with the "Never" safety distance `safety_m` (m), sampled now
    /// (not from the cache of [`SelfPairs::for_model`]).
    pub fn sampled(model: &ArmModel, safety_m: f64) -> SelfPairs {
        let mut out = SelfPairs::none();
        out.safety_m = safety_m;
        let mut candidates = candidates(model, &mut out.excluded);
        let limits = model.chain().limits();
        let mut rng = SplitMix(SAMPLE_SEED);
        for n in 0..=SAMPLE_COUNT {
            let q = if n == 0 {
                JointVector::zeros()
            } else {
                JointVector::from_fn(|i, _| {
                    limits[i].lower_rad + rng.unit() * (limits[i].upper_rad - limits[i].lower_rad)
                })
            };
            let state = model.state(&q);
            for c in &mut candidates {
                let d = c
                    .capsules
                    .iter()
                    .map(|&(a, b)| capsule_distance_m(model, &state, a as usize, b as usize))
                    .fold(f64::INFINITY, f64::min);
                c.closest_m = c.closest_m.min(d);
                c.farthest_m = c.farthest_m.max(d);
            }
        }
        let mut checked = Vec::new();
        for c in candidates {
            let (link_a, link_b) = (c.links.0.to_string(), c.links.1.to_string());
            if c.farthest_m <= 0.0 {
                out.excluded.push(ExcludedPair { link_a, link_b, why: Exclusion::Always { farthest_m: c.farthest_m } });
            } else if c.closest_m >= safety_m {
                out.excluded.push(ExcludedPair { link_a, link_b, why: Exclusion::Never { closest_m: c.closest_m } });
            } else {
                checked.extend(c.capsules);
            }
        }
        out.count = checked.len();
        out.pairs[..checked.len()].copy_from_slice(&checked);
        out
    }

    /// The checked capsule pairs (indices into the model's capsules).
    pub fn pairs(&self) -> &[(u8, u8)] {
        &self.pairs[..self.count]
    }

    /// The excluded link pairs and why, in the order found (adjacent and sampled first, then
    /// an SRDF's).
    pub fn excluded(&self) -> &[ExcludedPair] {
        &self.excluded
    }

    /// The safety distance (m) of the "Never" rule.
    pub fn safety_m(&self) -> f64 {
        self.safety_m
    }

    /// Whether links `a` and `b` of `model` are checked against each other.
    pub fn is_checked(&self, model: &ArmModel, a: &str, b: &str) -> bool {
        self.pairs().iter().any(|&(i, j)| {
            let (x, y) = (model.link_name(i as usize), model.link_name(j as usize));
            (x.as_str() == a && y.as_str() == b) || (x.as_str() == b && y.as_str() == a)
        })
    }

    /// Stops checking each pair of links of `disabled` (an SRDF's `disable_collisions`: link
    /// names and reason), recording it as excluded. Names the model does not have are recorded
    /// too (the SRDF may describe links this model bounds by skeleton capsules).
    pub fn exclude(&mut self, model: &ArmModel, disabled: &[super::srdf::DisabledPair]) {
        for d in disabled {
            let keep: Vec<(u8, u8)> = self
                .pairs()
                .iter()
                .copied()
                .filter(|&(i, j)| {
                    let (x, y) = (model.link_name(i as usize), model.link_name(j as usize));
                    let (x, y) = (x.as_str(), y.as_str());
                    !((x == d.link1 && y == d.link2) || (x == d.link2 && y == d.link1))
                })
                .collect();
            self.count = keep.len();
            self.pairs[..keep.len()].copy_from_slice(&keep);
            self.excluded.push(ExcludedPair {
                link_a: d.link1.clone(),
                link_b: d.link2.clone(),
                why: Exclusion::Srdf { reason: d.reason.clone() },
            });
        }
    }

    /// Each checked pair's distance (m) at `state` and the smallest. No heap allocation.
    #[inline]
    pub fn distances(&self, model: &ArmModel, state: &ArmState) -> ([f64; MAX_SELF_PAIRS], SelfClearance) {
        let mut per = [f64::INFINITY; MAX_SELF_PAIRS];
        let mut worst = SelfClearance::NONE;
        for (p, &(a, b)) in self.pairs().iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            let d = capsule_distance_m(model, state, a, b);
            per[p] = d;
            if d < worst.clearance_m {
                worst = SelfClearance {
                    clearance_m: d,
                    link: b,
                    link_name: model.link_name(b),
                    other: a,
                    other_name: model.link_name(a),
                };
            }
        }
        (per, worst)
    }

    /// The smallest self-distance at `state` (the pair and the distance only). No heap allocation.
    #[inline]
    pub fn nearest(&self, model: &ArmModel, state: &ArmState) -> SelfClearance {
        self.distances(model, state).1
    }

    /// The smallest self-distance at `q_rad`. No heap allocation.
    pub fn clearance(&self, model: &ArmModel, q_rad: &JointVector) -> SelfClearance {
        if self.count == 0 {
            return SelfClearance::NONE;
        }
        self.nearest(model, &model.state(q_rad))
    }

    /// Certifies the joint motion `q_a -> q_b` (linear in the joints): every checked pair stays
    /// at least `floor_m` apart over the whole motion (module doc). `Ok` a certified lower
    /// bound (m), `Err` where it comes closer (or cannot be certified). No heap allocation.
    pub fn certify(
        &self,
        model: &ArmModel,
        q_a: &JointVector,
        q_b: &JointVector,
        floor_m: f64,
    ) -> Result<f64, SelfCollision> {
        if self.count == 0 {
            return Ok(f64::INFINITY);
        }
        bisection::certify(&Checked(self), model, q_a, q_b, floor_m)
    }
}

/// A configuration with its pair distances, a node of the bisection.
struct Node {
    state: ArmState,
    per_pair_m: [f64; MAX_SELF_PAIRS],
    worst: SelfClearance,
}

/// The checked pairs' distances, as the bisection takes them.
struct Checked<'a>(&'a SelfPairs);

impl Distances for Checked<'_> {
    type Node = Node;
    type Failure = SelfCollision;

    fn node(&self, model: &ArmModel, q_rad: &JointVector) -> Node {
        let state = model.state(q_rad);
        let (per_pair_m, worst) = self.0.distances(model, &state);
        Node { state, per_pair_m, worst }
    }

    fn state(node: &Node) -> &ArmState {
        &node.state
    }

    fn worst_m(node: &Node) -> f64 {
        node.worst.clearance_m
    }

    /// A pair's distance changes by at most the sum of its two capsules' motions.
    fn lower_bound_m(&self, a: &Node, b: &Node, bound_a: &MotionBounds, bound_b: &MotionBounds) -> f64 {
        self.0
            .pairs()
            .iter()
            .enumerate()
            .map(|(p, &(i, j))| {
                let (i, j) = (i as usize, j as usize);
                lower_bound(a.per_pair_m[p], b.per_pair_m[p], bound_a[i] + bound_a[j], bound_b[i] + bound_b[j])
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn failure(&self, node: &Node, s: f64, floor_m: f64, unresolved: bool) -> SelfCollision {
        SelfCollision { s, q_rad: node.state.q_rad, nearest: node.worst, margin_m: floor_m, unresolved }
    }
}

/// Surface distance (m) of capsules `a` and `b` at `state` (< 0: overlapping).
#[inline]
fn capsule_distance_m(model: &ArmModel, state: &ArmState, a: usize, b: usize) -> f64 {
    let (p1, q1) = state.capsule(a);
    let (p2, q2) = state.capsule(b);
    let radii = model.radii_m();
    segment_distance_m(&p1, &q1, &p2, &q2) - radii[a] - radii[b]
}

/// The link pairs not adjacent, with their capsule pairs; the adjacent ones recorded excluded.
fn candidates(model: &ArmModel, excluded: &mut Vec<ExcludedPair>) -> Vec<Candidate> {
    let n = model.capsule_count();
    let mut links: Vec<(LinkName, usize, usize)> = Vec::new();
    for k in 0..n {
        let (lo, hi) = body_frames(model, k);
        match links.iter_mut().find(|l| l.0 == model.link_name(k)) {
            Some(l) => (l.1, l.2) = (l.1.min(lo), l.2.max(hi)),
            None => links.push((model.link_name(k), lo, hi)),
        }
    }
    let mut out = Vec::new();
    for (i, a) in links.iter().enumerate() {
        for b in &links[i + 1..] {
            if a.1.max(b.1) <= a.2.min(b.2) + 1 {
                excluded.push(ExcludedPair {
                    link_a: a.0.to_string(),
                    link_b: b.0.to_string(),
                    why: Exclusion::Adjacent,
                });
                continue;
            }
            let mut capsules = Vec::new();
            for x in (0..n).filter(|&x| model.link_name(x) == a.0) {
                for y in (0..n).filter(|&y| model.link_name(y) == b.0) {
                    capsules.push((x.min(y) as u8, x.max(y) as u8));
                }
            }
            out.push(Candidate {
                links: (a.0, b.0),
                capsules,
                closest_m: f64::INFINITY,
                farthest_m: f64::NEG_INFINITY,
            });
        }
    }
    out
}

/// The cache key of a model's pair list: every capsule, the joint limits, the safety distance.
fn cache_key(model: &ArmModel, safety_m: f64) -> Vec<u64> {
    let mut key = vec![safety_m.to_bits(), model.capsule_count() as u64];
    for k in 0..model.capsule_count() {
        let c = model.capsule_spec(k);
        key.extend(c.link.as_str().bytes().map(u64::from));
        key.push(u64::MAX);
        for end in [c.a, c.b] {
            key.push(end.frame as u64);
            key.extend(end.local_m.iter().map(|v| v.to_bits()));
        }
        key.push(c.radius_m.to_bits());
    }
    for l in model.chain().limits().iter() {
        key.extend([l.lower_rad.to_bits(), l.upper_rad.to_bits()]);
    }
    let frames = model.chain().joint_frames(&JointVector::zeros());
    for f in frames.iter() {
        key.extend(f.translation.vector.iter().chain(f.rotation.matrix().iter()).map(|v| v.to_bits()));
    }
    key
}
