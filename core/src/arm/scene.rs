//! The planning scene: start, goal, spherical obstacles, other obstacle shapes (`shapes`: boxes,
//! cylinders, planes, [`super::shape_file`]) and the parameters of both planners, read from a
//! YAML file (`config/paper_scene.yaml`) with strict validation.
//!
//! Every key is checked: unknown or misspelled keys, wrong types, non-finite numbers and
//! impossible values are errors that name the key (`obstacles[1].radius`, `modified.beta[2]`).
//! A key left out takes the default documented on its field, except `start`, `goal` and
//! `obstacles`, which are required. `frame` must be a frame of the arm from which a chain of
//! joints reaches `tool0` (the planner's arm checks and the trajectory node need one), and no
//! coordinate or radius may exceed [`super::sphere::MAX_COORDINATE_M`] (a 1e300 start is a typo, not a
//! workspace).

use std::path::Path;

use nalgebra::Vector3;
use serde::Deserialize;

use super::scene_check::Checker;
pub use super::scene_check::SceneError;
use super::shape::Obstacle;
use super::shape_file::RawShape;
use super::sphere::Sphere;
use crate::kinematics::{Chain, DEFAULT_TIP_FRAME, MOTOMINI_URDF};

/// Parameters of the traditional (Khatib) planner: eqs. (1), (3), (6), (8), (9), (12).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TraditionalParams {
    /// Size d0 of the repulsive region (m), eq. (6). Default 0.01 (paper §V.B).
    pub d0: f64,
    /// End-effector thickness r_thick (m), eq. (9). Default 0.0005.
    pub r_thick: f64,
    /// Attractive gain k_att (1/s), eq. (1). Default 0.07.
    pub k_att: f64,
    /// Repulsive gain k_rep, eq. (6). Default 1e-7.
    pub k_rep: f64,
    /// Constant step λ (s), eq. (12). Default 0.05.
    pub lambda: f64,
}

impl Default for TraditionalParams {
    fn default() -> Self {
        TraditionalParams { d0: 0.01, r_thick: 0.0005, k_att: 0.07, k_rep: 1e-7, lambda: 0.05 }
    }
}

/// Parameters of the modified planner: eqs. (2), (3), (7)-(11), adaptive step (13).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModifiedParams {
    /// Width d0 of the Gaussian repulsive field (m), eq. (7). Default 0.01.
    pub d0: f64,
    /// End-effector thickness r_thick (m), eq. (9). Default 0.005.
    pub r_thick: f64,
    /// Attractive gain k_att, eq. (2). Default 0.08.
    pub k_att: f64,
    /// Repulsive gain k_rep, eq. (7). Default 1e-3.
    pub k_rep: f64,
    /// Exponent α of the attractive field (1/m), eq. (2). Default 0.55.
    pub alpha: f64,
    /// Safety shell d1 (m): no step takes the end-effector's surface distance (eq. 9) below
    /// d1; a step that would is slid along the shell instead. Default 0.005.
    pub d1: f64,
    /// β1 (s), β2 (s/m), β3 (s/m) of eq. (13): λ = β1 + β2 d(p, goal) + β3 d(p, nearest obstacle).
    /// Default [0.02, 0.0, 2.0] (README "Planning (APF)" explains the choice).
    pub beta: [f64; 3],
}

impl Default for ModifiedParams {
    fn default() -> Self {
        ModifiedParams {
            d0: 0.01,
            r_thick: 0.005,
            k_att: 0.08,
            k_rep: 1e-3,
            alpha: 0.55,
            d1: 0.005,
            beta: DEFAULT_BETA,
        }
    }
}

/// Default β1..β3 of eq. (13).
pub const DEFAULT_BETA: [f64; 3] = [0.02, 0.0, 2.0];

/// Default clearance every link keeps from every sphere (m): `arm.min_clearance_m`.
pub const DEFAULT_MIN_CLEARANCE_M: f64 = 0.005;

/// Default radius of the base column (m), `arm.base_column_radius_m`: the `base_link`
/// cylinder of `urdf/motomini.urdf` (radius 0.055 m, from the table up to joint 1).
pub const DEFAULT_BASE_COLUMN_RADIUS_M: f64 = 0.055;

/// Largest admissible `arm.tool_tilt_max_deg` (deg).
pub const TOOL_TILT_MAX_DEG_LIMIT: f64 = 90.0;

/// Whether the tool may turn about its own axis along a whole-arm path (`arm.tool_yaw`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ToolYaw {
    /// The tool keeps the yaw of `arm.tool_rpy` (default).
    #[default]
    Fixed,
    /// The tool may turn about its axis (its z axis) along the path.
    Free,
}

