//! The arm and what it may do, below both the planner and the DIK loop: the MotoMINI's volumes,
//! the obstacles and the scene, and the one test of what the arm can do. It imports
//! `kinematics`, `reference` and `datafile`, nothing above (`core/tests/rooms.rs`).
//!
//! - [`sphere`]: the spherical obstacle, its one check, its distance from a segment;
//! - [`shape`]: every obstacle shape (sphere, box, cylinder, plane) and the one clearance of a
//!   link capsule to any of them;
//! - [`scene`]: the YAML scene (start, goal, spheres, the planners' and the arm's parameters)
//!   with strict validation;
//! - [`model`]: the links as capsules from the URDF frames, their clearance at a configuration
//!   and the bound on how far they move;
//! - [`self_collision`]: the link-volume pairs checked against each other (adjacent, never
//!   and always touching pairs left out, an SRDF's `disable_collisions` too, [`srdf`]) and
//!   their certified distance over a motion;
//! - [`bisection`]: the one certified bisection of a joint motion, for any distance the arm keeps;
//! - [`swept`]: continuous whole-arm clearance of a joint motion, certified without sampling;
//! - [`limits`]: joint velocity and position limits by scaling the whole joint velocity;
//! - [`singularity`]: smallest singular value, variable damping, halt rule;
//! - [`validity`]: what the arm can do (joint ranges in force, singularity, clearance, the tool
//!   line the tracker follows between points), one test for the planner, the feasibility pass,
//!   the guard and the approach;
//! - [`feasibility`]: the whole reference checked before any motion (IK reach, joint limits
//!   along a continuous joint path, the delay the joint speed limits add).

pub mod bisection;
pub mod capsule_fit;
pub mod explain;
pub mod feasibility;
pub mod joint_rules;
pub mod limits;
pub mod link_name;
pub mod link_volumes;
pub mod model;
pub mod scene;
pub mod scene_check;
pub mod self_collision;
pub mod shape;
pub mod shape_file;
pub mod singularity;
pub mod sphere;
pub mod srdf;
pub mod swept;
pub mod validity;

/// The feasibility pass's and the re-timing's test fixture, shared with the integration tests.
#[cfg(test)]
#[path = "../../tests/common/tracker_fixture.rs"]
pub(crate) mod tracker_fixture;
