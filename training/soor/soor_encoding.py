"""SOOR-3D encoding (SOOR.md), the Python twin of `plugins/soor/src/encoding.rs`.

Pure Python, no dependencies, so the golden-file test runs anywhere. Arithmetic is in
float64 with the same evaluation order as the Rust code (sums of squares x, y, z, then
sqrt), and the golden files in `plugins/soor/tests/golden/` hold both to the same tokens.

An object is a tuple ``(class_index, (x1, y1, z1), (x2, y2, z2))`` in the encoding frame
(upright depth: x right, y forward, z up), metres.
"""

import math

MAX_PAIRS = 200
WORDS_PER_PAIR = 6


def volume(o):
    _, a, b = o
    return (b[0] - a[0]) * (b[1] - a[1]) * (b[2] - a[2])


def center(o):
    _, a, b = o
    return ((a[0] + b[0]) * 0.5, (a[1] + b[1]) * 0.5, (a[2] + b[2]) * 0.5)


def from_oriented(cls, c, half, direction):
    """Extent of a gravity-aligned box: centre c, half extents along its own x, y, z,
    heading = direction (dx, dy) of its own x axis (no trigonometry, as in Rust)."""
    norm = math.sqrt(direction[0] * direction[0] + direction[1] * direction[1])
    if norm > 0.0:
        cos, sin = abs(direction[0] / norm), abs(direction[1] / norm)
    else:
        cos, sin = 1.0, 0.0
    ex = cos * half[0] + sin * half[1]
    ey = sin * half[0] + cos * half[1]
    ez = half[2]
    return (cls, (c[0] - ex, c[1] - ey, c[2] - ez), (c[0] + ex, c[1] + ey, c[2] + ez))


def image_box_object(cls, xywh, width, height):
    """2D SOOR: an image box as an object with unit depth extent (see encoding2d.rs)."""
    x, y, w, h = xywh
    return (cls, (x / width, y / height, 0.0), ((x + w) / width, (y + h) / height, 1.0))


def size_class(vol, thresholds):
    return sum(1 for t in thresholds if vol > t)


def size_thresholds_from_class_means(means):
    """Sort the per-class mean volumes, split into four quarters; each threshold is the
    midpoint between the last mean of a quarter and the first of the next (quarter k
    starts at floor(k n / 4))."""
    m = sorted(means)
    n = len(m)
    if n < 4:
        raise ValueError("need at least 4 class means, got %d" % n)
    out = []
    for k in (1, 2, 3):
        i = k * n // 4
        out.append((m[i - 1] + m[i]) * 0.5)
    return out


def relation_v(i, j):
    _, a1, a2 = i
    _, b1, b2 = j
    diffs = [
        a1[0] - b1[0], a1[1] - b1[1], a1[2] - b1[2],
        a2[0] - b2[0], a2[1] - b2[1], a2[2] - b2[2],
        a1[0] - b2[0], a1[1] - b2[1], a1[2] - b2[2],
        a2[0] - b1[0], a2[1] - b1[1], a2[2] - b1[2],
    ]
    v = 0
    for d in diffs:
        v = (v << 1) | (1 if d > 0.0 else 0)
    return v


def _norm3(d):
    return math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])


def distances(i, j):
    ci, cj = center(i), center(j)
    _, imin, imax = i
    _, jmin, jmax = j
    c = _norm3((ci[0] - cj[0], ci[1] - cj[1], ci[2] - cj[2]))
    gap = [max(max(jmin[k] - imax[k], imin[k] - jmax[k]), 0.0) for k in range(3)]
    far = [max(abs(imax[k] - jmin[k]), abs(jmax[k] - imin[k])) for k in range(3)]
    return c, _norm3(gap), _norm3(far)


def relation_d(i, j, t_center, t_min, t_max):
    c, mn, mx = distances(i, j)
    return ((1 if c > t_center else 0) << 2) | ((1 if mn > t_min else 0) << 1) | (1 if mx > t_max else 0)


def object_order(objects):
    keys = []
    for k, o in enumerate(objects):
        c = center(o)
        keys.append((-volume(o), o[0], c[0], c[1], c[2], k))
    # Python sorts tuples lexicographically and stably; -volume gives descending volume.
    return [k[-1] for k in sorted(keys, key=lambda t: t[:5])]


def pair_order(objects, max_pairs=MAX_PAIRS):
    order = object_order(objects)
    if len(order) == 1:
        return [(order[0], order[0])]
    pairs = []
    for i in order:
        for j in order:
            if i == j:
                continue
            if len(pairs) == max_pairs:
                return pairs
            pairs.append((i, j))
    return pairs


def encode_pair(i, j, config):
    t = config["size_m3"]
    return (
        size_class(volume(i), t),
        i[0],
        relation_v(i, j),
        relation_d(i, j, config["center_m"], config["min_m"], config["max_m"]),
        size_class(volume(j), t),
        j[0],
    )


def encode_scene(objects, config, order=None):
    """The pair words of a scene. `order` overrides the deterministic pair order (the
    training-time re-balancing augmentation permutes it); inference never does."""
    if not objects:
        return []
    pairs = order if order is not None else pair_order(objects, config.get("max_pairs", MAX_PAIRS))
    return [encode_pair(objects[i], objects[j], config) for i, j in pairs]


def offsets(num_objects):
    """First id of each word position in the shared vocabulary; 0 is padding."""
    a_i = 1
    o_i = a_i + 4
    v = o_i + num_objects
    d = v + 4096
    a_j = d + 8
    o_j = a_j + 4
    return [a_i, o_i, v, d, a_j, o_j]


def vocab_size(num_objects):
    return offsets(num_objects)[5] + num_objects


def ids(pairs, num_objects, restriction="full"):
    """Flat token ids, row-major [T, width]. restriction: 'full' (6 per pair) or
    'cooccurrence' (Object(i) Object(j))."""
    off = offsets(num_objects)
    out = []
    for p in pairs:
        if restriction == "full":
            out.extend(off[k] + p[k] for k in range(6))
        elif restriction == "cooccurrence":
            out.extend((off[1] + p[1], off[5] + p[5]))
        else:
            raise ValueError("unknown restriction %r" % restriction)
    return out
