//! The built-in procedural HDR sky, vilcap's default probe: a sun disc, a sky that
//! brightens toward the horizon, and a dim ground, over about six decades.
//!
//! Radiance toward unit direction d (probe frame, +z up), with μ = d_z = cos θ:
//! ```text
//! sky(μ)    = horizon + (zenith − horizon) · μ        for μ > 0
//!           = ground                                    for μ < 0
//! sun(d)    = sun_radiance  if d·s ≥ cos(α) and μ > 0,  else 0      (added to the sky)
//! ```
//! with s the sun's direction (elevation above the horizon, azimuth φ of convention.rs,
//! both radians) and α half its angular diameter (0.53° by default). The ground hides
//! the part of the disc below the horizon. The disc is added on top of the sky rather
//! than replacing it, so both averages below stay exact (the sky behind the disc is
//! 1e-4 of it).
//!
//! Every texel holds the EXACT average of this radiance over the texel: the sky's
//! average is the closed form of a linear function of μ over the texel's band (a
//! lat-long texel is uniform in μ and φ), and the sun's is `sun_radiance · Ω(disc ∩
//! texel) / Ω(texel)`, the overlap from cap_overlap.rs. So the probe's integral is
//! right at any resolution, even where the disc is far smaller than a texel.
//!
//! Exact integrals: sky `π (horizon + zenith) + 2π ground`; sun (disc wholly above the
//! horizon) `sun_radiance · 2π (1 − cos α)`.

use std::f64::consts::PI;

use super::cap_overlap::{AngularBox, Cap};
use super::convention::texel_solid_angle_sr;
use super::error::{ProbeError, ProbeResult};
use super::latlong::LatLongProbe;

/// The parameters of the sky, all radiances linear RGB in the probe's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkyParameters {
    /// Angle of the sun's centre above the horizon, in [−π/2, π/2].
    pub sun_elevation_rad: f64,
    /// Azimuth φ of the sun (convention.rs: from +x toward +y).
    pub sun_azimuth_rad: f64,
    /// Full angular diameter of the disc, in (0, π/2).
    pub sun_angular_diameter_rad: f64,
    pub sun_radiance: [f64; 3],
    pub sky_zenith_radiance: [f64; 3],
    pub sky_horizon_radiance: [f64; 3],
    pub ground_radiance: [f64; 3],
}

impl Default for SkyParameters {
    /// A clear afternoon: the sun 35° up at azimuth 30°, 0.53° wide, ~4e4 × the sky,
    /// a blue zenith, a pale horizon three times as bright in red, a ground 20× dimmer.
    fn default() -> Self {
        SkyParameters {
            sun_elevation_rad: 35f64.to_radians(),
            sun_azimuth_rad: 30f64.to_radians(),
            sun_angular_diameter_rad: 0.53f64.to_radians(),
            sun_radiance: [3.0e4, 2.9e4, 2.7e4],
            sky_zenith_radiance: [0.3, 0.5, 1.0],
            sky_horizon_radiance: [0.9, 0.95, 1.0],
            ground_radiance: [0.05, 0.045, 0.04],
        }
    }
}

/// A validated sky.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProceduralSky {
    params: SkyParameters,
}

impl ProceduralSky {
    pub fn new(params: SkyParameters) -> ProbeResult<Self> {
        let invalid = |reason: String| Err(ProbeError::InvalidParameter(reason));
        if params.sun_elevation_rad.is_nan() || params.sun_elevation_rad.abs() > PI / 2.0 {
            return invalid(format!("sun_elevation_rad {} is not in [-π/2, π/2]", params.sun_elevation_rad));
        }
        if !params.sun_azimuth_rad.is_finite() {
            return invalid(format!("sun_azimuth_rad is {}", params.sun_azimuth_rad));
        }
        let diameter = params.sun_angular_diameter_rad;
        if diameter.is_nan() || diameter <= 0.0 || diameter >= PI / 2.0 {
            return invalid(format!("sun_angular_diameter_rad {diameter} is not in (0, π/2)"));
        }
        for (name, value) in [
            ("sun_radiance", params.sun_radiance),
            ("sky_zenith_radiance", params.sky_zenith_radiance),
            ("sky_horizon_radiance", params.sky_horizon_radiance),
            ("ground_radiance", params.ground_radiance),
        ] {
            if !value.iter().all(|v| v.is_finite() && *v >= 0.0) {
                return invalid(format!("{name} = {value:?}: must be finite and ≥ 0"));
            }
        }
        Ok(ProceduralSky { params })
    }

    pub fn parameters(&self) -> &SkyParameters {
        &self.params
    }

    /// The unit direction of the sun's centre in the probe frame.
    pub fn sun_direction(&self) -> [f64; 3] {
        let (sin_e, cos_e) = self.params.sun_elevation_rad.sin_cos();
        let (sin_a, cos_a) = self.params.sun_azimuth_rad.sin_cos();
        [cos_e * cos_a, cos_e * sin_a, sin_e]
    }

    /// Solid angle of the whole disc, 2π(1 − cos α).
    pub fn sun_solid_angle_sr(&self) -> f64 {
        2.0 * PI * (1.0 - self.sun_cap().radius_rad.cos())
    }

