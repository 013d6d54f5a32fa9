"""Sobol' (Saltelli) design and variance-based sensitivity of |r| at deployment.

- the design's marginals are the spec's laws (KS, p > 0.001) and it is deterministic;
- on the Ishigami function (indices known in closed form) the same design -> inverse
  CDF -> SALib path recovers the indices;
- end to end: run_dispersions(design="sobol") -> build_report gives the Sobol table, with
  cs_scale (the side-force amplitude) the dominant driver of the yaw rate at deployment.
"""

from __future__ import annotations

import html.parser

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import reentry_mc as rm
from reentry_mc.stats import sensitivity
from reentry_mc.dispersions import PARAMETERS, DispersionSpec, nominal_values, sobol_design, sobol_problem
from reentry_mc.report import build_report

V = rm.Vehicle.paper()
P_MIN = 1e-3

LAWS = {
    "p0_dps": ({"dist": "normal", "mean": 90.0, "std": 5.0}, stats.norm(loc=90.0, scale=5.0)),
    "cs_scale": ({"dist": "lognormal", "median": 1.2, "sigma": 0.3}, stats.lognorm(s=0.3, scale=1.2)),
    "phib0_deg": ({"dist": "uniform", "low": 0.0, "high": 360.0}, stats.uniform(loc=0.0, scale=360.0)),
    "theta0_deg": (
        {"dist": "truncnormal", "mean": -20.0, "std": 5.0, "low": -28.0, "high": -10.0},
        stats.truncnorm(a=-8.0 / 5.0, b=10.0 / 5.0, loc=-20.0, scale=5.0),
    ),
}


