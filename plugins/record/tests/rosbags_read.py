"""Reads an MCAP file with PyPI `rosbags` (an independent reader that takes the `ros2`
profile at its word: it refuses a file with any channel that is not a ROS 2 message) and
deserializes every message of every topic with the types the bag's own `ros2msg` schemas
define. Prints one JSON line: per topic the message type, how many messages were read,
how many failed to deserialize (with the first errors), how many re-serialize to the very
bytes in the file, and a few fields of the last `/garvey/scene` update."""

import json
import sys
from pathlib import Path

from rosbags.highlevel import AnyReader

topics = {}
scene = None
with AnyReader([Path(sys.argv[1])]) as reader:
    for conn in reader.connections:
        topics.setdefault(conn.topic, {"msgtype": conn.msgtype, "count": 0, "failed": 0,
                                       "errors": [], "reencoded_equal": 0})
    for conn, _timestamp, rawdata in reader.messages():
        t = topics[conn.topic]
        t["count"] += 1
        try:
            msg = reader.deserialize(rawdata, conn.msgtype)
        except Exception as e:  # every failure is reported, none stops the count
            t["failed"] += 1
            if len(t["errors"]) < 3:
                t["errors"].append(f"{type(e).__name__}: {e}")
            continue
        if bytes(reader.typestore.serialize_cdr(msg, conn.msgtype)) == bytes(rawdata):
            t["reencoded_equal"] += 1
        if conn.msgtype == "foxglove_msgs/msg/SceneUpdate":
            scene = {
                "deletion_types": [d.type for d in msg.deletions],
                "ids": [e.id for e in msg.entities],
                "frame_ids": sorted({e.frame_id for e in msg.entities}),
                "cube_sizes": [[c.size.x, c.size.y, c.size.z] for e in msg.entities for c in e.cubes],
                "texts": [x.text for e in msg.entities for x in e.texts],
                "metadata": [[kv.key for kv in e.metadata] for e in msg.entities],
            }
print(json.dumps({"topics": topics, "scene_last": scene}))
