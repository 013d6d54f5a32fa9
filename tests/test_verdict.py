"""The verdict: limits, Clopper-Pearson and order-statistic tolerance bounds, required n.

Every rank, bound and count is checked against an independent computation: exact
binomial sums with ``fractions.Fraction`` and ``math.comb`` (no scipy), a bisection of
the binomial CDF for the Clopper-Pearson bound, sorted arrays for the order statistics,
and the closed form ``ceil(ln(1 - C) / ln(p))`` for the zero-failure sample count.
The command line is checked for its table, its exit codes (0 PASS, 3 FAIL, 4 NOT ENOUGH
SAMPLES, 2 bad input) and its one-line errors naming the file, TOML key and line.
"""

from __future__ import annotations

import doctest
import math
import subprocess
import sys
from fractions import Fraction

import numpy as np
import pandas as pd
import pytest

import reentry_mc as rm
from reentry_mc.errors import ConfigError, InvalidParameterError
from reentry_mc.stats import verdict as V

MODULE = [sys.executable, "-m", "reentry_mc.cli"]
REQ = {"coverage": 0.99, "confidence": 0.90}


# --------------------------------------------------------------------------- independent binomials
def binom_cdf_exact(k: int, n: int, p: Fraction) -> Fraction:
    """P(Binomial(n, p) <= k), exactly."""
    return sum((math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(k + 1)), Fraction(0))


def rank_brute(n: int, p: Fraction, c: Fraction) -> int | None:
    """Smallest r with P(B(n, p) <= r - 1) >= c, by summing the pmf term by term."""
    acc = Fraction(0)
    for r in range(1, n + 1):
        acc += math.comb(n, r - 1) * p ** (r - 1) * (1 - p) ** (n - r + 1)
        if acc >= c:
            return r
    return None


def required_n_brute(p: Fraction, c: Fraction, k: int) -> int:
    n = k + 1
    while binom_cdf_exact(k, n, 1 - p) > 1 - c:
        n += 1
    return n


def cp_upper_bisect(k: int, n: int, c: float) -> float:
    """The u with P(B(n, u) <= k) = 1 - c, by bisection on math.comb sums."""
    if k == n:
        return 1.0

    def cdf(u):
        return sum(math.comb(n, i) * u**i * (1 - u) ** (n - i) for i in range(k + 1))

    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if cdf(mid) > 1 - c:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


CASES = [
    (230, "99/100", "9/10"),
    (229, "99/100", "9/10"),
    (300, "99/100", "9/10"),
    (59, "95/100", "95/100"),
    (58, "95/100", "95/100"),
    (100, "9/10", "9/10"),
    (500, "99/100", "95/100"),
    (45, "95/100", "9/10"),
    (1000, "99/100", "9/10"),
]


@pytest.mark.parametrize("n, p, c", CASES)
def test_tolerance_rank_equals_a_brute_force_binomial_sum(n, p, c):
    want = rank_brute(n, Fraction(p), Fraction(c))
    assert V.tolerance_rank(n, float(Fraction(p)), float(Fraction(c))) == want


def test_the_rank_exists_exactly_from_the_zero_failure_count():
    for p, c in ((0.99, 0.90), (0.95, 0.95), (0.999, 0.90), (0.9, 0.99)):
        n0 = math.ceil(math.log(1 - c) / math.log(p))
        assert V.tolerance_rank(n0, p, c) is not None and V.tolerance_rank(n0 - 1, p, c) is None, (p, c)
    assert V.tolerance_rank(230, 0.99, 0.90) == 230  # the largest sample is the bound at the threshold


@pytest.mark.parametrize(
    "p, c, k",
    [
        ("99/100", "9/10", 0),
        ("99/100", "9/10", 1),
        ("99/100", "9/10", 3),
        ("95/100", "95/100", 0),
        ("95/100", "95/100", 2),
        ("999/1000", "9/10", 0),
        ("9/10", "99/100", 5),
    ],
)
def test_required_n_equals_a_brute_force_search_and_the_closed_form(p, c, k):
    pf, cf = Fraction(p), Fraction(c)
    got = V.required_n(float(pf), float(cf), k)
    assert got == required_n_brute(pf, cf, k)
    if k == 0:
        assert got == math.ceil(math.log(1 - float(cf)) / math.log(float(pf)))
    assert V.required_n(0.99, 0.90) == 230  # the success-run count: ceil(ln 0.10 / ln 0.99)


