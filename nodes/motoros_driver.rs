//! motoros_driver: the native MotoROS 1 driver. Connects to a YRC1000micro (or the emulator,
//! `scripts/motoros_sim`) over simple_message on TCP and offers motoman_driver's streaming
//! interface unchanged (`/work/shared/motoros-interface.md`): `joint_states`,
//! `feedback_states`, `robot_status`, `robot_enable`, `robot_disable`, `stop_motion`,
//! `joint_path_command` (topic and service), `joint_command` (point streaming, PR #215's
//! rules), `read_single_io`, `write_single_io`; plus `motion_refused` (every point or command
//! MotoROS refused, 3011 included) and `~command_result`.
//!
//! Parameters: `~robot_ip` (or motoman_driver's `robot_ip_address`; required), `~motion_port`
//! (50240), `~state_port` (50241), `~io_port` (50242), `~connect_timeout_s` (1.0),
//! `~reply_timeout_s` (12: START_TRAJ_MODE may take ~10 s on the controller),
//! `~state_timeout_s` (0.5), `~busy_retry_s` (0.005), `controller_joint_names`,
//! `robot_description` / `~urdf_file` for the velocity and position limits.

#[path = "common/driver_node.rs"]
mod driver_node;
#[path = "common/params.rs"]
mod params;
#[path = "common/shutdown.rs"]
mod shutdown;

use std::time::Duration;

use motomini_dik::kinematics::{Chain, DOF};
use motomini_dik::motoros::client::{TcpMotionLink, TcpStateSource};
use motomini_dik::motoros::driver::{Driver, DriverConfig};
use motomini_dik::motoros::link::{MotionLink, StateSource};
use params::{param, param_f64, param_string};

struct Settings {
    host: String,
    motion_port: u16,
    state_port: u16,
    io_port: u16,
    connect_timeout: Duration,
    reply_timeout: Duration,
    state_timeout: Duration,
    config: DriverConfig,
}

fn port(name: &str, default: u16) -> Result<u16, String> {
    match param::<i32>(name)? {
        None => Ok(default),
        Some(p) if (1..=65535).contains(&p) => Ok(p as u16),
        Some(p) => Err(format!("parameter {name}: {p} is not a TCP port (1-65535)")),
    }
}

fn seconds(name: &str, default: f64) -> Result<Duration, String> {
    let v = param_f64(name, default)?;
    if !(v > 0.0 && v <= 60.0) {
        return Err(format!("parameter {name}: {v} s must be in (0, 60]"));
    }
    Ok(Duration::from_secs_f64(v))
}

/// The URDF limits: `~urdf_file`, else `robot_description` when set (it must be a string),
/// else the bundled MotoMINI URDF.
fn chain() -> Result<Chain, String> {
    if let Some(path) = param_string("~urdf_file")?.filter(|p| !p.is_empty()) {
        return Chain::from_urdf_file(&path, "base", "tool0").map_err(|e| format!("parameter ~urdf_file: {e}"));
    }
    params::robot_chain("robot_description", "base", "tool0").map(|(chain, _)| chain)
}

fn read_settings() -> Result<Settings, String> {
    let host = match (param_string("~robot_ip")?, param_string("robot_ip_address")?) {
        (Some(h), _) | (None, Some(h)) if !h.trim().is_empty() => h.trim().to_string(),
        _ => return Err("parameter ~robot_ip (or robot_ip_address) is required: the controller's IP address".into()),
    };
    let chain = chain()?;
    let mut config = DriverConfig::motomini(chain.limits().clone());
    if let Some(names) = param::<Vec<String>>("controller_joint_names")? {
        config.joint_names = names
            .clone()
            .try_into()
            .map_err(|_| format!("parameter controller_joint_names: {DOF} names required, got {names:?}"))?;
    }
    config.busy_retry_s = param_f64("~busy_retry_s", config.busy_retry_s)?;
    config.validate().map_err(|e| format!("parameter ~{e}"))?;
    Ok(Settings {
        host,
        motion_port: port("~motion_port", 50240)?,
        state_port: port("~state_port", 50241)?,
        io_port: port("~io_port", 50242)?,
        connect_timeout: seconds("~connect_timeout_s", 1.0)?,
        reply_timeout: seconds("~reply_timeout_s", 12.0)?,
        state_timeout: seconds("~state_timeout_s", 0.5)?,
        config,
    })
}

fn main() {
    rosrust::init("motoros_driver");
    if let Err(e) = run() {
        rosrust::ros_fatal!("{}", e);
        eprintln!("motoros_driver: {e}");
        shutdown::leave_graph();
        std::process::exit(1);
    }
    shutdown::leave_graph();
}

fn run() -> Result<(), String> {
    let s = read_settings()?;
    let peer = |p: u16| format!("{}:{}", s.host, p);
    let (host, ct, rt, st) = (s.host.clone(), s.connect_timeout, s.reply_timeout, s.state_timeout);
    let (mp, sp, ip) = (s.motion_port, s.state_port, s.io_port);
    let motion = {
        let host = host.clone();
        Box::new(move || TcpMotionLink::connect(&host, mp, ct, rt).map(|l| Box::new(l) as Box<dyn MotionLink>))
    };
    let driver =
        std::sync::Arc::new(Driver::new(s.config.clone(), peer(mp), motion).map_err(|e| format!("parameter ~{e}"))?);
    let state = {
        let host = host.clone();
        Box::new(move || TcpStateSource::connect(&host, sp, ct, st).map(|l| Box::new(l) as Box<dyn StateSource>))
    };
    let io = {
        let host = host.clone();
        Box::new(move || TcpMotionLink::connect(&host, ip, ct, rt).map(|l| Box::new(l) as Box<dyn MotionLink>))
    };
    let _running = driver_node::start(driver_node::DriverNode {
        driver,
        state,
        io,
        state_peer: peer(sp),
        io_peer: peer(ip),
        drop_command: None,
        clock: driver_node::wall_clock(),
    })?;
    rosrust::ros_info!("motoros_driver: controller {} (motion {}, state {}, I/O {})", s.host, mp, sp, ip);
    rosrust::spin();
    Ok(())
}
