#!/usr/bin/env python3
"""The controller goes away and comes back, over real TCP (rostest peer of
test/e2e_tcp_restart.test): launch/motoros_driver.launch robot_ip:=127.0.0.1 runs the native
driver alone, with NO emulator; this peer starts the emulated YRC1000micro itself
(<checkout>/scripts/motoros_sim, default ports 50240-50243 on 127.0.0.1, the checkout from
rospkg) as a subprocess in its own process group, so that it can SIGKILL it (a controller
switched off, a crash: no FIN-then-goodbye, no DISCONNECT) and start a fresh one. One test
method, its steps in order (tearDown kills the emulator whatever happened):

  1 no controller yet: the driver reports the refused connection naming 127.0.0.1:50240
    (a `driver: LINK DOWN: cannot connect to ...` line on ~command_result, latched, or an
    ERROR/WARN on rosout) within 2 s of the peer's first look; robot_enable fails within 2 s
    (never hangs) with a message naming 127.0.0.1:50240;
  2 the emulator starts (servos off, at its initial position): within a few seconds (the
    driver's back-off is at most 4 s) joint_states flow at ~40 Hz, robot_enable succeeds;
  3 a slow streamed move (zero-velocity start point at the current position, then 40 Hz
    points on joint_command, as e2e_tcp_peer.py's Streamer) and, once the arm moves, SIGKILL
    of the emulator: the driver reports the lost motion link naming 127.0.0.1:50240 within 2 s
    (and the lost state link naming 127.0.0.1:50241), ends the stream, answers rosnode ping,
    publishes no joint_states (it has none); the old stream's points keep coming and every one
    after the loss is refused by the driver itself (REJECTED: no stream, no start point), so
    nothing of it is ever sent again;
  4 a fresh emulator (servos off, back at its initial position): the driver reconnects by
    itself (its first frame STOP_MOTION) (joint_states again, and the motion link's `motion: connected to 127.0.0.1:50240`
    on rosout, without a request), robot_enable succeeds, the old stream's points (still
    coming) move nothing, and a new streamed move arrives at its goal. Nothing is refused by
    the controller in the whole run (no motion_refused but the driver's own LINK_FAULT for the
    stream the kill interrupted, no REFUSED line): no point of the old stream reached the new
    controller.
The old stream never sends its own last point: a cycloid ends at zero velocity, which PR #215
takes as the start point of a new stream (a real tracking node stops streaming when its state
goes stale; this peer keeps streaming on purpose, to see the driver drop the points).
Figures (detection and reconnect times) are printed (rostest --text shows them). Only
127.0.0.1; every wait bounded.
"""
import math
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import unittest
from xmlrpc.client import ServerProxy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import motoros_msgs  # noqa: E402,F401  (generates every msg/ package)

import rosgraph  # noqa: E402
import rosnode  # noqa: E402
import rospkg  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from industrial_msgs.msg import RobotStatus, TriState  # noqa: E402
from rosgraph_msgs.msg import Log  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint  # noqa: E402

from motomini_dik.msg import MotionRefused  # noqa: E402

DRIVER = "/motoros_driver"
HOST = "127.0.0.1"
MOTION_PORT, STATE_PORT, IO_PORT, CONTROL_PORT = 50240, 50241, 50242, 50243
MOTION = "%s:%d" % (HOST, MOTION_PORT)
STATE = "%s:%d" % (HOST, STATE_PORT)
ZERO = [0.0] * 6
# The driver's back-off doubles from 0.25 s to 4 s: a reconnect is due at most 4 s after the
# controller comes back, plus a connect and the first state message.
RECONNECT_BOUND_S = 6.0


def port_open(port):
    try:
        socket.create_connection((HOST, port), timeout=0.5).close()
        return True
    except OSError:
        return False