    /// ∫ sun dω for a disc wholly above the horizon (elevation ≥ α); less when the
    /// ground hides part of it.
    pub fn sun_integral(&self) -> [f64; 3] {
        self.params.sun_radiance.map(|l| l * self.sun_solid_angle_sr())
    }

    /// ∫ (sky + ground) dω = π (horizon + zenith) + 2π ground.
    pub fn sky_integral(&self) -> [f64; 3] {
        let p = &self.params;
        [0, 1, 2].map(|c| PI * (p.sky_horizon_radiance[c] + p.sky_zenith_radiance[c]) + 2.0 * PI * p.ground_radiance[c])
    }

    /// Radiance toward unit direction `d` (a point value, not a texel average).
    pub fn radiance(&self, d: [f64; 3]) -> [f64; 3] {
        let p = &self.params;
        let mu = d[2];
        let s = self.sun_direction();
        let in_sun = mu > 0.0 && d[0] * s[0] + d[1] * s[1] + d[2] * s[2] >= self.sun_cap().radius_rad.cos();
        [0, 1, 2].map(|c| {
            let sky = if mu > 0.0 {
                p.sky_horizon_radiance[c] + (p.sky_zenith_radiance[c] - p.sky_horizon_radiance[c]) * mu
            } else {
                p.ground_radiance[c]
            };
            sky + if in_sun { p.sun_radiance[c] } else { 0.0 }
        })
    }

    /// The sky as a `width × height` lat-long probe (2:1), every texel the exact
    /// average of the radiance over it.
    pub fn to_latlong(&self, width: usize, height: usize) -> ProbeResult<LatLongProbe> {
        let mut probe = LatLongProbe::constant(width, height, [0.0; 3])?;
        let cap = self.sun_cap();
        let (cap_theta_lo, cap_theta_hi) = cap.theta_range_rad();
        for row in 0..height {
            let theta0_rad = PI * row as f64 / height as f64;
            let theta1_rad = PI * (row + 1) as f64 / height as f64;
            let sky = self.sky_band_average(theta0_rad.cos(), theta1_rad.cos());
            let omega_sr = texel_solid_angle_sr(row, width, height);
            // The ground hides the disc: only the part above the horizon (θ < π/2) shows.
            let visible_theta1_rad = theta1_rad.min(PI / 2.0);
            let sun_rows = theta0_rad < cap_theta_hi && theta1_rad > cap_theta_lo && visible_theta1_rad > theta0_rad;
            for col in 0..width {
                let mut value = sky;
                if sun_rows {
                    let region = AngularBox {
                        theta0_rad,
                        theta1_rad: visible_theta1_rad,
                        phi0_rad: 2.0 * PI * col as f64 / width as f64 - PI,
                        phi1_rad: 2.0 * PI * (col + 1) as f64 / width as f64 - PI,
                    };
                    let fraction = cap.overlap_sr(&region) / omega_sr;
                    for (c, v) in value.iter_mut().enumerate() {
                        *v += self.params.sun_radiance[c] * fraction;
                    }
                }
                probe.rgb_mut()[row * width + col] = value.map(|v| v as f32);
            }
        }
        Ok(probe)
    }

    fn sun_cap(&self) -> Cap {
        Cap {
            theta_rad: PI / 2.0 - self.params.sun_elevation_rad,
            phi_rad: self.params.sun_azimuth_rad,
            radius_rad: self.params.sun_angular_diameter_rad / 2.0,
        }
    }

    /// Average of sky + ground over μ ∈ [mu_low, mu_high] (a texel's band: uniform in μ).
    fn sky_band_average(&self, mu_high: f64, mu_low: f64) -> [f64; 3] {
        let p = &self.params;
        let width = mu_high - mu_low;
        let (sky_lo, sky_hi) = (mu_low.max(0.0), mu_high.max(0.0));
        let ground_width = mu_high.min(0.0) - mu_low.min(0.0);
        [0, 1, 2].map(|c| {
            let (h, z) = (p.sky_horizon_radiance[c], p.sky_zenith_radiance[c]);
            let sky = h * (sky_hi - sky_lo) + (z - h) * (sky_hi * sky_hi - sky_lo * sky_lo) / 2.0;
            (sky + p.ground_radiance[c] * ground_width) / width
        })
    }
}

