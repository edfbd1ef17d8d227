//! Mirrored-sphere ray calibration on the twin (issue #6, the seed's §5.2.2):
//! `vilcap_calibrate::calibrate_sphere_rays` judged against the screen points the twin's
//! compositor uses (`PreparedRig::true_calibration` of the lab rig, `RigWorld::default`).
//!
//! **The setup.** Before the object is placed, a chrome sphere (`MirrorSphere::chrome`,
//! radius `SPHERE_RADIUS_M`) sits fixed in `W` at the object's reference point `o`. A
//! calibration camera at cam0's place (below the screen, looking back at `o`) with a
//! long lens (`DISC_RADIUS_PX` for the sphere's disc; a 1600 × 1600 pinhole, its model
//! and pose given — calibrated separately) sees it. Only regions of interest are
//! rendered: the screen's reflection (the disc's centre ± 0.62 of its radius) for the
//! blocks, the whole disc for the outline. Every image goes through the reference
//! 12-bit sensor with photon, dark and read noise, the exposure set once from the
//! brightest frame (70 % of full scale).
//!
//! **The blocks.** A 9 × 9 grid of 9 × 9 projector-pixel blocks over the part of the
//! projector that lands on the screen (the twin's projector overscans it); one frame
//! lights all 81, then 7 frames light the blocks whose index has that bit set
//! (`decode_blocks`). Screen radiance through the twin's physical screen (its black
//! light, flare and spreading on; `screen_radiance`), the sphere through the near-field
//! renderer's exact footprint integration (`mirror_cells_per_axis` 4, PSF σ 1 px).
//!
//! **The outline.** The rig renderer's room is black, so the limb image is drawn here:
//! the sphere under a uniform room light (its conductor Fresnel, `conductor_fresnel`, at
//! each pixel's incidence, so it brightens toward the rim) against a dark backdrop (5 %
//! of it), each pixel the exact area mean (8 × 8 sub-samples on the pixels the limb
//! crosses), a Gaussian PSF σ 0.7 px, then the same sensor. Simplified: the room's light
//! is taken as the same from every direction the sphere reflects, so the thin rim that
//! would mirror the backdrop itself is not drawn dark. The Fresnel brightening is what
//! is left of the limb fit's bias (`sphere_centre_error_mm`, ≈ 0.7 mm, mostly along
//! the line of sight: the outline ≈ 0.2 px wide of the truth).
//!
//! **Judged.** For every projector pixel of a 4 px grid inside the rectangle the used
//! blocks span that lands on the screen, the angle seen from `o` between the fitted
//! `s(p)` and the truth's; RMS over them. All blocks of this rig meet the sphere within
//! 40° of incidence, so the rim rule (75°) masks none of them and the judged region is
//! the grid's; `sphere_unmasked_share` is the share of the segmented disc's pixels the
//! rule keeps on the fitted sphere.
//! - `sphere_ray_rms_deg_given_pose`: the sphere's true centre and radius, the true
//!   screen plane;
//! - `sphere_ray_rms_deg`: the centre from the limb fit, the plane as the planar
//!   calibration would give it — the true plane moved by its 1 mm bound
//!   (`screen_point_error_mm`) along its normal and turned by 0.05°
//!   (`PLANE_SHIFT_M`, `PLANE_TURN_RAD`; the planar fit itself is not rerun here);
//! - the seed's Table 5.1: the end-to-end figure with the radius given off by −2, −1,
//!   +1, +2 % (limb fit and reflection both use the wrong radius).
//!
//! **The screen flat field** (`flat_field_rel_error`, `measure_screen_flat`,
//! `vilcap_calibrate::fit_screen_flat_field`). The same camera and sphere, frames of
//! their own. The sphere shrinks the screen to ≈ 190 × 135 camera px (4–6 projector px
//! per camera px, ≈ 6 mm of screen per camera px): a 9 px block of the ray grid images
//! to ≈ 2 × 2 px, no pixel of which sees only the block. So the flat field's blocks are
//! sized from the geometry: rows of square white blocks from the top of the on-screen
//! projector, each row's side such that its narrowest predicted image is
//! `FLAT_IMAGE_MIN_PX` (11) camera px across (69–93 px here), a third of a side apart,
//! as many per row as fit wholly on the screen (52 here); lit in four phases (column
//! and row parity: blocks lit together are two blocks apart, and a block that would
//! still reach into another's window is not shown), each phase's frame exposed
//! `FLAT_EXPOSURES` (4) times, one exposure setting for all (70 % of full scale at the
//! brightest). Each block's image is predicted from the fitted dense map and the
//! sphere's centre from its outline (`sphere_image_px`: no code frames are needed) and
//! read in a window of its own size there (`block_signal`): found if its centroid is
//! within `FLAT_MATCH_PX` of the prediction; its signal is the mean of its image's core
//! (the image at half height, eroded by 3 px for the PSF and the pixel: a mirror
//! conserves radiance, so those pixels read `F(θ) · L_s` whatever the magnification),
//! averaged over the exposures; a core under 3 × 3 px is left out and counted. The map
//! is `log G` as a cubic in the projector's coordinates, Fresnel-corrected per block
//! for the sphere's chrome (`SphereMaterial { n, k }` of the twin's `MirrorSphere`,
//! whose renderer applies the same exact conductor Fresnel per mirror cell).
//!
//! **Judged** against the twin's true `G` (`true_calibration().screen_flat_field`),
//! both normalised to mean 1 over the judged pixels: every projector pixel of the map's
//! extent (the used blocks' centres ± half a block) that the truth lights, which is
//! `flat_field_judged_share` (≈ 93 %) of the lit screen, bounded ≥ 80 %.
//! `flat_field_rel_error` is the RMS of the relative difference from the truth averaged
//! over a block (the median block's square, its lit pixels) about each pixel: the
//! screen's texture (`ScreenReflectance`: 3 mm and 21 mm cells, ±4 %) is at or below a
//! camera pixel's footprint on the screen (≈ 6 mm) and far below a block, so no
//! measurement through this sphere can hold it; `flat_field_texture_rel_rms` (the truth against its own block average,
//! ≈ 1.7 %) is that floor, and `flat_field_rel_error_pixel` the difference pixel by
//! pixel (≈ the floor: the texture is all of it). `flat_field_rel_error_uncorrected`:
//! the same blocks without the Fresnel correction (this rig's blocks meet the sphere
//! within 30°, where chrome's `F` changes by 0.2 %).
//!
//! **Shared.** `sphere_rig` (any rig's world, the sphere at a point, the camera at a
//! place), `measure_sphere` (the frames, the outline fit and the ray fit onto a given
//! plane), `measure_limb` and `measure_screen_flat` use nothing of the truth: the
//! wizard's sphere and screen-flat-field steps run them on their rig.

use crate::bench::figure::{Bound, Figure, Kind};
use nalgebra::{Isometry3, Point2, Point3, UnitQuaternion, Vector3};
use std::time::Instant;
use vilcap_calibrate::{
    block_frame_bits, block_lit_in_frame, block_signal, calibrate_sphere_rays, decode_blocks, find_blobs, fit_screen_flat_field, fit_sphere_limb, sphere_image_px, BlobConfig, BlockCoreConfig, BlockObservation,
    FlatBlock, LimbConfig, MonoImage, ScreenFlatConfig, ScreenFlatFit, ScreenFlatInput, SphereLimbFit, SphereMaterial, SphereRayConfig, SphereRayFit, SphereRayInput, MIN_CORE_PIXELS,
};
use vilcap_scene::calibration::{CameraIntrinsics, FlatField, ScreenGeometry};
use vilcap_twin::geometry::Camera;
use vilcap_twin::hash::splitmix64;
use vilcap_twin::rig::{conductor_fresnel, DriveFrame, MirrorSphere, PreparedRig, RigCamera, RigRenderOptions, RigWorld, TruthOptions};
use vilcap_twin::sensor::{Image, SensorModel};

