"""The unknowns calibrated from past flights (docs/flights.md, "Calibrating the unknowns").

- the kernel likelihood against closed forms: normal samples give the normal density with
  the bandwidth and the measurement variance added; the kernel equals scipy's gaussian_kde
  (1-D) and an average of scipy's multivariate normal densities (2-D);
- the posterior of a study against an independent computation (scipy's kernel densities);
- synthetic flights from held-out samples of an epistemic point the calibration is not told:
  the truth lies in the 90 % credible set in at least 85 % of 200 trials (measured: see
  docs/flights.md), and the posterior concentrates from 1 to 5 flights;
- the posterior file, verify --posterior, and bad input (one line, exit 2, or a warning).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import reentry_mc as rm
from reentry_mc.flights import FlightWarning
from reentry_mc.stats import calibration as cal
from study_texts import SIDE_FORCE

N = 1000
#: Samples below this index calibrate; the others are the pool the synthetic flights come from
#: (independent of the calibration's samples).
HELD_OUT = 500
SEED = 3
#: The stated measurement uncertainty of the synthetic flights, deg/s: a MEMS gyro's bias,
#: uniform in +-1 deg/s per axis (sd 1/sqrt(3) = 0.577), and its white noise 0.08 deg/s.
SIGMA_DPS = 0.6

STUDY = f"""
[study]
name = "calibration test"
n = {N}
seed = {SEED}

{SIDE_FORCE}
[epistemic.cs_spread]
key = "dispersions.cs_scale.sigma"
min = 0.15
max = 0.6

[epistemic]
points = 2
sampling = "lhs"
"""

NO_EPISTEMIC = """
[study]
n = 8
seed = 1

