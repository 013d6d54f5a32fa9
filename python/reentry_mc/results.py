"""The results layer: every file the project writes, and the rules they follow.

Schema and metadata of a results file (one row per sample), its writers (a streamed
parquet file, a partition of a dataset folder, a histories dataset) and readers, and
the generic writers of every other output (reports, tables, CSVs, figures, TOML files).

The rules, for every output of the command line and the API:

1. an existing file (or folder) is never replaced unless ``force`` is set (``--force``);
2. nothing is ever written onto one of the command's own inputs, even with ``force``:
   paths are compared resolved (symbolic links followed) and by device and inode (hard
   links), and nothing is written inside an input folder (a dataset);
3. an output is written under a temporary name in its target folder
   (``.partial-<random>``) and renamed when complete, so no reader ever sees half a
   file; on any error or interruption the temporary file is removed;
4. errors name the user's target file, in plain words (never the temporary name, never
   ``[Errno 21]``).

:func:`check_outputs` applies rules 1-2 to all the outputs of a command before anything
is computed; :func:`atomic_path` applies rule 3 (and 4) to each while it is written.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import sys
import tempfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from . import _core
from .errors import OutputError, ResultsFileError, plain_os_error
from .frozen import RunMetadata, freeze
from .machine import platform_info

__all__ = [
    "METADATA_KEY",
    "FORMAT_VERSION",
    "ROW_GROUP_ROWS",
    "INPUT_COLUMNS",
    "OUTPUT_COLUMNS",
    "OUTPUT_COLUMN_DOCS",
    "HISTORY_COLUMNS",
    "PARACHUTE_INPUT_COLUMNS",
    "PARACHUTE_COLUMNS",
    "PARACHUTE_COLUMN_DOCS",
    "LINE_STRETCH_COLUMNS",
    "has_parachute",
    "result_columns",
    "Output",
    "check_outputs",
    "atomic_path",
    "write_text",
    "write_figure",
    "write_frame",
    "results_frame",
    "empty_frame",
    "arrow_schema",
    "run_metadata",
    "attach_metadata",
    "ResultsWriter",
    "write_partition",
    "write_common_metadata",
    "partition_name",
    "HistoriesWriter",
    "histories_frame",
    "read_metadata",
    "read_results",
    "read_histories",
    "check_integrity",
    "read_parquet_checked",
    "WRITE_OPTIONS",
    "metadata_json",
    "REPLAYS_SUFFIX",
    "REPLAY_INDEX",
    "replays_path",
    "results_identity",
    "replay_file_stem",
    "write_replay_history",
    "read_replay_info",
    "replay_files",
    "read_replays",
    "write_replay_index",
    "STUDY_KEY",
    "STUDY_COLUMNS",
    "is_study",
    "study_rows",
    "study_schema",
    "study_partition_name",
    "write_study_partition",
]

#: Key of the package's JSON metadata in the parquet schema.
METADATA_KEY = b"reentry_mc"
#: Version of the file layout (2: the ``status_detail`` column, the fully resolved
#: dispersion specification and the nominal outcome in the metadata; 3: the parachute's
#: columns for a vehicle with a ``[parachute]``, and the ``until`` stop rule of a run
#: that stopped by it; 4: the state at line stretch and the deployment trigger in the
#: metadata). Files of formats 1 to 3 still read.
FORMAT_VERSION = 4
#: Rows per parquet row group (fixed, so the file's bytes do not depend on the chunk size).
ROW_GROUP_ROWS = 16384
#: Every parquet file the package writes carries a CRC-32 checksum of each data page (the
#: parquet format's page checksum), and every reader verifies them: a damaged file (bytes
#: overwritten, a truncated copy) is refused as a :class:`ResultsFileError`, whichever of
#: its columns a command reads. Files written before carry none and still read (their pages
#: are then checked only by decoding them).
WRITE_OPTIONS: dict[str, Any] = {"write_page_checksum": True}
#: Prefix of every temporary output (rule 3).
PARTIAL_PREFIX = ".partial-"

#: The dispersed input columns of every results file (parameter units), in sampling order
#: (the dispersion parameters of the core that every vehicle has).
INPUT_COLUMNS: list[str] = [p["name"] for p in _core.parameters() if p.get("requires") is None]
#: The parachute's input columns (the core's ``parachute_*`` dispersion parameters): in a
#: results file only when the run's vehicle has a ``[parachute]``, after :data:`INPUT_COLUMNS`.
PARACHUTE_INPUT_COLUMNS: list[str] = [p["name"] for p in _core.parameters() if p.get("requires") == "parachute"]
#: Output columns (after ``sample`` and the inputs) with their units, in file order. Their
#: accuracy at a vehicle's default steps differs: the deployment state within about 2e-3
#: deg/s, the peaks (``p_peak_maxq_dps`` 1.7 deg/s, ``alpha_dev_peak_deg`` 0.7 deg) and the
#: max-q node (``t_maxq_s`` 0.2 s, ``qbar_max_pa`` 31 Pa) much less: docs/convergence.md,
#: "Each column's accuracy at the default steps", measured for every column.
OUTPUT_COLUMNS: dict[str, str] = {
    "status": "ok or the reason the sample failed",
    "status_detail": "what failed and where (empty when ok)",
    "t_deploy_s": "s",
    "altitude_deploy_m": "m",
    "speed_deploy_m_s": "m/s",
    "mach_deploy": "-",
    "qbar_deploy_pa": "Pa",
    "p_deploy_dps": "deg/s",
    "q_deploy_dps": "deg/s",
    "r_deploy_dps": "deg/s",
    "omega_deploy_dps": "deg/s",
    "alpha_deploy_deg": "deg",
    "phi_deploy_deg": "deg",
    "theta_deploy_deg": "deg",
    "psi_deploy_deg": "deg",
    "phib_deploy_deg": "deg",
    "t_spin_stop_s": "s",
    "p_peak_maxq_dps": "deg/s",
    "r_peak_dps": "deg/s",
    "alpha_dev_peak_deg": "deg",
    "t_maxq_s": "s",
    "qbar_max_pa": "Pa",
    "t_subsonic_s": "s",
    "t_end_s": "s",
    # the state at line stretch, delay_s after the deployment trigger ([deployment]; the deployment's without a delay)
    "t_line_stretch_s": "s",
    "altitude_line_stretch_m": "m",
    "speed_line_stretch_m_s": "m/s",
    "mach_line_stretch": "-",
    "qbar_line_stretch_pa": "Pa",
    "p_line_stretch_dps": "deg/s",
    "q_line_stretch_dps": "deg/s",
    "r_line_stretch_dps": "deg/s",
    "omega_line_stretch_dps": "deg/s",
    "alpha_line_stretch_deg": "deg",
    "phib_line_stretch_deg": "deg",
}
#: What each output column holds (the column reference of docs/file_formats.md). Rates are
#: body rates of the paper's 7-state model in its non-rolling frame (p about the body axis;
#: q, r about the non-rolling transverse axes; docs/model.md section 1), or of the 6-DOF
#: model's body axes; angles are the Euler angles of the model's frame.
OUTPUT_COLUMN_DOCS: dict[str, str] = {
    "status": "`ok`, or why the sample failed: `euler_singularity`, `non_finite`, `not_deployed`, `invalid_input`",
    "status_detail": "what failed and where (for `invalid_input`: the input, its value and its allowed range); empty when ok",
    "t_deploy_s": "time of the deployment trigger (the pressure switch by default; docs/model.md section 2a), on the trajectory's clock; NaN for a failed sample",
    "altitude_deploy_m": "altitude at deployment",
    "speed_deploy_m_s": "speed relative to the air at deployment",
    "mach_deploy": "Mach number at deployment",
    "qbar_deploy_pa": "dynamic pressure at deployment",
    "p_deploy_dps": "roll (spin) rate about the body axis at deployment",
    "q_deploy_dps": "pitch rate at deployment (the 7-state model's non-rolling frame: a projection of the flat spin)",
    "r_deploy_dps": "yaw (flat-spin) rate at deployment; its sign is the separation side's",
    "omega_deploy_dps": "total angular rate sqrt(p^2 + q^2 + r^2) at deployment",
    "alpha_deploy_deg": "angle of attack at deployment, 90 deg + theta (90 deg: broadside)",
    "phi_deploy_deg": "Euler angle phi at deployment",
    "theta_deploy_deg": "Euler angle theta (pitch from broadside) at deployment",
    "psi_deploy_deg": "Euler angle psi (heading) at deployment, accumulated over the flight",
    "phib_deploy_deg": "body roll angle phi_b at deployment",
    "t_spin_stop_s": "first time the spin p reaches zero from its initial sign; NaN when it never does (or p0 = 0)",
    "p_peak_maxq_dps": "peak |p| in the max-q window (dynamic pressure at least 80 % of its peak)",
    "r_peak_dps": "peak |r| over the flight",
    "alpha_dev_peak_deg": "peak |alpha - 90 deg| once re-entry has started (dynamic pressure first at 10 % of its peak)",
    "t_maxq_s": "time of the maximum dynamic pressure (a trajectory node)",
    "qbar_max_pa": "maximum dynamic pressure",
    "t_subsonic_s": "time the flight becomes subsonic",
    "t_end_s": "time the attitude integration ended: the deployment trigger, or where the sample failed",
    "t_line_stretch_s": "time of line stretch: deployment plus the `[deployment]` delay_s (the deployment's without a delay)",
    "altitude_line_stretch_m": "altitude at line stretch",
    "speed_line_stretch_m_s": "speed at line stretch",
    "mach_line_stretch": "Mach number at line stretch",
    "qbar_line_stretch_pa": "dynamic pressure at line stretch",
    "p_line_stretch_dps": "roll rate at line stretch",
    "q_line_stretch_dps": "pitch rate at line stretch",
    "r_line_stretch_dps": "yaw rate at line stretch",
    "omega_line_stretch_dps": "total rate at line stretch",
    "alpha_line_stretch_deg": "angle of attack at line stretch",
    "phib_line_stretch_deg": "body roll angle at line stretch",
}
#: The output columns a file of format 4 added (the state at line stretch): not required of older files.
LINE_STRETCH_COLUMNS: list[str] = [c for c in OUTPUT_COLUMNS if "_line_stretch" in c]
#: The parachute's output columns with their units, after :data:`OUTPUT_COLUMNS`, only
#: when the run's vehicle has a ``[parachute]``: handbook estimates from the state at
#: deployment (:mod:`reentry_mc.parachute`, docs/parachute.md). NaN for a failed sample.
PARACHUTE_COLUMNS: dict[str, str] = {
    "opening_force_n": "N",
    "deceleration_g": "g",
    "fill_time_s": "s",
    "turns_fill_p": "turns",
    "turns_fill_q": "turns",
    "turns_fill_r": "turns",
    "parachute_mass_ratio": "-",
}
#: What each parachute column holds (docs/parachute.md gives the handbook's formulas).
PARACHUTE_COLUMN_DOCS: dict[str, str] = {
    "opening_force_n": "peak opening force F = C_D S q C_x X_1 (Knacke)",
    "deceleration_g": "the payload's deceleration F / (m g0), in standard gravities",
    "fill_time_s": "canopy fill time t_f = n D_0 / V (Knacke)",
    "turns_fill_p": "turns about body x (roll) during the fill, |p| t_f / 360 deg",
    "turns_fill_q": "turns about body y (pitch) during the fill, |q| t_f / 360 deg",
    "turns_fill_r": "turns about body z (yaw) during the fill, |r| t_f / 360 deg",
    "parachute_mass_ratio": "R_m = rho (C_D S)^1.5 / m, the abscissa of Knacke's X_1 curve",
}
#: Key of a study's own metadata (its axes and points) in the metadata of its dataset.
STUDY_KEY = "study"
#: The columns a study's dataset adds before every column of a run: the point's indices.
STUDY_COLUMNS = ["design_point", "epistemic_point"]
#: Output columns holding text.
TEXT_COLUMNS = ("status", "status_detail")
#: Columns of a histories dataset with their units.
HISTORY_COLUMNS = {
    "sample": "-",
    "t_s": "s",
    "p_dps": "deg/s",
    "q_dps": "deg/s",
    "r_dps": "deg/s",
    "phi_deg": "deg",
    "theta_deg": "deg",
    "psi_deg": "deg",
    "phib_deg": "deg",
    "alpha_deg": "deg",
}


# ====================================================================== output rules
@dataclass(frozen=True)
class Output:
    """One output of a command: its path, the API argument (or CLI option) that names it,
    and whether it is a folder (a dataset) rather than a file."""

    path: str
    option: str = "out"
    folder: bool = False


def _same_file(a: str, b: str) -> bool:
    """True when paths ``a`` and ``b`` are the same file: resolved, or by device and inode."""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        sa, sb = os.stat(a), os.stat(b)
    except OSError:
        return False
    return (sa.st_dev, sa.st_ino) == (sb.st_dev, sb.st_ino)


def _inside(path: str, folder: str) -> bool:
    p, f = os.path.realpath(path), os.path.realpath(folder)
    return os.path.isdir(f) and os.path.commonpath([p, f]) == f and p != f


def _out_error(path: str, option: str, reason: str, detail: str) -> OutputError:
    return OutputError(f"invalid {option}: {path!r} {detail}", path=path, reason=reason, option=option)


def check_outputs(
    outputs: Iterable[Output | None], *, force: bool = False, inputs: Iterable[str | os.PathLike[str] | None] = ()
) -> None:
    """Apply rules 1-2 to every output of a command before anything is computed.

    Raises :class:`OutputError` for an output that exists without ``force``, is (or lies
    inside) one of ``inputs``, is the same path as another output of the command, whose
    folder does not exist, or that is a folder where a file is written (or the reverse).
    """
    ins = [os.fspath(i) for i in inputs if i is not None]
    seen: list[Output] = []
    for o in outputs:
        if o is None:
            continue
        path = os.fspath(o.path)
        parent = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(parent):
            raise _out_error(path, o.option, "no_folder", f"cannot be written: the folder {parent!r} does not exist")
        for i in ins:
            if os.path.lexists(i) and (_same_file(path, i) or (os.path.lexists(path) and _same_file(i, path))):
                raise _out_error(
                    path,
                    o.option,
                    "is_input",
                    "is one of this command's inputs; it is never replaced, not even with force",
                )
            if _inside(path, i):
                raise _out_error(
                    path, o.option, "inside_input", f"lies inside the input folder {i!r}; choose a path outside it"
                )
        for s in seen:
            if _same_file(path, s.path) or os.path.abspath(path) == os.path.abspath(s.path):
                raise _out_error(
                    path, o.option, "duplicate", f"is also the output of {s.option}; give each output its own path"
                )
        if os.path.lexists(path):
            if o.folder and not os.path.isdir(path):
                raise _out_error(path, o.option, "is_file", "is a file; this output is a folder")
            if not o.folder and os.path.isdir(path):
                raise _out_error(path, o.option, "is_folder", "is a folder; this output is a file")
            if not force:
                raise _out_error(path, o.option, "exists", "exists (use force=True to replace it)")
        seen.append(Output(path, o.option, o.folder))


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def _publish(tmp: str, final: str, folder: bool) -> None:
    """Give a finished temporary output the usual mode under the umask (mkstemp makes
    0600, mkdtemp 0700) and rename it to its final name; a folder being replaced is moved
    aside first and removed once the new one is in place."""
    os.chmod(tmp, (0o777 if folder else 0o666) & ~_umask())
    if folder:
        for name in os.listdir(tmp):
            os.chmod(os.path.join(tmp, name), 0o666 & ~_umask())
        old = None
        if os.path.isdir(final):
            old = tempfile.mkdtemp(prefix=PARTIAL_PREFIX + "old-", dir=os.path.dirname(os.path.abspath(final)))
            os.rmdir(old)
            os.replace(final, old)
        os.replace(tmp, final)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, final)


def _remove(path: str) -> None:
    if os.path.isdir(path) and not os.path.islink(path):
        shutil.rmtree(path, ignore_errors=True)
    elif os.path.lexists(path):
        with contextlib.suppress(OSError):
            os.remove(path)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, folder: bool = False, option: str = "out") -> Iterator[str]:
    """Rule 3: yield a temporary path in ``path``'s folder; rename it to ``path`` when the
    block completes, remove it on any exception (``KeyboardInterrupt`` included).

    An ``OSError`` while writing becomes an :class:`OutputError` naming ``path`` in plain
    words. Call :func:`check_outputs` first: this function does not check rules 1-2.
    """
    final = os.fspath(path)
    parent = os.path.dirname(os.path.abspath(final))
    tmp = None
    try:
        if folder:
            tmp = tempfile.mkdtemp(prefix=PARTIAL_PREFIX, dir=parent)
        else:
            fd, tmp = tempfile.mkstemp(prefix=PARTIAL_PREFIX, suffix=os.path.splitext(final)[1], dir=parent)
            os.close(fd)
        yield tmp
        _publish(tmp, final, folder)
        tmp = None
    except OSError as e:
        raise OutputError(
            f"could not write {plain_os_error(e, final)}", path=final, reason="write_failed", option=option
        ) from None
    finally:
        if tmp is not None:
            _remove(tmp)


def write_text(path, text: str, *, option: str = "out") -> str:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with atomic_path(path, option=option) as tmp:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
    return os.fspath(path)


def write_figure(fig, path, *, option: str = "out", dpi: int = 110) -> str:
    """Save a matplotlib figure to ``path`` atomically (format from the extension) and close it."""
    import matplotlib.pyplot as plt

    fmt = os.path.splitext(os.fspath(path))[1].lstrip(".").lower() or "png"
    try:
        with atomic_path(path, option=option) as tmp:
            fig.savefig(tmp, dpi=dpi, format=fmt)
    finally:
        plt.close(fig)
    return os.fspath(path)


def write_frame(df: pd.DataFrame, path, *, option: str = "out", fmt: str | None = None) -> str:
    """Write a DataFrame atomically as ``fmt`` ("csv" or "parquet"; None: parquet for a
    ``.parquet``/``.pq`` extension, else CSV)."""
    if fmt is None:
        fmt = "parquet" if os.path.splitext(os.fspath(path))[1].lower() in (".parquet", ".pq") else "csv"
    with atomic_path(path, option=option) as tmp:
        if fmt == "parquet":
            t = df.copy()
            t.attrs = {}
            t.to_parquet(tmp, index=False, **WRITE_OPTIONS)
        else:
            df.to_csv(tmp, index=False)
    return os.fspath(path)


# ====================================================================== frames and schema
def has_parachute(meta: Mapping[str, Any] | None) -> bool:
    """Whether the run of this metadata had a vehicle with a ``[parachute]`` (its files
    then hold the parachute's columns)."""
    if not meta:
        return False
    return (meta.get("vehicle") or {}).get("parachute") is not None


def result_columns(parachute: bool = False) -> list[str]:
    """The columns of a results file, in file order (with the parachute's when ``parachute``)."""
    inputs = INPUT_COLUMNS + (PARACHUTE_INPUT_COLUMNS if parachute else [])
    return ["sample"] + inputs + list(OUTPUT_COLUMNS) + (list(PARACHUTE_COLUMNS) if parachute else [])


def results_frame(
    start: int, inputs: Mapping[str, np.ndarray], outcome: pd.DataFrame | Mapping[str, np.ndarray]
) -> pd.DataFrame:
    """The rows of samples ``start, start+1, ...``: index, inputs, outcome (the file's layout).

    ``outcome`` is a frame of the outcome columns or a mapping of them
    (:func:`reentry_mc.engine.outcome_columns`: the frame is then built once). The
    parachute's inputs are included when ``inputs`` has them (a vehicle with a
    ``[parachute]``); then ``outcome`` must hold the parachute's columns too.
    """
    parachute = all(k in inputs for k in PARACHUTE_INPUT_COLUMNS)
    want = list(OUTPUT_COLUMNS) + (list(PARACHUTE_COLUMNS) if parachute else [])
    n = len(outcome) if isinstance(outcome, pd.DataFrame) else len(outcome["status"])
    cols = {"sample": np.arange(start, start + n, dtype=np.int64)}
    cols.update(
        {
            k: np.asarray(inputs[k], dtype=np.float64)
            for k in INPUT_COLUMNS + (PARACHUTE_INPUT_COLUMNS if parachute else [])
        }
    )
    if isinstance(outcome, pd.DataFrame):
        return pd.concat([pd.DataFrame(cols), outcome.reset_index(drop=True)[want]], axis=1)
    return pd.DataFrame({**cols, **{k: outcome[k] for k in want}})


def empty_frame(parachute: bool = False) -> pd.DataFrame:
    """A results frame with no row and the full schema (with the parachute's columns when ``parachute``)."""
    names = list(OUTPUT_COLUMNS) + (list(PARACHUTE_COLUMNS) if parachute else [])
    outcome = pd.DataFrame({k: pd.Series([], dtype=str if k in TEXT_COLUMNS else np.float64) for k in names})
    return results_frame(
        0, {k: np.zeros(0) for k in INPUT_COLUMNS + (PARACHUTE_INPUT_COLUMNS if parachute else [])}, outcome
    )


def arrow_schema(meta: Mapping[str, Any] | None = None, *, parachute: bool | None = None) -> pa.Schema:
    """The arrow schema of a results file (with the package metadata when given); with the
    parachute's columns when ``parachute`` (default: when the metadata's vehicle has one)."""
    chute = has_parachute(meta) if parachute is None else bool(parachute)
    schema = pa.Table.from_pandas(empty_frame(chute), preserve_index=False).schema.remove_metadata()
    # text as arrow's string, whatever pandas' own string type maps to (large_string under pandas 3): a
    # file whose metadata is written at its end stores no arrow schema, and reads its text columns as
    # string; every results file then has this one schema
    for name in TEXT_COLUMNS:
        i = schema.get_field_index(name)
        schema = schema.set(i, schema.field(i).with_type(pa.string()))
    return schema if meta is None else schema.with_metadata({METADATA_KEY: metadata_json(meta).encode()})


def run_metadata(
    *,
    vehicle,
    spec,
    seed: int,
    n: int,
    block_size: int,
    dt_s: float,
    trajectory_dt_s: float,
    history_every: int | None,
    nominal: Mapping[str, Any] | None = None,
    model: str = "7state",
    wind: Mapping[str, Any] | None = None,
    scheme: str | None = None,
) -> dict[str, Any]:
    """The metadata of a run: everything needed to reproduce it (``block_size`` is the
    sampler's random-number block; ``model`` the equations of motion, ``wind`` the 6-DOF
    model's wind profile as :meth:`reentry_mc.wind.WindProfile.to_dict`, ``scheme`` the
    numerical scheme, None: the default), the nominal outcome
    (:func:`reentry_mc.simulation.nominal_outcome`) that the report shows, and the
    writer's platform (:func:`reentry_mc.machine.platform_info`: the rows do not depend on
    it; a replay that differs names what differs)."""
    chute = vehicle.has_section("parachute")
    return {
        "format": FORMAT_VERSION,
        "package": "reentry-mc",
        "version": _core.__version__,
        "seed": int(seed),
        "n": int(n),
        "block_size": int(block_size),
        "dt_s": float(dt_s),
        "trajectory_dt_s": float(trajectory_dt_s),
        "history_every": history_every,
        "vehicle": json.loads(vehicle.to_json()),
        "dispersions": spec.to_dict(),
        "dispersion_sources": spec.sources,
        "dispersion_base": spec.base,
        "input_columns": INPUT_COLUMNS + (PARACHUTE_INPUT_COLUMNS if chute else []),
        "design": "random",
        "units": {
            **{p["name"]: p["unit"] for p in _core.parameters() if chute or p.get("requires") is None},
            **OUTPUT_COLUMNS,
            **(PARACHUTE_COLUMNS if chute else {}),
        },
        "nominal": None if nominal is None else dict(nominal),
        "model": model,
        "wind": None if wind is None else dict(wind),
        "scheme": _core.scheme_names()[0] if scheme is None else scheme,
        "deployment": vehicle.deployment if hasattr(vehicle, "deployment") else None,
        "platform": platform_info(),
    }


def attach_metadata(df: pd.DataFrame, meta: Mapping[str, Any]) -> pd.DataFrame:
    """Put the run's metadata in ``df.attrs``, each entry read-only (:func:`reentry_mc.frozen.freeze`:
    pandas deep-copies ``attrs`` into every frame and Series made from ``df``, and a frozen
    entry's copy is itself) and the top level too: a run's key can be neither replaced nor
    deleted, a key of one's own can be added (:class:`reentry_mc.frozen.RunMetadata`); ``df``."""
    frozen = {k: freeze(v) for k, v in meta.items()}
    # past the attrs setter, which would make a plain dict of it (pandas 2 and 3)
    object.__setattr__(df, "_attrs", RunMetadata({**df.attrs, **frozen}, run_keys=frozen))
    return df


def metadata_json(meta: Mapping[str, Any]) -> str:
    """The metadata as stored (sorted keys; NaN kept as JSON ``NaN``)."""
    return json.dumps(meta, sort_keys=True)


def _table(frame: pd.DataFrame, schema: pa.Schema) -> pa.Table:
    return pa.Table.from_pandas(frame, schema=schema, preserve_index=False)


class ResultsWriter:
    """Stream results frames into one parquet file (rule 3: temporary name, renamed when
    the ``with`` block completes). Row groups hold :data:`ROW_GROUP_ROWS` rows whatever the
    frame sizes, so the file's bytes depend only on its rows and metadata. Leaving the block
    by an exception (an interruption included) removes the temporary file.

    ``final_metadata=True`` is for a run whose metadata is known only at its end (one that
    stops by a rule, ``until``): call :meth:`set_metadata` before the block completes; the
    package metadata is then written in the file's footer at close (the file stores no
    arrow schema, which its column types do not need: the readers see the same frame).
    """

    def __init__(self, path, meta: Mapping[str, Any], *, option: str = "out", final_metadata: bool = False):
        self.path = os.fspath(path)
        self._option = option
        self._schema = arrow_schema(meta)
        self._final = bool(final_metadata)
        self._stack = contextlib.ExitStack()
        self._writer: pq.ParquetWriter | None = None
        self._pending: list[pa.Table] = []
        self._rows = 0

    def set_metadata(self, meta: Mapping[str, Any]) -> None:
        """Replace the package metadata written at close (``final_metadata=True`` only)."""
        if not self._final or self._writer is None:
            raise RuntimeError("set_metadata needs a ResultsWriter(final_metadata=True) inside its with block")
        self._writer.add_key_value_metadata({METADATA_KEY: metadata_json(meta).encode()})

    def __enter__(self) -> ResultsWriter:
        with self._stack as stack:
            tmp = stack.enter_context(atomic_path(self.path, option=self._option))
            self._writer = pq.ParquetWriter(
                tmp, self._schema, compression="zstd", store_schema=not self._final, **WRITE_OPTIONS
            )
            stack.callback(self._writer.close)  # runs before the rename (or the removal)
            self._stack = stack.pop_all()
        return self

    def write(self, frame: pd.DataFrame) -> None:
        self._pending.append(_table(frame, self._schema))
        self._rows += len(frame)
        while self._rows >= ROW_GROUP_ROWS:
            self._flush(ROW_GROUP_ROWS)

    def _flush(self, rows: int) -> None:
        assert self._writer is not None
        t = pa.concat_tables(self._pending)
        head, rest = t.slice(0, rows), t.slice(rows)
        self._writer.write_table(head, row_group_size=rows)
        self._pending = [rest] if rest.num_rows else []
        self._rows = rest.num_rows

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None and self._rows:
            try:
                self._flush(self._rows)
            except BaseException:
                self._stack.__exit__(*sys.exc_info())  # removes the temporary file
                raise
        return bool(self._stack.__exit__(exc_type, exc, tb))


def partition_name(start: int) -> str:
    """File name of the dataset partition holding the block that starts at sample ``start``."""
    return f"part-{start:012d}.parquet"


def write_partition(out_dir: str, start: int, frame: pd.DataFrame, meta_json: str) -> str:
    """Write one partition of a dataset folder atomically (a Dask task's output)."""
    schema = arrow_schema(parachute=all(c in frame.columns for c in PARACHUTE_COLUMNS)).with_metadata(
        {METADATA_KEY: meta_json.encode()}
    )
    final = os.path.join(out_dir, partition_name(start))
    with atomic_path(final) as tmp:
        pq.write_table(
            _table(frame, schema), tmp, compression="zstd", row_group_size=max(1, len(frame)), **WRITE_OPTIONS
        )
    return final


def write_common_metadata(out_dir: str, meta_json: str) -> None:
    """The dataset's ``_common_metadata`` (schema and package metadata, for readers and resume)."""
    meta = json.loads(meta_json)
    chute = has_parachute(meta)
    schema = study_schema(parachute=chute) if is_study(meta) else arrow_schema(parachute=chute)
    with atomic_path(os.path.join(out_dir, "_common_metadata")) as tmp:
        pq.write_metadata(schema.with_metadata({METADATA_KEY: meta_json.encode()}), tmp)


def is_study(meta: Mapping[str, Any] | None) -> bool:
    """Whether a metadata is a study's (its dataset holds many points: :mod:`reentry_mc.study`)."""
    if not meta:
        return False
    return isinstance(meta.get(STUDY_KEY), Mapping)


def study_rows(meta: Mapping[str, Any]) -> int:
    """The rows of a complete study dataset: n samples at every point."""
    st = meta[STUDY_KEY]
    return int(st["n"]) * len(st["design_points"]) * len(st["epistemic_points"])


def study_schema(parachute: bool = False) -> pa.Schema:
    """The arrow schema of a study's dataset: the point's indices, then a run's columns."""
    run = arrow_schema(parachute=parachute)
    return pa.schema([pa.field(c, pa.int64()) for c in STUDY_COLUMNS] + list(run))


def study_partition_name(design_point: int, epistemic_point: int, start: int) -> str:
    """File name of a study partition: the point's samples from ``start`` on."""
    return f"part-d{int(design_point):05d}-e{int(epistemic_point):05d}-{int(start):012d}.parquet"


def write_study_partition(
    out_dir: str, design_point: int, epistemic_point: int, start: int, frame: pd.DataFrame, meta_json: str
) -> str:
    """Write one partition of a study's dataset atomically: samples ``start, ...`` of one point
    (``frame`` with the :data:`STUDY_COLUMNS`), with that point's metadata."""
    schema = study_schema(parachute=all(c in frame.columns for c in PARACHUTE_COLUMNS)).with_metadata(
        {METADATA_KEY: meta_json.encode()}
    )
    final = os.path.join(out_dir, study_partition_name(design_point, epistemic_point, start))
    with atomic_path(final) as tmp:
        pq.write_table(_table(frame, schema), tmp, compression="zstd", row_group_size=max(1, len(frame)))
    return final


def histories_frame(chunk_start: int, hist: Sequence) -> pd.DataFrame:
    """The histories dataset rows of ``(index in chunk, t_s, states (k, 7) in rad)`` tuples."""
    parts = []
    for i, t, y in hist:
        t = np.asarray(t)
        y = np.degrees(np.asarray(y))
        parts.append(
            pd.DataFrame(
                {
                    "sample": np.full(t.size, chunk_start + int(i), dtype=np.int64),
                    "t_s": t,
                    "p_dps": y[:, 0],
                    "q_dps": y[:, 1],
                    "r_dps": y[:, 2],
                    "phi_deg": y[:, 3],
                    "theta_deg": y[:, 4],
                    "psi_deg": y[:, 5],
                    "phib_deg": y[:, 6],
                    "alpha_deg": 90.0 + y[:, 4],
                }
            )
        )
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame({k: [] for k in HISTORY_COLUMNS})


class HistoriesWriter:
    """Stream decimated time histories into a parquet dataset folder (one part per chunk),
    written in a temporary folder renamed when complete."""

    def __init__(self, path, *, option: str = "histories_out"):
        self.path = os.fspath(path)
        self._ctx = atomic_path(self.path, folder=True, option=option)
        self._tmp: str | None = None

    def __enter__(self) -> HistoriesWriter:
        self._tmp = self._ctx.__enter__()
        return self

    def write(self, chunk_start: int, hist: Sequence) -> None:
        if not hist:
            return
        assert self._tmp is not None
        pq.write_table(
            pa.Table.from_pandas(histories_frame(chunk_start, hist), preserve_index=False),
            os.path.join(self._tmp, f"part-{chunk_start:012d}.parquet"),
            compression="zstd",
            **WRITE_OPTIONS,
        )

    def __exit__(self, exc_type, exc, tb) -> bool:
        return bool(self._ctx.__exit__(exc_type, exc, tb))


# ====================================================================== readers
def _damaged(path: str, what: str, e: BaseException) -> ResultsFileError:
    detail = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
    return ResultsFileError(
        f"invalid {what} {path!r}: damaged, its data does not read back ({detail}); rerun it or restore a copy",
        path=path,
        reason="damaged",
    )


def parquet_parts(path: str) -> list[str]:
    """The parquet files of a results file or dataset folder (a folder's parts, without
    its ``_common_metadata`` and the partial files of an interrupted write)."""
    if not os.path.isdir(path):
        return [path]
    return [
        os.path.join(path, name)
        for name in sorted(os.listdir(path))
        if name.endswith(".parquet") and not name.startswith((PARTIAL_PREFIX, "_", "."))
    ]


def check_integrity(path, *, what: str = "results file") -> None:
    """Read every page of every column of a parquet file (or of each part of a dataset
    folder) once, verifying the page checksums where the file has them
    (:data:`WRITE_OPTIONS`); a damaged file raises :class:`ResultsFileError` (reason
    ``"damaged"``). Row group by row group: memory stays that of one row group."""
    path = os.fspath(path)
    for part in parquet_parts(path):
        try:
            f = pq.ParquetFile(part, page_checksum_verification=True)
            for i in range(f.num_row_groups):
                f.read_row_group(i)
        except (OSError, pa.ArrowException, ValueError) as e:
            raise _damaged(path if part == path else part, what, e) from None


def read_parquet_checked(path, *, what: str = "results file", **kwargs: Any) -> pa.Table:
    """:func:`pyarrow.parquet.read_table` with the page checksums verified; a damaged file
    raises :class:`ResultsFileError`."""
    path = os.fspath(path)
    try:
        return pq.read_table(path, page_checksum_verification=True, **kwargs)
    except (KeyError, pa.ArrowInvalid) as e:
        if "checksum" not in str(e).lower() and "corrupt" not in str(e).lower():
            raise
        raise _damaged(path, what, e) from None
    except (OSError, pa.ArrowException) as e:
        raise _damaged(path, what, e) from None


def read_metadata(path) -> dict[str, Any]:
    """The package metadata of a results file or dataset folder; :class:`ResultsFileError` if absent."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise ResultsFileError(f"invalid results path {path!r}: no such file or directory", path=path, reason="missing")
    try:
        if os.path.isdir(path):
            import pyarrow.dataset as ds

            schema = ds.dataset(
                path, format="parquet", exclude_invalid_files=False, ignore_prefixes=[PARTIAL_PREFIX, "_", "."]
            ).schema
            common = os.path.join(path, "_common_metadata")
            if os.path.exists(common):
                schema = pq.read_schema(common)
        else:
            schema = pq.read_schema(path)
    except (pa.ArrowInvalid, OSError) as e:
        raise ResultsFileError(
            f"invalid results file {path!r}: not a parquet file or dataset ({e})", path=path, reason="not_parquet"
        ) from None
    md = schema.metadata or {}
    if METADATA_KEY not in md:
        raise ResultsFileError(
            f"invalid results file {path!r}: no reentry-mc metadata (not written by reentry-mc run)",
            path=path,
            reason="no_metadata",
        )
    return json.loads(md[METADATA_KEY])


def read_results(path, columns: Iterable[str] | None = None) -> pd.DataFrame:
    """Read a results file (or dataset folder) with its metadata in ``df.attrs``; checks the columns.

    Files of format 1 (before ``status_detail``) read with that column empty.
    """
    meta = read_metadata(path)
    path = os.fspath(path)
    want = None if columns is None else list(columns)
    if want is not None:
        check_integrity(path)  # the columns not read here must be whole too
    try:
        table = pq.read_table(
            path,
            columns=None if want is None else [c for c in want if c != "status_detail" or meta.get("format", 1) >= 2],
            page_checksum_verification=True,
        )
    except (pa.ArrowInvalid, KeyError) as e:
        raise ResultsFileError(f"invalid results file {path!r}: {e}", path=path, reason="columns") from None
    except (OSError, pa.ArrowException) as e:
        raise _damaged(path, "results file", e) from None
    df = table.to_pandas()
    if "status_detail" not in df.columns and (want is None or "status_detail" in want) and "status" in df.columns:
        df["status_detail"] = ""
    chute = PARACHUTE_INPUT_COLUMNS + list(PARACHUTE_COLUMNS) if has_parachute(meta) else []
    ins = list(meta.get("input_columns", INPUT_COLUMNS))  # the inputs of the file's own format
    outs = [
        c for c in OUTPUT_COLUMNS if c != "status" and (meta.get("format", 1) >= 4 or c not in LINE_STRETCH_COLUMNS)
    ]
    need = ["sample", "status"] + (ins + outs + chute if columns is None else [])
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise ResultsFileError(f"invalid results file {path!r}: missing columns {missing}", path=path, reason="columns")
    study = is_study(meta)
    order = [c for c in STUDY_COLUMNS if c in df.columns] + ["sample"] if study else ["sample"]
    df = df.sort_values(order, kind="stable").reset_index(drop=True)
    expected = study_rows(meta) if study else meta.get("n", len(df))
    if columns is None and len(df) != expected:
        raise ResultsFileError(
            f"invalid results {path!r}: {len(df)} of {expected} samples (an interrupted distributed run? "
            f"resume it with --resume)",
            path=path,
            reason="incomplete",
        )
    return attach_metadata(df, meta)


def read_histories(path, samples: Iterable[int] | None = None) -> pd.DataFrame:
    """Read a histories dataset (folder of parquet parts), optionally for some samples."""
    import pyarrow.dataset as ds

    path = os.fspath(path)
    if not os.path.isdir(path):
        raise ResultsFileError(f"invalid histories path {path!r}: no such directory", path=path, reason="missing")
    d = ds.dataset(path, format="parquet")
    flt = None if samples is None else ds.field("sample").isin([int(s) for s in samples])
    scan = ds.ParquetFragmentScanOptions(page_checksum_verification=True)
    try:
        table = d.to_table(filter=flt, fragment_scan_options=scan)
    except (OSError, pa.ArrowException) as e:
        raise _damaged(path, "histories folder", e) from None
    return table.to_pandas().sort_values(["sample", "t_s"], kind="stable").reset_index(drop=True)


def column_units(meta: Mapping[str, Any]) -> dict[str, str]:
    """Units of every column, as stored in the metadata (``units``)."""
    return dict(meta.get("units", {}))


# ====================================================================== replays of single samples
#: Suffix of the folder where ``reentry-mc replay`` writes the replayed samples of a
#: results file (``runs.parquet`` -> ``runs.parquet.replays/``); the report reads it.
REPLAYS_SUFFIX = ".replays"
#: Key of a replay's JSON metadata in its history file's parquet schema.
REPLAY_METADATA_KEY = b"reentry_mc_replay"
#: File name of the index of a replays folder (rebuilt from the sample files after every
#: replay: it holds nothing the sample files do not).
REPLAY_INDEX = "index.parquet"


def replays_path(results_path) -> str:
    """The replays folder of a results file (or dataset folder): ``<results>.replays``."""
    return os.fspath(results_path).rstrip("/\\") + REPLAYS_SUFFIX


def results_identity(meta: Mapping[str, Any]) -> str:
    """A short fingerprint of a run's metadata (SHA-256 of :func:`metadata_json`): replays
    carry it, so that the replays of another run (a results file replaced since) are
    recognised as such."""
    import hashlib

    return hashlib.sha256(metadata_json(meta).encode()).hexdigest()[:16]


def replay_file_stem(sample: int) -> str:
    """File name stem of a replayed sample: ``sample-000000001234``."""
    return f"sample-{int(sample):012d}"


def write_replay_history(path, history: pd.DataFrame, info: Mapping[str, Any], *, option: str = "out") -> str:
    """Write one replayed sample's full history atomically (parquet) with its replay
    metadata (``info``: the sample, the results file's identity, the rerun row, ...)."""
    table = pa.Table.from_pandas(history.reset_index(drop=True), preserve_index=False)
    table = table.replace_schema_metadata({REPLAY_METADATA_KEY: json.dumps(dict(info), sort_keys=True).encode()})
    with atomic_path(path, option=option) as tmp:
        pq.write_table(table, tmp, compression="zstd", **WRITE_OPTIONS)
    return os.fspath(path)


def read_replay_info(path) -> dict[str, Any] | None:
    """The replay metadata of a replayed sample's history file (None if it is not one)."""
    try:
        md = pq.read_schema(os.fspath(path)).metadata or {}
    except (pa.ArrowInvalid, OSError):
        return None
    raw = md.get(REPLAY_METADATA_KEY)
    return None if raw is None else json.loads(raw)


def replay_files(folder) -> dict[int, str]:
    """The replayed samples' history files of a replays folder: ``{sample: path}``."""
    folder = os.fspath(folder)
    out: dict[int, str] = {}
    if not os.path.isdir(folder):
        return out
    for name in sorted(os.listdir(folder)):
        if name.startswith("sample-") and name.endswith(".parquet") and name[7:-8].isdigit():
            out[int(name[7:-8])] = os.path.join(folder, name)
    return out


def read_replays(folder, identity: str | None = None) -> tuple[pd.DataFrame, dict[int, pd.DataFrame], list[int]]:
    """The replays of a folder: ``(index, histories, stale)``.

    ``index``: one row per replayed sample (``sample``, ``selected_by``, ``rank``, the rerun
    row's columns, ``history_file``, ``plot_file``), in the order they were selected;
    ``histories``: ``{sample: full history}``; ``stale``: the samples whose replay belongs
    to another run (its results identity differs from ``identity``), left out of both.
    """
    rows, hist, stale = [], {}, []
    for s, path in replay_files(folder).items():
        info = read_replay_info(path)
        if info is None:
            continue
        if identity is not None and info.get("results_identity") != identity:
            stale.append(s)
            continue
        rows.append(
            {
                "sample": s,
                "selected_by": info.get("selected_by", ""),
                "rank": info.get("rank"),
                "order": info.get("order", s),
                **{k: v for k, v in (info.get("row") or {}).items() if k != "sample"},
                "history_file": os.path.basename(path),
                "plot_file": info.get("plot_file"),
            }
        )
        hist[s] = read_parquet_checked(path, what="replayed history").to_pandas()
    index = pd.DataFrame(rows)
    if len(index):
        index = index.sort_values(["order", "sample"], kind="stable").drop(columns=["order"]).reset_index(drop=True)
    return index, hist, stale


def write_replay_index(folder, identity: str) -> str:
    """Rebuild the folder's :data:`REPLAY_INDEX` from its sample files (atomically)."""
    index, _, _ = read_replays(folder, identity)
    path = os.path.join(os.fspath(folder), REPLAY_INDEX)
    with atomic_path(path) as tmp:
        t = pa.Table.from_pandas(index, preserve_index=False)
        pq.write_table(
            t.replace_schema_metadata({REPLAY_METADATA_KEY: json.dumps({"results_identity": identity}).encode()}),
            tmp,
            **WRITE_OPTIONS,
        )
    return path
