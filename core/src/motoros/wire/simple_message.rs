//! # simple_message, as MotoROS 1.9 speaks it on a single-group YRC1000micro
//!
//! The codec of ROS-Industrial's simple_message protocol between the PC and the controller
//! (`/work/shared/motoros-simple-message.md`, cited below as "fact sheet §n"): a 4-byte length
//! prefix that counts the bytes after itself (§1.2), a 12-byte header (`msg_type`,
//! `comm_type`, `reply_code`), a fixed body per type; every field a little-endian int32 or
//! IEEE-754 float32 (§1.3, the YRC1000micro's x86 CPU), joint arrays of 10, no padding.
//!
//! Decoding never panics: a frame that is short, too long for its type, of an unknown type or
//! with a bad header is a [`CodecError`]. Encoding writes into a caller's buffer
//! ([`Message::encode_into`], no allocation: the streaming hot path) or a `Vec`.
//!
//! Not the `simple_message` crate of crates.io: see the README ("MotoROS over TCP") for why.

use std::fmt;

/// Bytes of the length prefix.
pub const PREFIX_LEN: usize = 4;
/// Bytes of the header after the prefix (`msg_type`, `comm_type`, `reply_code`).
pub const HEADER_LEN: usize = 12;
/// industrial_core's socket buffer: every frame must be shorter than this (fact sheet §1.2).
pub const MAX_FRAME_LEN: usize = 1024;
/// Joint arrays on the wire always have 10 elements (§1.3); the MotoMINI uses the first 6.
pub const WIRE_JOINTS: usize = 10;
/// A JOINT_TRAJ_PT_FULL `time` at or above this is INVALID 3016 (s, §4.2, `MAX_TRAJECTORY_TIME_LENGTH`).
pub const MAX_TRAJECTORY_TIME_S: f32 = 14400.0;
/// Highest tool number of MOTOMAN_SELECT_TOOL (§2.8).
pub const MAX_TOOL_NO: i32 = 63;

/// MotoROS' TCP ports (§1.1).
pub mod port {
    /// Motion: MOTOMAN_MOTION_CTRL and JOINT_TRAJ_PT_FULL requests, MOTOMAN_MOTION_REPLY replies.
    pub const MOTION: u16 = 50240;
    /// State: JOINT_FEEDBACK and ROBOT_STATUS pushed by the controller.
    pub const STATE: u16 = 50241;
    /// I/O: READ_SINGLE_IO / WRITE_SINGLE_IO requests and their replies.
    pub const IO: u16 = 50242;
}

/// Controller I/O addresses MotoROS itself drives (§1.1, §5), read over the I/O port: the live state.
pub mod io_address {
    /// OT#889: INIT_ROS waits for motion.
    pub const INIT_ROS_WAITING: u32 = 11120;
    /// OT#890: "incmove done", set by STOP_TRAJ_MODE.
    pub const INCMOVE_DONE: u32 = 11121;
    /// OT#891: init done.
    pub const INIT_DONE: u32 = 11122;
    /// OT#892: connection server running.
    pub const SERVER_RUNNING: u32 = 11123;
    /// Alarm inputs (the first of 50010-50013).
    pub const ALARM: u32 = 50010;
    pub const ERROR: u32 = 50014;
    pub const PLAY: u32 = 50054;
    pub const OPERATING: u32 = 50070;
    pub const HOLD: u32 = 50071;
    pub const SERVO_ON: u32 = 50073;
    pub const REMOTE: u32 = 80011;
    /// E-stop chains (external, pendant, controller): 1 while released.
    pub const ESTOP_EXTERNAL: u32 = 80025;
    pub const ESTOP_PENDANT: u32 = 80026;
    pub const ESTOP_CONTROLLER: u32 = 80027;
}

/// `valid_fields` bits of JOINT_TRAJ_PT_FULL and JOINT_FEEDBACK (§2.2).
pub mod valid_fields {
    pub const TIME: i32 = 1;
    pub const POSITION: i32 = 2;
    pub const VELOCITY: i32 = 4;
    pub const ACCELERATION: i32 = 8;
}

