//! The arm model of the user's robot description, the ROS side: the URDF text from a parameter
//! (the trajectory node's `robot_description`) or a file (`apf_plan --robot-description`),
//! `package://PKG/...` mesh URIs resolved on ROS_PACKAGE_PATH (the folder `PKG` holding a
//! `package.xml` under one of its entries, as `rospack find` searches), and the core's
//! [`ArmModel::from_description`] on it: the one arm model the guard, the preflight and the
//! planners check.

use std::path::{Path, PathBuf};

use motomini_dik::arm::link_volumes::{plain_mesh_path, RobotDescription};
use motomini_dik::arm::model::{ArmModel, ArmRadii};

use super::params::param;

/// The file of `uri`: `package://PKG/REST` as `<PKG's folder>/REST` with the package found on
/// ROS_PACKAGE_PATH, `file://` and plain paths as they are.
pub fn package_mesh_path(uri: &str) -> Result<PathBuf, String> {
    let Some(rest) = uri.strip_prefix("package://") else { return plain_mesh_path(uri) };
    let (package, inside) = rest.split_once('/').ok_or_else(|| format!("`{uri}` names no file inside the package"))?;
    let roots = std::env::var("ROS_PACKAGE_PATH").unwrap_or_default();
    roots
        .split(':')
        .filter(|r| !r.is_empty())
        .find_map(|root| find_package(Path::new(root), package, 3))
        .map(|dir| dir.join(inside))
        .ok_or_else(|| format!("package `{package}` is not on ROS_PACKAGE_PATH ({roots:?})"))
}

/// The folder named `package` holding a package.xml at most `depth` levels below `root`.
fn find_package(root: &Path, package: &str, depth: usize) -> Option<PathBuf> {
    if root.file_name().is_some_and(|n| n == package) && root.join("package.xml").is_file() {
        return Some(root.to_path_buf());
    }
    if depth == 0 {
        return None;
    }
    std::fs::read_dir(root)
        .ok()?
        .filter_map(Result::ok)
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .find_map(|e| find_package(&e.path(), package, depth - 1))
}

/// The arm model of URDF text `xml` (`source_name` names it in errors) from `frame` to `tip`.
pub fn arm_model_from_urdf(
    xml: &str,
    source_name: &str,
    frame: &str,
    tip: &str,
    radii: &ArmRadii,
) -> Result<ArmModel, String> {
    let description = RobotDescription { urdf_xml: xml, source_name, mesh_path: &package_mesh_path };
    ArmModel::from_description(&description, frame, tip, radii).map_err(|e| e.to_string())
}

/// The arm model of the URDF file `path`.
pub fn arm_model_from_file(path: &Path, frame: &str, tip: &str, radii: &ArmRadii) -> Result<ArmModel, String> {
    let xml = std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read the URDF: {e}", path.display()))?;
    arm_model_from_urdf(&xml, &path.display().to_string(), frame, tip, radii)
}

/// The arm model of the URDF in parameter `name` (as [`super::params::robot_chain`] reads it),
/// from `frame` to `tip`; the bundled MotoMINI when the parameter is not set.
pub fn arm_model_from_param(name: &str, frame: &str, tip: &str, radii: &ArmRadii) -> Result<ArmModel, String> {
    let xml = param::<String>(
        name,
        "string (URDF XML)",
        "unset: the bundled urdf/motomini.urdf",
        "the robot's URDF: joint limits, kinematics and collision geometry",
    )
    .map_err(|e| format!("parameter {name}: set, but not a string: {e}"))?;
    let model = match xml {
        Some(xml) => {
            arm_model_from_urdf(&xml, name, frame, tip, radii).map_err(|e| format!("parameter {name}: {e}"))?
        }
        None => {
            let bundled = motomini_dik::arm::link_volumes::bundled_description();
            ArmModel::from_description(&bundled, frame, tip, radii).map_err(|e| e.to_string())?
        }
    };
    // MoveIt's convention: the SRDF beside the URDF, `<name>_semantic`; its disable_collisions
    // are left out of the self-collision check.
    let semantic = format!("{name}_semantic");
    let srdf = param::<String>(
        &semantic,
        "string (SRDF XML)",
        "unset: every non-adjacent link pair the sampling does not exclude is checked",
        "the robot's SRDF: its disable_collisions pairs are not checked for self-collision",
    )
    .map_err(|e| format!("parameter {semantic}: set, but not a string: {e}"))?;
    match srdf {
        Some(text) => {
            let disabled = motomini_dik::arm::srdf::parse(&text, &semantic).map_err(|e| e.to_string())?;
            Ok(model.with_disabled_collisions(&disabled))
        }
        None => Ok(model),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_uris_are_found_on_the_package_path() {
        let root = std::env::temp_dir().join(format!("motomini_dik_pkg_{}", std::process::id()));
        let pkg = root.join("src").join("my_tools");
        std::fs::create_dir_all(pkg.join("meshes")).unwrap();
        std::fs::write(pkg.join("package.xml"), "<package/>").unwrap();
        std::env::set_var("ROS_PACKAGE_PATH", format!("/nonexistent:{}", root.display()));
        assert_eq!(package_mesh_path("package://my_tools/meshes/a.stl").unwrap(), pkg.join("meshes/a.stl"));
        let e = package_mesh_path("package://other/meshes/a.stl").unwrap_err();
        assert!(e.starts_with("package `other` is not on ROS_PACKAGE_PATH"), "{e}");
        assert_eq!(package_mesh_path("file:///x/y.stl").unwrap(), PathBuf::from("/x/y.stl"));
        std::fs::remove_dir_all(&root).ok();
    }
}
