#!/usr/bin/env python3
"""`on_fault:=wait` recovers over real TCP (rostest peer of test/e2e_tcp_recovery_*.test):
motomini_real.launch robot_ip:=127.0.0.1 on_fault:=wait exit_when_done:=true, the native
motoros_driver against the emulated YRC1000micro, START_TRAJ_MODE taking the emulator's 1.5 s.

`~scenario` picks the fault, made once the tool is 2 cm into the path:
  estop   the e-stop pressed on the emulator's control port (`estop on`), released 1 s later;
  reboot  the controller switched off and on again: this peer runs the emulator itself
          (<checkout>/scripts/motoros_sim as a subprocess in its own process group), SIGKILLs
          it and, 1 s later, starts a fresh one with `--initial-positions` where the arm was
          (the brakes hold it; a fresh controller has its servos off);
  refused_increment  the controller refuses the next increment (`reject-increment`): NOT_READY 5012
          for every point until START_TRAJ_MODE (MotoROS' bMpIncMoveError), nothing to clear;
  lost_link (`on_fault:=exit`) every connection closed (`drop`): the stop is STOPPED_FAULT
          naming the lost link (which one, its address, since when), never "MotoROS refused",
          and the node exits 1 with it as its final status;
  unreachable (no emulator; closed ports 30290/30291) the trajectory node names the
          controller's address and ports within 5 s, every 5 s again, and refuses at
          ~startup_timeout_s naming them (exit 2); the driver names the refused connections.
For estop, reboot and refused_increment, the cause cleared, the operator's `rosservice call /robot_enable`. Checked: the node
stops (a STOPPED_* status) and waits alive; nothing is streamed from the stop until
robot_status says motion_possible again after robot_enable (START_TRAJ_MODE done); no point of
the run is refused after the fault (no `queue has reached max allowed elements`, no
motion_refused, no REFUSED line); the stream restarts once, at zero velocity, and the goal is
reached (final error < 0.5 mm); the final status is DONE naming the recovery (`goal reached
after recovering from STOPPED_...`); the node exits by itself with status 0 (its last rosout
line, and roslaunch's exit report). The figures are printed (rostest --text shows them).
"""
import os
import re
import signal
import subprocess
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import e2e_tracking_peer as tp  # noqa: E402  (generates every msg/ package)
from peer_common import node_alive, wait_for  # noqa: E402

import rospkg  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from industrial_msgs.msg import TriState  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from motomini_dik.msg import TrackingStatus  # noqa: E402

NODE = tp.NODE
STOPS = {TrackingStatus.STOPPED_STALE_STATE, TrackingStatus.STOPPED_ROBOT_ERROR, TrackingStatus.STOPPED_E_STOP,
         TrackingStatus.STOPPED_DRIVES_OFF, TrackingStatus.STOPPED_FAULT, TrackingStatus.STOPPED_REFUSED}


class Emulator:
    """scripts/motoros_sim of this checkout as a subprocess in its own process group."""

    def __init__(self):
        self.script = os.path.join(rospkg.RosPack().get_path("motomini_dik"), "scripts", "motoros_sim")
        self.folder = os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")), "log")
        os.makedirs(self.folder, exist_ok=True)
        self.proc = None

    def start(self, args=(), wait_s=120.0):
        log = open(os.path.join(self.folder, "e2e_tcp_recovery-motoros_sim-%d.log" % os.getpid()), "ab")
        with log:
            self.proc = subprocess.Popen([self.script] + list(args), stdin=subprocess.DEVNULL, stdout=log,
                                         stderr=subprocess.STDOUT, cwd=self.folder, start_new_session=True)
        end = time.time() + wait_s
        while time.time() < end:
            if self.proc.poll() is not None:
                raise AssertionError("the emulator exited with %s" % self.proc.returncode)
            try:
                if tp.emulator("status", wait_s=0.0).startswith("ok"):
                    return
            except OSError:
                time.sleep(0.1)
        raise AssertionError("the emulator's control port did not answer within %.0f s" % wait_s)

    def kill(self):
        if self.proc is None:
            return
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        try:
            self.proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            pass
        self.proc = None


