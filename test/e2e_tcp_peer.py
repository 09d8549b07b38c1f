#!/usr/bin/env python3
"""Faults over real TCP (rostest peer of test/e2e_tcp_faults.test): the native motoros_driver
(launch/motoros_driver.launch robot_ip:=127.0.0.1, no tracking nodes) against the emulated
YRC1000micro (motoros_sim), faults made through the emulator's control port (a TCP socket to
~control, default 127.0.0.1:50243; protocol in the module doc of core/src/motoros/emulator/server.rs) and
checked through the driver's topics and services, as a real MotoROS would show them
(/work/shared/motoros-simple-message.md, "fact sheet" below):

  1 not in REMOTE: robot_enable (START_TRAJ_MODE) fails naming NOT_READY 5005 NOT_REMOTE;
  2 e-stop pressed: robot_status e_stopped, drives off; robot_enable fails naming 5003 ESTOP;
  3 alarm 4100 during streamed motion: robot_status in_error with error_code 4100, drives off,
    the arm stops at once (the emulator's true position); robot_enable resets it;
  3b joint 1's feedback 1e-3 rad off the commanded position (`offset`, an encoder offset): a
    stream started at the measured position is refused by MotoROS with INVALID 3011 (REFUSED
    line and motion_refused; no alarm on robot_status; the arm does not move); with `offset 0`
    the same start is accepted;
  3c `reject-increment` during streamed motion: 5012 named by the driver, the stream ends, the arm
    rests where that stop left it, robot_enable recovers and a new run completes;
  4 `drop` (every connection cut, a cable pull): the driver logs the lost state link naming
    127.0.0.1:50241, reconnects by itself (joint_states flow again within a few seconds at
    40 Hz), and the arm does not move;
  5 after a `drop`, the lost motion link (127.0.0.1:50240) is reported and made again by the
    driver itself, so the first robot_enable after it succeeds;
  6 a second client on the motion port while the queue is empty takes the connection over
    (fact sheet 1.1) and sends garbage: each garbage frame is answered INVALID 3001 (MSGSIZE); the
    arm does not move; after it leaves, the driver gets its link back and streams again;
  7 a second client on the motion port during motion (queue holding data) is closed at once
    (fact sheet 1.1) and the driver's motion goes on to its goal, nothing refused;
  8 garbage on the state port from a second state client (MotoROS never reads it): the client
    is pushed state like any other, the driver's joint_states are unaffected;
  9 at the end the driver process is alive and still publishing.
Each numbered check is its own test method (run in order); each starts from an enabled robot.
"""
import math
import os
import re
import socket
import struct
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import motoros_msgs  # noqa: E402,F401  (generates every msg/ package)

import rosnode  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from industrial_msgs.msg import RobotStatus, TriState  # noqa: E402
from industrial_msgs.srv import StopMotion  # noqa: E402
from rosgraph_msgs.msg import Log  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint  # noqa: E402

from motomini_dik.msg import MotionRefused  # noqa: E402

DRIVER = "/motoros_driver"
HOST = "127.0.0.1"
MOTION_PORT, STATE_PORT = 50240, 50241
ZERO = [0.0] * 6


def control_addr():
    host, port = rospy.get_param("~control", "%s:50243" % HOST).rsplit(":", 1)
    return host, int(port)


def ctl(command, wait_s=60.0):
    """One command on the emulator's control port: its reply line (waits for the port)."""
    end = time.time() + wait_s
    while True:
        try:
            s = socket.create_connection(control_addr(), timeout=2.0)
            break
        except ConnectionRefusedError:
            if time.time() > end:
                raise
            time.sleep(0.1)
    with s:
        s.sendall((command + "\n").encode())
        return s.makefile().readline().strip()


def emulator_q():
    """The emulated arm's true joint positions (noise-free), from `status`."""
    line = ctl("status")
    m = re.search(r"q=\[([^\]]*)\]", line)
    assert line.startswith("ok") and m, "emulator status: %s" % line
    return [float(x) for x in m.group(1).split(",")]


