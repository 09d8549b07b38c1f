//! The scene file's `shapes`: boxes, cylinders, planes (and spheres) other than the paper's
//! `obstacles`, each an entry with an `id` and a `kind`:
//!
//! ```yaml
//! shapes:
//!   - {id: table, kind: plane, height: -0.16}                 # normal [0, 0, 1] by default
//!   - {id: wall, kind: plane, point: [0, -0.3, 0], normal: [0, 1, 0]}
//!   - {id: left_box, kind: box, center: [0.2, 0.15, -0.1], rpy: [0, 0, 0.3], half_extents: [0.03, 0.03, 0.06]}
//!   - {id: post, kind: cylinder, center: [0.1, -0.25, -0.1], rpy: [0, 0, 0], radius: 0.02, half_length: 0.06}
//!   - {id: ball, kind: sphere, center: [0.3, 0, 0.1], radius: 0.02}
//! ```
//!
//! `rpy` (rad, fixed-axis roll, pitch, yaw; default [0, 0, 0]) turns the box's axes and the
//! cylinder's axis (its local z). A plane's solid side is opposite its normal (a table with the
//! normal up: everything below `height` is solid); `under_base: true` marks the plane the arm's
//! base stands on (the capsules only joint 1 moves, the base column and the turret on it, are not
//! checked against it; every link joint 2 or later moves is). Every error names the file, the entry
//! (`shapes[i]`) and the field, and the entry's kind and id: a size that is not > 0, a zero
//! normal, a field missing or not of the kind, an id used twice.

use nalgebra::{Rotation3, Vector3};
use serde::Deserialize;

use super::scene_check::{Checker, SceneError};
use super::shape::{Cuboid, Cylinder, Obstacle, Plane, Shape, ShapeId, MAX_ID_BYTES};
use super::sphere::Sphere;

/// One `shapes` entry as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawShape {
    id: String,
    kind: String,
    center: Option<[f64; 3]>,
    rpy: Option<[f64; 3]>,
    half_extents: Option<[f64; 3]>,
    radius: Option<f64>,
    half_length: Option<f64>,
    point: Option<[f64; 3]>,
    height: Option<f64>,
    normal: Option<[f64; 3]>,
    under_base: Option<bool>,
}

/// The fields each kind takes.
fn fields_of(kind: &str) -> Option<&'static [&'static str]> {
    Some(match kind {
        "sphere" => &["center", "radius"],
        "box" => &["center", "rpy", "half_extents"],
        "cylinder" => &["center", "rpy", "radius", "half_length"],
        "plane" => &["point", "height", "normal", "under_base"],
        _ => return None,
    })
}

impl RawShape {
    /// The fields given, by name.
    fn given(&self) -> [(&'static str, bool); 9] {
        [
            ("center", self.center.is_some()),
            ("rpy", self.rpy.is_some()),
            ("half_extents", self.half_extents.is_some()),
            ("radius", self.radius.is_some()),
            ("half_length", self.half_length.is_some()),
            ("point", self.point.is_some()),
            ("height", self.height.is_some()),
            ("normal", self.normal.is_some()),
            ("under_base", self.under_base.is_some()),
        ]
    }
}

impl Checker<'_> {
    /// Every `shapes` entry checked and built; ids unique.
    pub(super) fn shapes(&self, raw: &[RawShape]) -> Result<Vec<Obstacle>, SceneError> {
        let mut out: Vec<Obstacle> = Vec::with_capacity(raw.len());
        for (i, r) in raw.iter().enumerate() {
            let o = self.shape(i, r).map_err(|e| named(e, r))?;
            if let Some(j) = out.iter().position(|p| p.id == o.id) {
                return Err(named(self.err(format!("shapes[{i}].id"), format!("is used by shapes[{j}] already")), r));
            }
            out.push(o);
        }
        Ok(out)
    }

