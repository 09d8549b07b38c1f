//! Damp mode ([`Avoidance::Damp`]): each cycle the DLS joint velocity is replaced by the
//! closest one (in the DLS objective) that keeps every velocity damper of the guard's obstacles
//! and the joint limiter's velocity box ([`crate::dik::law::damper`]): the arm steers around an
//! obstacle instead of halting before it. The obstacles are the guard's, placed where they can
//! be while the command is carried out, with their estimated velocities. A QP the solver does
//! not finish (its budget, or no velocity keeps every row) halts the arm for that cycle and
//! says so on `~status`. The guard still judges every command.
//!
//! Scale mode ([`Avoidance::Scale`]): the joint velocity is scaled by MoveIt Servo's law
//! ([`crate::dik::law::proximity`]) of the whole arm's clearance above the margin at the last
//! command, against the guard's live obstacles placed for this command (the scene's are the
//! plan's: a path certified a few mm from them would crawl); the path waits in proportion.

use super::config::{Avoidance, TrackerConfigError};
use super::Tracker;
use crate::dik::guard::Guard;
use crate::dik::law::damper::{DamperConfig, DamperFail, DamperObstacles, DamperTask, Dampers, VelocityBox};
use crate::dik::law::proximity::ProximityScale;
use crate::dik::modes::status::StatusCode;
use crate::kinematics::{Jacobian, JointVector};

/// What the dampers did in the last cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Avoiding {
    /// Some damper was at its bound: the arm was steered off the DLS velocity.
    Steering,
    /// The QP was not solved: the arm held for the cycle.
    Fallback(&'static str),
}

impl Avoiding {
    /// The `~status` text.
    pub fn text(self) -> &'static str {
        match self {
            Avoiding::Steering => {
                "DECELERATE_FOR_COLLISION: steering around an obstacle (velocity dampers); the path waits for the arm"
            }
            Avoiding::Fallback(why) => why,
        }
    }
}

const BUDGET: &str =
    "HALT_FOR_COLLISION: the velocity dampers' QP was not solved within its budget: halted for this cycle";
const INFEASIBLE: &str =
    "HALT_FOR_COLLISION: no joint velocity keeps every velocity damper and joint limit: halted for this cycle";
const INPUT: &str =
    "HALT_FOR_COLLISION: the velocity dampers' input is not usable (a non-finite value): halted for this cycle";

/// The dampers of `avoidance` for `guard`'s margin (None in halt mode).
pub(super) fn dampers_for(avoidance: &Avoidance, guard: &Guard) -> Result<Option<Dampers>, TrackerConfigError> {
    let Avoidance::Damp { influence_m, gain_m_s } = *avoidance else { return Ok(None) };
    let config = DamperConfig { influence_m, gain_m_s, ..DamperConfig::with_margin(guard.validity().margin_m()) };
    Dampers::new(config).map(Some).map_err(|e| TrackerConfigError::Avoidance(e.to_string()))
}

/// Scale mode's law (None in the other modes).
pub(super) fn proximity_for(avoidance: &Avoidance) -> Result<Option<ProximityScale>, TrackerConfigError> {
    let Avoidance::Scale { threshold_m } = *avoidance else { return Ok(None) };
    ProximityScale::new(threshold_m).map(Some).map_err(|e| TrackerConfigError::Avoidance(e.to_string()))
}

impl Tracker {
    /// Scale mode: `qdot` scaled by the proximity law at the last command's clearance above the
    /// margin; the status when it slowed the arm. Without scale mode or a guard: nothing.
    pub(super) fn scale_near_obstacles(&mut self, qdot: &mut JointVector) -> Option<StatusCode> {
        self.proximity_scale = 1.0;
        let (Some(law), Some(guard)) = (&self.proximity, &self.guard) else { return None };
        let above_margin_m = guard.live_clearance(&self.q_cmd).clearance_m - guard.validity().margin_m();
        self.proximity_scale = law.scale(above_margin_m);
        if self.proximity_scale >= 1.0 {
            return None;
        }
        *qdot *= self.proximity_scale;
        Some(StatusCode::DecelerateForCollision)
    }

    /// Damp mode: the joint velocity that keeps the dampers, and the status it sets, when the
    /// dampers acted (or failed: zero velocity); None when they left `qdot` as it is.
    pub(super) fn avoid(
        &mut self,
        jacobian: &Jacobian,
        damping: f64,
        qdot: &JointVector,
        dt_s: f64,
    ) -> Option<(JointVector, StatusCode)> {
        self.avoiding = None;
        let (Some(dampers), Some(guard)) = (&mut self.dampers, &self.guard) else { return None };
        let task = DamperTask::around(jacobian, damping, qdot);
        let bounds = VelocityBox::of_limiter(&self.limiter, &self.q_cmd, dt_s).within_acceleration(
            &self.limiter,
            &self.qdot_cmd,
            dt_s,
        );
        let v = guard.validity();
        let obstacles = DamperObstacles { spheres: v.spheres(), shapes: v.shapes() };
        let solved = dampers
            .solve(guard.model(), &self.q_cmd, &task, &bounds, &obstacles, |i| guard.obstacle_motion(i).velocity_m_s);
        match solved {
            Ok(step) if step.active_dampers > 0 => {
                self.avoiding = Some(Avoiding::Steering);
                Some((step.qdot_rad_s, StatusCode::DecelerateForCollision))
            }
            Ok(_) => None,
            Err(fail) => {
                let why = match fail {
                    DamperFail::Budget { .. } => BUDGET,
                    DamperFail::Infeasible { .. } => INFEASIBLE,
                    DamperFail::Input(_) => INPUT,
                };
                self.avoiding = Some(Avoiding::Fallback(why));
                Some((JointVector::zeros(), StatusCode::HaltForCollision))
            }
        }
    }

    /// What the dampers did in the last cycle (damp mode), for `~status`.
    pub fn avoiding(&self) -> Option<Avoiding> {
        self.avoiding
    }
}
