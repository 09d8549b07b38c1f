//! What the trajectory node last heard from the driver, and the rules that stop the arm.
//!
//! Plain data filled by the node's `joint_states` and `robot_status` callbacks; the node asks
//! [`DriverFeedback::stop_reason`] every cycle and stops streaming (the empty `joint_command`)
//! at once when it answers. No ROS types here, so the rules are unit-tested without a master.

use crate::controller::{robot_status_fault, StatusFault};
use crate::kinematics::JointVector;

use super::status::StatusCode;

/// Joint states averaged for a stream's start point (1.6 s at 40 Hz).
pub const RECENT_LEN: usize = 64;

/// One `joint_states` message, in chain order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSample {
    /// Header stamp (s), or the receive time when the driver leaves it zero.
    pub stamp_s: f64,
    /// Time the node received it (s, ROS clock).
    pub received_s: f64,
    /// Joint positions (rad).
    pub q: JointVector,
}

/// One `robot_status` message (industrial_msgs/RobotStatus, TriState TRUE read as true).
/// Build it with [`StatusSample::from_tri_states`], which applies [`robot_status_fault`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StatusSample {
    pub received_s: f64,
    pub e_stopped: bool,
    pub drives_powered: bool,
    pub motion_possible: bool,
    pub in_error: bool,
    pub in_motion: bool,
    pub error_code: i32,
    /// The first field whose value the rules cannot use ([`robot_status_fault`]): while set,
    /// [`DriverFeedback::stop_reason`] stops the arm naming it.
    pub invalid: Option<StatusFault>,
}

impl StatusSample {
    /// A sample from the message's TriState values (`val` of each field), judged by
    /// [`robot_status_fault`]: a field is true only when it is exactly 1.
    pub fn from_tri_states(
        received_s: f64,
        e_stopped: i32,
        drives_powered: i32,
        motion_possible: i32,
        in_error: i32,
        in_motion: i32,
        error_code: i32,
    ) -> StatusSample {
        StatusSample {
            received_s,
            e_stopped: e_stopped == 1,
            drives_powered: drives_powered == 1,
            motion_possible: motion_possible == 1,
            in_error: in_error == 1,
            in_motion: in_motion == 1,
            error_code,
            invalid: robot_status_fault(e_stopped, in_error, drives_powered, motion_possible, in_motion),
        }
    }
}

/// The stop code of a point the controller refused, from its MOTION_REPLY result and subcode:
/// NOT_READY because of an alarm (5001), an error (5002), an e-stop (5003) or servo power
/// (5006) is that condition, which `robot_status` shows a cycle later; anything else
/// (3011, 3013, other NOT_READY reasons) is [`StatusCode::StoppedRefused`].
pub fn refusal_status(result: i32, subcode: i32) -> StatusCode {
    const NOT_READY: i32 = 5;
    match (result, subcode) {
        (NOT_READY, 5001 | 5002) => StatusCode::StoppedRobotError,
        (NOT_READY, 5003) => StatusCode::StoppedEStop,
        (NOT_READY, 5006) => StatusCode::StoppedDrivesOff,
        _ => StatusCode::StoppedRefused,
    }
}

/// The stop of a refused point: [`refusal_status`] and the reason, led by the condition's
/// `robot_status` word when the refusal is one (`in_error`, `e_stopped`, `drives_powered`), so
/// the log reads the same whichever of the two the node heard first.
pub fn refusal_stop(result: i32, subcode: i32, refusal: &str) -> (StatusCode, String) {
    let code = refusal_status(result, subcode);
    let lead = match code {
        StatusCode::StoppedRobotError => "controller in_error (alarm or error active): ",
        StatusCode::StoppedEStop => "controller e_stopped (emergency stop pressed): ",
        StatusCode::StoppedDrivesOff => "controller drives_powered false (servos off): ",
        _ => "",
    };
    (code, format!("{lead}{refusal}"))
}

