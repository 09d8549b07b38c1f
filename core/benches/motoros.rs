//! The TCP route to the controller, on loopback against the emulator (`motoros::emulator::server`,
//! OS-assigned ports on 127.0.0.1 only), with the default MotoMINI firmware
//! (`FirmwareConfig::motomini`, 200 x 4 ms increment queue, 0.18 s transport latency).
//!
//! Run: `motomini_cargo bench --bench motoros` (after `source scripts/env.sh`); about 25 s after
//! the build.
//! Criterion gives means and medians; every figure with a p99 comes from raw per-exchange
//! `Instant` timings in plain loops, printed in the summary at the end.
//!
//! 1. A streamed point's round trip: `TcpMotionLink::exchange` of a JOINT_TRAJ_PT_FULL (send ->
//!    2002 reply) in trajectory mode (START_TRAJ_MODE first). The trajectory: sequence 0 at the
//!    commanded position, then points 4 ms apart (a 0.02 rad raised-cosine swing of joint 1),
//!    in blocks of 180 points (0.72 s of motion, within the 0.8 s queue) restarted with
//!    STOP_MOTION (not counted; timed on its own as the control command round trip), so the
//!    client streams back to back. A second loop streams one endless trajectory past the queue's
//!    capacity and resends BUSY points 5 ms apart as the driver does: BUSY replies count as
//!    round trips, their share is reported.
//! 2. State decode: `Message::decode` of one state cycle (the 148-byte JOINT_FEEDBACK and the
//!    44-byte ROBOT_STATUS frames the emulator pushes) and its CPU share at 40 cycles/s; and the
//!    whole `TcpStateSource::recv` path for 2 s of the server's 25 ms pushes: the receiving
//!    thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`) over wall time.
//! 3. The TCP route's added latency: `Driver::pump` of one streamed point (`joint_command`
//!    before it, not timed), and `Driver::stop_motion` (one STOP_MOTION exchange), over
//!    `SimMotionLink` (in-process, the mock's route) and over `TcpMotionLink` to the emulator,
//!    interleaved in chunks of 100; the difference of the medians.
//!
//! Run without `--bench` (`cargo test --benches`), every loop is cut short (a smoke test).

// A benchmark reads top to bottom as one scenario: the 80-line rule (clippy.toml) is for the
// library, the nodes and the tools.
#![allow(clippy::too_many_lines)]

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime};

use criterion::Criterion;
use motomini_dik::kinematics::{Chain, JointVector};
use motomini_dik::motoros::driver::client::{TcpMotionLink, TcpStateSource};
use motomini_dik::motoros::driver::link::{MotionLink, StateSource};
use motomini_dik::motoros::driver::motoman::{Connector, Driver, DriverConfig, Pump};
use motomini_dik::motoros::driver::trajectory::{Trajectory, TrajectoryPoint};
use motomini_dik::motoros::emulator::firmware::{Firmware, FirmwareConfig};
use motomini_dik::motoros::emulator::server::{Server, ServerConfig};
use motomini_dik::motoros::emulator::sim_link::{Clock, SimMotionLink};
use motomini_dik::motoros::wire::simple_message::{
    valid_fields, Body, Command, JointTrajPtFull, Message, MotionCtrl, MotionReply, ResultCode, WIRE_JOINTS,
};
use motomini_dik::robot::{MOTOMINI_JOINT_NAMES, PAPER_START_Q_RAD};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::thread_cpu_time_ns;

