"""Frames and labels of a `garvey sim export-targets` directory, a uint8 memmap cache of
the decoded frames, and the crop sampler that makes training batches.

    DIR/dataset.json    {"classes": [...], "width": 640, "height": 480, ...}
    DIR/labels.jsonl    one object per frame: frame, split, seed, building, width, height,
                        targets [{class, bbox, pixels, visibility, distance_m, below_camera}],
                        distractors [{class, bbox, pixels}], surfaces [{class, rect}]
    DIR/frames/*.png    RGB8

Boxes are float pixel coordinates of the visible pixels, x2/y2 exclusive.
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MIN_PIXELS = 4  # targets smaller than this get no peak, only an ignore region


@dataclass
class Frame:
    path: str
    split: str
    boxes: np.ndarray        # [n, 4] targets
    classes: np.ndarray      # [n] index into the class list
    pixels: np.ndarray       # [n]
    distance: np.ndarray     # [n] metres (inf when unknown)
    negatives: list = field(default_factory=list)  # ("distractor" | "surface", [x1, y1, x2, y2])
    meta: dict = field(default_factory=dict)


def read_dataset(root: Path):
    """(dataset.json, classes, frames by split)."""
    info = json.loads((root / "dataset.json").read_text())
    classes = list(info["classes"])
    index = {c: i for i, c in enumerate(classes)}
    splits: dict[str, list[Frame]] = {}
    unknown: dict[str, int] = {}
    with open(root / "labels.jsonl") as f:
        for line in f:
            if not line.strip():
                continue
            j = json.loads(line)
            boxes, cls, pix, dist = [], [], [], []
            for t in j.get("targets", []):
                if t["class"] not in index:
                    unknown[t["class"]] = unknown.get(t["class"], 0) + 1
                    continue
                boxes.append(t["bbox"])
                cls.append(index[t["class"]])
                pix.append(t.get("pixels", 0))
                d = t.get("distance_m")
                dist.append(math.inf if d is None else float(d))
            negs = [("distractor", d["bbox"]) for d in j.get("distractors", [])]
            negs += [("surface", s["rect"] if "rect" in s else s["bbox"]) for s in j.get("surfaces", [])]
            fr = Frame(j["frame"], j.get("split", "train"), np.array(boxes, np.float32).reshape(-1, 4),
                       np.array(cls, np.int64), np.array(pix, np.float32), np.array(dist, np.float32), negs,
                       {k: j.get(k) for k in ("seed", "building", "width", "height")})
            splits.setdefault(fr.split, []).append(fr)
    if unknown:
        print(f"ignored targets of classes not in dataset.json: {unknown}", flush=True)
    return info, classes, splits


def decode_png(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def frame_cache(root: Path, frames: list[Frame], work_dir: Path, split: str, width: int, height: int):
    """All frames of a split as one uint8 [N, H, W, 3] memmap in the work dir, decoded
    from the PNGs on first use and reused while the frame list and labels are unchanged."""
    path = work_dir / f"frames_{split}.npy"
    meta_path = work_dir / f"frames_{split}.json"
    labels = root / "labels.jsonl"
    meta = {"root": str(root.resolve()), "frames": [f.path for f in frames], "width": width, "height": height,
            "labels_size": labels.stat().st_size, "labels_mtime": labels.stat().st_mtime}
    if path.exists() and meta_path.exists() and json.loads(meta_path.read_text()) == meta:
        return np.load(path, mmap_mode="r")
    tmp = work_dir / f"frames_{split}.tmp.npy"
    arr = np.lib.format.open_memmap(tmp, mode="w+", dtype=np.uint8, shape=(len(frames), height, width, 3))
    t0 = time.time()
    for i, f in enumerate(frames):
        img = decode_png(root / f.path)
        assert img.shape == (height, width, 3), f"{f.path}: {img.shape}, expected {(height, width, 3)}"
        arr[i] = img
        if (i + 1) % 500 == 0:
            print(f"  cached {i + 1}/{len(frames)} {split} frames ({time.time() - t0:.0f} s)", flush=True)
    arr.flush()
    del arr
    os.replace(tmp, path)
    meta_path.write_text(json.dumps(meta))
    print(f"cached {len(frames)} {split} frames in {path} ({time.time() - t0:.0f} s)", flush=True)
    return np.load(path, mmap_mode="r")


def gaussian_radius(h: float, w: float, min_overlap: float = 0.7) -> float:
    """CenterNet's radius (in cells) for a box of h x w cells."""
    b1 = h + w
    c1 = w * h * (1 - min_overlap) / (1 + min_overlap)
    r1 = (b1 + math.sqrt(b1 ** 2 - 4 * c1)) / 2
    b2 = 2 * (h + w)
    c2 = (1 - min_overlap) * w * h
    r2 = (b2 + math.sqrt(b2 ** 2 - 16 * c2)) / 2
    a3 = 4 * min_overlap
    b3 = -2 * min_overlap * (h + w)
    c3 = (min_overlap - 1) * w * h
    r3 = (b3 + math.sqrt(b3 ** 2 - 4 * a3 * c3)) / 2
    return min(r1, r2, r3)