/// Message type ids used by a single-group YRC1000micro (§2.1).
pub mod msg_type {
    pub const PING: i32 = 1;
    pub const ROBOT_STATUS: i32 = 13;
    pub const JOINT_TRAJ_PT_FULL: i32 = 14;
    pub const JOINT_FEEDBACK: i32 = 15;
    pub const MOTION_CTRL: i32 = 2001;
    pub const MOTION_REPLY: i32 = 2002;
    pub const READ_SINGLE_IO: i32 = 2003;
    pub const READ_SINGLE_IO_REPLY: i32 = 2004;
    pub const WRITE_SINGLE_IO: i32 = 2005;
    pub const WRITE_SINGLE_IO_REPLY: i32 = 2006;
    pub const READ_GROUP_IO: i32 = 2007;
    pub const READ_GROUP_IO_REPLY: i32 = 2008;
    pub const WRITE_GROUP_IO: i32 = 2009;
    pub const WRITE_GROUP_IO_REPLY: i32 = 2010;
    pub const MOTO_IOCTRL_REPLY: i32 = 2011;
    pub const READ_MREGISTER: i32 = 2012;
    pub const WRITE_MREGISTER: i32 = 2013;
    pub const JOINT_TRAJ_PT_FULL_EX: i32 = 2016;
    pub const JOINT_FEEDBACK_EX: i32 = 2017;
    pub const SELECT_TOOL: i32 = 2018;
    pub const GET_DH_PARAMETERS: i32 = 2020;
    /// Not used by MotoROS 1.9 (JOINT_TRAJ_PT_FULL instead); named for logs.
    pub const JOINT_POSITION: i32 = 10;
    /// Not used by MotoROS 1.9 (JOINT_TRAJ_PT_FULL instead); named for logs.
    pub const JOINT_TRAJ_PT: i32 = 11;

    /// The name of a message type id, for logs.
    pub fn name(id: i32) -> Option<&'static str> {
        Some(match id {
            PING => "PING",
            JOINT_POSITION => "JOINT_POSITION",
            JOINT_TRAJ_PT => "JOINT_TRAJ_PT",
            ROBOT_STATUS => "ROBOT_STATUS",
            JOINT_TRAJ_PT_FULL => "JOINT_TRAJ_PT_FULL",
            JOINT_FEEDBACK => "JOINT_FEEDBACK",
            MOTION_CTRL => "MOTOMAN_MOTION_CTRL",
            MOTION_REPLY => "MOTOMAN_MOTION_REPLY",
            READ_SINGLE_IO => "READ_SINGLE_IO",
            READ_SINGLE_IO_REPLY => "READ_SINGLE_IO_REPLY",
            WRITE_SINGLE_IO => "WRITE_SINGLE_IO",
            WRITE_SINGLE_IO_REPLY => "WRITE_SINGLE_IO_REPLY",
            READ_GROUP_IO => "READ_GROUP_IO",
            READ_GROUP_IO_REPLY => "READ_GROUP_IO_REPLY",
            WRITE_GROUP_IO => "WRITE_GROUP_IO",
            WRITE_GROUP_IO_REPLY => "WRITE_GROUP_IO_REPLY",
            MOTO_IOCTRL_REPLY => "MOTO_IOCTRL_REPLY",
            READ_MREGISTER => "READ_MREGISTER",
            WRITE_MREGISTER => "WRITE_MREGISTER",
            JOINT_TRAJ_PT_FULL_EX => "JOINT_TRAJ_PT_FULL_EX",
            JOINT_FEEDBACK_EX => "JOINT_FEEDBACK_EX",
            SELECT_TOOL => "MOTOMAN_SELECT_TOOL",
            GET_DH_PARAMETERS => "GET_DH_PARAMETERS",
            _ => return None,
        })
    }

    /// Body bytes of each type this codec decodes (§2.1), None for any other id.
    pub fn body_len(id: i32) -> Option<usize> {
        Some(match id {
            PING => 0,
            ROBOT_STATUS => 28,
            JOINT_TRAJ_PT_FULL => 136,
            JOINT_FEEDBACK => 132,
            MOTION_CTRL => 52,
            MOTION_REPLY => 60,
            READ_SINGLE_IO => 4,
            READ_SINGLE_IO_REPLY => 8,
            WRITE_SINGLE_IO => 8,
            WRITE_SINGLE_IO_REPLY => 4,
            _ => return None,
        })
    }
}

