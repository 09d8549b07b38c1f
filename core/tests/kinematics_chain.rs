//! The kinematic chain read from the URDF: q = 0 pose, limits, Jacobian against finite
//! differences of FK, FK and Jacobian against the `k` crate (openrr) as an independent oracle,
//! and clear errors for bad URDFs.

use motomini_dik::kinematics::{
    rotation_vector, Chain, Jacobian, JointProblem, JointVector, KinematicsError, MOTOMINI_URDF,
};
use nalgebra::{Matrix3, Vector3};
use rand::{rngs::StdRng, Rng, SeedableRng};

const URDF_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../urdf/motomini.urdf");

fn random_q(chain: &Chain, rng: &mut StdRng) -> JointVector {
    JointVector::from_fn(|i, _| {
        let l = &chain.limits()[i];
        rng.gen_range(l.lower_rad..=l.upper_rad)
    })
}

#[test]
fn q_zero_pose_matches_motomini_md() {
    let chain = Chain::motomini().unwrap();
    assert_eq!(chain.base_frame(), "base");
    assert_eq!(chain.tip_frame(), "tool0");
    let pose = chain.forward(&JointVector::zeros());
    let p = pose.translation.vector;
    assert!((p - Vector3::new(0.185, 0.0, 0.125)).norm() < 1e-12, "tool0 at {p:?} in base");
    let expected = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    assert!((pose.rotation.matrix() - expected).abs().max() < 1e-12, "{}", pose.rotation.matrix());

    let from_base_link = Chain::from_urdf_file(URDF_PATH, "base_link", "tool0").unwrap();
    let p = from_base_link.forward(&JointVector::zeros()).translation.vector;
    assert!((p - Vector3::new(0.185, 0.0, 0.228)).norm() < 1e-12, "tool0 at {p:?} in base_link");
}

#[test]
// The URDF's and motomini.md's limits as written there (1.5707, 6.2831...), not multiples of π.
#[allow(clippy::approx_constant)]
fn joints_and_limits_match_motomini_md() {
    let chain = Chain::motomini().unwrap();
    assert_eq!(chain.joint_names(), ["joint_1_s", "joint_2_l", "joint_3_u", "joint_4_r", "joint_5_b", "joint_6_t"]);
    let table = [
        (-2.9670, 2.9670, 5.4977),
        (-1.4835, 1.5707, 5.4977),
        (-0.8726, 1.5707, 7.3304),
        (-2.4434, 2.4434, 10.4719),
        (-0.5235, 3.6651, 10.4719),
        (-6.2831, 6.2831, 10.4719),
    ];
    for (limit, (lower, upper, velocity)) in chain.limits().iter().zip(table) {
        assert_eq!((limit.lower_rad, limit.upper_rad, limit.velocity_rad_s), (lower, upper, velocity));
    }
    assert_eq!(chain.velocity_limits_rad_s()[2], 7.3304);
    assert!(chain.within_limits(&JointVector::zeros()));
    assert!(!chain.within_limits(&JointVector::new(0.0, 0.0, -0.9, 0.0, 0.0, 0.0)));
    assert!(!chain.within_limits(&JointVector::new(0.0, 0.0, 0.0, 0.0, 3.7, 0.0)));
}

#[test]
fn joint_frames_end_at_the_wrist_and_agree_with_forward() {
    let chain = Chain::motomini().unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..100 {
        let q = random_q(&chain, &mut rng);
        let frames = chain.joint_frames(&q);
        let tip = chain.forward(&q);
        // tool0 is 0.040 m from the wrist centre along -z of link_6_t (= +z of tool0).
        let wrist = frames[5].translation.vector;
        let tool_z = tip.rotation * Vector3::z();
        assert!((tip.translation.vector - (wrist + 0.040 * tool_z)).norm() < 1e-12);
        // Joints 4, 5, 6 share the wrist centre.
        assert!((frames[3].translation.vector - wrist).norm() < 1e-12);
        assert!((frames[4].translation.vector - wrist).norm() < 1e-12);
        // Joint 1 sits on the base origin whatever q.
        assert!(frames[0].translation.vector.norm() < 1e-12);
    }
}

