//! MOTOMAN_MOTION_CTRL command codes and MotoROS result codes (any int32 may arrive: newtypes
//! with names), the INVALID (3xxx) and NOT_READY (5xxx) subcodes with their names and
//! meanings, and a result described in one line.

use std::fmt;

/// MOTOMAN_MOTION_CTRL command codes (§3.1). Any int32 may arrive, hence a newtype.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Command(pub i32);

impl Command {
    pub const CHECK_MOTION_READY: Command = Command(200101);
    pub const CHECK_QUEUE_CNT: Command = Command(200102);
    pub const STOP_MOTION: Command = Command(200111);
    pub const START_SERVOS: Command = Command(200112);
    pub const STOP_SERVOS: Command = Command(200113);
    pub const RESET_ALARM: Command = Command(200114);
    pub const START_TRAJ_MODE: Command = Command(200121);
    pub const STOP_TRAJ_MODE: Command = Command(200122);
    pub const DISCONNECT: Command = Command(200130);

    pub fn name(self) -> Option<&'static str> {
        Some(match self {
            Command::CHECK_MOTION_READY => "CHECK_MOTION_READY",
            Command::CHECK_QUEUE_CNT => "CHECK_QUEUE_CNT",
            Command::STOP_MOTION => "STOP_MOTION",
            Command::START_SERVOS => "START_SERVOS",
            Command::STOP_SERVOS => "STOP_SERVOS",
            Command::RESET_ALARM => "RESET_ALARM",
            Command::START_TRAJ_MODE => "START_TRAJ_MODE",
            Command::STOP_TRAJ_MODE => "STOP_TRAJ_MODE",
            Command::DISCONNECT => "DISCONNECT",
            _ => return None,
        })
    }
}

impl fmt::Display for Command {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.name() {
            Some(n) => write!(f, "{n} ({})", self.0),
            None => write!(f, "unknown command {}", self.0),
        }
    }
}

/// MOTOMAN_MOTION_REPLY `result` (§3.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ResultCode(pub i32);

impl ResultCode {
    /// Also TRUE for CHECK_MOTION_READY.
    pub const SUCCESS: ResultCode = ResultCode(0);
    pub const BUSY: ResultCode = ResultCode(1);
    /// Also FALSE for CHECK_MOTION_READY.
    pub const FAILURE: ResultCode = ResultCode(2);
    pub const INVALID: ResultCode = ResultCode(3);
    pub const ALARM: ResultCode = ResultCode(4);
    pub const NOT_READY: ResultCode = ResultCode(5);
    pub const MP_FAILURE: ResultCode = ResultCode(6);

    pub fn name(self) -> Option<&'static str> {
        Some(match self.0 {
            0 => "SUCCESS",
            1 => "BUSY",
            2 => "FAILURE",
            3 => "INVALID",
            4 => "ALARM",
            5 => "NOT_READY",
            6 => "MP_FAILURE",
            _ => return None,
        })
    }

    /// SUCCESS or BUSY: what a streamer takes as "not refused" (§4.1 step 6).
    pub fn is_accepted_or_busy(self) -> bool {
        self == ResultCode::SUCCESS || self == ResultCode::BUSY
    }
}

impl fmt::Display for ResultCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({})", self.name().unwrap_or("UNKNOWN_RESULT"), self.0)
    }
}

/// INVALID (3xxx) subcodes (§3.3).
pub mod invalid {
    pub const UNSPECIFIED: i32 = 3000;
    pub const MSGSIZE: i32 = 3001;
    pub const MSGHEADER: i32 = 3002;
    pub const MSGTYPE: i32 = 3003;
    pub const GROUPNO: i32 = 3004;
    pub const SEQUENCE: i32 = 3005;
    pub const COMMAND: i32 = 3006;
    pub const DATA: i32 = 3010;
    pub const DATA_START_POS: i32 = 3011;
    /// Never sent by MotoROS; the emulator sends it for a non-finite position.
    pub const DATA_POSITION: i32 = 3012;
    pub const DATA_SPEED: i32 = 3013;
    pub const DATA_ACCEL: i32 = 3014;
    pub const DATA_INSUFFICIENT: i32 = 3015;
    pub const DATA_TIME: i32 = 3016;
    pub const DATA_TOOLNO: i32 = 3017;
}

/// NOT_READY (5xxx) subcodes (§3.4); also with FAILURE for CHECK_MOTION_READY.
pub mod not_ready {
    pub const UNSPECIFIED: i32 = 5000;
    pub const ALARM: i32 = 5001;
    pub const ERROR: i32 = 5002;
    pub const ESTOP: i32 = 5003;
    pub const NOT_PLAY: i32 = 5004;
    pub const NOT_REMOTE: i32 = 5005;
    pub const SERVO_OFF: i32 = 5006;
    pub const HOLD: i32 = 5007;
    pub const NOT_STARTED: i32 = 5008;
    pub const WAITING_ROS: i32 = 5009;
    pub const SKILLSEND: i32 = 5010;
    pub const PFL_ACTIVE: i32 = 5011;
    pub const INC_MOVE_ERROR: i32 = 5012;
}