/// `comm_type` of the header (§1.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CommType {
    Topic = 1,
    ServiceRequest = 2,
    ServiceReply = 3,
}

/// `reply_code` of the header (§1.2): 0 for topics and requests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ReplyCode {
    Unused = 0,
    Success = 1,
    Failure = 2,
}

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
    (not_ready::INC_MOVE_ERROR, "INC_MOVE_ERROR", "the controller rejected an incremental move: robot_enable again"),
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

/// JOINT_TRAJ_PT_FULL (14), PC to controller, body 136 (§2.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointTrajPtFull {
    pub robot_id: i32,
    pub sequence: i32,
    pub valid_fields: i32,
    /// time_from_start (s), from the trajectory's start.
    pub time_s: f32,
    pub positions: [f32; WIRE_JOINTS],
    pub velocities: [f32; WIRE_JOINTS],
    pub accelerations: [f32; WIRE_JOINTS],
}

/// JOINT_FEEDBACK (15), controller to PC, body 132 (§2.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFeedback {
    pub robot_id: i32,
    pub valid_fields: i32,
    pub time_s: f32,
    pub positions: [f32; WIRE_JOINTS],
    pub velocities: [f32; WIRE_JOINTS],
    pub accelerations: [f32; WIRE_JOINTS],
}

/// TriState on the wire (§5): -1 unknown, 0 false, 1 true.
pub mod tri_state {
    pub const UNKNOWN: i32 = -1;
    pub const FALSE: i32 = 0;
    pub const TRUE: i32 = 1;
    pub fn from_bool(b: bool) -> i32 {
        if b {
            TRUE
        } else {
            FALSE
        }
    }
}

/// RobotMode on the wire (§5).
pub mod robot_mode {
    pub const UNKNOWN: i32 = -1;
    pub const MANUAL: i32 = 1;
    pub const AUTO: i32 = 2;
}

/// ROBOT_STATUS (13), controller to PC, body 28 (§2.9, §5): TriStates except `error_code`
/// (plain) and `mode` ([`robot_mode`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RobotStatus {
    pub drives_powered: i32,
    pub e_stopped: i32,
    pub error_code: i32,
    pub in_error: i32,
    pub in_motion: i32,
    pub mode: i32,
    pub motion_possible: i32,
}

/// MOTOMAN_MOTION_CTRL (2001), PC to controller, body 52 (§2.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionCtrl {
    pub robot_id: i32,
    pub sequence: i32,
    pub command: Command,
    pub data: [f32; WIRE_JOINTS],
}

impl MotionCtrl {
    /// What motoman_driver sends: group 0, sequence 0, data zero.
    pub fn new(command: Command) -> MotionCtrl {
        MotionCtrl { robot_id: 0, sequence: 0, command, data: [0.0; WIRE_JOINTS] }
    }
}

/// MOTOMAN_MOTION_REPLY (2002), controller to PC, body 60 (§2.5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionReply {
    pub robot_id: i32,
    pub sequence: i32,
    /// The command (2001) or message type (14, unknown) answered; unreliable before 1.9.11 (§7).
    pub command: i32,
    pub result: ResultCode,
    pub subcode: i32,
    pub data: [f32; WIRE_JOINTS],
}

impl MotionReply {
    pub fn new(robot_id: i32, sequence: i32, command: i32, result: ResultCode, subcode: i32) -> MotionReply {
        MotionReply { robot_id, sequence, command, result, subcode, data: [0.0; WIRE_JOINTS] }
    }
    /// [`describe_result`] of this reply.
    pub fn describe(&self) -> String {
        describe_result(self.result, self.subcode)
    }
}

/// READ_SINGLE_IO (2003), body 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadSingleIo {
    pub address: u32,
}

