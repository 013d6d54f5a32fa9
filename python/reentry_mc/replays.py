"""Replay: rerun samples of a results file from its metadata alone, with their full history.

A results file's metadata holds everything that made its rows (the vehicle, the fully
resolved dispersion specification, the seed, the sampling design, the steps, the model
and its wind). :func:`replay` rebuilds sample i's inputs from it — the random design by
:func:`reentry_mc.dispersions.sample_inputs` ``(spec, vehicle, seed, i, i + 1)`` (sample
i's inputs depend only on (seed, i)), the Sobol design by
:func:`reentry_mc.dispersions.sobol_design` (row i) — reruns them through
:mod:`~reentry_mc.engine` recording every step (``history_every=1``) and compares the
rerun's row with the file's row **bit for bit**, every column the file has (NaN equal to
NaN, text equal). Any difference raises :class:`~reentry_mc.errors.ReplayMismatchError`
naming the samples, the columns with the largest relative difference of each, and the
cause: another version (when the file's differs from this one), another platform (what
differs: CPU model or features, C library, core target, NumPy; the file's metadata
records its writer's, :mod:`reentry_mc.machine`), or neither (the file was changed).
Nothing is written then.

Which samples: given by index, or the k worst by a column
(:func:`reentry_mc.stats.worst_cases.worst_samples`: rates by magnitude, others by
value; only ok samples are ranked, a failed sample is replayed by its index).

Outputs (``out``, by default :func:`reentry_mc.results.replays_path` =
``<results>.replays/``, the folder the report reads): per sample, its full history
(``sample-<i>.parquet``, the columns of a histories dataset, the rerun row and how it
was selected in the parquet metadata) and a rate plot (``sample-<i>.png``); and
``index.parquet``, one row per replayed sample, rebuilt from the sample files. Every file
follows the rules of :mod:`reentry_mc.results`: never replaced without ``force``, never
an input, temporary name then rename. Replays of another run (a results file replaced
since) in the folder are refused without ``force`` and removed with it.
"""

from __future__ import annotations

import contextlib
import json
import numbers
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from .dispersions import DispersionSpec, sample_inputs, sobol_design, to_core_columns
from .engine import FILE_SCHEME_BEFORE_0_2, run_batch
from .errors import OutputError, ReplayMismatchError, ResultsFileError, invalid
from .parachute import parachute_outcome
from .results import (
    HISTORY_COLUMNS,
    METADATA_KEY,
    STUDY_COLUMNS,
    Output,
    check_outputs,
    histories_frame,
    is_study,
    read_replay_info,
    read_results,
    replay_file_stem,
    replay_files,
    replays_path,
    results_frame,
    results_identity,
    study_partition_name,
    write_figure,
    write_replay_history,
    write_replay_index,
)
from .vehicle import Vehicle

__all__ = [
    "replay",
    "Replay",
    "replay_inputs",
    "engine_options",
    "compare_rows",
    "relative_difference",
    "column_differences",
    "mismatch_cause",
    "REPLAY_HISTORY_EVERY",
]

#: A replay records every step of the attitude integration.
REPLAY_HISTORY_EVERY = 1


@dataclass
class Replay:
    """One replayed sample: the rerun's row (equal bit for bit to the file's), its full
    history, how it was selected, and the files written (if any)."""

    sample: int
    row: pd.DataFrame
    history: pd.DataFrame
    columns: list[str]
    selected_by: str = "sample"
    rank: int | None = None
    files: dict[str, str] = field(default_factory=dict)

    @property
    def identical(self) -> bool:
        """Always True: a replay that differs raises instead."""
        return True

    def __repr__(self) -> str:
        r = self.row.iloc[0]
        return (
            f"Replay(sample={self.sample}, status={r['status']!r}, r_deploy_dps={float(r['r_deploy_dps']):.6g}, "
            f"steps={len(self.history)}, identical over {len(self.columns)} columns)"
        )


def engine_options(meta: Mapping[str, Any]) -> dict[str, Any]:
    """The engine settings of the run a metadata describes: steps, model, wind (and scheme).

    This is the one place where a replay takes the run's numerical settings from its
    metadata.
    """
    opts: dict[str, Any] = {
        "dt_s": float(meta["dt_s"]),
        "trajectory_dt_s": float(meta["trajectory_dt_s"]),
        "model": str(meta.get("model") or "7state"),
        "wind": meta.get("wind"),
    }
    # the run's numerical scheme; a file that names none was written by 0.1.0's
    # numerics, the legacy scheme
    opts["scheme"] = str(meta.get("scheme") or FILE_SCHEME_BEFORE_0_2)
    return opts