    fn shape(&self, i: usize, r: &RawShape) -> Result<Obstacle, SceneError> {
        let key = |field: &str| format!("shapes[{i}].{field}");
        let id = r.id.trim();
        if id.is_empty() {
            return Err(self.err(key("id"), "must name the shape"));
        }
        let id = ShapeId::new(id).ok_or_else(|| self.err(key("id"), format!("is longer than {MAX_ID_BYTES} bytes")))?;
        let fields = fields_of(&r.kind).ok_or_else(|| {
            self.err(key("kind"), format!("`{}` is not a shape: sphere, box, cylinder or plane", r.kind))
        })?;
        if let Some((field, _)) = r.given().into_iter().find(|(f, given)| *given && !fields.contains(f)) {
            return Err(self.err(key(field), format!("is not a field of a {}", r.kind)));
        }
        let need = |v: Option<[f64; 3]>, field: &str| {
            v.ok_or_else(|| self.err(key(field), format!("is missing: a {} needs it", r.kind)))
        };
        let need1 = |v: Option<f64>, field: &str| {
            v.ok_or_else(|| self.err(key(field), format!("is missing: a {} needs it", r.kind)))
        };
        let shape = match r.kind.as_str() {
            "sphere" => Shape::Sphere(Sphere {
                center_m: self.vector(&key("center"), need(r.center, "center")?)?,
                radius_m: self.size(&key("radius"), need1(r.radius, "radius")?)?,
            }),
            "box" => {
                let h = need(r.half_extents, "half_extents")?;
                let half_extents_m = Vector3::from_fn(|k, _| h[k]);
                for k in 0..3 {
                    self.size(&key(&format!("half_extents[{k}]")), h[k])?;
                }
                Shape::Box(Cuboid {
                    center_m: self.vector(&key("center"), need(r.center, "center")?)?,
                    rotation: self.rpy(&key("rpy"), r.rpy)?,
                    half_extents_m,
                })
            }
            "cylinder" => Shape::Cylinder(Cylinder {
                center_m: self.vector(&key("center"), need(r.center, "center")?)?,
                rotation: self.rpy(&key("rpy"), r.rpy)?,
                radius_m: self.size(&key("radius"), need1(r.radius, "radius")?)?,
                half_length_m: self.size(&key("half_length"), need1(r.half_length, "half_length")?)?,
            }),
            _ => Shape::Plane(self.plane(i, r)?),
        };
        let o = Obstacle::new(shape, id);
        Ok(if r.under_base == Some(true) { o.under_base() } else { o })
    }

    /// A size: > 0 and within the workspace.
    fn size(&self, key: &str, v: f64) -> Result<f64, SceneError> {
        self.positive(key, v)?;
        self.coordinate(key, v)
    }

