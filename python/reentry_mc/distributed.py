"""Dispersions on a Dask cluster (dask.distributed): the same samples, bit for bit.

The sample range is cut into blocks; each block is one Dask task that draws its own
inputs from (seed, sample index) — the same function as a local run — runs the Rust
engine on the worker and writes one parquet partition ``part-<start>.parquet`` under a
temporary name, renamed when complete. The result is a dataset folder that pandas,
pyarrow, Dask and DuckDB read as one table, with the package metadata in every
partition and in ``_common_metadata``.

Faults: a task whose worker dies is re-run by Dask; a partition is written atomically
and is a pure function of (seed, block), so a re-run rewrites the same bytes and the
dataset ends with every sample exactly once. A run interrupted from the driver keeps
its complete partitions; ``resume=True`` (``--resume``) runs only the missing blocks.
"""

from __future__ import annotations

import json
import os
import tempfile
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

__all__ = ["run_distributed", "DEFAULT_BLOCK", "partition_name", "dataset_status"]

#: Samples per Dask task (a few seconds of one core; overhead per task is milliseconds).
DEFAULT_BLOCK = 2048


def partition_name(start: int) -> str:
    """File name of the partition holding the block that starts at sample ``start``."""
    return f"part-{start:012d}.parquet"


def _run_block(vehicle_json: str, spec: dict, seed: int, start: int, stop: int, dt: float, tdt: float, out_dir: str, meta_json: str) -> dict:
    """One Dask task: sample, run and write samples [start, stop). Runs on a worker."""
    from . import _core
    from .dispersions import DispersionSpec, sample_inputs, to_core_columns
    from .montecarlo import METADATA_KEY, _publish, _results_frame
    from .vehicle import Vehicle

    v = Vehicle.from_json(vehicle_json)
    inputs = sample_inputs(DispersionSpec(spec), v, seed, start, stop)
    res, _ = _core.run_batch_py(v._core, to_core_columns(inputs), None, dt, tdt, 1, 1)
    frame = _results_frame(start, inputs, res)
    table = pa.Table.from_pandas(frame, preserve_index=False)
    table = table.replace_schema_metadata({METADATA_KEY: meta_json.encode()})
    final = os.path.join(out_dir, partition_name(start))
    fd, tmp = tempfile.mkstemp(prefix=".partial-", suffix=".parquet", dir=out_dir)
    os.close(fd)
    try:
        pq.write_table(table, tmp, compression="zstd", row_group_size=max(1, stop - start))
        _publish(tmp, final)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return {"start": start, "stop": stop, "ok": int((frame["status"] == "ok").sum()), "path": final, "pid": os.getpid()}


def dataset_status(out_dir: str, blocks: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """The blocks whose partition file is missing."""
    return [(a, b) for a, b in blocks if not os.path.exists(os.path.join(out_dir, partition_name(a)))]


def run_distributed(client, *, vehicle, spec, seed: int, n: int, out: str, dt: float, tdt: float, meta: dict[str, Any],
                    block_size: int = DEFAULT_BLOCK, resume: bool = False, force: bool = False, progress: bool = True) -> dict[str, Any]:
    """Run samples 0..n-1 as Dask tasks of ``block_size`` samples into the dataset folder ``out``.

    Returns a summary: blocks run, blocks skipped (resume), samples ok, the worker pids.
    """
    from .montecarlo import METADATA_KEY

    if out is None:
        raise ValueError("invalid out: a distributed run writes a dataset folder; give out=")
    out = os.fspath(out)
    if os.path.isfile(out):
        raise ValueError(f"invalid out: {out!r} is a file; a distributed run writes a dataset folder")
    meta = dict(meta, block_size_tasks=int(block_size))
    meta_json = json.dumps(meta, sort_keys=True)
    common = os.path.join(out, "_common_metadata")
    if os.path.isdir(out):
        if resume:
            try:
                old = json.loads(pq.read_schema(common).metadata[METADATA_KEY])
            except (OSError, KeyError, TypeError, pa.ArrowInvalid):
                raise ValueError(f"invalid resume: {out!r} is not a reentry-mc dataset (no _common_metadata)") from None
            for k in ("seed", "n", "vehicle", "dispersions", "dt_s", "trajectory_dt_s", "block_size_tasks"):
                if old.get(k) != meta.get(k):
                    raise ValueError(f"invalid resume: {out!r} was written with a different {k} ({old.get(k)!r} vs {meta.get(k)!r})")
        elif os.listdir(out) and not force:
            raise ValueError(f"invalid out: {out!r} exists (use force=True / --force to overwrite, or resume=True / --resume)")
        elif force:
            import shutil

            shutil.rmtree(out)
    os.makedirs(out, exist_ok=True)
    blocks = [(a, min(n, a + block_size)) for a in range(0, n, block_size)]
    if not resume:
        for name in os.listdir(out):
            if name.startswith("part-") or name.startswith(".partial-"):
                os.remove(os.path.join(out, name))
    todo = dataset_status(out, blocks)
    # the schema (with the metadata) for readers, written first so a resume can check it
    if not os.path.exists(common):
        from .montecarlo import _empty_frame

        schema = pa.Table.from_pandas(_empty_frame(), preserve_index=False).schema.with_metadata({METADATA_KEY: meta_json.encode()})
        pq.write_metadata(schema, common)
    vjson = vehicle.to_json()
    sd = spec.to_dict()
    futures = [client.submit(_run_block, vjson, sd, seed, a, b, dt, tdt, out, meta_json, key=f"reentry-mc-{seed}-{n}-{a}", pure=False, retries=3)
               for a, b in todo]
    bar = None
    done = []
    try:
        from distributed import as_completed

        if progress:
            from tqdm import tqdm

            bar = tqdm(total=n, initial=n - sum(b - a for a, b in todo), unit="sample", desc="reentry-mc (dask)", dynamic_ncols=True)
        for fut in as_completed(futures):
            r = fut.result()
            done.append(r)
            if bar is not None:
                bar.update(r["stop"] - r["start"])
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        if bar is not None:
            bar.close()
    # leftovers of a killed worker's interrupted writes
    for name in os.listdir(out):
        if name.startswith(".partial-"):
            os.remove(os.path.join(out, name))
    missing = dataset_status(out, blocks)
    if missing:
        raise RuntimeError(f"distributed run incomplete: {len(missing)} blocks missing (resume with resume=True)")
    return {"blocks_run": len(done), "blocks_skipped": len(blocks) - len(todo), "ok": sum(r["ok"] for r in done),
            "worker_pids": sorted({r["pid"] for r in done}), "out": out}
