"""Decodes an MCAP file with PyPI mcap + mcap-ros2-support (the third-party reader) and
prints one JSON line: per topic the schema name, encodings, message count, and a few
decoded fields of the last message, so a Rust test can compare them with what it wrote."""

import json
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

summary = {}
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    header_profile = reader.get_header().profile
    for schema, channel, message in reader.iter_messages():
        t = summary.setdefault(channel.topic, {
            "schema": schema.name if schema else None,
            "schema_encoding": schema.encoding if schema else None,
            "message_encoding": channel.message_encoding,
            "count": 0,
        })
        t["count"] += 1
    f.seek(0)
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    cdr_topics = [t for t, v in summary.items() if v["message_encoding"] == "cdr"]
    for schema, channel, message, decoded in reader.iter_decoded_messages(topics=cdr_topics):
        t = summary[channel.topic]
        name = schema.name
        if name == "sensor_msgs/msg/Image":
            t["last"] = {"encoding": decoded.encoding, "width": decoded.width, "height": decoded.height,
                         "step": decoded.step, "bytes": len(decoded.data), "frame_id": decoded.header.frame_id}
        elif name == "sensor_msgs/msg/CameraInfo":
            t["last"] = {"fx": decoded.k[0], "cy": decoded.k[5], "width": decoded.width}
        elif name == "geometry_msgs/msg/Twist":
            t["last"] = {"linear_x": decoded.linear.x, "angular_z": decoded.angular.z}
        elif name == "nav_msgs/msg/Odometry":
            p = decoded.pose.pose
            t["last"] = {"x": p.position.x, "y": p.position.y, "qz": p.orientation.z, "qw": p.orientation.w,
                         "child": decoded.child_frame_id, "cov_len": len(decoded.pose.covariance)}
        elif name == "tf2_msgs/msg/TFMessage":
            t["last"] = {"children": [tr.child_frame_id for tr in decoded.transforms]}
        elif name == "visualization_msgs/msg/MarkerArray":
            t["last"] = {"markers": len(decoded.markers),
                         "types": [m.type for m in decoded.markers],
                         "texts": [m.text for m in decoded.markers if m.text]}
        elif name == "foxglove_msgs/msg/SceneUpdate":
            t["last"] = {"entities": len(decoded.entities),
                         "ids": [e.id for e in decoded.entities],
                         "deletion_types": [d.type for d in decoded.deletions]}
print(json.dumps({"profile": header_profile, "topics": summary}))
