//! Planar screen calibration on the twin (issue #6): `vilcap_calibrate::calibrate_planar_screen`
//! from one camera position, judged against the screen the twin's compositor uses
//! (`PreparedRig::true_calibration` of the twin rig's `[world]`).
//!
//! **The camera.** No camera of the twin rig sees the screen (cam0 sits below it looking
//! back at the object), so during setup a calibration camera is placed beside and behind
//! the projector (`CAMERA_POSITION_M`, 0.4 m to its side), aimed so that it sees the
//! tracking board on the pan/tilt (at pan = tilt = 0, its pose in `W` from the rig's
//! kinematics) and the whole screen: 1600 × 1200, f = 1100 px, the pose camera's barrel
//! lens, PSF σ 0.5 px, 20 % vignetting, the reference 12-bit sensor with photon, dark and
//! read noise. Its intrinsics are given (calibrated separately); the projector body is
//! not drawn in its view, nor the object on the board.
//!
//! **The images.** The seed's one image is three frames from the camera, fixed between
//! them, so that nothing seen overlaps (the sheet would hide projected tags); each goes
//! through the lens, PSF and sensor (its own noise), then the detector and the corner
//! refinement the tracker uses:
//! 1. the rig's `[world.board]` (6 × 4 tags of 25 mm; its 6 mm gap drawn at the 6.25 mm
//!    two cells `vilcap_apriltag::Board` needs, centred where the rig has it) as the twin
//!    prints it (`vilcap_twin::target`), solved by `PoseSolver`; its pose in `W` is the
//!    rig's kinematics at zero — on a real rig, the kinematics calibration's;
//! 2. per screen plane a printed sheet of 5 × 4 tags of 70 mm (ids from 300) held flat
//!    on it (centred; on a corner screen 0.3 m from the fold), lit by the room, solved;
//! 3. the projector showing 16 × 12 tags (ids 0–191, 48 projector px each, 12 px apart)
//!    on white: each true screen panel becomes a print of 0.5 mm texels, each texel the
//!    exact area mean of the pattern over its footprint in projector pixels (through the
//!    projector's true pinhole; a homography keeps the footprint a quadrilateral) times
//!    the screen's reflectance, the projector's true fall-off `G(p)` and black level;
//!    the camera renders it as any print (`vilcap_twin::target`: exact footprint box
//!    filter, PSF) and the sensor exposes it. The room beyond the screen is black. Left
//!    out: the screen's texture (1 % here), its light spreading (σ 2 mm, symmetric) and
//!    the flare (uniform). The twin's projector overshoots the screen's lower edge, so
//!    its bottom row of tags falls off the screen: `screen_fiducials_on_screen` counts
//!    the tags whose corners land on it.
//!
//! **Judged.** Every projector pixel of a 4 px grid whose footprint lands on the screen:
//! `screen_point_error_mm` is the largest distance between the fitted `s(p)` and the
//! truth's, `planar_ray_error_deg` the largest angle between the rays from the object's
//! reference point `o` (`[world.object]`'s bounding-sphere centre at pan = tilt = 0) to
//! them; RMS values beside them. **Corner screen:** the same rig with its screen replaced
//! by a right-angle corner (`ScreenConfig::corner`, 1.1 m walls, fold 1.25 m out, moved by
//! `CORNER_SHIFT_M` so that it crosses projected tags, which are dropped) — fold
//! error in projector pixels (largest distance of the true fold's pixels from the fitted
//! line) and each wall's point error.
//!
//! **Shared.** `screen_setup` (a rig's world, board and object point) and
//! `measure_planar_screen` (the three frames, detected, fitted) use nothing of the truth:
//! the wizard's planar-screen step runs them on its rig.

