//! The simple_message codec (`motomini_dik::motoros::wire::simple_message`) against the bytes of the
//! fact sheet `/work/shared/motoros-simple-message.md`.
//!
//! Every expected frame below is written by hand from the fact sheet's hex words (§4.9, §2.10,
//! §2.11): little-endian, one 4-byte word per field. None is produced by the codec itself.

use std::io::{Cursor, ErrorKind, Read};

use motomini_dik::motoros::wire::simple_message::*;
use proptest::prelude::*;

// ---------------------------------------------------------------------------------------------
// Helpers (test-side only: hex words as in the fact sheet)

/// Bytes of a string of hex words such as `"40000000 d1070000"`; `|` separators are ignored.
fn hex(words: &str) -> Vec<u8> {
    let digits: String = words.chars().filter(|c| c.is_ascii_hexdigit()).collect();
    assert_eq!(digits.len() % 2, 0, "odd number of hex digits in {words:?}");
    (0..digits.len()).step_by(2).map(|i| u8::from_str_radix(&digits[i..i + 2], 16).unwrap()).collect()
}

/// `words` followed by `zeros` zero bytes.
fn hex_then_zeros(words: &str, zeros: usize) -> Vec<u8> {
    let mut v = hex(words);
    v.extend(vec![0u8; zeros]);
    v
}

/// Decodes `frame`, checks that encoding the result gives `frame` back (both `encode` and
/// `encode_into` a larger buffer) and that `frame_len` is its length; returns the message.
fn decode_and_reencode(frame: &[u8]) -> Message {
    let m = Message::decode(frame).unwrap_or_else(|e| panic!("decode failed: {e}"));
    assert_eq!(m.frame_len(), frame.len(), "frame_len");
    assert_eq!(m.encode(), frame, "encode(decode(frame)) != frame");
    let mut buf = [0xAAu8; MAX_FRAME_LEN];
    let n = m.encode_into(&mut buf).unwrap();
    assert_eq!(&buf[..n], frame, "encode_into");
    assert!(buf[n..].iter().all(|&b| b == 0xAA), "encode_into wrote past the frame");
    assert_eq!(peek_msg_type(frame), Some(m.msg_type()));
    m
}

/// Every prefix of `frame` shorter than it is an error, and `frame` plus one byte too.
fn assert_only_whole_frame_decodes(frame: &[u8]) {
    for n in 0..frame.len() {
        match Message::decode(&frame[..n]) {
            Err(CodecError::Truncated { got, .. }) => assert_eq!(got, n),
            other => panic!("prefix of {n} of {} bytes: {other:?}", frame.len()),
        }
    }
    let mut longer = frame.to_vec();
    longer.push(0);
    assert_eq!(Message::decode(&longer), Err(CodecError::TrailingBytes { length: frame.len(), got: frame.len() + 1 }));
}

/// The frame of §4.9 "CHECK_MOTION_READY request" (68 bytes).
fn check_motion_ready_frame() -> Vec<u8> {
    hex_then_zeros("40000000 d1070000 02000000 00000000 | 00000000 00000000 a50d0300", 40)
}

/// The frame of §4.9 "Reply: TRUE" (76 bytes).
fn reply_true_frame() -> Vec<u8> {
    hex_then_zeros("48000000 d2070000 03000000 01000000 | 00000000 00000000 a50d0300 00000000 00000000", 40)
}

/// The frame of §4.9 "Reply to START_TRAJ_MODE: NOT_READY / NOT_REMOTE (5 / 5005)".
fn reply_not_remote_frame() -> Vec<u8> {
    hex_then_zeros("48000000 d2070000 03000000 01000000 | 00000000 00000000 b90d0300 05000000 8d130000", 40)
}

/// The frame of §4.9 "JOINT_TRAJ_PT_FULL": 36 bytes given, the other 116 (pos[1..], vel, acc) zero.
fn joint_traj_pt_full_frame() -> Vec<u8> {
    hex_then_zeros("94000000 0e000000 02000000 00000000 | 00000000 01000000 0f000000 0000003f cdcccc3d", 152 - 36)
}

/// The frame of §4.9 "ROBOT_STATUS: servos on, AUTO, motion possible" (44 bytes).
fn robot_status_frame() -> Vec<u8> {
    hex("28000000 0d000000 01000000 00000000 | 01000000 00000000 00000000 00000000 00000000 02000000 01000000")
}

/// §4.9 "JOINT_FEEDBACK header and first fields", then 30 float32: pos[0] = 0.1 (cdcccc3d),
/// pos[1] = -1.5 (0000c0bf), vel[0] = 0.25 (0000803e), all else 0 (148 bytes).
fn joint_feedback_frame() -> Vec<u8> {
    let mut v = hex("90000000 0f000000 01000000 00000000 | 00000000 06000000 00000000");
    v.extend(hex("cdcccc3d 0000c0bf"));
    v.extend([0u8; 8 * 4]); // pos[2..10]
    v.extend(hex("0000803e"));
    v.extend([0u8; 9 * 4]); // vel[1..10]
    v.extend([0u8; 10 * 4]); // acc
    v
}

/// All example frames, for the tests that apply to every frame.
fn all_frames() -> Vec<Vec<u8>> {
    vec![
        check_motion_ready_frame(),
        reply_true_frame(),
        reply_not_remote_frame(),
        joint_traj_pt_full_frame(),
        robot_status_frame(),
        joint_feedback_frame(),
        hex("0c000000 01000000 02000000 00000000"),
        hex("0c000000 01000000 03000000 01000000"),
        hex("10000000 d3070000 02000000 00000000 | 1a270000"),
        hex("14000000 d4070000 03000000 01000000 | 01000000 00000000"),
        hex("14000000 d5070000 02000000 00000000 | 1a270000 01000000"),
        hex("10000000 d6070000 03000000 01000000 | 00000000"),
        hex("10000000 d7070000 02000000 00000000 | e9030000"),
        hex("14000000 d8070000 03000000 01000000 | a5000000 00000000"),
        hex("14000000 d9070000 02000000 00000000 | e9030000 a5000000"),
        hex("10000000 da070000 03000000 02000000 | ea030000"),
        hex("10000000 dc070000 02000000 00000000 | 05000000"),
        hex("14000000 dc070000 03000000 01000000 | ffff0000 00000000"),
        hex("14000000 dd070000 02000000 00000000 | 05000000 ffff0000"),
        hex("10000000 dd070000 03000000 02000000 | eb030000"),
        hex("18000000 e2070000 02000000 00000000 | 00000000 03000000 00000000"),
    ]
}