pub const SPHERE_RADIUS_M: f64 = 0.04;
/// The calibration camera's place: cam0's.
pub const CAMERA_EYE_M: [f64; 3] = [0.35, 0.92, -0.25];
pub const CAMERA_SIZE_PX: u32 = 1600;
/// The sphere's disc radius in the calibration camera (sets its focal length).
pub const DISC_RADIUS_PX: f64 = 330.0;
pub const GRID: u32 = 9;
pub const BLOCK_PX: u32 = 9;
pub const SPHERE_SEED: u64 = 5022;
pub const GRID_PX: u32 = 4;
pub const PLANE_SHIFT_M: f64 = 0.001;
pub const PLANE_TURN_RAD: f64 = 0.05 * std::f64::consts::PI / 180.0;
pub const RADIUS_ERRORS_REL: [f64; 4] = [-0.02, -0.01, 0.01, 0.02];
const EXPOSURE_SECS: f64 = 0.01;

fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The sphere in a rig's world and the calibration camera that sees it.
pub struct SphereRig {
    pub(crate) rig: PreparedRig,
    o: Point3<f64>,
    /// The full calibration camera (its model is given to the fit).
    camera: Camera,
}

/// The bench's setup: the lab rig (`RigWorld::default`), the sphere at its object's
/// reference point, the camera at cam0's place.
fn setup() -> Result<SphereRig, String> {
    let world = RigWorld::default();
    let o = Point3::from(world.object.as_ref().map_or([0.0; 3], |ob| ob.reference_point_board_m));
    sphere_rig(world, o, SPHERE_RADIUS_M, CAMERA_EYE_M)
}

/// `world` with its object replaced by a chrome sphere of `radius_m` at `o` (in `W`),
/// seen by a 1600 × 1600 calibration camera at `eye_m` looking at it, its focal length
/// set so that the disc's radius is `DISC_RADIUS_PX`.
pub fn sphere_rig(mut world: RigWorld, o: Point3<f64>, radius_m: f64, eye_m: [f64; 3]) -> Result<SphereRig, String> {
    world.object = None;
    world.mirror_sphere = Some(MirrorSphere::chrome([o.x, o.y, o.z], radius_m));
    let d = (Vector3::from(eye_m) - o.coords).norm();
    if d.is_nan() || d <= radius_m {
        return Err(format!("the calibration camera at {eye_m:?} is inside the sphere"));
    }
    let alpha = (radius_m / d).asin();
    let f_px = DISC_RADIUS_PX / alpha.tan();
    let fov_y = 2.0 * (0.5 * f64::from(CAMERA_SIZE_PX) / f_px).atan();
    let camera = Camera::look_at(CAMERA_SIZE_PX, CAMERA_SIZE_PX, fov_y, eye_m, [o.x, o.y, o.z], [0.0, 0.0, 1.0]).map_err(|e| e.to_string())?;
    world.cameras = vec![RigCamera { name: "sphere-calibration".into(), pinhole: roi_camera(&camera, [0, 0], [16, 16])?, body: None }];
    let rig = PreparedRig::new(world).map_err(|e| e.to_string())?;
    Ok(SphereRig { rig, o, camera })
}

impl SphereRig {
    /// The calibration camera's model and pose (given to the fits).
    pub fn intrinsics(&self) -> CameraIntrinsics {
        self.camera.intrinsics()
    }
    /// The calibration camera's focal length, pixels.
    pub fn camera_focal_px(&self) -> f64 {
        self.camera.fx_px
    }
    pub fn projector_px(&self) -> [u32; 2] {
        let fp = self.rig.footprints();
        [fp.width_px, fp.height_px]
    }
    /// Whether projector pixel (x, y) lands on the screen (what a person sees of the
    /// projector's image; no calibration).
    pub fn lands_on_screen(&self, x: u32, y: u32) -> bool {
        self.rig.footprints().at(x, y).is_some()
    }
}

/// The region [x0, x0 + w) × [y0, y0 + h) of `full` as a camera of its own.
fn roi_camera(full: &Camera, origin: [u32; 2], size: [u32; 2]) -> Result<Camera, String> {
    Camera::new(size[0], size[1], full.fx_px, full.fy_px, full.cx_px - f64::from(origin[0]), full.cy_px - f64::from(origin[1]), full.world_from_camera).map_err(|e| e.to_string())
}

/// The 9 × 9 block centres over the projector's on-screen part: the on-screen bounding
/// box, inset until every pixel of every block lands on the screen.
fn grid_blocks(rig: &PreparedRig) -> Result<Vec<[u32; 2]>, String> {
    let fp = rig.footprints();
    let (w, h) = (fp.width_px, fp.height_px);
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if fp.at(x, y).is_some() {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
    }
    let half = BLOCK_PX / 2;
    for inset in (half..w.min(h) / 4).step_by(4) {
        let (ax, ay, bx, by) = (x0 + inset, y0 + inset, x1.saturating_sub(inset), y1.saturating_sub(inset));
        if bx <= ax || by <= ay {
            break;
        }
        let centres: Vec<[u32; 2]> = (0..GRID * GRID).map(|k| [ax + (bx - ax) * (k % GRID) / (GRID - 1), ay + (by - ay) * (k / GRID) / (GRID - 1)]).collect();
        let on = centres.iter().all(|c| (c[1] - half..=c[1] + half).all(|y| (c[0] - half..=c[0] + half).all(|x| fp.at(x, y).is_some())));
        if on {
            return Ok(centres);
        }
    }
    Err("no 9 × 9 grid of blocks fits on the screen".into())
}

/// The drive frame lighting `lit` blocks white.
fn blocks_frame(w: u32, h: u32, centres: &[[u32; 2]], lit: impl Fn(usize) -> bool) -> DriveFrame {
    let mut drive = vec![[0.0; 3]; (w * h) as usize];
    let half = BLOCK_PX / 2;
    for (_, c) in centres.iter().enumerate().filter(|(k, _)| lit(*k)) {
        for y in c[1] - half..=c[1] + half {
            for x in c[0] - half..=c[0] + half {
                drive[(y * w + x) as usize] = [1.0; 3];
            }
        }
    }
    DriveFrame::Image { width_px: w, height_px: h, drive_rgb: drive }
}

/// Radiance (green channel) → counts above the pedestal through the sensor.
struct Shot {
    sensor: SensorModel,
    photons_per_sec_per_rel: f64,
}

impl Shot {
    fn exposing(peak_rel: f64) -> Result<Shot, String> {
        let sensor = SensorModel::reference();
        if peak_rel.is_nan() || peak_rel <= 0.0 {
            return Err("the calibration image is black".into());
        }
        let full_electrons = (f64::from(sensor.saturation_counts()) - sensor.pedestal_counts) * sensor.electrons_per_count;
        let photons_per_sec_per_rel = 0.7 * full_electrons / (sensor.quantum_efficiency * EXPOSURE_SECS * peak_rel);
        Ok(Shot { sensor, photons_per_sec_per_rel })
    }

    fn take(&self, w: u32, h: u32, origin: [u32; 2], radiance_rel: &[f64], seed: u64, threads: usize) -> Result<MonoImage, String> {
        let photons = Image::new(w, h, radiance_rel.iter().map(|v| v * self.photons_per_sec_per_rel).collect()).map_err(|e| e.to_string())?;
        let frame = self.sensor.expose(&photons, EXPOSURE_SECS, seed, threads.max(1)).map_err(|e| e.to_string())?;
        let pixels = frame.samples.iter().map(|s| (f64::from(*s) - self.sensor.pedestal_counts) as f32).collect();
        MonoImage::new(w, h, [f64::from(origin[0]), f64::from(origin[1])], pixels).map_err(|e| e.to_string())
    }
}

