use super::*;
use crate::arm::model::ArmModel;
use nalgebra::{Translation3, UnitQuaternion};

/// A cloud's bytes: x, y, z (FLOAT32, or FLOAT64) then 4 bytes of padding (an `rgb`), one row.
struct Built {
    fields: Vec<CloudField<'static>>,
    data: Vec<u8>,
    point_step: u32,
    width: u32,
}

fn build(points: &[[f64; 3]], float64: bool, big_endian: bool) -> Built {
    let size = if float64 { 8 } else { 4 };
    let datatype = if float64 { POINT_FIELD_FLOAT64 } else { POINT_FIELD_FLOAT32 };
    let fields = ["x", "y", "z", "rgb"]
        .iter()
        .enumerate()
        .map(|(k, &name)| CloudField {
            name,
            offset: (k * size) as u32,
            datatype: if name == "rgb" { POINT_FIELD_FLOAT32 } else { datatype },
            count: 1,
        })
        .collect();
    let point_step = (3 * size + 4) as u32;
    let mut data = Vec::with_capacity(points.len() * point_step as usize);
    for p in points {
        for &v in p {
            match (float64, big_endian) {
                (true, true) => data.extend_from_slice(&v.to_be_bytes()),
                (true, false) => data.extend_from_slice(&v.to_le_bytes()),
                (false, true) => data.extend_from_slice(&(v as f32).to_be_bytes()),
                (false, false) => data.extend_from_slice(&(v as f32).to_le_bytes()),
            }
        }
        data.extend_from_slice(&[0x7f; 4]);
    }
    Built { fields, data, point_step, width: points.len() as u32 }
}

