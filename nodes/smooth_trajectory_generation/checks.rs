//! The checks before anything moves (robot_enable not called, nothing sent): the approach to
//! the path's start planned or refused, the whole reference checked for reach, joint limits,
//! continuity, singularities and joint speeds (re-timed when it must be), a degenerate path,
//! the whole arm's clearance along the path.

use std::sync::Arc;
use std::time::Instant;

use motomini_dik::datafile::PathPoint;
use motomini_dik::dik::approach;
use motomini_dik::dik::feasibility::{self, FeasibilityOptions};
use motomini_dik::dik::guard::Guard;
use motomini_dik::dik::{retime, StatusCode};
use motomini_dik::kinematics::JointVector;
use motomini_dik::reference::Reference;
use rosrust_msg::motomini_dik::Reference as ReferenceMsg;

use crate::config::OnPathCollision;
use crate::reference_msg::{msg_path, reference_from_msg, PathWithLines};
use crate::Node;

/// What the checks before any motion decided.
enum Preflight {
    /// Feasible: enable the servos and track. The IK joint path of every reference sample, and
    /// the reference re-timed along the path for the joint speed limits when it had to be.
    Go(Vec<JointVector>, Option<Reference>),
    /// A degenerate path (one point, or shorter than ~degenerate_path_m) the arm is already at.
    AlreadyAtGoal,
}