/// The limb image (module doc): sphere under uniform room light on a dark backdrop.
fn limb_image(s: &SphereRig, seed: u64, threads: usize) -> Result<MonoImage, String> {
    let cam = &s.camera;
    let centre_px = cam.project([s.o.x, s.o.y, s.o.z]).ok_or("the sphere is behind the camera")?;
    let half = (DISC_RADIUS_PX * 1.1 + 24.0).ceil() as i64;
    let origin = [(centre_px[0].round() as i64 - half).max(0) as u32, (centre_px[1].round() as i64 - half).max(0) as u32];
    let size = [(2 * half + 1) as u32, (2 * half + 1) as u32];
    let eye = Point3::from(cam.centre_m());
    let sphere = s.rig.world().mirror_sphere.clone().ok_or("no sphere")?;
    let centre = Point3::from(sphere.centre_m);
    let backdrop = 0.05;
    let value = |x: f64, y: f64| -> f64 {
        let Ok(ray) = cam.ray_through_pixel(x, y) else { return backdrop };
        let d = Vector3::from(ray.dir).normalize();
        let oc = eye - centre;
        let b = oc.dot(&d);
        let disc = b * b - (oc.norm_squared() - sphere.radius_m * sphere.radius_m);
        if disc < 0.0 {
            return backdrop;
        }
        let x = eye + d * (-b - disc.sqrt());
        let n = (x - centre) / sphere.radius_m;
        conductor_fresnel((-d.dot(&n)).clamp(0.0, 1.0), sphere.eta[1], sphere.kappa[1])
    };
    let u = (centre - eye).normalize();
    let alpha = (sphere.radius_m / (centre - eye).norm()).asin();
    let px_rad = 1.0 / cam.fx_px;
    let (w, h) = (size[0] as usize, size[1] as usize);
    let mut img = vec![0.0; w * h];
    for j in 0..h {
        for i in 0..w {
            let (x, y) = (f64::from(origin[0]) + i as f64, f64::from(origin[1]) + j as f64);
            let Ok(ray) = cam.ray_through_pixel(x, y) else { continue };
            let beta = Vector3::from(ray.dir).normalize().dot(&u).clamp(-1.0, 1.0).acos();
            img[j * w + i] = if (beta - alpha).abs() > 2.0 * px_rad {
                value(x, y)
            } else {
                let n = 8;
                (0..n * n).map(|k| value(x - 0.5 + ((k % n) as f64 + 0.5) / n as f64, y - 0.5 + ((k / n) as f64 + 0.5) / n as f64)).sum::<f64>() / (n * n) as f64
            };
        }
    }
    let img = gaussian_blur(&img, w, h, 0.7);
    let peak = img.iter().copied().fold(0.0, f64::max);
    Shot::exposing(peak)?.take(size[0], size[1], origin, &img, seed, threads)
}

fn gaussian_blur(img: &[f64], w: usize, h: usize, sigma: f64) -> Vec<f64> {
    let r = (4.0 * sigma).ceil() as i64;
    let k: Vec<f64> = (-r..=r).map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp()).collect();
    let sum: f64 = k.iter().sum();
    let k: Vec<f64> = k.iter().map(|v| v / sum).collect();
    let pass = |src: &[f64], horizontal: bool| -> Vec<f64> {
        let mut out = vec![0.0; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut acc = 0.0;
                for (t, kv) in k.iter().enumerate() {
                    let o = t as i64 - r;
                    let (xx, yy) = if horizontal { ((x as i64 + o).clamp(0, w as i64 - 1), y as i64) } else { (x as i64, (y as i64 + o).clamp(0, h as i64 - 1)) };
                    acc += kv * src[yy as usize * w + xx as usize];
                }
                out[y * w + x] = acc;
            }
        }
        out
    };
    pass(&pass(img, true), false)
}

/// The calibration camera cut to the square ± `fraction` of the disc's radius about
/// its centre, with the sphere's mirror terms precomputed (PSF σ 1 px, 4 × 4 cells).
struct RoiRender {
    rig: std::sync::Arc<PreparedRig>,
    cache: vilcap_twin::rig::OwnedPoseCache,
    origin: [u32; 2],
    size: [u32; 2],
}

fn roi_render(s: &SphereRig, fraction: f64, threads: usize) -> Result<RoiRender, String> {
    let cam = &s.camera;
    let centre_px = cam.project([s.o.x, s.o.y, s.o.z]).ok_or("the sphere is behind the camera")?;
    let half = (fraction * DISC_RADIUS_PX).ceil() as i64;
    let origin = [(centre_px[0].round() as i64 - half).max(0) as u32, (centre_px[1].round() as i64 - half).max(0) as u32];
    let size = [(2 * half + 1) as u32, (2 * half + 1) as u32];
    roi_render_at(s, origin, size, threads)
}

/// The calibration camera cut to [origin, origin + size) (module doc's renderer).
fn roi_render_at(s: &SphereRig, origin: [u32; 2], size: [u32; 2], threads: usize) -> Result<RoiRender, String> {
    let mut world = s.rig.world().clone();
    world.cameras[0].pinhole = roi_camera(&s.camera, origin, size)?;
    let rig = std::sync::Arc::new(PreparedRig::new(world).map_err(|e| e.to_string())?);
    let options = RigRenderOptions { psf_sigma_px: Some(1.0), mirror_cells_per_axis: 4, threads: threads.max(1), ..RigRenderOptions::default() };
    let cache = rig.prepare_pose_owned(0, &Isometry3::identity(), &options).map_err(|e| e.to_string())?;
    Ok(RoiRender { rig, cache, origin, size })
}

struct Measured {
    blocks: Vec<BlockObservation>,
    blobs_all_lit: usize,
    blocks_decoded: usize,
    render_secs: f64,
}

/// The block frames rendered, exposed and reduced to named centroids.
fn measure_blocks(s: &SphereRig, centres: &[[u32; 2]], seed: u64, threads: usize) -> Result<Measured, String> {
    let started = Instant::now();
    let RoiRender { rig, cache, origin, size } = roi_render(s, 0.62, threads)?;
    let [pw, ph] = s.projector_px();
    let n = centres.len();
    let bits = block_frame_bits(n);
    let mut frames = Vec::with_capacity(bits + 1);
    for f in 0..=bits {
        let drive = if f == 0 { blocks_frame(pw, ph, centres, |_| true) } else { blocks_frame(pw, ph, centres, |k| block_lit_in_frame(k, f - 1)) };
        let screen = rig.screen_radiance(&drive).map_err(|e| e.to_string())?;
        let image = cache.render_frame(&screen).map_err(|e| e.to_string())?;
        frames.push(image.radiance_rel.iter().map(|v| v[1]).collect::<Vec<f64>>());
    }
    let render_secs = started.elapsed().as_secs_f64();
    let shot = Shot::exposing(frames[0].iter().copied().fold(0.0, f64::max))?;
    let config = BlobConfig::default();
    let mut blobs = Vec::new();
    for (f, frame) in frames.iter().enumerate() {
        let image = shot.take(size[0], size[1], origin, frame, splitmix64(seed ^ (f as u64 + 1)), threads)?;
        blobs.push(find_blobs(&image, &config).map_err(|e| e.to_string())?);
    }
    let decoded = decode_blocks(&blobs[0], &blobs[1..], n, 2.0).map_err(|e| e.to_string())?;
    let blocks = decoded.iter().map(|d| BlockObservation { projector_px: centres[d.block].map(f64::from), image_px: d.centroid_px }).collect();
    Ok(Measured { blocks, blobs_all_lit: blobs[0].len(), blocks_decoded: decoded.len(), render_secs })
}

