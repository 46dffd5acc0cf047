"""The real SUN RGB-D, as the Frustum PointNets toolbox exports it (docs/DATA.md), read
leniently by the same rules as crate garvey-dataset's `_lenient` reads:

- splits `train.txt`/`val.txt`/`test.txt`, else `train_data_idx.txt`/`val_data_idx.txt`
  (ids padded or not); without a test split the val split serves as the test split;
- labels in `label_dimension/`, else `label/`; raw class names read through
  `assets/class_aliases.toml`; a label of a class still unknown, and a line that does not
  parse (13 or 17 tokens, finite numbers, no negative size), are skipped and counted;
- depth rows that are not 6 finite numbers (the NaN points some exports keep) are
  skipped and counted;
- scene labels in `scene/ID.txt`, else a root `scenes.txt` of `ID classname` lines; a
  scene the taxonomy lacks (SUN RGB-D's `furniture_store`, `idk`) is skipped and counted.

Every skip is counted in a `SkipReport` with its first `file:line`, printed once when
reading is done. A missing file still stops the run. Standard library only, so that the
SOOR reader (training/soor/data.py) shares it with the detector and frustum readers.
"""
from __future__ import annotations

import math
import struct
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
F32_MAX = 3.4028234663852886e38


class LayoutError(ValueError):
    """A line that does not follow the layout; the message starts with `file:line`."""


class SkipCount:
    """How often one kind of input was skipped, and where the first one was."""

    def __init__(self):
        self.count = 0
        self.first = ""

    def add(self, at: str):
        if self.count == 0:
            self.first = at
        self.count += 1


class SkipReport:
    """Everything a lenient read left out, by reason (garvey-dataset's `SkipReport`, plus
    the frames of unknown scene classes that SOOR training drops)."""

    def __init__(self):
        self.unknown_classes: dict[str, SkipCount] = {}
        self.malformed_labels = SkipCount()
        self.bad_depth_rows = SkipCount()
        self.unknown_scenes: dict[str, SkipCount] = {}

    def unknown_class(self, name: str, at: str):
        self.unknown_classes.setdefault(name, SkipCount()).add(at)

    def unknown_scene(self, name: str, at: str):
        self.unknown_scenes.setdefault(name, SkipCount()).add(at)

    def lines(self) -> list[str]:
        """One line per reason that occurred, worded as the Rust report's."""
        out = []
        if self.unknown_classes:
            out.append("skipped %d labels of unknown object classes: %s" % named_counts(self.unknown_classes))
        if self.malformed_labels.count:
            out.append("skipped %d malformed label lines (first %s)" % (self.malformed_labels.count, self.malformed_labels.first))
        if self.bad_depth_rows.count:
            out.append("skipped %d depth rows that are not 6 finite numbers (first %s)"
                       % (self.bad_depth_rows.count, self.bad_depth_rows.first))
        if self.unknown_scenes:
            out.append("skipped %d frames of unknown scene classes: %s" % named_counts(self.unknown_scenes))
        return out

    def summary(self) -> str:
        """The whole report as one line."""
        return "skip report: " + ("; ".join(self.lines()) or "nothing skipped")


def named_counts(counts: dict[str, SkipCount]) -> tuple[int, str]:
    """The total and `'name' count (first file:line)` per name, in name order."""
    total = sum(c.count for c in counts.values())
    return total, ", ".join("'%s' %d (first %s)" % (n, c.count, c.first) for n, c in sorted(counts.items()))


# ---------------------------------------------------------------- text

def numbered_tokens(path: Path):
    """(1-based line, tokens) of the non-blank lines of a file."""
    with open(path) as f:
        for n, line in enumerate(f, 1):
            t = line.split()
            if t:
                yield n, t


def f32(text: str) -> float:
    """A decimal string rounded to float32, as a Python float (exact); OverflowError past
    the float32 range. The Rust readers parse f32, so both sides see the same numbers."""
    return struct.unpack("f", struct.pack("f", float(text)))[0]


def finite_f32(path: Path, line: int, tokens: list[str], index: int) -> float:
    """Token `index` (0-based) as a finite float32, else a LayoutError naming it."""
    tok = tokens[index]
    at = "%s:%d: token %d" % (path, line, index + 1)
    try:
        # Python's float() takes `1_000`; Rust's parse does not.
        v = f32(tok) if "_" not in tok else None
    except ValueError:
        v = None
    except OverflowError:
        v = math.inf  # Rust reads a number past f32's range as infinity
    if v is None:
        raise LayoutError("%s: '%s' is not a number" % (at, tok))
    if not math.isfinite(v):
        raise LayoutError("%s: '%s' is not a finite number" % (at, tok))
    return v


