//! Smooth Trajectory Generation (paper Fig. 1, section IV.D): closed-loop differential inverse
//! kinematics with a damped least-squares Jacobian inverse, as plain library code. What the arm
//! can do (limits, singularities, validity, feasibility) is the `arm` room's; the approach to
//! a path's start is planned by `planner::approach`.
//!
//! - [`law`]: the control law: task error and velocity (eqs. 19, 21, 22, 23), the per-cycle
//!   tracker combining it with the limits, the singularity rule, the guard and the latency
//!   estimate (Smith prediction);
//! - [`modes`]: the run modes: the streaming session and the MotoROS streaming rules, the
//!   two `joint_path_command` modes (one trajectory computed ahead; one awaited move a
//!   data-file point), the driver feedback and the rules that stop the arm, the status codes,
//!   the figures of a run;
//! - [`checks`]: the checks before motion: the preflight's one verdict (degenerate path,
//!   reach, joint speeds, clearance) and the re-timing where the joint speed limits ask for it;
//! - [`guard`]: the online whole-arm clearance guard (slow near obstacles, halt before the
//!   margin) and its live obstacle input (the `obstacles` topic's markers).

pub mod checks;
pub mod guard;
pub mod law;
pub mod modes;

pub use law::task::{Gains, Preset};
pub use law::tracker::{
    CollisionHold, LatencyMode, Measured, Tracker, TrackerConfig, TrackerConfigError, TrackerError, TrackerFault,
};
pub use modes::session::{OnFault, SessionConfig, StreamingSession};
pub use modes::status::StatusCode;
