#!/usr/bin/env python3
"""Train garvey's small-target detector (keys, phone, wallet, remote, glasses, mug) from
scratch on simulator renders and export it to ONNX with its sidecar.

A tiny CenterNet-style fully-convolutional network (model.py: ~0.19 M parameters, no
normalisation layers, output stride 4): per-class sigmoid heatmaps with Gaussian peaks at
box centres, box size in pixels and the sub-cell centre offset. It trains on random
native-resolution crops (default 128 px) of `garvey sim export-targets` frames and runs
on whole frames of any size that is a multiple of 16.

One command reproduces the model (the frames are decoded once into a uint8 memmap cache
in --work-dir on the first run; every later run, and every resume, reuses it):

    garvey sim export-targets --out /work/data/sim_targets
    nice -n 15 python training/targets/train.py --data /work/data/sim_targets --steps 30000 --threads 1

Background-friendly: a checkpoint every --ckpt-every steps in --work-dir, resumed
automatically (the step target may change between runs; the cosine learning-rate
schedule follows whichever of --steps and --time-budget-h runs out first); a quick
validation every --eval-every steps, logged with the losses and steps/s to
WORK_DIR/train.log. `--export-only` evaluates and exports the last checkpoint.
`--init-onnx assets/models/target_detector.onnx` starts from a committed export's
weights when the work dir has no checkpoint (the graph has no folded layers, so its
initializers are the torch parameters by name).

At the end (or with --export-only): full-frame evaluation on the val split, the score
threshold chosen there (the lowest of 0.2..0.9 with <= 0.01 false positives per frame,
else the best F1), optionally the test split at that threshold (--eval-split test), then
OUT_DIR/target_detector.onnx (opset 17, dynamic height/width) checked with onnx.checker
and against torch in onnxruntime at 128x128 and 640x480, timed in onnxruntime at 640x480,
and OUT_DIR/target_detector.toml, the sidecar with the metrics.
"""
from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
sys.path.insert(0, str(HERE))
import data as ds  # noqa: E402
import evaluate as ev  # noqa: E402

NAME = "target_detector"
LOG_PATH: Path | None = None


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, default=Path("/work/data/sim_targets"),
                   help="a `garvey sim export-targets --out DIR` directory")
    p.add_argument("--work-dir", type=Path, default=Path("/work/data/targets"),
                   help="checkpoint, frame caches, log and metrics")
    p.add_argument("--out-dir", type=Path, default=REPO / "assets" / "models",
                   help=f"where {NAME}.onnx and {NAME}.toml are written")
    p.add_argument("--steps", type=int, default=30000)
    p.add_argument("--time-budget-h", type=float, default=None,
                   help="also stop after this many hours of training (summed over resumes); the learning-rate "
                        "schedule follows whichever of steps and time runs out first")
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--crop", type=int, default=128, help="training crop, pixels (a multiple of 16)")
    p.add_argument("--lr", type=float, default=2e-3)
    p.add_argument("--warmup", type=int, default=500)
    p.add_argument("--weight-decay", type=float, default=1e-4)
    p.add_argument("--size-weight", type=float, default=0.1,
                   help="weight of the L1 loss on log(w), log(h) at peaks")
    p.add_argument("--offset-weight", type=float, default=1.0)
    p.add_argument("--widths", type=str, default="16,32,64,128", help="channels at strides 2, 4, 8, 16 (new models)")
    p.add_argument("--blocks", type=str, default="2,3,3", help="residual blocks at strides 4, 8, 16 (new models)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--ckpt-every", type=int, default=500)
    p.add_argument("--eval-every", type=int, default=2000)
    p.add_argument("--eval-frames", type=int, default=200, help="val frames of the quick evaluations in training")
    p.add_argument("--final-eval-frames", type=int, default=None, help="val/test frames of the final evaluation (all)")
    p.add_argument("--eval-split", choices=["val", "test"], default="val",
                   help="the split whose metrics the sidecar reports (the threshold is always chosen on val)")
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument("--ort-threads", type=int, default=2, help="onnxruntime threads of the export timing")
    p.add_argument("--export-only", action="store_true")
    p.add_argument("--init-onnx", type=Path, default=None,
                   help="with no checkpoint in --work-dir, start from the weights of this export")
    return p.parse_args(argv)