/// Group I/O, M registers (whose replies reuse the request's id with another body size) and
/// MOTOMAN_SELECT_TOOL, as they go on the wire (§2.1, §2.8, §2.10).
#[test]
fn group_io_m_register_and_select_tool_frames() {
    let m = decode_and_reencode(&hex("10000000 d7070000 02000000 00000000 | e9030000"));
    assert_eq!(m, Message::request(Body::ReadGroupIo(ReadGroupIo { address: 1001 })));
    let m = decode_and_reencode(&hex("14000000 d9070000 02000000 00000000 | e9030000 a5000000"));
    assert_eq!(m.body, Body::WriteGroupIo(WriteGroupIo { address: 1001, value: 0xA5 }));
    let m = decode_and_reencode(&hex("14000000 d8070000 03000000 01000000 | a5000000 00000000"));
    assert_eq!(m.body, Body::ReadGroupIoReply(ReadGroupIoReply { value: 0xA5, result_code: 0 }));
    let m = decode_and_reencode(&hex("10000000 dc070000 02000000 00000000 | 05000000"));
    assert_eq!(m.body, Body::ReadMRegister(ReadMRegister { address: 5 }));
    let m = decode_and_reencode(&hex("14000000 dc070000 03000000 01000000 | ffff0000 00000000"));
    assert_eq!(m.body, Body::ReadMRegisterReply(ReadMRegisterReply { value: 0xFFFF, result_code: 0 }));
    assert_eq!(m.msg_type(), 2012, "the reply has the request's id");
    let m = decode_and_reencode(&hex("14000000 dd070000 02000000 00000000 | 05000000 ffff0000"));
    assert_eq!(m.body, Body::WriteMRegister(WriteMRegister { address: 5, value: 0xFFFF }));
    let m = decode_and_reencode(&hex("10000000 dd070000 03000000 02000000 | eb030000"));
    assert_eq!(
        m,
        Message::reply(Body::WriteMRegisterReply(WriteMRegisterReply { result_code: 1003 }), ReplyCode::Failure)
    );
    let m = decode_and_reencode(&hex("18000000 e2070000 02000000 00000000 | 00000000 03000000 00000000"));
    assert_eq!(m.body, Body::SelectTool(SelectTool { group_number: 0, tool_number: 3, sequence: 0 }));
    // Any other size is an error, named with the request's size.
    let bad = hex("18000000 dc070000 03000000 01000000 | 00000000 00000000 00000000");
    assert_eq!(Message::decode(&bad), Err(CodecError::BodySize { msg_type: 2012, expected: 4, got: 12 }));
}

// ---------------------------------------------------------------------------------------------
// §4.9 example frames

#[test]
fn check_motion_ready_request_frame() {
    let frame = check_motion_ready_frame();
    assert_eq!(frame.len(), 68);
    let m = decode_and_reencode(&frame);
    assert_eq!(m.comm_type, CommType::ServiceRequest);
    assert_eq!(m.reply_code, ReplyCode::Unused);
    assert_eq!(m.msg_type(), msg_type::MOTION_CTRL);
    let Body::MotionCtrl(c) = m.body else { panic!("not a MOTION_CTRL: {m:?}") };
    assert_eq!((c.robot_id, c.sequence), (0, 0));
    assert_eq!(c.command, Command::CHECK_MOTION_READY);
    assert_eq!(c.command.0, 200101);
    assert_eq!(c.data, [0.0; WIRE_JOINTS]);
    // What motoman_driver sends, built through the public constructors.
    assert_eq!(Message::request(Body::MotionCtrl(MotionCtrl::new(Command::CHECK_MOTION_READY))).encode(), frame);
}

#[test]
fn motion_reply_true_frame() {
    let frame = reply_true_frame();
    assert_eq!(frame.len(), 76);
    let m = decode_and_reencode(&frame);
    assert_eq!((m.comm_type, m.reply_code), (CommType::ServiceReply, ReplyCode::Success));
    let Body::MotionReply(r) = m.body else { panic!("not a MOTION_REPLY: {m:?}") };
    assert_eq!((r.robot_id, r.sequence, r.command), (0, 0, 200101));
    assert_eq!(r.result, ResultCode::SUCCESS);
    assert_eq!(r.subcode, 0);
    assert_eq!(r.data, [0.0; WIRE_JOINTS]);
    assert_eq!(r.describe(), "SUCCESS (0)");
    let built = MotionReply::new(0, 0, Command::CHECK_MOTION_READY.0, ResultCode::SUCCESS, 0);
    assert_eq!(Message::reply(Body::MotionReply(built), ReplyCode::Success).encode(), frame);
}

#[test]
fn motion_reply_not_ready_not_remote_frame() {
    let frame = reply_not_remote_frame();
    assert_eq!(frame.len(), 76);
    let m = decode_and_reencode(&frame);
    assert_eq!((m.comm_type, m.reply_code), (CommType::ServiceReply, ReplyCode::Success));
    let Body::MotionReply(r) = m.body else { panic!("not a MOTION_REPLY: {m:?}") };
    assert_eq!(r.command, Command::START_TRAJ_MODE.0);
    assert_eq!(r.command, 200121);
    assert_eq!(r.result, ResultCode::NOT_READY);
    assert_eq!(r.subcode, 5005);
    assert_eq!(subcode_name(r.result, r.subcode), Some("NOT_REMOTE"));
    assert!(r.describe().starts_with("NOT_READY (5) / 5005 NOT_REMOTE"), "{}", r.describe());
}

#[test]
fn joint_traj_pt_full_frame_152_bytes() {
    let frame = joint_traj_pt_full_frame();
    assert_eq!(frame.len(), 152);
    let m = decode_and_reencode(&frame);
    assert_eq!((m.comm_type, m.reply_code), (CommType::ServiceRequest, ReplyCode::Unused));
    let Body::JointTrajPtFull(p) = m.body else { panic!("not a JOINT_TRAJ_PT_FULL: {m:?}") };
    assert_eq!((p.robot_id, p.sequence), (0, 1));
    assert_eq!(p.valid_fields, 15);
    assert_eq!(
        p.valid_fields,
        valid_fields::TIME | valid_fields::POSITION | valid_fields::VELOCITY | valid_fields::ACCELERATION
    );
    assert_eq!(p.time_s, 0.5);
    assert_eq!(p.positions[0], 0.1f32);
    assert_eq!(p.positions[0].to_bits(), 0x3dcc_cccd);
    assert!(p.positions[1..].iter().all(|&x| x == 0.0));
    assert_eq!(p.velocities, [0.0; WIRE_JOINTS]);
    assert_eq!(p.accelerations, [0.0; WIRE_JOINTS]);
    let mut positions = [0.0f32; WIRE_JOINTS];
    positions[0] = 0.1;
    let built = JointTrajPtFull {
        robot_id: 0,
        sequence: 1,
        valid_fields: 15,
        time_s: 0.5,
        positions,
        velocities: [0.0; WIRE_JOINTS],
        accelerations: [0.0; WIRE_JOINTS],
    };
    assert_eq!(Message::request(Body::JointTrajPtFull(built)).encode(), frame);
}

