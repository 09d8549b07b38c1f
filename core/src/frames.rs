//! The cell's frames as tf holds them: a tree of rigid transforms, each child frame under one
//! parent, static (`/tf_static`: for good) or dynamic (`/tf`: the newest, with its stamp), and
//! the pose of any frame in another one through their common ancestor ([`FrameTree::lookup`]:
//! tf2's `lookupTransform(target, source, time)` on a tree kept without history, so without
//! interpolation). A camera's obstacles come in the camera's frame, the tree places them in
//! the planning frame.

use std::collections::HashMap;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use thiserror::Error;

/// How far (s) the stamp of a `/tf` transform on the chain may be from the time asked (the
/// marker's stamp), either side: an obstacle placed by an older transform would be placed where
/// the camera was, not where it is. Static transforms have no age.
pub const MAX_TRANSFORM_AGE_S: f64 = 0.5;

/// The longest chain of parents followed (a loop in the transforms ends there).
pub const MAX_CHAIN: usize = 64;

/// A unit quaternion's norm may be this far from 1 (tf2 warns beyond about 1e-2; we refuse).
const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// Why a frame cannot be placed in another one, or a transform is refused.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum FrameError {
    /// No chain of transforms joins the two frames.
    #[error("no transform from `{frame}` to `{target}` is known (/tf, /tf_static: `{frame}` is under `{frame_root}`, `{target}` under `{target_root}`)")]
    Unconnected { frame: String, target: String, frame_root: String, target_root: String },
    /// A dynamic transform on the chain is too far from the time asked.
    #[error("the transform of `{child}` in `{parent}` (/tf) is {age_s:.3} s from the marker's stamp: more than {MAX_TRANSFORM_AGE_S} s")]
    Stale { child: String, parent: String, age_s: f64 },
    /// The parents above `frame` loop (or the chain is absurdly long).
    #[error("the frames above `{frame}` loop or chain more than {MAX_CHAIN} deep")]
    Loop { frame: String },
    /// A transform message that cannot be a rigid transform.
    #[error("transform of `{child}` in `{parent}`: {field} {problem}")]
    Refused { child: String, parent: String, field: &'static str, problem: String },
}

#[derive(Clone, Debug)]
struct Link {
    parent: String,
    /// The child frame's pose in the parent's.
    child_in_parent: Isometry3<f64>,
    stamp_s: f64,
    is_static: bool,
}

/// The transforms received so far, by child frame (a leading `/` of a name is ignored).
#[derive(Clone, Debug, Default)]
pub struct FrameTree {
    links: HashMap<String, Link>,
}

fn bare(frame: &str) -> &str {
    frame.strip_prefix('/').unwrap_or(frame)
}

impl FrameTree {
    /// True when no transform has been received.
    pub fn is_empty(&self) -> bool {
        self.links.is_empty()
    }

