//! The I/O port (§2.10): single bits (READ_SINGLE_IO 2003, WRITE_SINGLE_IO 2005), groups of 8
//! bits (READ_GROUP_IO 2007, WRITE_GROUP_IO 2009) and M registers (READ_MREGISTER 2012,
//! WRITE_MREGISTER 2013, answered with the same ids), checked by
//! [`io_rules`](crate::motoros::wire::io_rules) (the YRC1000micro ranges, the 8/9 rule, the value
//! bounds); the firmware's own status signals; the error reply.

use super::motion::motion_reply;
use super::wire::{decode_lenient, field_i32};
use super::Firmware;
use crate::motoros::wire::io_rules::{self, IoAccess};
use crate::motoros::wire::simple_message::{
    invalid, io_address, io_result, msg_type, Body, Message, MotionReply, ReadGroupIoReply, ReadMRegisterReply,
    ReadSingleIoReply, ReplyCode, ResultCode, WriteGroupIoReply, WriteMRegisterReply, WriteSingleIoReply, HEADER_LEN,
    MAX_FRAME_LEN, PREFIX_LEN,
};

impl Firmware {
    /// One received frame's raw bytes on the I/O port (§2.10): the six I/O requests; an
    /// unknown type gets the error reply (type 2002, result 3 at body offset 0, subcode 3003 at
    /// offset 4), a too-short one the same with 3001. The I/O port answers whatever the
    /// comm_type.
    pub fn io_frame(&mut self, now_s: f64, frame: &[u8]) -> Message {
        self.advance(now_s);
        let ty = field_i32(frame, 4);
        if frame.len() < PREFIX_LEN + HEADER_LEN {
            return io_error_reply(invalid::MSGSIZE);
        }
        let Some(expected) = io_expected_len(ty) else {
            return io_error_reply(invalid::MSGTYPE);
        };
        if frame.len() < expected {
            return io_error_reply(invalid::MSGSIZE);
        }
        match decode_lenient(&frame[..expected]) {
            Some(body) => self.io_body(&body),
            None => io_error_reply(invalid::MSGTYPE),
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

    /// An I/O request's reply (the header's reply_code 1 on result 0, else 2); any other body
    /// gets the error reply 3003.
    pub(super) fn io_body(&mut self, body: &Body) -> Message {
        let (reply, code) = match body {
            Body::ReadSingleIo(r) => {
                let (value, result_code) = self.io_read(r.address, IoAccess::Bit);
                (Body::ReadSingleIoReply(ReadSingleIoReply { value, result_code }), result_code)
            }
            Body::WriteSingleIo(w) => {
                let result_code = self.io_write(w.address, w.value, IoAccess::Bit);
                (Body::WriteSingleIoReply(WriteSingleIoReply { result_code }), result_code)
            }
            Body::ReadGroupIo(r) => {
                let (value, result_code) = self.io_read(r.address, IoAccess::Group);
                (Body::ReadGroupIoReply(ReadGroupIoReply { value, result_code }), result_code)
            }
            Body::WriteGroupIo(w) => {
                let result_code = self.io_write(w.address, w.value, IoAccess::Group);
                (Body::WriteGroupIoReply(WriteGroupIoReply { result_code }), result_code)
            }
            Body::ReadMRegister(r) => {
                let (value, result_code) = self.io_read(r.address, IoAccess::Register);
                (Body::ReadMRegisterReply(ReadMRegisterReply { value, result_code }), result_code)
            }
            Body::WriteMRegister(w) => {
                let result_code = self.io_write(w.address, w.value, IoAccess::Register);
                (Body::WriteMRegisterReply(WriteMRegisterReply { result_code }), result_code)
            }
            _ => return io_error_reply(invalid::MSGTYPE),
        };
        Message::reply(reply, if code == io_result::OK { ReplyCode::Success } else { ReplyCode::Failure })
    }

    /// A read of `access` width (§2.10): (value, result code). 1001 with value 0 for an
    /// address MotoROS refuses; 1004 with value 0 while the controller's read call fails
    /// ([`Firmware::set_io_api_error`]); else the value: a bit's, the 8 bits of a group as
    /// `bit_i << i`, an M register's.
    pub fn io_read(&self, address: u32, access: IoAccess) -> (u32, i32) {
        let code = io_rules::read_check(address, access);
        if code != io_result::OK {
            return (0, code);
        }
        if self.io_api_error {
            return (0, io_result::READ_API);
        }
        let value = match access {
            IoAccess::Bit => self.io_value(address),
            // `resultValue |= ioValue[i] << i` (IoServer.c `Ros_IoServer_ReadIOGroup`).
            IoAccess::Group => io_rules::group_bits(address)
                .iter()
                .enumerate()
                .fold(0u32, |acc, (i, a)| acc | (self.io_value(*a) & 0xFFFF).wrapping_shl(i as u32)),
            IoAccess::Register => self.io_value(io_rules::mregister_address(address)),
        };
        (value, io_result::OK)
    }

    /// A write of `access` width (§2.10): the result code ([`io_rules::write_check`]: 1002,
    /// then 1003); 1005 while the controller's write call fails; else 0 and the value is kept
    /// (a group's as its 8 bits).
    pub fn io_write(&mut self, address: u32, value: u32, access: IoAccess) -> i32 {
        let code = io_rules::write_check(address, value, access);
        if code != io_result::OK {
            return code;
        }
        if self.io_api_error {
            return io_result::WRITE_API;
        }
        match access {
            IoAccess::Bit => {
                self.io.insert(address, value);
            }
            IoAccess::Group => {
                for (i, a) in io_rules::group_bits(address).iter().enumerate() {
                    self.io.insert(*a, (value >> i) & 1);
                }
            }
            IoAccess::Register => {
                self.io.insert(io_rules::mregister_address(address), value);
            }
        }
        io_result::OK
    }

    /// A single-bit read (§2.10): None when MotoROS refuses the address (1001) or the read
    /// call fails (1004); else the value.
    pub fn read_io(&self, address: u32) -> Option<u32> {
        match self.io_read(address, IoAccess::Bit) {
            (v, io_result::OK) => Some(v),
            _ => None,
        }
    }

    /// A single-bit write (§2.10): the I/O result code (1002, 1003, 1005, or 0).
    pub fn write_io(&mut self, address: u32, value: u32) -> i32 {
        self.io_write(address, value, IoAccess::Bit)
    }

    /// From now on the controller's I/O calls fail (`mpReadIO` / `mpWriteIO` return an error),
    /// or work again: an accepted read answers 1004, an accepted write 1005 (fault injection;
    /// the control port's `io-api-error on|off`).
    pub fn set_io_api_error(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        self.io_api_error = on;
    }

    /// Whether the controller's I/O calls fail ([`Firmware::set_io_api_error`]).
    pub fn io_api_error(&self) -> bool {
        self.io_api_error
    }

    /// The value at one address: the firmware's own signal for the status addresses of
    /// [`io_address`], else the value written before, or 0.
    fn io_value(&self, address: u32) -> u32 {
        use io_address::*;
        let b = |x: bool| u32::from(x);
        match address {
            INIT_ROS_WAITING => b(self.ot889),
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
        }
    }
}

/// The I/O port's error reply (§2.10): type 2002, comm 3, reply 1; result 3 at body offset 0
/// and the subcode at offset 4 (a 2002 parser sees robot_id 3, sequence = subcode), rest 0.
pub fn io_error_reply(subcode: i32) -> Message {
    motion_reply(MotionReply::new(ResultCode::INVALID.0, subcode, 0, ResultCode(0), 0))
}

#[cfg(test)]
#[path = "io_tests.rs"]
mod tests;

/// The size of the message at the start of `bytes`, as the I/O port judges it
/// (`Ros_IoServer_GetExpectedByteSizeForMessageType`, IoServer.c ~133-164): from `msg_type`
/// alone; None with fewer than the 16 bytes of prefix and header, or for a type the port does
/// not know (§1.2 table).
pub fn io_message_len(bytes: &[u8]) -> Option<usize> {
    if bytes.len() < PREFIX_LEN + HEADER_LEN {
        return None;
    }
    io_expected_len(field_i32(bytes, 4))
}

fn io_expected_len(ty: i32) -> Option<usize> {
    match ty {
        msg_type::READ_SINGLE_IO | msg_type::READ_GROUP_IO | msg_type::READ_MREGISTER => Some(20),
        msg_type::WRITE_SINGLE_IO | msg_type::WRITE_GROUP_IO | msg_type::WRITE_MREGISTER => Some(24),
        _ => None,
    }
}