@pytest.mark.parametrize("k, n", [(0, 230), (0, 1000), (3, 1000), (12, 800), (50, 60), (60, 60)])
def test_one_sided_clopper_pearson_equals_a_bisection_of_the_binomial_cdf(k, n):
    assert V.cp_upper(k, n, 0.90) == pytest.approx(cp_upper_bisect(k, n, 0.90), abs=1e-9)


def test_pass_by_the_tolerance_bound_is_pass_by_clopper_pearson():
    """For every k outside a max limit: x_(r) <= limit  <=>  CP upper bound of k/n <= 1 - coverage."""
    for n in (230, 250, 400, 1000):
        r = rank_brute(n, Fraction(99, 100), Fraction(9, 10))
        for k in range(15):
            x = np.concatenate([np.linspace(0.0, 1.0, n - k), np.full(k, 2.0)])  # k values above the limit 1.5
            df = pd.DataFrame({"status": ["ok"] * n, "mach_deploy": x})
            df.attrs["design"] = "random"
            row = V.verify(df, {"requirement": REQ, "limits": {"mach_deploy": {"max": 1.5}}}).iloc[0]
            by_bound = bool(np.sort(x)[r - 1] <= 1.5)
            by_cp = cp_upper_bisect(k, n, 0.90) <= 0.01
            assert by_bound == by_cp == (row.verdict == "PASS") == (k <= n - r), (n, k)
            assert row.n_outside == k and row.fraction_outside == k / n and row["rank"] == r


def frame(values, statuses=None, column="r_deploy_dps"):
    """A frame of one's own samples, declared independent draws of a fixed n (a frame needs the run's metadata)."""
    n = len(values)
    df = pd.DataFrame(
        {"status": statuses if statuses is not None else ["ok"] * n, column: np.asarray(values, dtype=float)}
    )
    df.attrs["design"] = "random"
    return df


def test_rates_are_bounded_in_magnitude():
    x = np.r_[np.full(300, 10.0), [-95.0, -120.0, 100.0]]
    t = V.verify(frame(x), {"requirement": REQ, "limits": {"r_deploy_dps": {"max": 90}}})
    assert t.iloc[0].statistic == "|r_deploy_dps|" and t.iloc[0].n_outside == 3
    # a non-rate is signed: -95 Pa is below a 90 Pa maximum
    t = V.verify(frame(x, column="qbar_deploy_pa"), {"requirement": REQ, "limits": {"qbar_deploy_pa": {"max": 90}}})
    assert t.iloc[0].statistic == "qbar_deploy_pa" and t.iloc[0].n_outside == 1


def test_failed_samples_count_outside_every_limit_and_in_the_tolerance_bound():
    n = 1000
    r = rank_brute(n, Fraction(99, 100), Fraction(9, 10))  # 995: n - r = 5 samples may lie outside
    x = np.linspace(70.0, 80.0, n)
    for failed in (n - r, n - r + 1):
        st = ["ok"] * (n - failed) + ["euler_singularity"] * failed
        lim = {"requirement": REQ, "limits": {"alpha_deploy_deg": {"min": 60.0, "max": 120.0}}}
        t = V.verify(frame(x, st, "alpha_deploy_deg"), lim).set_index("side")
        assert t.attrs["n"] == n and t.attrs["n_failed"] == failed
        for side in ("min", "max", "either"):
            assert t.loc[side, "n_outside"] == failed  # a failed sample is outside once, on either side
        ok_sorted = np.sort(x[: n - failed])
        if failed == n - r:  # the bounds are still ok samples: x_(r) of [ok..., +inf...], x_(n+1-r) of [-inf..., ok...]
            assert (
                t.loc["max", "tolerance_bound"] == ok_sorted[r - 1]
                and t.loc["min", "tolerance_bound"] == ok_sorted[n - r - failed]
            )
            assert set(t.verdict) == {"PASS"} and t.attrs["verdict"] == "PASS"
        else:  # one failure too many: the bounds reach the failed samples
            assert t.loc["max", "tolerance_bound"] == math.inf and t.loc["min", "tolerance_bound"] == -math.inf
            assert set(t.verdict) == {"FAIL"} and t.attrs["verdict"] == "FAIL"
    # a NaN value of an ok sample counts outside too
    t = V.verify(frame(np.r_[np.full(299, 1.0), np.nan]), {"requirement": REQ, "limits": {"r_deploy_dps": {"max": 5}}})
    assert t.iloc[0].n_outside == 1


