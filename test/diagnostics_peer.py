#!/usr/bin/env python3
"""rostest peer of test/diagnostics.test: /diagnostics of the driver and the trajectory node."""
import subprocess
import threading
import time
import unittest

import motoros_msgs  # noqa: F401 (industrial_msgs classes)
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from industrial_msgs.msg import RobotStatus

from peer_common import wait_for

PKG = "motomini_dik"
DRIVER = "/mock_motoman_driver"
TRACKER = "/smooth_trajectory_generation"
TRI = {-1: "unknown", 0: "false", 1: "true"}


class Diagnostics(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.statuses = []  # (receive time, DiagnosticStatus)
        self.robot = None
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_array, queue_size=100)
        rospy.Subscriber("/robot_status", RobotStatus, self.on_robot, queue_size=10)

    def on_array(self, msg):
        with self.lock:
            self.statuses.extend((time.time(), s) for s in msg.status)

    def on_robot(self, msg):
        with self.lock:
            self.robot = msg

    def named(self, name, since=0.0):
        with self.lock:
            return [s for t, s in self.statuses if s.name == name and t >= since]

    def values(self, s):
        return {kv.key: kv.value for kv in s.values}

    def test_diagnostics(self):
        # The nodes build with cargo on first start: allow for it.
        wait_for(lambda: self.named(DRIVER + ": controller"), 120, "the driver's controller status")
        wait_for(lambda: self.named(TRACKER + ": tracker"), 60, "the tracker status")
        # The command-line check a user makes.
        out = subprocess.run(["rostopic", "echo", "-n1", "/diagnostics"], capture_output=True, text=True, timeout=30)
        self.assertEqual(out.returncode, 0, out.stderr)
        self.assertIn("name: ", out.stdout)

        # Tracking: the controller in motion, its fields those of robot_status.
        def moving():
            c = self.named(DRIVER + ": controller")
            return c and self.values(c[-1]).get("in_motion") == "true" and c[-1]
        controller = wait_for(moving, 60, "the controller in motion on /diagnostics")
        v = self.values(controller)
        with self.lock:
            robot = self.robot
        self.assertIsNotNone(robot)
        for field in ("e_stopped", "drives_powered", "motion_possible", "in_error"):
            self.assertEqual(v[field], TRI[getattr(robot, field).val], field)
        self.assertEqual(v["error_code"], str(robot.error_code))
        self.assertEqual(controller.level, DiagnosticStatus.OK)
        self.assertEqual(controller.message, "in motion")

        links = self.named(DRIVER + ": links")[-1]
        lv = self.values(links)
        self.assertEqual(links.level, DiagnosticStatus.OK, links.message)
        self.assertEqual(lv["motion link"], "up")
        self.assertEqual(lv["state link"], "up")
        self.assertLess(float(lv["last state message age (s)"]), 1.0)

        tracker = wait_for(lambda: [s for s in self.named(TRACKER + ": tracker") if self.values(s)["tracking error (mm)"] != "none"],
                           30, "a tracking error on /diagnostics")[-1]
        tv = self.values(tracker)
        self.assertEqual(tv["mode"], "streaming")
        self.assertLess(float(tv["tracking error (mm)"]), 50.0)
        self.assertNotEqual(tracker.level, DiagnosticStatus.ERROR, tracker.message)

        # 1 Hz: over 5 s, 4 to 6 of each.
        t0 = time.time()
        time.sleep(5.0)
        for name in (DRIVER + ": links", DRIVER + ": controller", TRACKER + ": tracker"):
            n = len([s for s in self.named(name, t0)])
            self.assertTrue(4 <= n <= 6, "%s: %d in 5 s" % (name, n))


if __name__ == "__main__":
    rospy.init_node("diagnostics_peer")
    rostest.rosrun(PKG, "diagnostics_peer", Diagnostics)
