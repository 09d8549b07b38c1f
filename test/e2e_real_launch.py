#!/usr/bin/env python3
"""launch/motomini_real.launch parses and starts the right nodes (rostest, nothing runs).

Uses `roslaunch --nodes` and `--dump-params`. Where motoman_driver is not installed, a
stand-in (test/data/motoman_driver_standin, named STAND-IN in its files) with upstream's
node names is put on ROS_PACKAGE_PATH for the check; where it is installed, the real one is used.
"""
import os
import subprocess
import sys
import unittest

import rospkg
import rospy
import rostest
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))


def env_with_driver():
    env = dict(os.environ)
    try:
        rospkg.RosPack().get_path("motoman_driver")
        return env, "installed motoman_driver"
    except rospkg.ResourceNotFound:
        env["ROS_PACKAGE_PATH"] = os.path.join(HERE, "data", "motoman_driver_standin") + ":" + env.get("ROS_PACKAGE_PATH", "")
        return env, "stand-in motoman_driver"


class RealLaunch(unittest.TestCase):
    def roslaunch(self, *args):
        env, which = env_with_driver()
        out = subprocess.run(["roslaunch", *args, "motomini_dik", "motomini_real.launch", "robot_ip:=192.168.255.1"], env=env, capture_output=True, text=True, timeout=60)
        self.assertEqual(out.returncode, 0, "roslaunch %s failed (%s): %s" % (args, which, out.stderr))
        return out.stdout, which

    def test_nodes(self):
        out, which = self.roslaunch("--nodes")
        nodes = set(out.split())
        sys.stderr.write("\nmotomini_real.launch nodes (%s): %s\n" % (which, sorted(nodes)))
        for n in ("/path_planning_input", "/smooth_trajectory_generation", "/robot_state_publisher", "/motion_streaming_interface", "/joint_state"):
            self.assertIn(n, nodes)
        self.assertNotIn("/mock_motoman_driver", nodes, "the mock is not part of the real launch")

    def test_params(self):
        out, _ = self.roslaunch("--dump-params")
        params = yaml.safe_load(out)
        self.assertEqual(params["/robot_ip_address"], "192.168.255.1")
        self.assertEqual(params["/controller_joint_names"], ["joint_1_s", "joint_2_l", "joint_3_u", "joint_4_r", "joint_5_b", "joint_6_t"])
        self.assertEqual(params["/smooth_trajectory_generation/mode"], "streaming")
        self.assertTrue(params["/path_planning_input/path_file"].endswith("config/paper_path_modified.txt"))
        self.assertIn("<robot", params["/robot_description"])


if __name__ == "__main__":
    rospy.init_node("e2e_real_launch", anonymous=True)
    rostest.rosrun("motomini_dik", "e2e_real_launch", RealLaunch)
