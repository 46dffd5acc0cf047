"""A ZED2-like camera and a wheelchair base, played by Eclipse Cyclone DDS (PyPI cyclonedds).

Publishes RGB (bgra8), depth (32FC1), camera_info and odometry with ROS 2 type names at
--rate Hz for --publish-s seconds, listening to cmd_vel all along; then falls silent and
keeps listening for --silent-s seconds. Prints one JSON line: what it sent and every
cmd_vel it received, with receive times relative to the moment it fell silent.

Faults on request, at seconds after publishing starts: --flood-from/--flood-until publish
--flood-x times as often; --estop-at/--estop-release-at send /garvey/estop true/false;
--nan-odom-at sends odometry with a NaN pose for 0.3 s. Their wall-clock (epoch) times are
in the JSON, and every cmd_vel carries its source timestamp ("src", epoch seconds, stamped
by the publisher), so the caller can measure latencies and accelerations on garvey's clock.

Loopback only: the caller sets CYCLONEDDS_URI (no multicast, peer 127.0.0.1).
"""

import argparse
import json
import sys
import time
from dataclasses import dataclass, field

from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int8, int32, sequence, uint8, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


def _serialize_bytes_in_one_copy():
    """cyclonedds packs a `sequence[uint8]` element by element (~440 ms for one 640x480
    bgra8 image); a `bytes` value is the same CDR written in one copy (~6 ms). Declaring the
    field as `bytes` instead breaks the XTypes type object, so patch the writer."""
    from cyclonedds.idl import _machinery

    machine = _machinery.PlainCdrV2SequenceOfPrimitiveMachine
    generic = machine.serialize

    def serialize(self, buffer, value, *args, **kwargs):
        if self.code == "B" and isinstance(value, (bytes, bytearray)):
            buffer.align(4)
            buffer.write("I", 4, len(value))
            buffer.write_bytes(value)
            return
        generic(self, buffer, value, *args, **kwargs)

    machine.serialize = serialize


_serialize_bytes_in_one_copy()


@dataclass
class Image(IdlStruct, typename="sensor_msgs::msg::dds_::Image_"):
    header: Header
    height: uint32
    width: uint32
    encoding: str
    is_bigendian: uint8
    step: uint32
    data: sequence[uint8]


@dataclass
class RegionOfInterest(IdlStruct, typename="sensor_msgs::msg::dds_::RegionOfInterest_"):
    x_offset: uint32
    y_offset: uint32
    height: uint32
    width: uint32
    do_rectify: bool


@dataclass
class CameraInfo(IdlStruct, typename="sensor_msgs::msg::dds_::CameraInfo_"):
    header: Header
    height: uint32
    width: uint32
    distortion_model: str
    d: sequence[float64]
    k: array[float64, 9]
    r: array[float64, 9]
    p: array[float64, 12]
    binning_x: uint32
    binning_y: uint32
    roi: RegionOfInterest


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose
    covariance: array[float64, 36]


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist
    covariance: array[float64, 36]


@dataclass
class MapMetaData(IdlStruct, typename="nav_msgs::msg::dds_::MapMetaData_"):
    map_load_time: Time
    resolution: float32
    width: uint32
    height: uint32
    origin: Pose


@dataclass
class OccupancyGrid(IdlStruct, typename="nav_msgs::msg::dds_::OccupancyGrid_"):
    header: Header
    info: MapMetaData
    data: sequence[int8]


@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3
    rotation: Quaternion


@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header
    child_frame_id: str
    transform: Transform


@dataclass
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: sequence[TransformStamped]


def two_rooms_map(stamp, rooms=2):
    """garvey_core::testing::two_rooms as map_server would publish it: an 8 x 4 m floor at
    5 cm, two 4 x 4 m rooms, walls all round, a 0.9 m doorway between them. With
    `rooms=3`, the map as it grew: a third room east of them, through a doorway at x = 8."""
    w, h, res, ox, oy = 88 + 80 * (rooms - 1), 88, 0.05, -0.2, -0.2
    east = 4.0 * rooms
    data = []
    for y in range(h):
        for x in range(w):
            px, py = ox + (x + 0.5) * res, oy + (y + 0.5) * res
            outer = px < 0.0 or py < 0.0 or px > east or py > 4.0
            mid = any(abs(px - wx) < 0.05 for wx in (4.0, 8.0)[:rooms - 1]) and not (1.5 <= py < 2.4)
            data.append(100 if outer or mid else 0)
    info = MapMetaData(stamp, res, w, h, Pose(Point(ox, oy, 0.0), Quaternion(0, 0, 0, 1)))
    return OccupancyGrid(Header(stamp, "map"), info, data)