use crate::bench::drivers_code::{TWIN_CALIBRATION, TWIN_RIG, TWIN_RIG_NAME};
use crate::bench::figure::{Bound, Figure, Kind};
use nalgebra::{Isometry3, Matrix3, Point2, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::time::Instant;
use vilcap_apriltag::twin_board::board_texture;
use vilcap_apriltag::{frame_to_gray, tag_observations, Board, CornerRefinement, Detector, DetectorConfig, GrayImage, PoseConfig, PoseSolver, RenderScale, TagObservation, BLACK};
use vilcap_calibrate::{calibrate_planar_screen, PlanarScreenFit, PlanarScreenInput, ProjectedPoint};
use vilcap_scene::calibration::{CameraIntrinsics, DistortionModel, Pose, ScreenGeometry, INTRINSICS_FORMAT_VERSION};
use vilcap_scene::LoadedRig;
use vilcap_twin::hash::splitmix64;
use vilcap_twin::rig::{PreparedRig, RigWorld, ScreenConfig, TruthOptions};
use vilcap_twin::sensor::{FrameStamp, Image, SensorModel};
use vilcap_twin::target::{render_target, LensMap, TargetRenderOptions, TargetShot, TargetTexture};

pub const CAMERA_POSITION_M: [f64; 3] = [0.4, -0.42, 0.72];
pub const CAMERA_TARGET_M: [f64; 3] = [0.0, 0.62, 0.0];
pub const SCREEN_SEED: u64 = 5021;
/// Where the corner screen's fold is moved from (0, 1.25, 0): off the projector's centre
/// column (where it would run down a gap between tags) and to the flat screen's height.
pub const CORNER_SHIFT_M: [f64; 3] = [0.08, 0.0, 0.06];
/// The projected pattern: tags of 8 cells of `PATTERN_CELL_PX`, 2 cells apart.
pub const PATTERN_CELL_PX: f64 = 6.0;
pub const PATTERN_COLS: u32 = 16;
pub const PATTERN_ROWS: u32 = 12;
/// The pitch of the projector-pixel grid the figures are taken over.
pub const GRID_PX: u32 = 4;
const SCREEN_REFLECTANCE: f64 = 0.85;
/// The screen's texels in the calibration camera's render: a third of the camera's
/// footprint on the screen (≈ 1.5 mm) and half a projector pixel (≈ 1.2 mm).
const SCREEN_TEXEL_M: f64 = 0.0005;

fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The calibration camera's model (the truth; given to the fit).
pub fn camera_intrinsics() -> CameraIntrinsics {
    CameraIntrinsics {
        format_version: INTRINSICS_FORMAT_VERSION,
        image_width_px: 1600,
        image_height_px: 1200,
        fx_px: 1100.0,
        fy_px: 1100.0,
        cx_px: 801.3,
        cy_px: 597.8,
        distortion_model: DistortionModel::PlumbBob,
        distortion_coefficients: vec![-0.12, 0.09, 3e-4, -2e-4, -0.02],
        camera_from_world: Pose::IDENTITY,
    }
}

/// OpenCV axes (x right, y down, z forward) at `position` looking at `target`, W's z up.
pub fn world_from_camera() -> Isometry3<f64> {
    let (p, t) = (Vector3::from(CAMERA_POSITION_M), Vector3::from(CAMERA_TARGET_M));
    let forward = (t - p).normalize();
    let right = forward.cross(&Vector3::z()).normalize();
    let down = forward.cross(&right);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[right, down, forward]));
    Isometry3::from_parts(Translation3::from(p), UnitQuaternion::from_rotation_matrix(&r))
}

