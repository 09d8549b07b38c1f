//! The arm model's capsules from a URDF (`robot_description`): the collision geometry of every
//! link fixed to the chain from the planning frame to the tip frame, the links past the flange
//! (the user's tool, on fixed joints) included, each `<collision>` bounded by one capsule
//! ([`super::capsule_fit`]: primitives, and STL meshes, binary or ascii, by their vertices);
//! and the skeleton capsules ([`SKELETON_NAMES`], the scene's radii) for the
//! groups of chain links a URDF gives no collision geometry: the base column (the first joint's
//! parent link), shoulder, upper arm, forearm (the child links of joints 1, 2, 3) and wrist +
//! tool (the child links of joints 4, 5, 6). A group of which some links have collision
//! geometry and a moving one has none is refused, naming that link: never a silent bare link.
//!
//! Mesh file names (`package://`, `file://` or a path) are resolved by the caller
//! ([`RobotDescription::mesh_path`]: the ROS side looks packages up on ROS_PACKAGE_PATH).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use thiserror::Error;

use super::capsule_fit::{self, Capsule};
use super::link_name::LinkName;
use super::scene::ArmParams;
use crate::kinematics::{joint_kind, pose_from_urdf, Chain, KinematicsError, Pose, DOF, MOTOMINI_URDF};

/// Names of the skeleton capsules (the links without collision geometry), in the order of the
/// radii [`ArmRadii::skeleton_m`]: the base column, then `arm.link_radii`'s four.
pub const SKELETON_NAMES: [&str; 5] = ["base_column", "shoulder", "upper_arm", "forearm", "wrist_tool"];

/// The skeleton capsules' radii (m), [`SKELETON_NAMES`] order: the override per skeleton name
/// for the links a URDF gives no collision geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmRadii {
    pub skeleton_m: [f64; 5],
}

impl ArmRadii {
    /// The scene's `arm.base_column_radius_m` and `arm.link_radii`.
    pub fn of(arm: &ArmParams) -> ArmRadii {
        ArmRadii::new(arm.link_radii, arm.base_column_radius_m)
    }

    /// `link_radii_m` [shoulder, upper_arm, forearm, wrist_tool] and the column's (m).
    pub fn new(link_radii_m: [f64; 4], base_column_radius_m: f64) -> ArmRadii {
        let [s, u, f, w] = link_radii_m;
        ArmRadii { skeleton_m: [base_column_radius_m, s, u, f, w] }
    }
}

/// A point fixed in one frame of the chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attachment {
    /// 0: the planning frame; k in 1..=DOF: joint k's frame after its rotation
    /// ([`Chain::joint_frames`]`[k - 1]`), moved by joints 1..k.
    pub frame: usize,
    /// The point in that frame (m).
    pub local_m: Vector3<f64>,
}

/// One capsule of the model: its link, its axis ends and its radius (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkCapsule {
    pub link: LinkName,
    pub a: Attachment,
    pub b: Attachment,
    pub radius_m: f64,
}

/// Resolves a mesh `filename` of the URDF to a file.
pub type MeshResolver<'a> = &'a dyn Fn(&str) -> Result<PathBuf, String>;

/// A URDF text and how to find its meshes.
#[derive(Clone, Copy)]
pub struct RobotDescription<'a> {
    pub urdf_xml: &'a str,
    /// Names the URDF in errors (a path, or `robot_description`).
    pub source_name: &'a str,
    pub mesh_path: MeshResolver<'a>,
}

/// The name of the bundled URDF in errors.
pub const BUNDLED_URDF_NAME: &str = "urdf/motomini.urdf";

/// The bundled `urdf/motomini.urdf` (no meshes).
pub fn bundled_description() -> RobotDescription<'static> {
    RobotDescription { urdf_xml: MOTOMINI_URDF, source_name: BUNDLED_URDF_NAME, mesh_path: &plain_mesh_path }
}

/// `file://PATH` and plain paths as they are; a `package://` URI needs a package resolver.
pub fn plain_mesh_path(filename: &str) -> Result<PathBuf, String> {
    if filename.starts_with("package://") {
        return Err("a package:// URI, and no package resolver was given".into());
    }
    Ok(PathBuf::from(filename.strip_prefix("file://").unwrap_or(filename)))
}

