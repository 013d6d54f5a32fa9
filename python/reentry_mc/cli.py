"""The ``reentry-mc`` command line.

    reentry-mc run -n 10000 -o runs.parquet     Monte Carlo on the paper vehicle, default dispersions
    reentry-mc stats runs.parquet               yaw-rate (and other) statistics at deployment
    reentry-mc report runs.parquet -o report.html [--table envelope.csv]   the designer's report
    reentry-mc nominal [--plot nominal.png]     the paper's nominal case (Fig. 16)
    reentry-mc aero [--vehicle my.toml] [--plot DIR]   coefficient tables (Figs. 3-6, 8)
    reentry-mc dispersions > my_dispersions.toml       the default dispersions, as an editable file

Errors are one line on stderr in the command line's own terms (its options, the user's
files and keys), with exit code 2; Ctrl-C, SIGTERM and SIGHUP stop a run cleanly with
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

EXIT_ERROR = 2
EXIT_INTERNAL = 1
#: A stop by a signal exits with 128 + its number (130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP).
EXIT_SIGNAL_BASE = 128
EXIT_INTERRUPTED = EXIT_SIGNAL_BASE + signal.SIGINT

#: The command-line option of each API argument that an error may name.
OPTIONS = {
    "n": "-n", "seed": "--seed", "dt_s": "--dt", "trajectory_dt_s": "--trajectory-dt", "chunk_size": "--chunk-size",
    "threads": "--threads", "histories": "--histories", "histories_out": "--histories", "block_size": "--block-size",
    "sobol_base": "--sobol-base", "second_order": "--second-order", "design": "--design", "resume": "--resume",
    "client": "--scheduler", "out": "-o/--output", "out_html": "-o/--output", "table_csv": "--table",
    "table_parquet": "--table-parquet", "separation_side": "--side", "plot": "--plot", "csv": "--csv", "scheme": "--scheme",
}
#: API words in messages, and what the command line calls them.
_API_WORDS = [
    (r"force=True", "--force"), (r"resume=True", "--resume"), (r"design='sobol'", "--design sobol"),
    (r"client=", "--scheduler"), (r"\bout=", "-o"), (r"histories_out=", "--histories"), (r"\bsobol_base\b", "--sobol-base"),
    (r"\bsecond_order\b", "--second-order"), (r"\bdt_s\b", "--dt"), (r"\btrajectory_dt_s\b", "--trajectory-dt"),
]


class Terminated(KeyboardInterrupt):
    """Raised in the main thread by SIGTERM or SIGHUP, so that they end a run like Ctrl-C."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _on_signal(signum, frame):  # noqa: ARG001 (signal handler signature)
    _ignore_signals()  # the clean-up that follows must not be interrupted again
    raise Terminated(signum)


def _ignore_signals() -> None:
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_IGN)


def _cli_words(text: str) -> str:
    for pat, rep in _API_WORDS:
        text = re.sub(pat, rep, text)
    return text


def user_message(e: BaseException) -> str:
    """One line for the user, in the command line's terms (its options, plain words)."""
    from .errors import InvalidParameterError, OutputError, plain_os_error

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
    return _cli_words(str(e).replace("\n", "; "))


def _vehicle(path):
    from .vehicle import Vehicle

    return Vehicle.paper() if path is None else Vehicle.from_toml(path)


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
    print(f"vehicle {v.name!r}: length {d['length_m']:.3f} m, d {d['reference_diameter_m']:.3f} m, "
          f"planform centroid {d['planform_centroid_m']:.4f} m, c.g. for trim at 90 deg {d['x_cg_trim_m']:.4f} m from the nose")
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.max_rows", 100, "display.float_format", "{:.4f}".format):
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

    check_outputs([Output(a.plot, "plot") if a.plot else None, Output(a.csv, "csv") if a.csv else None], force=a.force, inputs=[a.vehicle])
    v = _vehicle(a.vehicle)
    res = run_nominal(v, dt_s=a.dt, separation_side=a.side)
    d, s = res.deployment, res.summary
    print(f"status {d['status']}" + (f" ({d['status_detail']})" if d.get("status_detail") else ""))
    print(f"deployment at t = {d['t_deploy_s']:.2f} s, altitude {d['altitude_deploy_m']:.0f} m, speed {d['speed_deploy_m_s']:.1f} m/s, "
          f"Mach {d['mach_deploy']:.3f}, qbar {d['qbar_deploy_pa']:.0f} Pa")
    print(f"rates at deployment: p {d['p_deploy_dps']:.2f}, q {d['q_deploy_dps']:.2f}, r {d['r_deploy_dps']:.2f} deg/s "
          f"(total {d['omega_deploy_dps']:.2f}); alpha {d['alpha_deploy_deg']:.2f} deg")
    print(f"spin stop {s['t_spin_stop_s']:.1f} s; max qbar {s['qbar_max_pa']:.0f} Pa at {s['t_maxq_s']:.1f} s; subsonic from {s['t_subsonic_s']:.1f} s; "
          f"peak |r| {s['r_peak_dps']:.1f} deg/s")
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
        return "all" if text == "all" else int(text) if text.isdigit() else [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"invalid --histories: {text!r} (allowed: 'all', k for the first k samples, or indices i,j,k)") from None