def label_numbers(path: Path, line: int, tokens: list[str]) -> list[float]:
    """The 12 or 16 numbers after the class name of one label line (garvey-dataset's
    `parse_label_tokens`): a wrong count, a bad number or a negative size raises."""
    if len(tokens) not in (13, 17):
        raise LayoutError("%s:%d: expected 13 tokens (classname xmin ymin w2d h2d cx cy cz c1 c2 c3 ox oy) "
                          "or 17 (with 4 basis numbers before ox oy), found %d" % (path, line, len(tokens)))
    v = [finite_f32(path, line, tokens, k) for k in range(1, len(tokens))]
    for k in (7, 8, 9):
        if v[k] < 0:
            raise LayoutError("%s:%d: token %d: box size c%d = %s is negative" % (path, line, k + 2, k - 6, v[k]))
    for k, name in ((2, "w2d"), (3, "h2d")):
        if v[k] < 0:
            raise LayoutError("%s:%d: token %d: 2D box %s = %s is negative" % (path, line, k + 2, name, v[k]))
    return v


def depth_row(path: Path, line: int, tokens: list[str]) -> list[float]:
    """One depth row, x y z r g b, else a LayoutError."""
    if len(tokens) != 6:
        raise LayoutError("%s:%d: expected 6 numbers (x y z r g b), found %d" % (path, line, len(tokens)))
    try:
        # Fast path for the many good rows of a real depth file (~10^5 a frame).
        v = [float(t) for t in tokens]
        if all(math.isfinite(x) and abs(x) <= F32_MAX for x in v) and not any("_" in t for t in tokens):
            return v
    except ValueError:
        pass
    return [finite_f32(path, line, tokens, k) for k in range(6)]


def read_ids(path: Path) -> list[int]:
    """The frame ids of a split file, one per line, padded or not."""
    ids = []
    for n, t in numbered_tokens(path):
        if len(t) != 1:
            raise LayoutError("%s:%d: expected one frame id, found %d tokens" % (path, n, len(t)))
        if not t[0].isdigit():
            raise LayoutError("%s:%d: token 1: '%s' is not a frame id" % (path, n, t[0]))
        ids.append(int(t[0]))
    return ids


# ---------------------------------------------------------------- command lines

def add_format_option(parser):
    """The training scripts' `--format` of `--data`."""
    parser.add_argument(
        "--format", choices=("sim", "sunrgbd"), default="sim",
        help="layout of --data: `sim`, garvey's own export, read strictly; `sunrgbd`, the real SUN RGB-D as the "
             "Frustum PointNets toolbox exports it (train_data_idx.txt / val_data_idx.txt, raw class names through "
             "assets/class_aliases.toml, jpg frames of any size), read leniently: unknown classes, malformed label "
             "lines, non-finite depth rows and frames of unknown scene classes are skipped and counted in one skip "
             "report")


def parse_args_with_format(parser):
    """The parsed arguments; `--format sunrgbd` needs `--data`."""
    args = parser.parse_args()
    if args.format == "sunrgbd" and not args.data:
        parser.error("--format sunrgbd needs --data DIR (the toolbox export)")
    return args


# ---------------------------------------------------------------- names

def taxonomy(root: Path = REPO) -> tuple[list[tuple[str, str]], list[str]]:
    """(object (name, kind) pairs, scene names) of assets/taxonomy.toml, in id order."""
    t = tomllib.loads((Path(root) / "assets" / "taxonomy.toml").read_text())
    return [(o["name"], o["kind"]) for o in t["objects"]], list(t["scenes"])


def class_aliases(root: Path = REPO) -> dict[str, str]:
    """Raw SUN RGB-D class name -> taxonomy class (assets/class_aliases.toml)."""
    return tomllib.loads((Path(root) / "assets" / "class_aliases.toml").read_text()).get("aliases", {})


# ---------------------------------------------------------------- the folder

