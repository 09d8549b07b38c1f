//! What one tracker cycle gives and how it fails: the phase, the cycle's command and report, the
//! measured state, the errors and faults.

use super::*;

/// Phase of the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Idle,
    Approach,
    Track,
    Hold,
    Done,
}

/// One cycle's command and diagnostics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cycle {
    /// Commanded joint positions (rad) and velocities (rad/s).
    pub q_rad: JointVector,
    pub qdot_rad_s: JointVector,
    pub status: StatusCode,
    /// Joint that set the velocity scale, if any.
    pub limiting_joint: Option<usize>,
    pub velocity_scale: f64,
    pub min_singular_value: f64,
    pub damping: f64,
    /// Delay in use (s).
    pub latency_s: f64,
    /// Reference time this command aims at (s, from the path start).
    pub reference_time_s: f64,
    /// Whole-arm clearance of the command (m) by the guard; NaN without one.
    pub clearance_m: f64,
}

/// The actual arm against the reference at the measurement's time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measured {
    pub stamp_s: f64,
    /// Reference time of the measurement (s from the path start), None before the clock starts.
    pub reference_time_s: Option<f64>,
    pub desired_position_m: Vector3<f64>,
    /// Desired orientation R_d at that time (base frame): the reference's R_d(t), or the held one.
    pub desired_rotation: Matrix3<f64>,
    pub actual_position_m: Vector3<f64>,
    /// Task error `[p_d - p; e_o(R_d, R)]` (m; rad).
    pub error: Vector6<f64>,
    /// Distance to the goal (m).
    pub goal_distance_m: f64,
}

/// Why the tracker cannot run.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum TrackerError {
    #[error("bad configuration: {0}")]
    Config(#[from] TrackerConfigError),
    #[error("no joint state received yet")]
    NoMeasurement,
    #[error(transparent)]
    Fault(#[from] TrackerFault),
    /// The clearance guard held the arm longer than `collision_halt_timeout_s`.
    #[error(transparent)]
    Collision(#[from] CollisionHold),
    /// The measured arm came within the margin ([`Guard::contact`](crate::dik::guard::Guard::contact)).
    #[error("{0}")]
    Contact(Box<Contact>),
}

/// A fault of the run: the arm, the driver or the solver does not do what the loop needs.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum TrackerFault {
    /// The start position (rad) is outside the chain's joint limits.
    #[error("the arm is outside its joint limits at {q_rad:?}")]
    OutsideLimits { q_rad: [f64; DOF] },
    /// The arm was `deviation_rad` (largest joint) from where it was commanded to be, for
    /// `cycles` cycles in a row (`max_deviation_rad` = `limit_rad`).
    #[error("the arm does not follow the commands: {deviation_rad:.3} rad from where it was commanded to be, for {cycles} cycles (limit {limit_rad} rad): is the driver executing the stream?")]
    NotFollowing { deviation_rad: f64, cycles: usize, limit_rad: f64 },
    /// The damped least-squares step could not be computed.
    #[error("DLS step failed: {0}")]
    Dls(#[source] DlsError),
    /// The arm was not within the start tolerance (m, rad) `timeout_s` after the approach began;
    /// it was `distance_m`, `angle_rad` away.
    #[error(
        "the arm did not reach the path's start within {timeout_s} s: {:.2} mm, {angle_rad:.4} rad away (tolerance {} mm, {tolerance_rad} rad)",
        .distance_m * 1e3,
        .tolerance_m * 1e3
    )]
    StartNotReached { timeout_s: f64, distance_m: f64, angle_rad: f64, tolerance_m: f64, tolerance_rad: f64 },
    /// The goal was not settled within the goal tolerance (m, rad) `late_s` after the planned
    /// arrival; the arm was `distance_m`, `angle_rad` away.
    #[error(
        "goal not reached {late_s:.1} s after the planned arrival: {:.2} mm, {angle_rad:.4} rad away (tolerance {} mm, {tolerance_rad} rad)",
        .distance_m * 1e3,
        .tolerance_m * 1e3
    )]
    GoalNotReached { late_s: f64, distance_m: f64, angle_rad: f64, tolerance_m: f64, tolerance_rad: f64 },
}

/// The clearance guard held the arm `held_s` (longer than `~collision_halt_timeout_s`,
/// `timeout_s`); `step` is its verdict on the last command.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("held {held_s:.1} s by the clearance guard (~collision_halt_timeout_s {timeout_s} s): {step}")]
pub struct CollisionHold {
    pub held_s: f64,
    pub timeout_s: f64,
    pub step: Box<GuardStep>,
}
