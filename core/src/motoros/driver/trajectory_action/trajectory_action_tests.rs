//! Unit tests of the FollowJointTrajectory goal rules, against a fake executor and against the
//! driver over the in-process firmware.

use std::cell::RefCell;
use std::sync::{Arc, Mutex};

use super::*;
use crate::kinematics::Chain;
use crate::motoros::driver::link::MotionLink;
use crate::motoros::driver::motoman::DriverConfig;
use crate::motoros::driver::trajectory::TrajectoryPoint;
use crate::motoros::emulator::firmware::{Firmware, FirmwareConfig};
use crate::motoros::emulator::sim_link::{Clock, SimMotionLink};
use crate::robot::{paper_start_q, MOTOMINI_JOINT_NAMES};

/// A driver stand-in: records every call, answers as told.
#[derive(Default)]
struct Fake {
    calls: RefCell<Vec<String>>,
    sent: RefCell<Vec<Trajectory>>,
    answer: RefCell<Option<Outcome>>,
    refused: RefCell<Option<(u64, String)>>,
    serial: RefCell<u64>,
}

impl MotionExecutor for Fake {
    fn start_path(&self, _now_s: f64, t: &Trajectory) -> (Outcome, Option<u64>) {
        self.calls.borrow_mut().push("path".into());
        self.sent.borrow_mut().push(t.clone());
        let outcome = self.answer.borrow().clone().unwrap_or(Outcome::Accepted("trajectory started".into()));
        let serial = outcome.is_accepted().then(|| {
            *self.serial.borrow_mut() += 1;
            *self.serial.borrow()
        });
        (outcome, serial)
    }
    fn stop(&self, _now_s: f64) -> Outcome {
        self.calls.borrow_mut().push("stop".into());
        Outcome::Accepted("motion stopped (STOP_MOTION)".into())
    }
    fn path_refusal(&self, serial: u64) -> Option<String> {
        self.refused.borrow().as_ref().filter(|(n, _)| *n == serial).map(|(_, t)| t.clone())
    }
}

impl Fake {
    fn calls(&self) -> Vec<String> {
        self.calls.borrow().clone()
    }
}

fn names() -> [String; DOF] {
    MOTOMINI_JOINT_NAMES.map(String::from)
}

fn id(name: &str, stamp_ns: i64) -> GoalId {
    GoalId { id: name.into(), stamp_ns }
}

fn q0() -> JointVector {
    JointVector::new(0.1, 0.2, -0.1, 0.0, 0.3, 0.0)
}

fn target() -> JointVector {
    let mut q = q0();
    q[0] += 0.2;
    q
}

fn point(q: &JointVector, t: f64) -> TrajectoryPoint {
    TrajectoryPoint { positions: q.as_slice().to_vec(), velocities: vec![0.0; DOF], time_from_start_s: t }
}

/// From q0 to q0 + 0.2 rad on joint 1 in 2 s.
fn two_points() -> Trajectory {
    Trajectory { joint_names: names().to_vec(), points: vec![point(&q0(), 0.0), point(&target(), 2.0)] }
}

/// An action server with feedback at q0 received at t = 0.
fn server() -> TrajectoryAction {
    let mut a = TrajectoryAction::new(ActionConfig::new(names())).unwrap();
    a.on_feedback(q0(), 0.0);
    a.on_in_motion(InMotion::False);
    a
}

fn state_of(a: &TrajectoryAction, name: &str) -> Option<GoalState> {
    a.status_list().into_iter().find(|s| s.goal_id.id == name).map(|s| s.state)
}

#[test]
fn goals_are_rejected_until_feedback_arrives() {
    let mut a = TrajectoryAction::new(ActionConfig::new(names())).unwrap();
    let fake = Fake::default();
    let step = a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
    assert_eq!(step.results.len(), 1);
    let r = &step.results[0];
    assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_GOAL));
    assert_eq!(r.error_string, "Waiting for (initialization) feedback");
    assert_eq!(r.status.text, r.error_string);
    assert!(fake.calls().is_empty(), "nothing goes to the driver");
    assert!(step.status_changed);
}

