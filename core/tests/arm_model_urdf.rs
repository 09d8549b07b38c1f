//! The arm model from a URDF's collision geometry: STL meshes (binary and ascii, `package://`
//! resolved by the caller) bounded by capsules holding every vertex, and the refusals before
//! anything moves, each naming the file, the link and the field: a moving link without
//! collision geometry beside links with it, a mesh that cannot be read, a tip frame not in the
//! chain, an unsupported joint, a box of negative size.

use std::path::PathBuf;

use motomini_dik::arm::link_volumes::{plain_mesh_path, read_stl, ArmModelError, RobotDescription};
use motomini_dik::arm::model::{ArmModel, ArmRadii};
use motomini_dik::arm::scene::ArmParams;
use motomini_dik::kinematics::{JointVector, KinematicsError, MOTOMINI_URDF};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const SOURCE: &str = "robot_description";

fn radii() -> ArmRadii {
    ArmRadii::of(&ArmParams::default())
}

/// The bundled URDF with `collision` (a `<collision>` element) on link `link`, and `extra`
/// (links and joints) added.
fn urdf_with(link: &str, collision: &str, extra: &str) -> String {
    let open = format!("<link name=\"{link}\">");
    let empty = format!("<link name=\"{link}\"/>");
    let xml = if MOTOMINI_URDF.contains(&open) {
        MOTOMINI_URDF.replacen(&open, &format!("{open}{collision}"), 1)
    } else if MOTOMINI_URDF.contains(&empty) {
        MOTOMINI_URDF.replacen(&empty, &format!("{open}{collision}</link>"), 1)
    } else {
        MOTOMINI_URDF.replace("</robot>", &format!("{open}{collision}</link></robot>"))
    };
    xml.replace("</robot>", &format!("{extra}</robot>"))
}

