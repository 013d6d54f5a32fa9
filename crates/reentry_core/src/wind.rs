//! Wind profiles for the 6-DOF model: the horizontal velocity of the air,
//! east and north components, against geometric altitude.
//!
//! A profile is a table `altitude_m, wind_east_m_s, wind_north_m_s` (strictly increasing
//! altitudes), linear between rows and held at the end rows' values below the first and
//! above the last (add a zero row to end a profile). The components are those of the
//! air's velocity (the direction it blows toward, not the meteorological "from"). The
//! built-in [`WindProfile::calm`] is still air.
//!
//! A sample scales the profile by `wind_scale` and rotates it by `wind_direction_deg` about
//! the local vertical, clockwise seen from above (north toward east):
//! east' = east cos(chi) + north sin(chi), north' = -east sin(chi) + north cos(chi).
//! The 7-state model has no wind (its aeroballistic frame is fixed on the nominal
//! velocity).

use crate::error::{CoreError, Result};
use crate::math;

/// A wind profile (see the module documentation).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WindProfile {
    /// Geometric altitude, m, strictly increasing.
    pub altitude_m: Vec<f64>,
    /// Eastward component of the air's velocity, m/s.
    pub east_m_s: Vec<f64>,
    /// Northward component of the air's velocity, m/s.
    pub north_m_s: Vec<f64>,
}

impl WindProfile {
    /// Still air.
    pub fn calm() -> Self {
        WindProfile::default()
    }

    /// A profile from its columns; errors name the column and the rule.
    pub fn new(altitude_m: Vec<f64>, east_m_s: Vec<f64>, north_m_s: Vec<f64>) -> Result<Self> {
        let n = altitude_m.len();
        if east_m_s.len() != n || north_m_s.len() != n {
            return Err(CoreError::invalid(
                "wind",
                format!("columns of lengths {n}, {}, {}", east_m_s.len(), north_m_s.len()),
                "three columns of equal length",
            ));
        }
        if n == 0 {
            return Err(CoreError::invalid(
                "wind",
                "no rows",
                "at least one row (or the built-in calm profile)",
            ));
        }
        for (name, col) in [
            ("wind.altitude_m", &altitude_m),
            ("wind.wind_east_m_s", &east_m_s),
            ("wind.wind_north_m_s", &north_m_s),
        ] {
            if let Some((k, x)) = col.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(CoreError::invalid(
                    name,
                    format!("{x} in row {}", k + 1),
                    "finite numbers",
                ));
            }
        }
        if let Some(k) = altitude_m.windows(2).position(|w| w[1] <= w[0]) {
            return Err(CoreError::invalid(
                "wind.altitude_m",
                format!("{} after {} in row {}", altitude_m[k + 1], altitude_m[k], k + 2),
                "strictly increasing altitudes",
            ));
        }
        Ok(WindProfile {
            altitude_m,
            east_m_s,
            north_m_s,
        })
    }

    /// True for still air (no rows, or every component zero).
    pub fn is_calm(&self) -> bool {
        self.east_m_s.iter().chain(&self.north_m_s).all(|&x| x == 0.0)
    }

    /// (east, north) at geometric altitude `h_m`, m/s, before any sample scale or rotation.
    #[inline]
    pub fn at(&self, h_m: f64) -> (f64, f64) {
        let a = &self.altitude_m;
        let n = a.len();
        if n == 0 {
            return (0.0, 0.0);
        }
        if h_m <= a[0] {
            return (self.east_m_s[0], self.north_m_s[0]);
        }
        if h_m >= a[n - 1] {
            return (self.east_m_s[n - 1], self.north_m_s[n - 1]);
        }
        let k = a.partition_point(|&x| x <= h_m) - 1;
        let f = (h_m - a[k]) / (a[k + 1] - a[k]);
        (
            self.east_m_s[k] + f * (self.east_m_s[k + 1] - self.east_m_s[k]),
            self.north_m_s[k] + f * (self.north_m_s[k + 1] - self.north_m_s[k]),
        )
    }
}

/// A sample's wind: the profile, scaled and rotated.
#[derive(Debug, Clone, Copy)]
pub struct SampleWind<'a> {
    /// The profile.
    pub profile: &'a WindProfile,
    /// `wind_scale` times cos(chi).
    cos_k: f64,
    /// `wind_scale` times sin(chi).
    sin_k: f64,
}

impl<'a> SampleWind<'a> {
    /// `profile` scaled by `scale` and rotated by `direction_rad` (clockwise from north).
    pub fn new(profile: &'a WindProfile, scale: f64, direction_rad: f64) -> Self {
        let (s, c) = math::sin_cos(direction_rad);
        SampleWind {
            profile,
            cos_k: scale * c,
            sin_k: scale * s,
        }
    }

    /// (east, north) of the sample's wind at altitude `h_m`, m/s.
    #[inline]
    pub fn at(&self, h_m: f64) -> (f64, f64) {
        let (e, n) = self.profile.at(h_m);
        (e * self.cos_k + n * self.sin_k, -e * self.sin_k + n * self.cos_k)
    }

    /// True when the wind is zero everywhere.
    pub fn is_calm(&self) -> bool {
        self.profile.is_calm() || (self.cos_k == 0.0 && self.sin_k == 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_holds_the_ends_and_rotates_clockwise() {
        let w = WindProfile::new(vec![0.0, 1000.0, 3000.0], vec![0.0, 10.0, 30.0], vec![5.0, 5.0, -5.0]).unwrap();
        assert_eq!(w.at(-50.0), (0.0, 5.0));
        assert_eq!(w.at(500.0), (5.0, 5.0));
        assert_eq!(w.at(2000.0), (20.0, 0.0));
        assert_eq!(w.at(9000.0), (30.0, -5.0));
        // a northward wind turned by 90 deg clockwise blows toward the east, scaled by 2
        let n = WindProfile::new(vec![0.0], vec![0.0], vec![10.0]).unwrap();
        let (e, no) = SampleWind::new(&n, 2.0, std::f64::consts::FRAC_PI_2).at(100.0);
        assert!((e - 20.0).abs() < 1e-12 && no.abs() < 1e-12);
        assert!(WindProfile::calm().is_calm() && WindProfile::calm().at(10.0) == (0.0, 0.0));
    }

    #[test]
    fn bad_profiles_name_the_column() {
        let e = WindProfile::new(vec![0.0, 0.0], vec![1.0, 1.0], vec![0.0, 0.0])
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "invalid wind.altitude_m: 0 after 0 in row 2 (allowed: strictly increasing altitudes)"
        );
        let e = WindProfile::new(vec![0.0], vec![f64::NAN], vec![0.0])
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("invalid wind.wind_east_m_s: NaN in row 1"), "{e}");
        assert!(WindProfile::new(vec![0.0], vec![1.0, 2.0], vec![0.0]).is_err());
    }
}