const CONNECT_TIMEOUT: Duration = Duration::from_secs(1);
const REPLY_TIMEOUT: Duration = Duration::from_secs(2);
/// Time between trajectory points (s): one interpolation period.
const DT_S: f64 = 0.004;
/// Last sequence number of a block: 180 x 4 ms = 0.72 s of motion, below the 0.8 s queue
/// (the firmware truncates times to whole ms and makes every segment at least 4 ms long).
const BLOCK_LAST: i32 = 180;
/// The swing of joint 1 (rad) and its period (s): a block's motion ends at rest where it began.
const AMPLITUDE_RAD: f64 = 0.02;
const PERIOD_S: f64 = BLOCK_LAST as f64 * DT_S;
/// The driver's wait before resending a BUSY point (`DriverConfig::busy_retry_s`).
const BUSY_RETRY: Duration = Duration::from_millis(5);
/// State cycles per second (MotoROS pushes every 25 ms).
const STATE_HZ: f64 = 40.0;

// ---------------------------------------------------------------------------------------------
// rig

fn firmware(clock: &Clock) -> Arc<Mutex<Firmware>> {
    let chain = Chain::motomini().expect("bundled URDF");
    let q0 = JointVector::from_row_slice(&PAPER_START_Q_RAD);
    let fw = Firmware::new(FirmwareConfig::motomini(&chain), q0, clock.now_s()).expect("firmware");
    Arc::new(Mutex::new(fw))
}

fn commanded_q(fw: &Mutex<Firmware>) -> JointVector {
    fw.lock().unwrap_or_else(|e| e.into_inner()).plant().commanded_q()
}

/// The emulator on OS-assigned loopback ports; its event lines are kept, not printed.
struct Emulator {
    server: Server,
    fw: Arc<Mutex<Firmware>>,
    events: Arc<Mutex<Vec<String>>>,
}

impl Emulator {
    fn start() -> Emulator {
        let clock = Clock::wall();
        let fw = firmware(&clock);
        let events = Arc::new(Mutex::new(Vec::new()));
        let sink = events.clone();
        let config = ServerConfig {
            address: "127.0.0.1".into(),
            motion_port: 0,
            state_port: 0,
            io_port: 0,
            control_port: None,
            ..ServerConfig::default()
        };
        let server = Server::start_with_events(
            fw.clone(),
            clock,
            &config,
            Arc::new(move |line: &str| {
                let mut e = sink.lock().unwrap_or_else(|p| p.into_inner());
                if e.len() < 1000 {
                    e.push(line.to_string());
                }
            }),
        )
        .expect("the emulator starts on loopback");
        Emulator { server, fw, events }
    }

    fn motion_link(&self) -> TcpMotionLink {
        TcpMotionLink::connect("127.0.0.1", self.server.motion_addr().port(), CONNECT_TIMEOUT, REPLY_TIMEOUT)
            .expect("connects to the motion port")
    }

    /// Stops the server; its error lines (none expected) for the summary.
    fn finish(self) -> Vec<String> {
        self.server.shutdown();
        let events = self.events.lock().unwrap_or_else(|p| p.into_inner());
        events.iter().filter(|l| l.contains("error")).cloned().collect()
    }
}

/// Joint 1's raised-cosine swing at `seq` from `q_start` (`sign` +-1): position and velocity.
fn profile(q_start: &JointVector, sign: f64, seq: i32) -> (JointVector, JointVector) {
    let t = f64::from(seq) * DT_S;
    let w = std::f64::consts::TAU / PERIOD_S;
    let mut q = *q_start;
    let mut qd = JointVector::zeros();
    q[0] += sign * AMPLITUDE_RAD * (1.0 - (w * t).cos()) / 2.0;
    qd[0] = sign * AMPLITUDE_RAD * w / 2.0 * (w * t).sin();
    (q, qd)
}

/// Swing away from the start pose's joint 1, back towards it when past it: no drift.
fn swing_sign(q: &JointVector) -> f64 {
    if q[0] > PAPER_START_Q_RAD[0] {
        -1.0
    } else {
        1.0
    }
}

fn wire(v: &JointVector) -> [f32; WIRE_JOINTS] {
    let mut out = [0f32; WIRE_JOINTS];
    for (o, x) in out.iter_mut().zip(v.iter()) {
        *o = *x as f32;
    }
    out
}

