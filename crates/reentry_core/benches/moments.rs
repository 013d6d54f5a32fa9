//! Speed of the hot paths: `cargo bench -p reentry_core --bench moments`.
//!
//! - `moments/direct_subsonic`: Eq. (11) with the Eq. (2)/(3) station quadratures done
//!   from the tables at one subsonic state (what `MomentModel::moments` costs);
//! - `moments/timeline_subsonic`: the integrator's stage evaluation, with the
//!   flight-condition parts precomputed per trajectory node (`MomentModel::moments_at`);
//! - `nominal_run`: one full nominal run, 91 km to deployment, at the default step
//!   (trajectory + timeline + RK4);
//! - `sample/7state` and `sample/6dof`: one nominal sample of each model, entry to
//!   deployment (the 6-DOF model's target: at most 2x the 7-state cost);
//! - `dispersed_sample/scheduled` and `dispersed_sample/legacy_0.05`: one dispersed
//!   sample end to end in the core (validation, its own trajectory, timeline, RK4 to
//!   deployment, outcome), default scheme and 0.1.0's numerics (the legacy scheme);
//! - `math/*`: the core's elementary functions (`reentry_core::math`, the `libm` crate)
//!   against the C library's (`f64::sin`, ...), 1024 arguments of a run's range per
//!   iteration: what the same bits on every CPU cost per call.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use reentry_core::aero::moments::MomentModel;
use reentry_core::aero::FlightCondition;
use reentry_core::batch::{run_sample, run_sample_model, run_sample_pair, BatchOptions, Model, Sample};
use reentry_core::dynamics::timeline::AeroTimeline;
use reentry_core::dynamics::SimulationInputs;
use reentry_core::scheme::Scheme;
use reentry_core::trajectory::{Trajectory, TrajectoryParams};
use reentry_core::wind::WindProfile;
use reentry_core::Vehicle;
use std::hint::black_box;

fn moments(c: &mut Criterion) {
    let v = Vehicle::paper();
    let inp = SimulationInputs::nominal(&v);
    let m = MomentModel::new(&v.aero, inp.x_cg_m, inp.aero);
    let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
    let tl = AeroTimeline::new(&v.aero, &m.stations, &traj);
    let t = 600.03; // subsonic, flat spin under way
    let cond: FlightCondition = traj.condition(t);
    assert!(cond.mach < 1.0);
    let mut g = c.benchmark_group("moments");
    g.bench_function("direct_subsonic", |b| {
        b.iter(|| m.moments(black_box(&cond), black_box(1.55), 0.01, 0.02, black_box(1.0), 0.3))
    });
    g.bench_function("timeline_subsonic", |b| {
        b.iter(|| m.moments_at(&tl, black_box(t), black_box(1.55), 0.01, 0.02, black_box(1.0), 0.3))
    });
    g.finish();
    println!("stations per evaluation: {}", m.stations.len());
}

fn nominal_run(c: &mut Criterion) {
    let v = Vehicle::paper();
    let s = Sample::nominal(&v);
    let opts = BatchOptions::default();
    let mut g = c.benchmark_group("run");
    g.sample_size(20);
    g.bench_function("nominal_run_default_step", |b| {
        b.iter(|| run_sample(&v, None, black_box(&s), &opts, false))
    });
    // its parts: the trajectory, and the per-node precomputation of the moments
    let tp = TrajectoryParams::nominal(&v);
    g.bench_function("trajectory_only", |b| {
        b.iter(|| Trajectory::integrate(&v, black_box(&tp)).unwrap())
    });
    let traj = Trajectory::integrate(&v, &tp).unwrap();
    let inp = SimulationInputs::nominal(&v);
    let m = MomentModel::new(&v.aero, inp.x_cg_m, inp.aero);
    g.bench_function("timeline_only", |b| {
        b.iter(|| AeroTimeline::new(&v.aero, black_box(&m.stations), &traj))
    });
    g.finish();
}

/// One sample of the coupled 6-DOF model next to one 7-state sample (the 6-DOF target:
/// at most 2x): the same nominal sample through `run_sample_model`, entry to deployment,
/// on the vehicle's own steps (the default run's: 0.08 s for the paper vehicle).
fn six_dof_sample(c: &mut Criterion) {
    let v = Vehicle::paper();
    let s = Sample::nominal(&v);
    let opts = BatchOptions::new(&v, Scheme::Scheduled, None, None, 1).unwrap();
    let calm = WindProfile::calm();
    let mut g = c.benchmark_group("sample");
    g.sample_size(20);
    g.bench_function("7state", |b| {
        b.iter(|| run_sample_model(&v, None, black_box(&s), &opts, false, Model::SevenState, &calm))
    });
    g.bench_function("6dof", |b| {
        b.iter(|| run_sample_model(&v, None, black_box(&s), &opts, false, Model::SixDof, &calm))
    });
    g.finish();
}

