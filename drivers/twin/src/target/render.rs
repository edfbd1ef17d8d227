//! The reflectance image of a target: each pixel's footprint on the target's plane,
//! box-filtered exactly over the print, then the optics' PSF.

use super::error::{parameter, TargetError};
use super::lens::LensMap;
use super::texture::TargetTexture;
use crate::rig::vecm::gauss_mass;
use crate::sensor::Image;
use nalgebra::{Isometry3, Point3, Vector3};
use vilcap_scene::calibration::CameraIntrinsics;

/// How far the PSF kernel reaches, in σ: the mass beyond 4σ is 6·10⁻⁵ and is given back
/// by normalising the kernel.
const PSF_REACH_SIGMAS: f64 = 4.0;

#[derive(Debug, Clone, PartialEq)]
pub struct TargetRenderOptions {
    /// σ of the optics' Gaussian PSF, pixels (0: none).
    pub psf_sigma_px: f64,
    /// Worker threads (0 counts as 1); the image does not depend on it.
    pub threads: usize,
}

/// The reflectance each pixel sees of `texture` at `camera_from_target`
/// (`p_camera = camera_from_target · p_target`, the print on the target's `z = 0`).
/// A pixel whose footprint does not lie wholly in front of the camera on the plane sees
/// the background.
pub fn render_target(
    intrinsics: &CameraIntrinsics,
    lens: &LensMap,
    camera_from_target: &Isometry3<f64>,
    texture: &TargetTexture,
    options: &TargetRenderOptions,
) -> Result<Image<f64>, TargetError> {
    if lens.intrinsics() != intrinsics {
        return Err(TargetError::LensMismatch);
    }
    texture.validate()?;
    if !(options.psf_sigma_px.is_finite() && options.psf_sigma_px >= 0.0) {
        return Err(parameter("psf_sigma_px", options.psf_sigma_px, "must be finite and not negative"));
    }
    let (w, h) = (intrinsics.image_width_px, intrinsics.image_height_px);
    let plane = Plane::new(camera_from_target);
    let mut pixels = vec![0.0; w as usize * h as usize];
    let threads = options.threads.clamp(1, h as usize);
    let rows_per_chunk = (h as usize).div_ceil(threads);
    std::thread::scope(|scope| -> Result<(), TargetError> {
        let mut workers = Vec::new();
        for (chunk, out) in pixels.chunks_mut(rows_per_chunk * w as usize).enumerate() {
            let plane = &plane;
            let worker = std::thread::Builder::new()
                .spawn_scoped(scope, move || {
                    for (k, value) in out.iter_mut().enumerate() {
                        let (x, y) = ((k % w as usize) as u32, (chunk * rows_per_chunk + k / w as usize) as u32);
                        *value = pixel_reflectance(lens, plane, texture, x, y);
                    }
                })
                .map_err(|e| TargetError::Thread(e.to_string()))?;
            workers.push(worker);
        }
        for worker in workers {
            worker.join().map_err(|_| TargetError::Thread("a render thread panicked".into()))?;
        }
        Ok(())
    })?;
    let image = Image::new(w, h, pixels)?;
    if options.psf_sigma_px > 0.0 {
        Ok(blur(&image, options.psf_sigma_px)?)
    } else {
        Ok(image)
    }
}

/// The target's plane in the camera frame, and the way back to the target frame.
struct Plane {
    target_from_camera: Isometry3<f64>,
    normal: Vector3<f64>,
    /// `normal · origin`: the plane is `normal · p = offset`.
    offset: f64,
}

impl Plane {
    fn new(camera_from_target: &Isometry3<f64>) -> Plane {
        let normal = camera_from_target.rotation * Vector3::z();
        let offset = normal.dot(&camera_from_target.translation.vector);
        Plane { target_from_camera: camera_from_target.inverse(), normal, offset }
    }

    /// Where the ray through normalised point `n` meets the plane, in target (x, y);
    /// `None` if it meets it behind the camera or not at all.
    fn hit(&self, n: [f64; 2]) -> Option<[f64; 2]> {
        let d = Vector3::new(n[0], n[1], 1.0);
        let along = self.normal.dot(&d);
        if along == 0.0 {
            return None;
        }
        let s = self.offset / along;
        if !(s > 0.0 && s.is_finite()) {
            return None;
        }
        let p = self.target_from_camera * Point3::from(d * s);
        Some([p.x, p.y])
    }
}

fn pixel_reflectance(lens: &LensMap, plane: &Plane, texture: &TargetTexture, x: u32, y: u32) -> f64 {
    // Corners in order around the pixel, so the footprint is a simple quadrilateral.
    let corners = [(x, y), (x + 1, y), (x + 1, y + 1), (x, y + 1)];
    let mut quad = [[0.0; 2]; 4];
    for (q, (i, j)) in quad.iter_mut().zip(corners) {
        match plane.hit(lens.corner(i, j)) {
            Some(p) => *q = p,
            None => return texture.background_reflectance,
        }
    }
    texture.mean_over(&quad)
}

/// The pixel-integrated Gaussian's weights, normalised to sum to 1.
fn kernel(sigma_px: f64) -> Vec<f64> {
    let reach = (PSF_REACH_SIGMAS * sigma_px).ceil() as i64;
    let mut k: Vec<f64> = (-reach..=reach).map(|d| gauss_mass(d as f64 - 0.5, d as f64 + 0.5, sigma_px)).collect();
    let sum: f64 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= sum);
    k
}

/// Separable blur, rows then columns, the edge pixel replicated beyond the image (a flat
/// field stays flat).
fn blur(image: &Image<f64>, sigma_px: f64) -> Result<Image<f64>, TargetError> {
    let k = kernel(sigma_px);
    let reach = (k.len() / 2) as i64;
    let (w, h) = (image.width() as i64, image.height() as i64);
    let src = image.pixels();
    let at = |x: i64, y: i64| src[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
    let mut rows = vec![0.0; src.len()];
    for y in 0..h {
        for x in 0..w {
            rows[(y * w + x) as usize] = k.iter().enumerate().map(|(t, wt)| wt * at(x + t as i64 - reach, y)).sum();
        }
    }
    let at_rows = |x: i64, y: i64| rows[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
    let mut out = vec![0.0; src.len()];
    for y in 0..h {
        for x in 0..w {
            out[(y * w + x) as usize] = k.iter().enumerate().map(|(t, wt)| wt * at_rows(x, y + t as i64 - reach)).sum();
        }
    }
    Ok(Image::new(image.width(), image.height(), out)?)
}
