"""Monte Carlo dispersions: sample, run in parallel in the Rust core, stream to parquet.

Memory stays flat in n: samples are drawn, run and written chunk by chunk; with
``return_frame=False`` nothing of the results is kept in memory. The output file is
written under a temporary name and renamed when complete, so an interrupted run
leaves no partial file behind.
"""

from __future__ import annotations

import json
import os
import tempfile
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from . import _core
from .dispersions import BLOCK_SIZE, PARAMETERS, DispersionSpec, sample_inputs, sobol_design, sobol_size, to_core_columns
from .simulation import DEFAULT_DT_S, DEFAULT_TRAJECTORY_DT_S
from .vehicle import Vehicle

__all__ = ["run_dispersions", "read_results", "read_metadata", "read_histories", "METADATA_KEY", "OUTPUT_COLUMNS", "INPUT_COLUMNS", "FORMAT_VERSION"]

#: Key of the package's JSON metadata in the parquet schema.
METADATA_KEY = b"reentry_mc"
#: Version of the file layout.
FORMAT_VERSION = 1
#: Rows per parquet row group (fixed, so the file's bytes do not depend on the chunk size).
ROW_GROUP_ROWS = 16384
#: Default samples per call into the core (about half a second on two cores).
DEFAULT_CHUNK = 512
#: Default history decimation: every 10th step (0.5 s at the default step).
DEFAULT_HISTORY_EVERY = 10
#: Default number of samples of a random design.
DEFAULT_N = 10000
#: Sampling designs of :func:`run_dispersions`.
DESIGNS = ("random", "sobol")

INPUT_COLUMNS = [p.name for p in PARAMETERS]
#: Output columns (after ``sample`` and the inputs) with their units.
OUTPUT_COLUMNS = {
    "status": "ok or the reason the sample failed",
    "t_deploy_s": "s", "altitude_deploy_m": "m", "speed_deploy_m_s": "m/s", "mach_deploy": "-", "qbar_deploy_pa": "Pa",
    "p_deploy_dps": "deg/s", "q_deploy_dps": "deg/s", "r_deploy_dps": "deg/s", "omega_deploy_dps": "deg/s",
    "alpha_deploy_deg": "deg", "phi_deploy_deg": "deg", "theta_deploy_deg": "deg", "psi_deploy_deg": "deg", "phib_deploy_deg": "deg",
    "t_spin_stop_s": "s", "p_peak_maxq_dps": "deg/s", "r_peak_dps": "deg/s", "alpha_dev_peak_deg": "deg",
    "t_maxq_s": "s", "qbar_max_pa": "Pa", "t_subsonic_s": "s", "t_end_s": "s",
}


def _outcome_frame(res: Mapping[str, np.ndarray]) -> pd.DataFrame:
    names = np.asarray(_core.status_names(), dtype=object)
    d = np.degrees
    p, q, r = (np.asarray(res[k]) for k in ("p_rad_s", "q_rad_s", "r_rad_s"))
    ok = np.asarray(res["status_code"]) == 0
    t_end = np.asarray(res["t_end_s"])
    return pd.DataFrame({
        "status": names[np.asarray(res["status_code"], dtype=np.int64)],
        "t_deploy_s": np.where(ok, t_end, np.nan),
        "altitude_deploy_m": res["altitude_m"],
        "speed_deploy_m_s": res["speed_m_s"],
        "mach_deploy": res["mach"],
        "qbar_deploy_pa": res["qbar_pa"],
        "p_deploy_dps": d(p), "q_deploy_dps": d(q), "r_deploy_dps": d(r),
        "omega_deploy_dps": d(np.sqrt(p * p + q * q + r * r)),
        "alpha_deploy_deg": 90.0 + d(res["theta_rad"]),
        "phi_deploy_deg": d(res["phi_rad"]), "theta_deploy_deg": d(res["theta_rad"]),
        "psi_deploy_deg": d(res["psi_rad"]), "phib_deploy_deg": d(res["phib_rad"]),
        "t_spin_stop_s": res["t_spin_stop_s"],
        "p_peak_maxq_dps": d(res["p_peak_maxq_rad_s"]),
        "r_peak_dps": d(res["r_peak_rad_s"]),
        "alpha_dev_peak_deg": d(res["alpha_dev_peak_rad"]),
        "t_maxq_s": res["t_maxq_s"], "qbar_max_pa": res["qbar_max_pa"], "t_subsonic_s": res["t_subsonic_s"],
        "t_end_s": t_end,
    })