/// The stop of a motion the driver ended because a link failed (`motion_refused` with the
/// driver's LINK_FAULT result, `text` its words): a lost link is named a lost link, which one
/// (the state link: `robot_status` and `joint_states`; the motion link: points and commands)
/// and since when (`noticed_s`, the driver's stamp, ROS time, said as UTC time of day);
/// another link fault (a status value that cannot be judged, a bad reply) as the driver's
/// fault. Always [`StatusCode::StoppedFault`]: not a refusal of the controller.
pub fn link_fault_stop(request: &str, sequence: i32, text: &str, noticed_s: f64) -> (StatusCode, String) {
    let which = if text.starts_with("state connection lost") {
        Some("the state link (robot_status, joint_states)")
    } else if text.starts_with("motion link lost") {
        Some("the motion link (points, commands)")
    } else {
        None
    };
    let day_s = noticed_s.rem_euclid(86_400.0);
    let (h, m, sec) = ((day_s / 3600.0).floor(), ((day_s % 3600.0) / 60.0).floor(), day_s % 60.0);
    let since = format!("{h:02}:{m:02}:{sec:06.3} UTC (ROS time {noticed_s:.3} s)");
    let why = match which {
        Some(link) => {
            format!("lost link: {link} to the controller lost since {since}, while {request} {sequence} ran: {text}")
        }
        None => format!("link fault since {since}, while {request} {sequence} ran: {text}"),
    };
    (StatusCode::StoppedFault, why)
}

/// How long after the last `robot_status` in energy saving a `drives_powered` false is still
/// its wake-up, not a fault (s): MotoROS' STOP_TRAJ_MODE + START_TRAJ_MODE inside the first
/// point's handler (up to three 5 s waits and 0.2 s of sleeps; MotionServer.c ~2226-2243), as
/// the driver's first-point reply bound.
pub const ENERGY_SAVING_WAKE_S: f64 = 16.0;

/// The driver's feedback as the node last received it.
#[derive(Clone, Debug)]
pub struct DriverFeedback {
    pub joint: Option<JointSample>,
    pub status: Option<StatusSample>,
    /// Set when a `joint_states` message lacks one of the chain's joints.
    pub joint_names_error: Option<String>,
    /// Set when the driver reports a streamed point the controller refused (`motion_refused`:
    /// a 3011 start-position mismatch, 3013, NOT_READY...): the stream is over. The code is
    /// [`refusal_status`] of the reply.
    pub refused: Option<(StatusCode, String)>,
    /// When the last `robot_status` in energy saving arrived (s): `drives_powered` false with
    /// `motion_possible` true, no e-stop, no alarm ([`DriverFeedback::record_status`]). Cleared by
    /// a sample with `drives_powered` true.
    energy_saving_s: Option<f64>,
    /// Ring buffer of the last [`RECENT_LEN`] joint positions (no allocation per message).
    recent: [JointVector; RECENT_LEN],
    recent_len: usize,
    recent_next: usize,
}

impl Default for DriverFeedback {
    fn default() -> Self {
        DriverFeedback {
            joint: None,
            status: None,
            joint_names_error: None,
            refused: None,
            energy_saving_s: None,
            recent: [JointVector::zeros(); RECENT_LEN],
            recent_len: 0,
            recent_next: 0,
        }
    }
}

impl DriverFeedback {
    /// Records a complete `joint_states` sample.
    pub fn record_joints(&mut self, sample: JointSample) {
        self.joint_names_error = None;
        self.joint = Some(sample);
        self.recent[self.recent_next] = sample.q;
        self.recent_next = (self.recent_next + 1) % RECENT_LEN;
        self.recent_len = (self.recent_len + 1).min(RECENT_LEN);
    }

    /// Number of joint samples kept for the start point (at most [`RECENT_LEN`]).
    pub fn recent_len(&self) -> usize {
        self.recent_len
    }

    /// The start point of a stream: the mean of the newest joint states that lie within
    /// 5e-4 rad of the latest one (the arm at rest: the spread is encoder noise, not motion).
    /// With 64 samples, position noise of sd 3e-5 rad still gives a start within MotoROS'
    /// 30 pulses (about 1.3e-5 rad on the MotoMINI) on every joint.
    pub fn start_position(&self) -> Option<JointVector> {
        let latest = self.joint?.q;
        let mut sum = JointVector::zeros();
        let mut n = 0usize;
        for k in 0..self.recent_len {
            let q = &self.recent[(self.recent_next + RECENT_LEN - 1 - k) % RECENT_LEN];
            if (q - latest).amax() > 5e-4 {
                break;
            }
            sum += q;
            n += 1;
        }
        Some(if n > 0 { sum / n as f64 } else { latest })
    }

