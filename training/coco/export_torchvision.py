#!/usr/bin/env python3
"""Export a torchvision COCO detector to ONNX as garvey's 2D detector, with its sidecar.

garvey's perception takes a Faster R-CNN's 2D boxes to frustums and the Frustum PointNet
(docs/DESIGN.md, "A COCO-trained 2D detector"). This script exports either of
torchvision's COCO Faster R-CNNs,

    mobilenet_v3_large_fpn   fasterrcnn_mobilenet_v3_large_fpn (19 M parameters, 75 MB)
    resnet50_fpn             fasterrcnn_resnet50_fpn           (42 M parameters, 160 MB)

at a fixed input size (default 640x480, the robot's ZED2 at VGA), and writes the sidecar
`<out>.toml` beside it: kind `torchvision_coco`, the 91 torchvision COCO category names in
label order, and `[config.taxonomy]`, which COCO classes become which garvey taxonomy
classes (COCO_TO_TAXONOMY below; every other COCO class is dropped by garvey).

Weights, one of:

    --random-weights       seeded random weights, no download (tests, latency)
    --weights DEFAULT      torchvision's COCO weights; downloads them (~75 / 160 MB) into
                           the torch hub cache, so run it on a machine with network
    --weights-file F.pth   a state_dict saved elsewhere: the file torchvision downloads
                           (~/.cache/torch/hub/checkpoints/fasterrcnn_*.pth), or your own
                           fine-tuned model with the same 91 COCO labels

Examples:

    python training/coco/export_torchvision.py --weights DEFAULT --out models/coco_frcnn.onnx
    python training/coco/export_torchvision.py --arch resnet50_fpn --weights-file \\
        fasterrcnn_resnet50_fpn_coco-258fb6c6.pth --out models/coco_r50.onnx
    python training/coco/export_torchvision.py --random-weights --out /tmp/coco_random.onnx

then `detector_model = "models/coco_frcnn.onnx"` under [plugins.perception], or
`garvey perception eval --detector models/coco_frcnn.onnx ...`.

The graph's own resize (torchvision's GeneralizedRCNNTransform) is set to the export size
by default (--min-size = height, --max-size = width), so a 640x480 frame is not upscaled
to torchvision's 800 px: several times cheaper on a CPU, at some loss of small-object
recall against torchvision's published COCO figures (measured at 800). --min-size 800
--max-size 1333 restores torchvision's setting.

Needs torch, torchvision, onnx and onnxruntime. After exporting, the ONNX model is run
on a random image and compared with torch (refused on a mismatch; --no-check skips it).
"""
from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "detector2d"))
import sunrgbd  # noqa: E402  (the detection graph's sidecar lines, shared with garvey's own)

REPO = Path(__file__).resolve().parents[2]

ARCHS = {
    "mobilenet_v3_large_fpn": "fasterrcnn_mobilenet_v3_large_fpn",
    "resnet50_fpn": "fasterrcnn_resnet50_fpn",
}

# torchvision's COCO category names in label order (torchvision.models._meta._COCO_CATEGORIES):
# label i is COCO_CATEGORIES[i]; 0 is the background, "N/A" are ids COCO left unused.
COCO_CATEGORIES = [
    "__background__", "person", "bicycle", "car", "motorcycle", "airplane", "bus", "train",
    "truck", "boat", "traffic light", "fire hydrant", "N/A", "stop sign", "parking meter",
    "bench", "bird", "cat", "dog", "horse", "sheep", "cow", "elephant", "bear", "zebra",
    "giraffe", "N/A", "backpack", "umbrella", "N/A", "N/A", "handbag", "tie", "suitcase",
    "frisbee", "skis", "snowboard", "sports ball", "kite", "baseball bat", "baseball glove",
    "skateboard", "surfboard", "tennis racket", "bottle", "N/A", "wine glass", "cup", "fork",
    "knife", "spoon", "bowl", "banana", "apple", "sandwich", "orange", "broccoli", "carrot",
    "hot dog", "pizza", "donut", "cake", "chair", "couch", "potted plant", "bed", "N/A",
    "dining table", "N/A", "N/A", "toilet", "N/A", "tv", "laptop", "mouse", "remote",
    "keyboard", "cell phone", "microwave", "oven", "toaster", "sink", "refrigerator", "N/A",
    "book", "clock", "vase", "scissors", "teddy bear", "hair drier", "toothbrush",
]

