"""A run as a value: what one dispersion run computes, resolved and validated once.

:class:`RunSpec` holds everything the rows of a run depend on — the vehicle, the fully
resolved dispersions, the model, the scheme, the steps, the wind, the seed, the sample
range, the design (random samples or a Sobol' design) and the stop rule — and nothing of
how it is executed (threads, chunks, Dask) or written (files, progress). It is immutable:
:func:`resolve_run` builds it from the arguments of :func:`reentry_mc.run_dispersions`
with that function's checks and error messages; a study's points are such values too
(:meth:`reentry_mc.Study.run_specs`). From it come the inputs of any range of samples
(:meth:`RunSpec.sample`: sample i depends only on the run and i), its nominal case and
its metadata.

Also here: :data:`DEFAULT_N`, :data:`MAX_N`, :data:`DESIGNS`, :data:`DEFAULT_MAX_N`,
:data:`UNTIL_CHECK_EVERY`, :func:`check_count`, :func:`check_int`,
:func:`resolve_dispersions` and :func:`until_rule` (re-exported by
:mod:`reentry_mc.montecarlo`).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from .dispersions import BASES, BLOCK_SIZE, DispersionSpec, sample_inputs, sobol_design, sobol_size
from .engine import DEFAULT_MODEL, check_model, check_scheme, check_steps
from .errors import invalid
from .vehicle import Vehicle
from .wind import WindProfile, as_wind

__all__ = [
    "RunSpec",
    "resolve_run",
    "resolve_dispersions",
    "until_rule",
    "check_count",
    "check_int",
    "measured_rate",
    "DEFAULT_N",
    "DESIGNS",
    "DEFAULT_MAX_N",
    "UNTIL_CHECK_EVERY",
    "MAX_N",
    "RATE_PROBE_N",
]

#: Default number of samples of a random design.
DEFAULT_N = 10000
#: Sampling designs of :func:`reentry_mc.run_dispersions`.
DESIGNS = ("random", "sobol")
#: Default cap on the samples of a run with a stop rule (``until``): about 2 minutes on 2 cores.
DEFAULT_MAX_N = 100_000
#: Samples between two checks of a stop rule: the sampler's block.
UNTIL_CHECK_EVERY = BLOCK_SIZE
#: The most samples of one run (``n``, ``max_n``, a Sobol design's size, a history count):
#: 10^9. A results row takes about 0.47 kB on disk (zstd parquet: 2000 samples of the paper
#: vehicle, 947 kB), so 10^9 rows are a file of some 470 GB, and at the few thousand samples
#: per second of a 2-core machine several days of computing: a larger count is a typing mistake, not a study (the rarest verdict of
#: docs/verification.md, coverage 0.99999 at confidence 0.99, needs 460 517 samples).
MAX_N = 10**9
#: Samples of the quick measurement that an over-large ``n`` is answered with (the time the
#: largest allowed run would take on this machine): a fraction of a second.
RATE_PROBE_N = 256


def check_int(name: str, v, lo: int, hi: int | None = None) -> int:
    """``v`` as an integer in [lo, hi] (an :class:`~reentry_mc.errors.InvalidParameterError` naming ``name`` otherwise)."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or (hi is not None and v > hi):
        raise invalid(name, repr(v), f"an integer >= {lo}" + ("" if hi is None else f" and <= {hi}"))
    return int(v)


def spaced(n: int) -> str:
    """An integer with its thousands apart: 1 000 000 000."""
    return f"{n:,}".replace(",", " ")


def _duration(seconds: float) -> str:
    for unit, size in (("days", 86400.0), ("hours", 3600.0), ("minutes", 60.0)):
        if seconds >= 2 * size:
            return f"{seconds / size:.0f} {unit}"
    return f"{seconds:.0f} s"


