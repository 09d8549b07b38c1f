"""An independent whole-arm clearance check for the rostest peers (pure Python, no numpy).

It reads urdf/motomini.urdf itself (ElementTree, its own forward kinematics) and builds the
same five capsules the library's `arm::model` documents: the base column from the origin of
`base_link` up to joint 2's origin, then shoulder (joint 1 -> joint 2 origins), upper arm
(joint 2 -> 3), forearm (joint 3 -> 4, the wrist centre) and wrist + tool (joint 4 -> tool0),
in the frame `base`. Clearance of a capsule to a sphere: distance from the sphere's centre to
the capsule's axis segment minus both radii. Nothing here is shared with the Rust code: it is
what the test trusts to say the arm stayed clear.
"""
import math
import os
import xml.etree.ElementTree as ET

URDF = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "urdf", "motomini.urdf")
LINK_NAMES = ["base_column", "shoulder", "upper_arm", "forearm", "wrist_tool"]
# The scene's defaults (core/src/arm/scene.rs ArmParams): column, shoulder, upper arm, forearm, wrist+tool.
DEFAULT_RADII_M = [0.055, 0.035, 0.025, 0.02, 0.005]


def _matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def _transform(xyz, rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    # R = Rz(y) Ry(p) Rx(r) (URDF fixed-axis roll, pitch, yaw)
    return [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, xyz[0]],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr, xyz[1]],
        [-sp, cp * sr, cp * cr, xyz[2]],
        [0.0, 0.0, 0.0, 1.0],
    ]


def _rotation_about(axis, angle):
    x, y, z = axis
    n = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / n, y / n, z / n
    c, s, t = math.cos(angle), math.sin(angle), 1.0 - math.cos(angle)
    return [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0.0],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0.0],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]


def _floats(text, default):
    return [float(v) for v in text.split()] if text else default


def _inverse_rigid(t):
    r = [[t[j][i] for j in range(3)] for i in range(3)]
    p = [-sum(r[i][k] * t[k][3] for k in range(3)) for i in range(3)]
    return [r[0] + [p[0]], r[1] + [p[1]], r[2] + [p[2]], [0.0, 0.0, 0.0, 1.0]]


class Arm:
    """Forward kinematics base -> tool0 and the capsules, from the URDF file."""

    def __init__(self, urdf=URDF, radii_m=None):
        root = ET.parse(urdf).getroot()
        joints = {}
        for j in root.findall("joint"):
            origin = j.find("origin")
            axis = j.find("axis")
            joints[j.find("child").get("link")] = {
                "name": j.get("name"),
                "type": j.get("type"),
                "parent": j.find("parent").get("link"),
                "T": _transform(_floats(origin.get("xyz") if origin is not None else None, [0.0] * 3),
                                _floats(origin.get("rpy") if origin is not None else None, [0.0] * 3)),
                "axis": _floats(axis.get("xyz") if axis is not None else None, [1.0, 0.0, 0.0]),
            }
        # Chain base_link -> tool0 (walk up from tool0).
        chain, link = [], "tool0"
        while link in joints:
            chain.append(joints[link])
            link = joints[link]["parent"]
        self.chain = list(reversed(chain))
        self.root = link  # base_link
        # T_base_baselink: `base` is a fixed child of base_link.
        self.base_from_root = _inverse_rigid(joints["base"]["T"]) if "base" in joints else [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]
        self.radii_m = list(radii_m or DEFAULT_RADII_M)
        self.joint_names = [j["name"] for j in self.chain if j["type"] == "revolute"]

    def points(self, q):
        """[foot, o1, o2, o3, o4, tool0] in `base` (m)."""
        t = self.base_from_root
        foot = [t[0][3], t[1][3], t[2][3]]
        origins, k = [], 0
        for j in self.chain:
            t = _matmul(t, j["T"])
            if j["type"] == "revolute":
                origins.append([t[0][3], t[1][3], t[2][3]])
                t = _matmul(t, _rotation_about(j["axis"], q[k]))
                k += 1
        tool = [t[0][3], t[1][3], t[2][3]]
        return [foot, origins[0], origins[1], origins[2], origins[3], tool]

    def capsules(self, q):
        e = self.points(q)
        return [(e[0], e[2]), (e[1], e[2]), (e[2], e[3]), (e[3], e[4]), (e[4], e[5])]

    def clearance(self, q, spheres):
        """(smallest clearance m, link name, sphere index) of every capsule to every sphere
        [(centre [x, y, z], radius)]; (inf, '', -1) without spheres."""
        best = (float("inf"), "", -1)
        for k, (a, b) in enumerate(self.capsules(q)):
            ab = [b[i] - a[i] for i in range(3)]
            len2 = sum(v * v for v in ab)
            for s, (c, r) in enumerate(spheres):
                t = 0.0 if len2 == 0.0 else max(0.0, min(1.0, sum((c[i] - a[i]) * ab[i] for i in range(3)) / len2))
                d = math.sqrt(sum((a[i] + t * ab[i] - c[i]) ** 2 for i in range(3))) - r - self.radii_m[k]
                if d < best[0]:
                    best = (d, LINK_NAMES[k], s)
        return best

    def tool(self, q):
        return self.points(q)[5]


if __name__ == "__main__":
    arm = Arm()
    print(arm.joint_names, arm.points([0.0] * 6))
