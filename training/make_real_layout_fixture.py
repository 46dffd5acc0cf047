#!/usr/bin/env python3
"""Writes a tiny folder in exactly the layout of the real SUN RGB-D as the Frustum
PointNets toolbox exports it (docs/DATA.md), for the training readers' test
(tests/training_real_layout.rs):

- `train_data_idx.txt` (ids 4-10) and `val_data_idx.txt` (1-3), unpadded, no test split;
- `image/%06d.jpg` at two sensors' sizes (kv2 730x530, kv1 561x427), a box drawn per
  object; `calib/%06d.txt` with Rtilt (a tilted camera) and K column-major, K 1-based;
- `depth/%06d.txt` rows `x y z r g b` (upright depth), two NaN rows in frames 4 and 8;
- `label_dimension/%06d.txt` with raw annotator names (`nightstand`, `dresser_mirror`,
  `trash_can`, `refrigerator`: aliased; `curtain`: unknown), one 17-token line (frame 5)
  and one malformed line (frame 6, line 2); 2D boxes are the 3D boxes' projections;
- `scenes.txt` of `ID classname`, with SUN RGB-D's `furniture_store` (not a taxonomy
  scene) for frame 10.

Deterministic (fixed seeds, numpy and Pillow only):

    python training/make_real_layout_fixture.py OUT_DIR
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

# name: width, height, fx, fy, cx, cy (1-based, as SUN RGB-D's K)
SENSORS = {"kv2": (730, 530, 529.5, 529.5, 365.0, 265.0), "kv1": (561, 427, 518.86, 519.47, 284.58, 208.74)}
CAMERA_HEIGHT = 1.2
# raw name: half extents c1 (width), c2 (length, along the orientation), c3 (height); rgb
OBJECTS = {
    "bed": ((0.8, 1.0, 0.3), (0.8, 0.3, 0.3)), "night_stand": ((0.25, 0.25, 0.3), (0.5, 0.3, 0.1)),
    "nightstand": ((0.25, 0.25, 0.3), (0.5, 0.3, 0.1)), "dresser": ((0.25, 0.5, 0.45), (0.4, 0.2, 0.1)),
    "dresser_mirror": ((0.05, 0.4, 0.3), (0.8, 0.8, 0.9)), "curtain": ((0.05, 0.6, 0.9), (0.2, 0.6, 0.2)),
    "sofa": ((0.45, 0.95, 0.4), (0.2, 0.3, 0.7)), "sofa_chair": ((0.4, 0.4, 0.4), (0.3, 0.3, 0.8)),
    "table": ((0.4, 0.6, 0.37), (0.6, 0.4, 0.2)), "chair": ((0.25, 0.25, 0.42), (0.9, 0.6, 0.1)),
    "trash_can": ((0.15, 0.15, 0.3), (0.3, 0.3, 0.3)), "refrigerator": ((0.35, 0.35, 0.9), (0.9, 0.9, 0.9)),
}
# scene: objects as (raw name, x, y forward, yaw); z from the floor
SCENES = {
    "bedroom": [("bed", -0.4, 3.2, 0.1), ("nightstand", 0.9, 3.6, 0.0), ("night_stand", -1.6, 3.8, 0.0),
                ("dresser", 1.5, 2.6, 1.5), ("dresser_mirror", 1.5, 2.6, 1.5), ("curtain", 0.0, 4.6, 0.0)],
    "living_room": [("sofa", 0.0, 3.6, 0.0), ("sofa_chair", -1.4, 2.8, 0.6), ("table", 0.3, 2.4, 0.0),
                    ("chair", 1.3, 2.6, -0.5)],
    "kitchen": [("table", 0.0, 3.0, 0.2), ("chair", -0.8, 2.8, 1.2), ("chair", 0.8, 3.3, -1.2),
                ("trash_can", 1.1, 2.6, 0.0), ("refrigerator", -1.7, 4.0, 0.0)],
    "furniture_store": [("bed", -0.9, 3.4, 0.0), ("sofa", 1.0, 3.0, 0.3), ("table", 0.0, 2.2, 0.0),
                        ("chair", 0.9, 2.4, 0.0)],
}
# id, split, scene, sensor, camera pitch (rad, down), roll (rad)
FRAMES = [
    (1, "val", "bedroom", "kv2", 0.10, 0.00), (2, "val", "living_room", "kv1", 0.05, 0.02),
    (3, "val", "kitchen", "kv2", 0.12, -0.02), (4, "train", "bedroom", "kv1", 0.08, 0.01),
    (5, "train", "living_room", "kv2", 0.10, 0.00), (6, "train", "kitchen", "kv1", 0.06, 0.03),
    (7, "train", "bedroom", "kv2", 0.14, -0.01), (8, "train", "living_room", "kv1", 0.09, 0.00),
    (9, "train", "kitchen", "kv2", 0.11, 0.02), (10, "train", "furniture_store", "kv1", 0.07, 0.00),
]
NAN_ROW_FRAMES = (4, 8)
SEVENTEEN_TOKEN_FRAME = 5
MALFORMED_FRAME = 6  # its line 2


def rtilt_of(pitch: float, roll: float) -> np.ndarray:
    """Depth-camera axes -> upright: a camera pitched down by `pitch`, rolled by `roll`."""
    c, s = math.cos(pitch), math.sin(pitch)
    rx = np.array([[1, 0, 0], [0, c, s], [0, -s, c]])
    c, s = math.cos(roll), math.sin(roll)
    ry = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return rx @ ry


def project(points: np.ndarray, rtilt: np.ndarray, k: np.ndarray):
    """1-based pixel coordinates of upright-depth points (DATA.md's back-projection, inverted)."""
    cam = points @ rtilt  # Rtilt^T p per row
    optical = np.stack([cam[:, 0], -cam[:, 2], cam[:, 1]], 1)
    uvw = optical @ k.T
    return uvw[:, 0] / uvw[:, 2], uvw[:, 1] / uvw[:, 2]


def in_box(unit: np.ndarray, center, half, yaw) -> np.ndarray:
    """Points of the unit cube [-1, 1]^3 placed in an oriented box; `half` = (c1, c2, c3),
    the length c2 along (cos yaw, sin yaw), as SUN RGB-D's label files have it."""
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return (unit * np.array([half[1], half[0], half[2]])) @ rot.T + center


def box_points(center, half, yaw, n, rng) -> np.ndarray:
    """`n` points uniformly inside an oriented box."""
    return in_box(rng.uniform(-1, 1, (n, 3)), center, half, yaw)


def frame_objects(scene: str, rng):
    """(raw name, centre, half extents c1 c2 c3, yaw) of a scene, slightly jittered."""
    out = []
    for name, x, y, yaw in SCENES[scene]:
        half = OBJECTS[name][0]
        z = -CAMERA_HEIGHT + half[2] + (0.75 if name == "dresser_mirror" else 0.0)
        center = np.array([x + rng.uniform(-0.1, 0.1), y + rng.uniform(-0.1, 0.1), z])
        out.append((name, center, half, yaw + rng.uniform(-0.05, 0.05)))
    return out


def box_2d(center, half, yaw, rtilt, k, size):
    """xmin ymin w2d h2d (1-based, integers) of a 3D box's projection, clipped to the image."""
    signs = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], float)
    u, v = project(in_box(signs, center, half, yaw), rtilt, k)
    x0, x1 = max(1, math.floor(u.min())), min(size[0], math.ceil(u.max()))
    y0, y1 = max(1, math.floor(v.min())), min(size[1], math.ceil(v.max()))
    return x0, y0, x1 - x0, y1 - y0


