//! The motion port (§1.1, §1.2, §1.4): a frame's expected size and dispatch, the reply as it
//! goes out (comm_type 3, [`ReplyMode`]), deferred replies, MOTOMAN_SELECT_TOOL, and the motion
//! connection's life.

use super::wire::{decode_lenient, field_i32};
use super::{Firmware, ReplyMode};
use crate::motoros::wire::simple_message::{
    invalid, msg_type, Body, CommType, Message, MotionCtrl, MotionReply, ReplyCode, ResultCode, HEADER_LEN,
    MAX_FRAME_LEN, MAX_TOOL_NO, PREFIX_LEN,
};

/// What the motion port does with one received message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MotionOutcome {
    /// Send this frame back.
    Reply(Message),
    /// Send nothing: the message had comm_type 3 (SERVICE_REPLY; §1.4). It was processed.
    NoReply,
    /// Close the motion connection without a reply: DISCONNECT succeeded (§3.1), or a type
    /// MotoROS knows the size of but cannot process (13, 15, 2002, 2017; §1.1). The firmware has
    /// already done what closing the last motion connection does ([`Firmware::motion_connection_closed`]);
    /// MotoROS closes the socket after [`MOTION_SLOT_HOLD_S`] (MotionServer.c ~415-418).
    Close,
    /// The command takes time (START_TRAJ_MODE, §3.1): the motion port's one handler is busy
    /// until `ready_at_s` (firmware time); then [`Firmware::motion_deferred`] gives the outcome.
    Deferred { ready_at_s: f64 },
}

/// What the motion port does, before the comm_type 3 rule.
pub(super) enum Handled {
    Reply(Message),
    /// An unknown MOTION_CTRL command: the reply buffer goes out again (§3.1).
    Stale(MotionCtrl),
    Close,
    /// START_TRAJ_MODE (or a sequence 0's wake-up) under way: the reply is due at this time.
    Deferred(f64),
}

/// How long MotoROS keeps its one motion slot after a connection's task leaves its receive loop
/// (s): `Ros_Sleep(50)` before `Ros_MotionServer_StopConnection` frees it (MotionServer.c ~415-418,
/// `Ros_MotionServer_WaitForSimpleMsg`). Every end of the loop goes through it: recv <= 0, a failed
/// send, DISCONNECT, a type MotoROS closes on; the socket itself is closed at its end.
pub const MOTION_SLOT_HOLD_S: f64 = 0.050;

impl Firmware {
    /// A motion client asks to connect at `now_s`, as `Ros_MotionServer_StartNewConnection`
    /// takes it (MotionServer.c ~92-117, §1.1). The one slot (`MAX_MOTION_CONNECTIONS` 1) is
    /// taken while a connection stands and for [`MOTION_SLOT_HOLD_S`] after one ended
    /// ([`Firmware::motion_slot_taken`]). Taken, with data in the queue
    /// (`Ros_MotionServer_HasDataInQueue`): the new connection is closed at once and nothing
    /// changes (None; ~103-110, "not accepting last attempt"). Otherwise the old connection, if
    /// any, is stopped and the new one opened (~111-116): Some(its number), as
    /// [`Firmware::motion_connection_opened`].
    pub fn motion_connection_offered(&mut self, now_s: f64) -> Option<u64> {
        self.advance(now_s);
        if self.motion_slot_taken() && self.queue_has_data() {
            return None;
        }
        Some(self.motion_connection_opened(now_s))
    }

    /// Whether MotoROS' motion slot is taken: a connection stands, or one ended less than
    /// [`MOTION_SLOT_HOLD_S`] ago (firmware time).
    pub fn motion_slot_taken(&self) -> bool {
        self.motion_connected || self.t_s < self.slot_held_until_s
    }

