//! The orbit camera, as `vilcap::slf_render::orbit_camera` places it: `distance_rel`
//! bounding radii from the object's centre toward azimuth and elevation in the
//! object's frame (z up), the bounding sphere filling the vertical field of view with
//! a 10 % margin; a pinhole whose pixel centres sit at integer coordinates with the
//! principal point at the image's centre (the twin's `Camera::look_at`). Its matrix
//! maps the object's frame to wgpu's clip space so a rasterised pixel's centre and
//! the CPU renderer's ray through that pixel are the same line.

use vilcap_slf::format::SlfSnapshot;

/// The object's bounding sphere: the centre of its box and the farthest vertex from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub centre_m: [f64; 3],
    pub radius_m: f64,
}

impl Bounds {
    pub fn of(snapshot: &SlfSnapshot) -> Option<Bounds> {
        let p = &snapshot.geometry.positions_m;
        if p.is_empty() {
            return None;
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in p {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k] as f64);
                hi[k] = hi[k].max(v[k] as f64);
            }
        }
        let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
        let radius = p.iter().map(|v| (0..3).map(|k| (v[k] as f64 - centre[k]).powi(2)).sum::<f64>().sqrt()).fold(0.0, f64::max);
        Some(Bounds { centre_m: centre, radius_m: radius.max(1e-6) })
    }
}

/// Where the camera is, around the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitView {
    pub azimuth_rad: f64,
    pub elevation_rad: f64,
    /// In bounding radii from the centre; more than 1.2 keeps the camera outside.
    pub distance_rel: f64,
}

impl OrbitView {
    pub const MIN_DISTANCE_REL: f64 = 1.25;
    pub const MAX_DISTANCE_REL: f64 = 100.0;

    /// `vilcap render`'s default view: azimuth 30°, elevation 35°, 4 radii.
    pub fn default_view() -> OrbitView {
        OrbitView { azimuth_rad: 30f64.to_radians(), elevation_rad: 35f64.to_radians(), distance_rel: 4.0 }
    }

    /// A mouse drag of (dx, dy) pixels: 0.5° a pixel, the elevation kept within ±89.9°.
    pub fn dragged(self, dx: f64, dy: f64) -> OrbitView {
        let step = 0.5f64.to_radians();
        let limit = 89.9f64.to_radians();
        OrbitView { azimuth_rad: self.azimuth_rad - dx * step, elevation_rad: (self.elevation_rad + dy * step).clamp(-limit, limit), ..self }
    }

