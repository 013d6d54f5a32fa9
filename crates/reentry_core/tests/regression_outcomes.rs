//! Regression of the Monte Carlo outcomes: bit for bit against this version's file, and
//! within a measured tolerance against the file written before the layer restructuring.
//!
//! `batch::run_batch` runs a fixed list of deterministic, varied samples of the paper
//! vehicle; every output field (status, t_end, y_end[7], the summary fields, the state
//! of the trajectory at the end, t_maxq, qbar_max, t_subsonic, steps) is written in hex
//! bits, one line per sample, plus the nominal run's history (every 20th step).
//!
//! - `tests/data/outcomes_v0.4.0.txt` was written by this version, whose core evaluates
//!   every elementary function itself (`reentry_core::math`), with
//!
//!       REGENERATE_OUTCOMES=1 cargo test --release -p reentry_core --test regression_outcomes
//!
//!   and the outcomes must equal it bit for bit, on any x86-64 machine. Regenerate it only
//!   for an intended change of the numerics (and say so in the commit): regenerating it
//!   to make the test pass would turn the proof that the results did not move into a
//!   tautology.
//! - `tests/data/outcomes_before_restructure.txt` was written by the code before the
//!   restructuring (commit "Regression baseline ..."), whose core called the C library's
//!   sin, exp, pow, ... (kernels that differ in the last bit between CPUs). It is never
//!   regenerated. The statuses and step counts must be the same, and every field within
//!   [`BEFORE_TOLERANCE`] relative of it.
//!
//! Every sample marked "valid" lies inside the ranges of the dispersion PARAMETERS (so
//! the stricter sample validation of the restructured code keeps it valid); the invalid
//! ones (the last block) are refused by both the old and the new validation:
//! - `cs_scale = -0.31`: C_s scale < 0;
//! - `separation side 0.5`: not one of -1, 0, +1;
//! - `mass_scale = -1`: not > 0;
//! - `c.g. offset 0.6 m`: outside the body (local radius 0.5 m);
//! - `theta0 = 89.7 deg`: beyond the Euler limit 89.5 deg;
//! - `p0 = NaN`: not finite;
//! - `flight path +5 deg`: ascending;
//! - `axial c.g. shift +5 m`: behind the base;
//! - `drag_scale = 200`: outside [1e-3, 100] (old) and [0.2, 5] (new).

use reentry_core::batch::{run_batch, BatchOptions, Outcome, Sample};
use reentry_core::scheme::Scheme;
use reentry_core::Vehicle;
use std::fmt::Write as _;

/// The outcomes written before the restructuring (never regenerated).
const BEFORE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/outcomes_before_restructure.txt"
);
/// The outcomes written by this version.
const THIS_VERSION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/outcomes_v0.4.0.txt");
/// The largest relative difference |a - b| / max(|a|, |b|) of a field from [`BEFORE`]:
/// measured 6.2e-11 (the pitch rate at the end of sample 15, the flat spin of cs_scale 6 and r0 -3000 deg/s),
/// with margin; most fields differ by a few ulp.
const BEFORE_TOLERANCE: f64 = 1e-9;
/// The default attitude step of reentry-mc 0.1.0 (the code that wrote the file), s.
const LEGACY_DT_S: f64 = 0.05;
/// History decimation of the nominal run that is compared.
const HISTORY_EVERY: usize = 20;

fn rad(deg: f64) -> f64 {
    deg.to_radians()
}

