#!/usr/bin/env python3
"""Runs a `garvey batch` on a Ray cluster: one Ray task per shard, then the merge.

Each task runs `garvey --json batch ARGS --shard I/N --jobs J` on whichever node Ray
gives it, and returns the shard's JSON; the driver writes the shards' files (into --out,
else a temporary folder) and runs `garvey batch --merge` on them, which prints the
figures one run of the whole suite prints (and writes --report DIR). The exit status is
the merge's: 0, 1 when an episode crashed, 2 on bad input.

    # on this machine: a local Ray instance with 2 CPUs
    python tools/ray_batch.py --num-cpus 2 --shards 2 -- \\
        --suite scenarios/suites/apartments_keys.toml --perception oracle --compare exhaustive

    # on a cluster (`ray start --head` on one node, `ray start --address HEAD:6379` on
    # the others): every node needs this checkout, built, at the same path
    RAY_ADDRESS=HEAD:6379 python tools/ray_batch.py --shards 40 -- --suite ...

The Python with Ray is made by tools/ray-env.sh (target/rayenv).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def parse_args(argv):
    p = argparse.ArgumentParser(
        description="Run `garvey batch` on a Ray cluster, one task per shard, and merge.",
        epilog="Everything after `--` goes to `garvey batch` (e.g. --suite FILE "
        "--perception oracle --compare exhaustive); --shard, --jobs and --json are "
        "the runner's.",
    )
    p.add_argument(
        "--garvey",
        default=str(ROOT / "target" / "release" / "garvey"),
        help="the garvey binary, at this path on every node (default: target/release/garvey)",
    )
    p.add_argument(
        "--workdir",
        default=str(ROOT),
        help="the garvey checkout the tasks run in, the same path on every node (default: this one)",
    )
    p.add_argument(
        "--shards",
        type=int,
        default=None,
        help="how many shards (tasks); default: the cluster's CPUs / --jobs-per-shard",
    )
    p.add_argument(
        "--jobs-per-shard",
        type=int,
        default=1,
        help="parallel episodes in each task, and the CPUs each task asks Ray for (default 1)",
    )
    p.add_argument(
        "--address",
        default=os.environ.get("RAY_ADDRESS"),
        help="the Ray cluster to use (default: $RAY_ADDRESS; without it a local Ray instance is started)",
    )
    p.add_argument(
        "--num-cpus",
        type=int,
        default=None,
        help="CPUs of the local Ray instance (only without --address)",
    )
    p.add_argument("--out", help="keep the shards' JSON files in this folder")
    p.add_argument("--report", help="passed to the merge: write DIR/summary.json and DIR/found_share.png")
    p.add_argument("--json", action="store_true", help="the merge prints JSON")
    p.add_argument("batch_args", nargs=argparse.REMAINDER, help="-- then the `garvey batch` arguments")
    args = p.parse_args(argv)
    if args.batch_args and args.batch_args[0] == "--":
        args.batch_args = args.batch_args[1:]
    for own in ("--shard", "--jobs", "--json", "--merge"):
        if any(a == own or a.startswith(own + "=") for a in args.batch_args):
            p.error(f"{own} is the runner's; leave it out of the `garvey batch` arguments")
    if args.shards is not None and args.shards < 1:
        p.error("--shards must be at least 1")
    if args.jobs_per_shard < 1:
        p.error("--jobs-per-shard must be at least 1")
    # The tasks run in --workdir: a suite named relative to here is named absolutely.
    for k, a in enumerate(args.batch_args[:-1]):
        if a == "--suite" and os.path.exists(args.batch_args[k + 1]):
            args.batch_args[k + 1] = os.path.abspath(args.batch_args[k + 1])
    if args.report:
        args.report = os.path.abspath(args.report)
    return args


def shard_command(garvey, batch_args, index, count, jobs):
    """The command line of shard `index` of `count`."""
    return [garvey, "--json", "batch", *batch_args, "--shard", f"{index}/{count}", "--jobs", str(jobs)]


def run_shard(command, workdir):
    """Runs one shard; its JSON text. Exit 1 (an episode crashed) still carries the JSON."""
    t0 = time.time()
    done = subprocess.run(command, cwd=workdir, capture_output=True, text=True)
    if done.returncode not in (0, 1) or '"run"' not in done.stdout:
        raise RuntimeError(
            f"{' '.join(command)} exited {done.returncode} on {os.uname().nodename}:\n"
            f"{done.stderr[-4000:]}"
        )
    return {"json": done.stdout, "wall_s": time.time() - t0, "node": os.uname().nodename}


def main(argv):
    args = parse_args(argv)
    import ray  # after argparse, so --help works without Ray

    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if args.address:
        ray.init(address=args.address, log_to_driver=False)
    else:
        ray.init(
            num_cpus=args.num_cpus,
            include_dashboard=False,
            log_to_driver=False,
            object_store_memory=200 * 1024 * 1024,
        )
    shards = args.shards or max(1, int(ray.cluster_resources().get("CPU", 1)) // args.jobs_per_shard)
    task = ray.remote(num_cpus=args.jobs_per_shard, max_retries=0)(run_shard)
    t0 = time.time()
    pending = {
        task.remote(shard_command(args.garvey, args.batch_args, i, shards, args.jobs_per_shard), args.workdir): i
        for i in range(1, shards + 1)
    }
    out = Path(args.out).resolve() if args.out else Path(tempfile.mkdtemp(prefix="garvey-ray-"))
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        index = pending.pop(ready[0])
        result = ray.get(ready[0])
        path = out / f"shard-{index}-of-{shards}.json"
        path.write_text(result["json"])
        files[index] = path
        print(
            f"shard {index}/{shards} done on {result['node']} in {result['wall_s']:.1f} s",
            file=sys.stderr,
        )
    ray.shutdown()
    print(f"{shards} shards in {time.time() - t0:.1f} s; merging {out}", file=sys.stderr)
    merge = [args.garvey, *(["--json"] if args.json else []), "batch", "--merge"]
    merge += [str(files[i]) for i in sorted(files)]
    if args.report:
        merge += ["--report", args.report]
    return subprocess.run(merge, cwd=args.workdir).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