#[test]
fn wrong_joint_names_are_rejected_with_invalid_joints_and_leave_the_running_goal_alone() {
    let mut a = server();
    let fake = Fake::default();
    a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
    let mut bad = two_points();
    bad.joint_names[2] = "elbow".into();
    let step = a.on_goal(0.1, id("g2", 2), &bad, &fake);
    let r = &step.results[0];
    assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_JOINTS));
    assert!(r.error_string.starts_with("Joint names do not match"), "{}", r.error_string);
    assert!(r.error_string.contains("joint_3_u"), "{}", r.error_string);
    assert_eq!(state_of(&a, "g1"), Some(GoalState::Active));
    assert_eq!(fake.calls(), ["path"]);
}

#[test]
fn an_empty_trajectory_is_rejected() {
    let mut a = server();
    let empty = Trajectory { joint_names: names().to_vec(), points: vec![] };
    let step = a.on_goal(0.0, id("g1", 1), &empty, &Fake::default());
    assert_eq!(step.results[0].status.state, GoalState::Rejected);
    assert_eq!(step.results[0].error_string, "Empty trajectory");
}

#[test]
fn joints_in_any_order_are_reordered_to_the_controller_order() {
    let mut a = server();
    let fake = Fake::default();
    let mut t = two_points();
    t.joint_names.reverse();
    for p in &mut t.points {
        p.positions.reverse();
        p.velocities = vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.5]; // joint_1_s last
    }
    let step = a.on_goal(0.0, id("g1", 1), &t, &fake);
    assert!(step.results.is_empty());
    let sent = fake.sent.borrow()[0].clone();
    assert_eq!(sent.joint_names, names().to_vec());
    assert_eq!(sent.points[1].positions, target().as_slice().to_vec());
    assert_eq!(sent.points[1].velocities[0], 0.5);
    // The target is the reordered last point: at it, stopped, after half the duration: success.
    a.on_feedback(target(), 1.0);
    assert_eq!(a.update(1.0, &fake).results[0].status.state, GoalState::Succeeded);
}

#[test]
fn success_needs_the_target_within_the_threshold_and_in_motion_false() {
    let mut a = server();
    let fake = Fake::default();
    a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
    assert_eq!(state_of(&a, "g1"), Some(GoalState::Active));
    a.on_in_motion(InMotion::True);
    let mut near = target();
    near[0] -= 0.011;
    a.on_feedback(near, 0.5);
    assert!(a.update(0.5, &fake).results.is_empty(), "0.011 rad away");
    near[0] += 0.002;
    a.on_feedback(near, 0.6);
    assert!(a.update(0.6, &fake).results.is_empty(), "within 0.01 rad but still in motion");
    a.on_in_motion(InMotion::False);
    let step = a.update(0.6, &fake);
    let r = &step.results[0];
    assert_eq!((r.status.state, r.error_code), (GoalState::Succeeded, error_code::SUCCESSFUL));
    assert!(step.status_changed);
    assert_eq!(fake.calls(), ["path"], "no stop on success");
    assert!(a.running().is_none());
}

#[test]
fn in_motion_unknown_counts_as_stopped_as_upstream() {
    let mut a = server();
    let fake = Fake::default();
    a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
    a.on_in_motion(InMotion::True);
    a.on_in_motion(InMotion::Unknown);
    a.on_feedback(target(), 0.5);
    assert_eq!(a.update(0.5, &fake).results[0].status.state, GoalState::Succeeded);
}

#[test]
fn without_in_motion_true_checking_starts_at_half_the_duration() {
    let mut a = server();
    let fake = Fake::default();
    a.on_goal(10.0, id("g1", 1), &two_points(), &fake);
    a.on_feedback(target(), 10.9);
    assert!(a.update(10.9, &fake).results.is_empty(), "0.9 s of a 2 s trajectory");
    a.on_feedback(target(), 11.0);
    assert_eq!(a.update(11.0, &fake).results[0].status.state, GoalState::Succeeded);
}