/// Why no arm model is built from a URDF.
#[derive(Debug, Error)]
pub enum ArmModelError {
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    #[error(
        "{source_name}: link `{link}`: no <collision> geometry on a moving link (moved by joint `{joint}`), \
         while {with} of its group has: give it a <collision> or remove the group's collision geometry \
         to use the skeleton capsule `{skeleton}` with the scene's arm.link_radii"
    )]
    MissingCollision { source_name: String, link: String, joint: String, with: String, skeleton: String },
    #[error("{source_name}: link `{link}`: collision mesh filename `{filename}`: {message}")]
    Mesh { source_name: String, link: String, filename: String, message: String },
    #[error("{source_name}: link `{link}`: collision geometry {field}: {message}")]
    BadGeometry { source_name: String, link: String, field: &'static str, message: String },
    #[error(
        "{source_name}: link `{link}` has collision geometry but hangs below joint `{joint}` ({kind}), \
         which is not a joint of the chain the arm model drives"
    )]
    UndrivenJoint { source_name: String, link: String, joint: String, kind: String },
    #[error("{source_name}: link `{link}`: the name is longer than {max} bytes")]
    NameTooLong { source_name: String, link: String, max: usize },
    #[error("{source_name}: {count} collision volumes, more than the arm model's {max}")]
    TooManyCapsules { source_name: String, count: usize, max: usize },
}

/// The bundled URDF, parsed once per process (parsing takes ~0.5 ms; a plan a few).
fn bundled_robot() -> Result<&'static urdf_rs::Robot, KinematicsError> {
    static ROBOT: std::sync::OnceLock<Result<urdf_rs::Robot, String>> = std::sync::OnceLock::new();
    ROBOT
        .get_or_init(|| urdf_rs::read_from_string(MOTOMINI_URDF).map_err(|e| e.to_string()))
        .as_ref()
        .map_err(|message| KinematicsError::Read { source_name: BUNDLED_URDF_NAME.into(), message: message.clone() })
}

/// Where a link is: the chain frame it is fixed to (0: planning frame, k: joint k's) and its
/// pose in that frame.
struct Placed {
    frame: usize,
    local: Pose,
}

/// The chain and every capsule of the URDF's arm between the frames ([`super::model::ArmModel`]).
pub(super) fn link_capsules(
    description: &RobotDescription,
    frame: &str,
    tip_frame: &str,
    radii: &ArmRadii,
) -> Result<(Chain, Vec<LinkCapsule>), ArmModelError> {
    let source = description.source_name;
    let parsed;
    let robot = if std::ptr::eq(description.urdf_xml, MOTOMINI_URDF) {
        bundled_robot()?
    } else {
        parsed = urdf_rs::read_from_string(description.urdf_xml)
            .map_err(|e| KinematicsError::Read { source_name: source.to_string(), message: e.to_string() })?;
        &parsed
    };
    let chain = Chain::from_robot(robot, source, frame, tip_frame)?;
    let tree = Tree::new(robot, &chain, frame);
    let mut capsules = skeleton(robot, &chain, &tree, radii, source)?;
    for link in &robot.links {
        if link.collision.is_empty() {
            continue;
        }
        let placed = tree.place(&link.name, source)?;
        let name = link_name(&link.name, source)?;
        for collision in &link.collision {
            let c = bound(description, &link.name, &collision.geometry)?;
            let pose = placed.local * pose_from_urdf(&collision.origin);
            let end = |p: Vector3<f64>| Attachment {
                frame: placed.frame,
                local_m: pose.transform_point(&Point3::from(p)).coords,
            };
            capsules.push(LinkCapsule { link: name, a: end(c.a_m), b: end(c.b_m), radius_m: c.radius_m });
        }
    }
    Ok((chain, capsules))
}

fn link_name(name: &str, source: &str) -> Result<LinkName, ArmModelError> {
    LinkName::new(name).ok_or_else(|| ArmModelError::NameTooLong {
        source_name: source.to_string(),
        link: name.to_string(),
        max: super::link_name::LINK_NAME_MAX_BYTES,
    })
}