def label_line(name, box, center, half, yaw, basis=False) -> str:
    ox, oy = math.cos(yaw), math.sin(yaw)
    nums = list(box) + list(center) + list(half) + ([ox, oy, -oy, ox] if basis else []) + [ox, oy]
    return name + " " + " ".join("%g" % v if isinstance(v, int) else "%.6f" % v for v in nums)


def room_points(rtilt, k, size, rng) -> np.ndarray:
    """Floor and back-wall points that the camera sees."""
    floor = np.stack([rng.uniform(-3, 3, 1500), rng.uniform(1, 5, 1500), np.full(1500, -CAMERA_HEIGHT)], 1)
    wall = np.stack([rng.uniform(-3, 3, 800), np.full(800, 5.0), rng.uniform(-CAMERA_HEIGHT, 1.5, 800)], 1)
    p = np.concatenate([floor, wall])
    u, v = project(p, rtilt, k)
    return p[(u >= 1) & (u <= size[0]) & (v >= 1) & (v <= size[1])]


def depth_text(objects, rtilt, k, size, rng, nan_rows: bool) -> str:
    rows = []
    room = room_points(rtilt, k, size, rng)
    rows += [(p, (0.6, 0.6, 0.55)) for p in room]
    for name, center, half, yaw in objects:
        for p in box_points(center, half, yaw, 250, rng):
            rows.append((p, OBJECTS[name][1]))
    lines = ["%.5f %.5f %.5f %.4f %.4f %.4f" % (*p, *np.clip(np.array(c) + rng.uniform(-0.05, 0.05, 3), 0, 1))
             for p, c in rows]
    if nan_rows:
        # Some exports keep the points without depth as NaN rows.
        lines.insert(5, "NaN NaN NaN 0.5000 0.5000 0.5000")
        lines.insert(100, "NaN NaN NaN 0.2000 0.2000 0.2000")
    return "\n".join(lines) + "\n"


