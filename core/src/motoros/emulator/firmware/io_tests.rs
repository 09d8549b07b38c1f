//! Unit tests of the I/O port's group I/O and M registers and of MOTOMAN_SELECT_TOOL: every rule
//! of §2.8 and §2.10 (`IoServer.c`, `MotionServer.c` `Ros_MotionServer_SetSelectedTool`) and
//! every result code, through messages.

use super::*;
use crate::kinematics::Chain;
use crate::kinematics::JointVector;
use crate::motoros::emulator::firmware::{FirmwareConfig, FirmwareConfigError, MotionOutcome};
use crate::motoros::wire::simple_message::{
    CommType, ReadGroupIo, ReadMRegister, ReadSingleIo, SelectTool, WriteGroupIo, WriteMRegister, WriteSingleIo,
};

fn config() -> FirmwareConfig {
    FirmwareConfig::motomini(&Chain::motomini().unwrap())
}

fn firmware_with(config: FirmwareConfig) -> Firmware {
    Firmware::new(config, JointVector::new(0.1, 0.2, -0.1, 0.0, 0.3, 0.0), 0.0).unwrap()
}

fn firmware() -> Firmware {
    firmware_with(config())
}

fn io(f: &mut Firmware, body: Body) -> Message {
    f.io_request(0.0, &Message::request(body))
}

fn read_group(f: &mut Firmware, address: u32) -> (u32, i32, ReplyCode) {
    match io(f, Body::ReadGroupIo(ReadGroupIo { address })) {
        Message { body: Body::ReadGroupIoReply(r), reply_code, comm_type: CommType::ServiceReply } => {
            (r.value, r.result_code, reply_code)
        }
        other => panic!("expected a READ_GROUP_IO_REPLY, got {other:?}"),
    }
}

fn write_group(f: &mut Firmware, address: u32, value: u32) -> (i32, ReplyCode) {
    match io(f, Body::WriteGroupIo(WriteGroupIo { address, value })) {
        Message { body: Body::WriteGroupIoReply(r), reply_code, comm_type: CommType::ServiceReply } => {
            (r.result_code, reply_code)
        }
        other => panic!("expected a WRITE_GROUP_IO_REPLY, got {other:?}"),
    }
}

fn read_mreg(f: &mut Firmware, address: u32) -> (u32, i32, ReplyCode) {
    match io(f, Body::ReadMRegister(ReadMRegister { address })) {
        Message { body: Body::ReadMRegisterReply(r), reply_code, comm_type: CommType::ServiceReply } => {
            (r.value, r.result_code, reply_code)
        }
        other => panic!("expected a READ_MREGISTER reply, got {other:?}"),
    }
}

fn write_mreg(f: &mut Firmware, address: u32, value: u32) -> (i32, ReplyCode) {
    match io(f, Body::WriteMRegister(WriteMRegister { address, value })) {
        Message { body: Body::WriteMRegisterReply(r), reply_code, comm_type: CommType::ServiceReply } => {
            (r.result_code, reply_code)
        }
        other => panic!("expected a WRITE_MREGISTER reply, got {other:?}"),
    }
}

const OK: ReplyCode = ReplyCode::Success;
const FAIL: ReplyCode = ReplyCode::Failure;

fn raw(ty: i32, body: &[i32]) -> Vec<u8> {
    let mut v = ((12 + 4 * body.len()) as i32).to_le_bytes().to_vec();
    for x in [ty, 2, 0].iter().chain(body) {
        v.extend_from_slice(&x.to_le_bytes());
    }
    v
}

// ---------------------------------------------------------------------------------------------
// group I/O

#[test]
fn a_group_is_the_8_bits_from_its_address_times_10() {
    let mut f = firmware();
    assert_eq!(write_group(&mut f, 1001, 0xA5), (0, OK));
    let bits: Vec<u32> = (10010..=10017).map(|a| f.read_io(a).unwrap()).collect();
    assert_eq!(bits, [1, 0, 1, 0, 0, 1, 0, 1], "bit i = (value >> i) & 1 at 10010 + i");
    assert_eq!(read_group(&mut f, 1001), (0xA5, 0, OK));
    assert_eq!(f.write_io(10011, 1), 0);
    assert_eq!(read_group(&mut f, 1001), (0xA7, 0, OK), "single-bit writes show in the group");
    assert_eq!(read_group(&mut f, 1002), (0, 0, OK), "unwritten: 0");
    // Group 1112 = OT#889..896 (11120-11127): init done and server running are on.
    assert_eq!(read_group(&mut f, 1112), (0b1100, 0, OK));
    assert_eq!(write_group(&mut f, 1001, 0), (0, OK));
    assert_eq!(read_group(&mut f, 1001), (0, 0, OK));
    assert_eq!(write_group(&mut f, 1001, 255), (0, OK), "255 is the largest group value");
    assert_eq!(read_group(&mut f, 1001), (255, 0, OK));
}