# COCO class -> garvey taxonomy class (assets/taxonomy.toml). COCO classes not listed are
# dropped. phone, mug and remote are search targets: the Frustum PointNet has no box for
# them (their proposals count as `unknown_classes`); the target detector finds them.
COCO_TO_TAXONOMY = {
    "chair": "chair",
    "couch": "sofa",
    "bed": "bed",
    "dining table": "table",
    "toilet": "toilet",
    "tv": "tv",
    "laptop": "laptop",
    "keyboard": "keyboard",
    "book": "books",
    "cell phone": "phone",
    "cup": "mug",
    "remote": "remote",
    "potted plant": "plant",
    "sink": "sink",
    "refrigerator": "fridge",
    "microwave": "microwave",
    "bottle": "bottle",
    "bench": "bench",
}


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--arch", choices=sorted(ARCHS), default="mobilenet_v3_large_fpn")
    w = p.add_mutually_exclusive_group(required=True)
    w.add_argument("--random-weights", action="store_true", help="seeded random weights, no download")
    w.add_argument("--weights", metavar="NAME",
                   help="torchvision weights enum name, e.g. DEFAULT or COCO_V1 (downloads them)")
    w.add_argument("--weights-file", type=Path, metavar="PTH", help="a saved state_dict of the same architecture")
    p.add_argument("--out", type=Path, required=True, help="the .onnx to write; the sidecar goes beside it as .toml")
    p.add_argument("--width", type=int, default=640, help="fixed input width (garvey resizes frames to it)")
    p.add_argument("--height", type=int, default=480, help="fixed input height")
    p.add_argument("--min-size", type=int, help="the graph's internal resize, shorter side (default: --height)")
    p.add_argument("--max-size", type=int, help="the graph's internal resize, longer side cap (default: --width)")
    p.add_argument("--score-threshold", type=float, default=0.3,
                   help="garvey's proposal threshold, written to the sidecar (perception's score_threshold overrides it)")
    p.add_argument("--box-score-thresh", type=float, default=0.05,
                   help="torchvision's own threshold inside the graph (0 keeps every detection, for random weights)")
    p.add_argument("--detections", type=int, default=100, help="at most this many detections per image (in the graph)")
    p.add_argument("--rpn-proposals", type=int,
                   help="region proposals the box head scores, before and after the RPN's NMS (default: torchvision's "
                        "1000); the box head on them is most of a frame's time on a CPU")
    p.add_argument("--seed", type=int, default=0, help="seed of --random-weights and of the check image")
    p.add_argument("--opset", type=int, default=17)
    p.add_argument("--no-check", action="store_true", help="skip comparing ONNX Runtime with torch after export")
    return p.parse_args(argv)


def taxonomy_names(repo: Path = REPO) -> set[str]:
    """The object class names of assets/taxonomy.toml."""
    t = tomllib.loads((repo / "assets" / "taxonomy.toml").read_text())
    return {o["name"] for o in t["objects"]}


def check_mapping(mapping: dict[str, str], categories: list[str], taxonomy: set[str]):
    """Refuses a mapping from a name that is not a COCO category or to a non-taxonomy class."""
    for coco, garvey in mapping.items():
        if coco not in categories or coco == "N/A":
            raise SystemExit(f"COCO_TO_TAXONOMY: `{coco}` is not a torchvision COCO category")
        if garvey not in taxonomy:
            raise SystemExit(f"COCO_TO_TAXONOMY: `{coco}` -> `{garvey}`, which is not in assets/taxonomy.toml")