/// A tag board's own frame `T` (origin at tag 0's outer corner, x along its rows, z into
/// the print) placed centred on a frame whose z the print faces.
fn centred_from_tags(board: &Board) -> Isometry3<f64> {
    let [w, h] = board.extent_m();
    Isometry3::from_parts(Translation3::new(-w / 2.0, h / 2.0, 0.0), UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

pub fn sheet_board() -> Board {
    Board { rows: 4, cols: 5, tag_size_m: 0.07, tag_spacing_m: 0.0175, first_id: 300 }
}

/// The pattern as a board in projector pixels ("metres" = px) and where its frame's
/// origin lies in projector coordinates (pixel centres at integers).
fn pattern(width_px: u32, height_px: u32) -> Result<(Board, [f64; 2]), String> {
    let board = Board { rows: PATTERN_ROWS, cols: PATTERN_COLS, tag_size_m: 8.0 * PATTERN_CELL_PX, tag_spacing_m: 2.0 * PATTERN_CELL_PX, first_id: 0 };
    let [w, h] = board.extent_m();
    let origin = [((f64::from(width_px) - w) / 2.0).round() - 0.5, ((f64::from(height_px) - h) / 2.0).round() - 0.5];
    if origin[0] < PATTERN_CELL_PX || origin[1] < 2.0 * PATTERN_CELL_PX {
        return Err(format!("the projected pattern ({w} × {h} px) does not fit the {width_px} × {height_px} projector"));
    }
    Ok((board, origin))
}

/// The camera with its lens, shot and detector.
struct Camera {
    intrinsics: CameraIntrinsics,
    lens: LensMap,
    detector: Detector,
    camera_from_world: Isometry3<f64>,
    threads: usize,
}

impl Camera {
    fn new(threads: usize) -> Result<Camera, String> {
        let intrinsics = camera_intrinsics();
        let lens = LensMap::new(&intrinsics).map_err(|e| e.to_string())?;
        let threads = threads.max(1);
        let config = DetectorConfig { quad_decimate: 1.0, refine_edges: true, nthreads: threads.clamp(1, 256) as u32, ..DetectorConfig::default() };
        let detector = Detector::new(&config).map_err(|e| e.to_string())?;
        Ok(Camera { intrinsics, lens, detector, camera_from_world: world_from_camera().inverse(), threads })
    }

    /// Reflectance → the frame's tags, in OpenCV's convention, and the frame in grey.
    fn observe(&mut self, reflectance: &Image<f64>, seed: u64, cells_per_side: f64) -> Result<(Vec<TagObservation>, GrayImage), String> {
        let shot = TargetShot { sensor: SensorModel::reference(), exposure_secs: 0.01, white_photons_per_sec: 1.3e6, vignetting_at_corner: 0.2, seed, threads: self.threads };
        let stamp = FrameStamp { camera: "screen-calibration".into(), sequence_number: seed, exposure_start: vilcap_api::ClockTime::ZERO, received: vilcap_api::ClockTime::ZERO, device_timestamp_secs: None };
        let frame = shot.frame(reflectance, stamp).map_err(|e| e.to_string())?;
        let gray = frame_to_gray(&frame).map_err(|e| e.to_string())?;
        let detections = self.detector.detect(&gray).map_err(|e| e.to_string())?;
        let obs = tag_observations(&detections, &gray, &CornerRefinement::default(), cells_per_side).map_err(|e| e.to_string())?;
        Ok((obs, gray))
    }

    /// A printed board at `world_from_tags`, seen and solved: `camera_from_tags`.
    fn solve_board(&mut self, board: &Board, world_from_tags: &Isometry3<f64>, seed: u64) -> Result<Isometry3<f64>, String> {
        let camera_from_tags = self.camera_from_world * world_from_tags;
        for id in board.tag_ids() {
            for c in board.tag_corners_m(id).map_err(|e| e.to_string())? {
                let inside = self.intrinsics.project(&(camera_from_tags * c)).is_some_and(|q| q.x > 8.0 && q.y > 8.0 && q.x < 1591.0 && q.y < 1191.0);
                if !inside {
                    return Err(format!("board with tags from {}: tag {id} is outside the calibration camera's image", board.first_id));
                }
            }
        }
        let texture = board_texture(board).map_err(|e| e.to_string())?;
        let options = TargetRenderOptions { psf_sigma_px: 0.5, threads: self.threads };
        let reflectance = render_target(&self.intrinsics, &self.lens, &camera_from_tags, &texture, &options).map_err(|e| e.to_string())?;
        let cells = board.tag_size_m / board.cell_size_m().map_err(|e| e.to_string())?;
        let (obs, _) = self.observe(&reflectance, seed, cells)?;
        let solver = PoseSolver::new(board, &self.intrinsics, &PoseConfig::default()).map_err(|e| e.to_string())?;
        let est = solver.solve(&obs).map_err(|e| e.to_string())?.ok_or_else(|| format!("board with tags from {}: no pose ({} tags seen)", board.first_id, obs.len()))?;
        Ok(est.camera_from_board)
    }
}

/// The twin's screen as the calibration camera sees it with `pattern` (a texture in
/// projector pixel coordinates) projected; see the module doc. Each panel becomes a
/// printed target of `SCREEN_TEXEL_M` texels, each texel the exact area mean of the
/// pattern over its footprint in projector pixels times the screen's reflectance and
/// the projector's fall-off, and the panels' renders add up (on a concave corner seen
/// from inside a ray meets at most one panel; a pixel across an edge gets each share).
fn render_screen(camera: &Camera, rig: &PreparedRig, pattern: &TargetTexture) -> Result<Image<f64>, String> {
    let world = rig.world();
    let pin = &world.projector.pinhole;
    let (pw, ph) = (pin.width_px as usize, pin.height_px as usize);
    let gain = rig.flat_field();
    let leak = world.projector.black_leak_rel.iter().sum::<f64>() / 3.0;
    let options = TargetRenderOptions { psf_sigma_px: 0.5, threads: camera.threads };
    let mut sum: Option<Vec<f64>> = None;
    for panel in &world.screen.panels {
        let (nx, ny) = ((panel.width_m / SCREEN_TEXEL_M).ceil() as usize, (panel.height_m / SCREEN_TEXEL_M).ceil() as usize);
        let origin = [-0.5 * panel.width_m, -0.5 * panel.height_m];
        // Texel corners into the projector, shared between neighbours.
        let corners: Vec<Option<[f64; 2]>> = (0..=ny)
            .flat_map(|j| (0..=nx).map(move |i| (i, j)))
            .map(|(i, j)| {
                let p = panel.world_from_panel * Point3::new(origin[0] + i as f64 * SCREEN_TEXEL_M, origin[1] + j as f64 * SCREEN_TEXEL_M, 0.0);
                pin.project([p.x, p.y, p.z])
            })
            .collect();
        let mut texels = vec![0.0; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let at = |a: usize, b: usize| corners[b * (nx + 1) + a];
                let (Some(a), Some(b), Some(c), Some(d)) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)) else { continue };
                let (px, py) = (((a[0] + c[0]) / 2.0).round(), ((a[1] + c[1]) / 2.0).round());
                if !(px >= 0.0 && py >= 0.0 && (px as usize) < pw && (py as usize) < ph) {
                    continue;
                }
                let g = gain[py as usize * pw + px as usize];
                texels[j * nx + i] = SCREEN_REFLECTANCE * g * (leak + (1.0 - leak) * pattern.mean_over(&[a, b, c, d]));
            }
        }
        // A print cannot reflect more than it receives: where G is high, scale the lot.
        let top = texels.iter().copied().fold(1.0, f64::max);
        texels.iter_mut().for_each(|v| *v /= top);
        let texture = TargetTexture { width_texels: nx as u32, height_texels: ny as u32, reflectance: texels, texel_size_m: SCREEN_TEXEL_M, origin_m: origin, background_reflectance: 0.0 };
        let camera_from_panel = camera.camera_from_world * panel.world_from_panel;
        let image = render_target(&camera.intrinsics, &camera.lens, &camera_from_panel, &texture, &options).map_err(|e| e.to_string())?;
        sum = Some(match sum {
            None => image.into_pixels(),
            Some(mut s) => {
                s.iter_mut().zip(image.pixels()).for_each(|(a, b)| *a += b);
                s
            }
        });
    }
    let (w, h) = (camera.intrinsics.image_width_px, camera.intrinsics.image_height_px);
    Image::new(w, h, sum.ok_or("the screen has no panel")?).map_err(|e| e.to_string())
}

