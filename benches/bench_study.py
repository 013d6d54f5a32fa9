"""Benchmark of a study against one plain run of as many samples (a script, not a test).

A study of M points x n samples (``reentry-mc study``: every point an ordinary run on the
same samples, one dataset folder partitioned by point) must cost within 10 % of one plain
run of M n samples (``reentry-mc run``: one parquet file). Both are measured in the same
process, alternating, each ``--repeats`` times; the shortest time of each gives the ratio
(the machine's speed varies between runs: docs/performance.md).

    python benches/bench_study.py                 # M = 8 points x n = 4096 (2 x 32,768 samples per repeat)
    python benches/bench_study.py --n 1024 --repeats 2   # quicker

Prints the study's time end to end (its file read and resolved, every point validated, the
nominal case of every point, the dataset written), the plain run's, their ratio, the study's
time without its resolution (``Study.from_toml`` done before the clock starts), and the ratio
of the CPU times of the process (all threads), which depends less on what else runs.

The bench study's eight points differ only in attitude-only keys (the roll device, the side
force, the spread of its scale), so a local study integrates each sample's point-mass
trajectory once for all eight (``reentry_mc.study_run.sharing_groups``). The study is also
timed with every point integrating its own (``group_size=1``, the same rows): the ratio of
the two is what the sharing saves.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time

import reentry_mc as rm
from reentry_mc import study_run
from reentry_mc.executors import DEFAULT_CHUNK
from reentry_mc.study_run import sharing_groups

#: The target: a study costs at most this ratio of a plain run of as many samples.
TARGET_RATIO = 1.10

STUDY = """
[study]
name = "bench"
n = {n}
seed = 0

[design.roll_device]
key = "aero.roll_device"
values = [false, true]

[epistemic.side_force]
alternatives = [
  {{ name = "paper-calibrated", "aero.side_force_table" = "cylinder_cs_vs_re_paper", "aero.side_force_fade_mach" = [0.4, 1.0] }},
  {{ name = "smooth cylinder", "aero.side_force_table" = "cylinder_cs_vs_re_smooth", "aero.side_force_fade_mach" = [0.4, 0.5] }},
]

[epistemic.cs_spread]
key = "dispersions.cs_scale.sigma"
min = 0.25
max = 0.6

[epistemic]
points = 2
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4096, help="samples per point (default 4096)")
    ap.add_argument("--repeats", type=int, default=3, help="alternating repeats of each (default 3)")
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="bench-study-")
    try:
        path = os.path.join(work, "study.toml")
        with open(path, "w") as f:
            f.write(STUDY.format(n=a.n))
        study = rm.Study.from_toml(path)  # the imports (scipy.stats.qmc) before any clock
        m = len(study.points)
        total = m * a.n
        print(
            f"study: {study.shape[0]} design x {study.shape[1]} epistemic = {m} points x {a.n} samples = {total} samples"
        )
        print(f"plain run: reentry-mc run -n {total} (the paper vehicle, default dispersions), one parquet file")
        t_study, t_resolved, t_plain, c_study, c_plain, t_own = [], [], [], [], [], []
        for k in range(a.repeats):
            out = os.path.join(work, f"s{k}.ds")
            t0, c0 = time.perf_counter(), time.process_time()
            rm.run_study(path, out=out, progress=False, return_frame=False)
            t_study.append(time.perf_counter() - t0)
            c_study.append(time.process_time() - c0)
            shutil.rmtree(out)

            out = os.path.join(work, f"r{k}.parquet")
            t0, c0 = time.perf_counter(), time.process_time()
            rm.run_dispersions(n=total, seed=0, out=out, progress=False, return_frame=False)
            t_plain.append(time.perf_counter() - t0)
            c_plain.append(time.process_time() - c0)
            os.remove(out)

            out = os.path.join(work, f"t{k}.ds")
            s = rm.Study.from_toml(path)
            t0 = time.perf_counter()
            rm.run_study(s, out=out, progress=False, return_frame=False)
            t_resolved.append(time.perf_counter() - t0)
            shutil.rmtree(out)

            out = os.path.join(work, f"o{k}.ds")
            t0 = time.perf_counter()
            study_run._run_local(
                s, out, threads=None, progress=False, chunk_size=DEFAULT_CHUNK, return_frame=False, group_size=1
            )
            t_own.append(time.perf_counter() - t0)
            shutil.rmtree(out)
            print(
                f"  repeat {k + 1}: study {t_study[-1]:.2f} s (CPU {c_study[-1]:.2f} s), plain run {t_plain[-1]:.2f} s "
                f"(CPU {c_plain[-1]:.2f} s), study without its resolution {t_resolved[-1]:.2f} s, "
                f"each point its own trajectories {t_own[-1]:.2f} s",
                flush=True,
            )
        s, p, r = min(t_study), min(t_plain), min(t_resolved)
        print(f"study of {m} x {a.n} samples: {s:.2f} s ({total / s:.0f} samples/s), shortest of {a.repeats}")
        print(f"plain run of {total} samples: {p:.2f} s ({total / p:.0f} samples/s), shortest of {a.repeats}")
        print(f"study without its resolution: {r:.2f} s")
        print(
            f"ratio study / plain run: {s / p:.3f} (target <= {TARGET_RATIO:.2f}); without the resolution {r / p:.3f}"
        )
        print(
            f"shared trajectories / each point its own (without the resolution): {r / min(t_own):.3f} "
            f"({min(t_own):.2f} s unshared, groups of points {sharing_groups(study.run_specs())})"
        )
        print(
            f"CPU time (all threads; less sensitive to what else runs): study {min(c_study):.2f} s, plain run "
            f"{min(c_plain):.2f} s, ratio {min(c_study) / min(c_plain):.3f}"
        )
        return 0 if s / p <= TARGET_RATIO else 1
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    raise SystemExit(main())
