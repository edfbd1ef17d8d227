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
//! **Shared.** `sphere_rig` (any rig's world, the sphere at a point, the camera at a
//! place) and `measure_sphere` (the frames, the outline fit and the ray fit onto a given
//! plane) use nothing of the truth: the wizard's sphere step runs them on its rig.

use crate::bench::figure::{Bound, Figure, Kind};
use nalgebra::{Isometry3, Point2, Point3, UnitQuaternion, Vector3};
use std::time::Instant;
use vilcap_calibrate::{
    block_frame_bits, block_lit_in_frame, calibrate_sphere_rays, decode_blocks, find_blobs, fit_sphere_limb, BlobConfig, BlockObservation, LimbConfig, MonoImage, SphereLimbFit, SphereRayConfig, SphereRayFit,
    SphereRayInput,
};
use vilcap_scene::calibration::{CameraIntrinsics, ScreenGeometry};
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
    rig: PreparedRig,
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

struct Measured {
    blocks: Vec<BlockObservation>,
    blobs_all_lit: usize,
    blocks_decoded: usize,
    render_secs: f64,
}

/// The block frames rendered, exposed and reduced to named centroids.
fn measure_blocks(s: &SphereRig, centres: &[[u32; 2]], seed: u64, threads: usize) -> Result<Measured, String> {
    let started = Instant::now();
    let cam = &s.camera;
    let centre_px = cam.project([s.o.x, s.o.y, s.o.z]).ok_or("the sphere is behind the camera")?;
    let half = (0.62 * DISC_RADIUS_PX).ceil() as i64;
    let origin = [(centre_px[0].round() as i64 - half).max(0) as u32, (centre_px[1].round() as i64 - half).max(0) as u32];
    let size = [(2 * half + 1) as u32, (2 * half + 1) as u32];
    let mut world = s.rig.world().clone();
    world.cameras[0].pinhole = roi_camera(cam, origin, size)?;
    let rig = PreparedRig::new(world).map_err(|e| e.to_string())?;
    let options = RigRenderOptions { psf_sigma_px: Some(1.0), mirror_cells_per_axis: 4, threads: threads.max(1), ..RigRenderOptions::default() };
    let cache = rig.prepare_pose(0, &Isometry3::identity(), &options).map_err(|e| e.to_string())?;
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
    let fp = s.rig.footprints();
    let [x0, y0, x1, y1] = fit.extent_px;
    let (mut sum2, mut n) = (0.0, 0usize);
    for y in (y0..=y1).step_by(GRID_PX as usize) {
        for x in (x0..=x1).step_by(GRID_PX as usize) {
            if fp.at(x, y).is_none() {
                continue;
            }
            let p = Point2::new(f64::from(x), f64::from(y));
            let t = truth.screen_point_m(p).ok_or_else(|| format!("the truth has no point for ({x}, {y})"))?;
            let e = fit.geometry.screen_point_m(p).ok_or_else(|| format!("the fit has no point for ({x}, {y})"))?;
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
    let limb = limb_image(s, splitmix64(seed ^ 0x11B), threads)?;
    let limb_fit = fit_sphere_limb(&limb, &s.intrinsics(), radius_m, &LimbConfig::default()).map_err(|e| e.to_string())?;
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
        total_secs: started.elapsed().as_secs_f64(),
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
    }
    if timing {
        out.push(Figure::new("sphere_render_secs", c.render_secs, "s", Bound::Reported, Kind::Timing));
        out.push(Figure::new("sphere_bench_secs", c.total_secs, "s", Bound::Reported, Kind::Timing));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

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
    }
}