def ctl(command, wait_s=2.0):
    """One command on the emulator's control port: its reply line (waits up to wait_s for it)."""
    end = time.time() + wait_s
    while True:
        try:
            s = socket.create_connection((HOST, CONTROL_PORT), timeout=2.0)
            break
        except OSError:
            if time.time() > end:
                raise
            time.sleep(0.05)
    with s:
        s.settimeout(2.0)
        s.sendall((command + "\n").encode())
        return s.makefile().readline().strip()


def parse_status(line):
    """`ok servo=on ... q=[..]` as a dict; q as a list of floats."""
    assert line.startswith("ok "), "emulator status: %s" % line
    m = re.search(r"q=\[([^\]]*)\]", line)
    fields = dict(kv.split("=", 1) for kv in line[3:m.start()].split())
    fields["q"] = [float(x) for x in m.group(1).split(",")]
    return fields


def max_diff(a, b):
    return max(abs(x - y) for x, y in zip(a, b))


def cycloid(q0, joint, amplitude, duration, t):
    """Rest-to-rest move of one joint: position and velocity at t."""
    s = min(max(t / duration, 0.0), 1.0)
    q = list(q0)
    q[joint] += amplitude * (s - math.sin(2 * math.pi * s) / (2 * math.pi))
    qd = list(ZERO)
    qd[joint] = amplitude / duration * (1 - math.cos(2 * math.pi * s))
    return q, qd


def call_within(fn, timeout):
    """fn() in a thread: (result, seconds), or raises AssertionError if it takes longer."""
    out = {}

    def run():
        try:
            out["r"] = fn()
        except Exception as e:  # noqa: BLE001  (reported below)
            out["e"] = e
    t0 = time.time()
    th = threading.Thread(target=run, daemon=True)
    th.start()
    th.join(timeout)
    if th.is_alive():
        raise AssertionError("the call did not return within %.1f s (it hangs)" % timeout)
    if "e" in out:
        raise out["e"]
    return out["r"], time.time() - t0


class Emulator(object):
    """scripts/motoros_sim of this checkout as a subprocess in its own process group."""

    def __init__(self):
        self.script = os.path.join(rospkg.RosPack().get_path("motomini_dik"), "scripts", "motoros_sim")
        home = os.environ.get("ROS_HOME", os.path.expanduser("~/.ros"))
        self.folder = os.path.join(home, "log")
        os.makedirs(self.folder, exist_ok=True)
        self.log_path = os.path.join(self.folder, "e2e_tcp_restart-motoros_sim-%d.log" % os.getpid())
        self.proc = None
        self.starts = 0

    def start(self, wait_s=60.0):
        """Starts it and waits (bounded; the wrapper may rebuild) until its control port
        answers: every port is bound by then. Returns the time it answered."""
        assert self.proc is None, "the emulator is already running"
        self.starts += 1
        with open(self.log_path, "ab") as log:
            log.write(("--- start %d\n" % self.starts).encode())
            log.flush()
            self.proc = subprocess.Popen([self.script], stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                         cwd=self.folder, start_new_session=True)
        end = time.time() + wait_s
        while time.time() < end:
            if self.proc.poll() is not None:
                raise AssertionError("the emulator exited with %s: %s" % (self.proc.returncode, self.log_tail()))
            try:
                if ctl("status", 0.0).startswith("ok"):
                    return time.time()
            except OSError:
                pass
            time.sleep(0.02)
        raise AssertionError("the emulator's control port did not answer within %.0f s: %s" % (wait_s, self.log_tail()))

    def kill(self):
        """SIGKILL to its whole process group (the wrapper execs the binary: same pid)."""
        if self.proc is None:
            return
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        try:
            self.proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            pass
        self.proc = None

    def log_tail(self, n=15):
        try:
            with open(self.log_path, errors="replace") as f:
                return " | ".join(f.read().splitlines()[-n:])
        except OSError:
            return "(no log)"


