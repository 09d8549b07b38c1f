//! The I/O port (§2.10): READ_SINGLE_IO and WRITE_SINGLE_IO with the YRC1000micro address
//! ranges, the firmware's own status signals, and the error reply.

use super::motion::motion_reply;
use super::wire::{decode_lenient, field_i32};
use super::Firmware;
use crate::motoros::wire::simple_message::{
    invalid, io_address, io_result, msg_type, Body, Message, MotionReply, ReadSingleIoReply, ReplyCode, ResultCode,
    WriteSingleIoReply, HEADER_LEN, MAX_FRAME_LEN, PREFIX_LEN,
};

impl Firmware {
    /// One received frame's raw bytes on the I/O port (§2.10): READ_SINGLE_IO and
    /// WRITE_SINGLE_IO with the YRC1000micro address ranges; an unknown type (or a group I/O /
    /// M-register message, which the codec cannot carry: not implemented) gets the error reply
    /// (type 2002, result 3 at body offset 0, subcode 3003 at offset 4), a too-short one the
    /// same with 3001. The I/O port answers whatever the comm_type.
    pub fn io_frame(&mut self, now_s: f64, frame: &[u8]) -> Message {
        self.advance(now_s);
        let ty = field_i32(frame, 4);
        if frame.len() < PREFIX_LEN + HEADER_LEN {
            return io_error_reply(invalid::MSGSIZE);
        }
        let expected = match ty {
            msg_type::READ_SINGLE_IO | msg_type::READ_GROUP_IO | msg_type::READ_MREGISTER => 20,
            msg_type::WRITE_SINGLE_IO | msg_type::WRITE_GROUP_IO | msg_type::WRITE_MREGISTER => 24,
            _ => return io_error_reply(invalid::MSGTYPE),
        };
        if frame.len() < expected {
            return io_error_reply(invalid::MSGSIZE);
        }
        match decode_lenient(&frame[..expected]) {
            Some(body @ (Body::ReadSingleIo(_) | Body::WriteSingleIo(_))) => self.io_body(&body),
            _ => io_error_reply(invalid::MSGTYPE),
        }
    }

    /// [`Firmware::io_frame`] for a decoded message.
    pub fn io_request(&mut self, now_s: f64, request: &Message) -> Message {
        let mut buf = [0u8; MAX_FRAME_LEN];
        match request.encode_into(&mut buf) {
            Ok(n) => self.io_frame(now_s, &buf[..n]),
            Err(_) => self.io_frame(now_s, &[]),
        }
    }

    pub(super) fn io_body(&mut self, body: &Body) -> Message {
        match body {
            Body::ReadSingleIo(r) => {
                let (value, result_code) = match self.read_io(r.address) {
                    Some(v) => (v, io_result::OK),
                    None => (0, io_result::READ_ADDRESS),
                };
                io_reply(Body::ReadSingleIoReply(ReadSingleIoReply { value, result_code }), result_code)
            }
            Body::WriteSingleIo(w) => {
                let result_code = self.write_io(w.address, w.value);
                io_reply(Body::WriteSingleIoReply(WriteSingleIoReply { result_code }), result_code)
            }
            _ => io_error_reply(invalid::MSGTYPE),
        }
    }

    /// A single-bit read (§2.10): None when MotoROS refuses the address (1001); else the
    /// firmware's own signal for the status addresses of [`io_address`], the value written
    /// before, or 0.
    pub fn read_io(&self, address: u32) -> Option<u32> {
        if !readable_bit_address(address) {
            return None;
        }
        use io_address::*;
        let b = |x: bool| u32::from(x);
        Some(match address {
            INIT_ROS_WAITING => b(self.init_ros),
            INIT_DONE | SERVER_RUNNING => 1,
            ALARM => b(self.alarm.is_some()),
            ERROR => b(self.error),
            PLAY => b(self.play),
            OPERATING => b(self.init_ros),
            HOLD => b(self.hold),
            SERVO_ON => b(self.servo_on),
            REMOTE => b(self.remote),
            ESTOP_EXTERNAL | ESTOP_PENDANT | ESTOP_CONTROLLER => b(!self.estop),
            _ => self.io.get(&address).copied().unwrap_or(0),
        })
    }

    /// A single-bit write (§2.10): the I/O result code: 1002 for an address MotoROS refuses
    /// (checked first), 1003 for a value other than 0 / 1, else 0 and the value is kept.
    pub fn write_io(&mut self, address: u32, value: u32) -> i32 {
        if !writable_bit_address(address) {
            return io_result::WRITE_ADDRESS;
        }
        if value > 1 {
            return io_result::VALUE;
        }
        self.io.insert(address, value);
        io_result::OK
    }
}

/// YRC1000micro addresses MotoROS reads (§2.10, `IoServer.h`).
const READ_RANGES: [(u32, u32); 13] = [
    (10, 5127),
    (10010, 15127),
    (20010, 21287),
    (27010, 29567),
    (30010, 31287),
    (37010, 39567),
    (40010, 42567),
    (50010, 55127),
    (60010, 60647),
    (70010, 79997),
    (80010, 85127),
    (87010, 87207),
    (1_000_000, 1_000_999),
];
/// YRC1000micro addresses MotoROS writes (§2.10).
const WRITE_RANGES: [(u32, u32); 4] = [(10010, 15127), (27010, 29567), (60010, 60647), (1_000_000, 1_000_559)];

/// Bit addresses ending in 8 or 9 are refused (§2.10); then the ranges.
fn readable_bit_address(address: u32) -> bool {
    address % 10 <= 7 && READ_RANGES.iter().any(|(lo, hi)| (*lo..=*hi).contains(&address))
}

fn writable_bit_address(address: u32) -> bool {
    address % 10 <= 7 && WRITE_RANGES.iter().any(|(lo, hi)| (*lo..=*hi).contains(&address))
}

/// The I/O port's error reply (§2.10): type 2002, comm 3, reply 1; result 3 at body offset 0
/// and the subcode at offset 4 (a 2002 parser sees robot_id 3, sequence = subcode), rest 0.
pub fn io_error_reply(subcode: i32) -> Message {
    motion_reply(MotionReply::new(ResultCode::INVALID.0, subcode, 0, ResultCode(0), 0))
}

fn io_reply(body: Body, result_code: i32) -> Message {
    Message::reply(body, if result_code == io_result::OK { ReplyCode::Success } else { ReplyCode::Failure })
}