/// The samples: (label, sample). Initial state order [p, q, r, phi, theta, psi, phi_b].
fn samples(v: &Vehicle) -> Vec<(&'static str, Sample)> {
    let n = Sample::nominal(v);
    let with = |f: &dyn Fn(&mut Sample)| {
        let mut s = n;
        f(&mut s);
        s
    };
    vec![
        ("nominal", n),
        (
            "cg offset y/z",
            with(&|s| {
                s.aero.cg_dy_m = 0.002;
                s.aero.cg_dz_m = -0.003;
            }),
        ),
        ("cg offset 1 cm", with(&|s| s.aero.cg_dz_m = 0.01)),
        (
            "cg offset 0.2 m at 45 deg",
            with(&|s| {
                s.aero.cg_dy_m = 0.1414;
                s.aero.cg_dz_m = 0.1414;
            }),
        ),
        ("cg aft 5 cm", with(&|s| s.cg_dx_m = 0.05)),
        ("cg fore 10 cm", with(&|s| s.cg_dx_m = -0.1)),
        ("clp -5", with(&|s| s.aero.clp = -5.0)),
        (
            "clp -30 cnr -1",
            with(&|s| {
                s.aero.clp = -30.0;
                s.aero.cnr = -1.0;
            }),
        ),
        ("cnr -5", with(&|s| s.aero.cnr = -5.0)),
        ("side -1", with(&|s| s.aero.separation_side = -1.0)),
        ("side 0", with(&|s| s.aero.separation_side = 0.0)),
        ("cs_scale 0.5", with(&|s| s.aero.cs_scale = 0.5)),
        ("cs_scale 2.5", with(&|s| s.aero.cs_scale = 2.5)),
        (
            "cs_scale 0 side -1",
            with(&|s| {
                s.aero.cs_scale = 0.0;
                s.aero.separation_side = -1.0;
            }),
        ),
        (
            "cs_scale 8 (flat spin: exact Eq. 3 station loop, tan(gamma) > 0.1)",
            with(&|s| s.aero.cs_scale = 8.0),
        ),
        (
            "cs_scale 6 side -1 cnr -0.5 r0 -3000 dps (exact station loop)",
            with(&|s| {
                s.aero.cs_scale = 6.0;
                s.aero.separation_side = -1.0;
                s.aero.cnr = -0.5;
                s.initial[2] = rad(-3000.0);
            }),
        ),
        ("p0 0", with(&|s| s.initial[0] = 0.0)),
        ("p0 -120 dps", with(&|s| s.initial[0] = rad(-120.0))),
        ("p0 400 dps", with(&|s| s.initial[0] = rad(400.0))),
        (
            "q0 10 r0 -5 dps",
            with(&|s| {
                s.initial[1] = rad(10.0);
                s.initial[2] = rad(-5.0);
            }),
        ),
        ("r0 2500 dps", with(&|s| s.initial[2] = rad(2500.0))),
        (
            "r0 -1500 dps side 0",
            with(&|s| {
                s.initial[2] = rad(-1500.0);
                s.aero.separation_side = 0.0;
            }),
        ),
        ("theta0 +30", with(&|s| s.initial[4] = rad(30.0))),
        (
            "theta0 -60 phi0 45 psi0 -30",
            with(&|s| {
                s.initial[4] = rad(-60.0);
                s.initial[3] = rad(45.0);
                s.initial[5] = rad(-30.0);
            }),
        ),
        (
            "phib0 200 phi0 -300",
            with(&|s| {
                s.initial[6] = rad(200.0);
                s.initial[3] = rad(-300.0);
            }),
        ),
        (
            "Euler: theta0 85 q0 200 dps",
            with(&|s| {
                s.initial[4] = rad(85.0);
                s.initial[1] = rad(200.0);
            }),
        ),
        (
            "Euler: theta0 -80 q0 -300 dps",
            with(&|s| {
                s.initial[4] = rad(-80.0);
                s.initial[1] = rad(-300.0);
            }),
        ),
        (
            "Euler: theta0 88.9 p0 0",
            with(&|s| {
                s.initial[4] = rad(88.9);
                s.initial[0] = 0.0;
                s.initial[1] = rad(30.0);
            }),
        ),
        ("mass_scale 0.6", with(&|s| s.mass_scale = 0.6)),
        ("mass_scale 1.8", with(&|s| s.mass_scale = 1.8)),
        ("drag_scale 0.3", with(&|s| s.drag_scale = 0.3)),
        ("drag_scale 3", with(&|s| s.drag_scale = 3.0)),
        ("density_scale 0.5", with(&|s| s.density_scale = 0.5)),
        ("density_scale 2", with(&|s| s.density_scale = 2.0)),
        ("flight path -30", with(&|s| s.flight_path_rad = rad(-30.0))),
        ("flight path -89", with(&|s| s.flight_path_rad = rad(-89.0))),
        ("flight path -5", with(&|s| s.flight_path_rad = rad(-5.0))),
        (
            "combination A",
            with(&|s| {
                s.cg_dx_m = 0.02;
                s.aero.cg_dy_m = 0.002;
                s.aero.cg_dz_m = 0.003;
                s.aero.cnr = -1.0;
                s.aero.cs_scale = 1.2;
                s.initial[4] = rad(-30.0);
                s.initial[0] = rad(70.0);
                s.density_scale = 1.1;
            }),
        ),
        (
            "combination B",
            with(&|s| {
                s.cg_dx_m = -0.03;
                s.aero.cg_dy_m = -0.004;
                s.aero.cg_dz_m = 0.001;
                s.aero.clp = -12.0;
                s.aero.separation_side = -1.0;
                s.aero.cs_scale = 0.8;
                s.initial = [
                    rad(110.0),
                    rad(-3.0),
                    rad(4.0),
                    rad(10.0),
                    rad(-15.0),
                    rad(5.0),
                    rad(33.0),
                ];
                s.mass_scale = 1.05;
                s.drag_scale = 0.95;
                s.density_scale = 0.9;
                s.flight_path_rad = rad(-70.0);
            }),
        ),
        // invalid (see the module comment)
        ("invalid: cs_scale -0.31", with(&|s| s.aero.cs_scale = -0.31)),
        ("invalid: side 0.5", with(&|s| s.aero.separation_side = 0.5)),
        ("invalid: mass_scale -1", with(&|s| s.mass_scale = -1.0)),
        ("invalid: cg offset 0.6 m", with(&|s| s.aero.cg_dz_m = 0.6)),
        ("invalid: theta0 89.7", with(&|s| s.initial[4] = rad(89.7))),
        ("invalid: p0 NaN", with(&|s| s.initial[0] = f64::NAN)),
        ("invalid: flight path +5", with(&|s| s.flight_path_rad = rad(5.0))),
        ("invalid: cg shift +5 m", with(&|s| s.cg_dx_m = 5.0)),
        ("invalid: drag_scale 200", with(&|s| s.drag_scale = 200.0)),
    ]
}

