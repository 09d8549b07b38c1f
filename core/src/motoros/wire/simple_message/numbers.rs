//! The protocol's numbers, each defined once: MotoROS' TCP ports, the YRC1000micro I/O
//! addresses MotoROS serves, `valid_fields` bits, message types and their body sizes, the
//! header's `comm_type` and `reply_code`, TriState, robot modes and I/O result codes.

/// MotoROS' TCP ports (§1.1).
pub mod port {
    /// Motion: MOTOMAN_MOTION_CTRL and JOINT_TRAJ_PT_FULL requests, MOTOMAN_MOTION_REPLY replies.
    pub const MOTION: u16 = 50240;
    /// State: JOINT_FEEDBACK and ROBOT_STATUS pushed by the controller.
    pub const STATE: u16 = 50241;
    /// I/O: single-bit, group I/O and M-register requests and their replies.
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
            JOINT_FEEDBACK_EX => 4 + 4 * 132,
            MOTION_CTRL => 52,
            MOTION_REPLY => 60,
            READ_SINGLE_IO => 4,
            READ_SINGLE_IO_REPLY => 8,
            WRITE_SINGLE_IO => 8,
            WRITE_SINGLE_IO_REPLY => 4,
            READ_GROUP_IO => 4,
            READ_GROUP_IO_REPLY => 8,
            WRITE_GROUP_IO => 8,
            WRITE_GROUP_IO_REPLY => 4,
            READ_MREGISTER => 4,
            WRITE_MREGISTER => 8,
            SELECT_TOOL => 12,
            _ => return None,
        })
    }

    /// The reply's body bytes of a request whose reply has the **same id** and another size:
    /// READ_MREGISTER (reply 8) and WRITE_MREGISTER (reply 4) (§2.1, §2.10). None for any other id.
    /// A frame of such a type is the request or the reply by its size.
    pub fn reply_body_len(id: i32) -> Option<usize> {
        match id {
            READ_MREGISTER => Some(8),
            WRITE_MREGISTER => Some(4),
            _ => None,
        }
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
