//! Path Planning Input (paper Fig. 1): reads the data file, turns (p_e, Δt) into the timed
//! reference (p_e, v_e) every `~period` (and, with the file's roll/pitch/yaw columns, the timed
//! orientation (R_d, ω_d): `motomini_dik::reference`), and publishes it once, latched, on
//! `reference` (`motomini_dik/Reference`): the trajectory node, late joiners and
//! `rosbag record` all get it.
//!
//! Parameters (config/path_planning_input.yaml documents each):
//! `~path_file` (required), `~period` (0.025 s), `~frame_id` (`base`),
//! `~orientation` (`tool_down` | `current` | [roll, pitch, yaw] rad).
//!
//! Orientation: a data file without roll/pitch/yaw columns holds `~orientation` over the whole
//! path. A file with them is tracked as planned, point by point (`per_point_orientation`): the
//! columns are part of the plan (a whole-arm plan's clearance to the obstacles holds only with
//! them), so they win. `~orientation: tool_down` (the default, which the yaml sets) is then not
//! used, and the log says so; `current` or a [roll, pitch, yaw] list conflicts with the
//! columns and is an error naming the parameter and the file (exit 1, nothing published):
//! unset it, or write the file without the columns to hold one orientation.
//! A bad file or parameter: the error names the file, line and field (or the parameter), and
//! the node exits with status 1.

use motomini_dik::datafile::{self, NumberedPath};
use motomini_dik::kinematics::tool_down_rotation;
use motomini_dik::reference::{path_rotations, Reference, ReferenceError};
use motomini_dik_ros::node::params::{self, param_f64, param_string, param_string_or};
use motomini_dik_ros::node::{help, shutdown, start};
use nalgebra::{Rotation3, UnitQuaternion};
use rosrust_msg::geometry_msgs::{Point, Quaternion, Vector3 as RosVector3};
use rosrust_msg::motomini_dik::{Reference as ReferenceMsg, ReferencePoint};
use rosrust_msg::std_msgs::Header;

#[derive(Clone, Copy)]
enum Orientation {
    ToolDown,
    Current,
    Rpy([f64; 3]),
}

