#!/usr/bin/env python3
"""rostest peer of the driver's FollowJointTrajectory action server (joint_trajectory_action/*),
as MoveIt's simple controller manager drives it: Debian's actionlib.SimpleActionClient with
genpy classes generated from our msg/ files (test/motoros_msgs.py).

Connecting at all proves the md5sums on the wire (rospy refuses topics whose md5 differs from
the rosrust publisher's). Then: a 2-point goal succeeds and the arm is there; wrong joint names
are REJECTED (INVALID_JOINTS); a cancel mid-motion stops the arm short of the target; a goal
off the current position is REJECTED with the driver's text (joint_trajectory_controller's
answer to a goal that fails validation); a new goal preempts the running one; the goal's
tolerances as joint_trajectory_controller reads them: a path_tolerance the arm keeps succeeds,
one it cannot keep aborts with PATH_TOLERANCE_VIOLATED, a goal_time_tolerance shorter than the
start latency aborts with GOAL_TOLERANCE_VIOLATED and one with the margin of docs/moveit.md
succeeds. The start latency (goal sent -> the arm moves) is measured and printed.
"""
import os
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import motoros_msgs  # noqa: E402,F401  (generates every msg/ package)

import actionlib  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from actionlib_msgs.msg import GoalStatus, GoalStatusArray  # noqa: E402
from control_msgs.msg import (FollowJointTrajectoryAction, FollowJointTrajectoryActionFeedback,  # noqa: E402
                              FollowJointTrajectoryActionGoal, FollowJointTrajectoryActionResult,
                              FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal,
                              FollowJointTrajectoryResult, JointTolerance)
from industrial_msgs.msg import RobotStatus, TriState  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint  # noqa: E402

PKG = "motomini_dik"
ACTION = "joint_trajectory_action"
# genpy's md5sums of the vendored control_msgs 1.5 definitions (the Rust lib test checks
# rosrust's against the same values); actionlib_msgs' are Debian's own.
MD5 = {
    "control_msgs/FollowJointTrajectoryAction": "bc4f9b743838566551c0390c65f1a248",
    "control_msgs/FollowJointTrajectoryActionGoal": "cff5c1d533bf2f82dd0138d57f4304bb",
    "control_msgs/FollowJointTrajectoryActionResult": "c4fb3b000dc9da4fd99699380efcc5d9",
    "control_msgs/FollowJointTrajectoryActionFeedback": "d8920dc4eae9fc107e00999cce4be641",
    "control_msgs/FollowJointTrajectoryGoal": "69636787b6ecbde4d61d711979bc7ecb",
    "control_msgs/FollowJointTrajectoryResult": "493383b18409bfb604b4e26c676401d2",
    "control_msgs/FollowJointTrajectoryFeedback": "10817c60c2486ef6b33e97dcd87f4474",
    "control_msgs/JointTolerance": "f544fe9c16cf04547e135dd6063ff5be",
    "actionlib_msgs/GoalStatusArray": "8b2b82f13216d0a8ea88bd3af735e619",
}
STATE_NAMES = {v: k for k, v in vars(GoalStatus).items() if k.isupper() and isinstance(v, int)}


class Peer(object):
    """Latest joint_states and robot_status, and every action status/feedback seen."""

    def __init__(self):
        self.lock = threading.Condition()
        self.joint_states = None
        self.status = None
        self.feedback_count = 0
        rospy.Subscriber("joint_states", JointState, self._js)
        rospy.Subscriber("robot_status", RobotStatus, self._st)
        rospy.Subscriber(ACTION + "/feedback", FollowJointTrajectoryActionFeedback, self._fb)
        self.client = actionlib.SimpleActionClient(ACTION, FollowJointTrajectoryAction)
        # The wrapper may be rebuilding the node: allow for a cargo build.
        if not self.client.wait_for_server(rospy.Duration(300)):
            raise RuntimeError("no action server on %s" % ACTION)
        self.wait_for(lambda: self.joint_states is not None and self.status is not None, 30)

    def _js(self, m):
        with self.lock:
            self.joint_states = m
            self.lock.notify_all()

    def _st(self, m):
        with self.lock:
            self.status = m
            self.lock.notify_all()

    def _fb(self, m):
        with self.lock:
            self.feedback_count += 1

    def wait_for(self, predicate, timeout):
        deadline = time.time() + timeout
        with self.lock:
            while not predicate():
                left = deadline - time.time()
                if left <= 0:
                    return predicate()
                self.lock.wait(left)
            return True

    def q(self):
        with self.lock:
            return dict(zip(self.joint_states.name, self.joint_states.position))

    def stopped(self):
        return self.status is not None and self.status.in_motion.val == TriState.FALSE


def goal(names, start, end, duration_s):
    """A 2-point goal from `start` to `end` (dicts name -> rad), zero velocities at both ends."""
    g = FollowJointTrajectoryGoal()
    g.trajectory = JointTrajectory(joint_names=list(names))
    for q, t in ((start, 0.0), (end, duration_s)):
        g.trajectory.points.append(JointTrajectoryPoint(
            positions=[q[n] for n in names], velocities=[0.0] * len(names),
            time_from_start=rospy.Duration(t)))
    return g


