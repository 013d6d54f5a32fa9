"""The exceptions of reentry-mc: one family, one class per kind of failure.

Every error the package raises for bad input is a :class:`ReentryError`, itself a
``ValueError`` (so ``except ValueError`` keeps working). The core's error kinds are
mapped variant by variant in the binding (``crates/reentry_py/src/errors.rs``):

- :class:`InvalidParameterError`: a value outside its allowed range (``field``, ``value``,
  ``allowed``);
- :class:`ConfigError`: a configuration document (vehicle, dispersions, limits file) that
  does not parse or names an unknown key (``what``, ``key``, ``line``, ``reason``; ``path``
  when it came from a file);
- :class:`TableError`: a malformed data table (``table``, ``reason``);

and the Python layers add:

- :class:`OutputError`: an output that may not be written (it exists and ``force`` is not
  set, it is one of the command's own inputs, its folder does not exist, ...): ``path``,
  ``reason`` (one of :data:`OUTPUT_REASONS`), ``option`` (the API argument that names it);
- :class:`ResultsFileError`: a results file or dataset that cannot be read as one
  (``path``, ``reason``);
- :class:`ReplayMismatchError`: replayed samples whose reruns differ from their rows in the
  results file (``sample``, ``samples``, ``columns``, ``differences``).

Messages name the field and the allowed range in the API's terms (``force=True``); the
command line rewrites them in its own terms (``--force``) from these attributes.
"""

from __future__ import annotations

import errno
import os

from ._core import ConfigError, InvalidParameterError, ReentryError, TableError

__all__ = [
    "ReentryError",
    "InvalidParameterError",
    "ConfigError",
    "TableError",
    "OutputError",
    "ResultsFileError",
    "ReplayMismatchError",
    "invalid",
    "config_error",
    "with_path",
    "plain_os_error",
    "OUTPUT_REASONS",
]

#: Why an output may not be written (``OutputError.reason``).
OUTPUT_REASONS = (
    "exists",
    "is_input",
    "duplicate",
    "inside_input",
    "no_folder",
    "is_folder",
    "is_file",
    "write_failed",
    "other_run",
)


class OutputError(ReentryError):
    """An output that may not (or could not) be written; nothing was replaced."""

    path: str

    def __init__(self, message: str, *, path: str, reason: str, option: str = "out"):
        super().__init__(message)
        self.path = path
        self.reason = reason
        self.option = option


class ResultsFileError(ReentryError):
    """A results file (or dataset folder) that cannot be read as one."""

    path: str

    def __init__(self, message: str, *, path: str, reason: str = ""):
        super().__init__(message)
        self.path = path
        self.reason = reason


class ReplayMismatchError(ReentryError):
    """Replayed samples whose reruns are not bit for bit their rows in the results file:
    ``sample`` the first of them, ``samples`` all, ``columns`` the columns that differ and
    ``differences`` the largest relative difference of each (column -> float)."""

    path: str

    def __init__(
        self,
        message: str,
        *,
        path: str,
        sample: int,
        columns: list[str],
        samples: list[int] | None = None,
        differences: dict[str, float] | None = None,
    ):
        super().__init__(message)
        self.path = path
        self.sample = sample
        self.columns = list(columns)
        self.samples = [sample] if samples is None else list(samples)
        self.differences = dict(differences or {})


def invalid(field: str, value, allowed: str) -> InvalidParameterError:
    """An :class:`InvalidParameterError` with the package's message form."""
    e = InvalidParameterError(f"invalid {field}: {value} (allowed: {allowed})")
    e.field, e.value, e.allowed = field, str(value), allowed
    return e


def config_error(
    what: str, reason: str, *, key: str | None = None, line: int | None = None, path: str | None = None
) -> ConfigError:
    """A :class:`ConfigError` naming the file, the key and the line where known."""
    where = ": ".join(x for x in (path, key if line is None or key is None else f"{key} (line {line})") if x)
    if key is None and line is not None:
        where = f"{where}: line {line}" if where else f"line {line}"
    e = ConfigError(f"{where}: {reason}" if where else f"invalid {what}: {reason}")
    e.what, e.key, e.line, e.reason = what, key, line, reason
    e.path = path
    return e


_PLAIN = {
    errno.ENOENT: "no such file or directory",
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.EISDIR: "is a directory",
    errno.ENOTDIR: "a part of the path is not a directory",
    errno.ENOSPC: "no space left on the device",
    errno.EROFS: "the file system is read-only",
    errno.EEXIST: "already exists",
    errno.ENAMETOOLONG: "the name is too long",
    errno.EDQUOT: "disk quota exceeded",
}


def with_path(e: ReentryError, path: str | os.PathLike[str]) -> ReentryError:
    """The same error (same class and attributes) with its message prefixed by the file ``path``."""
    path = os.fspath(path)
    msg = str(e)
    if not msg.startswith(path + ":"):
        e.args = (f"{path}: {msg}",)
    e.path = path
    return e


def plain_os_error(e: OSError, path: str | os.PathLike[str] | None = None) -> str:
    """An OSError in plain words, naming ``path`` (the user's file, not a temporary one)."""
    words = _PLAIN.get(e.errno or -1, e.strerror or str(e))
    target = os.fspath(path) if path is not None else e.filename
    return f"{target}: {words}" if target else words
