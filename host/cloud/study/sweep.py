"""The sweep on Dask: one task per map (queries, optima), then one per (map, kind, size, seed) case."""
from __future__ import annotations

import itertools
import sys
import time
from dataclasses import dataclass, field

from host.cloud.study.cases import prepare_map
from host.cloud.study.tasks import run_case


@dataclass(frozen=True)
class SweepSpec:
    kinds: tuple[str, ...] = ("prm", "prm_star", "lazy_prm")
    sizes: tuple[int, ...] = (100, 250, 500, 1000, 2000)
    maps: tuple[str, ...] = ("two_obstacles", "room", "corridor", "random:1", "random:2", "random:3", "random:4")
    seeds: tuple[int, ...] = (0, 1, 2)
    queries_per_map: int = 8
    planning: dict = field(default_factory=lambda: {"robot_radius_m": 0.234, "margin_m": 0.05})

    @classmethod
    def quick(cls) -> "SweepSpec":
        return cls(kinds=("prm", "prm_star"), sizes=(100, 400), maps=("two_obstacles", "random:1"), seeds=(0,),
                   queries_per_map=3)

    @property
    def case_count(self) -> int:
        return len(self.kinds) * len(self.sizes) * len(self.maps) * len(self.seeds)


def run_sweep(client, spec: SweepSpec, progress: bool = True) -> list[dict]:
    """Submits every task to the Dask client and gathers the rows (in completion order)."""
    from distributed import as_completed

    clearance = spec.planning["robot_radius_m"] + spec.planning["margin_m"]
    maps = {name: client.submit(prepare_map, name, spec.queries_per_map, clearance, pure=False) for name in spec.maps}
    futures = [client.submit(run_case, maps[m], kind, size, seed, spec.planning, pure=False)
               for m, kind, size, seed in itertools.product(spec.maps, spec.kinds, spec.sizes, spec.seeds)]
    rows, t0 = [], time.monotonic()
    for done, future in enumerate(as_completed(futures), 1):
        rows.append(future.result())
        if progress and sys.stderr.isatty():
            sys.stderr.write(f"\rkiwi study: {done}/{len(futures)} cases, {time.monotonic() - t0:.0f} s   ")
    if progress and sys.stderr.isatty():
        sys.stderr.write("\n")
    return rows


def local_client(workers: int):
    """A Dask LocalCluster of single-threaded worker processes (numpy work holds the GIL in places)."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=40)
    return Client(cluster), cluster
