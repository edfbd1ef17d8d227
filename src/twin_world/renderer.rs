//! `TwinRenderer`: the twin cameras' `SceneRenderer` over a prepared rig world. It keeps
//! the pose caches of the last few (camera, pose) pairs, renders uniform frames from one
//! full-white render per pose (mod.rs), and box-filters pixel frames to the decimated
//! projector.

use nalgebra::Isometry3;
use std::sync::{Arc, Mutex};
use vilcap_api::{FrameContent, ProjectorFrame};
use vilcap_scene::calibration::Channel;
use vilcap_twin::devices::{RenderRequest, SceneRenderer};
use vilcap_twin::rig::{DriveFrame, OwnedPoseCache, PreparedRig, RigImage, RigRenderOptions, RigWorld, ScreenRadiance};
use vilcap_twin::sensor::Image;

/// How the twin renders.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinRenderOptions {
    /// The projector is rendered at 1/this of its resolution per axis (1: every pixel).
    pub projector_decimation: u32,
    /// The renderer's options (per camera, the PSF is set from the camera's optics).
    pub render: RigRenderOptions,
    /// (camera, pose) caches kept: the engine's frames of one pose come together, and a
    /// second slot covers two cameras or the ambient check at the previous pose.
    pub pose_caches: usize,
}

impl TwinRenderOptions {
    /// The dry run's preset: the projector at 1/4 resolution, the renderer's coarse preset.
    pub fn dry_run() -> TwinRenderOptions {
        TwinRenderOptions { projector_decimation: 4, render: RigRenderOptions::dry_run(), pose_caches: 2 }
    }

    /// Every projector pixel, the renderer's default accuracy.
    pub fn full() -> TwinRenderOptions {
        TwinRenderOptions { projector_decimation: 1, render: RigRenderOptions::default(), pose_caches: 2 }
    }
}

struct PoseEntry {
    camera: usize,
    pose_bits: [u64; 7],
    cache: Arc<OwnedPoseCache>,
    /// The full-white frame's render, in the renderer's units.
    white: Arc<RigImage>,
}

pub struct TwinRenderer {
    rig: Arc<PreparedRig>,
    /// Per camera.
    options: Vec<RigRenderOptions>,
    decimation: u32,
    /// The engine's projector size (frames arrive at it).
    projector_full_px: (u32, u32),
    /// The renderer's radiance of a white Lambertian object under the full-white frame.
    white_reference_rel: f64,
    /// `b(1)` per camera channel: the screen light factor of the full-white frame.
    white_factor: [f64; 3],
    /// The full-white frame's screen light, rendered once per pose.
    full_white: ScreenRadiance,
    poses: Mutex<Vec<PoseEntry>>,
    capacity: usize,
}

impl TwinRenderer {
    /// `world` with its projector already decimated by `options.projector_decimation`
    /// (`rig_world`); `psf_sigma_px` per camera (0: none); the engine's projector size;
    /// the object's reference point in the rig frame at pan = tilt = 0 (for the unit).
    pub fn new(
        world: RigWorld,
        options: &TwinRenderOptions,
        psf_sigma_px: &[f64],
        projector_full_px: (u32, u32),
        reference_point_world_m: [f64; 3],
    ) -> Result<TwinRenderer, String> {
        let cameras = world.cameras.len();
        let rig = Arc::new(PreparedRig::new(world).map_err(|e| format!("the twin's world: {e}"))?);
        let per_camera = (0..cameras)
            .map(|i| {
                let sigma = psf_sigma_px.get(i).copied().unwrap_or(0.0);
                RigRenderOptions { psf_sigma_px: (sigma > 0.0).then_some(sigma), ..options.render.clone() }
            })
            .collect();
        let full_white = rig.screen_radiance(&DriveFrame::Uniform([1.0; 3])).map_err(|e| format!("the twin's full-white screen: {e}"))?;
        let white_reference_rel = white_patch_radiance(&rig, &full_white, reference_point_world_m);
        if !(white_reference_rel > 0.0 && white_reference_rel.is_finite()) {
            return Err(format!("the twin's screen sends no light to the object's reference point ({white_reference_rel})"));
        }
        let mut r = TwinRenderer {
            rig,
            options: per_camera,
            decimation: options.projector_decimation.max(1),
            projector_full_px,
            white_reference_rel,
            white_factor: [0.0; 3],
            full_white,
            poses: Mutex::new(Vec::new()),
            capacity: options.pose_caches.max(1),
        };
        r.white_factor = r.uniform_factor([1.0; 3]);
        if !r.white_factor.iter().all(|f| *f > 0.0) {
            return Err(format!("the twin's full-white frame has no light in some camera channel ({:?})", r.white_factor));
        }
        Ok(r)
    }

