"""The ``reentry-mc`` command line.

    reentry-mc run -n 10000 -o runs.parquet     Monte Carlo on the paper vehicle, default dispersions
    reentry-mc stats runs.parquet               yaw-rate (and other) statistics at deployment
    reentry-mc verify runs.parquet --limits limits.toml   the verdict: PASS / FAIL / NOT ENOUGH SAMPLES
    reentry-mc replay runs.parquet --worst 10 --by r_deploy_dps   rerun the worst cases with their full histories
    reentry-mc report runs.parquet -o report.html [--limits limits.toml]   the designer's report
    reentry-mc study study.toml -o study.ds     every point of a study (design x epistemic), on the same samples
    reentry-mc compare runs.parquet --flight flight.csv [-o compare.html]   one flight against the prediction
    reentry-mc calibrate study.ds --flights flights.csv -o posterior.parquet   weigh a study's unknowns by past flights
    reentry-mc nominal [--plot nominal.png]     the paper's nominal case (Fig. 16)
    reentry-mc aero [--vehicle my.toml] [--plot DIR]   coefficient tables (Figs. 3-6, 8)
    reentry-mc dispersions > my_dispersions.toml       the default dispersions, as an editable file
    reentry-mc vehicle --template > my.toml            a commented vehicle file to start from
    reentry-mc vehicle check my.toml                   validate a vehicle file: derived data and warnings

Errors are one line on stderr in the command line's own terms (its options, the user's
files and keys), with exit code 2 (``verify`` exits 3 for FAIL and 4 for NOT ENOUGH
SAMPLES; ``replay`` exits 5 when a rerun differs from the file; ``run --until`` exits 6 when it
stopped at ``--max-n`` without meeting its rule, its file written); Ctrl-C, SIGTERM and SIGHUP stop a run cleanly with
exit code 128 + the signal number and leave no partial output file. No output ever
replaces an existing file without ``--force``, and none ever replaces one of the
command's own inputs.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys

from . import interrupts

EXIT_ERROR = 2
EXIT_INTERNAL = 1
#: ``verify``: a limit fails the requirement.
EXIT_FAIL = 3
#: ``verify``: too few samples for the requirement to be demonstrable at all.
EXIT_NOT_ENOUGH = 4
#: ``replay``: a rerun sample differs from its row in the results file.
EXIT_MISMATCH = 5
#: ``run --until``: the run stopped at ``--max-n`` before its rule was met (the file is
#: written and complete; the answer is not as tight as the rule asked).
EXIT_UNTIL_NOT_MET = 6
#: A stop by a signal exits with 128 + its number (130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP).
EXIT_SIGNAL_BASE = 128
EXIT_INTERRUPTED = EXIT_SIGNAL_BASE + signal.SIGINT

#: The command-line option of each API argument that an error may name.
OPTIONS = {
    "n": "-n",
    "seed": "--seed",
    "dt_s": "--dt",
    "trajectory_dt_s": "--trajectory-dt",
    "chunk_size": "--chunk-size",
    "threads": "--threads",
    "histories": "--histories",
    "histories_out": "--histories",
    "block_size": "--block-size",
    "sobol_base": "--sobol-base",
    "second_order": "--second-order",
    "design": "--design",
    "resume": "--resume",
    "client": "--scheduler",
    "out": "-o/--output",
    "out_html": "-o/--output",
    "table_csv": "--table",
    "table_parquet": "--table-parquet",
    "separation_side": "--side",
    "plot": "--plot",
    "csv": "--csv",
    "scheme": "--scheme",
    "until": "--until",
    "max_n": "--max-n",
    "coverage": "--coverage",
    "confidence": "--confidence",
    "failures": "--failures",
    "tolerance_dps": "--tolerance",
    "tolerance_s": "--time-tolerance",
    "model": "--model",
    "wind": "--wind",
    "sample": "--sample",
    "worst": "--worst",
    "by": "--by",
    "limits": "--limits",
    "thresholds": "--thresholds",
    "samples": "--sample",
    "n_base": "--sobol-base",
    "point": "--point",
    "flight": "--flight",
    "deploy_time_s": "--deploy-time",
    "design_point": "--design-point",
    "posterior": "--posterior",
    "level": "--level",
    "quantities": "--quantities",
    "flights": "--flights",
}
#: API arguments that hold the command's results file (the positional RESULTS): an error
#: about one names the file the user gave.
_RESULTS_ARGUMENTS = ("df", "results", "path")
#: API words in messages, and what the command line calls them (a word that is part of a
#: dotted vehicle-file key, such as ``integration.dt_s``, stays the key).
_API_WORDS = [
    (r"force=True", "--force"),
    (r"resume=True", "--resume"),
    (r"design='sobol'", "--design sobol"),
    (r"client=", "--scheduler"),
    (r"\bout=", "-o"),
    (r"histories_out=", "--histories"),
    (r"deploy_time_s=T\b", "--deploy-time T"),
    (r"deploy_time_s=", "--deploy-time "),
    (r"(?<![.\w])sobol_base\b", "--sobol-base"),
    (r"(?<![.\w])second_order\b", "--second-order"),
    (r"(?<![.\w])dt_s\b", "--dt"),
    (r"(?<![.\w])trajectory_dt_s\b", "--trajectory-dt"),
    (r"model='6dof'", "--model 6dof"),
    (r"model='7state'", "--model 7state"),
    (r"(?<![.\w])n_base\b", "--sobol-base"),
    (r"None, 'all'", "'all'"),
    (r"a list of sample indices", "indices i,j,k"),
    (r"\ba results DataFrame\b", "a results file"),
    (r"\ba results frame\b", "a results file"),
    (r"\bdesign='random'", "--design random"),
]


def _on_signal(signum, frame):  # noqa: ARG001 (signal handler signature)
    """SIGINT, SIGTERM, SIGHUP: end the run like Ctrl-C. The request is also recorded, for the
    run's next chunk boundary, in case the exception raised here is dropped (raised inside a
    finalizer: :mod:`reentry_mc.interrupts`)."""
    _ignore_signals()  # the clean-up that follows must not be interrupted again
    interrupts.request(signum)
    raise interrupts.Stopped(signum)


def _ignore_signals() -> None:
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_IGN)


def _cli_words(text: str, results: str | None = None) -> str:
    for pat, rep in _API_WORDS:
        text = re.sub(pat, rep, text)
    if results is not None:  # a parameter holding the results: the file the user gave
        text = re.sub(rf"\binvalid (?:{'|'.join(_RESULTS_ARGUMENTS)}):", lambda m: f"invalid {results}:", text)
    return text


def user_message(e: BaseException, a=None) -> str:
    """One line for the user, in the command line's terms (its options, its files, plain
    words); ``a``: the parsed arguments, whose RESULTS file an error about the results names."""
    from .errors import InvalidParameterError, OutputError, plain_os_error

    results = getattr(a, "results", None)
    if isinstance(e, InvalidParameterError) and getattr(e, "field", None) in _RESULTS_ARGUMENTS and results:
        return _cli_words(f"invalid {results}: {e.value} (allowed: {e.allowed})")

    if isinstance(e, OutputError):
        opt = OPTIONS.get(e.option, e.option)
        p = e.path
        return {
            "exists": f"{p} exists; use --force to replace it",
            "is_input": f"{p} ({opt}) is one of this command's inputs; it is never replaced, not even with --force",
            "duplicate": f"{p} ({opt}) is also another output of this command; give each output its own path",
            "inside_input": f"{p} ({opt}) lies inside an input folder of this command; choose a path outside it",
            "no_folder": f"{p} ({opt}): the folder {os.path.dirname(os.path.abspath(p))} does not exist",
            "is_folder": f"{p} ({opt}) is a folder; give a file name",
            "is_file": f"{p} ({opt}) is a file; this output is a folder",
        }.get(e.reason, _cli_words(str(e)))
    if isinstance(e, InvalidParameterError) and getattr(e, "field", None) in OPTIONS:
        return _cli_words(f"invalid {OPTIONS[e.field]}: {e.value} (allowed: {e.allowed})")
    if isinstance(e, OSError):
        return plain_os_error(e)
    return _cli_words(str(e).replace("\n", "; "), results)


def _vehicle(path, a=None):
    """The vehicle of --vehicle (the paper's without), with --trigger/--delay applied when ``a`` has them."""
    from .vehicle import Vehicle

    v = Vehicle.paper() if path is None else Vehicle.from_toml(path)
    trigger, delay = getattr(a, "trigger", None), getattr(a, "delay", None)
    if trigger is None and delay is None:
        return v
    return _with_deployment(v, trigger, delay)


def _with_deployment(v, trigger, delay):
    """``v`` with its [deployment] replaced by --trigger NAME[=VALUE] and --delay S (errors in the options' terms)."""
    from .errors import ReentryError
    from .vehicle import TRIGGER_KEYS

    d = v.deployment
    name, value = d["trigger"], d[TRIGGER_KEYS[d["trigger"]]]
    if trigger is not None:
        name, _, text = trigger.partition("=")
        if name not in TRIGGER_KEYS:
            raise ValueError(
                f"invalid --trigger: {trigger!r} (allowed: NAME or NAME=VALUE, NAME one of {', '.join(TRIGGER_KEYS)})"
            )
        try:
            value = float(text) if text else None
        except ValueError:
            raise ValueError(
                f"invalid --trigger: {trigger!r} (the value after '=' must be a number: m, s after entry, Mach or Pa)"
            ) from None
    try:
        return v.with_deployment(name, value, delay_s=d["delay_s"] if delay is None else delay)
    except ReentryError as e:
        opt = "--delay" if "delay_s" in str(e) else "--trigger"
        raise ValueError(f"invalid {opt}: {str(e).replace('deployment.', '[deployment] ')}") from None


# ====================================================================== commands
def _cmd_aero(a) -> int:
    import pandas as pd

    from . import aero
    from .results import Output, check_outputs, write_figure

    v = _vehicle(a.vehicle)
    tables = aero.coefficient_tables(v)
    names = list(tables)
    if a.plot:
        if os.path.isfile(a.plot):
            raise ValueError(f"invalid --plot: {a.plot} is a file; give a folder for the figures")
        targets = [os.path.join(a.plot, f"{name}.png") for name in names]
        if os.path.isdir(a.plot):
            check_outputs([Output(t, "plot") for t in targets], force=a.force, inputs=[a.vehicle])
    d = v.derived
    print(
        f"vehicle {v.name!r}: length {d['length_m']:.3f} m, d {d['reference_diameter_m']:.3f} m, "
        f"planform centroid {d['planform_centroid_m']:.4f} m, c.g. for trim at 90 deg {d['x_cg_trim_m']:.4f} m from the nose"
    )
    with pd.option_context(
        "display.width",
        200,
        "display.max_columns",
        20,
        "display.max_rows",
        100,
        "display.float_format",
        "{:.4f}".format,
    ):
        for name, t in tables.items():
            print(f"\n{name} (rows: alpha deg, columns: Mach)")
            print(t.to_string())
    if a.plot:
        from .plots.paper import coefficient_figures

        os.makedirs(a.plot, exist_ok=True)
        for name, fig in coefficient_figures(tables, x_cg_trim_m=d["x_cg_trim_m"], length_m=d["length_m"]).items():
            print(f"wrote {write_figure(fig, os.path.join(a.plot, f'{name}.png'), option='plot')}")
    return 0


def _cmd_nominal(a) -> int:
    from .results import Output, check_outputs, write_figure, write_frame
    from .simulation import run_nominal

    check_outputs(
        [Output(a.plot, "plot") if a.plot else None, Output(a.csv, "csv") if a.csv else None],
        force=a.force,
        inputs=[a.vehicle, a.wind],
    )
    v = _vehicle(a.vehicle, a)
    res = run_nominal(v, dt_s=a.dt, separation_side=a.side, model=a.model, wind=a.wind)
    d, s = res.deployment, res.summary
    trig = v.deployment
    if v.trajectory_summary:
        print(v.trajectory_summary)
    print(f"model {a.model}; status {d['status']}" + (f" ({d['status_detail']})" if d.get("status_detail") else ""))
    params = ", ".join(f"{k} {val:g}" for k, val in trig.items() if k != "trigger")
    print(f"trigger {trig['trigger']} ({params})")
    print(
        f"deployment at t = {d['t_deploy_s']:.2f} s, altitude {d['altitude_deploy_m']:.0f} m, speed {d['speed_deploy_m_s']:.1f} m/s, "
        f"Mach {d['mach_deploy']:.3f}, qbar {d['qbar_deploy_pa']:.0f} Pa"
    )
    print(
        f"rates at deployment: p {d['p_deploy_dps']:.2f}, q {d['q_deploy_dps']:.2f}, r {d['r_deploy_dps']:.2f} deg/s "
        f"(total {d['omega_deploy_dps']:.2f}); alpha {d['alpha_deploy_deg']:.2f} deg"
    )
    if trig["delay_s"] > 0:
        print(
            f"line stretch at t = {d['t_line_stretch_s']:.2f} s, altitude {d['altitude_line_stretch_m']:.0f} m, speed "
            f"{d['speed_line_stretch_m_s']:.1f} m/s, qbar {d['qbar_line_stretch_pa']:.0f} Pa; rates p {d['p_line_stretch_dps']:.2f}, "
            f"q {d['q_line_stretch_dps']:.2f}, r {d['r_line_stretch_dps']:.2f} deg/s; alpha {d['alpha_line_stretch_deg']:.2f} deg"
        )
    print(
        f"spin stop {s['t_spin_stop_s']:.1f} s; max qbar {s['qbar_max_pa']:.0f} Pa at {s['t_maxq_s']:.1f} s; subsonic from {s['t_subsonic_s']:.1f} s; "
        f"peak |r| {s['r_peak_dps']:.1f} deg/s"
    )
    if a.plot:
        from .plots.paper import rate_histories

        print(f"wrote {write_figure(rate_histories(res.history), a.plot, option='plot')}")
    if a.csv:
        print(f"wrote {write_frame(res.history, a.csv, option='csv', fmt='csv')}")
    return 0


def _parse_histories(text):
    if text is None:
        return None
    try:
        return (
            "all" if text == "all" else int(text) if text.isdigit() else [int(x) for x in text.split(",") if x.strip()]
        )
    except ValueError:
        raise ValueError(
            f"invalid --histories: {text!r} (allowed: 'all', k for the first k samples, or indices i,j,k)"
        ) from None


def _cmd_run(a) -> int:
    from .montecarlo import DEFAULT_CHUNK, run_dispersions

    v = _vehicle(a.vehicle, a)
    hist = _parse_histories(a.histories)
    if a.design == "random" and (a.sobol_base is not None or a.second_order):
        raise ValueError("invalid --sobol-base/--second-order: they apply to --design sobol")
    if a.design == "sobol" and a.sobol_base is None:
        raise ValueError(
            "invalid --design sobol: give --sobol-base N (a power of 2, e.g. 256); n then follows from the design"
        )
    if a.design == "sobol" and a.scheduler:
        raise ValueError("invalid --scheduler: --design sobol is not supported yet in a distributed run")
    if a.resume and not a.scheduler:
        raise ValueError("invalid --resume: resuming applies to a distributed run (--scheduler)")
    if a.until is None and a.max_n is not None:
        raise ValueError("invalid --max-n: it caps a run with a stop rule (--until)")
    if a.until is not None and a.n is not None:
        raise ValueError("invalid -n: with --until the run stops by its rule; cap it with --max-n")
    client = cluster = None
    if a.scheduler:
        client, cluster = _dask_client(a.scheduler)
    try:
        run_dispersions(
            n=a.n,
            seed=a.seed,
            vehicle=v,
            dispersions=a.dispersions,
            out=a.output,
            histories=hist,
            threads=a.threads,
            progress=not a.quiet,
            dt_s=a.dt,
            trajectory_dt_s=a.trajectory_dt,
            chunk_size=DEFAULT_CHUNK if a.chunk_size is None else a.chunk_size,
            return_frame=False,
            force=a.force,
            client=client,
            block_size=a.block_size,
            resume=a.resume,
            design=a.design,
            sobol_base=a.sobol_base,
            second_order=a.second_order,
            until=a.until,
            scheme=a.scheme,
            max_n=a.max_n,
            model=a.model,
            wind=a.wind,
            announce=None if a.quiet else lambda line: print(line, file=sys.stderr, flush=True),
        )
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    import pyarrow.parquet as pq

    # only the two columns the summary needs, status dictionary-encoded: memory stays flat in n
    df = pq.read_table(a.output, columns=["status", "r_deploy_dps"], read_dictionary=["status"]).to_pandas()
    print(f"wrote {a.output} ({len(df)} samples)")
    met = True
    if a.until is not None:
        met = _print_until(a.output)
    _print_yaw(df)
    if not met:
        print(
            f"reentry-mc: the rule {a.until!r} was not met within --max-n samples (exit code {EXIT_UNTIL_NOT_MET}); "
            "raise --max-n to run on",
            file=sys.stderr,
        )
        return EXIT_UNTIL_NOT_MET
    return 0


def _print_until(path) -> bool:
    """Print where and why a run with a stop rule stopped; True when its rule was met."""
    import math

    from .results import read_metadata
    from .stats.stopping import REASONS, parse_until

    u = read_metadata(path).get("until") or {}
    rule = parse_until(u["rule"])
    width = rule.width_text(u.get("width_at_stop", math.nan)) if u.get("rank") else "- (no bound yet)"
    seq = u.get("sequential") or {}
    design = (
        f"; the bound x({u['rank']}) is the repeated one of look {seq['look']} of {seq['looks']} (fixed n: "
        f"x({seq['fixed_n_rank']})): it keeps confidence {rule.confidence:g} at whatever look the run stops "
        f"(docs/verification.md)"
        if seq and u.get("rank")
        else ""
    )
    print(
        f"stopped at n = {u.get('stopped_at')}: {u.get('reason')} ({u['rule']}: bound {u.get('bound', math.nan):.4g}, "
        f"estimate {u.get('estimate', math.nan):.4g}, {u.get('mode')} width {width}; checked every "
        f"{u.get('check_every')} samples, max n {u.get('max_n')}{design})"
    )
    return u.get("reason") == REASONS[0]


def _dask_client(address: str):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ValueError(
            "invalid --scheduler: dask.distributed is not installed (pip install 'reentry-mc[dask]')"
        ) from None
    if address.startswith("local"):
        k = address.partition(":")[2]
        if k and not k.isdigit():
            raise ValueError(
                f"invalid --scheduler: {address!r} (allowed: an address such as tcp://host:8786, or local[:N])"
            )
        import logging

        cluster = LocalCluster(
            n_workers=int(k or os.cpu_count() or 1),
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            silence_logs=logging.ERROR,
        )
        return Client(cluster), cluster
    return Client(address, timeout="20s"), None


def _parse_thresholds(text):
    """The --thresholds list (deg/s), or None for the thresholds chosen from the run."""
    import math

    if text is None:
        return None
    try:
        out = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        out = []
    if not out or not all(math.isfinite(x) for x in out):
        raise ValueError(
            f"invalid --thresholds: {text!r} (allowed: numbers in deg/s separated by commas, e.g. 30,60,90)"
        )
    return out


def _print_yaw(df, thresholds=None) -> None:
    import pandas as pd

    from .stats import yaw_rate_statistics

    counts = df["status"].value_counts().to_dict()
    print("status: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    if counts.get("ok", 0) == 0:
        print("no sample reached deployment: no statistics")
        return
    t = yaw_rate_statistics(df, thresholds=thresholds)
    with pd.option_context("display.width", 160, "display.float_format", "{:.4g}".format):
        print(
            "yaw rate |r| at parachute deployment (95% confidence intervals; percentiles over the ok samples, estimator "
            f"{t.attrs['percentile_estimator']}):"
        )
        print(t.to_string(index=False))
        print(f"exceedance: {t.attrs['exceedance']}")


def _cmd_stats(a) -> int:
    import pandas as pd

    from .results import read_results
    from .stats import deployment_statistics

    thresholds = _parse_thresholds(a.thresholds)
    df = read_results(a.results)
    md = df.attrs
    if "study" in md:
        return _print_study_stats(a.results, df, a.all)
    print(f"{a.results}: reentry-mc {md.get('version')}, seed {md.get('seed')}, n {md.get('n')}, dt {md.get('dt_s')} s")
    _print_yaw(df, thresholds)
    if a.all and (df["status"] == "ok").any():
        t = deployment_statistics(df)
        with pd.option_context("display.width", 200, "display.max_rows", 500, "display.float_format", "{:.4g}".format):
            print("\nall deployment quantities (percentiles over the ok samples, NumPy's 'linear' estimator):")
            print(t.to_string(index=False))
    return 0


def _study_head(path, md) -> str:
    st = md["study"]
    D, E = len(st["design_points"]), len(st["epistemic_points"])
    return (
        f"{path}: a study ({st.get('name')!r}, reentry-mc {md.get('version')}): {D} design point(s) x {E} epistemic "
        f"point(s), {st['n']} samples per point, all on the same samples (seed {st['seed']})"
    )


def _print_study_stats(path, df, everything: bool) -> int:
    import pandas as pd

    from .stats.study import point_statistics

    if everything:
        raise ValueError(
            "invalid --all: a study holds many runs; 'reentry-mc stats' prints |r| per point (for every quantity of "
            "one point, read it with rm.read_results and select design_point and epistemic_point)"
        )
    print(_study_head(path, df.attrs))
    t = point_statistics(df)
    with pd.option_context("display.width", 220, "display.max_rows", 1000, "display.float_format", "{:.4g}".format):
        print("yaw rate |r| at deployment per point (deg/s; P99 with its 95% confidence interval):")
        print(t.to_string(index=False))
    print(
        f"verdict per design point: reentry-mc verify {path} --limits LIMITS; report: reentry-mc report {path} -o "
        "study.html --limits LIMITS"
    )
    return 0


def _cmd_study(a) -> int:
    from .study_run import run_study

    client = cluster = None
    if a.scheduler:
        client, cluster = _dask_client(a.scheduler)
    elif a.block_size is not None:
        raise ValueError("invalid --block-size: it sets the samples per Dask task (--scheduler)")
    try:
        run_study(
            a.study,
            a.output,
            threads=a.threads,
            progress=not a.quiet,
            force=a.force,
            client=client,
            block_size=a.block_size,
            return_frame=False,
            announce=None if a.quiet else lambda line: print(line, file=sys.stderr, flush=True),
        )
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    from .results import read_results

    df = read_results(a.output, columns=["design_point", "epistemic_point", "sample", "status", "r_deploy_dps"])
    st = df.attrs["study"]
    D, E = len(st["design_points"]), len(st["epistemic_points"])
    print(f"wrote {a.output} ({D * E} points x {st['n']} samples = {len(df)} rows)")
    from .stats.study import point_statistics

    t = point_statistics(df)
    for d, g in t.groupby("design_point", sort=True):
        p99 = g["P99"] if "P99" in g else None
        rng = "-" if p99 is None or p99.isna().all() else f"{p99.min():.4g} - {p99.max():.4g}"
        print(
            f"design point {d} ({g['design'].iloc[0]}): P99 of |r| at deployment {rng} deg/s over {E} epistemic point(s)"
        )
    print(
        f"next: reentry-mc verify {a.output} --limits LIMITS; reentry-mc report {a.output} -o study.html --limits LIMITS"
    )
    return 0


def _cmd_verify_study(a, lim, md) -> int:
    from .stats.study import ROBUST_PASS, verify_study
    from .stats.verdict import NOT_ENOUGH

    v = verify_study(a.results, lim, coverage=a.coverage, confidence=a.confidence)
    if a.posterior is not None:
        from .posterior import read_posterior
        from .stats.calibration import posterior_verdict

        v.posterior = posterior_verdict(v, read_posterior(a.posterior), md["study"])
    print(_study_head(a.results, md) + "; a failed sample counts as outside every limit")
    src = "options" if (a.coverage is not None or a.confidence is not None) else a.limits
    sys.stdout.write(v.text().replace("requirement:", f"requirement ({src}):", 1))
    if v.verdict == NOT_ENOUGH:
        return EXIT_NOT_ENOUGH
    return 0 if v.verdict == ROBUST_PASS else EXIT_FAIL


def _fmt(x, unit: str = "") -> str:
    import math

    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "+inf (failed samples)" if x > 0 else "-inf (failed samples)"
    return f"{x:.4g}" + (f" {unit}" if unit and unit != "-" else "")


def _cmd_verify(a) -> int:
    from .stats.verdict import NOT_ENOUGH, PASS, read_limits, required_n, verify

    if a.required_n:
        if a.results is not None:
            raise ValueError(
                "invalid --required-n: it takes no results file (give --coverage, --confidence, or --limits)"
            )
        req = read_limits(a.limits).requirement if a.limits else None
        cov = a.coverage if a.coverage is not None else (req.coverage if req else None)
        conf = a.confidence if a.confidence is not None else (req.confidence if req else None)
        if cov is None or conf is None:
            raise ValueError(
                "invalid --required-n: give --coverage and --confidence (e.g. --coverage 0.99 --confidence 0.90), or --limits"
            )
        k = 0 if a.failures is None else a.failures
        n = required_n(cov, conf, k)
        print(f"required n: {n}")
        print(
            f"  smallest n with P(Binomial(n, 1 - {cov:g}) <= {k}) <= 1 - {conf:g}: with at most {k} of n samples outside a limit "
            f"(failed samples included), n = {n} samples demonstrate coverage {cov:g} at confidence {conf:g}"
        )
        return 0
    if a.results is None or a.limits is None:
        raise ValueError("invalid verify: give RESULTS --limits LIMITS (or --required-n --coverage C --confidence C)")
    if a.posterior is not None and a.results == a.posterior:
        raise ValueError("invalid --posterior: it is the study itself; give the file of reentry-mc calibrate")
    if a.failures is not None:
        raise ValueError("invalid --failures: it applies to --required-n")
    import pandas as pd

    from .results import read_metadata

    lim = read_limits(a.limits)
    md = read_metadata(a.results)
    if "study" in md:
        return _cmd_verify_study(a, lim, md)
    if a.posterior is not None:
        raise ValueError(
            f"invalid --posterior: {a.results} is a results file of one run; a posterior weighs the epistemic points "
            "of a study (reentry-mc study, then reentry-mc calibrate)"
        )
    t = verify(a.results, lim, coverage=a.coverage, confidence=a.confidence)  # reads only the columns it needs
    at = t.attrs
    cov, conf = at["coverage"], at["confidence"]
    allowed = 1.0 - cov
    print(
        f"{a.results}: {at['n']} samples (reentry-mc {md.get('version')}, seed {md.get('seed')}), {at['n_failed']} failed "
        f"(a failed sample counts as outside every limit)"
    )
    src = "options" if (a.coverage is not None or a.confidence is not None) else a.limits
    print(
        f"requirement ({src}): at least {cov:.6g} of the cases inside every limit, shown with confidence {conf:.6g}; "
        f"rates (*_dps) are bounded in magnitude |x|"
    )
    stop = at.get("sequential")
    if stop is not None:
        print(_stopped_text(stop, conf))
    digits = max(_digits_apart(float(r.cp_upper), allowed) for r in t.itertuples())  # for the verdict line
    rows = []
    order = [len(t) - 1] + list(range(len(t) - 1))  # all limits jointly first: the verdict; then limit by limit
    for _, r in t.iloc[order].iterrows():
        every = pd.isna(r["min"]) and pd.isna(r["max"])  # the joint row of several limits
        limit = "inside every limit" if every else _limit_text(r)
        tol = "-" if r.side == "either" or every else _fmt(r.tolerance_bound, r.unit)
        rank = "-" if pd.isna(r["rank"]) else f"x({int(r['rank'])})"
        rows.append(
            {
                "quantity": r.statistic,
                "limit": limit,
                "side": r.side,
                "outside": int(r.n_outside),
                "fraction": f"{r.fraction_outside:.4g}",
                f"CP upper {at['confidence_used']:.6g}": f"{r.cp_upper:.{_digits_apart(r.cp_upper, allowed)}g}",
                f"tolerance bound {cov:.6g}/{at['confidence_used']:.6g}": tol,
                "rank": rank,
                "verdict": r.verdict,
            }
        )
    with pd.option_context("display.width", 240, "display.max_columns", 20, "display.max_colwidth", 40):
        print(pd.DataFrame(rows).to_string(index=False))
    print(
        f"allowed fraction outside: {allowed:.{digits}g} (PASS when the CP upper bound is at most it, i.e. at most n - r "
        f"samples are outside, the tolerance bound inside the limit); 'joint' counts the samples outside at least one "
        f"limit once, and decides; a two-sided limit is judged on the fraction outside either side (its 'either' row)"
    )
    verdict = at["verdict"]
    if verdict == NOT_ENOUGH:
        print(
            f"verdict: {verdict}: {at['n']} samples; at least {at['required_n']} are needed to demonstrate coverage {cov:.4g} at "
            f"confidence {conf:.4g} (reentry-mc verify --required-n --coverage {cov:g} --confidence {conf:g})"
        )
        return EXIT_NOT_ENOUGH
    joint = t.iloc[-1]
    if verdict == PASS:
        print(
            f"verdict: PASS: {int(joint.n_outside)} of {at['n']} samples outside at least one limit; at least {cov:.6g} of "
            f"the cases are inside every limit, shown with confidence {conf:.6g} (all {len(t)} checks)"
        )
        return 0
    failed = [
        r.statistic + (f" ({r.side})" if r.side != "max" else "")
        for _, r in t.iloc[:-1].iterrows()
        if r.verdict != PASS
    ]
    why = (
        f"; failing alone: {', '.join(failed)}" if failed else "; each limit passes alone, but not all of them at once"
    )
    print(
        f"verdict: FAIL: {int(joint.n_outside)} of {at['n']} samples ({joint.fraction_outside:.4g}) outside at least one "
        f"limit, CP upper bound {joint.cp_upper:.{digits}g} > {allowed:.{digits}g}{why}"
    )
    return EXIT_FAIL


def _limit_text(r) -> str:
    import pandas as pd

    unit = "" if r.unit in ("", "-") else f" {r.unit}"
    if not pd.isna(r["min"]) and not pd.isna(r["max"]):
        return f"in [{r['min']:g}, {r['max']:g}]{unit}"
    if not pd.isna(r["max"]):
        return f"<= {r['max']:g}{unit}"
    return f">= {r['min']:g}{unit}"


def _digits_apart(x: float, ref: float, start: int = 4, most: int = 12) -> int:
    """Significant digits that show x and ref apart (``start`` when they already differ; at
    most ``most``: closer values print alike, and equal ones equal)."""
    import math

    if not (math.isfinite(x) and math.isfinite(ref)):
        return start
    return next((d for d in range(start, most + 1) if f"{x:.{d}g}" != f"{ref:.{d}g}"), most)


def _stopped_text(stop: dict, confidence: float) -> str:
    """The line that says how the bounds of a run that stopped by its rule account for its looks."""
    rank = "no rank at this look" if stop["rank"] is None else f"rank x({stop['rank']})"
    fixed = "" if stop["fixed_n_rank"] is None else f" in place of the fixed-n x({stop['fixed_n_rank']})"
    older = "" if stop["spending_recorded"] else " (the file predates the design's record: it applies to any stop)"
    return (
        f"stop rule {stop['rule']}: {stop['reason']} at n = {stop['stopped_at']}, look {stop['look']} of {stop['looks']} "
        f"(every {stop['check_every']} samples up to max n {stop['max_n']}); the bounds hold at whatever look the run "
        f"stopped: repeated confidence bounds over those looks (error spending {stop['spending']}, exact binomial "
        f"crossing probabilities; docs/verification.md): confidence {confidence:.6g} over all the looks asks this look "
        f"for {stop['look_confidence']:.6g}, {rank}{fixed}{older}"
    )


def _parse_samples(text: str) -> list[int]:
    try:
        out = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        out = []
    if not out:
        raise ValueError(f"invalid --sample: {text!r} (allowed: a sample index i, or indices i,j,k)")
    return out


def _parse_point(text: str) -> tuple[int, int]:
    parts = [x.strip() for x in text.split(",")]
    try:
        nums = [int(x) for x in parts]
    except ValueError:
        nums = []
    if len(nums) not in (1, 2) or any(x < 0 for x in nums):
        raise ValueError(
            f"invalid --point: {text!r} (allowed: D,E: the design point and the epistemic point of a study, or D alone "
            "for a study without epistemic axes)"
        )
    return nums[0], nums[1] if len(nums) == 2 else 0


def _cmd_replay(a) -> int:
    from .replays import replay
    from .results import replays_path

    if (a.sample is None) == (a.worst is None):
        raise ValueError("invalid reentry-mc replay: give --sample I[,J,...] or --worst K --by COLUMN")
    if a.sample is not None and (a.by is not None or a.lowest):
        raise ValueError("invalid --by/--lowest: they apply to --worst")
    point = _parse_point(a.point) if a.point is not None else None
    out = a.output if a.output is not None else replays_path(a.results)
    if a.output is None and point is not None:  # a study's points share sample indices: a folder per point
        out = replays_path(a.results.rstrip("/\\") + f".point-d{point[0]:05d}-e{point[1]:05d}")
    kw = dict(out=out, force=a.force, plot=not a.no_plot, threads=a.threads, point=point)
    if a.worst is not None:
        reps = replay(a.results, worst=a.worst, by=a.by or "r_deploy_dps", lowest=a.lowest, **kw)
    else:
        reps = replay(a.results, _parse_samples(a.sample), **kw)
    for r in reps:
        row = r.row.iloc[0]
        state = (
            f"|r| at deployment {abs(float(row['r_deploy_dps'])):.4g} deg/s at t = {float(row['t_deploy_s']):.2f} s"
            if row["status"] == "ok"
            else f"status {row['status']} ({row['status_detail']})"
        )
        by = a.by or "r_deploy_dps"
        extra = "" if a.worst is None or by in ("r_deploy_dps",) else f", {by} {float(row[by]):.6g}"
        print(
            f"{'' if point is None else f'point ({point[0]}, {point[1]}) '}sample {r.sample} ({r.selected_by}): rerun identical to the file's row ({len(r.columns)} columns bit for bit); "
            f"{state}{extra}; {len(r.history)} history points"
        )
    files = [f for r in reps for f in (r.files.get("history"), r.files.get("plot")) if f]
    print(
        f"wrote {len(files)} files in {out}/ (a history parquet{' and a rate plot' if not a.no_plot else ''} per sample) and "
        f"{os.path.join(out, 'index.parquet')}"
    )
    return 0


def _show_warnings(caught) -> None:
    """Warnings recorded during a command: a flight's (:class:`reentry_mc.flights.FlightWarning`)
    one line each on stderr in the command line's terms, any other as Python shows it."""
    import warnings

    from .flights import FlightWarning

    seen = set()
    for w in caught:
        text = str(w.message)
        if not issubclass(w.category, FlightWarning):
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        elif text not in seen:
            seen.add(text)
            print(f"reentry-mc: warning: {_cli_words(text)}", file=sys.stderr)


def _cmd_compare(a) -> int:
    import warnings

    from .flight_section import figure_png, page_html, text
    from .flights import FlightWarning
    from .plots.flights import flight_comparison
    from .results import Output, check_outputs, write_figure, write_text
    from .stats.compare import compare

    hist = a.results.rstrip("/\\") + ".histories"
    check_outputs(
        [Output(a.output, "out") if a.output else None, Output(a.plot, "plot") if a.plot else None],
        force=a.force,
        inputs=[a.results, hist, a.flight],
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FlightWarning)
        table = compare(a.results, a.flight, deploy_time_s=a.deploy_time)
    _show_warnings(caught)
    sys.stdout.write(text(table))
    if a.output:
        print(f"wrote {write_text(a.output, page_html(table, figure_png(flight_comparison(table))))}")
    if a.plot:
        print(f"wrote {write_figure(flight_comparison(table), a.plot, option='plot')}")
    return 0


def _cmd_calibrate(a) -> int:
    import warnings

    from .flights import FlightWarning
    from .stats.calibration import calibrate

    quantities = None
    if a.quantities:
        quantities = [q.strip() for q in a.quantities.split(",") if q.strip()]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FlightWarning)
        cal = calibrate(
            a.study,
            a.flights,
            design_point=a.design_point,
            quantities=quantities,
            level=a.level,
            out=a.output,
            force=a.force,
        )
    _show_warnings(caught)
    sys.stdout.write(cal.text())
    print(
        f"wrote {cal.path} (the posterior weight of every epistemic point); next: reentry-mc verify {a.study} "
        f"--limits LIMITS --posterior {cal.path}"
    )
    return 0


def _cmd_report(a) -> int:
    import warnings

    from .flights import FlightWarning
    from .report import build_report

    if a.deploy_time is not None and a.flight is None:
        raise ValueError("invalid --deploy-time: it applies to --flight")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FlightWarning)
        out = build_report(
            a.results,
            a.output,
            table_csv=a.table,
            table_parquet=a.table_parquet,
            force=a.force,
            limits=a.limits,
            thresholds=_parse_thresholds(a.thresholds),
            flight=a.flight,
            deploy_time_s=a.deploy_time,
            posterior=a.posterior,
        )
    _show_warnings(caught)
    verdict = "" if out["verdict"] is None else f"; verdict: {out['verdict']}"
    if "shape" in out:  # a study
        D, E = out["shape"]
        print(f"wrote {out['html']} (a study: {D} design x {E} epistemic points, {out['n']} samples each{verdict})")
        return 0
    print(f"wrote {out['html']} ({out['n']} samples, {out['n_failed']} not ok{verdict})")
    for k in ("table_csv", "table_parquet"):
        if out.get(k):
            print(f"wrote {out[k]}")
    return 0