#[test]
fn robot_status_frame_servos_on_auto_motion_possible() {
    let frame = robot_status_frame();
    assert_eq!(frame.len(), 44);
    let m = decode_and_reencode(&frame);
    assert_eq!((m.comm_type, m.reply_code), (CommType::Topic, ReplyCode::Unused));
    let Body::RobotStatus(s) = m.body else { panic!("not a ROBOT_STATUS: {m:?}") };
    assert_eq!(
        s,
        RobotStatus {
            drives_powered: tri_state::TRUE,
            e_stopped: tri_state::FALSE,
            error_code: 0,
            in_error: tri_state::FALSE,
            in_motion: tri_state::FALSE,
            mode: robot_mode::AUTO,
            motion_possible: tri_state::TRUE,
        }
    );
    assert_eq!(Message::topic(Body::RobotStatus(s)).encode(), frame);
}

#[test]
fn joint_feedback_frame_header_and_fields() {
    let frame = joint_feedback_frame();
    assert_eq!(frame.len(), 148);
    assert_eq!(&frame[..28], &hex("90000000 0f000000 01000000 00000000 00000000 06000000 00000000")[..]);
    let m = decode_and_reencode(&frame);
    assert_eq!((m.comm_type, m.reply_code), (CommType::Topic, ReplyCode::Unused));
    let Body::JointFeedback(f) = m.body else { panic!("not a JOINT_FEEDBACK: {m:?}") };
    assert_eq!(f.robot_id, 0);
    assert_eq!(f.valid_fields, valid_fields::POSITION | valid_fields::VELOCITY);
    assert_eq!(f.time_s, 0.0);
    assert_eq!(f.positions[0], 0.1);
    assert_eq!(f.positions[1], -1.5);
    assert!(f.positions[2..].iter().all(|&x| x == 0.0));
    assert_eq!(f.velocities[0], 0.25);
    assert!(f.velocities[1..].iter().all(|&x| x == 0.0));
    assert_eq!(f.accelerations, [0.0; WIRE_JOINTS]);
}

#[test]
fn joint_feedback_ex_frame_header_and_blocks() {
    // §2.7: groups_number 2, block 0 = the §4.9 JOINT_FEEDBACK body, block 1 = group 1 with
    // pos[0] = 0.5 (0000003f), blocks 2 and 3 all zero: 4 + 4 * 132 body bytes, 548 in all.
    let mut frame = hex("20020000 e1070000 01000000 00000000 | 02000000");
    frame.extend(&joint_feedback_frame()[16..]);
    frame.extend(hex("01000000 02000000 00000000 0000003f"));
    frame.extend([0u8; 132 - 16 + 2 * 132]);
    assert_eq!(frame.len(), 548);
    let m = decode_and_reencode(&frame);
    assert_eq!((m.comm_type, m.reply_code), (CommType::Topic, ReplyCode::Unused));
    let Body::JointFeedbackEx(x) = m.body else { panic!("not a JOINT_FEEDBACK_EX: {m:?}") };
    assert_eq!(x.groups_number, 2);
    assert_eq!((x.groups[0].robot_id, x.groups[0].positions[1], x.groups[0].velocities[0]), (0, -1.5, 0.25));
    assert_eq!((x.groups[1].robot_id, x.groups[1].valid_fields, x.groups[1].positions[0]), (1, 2, 0.5));
    assert_eq!(x.groups[2..], [JointFeedback::ZERO; 2]);
    // One byte short of the 4 blocks (the driver requires all 4, §2.7): a size error.
    let mut short = frame[..547].to_vec();
    short[..4].copy_from_slice(&(543i32).to_le_bytes());
    assert_eq!(Message::decode(&short), Err(CodecError::BodySize { msg_type: 2017, expected: 532, got: 531 }));
}

// ---------------------------------------------------------------------------------------------
// §2.10 I/O messages and §2.11 PING

#[test]
fn ping_request_and_reply_frames() {
    let request = [0x0c, 0, 0, 0, 0x01, 0, 0, 0, 0x02, 0, 0, 0, 0x00, 0, 0, 0];
    let m = decode_and_reencode(&request);
    assert_eq!(m, Message::request(Body::Ping));
    let reply = [0x0c, 0, 0, 0, 0x01, 0, 0, 0, 0x03, 0, 0, 0, 0x01, 0, 0, 0];
    let m = decode_and_reencode(&reply);
    assert_eq!(m, Message::reply(Body::Ping, ReplyCode::Success));
    assert_eq!(m.frame_len(), 16);
}

#[test]
fn read_single_io_request_and_reply_frames() {
    // READ_SINGLE_IO of general output 10010 (0x271a).
    let frame = hex("10000000 d3070000 02000000 00000000 | 1a270000");
    assert_eq!(frame.len(), 20);
    let m = decode_and_reencode(&frame);
    assert_eq!(m, Message::request(Body::ReadSingleIo(ReadSingleIo { address: 10010 })));

    // Reply: value 1, result_code 0, reply_code SUCCESS.
    let frame = hex("14000000 d4070000 03000000 01000000 | 01000000 00000000");
    assert_eq!(frame.len(), 24);
    let m = decode_and_reencode(&frame);
    assert_eq!(
        m,
        Message::reply(
            Body::ReadSingleIoReply(ReadSingleIoReply { value: 1, result_code: io_result::OK }),
            ReplyCode::Success
        )
    );

    // Reply to an address that cannot be read: value 0, result_code 1001 (0x3e9), reply_code FAILURE.
    let frame = hex("14000000 d4070000 03000000 02000000 | 00000000 e9030000");
    let m = decode_and_reencode(&frame);
    assert_eq!(m.reply_code, ReplyCode::Failure);
    let Body::ReadSingleIoReply(r) = m.body else { panic!("{m:?}") };
    assert_eq!(r.result_code, io_result::READ_ADDRESS);
    assert_eq!(io_result::describe(r.result_code), "address cannot be read");
}

