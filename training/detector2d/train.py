#!/usr/bin/env python3
"""Train garvey's 2D detector from scratch on simulator renders and export it to ONNX.

A torchvision Faster R-CNN with a tiny 5-layer backbone (stride 16, 128 channels), one
feature map, 15 anchors per cell and a 256-wide RoI head, at a fixed 320x240 input.
No pretrained weights: everything is learnt from `garvey sim export` frames.

Two commands reproduce the committed model (data made on the first run of each, then
reused; the committed one ran on a shared 2-core CPU, see its sidecar's [training] notes):

    nice -n 15 python training/detector2d/train.py --sim-frames 1500 --steps 10000 --threads 1 --fp32-weights
    nice -n 15 python training/detector2d/train.py --sim-frames 4000 --sim-seed 5000 --steps 14000 --threads 1 --fp32-weights

(the committed model: 10,000 steps of batch 4 on 1,500 frames, resumed several times over
sessions 2-5 with changing step targets, which restart the cosine schedule; then 4,000
more on 4,000 frames of today's generator, a different seed, in session 6. The second
command resumes the first's checkpoint. `--fp32-weights` because float16 weights lost
confident detections in the export check)

A fresh machine has no checkpoint, only the committed export: `--init-onnx
assets/models/detector2d.onnx` starts from its weights (batch norms folded at export come
back as fixed affines), and a larger `--width/--height` widens the anchors (512 px from
640x480 on) with the new sizes copied from the largest trained one.

Runs in the background-friendly way: checkpoints every --ckpt-every steps into
--work-dir and resumes from the last one; `--export-only` evaluates and exports the
last checkpoint. Uses CUDA when present, else CPU. Writes
assets/models/detector2d.onnx and detector2d.toml (sidecar with measured metrics), or
--out and its .toml.

`--data DIR --format sunrgbd` trains on the real SUN RGB-D as the Frustum PointNets
toolbox exports it (docs/DATA.md): its train_data_idx.txt / val_data_idx.txt (the val
split is then the test split), raw class names through assets/class_aliases.toml,
frames of any size resized, boxes with them, to --width x --height; unknown classes and
malformed label lines are skipped and counted in one skip report. For a quick check:

    python training/detector2d/train.py --data DIR --format sunrgbd --steps 2 --batch 2 \
        --eval-frames 2 --min-class-count 2 --threads 1 --fp32-weights \
        --work-dir /tmp/d2d --out /tmp/d2d/detector2d.onnx
"""
from __future__ import annotations

import argparse
import json
import math
import random
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sunrgbd  # noqa: E402

REPO = sunrgbd.REPO


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, help="an existing SUN RGB-D-layout export (default: made with --sim-frames)")
    sunrgbd.add_format_option(p)
    p.add_argument("--sim-frames", type=int, default=4000, help="frames to export when --data is not given")
    p.add_argument("--sim-seed", type=int, default=1000)
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=240)
    p.add_argument("--work-dir", type=Path, default=Path("/work/data/detector2d"))
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--time-budget-h", type=float, default=None,
                   help="also stop after this many hours of training (summed over resumes); the learning-rate "
                        "schedule follows whichever of steps and time runs out first, so a run on a shared CPU "
                        "still anneals before its deadline")
    p.add_argument("--batch", type=int, default=4)
    p.add_argument("--lr", type=float, default=2e-3)
    p.add_argument("--ckpt-every", type=int, default=200)
    p.add_argument("--min-class-count", type=int, default=30, help="classes with fewer train labels are not detected")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--export-only", action="store_true")
    p.add_argument("--init-onnx", type=Path, default=None,
                   help="with no checkpoint in --work-dir, start from the weights of an exported detector (the "
                        "committed assets/models/detector2d.onnx: its batch norms were folded into the convolutions "
                        "at export, so they restart as identities carrying the folded bias) instead of from scratch")
    p.add_argument("--fp32-weights", action="store_true",
                   help="keep float32 weights in the ONNX file (twice the size; exactly torch's numbers)")
    p.add_argument("--eval-frames", type=int, default=300)
    p.add_argument("--rpn-pre-nms-test", type=int, default=300,
                   help="RPN proposals kept before NMS at inference (baked into the export; the weights do not depend on it)")
    p.add_argument("--rpn-post-nms-test", type=int, default=100,
                   help="RPN proposals passed to the box head at inference (baked into the export)")
    p.add_argument("--detections-per-img", type=int, default=50, help="most detections per image (baked into the export)")
    p.add_argument("--out", type=Path, default=REPO / "assets" / "models" / "detector2d.onnx",
                   help="the ONNX file; its sidecar is written beside it (.toml)")
    return sunrgbd.parse_args_with_format(p)