class Peer(object):
    def __init__(self):
        self.lock = threading.Condition()
        self.joints = []  # (receive time, positions)
        self.status = None
        self.results = []  # (time, line)
        self.refused = []  # (time, MotionRefused)
        self.logs = []  # (time, Log) of the driver
        rospy.Subscriber("joint_states", JointState, self._js, queue_size=1000)
        rospy.Subscriber("robot_status", RobotStatus, self._st, queue_size=1000)
        rospy.Subscriber(DRIVER + "/command_result", String, self._res, queue_size=5000)
        rospy.Subscriber("motion_refused", MotionRefused, self._ref, queue_size=1000)
        rospy.Subscriber("/rosout", Log, self._log, queue_size=5000)
        self.stream = rospy.Publisher("joint_command", JointTrajectory, queue_size=1000)
        self.names = None

    def _js(self, m):
        with self.lock:
            self.joints.append((time.time(), list(m.position)))
            self.lock.notify_all()

    def _st(self, m):
        with self.lock:
            self.status = m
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
        if m.name != DRIVER:
            return
        with self.lock:
            self.logs.append((time.time(), m))
            self.lock.notify_all()

    def wait_for(self, predicate, timeout):
        deadline = time.time() + timeout
        with self.lock:
            while True:
                v = predicate()
                if v:
                    return v
                left = deadline - time.time()
                if left <= 0:
                    return v
                self.lock.wait(min(left, 0.02))

    def since(self, name, t0):
        with self.lock:
            return [x for x in getattr(self, name) if x[0] >= t0]

    def q(self):
        with self.lock:
            return list(self.joints[-1][1])

    def mentions(self, text, t0, level=Log.WARN):
        """(time, line) of ~command_result lines and driver logs (>= level) since t0 naming text."""
        lines = [(t, x) for t, x in self.since("results", t0) if text in x]
        lines += [(t, l.msg) for t, l in self.since("logs", t0) if l.level >= level and text in l.msg]
        return sorted(lines)

    def send(self, q, qd, t):
        self.stream.publish(JointTrajectory(joint_names=self.names, points=[
            JointTrajectoryPoint(positions=list(q), velocities=list(qd), time_from_start=rospy.Duration(t))]))

    def end_stream(self):
        self.stream.publish(JointTrajectory(joint_names=self.names, points=[]))


class Streamer(threading.Thread):
    """Streams a rest-to-rest move of one joint at 40 Hz (start point first) until done or
    halted; without its last (zero-velocity) points when send_last is False."""

    def __init__(self, peer, q0, joint, amplitude, duration, send_last=True):
        threading.Thread.__init__(self, daemon=True)
        self.peer, self.q0, self.joint, self.amplitude, self.duration = peer, list(q0), joint, amplitude, duration
        self.send_last = send_last
        self.halt = threading.Event()
        self.goal = cycloid(self.q0, joint, amplitude, duration, duration)[0]
        self.sent = []  # (time, time_from_start)

    def run(self):
        self.peer.send(self.q0, ZERO, 0.0)
        self.sent.append((time.time(), 0.0))
        t0, k = time.time(), 1
        while not self.halt.is_set() and not rospy.is_shutdown():
            t = k * 0.025
            # Without its end: the last 0.1 s of a cycloid is below PR #215's 1e-5 rad/s (a
            # start point for a new stream), so it is not sent either.
            if t > self.duration + 1e-9 or (not self.send_last and t > self.duration - 0.1 + 1e-9):
                break
            q, qd = cycloid(self.q0, self.joint, self.amplitude, self.duration, t)
            while time.time() < t0 + t and not self.halt.is_set():
                time.sleep(0.002)
            if self.halt.is_set():
                break
            self.peer.send(q, qd, t)
            self.sent.append((time.time(), t))
            k += 1