fn point_message(seq: i32, q: &JointVector, qd: &JointVector) -> Message {
    Message::request(Body::JointTrajPtFull(JointTrajPtFull {
        robot_id: 0,
        sequence: seq,
        valid_fields: valid_fields::TIME | valid_fields::POSITION | valid_fields::VELOCITY,
        time_s: (f64::from(seq) * DT_S) as f32,
        positions: wire(q),
        velocities: wire(qd),
        accelerations: [0.0; WIRE_JOINTS],
    }))
}

fn reply_of(m: Message) -> MotionReply {
    match m.body {
        Body::MotionReply(r) => r,
        other => panic!("expected a MOTION_REPLY (2002), got {other:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// 1. streamed points straight on a link

/// Streams the swing over a motion link, one timed exchange at a time.
struct PointStream<L: MotionLink> {
    link: L,
    fw: Arc<Mutex<Firmware>>,
    /// Last sequence of a trajectory before it is restarted (i32::MAX: never).
    block_last: i32,
    /// The next sequence to send; None: a trajectory must be started.
    next_seq: Option<i32>,
    q_start: JointVector,
    sign: f64,
    /// A point answered BUSY, to resend.
    pending: Option<(i32, Message)>,
    busy: u64,
    accepted: u64,
}

impl<L: MotionLink> PointStream<L> {
    fn new(link: L, fw: Arc<Mutex<Firmware>>, block_last: i32) -> PointStream<L> {
        let mut s = PointStream {
            link,
            fw,
            block_last,
            next_seq: None,
            q_start: JointVector::zeros(),
            sign: 1.0,
            pending: None,
            busy: 0,
            accepted: 0,
        };
        let r = s.ctrl(Command::START_TRAJ_MODE);
        assert_eq!(r.result, ResultCode::SUCCESS, "START_TRAJ_MODE: {}", r.describe());
        s
    }

    fn ctrl(&mut self, command: Command) -> MotionReply {
        let m = Message::request(Body::MotionCtrl(MotionCtrl::new(command)));
        reply_of(self.link.exchange(&m).unwrap_or_else(|e| panic!("{command}: {e}")))
    }

    /// STOP_MOTION (the queue emptied, the arm held), then sequence 0 is due at the commanded position.
    fn stop(&mut self) {
        let r = self.ctrl(Command::STOP_MOTION);
        assert_eq!(r.result, ResultCode::SUCCESS, "STOP_MOTION: {}", r.describe());
        self.next_seq = None;
        self.pending = None;
    }

    /// One JOINT_TRAJ_PT_FULL exchange, timed: (round trip, answered BUSY). Restarting a
    /// finished block (STOP_MOTION, reading the commanded position) is not timed.
    fn exchange_point(&mut self) -> (Duration, bool) {
        let (seq, m) = match self.pending {
            Some(p) => p,
            None => {
                if self.next_seq.is_some_and(|s| s > self.block_last) {
                    self.stop();
                }
                if self.next_seq.is_none() {
                    self.q_start = commanded_q(&self.fw);
                    self.sign = swing_sign(&self.q_start);
                    self.next_seq = Some(0);
                }
                let seq = self.next_seq.expect("set above");
                let (q, qd) = profile(&self.q_start, self.sign, seq);
                (seq, point_message(seq, &q, &qd))
            }
        };
        let t0 = Instant::now();
        let reply = self.link.exchange(&m);
        let rt = t0.elapsed();
        let r = reply_of(reply.unwrap_or_else(|e| panic!("point {seq}: {e}")));
        match r.result {
            ResultCode::SUCCESS => {
                self.pending = None;
                self.next_seq = Some(seq + 1);
                self.accepted += 1;
                (rt, false)
            }
            ResultCode::BUSY => {
                self.pending = Some((seq, m));
                self.busy += 1;
                (rt, true)
            }
            _ => panic!("point {seq} refused: {}", r.describe()),
        }
    }

    fn reset_counts(&mut self) {
        self.busy = 0;
        self.accepted = 0;
    }
}

// ---------------------------------------------------------------------------------------------
// 3. the same through the driver

fn one_point(q: &JointVector, qd: &JointVector, t_s: f64) -> Trajectory {
    Trajectory {
        joint_names: MOTOMINI_JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        points: vec![TrajectoryPoint {
            positions: q.iter().copied().collect(),
            velocities: qd.iter().copied().collect(),
            time_from_start_s: t_s,
        }],
    }
}

/// `joint_command` streaming through a [`Driver`]; [`DriverStream::pump_point`] times one pump.
struct DriverStream {
    driver: Driver,
    fw: Arc<Mutex<Firmware>>,
    clock: Clock,
    next_seq: Option<i32>,
    q_start: JointVector,
    sign: f64,
    /// The last pump got BUSY: the driver resends that point, push nothing new.
    resend: bool,
    busy: u64,
    /// When the last point was given to the driver: after 3 s without one its stream is back
    /// to IDLE (PR #215), e.g. while criterion analyses another benchmark.
    last_point: Instant,
}

impl DriverStream {
    fn new(connector: Connector, peer: &str, fw: Arc<Mutex<Firmware>>) -> DriverStream {
        let chain = Chain::motomini().expect("bundled URDF");
        let driver = Driver::new(DriverConfig::motomini(chain.limits().clone()), peer, connector).expect("driver");
        let clock = Clock::wall();
        let (ok, text) = driver.enable(clock.now_s());
        assert!(ok, "{peer}: {text}");
        DriverStream {
            driver,
            fw,
            clock,
            next_seq: None,
            q_start: JointVector::zeros(),
            sign: 1.0,
            resend: false,
            busy: 0,
            last_point: Instant::now(),
        }
    }

    /// A new stream: its zero-velocity start point at the commanded position.
    fn start_stream(&mut self) {
        let now = self.clock.now_s();
        // Always: it also brings the in-process firmware (advanced only by exchanges) up to now,
        // so the commanded position read next is the one sequence 0 is checked against.
        let o = self.driver.stop_motion(now);
        assert!(o.is_accepted(), "stop_motion: {o}");
        self.q_start = commanded_q(&self.fw);
        self.sign = swing_sign(&self.q_start);
        let o = self.driver.joint_command(now, &one_point(&self.q_start, &JointVector::zeros(), 0.0));
        assert!(o.is_accepted(), "stream start: {o}; events {:?}", self.driver.take_events());
        self.next_seq = Some(0);
        self.resend = false;
        self.last_point = Instant::now();
    }

    /// `joint_command` of the next point (not timed), then one `Driver::pump`, timed.
    fn pump_point(&mut self) -> (Duration, bool) {
        if !self.resend {
            let done = self.next_seq.map_or(true, |s| s > BLOCK_LAST);
            // A stream the driver ended or is about to end (3 s without a point) restarts too.
            let stale = self.last_point.elapsed() > Duration::from_secs(2);
            if done || stale || !self.driver.is_streaming() {
                self.start_stream();
            }
            let seq = self.next_seq.expect("set by start_stream");
            if seq > 0 {
                let (q, qd) = profile(&self.q_start, self.sign, seq);
                let o = self.driver.joint_command(self.clock.now_s(), &one_point(&q, &qd, f64::from(seq) * DT_S));
                assert!(o.is_accepted(), "joint_command {seq}: {o}");
                self.last_point = Instant::now();
            }
        }
        let now = self.clock.now_s();
        let t0 = Instant::now();
        let pump = self.driver.pump(now);
        let rt = t0.elapsed();
        match pump {
            Pump::Sent => {
                self.next_seq = self.next_seq.map(|s| s + 1);
                self.resend = false;
                (rt, false)
            }
            Pump::Busy => {
                // The driver resends after busy_retry_s: wait it out (not timed).
                self.busy += 1;
                self.resend = true;
                std::thread::sleep(BUSY_RETRY + Duration::from_millis(1));
                (rt, true)
            }
            other => panic!("pump: {other:?}; events {:?}", self.driver.take_events()),
        }
    }

    fn stop_motion_timed(&mut self) -> Duration {
        let now = self.clock.now_s();
        let t0 = Instant::now();
        let o = self.driver.stop_motion(now);
        let rt = t0.elapsed();
        assert!(o.is_accepted(), "stop_motion: {o}");
        self.next_seq = None;
        rt
    }
}

fn sim_driver() -> DriverStream {
    let clock = Clock::wall();
    let fw = firmware(&clock);
    let (f, c) = (fw.clone(), clock);
    let connector: Connector =
        Box::new(move |_| Ok(Box::new(SimMotionLink::new(f.clone(), c.clone())) as Box<dyn MotionLink>));
    DriverStream::new(connector, "in-process firmware", fw)
}

fn tcp_driver(emu: &Emulator) -> DriverStream {
    let port = emu.server.motion_addr().port();
    let connector: Connector = Box::new(move |connect_timeout| {
        TcpMotionLink::connect("127.0.0.1", port, connect_timeout.min(CONNECT_TIMEOUT), REPLY_TIMEOUT)
            .map(|l| Box::new(l) as Box<dyn MotionLink>)
    });
    DriverStream::new(connector, &format!("127.0.0.1:{port}"), emu.fw.clone())
}

// ---------------------------------------------------------------------------------------------
// measuring

/// CPU time of the calling thread (ns).

#[derive(Clone, Copy, Debug)]
struct Stats {
    n: usize,
    median: Duration,
    p99: Duration,
    max: Duration,
}

fn stats(mut v: Vec<Duration>) -> Stats {
    assert!(!v.is_empty(), "no samples");
    v.sort_unstable();
    let n = v.len();
    let median = if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2 };
    let p99 = v[((n as f64 * 0.99).ceil() as usize).clamp(1, n) - 1];
    Stats { n, median, p99, max: v[n - 1] }
}

fn ms(d: Duration) -> String {
    let x = d.as_secs_f64() * 1e3;
    if x < 0.01 {
        format!("{x:.4} ms")
    } else {
        format!("{x:.3} ms")
    }
}

fn line(s: &Stats) -> String {
    format!("median {}, p99 {}, max {}", ms(s.median), ms(s.p99), ms(s.max))
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "met"
    } else {
        "NOT met"
    }
}

/// Where criterion writes: $CRITERION_HOME, $CARGO_TARGET_DIR/criterion, else the target
/// folder this binary was built in (`<target>/release/deps/motoros-<hash>`), which is what
/// criterion finds through `cargo metadata` under cargo and a stray `./target` without it.
fn criterion_dir() -> Option<PathBuf> {
    if let Some(home) = std::env::var_os("CRITERION_HOME") {
        return Some(PathBuf::from(home));
    }
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        return Some(PathBuf::from(t).join("criterion"));
    }
    Some(std::env::current_exe().ok()?.parent()?.parent()?.parent()?.join("criterion"))
}

