"""Benchmark of the Monte Carlo engine (a script, not a test): every speed target
(docs/performance.md) with its measured figure and ratio, in one run.

Prints, each figure with its unit:

1. ``rm.run_dispersions(n=10000)`` end to end (sampling, core, frame, the nominal case
   of the metadata), no histories, default threads (all cores): wall time, samples/s;
2. the same on one thread (``threads=1``, fewer samples): ms per sample, all included,
   with its split by stage: sampling (the sampler and the unit conversion, Python),
   trajectory, timeline, integration (the core's stages of the same samples timed one
   after the other on one thread, ``engine.time_stages``), frame (the results frame from
   the core's output columns, Python, as a run builds it); the core as the batch runs it (samples 2k and 2k + 1 as a
   pair, their RK4 stages interleaved) against the three stages one sample at a time;
   and the rest (the run's fixed costs: nominal case, metadata, chunk loop); and the legacy scheme (reentry-mc 0.1.0's numerics: one
   0.05 s step) on the same samples, for the ratio of the schemes in the same run;
3. the 1 -> 2 thread speed ratio (the same samples on 1 and 2 threads), and the core's alone
   on the same samples (``engine.run_core_batch``: no sampling, frames or nominal case) with
   the CPU time of those runs (all threads: the same on two threads as on one when nothing
   is wasted and each core runs as fast with the other busy), and the whole run's ratio
   again at [1]'s n;
4. the per-sample time of the vectorized NumPy baseline (``benches/numpy_baseline.py``, alternating with the engine,
   the same model on the same steps, a few hundred samples: it is slow) against the
   engine on one thread on the same samples;
5. the peak RSS of ``reentry-mc run -o runs.parquet -q`` at two n (``/usr/bin/time -v``
   if present, else ``getrusage(RUSAGE_CHILDREN)``) and their difference (flat in n);
6. the per-sample time of the coupled 6-DOF model (``model="6dof"``, docs/six_dof.md, its
   own uniform step) next to the 7-state model's on the same samples, and their ratio
   (each model twice, interleaved; the faster of the two runs of each);
7. a Sobol' (Saltelli) design in the core on one thread: the trajectories its rows share
   integrated once (``reentry_core::shared_trajectories``), against the same rows with
   every row's trajectory its own (alternating), and their ratio;
8. the README's quick-start command, ``reentry-mc run -n 10000 -o runs.parquet`` (with
   ``--force``), as a user runs it: its wall time with Python's start-up, the imports, the
   file and the printed statistics (shortest of the repeats);

then a table of the targets: measured, target, ratio (target / measured for times,
measured / target for speed ratios: >= 1 meets it).

    python benches/bench_montecarlo.py            # ~3 min on 2 idle cores (the n = 200,000 CLI run is most of it)
    python benches/bench_montecarlo.py --quick    # smaller n everywhere, ~40 s

Figures depend on what else runs on the machine: say what did when you report them;
the ratios (same run) are the robust part.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy_baseline  # noqa: E402
import reentry_mc as rm  # noqa: E402
from reentry_mc import engine  # noqa: E402
from reentry_mc.dispersions import DispersionSpec, sample_inputs, sobol_design, to_core_columns  # noqa: E402
from reentry_mc.montecarlo import DEFAULT_CHUNK  # noqa: E402
from reentry_mc.results import results_frame  # noqa: E402

#: The speed targets (docs/performance.md, "The speed targets").
TARGET_10K_S = 3.0
TARGET_ONE_THREAD_MS = 0.5
TARGET_NUMPY_RATIO = 50.0
TARGET_THREAD_RATIO = 1.9
#: The 0.1.0 default attitude step, s (the legacy scheme's comparison run).
LEGACY_DT_S = 0.05


def wall(fn, *a, **k):
    t = time.perf_counter()
    out = fn(*a, **k)
    return time.perf_counter() - t, out


#: Alternating pairs of one- and two-thread runs of the thread ratio (at least; --repeat if more).
THREAD_RATIO_PAIRS = 5
#: Alternating pairs of NumPy-baseline and engine runs of the NumPy ratio (at most; 2 with --quick).
NUMPY_PAIRS = 3


def best_of(k: int, fn, *a, **kw):
    """The shortest wall time of k calls (other load only lengthens a run) and the last result."""
    times, out = [], None
    for _ in range(k):
        t, out = wall(fn, *a, **kw)
        times.append(t)
    return min(times), out


def alternating(k: int, calls: dict) -> tuple[dict, dict]:
    """k rounds of ``calls`` (name -> function of no argument), in their order each round, so
    that a slow phase of the machine lengthens runs of every kind, not all the runs of one:
    each one's wall times and its last result."""
    times: dict = {name: [] for name in calls}
    last: dict = {}
    for _ in range(k):
        for name, fn in calls.items():
            t, last[name] = wall(fn)
            times[name].append(t)
    return times, last