#[test]
fn write_single_io_request_and_reply_frames() {
    // WRITE_SINGLE_IO: general output 10010 := 1.
    let frame = hex("14000000 d5070000 02000000 00000000 | 1a270000 01000000");
    assert_eq!(frame.len(), 24);
    let m = decode_and_reencode(&frame);
    assert_eq!(m, Message::request(Body::WriteSingleIo(WriteSingleIo { address: 10010, value: 1 })));

    // Reply OK.
    let frame = hex("10000000 d6070000 03000000 01000000 | 00000000");
    assert_eq!(frame.len(), 20);
    let m = decode_and_reencode(&frame);
    assert_eq!(m, Message::reply(Body::WriteSingleIoReply(WriteSingleIoReply { result_code: 0 }), ReplyCode::Success));

    // Reply to a read-only address: 1002 (0x3ea), FAILURE.
    let frame = hex("10000000 d6070000 03000000 02000000 | ea030000");
    let m = decode_and_reencode(&frame);
    assert_eq!(
        m,
        Message::reply(
            Body::WriteSingleIoReply(WriteSingleIoReply { result_code: io_result::WRITE_ADDRESS }),
            ReplyCode::Failure
        )
    );
}

#[test]
fn io_addresses_are_unsigned_on_the_wire() {
    // MotoROS declares addresses and values uint32: 0xffffffff survives as u32::MAX.
    let frame = hex("14000000 d5070000 02000000 00000000 | ffffffff 00000080");
    let m = decode_and_reencode(&frame);
    assert_eq!(m.body, Body::WriteSingleIo(WriteSingleIo { address: u32::MAX, value: 0x8000_0000 }));
}

#[test]
fn io_port_error_reply_reads_as_a_motion_reply() {
    // §2.10: unknown type on the I/O port -> 2002, comm 3, reply 1, body result 3 at offset 0,
    // subcode 3003 (0xbbb) at offset 4, 52 zero bytes.
    let frame = hex_then_zeros("48000000 d2070000 03000000 01000000 | 03000000 bb0b0000", 52);
    assert_eq!(frame.len(), 76);
    let m = decode_and_reencode(&frame);
    let Body::MotionReply(r) = m.body else { panic!("{m:?}") };
    assert_eq!((r.robot_id, r.sequence), (3, 3003));
    assert_eq!((r.command, r.result, r.subcode), (0, ResultCode::SUCCESS, 0));
}

#[test]
fn message_type_ids_and_body_sizes() {
    let table = [
        (msg_type::PING, 1, 0),
        (msg_type::ROBOT_STATUS, 13, 28),
        (msg_type::JOINT_TRAJ_PT_FULL, 14, 136),
        (msg_type::JOINT_FEEDBACK, 15, 132),
        (msg_type::MOTION_CTRL, 2001, 52),
        (msg_type::MOTION_REPLY, 2002, 60),
        (msg_type::READ_SINGLE_IO, 2003, 4),
        (msg_type::READ_SINGLE_IO_REPLY, 2004, 8),
        (msg_type::WRITE_SINGLE_IO, 2005, 8),
        (msg_type::WRITE_SINGLE_IO_REPLY, 2006, 4),
        (msg_type::READ_GROUP_IO, 2007, 4),
        (msg_type::READ_GROUP_IO_REPLY, 2008, 8),
        (msg_type::WRITE_GROUP_IO, 2009, 4 + 4),
        (msg_type::WRITE_GROUP_IO_REPLY, 2010, 4),
        (msg_type::READ_MREGISTER, 2012, 4),
        (msg_type::WRITE_MREGISTER, 2013, 8),
        (msg_type::SELECT_TOOL, 2018, 12),
        (msg_type::JOINT_FEEDBACK_EX, 2017, 532),
    ];
    for (constant, id, body) in table {
        assert_eq!(constant, id);
        assert_eq!(msg_type::body_len(id), Some(body), "type {id}");
        assert!(msg_type::name(id).is_some(), "type {id}");
    }
    // The M-register replies share their request's id (§2.1): read reply 8, write reply 4.
    assert_eq!((msg_type::reply_body_len(2012), msg_type::reply_body_len(2013)), (Some(8), Some(4)));
    assert_eq!(msg_type::reply_body_len(2003), None);
    for id in [0, 10, 11, 2011, 2016, 2020, 9999, -1] {
        assert_eq!(msg_type::body_len(id), None, "type {id}");
    }
    assert_eq!(msg_type::name(2016), Some("JOINT_TRAJ_PT_FULL_EX"));
    assert_eq!(msg_type::name(9999), None);
    assert_eq!(PREFIX_LEN + HEADER_LEN, 16);
}

// ---------------------------------------------------------------------------------------------
// Typed errors

#[test]
fn every_truncation_of_every_frame_is_an_error() {
    for frame in all_frames() {
        assert_only_whole_frame_decodes(&frame);
    }
}

#[test]
fn oversized_length_prefix_is_an_error() {
    // Frames must be shorter than 1024 bytes: length 1020 (frame 1024) and more are refused
    // from the prefix alone, whatever follows.
    for length in [1020i32, 1024, 4096, i32::MAX] {
        let mut frame = length.to_le_bytes().to_vec();
        frame.extend(hex("0e000000 02000000 00000000"));
        assert_eq!(Message::decode(&frame), Err(CodecError::Oversized { length: length as usize }), "{length}");
        assert_eq!(
            body_length_from_prefix(length.to_le_bytes()),
            Err(CodecError::Oversized { length: length as usize })
        );
    }
    // The largest accepted length: a 1023-byte frame.
    assert_eq!(body_length_from_prefix(1019i32.to_le_bytes()), Ok(1019));
}

#[test]
fn negative_or_too_small_length_prefix_is_an_error() {
    for length in [i32::MIN, -148, -1, 0, 4, 11] {
        let mut frame = length.to_le_bytes().to_vec();
        frame.extend(hex("01000000 02000000 00000000"));
        assert_eq!(Message::decode(&frame), Err(CodecError::BadLength { length }), "{length}");
        assert_eq!(body_length_from_prefix(length.to_le_bytes()), Err(CodecError::BadLength { length }));
    }
    assert_eq!(body_length_from_prefix(12i32.to_le_bytes()), Ok(12));
}

