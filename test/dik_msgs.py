"""Python classes for the project's own messages (msg/motomini_dik), for the rospy test peers.

Debian has no catkin build of this package, so, like motoros_msgs.py does for the vendored
MotoROS packages, this runs genpy's generator on msg/motomini_dik into a temporary folder and
puts it first on sys.path: `import dik_msgs` then `from motomini_dik.msg import TrackingStatus`.
The classes carry genpy's md5sums, so subscribing proves the Rust definitions on the wire.
"""
import atexit
import os
import shutil
import sys
import tempfile

from genpy.generate_initpy import write_modules
from genpy.generator import MsgGenerator

HERE = os.path.dirname(os.path.abspath(__file__))
MSG_ROOT = os.path.join(os.path.dirname(HERE), "msg")
PKG = "motomini_dik"


def generate(outdir):
    search_path = {PKG: [os.path.join(MSG_ROOT, PKG, "msg")]}
    for pkg in sorted(os.listdir("/usr/share")):
        d = os.path.join("/usr/share", pkg, "msg")
        if os.path.isdir(d):
            search_path.setdefault(pkg, [d])
    src = os.path.join(MSG_ROOT, PKG, "msg")
    files = sorted(os.path.join(src, f) for f in os.listdir(src) if f.endswith(".msg"))
    out = os.path.join(outdir, PKG, "msg")
    os.makedirs(out, exist_ok=True)
    if MsgGenerator().generate_messages(PKG, files, out, search_path) != 0:
        raise RuntimeError("genpy failed on %s/msg" % PKG)
    write_modules(out)
    open(os.path.join(outdir, PKG, "__init__.py"), "w").close()


_outdir = tempfile.mkdtemp(prefix="dik_msgs_")
atexit.register(shutil.rmtree, _outdir, True)
generate(_outdir)
sys.path.insert(0, _outdir)
