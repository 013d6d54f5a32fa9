"""Running a study: every point an ordinary dispersion run, all on the same samples. A driver.

Each point of a :class:`~reentry_mc.study.Study` runs through the engine path of a plain
run, chunk by chunk: :func:`reentry_mc.dispersions.sample_inputs` (seed, i) ->
:func:`reentry_mc.engine.run_core_batch` -> :func:`reentry_mc.results.results_frame`, so
that its rows are bit for bit those of ``reentry-mc run`` on the point's vehicle and
dispersions with the study's seed and n (common random numbers: sample i has the same
uniforms at every point).

The unit of work is a **block** of one point, ``(point, [start, stop))`` ->
one partition of the dataset: :func:`point_block` is a pure function of the point's
metadata and the sample range, the same on a Dask worker as here. A local run keeps the
core busy: the core runs one chunk in a worker thread while this thread samples the next
and builds the frame of the last one (as :func:`reentry_mc.run_dispersions` does).

Points that differ only in attitude-only keys (the roll device, C_lp, the c.g., the side
force, the initial attitude, or their dispersions' parameters) fly each sample on the same
point-mass trajectory: a local run groups them (:func:`sharing_groups`) and runs a group's
chunks over the same samples in one call into the core, which integrates each sample's
trajectory once for the whole group (:class:`reentry_mc.executors.TaskGroup`); the rows are
those of the points run one by one, bit for bit. On Dask a task is the same block of every
point of a group (:func:`write_points_block`), which shares them the same way.

The output is one dataset folder (:func:`reentry_mc.results.write_study_partition`): a
parquet partition per block of each point, ``part-d<design>-e<epistemic>-<start>.parquet``,
each holding the columns ``design_point`` and ``epistemic_point`` before every column of a
run and its point's full run metadata (:func:`point_metadata`: vehicle, dispersions, seed,
steps, model, scheme, nominal case), and ``_common_metadata`` holding the study
(:func:`study_metadata`). pandas, pyarrow, DuckDB and Dask read the folder as one table;
:func:`reentry_mc.read_results` reads it sorted by point and sample. A local run writes the
folder under a temporary name and renames it when complete; a run on Dask writes the
partitions in place (every worker must see the folder), ``_common_metadata`` first.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from .dispersions import BLOCK_SIZE, DispersionSpec
from .distributed import DaskExecutor
from .engine import check_scheme
from .errors import OutputError, invalid
from .executors import DEFAULT_CHUNK, LocalExecutor, Task, TaskGroup, chunk_bounds, sharing_key
from .observers import Progress
from .results import (
    PARTIAL_PREFIX,
    STUDY_COLUMNS,
    STUDY_KEY,
    Output,
    attach_metadata,
    check_outputs,
    metadata_json,
    read_results,
    run_metadata,
    study_partition_name,
    write_common_metadata,
    write_study_partition,
)
from .runspec import RunSpec
from .study import Study, StudyPoint, labels_of, point_label
from .vehicle import Vehicle
from .wind import as_wind
from .writers import StudyFiles

__all__ = [
    "run_study",
    "sharing_groups",
    "point_block",
    "point_run",
    "point_metadata",
    "study_metadata",
    "point_run_metadata",
    "write_point_block",
    "write_points_block",
    "PARTITION_ROWS",
    "DEFAULT_BLOCK",
    "MAX_SHARING_GROUP",
]

#: Samples per partition of a point in a local run (a run file's row group): one file per
#: point up to this n, so that the dataset's file count stays that of its points.
PARTITION_ROWS = 16384
#: Samples per Dask task (one point's block), as a distributed run's default.
DEFAULT_BLOCK = 2048
#: Points at most in one group that shares its samples' trajectories
#: (:func:`sharing_groups`): a group's partitions fill side by side, so this bounds the
#: rows held before they are written (this many partitions of :data:`PARTITION_ROWS`).
MAX_SHARING_GROUP = 8
#: Samples per point, at least, in one call of a sharing group (up to the run's chunk size):
#: smaller calls pay the sampler's and the frames' per-call costs (8 points of the bench
#: study at 128 samples each took 4 % more CPU than at 512).
GROUP_CHUNK = 512


def _as_study(study) -> Study:
    if isinstance(study, Study):
        return study
    if isinstance(study, (str, os.PathLike)):
        return Study.from_toml(study)
    raise invalid("study", type(study).__name__, "a reentry_mc.Study or a study TOML file path")


def point_metadata(study: Study, point: StudyPoint, nominal: Mapping[str, Any] | None) -> dict[str, Any]:
    """The metadata of one point: that of a plain run of the point's vehicle and
    dispersions with the study's seed and n (:func:`reentry_mc.results.run_metadata`),
    plus ``study_point`` (its design and epistemic point, their labels) and
    ``study_identity``. Each partition of the point carries it; it is enough to rerun the point."""
    meta = run_metadata(
        vehicle=point.vehicle,
        spec=point.spec,
        seed=study.seed,
        n=study.n,
        block_size=BLOCK_SIZE,
        dt_s=point.dt_s,
        trajectory_dt_s=point.trajectory_dt_s,
        history_every=None,
        nominal=nominal,
        model=study.model,
        wind=None,
        scheme=study.scheme,
    )
    meta["study_point"] = {
        "index": point.index,
        "design_point": point.design_point,
        "epistemic_point": point.epistemic_point,
        "design": dict(study.design_points[point.design_point].labels),
        "epistemic": dict(study.epistemic_points[point.epistemic_point].labels),
    }
    meta["study_identity"] = study.identity()
    return meta


def _nominal_summary(nominal: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """The nominal case without its history (what the study's common metadata keeps per point)."""
    if nominal is None:
        return None
    return {k: v for k, v in nominal.items() if k not in ("history", "history_every")}


def study_metadata(study: Study, nominals: Mapping[int, Mapping[str, Any] | None]) -> dict[str, Any]:
    """The metadata of a study's dataset (its ``_common_metadata``): the fields of a run's
    metadata for the study's base vehicle and dispersions (format, version, seed, n per
    point, units, ...) and ``study``: the resolved study (:meth:`Study.to_metadata`), the
    distinct vehicles and dispersion specifications of its points, and per point its indices,
    which vehicle and specification it runs, its steps and its nominal deployment.
    :func:`point_run_metadata` rebuilds any point's full run metadata from it."""
    D, E = study.shape
    base = study.points[0]
    # the base vehicle's, unless the axes give every point a [parachute] it lacks (the columns follow the points)
    same = study.has_parachute == study.base_vehicle.has_section("parachute")
    meta = run_metadata(
        vehicle=study.base_vehicle if same else base.vehicle,
        spec=study.base_spec if same else base.spec,
        seed=study.seed,
        n=study.n,
        block_size=BLOCK_SIZE,
        dt_s=base.dt_s,
        trajectory_dt_s=base.trajectory_dt_s,
        history_every=None,
        nominal=None,
        model=study.model,
        wind=None,
        scheme=study.scheme,
    )
    vehicles: list[str] = []
    specs: list[str] = []
    points = []
    for p in study.points:
        vj = p.vehicle.to_json()
        sj = json.dumps(
            {"dispersions": p.spec.to_dict(), "sources": p.spec.sources, "base": p.spec.base}, sort_keys=True
        )
        if vj not in vehicles:
            vehicles.append(vj)
        if sj not in specs:
            specs.append(sj)
        points.append(
            {
                "index": p.index,
                "design_point": p.design_point,
                "epistemic_point": p.epistemic_point,
                "vehicle": vehicles.index(vj),
                "dispersions": specs.index(sj),
                "dt_s": p.dt_s,
                "trajectory_dt_s": p.trajectory_dt_s,
                "deployment": p.vehicle.deployment,
                "nominal": _nominal_summary(nominals.get(p.index)),
            }
        )
    st = study.to_metadata()
    st.update(
        identity=study.identity(),
        shape=[D, E],
        vehicles=[json.loads(v) for v in vehicles],
        dispersion_specs=[json.loads(s) for s in specs],
        points=points,
    )
    meta[STUDY_KEY] = st
    return meta


def point_run_metadata(meta: Mapping[str, Any], design_point: int, epistemic_point: int = 0) -> dict[str, Any]:
    """The full run metadata of one point (as :func:`point_metadata`, with its nominal
    deployment but not its nominal history) from a study dataset's metadata alone."""
    st = meta[STUDY_KEY]
    D, E = st["shape"]
    if not (0 <= int(design_point) < D and 0 <= int(epistemic_point) < E):
        raise invalid(
            "point",
            f"({design_point}, {epistemic_point})",
            f"a design point 0..{D - 1} and an epistemic point 0..{E - 1}",
        )
    p = st["points"][int(design_point) * E + int(epistemic_point)]
    spec = st["dispersion_specs"][p["dispersions"]]
    run = {k: v for k, v in meta.items() if k != STUDY_KEY}
    run.update(
        vehicle=st["vehicles"][p["vehicle"]],
        dispersions=spec["dispersions"],
        dispersion_sources=spec["sources"],
        dispersion_base=spec["base"],
        dt_s=p["dt_s"],
        trajectory_dt_s=p["trajectory_dt_s"],
        deployment=p["deployment"],
        nominal=p["nominal"],
        study_point={
            "index": p["index"],
            "design_point": p["design_point"],
            "epistemic_point": p["epistemic_point"],
            "design": labels_of(st, "design", p["design_point"]),
            "epistemic": labels_of(st, "epistemic", p["epistemic_point"]),
        },
        study_identity=st["identity"],
    )
    return run


def _with_point(frame: pd.DataFrame, design_point: int, epistemic_point: int) -> pd.DataFrame:
    n = len(frame)
    frame.insert(0, STUDY_COLUMNS[1], np.full(n, int(epistemic_point), dtype=np.int64))
    frame.insert(0, STUDY_COLUMNS[0], np.full(n, int(design_point), dtype=np.int64))
    return frame


def point_run(point_meta: Mapping[str, Any]) -> RunSpec:
    """The run of one point of a study (:class:`reentry_mc.runspec.RunSpec`) from the
    point's metadata alone (:func:`point_metadata`)."""
    v = Vehicle(point_meta["vehicle"])
    return RunSpec(
        vehicle=v,
        spec=DispersionSpec.from_metadata(point_meta, vehicle=v),
        seed=int(point_meta["seed"]),
        n=int(point_meta["n"]),
        dt_s=float(point_meta["dt_s"]),
        trajectory_dt_s=float(point_meta["trajectory_dt_s"]),
        model=point_meta.get("model", "7state"),
        scheme=check_scheme(point_meta.get("scheme")),
        wind=as_wind(point_meta.get("wind")),
    )


def point_block(point_meta: Mapping[str, Any], start: int, stop: int, *, threads: int | None = None) -> pd.DataFrame:
    """The rows of samples ``start <= i < stop`` of one point of a study, from the point's
    metadata alone (:func:`point_metadata`): a pure function of (point, block), the unit of
    work of a study on a local machine or a Dask worker."""
    run = point_run(point_meta)
    chunks = list(LocalExecutor(threads=threads).chunks([Task(run, start, stop)]))
    sp = point_meta["study_point"]
    return _with_point(chunks[0].frame, sp["design_point"], sp["epistemic_point"])


def write_point_block(point_meta_json: str, out_dir: str, start: int, stop: int) -> dict[str, Any]:
    """The rows of one point's block (:func:`point_block`, one thread) written as its
    partition of the dataset folder ``out_dir`` (:func:`write_points_block` of the point
    alone); a small summary back."""
    r = write_points_block([point_meta_json], out_dir, start, stop)
    return {"point": r["points"][0], "start": start, "stop": stop, "ok": r["ok"], "path": r["paths"][0]}


def write_points_block(point_meta_jsons: Sequence[str], out_dir: str, start: int, stop: int) -> dict[str, Any]:
    """One Dask task of a sharing group (:func:`sharing_groups`): the rows of the same
    block of each of its points, run in one call into the core (one thread; each sample's
    trajectory integrated once for the group, :class:`reentry_mc.executors.TaskGroup`) and
    written as each point's partition of ``out_dir``; the rows are those of
    :func:`write_point_block` on each point, bit for bit. A small summary back."""
    metas = [json.loads(m) for m in point_meta_jsons]
    tasks = tuple(Task(point_run(m), start, stop) for m in metas)
    item = tasks[0] if len(tasks) == 1 else TaskGroup(tasks)
    paths, ok = [], 0
    for meta, meta_json, chunk in zip(metas, point_meta_jsons, LocalExecutor(threads=1).chunks([item]), strict=True):
        sp = meta["study_point"]
        frame = _with_point(chunk.frame, sp["design_point"], sp["epistemic_point"])
        paths.append(write_study_partition(out_dir, sp["design_point"], sp["epistemic_point"], start, frame, meta_json))
        ok += int((frame["status"] == "ok").sum())
    return {
        "points": [m["study_point"]["index"] for m in metas],
        "start": start,
        "stop": stop,
        "samples": len(metas) * (stop - start),
        "ok": ok,
        "paths": paths,
    }


def _blocks(n: int, size: int) -> list[tuple[int, int]]:
    return [(a, min(n, a + size)) for a in range(0, n, size)]


def _summary(study: Study) -> str:
    D, E = study.shape
    return (
        f"study {study.name!r}: {D} design point(s) x {E} epistemic point(s) = {D * E} points, {study.n} samples each "
        f"({D * E * study.n} samples, seed {study.seed}, model {study.model}); every point on the same samples"
    )


def run_study(
    study,
    out=None,
    *,
    threads: int | None = None,
    progress: bool = True,
    force: bool = False,
    chunk_size: int = DEFAULT_CHUNK,
    client=None,
    block_size: int | None = None,
    return_frame: bool = True,
    announce=None,
) -> pd.DataFrame | None:
    """Run every point of a study on the same samples into one dataset folder.

    Parameters
    ----------
    study : Study or path
        A resolved :class:`~reentry_mc.Study`, or a study TOML file (read by
        :meth:`Study.from_toml`; every point is validated before anything runs).
    out : path, optional
        The dataset folder to write (partitioned by point). Never replaces an existing one
        without ``force``, never one of the study's inputs (the study file, its vehicle and
        dispersions files, the tables it names).
    threads : int, optional
        Worker threads of the core (default: all cores); the rows do not depend on it.
    progress : bool
        A progress bar over all the study's samples (stderr).
    chunk_size : int
        Samples per call into the core (the rows do not depend on it).
    client : dask.distributed.Client, optional
        Run on a Dask cluster: each block of ``block_size`` samples of a point is one task
        writing its partition of ``out`` (a folder every worker sees). The rows equal a
        local run's bit for bit.
    return_frame : bool
        Return the whole study as one DataFrame (``False`` keeps memory flat).
    announce : callable, optional
        Called once with a one-line summary of the study once every check passed.

    Returns
    -------
    pandas.DataFrame or None
        One row per (point, sample): ``design_point``, ``epistemic_point`` and every column
        of a run, sorted by point and sample; ``df.attrs`` holds the study's metadata
        (:func:`study_metadata`).

    Examples
    --------
    >>> import reentry_mc as rm
    >>> s = rm.Study.from_dict({"study": {"n": 4, "seed": 1}, "design": {"roll": {"key": "aero.roll_device", "values": [False, True]}}})
    >>> df = rm.run_study(s, progress=False)
    >>> df.groupby("design_point").size().tolist()
    [4, 4]
    """
    st = _as_study(study)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise invalid("chunk_size", repr(chunk_size), "an integer >= 1")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1):
        raise invalid("threads", repr(threads), "an integer >= 1")
    out = None if out is None else os.fspath(out)
    if out is not None:
        if os.path.isfile(out):
            raise OutputError(
                f"invalid out: {out!r} is a file; a study writes a dataset folder", path=out, reason="is_file"
            )
        check_outputs([Output(out, "out", folder=True)], force=force, inputs=st.inputs)
    if client is not None:
        if out is None:
            raise invalid("out", None, "a dataset folder path: a study on Dask writes one partition per block")
        bs = DEFAULT_BLOCK if block_size is None else block_size
        if isinstance(bs, bool) or not isinstance(bs, (int, np.integer)) or bs < 1:
            raise invalid("block_size", repr(bs), "an integer >= 1")
        if announce is not None:
            announce(_summary(st))
        _run_distributed(st, client, out, int(bs), force=force, progress=progress)
        return read_results(out) if return_frame else None
    if announce is not None:
        announce(_summary(st))
    return _run_local(
        st, out, threads=threads, progress=progress, chunk_size=int(chunk_size), return_frame=return_frame
    )