def _history_mask(histories, start: int, stop: int, n: int) -> np.ndarray | None:
    if histories is None or histories is False:
        return None
    idx = np.arange(start, stop)
    if histories is True or histories == "all":
        return np.ones(stop - start, dtype=bool)
    if isinstance(histories, (int, np.integer)) and not isinstance(histories, bool):
        if histories < 0:
            raise ValueError(f"invalid histories: {histories} (allowed: None, 'all', k >= 0 for the first k samples, or a list of indices)")
        return idx < int(histories)
    try:
        sel = np.asarray(sorted(set(int(i) for i in histories)))
    except (TypeError, ValueError):
        raise ValueError(f"invalid histories: {histories!r} (allowed: None, 'all', an int k, or a list of sample indices)") from None
    if sel.size and (sel.min() < 0 or sel.max() >= n):
        raise ValueError(f"invalid histories: index {int(sel.max() if sel.max() >= n else sel.min())} (allowed: 0 <= i < n = {n})")
    return np.isin(idx, sel)


def _metadata(vehicle: Vehicle, spec: DispersionSpec, seed: int, n: int, dt: float, traj_dt: float, history_every: int | None) -> dict[str, Any]:
    from . import __version__

    return {
        "format": FORMAT_VERSION,
        "package": "reentry-mc",
        "version": __version__,
        "seed": int(seed),
        "n": int(n),
        "block_size": BLOCK_SIZE,
        "dt_s": float(dt),
        "trajectory_dt_s": float(traj_dt),
        "history_every": history_every,
        "vehicle": json.loads(vehicle.to_json()),
        "dispersions": spec.to_dict(),
        "input_columns": INPUT_COLUMNS,
        "design": "random",
        "units": {**{p.name: p.unit for p in PARAMETERS}, **OUTPUT_COLUMNS},
    }


def _check_int(name: str, v, lo: int, hi: int | None = None) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or (hi is not None and v > hi):
        raise ValueError(f"invalid {name}: {v!r} (allowed: an integer >= {lo}{'' if hi is None else f' and <= {hi}'})")
    return int(v)


