//! Trajectory points (§4.2, §4.4): JOINT_TRAJ_PT_FULL and JOINT_TRAJ_PT_FULL_EX, their checks in
//! MotoROS' order, BUSY while a point is pending, and the decomposition into the plant's queue.

use super::wire::{field_f32, field_i32, from_wire};
use super::Firmware;
use crate::kinematics::{JointVector, DOF};
use crate::motoros::wire::motion_rules;
use crate::motoros::wire::simple_message::{
    invalid, msg_type, valid_fields, JointTrajPtFull, MotionReply, ResultCode, HEADER_LEN, MAX_TRAJECTORY_TIME_S,
    PREFIX_LEN,
};

/// One trajectory point as MotoROS keeps it (`JointMotionData`): time in whole ms (§4.2 5.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct MotionPoint {
    pub(super) time_ms: i32,
    pub(super) q: JointVector,
    pub(super) qd: JointVector,
}

impl Firmware {
    /// JOINT_TRAJ_PT_FULL, §4.2 in order; (result, subcode).
    pub(super) fn traj_point(&mut self, p: &JointTrajPtFull) -> (ResultCode, i32) {
        use ResultCode as R;
        if let Some(sub) = self.not_ready_subcode() {
            return (R::NOT_READY, sub);
        }
        if p.robot_id != 0 {
            return (R::INVALID, invalid::GROUPNO);
        }
        let needed = valid_fields::TIME | valid_fields::POSITION | valid_fields::VELOCITY;
        if p.valid_fields & needed != needed {
            return (R::INVALID, invalid::DATA_INSUFFICIENT);
        }
        self.traj_point_checked(p, true)
    }

    /// From §4.2 step 4 on: the time limit (message 14 only, `check_time`), then by sequence.
    fn traj_point_checked(&mut self, p: &JointTrajPtFull, check_time: bool) -> (ResultCode, i32) {
        use ResultCode as R;
        if check_time && !below(f64::from(p.time_s), f64::from(MAX_TRAJECTORY_TIME_S)) {
            return (R::INVALID, invalid::DATA_TIME);
        }
        let point = MotionPoint {
            // (int)(time * 1000) in float arithmetic, truncated (§4.2 5.2): the driver's rule too.
            time_ms: motion_rules::time_ms(p.time_s),
            q: from_wire(&p.positions),
            qd: from_wire(&p.velocities),
        };
        match p.sequence {
            0 => {
                self.note_first_point();
                self.init_point(point)
            }
            s if s > 0 => self.add_point(point),
            _ => (R::INVALID, invalid::SEQUENCE),
        }
    }

    /// Sequence 0: checked axis by axis against the commanded position (3011) and the max
    /// speed (3013); becomes the start state; no motion, no BUSY check (§4.2).
    fn init_point(&mut self, point: MotionPoint) -> (ResultCode, i32) {
        let cmd = self.plant.commanded_q();
        for j in 0..DOF {
            if exceeds((point.q[j] - cmd[j]).abs(), self.config.start_tolerance_rad[j]) {
                return (ResultCode::INVALID, invalid::DATA_START_POS);
            }
            if exceeds(point.qd[j].abs(), self.config.max_speed_rad_s[j]) {
                return (ResultCode::INVALID, invalid::DATA_SPEED);
            }
        }
        self.last_point = Some(point);
        self.plant.start_trajectory();
        (ResultCode::SUCCESS, 0)
    }

    /// Sequence > 0: BUSY while the previous point is pending, 3013, then decomposed: a
    /// segment from the last point reached, lasting the time difference, played from the next
    /// interpolation tick (the dead time comes after the queue, [`super::super::servo`]). A time at or before the last point's gives no motion (and
    /// leaves the last point as it was) but SUCCESS (§4.2, `Ros_MotionServer_JointTrajDataToIncQueue`).
    fn add_point(&mut self, point: MotionPoint) -> (ResultCode, i32) {
        if self.pending {
            return (ResultCode::BUSY, 0);
        }
        for j in 0..DOF {
            if exceeds(point.qd[j].abs(), self.config.max_speed_rad_s[j]) {
                return (ResultCode::INVALID, invalid::DATA_SPEED);
            }
        }
        if point.q.iter().any(|x| !x.is_finite()) {
            return (ResultCode::INVALID, invalid::DATA_POSITION);
        }
        let from = self.last_point.unwrap_or(MotionPoint {
            time_ms: 0,
            q: self.plant.commanded_q(),
            qd: JointVector::zeros(),
        });
        if point.time_ms > from.time_ms {
            let duration_s = f64::from(point.time_ms - from.time_ms) / 1000.0;
            self.plant.push(point.q, point.qd, duration_s, self.t_s);
            self.last_point = Some(point);
            self.pending = true;
            self.update_pending();
        }
        (ResultCode::SUCCESS, 0)
    }

    /// JOINT_TRAJ_PT_FULL_EX (2016) on a single-group controller (§2.6): group block 0 is handled
    /// as a JOINT_TRAJ_PT_FULL (no 3016 check); the reply's groupNo is that of the last block.
    pub(super) fn traj_point_ex(&mut self, frame: &[u8]) -> MotionReply {
        let body = &frame[PREFIX_LEN + HEADER_LEN..];
        let groups = field_i32(body, 0);
        let sequence = field_i32(body, 4);
        let reply =
            |g: i32, r: ResultCode, s: i32| MotionReply::new(g, sequence, msg_type::JOINT_TRAJ_PT_FULL_EX, r, s);
        let n = usize::try_from(groups).unwrap_or(0).min(4);
        if n == 0 {
            // No reply is built: the stale buffer would go out; answer INVALID 3004 instead.
            return reply(-1, ResultCode::INVALID, invalid::GROUPNO);
        }
        let block = |k: usize| {
            let b = body.get(8 + 132 * k..8 + 132 * (k + 1)).unwrap_or(&[]);
            JointTrajPtFull {
                robot_id: field_i32(b, 0),
                sequence,
                valid_fields: field_i32(b, 4),
                time_s: field_f32(b, 8),
                positions: std::array::from_fn(|i| field_f32(b, 12 + 4 * i)),
                velocities: std::array::from_fn(|i| field_f32(b, 52 + 4 * i)),
                accelerations: std::array::from_fn(|i| field_f32(b, 92 + 4 * i)),
            }
        };
        if let Some(sub) = self.not_ready_subcode() {
            return reply(block(n - 1).robot_id, ResultCode::NOT_READY, sub);
        }
        let needed = valid_fields::TIME | valid_fields::POSITION | valid_fields::VELOCITY;
        for k in 0..n {
            let b = block(k);
            if b.robot_id != 0 {
                return reply(b.robot_id, ResultCode::INVALID, invalid::GROUPNO);
            }
            if self.pending {
                return reply(b.robot_id, ResultCode::BUSY, 0);
            }
            if b.valid_fields & needed != needed {
                return reply(b.robot_id, ResultCode::INVALID, invalid::DATA_INSUFFICIENT);
            }
        }
        // Every block names group 0 (checked above): the single group gets block 0's point.
        let (r, sub) = self.traj_point_checked(&block(0), false);
        reply(0, r, sub)
    }
}

/// `x > limit`, and true for a NaN `x` (a NaN is never within a limit).
fn exceeds(x: f64, limit: f64) -> bool {
    use std::cmp::Ordering::{Equal, Less};
    !matches!(x.partial_cmp(&limit), Some(Less | Equal))
}

/// `x < limit`, and false for a NaN `x`.
fn below(x: f64, limit: f64) -> bool {
    x.partial_cmp(&limit) == Some(std::cmp::Ordering::Less)
}
