"""Print fingerprints of the bits a run produces on this machine, one JSON object on stdout.

Run it on two machines (or under two environments, e.g. ``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA``
or ``NPY_DISABLE_CPU_FEATURES=...``): equal fingerprints mean the same bits. Each fingerprint
is the first 16 hex digits of the SHA-256 of the bytes of the columns (float64, in file order):

- ``inputs``: the sampled inputs of samples 0-19,999 of the default dispersions, seed 0;
- ``rows``: every column of a 400-sample run of the default dispersions, seed 0;
- ``wild``: every column of 200 samples of wide dispersions (seed 11, the 7-state model);
- ``six_dof``: every column of 24 samples of the 6-DOF model (default dispersions, seed 5);
- ``sobol``: every column of a Sobol' design of 3 wide parameters with base 8 (40 samples);
- ``columns``: the fingerprint of each column of every run above, by run.

``--quick`` leaves out the 20,000 inputs and shortens the runs (the determinism test's size).

    python scripts/bit_hashes.py [--quick]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys

import numpy as np


def _digest(arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.asarray(a)
        if a.dtype.kind in "fiub":
            h.update(np.ascontiguousarray(a, dtype=np.float64 if a.dtype.kind == "f" else a.dtype).tobytes())
        else:
            h.update("\x00".join(map(str, a)).encode())
    return h.hexdigest()[:16]


def _frame_hashes(df) -> tuple[str, dict[str, str]]:
    cols = {c: _digest([df[c].to_numpy()]) for c in df.columns}
    return _digest([df[c].to_numpy() for c in df.columns]), cols


def wild_spec() -> dict:
    """Wide dispersions: attitudes, rates, C_s scale, c.g. offset and C_lp far beyond their default spread."""
    from reentry_mc.dispersions import DispersionSpec

    spec = DispersionSpec.default().to_dict()
    spec["theta0_deg"] = {"dist": "uniform", "low": -85.0, "high": 85.0}
    spec["q0_dps"] = {"dist": "normal", "mean": 0.0, "std": 40.0}
    spec["cs_scale"] = {"dist": "lognormal", "median": 1.0, "sigma": 1.2}
    spec["cg_offset_m"] = {"dist": "truncnormal", "mean": 0.0036, "std": 0.004, "low": 0.0, "high": 0.05}
    spec["clp"] = {"dist": "truncnormal", "mean": -10.0, "std": 8.0, "low": -30.0, "high": -0.5}
    spec["p0_dps"] = {"dist": "normal", "mean": 90.0, "std": 60.0}
    return spec


def fingerprints(quick: bool = False) -> dict:
    import reentry_mc as rm
    from reentry_mc.dispersions import DispersionSpec, sample_inputs

    v = rm.Vehicle.paper()
    out: dict = {"columns": {}}
    if not quick:
        x = sample_inputs(DispersionSpec.default(v), v, 0, 0, 20_000)
        out["inputs"] = _digest([x[k] for k in x])
    runs = {
        "rows": dict(n=120 if quick else 400, seed=0),
        "wild": dict(n=100 if quick else 200, seed=11, dispersions=wild_spec()),
        "six_dof": dict(n=8 if quick else 24, seed=5, model="6dof"),
        "sobol": dict(
            seed=3,
            design="sobol",
            sobol_base=8,
            dispersions=DispersionSpec(
                {
                    "cs_scale": {"dist": "lognormal", "median": 1.0, "sigma": 0.8},
                    "cg_offset_m": {"dist": "truncnormal", "mean": 0.0036, "std": 0.004, "low": 0.0, "high": 0.05},
                    "q0_dps": {"dist": "normal", "mean": 0.0, "std": 30.0},
                },
                base="nominal",
                vehicle=v,
            ),
        ),
    }
    for name, kw in runs.items():
        df = rm.run_dispersions(progress=False, **kw)
        out[name], out["columns"][name] = _frame_hashes(df)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller runs, no 20,000 inputs")
    args = ap.parse_args(argv)
    json.dump(fingerprints(args.quick), sys.stdout, sort_keys=True)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
