#!/usr/bin/env python3
"""rostest peer of test/guarded_scene.test: the trajectory node's latched ~guarded_scene against
the `scene:=` it was started with (a user scene, and none), then live obstacles, and a live box
in a camera's frame joined to base by /tf_static."""
import math
import threading
import time
import unittest

import rospy
import rostest
import yaml
from geometry_msgs.msg import Point, Quaternion, TransformStamped, Vector3
from rosgraph_msgs.msg import Log
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from peer_common import wait_for

PKG = "motomini_dik"


class Watch:
    """The last array on NS/smooth_trajectory_generation/guarded_scene, and `obstacles` of NS."""

    def __init__(self, ns):
        self.lock = threading.Lock()
        self.arrays = []
        rospy.Subscriber("/%s/smooth_trajectory_generation/guarded_scene" % ns, MarkerArray, self.on_array, queue_size=10)
        self.obstacles = rospy.Publisher("/%s/obstacles" % ns, MarkerArray, queue_size=10, latch=True)

    def on_array(self, msg):
        with self.lock:
            self.arrays.append(msg)

    def last(self):
        with self.lock:
            return self.arrays[-1] if self.arrays else None

    def ns(self, name):
        a = self.last()
        return [m for m in a.markers if m.ns == name] if a else []


def marker(kind, mid, centre, scale, action=Marker.ADD, frame="base"):
    m = Marker()
    m.header = Header(frame_id=frame, stamp=rospy.Time.now())
    m.ns = "test"
    m.id = mid
    m.type = kind
    m.action = action
    m.pose.position = Point(*centre)
    m.pose.orientation = Quaternion(0, 0, 0, 1)
    m.scale = Vector3(*scale)
    return m


