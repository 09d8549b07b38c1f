//! mock_motoman_driver: the bench stand-in for a YRC1000micro + MotoROS 1.9. It is the native
//! driver (`src/driver_node.rs` over `motoros::driver::motoman`, the same code as
//! `motoros_driver`) against the emulated firmware (`motoros::emulator::firmware`) in-process, with no
//! sockets: the simple_message frames go through the codec as on TCP. Same topics, services,
//! message types and rules as the real driver (`/work/shared/motoros-interface.md`), plus
//! fault injection for tests.
//!
//! Parameters: `controller_joint_names`, and the plant, rule and fault parameters documented
//! in `config/mock_driver.yaml`.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use motomini_dik::kinematics::{Chain, JointVector, DOF};
use motomini_dik::motoros::driver::link::{MotionLink, StateSource};
use motomini_dik::motoros::driver::motoman::{Driver, DriverConfig};
use motomini_dik::motoros::emulator::firmware::{Firmware, FirmwareConfig};
use motomini_dik::motoros::emulator::sim_link::{Clock, SimIoLink, SimMotionLink, SimStateSource, STATE_PERIOD_S};
use motomini_dik::robot::{paper_start_q, MOTOMINI_JOINT_NAMES};
use motomini_dik_ros::driver_node;
use motomini_dik_ros::node::params::{param, param_bool, param_f64, param_i32, param_string_or};
use motomini_dik_ros::node::{cannot_create, help, shutdown, start};
use rosrust_msg::std_srvs::{SetBool, SetBoolRes, Trigger, TriggerRes};

