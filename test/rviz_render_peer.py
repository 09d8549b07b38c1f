#!/usr/bin/env python3
"""rostest peer of test/rviz_render.test: what RViz renders of the clearance guard's obstacles.

Starts Xvfb (the first free display, `-displayfd`; its framebuffer in a file, `-fbdir`, read
as the screenshot: the same pixels `import -window root` grabs), then, each on a private master,
launch/motomini_mock.launch rviz:=true with LIBGL_ALWAYS_SOFTWARE=1 (config/motomini.rviz's
camera) in two cases:
  scene: scene:=test/data/rviz_scene.yaml (two spheres in view, clear of the paper path) and a
    live SPHERE on `obstacles` away from the path: the picture must hold the scene's red (at
    least MIN_SCENE_PX pixels) and the live obstacle's orange (MIN_LIVE_PX), and the run must
    reach its goal (the live sphere does not halt it);
  none: scene:=none and nothing on `obstacles`: once the actual tool path is drawn, and at least
    as long after the start as the scene case took to show its obstacles, neither colour is
    there (at most NOISE_PX pixels each).
The colours are guard_view's (src/guard_view.rs): scene spheres RGBA (0.84, 0.15, 0.16, 0.55),
live ones (1.0, 0.55, 0.0, 0.55), lit and blended over the dark background; they are told
apart by hue (classify()), which also keeps out the robot's blue and grey, the grid, the
planned path's blue band and the opaque actual tool path (1.0, 0.5, 0.05: brighter than any
translucent orange). Only the 3D view counts (the panels' red and orange status icons do not).
The screenshots are saved in $ROS_HOME/rviz_render/ and named in every failure.

Without RViz (scripts/setup --no-rviz, MOTOMINI_NO_RVIZ=1) the test prints
`ROSTEST SKIPPED: ...`, which scripts/test counts and lists as skipped; RViz missing without
MOTOMINI_NO_RVIZ=1, or Xvfb or numpy missing beside RViz, is a failure.
"""
import os
import select
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import unittest
import xmlrpc.client
import zlib

import rostest

PKG = "motomini_dik"
HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(HERE, "data", "rviz_scene.yaml")
# The live obstacle: a 3 cm sphere beside the arm's reach, in view, 0.15 m from the paper path.
LIVE = "{markers: [{header: {stamp: now, frame_id: base}, ns: live, id: 1, type: 2, action: 0, " \
       "pose: {position: {x: 0.32, y: -0.12, z: 0.03}, orientation: {w: 1.0}}, " \
       "scale: {x: 0.06, y: 0.06, z: 0.06}}]}"
MIN_SCENE_PX = 4000   # both 4 cm spheres (measured about 3200 pixels each: docs/results.md)
MIN_LIVE_PX = 1500    # the 3 cm live sphere (measured about 3200)
NOISE_PX = 20         # what may fall in a class without its obstacle
MIN_BLUE_PX = 3000    # the robot drawn at its pose (its links are white until tf arrives)
BACKGROUND = (48, 48, 48)  # config/motomini.rviz's Background Color
TIMEOUT_S = 60        # from the launch to the obstacles on screen
OUT = os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")), "rviz_render")


def skip_reason():
    """Why the test cannot run here (None: it can); raises when it must run and cannot."""
    if shutil.which("rviz") is None:
        if os.environ.get("MOTOMINI_NO_RVIZ", "0") == "1":
            return "RViz is not installed (MOTOMINI_NO_RVIZ=1, scripts/setup --no-rviz)"
        raise AssertionError("rviz not found, and MOTOMINI_NO_RVIZ is not 1: scripts/setup installs it")
    missing = [n for n in ("Xvfb",) if shutil.which(n) is None]
    try:
        import numpy  # noqa: F401
    except ImportError:
        missing.append("python3-numpy")
    if missing:
        raise AssertionError("RViz is installed but %s missing: scripts/setup installs them" % ", ".join(missing))
    return None


