"""Where the rows of a run are computed: the local executor (the core's threads, chunk by chunk).

A run (:class:`reentry_mc.runspec.RunSpec`) says what to compute; an executor computes the
rows of a range of its samples and hands them back as :class:`Chunk` values in sample
order; what is done with them (writing, a stop rule, progress) is the caller's
(:mod:`reentry_mc.writers`, :mod:`reentry_mc.observers`). The rows do not depend on the
executor, its thread count or its chunk size: sample i depends only on the run and i.

:class:`LocalExecutor` runs :class:`Task` values (a run and a sample range) in this
process: the core runs chunk k in one worker thread (rayon inside, the GIL released) while
the calling thread samples chunk k + 1 and the consumer handles chunk k - 1. One chunk is
in flight; a consumer that stops iterating (a stop rule met, an interruption) cancels the
chunk not yet started and waits for the running one. The tasks of many runs (a study's
points) go through one pipeline; a :class:`TaskGroup` (the same sample range of several
runs whose vehicles fly the same trajectories: a study's points over attitude-only keys)
is one call into the core that integrates each sample's trajectory once for all of them
(:func:`reentry_mc.engine.run_core_batches`; the rows are those of its tasks run one by
one, bit for bit). The Dask executor is
:class:`reentry_mc.distributed.DaskExecutor` (blocks written on the workers).

Also here: :func:`chunk_bounds`, :func:`history_mask`, :func:`run_tasks` and :func:`sharing_key`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Generator, Iterable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from . import interrupts
from .dispersions import BLOCK_SIZE, to_core_columns
from .engine import outcome_columns, run_core_batch, run_core_batches, trajectory_fingerprint
from .errors import invalid
from .parachute import parachute_outcome
from .results import results_frame
from .runspec import MAX_N, RunSpec, spaced

__all__ = [
    "LocalExecutor",
    "Task",
    "TaskGroup",
    "Chunk",
    "chunk_bounds",
    "history_mask",
    "run_tasks",
    "sharing_key",
    "DEFAULT_CHUNK",
    "DEFAULT_HISTORY_EVERY",
]

#: Default samples per call into the core: one sampler block (:data:`reentry_mc.dispersions.BLOCK_SIZE`),
#: about a quarter of a second on two cores.
DEFAULT_CHUNK = BLOCK_SIZE
#: Default history decimation: every 5th step of the base grid (0.4 s at the paper vehicle's
#: step; 0.8 s where it takes long steps: the near-vacuum entry and the slow descent).
DEFAULT_HISTORY_EVERY = 5


@dataclasses.dataclass(frozen=True)
class Task:
    """Samples ``start <= i < stop`` of ``run``; ``history``: the mask of the samples whose
    time histories to keep (None: none)."""

    run: RunSpec
    start: int
    stop: int
    history: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class TaskGroup:
    """Tasks of several runs over the same sample range, run in one call into the core
    with their trajectories shared (:func:`reentry_mc.engine.run_core_batches`): the runs
    are of the 7-state model, in calm air, with one scheme, and their vehicles fly the same
    trajectories: their :func:`sharing_key` values are equal."""

    tasks: tuple[Task, ...]


def sharing_key(run: RunSpec) -> tuple | None:
    """What runs that may share their samples' trajectories have in common (None: a run
    that shares with none): the scheme, the trajectory step and the vehicle's
    :func:`reentry_mc.engine.trajectory_fingerprint`, for runs of the 7-state model in calm
    air. Runs with equal keys may form a :class:`TaskGroup`."""
    if run.model != "7state" or not run.wind.is_calm:
        return None
    return (run.scheme, run.trajectory_dt_s, trajectory_fingerprint(run.vehicle))


@dataclasses.dataclass(frozen=True)
class Chunk:
    """The rows of a task: its ``inputs`` (parameter units), its results ``frame``
    (:func:`reentry_mc.results.results_frame`, with the parachute's columns for a vehicle
    with a ``[parachute]``) and the raw ``histories`` the task asked for."""

    run: RunSpec
    start: int
    stop: int
    inputs: Mapping[str, np.ndarray]
    frame: pd.DataFrame
    histories: Sequence[Any]


def chunk_bounds(start: int, stop: int, chunk_size: int, boundary: int | None = None):
    """The ``(c0, c1)`` chunks of samples [start, stop): ``chunk_size`` at most, and (with
    ``boundary``) never across a multiple of ``boundary``."""
    c0 = start
    while c0 < stop:
        c1 = min(stop, c0 + chunk_size)
        if boundary:
            c1 = min(c1, (c0 // boundary + 1) * boundary)
        yield c0, c1
        c0 = c1


def history_mask(histories, start: int, stop: int, n: int) -> np.ndarray | None:
    """The mask over samples [start, stop) of ``histories`` (None or False: none; True or
    ``"all"``: every sample; an int k: the first k samples; a list: those samples of 0..n-1),
    checked."""
    if histories is None or histories is False:
        return None
    idx = np.arange(start, stop)
    if histories is True or histories == "all":
        return np.ones(stop - start, dtype=bool)
    if isinstance(histories, (int, np.integer)) and not isinstance(histories, bool):
        if histories < 0 or histories > MAX_N:
            raise invalid(
                "histories",
                histories,
                f"None, 'all', 0 <= k <= {spaced(MAX_N)} for the first k samples, or a list of sample indices",
            )
        return idx < int(histories)
    try:
        sel = np.asarray(sorted(set(int(i) for i in histories)))
    except (TypeError, ValueError):
        raise invalid("histories", repr(histories), "None, 'all', an int k, or a list of sample indices") from None
    if sel.size and (sel.min() < 0 or sel.max() >= n):
        raise invalid("histories", f"index {int(sel.max() if sel.max() >= n else sel.min())}", f"0 <= i < n = {n}")
    return np.isin(idx, sel)


def run_tasks(
    run: RunSpec, chunk_size: int = DEFAULT_CHUNK, *, boundary: int | None = None, histories=None
) -> Iterator[Task]:
    """The tasks of all of ``run``'s samples: chunks of ``chunk_size`` (never across a
    multiple of ``boundary``), each with its mask of ``histories``."""
    for c0, c1 in chunk_bounds(run.start, run.stop, chunk_size, boundary):
        yield Task(run, c0, c1, history_mask(histories, c0, c1, run.stop))


class _CoreWorker:
    """One worker thread for the core's batch calls, as a context manager: on leaving it,
    a chunk not yet started is cancelled and the running one is waited for (the core cannot
    be interrupted mid-chunk; a chunk takes a fraction of a second). Once a call has failed
    (or was interrupted), the chunks queued behind it do not start."""

    def __enter__(self):
        from concurrent.futures import ThreadPoolExecutor

        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="reentry-mc-core")
        self._failed = False
        return self

    def submit(self, fn, *args, **kwargs):
        def call():
            if self._failed:
                from concurrent.futures import CancelledError

                raise CancelledError("an earlier chunk failed")
            try:
                return fn(*args, **kwargs)
            except BaseException:
                self._failed = True
                raise

        return self._pool.submit(call)

    def __exit__(self, *exc) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class LocalExecutor:
    """Runs tasks in this process through the core (``threads``: its worker threads,
    default all cores; ``history_every``: the decimation of the histories kept)."""

    def __init__(self, *, threads: int | None = None, history_every: int = DEFAULT_HISTORY_EVERY):
        self.threads = threads
        self.history_every = history_every
        #: Over the :class:`TaskGroup` values run: their samples, and the trajectories the
        #: core computed for them (fewer when shared; for benchmarks and checks).
        self.group_samples = 0
        self.group_trajectories = 0

    def chunks(
        self, tasks: Iterable[Task | TaskGroup], *, meanwhile: Callable[[], None] | None = None
    ) -> Generator[Chunk, None, None]:
        """The chunks of ``tasks``, in their order (a group's, one per task of it, in its
        order). ``meanwhile`` is called once while the
        core runs the first task (the caller's own set-up overlaps it). Close the iterator
        (or let it finish) to release the worker: use ``contextlib.closing``."""
        with _CoreWorker() as pool:

            def submit(task: Task | TaskGroup) -> tuple[Task | TaskGroup, Any, Any]:
                if isinstance(task, TaskGroup):
                    group_inputs = [t.run.sample(t.start, t.stop) for t in task.tasks]
                    return task, group_inputs, pool.submit(self._run_group, task, group_inputs)
                inputs = task.run.sample(task.start, task.stop)
                r = task.run
                fut = pool.submit(
                    run_core_batch,
                    r.vehicle,
                    to_core_columns(inputs),
                    history=task.history,
                    dt_s=r.dt_s,
                    trajectory_dt_s=r.trajectory_dt_s,
                    history_every=self.history_every,
                    threads=self.threads,
                    scheme=r.scheme,
                    model=r.model,
                    wind=r.wind,
                )
                return task, inputs, fut

            it = iter(tasks)
            first = next(it, None)
            pending = submit(first) if first is not None else None
            if meanwhile is not None:
                meanwhile()
            while pending is not None:
                task, inputs, fut = pending
                following = next(it, None)
                pending = submit(following) if following is not None else None
                result = fut.result()
                interrupts.raise_if_requested()  # a stop whose exception a finalizer dropped
                if isinstance(task, TaskGroup):
                    for t, inp, (core_out, hist) in zip(task.tasks, inputs, result, strict=True):
                        yield self._chunk(t, inp, core_out, hist)
                else:
                    yield self._chunk(task, inputs, *result)

    @staticmethod
    def _chunk(task: Task, inputs, core_out, hist) -> Chunk:
        v = task.run.vehicle
        frame = results_frame(task.start, inputs, parachute_outcome(v, inputs, outcome_columns(core_out)))
        return Chunk(task.run, task.start, task.stop, inputs, frame, hist)

    def _run_group(self, group: TaskGroup, inputs):
        items = [
            (t.run.vehicle, to_core_columns(inp), t.history, t.run.dt_s, t.run.trajectory_dt_s)
            for t, inp in zip(group.tasks, inputs, strict=True)
        ]
        outs, trajectories = run_core_batches(
            items, history_every=self.history_every, threads=self.threads, scheme=group.tasks[0].run.scheme
        )
        self.group_samples += sum(t.stop - t.start for t in group.tasks)
        self.group_trajectories += trajectories
        return outs
