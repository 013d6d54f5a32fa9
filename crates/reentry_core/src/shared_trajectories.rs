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

use crate::error::Result;
use crate::trajectory::{Trajectory, TrajectoryParams};
use crate::trajectory_resample::vehicle_trajectory;
use crate::vehicle::Vehicle;
use rayon::prelude::*;
use std::collections::HashMap;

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
}
