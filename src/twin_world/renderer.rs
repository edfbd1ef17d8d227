//! `TwinRenderer`: the twin cameras' `SceneRenderer` over a prepared rig world. It keeps
//! the pose caches of the last few (camera, pose) pairs, renders uniform frames from one
//! full-white render per pose (mod.rs), box-filters pixel frames to the decimated
//! projector, and carries the frame code's light: its cells in the flare, the witness
//! card drawn over each camera's image (code_light.rs).

use nalgebra::Isometry3;
use std::sync::{Arc, Mutex};
use vilcap_api::{FrameContent, ProjectorFrame};
use vilcap_scene::calibration::Channel;
use vilcap_twin::devices::{RenderRequest, SceneRenderer};
use vilcap_twin::rig::{DriveFrame, OwnedPoseCache, PreparedRig, RigImage, RigRenderOptions, RigWorld, ScreenRadiance};
use vilcap_twin::sensor::Image;

use super::code_light::CodeLight;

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
    /// The frame code's cells and card; `None`: the rig shows no code.
    code: Option<CodeLight>,
    /// Each cell's share of the projector's pixels (the flare's weights).
    cell_shares: Vec<f64>,
}

impl TwinRenderer {
    /// `world` with its projector already decimated by `options.projector_decimation`
    /// (`rig_world`); the frame code's light (`code_light`; its cells are added to the
    /// world's intercepted pixels here, so the flare and the screen always agree on
    /// them); `psf_sigma_px` per camera (0: none); the engine's projector size; the
    /// object's reference point in the rig frame at pan = tilt = 0 (for the unit).
    pub fn new(
        mut world: RigWorld,
        code: Option<CodeLight>,
        options: &TwinRenderOptions,
        psf_sigma_px: &[f64],
        projector_full_px: (u32, u32),
        reference_point_world_m: [f64; 3],
    ) -> Result<TwinRenderer, String> {
        let cameras = world.cameras.len();
        let decimation = options.projector_decimation.max(1);
        if let Some(code) = &code {
            world.projector.intercepted.extend(code.intercepted(decimation));
            if code.views.len() != cameras {
                return Err(format!("the frame code has {} camera views; the twin's world has {cameras} cameras", code.views.len()));
            }
        }
        let cell_shares = code.as_ref().map_or_else(Vec::new, |c| c.cell_shares(projector_full_px));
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
            decimation,
            projector_full_px,
            white_reference_rel,
            white_factor: [0.0; 3],
            full_white,
            poses: Mutex::new(Vec::new()),
            capacity: options.pose_caches.max(1),
            code,
            cell_shares,
        };
        // The full-white screen light has every pixel at 1, the cells included.
        r.white_factor = r.uniform_factor([1.0; 3], &vec![1.0; r.cell_shares.len()]);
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

    /// `b_c = (M g(v))_c + (M leak)_c + k_flare · mean_c` for uniform content `v` with
    /// the code cells at `cell_drives` (every primary), where the flare's mean over all
    /// projector pixels is `(1 − Σ s_i) M g(v) + Σ s_i M g(d_i)` (s_i: cell i's share);
    /// the switches applied. The cells' own screen light is not in it: their G is 0.
    fn uniform_factor(&self, v: [f64; 3], cell_drives: &[f32]) -> [f64; 3] {
        let p = &self.rig.world().projector;
        let channels = [Channel::Red, Channel::Green, Channel::Blue];
        let m = &p.mixing_camera_from_projector;
        let light = |x: [f64; 3]| -> [f64; 3] {
            let g: [f64; 3] = std::array::from_fn(|k| p.response.forward(channels[k], x[k]));
            std::array::from_fn(|r| m[r][0] * g[0] + m[r][1] * g[1] + m[r][2] * g[2])
        };
        let content = light(v);
        let black = if p.black_enabled { light_of_leak(m, p.black_leak_rel) } else { [0.0; 3] };
        let mut mean = content.map(|c| c * (1.0 - self.cell_shares.iter().sum::<f64>()));
        for (s, d) in self.cell_shares.iter().zip(cell_drives) {
            let cell = light([*d as f64; 3]);
            for c in 0..3 {
                mean[c] += s * cell[c];
            }
        }
        let flare = if p.flare.enabled { p.flare.fraction_rel } else { 0.0 };
        std::array::from_fn(|c| content[c] + black[c] + flare * mean[c])
    }

    /// The cells' drives for a request: the shown frame's code while the code light is
    /// on; dark for a blank projector or with the code light off.
    fn cell_drives(&self, request: &RenderRequest<'_>) -> Vec<f32> {
        let code = request.screen.filter(|_| request.code_light).map(|f| f.frame_code);
        self.code.as_ref().map_or_else(Vec::new, |c| c.cell_drives(code))
    }

    /// Pixels of camera `camera` whose centre sees the object at this pose (from the
    /// pose's full-white render).
    pub fn object_mask(&self, camera: usize, world_from_board: &Isometry3<f64>) -> Result<Vec<bool>, String> {
        Ok(self.pose_entry(camera, world_from_board)?.1.object_mask.clone())
    }