/// READ_SINGLE_IO_REPLY (2004), body 8.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadSingleIoReply {
    pub value: u32,
    pub result_code: i32,
}

/// WRITE_SINGLE_IO (2005), body 8.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteSingleIo {
    pub address: u32,
    pub value: u32,
}

/// WRITE_SINGLE_IO_REPLY (2006), body 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteSingleIoReply {
    pub result_code: i32,
}

/// I/O `result_code` values (§2.10).
pub mod io_result {
    pub const OK: i32 = 0;
    pub const READ_ADDRESS: i32 = 1001;
    pub const WRITE_ADDRESS: i32 = 1002;
    pub const VALUE: i32 = 1003;
    pub const READ_API: i32 = 1004;
    pub const WRITE_API: i32 = 1005;

    pub fn describe(code: i32) -> &'static str {
        match code {
            OK => "OK",
            READ_ADDRESS => "address cannot be read",
            WRITE_ADDRESS => "address cannot be written",
            VALUE => "value invalid",
            READ_API => "read API error",
            WRITE_API => "write API error",
            _ => "unknown I/O result",
        }
    }
}

/// A message body, one variant per type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Body {
    Ping,
    RobotStatus(RobotStatus),
    JointTrajPtFull(JointTrajPtFull),
    JointFeedback(JointFeedback),
    MotionCtrl(MotionCtrl),
    MotionReply(MotionReply),
    ReadSingleIo(ReadSingleIo),
    ReadSingleIoReply(ReadSingleIoReply),
    WriteSingleIo(WriteSingleIo),
    WriteSingleIoReply(WriteSingleIoReply),
}

impl Body {
    pub fn msg_type(&self) -> i32 {
        match self {
            Body::Ping => msg_type::PING,
            Body::RobotStatus(_) => msg_type::ROBOT_STATUS,
            Body::JointTrajPtFull(_) => msg_type::JOINT_TRAJ_PT_FULL,
            Body::JointFeedback(_) => msg_type::JOINT_FEEDBACK,
            Body::MotionCtrl(_) => msg_type::MOTION_CTRL,
            Body::MotionReply(_) => msg_type::MOTION_REPLY,
            Body::ReadSingleIo(_) => msg_type::READ_SINGLE_IO,
            Body::ReadSingleIoReply(_) => msg_type::READ_SINGLE_IO_REPLY,
            Body::WriteSingleIo(_) => msg_type::WRITE_SINGLE_IO,
            Body::WriteSingleIoReply(_) => msg_type::WRITE_SINGLE_IO_REPLY,
        }
    }
}

/// One whole frame: header fields and body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Message {
    pub comm_type: CommType,
    pub reply_code: ReplyCode,
    pub body: Body,
}

impl Message {
    /// A request from the PC (comm 2, reply 0; §1.4).
    pub fn request(body: Body) -> Message {
        Message { comm_type: CommType::ServiceRequest, reply_code: ReplyCode::Unused, body }
    }
    /// A pushed state message (comm 1, reply 0).
    pub fn topic(body: Body) -> Message {
        Message { comm_type: CommType::Topic, reply_code: ReplyCode::Unused, body }
    }
    /// A reply (comm 3) with `reply_code` SUCCESS or FAILURE.
    pub fn reply(body: Body, reply_code: ReplyCode) -> Message {
        Message { comm_type: CommType::ServiceReply, reply_code, body }
    }
    pub fn msg_type(&self) -> i32 {
        self.body.msg_type()
    }
    /// Bytes on the wire: prefix + header + body.
    pub fn frame_len(&self) -> usize {
        PREFIX_LEN + HEADER_LEN + msg_type::body_len(self.msg_type()).expect("every Body has a size")
    }

