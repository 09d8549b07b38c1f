#!/usr/bin/env python3
"""The driver's link rules over real TCP (rostest peer of test/e2e_tcp_stop_first.test,
e2e_tcp_disable_shutdown.test, e2e_tcp_slow_enable.test and e2e_tcp_hostile.test; the
`~scenario` parameter picks the test case). The native motoros_driver (launch/motoros_driver.launch)
runs against the emulated YRC1000micro (motoros_sim, default ports 50240-50243); its motion port
is set to 127.0.0.1:30244, where this peer runs a recording proxy to the emulator's 50240: every
frame the driver sends is logged per connection (so the test sees exactly what goes on the wire,
in order), and the proxy can cut the connection (both sides closed: the emulator sees its motion
client go, the driver sees EOF) or stay closed (connections refused). Faults on the emulator
through its control port (127.0.0.1:50243). docs/motoros-driver.md states the rules checked.

stop_first
  1 a raw simple_message client (no driver) enables, streams a move of joint 1, closes the
    connection mid-stream and connects again WITHOUT STOP_MOTION: the emulator plays the kept
    queue (MotoROS' Ros_MotionServer_StopConnection keeps it): the tool moves more than 5 mm in
    the second after the reconnect, nothing being sent; so the check of step 2 can fail;
  2 the driver's first connection (through the proxy) begins with STOP_MOTION; a streamed move,
    cut mid-stream by the proxy: the driver reconnects by itself, STOP_MOTION is again the first
    frame, and the tool moves less than 0.5 mm from the reconnect on (the increments already
    executing); every connection's first frame is STOP_MOTION.
disable_shutdown
  robot_disable sends exactly STOP_MOTION, STOP_TRAJ_MODE (trajectory mode off, servos on);
  SIGTERM to the driver sends exactly STOP_MOTION, STOP_TRAJ_MODE before it exits.
cable_shutdown
  a pulled cable during a streamed move, SIGTERM to the driver, the cable plugged in 1 s later:
  the driver still sends STOP_MOTION, STOP_TRAJ_MODE once the link is back (trajectory mode off).
reenable
  robot_disable then robot_enable, and a streamed move of joint 1 at once, three times: the
  emulator's INIT_ROS pulses OT#889 0.1 s after the job starts (--init-ros-pulse-delay-s 0.1),
  after START_TRAJ_MODE's SUCCESS, emptying the queue and refusing points (5009) for 50 ms; the
  driver's first point waits for a stable motion-ready (CHECK_MOTION_READY polled), so no
  refusal reaches motion_refused and each move ends at its goal.
slow_enable
  `enable-delay 14`: robot_enable succeeds after ~14 s (the bound is 25 s), progress logged each
  second; a stop_motion called meanwhile answers within 1 s; `init-ros missing`: NOT_READY 5008
  with a text pointing at the INIT_ROS job on the pendant (not "robot_enable starts it").
hostile
  a reply with a bad header, no reply, a controller that accepts and closes, a ROBOT_STATUS value
  outside the enum, each during a streamed move: named in the log (address, port, what came,
  what was expected), ~command_result says LINK FAULT (never ACCEPTED for it), motion_refused
  carries result -1 LINK_FAULT, the arm stopped; stop_motion answers within 1 s without a reply;
  accept-and-close gives at most ~1 attempt per second and a few log lines, not thousands.
Figures are printed (rostest --text shows them). Only 127.0.0.1; every wait bounded.
"""
import os
import re
import signal
import socket
import struct
import sys
import threading
import time
import unittest
from xmlrpc.client import ServerProxy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from e2e_tcp_peer import DRIVER, HOST, ZERO, Peer, Streamer, ctl, cycloid, emulator_q, emulator_state  # noqa: E402

import rosgraph  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from industrial_msgs.msg import TriState  # noqa: E402
from rosgraph_msgs.msg import Log  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from arm_clearance import Arm  # noqa: E402

