#!/usr/bin/env python3
"""Train the target verifier: the second stage of garvey's target detector.

The first stage (target_detector.onnx, a tiny CenterNet over the whole native-resolution
frame) finds nearly every target at a low peak threshold, but also fires on coins, pens,
books and remotes beside phones: at the 0.2 threshold it keeps 87 % of the targets with
10 false peaks per frame. The verifier looks again at each of its peaks, in a crop cut
around the peak's box and resampled to 48 x 48, and says which of the six targets it is,
or that it is none ("background"). It sees the object large and its surroundings, which
the heatmap head's few channels do not.

The crop rule, shared with the Rust side (`plugins/perception/src/target_verifier.rs`):

    s     = max(box width, box height)
    side  = clamp(2.5 * s, 32, 320) pixels, centred on the box centre
    pixel (u, v) of the 48 x 48 crop = bilinear sample of the frame at
          x0 + (u + 0.5) * side / 48 - 0.5,  y0 + (v + 0.5) * side / 48 - 0.5
          (neighbours outside the frame are black)

Training crops, from the train split of a `garvey sim export-targets` directory:
- the first stage's own peaks at --proposal-threshold (its hard negatives, and its hits),
  labelled with the class of the target they match (evaluate.py's rule, any class) or
  background;
- every labelled target of >= 4 pixels, --positive-copies times, with its box jittered
  the way the first stage's boxes are off;
- the distractors' boxes and random spots, as background.

One command reproduces it (reuses train.py's val frame cache in --frames-dir):

    nice -n 10 python training/targets/verifier.py --data /work/data/targets/sim2 \
        --frames-dir /work/data/targets/work2 --work-dir /work/data/targets/verifier

At test time each peak may be looked at in several views (--views: other crop side
factors, mirror images), whose probabilities are averaged; the sidecar records them and
the Rust side cuts the same crops.

At the end: the cascade on the val split (proposals -> verifier -> class-agnostic NMS),
per-class thresholds (the lowest with at most --max-false false detections of the class
per 100 looks), OUT_DIR/target_verifier.onnx and its sidecar target_verifier.toml.
"""
from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
sys.path.insert(0, str(HERE))
import data as ds  # noqa: E402
import evaluate as ev  # noqa: E402

NAME = "target_verifier"
CROP = 48
SIDE_FACTOR = 2.5
SIDE_MIN = 32.0
SIDE_MAX = 320.0
MAX_PROPOSALS = 24
LOG_PATH: Path | None = None


def log(msg: str):
    line = time.strftime("%Y-%m-%d %H:%M:%S ") + msg
    print(line, flush=True)
    if LOG_PATH:
        with open(LOG_PATH, "a") as f:
            f.write(line + "\n")


def parse_views(text: str):
    """`2.0,2.0m` -> [(2.0, False), (2.0, True)]."""
    views = []
    for part in text.split(","):
        part = part.strip()
        mirror = part.endswith("m")
        try:
            factor = float(part[:-1] if mirror else part)
        except ValueError:
            raise argparse.ArgumentTypeError(f"view {part!r} is not a side factor with an optional m")
        if not (factor > 0 and math.isfinite(factor)):
            raise argparse.ArgumentTypeError(f"view {part!r}: the side factor must be positive")
        views.append((factor, mirror))
    if not 1 <= len(views) <= 8:
        raise argparse.ArgumentTypeError(f"{len(views)} views, not 1..8")
    return views


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, required=True, help="a `garvey sim export-targets` directory")
    p.add_argument("--frames-dir", type=Path, required=True,
                   help="where train.py keeps (or this run makes) the frames_val.npy cache")
    p.add_argument("--work-dir", type=Path, default=Path("/work/data/targets/verifier"))
    p.add_argument("--out-dir", type=Path, default=REPO / "assets" / "models")
    p.add_argument("--proposal-model", type=Path, default=REPO / "assets" / "models" / "target_detector.onnx")
    p.add_argument("--proposal-threshold", type=float, default=0.12)
    p.add_argument("--max-proposals", type=int, default=16,
                   help="the first stage's best peaks looked at per frame (training crops take up to 24)")
    p.add_argument("--proposal-score-power", type=float, default=0.25,
                   help="a hit's score is the verifier's class probability times the first stage's "
                        "peak score to this power (0: the verifier's alone); 0.25 was best of 0, 0.25, "
                        "0.5 and 1 on val")
    p.add_argument("--extra", type=Path, action="append", default=[],
                   help="another `garvey sim export-targets` directory (other seeds) whose frames, every split, "
                        "all become training crops (never validation); read from its PNGs, its crops cached in "
                        "--work-dir; may be given more than once")
    p.add_argument("--threshold-data", type=Path,
                   help="choose the per-class thresholds, and measure the sidecar's metrics, on every frame "
                        "of this export (other seeds than --data and --extra) instead of --data's val split")
    p.add_argument("--positive-copies", type=int, default=3)
    p.add_argument("--steps", type=int, default=4000)
    p.add_argument("--time-budget-min", type=float, default=40.0)
    p.add_argument("--batch", type=int, default=192)
    p.add_argument("--lr", type=float, default=3e-3)
    p.add_argument("--widths", default="24,48,96")
    p.add_argument("--views", type=parse_views, default=[(SIDE_FACTOR, False)],
                   help="the test views whose probabilities the cascade averages, comma-separated: a crop "
                        "side factor, with `m` for its mirror image (e.g. 2.0,2.0m); default the training "
                        "crop alone. Written to the sidecar's [config] views; the Rust verifier does the same")
    p.add_argument("--max-false", type=float, default=1.0, help="false detections of a class per 100 looks")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-every", type=int, default=500)
    p.add_argument("--export-only", action="store_true")
    p.add_argument("--resume", action="store_true",
                   help="start from WORK_DIR/ckpt.pt (a new schedule of --steps / --time-budget-min; lower --lr)")
    p.add_argument("--init-onnx", type=Path,
                   help="start from an exported verifier (the committed one when the checkpoints are gone): "
                        "its folded batch norm is rebuilt from training crops")
    return p.parse_args(argv)