/// The URDF tree at q = 0 relative to the planning frame.
struct Tree<'r> {
    parent_joint: HashMap<&'r str, &'r urdf_rs::Joint>,
    chain_joints: [&'r str; DOF],
    frames0: [Pose; DOF],
    /// Inverse of the planning frame's pose from the root.
    root_to_frame: Pose,
}

impl<'r> Tree<'r> {
    fn new(robot: &'r urdf_rs::Robot, chain: &'r Chain, frame: &str) -> Tree<'r> {
        let parent_joint = robot.joints.iter().map(|j| (j.child.link.as_str(), j)).collect();
        let mut tree = Tree {
            parent_joint,
            chain_joints: chain.joint_names(),
            frames0: chain.joint_frames(&crate::kinematics::JointVector::zeros()),
            root_to_frame: Pose::identity(),
        };
        tree.root_to_frame = tree.pose_from_root(frame).0.inverse();
        tree
    }

    /// The link's pose from the root at q = 0 and the moving joints above it (nearest first).
    fn pose_from_root(&self, link: &str) -> (Pose, Vec<&'r urdf_rs::Joint>) {
        let mut pose = Pose::identity();
        let mut moving = Vec::new();
        let mut at = link;
        let mut steps = 0;
        while let Some(joint) = self.parent_joint.get(at) {
            steps += 1;
            if steps > self.parent_joint.len() {
                break; // a cycle: Chain::from_robot has refused such a tree already
            }
            pose = pose_from_urdf(&joint.origin) * pose;
            if !matches!(joint.joint_type, urdf_rs::JointType::Fixed) {
                moving.push(*joint);
            }
            at = joint.parent.link.as_str();
        }
        (pose, moving)
    }

    /// The chain frame `link` is fixed to and its pose there.
    fn place(&self, link: &str, source: &str) -> Result<Placed, ArmModelError> {
        let (pose, moving) = self.pose_from_root(link);
        let in_frame = self.root_to_frame * pose;
        let mut frame = 0;
        for joint in &moving {
            match self.chain_joints.iter().position(|n| *n == joint.name) {
                Some(i) => frame = frame.max(i + 1),
                None => {
                    return Err(ArmModelError::UndrivenJoint {
                        source_name: source.to_string(),
                        link: link.to_string(),
                        joint: joint.name.clone(),
                        kind: joint_kind(&joint.joint_type).to_string(),
                    })
                }
            }
        }
        let local = if frame == 0 { in_frame } else { self.frames0[frame - 1].inverse() * in_frame };
        Ok(Placed { frame, local })
    }

    /// Joint `i`'s origin (0-based), fixed in the frame before it.
    fn origin(&self, i: usize) -> Attachment {
        let o = self.frames0[i].translation.vector;
        if i == 0 {
            Attachment { frame: 0, local_m: o }
        } else {
            Attachment { frame: i, local_m: self.frames0[i - 1].inverse().transform_point(&Point3::from(o)).coords }
        }
    }
}

/// The skeleton capsules of the groups without collision geometry ([`SKELETON_NAMES`] order).
fn skeleton(
    robot: &urdf_rs::Robot,
    chain: &Chain,
    tree: &Tree,
    radii: &ArmRadii,
    source: &str,
) -> Result<Vec<LinkCapsule>, ArmModelError> {
    let joint = |name: &str| robot.joints.iter().find(|j| j.name == name);
    let names = chain.joint_names();
    let child = |i: usize| joint(names[i]).map(|j| j.child.link.clone()).unwrap_or_default();
    let column_link = joint(names[0]).map(|j| j.parent.link.clone()).unwrap_or_default();
    let has_collision = |link: &str| robot.links.iter().any(|l| l.name == link && !l.collision.is_empty());
    // Each group: its links (with the joint that moves each, None for the column's).
    let groups: [Vec<(String, Option<usize>)>; 5] = [
        vec![(column_link.clone(), None)],
        vec![(child(0), Some(0))],
        vec![(child(1), Some(1))],
        vec![(child(2), Some(2))],
        (3..DOF).map(|i| (child(i), Some(i))).collect(),
    ];
    let tip = Attachment {
        frame: DOF,
        local_m: tree.frames0[DOF - 1]
            .inverse()
            .transform_point(&Point3::from(chain.forward(&Default::default()).translation.vector))
            .coords,
    };
    let column_foot = tree.place(&column_link, source)?.local.translation.vector;
    let ends = [
        (Attachment { frame: 0, local_m: column_foot }, tree.origin(1)),
        (tree.origin(0), tree.origin(1)),
        (tree.origin(1), tree.origin(2)),
        (tree.origin(2), tree.origin(3)),
        (tree.origin(3), tip),
    ];
    let mut out = Vec::new();
    for (g, links) in groups.iter().enumerate() {
        let with = links.iter().find(|(l, _)| has_collision(l));
        match with {
            None => out.push(LinkCapsule {
                link: link_name(SKELETON_NAMES[g], source)?,
                a: ends[g].0,
                b: ends[g].1,
                radius_m: radii.skeleton_m[g],
            }),
            Some((with, _)) => {
                if let Some((bare, Some(j))) = links.iter().find(|(l, j)| j.is_some() && !has_collision(l)) {
                    return Err(ArmModelError::MissingCollision {
                        source_name: source.to_string(),
                        link: bare.clone(),
                        joint: names[*j].to_string(),
                        with: format!("link `{with}`"),
                        skeleton: SKELETON_NAMES[g].to_string(),
                    });
                }
            }
        }
    }
    Ok(out)
}

