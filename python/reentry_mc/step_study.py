"""The step study of a vehicle: are its integration steps converged? (docs/convergence.md,
"A vehicle's steps"; ``reentry-mc vehicle steps``.)

The fixed RK4 step that converges the deployment rates scales with a vehicle's fastest rates,
so each vehicle carries its own steps (its ``[integration]`` section). This module checks
them the way ``tests/test_accuracy.py`` checks the paper vehicle's: ``n`` samples of the
vehicle's default dispersions run on its steps with the default scheme, against a reference
run of the same samples with both steps divided by :data:`REFERENCE_DIVISOR` on the legacy
scheme (uniform steps, per-station sums, closed-form atmosphere, libm's sin/cos called: none
of the default scheme's shortcuts, so the comparison bounds them together with the step
error). Verdict: every deployment rate p, q, r within ``tolerance_dps`` and the deployment
time within ``tolerance_s`` of the reference, and no sample whose status differs (a spurious
``euler_singularity`` at a too-long step is a failure too).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .engine import DEFAULT_MODEL, check_model, check_scheme, check_steps
from .errors import invalid

__all__ = ["StepStudy", "study_steps", "REFERENCE_DIVISOR", "DEFAULT_N", "RATE_TOLERANCE_DPS", "TIME_TOLERANCE_S"]

#: The reference divides both steps (attitude and trajectory) by this (the reference of docs/convergence.md's accuracy bound).
REFERENCE_DIVISOR = 4
#: Samples of a study by default: enough to meet the dispersed extremes that set the error
#: (the paper vehicle's worst of 500 is also the worst of its first 200, docs/convergence.md).
DEFAULT_N = 200
#: Tolerance on each deployment rate, deg/s (the accuracy bound of docs/convergence.md).
RATE_TOLERANCE_DPS = 0.01
#: Tolerance on the deployment time, s (the accuracy bound of docs/convergence.md).
TIME_TOLERANCE_S = 0.01
#: The compared deployment quantities, rates first.
RATES = ("p_deploy_dps", "q_deploy_dps", "r_deploy_dps")
TIME = "t_deploy_s"


@dataclass
class StepStudy:
    """The outcome of :func:`study_steps`: the steps compared, the largest difference of each
    quantity over the samples that are ok in both runs (and the sample where it occurs), how
    many samples lie outside a tolerance, and the samples whose status differs."""

    vehicle: str
    model: str
    n: int
    seed: int
    dt_s: float
    trajectory_dt_s: float
    reference_dt_s: float
    reference_trajectory_dt_s: float
    tolerance_dps: float
    tolerance_s: float
    max_difference: dict[str, float]
    worst_sample: dict[str, int]
    outside: int
    status_differs: list[int] = field(default_factory=list)
    not_ok_in_both: int = 0

    @property
    def passed(self) -> bool:
        """True when every compared quantity is within its tolerance and no status differs."""
        return self.outside == 0 and not self.status_differs

    def text(self) -> str:
        """The study as the command line prints it."""
        m = self.max_difference
        lines = [
            f"vehicle {self.vehicle!r}, model {self.model}: steps dt {self.dt_s:g} s, trajectory nodes {self.trajectory_dt_s:g} s (default scheme) "
            f"against a reference with both divided by {REFERENCE_DIVISOR} (legacy scheme: dt {self.reference_dt_s:g} s, "
            f"nodes {self.reference_trajectory_dt_s:g} s); {self.n} dispersed samples, seed {self.seed}",
            "max |difference| over the samples: "
            + ", ".join(f"{c[0]} {m[c]:.2g}" for c in RATES)
            + f" deg/s (tolerance {self.tolerance_dps:g}; worst sample {self.worst_sample[max(RATES, key=lambda c: m[c])]}), "
            f"t_deploy {m[TIME]:.2g} s (tolerance {self.tolerance_s:g})",
            f"samples outside a tolerance: {self.outside}; samples whose status differs: {len(self.status_differs)}"
            + (
                f" ({', '.join(map(str, self.status_differs[:10]))}{', ...' if len(self.status_differs) > 10 else ''})"
                if self.status_differs
                else ""
            )
            + (f"; not ok in both runs (not compared): {self.not_ok_in_both}" if self.not_ok_in_both else ""),
        ]
        if self.passed:
            lines.append("PASS: the steps are converged for these samples")
        else:
            rates_off = max(m[c] for c in RATES) > self.tolerance_dps or self.status_differs
            # the 7-state model's deployment time is the point-mass trajectory's (its node
            # spacing); the 6-DOF model integrates its own trajectory on the attitude step
            hint = "halve dt_s" if rates_off or self.model != "7state" else "halve trajectory_dt_s"
            lines.append(
                f"FAIL: {hint} in the vehicle's [integration] (or with --dt / --trajectory-dt) and run the study again"
            )
        return "\n".join(lines) + "\n"


def _tolerance(name: str, value, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise invalid(name, repr(value), f"a positive number ({unit})") from None
    if not (np.isfinite(v) and v > 0):
        raise invalid(name, value, f"a positive number ({unit})")
    return v


def study_steps(
    vehicle=None,
    *,
    n: int = DEFAULT_N,
    seed: int = 0,
    dt_s: float | None = None,
    trajectory_dt_s: float | None = None,
    tolerance_dps: float = RATE_TOLERANCE_DPS,
    tolerance_s: float = TIME_TOLERANCE_S,
    threads: int | None = None,
    model: str = DEFAULT_MODEL,
) -> StepStudy:
    """Check a vehicle's integration steps against a reference with both steps divided by
    :data:`REFERENCE_DIVISOR` (see the module documentation).

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default: the paper vehicle.
    n, seed : int
        Samples of the vehicle's default dispersions and their seed.
    dt_s, trajectory_dt_s : float, optional
        The steps to check (default: the vehicle's own, its ``[integration]`` section).
    tolerance_dps, tolerance_s : float
        The bounds on each deployment rate (deg/s) and on the deployment time (s).
    model : {"7state", "6dof"}
        The equations of motion of both runs.

    Examples
    --------
    >>> import reentry_mc as rm
    >>> rm.study_steps(rm.Vehicle.paper(), n=8).passed
    True
    """
    from .montecarlo import run_dispersions
    from .vehicle import as_vehicle

    v = as_vehicle(vehicle)
    tol_r = _tolerance("tolerance_dps", tolerance_dps, "deg/s")
    tol_t = _tolerance("tolerance_s", tolerance_s, "s")
    dt, tdt = check_steps(v, dt_s, trajectory_dt_s, check_scheme(None))
    model = check_model(model)
    run: dict[str, Any] = dict(n=n, seed=seed, vehicle=v, progress=False, threads=threads, model=model)
    d = run_dispersions(dt_s=dt, trajectory_dt_s=tdt, **run)  # checks n
    ref_dt, ref_tdt = dt / REFERENCE_DIVISOR, tdt / REFERENCE_DIVISOR
    r = run_dispersions(scheme="legacy", dt_s=ref_dt, trajectory_dt_s=ref_tdt, **run)
    assert d is not None and r is not None  # run_dispersions returns the frame (return_frame=True)
    ok_d, ok_r = (d.status == "ok").to_numpy(), (r.status == "ok").to_numpy()
    differs = [int(i) for i in np.nonzero(d.status.to_numpy() != r.status.to_numpy())[0]]
    both = ok_d & ok_r
    diffs = {c: np.abs(d[c].to_numpy() - r[c].to_numpy())[both] for c in RATES + (TIME,)}
    index = np.nonzero(both)[0]
    max_diff = {c: float(x.max()) if x.size else 0.0 for c, x in diffs.items()}
    worst = {c: int(index[int(np.argmax(x))]) if x.size else -1 for c, x in diffs.items()}
    out = np.zeros(int(both.sum()), dtype=bool)
    for c in RATES:
        out |= diffs[c] > tol_r
    out |= diffs[TIME] > tol_t
    return StepStudy(
        vehicle=v.name,
        model=model,
        n=len(d),
        seed=int(seed),
        dt_s=dt,
        trajectory_dt_s=tdt,
        reference_dt_s=ref_dt,
        reference_trajectory_dt_s=ref_tdt,
        tolerance_dps=tol_r,
        tolerance_s=tol_t,
        max_difference=max_diff,
        worst_sample=worst,
        outside=int(out.sum()),
        status_differs=differs,
        not_ok_in_both=int((~ok_d & ~ok_r).sum()),
    )