# ---------------------------------------------------------------- crops (the shared rule)

def crop_window(box, side_factor=SIDE_FACTOR):
    """(x0, y0, side) of the crop around a box x1 y1 x2 y2."""
    s = max(box[2] - box[0], box[3] - box[1])
    side = float(np.clip(side_factor * s, SIDE_MIN, SIDE_MAX))
    cx, cy = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
    return cx - side / 2, cy - side / 2, side


def cut(image: np.ndarray, box, side_factor=SIDE_FACTOR) -> np.ndarray:
    """The 48 x 48 x 3 uint8 crop of `image` [H, W, 3] around `box` (see the module doc)."""
    h, w = image.shape[:2]
    x0, y0, side = crop_window(box, side_factor)
    t = (np.arange(CROP) + 0.5) * side / CROP - 0.5
    xs, ys = x0 + t, y0 + t
    xf, yf = np.floor(xs), np.floor(ys)
    ax, ay = (xs - xf)[None, :, None], (ys - yf)[:, None, None]
    xi, yi = xf.astype(np.int64), yf.astype(np.int64)
    out = np.zeros((CROP, CROP, 3), np.float32)
    for dy, wy in ((0, 1 - ay), (1, ay)):
        for dx, wx in ((0, 1 - ax), (1, ax)):
            yy, xx = yi + dy, xi + dx
            okx, oky = (xx >= 0) & (xx < w), (yy >= 0) & (yy < h)
            px = image[np.clip(yy, 0, h - 1)][:, np.clip(xx, 0, w - 1)].astype(np.float32)
            px *= (oky[:, None] & okx[None, :])[:, :, None]
            out += wx * wy * px
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


# ---------------------------------------------------------------- first stage

def ort_session(path: Path, threads: int):
    import onnxruntime as ort

    o = ort.SessionOptions()
    o.intra_op_num_threads = threads
    o.inter_op_num_threads = 1
    return ort.InferenceSession(str(path), o, providers=["CPUExecutionProvider"])


def peaks(heat, size, offset, min_score, stride=4, limit=MAX_PROPOSALS):
    """The Rust decode_peaks: 3x3 local maxima per class at or above min_score, the
    `limit` best. Returns (classes, scores, boxes)."""
    c, hh, ww = heat.shape
    pad = np.pad(heat, ((0, 0), (1, 1), (1, 1)), constant_values=-1.0)
    m = np.max(np.stack([pad[:, dy:dy + hh, dx:dx + ww] for dy in range(3) for dx in range(3)]), 0)
    keep = (heat >= m) & (heat >= min_score)
    ci, yi, xi = np.nonzero(keep)
    s = heat[ci, yi, xi]
    order = np.argsort(-s, kind="stable")[:limit]
    ci, yi, xi, s = ci[order], yi[order], xi[order], s[order]
    cx = (xi + offset[0, yi, xi]) * stride
    cy = (yi + offset[1, yi, xi]) * stride
    bw, bh = size[0, yi, xi], size[1, yi, xi]
    boxes = np.stack([cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2], 1).astype(np.float32)
    return ci, s.astype(np.float32), boxes


