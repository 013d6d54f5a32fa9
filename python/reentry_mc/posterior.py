"""Posterior files: the weights of a study's epistemic points after a calibration against
past flights (``reentry-mc calibrate``; docs/flights.md, "Calibrating the unknowns").

A posterior file is one parquet file: one row per epistemic point of the study
(``epistemic_point``, one column per epistemic axis with the point's value or alternative,
``log_likelihood``, ``prior``, ``posterior``, ``in_credible_set``) and, as JSON under the
schema metadata key :data:`METADATA_KEY`, the calibration: its method, the study it
belongs to (its identity), the flights used, the effective number of points and each
epistemic parameter's posterior. It is written through :mod:`reentry_mc.results` (never
over an existing file without ``force``, never over an input, temporary name renamed when
complete).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from typing import Any

import pandas as pd

from .errors import ResultsFileError

__all__ = ["METADATA_KEY", "COLUMNS", "write_posterior", "read_posterior", "is_posterior"]

#: Schema metadata key of a posterior file's calibration (JSON).
METADATA_KEY = b"reentry_mc_posterior"
#: The columns of every posterior file (with one column per epistemic axis after the first).
COLUMNS = ("epistemic_point", "log_likelihood", "prior", "posterior", "in_credible_set")


def write_posterior(
    frame: pd.DataFrame,
    meta: Mapping[str, Any],
    path,
    *,
    force: bool = False,
    inputs: Iterable[str | os.PathLike[str] | None] = (),
) -> str:
    """Write a posterior frame and its calibration metadata to ``path`` (parquet); returns
    the path. Refuses (:class:`~reentry_mc.errors.OutputError`) an existing file without
    ``force`` and any of ``inputs``, before writing anything."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .results import Output, atomic_path, check_outputs

    path = os.fspath(path)
    check_outputs([Output(path, "out")], force=force, inputs=inputs)
    plain = frame.copy()
    plain.attrs = {}
    table = pa.Table.from_pandas(plain.reset_index(drop=True), preserve_index=False)
    md = dict(table.schema.metadata or {})
    md[METADATA_KEY] = json.dumps(meta, default=_json_default).encode()
    with atomic_path(path) as tmp:
        pq.write_table(table.replace_schema_metadata(md), tmp)
    return path


def _json_default(x: Any) -> Any:
    import numpy as np

    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON: {type(x).__name__}")


def is_posterior(path) -> bool:
    """Whether ``path`` is a parquet file with a calibration's metadata."""
    import pyarrow.parquet as pq

    try:
        md = pq.read_schema(os.fspath(path)).metadata or {}
    except (OSError, ValueError):
        return False
    return METADATA_KEY in md


def read_posterior(path) -> pd.DataFrame:
    """Read a posterior file: its rows, with the calibration in ``attrs`` (the metadata of
    :func:`write_posterior`). :class:`~reentry_mc.errors.ResultsFileError` for a file that
    does not exist, is not parquet or is not a posterior file."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = os.fspath(path)
    if not os.path.exists(path):
        raise ResultsFileError(f"invalid posterior file {path!r}: no such file", path=path, reason="missing")
    try:
        table = pq.read_table(path)
    except (pa.ArrowInvalid, OSError) as e:
        raise ResultsFileError(
            f"invalid posterior file {path!r}: not a parquet file ({e})", path=path, reason="not_parquet"
        ) from None
    md = table.schema.metadata or {}
    if METADATA_KEY not in md:
        raise ResultsFileError(
            f"invalid posterior file {path!r}: no calibration metadata (not written by reentry-mc calibrate)",
            path=path,
            reason="no_metadata",
        )
    df = table.to_pandas()
    missing = [c for c in COLUMNS if c not in df.columns]
    if missing:
        raise ResultsFileError(
            f"invalid posterior file {path!r}: missing columns {missing}", path=path, reason="columns"
        )
    df.attrs.update(json.loads(md[METADATA_KEY]))
    df.attrs["path"] = path
    return df
