//! motoros_driver: the native MotoROS 1 driver. Connects to a YRC1000micro (or the emulator,
//! `scripts/motoros_sim`) over simple_message on TCP and offers motoman_driver's streaming
//! interface unchanged (`/work/shared/motoros-interface.md`): `joint_states`,
//! `feedback_states`, `robot_status`, `robot_enable`, `robot_disable`, `stop_motion`,
//! `joint_path_command` (topic and service), `joint_command` (point streaming, PR #215's
//! rules), `select_tool` (MOTOMAN_SELECT_TOOL on the motion port), `read_single_io`,
//! `write_single_io`, `read_group_io`, `write_group_io`, `read_mregister`, `write_mregister`
//! (the I/O port); plus `motion_refused` (every point or command
//! MotoROS refused, 3011 included) and `~command_result`.
//!
//! Parameters (docs/motoros-driver.md gives each one's reason): `~robot_ip` (or motoman_driver's
//! `robot_ip_address`; required), `~motion_port` (50240), `~state_port` (50241), `~io_port`
//! (50242), each 1..65535; `~connect_timeout_s` (1.0); `~point_reply_timeout_s` (0.5: a streamed
//! point's reply, later is a link fault); `~first_point_reply_timeout_s` (16: a trajectory's first
//! point, which wakes the servos from energy saving first); `~control_reply_timeout_s` (1.0: STOP_MOTION,
//! CHECK_MOTION_READY, STOP_TRAJ_MODE, and every I/O request); `~enable_timeout_s` (25, at least
//! 20: START_TRAJ_MODE may wait four times 5 s on the controller; progress logged each second);
//! `~enable_settle_s` (0.25) and `~enable_settle_timeout_s` (5): after `robot_enable` the first
//! point waits until CHECK_MOTION_READY has not answered FALSE for that long (INIT_ROS' OT#889
//! pulse after a re-enable), at most the timeout;
//! `~state_timeout_s` (0.5: no state message for that long is a lost state link);
//! `~disable_servos_off` (false: `robot_disable` is STOP_MOTION, STOP_TRAJ_MODE as in
//! motoman_driver; true adds STOP_SERVOS); `~busy_retry_s` (0.005); `controller_joint_names`;
//! `topic_list` (motoman_driver's list of control groups, each `{name, ns, group, joints}`:
//! a group other than 0, the arm's, is published on `<ns>/<name>/joint_states`; a JOINT_FEEDBACK
//! of a group it does not list is named in a throttled warning and published nowhere; unset:
//! the arm's group alone); `robot_description` / `~urdf_file` for the velocity and position limits.
//!
//! Shutdown (SIGINT, SIGTERM, SIGHUP, `rosnode kill`, the parent launch gone): STOP_MOTION then
//! STOP_TRAJ_MODE, as motoman_driver's destructor, so INIT_ROS does not stay running.

use std::time::Duration;

use motomini_dik::kinematics::{Chain, DOF};
use motomini_dik::motoros::driver::client::{TcpMotionLink, TcpStateSource};
use motomini_dik::motoros::driver::groups::{GroupMap, GroupTopic};
use motomini_dik::motoros::driver::link::{MotionLink, StateSource};
use motomini_dik::motoros::driver::motoman::{Driver, DriverConfig};
use motomini_dik::motoros::wire::simple_message::port;
use motomini_dik_ros::driver_node;
use motomini_dik_ros::node::params::{self, param, param_f64, param_string};
use motomini_dik_ros::node::{help, shutdown, start};

struct Settings {
    host: String,
    motion_port: u16,
    state_port: u16,
    io_port: u16,
    connect_timeout: Duration,
    control_timeout: Duration,
    state_timeout: Duration,
    config: DriverConfig,
    groups: GroupMap,
}

fn param_port(name: &str, default: u16, meaning: &str) -> Result<u16, String> {
    match param::<i32>(name, "integer, a TCP port 1-65535", &default.to_string(), meaning)? {
        None => Ok(default),
        Some(p) if (1..=65535).contains(&p) => Ok(p as u16),
        Some(p) => Err(format!("parameter {name}: {p} is not a TCP port (1-65535)")),
    }
}

fn param_seconds(name: &str, default: f64, meaning: &str) -> Result<Duration, String> {
    let v = param_f64(name, default, meaning)?;
    if !(v > 0.0 && v <= 60.0) {
        return Err(format!("parameter {name}: {v} s must be in (0, 60]"));
    }
    Ok(Duration::from_secs_f64(v))
}