# --------------------------------------------------------------------------- the design
@pytest.mark.parametrize("second_order", [False, True])
def test_design_marginals_size_and_determinism(second_order):
    spec = DispersionSpec(
        {**{k: d for k, (d, _) in LAWS.items()}, "q0_dps": {"dist": "fixed", "value": 2.5}}, base="nominal"
    )
    names = spec.dispersed
    D, n_base = len(names), 512
    a = sobol_design(spec, V, 11, n_base, second_order=second_order)
    n = n_base * ((2 * D + 2) if second_order else (D + 2))
    assert set(a) == {p.name for p in PARAMETERS if p.requires is None}  # the paper vehicle has no [parachute]
    assert all(x.shape == (n,) and x.dtype == np.float64 and np.all(np.isfinite(x)) for x in a.values())
    for k, (_, law) in LAWS.items():
        res = stats.kstest(a[k], law.cdf)
        assert res.pvalue > P_MIN, f"{k}: KS p = {res.pvalue:.2e}"
        # a wrong law is rejected by the same check
        wrong = stats.norm(loc=law.mean() + 0.2 * law.std(), scale=law.std())
        assert stats.kstest(a[k], wrong.cdf).pvalue < P_MIN, k
    # not dispersed: fixed value, or the vehicle's nominal
    nom = nominal_values(V)
    assert np.all(a["q0_dps"] == 2.5)
    for p in PARAMETERS:
        if p.name not in LAWS and p.name != "q0_dps" and p.requires is None:
            assert np.all(a[p.name] == nom[p.name]), p.name
    # deterministic in (seed, n_base); another seed or base is another design
    b = sobol_design(spec, V, 11, n_base, second_order=second_order)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    c = sobol_design(spec, V, 12, n_base, second_order=second_order)
    assert not np.array_equal(a["p0_dps"], c["p0_dps"])
    d = sobol_design(spec, V, 11, n_base // 2, second_order=second_order)
    assert d["p0_dps"].shape == (n // 2,)
    # Saltelli structure: row block i is A_i, AB_i^(j) (column j from B), ..., B_i
    step = (2 * D + 2) if second_order else (D + 2)
    A = {k: a[k][0::step] for k in names}
    B = {k: a[k][step - 1 :: step] for k in names}
    for j, kj in enumerate(names):
        for k in names:
            np.testing.assert_array_equal(a[k][1 + j :: step], B[k] if k == kj else A[k])


def test_design_rejects_bad_n_base_and_empty_spec():
    spec = DispersionSpec({"p0_dps": LAWS["p0_dps"][0]}, base="nominal")
    for bad in (0, 3, 12, 100, -8, 2.0, True, None):
        with pytest.raises(ValueError, match="n_base"):
            sobol_design(spec, V, 0, bad)
    with pytest.raises(ValueError, match="dispersed"):
        sobol_design(DispersionSpec({"p0_dps": {"dist": "fixed", "value": 1.0}}, base="nominal"), V, 0, 8)
    with pytest.raises(ValueError, match="second"):
        sobol_design(spec, V, 0, 8, second_order=True)


# --------------------------------------------------------------------------- Ishigami
ISHIGAMI = {  # a = 7, b = 0.1, x_i ~ U(-pi, pi)
    "S1": {"x1": 0.3139, "x2": 0.4424, "x3": 0.0},
    "ST": {"x1": 0.5576, "x2": 0.4424, "x3": 0.2437},
}


def test_ishigami_indices_through_the_design_path():
    from SALib.analyze import sobol as salib

    u = {"dist": "uniform", "low": -180.0, "high": 180.0}
    # dispersed order follows PARAMETERS: psi0_deg, phi0_deg, phib0_deg -> x1, x2, x3
    spec = DispersionSpec({"phib0_deg": u, "psi0_deg": u, "phi0_deg": u}, base="nominal")
    names = spec.dispersed
    assert names == ["psi0_deg", "phi0_deg", "phib0_deg"]
    x = sobol_design(spec, V, 2024, 4096)
    x1, x2, x3 = (np.radians(x[k]) for k in names)
    y = np.sin(x1) + 7.0 * np.sin(x2) ** 2 + 0.1 * x3**4 * np.sin(x1)
    res = salib.analyze(sobol_problem(names), y, calc_second_order=False, conf_level=0.95, seed=0)
    for i, xi in enumerate(("x1", "x2", "x3")):
        for key in ("S1", "ST"):
            got, conf, exact = float(res[key][i]), float(res[key + "_conf"][i]), ISHIGAMI[key][xi]
            assert abs(got - exact) <= max(conf, 0.05), f"{key} {xi}: {got:.4f} +- {conf:.4f}, exact {exact}"


# --------------------------------------------------------------------------- end to end
class _Cells(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids, self.rows, self._p = set(), {}, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "tr" and "data-parameter" in a:
            self._p = a["data-parameter"]
            self.rows[self._p] = {}
        if tag == "td" and "data-index" in a and self._p is not None:
            self.rows[self._p][a["data-index"]] = float(a["data-value"])


SPEC3 = {
    "cs_scale": {"dist": "lognormal", "median": 1.0, "sigma": 0.3},
    "density_scale": {"dist": "normal", "mean": 1.0, "std": 0.05},
    "p0_dps": {"dist": "normal", "mean": 90.0, "std": 5.0},
}
#: The same as a run's ``dispersions`` argument: only these three dispersed.
SPEC3_ONLY = {"base": "nominal", **SPEC3}


@pytest.fixture(scope="module")
def sobol_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("sobol")
    out = d / "s.parquet"
    df = rm.run_dispersions(
        design="sobol", sobol_base=32, seed=3, dispersions=SPEC3_ONLY, out=out, progress=False, chunk_size=64
    )
    return d, out, df


def test_sobol_run_metadata_and_rows(sobol_run):
    _, out, df = sobol_run
    names = DispersionSpec(SPEC3, base="nominal").dispersed
    assert len(df) == 32 * (len(names) + 2) and (df["status"] == "ok").all()
    md = rm.read_metadata(out)
    assert md["design"] == "sobol" and md["sobol_base"] == 32 and md["second_order"] is False
    assert md["sobol_parameters"] == names and md["n"] == len(df)
    # the inputs are the design's rows, in order, whatever the chunking
    x = sobol_design(DispersionSpec(SPEC3, base="nominal"), V, 3, 32)
    for k, col in x.items():
        np.testing.assert_array_equal(df[k].to_numpy(), col, err_msg=k)
    # a random run records its design too
    assert rm.run_dispersions(n=2, seed=0, progress=False).attrs["design"] == "random"


def test_sobol_report_has_the_table_and_cs_scale_dominates(sobol_run):
    d, out, _ = sobol_run
    info = build_report(out, d / "s.html")
    sob = info["sobol"]
    assert isinstance(sob, pd.DataFrame)
    assert list(sob.columns) == ["parameter", "S1", "S1_conf", "ST", "ST_conf"]
    assert set(sob["parameter"]) == set(SPEC3)
    assert list(sob["ST"]) == sorted(sob["ST"], reverse=True)
    assert sob["parameter"].iloc[0] == "cs_scale", sob
    # N = 32 keeps the test short; the bootstrap intervals are wide, so only the ranking is checked
    assert (
        sob.loc[0, "ST"] > 0.5
        and sob.loc[0, "ST"] - sob.loc[0, "ST_conf"] > (sob["ST"] + sob["ST_conf"]).iloc[1:].max()
    )
    assert sob.set_index("parameter")["S1"].idxmax() == "cs_scale"
    assert "sobol" in info["figures"]
    text = (d / "s.html").read_text(encoding="utf-8")
    p = _Cells()
    p.feed(text)
    assert {"sobol", "sobol-indices"} <= p.ids
    assert "not computed" not in text
    assert set(p.rows) == set(SPEC3)
    for r in sob.itertuples():
        for k in ("S1", "S1_conf", "ST", "ST_conf"):
            assert p.rows[r.parameter][k] == getattr(r, k)
    # the notebook function gives the same numbers
    again = sensitivity.sobol_indices(rm.read_results(out))
    pd.testing.assert_frame_equal(again, sob)


def test_sobol_report_sorts_the_rank_correlations_by_rho(sobol_run, tmp_path, monkeypatch):
    """The panels follow the total index ST; the rank-correlation table stays sorted by |rho|,
    also when the two orders differ (here the indices are reversed to make them differ)."""
    from scipy.stats import spearmanr

    _, out, _ = sobol_run
    real = sensitivity.sobol_indices

    def reversed_indices(df, *a, **k):
        sob = real(df, *a, **k)
        flipped = sob.iloc[::-1].reset_index(drop=True)
        flipped["ST"] = sorted(sob["ST"], reverse=True)
        flipped.attrs.update(sob.attrs)
        return flipped

    monkeypatch.setattr(sensitivity, "sobol_indices", reversed_indices)
    info = build_report(out, tmp_path / "s.html")
    assert info["drivers_order"][0] != "cs_scale"  # the panels by the (reversed) ST
    df = rm.read_results(out)
    ok = df[df.status == "ok"]
    rho = {c: abs(spearmanr(ok[c], ok["r_deploy_dps"].abs())[0]) for c in SPEC3}
    page = (tmp_path / "s.html").read_text(encoding="utf-8")
    table = page[page.index('<table id="rank-correlations">') :]
    table = table[: table.index("</table>")]
    rows = [r.split("<td>", 2)[1].split("<", 1)[0] for r in table.split("<tr>")[2:]]
    assert rows == sorted(rho, key=lambda c: -rho[c]) and rows[0] == "cs_scale"
    assert "sorted by |rho|" in page


def test_random_run_report_keeps_the_not_computed_sentence(tmp_path):
    out = tmp_path / "r.parquet"
    rm.run_dispersions(n=12, seed=1, dispersions=SPEC3_ONLY, out=out, progress=False)
    info = build_report(out, tmp_path / "r.html")
    assert info["sobol"] is None
    assert "not computed" in (tmp_path / "r.html").read_text(encoding="utf-8")
    with pytest.raises(ValueError, match="not a Sobol design"):
        sensitivity.sobol_indices(rm.read_results(out))


def test_failed_samples_make_the_indices_not_computable(tmp_path):
    # theta0 = 89 deg with q0 > 0 hits the Euler singularity at once
    spec = {
        "base": "nominal",
        "theta0_deg": {"dist": "fixed", "value": 89.0},
        "q0_dps": {"dist": "choice", "values": [20.0, -20.0], "probabilities": [0.5, 0.5]},
        "cs_scale": SPEC3["cs_scale"],
    }
    out = tmp_path / "f.parquet"
    df = rm.run_dispersions(design="sobol", sobol_base=4, seed=0, dispersions=spec, out=out, progress=False)
    assert len(df) == 16 and (df["status"] != "ok").any() and (df["status"] == "ok").any()
    info = build_report(out, tmp_path / "f.html")
    assert info["sobol"] is None
    text = " ".join((tmp_path / "f.html").read_text(encoding="utf-8").split())
    assert "could not be computed" in text and "euler_singularity" in text and "every row" in text
    with pytest.raises(ValueError, match="euler_singularity"):
        sensitivity.sobol_indices(df)


def test_run_dispersions_sobol_argument_errors():
    with pytest.raises(ValueError, match=r"invalid n: 100 .*n = 160"):
        rm.run_dispersions(n=100, design="sobol", sobol_base=32, dispersions=SPEC3_ONLY, progress=False)
    with pytest.raises(ValueError, match="sobol_base"):
        rm.run_dispersions(design="sobol", sobol_base=24, dispersions=SPEC3_ONLY, progress=False)
    with pytest.raises(ValueError, match="sobol_base"):
        rm.run_dispersions(design="sobol", dispersions=SPEC3_ONLY, progress=False)
    with pytest.raises(ValueError, match="design"):
        rm.run_dispersions(n=4, design="lhs", progress=False)
    with pytest.raises(ValueError, match="start"):
        rm.run_dispersions(design="sobol", sobol_base=2, start=4, dispersions=SPEC3_ONLY, progress=False)
    with pytest.raises(ValueError, match="not supported yet"):
        rm.run_dispersions(
            design="sobol", sobol_base=2, dispersions=SPEC3_ONLY, progress=False, client=object(), out="x"
        )
    # n given and equal is accepted
    df = rm.run_dispersions(n=10, design="sobol", sobol_base=2, dispersions=SPEC3_ONLY, progress=False)
    assert len(df) == 10 and df.attrs["sobol_base"] == 2


def test_cli_sobol_design(tmp_path, capsys):
    from reentry_mc.cli import main

    toml = tmp_path / "d.toml"
    DispersionSpec(SPEC3, base="nominal").to_toml(toml)
    out = tmp_path / "c.parquet"
    assert (
        main(["run", "--design", "sobol", "--sobol-base", "2", "--dispersions", str(toml), "-o", str(out), "-q"]) == 0
    )
    assert "(10 samples)" in capsys.readouterr().out
    md = rm.read_metadata(out)
    assert md["design"] == "sobol" and md["sobol_base"] == 2
    assert (
        main(
            [
                "run",
                "--design",
                "sobol",
                "--sobol-base",
                "2",
                "-n",
                "12",
                "--dispersions",
                str(toml),
                "-o",
                str(tmp_path / "x.parquet"),
                "-q",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid -n: 12" in err and "n = 10" in err
    assert main(["run", "--design", "sobol", "-o", str(tmp_path / "y.parquet"), "-q"]) == 2
    assert "--sobol-base" in capsys.readouterr().err
    assert main(["run", "--sobol-base", "4", "-o", str(tmp_path / "z.parquet"), "-q"]) == 2
    assert "--design sobol" in capsys.readouterr().err


def test_rows_that_share_a_trajectory_equal_each_row_run_alone():
    # a Saltelli design repeats A's trajectory inputs in the rows AB_j of the attitude
    # parameters, and the core integrates a repeated trajectory once for the chunk
    # (reentry_core::shared_trajectories): every row must equal the row run alone, in a
    # batch of one (nothing to share), to the last bit
    from reentry_mc import engine
    from reentry_mc.dispersions import to_core_columns
    from reentry_mc.results import OUTPUT_COLUMNS

    spec = DispersionSpec.default(V)
    df = rm.run_dispersions(design="sobol", sobol_base=2, seed=5, progress=False)
    cols = to_core_columns(sobol_design(spec, V, 5, 2))
    keys = np.stack([cols[k] for k in ("mass_scale", "drag_scale", "density_scale", "flight_path_rad")], axis=1)
    assert len(np.unique(keys, axis=0)) < len(df) // 2, "the design repeats trajectory inputs"
    numeric = [c for c in OUTPUT_COLUMNS if pd.api.types.is_float_dtype(df[c])]
    assert "r_deploy_dps" in numeric and "t_deploy_s" in numeric
    for i in range(len(df)):
        alone = engine.outcome_frame(engine.run_core_batch(V, {k: c[i : i + 1] for k, c in cols.items()}, threads=1)[0])
        assert alone["status"].iloc[0] == df["status"].iloc[i] == "ok"
        np.testing.assert_array_equal(
            df[numeric].iloc[i].to_numpy(dtype=float), alone[numeric].iloc[0].to_numpy(dtype=float), err_msg=f"row {i}"
        )