[design.roll_device]
key = "aero.roll_device"
values = [false, true]
"""


class Result:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


@pytest.fixture
def cli(capsys):
    from reentry_mc.cli import main

    def run(*args):
        capsys.readouterr()
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            rc = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return Result(rc, out, err)

    return run


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    d = tmp_path_factory.mktemp("calibration")
    (d / "study.toml").write_text(STUDY)
    df = rm.run_study(rm.Study.from_toml(d / "study.toml"), out=d / "study.ds", progress=False)
    calib = df[df["sample"] < HELD_OUT].reset_index(drop=True)
    calib.attrs = df.attrs
    pool = df[(df["sample"] >= HELD_OUT) & df["status"].eq("ok")].reset_index(drop=True)
    return d, df, calib, pool


def flights_of(pool, e, k, rng, *, sigma=SIGMA_DPS):
    """k synthetic flights of epistemic point e: held-out rows plus a gyro's drawn bias
    (uniform +-1 deg/s per body axis) and white noise, the transverse rate measured in body
    axes (the body rolled by a drawn angle: the bias does not rotate with the model's frame)."""
    g = pool[pool["epistemic_point"] == e]
    rows = g.iloc[rng.choice(len(g), k, replace=False)]
    roll = rng.uniform(0.0, 2.0 * math.pi, k)
    q, r = rows["q_deploy_dps"].to_numpy(), rows["r_deploy_dps"].to_numpy()
    qb, rb = q * np.cos(roll) + r * np.sin(roll), -q * np.sin(roll) + r * np.cos(roll)
    bias = rng.uniform(-1.0, 1.0, (k, 3))
    noise = rng.normal(0.0, 0.08, (k, 3))
    p = rows["p_deploy_dps"].to_numpy() + bias[:, 0] + noise[:, 0]
    tr = np.hypot(qb + bias[:, 1] + noise[:, 1], rb + bias[:, 2] + noise[:, 2])
    return pd.DataFrame(
        {
            "flight": [f"f{i}" for i in range(k)],
            "p_dps": p,
            "p_sigma_dps": sigma,
            "transverse_dps": tr,
            "transverse_sigma_dps": sigma,
        }
    )


def quiet_calibrate(*args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FlightWarning)
        return cal.calibrate(*args, **kwargs)


# ====================================================================== the kernel likelihood
def test_bandwidth_is_scotts_factor_times_the_robust_spread():
    rng = np.random.default_rng(0)
    x = np.column_stack([rng.normal(0, 2.0, 400), rng.standard_t(2, 400)])
    h = cal.bandwidths(x)
    factor = 400 ** (-1 / 6)  # d = 2
    spread = np.minimum(x.std(axis=0, ddof=1), stats.iqr(x, axis=0) / 1.349)
    np.testing.assert_allclose(h, spread * factor, rtol=1e-12)
    assert h[1] < x[:, 1].std(ddof=1) * factor  # heavy tails: the IQR decides


def test_kde_likelihood_of_normal_samples_is_the_normal_density_widened():
    """The kernel density of N(mu, tau^2) samples, the noise added, is N(y; mu, tau^2 + h^2 +
    s^2): exactly so for the normal's quantiles as the samples (a quadrature of the
    convolution), and within the sampling error for random samples."""
    mu, tau, s = 60.0, 15.0, 4.0
    y = np.array([20.0, 30.0, 50.0, 60.0, 75.0, 90.0, 100.0])
    n = 20_000
    x = stats.norm.ppf((np.arange(n) + 0.5) / n, mu, tau)
    h = float(cal.bandwidths(x)[0])
    ll = cal.kde_log_likelihood(x, y[:, None], np.full((y.size, 1), s))
    np.testing.assert_allclose(ll, stats.norm.logpdf(y, mu, math.sqrt(tau**2 + h**2 + s**2)), atol=3e-3)
    x = np.random.default_rng(1).normal(mu, tau, n)
    h = float(cal.bandwidths(x)[0])
    ll = cal.kde_log_likelihood(x, y[:, None], np.full((y.size, 1), s))
    np.testing.assert_allclose(ll, stats.norm.logpdf(y, mu, math.sqrt(tau**2 + h**2 + s**2)), atol=0.1)


def test_kde_likelihood_equals_scipy_gaussian_kde_in_one_dimension():
    rng = np.random.default_rng(2)
    x = rng.lognormal(3.0, 0.4, 300)
    h = float(cal.bandwidths(x)[0])
    y = np.linspace(5, 60, 12)
    for s in (0.0, 3.0):
        width = math.sqrt(h * h + s * s)
        ref = stats.gaussian_kde(x, bw_method=width / x.std(ddof=1))(y)
        ll = cal.kde_log_likelihood(x, y[:, None], np.full((y.size, 1), s))
        np.testing.assert_allclose(np.exp(ll), ref, rtol=1e-10)


def test_kde_likelihood_in_two_dimensions_is_the_mean_of_the_sample_kernels():
    rng = np.random.default_rng(3)
    x = np.column_stack([rng.normal(0, 1, 60), rng.gamma(3, 10, 60)])
    h = cal.bandwidths(x)
    y, s = np.array([0.3, 25.0]), np.array([0.5, 2.0])
    ref = np.mean([stats.multivariate_normal.pdf(y, xi, np.diag(h**2 + s**2)) for xi in x])
    assert cal.kde_log_likelihood(x, y, s)[0] == pytest.approx(math.log(ref), rel=1e-12)
    # failed samples (no deployment) count in n: the likelihood falls by their share
    assert cal.kde_log_likelihood(x, y, s, n_total=80)[0] == pytest.approx(math.log(ref * 60 / 80), rel=1e-12)


def test_credible_set_and_weighted_quantile():
    w = np.array([0.05, 0.5, 0.3, 0.15])
    assert cal.credible_set(w, 0.9).tolist() == [False, True, True, True]
    assert cal.credible_set(w, 0.5).tolist() == [False, True, False, False]
    assert cal.weighted_quantile([3.0, 1.0, 2.0], [0.2, 0.5, 0.3], 0.5) == 1.0
    assert cal.weighted_quantile([3.0, 1.0, 2.0], [0.2, 0.5, 0.3], 0.81) == 3.0


# ====================================================================== the posterior of a study
def test_posterior_against_an_independent_computation(study):
    _, _, calib, pool = study
    fl = flights_of(pool, 1, 3, np.random.default_rng(5))
    c = quiet_calibrate(calib, fl)
    # scipy: each point's 2-D product kernel as the mean of multivariate normals, flights multiplied
    logl = []
    for e in range(4):
        g = calib[(calib["epistemic_point"] == e) & calib["status"].eq("ok")]
        x = np.column_stack([g["p_deploy_dps"], np.hypot(g["q_deploy_dps"], g["r_deploy_dps"])])
        factor = len(x) ** (-1 / 6)
        h = np.minimum(x.std(axis=0, ddof=1), stats.iqr(x, axis=0) / 1.349) * factor
        total = 0.0
        for _, f in fl.iterrows():
            cov = np.diag(h**2 + SIGMA_DPS**2)
            dens = stats.multivariate_normal(mean=np.zeros(2), cov=cov).logpdf(
                np.array([f.p_dps, f.transverse_dps]) - x
            )
            total += float(np.logaddexp.reduce(dens) - math.log((calib["epistemic_point"] == e).sum()))
        logl.append(total)
    logl = np.array(logl)
    w = np.exp(logl - logl.max())
    w /= w.sum()
    np.testing.assert_allclose(c.frame["log_likelihood"], logl, rtol=1e-9)
    np.testing.assert_allclose(c.posterior, w, atol=1e-12)
    assert c.effective_points == pytest.approx(1.0 / np.sum(w**2))
    sf = c.parameters["side_force"]["probabilities"]
    assert sf["paper-calibrated"] == pytest.approx(w[0] + w[1])
    cs = c.parameters["cs_spread"]
    xs = c.frame["cs_spread"].to_numpy()
    assert cs["mean"] == pytest.approx(float(np.dot(w, xs)))


def test_the_truth_is_in_the_90_percent_credible_set_and_the_posterior_concentrates(study):
    """The truth: an epistemic point drawn uniformly (the prior), not told to the
    calibration; its flights are held-out samples with a gyro's bias and noise."""
    _, _, calib, pool = study
    rng = np.random.default_rng(11)
    trials = 200
    covered = 0
    for _ in range(trials):
        e = int(rng.integers(4))
        c = quiet_calibrate(calib, flights_of(pool, e, 3, rng))
        covered += bool(c.frame["in_credible_set"][e])
    assert covered / trials >= 0.85, f"coverage {covered / trials}"

    sd = {1: [], 5: []}
    truth_weight = {1: [], 5: []}
    for _ in range(100):
        e = int(rng.integers(4))
        fl = flights_of(pool, e, 5, rng)
        for k in (1, 5):
            c = quiet_calibrate(calib, fl.iloc[:k])
            sd[k].append(c.parameters["cs_spread"]["sd"])
            truth_weight[k].append(c.posterior[e])
    assert np.mean(sd[5]) < 0.9 * np.mean(sd[1])
    assert np.mean(truth_weight[5]) > np.mean(truth_weight[1]) + 0.05


# ====================================================================== files and the command line
def test_calibrate_and_verify_with_the_posterior(study, cli, tmp_path):
    d, df, _, pool = study
    fl = flights_of(pool, 0, 3, np.random.default_rng(7))
    fl["altitude_m"] = 4572.0
    fl["vehicle"] = "paper"
    fl.to_csv(tmp_path / "flights.csv", index=False)
    out = tmp_path / "posterior.parquet"
    r = cli("calibrate", d / "study.ds", "--flights", tmp_path / "flights.csv", "-o", out)
    assert r.returncode == 0, r.stderr
    assert "effective number of points" in r.stdout and "side_force: posterior probability" in r.stdout
    post = rm.read_posterior(out)
    assert list(post["epistemic_point"]) == [0, 1, 2, 3]
    assert post["posterior"].sum() == pytest.approx(1.0)
    assert post.attrs["n_flights"] == 3 and post.attrs["quantities"] == ["p_dps", "transverse_dps"]
    assert "kernel density" in post.attrs["method"] and "Scott" in post.attrs["bandwidth_rule"]
    assert set(post.attrs["parameters"]) == {"side_force", "cs_spread"}
    # an existing output needs --force; the inputs are never replaced
    r = cli("calibrate", d / "study.ds", "--flights", tmp_path / "flights.csv", "-o", out)
    assert r.returncode == 2 and "--force" in r.stderr
    r = cli(
        "calibrate", d / "study.ds", "--flights", tmp_path / "flights.csv", "-o", tmp_path / "flights.csv", "--force"
    )
    assert r.returncode == 2 and "inputs" in r.stderr
    assert (tmp_path / "flights.csv").read_text().startswith("flight,")

    limits = tmp_path / "limits.toml"
    limits.write_text("[requirement]\ncoverage = 0.99\nconfidence = 0.9\n[limits]\nr_deploy_dps = { max = 120 }\n")
    v = rm.verify(df, limits, posterior=out)
    passing = v.points[v.points["verdict"] == "PASS"]["epistemic_point"].to_numpy()
    expected = float(post.set_index("epistemic_point").loc[passing, "posterior"].sum())
    assert v.posterior["p_pass"].iloc[0] == pytest.approx(expected)
    r = cli("verify", d / "study.ds", "--limits", limits, "--posterior", out)
    robust = rm.verify(df, limits)
    assert r.returncode == (0 if robust.verdict == "ROBUST PASS" else 3)
    assert "under the posterior: PASS with posterior probability" in r.stdout
    pb = cal.posterior_pbox(df, out)
    F = np.vstack([pb[f"F_{e}"] for e in range(4)])
    np.testing.assert_allclose(pb["posterior_cdf"], post["posterior"].to_numpy() @ F)
    assert (pb["lower"] <= pb["credible_lower"] + 1e-15).all() and (pb["credible_upper"] <= pb["upper"] + 1e-15).all()


def test_the_study_report_shows_what_past_flights_say(study, cli, tmp_path):
    import re

    d, df, _, pool = study
    fl = flights_of(pool, 0, 3, np.random.default_rng(11))
    fl.to_csv(tmp_path / "flights.csv", index=False)
    post_path = tmp_path / "posterior.parquet"
    assert cli("calibrate", d / "study.ds", "--flights", tmp_path / "flights.csv", "-o", post_path).returncode == 0
    limits = tmp_path / "limits.toml"
    limits.write_text("[requirement]\ncoverage = 0.99\nconfidence = 0.9\n[limits]\nr_deploy_dps = { max = 120 }\n")
    html_path = tmp_path / "study.html"
    r = cli("report", d / "study.ds", "-o", html_path, "--limits", limits, "--posterior", post_path)
    assert r.returncode == 0, r.stderr
    page = html_path.read_text()
    assert 'id="calibration"' in page and "What past flights say" in page
    # each design point's posterior P(PASS): the posterior weight of its passing epistemic points
    post = rm.read_posterior(post_path)
    w = post.set_index("epistemic_point")["posterior"]
    pts = rm.verify(df, limits).points
    table = page[page.index("id='posterior-verdict'") :]
    table = table[: table.index("</table>")]
    for dp, g in pts.groupby("design_point"):
        p_pass = float(w.loc[g[g["verdict"] == "PASS"]["epistemic_point"]].sum())
        row = re.search(rf"<th scope='row'>d{dp}:.*?</tr>", table).group(0)
        assert f"<td>{p_pass:.3f}</td>" in row
    # the parameters' posteriors and every point's weight, as the posterior file holds them
    sf = post.attrs["parameters"]["side_force"]["probabilities"]
    assert all(f"{k} {v:.3f}" in page for k, v in sf.items())
    weights = page[page.index("id='posterior-weights'") :]
    for e, x in w.items():
        assert re.search(rf"<th scope='row'>e{e}</th>.*?<td>{x:.3f}</td>", weights)
    assert page.count("data:image/png;base64,") == 4  # trade, p-box, drivers, the posterior p-box
    assert 'id="posterior-line"' in page  # a line in the verdict box
    # without limits: the section, no posterior verdict
    r = cli("report", d / "study.ds", "-o", tmp_path / "plain.html", "--posterior", post_path)
    assert r.returncode == 0 and "posterior-verdict" not in (tmp_path / "plain.html").read_text()
    assert 'id="calibration"' in (tmp_path / "plain.html").read_text()
    # the posterior is an input: never written over
    r = cli("report", d / "study.ds", "-o", post_path, "--posterior", post_path, "--force")
    assert r.returncode == 2 and "inputs" in r.stderr
    assert rm.read_posterior(post_path).attrs["n_flights"] == 3
    # a run's results file has no epistemic points to weigh
    run = tmp_path / "run.parquet"
    rm.run_dispersions(n=4, seed=1, out=run, progress=False)
    r = cli("report", run, "-o", tmp_path / "run.html", "--posterior", post_path)
    assert r.returncode == 2 and "invalid --posterior" in r.stderr and "a study's dataset" in r.stderr
    assert not (tmp_path / "run.html").exists()


def write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("flight,p_dps,p_sigma_dps,yaw_dps\na,0.1,0.6,3\n", ["unknown column", "column yaw_dps"]),
        ("flight,transvers_dps,transverse_sigma_dps\na,60,0.6\n", ["did you mean 'transverse_dps'"]),
        ("flight,transverse_dps\na,60\n", ["transverse_sigma_dps", "measurement uncertainty"]),
        ("p_dps,p_sigma_dps\n0.1,0.6\n", ["column flight", "missing"]),
        ("flight,altitude_m\na,4572\n", ["no observed quantity"]),
        ("flight,transverse_dps,transverse_sigma_dps\na,60,0\n", ["> 0 deg/s", "line 2"]),
        ("flight,transverse_dps,transverse_sigma_dps\na,abc,0.6\n", ["'abc' is not a number"]),
        ("flight,transverse_dps,transverse_sigma_dps\na,60,0.6\na,61,0.6\n", ["given twice"]),
        (
            "flight,p_dps,p_sigma_dps,transverse_dps,transverse_sigma_dps,omega_dps,omega_sigma_dps\na,0,1,60,1,60,1\n",
            ["sqrt(p^2 + transverse^2)"],
        ),
        ("flight,transverse_dps,transverse_sigma_dps\n", ["no flight"]),
    ],
)
def test_bad_flights_tables(study, cli, tmp_path, text, words):
    d = study[0]
    f = write(tmp_path / "flights.csv", text)
    r = cli("calibrate", d / "study.ds", "--flights", f, "-o", tmp_path / "post.parquet")
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("reentry-mc: error: invalid past-flights table")
    for w in words:
        assert w in r.stderr
    assert not (tmp_path / "post.parquet").exists()
    with pytest.raises(rm.TableError):
        rm.read_flight_table(f)


