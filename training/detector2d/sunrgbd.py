"""Reading garvey's SUN RGB-D-layout exports (see shared/DATA.md and crate garvey-dataset).

Conventions the training code relies on (the same as the Rust runtime):
- `K` and label 2D boxes are 1-based (MATLAB) in the files; everything here is converted
  to 0-based pixel-edge boxes x1 y1 x2 y2 (array column c spans [c, c+1)) and 0-based
  pixel-centre projections (array column c has its centre at u = c).
- 3D boxes are returned as garvey's OrientedBox in upright depth coordinates: centre,
  half extents (along the box x = orientation vector, along box y, up), yaw = atan2(oy, ox).

Two readers of one interface (ids, labels, calib, depth, image): `SimExport` reads
garvey's own exports strictly (any problem stops the run), `ToolboxExport` the real
SUN RGB-D toolbox export leniently (training/sunrgbd_toolbox.py); `open_export` picks one
by the training scripts' `--format`.
"""
from __future__ import annotations

import json
import os
import subprocess
import shutil
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
# Appended, not inserted: training/ must not shadow the callers' own modules.
sys.path.append(str(REPO / "training"))
import sunrgbd_toolbox  # noqa: E402


@dataclass
class Label:
    classname: str
    box2d: np.ndarray  # x1 y1 x2 y2, 0-based pixel edges
    center: np.ndarray  # upright depth, metres
    half_extents: np.ndarray  # along box x, box y, up
    yaw: float


def read_ids(root: Path, split: str) -> list[int]:
    p = root / f"{split}.txt"
    if not p.exists():
        raise FileNotFoundError(f"{p}: missing split file")
    return [int(t) for t in p.read_text().split()]


def read_calib(root: Path, i: int):
    lines = (root / "calib" / f"{i:06d}.txt").read_text().strip().splitlines()
    rtilt = np.array([float(v) for v in lines[0].split()], dtype=np.float64).reshape(3, 3, order="F")
    k = np.array([float(v) for v in lines[1].split()], dtype=np.float64).reshape(3, 3, order="F")
    return rtilt, k


def read_labels(root: Path, i: int) -> list[Label]:
    p = root / "label_dimension" / f"{i:06d}.txt"
    if not p.exists():
        p = root / "label" / f"{i:06d}.txt"
    out = []
    for line in p.read_text().splitlines():
        t = line.split()
        if not t:
            continue
        name = t[0]
        v = [float(x) for x in t[1:]]
        if len(v) not in (12, 16):
            raise ValueError(f"{p}: line with {len(t)} tokens")
        out.append(label_of(name, v))
    return out


def label_of(name: str, v: list[float]) -> Label:
    """A label from the 12 or 16 numbers after its class name (1-based 2D box)."""
    x, y, w, h = v[0:4]
    c = np.array(v[4:7])
    c1, c2, c3 = v[7:10]
    ox, oy = v[-2], v[-1]
    return Label(
        classname=name,
        box2d=np.array([x - 1.0, y - 1.0, x - 1.0 + w, y - 1.0 + h], dtype=np.float32),
        center=c,
        half_extents=np.array([c2, c1, c3]),
        yaw=float(np.arctan2(oy, ox)),
    )


def image_path(root: Path, i: int) -> Path:
    for ext in ("png", "jpg"):
        p = root / "image" / f"{i:06d}.{ext}"
        if p.exists():
            return p
    raise FileNotFoundError(f"{root}/image/{i:06d}.png|jpg: missing image")


def read_image(root: Path, i: int) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(image_path(root, i)).convert("RGB"))


def read_depth(root: Path, i: int) -> np.ndarray:
    """N x 6: upright depth x y z, rgb 0..1."""
    p = root / "depth" / f"{i:06d}.txt"
    a = np.loadtxt(p, dtype=np.float32, ndmin=2)
    return a.reshape(-1, 6)


def taxonomy_objects() -> list[tuple[str, str]]:
    return sunrgbd_toolbox.taxonomy(REPO)[0]


class SimExport:
    """garvey's simulator export, read strictly: the first problem stops the run."""

    def __init__(self, root: Path):
        self.root = root

    def ids(self, split: str) -> list[int]:
        return read_ids(self.root, split)

    def labels(self, i: int) -> list[Label]:
        return read_labels(self.root, i)

    def calib(self, i: int):
        return read_calib(self.root, i)

    def depth(self, i: int) -> np.ndarray:
        return read_depth(self.root, i)

    def image(self, i: int) -> np.ndarray:
        return read_image(self.root, i)

    def eval_split(self) -> str:
        """The split that `ids("test")` lists."""
        return "test"

    def done_reading(self, splits=()):
        """Nothing to report: a strict read skips nothing."""