toml_value = sunrgbd.toml_value


def sidecar_text(*, name: str, description: str, width: int, height: int, score_threshold: float,
                 training: str, command: str, config: dict | None = None,
                 mapping: dict[str, str] = COCO_TO_TAXONOMY, categories: list[str] = COCO_CATEGORIES) -> str:
    """The sidecar of a `torchvision_coco` export (docs/DATA.md, ONNX model contracts)."""
    lines = [
        "# Sidecar of a torchvision COCO detector export (training/coco/export_torchvision.py;",
        "# docs/DATA.md, ONNX model contracts). Label i of the graph is classes[i].",
        "format = 1",
        f"classes = {toml_value(categories)}",
        "",
        "[model]",
        f"name = {toml_value(name)}",
        'kind = "torchvision_coco"',
        "opset = 17",
        f"description = {toml_value(description)}",
        "",
        *sunrgbd.detector_io_lines(width, height, '"index into classes (torchvision COCO category id; 0 is background)"'),
        "[thresholds]",
        f"score_threshold = {toml_value(float(score_threshold))}",
        "",
        "[config]",
        "label_offset = 0",
        f"input_width = {width}",
        f"input_height = {height}",
    ]
    for k, v in (config or {}).items():
        lines.append(f"{k} = {toml_value(v)}")
    lines += ["", "# COCO class -> garvey taxonomy class; COCO classes not listed are dropped.", "[config.taxonomy]"]
    lines += [f"{toml_value(k)} = {toml_value(v)}" for k, v in mapping.items()]
    lines += [
        "",
        "[training]",
        f"description = {toml_value(training)}",
        f"command = {toml_value(command)}",
        "",
    ]
    return "\n".join(lines)


def build_model(args, torch):
    """The torchvision model with the requested weights and internal resize."""
    from torchvision.models import _meta
    from torchvision.models import detection

    if list(_meta._COCO_CATEGORIES) != COCO_CATEGORIES:
        raise SystemExit("this torchvision's COCO category list differs from COCO_CATEGORIES: update the script")
    ctor = getattr(detection, ARCHS[args.arch])
    kwargs = dict(
        min_size=args.min_size or args.height,
        max_size=args.max_size or args.width,
        box_score_thresh=args.box_score_thresh,
        box_detections_per_img=args.detections,
    )
    if args.rpn_proposals:
        kwargs.update(rpn_pre_nms_top_n_test=args.rpn_proposals, rpn_post_nms_top_n_test=args.rpn_proposals)
    torch.manual_seed(args.seed)
    if args.weights:
        model = ctor(weights=args.weights, **kwargs)
    else:
        model = ctor(weights=None, weights_backbone=None, num_classes=91, **kwargs)
    if args.weights_file:
        state = torch.load(args.weights_file, map_location="cpu", weights_only=True)
        model.load_state_dict(state.get("model", state) if isinstance(state, dict) else state)
    if args.random_weights:
        calibrate_batch_norms(model, args, torch)
    return model.eval()


def calibrate_batch_norms(model, args, torch):
    """Sets the backbone's batch-norm statistics from random images. With the initial
    statistics (mean 0, variance 1) a random MobileNetV3's features vanish (1e-8 after 15
    blocks), every box gets the classifier's bias alone and one label: calibrated, the
    random model proposes boxes of many classes, as a test of the whole path needs."""
    body = model.backbone.body
    for m in body.modules():
        if isinstance(m, torch.nn.modules.batchnorm._BatchNorm):
            m.reset_running_stats()
            m.momentum = None  # cumulative average over the calibration batches
    body.train()
    g = torch.Generator().manual_seed(args.seed)
    with torch.no_grad():
        for _ in range(4):
            images = [torch.rand(3, args.height, args.width, generator=g) for _ in range(2)]
            body(model.transform(images)[0].tensors)  # normalised and resized as at inference
    body.eval()