    /// Scroll wheel lines (positive: toward the object), 10 % of the distance a line.
    pub fn zoomed(self, lines: f64) -> OrbitView {
        let d = self.distance_rel * 1.1f64.powf(-lines);
        OrbitView { distance_rel: d.clamp(Self::MIN_DISTANCE_REL, Self::MAX_DISTANCE_REL), ..self }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    pub width_px: u32,
    pub height_px: u32,
    pub eye_m: [f64; 3],
    /// Camera axes in the object's frame: x right, y down, z forward.
    pub axes: [[f64; 3]; 3],
    pub focal_px: f64,
    pub near_m: f64,
    pub far_m: f64,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalise(v: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(v, v).sqrt();
    (n > 1e-12).then(|| v.map(|x| x / n))
}

impl OrbitCamera {
    pub fn new(bounds: Bounds, view: OrbitView, width_px: u32, height_px: u32) -> Result<OrbitCamera, String> {
        let OrbitView { azimuth_rad: az, elevation_rad: el, distance_rel } = view;
        if !(distance_rel.is_finite() && distance_rel > 1.2) {
            return Err(format!("distance {distance_rel} bounding radii: the camera must be outside the object (more than 1.2)"));
        }
        if !(az.is_finite() && el.is_finite()) || width_px == 0 || height_px == 0 {
            return Err(format!("azimuth {az} rad, elevation {el} rad, {width_px}×{height_px} px"));
        }
        let d = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        let distance_m = distance_rel * bounds.radius_m;
        let centre = bounds.centre_m;
        let eye: [f64; 3] = std::array::from_fn(|k| centre[k] + distance_m * d[k]);
        let up = if d[2].abs() > 0.99 { [0.0, 1.0, 0.0] } else { [0.0, 0.0, 1.0] };
        let fov = 2.0 * (1.1 / distance_rel).clamp(-1.0, 1.0).asin();
        // As `Camera::look_at`: z toward the target, y (down) is −up made orthogonal to
        // it, x = y × z.
        let z = normalise(std::array::from_fn(|k| centre[k] - eye[k])).ok_or("the eye is at the centre")?;
        let y = normalise(std::array::from_fn(|k| -up[k] + z[k] * dot(up, z))).ok_or("up is parallel to the view")?;
        let x = [y[1] * z[2] - y[2] * z[1], y[2] * z[0] - y[0] * z[2], y[0] * z[1] - y[1] * z[0]];
        let focal_px = 0.5 * height_px as f64 / (0.5 * fov).tan();
        let near_m = ((distance_rel - 1.0) * bounds.radius_m * 0.9).max(0.01 * bounds.radius_m);
        let far_m = (distance_rel + 1.0) * bounds.radius_m * 1.1;
        Ok(OrbitCamera { width_px, height_px, eye_m: eye, axes: [x, y, z], focal_px, near_m, far_m })
    }

    /// Object frame → clip space, column-major (WGSL's `mat4x4<f32>`). Pixel `(c, r)`'s
    /// centre, at framebuffer `(c + ½, r + ½)`, is the camera ray through `(c, r)` with
    /// the principal point at `((w − 1)/2, (h − 1)/2)`; depth 0 at `near_m`, 1 at `far_m`.
    pub fn clip_from_object(&self) -> [[f32; 4]; 4] {
        let [x, y, z] = self.axes;
        let e = self.eye_m;
        let sx = 2.0 * self.focal_px / self.width_px as f64;
        let sy = -2.0 * self.focal_px / self.height_px as f64;
        let (n, f) = (self.near_m, self.far_m);
        let a = f / (f - n);
        let b = -f * n / (f - n);
        // Rows of the 4×4 acting on (p, 1): camera coordinates are axes · (p − e).
        let rows = [
            [sx * x[0], sx * x[1], sx * x[2], -sx * dot(x, e)],
            [sy * y[0], sy * y[1], sy * y[2], -sy * dot(y, e)],
            [a * z[0], a * z[1], a * z[2], -a * dot(z, e) + b],
            [z[0], z[1], z[2], -dot(z, e)],
        ];
        std::array::from_fn(|col| std::array::from_fn(|row| rows[row][col] as f32))
    }

    /// Where a point of the object's frame appears, in pixels (centres at integers).
    pub fn project(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        let d = std::array::from_fn(|k| p[k] - self.eye_m[k]);
        let [x, y, z] = self.axes.map(|a| dot(a, d));
        (z > 0.0).then(|| [self.focal_px * x / z + (self.width_px as f64 - 1.0) / 2.0, self.focal_px * y / z + (self.height_px as f64 - 1.0) / 2.0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_matrix_puts_a_projected_point_at_its_pixel_centre() {
        let bounds = Bounds { centre_m: [0.1, -0.2, 0.3], radius_m: 0.5 };
        let cam = OrbitCamera::new(bounds, OrbitView { azimuth_rad: 0.7, elevation_rad: 0.4, distance_rel: 3.0 }, 160, 90).unwrap();
        let m = cam.clip_from_object();
        for p in [[0.1, -0.2, 0.3], [0.4, 0.0, 0.1], [-0.1, -0.5, 0.6]] {
            let px = cam.project(p).unwrap();
            let clip: [f64; 4] = std::array::from_fn(|r| (0..4).map(|c| m[c][r] as f64 * if c < 3 { p[c] } else { 1.0 }).sum());
            let (nx, ny, nz) = (clip[0] / clip[3], clip[1] / clip[3], clip[2] / clip[3]);
            // Framebuffer coordinates; pixel c's centre is at c + 0.5.
            let fx = (nx + 1.0) / 2.0 * 160.0 - 0.5;
            let fy = (1.0 - ny) / 2.0 * 90.0 - 0.5;
            assert!((fx - px[0]).abs() < 1e-3 && (fy - px[1]).abs() < 1e-3, "{p:?}: {fx},{fy} against {px:?}");
            assert!(nz > 0.0 && nz < 1.0);
        }
        // The centre is on the optical axis.
        let c = cam.project(bounds.centre_m).unwrap();
        assert!((c[0] - 79.5).abs() < 1e-9 && (c[1] - 44.5).abs() < 1e-9);
    }
}