/// The arm in the scene: capsule radii for the whole-arm clearance, the tool orientation and
/// the whole-arm planner's constraints (`planner::whole_arm`, `apf_plan --whole-arm`).
///
/// Capsules run between the joint-frame origins of the URDF chain: shoulder (joint 1 to
/// joint 2), upper arm (joint 2 to joint 3), forearm (joint 3 to the wrist centre, joint 4)
/// and wrist + tool (wrist centre to the tool tip `tool0`); the base column below them.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmParams {
    /// Capsule radii [shoulder, upper_arm, forearm, wrist_tool] (m). Default
    /// [0.035, 0.025, 0.02, 0.005] (URDF visuals; the tool's radius is the modified r_thick).
    pub link_radii: [f64; 4],
    /// Radius of the base column capsule (m), >= 0. Default [`DEFAULT_BASE_COLUMN_RADIUS_M`].
    pub base_column_radius_m: f64,
    /// Tool orientation along the path as fixed-axis roll, pitch, yaw (rad) in the planning
    /// frame. Default [π, 0, 0]: the tool's z axis points straight down.
    pub tool_rpy: [f64; 3],
    /// Clearance every link, the base column included, keeps from every sphere on a whole-arm
    /// path (m), >= 0; the online guard of the trajectory node halts at it. Default
    /// [`DEFAULT_MIN_CLEARANCE_M`] (5 mm).
    pub min_clearance_m: f64,
    /// Largest tilt of the tool axis from `tool_rpy` along a whole-arm path (deg), in
    /// [0, [`TOOL_TILT_MAX_DEG_LIMIT`]]. Default 0: the orientation is fixed. Start and goal keep
    /// `tool_rpy`.
    pub tool_tilt_max_deg: f64,
    /// `fixed` (default) or `free`: the tool may turn about its own axis along the path.
    pub tool_yaw: ToolYaw,
}

impl Default for ArmParams {
    fn default() -> Self {
        ArmParams {
            link_radii: [0.035, 0.025, 0.02, 0.005],
            base_column_radius_m: DEFAULT_BASE_COLUMN_RADIUS_M,
            tool_rpy: [std::f64::consts::PI, 0.0, 0.0],
            min_clearance_m: DEFAULT_MIN_CLEARANCE_M,
            tool_tilt_max_deg: 0.0,
            tool_yaw: ToolYaw::Fixed,
        }
    }
}

/// A validated planning scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Planning frame (the URDF frame the coordinates are in). Default `base`.
    pub frame: String,
    /// Start position of the end-effector (m).
    pub start_m: Vector3<f64>,
    /// Goal position of the end-effector (m).
    pub goal_m: Vector3<f64>,
    pub obstacles: Vec<Sphere>,
    /// The other obstacles (`shapes`, optional): boxes, cylinders and planes, each named by its
    /// `id`. The whole-arm checks keep the arm from them; the paper's APF planners take spheres only.
    pub shapes: Vec<Obstacle>,
    /// The planners stop when d(p, goal) <= goal_tolerance (m). Default 0.000585 m: the
    /// tolerance at which the traditional attraction, a contraction by (1 - λ k_att) per step,
    /// needs the paper's 1829 iterations at λ = 0.05 (Table II).
    pub goal_tolerance_m: f64,
    /// Iteration limit of either planner. Default 5000.
    pub max_iterations: usize,
    pub traditional: TraditionalParams,
    pub modified: ModifiedParams,
    pub arm: ArmParams,
}

/// Default goal tolerance (m); see [`Scene::goal_tolerance_m`].
pub const DEFAULT_GOAL_TOLERANCE_M: f64 = 0.000585;
/// Default iteration limit.
pub const DEFAULT_MAX_ITERATIONS: usize = 5000;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    center: [f64; 3],
    radius: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    #[serde(default = "default_frame")]
    frame: String,
    start: [f64; 3],
    goal: [f64; 3],
    obstacles: Vec<RawObstacle>,
    #[serde(default)]
    shapes: Vec<RawShape>,
    #[serde(default = "default_goal_tolerance")]
    goal_tolerance: f64,
    #[serde(default = "default_max_iterations")]
    max_iterations: usize,
    #[serde(default)]
    traditional: TraditionalParams,
    #[serde(default)]
    modified: ModifiedParams,
    #[serde(default)]
    arm: ArmParams,
}