def emulator_state():
    """The emulator's `status` line as a dict: its key=value fields, and the joint vectors `q`,
    `rest` (where the arm comes to rest if no further increment is fed), `stop_at` and
    `stop_rest` (at the last emptying of the queue: where the arm was, where that stop brings it to
    rest) as lists of floats; `stops` (how often the queue was emptied) as an int."""
    line = ctl("status")
    assert line.startswith("ok "), "emulator status: %s" % line
    state = {}
    for kv in line[3:].split():
        key, _, value = kv.partition("=")
        if value.startswith("["):
            state[key] = [float(x) for x in value.strip("[]").split(",")]
        else:
            state[key] = value
    for key in ("q", "rest", "stops", "stop_at", "stop_rest"):
        assert key in state, "emulator status without `%s`: %s" % (key, line)
    state["stops"] = int(state["stops"])
    return state


def recv_exact(s, n, timeout):
    s.settimeout(timeout)
    data = b""
    while len(data) < n:
        chunk = s.recv(n - len(data))
        if not chunk:
            break
        data += chunk
    return data


def point(q, qd, t):
    return JointTrajectoryPoint(positions=list(q), velocities=list(qd), time_from_start=rospy.Duration(t))


def cycloid(q0, joint, amplitude, duration, t):
    """Rest-to-rest move of one joint: position and velocity at t."""
    s = min(max(t / duration, 0.0), 1.0)
    q = list(q0)
    q[joint] += amplitude * (s - math.sin(2 * math.pi * s) / (2 * math.pi))
    qd = list(ZERO)
    qd[joint] = amplitude / duration * (1 - math.cos(2 * math.pi * s))
    return q, qd


class Peer(object):
    def __init__(self):
        self.lock = threading.Condition()
        self.joints = []  # (receive time, positions)
        self.status = None
        self.statuses = []
        self.results = []  # (time, line)
        self.refused = []  # (time, MotionRefused)
        self.logs = []  # (time, Log)
        rospy.Subscriber("joint_states", JointState, self._js, queue_size=1000)
        rospy.Subscriber("robot_status", RobotStatus, self._st, queue_size=1000)
        rospy.Subscriber(DRIVER + "/command_result", String, self._res, queue_size=1000)
        rospy.Subscriber("motion_refused", MotionRefused, self._ref, queue_size=1000)
        rospy.Subscriber("/rosout", Log, self._log, queue_size=1000)
        self.stream = rospy.Publisher("joint_command", JointTrajectory, queue_size=1000)
        for name in ("robot_enable", "robot_disable", "stop_motion"):
            rospy.wait_for_service(name, timeout=120)  # the wrapper may be rebuilding the node
        self.enable = rospy.ServiceProxy("robot_enable", Trigger)
        self.stop_motion = rospy.ServiceProxy("stop_motion", StopMotion)
        self.names = rospy.get_param("controller_joint_names")
        ctl("status")  # the emulator is up
        deadline = time.time() + 60
        while time.time() < deadline and (self.stream.get_num_connections() == 0 or self.status is None or not self.joints):
            time.sleep(0.05)

    def _js(self, m):
        with self.lock:
            self.joints.append((time.time(), list(m.position)))
            self.lock.notify_all()

    def _st(self, m):
        with self.lock:
            self.status = m
            self.statuses.append((time.time(), m))
            self.lock.notify_all()

    def _res(self, m):
        with self.lock:
            self.results.append((time.time(), m.data))
            self.lock.notify_all()

    def _ref(self, m):
        with self.lock:
            self.refused.append((time.time(), m))
            self.lock.notify_all()

    def _log(self, m):
        with self.lock:
            self.logs.append((time.time(), m))
            self.lock.notify_all()

    def wait_for(self, predicate, timeout):
        deadline = time.time() + timeout
        with self.lock:
            while not predicate():
                left = deadline - time.time()
                if left <= 0:
                    return predicate()
                self.lock.wait(min(left, 0.05))
            return True

    def q(self):
        with self.lock:
            return list(self.joints[-1][1])

    def since(self, name, t0):
        with self.lock:
            return [x for x in getattr(self, name) if x[0] >= t0]

    def send(self, q, qd, t):
        self.stream.publish(JointTrajectory(joint_names=self.names, points=[point(q, qd, t)]))

    def end_stream(self):
        """The empty joint_command: ends a stream (PR #215), so that the next starts afresh."""
        self.stream.publish(JointTrajectory(joint_names=self.names, points=[]))

    def driver_logs(self, t0, level=Log.ERROR):
        return [l.msg for _, l in self.since("logs", t0) if l.name == DRIVER and l.level >= level]


