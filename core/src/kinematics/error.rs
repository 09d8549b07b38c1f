use thiserror::Error;

/// Why a kinematic chain could not be built from a URDF.
#[derive(Debug, Error)]
pub enum KinematicsError {
    #[error("{source_name}: cannot read the URDF: {message}")]
    Read { source_name: String, message: String },

    #[error("{source_name}: frame `{frame}` is not a link of the URDF (links: {links})")]
    UnknownFrame { source_name: String, frame: String, links: String },

    #[error("{source_name}: no chain of joints connects `{base}` to `{tip}` (is a joint missing?)")]
    NoPath { source_name: String, base: String, tip: String },

    #[error(
        "{source_name}: joint `{joint}` ({kind}) lies between base frame `{base}` and the tree root; \
         only fixed joints may lie there"
    )]
    MovingJointAboveBase { source_name: String, joint: String, kind: String, base: String },

    #[error(
        "{source_name}: joint `{joint}` is of type {kind}; the chain supports revolute joints \
         (with limits) and fixed joints only"
    )]
    UnsupportedJoint { source_name: String, joint: String, kind: String },

    #[error(
        "{source_name}: the chain from `{base}` to `{tip}` has {found} revolute joints ({names}); \
         expected 6"
    )]
    WrongJointCount { source_name: String, base: String, tip: String, found: usize, names: String },

    #[error("{source_name}: joint `{joint}`: {problem}")]
    BadJoint { source_name: String, joint: String, problem: JointProblem },
}

/// What is wrong with a revolute joint of the URDF (the message starts with the field).
#[derive(Clone, Copy, Debug, PartialEq, Error)]
pub enum JointProblem {
    /// `axis xyz` is not finite or has no length.
    #[error("axis: {0:?} is not a usable direction")]
    Axis([f64; 3]),
    /// `limit lower/upper` (rad) are not finite or not lower < upper.
    #[error("limit lower/upper: [{lower}, {upper}] is not a finite interval with lower < upper")]
    Limits { lower: f64, upper: f64 },
    /// `limit velocity` (rad/s) is not finite and > 0.
    #[error("limit velocity: {0} is not a positive finite speed (rad/s)")]
    Velocity(f64),
}