EMULATOR_MOTION = 50240
PROXY_PORT = 30244
PROXY = "%s:%d" % (HOST, PROXY_PORT)
STOP_MOTION, START_TRAJ_MODE, STOP_TRAJ_MODE = 200111, 200121, 200122
NAMES = {200101: "CHECK_MOTION_READY", 200111: "STOP_MOTION", 200113: "STOP_SERVOS",
         200121: "START_TRAJ_MODE", 200122: "STOP_TRAJ_MODE"}
ARM = Arm()
# The emulator's transport latency (0.18 s, plant.rs) and servo settling (5 x 0.02 s): the
# increments already executing at a cut are done after this (s).
SETTLE_S = 0.3


def tool_mm(a, b):
    """Distance between the tool positions at joint vectors a and b (mm)."""
    pa, pb = ARM.tool(a), ARM.tool(b)
    return 1000.0 * sum((x - y) ** 2 for x, y in zip(pa, pb)) ** 0.5


def cycloid_tool_speed_mm_s(q0, joint, amplitude, duration, until_s):
    """The highest tool speed (mm/s) of `cycloid(q0, joint, amplitude, duration, t)` for t in
    [0, until_s], sampled every ms: how fast the emulator plays a queue of that move."""
    dt = 0.001
    ts = [k * dt for k in range(int(until_s / dt) + 1)]
    qs = [cycloid(q0, joint, amplitude, duration, t)[0] for t in ts]
    return max(tool_mm(a, b) for a, b in zip(qs, qs[1:])) / dt


def wait_stop_counted(since_stops, timeout):
    """Waits until the emulator has emptied its queue more often than `since_stops`: (the
    wall-clock time it was first seen, that state), or (None, last state)."""
    end = time.time() + timeout
    while True:
        state = emulator_state()
        if state["stops"] > since_stops:
            return time.time(), state
        if time.time() > end:
            return None, state
        time.sleep(0.01)


def assert_rests_at_stop(case, timeout=2.0):
    """The arm comes to rest where the emulator's last stop said it would (`stop_rest`: the
    motion committed when the queue was emptied), within 0.02 mm at the tool: nothing queued
    played after that stop. Returns the final state."""
    end = time.time() + timeout
    while True:
        state = emulator_state()
        off_mm = tool_mm(state["q"], state["stop_rest"])
        if off_mm < 0.02 or time.time() > end:
            break
        time.sleep(0.05)
    case.assertLess(off_mm, 0.02, "the arm is %.3f mm from where the last stop brings it to rest: %s" % (off_mm, state))
    return state


def status():
    line = ctl("status")
    assert line.startswith("ok "), line
    return dict(kv.split("=", 1) for kv in line[3:line.index(" q=[")].split())


def read_frame(s):
    """One simple_message frame from socket s (blocking): the bytes, or None at EOF."""
    head = b""
    while len(head) < 4:
        c = s.recv(4 - len(head))
        if not c:
            return None
        head += c
    n = struct.unpack("<i", head)[0]
    if n < 12 or n > 1020:
        return None
    body = b""
    while len(body) < n:
        c = s.recv(n - len(body))
        if not c:
            return None
        body += c
    return head + body


def frame_name(f):
    ty = struct.unpack_from("<i", f, 4)[0]
    if ty == 2001:
        return NAMES.get(struct.unpack_from("<i", f, 24)[0], "CTRL?")
    if ty == 14:
        return "POINT %d" % struct.unpack_from("<i", f, 20)[0]
    return "type %d" % ty