fn hex(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

fn line(i: usize, label: &str, o: &Outcome) -> String {
    let s = &o.sim;
    let mut l = format!("{i:02} {} |", s.status.as_str());
    let mut put = |k: &str, x: f64| write!(l, " {k}={}", hex(x)).unwrap();
    put("t_end", s.t_end_s);
    for (k, y) in s.y_end.iter().enumerate() {
        put(&format!("y{k}"), *y);
    }
    put("t_spin_stop", s.t_spin_stop_s);
    put("p_peak_maxq", s.p_peak_maxq_rad_s);
    put("r_peak", s.r_peak_rad_s);
    put("alpha_dev_peak", s.alpha_dev_peak_rad);
    put("altitude", o.altitude_deploy_m);
    put("speed", o.speed_deploy_m_s);
    put("mach", o.mach_deploy);
    put("qbar", o.qbar_deploy_pa);
    put("t_maxq", o.t_maxq_s);
    put("qbar_max", o.qbar_max_pa);
    put("t_subsonic", o.t_subsonic_s);
    write!(l, " steps={} # {label}", s.steps).unwrap();
    l
}

fn current(header: &str) -> String {
    let v = Vehicle::paper();
    let cases = samples(&v);
    let list: Vec<Sample> = cases.iter().map(|c| c.1).collect();
    // the scheme and step of the code that wrote the first file: the legacy scheme at 0.05 s
    let mut opts = BatchOptions::for_scheme(Scheme::Legacy);
    opts.simulation.dt_s = LEGACY_DT_S;
    opts.simulation.history_every = HISTORY_EVERY;
    // only the nominal run (index 0) records its history
    let out = run_batch(&v, &list, &[true], &opts);
    let mut text = format!("{header}\n");
    for (i, (o, (label, _))) in out.iter().zip(&cases).enumerate() {
        text.push_str(&line(i, label, o));
        text.push('\n');
    }
    let h = &out[0].sim.history;
    assert!(h.t.len() > 10, "the nominal run records a history");
    for (k, (t, y)) in h.t.iter().zip(&h.y).enumerate() {
        let ys: Vec<String> = y.iter().map(|x| hex(*x)).collect();
        writeln!(text, "h{k:04} t={} y={}", hex(*t), ys.join(",")).unwrap();
    }
    text
}

/// The header line of this version's file.
const HEADER: &str = "# outcomes of tests/regression_outcomes.rs, written by reentry-mc 0.4.0 (REGENERATE_OUTCOMES=1 \
                      cargo test --release -p reentry_core --test regression_outcomes): compared bit for bit";

#[test]
fn outcomes_are_bit_for_bit_those_of_this_version() {
    let got = current(HEADER);
    if std::env::var("REGENERATE_OUTCOMES").as_deref() == Ok("1") {
        std::fs::write(THIS_VERSION, &got).unwrap();
        eprintln!("wrote {THIS_VERSION}");
        return;
    }
    let want = std::fs::read_to_string(THIS_VERSION).expect("the committed data file");
    let (g, w): (Vec<&str>, Vec<&str>) = (got.lines().collect(), want.lines().collect());
    let mut bad = Vec::new();
    for (k, (a, b)) in g.iter().zip(&w).enumerate() {
        if a != b {
            bad.push(format!("line {}:\n  got  {a}\n  want {b}", k + 1));
        }
    }
    if g.len() != w.len() {
        bad.push(format!("{} lines, want {}", g.len(), w.len()));
    }
    assert!(
        bad.is_empty(),
        "{} differences:\n{}",
        bad.len(),
        bad.iter().take(10).cloned().collect::<Vec<_>>().join("\n")
    );
}

/// A line's words: its label part (status, steps, the sample's label) and its hex fields.
fn fields(line: &str) -> (Vec<String>, Vec<(String, f64)>) {
    let body = line.split(" # ").next().unwrap_or(line);
    let mut text = vec![line.split(" # ").nth(1).unwrap_or("").to_string()];
    let mut values = Vec::new();
    for word in body.split([' ', ',']) {
        match word.split_once('=') {
            Some(("steps", n)) => text.push(format!("steps={n}")),
            Some((k, hex)) if hex.len() == 16 => {
                values.push((k.to_string(), f64::from_bits(u64::from_str_radix(hex, 16).unwrap())))
            }
            Some((k, hex)) => {
                // the history's y=a,b,...: its first value carries the key
                values.push((k.to_string(), f64::from_bits(u64::from_str_radix(hex, 16).unwrap())))
            }
            None if word.len() == 16 && word.chars().all(|c| c.is_ascii_hexdigit()) => {
                values.push(("y".into(), f64::from_bits(u64::from_str_radix(word, 16).unwrap())))
            }
            None => text.push(word.to_string()),
        }
    }
    (text, values)
}

/// |a - b| / max(|a|, |b|): 0 where equal (NaN equal to NaN), infinite where one is NaN.
fn relative(a: f64, b: f64) -> f64 {
    if a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()) || a == b {
        0.0
    } else if a.is_nan() || b.is_nan() {
        f64::INFINITY
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

#[test]
fn outcomes_agree_with_those_before_the_restructure_within_the_measured_tolerance() {
    let got = current(HEADER);
    let want = std::fs::read_to_string(BEFORE).expect("the committed baseline data file");
    let (g, w): (Vec<&str>, Vec<&str>) = (got.lines().skip(1).collect(), want.lines().skip(1).collect());
    assert_eq!(g.len(), w.len(), "the same samples and history steps");
    let (mut worst, mut at, mut differ) = (0.0f64, String::new(), 0usize);
    for (a, b) in g.iter().zip(&w) {
        let ((ta, va), (tb, vb)) = (fields(a), fields(b));
        assert_eq!(ta, tb, "the same status, steps and label:\n  got  {a}\n  want {b}");
        assert_eq!(va.len(), vb.len());
        for ((k, x), (_, y)) in va.iter().zip(&vb) {
            let d = relative(*x, *y);
            differ += usize::from(d > 0.0);
            if d > worst {
                worst = d;
                at = format!("{k} of: {}", &a[..a.len().min(40)]);
            }
        }
    }
    println!(
        "largest relative difference from the file before the restructure: {worst:.2e} ({at}); {differ} fields differ"
    );
    assert!(worst <= BEFORE_TOLERANCE, "{worst:.2e} at {at}");
    assert!(differ > 0, "the core's elementary functions changed the last bits");
}

#[test]
fn baselines_cover_every_path() {
    for path in [BEFORE, THIS_VERSION] {
        let want = std::fs::read_to_string(path).expect("the committed data file");
        for status in ["ok", "euler_singularity", "invalid_input"] {
            assert!(
                want.lines().any(|l| l.split(' ').nth(1) == Some(status)),
                "no sample of {path} ends with {status}"
            );
        }
        assert!(want.lines().filter(|l| l.starts_with('h')).count() > 10);
    }
}