def run_dispersions(n: int | None = None, seed: int = 0, vehicle: Vehicle | None = None, dispersions=None, out=None, histories=None,
                    threads: int | None = None, progress: bool = True, *, dt: float | None = None, trajectory_dt: float | None = None,
                    chunk_size: int = DEFAULT_CHUNK, history_every: int = DEFAULT_HISTORY_EVERY, histories_out=None,
                    return_frame: bool = True, force: bool = False, start: int = 0, client=None, block_size: int | None = None,
                    resume: bool = False, design: str = "random", sobol_base: int | None = None,
                    second_order: bool = False) -> pd.DataFrame | None:
    """Run a Monte Carlo dispersion study of the re-entry to parachute deployment.

    Parameters
    ----------
    n : int, optional
        Number of samples (default 10000). With ``design="sobol"`` it follows from the
        design (``sobol_base * (D + 2)``, or ``sobol_base * (2 D + 2)`` with
        ``second_order``; D the number of dispersed parameters): leave it out, or give
        exactly that value.
    seed : int
        Seed; sample i's inputs depend only on (seed, i) for the random design, on
        (seed, sobol_base, second_order, i) for the Sobol design.
    vehicle : Vehicle, optional
        Default: the paper vehicle.
    dispersions : DispersionSpec, mapping, str or path, optional
        Default: :meth:`DispersionSpec.default` around the vehicle's nominal case; a
        path is read as TOML.
    out : path, optional
        Parquet file to write (temporary name, renamed when complete).
    histories : None, 'all', int k or list of indices
        Samples whose decimated time histories to keep (partitioned parquet dataset at
        ``histories_out``, default ``<out>.histories/``).
    threads : int, optional
        Worker threads (default: all cores). Results do not depend on it.
    progress : bool
        Show a progress bar (stderr).
    dt, trajectory_dt : float, optional
        Attitude and trajectory RK4 steps, s.
    chunk_size : int
        Samples per call into the core (results do not depend on it).
    return_frame : bool
        Return the results DataFrame (False keeps memory flat for huge n).
    force : bool
        Overwrite an existing ``out``.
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

    Returns
    -------
    pandas.DataFrame or None
        One row per sample: ``sample``, the inputs (:data:`INPUT_COLUMNS`), the
        deployment state and summary (:data:`OUTPUT_COLUMNS`), ``status``. ``df.attrs``
        holds the metadata (version, seed, n, vehicle, dispersions, steps).

    Examples
    --------
    >>> import reentry_mc as rm
    >>> df = rm.run_dispersions(n=8, seed=1, progress=False)
    >>> len(df), list(df.status.unique())
    (8, ['ok'])
    """
    if design not in DESIGNS:
        raise ValueError(f"invalid design: {design!r} (allowed: {', '.join(DESIGNS)})")
    if design == "random":
        if sobol_base is not None or second_order:
            raise ValueError("invalid sobol_base: sobol_base and second_order apply to design='sobol'")
        n = _check_int("n", DEFAULT_N if n is None else n, 0)
    seed = _check_int("seed", seed, 0, 2**63 - 1)
    start = _check_int("start", start, 0)
    chunk_size = _check_int("chunk_size", chunk_size, 1)
    history_every = _check_int("history_every", history_every, 1)
    if threads is not None:
        threads = _check_int("threads", threads, 1, 1024)
    v = vehicle if vehicle is not None else Vehicle.paper()
    if not isinstance(v, Vehicle):
        raise ValueError(f"invalid vehicle: expected reentry_mc.Vehicle, got {type(v).__name__}")
    if dispersions is None:
        spec = DispersionSpec.default(v)
    elif isinstance(dispersions, DispersionSpec):
        spec = dispersions
    elif isinstance(dispersions, (str, os.PathLike)):
        spec = DispersionSpec.from_toml(dispersions)
    else:
        spec = DispersionSpec(dispersions)
    design_inputs = None
    base_n = 0
    if design == "sobol":
        if sobol_base is None:
            raise ValueError("invalid sobol_base: None (design='sobol' needs sobol_base, a power of 2 such as 256)")
        if client is not None:
            raise ValueError("invalid client: design='sobol' is not supported yet in a distributed run")
        if start:
            raise ValueError(f"invalid start: {start} (design='sobol' runs the whole design from sample 0)")
        if isinstance(sobol_base, bool) or not isinstance(sobol_base, (int, np.integer)) or sobol_base < 1 or (int(sobol_base) & (int(sobol_base) - 1)):
            raise ValueError(f"invalid sobol_base: {sobol_base!r} (allowed: a power of 2 >= 1, e.g. 256)")
        base_n = int(sobol_base)
        design_inputs = sobol_design(spec, v, seed, base_n, second_order=bool(second_order))
        n_design = sobol_size(len(spec.dispersed), base_n, bool(second_order))
        if n is not None and (isinstance(n, bool) or not isinstance(n, (int, np.integer)) or int(n) != n_design):
            raise ValueError(f"invalid n: {n!r} (a Sobol design with sobol_base {sobol_base} and {len(spec.dispersed)} dispersed "
                             f"parameter(s) has n = {n_design}; leave n out)")
        n = n_design
    assert n is not None  # set by the branch of its design above
    dt_v = DEFAULT_DT_S if dt is None else float(dt)
    tdt_v = DEFAULT_TRAJECTORY_DT_S if trajectory_dt is None else float(trajectory_dt)
    for name, val, lo, hi in (("dt", dt_v, 1e-5, 1.0), ("trajectory_dt", tdt_v, 1e-4, 5.0)):
        if not (np.isfinite(val) and lo < val <= hi):
            raise ValueError(f"invalid {name}: {val} (allowed: a step in ({lo}, {hi}] s)")
    _history_mask(histories, start, start + n, start + n)  # validate early
    if histories is not None and histories is not False and out is None and histories_out is None:
        raise ValueError("invalid histories: time histories are streamed to disk; give out= or histories_out=")
    if out is not None and client is None:
        out = os.fspath(out)
        if os.path.exists(out) and not force:
            raise ValueError(f"invalid out: {out!r} exists (use force=True / --force to overwrite)")
        parent = os.path.dirname(os.path.abspath(out))
        if not os.path.isdir(parent):
            raise ValueError(f"invalid out: directory {parent!r} does not exist")
    meta = _metadata(v, spec, seed, n, dt_v, tdt_v, history_every if histories is not None else None)
    if start:
        meta["start"] = start
    if design == "sobol":
        meta.update(design="sobol", sobol_base=base_n, second_order=bool(second_order), sobol_parameters=list(spec.dispersed))
    if client is not None:
        from .distributed import DEFAULT_BLOCK, run_distributed

        if histories is not None or start:
            raise ValueError("invalid client: histories and start are not supported in a distributed run")
        bs = DEFAULT_BLOCK if block_size is None else _check_int("block_size", block_size, 1)
        run_distributed(client, vehicle=v, spec=spec, seed=seed, n=n, out=out, dt=dt_v, tdt=tdt_v, meta=meta, block_size=bs,
                        resume=resume, force=force, progress=progress)
        return read_results(out) if return_frame else None
    if resume:
        raise ValueError("invalid resume: resuming applies to a distributed run (client=) writing a dataset folder")

    frames: list[pd.DataFrame] = []
    writer = None
    tmp_out = None
    hist_dir = None
    hist_tmp = None
    if histories is not None and histories is not False:
        hist_dir = os.fspath(histories_out) if histories_out is not None else out + ".histories"
        if os.path.exists(hist_dir) and not force:
            raise ValueError(f"invalid histories_out: {hist_dir!r} exists (use force=True / --force to overwrite)")
        hist_tmp = tempfile.mkdtemp(prefix=".partial-", dir=os.path.dirname(os.path.abspath(hist_dir)))
    pending: list[pa.Table] = []
    pending_rows = 0
    bar = None
    try:
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=n, unit="sample", desc="reentry-mc", leave=True, dynamic_ncols=True)
        if out is not None:
            fd, tmp_out = tempfile.mkstemp(prefix=".partial-", suffix=".parquet", dir=os.path.dirname(os.path.abspath(out)))
            os.close(fd)
        for c0 in range(start, start + n, chunk_size):
            c1 = min(start + n, c0 + chunk_size)
            if design_inputs is None:
                inputs = sample_inputs(spec, v, seed, c0, c1)
            else:
                inputs = {k: col[c0:c1] for k, col in design_inputs.items()}
            mask = _history_mask(histories, c0, c1, start + n)
            res, hist = _core.run_batch_py(v._core, to_core_columns(inputs), mask, dt_v, tdt_v, history_every, threads)
            frame = _results_frame(c0, inputs, res)
            if hist_tmp is not None and hist:
                _write_histories(hist_tmp, c0, hist)
            if out is not None:
                table = pa.Table.from_pandas(frame, preserve_index=False)
                if writer is None:
                    schema = table.schema.with_metadata({METADATA_KEY: json.dumps(meta, sort_keys=True).encode()})
                    writer = pq.ParquetWriter(tmp_out, schema, compression="zstd")
                pending.append(table.replace_schema_metadata(writer.schema.metadata))
                pending_rows += table.num_rows
                while pending_rows >= ROW_GROUP_ROWS:
                    pending, pending_rows = _flush(writer, pending, ROW_GROUP_ROWS)
            if return_frame:
                frames.append(frame)
            if bar is not None:
                bar.update(c1 - c0)
        if out is not None:
            if writer is None:  # n == 0: an empty file with the full schema
                t = pa.Table.from_pandas(_empty_frame(), preserve_index=False)
                writer = pq.ParquetWriter(tmp_out, t.schema.with_metadata({METADATA_KEY: json.dumps(meta, sort_keys=True).encode()}), compression="zstd")
            while pending_rows:
                pending, pending_rows = _flush(writer, pending, ROW_GROUP_ROWS)
            writer.close()
            writer = None
            _publish(tmp_out, out)
            tmp_out = None
        if hist_tmp is not None:
            if os.path.exists(hist_dir):
                import shutil

                shutil.rmtree(hist_dir)
            for name in os.listdir(hist_tmp):
                os.chmod(os.path.join(hist_tmp, name), 0o666 & ~_umask())
            _publish(hist_tmp, hist_dir, 0o777)
            hist_tmp = None
        elif out is not None and force and os.path.isdir(out + ".histories") \
                and all(x.startswith("part-") for x in os.listdir(out + ".histories")):
            import shutil

            shutil.rmtree(out + ".histories")  # the stale histories of the run this one overwrote
    finally:
        if bar is not None:
            bar.close()
        if writer is not None:
            writer.close()
        if tmp_out is not None and os.path.exists(tmp_out):
            os.remove(tmp_out)
        if hist_tmp is not None and os.path.exists(hist_tmp):
            import shutil

            shutil.rmtree(hist_tmp, ignore_errors=True)
    if not return_frame:
        return None
    df = pd.concat(frames, ignore_index=True) if frames else _empty_frame()
    df.attrs.update(meta)
    return df