def anchor_sizes(width: int, height: int) -> tuple[int, ...]:
    """Anchor sizes, pixels: 16 to 256 at 320x240, and 512 too from 640x480 on, where the
    nearest furniture fills the image."""
    return (16, 32, 64, 128, 256) + ((512,) if min(width, height) >= 480 else ())


def build_model(num_classes: int, width: int, height: int, pre_nms_test: int = 300, post_nms_test: int = 100,
                detections: int = 50):
    import torch.nn as nn
    from torchvision.models.detection import FasterRCNN
    from torchvision.models.detection.anchor_utils import AnchorGenerator
    from torchvision.models.detection.faster_rcnn import TwoMLPHead
    from torchvision.ops import MultiScaleRoIAlign

    def block(i, o, s):
        return nn.Sequential(nn.Conv2d(i, o, 3, s, 1, bias=False), nn.BatchNorm2d(o), nn.ReLU(inplace=True))

    # Few layers at high resolution: on a shared 2-core CPU the early, wide tensors cost
    # the most (memory-bound BN/ReLU), so the stem narrows fast.
    backbone = nn.Sequential(
        block(3, 16, 2), block(16, 32, 2), block(32, 64, 2), block(64, 96, 2), block(96, 128, 1),
    )
    backbone.out_channels = 128
    anchors = AnchorGenerator(sizes=(anchor_sizes(width, height),), aspect_ratios=((0.5, 1.0, 2.0),))
    roi = MultiScaleRoIAlign(featmap_names=["0"], output_size=7, sampling_ratio=2)
    head = TwoMLPHead(128 * 7 * 7, 256)
    model = FasterRCNN(
        backbone,
        num_classes=num_classes + 1,
        min_size=min(width, height), max_size=max(width, height),
        rpn_anchor_generator=anchors, box_roi_pool=roi, box_head=head,
        rpn_pre_nms_top_n_train=600, rpn_post_nms_top_n_train=300,
        rpn_pre_nms_top_n_test=pre_nms_test, rpn_post_nms_top_n_test=post_nms_test,
        rpn_batch_size_per_image=128, box_batch_size_per_image=128,
        box_score_thresh=0.01, box_nms_thresh=0.5, box_detections_per_img=detections,
    )
    # TwoMLPHead's output width is 256; the default predictor assumed 1024.
    from torchvision.models.detection.faster_rcnn import FastRCNNPredictor

    model.roi_heads.box_predictor = FastRCNNPredictor(256, num_classes + 1)
    return model


def remap_anchors(v: np.ndarray, sizes: int, per: int) -> np.ndarray:
    """An RPN output layer trained with fewer anchor sizes, widened to `sizes` per aspect
    ratio (torchvision orders anchors ratio-major, size-minor); each added, larger size
    starts as a copy of the largest trained one."""
    old = v.shape[0] // per // 3
    v = v.reshape(3, old, per, *v.shape[1:])
    v = np.concatenate([v] + [v[:, -1:]] * (sizes - old), axis=1)
    return v.reshape(3 * sizes * per, *v.shape[3:])


