"""Train garvey's scene classifiers and export them to ONNX with sidecars.

    python training/soor/train.py --sim-scenes 25000          # simulate, train, export all
    python training/soor/train.py --data data/soor-sim-25200  # an existing export
    python training/soor/train.py --data DIR --models soor3d_pairs --epochs 3
    python training/soor/train.py --data SUNRGBD --format sunrgbd   # the real toolbox export

Models (SOOR.md): `soor3d_pairs` (the default classifier), `soor3d_words` (thesis
layout), `cooccurrence` (Object(i) Object(j) words only), `soor2d` (Song et al. 2020 on
image boxes), `bag` (class counts -> multinomial logistic regression).

Splits come from the export's train/val/test lists, which garvey draws by building; this
script refuses splits that share a building. Classes with fewer than --min-per-class
training scenes are re-balanced with copies whose pair order is permuted. Early stopping
on validation top-1. Everything resumable: checkpoints and the encoded data live under
--work (default training/soor/checkpoints/, git-ignored); logs go to --work/train.log.

`--format sunrgbd` reads --data as the real SUN RGB-D toolbox export (docs/DATA.md):
train_data_idx.txt / val_data_idx.txt (the val split then also serves as the test
split), raw class names through assets/class_aliases.toml, scene labels from scenes.txt
or scene/ID.txt; unknown object classes and malformed label lines are skipped, frames of
a scene class the taxonomy lacks dropped, all counted in one skip report. Quick check:

    python training/soor/train.py --data DIR --format sunrgbd --models soor3d_pairs,bag \
        --epochs 1 --min-per-class 2 --out /tmp/soor --work /tmp/soor/work --restart
"""

import argparse
import json
import math
import os
import random
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402

import soor_encoding as enc  # noqa: E402
import pair_table as pt  # noqa: E402
import data as ds  # noqa: E402

ALL_MODELS = ["soor3d_pairs", "cooccurrence", "bag", "soor2d", "soor3d_words"]


def log(msg):
    line = "%s %s" % (time.strftime("%H:%M:%S"), msg)
    print(line, flush=True)
    if LOG_PATH:
        with open(LOG_PATH, "a") as f:
            f.write(line + "\n")


LOG_PATH = None


# ---------------------------------------------------------------- thresholds

def size_thresholds(scenes, key):
    sums, counts = {}, {}
    for s in scenes:
        for o in s[key]:
            sums[o[0]] = sums.get(o[0], 0.0) + enc.volume(o)
            counts[o[0]] = counts.get(o[0], 0) + 1
    means = [sums[c] / counts[c] for c in sorted(sums)]
    return enc.size_thresholds_from_class_means(means)


def distance_quantiles(scenes, key, qs, max_pairs=enc.MAX_PAIRS, sample=3000, seed=0):
    rng = random.Random(seed)
    pool = scenes if len(scenes) <= sample else rng.sample(scenes, sample)
    dc, dn, dx = [], [], []
    for s in pool:
        objs = s[key]
        if not objs:
            continue
        for i, j in enc.pair_order(objs, max_pairs):
            c, mn, mx = enc.distances(objs[i], objs[j])
            dc.append(c)
            dn.append(mn)
            dx.append(mx)
    out = []
    for q in qs:
        pick = lambda v: sorted(v)[min(len(v) - 1, int(q * len(v)))]  # noqa: E731
        out.append({"center_m": pick(dc), "min_m": pick(dn), "max_m": pick(dx)})
    return out


# ---------------------------------------------------------------- encoding

def table_split(scenes, key, config, restriction, n_obj):
    """[(pair table [n, n, width] int16, label, object classes)] of the scenes with objects."""
    out = []
    for s in scenes:
        objs = s[key]
        if not objs:
            continue
        t = pt.pair_table(objs, config, n_obj, restriction)
        out.append((t, s["label"], [objs[k][0] for k in enc.object_order(objs)]))
    return out


def check_tables(scenes, key, tables, config, restriction, n_obj, count=300):
    """The vectorised encoder must give the reference encoder's ids (soor_encoding.py)."""
    with_objs = [s for s in scenes if s[key]]
    for s, (t, _, _) in list(zip(with_objs, tables))[:count]:
        want = enc.ids(enc.encode_scene(s[key], config), n_obj, restriction)
        got = pt.sequence(t, None, config.get("max_pairs", enc.MAX_PAIRS)).reshape(-1).tolist()
        if got != want:
            raise RuntimeError("pair_table.py disagrees with soor_encoding.py on scene %s" % s["id"])


