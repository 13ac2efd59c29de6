"""`kiwi study roadmap`: the roadmap sweep on Dask, printed as a table and written as CSV and plots."""
from __future__ import annotations

import os
import sys
import time

from host.commands import CliError
from host.commands.common import output_folder


def add_parser(subparsers):
    parser = subparsers.add_parser("study", help="studies that run on a Dask cluster",
                                   description="Sweeps that run on Dask (docs/cloud.md).")
    sub = parser.add_subparsers(dest="study_command", required=True, metavar="STUDY")
    roadmap = sub.add_parser(
        "roadmap", help="roadmap kind and size against precompute time, bytes, query time, quality, repairs",
        description="Sweep PRM, PRM* and lazy PRM over sizes, maps (scenarios and seeded random 10 m x 10 m "
                    "maps with 20 obstacles) and seeds; print a table, write results.csv and roadmap_study.png.")
    roadmap.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                         help="a running Dask scheduler (default: a LocalCluster on this machine)")
    roadmap.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: CPU count)")
    roadmap.add_argument("--out", default="study_out", metavar="DIR", help="output directory (default study_out)")
    roadmap.add_argument("--quick", action="store_true", help="a tiny sweep (a few seconds), for tests")
    roadmap.set_defaults(func=run)
    return parser


def run(args) -> int:
    from host.cloud.study.report import plot, table, write_csv
    from host.cloud.study.sweep import SweepSpec, local_client, run_sweep

    if args.scheduler is not None and not args.scheduler.startswith(("tcp://", "tls://", "inproc://")):
        raise CliError(f"--scheduler {args.scheduler}: expected tcp://HOST:PORT")
    workers = args.workers if args.workers is not None else os.cpu_count() or 1
    if not 1 <= workers <= 256:
        raise CliError(f"--workers = {workers} must be within 1-256")
    out = output_folder("--out", args.out)
    spec = SweepSpec.quick() if args.quick else SweepSpec()
    t0 = time.monotonic()
    cluster = None
    try:
        if args.scheduler:
            from distributed import Client

            try:
                client = Client(args.scheduler, timeout=10)
            except OSError as exc:
                raise CliError(f"--scheduler {args.scheduler}: cannot connect: {exc}") from None
        else:
            client, cluster = local_client(workers)
        where = args.scheduler or f"LocalCluster of {workers} worker processes"
        sys.stderr.write(f"kiwi study: {spec.case_count} cases on {where}\n")
        try:
            rows = run_sweep(client, spec)
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()
    print(table(rows))
    write_csv(rows, out / "results.csv")
    plot(rows, out / "roadmap_study.png")
    print(f"\n{len(rows)} cases in {time.monotonic() - t0:.1f} s; wrote {out / 'results.csv'} and "
          f"{out / 'roadmap_study.png'}")
    return 0