#[test]
fn unknown_type_ids_are_errors() {
    // A 2016 (JOINT_TRAJ_PT_FULL_EX) with N = 1: 24 + 132 bytes, a type this codec does not decode.
    let frame = hex_then_zeros("98000000 e0070000 02000000 00000000 | 01000000 00000000", 132);
    assert_eq!(frame.len(), 156);
    assert_eq!(Message::decode(&frame), Err(CodecError::UnknownType { msg_type: 2016 }));
    assert_eq!(peek_msg_type(&frame), Some(2016));
    for (id, hex_id) in [(9999, "0f270000"), (0, "00000000"), (10, "0a000000"), (2020, "e4070000"), (-1, "ffffffff")] {
        let frame = hex(&format!("10000000 {hex_id} 02000000 00000000 | 00000000"));
        assert_eq!(Message::decode(&frame), Err(CodecError::UnknownType { msg_type: id }), "type {id}");
    }
}

#[test]
fn body_size_mismatch_is_an_error() {
    // A MOTION_REPLY with 56 body bytes instead of 60.
    let frame = hex_then_zeros("44000000 d2070000 03000000 01000000", 56);
    assert_eq!(Message::decode(&frame), Err(CodecError::BodySize { msg_type: 2002, expected: 60, got: 56 }));
    // A ROBOT_STATUS with one word too many.
    let frame = hex_then_zeros("2c000000 0d000000 01000000 00000000", 32);
    assert_eq!(Message::decode(&frame), Err(CodecError::BodySize { msg_type: 13, expected: 28, got: 32 }));
    // A PING with a body.
    let frame = hex("10000000 01000000 02000000 00000000 | 00000000");
    assert_eq!(Message::decode(&frame), Err(CodecError::BodySize { msg_type: 1, expected: 0, got: 4 }));
    // A JOINT_TRAJ_PT_FULL of the big-endian-era size is not one of ours either: 148 = prefix says 144.
    let frame = hex_then_zeros("90000000 0e000000 02000000 00000000", 132);
    assert_eq!(Message::decode(&frame), Err(CodecError::BodySize { msg_type: 14, expected: 136, got: 132 }));
}

#[test]
fn bad_headers_are_errors() {
    // (comm_type, reply_code) pairs simple_message drops (§1.2), plus values outside the enums.
    let bad: [(i32, i32); 12] =
        [(0, 0), (0, 1), (3, 0), (1, 1), (1, 2), (2, 1), (2, 2), (4, 0), (-1, 0), (3, 3), (3, -1), (2, -1)];
    for (comm, reply) in bad {
        let mut frame = hex("0c000000 01000000");
        frame.extend(comm.to_le_bytes());
        frame.extend(reply.to_le_bytes());
        assert_eq!(
            Message::decode(&frame),
            Err(CodecError::BadHeader { msg_type: 1, comm_type: comm, reply_code: reply }),
            "comm {comm} reply {reply}"
        );
    }
    // A MOTION_REPLY pushed as a topic with reply_code 1.
    let frame = hex_then_zeros("48000000 d2070000 01000000 01000000", 60);
    assert_eq!(Message::decode(&frame), Err(CodecError::BadHeader { msg_type: 2002, comm_type: 1, reply_code: 1 }));
    // The good pairs.
    for (comm, reply) in [(1i32, 0i32), (2, 0), (3, 1), (3, 2)] {
        let mut frame = hex("0c000000 01000000");
        frame.extend(comm.to_le_bytes());
        frame.extend(reply.to_le_bytes());
        assert!(Message::decode(&frame).is_ok(), "comm {comm} reply {reply}");
    }
}

#[test]
fn trailing_bytes_are_an_error() {
    let mut two = robot_status_frame();
    two.extend(joint_feedback_frame());
    assert_eq!(Message::decode(&two), Err(CodecError::TrailingBytes { length: 44, got: 44 + 148 }));
    // decode_after_prefix with one extra byte after a body is a size mismatch.
    let frame = robot_status_frame();
    let mut after = frame[PREFIX_LEN..].to_vec();
    after.push(0);
    assert!(matches!(Message::decode_after_prefix(&after), Err(CodecError::BodySize { msg_type: 13, .. })));
    assert!(Message::decode_after_prefix(&frame[PREFIX_LEN..]).is_ok());
    assert!(matches!(Message::decode_after_prefix(&frame[PREFIX_LEN..10]), Err(CodecError::Truncated { .. })));
}

#[test]
fn encode_into_a_short_buffer_is_an_error() {
    let m = Message::decode(&joint_traj_pt_full_frame()).unwrap();
    let mut buf = [0u8; 151];
    assert_eq!(m.encode_into(&mut buf), Err(CodecError::BufferTooSmall { needed: 152, got: 151 }));
    assert_eq!(m.encode_into(&mut []), Err(CodecError::BufferTooSmall { needed: 152, got: 0 }));
}

#[test]
fn errors_display_without_panicking() {
    let errors = [
        CodecError::Truncated { needed: 16, got: 3 },
        CodecError::TrailingBytes { length: 44, got: 45 },
        CodecError::BadLength { length: -1 },
        CodecError::Oversized { length: 5000 },
        CodecError::BadHeader { msg_type: 2002, comm_type: 0, reply_code: 0 },
        CodecError::UnknownType { msg_type: 2016 },
        CodecError::UnknownType { msg_type: 9999 },
        CodecError::BodySize { msg_type: 14, expected: 136, got: 132 },
        CodecError::BufferTooSmall { needed: 152, got: 0 },
    ];
    for e in errors {
        let text = e.to_string();
        assert!(!text.is_empty());
        let _: &dyn std::error::Error = &e;
    }
    assert!(CodecError::UnknownType { msg_type: 2016 }.to_string().contains("JOINT_TRAJ_PT_FULL_EX"));
}

// ---------------------------------------------------------------------------------------------
// read_frame

/// A reader that hands out its bytes in chunks of the given sizes (then 1 byte at a time).
struct Chunked {
    data: Vec<u8>,
    at: usize,
    chunks: Vec<usize>,
}