def test_a_two_sided_limit_is_judged_on_the_fraction_outside_either_side():
    n = 2000
    r = rank_brute(n, Fraction(99, 100), Fraction(9, 10))
    m = n - r  # each side alone passes with m samples outside it ...
    x = np.r_[np.full(m, 10.0), np.full(n - 2 * m, 90.0), np.full(m, 170.0)]
    t = V.verify(
        frame(x, column="alpha_deploy_deg"),
        {"requirement": REQ, "limits": {"alpha_deploy_deg": {"min": 60, "max": 120}}},
    )
    t = t.set_index("side")
    assert t.loc["min", "verdict"] == t.loc["max", "verdict"] == "PASS"
    assert t.loc["either", "n_outside"] == 2 * m and t.loc["either", "verdict"] == "FAIL"  # ... but not both together
    assert cp_upper_bisect(2 * m, n, 0.9) > 0.01 >= cp_upper_bisect(m, n, 0.9)
    assert t.attrs["verdict"] == "FAIL"
    assert (
        math.isnan(t.loc["either", "tolerance_bound"])
        and t.loc["either", "min"] == 60
        and t.loc["either", "max"] == 120
    )


def test_too_few_samples_is_not_enough_whatever_the_data():
    lim = {"requirement": REQ, "limits": {"r_deploy_dps": {"max": 90}}}
    t = V.verify(frame(np.zeros(229)), lim)
    assert (
        t.iloc[0].verdict == "NOT ENOUGH SAMPLES"
        and t.attrs["verdict"] == "NOT ENOUGH SAMPLES"
        and t.attrs["required_n"] == 230
    )
    assert pd.isna(t.iloc[0]["rank"]) and math.isnan(t.iloc[0].tolerance_bound)
    assert t.iloc[-1].side == "joint" and t.iloc[-1].verdict == "NOT ENOUGH SAMPLES"  # the joint row as any row
    assert V.verify(frame(np.zeros(230)), lim).attrs["verdict"] == "PASS"


def test_limits_file_errors_name_the_file_key_and_line(tmp_path):
    f = tmp_path / "limits.toml"
    f.write_text(
        "[requirement]\ncoverage = 0.99\nconfidence = 0.9\n\n[limits]\nr_deploy_dps = { max = 90 }\nr_deploy = { max = 3 }\n"
    )
    with pytest.raises(ConfigError) as e:
        rm.read_limits(f)
    assert (
        e.value.key == "limits.r_deploy"
        and e.value.line == 7
        and str(e.value).startswith(f"{f}: limits.r_deploy (line 7): unknown")
    )
    f.write_text("[requirement]\ncoverage = 1.5\nconfidence = 0.9\n[limits]\nr_deploy_dps = { max = 90 }\n")
    with pytest.raises(ConfigError) as e:
        rm.read_limits(f)
    assert e.value.key == "requirement.coverage" and e.value.line == 2 and "(0, 1)" in str(e.value)
    f.write_text("[requirement]\ncoverage = 0.99\nconfidence = 0.9\n[limits.alpha_deploy_deg]\nmin = 120\nmax = 60\n")
    with pytest.raises(ConfigError) as e:
        rm.read_limits(f)
    assert e.value.key == "limits.alpha_deploy_deg" and e.value.line == 4 and "not below max" in str(e.value)
    f.write_text("[requirement]\ncoverage = 0.99\nconfidence = 0.9\n[limits]\nmach_deploy = { below = 1 }\n")
    with pytest.raises(ConfigError, match="unknown key 'below'"):
        rm.read_limits(f)
    f.write_text("[requirement\n")
    with pytest.raises(ConfigError, match="not a valid TOML file"):
        rm.read_limits(f)
    with pytest.raises(ConfigError, match="no such file"):
        rm.read_limits(tmp_path / "nope.toml")
    with pytest.raises(ConfigError, match="missing \\[requirement\\]"):
        rm.verify(frame(np.zeros(300)), {"limits": {"r_deploy_dps": {"max": 1}}})


