"""Monte Carlo dispersions: a driver. Sample, run in parallel in the core, stream to parquet.

The data flow is one way: the specification (:mod:`~reentry_mc.dispersions`) gives each
chunk's inputs, :mod:`~reentry_mc.engine` runs them, :mod:`~reentry_mc.results` writes
them. :func:`run_dispersions` is a thin entry over four pieces: the run as a validated,
immutable value (:func:`reentry_mc.runspec.resolve_run` -> :class:`~reentry_mc.runspec.RunSpec`),
an executor that yields its rows chunk by chunk (:class:`~reentry_mc.executors.LocalExecutor`,
or blocks on Dask: :mod:`reentry_mc.distributed`), the observers of the chunks (the stop
rule and the progress bar: :mod:`reentry_mc.observers`) and the writers
(:class:`~reentry_mc.writers.RunFiles`). Memory stays flat in n: samples are drawn, run and written chunk by chunk; with
``return_frame=False`` nothing of the results is kept in memory. The output file is
written under a temporary name and renamed when complete, so an interrupted run leaves
no partial file behind.

A run with a stop rule (``until``, :mod:`reentry_mc.stats.stopping`) runs block by block
(blocks of the sampler's :data:`~reentry_mc.dispersions.BLOCK_SIZE`) and stops at the
first block boundary where the rule holds, or at ``max_n``; its rows are those of a
fixed-n run of the size it stopped at (sample i depends only on (seed, i)), and its
metadata records the rule, where and why it stopped. For a vehicle with a
``[parachute]``, each chunk's outcome gets the parachute's columns
(:func:`reentry_mc.parachute.parachute_outcome`) before it is written.
"""

from __future__ import annotations

import contextlib
import os

import pandas as pd

from .engine import DEFAULT_MODEL
from .errors import invalid
from .executors import DEFAULT_CHUNK, DEFAULT_HISTORY_EVERY, LocalExecutor, chunk_bounds, history_mask, run_tasks
from .observers import Progress, StopObserver
from .results import (
    attach_metadata,
    empty_frame,
    read_histories,
    read_metadata,
    read_results,
)
from .runspec import (
    DEFAULT_MAX_N,
    DEFAULT_N,
    DESIGNS,
    MAX_N,
    RATE_PROBE_N,  # noqa: F401 (re-exported: the run's checks live in runspec)
    UNTIL_CHECK_EVERY,
    check_count,  # noqa: F401 (re-exported: the run's checks live in runspec)
    check_int,
    measured_rate,  # noqa: F401 (re-exported: the run's checks live in runspec)
    resolve_dispersions,
    resolve_run,
    until_rule,
)
from .vehicle import Vehicle
from .writers import RunFiles

__all__ = [
    "run_dispersions",
    "resolve_dispersions",
    "read_results",
    "read_metadata",
    "read_histories",
    "DEFAULT_N",
    "DEFAULT_CHUNK",
    "DEFAULT_HISTORY_EVERY",
    "DESIGNS",
    "DEFAULT_MAX_N",
    "UNTIL_CHECK_EVERY",
    "MAX_N",
    "chunk_bounds",
    "until_rule",
]


