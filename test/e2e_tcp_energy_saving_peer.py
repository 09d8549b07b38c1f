#!/usr/bin/env python3
"""Energy saving over real TCP (rostest peer of test/e2e_tcp_energy_saving.test): the native
motoros_driver (launch/motoros_driver.launch) against the emulated YRC1000micro (motoros_sim
--energy-saving-s 2), as MotoROS 1.9.12 on a YRC1000micro behaves after an idle spell
(Controller.c Ros_Controller_IsServoOn ~504, MotionServer.c ~1146, ~2226-2243):

  1 energy saving on before a run (`energy-saving on` on the control port, robot enabled):
    robot_status drives_powered 0 with motion_possible 1; robot_enable answers SUCCESS at once
    and leaves it on; a joint_path_command starts (its first point's reply waits for the servos'
    wake-up, which the driver logs with its time), and completes at its goal, nothing refused;
  2 energy saving entered during an idle wait (2 s without motion): the same, a second run
    starts and completes.
The time to first motion (the joint_path_command to joint 1 moving 1e-4 rad) is printed.
"""
import os
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from e2e_tcp_peer import DRIVER, ZERO, Peer, ctl, cycloid, point  # noqa: E402

import rospy  # noqa: E402
import rostest  # noqa: E402
from industrial_msgs.msg import TriState  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402


class TcpEnergySaving(unittest.TestCase):
    peer = None

    @classmethod
    def setUpClass(cls):
        cls.peer = Peer()
        cls.path = rospy.Publisher("joint_path_command", JointTrajectory, queue_size=10)
        deadline = time.time() + 30
        while time.time() < deadline and cls.path.get_num_connections() == 0:
            time.sleep(0.05)

    def in_energy_saving(self, timeout):
        p = self.peer
        return p.wait_for(lambda: p.status.drives_powered.val == TriState.FALSE
                          and p.status.motion_possible.val == TriState.TRUE, timeout)

    def run_path(self, amplitude, what):
        """One joint_path_command moving joint 1 by `amplitude` in 1.5 s: started, completed."""
        p = self.peer
        q0 = p.q()
        points = [point(*cycloid(q0, 0, amplitude, 1.5, k * 0.05), t=k * 0.05) for k in range(31)]
        goal = cycloid(q0, 0, amplitude, 1.5, 1.5)[0]
        t_cmd = time.time()
        self.path.publish(JointTrajectory(joint_names=p.names, points=points))
        moved = p.wait_for(lambda: abs(p.joints[-1][1][0] - q0[0]) > 1e-4, 20.0)
        self.assertTrue(moved, "%s: the arm did not move; results %s" % (what, p.since("results", t_cmd)))
        first_motion_s = next(t for t, q in p.since("joints", t_cmd) if abs(q[0] - q0[0]) > 1e-4) - t_cmd
        self.assertTrue(p.wait_for(lambda: abs(p.joints[-1][1][0] - goal[0]) < 1e-4, 6.0),
                        "%s: not at the goal: %s vs %s" % (what, p.q(), goal))
        self.assertFalse(p.since("refused", t_cmd), "%s: refused" % what)
        woke = [l.msg for _, l in p.since("logs", t_cmd) if l.name == DRIVER and "point 0 answered after" in l.msg]
        self.assertTrue(woke, "%s: the driver did not log the first point's wake-up" % what)
        self.assertEqual(p.status.drives_powered.val, TriState.TRUE)
        sys.stderr.write("\nTCP energy saving (%s): time to first motion %.3f s after the joint_path_command; driver: %s\n"
                         % (what, first_motion_s, woke[0]))
        return first_motion_s

    def test_1_energy_saving_before_a_run(self):
        p = self.peer
        r = p.enable()
        self.assertTrue(r.success, r.message)
        self.assertEqual(ctl("energy-saving on"), "ok energy-saving on")
        self.assertTrue(self.in_energy_saving(2.0), "robot_status: %s" % p.status)
        t0 = time.time()
        r = p.enable()
        self.assertTrue(r.success, r.message)
        self.assertLess(time.time() - t0, 1.0, "START_TRAJ_MODE answers at once when motion-ready")
        self.assertTrue(self.in_energy_saving(0.5), "robot_enable woke the servos: %s" % p.status)
        first = self.run_path(0.1, "energy saving on before the run")
        self.assertGreater(first, 1.4, "the first motion comes after the 1.5 s wake-up")

    def test_2_energy_saving_during_an_idle_wait(self):
        p = self.peer
        t0 = time.time()
        self.assertTrue(self.in_energy_saving(6.0), "no energy saving after the idle wait: %s" % p.status)
        sys.stderr.write("\nTCP energy saving: entered %.1f s into the idle wait\n" % (time.time() - t0))
        self.run_path(-0.1, "energy saving entered during an idle wait")


if __name__ == "__main__":
    rospy.init_node("e2e_tcp_energy_saving_peer", anonymous=True)
    rostest.rosrun("motomini_dik", "e2e_tcp_energy_saving", TcpEnergySaving, sys.argv)