#[derive(Debug, Clone, PartialEq)]
pub struct ScreenCheck {
    pub point_error_max_m: f64,
    pub point_error_rms_m: f64,
    pub ray_error_max_rad: f64,
    pub ray_error_rms_rad: f64,
    /// Per plane, the largest point error over the pixels the truth puts on it.
    pub plane_point_error_max_m: Vec<f64>,
    pub fold_error_max_px: Option<f64>,
    pub tags_found: usize,
    /// Projected tags whose four corners land on the screen (the rest miss it: the
    /// twin's projector overshoots the screen's lower edge).
    pub tags_on_screen: usize,
    pub groups_dropped: usize,
    pub fit_rms_m: f64,
    pub fit_secs: f64,
}

/// What the calibration camera saw of the screen from its one position, and the fit —
/// nothing of the twin's truth (the sheets lie on the twin's panels, as a person tapes
/// them on the real screen). Shared by the bench (`screen_check`) and the wizard.
pub struct ScreenMeasurement {
    pub fit: PlanarScreenFit,
    /// Projected tags the detector found (each gives four points).
    pub tags_found: usize,
    pub points: usize,
    /// One per screen plane.
    pub sheets: usize,
    /// The frame of the projected tags, as the detector saw it.
    pub image: GrayImage,
    /// The projected pattern and its origin in projector pixels.
    pub pattern: Board,
    pub pattern_origin_px: [f64; 2],
    pub fit_secs: f64,
}