def log(msg: str):
    print(msg, flush=True)
    if LOG_PATH is not None:
        with open(LOG_PATH, "a") as f:
            f.write(time.strftime("%Y-%m-%d %H:%M:%S ") + msg + "\n")


def load_onnx_weights(model, path: Path, torch):
    """Copies an export's initializers into `model` by name (and shape). Every parameter
    must be found: the network has no folded layers, so export keeps them 1:1."""
    import onnx
    from onnx import numpy_helper

    m = onnx.load(str(path))
    named = {t.name: numpy_helper.to_array(t) for t in m.graph.initializer}
    state = model.state_dict()
    missing = []
    for k, v in state.items():
        if k in named and tuple(named[k].shape) == tuple(v.shape):
            state[k] = torch.from_numpy(np.ascontiguousarray(named[k]).astype(np.float32))
        else:
            missing.append(k)
    if missing:
        raise SystemExit(f"{path}: no initializer of the right shape for {missing} (another architecture? "
                         f"this one is {model.arch})")
    model.load_state_dict(state)


def arch_from_onnx(path: Path, num_classes: int) -> dict:
    """The architecture of an export, read back from its sidecar."""
    side = tomllib.loads(path.with_suffix(".toml").read_text())
    cfg = side.get("config", {})
    return {"num_classes": num_classes, "widths": list(cfg["widths"]), "blocks": list(cfg["blocks"])}


def quick_eval(model, frames, images, classes, torch, limit):
    dets, ms = ev.detect_frames(model, frames, images, torch, limit)
    rows = ev.sweep(dets, frames[:len(dets)], classes)
    thr, rule, _, _ = ev.choose_threshold(rows)
    at = {r["threshold"]: r for r in rows}
    return at[0.3], at[thr], ms


