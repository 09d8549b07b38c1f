#!/usr/bin/env python3
"""rostest peer of mock_motoman_driver, in rospy with genpy-generated MotoROS classes.

Connecting at all proves the md5sums on the wire (rospy refuses topics and services whose md5
differs). Then every MotoROS rule: a bad command and the status it must produce, a good
streamed sequence accepted and followed, enable/disable/stop_motion, the streaming timeout,
joint_path_command (topic and service), and the fault injection services.

As on a real YRC1000micro (/work/shared/motoros-simple-message.md section 3.5): a point the
firmware refuses (3011, 3013, 3015, 3016, NOT_READY) is no alarm. The driver takes the message
(`joint_command: ACCEPTED: ...`), sends the point, and the firmware's reply comes back as a
second `~command_result` line `joint_command point: REFUSED: MotoROS refused joint_command point
N: RESULT (r) / SUBCODE NAME: text` and a `motion_refused` message; robot_status shows no error.
"""
import os
import sys
import math
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import motoros_msgs  # noqa: E402,F401  (generates every msg/ package)

import rospy  # noqa: E402
import rostest  # noqa: E402
from control_msgs.msg import FollowJointTrajectoryFeedback  # noqa: E402
from industrial_msgs.msg import RobotStatus, TriState  # noqa: E402
from industrial_msgs.srv import CmdJointTrajectory, StopMotion  # noqa: E402
from motoman_msgs.srv import (ReadGroupIO, ReadMRegister, ReadSingleIO, SelectTool,  # noqa: E402
                              WriteGroupIO, WriteMRegister, WriteSingleIO)
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint  # noqa: E402
from motomini_dik.msg import MotionRefused  # noqa: E402

PKG = "motomini_dik"
MD5 = {  # the shared interface facts' table (the five I/O and tool services: genmsg, tests/md5.rs)
    "industrial_msgs/RobotStatus": "b733cb45a38101840b75c4c0d6093d19",
    "control_msgs/FollowJointTrajectoryFeedback": "10817c60c2486ef6b33e97dcd87f4474",
    "industrial_msgs/CmdJointTrajectory": "94fdf82abbbb1071bc31be1a2aea4fcd",
    "industrial_msgs/StopMotion": "50b1f38f75f5677e5692f3b3e7e1ea48",
    "motoman_msgs/ReadSingleIO": "46cc8843a2b05da36149122d04a523ad",
    "motoman_msgs/WriteSingleIO": "615ffdbac96f4fdce6e76dce79d5f3b5",
    "motoman_msgs/SelectTool": "afb2fb884fcd9c28c81c82056d543156",
    "motoman_msgs/ReadGroupIO": "03d3163d23ccb5ce5e6b4c3d424efed3",
    "motoman_msgs/WriteGroupIO": "442d77ce292ab13600e884d7860398a9",
    "motoman_msgs/ReadMRegister": "a3d35ac86126c0934861b8c43f69c8b8",
    "motoman_msgs/WriteMRegister": "6b8bb3bb740ab645ad65c2abec91e614",
    "sensor_msgs/JointState": "3066dcd76a6cfaef579bd0f34173e9fd",
    "trajectory_msgs/JointTrajectory": "65b4f94a94d1ed67169da35a02f33d3f",
    "std_srvs/Trigger": "937c9679a518e3a18d831e57125ea522",
}
DRIVER = "/mock_motoman_driver"


