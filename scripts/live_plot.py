"""The live plot of scripts/live_plot (see there): rospy subscribers, matplotlib's animation."""
import argparse
import collections
import math
import sys
import threading
import time


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="live_plot", description="live plot of numeric ROS message fields")
    ap.add_argument("fields", nargs="+", metavar="TOPIC/FIELD", help="e.g. /joint_states/position[0]")
    ap.add_argument("--window", type=float, default=20.0, help="seconds shown (default 20)")
    ap.add_argument("--duration", type=float, default=None, help="stop after this many seconds")
    ap.add_argument("--save", metavar="FILE.png", help="no window: write the plot to FILE.png when done")
    ap.add_argument("--wait", type=float, default=10.0, help="seconds to wait for each topic's type (default 10)")
    a = ap.parse_args(argv)
    for name, v in (("--window", a.window), ("--duration", a.duration), ("--wait", a.wait)):
        if v is not None and not (v > 0 and math.isfinite(v)):
            ap.error("%s %s: expected a number of seconds > 0" % (name, v))
    if a.save and not a.save.endswith(".png"):
        ap.error("--save %s: expected a file name ending in .png" % a.save)
    return a


class Series:
    """One TOPIC/FIELD: its subscriber and the (t, value) samples of the last window."""

    def __init__(self, spec, t0, window, wait):
        import rospy
        import rostopic

        self.spec = spec
        self.samples = collections.deque()
        self.error = None
        self.window = window
        self.t0 = t0
        self.lock = threading.Lock()
        deadline = time.monotonic() + wait
        msg_class = None
        while msg_class is None:
            msg_class, self.topic, self.evaluate = rostopic.get_topic_class(spec)
            if msg_class is None:
                if time.monotonic() > deadline:
                    published = [t for t, _ in rospy.get_published_topics()]
                    under = [t for t in published if spec.startswith(t.rstrip("/") + "/")]
                    if under:
                        raise SystemExit("live_plot: %s: %s has no field %s (see rosmsg show of its type)"
                                         % (spec, under[0], spec[len(under[0]):]))
                    raise SystemExit("live_plot: %s: no such topic is published (waited %.0f s; see rostopic list)" % (spec, wait))
                time.sleep(0.2)
        if self.evaluate is None:
            raise SystemExit("live_plot: %s: names the topic %s but no field (e.g. %s/field)" % (spec, self.topic, self.topic))
        self.sub = rospy.Subscriber(self.topic, msg_class, self.on_message)

    def on_message(self, msg):
        try:
            value = self.evaluate(msg)
        except Exception as e:  # a field missing from this message type
            self.error = "%s: %s" % (self.spec, e)
            return
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.error = "%s: the field is %r (%s), not a number" % (self.spec, value, type(value).__name__)
            return
        now = time.monotonic() - self.t0
        with self.lock:
            self.samples.append((now, float(value)))
            while self.samples and self.samples[0][0] < now - self.window:
                self.samples.popleft()

    def data(self):
        with self.lock:
            return [t for t, _ in self.samples], [v for _, v in self.samples]


def main(argv):
    a = parse_args(argv)
    import matplotlib

    if a.save:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import rospy

    rospy.init_node("live_plot", anonymous=True, disable_signals=True)
    t0 = time.monotonic()
    series = [Series(spec, t0, a.window, a.wait) for spec in a.fields]
    fig, ax = plt.subplots()
    lines = [ax.plot([], [], label=s.spec)[0] for s in series]
    ax.set_xlabel("time since start (s)")
    ax.legend(loc="upper left", fontsize="small")
    ax.grid(True)
    stop = threading.Event()

    def refresh():
        for s, line in zip(series, lines):
            if s.error:
                raise SystemExit("live_plot: " + s.error)
            line.set_data(*s.data())
        ax.relim()
        ax.autoscale_view()

    try:
        if a.save:
            end = t0 + (a.duration or float("inf"))
            while time.monotonic() < end and not rospy.is_shutdown() and not stop.is_set():
                time.sleep(0.1)
        else:
            from matplotlib.animation import FuncAnimation

            def update(_frame):
                refresh()
                if a.duration and time.monotonic() - t0 > a.duration:
                    plt.close(fig)
                return lines

            anim = FuncAnimation(fig, update, interval=100, blit=False, cache_frame_data=False)
            plt.show()
            del anim
    except KeyboardInterrupt:
        pass
    refresh()
    rospy.signal_shutdown("done")
    if a.save:
        fig.savefig(a.save)
        counts = ", ".join("%s: %d samples" % (s.spec, len(s.samples)) for s in series)
        print("live_plot: wrote %s (%s)" % (a.save, counts))
        if any(not s.samples for s in series):
            print("live_plot: no sample of %s" % ", ".join(s.spec for s in series if not s.samples), file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
