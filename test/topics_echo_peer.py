#!/usr/bin/env python3
"""rostest peer: every topic the pipeline publishes can be read with the stock tools, as a user
would run them: `scripts/ros rostopic echo -n 1 TOPIC` (Debian's rostopic, the message classes
scripts/ros puts on PYTHONPATH) prints a message of each topic published while the mock runs
the paper path (motomini_mock.launch), /tf and the driver's MotoROS topics included. Topics
that carry only events (a refusal, an action result, ...) and sent none during the run are
checked by loading their class the way rostopic does (roslib.message.get_message_class, through
scripts/ros): "Cannot load message class" is what a user saw before.

The topic list comes from the master (every topic with a publisher other than this peer), and
must hold at least EXPECTED, so a run that publishes nothing cannot pass. Meanwhile
scripts/live_plot (the live plot that replaces rqt_plot) samples the tracking error headless.
"""
import os
import subprocess
import sys
import time
import unittest
from concurrent.futures import ThreadPoolExecutor

import rosgraph
import rospy
import rostest

PKG = "motomini_dik"
HERE = os.path.dirname(os.path.abspath(__file__))
ROS = os.path.join(os.path.dirname(HERE), "scripts", "ros")
# Published during a paper run on the mock (the nodes, robot_state_publisher's /tf).
EXPECTED = {
    "/joint_states", "/feedback_states", "/robot_status", "/joint_command", "/reference",
    "/tf", "/smooth_trajectory_generation/tracking_error", "/smooth_trajectory_generation/status",
    "/smooth_trajectory_generation/desired_pose", "/smooth_trajectory_generation/actual_pose",
    "/joint_trajectory_action/status",
}
# Topics that carry events only: they may stay silent during a run without a fault.
EVENTS = ("motion_refused", "command_result", "joint_trajectory_action/result",
          "joint_trajectory_action/feedback", "joint_path_command", "/rosout", "/rosout_agg", "obstacles")
ECHO_TIMEOUT_S = 25.0


def run(cmd, timeout):
    """(exit status or None on timeout, stdout+stderr)."""
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=timeout)
        return p.returncode, p.stdout.decode(errors="replace")
    except subprocess.TimeoutExpired as e:
        return None, (e.stdout or b"").decode(errors="replace")


TRACKING_ERROR = "/smooth_trajectory_generation/tracking_error"


def is_event(topic):
    return any(topic.endswith(e) for e in EVENTS)


class TopicsEchoTest(unittest.TestCase):
    def test_every_published_topic_echoes(self):
        rospy.init_node("topics_echo_peer", anonymous=True)
        me = rospy.get_name()
        master = rosgraph.Master(me)
        png = os.path.join(os.environ.get("ROS_HOME", "/tmp"), "topics_echo_live_plot.png")
        live_plot = [os.path.join(os.path.dirname(HERE), "scripts", "live_plot"),
                     TRACKING_ERROR + "/position_norm_m", "--duration", "4", "--save", png]
        pool = ThreadPoolExecutor(max_workers=8)
        plotted = None
        deadline = time.time() + 300  # the wrappers may be rebuilding the nodes
        while time.time() < deadline:
            pubs, _, _ = master.getSystemState()
            topics = {t for t, nodes in pubs if any(n != me for n in nodes)}
            # The plot starts as soon as the tracking error is published: it is published only
            # while the arm tracks, and its sampling must not wait for the echoes below.
            if plotted is None and TRACKING_ERROR in topics:
                plotted = pool.submit(run, live_plot, 60)
            if EXPECTED <= topics:
                break
            time.sleep(0.2)
        missing = EXPECTED - topics
        self.assertFalse(missing, "never published: %s" % sorted(missing))
        time.sleep(2.0)  # the event topics of the start (command_result, ...) appear too
        pubs, _, _ = master.getSystemState()
        topics = sorted({t for t, nodes in pubs if any(n != me for n in nodes)})
        types = dict(master.getTopicTypes())

        def echo(topic):
            code, out = run([ROS, "rostopic", "echo", "-n", "1", "--noarr", topic], ECHO_TIMEOUT_S)
            return topic, code, out

        # The tracking node's topics first: they carry messages only while the arm tracks.
        topics.sort(key=lambda t: (not t.startswith("/smooth_trajectory_generation/"), t))
        with pool:
            results = list(pool.map(echo, topics))
        # scripts/live_plot (rqt_plot's replacement) sampled the tracking error headless.
        code, out = plotted.result()
        self.assertEqual(code, 0, out)
        self.assertRegex(out, r"position_norm_m: [1-9][0-9]* samples", out)
        self.assertTrue(os.path.getsize(png) > 0)
        failures = []
        echoed = []
        for topic, code, out in results:
            if "Cannot load message class" in out or "ERROR" in out:
                failures.append("%s (%s): %s" % (topic, types.get(topic), out.strip()[-300:]))
            elif code == 0 and "---" in out:
                echoed.append(topic)
            elif is_event(topic):
                # Silent: its class must load as rostopic loads it.
                code2, out2 = run([ROS, "python3", "-c",
                                   "import sys, roslib.message as m; sys.exit(0 if m.get_message_class(%r) else 1)"
                                   % types.get(topic)], 60)
                if code2 != 0:
                    failures.append("%s (%s): class does not load: %s" % (topic, types.get(topic), out2.strip()))
            else:
                failures.append("%s (%s): no message in %.0f s (exit %s): %s"
                                % (topic, types.get(topic), ECHO_TIMEOUT_S, code, out.strip()[-300:]))
        rospy.loginfo("echoed %d topics: %s", len(echoed), ", ".join(echoed))
        print("echoed %d of %d topics: %s" % (len(echoed), len(topics), ", ".join(echoed)))
        self.assertFalse(failures, "\n".join(failures))
        self.assertTrue(EXPECTED <= set(echoed), "not echoed: %s" % sorted(EXPECTED - set(echoed)))


if __name__ == "__main__":
    rostest.rosrun(PKG, "topics_echo_peer", TopicsEchoTest, sys.argv)