    /// The renderer's radiance that stands for 1 (mod.rs, Units).
    pub fn white_reference_rel(&self) -> f64 {
        self.white_reference_rel
    }

    pub fn prepared(&self) -> &Arc<PreparedRig> {
        &self.rig
    }

    /// `b_c(v) = (1 + k_flare)(M g(v))_c + (M leak)_c` (the switches applied).
    fn uniform_factor(&self, v: [f64; 3]) -> [f64; 3] {
        let p = &self.rig.world().projector;
        let channels = [Channel::Red, Channel::Green, Channel::Blue];
        let g: [f64; 3] = std::array::from_fn(|k| p.response.forward(channels[k], v[k]));
        let m = &p.mixing_camera_from_projector;
        let mv = |x: [f64; 3]| -> [f64; 3] { std::array::from_fn(|r| m[r][0] * x[0] + m[r][1] * x[1] + m[r][2] * x[2]) };
        let light = mv(g);
        let black = if p.black_enabled { mv(p.black_leak_rel) } else { [0.0; 3] };
        let flare = if p.flare.enabled { p.flare.fraction_rel } else { 0.0 };
        std::array::from_fn(|c| (1.0 + flare) * light[c] + black[c])
    }

    /// The pose's cache and its full-white render, built on first use.
    fn pose_entry(&self, camera: usize, world_from_board: &Isometry3<f64>) -> Result<(Arc<OwnedPoseCache>, Arc<RigImage>), String> {
        let bits = pose_bits(world_from_board);
        let mut poses = self.poses.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(i) = poses.iter().position(|e| e.camera == camera && e.pose_bits == bits) {
            let entry = poses.remove(i);
            let out = (entry.cache.clone(), entry.white.clone());
            poses.push(entry);
            return Ok(out);
        }
        let options = self.options.get(camera).ok_or_else(|| format!("the twin has no camera {camera}"))?;
        let cache = Arc::new(self.rig.prepare_pose_owned(camera, world_from_board, options).map_err(|e| format!("preparing the pose: {e}"))?);
        let white = Arc::new(cache.render_frame(&self.full_white).map_err(|e| format!("rendering the full-white frame: {e}"))?);
        if poses.len() >= self.capacity {
            poses.remove(0);
        }
        poses.push(PoseEntry { camera, pose_bits: bits, cache: cache.clone(), white: white.clone() });
        Ok((cache, white))
    }

    /// A pixel frame at the engine's projector size, box-filtered to the renderer's in
    /// light: per block and primary `g⁻¹(mean g(v))`.
    fn drive_frame(&self, frame: &ProjectorFrame, pixels: &[f32]) -> Result<DriveFrame, String> {
        let (fw, fh) = self.projector_full_px;
        if (frame.width, frame.height) != (fw, fh) || pixels.len() != (fw * fh * 3) as usize {
            return Err(format!("a projector frame of {} × {} px ({} values); the projector is {fw} × {fh}", frame.width, frame.height, pixels.len()));
        }
        let d = self.decimation;
        let (w, h) = (fw / d, fh / d);
        if d == 1 {
            let drive_rgb = pixels.chunks_exact(3).map(|p| [p[0] as f64, p[1] as f64, p[2] as f64].map(|v| v.clamp(0.0, 1.0))).collect();
            return Ok(DriveFrame::Image { width_px: w, height_px: h, drive_rgb });
        }
        let response = &self.rig.world().projector.response;
        let channels = [Channel::Red, Channel::Green, Channel::Blue];
        let n = (d * d) as f64;
        let mut drive_rgb = Vec::with_capacity((w * h) as usize);
        for by in 0..h {
            for bx in 0..w {
                let mut sum = [0.0f64; 3];
                for y in by * d..(by + 1) * d {
                    for x in bx * d..(bx + 1) * d {
                        let i = ((y * fw + x) * 3) as usize;
                        for (c, s) in sum.iter_mut().enumerate() {
                            *s += response.forward(channels[c], (pixels[i + c] as f64).clamp(0.0, 1.0));
                        }
                    }
                }
                drive_rgb.push(std::array::from_fn(|c| response.inverse(channels[c], sum[c] / n).drive));
            }
        }
        Ok(DriveFrame::Image { width_px: w, height_px: h, drive_rgb })
    }