#[test]
fn in_motion_true_before_the_goal_does_not_start_the_check() {
    let mut a = server();
    let fake = Fake::default();
    a.on_in_motion(InMotion::True);
    a.on_in_motion(InMotion::False);
    a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
    a.on_feedback(target(), 0.2);
    assert!(a.update(0.2, &fake).results.is_empty());
}

#[test]
fn feedback_missing_for_a_second_aborts_and_stops() {
    let mut a = server();
    let fake = Fake::default();
    a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
    a.on_feedback(q0(), 0.5);
    assert!(a.update(1.5, &fake).results.is_empty(), "exactly 1.0 s old");
    let step = a.update(1.51, &fake);
    let r = &step.results[0];
    assert_eq!(r.status.state, GoalState::Aborted);
    assert!(r.error_string.starts_with("no joint feedback for 1.01 s (watchdog 1 s)"), "{}", r.error_string);
    assert_eq!(fake.calls(), ["path", "stop"]);
    assert!(a.update(3.0, &fake).results.is_empty(), "aborted once");
}

#[test]
fn a_new_goal_preempts_the_running_one_after_stopping_it() {
    let mut a = server();
    let fake = Fake::default();
    a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
    let step = a.on_goal(0.3, id("g2", 2), &two_points(), &fake);
    assert_eq!(step.results.len(), 1);
    assert_eq!(step.results[0].status.goal_id.id, "g1");
    assert_eq!(step.results[0].status.state, GoalState::Preempted);
    assert!(step.results[0].error_string.contains("preempted by goal g2"));
    assert_eq!(fake.calls(), ["path", "stop", "path"], "stopped before the new path is sent");
    assert_eq!(a.running().unwrap().goal_id.id, "g2");
    assert_eq!(state_of(&a, "g1"), Some(GoalState::Preempted));
}

#[test]
fn a_goal_the_driver_refuses_is_rejected_with_its_message() {
    let mut a = server();
    let fake = Fake::default();
    let text = "Validation failed: Trajectory doesn't start at current position.";
    *fake.answer.borrow_mut() = Some(Outcome::Rejected(text.into()));
    let step = a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
    let r = &step.results[0];
    assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_GOAL));
    assert_eq!((r.status.text.as_str(), r.error_string.as_str()), (text, text));
    assert!(a.running().is_none());
    *fake.answer.borrow_mut() =
        Some(Outcome::Stopped("Trajectory splicing not yet implemented, stopping current motion.".into()));
    let step = a.on_goal(0.1, id("g2", 2), &two_points(), &fake);
    assert_eq!(step.results[0].status.state, GoalState::Aborted);
    assert!(step.results[0].error_string.starts_with("Trajectory splicing"));
}

fn tol(name: &str, position: f64) -> JointTolerance {
    JointTolerance { name: name.into(), position, ..Default::default() }
}

#[test]
fn a_goal_tolerance_per_joint_replaces_the_threshold_and_minus_one_frees_a_joint() {
    let mut a = server();
    let fake = Fake::default();
    let n = names();
    let t = GoalTolerances { goal: vec![tol(&n[0], 0.05), tol(&n[1], -1.0)], ..Default::default() };
    assert!(a.on_goal_with(0.0, id("g1", 1), &two_points(), &t, &fake).results.is_empty());
    let mut q = target();
    q[0] -= 0.04; // inside joint 1's 0.05 rad, outside the default 0.01
    q[1] += 3.0; // joint 2 is free
    q[2] += 0.011; // joint 3 keeps the default 0.01 rad
    a.on_feedback(q, 1.5);
    assert!(a.update(1.5, &fake).results.is_empty(), "joint 3 is 0.011 rad away");
    q[2] -= 0.002;
    a.on_feedback(q, 1.6);
    let r = a.update(1.6, &fake).results.pop().expect("a result");
    assert_eq!((r.status.state, r.error_code), (GoalState::Succeeded, error_code::SUCCESSFUL));
}

