//! The TCP side of the MotoROS emulation, over real loopback sockets (ports 0, 127.0.0.1 only):
//! `motoros::emulator::server` (the emulated YRC1000micro) against `motoros::driver::client` (the PC side) and
//! raw sockets. Fact sheet: `/work/shared/motoros-simple-message.md` (§n). Every wait is
//! bounded by a deadline.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use motomini_dik::kinematics::{Chain, JointVector};
use motomini_dik::motoros::driver::client::{TcpMotionLink, TcpStateSource};
use motomini_dik::motoros::driver::link::{LinkError, MotionLink, StateSource};
use motomini_dik::motoros::emulator::firmware::{Firmware, FirmwareConfig, MOTION_SLOT_HOLD_S, QUEUE_INCREMENTS};
use motomini_dik::motoros::emulator::server::{Server, ServerConfig};
use motomini_dik::motoros::emulator::sim_link::Clock;
use motomini_dik::motoros::wire::simple_message::{
    msg_type, valid_fields, Body, CodecError, Command, JointTrajPtFull, Message, MotionCtrl, MotionReply, ReadGroupIo,
    ReadGroupIoReply, ReadMRegister, ReadMRegisterReply, ReadSingleIo, ReplyCode, ResultCode, SelectTool, WriteGroupIo,
    WriteGroupIoReply, WriteMRegister, WriteMRegisterReply, WriteSingleIo, MAX_FRAME_LEN, WIRE_JOINTS,
};
use motomini_dik::robot::PAPER_START_Q_RAD;

const CONNECT_TIMEOUT: Duration = Duration::from_secs(1);
const REPLY_TIMEOUT: Duration = Duration::from_secs(2);

/// A running emulator on OS-assigned loopback ports, and its firmware.
struct Rig {
    server: Server,
    fw: Arc<Mutex<Firmware>>,
}

/// Firmware with a short transport latency (0.02 s) and a small queue (`queue_increments` x 4 ms),
/// so flow control (BUSY) shows within a short trajectory.
fn rig_with_queue(queue_increments: usize) -> Rig {
    let chain = Chain::motomini().expect("bundled URDF");
    let mut config = FirmwareConfig::motomini(&chain);
    config.plant.transport_latency_s = 0.02;
    config.queue_increments = queue_increments;
    let clock = Clock::wall();
    let fw = Firmware::new(config, JointVector::from_row_slice(&PAPER_START_Q_RAD), clock.now_s()).expect("firmware");
    let fw = Arc::new(Mutex::new(fw));
    let config =
        ServerConfig { motion_port: 0, state_port: 0, io_port: 0, control_port: Some(0), ..ServerConfig::default() };
    let server = Server::start(fw.clone(), clock, &config).expect("server starts on loopback");
    Rig { server, fw }
}

fn rig() -> Rig {
    rig_with_queue(200)
}

fn motion_link(addr: SocketAddr) -> TcpMotionLink {
    TcpMotionLink::connect("127.0.0.1", addr.port(), CONNECT_TIMEOUT, REPLY_TIMEOUT).expect("connects")
}

fn reply_of(m: &Message) -> MotionReply {
    match m.body {
        Body::MotionReply(r) => r,
        other => panic!("expected a MOTION_REPLY, got {other:?}"),
    }
}

fn ctrl(link: &mut dyn MotionLink, command: Command) -> MotionReply {
    let reply = link.exchange(&Message::request(Body::MotionCtrl(MotionCtrl::new(command)))).expect("reply");
    assert_eq!(reply.comm_type as i32, 3, "motion replies are SERVICE_REPLY (§1.4)");
    reply_of(&reply)
}

fn wire(q: &JointVector) -> [f32; WIRE_JOINTS] {
    let mut out = [0.0f32; WIRE_JOINTS];
    for (o, x) in out.iter_mut().zip(q.iter()) {
        *o = *x as f32;
    }
    out
}

fn point(sequence: i32, time_s: f64, q: &JointVector, qd: &JointVector) -> Message {
    Message::request(Body::JointTrajPtFull(JointTrajPtFull {
        robot_id: 0,
        sequence,
        valid_fields: valid_fields::TIME | valid_fields::POSITION | valid_fields::VELOCITY,
        time_s: time_s as f32,
        positions: wire(q),
        velocities: wire(qd),
        accelerations: [0.0; WIRE_JOINTS],
    }))
}

/// Sends `m` until it is not BUSY (5 ms apart, as the driver, §4.5) or the deadline; the
/// final reply and the number of BUSY replies.
fn send_until_accepted(link: &mut dyn MotionLink, m: &Message, deadline: Instant) -> (MotionReply, usize) {
    let mut busy = 0;
    loop {
        let r = reply_of(&link.exchange(m).expect("reply"));
        if r.result != ResultCode::BUSY {
            return (r, busy);
        }
        busy += 1;
        assert!(Instant::now() < deadline, "still BUSY after {busy} resends");
        thread::sleep(Duration::from_millis(5));
    }
}

/// A smooth move of joint 0 by `amplitude_rad` over `duration_s`: (time, q, qd) every `dt_s`,
/// from t = 0 (the start, at rest) to the end (at rest).
fn raised_cosine(amplitude_rad: f64, duration_s: f64, dt_s: f64) -> Vec<(f64, JointVector, JointVector)> {
    let q0 = JointVector::from_row_slice(&PAPER_START_Q_RAD);
    let n = (duration_s / dt_s).round() as usize;
    (0..=n)
        .map(|i| {
            let t = duration_s * i as f64 / n as f64;
            let phase = std::f64::consts::PI * t / duration_s;
            let mut q = q0;
            let mut qd = JointVector::zeros();
            q[0] += amplitude_rad * (1.0 - phase.cos()) / 2.0;
            qd[0] = amplitude_rad * std::f64::consts::PI / (2.0 * duration_s) * phase.sin();
            (t, q, qd)
        })
        .collect()
}

/// Streams `points` (sequence 0 first); total BUSY replies.
fn stream(link: &mut dyn MotionLink, points: &[(f64, JointVector, JointVector)], deadline: Instant) -> usize {
    let mut busy_total = 0;
    for (seq, (t, q, qd)) in points.iter().enumerate() {
        let (r, busy) = send_until_accepted(link, &point(seq as i32, *t, q, qd), deadline);
        assert_eq!(r.result, ResultCode::SUCCESS, "point {seq}: {}", r.describe());
        assert_eq!(r.sequence, seq as i32, "1.9.12 echoes the sequence (§2.5)");
        busy_total += busy;
    }
    busy_total
}

/// One control-port command and its reply line.
fn control(addr: SocketAddr, line: &str) -> String {
    let stream = TcpStream::connect_timeout(&addr, CONNECT_TIMEOUT).expect("control port");
    stream.set_read_timeout(Some(REPLY_TIMEOUT)).unwrap();
    (&stream).write_all(format!("{line}\n").as_bytes()).unwrap();
    let mut reply = String::new();
    BufReader::new(&stream).read_line(&mut reply).expect("a reply line");
    reply.trim_end().to_string()
}

fn enable(link: &mut dyn MotionLink) {
    let r = ctrl(link, Command::START_TRAJ_MODE);
    assert_eq!(r.result, ResultCode::SUCCESS, "START_TRAJ_MODE: {}", r.describe());
}

/// Reads one whole frame from a raw socket (prefix, then `length` bytes).
fn read_raw_frame(s: &mut TcpStream) -> Vec<u8> {
    let mut prefix = [0u8; 4];
    s.read_exact(&mut prefix).expect("a frame prefix");
    let length = i32::from_le_bytes(prefix) as usize;
    assert!(length >= 12 && length + 4 < MAX_FRAME_LEN, "length {length}");
    let mut frame = prefix.to_vec();
    frame.resize(4 + length, 0);
    s.read_exact(&mut frame[4..]).expect("the frame");
    frame
}