    /// A motion client connected (§1.1, `Ros_MotionServer_StartNewConnection`): the increment
    /// tasks start, so whatever the queue still holds plays from now on. A connection that
    /// still exists is closed first (a client taking over the slot). Returns the connection's
    /// number, for [`Firmware::motion_connection_ended`].
    pub fn motion_connection_opened(&mut self, now_s: f64) -> u64 {
        self.advance(now_s);
        if self.motion_connected {
            self.connection_closed();
        }
        // An ended connection inside its hold: StartNewConnection stops it now (~111-116).
        self.stop_connection();
        self.connection_id += 1;
        self.motion_connected = true;
        self.plant.set_feeding(true);
        self.connection_id
    }

    /// The motion connection went away (the client closed it, it broke, or the server dropped
    /// it): `Ros_MotionServer_StopConnection` (§1.1). The increment tasks are deleted, so no
    /// increment reaches the arm until the next connection; the undecomposed rest of a pending
    /// point is lost (`hasDataToProcess = FALSE`); the increment queue, trajectory mode,
    /// INIT_ROS and `motion_possible` stay. The reply buffer goes with the connection's task.
    ///
    /// This happens at the end of the [`MOTION_SLOT_HOLD_S`] hold, when MotoROS'
    /// `Ros_MotionServer_StopConnection` runs (MotionServer.c ~415-418, ~197-245): until then the
    /// slot is taken ([`Firmware::motion_slot_taken`]) and the connection's increment tasks live on,
    /// feeding the arm about 12 more 4 ms entries of the queue and decomposing a pending point
    /// into it; no message is read any more. A new connection offered meanwhile stops it at once
    /// ([`Firmware::motion_connection_opened`]). [`Firmware::rest_q`] counts those increments.
    pub fn motion_connection_closed(&mut self, now_s: f64) {
        self.advance(now_s);
        if self.motion_connected {
            self.connection_ended();
        }
    }

    /// [`Firmware::motion_connection_closed`] if connection `id` is still the current one
    /// (a link that was already taken over changes nothing).
    pub fn motion_connection_ended(&mut self, now_s: f64, id: u64) {
        if id == self.connection_id {
            self.motion_connection_closed(now_s);
        }
    }

    /// The connection's task left its receive loop: no more messages (the reply buffer and a
    /// wanted reply go), the slot held and StopConnection due at the end of the hold
    /// ([`MOTION_SLOT_HOLD_S`]); the increment tasks feed on until then.
    fn connection_ended(&mut self) {
        self.motion_connected = false;
        self.forget_replies();
        self.slot_held_until_s = self.t_s + MOTION_SLOT_HOLD_S;
        self.stop_connection_at_s = Some(self.slot_held_until_s);
    }

    /// An ended connection's `Ros_MotionServer_StopConnection`, if it is due: its tasks deleted.
    pub(super) fn stop_connection(&mut self) {
        if self.stop_connection_at_s.take().is_some() && !self.motion_connected {
            self.connection_closed();
        }
    }

    fn forget_replies(&mut self) {
        self.last_reply = None;
        if let Some(s) = &mut self.starting {
            s.reply_wanted = false;
        }
        self.deferred = None;
    }

    fn connection_closed(&mut self) {
        if self.pending {
            // The AddToIncQueue task dies mid-decomposition: the queue keeps what it has.
            // Its first `Q_SIZE` entries, or none of it when it was not picked up yet.
            let keep_s = self.plant.entries_keep_s(self.config.queue_increments);
            let dropped_s = self.plant.truncate_motion(keep_s);
            self.pending = false;
            if let Some(p) = &mut self.last_point {
                // jointMotionData is where decomposition stopped.
                let (q, qd) = self.plant.tail();
                p.time_ms -= (dropped_s * 1000.0).round() as i32;
                p.q = q;
                p.qd = qd;
            }
        }
        self.plant.set_feeding(false);
        self.motion_connected = false;
        self.forget_replies();
    }

