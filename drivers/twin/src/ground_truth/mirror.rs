//! A mirrored sphere in the ground-truth scene: the calibration target of the
//! mirror-sphere method, seen under the probe as a distant light.
//!
//! A camera ray d (unit) that reaches the sphere first (before the object's mesh) at
//! point x with outward normal n = (x − c)/r is reflected,
//!
//! ```text
//! r = d − 2 (d·n) n,   L = F(cos) · L_probe(R_env r),   cos = −d·n
//! F = 1 (perfect mirror)  or  F0 + (1 − F0)(1 − cos)⁵ (Schlick, per channel)
//! ```
//!
//! unless the reflected ray hits the object, which is then shaded as a camera ray
//! would shade it. The probe is read as its texels (piecewise constant: the texel the
//! direction falls in; `ProbeSource::radiance_toward`), the same reading the light grid
//! box-filters. The sphere is seen by camera rays only: it casts no shadow on the
//! object and sends it no light (ground truth is direct light, path depth 1).

use super::error::GroundTruthError;
use crate::geometry::vec3::{add_scaled, dot, sub};
use crate::geometry::Ray;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MirrorReflectance {
    /// Reflectance 1 at every angle.
    Perfect,
    /// Schlick's Fresnel with normal-incidence reflectance `f0` per channel (in [0, 1]).
    Schlick { f0: [f64; 3] },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MirrorSphere {
    /// Board frame.
    pub centre_m: [f64; 3],
    pub radius_m: f64,
    pub reflectance: MirrorReflectance,
}

impl MirrorSphere {
    /// Checked: a finite centre, a positive finite radius, F0 in [0, 1].
    pub fn new(centre_m: [f64; 3], radius_m: f64, reflectance: MirrorReflectance) -> Result<MirrorSphere, GroundTruthError> {
        let bad = |name, value: String, reason: &str| Err(GroundTruthError::InvalidOption { name, value, reason: reason.into() });
        if !centre_m.iter().all(|x| x.is_finite()) {
            return bad("mirror centre_m", format!("{centre_m:?}"), "must be finite");
        }
        if !(radius_m.is_finite() && radius_m > 0.0) {
            return bad("mirror radius_m", radius_m.to_string(), "must be positive and finite");
        }
        if let MirrorReflectance::Schlick { f0 } = reflectance {
            if !f0.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)) {
                return bad("mirror f0", format!("{f0:?}"), "every channel must be in [0, 1]");
            }
        }
        Ok(MirrorSphere { centre_m, radius_m, reflectance })
    }

    /// The nearest t > t_min where the ray enters the sphere from outside (a ray that
    /// starts inside sees no mirror: the sphere is a surface seen from outside).
    pub fn intersect(&self, ray: &Ray, t_min_m: f64) -> Option<f64> {
        // |o + t d − c|² = r², d unit: t² + 2 b t + k = 0 with b = d·(o − c).
        let oc = sub(ray.origin_m, self.centre_m);
        let b = dot(ray.dir, oc);
        let k = dot(oc, oc) - self.radius_m * self.radius_m;
        if !(k > 0.0) {
            return None;
        }
        let disc = b * b - k;
        if !(disc >= 0.0) {
            return None;
        }
        // The smaller root without cancellation: t0 = k / (−b + √disc) for b < 0.
        let q = -b + disc.sqrt();
        if !(q > 0.0) {
            return None;
        }
        let t = k / q;
        (t > t_min_m).then_some(t)
    }

    /// (hit point, reflected unit direction, reflectance per channel) for a ray that
    /// hits at `t_m`.
    pub fn reflect(&self, ray: &Ray, t_m: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let x = ray.at(t_m);
        let n = sub(x, self.centre_m).map(|v| v / self.radius_m);
        let dn = dot(ray.dir, n);
        let r = add_scaled(ray.dir, n, -2.0 * dn);
        let f = match self.reflectance {
            MirrorReflectance::Perfect => [1.0; 3],
            MirrorReflectance::Schlick { f0 } => {
                let m = (1.0 + dn).clamp(0.0, 1.0);
                let w = m * m * m * m * m;
                f0.map(|f| f + (1.0 - f) * w)
            }
        };
        (x, r, f)
    }
}