#[test]
fn group_reads_and_writes_follow_the_read_and_write_ranges() {
    let mut f = firmware();
    // Read: checked as address * 10 against the 13 read ranges.
    for g in [1, 512, 1001, 1512, 2001, 2128, 2701, 3001, 4001, 5001, 6001, 7001, 8001, 8720, 100_000, 100_099] {
        assert_eq!(read_group(&mut f, g).1, 0, "read group {g} ({})", g * 10);
    }
    for g in [0, 513, 1000, 1513, 2129, 6065, 8721, 99_999, 100_100, u32::MAX] {
        assert_eq!(read_group(&mut f, g), (0, 1001, FAIL), "read group {g}");
    }
    // Write: only general outputs, network inputs, the interface panel and M registers.
    for g in [1001, 1512, 2701, 2956, 6001, 6064, 100_000, 100_055] {
        assert_eq!(write_group(&mut f, g, 1), (0, OK), "write group {g}");
    }
    for g in [1, 512, 2001, 3001, 4001, 5001, 7001, 8001, 8701, 1513, 6065, 100_056, 0, u32::MAX] {
        assert_eq!(write_group(&mut f, g, 1), (1002, FAIL), "write group {g}");
    }
}

#[test]
fn the_8_9_rule_applies_to_a_groups_first_bit_in_motoros_32_bit_arithmetic() {
    let mut f = firmware();
    // g * 10 ends in 0, so only a product that wraps past 2^32 can end in 8 or 9:
    // 429496731 * 10 = 2^32 + 14, 858993461 * 10 = 2 * 2^32 + 18 (both in 10-5127).
    assert_eq!(read_group(&mut f, 429_496_731), (0, 0, OK), "checked as bit 14");
    assert_eq!(read_group(&mut f, 858_993_461), (0, 1001, FAIL), "checked as bit 18: ends in 8");
    assert_eq!(read_group(&mut f, 858_993_462), (0, 1001, FAIL), "checked as bit 28: ends in 8");
    // Single bits ending in 8 or 9 are refused everywhere, M registers are exempt.
    for a in [18, 19, 10018, 10019, 27018, 60019] {
        assert_eq!(f.read_io(a), None, "{a}");
        assert_eq!(f.write_io(a, 1), 1002, "{a}");
    }
    assert_eq!(write_mreg(&mut f, 8, 7), (0, OK));
    assert_eq!(read_mreg(&mut f, 8), (7, 0, OK));
    assert_eq!(write_mreg(&mut f, 1_000_559, 9), (0, OK));
    assert_eq!(read_mreg(&mut f, 559), (9, 0, OK));
}

#[test]
fn a_group_value_above_255_is_1003_and_the_address_is_checked_first() {
    let mut f = firmware();
    assert_eq!(write_group(&mut f, 1001, 256), (1003, FAIL));
    assert_eq!(write_group(&mut f, 1001, u32::MAX), (1003, FAIL));
    assert_eq!(read_group(&mut f, 1001), (0, 0, OK), "a refused write changes nothing");
    assert_eq!(write_group(&mut f, 2001, 256), (1002, FAIL), "bad address and bad value: 1002");
}

// ---------------------------------------------------------------------------------------------
// M registers

#[test]
fn m_registers_get_1000000_added_and_hold_16_bits() {
    let mut f = firmware();
    assert_eq!(write_mreg(&mut f, 5, 0xFFFF), (0, OK));
    assert_eq!(read_mreg(&mut f, 5), (0xFFFF, 0, OK));
    assert_eq!(read_mreg(&mut f, 1_000_005), (0xFFFF, 0, OK), "5 and 1000005 are the same register");
    assert_eq!(write_mreg(&mut f, 1_000_006, 1234), (0, OK));
    assert_eq!(read_mreg(&mut f, 6), (1234, 0, OK));
    assert_eq!(f.read_io(1_000_006), Some(1234), "the register's address as a single bit");
    assert_eq!(read_mreg(&mut f, 7), (0, 0, OK), "unwritten: 0");
}