def partial_view(n, partial, rng):
    """Positions (object order) seen in one augmented view: with probability `partial`,
    a uniformly random subset of 1..n-1 objects (a room seen through a doorway, part of a
    room in view), else all of them (None)."""
    if n > 1 and rng.random() < partial:
        k = int(rng.integers(1, n))
        return np.sort(rng.choice(n, size=k, replace=False))
    return None


def epoch_items(tables, n_classes, min_per_class, partial, max_pairs, seed, epoch):
    """One epoch of training sequences: every scene once (a partial view with probability
    `partial`), plus copies of classes with fewer than `min_per_class` scenes whose pair
    order is a random permutation (SOOR.md re-balancing), until each has that many."""
    rng = np.random.default_rng([seed, epoch])
    items = [(pt.sequence(t, partial_view(t.shape[0], partial, rng), max_pairs), y) for t, y, _ in tables]
    by_class = {}
    for k, (_, y, _) in enumerate(tables):
        by_class.setdefault(y, []).append(k)
    for y, ks in sorted(by_class.items()):
        for m in range(max(0, min_per_class - len(ks))):
            t = tables[ks[m % len(ks)]][0]
            seq = pt.sequence(t, partial_view(t.shape[0], partial, rng), max_pairs)
            items.append((seq[rng.permutation(len(seq))], y))
    return items


def eval_items(tables, max_pairs, drop=0.0, seed=12345):
    """Deterministic sequences (no permutation); `drop` > 0 removes each object with that
    probability (at least one stays), a fixed partial-view test."""
    rng = np.random.default_rng(seed)
    out = []
    for t, y, _ in tables:
        kept = None
        if drop > 0.0:
            keep = rng.random(t.shape[0]) >= drop
            if not keep.any():
                keep[int(rng.integers(t.shape[0]))] = True
            kept = np.nonzero(keep)[0]
        out.append((pt.sequence(t, kept, max_pairs), y))
    return out


def counts_items(tables, n_obj, n_classes, min_per_class, partial, seed, epoch, drop=0.0):
    """Bag-of-objects vectors, with the same partial views and class re-balancing."""
    rng = np.random.default_rng(12345 if epoch is None else [seed, epoch])

    def vec(classes, kept):
        v = np.zeros(n_obj, dtype=np.float32)
        for c in (classes if kept is None else [classes[k] for k in kept]):
            v[c] += 1.0
        return v
    if epoch is None:  # evaluation
        items = []
        for _, y, cl in tables:
            kept = None
            if drop > 0.0:
                keep = rng.random(len(cl)) >= drop
                if not keep.any():
                    keep[int(rng.integers(len(cl)))] = True
                kept = np.nonzero(keep)[0]
            items.append((vec(cl, kept), y))
        return items
    items = [(vec(cl, partial_view(len(cl), partial, rng)), y) for _, y, cl in tables]
    by_class = {}
    for k, (_, y, _) in enumerate(tables):
        by_class.setdefault(y, []).append(k)
    for y, ks in sorted(by_class.items()):
        for m in range(max(0, min_per_class - len(ks))):
            cl = tables[ks[m % len(ks)]][2]
            items.append((vec(cl, partial_view(len(cl), partial, rng)), y))
    return items


# ---------------------------------------------------------------- models

def build_models(torch):
    nn = torch.nn

    class SoorGru(nn.Module):
        """Embedding -> GRU -> h at the last real step -> FC -> ReLU -> FC (logits)."""

        def __init__(self, vocab, n_classes, layout, width, emb=32, hidden=128, fc=128):
            super().__init__()
            self.layout, self.width = layout, width
            self.emb = nn.Embedding(vocab, emb, padding_idx=0)
            step_in = emb * width if layout == "pairs" else emb
            self.gru = nn.GRU(step_in, hidden, batch_first=True)
            self.fc1 = nn.Linear(hidden, fc)
            self.fc2 = nn.Linear(fc, n_classes)

        def forward(self, tokens, lengths):
            x = self.emb(tokens)
            if self.layout == "pairs":
                x = x.flatten(2)  # [B, T, width * emb]: the six word embeddings side by side
            y, _ = self.gru(x)
            idx = (lengths - 1).clamp(min=0).view(-1, 1, 1).expand(-1, 1, y.shape[2])
            h = y.gather(1, idx).squeeze(1)
            return self.fc2(torch.relu(self.fc1(h)))

    class Bag(nn.Module):
        def __init__(self, n_obj, n_classes):
            super().__init__()
            self.lin = nn.Linear(n_obj, n_classes)

        def forward(self, counts):
            return self.lin(counts)

    return SoorGru, Bag