fn build(xml: &str, tip: &str, resolver: &dyn Fn(&str) -> Result<PathBuf, String>) -> Result<ArmModel, ArmModelError> {
    let description = RobotDescription { urdf_xml: xml, source_name: SOURCE, mesh_path: resolver };
    ArmModel::from_description(&description, "base", tip, &radii())
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("motomini_dik_arm_model_{name}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A closed mesh of `n` triangles around a noisy rod along x (mm-free, in m), as triangles.
fn rod_triangles(n: usize) -> Vec<[[f32; 3]; 3]> {
    let mut rng = StdRng::seed_from_u64(2);
    (0..n)
        .map(|_| {
            std::array::from_fn(|_| {
                let a: f32 = rng.gen_range(0.0..std::f32::consts::TAU);
                [rng.gen_range(-0.05..0.05), 0.015 * a.cos(), 0.015 * a.sin()]
            })
        })
        .collect()
}

fn write_binary_stl(path: &PathBuf, triangles: &[[[f32; 3]; 3]]) {
    let mut bytes = vec![0u8; 80];
    bytes.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for t in triangles {
        bytes.extend_from_slice(&[0u8; 12]);
        for v in t {
            for c in v {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0u8; 2]);
    }
    std::fs::write(path, bytes).unwrap();
}

fn write_ascii_stl(path: &PathBuf, triangles: &[[[f32; 3]; 3]]) {
    let mut text = String::from("solid rod\n");
    for t in triangles {
        text.push_str("facet normal 0 0 0\nouter loop\n");
        for v in t {
            text.push_str(&format!("vertex {} {} {}\n", v[0], v[1], v[2]));
        }
        text.push_str("endloop\nendfacet\n");
    }
    text.push_str("endsolid rod\n");
    std::fs::write(path, text).unwrap();
}

#[test]
fn an_stl_mesh_past_the_flange_is_bounded_by_a_capsule_holding_every_vertex() {
    let dir = temp_dir("stl");
    let triangles = rod_triangles(300);
    for (kind, write) in [("binary", write_binary_stl as fn(&PathBuf, &[[[f32; 3]; 3]])), ("ascii", write_ascii_stl)] {
        let path = dir.join(format!("rod_{kind}.stl"));
        write(&path, &triangles);
        let vertices = read_stl(&path).unwrap();
        assert!(vertices.len() > 100, "{kind}");
        // Mounted 30 mm past tool0, turned, through a package:// URI the caller resolves.
        let collision = r#"<collision><origin xyz="0 0 0.03" rpy="0 1.5 0.3"/><geometry><mesh filename="package://tools/meshes/rod.stl" scale="1 1 1"/></geometry></collision>"#;
        let extra = r#"<joint name="tool0-tool" type="fixed"><parent link="tool0"/><child link="tool"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>"#;
        let xml = urdf_with("tool", collision, extra);
        let resolver = |uri: &str| -> Result<PathBuf, String> {
            assert_eq!(uri, "package://tools/meshes/rod.stl");
            Ok(path.clone())
        };
        let model = build(&xml, "tool0", &resolver).unwrap();
        assert_eq!(model.capsule_count(), 6);
        let k = 5;
        assert_eq!(model.link_name(k), "tool");
        let mut rng = StdRng::seed_from_u64(9);
        let limits = model.chain().limits().clone();
        for _ in 0..20 {
            let q = JointVector::from_fn(|i, _| rng.gen_range(limits[i].lower_rad..limits[i].upper_rad));
            let (a, b) = model.state(&q).capsule(k);
            let tool = model.chain().forward(&q)
                * nalgebra::IsometryMatrix3::from_parts(
                    nalgebra::Translation3::new(0.0, 0.0, 0.03),
                    nalgebra::Rotation3::from_euler_angles(0.0, 1.5, 0.3),
                );
            for v in &vertices {
                let p = tool.transform_point(&nalgebra::Point3::new(v[0], v[1], v[2])).coords;
                let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
                let d = (p - (a + t * (b - a))).norm();
                assert!(d <= model.radii_m()[k] + 1e-9, "{kind}: vertex {v:?} {d} outside {}", model.radii_m()[k]);
            }
        }
        // Tight: the rod is 15 mm in radius and 100 mm long (its bounding sphere: 52 mm).
        assert!(model.radii_m()[k] < 0.0175, "{kind}: {}", model.radii_m()[k]);
        let (a, b) = model.state(&JointVector::zeros()).capsule(k);
        assert!((b - a).norm() < 0.1 && (b - a).norm() > 0.06, "{kind}: {}", (b - a).norm());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_mesh_that_cannot_be_read_is_refused_naming_the_file_link_and_filename() {
    let dir = temp_dir("bad_mesh");
    let garbage = dir.join("broken.stl");
    std::fs::write(&garbage, b"solid x\nfacet normal 0 0 0\nouter loop\nvertex 1 2\n").unwrap();
    let extra = r#"<joint name="tool0-tool" type="fixed"><parent link="tool0"/><child link="tool"/></joint>"#;
    for (filename, expect) in [
        (dir.join("missing.stl").display().to_string(), "No such file"),
        (garbage.display().to_string(), "not a readable STL"),
        (dir.join("tool.dae").display().to_string(), "only STL meshes are read"),
        ("package://tools/meshes/rod.stl".to_string(), "no package resolver"),
    ] {
        let collision = format!(r#"<collision><geometry><mesh filename="{filename}"/></geometry></collision>"#);
        let xml = urdf_with("tool", &collision, extra);
        let e = build(&xml, "tool0", &plain_mesh_path).unwrap_err();
        assert!(matches!(e, ArmModelError::Mesh { .. }), "{e:?}");
        let text = e.to_string();
        assert!(
            text.starts_with(&format!("robot_description: link `tool`: collision mesh filename `{filename}`: ")),
            "{text}"
        );
        assert!(text.contains(expect), "{text}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_moving_link_without_collision_geometry_beside_links_with_it_is_refused_naming_it() {
    let collision = r#"<collision><geometry><sphere radius="0.02"/></geometry></collision>"#;
    let xml = urdf_with("link_4_r", collision, "");
    let e = build(&xml, "tool0", &plain_mesh_path).unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, ArmModelError::MissingCollision { .. }), "{e:?}");
    assert!(
        text.starts_with("robot_description: link `link_5_b`: no <collision> geometry on a moving link (moved by joint `joint_5_b`), while link `link_4_r` of its group has"),
        "{text}"
    );
    // Every link of the group given one: accepted, no skeleton wrist capsule.
    let xml = urdf_with("link_5_b", collision, "");
    let xml = urdf_with_on(&xml, "link_4_r", collision);
    let xml = urdf_with_on(&xml, "link_6_t", collision);
    let model = build(&xml, "tool0", &plain_mesh_path).unwrap();
    let names: Vec<String> = (0..model.capsule_count()).map(|k| model.link_name(k).to_string()).collect();
    assert_eq!(names, ["base_column", "shoulder", "upper_arm", "forearm", "link_4_r", "link_5_b", "link_6_t"]);
}

fn urdf_with_on(xml: &str, link: &str, collision: &str) -> String {
    let open = format!("<link name=\"{link}\">");
    xml.replacen(&open, &format!("{open}{collision}"), 1)
}

#[test]
fn a_tip_frame_not_in_the_chain_and_unsupported_joints_are_refused_naming_them() {
    let e = build(MOTOMINI_URDF, "gripper_tip", &plain_mesh_path).unwrap_err();
    assert!(matches!(e, ArmModelError::Kinematics(KinematicsError::UnknownFrame { .. })), "{e:?}");
    assert!(e.to_string().starts_with("robot_description: frame `gripper_tip` is not a link of the URDF"), "{e}");
    // A prismatic joint in the chain.
    let xml = MOTOMINI_URDF.replacen(
        r#"<joint name="joint_3_u" type="revolute">"#,
        r#"<joint name="joint_3_u" type="prismatic">"#,
        1,
    );
    let e = build(&xml, "tool0", &plain_mesh_path).unwrap_err();
    assert!(matches!(e, ArmModelError::Kinematics(KinematicsError::UnsupportedJoint { .. })), "{e:?}");
    assert!(e.to_string().contains("joint_3_u"), "{e}");
    // A finger with collision geometry on a prismatic joint the arm model does not drive.
    let finger = r#"<link name="finger"><collision><geometry><box size="0.01 0.01 0.03"/></geometry></collision></link>
        <joint name="finger_joint" type="prismatic"><parent link="tool0"/><child link="finger"/>
        <axis xyz="1 0 0"/><limit lower="0" upper="0.02" effort="1" velocity="0.1"/></joint>"#;
    let xml = MOTOMINI_URDF.replace("</robot>", &format!("{finger}</robot>"));
    let e = build(&xml, "tool0", &plain_mesh_path).unwrap_err();
    assert_eq!(
        e.to_string(),
        "robot_description: link `finger` has collision geometry but hangs below joint `finger_joint` (prismatic), which is not a joint of the chain the arm model drives"
    );
}

#[test]
fn a_box_of_negative_size_is_refused_naming_the_link_and_field() {
    let collision = r#"<collision><geometry><box size="0.04 -0.04 0.08"/></geometry></collision>"#;
    let extra = r#"<joint name="tool0-tool" type="fixed"><parent link="tool0"/><child link="tool"/></joint>"#;
    let xml = urdf_with("tool", collision, extra);
    let e = build(&xml, "tool0", &plain_mesh_path).unwrap_err();
    assert_eq!(
        e.to_string(),
        "robot_description: link `tool`: collision geometry box size: [0.04, -0.04, 0.08] are not finite sizes >= 0 (m)"
    );
}
