"""Observers of a run's chunks: the stop rule and the progress bar.

A driver hands every chunk (or Dask block) of a run to its observers in sample order.
:class:`StopObserver` feeds a stop rule's values (:class:`reentry_mc.stats.stopping.StopTracker`)
and checks the rule at every multiple of ``check_every`` samples and at ``max_n``, cutting
a chunk that spans a look; :meth:`StopObserver.observe` says where the run stops (the rows
up to there are those of a fixed-n run of that size). :class:`Progress` is the progress bar
(tqdm on stderr, or nothing); the stop observer shows its current bound on it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["StopObserver", "Progress"]


class Progress:
    """A progress bar over ``total`` samples (``enabled=False``: nothing), as a context manager."""

    def __init__(self, enabled: bool, total: int, desc: str, *, initial: int = 0, leave: bool = True):
        self._bar = None
        if enabled:
            from tqdm import tqdm

            self._bar = tqdm(total=total, initial=initial, unit="sample", desc=desc, leave=leave, dynamic_ncols=True)

    def __enter__(self) -> Progress:
        return self

    def update(self, samples: int) -> None:
        if self._bar is not None:
            self._bar.update(samples)

    def note(self, text: str) -> None:
        """Text after the bar (a stop rule's current bound)."""
        if self._bar is not None:
            self._bar.set_postfix_str(text, refresh=True)

    def finish(self, total: int) -> None:
        """The run ended at ``total`` samples (a stop rule's stop)."""
        if self._bar is not None:
            self._bar.total = total
            self._bar.refresh()

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.close()


class StopObserver:
    """A stop ``rule`` (:class:`reentry_mc.stats.stopping.StopRule`) watching a run of at
    most ``max_n`` samples from sample 0, checked every ``check_every`` samples."""

    def __init__(self, rule, max_n: int, check_every: int, progress: Progress | None = None):
        from .stats.stopping import StopTracker

        self.rule = rule
        self.max_n = int(max_n)
        self.check_every = int(check_every)
        self.progress = progress
        self.tracker = StopTracker(rule, max_n=self.max_n, check_every=self.check_every)
        self.n = 0
        self.stopped_at: int | None = None
        self.reason: str | None = None

    def observe(self, start: int, values) -> bool:
        """Take the rule's values of samples ``start, start + 1, ...`` (the next ones in
        order); True once the rule holds at a look, or at ``max_n`` (:attr:`stopped_at`)."""
        from .stats.stopping import REASONS

        if self.stopped_at is not None:
            return True
        if start != self.n:
            raise ValueError(f"chunks out of order: samples from {start}, expected {self.n}")
        vals = np.asarray(values)
        end = start + len(vals)
        i = start
        while i < end:
            j = min(end, (i // self.check_every + 1) * self.check_every)
            self.tracker.add(vals[i - start : j - start])
            i = self.n = j
            if j % self.check_every == 0 or j == self.max_n:
                check = self.tracker.check()
                if self.progress is not None:
                    self.progress.note(self.rule.describe(check))
                if check.met or j == self.max_n:
                    self.stopped_at, self.reason = j, REASONS[0 if check.met else 1]
                    return True
        return False

    def metadata(self) -> dict[str, Any]:
        """What the results record of the rule once it stopped the run."""
        assert self.stopped_at is not None and self.reason is not None
        return self.tracker.metadata(
            max_n=self.max_n, stopped_at=self.stopped_at, reason=self.reason, check_every=self.check_every
        )