/// The calibration camera's three frames of `rig`'s screen (module doc: the tracking
/// board at `world_from_board`, a sheet per plane, the projected tags), detected and
/// fitted by `calibrate_planar_screen`. Noise from `seed`; the results do not depend on
/// `threads`.
/// The projected tags for a `pw` × `ph` projector: their board, the projector pixel of
/// its origin, and the board as a texture in projector pixels.
fn projected_tags(pw: u32, ph: u32) -> Result<(Board, [f64; 2], TargetTexture), String> {
    let (board, origin) = pattern(pw, ph)?;
    let scale = RenderScale::per_cell(&board, 1, 1).map_err(|e| e.to_string())?;
    let img = board.render(&scale).map_err(|e| e.to_string())?;
    let texture = TargetTexture {
        width_texels: img.width,
        height_texels: img.height,
        reflectance: img.pixels.iter().map(|p| if *p == BLACK { 0.0 } else { 1.0 }).collect(),
        texel_size_m: PATTERN_CELL_PX,
        origin_m: [origin[0] - scale.margin_m, origin[1] - scale.margin_m],
        background_reflectance: 0.0,
    };
    Ok((board, origin, texture))
}

/// What the calibration camera sees of the screen with the tags projected, with the
/// noise of `seed` (the wizard's live preview before it measures).
pub fn planar_screen_look(rig: &PreparedRig, seed: u64, threads: usize) -> Result<GrayImage, String> {
    let pin = &rig.world().projector.pinhole;
    let mut camera = Camera::new(threads)?;
    let (_, _, texture) = projected_tags(pin.width_px, pin.height_px)?;
    let reflectance = render_screen(&camera, rig, &texture)?;
    Ok(camera.observe(&reflectance, splitmix64(seed ^ 0x5C4E), 8.0)?.1)
}

pub fn measure_planar_screen(rig: &PreparedRig, world_from_board: &Isometry3<f64>, tracking: &Board, seed: u64, threads: usize) -> Result<ScreenMeasurement, String> {
    let panels = rig.world().screen.panels.clone();
    let pin = &rig.world().projector.pinhole;
    let (pw, ph) = (pin.width_px, pin.height_px);
    let mut camera = Camera::new(threads)?;
    let world_from_tags = world_from_board * centred_from_tags(tracking);
    let camera_from_board = camera.solve_board(tracking, &world_from_tags, splitmix64(seed))?;
    // A sheet on each panel, centred 0.3 m from the fold on a corner screen.
    let sheet = sheet_board();
    let mut camera_from_sheets = Vec::new();
    for (k, p) in panels.iter().enumerate() {
        let mut at = p.world_from_panel;
        if panels.len() == 2 {
            let other = &panels[1 - k];
            let fold_side = if (other.world_from_panel.inverse() * (p.world_from_panel * Point3::new(0.5 * p.width_m, 0.0, 0.0))).z.abs() < 1e-6 { 1.0 } else { -1.0 };
            at *= Isometry3::translation(fold_side * (0.5 * p.width_m - 0.3), 0.0, 0.0);
        }
        camera_from_sheets.push(camera.solve_board(&sheet, &(at * centred_from_tags(&sheet)), splitmix64(seed ^ (k as u64 + 11)))?);
    }
    let (board, origin, texture) = projected_tags(pw, ph)?;
    let reflectance = render_screen(&camera, rig, &texture)?;
    let (obs, image) = camera.observe(&reflectance, splitmix64(seed ^ 0x5C4E), 8.0)?;
    let mut points = Vec::new();
    let mut tags_found = 0;
    for o in obs.iter().filter(|o| board.tag_ids().contains(&o.id)) {
        tags_found += 1;
        let corners = board.tag_corners_m(o.id).map_err(|e| e.to_string())?;
        for (c, image_px) in corners.iter().zip(o.corners_px) {
            points.push(ProjectedPoint { group: o.id, image_px, projector_px: [origin[0] + c.x, origin[1] + c.y] });
        }
    }
    let n_points = points.len();
    let sheets = camera_from_sheets.len();
    let input = PlanarScreenInput { intrinsics: camera.intrinsics.clone(), world_from_board: world_from_tags, camera_from_board, camera_from_sheets, points, projector_width_px: pw, projector_height_px: ph };
    let started = Instant::now();
    let fit = calibrate_planar_screen(&input).map_err(|e| e.to_string())?;
    let fit_secs = started.elapsed().as_secs_f64();
    Ok(ScreenMeasurement { fit, tags_found, points: n_points, sheets, image, pattern: board, pattern_origin_px: origin, fit_secs })
}

