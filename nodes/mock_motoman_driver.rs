//! mock_motoman_driver: a stand-in for the YRC1000micro + MotoROS 1.9 (motoman_driver with the
//! point-streaming patch). Same topics, services, message types and rules as the real driver
//! (see `/work/shared/motoros-interface.md` and the README section "Mock Motoman driver").
//!
//! Thin ROS mapping only: every rule and the plant model live in `motomini_dik::motoros`.
//! Parameters: `controller_joint_names`, `~state_period`, `~initial_positions` and the plant,
//! rule and fault parameters documented in `config/mock_driver.yaml`.

#[path = "common/params.rs"]
mod params;
use params::{param, param_f64};

use std::sync::{Arc, Mutex};
use std::time::Instant;

use motomini_dik::kinematics::{Chain, JointVector, DOF};
use motomini_dik::motoros::{
    paper_start_q, Controller, DriverConfig, Report, ReportKind, RobotState, StatusFlags, Trajectory,
    TrajectoryPoint, MOTOMINI_JOINT_NAMES,
};
use rosrust_msg::control_msgs::FollowJointTrajectoryFeedback;
use rosrust_msg::industrial_msgs::{
    CmdJointTrajectory, CmdJointTrajectoryRes, RobotMode, RobotStatus, ServiceReturnCode, StopMotion,
    StopMotionRes, TriState,
};
use rosrust_msg::motoman_msgs::{ReadSingleIO, ReadSingleIORes, WriteSingleIO, WriteSingleIORes};
use rosrust_msg::sensor_msgs::JointState;
use rosrust_msg::std_msgs::{Header, String as StringMsg};
use rosrust_msg::std_srvs::{SetBool, SetBoolRes, Trigger, TriggerRes};
use rosrust_msg::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};

fn param_vector(name: &str, default: JointVector) -> Result<JointVector, String> {
    let Some(raw) = param::<Vec<f64>>(name).or_else(|_| {
        param::<Vec<i32>>(name).map(|v| v.map(|v| v.into_iter().map(f64::from).collect()))
    })
    .map_err(|_| format!("parameter {name}: expected a list of {DOF} numbers"))?
    else {
        return Ok(default);
    };
    if raw.len() != DOF || raw.iter().any(|x| !x.is_finite()) {
        return Err(format!("parameter {name}: expected {DOF} finite numbers, got {raw:?}"));
    }
    Ok(JointVector::from_row_slice(&raw))
}

fn param_usize(name: &str, default: usize) -> Result<usize, String> {
    match param::<i32>(name)? {
        None => Ok(default),
        Some(v) if v >= 1 => Ok(v as usize),
        Some(v) => Err(format!("parameter {name}: {v} must be at least 1")),
    }
}

struct Settings {
    config: DriverConfig,
    initial_q: JointVector,
    state_period_s: f64,
    start_enabled: bool,
    fault_estop: bool,
    fault_alarm_code: i32,
    fault_drop_every_nth: u32,
}