/// RMS ray error from `o` over the judged pixels (module doc).
fn ray_rms_rad(s: &SphereRig, truth: &ScreenGeometry, fit: &SphereRayFit) -> Result<(f64, usize), String> {
    ray_rms_rad_of(s, truth, &fit.geometry, fit.extent_px)
}

/// RMS angle at the object's centre between the rays to `estimate`'s and `truth`'s
/// screen points, over the lit projector pixels of `extent_px` on a grid; and how many.
pub fn ray_rms_rad_of(s: &SphereRig, truth: &ScreenGeometry, estimate: &ScreenGeometry, extent_px: [u32; 4]) -> Result<(f64, usize), String> {
    let fp = s.rig.footprints();
    let [x0, y0, x1, y1] = extent_px;
    let (mut sum2, mut n) = (0.0, 0usize);
    for y in (y0..=y1).step_by(GRID_PX as usize) {
        for x in (x0..=x1).step_by(GRID_PX as usize) {
            if fp.at(x, y).is_none() {
                continue;
            }
            let p = Point2::new(f64::from(x), f64::from(y));
            let t = truth.screen_point_m(p).ok_or_else(|| format!("the truth has no point for ({x}, {y})"))?;
            let e = estimate.screen_point_m(p).ok_or_else(|| format!("the fit has no point for ({x}, {y})"))?;
            let a = (e - s.o).angle(&(t - s.o));
            (sum2, n) = (sum2 + a * a, n + 1);
        }
    }
    if n == 0 {
        return Err("no judged projector pixel".into());
    }
    Ok(((sum2 / n as f64).sqrt(), n))
}

/// What the calibration camera saw of the sphere and the fits — nothing of the twin's
/// truth. Shared by the bench (`sphere_check`) and the wizard.
pub struct SphereMeasurement {
    /// The decoded blocks' centroids, named by their projector pixel.
    pub blocks: Vec<BlockObservation>,
    /// The grid's blocks (`GRID` × `GRID`).
    pub blocks_shown: usize,
    pub blobs_all_lit: usize,
    pub blocks_decoded: usize,
    /// Frames shown: one with every block lit, then one per code bit.
    pub frames: usize,
    /// The outline image (counts above the pedestal).
    pub limb: MonoImage,
    pub limb_fit: SphereLimbFit,
    pub fit: SphereRayFit,
    pub render_secs: f64,
}

/// The ray fit's input from `blocks` with a sphere centre, radius and screen plane.
pub fn ray_input(s: &SphereRig, blocks: &[BlockObservation], centre: Point3<f64>, radius_m: f64, world_from_plane: Isometry3<f64>) -> SphereRayInput {
    let [pw, ph] = s.projector_px();
    SphereRayInput {
        intrinsics: s.intrinsics(),
        sphere_centre_world_m: centre,
        sphere_radius_m: radius_m,
        world_from_plane,
        blocks: blocks.to_vec(),
        projector_width_px: pw,
        projector_height_px: ph,
        config: SphereRayConfig::default(),
    }
}

/// The block frames and the outline image of `s`'s sphere (module doc), the sphere's
/// centre from its outline with `radius_m` known, and the blocks' rays reflected onto
/// the screen plane `world_from_plane` (z its normal): the dense map. Noise from
/// `seed`; the results do not depend on `threads`.
pub fn measure_sphere(s: &SphereRig, world_from_plane: &Isometry3<f64>, radius_m: f64, seed: u64, threads: usize) -> Result<SphereMeasurement, String> {
    let centres = grid_blocks(&s.rig)?;
    let m = measure_blocks(s, &centres, seed, threads)?;
    let (limb, limb_fit) = measure_limb(s, radius_m, seed, threads)?;
    let fit = calibrate_sphere_rays(&ray_input(s, &m.blocks, limb_fit.centre_world_m, radius_m, *world_from_plane)).map_err(|e| e.to_string())?;
    Ok(SphereMeasurement {
        blocks: m.blocks,
        blocks_shown: centres.len(),
        blobs_all_lit: m.blobs_all_lit,
        blocks_decoded: m.blocks_decoded,
        frames: block_frame_bits(centres.len()) + 1,
        limb,
        limb_fit,
        fit,
        render_secs: m.render_secs,
    })
}

/// The outline image of `s`'s sphere (module doc; noise from `seed`, as
/// `measure_sphere` draws it) and the sphere's centre from it with `radius_m` known.
pub fn measure_limb(s: &SphereRig, radius_m: f64, seed: u64, threads: usize) -> Result<(MonoImage, SphereLimbFit), String> {
    let limb = limb_image(s, splitmix64(seed ^ 0x11B), threads)?;
    let limb_fit = fit_sphere_limb(&limb, &s.intrinsics(), radius_m, &LimbConfig::default()).map_err(|e| e.to_string())?;
    Ok((limb, limb_fit))
}

/// The screen flat field's blocks (module doc): squares sized row by row from the
/// geometry so that the narrowest block image of the row is `FLAT_IMAGE_MIN_PX`
/// across, a third of a block apart, over the projector's on-screen part (each block
/// wholly on the screen), lit in `FLAT_PHASES` phases (column and row parity), each
/// phase's frame exposed `FLAT_EXPOSURES` times.
pub const FLAT_IMAGE_MIN_PX: f64 = 11.0;
pub const FLAT_EXPOSURES: usize = 4;
pub const FLAT_PHASES: usize = 4;
/// A block is found when its image's centroid is this near where it was predicted.
pub const FLAT_MATCH_PX: f64 = 3.0;
/// Mixed into the flat frames' noise seeds (apart from the ray frames').
const FLAT_SEED_SALT: u64 = 0xF1A7_F1E1D;

/// One flat-field block as shown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatCell {
    pub centre_px: [u32; 2],
    /// Its side, projector px (odd: it has a centre pixel).
    pub block_px: u32,
    pub phase: usize,
    /// Where the geometry puts its image's centre, camera px.
    pub predicted_px: [f64; 2],
    /// Half the predicted image's extent along the camera's x and y, px.
    pub half_extent_px: [f64; 2],
    /// The window its image is measured in (half-size, camera px): the image, its PSF
    /// skirt (3 px), a clear ring and a pixel for the prediction.
    pub window_px: u32,
}

/// The local map projector px → image px at (x, y) (finite differences of 8 px).
fn local_jacobian(image_of: &dyn Fn(f64, f64) -> Option<[f64; 2]>, x: f64, y: f64) -> Option<[[f64; 2]; 2]> {
    let d = 8.0;
    let (a, bx, by) = (image_of(x, y)?, image_of(x + d, y)?, image_of(x, y + d)?);
    Some([[(bx[0] - a[0]) / d, (by[0] - a[0]) / d], [(bx[1] - a[1]) / d, (by[1] - a[1]) / d]])
}

/// A block's image is a parallelogram: its narrowest width per projector px is its
/// area over its longer side.
fn narrowness(j: &[[f64; 2]; 2]) -> f64 {
    let col = |c: usize| j[0][c].hypot(j[1][c]);
    (j[0][0] * j[1][1] - j[0][1] * j[1][0]).abs() / col(0).max(col(1))
}

/// The on-screen bounding box of the projector pixels where `on` holds.
fn on_box(w: u32, h: u32, on: &dyn Fn(u32, u32) -> bool) -> Option<[u32; 4]> {
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if on(x, y) {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
    }
    (x0 <= x1).then_some([x0, y0, x1, y1])
}