def main(argv=None):
    global LOG_PATH
    args = parse_args(argv)
    import torch

    import model as net

    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    assert args.crop % 16 == 0, "--crop must be a multiple of 16"
    args.work_dir.mkdir(parents=True, exist_ok=True)
    LOG_PATH = args.work_dir / "train.log"
    log(f"command: {command_line(argv)}")

    info, classes, splits = ds.read_dataset(args.data)
    width, height = int(info["width"]), int(info["height"])
    for s in ("train", "val", "test"):
        fr = splits.get(s, [])
        log(f"{s}: {len(fr)} frames, {sum(len(f.classes) for f in fr)} targets "
            f"({sum(int((f.pixels >= ds.MIN_PIXELS).sum()) for f in fr)} with >= {ds.MIN_PIXELS} px)")
    assert splits.get("val"), "the data has no val split"

    ckpt_path = args.work_dir / "ckpt.pt"
    ckpt = torch.load(ckpt_path, map_location="cpu", weights_only=False) if ckpt_path.exists() else None
    if ckpt:
        assert ckpt["classes"] == classes, f"checkpoint classes {ckpt['classes']} != dataset {classes}"
        arch = ckpt["arch"]
    elif args.init_onnx:
        arch = arch_from_onnx(args.init_onnx, len(classes))
    else:
        arch = {"num_classes": len(classes), "widths": [int(v) for v in args.widths.split(",")],
                "blocks": [int(v) for v in args.blocks.split(",")]}
    model = net.build_model(arch)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=args.weight_decay)
    step, trained_s, history = 0, 0.0, []
    if ckpt:
        model.load_state_dict(ckpt["model"])
        opt.load_state_dict(ckpt["opt"])
        step, trained_s, history = ckpt["step"], ckpt["trained_s"], ckpt.get("history", [])
        log(f"resumed at step {step} after {trained_s / 3600:.2f} h of training")
    elif args.init_onnx:
        load_onnx_weights(model, args.init_onnx, torch)
        history.append(f"started from the weights of {args.init_onnx}")
        log(f"started from the weights of {args.init_onnx}")
    nparams = sum(p.numel() for p in model.parameters())
    log(f"model {arch}: {nparams} parameters")

    val_frames = splits["val"]
    val_images = ds.frame_cache(args.data, val_frames, args.work_dir, "val", width, height)

    if not args.export_only:
        history.append(f"step {step}: {command_line(argv)}")
        train_frames = splits["train"]
        train_images = ds.frame_cache(args.data, train_frames, args.work_dir, "train", width, height)
        sampler = ds.Sampler(train_frames, train_images, len(classes), args.crop, net.STRIDE)
        log(f"sampler: {sampler.counts()}")
        rng = np.random.default_rng([args.seed, step])

        def progress():
            p = step / args.steps
            if args.time_budget_h:
                p = max(p, trained_s / (3600 * args.time_budget_h))
            return min(p, 1.0)

        def save():
            torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "step": step, "trained_s": trained_s,
                        "classes": classes, "arch": arch, "crop": args.crop, "history": history},
                       str(ckpt_path) + ".tmp")
            Path(str(ckpt_path) + ".tmp").replace(ckpt_path)

        model.train()
        avg: dict[str, float] = {}
        t_log, n_log, data_s = time.time(), 0, 0.0
        while progress() < 1.0:
            t_step = time.time()
            lr = args.lr * min(1.0, (step + 1) / args.warmup) * 0.5 * (1 + math.cos(math.pi * progress()))
            for g in opt.param_groups:
                g["lr"] = lr
            x, batch = sampler.batch(rng, args.batch, torch)
            data_s += time.time() - t_step
            loss, parts = net.losses(model, x, batch, args.size_weight, args.offset_weight)
            if not torch.isfinite(loss):
                log(f"step {step}: non-finite loss {parts}, batch skipped")
                continue
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 5.0)
            opt.step()
            step += 1
            n_log += 1
            trained_s += time.time() - t_step
            parts["loss"] = loss.item()
            parts["peaks"] = float(len(batch["ind"]))
            for k, v in parts.items():
                avg[k] = v if k not in avg else 0.98 * avg[k] + 0.02 * v
            if step % 50 == 0:
                dt = time.time() - t_log
                log(f"step {step} loss {avg['loss']:.3f} (heat {avg['heat']:.3f} size {avg['size']:.3f} "
                    f"offset {avg['offset']:.3f}, {avg['peaks']:.1f} peaks/batch) lr {lr:.2e} "
                    f"{n_log / dt:.2f} steps/s (data {100 * data_s / dt:.0f}%)")
                t_log, n_log, data_s = time.time(), 0, 0.0
            done = progress() >= 1.0
            if step % args.ckpt_every == 0 or done:
                save()
            if step % args.eval_every == 0 or done:
                m3, mt, ms = quick_eval(model, val_frames, val_images, classes, torch, args.eval_frames)
                log(f"eval step {step} val[{m3['frames']}] ({ms:.0f} ms/frame) {ev.summary_line(m3)}")
                log(f"eval step {step} val[{mt['frames']}] chosen {ev.summary_line(mt)}")
                t_log, n_log, data_s = time.time(), 0, 0.0
        log(f"training done: step {step}, {trained_s / 3600:.2f} h")

    # Final evaluation: the threshold on val, the reported split at it.
    model.eval()
    dets, torch_ms = ev.detect_frames(model, val_frames, val_images, torch, args.final_eval_frames)
    rows = ev.sweep(dets, val_frames[:len(dets)], classes)
    thr, rule, thr_fp, thr_f1 = ev.choose_threshold(rows)
    for r in rows:
        log(f"val {ev.summary_line(r)}")
    log(f"score threshold {thr} ({rule}); best F1 at {thr_f1}")
    chosen_val = next(r for r in rows if r["threshold"] == thr)
    reported = chosen_val
    if args.eval_split == "test":
        test_frames = splits.get("test", [])
        assert test_frames, "the data has no test split"
        test_images = ds.frame_cache(args.data, test_frames, args.work_dir, "test", width, height)
        tdets, _ = ev.detect_frames(model, test_frames, test_images, torch, args.final_eval_frames)
        reported = ev.metrics_at(tdets, test_frames[:len(tdets)], classes, thr)
        log(f"test {ev.summary_line(reported)}")
    results = {"step": step, "trained_s": trained_s, "threshold": thr, "rule": rule, "threshold_fp": thr_fp,
               "threshold_f1": thr_f1, "split": args.eval_split, "reported": reported, "val_chosen": chosen_val,
               "val_sweep": rows, "torch_ms_640x480": torch_ms, "params": nparams, "history": history}
    (args.work_dir / "metrics.json").write_text(json.dumps(results, indent=1))
    export(model, arch, classes, info, splits, args, results, val_images, torch, argv)


