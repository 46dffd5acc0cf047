"""Full-frame evaluation of the target detector and the choice of its score threshold.

Detections are the 3x3-max-pool peaks of the heatmap (model.decode). A detection matches
an unmatched ground-truth target of its class when IoU >= 0.3 or the centres are within
max(6 px, half the target's box diagonal); detections are matched greedily by score, the
best-overlapping candidate first. Every ground-truth target takes part in matching (a
detection of a target under 4 pixels is not a false positive); recall is reported on:

    primary   targets with pixels >= 16 and distance <= 2.5 m (the search's contract)
    all       targets with pixels >= 4
    by pixels 4-16, 16-64, 64-256, 256+
    by distance (targets with pixels >= 16) 0-1, 1-1.5, 1.5-2, 2-2.5, 2.5+ m

Precision and false positives per frame count every detection.
"""
from __future__ import annotations

import math
import time

import numpy as np

THRESHOLDS = [round(0.2 + 0.05 * i, 2) for i in range(15)]  # 0.2 .. 0.9
FP_PER_FRAME_TARGET = 0.01
PIXEL_BINS = [(4, 16), (16, 64), (64, 256), (256, math.inf)]
DISTANCE_BINS = [(0.0, 1.0), (1.0, 1.5), (1.5, 2.0), (2.0, 2.5), (2.5, math.inf)]
PRIMARY_PIXELS = 16
PRIMARY_DISTANCE = 2.5


def bin_name(lo, hi):
    return f"{lo:g}+" if math.isinf(hi) else f"{lo:g}-{hi:g}"


def iou(a, b):
    iw = np.clip(np.minimum(a[2], b[:, 2]) - np.maximum(a[0], b[:, 0]), 0, None)
    ih = np.clip(np.minimum(a[3], b[:, 3]) - np.maximum(a[1], b[:, 1]), 0, None)
    inter = iw * ih
    ua = (a[2] - a[0]) * (a[3] - a[1]) + (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1]) - inter
    return inter / np.maximum(ua, 1e-9)


def detect_frames(model, frames, images, torch, limit=None, min_score=None):
    """Runs the model on whole frames; returns per-frame (classes, scores, boxes) and
    the mean torch milliseconds per frame."""
    from model import decode

    min_score = THRESHOLDS[0] if min_score is None else min_score
    n = len(frames) if limit is None else min(limit, len(frames))
    was_training = model.training
    model.eval()
    out = []
    t0 = time.time()
    with torch.no_grad():
        for i in range(n):
            x = torch.from_numpy(np.array(images[i])).permute(2, 0, 1)[None].float().div_(255.0)
            heat, size, offset = model(x)
            out.append(decode(heat[0], size[0], offset[0], min_score))
    ms = (time.time() - t0) / max(n, 1) * 1000
    model.train(was_training)
    return out, ms


def match(dets, frame, threshold):
    """(matched flag per ground-truth target, tp count, fp count) of one frame."""
    cls, scores, boxes = dets
    keep = scores >= threshold
    cls, scores, boxes = cls[keep], scores[keep], boxes[keep]
    gt = frame.boxes
    matched = np.zeros(len(gt), bool)
    tp = fp = 0
    if len(gt):
        gc = np.stack([(gt[:, 0] + gt[:, 2]) / 2, (gt[:, 1] + gt[:, 3]) / 2], 1)
        radius = np.maximum(6.0, 0.5 * np.hypot(gt[:, 2] - gt[:, 0], gt[:, 3] - gt[:, 1]))
    for k in np.argsort(-scores, kind="stable"):
        ok = False
        if len(gt):
            cand = (frame.classes == cls[k]) & ~matched
            if cand.any():
                o = iou(boxes[k], gt)
                c = np.array([(boxes[k][0] + boxes[k][2]) / 2, (boxes[k][1] + boxes[k][3]) / 2])
                d = np.hypot(gc[:, 0] - c[0], gc[:, 1] - c[1])
                hit = cand & ((o >= 0.3) | (d <= radius))
                if hit.any():
                    idx = np.flatnonzero(hit)
                    best = idx[np.lexsort((d[idx], -o[idx]))[0]]
                    matched[best] = True
                    ok = True
        if ok:
            tp += 1
        else:
            fp += 1
    return matched, tp, fp