#[test]
fn goal_time_tolerance_aborts_with_goal_tolerance_violated_after_the_deadline() {
    let mut a = server();
    let fake = Fake::default();
    let t = GoalTolerances { goal_time_s: 0.5, ..Default::default() };
    a.on_goal_with(10.0, id("g1", 1), &two_points(), &t, &fake);
    a.on_in_motion(InMotion::True);
    let mut q = target();
    q[0] -= 0.1;
    a.on_feedback(q, 12.5);
    assert!(a.update(12.5, &fake).results.is_empty(), "2.0 s + 0.5 s: not yet late");
    a.on_feedback(q, 12.52);
    let r = a.update(12.52, &fake).results.pop().expect("a result");
    assert_eq!((r.status.state, r.error_code), (GoalState::Aborted, error_code::GOAL_TOLERANCE_VIOLATED));
    assert!(r.error_string.contains("joint_1_s 0.1000 rad"), "{}", r.error_string);
    assert!(r.error_string.contains("goal_time_tolerance 0.5 s"), "{}", r.error_string);
    assert_eq!(fake.calls(), ["path", "stop"]);
    // Without goal_time_tolerance there is no deadline (industrial_robot_client).
    let mut a = server();
    a.on_goal(10.0, id("g2", 2), &two_points(), &fake);
    a.on_feedback(q, 30.0);
    assert!(a.update(30.0, &fake).results.is_empty());
}

#[test]
fn path_tolerance_is_checked_from_the_motion_start_and_aborts_with_path_tolerance_violated() {
    let mut a = server();
    let fake = Fake::default();
    let n = names();
    let t = GoalTolerances { path: vec![tol(&n[0], 0.02)], ..Default::default() };
    a.on_goal_with(0.0, id("g1", 1), &two_points(), &t, &fake);
    // 0.7 s of start latency at q0: no path error (the check starts with the motion).
    a.on_feedback(q0(), 0.7);
    assert!(a.update(0.7, &fake).results.is_empty());
    a.on_in_motion(InMotion::True);
    // 1 s after the start the linear trajectory is half-way (q0 + 0.1 rad on joint 1).
    let mut q = q0();
    q[0] += 0.1 - 0.019;
    a.on_feedback(q, 1.7);
    assert!(a.update(1.7, &fake).results.is_empty(), "0.019 rad behind, within 0.02");
    q[0] -= 0.002;
    a.on_feedback(q, 1.7 + 1e-9);
    let r = a.update(1.71, &fake).results.pop().expect("a result");
    assert_eq!((r.status.state, r.error_code), (GoalState::Aborted, error_code::PATH_TOLERANCE_VIOLATED));
    assert!(r.error_string.starts_with("path tolerance violated: joint_1_s is 0.0210 rad"), "{}", r.error_string);
    assert_eq!(fake.calls(), ["path", "stop"]);
}

#[test]
fn bad_tolerances_are_rejected_and_unchecked_fields_are_noted() {
    let mut a = server();
    let fake = Fake::default();
    let t = GoalTolerances { path: vec![tol("elbow", 0.1)], ..Default::default() };
    let r = a.on_goal_with(0.0, id("g1", 1), &two_points(), &t, &fake).results.pop().unwrap();
    assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_JOINTS));
    assert!(r.error_string.starts_with("path_tolerance: joint `elbow` is not one of joint_1_s"), "{}", r.error_string);
    let t = GoalTolerances { goal_time_s: -1.0, ..Default::default() };
    let r = a.on_goal_with(0.0, id("g2", 2), &two_points(), &t, &fake).results.pop().unwrap();
    assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_GOAL));
    let t = GoalTolerances { goal: vec![tol(&names()[0], f64::NAN)], ..Default::default() };
    let r = a.on_goal_with(0.0, id("g3", 3), &two_points(), &t, &fake).results.pop().unwrap();
    assert_eq!(r.status.state, GoalState::Rejected);
    assert!(fake.calls().is_empty(), "nothing sent for a rejected goal");
    let mut v = tol(&names()[2], 0.1);
    v.velocity = 0.5;
    let t = GoalTolerances { path: vec![v], ..Default::default() };
    let step = a.on_goal_with(0.0, id("g4", 4), &two_points(), &t, &fake);
    assert!(step.results.is_empty());
    assert_eq!(step.notes, ["path_tolerance of joint_3_u: velocity 0.5 is not checked (only position tolerances are)"]);
}