/// Calibrate `rig_world`'s screen from the calibration camera's images and judge it.
pub fn screen_check(rig_world: RigWorld, world_from_board: &Isometry3<f64>, tracking: &Board, object_world_m: &Point3<f64>, seed: u64) -> Result<ScreenCheck, String> {
    let rig = PreparedRig::new(rig_world).map_err(|e| e.to_string())?;
    let truth = rig.true_calibration(&TruthOptions { counts_per_sec_per_radiance_rel: 1.0, ..Default::default() }).map_err(|e| e.to_string())?;
    let truth = truth.screen.ok_or("the twin's truth has no screen")?;
    let m = measure_planar_screen(&rig, world_from_board, tracking, seed, threads())?;
    if (truth.projector_width_px, truth.projector_height_px) != (m.fit.geometry.projector_width_px, m.fit.geometry.projector_height_px) {
        return Err("the twin's truth and its projector differ in resolution".into());
    }
    let (board, origin) = (&m.pattern, m.pattern_origin_px);
    let on_screen = board.tag_ids().filter(|id| board.tag_corners_m(*id).is_ok_and(|cs| cs.iter().all(|c| pixel_on_screen(&rig, [origin[0] + c.x, origin[1] + c.y])))).count();
    judge(&rig, &truth, &m.fit, object_world_m, m.tags_found, on_screen, m.fit_secs)
}

/// Whether the projector pixel nearest `p` lands on the screen (the twin's footprints).
fn pixel_on_screen(rig: &PreparedRig, p: [f64; 2]) -> bool {
    let (x, y) = (p[0].round(), p[1].round());
    x >= 0.0 && y >= 0.0 && rig.footprints().at(x as u32, y as u32).is_some()
}

fn judge(rig: &PreparedRig, truth: &ScreenGeometry, fit: &PlanarScreenFit, o: &Point3<f64>, tags_found: usize, tags_on_screen: usize, fit_secs: f64) -> Result<ScreenCheck, String> {
    let fp = rig.footprints();
    let (mut sum_d2, mut sum_a2, mut n) = (0.0, 0.0, 0usize);
    let (mut max_d, mut max_a) = (0.0f64, 0.0f64);
    let mut per_plane = vec![0.0f64; truth.planes.len()];
    for y in (0..truth.projector_height_px).step_by(GRID_PX as usize) {
        for x in (0..truth.projector_width_px).step_by(GRID_PX as usize) {
            if fp.at(x, y).is_none() {
                continue;
            }
            let p = Point2::new(f64::from(x), f64::from(y));
            let t = truth.screen_point_m(p).ok_or_else(|| format!("the truth has no point for pixel ({x}, {y})"))?;
            let e = fit.geometry.screen_point_m(p).ok_or_else(|| format!("the fit has no point for pixel ({x}, {y})"))?;
            let d = (e - t).norm();
            let a = (e - o).angle(&(t - o));
            (sum_d2, sum_a2, n) = (sum_d2 + d * d, sum_a2 + a * a, n + 1);
            (max_d, max_a) = (max_d.max(d), max_a.max(a));
            let k = truth.plane_of(p);
            per_plane[k] = per_plane[k].max(d);
        }
    }
    if n == 0 {
        return Err("no projector pixel of the grid lands on the screen".into());
    }
    let fold_error_max_px = match (&truth.fold, &fit.geometry.fold) {
        (Some(t), Some(e)) => Some(fold_distance_px(&t.line_abc_projector_px, &e.line_abc_projector_px, truth.projector_width_px, truth.projector_height_px)),
        _ => None,
    };
    let used: usize = fit.planes.iter().map(|p| p.points_used).sum();
    let fit_rms_m = (fit.planes.iter().map(|p| p.rms_m * p.rms_m * p.points_used as f64).sum::<f64>() / used.max(1) as f64).sqrt();
    Ok(ScreenCheck {
        point_error_max_m: max_d,
        point_error_rms_m: (sum_d2 / n as f64).sqrt(),
        ray_error_max_rad: max_a,
        ray_error_rms_rad: (sum_a2 / n as f64).sqrt(),
        plane_point_error_max_m: per_plane,
        fold_error_max_px,
        tags_found,
        tags_on_screen,
        groups_dropped: fit.groups_dropped,
        fit_rms_m,
        fit_secs,
    })
}