impl Read for Chunked {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let want = if self.chunks.is_empty() { 1 } else { self.chunks.remove(0) };
        let n = want.min(out.len()).min(self.data.len() - self.at);
        out[..n].copy_from_slice(&self.data[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

#[test]
fn read_frame_reads_one_good_frame() {
    let frame = joint_feedback_frame();
    let mut cursor = Cursor::new(frame.clone());
    let mut buf = [0u8; MAX_FRAME_LEN];
    let n = read_frame(&mut cursor, &mut buf).unwrap();
    assert_eq!(&buf[..n], &frame[..]);
    assert!(Message::decode(&buf[..n]).is_ok());
    // Nothing more: a clean EOF error.
    assert_eq!(read_frame(&mut cursor, &mut buf).unwrap_err().kind(), ErrorKind::UnexpectedEof);
}

#[test]
fn read_frame_reads_back_to_back_frames() {
    let frames = [joint_feedback_frame(), robot_status_frame(), reply_not_remote_frame()];
    let mut cursor = Cursor::new(frames.concat());
    let mut buf = [0u8; MAX_FRAME_LEN];
    for frame in &frames {
        let n = read_frame(&mut cursor, &mut buf).unwrap();
        assert_eq!(&buf[..n], &frame[..]);
    }
    assert_eq!(cursor.position() as usize, frames.iter().map(Vec::len).sum::<usize>());
}

#[test]
fn read_frame_reassembles_a_frame_split_across_reads() {
    let frame = joint_traj_pt_full_frame();
    let mut buf = [0u8; MAX_FRAME_LEN];
    // Split inside the prefix, inside the header and inside the body; and one byte per read.
    for chunks in [vec![2, 2, 5, 100], vec![3, 60], vec![1], vec![4, 12, 136]] {
        let mut r = Chunked { data: frame.clone(), at: 0, chunks: chunks.clone() };
        let n = read_frame(&mut r, &mut buf).unwrap();
        assert_eq!(&buf[..n], &frame[..], "chunks {chunks:?}");
    }
    // Two Cursors chained: the split falls at byte 70.
    let mut r = Cursor::new(frame[..70].to_vec()).chain(Cursor::new(frame[70..].to_vec()));
    let n = read_frame(&mut r, &mut buf).unwrap();
    assert_eq!(Message::decode(&buf[..n]), Message::decode(&frame));
}

#[test]
fn read_frame_rejects_garbage() {
    let mut buf = [0u8; MAX_FRAME_LEN];
    // An ASCII prefix ("GET "): a huge length.
    let e = read_frame(&mut Cursor::new(b"GET / HTTP/1.1\r\n\r\n".to_vec()), &mut buf).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InvalidData);
    assert!(matches!(codec_error_of(&e), Some(CodecError::Oversized { .. })), "{e:?}");
    // A negative length.
    let e = read_frame(&mut Cursor::new(hex("ffffffff 01000000 02000000 00000000")), &mut buf).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InvalidData);
    assert_eq!(codec_error_of(&e), Some(&CodecError::BadLength { length: -1 }));
    assert_eq!(e.to_string(), CodecError::BadLength { length: -1 }.to_string());
    // A prefix that promises more than arrives.
    let frame = reply_true_frame();
    let e = read_frame(&mut Cursor::new(frame[..50].to_vec()), &mut buf).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::UnexpectedEof);
    assert_eq!(codec_error_of(&e), None);
    // Fewer than 4 bytes.
    let e = read_frame(&mut Cursor::new(vec![0x10, 0x00]), &mut buf).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::UnexpectedEof);
    // A well-sized frame with a garbage header is read whole, then refused by decode.
    let garbage = hex("10000000 0f270000 07000000 09000000 | deadbeef");
    let n = read_frame(&mut Cursor::new(garbage.clone()), &mut buf).unwrap();
    assert_eq!(n, 20);
    assert!(Message::decode(&buf[..n]).is_err());
}

// ---------------------------------------------------------------------------------------------
// Names

#[test]
fn subcode_names_and_meanings() {
    assert_eq!(subcode_name(ResultCode::INVALID, 3011), Some("DATA_START_POS"));
    assert!(describe_result(ResultCode::INVALID, 3011)
        .contains("Trajectory start position doesn't match current robot position"));
    assert_eq!(
        subcode_meaning(ResultCode::INVALID, 3011),
        Some("Trajectory start position doesn't match current robot position")
    );
    assert_eq!(subcode_name(ResultCode::NOT_READY, 5005), Some("NOT_REMOTE"));
    // 50xx also with FAILURE (CHECK_MOTION_READY false).
    assert_eq!(subcode_name(ResultCode::FAILURE, 5005), Some("NOT_REMOTE"));
    assert_eq!(subcode_name(ResultCode::FAILURE, 5008), Some("NOT_STARTED"));
    for (code, name) in [
        (3001, "MSGSIZE"),
        (3003, "MSGTYPE"),
        (3004, "GROUPNO"),
        (3005, "SEQUENCE"),
        (3013, "DATA_SPEED"),
        (3015, "DATA_INSUFFICIENT"),
        (3016, "DATA_TIME"),
        (3017, "DATA_TOOLNO"),
    ] {
        assert_eq!(subcode_name(ResultCode::INVALID, code), Some(name), "{code}");
    }
    for (code, name) in [
        (5000, "UNSPECIFIED"),
        (5001, "ALARM"),
        (5002, "ERROR"),
        (5003, "ESTOP"),
        (5004, "NOT_PLAY"),
        (5006, "SERVO_OFF"),
        (5007, "HOLD"),
        (5009, "WAITING_ROS"),
        (5010, "SKILLSEND"),
        (5011, "PFL_ACTIVE"),
        (5012, "INC_MOVE_ERROR"),
    ] {
        assert_eq!(subcode_name(ResultCode::NOT_READY, code), Some(name), "{code}");
    }
    // Wrong result family: no name.
    assert_eq!(subcode_name(ResultCode::NOT_READY, 3011), None);
    assert_eq!(subcode_name(ResultCode::SUCCESS, 3011), None);
    assert_eq!(subcode_name(ResultCode::INVALID, 5005), None);
    assert_eq!(subcode_name(ResultCode::SUCCESS, 5005), None);
    assert_eq!(subcode_name(ResultCode::BUSY, 5005), None);
    assert_eq!(subcode_meaning(ResultCode::NOT_READY, 3011), None);
    // Unnamed subcodes in the right family, a queue count, zero, negatives.
    assert_eq!(subcode_name(ResultCode::INVALID, 3007), None);
    assert_eq!(subcode_name(ResultCode::NOT_READY, 5013), None);
    assert_eq!(subcode_name(ResultCode::SUCCESS, 17), None);
    assert_eq!(subcode_name(ResultCode::INVALID, 0), None);
    assert_eq!(subcode_name(ResultCode::INVALID, -3011), None);
    assert_eq!(subcode_name(ResultCode(99), 3011), None);
}

