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
    disp = {"base": "nominal", "theta0_deg": {"dist": "uniform", "low": 80.0, "high": 88.9},
            "q0_dps": {"dist": "normal", "mean": 0.0, "std": 30.0}}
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
