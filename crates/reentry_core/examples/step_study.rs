//! Step-schedule experiments (development tool): `step_study SAMPLES.csv REF CONFIG...`,
//! each config `dt=0.1,tdt=0.2,pre=0.01x4,post=0.3x2`.
use reentry_core::batch::{run_batch, BatchOptions, Sample};
use reentry_core::dynamics::{DescentSteps, NodeSums, Status, StepSchedule};
use reentry_core::scheme::Scheme;
use reentry_core::tables::{Interpolation, Lookup};
use reentry_core::trig::Trig;
use reentry_core::Vehicle;

fn samples(path: &str) -> Vec<Sample> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let cols: Vec<Vec<f64>> = (0..header.len()).map(|j| rows.iter().map(|r| r[j]).collect()).collect();
    let refs: Vec<(&str, &[f64])> = header.iter().zip(&cols).map(|(h, c)| (*h, c.as_slice())).collect();
    Sample::from_columns(&refs).unwrap()
}

/// Options from `key=value,...`: scheme (scheduled|legacy, first), dt, tdt (node spacing),
/// entry=FRACTIONxMULT, trig (libm|kernel; platform: the former name of libm), lookup (source|uniform: the stage's and the
/// trajectory's tables), interp (linear|cubic: the flight condition between nodes),
/// descent=R (long steps in the descent below |r| = R deg/s; 0: none). A configuration
/// starts from the scheme's defaults, without the paper vehicle's `[integration]`.
/// STEP_STUDY_DUMP=FILE writes every sample's errors and reference rates (CSV).
fn options(cfg: &str) -> BatchOptions {
    let mut o = BatchOptions::default();
    for kv in cfg.split(',') {
        let (k, v) = kv.split_once('=').unwrap();
        match k {
            "scheme" => o = BatchOptions::for_scheme(Scheme::from_name(v).unwrap()),
            "dt" => o.simulation.dt_s = v.parse().unwrap(),
            "tdt" => o.trajectory_dt_s = v.parse().unwrap(),
            "entry" => {
                let (f, m) = v.split_once('x').unwrap();
                o.simulation.schedule = StepSchedule::Entry {
                    qbar_fraction: f.parse().unwrap(),
                    multiplier: m.parse().unwrap(),
                };
            }
            "uniform" => o.simulation.schedule = StepSchedule::Uniform,
            // descent=R: long steps in the descent below |r| = R deg/s (0: none)
            "descent" => {
                let r: f64 = v.parse().unwrap();
                o.simulation.descent = (r > 0.0).then(|| DescentSteps {
                    below_r_rad_s: r.to_radians(),
                });
            }
            "sums" => {
                o.simulation.node_sums = match v {
                    "station" => NodeSums::PerStation,
                    "diameter" => NodeSums::ByDiameter,
                    _ => NodeSums::Tabulated,
                }
            }
            "atm" => {
                o.atmosphere = if v == "closed" {
                    reentry_core::atmosphere::Evaluation::ClosedForm
                } else {
                    reentry_core::atmosphere::Evaluation::Tabulated
                }
            }
            "trig" => {
                o.simulation.trig = if v == "libm" || v == "platform" {
                    Trig::Libm
                } else {
                    Trig::Kernel
                }
            }
            "lookup" => {
                let l = if v == "source" { Lookup::Source } else { Lookup::Uniform };
                (o.simulation.lookup, o.trajectory_lookup) = (l, l);
            }
            "interp" => {
                o.simulation.interpolation = if v == "linear" {
                    Interpolation::Linear
                } else {
                    Interpolation::Cubic
                }
            }
            _ => panic!("{k}"),
        }
    }
    o
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let v = Vehicle::paper();
    let s = samples(&args[1]);
    let run = |cfg: &str| {
        let o = options(cfg);
        let t = std::time::Instant::now();
        let out = run_batch(&v, &s, &[], &o);
        (out, t.elapsed().as_secs_f64())
    };
    let (reference, tr) = run(&args[2]);
    println!(
        "reference {} ({tr:.2} s, {} ok)",
        args[2],
        reference.iter().filter(|o| o.sim.status == Status::Ok).count()
    );
    let mut dump = std::env::var_os("STEP_STUDY_DUMP").map(|p| std::fs::File::create(p).unwrap());
    if let Some(f) = dump.as_mut() {
        use std::io::Write;
        writeln!(f, "config,sample,steps,err_p_dps,err_q_dps,err_r_dps,err_t_s,ref_p_end_dps,ref_q_end_dps,ref_r_end_dps,ref_r_peak_dps").unwrap();
    }
    for (c, cfg) in args[3..].iter().enumerate() {
        let (out, t) = run(cfg);
        let mut emax = [0.0f64; 4];
        let mut worst = [0usize; 4];
        let mut over = 0;
        let mut steps = 0.0;
        let mut status_diff = 0;
        for (i, (a, b)) in out.iter().zip(&reference).enumerate() {
            steps += a.sim.steps as f64;
            if a.sim.status != b.sim.status {
                status_diff += 1;
                continue;
            }
            if a.sim.status != Status::Ok {
                continue;
            }
            let e = [
                (a.sim.y_end[0] - b.sim.y_end[0]).abs().to_degrees(),
                (a.sim.y_end[1] - b.sim.y_end[1]).abs().to_degrees(),
                (a.sim.y_end[2] - b.sim.y_end[2]).abs().to_degrees(),
                (a.sim.t_end_s - b.sim.t_end_s).abs(),
            ];
            if let Some(f) = dump.as_mut() {
                use std::io::Write;
                let d = |x: f64| x.to_degrees();
                writeln!(
                    f,
                    "{c},{i},{},{},{},{},{},{},{},{},{}",
                    a.sim.steps,
                    e[0],
                    e[1],
                    e[2],
                    e[3],
                    d(b.sim.y_end[0]),
                    d(b.sim.y_end[1]),
                    d(b.sim.y_end[2]),
                    d(b.sim.r_peak_rad_s)
                )
                .unwrap();
            }
            if e[..3].iter().any(|&x| x > 0.01) {
                over += 1;
            }
            for j in 0..4 {
                if e[j] > emax[j] {
                    emax[j] = e[j];
                    worst[j] = i;
                }
            }
        }
        println!(
            "{cfg:40} {t:6.2} s  steps {:7.1}  max |err| p {:.2e} q {:.2e} r {:.2e} dps, t {:.2e} s  (worst {:?})  >0.01: {over}  status diff {status_diff}",
            steps / s.len() as f64,
            emax[0],
            emax[1],
            emax[2],
            emax[3],
            worst
        );
    }
}
