//! Bit-for-bit regression of the Monte Carlo outcomes across the layer restructuring.
//!
//! `batch::run_batch` runs a fixed list of deterministic, varied samples of the paper
//! vehicle; every output field (status, t_end, y_end[7], the summary fields, the state
//! of the trajectory at the end, t_maxq, qbar_max, t_subsonic, steps) is compared by
//! `f64::to_bits` with `tests/data/outcomes_before_restructure.txt`, one line per sample
//! in hex bits, plus the nominal run's history (every 20th step).
//!
//! The data file was written by the code BEFORE the restructuring (commit "Regression
//! baseline ..."), with
//!
//!     REGENERATE_OUTCOMES=1 cargo test --release -p reentry_core --test regression_outcomes
//!
//! Only that pre-restructure code may regenerate it: regenerating it with later code
//! would turn the proof that the results did not move into a tautology.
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

const DATA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/outcomes_before_restructure.txt"
);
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

fn current() -> String {
    let v = Vehicle::paper();
    let cases = samples(&v);
    let list: Vec<Sample> = cases.iter().map(|c| c.1).collect();
    // the scheme and step of the code that wrote the file: the legacy scheme at 0.05 s
    let mut opts = BatchOptions::for_scheme(Scheme::Legacy);
    opts.simulation.dt_s = LEGACY_DT_S;
    opts.simulation.history_every = HISTORY_EVERY;
    // only the nominal run (index 0) records its history
    let out = run_batch(&v, &list, &[true], &opts);
    let mut text = String::from("# outcomes of tests/regression_outcomes.rs, written by the code before the layer restructuring; do not regenerate\n");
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

#[test]
fn outcomes_are_bit_for_bit_those_before_the_restructure() {
    let got = current();
    if std::env::var("REGENERATE_OUTCOMES").as_deref() == Ok("1") {
        std::fs::create_dir_all(std::path::Path::new(DATA).parent().unwrap()).unwrap();
        std::fs::write(DATA, &got).unwrap();
        eprintln!("wrote {DATA}");
        return;
    }
    let want = std::fs::read_to_string(DATA).expect("the committed baseline data file");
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

#[test]
fn baseline_covers_every_path() {
    let want = std::fs::read_to_string(DATA).expect("the committed baseline data file");
    for status in ["ok", "euler_singularity", "invalid_input"] {
        assert!(
            want.lines().any(|l| l.split(' ').nth(1) == Some(status)),
            "no sample ends with {status}"
        );
    }
    assert!(want.lines().filter(|l| l.starts_with('h')).count() > 10);
}