def test_bad_calibrations(study, cli, tmp_path):
    d = study[0]
    ok = "flight,transverse_dps,transverse_sigma_dps,altitude_m\na,60,0.6,4572\n"
    f = write(tmp_path / "flights.csv", ok)
    # a study without an epistemic axis
    write(tmp_path / "plain.toml", NO_EPISTEMIC)
    rm.run_study(tmp_path / "plain.toml", out=tmp_path / "plain.ds", progress=False, return_frame=False)
    r = cli("calibrate", tmp_path / "plain.ds", "--flights", f, "-o", tmp_path / "p.parquet")
    assert r.returncode == 2 and "no epistemic axis" in r.stderr and r.stderr.count("\n") == 1
    # a design point outside the study
    r = cli("calibrate", d / "study.ds", "--flights", f, "-o", tmp_path / "p.parquet", "--design-point", "3")
    assert r.returncode == 2 and "--design-point" in r.stderr and "0..0" in r.stderr
    # a deployment outside the study's altitudes
    g = write(tmp_path / "high.csv", ok.replace("4572", "6000"))
    r = cli("calibrate", d / "study.ds", "--flights", g, "-o", tmp_path / "p.parquet")
    assert r.returncode == 2 and "flight 'a' deployed at 6000 m" in r.stderr and "4572-4572 m" in r.stderr
    # a quantity the table does not give
    r = cli("calibrate", d / "study.ds", "--flights", f, "-o", tmp_path / "p.parquet", "--quantities", "p_dps")
    assert r.returncode == 2 and "--quantities" in r.stderr
    # a plain run is not a study
    rm.run_dispersions(n=4, seed=0, out=tmp_path / "run.parquet", progress=False, return_frame=False)
    r = cli("calibrate", tmp_path / "run.parquet", "--flights", f, "-o", tmp_path / "p.parquet")
    assert r.returncode == 2 and "not a study" in r.stderr
    assert not (tmp_path / "p.parquet").exists()


