//! The phase changes of [`Tracker::step`], on the measured arm: approach, track, hold.

use super::*;

impl Tracker {
    /// Phase changes, on the measured arm (`error`: the command's task error).
    pub(super) fn advance_phase(
        &mut self,
        now_s: f64,
        t_meas: f64,
        q_meas: &JointVector,
        error: &Vector6<f64>,
    ) -> Result<(), TrackerError> {
        let measured = self.measured().expect("a measurement exists");
        match self.phase {
            Phase::Approach => self.approach_phase(now_s, q_meas, error, &measured),
            Phase::Track => {
                self.track_phase(t_meas, q_meas, &measured);
                Ok(())
            }
            Phase::Hold => self.hold_phase(t_meas, &measured),
            Phase::Idle | Phase::Done => Ok(()),
        }
    }

    /// Approach: the clock starts once both the command and the arm are within the start
    /// tolerance; fault after `goal_timeout_s`.
    fn approach_phase(
        &mut self,
        now_s: f64,
        q_meas: &JointVector,
        error: &Vector6<f64>,
        measured: &Measured,
    ) -> Result<(), TrackerError> {
        let ep = error.fixed_rows::<3>(0).norm().max(measured.error.fixed_rows::<3>(0).norm());
        let eo = error.fixed_rows::<3>(3).norm().max(measured.error.fixed_rows::<3>(3).norm());
        if ep < self.config.start_tolerance.0 && eo < self.config.start_tolerance.1 {
            // The next command aims at the paused reference time.
            self.origin_s = Some(now_s - self.paused_reference_s);
            self.onset_delay_s = None;
            self.q_at_origin = *q_meas;
            self.clock_started_s = now_s;
            self.phase = Phase::Track;
        } else if now_s - self.approach_since_s > self.config.goal_timeout_s {
            return Err(TrackerFault::StartNotReached {
                timeout_s: self.config.goal_timeout_s,
                distance_m: measured.error.fixed_rows::<3>(0).norm(),
                angle_rad: measured.error.fixed_rows::<3>(3).norm(),
                tolerance_m: self.config.start_tolerance.0,
                tolerance_rad: self.config.start_tolerance.1,
            }
            .into());
        }
        Ok(())
    }

    /// Track: the motion's onset delay once the arm moves; Hold once the reference ended.
    fn track_phase(&mut self, t_meas: f64, q_meas: &JointVector, measured: &Measured) {
        if self.onset_delay_s.is_none() && (q_meas - self.q_at_origin).amax() > ONSET_RAD {
            // The commands since the clock started (the approach's are not the path's).
            let since = self.clock_started_s;
            let matched_s = self.estimator.commands().time_nearest(since, q_meas).unwrap_or(since);
            self.onset_delay_s = Some((t_meas - matched_s).max(0.0));
        }
        // The reference ended for the arm, or, if the arm never showed motion (a path
        // shorter than the onset, e.g. one point: the clock of `auto` would wait for it
        // forever), on the command timeline one largest delay later.
        if measured.reference_time_s.is_some_and(|t| t >= self.reference.duration_s())
            || self.command_time_s() >= self.reference.duration_s() + self.longest_delay_s()
        {
            self.phase = Phase::Hold;
        }
    }

    /// Hold: Done once the arm has settled at the goal for `settle_s`; fault when late by
    /// more than `goal_timeout_s`.
    fn hold_phase(&mut self, t_meas: f64, measured: &Measured) -> Result<(), TrackerError> {
        let ep = (self.reference.goal_m() - measured.actual_position_m).norm();
        let eo = measured.error.fixed_rows::<3>(3).norm();
        if ep < self.config.goal_tolerance.0 && eo < self.config.goal_tolerance.1 {
            let since = *self.settled_since_s.get_or_insert(t_meas);
            if t_meas - since >= self.config.settle_s {
                self.phase = Phase::Done;
            }
        } else {
            self.settled_since_s = None;
        }
        // Late on the arm's reference clock, or on the command timeline less the
        // largest delay (a clock that never started still times out).
        let late =
            measured.reference_time_s.unwrap_or(f64::NEG_INFINITY).max(self.command_time_s() - self.longest_delay_s())
                - self.reference.duration_s();
        if self.phase != Phase::Done && late > self.config.goal_timeout_s {
            return Err(TrackerFault::GoalNotReached {
                late_s: late,
                distance_m: ep,
                angle_rad: eo,
                tolerance_m: self.config.goal_tolerance.0,
                tolerance_rad: self.config.goal_tolerance.1,
            }
            .into());
        }
        Ok(())
    }
}