#[test]
fn desired_positions_interpolate_linearly_or_cubically() {
    let mut t = two_points();
    let mid = desired_at(&t, 1.0).unwrap();
    assert!((mid[0] - (q0()[0] + 0.1)).abs() < 1e-12);
    assert_eq!(desired_at(&t, -1.0).unwrap(), q0());
    assert_eq!(desired_at(&t, 5.0).unwrap(), target());
    // Zero end velocities (given): the cubic is also half-way at the middle, slower near the ends.
    t.points[0].velocities = vec![0.0; DOF];
    t.points[1].velocities = vec![0.0; DOF];
    let quarter = desired_at(&t, 0.5).unwrap();
    assert!((quarter[0] - (q0()[0] + 0.2 * 0.15625)).abs() < 1e-12, "{}", quarter[0]);
}

#[test]
fn a_point_refused_by_the_controller_aborts_the_goal_and_stops() {
    let mut a = server();
    let fake = Fake::default();
    a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
    *fake.refused.borrow_mut() = Some((99, "another path's refusal".into()));
    assert!(a.update(0.1, &fake).results.is_empty(), "not this goal's path");
    let text = "MotoROS refused joint_path_command point 0: INVALID (3) / 3011 DATA_START_POS";
    *fake.refused.borrow_mut() = Some((1, text.into()));
    let step = a.update(0.2, &fake);
    let r = &step.results[0];
    assert_eq!((r.status.state, r.error_code), (GoalState::Aborted, error_code::INVALID_GOAL));
    assert!(r.error_string.starts_with(text), "{}", r.error_string);
    assert_eq!(fake.calls(), ["path", "stop"]);
}

#[test]
fn cancel_by_id_stops_and_preempts_only_that_goal() {
    let mut a = server();
    let fake = Fake::default();
    a.on_goal(0.0, id("g1", 100), &two_points(), &fake);
    assert!(a.on_cancel(0.1, &id("other", 0), &fake).results.is_empty());
    assert_eq!(fake.calls(), ["path"]);
    let step = a.on_cancel(0.2, &id("g1", 0), &fake);
    let r = &step.results[0];
    assert_eq!((r.status.goal_id.id.as_str(), r.status.state), ("g1", GoalState::Preempted));
    assert!(r.error_string.starts_with("canceled"));
    assert_eq!(fake.calls(), ["path", "stop"]);
    assert!(a.on_cancel(0.3, &id("g1", 0), &fake).results.is_empty(), "already finished");
}

#[test]
fn cancel_all_and_cancel_by_stamp_follow_actionlib() {
    let fake = Fake::default();
    let mut a = server();
    a.on_goal(0.0, id("g1", 100), &two_points(), &fake);
    assert_eq!(a.on_cancel(0.1, &id("", 0), &fake).results[0].status.state, GoalState::Preempted);

    let mut a = server();
    a.on_goal(0.0, id("g1", 100), &two_points(), &fake);
    assert!(a.on_cancel(0.1, &id("", 99), &fake).results.is_empty(), "stamped after the cancel");
    assert_eq!(a.on_cancel(0.1, &id("", 100), &fake).results[0].status.state, GoalState::Preempted);
    // A goal stamped at or before the last cancel is recalled on arrival.
    let step = a.on_goal(0.2, id("late", 50), &two_points(), &fake);
    assert_eq!(step.results[0].status.state, GoalState::Recalled);
    assert!(a.running().is_none());
    let step = a.on_goal(0.2, id("new", 101), &two_points(), &fake);
    assert!(step.results.is_empty());
    assert_eq!(state_of(&a, "new"), Some(GoalState::Active));
}

