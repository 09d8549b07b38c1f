//! A link's name held inline (no heap), so that a clearance, a collision and a guard's verdict
//! name the link of the arm model they came from (the URDF's link, e.g. the user's gripper)
//! and stay `Copy`.

use std::fmt;

/// Longest link name (bytes) an arm model holds.
pub const LINK_NAME_MAX_BYTES: usize = 47;

/// A link name of at most [`LINK_NAME_MAX_BYTES`] bytes.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct LinkName {
    bytes: [u8; LINK_NAME_MAX_BYTES],
    len: u8,
}

impl LinkName {
    /// `None` when `name` is longer than [`LINK_NAME_MAX_BYTES`].
    pub fn new(name: &str) -> Option<LinkName> {
        if name.len() > LINK_NAME_MAX_BYTES {
            return None;
        }
        let mut bytes = [0; LINK_NAME_MAX_BYTES];
        bytes[..name.len()].copy_from_slice(name.as_bytes());
        Some(LinkName { bytes, len: name.len() as u8 })
    }

    /// The empty name (no link).
    pub const fn empty() -> LinkName {
        LinkName { bytes: [0; LINK_NAME_MAX_BYTES], len: 0 }
    }

    pub fn as_str(&self) -> &str {
        // Built from a &str cut at its own length: always valid UTF-8.
        std::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or_default()
    }
}

impl fmt::Display for LinkName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl fmt::Debug for LinkName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

impl PartialEq<&str> for LinkName {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_long_ones_are_refused() {
        let n = LinkName::new("gripper").unwrap();
        assert_eq!(n.as_str(), "gripper");
        assert_eq!(format!("{n}"), "gripper");
        assert!(LinkName::new(&"x".repeat(LINK_NAME_MAX_BYTES + 1)).is_none());
        assert!(LinkName::new(&"x".repeat(LINK_NAME_MAX_BYTES)).is_some());
    }
}