#[test]
fn describe_result_lines() {
    assert_eq!(describe_result(ResultCode::SUCCESS, 0), "SUCCESS (0)");
    assert_eq!(describe_result(ResultCode::BUSY, 0), "BUSY (1)");
    let line = describe_result(ResultCode::INVALID, 3011);
    assert!(line.starts_with("INVALID (3) / 3011 DATA_START_POS: "), "{line}");
    assert!(describe_result(ResultCode::NOT_READY, 5005).contains("NOT_REMOTE"));
    assert_eq!(describe_result(ResultCode::SUCCESS, 17), "SUCCESS (0) / subcode 17");
    assert_eq!(describe_result(ResultCode(42), 0), "UNKNOWN_RESULT (42)");
    assert!(!describe_result(ResultCode::NOT_READY, 3011).contains("DATA_START_POS"));
}

#[test]
fn command_and_result_names() {
    let commands = [
        (Command::CHECK_MOTION_READY, 200101, "CHECK_MOTION_READY"),
        (Command::CHECK_QUEUE_CNT, 200102, "CHECK_QUEUE_CNT"),
        (Command::STOP_MOTION, 200111, "STOP_MOTION"),
        (Command::START_SERVOS, 200112, "START_SERVOS"),
        (Command::STOP_SERVOS, 200113, "STOP_SERVOS"),
        (Command::RESET_ALARM, 200114, "RESET_ALARM"),
        (Command::START_TRAJ_MODE, 200121, "START_TRAJ_MODE"),
        (Command::STOP_TRAJ_MODE, 200122, "STOP_TRAJ_MODE"),
        (Command::DISCONNECT, 200130, "DISCONNECT"),
    ];
    for (command, code, name) in commands {
        assert_eq!(command.0, code);
        assert_eq!(command.name(), Some(name));
        assert_eq!(command.to_string(), format!("{name} ({code})"));
    }
    // §3.1's little-endian bytes.
    assert_eq!(Command::START_TRAJ_MODE.0.to_le_bytes(), [0xb9, 0x0d, 0x03, 0x00]);
    assert_eq!(Command::DISCONNECT.0.to_le_bytes(), [0xc2, 0x0d, 0x03, 0x00]);
    assert_eq!(Command(200123).name(), None);
    assert_eq!(Command(2018).to_string(), "unknown command 2018");

    let results = [
        (ResultCode::SUCCESS, 0, "SUCCESS"),
        (ResultCode::BUSY, 1, "BUSY"),
        (ResultCode::FAILURE, 2, "FAILURE"),
        (ResultCode::INVALID, 3, "INVALID"),
        (ResultCode::ALARM, 4, "ALARM"),
        (ResultCode::NOT_READY, 5, "NOT_READY"),
        (ResultCode::MP_FAILURE, 6, "MP_FAILURE"),
    ];
    for (result, code, name) in results {
        assert_eq!(result.0, code);
        assert_eq!(result.name(), Some(name));
        assert_eq!(result.is_accepted_or_busy(), code <= 1);
    }
    assert_eq!(ResultCode(7).name(), None);
    assert_eq!(ResultCode(-1).name(), None);
}

#[test]
fn wire_enums() {
    assert_eq!((CommType::Topic as i32, CommType::ServiceRequest as i32, CommType::ServiceReply as i32), (1, 2, 3));
    assert_eq!((ReplyCode::Unused as i32, ReplyCode::Success as i32, ReplyCode::Failure as i32), (0, 1, 2));
    assert_eq!((tri_state::UNKNOWN, tri_state::FALSE, tri_state::TRUE), (-1, 0, 1));
    assert_eq!((tri_state::from_bool(true), tri_state::from_bool(false)), (1, 0));
    assert_eq!((robot_mode::UNKNOWN, robot_mode::MANUAL, robot_mode::AUTO), (-1, 1, 2));
    assert_eq!(
        (valid_fields::TIME, valid_fields::POSITION, valid_fields::VELOCITY, valid_fields::ACCELERATION),
        (1, 2, 4, 8)
    );
    assert_eq!(
        (
            io_result::OK,
            io_result::READ_ADDRESS,
            io_result::WRITE_ADDRESS,
            io_result::VALUE,
            io_result::READ_API,
            io_result::WRITE_API
        ),
        (0, 1001, 1002, 1003, 1004, 1005)
    );
}

// ---------------------------------------------------------------------------------------------
// Property tests

/// Finite f32 of any magnitude (normal, subnormal, zero, either sign).
fn finite_f32() -> impl Strategy<Value = f32> + Clone {
    use proptest::num::f32 as f;
    f::POSITIVE | f::NEGATIVE | f::NORMAL | f::SUBNORMAL | f::ZERO
}

/// Any f32 bit pattern, NaNs and infinities included.
fn any_bits_f32() -> impl Strategy<Value = f32> + Clone {
    any::<u32>().prop_map(f32::from_bits)
}

fn joints(f: impl Strategy<Value = f32> + Clone) -> impl Strategy<Value = [f32; WIRE_JOINTS]> {
    prop::array::uniform10(f)
}