def load_onnx_weights(model, path: Path, torch):
    """Copies an exported detector's weights into `model` (same architecture and classes).

    Export folds each backbone BatchNorm into its convolution, so the convolution takes the
    folded weight and the BatchNorm becomes the identity (scale 1, mean 0, variance 1 - eps)
    carrying the folded bias: the same function in eval mode."""
    import onnx
    from onnx import numpy_helper

    m = onnx.load(str(path))
    named = {t.name: numpy_helper.to_array(t).astype(np.float32) for t in m.graph.initializer}
    state = model.state_dict()
    per_anchor = {"rpn.head.cls_logits": 1, "rpn.head.bbox_pred": 4}
    for k, v in named.items():
        if not (k.startswith("m.") and k[2:] in state):
            continue
        want = tuple(state[k[2:]].shape)
        head = k[2:].rsplit(".", 1)[0]
        if want != v.shape and head in per_anchor:
            v = remap_anchors(v, want[0] // per_anchor[head] // 3, per_anchor[head])
        assert want == v.shape, f"{path}: {k} has shape {v.shape}, the model {want}"
        state[k[2:]] = torch.from_numpy(np.ascontiguousarray(v))
    # Backbone convolutions in graph order: (weight, bias) pairs the exporter renamed.
    folded = [n.input[1:3] for n in m.graph.node if n.op_type == "Conv" and n.input[1] in named
              and not n.input[1].startswith("m.")]
    blocks = [b for b in model.backbone]
    assert len(folded) == len(blocks), f"{path}: {len(folded)} folded convolutions, the backbone has {len(blocks)}"
    for i, ((w, b), block) in enumerate(zip(folded, blocks)):
        bn = block[1]
        state[f"backbone.{i}.0.weight"] = torch.from_numpy(named[w])
        state[f"backbone.{i}.1.weight"] = torch.ones_like(bn.weight)
        state[f"backbone.{i}.1.bias"] = torch.from_numpy(named[b])
        state[f"backbone.{i}.1.running_mean"] = torch.zeros_like(bn.running_mean)
        state[f"backbone.{i}.1.running_var"] = torch.full_like(bn.running_var, 1.0 - bn.eps)
    model.load_state_dict(state)


def choose_classes(data, min_count: int) -> list[str]:
    counts: dict[str, int] = {}
    for i in data.ids("train"):
        for l in data.labels(i):
            counts[l.classname] = counts.get(l.classname, 0) + 1
    return [n for n, kind in sunrgbd.taxonomy_objects() if kind != "target" and counts.get(n, 0) >= min_count]


class Frames:
    """Images and 2D targets of one split, loaded lazily and cached in memory as uint8.
    With `size` (width, height), images of another size are resized to it, boxes too."""

    def __init__(self, data, split: str, classes: list[str], size: tuple[int, int] | None = None):
        self.data = data
        self.ids = data.ids(split)
        self.index = {c: i + 1 for i, c in enumerate(classes)}
        self.size = size
        self.cache: dict[int, tuple] = {}

    def get(self, i: int):
        if i not in self.cache:
            img = self.data.image(i)
            known = [l for l in self.data.labels(i) if l.classname in self.index]
            boxes = np.array([l.box2d for l in known], np.float32).reshape(-1, 4)
            labels = np.array([self.index[l.classname] for l in known], np.int64)
            if self.size and img.shape[:2] != (self.size[1], self.size[0]):
                img, boxes = resized(img, boxes, self.size)
            big = (boxes[:, 2] - boxes[:, 0] >= 2) & (boxes[:, 3] - boxes[:, 1] >= 2)
            self.cache[i] = (img, boxes[big], labels[big])
        return self.cache[i]


def resized(img: np.ndarray, boxes: np.ndarray, size: tuple[int, int]):
    """An image stretched to `size` (width, height) and its pixel-edge boxes with it: the
    exported graph takes one fixed size, and the runtime stretches frames to it."""
    from PIL import Image

    h, w = img.shape[:2]
    out = np.asarray(Image.fromarray(img).resize(size, Image.BILINEAR))
    scale = np.array([size[0] / w, size[1] / h, size[0] / w, size[1] / h], np.float32)
    return out, boxes * scale


def train_mode(model):
    """Training mode, with the backbone's batch norms kept as fixed affines when the model
    started from an export (`frozen_bn`): their statistics were folded away, and batch-4
    statistics would not bring them back."""
    model.train()
    if getattr(model, "frozen_bn", False):
        for mod in model.backbone.modules():
            if mod.__class__.__name__ == "BatchNorm2d":
                mod.eval()


def to_tensor(img, torch):
    return torch.from_numpy(np.ascontiguousarray(img)).permute(2, 0, 1).float() / 255.0


def voc_ap(rec, prec):
    mrec = np.concatenate(([0.0], rec, [1.0]))
    mpre = np.concatenate(([0.0], prec, [0.0]))
    for i in range(len(mpre) - 2, -1, -1):
        mpre[i] = max(mpre[i], mpre[i + 1])
    idx = np.where(mrec[1:] != mrec[:-1])[0]
    return float(np.sum((mrec[idx + 1] - mrec[idx]) * mpre[idx + 1]))


def iou(a, b):
    iw = np.clip(np.minimum(a[2], b[:, 2]) - np.maximum(a[0], b[:, 0]), 0, None)
    ih = np.clip(np.minimum(a[3], b[:, 3]) - np.maximum(a[1], b[:, 1]), 0, None)
    inter = iw * ih
    ua = (a[2] - a[0]) * (a[3] - a[1]) + (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1]) - inter
    return inter / np.maximum(ua, 1e-9)


