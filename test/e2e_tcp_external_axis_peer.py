#!/usr/bin/env python3
"""rostest peer of test/e2e_tcp_external_axis.test: the emulator has a second control group (an
external axis standing at ~external_axis_m), so the driver's state port carries a JOINT_FEEDBACK
of group 1 and a JOINT_FEEDBACK_EX every cycle besides the arm's JOINT_FEEDBACK.

Checks, over every message received from start to the end of the run:
- /joint_states: the names are exactly `controller_joint_names` (six), six positions, velocities
  empty or six, and no joint moves between consecutive messages faster than its URDF velocity
  limit allows (plus 0.05 s of stamp jitter): a track's feedback published as the arm would
  jump joint 1 from the arm's angle to the track's position and the others to 0;
- ~external_axis_topic: the track's feedback, one name, its position ~external_axis_m; or, with
  ~external_axis_topic empty (no topic_list): the driver names group 1 on /rosout, throttled
  (at most one JOINT_FEEDBACK line and one JOINT_FEEDBACK_EX line per 10 s, plus one each);
- the run completes: status DONE, and the trajectory node exits by itself (the launch ends with
  it: roslaunch's SIGINT is noted and the checks finish).
The counts are printed (rostest --text shows them).
"""
import os
import signal
import sys
import threading
import time
import unittest
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import motoros_msgs  # noqa: F401  (generates every msg/ package, motomini_dik included)
from peer_common import node_alive, wait_for

import rospy
import rostest
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import JointState

from motomini_dik.msg import TrackingStatus

NODE = "/smooth_trajectory_generation"
SIGNALS = []


class Recorder:
    def __init__(self, axis_topic):
        self.lock = threading.Lock()
        self.arm = []
        self.axis = []
        self.statuses = []
        self.logs = []
        self.t0 = time.time()
        rospy.Subscriber("/joint_states", JointState, self._keep("arm"), queue_size=10000)
        if axis_topic:
            rospy.Subscriber(axis_topic, JointState, self._keep("axis"), queue_size=10000)
        rospy.Subscriber("/rosout", Log, self._keep("logs"), queue_size=10000)
        rospy.Subscriber(NODE + "/status", TrackingStatus, self._keep("statuses"), queue_size=1000)

    def _keep(self, name):
        def cb(m):
            with self.lock:
                getattr(self, name).append(m)
        return cb

    def snapshot(self, name):
        with self.lock:
            return list(getattr(self, name))


def velocity_limits(names):
    root = ET.fromstring(rospy.get_param("/robot_description"))
    limits = {j.get("name"): float(j.find("limit").get("velocity")) for j in root.findall("joint") if j.find("limit") is not None}
    return [limits[n] for n in names]


class ExternalAxis(unittest.TestCase):
    def test_joint_states_hold_the_arm_only(self):
        names = rospy.get_param("/controller_joint_names")
        self.assertEqual(len(names), 6)
        axis_m = rospy.get_param("~external_axis_m")
        rec = Recorder(rospy.get_param("~external_axis_topic"))
        done = lambda: any(s.code == TrackingStatus.DONE for s in rec.snapshot("statuses"))
        # Until DONE, or until the launch ends early (the required trajectory node exited on a
        # fault: roslaunch's SIGINT): the joint_states checks come first either way.
        wait_for(lambda: done() or SIGNALS, 120, "status DONE (or the launch's end)")
        arm, axis = rec.snapshot("arm"), rec.snapshot("axis")
        sys.stderr.write("\nexternal axis: %d joint_states messages, %d on the external axis' topic\n" % (len(arm), len(axis)))
        self.assertGreater(len(arm), 100, "joint_states messages over the run")
        vmax = velocity_limits(names)
        bad, jumps = [], []
        for k, m in enumerate(arm):
            if list(m.name) != names or len(m.position) != 6 or len(m.velocity) not in (0, 6):
                bad.append((k, list(m.name), len(m.position), len(m.velocity)))
                continue
            if k and not bad:
                prev = arm[k - 1]
                dt = abs((m.header.stamp - prev.header.stamp).to_sec()) + 0.05
                for j in range(6):
                    if abs(m.position[j] - prev.position[j]) > vmax[j] * dt:
                        jumps.append((k, names[j], prev.position[j], m.position[j]))
        self.assertFalse(bool(bad), "joint_states messages with other names or lengths (index, names, positions, velocities): %s of %d" % (bad[:5], len(bad)))
        self.assertFalse(bool(jumps), "joint_states jumps faster than the URDF limits (index, joint, from, to): %s of %d" % (jumps[:5], len(jumps)))
        if rospy.get_param("~external_axis_topic"):
            self.assertGreater(len(axis), 100, "external axis messages over the run")
            off = [m for m in axis if list(m.name) != ["track_joint"] or len(m.position) != 1 or abs(m.position[0] - axis_m) > 1e-6]
            self.assertFalse(bool(off), "external axis messages: %s" % off[:3])
        else:
            named = [m.msg for m in rec.snapshot("logs") if m.name == "/motoros_driver" and "groupNo = 1 is not a configured control group" in m.msg]
            sys.stderr.write("driver lines naming group 1: %d, first: %s\n" % (len(named), named[:1]))
            self.assertTrue(any(l.startswith("state: JOINT_FEEDBACK groupNo = 1") for l in named), named[:3])
            self.assertTrue(any(l.startswith("state: JOINT_FEEDBACK_EX groupNo = 1") for l in named), named[:3])
            bound = 2 * (2 + int((time.time() - rec.t0) / 10.0))
            self.assertLessEqual(len(named), bound, "throttled: %d lines in %.0f s" % (len(named), time.time() - rec.t0))
        self.assertTrue(done(), "status DONE: the run ended early, last statuses %s" % [s.code for s in rec.snapshot("statuses")[-3:]])
        wait_for(lambda: not node_alive(NODE), 10, "the trajectory node to exit by itself")


if __name__ == "__main__":
    rospy.init_node("e2e_external_axis", anonymous=True, disable_signals=True)
    # The trajectory node is required in motomini_real.launch: its exit ends the launch and
    # roslaunch sends this peer SIGINT (SIGTERM 15 s later): noted, the checks finish.
    signal.signal(signal.SIGINT, lambda n, f: SIGNALS.append(time.time()))
    rostest.rosrun("motomini_dik", "e2e_tcp_external_axis", ExternalAxis)
