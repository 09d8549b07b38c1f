//! The checks before anything moves (robot_enable not called, nothing sent): the approach to
//! the path's start planned or refused (`planner::approach`), then the library's one verdict
//! (`dik::checks::preflight::check`: a degenerate path, reach, joint speeds, clearance by the validity
//! test), logged and published here.

use std::time::Instant;

use motomini_dik::arm::feasibility::{ArmSetup, FeasibilityOptions};
use motomini_dik::datafile::PathPoint;
use motomini_dik::dik::checks::preflight::{self, Clearance, Go, Input, Refusal, Verdict};
use motomini_dik::dik::guard::Guard;
use motomini_dik::dik::modes::path_mode::LiveCheck;
use motomini_dik::dik::StatusCode;
use motomini_dik::planner::approach;
use motomini_dik::reference::Reference;
use rosrust_msg::motomini_dik::Reference as ReferenceMsg;

use crate::reference_msg::{msg_path, reference_from_msg, PathWithLines};
use crate::Node;

impl Node {
    /// The reference of `msg` with the approach prepended when the arm is away from the start,
    /// checked (`dik::checks::preflight`); None for a degenerate path the arm is at.
    pub fn prepare(&mut self, msg: &ReferenceMsg) -> Result<Option<(Reference, PathWithLines)>, String> {
        let mut reference = reference_from_msg(msg)?;
        self.rd = self.desired_rotation(msg);
        if reference.has_orientation_track() {
            rosrust::ros_info!("{}: the tool orientation follows the reference point by point (the data file's roll/pitch/yaw, {:.3} rad of turn in total)", msg.path_file, reference.path_angle_rad());
        }
        // Away from the start: the approach planned and prepended (or refused).
        let mut path = msg_path(msg, reference.period_s());
        if let Some((r, p)) = self.plan_approach(msg, &reference, &path)? {
            reference = r;
            path = p;
        }
        let guard = self.current_guard();
        let p = &self.params;
        let q_arm_rad = self.shared.lock().unwrap().feedback.joint.map(|j| j.q).ok_or("no joint_states")?;
        let input = Input {
            arm: ArmSetup::new(&self.chain, &self.rd, &self.limiter),
            reference: &reference,
            points: &path.0,
            lines: &path.1,
            q_arm_rad,
            degenerate_path_m: p.degenerate_path_m,
            orientation_tolerance_rad: p.tracker.start_tolerance.1,
            options: FeasibilityOptions {
                singularity_halt: p.tracker.singularity.halt,
                ..FeasibilityOptions::default()
            },
            guard: &guard,
            on_path_collision: p.on_path_collision,
        };
        let started = Instant::now();
        let verdict = preflight::check(&input);
        let took_ms = started.elapsed().as_secs_f64() * 1e3;
        match verdict {
            Verdict::Go(go) => {
                self.log_go(msg, &go, took_ms);
                if let Some((r, _)) = go.retimed {
                    reference = r;
                }
                Ok(Some((reference, path)))
            }
            Verdict::AlreadyAtGoal { points, path_length_m, distance_m } => {
                rosrust::ros_info!(
                    "{}: a degenerate path ({points} point(s), {:.3} mm long, under ~degenerate_path_m {} mm): the tool is {:.3} mm from its goal: already at the goal, nothing to move",
                    msg.path_file,
                    path_length_m * 1e3,
                    p.degenerate_path_m * 1e3,
                    distance_m * 1e3
                );
                Ok(None)
            }
            Verdict::Refuse(r) => {
                let why = match &r {
                    Refusal::Infeasible(e) => {
                        format!(
                            "{}:{}: {r}",
                            msg.path_file,
                            e.line().map(|l| l.to_string()).unwrap_or_else(|| "?".into())
                        )
                    }
                    _ => format!("{}: {r}", msg.path_file),
                };
                self.out.stopped(r.code(), &why);
                Err(why)
            }
        }
    }