def read_xwd(path):
    """The screen (H x W x 3 uint8, RGB) from Xvfb's -fbdir file (XWD, 24 bits in 32)."""
    import numpy as np
    with open(path, "rb") as f:
        data = f.read()
    h = struct.unpack(">25I", data[:100])
    header_size, width, height, byte_order, bits_per_pixel, bytes_per_line, ncolors = (
        h[0], h[4], h[5], h[7], h[11], h[12], h[19])
    assert bits_per_pixel == 32, "Xvfb framebuffer of %d bits per pixel" % bits_per_pixel
    start = header_size + 12 * ncolors
    px = np.frombuffer(data, np.uint8, bytes_per_line * height, start).reshape(height, bytes_per_line // 4, 4)
    px = px[:, :width]
    return px[:, :, 2::-1] if byte_order == 0 else px[:, :, 1:4]  # LSBFirst: B G R X


def view(rgb):
    """The 3D view: the rows and columns holding at least 50 pixels of the background colour
    (a panel's antialiased text holds a few), None before RViz draws one."""
    import numpy as np
    bg = np.all(rgb == BACKGROUND, axis=2)
    rows, cols = np.flatnonzero(bg.sum(axis=1) >= 50), np.flatnonzero(bg.sum(axis=0) >= 50)
    if len(rows) < 100 or len(cols) < 100:
        return None
    return rgb[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]


def classify(rgb):
    """Pixel counts of the 3D view (all zero before RViz draws one):
    scene: red, R at least 40 above G and B, G and B within 15 (measured: 71-165 R, 31-77 G/B);
    live: orange, G between B and R (G - B at least a third of R - B, 20 below R), B at most
      0.4 R, R at most 215 (a 0.55 alpha over the background; measured 82-185 R, 55-123 G,
      22-48 B); the opaque tool path (R 255) is brighter, and where the planned path's
      translucent blue band lies over it B is half of R;
    path: the opaque actual tool path, R above 230, G 100-160, B below 60;
    blue: the robot's links and the planned band, B 60 above R and above G (the run on screen)."""
    import numpy as np
    v = view(rgb)
    if v is None:
        return {"scene": 0, "live": 0, "path": 0, "blue": 0}
    r, g, b = (v[:, :, i].astype(np.int32) for i in range(3))
    red = (r - np.maximum(g, b) >= 40) & (np.abs(g - b) <= 15)
    orange = (r - b >= 60) & (3 * (g - b) >= r - b) & (g <= r - 20) & (10 * b <= 4 * r) & (r <= 215)
    path = (r >= 230) & (g >= 100) & (g <= 160) & (b <= 60)
    blue = (b - r >= 60) & (b > g)
    return {"scene": int(red.sum()), "live": int(orange.sum()), "path": int(path.sum()), "blue": int(blue.sum())}


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def stop(proc, sig=signal.SIGINT, wait_s=10):
    """Ends a process group this peer started (SIGINT, then SIGKILL)."""
    if proc is None or proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, sig)
        proc.wait(wait_s)
    except (subprocess.TimeoutExpired, ProcessLookupError):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(5)


class Xvfb:
    """Xvfb on the first free display, its screen in a file."""

    def __init__(self):
        self.fbdir = tempfile.mkdtemp(prefix="rviz_render_fb_")
        r, w = os.pipe()
        self.log = open(os.path.join(OUT, "xvfb.log"), "w")
        self.proc = subprocess.Popen(
            ["Xvfb", "-displayfd", str(w), "-screen", "0", "1024x720x24", "-nolisten", "tcp", "-fbdir", self.fbdir],
            pass_fds=(w,), stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True)
        os.close(w)
        number = b""
        end = time.time() + 20
        while not number.endswith(b"\n") and time.time() < end:
            if select.select([r], [], [], 0.5)[0]:
                chunk = os.read(r, 16)
                if not chunk:
                    break
                number += chunk
        os.close(r)
        if not number.strip().isdigit():
            stop(self.proc, signal.SIGTERM)
            raise AssertionError("Xvfb did not start (see %s)" % self.log.name)
        self.display = ":" + number.decode().strip()
        self.screen = os.path.join(self.fbdir, "Xvfb_screen0")

    def grab(self):
        return read_xwd(self.screen)

    def close(self):
        stop(self.proc, signal.SIGTERM)
        self.log.close()
        shutil.rmtree(self.fbdir, ignore_errors=True)


class Run:
    """motomini_mock.launch rviz:=true on a private master, on the Xvfb display."""

    def __init__(self, xvfb, name, scene):
        self.name = name
        self.port = free_port()
        self.env = dict(os.environ, DISPLAY=xvfb.display, LIBGL_ALWAYS_SOFTWARE="1",
                        ROS_MASTER_URI="http://127.0.0.1:%d" % self.port)
        self.log_path = os.path.join(OUT, "%s_launch.log" % name)
        self.log = open(self.log_path, "w")
        self.started = time.time()
        self.launch = subprocess.Popen(
            ["roslaunch", "-p", str(self.port), PKG, "motomini_mock.launch", "rviz:=true", "scene:=" + scene,
             "required:=false"],
            env=self.env, stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True)
        self.publisher = None

    def wait_master(self, timeout_s=30):
        master = xmlrpc.client.ServerProxy(self.env["ROS_MASTER_URI"])
        end = time.time() + timeout_s
        while time.time() < end and self.launch.poll() is None:
            try:
                master.getPid("/rviz_render")
                return
            except OSError:
                time.sleep(0.2)
        raise AssertionError("%s: no master on port %d (see %s)" % (self.name, self.port, self.log_path))

    def publish_live(self):
        """The live obstacle, latched on `obstacles` (rostopic pub -l on this run's master)."""
        self.wait_master()
        self.publisher = subprocess.Popen(
            ["rostopic", "pub", "-l", "/obstacles", "visualization_msgs/MarkerArray", LIVE],
            env=self.env, stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True)

    def log_text(self):
        self.log.flush()
        with open(self.log_path, errors="replace") as f:
            return f.read()

    def close(self):
        stop(self.publisher)
        stop(self.launch, wait_s=20)
        self.log.close()


