//! The message bodies MotoROS 1.9 exchanges (on a single-group controller, and the
//! JOINT_FEEDBACK_EX of a multi-group one), one struct per type
//! (fields as the fact sheet names them), and [`Body`], one variant per type.

use super::{describe_result, msg_type, Command, ResultCode, WIRE_JOINTS};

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

/// JOINT_FEEDBACK_EX (2017), controller to PC, body 532 (§2.7): `groups_number`
/// (`numberOfValidGroups`), then always [`FEEDBACK_EX_GROUPS`] JOINT_FEEDBACK bodies, one per
/// group slot (those of groups the controller lacks all zero). MotoROS sends it only with 2 or
/// more control groups, after that cycle's per-group JOINT_FEEDBACK (StateServer.c ~150-171,
/// SimpleMessage.c ~109: each block a copy of that group's JOINT_FEEDBACK body).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFeedbackEx {
    pub groups_number: i32,
    pub groups: [JointFeedback; FEEDBACK_EX_GROUPS],
}

/// Group blocks in a JOINT_FEEDBACK_EX body (`MOT_MAX_GR` in SimpleMessage.h, §2.7).
pub const FEEDBACK_EX_GROUPS: usize = 4;

impl JointFeedback {
    /// An all-zero body: a JOINT_FEEDBACK_EX block of a group the controller lacks (§2.7).
    pub const ZERO: JointFeedback = JointFeedback {
        robot_id: 0,
        valid_fields: 0,
        time_s: 0.0,
        positions: [0.0; WIRE_JOINTS],
        velocities: [0.0; WIRE_JOINTS],
        accelerations: [0.0; WIRE_JOINTS],
    };
}

/// ROBOT_STATUS (13), controller to PC, body 28 (§2.9, §5): TriStates except `error_code`
/// (plain) and `mode` ([`robot_mode`](super::robot_mode)).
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

/// READ_GROUP_IO (2007), body 4: a group address (its bits are `address * 10 + i`, §2.10).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadGroupIo {
    pub address: u32,
}

/// READ_GROUP_IO_REPLY (2008), body 8: the 8 bits as a value 0..255.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadGroupIoReply {
    pub value: u32,
    pub result_code: i32,
}

/// WRITE_GROUP_IO (2009), body 8.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteGroupIo {
    pub address: u32,
    pub value: u32,
}

/// WRITE_GROUP_IO_REPLY (2010), body 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteGroupIoReply {
    pub result_code: i32,
}

/// READ_MREGISTER (2012), body 4: the register (MotoROS adds 1000000 below 1000000, §2.10).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadMRegister {
    pub address: u32,
}

/// The reply to READ_MREGISTER: the **same id 2012**, body 8 (§2.10, §7: from 1.9.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadMRegisterReply {
    pub value: u32,
    pub result_code: i32,
}

/// WRITE_MREGISTER (2013), body 8.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteMRegister {
    pub address: u32,
    pub value: u32,
}

/// The reply to WRITE_MREGISTER: the **same id 2013**, body 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteMRegisterReply {
    pub result_code: i32,
}

/// MOTOMAN_SELECT_TOOL (2018), PC to controller on the motion port, body 12 (§2.8); answered
/// with a MOTOMAN_MOTION_REPLY. MotoROS reads group and tool as `int`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SelectTool {
    pub group_number: i32,
    pub tool_number: i32,
    /// motoman_driver sends 0.
    pub sequence: i32,
}

/// A message body, one variant per type. JOINT_FEEDBACK_EX (532 bytes) is held inline, not
/// boxed: bodies are copied without allocation on the state and streaming paths.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum Body {
    Ping,
    RobotStatus(RobotStatus),
    JointTrajPtFull(JointTrajPtFull),
    JointFeedback(JointFeedback),
    JointFeedbackEx(JointFeedbackEx),
    MotionCtrl(MotionCtrl),
    MotionReply(MotionReply),
    ReadSingleIo(ReadSingleIo),
    ReadSingleIoReply(ReadSingleIoReply),
    WriteSingleIo(WriteSingleIo),
    WriteSingleIoReply(WriteSingleIoReply),
    ReadGroupIo(ReadGroupIo),
    ReadGroupIoReply(ReadGroupIoReply),
    WriteGroupIo(WriteGroupIo),
    WriteGroupIoReply(WriteGroupIoReply),
    ReadMRegister(ReadMRegister),
    ReadMRegisterReply(ReadMRegisterReply),
    WriteMRegister(WriteMRegister),
    WriteMRegisterReply(WriteMRegisterReply),
    SelectTool(SelectTool),
}

impl Body {
    pub fn msg_type(&self) -> i32 {
        match self {
            Body::Ping => msg_type::PING,
            Body::RobotStatus(_) => msg_type::ROBOT_STATUS,
            Body::JointTrajPtFull(_) => msg_type::JOINT_TRAJ_PT_FULL,
            Body::JointFeedback(_) => msg_type::JOINT_FEEDBACK,
            Body::JointFeedbackEx(_) => msg_type::JOINT_FEEDBACK_EX,
            Body::MotionCtrl(_) => msg_type::MOTION_CTRL,
            Body::MotionReply(_) => msg_type::MOTION_REPLY,
            Body::ReadSingleIo(_) => msg_type::READ_SINGLE_IO,
            Body::ReadSingleIoReply(_) => msg_type::READ_SINGLE_IO_REPLY,
            Body::WriteSingleIo(_) => msg_type::WRITE_SINGLE_IO,
            Body::WriteSingleIoReply(_) => msg_type::WRITE_SINGLE_IO_REPLY,
            Body::ReadGroupIo(_) => msg_type::READ_GROUP_IO,
            Body::ReadGroupIoReply(_) => msg_type::READ_GROUP_IO_REPLY,
            Body::WriteGroupIo(_) => msg_type::WRITE_GROUP_IO,
            Body::WriteGroupIoReply(_) => msg_type::WRITE_GROUP_IO_REPLY,
            Body::ReadMRegister(_) | Body::ReadMRegisterReply(_) => msg_type::READ_MREGISTER,
            Body::WriteMRegister(_) | Body::WriteMRegisterReply(_) => msg_type::WRITE_MREGISTER,
            Body::SelectTool(_) => msg_type::SELECT_TOOL,
        }
    }

    /// Bytes of this body on the wire: its type's [`msg_type::body_len`], or for the M-register
    /// replies, which share their request's id, [`msg_type::reply_body_len`].
    pub fn body_len(&self) -> usize {
        let ty = self.msg_type();
        match self {
            Body::ReadMRegisterReply(_) | Body::WriteMRegisterReply(_) => msg_type::reply_body_len(ty),
            _ => msg_type::body_len(ty),
        }
        .expect("every Body has a size")
    }
}