def evaluate(model, frames: Frames, classes, torch, limit: int, score_threshold: float = 0.05):
    """2D AP@0.5 (VOC all-point) and recall at the score threshold, per class."""
    model.eval()
    dets = {c: [] for c in range(1, len(classes) + 1)}
    gts: dict[int, dict[int, np.ndarray]] = {c: {} for c in dets}
    npos = {c: 0 for c in dets}
    ids = frames.ids[:limit]
    t0 = time.time()
    with torch.no_grad():
        for i in ids:
            img, boxes, labels = frames.get(i)
            out = model([to_tensor(img, torch)])[0]
            for c in dets:
                g = boxes[labels == c]
                gts[c][i] = g
                npos[c] += len(g)
            for b, l, s in zip(out["boxes"].numpy(), out["labels"].numpy(), out["scores"].numpy()):
                if s >= score_threshold:
                    dets[int(l)].append((i, float(s), b))
    ms = (time.time() - t0) / max(len(ids), 1) * 1000
    ap, recall = {}, {}
    for c in dets:
        if npos[c] == 0:
            continue
        d = sorted(dets[c], key=lambda x: -x[1])
        used = {i: np.zeros(len(g), bool) for i, g in gts[c].items()}
        tp = np.zeros(len(d))
        for k, (i, s, b) in enumerate(d):
            g = gts[c].get(i, np.zeros((0, 4)))
            if len(g):
                o = iou(b, g)
                j = int(np.argmax(o))
                if o[j] >= 0.5 and not used[i][j]:
                    used[i][j] = True
                    tp[k] = 1
        fp = 1 - tp
        tpc, fpc = np.cumsum(tp), np.cumsum(fp)
        rec = tpc / npos[c]
        prec = tpc / np.maximum(tpc + fpc, 1e-9)
        name = classes[c - 1]
        ap[name] = voc_ap(rec, prec) if len(d) else 0.0
        recall[name] = float(rec[-1]) if len(d) else 0.0
    train_mode(model)
    return {"ap2d": ap, "recall2d": recall, "npos": {classes[c - 1]: n for c, n in npos.items() if n},
            "map2d": float(np.mean(list(ap.values()))) if ap else 0.0, "torch_ms_per_frame": ms, "frames": len(ids)}


def export(model, classes, args, metrics, root: Path, test: Frames, torch):
    model.eval()
    w = sunrgbd.single_image(model, torch)
    x = torch.rand(3, args.height, args.width)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    torch.onnx.export(
        w, (x,), str(args.out), input_names=["image"], output_names=["boxes", "labels", "scores"],
        dynamic_axes={"boxes": {0: "detections"}, "labels": {0: "detections"}, "scores": {0: "detections"}},
        opset_version=17, dynamo=False,
    )
    # float16 weights (cast back to float32 in the graph): half the file; the arithmetic
    # stays float32, but the rounded weights move scores and boxes slightly.
    sys.path.insert(0, str(REPO / "training"))
    import onnx
    from onnx_fp16_weights import compress

    if not args.fp32_weights:
        m = onnx.load(str(args.out))
        compress(m)
        onnx.save(m, str(args.out))
    import onnxruntime as ort

    sess = ort.InferenceSession(str(args.out), providers=["CPUExecutionProvider"])
    for i in test.ids[:3]:
        img = to_tensor(test.get(i)[0], torch)
        b, l, s = sess.run(None, {"image": img.numpy()})
        with torch.no_grad():
            tb, tl, ts = w(img)
        # Rounded weights can reorder near-equal scores, so match detections instead of
        # comparing in order: every confident torch detection needs an ONNX one of its
        # class on (nearly) the same box.
        tb, tl, ts = tb.numpy(), tl.numpy(), ts.numpy()
        for box, label in zip(tb[ts >= 0.3], tl[ts >= 0.3]):
            same = b[l == label]
            assert len(same) and iou(box, same).max() >= 0.9, \
                f"frame {i}: the ONNX model lost the torch detection {label} {box}"
    write_sidecar(args, classes, metrics, root, test.data.eval_split())
    print(f"exported {args.out} ({args.out.stat().st_size / 1e6:.1f} MB)", flush=True)


