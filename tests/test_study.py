"""Studies: design x epistemic points on common random numbers (docs/studies.md).

- every point's rows are bit for bit a plain run's on that point's vehicle and dispersions
  files (the same seed and n), and sample i draws the same uniforms at every point;
- the dataset reads as one table (pyarrow.dataset, pandas) and through rm.read_results;
- the p-box envelopes are the min and max of the per-point empirical CDFs (scipy.stats.ecdf);
- the paired bootstrap interval of a quantile difference covers a known difference at its
  level, and is narrower than the independent runs' one;
- the robust verdict: FAIL exactly at the epistemic point where the tolerance bound (computed
  here with scipy) exceeds the limit; ROBUST PASS; NOT ENOUGH SAMPLES; the CLI's exit codes;
- bad input: one line, exit 2, nothing written;
- replay of a study's point, stats on a study, the report.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pyarrow.dataset as pads
import pytest
from scipy import special, stats

import reentry_mc as rm
from reentry_mc.stats import study as ss
from study_texts import SIDE_FORCE

N = 48
SEED = 4

STUDY = f"""
[study]
name = "tiny"
n = {N}
seed = {SEED}

[design.roll_device]
key = "aero.roll_device"
values = [false, true]

{SIDE_FORCE}
[epistemic.cs_spread]
key = "dispersions.cs_scale.sigma"
min = 0.25
max = 0.6

