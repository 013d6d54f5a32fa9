//! Trajectories that several samples of a batch fly, integrated once and shared.
//!
//! A sample's point-mass trajectory depends only on its trajectory inputs
//! ([`TrajectoryParams`]: the mass, drag and density scales and the entry flight-path
//! angle; the rest is the vehicle's and the batch's). Samples whose inputs are equal fly
//! the same trajectory to the last bit, so it can be integrated once. A Saltelli (Sobol')
//! design is the case that matters: in each group of D + 2 rows (A, AB_1 .. AB_D, B), the
//! rows AB_j that take from B a parameter that is not a trajectory input have A's
//! trajectory inputs, so the paper vehicle's default design (15 parameters, 4 of them
//! trajectory inputs) has 6 distinct trajectories in each group of 17 rows. A random
//! design has none equal, and shares nothing. Each sample's outcome is the same bit for
//! bit whether its trajectory is shared or its own (the integration is deterministic in
//! its inputs), so the rows do not depend on what a chunk happens to hold.
//!
//! Several vehicles can share them too: vehicles whose configurations differ only in what
//! the attitude motion alone reads ([`same_trajectory`]: the c.g., the inertia, the roll
//! and yaw damping, the side force, the fairing and the roll device, the initial attitude
//! and rates, the parachute and the attitude's steps) fly the same trajectory for the same inputs, so a study's points
//! that differ in those (docs/studies.md) integrate each sample's trajectory once
//! (`batch::run_batches`).

use crate::config::{MassConfig, VehicleConfig};
use crate::error::Result;
use crate::trajectory::{Trajectory, TrajectoryParams};
use crate::trajectory_resample::vehicle_trajectory;
use crate::vehicle::Vehicle;
use rayon::prelude::*;
use std::collections::HashMap;

/// Whether vehicles `a` and `b` fly the same point-mass trajectory, to the last bit, for
/// the same [`TrajectoryParams`]: their configurations are equal but for the fields that
/// the trajectory does not read (see [`with_attitude_of`]). The trajectory
/// ([`vehicle_trajectory`]) reads the mass, the reference area (the geometry), C_N at 90
/// deg (the crossflow, cylinder and eta tables, the drag crisis and eta fade bands, a user
/// coefficient table), the entry and a trajectory file; the rest of what it depends on (the
/// step, the atmosphere's evaluation, the stop altitude that the deployment sets) is in
/// the parameters, which a lookup compares whole; the deployment must be equal too, since
/// its trigger sets where the trajectory stops. Conservative: a field not known to be
/// attitude-only must be equal (a NaN never is).
pub fn same_trajectory(a: &Vehicle, b: &Vehicle) -> bool {
    with_attitude_of(&b.config, &a.config) == a.config
}

/// A text that two vehicles share when [`same_trajectory`] holds for them: the
/// configuration's JSON with every attitude-only field set to the paper vehicle's (equal
/// numbers print alike; a -0 and a 0, equal for [`same_trajectory`], do not, so two such
/// vehicles only miss a chance to share). For grouping many vehicles in linear time; the
/// batch runner itself decides with [`same_trajectory`].
pub fn trajectory_fingerprint(v: &Vehicle) -> String {
    let masked = with_attitude_of(&v.config, &VehicleConfig::paper());
    serde_json::to_string(&masked).unwrap_or_default()
}