#[test]
fn start_traj_mode_then_a_streamed_trajectory_with_busy_resends_moves_the_arm() {
    // 25 increments = 0.1 s of queue: a 0.6 s move in 0.05 s points must meet BUSY (§4.4).
    let rig = rig_with_queue(25);
    let mut link = motion_link(rig.server.motion_addr());
    assert_eq!(ctrl(&mut link, Command::CHECK_MOTION_READY).result, ResultCode::FAILURE, "servos off at start");
    enable(&mut link);
    assert_eq!(ctrl(&mut link, Command::CHECK_MOTION_READY).result, ResultCode::SUCCESS);

    let points = raised_cosine(0.05, 0.6, 0.05);
    let target = points.last().unwrap().1;
    let busy = stream(&mut link, &points, Instant::now() + Duration::from_secs(3));
    assert!(busy > 0, "a 0.6 s trajectory into a 0.1 s queue gets BUSY at least once");

    // The state port shows the arm arriving and coming to rest (§4.7: position and in_motion).
    let state = rig.server.state_addr();
    let mut source = TcpStateSource::connect("127.0.0.1", state.port(), CONNECT_TIMEOUT, REPLY_TIMEOUT).unwrap();
    let deadline = Instant::now() + Duration::from_secs(3);
    let mut last_q0 = f64::NAN;
    loop {
        assert!(Instant::now() < deadline, "the arm did not arrive: q0 = {last_q0}, target {}", target[0]);
        match source.recv().expect("state") {
            Body::JointFeedback(f) => last_q0 = f64::from(f.positions[0]),
            Body::RobotStatus(s) => {
                if s.in_motion == 0 && (last_q0 - target[0]).abs() < 1e-4 {
                    assert_eq!(s.drives_powered, 1);
                    assert_eq!(s.motion_possible, 1);
                    break;
                }
            }
            other => panic!("unexpected state body {other:?}"),
        }
    }
    assert!((rig.fw.lock().unwrap().plant().q()[0] - target[0]).abs() < 1e-4);
    rig.server.shutdown();
}

#[test]
fn state_port_pushes_feedback_then_status_every_25_ms() {
    let rig = rig();
    let mut raw = TcpStream::connect_timeout(&rig.server.state_addr(), CONNECT_TIMEOUT).unwrap();
    raw.set_read_timeout(Some(REPLY_TIMEOUT)).unwrap();
    let started = Instant::now();
    let cycles = 12;
    let mut feedback_times = Vec::new();
    for _ in 0..cycles {
        let f = read_raw_frame(&mut raw);
        feedback_times.push(Instant::now());
        assert_eq!(f.len(), 148, "JOINT_FEEDBACK frame (§4.8)");
        let m = Message::decode(&f).unwrap();
        assert_eq!((m.msg_type(), m.comm_type as i32, m.reply_code as i32), (msg_type::JOINT_FEEDBACK, 1, 0));
        let Body::JointFeedback(fb) = m.body else { unreachable!() };
        assert_eq!((fb.robot_id, fb.valid_fields, fb.time_s), (0, 6, 0.0), "§2.3");
        assert!((f64::from(fb.positions[1]) - PAPER_START_Q_RAD[1]).abs() < 1e-6);
        let s = read_raw_frame(&mut raw);
        assert_eq!(s.len(), 44, "ROBOT_STATUS frame (§4.8)");
        let m = Message::decode(&s).unwrap();
        assert_eq!((m.msg_type(), m.comm_type as i32), (msg_type::ROBOT_STATUS, 1));
        let Body::RobotStatus(st) = m.body else { unreachable!() };
        assert_eq!((st.drives_powered, st.mode, st.motion_possible), (0, 2, 0), "servos off, AUTO, not ready");
    }
    let span_s = (feedback_times[cycles - 1] - feedback_times[0]).as_secs_f64();
    let period_s = span_s / (cycles - 1) as f64;
    assert!((0.018..=0.045).contains(&period_s), "state period {period_s} s, 0.025 expected");
    assert!(started.elapsed() < Duration::from_secs(2));

    // TcpStateSource gives the same stream as bodies, 15 then 13.
    let mut source =
        TcpStateSource::connect("127.0.0.1", rig.server.state_addr().port(), CONNECT_TIMEOUT, REPLY_TIMEOUT).unwrap();
    for _ in 0..3 {
        assert!(matches!(source.recv().unwrap(), Body::JointFeedback(_)));
        assert!(matches!(source.recv().unwrap(), Body::RobotStatus(_)));
    }
    rig.server.shutdown();
}

/// The motion port's 2002 answer to a recv that is no whole message of a known type (§2.5):
/// INVALID with `subcode`, groupNo -1, sequence -1.
fn expect_invalid(raw: &mut TcpStream, subcode: i32, what: &str) -> MotionReply {
    let f = read_raw_frame(raw);
    let r = reply_of(&Message::decode(&f).unwrap_or_else(|e| panic!("{what}: reply does not decode: {e}")));
    assert_eq!((r.result, r.subcode), (ResultCode::INVALID, subcode), "{what}: {}", r.describe());
    assert_eq!((r.robot_id, r.sequence), (-1, -1), "{what}: §2.5 for a short or unknown message");
    r
}

#[test]
fn with_an_external_axis_each_state_cycle_is_a_feedback_per_group_then_the_ex_then_the_status() {
    let chain = Chain::motomini().expect("bundled URDF");
    let config = FirmwareConfig { control_groups: 2, external_axis_m: 1.2, ..FirmwareConfig::motomini(&chain) };
    let clock = Clock::wall();
    let fw = Firmware::new(config, JointVector::from_row_slice(&PAPER_START_Q_RAD), clock.now_s()).expect("firmware");
    let ports =
        ServerConfig { motion_port: 0, state_port: 0, io_port: 0, control_port: None, ..ServerConfig::default() };
    let server = Server::start(Arc::new(Mutex::new(fw)), clock, &ports).expect("server starts on loopback");
    let mut raw = TcpStream::connect_timeout(&server.state_addr(), CONNECT_TIMEOUT).unwrap();
    raw.set_read_timeout(Some(REPLY_TIMEOUT)).unwrap();
    // StateServer.c ~132-175: 15 group 0, 15 group 1, 2017, 13; frames 148, 148, 548, 44.
    for _ in 0..3 {
        let frames: Vec<Vec<u8>> = (0..4).map(|_| read_raw_frame(&mut raw)).collect();
        assert_eq!(frames.iter().map(Vec::len).collect::<Vec<_>>(), [148, 148, 548, 44]);
        let bodies: Vec<Body> = frames.iter().map(|f| Message::decode(f).unwrap().body).collect();
        let (Body::JointFeedback(arm), Body::JointFeedback(axis), Body::JointFeedbackEx(ex), Body::RobotStatus(_)) =
            (bodies[0], bodies[1], bodies[2], bodies[3])
        else {
            panic!("cycle {bodies:?}")
        };
        assert_eq!((arm.robot_id, axis.robot_id, axis.positions[0]), (0, 1, 1.2));
        assert!((f64::from(arm.positions[1]) - PAPER_START_Q_RAD[1]).abs() < 1e-6);
        assert_eq!((ex.groups_number, ex.groups[0].robot_id, ex.groups[1]), (2, 0, axis));
    }
    // TcpStateSource passes JOINT_FEEDBACK_EX on, in order.
    let mut source =
        TcpStateSource::connect("127.0.0.1", server.state_addr().port(), CONNECT_TIMEOUT, REPLY_TIMEOUT).unwrap();
    let mut kinds = Vec::new();
    while kinds.len() < 12 {
        kinds.push(source.recv().unwrap().msg_type());
    }
    let start = kinds.iter().position(|t| *t == msg_type::ROBOT_STATUS).unwrap() + 1;
    assert_eq!(kinds[start..start + 4], [15, 15, 2017, 13], "{kinds:?}");
    server.shutdown();
}