class TcpRestart(unittest.TestCase):
    def setUp(self):
        self.emulator = Emulator()
        self.streams = []

    def tearDown(self):
        for s in self.streams:
            s.halt.set()
        self.emulator.kill()
        for s in self.streams:
            s.join(2.0)

    def enable(self, what):
        proxy = rospy.ServiceProxy("robot_enable", Trigger)
        r, took = call_within(proxy, 5.0)
        sys.stderr.write("\nTCP restart: robot_enable %s: %s `%s` in %.3f s\n" % (what, r.success, r.message, took))
        return r, took

    def joint_command_lines(self, t0, t1=float("inf")):
        return [(t, x) for t, x in self.peer.since("results", t0) if t < t1 and x.startswith("joint_command")]

    def test_restart(self):
        p = self.peer = Peer()
        figures = {}
        # ---- 1: no controller -------------------------------------------------------------
        busy = [port for port in (MOTION_PORT, STATE_PORT, IO_PORT, CONTROL_PORT) if port_open(port)]
        self.assertFalse(busy, "ports %s on %s already listen before this peer started the emulator (another emulator, a concurrent test?)" % (busy, HOST))
        rospy.wait_for_service("robot_enable", timeout=60)  # the wrapper may be rebuilding the driver
        p.names = rospy.get_param("controller_joint_names")
        t_look = time.time()
        born = self.process_start(DRIVER)
        refused = p.wait_for(lambda: p.mentions(MOTION, 0.0), 2.0)
        self.assertTrue(refused, "no report of the refused connection to %s within 2 s; command_result %s, driver logs %s"
                        % (MOTION, p.since("results", 0.0), [l.msg for _, l in p.since("logs", 0.0)]))
        line = refused[0][1]
        self.assertIn("cannot connect", line)
        self.assertTrue(re.search(r"refused", line, re.I), line)
        figures["refused_seen_s"] = max(0.0, refused[0][0] - t_look)
        # When the driver logged it (its rosout stamp), if this peer was subscribed by then.
        stamped = [l.header.stamp.to_sec() for _, l in p.since("logs", 0.0) if l.level >= Log.WARN and MOTION in l.msg]
        when = "logged %.3f s after the driver process started" % (stamped[0] - born) if stamped and born else "not seen on rosout"
        sys.stderr.write("\nTCP restart: no controller: `%s`, there %.3f s after the peer's first look (%s; the process started %s before the first look)\n"
                         % (line, figures["refused_seen_s"], when, "%.2f s" % (t_look - born) if born else "?"))
        r, took = self.enable("without a controller")
        self.assertFalse(r.success, r.message)
        self.assertIn(MOTION, r.message)
        self.assertLess(took, 2.0, "robot_enable took %.3f s to fail" % took)
        self.assertFalse(p.since("joints", 0.0), "joint_states without a controller")

        # ---- 2: the controller comes up ---------------------------------------------------
        t_up = self.emulator.start()
        st = parse_status(ctl("status"))
        q_initial = st["q"]
        self.assertEqual(st["servo"], "off", "the emulator starts with the servos off")
        self.assertTrue(p.wait_for(lambda: p.since("joints", t_up), RECONNECT_BOUND_S),
                        "no joint_states within %.0f s of the emulator's start" % RECONNECT_BOUND_S)
        figures["first_state_s"] = p.since("joints", t_up)[0][0] - t_up
        rate = self.rate(1.0)
        self.assertGreater(rate, 30.0, "joint_states at %.1f Hz" % rate)
        self.assertLess(max_diff(p.q(), q_initial), 1e-5, "joint_states are not the emulator's position")
        r, took = self.enable("with the controller up")
        self.assertTrue(r.success, r.message)
        self.assertTrue(p.wait_for(lambda: p.status is not None and p.status.motion_possible.val == TriState.TRUE
                                   and p.status.drives_powered.val == TriState.TRUE, 2.0), "robot_status: %s" % p.status)
        sys.stderr.write("\nTCP restart: emulator up: first joint_states %.3f s after its control port answered, then %.1f Hz\n"
                         % (figures["first_state_s"], rate))

        # ---- 3: SIGKILL in motion ----------------------------------------------------------
        q0 = p.q()
        old = Streamer(p, q0, 0, 0.5, 10.0, send_last=False)
        self.streams.append(old)
        t_move = time.time()
        old.start()
        self.assertTrue(p.wait_for(lambda: p.joints[-1][1][0] > q0[0] + 0.005, 5.0), "the arm did not start moving")
        accepted_before = [x for _, x in self.joint_command_lines(t_move) if "ACCEPTED" in x]
        self.assertTrue(accepted_before, "no joint_command accepted before the kill")
        q_moving = p.q()
        t_kill = time.time()
        self.emulator.kill()
        t_killed = time.time()
        lost = p.wait_for(lambda: p.mentions(MOTION, t_kill), 2.0)
        self.assertTrue(lost, "the lost motion link (%s) not reported within 2 s of the kill; command_result %s; driver logs %s"
                        % (MOTION, p.since("results", t_kill), [l.msg for _, l in p.since("logs", t_kill)]))
        figures["motion_lost_s"] = lost[0][0] - t_kill
        lost_state = p.wait_for(lambda: p.mentions(STATE, t_kill, Log.ERROR), 2.0)
        self.assertTrue(lost_state, "the lost state link (%s) not reported within 2 s" % STATE)
        figures["state_lost_s"] = lost_state[0][0] - t_kill
        ended = p.wait_for(lambda: [x for _, x in p.since("results", t_kill) if x.startswith("driver: STOPPED")], 2.0)
        self.assertTrue(ended, "no `driver: STOPPED` line for the stream: %s" % p.since("results", t_kill))
        time.sleep(1.0)
        self.assertTrue(rosnode.rosnode_ping(DRIVER, max_count=1, verbose=False), "the driver died")
        late = p.since("joints", t_killed + 0.2)
        self.assertFalse(late, "%d joint_states after the controller died" % len(late))
        t_mark = lost[0][0] + 0.1
        sys.stderr.write("\nTCP restart: SIGKILL at joint 1 %+.4f rad into the move: motion link `%s` after %.3f s, state `%s` after %.3f s, `%s`\n"
                         % (q_moving[0] - q0[0], lost[0][1], figures["motion_lost_s"], lost_state[0][1], figures["state_lost_s"], ended[0]))

        # ---- 4: a fresh controller -----------------------------------------------------------
        while time.time() < t_kill + 1.5:  # down for 1.5 s
            time.sleep(0.02)
        t_up2 = self.emulator.start()
        st = parse_status(ctl("status"))
        self.assertEqual(st["servo"], "off", "a fresh emulator: servos off")
        self.assertLess(max_diff(st["q"], q_initial), 1e-9, "a fresh emulator: at its initial position")
        self.assertTrue(p.wait_for(lambda: p.since("joints", t_up2), RECONNECT_BOUND_S),
                        "no joint_states within %.0f s of the restart" % RECONNECT_BOUND_S)
        figures["state_back_s"] = p.since("joints", t_up2)[0][0] - t_up2
        up = p.wait_for(lambda: [(t, l.msg) for t, l in p.since("logs", t_up2) if "connected to %s" % MOTION in l.msg], RECONNECT_BOUND_S)
        self.assertTrue(up, "the motion link to %s was not made again by the driver itself within %.0f s of the restart; driver logs: %s"
                        % (MOTION, RECONNECT_BOUND_S, [l.msg for _, l in p.since("logs", t_up2)]))
        figures["motion_back_s"] = up[0][0] - t_up2
        rate = self.rate(0.5)
        self.assertGreater(rate, 30.0, "joint_states at %.1f Hz after the reconnect" % rate)
        self.assertLess(max_diff(p.q(), q_initial), 1e-5, "joint_states are not the fresh emulator's position")
        r, took = self.enable("after the restart")
        self.assertTrue(r.success, r.message)
        self.assertTrue(p.wait_for(lambda: p.status.motion_possible.val == TriState.TRUE and p.status.drives_powered.val == TriState.TRUE, 2.0))
        time.sleep(0.3)  # the old stream keeps coming, with the servos on
        still_old = old.is_alive()
        old.halt.set()
        old.join(2.0)
        st = parse_status(ctl("status"))
        self.assertLess(max_diff(st["q"], q_initial), 1e-9, "the old stream moved the fresh arm: %s" % st)
        self.assertEqual((st["in_motion"], st["queue"]), ("no", "0"), "the fresh controller got motion: %s" % st)
        # Everything of the old stream after the loss was dropped by the driver.
        old_lines = self.joint_command_lines(t_mark, time.time())
        taken = [x for _, x in old_lines if "ACCEPTED" in x]
        self.assertFalse(taken, "points of the old stream taken after the lost link: %s" % taken[:3])
        self.assertTrue(old_lines, "the old stream's points after the loss were not answered")
        old_after = [t for t, _ in old.sent if t > t_mark]

        q1 = p.q()
        t_new = time.time()
        new = Streamer(p, q1, 1, 0.05, 1.0)
        self.streams.append(new)
        new.start()
        new.join(5.0)
        arrived = p.wait_for(lambda: abs(p.joints[-1][1][1] - new.goal[1]) < 1e-5, 3.0)
        self.assertTrue(arrived, "the new move did not arrive: joint 2 at %+.5f rad of its goal" % (p.q()[1] - new.goal[1]))
        t_arrived = time.time()
        st = parse_status(ctl("status"))
        self.assertLess(max_diff(st["q"], new.goal), 1e-5, "the emulated arm is not at the goal: %s" % st)
        p.end_stream()
        bad = [x for _, x in self.joint_command_lines(t_new) if "ACCEPTED" not in x]
        self.assertFalse(bad, "the new stream's points not accepted: %s" % bad[:3])
        # Nothing refused by a controller in the whole run; the kill itself is the driver's
        # LINK_FAULT (result -1: the stream interrupted by the lost link, docs/motoros-driver.md).
        faults = [m for _, m in p.since("refused", 0.0) if m.result == -1 and m.result_name == "LINK_FAULT"]
        self.assertTrue(faults, "the interrupted stream was not reported on motion_refused")
        self.assertFalse([m.text for _, m in p.since("refused", 0.0) if m.result != -1], "motion_refused")
        self.assertFalse([x for _, x in p.since("results", 0.0) if ": REFUSED: " in x], "REFUSED lines")
        self.assertTrue(rosnode.rosnode_ping(DRIVER, max_count=1, verbose=False), "the driver died")
        sys.stderr.write(
            "\nTCP restart: fresh emulator: joint_states %.3f s and the motion link %.3f s after its control port answered (by itself); "
            "%d points of the old stream after the loss (%d after the restart, old stream %s at robot_enable) all REJECTED by the driver "
            "(`%s`); new move arrived %.3f s after its start (planned 1.0 s); nothing refused\n"
            % (figures["state_back_s"], figures["motion_back_s"], len(old_after), len([t for t in old_after if t > t_up2]),
               "running" if still_old else "ended", old_lines[-1][1] if old_lines else "", t_arrived - t_new))
        sys.stderr.write("\nTCP restart figures: %s\n" % ", ".join("%s %.3f s" % kv for kv in sorted(figures.items())))

    def rate(self, seconds):
        t1 = time.time()
        time.sleep(seconds)
        return len(self.peer.since("joints", t1)) / (time.time() - t1)

    @staticmethod
    def process_start(node):
        """Wall time the node's process started (from /proc), or None."""
        try:
            api = rosnode.get_api_uri(rosgraph.Master("/e2e_tcp_restart"), node)
            pid = ServerProxy(api).getPid("/e2e_tcp_restart")[2]
            with open("/proc/%d/stat" % pid) as f:
                start_ticks = int(f.read().rsplit(")", 1)[1].split()[19])
            with open("/proc/stat") as f:
                btime = next(int(l.split()[1]) for l in f if l.startswith("btime"))
            return btime + start_ticks / os.sysconf("SC_CLK_TCK")
        except Exception:  # noqa: BLE001  (a figure only)
            return None


if __name__ == "__main__":
    rospy.init_node("e2e_tcp_restart_peer", anonymous=True)
    rostest.rosrun("motomini_dik", "e2e_tcp_restart", TcpRestart, sys.argv)
