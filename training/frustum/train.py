#!/usr/bin/env python3
"""Train garvey's Frustum PointNet v1 on simulator frustums and export it to ONNX.

v1 as in Qi et al. (SUN RGB-D variant), with narrower layers for a CPU:
- 2-way instance segmentation of the frustum points (PointNet with a global feature and
  the class one-hot);
- T-Net: centre offset from the centroid of the points segmented as the object;
- amodal box head: centre residual, 12 heading bins + residuals, one size cluster per
  class + residuals (mean sizes measured on OUR training data, stored in the sidecar).

Frustums follow the rules in plugins/perception/src/frustum.rs (and DATA.md): upright
camera axes, points with 0-based pixel centre in [x1, x2) x [y1, y2), rotation by
pi/2 + frustum angle, resampled with replacement, channels x y z r g b. Training frustums
come from ground-truth 2D boxes jittered by up to 10% (the thesis's augmentation).

    nice -n 15 python training/frustum/train.py --sim-frames 1500 --steps 14000 --threads 1

(the committed model: 14,000 steps of batch 32, resumed over sessions 2 and 5)

makes the data on first use (via training/detector2d's export helper, the same export
the detector uses), caches frustums in --work-dir, checkpoints and resumes, evaluates on
the test split and writes assets/models/frustum_pointnet.onnx + .toml (or --out).

`--data DIR --format sunrgbd` trains on the real SUN RGB-D as the Frustum PointNets
toolbox exports it (docs/DATA.md): its train_data_idx.txt / val_data_idx.txt (the val
split is then the test split), raw class names through assets/class_aliases.toml, each
frame's own K and Rtilt; unknown classes, malformed label lines and depth rows that are
not 6 finite numbers are skipped and counted in one skip report. For a quick check:

    python training/frustum/train.py --data DIR --format sunrgbd --steps 2 --batch 8 \
        --min-class-count 2 --threads 1 --work-dir /tmp/fpn --out /tmp/fpn/frustum_pointnet.onnx
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "detector2d"))
import sunrgbd  # noqa: E402

REPO = sunrgbd.REPO
NUM_HEADING_BIN = 12


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, help="an existing SUN RGB-D-layout export (default: made with --sim-frames)")
    sunrgbd.add_format_option(p)
    p.add_argument("--sim-frames", type=int, default=4000)
    p.add_argument("--sim-seed", type=int, default=1000)
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=240)
    p.add_argument("--num-point", type=int, default=256, help="points per frustum the network sees")
    p.add_argument("--cache-points", type=int, default=512,
                   help="points per frustum in the cached data set; when larger than --num-point, each "
                        "training batch draws a fresh random subset (test: one fixed subset)")
    p.add_argument("--augment", type=int, default=3, help="jittered copies per training object")
    p.add_argument("--work-dir", type=Path, default=Path("/work/data/frustum"))
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--time-budget-h", type=float, default=None,
                   help="also stop after this many hours of training (summed over resumes); the learning-rate "
                        "schedule follows whichever of steps and time runs out first")
    p.add_argument("--batch", type=int, default=32)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--ckpt-every", type=int, default=200)
    p.add_argument("--min-class-count", type=int, default=30)
    p.add_argument("--min-points", type=int, default=8)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--export-only", action="store_true")
    p.add_argument("--out", type=Path, default=REPO / "assets" / "models" / "frustum_pointnet.onnx",
                   help="the ONNX file; its sidecar is written beside it (.toml)")
    return sunrgbd.parse_args_with_format(p)


# ---------------------------------------------------------------- frustum geometry

def updepth_to_cam(p):
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], -1)


def rotate_to_center(p, rot):
    c, s = np.cos(rot), np.sin(rot)
    out = p.copy()
    out[..., 0] = c * p[..., 0] - s * p[..., 2]
    out[..., 2] = s * p[..., 0] + c * p[..., 2]
    return out


def project(points_ud, rtilt, k):
    """0-based pixel centres and optical depth of upright-depth points."""
    cam = points_ud @ rtilt  # (Rtilt^T p)^T = p^T Rtilt
    optical = np.stack([cam[:, 0], -cam[:, 2], cam[:, 1]], 1)
    uvw = optical @ k.T
    return uvw[:, 0] / uvw[:, 2] - 1.0, uvw[:, 1] / uvw[:, 2] - 1.0, optical[:, 2]


def rot_angle_of(box, rtilt, k):
    uc, vc = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
    fx, fy, cx, cy = k[0, 0], k[1, 1], k[0, 2] - 1.0, k[1, 2] - 1.0
    d = 20.0
    optical = np.array([(uc - cx) * d / fx, (vc - cy) * d / fy, d])
    depth_cam = np.array([optical[0], optical[2], -optical[1]])
    ud = rtilt @ depth_cam
    c = updepth_to_cam(ud)
    return math.pi / 2 + (-math.atan2(c[2], c[0]))


def inside_box3d(p_ud, center, half, yaw):
    d = p_ud - center
    c, s = math.cos(yaw), math.sin(yaw)
    lx = d[:, 0] * c + d[:, 1] * s
    ly = -d[:, 0] * s + d[:, 1] * c
    return (np.abs(lx) <= half[0]) & (np.abs(ly) <= half[1]) & (np.abs(d[:, 2]) <= half[2])


def angle_to_bin(a):
    per = 2 * math.pi / NUM_HEADING_BIN
    a = a % (2 * math.pi)
    shifted = (a + per / 2) % (2 * math.pi)
    b = min(int(shifted / per), NUM_HEADING_BIN - 1)
    return b, (shifted - (b * per + per / 2)) / (math.pi / NUM_HEADING_BIN)


def jitter(box, rng, ratio=0.1):
    cx, cy = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
    w, h = box[2] - box[0], box[3] - box[1]
    cx += w * ratio * rng.uniform(-1, 1)
    cy += h * ratio * rng.uniform(-1, 1)
    w *= 1 + ratio * rng.uniform(-1, 1)
    h *= 1 + ratio * rng.uniform(-1, 1)
    return np.array([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], np.float32)


def make_frustum(depth, u, v, box, rot, num_point, rng, min_points):
    cam = updepth_to_cam(depth[:, :3])
    sel = (u >= box[0]) & (u < box[2]) & (v >= box[1]) & (v < box[3]) & (cam[:, 2] > 0) & (cam[:, 2] <= 8.0)
    idx = np.nonzero(sel)[0]
    if len(idx) < min_points:
        return None, None
    choice = idx[rng.integers(0, len(idx), num_point)]
    pts = np.concatenate([rotate_to_center(cam[choice], rot), depth[choice, 3:6]], 1).astype(np.float32)
    return pts, choice


def build_cache(data, split: str, classes, args, augment: int, rng):
    index = {c: i for i, c in enumerate(classes)}
    P, C, S, R, CEN, HB, HR, SZ, FR = [], [], [], [], [], [], [], [], []
    ids = data.ids(split)
    t0 = time.time()
    for n, i in enumerate(ids):
        labels = [l for l in data.labels(i) if l.classname in index]
        if not labels:
            continue
        depth = data.depth(i)
        rtilt, k = data.calib(i)
        u, v, _ = project(depth[:, :3].astype(np.float64), rtilt, k)
        for l in labels:
            for a in range(augment):
                box = jitter(l.box2d, rng) if augment > 1 else l.box2d
                rot = rot_angle_of(box, rtilt, k)
                pts, choice = make_frustum(depth, u, v, box, rot, args.cache_points, rng, args.min_points)
                if pts is None:
                    continue
                seg = inside_box3d(depth[choice, :3], l.center, l.half_extents, l.yaw)
                P.append(pts)
                C.append(index[l.classname])
                S.append(seg.astype(np.uint8))
                R.append(rot)
                CEN.append(rotate_to_center(updepth_to_cam(l.center[None]), rot)[0])
                hb, hr = angle_to_bin(l.yaw + rot)
                HB.append(hb)
                HR.append(hr)
                SZ.append(2 * l.half_extents)
                FR.append([i, l.center[0], l.center[1], l.center[2], l.half_extents[0], l.half_extents[1], l.half_extents[2], l.yaw])
        if n % 200 == 0:
            print(f"{split}: {n}/{len(ids)} frames, {len(P)} frustums, {time.time() - t0:.0f}s", flush=True)
    return dict(points=np.stack(P), cls=np.array(C), seg=np.stack(S), rot=np.array(R, np.float32),
                center=np.array(CEN, np.float32), hbin=np.array(HB), hres=np.array(HR, np.float32),
                size=np.array(SZ, np.float32), truth=np.array(FR, np.float32))


def choose_classes(data, min_count: int):
    counts = {}
    sizes = {}
    for i in data.ids("train"):
        for l in data.labels(i):
            counts[l.classname] = counts.get(l.classname, 0) + 1
            sizes.setdefault(l.classname, []).append(2 * l.half_extents)
    classes = [n for n, kind in sunrgbd.taxonomy_objects() if kind != "target" and counts.get(n, 0) >= min_count]
    mean = [np.mean(sizes[c], 0).tolist() for c in classes]
    return classes, mean


# ---------------------------------------------------------------- model

def build_model(nc, mean_sizes):
    import torch
    import torch.nn as nn

    def mlp(*w):
        layers = []
        for a, b in zip(w[:-1], w[1:]):
            layers += [nn.Conv1d(a, b, 1), nn.BatchNorm1d(b), nn.ReLU(inplace=True)]
        return nn.Sequential(*layers)

    def fc(*w):
        layers = []
        for a, b in zip(w[:-2], w[1:-1]):
            layers += [nn.Linear(a, b), nn.BatchNorm1d(b), nn.ReLU(inplace=True)]
        layers.append(nn.Linear(w[-2], w[-1]))
        return nn.Sequential(*layers)

    box_len = 3 + 2 * NUM_HEADING_BIN + 4 * nc

    class FrustumPointNetV1(nn.Module):
        def __init__(self):
            super().__init__()
            self.nc = nc
            self.register_buffer("mean_sizes", torch.tensor(mean_sizes, dtype=torch.float32))
            self.point_feat = mlp(6, 64, 64)
            self.global_feat = mlp(64, 128, 256)
            self.seg_head = nn.Sequential(mlp(64 + 256 + nc, 128, 64), nn.Conv1d(64, 2, 1))
            self.tnet_feat = mlp(3, 64, 128)
            self.tnet_fc = fc(128 + nc, 128, 64, 3)
            self.box_feat = mlp(3, 64, 128, 256)
            self.box_fc = fc(256 + nc, 256, 128, box_len)

        def forward(self, points, one_hot):
            x = points.transpose(1, 2)  # B, 6, N
            n = x.shape[2]
            pf = self.point_feat(x)
            g = self.global_feat(pf).max(2, keepdim=True)[0]
            seg_in = torch.cat([pf, g.expand(-1, -1, n), one_hot.unsqueeze(2).expand(-1, -1, n)], 1)
            seg = self.seg_head(seg_in).transpose(1, 2)  # B, N, 2
            mask = (seg[:, :, 1] > seg[:, :, 0]).float()
            count = mask.sum(1, keepdim=True)
            mask = torch.where(count > 0, mask, torch.ones_like(mask))
            xyz = points[:, :, :3]
            centroid = (xyz * mask.unsqueeze(2)).sum(1) / mask.sum(1, keepdim=True)
            neg = (mask - 1.0).unsqueeze(1) * 1e4  # 0 inside the mask, -1e4 outside
            local = (xyz - centroid.unsqueeze(1)).transpose(1, 2)
            t = (self.tnet_feat(local) + neg).max(2)[0]
            offset = self.tnet_fc(torch.cat([t, one_hot], 1))
            stage1 = centroid + offset
            local2 = (xyz - stage1.unsqueeze(1)).transpose(1, 2)
            b = (self.box_feat(local2) + neg).max(2)[0]
            box = self.box_fc(torch.cat([b, one_hot], 1))
            return seg, offset, box, centroid

    return FrustumPointNetV1()


def huber(x, delta):
    import torch

    a = x.abs()
    q = torch.clamp(a, max=delta)
    return (0.5 * q * q + delta * (a - q)).mean()


def box_corners(center, size, heading, torch):
    """Corners in the rotated upright-camera frame: heading from x towards z, y down."""
    l, w, h = size[:, 0] / 2, size[:, 1] / 2, size[:, 2] / 2
    sx = torch.tensor([1, 1, -1, -1, 1, 1, -1, -1.0])
    sy = torch.tensor([1, -1, -1, 1, 1, -1, -1, 1.0])
    sz = torch.tensor([1, 1, 1, 1, -1, -1, -1, -1.0])
    bx, by, bz = l[:, None] * sx, w[:, None] * sy, h[:, None] * sz  # box x, box y (ground), up
    c, s = torch.cos(heading)[:, None], torch.sin(heading)[:, None]
    x = bx * c - by * s
    zf = bx * s + by * c
    return torch.stack([x, -bz, zf], 2) + center[:, None, :]


def losses(model, out, batch, torch):
    import torch.nn.functional as F

    seg, offset, box, centroid = out
    nh, nc = NUM_HEADING_BIN, model.nc
    seg_loss = F.cross_entropy(seg.reshape(-1, 2), batch["seg"].reshape(-1))
    stage1 = centroid + offset
    center = stage1 + box[:, 0:3]
    gt_c = batch["center"]
    center_loss = huber(torch.norm(center - gt_c, dim=1), 2.0)
    stage1_loss = huber(torch.norm(stage1 - gt_c, dim=1), 1.0)
    hs, hr = box[:, 3:3 + nh], box[:, 3 + nh:3 + 2 * nh]
    ss = box[:, 3 + 2 * nh:3 + 2 * nh + nc]
    sr = box[:, 3 + 2 * nh + nc:].reshape(-1, nc, 3)
    hb = batch["hbin"]
    hcls = F.cross_entropy(hs, hb)
    hres = huber(hr.gather(1, hb[:, None])[:, 0] - batch["hres"], 1.0)
    cls = batch["cls"]
    scls = F.cross_entropy(ss, cls)
    mean = model.mean_sizes[cls]
    gt_sres = batch["size"] / mean - 1.0
    pred_sres = sr[torch.arange(len(cls)), cls]
    sres = huber((pred_sres - gt_sres).norm(dim=1), 1.0)
    per = 2 * math.pi / nh
    heading = hb.float() * per + hr.gather(1, hb[:, None])[:, 0] * (math.pi / nh)
    size = mean * (1 + pred_sres)
    gt_heading = hb.float() * per + batch["hres"] * (math.pi / nh)
    pc = box_corners(center, size, heading, torch)
    gc = box_corners(gt_c, batch["size"], gt_heading, torch)
    gf = box_corners(gt_c, batch["size"], gt_heading + math.pi, torch)
    corner = huber(torch.minimum((pc - gc).norm(dim=2), (pc - gf).norm(dim=2)), 1.0)
    total = seg_loss + center_loss + stage1_loss + hcls + 20 * hres + scls + 20 * sres + 10 * corner
    return total, dict(seg=seg_loss, center=center_loss, hcls=hcls, scls=scls, corner=corner)


# ---------------------------------------------------------------- evaluation

def poly_clip(subject, clip):
    def inside(p, a, b):
        return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0

    def inter(p, q, a, b):
        d1, d2 = q - p, b - a
        den = d1[0] * d2[1] - d1[1] * d2[0]
        if abs(den) < 1e-12:
            return p
        t = ((a[0] - p[0]) * d2[1] - (a[1] - p[1]) * d2[0]) / den
        return p + t * d1

    out = list(subject)
    for i in range(len(clip)):
        a, b = clip[i], clip[(i + 1) % len(clip)]
        inp, out = out, []
        if not inp:
            break
        s = inp[-1]
        for e in inp:
            if inside(e, a, b):
                if not inside(s, a, b):
                    out.append(inter(s, e, a, b))
                out.append(e)
            elif inside(s, a, b):
                out.append(inter(s, e, a, b))
            s = e
    return out


def poly_area(p):
    if len(p) < 3:
        return 0.0
    p = np.array(p)
    return 0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], 1)) - np.dot(p[:, 1], np.roll(p[:, 0], 1)))


def footprint(c, half, yaw):
    ax = np.array([math.cos(yaw), math.sin(yaw)])
    ay = np.array([-math.sin(yaw), math.cos(yaw)])
    cc = np.array(c[:2])
    return [cc - ax * half[0] - ay * half[1], cc + ax * half[0] - ay * half[1],
            cc + ax * half[0] + ay * half[1], cc - ax * half[0] + ay * half[1]]


def iou3d(a, b):
    """a, b: (center[3], half[3], yaw) in upright depth."""
    zlo = max(a[0][2] - a[1][2], b[0][2] - b[1][2])
    zhi = min(a[0][2] + a[1][2], b[0][2] + b[1][2])
    if zhi <= zlo:
        return 0.0
    inter = poly_area(poly_clip(footprint(*a), footprint(*b))) * (zhi - zlo)
    va = 8 * a[1][0] * a[1][1] * a[1][2]
    vb = 8 * b[1][0] * b[1][1] * b[1][2]
    return inter / max(va + vb - inter, 1e-9)


def decode(model, out, rot, torch):
    seg, offset, box, centroid = out
    nh, nc = NUM_HEADING_BIN, model.nc
    center = (centroid + offset + box[:, :3]).numpy()
    hb = box[:, 3:3 + nh].argmax(1)
    hr = box[:, 3 + nh:3 + 2 * nh].gather(1, hb[:, None])[:, 0]
    angle = (hb.float() * 2 * math.pi / nh + hr * math.pi / nh).numpy()
    sc = box[:, 3 + 2 * nh:3 + 2 * nh + nc].argmax(1)
    sr = box[:, 3 + 2 * nh + nc:].reshape(-1, nc, 3)[torch.arange(len(sc)), sc]
    size = (model.mean_sizes[sc] * (1 + sr)).clamp(min=0.02).numpy()
    res = []
    for i in range(len(rot)):
        c = rotate_to_center(center[i][None], -rot[i])[0]
        ud = np.array([c[0], c[2], -c[1]])
        res.append((ud, size[i] / 2, float(angle[i] - rot[i])))
    return res


def evaluate(model, data, classes, torch, batch=64):
    model.eval()
    ious = []
    with torch.no_grad():
        for s in range(0, len(data["cls"]), batch):
            sl = slice(s, s + batch)
            pts = torch.from_numpy(data["points"][sl])
            oh = torch.nn.functional.one_hot(torch.from_numpy(data["cls"][sl]), len(classes)).float()
            out = model(pts, oh)
            for d, t in zip(decode(model, out, data["rot"][sl], torch), data["truth"][sl]):
                ious.append(iou3d(d, (t[1:4], t[4:7], float(t[7]))))
    model.train()
    ious = np.array(ious)
    per = {}
    for ci, c in enumerate(classes):
        m = data["cls"] == ci
        if m.any():
            per[c] = {"miou3d": float(ious[m].mean()), "acc25": float((ious[m] >= 0.25).mean()), "n": int(m.sum())}
    return {"miou3d": float(ious.mean()), "acc25": float((ious >= 0.25).mean()), "per_class": per, "n": len(ious)}


# ---------------------------------------------------------------- export

def export(model, classes, mean_sizes, args, metrics, data, torch):
    model.eval()

    class Wrapper(torch.nn.Module):
        def __init__(self, m):
            super().__init__()
            self.m = m

        def forward(self, points, one_hot):
            seg, offset, box, _ = self.m(points, one_hot)
            return seg, offset, box

    w = Wrapper(model).eval()
    b = 4
    pts = torch.randn(b, args.num_point, 6)
    oh = torch.zeros(b, len(classes))
    oh[:, 0] = 1
    args.out.parent.mkdir(parents=True, exist_ok=True)
    torch.onnx.export(w, (pts, oh), str(args.out), input_names=["points", "one_hot"],
                      output_names=["seg_logits", "center_offset", "box_params"],
                      dynamic_axes={"points": {0: "batch"}, "one_hot": {0: "batch"}, "seg_logits": {0: "batch"},
                                    "center_offset": {0: "batch"}, "box_params": {0: "batch"}},
                      opset_version=17, dynamo=False)
    import onnxruntime as ort

    sess = ort.InferenceSession(str(args.out), providers=["CPUExecutionProvider"])
    o = sess.run(None, {"points": pts.numpy(), "one_hot": oh.numpy()})
    with torch.no_grad():
        t = w(pts, oh)
    for a, bb in zip(o, t):
        assert np.allclose(a, bb.numpy(), atol=1e-3), "ONNX and torch outputs differ"
    box_len = 3 + 2 * NUM_HEADING_BIN + 4 * len(classes)
    q = json.dumps
    lines = [
        "# Sidecar of frustum_pointnet.onnx (see shared/DATA.md and plugins/perception/src/box_decode.rs).",
        "format = 1",
        f"classes = {q(classes)}",
        "",
        "[model]",
        'name = "frustum-pointnet-v1-slim"',
        'kind = "frustum_pointnet_v1"',
        "opset = 17",
        f'description = "Frustum PointNet v1 (seg + T-Net + amodal box head), narrow layers, trained on {"SUN RGB-D" if args.format == "sunrgbd" else "garvey sim"} frustums"',
        "",
        "[[inputs]]", 'name = "points"', 'dtype = "float32"', f'shape = ["batch", {args.num_point}, 6]',
        'description = "frustum points: rotated upright-camera x y z (m), r g b (0..1)"', "",
        "[[inputs]]", 'name = "one_hot"', 'dtype = "float32"', f'shape = ["batch", {len(classes)}]', "",
        "[[outputs]]", 'name = "seg_logits"', 'dtype = "float32"', f'shape = ["batch", {args.num_point}, 2]', "",
        "[[outputs]]", 'name = "center_offset"', 'dtype = "float32"', 'shape = ["batch", 3]',
        'description = "T-Net offset from the mask centroid"', "",
        "[[outputs]]", 'name = "box_params"', 'dtype = "float32"', f'shape = ["batch", {box_len}]',
        'description = "3 centre residual, 12 heading scores, 12 heading residuals (x pi/12), NS size scores, 3 NS size residuals (x mean size)"',
        "",
        "[thresholds]",
        f"min_points = {args.min_points}",
        "",
        "[config]",
        f"num_point = {args.num_point}",
        f"num_heading_bin = {NUM_HEADING_BIN}",
        f"mean_sizes = {q([[round(v, 4) for v in m] for m in mean_sizes])}",
        'frame = "upright camera, rotated by pi/2 + frustum angle"',
        "",
        "[training]",
        f"description = {q(training_description(args))}",
        f"command = {q(training_command(args))}",
        f"steps = {metrics.get('steps', 0)}",
        "",
        "[metrics]",
        f"split = {q(data.eval_split())}",
        'boxes_2d = "ground truth"',
        f"frustums = {metrics['n']}",
        f"miou3d = {metrics['miou3d']:.4f}",
        f"iou25_fraction = {metrics['acc25']:.4f}",
    ]
    args.out.with_suffix(".toml").write_text("\n".join(lines) + "\n")
    print(f"exported {args.out} ({args.out.stat().st_size / 1e6:.2f} MB)", flush=True)


def training_description(args) -> str:
    source = f"SUN RGB-D toolbox export {args.data}" if args.format == "sunrgbd" else f"garvey sim export seed {args.sim_seed}"
    return f"frustums from ground-truth 2D boxes jittered 10%, x{args.augment} per object, {source}"


def training_command(args) -> str:
    if args.format == "sunrgbd":
        return f"python training/frustum/train.py --data {args.data} --format sunrgbd --steps {args.steps}"
    return (f"python training/frustum/train.py --sim-frames {args.sim_frames} --steps {args.steps}"
            + (f" --time-budget-h {args.time_budget_h}" if args.time_budget_h else ""))


def main():
    args = parse_args()
    import torch

    torch.set_num_threads(args.threads)
    root = args.data or sunrgbd.ensure_sim_export(
        Path(f"/work/data/sim_perception_{args.sim_frames}"), args.sim_frames, args.sim_seed, args.width, args.height, 12000)
    args.work_dir.mkdir(parents=True, exist_ok=True)
    data = sunrgbd.open_export(root, args.format)
    meta_path = args.work_dir / "classes.json"
    if meta_path.exists():
        meta = json.loads(meta_path.read_text())
        classes, mean_sizes = meta["classes"], meta["mean_sizes"]
    else:
        classes, mean_sizes = choose_classes(data, args.min_class_count)
        meta_path.write_text(json.dumps({"classes": classes, "mean_sizes": mean_sizes}))
    print(f"{len(classes)} classes: {classes}", flush=True)
    rng = np.random.default_rng(0)
    frustums = {}
    for split, aug in (("train", args.augment), ("test", 1)):
        cache = args.work_dir / f"{split}_{args.cache_points}.npz"
        if not cache.exists():
            d = build_cache(data, split, classes, args, aug, rng)
            np.savez(cache, **d)
        frustums[split] = dict(np.load(cache))
        print(f"{split}: {len(frustums[split]['cls'])} frustums", flush=True)
    data.done_reading(("train", "test"))
    if args.num_point > args.cache_points:
        raise SystemExit(f"--num-point {args.num_point} exceeds --cache-points {args.cache_points}")
    if args.num_point < args.cache_points:
        # The cached points were drawn uniformly with replacement, so a uniform subset of
        # them is a frustum resampled to num_point by the same rule.
        t = frustums["test"]
        sub = np.random.default_rng(1).integers(0, args.cache_points, (len(t["cls"]), args.num_point))
        t["points"] = np.take_along_axis(t["points"], sub[:, :, None], 1)
        t["seg"] = np.take_along_axis(t["seg"], sub, 1)
    model = build_model(len(classes), mean_sizes)
    opt = torch.optim.Adam(model.parameters(), lr=args.lr)
    step = 0
    trained_s = 0.0
    ckpt_path = args.work_dir / "ckpt.pt"
    if ckpt_path.exists():
        ck = torch.load(ckpt_path, map_location="cpu")
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["opt"])
        step = ck["step"]
        trained_s = ck.get("trained_s", 0.0)
        print(f"resumed at step {step} after {trained_s / 3600:.2f} h", flush=True)
    tr = frustums["train"]
    n = len(tr["cls"])
    if not args.export_only:
        model.train()
        t0, avg = time.time(), None

        def progress():
            p = step / args.steps
            if args.time_budget_h:
                p = max(p, trained_s / (3600 * args.time_budget_h))
            return min(p, 1.0)

        while progress() < 1.0:
            t_step = time.time()
            lr = args.lr * (0.5 ** (4 * progress()))
            for g in opt.param_groups:
                g["lr"] = lr
            idx = rng.integers(0, n, args.batch)
            batch = {k: torch.from_numpy(tr[k][idx]) for k in ("cls", "center", "hbin", "hres", "size")}
            sub = rng.integers(0, args.cache_points, (args.batch, args.num_point))
            batch["points"] = torch.from_numpy(np.take_along_axis(tr["points"][idx], sub[:, :, None], 1))
            batch["seg"] = torch.from_numpy(np.take_along_axis(tr["seg"][idx], sub, 1).astype(np.int64))
            batch["cls"] = batch["cls"].long()
            batch["hbin"] = batch["hbin"].long()
            oh = torch.nn.functional.one_hot(batch["cls"], len(classes)).float()
            out = model(batch["points"], oh)
            loss, parts = losses(model, out, batch, torch)
            opt.zero_grad()
            loss.backward()
            opt.step()
            step += 1
            trained_s += time.time() - t_step
            avg = loss.item() if avg is None else 0.95 * avg + 0.05 * loss.item()
            if step % 20 == 0:
                p = " ".join(f"{k}={v.item():.3f}" for k, v in parts.items())
                print(f"step {step} loss {avg:.3f} ({p}) lr {lr:.1e} {(time.time() - t0) / 20:.2f}s/step", flush=True)
                t0 = time.time()
            if step % args.ckpt_every == 0 or progress() >= 1.0:
                torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "step": step, "trained_s": trained_s},
                           str(ckpt_path) + ".tmp")
                Path(str(ckpt_path) + ".tmp").replace(ckpt_path)
            if step % (args.ckpt_every * 5) == 0:
                m = evaluate(model, frustums["test"], classes, torch)
                print(f"eval step {step}: miou3d {m['miou3d']:.3f} iou>=0.25 {m['acc25']:.3f}", flush=True)
    metrics = evaluate(model, frustums["test"], classes, torch)
    metrics["steps"] = step
    (args.work_dir / "metrics.json").write_text(json.dumps(metrics, indent=1))
    print(json.dumps(metrics), flush=True)
    export(model, classes, mean_sizes, args, metrics, data, torch)


if __name__ == "__main__":
    main()