fn param_vector(name: &str, default: JointVector, meaning: &str) -> Result<JointVector, String> {
    let shown = format!("{:?}", default.as_slice());
    let Some(raw) = param::<Vec<f64>>(name, "list of 6 numbers", &shown, meaning)
        .or_else(|_| {
            param::<Vec<i32>>(name, "list of 6 numbers", &shown, meaning)
                .map(|v| v.map(|v| v.into_iter().map(f64::from).collect()))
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

fn param_usize(name: &str, default: usize, meaning: &str) -> Result<usize, String> {
    match param::<i32>(name, "integer >= 1", &default.to_string(), meaning)? {
        None => Ok(default),
        Some(v) if v >= 1 => Ok(v as usize),
        Some(v) => Err(format!("parameter {name}: {v} must be at least 1")),
    }
}

struct Settings {
    firmware: FirmwareConfig,
    driver: DriverConfig,
    initial_q: JointVector,
    state_period_s: f64,
    auto_mode: bool,
    start_enabled: bool,
    fault_estop: bool,
    fault_alarm_code: i32,
    fault_drop_every_nth: u32,
}

fn read_settings() -> Result<Settings, String> {
    let urdf_file = param_string_or(
        "~urdf_file",
        "",
        "URDF the joint position and velocity limits are read from; \"\": the package's urdf/motomini.urdf",
    )?;
    let chain = if urdf_file.is_empty() {
        Chain::motomini().map_err(|e| e.to_string())?
    } else {
        Chain::from_urdf_file(&urdf_file, "base", "tool0").map_err(|e| format!("parameter ~urdf_file: {e}"))?
    };
    let mut firmware = FirmwareConfig::motomini(&chain);
    let mut driver = DriverConfig::mock(chain.limits().clone());
    let names: Vec<String> = param(
        "controller_joint_names",
        "list of 6 strings",
        "the MotoMINI's joint_1_s ... joint_6_t",
        "joint names in controller order (root namespace, as for motoman_driver)",
    )?
    .unwrap_or_else(|| MOTOMINI_JOINT_NAMES.iter().map(|s| s.to_string()).collect());
    driver.joint_names = names
        .clone()
        .try_into()
        .map_err(|_| format!("parameter controller_joint_names: {DOF} names required, got {names:?}"))?;
    read_firmware(&mut firmware)?;
    firmware.validate().map_err(|e| format!("parameter ~{e}"))?;

    read_driver(&mut driver)?;
    driver.validate().map_err(|e| format!("parameter ~{e}"))?;

    let initial_q = param_vector(
        "~initial_positions",
        paper_start_q(),
        "start joint positions (rad, controller order); default: the paper's start pose",
    )?;
    let state_period_s = param_f64(
        "~state_period",
        STATE_PERIOD_S,
        "period of joint_states, feedback_states and robot_status (s), in (0, 1]",
    )?;
    if !(state_period_s > 0.0 && state_period_s <= 1.0) {
        return Err(format!("parameter ~state_period: {state_period_s} s must be in (0, 1]"));
    }
    let fault_drop_every_nth =
        param_i32("~fault/drop_every_nth", 0, "fault injection: lose every n-th command message (0: none)")?;
    if fault_drop_every_nth < 0 {
        return Err(format!("parameter ~fault/drop_every_nth: {fault_drop_every_nth} must be >= 0"));
    }
    Ok(Settings {
        firmware,
        driver,
        initial_q,
        state_period_s,
        auto_mode: param_bool("~auto_mode", true, "pendant in PLAY/remote (robot_status.mode AUTO), as MotoROS needs")?,
        start_enabled: param_bool(
            "~start_enabled",
            false,
            "servos on at start-up (false, as the real controller: robot_enable first)",
        )?,
        fault_estop: param_bool("~fault/estop", false, "fault injection: start with the e-stop pressed")?,
        fault_alarm_code: param_i32("~fault/alarm_code", 0, "fault injection: start with this alarm raised (0: none)")?,
        fault_drop_every_nth: fault_drop_every_nth as u32,
    })
}

/// The emulated controller's plant and firmware parameters, into `firmware` (checked by the caller).
fn read_firmware(firmware: &mut FirmwareConfig) -> Result<(), String> {
    let p = &mut firmware.plant;
    p.interpolation_period_s = param_f64(
        "~interpolation_period_s",
        p.interpolation_period_s,
        "firmware interpolation period (s): the YRC1000micro's 4 ms clock",
    )?;
    p.transport_latency_s = param_f64(
        "~transport_latency_s",
        p.transport_latency_s,
        "time from a streamed point's arrival to the start of its motion (s)",
    )?;
    p.servo_time_constant_s = param_f64(
        "~servo_time_constant_s",
        p.servo_time_constant_s,
        "first-order servo lag between commanded and actual position (s); 0: none",
    )?;
    p.position_noise_rad = param_f64(
        "~position_noise_rad",
        p.position_noise_rad,
        "noise on the published joint positions (rad, standard deviation)",
    )?;
    p.velocity_noise_rad_s = param_f64(
        "~velocity_noise_rad_s",
        p.velocity_noise_rad_s,
        "noise on the published joint velocities (rad/s, standard deviation)",
    )?;
    p.noise_seed = param_i32("~noise_seed", p.noise_seed as i32, "seed of the measurement noise")? as u64;
    firmware.queue_increments = param_usize(
        "~firmware_queue_size",
        firmware.queue_increments,
        "the firmware's motion queue length (increments)",
    )?;
    firmware.start_traj_mode_s = param_f64(
        "~enable_delay_s",
        firmware.start_traj_mode_s,
        "time START_TRAJ_MODE (robot_enable) takes on the controller (s)",
    )?;
    firmware.start_tolerance_rad = param_vector(
        "~stream_start_tolerance_rad",
        firmware.start_tolerance_rad,
        "per joint: a stream's first point farther from the arm is refused with 3011 (rad)",
    )?;
    Ok(())
}

/// The in-process driver's streaming and path parameters, into `driver` (checked by the caller).
fn read_driver(driver: &mut DriverConfig) -> Result<(), String> {
    driver.path_start_delay_s = param_f64(
        "~path_start_overhead_s",
        driver.path_start_delay_s,
        "time from a joint_path_command to the start of its motion (s)",
    )?;
    driver.stream_queue_size =
        param_usize("~stream_queue_size", driver.stream_queue_size, "streamed points the driver queues at most")?;
    driver.stream_timeout_s =
        param_f64("~stream_timeout_s", driver.stream_timeout_s, "a stream with no new point for this long ends (s)")?;
    driver.path_start_tolerance_rad = param_f64(
        "~path_start_tolerance_rad",
        driver.path_start_tolerance_rad,
        "a joint_path_command's first point farther from the arm is refused (rad)",
    )?;
    driver.max_state_age_s = param_f64(
        "~max_state_age_s",
        driver.max_state_age_s,
        "a command is refused when the last state is older than this (s)",
    )?;
    Ok(())
}

/// The firmware, even after a panic in another thread (its state stays consistent per call).
fn lock(fw: &Mutex<Firmware>) -> std::sync::MutexGuard<'_, Firmware> {
    fw.lock().unwrap_or_else(|p| p.into_inner())
}

/// `~fault/inject_alarm_code`, read when `~inject_alarm` is called.
fn inject_alarm_code() -> i32 {
    param_i32("~fault/inject_alarm_code", 4100, "fault injection: the alarm ~inject_alarm raises (read at each call)")
        .unwrap_or(4100)
}

/// `~fault/stale_duration_s`, read when `~inject_stale_state` is called.
fn stale_duration_s() -> f64 {
    param_f64(
        "~fault/stale_duration_s",
        2.0,
        "fault injection: how long ~inject_stale_state stops the state (s; read at each call)",
    )
    .unwrap_or(2.0)
}

const ABOUT: &str = "the bench stand-in for a YRC1000micro + MotoROS 1.9: the native driver's ROS interface (joint_states, feedback_states, robot_status, robot_enable, joint_command, joint_path_command, ...) over an emulated controller in the same process, plus fault-injection services. Exit status: 0 shut down, 1 a bad parameter or no master.";

fn main() {
    help::print_and_exit_if_requested("mock_motoman_driver", ABOUT, || {
        let s = read_settings()?;
        driver_node::trajectory_action::read_config(s.driver.joint_names.clone())?;
        inject_alarm_code();
        stale_duration_s();
        Ok(())
    });
    start::init_or_exit("mock_motoman_driver", true, 1);
    if let Err(e) = read_settings().and_then(run) {
        rosrust::ros_fatal!("{}", e);
        eprintln!("mock_motoman_driver: {e}");
        shutdown::leave_graph();
        std::process::exit(1);
    }
    shutdown::leave_graph();
}

fn run(s: Settings) -> Result<(), String> {
    let t0 = Instant::now();
    let now = move || t0.elapsed().as_secs_f64();
    let mut fw = Firmware::new(s.firmware.clone(), s.initial_q, 0.0).map_err(|e| format!("parameter ~{e}"))?;
    fw.set_play(0.0, s.auto_mode);
    if s.fault_estop {
        fw.set_estop(0.0, true);
    }
    let fw = Arc::new(Mutex::new(fw));
    let motion = {
        let fw = fw.clone();
        Box::new(move |_| Ok(Box::new(SimMotionLink::new(fw.clone(), Clock::Wall(t0))) as Box<dyn MotionLink>))
    };
    let driver =
        Arc::new(Driver::new(s.driver.clone(), "in-process firmware", motion).map_err(|e| format!("parameter ~{e}"))?);
    let drop_all = Arc::new(AtomicBool::new(false));
    let _running = driver_node::start(in_process_node(&fw, driver.clone(), t0, &s, drop_all.clone()))?;
    if s.start_enabled {
        let (ok, message) = driver.enable(now());
        if !ok {
            rosrust::ros_warn!("~start_enabled: {}", message);
        }
    }
    if s.fault_alarm_code != 0 {
        lock(&fw).raise_alarm(now(), s.fault_alarm_code);
    }
    let _faults = fault_services(&fw, now, drop_all)?;

    let p = &s.firmware.plant;
    rosrust::ros_info!(
        "mock_motoman_driver up: state every {} s, latency {} s, servo lag {} s, path start overhead {} s",
        s.state_period_s,
        p.transport_latency_s,
        p.servo_time_constant_s,
        s.driver.path_start_delay_s
    );
    rosrust::spin();
    Ok(())
}

/// The driver node over the in-process firmware: state and I/O links to it, and the command
/// drop of the fault injection (every n-th command, or all while `drop_all`).
fn in_process_node(
    fw: &Arc<Mutex<Firmware>>,
    driver: Arc<Driver>,
    t0: Instant,
    s: &Settings,
    drop_all: Arc<AtomicBool>,
) -> driver_node::DriverNode {
    let state = {
        let fw = fw.clone();
        let period = s.state_period_s;
        Box::new(move || {
            Ok(Box::new(SimStateSource::with_period(fw.clone(), Clock::Wall(t0), period)) as Box<dyn StateSource>)
        })
    };
    let io = {
        let fw = fw.clone();
        Box::new(move || Ok(Box::new(SimIoLink::new(fw.clone(), Clock::Wall(t0))) as Box<dyn MotionLink>))
    };
    let seen = AtomicU64::new(0);
    let nth = u64::from(s.fault_drop_every_nth);
    let drop_command = Arc::new(move || {
        let k = seen.fetch_add(1, Ordering::SeqCst) + 1;
        drop_all.load(Ordering::SeqCst) || (nth > 0 && k % nth == 0)
    }) as driver_node::DropCommand;
    driver_node::DriverNode {
        driver,
        state,
        io,
        state_peer: "in-process firmware".into(),
        io_peer: "in-process firmware".into(),
        drop_command: Some(drop_command),
        clock: Arc::new(move || t0.elapsed().as_secs_f64()),
        // The in-process firmware has the arm's group alone.
        groups: motomini_dik::motoros::driver::groups::GroupMap::arm_only(),
    }
}

/// The fault-injection services: `~inject_alarm`, `~set_estop`, `~set_hold`, `~set_remote`,
/// `~inject_stale_state`, `~set_drop_commands`.
fn fault_services<N>(
    fw: &Arc<Mutex<Firmware>>,
    now: N,
    drop_all: Arc<AtomicBool>,
) -> Result<Vec<rosrust::Service>, String>
where
    N: Fn() -> f64 + Copy + Send + Sync + 'static,
{
    let mut services = Vec::new();
    {
        let fw = fw.clone();
        services.push(
            rosrust::service::<Trigger, _>("~inject_alarm", move |_| {
                let code = inject_alarm_code();
                if code == 0 {
                    return Ok(TriggerRes { success: false, message: "~fault/inject_alarm_code is 0".into() });
                }
                lock(&fw).raise_alarm(now(), code);
                rosrust::ros_warn!("fault injection: alarm {} raised", code);
                Ok(TriggerRes { success: true, message: format!("alarm {code} raised") })
            })
            .map_err(|x| cannot_create("~inject_alarm service", x))?,
        );
    }
    type Setter = fn(&mut Firmware, f64, bool);
    let switches: [(&str, Setter, &str, &str); 3] = [
        ("~set_estop", |f, t, b| f.set_estop(t, b), "e-stop pressed", "e-stop released"),
        ("~set_hold", |f, t, b| f.set_hold(t, b), "HOLD on", "HOLD off"),
        ("~set_remote", |f, t, b| f.set_remote(t, b), "REMOTE mode on", "REMOTE mode off (pendant in LOCAL)"),
    ];
    for (name, set, on, off) in switches {
        let fw = fw.clone();
        services.push(
            rosrust::service::<SetBool, _>(name, move |req| {
                set(&mut lock(&fw), now(), req.data);
                let message = if req.data { on } else { off }.to_string();
                rosrust::ros_info!("fault injection: {}", message);
                Ok(SetBoolRes { success: true, message })
            })
            .map_err(|x| cannot_create(&format!("{name} service"), x))?,
        );
    }
    {
        let fw = fw.clone();
        services.push(
            rosrust::service::<Trigger, _>("~inject_stale_state", move |_| {
                let duration = stale_duration_s();
                lock(&fw).inject_stale_state(now(), duration);
                rosrust::ros_warn!("fault injection: no state for {} s", duration);
                Ok(TriggerRes { success: true, message: format!("no state published for {duration} s") })
            })
            .map_err(|x| cannot_create("~inject_stale_state service", x))?,
        );
    }
    services.push(
        rosrust::service::<SetBool, _>("~set_drop_commands", move |req| {
            drop_all.store(req.data, Ordering::SeqCst);
            let message = if req.data { "dropping every command" } else { "commands go through" }.to_string();
            if req.data {
                rosrust::ros_warn!("fault injection: {}", message);
            }
            Ok(SetBoolRes { success: true, message })
        })
        .map_err(|x| cannot_create("~set_drop_commands service", x))?,
    );
    Ok(services)
}