def entry_point() -> list[str]:
    exe = Path(sys.executable).with_name("reentry-mc")
    if exe.exists():
        return [str(exe)]
    found = shutil.which("reentry-mc")
    return [found] if found else [sys.executable, "-m", "reentry_mc.cli"]


_RUSAGE_WRAPPER = (
    "import resource, subprocess, sys\n"
    "rc = subprocess.run(sys.argv[1:]).returncode\n"
    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
    "sys.exit(rc)\n"
)


def peak_rss(cmd: list[str], cwd: str) -> tuple[float, float, str]:
    """(peak RSS in KiB, wall s, method) of cmd run in cwd."""
    t = time.perf_counter()
    if os.path.exists("/usr/bin/time"):
        p = subprocess.run(["/usr/bin/time", "-v"] + cmd, cwd=cwd, capture_output=True, text=True)
        elapsed = time.perf_counter() - t
        if p.returncode != 0:
            raise RuntimeError(f"{cmd} failed ({p.returncode}):\n{p.stderr}")
        m = re.search(r"Maximum resident set size \(kbytes\):\s*(\d+)", p.stderr)
        return float(m.group(1)), elapsed, "/usr/bin/time -v"
    p = subprocess.run([sys.executable, "-c", _RUSAGE_WRAPPER] + cmd, cwd=cwd, capture_output=True, text=True)
    elapsed = time.perf_counter() - t
    if p.returncode != 0:
        raise RuntimeError(f"{cmd} failed ({p.returncode}):\n{p.stderr}")
    return float(p.stdout.strip().splitlines()[-1]), elapsed, "getrusage(RUSAGE_CHILDREN)"