#[test]
fn garbage_and_short_frames_get_invalid_3001_or_3003_and_the_server_keeps_serving() {
    let rig = rig();
    let mut raw = TcpStream::connect_timeout(&rig.server.motion_addr(), CONNECT_TIMEOUT).unwrap();
    raw.set_nodelay(true).unwrap();
    raw.set_read_timeout(Some(REPLY_TIMEOUT)).unwrap();

    // Text: 34 bytes, sized by its "msg_type" (bytes 4..8, "o, c"): unknown, 3003 (the length
    // field is never read, MotionServer.c ~352-358).
    raw.write_all(b"hello, controller! are you there?\n").unwrap();
    let r = expect_invalid(&mut raw, 3003, "text");
    assert_eq!(r.command, i32::from_le_bytes(*b"o, c"), "the received type echoed");
    // Fewer than the 16 bytes of prefix and header: 3001 (~401-404).
    raw.write_all(&[3, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8]).unwrap();
    expect_invalid(&mut raw, 3001, "12 bytes");
    raw.write_all(&(-20i32).to_le_bytes()).unwrap();
    expect_invalid(&mut raw, 3001, "4 bytes");
    // A MOTION_CTRL whose body is 20 bytes instead of 52 (§1.2: fewer bytes -> 3001).
    let mut short = Message::request(Body::MotionCtrl(MotionCtrl::new(Command::CHECK_MOTION_READY))).encode();
    short.truncate(16 + 20);
    short[..4].copy_from_slice(&(12i32 + 20).to_le_bytes());
    raw.write_all(&short).unwrap();
    expect_invalid(&mut raw, 3001, "short MOTION_CTRL");

    // Still serving, in step: a proper request gets its proper reply, on the same socket ...
    raw.write_all(&Message::request(Body::MotionCtrl(MotionCtrl::new(Command::CHECK_MOTION_READY))).encode()).unwrap();
    let r = reply_of(&Message::decode(&read_raw_frame(&mut raw)).unwrap());
    assert_eq!((r.result, r.subcode, r.command), (ResultCode::FAILURE, 5006, 200101), "servo off: {}", r.describe());
    // ... and garbage on the I/O port gets its error reply (2002, result 3 at offset 0, §2.10).
    let mut io = TcpStream::connect_timeout(&rig.server.io_addr(), CONNECT_TIMEOUT).unwrap();
    io.set_read_timeout(Some(REPLY_TIMEOUT)).unwrap();
    io.write_all(b"\xff\xff\xff\xffgarbage").unwrap();
    let r = reply_of(&Message::decode(&read_raw_frame(&mut io)).unwrap());
    assert_eq!((r.robot_id, r.sequence), (3, 3001));
    rig.server.shutdown();
}

/// MotoROS takes each recv() as one whole message (MotionServer.c ~328-404): a frame split over
/// two writes with a pause between them is two messages, its head answered 3001 at once (no
/// waiting for the rest) and its tail judged by what its bytes 4..8 say; the connection stays
/// open and in step. The same on the I/O port (IoServer.c ~237-311).
#[test]
fn a_frame_split_over_two_writes_with_a_pause_gets_motoros_replies_for_each_piece() {
    let rig = rig();
    let mut raw = TcpStream::connect_timeout(&rig.server.motion_addr(), CONNECT_TIMEOUT).unwrap();
    raw.set_nodelay(true).unwrap();
    raw.set_read_timeout(Some(REPLY_TIMEOUT)).unwrap();
    let frame = Message::request(Body::MotionCtrl(MotionCtrl::new(Command::CHECK_MOTION_READY))).encode();
    assert_eq!(frame.len(), 68);
    let t0 = Instant::now();
    raw.write_all(&frame[..30]).unwrap();
    // The head's reply comes before the tail is sent.
    let r = expect_invalid(&mut raw, 3001, "the head, 30 of 68 bytes");
    assert_eq!(r.command, msg_type::MOTION_CTRL, "its type is known: too short");
    assert!(t0.elapsed() < Duration::from_millis(300), "answered at once, not after a wait: {:?}", t0.elapsed());
    thread::sleep(Duration::from_millis(100));
    // The tail, 38 bytes: its "msg_type" is the MOTION_CTRL body's data[1] (0): unknown, 3003.
    raw.write_all(&frame[30..]).unwrap();
    let r = expect_invalid(&mut raw, 3003, "the tail, 38 bytes");
    assert_eq!(r.command, 0);
    // A tail under 16 bytes: 3001.
    let ping = Message::request(Body::Ping).encode();
    raw.write_all(&frame[..60]).unwrap();
    expect_invalid(&mut raw, 3001, "60 of 68 bytes");
    thread::sleep(Duration::from_millis(50));
    raw.write_all(&frame[60..]).unwrap();
    expect_invalid(&mut raw, 3001, "the last 8 bytes");
    // In step: two whole messages in one write are two messages, two replies in order.
    let mut two = ping.clone();
    two.extend_from_slice(&frame);
    raw.write_all(&two).unwrap();
    let first = Message::decode(&read_raw_frame(&mut raw)).unwrap();
    assert_eq!(first.body, Body::Ping);
    let r = reply_of(&Message::decode(&read_raw_frame(&mut raw)).unwrap());
    assert_eq!((r.result, r.subcode, r.command), (ResultCode::FAILURE, 5006, 200101), "{}", r.describe());
    assert!(silent_for(&mut raw, Duration::from_millis(100)), "one reply per message");

    // The I/O port: a READ_SINGLE_IO (20 bytes) split 10 + 10: two error replies (3001 each).
    let mut io = TcpStream::connect_timeout(&rig.server.io_addr(), CONNECT_TIMEOUT).unwrap();
    io.set_nodelay(true).unwrap();
    io.set_read_timeout(Some(REPLY_TIMEOUT)).unwrap();
    let read = Message::request(Body::ReadSingleIo(ReadSingleIo { address: 10010 })).encode();
    assert_eq!(read.len(), 20);
    for piece in [&read[..10], &read[10..]] {
        io.write_all(piece).unwrap();
        let r = reply_of(&Message::decode(&read_raw_frame(&mut io)).unwrap());
        assert_eq!((r.robot_id, r.sequence), (3, 3001), "I/O error reply: result 3, subcode 3001");
        thread::sleep(Duration::from_millis(50));
    }
    io.write_all(&read).unwrap();
    let reply = Message::decode(&read_raw_frame(&mut io)).unwrap();
    assert!(matches!(reply.body, Body::ReadSingleIoReply(_)), "in step after: {reply:?}");
    rig.server.shutdown();
}

/// The driver's link (core/src/motoros/driver/client.rs) puts each request on the wire in one
/// write: a peer that takes each read() as a whole message, as MotoROS does, gets exactly one
/// frame per read for every kind of request it sends.
#[test]
fn the_driver_link_writes_each_frame_in_one_write() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let peer = thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        s.set_read_timeout(Some(REPLY_TIMEOUT)).unwrap();
        let mut sizes = Vec::new();
        let mut buf = [0u8; 1024];
        loop {
            let n = match s.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => n,
            };
            let length = i32::from_le_bytes([buf[0], buf[1], buf[2], buf[3]]) as usize;
            sizes.push((n, length + 4));
            // Slow to read, as a busy controller: the next request cannot merge into this read.
            thread::sleep(Duration::from_millis(20));
            let reply = Message::reply(
                Body::MotionReply(MotionReply::new(0, 0, 0, ResultCode::SUCCESS, 0)),
                ReplyCode::Success,
            );
            s.write_all(&reply.encode()).unwrap();
        }
        sizes
    });
    let mut link = motion_link(addr);
    let q = JointVector::from_row_slice(&PAPER_START_Q_RAD);
    let requests = [
        Message::request(Body::MotionCtrl(MotionCtrl::new(Command::CHECK_MOTION_READY))),
        point(0, 0.0, &q, &JointVector::zeros()),
        point(1, 0.025, &q, &JointVector::zeros()),
        Message::request(Body::ReadSingleIo(ReadSingleIo { address: 10010 })),
        Message::request(Body::Ping),
    ];
    for m in &requests {
        link.exchange(m).expect("a reply");
    }
    drop(link);
    let sizes = peer.join().unwrap();
    assert_eq!(sizes.len(), requests.len(), "one read per request: {sizes:?}");
    for (k, (read, frame)) in sizes.iter().enumerate() {
        assert_eq!(read, frame, "request {k}: one read, one whole frame: {sizes:?}");
    }
}

