"""A seed gives the same bits whatever kernels the C library and NumPy pick for this CPU.

glibc chooses its exp, log, pow, sin, cos, atan2, ... by the CPU's features at run time
(an FMA, an AVX2, an AVX and an SSE2 variant), and NumPy dispatches float64 exp, log,
sin, cos, power to AVX-512 kernels where the CPU has them; their results differ in the
last bit. A run must not depend on that choice, or a file written on one machine would
not replay on another. ``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA`` makes glibc take
the kernels of a CPU without those features, and ``NPY_DISABLE_CPU_FEATURES`` stops
NumPy's dispatch to each optional feature this CPU has: each environment is another
machine's choice of kernels on this one.

``scripts/bit_hashes.py --quick`` (samples of the default and of wide dispersions with
the 7-state model, of the 6-DOF model, and a Sobol' design) runs in a subprocess under
each environment; the SHA-256 of every column must be the same in all of them. With the
C library's and NumPy's functions on the way from the seed to the rows (reentry-mc
before 0.4.0) the masked runs differed in the last bits of the inputs and of the rates.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "bit_hashes.py"

#: glibc's hardware-capability masks: the FMA/AVX2 kernels off (an older x86-64), and
#: everything above SSE2 off (AVX-512 names are ignored where the CPU lacks them). The
#: ``_Usable`` spellings are those of glibc before 2.33.
GLIBC_MASKS = {
    "glibc without FMA and AVX2": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX2_Usable,-FMA_Usable",
    "glibc SSE2 only": (
        "glibc.cpu.hwcaps=-AVX512F,-AVX512DQ,-AVX512VL,-AVX512F_Usable,-AVX512DQ_Usable,-AVX2,-AVX2_Usable,"
        "-FMA,-FMA_Usable,-FMA4,-FMA4_Usable,-AVX,-AVX_Usable,-SSE4_1,-SSE4_2"
    ),
}


def _numpy_optional_features() -> list[str]:
    """The optional (dispatched, not baseline) CPU features NumPy uses on this machine."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # NumPy 1.x
        from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    return [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]


def _start(extra_env: dict[str, str]) -> subprocess.Popen:
    """``scripts/bit_hashes.py --quick`` in a subprocess with ``extra_env``."""
    env = {k: v for k, v in os.environ.items() if k not in ("GLIBC_TUNABLES", "NPY_DISABLE_CPU_FEATURES")}
    env.update(extra_env)
    return subprocess.Popen(
        [sys.executable, str(SCRIPT), "--quick"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _hashes(proc: subprocess.Popen) -> dict:
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err[-2000:]
    return json.loads(out)


def _environments() -> dict[str, dict[str, str]]:
    envs = {name: {"GLIBC_TUNABLES": mask} for name, mask in GLIBC_MASKS.items()}
    features = _numpy_optional_features()
    if features:
        npy = " ".join(features)
        envs[f"NumPy without {npy}, glibc SSE2 only"] = {
            "NPY_DISABLE_CPU_FEATURES": npy,
            "GLIBC_TUNABLES": GLIBC_MASKS["glibc SSE2 only"],
        }
        envs[f"NumPy without {npy}"] = {"NPY_DISABLE_CPU_FEATURES": npy}
    return envs


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="GLIBC_TUNABLES is glibc's (Linux)")
def test_every_column_has_the_same_bits_under_every_kernel_choice():
    envs = _environments()
    procs = {"default": _start({}), **{name: _start(env) for name, env in envs.items()}}  # side by side
    want = _hashes(procs.pop("default"))
    assert set(want["columns"]) == {"rows", "wild", "six_dof", "sobol"}
    assert len(want["columns"]["rows"]) > 40  # every column of a results file, hashed
    for name, proc in procs.items():
        env = envs[name]
        got = _hashes(proc)
        for run, cols in want["columns"].items():
            differ = sorted(c for c in cols if got["columns"][run].get(c) != cols[c])
            assert not differ, f"{name} ({env}): run {run!r} differs in {differ}"