def proposals(session, images, min_score):
    out = []
    t0 = time.time()
    for i in range(len(images)):
        x = np.ascontiguousarray(np.asarray(images[i]).transpose(2, 0, 1)[None], dtype=np.float32) / 255.0
        heat, size, offset = session.run(["heatmap", "size", "offset"], {"image": x})
        out.append(peaks(heat[0], size[0], offset[0], min_score))
        if (i + 1) % 1000 == 0:
            log(f"  proposals {i + 1}/{len(images)} ({time.time() - t0:.0f} s)")
    return out


def match_any(box, frame):
    """Index of the labelled target a box lies on (evaluate.py's rule, any class), or -1."""
    gt = frame.boxes
    if not len(gt):
        return -1
    gc = np.stack([(gt[:, 0] + gt[:, 2]) / 2, (gt[:, 1] + gt[:, 3]) / 2], 1)
    radius = np.maximum(6.0, 0.5 * np.hypot(gt[:, 2] - gt[:, 0], gt[:, 3] - gt[:, 1]))
    o = ev.iou(box, gt)
    c = np.array([(box[0] + box[2]) / 2, (box[1] + box[3]) / 2])
    d = np.hypot(gc[:, 0] - c[0], gc[:, 1] - c[1])
    hit = (o >= 0.3) | (d <= radius)
    if not hit.any():
        return -1
    idx = np.flatnonzero(hit)
    return int(idx[np.lexsort((d[idx], -o[idx]))[0]])


# ---------------------------------------------------------------- training set

def jitter(box, rng, pos=0.2, scale=(0.7, 1.4)):
    w, h = box[2] - box[0], box[3] - box[1]
    s = max(w, h)
    cx = (box[0] + box[2]) / 2 + rng.uniform(-pos, pos) * s
    cy = (box[1] + box[3]) / 2 + rng.uniform(-pos, pos) * s
    k = rng.uniform(*scale)
    return np.array([cx - w * k / 2, cy - h * k / 2, cx + w * k / 2, cy + h * k / 2], np.float32)


def build_set(frames, images, props, num_classes, copies, rng):
    """Crops [n, 48, 48, 3] uint8, labels [n] (num_classes = background), and group
    [n] (0 target, 1 the first stage's false peaks, 2 distractors and random spots)."""
    bg = num_classes
    crops, labels, groups = [], [], []

    def add(img, box, label, group):
        crops.append(cut(img, box))
        labels.append(label)
        groups.append(group)

    t0 = time.time()
    for fi, f in enumerate(frames):
        img = np.asarray(images[fi])
        for ti in range(len(f.classes)):
            if f.pixels[ti] >= ds.MIN_PIXELS:
                for _ in range(copies):
                    add(img, jitter(f.boxes[ti], rng), int(f.classes[ti]), 0)
        _, _, boxes = props[fi]
        for b in boxes:
            t = match_any(b, f)
            if t < 0:
                add(img, b, bg, 1)
            elif f.pixels[t] >= ds.MIN_PIXELS:
                add(img, b, int(f.classes[t]), 0)
        for kind, b in f.negatives:
            if kind == "distractor":
                add(img, jitter(np.array(b, np.float32), rng), bg, 2)
        for _ in range(2):
            s = rng.uniform(4, 60)
            cx, cy = rng.uniform(0, img.shape[1]), rng.uniform(0, img.shape[0])
            b = np.array([cx - s / 2, cy - s / 2, cx + s / 2, cy + s / 2], np.float32)
            if match_any(b, f) < 0:
                add(img, b, bg, 2)
        if (fi + 1) % 1000 == 0:
            log(f"  crops of {fi + 1}/{len(frames)} frames: {len(crops)} ({time.time() - t0:.0f} s)")
    return np.stack(crops), np.array(labels, np.int64), np.array(groups, np.int64)


class PngFrames:
    """The frames of an export, decoded from their PNGs when asked for (no cache)."""

    def __init__(self, root: Path, frames):
        self.root, self.frames = root, frames

    def __len__(self):
        return len(self.frames)

    def __getitem__(self, i):
        return ds.decode_png(self.root / self.frames[i].path)


def every_frame(root: Path, classes):
    """Every frame of another export, every split, checked to have --data's classes."""
    _, other, splits = ds.read_dataset(root)
    if other != classes:
        sys.exit(f"{root}/dataset.json: classes {other}, but --data has {classes}")
    return [f for s in sorted(splits) for f in splits[s]]