def draw_gaussian(heat: np.ndarray, cx: int, cy: int, radius: int):
    """Max-blends a Gaussian peak (exactly 1.0 at (cx, cy)) into `heat` [h, w]."""
    d = 2 * radius + 1
    sigma = d / 6.0
    ys, xs = np.ogrid[-radius:radius + 1, -radius:radius + 1]
    g = np.exp(-(xs * xs + ys * ys) / (2 * sigma * sigma))
    h, w = heat.shape
    l, r = min(cx, radius), min(w - cx, radius + 1)
    t, b = min(cy, radius), min(h - cy, radius + 1)
    region = heat[cy - t:cy + b, cx - l:cx + r]
    np.maximum(region, g[radius - t:radius + b, radius - l:radius + r], out=region)


def photometric_jitter(x, rng, torch, gain=(0.7, 1.3), contrast=(0.75, 1.3), colour=(0.9, 1.1), noise=0.02):
    """Brightness, contrast, per-channel colour gain and Gaussian noise, per image of a
    float 0..1 batch [n, 3, h, w]; the draws come from `rng` in this order."""
    n = x.shape[0]
    g = torch.from_numpy(rng.uniform(*gain, (n, 1, 1, 1)).astype(np.float32))
    con = torch.from_numpy(rng.uniform(*contrast, (n, 1, 1, 1)).astype(np.float32))
    col = torch.from_numpy(rng.uniform(*colour, (n, 3, 1, 1)).astype(np.float32))
    sig = torch.from_numpy(rng.uniform(0.0, noise, (n, 1, 1, 1)).astype(np.float32))
    mean = x.mean(dim=(1, 2, 3), keepdim=True)
    x = ((x - mean) * con + mean) * g * col
    x = x + torch.randn(x.shape, generator=torch.Generator().manual_seed(int(rng.integers(2 ** 31)))) * sig
    return x.clamp_(0.0, 1.0)