    /// Writes the frame at the start of `buf` and returns its length; no allocation.
    /// Err(BufferTooSmall) when `buf` is shorter than [`Message::frame_len`].
    pub fn encode_into(&self, buf: &mut [u8]) -> Result<usize, CodecError> {
        let n = self.frame_len();
        if buf.len() < n {
            return Err(CodecError::BufferTooSmall { needed: n, got: buf.len() });
        }
        let mut w = Writer { buf: &mut buf[..n], at: 0 };
        w.i32((n - PREFIX_LEN) as i32);
        w.i32(self.msg_type());
        w.i32(self.comm_type as i32);
        w.i32(self.reply_code as i32);
        match &self.body {
            Body::Ping => {}
            Body::RobotStatus(s) => {
                for v in
                    [s.drives_powered, s.e_stopped, s.error_code, s.in_error, s.in_motion, s.mode, s.motion_possible]
                {
                    w.i32(v);
                }
            }
            Body::JointTrajPtFull(p) => {
                w.i32(p.robot_id);
                w.i32(p.sequence);
                w.i32(p.valid_fields);
                w.f32(p.time_s);
                w.f32s(&p.positions);
                w.f32s(&p.velocities);
                w.f32s(&p.accelerations);
            }
            Body::JointFeedback(p) => {
                w.i32(p.robot_id);
                w.i32(p.valid_fields);
                w.f32(p.time_s);
                w.f32s(&p.positions);
                w.f32s(&p.velocities);
                w.f32s(&p.accelerations);
            }
            Body::MotionCtrl(c) => {
                w.i32(c.robot_id);
                w.i32(c.sequence);
                w.i32(c.command.0);
                w.f32s(&c.data);
            }
            Body::MotionReply(r) => {
                w.i32(r.robot_id);
                w.i32(r.sequence);
                w.i32(r.command);
                w.i32(r.result.0);
                w.i32(r.subcode);
                w.f32s(&r.data);
            }
            Body::ReadSingleIo(r) => w.u32(r.address),
            Body::ReadSingleIoReply(r) => {
                w.u32(r.value);
                w.i32(r.result_code);
            }
            Body::WriteSingleIo(r) => {
                w.u32(r.address);
                w.u32(r.value);
            }
            Body::WriteSingleIoReply(r) => w.i32(r.result_code),
        }
        debug_assert_eq!(w.at, n);
        Ok(n)
    }

    /// The frame as a new `Vec`.
    pub fn encode(&self) -> Vec<u8> {
        let mut v = vec![0u8; self.frame_len()];
        self.encode_into(&mut v).expect("sized to frame_len");
        v
    }

    /// Decodes one whole frame (prefix included). The prefix must match the slice: a shorter
    /// slice is [`CodecError::Truncated`], a longer one [`CodecError::TrailingBytes`].
    pub fn decode(frame: &[u8]) -> Result<Message, CodecError> {
        if frame.len() < PREFIX_LEN {
            return Err(CodecError::Truncated { needed: PREFIX_LEN, got: frame.len() });
        }
        let length = body_length_from_prefix(frame[..PREFIX_LEN].try_into().expect("4 bytes"))?;
        let needed = PREFIX_LEN + length;
        if frame.len() < needed {
            return Err(CodecError::Truncated { needed, got: frame.len() });
        }
        if frame.len() > needed {
            return Err(CodecError::TrailingBytes { length: needed, got: frame.len() });
        }
        Message::decode_after_prefix(&frame[PREFIX_LEN..])
    }