    /// Sets `child`'s pose in `parent` (a `geometry_msgs/TransformStamped`: translation (m),
    /// rotation (x, y, z, w), its stamp (s), from `/tf_static` or not). A dynamic transform
    /// never replaces a static one of the same child (tf2's rule: static wins until re-sent).
    pub fn set(
        &mut self,
        parent: &str,
        child: &str,
        translation_m: [f64; 3],
        rotation_xyzw: [f64; 4],
        stamp_s: f64,
        is_static: bool,
    ) -> Result<(), FrameError> {
        let (parent, child) = (bare(parent), bare(child));
        let refused = |field: &'static str, problem: String| FrameError::Refused {
            child: child.to_string(),
            parent: parent.to_string(),
            field,
            problem,
        };
        if parent.is_empty() || child.is_empty() {
            return Err(refused("frame_id", "is empty".into()));
        }
        if parent == child {
            return Err(refused("child_frame_id", format!("is `{child}`, its own parent")));
        }
        const TRANSLATION: [&str; 3] = ["translation.x", "translation.y", "translation.z"];
        if let Some(k) = (0..3).find(|&k| !translation_m[k].is_finite()) {
            return Err(refused(TRANSLATION[k], format!("is {}", translation_m[k])));
        }
        let [x, y, z, w] = rotation_xyzw;
        let q = Quaternion::new(w, x, y, z);
        let norm = q.norm();
        if !norm.is_finite() || (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(refused("rotation", format!("({x}, {y}, {z}, {w}) has norm {norm}: not a unit quaternion")));
        }
        if let Some(old) = self.links.get(child) {
            if old.is_static && !is_static {
                return Ok(());
            }
        }
        let child_in_parent = Isometry3::from_parts(
            Translation3::new(translation_m[0], translation_m[1], translation_m[2]),
            UnitQuaternion::from_quaternion(q),
        );
        self.links.insert(child.to_string(), Link { parent: parent.to_string(), child_in_parent, stamp_s, is_static });
        Ok(())
    }

    /// `frame`'s pose in its tree's root and the root's name, every dynamic transform on the
    /// way within [`MAX_TRANSFORM_AGE_S`] of `time_s` (`time_s` <= 0: the newest, unchecked).
    fn in_root(&self, frame: &str, time_s: f64) -> Result<(Isometry3<f64>, String), FrameError> {
        let mut pose = Isometry3::identity();
        let mut current = bare(frame).to_string();
        for _ in 0..MAX_CHAIN {
            let Some(link) = self.links.get(&current) else { return Ok((pose, current)) };
            if !link.is_static && time_s > 0.0 && (time_s - link.stamp_s).abs() > MAX_TRANSFORM_AGE_S {
                return Err(FrameError::Stale {
                    child: current,
                    parent: link.parent.clone(),
                    age_s: (time_s - link.stamp_s).abs(),
                });
            }
            pose = link.child_in_parent * pose;
            current.clone_from(&link.parent);
        }
        Err(FrameError::Loop { frame: bare(frame).to_string() })
    }

    /// `frame`'s pose in `target` at `time_s` (the stamp of what is in `frame`; <= 0: the newest
    /// transforms): a point `p` given in `frame` is `lookup(...) * p` in `target`.
    pub fn lookup(&self, target: &str, frame: &str, time_s: f64) -> Result<Isometry3<f64>, FrameError> {
        let (frame_in_root, frame_root) = self.in_root(frame, time_s)?;
        let (target_in_root, target_root) = self.in_root(target, time_s)?;
        if frame_root != target_root {
            return Err(FrameError::Unconnected {
                frame: bare(frame).to_string(),
                target: bare(target).to_string(),
                frame_root,
                target_root,
            });
        }
        Ok(target_in_root.inverse() * frame_in_root)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Vector3};

    const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

    /// A quarter turn about z as (x, y, z, w).
    fn quarter_turn_z() -> [f64; 4] {
        let h = std::f64::consts::FRAC_PI_4;
        [0.0, 0.0, h.sin(), h.cos()]
    }

    #[test]
    fn a_point_in_a_camera_frame_is_placed_in_base_through_the_chain() {
        let mut tree = FrameTree::default();
        // world <- base (base 0.1 m up in world), world <- camera_mount, camera_mount <- camera_link.
        tree.set("world", "base", [0.0, 0.0, 0.1], IDENTITY, 0.0, true).unwrap();
        tree.set("world", "camera_mount", [1.0, 0.0, 0.5], IDENTITY, 0.0, true).unwrap();
        tree.set("/camera_mount", "camera_link", [0.0, 0.0, 0.0], quarter_turn_z(), 10.0, false).unwrap();
        let pose = tree.lookup("base", "camera_link", 10.2).unwrap();
        // (0.2, 0, 0) in camera_link: turned to (0, 0.2, 0) in camera_mount, then (1, 0.2, 0.5)
        // in world, (1, 0.2, 0.4) in base.
        let p = pose * Point3::new(0.2, 0.0, 0.0);
        assert!((p.coords - Vector3::new(1.0, 0.2, 0.4)).norm() < 1e-12, "{p}");
        // And back.
        let back = tree.lookup("camera_link", "base", 10.2).unwrap() * p;
        assert!((back.coords - Vector3::new(0.2, 0.0, 0.0)).norm() < 1e-12, "{back}");
        assert_eq!(tree.lookup("base", "base", 0.0).unwrap(), Isometry3::identity());
    }

    #[test]
    fn an_unconnected_frame_a_stale_transform_and_a_loop_are_named() {
        let mut tree = FrameTree::default();
        tree.set("world", "base", [0.0; 3], IDENTITY, 0.0, true).unwrap();
        tree.set("odom", "camera_link", [0.0; 3], IDENTITY, 5.0, false).unwrap();
        assert_eq!(
            tree.lookup("base", "camera_link", 5.0).unwrap_err().to_string(),
            "no transform from `camera_link` to `base` is known (/tf, /tf_static: `camera_link` is under `odom`, `base` under `world`)"
        );
        tree.set("world", "odom", [0.0; 3], IDENTITY, 0.0, true).unwrap();
        assert!(tree.lookup("base", "camera_link", 5.4).is_ok());
        assert!(tree.lookup("base", "camera_link", 0.0).is_ok(), "no stamp: the newest");
        assert_eq!(
            tree.lookup("base", "camera_link", 5.6).unwrap_err().to_string(),
            "the transform of `camera_link` in `odom` (/tf) is 0.600 s from the marker's stamp: more than 0.5 s"
        );
        tree.set("camera_link", "odom", [0.0; 3], IDENTITY, 5.0, true).unwrap();
        assert!(matches!(tree.lookup("base", "camera_link", 0.0), Err(FrameError::Loop { .. })));
    }

    #[test]
    fn a_transform_that_is_not_rigid_is_refused_naming_the_field_and_static_wins() {
        let mut tree = FrameTree::default();
        let e = tree.set("base", "cam", [f64::NAN, 0.0, 0.0], IDENTITY, 0.0, false).unwrap_err();
        assert_eq!(e.to_string(), "transform of `cam` in `base`: translation.x is NaN");
        let e = tree.set("base", "cam", [0.0; 3], [0.0, 0.0, 0.0, 2.0], 0.0, false).unwrap_err();
        assert_eq!(
            e.to_string(),
            "transform of `cam` in `base`: rotation (0, 0, 0, 2) has norm 2: not a unit quaternion"
        );
        assert!(tree.set("base", "base", [0.0; 3], IDENTITY, 0.0, false).is_err());
        assert!(tree.set("", "cam", [0.0; 3], IDENTITY, 0.0, false).is_err());
        assert!(tree.is_empty());
        tree.set("base", "cam", [1.0, 0.0, 0.0], IDENTITY, 0.0, true).unwrap();
        tree.set("base", "cam", [2.0, 0.0, 0.0], IDENTITY, 1.0, false).unwrap();
        let p = tree.lookup("base", "cam", 100.0).unwrap() * Point3::origin();
        assert_eq!(p.x, 1.0, "the static transform stays");
    }
}