def replay_inputs(meta: Mapping[str, Any], vehicle: Vehicle, samples: Sequence[int]) -> dict[str, np.ndarray]:
    """The inputs (parameter units) of ``samples``, in that order, from a run's metadata alone."""
    spec = DispersionSpec.from_metadata(meta, vehicle=vehicle)
    seed = int(meta["seed"])
    if meta.get("design", "random") == "sobol":
        names = list(meta.get("sobol_parameters") or [])
        if spec.dispersed != names:
            raise ResultsFileError(
                f"the Sobol design's parameters {names} are not the dispersed parameters {spec.dispersed} of its "
                "specification",
                path="",
                reason="metadata",
            )
        full = sobol_design(
            spec, vehicle, seed, int(meta["sobol_base"]), second_order=bool(meta.get("second_order", False))
        )
        idx = np.asarray(samples, dtype=np.int64)
        return {k: np.ascontiguousarray(col[idx]) for k, col in full.items()}
    parts = [sample_inputs(spec, vehicle, seed, int(i), int(i) + 1) for i in samples]
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def _same(a, b) -> bool:
    if isinstance(a, (float, np.floating)) or isinstance(b, (float, np.floating)):
        try:
            x, y = np.float64(a), np.float64(b)
        except (TypeError, ValueError):
            return False
        return bool(x.view(np.uint64) == y.view(np.uint64)) or bool(np.isnan(x) and np.isnan(y))
    if isinstance(a, (numbers.Integral, np.integer)) and isinstance(b, (numbers.Integral, np.integer)):
        return int(a) == int(b)
    return str(a) == str(b)


def compare_rows(file_row: Mapping[str, Any], rerun_row: Mapping[str, Any], columns: Sequence[str]) -> list[str]:
    """The columns where two rows differ: floats bit for bit (any NaN equals NaN), the rest by value."""
    return [c for c in columns if not _same(file_row[c], rerun_row[c])]


def _json_value(v):
    if isinstance(v, (np.floating, float)):
        return float(v)
    if isinstance(v, (np.integer, int)) and not isinstance(v, bool):
        return int(v)
    return str(v)


def _check_folder(folder: str, identity: str, *, force: bool, inputs: list[str]) -> list[str]:
    """Rules 1-2 for the replays folder; returns the files of another run's replays to remove."""
    check_outputs(
        [Output(folder, "out", folder=True)], force=True, inputs=inputs
    )  # a file there, inside an input, no parent
    stale = []
    for s, p in replay_files(folder).items():
        if (read_replay_info(p) or {}).get("results_identity") != identity:
            stale.append(s)
    if stale and not force:
        raise OutputError(
            f"invalid out: {folder!r} holds replays of another run (sample(s) {', '.join(map(str, stale[:5]))}"
            f"{', ...' if len(stale) > 5 else ''}: its results file was replaced since); use force=True to replace them",
            path=folder,
            reason="other_run",
            option="out",
        )
    return [os.path.join(folder, replay_file_stem(s) + ext) for s in stale for ext in (".parquet", ".png")]