/// `c` with every field that only the attitude motion reads taken from `like`: the name,
/// the moments and products of inertia (not the mass), the c.g., the roll and yaw damping
/// derivatives, the side-force table and fade band, the fairing's and the roll device's
/// tables, whether the roll device is installed, the axial-force tables (C_D is k_D C_N(90),
/// no axial force), the initial attitude and rates, the parachute and the integration
/// steps (the trajectory's own step enters through its parameters).
fn with_attitude_of(c: &VehicleConfig, like: &VehicleConfig) -> VehicleConfig {
    let mut m = c.clone();
    m.name.clone_from(&like.name);
    m.mass = MassConfig {
        mass_kg: c.mass.mass_kg,
        ..like.mass.clone()
    };
    m.cg = like.cg.clone();
    let (a, l) = (&mut m.aero, &like.aero);
    a.clp = l.clp;
    a.cnr = l.cnr;
    a.side_force_table = l.side_force_table.clone();
    a.side_force_fade_mach = l.side_force_fade_mach;
    a.fairing_table = l.fairing_table.clone();
    a.roll_device = l.roll_device;
    a.roll_device_table = l.roll_device_table.clone();
    a.axial_force_nose_table = l.axial_force_nose_table.clone();
    a.axial_force_base_table = l.axial_force_base_table.clone();
    m.initial = like.initial.clone();
    m.parachute = like.parachute.clone();
    m.integration = like.integration.clone();
    m
}

/// The bits of the inputs that vary between the samples of a batch (the rest of
/// [`TrajectoryParams`] is the vehicle's and the batch's options); a lookup also compares
/// the whole parameter set.
type Key = [u64; 4];

fn key(p: &TrajectoryParams) -> Key {
    [
        p.mass_scale.to_bits(),
        p.drag_scale.to_bits(),
        p.density_scale.to_bits(),
        p.entry_flight_path_rad.to_bits(),
    ]
}

/// The trajectories of the parameter sets that occur more than once among a batch's
/// samples (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct SharedTrajectories {
    index: HashMap<Key, usize>,
    items: Vec<(TrajectoryParams, Trajectory)>,
}

impl SharedTrajectories {
    /// The trajectories of the parameter sets that occur at least twice in `params` (None:
    /// an invalid sample), integrated on the current rayon pool in the order of their first
    /// occurrence; a set whose integration fails is left out (each of its samples then
    /// meets the failure on its own).
    pub fn of_repeated(v: &Vehicle, params: &[Option<TrajectoryParams>]) -> Self {
        let mut seen: HashMap<Key, (usize, TrajectoryParams)> = HashMap::with_capacity(params.len());
        let mut repeated: Vec<TrajectoryParams> = Vec::new();
        for p in params.iter().flatten() {
            let e = seen.entry(key(p)).or_insert((0, *p));
            e.0 += 1;
            // a set counts when the whole of it is equal (the key holds only its varying part)
            if e.0 == 2 && e.1 == *p {
                repeated.push(*p);
            }
        }
        // two at a time, as the batch integrates its samples' own (their RK4 stages
        // interleaved: the same trajectories as one by one), unless they come from a file
        let integrate = |c: &[TrajectoryParams]| -> Vec<Result<Trajectory>> {
            match c {
                [a, b] if v.config.trajectory.is_none() => Trajectory::integrate_pair(v, [a, b]).into(),
                _ => c.iter().map(|p| vehicle_trajectory(v, p)).collect(),
            }
        };
        let items: Vec<(TrajectoryParams, Trajectory)> = repeated
            .par_chunks(2)
            .flat_map_iter(|c| c.iter().copied().zip(integrate(c)))
            .filter_map(|(p, t)| {
                t.ok().map(|mut t| {
                    t.shrink_to_fit();
                    (p, t)
                })
            })
            .collect();
        Self::from_items(items)
    }

    /// Holding one trajectory: `traj`, flown with `params`.
    pub fn one(params: TrajectoryParams, traj: Trajectory) -> Self {
        Self::from_items(vec![(params, traj)])
    }

    /// Holding the trajectory of `params` when it integrates ([`vehicle_trajectory`]).
    pub fn of(v: &Vehicle, params: &TrajectoryParams) -> Result<Self> {
        vehicle_trajectory(v, params).map(|t| Self::one(*params, t))
    }

    fn from_items(items: Vec<(TrajectoryParams, Trajectory)>) -> Self {
        let index = items.iter().enumerate().map(|(i, (p, _))| (key(p), i)).collect();
        SharedTrajectories { index, items }
    }