def _results_frame(start: int, inputs: Mapping[str, np.ndarray], res: Mapping[str, np.ndarray]) -> pd.DataFrame:
    """The rows of samples start, start+1, ...: index, inputs, outcome (the file's layout)."""
    n = len(next(iter(inputs.values())))
    return pd.concat([pd.DataFrame({"sample": np.arange(start, start + n, dtype=np.int64)}), pd.DataFrame(inputs), _outcome_frame(res)], axis=1)


def _empty_frame() -> pd.DataFrame:
    """A results frame with no row and the full schema (dtypes as for a non-empty run)."""
    one = _results_frame(0, {k: np.zeros(1) for k in INPUT_COLUMNS}, {k: np.zeros(1, np.int8 if k == "status_code" else float) for k in _RES_KEYS})
    return one.iloc[0:0].reset_index(drop=True)


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def _publish(tmp: str, final: str, mode: int = 0o666) -> None:
    """Give a finished temporary output the usual mode under the umask (mkstemp makes 0600,
    mkdtemp 0700) and rename it to its final name, atomically."""
    os.chmod(tmp, mode & ~_umask())
    os.replace(tmp, final)


_RES_KEYS = ("status_code", "t_end_s", "p_rad_s", "q_rad_s", "r_rad_s", "phi_rad", "theta_rad", "psi_rad", "phib_rad", "altitude_m",
             "speed_m_s", "mach", "qbar_pa", "t_spin_stop_s", "p_peak_maxq_rad_s", "r_peak_rad_s", "alpha_dev_peak_rad", "t_maxq_s",
             "qbar_max_pa", "t_subsonic_s", "steps")