class Recovery(unittest.TestCase):
    def setUp(self):
        self.scenario = rospy.get_param("~scenario")
        self.emu = Emulator()
        if self.scenario == "reboot":
            self.emu.start()
        self.rec = tp.Recorder()

    def tearDown(self):
        self.emu.kill()

    def statuses_since(self, t0):
        return [(t, s) for t, s in self.rec.snapshot("statuses") if t >= t0]

    def fault(self):
        """Makes the scenario's fault and clears its cause; returns the fault's time."""
        t_fault = time.time()
        if self.scenario == "refused_increment":
            self.assertTrue(tp.emulator("reject-increment").startswith("ok"))
        elif self.scenario == "estop":
            self.assertTrue(tp.emulator("estop on").startswith("ok"))
            time.sleep(1.0)
            self.assertTrue(tp.emulator("estop off").startswith("ok"))
        else:
            q = tp.emulator_q()
            self.emu.kill()
            time.sleep(1.0)
            self.emu.start(["--initial-positions", ",".join("%.9f" % x for x in q)])
            # The driver reconnects by itself (back-off at most 4 s): joint_states again.
            t_back = time.time()
            wait_for(lambda: any(t > t_back for t, _, _ in self.rec.snapshot("joints")), 15, "joint_states from the new controller")
        return t_fault

    def node_exit(self, expected):
        """The node exits by itself with `expected`: its last rosout line and roslaunch's report."""
        wait_for(lambda: not node_alive(NODE), 15, "the trajectory node to exit by itself")
        said = [l.msg for _, l in self.rec.snapshot("logs") if l.name == NODE and "exiting with status" in l.msg]
        self.assertEqual(said[-1:], ["smooth_trajectory_generation: exiting with status %d" % expected], "the node's last word")
        status = tp.E2E.node_exit_status(self, NODE, 10)
        sys.stderr.write("E2E %s: the node exited with status %s (roslaunch)\n" % (self.scenario, status))
        if status is not None:
            self.assertEqual(status, expected, "exit status")

    def run_lost_link(self):
        """~on_fault: exit: every connection of the controller closed (`drop`) mid-path: the
        stop names the lost link, which one and since when, never "MotoROS refused"; exit 1."""
        ref = wait_for(lambda: self.rec.reference, 60, "the reference")
        start = tp.position_of(ref.points[0].position)
        wait_for(lambda: any(tp.dist(p, start) > 0.02 for _, _, p in self.rec.snapshot("actual")), 90, "the arm 2 cm into the path")
        t_fault = time.time()
        self.assertTrue(tp.emulator("drop").startswith("ok"))
        t, stop = wait_for(lambda: next(((t, s) for t, s in self.statuses_since(t_fault) if s.code in STOPS), None), 5, "a STOPPED_* status")
        sys.stderr.write("\nE2E lost_link: stopped %.3f s after the drop: %s\n" % (t - t_fault, stop.message))
        self.assertEqual(stop.code, TrackingStatus.STOPPED_FAULT, stop.message)
        self.assertTrue(re.match(r"lost link: the (state|motion) link \(.*\) to the controller lost since \d\d:\d\d:\d\d\.\d{3} UTC", stop.message), stop.message)
        self.assertIn("127.0.0.1:5024", stop.message, "the link's address and port")
        self.assertNotIn("MotoROS refused", stop.message)
        self.node_exit(1)
        errors = [l.msg for _, l in self.rec.snapshot("logs") if l.name == NODE and "exiting after a fault" in l.msg]
        self.assertTrue(errors and "lost link: " in errors[-1], errors)
        last = self.rec.snapshot("statuses")[-1][1]
        self.assertEqual((last.code, last.message), (stop.code, stop.message), "the final status")

    def run_unreachable(self):
        """No controller at 127.0.0.1:30290/30291 (closed ports): within 5 s the trajectory node
        names the address and the state port it has nothing from, says so again every 5 s, and
        at ~startup_timeout_s (12 s here) refuses naming them (exit 2); the driver names the
        refused connections within 5 s and keeps retrying."""
        def node_lines(text, level, name=NODE):
            # (the line's own stamp, its text)
            return [(l.header.stamp.to_sec(), l.msg) for _, l in self.rec.snapshot("logs") if l.name == name and l.level == level and text in l.msg]
        # The node's start of the wait (this peer subscribes before the node, which its wrapper
        # may first rebuild, starts).
        t0 = wait_for(lambda: node_lines("waiting for reference, joint_states and robot_status", tp.Log.INFO), 60, "the node's wait")[0][0]
        first = wait_for(lambda: node_lines("127.0.0.1 (state port 30291, motion port 30290)", tp.Log.WARN), 10, "the node naming the controller")[0]
        sys.stderr.write("\nE2E unreachable: %.2f s after the wait began: %s\n" % (first[0] - t0, first[1]))
        self.assertLess(first[0] - t0, 5.5, "named within 5 s")
        self.assertTrue(first[1].startswith("nothing received on joint_states, robot_status: the driver has no state from the controller at 127.0.0.1"), first[1])
        # The driver logs a refused connection once, then its repeats every REPEAT_LOG_PERIOD_S
        # (10 s) as "(again N times in the last 10 s)": this peer, started beside the driver, may
        # subscribe to /rosout after the first line; a repeat then bounds when the first came.
        def driver_lines():
            return [(t, m) for level in (tp.Log.WARN, tp.Log.ERROR) for t, m in node_lines("127.0.0.1:3029", level, tp.DRIVER)]
        driver = wait_for(driver_lines, 15, "the driver naming the refused connection")
        first_t, first_m = min(driver)
        named_by_s = first_t - 10.0 if "(again " in first_m else first_t
        self.assertLess(named_by_s - t0, 5.0, "the driver names the refused connection: %s" % driver[:2])
        self.node_exit(2)
        warnings = node_lines("still waiting", tp.Log.WARN)
        self.assertGreaterEqual(len(warnings), 2, "the wait logged every 5 s: %s" % warnings)
        final = node_lines("within ~startup_timeout_s 12", tp.Log.ERROR)
        self.assertTrue(final and "at 127.0.0.1 (state port 30291, motion port 30290)" in final[-1][1], final)
        retries = [m for t, m in self.rec.snapshot("results") if "LINK DOWN" in m]
        sys.stderr.write("E2E unreachable: %d warnings, the refusal: %s; the driver's LINK DOWN lines: %d\n" % (len(warnings), final[-1][1], len(retries)))

    def test_recovery(self):
        if self.scenario == "lost_link":
            return self.run_lost_link()
        if self.scenario == "unreachable":
            return self.run_unreachable()
        ref = wait_for(lambda: self.rec.reference, 60, "the reference")
        start = tp.position_of(ref.points[0].position)
        wait_for(lambda: any(tp.dist(p, start) > 0.02 for _, _, p in self.rec.snapshot("actual")), 90, "the arm 2 cm into the path")
        t_fault = self.fault()
        stop = wait_for(lambda: next(((t, s) for t, s in self.statuses_since(t_fault) if s.code in STOPS), None), 5, "a STOPPED_* status")
        t_stop = stop[0]
        time.sleep(1.0)
        self.assertTrue(node_alive(NODE), "the node waits")
        waiting = self.statuses_since(t_stop)[-1][1]
        self.assertIn(waiting.code, STOPS, "still stopped before robot_enable: %s" % waiting.message)
        t_enable = time.time()
        res = rospy.ServiceProxy("/robot_enable", Trigger)()
        self.assertTrue(res.success, res.message)
        t_enabled = time.time()
        # DONE as the tracker's step names it, then the session's DONE with its message.
        done = wait_for(lambda: next((s for _, s in self.rec.snapshot("statuses") if s.code == TrackingStatus.DONE and s.message.startswith("goal reached")), None),
                        120, "status DONE \"goal reached ...\"")
        ready = next(t for t, m in self.rec.snapshot("robot_status") if t > t_enable and m.motion_possible.val == TriState.TRUE)
        streamed = [t for t, m in self.rec.snapshot("commands") if m.points and t > t_stop + 0.1]
        first_after = min(streamed)
        sys.stderr.write(
            "\nE2E recovery (%s): stopped %.3f s after the fault (%s); robot_enable answered after %.3f s, motion_possible %.3f s after the call; "
            "the stream restarted %.3f s after motion_possible; DONE: %s\n"
            % (self.scenario, t_stop - t_fault, stop[1].message, t_enabled - t_enable, ready - t_enable, first_after - ready, done.message))
        self.assertGreater(first_after, ready, "a point streamed %.3f s before motion_possible (START_TRAJ_MODE running)" % (ready - first_after))
        self.assertEqual(tp.E2E.check_stream_rules(self), 2, "one restart")
        bad = [r for t, r in self.rec.snapshot("results") if t > t_enable and re.search(r"REFUSED|REJECTED|max allowed elements", r)]
        self.assertFalse(bad, "refused after robot_enable: %s" % bad[:5])
        refused = [m.text for t, m in self.rec.snapshot("refused") if t > t_enable]
        self.assertFalse(refused, "motion_refused after robot_enable")
        self.assertTrue(done.message.startswith("goal reached after recovering from STOPPED_"), done.message)
        goal = tp.position_of(ref.points[-1].position)
        final = tp.dist(self.rec.snapshot("actual")[-1][2], goal)
        self.assertLess(final, 0.0005, "final error %.4f mm" % (final * 1e3))
        sys.stderr.write("E2E recovery (%s): final error %.4f mm\n" % (self.scenario, final * 1e3))
        self.node_exit(0)
        last = self.rec.snapshot("statuses")[-1][1]
        self.assertEqual((last.code, last.message), (TrackingStatus.DONE, done.message), "the final status")


if __name__ == "__main__":
    rospy.init_node("e2e_recovery", anonymous=True)
    tp.DRIVER = "/motoros_driver"
    rostest.rosrun("motomini_dik", "e2e_tcp_recovery_" + rospy.get_param("~scenario", "estop"), Recovery)