/// The capsule bounding one collision geometry, in its own frame.
fn bound(description: &RobotDescription, link: &str, geometry: &urdf_rs::Geometry) -> Result<Capsule, ArmModelError> {
    let bad = |field: &'static str, message: String| ArmModelError::BadGeometry {
        source_name: description.source_name.to_string(),
        link: link.to_string(),
        field,
        message,
    };
    let size_ok = |v: f64| v.is_finite() && v >= 0.0;
    match geometry {
        urdf_rs::Geometry::Sphere { radius } if size_ok(*radius) => Ok(capsule_fit::sphere(*radius)),
        urdf_rs::Geometry::Sphere { radius } => {
            Err(bad("sphere radius", format!("{radius} is not a finite size >= 0 (m)")))
        }
        urdf_rs::Geometry::Cylinder { radius, length } | urdf_rs::Geometry::Capsule { radius, length }
            if size_ok(*radius) && size_ok(*length) =>
        {
            Ok(capsule_fit::cylinder(*radius, *length))
        }
        urdf_rs::Geometry::Cylinder { radius, length } | urdf_rs::Geometry::Capsule { radius, length } => {
            Err(bad("cylinder radius/length", format!("{radius}/{length} are not finite sizes >= 0 (m)")))
        }
        urdf_rs::Geometry::Box { size } if size.iter().all(|v| size_ok(*v)) => Ok(capsule_fit::cuboid(**size)),
        urdf_rs::Geometry::Box { size } => Err(bad("box size", format!("{:?} are not finite sizes >= 0 (m)", **size))),
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let mesh_error = |message: String| ArmModelError::Mesh {
                source_name: description.source_name.to_string(),
                link: link.to_string(),
                filename: filename.clone(),
                message,
            };
            let scale = scale.as_ref().map(|s| **s).unwrap_or([1.0; 3]);
            if !scale.iter().all(|v| v.is_finite()) {
                return Err(bad("mesh scale", format!("{scale:?} is not finite")));
            }
            let path = (description.mesh_path)(filename).map_err(&mesh_error)?;
            let vertices = read_stl(&path).map_err(&mesh_error)?;
            let points: Vec<Vector3<f64>> = vertices.iter().map(|v| Vector3::from_fn(|i, _| v[i] * scale[i])).collect();
            capsule_fit::points(&points).ok_or_else(|| mesh_error(format!("{}: no vertices", path.display())))
        }
    }
}

/// The vertices (m, the mesh's units) of an STL file, binary or ascii.
pub fn read_stl(path: &Path) -> Result<Vec<[f64; 3]>, String> {
    let is_stl = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("stl"));
    if !is_stl {
        return Err(format!("{}: only STL meshes are read (binary or ascii)", path.display()));
    }
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut reader = std::io::BufReader::new(file);
    let mesh = stl_io::read_stl(&mut reader).map_err(|e| format!("{}: not a readable STL: {e}", path.display()))?;
    Ok(mesh.vertices.iter().map(|v| [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])]).collect())
}
