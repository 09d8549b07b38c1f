#!/usr/bin/env python3
"""End-to-end peer of the guard's depth camera input, `obstacle_cloud` (rostest, on the mock).

The peer publishes a static transform base -> camera_link (/tf_static, latched) and, at 30 Hz,
a sensor_msgs/PointCloud2 of about 100,000 points in camera_link: an organized 320 x 313 image
(FLOAT32 x, y, z and a padding field; is_dense false, 2 % of the pixels no-return NaN) of a
floor 0.31 m below `base` and the surface of a box beside the whole-arm paper path.

`~scenario`:
  beside    the node tracks the whole path to the goal: ~status DONE and the node exits by
            itself, no HALT_FOR_COLLISION; joint_command keeps its 25 ms period (header
            stamps, the largest gap < 100 ms); the node says how many points had no return;
            the arm (independent model, its measured joints) keeps >= 20 mm from the box.
  on_path   after 2 s of motion the cloud also shows a 3 cm box ON the path, where the plan
            puts the tool 3 s later: the arm halts before it (HALT_FOR_COLLISION on ~status
            naming a `cloud` live sphere), at rest; no link ever comes within the scene's
            margin of the box's points. The box taken away, the arm resumes; then the camera
            goes silent for 1 s: HALT_FOR_COLLISION naming the cloud's age (a stale camera
            holds the arm); the camera back, the arm reaches the goal (DONE).
Parameters: ~scenario, ~scene_file, ~path_file.
"""
import math
import os
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import motoros_msgs  # noqa: F401  (generates every msg/ package, motomini_dik included)
from peer_common import node_alive, wait_for
from arm_clearance import Arm
from e2e_guard_peer import MODEL_TOLERANCE_M, NODE, Recorder, read_path, read_scene

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import JointTrajectory

from motomini_dik.msg import TrackingStatus

WIDTH, HEIGHT = 320, 313
CAMERA_XYZ = (0.55, -0.05, 0.45)
# A camera looking down at the arm from the front: turned 180 degrees about z, then tilted.
CAMERA_RPY = (0.0, 0.9, math.pi)
FLOOR_Z = -0.31
SIDE_BOX = ((0.33, -0.05, -0.10), (0.39, 0.05, -0.005))
PATH_BOX_SIDE = 0.03