    /// The shared trajectory flown with exactly `params`, if there is one.
    pub fn get(&self, params: &TrajectoryParams) -> Option<&Trajectory> {
        let (p, t) = &self.items[*self.index.get(&key(params))?];
        (p == params).then_some(t)
    }

    /// Number of shared trajectories.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether none is shared.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{DeploymentConfig, IntegrationConfig, TableSource};

    fn params(v: &Vehicle, mass: f64, fpa_deg: f64) -> TrajectoryParams {
        let mut p = TrajectoryParams::nominal(v);
        p.mass_scale = mass;
        p.entry_flight_path_rad = fpa_deg.to_radians();
        p
    }

    #[test]
    fn only_repeated_sets_are_shared_and_each_equals_its_own_integration() {
        let v = Vehicle::paper();
        let (a, b, c) = (params(&v, 1.0, -80.0), params(&v, 1.02, -80.0), params(&v, 1.0, -82.0));
        // a three times, c twice (once among invalid samples), b once
        let list = [Some(a), Some(b), None, Some(c), Some(a), None, Some(c), Some(a)];
        let s = SharedTrajectories::of_repeated(&v, &list);
        assert_eq!(s.len(), 2);
        assert!(s.get(&b).is_none(), "a set that occurs once is not shared");
        for p in [a, c] {
            let shared = s.get(&p).expect("a repeated set is shared");
            let own = Trajectory::integrate(&v, &p).unwrap();
            assert_eq!(shared.len(), own.len());
            for (x, y) in shared
                .qbar_pa
                .iter()
                .chain(&shared.altitude_m)
                .zip(own.qbar_pa.iter().chain(&own.altitude_m))
            {
                assert_eq!(x.to_bits(), y.to_bits());
            }
        }
    }

    #[test]
    fn a_lookup_compares_the_whole_parameter_set() {
        // equal varying inputs but another step: not the shared trajectory
        let v = Vehicle::paper();
        let a = params(&v, 1.0, -80.0);
        let s = SharedTrajectories::of_repeated(&v, &[Some(a), Some(a)]);
        let mut other = a;
        other.dt_s *= 2.0;
        assert!(s.get(&a).is_some());
        assert!(s.get(&other).is_none());
        // nor are two sets with the same key but different steps counted as a repeat
        assert!(SharedTrajectories::of_repeated(&v, &[Some(a), Some(other)]).is_empty());
    }

    #[test]
    fn a_set_that_fails_to_integrate_is_left_out() {
        let v = Vehicle::paper();
        let mut bad = params(&v, 1.0, -80.0);
        bad.mass_scale = -1.0; // refused by the trajectory's validation
        assert!(SharedTrajectories::of_repeated(&v, &[Some(bad), Some(bad)]).is_empty());
    }

    /// The paper vehicle with `change` made to its configuration.
    fn changed(change: impl FnOnce(&mut VehicleConfig)) -> Vehicle {
        let mut c = VehicleConfig::paper();
        change(&mut c);
        Vehicle::new(c).expect("a valid vehicle")
    }

    fn bits(t: &Trajectory) -> Vec<u64> {
        [
            &t.t,
            &t.altitude_m,
            &t.speed_m_s,
            &t.flight_path_rad,
            &t.mach,
            &t.qbar_pa,
            &t.reynolds_per_m,
            &t.drag_coefficient,
        ]
        .iter()
        .flat_map(|c| c.iter().map(|x| x.to_bits()))
        .collect()
    }

