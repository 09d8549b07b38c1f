//! Byte-level helpers of the firmware's ports: lenient decoding as MotoROS does it, raw fields
//! read past the end as 0, joint vectors to and from the wire's ten floats.

use crate::kinematics::{JointVector, DOF};
use crate::motoros::wire::simple_message::{
    Body, CommType, Message, HEADER_LEN, MAX_FRAME_LEN, PREFIX_LEN, WIRE_JOINTS,
};

/// Decodes a frame cut to its type's size, with MotoROS' leniency: the length field and the
/// header's comm_type / reply_code are not checked (they are normalised in a copy first).
pub(super) fn decode_lenient(frame: &[u8]) -> Option<Body> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let n = frame.len();
    if !(PREFIX_LEN + HEADER_LEN..=MAX_FRAME_LEN).contains(&n) {
        return None;
    }
    buf[..n].copy_from_slice(frame);
    buf[8..12].copy_from_slice(&(CommType::ServiceRequest as i32).to_le_bytes());
    buf[12..16].copy_from_slice(&0i32.to_le_bytes());
    Message::decode_after_prefix(&buf[PREFIX_LEN..n]).ok().map(|m| m.body)
}

/// The int32 at `offset`, bytes past the end read as 0 (MotoROS zeroes its receive buffer).
pub(super) fn field_i32(bytes: &[u8], offset: usize) -> i32 {
    let mut b = [0u8; 4];
    for (i, x) in b.iter_mut().enumerate() {
        *x = bytes.get(offset + i).copied().unwrap_or(0);
    }
    i32::from_le_bytes(b)
}

pub(super) fn field_f32(bytes: &[u8], offset: usize) -> f32 {
    f32::from_bits(field_i32(bytes, offset) as u32)
}

pub(super) fn to_wire(v: &JointVector) -> [f32; WIRE_JOINTS] {
    let mut out = [0.0f32; WIRE_JOINTS];
    for j in 0..DOF {
        out[j] = v[j] as f32;
    }
    out
}

pub(super) fn from_wire(v: &[f32; WIRE_JOINTS]) -> JointVector {
    JointVector::from_fn(|j, _| f64::from(v[j]))
}