/// The URDF limits: `~urdf_file`, else `robot_description` when set (it must be a string),
/// else the bundled MotoMINI URDF.
fn chain() -> Result<Chain, String> {
    let urdf_file = param_string(
        "~urdf_file",
        "unset: robot_description",
        "URDF file of the velocity and position limits (before robot_description)",
    )?;
    if let Some(path) = urdf_file.filter(|p| !p.is_empty()) {
        return Chain::from_urdf_file(&path, "base", "tool0").map_err(|e| format!("parameter ~urdf_file: {e}"));
    }
    params::robot_chain("robot_description", "base", "tool0").map(|(chain, _)| chain)
}

/// The reply bounds: a point's, a trajectory's first point's, a control command's, START_TRAJ_MODE's.
fn read_reply_bounds(config: &mut DriverConfig) -> Result<(), String> {
    config.point_reply_timeout_s = param_f64(
        "~point_reply_timeout_s",
        config.point_reply_timeout_s,
        "a streamed point's reply later than this is a link fault (s)",
    )?;
    config.first_point_reply_timeout_s = param_f64(
        "~first_point_reply_timeout_s",
        config.first_point_reply_timeout_s,
        "a trajectory's first point's reply bound (s): MotoROS leaves energy saving before it answers",
    )?;
    config.control_reply_timeout_s = param_f64(
        "~control_reply_timeout_s",
        config.control_reply_timeout_s,
        "reply bound of STOP_MOTION, CHECK_MOTION_READY, STOP_TRAJ_MODE and every I/O request (s)",
    )?;
    config.enable_timeout_s = param_f64(
        "~enable_timeout_s",
        config.enable_timeout_s,
        "reply bound of START_TRAJ_MODE (robot_enable), at least 20 (s)",
    )?;
    config.enable_settle_s = param_f64(
        "~enable_settle_s",
        config.enable_settle_s,
        "after robot_enable, motion-ready must hold this long on CHECK_MOTION_READY before the first point (s)",
    )?;
    config.enable_settle_timeout_s = param_f64(
        "~enable_settle_timeout_s",
        config.enable_settle_timeout_s,
        "the longest the first point after robot_enable waits for a stable motion-ready (s)",
    )?;
    Ok(())
}

fn read_settings() -> Result<Settings, String> {
    let host = (
        param_string("~robot_ip", "required (or robot_ip_address)", "the controller's IP address")?,
        param_string(
            "robot_ip_address",
            "unset",
            "motoman_driver's name of the controller's IP address (if ~robot_ip is not set)",
        )?,
    );
    let chain = chain()?;
    let mut config = DriverConfig::motomini(chain.limits().clone());
    if let Some(names) = param::<Vec<String>>(
        "controller_joint_names",
        "list of 6 strings",
        "the MotoMINI's joint_1_s ... joint_6_t",
        "joint names in controller order (root namespace, as for motoman_driver)",
    )? {
        config.joint_names = names
            .clone()
            .try_into()
            .map_err(|_| format!("parameter controller_joint_names: {DOF} names required, got {names:?}"))?;
    }
    if param::<f64>(
        "~reply_timeout_s",
        "number",
        "unset",
        "no longer read: an error when set (see ~point_reply_timeout_s)",
    )?
    .is_some()
    {
        return Err("parameter ~reply_timeout_s is no longer read: set ~point_reply_timeout_s (0.5 s), ~control_reply_timeout_s (1 s) or ~enable_timeout_s (25 s)".into());
    }
    config.busy_retry_s =
        param_f64("~busy_retry_s", config.busy_retry_s, "pause before a point answered BUSY is sent again (s)")?;
    config.connect_timeout_s = param_seconds(
        "~connect_timeout_s",
        config.connect_timeout_s,
        "bound of one TCP connection attempt (s), in (0, 60]",
    )?
    .as_secs_f64();
    read_reply_bounds(&mut config)?;
    config.disable_servos_off = params::param_bool(
        "~disable_servos_off",
        config.disable_servos_off,
        "robot_disable also sends STOP_SERVOS (false: STOP_MOTION, STOP_TRAJ_MODE as motoman_driver)",
    )?;
    config.validate().map_err(|e| format!("parameter ~{e}"))?;
    let motion_port = param_port("~motion_port", port::MOTION, "the controller's motion port")?;
    let state_port = param_port("~state_port", port::STATE, "the controller's state port")?;
    let io_port = param_port("~io_port", port::IO, "the controller's I/O port")?;
    let state_timeout =
        param_seconds("~state_timeout_s", 0.5, "no state message for this long is a lost state link (s)")?;
    let groups = read_groups(&config)?;
    // Required, checked last: `--help` describes every parameter first.
    let host = match host {
        (Some(h), _) | (None, Some(h)) if !h.trim().is_empty() => h.trim().to_string(),
        _ if params::describing_now() => String::new(),
        _ => return Err("parameter ~robot_ip (or robot_ip_address) is required: the controller's IP address".into()),
    };
    Ok(Settings {
        host,
        motion_port,
        state_port,
        io_port,
        connect_timeout: Duration::from_secs_f64(config.connect_timeout_s),
        control_timeout: Duration::from_secs_f64(config.control_reply_timeout_s),
        state_timeout,
        config,
        groups,
    })
}