#[test]
fn a_second_motion_client_takes_over_when_the_queue_is_empty_and_is_refused_while_it_holds_data() {
    let rig = rig();
    let addr = rig.server.motion_addr();
    let mut a = motion_link(addr);
    enable(&mut a);

    // Queue empty: the new client is served, the old one closed (§1.1).
    let mut b = motion_link(addr);
    assert_eq!(ctrl(&mut b, Command::CHECK_QUEUE_CNT).result, ResultCode::SUCCESS);
    match a.exchange(&Message::request(Body::MotionCtrl(MotionCtrl::new(Command::CHECK_MOTION_READY)))) {
        Err(LinkError::Closed { peer }) => assert_eq!(peer, format!("127.0.0.1:{}", addr.port())),
        other => panic!("the old client should be closed, got {other:?}"),
    }

    // B puts a 1.5 s move in the queue; a third client is then closed at once.
    enable(&mut b);
    stream(&mut b, &raised_cosine(0.05, 1.5, 0.25), Instant::now() + Duration::from_secs(3));
    assert!(rig.fw.lock().unwrap().queue_has_data());
    let mut c = motion_link(addr);
    match c.exchange(&Message::request(Body::MotionCtrl(MotionCtrl::new(Command::CHECK_MOTION_READY)))) {
        Err(LinkError::Closed { .. }) => {}
        other => panic!("a new client while the queue holds data must be closed, got {other:?}"),
    }
    // B keeps the connection and the motion.
    let r = ctrl(&mut b, Command::CHECK_QUEUE_CNT);
    assert!(r.result == ResultCode::SUCCESS && r.subcode > 0, "{}", r.describe());
    assert_eq!(ctrl(&mut b, Command::STOP_MOTION).result, ResultCode::SUCCESS);
    rig.server.shutdown();
}

#[test]
fn a_client_disconnecting_mid_motion_keeps_trajectory_mode_and_its_queue_plays_on_the_next_connection() {
    let rig = rig();
    let mut link = motion_link(rig.server.motion_addr());
    enable(&mut link);
    let points = raised_cosine(0.2, 1.0, 0.1);
    stream(&mut link, &points, Instant::now() + Duration::from_secs(3));
    thread::sleep(Duration::from_millis(150));
    assert!(rig.fw.lock().unwrap().queue_has_data());
    drop(link);
    // The server notices the close (EOF) within its read poll; 50 ms later (the ended
    // connection's tasks feed on until StopConnection, MotionServer.c ~415-418) nothing is fed.
    wait_until(&rig, Duration::from_secs(1), |fw| !fw.motion_connected());
    thread::sleep(Duration::from_secs_f64(MOTION_SLOT_HOLD_S + 0.02));
    let (held, queued) = {
        let fw = rig.fw.lock().unwrap();
        assert!(fw.trajectory_mode() && fw.motion_ready(), "INIT_ROS stays (§1.1)");
        (fw.plant().commanded_q(), fw.queue_count())
    };
    assert!(queued > 0, "the queue is kept");
    thread::sleep(Duration::from_millis(300));
    assert_eq!(rig.fw.lock().unwrap().plant().commanded_q(), held, "no increment fed while disconnected");
    // A new connection, and no point sent: the rest of the queue plays to the last point.
    let mut again = motion_link(rig.server.motion_addr());
    wait_until(&rig, Duration::from_secs(2), |fw| !fw.queue_has_data());
    let end = rig.fw.lock().unwrap().plant().commanded_q();
    assert!((end[0] - f64::from(points.last().unwrap().1[0] as f32)).abs() < 1e-6, "played to the end: {}", end[0]);
    assert!(end[0] > held[0] + 0.01);
    assert_eq!(ctrl(&mut again, Command::CHECK_MOTION_READY).result, ResultCode::SUCCESS, "still in trajectory mode");
    rig.server.shutdown();
}

#[test]
fn control_port_faults_show_as_not_ready_subcodes() {
    let rig = rig();
    let ctl = rig.server.control_addr().expect("control port");
    let mut link = motion_link(rig.server.motion_addr());

    assert_eq!(control(ctl, "estop on"), "ok estop on");
    let r = ctrl(&mut link, Command::START_TRAJ_MODE);
    assert_eq!((r.result, r.subcode), (ResultCode::NOT_READY, 5003), "{}", r.describe());
    assert!(control(ctl, "status").contains("estop=on"));
    assert_eq!(control(ctl, "estop off"), "ok estop off");

    assert_eq!(control(ctl, "remote off"), "ok remote off");
    let r = ctrl(&mut link, Command::START_TRAJ_MODE);
    assert_eq!((r.result, r.subcode), (ResultCode::NOT_READY, 5005), "{}", r.describe());
    assert_eq!(control(ctl, "remote on"), "ok remote on");
    enable(&mut link);

    let status = control(ctl, "status");
    assert!(status.starts_with("ok servo=on estop=off hold=off remote=on"), "{status}");
    assert!(
        status.contains("ready=yes") && status.contains("in_motion=no") && status.contains("q=[0.450030"),
        "{status}"
    );

    assert_eq!(control(ctl, "alarm 4100"), "ok alarm 4100");
    let r = ctrl(&mut link, Command::CHECK_MOTION_READY);
    assert_eq!((r.result, r.subcode), (ResultCode::FAILURE, 5001), "{}", r.describe());
    enable(&mut link); // START_TRAJ_MODE resets the alarm (§3.1 step 5)
    assert_eq!(control(ctl, "hold on"), "ok hold on");
    assert_eq!(ctrl(&mut link, Command::START_TRAJ_MODE).subcode, 5007);
    assert_eq!(control(ctl, "hold off"), "ok hold off");
    assert_eq!(control(ctl, "play off"), "ok play off");
    assert_eq!(ctrl(&mut link, Command::START_TRAJ_MODE).subcode, 5004);
    assert_eq!(control(ctl, "play on"), "ok play on");
    assert_eq!(control(ctl, "servo off"), "ok servo off");
    assert_eq!(ctrl(&mut link, Command::CHECK_MOTION_READY).subcode, 5006);

    assert!(control(ctl, "help").starts_with("ok commands:"));
    for bad in ["bogus", "estop maybe", "alarm x", "stale -1", "stale nan", "servo", "drop now"] {
        let reply = control(ctl, bad);
        assert!(reply.starts_with("error"), "{bad:?} -> {reply:?}");
    }
    // Several commands on one connection, one reply line each; a blank line gets none.
    let s = TcpStream::connect_timeout(&ctl, CONNECT_TIMEOUT).unwrap();
    s.set_read_timeout(Some(REPLY_TIMEOUT)).unwrap();
    (&s).write_all(b"servo on\r\n\nstatus\n").unwrap();
    let mut lines = BufReader::new(&s).lines();
    assert_eq!(lines.next().unwrap().unwrap(), "ok servo on");
    assert!(lines.next().unwrap().unwrap().starts_with("ok servo=on"));
    rig.server.shutdown();
}