def batches_seq(torch, items, width, layout, batch, shuffle, rng):
    """Batches of (item indices, tokens, lengths, labels); items are ([pairs, width] ids,
    label). Right padding with 0; lengths count pairs (pairs layout) or words (words)."""
    order = list(range(len(items)))
    if shuffle:
        rng.shuffle(order)
        # Bucket by length inside chunks so padding stays small.
        chunk = batch * 20
        order = sum((sorted(order[i:i + chunk], key=lambda k: len(items[k][0])) for i in range(0, len(order), chunk)), [])
        groups = [order[i:i + batch] for i in range(0, len(order), batch)]
        rng.shuffle(groups)
    else:
        order.sort(key=lambda k: len(items[k][0]))
        groups = [order[i:i + batch] for i in range(0, len(order), batch)]
    for g in groups:
        steps = max(len(items[k][0]) for k in g)
        t = np.zeros((len(g), steps, width), dtype=np.int64)
        lens = np.zeros(len(g), dtype=np.int64)
        for r, k in enumerate(g):
            seq = items[k][0]
            t[r, :len(seq)] = seq
            lens[r] = len(seq) if layout == "pairs" else len(seq) * width
        t = torch.from_numpy(t)
        if layout != "pairs":
            t = t.view(len(g), steps * width)
        y = torch.tensor([items[k][1] for k in g], dtype=torch.long)
        yield g, t, torch.from_numpy(lens), y


def batches_bag(torch, items, batch, shuffle, rng):
    order = list(range(len(items)))
    if shuffle:
        rng.shuffle(order)
    for i in range(0, len(order), batch):
        g = order[i:i + batch]
        x = torch.from_numpy(np.stack([items[k][0] for k in g]))
        y = torch.tensor([items[k][1] for k in g], dtype=torch.long)
        yield g, x, None, y


def evaluate(torch, model, batcher, n_classes):
    """(top1, top2, top3, probs per item in item order, labels)."""
    model.eval()
    probs, labels, index = [], [], []
    with torch.no_grad():
        for g, x, lens, y in batcher():
            logits = model(x, lens) if lens is not None else model(x)
            probs.append(torch.softmax(logits, 1))
            labels.append(y)
            index.extend(g)
    p = torch.cat(probs)
    y = torch.cat(labels)
    top = p.topk(3, 1).indices
    hit = [(top[:, :k] == y[:, None]).any(1).float().mean().item() for k in (1, 2, 3)]
    inv = sorted(range(len(index)), key=lambda r: index[r])
    return hit[0], hit[1], hit[2], p[inv], y[inv]


def metrics(torch, p, y, scene_names):
    top = p.topk(3, 1).indices
    out = {"n": int(len(y))}
    for k in (1, 2, 3):
        out["top%d" % k] = round((top[:, :k] == y[:, None]).any(1).float().mean().item(), 4)
    per = {}
    for c, name in enumerate(scene_names):
        m = y == c
        if m.any():
            per[name] = round((top[m, :1] == c).any(1).float().mean().item(), 4)
    out["per_class"] = per
    groups = {}
    for g, names in ds.GROUPS.items():
        ids = torch.tensor([scene_names.index(n) for n in names])
        m = (y[:, None] == ids[None, :]).any(1)
        if m.any():
            groups[g] = {
                "n": int(m.sum()),
                "top1": round((top[m, :1] == y[m, None]).any(1).float().mean().item(), 4),
                "top3": round((top[m, :3] == y[m, None]).any(1).float().mean().item(), 4),
            }
    out["groups"] = groups
    return out


