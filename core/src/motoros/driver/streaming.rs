//! The point-streaming state machine of the PC-side driver (motoman PR #215): IDLE until a
//! valid start point, then streaming; the driver's queue of points the firmware has not taken
//! yet (at most 20), strictly increasing time, and the 3.0 s timeout back to IDLE.
//!
//! The checks that need the robot (start at the current position, firmware codes) are made by
//! [`super::motoman::Driver`]; this module only keeps order and time.

use std::collections::VecDeque;

use super::trajectory::JointPoint;

/// Points the driver queues at most before it stops streaming.
pub const DEFAULT_QUEUE_SIZE: usize = 20;
/// Seconds without a new point (queue empty) after which streaming returns to IDLE.
pub const DEFAULT_TIMEOUT_S: f64 = 3.0;

/// The two states of point streaming.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StreamState {
    /// The next point must be a zero-velocity start point at the current position.
    Idle,
    /// Points are queued and handed to the firmware.
    Streaming,
}

/// Why a streamed point stopped streaming.
#[derive(Clone, Debug, PartialEq)]
pub enum StreamStop {
    /// time_from_start not strictly greater than the previous point's.
    TimeNotIncreasing { previous_s: f64, got_s: f64 },
    /// The driver's queue is full.
    QueueFull { size: usize },
}

impl std::fmt::Display for StreamStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StreamStop::TimeNotIncreasing { previous_s, got_s } => write!(
                f,
                "time_from_start {got_s} s is not greater than the previous point's {previous_s} s; streaming stopped"
            ),
            StreamStop::QueueFull { size } => {
                write!(f, "Point streaming queue has reached max allowed elements ({size}); streaming stopped")
            }
        }
    }
}

/// The streaming state and the driver's point queue.
#[derive(Clone, Debug)]
pub struct PointStreamer {
    state: StreamState,
    queue: VecDeque<JointPoint>,
    queue_size: usize,
    timeout_s: f64,
    /// time_from_start of the last point received (s).
    last_received_s: f64,
    /// The last point received and its index in the stream (the start point 0).
    last_point: Option<(usize, JointPoint)>,
    /// time_from_start of the last point handed to the firmware (s).
    last_sent_s: f64,
    /// Receipt time of the last accepted point (simulated clock, s).
    last_rx_s: f64,
}

impl PointStreamer {
    pub fn new(queue_size: usize, timeout_s: f64) -> PointStreamer {
        PointStreamer {
            state: StreamState::Idle,
            queue: VecDeque::with_capacity(queue_size),
            queue_size,
            timeout_s,
            last_received_s: 0.0,
            last_point: None,
            last_sent_s: 0.0,
            last_rx_s: 0.0,
        }
    }

    pub fn state(&self) -> StreamState {
        self.state
    }
    /// The last point accepted into the stream and its index (the start point 0), while
    /// streaming: where the controller's motion to the next point starts.
    pub fn last_point(&self) -> Option<(usize, JointPoint)> {
        self.last_point.filter(|_| self.state == StreamState::Streaming)
    }

    /// Points waiting in the driver's queue.
    pub fn queued(&self) -> usize {
        self.queue.len()
    }

    /// Enter streaming with an accepted start point (the robot already stands there).
    pub fn start(&mut self, now_s: f64, start: &JointPoint) {
        self.state = StreamState::Streaming;
        self.queue.clear();
        self.last_received_s = start.time_from_start_s;
        self.last_point = Some((0, *start));
        self.last_sent_s = start.time_from_start_s;
        self.last_rx_s = now_s;
    }

    /// Queue one point while streaming. Err: streaming must stop (the queue is then cleared
    /// and the state IDLE).
    pub fn push(&mut self, now_s: f64, point: JointPoint) -> Result<(), StreamStop> {
        debug_assert_eq!(self.state, StreamState::Streaming);
        if point.time_from_start_s <= self.last_received_s {
            let stop =
                StreamStop::TimeNotIncreasing { previous_s: self.last_received_s, got_s: point.time_from_start_s };
            self.stop();
            return Err(stop);
        }
        if self.queue.len() >= self.queue_size {
            self.stop();
            return Err(StreamStop::QueueFull { size: self.queue_size });
        }
        self.last_received_s = point.time_from_start_s;
        self.last_point = self.last_point.map(|(n, _)| (n + 1, point));
        self.last_rx_s = now_s;
        self.queue.push_back(point);
        Ok(())
    }

    /// Hand at most `room` queued points to the firmware: each with its segment duration (s).
    pub fn drain(&mut self, room: usize) -> Vec<(JointPoint, f64)> {
        let n = room.min(self.queue.len());
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            let p = self.queue.pop_front().expect("n <= len");
            out.push((p, p.time_from_start_s - self.last_sent_s));
            self.last_sent_s = p.time_from_start_s;
        }
        out
    }

    /// Back to IDLE when no point came for the timeout and the queue is empty; true if so.
    pub fn check_timeout(&mut self, now_s: f64) -> bool {
        if self.state == StreamState::Streaming && self.queue.is_empty() && now_s - self.last_rx_s >= self.timeout_s {
            self.state = StreamState::Idle;
            return true;
        }
        false
    }

    /// Back to IDLE, queue cleared.
    pub fn stop(&mut self) {
        self.state = StreamState::Idle;
        self.queue.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::JointVector;

    fn p(t: f64) -> JointPoint {
        JointPoint { q: JointVector::repeat(t), qd: JointVector::zeros(), time_from_start_s: t }
    }

    #[test]
    fn durations_follow_time_from_start() {
        let mut s = PointStreamer::new(20, 3.0);
        s.start(0.0, &p(0.0));
        s.push(0.1, p(0.1)).unwrap();
        s.push(0.2, p(0.25)).unwrap();
        let out = s.drain(10);
        assert_eq!(out.len(), 2);
        assert!((out[0].1 - 0.1).abs() < 1e-12 && (out[1].1 - 0.15).abs() < 1e-12);
    }

    #[test]
    fn time_must_strictly_increase() {
        let mut s = PointStreamer::new(20, 3.0);
        s.start(0.0, &p(1.0));
        let e = s.push(0.1, p(1.0)).unwrap_err();
        assert!(matches!(e, StreamStop::TimeNotIncreasing { .. }));
        assert_eq!(s.state(), StreamState::Idle);
    }

    #[test]
    fn the_21st_queued_point_stops_streaming() {
        let mut s = PointStreamer::new(20, 3.0);
        s.start(0.0, &p(0.0));
        for k in 1..=20 {
            s.push(0.0, p(k as f64)).unwrap();
        }
        let e = s.push(0.0, p(21.0)).unwrap_err();
        assert_eq!(e, StreamStop::QueueFull { size: 20 });
        assert!(e.to_string().contains("max allowed elements"));
        assert_eq!((s.state(), s.queued()), (StreamState::Idle, 0));
    }

    #[test]
    fn timeout_only_with_empty_queue() {
        let mut s = PointStreamer::new(20, 3.0);
        s.start(0.0, &p(0.0));
        s.push(1.0, p(1.0)).unwrap();
        assert!(!s.check_timeout(5.0), "queue not empty");
        s.drain(1);
        assert!(!s.check_timeout(3.9));
        assert!(s.check_timeout(4.0));
        assert_eq!(s.state(), StreamState::Idle);
    }
}