def save(rgb, name):
    """Writes the screen as OUT/name, a PNG (8-bit RGB, zlib: no imaging library needed)."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    height, width = rgb.shape[:2]
    rows = b"".join(b"\0" + rgb[y].tobytes() for y in range(height))
    path = os.path.join(OUT, name)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(rows, 6)) + chunk(b"IEND", b""))
    return path


class RvizRender(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.reason = skip_reason()
        if cls.reason:
            return
        os.makedirs(OUT, exist_ok=True)
        cls.xvfb = Xvfb()
        sys.stderr.write("\nrviz_render: Xvfb on %s, screenshots in %s\n" % (cls.xvfb.display, OUT))

    @classmethod
    def tearDownClass(cls):
        if not cls.reason:
            cls.xvfb.close()

    def setUp(self):
        if self.reason:
            print("ROSTEST SKIPPED: rviz_render: %s" % self.reason, flush=True)
            sys.stderr.write("\nROSTEST SKIPPED: rviz_render: %s\n" % self.reason)
            self.skipTest(self.reason)

    def poll(self, run, done, what):
        """Screens every 0.5 s until done(counts); the last screen and its counts."""
        while True:
            rgb = self.xvfb.grab()
            counts = classify(rgb)
            if done(counts):
                return rgb, counts
            elapsed = time.time() - run.started
            if run.publisher is not None and run.publisher.poll() is not None:
                self.fail("%s: rostopic pub of the live obstacle ended: see %s" % (run.name, run.log_path))
            if elapsed > TIMEOUT_S or run.launch.poll() is not None:
                png = save(rgb, "%s_timeout.png" % run.name)
                self.fail("%s: %s not on screen %.0f s after the launch (%s; the launch %s): see %s and %s" % (
                    run.name, what, elapsed, counts, "ended" if run.launch.poll() is not None else "runs",
                    png, run.log_path))
            time.sleep(0.5)

    def wait_goal(self, run):
        """Until the trajectory node logs `goal reached` (fails after TIMEOUT_S)."""
        end = time.time() + TIMEOUT_S
        while "goal reached" not in run.log_text() and time.time() < end and run.launch.poll() is None:
            time.sleep(0.5)
        self.assertIn("goal reached", run.log_text(), "%s: the run did not reach its goal (halted?): see %s" % (
            run.name, run.log_path))

    def assert_none(self, rgb, counts, name, run):
        png = save(rgb, name)
        sys.stderr.write("rviz_render: none case %s after %.1f s (%s)\n" % (counts, time.time() - run.started, png))
        self.assertLessEqual(counts["scene"], NOISE_PX, "none: scene red drawn without a scene: %s, see %s" % (counts, png))
        self.assertLessEqual(counts["live"], NOISE_PX, "none: live orange drawn without obstacles: %s, see %s" % (counts, png))

    def test_scene_and_live_obstacle_drawn_none_without(self):
        # scene:= a user scene and a live obstacle: both drawn.
        run = Run(self.xvfb, "scene", SCENE)
        try:
            run.publish_live()
            rgb, counts = self.poll(run, lambda c: c["scene"] >= MIN_SCENE_PX and c["live"] >= MIN_LIVE_PX,
                                    "the scene's red and the live orange")
            shown_after = time.time() - run.started
            png = save(rgb, "scene.png")
            sys.stderr.write("rviz_render: scene case %s after %.1f s (%s)\n" % (counts, shown_after, png))
            # The live sphere is away from the path: the run reaches its goal, not halted.
            self.wait_goal(run)
            rgb = self.xvfb.grab()
            counts, png = classify(rgb), save(rgb, "scene_goal.png")
            sys.stderr.write("rviz_render: scene case at the goal %s (%s)\n" % (counts, png))
            self.assertGreaterEqual(counts["scene"], MIN_SCENE_PX, "scene at the goal: %s, see %s" % (counts, png))
            self.assertGreaterEqual(counts["live"], MIN_LIVE_PX, "scene at the goal: %s, see %s" % (counts, png))
        finally:
            run.close()

        # scene:=none, nothing on obstacles: neither colour, once the robot is on screen and
        # later after the start than the scene case's obstacles were.
        run = Run(self.xvfb, "none", "none")
        try:
            rgb, counts = self.poll(run, lambda c: c["blue"] >= MIN_BLUE_PX and time.time() - run.started > shown_after + 2,
                                    "the robot")
            self.assert_none(rgb, counts, "none.png", run)
            # And at the goal, the whole actual tool path drawn.
            self.wait_goal(run)
            rgb = self.xvfb.grab()
            self.assert_none(rgb, classify(rgb), "none_goal.png", run)
        finally:
            run.close()


if __name__ == "__main__":
    rostest.rosrun(PKG, "rviz_render", RvizRender)