def extra_set(root: Path, session, a, classes, rng):
    """build_set over every frame of another export, read from its PNGs (no frame cache:
    its frames only ever give training crops), cached as WORK/train_set_<name>.npz."""
    path = a.work_dir / f"train_set_{root.name}.npz"
    if path.exists():
        z = np.load(path)
        return z["crops"], z["labels"], z["groups"]
    frames = every_frame(root, classes)
    images = PngFrames(root, frames)
    props = proposals(session, images, a.proposal_threshold)
    crops, labels, groups = build_set(frames, images, props, len(classes), a.positive_copies, rng)
    np.savez(path, crops=crops, labels=labels, groups=groups)
    return crops, labels, groups


def threshold_looks(root: Path, session, a, classes):
    """Every frame of another export, its PNGs and its first-stage peaks (cached in the
    work dir), for --threshold-data."""
    frames = every_frame(root, classes)
    images = PngFrames(root, frames)
    props = cached_props(session, images, f"thresholds_{root.name}", a.work_dir, a.proposal_threshold)
    return frames, images, [(c[:a.max_proposals], s[:a.max_proposals], b[:a.max_proposals]) for c, s, b in props]


def extra_description(root: Path) -> str:
    spec = json.loads((root / "dataset.json").read_text())
    first = spec["spec"]["first_seed"]
    return f"{root}: {spec['frames']} frames, seeds {first}..{first + spec['spec']['units'] - 1}"


# ---------------------------------------------------------------- the model

def build_model(num_classes: int, widths, torch):
    nn = torch.nn
    layers, c = [], 3
    for w in widths:
        layers += [nn.Conv2d(c, w, 3, 1, 1, bias=False), nn.BatchNorm2d(w), nn.ReLU(inplace=True),
                   nn.Conv2d(w, w, 3, 2, 1, bias=False), nn.BatchNorm2d(w), nn.ReLU(inplace=True)]
        c = w
    layers += [nn.AdaptiveAvgPool2d(1), nn.Flatten(), nn.Linear(c, num_classes + 1)]

    class Verifier(nn.Module):
        def __init__(self):
            super().__init__()
            self.body = nn.Sequential(*layers)

        def forward(self, crops):
            # RGB 0..1 in; the graph normalises and gives class probabilities.
            return torch.softmax(self.body((crops - 0.45) / 0.25), dim=1)

        def logits(self, crops):
            return self.body((crops - 0.45) / 0.25)

    return Verifier()


def init_from_onnx(model, path: Path, torch, crops):
    """Load an exported verifier's weights, for machines without the checkpoints. The
    export folds each batch norm into its conv, so each ONNX Conv's weight goes into the
    matching Conv2d and its batch norm is rebuilt to give the same function on the data:
    the conv's output mean and variance over `crops` (a sample of training crops) become
    the running statistics and the scale, and mean + the folded bias the shift. The model
    then computes what the export did (exactly in eval mode, nearly with batch statistics)
    and trains as usual. The Gemm goes into the Linear."""
    import onnx
    from onnx import numpy_helper

    g = onnx.load(str(path)).graph
    weights = {i.name: numpy_helper.to_array(i) for i in g.initializer}
    convs = [n for n in g.node if n.op_type == "Conv"]
    gemms = [n for n in g.node if n.op_type == "Gemm"]
    nn = torch.nn
    mods = list(model.body)
    conv_mods = [(m, mods[i + 1]) for i, m in enumerate(mods) if isinstance(m, nn.Conv2d)]
    linear = [m for m in mods if isinstance(m, nn.Linear)]
    if len(convs) != len(conv_mods) or len(gemms) != 1 or len(linear) != 1:
        sys.exit(f"{path}: {len(convs)} convs and {len(gemms)} gemms, but --widths makes "
                 f"{len(conv_mods)} convs and one linear layer")
    biases = []
    with torch.no_grad():
        for node, (conv, bn) in zip(convs, conv_mods):
            w, b = weights[node.input[1]], weights[node.input[2]]
            if tuple(w.shape) != tuple(conv.weight.shape):
                sys.exit(f"{path}: conv {node.name} has shape {w.shape}, the model wants {tuple(conv.weight.shape)}")
            conv.weight.copy_(torch.from_numpy(w.copy()))
            # Identity for now: the export's function, layer by layer, for the statistics.
            bn.running_mean.zero_()
            bn.running_var.fill_(1.0 - bn.eps)
            bn.weight.fill_(1.0)
            bn.bias.copy_(torch.from_numpy(b.copy()))
            biases.append(torch.from_numpy(b.copy()))
        gw, gb = weights[gemms[0].input[1]], weights[gemms[0].input[2]]
        transposed = any(a.name == "transB" and a.i == 1 for a in gemms[0].attribute)
        linear[0].weight.copy_(torch.from_numpy((gw if transposed else gw.T).copy()))
        linear[0].bias.copy_(torch.from_numpy(gb.copy()))
        stats = []
        hooks = [conv.register_forward_hook(
            lambda _m, _i, out: stats.append((out.mean(dim=(0, 2, 3)), out.var(dim=(0, 2, 3)))))
            for conv, _ in conv_mods]
        model.eval()
        model(to_tensor(crops, torch))
        for h in hooks:
            h.remove()
        for (conv, bn), (mean, var), b in zip(conv_mods, stats, biases):
            bn.running_mean.copy_(mean)
            bn.running_var.copy_(var)
            bn.weight.copy_(torch.sqrt(var + bn.eps))
            bn.bias.copy_(mean + b)
        model.train()