def metrics_at(all_dets, frames, classes, threshold):
    hits, px, dist, cl = [], [], [], []
    tp = fp = 0
    for dets, f in zip(all_dets, frames):
        m, t, p = match(dets, f, threshold)
        tp += t
        fp += p
        hits.append(m)
        px.append(f.pixels)
        dist.append(f.distance)
        cl.append(f.classes)
    n = len(all_dets)
    hits = np.concatenate(hits) if hits else np.zeros(0, bool)
    px = np.concatenate(px) if px else np.zeros(0)
    dist = np.concatenate(dist) if dist else np.zeros(0)
    cl = np.concatenate(cl) if cl else np.zeros(0, int)

    def rec(sel):
        return (float(hits[sel].mean()) if sel.any() else None), int(sel.sum())

    primary = (px >= PRIMARY_PIXELS) & (dist <= PRIMARY_DISTANCE)
    every = px >= 4
    r, npos = rec(primary)
    ra, nall = rec(every)
    precision = tp / (tp + fp) if tp + fp else 1.0
    m = {
        "threshold": threshold,
        "frames": n,
        "recall": r, "targets": npos,
        "precision": precision,
        "false_positives": fp,
        "fp_per_frame": fp / max(n, 1),
        "detections_per_frame": (tp + fp) / max(n, 1),
        "f1": (2 * r * precision / (r + precision) if r is not None and r + precision > 0 else 0.0),
        "recall_by_class": {c: rec(primary & (cl == i))[0] for i, c in enumerate(classes)},
        "targets_by_class": {c: rec(primary & (cl == i))[1] for i, c in enumerate(classes)},
        "all": {"recall": ra, "targets": nall,
                "recall_by_class": {c: rec(every & (cl == i))[0] for i, c in enumerate(classes)},
                "targets_by_class": {c: rec(every & (cl == i))[1] for i, c in enumerate(classes)}},
        "recall_by_pixels": {bin_name(lo, hi): rec((px >= lo) & (px < hi))[0] for lo, hi in PIXEL_BINS},
        "targets_by_pixels": {bin_name(lo, hi): rec((px >= lo) & (px < hi))[1] for lo, hi in PIXEL_BINS},
        "recall_by_distance": {bin_name(lo, hi): rec((px >= PRIMARY_PIXELS) & (dist >= lo) & (dist < hi))[0]
                               for lo, hi in DISTANCE_BINS},
        "targets_by_distance": {bin_name(lo, hi): rec((px >= PRIMARY_PIXELS) & (dist >= lo) & (dist < hi))[1]
                                for lo, hi in DISTANCE_BINS},
    }
    return m


def sweep(all_dets, frames, classes, thresholds=THRESHOLDS):
    return [metrics_at(all_dets, frames, classes, t) for t in thresholds]


def choose_threshold(rows):
    """The lowest threshold whose false positives per frame is <= 0.01, else the best F1.
    Returns (threshold, rule, fp-rule threshold or None, best-F1 threshold)."""
    best_f1 = max(rows, key=lambda r: (r["f1"], -r["threshold"]))["threshold"]
    ok = [r["threshold"] for r in rows if r["fp_per_frame"] <= FP_PER_FRAME_TARGET]
    if ok:
        return min(ok), f"lowest with fp_per_frame <= {FP_PER_FRAME_TARGET}", min(ok), best_f1
    return best_f1, "best F1 (no threshold reached fp_per_frame <= 0.01)", None, best_f1


def fmt(x, nd=3):
    return "-" if x is None else f"{x:.{nd}f}"


def summary_line(m):
    by = " ".join(f"{c}={fmt(v, 2)}" for c, v in m["recall_by_class"].items())
    return (f"thr {m['threshold']:.2f}: recall {fmt(m['recall'])} (n={m['targets']}) all {fmt(m['all']['recall'])} "
            f"precision {fmt(m['precision'])} fp/frame {m['fp_per_frame']:.3f} [{by}]")
