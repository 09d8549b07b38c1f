#!/usr/bin/env python3
"""End-to-end peer of the tracking pipeline (rostest): on the mock driver (motomini_mock.launch),
or through motomini_real.launch -> native motoros_driver -> TCP -> the emulator motoros_sim
(test/e2e_tcp_*.test).

`~scenario` picks what is checked:
  paper    the paper path is tracked: max error over the run < 5 mm, final error < 0.5 mm,
           arrival (motion onset to goal) within 0.5 s of the planned time, every streamed
           point valid (first of a stream at zero velocity, time_from_start increasing,
           velocities within the URDF limits), no command refused by the driver, a latency
           estimate near the mock's, and the trajectory node ends by itself;
  stale | alarm | estop | sigint
           during motion the mock stops publishing state / raises an alarm / presses the
           e-stop, or the node gets SIGINT: the node sends the empty joint_command at once,
           says why (status code and an ERROR on rosout), the arm is at rest, the node exits;
  bad_path path_planning_input names the file, line and field and exits; nothing moves;
  restart  (~on_fault: wait) state goes stale for longer than the driver's 3 s stream timeout:
           the node stops, restarts with a zero-velocity point at the current position (no
           3011), and still reaches the goal;
  refused  the controller refuses the stream's start point with 3011 (the emulator's feedback
           offset puts the measured start off the commanded position): the driver publishes it
           on motion_refused and as a REFUSED line, robot_status shows no alarm, the node stops
           (STOPPED_REFUSED, empty joint_command), the arm never moves, and the node exits 1
           with a message naming 3011 and MotoROS' text.
  trajectory
           (~mode: trajectory) the paper path computed ahead and sent as ONE joint_path_command:
           arrival within 0.5 s of the planned time plus the driver's path start overhead
           (~path_start_overhead_s) after the command, max error < 5 mm, final error < 0.5 mm,
           nothing streamed, no command refused, and the node exits by itself with status 0.
"No command refused" means: every `~command_result` line ACCEPTED, no REFUSED line, no
motion_refused message, no 3011 anywhere.
Parameters: ~scenario; ~driver_node (default /mock_motoman_driver): the driver whose
~command_result is read (/motoros_driver on TCP); ~transport_latency_s: the plant's latency for
the latency-estimate check (default: the mock's parameter); ~path_start_overhead_s (trajectory):
the driver's delay from a joint_path_command to its first point (default: the mock's parameter;
0 for the native motoros_driver); ~emulator_control (host:port, TCP
tests): the emulator's control port, for the arm's true position; ~launch_ends_with_node (bool):
the trajectory node is required in the launch under test (motomini_real.launch), so its exit
ends the launch and roslaunch sends this peer SIGINT: the peer then finishes its checks (within
roslaunch's 15 s SIGINT grace) instead of dying unreported.
The accuracy figures are printed (rostest --text shows them).
"""
import glob
import math
import os
import re
import signal
import socket
import sys
import threading
import time
import unittest
import xml.etree.ElementTree as ET
from xmlrpc.client import ServerProxy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import motoros_msgs  # noqa: F401  (generates every msg/ package, motomini_dik included)
from peer_common import node_alive, wait_for

import rosgraph
import rosnode
import rospy
import rostest
from geometry_msgs.msg import PoseStamped
from industrial_msgs.msg import RobotStatus, TriState
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from motomini_dik.msg import MotionRefused, Reference, TrackingStatus

NODE = "/smooth_trajectory_generation"
PPI = "/path_planning_input"
MOCK = "/mock_motoman_driver"
DRIVER = MOCK  # ~driver_node, set in main
SIGNALS = []  # SIGINT/SIGTERM times while ~launch_ends_with_node
STOP_CODES = {"stale": TrackingStatus.STOPPED_STALE_STATE, "alarm": TrackingStatus.STOPPED_ROBOT_ERROR,
              "estop": TrackingStatus.STOPPED_E_STOP, "sigint": TrackingStatus.STOPPED_SHUTDOWN}
REASON_WORDS = {"stale": "stale", "alarm": "in_error", "estop": "e_stopped", "sigint": "shutdown"}


