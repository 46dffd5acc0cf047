"""Reading scenes from a SUN RGB-D-layout folder (garvey's simulator exports or the real
dataset as the Frustum PointNets toolbox exports it), mirroring `plugins/soor/src/scene.rs`.

Numbers are parsed as float32 first (as the Rust reader does) and widened to float64,
so both sides encode the same bits.
"""

import os
import struct
import tomllib

import soor_encoding as enc

GROUPS = {
    "meeting": ["conference_room", "classroom", "dining_area", "discussion_area", "lecture_theatre"],
    "desk_work": ["office", "home_office", "computer_room", "study_space", "library"],
}


def f32(text):
    """A decimal string rounded to float32, as a Python float (exact)."""
    return struct.unpack("f", struct.pack("f", float(text)))[0]


def load_taxonomy(root):
    with open(os.path.join(root, "assets", "taxonomy.toml"), "rb") as f:
        t = tomllib.load(f)
    return [o["name"] for o in t["objects"]], list(t["scenes"])


def _lines(path):
    with open(path) as f:
        for n, line in enumerate(f, 1):
            toks = line.split()
            if toks:
                yield n, toks


def read_labels(path, object_ids, skip_unknown=False):
    """[(class, xywh, centroid, half(w,l,h), orientation)] of one label_dimension file."""
    out = []
    for n, t in _lines(path):
        if len(t) not in (13, 17):
            raise ValueError("%s:%d: expected 13 or 17 tokens, found %d" % (path, n, len(t)))
        name = t[0]
        if name not in object_ids:
            if skip_unknown:
                continue
            raise ValueError("%s:%d: unknown object class `%s`" % (path, n, name))
        nums = [f32(x) for x in t[1:]]
        if any(v != v or v in (float("inf"), float("-inf")) for v in nums):
            raise ValueError("%s:%d: non-finite number" % (path, n))
        xywh = nums[0:4]
        c = nums[4:7]
        half = nums[7:10]
        if any(h < 0 for h in half):
            raise ValueError("%s:%d: negative box size" % (path, n))
        o = nums[-2:]
        out.append((object_ids[name], xywh, c, half, o))
    return out


def objects_3d(labels):
    # c2 (half length) runs along (ox, oy), c1 (half width) across it: the box's own
    # x half extent is c2 and its y half extent c1, as in scene.rs.
    return [enc.from_oriented(cls, c, (half[1], half[0], half[2]), o) for cls, _, c, half, o in labels]


def objects_2d(labels, width, height):
    return [enc.image_box_object(cls, xywh, width, height) for cls, xywh, _, _, _ in labels]


def read_ids(path):
    with open(path) as f:
        return [int(x) for x in f.read().split()]


def read_dataset(folder, object_names, scene_names, skip_unknown=False, limit=0):
    """{split: [scene dict]} for the splits present (train, val, test)."""
    object_ids = {n: i for i, n in enumerate(object_names)}
    scene_ids = {n: i for i, n in enumerate(scene_names)}
    label_dir = os.path.join(folder, "label_dimension")
    if not os.path.isdir(label_dir):
        label_dir = os.path.join(folder, "label")
    splits = {}
    for split in ("train", "val", "test"):
        p = os.path.join(folder, split + ".txt")
        if not os.path.exists(p):
            continue
        ids = read_ids(p)
        if limit:
            ids = ids[:limit]
        scenes = []
        for i in ids:
            stem = "%06d" % i
            lpath = os.path.join(label_dir, stem + ".txt")
            labels = read_labels(lpath, object_ids, skip_unknown)
            with open(os.path.join(folder, "scene", stem + ".txt")) as f:
                scene = f.read().strip()
            if scene not in scene_ids:
                raise ValueError("%s: unknown scene class `%s`" % (os.path.join(folder, "scene", stem + ".txt"), scene))
            calib = list(_lines(os.path.join(folder, "calib", stem + ".txt")))
            k = [f32(x) for x in calib[1][1]]
            cx, cy = k[6], k[7]
            width, height = cx * 2.0 + 1.0, cy * 2.0 + 1.0
            building = None
            mpath = os.path.join(folder, "meta", stem + ".txt")
            if os.path.exists(mpath):
                for _, t in _lines(mpath):
                    if t[0] == "building_seed":
                        building = int(t[1])
            scenes.append({
                "id": i,
                "label": scene_ids[scene],
                "building": building,
                "objects": objects_3d(labels),
                "objects_2d": objects_2d(labels, width, height),
            })
        splits[split] = scenes
    return splits