    /// Takes a `robot_status` sample. The YRC1000micro's energy saving reports
    /// `drives_powered` false while `motion_possible` stays true (MotoROS Controller.c
    /// `Ros_Controller_IsServoOn`, `Ros_Controller_IsMotionReady`); such a sample is remembered
    /// (only with the arm still, `in_motion` false: energy saving comes after an idle spell, so a
    /// servo-off sample caught while the arm moves stays a fault) so that the drives being off
    /// is not a fault while the first point wakes the servos ([`ENERGY_SAVING_WAKE_S`]). A
    /// sample with `drives_powered` true ends it.
    pub fn record_status(&mut self, sample: StatusSample) {
        if sample.drives_powered {
            self.energy_saving_s = None;
        } else if sample.motion_possible
            && !sample.in_motion
            && !sample.e_stopped
            && !sample.in_error
            && sample.invalid.is_none()
        {
            self.energy_saving_s = Some(sample.received_s);
        }
        self.status = Some(sample);
    }

    /// True while `drives_powered` false is energy saving or its wake-up: the last sample in
    /// energy saving came at most [`ENERGY_SAVING_WAKE_S`] ago and none with the drives on since.
    /// MotoROS restarts trajectory mode inside the first point's handler, so during the wake-up
    /// `motion_possible` is false too.
    pub fn in_energy_saving(&self, now_s: f64) -> bool {
        self.energy_saving_s.is_some_and(|t| now_s - t <= ENERGY_SAVING_WAKE_S)
    }

    /// Why the arm must stop now, if it must: a point the controller refused, a joint name missing from `joint_states`,
    /// `joint_states` older than `stale_s`, `robot_status` older than `max(stale_s, 0.5 s)`
    /// (the driver publishes both every 25 ms), a status value the rules cannot use
    /// ([`robot_status_fault`]), e-stop, an alarm (`in_error`) or drives off.
    pub fn stop_reason(&self, now_s: f64, stale_s: f64) -> Option<(StatusCode, String)> {
        self.stop_reason_with(now_s, stale_s, |age_s| age_s > stale_s, |age_s, limit_s| age_s > limit_s)
    }

    /// [`DriverFeedback::stop_reason`] with the stale rule of a loop that counts its own cycles:
    /// `joint_states` is stale when the last one is older than `stale_s` **and** the loop has run
    /// `cycles_limit` cycles without a new one (`cycles_without_new`: the controller missed its
    /// cycles, not the node's threads their turn: after a stall of the node itself the backlog is
    /// read first), or when it is older than `hard_s` whatever the count. `robot_status` the same
    /// with its limit and `status_cycles_without_new`.
    pub fn stop_reason_counted(
        &self,
        now_s: f64,
        stale_s: f64,
        (cycles_without_new, status_cycles_without_new): (usize, usize),
        cycles_limit: usize,
        hard_s: f64,
    ) -> Option<(StatusCode, String)> {
        self.stop_reason_with(
            now_s,
            stale_s,
            |age_s| (age_s > stale_s && cycles_without_new >= cycles_limit) || age_s > hard_s,
            |age_s, limit_s| {
                (age_s > limit_s && status_cycles_without_new >= cycles_limit) || age_s > hard_s.max(limit_s)
            },
        )
    }