class GuardedScene(unittest.TestCase):
    def check_first(self, watch, spheres, shapes):
        # The nodes build with cargo on first start: allow for it.
        first = wait_for(watch.last, 120, "a latched guarded_scene")
        self.assertEqual(first.markers[0].action, Marker.DELETEALL, "the array starts by clearing RViz")
        drawn = sorted((round(m.pose.position.x, 4), round(m.pose.position.y, 4), round(m.pose.position.z, 4), round(m.scale.x, 4))
                       for m in watch.ns("guarded_scene"))
        want = sorted((round(s["center"][0], 4), round(s["center"][1], 4), round(s["center"][2], 4), round(2 * s["radius"], 4))
                      for s in spheres)
        self.assertEqual(drawn, want)
        drawn = {m.text: m for m in watch.ns("guarded_shapes")}
        self.assertEqual(sorted(drawn), sorted("%s `%s`" % (s["kind"], s["id"]) for s in shapes))
        for s in shapes:
            m = drawn["%s `%s`" % (s["kind"], s["id"])]
            self.assertEqual(m.type, Marker.CUBE)
            if s["kind"] == "box":
                self.assertAlmostEqual(m.pose.position.x, s["center"][0], places=6)
                self.assertAlmostEqual(m.scale.x, 2 * s["half_extents"][0], places=6)
                self.assertAlmostEqual(m.scale.z, 2 * s["half_extents"][2], places=6)
                self.assertAlmostEqual(m.pose.orientation.z, math.sin(0.5 * s["rpy"][2]), places=6)
            else:
                # A plane: a thin plate whose top face is the plane.
                self.assertAlmostEqual(m.pose.position.z + 0.5 * m.scale.z, s["height"], places=6)
                self.assertLess(m.scale.z, 0.01)
        for m in first.markers[1:]:
            self.assertEqual(m.header.frame_id, "base")
        self.assertEqual(watch.ns("guarded_live"), [])

    def check_live(self, watch):
        watch.obstacles.publish(MarkerArray(markers=[
            marker(Marker.SPHERE, 1, (0.3, 0.0, 0.3), (0.04, 0.04, 0.04)),
            marker(Marker.CUBE, 2, (-0.2, -0.2, 0.3), (0.02, 0.03, 0.04)),
            marker(Marker.CYLINDER, 3, (0.1, 0.3, 0.3), (0.03, 0.03, 0.08)),
        ]))
        live = wait_for(lambda: len(watch.ns("guarded_live")) == 3 and watch.ns("guarded_live"), 20, "the live obstacles drawn")
        by_key = {m.text: m for m in live}
        self.assertEqual(sorted(by_key), ["test/1", "test/2", "test/3"])
        s, c, y = by_key["test/1"], by_key["test/2"], by_key["test/3"]
        self.assertAlmostEqual(s.pose.position.x, 0.3, places=6)
        self.assertAlmostEqual(s.scale.x, 0.04, places=6)
        # The cube and the cylinder as the guard checks them: exact, in their own sizes.
        self.assertEqual((c.type, y.type), (Marker.CUBE, Marker.CYLINDER))
        self.assertAlmostEqual(c.pose.position.y, -0.2, places=6)
        self.assertEqual([round(v, 6) for v in (c.scale.x, c.scale.y, c.scale.z)], [0.02, 0.03, 0.04])
        self.assertEqual([round(v, 6) for v in (y.scale.x, y.scale.y, y.scale.z)], [0.03, 0.03, 0.08])
        gone = marker(Marker.SPHERE, 0, (0, 0, 0), (1, 1, 1), action=Marker.DELETEALL)
        watch.obstacles.publish(MarkerArray(markers=[gone]))
        wait_for(lambda: watch.last() is not None and not watch.ns("guarded_live"), 20, "the live spheres gone")

    def check_camera_frame(self, watch):
        """A marker in `camera_link`, joined to `base` by /tf_static (0.3 m ahead, 0.5 m up, a
        quarter turn about z), is checked where it is in base; one in `odom`, which no transform
        reaches, holds the arm, naming why."""
        errors = []
        rospy.Subscriber("/rosout", Log, lambda l: errors.append(l.msg) if l.level >= Log.ERROR else None, queue_size=100)
        tf = TransformStamped()
        tf.header = Header(frame_id="base", stamp=rospy.Time.now())
        tf.child_frame_id = "camera_link"
        tf.transform.translation = Vector3(0.3, 0.0, 0.5)
        tf.transform.rotation = Quaternion(0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4))
        self.tf_static.publish(TFMessage(transforms=[tf]))
        box = marker(Marker.CUBE, 5, (0.1, 0.0, -0.3), (0.2, 0.1, 0.05), frame="camera_link")
        # The node may take the marker before the transform (it then holds): send until placed.
        def placed():
            watch.obstacles.publish(MarkerArray(markers=[box]))
            live = [m for m in watch.ns("guarded_live") if m.text == "test/5"]
            return live[0] if live else None
        c = wait_for(placed, 20, "the camera's box drawn in base")
        self.assertEqual(c.header.frame_id, "base")
        self.assertEqual([round(v, 6) for v in (c.pose.position.x, c.pose.position.y, c.pose.position.z)], [0.3, 0.1, 0.2])
        self.assertAlmostEqual(c.pose.orientation.z, math.sin(math.pi / 4), places=6)
        self.assertEqual([round(v, 6) for v in (c.scale.x, c.scale.y, c.scale.z)], [0.2, 0.1, 0.05])
        far = marker(Marker.SPHERE, 6, (0.1, 0.0, 0.2), (0.02, 0.02, 0.02), frame="odom")
        watch.obstacles.publish(MarkerArray(markers=[far]))
        why = wait_for(lambda: next((e for e in errors if "holding the arm" in e and "`odom`" in e), None), 20, "the hold naming odom")
        self.assertIn("no transform from `odom` to `base` is known", why)
        watch.obstacles.publish(MarkerArray(markers=[marker(Marker.SPHERE, 0, (0, 0, 0), (1, 1, 1), action=Marker.DELETEALL)]))
        wait_for(lambda: watch.last() is not None and not watch.ns("guarded_live"), 20, "the live obstacles gone")

    def test_guarded_scene_is_the_guards(self):
        user, none = Watch("user"), Watch("none")
        with open(rospy.get_param("~scene_file")) as f:
            scene = yaml.safe_load(f)
        self.assertEqual(len(scene["obstacles"]), 3)
        self.assertEqual(len(scene["shapes"]), 2)
        self.check_first(user, scene["obstacles"], scene["shapes"])
        self.check_first(none, [], [])
        self.check_live(user)
        self.check_live(none)
        self.tf_static = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
        self.check_camera_frame(none)
        # The user scene's spheres stay after the live ones go.
        self.assertEqual(len(user.ns("guarded_scene")), 3)
        self.assertEqual(none.ns("guarded_scene"), [])
        self.assertEqual(len(user.ns("guarded_shapes")), 2)
        self.assertEqual(none.ns("guarded_shapes"), [])


if __name__ == "__main__":
    rospy.init_node("guarded_scene_peer")
    rostest.rosrun(PKG, "guarded_scene_peer", GuardedScene)