/// The largest distance from the fitted line of the true fold's points inside the
/// projector's image (sampled every pixel along it).
fn fold_distance_px(truth: &[f64; 3], est: &[f64; 3], w: u32, h: u32) -> f64 {
    let (a, b, c) = (truth[0], truth[1], truth[2]);
    let norm = est[0].hypot(est[1]);
    let mut worst = 0.0f64;
    // Walk along the longer image axis the line crosses.
    let steps = w.max(h);
    for i in 0..=steps {
        let p = if b.abs() > a.abs() {
            let x = f64::from(i) * f64::from(w - 1) / f64::from(steps);
            [x, -(a * x + c) / b]
        } else {
            let y = f64::from(i) * f64::from(h - 1) / f64::from(steps);
            [-(b * y + c) / a, y]
        };
        if p[0] >= 0.0 && p[1] >= 0.0 && p[0] <= f64::from(w - 1) && p[1] <= f64::from(h - 1) {
            worst = worst.max(((est[0] * p[0] + est[1] * p[1] + est[2]) / norm).abs());
        }
    }
    worst
}

/// The twin rig's `[world]` as the renderer's world, its board at pan = tilt = 0 and the
/// object's reference point in `W`.
fn twin_rig() -> Result<(RigWorld, Isometry3<f64>, Board, Point3<f64>), String> {
    let rig = LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).map_err(|e| e.to_string())?;
    screen_setup(&rig)
}

/// A rig's `[world]` as the renderer's world (full projector resolution), the tracking
/// board's grid frame in `W` at pan = tilt = 0 (the rig's kinematics), the board as
/// `vilcap_apriltag` draws it, and the object's reference point in `W`.
pub fn screen_setup(rig: &LoadedRig) -> Result<(RigWorld, Isometry3<f64>, Board, Point3<f64>), String> {
    let world = rig.world.as_ref().ok_or_else(|| format!("rig {} has no [world]: the twin has nothing to render", rig.rig.name))?;
    let rig_world = crate::twin_world::rig_world(&rig.rig, world, 1).map_err(|e| e.to_string())?;
    let world_from_b = world.world_from_board(0.0, 0.0);
    let spec = &world.spec.board;
    // The rig's 6 mm gap is 0.25 mm short of the two cells `Board` asks for (each tag's
    // white ring): drawn at two cells, the board's centre stays where the rig has it.
    let tag_spacing_m = spec.tag_gap_m.max(2.0 * spec.tag_size_m / 8.0);
    let tracking = Board { rows: spec.tag_rows, cols: spec.tag_cols, tag_size_m: spec.tag_size_m, tag_spacing_m, first_id: spec.first_tag_id };
    let o_b = Point3::from(rig_world.object.as_ref().map_or([0.0; 3], |o| o.reference_point_board_m));
    Ok((rig_world, world_from_b * spec.board_from_grid(), tracking, world_from_b * o_b))
}

