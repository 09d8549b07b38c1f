//! Start-up: the parameters, the kinematics, the subscriptions (their callbacks fill
//! [`Shared`]: the driver's feedback for the library's stop rules, the reference, the live
//! obstacles), the publishers and the clearance guard, with the thread that publishes what it
//! checks on `~guarded_scene` (`motomini_dik_ros::guard_view`).

use std::sync::{Arc, Mutex};

use motomini_dik::arm::model::ArmRadii;
use motomini_dik::arm::scene::ArmParams;
use motomini_dik::dik::guard::{Guard, LiveSet};
use motomini_dik::dik::modes::supervisor::{link_fault_stop, refusal_stop, JointSample, StatusSample};
use motomini_dik::frames::FrameTree;
use motomini_dik::motoros::driver::motoman::LINK_FAULT_RESULT;
use motomini_dik_ros::diagnostics::{self, TrackerHealth};
use motomini_dik_ros::guard_view;
use motomini_dik_ros::node::frames as tf;
use nalgebra::Matrix3;
use rosrust_msg::industrial_msgs::RobotStatus;
use rosrust_msg::motomini_dik::{MotionRefused, Reference as ReferenceMsg};
use rosrust_msg::sensor_msgs::JointState;
use rosrust_msg::visualization_msgs::MarkerArray;

use crate::config::{self, Mode, Params};
use crate::ros_io::Outputs;
use crate::shared::{Shared, SharedState};
use crate::{now_s, obstacles, params, robot_model, Node};

/// How often `~guarded_scene` is checked for a change (published only then).
const GUARD_VIEW_PERIOD: std::time::Duration = std::time::Duration::from_millis(100);

fn subscribe_joint_states(shared: &SharedState, names: Vec<String>) -> Result<rosrust::Subscriber, String> {
    let shared = shared.clone();
    rosrust::subscribe("joint_states", 10, move |msg: JointState| {
        let received_s = now_s();
        let q = match motomini_dik::kinematics::joint_vector_by_name(&names, &msg.name, &msg.position) {
            Ok(q) => q,
            Err(e) => {
                shared.lock().unwrap().feedback.joint_names_error = Some(format!("joint_states: {e}"));
                return;
            }
        };
        let stamp = msg.header.stamp.seconds();
        let stamp_s = if stamp > 0.0 { stamp } else { received_s };
        shared.lock().unwrap().feedback.record_joints(JointSample { stamp_s, received_s, q });
    })
    .map_err(|e| format!("subscribe joint_states: {e}"))
}

fn subscribe_robot_status(shared: &SharedState) -> Result<rosrust::Subscriber, String> {
    let shared = shared.clone();
    rosrust::subscribe("robot_status", 10, move |msg: RobotStatus| {
        // Values outside the TriState enum or UNKNOWN where one is needed: unsafe
        // (supervisor::robot_status_fault, the same rule in every mode).
        let sample = StatusSample::from_tri_states(
            now_s(),
            msg.e_stopped.val.into(),
            msg.drives_powered.val.into(),
            msg.motion_possible.val.into(),
            msg.in_error.val.into(),
            msg.in_motion.val.into(),
            msg.error_code,
        );
        shared.lock().unwrap().feedback.record_status(sample);
    })
    .map_err(|e| format!("subscribe robot_status: {e}"))
}

/// A point the controller refused (3011 from a real controller included, which robot_status
/// never shows), or a motion the driver ended because a link failed (its LINK_FAULT result:
/// named as the lost link, `supervisor::link_fault_stop`): the stream is over.
fn subscribe_motion_refused(shared: &SharedState) -> Result<rosrust::Subscriber, String> {
    let shared = shared.clone();
    rosrust::subscribe("motion_refused", 10, move |msg: MotionRefused| {
        if msg.sequence < 0 {
            return; // a control command (robot_enable's answer is read from the service)
        }
        let stop = if msg.result == LINK_FAULT_RESULT {
            // Not the controller's refusal: the driver ended the motion because a link failed.
            link_fault_stop(&msg.request, msg.sequence, &msg.text, msg.header.stamp.seconds())
        } else {
            let why = format!("MotoROS refused {} {}: {}", msg.request, msg.sequence, msg.text);
            refusal_stop(msg.result, msg.subcode, &why)
        };
        rosrust::ros_err!("{}", stop.1);
        shared.lock().unwrap().feedback.refused = Some(stop);
    })
    .map_err(|e| format!("subscribe motion_refused: {e}"))
}

