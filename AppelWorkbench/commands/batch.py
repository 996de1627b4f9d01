"""Render many sheets from a jobs TOML (models x views x lights x methods), shardable, incremental."""

import os


def add_arguments(p):
    p.add_argument("jobs", metavar="JOBS.toml", help="jobs file (see README, 'Batch jobs')")
    p.add_argument("-o", "--output", metavar="OUTDIR", default="out/batch", help="folder for one subfolder per sheet")
    p.add_argument("--shard", metavar="I/N", help="render only every N-th sheet, starting at the I-th (1-based)")
    p.add_argument("--jobs", dest="procs", type=int, default=min(2, os.cpu_count() or 1), metavar="K",
                   help="local processes at once (default 2)")


def main(args):
    from ..batch import run_batch

    results = run_batch(args.jobs, args.output, args.shard, args.procs)
    return 1 if any(r[1] == "failed" for r in results) else 0