def _cmd_dispersions(a) -> int:
    from .dispersions import default_toml
    from .results import Output, check_outputs, write_text

    if a.output:
        check_outputs([Output(a.output, "out")], force=a.force, inputs=[a.vehicle])
    text = default_toml(_vehicle(a.vehicle))
    if a.output:
        print(f"wrote {write_text(a.output, text)}")
    else:
        sys.stdout.write(text)
    return 0


def _cmd_vehicle(a) -> int:
    from .results import Output, check_outputs, write_text
    from .vehicle import Vehicle

    if a.vehicle_command == "steps":
        from .step_study import study_steps

        v = Vehicle.from_toml(a.file) if a.file else Vehicle.paper()
        st = study_steps(
            v,
            n=a.n,
            seed=a.seed,
            dt_s=a.dt,
            trajectory_dt_s=a.trajectory_dt,
            tolerance_dps=a.tolerance,
            tolerance_s=a.time_tolerance,
            threads=a.threads,
            model=a.model,
        )
        text = st.text()
        if a.file:
            text = text.replace(f"vehicle {v.name!r}, model", f"vehicle {v.name!r} ({a.file}), model", 1)
        sys.stdout.write(text)
        return 0 if st.passed else EXIT_FAIL
    if a.vehicle_command == "check":
        if a.template or a.output:
            raise ValueError(
                "invalid --template/-o: they apply to 'reentry-mc vehicle --template', not to 'vehicle check'"
            )
        v = Vehicle.from_toml(a.file)
        text = v.check().text()
        sys.stdout.write(text.replace(f"vehicle {v.name!r}: valid", f"vehicle {v.name!r} ({a.file}): valid", 1))
        return 0
    if not a.template:
        if a.output:
            raise ValueError("invalid -o/--output: it applies to 'reentry-mc vehicle --template'")
        raise ValueError(
            "invalid reentry-mc vehicle: give --template (a commented vehicle file), 'check FILE' or 'steps [FILE]'"
        )
    if a.output:
        check_outputs([Output(a.output, "out")], force=a.force)
    text = Vehicle.template()
    if a.output:
        print(f"wrote {write_text(a.output, text)}")
    else:
        sys.stdout.write(text)
    return 0


