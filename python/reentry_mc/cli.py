"""The ``reentry-mc`` command line.

    reentry-mc run -n 10000 -o runs.parquet     Monte Carlo on the paper vehicle, default dispersions
    reentry-mc run --design sobol --sobol-base 256 -o runs.parquet   a Saltelli design (the report gives Sobol indices)
    reentry-mc stats runs.parquet               yaw-rate (and other) statistics at deployment
    reentry-mc report runs.parquet -o report.html [--table envelope.csv]   the designer's report
    reentry-mc nominal [--plot nominal.png]     the paper's nominal case (Fig. 16)
    reentry-mc aero [--vehicle my.toml] [--plot DIR]   coefficient tables (Figs. 3-6, 8)

Errors are one line on stderr with a non-zero exit code; Ctrl-C stops cleanly (exit 130)
and leaves no partial output file.
"""

from __future__ import annotations

import argparse
import os
import sys


EXIT_ERROR = 2
EXIT_INTERRUPTED = 130


def _vehicle(path):
    from .vehicle import Vehicle

    return Vehicle.paper() if path is None else Vehicle.from_toml(path)


def _cmd_aero(a) -> int:
    import pandas as pd

    from . import aero

    v = _vehicle(a.vehicle)
    tables = aero.coefficient_tables(v)
    d = v.derived
    print(f"vehicle {v.name!r}: length {d['length_m']:.3f} m, d {d['reference_diameter_m']:.3f} m, "
          f"planform centroid {d['planform_centroid_m']:.4f} m, c.g. for trim at 90 deg {d['x_cg_trim_m']:.4f} m from the nose")
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.max_rows", 100, "display.float_format", "{:.4f}".format):
        for name, t in tables.items():
            print(f"\n{name} (rows: alpha deg, columns: Mach)")
            print(t.to_string())
    if a.plot:
        from . import plots

        os.makedirs(a.plot, exist_ok=True)
        for name, fig in plots.coefficient_figures(v).items():
            path = os.path.join(a.plot, f"{name}.png")
            fig.savefig(path, dpi=110)
            print(f"wrote {path}")
    return 0


def _cmd_nominal(a) -> int:
    from .simulation import run_nominal

    v = _vehicle(a.vehicle)
    res = run_nominal(v, dt=a.dt, side=a.side)
    d, s = res.deployment, res.summary
    print(f"status {d['status']}")
    print(f"deployment at t = {d['t_deploy_s']:.2f} s, altitude {d['altitude_deploy_m']:.0f} m, speed {d['speed_deploy_m_s']:.1f} m/s, "
          f"Mach {d['mach_deploy']:.3f}, qbar {d['qbar_deploy_pa']:.0f} Pa")
    print(f"rates at deployment: p {d['p_deploy_dps']:.2f}, q {d['q_deploy_dps']:.2f}, r {d['r_deploy_dps']:.2f} deg/s "
          f"(total {d['omega_deploy_dps']:.2f}); alpha {d['alpha_deploy_deg']:.2f} deg")
    print(f"spin stop {s['t_spin_stop_s']:.1f} s; max qbar {s['qbar_max_pa']:.0f} Pa at {s['t_maxq_s']:.1f} s; subsonic from {s['t_subsonic_s']:.1f} s; "
          f"peak |r| {s['r_peak_dps']:.1f} deg/s")
    if a.plot:
        from . import plots

        fig = plots.rate_histories(res.history)
        fig.savefig(a.plot, dpi=110)
        print(f"wrote {a.plot}")
    if a.csv:
        res.history.to_csv(a.csv, index=False)
        print(f"wrote {a.csv}")
    return 0


def _cmd_run(a) -> int:
    from .montecarlo import run_dispersions

    v = _vehicle(a.vehicle)
    hist = None
    if a.histories is not None:
        try:
            hist = "all" if a.histories == "all" else int(a.histories) if a.histories.isdigit() else \
                [int(x) for x in a.histories.split(",") if x.strip()]
        except ValueError:
            raise ValueError(f"invalid --histories: {a.histories!r} (allowed: 'all', k for the first k samples, or indices i,j,k)") from None
    client = cluster = None
    if a.scheduler:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ValueError("invalid --scheduler: dask.distributed is not installed (pip install 'reentry-mc[dask]')") from None
        if a.scheduler.startswith("local"):
            k = a.scheduler.partition(":")[2]
            if k and not k.isdigit():
                raise ValueError(f"invalid --scheduler: {a.scheduler!r} (allowed: an address such as tcp://host:8786, or local[:N])")
            import logging

            cluster = LocalCluster(n_workers=int(k or os.cpu_count() or 1), threads_per_worker=1, processes=True, dashboard_address=":0",
                                   silence_logs=logging.ERROR)
            client = Client(cluster)
        else:
            client = Client(a.scheduler, timeout="20s")
    elif a.resume:
        raise ValueError("invalid --resume: resuming applies to a distributed run (--scheduler)")
    if a.design == "random" and (a.sobol_base is not None or a.second_order):
        raise ValueError("invalid --sobol-base/--second-order: they apply to --design sobol")
    if a.design == "sobol" and a.sobol_base is None:
        raise ValueError("invalid --design sobol: give --sobol-base N (a power of 2, e.g. 256); n then follows from the design")
    if a.design == "sobol" and a.scheduler:
        raise ValueError("invalid --scheduler: --design sobol is not supported yet in a distributed run")
    try:
        run_dispersions(n=a.n, seed=a.seed, vehicle=v, dispersions=a.dispersions, out=a.output, histories=hist, threads=a.threads,
                        progress=not a.quiet, dt=a.dt, chunk_size=a.chunk_size, return_frame=False, force=a.force, client=client,
                        block_size=a.block_size, resume=a.resume, design=a.design, sobol_base=a.sobol_base,
                        second_order=a.second_order)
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