/// The flat blocks (module doc): rows from the top of the on-screen box, each row's
/// block size from the narrowest image over its band (sampled every 16 px), as many
/// blocks as fit where the whole band is on the screen, spread evenly; a block whose
/// window would hold part of another block of its phase (or whose image would fall in
/// another's window) is not shown.
fn flat_cells(bbox: [u32; 4], on: &dyn Fn(u32, u32) -> bool, image_of: &dyn Fn(f64, f64) -> Option<[f64; 2]>) -> Vec<FlatCell> {
    let [x0, _, x1, y1] = bbox;
    let narrowest = |ya: u32, yb: u32| -> Option<f64> {
        let ys = (ya..=yb).step_by(16).chain(std::iter::once(yb));
        ys.flat_map(|y| (x0..=x1).step_by(16).chain(std::iter::once(x1)).map(move |x| (x, y)))
            .filter(|(x, y)| on(*x, *y))
            .filter_map(|(x, y)| local_jacobian(image_of, f64::from(x), f64::from(y)).map(|j| narrowness(&j)))
            .filter(|n| *n > 0.0)
            .reduce(f64::min)
    };
    let mut cells: Vec<FlatCell> = Vec::new();
    let (mut y_top, mut row) = (bbox[1], 0usize);
    while y_top <= y1 {
        let mut b = 31u32;
        for _ in 0..8 {
            let Some(n) = narrowest(y_top, (y_top + b - 1).min(y1)) else { break };
            let next = ((FLAT_IMAGE_MIN_PX / n).ceil() as u32) | 1;
            if next == b {
                break;
            }
            b = next;
        }
        if y_top + b - 1 > y1 {
            break;
        }
        let half = b / 2;
        let cy = y_top + half;
        // Where every row of the band is on the screen.
        let band_on = |x: u32| (y_top..y_top + b).all(|y| on(x, y));
        let lo = (x0..=x1).find(|x| band_on(*x));
        let hi = (x0..=x1).rev().find(|x| band_on(*x));
        if let (Some(lo), Some(hi)) = (lo, hi) {
            let gap = (b / 3).max(4);
            if hi + 1 >= lo + b {
                let span = hi + 1 - lo - b;
                let n = span / (b + gap) + 1;
                for i in 0..n {
                    let cx = lo + half + if n > 1 { (span * i + (n - 1) / 2) / (n - 1) } else { span / 2 };
                    if !(cy - half..=cy + half).all(|y| (cx - half..=cx + half).all(|x| on(x, y))) {
                        continue;
                    }
                    let (Some(p), Some(j)) = (image_of(f64::from(cx), f64::from(cy)), local_jacobian(image_of, f64::from(cx), f64::from(cy))) else { continue };
                    let h = [0.5 * f64::from(b) * (j[0][0].abs() + j[0][1].abs()), 0.5 * f64::from(b) * (j[1][0].abs() + j[1][1].abs())];
                    let window_px = (h[0].max(h[1]) + 6.0).ceil() as u32;
                    cells.push(FlatCell { centre_px: [cx, cy], block_px: b, phase: (i as usize % 2) + 2 * (row % 2), predicted_px: p, half_extent_px: h, window_px });
                }
            }
        }
        y_top += b + (b / 3).max(4);
        row += 1;
    }
    // Blocks lit together keep out of each other's windows (box test in the image).
    let clash = |a: &FlatCell, c: &FlatCell| {
        let d = [(a.predicted_px[0] - c.predicted_px[0]).abs(), (a.predicted_px[1] - c.predicted_px[1]).abs()];
        let reach = |w: &FlatCell, o: &FlatCell, k: usize| f64::from(w.window_px) + o.half_extent_px[k] + 3.0;
        (d[0] < reach(a, c, 0) && d[1] < reach(a, c, 1)) || (d[0] < reach(c, a, 0) && d[1] < reach(c, a, 1))
    };
    let mut kept: Vec<FlatCell> = Vec::with_capacity(cells.len());
    for c in cells {
        if !kept.iter().any(|k| k.phase == c.phase && clash(k, &c)) {
            kept.push(c);
        }
    }
    kept
}

/// The drive frame lighting the cells of `phase` white.
fn cells_frame(w: u32, h: u32, cells: &[FlatCell], phase: usize) -> DriveFrame {
    let mut drive = vec![[0.0; 3]; (w * h) as usize];
    for c in cells.iter().filter(|c| c.phase == phase) {
        let half = c.block_px / 2;
        for y in c.centre_px[1] - half..=c.centre_px[1] + half {
            for x in c.centre_px[0] - half..=c.centre_px[0] + half {
                drive[(y * w + x) as usize] = [1.0; 3];
            }
        }
    }
    DriveFrame::Image { width_px: w, height_px: h, drive_rgb: drive }
}

/// What the calibration camera saw of the flat-field blocks and the fit — nothing of
/// the twin's truth.
pub struct ScreenFlatMeasurement {
    /// The blocks shown.
    pub cells: Vec<FlatCell>,
    /// The blocks found, as the fit took them.
    pub blocks: Vec<FlatBlock>,
    /// Frames shown (one per phase, each exposed `FLAT_EXPOSURES` times).
    pub frames: usize,
    /// RMS distance of the found images' centroids from where the geometry put them (px).
    pub prediction_rms_px: f64,
    /// The median block side, projector px.
    pub median_block_px: u32,
    /// Phase 0's first exposure (counts above the pedestal).
    pub first_frame: MonoImage,
    pub fit: ScreenFlatFit,
    pub render_secs: f64,
}

/// The flat-field fit's input from `blocks` with the sphere at `centre` of `radius_m`
/// and `material` (the map's extent: the blocks' centres grown by half a block of
/// `block_px`).
pub fn flat_input(s: &SphereRig, centre: Point3<f64>, radius_m: f64, material: SphereMaterial, blocks: &[FlatBlock], block_px: u32) -> ScreenFlatInput {
    let [pw, ph] = s.projector_px();
    ScreenFlatInput {
        intrinsics: s.intrinsics(),
        sphere_centre_world_m: centre,
        sphere_radius_m: radius_m,
        material,
        blocks: blocks.to_vec(),
        projector_width_px: pw,
        projector_height_px: ph,
        config: ScreenFlatConfig { extent_margin_px: f64::from(block_px / 2), ..ScreenFlatConfig::default() },
    }
}