impl Built {
    fn input(&self, frame_id: &'static str) -> CloudInput<'_> {
        CloudInput {
            frame_id,
            stamp_s: 0.0,
            height: 1,
            width: self.width,
            point_step: self.point_step,
            row_step: self.width * self.point_step,
            is_bigendian: false,
            is_dense: true,
            fields: &self.fields,
            data: &self.data,
        }
    }
}

fn arm() -> ArmModel {
    ArmModel::with_default_radii("base").unwrap()
}

/// A joint vector away from zero (the arm turned, bent and its wrist tilted).
fn q() -> JointVector {
    JointVector::new(0.4, 0.3, -0.2, 0.1, -0.6, 0.2)
}

/// Points on the faces of the box of corners `lo`, `hi`, `step` apart.
fn box_surface(lo: [f64; 3], hi: [f64; 3], step: f64) -> Vec<[f64; 3]> {
    let n = |a: f64, b: f64| ((b - a) / step).round() as usize;
    let mut out = Vec::new();
    let (nx, ny, nz) = (n(lo[0], hi[0]), n(lo[1], hi[1]), n(lo[2], hi[2]));
    for i in 0..=nx {
        for j in 0..=ny {
            for k in 0..=nz {
                let on_face = i == 0 || i == nx || j == 0 || j == ny || k == 0 || k == nz;
                if on_face {
                    let at = |a: usize, i: usize, n: usize| lo[a] + (hi[a] - lo[a]) * i as f64 / n.max(1) as f64;
                    out.push([at(0, i, nx), at(1, j, ny), at(2, k, nz)]);
                }
            }
        }
    }
    out
}

fn reducer(config: CloudConfig) -> CloudReducer {
    CloudReducer::new(config).unwrap()
}

/// Every point (in the planning frame) inside one of the spheres.
fn assert_bounded(points: &[Vector3<f64>], spheres: &[LiveSphere]) {
    for p in points {
        assert!(
            spheres.iter().any(|s| (p - s.sphere.center_m).norm() <= s.sphere.radius_m),
            "{p:?} is in none of the {} spheres",
            spheres.len()
        );
    }
}

fn hold_of(r: &CloudReduction) -> &str {
    assert!(r.update.spheres.is_empty(), "a hold has no spheres");
    r.update.hold.as_deref().expect("holds")
}

#[test]
fn a_box_seen_by_a_turned_and_offset_camera_lands_where_it_is_in_base() {
    // camera_link 0.4 m ahead of base, 0.5 m up, looking down and back: turned about y and z.
    let camera =
        Isometry3::from_parts(Translation3::new(0.4, 0.1, 0.5), UnitQuaternion::from_euler_angles(0.3, 2.2, -1.1));
    let (t, r) = (camera.translation.vector, camera.rotation);
    let mut frames = FrameTree::default();
    frames.set("base", "camera_link", [t.x, t.y, t.z], [r.i, r.j, r.k, r.w], 0.0, true).unwrap();
    let in_base = box_surface([0.0, -0.32, -0.06], [0.05, -0.27, -0.01], 0.005);
    let in_camera: Vec<[f64; 3]> =
        in_base.iter().map(|p| (camera.inverse() * Point3::from(*p)).coords.into()).collect();
    for (float64, big_endian) in [(false, false), (true, false), (false, true), (true, true)] {
        let built = build(&in_camera, float64, big_endian);
        let input = CloudInput { is_bigendian: big_endian, ..built.input("/camera_link") };
        let r = reducer(CloudConfig::default()).reduce_in("base", &frames, &input, &arm(), &q());
        assert_eq!(r.update.hold, None);
        assert_eq!((r.points, r.no_return, r.out_of_range, r.self_points), (in_base.len(), 0, 0, 0));
        assert_eq!(r.voxel_m, 0.02);
        assert!(!r.update.spheres.is_empty() && r.update.spheres.len() <= 128);
        let tolerance = if float64 { 1e-9 } else { 1e-6 };
        let base: Vec<Vector3<f64>> = in_base.iter().map(|p| Vector3::from(*p)).collect();
        // Bounded (f32 rounding aside: the points are moved by at most the tolerance).
        for p in &base {
            assert!(r.update.spheres.iter().any(|s| (p - s.sphere.center_m).norm() <= s.sphere.radius_m + tolerance));
        }
        // Every voxel centre within a voxel of the box, ids in order, in namespace `cloud`.
        for (k, s) in r.update.spheres.iter().enumerate() {
            assert_eq!((&*s.ns, s.id), (CLOUD_NS, k as i32));
            let c = s.sphere.center_m;
            let (lo, hi) = ([0.0, -0.32, -0.06], [0.05, -0.27, -0.01]);
            assert!((0..3).all(|a| c[a] >= lo[a] - 0.01 - 1e-6 && c[a] <= hi[a] + 0.01 + 1e-6), "{c:?}");
            assert!((s.sphere.radius_m - 0.01 * 3f64.sqrt()).abs() < 1e-8);
            s.sphere.check().unwrap();
        }
    }
}

/// Points on the surface of every capsule of the arm at `q` (its side and its end caps).
fn arm_surface(model: &ArmModel, q: &JointVector) -> Vec<[f64; 3]> {
    let state = model.state(q);
    let mut out = Vec::new();
    for (k, &r) in model.radii_m().iter().enumerate() {
        let (a, b) = state.capsule(k);
        let axis = if (b - a).norm() > 1e-9 { (b - a).normalize() } else { Vector3::z() };
        let u = axis.cross(&Vector3::x()).try_normalize(1e-6).unwrap_or_else(|| axis.cross(&Vector3::y()).normalize());
        let v = axis.cross(&u);
        for i in 0..=20 {
            let c = a + (b - a) * (i as f64 / 20.0);
            for j in 0..24 {
                let th = j as f64 * std::f64::consts::TAU / 24.0;
                out.push((c + r * (th.cos() * u + th.sin() * v)).into());
            }
        }
        for end in [a, b] {
            for i in 0..12 {
                for j in 0..24 {
                    let (phi, th) = (i as f64 * std::f64::consts::PI / 11.0, j as f64 * std::f64::consts::TAU / 24.0);
                    let d = phi.cos() * axis + phi.sin() * (th.cos() * u + th.sin() * v);
                    out.push((end + r * d).into());
                }
            }
        }
    }
    out
}

#[test]
fn the_arms_own_points_are_all_removed() {
    let model = arm();
    for q in [q(), JointVector::zeros(), JointVector::new(-1.0, 0.6, 0.4, -0.5, 1.2, 0.0)] {
        let points = arm_surface(&model, &q);
        let built = build(&points, true, false);
        let r = reducer(CloudConfig::default()).reduce(&built.input("base"), &Isometry3::identity(), &model, &q);
        assert_eq!(r.update.hold, None);
        assert_eq!(r.self_points, points.len(), "q {q:?}");
        assert!(r.update.spheres.is_empty());
        // The same points seen with the arm elsewhere are obstacles.
        let away = JointVector::new(q[0] + 2.5, 0.0, 0.0, 0.0, 0.0, 0.0);
        let r = reducer(CloudConfig::default()).reduce(&built.input("base"), &Isometry3::identity(), &model, &away);
        assert!(r.self_points < points.len() && !r.update.spheres.is_empty());
    }
}

/// A deterministic scatter of `n` points in the cube of centre `c` and half side `h`.
fn scatter(n: usize, c: [f64; 3], h: f64) -> Vec<[f64; 3]> {
    let mut s = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..n).map(|_| [c[0] + h * next(), c[1] + h * next(), c[2] + h * next()]).collect()
}