#[test]
fn control_drop_closes_every_connection_and_clients_can_come_back() {
    let rig = rig();
    let mut link = motion_link(rig.server.motion_addr());
    enable(&mut link);
    let state_port = rig.server.state_addr().port();
    let mut source = TcpStateSource::connect("127.0.0.1", state_port, CONNECT_TIMEOUT, REPLY_TIMEOUT).unwrap();
    source.recv().unwrap();
    assert!(control(rig.server.control_addr().unwrap(), "drop").starts_with("ok drop"));

    assert!(matches!(
        link.exchange(&Message::request(Body::MotionCtrl(MotionCtrl::new(Command::CHECK_MOTION_READY)))),
        Err(LinkError::Closed { .. })
    ));
    let deadline = Instant::now() + Duration::from_secs(1);
    loop {
        match source.recv() {
            Ok(_) => assert!(Instant::now() < deadline, "state still arriving after drop"),
            Err(LinkError::Closed { .. }) => break,
            Err(e) => panic!("expected Closed, got {e}"),
        }
    }
    let mut link = motion_link(rig.server.motion_addr());
    assert_eq!(
        ctrl(&mut link, Command::CHECK_MOTION_READY).result,
        ResultCode::SUCCESS,
        "trajectory mode stays (§1.1)"
    );
    enable(&mut link);
    let mut source = TcpStateSource::connect("127.0.0.1", state_port, CONNECT_TIMEOUT, REPLY_TIMEOUT).unwrap();
    assert!(source.recv().is_ok());
    rig.server.shutdown();
}

#[test]
fn a_fifth_state_client_closes_the_oldest() {
    let rig = rig();
    let port = rig.server.state_addr().port();
    let mut sources: Vec<TcpStateSource> = (0..4)
        .map(|_| {
            let mut s = TcpStateSource::connect("127.0.0.1", port, CONNECT_TIMEOUT, REPLY_TIMEOUT).unwrap();
            s.recv().unwrap();
            s
        })
        .collect();
    let mut fifth = TcpStateSource::connect("127.0.0.1", port, CONNECT_TIMEOUT, REPLY_TIMEOUT).unwrap();
    assert!(fifth.recv().is_ok());
    let deadline = Instant::now() + Duration::from_secs(1);
    loop {
        match sources[0].recv() {
            Ok(_) => assert!(Instant::now() < deadline, "the oldest state client is still served"),
            Err(LinkError::Closed { .. }) => break,
            Err(e) => panic!("expected Closed, got {e}"),
        }
    }
    for s in &mut sources[1..] {
        assert!(s.recv().is_ok());
    }
    rig.server.shutdown();
}

#[test]
fn io_port_write_then_read() {
    let rig = rig();
    let mut io =
        TcpMotionLink::connect("127.0.0.1", rig.server.io_addr().port(), CONNECT_TIMEOUT, REPLY_TIMEOUT).unwrap();
    let w = io.exchange(&Message::request(Body::WriteSingleIo(WriteSingleIo { address: 10010, value: 1 }))).unwrap();
    assert_eq!(w.reply_code, ReplyCode::Success);
    assert!(matches!(w.body, Body::WriteSingleIoReply(r) if r.result_code == 0), "{w:?}");
    let r = io.exchange(&Message::request(Body::ReadSingleIo(ReadSingleIo { address: 10010 }))).unwrap();
    assert!(matches!(r.body, Body::ReadSingleIoReply(r) if r.value == 1 && r.result_code == 0), "{r:?}");
    // An address MotoROS does not write: 1002 and reply_code FAILURE (§2.10).
    let w = io.exchange(&Message::request(Body::WriteSingleIo(WriteSingleIo { address: 50010, value: 1 }))).unwrap();
    assert_eq!(w.reply_code, ReplyCode::Failure);
    assert!(matches!(w.body, Body::WriteSingleIoReply(r) if r.result_code == 1002), "{w:?}");
    // The firmware's own signals: servo power (50073) is off at start.
    let r = io.exchange(&Message::request(Body::ReadSingleIo(ReadSingleIo { address: 50073 }))).unwrap();
    assert!(matches!(r.body, Body::ReadSingleIoReply(r) if r.value == 0 && r.result_code == 0), "{r:?}");
    rig.server.shutdown();
}

/// Group I/O and M registers over TCP (the M-register replies reuse the request's id, told
/// apart by size), `io-api-error` from the control port (1004 / 1005), and SELECT_TOOL on the
/// motion port, its tool shown by `status`.
#[test]
fn io_port_groups_m_registers_api_errors_and_select_tool() {
    let rig = rig();
    let ctl = rig.server.control_addr().expect("control port");
    let mut io =
        TcpMotionLink::connect("127.0.0.1", rig.server.io_addr().port(), CONNECT_TIMEOUT, REPLY_TIMEOUT).unwrap();
    let mut ask = |body: Body| io.exchange(&Message::request(body)).unwrap();
    let w = ask(Body::WriteGroupIo(WriteGroupIo { address: 1001, value: 0x3C }));
    assert_eq!(
        (w.body, w.reply_code),
        (Body::WriteGroupIoReply(WriteGroupIoReply { result_code: 0 }), ReplyCode::Success)
    );
    let r = ask(Body::ReadGroupIo(ReadGroupIo { address: 1001 }));
    assert_eq!(r.body, Body::ReadGroupIoReply(ReadGroupIoReply { value: 0x3C, result_code: 0 }));
    let w = ask(Body::WriteMRegister(WriteMRegister { address: 3, value: 0xBEEF }));
    assert_eq!(w.body, Body::WriteMRegisterReply(WriteMRegisterReply { result_code: 0 }));
    let r = ask(Body::ReadMRegister(ReadMRegister { address: 1_000_003 }));
    assert_eq!(
        (r.msg_type(), r.body),
        (2012, Body::ReadMRegisterReply(ReadMRegisterReply { value: 0xBEEF, result_code: 0 }))
    );
    let r = ask(Body::ReadMRegister(ReadMRegister { address: 1000 }));
    assert_eq!(
        (r.body, r.reply_code),
        (Body::ReadMRegisterReply(ReadMRegisterReply { value: 0, result_code: 1001 }), ReplyCode::Failure)
    );
    assert_eq!(control(ctl, "io-api-error on"), "ok io-api-error on");
    let r = ask(Body::ReadGroupIo(ReadGroupIo { address: 1001 }));
    assert_eq!(r.body, Body::ReadGroupIoReply(ReadGroupIoReply { value: 0, result_code: 1004 }));
    let w = ask(Body::WriteMRegister(WriteMRegister { address: 3, value: 1 }));
    assert_eq!(w.body, Body::WriteMRegisterReply(WriteMRegisterReply { result_code: 1005 }));
    assert!(control(ctl, "status").contains(" io_api_error=on "), "{}", control(ctl, "status"));
    assert_eq!(control(ctl, "io-api-error off"), "ok io-api-error off");
    assert!(control(ctl, "io-api-error maybe").starts_with("error io-api-error: expected on or off"));
    let r = ask(Body::ReadMRegister(ReadMRegister { address: 3 }));
    assert_eq!(r.body, Body::ReadMRegisterReply(ReadMRegisterReply { value: 0xBEEF, result_code: 0 }));
    let mut link = motion_link(rig.server.motion_addr());
    let tool = |link: &mut TcpMotionLink, group_number: i32, tool_number: i32| {
        let m =
            link.exchange(&Message::request(Body::SelectTool(SelectTool { group_number, tool_number, sequence: 0 })));
        match m.unwrap().body {
            Body::MotionReply(r) => (r.result, r.subcode),
            other => panic!("{other:?}"),
        }
    };
    assert_eq!(tool(&mut link, 0, 9), (ResultCode::SUCCESS, 0));
    assert_eq!(tool(&mut link, 1, 9), (ResultCode::INVALID, 3004));
    assert_eq!(tool(&mut link, 0, 64), (ResultCode::INVALID, 3017));
    assert!(control(ctl, "status").ends_with(" tool=9"), "{}", control(ctl, "status"));
    rig.server.shutdown();
}

