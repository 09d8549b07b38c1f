//! The online whole-arm clearance guard (issue 11, item 4): every cycle, between the last
//! commanded joint vector `q_prev` and the tracker's next command `q_next`, decide what is
//! sent so that no link, the base column included, ever comes within the margin of a sphere
//! (the scene's obstacles plus a live set from the `obstacles` topic), MoveIt Servo style
//! (slow down near obstacles, halt before a collision) but without stopping an arm that
//! merely grazes along an obstacle at a constant clearance.
//!
//! "The arm can be here / can move here" is [`crate::arm::validity`]'s one test, held by the guard
//! ([`Guard::validity`]): its clearance ([`Validity::clearance`]: every capsule of the arm model, the
//! base column and the tool included, against every sphere), its margin ([`Validity::margin_m`], the scene's
//! `arm.min_clearance_m`) and its swept check between two commands
//! ([`Validity::check_motion_clearance`]: a certified lower bound over the joint-space segment,
//! no sampling). The joint ranges and the singularity threshold of the same test are the
//! tracker's own (the joint limiter and the loop's halt), which the guard does not repeat.
//!
//! # The rules ([`Guard::check`])
//! With `c(q)` the arm's smallest clearance, `m` the margin ([`GuardConfig::margin_m`]),
//! `d` the slow distance ([`GuardConfig::slow_distance_m`]), `T` the approach time
//! ([`GuardConfig::approach_time_s`]), `Δt` the cycle period and `c_p = c(q_prev)`:
//!
//! 1. **Approach limit (slowing).** Only the *decrease* of the clearance over the cycle is
//!    limited, to `D`:
//!    - below the slow distance, `D = (c_p - f) (1 - e^(-Δt/T))`, with the floor
//!      `f = m + APPROACH_RESERVE_M`: the approach speed is at most `(c_p - f) / T` (the brief's
//!      `(c_p - m) / T`, discretised exactly), so the clearance can at most decay exponentially
//!      towards the floor, never reach it;
//!    - at or above the slow distance there is no limit down to it and the same rule below it:
//!      `D = (c_p - d) + (d - f) (1 - e^(-Δt/T))` (a step that starts above the band cannot
//!      jump deep into it; with `d = m` the slowing is off and a step may go down to the floor);
//!    - below the floor `D = 0`.
//!
//!    If `c_p - c(q_next) <= D` the step is sent whole (moving away, or grazing at a constant
//!    clearance, is never slowed). Otherwise the step is scaled by the largest `s` in [0, 1]
//!    found (linear guess, then bisection on `[0, guess]`) with `c_p - c(q_prev + s Δq) <= D`:
//!    the same factor for all joints, the direction kept. A scale below [`HALT_SCALE`] is a
//!    halt ([`HaltReason::ApproachLimit`]). The limit is on the clearance at the commanded
//!    points; the margin (rule 2) is on the whole motion between them.
//! 2. **Halt (certification).** The possibly scaled segment `q_prev -> q_cmd` must be certified
//!    by [`Validity::check_motion_clearance`] at the margin. If it is not, the guard commands `q_prev` (zero
//!    velocity) and reports the link, the obstacle and the clearance
//!    ([`HaltReason::Collision`]). So the arm is never commanded within the margin.
//! 3. **Already inside the margin** (`c_p < m`, e.g. a live sphere dropped onto the arm): only a
//!    step that increases the clearance is sent: `c(q_next) > c_p`, and the segment certified
//!    at `c_p - ESCAPE_TOLERANCE_M` (a bound cannot certify a motion at exactly its start's
//!    clearance; the tolerance is what the whole motion may dip below the start while the
//!    arm moves away). It is sent whole ([`GuardAction::Leaving`]); any other step holds
//!    `q_prev` ([`HaltReason::InsideMargin`]).
//!
//! 4. **The arm against itself.** A step the rules above send is also certified to keep every
//!    checked pair of link volumes (`arm::self_collision`: not adjacent, not always or never
//!    touching, not disabled by an SRDF) the margin apart, with the sum of both links' motion
//!    bounds; from inside that margin only a step that increases the self-distance, certified
//!    at it less `ESCAPE_TOLERANCE_M`. Otherwise `q_prev` is held ([`HaltReason::SelfCollision`],
//!    naming both links). It costs about 2 µs per cycle (`cargo bench --bench self_collision`).
//!
//! A non-finite `q_prev`, `q_next` or period holds `q_prev` ([`HaltReason::InvalidInput`]).
//!
//! The floor `m + APPROACH_RESERVE_M` keeps the slack the certification needs: a motion that
//! starts exactly at the margin can never be certified clear of it (the bound grows from the
//! start), so an arm driven by its own approach to within rounding of the margin could not be
//! certified moving away either. The arm comes to rest at least the reserve (10 µm) above the
//! margin; only a change of the obstacles can put it closer (then the rules still hold; an
//! arm left within ~1e-10 m above the margin stays halted until the obstacle moves).
//!
//! # Obstacles
//! The scene's spheres first, then the live spheres; then the scene's shapes, then the live
//! shapes ([`Guard::apply_update`] / [`Guard::set_live_obstacles`], replaced wholesale;
//! [`LiveSet::apply`] turns MarkerArray messages, as plain [`MarkerInput`]s, into them:
//! bounding spheres of SPHERE, SPHERE_LIST and CUBE_LIST markers, exact boxes of CUBE and
//! exact cylinders of CYLINDER markers, a refused marker skipped and named, at most
//! [`GuardConfig::max_live_spheres`] live obstacles together). Obstacle indices
//! ([`Clearance::obstacle`], [`Collision::obstacle`]) run over that list; [`Guard::obstacle_id`]
//! names them ([`ObstacleId`]). The live lists are replaced in place: no allocation once they
//! have grown to their largest, none per cycle.
//!
//! **Fail safe.** What the live set cannot interpret safely (a marker frame that cannot be
//! resolved, a type or action it does not understand, more spheres than the limit) holds the
//! arm: every [`Guard::check`] halts ([`HaltReason::ObstacleInput`], HALT_FOR_COLLISION on
//! `~status` with the reason) and [`Guard::check_motion`] refuses every motion, until a usable
//! update comes.
//!
//! # Moving obstacles
//! A live obstacle's key carries its motion ([`ObstacleMotion`], estimated by [`LiveSet`] from
//! its stamped poses, `motion.rs` has the model). Each tracker cycle first judges the measured
//! arm against every obstacle where it is estimated to be at the measurement's stamp
//! ([`Guard::contact`]: a link within the margin ends the run), then places the live set at the
//! bound of where it can be while the next command is carried out ([`Guard::place_live_over`]:
//! from now for the delay in use, the period and [`GuardConfig::servo_settle_s`]); the rules
//! above then judge the command against those places. A still obstacle (unstamped, or slower
//! than [`STILL_SPEED_M_S`]) stays where it was placed.
//!
//! # Cost
//! [`Guard::check`] and [`Guard::check_path`] make no heap allocation (the obstacle list is
//! allocated when it changes); a check is a few forward kinematics passes plus the
//! certification (`benches/guard.rs`).
//!
//! # Files
//! [`Guard`] and its rules ([`Guard::check`], [`Guard::check_path`]) are `law.rs`, its
//! parameters `config.rs`, its verdicts and their texts `verdict.rs`; the live input (the
//! markers, [`LiveSet`], the `MARKER_*` constants) is `live.rs`.
//!
//! [`Validity`]: crate::arm::validity::Validity
//! [`Validity::clearance`]: crate::arm::validity::Validity::clearance
//! [`Validity::margin_m`]: crate::arm::validity::Validity::margin_m
//! [`Validity::check_motion_clearance`]: crate::arm::validity::Validity::check_motion_clearance
//! [`Clearance::obstacle`]: crate::arm::model::Clearance::obstacle
//! [`Collision::obstacle`]: crate::arm::swept::Collision::obstacle