def augment(x, rng, torch):
    n = x.shape[0]
    flip = torch.from_numpy(rng.random(n) < 0.5)
    x[flip] = x[flip].flip(3)
    return ds.photometric_jitter(x, rng, torch, gain=(0.65, 1.35), contrast=(0.7, 1.3), colour=(0.88, 1.12), noise=0.03)

def to_tensor(crops, torch):
    return torch.from_numpy(np.ascontiguousarray(crops)).permute(0, 3, 1, 2).float().div_(255.0)


def predict(model, crops, torch, batch=512):
    model.eval()
    out = []
    with torch.no_grad():
        for i in range(0, len(crops), batch):
            out.append(model(to_tensor(crops[i:i + batch], torch)).numpy())
    model.train()
    return np.concatenate(out) if out else np.zeros((0, 1), np.float32)


# ---------------------------------------------------------------- the cascade on val

def cascade(props, probs_per_frame, num_classes, power=0.0):
    """Per frame: each peak re-classed by the verifier (its best target class, scored by
    that probability times the peak's first-stage score to `power`: the two stages see
    different things, the whole frame and the crop), then class-agnostic NMS (a box whose centre lies in a better one's
    box, or IoU >= 0.3, is dropped). Returns evaluate.py's (classes, scores, boxes)."""
    out = []
    for (_, first, boxes), probs in zip(props, probs_per_frame):
        if not len(boxes):
            out.append((np.zeros(0, int), np.zeros(0, np.float32), np.zeros((0, 4), np.float32)))
            continue
        cls = probs[:, :num_classes].argmax(1)
        sc = probs[np.arange(len(cls)), cls] * np.power(np.asarray(first, np.float32), power)
        keep = []
        for k in np.argsort(-sc, kind="stable"):
            b = boxes[k]
            c = ((b[0] + b[2]) / 2, (b[1] + b[3]) / 2)
            dup = False
            for j in keep:
                a = boxes[j]
                inside = a[0] <= c[0] <= a[2] and a[1] <= c[1] <= a[3]
                if inside or ev.iou(a, b[None])[0] >= 0.3:
                    dup = True
                    break
            if not dup:
                keep.append(k)
        keep = np.array(keep, int)
        out.append((cls[keep], sc[keep], boxes[keep]))
    return out


def per_class_false(dets, frames, num_classes, threshold):
    """Recall (primary) per class and false detections per class per 100 looks, all
    detections at or above one threshold."""
    fp = np.zeros(num_classes)
    for (cls, sc, boxes), f in zip(dets, frames):
        keep = sc >= threshold
        for c in range(num_classes):
            sel = keep & (cls == c)
            m, t, p = ev.match((cls[sel], sc[sel], boxes[sel]), f, 0.0)
            fp[c] += p
    return fp * 100.0 / max(len(frames), 1)


# Fine throughout (times the first stage's score to a power, the scores spread lower), and
# finer near the top, where label smoothing (0.05) puts the confident probabilities.
GRID = [round(0.1 + 0.01 * i, 3) for i in range(80)] + [round(0.9 + 0.0025 * i, 4) for i in range(40)]


