"""Helpers the rostest peers share (rospy): waiting for a condition, asking whether a node is up."""
import time

import rosnode
import rospy


def wait_for(predicate, timeout, what):
    """The first truthy value of `predicate()` within `timeout` s (polled every 20 ms), or an
    AssertionError naming `what`."""
    end = time.time() + timeout
    while time.time() < end and not rospy.is_shutdown():
        v = predicate()
        if v:
            return v
        time.sleep(0.02)
    raise AssertionError("timed out after %.0f s waiting for %s" % (timeout, what))


def node_alive(name):
    """Whether node `name` answers a ping."""
    try:
        return rosnode.rosnode_ping(name, max_count=1, verbose=False)
    except Exception:
        return False