/// Criterion's median estimate (ns) of `group/function` from this run, if it wrote one. For
/// the `iter_custom` benchmarks this is the median over samples of each sample's mean.
fn criterion_median_ns(id: &str, since: SystemTime) -> Option<f64> {
    let path = criterion_dir()?.join(id).join("new").join("estimates.json");
    if std::fs::metadata(&path).ok()?.modified().ok()? < since {
        return None;
    }
    let text = std::fs::read_to_string(&path).ok()?;
    // JSON is YAML: serde_yaml (a dependency already) reads it.
    let v: serde_yaml::Value = serde_yaml::from_str(&text).ok()?;
    v.get("median")?.get("point_estimate")?.as_f64()
}

fn criterion_ms(id: &str, since: SystemTime) -> String {
    match criterion_median_ns(id, since) {
        Some(ns) => ms(Duration::from_secs_f64(ns * 1e-9)),
        None => "n/a".into(),
    }
}

fn configure(quick: bool) -> Criterion {
    let mut c = Criterion::default();
    if std::env::var_os("CRITERION_HOME").is_none() && std::env::var_os("CARGO_TARGET_DIR").is_none() {
        if let Some(dir) = criterion_dir() {
            c = c.output_directory(&dir);
        }
    }
    let c = c.configure_from_args();
    if quick {
        c
    } else {
        c.warm_up_time(Duration::from_millis(700)).measurement_time(Duration::from_secs(3)).sample_size(50)
    }
}