def test_a_parachute_limit_on_a_run_without_parachute_says_so():
    with pytest.raises(ConfigError, match="no column 'opening_force_n' \\(the run's vehicle has no \\[parachute\\]\\)"):
        rm.verify(frame(np.zeros(300)), {"requirement": REQ, "limits": {"opening_force_n": {"max": 1e5}}})


def test_a_sobol_design_is_refused():
    df = frame(np.zeros(300))
    df.attrs["design"] = "sobol"
    with pytest.raises(InvalidParameterError, match="independent"):
        rm.verify(df, {"requirement": REQ, "limits": {"r_deploy_dps": {"max": 1}}})


def test_the_module_examples_hold():
    assert doctest.testmod(V).failed == 0


# --------------------------------------------------------------------------- the command line
@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("verify")
    out = d / "runs.parquet"
    rm.run_dispersions(n=300, seed=4, out=out, progress=False, return_frame=False, dt_s=0.2, trajectory_dt_s=1.0)
    return out


def limits_file(path, body, coverage=0.99, confidence=0.90):
    path.write_text(f"[requirement]\ncoverage = {coverage}\nconfidence = {confidence}\n[limits]\n{body}")
    return path


def cli(*args, capsys=None):
    """The command line: in this process when ``capsys`` is given (fast; the same ``main``), else as a subprocess."""
    if capsys is None:
        return subprocess.run(MODULE + [str(a) for a in args], capture_output=True, text=True, timeout=120)
    from reentry_mc.cli import main

    capsys.readouterr()
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return subprocess.CompletedProcess(args, rc, out, err)


def test_cli_verify_prints_each_limit_and_exits_by_the_verdict(small_run, tmp_path, capsys):
    df = rm.read_results(small_run)
    r_max = float(np.abs(df.r_deploy_dps).max())
    ok = limits_file(
        tmp_path / "ok.toml",
        f"r_deploy_dps = {{ max = {r_max + 1:.1f} }}\nalpha_deploy_deg = {{ min = 60, max = 120 }}\n",
    )
    p = cli("verify", small_run, "--limits", ok)  # through the entry point, in a subprocess
    assert p.returncode == 0, p.stderr
    assert "|r_deploy_dps|" in p.stdout and "verdict: PASS" in p.stdout and "0 failed" in p.stdout
    want = rm.verify(df, ok)
    line = next(x for x in p.stdout.splitlines() if x.strip().startswith("|r_deploy_dps|"))
    row = want.iloc[0]
    assert (
        f"{row.tolerance_bound:.4g} deg/s" in line
        and f"x({int(row['rank'])})" in line
        and f"{row.cp_upper:.4g}" in line
    )
    assert (
        row.tolerance_bound == np.sort(np.abs(df.r_deploy_dps))[rank_brute(300, Fraction(99, 100), Fraction(9, 10)) - 1]
    )
    # a limit below the largest |r|: three samples outside is more than 300 samples allow
    k = 3
    lim = float(np.sort(np.abs(df.r_deploy_dps))[-k]) - 1e-9
    bad = limits_file(tmp_path / "bad.toml", f"r_deploy_dps = {{ max = {lim!r} }}\n")
    p = cli("verify", small_run, "--limits", bad, capsys=capsys)
    assert p.returncode == 3 and "verdict: FAIL" in p.stdout, p.stdout + p.stderr
    # the same file at a coverage that 300 samples cannot demonstrate
    p = cli("verify", small_run, "--limits", ok, "--coverage", "0.999", capsys=capsys)
    assert p.returncode == 4 and "NOT ENOUGH SAMPLES" in p.stdout and "2302" in p.stdout, p.stdout + p.stderr
    assert V.required_n(0.999, 0.90) == 2302