#[test]
fn m_register_ranges_values_and_their_codes() {
    let mut f = firmware();
    for n in [0, 999, 1_000_000, 1_000_999] {
        assert_eq!(read_mreg(&mut f, n).1, 0, "read M{n}");
    }
    for n in [1000, 1_000_999 + 1, u32::MAX] {
        assert_eq!(read_mreg(&mut f, n), (0, 1001, FAIL), "read M{n}");
    }
    for n in [0, 559, 1_000_559] {
        assert_eq!(write_mreg(&mut f, n, 1), (0, OK), "write M{n}");
    }
    for n in [560, 999, 1_000_560, u32::MAX] {
        assert_eq!(write_mreg(&mut f, n, 1), (1002, FAIL), "write M{n}");
    }
    assert_eq!(write_mreg(&mut f, 10, 0x1_0000), (1003, FAIL));
    assert_eq!(write_mreg(&mut f, 10, u32::MAX), (1003, FAIL));
    assert_eq!(read_mreg(&mut f, 10), (0, 0, OK), "a refused write changes nothing");
    assert_eq!(write_mreg(&mut f, 560, 0x1_0000), (1002, FAIL), "bad address and bad value: 1002");
}

#[test]
fn m_register_replies_reuse_the_request_ids_2012_and_2013() {
    let mut f = firmware();
    let r = f.io_frame(0.0, &raw(2013, &[3, 42]));
    let bytes = r.encode();
    assert_eq!((bytes.len(), &bytes[4..8]), (20, &2013i32.to_le_bytes()[..]), "2013 reply: result_code only");
    assert_eq!(
        (&bytes[8..12], &bytes[12..16], &bytes[16..20]),
        (&3i32.to_le_bytes()[..], &[1, 0, 0, 0][..], &[0; 4][..])
    );
    let r = f.io_frame(0.0, &raw(2012, &[3]));
    let bytes = r.encode();
    assert_eq!((bytes.len(), &bytes[4..8]), (24, &2012i32.to_le_bytes()[..]), "2012 reply: value, result_code");
    assert_eq!((&bytes[16..20], &bytes[20..24]), (&42i32.to_le_bytes()[..], &[0; 4][..]));
    assert_eq!(Message::decode(&bytes), Ok(r), "the codec reads the reply back by its size");
    let refused = f.io_frame(0.0, &raw(2012, &[1000])).encode();
    assert_eq!(
        (&bytes[4..8], &refused[12..16], &refused[20..24]),
        (&bytes[4..8], &2i32.to_le_bytes()[..], &1001i32.to_le_bytes()[..])
    );
    // Short frames: INVALID 3001 in the I/O error reply.
    for (ty, words) in [(2012, 0), (2013, 1), (2007, 0), (2009, 1)] {
        let e = f.io_frame(0.0, &raw(ty, &vec![0; words])).encode();
        assert_eq!((&e[4..8], &e[20..24]), (&2002i32.to_le_bytes()[..], &3001i32.to_le_bytes()[..]), "{ty}");
    }
}

// ---------------------------------------------------------------------------------------------
// the controller's I/O calls failing: 1004, 1005

#[test]
fn a_failing_controller_call_answers_1004_or_1005_after_the_address_and_value_checks() {
    let mut f = firmware();
    assert_eq!(write_group(&mut f, 1001, 3), (0, OK));
    f.set_io_api_error(0.0, true);
    assert!(f.io_api_error());
    assert_eq!(read_group(&mut f, 1001), (0, 1004, FAIL));
    assert_eq!(read_mreg(&mut f, 1), (0, 1004, FAIL));
    assert_eq!(io(&mut f, Body::ReadSingleIo(ReadSingleIo { address: 10010 })).reply_code, FAIL);
    assert_eq!(f.io_read(10010, IoAccess::Bit), (0, 1004));
    assert_eq!(write_group(&mut f, 1001, 0), (1005, FAIL));
    assert_eq!(write_mreg(&mut f, 1, 1), (1005, FAIL));
    assert_eq!(f.write_io(10010, 0), 1005);
    let w = io(&mut f, Body::WriteSingleIo(WriteSingleIo { address: 10010, value: 0 }));
    assert_eq!(w.reply_code, FAIL);
    // Refused addresses and values are still named as such.
    assert_eq!(read_group(&mut f, 0), (0, 1001, FAIL));
    assert_eq!(write_group(&mut f, 1, 1), (1002, FAIL));
    assert_eq!(write_group(&mut f, 1001, 256), (1003, FAIL));
    assert_eq!(write_mreg(&mut f, 1, 0x1_0000), (1003, FAIL));
    f.set_io_api_error(0.0, false);
    assert_eq!(read_group(&mut f, 1001), (3, 0, OK), "the failed writes changed nothing");
}

// ---------------------------------------------------------------------------------------------
// the motion port