    /// The frame code's light, if the rig shows a code.
    pub fn code_light(&self) -> Option<&CodeLight> {
        self.code.as_ref()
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
    /// light: per block and primary `g⁻¹(mean g(v))`. Pixels in a code cell carry the
    /// cell's drive instead of the frame's content (what the projector emits there:
    /// it reaches the flare, not the screen).
    fn drive_frame(&self, frame: &ProjectorFrame, pixels: &[f32], cell_drives: &[f32]) -> Result<DriveFrame, String> {
        let (fw, fh) = self.projector_full_px;
        if (frame.width, frame.height) != (fw, fh) || pixels.len() != (fw * fh * 3) as usize {
            return Err(format!("a projector frame of {} × {} px ({} values); the projector is {fw} × {fh}", frame.width, frame.height, pixels.len()));
        }
        let cells = CellLookup::new(self.code.as_ref(), cell_drives);
        let drive_at = |x: u32, y: u32, c: usize| -> f64 {
            let v = cells.drive(x, y).unwrap_or(pixels[((y * fw + x) * 3) as usize + c]);
            (v as f64).clamp(0.0, 1.0)
        };
        let d = self.decimation;
        let (w, h) = (fw / d, fh / d);
        if d == 1 {
            let drive_rgb = (0..fh).flat_map(|y| (0..fw).map(move |x| (x, y))).map(|(x, y)| std::array::from_fn(|c| drive_at(x, y, c))).collect();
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
                        for (c, s) in sum.iter_mut().enumerate() {
                            *s += response.forward(channels[c], drive_at(x, y, c));
                        }
                    }
                }
                drive_rgb.push(std::array::from_fn(|c| response.inverse(channels[c], sum[c] / n).drive));
            }
        }
        Ok(DriveFrame::Image { width_px: w, height_px: h, drive_rgb })
    }

    /// The camera's image in its units, with the witness card drawn over it.
    fn to_image(&self, camera: usize, radiance_rel: impl Iterator<Item = [f64; 3]>, width: u32, height: u32, cell_drives: &[f32]) -> Result<Image<[f64; 3]>, String> {
        let s = 1.0 / self.white_reference_rel;
        let mut pixels: Vec<[f64; 3]> = radiance_rel.map(|v| v.map(|c| c * s)).collect();
        if let Some(code) = &self.code {
            let p = &self.rig.world().projector;
            let leak = p.black_enabled.then_some(p.black_leak_rel);
            code.paint_card(camera, width, &mut pixels, |i| code.card_radiance(&p.response, leak, cell_drives.get(i).copied().unwrap_or(0.0)));
        }
        Image::new(width, height, pixels).map_err(|e| e.to_string())
    }
}

fn light_of_leak(m: &[[f64; 3]; 3], leak: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| m[r][0] * leak[0] + m[r][1] * leak[1] + m[r][2] * leak[2])
}

/// Which code cell a full-resolution projector pixel is in, fast: most pixels are
/// outside the cells' bounding box and need no search.
struct CellLookup<'a> {
    layout: Option<&'a vilcap_api::FrameCodeLayout>,
    drives: &'a [f32],
    /// [x0, x1) × [y0, y1) around every cell.
    bounds: [u32; 4],
}

impl<'a> CellLookup<'a> {
    fn new(code: Option<&'a CodeLight>, drives: &'a [f32]) -> CellLookup<'a> {
        let layout = code.map(|c| &c.layout);
        let cells = layout.map_or(&[][..], |l| &l.cells[..]);
        let bounds = cells.iter().fold([u32::MAX, 0, u32::MAX, 0], |b, c| [b[0].min(c.x), b[1].max(c.x + c.width), b[2].min(c.y), b[3].max(c.y + c.height)]);
        CellLookup { layout, drives, bounds }
    }

    fn drive(&self, x: u32, y: u32) -> Option<f32> {
        let [x0, x1, y0, y1] = self.bounds;
        if x < x0 || x >= x1 || y < y0 || y >= y1 {
            return None;
        }
        let cell = self.layout?.cell_at(x, y)?;
        Some(self.drives.get(cell).copied().unwrap_or(0.0))
    }
}

impl SceneRenderer for TwinRenderer {
    fn render(&self, request: &RenderRequest<'_>) -> Result<Image<[f64; 3]>, String> {
        let (cache, white) = self.pose_entry(request.camera_index, request.world_from_board)?;
        let cells = self.cell_drives(request);
        let uniform = match request.screen.map(|f| &f.content) {
            None => Some([0.0; 3]),
            Some(FrameContent::Uniform(v)) => Some(v.map(|c| (c as f64).clamp(0.0, 1.0))),
            Some(FrameContent::Pixels(_)) => None,
        };
        if let Some(v) = uniform {
            // The white render has G = 0 (or reduced) on the cells already, so scaling it
            // is exact with the code on too.
            let b = self.uniform_factor(v, &cells);
            let scale: [f64; 3] = std::array::from_fn(|c| b[c] / self.white_factor[c]);
            let radiance = white.radiance_rel.iter().map(|l| std::array::from_fn(|c| l[c] * scale[c]));
            return self.to_image(request.camera_index, radiance, white.width_px, white.height_px, &cells);
        }
        let (Some(frame), Some(FrameContent::Pixels(pixels))) = (request.screen, request.screen.map(|f| &f.content)) else {
            return Err("unreachable: a pixel frame without its pixels".into());
        };
        let drive = self.drive_frame(frame, pixels, &cells)?;
        let screen: ScreenRadiance = self.rig.screen_radiance(&drive).map_err(|e| format!("the frame's screen light: {e}"))?;
        let image = cache.render_frame(&screen).map_err(|e| format!("rendering the frame: {e}"))?;
        self.to_image(request.camera_index, image.radiance_rel.into_iter(), image.width_px, image.height_px, &cells)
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