def test_cli_required_n(tmp_path, capsys):
    p = cli("verify", "--required-n", "--coverage", "0.99", "--confidence", "0.90", capsys=capsys)
    assert p.returncode == 0 and p.stdout.splitlines()[0] == "required n: 230", p.stdout + p.stderr
    p = cli("verify", "--required-n", "--coverage", "0.99", "--confidence", "0.90", "--failures", "2", capsys=capsys)
    assert p.stdout.splitlines()[0] == f"required n: {required_n_brute(Fraction(99, 100), Fraction(9, 10), 2)}"
    f = limits_file(tmp_path / "l.toml", "r_deploy_dps = { max = 90 }\n", coverage=0.95, confidence=0.95)
    p = cli("verify", "--required-n", "--limits", f, capsys=capsys)
    assert p.stdout.splitlines()[0] == "required n: 59"


def test_cli_verify_errors_are_one_line_in_cli_terms(small_run, tmp_path, capsys):
    f = limits_file(tmp_path / "l.toml", "r_deploy_dps = { max = 90 }\nspeed = { max = 3 }\n")
    for args, needle in [
        (("verify", small_run, "--limits", f), f"{f}: limits.speed \\(line 6\\): unknown quantity"),
        (("verify", small_run), "give RESULTS --limits LIMITS"),
        (("verify", "--required-n", "--coverage", "1.2", "--confidence", "0.9"), "invalid --coverage: 1.2"),
        (("verify", "--required-n", "--coverage", "0.99"), "give --coverage and --confidence"),
        (
            (
                "verify",
                tmp_path / "none.parquet",
                "--limits",
                limits_file(tmp_path / "g.toml", "r_deploy_dps = { max = 90 }\n"),
            ),
            "none.parquet': no such file",
        ),
    ]:
        p = cli(*args, capsys=capsys)
        assert p.returncode == 2, (args, p.stdout)
        lines = p.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("reentry-mc: error:") and "Traceback" not in p.stderr, p.stderr
        import re

        assert re.search(needle, lines[0]), (needle, lines[0])


# --------------------------------------------------------------------------- all limits jointly
FOUR = {
    "r_deploy_dps": {"max": 90.0},
    "qbar_deploy_pa": {"max": 5000.0},
    "mach_deploy": {"max": 0.6},
    "alpha_deploy_deg": {"min": 60.0, "max": 120.0},
}