class Peer(object):
    """Latest state and every command result, collected by callbacks."""

    def __init__(self):
        self.lock = threading.Condition()
        self.joint_states = None
        self.joint_state_times = []
        self.feedback = None
        self.status = None
        self.results = []
        self.refused = []
        rospy.Subscriber("joint_states", JointState, self._js)
        rospy.Subscriber("feedback_states", FollowJointTrajectoryFeedback, self._fb)
        rospy.Subscriber("robot_status", RobotStatus, self._st)
        rospy.Subscriber(DRIVER + "/command_result", String, self._res)
        rospy.Subscriber("motion_refused", MotionRefused, self._refused)
        self.stream = rospy.Publisher("joint_command", JointTrajectory, queue_size=1000)
        self.path_topic = rospy.Publisher("joint_path_command", JointTrajectory, queue_size=10)
        for name in ("robot_enable", "robot_disable", "stop_motion", "joint_path_command",
                     "read_single_io", "write_single_io", "read_group_io", "write_group_io",
                     "read_mregister", "write_mregister", "select_tool", DRIVER + "/set_estop",
                     DRIVER + "/inject_alarm", DRIVER + "/inject_stale_state",
                     DRIVER + "/set_drop_commands"):
            rospy.wait_for_service(name, timeout=300)  # the wrapper may be rebuilding the node
        self.enable = rospy.ServiceProxy("robot_enable", Trigger)
        self.disable = rospy.ServiceProxy("robot_disable", Trigger)
        self.stop_motion = rospy.ServiceProxy("stop_motion", StopMotion)
        self.path_srv = rospy.ServiceProxy("joint_path_command", CmdJointTrajectory)
        self.read_io = rospy.ServiceProxy("read_single_io", ReadSingleIO)
        self.write_io = rospy.ServiceProxy("write_single_io", WriteSingleIO)
        self.read_group = rospy.ServiceProxy("read_group_io", ReadGroupIO)
        self.write_group = rospy.ServiceProxy("write_group_io", WriteGroupIO)
        self.read_mreg = rospy.ServiceProxy("read_mregister", ReadMRegister)
        self.write_mreg = rospy.ServiceProxy("write_mregister", WriteMRegister)
        self.select_tool = rospy.ServiceProxy("select_tool", SelectTool)
        self.set_estop = rospy.ServiceProxy(DRIVER + "/set_estop", SetBool)
        self.inject_alarm = rospy.ServiceProxy(DRIVER + "/inject_alarm", Trigger)
        self.inject_stale = rospy.ServiceProxy(DRIVER + "/inject_stale_state", Trigger)
        self.set_drop = rospy.ServiceProxy(DRIVER + "/set_drop_commands", SetBool)
        deadline = time.time() + 30
        while time.time() < deadline and (self.stream.get_num_connections() == 0
                                          or self.path_topic.get_num_connections() == 0
                                          or self.status is None or self.joint_states is None):
            time.sleep(0.05)

    def _js(self, m):
        with self.lock:
            self.joint_states = m
            self.joint_state_times.append(time.time())
            self.lock.notify_all()

    def _fb(self, m):
        with self.lock:
            self.feedback = m

    def _st(self, m):
        with self.lock:
            self.status = m
            self.lock.notify_all()

    def _res(self, m):
        with self.lock:
            self.results.append(m.data)
            self.lock.notify_all()

    def _refused(self, m):
        with self.lock:
            self.refused.append(m)
            self.lock.notify_all()

    def marks(self):
        """(number of command results, number of motion_refused messages) so far."""
        with self.lock:
            return len(self.results), len(self.refused)

    def refusal_after(self, marks, timeout=2.0):
        """The first REFUSED `~command_result` line and motion_refused message after `marks`
        (from marks()); (None, None) where none came within the timeout."""
        n, m = marks
        self.wait_for(lambda: any(": REFUSED: " in x for x in self.results[n:]) and len(self.refused) > m, timeout)
        with self.lock:
            line = next((x for x in self.results[n:] if ": REFUSED: " in x), None)
            msg = self.refused[m] if len(self.refused) > m else None
        return line, msg

    def quiet(self, seconds=0.3):
        """Waits until no command result has arrived for `seconds` (late REFUSED lines of a
        test must not be taken for the next test's results)."""
        deadline = time.time() + 10.0
        while time.time() < deadline:
            n = self.marks()
            time.sleep(seconds)
            if self.marks() == n:
                return

    def q(self):
        with self.lock:
            return list(self.joint_states.position)

    def wait_for(self, predicate, timeout=3.0):
        """Waits until predicate() (called under the lock) is true; returns it."""
        deadline = time.time() + timeout
        with self.lock:
            while not predicate():
                left = deadline - time.time()
                if left <= 0:
                    return predicate()
                self.lock.wait(left)
            return True

    def fresh_status(self):
        """The first robot_status received after this call."""
        with self.lock:
            old = self.status
        self.wait_for(lambda: self.status is not old, 1.0)
        return self.status

    def call_path(self, traj, timeout=2.0):
        """Calls the joint_path_command service; returns (return code, command result)."""
        with self.lock:
            n = len(self.results)
        code = self.path_srv(traj).code.val

        def mine():
            return next((x for x in self.results[n:] if x.startswith("joint_path_command service: ")), None)
        self.wait_for(lambda: mine() is not None, timeout)
        with self.lock:
            return code, mine()

    def send(self, publisher, traj, timeout=2.0):
        """Publishes traj and returns the command result it produced: the first new
        `~command_result` line of that topic (`joint_command: ...`; a late line of another
        command, e.g. `robot_enable: ...`, or a firmware's `joint_command point: REFUSED` is
        not it)."""
        prefix = publisher.name.split("/")[-1] + ": "
        with self.lock:
            n = len(self.results)
        publisher.publish(traj)

        def mine():
            return next((x for x in self.results[n:] if x.startswith(prefix)), None)
        self.wait_for(lambda: mine() is not None, timeout)
        with self.lock:
            return mine()


