//! # What MotoROS accepts on the I/O port of a YRC1000micro
//!
//! The address and value rules of MotoROS 1.9.12's I/O server (`IoServer.c`
//! `Ros_IoServer_IsValidReadAddress`, `_IsValidWriteAddress`, `_IsValidWriteValue`; the ranges of
//! `IoServer.h` for `YRC1000u`; fact sheet §2.10), defined once: the emulated firmware answers
//! with them (`motoros_sim` and, in-process, `mock_motoman_driver`), and the docs and tests cite
//! them. Pure functions of the request's numbers; nothing here panics.
//!
//! - A single bit's address is checked as it is. A group address `g` stands for the bits
//!   `g * 10 + i`, i = 0..7: it is checked as `g * 10` (in MotoROS' 32-bit unsigned arithmetic,
//!   so it wraps). An M register `n` below 1000000 becomes `1000000 + n` first
//!   ([`mregister_address`]).
//! - Bit and group addresses whose last digit is 8 or 9 are refused (for a group, the last
//!   digit of `g * 10`); M registers are exempt. Then the address must lie in one of the read
//!   ([`READ_RANGES`]) or write ([`WRITE_RANGES`]) ranges; the M registers' read range is
//!   1000000-1000999 and their write range 1000000-1000559.
//! - A written value must be 0 or 1 for a bit, at most 255 for a group and at most 0xFFFF for
//!   an M register.
//! - Codes: a read whose address is refused gets 1001, a write 1002 (the address is checked
//!   before the value), a bad value 1003; 1004 / 1005 are a failed controller call
//!   (`mpReadIO` / `mpWriteIO`) on an accepted request.

use super::simple_message::io_result;

/// The width of one I/O request (MotoROS' `IoAccessSize`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum IoAccess {
    /// READ_SINGLE_IO / WRITE_SINGLE_IO: one bit, value 0 or 1.
    Bit,
    /// READ_GROUP_IO / WRITE_GROUP_IO: 8 bits from `address * 10`, value 0..=255.
    Group,
    /// READ_MREGISTER / WRITE_MREGISTER: one 16-bit M register.
    Register,
}

impl IoAccess {
    /// The largest value a write of this width accepts (`Ros_IoServer_IsValidWriteValue`).
    pub fn max_value(self) -> u32 {
        match self {
            IoAccess::Bit => 1,
            IoAccess::Group => 0xFF,
            IoAccess::Register => 0xFFFF,
        }
    }
}

/// The first M register's address: `n` below it is register `n` (MotoROS adds it).
pub const MREGISTER_BASE: u32 = 1_000_000;

/// YRC1000micro addresses MotoROS reads (§2.10, `IoServer.h`): general inputs, general outputs,
/// external inputs, network inputs, external outputs, network outputs, specific inputs, specific
/// outputs, interface panel, auxiliary relays, control status, pseudo inputs, M registers.
pub const READ_RANGES: [(u32, u32); 13] = [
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
    (MREGISTER_BASE, 1_000_999),
];

/// YRC1000micro addresses MotoROS writes (§2.10): general outputs, network inputs, interface
/// panel, M registers.
pub const WRITE_RANGES: [(u32, u32); 4] = [(10010, 15127), (27010, 29567), (60010, 60647), (MREGISTER_BASE, 1_000_559)];

/// The address an M-register request names: `n + 1000000` for `n` below 1000000, else `n`
/// (`Ros_IoServer_ReadIORegister` / `_WriteIORegister`).
pub fn mregister_address(n: u32) -> u32 {
    if n < MREGISTER_BASE {
        n + MREGISTER_BASE
    } else {
        n
    }
}

/// The address MotoROS checks for a request of `access` naming `address`: a group's first bit
/// (`address * 10`, wrapping as MotoROS' UINT32 does), an M register's [`mregister_address`],
/// a bit's own address.
pub fn checked_address(address: u32, access: IoAccess) -> u32 {
    match access {
        IoAccess::Bit => address,
        IoAccess::Group => address.wrapping_mul(10),
        IoAccess::Register => mregister_address(address),
    }
}