def measured_rate(vehicle: Vehicle | None = None, model: str = DEFAULT_MODEL) -> float:
    """Samples per second of this machine on ``vehicle`` (default dispersions, all cores),
    measured now: the time of :data:`RATE_PROBE_N` more samples than a small batch (so
    that the fixed cost of a call drops out), a fraction of a second."""
    import time

    from .dispersions import to_core_columns
    from .engine import run_core_batch

    v = vehicle if vehicle is not None else Vehicle.paper()
    spec = DispersionSpec.default(v)
    dt, tdt = check_steps(v, None, None, check_scheme(None))

    def seconds(n: int) -> float:
        t0 = time.perf_counter()
        cols = to_core_columns(sample_inputs(spec, v, 0, 0, n))
        run_core_batch(v, cols, dt_s=dt, trajectory_dt_s=tdt, model=model)
        return time.perf_counter() - t0

    small = RATE_PROBE_N // 4
    return RATE_PROBE_N / max(seconds(small + RATE_PROBE_N) - seconds(small), 1e-6)


def check_count(name: str, v, vehicle: Vehicle | None = None, model: str = DEFAULT_MODEL) -> int:
    """``v`` as a sample count in [1, :data:`MAX_N`]; above the bound the error says how long
    the largest allowed run would take on this machine, from a quick measurement."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
        raise invalid(name, repr(v), f"an integer >= 1 and <= {spaced(MAX_N)}")
    if v > MAX_N:
        try:
            rate = measured_rate(vehicle if isinstance(vehicle, Vehicle) else None, model)
            how_long = (
                f"; the largest, {spaced(MAX_N)} samples, would take about {_duration(MAX_N / rate)} on this machine "
                f"({rate:,.0f} samples/s, measured just now on {RATE_PROBE_N} samples of this vehicle)"
            )
        except Exception:  # noqa: BLE001 (the estimate is a courtesy; the refusal stands without it)
            how_long = ""
        raise invalid(
            name,
            repr(v) if v < 10**30 else f"{v:.3e}",
            f"an integer >= 1 and <= {spaced(MAX_N)}, about a 470 GB results file{how_long}",
        )
    return int(v)


def resolve_dispersions(dispersions, vehicle: Vehicle) -> DispersionSpec:
    """The full specification of a run: ``None`` is the default spread; a path is read as a
    dispersions file; a mapping (which may hold ``"base"``) overlays the default spread (or
    the nominal case with ``base="nominal"``); a :class:`DispersionSpec` is used as it is."""
    if dispersions is None:
        return DispersionSpec.default(vehicle)
    if isinstance(dispersions, DispersionSpec):
        return dispersions
    if isinstance(dispersions, (str, os.PathLike)):
        return DispersionSpec.from_toml(dispersions, vehicle=vehicle)
    if isinstance(dispersions, Mapping):
        d = dict(dispersions)
        base = d.pop("base", "default")
        if base not in BASES:
            raise invalid("dispersions.base", repr(base), " or ".join(repr(b) for b in BASES))
        return DispersionSpec(d, base=base, vehicle=vehicle)
    raise invalid("dispersions", type(dispersions).__name__, "None, a DispersionSpec, a mapping or a TOML file path")


def until_rule(until, vehicle: Vehicle):
    """The parsed stop rule of a run on ``vehicle`` (its quantity must be a column the run writes)."""
    from .results import PARACHUTE_COLUMNS
    from .stats.stopping import parse_until

    rule = parse_until(until)
    if rule.quantity in PARACHUTE_COLUMNS and vehicle.parachute is None:
        raise invalid(
            "until", repr(rule.text), f"a quantity of this run: {rule.quantity} needs a vehicle with a [parachute]"
        )
    return rule


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One dispersion run, resolved: samples ``start <= i < start + n`` of ``vehicle`` under
    ``spec`` with ``seed``, integrated by ``model`` and ``scheme`` with the steps ``dt_s``
    and ``trajectory_dt_s`` in ``wind``. ``design`` is ``"random"`` (sample i from (seed, i))
    or ``"sobol"`` (row i of the Saltelli design of ``sobol_base`` and ``second_order``).
    With a stop ``rule`` (:class:`reentry_mc.stats.stopping.StopRule`), ``n`` is the cap
    (``max_n``). ``inputs`` are the files the run reads (no output may replace them)."""

    vehicle: Vehicle
    spec: DispersionSpec
    seed: int
    n: int
    dt_s: float
    trajectory_dt_s: float
    model: str = DEFAULT_MODEL
    scheme: str = "scheduled"
    wind: WindProfile = dataclasses.field(default_factory=WindProfile.calm)
    start: int = 0
    design: str = "random"
    sobol_base: int = 0
    second_order: bool = False
    rule: Any = None
    inputs: tuple[str | None, ...] = ()
    #: The rows of a Sobol' design (None for the random design), drawn once.
    design_inputs: Mapping[str, np.ndarray] | None = dataclasses.field(default=None, repr=False, compare=False)

    @property
    def stop(self) -> int:
        """One past the last sample (the cap with a stop rule)."""
        return self.start + self.n

    def sample(self, c0: int, c1: int) -> dict[str, np.ndarray]:
        """The inputs of samples ``c0 <= i < c1``, in parameter units."""
        if self.design_inputs is None:
            return sample_inputs(self.spec, self.vehicle, self.seed, c0, c1)
        return {k: col[c0 - self.start : c1 - self.start] for k, col in self.design_inputs.items()}

    def nominal(self) -> dict[str, Any]:
        """The run's nominal case (:func:`reentry_mc.simulation.nominal_outcome`)."""
        from .simulation import nominal_outcome

        return nominal_outcome(
            self.vehicle, self.dt_s, self.trajectory_dt_s, model=self.model, wind=self.wind, scheme=self.scheme
        )

    def metadata(self, *, nominal: Mapping[str, Any] | None = None, history_every: int | None = None) -> dict[str, Any]:
        """The run's metadata (:func:`reentry_mc.results.run_metadata`, with ``start`` and
        the Sobol' design where they apply)."""
        from .results import run_metadata

        meta = run_metadata(
            vehicle=self.vehicle,
            spec=self.spec,
            seed=self.seed,
            n=self.n,
            block_size=BLOCK_SIZE,
            dt_s=self.dt_s,
            trajectory_dt_s=self.trajectory_dt_s,
            history_every=history_every,
            nominal=nominal,
            model=self.model,
            wind=self.wind.to_dict(),
            scheme=self.scheme,
        )
        if self.start:
            meta["start"] = self.start
        if self.design == "sobol":
            meta.update(
                design="sobol",
                sobol_base=self.sobol_base,
                second_order=self.second_order,
                sobol_parameters=list(self.spec.dispersed),
            )
        return meta