fn orientation_param() -> Result<Orientation, String> {
    let name = "~orientation";
    if params::describe(
        "~orientation",
        "string or list of 3 numbers",
        "tool_down",
        "tool orientation held along a data file without roll/pitch/yaw columns: tool_down, current (the arm's at the start) or [roll, pitch, yaw] (rad); a file with the columns is tracked as planned",
    ) {
        return Ok(Orientation::ToolDown);
    }
    let p = rosrust::param(name).ok_or_else(|| format!("parameter {name}: invalid name"))?;
    if !p.exists().unwrap_or(false) {
        return Ok(Orientation::ToolDown);
    }
    if let Ok(s) = p.get::<String>() {
        return match s.as_str() {
            "tool_down" => Ok(Orientation::ToolDown),
            "current" => Ok(Orientation::Current),
            other => {
                Err(format!("parameter {name}: `{other}`: expected `tool_down`, `current` or [roll, pitch, yaw] (rad)"))
            }
        };
    }
    match p.get::<Vec<f64>>() {
        Ok(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => Ok(Orientation::Rpy([v[0], v[1], v[2]])),
        _ => Err(format!(
            "parameter {name}: expected `tool_down`, `current` or a list of 3 angles [roll, pitch, yaw] (rad)"
        )),
    }
}

/// The data file's path as the reference sampled every `period_s`, each sample naming its line.
fn load_reference(path_file: &str, period_s: f64) -> Result<(NumberedPath, Reference), String> {
    let numbered = datafile::read_numbered(path_file).map_err(|e| e.to_string())?;
    let reference = Reference::from_path(&numbered.points, period_s).map_err(|e| match &e {
        // A data file cannot mix widths (read_numbered refuses it); name the line anyway.
        ReferenceError::MixedOrientation { index, .. } | ReferenceError::NonFiniteRpy { index } => {
            format!("{path_file}:{}: {e}", numbered.lines[*index])
        }
        _ => format!("{path_file}: {e}"),
    })?;
    let reference = reference.with_source_lines(&numbered.lines).map_err(|e| format!("{path_file}: {e}"))?;
    // dt shorter than the period (or corners between samples): re-timed to keep the geometry.
    if let Some(note) = reference.retiming_note() {
        rosrust::ros_warn!("{path_file}: {note}");
    }
    Ok((numbered, reference))
}

/// A file with roll/pitch/yaw columns is tracked as planned: `~orientation` may only be the default.
fn check_orientation(orientation: Orientation, path_file: &str) -> Result<(), String> {
    match orientation {
        Orientation::ToolDown => {
            rosrust::ros_info!("{path_file}: roll/pitch/yaw columns: the tool orientation is tracked point by point as planned (~orientation tool_down, the default, is not used)");
        }
        Orientation::Current => return Err(format!(
            "parameter ~orientation: `current` conflicts with the roll/pitch/yaw columns of {path_file}, which are tracked as planned: unset ~orientation, or write the file without the columns to hold one orientation"
        )),
        Orientation::Rpy([r, p, y]) => return Err(format!(
            "parameter ~orientation: [{r}, {p}, {y}] conflicts with the roll/pitch/yaw columns of {path_file}, which are tracked as planned: unset ~orientation, or write the file without the columns to hold one orientation"
        )),
    }
    Ok(())
}

/// The `reference` message: the samples, and the path as planned (points, orientations, times, lines).
fn reference_msg(
    numbered: &NumberedPath,
    reference: &Reference,
    orientation: Orientation,
    path_file: &str,
    frame_id: String,
    period_s: f64,
) -> Result<ReferenceMsg, String> {
    let points = &numbered.points;
    let per_point = reference.has_orientation_track();
    let rotation = match orientation {
        Orientation::ToolDown | Orientation::Current => tool_down_rotation(),
        Orientation::Rpy([r, p, y]) => Rotation3::from_euler_angles(r, p, y),
    };
    let held = UnitQuaternion::from_rotation_matrix(&rotation);
    let quaternion = |q: &UnitQuaternion<f64>| Quaternion { x: q.i, y: q.j, z: q.k, w: q.w };
    let vector = |v: &nalgebra::Vector3<f64>| RosVector3 { x: v.x, y: v.y, z: v.z };
    Ok(ReferenceMsg {
        header: Header { seq: 0, stamp: rosrust::now(), frame_id },
        path_file: path_file.to_string(),
        period_s,
        duration_s: reference.duration_s(),
        orientation: quaternion(&held),
        hold_current_orientation: matches!(orientation, Orientation::Current),
        per_point_orientation: per_point,
        points: reference
            .samples()
            .iter()
            .enumerate()
            .map(|(k, s)| {
                // Without a track: the held orientation at rest (the message's documented filler).
                let (q, w) = match reference.orientations().get(k) {
                    Some(o) => (o.rotation, o.angular_velocity_rad_s),
                    None => (held, nalgebra::Vector3::zeros()),
                };
                ReferencePoint {
                    time_from_start_s: s.time_s,
                    position: Point { x: s.position_m.x, y: s.position_m.y, z: s.position_m.z },
                    velocity: vector(&s.velocity_m_s),
                    orientation: quaternion(&q),
                    angular_velocity: vector(&w),
                }
            })
            .collect(),
        path_points: points.iter().map(|p| Point { x: p.position_m.x, y: p.position_m.y, z: p.position_m.z }).collect(),
        path_orientations: match path_rotations(points).map_err(|e| format!("{path_file}: {e}"))? {
            Some(rotations) => rotations.iter().map(quaternion).collect(),
            None => Vec::new(),
        },
        path_times_s: reference.path_times_s().to_vec(),
        // The trajectory node's feasibility pass names the data-file line of a refused sample.
        path_lines: numbered.lines.iter().map(|&l| l as u32).collect(),
    })
}

struct Settings {
    path_file: String,
    period_s: f64,
    frame_id: String,
    orientation: Orientation,
}

fn read_settings() -> Result<Settings, String> {
    let path_file =
        param_string("~path_file", "required", "the data file to track (x y z dt [roll pitch yaw] per line)")?;
    let path_file = match path_file {
        Some(f) => f,
        None if params::describing_now() => String::new(),
        None => return Err("parameter ~path_file: required (the data file to track)".into()),
    };
    let period_s = param_f64("~period", 0.025, "sample period of the reference (s), in (0, 1]")?;
    if !(period_s > 0.0 && period_s <= 1.0) {
        return Err(format!("parameter ~period: {period_s} s must be in (0, 1]"));
    }
    let frame_id = param_string_or("~frame_id", "base", "frame_id of the reference (the data file's frame)")?;
    let orientation = orientation_param()?;
    Ok(Settings { path_file, period_s, frame_id, orientation })
}

fn run() -> Result<(), String> {
    let Settings { path_file, period_s, frame_id, orientation } = read_settings()?;

    let (numbered, reference) = load_reference(&path_file, period_s)?;
    let points = &numbered.points;
    let per_point = reference.has_orientation_track();
    if per_point {
        check_orientation(orientation, &path_file)?;
    }

    let msg = reference_msg(&numbered, &reference, orientation, &path_file, frame_id, period_s)?;

    let mut publisher =
        rosrust::publish::<ReferenceMsg>("reference", 1).map_err(|e| format!("cannot advertise reference: {e}"))?;
    publisher.set_latching(true);
    publisher.send(msg).map_err(|e| format!("cannot publish reference: {e}"))?;
    rosrust::ros_info!(
        "reference from {path_file}: {} path points, {} samples every {} s, planned time {:.3} s, {}; latched on reference",
        points.len(),
        reference.samples().len(),
        period_s,
        reference.duration_s(),
        if per_point { format!("orientation tracked point by point (turns {:.3} rad in total)", reference.path_angle_rad()) } else { "one orientation held".to_string() },
    );
    rosrust::spin();
    Ok(())
}

const ABOUT: &str = "Path Planning Input (paper Fig. 1): reads the data file, samples (p_e, dt) into the timed reference (p, v [, orientation]) every ~period and publishes it once, latched, on `reference` (motomini_dik/Reference). Exit status: 0 shut down, 1 a bad file or parameter, or no master.";

fn main() {
    help::print_and_exit_if_requested("path_planning_input", ABOUT, || read_settings().map(drop));
    start::init_or_exit("path_planning_input", true, 1);
    if let Err(e) = run() {
        rosrust::ros_err!("path_planning_input: {e}");
        // Also on stdout: with output="log" roslaunch keeps it in the node's log file.
        println!("ERROR path_planning_input: {e}");
        // Give rosout a moment to carry the message before the process ends.
        std::thread::sleep(std::time::Duration::from_millis(300));
        shutdown::leave_graph();
        std::process::exit(1);
    }
    shutdown::leave_graph();
}
