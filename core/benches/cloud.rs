//! The guard's depth camera input (`dik::guard::CloudReducer`): time to reduce one
//! `sensor_msgs/PointCloud2` of 100,000 points (an organized 400 x 250 depth image, FLOAT32
//! x, y, z and rgb, `is_dense: false`) to the guard's live spheres, at the paper scene's start
//! configuration: the camera 0.6 m in front of the arm looking back at it, the points on the
//! floor, a box beside the path, the arm itself (self-filtered) and 5 % no-return pixels.
//! `motomini_cargo bench --bench cloud` (`--quick`: fewer repetitions).
//!
//! Times are the benchmark thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`, the machine is
//! shared): median and p99 over single reductions; goal well under 33 ms (a 30 Hz camera),
//! in the subscriber's thread, off the control loop.

use std::hint::black_box;

use motomini_dik::arm::model::ArmModel;
use motomini_dik::dik::guard::{CloudConfig, CloudField, CloudInput, CloudReducer, POINT_FIELD_FLOAT32};
use motomini_dik::kinematics::JointVector;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::{percentile, thread_cpu_time_ns};

/// The points of the scene in `base` (m): `width * height` of them, every 20th a no-return.
fn scene_points(width: usize, height: usize, model: &ArmModel, q: &JointVector) -> Vec<[f32; 3]> {
    let state = model.state(q);
    let (a, b) = state.capsule(2);
    (0..width * height)
        .map(|i| {
            let (u, v) = ((i % width) as f64 / width as f64, (i / width) as f64 / height as f64);
            let p = match i % 20 {
                0 => return [f32::NAN; 3],
                1..=3 => a + (b - a) * u + Vector3::new(0.0, 0.0, 0.02 * v),
                4..=8 => Vector3::new(0.30 + 0.06 * u, -0.05 + 0.1 * v, -0.10 + 0.1 * ((u * 7.0).fract())),
                _ => Vector3::new(-0.2 + 0.7 * u, -0.4 + 0.8 * v, -0.25),
            };
            [p.x as f32, p.y as f32, p.z as f32]
        })
        .collect()
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let runs = if quick { 21 } else { 201 };
    let model = ArmModel::with_default_radii("base").unwrap();
    let q = JointVector::new(0.45, 0.3, -0.2, 0.0, -0.9, 0.4);
    let (width, height) = (400usize, 250usize);
    let camera =
        Isometry3::from_parts(Translation3::new(0.6, 0.0, 0.3), UnitQuaternion::from_euler_angles(0.0, 2.0, 3.1));
    let mut data = Vec::with_capacity(width * height * 16);
    for p in scene_points(width, height, &model, &q) {
        let c = camera.inverse() * Point3::new(p[0] as f64, p[1] as f64, p[2] as f64);
        for v in [c.x as f32, c.y as f32, c.z as f32, 0.0] {
            data.extend_from_slice(&v.to_le_bytes());
        }
    }
    let fields: Vec<CloudField> = ["x", "y", "z", "rgb"]
        .iter()
        .enumerate()
        .map(|(k, &name)| CloudField { name, offset: 4 * k as u32, datatype: POINT_FIELD_FLOAT32, count: 1 })
        .collect();
    let cloud = CloudInput {
        frame_id: "camera_link",
        stamp_s: 0.0,
        height: height as u32,
        width: width as u32,
        point_step: 16,
        row_step: 16 * width as u32,
        is_bigendian: false,
        is_dense: false,
        fields: &fields,
        data: &data,
    };
    let mut reducer = CloudReducer::new(CloudConfig::default()).unwrap();
    let r = reducer.reduce(&cloud, &camera, &model, &q);
    assert_eq!(r.update.hold, None);
    let mut times_ms = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t0 = thread_cpu_time_ns();
        black_box(reducer.reduce(black_box(&cloud), &camera, &model, &q));
        times_ms.push((thread_cpu_time_ns() - t0) as f64 / 1e6);
    }
    times_ms.sort_by(f64::total_cmp);
    println!(
        "cloud: {} points ({} no return, {} of the arm, {} noise) -> {} spheres at voxel {} m",
        r.points,
        r.no_return,
        r.self_points,
        r.sparse_points,
        r.update.spheres.len(),
        r.voxel_m
    );
    println!(
        "cloud: reduce 100k points: median {:.2} ms, p99 {:.2} ms, max {:.2} ms over {runs} runs (goal well under 33 ms)",
        percentile(&times_ms, 0.5),
        percentile(&times_ms, 0.99),
        times_ms[runs - 1]
    );
}
