#!/usr/bin/env python3
"""End-to-end peer of the online clearance guard (rostest, on the mock driver).

`~scenario`:
  into_obstacle  the data file drives the tool straight into a sphere of the scene (the node
                 runs with ~on_path_collision: guard, so the preflight lets it start): the arm
                 slows (DECELERATE_FOR_COLLISION), halts (HALT_FOR_COLLISION) before the margin,
                 and after ~collision_halt_timeout_s the node stops the stream (STOPPED_COLLISION),
                 logs an ERROR naming the link and the obstacle, and exits; the arm never passes
                 the sphere.
  live_sphere    the whole-arm path of the paper scene is tracked with the guard on; mid-run the
                 peer first publishes an invalid sphere (NaN scale): the node refuses it with an
                 ERROR naming the marker and the field and keeps going; then a valid sphere on
                 the path ahead of the tool: the arm halts before it (HALT_FOR_COLLISION); the
                 peer deletes it (DELETEALL): the arm resumes and reaches the goal, the node
                 ends by itself.
  cube_and_sphere
                 the same path; mid-run ONE message with a CUBE beside the path, a refused marker
                 (NaN scale) and a valid sphere on the path ahead: the refused marker is named
                 (index and field) and skipped, the others apply: the arm halts at the margin
                 before the sphere (HALT_FOR_COLLISION naming it). Then the sphere deleted and a
                 marker in frame `world` (cannot be resolved): the guard holds the arm, saying
                 so on ~status; DELETEALL: the arm resumes and reaches the goal.
  polyline       a data file whose dt are all 1e-4 s (~planned_path_file: the same points as
                 planned): path_planning_input re-times it so every point is a sample (a WARN
                 with the exact delay); the tool follows the planned polyline within 1 mm all the
                 way to the goal, the whole arm clear of the scene.
  approach       the mock starts at the paper goal (~initial_positions), the whole-arm paper path
                 with the paper scene: the node plans the approach to the path's start (the
                 whole-arm planner), checks it with the path and runs both: the whole arm clear
                 of the scene all the way, the tool at the path's start on the way, the goal reached.
  many_markers   mid-run ONE message of 10,000 markers (10,000 modifications of 32 spheres far
                 from the arm): the node's joint_command keeps its period (header stamps: no gap
                 over 30 ms around the message), the 32 spheres apply, the goal is reached.
  live_trajectory
                 the same path in ~mode: trajectory (sent as one joint_path_command): the
                 live sphere dropped on the path ahead makes the node call stop_motion and exit
                 with an ERROR naming the sphere (STOPPED_COLLISION); the arm comes to rest
                 short of it.
  crossing_trajectory
                 the same path in ~mode: trajectory on the emulator; a 12 mm sphere falls at
                 0.1 m/s through the path where the plan puts the tool ~ahead_s (1.5) s after
                 it passes, as 40 Hz stamped markers: the node judges the rest of the
                 trajectory against where the sphere can be over its stop window at the
                 velocity it estimated (the stop names the speed), calls stop_motion and exits
                 (STOPPED_COLLISION); the arm at rest before the sphere reaches the path, the
                 measured arm clear of the sphere's true positions all the while.
In all, every joint state is checked by an independent model (test/arm_clearance.py: its own
URDF forward kinematics and capsules) against every sphere known at that time: the whole arm
never comes within ~margin_m (the scene's arm.min_clearance_m) less 0.1 mm.
Parameters: ~scenario, ~scene_file (the scene YAML given to the node), ~path_file.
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

import rosnode
import rospy
import rostest
import yaml
from geometry_msgs.msg import Point, Quaternion, Vector3
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from motomini_dik.msg import Reference, TrackingStatus

NODE = "/smooth_trajectory_generation"
# Numerical tolerance between the two models (m).
MODEL_TOLERANCE_M = 1e-4


class Recorder:
    def __init__(self):
        self.lock = threading.Lock()
        self.joints = []
        self.statuses = []
        self.logs = []
        self.guarded = []
        rospy.Subscriber(NODE + "/guarded_scene", MarkerArray, self._guarded, queue_size=100)
        rospy.Subscriber("/joint_states", JointState, self._joints, queue_size=1000)
        rospy.Subscriber(NODE + "/status", TrackingStatus, self._status, queue_size=1000)
        rospy.Subscriber("/rosout", Log, self._log, queue_size=1000)

    def _joints(self, m):
        with self.lock:
            self.joints.append((time.time(), list(m.position), list(m.velocity)))

    def _status(self, m):
        with self.lock:
            self.statuses.append((time.time(), m.code, m.message))

    def _guarded(self, m):
        with self.lock:
            self.guarded.append((time.time(), m))

    def _log(self, m):
        with self.lock:
            self.logs.append((time.time(), m.level, m.name, m.msg))

    def get(self, name):
        with self.lock:
            return list(getattr(self, name))


def read_scene(path):
    with open(path) as f:
        scene = yaml.safe_load(f)
    spheres = [(list(o["center"]), float(o["radius"])) for o in scene.get("obstacles", [])]
    arm = scene.get("arm", {}) or {}
    margin = float(arm.get("min_clearance_m", 0.005))
    return spheres, margin


def read_path(path):
    points = []
    with open(path) as f:
        for line in f:
            line = line.split("#")[0].split()
            if line:
                v = [float(x) for x in line]
                points.append((v[:3], v[-1]))
    return points


def sphere_marker(mid, centre, radius, frame="base", action=Marker.ADD):
    m = Marker()
    m.header = Header(frame_id=frame, stamp=rospy.Time.now())
    m.ns = "live"
    m.id = mid
    m.type = Marker.SPHERE
    m.action = action
    m.pose.position = Point(*centre)
    m.pose.orientation = Quaternion(0, 0, 0, 1)
    m.scale = Vector3(2 * radius, 2 * radius, 2 * radius)
    m.color = ColorRGBA(1.0, 0.3, 0.0, 0.8)
    return m


class Guard(unittest.TestCase):
    def setUp(self):
        self.rec = Recorder()
        self.arm = Arm()
        self.spheres, self.margin = read_scene(rospy.get_param("~scene_file"))
        self.path = read_path(rospy.get_param("~path_file"))
        self.obstacles = rospy.Publisher("/obstacles", MarkerArray, queue_size=10, latch=True)

    def moving(self, since):
        return [j for j in self.rec.get("joints") if j[0] >= since and max(abs(v) for v in j[2]) > 1e-3]

    def min_clearance(self, samples, spheres):
        worst = (float("inf"), "", -1, None)
        for t, q, _ in samples:
            c = self.arm.clearance(q, spheres)
            if c[0] < worst[0]:
                worst = (c[0], c[1], c[2], t)
        return worst

    def codes(self, since=0.0):
        return [s[1] for s in self.rec.get("statuses") if s[0] >= since]

    def errors(self, since=0.0):
        return [e for _, e in self.error_times(since)]

    def error_times(self, since=0.0):
        """(time, text) of the node's ERROR lines since `since`."""
        return [(l[0], l[3]) for l in self.rec.get("logs") if l[0] >= since and l[2] == NODE and l[1] >= Log.ERROR]

    def halted_at_live_sphere(self, t_live, wait_s, after_s):
        """HALT_FOR_COLLISION after t_live, naming the live sphere (ns "live", id 7); wait_s later,
        every joint state from after_s past the halt is at rest. Returns the halt status."""
        wait_for(lambda: TrackingStatus.HALT_FOR_COLLISION in self.codes(t_live), 30, "HALT_FOR_COLLISION at the live sphere")
        halt = [s for s in self.rec.get("statuses") if s[0] >= t_live and s[1] == TrackingStatus.HALT_FOR_COLLISION][0]
        print("halted: %s" % halt[2])
        self.assertIn('live sphere (ns "live", id 7)', halt[2])
        time.sleep(wait_s)
        held = [j for j in self.rec.get("joints") if j[0] > halt[0] + after_s]
        self.assertLess(max(max(abs(v) for v in j[2]) for j in held), 1e-3, "the arm is at rest while halted")
        return halt

    def check_halt_drawn(self, live):
        """RViz is given the halt from the guard's state (~guarded_scene): the scene's spheres,
        the live sphere as checked, the halt's obstacle at the live sphere and a text naming
        the link and the obstacle."""
        def drawn():
            arrays = self.rec.get("guarded")
            if not arrays:
                return None
            by_ns = {}
            for m in arrays[-1][1].markers:
                by_ns.setdefault(m.ns, []).append(m)
            return by_ns if len(by_ns.get("halt", [])) == 2 else None
        by_ns = wait_for(drawn, 5, "the halt on guarded_scene")
        self.assertEqual(len(by_ns["guarded_scene"]), len(self.spheres))
        self.assertEqual([m.text for m in by_ns["guarded_live"]], ["live/7"])
        halt_sphere, halt_text = sorted(by_ns["halt"], key=lambda m: m.id)
        centre = (halt_sphere.pose.position.x, halt_sphere.pose.position.y, halt_sphere.pose.position.z)
        for a, b in zip(centre, live[0]):
            self.assertAlmostEqual(a, b, places=6)
        print("guarded_scene: %s" % halt_text.text)
        self.assertRegex(halt_text.text, r'^halt \d+: link `[a-z_]+`, live sphere \(ns "live", id 7\): halted')

    def delete_all_and_finish(self):
        """DELETEALL on `obstacles`; then the arm resumes, reaches the goal (DONE) and the node
        exits. Returns the time of the DELETEALL and every joint state recorded."""
        t_clear = time.time()
        gone = Marker()
        gone.header = Header(frame_id="base", stamp=rospy.Time.now())
        gone.action = Marker.DELETEALL
        self.obstacles.publish(MarkerArray(markers=[gone]))
        wait_for(lambda: self.moving(t_clear + 0.3), 10, "the arm to resume")
        wait_for(lambda: TrackingStatus.DONE in self.codes(t_clear), 60, "the goal (DONE)")
        wait_for(lambda: not node_alive(NODE), 30, "the trajectory node to exit")
        return t_clear, self.rec.get("joints")

    def test_guard(self):
        scenario = rospy.get_param("~scenario")
        wait_for(lambda: self.rec.get("joints"), 60, "joint_states")
        # The independent model agrees with the scene's start: the first state is clear.
        q0 = self.rec.get("joints")[0][1]
        c0 = self.arm.clearance(q0, self.spheres)
        print("start: clearance %.2f mm (link %s, obstacle %d)" % (c0[0] * 1e3, c0[1], c0[2]))
        self.assertGreater(c0[0], self.margin)
        getattr(self, "check_" + scenario)()

    def check_into_obstacle(self):
        t0 = time.time()
        wait_for(lambda: self.moving(t0), 90, "the arm to move")
        wait_for(lambda: TrackingStatus.HALT_FOR_COLLISION in self.codes(), 60, "HALT_FOR_COLLISION")
        t_halt = [s[0] for s in self.rec.get("statuses") if s[1] == TrackingStatus.HALT_FOR_COLLISION][0]
        print("halted: %s" % [s[2] for s in self.rec.get("statuses") if s[1] == TrackingStatus.HALT_FOR_COLLISION][0])
        self.assertIn(TrackingStatus.DECELERATE_FOR_COLLISION, self.codes(), "slowed before the halt")
        wait_for(lambda: TrackingStatus.STOPPED_COLLISION in self.codes(), 30, "STOPPED_COLLISION after the halt timeout")
        wait_for(lambda: not node_alive(NODE), 30, "the trajectory node to exit")
        errors = self.errors()
        self.assertTrue(any("collision" in e and "obstacles[0]" in e and "`" in e for e in errors), errors)
        # At rest within 1 s of the halt (plant latency 0.18 s, servo lag 0.02 s).
        late = [j for j in self.rec.get("joints") if j[0] > t_halt + 1.0]
        self.assertTrue(late)
        self.assertLess(max(max(abs(v) for v in j[2]) for j in late), 1e-3, "the arm is at rest after the halt")
        worst = self.min_clearance(self.rec.get("joints"), self.spheres)
        print("min whole-arm clearance over the run (independent model): %.3f mm, link %s, obstacle %d (margin %.1f mm)"
              % (worst[0] * 1e3, worst[1], worst[2], self.margin * 1e3))
        self.assertGreaterEqual(worst[0], self.margin - MODEL_TOLERANCE_M)
        # The tool never passed the sphere's centre (the path runs along -y through it).
        centre_y = self.spheres[0][0][1]
        self.assertGreater(min(self.arm.tool(j[1])[1] for j in self.rec.get("joints")), centre_y)

    def planned_point(self, elapsed):
        """The data file's first point the plan reaches `elapsed` s into the motion or later
        (the goal past the end)."""
        acc = 0.0
        for p, dt in self.path:
            if acc >= elapsed:
                return p
            acc += dt
        return self.path[-1][0]

    def drop_sphere_ahead(self, t_move, ahead_s=1.5, radius=0.012, others=()):
        """A live sphere on the path where the plan puts the tool `ahead_s` from now (with the
        markers `others` in the same message)."""
        total = sum(dt for _, dt in self.path[:-1])
        elapsed = time.time() - t_move + ahead_s
        ahead = self.planned_point(elapsed)
        self.assertLess(elapsed, total - 0.5, "the sphere must land before the goal")
        t_live = time.time()
        self.obstacles.publish(MarkerArray(markers=list(others) + [sphere_marker(7, ahead, radius)]))
        print("live sphere at %s r %.3f m, %.2f s into the motion" % (["%.3f" % v for v in ahead], radius, t_live - t_move))
        return (list(ahead), radius), t_live

    def check_live_trajectory(self):
        t0 = time.time()
        moving = wait_for(lambda: self.moving(t0), 90, "the arm to move")
        t_move = moving[0][0]
        wait_for(lambda: time.time() > t_move + 2.0, 10, "2 s of motion")
        live, t_live = self.drop_sphere_ahead(t_move)
        wait_for(lambda: any("a live sphere blocks the motion still to run" in e and 'live sphere (ns "live", id 7)' in e for e in self.errors(t_live)), 20, "the node to stop the trajectory for the live sphere")
        wait_for(lambda: not node_alive(NODE), 30, "the trajectory node to exit")
        time.sleep(1.5)
        joints = self.rec.get("joints")
        late = [j for j in joints if j[0] > time.time() - 0.5]
        self.assertTrue(late)
        self.assertLess(max(max(abs(v) for v in j[2]) for j in late), 1e-3, "the arm is at rest after stop_motion")
        worst = self.min_clearance(joints, self.spheres)
        with_live = self.min_clearance([j for j in joints if j[0] >= t_live + 0.1], self.spheres + [live])
        print("min whole-arm clearance (independent model): scene %.3f mm, with the live sphere %.3f mm (link %s); margin %.1f mm"
              % (worst[0] * 1e3, with_live[0] * 1e3, with_live[1], self.margin * 1e3))
        self.assertGreaterEqual(worst[0], self.margin - MODEL_TOLERANCE_M)
        self.assertGreaterEqual(with_live[0], self.margin - MODEL_TOLERANCE_M)

    def check_cube_and_sphere(self):
        t0 = time.time()
        moving = wait_for(lambda: self.moving(t0), 90, "the arm to move")
        t_move = moving[0][0]
        wait_for(lambda: time.time() > t_move + 2.0, 10, "2 s of motion")
        # 1. One message: a CUBE beside the path (4 cm sides, bounded by a 34.6 mm sphere), a
        #    marker with a NaN scale, a valid sphere on the path ahead.
        cube = sphere_marker(3, [-0.2, 0.2, 0.2], 0.02)
        cube.type = Marker.CUBE
        cube_bound = ([-0.2, 0.2, 0.2], 0.5 * math.sqrt(3) * 0.04)
        bad = sphere_marker(1, [0.15, 0.0, 0.05], float("nan"))
        live, t_live = self.drop_sphere_ahead(t_move, others=[cube, bad])
        wait_for(lambda: any("markers[1]" in e and "scale.x is NaN" in e and "skipped" in e for e in self.errors(t_live)), 10, "the NaN marker refused by index and field")
        halt = self.halted_at_live_sphere(t_live, wait_s=1.0, after_s=0.8)
        at_halt = self.min_clearance([j for j in self.rec.get("joints") if j[0] >= t_live], [live])
        print("clearance to the live sphere while halted: %.3f mm (margin %.1f mm)" % (at_halt[0] * 1e3, self.margin * 1e3))
        self.assertGreaterEqual(at_halt[0], self.margin - MODEL_TOLERANCE_M)
        self.assertLess(at_halt[0], self.margin + 3e-3, "halted at the margin, by the sphere")
        # 2. The sphere deleted, a marker in a frame that cannot be resolved: held, said on ~status.
        t_world = time.time()
        gone = sphere_marker(7, [0, 0, 0], 0.01, action=Marker.DELETE)
        world = sphere_marker(9, [0.3, 0.3, 0.3], 0.01, frame="world")
        self.obstacles.publish(MarkerArray(markers=[gone, world]))
        wait_for(lambda: any(s[0] >= t_world and "cannot be used safely" in s[2] and "world" in s[2] for s in self.rec.get("statuses")), 10, "the hold on ~status")
        hold = [s for s in self.rec.get("statuses") if s[0] >= t_world and "cannot be used safely" in s[2]][0]
        print("held: %s" % hold[2])
        self.assertEqual(hold[1], TrackingStatus.HALT_FOR_COLLISION)
        time.sleep(1.0)
        held = [j for j in self.rec.get("joints") if j[0] > t_world + 0.5]
        self.assertLess(max(max(abs(v) for v in j[2]) for j in held), 1e-3, "the arm is held")
        # 3. DELETEALL: usable again, the arm resumes and reaches the goal.
        t_clear, joints = self.delete_all_and_finish()
        worst = self.min_clearance(joints, self.spheres)
        with_cube = self.min_clearance([j for j in joints if t_live + 0.1 <= j[0] <= t_clear], [cube_bound])
        print("min whole-arm clearance: scene %.3f mm, cube bound %.3f mm" % (worst[0] * 1e3, with_cube[0] * 1e3))
        self.assertGreaterEqual(worst[0], self.margin - MODEL_TOLERANCE_M)
        self.assertGreaterEqual(with_cube[0], self.margin - MODEL_TOLERANCE_M)

    def check_approach(self):
        t0 = time.time()
        wait_for(lambda: self.moving(t0), 120, "the arm to move")
        wait_for(lambda: TrackingStatus.DONE in self.codes(), 120, "the goal (DONE)")
        wait_for(lambda: not node_alive(NODE), 30, "the trajectory node to exit")
        logs = [l[3] for l in self.rec.get("logs") if l[2] == NODE and l[3].startswith("approach: ")]
        print("node: %s" % (logs[0] if logs else "(approach line logged before the peer subscribed)"))
        joints = self.rec.get("joints")
        start, goal = self.path[0][0], self.path[-1][0]
        dist = lambda a, b: math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))
        first = self.arm.tool(joints[0][1])
        self.assertLess(dist(first, goal), 1e-3, "the arm started at the goal")
        nearest_start = min(dist(self.arm.tool(j[1]), start) for j in joints)
        worst = self.min_clearance(joints, self.spheres)
        final = dist(self.arm.tool(joints[-1][1]), goal)
        print("tool came within %.3f mm of the path's start; whole-arm clearance %.3f mm (link %s, obstacle %d) over %d states; final error %.3f mm"
              % (nearest_start * 1e3, worst[0] * 1e3, worst[1], worst[2], len(joints), final * 1e3))
        self.assertLess(nearest_start, 1e-3)
        self.assertGreaterEqual(worst[0], self.margin - MODEL_TOLERANCE_M)
        self.assertLess(final, 0.5e-3)

    def check_many_markers(self):
        from trajectory_msgs.msg import JointTrajectory
        stamps = []
        rospy.Subscriber("/joint_command", JointTrajectory, lambda m: stamps.append(m.header.stamp.to_sec()) if m.points else None, queue_size=1000)
        t0 = time.time()
        moving = wait_for(lambda: self.moving(t0), 90, "the arm to move")
        wait_for(lambda: time.time() > moving[0][0] + 2.0, 10, "2 s of motion")
        markers = []
        for i in range(10000):
            m = sphere_marker(i % 32, [-0.3 + 0.01 * (i % 32), 0.4, 0.3], 0.01)
            markers.append(m)
        t_pub = rospy.Time.now().to_sec()
        self.obstacles.publish(MarkerArray(markers=markers))
        time.sleep(2.0)
        around = sorted(s for s in stamps if t_pub - 0.5 <= s <= t_pub + 1.5)
        gaps = [b - a for a, b in zip(around, around[1:])]
        print("joint_command around the 10,000-marker message: %d points, largest gap %.1f ms, median %.1f ms"
              % (len(around), max(gaps) * 1e3, sorted(gaps)[len(gaps) // 2] * 1e3))
        self.assertGreater(len(around), 40)
        self.assertLess(max(gaps), 0.030)
        wait_for(lambda: TrackingStatus.DONE in self.codes(), 60, "the goal (DONE)")
        wait_for(lambda: not node_alive(NODE), 30, "the trajectory node to exit")

    def check_polyline(self):
        t0 = time.time()
        wait_for(lambda: self.moving(t0), 90, "the arm to move")
        wait_for(lambda: TrackingStatus.DONE in self.codes(), 60, "the goal (DONE)")
        wait_for(lambda: not node_alive(NODE), 30, "the trajectory node to exit")
        planned = [p for p, _ in read_path(rospy.get_param("~planned_path_file"))]
        # The latched reference: every path point a sample, each move one 25 ms period.
        ref = rospy.wait_for_message("/reference", Reference, timeout=10)
        print("reference: %d samples over %.3f s for %d path points (planned %.4f s)"
              % (len(ref.points), ref.duration_s, len(planned), sum(dt for _, dt in self.path[:-1])))
        self.assertEqual(len(ref.points), len(planned))
        self.assertAlmostEqual(ref.duration_s, (len(planned) - 1) * ref.period_s, places=6)
        for rp, p in zip(ref.points, planned):
            self.assertLess(math.dist([rp.position.x, rp.position.y, rp.position.z], p), 1e-6)

        def off(p):
            best = float("inf")
            for a, b in zip(planned[:-1], planned[1:]):
                ab = [y - x for x, y in zip(a, b)]
                n2 = sum(v * v for v in ab)
                t = 0.0 if n2 == 0 else max(0.0, min(1.0, sum((pi - ai) * v for pi, ai, v in zip(p, a, ab)) / n2))
                best = min(best, math.sqrt(sum((pi - ai - t * v) ** 2 for pi, ai, v in zip(p, a, ab))))
            return best
        joints = self.rec.get("joints")
        worst = max(off(self.arm.tool(j[1])) for j in joints)
        clear = self.min_clearance(joints, self.spheres)
        final = self.arm.tool(joints[-1][1])
        err = math.sqrt(sum((a - b) ** 2 for a, b in zip(final, planned[-1])))
        print("tool off the planned polyline at most %.3f mm over %d joint states; whole-arm clearance %.3f mm (link %s); final error %.3f mm"
              % (worst * 1e3, len(joints), clear[0] * 1e3, clear[1], err * 1e3))
        self.assertLess(worst, 1e-3)
        self.assertGreaterEqual(clear[0], self.margin - MODEL_TOLERANCE_M)
        self.assertLess(err, 0.5e-3)

    def check_live_sphere(self):
        t0 = time.time()
        moving = wait_for(lambda: self.moving(t0), 90, "the arm to move")
        t_move = moving[0][0]
        wait_for(lambda: time.time() > t_move + 2.0, 10, "2 s of motion")
        # 1. A sphere with a NaN size: refused by name, the motion goes on.
        t_bad = time.time()
        bad = sphere_marker(1, [0.15, 0.0, 0.05], float("nan"))
        self.obstacles.publish(MarkerArray(markers=[bad]))
        wait_for(lambda: any("markers[0]" in e and "NaN" in e for e in self.errors(t_bad)), 10, "the NaN marker refused by name")
        time.sleep(0.3)
        self.assertNotIn(TrackingStatus.HALT_FOR_COLLISION, self.codes(t_bad), "an invalid message must not change the set")
        # 2. A valid sphere on the path, about 1.5 s ahead of the tool.
        live, t_live = self.drop_sphere_ahead(t_move)
        halt = self.halted_at_live_sphere(t_live, wait_s=1.5, after_s=1.0)
        self.check_halt_drawn(live)
        # 3. The sphere removed: the arm resumes and reaches the goal; the node ends by itself.
        t_clear, joints = self.delete_all_and_finish()
        worst = self.min_clearance(joints, self.spheres)
        with_live = self.min_clearance([j for j in joints if t_live + 0.1 <= j[0] <= t_clear], self.spheres + [live])
        print("min whole-arm clearance (independent model): scene %.3f mm (link %s), with the live sphere %.3f mm (link %s); margin %.1f mm"
              % (worst[0] * 1e3, worst[1], with_live[0] * 1e3, with_live[1], self.margin * 1e3))
        self.assertGreaterEqual(worst[0], self.margin - MODEL_TOLERANCE_M)
        self.assertGreaterEqual(with_live[0], self.margin - MODEL_TOLERANCE_M)
        goal = self.path[-1][0]
        final = self.arm.tool(joints[-1][1])
        err = math.sqrt(sum((a - b) ** 2 for a, b in zip(final, goal)))
        print("final tool error %.3f mm" % (err * 1e3))
        self.assertLess(err, 0.5e-3)

    def falling_sphere(self, t0, ahead, radius, label, speed=0.1, span=1.2):
        """Once the arm has moved 2 s: a sphere of `radius` falling at `speed` through the path
        point the plan reaches `ahead` s after the sphere passes it (`span` s from now), sent as
        40 Hz stamped markers (ns "crossing", id 5) until `span` s after it passed. Returns its
        true centre as a function of time, the (time, centre) sent, and when it passed."""
        moving = wait_for(lambda: self.moving(t0), 90, "the arm to move")
        t_move = moving[0][0]
        wait_for(lambda: time.time() > t_move + 2.0, 10, "2 s of motion")
        through = self.planned_point(time.time() - t_move + span + ahead)
        t_cross = time.time() + span
        centre = lambda t: [through[0], through[1], through[2] - speed * (t - t_cross)]
        print("%s: a %.0f mm sphere falling at %.2f m/s through %s at %.2f s into the motion"
              % (label, radius * 1e3, speed, ["%.3f" % v for v in through], t_cross - t_move))
        track, rate = [], rospy.Rate(40)
        while time.time() < t_cross + span and not rospy.is_shutdown():
            now = rospy.Time.now()
            c = centre(now.to_sec())
            m = sphere_marker(5, c, radius)
            m.ns = "crossing"
            m.header.stamp = now
            self.obstacles.publish(MarkerArray(markers=[m]))
            track.append((now.to_sec(), c))
            rate.sleep()
        return centre, track, t_cross

    def check_crossing(self):
        """A 12 mm sphere falls at 0.1 m/s through the path where the plan puts the tool `~ahead_s`
        (0.5) s after it passes, as 40 Hz stamped markers (the guard knows its velocity): the arm is
        held or slowed while it passes, the run completes (DONE), the measured arm keeps the
        margin from the sphere's true positions, final error < 1 mm. (Halt mode cannot keep
        the margin from a sphere that falls onto the halted arm: that run ends as a contact,
        core/tests/dik_moving_obstacles.rs.)"""
        radius = 0.012
        t0 = time.time()
        centre, track, t_cross = self.falling_sphere(t0, float(rospy.get_param("~ahead_s", 0.5)), radius, "crossing")
        gone = sphere_marker(5, centre(time.time()), radius, action=Marker.DELETE)
        gone.ns = "crossing"
        self.obstacles.publish(MarkerArray(markers=[gone]))
        wait_for(lambda: TrackingStatus.DONE in self.codes(t0), 60, "the goal (DONE)")
        wait_for(lambda: not node_alive(NODE), 30, "the trajectory node to exit")
        joints = self.rec.get("joints")
        # The measured arm against the sphere where it truly was at each joint state's time.
        worst = (float("inf"), "", None)
        for t, q, _ in joints:
            if track[0][0] <= t <= track[-1][0]:
                c = self.arm.clearance(q, [(centre(t), radius)])
                if c[0] < worst[0]:
                    worst = (c[0], c[1], t)
        acted = [s for s in self.rec.get("statuses") if s[1] in (TrackingStatus.HALT_FOR_COLLISION, TrackingStatus.DECELERATE_FOR_COLLISION)]
        scene = self.min_clearance(joints, self.spheres)
        goal = self.path[-1][0]
        err = math.sqrt(sum((a - b) ** 2 for a, b in zip(self.arm.tool(joints[-1][1]), goal)))
        print("crossing: min measured clearance from the moving sphere %.3f mm (link %s), from the scene %.3f mm; %d slowed/held statuses; final error %.3f mm (margin %.1f mm)"
              % (worst[0] * 1e3, worst[1], scene[0] * 1e3, len(acted), err * 1e3, self.margin * 1e3))
        self.assertTrue(acted, "the guard did not act on the crossing sphere")
        # RViz is given the bound the guard checked the falling sphere against.
        bounds = [m for _, a in self.rec.get("guarded") for m in a.markers if m.ns == "guarded_live_bound"]
        print("guarded_live_bound: %d drawn, e.g. %s" % (len(bounds), bounds[0].text if bounds else None))
        self.assertTrue(bounds and all(m.text.startswith("crossing/5 0.10 m/s") for m in bounds), [m.text for m in bounds[:3]])
        self.assertTrue(all(m.scale.x > 2 * radius for m in bounds))
        self.assertGreaterEqual(worst[0], self.margin - MODEL_TOLERANCE_M)
        self.assertGreaterEqual(scene[0], self.margin - MODEL_TOLERANCE_M)
        self.assertLess(err, 1e-3)
        self.assertFalse([e for e in self.errors(t0) if "came within the margin" in e])

    def check_crossing_trajectory(self):
        radius = 0.012
        t0 = time.time()
        centre, track, t_cross = self.falling_sphere(t0, float(rospy.get_param("~ahead_s", 1.5)), radius, "crossing_trajectory")
        stops = [(t, e) for t, e in self.error_times(t0) if "a live sphere blocks the motion still to run" in e]
        self.assertTrue(stops, "the node did not stop the trajectory for the falling sphere")
        t_stop, why = stops[0]
        print("crossing_trajectory: stopped %.3f s before the sphere reached the path: %s" % (t_cross - t_stop, why))
        self.assertIn('live sphere (ns "crossing", id 5)', why)
        self.assertIn("(moving at 0.10", why)
        self.assertLess(t_stop, t_cross, "stopped only after the sphere reached the path")
        wait_for(lambda: not node_alive(NODE), 30, "the trajectory node to exit")
        self.assertIn(TrackingStatus.STOPPED_COLLISION, self.codes(t0))
        joints = self.rec.get("joints")
        late = [j for j in joints if j[0] > time.time() - 0.5]
        self.assertTrue(late)
        self.assertLess(max(max(abs(v) for v in j[2]) for j in late), 1e-3, "the arm is at rest after stop_motion")
        worst = (float("inf"), "")
        for t, q, _ in joints:
            if track[0][0] <= t <= track[-1][0]:
                c = self.arm.clearance(q, [(centre(t), radius)])
                worst = min(worst, (c[0], c[1]))
        print("crossing_trajectory: min measured clearance from the falling sphere %.3f mm (link %s), margin %.1f mm"
              % (worst[0] * 1e3, worst[1], self.margin * 1e3))
        self.assertGreaterEqual(worst[0], self.margin - MODEL_TOLERANCE_M)


if __name__ == "__main__":
    rospy.init_node("e2e_guard_peer")
    rostest.rosrun("motomini_dik", "e2e_guard_peer", Guard, sys.argv)