def resolve_run(
    n: int | None = None,
    seed: int = 0,
    vehicle: Vehicle | None = None,
    dispersions=None,
    *,
    dt_s: float | None = None,
    trajectory_dt_s: float | None = None,
    start: int = 0,
    design: str = "random",
    sobol_base: int | None = None,
    second_order: bool = False,
    until=None,
    max_n: int | None = None,
    scheme: str | None = None,
    model: str = DEFAULT_MODEL,
    wind=None,
    distributed: bool = False,
    resume: bool = False,
    check_options=None,
) -> RunSpec:
    """The :class:`RunSpec` of :func:`reentry_mc.run_dispersions`'s arguments, every one
    checked (with that function's error messages). ``distributed`` and ``resume`` say how
    it will run, for the combinations that are refused (a Sobol' design on Dask, a stop
    rule resumed). ``check_options``, if given, is called after the counts, seed and start
    are checked and before the vehicle is (the caller's own options, in the order of the
    checks of :func:`reentry_mc.run_dispersions`)."""
    if design not in DESIGNS:
        raise invalid("design", repr(design), ", ".join(DESIGNS))
    if until is None and max_n is not None:
        raise invalid("max_n", repr(max_n), "max_n applies to a run with a stop rule (until=...)")
    if until is not None:
        if n is not None:
            raise invalid("n", repr(n), "leave n out with until: the run stops by its rule (max_n caps it)")
        if design != "random":
            raise invalid("design", repr(design), "'random' with until: a stop rule needs independent random samples")
        if start:
            raise invalid("start", start, "0 with until: a run with a stop rule starts at sample 0")
        if resume:
            raise invalid("resume", True, "resuming is not supported for a run with a stop rule (until) yet")
        n = check_count("max_n", DEFAULT_MAX_N if max_n is None else max_n, vehicle, model)
    if design == "random":
        if sobol_base is not None or second_order:
            raise invalid("sobol_base", sobol_base, "sobol_base and second_order apply to design='sobol' only")
        n = check_count("n", DEFAULT_N if n is None else n, vehicle, model)
    seed = check_int("seed", seed, 0, 2**63 - 1)
    start = check_int("start", start, 0, 2**62)  # sample indices stay int64
    if check_options is not None:
        check_options()
    v = vehicle if vehicle is not None else Vehicle.paper()
    if not isinstance(v, Vehicle):
        raise invalid("vehicle", type(v).__name__, "a reentry_mc.Vehicle (or None for the paper vehicle)")
    spec = resolve_dispersions(dispersions, v)
    rule = None if until is None else until_rule(until, v)
    model = check_model(model)
    w = as_wind(wind)
    if model != "6dof":
        if not w.is_calm:
            raise invalid(
                "wind", w.source, f"calm air with model={model!r} (only the 6-DOF model has wind); use model='6dof'"
            )
        windy = [k for k in ("wind_scale", "wind_direction_deg") if k in spec.dispersed]
        if windy:
            raise invalid(
                windy[0],
                "dispersed",
                f"not dispersed with model={model!r} (only the 6-DOF model has wind); use model='6dof'",
            )
    design_inputs = None
    base_n = 0
    if design == "sobol":
        if sobol_base is None:
            raise invalid("sobol_base", None, "design='sobol' needs sobol_base, a power of 2 such as 256")
        if distributed:
            raise invalid("client", "a Dask client", "design='sobol' is not supported yet in a distributed run")
        if start:
            raise invalid("start", start, "0: design='sobol' runs the whole design from sample 0")
        if (
            isinstance(sobol_base, bool)
            or not isinstance(sobol_base, (int, np.integer))
            or sobol_base < 1
            or (int(sobol_base) & (int(sobol_base) - 1))
        ):
            raise invalid("sobol_base", repr(sobol_base), "a power of 2 >= 1, e.g. 256")
        base_n = int(sobol_base)
        n_design = sobol_size(len(spec.dispersed), base_n, bool(second_order))
        if n_design > MAX_N:
            per_base = n_design // base_n
            largest = 1 << max(0, (MAX_N // per_base).bit_length() - 1)
            raise invalid(
                "sobol_base",
                repr(sobol_base),
                f"a power of 2 whose design of sobol_base x {per_base} samples ({len(spec.dispersed)} dispersed "
                f"parameters) has at most {spaced(MAX_N)} samples: sobol_base <= {largest}",
            )
        design_inputs = sobol_design(spec, v, seed, base_n, second_order=bool(second_order))
        if n is not None and (isinstance(n, bool) or not isinstance(n, (int, np.integer)) or int(n) != n_design):
            raise invalid(
                "n",
                repr(n),
                f"leave n out: a Sobol design with sobol_base {sobol_base} and {len(spec.dispersed)} "
                f"dispersed parameter(s) has n = {n_design}",
            )
        n = n_design
    assert n is not None  # set by the branch of its design above
    scheme = check_scheme(scheme)
    dt, tdt = check_steps(v, dt_s, trajectory_dt_s, scheme)
    inputs = (
        v.source,
        os.fspath(dispersions) if isinstance(dispersions, (str, os.PathLike)) else None,
        os.fspath(wind) if isinstance(wind, (str, os.PathLike)) and wind != "calm" else None,
    )
    return RunSpec(
        vehicle=v,
        spec=spec,
        seed=seed,
        n=int(n),
        dt_s=dt,
        trajectory_dt_s=tdt,
        model=model,
        scheme=scheme,
        wind=w,
        start=start,
        design=design,
        sobol_base=base_n,
        second_order=bool(second_order),
        rule=rule,
        inputs=inputs,
        design_inputs=design_inputs,
    )