    /// Decodes header + body (the `length` bytes after the prefix).
    pub fn decode_after_prefix(bytes: &[u8]) -> Result<Message, CodecError> {
        if bytes.len() < HEADER_LEN {
            return Err(CodecError::Truncated { needed: PREFIX_LEN + HEADER_LEN, got: PREFIX_LEN + bytes.len() });
        }
        let mut r = Reader { buf: bytes, at: 0 };
        let ty = r.i32();
        let comm = r.i32();
        let reply = r.i32();
        let comm_type = match comm {
            1 => CommType::Topic,
            2 => CommType::ServiceRequest,
            3 => CommType::ServiceReply,
            other => return Err(CodecError::BadHeader { msg_type: ty, comm_type: other, reply_code: reply }),
        };
        let reply_code = match (comm_type, reply) {
            (CommType::ServiceReply, 1) => ReplyCode::Success,
            (CommType::ServiceReply, 2) => ReplyCode::Failure,
            (CommType::Topic | CommType::ServiceRequest, 0) => ReplyCode::Unused,
            _ => return Err(CodecError::BadHeader { msg_type: ty, comm_type: comm, reply_code: reply }),
        };
        let Some(expected) = msg_type::body_len(ty) else {
            return Err(CodecError::UnknownType { msg_type: ty });
        };
        let got = bytes.len() - HEADER_LEN;
        if got != expected {
            return Err(CodecError::BodySize { msg_type: ty, expected, got });
        }
        let body = match ty {
            msg_type::PING => Body::Ping,
            msg_type::ROBOT_STATUS => Body::RobotStatus(RobotStatus {
                drives_powered: r.i32(),
                e_stopped: r.i32(),
                error_code: r.i32(),
                in_error: r.i32(),
                in_motion: r.i32(),
                mode: r.i32(),
                motion_possible: r.i32(),
            }),
            msg_type::JOINT_TRAJ_PT_FULL => Body::JointTrajPtFull(JointTrajPtFull {
                robot_id: r.i32(),
                sequence: r.i32(),
                valid_fields: r.i32(),
                time_s: r.f32(),
                positions: r.f32s(),
                velocities: r.f32s(),
                accelerations: r.f32s(),
            }),
            msg_type::JOINT_FEEDBACK => Body::JointFeedback(JointFeedback {
                robot_id: r.i32(),
                valid_fields: r.i32(),
                time_s: r.f32(),
                positions: r.f32s(),
                velocities: r.f32s(),
                accelerations: r.f32s(),
            }),
            msg_type::MOTION_CTRL => Body::MotionCtrl(MotionCtrl {
                robot_id: r.i32(),
                sequence: r.i32(),
                command: Command(r.i32()),
                data: r.f32s(),
            }),
            msg_type::MOTION_REPLY => Body::MotionReply(MotionReply {
                robot_id: r.i32(),
                sequence: r.i32(),
                command: r.i32(),
                result: ResultCode(r.i32()),
                subcode: r.i32(),
                data: r.f32s(),
            }),
            msg_type::READ_SINGLE_IO => Body::ReadSingleIo(ReadSingleIo { address: r.u32() }),
            msg_type::READ_SINGLE_IO_REPLY => {
                Body::ReadSingleIoReply(ReadSingleIoReply { value: r.u32(), result_code: r.i32() })
            }
            msg_type::WRITE_SINGLE_IO => Body::WriteSingleIo(WriteSingleIo { address: r.u32(), value: r.u32() }),
            msg_type::WRITE_SINGLE_IO_REPLY => Body::WriteSingleIoReply(WriteSingleIoReply { result_code: r.i32() }),
            _ => unreachable!("body_len covers exactly these types"),
        };
        Ok(Message { comm_type, reply_code, body })
    }
}

/// The `length` of a prefix (bytes after it), checked: at least the header, and the frame
/// shorter than [`MAX_FRAME_LEN`].
pub fn body_length_from_prefix(prefix: [u8; PREFIX_LEN]) -> Result<usize, CodecError> {
    let length = i32::from_le_bytes(prefix);
    if length < HEADER_LEN as i32 {
        return Err(CodecError::BadLength { length });
    }
    if length as usize + PREFIX_LEN >= MAX_FRAME_LEN {
        return Err(CodecError::Oversized { length: length as usize });
    }
    Ok(length as usize)
}

/// The `msg_type` of a frame's header, when at least that much of it is there (for a reply
/// to a frame that does not decode, as MotoROS answers 3001 / 3003).
pub fn peek_msg_type(frame: &[u8]) -> Option<i32> {
    frame.get(PREFIX_LEN..PREFIX_LEN + 4).map(|b| i32::from_le_bytes(b.try_into().expect("4 bytes")))
}

