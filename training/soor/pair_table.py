"""Vectorised SOOR encoding of every ordered pair of a scene at once (numpy), for training.

`pair_table(objects, config, n_obj, restriction)` returns the token ids of all ordered
pairs (i, j) of the scene's objects in the deterministic object order of SOOR.md:
an int16 array [n, n, width] whose diagonal holds the self pairs. Dropping objects (the
partial-view augmentation) is then a selection of rows and columns, because the words
of a pair depend only on its two objects. `sequence(table, kept, max_pairs)` builds the
sequence of a subset exactly as `soor_encoding.encode_scene` would for that subset.

The arithmetic is elementwise float64 in the same order as `soor_encoding.py` and
`encoding.rs` (sums of squares x, y, z, then sqrt), so the bits agree; `train.py`
checks this against `soor_encoding` on the first scenes of every run.
"""

import numpy as np

import soor_encoding as enc


def pair_table(objects, config, n_obj, restriction="full"):
    order = enc.object_order(objects)
    cls = np.array([objects[k][0] for k in order], dtype=np.int64)
    mn = np.array([objects[k][1] for k in order], dtype=np.float64).reshape(-1, 3)
    mx = np.array([objects[k][2] for k in order], dtype=np.float64).reshape(-1, 3)
    off = enc.offsets(n_obj)
    if restriction == "cooccurrence":
        t = np.empty((len(cls), len(cls), 2), dtype=np.int16)
        t[:, :, 0] = (off[1] + cls)[:, None]
        t[:, :, 1] = (off[5] + cls)[None, :]
        return t
    if restriction != "full":
        raise ValueError("unknown restriction %r" % restriction)
    vol = (mx[:, 0] - mn[:, 0]) * (mx[:, 1] - mn[:, 1]) * (mx[:, 2] - mn[:, 2])
    size = np.zeros(len(cls), dtype=np.int64)
    for th in config["size_m3"]:
        size += vol > th
    a1, a2 = mn[:, None, :], mx[:, None, :]
    b1, b2 = mn[None, :, :], mx[None, :, :]
    diffs = np.concatenate([a1 - b1, a2 - b2, a1 - b2, a2 - b1], axis=2)  # [n, n, 12]
    weights = (1 << np.arange(11, -1, -1)).astype(np.int64)
    v = ((diffs > 0.0).astype(np.int64) * weights).sum(axis=2)
    c = (mn + mx) * 0.5
    dc = c[:, None, :] - c[None, :, :]
    gap = np.maximum(np.maximum(b1 - a2, a1 - b2), 0.0)
    far = np.maximum(np.abs(a2 - b1), np.abs(b2 - a1))

    def norm(d):
        return np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])

    d = ((norm(dc) > config["center_m"]).astype(np.int64) << 2) | ((norm(gap) > config["min_m"]).astype(np.int64) << 1) \
        | (norm(far) > config["max_m"]).astype(np.int64)
    n = len(cls)
    t = np.empty((n, n, 6), dtype=np.int16)
    t[:, :, 0] = (off[0] + size)[:, None]
    t[:, :, 1] = (off[1] + cls)[:, None]
    t[:, :, 2] = off[2] + v
    t[:, :, 3] = off[3] + d
    t[:, :, 4] = (off[4] + size)[None, :]
    t[:, :, 5] = (off[5] + cls)[None, :]
    return t


def sequence(table, kept=None, max_pairs=enc.MAX_PAIRS):
    """[pairs, width] ids of the pairs among positions `kept` (sorted, in object order;
    None = all objects): lexicographic (i, j), i != j, truncated; one object pairs with
    itself."""
    if kept is None:
        sub = table
    else:
        sub = table[np.ix_(kept, kept)]
    k = sub.shape[0]
    if k == 1:
        return sub[0]  # [1, width]: the self pair
    # Only the first rows are needed: row i contributes k - 1 pairs.
    rows = min(k, -(-max_pairs // (k - 1)))
    sub = sub[:rows]
    mask = np.ones((rows, k), dtype=bool)
    idx = np.arange(rows)
    mask[idx, idx] = False
    return sub[mask][:max_pairs]