/// Live obstacles for the clearance guard: each message parsed and applied in the subscriber's
/// thread (refused markers logged by index and field, the others apply; what cannot be used
/// safely holds the arm), then swapped in whole under the lock.
fn subscribe_obstacles(
    shared: &SharedState,
    p: &Params,
    frames: Arc<Mutex<FrameTree>>,
) -> Result<rosrust::Subscriber, String> {
    let shared = shared.clone();
    let frame = p.base_frame.clone();
    let set = Mutex::new(LiveSet::new(p.marker_spheres).with_motion_limits(p.guard.motion_limits()));
    rosrust::subscribe(obstacles::TOPIC, 10, move |msg: MarkerArray| {
        let (report, update) = {
            let mut set = set.lock().unwrap();
            let report = obstacles::apply_to_set(&mut set, &frame, &frames.lock().unwrap(), &msg);
            (report, Arc::new(set.snapshot()))
        };
        const LOGGED: usize = 10;
        for e in report.refused.iter().take(LOGGED) {
            rosrust::ros_err!("obstacles: marker refused and skipped (the message's other markers apply): {e}");
        }
        if report.refused.len() > LOGGED {
            rosrust::ros_err!("obstacles: {} more markers of the message refused", report.refused.len() - LOGGED);
        }
        if let Some(why) = &update.hold {
            rosrust::ros_err!("obstacles: holding the arm until a usable message: {why}");
        }
        let mut s = shared.lock().unwrap();
        s.live = update;
        s.live_version += 1;
    })
    .map_err(|e| format!("subscribe {}: {e}", obstacles::TOPIC))
}

fn subscribe_reference(shared: &SharedState) -> Result<rosrust::Subscriber, String> {
    let shared = shared.clone();
    rosrust::subscribe("reference", 1, move |msg: ReferenceMsg| {
        shared.lock().unwrap().reference = Some(msg);
    })
    .map_err(|e| format!("subscribe reference: {e}"))
}

/// The guard's arm: the robot description's (its collision geometry; the scene's radii for
/// the links without), in the scene's frame, or in ~base_frame without a scene.
fn clearance_guard(p: &Params) -> Result<Guard, String> {
    let (frame, spheres, radii) = match &p.scene {
        Some(sc) => (sc.frame.as_str(), sc.obstacles.as_slice(), ArmRadii::of(&sc.arm)),
        None => (p.base_frame.as_str(), &[][..], ArmRadii::of(&ArmParams::default())),
    };
    let model = robot_model::arm_model_from_param(&p.robot_description, frame, &p.tip_frame, &radii)
        .map_err(|e| format!("clearance guard: {e} (the parameter is named by ~robot_description_param)"))?;
    let guard = match &p.scene {
        Some(sc) => Guard::new(model, frame, spheres, p.guard.clone())
            .map(|g| g.with_shapes(sc.shapes.clone()))
            .map_err(|e| format!("parameter ~scene: {}: {e}", p.scene_file))?,
        None => Guard::new(model, frame, spheres, p.guard.clone())
            .map_err(|e| format!("clearance guard in ~base_frame {}: {e}", p.base_frame))?,
    };
    match &p.scene {
        Some(sc) => {
            rosrust::ros_info!(
            "clearance guard: {} sphere(s){} of {} and live ones on `obstacles`; margin {:.1} mm, slowing from {:.1} mm",
            sc.obstacles.len(),
            match sc.shapes.len() {
                0 => String::new(),
                n => format!(" and {n} shape(s)"),
            },
            p.scene_file,
            p.guard.margin_m * 1e3,
            p.guard.slow_distance_m * 1e3
            );
        }
        None => {
            rosrust::ros_info!(
                "clearance guard: no ~scene: live spheres on `obstacles` only; margin {:.1} mm",
                p.guard.margin_m * 1e3
            );
        }
    }
    Ok(guard)
}