class Streamer(threading.Thread):
    """Streams a rest-to-rest move of one joint at 40 Hz (start point first) until done or stopped."""

    def __init__(self, peer, joint, amplitude, duration):
        threading.Thread.__init__(self, daemon=True)
        self.peer, self.joint, self.amplitude, self.duration = peer, joint, amplitude, duration
        self.halt = threading.Event()
        self.q0 = peer.q()
        self.goal = cycloid(self.q0, joint, amplitude, duration, duration)[0]

    def run(self):
        self.peer.send(self.q0, ZERO, 0.0)
        t0, k = time.time(), 1
        while not self.halt.is_set() and not rospy.is_shutdown():
            t = k * 0.025
            if t > self.duration + 1e-9:
                break
            q, qd = cycloid(self.q0, self.joint, self.amplitude, self.duration, t)
            while time.time() < t0 + t and not self.halt.is_set():
                time.sleep(0.002)
            self.peer.send(q, qd, t)
            k += 1


class TcpFaults(unittest.TestCase):
    peer = None

    @classmethod
    def setUpClass(cls):
        cls.peer = Peer()

    def setUp(self):
        """An enabled robot at rest (robot_enable retried: a failure here is checked by the
        test that provokes it, not by every later one)."""
        p = self.peer
        p.end_stream()
        for s in ("remote on", "estop off", "hold off"):
            self.assertTrue(ctl(s).startswith("ok"))
        for _ in range(3):
            if p.enable().success:
                break
            time.sleep(0.5)
        self.assertTrue(p.wait_for(lambda: p.status.motion_possible.val == TriState.TRUE
                                   and p.status.in_motion.val == TriState.FALSE, 5.0), "robot not ready: %s" % p.status)

    def assert_at_rest(self, seconds=0.5, reference=None):
        """The emulated arm does not move over `seconds` (and is at `reference` if given)."""
        a = emulator_q()
        time.sleep(seconds)
        b = emulator_q()
        self.assertLess(max(abs(x - y) for x, y in zip(a, b)), 1e-9, "the arm moves: %s -> %s" % (a, b))
        if reference is not None:
            self.assertLess(max(abs(x - y) for x, y in zip(reference, b)), 1e-9, "the arm moved: %s -> %s" % (reference, b))
        return b

    # ------------------------------------------------------------------------------------------
    def test_1_enable_not_remote_5005(self):
        p = self.peer
        self.assertTrue(ctl("remote off").startswith("ok"))
        self.assertTrue(p.wait_for(lambda: p.status.motion_possible.val == TriState.FALSE, 1.0))
        r = p.enable()
        self.assertFalse(r.success, r.message)
        self.assertIn("NOT_READY (5) / 5005 NOT_REMOTE", r.message)
        self.assertEqual(p.status.in_error.val, TriState.FALSE, "not in REMOTE is no alarm")
        self.assertTrue(ctl("remote on").startswith("ok"))
        r = p.enable()
        self.assertTrue(r.success, r.message)
        self.assertTrue(p.wait_for(lambda: p.status.motion_possible.val == TriState.TRUE, 1.0))
        sys.stderr.write("\nTCP not remote: %s\n" % "robot_enable failed as expected")

    def test_2_enable_estop_5003(self):
        p = self.peer
        self.assertTrue(ctl("estop on").startswith("ok"))
        self.assertTrue(p.wait_for(lambda: p.status.e_stopped.val == TriState.TRUE
                                   and p.status.drives_powered.val == TriState.FALSE, 1.0), str(p.status))
        r = p.enable()
        self.assertFalse(r.success, r.message)
        self.assertIn("NOT_READY (5) / 5003 ESTOP", r.message)
        self.assertTrue(ctl("estop off").startswith("ok"))
        r = p.enable()
        self.assertTrue(r.success, r.message)
        self.assertTrue(p.wait_for(lambda: p.status.drives_powered.val == TriState.TRUE
                                   and p.status.e_stopped.val == TriState.FALSE, 1.0))
        sys.stderr.write("\nTCP e-stop: %s\n" % r.message)

    def test_3_alarm_during_motion(self):
        p = self.peer
        move = Streamer(p, 0, 0.3, 3.0)
        t0 = time.time()
        move.start()
        self.assertTrue(p.wait_for(lambda: p.joints[-1][1][0] > move.q0[0] + 0.01, 5.0), "the arm did not start moving")
        stops_before = emulator_state()["stops"]
        t_alarm = time.time()
        self.assertEqual(ctl("alarm 4100"), "ok alarm 4100")
        seen = p.wait_for(lambda: p.status.in_error.val == TriState.TRUE and p.status.error_code == 4100, 0.5)
        move.halt.set()  # as the trajectory node does on in_error
        move.join()
        self.assertTrue(seen, "robot_status: %s" % p.status)
        t_seen = next(t for t, s in p.since("statuses", t_alarm) if s.in_error.val == TriState.TRUE)
        self.assertEqual(p.status.drives_powered.val, TriState.FALSE)
        self.assertEqual(p.status.motion_possible.val, TriState.FALSE)
        # The alarm empties the queue (counted by the emulator); the arm comes to rest where that
        # stop left it (the increments in the controller's dead time and servo lag then, about
        # 0.15 s of motion and the lag's settling), and nothing more.
        time.sleep(0.5)
        stopped = self.assert_at_rest(0.5)
        at = emulator_state()
        self.assertGreater(at["stops"], stops_before, "the alarm did not empty the queue: %s" % at)
        off = max(abs(a - b) for a, b in zip(at["stop_rest"], stopped))
        coast = max(abs(a - b) for a, b in zip(at["stop_at"], stopped))
        sys.stderr.write("\nTCP alarm: the arm coasted %.4f rad after the alarm, the motion committed then\n" % coast)
        self.assertLess(off, 1e-5, "the arm is %.2e rad from where the alarm's stop brings it to rest" % off)
        self.assertLess(stopped[0], move.goal[0] - 0.05, "the arm went on towards the goal")
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.FALSE, 1.0))
        # Points the driver still had: NOT_READY 5001 ALARM from the firmware, if any were sent.
        refused = [m for _, m in p.since("refused", t_alarm)]
        self.assertTrue(all(m.result == 5 and m.subcode == 5001 for m in refused), [m.text for m in refused])
        self.assertFalse([m for _, m in p.since("refused", t0) if _ < t_alarm], "refusals before the alarm")
        r = p.enable()  # START_TRAJ_MODE resets a resettable alarm
        self.assertTrue(r.success, r.message)
        self.assertTrue(p.wait_for(lambda: p.status.in_error.val == TriState.FALSE and p.status.error_code == 0, 1.0))
        sys.stderr.write("\nTCP alarm 4100: robot_status in_error %.3f s after the alarm; the arm coasted %.5f rad and stopped at joint 1 %+.4f rad of its start (goal %+.1f); %d points refused after it\n"
                         % (t_seen - t_alarm, coast, stopped[0] - move.q0[0], 0.3, len(refused)))

    def test_3c_refused_increment_5012(self):
        """`reject-increment`: the controller refuses the next increment during streamed motion
        (mpExRcsIncrementMove fails): MotoROS stops (bMpIncMoveError, StopMotion) and answers
        every later point NOT_READY 5012; the driver names it and ends the stream, robot_status
        shows motion_possible 0 with the drives on; the arm comes to rest where that stop left it;
        robot_enable (START_TRAJ_MODE) recovers at once and a new run completes."""
        p = self.peer
        move = Streamer(p, 0, 0.3, 3.0)
        move.start()
        self.assertTrue(p.wait_for(lambda: p.joints[-1][1][0] > move.q0[0] + 0.01, 5.0), "the arm did not start moving")
        stops_before = emulator_state()["stops"]
        t_fault = time.time()
        self.assertEqual(ctl("reject-increment"), "ok reject-increment")
        seen = p.wait_for(lambda: any(m.subcode == 5012 for _, m in p.since("refused", t_fault)), 2.0)
        move.halt.set()  # as the trajectory node does on a refusal
        move.join()
        self.assertTrue(seen, "no 5012: %s" % [m.text for _, m in p.since("refused", t_fault)])
        m = next(m for _, m in p.since("refused", t_fault) if m.subcode == 5012)
        text = "NOT_READY (5) / 5012 INC_MOVE_ERROR: the controller rejected an increment; call robot_enable"
        self.assertEqual((m.request, m.result, m.text), ("joint_command point", 5, text))
        line = "joint_command point: REFUSED: MotoROS refused joint_command point %d: %s" % (m.sequence, text)
        self.assertTrue(p.wait_for(lambda: any(x == line for _, x in p.since("results", t_fault)), 1.0), p.since("results", t_fault))
        self.assertTrue(p.wait_for(lambda: p.status.motion_possible.val == TriState.FALSE, 1.0), "robot_status: %s" % p.status)
        self.assertEqual((p.status.drives_powered.val, p.status.in_error.val), (TriState.TRUE, TriState.FALSE))
        time.sleep(0.5)  # the dead time and the servo lag play out
        stopped = self.assert_at_rest(0.5)
        at = emulator_state()
        self.assertGreater(at["stops"], stops_before, "the refusal did not empty the queue: %s" % at)
        off = max(abs(a - b) for a, b in zip(at["stop_rest"], stopped))
        self.assertLess(off, 1e-5, "the arm is %.2e rad from where the refusal's stop brings it to rest" % off)
        self.assertLess(stopped[0], move.goal[0] - 0.05, "the arm went on towards the goal")
        self.assertEqual(ctl("status").split(" subcode=")[1].split()[0], "5012")
        t_enable = time.time()
        r = p.enable()
        self.assertTrue(r.success, r.message)
        enable_s = time.time() - t_enable
        self.assertTrue(p.wait_for(lambda: p.status.motion_possible.val == TriState.TRUE, 1.0), "robot_status: %s" % p.status)
        p.end_stream()
        again = Streamer(p, 0, -0.1, 1.0)
        t_run = time.time()
        again.start()
        again.join()
        self.assertTrue(p.wait_for(lambda: abs(p.joints[-1][1][0] - again.goal[0]) < 1e-4, 3.0),
                        "the new run did not reach its goal: %s vs %s" % (p.q(), again.goal))
        self.assertFalse(p.since("refused", t_run), "the new run was refused")
        p.end_stream()
        time.sleep(0.5)  # at rest for the next test: the dead time and the servo lag play out
        sys.stderr.write("\nTCP refused increment: %s (point %d, %.3f s after reject-increment); robot_enable took %.3f s; "
                         "a new run reached its goal\n" % (text, m.sequence, next(t for t, x in p.since("refused", t_fault)) - t_fault, enable_s))

    def test_3b_start_off_the_commanded_position_3011(self):
        p = self.peer
        q0 = emulator_q()
        self.assertEqual(ctl("offset 0.001"), "ok offset 0.001")
        try:
            self.assertTrue(p.wait_for(lambda: abs(p.joints[-1][1][0] - q0[0] - 0.001) < 1e-6, 1.0), "joint_states not offset")
            t0 = time.time()
            p.send(p.q(), ZERO, 0.0)
            self.assertTrue(p.wait_for(lambda: bool(p.since("refused", t0)), 2.0), "no motion_refused")
            m = p.since("refused", t0)[0][1]
            text = "INVALID (3) / 3011 DATA_START_POS: Trajectory start position doesn't match current robot position"
            self.assertEqual((m.request, m.sequence, m.result, m.subcode, m.text), ("joint_command point", 0, 3, 3011, text))
            self.assertTrue(p.wait_for(lambda: any(x == "joint_command point: REFUSED: MotoROS refused joint_command point 0: " + text
                                                   for _, x in p.since("results", t0)), 1.0), p.since("results", t0))
            self.assertFalse([s for _, s in p.since("statuses", t0) if s.in_error.val != TriState.FALSE or s.error_code != 0],
                             "robot_status showed an error")
            self.assert_at_rest(0.3, q0)
        finally:
            self.assertEqual(ctl("offset 0"), "ok offset 0")
        self.assertTrue(p.wait_for(lambda: abs(p.joints[-1][1][0] - q0[0]) < 1e-6, 1.0))
        t1 = time.time()
        p.send(p.q(), ZERO, 0.0)
        self.assertTrue(p.wait_for(lambda: any(x.startswith("joint_command: ACCEPTED: point streaming started") for _, x in p.since("results", t1)), 1.0))
        time.sleep(0.3)
        self.assertFalse(p.since("refused", t1), "the start at the true position was refused")
        p.end_stream()
        sys.stderr.write("\nTCP offset: %s\n" % text)

    def test_4_drop_state_reconnects(self):
        p = self.peer
        q0 = emulator_q()
        t_drop = time.time()
        r = ctl("drop")
        self.assertTrue(re.match(r"ok drop [2-9]", r), r)
        ok = p.wait_for(lambda: any("%s:%d" % (HOST, STATE_PORT) in m for m in self.peer.driver_logs(t_drop)), 3.0)
        self.assertTrue(ok, "no error naming %s:%d; driver logs: %s" % (HOST, STATE_PORT, p.driver_logs(t_drop, Log.INFO)))
        # joint_states flow again (at 40 Hz) within a few seconds.
        self.assertTrue(p.wait_for(lambda: p.joints[-1][0] > t_drop + 0.3, 5.0), "no joint_states after the drop")
        t1 = time.time()
        time.sleep(1.0)
        rate = len(p.since("joints", t1)) / (time.time() - t1)
        self.assertGreater(rate, 30.0, "joint_states at %.1f Hz after the reconnect" % rate)
        times = [t for t, _ in p.since("joints", t_drop - 0.5)]
        gap = max(b - a for a, b in zip(times, times[1:]))
        # The arm did not move.
        self.assert_at_rest(0.3, q0)
        self.assertLess(max(abs(a - b) for a, b in zip(p.q(), q0)), 1e-6)
        self.assertTrue(rosnode.rosnode_ping(DRIVER, max_count=1, verbose=False))
        log = next(m for m in p.driver_logs(t_drop) if "%s:%d" % (HOST, STATE_PORT) in m)
        sys.stderr.write("\nTCP drop: `%s`; joint_states gap %.3f s, then %.1f Hz\n" % (log, gap, rate))

    def test_5_drop_motion_link_reconnects_by_itself(self):
        p = self.peer
        t_drop = time.time()
        self.assertTrue(ctl("drop").startswith("ok drop"))
        time.sleep(3.0)  # "a few seconds": the driver notices and reconnects on its own
        t_enable = time.time()
        named = "%s:%d" % (HOST, MOTION_PORT)

        def mentions(until):
            lines = [(t, x) for t, x in p.since("results", t_drop)]
            lines += [(t, l.msg) for t, l in p.since("logs", t_drop) if l.name == DRIVER and l.level >= Log.WARN]
            return [x for t, x in sorted(lines) if t < until and named in x]
        before = mentions(t_enable)
        r = p.enable()
        time.sleep(0.2)
        sys.stderr.write("\nTCP drop, motion link: before robot_enable: %s; robot_enable: %s (%s); after: %s\n"
                         % (before, r.success, r.message, mentions(time.time())[len(before):]))
        self.assertTrue(r.success, "the first robot_enable %.1f s after the drop failed: %s" % (t_enable - t_drop, r.message))
        self.assertTrue(before, "the lost motion link (%s) was not reported within 3 s of the drop" % named)

    def test_6_garbage_from_a_second_motion_client(self):
        p = self.peer
        p.stop_motion()
        q0 = emulator_q()
        t0 = time.time()
        s = socket.create_connection((HOST, MOTION_PORT), timeout=2.0)
        replies = []
        try:
            # At once: the driver notices the takeover within 0.1 s and takes its link back after
            # its 0.25 s back-off. One recv is one message (MotionServer.c ~328-404): 32 bytes
            # whose type field (bytes 4-7) is no known type get 3003; 15 bytes, under the 16 of
            # prefix and header, 3001; a JOINT_TRAJ_PT_FULL header with 4 of its 136 body bytes
            # 3001 at once.
            expected = (3003, 3001, 3001)
            cases = (b"\xde\xad\xbe\xef" * 8, b"hello MotoROS\r\n", struct.pack("<5i", 16, 14, 2, 0, 0))
            for garbage, want in zip(cases, expected):
                s.sendall(garbage)
                reply = recv_exact(s, 76, 2.0)
                self.assertEqual(len(reply), 76, "reply to %r: %r" % (garbage, reply))
                length, msg_type, comm, code, group, seq, command, result, subcode = struct.unpack("<9i", reply[:36])
                replies.append((msg_type, result, subcode))
                self.assertEqual((length, msg_type, comm, code), (72, 2002, 3, 1))
                self.assertEqual((result, subcode), (3, want), "garbage %r: result %d subcode %d" % (garbage, result, subcode))
        finally:
            s.close()
        self.assert_at_rest(0.3, q0)
        self.assertTrue(rosnode.rosnode_ping(DRIVER, max_count=1, verbose=False))
        self.assertTrue(p.wait_for(lambda: p.joints[-1][0] > time.time() - 0.1, 1.0), "joint_states stopped")
        # The driver takes its link back and streams again. robot_enable is retried (0.5 s
        # apart, past the driver's 0.25 s reconnect back-off) when it first finds the taken-over
        # connection closed: that the driver notices only then is test 5's finding.
        attempts = [p.enable()]
        while not attempts[-1].success and len(attempts) < 3:
            time.sleep(0.5)
            attempts.append(p.enable())
        self.assertTrue(attempts[-1].success, [a.message for a in attempts])
        move = Streamer(p, 1, 0.02, 0.5)
        move.start()
        move.join()
        self.assertTrue(p.wait_for(lambda: abs(p.joints[-1][1][1] - move.goal[1]) < 1e-5, 3.0), "the move after the takeover did not arrive")
        p.end_stream()
        self.assertFalse(p.since("refused", t0), "refused points after the takeover")
        sys.stderr.write("\nTCP second motion client (idle): garbage answered %s; robot_enable after it: %s\n"
                         % (replies, [a.message for a in attempts]))

    def test_7_second_motion_client_during_motion(self):
        p = self.peer
        t0 = time.time()
        move = Streamer(p, 0, -0.1, 2.0)
        move.start()
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.TRUE, 2.0))
        time.sleep(0.3)
        s = socket.create_connection((HOST, MOTION_PORT), timeout=2.0)
        try:
            s.sendall(b"\xde\xad\xbe\xef" * 8)
            s.settimeout(2.0)
            try:
                data = s.recv(100)
            except ConnectionResetError:
                data = b""
            self.assertEqual(data, b"", "the second client was served during motion: %r" % data)
        finally:
            s.close()
        move.join()
        self.assertTrue(p.wait_for(lambda: abs(p.joints[-1][1][0] - move.goal[0]) < 1e-5, 3.0), "the motion did not reach its goal: %s" % p.q())
        p.end_stream()
        bad = [x for _, x in p.since("results", t0) if "ACCEPTED" not in x]
        self.assertFalse(bad, bad)
        self.assertFalse(p.since("refused", t0))

    def test_8_garbage_on_the_state_port(self):
        p = self.peer
        t0 = time.time()
        s = socket.create_connection((HOST, STATE_PORT), timeout=2.0)
        try:
            s.sendall(b"\xde\xad\xbe\xef" * 64)
            frame = recv_exact(s, 148, 2.0)
            self.assertEqual(struct.unpack("<4i", frame[:16]), (144, 15, 1, 0), "first state frame")
            s.sendall(b"garbage" * 100)
            time.sleep(1.0)
        finally:
            s.close()
        rate = len(p.since("joints", t0 + 0.2)) / (time.time() - t0 - 0.2)
        self.assertGreater(rate, 30.0, "driver joint_states at %.1f Hz" % rate)
        self.assertFalse(p.driver_logs(t0), "driver errors: %s" % p.driver_logs(t0))

    def test_9_driver_alive_and_publishing(self):
        p = self.peer
        self.assertTrue(rosnode.rosnode_ping(DRIVER, max_count=1, verbose=False), "the driver died")
        t0 = time.time()
        time.sleep(1.0)
        js = len(p.since("joints", t0))
        st = len(p.since("statuses", t0))
        self.assertGreater(js, 30, "joint_states in 1 s: %d" % js)
        self.assertGreater(st, 30, "robot_status in 1 s: %d" % st)
        sys.stderr.write("\nTCP end: driver alive, %d joint_states and %d robot_status in 1 s\n" % (js, st))


if __name__ == "__main__":
    rospy.init_node("e2e_tcp_peer", anonymous=True)
    rostest.rosrun("motomini_dik", "e2e_tcp_faults", TcpFaults, sys.argv)