def point(q, qd, t):
    return JointTrajectoryPoint(positions=list(q), velocities=list(qd), time_from_start=rospy.Duration(t))


def traj(names, points):
    return JointTrajectory(joint_names=list(names), points=points)


def moved(q, j, delta):
    q = list(q)
    q[j] += delta
    return q


ZERO = [0.0] * 6


class MockDriverTest(unittest.TestCase):
    peer = None

    @classmethod
    def setUpClass(cls):
        rospy.init_node("mock_driver_peer", anonymous=True)
        cls.peer = Peer()
        cls.names = rospy.get_param("controller_joint_names")

    def setUp(self):
        p = self.peer
        p.set_drop(False)
        p.set_estop(False)
        self.assertTrue(p.enable().success)
        p.stop_motion()
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.FALSE
                                   and p.status.in_error.val == TriState.FALSE, 3.0))
        time.sleep(0.1)
        p.quiet(0.2)

    # -- helpers ------------------------------------------------------------------------------
    def start(self):
        """Starts streaming at the current position; returns (q, result)."""
        q = self.peer.q()
        r = self.peer.send(self.peer.stream, traj(self.names, [point(q, ZERO, 0.0)]))
        return q, r

    def assert_error(self, code):
        p = self.peer
        ok = p.wait_for(lambda: p.status.in_error.val == TriState.TRUE and p.status.error_code == code, 1.0)
        self.assertTrue(ok, "robot_status: in_error %d, error_code %d (want %d)"
                        % (p.status.in_error.val, p.status.error_code, code))
        self.assertEqual(p.status.motion_possible.val, TriState.FALSE)

    def assert_refused(self, marks, result, result_name, subcode, subcode_name, meaning, sequence=None):
        """A refusal from the firmware after `marks`: the REFUSED line, the motion_refused
        message, and no alarm on robot_status (a refusal is a reply, not a controller alarm)."""
        p = self.peer
        line, msg = p.refusal_after(marks)
        with p.lock:
            seen = p.results[marks[0]:]
        self.assertIsNotNone(line, "no REFUSED line; results: %s" % seen)
        text = "%s (%d) / %d %s: %s" % (result_name, result, subcode, subcode_name, meaning)
        seq = "" if sequence is None else " %d" % sequence
        self.assertTrue(line.startswith("joint_command point: REFUSED: MotoROS refused joint_command point%s" % seq), line)
        self.assertTrue(line.endswith(": " + text), "%r does not end with %r" % (line, text))
        self.assertIsNotNone(msg, "no motion_refused message")
        self.assertEqual((msg.request, msg.result, msg.result_name, msg.subcode, msg.subcode_name, msg.text),
                         ("joint_command point", result, result_name, subcode, subcode_name, text))
        if sequence is not None:
            self.assertEqual(msg.sequence, sequence)
        st = p.fresh_status()
        self.assertEqual((st.in_error.val, st.error_code), (TriState.FALSE, 0), "a refused point is no alarm")
        return line, msg

    # -- wire ---------------------------------------------------------------------------------
    def test_md5sums_on_the_wire(self):
        for cls in (RobotStatus, FollowJointTrajectoryFeedback, CmdJointTrajectory, StopMotion,
                    ReadSingleIO, WriteSingleIO, SelectTool, ReadGroupIO, WriteGroupIO, ReadMRegister,
                    WriteMRegister, JointState, JointTrajectory, Trigger):
            self.assertEqual(cls._md5sum, MD5[cls._type], cls._type)
        # The subscriptions delivered messages and the proxies answered: md5s matched on the wire.
        p = self.peer
        self.assertIsNotNone(p.status)
        self.assertIsNotNone(p.feedback)
        self.assertTrue(p.stop_motion().code.val == 1)
        self.assertGreater(p.stream.get_num_connections(), 0)

    def test_state_topics_content(self):
        p = self.peer
        js, fb, st = p.joint_states, p.feedback, p.status
        self.assertEqual(list(js.name), self.names)
        self.assertEqual((len(js.position), len(js.velocity), len(js.effort)), (6, 6, 0))
        self.assertEqual(list(fb.joint_names), self.names)
        self.assertEqual(len(fb.actual.positions), 6)
        self.assertEqual(len(fb.actual.velocities), 6)
        # MotoROS never sets JOINT_FEEDBACK's time and acceleration bits (fact sheet 2.3): the
        # driver leaves accelerations empty and time_from_start 0.
        self.assertEqual(len(fb.actual.accelerations), 0)
        self.assertEqual(fb.actual.time_from_start, rospy.Duration(0))
        self.assertEqual(len(fb.desired.positions) + len(fb.error.positions), 0)
        self.assertEqual(st.mode.val, 2)
        self.assertEqual(st.drives_powered.val, TriState.TRUE)
        self.assertEqual(st.e_stopped.val, TriState.FALSE)

    def test_io_relay(self):
        p = self.peer
        self.assertTrue(p.write_io(27010, 1).success)
        r = p.read_io(27010)
        self.assertTrue(r.success)
        self.assertEqual(r.value, 1)
        # The in-process firmware answers by the same rules as motoros_sim (wire::io_rules).
        self.assertTrue(p.write_group(2702, 0x81).success)
        self.assertEqual(p.read_group(2702).value, 0x81)
        self.assertEqual([p.read_io(27020 + i).value for i in (0, 1, 7)], [1, 0, 1])
        r = p.write_group(2001, 1)
        self.assertFalse(r.success)
        self.assertIn("write_group_io 2001 = 1: address cannot be written (1002)", r.message)
        self.assertTrue(p.write_mreg(10, 513).success)
        self.assertEqual(p.read_mreg(1000010).value, 513)
        r = p.read_mreg(1000)
        self.assertFalse(r.success)
        self.assertIn("read_mregister 1000: address cannot be read (1001)", r.message)
        self.assertTrue(p.select_tool(0, 2).success)
        r = p.select_tool(1, 2)
        self.assertFalse(r.success)
        self.assertIn("3004 GROUPNO", r.message)
        self.assertIn("3017 DATA_TOOLNO", p.select_tool(0, 64).message)

    # -- enable / disable / stop ----------------------------------------------------------------
    def test_disable_then_enable(self):
        p = self.peer
        self.assertTrue(p.disable().success)
        # robot_disable is STOP_MOTION then STOP_TRAJ_MODE, as motoman_driver: INIT_ROS ends,
        # the servos stay on. The start point goes to the firmware, which answers NOT_READY
        # 5008 NOT_STARTED (a refusal, not an alarm).
        self.assertTrue(p.wait_for(lambda: p.status.motion_possible.val == TriState.FALSE, 1.0))
        self.assertEqual(p.fresh_status().drives_powered.val, TriState.TRUE)
        marks = p.marks()
        q, r = self.start()
        self.assertIn("ACCEPTED", r)
        self.assert_refused(marks, 5, "NOT_READY", 5008, "NOT_STARTED", "no job running: INIT_ROS is missing or could not be started; check that the job INIT_ROS exists on the pendant (JOB list) and can start", 0)
        self.assertTrue(p.enable().success)
        self.assertTrue(p.wait_for(lambda: p.status.drives_powered.val == TriState.TRUE
                                   and p.status.motion_possible.val == TriState.TRUE, 1.0))
        q, r = self.start()
        self.assertIn("ACCEPTED", r)

    def test_stop_motion_halts_streamed_motion(self):
        p = self.peer
        q, r = self.start()
        self.assertIn("ACCEPTED", r)
        p.send(p.stream, traj(self.names, [point(moved(q, 0, 0.4), ZERO, 2.0)]))
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.TRUE, 1.5))
        time.sleep(0.3)
        self.assertEqual(p.stop_motion().code.val, 1)
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.FALSE, 1.0))
        here = p.q()
        self.assertLess(here[0], q[0] + 0.3, "kept moving after stop_motion")
        self.assertEqual(p.fresh_status().drives_powered.val, TriState.TRUE)
        # Stopped means IDLE: the next point must again be a start point.
        r = p.send(p.stream, traj(self.names, [point(here, [0.1] + ZERO[1:], 3.0)]))
        self.assertIn("Starting joint point must contain zero velocity", r)

    # -- point streaming ----------------------------------------------------------------------
    def test_good_streamed_sequence_is_followed(self):
        p = self.peer
        q0, r = self.start()
        self.assertIn("ACCEPTED", r)
        period, duration, amplitude = 0.02, 1.0, 0.1
        t0 = time.time()
        first_motion = [None]
        n = int(duration / period)
        for k in range(1, n + 1):
            t = k * period
            s = t / duration
            # Smooth rest-to-rest move of joint 1 (cycloid): position and velocity.
            qk = moved(q0, 0, amplitude * (s - math.sin(2 * math.pi * s) / (2 * math.pi)))
            vk = [amplitude / duration * (1 - math.cos(2 * math.pi * s))] + ZERO[1:]
            while time.time() < t0 + t:
                if first_motion[0] is None and p.q()[0] > q0[0] + 1e-6:
                    first_motion[0] = time.time()
                time.sleep(0.001)
            r = p.send(p.stream, traj(self.names, [point(qk, vk, t)]))
            self.assertIsNotNone(r)
            self.assertIn("ACCEPTED", r)
        self.assertTrue(p.wait_for(lambda: abs(p.joint_states.position[0] - (q0[0] + amplitude)) < 1e-5, 2.0),
                        "did not reach the end point: %s" % p.q())
        self.assertEqual(p.fresh_status().in_error.val, TriState.FALSE)
        if first_motion[0] is None:
            first_motion[0] = time.time()
        # First moving point was sent at t0 + period.
        latency = first_motion[0] - (t0 + period)
        print("measured command-to-motion latency: %.3f s" % latency)
        self.assertGreater(latency, 0.15)
        self.assertLess(latency, 0.35)

    def test_rule_start_must_have_zero_velocity(self):
        p = self.peer
        r = p.send(p.stream, traj(self.names, [point(p.q(), [0.0, 0.01, 0, 0, 0, 0], 0.0)]))
        self.assertEqual(r, "joint_command: REJECTED: Starting joint point must contain zero velocity")
        self.assertEqual(p.fresh_status().in_error.val, TriState.FALSE)

    def test_rule_start_mismatch_3011(self):
        p = self.peer
        marks = p.marks()
        r = p.send(p.stream, traj(self.names, [point(moved(p.q(), 2, 1e-3), ZERO, 0.0)]))
        self.assertEqual(r, "joint_command: ACCEPTED: point streaming started at time_from_start 0 s")
        line, _ = self.assert_refused(marks, 3, "INVALID", 3011, "DATA_START_POS",
                                      "Trajectory start position doesn't match current robot position", 0)
        self.assertEqual(line, "joint_command point: REFUSED: MotoROS refused joint_command point 0: INVALID (3) / "
                         "3011 DATA_START_POS: Trajectory start position doesn't match current robot position")
        self.assertEqual(p.status.motion_possible.val, TriState.TRUE)
        # The stream is over (IDLE): a moving point is not a start point ...
        r = p.send(p.stream, traj(self.names, [point(p.q(), [0.01] + ZERO[1:], 0.1)]))
        self.assertIn("Starting joint point must contain zero velocity", r)
        # ... and a start at the current position works at once, no robot_enable needed.
        marks = p.marks()
        q, r = self.start()
        self.assertIn("ACCEPTED: point streaming started", r)
        time.sleep(0.3)
        self.assertEqual(p.marks()[1], marks[1], "the start at the current position was refused")

    def test_rule_missing_velocities_3015(self):
        # motoman_driver sends a point without velocities with the velocity bit of valid_fields
        # clear; MotoROS answers INVALID 3015 (interface facts: "positions, velocities and time
        # are all required (firmware result 3015 otherwise)").
        p = self.peer
        q, r = self.start()
        marks = p.marks()
        bad = traj(self.names, [JointTrajectoryPoint(positions=q, time_from_start=rospy.Duration(0.1))])
        r = p.send(p.stream, bad)
        self.assertIsNotNone(r)
        self.assert_refused(marks, 3, "INVALID", 3015, "DATA_INSUFFICIENT", "valid_fields lacks time, position or velocity", 1)

    def test_rule_velocity_limit_refused_before_it_is_sent(self):
        # A point whose velocity is above the axis' maximum (MotoROS would answer INVALID 3013)
        # is refused by the driver before it is sent (docs/motoros-driver.md rule 11), naming
        # the point, the joint and both speeds; the stream is stopped.
        p = self.peer
        q, r = self.start()
        r = p.send(p.stream, traj(self.names, [point(q, [0, 0, 7.4, 0, 0, 0], 0.1)]))
        self.assertEqual(r, "joint_command: STOPPED: point 1 joint 3: velocity 7.40000 rad/s above the controller's maximum 7.3304 rad/s; streaming stopped")
        # The refusal ended the stream.
        r = p.send(p.stream, traj(self.names, [point(q, [0.01] + ZERO[1:], 0.2)]))
        self.assertIn("Starting joint point must contain zero velocity", r)

    def test_rule_time_limit_3016(self):
        p = self.peer
        q, r = self.start()
        marks = p.marks()
        self.assertIn("ACCEPTED", p.send(p.stream, traj(self.names, [point(q, ZERO, 14400.0)])))
        self.assert_refused(marks, 3, "INVALID", 3016, "DATA_TIME", "time_from_start of 14400 s or more", 1)

    def test_rule_time_must_increase(self):
        p = self.peer
        q, r = self.start()
        self.assertIn("ACCEPTED", p.send(p.stream, traj(self.names, [point(moved(q, 0, 0.01), ZERO, 0.5)])))
        r = p.send(p.stream, traj(self.names, [point(moved(q, 0, 0.02), ZERO, 0.5)]))
        self.assertTrue(r.startswith("joint_command: STOPPED") and "not greater" in r, r)
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.FALSE, 2.0))
        self.assertEqual(p.status.in_error.val, TriState.FALSE)

    def test_rule_exactly_one_point(self):
        p = self.peer
        q = p.q()
        r = p.send(p.stream, traj(self.names, [point(q, ZERO, 0.0), point(q, ZERO, 1.0)]))
        self.assertIn("exactly one point", r)

    def test_rule_empty_message_stops(self):
        p = self.peer
        q, r = self.start()
        p.send(p.stream, traj(self.names, [point(moved(q, 0, 0.3), ZERO, 1.5)]))
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.TRUE, 1.5))
        r = p.send(p.stream, traj(self.names, []))
        self.assertIn("ACCEPTED: empty joint_command: point streaming stopped", r)
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.FALSE, 1.0))
        self.assertLess(p.q()[0], q[0] + 0.25)

    def test_rule_queue_overflow(self):
        p = self.peer
        q, r = self.start()
        with p.lock:
            n = len(p.results)
        # 0.5 s points sent as fast as possible. The firmware buffers 200 increments of 4 ms
        # (0.8 s of motion: one 0.5 s point and part of the next, which stays pending) and
        # answers BUSY to the next, which the driver holds to resend; its queue takes 20 more;
        # the robot consumes 2 a second: the point after those overflows.
        for k in range(1, 301):
            p.stream.publish(traj(self.names, [point(moved(q, 0, 1e-5 * k), ZERO, 0.5 * k)]))
            time.sleep(0.002)  # 500 points/s: 1000 times faster than they are consumed
        self.assertTrue(p.wait_for(lambda: any("max allowed elements" in x for x in p.results[n:]), 30.0),
                        "no overflow among %d results" % (len(p.results) - n))
        # Let the rest of the burst arrive (each message gets a result) so none spills into the
        # next test: after the stop they are start points, which the firmware refuses (3011:
        # 1e-5 * k rad from the commanded position), each an extra REFUSED line.
        self.assertTrue(p.wait_for(lambda: len([x for x in p.results[n:] if ": REFUSED: " not in x]) >= 300, 30.0),
                        "only %d of 300 results" % (len(p.results) - n))
        p.quiet()
        with p.lock:
            results = p.results[n:]
        stopped_at = next(i for i, x in enumerate(results) if "max allowed elements" in x)
        # 20 in the driver's queue, plus the ones the firmware took or answered BUSY (3 or 4).
        self.assertGreaterEqual(stopped_at, 20)
        self.assertLessEqual(stopped_at, 30, "the firmware buffered more than 0.8 s of motion")
        self.assertTrue(all("ACCEPTED" in x for x in results[:stopped_at]), results[:stopped_at])
        self.assertTrue(all("3011" in x for x in results[stopped_at:] if ": REFUSED: " in x))
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.FALSE, 2.0))
        self.assertEqual(p.fresh_status().in_error.val, TriState.FALSE)

    def test_busy_backpressure(self):
        """More points than the firmware's 0.8 s queue holds: it answers BUSY, the driver
        resends; every point is accepted and the arm reaches the last one."""
        p = self.peer
        q, r = self.start()
        self.assertIn("ACCEPTED", r)
        marks = p.marks()
        # 25 points 0.1 s apart (2.5 s of motion) published at 50 Hz, in 0.5 s: the firmware
        # holds 0.8 s (8 points and a pending one) and answers BUSY to the next; the driver
        # resends it and queues the rest (at most 16 < 20 while the arm consumes 10 a second).
        n, amplitude, duration = 25, 0.05, 2.5
        for k in range(1, n + 1):
            s = k / float(n)
            qk = moved(q, 0, amplitude * (s - math.sin(2 * math.pi * s) / (2 * math.pi)))
            vk = [amplitude / duration * (1 - math.cos(2 * math.pi * s))] + ZERO[1:]
            p.stream.publish(traj(self.names, [point(qk, vk, k * duration / n)]))
            time.sleep(0.02)
        self.assertTrue(p.wait_for(lambda: len(p.results) >= marks[0] + n, 5.0))
        with p.lock:
            results = p.results[marks[0]:]
        self.assertTrue(all("ACCEPTED" in x for x in results), results)
        self.assertTrue(p.wait_for(lambda: abs(p.joint_states.position[0] - (q[0] + amplitude)) < 1e-5, 5.0),
                        "did not reach the last point: %s" % p.q())
        self.assertEqual(p.marks()[1], marks[1], "a point was refused")
        with p.lock:
            results = p.results[marks[0]:]
        self.assertTrue(all("ACCEPTED" in x for x in results), results)

    def test_streaming_timeout(self):
        p = self.peer
        q, r = self.start()
        self.assertIn("ACCEPTED", p.send(p.stream, traj(self.names, [point(moved(q, 0, 0.005), ZERO, 0.2)])))
        time.sleep(2.5)  # within 3.0 s: still streaming
        self.assertIn("ACCEPTED", p.send(p.stream, traj(self.names, [point(moved(q, 0, 0.01), ZERO, 0.4)])))
        time.sleep(3.3)  # now back to IDLE: a moving point is refused as a start
        r = p.send(p.stream, traj(self.names, [point(moved(q, 0, 0.015), [0.01] + ZERO[1:], 0.6)]))
        self.assertIn("Starting joint point must contain zero velocity", r)
        q, r = self.start()
        self.assertIn("ACCEPTED: point streaming started", r)

    # -- joint_path_command ---------------------------------------------------------------------
    def test_path_service_rules_and_motion(self):
        p = self.peer
        q = p.q()
        goal = moved(q, 1, 0.05)
        bad_start = traj(self.names, [point(goal, ZERO, 0.0), point(q, ZERO, 1.0)])
        code, r = p.call_path(bad_start)
        self.assertEqual(code, -1)
        self.assertIn("Trajectory doesn't start at current position.", r)
        no_vel = traj(self.names, [point(q, ZERO, 0.0), JointTrajectoryPoint(positions=goal, time_from_start=rospy.Duration(1.0))])
        code, r = p.call_path(no_vel)
        self.assertEqual(code, -1)
        self.assertIn("Missing velocity data for trajectory pt 1", r)
        fast = traj(self.names, [point(q, ZERO, 0.0), point(goal, [0, 6.0, 0, 0, 0, 0], 1.0)])
        code, r = p.call_path(fast)
        self.assertEqual(code, -1)
        self.assertIn("Max velocity exceeded", r)
        good = traj(self.names, [point(q, ZERO, 0.0), point(goal, ZERO, 0.5)])
        t0 = time.time()
        self.assertEqual(p.call_path(good)[0], 1)
        self.assertTrue(p.wait_for(lambda: p.joint_states.position[1] > q[1] + 1e-6, 2.0))
        overhead = time.time() - t0
        print("measured joint_path_command start delay: %.3f s" % overhead)
        self.assertGreater(overhead, 0.5)
        self.assertTrue(p.wait_for(lambda: abs(p.joint_states.position[1] - goal[1]) < 1e-5, 2.0))

    def test_path_topic_and_no_splicing(self):
        # motoman_driver is IDLE again once the last point is acknowledged, so splicing is only
        # refused while points are still being sent: a path longer than the firmware's 0.8 s
        # queue (21 points over 2 s, BUSY after the first 0.8 s).
        p = self.peer
        q = p.q()
        goal = moved(q, 0, -0.2)
        points = [point(q, ZERO, 0.0)]
        for k in range(1, 21):
            s = k / 20.0
            points.append(point(moved(q, 0, -0.2 * (s - math.sin(2 * math.pi * s) / (2 * math.pi))),
                                [-0.2 / 2.0 * (1 - math.cos(2 * math.pi * s))] + ZERO[1:], 2.0 * s))
        r = p.send(p.path_topic, traj(self.names, points))
        self.assertIn("ACCEPTED: trajectory of 21 points started", r)
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.TRUE, 1.5))
        here = p.q()
        code, r = p.call_path(traj(self.names, [point(here, ZERO, 0.0), point(q, ZERO, 1.0)]))
        self.assertEqual(code, -1)
        self.assertIn("Trajectory splicing not yet implemented, stopping current motion.", r)
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.FALSE, 1.0))
        self.assertGreater(p.q()[0], goal[0] + 0.05, "splicing did not stop the motion")

    # -- faults -------------------------------------------------------------------------------
    def test_fault_estop(self):
        p = self.peer
        self.assertTrue(p.set_estop(True).success)
        self.assertTrue(p.wait_for(lambda: p.status.e_stopped.val == TriState.TRUE
                                   and p.status.drives_powered.val == TriState.FALSE, 1.0))
        r = p.enable()
        self.assertFalse(r.success)
        self.assertIn("NOT_READY (5) / 5003 ESTOP", r.message)
        marks = p.marks()
        q, r = self.start()
        self.assertIn("ACCEPTED", r)
        line, _ = p.refusal_after(marks)
        self.assertIsNotNone(line, "the start point was not refused")
        self.assertIn("NOT_READY (5) / 5003 ESTOP", line)
        p.set_estop(False)
        self.assertTrue(p.enable().success)
        self.assertTrue(p.wait_for(lambda: p.status.motion_possible.val == TriState.TRUE, 1.0))

    def test_fault_alarm(self):
        p = self.peer
        rospy.set_param(DRIVER + "/fault/inject_alarm_code", 4321)
        self.assertTrue(p.inject_alarm().success)
        self.assert_error(4321)
        self.assertEqual(p.status.drives_powered.val, TriState.FALSE)
        # START_TRAJ_MODE resets a resettable alarm and switches the servos on.
        r = p.enable()
        self.assertTrue(r.success, r.message)
        self.assertTrue(p.wait_for(lambda: p.status.in_error.val == TriState.FALSE and p.status.error_code == 0
                                   and p.status.drives_powered.val == TriState.TRUE, 1.0))

    def test_fault_stale_state(self):
        p = self.peer
        rospy.set_param(DRIVER + "/fault/stale_duration_s", 1.0)
        t0 = time.time()
        self.assertTrue(p.inject_stale().success)
        time.sleep(1.4)
        with p.lock:
            times = [t for t in p.joint_state_times if t > t0 - 0.1]
        gaps = [b - a for a, b in zip(times, times[1:])]
        self.assertTrue(gaps and max(gaps) > 0.9, "largest joint_states gap %s" % (max(gaps) if gaps else None))

    def test_fault_dropped_commands(self):
        p = self.peer
        p.set_drop(True)
        q, r = self.start()
        self.assertIn("DROPPED", r)
        p.set_drop(False)
        q, r = self.start()
        self.assertIn("ACCEPTED", r)


if __name__ == "__main__":
    rostest.rosrun(PKG, "mock_driver_peer", MockDriverTest, sys.argv)