/// INVALID (3xxx) and NOT_READY (5xxx) subcodes (§3.3, §3.4): (code, name, meaning).
const SUBCODES: &[(i32, &str, &str)] = &[
    (invalid::UNSPECIFIED, "UNSPECIFIED", "invalid message, no detail"),
    (invalid::MSGSIZE, "MSGSIZE", "message shorter than its type needs"),
    (invalid::MSGHEADER, "MSGHEADER", "bad message header"),
    (invalid::MSGTYPE, "MSGTYPE", "message type unknown on this port"),
    (invalid::GROUPNO, "GROUPNO", "control group number out of range"),
    (invalid::SEQUENCE, "SEQUENCE", "negative sequence number"),
    (invalid::COMMAND, "COMMAND", "unknown command"),
    (invalid::DATA, "DATA", "invalid data"),
    (invalid::DATA_START_POS, "DATA_START_POS", "Trajectory start position doesn't match current robot position"),
    (invalid::DATA_POSITION, "DATA_POSITION", "position out of range"),
    (invalid::DATA_SPEED, "DATA_SPEED", "velocity above the axis' maximum speed"),
    (invalid::DATA_ACCEL, "DATA_ACCEL", "acceleration out of range"),
    (invalid::DATA_INSUFFICIENT, "DATA_INSUFFICIENT", "valid_fields lacks time, position or velocity"),
    (invalid::DATA_TIME, "DATA_TIME", "time_from_start of 14400 s or more"),
    (invalid::DATA_TOOLNO, "DATA_TOOLNO", "tool number outside 0..63"),
    (not_ready::UNSPECIFIED, "UNSPECIFIED", "not ready, no detail"),
    (not_ready::ALARM, "ALARM", "an alarm is active: reset it (robot_enable resets a resettable alarm)"),
    (not_ready::ERROR, "ERROR", "an error is active: cancel it on the pendant"),
    (not_ready::ESTOP, "ESTOP", "an emergency stop is pressed: release it, then robot_enable"),
    (not_ready::NOT_PLAY, "NOT_PLAY", "the pendant is not in PLAY mode: turn the mode key to PLAY"),
    (not_ready::NOT_REMOTE, "NOT_REMOTE", "the controller is not in REMOTE mode: turn the pendant's key to REMOTE"),
    (not_ready::SERVO_OFF, "SERVO_OFF", "servo power is off (or energy-saving): robot_enable turns it on"),
    (not_ready::HOLD, "HOLD", "HOLD is active: release the pendant's HOLD"),
    (not_ready::NOT_STARTED, "NOT_STARTED", "no job running: INIT_ROS is missing or could not be started; check that the job INIT_ROS exists on the pendant (JOB list) and can start"),
    (not_ready::WAITING_ROS, "WAITING_ROS", "INIT_ROS is not at its WAIT yet"),
    (not_ready::SKILLSEND, "SKILLSEND", "not ready for another reason (briefly during STOP_MOTION)"),
    (not_ready::PFL_ACTIVE, "PFL_ACTIVE", "power-and-force limiting stopped the arm: robot_enable again"),
    (not_ready::INC_MOVE_ERROR, "INC_MOVE_ERROR", "the controller rejected an increment; call robot_enable"),
];

/// The name of a reply's subcode, given its result (3xxx with INVALID, 5xxx with NOT_READY or
/// with FAILURE for CHECK_MOTION_READY); None when the subcode carries no named meaning.
pub fn subcode_name(result: ResultCode, subcode: i32) -> Option<&'static str> {
    subcode_entry(result, subcode).map(|e| e.1)
}

/// What a subcode means, in words (for 3011: "Trajectory start position doesn't match current
/// robot position", the driver's own text).
pub fn subcode_meaning(result: ResultCode, subcode: i32) -> Option<&'static str> {
    subcode_entry(result, subcode).map(|e| e.2)
}

fn subcode_entry(result: ResultCode, subcode: i32) -> Option<&'static (i32, &'static str, &'static str)> {
    let family_ok = match subcode / 1000 {
        3 => result == ResultCode::INVALID,
        5 => result == ResultCode::NOT_READY || result == ResultCode::FAILURE,
        _ => false,
    };
    family_ok.then(|| SUBCODES.iter().find(|e| e.0 == subcode)).flatten()
}

/// One line for logs and topics: `INVALID (3) / 3011 DATA_START_POS: Trajectory start ...`.
pub fn describe_result(result: ResultCode, subcode: i32) -> String {
    match subcode_entry(result, subcode) {
        Some((code, name, meaning)) => format!("{result} / {code} {name}: {meaning}"),
        None if subcode != 0 => format!("{result} / subcode {subcode}"),
        None => result.to_string(),
    }
}