fn main() {
    // `cargo bench` passes --bench; without it (cargo test --benches) every loop is a smoke test.
    let quick = !std::env::args().any(|a| a == "--bench");
    let started = SystemTime::now();
    let wall_start = Instant::now();
    let mut c = configure(quick);
    let mut summary: Vec<String> = Vec::new();
    let mut server_errors: Vec<String> = Vec::new();

    // ----- 1. round trip of a streamed point -----
    let emu = Emulator::start();
    let mut stream = PointStream::new(emu.motion_link(), emu.fw.clone(), BLOCK_LAST);
    for _ in 0..if quick { 10 } else { 500 } {
        stream.exchange_point();
    }
    {
        let mut group = c.benchmark_group("motoros_round_trip");
        group.bench_function("joint_traj_pt_full", |b| {
            b.iter_custom(|iters| (0..iters).map(|_| stream.exchange_point().0).sum())
        });
        group.finish();
    }
    let n_hot = if quick { 200 } else { 6000 };
    stream.reset_counts();
    let hot: Vec<Duration> = (0..n_hot).map(|_| stream.exchange_point().0).collect();
    let (hot_busy, hot_total) = (stream.busy, stream.busy + stream.accepted);
    let hot = stats(hot);
    // A control command's round trip: STOP_MOTION (what restarts each block).
    let n_ctrl = if quick { 50 } else { 2000 };
    let ctrl: Vec<Duration> = (0..n_ctrl)
        .map(|_| {
            let t0 = Instant::now();
            stream.stop();
            t0.elapsed()
        })
        .collect();
    let ctrl = stats(ctrl);
    // One endless trajectory past the queue's capacity, BUSY resent after 5 ms as the driver does.
    let mut full = PointStream { block_last: i32::MAX, ..stream };
    full.reset_counts();
    let full_for = Duration::from_secs_f64(if quick { 0.3 } else { 2.5 });
    let t_full = Instant::now();
    let mut full_rt = Vec::new();
    while t_full.elapsed() < full_for {
        let (rt, busy) = full.exchange_point();
        full_rt.push(rt);
        if busy {
            std::thread::sleep(BUSY_RETRY);
        }
    }
    let (full_busy, full_total) = (full.busy, full.busy + full.accepted);
    full.stop();
    let full_stats = stats(full_rt);
    drop(full);
    server_errors.extend(emu.finish());
    let rt_goal = hot.median < Duration::from_micros(200) && hot.p99 < Duration::from_millis(1);
    summary.push(format!(
        "round trip (JOINT_TRAJ_PT_FULL -> 2002, back to back): {} (n = {}, BUSY {:.1} %); criterion median of sample means {} [goal < 0.2 ms median, < 1 ms p99: {}]",
        line(&hot),
        hot.n,
        100.0 * hot_busy as f64 / hot_total.max(1) as f64,
        criterion_ms("motoros_round_trip/joint_traj_pt_full", started),
        verdict(rt_goal),
    ));
    summary.push(format!(
        "round trip, queue full (BUSY resent 5 ms apart): {} (n = {}, BUSY {:.1} %, {} points accepted in {:.1} s)",
        line(&full_stats),
        full_stats.n,
        100.0 * full_busy as f64 / full_total.max(1) as f64,
        full_total - full_busy,
        full_for.as_secs_f64(),
    ));
    summary.push(format!("control command round trip (STOP_MOTION -> 2002): {} (n = {})", line(&ctrl), ctrl.n));

    // ----- 2. state decode -----
    let (fb, st) = {
        let clock = Clock::wall();
        let fw = firmware(&clock);
        let mut fw = fw.lock().unwrap();
        fw.state(clock.now_s()).expect("state")
    };
    let fb_frame = Message::topic(Body::JointFeedback(fb)).encode();
    let st_frame = Message::topic(Body::RobotStatus(st)).encode();
    assert_eq!((fb_frame.len(), st_frame.len()), (148, 44), "JOINT_FEEDBACK and ROBOT_STATUS frame sizes");
    let decode_cycle = |fb: &[u8], st: &[u8]| {
        let a = Message::decode(black_box(fb)).expect("JOINT_FEEDBACK decodes");
        let b = Message::decode(black_box(st)).expect("ROBOT_STATUS decodes");
        black_box((a, b));
    };
    {
        let mut group = c.benchmark_group("motoros_state");
        group.bench_function("decode_cycle", |b| b.iter(|| decode_cycle(&fb_frame, &st_frame)));
        group.finish();
    }
    // Thread CPU time per cycle: median of 7 batches.
    let batch = if quick { 1000 } else { 200_000 };
    let mut per_cycle_ns: Vec<f64> = (0..7)
        .map(|_| {
            let cpu0 = thread_cpu_time_ns();
            for _ in 0..batch {
                decode_cycle(&fb_frame, &st_frame);
            }
            (thread_cpu_time_ns() - cpu0) as f64 / batch as f64
        })
        .collect();
    per_cycle_ns.sort_by(f64::total_cmp);
    let decode_ns = per_cycle_ns[3];
    let decode_share = decode_ns * 1e-9 * STATE_HZ * 100.0;
    summary.push(format!(
        "state decode (JOINT_FEEDBACK 148 B + ROBOT_STATUS 44 B): {:.1} ns CPU per cycle (criterion median {}, wall), x 40 Hz = {:.5} % of one core [goal < 1 %: {}]",
        decode_ns,
        criterion_median_ns("motoros_state/decode_cycle", started).map_or("n/a".into(), |ns| format!("{ns:.1} ns")),
        decode_share,
        verdict(decode_share < 1.0),
    ));
    // The whole TcpStateSource::recv path over loopback.
    let emu = Emulator::start();
    let mut source =
        TcpStateSource::connect("127.0.0.1", emu.server.state_addr().port(), CONNECT_TIMEOUT, REPLY_TIMEOUT)
            .expect("connects to the state port");
    for _ in 0..4 {
        source.recv().expect("state");
    }
    let recv_for = Duration::from_secs_f64(if quick { 0.2 } else { 2.0 });
    let (mut feedbacks, mut statuses) = (0u64, 0u64);
    let cpu0 = thread_cpu_time_ns();
    let t0 = Instant::now();
    while t0.elapsed() < recv_for {
        match source.recv().expect("state") {
            Body::JointFeedback(_) => feedbacks += 1,
            Body::RobotStatus(_) => statuses += 1,
            other => panic!("unexpected state body {other:?}"),
        }
    }
    let (recv_cpu_ns, recv_wall) = (thread_cpu_time_ns() - cpu0, t0.elapsed());
    drop(source);
    server_errors.extend(emu.finish());
    let recv_share = recv_cpu_ns as f64 / recv_wall.as_nanos() as f64 * 100.0;
    summary.push(format!(
        "state recv over TCP (TcpStateSource::recv): {} JOINT_FEEDBACK + {} ROBOT_STATUS in {:.2} s, receiving thread CPU {:.3} ms = {:.4} % of one core ({:.1} µs per cycle) [goal < 1 %: {}]",
        feedbacks,
        statuses,
        recv_wall.as_secs_f64(),
        recv_cpu_ns as f64 * 1e-6,
        recv_share,
        recv_cpu_ns as f64 * 1e-3 / feedbacks.max(1) as f64,
        verdict(recv_share < 1.0),
    ));

    // ----- 3. the TCP route against the in-process mock -----
    let emu = Emulator::start();
    let mut sim = sim_driver();
    let mut tcp = tcp_driver(&emu);
    for _ in 0..if quick { 10 } else { 300 } {
        sim.pump_point();
        tcp.pump_point();
    }
    {
        let mut group = c.benchmark_group("motoros_driver_pump");
        group.bench_function("sim", |b| b.iter_custom(|iters| (0..iters).map(|_| sim.pump_point().0).sum()));
        group.bench_function("tcp", |b| b.iter_custom(|iters| (0..iters).map(|_| tcp.pump_point().0).sum()));
        group.finish();
    }
    let rounds = if quick { 2 } else { 30 };
    let (mut sim_pump, mut tcp_pump) = (Vec::new(), Vec::new());
    sim.busy = 0;
    tcp.busy = 0;
    for _ in 0..rounds {
        sim_pump.extend((0..100).map(|_| sim.pump_point().0));
        tcp_pump.extend((0..100).map(|_| tcp.pump_point().0));
    }
    let (sim_busy, tcp_busy) = (sim.busy, tcp.busy);
    let (mut sim_stop, mut tcp_stop) = (Vec::new(), Vec::new());
    for _ in 0..if quick { 1 } else { 10 } {
        sim_stop.extend((0..100).map(|_| sim.stop_motion_timed()));
        tcp_stop.extend((0..100).map(|_| tcp.stop_motion_timed()));
    }
    drop(tcp);
    drop(sim);
    server_errors.extend(emu.finish());
    let (sim_pump, tcp_pump) = (stats(sim_pump), stats(tcp_pump));
    let (sim_stop, tcp_stop) = (stats(sim_stop), stats(tcp_stop));
    let diff = |a: Duration, b: Duration| (a.as_secs_f64() - b.as_secs_f64()) * 1e3;
    let pump_added = diff(tcp_pump.median, sim_pump.median);
    let stop_added = diff(tcp_stop.median, sim_stop.median);
    summary.push(format!(
        "Driver::pump of one point, in-process (SimMotionLink): {} (n = {}, BUSY {}); criterion median of sample means {}",
        line(&sim_pump),
        sim_pump.n,
        sim_busy,
        criterion_ms("motoros_driver_pump/sim", started),
    ));
    summary.push(format!(
        "Driver::pump of one point, TCP to the emulator: {} (n = {}, BUSY {}); criterion median of sample means {}",
        line(&tcp_pump),
        tcp_pump.n,
        tcp_busy,
        criterion_ms("motoros_driver_pump/tcp", started),
    ));
    summary.push(format!(
        "Driver::stop_motion (STOP_MOTION), in-process: {} / TCP: {} (n = {} each)",
        line(&sim_stop),
        line(&tcp_stop),
        tcp_stop.n,
    ));
    summary.push(format!(
        "added latency of the TCP route (median TCP - median in-process): pump {pump_added:.3} ms, stop_motion {stop_added:.3} ms; p99 difference pump {:.3} ms [goal < 2 ms: {}]",
        diff(tcp_pump.p99, sim_pump.p99),
        verdict(pump_added < 2.0 && stop_added < 2.0),
    ));

    c.final_summary();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!();
    println!(
        "== motoros TCP route summary ({}loopback 127.0.0.1, load average {}, {:.0} s) ==",
        if quick { "SMOKE TEST, short loops; " } else { "" },
        load.split_whitespace().take(3).collect::<Vec<_>>().join(" "),
        wall_start.elapsed().as_secs_f64()
    );
    for l in &summary {
        println!("{l}");
    }
    if !server_errors.is_empty() {
        println!("emulator error lines ({}): {:?}", server_errors.len(), server_errors);
    }
}