def command_line(argv=None):
    a = sys.argv[1:] if argv is None else list(argv)
    return "python training/targets/train.py " + " ".join(shlex.quote(str(x)) for x in a)


def ort_session(path: Path, threads: int):
    import onnxruntime as ort

    so = ort.SessionOptions()
    so.intra_op_num_threads = threads
    so.inter_op_num_threads = 1
    return ort.InferenceSession(str(path), so, providers=["CPUExecutionProvider"])


def export(model, arch, classes, info, splits, args, results, val_images, torch, argv):
    import onnx

    model.eval()
    args.out_dir.mkdir(parents=True, exist_ok=True)
    path = args.out_dir / f"{NAME}.onnx"
    x = torch.rand(1, 3, 128, 128)
    dyn = {"image": {2: "height", 3: "width"}, "heatmap": {2: "h", 3: "w"}, "size": {2: "h", 3: "w"},
           "offset": {2: "h", 3: "w"}}
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(model, (x,), str(path), input_names=["image"], output_names=["heatmap", "size", "offset"],
                          dynamic_axes=dyn, opset_version=17, dynamo=False)
    m = onnx.load(str(path))
    onnx.checker.check_model(m, full_check=True)
    inits = {t.name for t in m.graph.initializer}
    unnamed = [k for k in model.state_dict() if k not in inits]
    assert not unnamed, f"export renamed parameters {unnamed}: --init-onnx could not load them back"

    # onnxruntime against torch: a 128x128 crop and a whole 640x480 val frame.
    sess = ort_session(path, args.ort_threads)
    frame = np.ascontiguousarray(val_images[0]).astype(np.float32).transpose(2, 0, 1)[None] / 255.0
    checks = {}
    for name, img in (("128x128", frame[:, :, 96:224, 256:384]), (f"{frame.shape[3]}x{frame.shape[2]}", frame)):
        img = np.ascontiguousarray(img)
        outs = sess.run(None, {"image": img})
        with torch.no_grad():
            ref = [t.numpy() for t in model(torch.from_numpy(img))]
        h, w = img.shape[2] // 4, img.shape[3] // 4
        for o, r, n, c in zip(outs, ref, ("heatmap", "size", "offset"), (len(classes), 2, 2)):
            assert o.shape == (1, c, h, w), f"{n} at {name}: shape {o.shape}, expected {(1, c, h, w)}"
        diff = max(float(np.abs(o - r).max()) for o, r in zip(outs, ref))
        checks[name] = diff
        assert diff < 1e-3, f"onnxruntime and torch differ by {diff} at {name}"
    # Timing at 640x480 (the search camera's frame).
    x640 = np.random.default_rng(0).random((1, 3, 480, 640), dtype=np.float32)
    timing = {}
    for threads in sorted({args.ort_threads, 1}):
        s = ort_session(path, threads)
        for _ in range(5):
            s.run(None, {"image": x640})
        ts = []
        for _ in range(40):
            t0 = time.perf_counter()
            s.run(None, {"image": x640})
            ts.append((time.perf_counter() - t0) * 1000)
        timing[threads] = (float(np.median(ts)), float(np.min(ts)))
    size_mb = path.stat().st_size / 1e6
    results["ort_check_max_abs_diff"] = checks
    results["ort_ms"] = timing
    results["size_mb"] = size_mb
    (args.work_dir / "metrics.json").write_text(json.dumps(results, indent=1))
    write_sidecar(path.with_suffix(".toml"), arch, classes, info, splits, args, results, argv)
    tomllib.loads(path.with_suffix(".toml").read_text())
    r = results["reported"]
    log(f"exported {path} ({size_mb:.2f} MB, {results['params']} parameters); onnxruntime vs torch max abs diff "
        f"{checks}; onnxruntime 640x480: " +
        ", ".join(f"{t} thread(s) median {a:.1f} ms min {b:.1f} ms" for t, (a, b) in timing.items()))
    log(f"summary ({results['split']}, threshold {results['threshold']} [{results['rule']}]): "
        f"recall {ev.fmt(r['recall'])} on {r['targets']} targets >= 16 px within 2.5 m, "
        f"all {ev.fmt(r['all']['recall'])} on {r['all']['targets']}, precision {ev.fmt(r['precision'])}, "
        f"{r['fp_per_frame']:.3f} false positives/frame over {r['frames']} frames")