    fn to_image(&self, radiance_rel: impl Iterator<Item = [f64; 3]>, width: u32, height: u32) -> Result<Image<[f64; 3]>, String> {
        let s = 1.0 / self.white_reference_rel;
        Image::new(width, height, radiance_rel.map(|v| v.map(|c| c * s)).collect()).map_err(|e| e.to_string())
    }
}

impl SceneRenderer for TwinRenderer {
    fn render(&self, request: &RenderRequest<'_>) -> Result<Image<[f64; 3]>, String> {
        let (cache, white) = self.pose_entry(request.camera_index, request.world_from_board)?;
        let uniform = match request.screen.map(|f| &f.content) {
            None => Some([0.0; 3]),
            Some(FrameContent::Uniform(v)) => Some(v.map(|c| (c as f64).clamp(0.0, 1.0))),
            Some(FrameContent::Pixels(_)) => None,
        };
        if let Some(v) = uniform {
            let b = self.uniform_factor(v);
            let scale: [f64; 3] = std::array::from_fn(|c| b[c] / self.white_factor[c]);
            return self.to_image(white.radiance_rel.iter().map(|l| std::array::from_fn(|c| l[c] * scale[c])), white.width_px, white.height_px);
        }
        let (Some(frame), Some(FrameContent::Pixels(pixels))) = (request.screen, request.screen.map(|f| &f.content)) else {
            return Err("unreachable: a pixel frame without its pixels".into());
        };
        let drive = self.drive_frame(frame, pixels)?;
        let screen: ScreenRadiance = self.rig.screen_radiance(&drive).map_err(|e| format!("the frame's screen light: {e}"))?;
        let image = cache.render_frame(&screen).map_err(|e| format!("rendering the frame: {e}"))?;
        self.to_image(image.radiance_rel.into_iter(), image.width_px, image.height_px)
    }
}

fn pose_bits(pose: &Isometry3<f64>) -> [u64; 7] {
    let t = pose.translation.vector;
    let q = pose.rotation.coords;
    [t.x, t.y, t.z, q.x, q.y, q.z, q.w].map(f64::to_bits)
}

/// The radiance of a white Lambertian patch at `o` (rig frame) facing the screen's
/// irradiance, under `screen`: `|E⃗| / π` with `E⃗ = Σ_p L(p) (n_s·(−ω_p))⁺ A_p / r_p² ω_p`,
/// L the mean over channels. Every pixel is in front of the patch when it faces `E⃗`
/// for a screen on one side of the object, so this is the patch's whole irradiance.
fn white_patch_radiance(rig: &PreparedRig, screen: &ScreenRadiance, o: [f64; 3]) -> f64 {
    let mut e = [0.0f64; 3];
    for (f, l) in rig.footprints().pixels.iter().zip(&screen.radiance_rel) {
        let Some(f) = f else { continue };
        let d: [f64; 3] = std::array::from_fn(|k| f.centre_m[k] - o[k]);
        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if r2.is_nan() || r2 <= 0.0 {
            continue;
        }
        let r = r2.sqrt();
        let omega = d.map(|x| x / r);
        let cos_s = -(f.normal[0] * omega[0] + f.normal[1] * omega[1] + f.normal[2] * omega[2]);
        if cos_s <= 0.0 {
            continue;
        }
        let lum = (l[0] + l[1] + l[2]) / 3.0;
        let w = lum * cos_s * f.area_m2 / r2;
        for k in 0..3 {
            e[k] += w * omega[k];
        }
    }
    (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt() / std::f64::consts::PI
}