def train_model(torch, name, model, make_train, make_val, args, work):
    ckpt = os.path.join(work, name + ".pt")
    opt = torch.optim.Adam(model.parameters(), lr=args.lr, weight_decay=1e-5 if name != "bag" else 1e-4)
    state = {"epoch": 0, "best": -1.0, "best_state": None, "bad": 0, "seconds": 0.0}
    if os.path.exists(ckpt) and not args.restart:
        saved = torch.load(ckpt, weights_only=False)
        model.load_state_dict(saved["model"])
        opt.load_state_dict(saved["opt"])
        state = saved["state"]
        state.setdefault("seconds", 0.0)
        log("%s: resumed at epoch %d (best val top-1 %.4f)" % (name, state["epoch"], state["best"]))
    loss_fn = torch.nn.CrossEntropyLoss()
    # The words layout runs 6 GRU steps per pair: its epochs take about 6x as long.
    words = name == "soor3d_words"
    max_minutes = args.words_max_minutes if words else args.max_minutes
    max_epochs = args.words_epochs if words else args.epochs
    while state["epoch"] < max_epochs and state["bad"] < args.patience:
        if max_minutes and state["seconds"] > 60.0 * max_minutes:
            log("%s: time budget of %s min spent after %d epochs" % (name, max_minutes, state["epoch"]))
            break
        model.train()
        t0, total, nb = time.time(), 0.0, 0
        budget_s = 60.0 * max_minutes - state["seconds"] if max_minutes else None
        for _, x, lens, y in make_train(state["epoch"]):
            if budget_s is not None and time.time() - t0 > budget_s:
                # A slow model (the words layout: 1,200 steps) may not finish an epoch
                # inside the budget: stop mid-epoch, still validate and keep the best.
                log("%s: time budget reached after %d batches of epoch %d" % (name, nb, state["epoch"] + 1))
                break
            opt.zero_grad()
            logits = model(x, lens) if lens is not None else model(x)
            loss = loss_fn(logits, y)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 5.0)
            opt.step()
            total += loss.item()
            nb += 1
        v1, v2, v3, _, _ = evaluate(torch, model, make_val, None)
        state["epoch"] += 1
        state["seconds"] += time.time() - t0
        if v1 > state["best"]:
            state["best"], state["bad"] = v1, 0
            state["best_state"] = {k: v.clone() for k, v in model.state_dict().items()}
        else:
            # No progress: halve the learning rate before the next try (early stopping
            # ends the run after --patience such epochs in a row).
            state["bad"] += 1
            for group in opt.param_groups:
                group["lr"] *= 0.5
        log("%s: epoch %d loss %.4f val top1 %.4f top3 %.4f (%.0f s)" % (name, state["epoch"], total / max(nb, 1), v1, v3, time.time() - t0))
        torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "state": state}, ckpt)
    if state["best_state"] is not None:
        model.load_state_dict(state["best_state"])
    return state


# ---------------------------------------------------------------- export

def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int,)):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def toml_table(name, d):
    lines = ["[%s]" % name]
    nested = []
    for k, v in d.items():
        if isinstance(v, dict):
            nested.append((k, v))
        else:
            lines.append("%s = %s" % (k, toml_value(v)))
    text = "\n".join(lines) + "\n"
    for k, v in nested:
        text += "\n" + toml_table(name + "." + k, v)
    return text


def write_sidecar(path, model_name, kind, description, inputs, outputs, classes, thresholds, config, training, metrics_d):
    parts = ["# Sidecar of %s (DATA.md \"ONNX model contracts\"), written by training/soor/train.py.\n" % os.path.basename(path.replace(".toml", ".onnx")),
             "format = 1\n", "classes = %s\n" % toml_value(classes), "\n",
             toml_table("model", {"name": model_name, "kind": kind, "opset": 17, "description": description})]
    for kind_name, specs in (("inputs", inputs), ("outputs", outputs)):
        for s in specs:
            parts.append("\n[[%s]]\nname = %s\ndtype = %s\nshape = %s\n" % (kind_name, json.dumps(s[0]), json.dumps(s[1]), toml_value(s[2])))
    if thresholds:
        parts.append("\n" + toml_table("thresholds", thresholds))
    parts.append("\n" + toml_table("config", config))
    parts.append("\n" + toml_table("training", training))
    parts.append("\n" + toml_table("metrics", metrics_d))
    with open(path, "w") as f:
        f.write("".join(parts))


def export_onnx(torch, model, path, sample_inputs, input_names, dynamic_axes):
    model.eval()
    torch.onnx.export(model, sample_inputs, path, input_names=input_names, output_names=["logits"],
                      dynamic_axes=dynamic_axes, opset_version=17, dynamo=False)
    import numpy as np
    import onnxruntime as ort
    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    feeds = {n: t.numpy() for n, t in zip(input_names, sample_inputs)}
    got = sess.run(["logits"], feeds)[0]
    want = model(*sample_inputs).detach().numpy()
    err = float(np.abs(got - want).max())
    log("exported %s (max |onnxruntime - torch| = %.2e)" % (path, err))
    if err > 1e-4:
        raise RuntimeError("ONNX export of %s disagrees with torch by %g" % (path, err))


# ---------------------------------------------------------------- main