def _cmd_run(a) -> int:
    from .montecarlo import run_dispersions

    v = _vehicle(a.vehicle)
    hist = _parse_histories(a.histories)
    if a.design == "random" and (a.sobol_base is not None or a.second_order):
        raise ValueError("invalid --sobol-base/--second-order: they apply to --design sobol")
    if a.design == "sobol" and a.sobol_base is None:
        raise ValueError("invalid --design sobol: give --sobol-base N (a power of 2, e.g. 256); n then follows from the design")
    if a.design == "sobol" and a.scheduler:
        raise ValueError("invalid --scheduler: --design sobol is not supported yet in a distributed run")
    if a.resume and not a.scheduler:
        raise ValueError("invalid --resume: resuming applies to a distributed run (--scheduler)")
    client = cluster = None
    if a.scheduler:
        client, cluster = _dask_client(a.scheduler)
    try:
        run_dispersions(n=a.n, seed=a.seed, vehicle=v, dispersions=a.dispersions, out=a.output, histories=hist, threads=a.threads,
                        progress=not a.quiet, dt_s=a.dt, trajectory_dt_s=a.trajectory_dt, chunk_size=a.chunk_size, return_frame=False,
                        force=a.force, client=client, block_size=a.block_size, resume=a.resume, design=a.design,
                        sobol_base=a.sobol_base, second_order=a.second_order, scheme=a.scheme,
                        announce=None if a.quiet else lambda line: print(line, file=sys.stderr, flush=True))
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    import pyarrow.parquet as pq

    # only the two columns the summary needs, status dictionary-encoded: memory stays flat in n
    df = pq.read_table(a.output, columns=["status", "r_deploy_dps"], read_dictionary=["status"]).to_pandas()
    print(f"wrote {a.output} ({len(df)} samples)")
    _print_yaw(df)
    return 0


def _dask_client(address: str):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ValueError("invalid --scheduler: dask.distributed is not installed (pip install 'reentry-mc[dask]')") from None
    if address.startswith("local"):
        k = address.partition(":")[2]
        if k and not k.isdigit():
            raise ValueError(f"invalid --scheduler: {address!r} (allowed: an address such as tcp://host:8786, or local[:N])")
        import logging

        cluster = LocalCluster(n_workers=int(k or os.cpu_count() or 1), threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.ERROR)
        return Client(cluster), cluster
    return Client(address, timeout="20s"), None


