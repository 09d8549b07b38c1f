"""Python message classes for every package under msg/, for the rospy test peers.

Debian ships no industrial_msgs, control_msgs or motoman_msgs for Python, and there is no
catkin build of this package's own motomini_dik messages. This module runs genpy's own
generator (the one catkin uses) on every msg/<package>/{msg,srv} into a temporary folder and
puts it first on sys.path, so `from industrial_msgs.msg import RobotStatus` and
`from motomini_dik.msg import TrackingStatus` work, and the classes carry the md5sums genpy
computes: a peer built from them proves on the wire that the Rust nodes' definitions match
what roscpp/rospy nodes expect.

Import it before any of those packages: `import motoros_msgs`.
"""
import atexit
import os
import shutil
import sys
import tempfile

from genpy.generate_initpy import write_modules
from genpy.generator import MsgGenerator, SrvGenerator

HERE = os.path.dirname(os.path.abspath(__file__))
MSG_ROOT = os.path.join(os.path.dirname(HERE), "msg")
PACKAGES = sorted(p for p in os.listdir(MSG_ROOT) if os.path.isdir(os.path.join(MSG_ROOT, p)))


def _search_path():
    path = {}
    for root in (MSG_ROOT, "/usr/share"):
        for pkg in sorted(os.listdir(root)):
            d = os.path.join(root, pkg, "msg")
            if os.path.isdir(d) and pkg not in path:
                path[pkg] = [d]
    return path


def generate(outdir):
    """Generates Python modules for every package of msg/ under outdir/<pkg>/{msg,srv}."""
    search_path = _search_path()
    for pkg in PACKAGES:
        for kind, gen in (("msg", MsgGenerator()), ("srv", SrvGenerator())):
            src = os.path.join(MSG_ROOT, pkg, kind)
            if not os.path.isdir(src):
                continue
            files = sorted(os.path.join(src, f) for f in os.listdir(src) if f.endswith("." + kind))
            out = os.path.join(outdir, pkg, kind)
            os.makedirs(out, exist_ok=True)
            if gen.generate_messages(pkg, files, out, search_path) != 0:
                raise RuntimeError("genpy failed on %s/%s" % (pkg, kind))
            write_modules(out)
        open(os.path.join(outdir, pkg, "__init__.py"), "w").close()


_outdir = tempfile.mkdtemp(prefix="motoros_msgs_")
atexit.register(shutil.rmtree, _outdir, True)
generate(_outdir)
sys.path.insert(0, _outdir)
