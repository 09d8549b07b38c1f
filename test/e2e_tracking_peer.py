#!/usr/bin/env python3
"""End-to-end peer of the tracking pipeline on the mock driver (rostest).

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
           3011), and still reaches the goal.
The accuracy figures are printed (rostest --text shows them).
"""
import math
import os
import re
import signal
import sys
import threading
import time
import unittest
import xml.etree.ElementTree as ET
from xmlrpc.client import ServerProxy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import motoros_msgs  # noqa: F401  (generates every msg/ package, motomini_dik included)

import rosgraph
import rosnode
import rospy
import rostest
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from motomini_dik.msg import Reference, TrackingStatus

NODE = "/smooth_trajectory_generation"
PPI = "/path_planning_input"
MOCK = "/mock_motoman_driver"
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
        self.reference = None
        rospy.Subscriber(NODE + "/desired_pose", PoseStamped, self._desired, queue_size=1000)
        rospy.Subscriber(NODE + "/actual_pose", PoseStamped, self._actual, queue_size=1000)
        rospy.Subscriber(NODE + "/status", TrackingStatus, self._status, queue_size=1000)
        rospy.Subscriber("/joint_command", JointTrajectory, self._command, queue_size=1000)
        rospy.Subscriber("/joint_states", JointState, self._joints, queue_size=1000)
        rospy.Subscriber("/rosout", Log, self._log, queue_size=1000)
        rospy.Subscriber("/reference", Reference, self._reference, queue_size=1)
        rospy.Subscriber(MOCK + "/command_result", String, self._result, queue_size=1000)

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

    def snapshot(self, name):
        with self.lock:
            return list(getattr(self, name))


def wait_for(predicate, timeout, what):
    end = time.time() + timeout
    while time.time() < end and not rospy.is_shutdown():
        v = predicate()
        if v:
            return v
        time.sleep(0.02)
    raise AssertionError("timed out after %.0f s waiting for %s" % (timeout, what))


def node_alive(name):
    try:
        return rosnode.rosnode_ping(name, max_count=1, verbose=False)
    except Exception:
        return False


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

    def check_driver_accepted_everything(self):
        bad = [r for _, r in self.rec.snapshot("results") if "ACCEPTED" not in r]
        self.assertFalse(bad, "the driver refused commands: %s" % bad[:5])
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
        transport = rospy.get_param(MOCK + "/transport_latency_s")
        sys.stderr.write(
            "\nE2E paper path: max position error %.3f mm, final error %.4f mm, arrival %+.3f s of the planned %.3f s, latency estimate %.3f s (mock transport %.3f s)\n"
            % (max_err * 1e3, final * 1e3, arrival, planned, est[-1] if est else float("nan"), transport))
        self.assertLess(max_err, 0.005, "max position error %.3f mm" % (max_err * 1e3))
        self.assertLess(final, 0.0005, "final error %.4f mm" % (final * 1e3))
        self.assertLess(abs(arrival), 0.5, "arrival %+.3f s from the planned time" % arrival)
        self.assertTrue(est, "a latency estimate was published")
        # The estimate covers the mock's transport latency plus the stream lead and servo lag.
        self.assertTrue(transport <= est[-1] <= transport + 0.15, "latency estimate %.3f s vs mock transport %.3f s" % (est[-1], transport))
        self.assertEqual(self.check_stream_rules(), 1, "one stream")
        self.check_driver_accepted_everything()
        wait_for(lambda: not node_alive(NODE), 10, "the trajectory node to exit by itself")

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
        time.sleep(2.0)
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
        results = [r for _, r in self.rec.snapshot("results")]
        paths = [r for r in results if r.startswith("joint_path_command") and "ACCEPTED" in r]
        self.assertFalse([r for r in results if "ACCEPTED" not in r], "the driver refused commands")
        self.assertEqual(len(paths), len(ref.path_points) - 1, "one joint_path_command per point after the start")
        self.assertFalse(self.rec.snapshot("commands"), "nothing streamed in position mode")
        onset = next(t for t, _, a in actual if dist(a, position_of(ref.path_points[0])) > 0.0005)
        last = position_of(ref.path_points[-1])
        arrival = next(t for t, _, a in actual if dist(a, last) < 0.0005)
        per_point = (arrival - onset) / (len(ref.path_points) - 1)
        sys.stderr.write("\nE2E position mode: %d points in %.2f s (planned %.2f s): %.2f s per point\n" % (len(ref.path_points), arrival - onset, ref.path_times_s[-1], per_point))

    def test_scenario(self):
        getattr(self, "run_" + self.scenario)()


if __name__ == "__main__":
    rospy.init_node("e2e", anonymous=True)
    rostest.rosrun("motomini_dik", "e2e_tracking_" + rospy.get_param("~scenario", "paper"), E2E)
