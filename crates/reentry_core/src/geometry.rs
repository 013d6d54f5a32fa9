//! Geometry of a body of revolution made of segments: local diameter d_L(x)
//! and the integral quantities the slender-body / crossflow aerodynamics need
//! (base area, planform area and centroid, volume and centroid, fineness).
//!
//! Convention (docs/model.md section 1): x is measured from the nose tip aft, in
//! metres. The body is a chain of segments, each starting at the diameter
//! where the previous one ended: a spherical nose cap or a sharp cone first,
//! then frusta and cylinders. The base is flat.

use crate::error::{check_positive, CoreError, Result};
use crate::math;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One segment as written in a vehicle file. Lengths and diameters in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SegmentConfig {
    /// Spherical nose cap (first segment only): the part of a sphere of radius `radius_m` next to its pole, `length_m` long (a hemisphere when length_m = radius_m). It ends at the diameter 2 sqrt(2 R L - L^2); a cone of half-angle t that follows it tangentially needs L = R (1 - sin t).
    SphericalCap {
        /// Radius R of the sphere.
        radius_m: f64,
        /// Axial length L of the cap.
        length_m: f64,
    },
    /// Sharp cone from the tip (first segment only) to `diameter_m`.
    Cone {
        /// Axial length of the cone.
        length_m: f64,
        /// Diameter at the cone's base.
        diameter_m: f64,
    },
    /// Frustum (a cone section: a blunted cone after a spherical cap, a flare, a boat tail) from the previous segment's end diameter to `diameter_m` (never first).
    Frustum {
        /// Axial length of the frustum.
        length_m: f64,
        /// Diameter at the frustum's aft end.
        diameter_m: f64,
    },
    /// Cylinder at the previous segment's end diameter (never first).
    Cylinder {
        /// Axial length of the cylinder.
        length_m: f64,
    },
}

/// Internal form of a segment: its axial span and radius law.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    /// r(x) linear from r0 at x0 to r1 at x1.
    Linear { r0: f64, r1: f64 },
    /// Spherical cap of radius R starting at its pole at x0.
    Cap { radius: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    x0: f64,
    x1: f64,
    shape: Shape,
}

/// A quadrature node on the body surface: position x, local radius r,
/// local surface slope angle delta (dr/dx = tan delta) and weight w, so that
/// sum w f(x, r, delta) approximates the integral of f over x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// Axial station from the nose, m.
    pub x: f64,
    /// Local radius, m.
    pub r: f64,
    /// Local surface slope angle, rad (0 on a cylinder, the half-angle on a cone).
    pub delta: f64,
    /// Quadrature weight, m.
    pub w: f64,
}