/// A dispersed sample: off-nominal trajectory inputs (its own trajectory, no sharing),
/// c.g. offsets, damping and side-force scale, typical of the default dispersions.
fn dispersed(v: &Vehicle) -> Sample {
    let mut s = Sample::nominal(v);
    s.mass_scale = 1.02;
    s.drag_scale = 0.97;
    s.density_scale = 1.05;
    s.flight_path_rad -= 0.01;
    s.cg_dx_m = 0.01;
    s.aero.cg_dy_m = 0.002;
    s.aero.cg_dz_m = -0.003;
    s.aero.cs_scale = 1.1;
    s.aero.separation_side = -1.0;
    s
}

fn dispersed_sample(c: &mut Criterion) {
    let v = Vehicle::paper();
    let s = dispersed(&v);
    // each scheme on its default steps for this vehicle (the scheduled scheme: the vehicle's [integration] steps)
    let scheduled = BatchOptions::new(&v, Scheme::Scheduled, None, None, 1).unwrap();
    let legacy = BatchOptions::new(&v, Scheme::Legacy, None, None, 1).unwrap();
    for o in [&scheduled, &legacy] {
        let out = run_sample(&v, None, &s, o, false);
        assert_eq!(
            out.sim.status,
            reentry_core::dynamics::Status::Ok,
            "{}",
            out.sim.status_detail
        );
    }
    let mut g = c.benchmark_group("dispersed_sample");
    g.sample_size(30);
    g.throughput(Throughput::Elements(1));
    g.bench_function("scheduled", |b| {
        b.iter(|| run_sample(&v, None, black_box(&s), &scheduled, false))
    });
    g.bench_function("legacy_0.05", |b| {
        b.iter(|| run_sample(&v, None, black_box(&s), &legacy, false))
    });
    // two samples as the batch runner flies them (run_batch: samples 2k, 2k + 1 as a pair);
    // the throughput line gives samples/s to compare with "scheduled" above
    let mut s2 = s;
    s2.aero.separation_side = 1.0;
    s2.density_scale = 0.97;
    g.throughput(Throughput::Elements(2));
    g.bench_function("scheduled_pair", |b| {
        b.iter(|| run_sample_pair(&v, None, [black_box(&s), black_box(&s2)], &scheduled, [false, false]))
    });
    g.finish();
}

/// 1024 arguments in [lo, hi) (a fixed xorshift stream).
fn arguments(lo: f64, hi: f64) -> Vec<f64> {
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    (0..1024)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            lo + (hi - lo) * ((s >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect()
}

// the C library's functions are the comparison here
#[allow(clippy::disallowed_methods)]
fn elementary_functions(c: &mut Criterion) {
    use reentry_core::math;
    let mut g = c.benchmark_group("math");
    g.throughput(Throughput::Elements(1024));
    let angles = arguments(-60.0, 60.0);
    let positive = arguments(1e-3, 1e5);
    let exponents = arguments(-30.0, 5.0);
    macro_rules! pair {
        ($name:literal, $xs:expr, $ours:expr, $theirs:expr) => {
            g.bench_function(concat!($name, "/libm"), |b| {
                b.iter(|| $xs.iter().map(|&x| $ours(black_box(x))).sum::<f64>())
            });
            g.bench_function(concat!($name, "/c_library"), |b| {
                b.iter(|| $xs.iter().map(|&x| $theirs(black_box(x))).sum::<f64>())
            });
        };
    }
    pair!(
        "sin_cos",
        angles,
        |x| {
            let (s, c) = math::sin_cos(x);
            s + c
        },
        |x: f64| {
            let (s, c) = x.sin_cos();
            s + c
        }
    );
    pair!("exp", exponents, math::exp, f64::exp);
    pair!("ln", positive, math::ln, f64::ln);
    pair!("log10", positive, math::log10, f64::log10);
    pair!("powf", positive, |x| math::powf(x, 0.7), |x: f64| x.powf(0.7));
    pair!("atan2", angles, |x| math::atan2(x, 1.5), |x: f64| x.atan2(1.5));
    g.finish();
}

criterion_group!(
    benches,
    moments,
    nominal_run,
    six_dof_sample,
    dispersed_sample,
    elementary_functions
);
criterion_main!(benches);