#[test]
fn the_volumes_bound_every_kept_point_and_coarsening_keeps_the_limit() {
    let model = arm();
    // Behind the arm (it points along +x at q = 0) and a floor patch below it.
    let mut points = scatter(20_000, [-0.3, 0.2, 0.0], 0.15);
    points.extend(box_surface([-0.3, -0.4, -0.3], [0.3, 0.4, -0.3], 0.01));
    let kept_of = |r: &CloudReduction| r.points - r.self_points - r.sparse_points - r.no_return - r.out_of_range;
    let built = build(&points, false, false);
    let base: Vec<Vector3<f64>> = points.iter().map(|p| Vector3::from(*p).cast::<f32>().cast::<f64>()).collect();
    let q0 = JointVector::zeros();
    let config = CloudConfig { min_points_per_voxel: 1, max_volumes: 1024, ..CloudConfig::default() };
    let r = reducer(config).reduce(&built.input("base"), &Isometry3::identity(), &model, &q0);
    assert_eq!(r.update.hold, None);
    assert_eq!(kept_of(&r), points.len());
    let fine = r.update.spheres.len();
    assert!(r.voxel_m > 0.02, "{} voxels of 2 cm are more than 1024: coarsened", fine);
    assert_bounded(&base, &r.update.spheres);
    for max_volumes in [8, 64, 128, 300] {
        let config = CloudConfig { min_points_per_voxel: 1, max_volumes, ..CloudConfig::default() };
        let r = reducer(config).reduce(&built.input("base"), &Isometry3::identity(), &model, &q0);
        assert_eq!(r.update.hold, None);
        assert!(r.update.spheres.len() <= max_volumes, "{} > {max_volumes}", r.update.spheres.len());
        assert!(r.voxel_m >= 0.04);
        // Doublings of the configured voxel.
        assert_eq!((r.voxel_m / 0.02).log2().fract(), 0.0);
        assert_bounded(&base, &r.update.spheres);
        for s in &r.update.spheres {
            s.sphere.check().unwrap();
        }
    }
}

#[test]
fn sparse_voxels_are_noise_and_a_reducer_reuses_its_maps() {
    let model = arm();
    // Two lone points far apart and a dense clump.
    let mut points = vec![[-0.3, 0.3, 0.2], [-0.3, -0.3, 0.2]];
    points.extend(scatter(50, [-0.2, 0.0, 0.3], 0.004));
    let built = build(&points, false, false);
    let mut reducer = reducer(CloudConfig::default());
    let r = reducer.reduce(&built.input("base"), &Isometry3::identity(), &model, &q());
    assert_eq!(r.sparse_points, 2);
    assert!((1..=8).contains(&r.update.spheres.len()));
    let capacity = reducer.fine.capacity();
    for _ in 0..3 {
        let again = reducer.reduce(&built.input("base"), &Isometry3::identity(), &model, &q());
        assert_eq!(again, r);
    }
    assert_eq!(reducer.fine.capacity(), capacity);
}