def quaternion(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def rotation(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def box_surface(lo, hi, n):
    """n points spread over the faces of the box lo..hi (base frame)."""
    lo, hi = np.array(lo), np.array(hi)
    rng = np.random.default_rng(7)
    p = lo + (hi - lo) * rng.random((n, 3))
    axis = rng.integers(0, 3, n)
    side = rng.integers(0, 2, n)
    p[np.arange(n), axis] = np.where(side == 1, hi[axis], lo[axis])
    return p


def scene_points(extra=None):
    """The image's points in base: the floor, the side box, `extra` (n x 3) if given, NaN."""
    n = WIDTH * HEIGHT
    n_box = 20000
    n_extra = 0 if extra is None else len(extra)
    n_floor = n - n_box - n_extra
    rng = np.random.default_rng(3)
    floor = np.column_stack([rng.uniform(-0.15, 0.45, n_floor), rng.uniform(-0.35, 0.35, n_floor),
                             np.full(n_floor, FLOOR_Z)])
    parts = [floor, box_surface(*SIDE_BOX, n_box)] + ([] if extra is None else [extra])
    p = np.concatenate(parts)
    # The rows of an organized image: sorted along y then x, like a camera's pixels.
    p = p[np.lexsort((p[:, 0], np.round(p[:, 1], 2)))]
    p[::50] = np.nan
    return p


def cloud_message(points_base):
    q = quaternion(*CAMERA_RPY)
    r, t = rotation(q), np.array(CAMERA_XYZ)
    in_camera = (points_base - t) @ r  # r^T (p - t), row-wise
    data = np.zeros((len(points_base), 4), dtype="<f4")
    data[:, :3] = in_camera
    m = PointCloud2()
    m.header = Header(frame_id="camera_link")
    m.height, m.width = HEIGHT, WIDTH
    m.fields = [PointField(name=n, offset=4 * k, datatype=PointField.FLOAT32, count=1)
                for k, n in enumerate(["x", "y", "z", "padding"])]
    m.is_bigendian = False
    m.point_step = 16
    m.row_step = 16 * WIDTH
    m.is_dense = False
    m.data = data.tobytes()
    return m


class Camera:
    """Publishes the current cloud at 30 Hz while `on`."""

    def __init__(self):
        self.pub = rospy.Publisher("/obstacle_cloud", PointCloud2, queue_size=1)
        self.msg = cloud_message(scene_points())
        self.on = True
        self.lock = threading.Lock()
        threading.Thread(target=self.run, daemon=True).start()

    def show(self, msg):
        with self.lock:
            self.msg = msg

    def run(self):
        rate = rospy.Rate(30)
        while not rospy.is_shutdown():
            with self.lock:
                msg = self.msg
            if self.on:
                msg.header.stamp = rospy.Time.now()
                try:
                    self.pub.publish(msg)
                except rospy.ROSException:
                    return  # the test has ended: its topics are closed
            try:
                rate.sleep()
            except rospy.ROSInterruptException:
                return


def publish_camera_tf():
    pub = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
    q = quaternion(*CAMERA_RPY)
    t = TransformStamped(header=Header(frame_id="base", stamp=rospy.Time.now()), child_frame_id="camera_link",
                         transform=Transform(translation=Vector3(*CAMERA_XYZ), rotation=Quaternion(*q)))
    pub.publish(TFMessage(transforms=[t]))
    return pub


def min_clearance_to_points(arm, joints, points):
    """(smallest capsule-surface distance to any of `points` (m), link, time) over `joints`."""
    pts = np.asarray(points)
    best = (float("inf"), "", None)
    for t, q, _ in joints:
        for k, (a, b) in enumerate(arm.capsules(q)):
            a, b = np.array(a), np.array(b)
            ab = b - a
            len2 = float(ab @ ab)
            s = np.zeros(len(pts)) if len2 == 0 else np.clip((pts - a) @ ab / len2, 0.0, 1.0)
            d = np.linalg.norm(a + s[:, None] * ab - pts, axis=1).min() - arm.radii_m[k]
            if d < best[0]:
                best = (d, ["base_column", "shoulder", "upper_arm", "forearm", "wrist_tool"][k], t)
    return best


class GuardCloud(unittest.TestCase):
    def setUp(self):
        self.rec = Recorder()
        self.arm = Arm()
        self.spheres, self.margin = read_scene(rospy.get_param("~scene_file"))
        self.path = read_path(rospy.get_param("~path_file"))
        self.tf = publish_camera_tf()
        self.stamps = []
        rospy.Subscriber("/joint_command", JointTrajectory, self._command, queue_size=1000)
        self.camera = Camera()

    def _command(self, m):
        if m.points:
            self.stamps.append(m.header.stamp.to_sec())

    def moving(self, since):
        return [j for j in self.rec.get("joints") if j[0] >= since and max(abs(v) for v in j[2]) > 1e-3]

    def statuses(self, since=0.0):
        return [s for s in self.rec.get("statuses") if s[0] >= since]

    def codes(self, since=0.0):
        return [s[1] for s in self.statuses(since)]

    def node_logs(self, since=0.0):
        return [l[3] for l in self.rec.get("logs") if l[0] >= since and l[2] == NODE]

    def command_gaps(self):
        s = sorted(self.stamps)
        gaps = [b - a for a, b in zip(s, s[1:])]
        return len(s), max(gaps), sorted(gaps)[len(gaps) // 2]

    def finish(self, since):
        wait_for(lambda: TrackingStatus.DONE in self.codes(since), 90, "the goal (DONE)")
        wait_for(lambda: not node_alive(NODE), 30, "the trajectory node to exit")

    def test_cloud(self):
        wait_for(lambda: self.rec.get("joints"), 60, "joint_states")
        getattr(self, "check_" + rospy.get_param("~scenario"))()

    def check_beside(self):
        t0 = time.time()
        wait_for(lambda: self.moving(t0), 90, "the arm to move")
        self.finish(t0)
        n, gap, median = self.command_gaps()
        print("joint_command: %d points, largest gap %.1f ms, median %.1f ms" % (n, gap * 1e3, median * 1e3))
        self.assertGreater(n, 200)
        self.assertLess(gap, 0.100)
        self.assertNotIn(TrackingStatus.HALT_FOR_COLLISION, self.codes(), [s[2] for s in self.statuses() if s[1] == TrackingStatus.HALT_FOR_COLLISION][:1])
        no_return = [l for l in self.node_logs() if "points had no return" in l]
        print("node: %s" % (no_return[0] if no_return else "(no no-return line)"))
        self.assertTrue(no_return, "the node says how many points had no return")
        self.assertIn("of %d points had no return" % (WIDTH * HEIGHT), no_return[0])
        timing = [l for l in self.node_logs() if "clouds in" in l and "reduced in median" in l]
        print("node: %s" % (timing[-1] if timing else "(no timing line yet)"))
        joints = self.rec.get("joints")
        box = box_surface(*SIDE_BOX, 4000)
        c = min_clearance_to_points(self.arm, joints, box)
        floor = min_clearance_to_points(self.arm, joints, np.array([[x, y, FLOOR_Z] for x in np.linspace(-0.15, 0.45, 25) for y in np.linspace(-0.35, 0.35, 25)]))
        scene = min(self.arm.clearance(q, self.spheres)[0] for _, q, _ in joints)
        print("min clearance (independent model, %d joint states): box %.1f mm (link %s), floor %.1f mm, scene %.3f mm"
              % (len(joints), c[0] * 1e3, c[1], floor[0] * 1e3, scene * 1e3))
        self.assertGreaterEqual(c[0], 0.020)
        self.assertGreaterEqual(scene, self.margin - MODEL_TOLERANCE_M)

    def path_point_ahead(self, t_move, ahead_s):
        elapsed = time.time() - t_move + ahead_s
        acc = 0.0
        for p, dt in self.path:
            if acc >= elapsed:
                return p
            acc += dt
        return self.path[-1][0]

    def check_on_path(self):
        t0 = time.time()
        moving = wait_for(lambda: self.moving(t0), 90, "the arm to move")
        t_move = moving[0][0]
        wait_for(lambda: time.time() > t_move + 2.0, 10, "2 s of motion")
        centre = np.array(self.path_point_ahead(t_move, 3.0))
        h = 0.5 * PATH_BOX_SIDE
        box = box_surface(centre - h, centre + h, 8000)
        t_box = time.time()
        self.camera.show(cloud_message(scene_points(box)))
        print("box of %.0f mm on the path at %s, %.2f s into the motion"
              % (PATH_BOX_SIDE * 1e3, ["%.3f" % v for v in centre], t_box - t_move))
        wait_for(lambda: TrackingStatus.HALT_FOR_COLLISION in self.codes(t_box), 30, "HALT_FOR_COLLISION at the box")
        halt = [s for s in self.statuses(t_box) if s[1] == TrackingStatus.HALT_FOR_COLLISION][0]
        print("halted: %s" % halt[2])
        self.assertIn('live sphere (ns "cloud"', halt[2])
        time.sleep(1.5)
        held = [j for j in self.rec.get("joints") if j[0] > halt[0] + 1.0]
        self.assertLess(max(max(abs(v) for v in j[2]) for j in held), 1e-3, "the arm is at rest while halted")
        at_box = min_clearance_to_points(self.arm, [j for j in self.rec.get("joints") if j[0] >= t_box], box)
        print("min clearance to the box's points (independent model): %.2f mm, link %s (margin %.1f mm)"
              % (at_box[0] * 1e3, at_box[1], self.margin * 1e3))
        self.assertGreaterEqual(at_box[0], self.margin - MODEL_TOLERANCE_M)
        # The box taken away: the arm resumes.
        t_clear = time.time()
        self.camera.show(cloud_message(scene_points()))
        wait_for(lambda: self.moving(t_clear + 0.3), 10, "the arm to resume")
        # The camera silent for 1 s: held, naming the cloud's age; back: the goal.
        t_silent = time.time()
        self.camera.on = False
        stale = wait_for(lambda: [s for s in self.statuses(t_silent) if s[1] == TrackingStatus.HALT_FOR_COLLISION and "no cloud for" in s[2]], 5, "the stale camera's hold")
        print("held: %s" % stale[0][2])
        self.assertIn("obstacle_cloud", stale[0][2])
        self.assertLess(stale[0][0] - t_silent, 1.0)
        time.sleep(1.0 - (time.time() - t_silent))
        self.camera.on = True
        self.finish(t_silent)
        n, gap, median = self.command_gaps()
        print("joint_command: %d points, largest gap %.1f ms, median %.1f ms" % (n, gap * 1e3, median * 1e3))
        self.assertLess(gap, 0.100)
        joints = self.rec.get("joints")
        later = min_clearance_to_points(self.arm, [j for j in joints if t_box <= j[0] <= t_clear], box)
        scene = min(self.arm.clearance(q, self.spheres)[0] for _, q, _ in joints)
        print("min clearance while the box was seen: %.2f mm (link %s); scene %.3f mm" % (later[0] * 1e3, later[1], scene * 1e3))
        self.assertGreaterEqual(later[0], self.margin - MODEL_TOLERANCE_M)
        self.assertGreaterEqual(scene, self.margin - MODEL_TOLERANCE_M)


if __name__ == "__main__":
    rospy.init_node("e2e_guard_cloud_peer")
    rostest.rosrun("motomini_dik", "e2e_guard_cloud_peer", GuardCloud, sys.argv)