/// Central finite differences of FK: linear part of the position, angular part from the
/// rotation vector of R(q + h e_i) R(q - h e_i)^T (base frame).
fn finite_difference_jacobian(chain: &Chain, q: &JointVector, h: f64) -> Jacobian {
    let mut j = Jacobian::zeros();
    for i in 0..6 {
        let mut plus = *q;
        let mut minus = *q;
        plus[i] += h;
        minus[i] -= h;
        let (tp, tm) = (chain.forward(&plus), chain.forward(&minus));
        let linear = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let angular = rotation_vector(&(tp.rotation.matrix() * tm.rotation.matrix().transpose())) / (2.0 * h);
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&linear);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&angular);
    }
    j
}

#[test]
fn jacobian_matches_finite_differences() {
    let chain = Chain::motomini().unwrap();
    let mut rng = StdRng::seed_from_u64(6);
    for _ in 0..1000 {
        let q = random_q(&chain, &mut rng);
        let j = chain.jacobian(&q);
        let fd = finite_difference_jacobian(&chain, &q, 1e-6);
        let linear = (j.fixed_view::<3, 6>(0, 0) - fd.fixed_view::<3, 6>(0, 0)).abs().max();
        let angular = (j.fixed_view::<3, 6>(3, 0) - fd.fixed_view::<3, 6>(3, 0)).abs().max();
        assert!(linear < 1e-8, "q {q:?}: linear part off by {linear}");
        assert!(angular < 1e-8, "q {q:?}: angular part off by {angular}");
        // Same answer from the combined call.
        let (pose, j2) = chain.forward_and_jacobian(&q);
        assert_eq!(j, j2);
        assert_eq!(pose, chain.forward(&q));
    }
}

/// The `k` crate's serial chain to `tool0` (world frame: the URDF root `base_link`).
fn k_arm() -> k::SerialChain<f64> {
    let chain = k::Chain::<f64>::from_urdf_file(URDF_PATH).unwrap();
    let end = chain.find("joint_6_t-tool0").expect("k: tool0 joint").clone();
    let arm = k::SerialChain::from_end(&end);
    assert_eq!(arm.dof(), 6);
    arm
}

/// k's tool0 transform (row-major 4x4) and Jacobian (6x6) at `q`.
fn k_fk_and_jacobian(arm: &k::SerialChain<f64>, q: &JointVector) -> ([[f64; 4]; 4], [[f64; 6]; 6]) {
    arm.set_joint_positions(q.as_slice()).unwrap();
    arm.update_transforms();
    let t = arm.end_transform().to_homogeneous();
    let j = k::jacobian(arm);
    (
        std::array::from_fn(|r| std::array::from_fn(|c| t[(r, c)])),
        std::array::from_fn(|r| std::array::from_fn(|c| j[(r, c)])),
    )
}

#[test]
fn forward_and_jacobian_match_k_crate_in_base_link() {
    let ours = Chain::from_urdf_file(URDF_PATH, "base_link", "tool0").unwrap();
    let arm = k_arm();
    let k_names: Vec<String> = arm.iter_joints().map(|j| j.name.clone()).collect();
    assert_eq!(k_names, ours.joint_names());
    let mut rng = StdRng::seed_from_u64(8);
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..1000 {
        let q = random_q(&ours, &mut rng);
        let (t_k, j_k) = k_fk_and_jacobian(&arm, &q);
        let (pose, j) = ours.forward_and_jacobian(&q);
        let t = pose.to_homogeneous();
        for r in 0..4 {
            for c in 0..4 {
                worst.0 = worst.0.max((t[(r, c)] - t_k[r][c]).abs());
            }
        }
        for r in 0..6 {
            for c in 0..6 {
                worst.1 = worst.1.max((j[(r, c)] - j_k[r][c]).abs());
            }
        }
    }
    assert!(worst.0 < 1e-12, "FK differs from k by {}", worst.0);
    assert!(worst.1 < 1e-12, "Jacobian differs from k by {}", worst.1);
}