def _print_yaw(df) -> None:
    import pandas as pd

    from .stats import yaw_rate_statistics

    counts = df["status"].value_counts().to_dict()
    print("status: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    if counts.get("ok", 0) == 0:
        print("no sample reached deployment: no statistics")
        return
    t = yaw_rate_statistics(df)
    with pd.option_context("display.width", 160, "display.float_format", "{:.4g}".format):
        print("yaw rate |r| at parachute deployment (95% confidence intervals):")
        print(t.to_string(index=False))


def _cmd_stats(a) -> int:
    import pandas as pd

    from .results import read_results
    from .stats import deployment_statistics

    df = read_results(a.results)
    md = df.attrs
    print(f"{a.results}: reentry-mc {md.get('version')}, seed {md.get('seed')}, n {md.get('n')}, dt {md.get('dt_s')} s")
    _print_yaw(df)
    if a.all and (df["status"] == "ok").any():
        t = deployment_statistics(df)
        with pd.option_context("display.width", 200, "display.max_rows", 500, "display.float_format", "{:.4g}".format):
            print("\nall deployment quantities:")
            print(t.to_string(index=False))
    return 0


def _cmd_report(a) -> int:
    from .report import build_report

    out = build_report(a.results, a.output, table_csv=a.table, table_parquet=a.table_parquet, force=a.force)
    print(f"wrote {out['html']} ({out['n']} samples, {out['n_failed']} not ok)")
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


# ====================================================================== parser
class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors, like every other error of the command line."""

    def error(self, message):
        self.exit(EXIT_ERROR, f"reentry-mc: error: {message} (see {self.prog} --help)\n")


def _sub(sub, name: str, help_: str, description: str, examples: list[str]):
    epilog = "examples:\n" + "\n".join(f"  {e}" for e in examples)
    return sub.add_parser(name, help=help_, description=description, epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter)


def build_parser() -> argparse.ArgumentParser:
    from . import _core

    p = _Parser(prog="reentry-mc", description="Monte Carlo re-entry attitude dynamics of a sounding-rocket payload to parachute deployment.",
                epilog="examples:\n  reentry-mc run -n 10000 -o runs.parquet\n  reentry-mc report runs.parquet -o report.html\n"
                       "run 'reentry-mc COMMAND --help' for the options of a command.",
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"reentry-mc {_core.__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    vehicle_help = "vehicle TOML file (default: the built-in paper vehicle)"
    force_help = "replace existing outputs (never the command's own inputs)"

    s = _sub(sub, "run", "run a Monte Carlo dispersion study to a parquet file",
             "Sample the dispersions, run every sample from the entry interface to parachute deployment in parallel, and "
             "stream one row per sample to a parquet file (written under a temporary name, renamed when complete). Prints "
             "what is dispersed and where each spread came from, then the yaw-rate statistics at deployment.",
             ["reentry-mc run -n 10000 -o runs.parquet",
              "reentry-mc run -n 2000 -o mine.parquet --vehicle my.toml --dispersions my_dispersions.toml --histories 100",
              "reentry-mc run --design sobol --sobol-base 256 -o sobol.parquet"])
    s.add_argument("-n", type=int, default=None, help="number of samples, >= 1 (default 10000; with --design sobol it follows from the design)")
    s.add_argument("-o", "--output", required=True, help="output parquet file (a dataset folder with --scheduler)")
    s.add_argument("--seed", type=int, default=0, help="random seed (default 0); sample i depends only on (seed, i)")
    s.add_argument("--vehicle", help=vehicle_help)
    s.add_argument("--dispersions", help="dispersions TOML file: the parameters it names get its spreads, the others keep their "
                   "default spread unless it sets base = \"nominal\" (see 'reentry-mc dispersions')")
    s.add_argument("--histories", help="keep decimated time histories (in OUTPUT.histories/): 'all', k (the first k samples) or indices i,j,k")
    s.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores); results do not depend on it")
    s.add_argument("--dt", type=float, default=None, help="attitude RK4 step, s (default 0.1; twice it in the near-vacuum entry)")
    s.add_argument("--trajectory-dt", type=float, default=None, help="trajectory RK4 step, s (default 0.2)")
    s.add_argument("--scheme", choices=tuple(_core.scheme_names()), default=None,
                   help="numerical scheme: scheduled (default: the step schedule of docs/convergence.md) or legacy "
                        "(reentry-mc 0.1.0's uniform step: with a 0.1.0 file's --dt it reproduces its rows bit for bit)")
    s.add_argument("--chunk-size", type=int, default=512, help="samples per call into the core (default 512); results do not depend on it")
    s.add_argument("--force", action="store_true", help=force_help)
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar and no dispersion summary")
    s.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster (tcp://host:8786, or local[:N] for N local workers); "
                   "the output is then a dataset folder")
    s.add_argument("--block-size", type=int, default=None, help="samples per Dask task (default 2048)")
    s.add_argument("--resume", action="store_true", help="with --scheduler: run only the blocks missing from the output folder")
    s.add_argument("--design", choices=("random", "sobol"), default="random",
                   help="random: independent samples (default); sobol: a Saltelli design for Sobol sensitivity indices")
    s.add_argument("--sobol-base", type=int, default=None, metavar="N",
                   help="with --design sobol: base sample count, a power of 2; n = N (D + 2) for D dispersed parameters")
    s.add_argument("--second-order", action="store_true", help="with --design sobol: also the rows for second-order indices, n = N (2D + 2)")
    s.set_defaults(func=_cmd_run)

    s = _sub(sub, "stats", "statistics at deployment of a results file",
             "Print the yaw-rate statistics at deployment (mean, std, percentiles with 95% confidence intervals, exceedance "
             "probabilities) of a results file or dataset folder.",
             ["reentry-mc stats runs.parquet", "reentry-mc stats runs.parquet --all"])
    s.add_argument("results", help="results parquet file (or dataset folder)")
    s.add_argument("--all", action="store_true", help="also every other deployment quantity")
    s.set_defaults(func=_cmd_stats)

    s = _sub(sub, "report", "self-contained HTML report of a results file for the recovery designer",
             "Write one HTML file (images embedded) with the run's identity, the deployment envelope with confidence "
             "intervals, the yaw-rate distribution, its drivers, convergence and rate histories. Reads only files: the "
             "nominal case comes from the results file's metadata.",
             ["reentry-mc report runs.parquet -o report.html", "reentry-mc report runs.parquet -o report.html --table envelope.csv --force"])
    s.add_argument("results", help="results parquet file (or dataset folder)")
    s.add_argument("-o", "--output", required=True, help="output HTML file")
    s.add_argument("--table", metavar="CSV", help="also write the deployment envelope table as CSV")
    s.add_argument("--table-parquet", metavar="PARQUET", help="also write the envelope table as parquet")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_report)

    s = _sub(sub, "nominal", "run the nominal case and print the deployment state",
             "Run the vehicle's nominal case (the paper's, for the built-in vehicle) to parachute deployment and print the "
             "state there and the timeline (spin stop, maximum dynamic pressure, subsonic).",
             ["reentry-mc nominal", "reentry-mc nominal --vehicle my.toml --plot nominal.png --csv nominal.csv"])
    s.add_argument("--vehicle", help=vehicle_help)
    s.add_argument("--dt", type=float, default=None, help="attitude RK4 step, s (default 0.1)")
    s.add_argument("--side", type=int, choices=(-1, 0, 1), default=1, help="separation side of the flat-spin model (default +1; 0: symmetric flow)")
    s.add_argument("--plot", metavar="PNG", help="write the Fig. 16-style rate plot")
    s.add_argument("--csv", metavar="CSV", help="write the time histories")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_nominal)

    s = _sub(sub, "aero", "print the coefficient tables (Figs. 3-6, 8)",
             "Print C_A, C_N, C_m, x_cp and C_mq over angle of attack and Mach number for a vehicle.",
             ["reentry-mc aero", "reentry-mc aero --vehicle my.toml --plot figures/"])
    s.add_argument("--vehicle", help=vehicle_help)
    s.add_argument("--plot", metavar="DIR", help="also write the figures as PNG into DIR (created if missing)")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_aero)

    s = _sub(sub, "dispersions", "print the default dispersions as an editable TOML file",
             "Print (or write) the default dispersions around the vehicle's nominal case: every parameter with its "
             "distribution, unit, meaning and allowed range. Edit it and give it to 'reentry-mc run --dispersions'.",
             ["reentry-mc dispersions > my_dispersions.toml", "reentry-mc dispersions --vehicle my.toml -o my_dispersions.toml"])
    s.add_argument("--vehicle", help=vehicle_help)
    s.add_argument("-o", "--output", help="write to this file instead of standard output")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=_cmd_dispersions)
    return p


def main(argv=None) -> int:
    """Run the command line; returns the exit code (0 ok, 2 bad input, 128 + signal if stopped, 1 internal error)."""
    handlers = {}
    try:
        handlers[signal.SIGINT] = signal.getsignal(signal.SIGINT)
        for s in (signal.SIGTERM, signal.SIGHUP):
            handlers[s] = signal.signal(s, _on_signal)
    except ValueError:  # not the main thread (embedded use): signals keep their handlers
        handlers = {}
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
        print(f"reentry-mc: error: {user_message(e)}", file=sys.stderr)
        return EXIT_ERROR
    except BaseException as e:  # a panic from the core or any bug: one line, never a traceback
        if isinstance(e, SystemExit):
            raise
        print(f"reentry-mc: internal error ({type(e).__name__}): {e}", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        for s, h in handlers.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
