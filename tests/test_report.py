"""The HTML run report: parses, images decode, numbers equal deployment_statistics, bad input."""

import base64
import html.parser
import io
import math
import os

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

import reentry_mc as rm
from reentry_mc.report import ENVELOPE_QUANTITIES, ENVELOPE_STATISTICS, build_report
from reentry_mc.stats import deployment_statistics

PNG = b"\x89PNG\r\n\x1a\n"


class _Parser(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.cells, self.ids, self.text = [], [], set(), []
        self._q = None
        self._stack = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "img":
            self.imgs.append(a["src"])
        if tag == "tr" and "data-quantity" in a:
            self._q = a["data-quantity"]
        if tag == "td" and "data-statistic" in a:
            self.cells.append((self._q, a["data-statistic"], a["data-value"], a["data-ci-low"], a["data-ci-high"]))

    def handle_data(self, data):
        self.text.append(data)


def _parse(path):
    p = _Parser()
    with open(path, encoding="utf-8") as f:
        p.feed(f.read())
    p.close()
    p.text = " ".join(" ".join(p.text).split())
    return p


def _same(a, b):
    return (math.isnan(a) and math.isnan(b)) or a == b


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("report")
    path = d / "r.parquet"
    rm.run_dispersions(n=120, seed=1, out=path, histories=5, progress=False)
    return d, path


def test_report_contents_and_numbers(run):
    d, path = run
    out, csv, pqt = d / "r.html", d / "env.csv", d / "env.parquet"
    info = build_report(path, out, table_csv=csv, table_parquet=pqt)
    assert info["html"] == os.fspath(out) and out.is_file() and csv.is_file() and pqt.is_file()
    assert info["n"] == 120 and info["n_failed"] == 0 and info["histories"] is True and info["seed"] == 1
    assert not [f for f in os.listdir(d) if f.startswith(".partial-")]

    p = _parse(out)
    assert {"envelope", "identity", "dispersions", "rank-correlations", "sobol"} <= p.ids
    # every embedded image is a real PNG, no external reference
    assert len(p.imgs) == len(info["figures"]) >= 4
    for src in p.imgs:
        assert src.startswith("data:image/png;base64,")
        raw = base64.b64decode(src.split(",", 1)[1], validate=True)
        assert raw[:8] == PNG
        import matplotlib.image as mpimg

        img = mpimg.imread(io.BytesIO(raw), format="png")
        assert img.ndim == 3 and img.shape[0] > 50 and img.shape[1] > 50
    text = out.read_text(encoding="utf-8")
    assert "http://" not in text.replace("http://www.w3.org", "") and "https://" not in text

    # run identity
    assert f"reentry-mc {rm.__version__}" in p.text and "seed 1 " in p.text and "samples n 120 " in p.text
    meta = rm.read_metadata(path)
    assert meta["vehicle"]["name"] in p.text
    for k in meta["dispersions"]:
        assert k in p.text
    assert "Sobol" in p.text and "not computed" in p.text

    # the envelope numbers are exactly deployment_statistics on the same file
    ref = deployment_statistics(rm.read_results(path)).set_index(["quantity", "statistic"])
    expected = {(q, s) for q in ENVELOPE_QUANTITIES for s in ENVELOPE_STATISTICS}
    assert {(q, s) for q, s, *_ in p.cells} == expected and len(p.cells) == len(expected)
    for q, s, v, lo, hi in p.cells:
        r = ref.loc[(q, s)]
        assert _same(float(v), r.value) and _same(float(lo), r.ci_low) and _same(float(hi), r.ci_high), (q, s)
    for table in (pd.read_csv(csv), pd.read_parquet(pqt)):
        assert len(table) == len(expected)
        for row in table.itertuples():
            r = ref.loc[(row.quantity, row.statistic)]
            assert _same(row.value, r.value) and _same(row.ci_low, r.ci_low) and _same(row.ci_high, r.ci_high)
            assert row.unit == r.unit
    # rank correlations sorted by magnitude, cs_scale a known strong driver of |r|
    rc = info["rank_correlations"]
    assert list(rc["abs_rho"].dropna()) == sorted(rc["abs_rho"].dropna(), reverse=True)


def test_dispersion_table_says_each_distribution_in_words(run, tmp_path):
    _, path = run
    build_report(path, tmp_path / "d.html")
    page = (tmp_path / "d.html").read_text(encoding="utf-8")
    table = page[page.index("<table id='dispersions'>") :]
    table = table[: table.index("</table>")]
    assert "high =" not in table and "low =" not in table
    spec, units = rm.read_metadata(path)["dispersions"], rm.read_metadata(path)["units"]
    words = {
        "cg_offset_angle_deg": "uniform on [-180, 180] deg",
        "phib0_deg": "uniform on [0, 360] deg",
        "cs_scale": "lognormal, median 1, sigma of ln 0.3",
        "separation_side": "1 or -1, probabilities 0.5, 0.5",
        "cnr": "fixed at 0",
        "p0_dps": f"normal, mean {spec['p0_dps']['mean']:g} deg/s, std 5 deg/s",
        "theta0_deg": "normal, mean -20 deg, std 5 deg, truncated to [-60, 60] deg",
    }
    for k, w in words.items():
        row = table[table.index(f"data-dispersion='{k}'") :]
        row = row[: row.index("</tr>")]
        assert f">{w}<" in row, (k, row)
    assert units["p0_dps"] == "deg/s"


def test_bad_input_raises_before_writing(run, tmp_path):
    _, path = run
    out = tmp_path / "bad.html"
    t = pq.read_table(path)
    cases = {
        "nometa.parquet": t.replace_schema_metadata(None),
        "nocol.parquet": t.drop(["r_deploy_dps"]),
        "noinput.parquet": t.drop(["cs_scale"]),
    }
    for name, table in cases.items():
        pq.write_table(table, tmp_path / name)
    (tmp_path / "text.parquet").write_text("not parquet")
    for name in list(cases) + ["text.parquet", "missing.parquet"]:
        with pytest.raises(ValueError) as e:
            build_report(tmp_path / name, out, table_csv=tmp_path / "t.csv")
        msg = str(e.value)
        assert "\n" not in msg and len(msg) < 400, msg
        assert not out.exists() and not (tmp_path / "t.csv").exists()
        assert not [f for f in os.listdir(tmp_path) if f.startswith(".partial-")]
    with pytest.raises(ValueError, match="metadata"):
        build_report(tmp_path / "nometa.parquet", out)
    with pytest.raises(ValueError, match="r_deploy_dps"):
        build_report(tmp_path / "nocol.parquet", out)
    with pytest.raises(ValueError, match="does not exist"):
        build_report(path, tmp_path / "nodir" / "x.html")


def test_failed_samples_listed(tmp_path):
    path = tmp_path / "f.parquet"
    disp = {
        "base": "nominal",
        "theta0_deg": {"dist": "uniform", "low": 80.0, "high": 88.9},
        "q0_dps": {"dist": "normal", "mean": 0.0, "std": 30.0},
    }
    df = rm.run_dispersions(n=40, seed=1, dispersions=disp, out=path, progress=False)
    bad = df[df.status != "ok"]
    assert 0 < len(bad) < len(df)
    out = tmp_path / "f.html"
    info = build_report(path, out)
    assert info["n_failed"] == len(bad) and info["histories"] is False
    p = _parse(out)
    assert "failed-samples" in p.ids and "not kept" in p.text
    # each failed sample appears as a row "sample status ..." of the listing
    text = out.read_text(encoding="utf-8")
    for s, status in zip(bad["sample"], bad["status"]):
        assert f"<tr><td>{s}</td><td>{status}</td><td>" in text
    assert f"{len(bad)} of {len(df)} samples" in p.text


def test_the_report_reads_files_and_never_runs_the_engine(run, tmp_path, monkeypatch):
    # the nominal case it shows is the one the run stored in the metadata
    d, path = run

    def forbidden(*a, **k):
        raise AssertionError("the report ran the engine")

    monkeypatch.setattr(rm.engine._core, "run_batch", forbidden)
    monkeypatch.setattr(rm.engine._core, "trajectory", forbidden)
    info = build_report(path, tmp_path / "r.html")
    nominal = rm.read_metadata(path)["nominal"]
    assert nominal["deployment"]["status"] == "ok" and len(nominal["history"]["t_s"]) > 100
    text = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert f"r = {nominal['deployment']['r_deploy_dps']:.4g} deg/s" in text
    assert info["histories"] is True


# =========================================================================== the verdict first, and what a first reading found
def _ids_in_order(path):
    import re

    return re.findall(r'\bid="([^"]+)"|\bid=\'([^\']+)\'', path.read_text(encoding="utf-8"))


def _order(path):
    return [a or b for a, b in _ids_in_order(path)]


def _abs_r_ok(df):
    return np.abs(df.loc[df.status == "ok", "r_deploy_dps"].to_numpy(dtype=float))


def test_the_page_opens_with_the_verdict_without_limits(run, tmp_path):
    _, path = run
    out = tmp_path / "v.html"
    info = build_report(path, out)
    assert info["verdict"] is None
    ids = _order(out)
    # the verdict section comes first, then the identity and the dispersions, then the rest
    assert ids.index("verdict") < ids.index("identity") < ids.index("dispersions") < ids.index("envelope")
    assert ids[0] == "verdict"
    text = out.read_text(encoding="utf-8")
    head = text[text.index('<section id="verdict">') : text.index("</section>")]
    x = _abs_r_ok(rm.read_results(path))
    for q in (99.0, 99.73):  # the linearly interpolated percentiles of |r|, from numpy
        row = head[head.index(f'data-statistic="P{q:g}"') :]
        v = float(row.split('data-value="', 1)[1].split('"', 1)[0])
        assert v == float(np.percentile(x, q)), q
        lo = float(row.split('data-ci-low="', 1)[1].split('"', 1)[0])
        assert lo <= v
    # the exceedance thresholds: this run's P50, P90, P99, P99.9 rounded to two digits of the largest
    qs = np.percentile(x, [50, 90, 99, 99.9])
    step = 10.0 ** (np.floor(np.log10(qs.max())) - 1)
    nearest = [round(q / step) * step for q in qs]
    rounded = [t if t <= x.max() else np.floor(q / step) * step for t, q in zip(nearest, qs)]
    assert info["thresholds"] == sorted({float(f"{t:.12g}") for t in rounded})
    for t in info["thresholds"]:  # exceedance probabilities: fraction of |r| above t (no sample failed here)
        first = head.index(f'data-statistic="P(|r| &gt; {t:g} deg/s or failed)"')  # the conservative one first
        row = head[head.index(f'data-statistic="P(|r| &gt; {t:g} deg/s | ok)"') :]
        assert first < len(head) - len(row)
        assert float(row.split('data-value="', 1)[1].split('"', 1)[0]) == float(np.mean(x > t)), t
    assert "n = 120 samples" in head and "120 / 0" in head
    est = text[text.index('id="percentile-estimator"') :]
    assert "NumPy&#x27;s &#x27;linear&#x27;" in est[: est.index("</span>")]  # the estimator, stated under the envelope


def test_thresholds_given_or_from_the_limits_file(run, tmp_path, capsys):
    from reentry_mc.cli import main

    _, path = run
    x = _abs_r_ok(rm.read_results(path))
    info = build_report(path, tmp_path / "t.html", thresholds=[30, 60])
    assert info["thresholds"] == [30.0, 60.0]
    page = (tmp_path / "t.html").read_text(encoding="utf-8")
    head = page[page.index('<section id="verdict">') : page.index("</section>")]
    import re

    assert re.findall(r'data-statistic="P\(\|r\| &gt; ([^ ]+) deg/s \| ok\)"', head) == ["30", "60"]
    assert "as given" in page[page.index("thresholds-note") :][:400]
    # a limits file's bound on |r| is one of the thresholds, next to the ones chosen from the run
    lim = _limits(tmp_path / "l.toml", 0.95, "r_deploy_dps = { max = 123.5 }\n")
    info = build_report(path, tmp_path / "l.html", limits=lim)
    assert 123.5 in info["thresholds"] and len(info["thresholds"]) >= 2
    yaw = (tmp_path / "l.html").read_text(encoding="utf-8")
    yaw = yaw[yaw.index("id='yaw-statistics'") :]
    row = yaw[yaw.index('data-statistic="P(|r| &gt; 123.5 deg/s | ok)"') :]
    assert float(row.split('data-value="', 1)[1].split('"', 1)[0]) == float(np.mean(x > 123.5))
    # the command line
    capsys.readouterr()
    assert main(["report", str(path), "-o", str(tmp_path / "c.html"), "--thresholds", "45,90"]) == 0
    assert 'data-statistic="P(|r| &gt; 45 deg/s | ok)"' in (tmp_path / "c.html").read_text(encoding="utf-8")
    assert main(["report", str(path), "-o", str(tmp_path / "d.html"), "--thresholds", "45,ninety"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid --thresholds: '45,ninety'" in err and not (tmp_path / "d.html").exists()


def _limits(path, coverage, body):
    path.write_text(f"[requirement]\ncoverage = {coverage}\nconfidence = 0.9\n[limits]\n{body}")
    return path


def test_report_with_limits_opens_with_the_pass_fail_table(run, tmp_path, capsys):
    _, path = run
    x = _abs_r_ok(rm.read_results(path))
    # 95 % / 90 %: a rank exists from n = 45 (ln 0.1 / ln 0.95 = 44.9); no sample beyond max|r| + 1 -> PASS
    ok = _limits(
        tmp_path / "ok.toml", 0.95, f"r_deploy_dps = {{ max = {x.max() + 1:.3f} }}\nmach_deploy = {{ max = 1.0 }}\n"
    )
    info = build_report(path, tmp_path / "ok.html", limits=ok)
    assert info["verdict"] == "PASS"
    page = (tmp_path / "ok.html").read_text(encoding="utf-8")
    head = page[page.index('<section id="verdict">') : page.index("</section>")]
    assert "verdict-table" in head and head.count('data-verdict="PASS"') == 3 and ">PASS</span>" in head
    rows = head[head.index("<tbody>") :]
    assert rows.index('data-side="joint"') < rows.index('data-side="max"')  # all limits jointly first
    # half the samples beyond the median -> FAIL
    bad = _limits(tmp_path / "bad.toml", 0.95, f"r_deploy_dps = {{ max = {np.median(x):.3f} }}\n")
    from reentry_mc.cli import main

    capsys.readouterr()
    assert main(["report", str(path), "-o", str(tmp_path / "bad.html"), "--limits", str(bad)]) == 0
    assert "verdict: FAIL" in capsys.readouterr().out
    page = (tmp_path / "bad.html").read_text(encoding="utf-8")
    head = page[page.index('<section id="verdict">') : page.index("</section>")]
    assert 'data-verdict="FAIL"' in head and _order(tmp_path / "bad.html")[0] == "verdict"
    with pytest.raises(ValueError, match="limits"):
        build_report(path, tmp_path / "x.html", limits=tmp_path / "missing.toml")
    assert not (tmp_path / "x.html").exists()


def test_no_failures_section_says_none(run, tmp_path):
    _, path = run
    out = tmp_path / "n.html"
    build_report(path, out)
    p = _parse(out)
    assert "no-failures" in p.ids and "failed-samples" not in p.ids and "status-counts" not in p.ids
    assert "None: all 120 samples are ok." in p.text


def test_round_off_prints_as_zero_and_no_spread_says_so(run, tmp_path):
    from reentry_mc.report import _fmt
    from reentry_mc.stats.tables import roundoff_levels

    _, path = run
    out = tmp_path / "z.html"
    build_report(path, out)
    nominal = rm.read_metadata(path)["nominal"]["deployment"]
    p_nom = nominal["p_deploy_dps"]
    assert 0 < abs(p_nom) < 1e-9 * abs(nominal["r_deploy_dps"])  # the paper case: p is round-off of zero at deployment
    text = out.read_text(encoding="utf-8")
    assert "p = 0 deg/s." in text and f"{p_nom:.4g}" not in text
    # the altitude at the fixed pressure switch has no spread: no CI, "no spread"
    alt = text[text.index('<tr data-quantity="altitude_deploy_m"') :]
    alt = alt[: alt.index("</tr>")]
    assert 'data-no-spread="true"' in alt and "no spread" in alt and 'class="ci"' not in alt
    yaw = text[text.index('<tr data-quantity="r_deploy_dps"') :]
    assert 'data-no-spread="false"' in yaw[:200]
    # a run where p stays round-off of zero: every cell prints 0
    zp = tmp_path / "zp.parquet"
    rm.run_dispersions(
        n=12,
        seed=1,
        out=zp,
        progress=False,
        return_frame=False,
        dispersions={"base": "nominal", "cs_scale": {"dist": "uniform", "low": 0.8, "high": 1.2}},
    )
    build_report(zp, tmp_path / "zp.html")
    row = (tmp_path / "zp.html").read_text(encoding="utf-8")
    row = row[row.index('<tr data-quantity="p_deploy_dps"') :]
    row = row[: row.index("</tr>")]
    cells = [c.split(">", 1)[1].split("<", 1)[0] for c in row.split("<td data-statistic=")[1:]]
    assert cells == ["0"] * len(ENVELOPE_STATISTICS) and 'data-no-spread="true"' in row
    raw = [float(c.split('data-value="', 1)[1].split('"', 1)[0]) for c in row.split("<td data-statistic=")[1:]]
    assert any(v != 0.0 for v in raw)  # the stored values are the round-off, not zeros
    # the rule itself: 1e-9 of the largest value of the unit
    tab = pd.DataFrame(
        {
            "quantity": ["a", "a", "b", "b"],
            "statistic": ["mean", "std", "mean", "std"],
            "unit": ["deg/s"] * 4,
            "value": [100.0, 5.0, 1.4e-14, 2e-15],
        }
    )
    lv = roundoff_levels(tab)
    assert (
        lv["a"]["zero_below"] == pytest.approx(1e-7, rel=1e-12)
        and lv["b"]["zero_below"] == lv["a"]["zero_below"]
        and lv["b"]["no_spread"]
        and not lv["a"]["no_spread"]
    )
    assert (
        _fmt(1.4e-14, lv["b"]["zero_below"]) == "0" and _fmt(1.4e-14) == "1.400e-14" and _fmt(61.2139, 1e-7) == "61.21"
    )


def test_drivers_sorted_by_importance_in_panels_and_table(run, tmp_path, monkeypatch):
    from scipy.stats import spearmanr

    from reentry_mc.plots import montecarlo as mcp

    _, path = run
    seen = {}
    real = mcp.drivers

    def spy(data, units=None):
        seen["order"] = list(data)
        return real(data, units=units)

    monkeypatch.setattr(mcp, "drivers", spy)
    info = build_report(path, tmp_path / "d.html")
    df = rm.read_results(path)
    ok = df[df.status == "ok"]
    rho = {}
    for c in info["drivers_order"]:
        x = ok[c].to_numpy(dtype=float)
        rho[c] = abs(spearmanr(x, np.abs(ok["r_deploy_dps"]))[0]) if np.ptp(x) > 0 else -1.0
    expected = sorted(rho, key=lambda c: -rho[c])
    assert seen["order"] == info["drivers_order"] == expected
    assert expected[0] == "cs_scale"  # the known strong driver of |r|
    page = (tmp_path / "d.html").read_text(encoding="utf-8")
    table = page[page.index('<table id="rank-correlations">') :]
    table = table[: table.index("</table>")]
    assert [r.split("<td>", 2)[1].split("<", 1)[0] for r in table.split("<tr>")[2:]] == expected


def test_history_bands_are_magnitudes_on_the_time_to_deployment():
    from reentry_mc.stats.histories import history_bands

    rows = []
    for s in range(10):  # half on each separation side: r = +50 or -50; deployment at 100 + s
        t = np.linspace(0.0, 100.0 + s, 200)
        sign = 1.0 if s % 2 else -1.0
        rows.append(
            pd.DataFrame({"sample": s, "t_s": t, "p_dps": -3.0 * sign, "q_dps": 2.0 * sign, "r_dps": 50.0 * sign})
        )
    h = pd.concat(rows, ignore_index=True)
    deploy = {s: 100.0 + s for s in range(10)}
    deploy[9] = float("nan")  # not deployed: left out
    b = history_bands(h, deploy_times=deploy, points=219)
    assert b.attrs["axis"] == "t_to_deploy_s" and b.attrs["samples"] == 9 and b.attrs["excluded"] == 1
    t = b["t_to_deploy_s"].to_numpy()
    assert t[-1] == 0.0 and t[0] == -108.0
    shown = np.isfinite(b["abs_r_dps_median"].to_numpy())
    # every sample covers [-100, 0]; before -100 fewer than 90 % of the 9 (at most 8) still fly
    np.testing.assert_array_equal(shown, t >= -100.0 - 1e-9)
    for col, v in (("abs_r_dps", 50.0), ("abs_p_dps", 3.0), ("abs_q_dps", 2.0)):
        for k in ("lo", "median", "hi"):
            np.testing.assert_allclose(b[f"{col}_{k}"].to_numpy()[shown], v, rtol=1e-12)
    # on the time since entry, without deployment times
    b2 = history_bands(h, min_fraction=0.5)
    assert b2.attrs["axis"] == "t_s" and np.nanmax(b2["abs_r_dps_median"]) == 50.0


def test_worst_cases_without_replays_say_how_to_make_them(run, tmp_path):
    _, path = run
    out = tmp_path / "w.html"
    info = build_report(path, out)
    df = rm.read_results(path)
    top = df["sample"].to_numpy()[np.argsort(-np.abs(df["r_deploy_dps"].to_numpy()), kind="stable")[:10]]
    assert info["worst"]["sample"].tolist() == top.tolist() and info["replays"] == []
    page = out.read_text(encoding="utf-8")
    assert f"reentry-mc replay {os.path.basename(path)} --worst 10 --by r_deploy_dps" in page
    assert "worst_histories" not in info["figures"]
    # the percentile of each input among all samples, flagged beyond P5 / P95
    import re

    cells = re.findall(
        r'<td( class="tail-(?:high|low)")? data-input="([^"]+)" data-sample="(\d+)" data-percentile="([^"]+)" '
        r'data-tail="([^"]*)"',
        page,
    )
    assert len(cells) == 10 * len(info["drivers_order"])
    n = len(df)
    # the default dispersions draw these two angles uniformly over a full turn: no percentile, never flagged
    spec = rm.read_metadata(path)["dispersions"]
    turn = {c for c, d in spec.items() if d["dist"] == "uniform" and d["high"] - d["low"] == 360.0}
    assert turn == {"phib0_deg", "cg_offset_angle_deg"}
    for cls, c, s, pct, flag in cells:
        if c in turn:
            assert pct == "nan" and flag == "" and cls == ""
            continue
        x = df[c].to_numpy(dtype=float)
        v = x[df["sample"].to_numpy() == int(s)][0]
        assert float(pct) == pytest.approx(100.0 * ((x < v).sum() + 0.5 * (x == v).sum()) / n, abs=1e-12)
        want = "low" if float(pct) < 5 else "high" if float(pct) > 95 else ""
        assert flag == want and (cls != "") == (want != "")
    assert any(flag for *_, flag in cells)  # the worst cases have inputs in the tails (cs_scale)


def test_worst_cases_with_replays_show_their_histories(tmp_path, monkeypatch):
    path = tmp_path / "runs.parquet"
    df = rm.run_dispersions(n=30, seed=4, out=path, progress=False)
    reps = rm.replay(path, worst=3, out=rm.results.replays_path(path))
    other = int(df["sample"].to_numpy()[np.argsort(np.abs(df["r_deploy_dps"].to_numpy()))[0]])  # the smallest |r|
    rm.replay(path, other, out=rm.results.replays_path(path))

    def forbidden(*a, **k):
        raise AssertionError("the report ran the engine")

    monkeypatch.setattr(rm.engine._core, "run_batch", forbidden)
    monkeypatch.setattr(rm.engine._core, "trajectory", forbidden)
    info = build_report(path, tmp_path / "r.html")
    assert info["replays"] == [r.sample for r in reps] + [other]
    assert "worst_histories" in info["figures"]
    assert (
        info["worst"]["sample"].tolist()[:3] == [r.sample for r in reps]
        and info["worst"]["sample"].tolist()[-1] == other
    )
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    for r in reps:
        assert f"sample-{r.sample:012d}.parquet" in page
    assert "replayed (--sample)" in page and "--worst 10 --by r_deploy_dps</code> reruns" not in page
    # replays of another run (the results file replaced since) are not shown, and the page says so
    monkeypatch.undo()
    rm.run_dispersions(n=30, seed=5, out=path, progress=False, force=True, return_frame=False)
    info = build_report(path, tmp_path / "s.html")
    assert info["replays"] == [] and "belong to another run" in (tmp_path / "s.html").read_text(encoding="utf-8")
