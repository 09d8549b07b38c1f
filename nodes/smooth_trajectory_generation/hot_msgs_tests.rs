//! `hot_msgs`: the same bytes as the standard messages, and no allocation building them.

use super::*;
use rosrust_msg::geometry_msgs::{Point, Pose as PoseMsg, Quaternion, Vector3};
use rosrust_msg::std_msgs::Header;
use rosrust_msg::trajectory_msgs::JointTrajectoryPoint;

fn header() -> (HotHeader, Header) {
    let stamp = Time { sec: 12, nsec: 345 };
    (HotHeader { seq: 7, stamp, frame_id: "base".into() }, Header { seq: 7, stamp, frame_id: "base".into() })
}

fn same<A: Message, B: Message>(a: &A, b: &B) {
    assert_eq!(A::md5sum(), B::md5sum());
    assert_eq!(A::msg_type(), B::msg_type());
    assert_eq!(a.encode_vec().unwrap(), b.encode_vec().unwrap(), "{}", A::msg_type());
    assert_eq!(&A::decode_slice(&b.encode_vec().unwrap()).unwrap().encode_vec().unwrap(), &b.encode_vec().unwrap());
}

fn names() -> Vec<String> {
    (1..=6).map(|j| format!("joint_{j}")).collect()
}

#[test]
fn each_type_encodes_as_the_standard_message() {
    let (hot, std) = header();
    let t = Duration { sec: 1, nsec: 25_000_000 };
    let (q, v) = ([0.1, -0.2, 0.3, -0.4, 0.5, -0.6], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let point = CommandPoint { positions: q, velocities: v, time_from_start: t };
    let hot_cmd = JointCommand { header: hot.clone(), joint_names: names().into(), point: Some(point) };
    let std_point = JointTrajectoryPoint {
        positions: q.to_vec(),
        velocities: v.to_vec(),
        accelerations: vec![],
        effort: vec![],
        time_from_start: t,
    };
    let std_cmd = JointTrajectory { header: std.clone(), joint_names: names(), points: vec![std_point] };
    same(&hot_cmd, &std_cmd);
    same(&JointCommand { point: None, ..hot_cmd }, &JointTrajectory { points: vec![], ..std_cmd });
    let status = Status {
        header: hot.clone(),
        code: 5,
        message: Text::of(&"JOINT_BOUND (joint joint_3)"),
        velocity_scale: 0.5,
        min_singular_value: 0.1,
        damping: 0.01,
        latency_used_s: 0.2,
        latency_estimate_s: -1.0,
        limiting_joint: 2,
        clearance_m: f64::INFINITY,
    };
    let std_status = TrackingStatus {
        header: std.clone(),
        code: 5,
        message: "JOINT_BOUND (joint joint_3)".into(),
        velocity_scale: 0.5,
        min_singular_value: 0.1,
        damping: 0.01,
        latency_used_s: 0.2,
        latency_estimate_s: -1.0,
        limiting_joint: 2,
        clearance_m: f64::INFINITY,
    };
    same(&status, &std_status);
    let long = "x".repeat(TEXT_INLINE + 1);
    let heap = Status { message: Text::of(&long), ..status };
    assert!(matches!(heap.message, Text::Heap(_)));
    same(&heap, &TrackingStatus { message: long, ..std_status });
    let error = Error {
        header: hot.clone(),
        position_m: [1.0, 2.0, 3.0],
        position_norm_m: 4.0,
        orientation_rad: [5.0, 6.0, 7.0],
        orientation_norm_rad: 8.0,
        reference_time_s: 9.0,
    };
    let std_error = TrackingError {
        header: std.clone(),
        position_m: Vector3 { x: 1.0, y: 2.0, z: 3.0 },
        position_norm_m: 4.0,
        orientation_rad: Vector3 { x: 5.0, y: 6.0, z: 7.0 },
        orientation_norm_rad: 8.0,
        reference_time_s: 9.0,
    };
    same(&error, &std_error);
    let pose = Pose { header: hot, position: [1.0, 2.0, 3.0], orientation: [0.0, 0.0, 0.6, 0.8] };
    let std_pose = PoseStamped {
        header: std,
        pose: PoseMsg {
            position: Point { x: 1.0, y: 2.0, z: 3.0 },
            orientation: Quaternion { x: 0.0, y: 0.0, z: 0.6, w: 0.8 },
        },
    };
    same(&pose, &std_pose);
}

#[test]
fn building_a_cycles_messages_allocates_nothing() {
    let (hot, _) = header();
    let joint_names: Arc<[String]> = names().into();
    let before = super::alloc::allocations();
    let point = CommandPoint { positions: [0.1; DOF], velocities: [0.0; DOF], time_from_start: Duration::default() };
    let cmd = JointCommand { header: hot.clone(), joint_names: Arc::clone(&joint_names), point: Some(point) };
    let status = Status {
        header: hot.clone(),
        code: 5,
        message: Text::of(&format_args!("{} (joint {})", "JOINT_BOUND", joint_names[2])),
        velocity_scale: 0.5,
        min_singular_value: 0.1,
        damping: 0.01,
        latency_used_s: 0.2,
        latency_estimate_s: -1.0,
        limiting_joint: 2,
        clearance_m: f64::NAN,
    };
    let error = Error {
        header: hot.clone(),
        position_m: [0.0; 3],
        position_norm_m: 0.0,
        orientation_rad: [0.0; 3],
        orientation_norm_rad: 0.0,
        reference_time_s: -1.0,
    };
    let pose = Pose { header: hot, position: [0.0; 3], orientation: [0.0, 0.0, 0.0, 1.0] };
    assert_eq!(super::alloc::allocations() - before, 0);
    assert_eq!(status.message.as_str(), "JOINT_BOUND (joint joint_3)");
    drop((cmd, status, error, pose));
}