    /// What keeps a `~on_fault: wait` session from restarting its stream after a stop at
    /// `since_s`, once the stop rules are clear ([`DriverFeedback::stop_reason`]): the
    /// controller must be ready again, as seen in feedback received after the stop: a
    /// `robot_status` with `motion_possible` (MotoROS reports it false until START_TRAJ_MODE has
    /// completed: `robot_enable` not called yet, or still running) and without `in_motion` (the
    /// controller's queue empty), and `joint_states` (the arm's position now). None: ready.
    pub fn resume_blocker(&self, since_s: f64) -> Option<&'static str> {
        match self.status {
            Some(s) if s.received_s > since_s => {
                if !s.motion_possible {
                    return Some("robot_status: motion_possible is false (robot_enable not called yet, or its START_TRAJ_MODE still running)");
                }
                if s.in_motion {
                    return Some("robot_status: in_motion (the controller's queue still holds motion)");
                }
            }
            _ => return Some("no robot_status received since the stop"),
        }
        match self.joint {
            Some(j) if j.received_s > since_s => None,
            _ => Some("no joint_states received since the stop"),
        }
    }

    fn stop_reason_with(
        &self,
        now_s: f64,
        stale_s: f64,
        joints_stale: impl Fn(f64) -> bool,
        status_stale: impl Fn(f64, f64) -> bool,
    ) -> Option<(StatusCode, String)> {
        if let Some((code, why)) = &self.refused {
            return Some((*code, why.clone()));
        }
        if let Some(e) = &self.joint_names_error {
            return Some((StatusCode::StoppedFault, e.clone()));
        }
        match self.joint {
            None => return Some((StatusCode::StoppedStaleState, "no joint_states received".into())),
            Some(j) if joints_stale(now_s - j.received_s) => {
                return Some((
                    StatusCode::StoppedStaleState,
                    format!(
                        "joint_states is stale: last one {:.3} s ago (~stale_state_timeout_s {stale_s} s)",
                        now_s - j.received_s
                    ),
                ))
            }
            _ => {}
        }
        let status_stale_s = stale_s.max(0.5);
        match self.status {
            None => Some((StatusCode::StoppedStaleState, "no robot_status received".into())),
            Some(s) if status_stale(now_s - s.received_s, status_stale_s) => Some((
                StatusCode::StoppedStaleState,
                format!("robot_status is stale: last one {:.3} s ago (limit {status_stale_s} s)", now_s - s.received_s),
            )),
            Some(StatusSample { invalid: Some(f), .. }) => {
                Some((StatusCode::StoppedFault, format!("robot_status: {f}")))
            }
            Some(s) if s.e_stopped => {
                Some((StatusCode::StoppedEStop, "robot_status: e_stopped (emergency stop pressed)".into()))
            }
            Some(s) if s.in_error => {
                Some((StatusCode::StoppedRobotError, format!("robot_status: in_error, alarm code {}", s.error_code)))
            }
            Some(s) if !s.drives_powered && !self.in_energy_saving(now_s) => {
                Some((StatusCode::StoppedDrivesOff, "robot_status: drives_powered is false (servos off)".into()))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn healthy(now: f64) -> DriverFeedback {
        let mut f = DriverFeedback::default();
        f.record_joints(JointSample { stamp_s: now, received_s: now, q: JointVector::zeros() });
        f.status = Some(StatusSample::from_tri_states(now, 0, 1, 1, 0, 0, 0));
        f
    }

    #[test]
    fn status_values_outside_the_enum_or_unknown_stop_naming_field_and_value() {
        // (e_stopped, drives_powered, motion_possible, in_error, in_motion): the field named.
        let cases = [
            ((7, 1, 1, 0, 0), "e_stopped = 7, expected 0 or 1"),
            ((-1, 1, 1, 0, 0), "e_stopped = -1 (UNKNOWN), expected 0 or 1"),
            ((0, 1, 1, 7, 0), "in_error = 7, expected 0 or 1"),
            ((0, 1, 1, -1, 0), "in_error = -1 (UNKNOWN)"),
            ((0, 2, 1, 0, 0), "drives_powered = 2"),
            ((0, -1, 1, 0, 0), "drives_powered = -1 (UNKNOWN)"),
            ((0, 1, 5, 0, 0), "motion_possible = 5"),
            ((0, 1, -1, 0, 0), "motion_possible = -1 (UNKNOWN)"),
            ((0, 1, 1, 0, 3), "in_motion = 3, expected 0, 1 or -1 (UNKNOWN)"),
        ];
        for ((e, d, m, i, mo), text) in cases {
            let mut f = healthy(1.0);
            f.status = Some(StatusSample::from_tri_states(1.0, e, d, m, i, mo, 0));
            let (code, why) = f.stop_reason(1.0, 0.2).unwrap_or_else(|| panic!("{text}: not stopped"));
            assert_eq!(code, StatusCode::StoppedFault, "{text}");
            assert!(why.starts_with("robot_status: ") && why.contains(text), "{why}");
        }
        // in_motion UNKNOWN is allowed (read as not moving); 0/1 everywhere is healthy.
        let mut f = healthy(1.0);
        f.status = Some(StatusSample::from_tri_states(1.0, 0, 1, 1, 0, -1, 0));
        assert_eq!(f.stop_reason(1.0, 0.2), None);
        assert!(!f.status.unwrap().in_motion);
        assert_eq!(robot_status_fault(0, 0, 1, 1, 1), None);
        // The first unusable field in the rule's order.
        assert_eq!(robot_status_fault(9, 9, 1, 1, 0).map(|f| f.field), Some("e_stopped"));
    }

    #[test]
    fn a_resume_needs_motion_possible_an_empty_queue_and_fresh_state_after_the_stop() {
        // Healthy by the stop rules, but nothing heard since the stop at 2.0 s.
        let mut f = healthy(1.0);
        assert_eq!(f.resume_blocker(2.0), Some("no robot_status received since the stop"));
        // Servos on but START_TRAJ_MODE still running: motion_possible false.
        f.status = Some(StatusSample::from_tri_states(2.1, 0, 1, 0, 0, 0, 0));
        assert_eq!(f.stop_reason(2.1, 2.0), None, "the stop rules are clear");
        assert!(f.resume_blocker(2.0).unwrap().contains("motion_possible is false"));
        // The queue still playing.
        f.status = Some(StatusSample::from_tri_states(2.2, 0, 1, 1, 0, 1, 0));
        assert!(f.resume_blocker(2.0).unwrap().contains("in_motion"));
        // Ready, but the joint states are from before the stop.
        f.status = Some(StatusSample::from_tri_states(2.3, 0, 1, 1, 0, 0, 0));
        assert_eq!(f.resume_blocker(2.0), Some("no joint_states received since the stop"));
        f.record_joints(JointSample { stamp_s: 2.3, received_s: 2.3, q: JointVector::zeros() });
        assert_eq!(f.resume_blocker(2.0), None);
    }

    #[test]
    fn healthy_feedback_does_not_stop() {
        assert_eq!(healthy(10.0).stop_reason(10.1, 0.2), None);
    }

    #[test]
    fn the_counted_rule_waits_for_missed_cycles_not_a_stalled_node() {
        let mut f = DriverFeedback::default();
        f.record_joints(JointSample { stamp_s: 1.0, received_s: 1.0, q: JointVector::zeros() });
        f.status = Some(StatusSample::from_tri_states(1.3, 0, 1, 1, 0, 0, 0));
        // 0.3 s old, but the loop has run only 1 cycle since (it was stalled itself): not stale.
        assert_eq!(f.stop_reason_counted(1.3, 0.2, (1, 1), 8, 1.0), None);
        assert!(f.stop_reason(1.3, 0.2).is_some(), "the wall-time rule stops");
        // 8 cycles without a new one: stale, with the wall-time rule's message.
        let (code, why) = f.stop_reason_counted(1.3, 0.2, (8, 0), 8, 1.0).unwrap();
        assert_eq!(code, StatusCode::StoppedStaleState);
        assert!(why.starts_with("joint_states is stale: last one 0.300 s ago"), "{why}");
        // Beyond the hard limit, stale whatever the count.
        f.status.as_mut().unwrap().received_s = 2.1;
        assert!(f.stop_reason_counted(2.1, 0.2, (1, 0), 8, 1.0).is_some());
    }

    #[test]
    fn nothing_received_is_stale() {
        let (code, message) = DriverFeedback::default().stop_reason(0.0, 0.2).unwrap();
        assert_eq!(code, StatusCode::StoppedStaleState);
        assert_eq!(message, "no joint_states received");
    }

    #[test]
    fn old_joint_states_stop_with_their_age() {
        let (code, message) = healthy(10.0).stop_reason(10.35, 0.2).unwrap();
        assert_eq!(code, StatusCode::StoppedStaleState);
        assert!(message.starts_with("joint_states is stale: last one 0.350 s ago"), "{message}");
    }

    #[test]
    fn old_robot_status_stops_after_half_a_second() {
        let mut f = healthy(10.0);
        f.record_joints(JointSample { stamp_s: 10.6, received_s: 10.6, q: JointVector::zeros() });
        assert_eq!(f.stop_reason(10.45, 0.2), None);
        let (code, message) = f.stop_reason(10.6, 0.2).unwrap();
        assert_eq!(code, StatusCode::StoppedStaleState);
        assert!(message.starts_with("robot_status is stale"), "{message}");
    }

    #[test]
    fn energy_saving_and_its_wake_up_are_not_drives_off_but_a_real_servo_off_is() {
        // (e_stopped, drives_powered, motion_possible, in_error, in_motion) at time t.
        let sample = |t: f64, d: i32, m: i32, mo: i32| StatusSample::from_tri_states(t, 0, d, m, 0, mo, 0);
        let at = |f: &mut DriverFeedback, t: f64| {
            f.record_joints(JointSample { stamp_s: t, received_s: t, q: JointVector::zeros() });
        };
        let drives_off = |f: &DriverFeedback, t: f64| f.stop_reason(t, 0.2).map(|(c, _)| c);
        // Energy saving: drives off, motion possible, the arm still: no stop.
        let mut f = healthy(1.0);
        f.record_status(sample(1.0, 0, 1, 0));
        assert!(f.in_energy_saving(1.0));
        assert_eq!(drives_off(&f, 1.0), None);
        // The first point's wake-up: both false for its duration, within the bound.
        at(&mut f, 3.0);
        f.record_status(sample(3.0, 0, 0, 0));
        assert_eq!(drives_off(&f, 3.0), None, "trajectory mode restarting");
        // Awake: drives on; a later drives-off is a fault again.
        at(&mut f, 4.5);
        f.record_status(sample(4.5, 1, 1, 1));
        assert!(!f.in_energy_saving(4.5));
        at(&mut f, 5.0);
        f.record_status(sample(5.0, 0, 0, 0));
        assert_eq!(drives_off(&f, 5.0), Some(StatusCode::StoppedDrivesOff));
        // A drives-off sample that still shows motion possible while the arm moves is a fault.
        let mut f = healthy(1.0);
        f.record_status(sample(1.0, 0, 1, 1));
        assert_eq!(drives_off(&f, 1.0), Some(StatusCode::StoppedDrivesOff));
        // A wake-up that never ends is a fault once the bound has passed.
        let mut f = healthy(1.0);
        f.record_status(sample(1.0, 0, 1, 0));
        let t = 1.0 + ENERGY_SAVING_WAKE_S + 0.1;
        at(&mut f, t);
        f.record_status(sample(t, 0, 0, 0));
        assert_eq!(drives_off(&f, t), Some(StatusCode::StoppedDrivesOff));
        // Servos off (drives and motion possible false) from the start: a fault.
        let mut f = healthy(1.0);
        f.record_status(sample(1.0, 0, 0, 0));
        assert_eq!(drives_off(&f, 1.0), Some(StatusCode::StoppedDrivesOff));
    }

    #[test]
    fn e_stop_alarm_and_drives_off_each_stop_with_their_reason() {
        let mut f = healthy(1.0);
        f.status.as_mut().unwrap().e_stopped = true;
        assert_eq!(f.stop_reason(1.0, 0.2).unwrap().0, StatusCode::StoppedEStop);

        let mut f = healthy(1.0);
        f.status.as_mut().unwrap().in_error = true;
        f.status.as_mut().unwrap().error_code = 3011;
        let (code, message) = f.stop_reason(1.0, 0.2).unwrap();
        assert_eq!(code, StatusCode::StoppedRobotError);
        assert_eq!(message, "robot_status: in_error, alarm code 3011");

        let mut f = healthy(1.0);
        f.status.as_mut().unwrap().drives_powered = false;
        assert_eq!(f.stop_reason(1.0, 0.2).unwrap().0, StatusCode::StoppedDrivesOff);
    }

    #[test]
    fn a_refused_point_stops_before_anything_else() {
        let mut f = healthy(1.0);
        f.refused = Some((
            refusal_status(3, 3011),
            "MotoROS refused joint_command point 0: INVALID (3) / 3011 DATA_START_POS".into(),
        ));
        let (code, message) = f.stop_reason(1.0, 0.2).unwrap();
        assert_eq!(code, StatusCode::StoppedRefused);
        assert!(message.contains("3011"), "{message}");
    }

    #[test]
    fn a_lost_link_is_named_with_the_link_and_since_when() {
        // 2026-12-25 00:35:49.250 UTC.
        let stamp_s = 1_798_158_949.25;
        let (code, why) = link_fault_stop(
            "joint_command point",
            133,
            "state connection lost (connection to 127.0.0.1:50241 closed by the controller)",
            stamp_s,
        );
        assert_eq!(code, StatusCode::StoppedFault);
        assert_eq!(why, "lost link: the state link (robot_status, joint_states) to the controller lost since 00:35:49.250 UTC (ROS time 1798158949.250 s), while joint_command point 133 ran: state connection lost (connection to 127.0.0.1:50241 closed by the controller)");
        assert!(!why.contains("refused"), "{why}");
        let (_, why) = link_fault_stop("joint_command point", 7, "motion link lost: link fault: x", stamp_s);
        assert!(
            why.starts_with(
                "lost link: the motion link (points, commands) to the controller lost since 00:35:49.250 UTC"
            ),
            "{why}"
        );
        let (code, why) = link_fault_stop("motion", 0, "ROBOT_STATUS from 127.0.0.1:50241: in_error = 7", stamp_s);
        assert_eq!(code, StatusCode::StoppedFault);
        assert!(why.starts_with("link fault since 00:35:49.250 UTC") && why.ends_with("in_error = 7"), "{why}");
    }

    #[test]
    fn a_not_ready_refusal_is_the_condition_behind_it() {
        assert_eq!(refusal_status(5, 5001), StatusCode::StoppedRobotError);
        assert_eq!(refusal_status(5, 5003), StatusCode::StoppedEStop);
        assert_eq!(refusal_status(5, 5006), StatusCode::StoppedDrivesOff);
        assert_eq!(refusal_status(5, 5005), StatusCode::StoppedRefused);
        assert_eq!(refusal_status(3, 3013), StatusCode::StoppedRefused);
        let (code, why) = refusal_stop(5, 5001, "MotoROS refused joint_command point 29: NOT_READY (5) / 5001 ALARM");
        assert_eq!(code, StatusCode::StoppedRobotError);
        assert!(why.starts_with("controller in_error") && why.ends_with("5001 ALARM"), "{why}");
        assert_eq!(refusal_stop(3, 3011, "x").1, "x");
    }

    #[test]
    fn a_missing_joint_name_is_a_fault_until_a_complete_message() {
        let mut f = healthy(1.0);
        f.joint_names_error = Some("joint_states lacks joint joint_6_t".into());
        assert_eq!(f.stop_reason(1.0, 0.2).unwrap().0, StatusCode::StoppedFault);
        f.record_joints(JointSample { stamp_s: 1.0, received_s: 1.0, q: JointVector::zeros() });
        assert_eq!(f.stop_reason(1.0, 0.2), None);
    }

    #[test]
    fn start_position_averages_the_samples_at_rest_only() {
        let mut f = DriverFeedback::default();
        assert_eq!(f.start_position(), None);
        // The arm moving, then at rest with alternating noise of ±1e-5 rad.
        for k in 0..10 {
            let q = JointVector::repeat(0.1 * k as f64);
            f.record_joints(JointSample { stamp_s: 0.0, received_s: 0.0, q });
        }
        let rest = JointVector::repeat(1.0);
        for k in 0..20 {
            let noise = if k % 2 == 0 { 1e-5 } else { -1e-5 };
            f.record_joints(JointSample { stamp_s: 0.0, received_s: 0.0, q: rest.add_scalar(noise) });
        }
        let start = f.start_position().unwrap();
        assert!((start - rest).amax() < 1e-12, "{start:?}");
    }

    #[test]
    fn the_ring_keeps_the_newest_samples() {
        let mut f = DriverFeedback::default();
        for k in 0..(RECENT_LEN + 10) {
            f.record_joints(JointSample { stamp_s: 0.0, received_s: 0.0, q: JointVector::repeat(k as f64 * 1e-6) });
        }
        assert_eq!(f.recent_len(), RECENT_LEN);
        // Mean of the newest RECENT_LEN samples: k = 10 ..= RECENT_LEN + 9.
        let mean_k = (10 + RECENT_LEN + 9) as f64 / 2.0;
        assert!((f.start_position().unwrap()[0] - mean_k * 1e-6).abs() < 1e-12);
    }
}