def choose(dets, frames, classes, max_false):
    """Per class, the lowest grid threshold with at most max_false false detections of the
    class per 100 looks; and the val metrics with those thresholds."""
    n = len(classes)
    table = {t: per_class_false(dets, frames, n, t) for t in GRID}
    chosen = []
    for c in range(n):
        ok = [t for t in GRID if table[t][c] <= max_false]
        chosen.append(min(ok) if ok else GRID[-1])
    thr = np.array(chosen, np.float32)
    applied = []
    for cls, sc, boxes in dets:
        keep = sc >= thr[cls] if len(cls) else np.zeros(0, bool)
        applied.append((cls[keep], sc[keep], boxes[keep]))
    m = ev.metrics_at(applied, frames, classes, 0.0)
    m["false_per_100_looks_by_class"] = {c: float(table[chosen[i]][i]) for i, c in enumerate(classes)}
    m["false_per_100_looks"] = float(sum(m["false_per_100_looks_by_class"].values()))
    return chosen, m


def view_probs(model, images, props, views, torch, width):
    """Each proposal's probabilities averaged over the test views (as the Rust verifier's
    average_views), with the frame each came from."""
    crops = {v: [] for v in range(len(views))}
    owners = []
    for fi, (_, _, boxes) in enumerate(props):
        img = np.asarray(images[fi])
        for b in boxes:
            for v, (factor, mirror) in enumerate(views):
                c = cut(img, b, factor)
                crops[v].append(c[:, ::-1] if mirror else c)
            owners.append(fi)
    if not owners:
        return np.zeros((0, width)), np.zeros(0, int)
    probs = sum(predict(model, np.stack(crops[v]), torch) for v in range(len(views))) / len(views)
    return probs, np.array(owners, int)


def evaluate_cascade(model, frames, images, props, classes, torch, max_false, power, views=((SIDE_FACTOR, False),)):
    probs, owners = view_probs(model, images, props, list(views), torch, len(classes) + 1)
    per_frame = [probs[owners == fi] for fi in range(len(props))]
    dets = cascade(props, per_frame, len(classes), power)
    return choose(dets, frames, classes, max_false)


# ---------------------------------------------------------------- main

def cached_props(session, images, split, work, threshold):
    path = work / f"proposals_{split}_{threshold:g}.npz"
    if path.exists():
        z = np.load(path, allow_pickle=True)
        return list(z["props"])
    props = proposals(session, images, threshold)
    arr = np.empty(len(props), dtype=object)
    for i, p in enumerate(props):
        arr[i] = p
    np.savez(path, props=arr)
    return props


def main(argv=None):
    global LOG_PATH
    a = parse_args(argv)
    a.work_dir.mkdir(parents=True, exist_ok=True)
    a.frames_dir.mkdir(parents=True, exist_ok=True)
    LOG_PATH = a.work_dir / "train.log"
    import torch

    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)
    info, classes, splits = ds.read_dataset(a.data)
    w, h = info["width"], info["height"]
    # Only val is cached in --frames-dir (it is evaluated every --eval-every steps); the
    # train frames are read once or twice, for their peaks and crops, so from the PNGs.
    imgs = {"train": PngFrames(a.data, splits["train"]),
            "val": ds.frame_cache(a.data, splits["val"], a.frames_dir, "val", w, h)}
    session = ort_session(a.proposal_model, a.threads)
    props = {s: cached_props(session, imgs[s], s, a.work_dir, a.proposal_threshold) for s in ("train", "val")}
    for s in ("train", "val"):
        log(f"{s}: {len(props[s])} frames, {np.mean([len(p[0]) for p in props[s]]):.1f} proposals per frame "
            f"at {a.proposal_threshold}")
    # Evaluated as the Rust side runs it: the best --max-proposals peaks of each frame.
    val_props = [(c[:a.max_proposals], s[:a.max_proposals], b[:a.max_proposals]) for c, s, b in props["val"]]
    widths = [int(x) for x in a.widths.split(",")]
    model = build_model(len(classes), widths, torch)
    ckpt = a.work_dir / "ckpt.pt"
    if a.init_onnx and not a.resume:
        sample = rng.choice(len(props["train"]), 64, replace=False)
        crops = np.stack([cut(imgs["train"][i], box) for i in sample for box in props["train"][i][2][:16]])
        init_from_onnx(model, a.init_onnx, torch, crops)
        log(f"started from {a.init_onnx} (batch norm rebuilt from {len(crops)} training crops)")
    elif a.export_only or a.resume:
        model.load_state_dict(torch.load(ckpt)["model"])
    if not a.export_only:
        set_path = a.work_dir / "train_set.npz"
        if set_path.exists():
            z = np.load(set_path)
            crops, labels, groups = z["crops"], z["labels"], z["groups"]
        else:
            crops, labels, groups = build_set(splits["train"], imgs["train"], props["train"], len(classes),
                                              a.positive_copies, rng)
            np.savez(set_path, crops=crops, labels=labels, groups=groups)
        for root in a.extra:
            more = extra_set(root, session, a, classes, rng)
            log(f"--extra {root}: {len(more[1])} crops")
            crops, labels, groups = (np.concatenate([old, new]) for old, new in zip((crops, labels, groups), more))
        log(f"train set: {len(labels)} crops; by group {np.bincount(groups).tolist()}; "
            f"by label {np.bincount(labels, minlength=len(classes) + 1).tolist()}")
        train(model, crops, labels, groups, a, rng, torch, classes, splits["val"], imgs["val"], val_props)
        torch.save({"model": model.state_dict(), "widths": widths}, ckpt)
    if a.threshold_data:
        frames, images, props = threshold_looks(a.threshold_data, session, a, classes)
    else:
        frames, images, props = splits["val"], imgs["val"], val_props
    chosen, m = evaluate_cascade(model, frames, images, props, classes, torch, a.max_false, a.proposal_score_power,
                                 a.views)
    m["looks"] = len(frames)
    log(f"{a.threshold_data or 'val'} cascade: " + ev.summary_line(m) + f" false/100 looks {m['false_per_100_looks']:.2f}")
    log("class thresholds " + json.dumps(dict(zip(classes, chosen))))
    export(model, classes, chosen, m, a, info, splits, argv, torch)