class ToolboxReader:
    """One toolbox export folder. Each label file is read (and its skips counted) once."""

    def __init__(self, root, object_names, scene_names=(), repo: Path = REPO):
        self.root = Path(root)
        self.label_dir = self.root / "label_dimension"
        if not self.label_dir.is_dir():
            self.label_dir = self.root / "label"
        self.objects = set(object_names)
        self.scenes = set(scene_names)
        self.aliases = class_aliases(repo)
        self.skips = SkipReport()
        self.labels_read, self.depth_read = 0, 0
        self._labels: dict[int, list] = {}
        self._scenes: dict[int, str | None] = {}
        self._scenes_file: dict[int, tuple[str, str]] | None = None
        self._said_val_is_test = False

    def split_path(self, split: str) -> Path:
        ours, toolbox = self.root / ("%s.txt" % split), self.root / ("%s_data_idx.txt" % split)
        return ours if ours.exists() or not toolbox.exists() else toolbox

    def split_ids(self, split: str) -> list[int]:
        """The ids of a split; `test` is the val split when the export has no test list."""
        p = self.split_path(split)
        if split == "test" and not p.exists():
            p = self.split_path("val")
            if not self._said_val_is_test:
                print("%s: no test split (test.txt / test_data_idx.txt): the val split %s serves as the test split"
                      % (self.root, p.name), flush=True)
                self._said_val_is_test = True
        if not p.exists():
            raise FileNotFoundError("%s: missing split file (or %s_data_idx.txt)" % (self.root / (split + ".txt"), split))
        return read_ids(p)

    def eval_split(self) -> str:
        """The split that `split_ids("test")` lists: `test`, or `val` when there is none."""
        return "test" if self.split_path("test").exists() else "val"

    def class_name(self, name: str) -> str | None:
        """The taxonomy class of a raw name after aliasing, if it has one."""
        name = self.aliases.get(name, name)
        return name if name in self.objects else None

    def label_rows(self, i: int) -> list[tuple[int, str, list[float]]]:
        """(line, taxonomy class, 12 or 16 numbers) of the labels of frame `i` that parse
        and have a class; the others are counted in `skips`."""
        if i not in self._labels:
            path = self.label_dir / ("%06d.txt" % i)
            rows = []
            for n, t in numbered_tokens(path):
                try:
                    v = label_numbers(path, n, t)
                except LayoutError as e:
                    self.skips.malformed_labels.add(str(e))
                    continue
                name = self.class_name(t[0])
                if name is None:
                    self.skips.unknown_class(t[0], "%s:%d" % (path, n))
                else:
                    rows.append((n, name, v))
            self.labels_read += 1
            self._labels[i] = rows
        return self._labels[i]

    def depth_rows(self, i: int) -> list[list[float]]:
        """The depth rows of frame `i` that are 6 finite numbers; the others are counted."""
        path = self.root / "depth" / ("%06d.txt" % i)
        rows = []
        for n, t in numbered_tokens(path):
            try:
                rows.append(depth_row(path, n, t))
            except LayoutError as e:
                self.skips.bad_depth_rows.add(str(e))
        self.depth_read += 1
        return rows

    def image_path(self, i: int) -> Path:
        """`image/ID.jpg`, else `.png` (the Rust reader's order)."""
        for ext in ("jpg", "png"):
            p = self.root / "image" / ("%06d.%s" % (i, ext))
            if p.exists():
                return p
        raise FileNotFoundError("%s/image/%06d.jpg|png: missing image" % (self.root, i))

    def scene(self, i: int) -> str | None:
        """The scene class of frame `i`, or None (counted once) when the taxonomy lacks it."""
        if i not in self._scenes:
            name, at = self.scene_label(i)
            if name not in self.scenes:
                self.skips.unknown_scene(name, at)
            self._scenes[i] = name if name in self.scenes else None
        return self._scenes[i]

    def scene_label(self, i: int) -> tuple[str, str]:
        """(scene name as written, file:line): `scene/ID.txt`, else its `scenes.txt` line."""
        path = self.root / "scene" / ("%06d.txt" % i)
        if path.is_file():
            lines = list(numbered_tokens(path))
            if len(lines) != 1 or len(lines[0][1]) != 1:
                raise LayoutError("%s:1: expected a single line with the scene class name" % path)
            return lines[0][1][0], "%s:%d" % (path, lines[0][0])
        if self._scenes_file is None:
            self._scenes_file = read_scenes_file(self.root / "scenes.txt")
        if i not in self._scenes_file:
            raise LayoutError("%s: no scene label for frame %06d" % (self.root / "scenes.txt", i))
        return self._scenes_file[i]

    def summary(self) -> str:
        """The skip report and how much was read, as one line."""
        return "%s (%d label files, %d depth files read)" % (self.skips.summary(), self.labels_read, self.depth_read)


def read_scenes_file(path: Path) -> dict[int, tuple[str, str]]:
    """id -> (scene name, file:line) of a root `scenes.txt`."""
    if not path.is_file():
        raise FileNotFoundError("%s: missing file (scene/ID.txt or scenes.txt)" % path)
    out = {}
    for n, t in numbered_tokens(path):
        if len(t) != 2 or not t[0].isdigit():
            raise LayoutError("%s:%d: expected 'ID classname', found %s" % (path, n, " ".join(t)))
        out[int(t[0])] = (t[1], "%s:%d" % (path, n))
    return out
