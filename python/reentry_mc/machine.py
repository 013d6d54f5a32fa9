"""The machine a results file was written on, and what differs from this one.

A results file's metadata records its writer's platform (:func:`platform_info`, under
``"platform"``): the CPU model and feature flags (``/proc/cpuinfo`` where it exists,
:mod:`platform` otherwise), the C library (``platform.libc_ver()``), the operating system,
the Python and NumPy versions, the CPU features NumPy dispatches on, and the core's Rust
target triple and compiler. The rows do not depend on any of it (the core computes every
elementary function itself: ``docs/distributed.md``, "Reproducibility"); a replay names
what differs (:func:`platform_differences`) when a rerun does not reproduce a file's rows,
e.g. one written by another version on another machine.
"""

from __future__ import annotations

import os
import platform
from collections.abc import Mapping
from typing import Any

import numpy as np

from . import _core

__all__ = ["platform_info", "platform_differences", "cpu_info"]

#: Where Linux describes the CPU.
CPUINFO = "/proc/cpuinfo"
#: How many differing CPU flags a message lists at most.
SHOWN_FLAGS = 8


def cpu_info(path: str = CPUINFO) -> tuple[str, list[str]]:
    """(CPU model, sorted feature flags) of the first processor in ``path`` (Linux's
    ``model name`` and ``flags``, or ``Features`` on ARM); ``platform.processor()`` (or
    the machine type) and no flags where the file does not exist."""
    model, flags = "", list[str]()
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            for line in f:
                key, _, value = line.partition(":")
                key = key.strip().lower()
                if key in ("model name", "cpu model", "hardware") and not model:
                    model = value.strip()
                elif key in ("flags", "features") and not flags:
                    flags = sorted(set(value.split()))
                elif not line.strip() and model and flags:
                    break
    except OSError:
        pass
    return model or platform.processor() or platform.machine() or "unknown", flags


def _numpy_cpu_features() -> list[str]:
    """The CPU features NumPy detected and dispatches on (``np.show_runtime``'s list), or []."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features  # NumPy >= 2
    except ImportError:  # pragma: no cover - NumPy 1.x
        try:
            from numpy.core._multiarray_umath import __cpu_features__ as features  # type: ignore[no-redef]  # the same dict under NumPy 1's name
        except ImportError:
            return []
    return sorted(k for k, on in features.items() if on)


def platform_info() -> dict[str, Any]:
    """This machine, as a results file's metadata records it (``"platform"``)."""
    model, flags = cpu_info()
    libc = " ".join(x for x in platform.libc_ver() if x)
    build = dict(_core.build_info())
    return {
        "cpu_model": model,
        "cpu_flags": flags,
        "cpu_count": os.cpu_count(),
        "machine": platform.machine(),
        "system": platform.platform(),
        "libc": libc or "unknown",
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "numpy": np.__version__,
        "numpy_cpu_features": _numpy_cpu_features(),
        "core_target": build["target"],
        "rustc": build["rustc"],
    }


def _flag_words(missing: list[str], extra: list[str], whose: str) -> str:
    def show(xs: list[str]) -> str:
        # the floating-point ones first (the kernels of libraries pick by them)
        xs = sorted(xs, key=lambda f: (not f.startswith(("avx", "fma", "sse", "amx")), f))
        return ", ".join(xs[:SHOWN_FLAGS]) + (f" and {len(xs) - SHOWN_FLAGS} more" if len(xs) > SHOWN_FLAGS else "")

    parts = []
    if missing:
        parts.append(f"the writer's {whose} had {show(missing)}, this one has not")
    if extra:
        parts.append(f"this {whose} has {show(extra)}, the writer's had not")
    return "; ".join(parts)


def platform_differences(theirs: Mapping[str, Any] | None, ours: Mapping[str, Any] | None = None) -> list[str]:
    """What differs between the platform ``theirs`` (a file's ``"platform"``) and ``ours``
    (default: this machine), one phrase each: the CPU model, its flags, the C library, the
    core's target, NumPy's version and CPU features, Python's version. Empty when
    ``theirs`` is None (a file written before the metadata recorded it) or all agree."""
    if not theirs:
        return []
    ours = platform_info() if ours is None else ours
    out = []

    def differ(key: str, label: str) -> None:
        a, b = theirs.get(key), ours.get(key)
        if a is not None and b is not None and a != b:
            out.append(f"{label}: the file's {a!r}, here {b!r}")

    differ("cpu_model", "CPU model")
    a, b = set(theirs.get("cpu_flags") or []), set(ours.get("cpu_flags") or [])
    if a and b and a != b:
        out.append("CPU features: " + _flag_words(sorted(a - b), sorted(b - a), "CPU"))
    differ("libc", "C library")
    differ("core_target", "core target")
    differ("numpy", "NumPy")
    a, b = set(theirs.get("numpy_cpu_features") or []), set(ours.get("numpy_cpu_features") or [])
    if a and b and a != b:
        out.append("NumPy's CPU features: " + _flag_words(sorted(a - b), sorted(b - a), "NumPy"))
    differ("python", "Python")
    return out
