//! Run the paper's nominal sample, at the vehicle's own steps, with the coupled 6-DOF model and the 7-state model on
//! one thread, interleaved pass by pass, and print the time per sample of each (the minimum
//! over repeats, which other load on the machine can only lengthen) and their ratio:
//! `cargo run --release --example profile_six_dof [repeats]` (PROFILE_SCHEME=legacy for the
//! legacy scheme; PROFILE_MODEL=6dof or 7state runs only that model, a driver for `perf record` or
//! `perf stat`).
use reentry_core::batch::{run_sample_model, BatchOptions, Model, Sample};
use reentry_core::scheme::Scheme;
use reentry_core::wind::WindProfile;
use reentry_core::Vehicle;
use std::hint::black_box;
use std::time::Instant;

/// Samples per timed pass.
const PASS: usize = 20;

fn main() {
    let reps: usize = std::env::args().nth(1).map_or(5, |a| a.parse().unwrap());
    let scheme = std::env::var("PROFILE_SCHEME").map_or(Scheme::default(), |s| Scheme::from_name(&s).unwrap());
    let only = std::env::var("PROFILE_MODEL").ok();
    let v = Vehicle::paper();
    let s = Sample::nominal(&v);
    // the vehicle's own steps ([integration] in its file), as the default run uses them
    let opts = BatchOptions::new(&v, scheme, None, None, 1).unwrap();
    let calm = WindProfile::calm();
    let pass = |model: Model| {
        let t = Instant::now();
        for _ in 0..PASS {
            black_box(run_sample_model(&v, None, black_box(&s), &opts, false, model, &calm));
        }
        1e3 * t.elapsed().as_secs_f64() / PASS as f64
    };
    if let Some((name, model)) = match only.as_deref() {
        Some("6dof") => Some(("6dof", Model::SixDof)),
        Some("7state") => Some(("7state", Model::SevenState)),
        _ => None,
    } {
        let best = (0..reps).map(|_| pass(model)).fold(f64::INFINITY, f64::min);
        println!("{name} {best:.3} ms/sample");
        return;
    }
    // the two models interleaved pass by pass, so that other load hits both alike
    let (mut a, mut b) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..reps {
        a = a.min(pass(Model::SevenState));
        b = b.min(pass(Model::SixDof));
    }
    println!(
        "scheme {}: 7state {a:.3} ms/sample, 6dof {b:.3} ms/sample, ratio {:.2}",
        scheme.name(),
        b / a
    );
}