#[test]
fn forward_and_jacobian_match_k_crate_in_base() {
    // Our default chain is in `base`; k works in `base_link`: map k's answers through the
    // base_link -> base transform k itself computes for the `base` link.
    let ours = Chain::motomini().unwrap();
    let arm = k_arm();
    let k_chain = k::Chain::<f64>::from_urdf_file(URDF_PATH).unwrap();
    k_chain.update_transforms();
    let base_in_base_link = k_chain.find("base_link-base").unwrap().world_transform().unwrap().to_homogeneous();
    let m_base = nalgebra::Matrix4::from_fn(|r, c| base_in_base_link[(r, c)]);
    let base_inverse = m_base.try_inverse().unwrap();
    let r_inverse = base_inverse.fixed_view::<3, 3>(0, 0).into_owned();
    let mut rng = StdRng::seed_from_u64(9);
    for _ in 0..1000 {
        let q = random_q(&ours, &mut rng);
        let (t_k, j_k) = k_fk_and_jacobian(&arm, &q);
        let t_k = nalgebra::Matrix4::from_fn(|r, c| t_k[r][c]);
        let j_k = Jacobian::from_fn(|r, c| j_k[r][c]);
        let expected_t = base_inverse * t_k;
        let mut expected_j = Jacobian::zeros();
        for c in 0..6 {
            let lin = r_inverse * j_k.fixed_view::<3, 1>(0, c);
            let ang = r_inverse * j_k.fixed_view::<3, 1>(3, c);
            expected_j.fixed_view_mut::<3, 1>(0, c).copy_from(&lin);
            expected_j.fixed_view_mut::<3, 1>(3, c).copy_from(&ang);
        }
        let (pose, j) = ours.forward_and_jacobian(&q);
        assert!((pose.to_homogeneous() - expected_t).abs().max() < 1e-12, "q {q:?}");
        assert!((j - expected_j).abs().max() < 1e-12, "q {q:?}");
    }
}

// ---- bad URDFs give clear errors ----

fn err_of(xml: &str, base: &str, tip: &str) -> (KinematicsError, String) {
    let err = Chain::from_urdf_str(xml, "test.urdf", base, tip).unwrap_err();
    let message = err.to_string();
    (err, message)
}

/// The bundled URDF with the `<joint name="NAME" ...>...</joint>` element cut out or replaced.
fn replace_joint(name: &str, replacement: &str) -> String {
    let start =
        MOTOMINI_URDF.find(&format!("<joint name=\"{name}\"")).unwrap_or_else(|| panic!("joint {name} in the URDF"));
    let end = start + MOTOMINI_URDF[start..].find("</joint>").unwrap() + "</joint>".len();
    format!("{}{}{}", &MOTOMINI_URDF[..start], replacement, &MOTOMINI_URDF[end..])
}

#[test]
fn missing_joint_is_an_error_naming_both_frames() {
    let xml = replace_joint("joint_3_u", "");
    let (err, message) = err_of(&xml, "base", "tool0");
    assert!(matches!(err, KinematicsError::NoPath { .. }), "{err:?}");
    assert!(message.starts_with("test.urdf: "), "{message}");
    assert!(message.contains("`base`") && message.contains("`tool0`"), "{message}");
    assert!(message.contains("is a joint missing?"), "{message}");
}

#[test]
fn five_revolute_joints_is_an_error_listing_them() {
    // joint_4_r made fixed: the chain still connects, with 5 moving joints.
    let xml = replace_joint(
        "joint_4_r",
        r#"<joint name="joint_4_r" type="fixed"><parent link="link_3_u"/><child link="link_4_r"/>
           <origin xyz="0.165 0 0" rpy="0 0 0"/></joint>"#,
    );
    let (err, message) = err_of(&xml, "base", "tool0");
    assert!(matches!(err, KinematicsError::WrongJointCount { found: 5, .. }), "{err:?}");
    assert!(message.contains("has 5 revolute joints"), "{message}");
    assert!(message.contains("joint_1_s, joint_2_l, joint_3_u, joint_5_b, joint_6_t"), "{message}");
    assert!(message.contains("expected 6"), "{message}");
}