# --- sidecar -----------------------------------------------------------------------

def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        if v != 0 and abs(v) < 1e-3:
            return f"{v:.3e}"
        return repr(round(v, 4))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def toml_key(k: str) -> str:
    return k if all(c.isalnum() or c in "_-" for c in k) else json.dumps(k)


def toml_table(name: str, d: dict) -> list[str]:
    """[name] with its scalars, then its sub-tables; None values are left out."""
    lines = [f"[{name}]"]
    subs = []
    for k, v in d.items():
        if v is None:
            continue
        if isinstance(v, dict):
            subs.append((k, v))
        else:
            lines.append(f"{toml_key(k)} = {toml_value(v)}")
    for k, v in subs:
        lines += [""] + toml_table(f"{name}.{toml_key(k)}", v)
    return lines


def recall_block(m: dict) -> dict:
    """The metrics of one split at one threshold, as sidecar tables."""
    return {
        "frames": m["frames"],
        "recall": m["recall"],
        "targets": m["targets"],
        "precision": m["precision"],
        "fp_per_frame": m["fp_per_frame"],
        "false_positives": m["false_positives"],
        "detections_per_frame": m["detections_per_frame"],
        "f1": m["f1"],
        "recall_by_class": m["recall_by_class"],
        "targets_by_class": m["targets_by_class"],
        "recall_by_pixels": m["recall_by_pixels"],
        "targets_by_pixels": m["targets_by_pixels"],
        "recall_by_distance": m["recall_by_distance"],
        "targets_by_distance": m["targets_by_distance"],
        "all": m["all"],
    }


