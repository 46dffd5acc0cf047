"""Reading scenes from a SUN RGB-D-layout folder (garvey's simulator exports or the real
dataset as the Frustum PointNets toolbox exports it), mirroring `plugins/soor/src/scene.rs`.

Numbers are parsed as float32 first (as the Rust reader does) and widened to float64,
so both sides encode the same bits.

`read_dataset` reads garvey's exports strictly; `read_toolbox_dataset` reads the real
SUN RGB-D toolbox export leniently, by the rules of training/sunrgbd_toolbox.py.
"""

import os
import sys
import tomllib

import soor_encoding as enc

# Appended, not inserted: training/ must not shadow this folder's train.py or data.py.
sys.path.append(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import sunrgbd_toolbox as toolbox  # noqa: E402

GROUPS = {
    "meeting": ["conference_room", "classroom", "dining_area", "discussion_area", "lecture_theatre"],
    "desk_work": ["office", "home_office", "computer_room", "study_space", "library"],
}


f32 = toolbox.f32


def load_taxonomy(root):
    with open(os.path.join(root, "assets", "taxonomy.toml"), "rb") as f:
        t = tomllib.load(f)
    return [o["name"] for o in t["objects"]], list(t["scenes"])


_lines = toolbox.numbered_tokens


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
        if any(h < 0 for h in nums[7:10]):
            raise ValueError("%s:%d: negative box size" % (path, n))
        out.append(label_tuple(object_ids[name], nums))
    return out


def label_tuple(cls, nums):
    """(class, xywh, centroid, half(w,l,h), orientation) from a label line's numbers."""
    return (cls, nums[0:4], nums[4:7], nums[7:10], nums[-2:])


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
            scenes.append(scene_record(folder, i, scene_ids[scene], labels))
        splits[split] = scenes
    return splits


def scene_record(folder, i, label, labels):
    """One scene: its 3D objects, its image-box objects and its building (meta/, if any)."""
    stem = "%06d" % i
    calib = list(_lines(os.path.join(folder, "calib", stem + ".txt")))
    k = [f32(x) for x in calib[1][1]]
    cx, cy = k[6], k[7]
    # The image size from the principal point, as plugins/soor/src/scene.rs has it.
    width, height = cx * 2.0 + 1.0, cy * 2.0 + 1.0
    building = None
    mpath = os.path.join(folder, "meta", stem + ".txt")
    if os.path.exists(mpath):
        for _, t in _lines(mpath):
            if t[0] == "building_seed":
                building = int(t[1])
    return {
        "id": i,
        "label": label,
        "building": building,
        "objects": objects_3d(labels),
        "objects_2d": objects_2d(labels, width, height),
    }


def read_toolbox_dataset(folder, object_names, scene_names, limit=0):
    """({"train", "val", "test": [scene dict]}, reader) of a real SUN RGB-D toolbox export:
    the val split serves as the test split when there is none; frames of a scene class the
    taxonomy lacks are dropped. `reader.summary()` is the skip report."""
    object_ids = {n: i for i, n in enumerate(object_names)}
    scene_ids = {n: i for i, n in enumerate(scene_names)}
    reader = toolbox.ToolboxReader(folder, object_names, scene_names)
    splits = {}
    for split in ("train", "val", "test"):
        ids = reader.split_ids(split)
        if split == "test" and reader.eval_split() == "val":
            splits["test"] = splits["val"]
            continue
        scenes = []
        for i in ids[:limit] if limit else ids:
            scene = reader.scene(i)
            if scene is None:
                continue
            labels = [label_tuple(object_ids[name], v) for _, name, v in reader.label_rows(i)]
            scenes.append(scene_record(folder, i, scene_ids[scene], labels))
        splits[split] = scenes
    return splits, reader
