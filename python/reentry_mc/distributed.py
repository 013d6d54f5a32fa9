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

A run with a stop rule (:func:`run_distributed_until`) keeps a few tasks in flight, feeds
the rule the blocks in sample order as they complete (each task returns its values of the
rule's quantity), checks it at every multiple of the sampler's block and, once it holds
(or at ``max_n``), waits for the tasks still running, removes the partitions past the
stop (cutting the one it falls in) and writes the final ``_common_metadata``: the same
rows as a local run with the rule, and as a fixed-n run of that size. Until then the
partitions and ``_common_metadata`` carry the run's settings with ``n`` unknown (None).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from collections.abc import Callable, Generator, Iterable, Sequence
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from . import interrupts
from .dispersions import DispersionSpec, sample_inputs, to_core_columns
from .engine import run_batch
from .errors import OutputError, invalid
from .observers import Progress, StopObserver
from .parachute import parachute_outcome
from .results import (
    METADATA_KEY,
    PARTIAL_PREFIX,
    Output,
    check_outputs,
    metadata_json,
    partition_name,
    results_frame,
    write_common_metadata,
    write_partition,
)
from .vehicle import Vehicle

__all__ = [
    "run_distributed",
    "run_distributed_until",
    "run_spec_distributed",
    "DaskExecutor",
    "DEFAULT_BLOCK",
    "partition_name",
    "dataset_status",
    "run_block",
]

#: Samples per Dask task (a few seconds of one core; overhead per task is milliseconds).
DEFAULT_BLOCK = 2048
#: Metadata that must agree for a resume.
_RESUME_KEYS = (
    "seed",
    "n",
    "vehicle",
    "dispersions",
    "dt_s",
    "trajectory_dt_s",
    "scheme",
    "block_size_tasks",
    "model",
    "wind",
)


def run_block(
    vehicle_json: str,
    spec: dict,
    seed: int,
    start: int,
    stop: int,
    dt_s: float,
    trajectory_dt_s: float,
    out_dir: str,
    meta_json: str,
    until=None,
) -> dict:
    """One Dask task: sample, run and write samples [start, stop). Runs on a worker.

    With ``until`` (a stop rule), the result also holds the block's ``values`` of the
    rule's quantity (rates in magnitude, failed samples +inf) for the driver's check."""
    v = Vehicle.from_json(vehicle_json)
    inputs = sample_inputs(DispersionSpec(spec, base="nominal", vehicle=v), v, seed, start, stop)
    run = json.loads(meta_json)  # the scheme, the model and the wind of the run travel in its metadata
    outcome, _ = run_batch(
        v,
        to_core_columns(inputs),
        dt_s=dt_s,
        trajectory_dt_s=trajectory_dt_s,
        threads=1,
        scheme=run.get("scheme"),
        model=run.get("model", "7state"),
        wind=run.get("wind"),
    )
    frame = results_frame(start, inputs, parachute_outcome(v, inputs, outcome))
    final = write_partition(out_dir, start, frame, meta_json)
    r = {"start": start, "stop": stop, "ok": int((frame["status"] == "ok").sum()), "path": final, "pid": os.getpid()}
    if until is not None:
        from .stats.stopping import parse_until

        r["values"] = parse_until(until).values(frame)
    return r


def run_spec_distributed(
    client,
    run,
    *,
    out,
    meta: dict[str, Any],
    block_size: int = DEFAULT_BLOCK,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
    announce=None,
    check_every: int = 1024,
) -> dict[str, Any]:
    """A :class:`reentry_mc.runspec.RunSpec` (random design, from sample 0) on Dask into
    the dataset folder ``out``: :func:`run_distributed_until` with its stop rule, else
    :func:`run_distributed`. ``meta``: the run's metadata, with its nominal case."""
    common = dict(
        vehicle=run.vehicle,
        spec=run.spec,
        seed=run.seed,
        out=out,
        dt_s=run.dt_s,
        trajectory_dt_s=run.trajectory_dt_s,
        meta=meta,
        block_size=block_size,
        force=force,
        progress=progress,
        inputs=list(run.inputs),
        announce=announce,
    )
    if run.rule is not None:
        return run_distributed_until(client, rule=run.rule, max_n=run.n, check_every=check_every, **common)
    return run_distributed(client, n=run.n, resume=resume, **common)


def dataset_status(out_dir: str, blocks: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """The blocks whose partition file is missing."""
    return [(a, b) for a, b in blocks if not os.path.exists(os.path.join(out_dir, partition_name(a)))]


def _check_resume(out: str, meta: dict[str, Any]) -> None:
    common = os.path.join(out, "_common_metadata")
    try:
        old = json.loads(pq.read_schema(common).metadata[METADATA_KEY])
    except (OSError, KeyError, TypeError, pa.ArrowInvalid):
        raise invalid(
            "resume", True, f"a reentry-mc dataset folder with _common_metadata; {out!r} is not one"
        ) from None
    for k in _RESUME_KEYS:
        if old.get(k) != meta.get(k):
            raise invalid(
                "resume",
                True,
                f"the same settings as the run that wrote {out!r}; it had a different {k} "
                f"({old.get(k)!r} vs {meta.get(k)!r})",
            )


class DaskExecutor:
    """Runs blocks as Dask tasks on ``client`` (each retried ``retries`` times on a lost
    worker) and hands back what each returns: the local executor's counterpart
    (:class:`reentry_mc.executors.LocalExecutor`) for work whose rows a worker writes."""

    def __init__(self, client, *, retries: int = 3):
        self.client = client
        self.retries = retries
        self.submitted = 0  # tasks submitted by the last blocks()

    def blocks(
        self,
        calls: Sequence[tuple[str, Callable[..., Any], tuple]],
        *,
        in_flight: int | None = None,
        ordered: bool = False,
    ) -> Generator[Any, None, None]:
        """The results of the ``(key, function, args)`` calls: as they complete, or with
        ``ordered`` in the calls' order. ``in_flight``: the most tasks submitted and not yet
        handed back (default: all at once). Closing the iterator early (a stop rule met)
        waits for the tasks still running, so that no write lands after it; an exception
        (an interruption included) cancels them."""
        from distributed import as_completed, wait

        calls = list(calls)
        limit = len(calls) if in_flight is None else max(1, int(in_flight))
        running = as_completed()
        pending: dict[str, tuple[int, Any]] = {}
        ready: dict[int, Any] = {}
        self.submitted = 0
        following = 0  # with ordered: the index of the next result to hand back

        def submit_more() -> None:
            while self.submitted < len(calls) and len(pending) < limit:
                key, fn, args = calls[self.submitted]
                f = self.client.submit(fn, *args, key=key, pure=False, retries=self.retries)
                pending[key] = (self.submitted, f)
                running.add(f)
                self.submitted += 1

        try:
            submit_more()
            for fut in running:
                r = fut.result()
                interrupts.raise_if_requested()  # a stop whose exception a finalizer dropped
                i, _ = pending.pop(fut.key)
                if ordered:
                    ready[i] = r
                    while following in ready:
                        yield ready.pop(following)
                        following += 1
                else:
                    yield r
                submit_more()
        except GeneratorExit:
            if pending:  # let the tasks still running finish (their writes must not land after the clean-up)
                wait([f for _, f in pending.values()])
            raise
        except BaseException:
            self.client.cancel([f for _, f in pending.values()])
            raise


def run_distributed(
    client,
    *,
    vehicle,
    spec,
    seed: int,
    n: int,
    out: str,
    dt_s: float,
    trajectory_dt_s: float,
    meta: dict[str, Any],
    block_size: int = DEFAULT_BLOCK,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
    inputs: Iterable[str | None] = (),
    announce=None,
) -> dict[str, Any]:
    """Run samples 0..n-1 as Dask tasks of ``block_size`` samples into the dataset folder ``out``
    (``announce``: called with the dispersions' one-line summary once the checks passed).

    Returns a summary: blocks run, blocks skipped (resume), samples ok, the worker pids.
    """
    if out is None:
        raise invalid("out", None, "a dataset folder path: a distributed run writes one partition per block")
    out = os.fspath(out)
    if os.path.isfile(out):
        raise OutputError(
            f"invalid out: {out!r} is a file; a distributed run writes a dataset folder", path=out, reason="is_file"
        )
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
    calls = [
        (f"reentry-mc-{seed}-{n}-{a}", run_block, (vjson, sd, seed, a, b, dt_s, trajectory_dt_s, out, meta_str))
        for a, b in todo
    ]
    done = []
    with Progress(progress, n, "reentry-mc (dask)", initial=n - sum(b - a for a, b in todo)) as bar:
        for r in DaskExecutor(client).blocks(calls):
            done.append(r)
            bar.update(r["stop"] - r["start"])
    for name in os.listdir(out):  # leftovers of a killed worker's interrupted writes
        if name.startswith(PARTIAL_PREFIX):
            os.remove(os.path.join(out, name))
    missing = dataset_status(out, blocks)
    if missing:
        raise RuntimeError(f"distributed run incomplete: {len(missing)} blocks missing (resume with resume=True)")
    return {
        "blocks_run": len(done),
        "blocks_skipped": len(blocks) - len(todo),
        "ok": sum(r["ok"] for r in done),
        "worker_pids": sorted({r["pid"] for r in done}),
        "out": out,
    }


def _truncate_partition(out_dir: str, start: int, stop: int, meta_json: str) -> None:
    """Keep only samples < ``stop`` of the partition that starts at ``start`` (rewritten atomically)."""
    path = os.path.join(out_dir, partition_name(start))
    frame = pq.read_table(path).to_pandas()
    write_partition(out_dir, start, frame[frame["sample"] < stop].reset_index(drop=True), meta_json)


def run_distributed_until(
    client,
    *,
    vehicle,
    spec,
    seed: int,
    rule,
    max_n: int,
    out: str,
    dt_s: float,
    trajectory_dt_s: float,
    meta: dict[str, Any],
    block_size: int = DEFAULT_BLOCK,
    force: bool = False,
    progress: bool = True,
    inputs: Iterable[str | None] = (),
    announce=None,
    check_every: int = 1024,
    in_flight: int | None = None,
) -> dict[str, Any]:
    """Run samples 0, 1, ... as Dask tasks of ``block_size`` samples into the dataset folder
    ``out`` until the stop ``rule`` (:class:`reentry_mc.stats.stopping.StopRule`) holds at a
    multiple of ``check_every`` samples, or ``max_n`` samples ran.

    ``in_flight``: tasks submitted ahead of the rule's check (default: the cluster's threads
    + 1); at most that many blocks run past the stop, and their partitions are removed.
    Returns a summary: ``stopped_at``, ``reason``, blocks run, worker pids, the ``until`` metadata.
    """
    if out is None:
        raise invalid("out", None, "a dataset folder path: a distributed run writes one partition per block")
    out = os.fspath(out)
    if os.path.isfile(out):
        raise OutputError(
            f"invalid out: {out!r} is a file; a distributed run writes a dataset folder", path=out, reason="is_file"
        )
    check_outputs([Output(out, "out", folder=True)], force=force, inputs=inputs)
    meta = dict(meta, block_size_tasks=int(block_size), n=None)
    meta_str = metadata_json(meta)
    if os.path.isdir(out) and force:
        shutil.rmtree(out)
    if announce is not None:
        announce(spec.summary())
    os.makedirs(out, exist_ok=True)
    write_common_metadata(out, meta_str)
    blocks = [(a, min(max_n, a + block_size)) for a in range(0, max_n, block_size)]
    if in_flight is None:
        in_flight = max(1, sum(client.nthreads().values())) + 1
    vjson = vehicle.to_json()
    sd = spec.to_dict()
    calls = [
        (
            f"reentry-mc-until-{seed}-{a}",
            run_block,
            (vjson, sd, seed, a, b, dt_s, trajectory_dt_s, out, meta_str, rule.text),
        )
        for a, b in blocks
    ]
    pids: set[int] = set()
    executor = DaskExecutor(client)
    with Progress(progress, max_n, "reentry-mc (dask)") as bar:
        observer = StopObserver(rule, max_n, check_every, bar)
        with contextlib.closing(executor.blocks(calls, in_flight=in_flight, ordered=True)) as results:
            for r in results:  # in sample order
                pids.add(r["pid"])
                bar.update(r["stop"] - r["start"])
                if observer.observe(r["start"], r["values"]):
                    break
        stop, reason = observer.stopped_at, observer.reason
        if stop is not None:
            bar.finish(stop)
    assert stop is not None  # the last block always ends at max_n
    for name in os.listdir(out):
        path = os.path.join(out, name)
        if name.startswith(PARTIAL_PREFIX):
            os.remove(path)
        elif name.startswith("part-") and name.endswith(".parquet"):
            a = int(name[len("part-") : -len(".parquet")])
            if a >= stop:
                os.remove(path)
            elif a < stop < min(max_n, a + block_size):
                _truncate_partition(out, a, stop, meta_str)
    final = dict(meta, n=int(stop), until=observer.metadata())
    write_common_metadata(out, metadata_json(final))
    return {
        "stopped_at": stop,
        "reason": reason,
        "blocks_run": executor.submitted,
        "worker_pids": sorted(pids),
        "until": final["until"],
        "out": out,
    }
