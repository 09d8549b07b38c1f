//! The guard's rule 4: the arm against itself. Every command's motion `q_prev -> q_cmd` is
//! certified ([`SelfPairs::certify`], the sum of both links' motion bounds) to keep every
//! checked pair of link volumes ([`crate::arm::self_collision`]) the margin apart; from inside
//! the margin (an arm started there) only a step that increases the self-distance, certified
//! at the start's distance less [`ESCAPE_TOLERANCE_M`]. Otherwise `q_prev` is held
//! ([`HaltReason::SelfCollision`]). The obstacle rules' verdict stands when it already holds
//! the arm. No heap allocation.

use super::law::{Guard, ESCAPE_TOLERANCE_M};
use super::verdict::{GuardStep, HaltReason};
use crate::arm::self_collision::SelfCollision;
use crate::kinematics::JointVector;

impl Guard {
    /// `step` (the obstacle rules' verdict from `q_prev`) with rule 4 applied.
    pub(super) fn check_self(&self, q_prev: &JointVector, step: GuardStep) -> GuardStep {
        if step.action.is_halt() || self.self_pairs.pairs().is_empty() {
            return step;
        }
        let (model, margin_m) = (self.validity.model(), self.validity.margin_m());
        let before = self.self_pairs.clearance(model, q_prev);
        let floor_m = if before.clearance_m >= margin_m {
            margin_m
        } else {
            let after = self.self_pairs.clearance(model, &step.q_cmd);
            if after.clearance_m <= before.clearance_m {
                let why = SelfCollision { s: 1.0, q_rad: step.q_cmd, nearest: after, margin_m, unresolved: false };
                return self.self_halt(q_prev, why, step.allowed_decrease_m);
            }
            before.clearance_m - ESCAPE_TOLERANCE_M
        };
        match self.self_pairs.certify(model, q_prev, &step.q_cmd, floor_m) {
            Ok(_) => step,
            Err(why) => self.self_halt(q_prev, why, step.allowed_decrease_m),
        }
    }

    fn self_halt(&self, q_prev: &JointVector, why: SelfCollision, allowed: f64) -> GuardStep {
        let prev = self.clearance(q_prev);
        self.halted(q_prev, prev, HaltReason::SelfCollision(why), allowed)
    }
}