#[test]
fn no_return_pixels_of_a_cloud_that_is_not_dense_are_counted_and_skipped() {
    let model = arm();
    let mut points = scatter(1000, [-0.25, 0.0, 0.2], 0.05);
    for k in (0..1000).step_by(7) {
        points[k] = [f64::NAN; 3];
    }
    points[3] = [0.5, f64::INFINITY, 0.0];
    points[5] = [30.0, 0.0, 0.0];
    points[6] = [0.0, -3.0, 4.5];
    let built = build(&points, false, false);
    let sparse = CloudInput { is_dense: false, ..built.input("base") };
    let r = reducer(CloudConfig::default()).reduce(&sparse, &Isometry3::identity(), &model, &q());
    assert_eq!(r.update.hold, None);
    assert_eq!((r.points, r.no_return, r.out_of_range), (1000, 144, 2));
    assert_eq!(
        r.skipped_note().unwrap(),
        "144 of 1000 points had no return (NaN or infinite); 2 of 1000 points were beyond 5 m of the planning frame's origin"
    );
    assert!(!r.update.spheres.is_empty());
    // The same cloud saying is_dense: true holds, naming the first such point.
    let r = reducer(CloudConfig::default()).reduce(&built.input("base"), &Isometry3::identity(), &model, &q());
    assert_eq!(hold_of(&r), "point 0 (row 0, column 0) is (NaN, NaN, NaN) in a cloud that says is_dense: true");
    // An organized cloud: the index runs over rows.
    let organized = CloudInput { height: 10, width: 100, row_step: 100 * built.point_step, ..built.input("base") };
    points[0] = [-0.25, 0.0, 0.2];
    let built = build(&points, false, false);
    let organized = CloudInput { data: &built.data, fields: &built.fields, ..organized };
    let r = reducer(CloudConfig::default()).reduce(&organized, &Isometry3::identity(), &model, &q());
    assert_eq!(hold_of(&r), "point 3 (row 0, column 3) is (0.5, inf, 0) in a cloud that says is_dense: true");
    let clean = build(&scatter(100, [-0.25, 0.0, 0.2], 0.05), false, false);
    let r = reducer(CloudConfig::default()).reduce(&clean.input("base"), &Isometry3::identity(), &model, &q());
    assert_eq!((r.no_return, r.skipped_note()), (0, None));
}