/// Gauss-Legendre nodes and weights on [-1, 1], 4 points.
const GL4: [(f64, f64); 4] = [
    (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
    (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
];

/// Sub-intervals per segment used for the body integrals (exact to rounding
/// for the polynomial integrands of cones and cylinders).
const PROPERTY_SUBINTERVALS: usize = 16;

/// A validated body of revolution.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    segments: Vec<Segment>,
    /// Total length l, m.
    pub length_m: f64,
    /// Reference diameter d (the largest diameter: the cylinder's), m.
    pub reference_diameter_m: f64,
    /// Base diameter, m.
    pub base_diameter_m: f64,
    /// Planform area A_p = integral of d_L dx, m^2.
    pub planform_area_m2: f64,
    /// Planform centroid x_p from the nose, m.
    pub planform_centroid_m: f64,
    /// Volume, m^3.
    pub volume_m3: f64,
    /// Volume centroid from the nose, m.
    pub volume_centroid_m: f64,
}

impl Body {
    /// Build a body from its segments, checking every length and diameter.
    pub fn new(config: &[SegmentConfig]) -> Result<Self> {
        if config.is_empty() {
            return Err(CoreError::invalid("geometry.segments", "[]", "at least one segment"));
        }
        let mut segments = Vec::with_capacity(config.len());
        let (mut x, mut r) = (0.0_f64, 0.0_f64);
        for (i, s) in config.iter().enumerate() {
            let f = |name: &str| format!("geometry.segments[{i}].{name}");
            let seg = match *s {
                SegmentConfig::SphericalCap { radius_m, length_m } => {
                    if i != 0 {
                        return Err(CoreError::invalid(
                            f("kind"),
                            "spherical_cap",
                            "a spherical cap only as the first segment",
                        ));
                    }
                    check_positive(&f("radius_m"), radius_m)?;
                    check_positive(&f("length_m"), length_m)?;
                    if length_m > radius_m {
                        return Err(CoreError::invalid(
                            f("length_m"),
                            length_m,
                            format!("0 < length_m <= radius_m = {radius_m}"),
                        ));
                    }
                    let seg = Segment {
                        x0: x,
                        x1: x + length_m,
                        shape: Shape::Cap { radius: radius_m },
                    };
                    r = (2.0 * radius_m * length_m - length_m * length_m).sqrt();
                    seg
                }
                SegmentConfig::Cone { length_m, diameter_m } => {
                    if i != 0 {
                        return Err(CoreError::invalid(
                            f("kind"),
                            "cone",
                            "a sharp cone only as the first segment (use frustum)",
                        ));
                    }
                    check_positive(&f("length_m"), length_m)?;
                    check_positive(&f("diameter_m"), diameter_m)?;
                    r = diameter_m / 2.0;
                    Segment {
                        x0: x,
                        x1: x + length_m,
                        shape: Shape::Linear { r0: 0.0, r1: r },
                    }
                }
                SegmentConfig::Frustum { length_m, diameter_m } => {
                    if i == 0 {
                        return Err(CoreError::invalid(
                            f("kind"),
                            "frustum",
                            "the first segment must be a cone or a spherical cap",
                        ));
                    }
                    check_positive(&f("length_m"), length_m)?;
                    check_positive(&f("diameter_m"), diameter_m)?;
                    let seg = Segment {
                        x0: x,
                        x1: x + length_m,
                        shape: Shape::Linear {
                            r0: r,
                            r1: diameter_m / 2.0,
                        },
                    };
                    r = diameter_m / 2.0;
                    seg
                }
                SegmentConfig::Cylinder { length_m } => {
                    if i == 0 {
                        return Err(CoreError::invalid(
                            f("kind"),
                            "cylinder",
                            "the first segment must be a cone or a spherical cap",
                        ));
                    }
                    check_positive(&f("length_m"), length_m)?;
                    Segment {
                        x0: x,
                        x1: x + length_m,
                        shape: Shape::Linear { r0: r, r1: r },
                    }
                }
            };
            x = seg.x1;
            segments.push(seg);
        }
        let mut body = Body {
            segments,
            length_m: x,
            reference_diameter_m: 0.0,
            base_diameter_m: 2.0 * r,
            planform_area_m2: 0.0,
            planform_centroid_m: 0.0,
            volume_m3: 0.0,
            volume_centroid_m: 0.0,
        };
        let nodes = body.nodes(PROPERTY_SUBINTERVALS, None);
        body.reference_diameter_m = body.segments.iter().map(|s| 2.0 * s.max_radius()).fold(0.0, f64::max);
        let sum = |f: &dyn Fn(&Node) -> f64| nodes.iter().map(|n| n.w * f(n)).sum::<f64>();
        body.planform_area_m2 = sum(&|n| 2.0 * n.r);
        body.planform_centroid_m = sum(&|n| 2.0 * n.r * n.x) / body.planform_area_m2;
        body.volume_m3 = sum(&|n| PI * n.r * n.r);
        body.volume_centroid_m = sum(&|n| PI * n.r * n.r * n.x) / body.volume_m3;
        Ok(body)
    }

    /// Local diameter d_L(x), m; 0 outside [0, l].
    pub fn local_diameter(&self, x_m: f64) -> f64 {
        self.segments
            .iter()
            .find(|s| x_m >= s.x0 && x_m <= s.x1)
            .map(|s| 2.0 * s.radius(x_m))
            .unwrap_or(0.0)
    }

    /// The axial spans [x0, x1] (m) of the segments whose diameter varies along them
    /// (cones, frusta, caps), in order.
    pub fn varying_diameter_spans(&self) -> Vec<(f64, f64)> {
        self.segments
            .iter()
            .filter(|s| !matches!(s.shape, Shape::Linear { r0, r1 } if r0 == r1))
            .map(|s| (s.x0, s.x1))
            .collect()
    }

    /// Reference area A = pi d^2 / 4, m^2.
    pub fn reference_area_m2(&self) -> f64 {
        PI * math::powi(self.reference_diameter_m, 2) / 4.0
    }

    /// Base area A_b = pi d_b^2 / 4, m^2.
    pub fn base_area_m2(&self) -> f64 {
        PI * math::powi(self.base_diameter_m, 2) / 4.0
    }

    /// Fineness ratio l / d.
    pub fn fineness_ratio(&self) -> f64 {
        self.length_m / self.reference_diameter_m
    }

    /// Quadrature nodes over the whole body: each segment is cut into `n_sub`
    /// equal sub-intervals (and also at `split_at`, typically the c.g., so that
    /// integrands with a kink there stay accurate), each with 4-point
    /// Gauss-Legendre. Cap segments use the substitution x = R (1 - cos phi).
    pub fn nodes(&self, n_sub: usize, split_at: Option<f64>) -> Vec<Node> {
        self.nodes_with(|_| n_sub.max(1), split_at)
    }

    /// Quadrature nodes for the station integrals of Eq. (2)-(3). The local
    /// Reynolds number is proportional to d_L, so the tables in Re have their
    /// kinks at fixed steps of ln(d_L): a segment of varying diameter gets
    /// sub-intervals of equal width `log_step` in ln r (Gauss-Legendre in ln r,
    /// dx = r d(ln r) / (dr/dx)), down to `tip_fraction` of its end radius on a
    /// cone, the last bit to the tip in x. A segment of constant diameter gets one
    /// sub-interval (its integrand is smooth). All are cut at `split_at` (the c.g.,
    /// where |x - x_cg| has its kink).
    pub fn station_nodes(&self, log_step: f64, tip_fraction: f64, split_at: Option<f64>) -> Vec<Node> {
        let mut out = Vec::new();
        for s in &self.segments {
            match s.shape {
                Shape::Linear { r0, r1 } if r0 != r1 => {
                    let k = (r1 - r0) / (s.x1 - s.x0);
                    let delta = math::atan(k);
                    let x_of = |r: f64| s.x0 + (r - r0) / k;
                    let r_lo = if r0 == 0.0 { r1 * tip_fraction } else { r0 };
                    let (ua, ub) = (math::ln(r_lo), math::ln(r1));
                    let n = (((ub - ua).abs() / log_step).ceil() as usize).max(1);
                    let mut cuts: Vec<f64> = (0..=n).map(|i| ua + (ub - ua) * i as f64 / n as f64).collect();
                    if let Some(c) = split_at {
                        if c > x_of(r_lo).min(s.x1) && c < s.x1.max(x_of(r_lo)) {
                            cuts.push(math::ln(r0 + k * (c - s.x0)));
                            cuts.sort_by(|a, b| a.total_cmp(b));
                        }
                    }
                    for w in cuts.windows(2) {
                        let (a, b) = (w[0], w[1]);
                        for &(t, wt) in &GL4 {
                            let u = 0.5 * (a + b) + 0.5 * (b - a) * t;
                            let r = math::exp(u);
                            out.push(Node {
                                x: x_of(r),
                                r,
                                delta,
                                w: (0.5 * (b - a) * wt * r / k).abs(),
                            });
                        }
                    }
                    if r0 == 0.0 {
                        // the tip, r in [0, r_lo]: a plain Gauss interval in x
                        let (a, b) = (s.x0, x_of(r_lo));
                        for &(t, wt) in &GL4 {
                            let x = 0.5 * (a + b) + 0.5 * (b - a) * t;
                            out.push(Node {
                                x,
                                r: s.radius(x),
                                delta,
                                w: 0.5 * (b - a) * wt,
                            });
                        }
                    }
                }
                _ => s.push_nodes(1, split_at, &mut out),
            }
        }
        out.sort_by(|a, b| a.x.total_cmp(&b.x));
        out
    }

    fn nodes_with(&self, n_sub: impl Fn(&Segment) -> usize, split_at: Option<f64>) -> Vec<Node> {
        let mut out = Vec::new();
        for s in &self.segments {
            s.push_nodes(n_sub(s), split_at, &mut out);
        }
        out
    }
}

impl Segment {
    /// Append this segment's nodes: `n_sub` equal sub-intervals (also cut at `split_at`),
    /// 4-point Gauss-Legendre each; a cap in the variable phi, x = R (1 - cos phi).
    fn push_nodes(&self, n_sub: usize, split_at: Option<f64>, out: &mut Vec<Node>) {
        let s = self;
        let mut cuts: Vec<f64> = (0..=n_sub)
            .map(|k| s.x0 + (s.x1 - s.x0) * k as f64 / n_sub as f64)
            .collect();
        if let Some(c) = split_at {
            if c > s.x0 && c < s.x1 {
                cuts.push(c);
                cuts.sort_by(|a, b| a.total_cmp(b));
            }
        }
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b <= a {
                continue;
            }
            match s.shape {
                Shape::Linear { r0, r1 } => {
                    let slope = (r1 - r0) / (s.x1 - s.x0);
                    let delta = math::atan(slope);
                    for &(t, wt) in &GL4 {
                        let x = 0.5 * (a + b) + 0.5 * (b - a) * t;
                        out.push(Node {
                            x,
                            r: s.radius(x),
                            delta,
                            w: 0.5 * (b - a) * wt,
                        });
                    }
                }
                Shape::Cap { radius } => {
                    // x - x0 = R (1 - cos phi); dx = R sin phi dphi; r = R sin phi.
                    let phi = |x: f64| math::acos((1.0 - (x - s.x0) / radius).clamp(-1.0, 1.0));
                    let (pa, pb) = (phi(a), phi(b));
                    for &(t, wt) in &GL4 {
                        let p = 0.5 * (pa + pb) + 0.5 * (pb - pa) * t;
                        out.push(Node {
                            x: s.x0 + radius * (1.0 - math::cos(p)),
                            r: radius * math::sin(p),
                            delta: std::f64::consts::FRAC_PI_2 - p,
                            w: 0.5 * (pb - pa) * wt * radius * math::sin(p),
                        });
                    }
                }
            }
        }
    }

    fn radius(&self, x: f64) -> f64 {
        match self.shape {
            Shape::Linear { r0, r1 } => r0 + (r1 - r0) * (x - self.x0) / (self.x1 - self.x0),
            Shape::Cap { radius } => {
                let s = (x - self.x0).clamp(0.0, radius);
                (2.0 * radius * s - s * s).max(0.0).sqrt()
            }
        }
    }
    fn max_radius(&self) -> f64 {
        self.radius(self.x0).max(self.radius(self.x1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cone_cylinder(ln: f64, lc: f64, d: f64) -> Body {
        Body::new(&[
            SegmentConfig::Cone {
                length_m: ln,
                diameter_m: d,
            },
            SegmentConfig::Cylinder { length_m: lc },
        ])
        .unwrap()
    }

    #[test]
    fn cone_cylinder_properties_match_closed_forms() {
        let (ln, lc, d) = (1.0, 2.6, 1.0);
        let b = cone_cylinder(ln, lc, d);
        let ap = d * ln / 2.0 + d * lc;
        let xp = (d * ln / 2.0 * (2.0 * ln / 3.0) + d * lc * (ln + lc / 2.0)) / ap;
        let a = PI * d * d / 4.0;
        let vol = a * (ln / 3.0 + lc);
        let xv = (a * ln / 3.0 * (0.75 * ln) + a * lc * (ln + lc / 2.0)) / vol;
        assert!((b.planform_area_m2 - ap).abs() < 1e-12);
        assert!((b.planform_centroid_m - xp).abs() < 1e-12);
        assert!((b.volume_m3 - vol).abs() < 1e-12);
        assert!((b.volume_centroid_m - xv).abs() < 1e-12);
        assert_eq!(b.length_m, 3.6);
        assert_eq!(b.reference_diameter_m, 1.0);
        assert!((b.fineness_ratio() - 3.6).abs() < 1e-15);
        assert!((b.local_diameter(0.5) - 0.5).abs() < 1e-15);
        assert_eq!(b.local_diameter(2.0), 1.0);
        assert_eq!(b.local_diameter(4.0), 0.0);
    }

    #[test]
    fn spherical_cap_volume_and_planform() {
        // Hemisphere of radius R followed by a cylinder: V = 2/3 pi R^3 + pi R^2 L.
        let (r, l) = (0.5, 2.0);
        let b = Body::new(&[
            SegmentConfig::SphericalCap {
                radius_m: r,
                length_m: r,
            },
            SegmentConfig::Cylinder { length_m: l },
        ])
        .unwrap();
        let v = 2.0 / 3.0 * PI * math::powi(r, 3) + PI * r * r * l;
        assert!((b.volume_m3 - v).abs() / v < 1e-10, "{} vs {}", b.volume_m3, v);
        let ap = PI * r * r / 2.0 + 2.0 * r * l;
        assert!((b.planform_area_m2 - ap).abs() / ap < 1e-10);
        assert!((b.reference_diameter_m - 1.0).abs() < 1e-12);
    }

    #[test]
    fn frustum_volume() {
        let b = Body::new(&[
            SegmentConfig::Cone {
                length_m: 1.0,
                diameter_m: 0.5,
            },
            SegmentConfig::Frustum {
                length_m: 1.0,
                diameter_m: 1.0,
            },
        ])
        .unwrap();
        let (r0, r1) = (0.25, 0.5);
        let v = PI / 3.0 * 0.25 * 0.25 * 1.0 + PI / 3.0 * (r0 * r0 + r0 * r1 + r1 * r1);
        assert!((b.volume_m3 - v).abs() < 1e-12);
    }

    #[test]
    fn bad_geometry_is_refused_with_the_field_named() {
        let e = Body::new(&[SegmentConfig::Cone {
            length_m: -1.0,
            diameter_m: 1.0,
        }])
        .unwrap_err();
        assert!(e.to_string().contains("geometry.segments[0].length_m"), "{e}");
        let e = Body::new(&[SegmentConfig::Cylinder { length_m: 1.0 }]).unwrap_err();
        assert!(e.to_string().contains("segments[0].kind"), "{e}");
        let e = Body::new(&[SegmentConfig::Cone {
            length_m: 1.0,
            diameter_m: f64::NAN,
        }])
        .unwrap_err();
        assert!(e.to_string().contains("diameter_m"), "{e}");
        assert!(Body::new(&[]).is_err());
    }

    #[test]
    fn nodes_integrate_with_split() {
        let b = cone_cylinder(1.0, 2.6, 1.0);
        let n = b.nodes(3, Some(2.0));
        // integral of |x - 2| dx over [0, 3.6] = (4 + 2.56)/2
        let s: f64 = n.iter().map(|n| n.w * (n.x - 2.0).abs()).sum();
        assert!((s - 3.28).abs() < 1e-12, "{s}");
    }
}
