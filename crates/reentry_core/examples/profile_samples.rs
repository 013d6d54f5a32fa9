//! Run the 64 dispersed samples of `benches/data/dispersed_samples.csv` on one thread
//! and print the time per sample, end to end and by stage (the minimum over repeats, which
//! other load on the machine can only lengthen):
//! `cargo run --release --example profile_samples [repeats]`. Also a small driver for
//! `valgrind --tool=callgrind` (PROFILE_E2E_ONLY=1: end to end only; PROFILE_STAGE=trajectory
//! or timeline: that stage only). PROFILE_THREADS=K: the batch on one thread and on two,
//! alternating, on the samples repeated K times (the core's own 1 -> 2 thread ratio, no
//! Python around it; PROFILE_THREADS_ONLY=N runs both passes on N threads).
use reentry_core::aero::moments::MomentModel;
use reentry_core::batch::{run_batch, run_sample, BatchOptions, Sample};
use reentry_core::dynamics::{simulate, AeroTimeline};
use reentry_core::scheme::Scheme;
use reentry_core::trajectory::Trajectory;
use reentry_core::Vehicle;
use std::hint::black_box;
use std::time::Instant;

fn samples() -> Vec<Sample> {
    let text = include_str!("../benches/data/dispersed_samples.csv");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let cols: Vec<Vec<f64>> = (0..header.len()).map(|j| rows.iter().map(|r| r[j]).collect()).collect();
    let mut refs: Vec<(&str, &[f64])> = header.iter().zip(&cols).map(|(h, c)| (*h, c.as_slice())).collect();
    // the file predates the wind's parameters (calm: the 7-state model has no wind)
    let calm = vec![0.0; rows.len()];
    for name in ["wind_scale", "wind_direction_rad"] {
        if !header.contains(&name) {
            refs.push((name, calm.as_slice()));
        }
    }
    Sample::from_columns(&refs).unwrap()
}

/// The minimum over `reps` passes of the per-sample time of `f` over the samples, ms.
fn min_ms(reps: usize, n: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            1e3 * t.elapsed().as_secs_f64() / n as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let reps: usize = std::env::args().nth(1).map_or(5, |a| a.parse().unwrap());
    let scheme = std::env::var("PROFILE_SCHEME").map_or(Scheme::default(), |s| Scheme::from_name(&s).unwrap());
    let v = Vehicle::paper();
    let s = samples();
    // the vehicle's own steps under the default scheme, 0.1.0's under legacy (as a run without --dt)
    let opts = BatchOptions::new(&v, scheme, None, None, 1).unwrap();
    let n = s.len();
    let trajs: Vec<Trajectory> = s
        .iter()
        .map(|x| Trajectory::integrate(&v, &x.trajectory_params(&v, &opts)).unwrap())
        .collect();
    let timeline = |x: &Sample, tr: &Trajectory| {
        let inp = x.simulation_inputs(&v);
        let m = MomentModel::new(&v.aero, inp.x_cg_m, inp.aero);
        AeroTimeline::with_sums(&v.aero, &m.stations, tr, opts.simulation.node_sums)
            .interpolated(opts.simulation.interpolation)
    };
    if let Some(stage) = std::env::var_os("PROFILE_STAGE") {
        for _ in 0..reps {
            for (x, tr) in s.iter().zip(&trajs) {
                if stage == "trajectory" {
                    black_box(Trajectory::integrate(&v, &x.trajectory_params(&v, &opts)).unwrap());
                } else {
                    black_box(timeline(x, tr));
                }
            }
        }
        return;
    }
    if let Some(copies) = std::env::var_os("PROFILE_THREADS") {
        // the batch on one thread and on two, alternating, on the samples repeated `copies` times
        let copies: usize = copies.to_str().and_then(|c| c.parse().ok()).unwrap_or(32);
        let many: Vec<Sample> = (0..copies).flat_map(|_| s.iter().cloned()).collect();
        let only: Option<usize> = std::env::var("PROFILE_THREADS_ONLY").ok().and_then(|k| k.parse().ok());
        let pools: Vec<_> = [1, 2]
            .iter()
            .map(|&k| only.unwrap_or(k))
            .collect::<Vec<_>>()
            .iter()
            .map(|&k| rayon::ThreadPoolBuilder::new().num_threads(k).build().unwrap())
            .collect();
        let mut best = [f64::INFINITY; 2];
        for _ in 0..reps {
            for (b, pool) in best.iter_mut().zip(&pools) {
                *b = b.min(min_ms(1, many.len(), || {
                    drop(black_box(pool.install(|| run_batch(&v, &many, &[], &opts))))
                }));
            }
        }
        println!(
            "{} samples: one thread {:.4} ms/sample, two {:.4} ms/sample, ratio {:.3}x",
            many.len(),
            best[0],
            best[1],
            best[0] / best[1]
        );
        return;
    }
    if std::env::var_os("PROFILE_BATCH_ONLY").is_some() {
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let batch = min_ms(reps, n, || {
            drop(black_box(one.install(|| run_batch(&v, &s, &[], &opts))))
        });
        println!("by pairs {batch:.4} ms/sample");
        return;
    }
    let mut steps = 0;
    let e2e = min_ms(reps, n, || {
        steps = 0;
        for x in &s {
            steps += black_box(run_sample(&v, None, x, &opts, false)).sim.steps;
        }
    });
    if std::env::var_os("PROFILE_E2E_ONLY").is_some() {
        println!("end to end {e2e:.4} ms/sample");
        return;
    }
    // the batch runner on one thread: samples 2k and 2k + 1 as a pair (`run_sample_pair`)
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let batch = min_ms(reps, n, || {
        drop(black_box(one.install(|| run_batch(&v, &s, &[], &opts))))
    });
    let traj = min_ms(reps, n, || {
        s.iter().for_each(|x| {
            drop(black_box(
                Trajectory::integrate(&v, &x.trajectory_params(&v, &opts)).unwrap(),
            ))
        })
    });
    let tl = min_ms(reps, n, || {
        s.iter()
            .zip(&trajs)
            .for_each(|(x, tr)| drop(black_box(timeline(x, tr))))
    });
    let sim = min_ms(reps, n, || {
        s.iter()
            .zip(&trajs)
            .for_each(|(x, tr)| drop(black_box(simulate(&v, tr, &x.simulation_inputs(&v), &opts.simulation))))
    });
    println!(
        "{} scheme: end to end {e2e:.4} ms/sample ({} RK4 steps/sample), by pairs (run_batch, one thread) {batch:.4} ms ({:.2}x); trajectory {traj:.4} ms, timeline {tl:.4} ms, RK4 (simulate - timeline) {:.4} ms",
        scheme.name(),
        steps / n,
        e2e / batch,
        sim - tl
    );
}
