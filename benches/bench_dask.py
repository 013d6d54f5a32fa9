"""Samples per second with a Dask LocalCluster of 2 workers against the local rayon run,
measured in the same process on the same machine: `python benches/bench_dask.py [n]`.

The point is the per-block overhead: both use every core; the Dask run adds task
scheduling, worker-side sampling and one parquet partition per block.
"""

import os
import sys
import tempfile
import time

import reentry_mc as rm


def main(n: int = 20000, block: int = 2048) -> None:
    from distributed import Client, LocalCluster

    rm.run_dispersions(n=64, seed=0, progress=False)  # warm up
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        rm.run_dispersions(n=n, seed=0, out=os.path.join(d, "local.parquet"), progress=False, return_frame=False)
        local = time.perf_counter() - t
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
        client = Client(cluster)
        client.run(lambda: __import__("reentry_mc").run_dispersions(n=8, seed=0, progress=False))  # warm the workers
        t = time.perf_counter()
        rm.run_dispersions(
            n=n,
            seed=0,
            out=os.path.join(d, "dask.ds"),
            client=client,
            block_size=block,
            progress=False,
            return_frame=False,
        )
        dask_t = time.perf_counter() - t
        client.close()
        cluster.close()
    blocks = -(-n // block)
    print(f"n = {n}, block = {block} samples ({blocks} tasks)")
    print(f"local rayon run      : {local:7.2f} s  {n / local:8.0f} samples/s")
    print(f"Dask LocalCluster x2 : {dask_t:7.2f} s  {n / dask_t:8.0f} samples/s")
    print(
        f"ratio dask/local time: {dask_t / local:.3f}; overhead per block ~ {(dask_t - local) / blocks * 1000:.0f} ms"
    )


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:]))
