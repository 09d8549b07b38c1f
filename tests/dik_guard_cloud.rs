//! The `obstacle_cloud` topic's field copy (src/node/cloud.rs): a `sensor_msgs/PointCloud2`
//! as the library's `CloudInput`, reduced to the guard's live spheres; a mistyped field holds.

use motomini_dik::arm::model::ArmModel;
use motomini_dik::dik::guard::{CloudConfig, CloudReducer, CLOUD_NS};
use motomini_dik::frames::FrameTree;
use motomini_dik::kinematics::JointVector;
use motomini_dik_ros::node::cloud;
use rosrust_msg::sensor_msgs::{PointCloud2, PointField};
use rosrust_msg::std_msgs::Header;

/// An organized 2 x 2 cloud in `frame` (FLOAT64 x, y, z, big endian): three points of one voxel
/// behind the arm, one no-return pixel.
fn message(frame: &str) -> PointCloud2 {
    let points = [[-0.301, 0.201, 0.101], [-0.302, 0.202, 0.102], [f64::NAN; 3], [-0.303, 0.203, 0.103]];
    let mut data = Vec::new();
    for p in points {
        for v in p {
            data.extend_from_slice(&v.to_be_bytes());
        }
    }
    let field = |name: &str, offset| PointField { name: name.into(), offset, datatype: PointField::FLOAT64, count: 1 };
    PointCloud2 {
        header: Header { frame_id: frame.into(), ..Header::default() },
        height: 2,
        width: 2,
        fields: vec![field("x", 0), field("y", 8), field("z", 16)],
        is_bigendian: true,
        point_step: 24,
        row_step: 48,
        data,
        is_dense: false,
    }
}

#[test]
fn the_obstacle_cloud_copy_reduces_a_point_cloud2_and_a_mistyped_field_holds() {
    assert_eq!(cloud::TOPIC, "obstacle_cloud");
    let model = ArmModel::with_default_radii("base").unwrap();
    let mut reducer = CloudReducer::new(CloudConfig::default()).unwrap();
    let msg = message("/base");
    let fields = cloud::cloud_fields(&msg);
    let input = cloud::cloud_input(&msg, &fields);
    assert_eq!((input.height, input.width, input.point_step, input.row_step), (2, 2, 24, 48));
    assert!(input.is_bigendian && !input.is_dense);
    let r = reducer.reduce_in("base", &FrameTree::default(), &input, &model, &JointVector::zeros());
    assert_eq!(r.update.hold, None);
    assert_eq!((r.points, r.no_return), (4, 1));
    assert_eq!(r.update.spheres.len(), 1);
    assert_eq!((&*r.update.spheres[0].ns, r.update.spheres[0].id), (CLOUD_NS, 0));
    let c = r.update.spheres[0].sphere.center_m;
    assert!((c - nalgebra::Vector3::new(-0.31, 0.21, 0.11)).norm() < 1e-9, "{c:?}");
    // A UINT8 z: the hold names the field.
    let mut bad = message("base");
    bad.fields[2].datatype = PointField::UINT8;
    let fields = cloud::cloud_fields(&bad);
    let r = reducer.reduce_in(
        "base",
        &FrameTree::default(),
        &cloud::cloud_input(&bad, &fields),
        &model,
        &JointVector::zeros(),
    );
    assert_eq!(
        r.update.hold.as_deref(),
        Some("fields: `z` has datatype 2 (UINT8): x, y, z must be FLOAT32 (7) or FLOAT64 (8)")
    );
}