#[test]
fn group_io_is_also_served_on_the_motion_port_m_registers_are_not() {
    let mut f = firmware();
    match f.motion_frame(0.0, &raw(2009, &[1001, 6])) {
        MotionOutcome::Reply(m) => assert_eq!(m.body, Body::WriteGroupIoReply(WriteGroupIoReply { result_code: 0 })),
        other => panic!("{other:?}"),
    }
    match f.motion_frame(0.0, &raw(2007, &[1001])) {
        MotionOutcome::Reply(m) => {
            assert_eq!(m.body, Body::ReadGroupIoReply(ReadGroupIoReply { value: 6, result_code: 0 }))
        }
        other => panic!("{other:?}"),
    }
    for ty in [2012, 2013] {
        match f.motion_frame(0.0, &raw(ty, &[1, 1])) {
            MotionOutcome::Reply(Message { body: Body::MotionReply(r), .. }) => {
                assert_eq!(
                    (r.robot_id, r.sequence, r.command, r.result, r.subcode),
                    (-1, -1, ty, ResultCode::INVALID, 3003)
                )
            }
            other => panic!("{other:?}"),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// MOTOMAN_SELECT_TOOL (§2.8)

fn select_tool(f: &mut Firmware, group_number: i32, tool_number: i32, sequence: i32) -> MotionReply {
    let request = Message::request(Body::SelectTool(SelectTool { group_number, tool_number, sequence }));
    match f.motion_request(0.0, &request) {
        MotionOutcome::Reply(Message { body: Body::MotionReply(r), reply_code: ReplyCode::Success, .. }) => {
            assert_eq!((r.robot_id, r.sequence, r.command), (group_number, sequence, 2018), "echo (§2.5)");
            r
        }
        other => panic!("expected a MOTION_REPLY, got {other:?}"),
    }
}

fn outcome(r: &MotionReply) -> (ResultCode, i32) {
    (r.result, r.subcode)
}

#[test]
fn select_tool_accepts_groups_below_the_group_count_and_tools_0_to_63_and_remembers_each() {
    let mut f = firmware_with(FirmwareConfig { control_groups: 2, ..config() });
    assert_eq!((f.selected_tool(0), f.selected_tool(1), f.selected_tool(2)), (Some(0), Some(0), None));
    assert_eq!(outcome(&select_tool(&mut f, 0, 63, 0)), (ResultCode::SUCCESS, 0));
    assert_eq!(outcome(&select_tool(&mut f, 1, 5, 7)), (ResultCode::SUCCESS, 0));
    assert_eq!((f.selected_tool(0), f.selected_tool(1)), (Some(63), Some(5)), "per group");
    assert_eq!(outcome(&select_tool(&mut f, 1, 0, 0)), (ResultCode::SUCCESS, 0));
    assert_eq!(f.selected_tool(1), Some(0));
}

#[test]
fn select_tool_names_a_bad_group_3004_before_a_bad_tool_3017_and_keeps_the_tool() {
    let mut f = firmware();
    assert_eq!(outcome(&select_tool(&mut f, 0, 4, 0)), (ResultCode::SUCCESS, 0));
    for group in [1, 2, 4, -1, i32::MIN, i32::MAX] {
        assert_eq!(outcome(&select_tool(&mut f, group, 3, 0)), (ResultCode::INVALID, 3004), "group {group}");
    }
    for tool in [64, 65, -1, i32::MIN, i32::MAX] {
        assert_eq!(outcome(&select_tool(&mut f, 0, tool, 0)), (ResultCode::INVALID, 3017), "tool {tool}");
    }
    assert_eq!(outcome(&select_tool(&mut f, 1, 64, 0)), (ResultCode::INVALID, 3004), "the group first");
    assert_eq!(f.selected_tool(0), Some(4), "refused selections change nothing");
    // uint32 4294967295 from the ROS service is -1 for MotoROS' int: a bad group.
    let r = f.motion_frame(0.0, &raw(2018, &[-1, 3, 0]));
    assert!(matches!(r, MotionOutcome::Reply(Message { body: Body::MotionReply(r), .. }) if r.subcode == 3004));
    // A short SELECT_TOOL is INVALID 3001.
    let r = f.motion_frame(0.0, &raw(2018, &[0, 3]));
    assert!(matches!(r, MotionOutcome::Reply(Message { body: Body::MotionReply(r), .. }) if r.subcode == 3001));
}

#[test]
fn the_group_count_is_validated() {
    for control_groups in [0, 5, usize::MAX] {
        let c = FirmwareConfig { control_groups, ..config() };
        assert_eq!(c.validate(), Err(FirmwareConfigError::ControlGroups { control_groups }));
    }
    assert!(FirmwareConfig { control_groups: 4, ..config() }.validate().is_ok());
    assert_eq!(config().control_groups, 1, "the MotoMINI's YRC1000micro has one group");
}
