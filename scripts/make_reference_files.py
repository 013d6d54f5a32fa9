"""Write the reference results files of this version into tests/data (tests/data/README.md).

    python scripts/make_reference_files.py [--force]

``tests/test_reference_rows.py`` reruns each from its metadata alone and asserts that
every column is the same, bit for bit, on any x86-64 machine. Regenerate them only when a
change of the numerics is intended (and say so in tests/data/README.md), never to make
that test pass: the files are the proof that the rows do not move.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"


def wild_spec() -> dict:
    """The 0.1.0 wild file's dispersions: wide initial attitudes and rates, a C_s scale that
    reaches below 0 (invalid_input samples) and flat spins (tests/data/README.md)."""
    from reentry_mc.dispersions import DispersionSpec

    spec = DispersionSpec.default().to_dict()
    spec["theta0_deg"] = {"dist": "uniform", "low": -85.0, "high": 85.0}
    spec["q0_dps"] = {"dist": "normal", "mean": 0.0, "std": 40.0}
    spec["cs_scale"] = {"dist": "normal", "mean": 1.0, "std": 1.5}
    return spec


def sobol_spec():
    """Three parameters of the Sobol' file: a truncated normal, a lognormal, a normal."""
    from reentry_mc.dispersions import DispersionSpec

    return DispersionSpec(
        {
            "cg_offset_m": {"dist": "truncnormal", "mean": 0.0036, "std": 0.004, "low": 0.0, "high": 0.05},
            "cs_scale": {"dist": "lognormal", "median": 1.0, "sigma": 0.8},
            "q0_dps": {"dist": "normal", "mean": 0.0, "std": 30.0},
        },
        base="nominal",
    )


def runs() -> dict[str, dict]:
    """File name -> the arguments of ``rm.run_dispersions`` that write it."""
    import reentry_mc as rm

    chute = rm.Vehicle.from_toml(ROOT / "examples" / "paper_with_parachute.toml")
    return {
        # the default run's path: paper vehicle, default dispersions, default scheme
        "reference_v0.4.0_default.parquet": dict(n=300, seed=2026),
        # every status (ok, euler_singularity, invalid_input) and flat spins
        "reference_v0.4.0_wild.parquet": dict(n=120, seed=11, dispersions=wild_spec()),
        # the 6-DOF model in a crosswind, with the parachute's columns
        "reference_v0.4.0_6dof.parquet": dict(
            n=24,
            seed=5,
            model="6dof",
            vehicle=chute,
            dispersions=ROOT / "examples" / "parachute_dispersions.toml",
            wind=ROOT / "examples" / "wind_crosswind_20mps.csv",
        ),
        # a Sobol' design under the legacy scheme (uniform steps, libm's sin and cos)
        "reference_v0.4.0_sobol_legacy.parquet": dict(
            seed=3, design="sobol", sobol_base=4, dispersions=sobol_spec(), scheme="legacy"
        ),
    }


def main(argv=None) -> int:
    import reentry_mc as rm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--force", action="store_true", help="replace the files that exist")
    args = ap.parse_args(argv)
    for name, kw in runs().items():
        rm.run_dispersions(out=DATA / name, progress=False, force=args.force, return_frame=False, **kw)
        print(f"wrote tests/data/{name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