/// The 8/9 rule: a bit or group address (as [`checked_address`] gives it) ending in 8 or 9 is
/// refused; M registers are exempt.
fn last_digit_ok(checked: u32, access: IoAccess) -> bool {
    access == IoAccess::Register || checked % 10 <= 7
}

fn in_ranges(address: u32, ranges: &[(u32, u32)]) -> bool {
    ranges.iter().any(|(lo, hi)| (*lo..=*hi).contains(&address))
}

/// MotoROS reads the request's `address` (a bit's, a group's or an M register's, as the
/// request carries it).
pub fn readable(address: u32, access: IoAccess) -> bool {
    let a = checked_address(address, access);
    last_digit_ok(a, access) && in_ranges(a, &READ_RANGES)
}

/// MotoROS writes the request's `address`.
pub fn writable(address: u32, access: IoAccess) -> bool {
    let a = checked_address(address, access);
    last_digit_ok(a, access) && in_ranges(a, &WRITE_RANGES)
}

/// The result code of a read request before the controller is asked: 0, or 1001 when the
/// address is refused.
pub fn read_check(address: u32, access: IoAccess) -> i32 {
    if readable(address, access) {
        io_result::OK
    } else {
        io_result::READ_ADDRESS
    }
}

/// The result code of a write request before the controller is asked: 1002 for a refused
/// address (checked first), 1003 for a value above [`IoAccess::max_value`], else 0.
pub fn write_check(address: u32, value: u32, access: IoAccess) -> i32 {
    if !writable(address, access) {
        io_result::WRITE_ADDRESS
    } else if value > access.max_value() {
        io_result::VALUE
    } else {
        io_result::OK
    }
}

/// The bit addresses a group address stands for: `address * 10 + i`, i = 0..7 (wrapping).
pub fn group_bits(address: u32) -> [u32; 8] {
    let first = checked_address(address, IoAccess::Group);
    std::array::from_fn(|i| first.wrapping_add(i as u32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_are_checked_at_their_first_bit_and_registers_get_the_base_added() {
        assert_eq!(checked_address(1001, IoAccess::Group), 10010);
        assert_eq!(group_bits(1001), [10010, 10011, 10012, 10013, 10014, 10015, 10016, 10017]);
        assert_eq!(checked_address(5, IoAccess::Register), 1_000_005);
        assert_eq!(checked_address(1_000_005, IoAccess::Register), 1_000_005);
        assert_eq!(checked_address(u32::MAX, IoAccess::Register), u32::MAX);
        assert_eq!(checked_address(u32::MAX, IoAccess::Group), u32::MAX.wrapping_mul(10), "wraps, no panic");
    }

    #[test]
    fn bits_ending_in_8_or_9_are_refused_registers_are_not() {
        assert!(readable(10017, IoAccess::Bit));
        assert!(!readable(10018, IoAccess::Bit));
        assert!(!writable(10019, IoAccess::Bit));
        assert!(readable(8, IoAccess::Register), "M008 -> 1000008");
        assert!(writable(1_000_009, IoAccess::Register));
        assert!(!readable(1_000_008, IoAccess::Bit), "the same address as a bit");
    }

    #[test]
    fn value_bounds_per_width() {
        assert_eq!(write_check(10010, 1, IoAccess::Bit), 0);
        assert_eq!(write_check(10010, 2, IoAccess::Bit), io_result::VALUE);
        assert_eq!(write_check(1001, 255, IoAccess::Group), 0);
        assert_eq!(write_check(1001, 256, IoAccess::Group), io_result::VALUE);
        assert_eq!(write_check(0, 0xFFFF, IoAccess::Register), 0);
        assert_eq!(write_check(0, 0x1_0000, IoAccess::Register), io_result::VALUE);
        assert_eq!(write_check(560, 0x1_0000, IoAccess::Register), io_result::WRITE_ADDRESS, "address first");
    }
}