    fn rpy(&self, key: &str, rpy: Option<[f64; 3]>) -> Result<Rotation3<f64>, SceneError> {
        let rpy = rpy.unwrap_or([0.0; 3]);
        for (k, a) in rpy.iter().enumerate() {
            self.finite(&format!("{key}[{k}]"), *a)?;
        }
        Ok(Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]))
    }

    /// `point` or `height` (not both), and `normal` (default up, not zero; made unit).
    fn plane(&self, i: usize, r: &RawShape) -> Result<Plane, SceneError> {
        let key = |field: &str| format!("shapes[{i}].{field}");
        let point_m = match (r.point, r.height) {
            (Some(p), None) => self.vector(&key("point"), p)?,
            (None, Some(h)) => Vector3::new(0.0, 0.0, self.coordinate(&key("height"), h)?),
            (Some(_), Some(_)) => return Err(self.err(key("height"), "and `point` both given: give one")),
            (None, None) => return Err(self.err(key("point"), "is missing: a plane needs `point` or `height`")),
        };
        let n = self.vector(&key("normal"), r.normal.unwrap_or([0.0, 0.0, 1.0]))?;
        let norm = n.norm();
        if norm < 1e-9 {
            return Err(
                self.err(key("normal"), format!("[{}, {}, {}] is zero: a plane needs a direction", n.x, n.y, n.z))
            );
        }
        Ok(Plane { point_m, normal: n / norm })
    }

    /// Start and goal outside every shape by the end-effector thickness `r_thick`.
    pub(super) fn ends_outside_shapes(
        &self,
        shapes: &[Obstacle],
        start_m: &Vector3<f64>,
        goal_m: &Vector3<f64>,
        r_thick: f64,
    ) -> Result<(), SceneError> {
        for (i, o) in shapes.iter().enumerate() {
            for (key, p) in [("start", start_m), ("goal", goal_m)] {
                let d = o.signed_distance(p) - r_thick;
                if d <= 0.0 {
                    return Err(self.err(
                        key,
                        format!(
                            "is inside shapes[{i}], {} (surface distance {:.4} m with r_thick {r_thick} m)",
                            o.name(),
                            d
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The error of entry `r` with its kind and id appended.
fn named(e: SceneError, r: &RawShape) -> SceneError {
    match e {
        SceneError::Invalid { file, key, message } => {
            SceneError::Invalid { file, key, message: format!("{message} ({} `{}`)", r.kind, r.id.trim()) }
        }
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use crate::arm::scene::Scene;
    use crate::arm::shape::ShapeKind;

    const BASE: &str = "start: [0.2, 0.1, 0.0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: []\nshapes:\n";

    fn parse(entries: &str) -> Result<Scene, String> {
        Scene::parse(&format!("{BASE}{entries}"), "s.yaml").map_err(|e| e.to_string())
    }

    #[test]
    fn boxes_cylinders_and_planes_are_read() {
        let s = parse(
            "  - {id: table, kind: plane, height: -0.16}\n  - {id: b, kind: box, center: [0.3, 0, 0], rpy: [0, 0, 0.5], half_extents: [0.01, 0.02, 0.03]}\n  - {id: c, kind: cylinder, center: [0, 0.3, 0], radius: 0.02, half_length: 0.05}\n  - {id: w, kind: plane, point: [0, -0.5, 0], normal: [0, 2, 0]}\n",
        )
        .unwrap();
        let kinds: Vec<_> = s.shapes.iter().map(|o| o.kind()).collect();
        assert_eq!(kinds, [ShapeKind::Plane, ShapeKind::Box, ShapeKind::Cylinder, ShapeKind::Plane]);
        assert_eq!(s.shapes[0].id.as_str(), "table");
        // The normal is made unit; a point 0.1 m above the wall's plane is 0.1 m from it.
        let d = s.shapes[3].signed_distance(&nalgebra::Vector3::new(0.0, -0.4, 0.0));
        assert!((d - 0.1).abs() < 1e-12, "{d}");
        // Without `shapes` there are none.
        assert!(Scene::parse("start: [0.2, 0.1, 0.0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: []\n", "s.yaml")
            .unwrap()
            .shapes
            .is_empty());
    }

    #[test]
    fn bad_entries_name_the_file_entry_field_kind_and_id() {
        let e = parse("  - {id: b, kind: box, center: [0.3, 0, 0], half_extents: [0.01, -0.02, 0.03]}\n").unwrap_err();
        assert_eq!(e, "s.yaml: key `shapes[0].half_extents[1]`: -0.02 must be > 0 (box `b`)");
        let e = parse("  - {id: t, kind: plane, height: -0.2, normal: [0, 0, 0]}\n").unwrap_err();
        assert_eq!(e, "s.yaml: key `shapes[0].normal`: [0, 0, 0] is zero: a plane needs a direction (plane `t`)");
        let e = parse("  - {id: c, kind: cylinder, center: [0, 0.3, 0], radius: 0.02}\n").unwrap_err();
        assert!(e.contains("`shapes[0].half_length`: is missing: a cylinder needs it (cylinder `c`)"), "{e}");
        let e = parse(
            "  - {id: c, kind: cylinder, center: [0, 0.3, 0], radius: 0.02, half_length: 0.1, normal: [0, 0, 1]}\n",
        )
        .unwrap_err();
        assert!(e.contains("`shapes[0].normal`: is not a field of a cylinder"), "{e}");
        let e = parse("  - {id: x, kind: cone, center: [0, 0.3, 0]}\n").unwrap_err();
        assert!(e.contains("`shapes[0].kind`: `cone` is not a shape"), "{e}");
        let e = parse("  - {id: t, kind: plane, height: -0.2}\n  - {id: t, kind: plane, height: -0.3}\n").unwrap_err();
        assert!(e.contains("`shapes[1].id`: is used by shapes[0] already"), "{e}");
        let e =
            parse("  - {id: b, kind: box, center: [0.3, 0, .nan], half_extents: [0.01, 0.02, 0.03]}\n").unwrap_err();
        assert!(e.contains("`shapes[0].center[2]`: NaN is not a finite number"), "{e}");
        let e = parse("  - {id: b, kind: box, center: [0.3, 0, 0], half_extents: [0.01, 0.02, 0.03], size: 1}\n")
            .unwrap_err();
        assert!(e.contains("shapes[0]") && e.contains("unknown field `size`"), "{e}");
        // The start below the table.
        let e = parse("  - {id: t, kind: plane, height: 0.05}\n").unwrap_err();
        assert!(e.starts_with("s.yaml: key `start`: is inside shapes[0], plane `t`"), "{e}");
    }
}