fn default_frame() -> String {
    "base".into()
}
fn default_goal_tolerance() -> f64 {
    DEFAULT_GOAL_TOLERANCE_M
}
fn default_max_iterations() -> usize {
    DEFAULT_MAX_ITERATIONS
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn read(path: impl AsRef<Path>) -> Result<Scene, SceneError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|e| SceneError::Io { file: file.clone(), message: e.to_string() })?;
        Scene::parse(&text, &file)
    }

    /// Parses and validates scene YAML; `file` names the source in errors. A UTF-8 byte order
    /// mark at the start (some Windows editors write one) is skipped.
    pub fn parse(text: &str, file: &str) -> Result<Scene, SceneError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let raw: RawScene = serde_yaml::from_str(text)
            .map_err(|e| SceneError::Syntax { file: file.to_string(), message: e.to_string() })?;
        let c = Checker { file };
        c.frame(&raw.frame)?;
        let start_m = c.vector("start", raw.start)?;
        let goal_m = c.vector("goal", raw.goal)?;
        let obstacles = c.obstacles(&raw.obstacles)?;
        let shapes = c.shapes(&raw.shapes)?;
        let goal_tolerance_m = c.positive("goal_tolerance", raw.goal_tolerance)?;
        if raw.max_iterations == 0 {
            return Err(c.err("max_iterations", "must be >= 1"));
        }
        c.traditional(&raw.traditional)?;
        c.modified(&raw.modified)?;
        c.arm(&raw.arm)?;
        // Start and goal must be outside every obstacle, with the larger end-effector thickness.
        let r_thick = raw.traditional.r_thick.max(raw.modified.r_thick);
        c.ends_outside(&obstacles, &start_m, &goal_m, r_thick)?;
        c.ends_outside_shapes(&shapes, &start_m, &goal_m, r_thick)?;
        if (goal_m - start_m).norm() <= goal_tolerance_m {
            return Err(c.err("goal", "is within goal_tolerance of start: nothing to plan"));
        }
        Ok(Scene {
            frame: raw.frame,
            start_m,
            goal_m,
            obstacles,
            shapes,
            goal_tolerance_m,
            max_iterations: raw.max_iterations,
            traditional: raw.traditional,
            modified: raw.modified,
            arm: raw.arm,
        })
    }
}

impl Scene {
    /// `Ok` when every obstacle is a sphere (`shapes` empty): the paper's APF planners keep the
    /// end-effector from spheres only, so a scene with boxes, cylinders or planes is refused for
    /// them (key `shapes`, `file` naming the scene), pointing to the whole-arm planner.
    pub fn check_spheres_only(&self, file: &str) -> Result<(), SceneError> {
        if self.shapes.is_empty() {
            return Ok(());
        }
        let names = self.shapes.iter().map(|o| o.name().to_string()).collect::<Vec<_>>().join(", ");
        Err(SceneError::Invalid {
            file: file.to_string(),
            key: "shapes".into(),
            message: format!(
                "{names}: the paper's APF planners keep the end-effector from spheres only; plan this scene with `--whole-arm`, which keeps every link from every shape"
            ),
        })
    }
}