def stage_split(v, spec, n: int, seed: int, scheme: str | None, dt_s: float | None) -> dict[str, float]:
    """Seconds per sample of each stage of n samples on one thread: the sampler, the core's
    three stages (sample after sample on this thread, ``engine.time_stages``), the frame
    (``results.results_frame`` of the core's output columns, ``engine.outcome_columns``, as a
    run builds it); and
    "core_pairs", the core's batch runner on the same samples on one thread, which flies
    samples 2k and 2k + 1 as a pair (their RK4 stages interleaved: the same rows, faster
    than one at a time)."""
    t = dict.fromkeys(("sampling", "trajectory", "timeline", "integration", "frame", "core_pairs"), 0.0)
    sch = engine.check_scheme(scheme)
    for c0 in range(0, n, DEFAULT_CHUNK):
        c1 = min(n, c0 + DEFAULT_CHUNK)
        t0 = time.perf_counter()
        inputs = sample_inputs(spec, v, seed, c0, c1)
        cols = to_core_columns(inputs)
        t["sampling"] += time.perf_counter() - t0
        st = engine.time_stages(v, cols, dt_s=dt_s, scheme=sch)
        for k in ("trajectory", "timeline", "integration"):
            t[k] += st[k + "_s"]
        t0 = time.perf_counter()
        raw, _ = rm._core.run_batch(
            v.core, {k: np.ascontiguousarray(x) for k, x in cols.items()}, None, dt_s, None, 1, 1, sch
        )
        t["core_pairs"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        results_frame(c0, inputs, engine.outcome_columns(raw))
        t["frame"] += time.perf_counter() - t0
    return {k: x / n for k, x in t.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10000, help="samples of the end-to-end run (default 10000)")
    ap.add_argument(
        "--n-one", type=int, default=2000, help="samples of the one-thread runs and the thread ratio (default 2000)"
    )
    ap.add_argument("--n-numpy", type=int, default=300, help="samples of the NumPy baseline (default 300)")
    ap.add_argument("--rss-n", type=int, nargs=2, default=[20000, 200000], help="the two n of the RSS measurement")
    ap.add_argument("--no-rss", action="store_true", help="skip the RSS measurement")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each timing, the shortest kept (default 3)")
    ap.add_argument(
        "--quick", action="store_true", help="n 2000, one-thread runs 1000, NumPy 100, RSS 2000 and 20000, 2 repeats"
    )
    ap.add_argument(
        "--sobol-base", type=int, default=64, help="base of the Sobol' design of [7] (default 64: 1088 rows)"
    )
    ap.add_argument(
        "--n-six-dof",
        type=int,
        default=1000,
        help="samples of each run of the 6-DOF / 7-state comparison (default 1000)",
    )
    a = ap.parse_args(argv)
    if a.quick:
        a.n, a.n_one, a.n_numpy, a.rss_n, a.repeat, a.n_six_dof = 2000, 1000, 100, [2000, 20000], 2, 300

    print(
        f"machine: {os.cpu_count()} logical cores, {platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}, reentry-mc {rm.__version__}; load average {os.getloadavg()[0]:.2f} at start"
    )
    v = rm.Vehicle.paper()
    dt_s, tdt_s = v.core.default_steps()
    print(
        f"scheme: {engine.DEFAULT_SCHEME} on the paper vehicle's steps (its [integration]: attitude dt {dt_s:g} s, "
        f"x{engine.LIMITS['entry_step_multiplier']['default']:g} until qbar reaches {engine.LIMITS['entry_phase_qbar_fraction']['default']:g} "
        f"of its peak; trajectory {tdt_s:g} s); default dispersions; seed 0; shortest of {a.repeat} runs"
    )
    spec = DispersionSpec.default(v)
    rm.run_dispersions(n=64, seed=99, progress=False)  # warm-up (first-call costs, the station tables)
    rows = []

    # 1. end to end, default threads
    t, df = best_of(a.repeat, rm.run_dispersions, n=a.n, seed=0, progress=False)
    ok = int((df.status == "ok").sum())
    print(
        f"\n[1] run_dispersions(n={a.n}), no histories, default threads ({os.cpu_count()}): {t:.2f} s wall, "
        f"{a.n / t:.0f} samples/s, {1e3 * t / a.n:.3f} ms/sample ({ok}/{a.n} ok)"
    )
    t10k = t * 10000 / a.n
    rows.append(
        (
            f"run_dispersions(n=10000) wall{'' if a.n == 10000 else f' (scaled from n={a.n})'}",
            f"{t10k:.2f} s",
            f"<= {TARGET_10K_S:g} s",
            TARGET_10K_S / t10k,
        )
    )

    # 2. one thread, all included, and its split
    t1, _ = best_of(a.repeat, rm.run_dispersions, n=a.n_one, seed=1, threads=1, progress=False)
    per = t1 / a.n_one
    split = min((stage_split(v, spec, a.n_one, 1, None, None) for _ in range(a.repeat)), key=lambda s: s["core_pairs"])
    pairs = split.pop("core_pairs")
    single = split["trajectory"] + split["timeline"] + split["integration"]
    rest = per - (split["sampling"] + pairs + split["frame"])
    print(
        f"[2] run_dispersions(n={a.n_one}, threads=1): {t1:.2f} s wall, {1e3 * per:.3f} ms/sample, all included; by stage "
        f"(same samples, one thread; the core's stages sample after sample): "
        + ", ".join(f"{k} {1e3 * x:.3f}" for k, x in split.items())
        + f"; the core as the batch runs it (samples in pairs) {1e3 * pairs:.3f} ms/sample against {1e3 * single:.3f} one at a time "
        f"({single / pairs:.2f}x); rest (nominal case, metadata, chunk loop) {1e3 * rest:.3f} ms/sample"
    )
    rows.append(
        (
            "one thread, per sample, all included",
            f"{1e3 * per:.3f} ms",
            f"<= {TARGET_ONE_THREAD_MS:g} ms",
            TARGET_ONE_THREAD_MS / (1e3 * per),
        )
    )
    tl, _ = best_of(
        a.repeat, rm.run_dispersions, n=a.n_one, seed=1, threads=1, progress=False, scheme="legacy", dt_s=LEGACY_DT_S
    )
    lsplit = min(
        (stage_split(v, spec, a.n_one, 1, "legacy", LEGACY_DT_S) for _ in range(a.repeat)),
        key=lambda s: s["core_pairs"],
    )
    lsplit.pop("core_pairs")
    print(
        f"    legacy scheme (0.1.0's numerics, dt {LEGACY_DT_S} s), same samples, threads=1: {1e3 * tl / a.n_one:.3f} ms/sample; by stage: "
        + ", ".join(f"{k} {1e3 * x:.3f}" for k, x in lsplit.items())
        + f"; legacy / scheduled = {tl / t1:.2f}x"
    )

    # 3. thread ratio: one- and two-thread runs alternating (a slow phase of the machine then
    # lengthens runs of both kinds, not all the runs of one), the shortest of each
    runs, _ = alternating(
        max(a.repeat, THREAD_RATIO_PAIRS),
        {th: (lambda th=th: rm.run_dispersions(n=a.n_one, seed=1, threads=th, progress=False)) for th in (2, 1)},
    )
    t1, t2 = min(runs[1] + [t1]), min(runs[2])
    print(
        f"[3] n={a.n_one}: threads=1 {t1:.3f} s ({a.n_one / t1:.0f} samples/s), threads=2 {t2:.3f} s "
        f"({a.n_one / t2:.0f} samples/s), shortest of {len(runs[2])} alternating runs each: speed ratio 1 -> 2 threads = {t1 / t2:.2f}x"
    )
    # each two-thread run against the one-thread run just after it (a slow phase of the machine
    # then lengthens both): the spread the shortest-of-each figure hides
    adjacent = [one / two for two, one in zip(runs[2], runs[1])]
    print(
        f"    adjacent pairs (each two-thread run and the one-thread run after it): {min(adjacent):.2f}-{max(adjacent):.2f}x, "
        f"median {float(np.median(adjacent)):.2f}x"
    )
    # the core alone on the same samples (no sampling, frames or nominal case around it): what
    # the machine's two cores give the compiled batch, next to what the whole run gets
    cols = to_core_columns(sample_inputs(spec, v, 1, 0, a.n_one))
    cpu: dict[int, list[float]] = {1: [], 2: []}

    def core_run(th: int):
        c = time.process_time()  # the process's CPU time, all its threads
        out = engine.run_core_batch(v, cols, threads=th)
        cpu[th].append(time.process_time() - c)
        return out

    core, _ = alternating(max(a.repeat, THREAD_RATIO_PAIRS), {th: (lambda th=th: core_run(th)) for th in (2, 1)})
    c1, c2 = min(core[1]), min(core[2])
    print(
        f"    the core alone (engine.run_core_batch, the same samples, shortest of {len(core[2])} alternating runs each): "
        f"threads=1 {c1:.3f} s, threads=2 {c2:.3f} s, ratio {c1 / c2:.2f}x"
    )
    # the CPU time of the same work on two threads against one: 1.00 when the two-thread run
    # wastes nothing and each core runs as fast with the other busy (the wall ratio's shortfall
    # from 2x is then time in which the machine ran neither thread); above 1, the cores ran
    # slower side by side, or the threads spun
    u1, u2 = float(np.median(cpu[1])), float(np.median(cpu[2]))
    print(
        f"    the same runs' CPU time (all threads, median): threads=1 {u1:.3f} s, threads=2 {u2:.3f} s: {u2 / u1:.2f}x the one-thread CPU time"
    )
    # the same at [1]'s n (10000: the 10k target's run), where the run's fixed costs (the nominal
    # case, the first chunk's sampling, the last one's frame) weigh a fifth as much
    big, _ = alternating(
        a.repeat, {th: (lambda th=th: rm.run_dispersions(n=a.n, seed=1, threads=th, progress=False)) for th in (2, 1)}
    )
    b1, b2 = min(big[1]), min(big[2])
    print(
        f"    n={a.n} (shortest of {len(big[2])} alternating runs each): threads=1 {b1:.3f} s, threads=2 {b2:.3f} s, ratio {b1 / b2:.2f}x"
    )
    rows.append(("1 -> 2 threads", f"{t1 / t2:.2f}x", f">= {TARGET_THREAD_RATIO:g}x", (t1 / t2) / TARGET_THREAD_RATIO))

    # 6. the 6-DOF model against the 7-state model, same samples, same run
    times: dict[str, list[float]] = {"7state": [], "6dof": []}
    for _ in range(2):
        for m in times:
            tm, _ = wall(rm.run_dispersions, n=a.n_six_dof, seed=2, progress=False, model=m)
            times[m].append(tm)
    p7, p6 = min(times["7state"]) / a.n_six_dof, min(times["6dof"]) / a.n_six_dof
    print(
        f"[6] n={a.n_six_dof}, default threads, run_dispersions end to end: 7-state {1e3 * p7:.3f} ms/sample, "
        f"6-DOF {1e3 * p6:.3f} ms/sample (both the default scheme, dt {dt_s:g} s): ratio 6-DOF / 7-state = {p6 / p7:.2f}x (the 6-DOF target <= 2x)"
    )

    # 7. a Sobol' design: the trajectories its rows share, integrated once
    # (reentry_core::shared_trajectories), against the same rows each on its own trajectory:
    # row i's mass_scale scaled by (1 + i eps), which makes every row's trajectory inputs
    # distinct (a change of <= n eps, far below any trajectory's sensitivity)
    design = to_core_columns(sobol_design(spec, v, 0, a.sobol_base))
    n_design = len(design["mass_scale"])
    own = dict(design, mass_scale=design["mass_scale"] * (1.0 + np.arange(n_design) * np.finfo(float).eps))
    keys = np.stack([design[k] for k in ("mass_scale", "drag_scale", "density_scale", "flight_path_rad")], axis=1)
    n_traj = len(np.unique(keys, axis=0))
    sob, _ = alternating(
        max(a.repeat, THREAD_RATIO_PAIRS),
        {
            "shared": lambda: engine.run_core_batch(v, design, threads=1),
            "own": lambda: engine.run_core_batch(v, own, threads=1),
        },
    )
    ts_, to_ = min(sob["shared"]), min(sob["own"])
    print(
        f"[7] Sobol' design, base {a.sobol_base}, {len(spec.dispersed)} parameters: {n_design} rows, {n_traj} distinct trajectories; "
        f"the core alone, one thread: shared {1e3 * ts_ / n_design:.3f} ms/row, every row its own {1e3 * to_ / n_design:.3f} ms/row "
        f"(shortest of {len(sob['own'])} alternating runs each): {to_ / ts_:.2f}x"
    )

    # 4. NumPy baseline on the same samples, one core each
    cols = to_core_columns(sample_inputs(spec, v, 0, 0, a.n_numpy))
    # the two alternating, so that a slow phase of the machine lengthens runs of both (it moves
    # by up to 2x between runs minutes apart); each ratio of adjacent runs printed as well
    both, last = alternating(
        max(2, min(a.repeat, NUMPY_PAIRS)),
        {
            "numpy": lambda: numpy_baseline.run_numpy(cols, v),
            "engine": lambda: rm.run_dispersions(n=a.n_numpy, seed=0, threads=1, progress=False),
        },
    )
    (numpy_runs, engine_runs), (out, d1) = (both["numpy"], both["engine"]), (last["numpy"], last["engine"])
    tn, tr1 = min(numpy_runs), min(engine_runs)
    pn, p1 = tn / a.n_numpy, tr1 / a.n_numpy
    adjacent = [x / y for x, y in zip(numpy_runs, engine_runs)]
    print(
        f"[4] NumPy baseline, n={a.n_numpy} (NumPy's time per sample depends on the batch: docs/performance.md, The NumPy baseline's batch), {out['stations']} stations, {out['steps']:.0f} RK4 steps per sample "
        f"(the default scheme's), one core: {tn:.2f} s wall, {1e3 * pn:.2f} ms/sample"
    )
    print(
        f"    engine, same {a.n_numpy} samples, threads=1, all included: {1e3 * p1:.3f} ms/sample; "
        f"per-sample time ratio NumPy / engine: {pn / p1:.1f}x (shortest of {len(numpy_runs)} alternating runs each; "
        f"adjacent pairs {min(adjacent):.1f}-{max(adjacent):.1f}x)"
    )
    r_np = np.abs(np.degrees(out["y_end"][2]))[out["status"] == "ok"]
    r_rs = np.abs(d1.r_deploy_dps[d1.status == "ok"].to_numpy())
    print(
        f"    plausibility (same model, shared nominal trajectory in NumPy): median |r| at deployment "
        f"NumPy {np.median(r_np):.2f} deg/s vs engine {np.median(r_rs):.2f} deg/s"
    )
    rows.append(
        (
            "NumPy / engine per sample, one core each",
            f"{pn / p1:.1f}x",
            f">= {TARGET_NUMPY_RATIO:g}x",
            (pn / p1) / TARGET_NUMPY_RATIO,
        )
    )

    # 5. peak RSS of the CLI
    if not a.no_rss:
        rss = []
        with tempfile.TemporaryDirectory(prefix="bench-rss-") as d:
            for n in a.rss_n:
                kib, el, how = peak_rss(entry_point() + ["run", "-n", str(n), "-o", "runs.parquet", "-q", "--force"], d)
                size = os.path.getsize(os.path.join(d, "runs.parquet"))
                rss.append(kib)
                print(
                    f"[5] reentry-mc run -n {n} -o runs.parquet -q: peak RSS {kib / 1024:.1f} MiB ({kib:.0f} KiB, {how}), "
                    f"{el:.1f} s wall ({n / el:.0f} samples/s incl. start-up), file {size / 2**20:.2f} MiB"
                )
        dn = a.rss_n[1] - a.rss_n[0]
        print(
            f"    peak RSS difference n={a.rss_n[1]} - n={a.rss_n[0]}: {(rss[1] - rss[0]) / 1024:+.1f} MiB "
            f"({1024 * (rss[1] - rss[0]) / dn:+.1f} bytes/sample)"
        )

    # 8. the README's quick-start command as a user runs it (its own process: Python's start-up,
    # the imports, the run, the file and the printed statistics), --force to repeat it
    with tempfile.TemporaryDirectory(prefix="bench-cli-") as d:
        walls = [
            peak_rss(entry_point() + ["run", "-n", str(a.n), "-o", "runs.parquet", "--force"], d)[1]
            for _ in range(a.repeat)
        ]
    print(
        f"[8] reentry-mc run -n {a.n} -o runs.parquet --force (the quick start's command, {a.repeat} runs): "
        f"{min(walls):.2f} s wall, the shortest ({', '.join(f'{w:.2f}' for w in walls)} s)"
    )

    print(f"\ntargets (ratio >= 1 meets the target); load average {os.getloadavg()[0]:.2f} at the end")
    w = max(len(r[0]) for r in rows)
    for name, got, target, ratio in rows:
        print(f"  {name:<{w}}  {got:>9}  target {target:<9}  ratio {ratio:5.2f}  {'met' if ratio >= 1 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