def image_of(objects, boxes, size, rng) -> Image.Image:
    w, h = size
    bg = np.zeros((h, w, 3), np.float32)
    bg[:] = np.linspace(0.75, 0.45, h)[:, None, None] * np.array([0.9, 0.85, 0.8])
    bg += rng.normal(0, 0.02, bg.shape)
    img = Image.fromarray((np.clip(bg, 0, 1) * 255).astype(np.uint8))
    draw = ImageDraw.Draw(img)
    # Far objects first, so near ones cover them.
    for (name, center, _, _), (x, y, bw, bh) in sorted(zip(objects, boxes), key=lambda ob: -ob[0][1][1]):
        rgb = tuple(int(255 * c) for c in OBJECTS[name][1])
        draw.rectangle([x - 1, y - 1, x - 1 + bw - 1, y - 1 + bh - 1], fill=rgb, outline=(20, 20, 20), width=3)
    return img


def write_frame(out: Path, fid: int, scene: str, sensor: str, pitch: float, roll: float):
    rng = np.random.default_rng(fid)
    w, h, fx, fy, cx, cy = SENSORS[sensor]
    k = np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1]])
    rtilt = rtilt_of(pitch, roll)
    objects = frame_objects(scene, rng)
    boxes = [box_2d(c, half, yaw, rtilt, k, (w, h)) for _, c, half, yaw in objects]
    stem = "%06d" % fid
    calib = [" ".join("%.6f" % v for v in m.flatten(order="F")) for m in (rtilt, k)]  # column-major
    (out / "calib" / f"{stem}.txt").write_text("\n".join(calib) + "\n")
    lines = [label_line(name, box, c, half, yaw, basis=(fid == SEVENTEEN_TOKEN_FRAME and n == 0))
             for n, ((name, c, half, yaw), box) in enumerate(zip(objects, boxes))]
    if fid == MALFORMED_FRAME:
        lines.insert(1, "lamp 120 80 40")  # 4 tokens: skipped and counted at line 2
    (out / "label_dimension" / f"{stem}.txt").write_text("\n".join(lines) + "\n")
    (out / "depth" / f"{stem}.txt").write_text(depth_text(objects, rtilt, k, (w, h), rng, fid in NAN_ROW_FRAMES))
    image_of(objects, boxes, (w, h), rng).save(out / "image" / f"{stem}.jpg", quality=90)


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    out = Path(sys.argv[1])
    for d in ("calib", "depth", "image", "label_dimension"):
        (out / d).mkdir(parents=True, exist_ok=True)
    for fid, _, scene, sensor, pitch, roll in FRAMES:
        write_frame(out, fid, scene, sensor, pitch, roll)
    for split in ("train", "val"):
        ids = [str(f[0]) for f in FRAMES if f[1] == split]
        (out / f"{split}_data_idx.txt").write_text("\n".join(ids) + "\n")
    (out / "scenes.txt").write_text("".join(f"{f[0]} {f[2]}\n" for f in FRAMES))
    print(f"wrote {len(FRAMES)} frames in the SUN RGB-D toolbox layout to {out}")


if __name__ == "__main__":
    main()