#[test]
fn connecting_to_a_closed_port_fails_fast_naming_the_address() {
    let port = {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().port()
    };
    let t0 = Instant::now();
    match TcpMotionLink::connect("127.0.0.1", port, Duration::from_secs(1), REPLY_TIMEOUT) {
        Err(LinkError::Connect { peer, why }) => {
            assert_eq!(peer, format!("127.0.0.1:{port}"));
            assert!(!why.is_empty());
            let text = LinkError::Connect { peer, why }.to_string();
            assert!(text.contains(&format!("127.0.0.1:{port}")), "{text}");
        }
        Err(e) => panic!("expected LinkError::Connect, got {e}"),
        Ok(_) => panic!("connected to a closed port"),
    }
    match TcpStateSource::connect("127.0.0.1", port, Duration::from_secs(1), REPLY_TIMEOUT) {
        Err(LinkError::Connect { peer, .. }) => assert_eq!(peer, format!("127.0.0.1:{port}")),
        Err(e) => panic!("expected LinkError::Connect, got {e}"),
        Ok(_) => panic!("connected to a closed port"),
    }
    assert!(t0.elapsed() < Duration::from_secs(2), "took {:?}", t0.elapsed());
}

#[test]
fn state_source_times_out_while_stale_state_is_injected_then_resumes() {
    let rig = rig();
    let port = rig.server.state_addr().port();
    let mut source = TcpStateSource::connect("127.0.0.1", port, CONNECT_TIMEOUT, Duration::from_millis(200)).unwrap();
    assert!(source.recv().is_ok());
    assert_eq!(control(rig.server.control_addr().unwrap(), "stale 0.6"), "ok stale 0.6");
    let deadline = Instant::now() + Duration::from_secs(2);
    let after_s = loop {
        match source.recv() {
            Ok(_) => assert!(Instant::now() < deadline, "state kept arriving while stale"),
            Err(LinkError::Timeout { peer, after_s }) => {
                assert_eq!(peer, format!("127.0.0.1:{port}"));
                break after_s;
            }
            Err(e) => panic!("expected Timeout, got {e}"),
        }
    };
    assert!((after_s - 0.2).abs() < 1e-9);
    // The source stays usable: state comes back once the stale time is over.
    let deadline = Instant::now() + Duration::from_secs(2);
    loop {
        match source.recv() {
            Ok(Body::JointFeedback(_)) => break,
            Ok(_) => {}
            Err(LinkError::Timeout { .. }) => assert!(Instant::now() < deadline, "state did not come back"),
            Err(e) => panic!("{e}"),
        }
    }
    rig.server.shutdown();
}

#[test]
fn a_reply_timeout_breaks_the_motion_link() {
    // A server that accepts and never answers.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let holder = thread::spawn(move || {
        let (s, _) = listener.accept().unwrap();
        s.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        let mut buf = [0u8; 256];
        // Reads until the client shuts the link (bounded by the read timeout).
        while let Ok(n) = (&s).read(&mut buf) {
            if n == 0 {
                break;
            }
        }
    });
    let mut link = TcpMotionLink::connect("127.0.0.1", port, CONNECT_TIMEOUT, Duration::from_millis(100)).unwrap();
    let ping = Message::request(Body::Ping);
    let t0 = Instant::now();
    assert!(matches!(link.exchange(&ping), Err(LinkError::Timeout { .. })));
    assert!(t0.elapsed() < Duration::from_secs(1));
    assert!(link.exchange(&ping).unwrap_err().is_disconnect(), "a timed-out link is not used again");
    holder.join().unwrap();
}

// ---------------------------------------------------------------------------------------------
// MotoROS on every link event, and the hostile modes, with a raw simple_message client
// (a socket and the codec, no driver)

/// Waits (bounded) until `until` holds for the firmware.
fn wait_until(rig: &Rig, timeout: Duration, until: impl Fn(&Firmware) -> bool) {
    let deadline = Instant::now() + timeout;
    loop {
        if until(&rig.fw.lock().unwrap()) {
            return;
        }
        assert!(Instant::now() < deadline, "condition not reached within {timeout:?}");
        thread::sleep(Duration::from_millis(2));
    }
}

/// A raw motion-port client: frames by the codec on a plain socket.
struct Raw {
    s: TcpStream,
}

impl Raw {
    fn connect(addr: SocketAddr) -> Raw {
        let s = TcpStream::connect_timeout(&addr, CONNECT_TIMEOUT).expect("connects");
        s.set_nodelay(true).unwrap();
        Raw { s }
    }

    fn send(&mut self, m: &Message) {
        self.s.write_all(&m.encode()).expect("sent");
    }

    /// One whole frame within `timeout`: Ok(bytes), or Err (timeout, EOF, reset).
    fn recv(&mut self, timeout: Duration) -> std::io::Result<Vec<u8>> {
        self.s.set_read_timeout(Some(timeout))?;
        let mut prefix = [0u8; 4];
        self.s.read_exact(&mut prefix)?;
        let length = i32::from_le_bytes(prefix).clamp(0, MAX_FRAME_LEN as i32) as usize;
        let mut frame = prefix.to_vec();
        frame.resize(4 + length, 0);
        self.s.read_exact(&mut frame[4..])?;
        Ok(frame)
    }

    fn exchange(&mut self, m: &Message) -> MotionReply {
        self.send(m);
        let frame = self.recv(REPLY_TIMEOUT).expect("a reply");
        reply_of(&Message::decode(&frame).expect("a valid reply"))
    }

    fn ctrl(&mut self, c: Command) -> MotionReply {
        self.exchange(&Message::request(Body::MotionCtrl(MotionCtrl::new(c))))
    }

    /// Streams `points` as the driver does (BUSY resent 5 ms apart), sequence 0 first.
    fn stream(&mut self, points: &[(f64, JointVector, JointVector)]) {
        let deadline = Instant::now() + Duration::from_secs(5);
        for (seq, (t, q, qd)) in points.iter().enumerate() {
            loop {
                let r = self.exchange(&point(seq as i32, *t, q, qd));
                if r.result == ResultCode::BUSY {
                    assert!(Instant::now() < deadline, "BUSY for too long");
                    thread::sleep(Duration::from_millis(5));
                    continue;
                }
                assert_eq!(r.result, ResultCode::SUCCESS, "point {seq}: {}", r.describe());
                break;
            }
        }
    }
}

/// Nothing arrives on `s` for `window` (a timeout, not an EOF or bytes).
fn silent_for(s: &mut TcpStream, window: Duration) -> bool {
    s.set_read_timeout(Some(window)).unwrap();
    let mut b = [0u8; 64];
    matches!(s.read(&mut b), Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut))
}

fn tool_mm(chain: &Chain, a: &JointVector, b: &JointVector) -> f64 {
    (chain.forward(a).translation.vector - chain.forward(b).translation.vector).norm() * 1000.0
}

/// Enabled, a 0.3 rad 2 s move of joint 1 streamed in 0.1 s points (BUSY-throttled: the
/// stream ends with about 0.8 s of queue plus a pending point), closed 0.3 s later. Returns
/// (rig, where the command holds after the close: [`Firmware::rest_q`], which counts the
/// increments fed in the 50 ms hold; the queue at the close).
fn closed_mid_stream() -> (Rig, JointVector, usize) {
    let rig = rig();
    let mut raw = Raw::connect(rig.server.motion_addr());
    assert_eq!(raw.ctrl(Command::START_TRAJ_MODE).result, ResultCode::SUCCESS);
    raw.stream(&raised_cosine(0.3, 2.0, 0.1));
    thread::sleep(Duration::from_millis(300));
    drop(raw);
    wait_until(&rig, Duration::from_secs(1), |fw| !fw.motion_connected());
    let fw = rig.fw.lock().unwrap();
    let (held, queued) = (fw.rest_q(), fw.queue_count());
    drop(fw);
    (rig, held, queued)
}

