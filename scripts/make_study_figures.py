"""The figures of docs/studies.md, from a study's dataset (the worked example's).

    reentry-mc study examples/study_deployment.toml -o study.ds
    python scripts/make_study_figures.py study.ds --limits examples/study_limits.toml [--out docs/figures] [--force]

Writes ``study_trade.png`` (the quantile and tolerance bound of every limited quantity against
each design axis), ``study_pbox_r.png`` (the p-box of |r| at deployment at each design point)
and ``study_drivers.png`` (P99 of |r| against the cs_scale spread, by side-force model): the
figures of the report (:mod:`reentry_mc.plots.study`), at the docs' resolution.
"""

from __future__ import annotations

import argparse
import os

import reentry_mc as rm
from reentry_mc.plots import study as sp
from reentry_mc.results import Output, check_outputs, write_figure
from reentry_mc.stats import study as ss
from reentry_mc.stats.verdict import read_limits


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dataset", help="the study's dataset folder")
    ap.add_argument("--limits", required=True, help="the limits file")
    ap.add_argument(
        "--out", default=os.path.join("docs", "figures"), help="folder of the figures (default docs/figures)"
    )
    ap.add_argument("--force", action="store_true", help="replace existing figures")
    a = ap.parse_args()
    lim = read_limits(a.limits)
    cov, conf = lim.requirement.coverage, lim.requirement.confidence
    names = {k: os.path.join(a.out, f"study_{k}.png") for k in ("trade", "pbox_r", "drivers")}
    check_outputs([Output(p, "out") for p in names.values()], force=a.force, inputs=[a.dataset, a.limits])
    df = rm.read_results(a.dataset)
    st = df.attrs["study"]
    views = []
    for L in lim.limits:
        if L.max is not None:
            q = ss.point_quantiles(df, L.quantity, p=cov, coverage=cov, confidence=conf)
            views.append((L.label, q, L.max))
    label = f"P{100 * cov:.4g}"
    print(f"wrote {write_figure(sp.trade(views, st, label=label), names['trade'], dpi=90)}")
    D = len(st["design_points"])
    boxes = {d: ss.pbox(df, "r_deploy_dps", design_point=d) for d in range(min(D, sp.MAX_PANELS))}
    r_max = [L.max for L in lim.limits if L.quantity == "r_deploy_dps" and L.max is not None]
    fig = sp.pbox(boxes, st, title="|r_deploy_dps|, deg/s", limit=r_max, coverage=cov)
    print(f"wrote {write_figure(fig, names['pbox_r'], dpi=90)}")
    q = ss.point_quantiles(df, "r_deploy_dps", p=cov, coverage=cov, confidence=conf)
    fig = sp.drivers(q, st, title="|r_deploy_dps|", label=label)
    if fig is not None:
        print(f"wrote {write_figure(fig, names['drivers'], dpi=90)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
