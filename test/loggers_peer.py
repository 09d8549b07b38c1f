#!/usr/bin/env python3
"""rostest peer of test/loggers.test: rosconsole on the driver node."""
import subprocess
import threading
import time
import unittest

import rospy
import rostest
from rosgraph_msgs.msg import Log
from trajectory_msgs.msg import JointTrajectory

from peer_common import node_alive, wait_for

PKG = "motomini_dik"
DRIVER = "/mock_motoman_driver"


def run(*args):
    out = subprocess.run(list(args), capture_output=True, text=True, timeout=30)
    return out.returncode, out.stdout + out.stderr


class Loggers(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.logs = []
        self.commands = []
        rospy.Subscriber("/rosout", Log, self.on_log, queue_size=1000)
        rospy.Subscriber("/joint_command", JointTrajectory, self.on_command, queue_size=1000)

    def on_command(self, m):
        with self.lock:
            if m.points:
                self.commands.append(time.time())

    def on_log(self, m):
        with self.lock:
            self.logs.append((time.time(), m.name, m.level))

    def driver_levels(self, since):
        with self.lock:
            return [lv for t, n, lv in self.logs if n == DRIVER and t >= since]

    def test_levels(self):
        wait_for(lambda: node_alive(DRIVER), 120, DRIVER)
        code, text = run("rosconsole", "list", DRIVER)
        self.assertEqual(code, 0, text)
        self.assertIn("ros", text.split())
        code, text = run("rosconsole", "get", DRIVER, "ros")
        self.assertEqual((code, text.strip()), (0, "debug"), text)
        # Streaming: the driver's per-point DEBUG lines reach /rosout.
        wait_for(lambda: Log.DEBUG in self.driver_levels(0), 90, "the driver's DEBUG lines on /rosout")
        code, text = run("rosconsole", "set", DRIVER, "ros", "info")
        self.assertEqual(code, 0, text)
        self.assertEqual(run("rosconsole", "get", DRIVER, "ros")[1].strip(), "info")
        t_set = time.time()
        time.sleep(3.0)
        self.assertNotIn(Log.DEBUG, self.driver_levels(t_set + 0.5), "DEBUG lines after the level was set to info")
        with self.lock:
            streamed = len([t for t in self.commands if t >= t_set + 0.5])
        print("points streamed while the driver was at info: %d" % streamed)
        self.assertGreater(streamed, 20, "the window must be mid-stream (points the driver would log at DEBUG)")
        # An unknown level: refused, naming it; the level stays.
        code, text = run("rosservice", "call", DRIVER + "/set_logger_level", "ros", "loud")
        self.assertNotEqual(code, 0, text)
        self.assertIn("unknown logger level `loud`", text)
        self.assertEqual(run("rosconsole", "get", DRIVER, "ros")[1].strip(), "info")
        run("rosconsole", "set", DRIVER, "ros", "debug")


if __name__ == "__main__":
    rospy.init_node("loggers_peer")
    rostest.rosrun(PKG, "loggers_peer", Loggers)