class Proxy(object):
    """127.0.0.1:30244 -> the emulator's motion port; logs the driver's frames per connection."""

    def __init__(self):
        self.lock = threading.Lock()
        self.log = []  # (connection, time, name)
        self.connections = 0
        self.accepted = {}  # connection -> (time, emulator state) when it was accepted
        self.pair = None
        self.listener = None

    def start(self):
        self.listener = socket.socket()
        self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.listener.bind((HOST, PROXY_PORT))
        self.listener.listen(8)
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                down, _ = self.listener.accept()
            except OSError:
                return
            with self.lock:
                self.connections += 1
                n = self.connections
            self.accepted[n] = (time.time(), emulator_state())
            try:
                up = socket.create_connection((HOST, EMULATOR_MOTION), timeout=2.0)
            except OSError:
                down.close()
                continue
            for s in (up, down):
                s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                s.settimeout(None)
            with self.lock:
                self.pair = (down, up)
            threading.Thread(target=self._pump, args=(n, down, up, True), daemon=True).start()
            threading.Thread(target=self._pump, args=(n, up, down, False), daemon=True).start()

    def _pump(self, n, src, dst, from_driver):
        while True:
            try:
                f = read_frame(src)
            except OSError:
                f = None
            if f is None:
                for s in (src, dst):
                    try:
                        s.shutdown(socket.SHUT_RDWR)
                    except OSError:
                        pass
                    s.close()
                return
            if from_driver:
                with self.lock:
                    self.log.append((n, time.time(), frame_name(f)))
            try:
                dst.sendall(f)
            except OSError:
                src.close()
                return

    def cut(self):
        """Closes the current connection on both sides."""
        with self.lock:
            pair = self.pair
        for s in pair or ():
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def frames(self, connection=None, since=0.0):
        with self.lock:
            return [(c, name) for c, t, name in self.log if t >= since and (connection is None or c == connection)]


class RawClient(object):
    """A bare simple_message client on the emulator's motion port (what the driver must not be)."""

    def __init__(self):
        self.s = socket.create_connection((HOST, EMULATOR_MOTION), timeout=20.0)
        self.s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def request(self, frame):
        self.s.sendall(frame)
        f = read_frame(self.s)
        assert f is not None, "the emulator closed the raw connection"
        return struct.unpack_from("<i", f, 16 + 12)[0]  # result

    def ctrl(self, command):
        return self.request(struct.pack("<iiiiiii10f", 64, 2001, 2, 0, 0, 0, command, *([0.0] * 10)))

    def point(self, seq, q, qd, t):
        pos, vel = list(q) + [0.0] * 4, list(qd) + [0.0] * 4
        frame = struct.pack("<iiiiiiif10f10f10f", 148, 14, 2, 0, 0, seq, 7, t, *pos, *vel, *([0.0] * 10))
        while True:
            r = self.request(frame)
            if r != 1:  # BUSY: resend
                return r
            time.sleep(0.005)

    def close(self):
        self.s.close()