    /// One received frame's raw bytes on the motion port, handled as MotoROS does (§1.2, §1.4):
    /// - the `length` field is ignored; the size expected comes from `msg_type` (§1.2 table);
    /// - fewer than 16 bytes, or fewer than the type needs: INVALID 3001; an unknown type:
    ///   INVALID 3003; both with groupNo -1, sequence -1, command = the received msg_type
    ///   (§2.5; missing header bytes read as 0);
    /// - more bytes than the type needs: the surplus is ignored here (the server takes it as the
    ///   start of the next message, as MotoROS does: [`motion_message_len`]);
    /// - 13, 15, 2002, 2017: [`MotionOutcome::Close`];
    /// - the header's comm_type and reply_code are not checked, except that comm_type 3 gets no
    ///   reply ([`MotionOutcome::NoReply`]); the message is still processed;
    /// - PING: PING reply (comm 3, reply 1); 2001, 14, 2018, 2016 (one group): a 2002 reply;
    ///   2003 / 2005 / 2007 / 2009: the I/O reply (§2.10; the M registers, 2012 / 2013, are
    ///   I/O-port only: 3003 here).
    ///
    /// Not implemented (answered INVALID 3003): 2020 (GET_DH_PARAMETERS), whose reply the codec
    /// cannot carry.
    /// Deviations: a non-finite position in a point with sequence > 0 is INVALID 3012 (MotoROS
    /// has no position check and would feed garbage increments); a 2016 with 0 groups gets
    /// INVALID 3004 with groupNo -1 (MotoROS builds no reply and resends its stale buffer); an
    /// unknown MOTION_CTRL command with no earlier reply on this connection gets INVALID 3006
    /// (MotoROS would send its uninitialised buffer).
    ///
    /// A frame is only ever received on a connection: with none open, this opens one
    /// ([`Firmware::motion_connection_opened`]). While a START_TRAJ_MODE is in progress the
    /// connection's handler is busy and reads nothing: a caller must wait for
    /// [`Firmware::motion_deferred`]; a frame given meanwhile on the same connection is not
    /// processed and gets [`MotionOutcome::Deferred`] again. (If that connection closes, the
    /// started INIT_ROS still reaches its WAIT at the planned time, no reply is sent, and a new
    /// connection is served at once.) Every reply goes out as the [`ReplyMode`] says.
    pub fn motion_frame(&mut self, now_s: f64, frame: &[u8]) -> MotionOutcome {
        self.advance(now_s);
        if !self.motion_connected {
            self.motion_connection_opened(now_s);
        }
        if let Some(s) = self.starting.filter(|s| s.connection == self.connection_id) {
            return MotionOutcome::Deferred { ready_at_s: s.ready_at_s };
        }
        let comm_type = field_i32(frame, 8);
        let reply = match self.motion_message(frame) {
            Handled::Reply(m) => {
                self.last_reply = Some(m);
                m
            }
            Handled::Stale(request) => *self.last_reply.get_or_insert(Message::reply(
                Body::MotionReply(MotionReply::new(
                    request.robot_id,
                    request.sequence,
                    request.command.0,
                    ResultCode::INVALID,
                    invalid::COMMAND,
                )),
                ReplyCode::Success,
            )),
            Handled::Close => {
                self.connection_ended();
                return MotionOutcome::Close;
            }
            Handled::Deferred(ready_at_s) => {
                if let Some(s) = &mut self.starting {
                    s.comm_type = comm_type;
                }
                return MotionOutcome::Deferred { ready_at_s };
            }
        };
        self.outgoing(reply, comm_type)
    }

    /// The outcome of a deferred command ([`MotionOutcome::Deferred`]) at `now_s`: None while
    /// it is still in progress; then its reply (as the [`ReplyMode`] says), or NoReply when the
    /// connection that asked is gone or nothing was deferred.
    pub fn motion_deferred(&mut self, now_s: f64) -> Option<MotionOutcome> {
        self.advance(now_s);
        if self.starting.is_some() {
            return None;
        }
        Some(self.deferred.take().unwrap_or(MotionOutcome::NoReply))
    }