#[test]
fn prismatic_and_continuous_joints_are_errors() {
    for kind in ["prismatic", "continuous"] {
        let xml = replace_joint(
            "joint_3_u",
            &format!(
                r#"<joint name="joint_3_u" type="{kind}"><parent link="link_2_l"/><child link="link_3_u"/>
                   <origin xyz="0 0 0.165" rpy="0 0 0"/><axis xyz="0 -1 0"/>
                   <limit lower="-0.8726" upper="1.5707" effort="0.12" velocity="7.3304"/></joint>"#
            ),
        );
        let (err, message) = err_of(&xml, "base", "tool0");
        assert!(matches!(err, KinematicsError::UnsupportedJoint { .. }), "{kind}: {err:?}");
        assert!(message.starts_with("test.urdf: joint `joint_3_u` is of type "), "{message}");
        assert!(message.contains(kind) && message.contains("revolute"), "{message}");
    }
}

#[test]
fn moving_joint_above_the_base_frame_is_an_error() {
    // Chain upside down (tool0 as base): joint_6_t would lie between the base frame and the
    // tree root, a reversed chain the core does not support.
    let (err, message) = err_of(MOTOMINI_URDF, "tool0", "base");
    assert!(matches!(err, KinematicsError::MovingJointAboveBase { .. }), "{err:?}");
    assert!(message.contains("joint `joint_6_t` (revolute)") && message.contains("`tool0`"), "{message}");
    // A base frame inside the arm leaves too few joints, and says so.
    let (err, message) = err_of(MOTOMINI_URDF, "link_2_l", "tool0");
    assert!(matches!(err, KinematicsError::WrongJointCount { found: 4, .. }), "{err:?}");
    assert!(message.contains("`link_2_l` to `tool0` has 4 revolute joints"), "{message}");
}

#[test]
fn unknown_frame_is_an_error_listing_the_links() {
    let (err, message) = err_of(MOTOMINI_URDF, "base", "tool_flange");
    assert!(matches!(err, KinematicsError::UnknownFrame { .. }), "{err:?}");
    assert!(message.contains("frame `tool_flange` is not a link"), "{message}");
    assert!(message.contains("base_link, link_1_s"), "{message}");
    let (_, message) = err_of(MOTOMINI_URDF, "world", "tool0");
    assert!(message.contains("frame `world`"), "{message}");
}