toml_value = sunrgbd.toml_value


def write_sidecar(args, classes, metrics, root: Path, split: str):
    summary = {}
    ds = root / "dataset.toml"
    if ds.exists():
        summary = sunrgbd.tomllib.loads(ds.read_text())
    description = (f"garvey sim export, {summary.get('frames', '?')} frames at {args.width}x{args.height}, "
                   f"seed {args.sim_seed}, splits by building")
    command = (f'python training/detector2d/train.py --sim-frames {args.sim_frames}' + (f' --sim-seed {args.sim_seed}' if args.sim_seed != 1000 else '')
               + f' --steps {args.steps}' + (f' --time-budget-h {args.time_budget_h}' if args.time_budget_h else '') + (' --fp32-weights' if args.fp32_weights else ''))
    if args.format == "sunrgbd":
        description = f"SUN RGB-D toolbox export {root}, frames resized to {args.width}x{args.height}"
        command = f"python training/detector2d/train.py --data {root} --format sunrgbd --steps {args.steps}"
    lines = [
        "# Sidecar of detector2d.onnx (see shared/DATA.md, ONNX model contracts).",
        "format = 1",
        f"classes = {toml_value(classes)}",
        "",
        "[model]",
        'name = "detector2d-tiny-frcnn"',
        'kind = "faster_rcnn"',
        "opset = 17",
        f'description = "torchvision Faster R-CNN, tiny 5-layer backbone (stride 16), trained from scratch on {"SUN RGB-D" if args.format == "sunrgbd" else "garvey sim renders"}"',
        "",
        *sunrgbd.detector_io_lines(args.width, args.height, '"1-based index into classes (0 is background)"'),
        "[thresholds]",
        "score_threshold = 0.05",
        "nms_iou = 0.5",
        "",
        "[config]",
        "label_offset = 1",
        f"input_width = {args.width}",
        f"input_height = {args.height}",
        f"rpn_pre_nms_top_n = {args.rpn_pre_nms_test}",
        f"rpn_post_nms_top_n = {args.rpn_post_nms_test}",
        f"detections_per_image = {args.detections_per_img}",
        "",
        "[training]",
        f"description = {toml_value(description)}",
        f"command = {toml_value(command)}",
        f"steps = {metrics.get('steps', 0)}",
        "",
        "[metrics]",
        f"split = {toml_value(split)}",
        f"eval_frames = {metrics['frames']}",
        f"map2d = {metrics['map2d']:.4f}",
        f"torch_ms_per_frame = {metrics['torch_ms_per_frame']:.1f}",
    ]
    for key in ("ap2d", "recall2d"):
        lines.append("")
        lines.append(f"[metrics.{key}]")
        for k, v in metrics[key].items():
            lines.append(f"{k} = {v:.4f}")
    args.out.with_suffix(".toml").write_text("\n".join(lines) + "\n")


