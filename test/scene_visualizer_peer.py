#!/usr/bin/env python3
"""rostest peer of scene_visualizer: checks the latched marker array it publishes."""
import os
import threading
import time
import unittest

import rospy
import rostest
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

PKG = "motomini_dik"
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NAMES = ["joint_1_s", "joint_2_l", "joint_3_u", "joint_4_r", "joint_5_b", "joint_6_t"]


def data_file_points(path):
    with open(path) as f:
        return sum(1 for line in f if line.split("#")[0].strip())


class SceneVisualizer(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.arrays = []
        self.sub = rospy.Subscriber("visualization_marker_array", MarkerArray, self.on_array, queue_size=10)

    def on_array(self, msg):
        with self.lock:
            self.arrays.append(msg)

    def wait_for(self, pred, timeout):
        end = time.time() + timeout
        while not rospy.is_shutdown():
            with self.lock:
                for a in reversed(self.arrays):
                    if pred(a):
                        return a
            if time.time() >= end:
                return None
            time.sleep(0.05)
        return None

    def test_scene_then_actual_path(self):
        # The node builds with cargo on first start: allow for it.
        first = self.wait_for(lambda a: True, 90.0)
        self.assertIsNotNone(first, "no latched marker array on visualization_marker_array")
        by_ns = {}
        for m in first.markers:
            by_ns.setdefault(m.ns, []).append(m)
            self.assertEqual(m.header.frame_id, "base")
        # The obstacles are the trajectory node's (guarded_scene): none drawn here.
        self.assertNotIn("obstacles", by_ns)
        ends = sorted(by_ns["start_goal"], key=lambda m: m.id)
        self.assertEqual([m.type for m in ends], [Marker.SPHERE, Marker.SPHERE])
        self.assertAlmostEqual(ends[0].pose.position.x, 0.207, places=6)
        planned = by_ns["planned_path"][0]
        self.assertEqual(planned.type, Marker.LINE_STRIP)
        n = data_file_points(os.path.join(ROOT, "config", "paper_path_modified.txt"))
        self.assertEqual(len(planned.points), n)
        self.assertAlmostEqual(planned.points[0].x, 0.207, places=6)

        # Joint states at q = 0, then with joint 1 turned: the actual path starts at FK(0).
        pub = rospy.Publisher("joint_states", JointState, queue_size=10)
        deadline = time.time() + 30.0
        q1 = 0.0
        while time.time() < deadline and not rospy.is_shutdown():
            js = JointState(name=NAMES, position=[q1, 0, 0, 0, 0, 0], velocity=[0.0] * 6)
            js.header.stamp = rospy.Time.now()
            pub.publish(js)
            if q1 == 0.0 and pub.get_num_connections() == 0:
                time.sleep(0.1)
                continue
            q1 = min(q1 + 0.02, 0.5)
            time.sleep(0.025)
            got = self.wait_for(lambda a: any(m.ns == "actual_path" and len(m.points) >= 10 for m in a.markers), 0.0)
            if got:
                break
        self.assertIsNotNone(got, "the actual path never grew")
        actual = [m for m in got.markers if m.ns == "actual_path"][0]
        # tool0 at q = 0: (0.185, 0, 0.125) m in base (shared/motomini.md).
        p0 = actual.points[0]
        self.assertAlmostEqual(p0.x, 0.185, places=4)
        self.assertAlmostEqual(p0.y, 0.0, places=4)
        self.assertAlmostEqual(p0.z, 0.125, places=4)
        # Turning joint 1 moves the tool on a circle of radius 0.185 m around z.
        for p in actual.points:
            self.assertAlmostEqual((p.x ** 2 + p.y ** 2) ** 0.5, 0.185, places=4)
            self.assertAlmostEqual(p.z, 0.125, places=4)
        self.assertGreater(actual.points[-1].y, 0.01)


if __name__ == "__main__":
    rospy.init_node("scene_visualizer_peer")
    rostest.rosrun(PKG, "scene_visualizer_peer", SceneVisualizer)