def four_limit_frame(n=5000, per_limit=30, seed=1):
    """n samples well inside four limits, then ``per_limit`` samples outside each, different samples
    (on alpha 15 below and 15 above)."""
    rng = np.random.default_rng(seed)
    df = pd.DataFrame(
        {
            "status": ["ok"] * n,
            "r_deploy_dps": rng.uniform(-60.0, 60.0, n),
            "qbar_deploy_pa": rng.uniform(2000.0, 4000.0, n),
            "mach_deploy": rng.uniform(0.3, 0.5, n),
            "alpha_deploy_deg": rng.uniform(70.0, 110.0, n),
        }
    )
    k = per_limit
    df.loc[0 : k - 1, "r_deploy_dps"] = -150.0
    df.loc[k : 2 * k - 1, "qbar_deploy_pa"] = 9000.0
    df.loc[2 * k : 3 * k - 1, "mach_deploy"] = 0.9
    df.loc[3 * k : 3 * k + k // 2 - 1, "alpha_deploy_deg"] = 20.0
    df.loc[3 * k + k // 2 : 4 * k - 1, "alpha_deploy_deg"] = 170.0
    df.attrs["design"] = "random"
    return df


def test_every_limit_passes_alone_but_not_all_at_once():
    """5000 samples, 30 outside each of four limits (different samples): each row passes, while
    120 samples (2.4 %) lie outside the envelope, more than 99/90 allows."""
    df = four_limit_frame()
    t = V.verify(df, {"requirement": REQ, "limits": FOUR})
    joint = t.iloc[-1]
    assert joint.side == "joint" and joint.statistic == "all limits jointly"
    assert (t.iloc[:-1].verdict == "PASS").all()
    assert joint.n_outside == 120 and joint.fraction_outside == 120 / 5000
    assert joint.cp_upper == pytest.approx(cp_upper_bisect(120, 5000, 0.90), abs=1e-9) and joint.cp_upper > 0.01
    assert joint.verdict == "FAIL" and t.attrs["verdict"] == "FAIL"
    # the joint count: a sample outside several limits counts once, and so does a failed sample
    df.loc[0:9, "qbar_deploy_pa"] = 9000.0  # 10 samples outside |r| and qbar
    df.loc[4000:4004, "status"] = "euler_singularity"
    t = V.verify(df, {"requirement": REQ, "limits": FOUR}).set_index("side", append=True)
    assert t.iloc[-1].n_outside == 125
    # at most n - r outside at once passes, one more fails
    n = 5000
    r = rank_brute(n, Fraction(99, 100), Fraction(9, 10))
    for k, want in ((n - r, "PASS"), (n - r + 1, "FAIL")):
        df = four_limit_frame(per_limit=0)
        df.loc[0 : k - 1, "mach_deploy"] = np.where(np.arange(k) % 2, 0.9, 0.3)  # half outside mach ...
        df.loc[0 : k - 1, "alpha_deploy_deg"] = np.where(np.arange(k) % 2, 90.0, 170.0)  # ... the others alpha
        assert V.verify(df, {"requirement": REQ, "limits": FOUR}).attrs["verdict"] == want, k


def test_the_joint_row_of_a_single_limit_is_its_row():
    x = np.r_[np.full(995, 10.0), np.full(5, 100.0)]
    for limits in ({"r_deploy_dps": {"max": 90}}, {"alpha_deploy_deg": {"min": 0, "max": 90}}):
        q = next(iter(limits))
        t = V.verify(frame(x, column=q), {"requirement": REQ, "limits": limits})
        row = t.iloc[-2]  # the max row, or the either row of a two-sided limit
        joint = t.iloc[-1]
        for c in ("n_outside", "fraction_outside", "cp_upper", "verdict", "min", "max"):
            assert joint[c] == row[c] or (pd.isna(joint[c]) and pd.isna(row[c])), (q, c)
        assert t.attrs["verdict"] == joint.verdict


def test_a_frame_without_the_runs_metadata_is_refused(small_run, tmp_path):
    lim = {"requirement": REQ, "limits": {"r_deploy_dps": {"max": 1e6}}}
    bare = pd.read_parquet(small_run)  # drops the metadata
    with pytest.raises(InvalidParameterError, match=r"without the run's metadata.*rm\.read_results\(path\)"):
        rm.verify(bare, lim)
    assert rm.verify(rm.read_results(small_run), lim).attrs["verdict"] == "PASS"
    bare.attrs["design"] = "random"  # samples of one's own, declared independent of a fixed n
    assert rm.verify(bare, lim).attrs["verdict"] == "PASS"
    # a Sobol design read with pd.read_parquet was judged PASS; it is refused whichever way it is read
    sob = tmp_path / "sobol.parquet"
    rm.run_dispersions(design="sobol", sobol_base=2, seed=1, out=sob, progress=False, dt_s=0.2, trajectory_dt_s=1.0)
    for df in (pd.read_parquet(sob), rm.read_results(sob), sob):
        with pytest.raises(InvalidParameterError):
            rm.verify(df, lim)


def test_cli_prints_the_joint_row_first_and_enough_digits_to_compare(small_run, tmp_path, capsys):
    r = np.sort(np.abs(rm.read_results(small_run).r_deploy_dps.to_numpy()))
    f = limits_file(
        tmp_path / "l.toml",
        f"r_deploy_dps = {{ max = {float((r[-1] + r[-2]) / 2)!r} }}\nmach_deploy = {{ max = 10 }}\n",
    )
    # one sample outside of 300; an allowed fraction a hair below its Clopper-Pearson bound
    cp = cp_upper_bisect(1, 300, 0.90)
    allowed = cp - 2e-9
    p = cli("verify", small_run, "--limits", f, "--coverage", repr(1.0 - allowed), capsys=capsys)
    assert p.returncode == 3, p.stdout + p.stderr
    lines = p.stdout.splitlines()
    head = next(i for i, x in enumerate(lines) if x.lstrip().startswith("quantity"))
    assert lines[head + 1].lstrip().startswith("all limits jointly")  # the verdict's row first
    shown_cp = float(lines[head + 1].split()[9])  # all limits jointly, inside every limit, joint, 1, fraction, CP
    shown_allowed = float(next(x for x in lines if x.startswith("allowed fraction outside:")).split()[3])
    assert shown_cp > shown_allowed and shown_cp == pytest.approx(cp, rel=1e-6), (shown_cp, shown_allowed)
    assert "verdict: FAIL" in p.stdout