mod cloud;
mod config;
mod law;
mod live;
mod motion;
mod placement;
mod self_check;
mod verdict;

pub use cloud::{
    CloudConfig, CloudConfigError, CloudField, CloudInput, CloudReducer, CloudReduction, CLOUD_NS,
    DEFAULT_CLOUD_MAX_VOLUMES, DEFAULT_CLOUD_MIN_POINTS, DEFAULT_CLOUD_SELF_PADDING_M, DEFAULT_CLOUD_VOXEL_M,
    MAX_CLOUD_RANGE_M, POINT_FIELD_FLOAT32, POINT_FIELD_FLOAT64,
};
pub use config::{
    GuardConfig, GuardError, DEFAULT_APPROACH_TIME_S, DEFAULT_MAX_LIVE_SPHERES, DEFAULT_SERVO_SETTLE_S,
    DEFAULT_SLOW_DISTANCE_M, MAX_LIVE_SPHERES_LIMIT,
};
pub use law::{Guard, APPROACH_RESERVE_M, ESCAPE_TOLERANCE_M, HALT_SCALE};
pub use live::{
    ApplyReport, LiveSet, LiveSetError, LiveShape, LiveSphere, LiveUpdate, MarkerInput, CYLINDER_DIAMETER_TOLERANCE_M,
    MARKER_ADD, MARKER_CUBE, MARKER_CUBE_LIST, MARKER_CYLINDER, MARKER_DELETE, MARKER_DELETEALL, MARKER_SPHERE,
    MARKER_SPHERE_LIST,
};
pub use motion::{
    place_obstacle, place_sphere, MotionLimits, ObstacleMotion, Placement, Track, DEFAULT_MAX_OBSTACLE_SPEED_M_S,
    DEFAULT_OBSTACLE_TIMEOUT_S, STILL_SPEED_M_S,
};
pub use verdict::{
    Contact, GuardAction, GuardStep, HaltReason, InvalidInput, MotionBlocked, ObstacleId, PathCollision,
};

/// The markers the guard's tests feed the live set.
#[cfg(test)]
mod test_markers {
    use super::live::{ApplyReport, LiveSet, MarkerInput, MARKER_ADD, MARKER_SPHERE};
    use super::DEFAULT_MAX_LIVE_SPHERES;

    pub(super) fn add<'a>(ns: &'a str, id: i32, p: [f64; 3], d: f64) -> MarkerInput<'a> {
        MarkerInput {
            frame_id: "base",
            stamp_s: 0.0,
            ns,
            id,
            kind: MARKER_SPHERE,
            action: MARKER_ADD,
            position_m: p,
            orientation_xyzw: [0.0; 4],
            scale_m: [d; 3],
            points_m: &[],
        }
    }

    pub(super) fn set_of(markers: &[MarkerInput<'_>]) -> (LiveSet, ApplyReport) {
        let mut set = LiveSet::new(DEFAULT_MAX_LIVE_SPHERES);
        let report = set.apply("base", markers);
        (set, report)
    }
}