def replay(
    path,
    sample: int | Sequence[int] | None = None,
    *,
    worst: int | None = None,
    by: str = "r_deploy_dps",
    lowest: bool = False,
    out=None,
    force: bool = False,
    plot: bool = True,
    threads: int | None = None,
    point: tuple[int, int] | None = None,
):
    """Rerun samples of a results file from its metadata alone and check them bit for bit.

    Parameters
    ----------
    path : path
        A results file or dataset folder written by ``run_dispersions`` (any format).
    sample : int or sequence of int, optional
        The sample index (or indices) to replay.
    worst : int, optional
        Instead: replay the ``worst`` worst ok samples by column ``by`` (rates by magnitude;
        ``lowest`` for the smallest values), :func:`~reentry_mc.stats.worst_cases.worst_samples`.
    out : path, optional
        Folder to write the replays into (created if missing); the report reads
        ``<results>.replays`` (:func:`reentry_mc.results.replays_path`). None: nothing is
        written.
    force : bool
        Replace a sample's replay files that exist (and replays of another run).
    plot : bool
        With ``out``: also a rate plot (PNG) per sample.
    threads : int, optional
        Worker threads (the rows do not depend on it).
    point : (int, int), optional
        For a study's dataset (:func:`reentry_mc.run_study`): the point whose samples to
        rerun, ``(design_point, epistemic_point)``, from that point's metadata.

    Returns
    -------
    Replay or list of Replay
        One :class:`Replay` for an int ``sample``, else a list in selection order.

    Raises
    ------
    ReplayMismatchError
        The rerun of a sample differs from its row in the file (nothing is written).
    ReentryError
        A sample index not in the file, a bad ``by`` / ``worst``, an output that exists
        (without ``force``) or is an input; raised before anything runs.

    Examples
    --------
    >>> import reentry_mc as rm, tempfile, os
    >>> f = os.path.join(tempfile.mkdtemp(), "runs.parquet")
    >>> _ = rm.run_dispersions(n=4, seed=3, out=f, progress=False, return_frame=False)
    >>> r = rm.replay(f, 2)
    >>> r.identical, r.sample, int(r.history["sample"].iloc[0])
    (True, 2, 2)
    """
    from .stats.worst_cases import worst_samples

    path = os.fspath(path)
    if (sample is None) == (worst is None):
        raise invalid(
            "sample", "both or neither of sample and worst", "a sample index (or list), or worst=K with by=COLUMN"
        )
    df = read_results(path)
    meta = dict(df.attrs)
    if is_study(meta) or point is not None:
        df, meta = _study_point(path, df, meta, point)
    if not isinstance(meta.get("vehicle"), dict) or "seed" not in meta or "dt_s" not in meta:
        raise ResultsFileError(
            f"invalid results file {path!r}: its metadata does not describe a run (vehicle, seed, steps)",
            path=path,
            reason="metadata",
        )
    single = False
    labels: list[tuple[str, int | None]]
    if worst is not None:
        sel = worst_samples(df, by, worst, lowest=lowest)
        samples = [int(s) for s in sel["sample"]]
        what = f"|{by}|" if sel.attrs["magnitude"] else by
        side = "lowest" if lowest else "worst"
        labels = [(f"{side} {int(r)} of {len(sel)} by {what}", int(r)) for r in sel["rank"]]
        if not samples:
            raise invalid("worst", worst, f"a run with at least one ok sample with a finite {by}")
    else:
        single = isinstance(sample, (numbers.Integral, np.integer)) and not isinstance(sample, bool)
        raw = [sample] if single else list(sample)  # type: ignore[arg-type]
        if not raw:
            raise invalid("sample", "[]", "at least one sample index")
        samples = []
        known = set(df["sample"].to_numpy(dtype=np.int64).tolist())
        for s in raw:
            if isinstance(s, bool) or not isinstance(s, (numbers.Integral, np.integer)) or int(s) not in known:
                lo, hi = int(df["sample"].min()), int(df["sample"].max())
                raise invalid("sample", repr(s), f"a sample index of {os.path.basename(path)}: {lo} <= i <= {hi}")
            if int(s) not in samples:
                samples.append(int(s))
        labels = [("sample", None)] * len(samples)

    identity = results_identity(meta)
    folder = None if out is None else os.fspath(out)
    remove: list[str] = []
    if folder is not None:
        inputs = [path]
        if os.path.isdir(folder):
            remove = _check_folder(folder, identity, force=force, inputs=inputs)
            targets = [
                Output(os.path.join(folder, replay_file_stem(s) + ext), "out")
                for s in samples
                for ext in ((".parquet", ".png") if plot else (".parquet",))
            ]
            check_outputs([t for t in targets if t.path not in remove], force=force, inputs=inputs)
        else:
            check_outputs([Output(folder, "out", folder=True)], force=force, inputs=inputs)

    v = Vehicle(meta["vehicle"])
    opts = engine_options(meta)
    inputs_k = replay_inputs(meta, v, samples)
    outcome, hist = run_batch(
        v,
        to_core_columns(inputs_k),
        history=np.ones(len(samples), dtype=bool),
        history_every=REPLAY_HISTORY_EVERY,
        threads=threads,
        **opts,
    )
    rerun = results_frame(0, inputs_k, parachute_outcome(v, inputs_k, outcome))
    rerun["sample"] = np.asarray(samples, dtype=np.int64)

    file_rows = df.set_index("sample", drop=False).loc[samples]
    columns = [
        c for c in df.columns if c in rerun.columns and not (c == "status_detail" and int(meta.get("format", 1)) < 2)
    ]
    missing = [c for c in df.columns if c not in rerun.columns]
    if missing:
        raise ResultsFileError(
            f"invalid results file {path!r}: columns {missing} are not produced by this version",
            path=path,
            reason="columns",
        )
    by_index = {int(i): (t, y) for i, t, y in hist}
    mismatch = {s: compare_rows(file_rows.iloc[k], rerun.iloc[k], columns) for k, s in enumerate(samples)}
    if any(mismatch.values()):
        raise _mismatch_error(path, meta, file_rows, rerun, samples, mismatch)
    replays = []
    for k, s in enumerate(samples):
        t, y = by_index.get(k, (np.zeros(0), np.zeros((0, 7))))
        t = np.asarray(t, dtype=np.float64)
        if t.size:
            h = histories_frame(s, [(0, t, np.asarray(y, dtype=np.float64).reshape(-1, 7))])
        else:
            h = pd.DataFrame(
                {c: pd.Series([], dtype=np.int64 if c == "sample" else np.float64) for c in HISTORY_COLUMNS}
            )
        replays.append(
            Replay(
                sample=s,
                row=rerun.iloc[[k]][columns].reset_index(drop=True),
                history=h,
                columns=columns,
                selected_by=labels[k][0],
                rank=labels[k][1],
            )
        )

    if folder is not None:
        _write(folder, replays, meta, identity, path=path, remove=remove, plot=plot)
    return replays[0] if single else replays


