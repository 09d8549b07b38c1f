//! Whole frames: [`Message`] encoded into a caller's buffer or a `Vec` and decoded without
//! panicking, the length prefix checked, and one frame read from a byte stream.

use super::{
    msg_type, Body, CodecError, CommType, Command, JointFeedback, JointFeedbackEx, JointTrajPtFull, MotionCtrl,
    MotionReply, ReadGroupIo, ReadGroupIoReply, ReadMRegister, ReadMRegisterReply, ReadSingleIo, ReadSingleIoReply,
    ReplyCode, ResultCode, RobotStatus, SelectTool, WriteGroupIo, WriteGroupIoReply, WriteMRegister,
    WriteMRegisterReply, WriteSingleIo, WriteSingleIoReply, HEADER_LEN, MAX_FRAME_LEN, PREFIX_LEN, WIRE_JOINTS,
};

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
        PREFIX_LEN + HEADER_LEN + self.body.body_len()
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
            Body::JointFeedback(p) => w.feedback(p),
            Body::JointFeedbackEx(x) => {
                w.i32(x.groups_number);
                for g in &x.groups {
                    w.feedback(g);
                }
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
            Body::ReadSingleIo(ReadSingleIo { address })
            | Body::ReadGroupIo(ReadGroupIo { address })
            | Body::ReadMRegister(ReadMRegister { address }) => w.u32(*address),
            Body::ReadSingleIoReply(ReadSingleIoReply { value, result_code })
            | Body::ReadGroupIoReply(ReadGroupIoReply { value, result_code })
            | Body::ReadMRegisterReply(ReadMRegisterReply { value, result_code }) => {
                w.u32(*value);
                w.i32(*result_code);
            }
            Body::WriteSingleIo(WriteSingleIo { address, value })
            | Body::WriteGroupIo(WriteGroupIo { address, value })
            | Body::WriteMRegister(WriteMRegister { address, value }) => {
                w.u32(*address);
                w.u32(*value);
            }
            Body::WriteSingleIoReply(WriteSingleIoReply { result_code })
            | Body::WriteGroupIoReply(WriteGroupIoReply { result_code })
            | Body::WriteMRegisterReply(WriteMRegisterReply { result_code }) => w.i32(*result_code),
            Body::SelectTool(t) => {
                w.i32(t.group_number);
                w.i32(t.tool_number);
                w.i32(t.sequence);
            }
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
        // An M-register reply has its request's id and another size.
        let is_reply_body = got != expected && msg_type::reply_body_len(ty) == Some(got);
        if got != expected && !is_reply_body {
            return Err(CodecError::BodySize { msg_type: ty, expected, got });
        }
        let body = if is_reply_body { decode_reply_body(ty, &mut r) } else { decode_body(ty, &mut r) };
        Ok(Message { comm_type, reply_code, body })
    }
}

/// The M-register replies, which share their request's id ([`msg_type::reply_body_len`]).
fn decode_reply_body(ty: i32, r: &mut Reader<'_>) -> Body {
    match ty {
        msg_type::READ_MREGISTER => {
            Body::ReadMRegisterReply(ReadMRegisterReply { value: r.u32(), result_code: r.i32() })
        }
        msg_type::WRITE_MREGISTER => Body::WriteMRegisterReply(WriteMRegisterReply { result_code: r.i32() }),
        _ => unreachable!("reply_body_len covers exactly these types"),
    }
}

/// A body of its type's [`msg_type::body_len`], its length checked by the caller.
fn decode_body(ty: i32, r: &mut Reader<'_>) -> Body {
    match ty {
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
        msg_type::JOINT_FEEDBACK => Body::JointFeedback(r.feedback()),
        msg_type::JOINT_FEEDBACK_EX => {
            let groups_number = r.i32();
            Body::JointFeedbackEx(JointFeedbackEx { groups_number, groups: std::array::from_fn(|_| r.feedback()) })
        }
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
        msg_type::READ_GROUP_IO => Body::ReadGroupIo(ReadGroupIo { address: r.u32() }),
        msg_type::READ_GROUP_IO_REPLY => {
            Body::ReadGroupIoReply(ReadGroupIoReply { value: r.u32(), result_code: r.i32() })
        }
        msg_type::WRITE_GROUP_IO => Body::WriteGroupIo(WriteGroupIo { address: r.u32(), value: r.u32() }),
        msg_type::WRITE_GROUP_IO_REPLY => Body::WriteGroupIoReply(WriteGroupIoReply { result_code: r.i32() }),
        msg_type::READ_MREGISTER => Body::ReadMRegister(ReadMRegister { address: r.u32() }),
        msg_type::WRITE_MREGISTER => Body::WriteMRegister(WriteMRegister { address: r.u32(), value: r.u32() }),
        msg_type::SELECT_TOOL => {
            Body::SelectTool(SelectTool { group_number: r.i32(), tool_number: r.i32(), sequence: r.i32() })
        }
        _ => unreachable!("body_len covers exactly these types"),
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
    /// A JOINT_FEEDBACK body (§2.3), alone or as a JOINT_FEEDBACK_EX block (§2.7).
    fn feedback(&mut self, p: &JointFeedback) {
        self.i32(p.robot_id);
        self.i32(p.valid_fields);
        self.f32(p.time_s);
        self.f32s(&p.positions);
        self.f32s(&p.velocities);
        self.f32s(&p.accelerations);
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
    /// A JOINT_FEEDBACK body (§2.3), alone or as a JOINT_FEEDBACK_EX block (§2.7).
    fn feedback(&mut self) -> JointFeedback {
        JointFeedback {
            robot_id: self.i32(),
            valid_fields: self.i32(),
            time_s: self.f32(),
            positions: self.f32s(),
            velocities: self.f32s(),
            accelerations: self.f32s(),
        }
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
