#!/usr/bin/env python3
"""rostest peer of test/rosnode_info.test: `rosnode info` on every Rust node of the pipeline."""
import re
import subprocess
import unittest

import rospy
import rostest

from peer_common import node_alive, wait_for

PKG = "motomini_dik"
DRIVER = "/mock_motoman_driver"
TRACKER = "/smooth_trajectory_generation"
INPUT = "/path_planning_input"
VIZ = "/scene_visualizer"


def info(node):
    out = subprocess.run(["rosnode", "info", node], capture_output=True, text=True, timeout=30)
    return out.returncode, out.stdout + out.stderr


def connections(text):
    """(topic, peer, direction) of each connection `rosnode info` lists."""
    found = []
    for block in text.split("Connections:", 1)[1].split(" * topic: ")[1:]:
        topic = block.split("\n", 1)[0].strip()
        to = re.search(r"\* to: (\S+)", block).group(1)
        direction = re.search(r"\* direction: (\w+)", block).group(1)
        found.append((topic, to, direction))
    return found


class RosnodeInfo(unittest.TestCase):
    def test_rosnode_info(self):
        for node in (DRIVER, TRACKER, INPUT, VIZ):
            wait_for(lambda: node_alive(node), 120, node)
        # The tracker connected to the driver: joint_states flows both ways' ends.
        def tracker_connected():
            code, text = info(TRACKER)
            return "Connections:" in text and any(t == "/joint_states" for t, _, _ in connections(text)) and text
        wait_for(tracker_connected, 60, "the tracker's connections")
        for node in (DRIVER, TRACKER, INPUT, VIZ):
            code, text = info(node)
            print("---- rosnode info %s\n%s" % (node, text))
            self.assertEqual(code, 0, text)
            self.assertNotIn("ERROR", text)
            self.assertRegex(text, r"Pid: \d+")
            self.assertIn("Connections:", text)
        _, driver = info(DRIVER)
        conns = connections(driver)
        self.assertIn(("/joint_states", TRACKER, "outbound"), [(t, p.split(" ")[0], d) for t, p, d in conns])
        self.assertIn(("/joint_command", TRACKER, "inbound"), [(t, p.split(" ")[0], d) for t, p, d in conns])
        _, tracker = info(TRACKER)
        conns = connections(tracker)
        self.assertIn(("/reference", INPUT, "inbound"), [(t, p.split(" ")[0], d) for t, p, d in conns])


if __name__ == "__main__":
    rospy.init_node("rosnode_info_peer")
    rostest.rosrun(PKG, "rosnode_info_peer", RosnodeInfo)