def sharing_groups(runs: list[RunSpec], max_size: int = MAX_SHARING_GROUP) -> list[list[int]]:
    """The indices of ``runs`` (a study's points) in groups of at most ``max_size`` whose
    samples' trajectories are shared (:func:`reentry_mc.executors.sharing_key`: points that
    differ only in attitude-only keys, the roll device, C_lp, the c.g., the side force,
    the initial attitude or their dispersions), each group in the order of the points, the
    groups in the order of their first point. Linear in the number of points."""
    open_group: dict[Any, list[int]] = {}
    groups: list[list[int]] = []
    for i, r in enumerate(runs):
        key = sharing_key(r)
        g = None if key is None else open_group.get(key)
        if g is None or len(g) >= max_size:
            g = [i]
            groups.append(g)
            if key is not None:
                open_group[key] = g
        else:
            g.append(i)
    return groups


def _run_local(
    st: Study,
    out: str | None,
    *,
    threads: int | None,
    progress: bool,
    chunk_size: int,
    return_frame: bool,
    group_size: int = MAX_SHARING_GROUP,
    executor: LocalExecutor | None = None,
) -> pd.DataFrame | None:
    runs = st.run_specs()
    point_of = {id(r): p for r, p in zip(runs, st.points, strict=True)}
    groups = sharing_groups(runs, group_size)

    # every point's chunks through one pipeline, none across a partition or a sampler block;
    # the points of a group side by side over the same samples (one call into the core,
    # their trajectories shared), a call of `chunk_size` samples in all, or of
    # GROUP_CHUNK per point when that is more (fewer, larger frames)
    def tasks():
        for g in groups:
            per_point = max(chunk_size // len(g), min(chunk_size, GROUP_CHUNK))
            for b0, b1 in _blocks(st.n, PARTITION_ROWS):
                for c0, c1 in chunk_bounds(b0, b1, per_point, BLOCK_SIZE):
                    members = tuple(Task(runs[i], c0, c1) for i in g)
                    yield members[0] if len(members) == 1 else TaskGroup(members)

    nominals: dict[int, dict[str, Any]] = {}
    frames: dict[tuple[int, int], pd.DataFrame] = {}
    blocks: dict[int, list[pd.DataFrame]] = {}
    executor = LocalExecutor(threads=threads) if executor is None else executor
    with StudyFiles(out) as files, Progress(progress, len(st.points) * st.n, "reentry-mc study") as bar:
        with contextlib.closing(executor.chunks(tasks())) as chunks:
            for chunk in chunks:
                p = point_of[id(chunk.run)]
                if p.index not in nominals:  # while the core runs the next chunk
                    nominals[p.index] = chunk.run.nominal()
                block = blocks.setdefault(p.index, [])
                block.append(_with_point(chunk.frame, p.design_point, p.epistemic_point))
                bar.update(chunk.stop - chunk.start)
                if chunk.stop % PARTITION_ROWS == 0 or chunk.stop == st.n:  # the end of a partition
                    part = pd.concat(block, ignore_index=True) if len(block) > 1 else block[0]
                    b0 = chunk.stop - len(part)
                    del blocks[p.index]
                    files.write(
                        p.design_point,
                        p.epistemic_point,
                        b0,
                        part,
                        lambda p=p: point_metadata(st, p, nominals[p.index]),
                    )
                    if return_frame:
                        frames[(p.index, b0)] = part
        meta = study_metadata(st, nominals)
        files.finish(meta)
    if not return_frame:
        return None
    df = pd.concat([frames[k] for k in sorted(frames)], ignore_index=True)
    return attach_metadata(df, meta)


def _run_distributed(st: Study, client, out: str, block_size: int, *, force: bool, progress: bool) -> None:

    if os.path.isdir(out) and force:
        shutil.rmtree(out)
    os.makedirs(out, exist_ok=True)
    # the nominal cases here (one sample per point), so that every partition carries its point's
    nominals = {p.index: st.run_spec(p).nominal() for p in st.points}
    write_common_metadata(out, metadata_json(study_metadata(st, nominals)))
    ident = st.identity()
    # a task per block of each sharing group (the same block of its points, one call into
    # the core), named by the group's first point
    calls = []
    for g in sharing_groups(st.run_specs()):
        metas = [metadata_json(point_metadata(st, st.points[i], nominals[st.points[i].index])) for i in g]
        for a, b in _blocks(st.n, block_size):
            calls.append((f"reentry-mc-study-{ident}-{g[0]}-{a}", write_points_block, (metas, out, a, b)))
    with Progress(progress, len(st.points) * st.n, "reentry-mc study (dask)") as bar:
        for r in DaskExecutor(client).blocks(calls):
            bar.update(r["samples"])
    for name in os.listdir(out):  # leftovers of a killed worker's interrupted writes
        if name.startswith(PARTIAL_PREFIX):
            os.remove(os.path.join(out, name))
    missing = [
        (p.index, a)
        for p in st.points
        for a, _ in _blocks(st.n, block_size)
        if not os.path.exists(os.path.join(out, study_partition_name(p.design_point, p.epistemic_point, a)))
    ]
    if missing:
        raise RuntimeError(f"study on Dask incomplete: {len(missing)} blocks missing")


def describe_point(meta: Mapping[str, Any], design_point: int, epistemic_point: int = 0) -> str:
    """``design point 1 (roll = true), epistemic point 0 (side_force = paper-calibrated)``."""
    st = meta[STUDY_KEY]
    d = labels_of(st, "design", design_point)
    e = labels_of(st, "epistemic", epistemic_point)
    return f"design point {design_point} ({point_label(d)}), epistemic point {epistemic_point} ({point_label(e)})"