/// The flat-field frames of `s` (module doc): blocks over the projector pixels that
/// land on the screen, each predicted in the image from `geometry` (the screen points
/// `s(p)`) and the sphere at `centre` of `radius_m`, read there in its phase's frames
/// (found if its image's centroid is within `FLAT_MATCH_PX` of the prediction), its
/// core signal averaged over the exposures, and `G` fitted with the sphere's
/// `material`. Noise from `seed`.
pub fn measure_screen_flat(s: &SphereRig, geometry: &ScreenGeometry, centre: Point3<f64>, radius_m: f64, material: SphereMaterial, seed: u64, threads: usize) -> Result<ScreenFlatMeasurement, String> {
    let started = Instant::now();
    let [pw, ph] = s.projector_px();
    let k = s.intrinsics();
    let on = |x: u32, y: u32| s.lands_on_screen(x, y);
    let bbox = on_box(pw, ph, &on).ok_or("no projector pixel lands on the screen")?;
    let image_of = |x: f64, y: f64| geometry.screen_point_m(Point2::new(x, y)).and_then(|p| sphere_image_px(&k, &centre, radius_m, &p));
    let cells = flat_cells(bbox, &on, &image_of);
    if cells.is_empty() {
        return Err("no flat-field block fits on the screen where the sphere shows it".into());
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for c in &cells {
        let r = f64::from(c.window_px) + 4.0;
        (lo, hi) = ([lo[0].min(c.predicted_px[0] - r), lo[1].min(c.predicted_px[1] - r)], [hi[0].max(c.predicted_px[0] + r), hi[1].max(c.predicted_px[1] + r)]);
    }
    let top = f64::from(CAMERA_SIZE_PX - 1);
    let origin = [lo[0].floor().clamp(0.0, top) as u32, lo[1].floor().clamp(0.0, top) as u32];
    let size = [hi[0].ceil().clamp(0.0, top) as u32 + 1 - origin[0], hi[1].ceil().clamp(0.0, top) as u32 + 1 - origin[1]];
    let RoiRender { rig, cache, origin, size } = roi_render_at(s, origin, size, threads)?;
    let mut frames = Vec::with_capacity(FLAT_PHASES);
    for phase in 0..FLAT_PHASES {
        let screen = rig.screen_radiance(&cells_frame(pw, ph, &cells, phase)).map_err(|e| e.to_string())?;
        let image = cache.render_frame(&screen).map_err(|e| e.to_string())?;
        frames.push(image.radiance_rel.iter().map(|v| v[1]).collect::<Vec<f64>>());
    }
    let render_secs = started.elapsed().as_secs_f64();
    // One exposure for every frame, so every block's signal is in one unit.
    let shot = Shot::exposing(frames.iter().flatten().copied().fold(0.0, f64::max))?;
    let (mut blocks, mut offsets2, mut first_frame) = (Vec::new(), Vec::new(), None);
    for (phase, frame) in frames.iter().enumerate() {
        let images = (0..FLAT_EXPOSURES).map(|e| shot.take(size[0], size[1], origin, frame, splitmix64(seed ^ FLAT_SEED_SALT ^ ((phase as u64) << 8 | e as u64)), threads)).collect::<Result<Vec<MonoImage>, String>>()?;
        for c in cells.iter().filter(|c| c.phase == phase) {
            let config = BlockCoreConfig { window_radius_px: c.window_px, ..BlockCoreConfig::default() };
            let reads = images.iter().map(|image| block_signal(image, c.predicted_px, &config).map_err(|e| e.to_string())).collect::<Result<Vec<_>, String>>()?;
            let Some(Some(first)) = reads.first() else { continue };
            let off = (first.centroid_px[0] - c.predicted_px[0]).hypot(first.centroid_px[1] - c.predicted_px[1]);
            if !(first.image_pixels >= MIN_CORE_PIXELS && off <= FLAT_MATCH_PX) {
                continue;
            }
            offsets2.push(off * off);
            let (mut sum, mut weight, mut core) = (0.0, 0usize, usize::MAX);
            for r in &reads {
                match r {
                    Some(b) if b.core_pixels > 0 => (sum, weight, core) = (sum + b.signal * b.core_pixels as f64, weight + b.core_pixels, core.min(b.core_pixels)),
                    _ => core = 0,
                }
            }
            let signal = if weight > 0 { sum / weight as f64 } else { f64::NAN };
            blocks.push(FlatBlock { projector_px: c.centre_px.map(f64::from), image_px: first.centroid_px, signal, core_pixels: if core == usize::MAX { 0 } else { core } });
        }
        if first_frame.is_none() {
            first_frame = images.into_iter().next();
        }
    }
    let mut sides: Vec<u32> = cells.iter().map(|c| c.block_px).collect();
    sides.sort_unstable();
    let median_block_px = sides[sides.len() / 2];
    let fit = fit_screen_flat_field(&flat_input(s, centre, radius_m, material, &blocks, median_block_px)).map_err(|e| e.to_string())?;
    let prediction_rms_px = (offsets2.iter().sum::<f64>() / offsets2.len().max(1) as f64).sqrt();
    Ok(ScreenFlatMeasurement { cells, blocks, frames: FLAT_PHASES, prediction_rms_px, median_block_px, first_frame: first_frame.ok_or("no flat frame")?, fit, render_secs })
}

/// The flat field judged against the twin's `G` (module doc).
pub struct FlatJudged {
    /// Against the truth averaged over a block around each pixel.
    pub rel_error: f64,
    /// Against the truth pixel by pixel.
    pub rel_error_pixel: f64,
    /// The truth against its own block average: the texture no block resolves.
    pub texture_rel_rms: f64,
    pub judged_pixels: usize,
    /// Judged pixels over the projector pixels the truth lights.
    pub judged_share: f64,
}

/// `estimate` against `truth` over the projector pixels of `extent_px` (inclusive) that
/// the truth lights, the truth averaged over `block_px` squares (module doc).
pub fn judge_flat(truth: &FlatField, estimate: &FlatField, extent_px: [u32; 4], block_px: u32) -> Result<FlatJudged, String> {
    let (w, h) = (truth.map.width_px as usize, truth.map.height_px as usize);
    let (fw, fh) = (estimate.map.width_px as usize, estimate.map.height_px as usize);
    if (w, h) != (fw, fh) {
        return Err(format!("the fit is {fw} × {fh} px, the truth {w} × {h}"));
    }
    let t: Vec<f64> = (0..w * h).map(|i| truth.gain_at((i % w) as u32, (i / w) as u32).map_or(0.0, f64::from)).collect();
    let e: Vec<f64> = (0..w * h).map(|i| estimate.gain_at((i % w) as u32, (i / w) as u32).map_or(f64::NAN, f64::from)).collect();
    // The truth's block mean over its lit pixels (summed-area tables).
    let (iw, ih) = (w + 1, h + 1);
    let (mut sum, mut cnt) = (vec![0.0f64; iw * ih], vec![0.0f64; iw * ih]);
    for y in 0..h {
        for x in 0..w {
            let lit = t[y * w + x] > 0.0;
            let k = (y + 1) * iw + x + 1;
            sum[k] = sum[k - 1] + sum[k - iw] - sum[k - iw - 1] + if lit { t[y * w + x] } else { 0.0 };
            cnt[k] = cnt[k - 1] + cnt[k - iw] - cnt[k - iw - 1] + if lit { 1.0 } else { 0.0 };
        }
    }
    let r = (block_px / 2) as usize;
    let block_mean = |x: usize, y: usize| {
        let (xa, ya, xb, yb) = (x.saturating_sub(r), y.saturating_sub(r), (x + r + 1).min(w), (y + r + 1).min(h));
        let q = |a: &[f64]| a[yb * iw + xb] - a[ya * iw + xb] - a[yb * iw + xa] + a[ya * iw + xa];
        q(&sum) / q(&cnt)
    };
    let [x0, y0, x1, y1] = extent_px.map(|v| v as usize);
    let (x1, y1) = (x1.min(w - 1), y1.min(h - 1));
    let judged: Vec<usize> = (y0..=y1).flat_map(|y| (x0..=x1).map(move |x| y * w + x)).filter(|i| t[*i] > 0.0 && e[*i].is_finite()).collect();
    if judged.is_empty() {
        return Err("no judged projector pixel".into());
    }
    let lit = t.iter().filter(|g| **g > 0.0).count();
    let smooth: Vec<f64> = judged.iter().map(|i| block_mean(i % w, i / w)).collect();
    let mean = |v: &mut dyn Iterator<Item = f64>| {
        let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
        s / n as f64
    };
    let (mt, ms, me) = (mean(&mut judged.iter().map(|i| t[*i])), mean(&mut smooth.iter().copied()), mean(&mut judged.iter().map(|i| e[*i])));
    let rms = |v: &mut dyn Iterator<Item = f64>| mean(&mut v.map(|d| d * d)).sqrt();
    Ok(FlatJudged {
        rel_error: rms(&mut judged.iter().zip(&smooth).map(|(i, s)| (e[*i] / me) / (s / ms) - 1.0)),
        rel_error_pixel: rms(&mut judged.iter().map(|i| (e[*i] / me) / (t[*i] / mt) - 1.0)),
        texture_rel_rms: rms(&mut judged.iter().zip(&smooth).map(|(i, s)| (t[*i] / mt) / (s / ms) - 1.0)),
        judged_pixels: judged.len(),
        judged_share: judged.len() as f64 / lit as f64,
    })
}

pub struct SphereCheck {
    pub given_rms_rad: f64,
    pub end_to_end_rms_rad: f64,
    pub unmasked_share: f64,
    pub radius_table_rms_rad: Vec<(f64, f64)>,
    pub blobs_all_lit: usize,
    pub blocks_decoded: usize,
    pub blocks_used: usize,
    pub blocks_masked: usize,
    pub judged_pixels: usize,
    pub centre_error_m: f64,
    /// Its component along the camera's line of sight to the sphere (+ away from it).
    pub centre_error_along_sight_m: f64,
    pub limb_rms_px: f64,
    pub residual_rms_m: f64,
    pub render_secs: f64,
    pub total_secs: f64,
    pub flat: FlatJudged,
    /// The same blocks fitted without the Fresnel correction, judged alike.
    pub flat_uncorrected_rel_error: f64,
    pub flat_fit: ScreenFlatFit,
    pub flat_block_px: [u32; 3],
    pub flat_blocks_shown: usize,
    pub flat_blocks_found: usize,
    pub flat_prediction_rms_px: f64,
    pub flat_core_pixels_range: [usize; 2],
    pub flat_render_secs: f64,
    pub flat_secs: f64,
}

pub fn sphere_check(seed: u64) -> Result<SphereCheck, String> {
    let started = Instant::now();
    let s = setup()?;
    let truth = s.rig.true_calibration(&TruthOptions { counts_per_sec_per_radiance_rel: 1.0, ..Default::default() }).map_err(|e| e.to_string())?;
    let truth = truth.screen.ok_or("the twin's truth has no screen")?;
    let truth_plane = truth.planes.first().ok_or("the truth has no plane")?.world_from_plane.to_isometry();
    let sphere = s.rig.world().mirror_sphere.clone().ok_or("no sphere")?;
    let k = s.intrinsics();
    // End to end: the centre from the limb fit, the plane as the planar calibration would give it.
    let planar_plane = truth_plane * Isometry3::from_parts(Vector3::new(0.0, 0.0, PLANE_SHIFT_M).into(), UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PLANE_TURN_RAD));
    let m = measure_sphere(&s, &planar_plane, sphere.radius_m, seed, threads())?;
    let given = calibrate_sphere_rays(&ray_input(&s, &m.blocks, Point3::from(sphere.centre_m), sphere.radius_m, truth_plane)).map_err(|e| e.to_string())?;
    let (given_rms_rad, judged_pixels) = ray_rms_rad(&s, &truth, &given)?;
    let (lf, fit) = (&m.limb_fit, &m.fit);
    let end_to_end_rms_rad = ray_rms_rad(&s, &truth, fit)?.0;
    let end_to_end = |radius: f64| -> Result<f64, String> {
        let lf = fit_sphere_limb(&m.limb, &k, radius, &LimbConfig::default()).map_err(|e| e.to_string())?;
        let fit = calibrate_sphere_rays(&ray_input(&s, &m.blocks, lf.centre_world_m, radius, planar_plane)).map_err(|e| e.to_string())?;
        Ok(ray_rms_rad(&s, &truth, &fit)?.0)
    };
    let radius_table_rms_rad = RADIUS_ERRORS_REL.iter().map(|e| Ok((*e, end_to_end(sphere.radius_m * (1.0 + e))?))).collect::<Result<Vec<_>, String>>()?;
    let total_secs = started.elapsed().as_secs_f64();
    // The screen flat field: its own frames, the sphere where its outline put it.
    let flat_started = Instant::now();
    let material = SphereMaterial { eta: sphere.eta[1], kappa: sphere.kappa[1] };
    let fm = measure_screen_flat(&s, &fit.geometry, lf.centre_world_m, sphere.radius_m, material, seed, threads())?;
    let true_flat = s.rig.true_calibration(&TruthOptions::default()).map_err(|e| e.to_string())?.screen_flat_field.ok_or("the twin's truth has no screen flat field")?;
    let flat = judge_flat(&true_flat, &fm.fit.flat_field, fm.fit.extent_px, fm.median_block_px)?;
    // The same blocks without the Fresnel correction: each signal times its F, which the
    // fit divides out again.
    let uncorrected: Vec<FlatBlock> = fm.blocks.iter().zip(&fm.fit.blocks).map(|(b, f)| FlatBlock { signal: if f.fresnel.is_finite() { b.signal * f.fresnel } else { b.signal }, ..*b }).collect();
    let uncorrected_fit = fit_screen_flat_field(&flat_input(&s, lf.centre_world_m, sphere.radius_m, material, &uncorrected, fm.median_block_px)).map_err(|e| e.to_string())?;
    let flat_uncorrected_rel_error = judge_flat(&true_flat, &uncorrected_fit.flat_field, uncorrected_fit.extent_px, fm.median_block_px)?.rel_error;
    let cores = fm.fit.blocks.iter().filter(|b| b.outcome == vilcap_calibrate::FlatBlockOutcome::Used).map(|b| b.core_pixels);
    let flat_core_pixels_range = cores.fold([usize::MAX, 0], |r, c| [r[0].min(c), r[1].max(c)]);
    Ok(SphereCheck {
        given_rms_rad,
        end_to_end_rms_rad,
        unmasked_share: lf.unmasked_share,
        radius_table_rms_rad,
        blobs_all_lit: m.blobs_all_lit,
        blocks_decoded: m.blocks_decoded,
        blocks_used: fit.blocks_used,
        blocks_masked: fit.blocks_masked,
        judged_pixels,
        centre_error_m: (lf.centre_world_m - Point3::from(sphere.centre_m)).norm(),
        centre_error_along_sight_m: (lf.centre_world_m - Point3::from(sphere.centre_m)).dot(&(Point3::from(sphere.centre_m) - Point3::from(s.camera.centre_m())).normalize()),
        limb_rms_px: lf.residual_rms_rad * s.camera.fx_px,
        residual_rms_m: fit.residual_rms_m,
        render_secs: m.render_secs,
        total_secs,
        flat,
        flat_uncorrected_rel_error,
        flat_block_px: [fm.cells.iter().map(|c| c.block_px).min().unwrap_or(0), fm.median_block_px, fm.cells.iter().map(|c| c.block_px).max().unwrap_or(0)],
        flat_blocks_shown: fm.cells.len(),
        flat_blocks_found: fm.blocks.len(),
        flat_prediction_rms_px: fm.prediction_rms_px,
        flat_core_pixels_range,
        flat_render_secs: fm.render_secs,
        flat_fit: fm.fit,
        flat_secs: flat_started.elapsed().as_secs_f64(),
    })
}