pub fn figures(accuracy: bool, timing: bool) -> Result<Vec<Figure>, String> {
    let mut out = Vec::new();
    if !(accuracy || timing) {
        return Ok(out);
    }
    let started = Instant::now();
    let (rig_world, world_from_board, tracking, o) = twin_rig()?;
    let mut corner_world = rig_world.clone();
    let flat = screen_check(rig_world, &world_from_board, &tracking, &o, SCREEN_SEED)?;
    corner_world.screen.panels = ScreenConfig::corner(1.1, 1.0, 1.25, std::f64::consts::FRAC_PI_2).panels;
    for p in &mut corner_world.screen.panels {
        p.world_from_panel = Isometry3::from_parts(Translation3::from(Vector3::from(CORNER_SHIFT_M)), UnitQuaternion::identity()) * p.world_from_panel;
    }
    let corner = screen_check(corner_world, &world_from_board, &tracking, &o, SCREEN_SEED ^ 0xC0)?;
    let total_secs = started.elapsed().as_secs_f64();
    if accuracy {
        let a = Kind::Accuracy;
        out.push(Figure::new("screen_point_error_mm", flat.point_error_max_m * 1e3, "mm", Bound::AtMost(1.0), a));
        out.push(Figure::new("planar_ray_error_deg", flat.ray_error_max_rad.to_degrees(), "deg", Bound::AtMost(0.2), a));
        out.push(Figure::new("screen_point_error_rms_mm", flat.point_error_rms_m * 1e3, "mm", Bound::Reported, a));
        out.push(Figure::new("planar_ray_error_rms_deg", flat.ray_error_rms_rad.to_degrees(), "deg", Bound::Reported, a));
        out.push(Figure::new("screen_fiducials_found", flat.tags_found as f64, "tags", Bound::Reported, a));
        out.push(Figure::new("screen_fiducials_on_screen", flat.tags_on_screen as f64, "tags", Bound::Reported, a));
        out.push(Figure::new("screen_fit_rms_mm", flat.fit_rms_m * 1e3, "mm", Bound::Reported, a));
        out.push(Figure::new("corner_screen_point_error_mm", corner.point_error_max_m * 1e3, "mm", Bound::Reported, a));
        for (k, e) in corner.plane_point_error_max_m.iter().enumerate() {
            out.push(Figure::new(&format!("corner_screen_plane{k}_point_error_mm"), e * 1e3, "mm", Bound::Reported, a));
        }
        out.push(Figure::new("corner_screen_ray_error_deg", corner.ray_error_max_rad.to_degrees(), "deg", Bound::Reported, a));
        out.push(Figure::new("corner_screen_fold_error_px", corner.fold_error_max_px.unwrap_or(f64::NAN), "px", Bound::Reported, a));
        out.push(Figure::new("corner_screen_fiducials_found", corner.tags_found as f64, "tags", Bound::Reported, a));
        out.push(Figure::new("corner_screen_fiducials_on_screen", corner.tags_on_screen as f64, "tags", Bound::Reported, a));
        out.push(Figure::new("corner_screen_tags_dropped_at_fold", corner.groups_dropped as f64, "tags", Bound::Reported, a));
    }
    if timing {
        out.push(Figure::new("screen_fit_secs", flat.fit_secs, "s", Bound::Reported, Kind::Timing));
        out.push(Figure::new("screen_bench_secs", total_secs, "s", Bound::Reported, Kind::Timing));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The calibration camera sees the whole projected pattern on the flat screen and the
    /// tracking board, every corner well inside its image (a miss would be the setup's).
    #[test]
    fn the_calibration_camera_sees_the_board_and_the_whole_pattern() {
        let (rig_world, world_from_board, tracking, _) = twin_rig().unwrap();
        let k = camera_intrinsics();
        let camera_from_world = world_from_camera().inverse();
        let inside = |p: Point3<f64>| k.project(&(camera_from_world * p)).is_some_and(|q| q.x > 20.0 && q.y > 20.0 && q.x < 1580.0 && q.y < 1180.0);
        let tags = world_from_board * centred_from_tags(&tracking);
        for id in tracking.tag_ids() {
            assert!(tracking.tag_corners_m(id).unwrap().iter().all(|c| inside(tags * c)), "board tag {id}");
        }
        let rig = PreparedRig::new(rig_world).unwrap();
        let truth = rig.true_calibration(&TruthOptions::default()).unwrap().screen.unwrap();
        let (board, origin) = pattern(truth.projector_width_px, truth.projector_height_px).unwrap();
        let mut on_screen = 0;
        for id in board.tag_ids() {
            let corners = board.tag_corners_m(id).unwrap().map(|c| [origin[0] + c.x, origin[1] + c.y]);
            if !corners.iter().all(|p| pixel_on_screen(&rig, *p)) {
                continue;
            }
            on_screen += 1;
            for p in corners {
                assert!(inside(truth.screen_point_m(Point2::new(p[0], p[1])).unwrap()), "pattern tag {id}");
            }
        }
        // All but the bottom row: the projector overshoots the screen's lower edge.
        assert_eq!(on_screen, (PATTERN_ROWS - 1) * PATTERN_COLS);
    }
}