#[test]
fn a_reconnect_without_stop_motion_replays_the_kept_queue_and_nothing_is_fed_while_disconnected() {
    let chain = Chain::motomini().unwrap();
    let (rig, _, _) = closed_mid_stream();
    // The ended connection's tasks feed the arm 50 ms more (MotionServer.c ~415-418).
    thread::sleep(Duration::from_secs_f64(MOTION_SLOT_HOLD_S + 0.02));
    let (held, queued) = {
        let fw = rig.fw.lock().unwrap();
        (fw.plant().commanded_q(), fw.queue_count())
    };
    assert!(queued > 50 && queued <= QUEUE_INCREMENTS, "queue kept: {queued} increments");
    // 0.5 s with no connection: the command does not move, the queue is not consumed.
    thread::sleep(Duration::from_millis(500));
    {
        let fw = rig.fw.lock().unwrap();
        assert_eq!(fw.plant().commanded_q(), held, "an increment was fed while disconnected");
        assert_eq!(fw.queue_count(), queued);
        assert!(fw.trajectory_mode() && fw.motion_ready());
    }
    let t0 = Instant::now();
    let _raw = Raw::connect(rig.server.motion_addr());
    wait_until(&rig, Duration::from_secs(2), |fw| !fw.queue_has_data());
    let took = t0.elapsed().as_secs_f64();
    let end = rig.fw.lock().unwrap().plant().commanded_q();
    let moved_rad = end[0] - held[0];
    let moved_mm = tool_mm(&chain, &held, &end);
    eprintln!(
        "reconnect replay: {queued} increments kept ({:.3} s of motion) played in {took:.3} s with no point sent: joint 1 moved {moved_rad:.4} rad, the tool {moved_mm:.1} mm",
        queued as f64 * 0.004
    );
    assert!(moved_mm > 5.0, "the leftover queue should move the arm: {moved_mm} mm");
    assert!((took - queued as f64 * 0.004).abs() < 0.15, "played in {took} s");
    rig.server.shutdown();
}

/// MotoROS holds its one motion slot 50 ms after a close (MotionServer.c ~415-418): a client
/// inside that hold, with the queue holding data, is closed at once (~103-110); after it, it
/// is served.
#[test]
fn a_motion_client_inside_the_50_ms_hold_after_a_close_is_closed_at_once_while_the_queue_holds_data() {
    let (rig, _, queued) = closed_mid_stream();
    assert!(queued > 50);
    let t_close = Instant::now();
    let mut early = Raw::connect(rig.server.motion_addr());
    let _ = early.s.write_all(&Message::request(Body::MotionCtrl(MotionCtrl::new(Command::STOP_MOTION))).encode());
    let answer = early.recv(REPLY_TIMEOUT);
    assert!(answer.is_err(), "inside the hold ({:?} after the close was seen): no reply", t_close.elapsed());
    // (the hold's own 50 ms of feeding, 12-13 entries, and nothing more)
    let left = rig.fw.lock().unwrap().queue_count();
    assert!(left + 14 >= queued && left > 0, "the refused client changed nothing: {queued} -> {left}");
    thread::sleep(Duration::from_secs_f64(MOTION_SLOT_HOLD_S + 0.01));
    let mut raw = Raw::connect(rig.server.motion_addr());
    assert_eq!(raw.ctrl(Command::STOP_MOTION).result, ResultCode::SUCCESS, "served after the hold");
    assert_eq!(raw.ctrl(Command::CHECK_QUEUE_CNT).subcode, 0);
    rig.server.shutdown();
}

#[test]
fn with_stop_motion_first_a_reconnect_moves_nothing_of_the_kept_queue() {
    let chain = Chain::motomini().unwrap();
    let (rig, held, queued) = closed_mid_stream();
    assert!(queued > 50);
    // Past the 50 ms MotoROS holds the slot after a close (MotionServer.c ~415).
    thread::sleep(Duration::from_secs_f64(MOTION_SLOT_HOLD_S + 0.01));
    let mut raw = Raw::connect(rig.server.motion_addr());
    assert_eq!(raw.ctrl(Command::STOP_MOTION).result, ResultCode::SUCCESS);
    assert_eq!(raw.ctrl(Command::CHECK_QUEUE_CNT).subcode, 0);
    thread::sleep(Duration::from_millis(400));
    let end = rig.fw.lock().unwrap().plant().commanded_q();
    let moved_mm = tool_mm(&chain, &held, &end);
    // Between the accept (the increment tasks start) and the STOP_MOTION one or two 4 ms
    // increments may play, as on the controller; the move runs at <= 0.24 rad/s.
    eprintln!("STOP_MOTION first: {queued} increments kept, the command moved {moved_mm:.3} mm at the tool");
    assert!((end[0] - held[0]).abs() <= 2.0 * 0.004 * 0.24 + 1e-9, "moved {} rad", end[0] - held[0]);
    assert!(raw.ctrl(Command::CHECK_MOTION_READY).result == ResultCode::SUCCESS, "trajectory mode stays");
    rig.server.shutdown();
}

#[test]
fn start_traj_mode_takes_the_enable_delay_while_state_flows_and_5008_with_init_ros_missing() {
    let rig = rig();
    let ctl = rig.server.control_addr().unwrap();
    assert_eq!(control(ctl, "enable-delay 0.8"), "ok enable-delay 0.8");
    let mut state =
        TcpStateSource::connect("127.0.0.1", rig.server.state_addr().port(), CONNECT_TIMEOUT, REPLY_TIMEOUT).unwrap();
    let mut raw = Raw::connect(rig.server.motion_addr());
    let t0 = Instant::now();
    raw.send(&Message::request(Body::MotionCtrl(MotionCtrl::new(Command::START_TRAJ_MODE))));
    // Meanwhile: state at 40 Hz, not yet motion-ready; the servos on after half the delay.
    let mut statuses = 0;
    while t0.elapsed() < Duration::from_millis(600) {
        if let Body::RobotStatus(st) = state.recv().unwrap() {
            statuses += 1;
            if t0.elapsed() < Duration::from_millis(350) {
                assert_eq!((st.drives_powered, st.motion_possible), (0, 0), "{st:?}");
            }
            if t0.elapsed() > Duration::from_millis(450) {
                assert_eq!((st.drives_powered, st.motion_possible), (1, 0), "{st:?}");
            }
        }
    }
    assert!(statuses >= 18, "{statuses} ROBOT_STATUS in 0.6 s");
    assert!(control(ctl, "status").contains("starting=yes"));
    let r = reply_of(&Message::decode(&raw.recv(REPLY_TIMEOUT).unwrap()).unwrap());
    let took = t0.elapsed().as_secs_f64();
    eprintln!("START_TRAJ_MODE with enable-delay 0.8: replied after {took:.3} s");
    assert_eq!(r.result, ResultCode::SUCCESS, "{}", r.describe());
    assert!((0.8..1.1).contains(&took), "replied after {took} s");
    assert!(control(ctl, "status").contains("ready=yes"));

    // INIT_ROS missing: NOT_READY 5008 right after the servo on (on already: at once), as
    // mpStartJob fails and the motion-ready wait is skipped (MotionServer.c ~1035-1039).
    assert_eq!(control(ctl, "init-ros missing"), "ok init-ros missing");
    assert_eq!(raw.ctrl(Command::STOP_TRAJ_MODE).result, ResultCode::SUCCESS);
    assert_eq!(control(ctl, "enable-delay 0.3"), "ok enable-delay 0.3");
    let t0 = Instant::now();
    let r = raw.ctrl(Command::START_TRAJ_MODE);
    let took = t0.elapsed().as_secs_f64();
    assert_eq!((r.result, r.subcode), (ResultCode::NOT_READY, 5008), "{}", r.describe());
    assert!(took < 0.2, "after {took} s");
    let status = control(ctl, "status");
    assert!(status.contains("servo=on") && status.contains("init_ros=missing"), "{status}");
    assert_eq!(control(ctl, "init-ros present"), "ok init-ros present");
    assert_eq!(raw.ctrl(Command::START_TRAJ_MODE).result, ResultCode::SUCCESS);
    rig.server.shutdown();
}

