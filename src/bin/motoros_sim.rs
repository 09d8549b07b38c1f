//! motoros_sim: an emulated YRC1000micro running MotoROS 1.9.12 for any simple_message client
//! (motoman_driver, our `motoros_driver`, a test), on TCP, with no ROS master needed.
//!
//! Ports as on the controller (motion 50240, state 50241, I/O 50242; fact sheet
//! `/work/shared/motoros-simple-message.md` §1.1) plus a text control port (50243) for fault
//! injection, documented in `motomini_dik::motoros::server`. Servos are OFF at start, as on a
//! real controller: `robot_enable` (START_TRAJ_MODE) switches them on.
//!
//! roslaunch appends `__name:=...`, `__log:=...` and remappings `a:=b`: every argument
//! containing `:=` is dropped before parsing. Bad arguments: a message and exit code 2.
//! SIGINT / SIGTERM: the server stops and the process exits 0.

use std::process::ExitCode;
use std::sync::mpsc;
use std::sync::{Arc, Mutex};

use clap::Parser;

use motomini_dik::kinematics::{Chain, JointVector, DOF};
use motomini_dik::motoros::firmware::{Firmware, FirmwareConfig};
use motomini_dik::motoros::server::{Server, ServerConfig};
use motomini_dik::motoros::sim_link::Clock;
use motomini_dik::robot::PAPER_START_Q_RAD;

/// The emulated YRC1000micro (MotoROS 1.9 simple_message on TCP).
#[derive(Parser, Debug)]
#[command(
    name = "motoros_sim",
    version,
    override_usage = "motoros_sim [--address A] [--motion-port P] [--state-port P] [--io-port P] [--control-port P] \
[--servo-on] [--latency-s S] [--servo-lag-s S] [--position-noise-rad X] [--initial-positions a,b,c,d,e,f] [--urdf FILE]"
)]
struct Args {
    /// Address every port binds (0.0.0.0: reachable from other hosts).
    #[arg(long, default_value = "127.0.0.1")]
    address: String,
    /// Motion port (MotoROS 50240).
    #[arg(long, default_value_t = 50240)]
    motion_port: u16,
    /// State port (MotoROS 50241).
    #[arg(long, default_value_t = 50241)]
    state_port: u16,
    /// I/O port (MotoROS 50242).
    #[arg(long, default_value_t = 50242)]
    io_port: u16,
    /// Fault-injection control port (ours; send `help`).
    #[arg(long, default_value_t = 50243)]
    control_port: u16,
    /// Start with the servos on (a real controller starts with them off).
    #[arg(long)]
    servo_on: bool,
    /// Time from an accepted point to the start of its motion (s).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    latency_s: Option<f64>,
    /// Time constant of the servo lag (s); 0: none.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    servo_lag_s: Option<f64>,
    /// Standard deviation of the position noise in the feedback (rad).
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    position_noise_rad: Option<f64>,
    /// Initial joint positions, six comma-separated values (rad; default: the paper's start pose).
    #[arg(long, value_name = "a,b,c,d,e,f", value_delimiter = ',', allow_hyphen_values = true)]
    initial_positions: Option<Vec<f64>>,
    /// Joint 1's published feedback this far off the commanded position (rad): an encoder
    /// offset, so a start point taken from the feedback gets INVALID 3011 (also `offset` on the
    /// control port).
    #[arg(long, value_name = "RAD", allow_negative_numbers = true)]
    feedback_offset_rad: Option<f64>,
    /// URDF of the arm (default: the bundled MotoMINI), chain base -> tool0.
    #[arg(long, value_name = "FILE")]
    urdf: Option<String>,
}

/// A usage error: message and exit code 2.
fn usage_error(msg: &str) -> ExitCode {
    eprintln!("motoros_sim: error: {msg}");
    eprintln!("Try 'motoros_sim --help' for more information.");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    // roslaunch's __name:=, __log:= and remappings a:=b are not ours.
    let argv = std::env::args_os().filter(|a| !a.to_string_lossy().contains(":="));
    let args = match Args::try_parse_from(argv) {
        Ok(a) => a,
        Err(e) => {
            // --help / --version print and exit 0; errors exit 2.
            e.exit();
        }
    };

    let chain = match &args.urdf {
        Some(path) => Chain::from_urdf_file(path, "base", "tool0").map_err(|e| format!("--urdf {path}: {e}")),
        None => Chain::motomini().map_err(|e| format!("the bundled MotoMINI URDF: {e}")),
    };
    let chain = match chain {
        Ok(c) => c,
        Err(e) => return usage_error(&e),
    };
    let mut config = FirmwareConfig::motomini(&chain);
    if let Some(s) = args.latency_s {
        config.plant.transport_latency_s = s;
    }
    if let Some(s) = args.servo_lag_s {
        config.plant.servo_time_constant_s = s;
    }
    if let Some(x) = args.position_noise_rad {
        config.plant.position_noise_rad = x;
    }
    let q0 = match &args.initial_positions {
        None => JointVector::from_row_slice(&PAPER_START_Q_RAD),
        Some(v) if v.len() == DOF && v.iter().all(|x| x.is_finite()) => JointVector::from_row_slice(v),
        Some(v) => return usage_error(&format!("--initial-positions: {DOF} finite numbers expected, got {v:?}")),
    };
    let clock = Clock::wall();
    let mut fw = match Firmware::new(config, q0, clock.now_s()) {
        Ok(fw) => fw,
        Err(e) => return usage_error(&format!("invalid simulation settings: {e}")),
    };
    if args.servo_on {
        fw.set_servo_power(clock.now_s(), true);
    }
    if let Some(x) = args.feedback_offset_rad {
        if let Err(e) = fw.set_feedback_offset(JointVector::new(x, 0.0, 0.0, 0.0, 0.0, 0.0)) {
            return usage_error(&format!("--feedback-offset-rad: {e}"));
        }
    }
    let fw = Arc::new(Mutex::new(fw));

    let server_config = ServerConfig {
        address: args.address.clone(),
        motion_port: args.motion_port,
        state_port: args.state_port,
        io_port: args.io_port,
        control_port: Some(args.control_port),
        ..ServerConfig::default()
    };
    let events = Arc::new(|line: &str| println!("motoros_sim: {line}"));
    let server = match Server::start_with_events(fw, clock, &server_config, events) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("motoros_sim: error: {e}");
            return ExitCode::from(1);
        }
    };

    let (tx, rx) = mpsc::channel::<()>();
    if let Err(e) = ctrlc::set_handler(move || {
        let _ = tx.send(());
    }) {
        eprintln!("motoros_sim: error: cannot handle SIGINT/SIGTERM: {e}");
        return ExitCode::from(1);
    }
    let control = server.control_addr().map(|a| format!(", control {a}")).unwrap_or_default();
    println!(
        "motoros_sim: emulated YRC1000micro (MotoROS 1.9.12) listening: motion {}, state {}, I/O {}{control}; servos {}",
        server.motion_addr(),
        server.state_addr(),
        server.io_addr(),
        if args.servo_on { "on" } else { "off" },
    );
    // Blocks until a signal; a dropped sender (cannot happen while the handler lives) ends too.
    let _ = rx.recv();
    println!("motoros_sim: stopping");
    server.shutdown();
    ExitCode::SUCCESS
}