/// The embedded default probe: [`SkyParameters::default`] as a `width_px × width_px/2`
/// lat-long probe (`width_px` even, ≥ 2).
pub fn default_sky_probe(width_px: usize) -> ProbeResult<LatLongProbe> {
    if width_px < 2 || !width_px.is_multiple_of(2) {
        return Err(ProbeError::InvalidParameter(format!("sky width {width_px}: must be even and at least 2")));
    }
    ProceduralSky::new(SkyParameters::default())?.to_latlong(width_px, width_px / 2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probe::convention::texel_direction;

    /// ∫ sun dω measured on the probe: the probe's integral minus the exact sky integral.
    fn measured_sun_integral(sky: &ProceduralSky, width: usize) -> [f64; 3] {
        let total = sky.to_latlong(width, width / 2).expect("probe").sphere_integral();
        let sky_only = sky.sky_integral();
        [0, 1, 2].map(|c| total[c] - sky_only[c])
    }

    #[test]
    fn the_suns_integral_is_right_at_any_resolution() {
        let want = ProceduralSky::new(SkyParameters::default()).expect("valid").sun_integral();
        for params in [
            SkyParameters::default(),
            // Across the −x seam (φ = ±π) and near the zenith (the disc holds the pole).
            SkyParameters { sun_azimuth_rad: PI, sun_elevation_rad: 0.2, ..SkyParameters::default() },
            SkyParameters { sun_elevation_rad: PI / 2.0 - 0.001, ..SkyParameters::default() },
        ] {
            let sky = ProceduralSky::new(params).expect("valid");
            for width in [8, 64, 500, 2048] {
                let got = measured_sun_integral(&sky, width);
                for c in 0..3 {
                    assert!((got[c] / want[c] - 1.0).abs() < 0.01, "{params:?} at {width}: {got:?} vs {want:?}");
                }
            }
        }
    }

    #[test]
    fn the_sky_integral_is_exact_and_the_range_spans_decades() {
        let sky = ProceduralSky::new(SkyParameters { sun_radiance: [0.0; 3], ..SkyParameters::default() })
            .expect("valid");
        let got = sky.to_latlong(64, 32).expect("probe").sphere_integral();
        let want = sky.sky_integral();
        assert!((0..3).all(|c| (got[c] / want[c] - 1.0).abs() < 1e-6), "{got:?} vs {want:?}");

        let probe = default_sky_probe(2048).expect("probe");
        let red = probe.rgb().iter().map(|t| t[0]);
        let (lo, hi) = red.fold((f32::MAX, 0.0f32), |(lo, hi), v| (lo.min(v), hi.max(v)));
        assert!(hi / lo > 1e5, "range {lo} .. {hi}");
    }

    #[test]
    fn texels_away_from_the_sun_are_the_sky_averaged_over_the_band() {
        let sky = ProceduralSky::new(SkyParameters::default()).expect("valid");
        let (w, h) = (64, 32);
        let probe = sky.to_latlong(w, h).expect("probe");
        for row in [0, 5, 15, 16, 31] {
            // Average of a linear function of μ over a band uniform in μ: its value at
            // the band's middle μ (independent of the closed form in the code).
            let mid_mu = ((PI * row as f64 / h as f64).cos() + (PI * (row + 1) as f64 / h as f64).cos()) / 2.0;
            assert!(texel_direction(row, 0, w, h)[0] < 0.0, "column 0 looks along −x, away from the sun");
            let want = sky.radiance([-(1.0 - mid_mu * mid_mu).sqrt(), 0.0, mid_mu]);
            let got = probe.texel(row, 0).expect("texel");
            assert!((0..3).all(|c| (got[c] as f64 - want[c]).abs() < 1e-6), "row {row}: {got:?} vs {want:?}");
        }
    }

    #[test]
    fn the_sun_sits_in_the_texel_of_its_direction_and_sets_behind_the_ground() {
        let params = SkyParameters { sun_elevation_rad: 0.3, sun_azimuth_rad: -2.0, ..SkyParameters::default() };
        let sky = ProceduralSky::new(params).expect("valid");
        let (w, h) = (256, 128);
        let probe = sky.to_latlong(w, h).expect("probe");
        let brightest = (0..w * h).max_by(|&a, &b| probe.rgb()[a][0].total_cmp(&probe.rgb()[b][0])).expect("texels");
        let (u, v) = crate::probe::uv_from_direction(sky.sun_direction()).expect("direction");
        assert_eq!((brightest / w, brightest % w), ((v * h as f64) as usize, (u * w as f64) as usize));

        // Half set: about half the disc is hidden. Fully set: none of it shows.
        for (elevation, want_fraction) in [(0.0, 0.5), (-0.01, 0.0)] {
            let sky = ProceduralSky::new(SkyParameters { sun_elevation_rad: elevation, ..params }).expect("valid");
            let got = measured_sun_integral(&sky, 512)[0] / sky.sun_integral()[0];
            assert!((got - want_fraction).abs() < 0.01, "elevation {elevation}: {got}");
        }
    }

    #[test]
    fn nonsense_parameters_are_refused_by_name() {
        for (params, name) in [
            (SkyParameters { sun_elevation_rad: 2.0, ..SkyParameters::default() }, "sun_elevation_rad"),
            (SkyParameters { sun_angular_diameter_rad: 0.0, ..SkyParameters::default() }, "sun_angular_diameter_rad"),
            (SkyParameters { ground_radiance: [-1.0, 0.0, 0.0], ..SkyParameters::default() }, "ground_radiance"),
            (SkyParameters { sun_azimuth_rad: f64::NAN, ..SkyParameters::default() }, "sun_azimuth_rad"),
        ] {
            let err = ProceduralSky::new(params).expect_err("invalid");
            assert!(err.to_string().contains(name), "{err}");
        }
        assert!(default_sky_probe(7).is_err());
    }
}