def dist(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


def position_of(point):
    return (point.x, point.y, point.z)


def position(msg):
    p = msg.pose.position
    return (p.x, p.y, p.z)


class Recorder:
    def __init__(self):
        self.lock = threading.Lock()
        self.desired = {}
        self.actual = []
        self.commands = []
        self.statuses = []
        self.logs = []
        self.joints = []
        self.results = []
        self.refused = []
        self.robot_status = []
        self.reference = None
        rospy.Subscriber(NODE + "/desired_pose", PoseStamped, self._desired, queue_size=1000)
        rospy.Subscriber(NODE + "/actual_pose", PoseStamped, self._actual, queue_size=1000)
        rospy.Subscriber(NODE + "/status", TrackingStatus, self._status, queue_size=1000)
        rospy.Subscriber("/joint_command", JointTrajectory, self._command, queue_size=1000)
        rospy.Subscriber("/joint_states", JointState, self._joints, queue_size=1000)
        rospy.Subscriber("/rosout", Log, self._log, queue_size=1000)
        rospy.Subscriber("/reference", Reference, self._reference, queue_size=1)
        rospy.Subscriber(DRIVER + "/command_result", String, self._result, queue_size=1000)
        rospy.Subscriber("/motion_refused", MotionRefused, self._refused, queue_size=1000)
        rospy.Subscriber("/robot_status", RobotStatus, self._robot_status, queue_size=1000)

    def _desired(self, m):
        with self.lock:
            self.desired[m.header.stamp.to_nsec()] = position(m)

    def _actual(self, m):
        with self.lock:
            self.actual.append((m.header.stamp.to_sec(), m.header.stamp.to_nsec(), position(m)))

    def _status(self, m):
        with self.lock:
            self.statuses.append((time.time(), m))

    def _command(self, m):
        with self.lock:
            self.commands.append((time.time(), m))

    def _joints(self, m):
        with self.lock:
            self.joints.append((time.time(), list(m.position), list(m.velocity)))

    def _log(self, m):
        with self.lock:
            self.logs.append((time.time(), m))

    def _reference(self, m):
        self.reference = m

    def _result(self, m):
        with self.lock:
            self.results.append((time.time(), m.data))

    def _refused(self, m):
        with self.lock:
            self.refused.append((time.time(), m))

    def _robot_status(self, m):
        with self.lock:
            self.robot_status.append((time.time(), m))

    def snapshot(self, name):
        with self.lock:
            return list(getattr(self, name))


def emulator(command, wait_s=60.0):
    """One command on the emulator's control port (~emulator_control): its reply line. Waits up
    to `wait_s` for the port (the emulator's wrapper may still be building it)."""
    host, port = rospy.get_param("~emulator_control").rsplit(":", 1)
    end = time.time() + wait_s
    while True:
        try:
            s = socket.create_connection((host, int(port)), timeout=2.0)
            break
        except ConnectionRefusedError:
            if time.time() > end:
                raise
            time.sleep(0.1)
    with s:
        s.sendall((command + "\n").encode())
        return s.makefile().readline().strip()


def emulator_q():
    """The emulated arm's true joint positions (noise-free), from the control port's `status`."""
    line = emulator("status")
    m = re.search(r"q=\[([^\]]*)\]", line)
    assert line.startswith("ok") and m, "emulator status: %s" % line
    return [float(x) for x in m.group(1).split(",")]


def exit_reports(node):
    """What roslaunch reported of `node`'s end in this run: rostest's log file of this run (in
    $ROS_HOME/log, the one naming the run id) holds `[NAME-N] process has died [pid P, exit code
    C, ...]` / `... has finished cleanly`, or, for a required node, `REQUIRED process [NAME-N]
    has died!` followed by one of those on the next line. Each report joined into one string."""
    folder = os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")), "log")
    run_id = rospy.get_param("/run_id")
    tag = "[%s-" % node.strip("/")
    reports = []
    for f in glob.glob(os.path.join(folder, "rostest-*.log")):
        try:
            with open(f, errors="replace") as fh:
                lines = fh.read().splitlines()
        except OSError:
            continue
        if not any(run_id in l for l in lines):
            continue
        for k, l in enumerate(lines):
            if tag in l and ("has died" in l or "finished cleanly" in l):
                reports.append(" ".join(lines[k:k + 2]) if "REQUIRED" in l else l)
    return reports


def velocity_limits():
    """URDF velocity limits by joint name, from /robot_description."""
    root = ET.fromstring(rospy.get_param("/robot_description"))
    return {j.get("name"): float(j.find("limit").get("velocity")) for j in root.findall("joint") if j.find("limit") is not None}


class E2E(unittest.TestCase):
    def setUp(self):
        self.rec = Recorder()
        self.scenario = rospy.get_param("~scenario")

    # ---------------------------------------------------------------- checks shared

    def check_stream_rules(self):
        """Every streamed point: first of a stream at zero velocity, times increasing, |v| <= limit."""
        limits = velocity_limits()
        streams, last_t, first = 0, None, True
        for _, m in self.rec.snapshot("commands"):
            if not m.points:
                first, last_t = True, None
                continue
            self.assertEqual(len(m.points), 1, "one point a message")
            p = m.points[0]
            t = p.time_from_start.to_sec()
            self.assertEqual(len(p.positions), 6)
            self.assertEqual(len(p.velocities), 6)
            if first:
                streams += 1
                self.assertTrue(all(abs(v) <= 1e-5 for v in p.velocities), "first point of a stream has velocity %s" % (p.velocities,))
                first = False
            else:
                self.assertGreater(t, last_t, "time_from_start not increasing")
            for name, v in zip(m.joint_names, p.velocities):
                self.assertLessEqual(abs(v), limits[name] + 1e-9, "joint %s velocity %.3f above the URDF limit" % (name, v))
            last_t = t
        return streams

    def driver_results(self):
        """The driver's `~command_result` lines, less the start-up race over TCP: the driver may
        come up before the emulator listens, and a `cannot connect` before the first command
        (joint_command, joint_path_command) is no refusal."""
        results = self.rec.snapshot("results")
        first = next((t for t, r in results if r.startswith("joint_")), float("inf"))
        return [r for t, r in results if not (t < first and r.startswith("driver: LINK DOWN: cannot connect"))]

    def check_driver_accepted_everything(self):
        bad = [r for r in self.driver_results() if "ACCEPTED" not in r]
        self.assertFalse(bad, "the driver refused commands: %s" % bad[:5])
        self.assertFalse([r for _, r in self.rec.snapshot("results") if ": REFUSED: " in r], "REFUSED points")
        self.assertFalse([m.text for _, m in self.rec.snapshot("refused")], "motion_refused messages")
        # Error 3011 as a code, not the digits inside a time like 8.849973011 s.
        self.assertFalse([r for _, r in self.rec.snapshot("results") if re.search(r"(?<![\d.])3011(?![\d.])", r)], "3011 raised")

    def wait_done(self, timeout):
        return wait_for(lambda: any(s.code == TrackingStatus.DONE for _, s in self.rec.snapshot("statuses")), timeout, "status DONE")

    def accuracy(self):
        ref = wait_for(lambda: self.rec.reference, 10, "the reference")
        start = (ref.points[0].position.x, ref.points[0].position.y, ref.points[0].position.z)
        goal = (ref.points[-1].position.x, ref.points[-1].position.y, ref.points[-1].position.z)
        desired = dict(self.rec.desired)
        actual = self.rec.snapshot("actual")
        pairs = [(t, dist(p, desired[ns])) for t, ns, p in actual if ns in desired]
        errors = [e for _, e in pairs]
        self.assertGreater(len(errors), 100, "desired/actual pose pairs")
        onset = next(t for t, _, p in actual if dist(p, start) > 0.0005)
        worst = max(pairs, key=lambda x: x[1])
        sys.stderr.write("\nworst error %.3f mm at %.3f s after motion onset; median %.3f mm\n" % (worst[1] * 1e3, worst[0] - onset, sorted(errors)[len(errors) // 2] * 1e3))
        arrival = next(t for t, _, p in actual if t > onset and dist(p, goal) < 0.0005)
        final = dist(actual[-1][2], goal)
        return max(errors), final, (arrival - onset) - ref.duration_s, ref.duration_s

    # ---------------------------------------------------------------- scenarios

    def run_paper(self):
        self.wait_done(120)
        max_err, final, arrival, planned = self.accuracy()
        statuses = self.rec.snapshot("statuses")
        est = [s.latency_estimate_s for _, s in statuses if s.latency_estimate_s > 0]
        transport = rospy.get_param("~transport_latency_s", None)
        if transport is None:
            transport = rospy.get_param(MOCK + "/transport_latency_s")
        sys.stderr.write(
            "\nE2E paper path (driver %s): max position error %.3f mm, final error %.4f mm, arrival %+.3f s of the planned %.3f s, latency estimate %.3f s (plant transport %.3f s), %d points streamed, %d refused\n"
            % (DRIVER, max_err * 1e3, final * 1e3, arrival, planned, est[-1] if est else float("nan"), transport,
               len([m for _, m in self.rec.snapshot("commands") if m.points]), len(self.rec.snapshot("refused"))))
        self.assertLess(max_err, 0.005, "max position error %.3f mm" % (max_err * 1e3))
        self.assertLess(final, 0.0005, "final error %.4f mm" % (final * 1e3))
        self.assertLess(abs(arrival), 0.5, "arrival %+.3f s from the planned time" % arrival)
        self.assertTrue(est, "a latency estimate was published")
        # The estimate covers the plant's transport latency plus the stream lead and servo lag
        # (up to 0.15 s), and the driver's wait for a stable motion-ready after robot_enable:
        # a first point sent within ~enable_settle_s of the enable waits out the rest of it
        # (docs/motoros-driver.md rule 12), and every later point of that stream with it
        # (0.25 s: DriverConfig::motomini's enable_settle_s, when the launch sets none).
        settle = rospy.get_param(DRIVER + "/enable_settle_s", 0.25)
        self.assertTrue(transport <= est[-1] <= transport + 0.15 + settle,
                        "latency estimate %.3f s vs plant transport %.3f s + 0.15 s + enable_settle_s %.3f s" % (est[-1], transport, settle))
        self.assertEqual(self.check_stream_rules(), 1, "one stream")
        self.check_driver_accepted_everything()
        wait_for(lambda: not node_alive(NODE), 10, "the trajectory node to exit by itself")
        if rospy.get_param("~launch_ends_with_node", False):
            exits = wait_for(lambda: exit_reports(NODE), 5, "roslaunch's report of the node's exit")
            self.assertTrue("finished cleanly" in exits[-1] or "exit code 0," in exits[-1], exits[-1])

    def run_refused(self):
        """The start point refused with 3011 (the emulator's feedback offset): no alarm, the node
        stops and exits 1 naming the refusal; the arm never moves."""
        q_before = emulator_q()
        m = wait_for(lambda: next((m for _, m in self.rec.snapshot("refused")), None), 60, "a motion_refused message")
        q_refused = emulator_q()
        text = "INVALID (3) / 3011 DATA_START_POS: Trajectory start position doesn't match current robot position"
        self.assertEqual((m.request, m.sequence, m.result, m.result_name, m.subcode, m.subcode_name, m.text),
                         ("joint_command point", 0, 3, "INVALID", 3011, "DATA_START_POS", text))
        line = wait_for(lambda: next((r for _, r in self.rec.snapshot("results") if ": REFUSED: " in r), None), 3, "the REFUSED line")
        self.assertEqual(line, "joint_command point: REFUSED: MotoROS refused joint_command point 0: " + text)
        status = wait_for(lambda: next((s for _, s in self.rec.snapshot("statuses") if s.code == TrackingStatus.STOPPED_REFUSED), None),
                          3, "status STOPPED_REFUSED")
        self.assertIn("3011", status.message)
        self.assertIn("Trajectory start position doesn't match current robot position", status.message)
        wait_for(lambda: any(not c.points for _, c in self.rec.snapshot("commands")), 3, "the empty joint_command")
        want = "exiting after a fault"

        def exit_line():
            return next((l.msg for _, l in self.rec.snapshot("logs") if l.name == NODE and l.level >= Log.ERROR and want in l.msg), None)
        try:
            msg = wait_for(exit_line, 3, "the node's exit message")
        except AssertionError:
            raise AssertionError("no `%s` log from %s; logs: %s" % (want, NODE, [(l.name, l.msg) for _, l in self.rec.snapshot("logs")][-8:]))
        self.assertIn("3011", msg)
        self.assertIn("Trajectory start position doesn't match current robot position", msg)
        # One stream: the start point and the few points of the cycles until the refusal came
        # back (the driver dropped them with the stream), then the stop and nothing more.
        commands = self.rec.snapshot("commands")
        stop = next(i for i, (_, c) in enumerate(commands) if not c.points)
        self.assertLessEqual(stop, 8, "%d points streamed before the stop" % stop)
        self.assertFalse([c for _, c in commands[stop:] if c.points], "points after the stop")
        self.assertTrue(all(abs(v) <= 1e-5 for v in commands[0][1].points[0].velocities), "the first point is a start point")
        # A refusal is a reply, not a controller alarm (fact sheet 3.5).
        self.assertFalse([s.error_code for _, s in self.rec.snapshot("robot_status") if s.in_error.val != TriState.FALSE or s.error_code != 0],
                         "robot_status showed an error")
        # The arm never moved (the emulator's true position, not the noisy feedback).
        self.assertLess(max(abs(a - b) for a, b in zip(q_before, q_refused)), 1e-9, "the arm moved: %s -> %s" % (q_before, q_refused))
        wait_for(lambda: not node_alive(NODE), 5, "the trajectory node to exit")
        exits = wait_for(lambda: exit_reports(NODE), 5, "roslaunch's report of the node's exit")
        self.assertIn("exit code 1,", exits[-1], exits[-1])
        sys.stderr.write("\nE2E refused: %s\nnode: %s\nroslaunch: %s\n" % (line, msg, exits[-1].strip()))

    def run_fault(self):
        ref = wait_for(lambda: self.rec.reference, 30, "the reference")
        start = (ref.points[0].position.x, ref.points[0].position.y, ref.points[0].position.z)
        wait_for(lambda: any(dist(p, start) > 0.02 for _, _, p in self.rec.snapshot("actual")), 60, "the arm 2 cm into the path")
        t_fault = time.time()
        if self.scenario == "stale":
            rospy.ServiceProxy(MOCK + "/inject_stale_state", Trigger)()
        elif self.scenario == "alarm":
            rospy.ServiceProxy(MOCK + "/inject_alarm", Trigger)()
        elif self.scenario == "estop":
            rospy.ServiceProxy(MOCK + "/set_estop", SetBool)(True)
        elif self.scenario == "sigint":
            api = rosnode.get_api_uri(rosgraph.Master("/e2e"), NODE)
            pid = ServerProxy(api).getPid("/e2e")[2]
            os.kill(pid, signal.SIGINT)
        code = STOP_CODES[self.scenario]
        status_t = wait_for(lambda: next((t for t, s in self.rec.snapshot("statuses") if t >= t_fault and s.code == code), None), 3, "status code %d" % code)
        stop_t = wait_for(lambda: next((t for t, m in self.rec.snapshot("commands") if t >= t_fault and not m.points), None), 3, "the empty joint_command")
        # Detection within the stale timeout (0.2 s) plus a cycle; the rest at once.
        self.assertLess(stop_t - t_fault, 0.5 if self.scenario == "stale" else 0.15, "stop %.3f s after the fault" % (stop_t - t_fault))
        later = [m for t, m in self.rec.snapshot("commands") if t > stop_t and m.points]
        word = REASON_WORDS[self.scenario]
        level = Log.INFO if self.scenario == "sigint" else Log.ERROR
        try:
            wait_for(lambda: any(l.name == NODE and l.level >= level and word in l.msg for _, l in self.rec.snapshot("logs")), 3, "a log from the node saying `%s`" % word)
        except AssertionError:
            raise AssertionError("no log from %s saying `%s`; logs: %s" % (NODE, word, [(l.name, l.level, l.msg) for _, l in self.rec.snapshot("logs")][-8:]))
        # The arm at rest: joint states (after they resume, for stale) do not move over 0.5 s.
        wait_for(lambda: any(t > stop_t + 0.3 for t, _, _ in self.rec.snapshot("joints")) and time.time() > (t_fault + 2.5 if self.scenario == "stale" else stop_t + 0.5), 10, "joint states after the stop")
        t0 = time.time()
        time.sleep(0.6)
        window = [(q, v) for t, q, v in self.rec.snapshot("joints") if t0 <= t]
        self.assertGreater(len(window), 10)
        spread = max(max(q[i] for q, _ in window) - min(q[i] for q, _ in window) for i in range(6))
        self.assertLess(spread, 1e-4, "the arm still moves (%.2e rad over 0.6 s)" % spread)
        self.assertFalse([m for t, m in self.rec.snapshot("commands") if t > stop_t and m.points], "points after the stop")
        self.assertFalse(later, "points after the stop")
        wait_for(lambda: not node_alive(NODE), 5, "the trajectory node to exit")
        sys.stderr.write("\nE2E %s: stopped %.3f s after the fault (status %.3f s)\n" % (self.scenario, stop_t - t_fault, status_t - t_fault))

    run_stale = run_alarm = run_estop = run_sigint = run_fault

    def node_error_lines(self, node):
        """ERROR lines of `node`: from /rosout, or from its stdout log file of this run
        ($ROS_HOME/log/<run_id>/<node>-N-stdout.log): a node that fails at once may log before
        this peer is subscribed."""
        lines = ["%s %s" % (l.name, l.msg) for _, l in self.rec.snapshot("logs") if l.name == node and l.level >= Log.ERROR]
        folder = os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")), "log", rospy.get_param("/run_id"))
        for f in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
            if f.startswith(node.strip("/") + "-") and f.endswith("stdout.log"):
                with open(os.path.join(folder, f)) as fh:
                    lines += [l for l in fh if l.startswith("ERROR")]
        return lines

    def run_bad_path(self):
        line = wait_for(lambda: next(iter(self.node_error_lines(PPI)), None), 60, "an error from path_planning_input")
        sys.stderr.write("\nE2E bad path: %s\n" % line.strip())
        self.assertIn("bad_path.txt:4", line, "the error names the file and line")
        self.assertIn("`dt`", line, "the error names the field")
        wait_for(lambda: not node_alive(PPI), 5, "path_planning_input to exit")
        # Two seconds of joint_states after the refusal (the driver may come up later than the
        # input node on a busy machine: counted from its first message, not from a clock).
        wait_for(lambda: len(self.rec.snapshot("joints")) > 10, 30, "joint_states from the driver")
        first = self.rec.snapshot("joints")[0][0]
        wait_for(lambda: self.rec.snapshot("joints")[-1][0] - first >= 2.0, 30, "2 s of joint_states")
        self.assertFalse(self.rec.snapshot("commands"), "nothing was streamed")
        joints = self.rec.snapshot("joints")
        self.assertGreater(len(joints), 10)
        self.assertLess(max(abs(a - b) for a, b in zip(joints[0][1], joints[-1][1])), 1e-6, "the arm did not move")

    def run_restart(self):
        ref = wait_for(lambda: self.rec.reference, 30, "the reference")
        start = (ref.points[0].position.x, ref.points[0].position.y, ref.points[0].position.z)
        wait_for(lambda: any(dist(p, start) > 0.02 for _, _, p in self.rec.snapshot("actual")), 60, "the arm 2 cm into the path")
        rospy.set_param(MOCK + "/fault/stale_duration_s", 3.5)
        t_fault = time.time()
        rospy.ServiceProxy(MOCK + "/inject_stale_state", Trigger)()
        wait_for(lambda: any(t >= t_fault and s.code == TrackingStatus.STOPPED_STALE_STATE for t, s in self.rec.snapshot("statuses")), 3, "STOPPED_STALE_STATE")
        self.wait_done(120)
        self.assertEqual(self.check_stream_rules(), 2, "a second stream after the recovery")
        self.check_driver_accepted_everything()
        max_err, final, _, _ = self.accuracy()
        sys.stderr.write("\nE2E restart: final error %.4f mm\n" % (final * 1e3))
        self.assertLess(final, 0.0005)

    def run_alarm_wait(self):
        """~on_fault: wait: an alarm stops the arm; the node does not re-enable by itself; after
        the operator's robot_enable it restarts cleanly and reaches the goal."""
        ref = wait_for(lambda: self.rec.reference, 30, "the reference")
        start = position_of(ref.points[0].position)
        wait_for(lambda: any(dist(p, start) > 0.02 for _, _, p in self.rec.snapshot("actual")), 60, "the arm 2 cm into the path")
        t_fault = time.time()
        rospy.ServiceProxy(MOCK + "/inject_alarm", Trigger)()
        wait_for(lambda: any(t >= t_fault and s.code == TrackingStatus.STOPPED_ROBOT_ERROR for t, s in self.rec.snapshot("statuses")), 3, "STOPPED_ROBOT_ERROR")
        time.sleep(3.0)
        self.assertTrue(node_alive(NODE), "the node waits")
        self.assertFalse([m for t, m in self.rec.snapshot("commands") if t > t_fault + 0.2 and m.points], "nothing streamed while in alarm")
        self.assertTrue(rospy.ServiceProxy("/robot_enable", Trigger)().success)
        self.wait_done(120)
        self.assertEqual(self.check_stream_rules(), 2, "a second stream after the recovery")
        _, final, _, _ = self.accuracy()
        self.assertLess(final, 0.0005)
        sys.stderr.write("\nE2E alarm_wait: resumed after robot_enable, final error %.4f mm\n" % (final * 1e3))

    def run_position(self):
        """The paper's traditional route (Fig. 13): every data-file point reached, one at a time."""
        ref = wait_for(lambda: self.rec.reference, 30, "the reference")
        self.wait_done(120)
        actual = self.rec.snapshot("actual")
        for i, p in enumerate(ref.path_points):
            near = min(dist((p.x, p.y, p.z), a) for _, _, a in actual)
            self.assertLess(near, 0.0005, "data-file point %d passed %.3f mm away" % (i, near * 1e3))
        results = self.driver_results()
        paths = [r for r in results if r.startswith("joint_path_command") and "ACCEPTED" in r]
        self.assertFalse([r for r in results if "ACCEPTED" not in r], "the driver refused commands")
        self.assertFalse([m.text for _, m in self.rec.snapshot("refused")], "motion_refused messages")
        self.assertEqual(len(paths), len(ref.path_points) - 1, "one joint_path_command per point after the start")
        self.assertFalse(self.rec.snapshot("commands"), "nothing streamed in position mode")
        onset = next(t for t, _, a in actual if dist(a, position_of(ref.path_points[0])) > 0.0005)
        last = position_of(ref.path_points[-1])
        arrival = next(t for t, _, a in actual if dist(a, last) < 0.0005)
        per_point = (arrival - onset) / (len(ref.path_points) - 1)
        sys.stderr.write("\nE2E position mode: %d points in %.2f s (planned %.2f s): %.2f s per point\n" % (len(ref.path_points), arrival - onset, ref.path_times_s[-1], per_point))

    def node_exit_status(self, node, timeout):
        """How `node` ended as roslaunch saw it: 0 for "process has finished cleanly" (a line
        without the run id), else the exit code; from this run's rostest log
        ($ROS_HOME/log/rostest-<host>-<pid>.log, pid: this peer's parent, rostest). A required
        node's end is reported on two lines, `REQUIRED process [NAME-N] has died!` then
        `process has finished cleanly` or `process has died [pid P, exit code C, ...]`. None when
        that log is not there."""
        path = os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")), "log", "rostest-%s-%d.log" % (socket.gethostname(), os.getppid()))
        if not os.path.exists(path):
            return None
        name = re.escape(node.strip("/"))
        outcome = r"process has (finished cleanly|died \[pid \d+, exit code (-?\d+))"
        pattern = re.compile(r"\[%s-\d+\] %s" % (name, outcome))
        required = re.compile(r"REQUIRED process \[%s-\d+\] has died!" % name)
        follows = re.compile(r"^" + outcome)

        def status():
            with open(path, errors="replace") as fh:
                lines = fh.read().splitlines()
            for k, line in enumerate(lines):
                m = pattern.search(line)
                if not m and required.search(line) and k + 1 < len(lines):
                    m = follows.search(lines[k + 1])
                if m:
                    return [0 if m.group(1) == "finished cleanly" else int(m.group(2))]
            return None
        return wait_for(status, timeout, "roslaunch's exit report of %s in %s" % (node, path))[0]

    def run_trajectory(self):
        """~mode: trajectory: the closed-loop DIK computed ahead, one joint_path_command, executed
        in the planned time plus the driver's path start overhead (the mock's 0.5 s; none on
        the native motoros_driver)."""
        ref = wait_for(lambda: self.rec.reference, 30, "the reference")
        # Read now: with ~launch_ends_with_node the master is gone once the node has exited.
        overhead = rospy.get_param("~path_start_overhead_s", None)
        if overhead is None:
            overhead = rospy.get_param(MOCK + "/path_start_overhead_s")
        self.wait_done(120)
        max_err, final, from_onset, planned = self.accuracy()
        results = self.rec.snapshot("results")
        paths = [(t, r) for t, r in results if r.startswith("joint_path_command") and "ACCEPTED" in r]
        self.assertEqual(len(paths), 1, "one joint_path_command: %s" % [r for _, r in results])
        self.check_driver_accepted_everything()
        self.assertFalse([m for _, m in self.rec.snapshot("commands") if m.points], "nothing streamed in trajectory mode")
        t_command = paths[0][0]
        goal = position_of(ref.points[-1].position)
        arrival = next(t for t, _, p in self.rec.snapshot("actual") if t > t_command and dist(p, goal) < 0.0005) - t_command
        late = arrival - (planned + overhead)
        sys.stderr.write(
            "\nE2E trajectory mode: arrival %.3f s after the joint_path_command (planned %.3f s + path start overhead %.3f s: %+.3f s), %+.3f s from the planned time after the motion onset; max position error %.3f mm, final error %.4f mm\n"
            % (arrival, planned, overhead, late, from_onset, max_err * 1e3, final * 1e3))
        self.assertLess(abs(late), 0.5, "arrival %.3f s after the command, planned %.3f s + overhead %.3f s" % (arrival, planned, overhead))
        self.assertLess(max_err, 0.005, "max position error %.3f mm" % (max_err * 1e3))
        self.assertLess(final, 0.0005, "final error %.4f mm" % (final * 1e3))
        wait_for(lambda: not node_alive(NODE), 10, "the trajectory node to exit by itself")
        said = [l.msg for _, l in self.rec.snapshot("logs") if l.name == NODE and "exiting with status" in l.msg]
        self.assertEqual(said[-1:], ["smooth_trajectory_generation: exiting with status 0"], "the node's last word")
        status = self.node_exit_status(NODE, 10)
        sys.stderr.write("E2E trajectory mode: the node exited with status %s (roslaunch)\n" % status)
        if status is not None:
            self.assertEqual(status, 0, "exit status")

    def test_scenario(self):
        getattr(self, "run_" + self.scenario)()


if __name__ == "__main__":
    # rospy's signal handlers only where roslaunch's SIGINT is to end this peer (the private
    # parameter is readable only once the node is initialised).
    rospy.init_node("e2e", anonymous=True, disable_signals=True)
    if rospy.get_param("~launch_ends_with_node", False):
        # roslaunch ends the launch when the required trajectory node exits and sends every
        # process SIGINT (SIGTERM 15 s later): note it and finish the checks.
        signal.signal(signal.SIGINT, lambda n, f: SIGNALS.append(time.time()))
    else:
        rospy.core.register_signals()
    DRIVER = rospy.get_param("~driver_node", MOCK)
    rostest.rosrun("motomini_dik", "e2e_tracking_" + rospy.get_param("~scenario", "paper"), E2E)
