//! A ray in metres. The direction is unit length (the constructor normalises it), so a
//! hit's `t_m` is a distance in metres.

use super::error::GeometryError;
use super::vec3::{add_scaled, is_finite, normalized};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin_m: [f64; 3],
    /// Unit direction. Built through [`Ray::new`] it is; a hand-built ray with a
    /// non-unit direction gets `t_m` in units of its length.
    pub dir: [f64; 3],
}

impl Ray {
    /// A ray from `origin_m` along `dir` (normalised here). Refuses a non-finite origin
    /// and a zero or non-finite direction.
    pub fn new(origin_m: [f64; 3], dir: [f64; 3]) -> Result<Ray, GeometryError> {
        match normalized(dir) {
            Some(d) if is_finite(origin_m) => Ok(Ray { origin_m, dir: d }),
            _ => Err(GeometryError::InvalidRay { origin_m, dir }),
        }
    }

    /// The point at distance `t_m` along the ray.
    pub fn at(&self, t_m: f64) -> [f64; 3] {
        add_scaled(self.origin_m, self.dir, t_m)
    }
}