def test_another_vehicle_is_a_warning_naming_the_flight(study, cli, tmp_path):
    d = study[0]
    f = write(
        tmp_path / "flights.csv",
        "flight,transverse_dps,transverse_sigma_dps,vehicle,mass_kg\n"
        "ours,60,0.6,paper,915\nslim,60,0.6,slim payload,404.3\n",
    )
    r = cli("calibrate", d / "study.ds", "--flights", f, "-o", tmp_path / "p.parquet")
    assert r.returncode == 0
    warned = [x for x in r.stderr.splitlines() if x.startswith("reentry-mc: warning:")]
    assert any("flight 'slim' is of vehicle 'slim payload', the study's is 'paper'" in x for x in warned)
    assert any("flight 'slim' has mass_kg 404.3 kg" in x for x in warned)
    assert not any("'ours'" in x for x in warned)


def test_verify_with_a_posterior_of_another_study_or_a_run(study, cli, tmp_path):
    d, df, calib, pool = study
    out = tmp_path / "post.parquet"
    quiet_calibrate(calib, flights_of(pool, 2, 2, np.random.default_rng(1)), out=out)
    limits = write(
        tmp_path / "limits.toml",
        "[requirement]\ncoverage = 0.9\nconfidence = 0.5\n[limits]\nr_deploy_dps = { max = 500 }\n",
    )
    rm.run_dispersions(n=30, seed=0, out=tmp_path / "run.parquet", progress=False, return_frame=False)
    r = cli("verify", tmp_path / "run.parquet", "--limits", limits, "--posterior", out)
    assert r.returncode == 2 and "--posterior" in r.stderr
    bad = pd.read_parquet(out)
    bad.attrs = dict(rm.read_posterior(out).attrs)
    bad.attrs["study"] = dict(bad.attrs["study"], identity="0123456789abcdef")
    with pytest.raises(rm.InvalidParameterError, match="a posterior of this study"):
        rm.verify(df, limits, posterior=bad)
    r = cli("verify", d / "study.ds", "--limits", limits, "--posterior", tmp_path / "run.parquet")
    assert r.returncode == 2 and "not written by reentry-mc calibrate" in r.stderr


def test_a_flight_file_makes_a_row_and_the_shipped_table_reads():
    from pathlib import Path

    from reentry_mc.flight_table import observation_row

    root = Path(__file__).resolve().parents[1] / "examples" / "flights"
    raw = pd.read_csv(root / "flight_typical.csv", comment="#")
    at = raw[raw["deploy"] == 1].iloc[0]  # the deployment row
    row = observation_row(root / "flight_typical.csv", sigma_dps=0.58)
    assert row["p_dps"] == pytest.approx(at["p_dps"], abs=1e-12)
    assert row["transverse_dps"] == pytest.approx(math.hypot(at["q_dps"], at["r_dps"]), rel=1e-12)
    assert row["transverse_sigma_dps"] == 0.58 and row["vehicle"] == "paper"
    t = rm.read_flight_table(pd.DataFrame([row]))
    assert t.quantities == ("p_dps", "transverse_dps")
    shipped = rm.read_flight_table(root / "past_flights.csv")
    assert len(shipped.names) == 10 and shipped.comments[0].startswith("SYNTHETIC past flights")
    assert shipped.quantities == ("p_dps", "transverse_dps")
