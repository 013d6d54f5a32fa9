"""The outputs of a run, separate from its execution: what a driver writes its chunks to.

:class:`RunFiles` is a local run's outputs: one parquet results file and, with histories,
a histories dataset folder. It checks them (:func:`reentry_mc.results.check_outputs`)
before anything is computed, opens them once the run's metadata is known (the nominal case
is computed while the core runs the first chunk), streams the chunks in sample order and
publishes every file under its final name when the run completes
(:class:`~reentry_mc.results.ResultsWriter`, :class:`~reentry_mc.results.HistoriesWriter`:
temporary name, rename). A run that replaces a file with ``force`` and keeps no histories
removes the histories folder of the run it replaced once it completed.

:class:`StudyFiles` is a study's dataset folder written locally: one partition per block of
each point (:func:`reentry_mc.results.write_study_partition`) in a temporary folder and
``_common_metadata``, renamed when complete. A run on Dask writes its partitions on the
workers (:mod:`reentry_mc.distributed`).
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import pandas as pd

from .results import (
    HistoriesWriter,
    Output,
    ResultsWriter,
    atomic_path,
    check_outputs,
    metadata_json,
    write_common_metadata,
    write_study_partition,
)

__all__ = ["RunFiles", "StudyFiles"]


class RunFiles:
    """The files of a local run: ``out`` (a parquet file, or None) and the histories folder
    ``hist_dir`` (or None), checked at construction. Use as a context manager; call
    :meth:`open` with the metadata before the first :meth:`write`."""

    def __init__(
        self,
        out: str | os.PathLike[str] | None,
        hist_dir: str | os.PathLike[str] | None,
        *,
        force: bool = False,
        inputs: Iterable[str | os.PathLike[str] | None] = (),
    ):
        self.out = None if out is None else os.fspath(out)
        self.hist_dir = None if hist_dir is None else os.fspath(hist_dir)
        check_outputs(
            [
                None if self.out is None else Output(self.out, "out"),
                None if self.hist_dir is None else Output(self.hist_dir, "histories_out", folder=True),
            ],
            force=force,
            inputs=inputs,
        )
        self._stale = None
        old = None if self.out is None else self.out + ".histories"
        if (
            old is not None
            and force
            and self.hist_dir is None
            and os.path.isdir(old)
            and all(x.startswith("part-") for x in os.listdir(old))
        ):
            self._stale = old  # the histories of the run this one replaces
        self._stack = contextlib.ExitStack()
        self._writer: ResultsWriter | None = None
        self._hwriter: HistoriesWriter | None = None

    def __enter__(self) -> RunFiles:
        return self

    def open(self, meta: Mapping[str, Any], *, final_metadata: bool = False) -> None:
        """Open the outputs (under temporary names) for a run of metadata ``meta``;
        ``final_metadata``: the metadata is set again at the end (:meth:`set_metadata`)."""
        if self.out is not None:
            self._writer = self._stack.enter_context(ResultsWriter(self.out, meta, final_metadata=final_metadata))
        if self.hist_dir is not None:
            self._hwriter = self._stack.enter_context(HistoriesWriter(self.hist_dir))

    def write(self, start: int, frame: pd.DataFrame, histories: Sequence | None = None) -> None:
        """The rows of the chunk that starts at sample ``start`` and its histories."""
        if self._hwriter is not None:
            self._hwriter.write(start, histories or [])
        if self._writer is not None:
            self._writer.write(frame)

    def set_metadata(self, meta: Mapping[str, Any]) -> None:
        """The final metadata of a run opened with ``final_metadata=True``."""
        if self._writer is not None:
            self._writer.set_metadata(meta)

    def __exit__(self, exc_type, exc, tb) -> None:
        self._stack.__exit__(exc_type, exc, tb)
        if exc_type is None and self._stale is not None:
            shutil.rmtree(self._stale, ignore_errors=True)


class StudyFiles:
    """A study's dataset folder ``out`` written locally (None: nothing written), as a context
    manager: partitions go to a temporary folder renamed to ``out`` when the block completes.
    The caller checks ``out`` first (:func:`reentry_mc.results.check_outputs`)."""

    def __init__(self, out: str | os.PathLike[str] | None):
        self.out = None if out is None else os.fspath(out)
        self._ctx = None if self.out is None else atomic_path(self.out, folder=True)
        self._tmp: str | None = None

    def __enter__(self) -> StudyFiles:
        if self._ctx is not None:
            self._tmp = self._ctx.__enter__()
        return self

    def write(self, design_point: int, epistemic_point: int, start: int, frame: pd.DataFrame, meta) -> None:
        """One partition: samples ``start, ...`` of a point, with the point's metadata ``meta``
        (a callable returning it is called only when there is a file to write)."""
        if self._tmp is not None:
            m = meta() if callable(meta) else meta
            write_study_partition(self._tmp, design_point, epistemic_point, start, frame, metadata_json(m))

    def finish(self, meta: Mapping[str, Any]) -> None:
        """The dataset's ``_common_metadata``."""
        if self._tmp is not None:
            write_common_metadata(self._tmp, metadata_json(meta))

    def __exit__(self, exc_type, exc, tb) -> bool:
        if self._ctx is None:
            return False
        return bool(self._ctx.__exit__(exc_type, exc, tb))