fn read_settings() -> Result<Settings, String> {
    let chain = match param::<String>("~urdf_file")? {
        Some(path) if !path.is_empty() => Chain::from_urdf_file(&path, "base", "tool0")
            .map_err(|e| format!("parameter ~urdf_file: {e}"))?,
        _ => Chain::motomini().map_err(|e| e.to_string())?,
    };
    let mut config = DriverConfig::motomini(&chain);
    let names: Vec<String> = param("controller_joint_names")?
        .unwrap_or_else(|| MOTOMINI_JOINT_NAMES.iter().map(|s| s.to_string()).collect());
    config.joint_names = names
        .clone()
        .try_into()
        .map_err(|_| format!("parameter controller_joint_names: {DOF} names required, got {names:?}"))?;
    let p = &mut config.plant;
    p.interpolation_period_s = param_f64("~interpolation_period_s", p.interpolation_period_s)?;
    p.transport_latency_s = param_f64("~transport_latency_s", p.transport_latency_s)?;
    p.servo_time_constant_s = param_f64("~servo_time_constant_s", p.servo_time_constant_s)?;
    p.position_noise_rad = param_f64("~position_noise_rad", p.position_noise_rad)?;
    p.velocity_noise_rad_s = param_f64("~velocity_noise_rad_s", p.velocity_noise_rad_s)?;
    p.noise_seed = param::<i32>("~noise_seed")?.map(|s| s as u64).unwrap_or(p.noise_seed);
    config.path_start_overhead_s = param_f64("~path_start_overhead_s", config.path_start_overhead_s)?;
    config.firmware_queue_size = param_usize("~firmware_queue_size", config.firmware_queue_size)?;
    config.stream_queue_size = param_usize("~stream_queue_size", config.stream_queue_size)?;
    config.stream_timeout_s = param_f64("~stream_timeout_s", config.stream_timeout_s)?;
    config.stream_start_tolerance_rad =
        param_vector("~stream_start_tolerance_rad", config.stream_start_tolerance_rad)?;
    config.path_start_tolerance_rad = param_f64("~path_start_tolerance_rad", config.path_start_tolerance_rad)?;
    config.max_state_age_s = param_f64("~max_state_age_s", config.max_state_age_s)?;
    config.auto_mode = param("~auto_mode")?.unwrap_or(config.auto_mode);
    config.validate().map_err(|e| format!("parameter ~{e}"))?;

    let initial_q = param_vector("~initial_positions", paper_start_q())?;
    let state_period_s = param_f64("~state_period", 0.025)?;
    if !(state_period_s > 0.0 && state_period_s <= 1.0) {
        return Err(format!("parameter ~state_period: {state_period_s} s must be in (0, 1]"));
    }
    let fault_drop_every_nth = param::<i32>("~fault/drop_every_nth")?.unwrap_or(0);
    if fault_drop_every_nth < 0 {
        return Err(format!("parameter ~fault/drop_every_nth: {fault_drop_every_nth} must be >= 0"));
    }
    Ok(Settings {
        config,
        initial_q,
        state_period_s,
        start_enabled: param("~start_enabled")?.unwrap_or(false),
        fault_estop: param("~fault/estop")?.unwrap_or(false),
        fault_alarm_code: param("~fault/alarm_code")?.unwrap_or(0),
        fault_drop_every_nth: fault_drop_every_nth as u32,
    })
}

fn to_trajectory(msg: &JointTrajectory) -> Trajectory {
    Trajectory {
        joint_names: msg.joint_names.clone(),
        points: msg
            .points
            .iter()
            .map(|p| TrajectoryPoint {
                positions: p.positions.clone(),
                velocities: p.velocities.clone(),
                time_from_start_s: p.time_from_start.seconds(),
            })
            .collect(),
    }
}

fn tri(b: bool) -> TriState {
    TriState { val: if b { TriState::TRUE } else { TriState::FALSE } }
}

fn header(stamp: rosrust::Time) -> Header {
    Header { seq: 0, stamp, frame_id: String::new() }
}

fn status_msg(s: &StatusFlags, stamp: rosrust::Time) -> RobotStatus {
    RobotStatus {
        header: header(stamp),
        mode: RobotMode { val: if s.auto_mode { RobotMode::AUTO } else { RobotMode::MANUAL } },
        e_stopped: tri(s.e_stopped),
        drives_powered: tri(s.drives_powered),
        motion_possible: tri(s.motion_possible),
        in_motion: tri(s.in_motion),
        in_error: tri(s.in_error),
        error_code: s.error_code,
    }
}

fn return_code(ok: bool) -> ServiceReturnCode {
    ServiceReturnCode { val: if ok { ServiceReturnCode::SUCCESS } else { ServiceReturnCode::FAILURE } }
}

/// Shared by every callback: the controller, its clock and the report publisher.
#[derive(Clone)]
struct Shared {
    controller: Arc<Mutex<Controller>>,
    clock: Instant,
    results: rosrust::Publisher<StringMsg>,
}

impl Shared {
    fn now_s(&self) -> f64 {
        self.clock.elapsed().as_secs_f64()
    }
    fn with<R>(&self, f: impl FnOnce(&mut Controller, f64) -> R) -> R {
        let mut c = self.controller.lock().expect("controller lock poisoned");
        let now = self.now_s();
        f(&mut c, now)
    }
    /// Logs and publishes a command's report on `~command_result`.
    fn report(&self, source: &str, r: &Report) {
        let text = format!("{source}: {r}");
        match r.kind {
            ReportKind::Accepted => {
                rosrust::ros_debug!("{}", text);
            }
            ReportKind::Dropped => {
                rosrust::ros_warn!("{}", text);
            }
            ReportKind::Stopped => {
                rosrust::ros_warn!("{}", text);
            }
            ReportKind::Rejected => {
                rosrust::ros_err!("{}", text);
            }
        }
        if let Err(e) = self.results.send(StringMsg { data: text }) {
            rosrust::ros_warn!("cannot publish ~command_result: {}", e);
        }
    }
}