#[test]
fn a_repeated_goal_id_is_ignored() {
    let mut a = server();
    let fake = Fake::default();
    a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
    assert_eq!(a.on_goal(0.1, id("g1", 1), &two_points(), &fake), Step::default());
    assert_eq!(fake.calls(), ["path"]);
}

#[test]
fn finished_goals_leave_the_status_list_after_five_seconds() {
    let mut a = server();
    let fake = Fake::default();
    a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
    a.on_feedback(target(), 1.0);
    a.update(1.0, &fake);
    assert_eq!(state_of(&a, "g1"), Some(GoalState::Succeeded));
    a.on_feedback(target(), 5.9);
    assert!(!a.update(5.9, &fake).status_changed);
    assert_eq!(a.status_list().len(), 1);
    a.on_feedback(target(), 6.0);
    assert!(a.update(6.0, &fake).status_changed);
    assert!(a.status_list().is_empty());
}

#[test]
fn bad_config_is_refused_and_states_have_actionlib_codes() {
    let mut c = ActionConfig::new(names());
    c.goal_threshold_rad = f64::NAN;
    let e = TrajectoryAction::new(c).err().unwrap();
    assert_eq!(e.field, "constraints/goal_threshold");
    assert_eq!(e.to_string(), "constraints/goal_threshold = NaN must be a positive number");
    let codes = [
        GoalState::Pending,
        GoalState::Active,
        GoalState::Preempted,
        GoalState::Succeeded,
        GoalState::Aborted,
        GoalState::Rejected,
        GoalState::Preempting,
        GoalState::Recalling,
        GoalState::Recalled,
    ];
    assert_eq!(codes.map(GoalState::code), [0, 1, 2, 3, 4, 5, 6, 7, 8]);
    assert_eq!(InMotion::from_tri_state(1), InMotion::True);
    assert_eq!(InMotion::from_tri_state(0), InMotion::False);
    assert_eq!(InMotion::from_tri_state(-1), InMotion::Unknown);
    assert_eq!(InMotion::from_tri_state(7), InMotion::Unknown);
}

/// The real driver on the emulated firmware, in simulated time.
struct Rig {
    fw: Arc<Mutex<Firmware>>,
    clock: Clock,
    driver: Driver,
    action: TrajectoryAction,
    t_s: f64,
}

impl Rig {
    fn new() -> Rig {
        let chain = Chain::motomini().unwrap();
        let fw = Arc::new(Mutex::new(Firmware::new(FirmwareConfig::motomini(&chain), paper_start_q(), 0.0).unwrap()));
        let clock = Clock::manual(0.0);
        let connector = {
            let (fw, clock) = (fw.clone(), clock.clone());
            Box::new(move |_| Ok(Box::new(SimMotionLink::new(fw.clone(), clock.clone())) as Box<dyn MotionLink>))
        };
        let driver = Driver::new(DriverConfig::motomini(chain.limits().clone()), "firmware", connector).unwrap();
        let mut rig =
            Rig { fw, clock, driver, action: TrajectoryAction::new(ActionConfig::new(names())).unwrap(), t_s: 0.0 };
        assert!(rig.driver.enable(0.0).0);
        rig.step();
        rig
    }

    /// One 4 ms cycle: pump the driver, state to driver and action, action update.
    fn step(&mut self) -> Step {
        self.t_s += 0.004;
        self.clock.advance_to(self.t_s);
        while matches!(self.driver.pump(self.t_s), crate::motoros::driver::motoman::Pump::Sent) {}
        let state = self.fw.lock().unwrap().state(self.t_s);
        if let Some((fb, status)) = state {
            let q = JointVector::from_fn(|j, _| f64::from(fb.positions[j]));
            self.driver.on_feedback(self.t_s, q);
            self.action.on_feedback(q, self.t_s);
            self.action.on_in_motion(InMotion::from_tri_state(status.in_motion));
        }
        self.action.update(self.t_s, &self.driver)
    }

