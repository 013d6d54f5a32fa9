#!/usr/bin/env python3
"""Generate ``crates/reentry_core/data/ussa76_upper.csv``: U.S. Standard
Atmosphere 1976 (NASA-TM-X-74335) pressure and density above 86 km.

Above 86 km the standard has no closed form for pressure and density: they
follow from the number densities of N2, O, O2, Ar and He, obtained by
integrating the standard's diffusion equations (f_i of its eq. 36, flux term of
eq. 37) upward from the 86 km number densities it specifies. This script does
that integration and writes a uniform table that the Rust crate interpolates
(``atmosphere.rs``).

Source of the numbers
---------------------
All constants (species molar masses, number densities at 86 km, diffusion and
flux coefficients a_i, b_i, alpha_i, Q, q, U, u, W, w, K_7, the temperature
profile constants, k, N_A, R*) are taken from the ``ussa1976`` PyPI package
(rayference, ``ussa1976.constants``), which transcribes them from the standard.

Two corrections to ``ussa1976`` 0.3.4 (default ``--model corrected``)
--------------------------------------------------------------------
The package's own integration (``ussa1976.core.compute_number_densities_
high_altitude``) departs from the standard in the mean molar mass ``M`` of the
eddy-mixing term ``M K / D_i`` of eq. (36):

1. atomic oxygen uses M = M(N2) from 86 km up, where the standard uses M = M0
   below 100 km. This makes n(O) 2 % too high at 90 km and 7.2 % too high from
   100 km up, hence p +0.75 % at 110 km and +1.3 % at 120 km, rho +0.45 % /
   +0.8 %, against the standard's Table I (checkpoint file
   ``crates/reentry_core/data/ussa76_checkpoints.csv``);
2. Ar and He above 100 km use M = M(N2), where the standard uses the mean
   molar mass of the gas they diffuse through (N2 + O + O2); n(Ar), n(He) come
   out 0.2-0.3 % low above 110 km against Table VIII.

With both fixed (this script's model) the number densities reproduce every
printed digit of the standard's Table VIII at 90, 95, 100, 110, 120, 150 km
(within 3e-4, the 4-digit rounding) and p, rho at 91, 110, 120 km agree with
Table I within 4e-5 / 8e-5. ``--model ussa1976`` writes the package's raw
output instead (for comparison only).

Numerics
--------
The altitude range is cut at the standard's breakpoints (86, 91, 95, 97, 100,
110, 115, 120, 150 km) where integrands or their derivatives are
discontinuous; each piece is integrated with composite Simpson on a 5 m step
(halving the step changes p, rho by < 1e-9). Output: z_km, p_Pa, rho_kg_m3
with 10 significant digits, 0.25 km spacing, 86 to 150 km. The value in the
row at 86 km is the upper-region (species) value: p 1.08e-5 and rho 8.1e-6
above the lower hydrostatic formula with the standard's M0 = 28.9644 (2.2e-5
in p with ussa1976's M0 = 28.964425): the standard's own step, removed in
``atmosphere.rs`` by a correction that fades out at 91 km.

Usage::

    python scripts/make_ussa76_upper_table.py            # writes the csv
    python scripts/make_ussa76_upper_table.py --check    # also compares

Importable: ``upper_atmosphere(z_m)`` returns (T, p, rho) arrays of the
corrected model, used by ``tests/test_atmosphere.py``.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np
import ussa1976
from scipy.integrate import cumulative_simpson
from ussa1976 import constants as C

REPO = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_OUT = REPO / "crates" / "reentry_core" / "data" / "ussa76_upper.csv"

#: Breakpoints of the standard above 86 km (m): temperature segments (91, 110,
#: 120), eddy coefficient K (95, 115), O flux second term (97), mean molar mass
#: switch (100), end of flux terms / start of H (150).
BREAKS_M = (86e3, 91e3, 95e3, 97e3, 100e3, 110e3, 115e3, 120e3, 150e3)
TOP_M = 150e3
SPECIES = ("N2", "O", "O2", "Ar", "He")
N86 = {"N2": C.N2_7, "O": C.O_7, "O2": C.O2_7, "Ar": C.AR_7, "He": C.HE_7}


def temperature(z):
    """Kinetic temperature T (K) and dT/dZ (K/m), 86 km <= z <= 1000 km,
    Table 5 / eqs. (25), (27), (29), (31) of the standard (constants as in
    ussa1976)."""
    z = np.asarray(z, dtype=float)
    t = np.empty_like(z)
    dt = np.empty_like(z)
    a_big, a_small, tc = -76.3232, -19942.9, 263.1905
    m = z <= C.Z8
    t[m], dt[m] = C.T7, 0.0
    m = (z > C.Z8) & (z <= C.Z9)
    x = (z[m] - C.Z8) / a_small
    s = np.sqrt(1.0 - x * x)
    t[m] = tc + a_big * s
    dt[m] = -a_big / a_small * x / s
    m = (z > C.Z9) & (z <= C.Z10)
    t[m] = C.T9 + C.LK9 * (z[m] - C.Z9)
    dt[m] = C.LK9
    m = z > C.Z10
    ratio = (C.R0 + C.Z10) / (C.R0 + z[m])
    e = np.exp(-C.LAMBDA * (z[m] - C.Z10) * ratio)
    t[m] = C.TINF - (C.TINF - C.T10) * e
    dt[m] = C.LAMBDA * (C.TINF - C.T10) * ratio**2 * e
    return t, dt


def gravity(z):
    """Gravity g(Z) = g0 (r0 / (r0 + Z))^2 of the standard, m/s^2."""
    return C.G0 * (C.R0 / (C.R0 + z)) ** 2


def eddy(z, below_95):
    """Eddy diffusion coefficient K (m^2/s) of the standard: K_7 to 95 km,
    K_7 exp(1 - 400 / (400 - (Z - 95)^2)) (Z in km) to 115 km, 0 above."""
    if below_95:
        return np.full_like(z, C.K_7)
    with np.errstate(divide="ignore"):  # K -> 0 exactly at 115 km
        return C.K_7 * np.exp(1.0 - 4e8 / (4e8 - (z - 95e3) ** 2))


def _pieces(step_m):
    out = []
    for a, b in zip(BREAKS_M[:-1], BREAKS_M[1:]):
        n = int(round((b - a) / step_m))
        n += n % 2
        out.append(np.linspace(a, b, n + 1))
    return out


def _cumulate(pieces, integrand):
    """Cumulative integral over consecutive pieces; integrand(j, z, z_mid)."""
    out, acc = [], 0.0
    for j, z in enumerate(pieces):
        c = cumulative_simpson(integrand(j, z, 0.5 * (z[0] + z[-1])), x=z, initial=0.0)
        out.append(acc + c)
        acc += c[-1]
    return out


def number_densities(step_m=5.0, model="corrected"):
    """Species number densities (m^-3) on the piecewise grid (eqs. 36, 37).

    Returns (pieces, {species: [array per piece]}). Break nodes appear twice
    (end of one piece, start of the next) with equal values.
    """
    pieces = _pieces(step_m)
    temps = [temperature(z) for z in pieces]
    grav = [gravity(z) for z in pieces]
    M = C.M
    R = C.R
    M0 = C.M0

    def mean_m0_n2(zm):
        # N2 and O2: M = M0 below 100 km, M(N2) above.
        return M0 if zm <= 100e3 else M["N2"]

    n = {}
    integ = _cumulate(pieces, lambda j, z, zm: mean_m0_n2(zm) * grav[j] / (R * temps[j][0]))
    n["N2"] = [C.N2_7 * C.T7 / temps[j][0] * np.exp(-integ[j]) for j in range(len(pieces))]

    def species(sp, background, mean_mass):
        def integrand(j, z, zm):
            t, dt = temps[j]
            g = grav[j]
            alpha = C.ALPHA[sp]
            if zm < 115e3:
                k = eddy(z, zm < 95e3)
                d = C.A[sp] / background[j] * (t / 273.15) ** C.B[sp]
                f = g / (R * t) * d / (d + k) * (M[sp] + mean_mass(j, zm) * k / d + alpha * R * dt / g)
            else:
                f = g / (R * t) * (M[sp] + alpha * R * dt / g)
            v = C.Q1[sp] * (z - C.U1[sp]) ** 2 * np.exp(-C.W1[sp] * (z - C.U1[sp]) ** 3)
            if sp == "O" and zm < 97e3:
                v = v + C.Q2["O"] * (C.U2["O"] - z) ** 2 * np.exp(-C.W2["O"] * (C.U2["O"] - z) ** 3)
            return f + v

        integ = _cumulate(pieces, integrand)
        return [N86[sp] * C.T7 / temps[j][0] * np.exp(-integ[j]) for j in range(len(pieces))]

    if model == "corrected":
        m_o = lambda j, zm: mean_m0_n2(zm)  # noqa: E731
    else:
        m_o = lambda j, zm: M["N2"]  # noqa: E731  (ussa1976 0.3.4)
    n["O"] = species("O", n["N2"], m_o)
    n["O2"] = species("O2", n["N2"], lambda j, zm: mean_m0_n2(zm))
    bg = [n["N2"][j] + n["O"][j] + n["O2"][j] for j in range(len(pieces))]
    if model == "corrected":

        def m_bg(j, zm):
            if zm <= 100e3:
                return M0
            return (n["N2"][j] * M["N2"] + n["O"][j] * M["O"] + n["O2"][j] * M["O2"]) / bg[j]
    else:
        m_bg = lambda j, zm: mean_m0_n2(zm)  # noqa: E731  (ussa1976 0.3.4)
    n["Ar"] = species("Ar", bg, m_bg)
    n["He"] = species("He", bg, m_bg)
    return pieces, n


def _flatten(pieces, n):
    z = np.concatenate([p[:-1] for p in pieces] + [pieces[-1][-1:]])
    out = {}
    for s in SPECIES:
        out[s] = np.concatenate([v[:-1] for v in n[s]] + [n[s][-1][-1:]])
    return z, out


_CACHE = {}


def upper_atmosphere(z_m, model="corrected", step_m=5.0):
    """(T_K, p_Pa, rho_kg_m3) arrays at geometric altitudes 86 km <= z_m <=
    150 km. Number densities are interpolated linearly in log between the 5 m
    nodes (error < 1e-9)."""
    key = (model, step_m)
    if key not in _CACHE:
        _CACHE[key] = _flatten(*number_densities(step_m, model))
    zg, ng = _CACHE[key]
    z = np.atleast_1d(np.asarray(z_m, dtype=float))
    if np.any((z < BREAKS_M[0]) | (z > TOP_M)):
        raise ValueError("upper_atmosphere: altitude outside [86, 150] km")
    ni = {s: np.exp(np.interp(z, zg, np.log(ng[s]))) for s in SPECIES}
    t, _ = temperature(z)
    ntot = sum(ni.values())
    p = C.K * ntot * t
    rho = sum(ni[s] * C.M[s] for s in SPECIES) / C.NA
    return t, p, rho


def raw_ussa1976(z_m):
    """(T, p, rho) from the ussa1976 package itself, upper-region formulas even
    at exactly 86 km (the package switches at z > 86 km)."""
    from ussa1976 import core

    z = np.atleast_1d(np.asarray(z_m, dtype=float))
    ds = core.init_data_set(z=z)
    core.compute_high_altitude(data_set=ds, inplace=True)
    return ds["t"].values, ds["p"].values, ds["rho"].values


#: USSA-1976 Table I values above 86 km (checkpoint file, 5 / 4 digits).
NASA_TABLE_I = {
    86e3: (186.87, 0.37338, 6.958e-6),
    91e3: (186.87, 0.15381, 2.860e-6),
    110e3: (240.00, 7.1042e-3, 9.708e-8),
    120e3: (360.00, 2.5382e-3, 2.222e-8),
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--output", type=pathlib.Path, default=DEFAULT_OUT)
    ap.add_argument("--step-km", type=float, default=0.25)
    ap.add_argument("--model", choices=("corrected", "ussa1976"), default="corrected")
    ap.add_argument("--check", action="store_true", help="print comparisons")
    args = ap.parse_args(argv)

    n = int(round((TOP_M - BREAKS_M[0]) / (args.step_km * 1e3)))
    z = BREAKS_M[0] + np.arange(n + 1) * (args.step_km * 1e3)
    if args.model == "corrected":
        _, p, rho = upper_atmosphere(z)
    else:
        _, p, rho = raw_ussa1976(z)

    header = [
        "# U.S. Standard Atmosphere 1976 (NASA-TM-X-74335), geometric altitude 86-150 km: "
        "pressure and density from the species number-density integration (eqs. 36-37) "
        f"[model={args.model}] with constants of the ussa1976 PyPI package {ussa1976.__version__}"
        + (
            " and its two eq.-36 mean-molar-mass corrections (O below 100 km: M0; Ar/He above 100 km: N2+O+O2 mean)"
            if args.model == "corrected"
            else ""
        )
        + f"; Simpson 5 m; uniform step {args.step_km} km; generated by "
        "scripts/make_ussa76_upper_table.py",
        "z_km,p_Pa,rho_kg_m3",
    ]
    rows = [f"{zi / 1e3:.3f},{pi:.10e},{ri:.10e}" for zi, pi, ri in zip(z, p, rho)]
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text("\n".join(header + rows) + "\n")
    print(f"wrote {args.output} ({len(rows)} rows)")

    if args.check:
        zc = np.array(sorted(NASA_TABLE_I))
        for name, fn in (("corrected", upper_atmosphere), ("ussa1976 raw", raw_ussa1976)):
            t, p, rho = fn(zc)
            for i, zz in enumerate(zc):
                tn, pn, rn = NASA_TABLE_I[zz]
                print(
                    f"{name:13s} z={zz / 1e3:6.1f} km  T {t[i] / tn - 1:+.2e}  "
                    f"p {p[i] / pn - 1:+.2e}  rho {rho[i] / rn - 1:+.2e}"
                )
        # convergence of the integration step
        zs = np.linspace(86e3, 150e3, 257)
        _, p1, r1 = upper_atmosphere(zs, step_m=5.0)
        _, p2, r2 = upper_atmosphere(zs, step_m=2.5)
        print(
            f"step 5 m vs 2.5 m: max |dp/p| {np.max(np.abs(p1 / p2 - 1)):.1e}, "
            f"|drho/rho| {np.max(np.abs(r1 / r2 - 1)):.1e}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