class ToolboxExport(SimExport):
    """The real SUN RGB-D toolbox export, read leniently (training/sunrgbd_toolbox.py):
    labels with taxonomy class names after aliasing, only the parsing lines and depth rows;
    what was skipped is printed once by `done_reading`."""

    def __init__(self, root: Path):
        super().__init__(root)
        self.reader = sunrgbd_toolbox.ToolboxReader(root, [n for n, _ in taxonomy_objects()], repo=REPO)

    def ids(self, split: str) -> list[int]:
        return self.reader.split_ids(split)

    def labels(self, i: int) -> list[Label]:
        return [label_of(name, v) for _, name, v in self.reader.label_rows(i)]

    def depth(self, i: int) -> np.ndarray:
        return np.array(self.reader.depth_rows(i), dtype=np.float32).reshape(-1, 6)

    def image(self, i: int) -> np.ndarray:
        from PIL import Image

        return np.asarray(Image.open(self.reader.image_path(i)).convert("RGB"))

    def eval_split(self) -> str:
        return self.reader.eval_split()

    def done_reading(self, splits=()):
        """Reads the labels of `splits` not read yet (each file is read once), then prints
        the skip report of everything read."""
        for split in splits:
            for i in self.ids(split):
                self.reader.label_rows(i)
        print(self.reader.summary(), flush=True)


def open_export(root: Path, fmt: str) -> SimExport:
    """The reader of a training script's `--format`: `sim` or `sunrgbd`."""
    return {"sim": SimExport, "sunrgbd": ToolboxExport}[fmt](root)


add_format_option = sunrgbd_toolbox.add_format_option
parse_args_with_format = sunrgbd_toolbox.parse_args_with_format


def garvey_command() -> list[str]:
    """How to run the garvey binary: $GARVEY_BIN, a built release binary, or cargo run."""
    if os.environ.get("GARVEY_BIN"):
        return [os.environ["GARVEY_BIN"]]
    for d in ("target/release/garvey",):
        if (REPO / d).exists():
            return [str(REPO / d)]
    cargo = shutil.which("cargo") or "cargo"
    return [cargo, "run", "--release", "--quiet", "--bin", "garvey", "--"]


def ensure_sim_export(out: Path, frames: int, seed: int, width: int, height: int, depth_points: int) -> Path:
    """Runs `garvey sim export` once into `out` (skipped when `out/dataset.toml` exists)."""
    if (out / "dataset.toml").exists():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = garvey_command() + [
        "sim", "export", "--format", "sunrgbd", "--frames", str(frames), "--seed", str(seed),
        "--width", str(width), "--height", str(height), "--depth-points", str(depth_points),
        "--image-format", "png", "--out", str(out), "--overwrite",
    ]
    print("running:", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, cwd=REPO)
    return out


def detector_io_lines(width: int, height: int, labels_description: str) -> list[str]:
    """The sidecar lines of a torchvision-style detection graph's contract (docs/DATA.md,
    ONNX model contracts): `image` in, `boxes`, `labels` and `scores` out, and the
    normalisation (the graph normalises itself). Shared by garvey's own detector
    (training/detector2d/train.py) and a COCO export (training/coco/export_torchvision.py),
    which the pipeline reads the same way."""
    return [
        "[[inputs]]",
        'name = "image"',
        'dtype = "float32"',
        f"shape = [3, {height}, {width}]",
        'description = "RGB, 0..1, CHW, resized to the export size; the graph normalises"',
        "",
        "[[outputs]]",
        'name = "boxes"',
        'dtype = "float32"',
        'shape = ["detections", 4]',
        'description = "x1 y1 x2 y2 in input pixels"',
        "",
        "[[outputs]]",
        'name = "labels"',
        'dtype = "int64"',
        'shape = ["detections"]',
        f"description = {labels_description}",
        "",
        "[[outputs]]",
        'name = "scores"',
        'dtype = "float32"',
        'shape = ["detections"]',
        "",
        "[normalisation]",
        "scale = 0.00392156862745098",
        "mean = [0.0, 0.0, 0.0]",
        "std = [1.0, 1.0, 1.0]",
        "",
    ]


def toml_value(v) -> str:
    """A Python value as a TOML value, for the sidecars the training scripts write."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def single_image(model, torch):
    """A torchvision detection model with one image in and the three output tensors out,
    as the graph contract has them (torchvision takes a list of images and returns a list
    of dicts). `torch` is passed in so this module does not import it."""

    class SingleImage(torch.nn.Module):
        def __init__(self, m):
            super().__init__()
            self.m = m

        def forward(self, image):
            o = self.m([image])[0]
            return o["boxes"], o["labels"], o["scores"]

    return SingleImage(model).eval()