[epistemic]
points = 2
"""


class Result:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


@pytest.fixture
def cli(capsys):
    """The command line in this process (``reentry_mc.cli.main``): exit code, stdout, stderr."""
    from reentry_mc.cli import main

    def run(*args):
        capsys.readouterr()
        rc = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return Result(rc, out, err)

    return run


def test_the_command_line_runs_as_a_program(tiny):
    d, _, _ = tiny
    r = subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", "stats", str(d / "study.ds")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0 and "a study" in r.stdout, r.stderr


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    d = tmp_path_factory.mktemp("study")
    (d / "study.toml").write_text(STUDY)
    study = rm.Study.from_toml(d / "study.toml")
    df = rm.run_study(study, out=d / "study.ds", progress=False, chunk_size=16)
    return d, study, df


def limits_file(path, coverage, confidence, r_max):
    path.write_text(
        f"[requirement]\ncoverage = {coverage}\nconfidence = {confidence}\n[limits]\nr_deploy_dps = {{ max = {r_max} }}\n"
    )
    return path


# ====================================================================== common random numbers
def test_every_point_is_bit_for_bit_a_plain_run_of_its_vehicle_and_dispersions(tiny):
    d, study, df = tiny
    assert study.shape == (2, 4) and len(df) == 8 * N
    for p in study.points:
        vfile, dfile = d / f"v{p.index}.toml", d / f"disp{p.index}.toml"
        p.vehicle.to_toml(vfile)
        p.spec.to_toml(dfile)
        want = rm.run_dispersions(
            n=N, seed=SEED, vehicle=rm.Vehicle.from_toml(vfile), dispersions=str(dfile), progress=False
        )
        got = df[(df.design_point == p.design_point) & (df.epistemic_point == p.epistemic_point)]
        got = got.drop(columns=["design_point", "epistemic_point"]).reset_index(drop=True)
        pd.testing.assert_frame_equal(got, want, check_exact=True)


def test_points_that_differ_in_attitude_only_keys_integrate_each_samples_trajectory_once(tmp_path, monkeypatch):
    from reentry_mc import study_run
    from reentry_mc.executors import LocalExecutor, sharing_key

    n = 30
    study = rm.Study.from_dict(
        {
            "study": {"n": n, "seed": 3},
            "design": {
                "roll": {"key": "aero.roll_device", "values": [False, True]},
                "mass": {"key": "mass.mass_kg", "values": [915.0, 960.0]},
            },
            "epistemic": {"clp": {"key": "aero.clp", "min": -12.0, "max": -6.0}, "points": 2},
        }
    )
    # the mass changes the trajectory, the roll device and C_lp do not: two groups of four
    groups = study_run.sharing_groups(study.run_specs())
    mass = [p.vehicle.mass_kg for p in study.points]
    assert sorted(map(sorted, groups)) == sorted(
        [[i for i, m in enumerate(mass) if m == 915.0], [i for i, m in enumerate(mass) if m == 960.0]]
    )
    runs = study.run_specs()
    keys = [sharing_key(r) for r in runs]
    assert all((keys[i] == keys[j]) == (mass[i] == mass[j]) for i in range(8) for j in range(8))
    # partitions of 8 samples (the groups' partitions fill side by side), chunks of 12 samples per point
    monkeypatch.setattr(study_run, "PARTITION_ROWS", 8)
    ex = LocalExecutor()
    kw = {"threads": None, "progress": False, "chunk_size": 12, "return_frame": True}
    shared = study_run._run_local(study, str(tmp_path / "s.ds"), executor=ex, **kw)
    # every sample of the random design has its own trajectory inputs: n trajectories per group
    assert ex.group_samples == 8 * n
    assert ex.group_trajectories == 2 * n
    alone = study_run._run_local(study, None, group_size=1, **kw)
    pd.testing.assert_frame_equal(shared, alone, check_exact=True)
    parts = sorted(f for f in os.listdir(tmp_path / "s.ds") if f.endswith(".parquet"))
    assert len(parts) == 8 * 4  # 30 samples in partitions of 8, at each point
    pd.testing.assert_frame_equal(rm.read_results(tmp_path / "s.ds"), shared, check_exact=True)
    # the deployment trigger sets where the trajectory stops: its points do not group
    deploy = rm.Study.from_dict(
        {"study": {"n": 2}, "design": {"alt": {"key": "deployment.altitude_m", "values": [4572.0, 6000.0]}}}
    )
    assert study_run.sharing_groups(deploy.run_specs()) == [[0], [1]]
    # the 6-DOF model integrates its trajectory with the attitude: nothing to share
    six = rm.Study.from_dict(
        {"study": {"n": 2, "model": "6dof"}, "design": {"roll": {"key": "aero.roll_device", "values": [False, True]}}}
    )
    assert study_run.sharing_groups(six.run_specs()) == [[0], [1]]


def test_sample_i_draws_the_same_uniforms_at_every_point(tiny):
    _, study, df = tiny
    # cs_scale = exp(sigma * Phi^-1(u)): the same u at every point whatever its sigma
    u = {}
    for p in study.points:
        sigma = p.spec.to_dict()["cs_scale"]["sigma"]
        cs = df[(df.design_point == p.design_point) & (df.epistemic_point == p.epistemic_point)]["cs_scale"]
        u[p.index] = special.ndtr(np.log(cs.to_numpy()) / sigma)
    ref = u[0]
    for k, v in u.items():
        np.testing.assert_allclose(v, ref, rtol=0, atol=1e-12, err_msg=f"point {k}")
    # and every other dispersed input is the same sample at every point
    cols = ["p0_dps", "theta0_deg", "cg_offset_m", "phib0_deg", "separation_side"]
    first = df[(df.design_point == 0) & (df.epistemic_point == 0)][cols].reset_index(drop=True)
    for _key, g in df.groupby(["design_point", "epistemic_point"]):
        pd.testing.assert_frame_equal(g[cols].reset_index(drop=True), first, check_exact=True)


def test_dataset_is_one_table_for_pandas_and_pyarrow_and_holds_the_study(tiny):
    d, study, df = tiny
    out = d / "study.ds"
    parts = sorted(p for p in os.listdir(out) if p.endswith(".parquet"))
    assert len(parts) == 8 and os.path.exists(out / "_common_metadata")
    t = pads.dataset(out, format="parquet").to_table().to_pandas()
    t = t.sort_values(["design_point", "epistemic_point", "sample"]).reset_index(drop=True)
    back = rm.read_results(out)
    pd.testing.assert_frame_equal(t, back, check_exact=True)
    pd.testing.assert_frame_equal(pd.read_parquet(out).sort_values(list(t.columns[:3])).reset_index(drop=True), back)
    pd.testing.assert_frame_equal(back, df, check_exact=True)
    st = rm.read_metadata(out)["study"]
    assert [p["labels"]["side_force"] for p in st["epistemic_points"]] == ["paper-calibrated"] * 2 + [
        "smooth cylinder"
    ] * 2
    assert [p["labels"]["roll_device"] for p in st["design_points"]] == [False, True]
    # every point's own metadata (in its partition, and rebuilt from the common metadata) reruns it
    from reentry_mc.study_run import point_block, point_run_metadata

    meta = rm.read_metadata(out)
    for p in (study.points[0], study.points[-1]):
        run = point_run_metadata(meta, p.design_point, p.epistemic_point)
        assert run["vehicle"] == json.loads(p.vehicle.to_json()) and run["dispersions"] == p.spec.to_dict()
        rows = point_block(run, 10, 30).reset_index(drop=True)
        want = back[(back.design_point == p.design_point) & (back.epistemic_point == p.epistemic_point)]
        pd.testing.assert_frame_equal(rows, want.iloc[10:30].reset_index(drop=True), check_exact=True)
    # a Dask task of a sharing group: the same block of two points in one call, each point's partition
    from reentry_mc.results import metadata_json
    from reentry_mc.study_run import write_points_block

    pts = (study.points[0], study.points[-1])
    metas = [metadata_json(point_run_metadata(meta, p.design_point, p.epistemic_point)) for p in pts]
    os.makedirs(d / "task", exist_ok=True)
    r = write_points_block(metas, str(d / "task"), 10, 30)
    assert r["samples"] == 40 and len(r["paths"]) == 2
    for p, path in zip(pts, r["paths"], strict=True):
        want = back[(back.design_point == p.design_point) & (back.epistemic_point == p.epistemic_point)]
        got = pd.read_parquet(path).reset_index(drop=True)
        pd.testing.assert_frame_equal(got, want.iloc[10:30].reset_index(drop=True), check_exact=True)


# ====================================================================== p-box and quantiles
def test_pbox_envelopes_are_the_min_and_max_of_the_per_point_empirical_cdfs(tiny):
    _, _, df = tiny
    df = df.copy()
    # a failed sample: outside every limit, so the empirical CDF of its point stays below 1
    i = df.index[(df.design_point == 1) & (df.epistemic_point == 2)][5]
    df.loc[i, "status"] = "invalid_input"
    box = ss.pbox(df, "r_deploy_dps", design_point=1)
    grid = box["x"].to_numpy()
    cdfs = []
    for e in range(4):
        g = df[(df.design_point == 1) & (df.epistemic_point == e)]
        x = np.abs(g["r_deploy_dps"].to_numpy())
        ok = g["status"].eq("ok").to_numpy()
        F = stats.ecdf(np.where(ok, x, 1e300)).cdf.evaluate(grid)  # a failed sample beyond every value
        cdfs.append(F)
        np.testing.assert_allclose(box[f"F_{e}"], F, rtol=0, atol=1e-15)
    np.testing.assert_allclose(box["lower"], np.min(cdfs, axis=0), rtol=0, atol=1e-15)
    np.testing.assert_allclose(box["upper"], np.max(cdfs, axis=0), rtol=0, atol=1e-15)
    assert box["F_2"].iloc[-1] == pytest.approx(1 - 1 / N) and box["upper"].iloc[-1] == 1.0
    # the quantile of every point is where its empirical CDF reaches p, the tolerance bound scipy's rank
    q = ss.point_quantiles(df, p=0.9, coverage=0.9, confidence=0.9)
    r = int(stats.binom.ppf(0.9, N, 0.9)) + 1  # smallest r with P(B <= r - 1) >= 0.9
    assert stats.binom.cdf(r - 1, N, 0.9) >= 0.9 > stats.binom.cdf(r - 2, N, 0.9)
    for row in q.itertuples():
        g = df[(df.design_point == row.design_point) & (df.epistemic_point == row.epistemic_point)]
        x = np.sort(np.where(g["status"].eq("ok"), np.abs(g["r_deploy_dps"]), np.inf))
        assert row.estimate == np.quantile(x, 0.9, method="inverted_cdf")
        assert row.bound == x[r - 1] and row.rank == r


# ====================================================================== paired differences
def test_paired_interval_covers_a_known_difference_and_is_narrower_than_independent_runs():
    rng = np.random.default_rng(12345)
    n, delta, s = 1000, 0.5, 0.2
    z99 = stats.norm.ppf(0.99)
    true = delta + z99 * (math.sqrt(1 + s * s) - 1)  # P99 of N(delta, 1 + s^2) minus P99 of N(0, 1)
    hits = hits_ind = 0
    widths, widths_ind = [], []
    reps = 160
    for k in range(reps):
        z = rng.standard_normal(n)
        a, b = z, z + delta + s * rng.standard_normal(n)
        r = ss.paired_difference(a, b, p=0.99, n_boot=400, seed=k)
        hits += r["ci_low"] <= true <= r["ci_high"]
        widths.append(r["ci_high"] - r["ci_low"])
        b2 = rng.standard_normal(n) * math.sqrt(1 + s * s) + delta  # an independent run of design b
        ri = ss.independent_difference(a, b2, p=0.99, n_boot=400, seed=k)
        hits_ind += ri["ci_low"] <= true <= ri["ci_high"]
        widths_ind.append(ri["ci_high"] - ri["ci_low"])
    # 95 % intervals: 160 replications give a coverage within about +-0.035 (2 sigma) of the truth
    assert 0.9 <= hits / reps <= 0.99, hits / reps
    assert 0.9 <= hits_ind / reps <= 1.0, hits_ind / reps
    assert np.mean(widths) < 0.4 * np.mean(widths_ind), (np.mean(widths), np.mean(widths_ind))


def harrell_davis(x, p):
    """Harrell & Davis (1982) from its definition: sum of x_(i) times the Beta((n+1)p, (n+1)(1-p))
    probability of [(i-1)/n, i/n] (scipy's Beta distribution)."""
    x = np.sort(np.asarray(x, dtype=float))
    n = x.size
    edges = stats.beta.cdf(np.arange(n + 1) / n, (n + 1) * p, (n + 1) * (1 - p))
    return float(np.sum(np.diff(edges) * x))


def test_bootstrap_statistics_are_those_of_the_resamples_written_out():
    # the bootstrap works on counts per sample index and on the tail window only: against each
    # resample expanded (np.repeat) and its Harrell-Davis quantile and order statistic taken whole
    from reentry_mc.stats.study import _boot_stats, _counts

    rng = np.random.default_rng(0)
    for n, p in ((4096, 0.99), (1000, 0.99), (300, 0.9), (2000, 0.01), (50, 0.5)):
        x = rng.standard_normal(n)
        y = x + 0.3 * rng.standard_normal(n)
        counts = _counts(np.random.default_rng(1), n, 20)
        r = max(1, int(0.995 * n))
        got = _boot_stats([x, y], p, [r], counts)
        assert counts.sum(axis=1).tolist() == [n] * 20
        for b in range(20):
            for j, s in enumerate((x, y)):
                res = np.repeat(s, counts[b])
                assert got[b, j, 0] == pytest.approx(harrell_davis(res, p), rel=1e-12, abs=1e-12)
                assert got[b, j, 1] == np.sort(res)[r - 1]


def test_design_differences_are_the_harrell_davis_changes_with_their_bounds(tiny):
    _, _, df = tiny
    dd = ss.design_differences(df, p=0.9, coverage=0.9, confidence=0.9, n_boot=200)
    assert sorted(dd["design_point"].unique()) == [1] and len(dd) == 4
    r = int(stats.binom.ppf(0.9, N, 0.9)) + 1
    for row in dd.itertuples():
        a = np.abs(df[(df.design_point == 0) & (df.epistemic_point == row.epistemic_point)]["r_deploy_dps"])
        b = np.abs(df[(df.design_point == 1) & (df.epistemic_point == row.epistemic_point)]["r_deploy_dps"])
        assert row.delta == pytest.approx(harrell_davis(b, 0.9) - harrell_davis(a, 0.9), rel=1e-12, abs=1e-12)
        assert row.delta_bound == np.sort(b)[r - 1] - np.sort(a)[r - 1]
        assert row.ci_low <= row.delta <= row.ci_high


# ====================================================================== the robust verdict
def _tolerance_bounds(df, coverage, confidence):
    r = int(stats.binom.ppf(confidence, N, coverage)) + 1
    out = {}
    for (dp, ep), g in df.groupby(["design_point", "epistemic_point"]):
        out[(dp, ep)] = np.sort(np.abs(g["r_deploy_dps"].to_numpy()))[r - 1]
    return out


def test_a_difference_whose_bounds_both_fall_on_failed_samples_is_unknown_without_a_warning():
    import warnings

    # 300 samples: enough for a 99/90 tolerance bound (the 300th of 300 order statistics is its rank)
    study = rm.Study.from_dict(
        {
            "study": {"n": 300, "seed": 4},
            "design": {"roll": {"key": "aero.roll_device", "values": [False, True]}},
            "epistemic": {"clp": {"key": "aero.clp", "min": -12.0, "max": -6.0}, "points": 2},
        }
    )
    df = rm.run_study(study, progress=False)
    bad = df.copy()
    bad.attrs = df.attrs
    # at epistemic point 0 a third of the samples fail at both design points: the bounds are +inf on both sides
    bad.loc[(bad.epistemic_point == 0) & (bad["sample"] % 3 == 0), "status"] = "not_deployed"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = ss.design_differences(bad, n_boot=200)
    e0, e1 = d[d.epistemic_point == 0].iloc[0], d[d.epistemic_point == 1].iloc[0]
    assert all(math.isnan(e0[c]) for c in ("delta_bound", "bound_ci_low", "bound_ci_high"))
    assert np.isfinite(
        e1[["delta", "ci_low", "ci_high", "delta_bound", "bound_ci_low", "bound_ci_high"]].astype(float)
    ).all()


def test_robust_verdict_fails_at_exactly_the_epistemic_point_that_fails(cli, tiny):
    d, study, df = tiny
    tb = _tolerance_bounds(df, 0.9, 0.9)
    # the paper-calibrated model at the larger cs spread is the worst case; put the limit below its bound only
    sig = {e: study.epistemic_points[e].labels["cs_spread"] for e in (0, 1)}
    worst = max((0, 1), key=lambda e: sig[e])
    other = [v for (dp, ep), v in tb.items() if ep != worst]
    assert max(other) < min(tb[(dp, worst)] for dp in (0, 1))
    limit = 0.5 * (max(other) + min(tb[(dp, worst)] for dp in (0, 1)))
    lim = limits_file(d / "lim.toml", 0.9, 0.9, limit)
    v = rm.verify(df, lim)
    assert isinstance(v, ss.StudyVerdict) and v.verdict == "FAIL"
    assert v.designs["verdict"].tolist() == ["FAIL", "FAIL"]
    assert all(f == [worst] for f in v.designs["failing_points"])
    assert all("paper-calibrated: 1 of 2 points" in w and f"{sig[worst]:.4g}" in w for w in v.designs["where"])
    assert set(v.points.loc[v.points.verdict == "FAIL", "epistemic_point"]) == {worst}
    # the same from the dataset path, and on the command line (exit 3)
    assert rm.verify(d / "study.ds", lim).designs.equals(v.designs)
    r = cli("verify", d / "study.ds", "--limits", lim)
    assert r.returncode == 3, r.stderr
    assert "design point 0 (roll_device = false): FAIL at 1 of 4 epistemic points" in r.stdout
    assert "verdict: FAIL" in r.stdout
    # a limit above every bound: ROBUST PASS, exit 0; coverage 0.99 on 48 samples: NOT ENOUGH SAMPLES, exit 4
    ok = limits_file(d / "ok.toml", 0.9, 0.9, 2 * max(tb.values()))
    assert rm.verify(df, ok).verdict == "ROBUST PASS"
    r = cli("verify", d / "study.ds", "--limits", ok)
    assert r.returncode == 0 and "ROBUST PASS" in r.stdout, r.stdout + r.stderr
    few = limits_file(d / "few.toml", 0.99, 0.9, 1000)
    assert rm.verify(df, few).verdict == "NOT ENOUGH SAMPLES"
    assert cli("verify", d / "study.ds", "--limits", few).returncode == 4


# ====================================================================== bad input
BAD = {
    "unknown key": (
        '[study]\nn = 8\n[design.roll]\nkey = "aero.roll_devise"\nvalues = [false, true]\n',
        ["aero.roll_devise", "aero.roll_device", "design.roll (line 3)"],
    ),
    "value out of range": (
        '[study]\nn = 8\n[design.alt]\nkey = "deployment.altitude_m"\nvalues = [4000.0, 200000.0]\n',
        ["design.alt", "200000", "deployment.altitude_m", "150000"],
    ),
    "empty axis": (
        '[study]\nn = 8\n[design.alt]\nkey = "deployment.altitude_m"\nvalues = []\n',
        ["design.alt", "empty axis"],
    ),
    "key in two axes": (
        '[study]\nn = 8\n[design.a]\nkey = "aero.clp"\nvalues = [-10.0]\n[epistemic.b]\nkey = "aero.clp"\nmin = -12.0\nmax = -8.0\n'
        "[epistemic]\npoints = 2\n",
        ["aero.clp", "design.a", "epistemic.b"],
    ),
    "alternative without a name": (
        '[study]\nn = 8\n[epistemic.sf]\nalternatives = [ { "aero.side_force_table" = "cylinder_cs_vs_re_smooth" } ]\n',
        ["epistemic.sf", "without a name"],
    ),
    "too many points": (
        '[study]\nn = 8\n[design.alt]\nkey = "deployment.altitude_m"\nvalues = ['
        + ", ".join(str(3000.0 + i) for i in range(101))
        + ']\n[epistemic.s]\nkey = "dispersions.cs_scale.sigma"\nmin = 0.2\nmax = 0.4\n[epistemic]\npoints = 128\n',
        ["101 design points x 128 epistemic points", "10000"],
    ),
    "dispersion field out of range": (
        '[study]\nn = 8\n[epistemic.s]\nkey = "dispersions.cs_scale.sigma"\nmin = -0.5\nmax = 0.4\n[epistemic]\npoints = 2\n',
        ["epistemic.s", "-0.5", "sigma"],
    ),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_study_input_is_one_line_exit_2_and_nothing_written(cli, tmp_path, case):
    text, words = BAD[case]
    f = tmp_path / "bad.toml"
    f.write_text(text)
    out = tmp_path / "out.ds"
    r = cli("study", f, "-o", out, "-q")
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert r.stderr.startswith("reentry-mc: error: ") and r.stderr.count("\n") == 1, r.stderr
    for w in words:
        assert w in r.stderr, (w, r.stderr)
    assert not out.exists() and sorted(os.listdir(tmp_path)) == ["bad.toml"]
    with pytest.raises(rm.ReentryError):
        rm.Study.from_toml(f)


def test_the_study_file_and_its_tables_are_never_written_over(cli, tmp_path):
    table = tmp_path / "cs.csv"
    table.write_text("re,cs\n1e4,0\n3e5,0.5\n4e5,0.5\n1e8,0\n")
    f = tmp_path / "s.toml"
    f.write_text(
        '[study]\nn = 4\n[epistemic.sf]\nalternatives = [ { name = "mine", "aero.side_force_table" = '
        '{ file = "cs.csv", x = "re", y = "cs" } } ]\n'
    )
    study = rm.Study.from_toml(f)
    assert str(table) in study.inputs and str(f) in study.inputs
    before = {p: p.read_bytes() for p in (f, table)}
    for target in (f, table):
        r = cli("study", f, "-o", target, "-q", "--force")
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    with pytest.raises(rm.OutputError):
        rm.run_study(study, out=table, force=True, progress=False)
    assert {p: p.read_bytes() for p in (f, table)} == before


# ====================================================================== the command line around a study
def test_cli_study_stats_replay_and_report(cli, tiny, tmp_path):
    d, study, df = tiny
    (tmp_path / "s.toml").write_text(STUDY.replace(f"n = {N}", "n = 6"))
    r = cli("study", tmp_path / "s.toml", "-o", tmp_path / "s.ds", "-q")
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout and "8 points x 6 samples" in r.stdout
    got = rm.read_results(tmp_path / "s.ds")
    pd.testing.assert_frame_equal(got.drop(columns=[]), df[df["sample"] < 6].reset_index(drop=True), check_exact=True)
    r = cli("stats", d / "study.ds")
    assert r.returncode == 0 and "a study" in r.stdout and "2 design point(s) x 4 epistemic point(s)" in r.stdout
    p99 = rm.yaw_rate_statistics(df[(df.design_point == 1) & (df.epistemic_point == 3)]).set_index("statistic")
    assert f"{p99.loc['P99', 'value']:.4g}" in r.stdout
    # replay of one point's worst sample: rerun bit for bit from the study's metadata
    r = cli("replay", d / "study.ds", "--point", "1,2", "--worst", "1")
    assert r.returncode == 0, r.stderr
    assert "rerun identical" in r.stdout
    assert os.path.isdir(str(d / "study.ds") + ".point-d00001-e00002.replays")
    r = cli("replay", d / "study.ds", "--sample", "3")
    assert r.returncode == 2 and "--point" in r.stderr
    # the report: the verdict table holds every point's verdict
    lim = limits_file(tmp_path / "lim.toml", 0.9, 0.9, 60)
    v = rm.verify(df, lim)
    html = tmp_path / "study.html"
    r = cli("report", d / "study.ds", "-o", html, "--limits", lim)
    assert r.returncode == 0, r.stderr
    text = html.read_text()
    for row in v.points.itertuples():
        assert (
            f'data-design-point="{row.design_point}" data-epistemic-point="{row.epistemic_point}" '
            f'data-verdict="{row.verdict}"' in text
        )
    for row in v.designs.itertuples():
        assert f'data-robust="{row.verdict}"' in text
    assert text.index('id="verdict"') < text.index('id="trade"') < text.index('id="pbox"')


def test_dask_rows_equal_the_local_ones_bit_for_bit(tiny, tmp_path):
    distributed = pytest.importorskip("distributed")
    d, study, df = tiny
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = distributed.Client(cluster)
    try:
        got = rm.run_study(study, out=tmp_path / "dask.ds", client=client, block_size=20, progress=False)
    finally:
        client.close()
        cluster.close()
    parts = [p for p in os.listdir(tmp_path / "dask.ds") if p.endswith(".parquet")]
    assert len(parts) == 8 * 3  # 48 samples in blocks of 20, at each point
    pd.testing.assert_frame_equal(got, df, check_exact=True)


def test_docstring_examples_run():
    import doctest

    import reentry_mc.study as S
    import reentry_mc.study_run as R

    for m in (S, R):
        assert doctest.testmod(m).failed == 0, m.__name__


def test_the_example_study_and_the_docs_study_file_resolve(tmp_path):
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    ex = rm.Study.from_toml(root / "examples" / "study_deployment.toml")
    assert ex.shape == (6, 16) and ex.n == 4096
    # the docs' study file (less its vehicle and dispersions files), and its trigger alternative
    text = (root / "docs" / "studies.md").read_text()
    block = re.search(r"```toml\n(\[study\].*?)```", text, re.S).group(1)
    block = "\n".join(x for x in block.splitlines() if not x.startswith(("vehicle =", "dispersions =")))
    (tmp_path / "doc.toml").write_text(block)
    doc = rm.Study.from_toml(tmp_path / "doc.toml")
    assert doc.shape == (12, 32) and doc.points[-1].vehicle.parachute["cds_m2"] == 5.3
    mach = rm.Study.from_dict(
        {
            "study": {"n": 4},
            "design": {
                "trigger": {
                    "alternatives": [{"name": "mach 0.8", "deployment.trigger": "mach", "deployment.mach": 0.8}]
                }
            },
        }
    )
    assert mach.points[0].vehicle.deployment == {"trigger": "mach", "mach": 0.8, "delay_s": 0.0}