def simulate(n, out, seed):
    per_class = int(math.ceil(n / 21.0))
    if os.path.exists(os.path.join(out, "train.txt")):
        log("using the existing simulator export in %s" % out)
        return
    garvey = os.environ.get("GARVEY_BIN") or os.path.join(ROOT, "target", "release", "garvey")
    cmd = [garvey] if os.path.exists(garvey) else ["cargo", "run", "--release", "-q", "--"]
    cmd += ["sim", "export", "--per-class", str(per_class), "--labels-only", "--seed", str(seed), "--out", out]
    log("simulating: " + " ".join(cmd))
    subprocess.run(cmd, cwd=ROOT, check=True)


def main():
    global LOG_PATH
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--data", help="a SUN RGB-D-layout folder with train/val/test lists (or, with --format "
                                    "sunrgbd, train_data_idx.txt/val_data_idx.txt)")
    src.add_argument("--sim-scenes", type=int, help="export this many balanced scenes from the simulator first")
    ap.add_argument("--sim-seed", type=int, default=0)
    ds.toolbox.add_format_option(ap)
    ap.add_argument("--models", default=",".join(ALL_MODELS), help="comma list of " + ", ".join(ALL_MODELS))
    ap.add_argument("--out", default=os.path.join(ROOT, "assets", "models"), help="folder of the ONNX files and sidecars")
    ap.add_argument("--work", help="checkpoints, logs and results (default training/soor/checkpoints/<data folder name>)")
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--patience", type=int, default=4)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--hidden", type=int, default=64, help="GRU hidden size (64 keeps a 200-pair scene under 2 ms on one core)")
    ap.add_argument("--min-per-class", type=int, default=1000)
    ap.add_argument("--threads", type=int, default=1, help="torch threads")
    ap.add_argument("--partial", type=float, default=0.5,
                    help="probability that a training scene is shown as a partial view (a random 1..n-1 of its objects) in an epoch")
    ap.add_argument("--test-drop", type=float, default=0.5,
                    help="the partial-view test metric drops each test object with this probability")
    ap.add_argument("--max-minutes", type=float, default=35.0, help="training time budget per model (0 = none)")
    ap.add_argument("--words-max-minutes", type=float, default=70.0,
                    help="time budget of the words-layout model, whose epochs take ~6x as long (0 = none)")
    ap.add_argument("--words-epochs", type=int, default=60, help="epoch limit of the words-layout model")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--limit", type=int, default=0, help="frames per split (0 = all), for smoke tests")
    ap.add_argument("--tune-distances", action="store_true", help="pick distance thresholds on validation among quantiles 0.33/0.5/0.67 (three short trainings)")
    ap.add_argument("--skip-unknown", action="store_true")
    ap.add_argument("--extra", action="append", default=[], metavar="DIR",
                    help="another SUN RGB-D-layout folder (repeatable), e.g. detections written by "
                         "`garvey perception eval --write-labels`: its train and val scenes join --data's, "
                         "its test split is scored apart (metrics.extra_*); thresholds stay --data's")
    ap.add_argument("--restart", action="store_true", help="ignore checkpoints")
    args = ds.toolbox.parse_args_with_format(ap)

    if args.sim_scenes:
        args.data = os.path.join(ROOT, "data", "soor-sim-%d" % args.sim_scenes)
    if not args.work:
        args.work = os.path.join(HERE, "checkpoints", os.path.basename(os.path.normpath(args.data)))
    os.makedirs(args.work, exist_ok=True)
    os.makedirs(args.out, exist_ok=True)
    LOG_PATH = os.path.join(args.work, "train.log")
    import torch
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)

    command = " ".join(["python", "training/soor/train.py"] + sys.argv[1:])
    if args.sim_scenes:
        simulate(args.sim_scenes, args.data, args.sim_seed)
    object_names, scene_names = ds.load_taxonomy(ROOT)
    n_obj, n_cls = len(object_names), len(scene_names)
    if args.format == "sunrgbd":
        splits, reader = ds.read_toolbox_dataset(args.data, object_names, scene_names, args.limit)
        log(reader.summary())
    else:
        splits = ds.read_dataset(args.data, object_names, scene_names, args.skip_unknown, args.limit)
    for s in ("train", "val", "test"):
        if s not in splits:
            raise SystemExit("%s has no %s.txt" % (args.data, s))
    extras = {}
    for d in args.extra:
        ex = ds.read_dataset(d, object_names, scene_names, args.skip_unknown, args.limit)
        for s in ("train", "val", "test"):
            ex.setdefault(s, [])
        extras[os.path.basename(os.path.normpath(d))] = ex
        log("extra %s: %s scenes" % (d, {s: len(v) for s, v in ex.items()}))
    bsets = {s: {x["building"] for x in splits[s] if x["building"] is not None} for s in splits}
    for ex in extras.values():
        for s in bsets:
            bsets[s] |= {x["building"] for x in ex[s] if x["building"] is not None}
    for a, b in (("train", "val"), ("train", "test"), ("val", "test")):
        shared = bsets[a] & bsets[b]
        if shared:
            raise SystemExit("splits %s and %s share buildings %s" % (a, b, sorted(shared)[:5]))
    log("data %s: %s scenes; buildings %s" % (args.data, {s: len(v) for s, v in splits.items()}, {s: len(v) for s, v in bsets.items()}))
    description = "%s: %d train / %d val / %d test scenes, splits by building (%d / %d / %d buildings)" % (
        os.path.relpath(args.data, ROOT), len(splits["train"]), len(splits["val"]), len(splits["test"]),
        len(bsets["train"]), len(bsets["val"]), len(bsets["test"]))
    if args.format == "sunrgbd":
        description = "%s: %d train / %d val / %d test scenes, the real SUN RGB-D as the toolbox exports it (--format sunrgbd)%s" % (
            args.data, len(splits["train"]), len(splits["val"]), len(splits["test"]),
            ", whose val split is also the test split" if splits["test"] is splits["val"] else "")

    for d in args.extra:
        ex = extras[os.path.basename(os.path.normpath(d))]
        description += "; with %s: %d train / %d val scenes (its %d test scenes scored apart)" % (
            os.path.relpath(d, ROOT) if os.path.abspath(d).startswith(ROOT) else d, len(ex["train"]), len(ex["val"]), len(ex["test"]))
    dtoml = os.path.join(args.data, "dataset.toml")
    if os.path.exists(dtoml):
        import tomllib
        with open(dtoml, "rb") as f:
            d = tomllib.load(f)
        description += "; simulator export (garvey sim export: seed %s, units %s, %s frames, labels_only %s)" % (
            d.get("seed"), d.get("units"), d.get("frames"), d.get("labels_only"))
    # The split the test metrics come from: a toolbox export without a test list has its val split.
    test_split = "val" if splits["test"] is splits["val"] else "test"
    SoorGru, Bag = build_models(torch)
    wanted = [m for m in args.models.split(",") if m]
    for m in wanted:
        if m not in ALL_MODELS:
            raise SystemExit("unknown model %s (have %s)" % (m, ", ".join(ALL_MODELS)))
    seen = {o[0] for s in splits["train"] for o in s["objects"]}
    unseen = [n for k, n in enumerate(object_names) if k not in seen]
    if unseen:
        log("object classes the training split never shows (their embeddings stay untrained; inference ignores them): %s" % ", ".join(unseen))
    results = {}
    rpath = os.path.join(args.work, "results.json")
    if os.path.exists(rpath) and not args.restart:
        with open(rpath) as f:
            results = json.load(f)
    def scenes_of(split):
        """--data's scenes of a split, with the --extra folders' for train and val."""
        out = list(splits[split])
        if split != "test":
            for ex in extras.values():
                out += ex[split]
        return out

    augmentation = {"partial_views": args.partial, "rebalance": "copies with permuted pair order up to %d per class" % args.min_per_class}
    for name in wanted:
        rng = random.Random(args.seed)
        torch.manual_seed(args.seed)
        if name == "bag":
            tr, va, te = ([(None, s["label"], [o[0] for o in s["objects"]]) for s in scenes_of(k) if s["objects"]] for k in ("train", "val", "test"))
            model = Bag(n_obj, n_cls)
            train_b = lambda epoch: batches_bag(torch, counts_items(tr, n_obj, n_cls, args.min_per_class, args.partial, args.seed, epoch), args.batch, True, rng)  # noqa: E731
            evals = {k: counts_items(v, n_obj, n_cls, 0, 0.0, args.seed, None) for k, v in (("val", va), ("test", te))}
            evals["test_partial"] = counts_items(te, n_obj, n_cls, 0, 0.0, args.seed, None, drop=args.test_drop)
            state = train_model(torch, name, model, train_b, lambda *_: batches_bag(torch, evals["val"], args.batch, False, rng), args, args.work)
            _, _, _, p, y = evaluate(torch, model, lambda *_: batches_bag(torch, evals["test"], args.batch, False, rng), n_cls)
            met = metrics(torch, p, y, scene_names)
            _, _, _, p, y = evaluate(torch, model, lambda *_: batches_bag(torch, evals["test_partial"], args.batch, False, rng), n_cls)
            met["partial"] = metrics(torch, p, y, scene_names)
            onnx_path = os.path.join(args.out, "scene_bag_of_objects.onnx")
            export_onnx(torch, model, onnx_path, (torch.from_numpy(np.stack([evals["test"][0][0], evals["test"][1][0]])),), ["counts"], {"counts": {0: "batch"}, "logits": {0: "batch"}})
            write_sidecar(onnx_path.replace(".onnx", ".toml"), "scene-bag-of-objects", "bag_of_objects",
                          "Bag of objects: per-class object counts -> multinomial logistic regression.",
                          [("counts", "float32", ["batch", n_obj])], [("logits", "float32", ["batch", n_cls])],
                          scene_names, None, {"object_classes": object_names, "unseen_object_classes": unseen},
                          {"description": description, "command": command, "epochs": state["epoch"], "val_top1": round(state["best"], 4),
                           "train_seconds": round(state["seconds"]), **augmentation},
                          flat_metrics(met, args.test_drop, test_split))
            results[name] = met
            log("%s test: %s" % (name, json.dumps(met)))
            continue

        key = "objects_2d" if name == "soor2d" else "objects"
        restriction = "cooccurrence" if name == "cooccurrence" else "full"
        layout = "words" if name == "soor3d_words" else "pairs"
        size = size_thresholds(splits["train"], key)
        cands = distance_quantiles(splits["train"], key, [0.33, 0.5, 0.67] if args.tune_distances else [0.5], seed=args.seed)
        dist = cands[0] if len(cands) == 1 else None
        if dist is None:
            best = None
            for q, cand in zip([0.33, 0.5, 0.67], cands):
                cfg = dict(size_m3=size, max_pairs=enc.MAX_PAIRS, **cand)
                tr = table_split(splits["train"], key, cfg, restriction, n_obj)
                va = eval_items(table_split(splits["val"], key, cfg, restriction, n_obj), enc.MAX_PAIRS)
                w = tr[0][0].shape[2]
                m = SoorGru(enc.vocab_size(n_obj), n_cls, layout, w, hidden=args.hidden)
                sub = argparse.Namespace(**vars(args))
                sub.epochs, sub.patience, sub.restart, sub.max_minutes, sub.words_max_minutes = 2, 99, True, 0, 0
                st = train_model(torch, "%s_tune_q%.2f" % (name, q), m,
                                 lambda epoch: batches_seq(torch, epoch_items(tr, n_cls, args.min_per_class, args.partial, enc.MAX_PAIRS, args.seed, epoch), w, layout, args.batch, True, rng),
                                 lambda *_: batches_seq(torch, va, w, layout, args.batch, False, rng), sub, args.work)
                log("%s: distance quantile %.2f %s -> val top1 %.4f" % (name, q, cand, st["best"]))
                if best is None or st["best"] > best[0]:
                    best = (st["best"], cand)
            dist = best[1]
        cfg = dict(size_m3=size, max_pairs=enc.MAX_PAIRS, **dist)
        t0 = time.time()
        tr = table_split(splits["train"], key, cfg, restriction, n_obj)
        check_tables(splits["train"], key, tr, cfg, restriction, n_obj)
        for ex in extras.values():
            tr += table_split(ex["train"], key, cfg, restriction, n_obj)
        te_tables = table_split(splits["test"], key, cfg, restriction, n_obj)
        va = eval_items(table_split(scenes_of("val"), key, cfg, restriction, n_obj), enc.MAX_PAIRS)
        te = eval_items(te_tables, enc.MAX_PAIRS)
        te_partial = eval_items(te_tables, enc.MAX_PAIRS, drop=args.test_drop)
        width = tr[0][0].shape[2]
        per_class = [sum(1 for e in tr if e[1] == c) for c in range(n_cls)]
        min_after = min(max(c, args.min_per_class) for c in per_class if c > 0)
        log("%s: %d training scenes (fewest per class %d, re-balanced to >= %d), encoded in %.0f s, thresholds %s" % (
            name, len(tr), min(c for c in per_class if c > 0), min_after, time.time() - t0, cfg))
        model = SoorGru(enc.vocab_size(n_obj), n_cls, layout, width, hidden=args.hidden)
        state = train_model(torch, name, model,
                            lambda epoch: batches_seq(torch, epoch_items(tr, n_cls, args.min_per_class, args.partial, enc.MAX_PAIRS, args.seed, epoch), width, layout, args.batch, True, rng),
                            lambda *_: batches_seq(torch, va, width, layout, args.batch, False, rng), args, args.work)
        t0 = time.time()
        _, _, _, p, y = evaluate(torch, model, lambda *_: batches_seq(torch, te, width, layout, args.batch, False, rng), n_cls)
        met = metrics(torch, p, y, scene_names)
        met["torch_eval_s"] = round(time.time() - t0, 2)
        _, _, _, p, y = evaluate(torch, model, lambda *_: batches_seq(torch, te_partial, width, layout, args.batch, False, rng), n_cls)
        met["partial"] = metrics(torch, p, y, scene_names)
        for ename, ex in extras.items():
            ete = eval_items(table_split(ex["test"], key, cfg, restriction, n_obj), enc.MAX_PAIRS)
            if ete:
                _, _, _, p, y = evaluate(torch, model, lambda *_: batches_seq(torch, ete, width, layout, args.batch, False, rng), n_cls)
                met.setdefault("extra", {})[ename] = metrics(torch, p, y, scene_names)
        file = {"soor3d_pairs": "soor_gru_pairs", "soor3d_words": "soor_gru_words", "cooccurrence": "soor_cooccurrence", "soor2d": "soor2d_gru"}[name]
        onnx_path = os.path.join(args.out, file + ".onnx")
        _, t, lens, _ = next(batches_seq(torch, te[:2], width, layout, 2, False, rng))
        if layout == "pairs":
            in_shape = ["batch", "steps", width]
            axes = {"tokens": {0: "batch", 1: "steps"}, "lengths": {0: "batch"}, "logits": {0: "batch"}}
        else:
            in_shape = ["batch", "words"]
            axes = {"tokens": {0: "batch", 1: "words"}, "lengths": {0: "batch"}, "logits": {0: "batch"}}
        export_onnx(torch, model, onnx_path, (t, lens), ["tokens", "lengths"], axes)
        write_sidecar(onnx_path.replace(".onnx", ".toml"), file.replace("_", "-"), "soor_gru",
                      {"soor3d_pairs": "SOOR-3D GRU, one step per pair (pairs layout).",
                       "soor3d_words": "SOOR-3D GRU, one step per word (the thesis's words layout).",
                       "cooccurrence": "Co-occurrence baseline: the SOOR GRU on Object(i) Object(j) words only.",
                       "soor2d": "2D SOOR (Song et al. 2020): the SOOR GRU on image-box relations."}[name],
                      [("tokens", "int64", in_shape), ("lengths", "int64", ["batch"])],
                      [("logits", "float32", ["batch", n_cls])], scene_names,
                      {"size_m3": [float(x) for x in cfg["size_m3"]], "center_m": float(cfg["center_m"]), "min_m": float(cfg["min_m"]), "max_m": float(cfg["max_m"])},
                      {"layout": layout, "restriction": "co_occurrence" if restriction == "cooccurrence" else "full",
                       "space": "soor2d" if name == "soor2d" else "soor3d", "max_pairs": enc.MAX_PAIRS,
                       "vocab_size": enc.vocab_size(n_obj), "embedding": 32, "hidden": args.hidden, "object_classes": object_names,
                       "unseen_object_classes": unseen},
                      {"description": description, "command": command, "epochs": state["epoch"], "val_top1": round(state["best"], 4),
                       "train_seconds": round(state["seconds"]), "train_scenes": len(tr), "min_per_class_after_rebalancing": min_after,
                       **augmentation,
                       "size_thresholds": "class-mean volumes of the training split, quartile boundaries (SOOR.md)",
                       "distance_thresholds": "quantiles of training-pair distances" + (", tuned on validation" if args.tune_distances else " (median)")},
                      flat_metrics(met, args.test_drop, test_split))
        results[name] = met
        log("%s test: %s" % (name, json.dumps(met)))
        with open(rpath, "w") as f:
            json.dump(results, f, indent=2)
    with open(os.path.join(args.work, "results.json"), "w") as f:
        json.dump(results, f, indent=2)
    log("done: %s" % {k: (v["top1"], v["top3"]) for k, v in results.items()})


def flat_metrics(met, drop, split="test"):
    out = {"split": split, "n": met["n"], "top1": met["top1"], "top2": met["top2"], "top3": met["top3"]}
    for g, v in met["groups"].items():
        out["%s_top1" % g] = v["top1"]
        out["%s_top3" % g] = v["top3"]
    if "partial" in met:
        out["partial_views_drop"] = drop
        out["partial_top1"] = met["partial"]["top1"]
        out["partial_top3"] = met["partial"]["top3"]
    for ename, m in met.get("extra", {}).items():
        out["extra_%s_n" % ename] = m["n"]
        out["extra_%s_top1" % ename] = m["top1"]
        out["extra_%s_top3" % ename] = m["top3"]
    out["per_class_top1"] = met["per_class"]
    return out


if __name__ == "__main__":
    main()
