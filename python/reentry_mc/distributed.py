"""Dispersions on a Dask cluster (dask.distributed): the same samples, bit for bit. A driver.

The sample range is cut into blocks; each block is one Dask task that draws its own
inputs from (seed, sample index) — the same function as a local run — runs the engine on
the worker and writes one parquet partition ``part-<start>.parquet`` under a temporary
name, renamed when complete (:func:`reentry_mc.results.write_partition`). The result is a
dataset folder that pandas, pyarrow, Dask and DuckDB read as one table, with the package
metadata in every partition and in ``_common_metadata``.

Faults: a task whose worker dies is re-run by Dask; a partition is written atomically
and is a pure function of (seed, block), so a re-run rewrites the same bytes and the
dataset ends with every sample exactly once. A run interrupted from the driver keeps
its complete partitions; ``resume=True`` (``--resume``) runs only the missing blocks.
"""

from __future__ import annotations

import json
import os
import shutil
from typing import Any, Iterable

import pyarrow as pa
import pyarrow.parquet as pq

from .dispersions import DispersionSpec, sample_inputs, to_core_columns
from .engine import run_batch
from .errors import OutputError, invalid
from .results import (METADATA_KEY, PARTIAL_PREFIX, Output, check_outputs, metadata_json, partition_name, results_frame,
                      write_common_metadata, write_partition)
from .vehicle import Vehicle

__all__ = ["run_distributed", "DEFAULT_BLOCK", "partition_name", "dataset_status", "run_block"]

#: Samples per Dask task (a few seconds of one core; overhead per task is milliseconds).
DEFAULT_BLOCK = 2048
#: Metadata that must agree for a resume.
_RESUME_KEYS = ("seed", "n", "vehicle", "dispersions", "dt_s", "trajectory_dt_s", "scheme", "block_size_tasks")


def run_block(vehicle_json: str, spec: dict, seed: int, start: int, stop: int, dt_s: float, trajectory_dt_s: float, out_dir: str,
              meta_json: str, scheme: str | None = None) -> dict:
    """One Dask task: sample, run and write samples [start, stop). Runs on a worker."""
    v = Vehicle.from_json(vehicle_json)
    inputs = sample_inputs(DispersionSpec(spec, base="nominal", vehicle=v), v, seed, start, stop)
    outcome, _ = run_batch(v, to_core_columns(inputs), dt_s=dt_s, trajectory_dt_s=trajectory_dt_s, threads=1, scheme=scheme)
    frame = results_frame(start, inputs, outcome)
    final = write_partition(out_dir, start, frame, meta_json)
    return {"start": start, "stop": stop, "ok": int((frame["status"] == "ok").sum()), "path": final, "pid": os.getpid()}


def dataset_status(out_dir: str, blocks: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """The blocks whose partition file is missing."""
    return [(a, b) for a, b in blocks if not os.path.exists(os.path.join(out_dir, partition_name(a)))]


def _check_resume(out: str, meta: dict[str, Any]) -> None:
    common = os.path.join(out, "_common_metadata")
    try:
        old = json.loads(pq.read_schema(common).metadata[METADATA_KEY])
    except (OSError, KeyError, TypeError, pa.ArrowInvalid):
        raise invalid("resume", True, f"a reentry-mc dataset folder with _common_metadata; {out!r} is not one") from None
    for k in _RESUME_KEYS:
        if old.get(k) != meta.get(k):
            raise invalid("resume", True, f"the same settings as the run that wrote {out!r}; it had a different {k} "
                          f"({old.get(k)!r} vs {meta.get(k)!r})")


def run_distributed(client, *, vehicle, spec, seed: int, n: int, out: str, dt_s: float, trajectory_dt_s: float, meta: dict[str, Any],
                    scheme: str | None = None,
                    block_size: int = DEFAULT_BLOCK, resume: bool = False, force: bool = False, progress: bool = True,
                    inputs: Iterable[str | None] = (), announce=None) -> dict[str, Any]:
    """Run samples 0..n-1 as Dask tasks of ``block_size`` samples into the dataset folder ``out``
    (``announce``: called with the dispersions' one-line summary once the checks passed).

    Returns a summary: blocks run, blocks skipped (resume), samples ok, the worker pids.
    """
    if out is None:
        raise invalid("out", None, "a dataset folder path: a distributed run writes one partition per block")
    out = os.fspath(out)
    if os.path.isfile(out):
        raise OutputError(f"invalid out: {out!r} is a file; a distributed run writes a dataset folder", path=out, reason="is_file")
    check_outputs([Output(out, "out", folder=True)], force=force or resume, inputs=inputs)
    meta = dict(meta, block_size_tasks=int(block_size))
    meta_str = metadata_json(meta)
    if os.path.isdir(out):
        if resume:
            _check_resume(out, meta)
        elif force:
            shutil.rmtree(out)
    elif resume:
        raise invalid("resume", True, f"an existing dataset folder to resume; {out!r} does not exist")
    if announce is not None:
        announce(spec.summary())
    os.makedirs(out, exist_ok=True)
    blocks = [(a, min(n, a + block_size)) for a in range(0, n, block_size)]
    for name in os.listdir(out):
        if name.startswith(PARTIAL_PREFIX) or (not resume and name.startswith("part-")):
            os.remove(os.path.join(out, name))
    todo = dataset_status(out, blocks)
    if not os.path.exists(os.path.join(out, "_common_metadata")):
        write_common_metadata(out, meta_str)  # first, so that a resume can check the settings
    vjson = vehicle.to_json()
    sd = spec.to_dict()
    futures = [client.submit(run_block, vjson, sd, seed, a, b, dt_s, trajectory_dt_s, out, meta_str, scheme, key=f"reentry-mc-{seed}-{n}-{a}",
                             pure=False, retries=3) for a, b in todo]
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
    for name in os.listdir(out):  # leftovers of a killed worker's interrupted writes
        if name.startswith(PARTIAL_PREFIX):
            os.remove(os.path.join(out, name))
    missing = dataset_status(out, blocks)
    if missing:
        raise RuntimeError(f"distributed run incomplete: {len(missing)} blocks missing (resume with resume=True)")
    return {"blocks_run": len(done), "blocks_skipped": len(blocks) - len(todo), "ok": sum(r["ok"] for r in done),
            "worker_pids": sorted({r["pid"] for r in done}), "out": out}