def run_dispersions(
    n: int | None = None,
    seed: int = 0,
    vehicle: Vehicle | None = None,
    dispersions=None,
    out=None,
    histories=None,
    threads: int | None = None,
    progress: bool = True,
    *,
    dt_s: float | None = None,
    trajectory_dt_s: float | None = None,
    chunk_size: int = DEFAULT_CHUNK,
    history_every: int = DEFAULT_HISTORY_EVERY,
    histories_out=None,
    return_frame: bool = True,
    force: bool = False,
    start: int = 0,
    client=None,
    block_size: int | None = None,
    resume: bool = False,
    design: str = "random",
    sobol_base: int | None = None,
    second_order: bool = False,
    announce=None,
    until=None,
    scheme: str | None = None,
    max_n: int | None = None,
    model: str = DEFAULT_MODEL,
    wind=None,
) -> pd.DataFrame | None:
    """Run a Monte Carlo dispersion study of the re-entry to parachute deployment.

    Parameters
    ----------
    n : int, optional
        Number of samples, >= 1 (default 10000). With ``design="sobol"`` it follows from
        the design (``sobol_base * (D + 2)``, or ``sobol_base * (2 D + 2)`` with
        ``second_order``; D the number of dispersed parameters): leave it out, or give
        exactly that value.
    seed : int
        Seed; sample i's inputs depend only on (seed, i) for the random design, on
        (seed, sobol_base, second_order, i) for the Sobol design.
    vehicle : Vehicle, optional
        Default: the paper vehicle.
    dispersions : DispersionSpec, mapping, str or path, optional
        Default: :meth:`DispersionSpec.default` around the vehicle's nominal case. A path
        is read as a dispersions file and a mapping overlays the default spread: the
        parameters they name get the given distribution, every other one keeps its
        default spread, unless the file or mapping sets ``base = "nominal"`` (then they
        are fixed at nominal). See :func:`resolve_dispersions`.
    out : path, optional
        Parquet file to write (temporary name, renamed when complete). Never replaces an
        existing file unless ``force``, and never one of the run's inputs.
    histories : None, 'all', int k or list of indices
        Samples whose decimated time histories to keep (partitioned parquet dataset at
        ``histories_out``, default ``<out>.histories/``).
    threads : int, optional
        Worker threads (default: all cores). Results do not depend on it.
    progress : bool
        Show a progress bar (stderr).
    dt_s, trajectory_dt_s : float, optional
        Attitude and trajectory RK4 steps, s. Default: the vehicle's own steps (its
        ``[integration]`` section: 0.08 s and 0.4 s for the paper vehicle) under the scheduled
        scheme, else 0.05 s and 0.2 s (docs/convergence.md); the steps used are stored in the
        metadata. Allowed ranges from the core.
    scheme : str, optional
        Numerical scheme: ``"scheduled"`` (default: ``dt_s`` with a longer step in the
        near-vacuum entry and, where the vehicle says so, in the slow descent; docs/convergence.md) or ``"legacy"`` (reentry-mc 0.1.0's: ``dt_s``
        throughout; with a 0.1.0 file's steps it reproduces its rows to a few ulp). Stored in
        the metadata.
    chunk_size : int
        Samples per call into the core (results do not depend on it).
    return_frame : bool
        Return the results DataFrame (False keeps memory flat for huge n).
    force : bool
        Replace an existing ``out`` (and ``histories_out``).
    start : int
        Index of the first sample (samples start..start+n-1).
    client : dask.distributed.Client, optional
        Run on a Dask cluster: blocks of ``block_size`` samples become tasks, each writing
        one partition of the dataset folder ``out`` (see :mod:`reentry_mc.distributed`).
        The rows equal a local run's, bit for bit. Returns the dataset as a DataFrame
        (``return_frame``) read back from ``out``.
    resume : bool
        With ``client``: skip the blocks already written in ``out``.
    design : {"random", "sobol"}
        ``"random"``: independent random samples (deployment statistics). ``"sobol"``: a
        Saltelli design for Sobol' sensitivity indices
        (:func:`reentry_mc.dispersions.sobol_design`); sample i is row i of the design,
        the report then computes the indices. Not with ``client`` or ``start`` yet.
    sobol_base : int
        With ``design="sobol"``: the base sample count N of the design, a power of 2.
    second_order : bool
        With ``design="sobol"``: also the rows for second-order indices.
    announce : callable, optional
        Called once with a one-line summary of what is dispersed and where each spread came
        from (:meth:`DispersionSpec.summary`), after every check passed and before the first
        sample runs (the command line prints it).
    until : str, optional
        A stop rule ``QUANTITY:pCOVERAGE/CONFIDENCE rel|abs WIDTH`` (e.g.
        ``"r_deploy_dps:p99/90 rel 0.02"``, :mod:`reentry_mc.stats.stopping`): run in blocks
        of :data:`UNTIL_CHECK_EVERY` samples and stop at the first block boundary where the
        one-sided upper tolerance bound is within the width of the percentile estimate, or
        at ``max_n``. The bound is the repeated tolerance bound of the looks up to ``max_n``
        (:mod:`reentry_mc.stats.sequential`): it keeps its confidence at whatever look the
        run stops. Leave ``n`` out. The rows equal a fixed-n run of the size it stopped
        at (any thread count, chunk size, and on Dask); ``df.attrs["until"]`` records the
        rule, ``stopped_at``, the ``reason`` (``"rule met"`` or ``"max_n reached"``), the
        bound and estimate there, every check and the design (``sequential``) that
        :func:`reentry_mc.verify` applies to the file. The progress bar shows the current bound.
    max_n : int, optional
        With ``until``: the most samples to run (default :data:`DEFAULT_MAX_N`).
    model : {"7state", "6dof"}
        The equations of motion: the paper's 7-state model (default) or the coupled
        quaternion 6-DOF model (docs/six_dof.md); stored in the metadata.
    wind : WindProfile, CSV path or "calm", optional
        The 6-DOF model's wind profile (:mod:`reentry_mc.wind`), scaled and rotated per
        sample by ``wind_scale`` and ``wind_direction_deg``; stored in the metadata. The
        7-state model has no wind: with it, a wind other than calm or a dispersed wind
        parameter is refused.

    Returns
    -------
    pandas.DataFrame or None
        One row per sample: ``sample``, the inputs (:data:`reentry_mc.results.INPUT_COLUMNS`),
        the deployment state and summary (:data:`reentry_mc.results.OUTPUT_COLUMNS`),
        ``status`` and ``status_detail``. ``df.attrs`` holds the metadata (version, seed,
        n, vehicle, the fully resolved dispersions and their sources, steps, the nominal
        outcome).

    Examples
    --------
    >>> import reentry_mc as rm
    >>> df = rm.run_dispersions(n=8, seed=1, progress=False)
    >>> len(df), list(df.status.unique())
    (8, ['ok'])
    """

    def check_options() -> None:
        nonlocal chunk_size, history_every, threads
        chunk_size = check_int("chunk_size", chunk_size, 1)
        history_every = check_int("history_every", history_every, 1)
        if threads is not None:
            threads = check_int("threads", threads, 1, 1024)

    run = resolve_run(
        n,
        seed,
        vehicle,
        dispersions,
        dt_s=dt_s,
        trajectory_dt_s=trajectory_dt_s,
        start=start,
        design=design,
        sobol_base=sobol_base,
        second_order=second_order,
        until=until,
        max_n=max_n,
        scheme=scheme,
        model=model,
        wind=wind,
        distributed=client is not None,
        resume=resume,
        check_options=check_options,
    )
    rule, n, start = run.rule, run.n, run.start
    history_mask(histories, start, start + n, start + n)  # validate early
    want_hist = histories is not None and histories is not False
    if want_hist and out is None and histories_out is None:
        raise invalid("histories", repr(histories), "time histories are streamed to disk: give out= or histories_out=")

    # (a local run computes the nominal case while the core runs its first chunk, below)
    meta = run.metadata(
        nominal=run.nominal() if client is not None else None, history_every=history_every if want_hist else None
    )
    if client is not None:
        from .distributed import DEFAULT_BLOCK, run_spec_distributed

        if want_hist or start:
            raise invalid("client", "a Dask client", "histories and start are not supported in a distributed run")
        bs = DEFAULT_BLOCK if block_size is None else check_int("block_size", block_size, 1)
        run_spec_distributed(
            client,
            run,
            out=out,
            meta=meta,
            block_size=bs,
            resume=resume,
            force=force,
            progress=progress,
            announce=announce,
            check_every=UNTIL_CHECK_EVERY,
        )
        return read_results(out) if return_frame else None
    if resume:
        raise invalid("resume", True, "resuming applies to a distributed run (client=) writing a dataset folder")

    out = None if out is None else os.fspath(out)
    hist_dir = None
    if want_hist:
        hist_dir = os.fspath(histories_out) if histories_out is not None else out + ".histories"
    files = RunFiles(out, hist_dir, force=force, inputs=run.inputs)
    if announce is not None:
        announce(run.spec.summary())

    frames: list[pd.DataFrame] = []
    if rule is not None:
        meta["n"] = None  # known when the rule stops the run (set_metadata below)

    def opened() -> None:  # the metadata's nominal case while the core runs the first chunk, then the outputs
        meta["nominal"] = run.nominal()
        files.open(meta, final_metadata=rule is not None)

    executor = LocalExecutor(threads=threads, history_every=history_every)
    tasks = run_tasks(run, chunk_size, boundary=UNTIL_CHECK_EVERY if rule is not None else None, histories=histories)
    with files, Progress(progress, n, "reentry-mc") as bar:
        stop = None if rule is None else StopObserver(rule, n, UNTIL_CHECK_EVERY, bar)
        with contextlib.closing(executor.chunks(tasks, meanwhile=opened)) as chunks:
            for chunk in chunks:
                files.write(chunk.start, chunk.frame, chunk.histories)
                if return_frame:
                    frames.append(chunk.frame)
                bar.update(chunk.stop - chunk.start)
                if stop is not None and stop.observe(chunk.start, rule.values(chunk.frame)):
                    meta["n"] = stop.stopped_at
                    meta["until"] = stop.metadata()
                    files.set_metadata(meta)
                    bar.finish(chunk.stop)
                    break
    if not return_frame:
        return None
    df = pd.concat(frames, ignore_index=True) if frames else empty_frame()
    return attach_metadata(df, meta)