pub fn figures(accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    if !(accuracy || timing) {
        return Ok(out);
    }
    let c = sphere_check(SPHERE_SEED)?;
    if accuracy {
        let a = Kind::Accuracy;
        out.push(Figure::new("sphere_ray_rms_deg_given_pose", c.given_rms_rad.to_degrees(), "deg", Bound::AtMost(0.1), a));
        out.push(Figure::new("sphere_ray_rms_deg", c.end_to_end_rms_rad.to_degrees(), "deg", Bound::AtMost(0.3), a));
        out.push(Figure::new("sphere_unmasked_share", c.unmasked_share, "ratio", Bound::AtLeast(0.8), a));
        for (e, rms) in &c.radius_table_rms_rad {
            let name = format!("sphere_ray_rms_deg_radius_{}{}pct", if *e < 0.0 { "minus" } else { "plus" }, (e.abs() * 100.0).round());
            out.push(Figure::new(&name, rms.to_degrees(), "deg", Bound::Reported, a));
        }
        out.push(Figure::new("sphere_blobs_found", c.blobs_all_lit as f64, "blobs", Bound::Reported, a));
        out.push(Figure::new("sphere_blocks_decoded", c.blocks_decoded as f64, "blocks", Bound::Reported, a));
        out.push(Figure::new("sphere_blocks_used", c.blocks_used as f64, "blocks", Bound::Reported, a));
        out.push(Figure::new("sphere_blocks_masked", c.blocks_masked as f64, "blocks", Bound::Reported, a));
        out.push(Figure::new("sphere_judged_pixels", c.judged_pixels as f64, "px", Bound::Reported, a));
        out.push(Figure::new("sphere_centre_error_mm", c.centre_error_m * 1e3, "mm", Bound::Reported, a));
        out.push(Figure::new("sphere_centre_error_along_sight_mm", c.centre_error_along_sight_m * 1e3, "mm", Bound::Reported, a));
        out.push(Figure::new("sphere_limb_rms_px", c.limb_rms_px, "px", Bound::Reported, a));
        out.push(Figure::new("sphere_map_residual_rms_mm", c.residual_rms_m * 1e3, "mm", Bound::Reported, a));
        let (f, ff) = (&c.flat, &c.flat_fit);
        out.push(Figure::new("flat_field_rel_error", f.rel_error, "ratio", Bound::AtMost(0.01), a));
        out.push(Figure::new("flat_field_judged_share", f.judged_share, "ratio", Bound::AtLeast(0.8), a));
        out.push(Figure::new("flat_field_rel_error_pixel", f.rel_error_pixel, "ratio", Bound::Reported, a));
        out.push(Figure::new("flat_field_texture_rel_rms", f.texture_rel_rms, "ratio", Bound::Reported, a));
        out.push(Figure::new("flat_field_rel_error_uncorrected", c.flat_uncorrected_rel_error, "ratio", Bound::Reported, a));
        out.push(Figure::new("flat_field_judged_pixels", f.judged_pixels as f64, "px", Bound::Reported, a));
        out.push(Figure::new("flat_field_block_min_px", f64::from(c.flat_block_px[0]), "px", Bound::Reported, a));
        out.push(Figure::new("flat_field_block_median_px", f64::from(c.flat_block_px[1]), "px", Bound::Reported, a));
        out.push(Figure::new("flat_field_block_max_px", f64::from(c.flat_block_px[2]), "px", Bound::Reported, a));
        out.push(Figure::new("flat_field_blocks_shown", c.flat_blocks_shown as f64, "blocks", Bound::Reported, a));
        out.push(Figure::new("flat_field_blocks_found", c.flat_blocks_found as f64, "blocks", Bound::Reported, a));
        out.push(Figure::new("flat_field_blocks_used", ff.blocks_used as f64, "blocks", Bound::Reported, a));
        out.push(Figure::new("flat_field_blocks_too_small", ff.blocks_too_small as f64, "blocks", Bound::Reported, a));
        out.push(Figure::new("flat_field_blocks_masked", ff.blocks_masked as f64, "blocks", Bound::Reported, a));
        out.push(Figure::new("flat_field_blocks_dropped", ff.blocks_dropped as f64, "blocks", Bound::Reported, a));
        out.push(Figure::new("flat_field_core_pixels_min", c.flat_core_pixels_range[0] as f64, "px", Bound::Reported, a));
        out.push(Figure::new("flat_field_fit_residual_rms", ff.residual_rms_rel, "ratio", Bound::Reported, a));
        out.push(Figure::new("flat_field_prediction_rms_px", c.flat_prediction_rms_px, "px", Bound::Reported, a));
        out.push(Figure::new("flat_field_gain_min", ff.gain_range[0], "ratio", Bound::Reported, a));
        out.push(Figure::new("flat_field_gain_max", ff.gain_range[1], "ratio", Bound::Reported, a));
        out.push(Figure::new("flat_field_fresnel_min", ff.fresnel_range[0], "ratio", Bound::Reported, a));
        out.push(Figure::new("flat_field_fresnel_max", ff.fresnel_range[1], "ratio", Bound::Reported, a));
    }
    if timing {
        out.push(Figure::new("sphere_render_secs", c.render_secs, "s", Bound::Reported, Kind::Timing));
        out.push(Figure::new("sphere_bench_secs", c.total_secs, "s", Bound::Reported, Kind::Timing));
        out.push(Figure::new("flat_field_render_secs", c.flat_render_secs, "s", Bound::Reported, Kind::Timing));
        out.push(Figure::new("flat_field_secs", c.flat_secs, "s", Bound::Reported, Kind::Timing));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sphere the twin renders is the chrome the flat field's Fresnel correction
    /// takes (the camera image is the green channel).
    #[test]
    fn the_twin_sphere_is_the_library_chrome() {
        let sphere = MirrorSphere::chrome([0.0; 3], SPHERE_RADIUS_M);
        assert_eq!(SphereMaterial { eta: sphere.eta[1], kappa: sphere.kappa[1] }, SphereMaterial::CHROME_GREEN);
    }

    /// The whole check, printed (slow: run with `--ignored --nocapture`).
    #[test]
    #[ignore]
    fn sphere_check_prints() {
        let c = sphere_check(SPHERE_SEED).unwrap();
        eprintln!(
            "given {:.4}° e2e {:.4}° share {:.3} table {:?} blobs {} decoded {} used {} centre {:.3} mm (along sight {:.3}) limb {:.4} px resid {:.3} mm render {:.1}s total {:.1}s",
            c.given_rms_rad.to_degrees(),
            c.end_to_end_rms_rad.to_degrees(),
            c.unmasked_share,
            c.radius_table_rms_rad.iter().map(|(e, r)| (*e, r.to_degrees())).collect::<Vec<_>>(),
            c.blobs_all_lit,
            c.blocks_decoded,
            c.blocks_used,
            c.centre_error_m * 1e3,
            c.centre_error_along_sight_m * 1e3,
            c.limb_rms_px,
            c.residual_rms_m * 1e3,
            c.render_secs,
            c.total_secs
        );
        let f = &c.flat_fit;
        eprintln!("flat blocks {:?} px", c.flat_block_px);
        eprintln!(
            "flat: err {:.5} (uncorrected {:.5}) pixel {:.5} texture {:.5} judged {} share {:.3} | used {} small {} masked {} missed {} dropped {} shown {} found {} pred {:.3}px resid {:.5} gain {:?} fresnel {:?} cores {:?} extent {:?} render {:.1}s total {:.1}s",
            c.flat.rel_error,
            c.flat_uncorrected_rel_error,
            c.flat.rel_error_pixel,
            c.flat.texture_rel_rms,
            c.flat.judged_pixels,
            c.flat.judged_share,
            f.blocks_used,
            f.blocks_too_small,
            f.blocks_masked,
            f.blocks_missed,
            f.blocks_dropped,
            c.flat_blocks_shown,
            c.flat_blocks_found,
            c.flat_prediction_rms_px,
            f.residual_rms_rel,
            f.gain_range,
            f.fresnel_range,
            c.flat_core_pixels_range,
            f.extent_px,
            c.flat_render_secs,
            c.flat_secs
        );
        for b in &f.blocks {
            eprintln!(
                "  {:?} img {:?} core {} {:?} inc {:.1} F {:.4} L {:.2} res {:.4}",
                b.projector_px,
                b.image_px.map(|v| v.round()),
                b.core_pixels,
                b.outcome,
                b.incidence_rad.to_degrees(),
                b.fresnel,
                b.radiance,
                b.residual_rel
            );
        }
    }
}