/// The threads that publish off the loop: `~guarded_scene` (what the guard checks) and
/// `/diagnostics` (the tracker's health).
fn publish_views(p: &Params, guard: &Guard, shared: &SharedState, out: &Outputs) -> Result<(), String> {
    let (live_of, reported) = (shared.clone(), Arc::clone(&out.reported));
    guard_view::spawn(
        guard.frame().to_string(),
        guard.scene_spheres().to_vec(),
        guard.scene_shapes().to_vec(),
        move || reported.lock().unwrap().guard.clone(),
        move || live_of.lock().unwrap().obstacles(now_s()),
        GUARD_VIEW_PERIOD,
        (guard.config().clone(), p.session.period_s),
    )?;
    let reported = Arc::clone(&out.reported);
    let mode = match p.mode {
        Mode::Streaming => "streaming",
        Mode::Position => "position",
        Mode::Trajectory => "trajectory",
    };
    let node = rosrust::name();
    diagnostics::spawn(move || {
        let r = reported.lock().unwrap();
        let health = TrackerHealth {
            mode: mode.to_string(),
            status: r.code.map(|c| (c.name().to_string(), c.code() as u8, r.message.clone())),
            stopped: r.code.is_some_and(|c| c.is_stop()),
            tracking_error_m: r.tracking_error_m,
            clearance_m: r.guard.clearance_m,
            last_halt: r.guard.last_halt.as_ref().map(|h| h.to_string()),
            halts: r.guard.halts,
        };
        vec![diagnostics::tracker_status(&node, &health)]
    })
}

/// The node and the subscriptions to keep alive.
pub fn setup() -> Result<(Node, Vec<rosrust::Subscriber>), String> {
    let params = config::read_params()?;
    // Set with another type (e.g. an integer) is an error naming the parameter, not a fallback.
    let (chain, from_param) = params::robot_chain(&params.robot_description, &params.base_frame, &params.tip_frame)
        .map_err(|e| format!("{e} (the parameter is named by ~robot_description_param)"))?;
    if from_param {
        rosrust::ros_info!(
            "kinematics from parameter {} ({} -> {})",
            params.robot_description,
            params.base_frame,
            params.tip_frame
        );
    } else {
        rosrust::ros_warn!("parameter {} not set: using the bundled MotoMINI URDF", params.robot_description);
    }
    let limiter = config::limiter(&chain, &params)?;
    let joint_names: Vec<String> = chain.joint_names().iter().map(|s| s.to_string()).collect();
    let shared = Arc::new(Mutex::new(Shared::default()));
    let frames = Arc::new(Mutex::new(FrameTree::default()));
    let mut subs = vec![
        subscribe_joint_states(&shared, joint_names.clone())?,
        subscribe_robot_status(&shared)?,
        subscribe_motion_refused(&shared)?,
        subscribe_obstacles(&shared, &params, frames.clone())?,
        subscribe_reference(&shared)?,
    ];
    subs.extend(tf::subscribe(&frames)?);
    let out = Outputs::advertise(&joint_names, &params.base_frame)?;
    let guard = clearance_guard(&params)?;
    subs.push(crate::cloud_input::subscribe(&shared, &params.cloud, &guard, frames.clone())?);
    publish_views(&params, &guard, &shared, &out)?;
    let rd = Matrix3::identity();
    Ok((Node { params, shared, out, chain, rd, limiter, guard }, subs))
}
