"""Writes a small ROS 2 bag the way the ZED2 wrapper and `ros2 bag record -s mcap` would,
with PyPI mcap-ros2-support: ZED2 topic names, bgra8 RGB, 32FC1 (or 16UC1) depth,
camera_info, odometry. The definitions below are typed from the ROS 2 interfaces, not
taken from garvey, so reading this bag checks garvey against an independent writer.

usage: write_zed_bag.py OUT.mcap [--frames N] [--old-names] [--depth 32FC1|16UC1] [--truncate]"""

import argparse
import struct

from mcap_ros2.writer import Writer

SEP = "=" * 80 + "\n"
TIME = "int32 sec\nuint32 nanosec\n"
HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
IMAGE = ("std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n"
         "uint8 is_bigendian\nuint32 step\nuint8[] data\n"
         + SEP + "MSG: std_msgs/Header\n" + HEADER + SEP + "MSG: builtin_interfaces/Time\n" + TIME)
ROI = "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"
CAMERA_INFO = ("std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
               "float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n"
               "uint32 binning_y\nRegionOfInterest roi\n"
               + SEP + "MSG: std_msgs/Header\n" + HEADER + SEP + "MSG: builtin_interfaces/Time\n" + TIME
               + SEP + "MSG: sensor_msgs/RegionOfInterest\n" + ROI)
ODOM = ("std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
        "geometry_msgs/TwistWithCovariance twist\n"
        + SEP + "MSG: std_msgs/Header\n" + HEADER + SEP + "MSG: builtin_interfaces/Time\n" + TIME
        + SEP + "MSG: geometry_msgs/PoseWithCovariance\nPose pose\nfloat64[36] covariance\n"
        + SEP + "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n"
        + SEP + "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
        + SEP + "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
        + SEP + "MSG: geometry_msgs/TwistWithCovariance\nTwist twist\nfloat64[36] covariance\n"
        + SEP + "MSG: geometry_msgs/Twist\nVector3 linear\nVector3 angular\n"
        + SEP + "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n")

ap = argparse.ArgumentParser()
ap.add_argument("out")
ap.add_argument("--frames", type=int, default=30)
ap.add_argument("--width", type=int, default=64)
ap.add_argument("--height", type=int, default=48)
ap.add_argument("--old-names", action="store_true")
ap.add_argument("--depth", default="32FC1", choices=["32FC1", "16UC1", "mono16"])
args = ap.parse_args()

z = "/zed/zed_node"
rgb_topic = f"{z}/rgb/image_rect_color" if args.old_names else f"{z}/rgb/color/rect/image"
info_topic = f"{z}/rgb/camera_info" if args.old_names else f"{z}/rgb/color/rect/camera_info"
w, h = args.width, args.height
fx = w * 0.5 / 1.428
k = [fx, 0.0, (w - 1) / 2, 0.0, fx, (h - 1) / 2, 0.0, 0.0, 1.0]
with open(args.out, "wb") as f:
    wr = Writer(f)
    s_img = wr.register_msgdef("sensor_msgs/msg/Image", IMAGE)
    s_info = wr.register_msgdef("sensor_msgs/msg/CameraInfo", CAMERA_INFO)
    s_odom = wr.register_msgdef("nav_msgs/msg/Odometry", ODOM)
    t0 = 1_700_000_000_000_000_000
    for i in range(args.frames):
        ns = t0 + int(i * 1e9 / 15)
        stamp = {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}
        hdr = {"stamp": stamp, "frame_id": "zed_left_camera_optical_frame"}
        wr.write_message(info_topic, s_info, {
            "header": hdr, "height": h, "width": w, "distortion_model": "plumb_bob",
            "d": [0.0] * 5, "k": k, "r": [1, 0, 0, 0, 1, 0, 0, 0, 1],
            "p": k[:3] + [0.0] + k[3:6] + [0.0] + k[6:] + [0.0], "binning_x": 0, "binning_y": 0,
            "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False}},
            log_time=ns)
        wr.write_message(rgb_topic, s_img, {
            "header": hdr, "height": h, "width": w, "encoding": "bgra8", "is_bigendian": 0,
            "step": w * 4, "data": bytes([30, 60, 90, 255]) * (w * h)}, log_time=ns)
        if args.depth == "32FC1":
            data, step = struct.pack("<f", 1.25) * (w * h), w * 4
        else:
            data, step = struct.pack("<H", 1250) * (w * h), w * 2
        wr.write_message(f"{z}/depth/depth_registered", s_img, {
            "header": hdr, "height": h, "width": w, "encoding": args.depth, "is_bigendian": 0,
            "step": step, "data": data}, log_time=ns)
        wr.write_message("/odom", s_odom, {
            "header": {"stamp": stamp, "frame_id": "odom"}, "child_frame_id": "base_link",
            "pose": {"pose": {"position": {"x": 0.05 * i, "y": 0.0, "z": 0.0},
                              "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                     "covariance": [0.0] * 36},
            "twist": {"twist": {"linear": {"x": 0.0, "y": 0.0, "z": 0.0},
                                "angular": {"x": 0.0, "y": 0.0, "z": 0.0}},
                      "covariance": [0.0] * 36}}, log_time=ns)
    wr.finish()
