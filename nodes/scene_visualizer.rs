//! `scene_visualizer`: what RViz shows of a run's paths (launch/visualization.launch,
//! `rviz:=true`).
//!
//! Publishes latched on `visualization_marker_array` (visualization_msgs/MarkerArray), in the
//! planning frame: start and goal and the planned path as a line (from the data file) and the
//! actual tool path as a line (forward kinematics of `joint_states`, `tool0` in `base`),
//! republished at `~rate` while the arm moves. The obstacles are not drawn here: the trajectory
//! node publishes what its clearance guard checks on `~guarded_scene`
//! (`motomini_dik_ros::guard_view`), which config/motomini.rviz displays.
//!
//! Parameters:
//! - `~frame` (default `base`): the planning frame, the markers' frame.
//! - `~path_file` (optional): the data file of the planned path.
//! - `~rate` (Hz, default 5): how often the actual path is republished when it changed.
//! - `~min_step` (m, default 0.001): spacing of the actual path's points.
//!
//! A missing or bad file or parameter: the error names it and the node exits with status 1.

use std::sync::{Arc, Mutex};

use motomini_dik::datafile;
use motomini_dik::kinematics::{joint_vector_by_name, Chain};
use motomini_dik_ros::node::params::{self, param_f64, param_string_or};
use motomini_dik_ros::node::{help, shutdown, start};
use motomini_dik_ros::viz::{self, PathTrace};
use rosrust_msg::sensor_msgs::JointState;
use rosrust_msg::visualization_msgs::MarkerArray;

struct Settings {
    frame: String,
    path_file: String,
    rate_hz: f64,
    min_step_m: f64,
}

fn read_settings() -> Result<Settings, String> {
    let frame = param_string_or("~frame", "base", "the planning frame: the markers' frame")?;
    // The scene file this node once drew: set by an older launch file, it is said, not drawn.
    if !params::describing_now() && rosrust::param("~scene").is_some_and(|p| p.exists().unwrap_or(false)) {
        rosrust::ros_warn!(
            "parameter ~scene is not read: the obstacles are drawn from the clearance guard by smooth_trajectory_generation (~guarded_scene)"
        );
    }
    let path_file = param_string_or("~path_file", "", "the data file of the planned path; \"\": none drawn")?;
    let rate_hz =
        param_f64("~rate", 5.0, "how often the actual path is republished when it changed (Hz), in (0, 100]")?;
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 100.0) {
        return Err(format!("parameter ~rate: {rate_hz} Hz must be in (0, 100]"));
    }
    let min_step_m = param_f64("~min_step", 0.001, "spacing of the actual path's points (m), > 0")?;
    if !(min_step_m.is_finite() && min_step_m > 0.0) {
        return Err(format!("parameter ~min_step: {min_step_m} m must be > 0"));
    }
    Ok(Settings { frame, path_file, rate_hz, min_step_m })
}

fn run() -> Result<(), String> {
    let Settings { frame, path_file, rate_hz, min_step_m } = read_settings()?;
    let planned: Vec<_> = if path_file.is_empty() {
        Vec::new()
    } else {
        datafile::read(&path_file).map_err(|e| e.to_string())?.iter().map(|p| p.position_m).collect()
    };
    let chain = Chain::motomini().map_err(|e| e.to_string())?;
    let names: Vec<String> = chain.joint_names().iter().map(|s| s.to_string()).collect();

    let mut publisher = rosrust::publish::<MarkerArray>("visualization_marker_array", 2)
        .map_err(|e| format!("cannot advertise visualization_marker_array: {e}"))?;
    publisher.set_latching(true);

    let trace = Arc::new(Mutex::new((PathTrace::new(min_step_m, 5000), false)));
    let trace_cb = Arc::clone(&trace);
    let warned = Arc::new(Mutex::new(false));
    let _sub = rosrust::subscribe("joint_states", 10, move |msg: JointState| {
        let q = match joint_vector_by_name(&names, &msg.name, &msg.position) {
            Ok(q) => q,
            Err(e) => {
                let mut w = warned.lock().expect("warned lock");
                if !*w {
                    rosrust::ros_warn!("joint_states: {e}: not drawn");
                    *w = true;
                }
                return;
            }
        };
        let p = chain.forward(&q).translation.vector;
        let mut t = trace_cb.lock().expect("trace lock");
        t.0.push(p);
        t.1 = true;
    })
    .map_err(|e| format!("cannot subscribe joint_states: {e}"))?;

    let send = |publisher: &mut rosrust::Publisher<MarkerArray>, actual: &[_]| {
        let mut array = viz::marker_array(&frame, &planned, actual);
        let stamp = rosrust::now();
        for m in &mut array.markers {
            m.header.stamp = stamp;
        }
        if let Err(e) = publisher.send(array) {
            rosrust::ros_warn!("cannot publish markers: {e}");
        }
    };
    send(&mut publisher, &[]);
    rosrust::ros_info!(
        "planned path of {} points, in frame {frame}; latched on visualization_marker_array",
        planned.len()
    );
    let rate = rosrust::rate(rate_hz);
    while rosrust::is_ok() {
        let actual = {
            let mut t = trace.lock().expect("trace lock");
            let changed = std::mem::replace(&mut t.1, false);
            changed.then(|| t.0.points())
        };
        if let Some(points) = actual {
            send(&mut publisher, &points);
        }
        rate.sleep();
    }
    Ok(())
}

const ABOUT: &str = "what RViz shows of a run's paths: start and goal, the planned path and the actual tool path (forward kinematics of joint_states), latched on visualization_marker_array (the obstacles the guard checks: smooth_trajectory_generation's ~guarded_scene). Exit status: 0 shut down, 1 a bad file or parameter, or no master.";

fn main() {
    help::print_and_exit_if_requested("scene_visualizer", ABOUT, || read_settings().map(drop));
    start::init_or_exit("scene_visualizer", true, 1);
    if let Err(e) = run() {
        rosrust::ros_err!("scene_visualizer: {e}");
        eprintln!("scene_visualizer: {e}");
        std::thread::sleep(std::time::Duration::from_millis(300));
        shutdown::leave_graph();
        std::process::exit(1);
    }
    shutdown::leave_graph();
}