class Sampler:
    """Training crops: about `pos` of them centred (with jitter) on a target of >= 4
    pixels, classes drawn uniformly; `neg` on a distractor or a surface rectangle (hard
    negatives); the rest uniformly random. Native resolution, with mild random scale."""

    def __init__(self, frames: list[Frame], images, num_classes: int, crop: int, stride: int,
                 pos: float = 0.60, neg: float = 0.25, scale: tuple = (0.8, 1.25), scale_prob: float = 0.5):
        self.frames, self.images = frames, images
        self.num_classes, self.crop, self.stride = num_classes, crop, stride
        self.scale, self.scale_prob = scale, scale_prob
        self.height, self.width = images.shape[1], images.shape[2]
        self.by_class: list[list[tuple[int, int]]] = [[] for _ in range(num_classes)]
        self.negatives: list[tuple[int, str, list]] = []
        for fi, f in enumerate(frames):
            for ti in range(len(f.classes)):
                if f.pixels[ti] >= MIN_PIXELS:
                    self.by_class[f.classes[ti]].append((fi, ti))
            for kind, box in f.negatives:
                self.negatives.append((fi, kind, box))
        self.pos_classes = [c for c in range(num_classes) if self.by_class[c]]
        self.p_pos = pos if self.pos_classes else 0.0
        self.p_neg = neg if self.negatives else 0.0

    def counts(self):
        return {"targets": [len(x) for x in self.by_class], "negatives": len(self.negatives), "frames": len(self.frames)}

    def one(self, rng: np.random.Generator):
        crop = self.crop
        s = rng.uniform(*self.scale) if rng.random() < self.scale_prob else 1.0
        size = min(int(round(crop / s)), self.height, self.width)
        u = rng.random()
        if u < self.p_pos:
            c = self.pos_classes[rng.integers(len(self.pos_classes))]
            fi, ti = self.by_class[c][rng.integers(len(self.by_class[c]))]
            b = self.frames[fi].boxes[ti]
            cx, cy = (b[0] + b[2]) / 2, (b[1] + b[3]) / 2
            j = 0.35 * size
            cx, cy = cx + rng.uniform(-j, j), cy + rng.uniform(-j, j)
        elif u < self.p_pos + self.p_neg:
            fi, kind, b = self.negatives[rng.integers(len(self.negatives))]
            if kind == "surface":
                cx, cy = rng.uniform(b[0], max(b[2], b[0] + 1)), rng.uniform(b[1], max(b[3], b[1] + 1))
            else:
                j = 0.25 * size
                cx, cy = (b[0] + b[2]) / 2 + rng.uniform(-j, j), (b[1] + b[3]) / 2 + rng.uniform(-j, j)
        else:
            fi = int(rng.integers(len(self.frames)))
            cx, cy = rng.uniform(0, self.width), rng.uniform(0, self.height)
        x0 = int(np.clip(round(cx - size / 2), 0, self.width - size))
        y0 = int(np.clip(round(cy - size / 2), 0, self.height - size))
        img = np.asarray(self.images[fi, y0:y0 + size, x0:x0 + size])
        f = self.frames[fi]
        k = crop / size
        boxes = (f.boxes - np.array([x0, y0, x0, y0], np.float32)) * k
        flip = rng.random() < 0.5
        if flip:
            img = img[:, ::-1]
            boxes = np.stack([crop - boxes[:, 2], boxes[:, 1], crop - boxes[:, 0], boxes[:, 3]], 1)
        return np.ascontiguousarray(img), size, boxes, f.classes, f.pixels

    def targets(self, boxes, classes, pixels):
        """Heatmap [C, h, w], loss mask [C, h, w] and the peaks (cell y, x, log w, log h,
        offset x, y) of one crop's boxes (crop pixels)."""
        st = self.stride
        ho = wo = self.crop // st
        heat = np.zeros((self.num_classes, ho, wo), np.float32)
        mask = np.ones((self.num_classes, ho, wo), np.float32)
        peaks = []
        for b, c, p in zip(boxes, classes, pixels):
            x1, y1, x2, y2 = (float(v) for v in b)
            if x2 <= 0 or y2 <= 0 or x1 >= self.crop or y1 >= self.crop:
                continue
            cx, cy = (x1 + x2) / 2 / st, (y1 + y2) / 2 / st
            inside = 0 <= cx < wo and 0 <= cy < ho
            if p < MIN_PIXELS or not inside:
                # No peak, and no penalty near it: a small ignore region for its class.
                ix, iy = int(np.clip(cx, 0, wo - 1)), int(np.clip(cy, 0, ho - 1))
                ax1 = max(0, min(int(math.floor(x1 / st)) - 1, ix - 1))
                ay1 = max(0, min(int(math.floor(y1 / st)) - 1, iy - 1))
                ax2 = min(wo, max(int(math.ceil(x2 / st)) + 1, ix + 2))
                ay2 = min(ho, max(int(math.ceil(y2 / st)) + 1, iy + 2))
                mask[c, ay1:ay2, ax1:ax2] = 0.0
                continue
            w, h = max(x2 - x1, 1.0), max(y2 - y1, 1.0)
            r = max(1, int(gaussian_radius(math.ceil(h / st), math.ceil(w / st))))
            ix, iy = int(cx), int(cy)
            draw_gaussian(heat[c], ix, iy, r)
            peaks.append((iy, ix, math.log(w), math.log(h), cx - ix, cy - iy))
        # Peaks win over ignore regions of other boxes.
        mask[heat >= 1.0] = 1.0
        return heat, mask, peaks

    def batch(self, rng: np.random.Generator, n: int, torch):
        """A training batch: images [n, 3, crop, crop] float 0..1 (photometric jitter
        applied) and the loss targets."""
        import torch.nn.functional as F

        crop = self.crop
        imgs, heats, masks, ind, ls, off = [], [], [], [], [], []
        for i in range(n):
            img, size, boxes, classes, pixels = self.one(rng)
            t = torch.from_numpy(img).permute(2, 0, 1).float().div_(255.0)
            if size != crop:
                t = F.interpolate(t[None], size=(crop, crop), mode="bilinear", align_corners=False)[0]
            imgs.append(t)
            heat, mask, peaks = self.targets(boxes, classes, pixels)
            heats.append(heat)
            masks.append(mask)
            for iy, ix, lw, lh, ox, oy in peaks:
                ind.append((i, iy, ix))
                ls.append((lw, lh))
                off.append((ox, oy))
        x = torch.stack(imgs)
        x = photometric_jitter(x, rng, torch)
        batch = {
            "heat": torch.from_numpy(np.stack(heats)),
            "mask": torch.from_numpy(np.stack(masks)),
            "ind": torch.tensor(ind, dtype=torch.long).reshape(-1, 3),
            "log_size": torch.tensor(ls, dtype=torch.float32).reshape(-1, 2),
            "offset": torch.tensor(off, dtype=torch.float32).reshape(-1, 2),
        }
        return x, batch