def write_sidecar(path: Path, arch, classes, info, splits, args, results, argv):
    seeds = sorted({f.meta.get("seed") for fs in splits.values() for f in fs if f.meta.get("seed") is not None})
    buildings = sorted({str(f.meta.get("building")) for fs in splits.values() for f in fs if f.meta.get("building")})
    n = {s: len(splits.get(s, [])) for s in ("train", "val", "test")}
    description = (f"garvey sim export-targets ({args.data}): {n['train']} train / {n['val']} val / {n['test']} test "
                   f"frames at {info['width']}x{info['height']}"
                   + (f", scene seeds {seeds[0]}-{seeds[-1]}" if seeds else "")
                   + (f", buildings {', '.join(buildings)}" if buildings else ""))
    primary = f"targets with pixels >= {ev.PRIMARY_PIXELS} and distance <= {ev.PRIMARY_DISTANCE} m"
    head = [
        f"# Sidecar of {NAME}.onnx (see shared/DATA.md, ONNX model contracts); written by training/targets/train.py.",
        "format = 1",
        f"classes = {toml_value(classes)}",
        "",
        "[model]",
        'name = "target-centernet-tiny"',
        'kind = "centernet"',
        "opset = 17",
        "description = " + toml_value(f"CenterNet-style fully-convolutional small-target detector, {results['params']} "
                                      "parameters, output stride 4, no normalisation layers, trained from scratch on "
                                      "garvey sim renders"),
        "",
        "[[inputs]]",
        'name = "image"',
        'dtype = "float32"',
        'shape = [1, 3, "height", "width"]',
        'description = "RGB, 0..1, CHW, native resolution; height and width any multiple of 16; the graph normalises"',
        "",
        "[[outputs]]",
        'name = "heatmap"',
        'dtype = "float32"',
        'shape = [1, 6, "h", "w"]' if len(classes) == 6 else f'shape = [1, {len(classes)}, "h", "w"]',
        'description = "per-class centre probability (sigmoid) per stride-4 cell, h = height / 4, w = width / 4"',
        "",
        "[[outputs]]",
        'name = "size"',
        'dtype = "float32"',
        'shape = [1, 2, "h", "w"]',
        'description = "box width, height in input pixels, read at heatmap peaks"',
        "",
        "[[outputs]]",
        'name = "offset"',
        'dtype = "float32"',
        'shape = [1, 2, "h", "w"]',
        'description = "sub-cell centre offset x, y in cells (0..1): centre_px = (cell + offset) * 4"',
        "",
        "[normalisation]",
        "scale = 0.00392156862745098",
        "mean = [0.0, 0.0, 0.0]",
        "std = [1.0, 1.0, 1.0]",
        "",
    ]
    thresholds = {
        "score_threshold": results["threshold"],
        "nms_kernel": 3,
        "fp_per_frame_target": ev.FP_PER_FRAME_TARGET,
        "fp_threshold": results["threshold_fp"],
        "best_f1_threshold": results["threshold_f1"],
    }
    config = {
        "stride": 4,
        "train_crop": args.crop,
        "crop_multiple": 16,
        "widths": arch["widths"],
        "blocks": arch["blocks"],
        "min_train_pixels": ds.MIN_PIXELS,
        "match": "IoU >= 0.3 or centre distance <= max(6 px, half the box diagonal), same class",
    }
    training = {
        "description": description,
        "command": command_line(argv),
        "steps": results["step"],
        "hours": results["trained_s"] / 3600,
        "batch": args.batch,
        "crop": args.crop,
        "seed": args.seed,
        "train_frames": n["train"],
        "val_frames": n["val"],
        "test_frames": n["test"],
        "scene_seeds": [seeds[0], seeds[-1]] if seeds else None,
        "history": results["history"],
    }
    scalar = (int, float, str, bool)
    for k, v in info.items():
        if isinstance(v, scalar) and k not in ("width", "height"):
            training[f"data_{k}"] = v
        elif isinstance(v, dict):  # e.g. the export's spec and frames per split
            for k2, v2 in v.items():
                if isinstance(v2, scalar) or (isinstance(v2, list) and all(isinstance(x, scalar) for x in v2)):
                    training[f"data_{k}_{k2}"] = v2
    sweep = results["val_sweep"]
    metrics = {
        "split": results["split"],
        "threshold": results["threshold"],
        "threshold_rule": results["rule"],
        "primary": primary,
        **recall_block(results["reported"]),
        "params": results["params"],
        "size_mb": results["size_mb"],
        "ort_ms_640x480": results["ort_ms"][args.ort_threads][0],
        "ort_ms_640x480_min": results["ort_ms"][args.ort_threads][1],
        "ort_threads": args.ort_threads,
        "ort_ms_640x480_1thread": results["ort_ms"][1][0],
        "torch_ms_640x480": results["torch_ms_640x480"],
        "ort_check_max_abs_diff": max(results["ort_check_max_abs_diff"].values()),
    }
    if results["split"] != "val":
        metrics["val"] = recall_block(results["val_chosen"])
    metrics["val_sweep"] = {
        "threshold": [r["threshold"] for r in sweep],
        "recall": [r["recall"] if r["recall"] is not None else 0.0 for r in sweep],
        "recall_all": [r["all"]["recall"] if r["all"]["recall"] is not None else 0.0 for r in sweep],
        "precision": [r["precision"] for r in sweep],
        "fp_per_frame": [r["fp_per_frame"] for r in sweep],
    }
    lines = head + toml_table("thresholds", thresholds) + [""] + toml_table("config", config) + [""] \
        + toml_table("training", training) + [""] + toml_table("metrics", metrics)
    path.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