#[test]
fn bad_fields_and_sizes_hold_naming_the_field() {
    let model = arm();
    let built = build(&scatter(100, [-0.25, 0.0, 0.2], 0.05), false, false);
    let good = built.input("base");
    let with_z = |datatype: u8, count: u32, offset: u32| -> Vec<CloudField<'static>> {
        let mut f = built.fields.clone();
        f[2] = CloudField { datatype, count, offset, ..f[2] };
        f
    };
    let no_z: Vec<CloudField> = built.fields.iter().copied().filter(|f| f.name != "z").collect();
    let (uint8_z, two_z, far_z) = (with_z(2, 1, 8), with_z(7, 2, 8), with_z(7, 1, 14));
    let short = &built.data[..built.data.len() - 1];
    let cases: Vec<(CloudInput, &str)> = vec![
        (CloudInput { fields: &no_z, ..good }, "fields: no `z` field (the cloud has [x, y, rgb]): x, y, z are needed"),
        (
            CloudInput { fields: &uint8_z, ..good },
            "fields: `z` has datatype 2 (UINT8): x, y, z must be FLOAT32 (7) or FLOAT64 (8)",
        ),
        (CloudInput { fields: &two_z, ..good }, "fields: `z` has count 2: x, y, z must have count 1"),
        (CloudInput { fields: &far_z, ..good }, "fields: `z` at offset 14 (4 bytes) ends beyond point_step 16"),
        (CloudInput { point_step: 8, ..good }, "fields: `z` at offset 8 (4 bytes) ends beyond point_step 8"),
        (CloudInput { row_step: 1599, ..good }, "row_step is 1599: less than width 100 * point_step 16 = 1600"),
        (CloudInput { data: short, ..good }, "data has 1599 bytes: height 1 * row_step 1600 = 1600 expected"),
        (CloudInput { height: 2, ..good }, "data has 1600 bytes: height 2 * row_step 1600 = 3200 expected"),
    ];
    for (bad, expected) in cases {
        let r = reducer(CloudConfig::default()).reduce(&bad, &Isometry3::identity(), &model, &q());
        assert_eq!(hold_of(&r), expected);
    }
    // A frame the transforms do not place: the lookup's text.
    let mut frames = FrameTree::default();
    let r = reducer(CloudConfig::default()).reduce_in("base", &frames, &built.input("camera_link"), &model, &q());
    assert_eq!(
        hold_of(&r),
        "header.frame_id is `camera_link`, not the planning frame `base`: no transform is known, the cloud cannot be placed"
    );
    frames.set("world", "odom", [0.0; 3], [0.0, 0.0, 0.0, 1.0], 0.0, true).unwrap();
    let r = reducer(CloudConfig::default()).reduce_in("base", &frames, &built.input("odom"), &model, &q());
    assert!(hold_of(&r).contains("no transform from `odom` to `base` is known"), "{:?}", r.update.hold);
    // Padding after the row (row_step > width * point_step) is allowed.
    let mut padded = Vec::new();
    for row in built.data.chunks(800) {
        padded.extend_from_slice(row);
        padded.extend_from_slice(&[0; 8]);
    }
    let two_rows = CloudInput { height: 2, width: 50, row_step: 808, data: &padded, ..good };
    let (a, b) = (
        reducer(CloudConfig::default()).reduce(&two_rows, &Isometry3::identity(), &model, &q()),
        reducer(CloudConfig::default()).reduce(&good, &Isometry3::identity(), &model, &q()),
    );
    assert_eq!(a, b);
    assert_eq!(a.update.hold, None);
}

#[test]
fn too_many_voxels_even_at_the_largest_voxel_hold() {
    let model = arm();
    // Eight far corners of the range: eight voxels at every size.
    let points: Vec<[f64; 3]> = (0..8)
        .flat_map(|k| {
            let c = [k & 1, (k >> 1) & 1, (k >> 2) & 1].map(|b| if b == 1 { 2.5 } else { -2.5 });
            [c, c]
        })
        .collect();
    let built = build(&points, false, false);
    let config = CloudConfig { max_volumes: 7, ..CloudConfig::default() };
    let r = reducer(config).reduce(&built.input("base"), &Isometry3::identity(), &model, &q());
    assert_eq!(hold_of(&r), "8 occupied voxels even at voxel 2.56 m: more than max_volumes 7");
    let r = reducer(CloudConfig { max_volumes: 8, ..CloudConfig::default() }).reduce(
        &built.input("base"),
        &Isometry3::identity(),
        &model,
        &q(),
    );
    assert_eq!(r.update.spheres.len(), 8);
}

#[test]
fn config_defaults_are_valid_and_errors_name_the_field() {
    let d = CloudConfig::default();
    d.validate().unwrap();
    assert_eq!((d.voxel_m, d.max_volumes, d.min_points_per_voxel, d.self_filter_padding_m), (0.02, 128, 2, 0.01));
    let cases = [
        (CloudConfig { voxel_m: f64::NAN, ..d.clone() }, "cloud `voxel_m`: NaN must be a voxel side in [0.001, 1] m"),
        (CloudConfig { voxel_m: 0.0, ..d.clone() }, "cloud `voxel_m`: 0 must be"),
        (CloudConfig { max_volumes: 0, ..d.clone() }, "cloud `max_volumes`: 0 must be in [1, 1024]"),
        (CloudConfig { min_points_per_voxel: 0, ..d.clone() }, "cloud `min_points_per_voxel`: 0 must be >= 1"),
        (CloudConfig { self_filter_padding_m: -0.01, ..d.clone() }, "cloud `self_filter_padding_m`: -0.01 must be"),
    ];
    for (config, expected) in cases {
        let e = CloudReducer::new(config).unwrap_err().to_string();
        assert!(e.starts_with(expected), "{e}");
    }
}
