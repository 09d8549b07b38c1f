#!/usr/bin/env python3
"""rostest peer of issue 12, "refuse before moving" (test/e2e_refuse_*.test).

`~scenario`:
  reach       (motomini_mock.launch, test/data/refuse_reach_path.txt: line 61 out of reach,
              exit_when_done) the trajectory node exits with a non-zero status, its error
              names the data file's line 61, the sample's time and a joint; no joint_command
              was ever sent (not even a start point), robot_enable was never called (the mock
              starts with the servos off: robot_status.drives_powered stays false, the driver's
              ~command_result has no robot_enable line), the arm did not move;
  degenerate  (motomini_mock.launch, a one-point or 0.1 mm data file, exit_when_done) the node
              ends by itself within seconds with status 0, says "already at the goal", sends
              nothing and never calls robot_enable;
  clearance   (motomini_mock.launch with scene:=config/paper_scene.yaml and the paper's own path,
              whose forearm passes too close to the spheres) the node refuses before
              robot_enable, naming the data file's line, the link and the sphere; nothing is
              sent, nothing moves;
  params      (several trajectory nodes alone, no driver, no reference; each with one bad
              parameter, `~nodes`: "name=needle,...") every node exits with status 1 at once
              (well before ~startup_timeout_s), its error naming the parameter (`needle`).
Helpers come from test/e2e_tracking_peer.py (read-only).
"""
import os
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import motoros_msgs  # noqa: F401,E402  (generates every msg/ package)

import rospy  # noqa: E402
import rostest  # noqa: E402
from rosgraph_msgs.msg import Log  # noqa: E402

import e2e_tracking_peer as tp  # noqa: E402

NODE = tp.NODE


def run_folder():
    return os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")), "log", rospy.get_param("/run_id"))


def logged_lines(node, needle):
    """Lines containing `needle` that `node` wrote this run: its stdout/stderr log files and the
    rosout log (a node that fails at once may log before this peer is subscribed)."""
    folder = run_folder()
    name = node.strip("/")
    found = []
    for f in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
        if (f.startswith(name + "-") and f.endswith(".log")) or f == "rosout.log":
            with open(os.path.join(folder, f), errors="replace") as fh:
                for line in fh:
                    if needle in line and (f != "rosout.log" or ("[%s]" % node) in line or node in line):
                        found.append(line.strip())
    return found


def rosout_lines(rec, node, needle):
    if rec is None:
        return []
    return ["%s %s" % (l.name, l.msg) for _, l in rec.snapshot("logs") if l.name == node and needle in l.msg]


def exit_status(node, timeout):
    return tp.E2E.node_exit_status(None, node, timeout)


class Refuse(unittest.TestCase):
    def setUp(self):
        self.scenario = rospy.get_param("~scenario")
        self.rec = tp.Recorder() if self.scenario != "params" else None

    def nothing_moved(self, since):
        commands = self.rec.snapshot("commands")
        self.assertFalse(commands, "joint_command messages were sent: %d" % len(commands))
        results = [r for _, r in self.rec.snapshot("results")]
        self.assertFalse([r for r in results if "robot_enable" in r], "robot_enable was called: %s" % results)
        status = self.rec.snapshot("robot_status")
        self.assertGreater(len(status), 10, "robot_status received")
        self.assertFalse([s for _, s in status if s.drives_powered.val == 1], "the servos were turned on")
        joints = self.rec.snapshot("joints")
        self.assertGreater(len(joints), 10)
        self.assertLess(max(abs(a - b) for a, b in zip(joints[0][1], joints[-1][1])), 1e-6, "the arm did not move")

    def refusal(self, what):
        """The node's exit and its "refused before moving" line: (start time, line); a known
        exit status must be non-zero."""
        t0 = time.time()
        tp.wait_for(lambda: not tp.node_alive(NODE) and time.time() - t0 > 2.0, 90, "the trajectory node to exit")
        status = exit_status(NODE, 15)
        lines = tp.wait_for(lambda: rosout_lines(self.rec, NODE, "refused before moving") or logged_lines(NODE, "refused before moving"), 10, "the refusal in the node's log")
        sys.stderr.write("\nE2E refuse %s: exit status %s: %s\n" % (what, status, lines[0]))
        if status is not None:
            self.assertNotEqual(status, 0, "exit status")
        return t0, lines[0]

    def run_reach(self):
        t0, line = self.refusal("reach")
        self.assertIn("refuse_reach_path.txt:61:", line, "the error names the file and line")
        self.assertIn("line 61", line)
        self.assertRegex(line, r"t = \d+\.\d{3} s", "the error names the sample's time")
        self.assertRegex(line, r"joints? `joint_\d_\w`", "the error names the joint")
        time.sleep(1.0)
        self.nothing_moved(t0)

    def run_clearance(self):
        t0, line = self.refusal("clearance")
        self.assertRegex(line, r"paper_path_modified\.txt: line \d+", "the error names the file and line")
        self.assertRegex(line, r"link `(base_column|shoulder|upper_arm|forearm|wrist_tool)`", "the error names the link")
        self.assertRegex(line, r"obstacles\[\d\]", "the error names the sphere")
        time.sleep(1.0)
        self.nothing_moved(t0)

    def run_degenerate(self):
        t0 = time.time()
        tp.wait_for(lambda: not tp.node_alive(NODE) and time.time() - t0 > 2.0, 60, "the trajectory node to end by itself")
        took = time.time() - t0
        status = exit_status(NODE, 15)
        lines = tp.wait_for(lambda: rosout_lines(self.rec, NODE, "already at the goal") or logged_lines(NODE, "already at the goal"), 10, "`already at the goal` in the node's log")
        sys.stderr.write("\nE2E refuse degenerate: ended after %.1f s (peer's clock), exit status %s: %s\n" % (took, status, lines[0]))
        if status is not None:
            self.assertEqual(status, 0, "exit status")
        time.sleep(1.0)
        self.nothing_moved(t0)

    def run_params(self):
        t0 = time.time()
        cases = [c.split("=", 1) for c in rospy.get_param("~nodes").split(";")]
        for name, needle in cases:
            node = "/" + name
            status = exit_status(node, 30)
            took = time.time() - t0
            lines = tp.wait_for(lambda: logged_lines(node, needle), 10, "an error naming %s from %s" % (needle, node))
            sys.stderr.write("\nE2E refuse params: %s exited with status %s (%.1f s into the test): %s\n" % (node, status, took, lines[0]))
            self.assertEqual(status, 2, "%s: exit status (2: refused before any motion)" % node)
        # Well before ~startup_timeout_s (60 s): nobody waited for the reference or the robot.
        self.assertLess(time.time() - t0, 30.0)

    def test_scenario(self):
        getattr(self, "run_" + self.scenario)()


if __name__ == "__main__":
    rospy.init_node("e2e_refuse", anonymous=True)
    rostest.rosrun("motomini_dik", "e2e_refuse_" + rospy.get_param("~scenario"), Refuse)