def _print_yaw(df) -> None:
    import pandas as pd

    from .statistics import yaw_rate_statistics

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

    from .montecarlo import read_results
    from .statistics import deployment_statistics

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

    out = build_report(a.results, a.output, table_csv=a.table, table_parquet=a.table_parquet)
    print(f"wrote {out['html']} ({out['n']} samples, {out['n_failed']} not ok)")
    for k in ("table_csv", "table_parquet"):
        if out.get(k):
            print(f"wrote {out[k]}")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors, like every other error of the command line."""

    def error(self, message):
        self.exit(EXIT_ERROR, f"reentry-mc: error: {message} (see reentry-mc {self.prog.split(' ', 1)[-1] if ' ' in self.prog else ''} --help)\n".replace("  ", " "))


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="reentry-mc", description="Monte Carlo re-entry attitude dynamics of a sounding-rocket payload to parachute deployment.")
    from ._core import __version__

    p.add_argument("--version", action="version", version=f"reentry-mc {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("aero", help="print the coefficient tables (Figs. 3-6, 8)")
    s.add_argument("--vehicle", help="vehicle TOML file (default: the paper vehicle)")
    s.add_argument("--plot", metavar="DIR", help="also write the figures as PNG into DIR")
    s.set_defaults(func=_cmd_aero)

    s = sub.add_parser("nominal", help="run the nominal case and print the deployment state")
    s.add_argument("--vehicle", help="vehicle TOML file (default: the paper vehicle)")
    s.add_argument("--dt", type=float, default=None, help="RK4 step, s")
    s.add_argument("--side", type=int, choices=(-1, 0, 1), default=1, help="separation side (default +1)")
    s.add_argument("--plot", metavar="PNG", help="write the Fig. 16-style rate plot")
    s.add_argument("--csv", metavar="CSV", help="write the time histories")
    s.set_defaults(func=_cmd_nominal)

    s = sub.add_parser("run", help="run a Monte Carlo dispersion study to a parquet file")
    s.add_argument("-n", type=int, default=None, help="number of samples (default 10000; with --design sobol it follows from the design)")
    s.add_argument("-o", "--output", required=True, help="output parquet file")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--vehicle", help="vehicle TOML file (default: the paper vehicle)")
    s.add_argument("--dispersions", help="dispersions TOML file (default: the built-in spread)")
    s.add_argument("--histories", help="keep time histories: 'all', k (the first k samples) or a list i,j,k")
    s.add_argument("--threads", type=int, default=None)
    s.add_argument("--dt", type=float, default=None, help="RK4 step, s")
    s.add_argument("--chunk-size", type=int, default=512)
    s.add_argument("--force", action="store_true", help="overwrite an existing output")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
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

    s = sub.add_parser("report", help="self-contained HTML report of a results file for the recovery designer")
    s.add_argument("results", help="results parquet file")
    s.add_argument("-o", "--output", required=True, help="output HTML file")
    s.add_argument("--table", metavar="CSV", help="also write the deployment envelope table as CSV")
    s.add_argument("--table-parquet", metavar="PARQUET", help="also write the envelope table as parquet")
    s.set_defaults(func=_cmd_report)

    s = sub.add_parser("stats", help="statistics at deployment of a results file")
    s.add_argument("results", help="results parquet file (or dataset folder)")
    s.add_argument("--all", action="store_true", help="also every other deployment quantity")
    s.set_defaults(func=_cmd_stats)
    return p


def main(argv=None) -> int:
    try:
        a = build_parser().parse_args(argv)
        return int(a.func(a) or 0)
    except KeyboardInterrupt:
        print("reentry-mc: interrupted; no partial output was left", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (ValueError, OSError) as e:
        print(f"reentry-mc: error: {e}", file=sys.stderr)
        return EXIT_ERROR
    except BaseException as e:  # a panic from the core or any bug: one line, never a traceback
        if isinstance(e, SystemExit):
            raise
        print(f"reentry-mc: internal error ({type(e).__name__}): {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