impl Checker<'_> {
    /// `frame` names a frame of the arm with a chain of joints from it to the tool.
    fn frame(&self, frame: &str) -> Result<(), SceneError> {
        if frame.trim().is_empty() {
            return Err(self.err("frame", "must name a URDF frame"));
        }
        if let Err(e) = Chain::from_urdf_str(MOTOMINI_URDF, "urdf/motomini.urdf", frame, DEFAULT_TIP_FRAME) {
            return Err(self.err(
                "frame",
                format!("`{}` is not a frame of the arm the path is planned for: no chain of joints from it to `{DEFAULT_TIP_FRAME}` ({e})", frame),
            ));
        }
        Ok(())
    }

    /// The spheres: finite centres in the workspace, positive radii.
    fn obstacles(&self, raw: &[RawObstacle]) -> Result<Vec<Sphere>, SceneError> {
        let mut obstacles = Vec::with_capacity(raw.len());
        for (i, o) in raw.iter().enumerate() {
            obstacles.push(self.sphere(i, o.center, o.radius)?);
        }
        Ok(obstacles)
    }

    /// The traditional planner's keys; λ k_att < 1 (eq. 12 does not overshoot).
    fn traditional(&self, t: &TraditionalParams) -> Result<(), SceneError> {
        self.positive("traditional.d0", t.d0)?;
        self.non_negative("traditional.r_thick", t.r_thick)?;
        self.positive("traditional.k_att", t.k_att)?;
        self.non_negative("traditional.k_rep", t.k_rep)?;
        self.positive("traditional.lambda", t.lambda)?;
        if t.lambda * t.k_att >= 1.0 {
            return Err(self.err(
                "traditional.lambda",
                format!("λ k_att = {} must be < 1 (eq. 12 would overshoot the goal)", t.lambda * t.k_att),
            ));
        }
        Ok(())
    }

    /// The modified planner's keys; at least one β > 0.
    fn modified(&self, m: &ModifiedParams) -> Result<(), SceneError> {
        self.positive("modified.d0", m.d0)?;
        self.non_negative("modified.r_thick", m.r_thick)?;
        self.positive("modified.k_att", m.k_att)?;
        self.non_negative("modified.k_rep", m.k_rep)?;
        self.finite("modified.alpha", m.alpha)?;
        self.non_negative("modified.d1", m.d1)?;
        for (i, b) in m.beta.iter().enumerate() {
            self.non_negative(&format!("modified.beta[{i}]"), *b)?;
        }
        if m.beta.iter().all(|b| *b == 0.0) {
            return Err(self.err("modified.beta", "at least one β must be > 0 (λ would be 0)"));
        }
        Ok(())
    }

    /// The arm's keys: link radii, tool orientation and tilt, base column, clearance.
    fn arm(&self, arm: &ArmParams) -> Result<(), SceneError> {
        for (i, r) in arm.link_radii.iter().enumerate() {
            self.non_negative(&format!("arm.link_radii[{i}]"), *r)?;
        }
        for (i, a) in arm.tool_rpy.iter().enumerate() {
            self.finite(&format!("arm.tool_rpy[{i}]"), *a)?;
        }
        self.non_negative("arm.base_column_radius_m", arm.base_column_radius_m)?;
        self.coordinate("arm.base_column_radius_m", arm.base_column_radius_m)?;
        self.non_negative("arm.min_clearance_m", arm.min_clearance_m)?;
        self.coordinate("arm.min_clearance_m", arm.min_clearance_m)?;
        let tilt = self.finite("arm.tool_tilt_max_deg", arm.tool_tilt_max_deg)?;
        if !(0.0..=TOOL_TILT_MAX_DEG_LIMIT).contains(&tilt) {
            return Err(self.err(
                "arm.tool_tilt_max_deg",
                format!("{tilt} is out of range: the tilt of the tool axis must be within [0, {TOOL_TILT_MAX_DEG_LIMIT}] degrees"),
            ));
        }
        Ok(())
    }

    /// Start and goal outside every obstacle by the end-effector thickness `r_thick`.
    fn ends_outside(
        &self,
        obstacles: &[Sphere],
        start_m: &Vector3<f64>,
        goal_m: &Vector3<f64>,
        r_thick: f64,
    ) -> Result<(), SceneError> {
        for (i, o) in obstacles.iter().enumerate() {
            for (key, p) in [("start", start_m), ("goal", goal_m)] {
                let d = (p - o.center_m).norm() - o.radius_m - r_thick;
                if d <= 0.0 {
                    return Err(self.err(
                        key,
                        format!("is inside obstacles[{i}] (surface distance {:.4} m with r_thick {r_thick} m)", d),
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str =
        "start: [0.2, 0.1, 0.0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: [{center: [0.15, 0.0, 0.0], radius: 0.02}]\n";

    fn err(text: &str) -> String {
        Scene::parse(text, "s.yaml").unwrap_err().to_string()
    }

    #[test]
    fn a_leading_byte_order_mark_is_skipped() {
        let with_bom = format!("\u{feff}{MINIMAL}");
        assert_eq!(Scene::parse(&with_bom, "s.yaml").unwrap().frame, Scene::parse(MINIMAL, "s.yaml").unwrap().frame);
    }

    #[test]
    fn minimal_scene_takes_documented_defaults() {
        let s = Scene::parse(MINIMAL, "s.yaml").unwrap();
        assert_eq!(s.frame, "base");
        assert_eq!(s.goal_tolerance_m, DEFAULT_GOAL_TOLERANCE_M);
        assert_eq!(s.max_iterations, DEFAULT_MAX_ITERATIONS);
        assert_eq!(s.traditional, TraditionalParams::default());
        assert_eq!(s.modified, ModifiedParams::default());
        assert_eq!(s.obstacles.len(), 1);
    }

    #[test]
    fn required_keys_are_required() {
        assert!(err("goal: [0,0,0]\nobstacles: []\n").contains("missing field `start`"));
        assert!(err("start: [0,0,0]\nobstacles: []\n").contains("missing field `goal`"));
        assert!(err("start: [0,0,0]\ngoal: [1,0,0]\n").contains("missing field `obstacles`"));
    }

    #[test]
    fn unknown_and_misspelled_keys_are_errors() {
        let e = err(&format!("{MINIMAL}goal_tolerence: 0.001\n"));
        assert!(e.contains("unknown field `goal_tolerence`"), "{e}");
        let e = err(&format!("{MINIMAL}modified: {{katt: 0.1}}\n"));
        assert!(e.contains("modified") && e.contains("unknown field `katt`"), "{e}");
        let e = err("start: [0.2, 0.1, 0.0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: [{center: [0.15, 0, 0], radius: 0.02, colour: red}]\n");
        assert!(e.contains("obstacles[0]") && e.contains("unknown field `colour`"), "{e}");
    }

    #[test]
    fn wrong_types_name_the_key() {
        let e = err(&format!("{MINIMAL}traditional: {{lambda: fast}}\n"));
        assert!(e.contains("traditional.lambda"), "{e}");
        let e = err("start: [0.2, 0.1]\ngoal: [0.1, -0.2, -0.1]\nobstacles: []\n");
        assert!(e.contains("start"), "{e}");
    }

    #[test]
    fn non_finite_and_impossible_values_name_the_key() {
        assert_eq!(
            err(&format!("{MINIMAL}goal_tolerance: .nan\n")),
            "s.yaml: key `goal_tolerance`: NaN is not a finite number"
        );
        let e = err(
            "start: [0.2, 0.1, 0.0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: [{center: [0.15, 0, 0], radius: -0.02}]\n",
        );
        assert_eq!(e, "s.yaml: key `obstacles[0].radius`: -0.02 must be > 0");
        let e = err("start: [0.2, 0.1, 0.0]\ngoal: [0.1, -0.2, .inf]\nobstacles: []\n");
        assert!(e.contains("key `goal[2]`"), "{e}");
        let e = err(&format!("{MINIMAL}modified: {{beta: [0.1, -1, 0]}}\n"));
        assert!(e.contains("key `modified.beta[1]`"), "{e}");
        let e = err(&format!("{MINIMAL}traditional: {{lambda: 20}}\n"));
        assert!(e.contains("key `traditional.lambda`"), "{e}");
    }

    #[test]
    fn a_frame_not_of_the_arm_is_the_frame_key() {
        let e = err(&format!("{MINIMAL}frame: tool0\n"));
        assert!(e.starts_with("s.yaml: key `frame`: `tool0` is not a frame of the arm"), "{e}");
        let e = err(&format!("{MINIMAL}frame: world\n"));
        assert!(e.starts_with("s.yaml: key `frame`: `world`"), "{e}");
        assert_eq!(Scene::parse(&format!("{MINIMAL}frame: base_link\n"), "s.yaml").unwrap().frame, "base_link");
    }

    #[test]
    fn absurd_coordinates_name_the_key() {
        let e = err("start: [1e300, 0, 0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: []\n");
        assert!(e.starts_with("s.yaml: key `start[0]`: 1e300 m is beyond 10 m"), "{e}");
        let e = err("start: [.nan, 0, 0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: []\n");
        assert_eq!(e, "s.yaml: key `start[0]`: NaN is not a finite number");
        let e = err(
            "start: [0.2, 0.1, 0.0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: [{center: [0.15, 0, -1e12], radius: 0.02}]\n",
        );
        assert!(e.contains("key `obstacles[0].center[2]`"), "{e}");
        let e = err("start: [0.2, 0.1, 0.0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: [{center: [5, 5, 5], radius: 1e9}]\n");
        assert!(e.contains("key `obstacles[0].radius`"), "{e}");
    }

    #[test]
    fn start_or_goal_inside_an_obstacle_is_an_error() {
        let e = err("start: [0.15, 0.0, 0.0]\ngoal: [0.1, -0.2, -0.1]\nobstacles: [{center: [0.15, 0.0, 0.01], radius: 0.02}]\n");
        assert!(e.starts_with("s.yaml: key `start`: is inside obstacles[0]"), "{e}");
        let e = err(
            "start: [0.3, 0.0, 0.0]\ngoal: [0.15, 0.0, 0.0]\nobstacles: [{center: [0.15, 0.0, 0.01], radius: 0.02}]\n",
        );
        assert!(e.starts_with("s.yaml: key `goal`: is inside obstacles[0]"), "{e}");
    }
}
