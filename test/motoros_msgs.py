"""Python message classes for every package of msg_packages/, for the rospy test peers.

Debian ships no industrial_msgs, control_msgs or motoman_msgs for Python, and a test runs
without a catkin build of this package's own motomini_dik messages. This module runs
scripts/gen_msg_classes (genpy, the generator catkin uses) into a temporary folder and puts it
first on sys.path, so `from industrial_msgs.msg import RobotStatus` and
`from motomini_dik.msg import TrackingStatus` work, and the classes carry the md5sums genpy
computes: a peer built from them proves on the wire that the Rust nodes' definitions match
what roscpp/rospy nodes expect.

Import it before any of those packages: `import motoros_msgs`.
"""
import atexit
import importlib.machinery
import importlib.util
import os
import shutil
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
_GEN = os.path.join(os.path.dirname(HERE), "scripts", "gen_msg_classes")
_spec = importlib.util.spec_from_loader("gen_msg_classes", importlib.machinery.SourceFileLoader("gen_msg_classes", _GEN))
gen_msg_classes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(gen_msg_classes)
PACKAGES = gen_msg_classes.packages()

_outdir = tempfile.mkdtemp(prefix="motoros_msgs_")
atexit.register(shutil.rmtree, _outdir, True)
if gen_msg_classes.main(["--quiet", _outdir]) != 0:
    raise RuntimeError("scripts/gen_msg_classes failed (see above)")
sys.path.insert(0, _outdir)