def _study_point(path: str, df: pd.DataFrame, meta: dict[str, Any], point) -> tuple[pd.DataFrame, dict[str, Any]]:
    """The rows (without the study's columns) and the run metadata of one point of a study."""
    from .study_run import point_run_metadata

    if not is_study(meta):
        raise invalid("point", repr(point), f"a point of a study's dataset; {os.path.basename(path)} is a plain run")
    st = meta["study"]
    D, E = len(st["design_points"]), len(st["epistemic_points"])
    if point is None:
        raise invalid(
            "point", None, f"the point (design point 0..{D - 1}, epistemic point 0..{E - 1}) of this study to replay"
        )
    try:
        d, e = (int(x) for x in point)
    except (TypeError, ValueError):
        raise invalid("point", repr(point), "(design_point, epistemic_point)") from None
    run = point_run_metadata(meta, d, e)
    part = os.path.join(path, study_partition_name(d, e, 0))
    with contextlib.suppress(OSError, KeyError, ValueError, TypeError):
        run = json.loads(pq.read_schema(part).metadata[METADATA_KEY])  # the point's own, with its nominal history
    rows = df[(df[STUDY_COLUMNS[0]] == d) & (df[STUDY_COLUMNS[1]] == e)].drop(columns=STUDY_COLUMNS)
    return rows.reset_index(drop=True), run


def _version() -> str:
    from . import __version__

    return f"reentry-mc {__version__}"


def relative_difference(a, b) -> float:
    """|a - b| / max(|a|, |b|) of two values of a column (0 where equal, NaN equal to NaN;
    inf where only one is NaN or a text differs)."""
    if _same(a, b):
        return 0.0
    try:
        x, y = float(a), float(b)
    except (TypeError, ValueError):
        return float("inf")
    if np.isnan(x) or np.isnan(y):
        return float("inf")
    return abs(x - y) / max(abs(x), abs(y))


def column_differences(file_rows: pd.DataFrame, rerun: pd.DataFrame, columns: Sequence[str]) -> dict[str, float]:
    """The largest relative difference (:func:`relative_difference`) of each column of
    ``columns`` over the rows of two frames in the same order, the differing columns only,
    the largest first."""
    out = {}
    for c in columns:
        d = max(relative_difference(a, b) for a, b in zip(file_rows[c].tolist(), rerun[c].tolist()))
        if d > 0:
            out[c] = d
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def mismatch_cause(meta: Mapping[str, Any]) -> str:
    """Why a file's rows may not reproduce here: another version (blamed only when the
    versions differ), another platform (what differs: :func:`reentry_mc.machine.platform_differences`),
    or neither."""
    from . import __version__
    from .machine import platform_differences

    written = meta.get("version", "?")
    here = platform_differences(meta.get("platform"))
    platform_words = "; ".join(here)
    if str(written) != str(__version__):
        also = f" (and on another platform: {platform_words})" if here else ""
        return (
            f"the file was written by reentry-mc {written}, this is {_version()}{also}: the run does not "
            "reproduce with this version"
        )
    if here:
        return (
            f"the file was written by this version ({_version()}) on another platform ({platform_words}): the run "
            "does not reproduce across that difference"
        )
    if not meta.get("platform"):
        return (
            f"the file was written by this version ({_version()}) and records no platform to compare: it was changed "
            "since it was written, or written by other code"
        )
    return (
        f"the file was written by this version ({_version()}) on a platform like this one (the same CPU, C library, "
        "NumPy and core target): its rows were changed since it was written"
    )