class Link(unittest.TestCase):
    peer = None
    proxy = None

    @classmethod
    def setUpClass(cls):
        cls.proxy = Proxy()
        if rospy.get_param("~scenario") != "stop_first":
            cls.proxy.start()
        cls.peer = Peer()
        cls.disable = rospy.ServiceProxy("robot_disable", Trigger)

    def wait_first_link(self, timeout=10.0):
        """The driver's first connection through the proxy, its STOP_MOTION answered."""
        p = self.peer
        ok = p.wait_for(lambda: len(self.proxy.frames(1)) >= 1, timeout)
        self.assertTrue(ok, "the driver never connected to the proxy")
        self.assertEqual(self.proxy.frames(1)[0], (1, "STOP_MOTION"))
        time.sleep(0.2)

    def wait_linked(self, since, timeout=8.0):
        p = self.peer
        ok = p.wait_for(lambda: any("STOP_MOTION confirmed" in m for m in p.driver_logs(since, Log.INFO)), timeout)
        self.assertTrue(ok, "the driver did not connect: %s" % p.driver_logs(since, Log.INFO)[-5:])

    def enabled(self):
        p = self.peer
        for _ in range(3):
            if p.enable().success:
                break
            time.sleep(0.5)
        self.assertTrue(p.wait_for(lambda: p.status.motion_possible.val == TriState.TRUE, 5.0), "not ready: %s" % p.status)

    def moving_stream(self, amplitude=0.4, duration=4.0):
        p = self.peer
        st = Streamer(p, 0, amplitude, duration)
        st.start()
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.TRUE, 3.0), "no motion")
        time.sleep(0.8)
        return st

    def assert_stopped(self, settle_s=0.6, window_s=0.5):
        time.sleep(settle_s)
        a = emulator_q()
        time.sleep(window_s)
        b = emulator_q()
        moved = tool_mm(a, b)
        self.assertLess(moved, 0.05, "the arm still moves: %.3f mm in %.1f s" % (moved, window_s))

    def lines(self, since, text):
        p = self.peer
        return [m for _, m in p.since("results", since) if text in m]

    # ------------------------------------------------------------------------------------------
    def test_stop_first(self):
        if rospy.get_param("~scenario") != "stop_first":
            return
        p = self.peer
        # 1 the raw client: no STOP_MOTION after a reconnect, the kept queue plays.
        raw = RawClient()
        self.assertEqual(raw.ctrl(START_TRAJ_MODE), 0)
        q0 = emulator_q()
        self.assertEqual(raw.point(0, q0, ZERO, 0.0), 0)
        k = 1
        t_send = time.time()
        while time.time() - t_send < 1.2:
            q, qd = cycloid(q0, 0, 0.5, 3.0, 0.05 * k)
            self.assertEqual(raw.point(k, q, qd, 0.05 * k), 0)
            k += 1
        raw.close()
        time.sleep(SETTLE_S)
        at_close = emulator_q()
        time.sleep(0.5)
        before = emulator_q()
        idle_mm = tool_mm(at_close, before)
        raw = RawClient()
        time.sleep(SETTLE_S)
        start = emulator_q()
        time.sleep(1.0)
        replayed = emulator_q()
        replay_mm = tool_mm(start, replayed)
        self.assertEqual(raw.ctrl(STOP_MOTION), 0)
        raw.close()
        sys.stderr.write("\nraw client: %.3f mm while no connection, %.1f mm played after the reconnect\n" % (idle_mm, replay_mm))
        self.assertLess(idle_mm, 0.5, "the emulator fed increments with no motion connection")
        self.assertGreater(replay_mm, 5.0, "the emulator did not replay its kept queue: the test below could not fail")

        # 2 the driver, through the proxy.
        self.proxy.start()
        self.wait_first_link()
        self.enabled()
        # Points well ahead of time (the driver's 20-point queue, 0.1 s apart): the
        # controller's queue fills (200 increments, 0.8 s), as with the raw client.
        q0 = p.q()
        p.send(q0, ZERO, 0.0)
        for k in range(1, 21):
            q, qd = cycloid(q0, 0, 0.5, 3.0, 0.1 * k)
            p.send(q, qd, 0.1 * k)
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.TRUE, 3.0), "no motion")
        time.sleep(1.0)
        stops_before = emulator_state()["stops"]
        t_cut = time.time()
        self.proxy.cut()
        ok = p.wait_for(lambda: self.proxy.connections >= 2 and len(self.proxy.frames(2)) >= 1, 3.0)
        self.assertTrue(ok, "the driver did not reconnect: %s" % self.proxy.frames())
        t_accept, at_accept = self.proxy.accepted[2]
        # The driver's STOP_MOTION reaches the emulator (its queue emptied: counted).
        t_seen, at_stop = wait_stop_counted(stops_before, 3.0)
        self.assertIsNotNone(t_seen, "the driver's STOP_MOTION never emptied the emulator's queue: %s" % at_stop)
        time.sleep(SETTLE_S)
        start = emulator_q()
        time.sleep(1.0)
        end = emulator_q()
        after_mm = tool_mm(start, end)
        frames2 = self.proxy.frames(2)
        self.assertEqual(frames2[0], (2, "STOP_MOTION"), frames2)
        self.assertLess(after_mm, 0.05, "the kept queue played after the driver's reconnect")
        final = assert_rests_at_stop(self)
        # What the model committed, from the accept on: the servo lag's tail then (accept's q to
        # its rest), and the kept queue played from the accept until STOP_MOTION, at most at the
        # move's speed over the time it took the peer to see the stop counted (a bound that
        # grows with a loaded machine's delays instead of failing on them).
        lag_mm = tool_mm(at_accept["q"], at_accept["rest"])
        played_mm = tool_mm(at_accept["rest"], final["stop_rest"])
        speed_mm_s = cycloid_tool_speed_mm_s(q0, 0, 0.5, 3.0, 2.0)
        window_s = t_seen - t_accept
        total_mm = tool_mm(at_accept["q"], end)
        sys.stderr.write("driver: reconnected %.3f s after the cut; STOP_MOTION counted %.3f s after the accept; the tool "
                         "moved %.2f mm from the accept on (%.2f mm the servo lag had committed, %.2f mm of kept queue "
                         "played before STOP_MOTION: at most %.0f mm/s x %.3f s = %.2f mm) and %.3f mm in the second "
                         "after the settle; connection 2: %s\n"
                         % (t_accept - t_cut, window_s, total_mm, lag_mm, played_mm, speed_mm_s, window_s,
                            speed_mm_s * window_s, after_mm, frames2[:4]))
        self.assertLessEqual(played_mm, speed_mm_s * window_s + 0.05,
                             "the kept queue played %.2f mm before STOP_MOTION, more than %.0f mm/s over %.3f s"
                             % (played_mm, speed_mm_s, window_s))
        for c in range(1, self.proxy.connections + 1):
            fr = self.proxy.frames(c)
            if fr:
                self.assertEqual(fr[0][1], "STOP_MOTION", "connection %d: %s" % (c, fr[:3]))
        self.assertTrue(self.lines(t_cut, "driver: LINK FAULT") or self.lines(t_cut, "driver: STOPPED"),
                        "the interrupted stream is not reported: %s" % p.since("results", t_cut))

    def test_disable_shutdown(self):
        if rospy.get_param("~scenario") != "disable_shutdown":
            return
        p = self.peer
        self.wait_first_link()
        self.enabled()
        t = time.time()
        r = self.disable()
        self.assertTrue(r.success, r.message)
        sent = [n for _, n in self.proxy.frames(since=t)]
        self.assertEqual(sent, ["STOP_MOTION", "STOP_TRAJ_MODE"])
        s = status()
        self.assertEqual((s["traj_mode"], s["servo"]), ("off", "on"), s)
        self.enabled()
        pid = ServerProxy(rosgraph.Master("/peer").lookupNode(DRIVER)).getPid("/peer")[2]
        t = time.time()
        os.kill(pid, signal.SIGTERM)
        end = time.time() + 10.0
        while time.time() < end:
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.05)
        exited_s = time.time() - t
        sent = [n for _, n in self.proxy.frames(since=t)]
        sys.stderr.write("\nSIGTERM: driver exited after %.2f s having sent %s\n" % (exited_s, sent))
        self.assertLess(exited_s, 10.0, "the driver did not exit")
        self.assertEqual(sent, ["STOP_MOTION", "STOP_TRAJ_MODE"])
        self.assertEqual(status()["traj_mode"], "off")

    def test_cable_shutdown(self):
        """A pulled cable (`cable pull`: nothing read, written or accepted, nothing closed) during
        a streamed move, SIGTERM to the driver, the cable plugged in again 1 s later: the driver
        keeps trying and, once the link is back, still sends STOP_MOTION, STOP_TRAJ_MODE: the
        controller leaves trajectory mode; the driver exits within its retry bound (3 s) plus
        the replies' bounds."""
        if rospy.get_param("~scenario") != "cable_shutdown":
            return
        self.wait_first_link()
        self.enabled()
        st = self.moving_stream()
        self.assertTrue(ctl("cable pull").startswith("ok"))
        time.sleep(1.5)
        st.halt.set()
        pid = ServerProxy(rosgraph.Master("/peer").lookupNode(DRIVER)).getPid("/peer")[2]
        t = time.time()
        os.kill(pid, signal.SIGTERM)
        time.sleep(1.0)
        self.assertEqual(status()["traj_mode"], "on", "still in trajectory mode while the cable is out")
        self.assertTrue(ctl("cable plug").startswith("ok"))
        end = time.time() + 12.0
        while time.time() < end:
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.05)
        exited_s = time.time() - t
        sent = [n for _, n in self.proxy.frames(since=t)]
        s = status()
        sys.stderr.write("\ncable pulled, SIGTERM, plugged 1 s later: driver exited after %.2f s having sent %s; emulator traj_mode=%s\n"
                         % (exited_s, sent, s["traj_mode"]))
        self.assertLess(exited_s, 10.0, "the driver did not exit")
        self.assertIn("STOP_TRAJ_MODE", sent)
        self.assertEqual(s["traj_mode"], "off", "the controller left in trajectory mode: %s" % s)

    def test_slow_enable(self):
        if rospy.get_param("~scenario") != "slow_enable":
            return
        p = self.peer
        self.wait_first_link()
        self.assertTrue(ctl("enable-delay 14").startswith("ok"))
        out = {}

        def enable():
            t = time.time()
            out["r"] = p.enable()
            out["s"] = time.time() - t
        t0 = time.time()
        th = threading.Thread(target=enable, daemon=True)
        th.start()
        time.sleep(2.0)
        t = time.time()
        stop = p.stop_motion()
        stop_s = time.time() - t
        th.join(30.0)
        self.assertFalse(th.is_alive(), "robot_enable hangs")
        progress = [m for m in p.driver_logs(t0, Log.INFO) if "waiting for START_TRAJ_MODE's reply" in m]
        sys.stderr.write("\nenable-delay 14: robot_enable %s after %.1f s, %d progress lines; stop_motion meanwhile answered %d in %.2f s\n"
                         % (out["r"].success, out["s"], len(progress), stop.code.val, stop_s))
        self.assertTrue(out["r"].success, out["r"].message)
        self.assertGreater(out["s"], 13.0)
        self.assertGreaterEqual(len(progress), 11, progress)
        self.assertLess(stop_s, 1.0)
        # INIT_ROS missing: 5008, pointing at the job.
        for c in ("enable-delay 1", "init-ros missing"):
            self.assertTrue(ctl(c).startswith("ok"), c)
        self.assertTrue(self.disable().success)
        r = p.enable()
        self.assertFalse(r.success)
        self.assertIn("5008 NOT_STARTED", r.message)
        self.assertIn("INIT_ROS exists on the pendant", r.message)
        self.assertNotIn("robot_enable starts it", r.message)
        self.assertTrue(ctl("init-ros present").startswith("ok"))

    def test_reenable(self):
        if rospy.get_param("~scenario") != "reenable":
            return
        p = self.peer
        self.wait_first_link()
        self.enabled()
        for k in range(3):
            self.assertTrue(self.disable().success)
            stops = emulator_state()["stops"]
            t = time.time()
            r = p.enable()
            enable_s = time.time() - t
            self.assertTrue(r.success, r.message)
            st = Streamer(p, 0, 0.05 if k % 2 == 0 else -0.05, 1.0)
            st.start()
            st.join(10.0)
            self.assertFalse(st.is_alive(), "the stream hangs")
            time.sleep(1.0)  # the queue played out, the servos settled
            at_rest = p.wait_for(lambda: p.status.in_motion.val == TriState.FALSE, 3.0)
            q = emulator_q()
            refused = [m for _, m in p.since("refused", t)]
            sent = [n for _, n in self.proxy.frames(since=t)]
            first = sent.index("POINT 0") if "POINT 0" in sent else len(sent)
            checks = sent[:first].count("CHECK_MOTION_READY")
            state = emulator_state()
            sys.stderr.write("\nre-enable %d: START_TRAJ_MODE %s in %.3f s; %d CHECK_MOTION_READY before POINT 0; "
                             "queue emptied %d times (OT#889's falling edge); joint 1 %.4f rad off the goal; refused %s\n"
                             % (k + 1, r.success, enable_s, checks, state["stops"] - stops, abs(q[0] - st.goal[0]),
                                [x.text for x in refused]))
            self.assertEqual([x.text for x in refused], [], "a refusal reached the user")
            self.assertGreaterEqual(checks, 2, sent[:first + 1])
            self.assertTrue(at_rest, "still moving")
            self.assertLess(abs(q[0] - st.goal[0]), 1e-3, "the move did not complete: %s vs %s" % (q, st.goal))

    def test_hostile(self):
        if rospy.get_param("~scenario") != "hostile":
            return
        p = self.peer
        self.wait_first_link()
        figures = []
        for mode, wanted in (("bad-header", ["bytes: 48000000 d2070000 03000000 00000000",
                                             "invalid header for type 2002 MOTOMAN_MOTION_REPLY: comm_type 3, reply_code 0"]),
                             ("none", ["no reply from %s within 0.5 s" % PROXY])):
            self.enabled()
            st = self.moving_stream()
            t = time.time()
            self.assertTrue(ctl("reply " + mode).startswith("ok"))
            ok = p.wait_for(lambda: self.lines(t, "driver: LINK FAULT"), 2.0)
            named_s = time.time() - t
            if mode == "none":
                ts = time.time()
                stop = p.stop_motion()
                stop_s = time.time() - ts
                figures.append("stop_motion without replies: code %d in %.2f s" % (stop.code.val, stop_s))
                self.assertLess(stop_s, 1.0)
            st.halt.set()
            self.assertTrue(ok, "%s: no LINK FAULT line: %s" % (mode, p.since("results", t)))
            line = self.lines(t, "driver: LINK FAULT")[0]
            down = " ".join(self.lines(t, "LINK DOWN")) + " " + " ".join(p.driver_logs(t))
            for w in wanted + [PROXY, "expected a MOTOMAN_MOTION_REPLY (2002, comm_type 3 SERVICE_REPLY, reply_code 1 SUCCESS)"]:
                self.assertIn(w, line + down, "%s: `%s` not named" % (mode, w))
            self.assertTrue(p.wait_for(lambda: any(m.result == -1 and m.result_name == "LINK_FAULT" for _, m in p.since("refused", t)), 1.0),
                            "%s: no LINK_FAULT on motion_refused" % mode)
            self.assertFalse([m for m in p.since("results", t) if m[1].startswith("joint_command: ACCEPTED")
                              and m[0] > t + named_s + 0.1], "points still ACCEPTED after the fault")
            self.assert_stopped()
            figures.append("reply %s: named after %.2f s" % (mode, named_s))
            self.assertTrue(ctl("reply normal").startswith("ok"))
            t = time.time()
            self.wait_linked(t, 8.0)
            figures.append("reply normal: linked again after %.2f s" % (time.time() - t))

        # A ROBOT_STATUS value outside the enum during motion.
        self.enabled()
        st = self.moving_stream()
        t = time.time()
        self.assertTrue(ctl("wire-status e_stopped 7").startswith("ok"))
        ok = p.wait_for(lambda: any("e_stopped = 7, expected 0 or 1" in m for m in p.driver_logs(t)), 1.0)
        named_s = time.time() - t
        st.halt.set()
        self.assertTrue(ok, p.driver_logs(t))
        self.assertTrue(any("127.0.0.1:50241" in m and "e_stopped = 7" in m for m in p.driver_logs(t)))
        self.assertTrue(p.wait_for(lambda: p.status.e_stopped.val == TriState.UNKNOWN, 1.0))
        self.assert_stopped()
        figures.append("e_stopped 7: named after %.2f s" % named_s)
        self.assertTrue(ctl("wire-status clear").startswith("ok"))

        # Accept and close at once, on the motion and the state port.
        t = time.time()
        n0 = self.proxy.connections
        for c in ("accept-close on", "drop"):
            self.assertTrue(ctl(c).startswith("ok"), c)
        time.sleep(20.0)
        attempts = self.proxy.connections - n0
        errors = [m for m in p.driver_logs(t) if "30244" in m or "50241" in m]
        figures.append("accept-close: %d motion connections and %d driver error lines in 20 s" % (attempts, len(errors)))
        self.assertLessEqual(attempts, 14)
        self.assertLessEqual(len(errors), 12, errors)
        self.assertTrue(ctl("accept-close off").startswith("ok"))
        t = time.time()
        self.wait_linked(t, 8.0)
        self.assertTrue(p.wait_for(lambda: p.joints and p.joints[-1][0] > time.time() - 0.2, 8.0), "no joint_states again")
        sys.stderr.write("\n" + "\n".join(figures) + "\n")


if __name__ == "__main__":
    rospy.init_node("e2e_tcp_link_peer", anonymous=True)
    rostest.rosrun("motomini_dik", "e2e_tcp_link", Link, sys.argv)