impl Node {
    /// The reference of `msg` with the approach prepended when the arm is away from the start,
    /// checked (`preflight`, `clearance_preflight`); None for a degenerate path the arm is at.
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
        // Before anything moves: the whole reference checked; a degenerate path ends here.
        let q_path = match self.preflight(msg, &reference, &path)? {
            Preflight::Go(q_path, retimed) => {
                if let Some(r) = retimed {
                    reference = r;
                }
                q_path
            }
            Preflight::AlreadyAtGoal => return Ok(None),
        };
        self.clearance_preflight(msg, &reference, &q_path)?;
        Ok(Some((reference, path)))
    }

    /// Runs before robot_enable (nothing has moved, the servos are as they were): a degenerate
    /// path the arm is at ends the run; one it is not at, or a reference the arm cannot follow
    /// (`dik::feasibility`: IK with the tool orientation and the joint limits at every sample,
    /// on a continuous joint path), is refused with the data-file line, time and joint. Where the
    /// planned timing needs more than the joint speed limits, a warning says how much later the
    /// arm will arrive.
    fn preflight(
        &self,
        msg: &ReferenceMsg,
        reference: &Reference,
        path: &(Vec<PathPoint>, Vec<usize>),
    ) -> Result<Preflight, String> {
        let q_arm = self.shared.lock().unwrap().feedback.joint.map(|j| j.q).ok_or("no joint_states")?;
        let p = &self.params;
        let started = Instant::now();
        match feasibility::preflight(
            &self.chain,
            reference,
            &self.rd,
            &self.limiter,
            &q_arm,
            p.degenerate_path_m,
            p.tracker.start_tolerance.1,
            &FeasibilityOptions { singularity_halt: p.tracker.singularity.halt, ..FeasibilityOptions::default() },
        ) {
            feasibility::Preflight::Go(f) => {
                rosrust::ros_info!(
                    "feasibility: all {} reference samples of {} reachable with the tool orientation, inside the joint limits, on a continuous joint path clear of singularities (largest joint step {:.4} rad; checked in {:.1} ms)",
                    reference.samples().len(),
                    msg.path_file,
                    f.max_joint_step_rad,
                    started.elapsed().as_secs_f64() * 1e3
                );
                if f.worst_speed_ratio <= 1.0 || path.0.len() < 2 {
                    return Ok(Preflight::Go(f.q_rad, None));
                }
                // Faster than the joints allow: slowed along the path (dik::retime), not cut
                // short by the loop's velocity scaling.
                if let Some(w) = f.timing_warning(&self.chain.joint_names()) {
                    rosrust::ros_info!("{}: as received: {w}", msg.path_file);
                }
                self.retime_for_speeds(msg, reference, path, &q_arm).map(|(q, r)| Preflight::Go(q, Some(r)))
            }
            feasibility::Preflight::AlreadyAtGoal { path_length_m, distance_m } => {
                rosrust::ros_info!(
                    "{}: a degenerate path ({} point(s), {:.3} mm long, under ~degenerate_path_m {} mm): the tool is {:.3} mm from its goal: already at the goal, nothing to move",
                    msg.path_file,
                    msg.path_points.len(),
                    path_length_m * 1e3,
                    p.degenerate_path_m * 1e3,
                    distance_m * 1e3
                );
                Ok(Preflight::AlreadyAtGoal)
            }
            feasibility::Preflight::DegenerateElsewhere { path_length_m, distance_m, angle_rad } => {
                let why = format!(
                    "{}: refused before moving (robot_enable not called, nothing sent): a degenerate path ({} point(s), {:.3} mm long, under ~degenerate_path_m {} mm) has no timing for a move, and the tool is {:.2} mm, {:.4} rad from its point: give a path from the arm's position",
                    msg.path_file,
                    msg.path_points.len(),
                    path_length_m * 1e3,
                    p.degenerate_path_m * 1e3,
                    distance_m * 1e3,
                    angle_rad
                );
                self.out.stopped(StatusCode::StoppedFault, &why);
                Err(why)
            }
            feasibility::Preflight::Refuse(e) => {
                let why = format!(
                    "{}:{}: refused before moving (robot_enable not called, nothing sent): {e}",
                    msg.path_file,
                    e.line().map(|l| l.to_string()).unwrap_or_else(|| "?".into())
                );
                self.out.stopped(StatusCode::StoppedFault, &why);
                Err(why)
            }
        }
    }

    /// Before the checks: the arm away from the path's start (beyond ~start_tolerance_*): the
    /// approach planned (`dik::approach`, the whole-arm planner with a scene) and prepended to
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
        let planned = approach::plan(
            &self.chain,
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

    /// The reference of `msg`'s path points re-timed along the path until every sample interval
    /// is within the joint speed limits (`dik::retime`), with the exact arrival delay logged; or
    /// the refusal naming the line.
    fn retime_for_speeds(
        &self,
        msg: &ReferenceMsg,
        reference: &Reference,
        (points, lines): &(Vec<PathPoint>, Vec<usize>),
        q_arm: &JointVector,
    ) -> Result<(Vec<JointVector>, Reference), String> {
        let p = &self.params;
        let options =
            FeasibilityOptions { singularity_halt: p.tracker.singularity.halt, ..FeasibilityOptions::default() };
        match retime::follow_joint_speeds(
            &self.chain,
            points,
            lines,
            reference.period_s(),
            &self.rd,
            &self.limiter,
            q_arm,
            &options,
        ) {
            Ok(r) => {
                rosrust::ros_warn!(
                    "{}: re-timed along the path for the joint speed limits ({} round(s)): every 25 ms interval within them; arrives {:.3} s later than received ({:.3} s instead of {:.3} s)",
                    msg.path_file,
                    r.rounds,
                    r.delay_s(),
                    r.reference.duration_s(),
                    r.planned_s
                );
                Ok((r.feasibility.q_rad, r.reference))
            }
            Err(e) => {
                let why =
                    format!("{}: refused before moving (robot_enable not called, nothing sent): {e}", msg.path_file);
                self.out.stopped(StatusCode::StoppedFault, &why);
                Err(why)
            }
        }
    }

    /// The clearance guard with the spheres known now: the scene's and the live ones.
    pub fn current_guard(&self) -> Guard {
        let mut guard = self.guard.clone();
        let live = Arc::clone(&self.shared.lock().unwrap().live);
        if let Err(e) = guard.apply_update((*live).clone()) {
            rosrust::ros_err!("obstacles: {e}: holding the arm until a usable message");
        }
        guard
    }

    /// Before robot_enable: the whole arm along the reference's IK joint path (`q_path`, one
    /// configuration a sample) against every sphere known now, continuously between samples.
    /// A path that would take a link within the margin is refused naming the data-file line,
    /// the link and the sphere (`~on_path_collision: refuse`), or only warned about (`guard`:
    /// the online guard will halt the arm there).
    fn clearance_preflight(
        &self,
        msg: &ReferenceMsg,
        reference: &Reference,
        q_path: &[JointVector],
    ) -> Result<(), String> {
        let guard = self.current_guard();
        if let Some(why) = guard.hold() {
            let why = format!("{}: refused before moving (robot_enable not called, nothing sent): the obstacles input cannot be used safely: {why}", msg.path_file);
            self.out.stopped(StatusCode::StoppedCollision, &why);
            return Err(why);
        }
        if guard.spheres().is_empty() {
            rosrust::ros_info!("clearance guard: no spheres (no ~scene, none on `obstacles` yet): it will check live ones as they come");
            return Ok(());
        }
        let started = Instant::now();
        match guard.check_path(q_path) {
            Ok(lowest_m) => {
                rosrust::ros_info!(
                    "clearance: the whole arm stays {:.2} mm or more from the {} sphere(s) along the whole path (margin arm.min_clearance_m {:.1} mm, certified between samples; {:.1} ms)",
                    lowest_m * 1e3,
                    guard.spheres().len(),
                    guard.config().margin_m * 1e3,
                    started.elapsed().as_secs_f64() * 1e3
                );
                Ok(())
            }
            Err(c) => {
                let t_s = (c.segment + 1) as f64 * reference.period_s();
                let at = reference.source_of(t_s).map(|src| src.to_string()).unwrap_or_else(|| "line ?".into());
                let what = format!("{}: {at}: the whole arm would come too close to a sphere: {c} (reference sample {} at t = {t_s:.3} s)", msg.path_file, c.segment + 1);
                match self.params.on_path_collision {
                    OnPathCollision::Refuse => {
                        let why = format!("{what}: refused before moving (robot_enable not called, nothing sent; ~on_path_collision: guard would start and halt there)");
                        self.out.stopped(StatusCode::StoppedCollision, &why);
                        Err(why)
                    }
                    OnPathCollision::Guard => {
                        rosrust::ros_warn!("{what}: starting anyway (~on_path_collision: guard): the clearance guard will halt the arm there");
                        Ok(())
                    }
                }
            }
        }
    }
}