#[test]
fn revolute_joint_without_limits_is_an_error() {
    let xml = replace_joint(
        "joint_5_b",
        r#"<joint name="joint_5_b" type="revolute"><parent link="link_4_r"/><child link="link_5_b"/>
           <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
           <limit lower="1.0" upper="-1.0" effort="0.07" velocity="10.4719"/></joint>"#,
    );
    let (err, message) = err_of(&xml, "base", "tool0");
    assert!(
        matches!(&err, KinematicsError::BadJoint { joint, problem: JointProblem::Limits { lower, upper }, .. }
            if joint == "joint_5_b" && (*lower, *upper) == (1.0, -1.0)),
        "{err:?}"
    );
    assert!(message.contains("joint `joint_5_b`: limit lower/upper"), "{message}");
    let xml = MOTOMINI_URDF.replace(r#"velocity="7.3304""#, r#"velocity="0""#);
    let (err, message) = err_of(&xml, "base", "tool0");
    assert!(matches!(err, KinematicsError::BadJoint { problem: JointProblem::Velocity(v), .. } if v == 0.0), "{err:?}");
    assert!(message.contains("joint `joint_3_u`: limit velocity: 0 is not a positive"), "{message}");
    let xml = MOTOMINI_URDF.replacen(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#, 1);
    let (err, message) = err_of(&xml, "base", "tool0");
    assert!(matches!(err, KinematicsError::BadJoint { problem: JointProblem::Axis([0.0, 0.0, 0.0]), .. }), "{err:?}");
    assert!(message.ends_with("joint `joint_1_s`: axis: [0.0, 0.0, 0.0] is not a usable direction"), "{message}");
}

#[test]
fn broken_file_is_an_error_naming_the_source() {
    let truncated = &MOTOMINI_URDF[..MOTOMINI_URDF.len() / 2];
    let (err, message) = err_of(truncated, "base", "tool0");
    assert!(matches!(err, KinematicsError::Read { .. }), "{err:?}");
    assert!(message.starts_with("test.urdf: cannot read the URDF: "), "{message}");
    let (_, message) = err_of("this is not xml", "base", "tool0");
    assert!(message.starts_with("test.urdf: cannot read the URDF"), "{message}");

    let err = Chain::from_urdf_file("/nonexistent/motomini.urdf", "base", "tool0").unwrap_err();
    let message = err.to_string();
    assert!(message.starts_with("/nonexistent/motomini.urdf: cannot read the URDF: "), "{message}");
}

#[test]
fn general_axes_rotated_origins_and_fixed_joints_inside_the_chain_match_k() {
    // Not the MotoMINI: tilted (non-coordinate) axes, rpy on joint origins, and a fixed joint
    // between two revolute ones exercise the paths the MotoMINI URDF does not use.
    let xml = MOTOMINI_URDF
        .replace(
            r#"<origin xyz="0 0 0.165" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>"#,
            r#"<origin xyz="0.01 -0.02 0.165" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0.3 -0.9 0.1"/>"#,
        )
        .replace(
            r#"<origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>"#,
            r#"<origin xyz="0.003 0 0.01" rpy="-0.4 0.25 1.0"/>
    <axis xyz="0.2 0.2 1"/>"#,
        )
        .replace(
            r#"<joint name="joint_5_b" type="revolute">
    <parent link="link_4_r"/>"#,
            r#"<link name="link_4_extra"/>
  <joint name="joint_4_extra" type="fixed">
    <parent link="link_4_r"/>
    <child link="link_4_extra"/>
    <origin xyz="0.02 0.01 -0.005" rpy="0.5 0.6 -0.7"/>
  </joint>
  <joint name="joint_5_b" type="revolute">
    <parent link="link_4_extra"/>"#,
        );
    assert!(xml.contains("0.3 -0.9 0.1") && xml.contains("0.2 0.2 1") && xml.contains("link_4_extra\"/>"));
    let path = std::env::temp_dir().join(format!("motomini_general_{}.urdf", std::process::id()));
    std::fs::write(&path, &xml).unwrap();
    let ours = Chain::from_urdf_file(&path, "base_link", "tool0").unwrap();
    let k_chain = k::Chain::<f64>::from_urdf_file(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    let arm = k::SerialChain::from_end(k_chain.find("joint_6_t-tool0").unwrap());
    assert_eq!(arm.dof(), 6);
    let mut rng = StdRng::seed_from_u64(10);
    for _ in 0..1000 {
        let q = random_q(&ours, &mut rng);
        let (t_k, j_k) = k_fk_and_jacobian(&arm, &q);
        let (pose, j) = ours.forward_and_jacobian(&q);
        let t = pose.to_homogeneous();
        let t_k = nalgebra::Matrix4::from_fn(|r, c| t_k[r][c]);
        let j_k = Jacobian::from_fn(|r, c| j_k[r][c]);
        assert!((t - t_k).abs().max() < 1e-12, "FK at {q:?}: ours {t} k {t_k}");
        assert!((j - j_k).abs().max() < 1e-12, "Jacobian at {q:?}");
        let fd = finite_difference_jacobian(&ours, &q, 1e-6);
        assert!((j - fd).abs().max() < 1e-8, "finite differences at {q:?}");
    }
}