# ====================================================================== parser
class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors, like every other error of the command line."""

    def error(self, message):
        self.exit(EXIT_ERROR, f"reentry-mc: error: {message} (see {self.prog} --help)\n")


def _sub(sub, name: str, help_: str, description: str, examples: list[str]):
    epilog = "examples:\n" + "\n".join(f"  {e}" for e in examples)
    return sub.add_parser(
        name, help=help_, description=description, epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter
    )


def _model_options(s) -> None:
    s.add_argument(
        "--model",
        choices=("7state", "6dof"),
        default="7state",
        help="equations of motion: 7state, the paper's aeroballistic model (default), or 6dof, the coupled quaternion model "
        "(docs/six_dof.md)",
    )
    s.add_argument(
        "--wind",
        metavar="CSV",
        default=None,
        help="wind profile for --model 6dof: a CSV file with altitude_m, wind_east_m_s, wind_north_m_s (the air's velocity), "
        "or 'calm' (default); the 7-state model has no wind",
    )


def _deployment_options(s) -> None:
    s.add_argument(
        "--trigger",
        metavar="NAME[=VALUE]",
        default=None,
        help="deployment trigger, replacing the vehicle's [deployment]: pressure_altitude[=ALTITUDE_M] (the paper's switch, "
        "4572 m), altitude=M, time=S (after the entry interface), mach=M or dynamic_pressure=PA (below the value on the "
        "descent after the maximum); docs/model.md section 2a",
    )
    s.add_argument(
        "--delay",
        type=float,
        default=None,
        metavar="S",
        help="delay from the trigger to line stretch, s (default: the vehicle's, 0 without [deployment]); the results gain "
        "the state at line stretch",
    )


#: The --deploy-time help of `compare` and `report`.
_DEPLOY_TIME_HELP = (
    "the deployment on the flight's clock, s (in place of the flight file's deploy column or deploy_time_s line)"
)
#: The --dt help of `run` and `nominal` (the paper vehicle's step is its [integration] dt_s).
DT_HELP = (
    "attitude RK4 step, s (default: the vehicle's [integration] dt_s, 0.08 for the paper vehicle, else 0.05; "
    "twice it in the near-vacuum entry and, for the paper vehicle, in the slow descent while |r| < 100 deg/s)"
)


#: The --thresholds help of `stats` and `report`.
THRESHOLDS_HELP = (
    "|r| thresholds of the exceedance probabilities P(|r| > T), deg/s, separated by commas (default: chosen from "
    "the run, round numbers near its P50, P90, P99 and P99.9)"
)


def build_parser() -> argparse.ArgumentParser:
    from . import _core

    p = _Parser(
        prog="reentry-mc",
        description="Monte Carlo re-entry attitude dynamics of a sounding-rocket payload to parachute deployment.",
        epilog="examples:\n  reentry-mc run -n 10000 -o runs.parquet\n  reentry-mc report runs.parquet -o report.html\n"
        "run 'reentry-mc COMMAND --help' for the options of a command.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"reentry-mc {_core.__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    vehicle_help = "vehicle TOML file (default: the built-in paper vehicle)"
    force_help = "replace existing outputs (never the command's own inputs)"

    s = _sub(
        sub,
        "run",
        "run a Monte Carlo dispersion study to a parquet file",
        "Sample the dispersions, run every sample from the entry interface to parachute deployment in parallel, and "
        "stream one row per sample to a parquet file (written under a temporary name, renamed when complete). Prints "
        "what is dispersed and where each spread came from, then the yaw-rate statistics at deployment. Exit code: 0 "
        "done, 2 bad input, 6 with --until when the run stopped at --max-n before its rule was met (the file is "
        "written), 128 + the signal when stopped by one (no file left).",
        [
            "reentry-mc run -n 10000 -o runs.parquet",
            "reentry-mc run -n 2000 -o mine.parquet --vehicle my.toml --dispersions my_dispersions.toml --histories 100",
            "reentry-mc run --until 'r_deploy_dps:p99/90 rel 0.02' --max-n 50000 -o runs.parquet",
        ],
    )
    s.add_argument(
        "-n",
        type=int,
        default=None,
        help="number of samples, >= 1 (default 10000; with --design sobol it follows from the design)",
    )
    s.add_argument("-o", "--output", required=True, help="output parquet file (a dataset folder with --scheduler)")
    s.add_argument("--seed", type=int, default=0, help="random seed (default 0); sample i depends only on (seed, i)")
    s.add_argument("--vehicle", help=vehicle_help)
    s.add_argument(
        "--dispersions",
        help="dispersions TOML file: the parameters it names get its spreads, the others keep their "
        "default spread unless it sets base = \"nominal\" (see 'reentry-mc dispersions')",
    )
    s.add_argument(
        "--histories",
        help="keep decimated time histories (in OUTPUT.histories/): 'all', k (the first k samples) or indices i,j,k",
    )
    s.add_argument(
        "--threads", type=int, default=None, help="worker threads (default: all cores); results do not depend on it"
    )
    s.add_argument("--dt", type=float, default=None, help=DT_HELP)
    s.add_argument(
        "--trajectory-dt",
        type=float,
        default=None,
        help="trajectory RK4 step, s (default: the vehicle's [integration] trajectory_dt_s, else 0.2)",
    )
    s.add_argument(
        "--scheme",
        choices=tuple(_core.scheme_names()),
        default=None,
        help="numerical scheme: scheduled (default: the step schedule of docs/convergence.md) or legacy "
        "(reentry-mc 0.1.0's uniform step: with a 0.1.0 file's --dt it reproduces its rows to a few ulp)",
    )
    s.add_argument(
        "--chunk-size",
        type=int,
        default=None,
        help="samples per call into the core (default: one block of the sampler); results do not depend on it",
    )
    s.add_argument("--force", action="store_true", help=force_help)
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar and no dispersion summary")
    s.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster (tcp://host:8786, or local[:N] for N local workers); "
        "the output is then a dataset folder",
    )
    s.add_argument("--block-size", type=int, default=None, help="samples per Dask task (default 2048)")
    s.add_argument(
        "--resume", action="store_true", help="with --scheduler: run only the blocks missing from the output folder"
    )
    s.add_argument(
        "--design",
        choices=("random", "sobol"),
        default="random",
        help="random: independent samples (default); sobol: a Saltelli design for Sobol sensitivity indices",
    )
    s.add_argument(
        "--sobol-base",
        type=int,
        default=None,
        metavar="N",
        help="with --design sobol: base sample count, a power of 2; n = N (D + 2) for D dispersed parameters",
    )
    s.add_argument(
        "--second-order",
        action="store_true",
        help="with --design sobol: also the rows for second-order indices, n = N (2D + 2)",
    )
    s.add_argument(
        "--until",
        metavar="RULE",
        help="stop when the answer is tight enough: QUANTITY:pCOVERAGE/CONFIDENCE rel|abs WIDTH, "
        "e.g. 'r_deploy_dps:p99/90 rel 0.02' (the 90%%-confidence upper tolerance bound of |r| for 99%% coverage within "
        "2%% of the P99 estimate); checked every 1024 samples and at --max-n, the bound a repeated one that keeps its "
        "confidence at whatever check the run stops (docs/verification.md); no -n. Exit code 6 when it stops at "
        "--max-n without meeting the rule (the file is written and complete)",
    )
    s.add_argument(
        "--max-n", type=int, default=None, metavar="N", help="with --until: the most samples to run (default 100000)"
    )
    _model_options(s)
    _deployment_options(s)
    s.set_defaults(func=_cmd_run)

    s = _sub(
        sub,
        "study",
        "run a study: every design point at every epistemic point, all on the same samples",
        "Read a study file (TOML: [study] vehicle, dispersions, n, seed; [design.AXIS] the designer's choices; "
        "[epistemic.AXIS] what nobody knows: alternatives or intervals; docs/studies.md), validate every point, and run "
        "each point as an ordinary dispersion run on the same aleatory samples (sample i has the same uniforms at every "
        "point: its rows equal 'reentry-mc run' on that point's vehicle and dispersions). Writes one dataset folder, "
        "partitioned by point, with the columns design_point and epistemic_point before every column of a run and the "
        "resolved study in its metadata. Then 'reentry-mc verify' gives each design point its robust verdict and "
        "'reentry-mc report' the verdict table, trade plots and p-boxes.",
        [
            "reentry-mc study examples/study_deployment.toml -o study.ds   # then: reentry-mc verify study.ds --limits LIMITS",
            "reentry-mc study study.toml -o study.ds --force -q",
            "reentry-mc study study.toml -o study.ds --scheduler local:2",
        ],
    )
    s.add_argument("study", help="the study TOML file")
    s.add_argument("-o", "--output", required=True, help="output dataset folder")
    s.add_argument(
        "--threads", type=int, default=None, help="worker threads (default: all cores); results do not depend on it"
    )
    s.add_argument("--force", action="store_true", help=force_help)
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar and no summary line")
    s.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster (tcp://host:8786, or local[:N] for N local workers): one task per block of a point",
    )
    s.add_argument(
        "--block-size", type=int, default=None, help="with --scheduler: samples per Dask task (default 2048)"
    )
    s.set_defaults(func=_cmd_study)

    s = _sub(
        sub,
        "stats",
        "statistics at deployment of a results file",
        "Print the yaw-rate statistics at deployment (mean, std, percentiles with 95% confidence intervals, exceedance "
        "probabilities) of a results file or dataset folder.",
        [
            "reentry-mc stats runs.parquet",
            "reentry-mc stats runs.parquet --all",
            "reentry-mc stats runs.parquet --thresholds 30,60,90",
        ],
    )
    s.add_argument("results", help="results parquet file (or dataset folder)")
    s.add_argument("--all", action="store_true", help="also every other deployment quantity")
    s.add_argument("--thresholds", metavar="T1,T2,...", default=None, help=THRESHOLDS_HELP)
    s.set_defaults(func=_cmd_stats)

    s = _sub(
        sub,
        "verify",
        "verify a results file against a limits file: PASS / FAIL / NOT ENOUGH SAMPLES",
        "For all limits of the limits file jointly (TOML: [requirement] coverage and confidence, [limits] QUANTITY = "
        "{ min = .., max = .. }), then for each, print the observed fraction of samples outside, its one-sided "
        "Clopper-Pearson upper bound at the confidence, the one-sided order-statistic tolerance bound of the quantity for "
        "the coverage at the confidence (with its rank), and the verdict: PASS when at least the coverage of the cases "
        "are inside every limit, shown with the confidence. Rates (*_dps) are bounded in magnitude; a failed sample counts "
        "as outside every limit; a two-sided limit is judged on the fraction outside either side; a run that stopped by "
        "its rule (run --until) is judged with bounds that hold at whatever look it stopped. Exit code: 0 pass, 3 fail, "
        "4 not enough samples (2 bad input). With --required-n: the sample count a requirement needs.",
        [
            "reentry-mc verify runs.parquet --limits limits.toml",
            "reentry-mc verify --required-n --coverage 0.99 --confidence 0.90 --failures 1",
        ],
    )
    s.add_argument("results", nargs="?", default=None, help="results parquet file (or dataset folder)")
    s.add_argument(
        "--limits",
        metavar="TOML",
        help="limits file: [requirement] coverage, confidence; [limits] quantity = { min, max }",
    )
    s.add_argument(
        "--coverage",
        type=float,
        default=None,
        help="fraction of cases that must be inside every limit, in (0, 1), e.g. 0.99 (overrides the limits file's)",
    )
    s.add_argument(
        "--confidence",
        type=float,
        default=None,
        help="confidence of the demonstration, in (0, 1), e.g. 0.90 (overrides the limits file's)",
    )
    s.add_argument(
        "--required-n",
        action="store_true",
        help="print the smallest sample count that can demonstrate the requirement "
        "(ln(1 - confidence) / ln(coverage) for no failure)",
    )
    s.add_argument(
        "--failures",
        type=int,
        default=None,
        metavar="K",
        help="with --required-n: samples allowed outside the limit (default 0)",
    )
    s.add_argument(
        "--posterior",
        metavar="PARQUET",
        default=None,
        help="a study's posterior (reentry-mc calibrate): also print, per design point, the posterior probability "
        "that it passes (the exit code stays the robust verdict's)",
    )
    s.set_defaults(func=_cmd_verify)

    s = _sub(
        sub,
        "replay",
        "rerun samples of a results file with their full time histories",
        "Rerun samples from the results file's metadata alone (vehicle, dispersions, seed, design, steps, model, wind), "
        "recording every step, and check that each rerun reproduces the sample's row bit for bit (exit code 5 if not, and "
        "nothing is written). Writes, per sample, its history (parquet) and a rate plot (PNG) into RESULTS.replays/ (the "
        "folder the report reads) with an index.parquet. --worst K --by COLUMN picks the K worst ok samples: rates (*_dps) "
        "by magnitude, any other column by value (largest first, --lowest for the smallest); failed samples are not "
        "ranked (replay one by its index with --sample).",
        [
            "reentry-mc replay runs.parquet --worst 10 --by r_deploy_dps",
            "reentry-mc replay runs.parquet --sample 1234",
            "reentry-mc replay runs.parquet --worst 5 --by altitude_deploy_m --lowest -o low_deployments/",
        ],
    )
    s.add_argument("results", help="results parquet file (or dataset folder)")
    s.add_argument("--sample", metavar="I[,J,...]", help="the sample index (or indices) to replay")
    s.add_argument(
        "--point",
        metavar="D,E",
        default=None,
        help="for a study's dataset: the point to replay from (design point D, epistemic point E); its replays go to "
        "RESULTS.point-dDDDDD-eEEEEE.replays/ by default",
    )
    s.add_argument("--worst", type=int, default=None, metavar="K", help="replay the K worst ok samples by --by")
    s.add_argument(
        "--by",
        metavar="COLUMN",
        default=None,
        help="with --worst: the column to rank by (default r_deploy_dps; rates by magnitude)",
    )
    s.add_argument("--lowest", action="store_true", help="with --worst: the smallest values instead of the largest")
    s.add_argument(
        "-o",
        "--output",
        metavar="DIR",
        default=None,
        help="folder to write into (default RESULTS.replays, which the report reads)",
    )
    s.add_argument("--no-plot", action="store_true", help="no rate plot, only the history files")
    s.add_argument(
        "--threads", type=int, default=None, help="worker threads (default: all cores); results do not depend on it"
    )
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_replay)

    s = _sub(
        sub,
        "report",
        "self-contained HTML report of a results file for the recovery designer",
        "Write one HTML file (images embedded) that opens with the verdict: with --limits, the PASS / FAIL table of "
        "'reentry-mc verify'; without, P99 and P99.73 of |r| at deployment with their confidence intervals, the "
        "exceedance probabilities, n and ok / not ok. Then the run's identity, the dispersions, the deployment envelope, "
        "the yaw-rate distribution, its drivers, the worst cases (with their histories when 'reentry-mc replay' wrote "
        "RESULTS.replays/), convergence and rate histories. Reads only files: the nominal case comes from the results "
        "file's metadata.",
        [
            "reentry-mc report runs.parquet -o report.html",
            "reentry-mc report runs.parquet -o report.html --limits limits.toml --thresholds 30,60,90 --table envelope.csv",
            "reentry-mc report study.ds -o study.html --limits limits.toml --posterior posterior.parquet",
        ],
    )
    s.add_argument("results", help="results parquet file (or dataset folder)")
    s.add_argument("-o", "--output", required=True, help="output HTML file")
    s.add_argument(
        "--limits", metavar="TOML", default=None, help="limits file: the report opens with its PASS / FAIL table"
    )
    s.add_argument(
        "--thresholds",
        metavar="T1,T2,...",
        default=None,
        help=THRESHOLDS_HELP + "; with --limits the limits file's bound on r_deploy_dps is added to the chosen ones",
    )
    s.add_argument("--table", metavar="CSV", help="also write the deployment envelope table as CSV")
    s.add_argument("--table-parquet", metavar="PARQUET", help="also write the envelope table as parquet")
    s.add_argument(
        "--flight",
        metavar="CSV",
        default=None,
        help="a flight file (time_s, p_dps, q_dps, r_dps in body axes, ...; docs/flights.md): adds the section "
        "'Flight against prediction'",
    )
    s.add_argument("--deploy-time", type=float, default=None, metavar="T", help=_DEPLOY_TIME_HELP)
    s.add_argument(
        "--posterior",
        metavar="PARQUET",
        default=None,
        help="a study's posterior (reentry-mc calibrate): adds the section 'What past flights say' (each design "
        "point's posterior probability of PASS with --limits, the parameters' posteriors, the flown point's p-box "
        "before and after)",
    )
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_report)

    s = _sub(
        sub,
        "compare",
        "compare one flight's telemetry with the prediction of a results file",
        "Read a flight file (CSV or parquet: time_s, the gyro's body rates p_dps, q_dps, r_dps, optionally altitude_m or "
        "pressure_pa, and the deployment: a deploy column, '# deploy_time_s = T' or --deploy-time; docs/flights.md) and "
        "compare it with the run in the quantities that do not depend on the frame: the spin p and |p|, the transverse "
        "rate sqrt(q^2 + r^2) and the total rate. At the deployment: the flight's value, its percentile among the ok "
        "samples, whether it lies in the run's central 99 % band (P0.5-P99.5), the run's P50 (and the altitude, the "
        "time from entry and the Mach number when the flight has an altitude). Along the flight, when the run kept "
        "histories (RESULTS.histories/): where the flight leaves the band of the kept histories against the time to "
        "deployment. Prints the table; -o writes a self-contained HTML page with the figure.",
        [
            "reentry-mc compare runs.parquet --flight examples/flights/flight_typical.csv",
            "reentry-mc compare runs.parquet --flight flight.csv --deploy-time 643.9 -o compare.html",
            "reentry-mc compare runs.parquet --flight flight.csv --plot compare.png",
        ],
    )
    s.add_argument("results", help="results parquet file (or dataset folder)")
    s.add_argument("--flight", required=True, metavar="CSV", help="the flight file (CSV, or parquet)")
    s.add_argument("--deploy-time", type=float, default=None, metavar="T", help=_DEPLOY_TIME_HELP)
    s.add_argument("-o", "--output", metavar="HTML", default=None, help="write a self-contained HTML page")
    s.add_argument("--plot", metavar="PNG", default=None, help="write the figure")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_compare)

    s = _sub(
        sub,
        "calibrate",
        "weigh a study's epistemic points by how well each explains past flights",
        "Read a study dataset (reentry-mc study, with at least one epistemic axis) and a past-flights table (CSV or "
        "parquet, one row per flight: flight, the frame-free rates at deployment p_dps or abs_p_dps, transverse_dps, "
        "omega_dps, each with its measurement uncertainty *_sigma_dps, optionally altitude_m, vehicle, mass_kg; "
        "docs/flights.md). For each epistemic point at the flown design point, the likelihood of every flight is a "
        "Gaussian kernel density over the point's samples with the measurement noise added to the bandwidth; the "
        "flights are independent, the prior uniform over the epistemic points. Prints the posterior weight of every "
        "point, the effective number of points, each epistemic parameter's posterior, and writes them to a parquet "
        "file that 'reentry-mc verify STUDY --limits LIMITS --posterior FILE' reads.",
        [
            "reentry-mc calibrate study.ds --flights flights.csv -o posterior.parquet",
            "reentry-mc calibrate study.ds --flights flights.csv -o posterior.parquet --design-point 2 --quantities transverse_dps",
        ],
    )
    s.add_argument("study", help="the study dataset folder (reentry-mc study)")
    s.add_argument("--flights", required=True, metavar="CSV", help="the past-flights table (CSV, or parquet)")
    s.add_argument("-o", "--output", required=True, metavar="PARQUET", help="the posterior file to write")
    s.add_argument(
        "--design-point",
        type=int,
        default=None,
        metavar="D",
        help="the design point that was flown (default 0, the only one of a study without design axes)",
    )
    s.add_argument(
        "--quantities",
        metavar="Q1,Q2",
        default=None,
        help="the observed quantities to use, separated by commas (default: every one the table gives)",
    )
    s.add_argument(
        "--level", type=float, default=0.9, help="level of the credible set and credible intervals (default 0.9)"
    )
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_calibrate)

    s = _sub(
        sub,
        "nominal",
        "run the nominal case and print the deployment state",
        "Run the vehicle's nominal case (the paper's, for the built-in vehicle) to parachute deployment and print the "
        "state there and the timeline (spin stop, maximum dynamic pressure, subsonic).",
        [
            "reentry-mc nominal",
            "reentry-mc nominal --vehicle my.toml --plot nominal.png --csv nominal.csv",
            "reentry-mc nominal --model 6dof --wind winds.csv",
        ],
    )
    s.add_argument("--vehicle", help=vehicle_help)
    s.add_argument("--dt", type=float, default=None, help=DT_HELP)
    s.add_argument(
        "--side",
        type=int,
        choices=(-1, 0, 1),
        default=1,
        help="separation side of the flat-spin model (default +1; 0: symmetric flow)",
    )
    _model_options(s)
    _deployment_options(s)
    s.add_argument("--plot", metavar="PNG", help="write the Fig. 16-style rate plot")
    s.add_argument("--csv", metavar="CSV", help="write the time histories")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_nominal)

    s = _sub(
        sub,
        "aero",
        "print the coefficient tables (Figs. 3-6, 8)",
        "Print C_A, C_N, C_m, x_cp and C_mq over angle of attack and Mach number for a vehicle.",
        ["reentry-mc aero", "reentry-mc aero --vehicle my.toml --plot figures/"],
    )
    s.add_argument("--vehicle", help=vehicle_help)
    s.add_argument("--plot", metavar="DIR", help="also write the figures as PNG into DIR (created if missing)")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_aero)

    s = _sub(
        sub,
        "dispersions",
        "print the default dispersions as an editable TOML file",
        "Print (or write) the default dispersions around the vehicle's nominal case: every parameter with its "
        "distribution, unit, meaning and allowed range. Edit it and give it to 'reentry-mc run --dispersions'.",
        [
            "reentry-mc dispersions > my_dispersions.toml",
            "reentry-mc dispersions --vehicle my.toml -o my_dispersions.toml",
        ],
    )
    s.add_argument("--vehicle", help=vehicle_help)
    s.add_argument("-o", "--output", help="write to this file instead of standard output")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_dispersions)

    s = _sub(
        sub,
        "vehicle",
        "write a commented vehicle file to start from, or check one",
        "With --template, print (or write with -o) a commented vehicle file: every key with its meaning, unit, allowed "
        "range and default, the segment kinds and the table forms, holding the paper vehicle's values to replace with "
        "yours (docs/vehicle_file.md is its reference). 'reentry-mc vehicle check FILE' validates a vehicle file and "
        "prints its derived data and warnings.",
        [
            "reentry-mc vehicle --template > my.toml",
            "reentry-mc vehicle --template -o my.toml",
            "reentry-mc vehicle check my.toml",
        ],
    )
    s.add_argument(
        "--template", action="store_true", help="print the commented template (to standard output, or to -o FILE)"
    )
    s.add_argument("-o", "--output", help="with --template: write to this file instead of standard output")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_vehicle, vehicle_command=None)
    actions = s.add_subparsers(dest="vehicle_command", parser_class=_Parser, metavar="ACTION")
    c = _sub(
        actions,
        "check",
        "validate a vehicle file and print its derived data and warnings",
        "Validate a vehicle file (every key, value and table file) and print its derived data: geometry (length, "
        "diameter, areas, planform and its centroid, volume, fineness), the c.g. against the trim point at 90 deg, the "
        "inertia ratios and radii of gyration, and at alpha = 90 deg over Mach 0.3-5 the normal force, the pitching "
        "moment about the c.g., its slope and the trim angle; then any warning (statically unstable at 90 deg, c.g. "
        "away from the trim point, Ix > Iy, inertias implausible for the shape, fineness outside the eta table). "
        "Exit code 0 for a valid file (warnings included), 2 for an invalid one.",
        ["reentry-mc vehicle check my.toml", "reentry-mc vehicle check examples/slim_payload/vehicle.toml"],
    )
    c.add_argument("file", help="the vehicle TOML file")
    c.set_defaults(func=_cmd_vehicle)
    c = _sub(
        actions,
        "steps",
        "check that a vehicle's integration steps are converged (the step study)",
        "Run N samples of the vehicle's default dispersions on its steps (its [integration] section, or --dt / "
        "--trajectory-dt) with the default scheme, and again with both steps divided by 4 on the legacy scheme; print the "
        "largest difference of the deployment rates p, q, r and of the deployment time, and PASS when every one is within "
        "its tolerance and no sample's status differs (docs/convergence.md, \"A vehicle's steps\"). Exit code 0 PASS, "
        "3 FAIL, 2 bad input. The reference costs about 16x a run: use a few hundred samples.",
        [
            "reentry-mc vehicle steps my.toml",
            "reentry-mc vehicle steps my.toml --dt 0.025 -n 300",
            "reentry-mc vehicle steps   # the built-in paper vehicle",
        ],
    )
    c.add_argument("file", nargs="?", help="the vehicle TOML file (default: the built-in paper vehicle)")
    c.add_argument("-n", type=int, default=200, help="samples (default 200)")
    c.add_argument("--seed", type=int, default=0, help="seed of the dispersions (default 0)")
    c.add_argument("--dt", type=float, default=None, help="attitude step to check, s (default: the vehicle's)")
    c.add_argument(
        "--trajectory-dt", type=float, default=None, help="trajectory node spacing to check, s (default: the vehicle's)"
    )
    c.add_argument("--tolerance", type=float, default=0.01, help="bound on each deployment rate, deg/s (default 0.01)")
    c.add_argument("--time-tolerance", type=float, default=0.01, help="bound on the deployment time, s (default 0.01)")
    c.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores)")
    c.add_argument(
        "--model",
        choices=("7state", "6dof"),
        default="7state",
        help="equations of motion of both runs: 7state (default) or 6dof (docs/six_dof.md)",
    )
    c.set_defaults(func=_cmd_vehicle)
    return p


def main(argv=None) -> int:
    """Run the command line; returns the exit code (0 ok, 2 bad input, 128 + signal if stopped, 1 internal error;
    ``verify``: 3 a limit fails, 4 not enough samples; ``replay``: 5 a rerun differs from the file;
    ``run --until``: 6 stopped at ``--max-n`` before the rule was met)."""
    handlers = {}
    try:
        for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            handlers[s] = signal.signal(s, _on_signal)
    except ValueError:  # not the main thread (embedded use): signals keep their handlers
        handlers = {}
    a = None
    try:
        parser = build_parser()
        a = parser.parse_args(argv)
        if a.command is None:
            parser.print_help()
            return 0
        return int(a.func(a) or 0)
    except KeyboardInterrupt as e:
        _ignore_signals()
        signum = getattr(e, "signum", signal.SIGINT)
        print(f"reentry-mc: stopped by {signal.Signals(signum).name}; no partial output was left", file=sys.stderr)
        return EXIT_SIGNAL_BASE + int(signum)
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (ValueError, OSError) as e:
        from .errors import ReplayMismatchError

        print(f"reentry-mc: error: {user_message(e, a)}", file=sys.stderr)
        return EXIT_MISMATCH if isinstance(e, ReplayMismatchError) else EXIT_ERROR
    except BaseException as e:  # a panic from the core or any bug: one line, never a traceback
        if isinstance(e, SystemExit):
            raise
        print(f"reentry-mc: internal error ({type(e).__name__}): {e}", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        for s, h in handlers.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)
        if handlers:
            interrupts.clear()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