    /// The preflight's findings on a path that goes.
    fn log_go(&self, msg: &ReferenceMsg, go: &Go, took_ms: f64) {
        rosrust::ros_info!(
            "feasibility: all {} reference samples of {} reachable with the tool orientation, inside the joint limits, on a continuous joint path clear of singularities (largest joint step {:.4} rad; checked in {took_ms:.1} ms with the clearance)",
            go.samples,
            msg.path_file,
            go.max_joint_step_rad,
        );
        if let Some(w) = &go.timing_warning {
            rosrust::ros_info!("{}: as received: {w}", msg.path_file);
        }
        if let Some((_, t)) = &go.retimed {
            rosrust::ros_warn!(
                "{}: re-timed along the path for the joint speed limits ({} round(s)): every 25 ms interval within them; arrives {:.3} s later than received ({:.3} s instead of {:.3} s)",
                msg.path_file,
                t.rounds,
                t.delay_s,
                t.duration_s,
                t.planned_s
            );
        }
        match &go.clearance {
            Clearance::NoSpheres => {
                rosrust::ros_info!("clearance guard: no spheres (no ~scene, none on `obstacles` yet): it will check live ones as they come");
            }
            Clearance::Clear { lowest_m, spheres, margin_m } => {
                rosrust::ros_info!(
                "clearance: the whole arm stays {:.2} mm or more from the {spheres} sphere(s) along the whole path (margin arm.min_clearance_m {:.1} mm, certified between samples by the validity test)",
                lowest_m * 1e3,
                margin_m * 1e3
                );
            }
            Clearance::Blocked(b) => {
                rosrust::ros_warn!(
                    "{}: {b}: starting anyway (~on_path_collision: guard): the clearance guard will halt the arm there",
                    msg.path_file
                );
            }
        }
    }

    /// Before the checks: the arm away from the path's start (beyond ~start_tolerance_*): the
    /// approach planned (`planner::approach`, the whole-arm planner with a scene) and prepended to
    /// the path, so the preflight checks and the run cover it; `~approach: refuse`, or no plan,
    /// refuses before anything moves. Returns the new reference and path, None at the start.
    fn plan_approach(
        &self,
        msg: &ReferenceMsg,
        reference: &Reference,
        path: &(Vec<PathPoint>, Vec<usize>),
    ) -> Result<Option<(Reference, PathWithLines)>, String> {
        let p = &self.params;
        if path.0.is_empty() || reference.path_length_m() < p.degenerate_path_m {
            return Ok(None); // a degenerate path: the preflight's rule
        }
        let q_arm = {
            let s = self.shared.lock().unwrap();
            s.feedback.start_position().or(s.feedback.joint.map(|j| j.q)).ok_or("no joint_states")?
        };
        let start_rotation = reference.desired_of_sample(0).rotation_or(&self.rd);
        let (tol_m, tol_rad) = p.tracker.start_tolerance;
        let refuse = |why: String| {
            let why =
                format!("{}: refused before moving (robot_enable not called, nothing sent): {why}", msg.path_file);
            self.out.stopped(StatusCode::StoppedFault, &why);
            why
        };
        let started = Instant::now();
        // The arm of `robot_description` (the guard's model: the tool's volumes included).
        let planned = approach::plan(
            self.guard.model(),
            &q_arm,
            &path.0[0],
            &start_rotation,
            p.scene.as_ref(),
            p.approach,
            tol_m,
            tol_rad,
        )
        .map_err(|e| refuse(e.to_string()))?;
        let Some(a) = planned else { return Ok(None) };
        rosrust::ros_info!(
            "{a}: planned in {:.0} ms; it runs as the first part of the checked motion",
            started.elapsed().as_secs_f64() * 1e3
        );
        let (points, lines) = approach::prepend(&a, &path.0, &path.1);
        let r = Reference::from_path(&points, reference.period_s())
            .and_then(|r| r.with_source_lines(&lines))
            .map_err(|e| refuse(format!("the approach and the path: {e}")))?;
        if let Some(note) = r.retiming_note() {
            rosrust::ros_info!("approach and path: {note}");
        }
        Ok(Some((r, (points, lines))))
    }

    /// The clearance guard with the spheres known now: the scene's and the live ones.
    pub fn current_guard(&self) -> Guard {
        let mut guard = self.guard.clone();
        let (_, live) = self.shared.lock().unwrap().obstacles(crate::now_s());
        if let Err(e) = guard.apply_update((*live).clone()) {
            rosrust::ros_err!("obstacles: {e}: holding the arm until a usable message");
        }
        guard
    }

    /// The path modes' live-obstacle check: the current guard, the live obstacles judged over
    /// the window a motion runs before a stop takes effect (the delay assumed, the period).
    pub fn live_check(&self) -> LiveCheck {
        let p = &self.params;
        let window_s = self.guard.config().command_window_s(p.tracker.latency.assumed_s(), p.session.period_s);
        LiveCheck::new(self.current_guard(), window_s)
    }
}