    /// A reply as it goes out: none for a comm_type 3 request (§1.4), then the reply mode.
    pub(super) fn outgoing(&self, reply: Message, comm_type: i32) -> MotionOutcome {
        if comm_type == CommType::ServiceReply as i32 {
            return MotionOutcome::NoReply;
        }
        match self.reply_mode {
            ReplyMode::Normal => MotionOutcome::Reply(reply),
            ReplyMode::BadHeader => MotionOutcome::Reply(Message {
                comm_type: CommType::ServiceReply,
                reply_code: ReplyCode::Unused,
                body: reply.body,
            }),
            ReplyMode::Withheld => MotionOutcome::NoReply,
        }
    }

    /// [`Firmware::motion_frame`] for a decoded message (encoded first, so both paths agree).
    pub fn motion_request(&mut self, now_s: f64, request: &Message) -> MotionOutcome {
        let mut buf = [0u8; MAX_FRAME_LEN];
        match request.encode_into(&mut buf) {
            Ok(n) => self.motion_frame(now_s, &buf[..n]),
            Err(_) => self.motion_frame(now_s, &[]),
        }
    }

    fn motion_message(&mut self, frame: &[u8]) -> Handled {
        let ty = field_i32(frame, 4);
        if frame.len() < PREFIX_LEN + HEADER_LEN {
            return Handled::Reply(invalid_reply(ty, invalid::MSGSIZE));
        }
        let Some(expected) = motion_expected_len(ty, frame) else {
            return Handled::Reply(invalid_reply(ty, invalid::MSGTYPE));
        };
        if frame.len() < expected {
            return Handled::Reply(invalid_reply(ty, invalid::MSGSIZE));
        }
        let frame = &frame[..expected];
        match ty {
            msg_type::ROBOT_STATUS
            | msg_type::JOINT_FEEDBACK
            | msg_type::MOTION_REPLY
            | msg_type::JOINT_FEEDBACK_EX => Handled::Close,
            msg_type::SELECT_TOOL => Handled::Reply(motion_reply(self.select_tool(frame))),
            msg_type::JOINT_TRAJ_PT_FULL_EX => {
                let reply = motion_reply(self.traj_point_ex(frame));
                self.point_handled(reply)
            }
            msg_type::GET_DH_PARAMETERS => Handled::Reply(invalid_reply(ty, invalid::MSGTYPE)),
            _ => match decode_lenient(frame) {
                Some(Body::Ping) => Handled::Reply(Message::reply(Body::Ping, ReplyCode::Success)),
                Some(Body::MotionCtrl(c)) => self.motion_ctrl(&c),
                Some(Body::JointTrajPtFull(p)) => {
                    let r = self.traj_point(&p);
                    let reply =
                        motion_reply(MotionReply::new(p.robot_id, p.sequence, msg_type::JOINT_TRAJ_PT_FULL, r.0, r.1));
                    self.point_handled(reply)
                }
                // 2003-2010 are served on the motion port too (MotionServer.c calls the I/O server's handlers).
                Some(
                    body @ (Body::ReadSingleIo(_)
                    | Body::WriteSingleIo(_)
                    | Body::ReadGroupIo(_)
                    | Body::WriteGroupIo(_)),
                ) => Handled::Reply(self.io_body(&body)),
                _ => Handled::Reply(invalid_reply(ty, invalid::MSGTYPE)),
            },
        }
    }

    /// A point's reply, sent now or, for a sequence 0 that wakes the servos from energy saving
    /// ([`super::eco`]), when the wake-up ends.
    fn point_handled(&mut self, reply: Message) -> Handled {
        match self.wake_before_reply(reply) {
            Some(ready_at_s) => Handled::Deferred(ready_at_s),
            None => Handled::Reply(reply),
        }
    }