#[test]
fn a_pulled_cable_plays_the_queue_to_the_end_puts_no_bytes_on_any_socket_and_closes_nothing() {
    let rig = rig();
    let ctl = rig.server.control_addr().unwrap();
    let mut raw = Raw::connect(rig.server.motion_addr());
    assert_eq!(raw.ctrl(Command::START_TRAJ_MODE).result, ResultCode::SUCCESS);
    let points = raised_cosine(0.1, 0.6, 0.1);
    raw.stream(&points);
    let mut state = TcpStream::connect_timeout(&rig.server.state_addr(), CONNECT_TIMEOUT).unwrap();
    assert!(!silent_for(&mut state, Duration::from_millis(200)), "state flows before the pull");
    assert_eq!(control(ctl, "cable pull"), "ok cable pull");
    assert!(control(ctl, "status").contains("cable=pulled"));
    // Drain what was in flight, then nothing arrives on either port.
    thread::sleep(Duration::from_millis(60));
    let mut sink = [0u8; 4096];
    state.set_read_timeout(Some(Duration::from_millis(5))).unwrap();
    while matches!(state.read(&mut sink), Ok(n) if n > 0) {}
    raw.send(&Message::request(Body::MotionCtrl(MotionCtrl::new(Command::CHECK_QUEUE_CNT))));
    assert!(silent_for(&mut state, Duration::from_millis(400)), "state frames during the pull");
    assert!(silent_for(&mut raw.s, Duration::from_millis(200)), "a motion reply during the pull");
    // The controller notices nothing: the queue plays to its last point.
    wait_until(&rig, Duration::from_secs(2), |fw| !fw.queue_has_data());
    {
        let fw = rig.fw.lock().unwrap();
        let last = f64::from(points.last().unwrap().1[0] as f32);
        assert!((fw.plant().commanded_q()[0] - last).abs() < 1e-6, "the queue played to the end");
        assert!(fw.motion_connected(), "nothing closed");
    }
    // Plugged: the same sockets are served again; the request sent during the pull is answered.
    assert_eq!(control(ctl, "cable plug"), "ok cable plug");
    let r = reply_of(&Message::decode(&raw.recv(REPLY_TIMEOUT).unwrap()).unwrap());
    assert_eq!((r.result, r.subcode), (ResultCode::SUCCESS, 0), "CHECK_QUEUE_CNT after the plug: empty queue");
    assert!(!silent_for(&mut state, Duration::from_millis(200)), "state flows again on the same socket");
    rig.server.shutdown();
}

#[test]
fn hostile_reply_modes_bad_header_and_none_then_normal() {
    let rig = rig();
    let ctl = rig.server.control_addr().unwrap();
    let mut raw = Raw::connect(rig.server.motion_addr());
    assert_eq!(control(ctl, "reply bad-header"), "ok reply bad-header");
    raw.send(&Message::request(Body::MotionCtrl(MotionCtrl::new(Command::START_TRAJ_MODE))));
    let frame = raw.recv(REPLY_TIMEOUT).unwrap();
    assert_eq!(frame.len(), 76);
    assert_eq!(&frame[4..16], &[0xd2, 0x07, 0, 0, 3, 0, 0, 0, 0, 0, 0, 0], "type 2002, comm 3, reply_code 0");
    assert!(matches!(Message::decode(&frame), Err(CodecError::BadHeader { comm_type: 3, reply_code: 0, .. })));
    assert!(control(ctl, "status").contains("ready=yes"), "the request was processed");
    assert_eq!(control(ctl, "reply none"), "ok reply none");
    raw.send(&Message::request(Body::MotionCtrl(MotionCtrl::new(Command::STOP_TRAJ_MODE))));
    assert!(silent_for(&mut raw.s, Duration::from_millis(300)), "no reply in mode none");
    assert!(control(ctl, "status").contains("traj_mode=off"), "processed without a reply");
    assert!(control(ctl, "status").contains("reply=none"));
    assert_eq!(control(ctl, "reply normal"), "ok reply normal");
    let r = raw.ctrl(Command::CHECK_MOTION_READY);
    assert_eq!((r.result, r.subcode), (ResultCode::FAILURE, 5008));
    rig.server.shutdown();
}

#[test]
fn accept_close_closes_motion_and_state_connections_at_once() {
    let rig = rig();
    let ctl = rig.server.control_addr().unwrap();
    assert_eq!(control(ctl, "accept-close on"), "ok accept-close on");
    for addr in [rig.server.motion_addr(), rig.server.state_addr()] {
        for _ in 0..3 {
            let mut s = TcpStream::connect_timeout(&addr, CONNECT_TIMEOUT).unwrap();
            s.set_read_timeout(Some(Duration::from_secs(1))).unwrap();
            let mut b = [0u8; 16];
            match s.read(&mut b) {
                Ok(0) => {}
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => {}
                other => panic!("{addr}: expected the connection closed at once, got {other:?}"),
            }
        }
    }
    assert!(!rig.fw.lock().unwrap().motion_connected(), "the firmware saw no connection");
    assert!(control(ctl, "status").contains("accept_close=on"));
    assert_eq!(control(ctl, "accept-close off"), "ok accept-close off");
    let mut raw = Raw::connect(rig.server.motion_addr());
    assert_eq!(raw.ctrl(Command::CHECK_MOTION_READY).subcode, 5006);
    rig.server.shutdown();
}

#[test]
fn wire_status_sends_raw_robot_status_values_outside_the_enum() {
    let rig = rig();
    let ctl = rig.server.control_addr().unwrap();
    let port = rig.server.state_addr().port();
    let mut state = TcpStateSource::connect("127.0.0.1", port, CONNECT_TIMEOUT, REPLY_TIMEOUT).unwrap();
    let mut next_status = || loop {
        if let Body::RobotStatus(st) = state.recv().unwrap() {
            return st;
        }
    };
    assert_eq!(control(ctl, "wire-status e_stopped 7"), "ok wire-status e_stopped 7");
    assert_eq!(control(ctl, "wire-status in_error -1"), "ok wire-status in_error -1");
    next_status();
    let st = next_status();
    assert_eq!((st.e_stopped, st.in_error, st.drives_powered), (7, -1, 0), "{st:?}");
    assert!(control(ctl, "status").contains("wire_status=e_stopped:7,in_error:-1"));
    assert_eq!(control(ctl, "wire-status clear"), "ok wire-status clear");
    next_status();
    let st = next_status();
    assert_eq!((st.e_stopped, st.in_error), (0, 0));
    for bad in [
        "wire-status",
        "wire-status bogus 1",
        "wire-status e_stopped x",
        "wire-status e_stopped 99999999999",
        "wire-status clear now",
        "enable-delay 61",
        "enable-delay -1",
        "enable-delay x",
        "init-ros maybe",
        "cable cut",
        "reply loud",
        "accept-close",
        "estop on now",
    ] {
        let reply = control(ctl, bad);
        assert!(reply.starts_with("error"), "{bad:?} -> {reply:?}");
    }
    assert!(control(ctl, "wire-status bogus 1").contains("drives_powered, e_stopped"), "names the fields");
    rig.server.shutdown();
}
