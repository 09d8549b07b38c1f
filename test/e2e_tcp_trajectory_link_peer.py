#!/usr/bin/env python3
"""mode:=trajectory notices a lost motion link at once (rostest peer of
test/e2e_tcp_trajectory_link.test): motomini_real.launch mode:=trajectory with the native driver,
its motion port through this peer's recording proxy (127.0.0.1:30244 -> the emulator's 50240, as
in e2e_tcp_link_peer.py). Once the whole-path joint_path_command is accepted and the arm moves,
the proxy cuts the motion connection (both sides closed). Checked: the driver reports the link
fault on motion_refused (result -1 LINK_FAULT) and the trajectory node logs it within 0.5 s of
the cut (before: only at the goal timeout, 15.8 s later), stops the arm ("stopping the arm",
stop_motion answered on the driver's fresh connection, whose first frame is STOP_MOTION), and
exits with a fault; the arm then comes to rest where that STOP_MOTION left it (the emulator's
`stop_rest`: the motion the model had committed when its queue was emptied, within 0.02 mm at
the tool), so nothing queued played after it; the committed motion is printed.
"""
import os
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from e2e_tcp_link_peer import Proxy, assert_rests_at_stop, tool_mm, wait_stop_counted  # noqa: E402
from e2e_tcp_peer import ctl, emulator_q, emulator_state  # noqa: E402

import rospy  # noqa: E402
import rostest  # noqa: E402
from rosgraph_msgs.msg import Log  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from motomini_dik.msg import MotionRefused  # noqa: E402

NODE = "/smooth_trajectory_generation"


class TrajectoryLink(unittest.TestCase):
    def test_a_cut_motion_link_stops_trajectory_mode_at_once(self):
        proxy = Proxy()
        proxy.start()
        logs, results, refused = [], [], []
        rospy.Subscriber("/rosout", Log, lambda m: logs.append((time.time(), m)), queue_size=1000)
        rospy.Subscriber("/motoros_driver/command_result", String, lambda m: results.append((time.time(), m.data)), queue_size=1000)
        rospy.Subscriber("motion_refused", MotionRefused, lambda m: refused.append((time.time(), m)), queue_size=100)
        ctl("status")
        end = time.time() + 120.0
        while time.time() < end and not any("joint_path_command service: ACCEPTED" in r for _, r in results):
            time.sleep(0.05)
        self.assertTrue(any("joint_path_command service: ACCEPTED" in r for _, r in results), "no path accepted: %s" % results[-5:])
        end = time.time() + 10.0
        while time.time() < end and "in_motion=yes" not in ctl("status"):
            time.sleep(0.05)
        time.sleep(1.0)
        stops_before = emulator_state()["stops"]
        t_cut = time.time()
        proxy.cut()

        def node_log(text, level=Log.ERROR):
            return [(t, m.msg) for t, m in logs if m.name == NODE and m.level >= level and text in m.msg and t >= t_cut]
        end = time.time() + 5.0
        while time.time() < end and not node_log("exiting after a fault"):
            time.sleep(0.02)
        noticed = node_log("LINK_FAULT") or node_log("link fault")
        stopping = node_log("stopping the arm")
        exited = node_log("exiting after a fault")
        self.assertTrue(noticed, "the node did not log the link fault: %s" % [m.msg for t, m in logs if m.name == NODE][-5:])
        notice_s = noticed[0][0] - t_cut
        self.assertTrue(stopping and exited, "the node did not stop and exit")
        self.assertTrue(any(m.result == -1 and m.result_name == "LINK_FAULT" and m.request == "joint_path_command point"
                            for t, m in refused if t >= t_cut), "no LINK_FAULT on motion_refused")
        q1 = emulator_q()
        t_seen, _ = wait_stop_counted(stops_before, 2.0)
        self.assertIsNotNone(t_seen, "no STOP_MOTION emptied the emulator's queue after the cut")
        time.sleep(1.0)
        final = assert_rests_at_stop(self)
        moved = tool_mm(q1, final["q"])
        committed = tool_mm(final["stop_at"], final["stop_rest"])
        sys.stderr.write("\ntrajectory mode, motion link cut: noticed after %.3f s, 'stopping the arm' after %.3f s, "
                         "exit after %.3f s; the tool moved %.3f mm after the exit, at rest where the last STOP_MOTION "
                         "left it (%.3f mm committed then); connection 2: %s\n"
                         % (notice_s, stopping[0][0] - t_cut, exited[0][0] - t_cut, moved, committed, proxy.frames(2)[:2]))
        # The driver names a lost link at the latest when a point's reply is overdue (0.5 s,
        # `point_reply_timeout_s`); an EOF is seen at once.
        self.assertLess(notice_s, 0.5)
        self.assertEqual(proxy.frames(2)[0][1], "STOP_MOTION")
        self.assertEqual(final["queue"], "0", "the emulator's queue is not empty: %s" % final)


if __name__ == "__main__":
    rospy.init_node("e2e_tcp_trajectory_link_peer", anonymous=True)
    rostest.rosrun("motomini_dik", "e2e_tcp_trajectory_link", TrajectoryLink, sys.argv)