fn main() {
    rosrust::init("mock_motoman_driver");
    let settings = match read_settings() {
        Ok(s) => s,
        Err(e) => {
            rosrust::ros_fatal!("{}", e);
            eprintln!("mock_motoman_driver: {e}");
            std::process::exit(1);
        }
    };
    if let Err(e) = run(settings) {
        rosrust::ros_fatal!("{}", e);
        eprintln!("mock_motoman_driver: {e}");
        std::process::exit(1);
    }
}

fn run(settings: Settings) -> Result<(), String> {
    let names: Vec<String> = settings.config.joint_names.to_vec();
    let mut controller = Controller::new(settings.config.clone(), settings.initial_q, 0.0)
        .map_err(|e| format!("parameter ~{e}"))?;
    if settings.fault_estop {
        controller.set_estop(0.0, true);
    }
    if settings.start_enabled {
        controller.enable(0.0);
    }
    if settings.fault_alarm_code != 0 {
        controller.raise_alarm(0.0, settings.fault_alarm_code);
    }
    controller.set_drop_every_nth(settings.fault_drop_every_nth);

    let e = |what: &str, err: rosrust::error::Error| format!("cannot create {what}: {err}");
    let mut results = rosrust::publish::<StringMsg>("~command_result", 5000).map_err(|x| e("~command_result", x))?;
    results.set_latching(true);
    let shared = Shared { controller: Arc::new(Mutex::new(controller)), clock: Instant::now(), results };

    let joint_states = rosrust::publish::<JointState>("joint_states", 10).map_err(|x| e("joint_states", x))?;
    let feedback_states = rosrust::publish::<FollowJointTrajectoryFeedback>("feedback_states", 10)
        .map_err(|x| e("feedback_states", x))?;
    let robot_status = rosrust::publish::<RobotStatus>("robot_status", 10).map_err(|x| e("robot_status", x))?;

    let s = shared.clone();
    let _path_topic = rosrust::subscribe("joint_path_command", 100, move |msg: JointTrajectory| {
        let t = to_trajectory(&msg);
        let r = s.with(|c, now| c.joint_path_command(now, &t));
        s.report("joint_path_command", &r);
    })
    .map_err(|x| e("joint_path_command subscriber", x))?;
    let s = shared.clone();
    let _stream_topic = rosrust::subscribe("joint_command", 1000, move |msg: JointTrajectory| {
        let t = to_trajectory(&msg);
        let r = s.with(|c, now| c.joint_command(now, &t));
        s.report("joint_command", &r);
    })
    .map_err(|x| e("joint_command subscriber", x))?;

    let s = shared.clone();
    let _path_srv = rosrust::service::<CmdJointTrajectory, _>("joint_path_command", move |req| {
        let t = to_trajectory(&req.trajectory);
        let r = s.with(|c, now| c.joint_path_command(now, &t));
        s.report("joint_path_command service", &r);
        Ok(CmdJointTrajectoryRes { code: return_code(r.is_accepted()) })
    })
    .map_err(|x| e("joint_path_command service", x))?;
    let s = shared.clone();
    let _stop_srv = rosrust::service::<StopMotion, _>("stop_motion", move |_| {
        let r = s.with(|c, now| c.stop_motion(now));
        s.report("stop_motion", &r);
        Ok(StopMotionRes { code: return_code(r.is_accepted()) })
    })
    .map_err(|x| e("stop_motion service", x))?;
    let s = shared.clone();
    let _enable_srv = rosrust::service::<Trigger, _>("robot_enable", move |_| {
        let (success, message) = s.with(|c, now| c.enable(now));
        rosrust::ros_info!("robot_enable: {}", message);
        Ok(TriggerRes { success, message })
    })
    .map_err(|x| e("robot_enable service", x))?;
    let s = shared.clone();
    let _disable_srv = rosrust::service::<Trigger, _>("robot_disable", move |_| {
        let (success, message) = s.with(|c, now| c.disable(now));
        rosrust::ros_info!("robot_disable: {}", message);
        Ok(TriggerRes { success, message })
    })
    .map_err(|x| e("robot_disable service", x))?;
    let s = shared.clone();
    let _read_io = rosrust::service::<ReadSingleIO, _>("read_single_io", move |req| {
        let value = s.with(|c, _| c.read_io(req.address));
        Ok(ReadSingleIORes { message: String::new(), success: true, value })
    })
    .map_err(|x| e("read_single_io service", x))?;
    let s = shared.clone();
    let _write_io = rosrust::service::<WriteSingleIO, _>("write_single_io", move |req| {
        s.with(|c, _| c.write_io(req.address, req.value));
        Ok(WriteSingleIORes { message: String::new(), success: true })
    })
    .map_err(|x| e("write_single_io service", x))?;

    // Fault injection (mock only).
    let s = shared.clone();
    let _alarm = rosrust::service::<Trigger, _>("~inject_alarm", move |_| {
        let code = param::<i32>("~fault/inject_alarm_code").ok().flatten().unwrap_or(4100);
        if code == 0 {
            return Ok(TriggerRes { success: false, message: "~fault/inject_alarm_code is 0".into() });
        }
        s.with(|c, now| c.raise_alarm(now, code));
        rosrust::ros_warn!("fault injection: alarm {} raised", code);
        Ok(TriggerRes { success: true, message: format!("alarm {code} raised") })
    })
    .map_err(|x| e("~inject_alarm service", x))?;
    let s = shared.clone();
    let _estop = rosrust::service::<SetBool, _>("~set_estop", move |req| {
        s.with(|c, now| c.set_estop(now, req.data));
        let message = if req.data { "e-stop pressed" } else { "e-stop released" }.to_string();
        rosrust::ros_info!("fault injection: {}", message);
        Ok(SetBoolRes { success: true, message })
    })
    .map_err(|x| e("~set_estop service", x))?;
    let s = shared.clone();
    let _stale = rosrust::service::<Trigger, _>("~inject_stale_state", move |_| {
        let duration = param_f64("~fault/stale_duration_s", 2.0).unwrap_or(2.0);
        s.with(|c, now| c.inject_stale_state(now, duration));
        rosrust::ros_warn!("fault injection: no state for {} s", duration);
        Ok(TriggerRes { success: true, message: format!("no state published for {duration} s") })
    })
    .map_err(|x| e("~inject_stale_state service", x))?;
    let s = shared.clone();
    let _drop = rosrust::service::<SetBool, _>("~set_drop_commands", move |req| {
        s.with(|c, _| c.set_drop_commands(req.data));
        let message = if req.data { "dropping every command" } else { "commands go through" }.to_string();
        if req.data {
            rosrust::ros_warn!("fault injection: {}", message);
        }
        Ok(SetBoolRes { success: true, message })
    })
    .map_err(|x| e("~set_drop_commands service", x))?;

    rosrust::ros_info!(
        "mock_motoman_driver up: state every {} s, latency {} s, servo lag {} s, path start overhead {} s",
        settings.state_period_s,
        settings.config.plant.transport_latency_s,
        settings.config.plant.servo_time_constant_s,
        settings.config.path_start_overhead_s
    );
    let rate = rosrust::rate(1.0 / settings.state_period_s);
    while rosrust::is_ok() {
        let state: Option<RobotState> = shared.with(|c, now| c.state(now));
        if let Some(st) = state {
            let stamp = rosrust::now();
            let js = JointState {
                header: header(stamp),
                name: names.clone(),
                position: st.q.as_slice().to_vec(),
                velocity: st.qd.as_slice().to_vec(),
                effort: Vec::new(),
            };
            let actual = JointTrajectoryPoint {
                positions: st.q.as_slice().to_vec(),
                velocities: st.qd.as_slice().to_vec(),
                accelerations: st.qdd.as_slice().to_vec(),
                effort: Vec::new(),
                time_from_start: rosrust::Duration::from_nanos((st.t_s * 1e9) as i64),
            };
            let fb = FollowJointTrajectoryFeedback {
                header: header(stamp),
                joint_names: names.clone(),
                desired: JointTrajectoryPoint::default(),
                actual,
                error: JointTrajectoryPoint::default(),
            };
            for r in [
                joint_states.send(js).err(),
                feedback_states.send(fb).err(),
                robot_status.send(status_msg(&st.status, stamp)).err(),
            ]
            .into_iter()
            .flatten()
            {
                rosrust::ros_warn!("publishing state failed: {}", r);
            }
        }
        rate.sleep();
    }
    Ok(())
}