def _mismatch_error(path, meta, file_rows, rerun, samples, mismatch) -> ReplayMismatchError:
    """The error of replays whose reruns differ from the file's rows: which samples, which
    columns by how much (the largest relative difference of each), and why."""
    bad = [s for s in samples if mismatch[s]]
    idx = [k for k, s in enumerate(samples) if mismatch[s]]
    columns = [c for c in dict.fromkeys(c for s in bad for c in mismatch[s])]
    diffs = column_differences(file_rows.iloc[idx], rerun.iloc[idx], columns)
    first = bad[0]
    a, b = file_rows.iloc[idx[0]], rerun.iloc[idx[0]]

    def one(c: str) -> str:
        d = diffs.get(c, float("inf"))
        example = f"sample {first}: file {a[c]!r}, rerun {b[c]!r}" if c in mismatch[first] else ""
        return f"{c}: largest relative difference {d:.1e}" + (f" ({example})" if example else "")

    shown = "; ".join(one(c) for c in list(diffs)[:3])
    which = (
        f"sample {first}"
        if len(bad) == 1
        else f"samples {', '.join(map(str, bad[:5]))}{', ...' if len(bad) > 5 else ''}"
    )
    return ReplayMismatchError(
        f"replay of {which} of {path!r} differs from the file in {len(diffs)} column(s) ({shown}"
        f"{'; ...' if len(diffs) > 3 else ''}); {mismatch_cause(meta)}",
        path=path,
        sample=first,
        columns=list(diffs),
        samples=bad,
        differences=diffs,
    )


def _write(
    folder: str,
    replays: list[Replay],
    meta: Mapping[str, Any],
    identity: str,
    *,
    path: str,
    remove: list[str],
    plot: bool,
) -> None:
    from .plots.montecarlo import replay_rates
    from .simulation import nominal_history_frame

    os.makedirs(folder, exist_ok=True)
    for f in remove:  # another run's replays (force=True)
        if os.path.lexists(f):
            os.remove(f)
    stored = meta.get("nominal")
    nominal = nominal_history_frame(stored) if isinstance(stored, dict) else None
    order0 = _next_order(folder, identity)
    for k, r in enumerate(replays):
        stem = os.path.join(folder, replay_file_stem(r.sample))
        png = None
        if plot:
            png = write_figure(
                replay_rates(
                    r.history,
                    r.row.iloc[0].to_dict(),
                    nominal,
                    title=f"sample {r.sample}" + ("" if r.selected_by == "sample" else f" ({r.selected_by})"),
                ),
                stem + ".png",
                option="out",
            )
        info = {
            "sample": r.sample,
            "results_identity": identity,
            "results_file": os.path.basename(path.rstrip("/\\")),
            "written_by": _version(),
            "selected_by": r.selected_by,
            "rank": r.rank,
            "order": order0 + k,
            "columns_compared": len(r.columns),
            "steps": int(len(r.history)),
            "history_every": REPLAY_HISTORY_EVERY,
            "plot_file": None if png is None else os.path.basename(png),
            "row": {c: _json_value(r.row.iloc[0][c]) for c in r.columns},
        }
        r.files["history"] = write_replay_history(stem + ".parquet", r.history, info, option="out")
        if png is not None:
            r.files["plot"] = png
    idx = write_replay_index(folder, identity)
    for r in replays:
        r.files["index"] = idx


def _next_order(folder: str, identity: str) -> int:
    """Replays are listed in the order they were selected, earlier replays first."""
    orders = [
        int((read_replay_info(p) or {}).get("order", -1))
        for p in replay_files(folder).values()
        if (read_replay_info(p) or {}).get("results_identity") == identity
    ]
    return max(orders, default=-1) + 1


def default_out(path) -> str:
    """The folder the report reads: :func:`reentry_mc.results.replays_path`."""
    return replays_path(path)