def main():
    args = parse_args()
    import torch

    torch.set_num_threads(args.threads)
    device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    root = args.data or sunrgbd.ensure_sim_export(
        Path(f"/work/data/sim_perception_{args.sim_frames}"), args.sim_frames, args.sim_seed, args.width, args.height, 12000)
    args.work_dir.mkdir(parents=True, exist_ok=True)
    ckpt_path = args.work_dir / "ckpt.pt"
    ckpt = torch.load(ckpt_path, map_location="cpu") if ckpt_path.exists() else None
    init = None
    if not ckpt and args.init_onnx:
        init = sunrgbd.tomllib.loads(args.init_onnx.with_suffix(".toml").read_text())
    data = sunrgbd.open_export(root, args.format)
    classes = ckpt["classes"] if ckpt else init["classes"] if init else choose_classes(data, args.min_class_count)
    print(f"{len(classes)} classes: {classes}", flush=True)
    model = build_model(len(classes), args.width, args.height, args.rpn_pre_nms_test, args.rpn_post_nms_test,
                        args.detections_per_img)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    step = 0
    trained_s = 0.0
    if ckpt:
        model.load_state_dict(ckpt["model"])
        opt.load_state_dict(ckpt["opt"])
        step = ckpt["step"]
        trained_s = ckpt.get("trained_s", 0.0)
        model.frozen_bn = ckpt.get("frozen_bn", False)
        print(f"resumed at step {step} after {trained_s / 3600:.2f} h", flush=True)
    elif init:
        load_onnx_weights(model, args.init_onnx, torch)
        model.frozen_bn = True
        print(f"started from the weights of {args.init_onnx}", flush=True)
    model.to(device)
    size = (args.width, args.height) if args.format == "sunrgbd" else None
    train = Frames(data, "train", classes, size)
    test = Frames(data, "test", classes, size)
    data.done_reading(("train", "test"))
    if not args.export_only:
        rng = random.Random(step)
        ids = [i for i in train.ids if len(train.get(i)[2]) > 0] if len(train.ids) < 3000 else train.ids
        train_mode(model)
        t0, avg = time.time(), None

        def progress():
            p = step / args.steps
            if args.time_budget_h:
                p = max(p, trained_s / (3600 * args.time_budget_h))
            return min(p, 1.0)

        while progress() < 1.0:
            t_step = time.time()
            lr = args.lr * min(1.0, (step + 1) / 300) * (0.5 * (1 + math.cos(math.pi * progress())))
            for g in opt.param_groups:
                g["lr"] = lr
            images, targets = [], []
            for i in rng.sample(ids, args.batch):
                img, boxes, labels = train.get(i)
                img, boxes = img.copy(), boxes.copy()
                if rng.random() < 0.5:  # horizontal flip
                    img = img[:, ::-1]
                    w = img.shape[1]
                    boxes = np.stack([w - boxes[:, 2], boxes[:, 1], w - boxes[:, 0], boxes[:, 3]], 1) if len(boxes) else boxes
                t = to_tensor(img, torch) * rng.uniform(0.8, 1.2)
                images.append(t.clamp(0, 1).to(device))
                targets.append({"boxes": torch.from_numpy(boxes).reshape(-1, 4).to(device),
                                "labels": torch.from_numpy(labels).to(device)})
            losses = model(images, targets)
            loss = sum(losses.values())
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 10.0)
            opt.step()
            step += 1
            trained_s += time.time() - t_step
            avg = loss.item() if avg is None else 0.95 * avg + 0.05 * loss.item()
            if step % 20 == 0:
                parts = " ".join(f"{k[5:]}={v.item():.3f}" for k, v in losses.items())
                print(f"step {step} loss {avg:.3f} ({parts}) lr {lr:.2e} {(time.time() - t0) / 20:.2f}s/step", flush=True)
                t0 = time.time()
            if step % args.ckpt_every == 0 or progress() >= 1.0:
                torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "step": step, "classes": classes,
                            "trained_s": trained_s, "frozen_bn": getattr(model, "frozen_bn", False)},
                           str(ckpt_path) + ".tmp")
                Path(str(ckpt_path) + ".tmp").replace(ckpt_path)
            if step % (args.ckpt_every * 10) == 0:
                m = evaluate(model, test, classes, torch, 100)
                print(f"eval step {step}: map2d {m['map2d']:.3f} recall {json.dumps({k: round(v, 2) for k, v in m['recall2d'].items()})}", flush=True)
    model.to("cpu")
    metrics = evaluate(model, test, classes, torch, args.eval_frames)
    metrics["steps"] = step
    (args.work_dir / "metrics.json").write_text(json.dumps(metrics, indent=1))
    print(json.dumps(metrics), flush=True)
    export(model, classes, args, metrics, root, test, torch)


if __name__ == "__main__":
    main()