/// Every Body variant with arbitrary field values, floats from `f`.
fn body(f: impl Strategy<Value = f32> + Clone + 'static) -> BoxedStrategy<Body> {
    let i = any::<i32>;
    prop_oneof![
        Just(Body::Ping),
        (i(), i(), i(), i(), i(), i(), i()).prop_map(|(a, b, c, d, e, g, h)| Body::RobotStatus(RobotStatus {
            drives_powered: a,
            e_stopped: b,
            error_code: c,
            in_error: d,
            in_motion: e,
            mode: g,
            motion_possible: h,
        })),
        (i(), i(), i(), f.clone(), joints(f.clone()), joints(f.clone()), joints(f.clone())).prop_map(
            |(robot_id, sequence, valid_fields, time_s, positions, velocities, accelerations)| {
                Body::JointTrajPtFull(JointTrajPtFull {
                    robot_id,
                    sequence,
                    valid_fields,
                    time_s,
                    positions,
                    velocities,
                    accelerations,
                })
            }
        ),
        (i(), i(), f.clone(), joints(f.clone()), joints(f.clone()), joints(f.clone())).prop_map(
            |(robot_id, valid_fields, time_s, positions, velocities, accelerations)| {
                Body::JointFeedback(JointFeedback {
                    robot_id,
                    valid_fields,
                    time_s,
                    positions,
                    velocities,
                    accelerations,
                })
            }
        ),
        (i(), i(), i(), joints(f.clone())).prop_map(|(robot_id, sequence, command, data)| {
            Body::MotionCtrl(MotionCtrl { robot_id, sequence, command: Command(command), data })
        }),
        (i(), i(), i(), i(), i(), joints(f.clone())).prop_map(
            |(robot_id, sequence, command, result, subcode, data)| {
                Body::MotionReply(MotionReply {
                    robot_id,
                    sequence,
                    command,
                    result: ResultCode(result),
                    subcode,
                    data,
                })
            }
        ),
        any::<u32>().prop_map(|address| Body::ReadSingleIo(ReadSingleIo { address })),
        (any::<u32>(), i())
            .prop_map(|(value, result_code)| Body::ReadSingleIoReply(ReadSingleIoReply { value, result_code })),
        (any::<u32>(), any::<u32>()).prop_map(|(address, value)| Body::WriteSingleIo(WriteSingleIo { address, value })),
        i().prop_map(|result_code| Body::WriteSingleIoReply(WriteSingleIoReply { result_code })),
        any::<u32>().prop_map(|address| Body::ReadGroupIo(ReadGroupIo { address })),
        (any::<u32>(), i())
            .prop_map(|(value, result_code)| Body::ReadGroupIoReply(ReadGroupIoReply { value, result_code })),
        (any::<u32>(), any::<u32>()).prop_map(|(address, value)| Body::WriteGroupIo(WriteGroupIo { address, value })),
        i().prop_map(|result_code| Body::WriteGroupIoReply(WriteGroupIoReply { result_code })),
        any::<u32>().prop_map(|address| Body::ReadMRegister(ReadMRegister { address })),
        (any::<u32>(), i())
            .prop_map(|(value, result_code)| Body::ReadMRegisterReply(ReadMRegisterReply { value, result_code })),
        (any::<u32>(), any::<u32>())
            .prop_map(|(address, value)| Body::WriteMRegister(WriteMRegister { address, value })),
        i().prop_map(|result_code| Body::WriteMRegisterReply(WriteMRegisterReply { result_code })),
        (i(), i(), i()).prop_map(|(group_number, tool_number, sequence)| {
            Body::SelectTool(SelectTool { group_number, tool_number, sequence })
        }),
    ]
    .boxed()
}

/// A whole message with one of the four valid headers.
fn message(f: impl Strategy<Value = f32> + Clone + 'static) -> impl Strategy<Value = Message> {
    (body(f), 0..4u8).prop_map(|(body, header)| match header {
        0 => Message::topic(body),
        1 => Message::request(body),
        2 => Message::reply(body, ReplyCode::Success),
        _ => Message::reply(body, ReplyCode::Failure),
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn roundtrip_every_variant_finite(m in message(finite_f32())) {
        let bytes = m.encode();
        prop_assert_eq!(bytes.len(), m.frame_len());
        prop_assert!(bytes.len() < MAX_FRAME_LEN);
        prop_assert_eq!(i32::from_le_bytes(bytes[..4].try_into().unwrap()) as usize, bytes.len() - PREFIX_LEN);
        prop_assert_eq!(peek_msg_type(&bytes), Some(m.msg_type()));
        prop_assert_eq!(Message::decode(&bytes), Ok(m));
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = m.encode_into(&mut buf).unwrap();
        prop_assert_eq!(&buf[..n], &bytes[..]);
        let mut cursor = Cursor::new(bytes.clone());
        let n = read_frame(&mut cursor, &mut buf).unwrap();
        prop_assert_eq!(&buf[..n], &bytes[..]);
    }

    /// Any float bit pattern (NaN payloads included) survives decode -> encode bit for bit.
    #[test]
    fn roundtrip_every_variant_any_float_bits(m in message(any_bits_f32())) {
        let bytes = m.encode();
        let back = Message::decode(&bytes).unwrap();
        prop_assert_eq!(back.msg_type(), m.msg_type());
        prop_assert_eq!((back.comm_type, back.reply_code), (m.comm_type, m.reply_code));
        prop_assert_eq!(back.encode(), bytes);
    }

    #[test]
    fn decode_never_panics_on_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let _ = Message::decode(&bytes);
        let _ = Message::decode_after_prefix(&bytes);
        let _ = peek_msg_type(&bytes);
        let mut buf = [0u8; MAX_FRAME_LEN];
        let _ = read_frame(&mut Cursor::new(bytes), &mut buf);
    }

    /// Frames with a consistent prefix and a plausible header, so decoding gets past the
    /// prefix: never a panic, and whatever decodes re-encodes to the same bytes.
    #[test]
    fn decode_never_panics_on_well_framed_garbage(
        ty in prop::sample::select(vec![
            0i32, 1, 10, 11, 13, 14, 15, 2001, 2002, 2003, 2004, 2005, 2006, 2007, 2008, 2009, 2010, 2012, 2013, 2016,
            2018, 9999,
        ]),
        comm in -1..5i32,
        reply in -1..4i32,
        body in prop::collection::vec(any::<u8>(), 0..200),
    ) {
        let mut frame = ((HEADER_LEN + body.len()) as i32).to_le_bytes().to_vec();
        frame.extend(ty.to_le_bytes());
        frame.extend(comm.to_le_bytes());
        frame.extend(reply.to_le_bytes());
        frame.extend(&body);
        if let Ok(m) = Message::decode(&frame) {
            prop_assert_eq!(m.encode(), frame);
        }
    }

    /// A body of exactly the right size always decodes under a valid header.
    #[test]
    fn right_sized_bodies_always_decode(
        ty in prop::sample::select(vec![
            1i32, 13, 14, 15, 2001, 2002, 2003, 2004, 2005, 2006, 2007, 2008, 2009, 2010, 2012, 2013, 2018,
        ]),
        header in prop::sample::select(vec![(1i32, 0i32), (2, 0), (3, 1), (3, 2)]),
        seed in prop::collection::vec(any::<u8>(), 136),
    ) {
        let len = msg_type::body_len(ty).unwrap();
        let mut frame = ((HEADER_LEN + len) as i32).to_le_bytes().to_vec();
        frame.extend(ty.to_le_bytes());
        frame.extend(header.0.to_le_bytes());
        frame.extend(header.1.to_le_bytes());
        frame.extend(&seed[..len]);
        let m = Message::decode(&frame).unwrap();
        prop_assert_eq!(m.msg_type(), ty);
        prop_assert_eq!(m.encode(), frame);
    }
}
