#!/usr/bin/python3
"""Writes test/data/synthetic_run.bag, the fixture of src/bag.rs's tests.

A known run, as record.launch would record it: joint_states at 40 Hz from epoch 100 s
(q = Q0 + W (t - 100.5) for t >= 100.5, Q0 before), a latched Reference (3 points), the
trajectory node's TrackingError with its reference clock started at epoch 100.5 s
(reference_time_s = -1 before) and orientation errors 0.0001 k rad, TrackingStatus codes. The project's message types are
generated from the definitions below (genpy.dynamic), as a bag stores them.
Run with Debian's python3: /usr/bin/python3 test/data/make_synthetic_run_bag.py
"""
import os
import rosbag
import genpy
import genpy.dynamic
from rospy import Time
from sensor_msgs.msg import JointState

REFERENCE_POINT = """float64 time_from_start_s
geometry_msgs/Point position
geometry_msgs/Vector3 velocity
"""
HEADER = "uint32 seq\ntime stamp\nstring frame_id\n"
SEP = "=" * 80 + "\n"
REFERENCE = ("Header header\nstring path_file\nfloat64 period_s\nfloat64 duration_s\n"
             "geometry_msgs/Quaternion orientation\nReferencePoint[] points\n"
             + SEP + "MSG: std_msgs/Header\n" + HEADER
             + SEP + "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
             + SEP + "MSG: motomini_dik/ReferencePoint\n" + REFERENCE_POINT
             + SEP + "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
             + SEP + "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n")
TRACKING_ERROR = ("Header header\ngeometry_msgs/Vector3 position_m\nfloat64 position_norm_m\n"
                  "geometry_msgs/Vector3 orientation_rad\nfloat64 orientation_norm_rad\nfloat64 reference_time_s\n"
                  + SEP + "MSG: std_msgs/Header\n" + HEADER
                  + SEP + "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n")
TRACKING_STATUS = ("int8 NO_WARNING = 0\nint8 DONE=13\nHeader header\nint8 code\nstring message\n"
                   "float64 velocity_scale\nfloat64 min_singular_value\nfloat64 damping\n"
                   "float64 latency_estimate_s\nint8 limiting_joint\n"
                   + SEP + "MSG: std_msgs/Header\n" + HEADER)

types = {}
for name, text in [("motomini_dik/Reference", REFERENCE), ("motomini_dik/TrackingError", TRACKING_ERROR),
                   ("motomini_dik/TrackingStatus", TRACKING_STATUS)]:
    types.update(genpy.dynamic.generate_dynamic(name, text))

NAMES = ["joint_1_s", "joint_2_l", "joint_3_u", "joint_4_r", "joint_5_b", "joint_6_t"]
Q0 = [0.0, 0.2, -0.1, 0.0, -1.2, 0.0]
W = [0.1, -0.05, 0.08, 0.0, 0.1, 0.0]
T0 = 100.5

out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "synthetic_run.bag")
with rosbag.Bag(out, "w") as bag:
    ref = types["motomini_dik/Reference"]()
    ref.header.stamp = Time.from_sec(100.0)
    ref.header.frame_id = "base"
    ref.period_s = 0.025
    ref.duration_s = 0.05
    ref.orientation.w = 1.0
    for k in range(3):
        p = types["motomini_dik/ReferencePoint"]()
        p.time_from_start_s = 0.025 * k
        p.position.x, p.position.y, p.position.z = 0.2 - 0.01 * k, 0.1, 0.015
        ref.points.append(p)
    bag.write("/reference", ref, Time.from_sec(100.0))
    for k in range(120):  # 3 s at 40 Hz
        t = 100.0 + 0.025 * k
        js = JointState()
        js.header.stamp = Time.from_sec(t)
        js.name = NAMES[::-1]  # reversed: the reader must map by name
        q = [q0 + w * max(0.0, t - T0) for q0, w in zip(Q0, W)]
        js.position = q[::-1]
        js.velocity = [0.0] * 6
        bag.write("/joint_states", js, Time.from_sec(t + 0.001))
        err = types["motomini_dik/TrackingError"]()
        err.header.stamp = Time.from_sec(t)
        err.position_norm_m = 0.001 * k
        err.orientation_norm_rad = 0.0001 * k
        err.reference_time_s = t - T0 if t >= T0 else -1.0
        bag.write("/smooth_trajectory_generation/tracking_error", err, Time.from_sec(t + 0.002))
        st = types["motomini_dik/TrackingStatus"]()
        st.header.stamp = Time.from_sec(t)
        st.code = 11 if t < T0 else (0 if k < 110 else 13)
        st.latency_estimate_s = 0.2
        bag.write("/smooth_trajectory_generation/status", st, Time.from_sec(t + 0.002))
print(out)