    fn q(&self) -> JointVector {
        self.driver.latest_feedback().unwrap().0
    }

    /// Steps until a result comes or `max_s` passes.
    fn run(&mut self, max_s: f64) -> Option<GoalResult> {
        let end = self.t_s + max_s;
        while self.t_s < end {
            if let Some(r) = self.step().results.pop() {
                return Some(r);
            }
        }
        None
    }

    fn goal_from(&self, start: JointVector, dq0_rad: f64) -> Trajectory {
        let mut end = start;
        end[0] += dq0_rad;
        Trajectory { joint_names: names().to_vec(), points: vec![point(&start, 0.0), point(&end, 2.0)] }
    }
}

#[test]
fn with_the_driver_a_goal_succeeds_at_its_end_point() {
    let mut rig = Rig::new();
    let start = rig.q();
    let goal = rig.goal_from(start, 0.2);
    let step = rig.action.on_goal(rig.t_s, id("g1", 1), &goal, &rig.driver);
    assert!(step.results.is_empty(), "{step:?}");
    let t0 = rig.t_s;
    let r = rig.run(5.0).expect("a result");
    assert_eq!(r.status.state, GoalState::Succeeded, "{r:?}");
    assert!(within(&rig.q(), &JointVector::from_row_slice(&goal.points[1].positions), 0.01));
    assert!(rig.t_s - t0 >= 2.0, "not before the trajectory's end ({} s)", rig.t_s - t0);
}

#[test]
fn with_the_driver_a_goal_off_the_current_position_is_rejected_with_its_text() {
    let mut rig = Rig::new();
    let mut start = rig.q();
    start[1] += 0.01;
    let goal = rig.goal_from(start, 0.2);
    let step = rig.action.on_goal(rig.t_s, id("g1", 1), &goal, &rig.driver);
    let r = &step.results[0];
    assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_GOAL));
    assert_eq!(r.error_string, "Validation failed: Trajectory doesn't start at current position.");
}

#[test]
fn with_the_driver_a_start_point_refused_by_motoros_aborts_the_goal() {
    // 5e-5 rad passes the driver's 1e-4 rad check, not MotoROS' 30 pulses (3011, §4.2).
    let mut rig = Rig::new();
    let mut start = rig.q();
    start[0] += 5e-5;
    let goal = rig.goal_from(start, 0.2);
    assert!(rig.action.on_goal(rig.t_s, id("g1", 1), &goal, &rig.driver).results.is_empty());
    let r = rig.run(1.0).expect("a result");
    assert_eq!((r.status.state, r.error_code), (GoalState::Aborted, error_code::INVALID_GOAL));
    assert!(r.error_string.contains("3011"), "{}", r.error_string);
    assert!(r.error_string.starts_with("MotoROS refused joint_path_command point 0"), "{}", r.error_string);
}

#[test]
fn with_the_driver_a_cancel_stops_the_arm_short_of_the_target() {
    let mut rig = Rig::new();
    let start = rig.q();
    let goal = rig.goal_from(start, 0.2);
    rig.action.on_goal(rig.t_s, id("g1", 1), &goal, &rig.driver);
    assert!(rig.run(1.0).is_none());
    let step = rig.action.on_cancel(rig.t_s, &id("g1", 0), &rig.driver);
    assert_eq!(step.results[0].status.state, GoalState::Preempted);
    assert!(rig.run(0.5).is_none());
    let stopped = rig.q();
    assert!(rig.run(0.5).is_none());
    assert!((rig.q() - stopped).amax() < 1e-6, "the arm stands still after the cancel");
    assert!(rig.q()[0] - start[0] < 0.15, "short of the target: moved {}", rig.q()[0] - start[0]);
    assert!(!rig.driver.is_streaming());
}