def _flush(writer, pending: list[pa.Table], rows: int):
    t = pa.concat_tables(pending)
    head, rest = t.slice(0, rows), t.slice(rows)
    writer.write_table(head, row_group_size=rows)
    return ([rest] if rest.num_rows else []), rest.num_rows


def _write_histories(directory: str, chunk_start: int, hist: Sequence) -> None:
    parts = []
    for i, t, y in hist:
        t = np.asarray(t)
        y = np.degrees(np.asarray(y))
        parts.append(pd.DataFrame({
            "sample": np.full(t.size, chunk_start + int(i), dtype=np.int64), "t_s": t,
            "p_dps": y[:, 0], "q_dps": y[:, 1], "r_dps": y[:, 2], "phi_deg": y[:, 3], "theta_deg": y[:, 4],
            "psi_deg": y[:, 5], "phib_deg": y[:, 6], "alpha_deg": 90.0 + y[:, 4],
        }))
    pq.write_table(pa.Table.from_pandas(pd.concat(parts, ignore_index=True), preserve_index=False),
                   os.path.join(directory, f"part-{chunk_start:012d}.parquet"), compression="zstd")


def read_metadata(path) -> dict[str, Any]:
    """The package metadata of a results file or dataset folder; ValueError if absent."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise ValueError(f"invalid results path {path!r}: no such file or directory")
    try:
        if os.path.isdir(path):
            import pyarrow.dataset as ds

            schema = ds.dataset(path, format="parquet").schema
        else:
            schema = pq.read_schema(path)
    except (pa.ArrowInvalid, OSError) as e:
        raise ValueError(f"invalid results file {path!r}: not a parquet file or dataset ({e})") from None
    md = schema.metadata or {}
    if METADATA_KEY not in md:
        raise ValueError(f"invalid results file {path!r}: no reentry-mc metadata (not written by reentry-mc run)")
    return json.loads(md[METADATA_KEY])


def read_results(path, columns: Iterable[str] | None = None) -> pd.DataFrame:
    """Read a results file (or dataset folder) with its metadata in ``df.attrs``; checks the columns."""
    meta = read_metadata(path)
    path = os.fspath(path)
    try:
        df = pq.read_table(path, columns=list(columns) if columns is not None else None).to_pandas()
    except (pa.ArrowInvalid, KeyError) as e:
        raise ValueError(f"invalid results file {path!r}: {e}") from None
    need = ["sample", "status"] + (INPUT_COLUMNS + [c for c in OUTPUT_COLUMNS if c != "status"] if columns is None else [])
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise ValueError(f"invalid results file {path!r}: missing columns {missing}")
    df = df.sort_values("sample", kind="stable").reset_index(drop=True)
    if columns is None and len(df) != meta.get("n", len(df)):
        raise ValueError(f"invalid results {path!r}: {len(df)} of {meta.get('n')} samples (an interrupted distributed run? resume it with --resume)")
    df.attrs.update(meta)
    return df


def read_histories(path, samples: Iterable[int] | None = None) -> pd.DataFrame:
    """Read a histories dataset (folder of parquet parts), optionally for some samples."""
    import pyarrow.dataset as ds

    path = os.fspath(path)
    if not os.path.isdir(path):
        raise ValueError(f"invalid histories path {path!r}: no such directory")
    d = ds.dataset(path, format="parquet")
    flt = None if samples is None else ds.field("sample").isin(list(int(s) for s in samples))
    return d.to_table(filter=flt).to_pandas().sort_values(["sample", "t_s"], kind="stable").reset_index(drop=True)