    #[test]
    fn vehicles_that_differ_in_attitude_only_fields_fly_the_same_trajectory_bit_for_bit() {
        let a = Vehicle::paper();
        let p = params(&a, 1.01, -81.0);
        let own = bits(&Trajectory::integrate(&a, &p).unwrap());
        type Change = fn(&mut VehicleConfig);
        let changes: [(&str, Change); 14] = [
            ("name", |c| c.name = "another".into()),
            ("ix", |c| c.mass.ix_kg_m2 *= 1.3),
            ("iy", |c| c.mass.iy_kg_m2 *= 0.8),
            ("cg.x_m", |c| c.cg.x_m = Some(0.6)),
            ("cg.dy_m", |c| c.cg.dy_m = 0.004),
            ("clp", |c| c.aero.clp = -4.0),
            ("cnr", |c| c.aero.cnr = -1.0),
            ("side force", |c| {
                c.aero.side_force_table = TableSource::Builtin("cylinder_cs_vs_re_smooth".into())
            }),
            ("side force fade", |c| c.aero.side_force_fade_mach = [0.4, 0.5]),
            ("roll device", |c| c.aero.roll_device = true),
            ("fairing", |c| {
                c.aero.fairing_table = TableSource::inline(vec![0.0, 360.0], vec![0.0, 0.0])
            }),
            ("axial", |c| {
                c.aero.axial_force_nose_table = TableSource::inline(vec![0.0, 10.0], vec![0.5, 0.5])
            }),
            ("initial", |c| {
                c.initial.p_dps = 200.0;
                c.initial.theta_deg = 5.0;
            }),
            ("steps", |c| {
                c.integration = Some(IntegrationConfig {
                    dt_s: Some(0.01),
                    ..Default::default()
                })
            }),
        ];
        for (what, change) in changes {
            let b = changed(change);
            assert!(same_trajectory(&a, &b) && same_trajectory(&b, &a), "{what}");
            assert_eq!(trajectory_fingerprint(&a), trajectory_fingerprint(&b), "{what}");
            // the claim itself: the same trajectory for the same inputs
            assert!(bits(&Trajectory::integrate(&b, &p).unwrap()) == own, "{what}");
        }
    }

    #[test]
    fn vehicles_that_differ_in_what_the_trajectory_reads_do_not_share() {
        // the parameters a vehicle's sample gives: its entry, and the stop its trigger sets
        let params_of = |v: &Vehicle| TrajectoryParams {
            stop_altitude_m: v.deployment.trajectory_stop_altitude_m(),
            ..params(v, 1.0, -80.0)
        };
        let a = Vehicle::paper();
        let own = bits(&Trajectory::integrate(&a, &params_of(&a)).unwrap());
        type Change = fn(&mut VehicleConfig);
        let changes: [(&str, Change); 6] = [
            ("mass", |c| c.mass.mass_kg *= 1.1),
            ("geometry", |c| {
                if let Some(crate::geometry::SegmentConfig::Cylinder { length_m, .. }) = c.geometry.segments.last_mut()
                {
                    *length_m *= 1.05;
                }
            }),
            ("entry", |c| c.entry.speed_m_s += 10.0),
            ("crossflow drag", |c| {
                c.aero.crossflow_drag_table = TableSource::inline(vec![0.0, 10.0], vec![1.1, 1.1])
            }),
            ("drag crisis fade", |c| c.aero.drag_crisis_fade_mach = [0.3, 0.5]),
            // the trigger sets where the trajectory stops
            ("deployment", |c| {
                c.deployment = Some(DeploymentConfig {
                    altitude_m: Some(6000.0),
                    ..Default::default()
                })
            }),
        ];
        for (what, change) in changes {
            let b = changed(change);
            assert!(!same_trajectory(&a, &b) && !same_trajectory(&b, &a), "{what}");
            assert_ne!(trajectory_fingerprint(&a), trajectory_fingerprint(&b), "{what}");
            // and each of them does change the trajectory (with the parameters b gives):
            // none is refused for nothing
            assert!(
                bits(&Trajectory::integrate(&b, &params(&b, 1.0, -80.0)).unwrap()) != own,
                "{what}"
            );
        }
        // NaN is equal to nothing: never shared
        let mut c = VehicleConfig::paper();
        c.aero.side_force_fade_mach = [f64::NAN, 1.0];
        let nan = Vehicle {
            config: c,
            ..Vehicle::paper()
        };
        assert!(!same_trajectory(&nan, &nan));
    }
}