    /// MOTOMAN_SELECT_TOOL (2018, §2.8; `Ros_MotionServer_SetSelectedTool`): INVALID 3004 for a
    /// group outside 0..`control_groups`, then INVALID 3017 for a tool outside 0..=63; else
    /// SUCCESS and the group's tool is kept ([`Firmware::selected_tool`]). The reply echoes
    /// group and sequence, command 2018.
    fn select_tool(&mut self, frame: &[u8]) -> MotionReply {
        let body = &frame[PREFIX_LEN + HEADER_LEN..];
        let (group, tool, sequence) = (field_i32(body, 0), field_i32(body, 4), field_i32(body, 8));
        let slot = usize::try_from(group).ok().filter(|g| *g < self.tools.len());
        let (r, s) = match slot {
            None => (ResultCode::INVALID, invalid::GROUPNO),
            Some(_) if !(0..=MAX_TOOL_NO).contains(&tool) => (ResultCode::INVALID, invalid::DATA_TOOLNO),
            Some(g) => {
                self.tools[g] = tool;
                (ResultCode::SUCCESS, 0)
            }
        };
        MotionReply::new(group, sequence, msg_type::SELECT_TOOL, r, s)
    }
}

/// MotoROS' receive buffer (bytes): `sizeof(SimpleMsg)`, the prefix, the header and the largest
/// body, a JOINT_TRAJ_PT_FULL_EX of `MOT_MAX_GR` 4 groups (8 + 4 x 132 bytes; SimpleMessage.h).
/// One `mpRecv` takes at most this much, less the bytes kept from the last one
/// (`Ros_MotionServer_WaitForSimpleMsg`, MotionServer.c ~333-334; IoServer.c ~244-245).
pub const RECV_BUFFER_LEN: usize = PREFIX_LEN + HEADER_LEN + 8 + 4 * 132;

/// The size of the message at the start of `bytes`, as the motion port judges it
/// (`Ros_MotionServer_GetExpectedByteSizeForMessageType`, MotionServer.c ~250-311): from
/// `msg_type` alone (the length field is ignored); None with fewer than the 16 bytes of prefix
/// and header, or for a type the port does not know (§1.2 table).
pub fn motion_message_len(bytes: &[u8]) -> Option<usize> {
    if bytes.len() < PREFIX_LEN + HEADER_LEN {
        return None;
    }
    motion_expected_len(field_i32(bytes, 4), bytes)
}

/// Bytes MotoROS expects for a type on the motion port (§1.2 table); None: unknown type.
fn motion_expected_len(ty: i32, frame: &[u8]) -> Option<usize> {
    let base = PREFIX_LEN + HEADER_LEN;
    Some(match ty {
        msg_type::PING | msg_type::GET_DH_PARAMETERS => base,
        msg_type::ROBOT_STATUS => 44,
        msg_type::JOINT_TRAJ_PT_FULL => 152,
        msg_type::JOINT_FEEDBACK => 148,
        msg_type::MOTION_CTRL => 68,
        msg_type::MOTION_REPLY => 76,
        msg_type::JOINT_TRAJ_PT_FULL_EX => {
            let full = RECV_BUFFER_LEN;
            if frame.len() >= base + 4 {
                let n = field_i32(frame, base);
                // The full 4-block body is always accepted; otherwise 8 + 132 * N.
                if frame.len() >= full {
                    full
                } else {
                    base + 8 + 132 * usize::try_from(n).unwrap_or(0).min(4)
                }
            } else {
                full
            }
        }
        msg_type::JOINT_FEEDBACK_EX => 548,
        msg_type::READ_SINGLE_IO | msg_type::READ_GROUP_IO => 20,
        msg_type::WRITE_SINGLE_IO | msg_type::WRITE_GROUP_IO => 24,
        msg_type::SELECT_TOOL => 28,
        _ => return None,
    })
}

pub(super) fn motion_reply(r: MotionReply) -> Message {
    Message::reply(Body::MotionReply(r), ReplyCode::Success)
}

/// The 2002 reply to an unknown or short message: groupNo -1, sequence -1, command = type (§2.5).
fn invalid_reply(received_type: i32, subcode: i32) -> Message {
    motion_reply(MotionReply::new(-1, -1, received_type, ResultCode::INVALID, subcode))
}
