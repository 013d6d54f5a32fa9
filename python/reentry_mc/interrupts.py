"""Stop requests from signals, kept until a loop can act on them.

The command line turns SIGINT, SIGTERM and SIGHUP into an exception raised in the main
thread (:class:`Stopped`, a ``KeyboardInterrupt``), so that a run ends as Ctrl-C ends it:
its outputs' temporary files are removed on the way out and nothing partial is left.
Python raises a signal handler's exception at whatever bytecode the main thread runs
next. When that is inside a finalizer (a ``__del__`` method or a weakref callback, which
pandas and pyarrow run at arbitrary points), Python prints "Exception ignored in ..." and
drops the exception, and the run would go on to its end. So the handler also records the
request (:func:`request`), and the long loops (a run's chunk loop, the distributed
runner's) call :func:`raise_if_requested` at each chunk boundary: a run stops at the
next chunk whichever way the signal fell.

A process that never calls :func:`request` (the Python API with Python's own handlers)
is unaffected.
"""

from __future__ import annotations

__all__ = ["Stopped", "request", "raise_if_requested", "clear", "requested"]

_requested: int | None = None


class Stopped(KeyboardInterrupt):
    """A stop requested by signal ``signum``."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def request(signum: int) -> None:
    """Record a stop requested by signal ``signum`` (the first one is kept)."""
    global _requested
    if _requested is None:
        _requested = int(signum)


def requested() -> int | None:
    """The signal of the recorded request, None if there is none."""
    return _requested


def raise_if_requested() -> None:
    """Raise :class:`Stopped` if a stop was requested (and not yet cleared)."""
    if _requested is not None:
        raise Stopped(_requested)


def clear() -> None:
    """Forget the request (the command line, once it has stopped)."""
    global _requested
    _requested = None