/// Why bytes are not a message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CodecError {
    /// Fewer bytes than the prefix announces (or than a prefix and header).
    Truncated { needed: usize, got: usize },
    /// More bytes than the prefix announces (`length`: the frame's size by its prefix, prefix
    /// included).
    TrailingBytes { length: usize, got: usize },
    /// A length prefix smaller than the header (negative included).
    BadLength { length: i32 },
    /// A frame of [`MAX_FRAME_LEN`] bytes or more.
    Oversized { length: usize },
    /// A `comm_type` / `reply_code` pair simple_message drops (§1.2).
    BadHeader { msg_type: i32, comm_type: i32, reply_code: i32 },
    /// A type id this codec does not know (MotoROS answers INVALID 3003).
    UnknownType { msg_type: i32 },
    /// A body of the wrong size for its type (shorter: MotoROS answers INVALID 3001).
    BodySize { msg_type: i32, expected: usize, got: usize },
    /// [`Message::encode_into`] was given a buffer that is too short.
    BufferTooSmall { needed: usize, got: usize },
}

impl fmt::Display for CodecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ty = |t: &i32| match msg_type::name(*t) {
            Some(n) => format!("{t} {n}"),
            None => t.to_string(),
        };
        match self {
            CodecError::Truncated { needed, got } => write!(f, "truncated frame: {got} of {needed} bytes"),
            CodecError::TrailingBytes { length, got } => {
                write!(f, "{got} bytes given, the length prefix announces a {length}-byte frame")
            }
            CodecError::BadLength { length } => {
                write!(f, "length prefix {length} is smaller than the {HEADER_LEN}-byte header")
            }
            CodecError::Oversized { length } => {
                write!(f, "length prefix {length}: frames must be shorter than {MAX_FRAME_LEN} bytes")
            }
            CodecError::BadHeader { msg_type, comm_type, reply_code } => {
                write!(f, "invalid header for type {}: comm_type {comm_type}, reply_code {reply_code}", ty(msg_type))
            }
            CodecError::UnknownType { msg_type } => write!(f, "unknown message type {}", ty(msg_type)),
            CodecError::BodySize { msg_type, expected, got } => {
                write!(f, "type {}: body of {got} bytes, {expected} expected", ty(msg_type))
            }
            CodecError::BufferTooSmall { needed, got } => write!(f, "buffer of {got} bytes, {needed} needed"),
        }
    }
}

impl std::error::Error for CodecError {}

struct Writer<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    fn put(&mut self, b: [u8; 4]) {
        self.buf[self.at..self.at + 4].copy_from_slice(&b);
        self.at += 4;
    }
    fn i32(&mut self, v: i32) {
        self.put(v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.put(v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.put(v.to_le_bytes());
    }
    fn f32s(&mut self, v: &[f32; WIRE_JOINTS]) {
        v.iter().for_each(|x| self.f32(*x));
    }
}

/// Reads fields in order; callers check the length first, so reads never run past the end.
struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self) -> [u8; 4] {
        let b = self.buf[self.at..self.at + 4].try_into().expect("length checked");
        self.at += 4;
        b
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
    fn f32s(&mut self) -> [f32; WIRE_JOINTS] {
        std::array::from_fn(|_| self.f32())
    }
}

/// Reads one frame from a byte stream: the prefix, then exactly `length` bytes, into `buf`
/// (no allocation). Returns the whole frame's length in `buf`. A bad prefix is an
/// [`std::io::ErrorKind::InvalidData`] error whose text is the [`CodecError`]'s and which
/// carries it ([`codec_error_of`] gets it back).
pub fn read_frame<R: std::io::Read>(r: &mut R, buf: &mut [u8; MAX_FRAME_LEN]) -> std::io::Result<usize> {
    r.read_exact(&mut buf[..PREFIX_LEN])?;
    let length = body_length_from_prefix(buf[..PREFIX_LEN].try_into().expect("4 bytes"))
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
    r.read_exact(&mut buf[PREFIX_LEN..PREFIX_LEN + length])?;
    Ok(PREFIX_LEN + length)
}

/// The [`CodecError`] inside an I/O error from [`read_frame`], if it holds one.
pub fn codec_error_of(e: &std::io::Error) -> Option<&CodecError> {
    e.get_ref().and_then(|inner| inner.downcast_ref::<CodecError>())
}
