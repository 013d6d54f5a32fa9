//! Print the nominal case's timeline: `cargo run --release --example nominal`.
use reentry_core::batch::{run_sample, BatchOptions, Sample};
use reentry_core::dynamics::SimulationOptions;
use reentry_core::Vehicle;

fn main() {
    let v = Vehicle::paper();
    let opts = BatchOptions {
        simulation: SimulationOptions {
            history_every: 50,
            ..Default::default()
        },
        ..Default::default()
    };
    let s = Sample::nominal(&v);
    let o = run_sample(&v, None, &s, &opts, true);
    println!(
        "status {:?} t_deploy {:.2} s, h {:.0} m, V {:.1} m/s, M {:.3}, qbar {:.0} Pa",
        o.sim.status, o.sim.t_end_s, o.altitude_deploy_m, o.speed_deploy_m_s, o.mach_deploy, o.qbar_deploy_pa
    );
    let d = |x: f64| x.to_degrees();
    println!(
        "deploy p {:.2} q {:.2} r {:.2} deg/s, theta {:.2} deg",
        d(o.sim.y_end[0]),
        d(o.sim.y_end[1]),
        d(o.sim.y_end[2]),
        d(o.sim.y_end[4])
    );
    println!(
        "spin stop {:.1} s, maxq {:.0} Pa at {:.1} s, subsonic {:.1} s, r_peak {:.1} dps",
        o.sim.t_spin_stop_s,
        o.qbar_max_pa,
        o.t_maxq_s,
        o.t_subsonic_s,
        d(o.sim.r_peak_rad_s)
    );
    for (t, y) in o.sim.history.t.iter().zip(&o.sim.history.y) {
        if ((t - 517.5) as i64) % 5 == 0 {
            println!(
                "t {:7.1} p {:8.2} q {:8.2} r {:8.2} theta {:7.2}",
                t,
                d(y[0]),
                d(y[1]),
                d(y[2]),
                d(y[4])
            );
        }
    }
}
