"""Accuracy of the default numerical scheme: speed is not bought with accuracy.

Over 500 dispersed samples, the default run (scheme "scheduled" on the paper vehicle's own
steps, 0.08 s and 0.4 s: its ``[integration]`` section) is compared with a reference run of the
same samples with both steps divided by 4 or more (attitude 0.0125 s, trajectory 0.05 s) on
the legacy scheme: uniform attitude steps (no entry-phase
step), the per-station sums, the closed-form atmosphere, the platform's sin/cos and the
flight condition interpolated linearly between nodes 8 times closer than the default's. So
the reference shares none of the scheduled scheme's shortcuts (the longer entry step,
the tabulated station sums and atmosphere, the sin/cos kernel, the cubic interpolation
between trajectory nodes), and the comparison
bounds all of them together with the step error. Bound (docs/convergence.md's): every deployment
rate p, q, r within 0.01 deg/s, the deployment time within 0.01 s.

Cost: the reference is about 9x the default run per sample; both together take about
4 s per seed on two idle cores (docs/convergence.md).
"""

from __future__ import annotations

import numpy as np
import pytest

import reentry_mc as rm
from reentry_mc import engine

N = 500
SEED = 12
RATE_TOL_DPS = 0.01
TIME_TOL_S = 0.01
RATES = ("p_deploy_dps", "q_deploy_dps", "r_deploy_dps")


# seed 12, and seed 2, whose sample 436 (a 179 deg/s flat spin at deployment, the fastest of
# the 2000 samples of seeds 1, 2, 3, 12) missed the bound (q 0.011 deg/s) on the paper vehicle's former 0.1 s step
@pytest.fixture(scope="module", params=[SEED, 2], ids=["seed12", "seed2"])
def runs(request):
    default = rm.run_dispersions(n=N, seed=request.param, progress=False)
    reference = rm.run_dispersions(
        n=N,
        seed=request.param,
        progress=False,
        scheme="legacy",
        dt_s=engine.DEFAULT_DT_S / 4,
        trajectory_dt_s=engine.DEFAULT_TRAJECTORY_DT_S / 4,
    )
    return default, reference


def test_the_default_is_the_scheduled_scheme_on_its_default_steps(runs):
    default, _ = runs
    assert engine.DEFAULT_SCHEME == "scheduled"
    assert rm.Vehicle.paper().core.default_steps() == (0.08, 0.4)
    assert rm.Vehicle.paper().config["integration"]["descent_long_step_below_r_dps"] == 100.0
    assert (default.status == "ok").all()


def test_the_descent_rate_limit_is_what_holds_the_bound(runs, request):
    # the paper vehicle's descent takes 0.16 s steps only while |r| < 100 deg/s; with every
    # descent step long (a limit above any rate) seed 2's fastest flat spins miss the bound,
    # and without long steps the run is another one within it
    if request.node.callspec.id != "seed2":
        pytest.skip("seed 2 holds the fast flat spins")
    default, reference = runs
    cfg = rm.Vehicle.paper().config
    all_long = rm.Vehicle.paper().replace(integration={"descent_long_step_below_r_dps": 10_000.0})
    del cfg["integration"]["descent_long_step_below_r_dps"]
    without = rm.Vehicle(cfg)
    runs_of = {
        name: rm.run_dispersions(n=N, seed=2, progress=False, vehicle=v)
        for name, v in (("all long", all_long), ("without", without))
    }
    worst = {name: max(float((run[c] - reference[c]).abs().max()) for c in RATES) for name, run in runs_of.items()}
    ours = max(float((default[c] - reference[c]).abs().max()) for c in RATES)
    assert worst["all long"] > RATE_TOL_DPS, worst
    assert worst["without"] < RATE_TOL_DPS and ours < RATE_TOL_DPS, (worst, ours)
    # the long steps are taken: the default's rows are not those of the run without them
    assert (default.q_deploy_dps != runs_of["without"].q_deploy_dps).mean() > 0.9


def test_deployment_rates_within_0_01_dps_of_the_quarter_step_reference(runs):
    default, reference = runs
    assert (reference.status == "ok").all()
    for col in RATES:
        d = (default[col] - reference[col]).abs()
        assert d.max() < RATE_TOL_DPS, (
            f"{col}: max |default - reference| {d.max():.3g} deg/s at sample {int(d.idxmax())}"
        )


def test_deployment_time_within_0_01_s_of_the_quarter_step_reference(runs):
    default, reference = runs
    d = (default.t_deploy_s - reference.t_deploy_s).abs()
    assert d.max() < TIME_TOL_S, f"max |default - reference| {d.max():.3g} s"


def test_the_comparison_can_fail():
    # the same bound catches a scheme that is too coarse: the default scheme at 4x the paper
    # vehicle's step (0.32 s, a 0.64 s entry step) against the same reference, on the first 100 samples
    coarse = rm.run_dispersions(n=100, seed=SEED, progress=False, dt_s=4 * rm.Vehicle.paper().core.default_steps()[0])
    reference = rm.run_dispersions(
        n=100,
        seed=SEED,
        progress=False,
        scheme="legacy",
        dt_s=engine.DEFAULT_DT_S / 4,
        trajectory_dt_s=engine.DEFAULT_TRAJECTORY_DT_S / 4,
    )
    worst = max(np.nanmax(np.abs(coarse[c].to_numpy() - reference[c].to_numpy())) for c in RATES)
    assert worst > RATE_TOL_DPS