def train(model, crops, labels, groups, a, rng, torch, classes, val_frames, val_images, val_props):
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=1e-4)
    by_group = [np.flatnonzero(groups == g) for g in range(3)]
    share = np.array([0.45, 0.4, 0.15])
    t0 = time.time()
    budget = a.time_budget_min * 60
    step = 0
    nn = torch.nn
    loss_fn = nn.CrossEntropyLoss(label_smoothing=0.05)
    while step < a.steps:
        elapsed = time.time() - t0
        if elapsed > budget:
            log(f"time budget reached at step {step}")
            break
        progress = max(step / a.steps, elapsed / budget)
        lr = a.lr * (min(1.0, (step + 1) / 200)) * 0.5 * (1 + math.cos(math.pi * min(progress, 1.0)))
        for g in opt.param_groups:
            g["lr"] = lr
        counts = rng.multinomial(a.batch, share)
        idx = np.concatenate([rng.choice(by_group[g], counts[g]) for g in range(3) if len(by_group[g])])
        x = augment(to_tensor(crops[idx], torch), rng, torch)
        y = torch.from_numpy(labels[idx])
        loss = loss_fn(model.logits(x), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
        step += 1
        if step % 50 == 0:
            log(f"step {step} loss {loss.item():.4f} lr {lr:.2e} {step / (time.time() - t0):.2f} steps/s")
        if step % a.eval_every == 0:
            chosen, m = evaluate_cascade(model, val_frames, val_images, val_props, classes, torch, a.max_false,
                                         a.proposal_score_power)
            log(f"eval step {step}: " + ev.summary_line(m) + f" false/100 looks {m['false_per_100_looks']:.2f}"
                + " thresholds " + json.dumps(chosen))
            torch.save({"model": model.state_dict()}, a.work_dir / "ckpt.pt")


def export(model, classes, chosen, m, a, info, splits, argv, torch):
    import onnx

    a.out_dir.mkdir(parents=True, exist_ok=True)
    path = a.out_dir / f"{NAME}.onnx"
    model.eval()
    dummy = torch.rand(4, 3, CROP, CROP)
    torch.onnx.export(model, dummy, str(path), input_names=["crops"], output_names=["probs"],
                      dynamic_axes={"crops": {0: "n"}, "probs": {0: "n"}}, opset_version=17, dynamo=False)
    onnx.checker.check_model(onnx.load(str(path)))
    sess = ort_session(path, 2)
    with torch.no_grad():
        ref = model(dummy).numpy()
    got = sess.run(["probs"], {"crops": dummy.numpy()})[0]
    diff = float(np.abs(ref - got).max())
    x = np.random.rand(a.max_proposals, 3, CROP, CROP).astype(np.float32)
    for _ in range(3):
        sess.run(["probs"], {"crops": x})
    t0 = time.time()
    for _ in range(20):
        sess.run(["probs"], {"crops": x})
    ms = (time.time() - t0) / 20 * 1000
    params = sum(p.numel() for p in model.parameters())
    cmd = "python training/targets/verifier.py " + " ".join(shlex.quote(s) for s in (argv or sys.argv[1:]))
    toml = [
        f"# Sidecar of {NAME}.onnx (see docs/DATA.md, ONNX model contracts); written by training/targets/verifier.py.",
        "format = 1",
        "classes = " + json.dumps(classes + ["background"]),
        "",
        "[model]",
        'name = "target-verifier"',
        'kind = "crop-classifier"',
        "opset = 17",
        f'description = "the second stage of the target detector: a {params}-parameter CNN (batch norm) that '
        f're-classes each first-stage peak from a {CROP}x{CROP} crop around it, or calls it background"',
        "",
        "[[inputs]]",
        'name = "crops"',
        'dtype = "float32"',
        f'shape = ["n", 3, {CROP}, {CROP}]',
        'description = "RGB, 0..1, CHW; the crop rule is [config]; the graph normalises"',
        "",
        "[[outputs]]",
        'name = "probs"',
        'dtype = "float32"',
        f'shape = ["n", {len(classes) + 1}]',
        'description = "softmax over the classes, background last"',
        "",
        "[thresholds]",
        "class_thresholds = " + json.dumps(chosen),
        f"proposal_threshold = {a.proposal_threshold}",
        f"max_proposals = {a.max_proposals}",
        f"proposal_score_power = {a.proposal_score_power}",
        f"max_false_per_100_looks = {a.max_false}",
        "",
        "[config]",
        f"crop = {CROP}",
        f"side_factor = {SIDE_FACTOR}",
        f"side_min = {SIDE_MIN}",
        f"side_max = {SIDE_MAX}",
        "views = [" + ", ".join(f"{{ side_factor = {f}, mirror = {str(m).lower()} }}" for f, m in a.views) + "]",
        'crop_rule = "square of side clamp(side_factor * max(w, h), side_min, side_max) on the box centre, '
        'bilinear samples at x0 + (u + 0.5) * side / crop - 0.5, black outside the frame"',
        'views_rule = "each proposal is cut once per view (side_factor in place of the rule\'s, columns reversed '
        'when mirror) and the views\' probabilities are averaged"',
        'nms = "class-agnostic: a peak whose centre lies in a better one\'s box, or IoU >= 0.3, is dropped"',
        "",
        "[training]",
        f'command = "{cmd}"',
        f'description = "{a.data}: {sum(len(v) for v in splits.values())} frames, seeds '
        f'{info["spec"]["first_seed"]}..{info["spec"]["first_seed"] + info["spec"]["units"] - 1}'
        + "".join(f"; --extra {extra_description(e)}" for e in a.extra) + '"',
        f'proposal_model = "{a.proposal_model.name}"',
        f"seed = {a.seed}",
        "",
        "[metrics]",
        f'looks = "{a.threshold_data or a.data}: {"every frame" if a.threshold_data else "the val split"}, {m["looks"]} looks"',
        'primary = "targets with pixels >= 16 and distance <= 2.5 m"',
        f"recall = {m['recall']:.4f}",
        f"targets = {m['targets']}",
        f"precision = {m['precision']:.4f}",
        f"false_per_100_looks = {m['false_per_100_looks']:.3f}",
        f"recall_all = {m['all']['recall']:.4f}",
        f"params = {params}",
        f"size_mb = {path.stat().st_size / 1e6:.4f}",
        f"ort_ms_{a.max_proposals}_crops = {ms:.3f}",
        f"ort_check_max_abs_diff = {diff:.3e}",
        "",
        "[metrics.recall_by_class]",
    ]
    toml += [f"{c} = {v if v is not None else 0:.4f}" for c, v in m["recall_by_class"].items()]
    toml += ["", "[metrics.false_per_100_looks_by_class]"]
    toml += [f"{c} = {v:.3f}" for c, v in m["false_per_100_looks_by_class"].items()]
    toml += ["", "[metrics.recall_by_pixels]"]
    toml += [f'"{k}" = {v if v is not None else 0:.4f}' for k, v in m["recall_by_pixels"].items()]
    toml += ["", "[metrics.recall_by_distance]"]
    toml += [f'"{k}" = {v if v is not None else 0:.4f}' for k, v in m["recall_by_distance"].items()]
    (a.out_dir / f"{NAME}.toml").write_text("\n".join(toml) + "\n")
    log(f"exported {path} ({path.stat().st_size / 1e6:.2f} MB, {ms:.1f} ms per {a.max_proposals} crops, "
        f"max diff {diff:.1e})")


if __name__ == "__main__":
    main()
