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

    /// The name of a message type id, for logs.
    pub fn name(id: i32) -> Option<&'static str> {
        Some(match id {
            PING => "PING",
            10 => "JOINT_POSITION",
            11 => "JOINT_TRAJ_PT",
            ROBOT_STATUS => "ROBOT_STATUS",
            JOINT_TRAJ_PT_FULL => "JOINT_TRAJ_PT_FULL",
            JOINT_FEEDBACK => "JOINT_FEEDBACK",
            MOTION_CTRL => "MOTOMAN_MOTION_CTRL",
            MOTION_REPLY => "MOTOMAN_MOTION_REPLY",
            READ_SINGLE_IO => "READ_SINGLE_IO",
            READ_SINGLE_IO_REPLY => "READ_SINGLE_IO_REPLY",
            WRITE_SINGLE_IO => "WRITE_SINGLE_IO",
            WRITE_SINGLE_IO_REPLY => "WRITE_SINGLE_IO_REPLY",
            2007 => "READ_GROUP_IO",
            2008 => "READ_GROUP_IO_REPLY",
            2009 => "WRITE_GROUP_IO",
            2010 => "WRITE_GROUP_IO_REPLY",
            2011 => "MOTO_IOCTRL_REPLY",
            2012 => "READ_MREGISTER",
            2013 => "WRITE_MREGISTER",
            2016 => "JOINT_TRAJ_PT_FULL_EX",
            2017 => "JOINT_FEEDBACK_EX",
            2018 => "MOTOMAN_SELECT_TOOL",
            2020 => "GET_DH_PARAMETERS",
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

/// INVALID (3xxx) and NOT_READY (5xxx) subcodes (§3.3, §3.4): (code, name, meaning).
const SUBCODES: &[(i32, &str, &str)] = &[
    (3000, "UNSPECIFIED", "invalid message, no detail"),
    (3001, "MSGSIZE", "message shorter than its type needs"),
    (3002, "MSGHEADER", "bad message header"),
    (3003, "MSGTYPE", "message type unknown on this port"),
    (3004, "GROUPNO", "control group number out of range"),
    (3005, "SEQUENCE", "negative sequence number"),
    (3006, "COMMAND", "unknown command"),
    (3010, "DATA", "invalid data"),
    (3011, "DATA_START_POS", "Trajectory start position doesn't match current robot position"),
    (3012, "DATA_POSITION", "position out of range"),
    (3013, "DATA_SPEED", "velocity above the axis' maximum speed"),
    (3014, "DATA_ACCEL", "acceleration out of range"),
    (3015, "DATA_INSUFFICIENT", "valid_fields lacks time, position or velocity"),
    (3016, "DATA_TIME", "time_from_start of 14400 s or more"),
    (3017, "DATA_TOOLNO", "tool number outside 0..63"),
    (5000, "UNSPECIFIED", "not ready, no detail"),
    (5001, "ALARM", "an alarm is active: reset it (robot_enable resets a resettable alarm)"),
    (5002, "ERROR", "an error is active: cancel it on the pendant"),
    (5003, "ESTOP", "an emergency stop is pressed: release it, then robot_enable"),
    (5004, "NOT_PLAY", "the pendant is not in PLAY mode: turn the mode key to PLAY"),
    (5005, "NOT_REMOTE", "the controller is not in REMOTE mode: turn the pendant's key to REMOTE"),
    (5006, "SERVO_OFF", "servo power is off (or energy-saving): robot_enable turns it on"),
    (5007, "HOLD", "HOLD is active: release the pendant's HOLD"),
    (5008, "NOT_STARTED", "no job running: INIT_ROS is missing or could not be started; check that the job INIT_ROS exists on the pendant (JOB list) and can start"),
    (5009, "WAITING_ROS", "INIT_ROS is not at its WAIT yet"),
    (5010, "SKILLSEND", "not ready for another reason (briefly during STOP_MOTION)"),
    (5011, "PFL_ACTIVE", "power-and-force limiting stopped the arm: robot_enable again"),
    (5012, "INC_MOVE_ERROR", "the controller rejected an incremental move: robot_enable again"),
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