single_image = sunrgbd.single_image


def export(module, args, torch, example):
    args.out.parent.mkdir(parents=True, exist_ok=True)
    dyn = {"boxes": {0: "detections"}, "labels": {0: "detections"}, "scores": {0: "detections"}}
    torch.onnx.export(module, (example,), str(args.out), input_names=["image"],
                      output_names=["boxes", "labels", "scores"], dynamic_axes=dyn,
                      opset_version=args.opset, dynamo=False)


def iou(a, b) -> float:
    iw = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    ih = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = iw * ih
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def check_export(module, args, torch, image):
    """Every torch detection scoring 0.5 or more (a random model's scores stay near 1/91:
    then its 10 best) needs an ONNX one of its label with IoU 0.9 (matched, not compared
    in order: near-equal scores may come out reordered)."""
    import onnxruntime as ort

    sess = ort.InferenceSession(str(args.out), providers=["CPUExecutionProvider"])
    b, l, s = sess.run(None, {"image": image.numpy()})
    with torch.no_grad():
        tb, tl, ts = (t.numpy() for t in module(image))
    floor = min(0.5, float(sorted(ts)[-10])) if len(ts) >= 10 else 0.5
    for box, label, score in zip(tb, tl, ts):
        if score < floor:
            continue
        if not any(ol == label and iou(box, ob) >= 0.9 for ob, ol in zip(b, l)):
            raise SystemExit(f"{args.out}: the ONNX model lost the torch detection {label} {box} ({score:.3f})")
    print(f"check: {len(tb)} torch and {len(b)} ONNX detections on a random image agree", flush=True)


def main(argv=None):
    args = parse_args(argv)
    import torch

    check_mapping(COCO_TO_TAXONOMY, COCO_CATEGORIES, taxonomy_names())
    model = build_model(args, torch)
    module = single_image(model, torch)
    g = torch.Generator().manual_seed(args.seed + 1)
    image = torch.rand(3, args.height, args.width, generator=g)
    export(module, args, torch, image)
    if not args.no_check:
        check_export(module, args, torch, image)
    if args.random_weights:
        weights = f"random weights (seed {args.seed}, batch norms calibrated on random images)"
        flag = f"--random-weights --seed {args.seed}"
    elif args.weights:
        weights = f"torchvision weights {args.weights}"
        flag = f"--weights {args.weights}"
    else:
        weights = f"weights from {args.weights_file.name}"
        flag = f"--weights-file {args.weights_file}"
    min_size, max_size = args.min_size or args.height, args.max_size or args.width
    command = (f"python training/coco/export_torchvision.py --arch {args.arch} {flag} --out {args.out}"
               f" --width {args.width} --height {args.height} --min-size {min_size} --max-size {max_size}"
               f" --score-threshold {args.score_threshold} --box-score-thresh {args.box_score_thresh}"
               + (f" --rpn-proposals {args.rpn_proposals}" if args.rpn_proposals else ""))
    text = sidecar_text(
        name=f"coco-{ARCHS[args.arch].replace('_', '-')}",
        description=f"torchvision {ARCHS[args.arch]}, COCO's 91 labels, {weights}",
        width=args.width, height=args.height, score_threshold=args.score_threshold,
        training=f"COCO 2017 (torchvision's training), {weights}" if not args.random_weights else weights,
        command=command,
        config={"arch": args.arch, "min_size": min_size, "max_size": max_size,
                "box_score_thresh": float(args.box_score_thresh), "detections_per_image": args.detections,
                "rpn_proposals": args.rpn_proposals or model.rpn._post_nms_top_n["testing"]},
    )
    args.out.with_suffix(".toml").write_text(text)
    print(f"exported {args.out} ({args.out.stat().st_size / 1e6:.1f} MB) and {args.out.with_suffix('.toml')}",
          flush=True)


if __name__ == "__main__":
    sys.exit(main())