def moved(q, name, delta):
    q = dict(q)
    q[name] += delta
    return q


class TrajectoryActionTest(unittest.TestCase):
    peer = None

    @classmethod
    def setUpClass(cls):
        rospy.init_node("trajectory_action_peer", anonymous=True)
        cls.peer = Peer()
        cls.names = rospy.get_param("controller_joint_names")

    def setUp(self):
        p = self.peer
        self.assertTrue(p.wait_for(p.stopped, 5.0), "the arm is at rest before each test")
        time.sleep(0.1)

    def state_name(self):
        return STATE_NAMES.get(self.peer.client.get_state(), "?")

    def test_md5sums(self):
        for cls in (FollowJointTrajectoryAction, FollowJointTrajectoryActionGoal,
                    FollowJointTrajectoryActionResult, FollowJointTrajectoryActionFeedback,
                    FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
                    FollowJointTrajectoryFeedback, JointTolerance, GoalStatusArray):
            self.assertEqual(cls._md5sum, MD5[cls._type], cls._type)
        # wait_for_server returned: status, result and feedback are connected with these md5s.

    def test_goal_succeeds_and_the_arm_is_there(self):
        p = self.peer
        start = p.q()
        end = moved(start, self.names[0], 0.2)
        n_feedback = p.feedback_count
        t0 = time.time()
        p.client.send_goal(goal(self.names, start, end, 2.0))
        self.assertTrue(p.client.wait_for_result(rospy.Duration(10.0)), "no result in 10 s")
        took = time.time() - t0
        self.assertEqual(p.client.get_state(), GoalStatus.SUCCEEDED,
                         "%s: %s" % (self.state_name(), p.client.get_goal_status_text()))
        self.assertEqual(p.client.get_result().error_code, FollowJointTrajectoryResult.SUCCESSFUL)
        self.assertGreaterEqual(took, 2.0, "succeeded before the trajectory's end")
        here = p.q()
        for n in self.names:
            self.assertLess(abs(here[n] - end[n]), 0.01, "%s at %.4f, target %.4f" % (n, here[n], end[n]))
        self.assertTrue(p.stopped())
        self.assertGreater(p.feedback_count, n_feedback, "action feedback while the goal ran")

    def test_wrong_joint_names_are_rejected(self):
        p = self.peer
        start = p.q()
        g = goal(self.names, start, moved(start, self.names[0], 0.1), 1.0)
        g.trajectory.joint_names[5] = "joint_7"
        p.client.send_goal(g)
        self.assertTrue(p.client.wait_for_result(rospy.Duration(5.0)))
        self.assertEqual(p.client.get_state(), GoalStatus.REJECTED, self.state_name())
        result = p.client.get_result()
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.INVALID_JOINTS, result.error_string)
        self.assertIn("joint_6_t", result.error_string)
        time.sleep(0.5)
        self.assertTrue(p.stopped(), "nothing moved")

    def test_cancel_mid_motion_stops_the_arm(self):
        p = self.peer
        j = self.names[0]
        start = p.q()
        end = moved(start, j, -0.3)
        p.client.send_goal(goal(self.names, start, end, 3.0))
        # The mock holds a path 0.5 s and moves 0.18 s later (config/mock_driver.yaml).
        self.assertTrue(p.wait_for(lambda: p.status.in_motion.val == TriState.TRUE, 3.0), "never moved")
        time.sleep(0.7)
        p.client.cancel_goal()
        self.assertTrue(p.client.wait_for_result(rospy.Duration(3.0)))
        self.assertIn(p.client.get_state(), (GoalStatus.PREEMPTED, GoalStatus.RECALLED), self.state_name())
        self.assertTrue(p.wait_for(p.stopped, 1.0), "in_motion still TRUE 1 s after the cancel")
        stopped = p.q()[j]
        time.sleep(0.5)
        self.assertLess(abs(p.q()[j] - stopped), 1e-4, "the arm stands still")
        self.assertGreater(abs(stopped - start[j]), 0.005, "moved before the cancel")
        self.assertLess(abs(stopped - start[j]), 0.25, "short of the target (0.3 rad)")

    def test_goal_off_the_current_position_is_rejected_with_the_driver_text(self):
        p = self.peer
        start = moved(p.q(), self.names[1], 0.05)
        p.client.send_goal(goal(self.names, start, moved(start, self.names[0], 0.1), 1.0))
        self.assertTrue(p.client.wait_for_result(rospy.Duration(5.0)))
        self.assertEqual(p.client.get_state(), GoalStatus.REJECTED, self.state_name())
        text = p.client.get_goal_status_text()
        self.assertIn("doesn't start at current position", text)
        result = p.client.get_result()
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.INVALID_GOAL)
        self.assertIn("doesn't start at current position", result.error_string)

    def test_new_goal_preempts_the_running_one(self):
        p = self.peer
        client = actionlib.ActionClient(ACTION, FollowJointTrajectoryAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(10.0)))
        start = p.q()
        first = client.send_goal(goal(self.names, start, moved(start, self.names[0], 0.2), 2.0))
        # Within the mock's 0.5 s path start overhead the arm is still at `start`.
        time.sleep(0.15)
        second = client.send_goal(goal(self.names, start, moved(start, self.names[0], 0.1), 1.0))
        deadline = time.time() + 8.0
        while time.time() < deadline and (first.get_comm_state() != actionlib.CommState.DONE
                                          or second.get_comm_state() != actionlib.CommState.DONE):
            time.sleep(0.05)
        self.assertEqual(first.get_goal_status(), GoalStatus.PREEMPTED,
                         STATE_NAMES.get(first.get_goal_status()))
        self.assertEqual(second.get_goal_status(), GoalStatus.SUCCEEDED,
                         "%s: %s" % (STATE_NAMES.get(second.get_goal_status()), second.get_goal_status_text()))
        self.assertLess(abs(p.q()[self.names[0]] - (start[self.names[0]] + 0.1)), 0.01)

    def run_goal(self, g, timeout_s=10.0):
        p = self.peer
        p.client.send_goal(g)
        self.assertTrue(p.client.wait_for_result(rospy.Duration(timeout_s)), "no result in %s s" % timeout_s)
        return p.client.get_state(), p.client.get_result()

    def test_start_latency_is_measured(self):
        """Goal sent -> the first joint 1e-3 rad away from the start (what MoveIt's duration
        monitor sees as time lost); printed for docs/moveit.md."""
        p = self.peer
        j = self.names[0]
        start = p.q()
        t0 = time.time()
        p.client.send_goal(goal(self.names, start, moved(start, j, 0.1), 1.0))
        self.assertTrue(p.wait_for(lambda: abs(p.q()[j] - start[j]) > 1e-3, 5.0), "never moved")
        latency = time.time() - t0
        self.assertTrue(p.client.wait_for_result(rospy.Duration(10.0)))
        total = time.time() - t0
        self.assertEqual(p.client.get_state(), GoalStatus.SUCCEEDED, p.client.get_goal_status_text())
        line = ("start latency (goal sent -> arm moved 1e-3 rad): %.3f s; a 1.0 s goal SUCCEEDED after %.3f s"
                % (latency, total))
        print(line)
        rospy.loginfo(line)
        self.assertLess(latency, 2.0, "docs/moveit.md's margin assumes well under 2 s")

    def test_path_tolerance_kept_succeeds_and_broken_aborts(self):
        p = self.peer
        j = self.names[0]
        start = p.q()
        g = goal(self.names, start, moved(start, j, 0.15), 1.5)
        g.path_tolerance = [JointTolerance(name=n, position=0.05) for n in self.names]
        state, result = self.run_goal(g)
        self.assertEqual(state, GoalStatus.SUCCEEDED, "%s: %s" % (self.state_name(), result.error_string))
        self.assertTrue(p.wait_for(p.stopped, 5.0))
        time.sleep(0.2)
        start = p.q()
        g = goal(self.names, start, moved(start, j, 0.3), 1.5)
        g.path_tolerance = [JointTolerance(name=j, position=1e-5)]
        state, result = self.run_goal(g)
        self.assertEqual(state, GoalStatus.ABORTED, "%s: %s" % (self.state_name(), result.error_string))
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.PATH_TOLERANCE_VIOLATED, result.error_string)
        self.assertIn("path tolerance violated: %s" % j, result.error_string)
        self.assertTrue(p.wait_for(p.stopped, 2.0), "stopped after the violation")
        self.assertLess(abs(p.q()[j] - start[j]), 0.25, "stopped short of the 0.3 rad target")

    def test_goal_time_tolerance_shorter_than_the_start_latency_aborts(self):
        p = self.peer
        j = self.names[0]
        start = p.q()
        g = goal(self.names, start, moved(start, j, 0.1), 1.0)
        g.goal_time_tolerance = rospy.Duration(0.05)
        state, result = self.run_goal(g)
        self.assertEqual(state, GoalStatus.ABORTED, "%s: %s" % (self.state_name(), result.error_string))
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.GOAL_TOLERANCE_VIOLATED, result.error_string)
        self.assertIn("goal_time_tolerance 0.05 s", result.error_string)
        self.assertTrue(p.wait_for(p.stopped, 3.0))
        time.sleep(0.2)
        # docs/moveit.md's margin: the start latency plus 0.5 s.
        start = p.q()
        g = goal(self.names, start, moved(start, j, -0.1), 1.0)
        g.goal_time_tolerance = rospy.Duration(1.5)
        g.goal_tolerance = [JointTolerance(name=n, position=0.02) for n in self.names]
        state, result = self.run_goal(g)
        self.assertEqual(state, GoalStatus.SUCCEEDED, "%s: %s" % (self.state_name(), result.error_string))


if __name__ == "__main__":
    rostest.rosrun(PKG, "trajectory_action_peer", TrajectoryActionTest, sys.argv)