@dataclass
class Bool(IdlStruct, typename="std_msgs::msg::dds_::Bool_"):
    data: bool


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--domain", type=int, default=0)
    ap.add_argument("--rate", type=float, default=15.0)
    ap.add_argument("--width", type=int, default=64)
    ap.add_argument("--height", type=int, default=48)
    ap.add_argument("--publish-s", type=float, default=4.0)
    ap.add_argument("--silent-s", type=float, default=1.5)
    ap.add_argument("--prefix", default="/zed/zed_node")
    ap.add_argument("--old-names", action="store_true", help="pre-5.1 ZED topic names")
    ap.add_argument("--match-timeout-s", type=float, default=10.0)
    ap.add_argument("--bad-every", type=int, default=0, help="every n-th RGB gets a wrong encoding")
    ap.add_argument("--frames", default=None,
                    help="folder of rgb_N.bgra and depth_N.f32 frames (width x height) to send in turn, "
                         "instead of one flat colour at 2 m")
    ap.add_argument("--flood-from", type=float, default=None)
    ap.add_argument("--flood-until", type=float, default=None)
    ap.add_argument("--flood-x", type=float, default=10.0)
    ap.add_argument("--estop-at", type=float, default=None)
    ap.add_argument("--estop-release-at", type=float, default=None)
    ap.add_argument("--nan-odom-at", type=float, default=None)
    ap.add_argument("--odom-jump-at", type=float, default=None, help="odometry jumps 5 m from then on")
    ap.add_argument("--clock-back-at", type=float, default=None, help="stamps go 10 s back from then on")
    ap.add_argument("--oversized-image-at", type=float, default=None,
                    help="one RGB image that claims 100000 x 100000 pixels")
    ap.add_argument("--map", action="store_true",
                    help="publish a two-room /map once, transient-local, as map_server does")
    ap.add_argument("--map-update-at", type=float, default=None,
                    help="publish the map grown by a third room then (slam_toolbox republishing)")
    ap.add_argument("--tf", action="store_true",
                    help="publish /tf map -> odom -> base_link beside the odometry")
    args = ap.parse_args()

    dp = DomainParticipant(args.domain)
    qos = Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.History.KeepLast(10),
        Policy.Durability.Volatile,
    )
    rgb_name = "rgb/image_rect_color" if args.old_names else "rgb/color/rect/image"
    info_name = "rgb/camera_info" if args.old_names else "rgb/color/rect/camera_info"
    p = "rt" + args.prefix
    w_rgb = DataWriter(dp, Topic(dp, f"{p}/{rgb_name}", Image), qos=qos)
    w_depth = DataWriter(dp, Topic(dp, f"{p}/depth/depth_registered", Image), qos=qos)
    w_info = DataWriter(dp, Topic(dp, f"{p}/{info_name}", CameraInfo), qos=qos)
    w_odom = DataWriter(dp, Topic(dp, "rt/odom", Odometry), qos=qos)
    r_cmd = DataReader(dp, Topic(dp, "rt/cmd_vel", Twist), qos=qos)
    w_estop = DataWriter(dp, Topic(dp, "rt/garvey/estop", Bool), qos=qos)
    w_tf = DataWriter(dp, Topic(dp, "rt/tf", TFMessage), qos=qos) if args.tf else None
    if args.map:
        map_qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1),
                      Policy.Durability.TransientLocal)
        w_map = DataWriter(dp, Topic(dp, "rt/map", OccupancyGrid), qos=map_qos)
        now = time.time()
        # Before garvey has matched: transient-local must deliver it anyway.
        w_map.write(two_rooms_map(Time(sec=int(now), nanosec=int((now % 1) * 1e9))))

    w, h = args.width, args.height
    fx = w * 0.5 / 1.428  # about 110 degrees horizontal field of view
    k = [fx, 0.0, (w - 1) / 2, 0.0, fx, (h - 1) / 2, 0.0, 0.0, 1.0]
    import struct

    frames = [(bytes([40, 80, 160, 255]) * (w * h), struct.pack("<f", 2.0) * (w * h))]
    if args.frames:
        import pathlib

        folder = pathlib.Path(args.frames)
        frames = []
        while (folder / f"rgb_{len(frames)}.bgra").exists():
            i = len(frames)
            rgb, depth = (folder / f"rgb_{i}.bgra").read_bytes(), (folder / f"depth_{i}.f32").read_bytes()
            if len(rgb) != w * h * 4 or len(depth) != w * h * 4:
                sys.exit(f"{folder}: frame {i} is not {w}x{h} bgra8 and 32FC1")
            frames.append((rgb, depth))
        if not frames:
            sys.exit(f"{folder}: no rgb_0.bgra")
    received = []
    sent = 0

    def take(now_ref):
        for s in r_cmd.take(N=100):
            if not hasattr(s, "linear"):
                continue  # an InvalidSample: a writer went away (garvey's I/O thread died)
            src_ns = getattr(getattr(s, "sample_info", None), "source_timestamp", 0) or 0
            src = src_ns / 1e9 if src_ns > 0 else time.time()
            received.append({"t": time.monotonic() - now_ref, "src": src,
                             "linear": s.linear.x, "angular": s.angular.z})

    # Start once garvey's readers have matched, so no frame is lost to discovery.
    wait_until = time.monotonic() + args.match_timeout_s
    matched = False
    while time.monotonic() < wait_until:
        try:
            matched = all(len(wr.get_matched_subscriptions()) > 0 for wr in (w_rgb, w_depth, w_info, w_odom))
        except Exception:
            matched = True  # older bindings: fall back to publishing at once
        if matched:
            break
        time.sleep(0.02)
    time.sleep(0.2)  # let the reliable writers learn the reader's locators

    start = time.monotonic()
    start_epoch = time.time()
    period = 1.0 / args.rate
    next_t = start
    end_publish = start + args.publish_s
    faults = {}

    def due(name, at):
        """True once, the first time `at` seconds have passed (and `at` is set)."""
        if at is None or name in faults or time.monotonic() - start < at:
            return False
        faults[name] = time.time()
        return True

    while time.monotonic() < end_publish:
        elapsed = time.monotonic() - start
        if due("estop", args.estop_at):
            w_estop.write(Bool(True))
        if due("estop_release", args.estop_release_at):
            w_estop.write(Bool(False))
        if args.map and due("map_update", args.map_update_at):
            now = time.time()
            w_map.write(two_rooms_map(Time(sec=int(now), nanosec=int((now % 1) * 1e9)), rooms=3))
        flooding = (args.flood_from is not None and args.flood_from <= elapsed
                    and (args.flood_until is None or elapsed < args.flood_until))
        nan_odom = args.nan_odom_at is not None and args.nan_odom_at <= elapsed < args.nan_odom_at + 0.3
        if nan_odom:
            faults.setdefault("nan_odom", time.time())
        due("odom_jump", args.odom_jump_at)
        due("clock_back", args.clock_back_at)
        jump = 5.0 if "odom_jump" in faults else 0.0
        now = time.time() - (10.0 if "clock_back" in faults else 0.0)
        stamp = Time(sec=int(now), nanosec=int((now % 1) * 1e9))
        hdr = Header(stamp=stamp, frame_id="zed_left_camera_optical_frame")
        enc = "bgra8"
        if args.bad_every and sent % args.bad_every == args.bad_every - 1:
            enc = "yuv422"
        w_info.write(CameraInfo(hdr, h, w, "plumb_bob", [0.0] * 5, k, [1, 0, 0, 0, 1, 0, 0, 0, 1],
                                k[:3] + [0.0] + k[3:6] + [0.0] + k[6:] + [0.0], 0, 0,
                                RegionOfInterest(0, 0, 0, 0, False)))
        bgra, depth = frames[sent % len(frames)]
        if due("oversized_image", args.oversized_image_at):
            w_rgb.write(Image(hdr, 100000, 100000, "bgra8", 0, 400000, bgra))
        w_rgb.write(Image(hdr, h, w, enc, 0, w * 4, bgra))
        w_depth.write(Image(hdr, h, w, "32FC1", 0, w * 4, depth))
        odom_hdr = Header(stamp=stamp, frame_id="odom")
        w_odom.write(Odometry(odom_hdr, "base_link",
                              PoseWithCovariance(Pose(Point(float("nan") if nan_odom else jump + 0.1 * sent / args.rate, 0, 0),
                                                      Quaternion(0, 0, 0, 1)), [0.0] * 36),
                              TwistWithCovariance(Twist(Vector3(0, 0, 0), Vector3(0, 0, 0)), [0.0] * 36)))
        if w_tf is not None:
            # The odometry frame starts 1 m into the map's left room.
            identity = Transform(Vector3(1.0, 1.0, 0), Quaternion(0, 0, 0, 1))
            base = Transform(Vector3(0.1 * sent / args.rate, 0, 0), Quaternion(0, 0, 0, 1))
            w_tf.write(TFMessage([TransformStamped(Header(stamp, "map"), "odom", identity),
                                  TransformStamped(Header(stamp, "odom"), "base_link", base)]))
        sent += 1
        take(end_publish)
        next_t += period / args.flood_x if flooding else period
        time.sleep(max(0.0, next_t - time.monotonic()))
    silent_at = time.monotonic()
    while time.monotonic() < silent_at + args.silent_s:
        take(silent_at)
        time.sleep(0.005)
    print(json.dumps({"sent_frames": sent, "matched": matched, "start_epoch": start_epoch,
                      "faults": faults, "cmd_vel": received}))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