/// `topic_list`, motoman_driver's control groups (each `{name, ns, group, joints}`), checked
/// ([`GroupMap::new`]); unset: the arm's group alone.
fn read_groups(config: &DriverConfig) -> Result<GroupMap, String> {
    let topics = param::<Vec<GroupTopic>>(
        "topic_list",
        "list of {name: string, ns: string, group: 0..3, joints: [string]}",
        "unset: the arm's group 0 alone",
        "control groups on the state port (as motoman_driver): group 0 is the arm (joint_states); another group's JOINT_FEEDBACK goes to <ns>/<name>/joint_states; an unlisted group's is named (throttled) and not published",
    )?;
    match topics {
        None => Ok(GroupMap::arm_only()),
        Some(t) => GroupMap::new(&config.joint_names, t).map_err(|e| format!("parameter {e}")),
    }
}

const ABOUT: &str = "the native MotoROS 1 driver: connects to a YRC1000micro (or scripts/motoros_sim) over simple_message on TCP and offers motoman_driver's streaming interface (joint_states, feedback_states, robot_status, robot_enable, robot_disable, stop_motion, joint_path_command, joint_command, select_tool, read/write_single_io, read/write_group_io, read/write_mregister) plus motion_refused and ~command_result. Exit status: 0 shut down, 1 a bad parameter or no master.";

fn main() {
    help::print_and_exit_if_requested("motoros_driver", ABOUT, || {
        let s = read_settings()?;
        driver_node::trajectory_action::read_config(s.config.joint_names.clone()).map(drop)
    });
    start::init_or_exit("motoros_driver", true, 1);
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
    let (host, ct, rt, st) = (s.host.clone(), s.connect_timeout, s.control_timeout, s.state_timeout);
    let (mp, sp, ip) = (s.motion_port, s.state_port, s.io_port);
    // The driver gives each connection attempt its bound (stop_motion's within its 0.9 s) and
    // each request its reply bound.
    let motion = {
        let host = host.clone();
        Box::new(move |connect: Duration| {
            TcpMotionLink::connect(&host, mp, connect, rt).map(|l| Box::new(l) as Box<dyn MotionLink>)
        })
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
        driver: driver.clone(),
        state,
        io,
        state_peer: peer(sp),
        io_peer: peer(ip),
        drop_command: None,
        clock: driver_node::wall_clock(),
        groups: s.groups.clone(),
    })?;
    rosrust::ros_info!("motoros_driver: controller {} (motion {}, state {}, I/O {})", s.host, mp, sp, ip);
    watch_parent();
    rosrust::spin();
    // rosrust's SIGINT/SIGTERM/SIGHUP handler (ctrlc, "termination"), `rosnode kill` and
    // watch_parent all end spin(): leave the controller as motoman_driver's destructor does.
    let (ok, text) = driver.shutdown(driver_node::wall_clock()());
    if ok {
        rosrust::ros_info!("motoros_driver shutting down: {}", text);
    } else {
        rosrust::ros_err!("motoros_driver shutting down: {}", text);
    }
    eprintln!("motoros_driver: shutdown: {text}");
    Ok(())
}

/// The launch that started this node may die without signalling it (SIGKILL): the node is then
/// re-parented. Checked every 0.2 s; it shuts the node down like a SIGTERM.
fn watch_parent() {
    let parent = std::os::unix::process::parent_id();
    let spawned = std::thread::Builder::new().name("parent-watch".into()).spawn(move || {
        while rosrust::is_ok() {
            std::thread::sleep(Duration::from_millis(200));
            let now = std::os::unix::process::parent_id();
            if now != parent {
                rosrust::ros_err!("the parent process (pid {}) is gone (now {}): shutting down", parent, now);
                rosrust::shutdown();
                return;
            }
        }
    });
    if let Err(e) = spawned {
        rosrust::ros_warn!("cannot watch the parent process: {}", e);
    }
}
